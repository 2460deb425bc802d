//! The `armhand` command-line tool. The library crate `armhand` computes; this crate owns
//! files, figures and the terminal.
//!
//! Exit codes: 0 success; 1 an I/O or internal failure, or a `check` condition that fails; 2 bad input (arguments, scenario
//! file), found before anything runs or is written; 3 a run that ended without reaching its
//! horizon (divergence, an algebraic loop without a unique solution, a pressure off the
//! operating branch), with its outputs written and the outcome in `summary.json`.

pub mod args;
pub mod check_cmd;
pub mod compare_cmd;
pub mod identify_cmd;
pub mod output;
pub mod parquet_table;
pub mod plot;
pub mod plot_compare;
pub mod plot_identify;
pub mod plot_sweep;
pub mod plot_tune;
pub mod report;
pub mod report_files;
pub mod run;
pub mod scenario_file;
pub mod summary;
pub mod sweep_cmd;
pub mod tune_cmd;

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

/// Writes `text` to standard output. A closed pipe (`armhand run | head -1`, or a reader
/// that exits) is not an error: the files are complete when anything is printed, so the
/// command ends quietly with its own exit code, as ripgrep does; further output is dropped.
/// Any other failure (a full disk behind `> /dev/full`) is an I/O failure (exit 1).
pub fn emit(text: &str) -> Result<(), Failure> {
    use std::io::Write as _;
    use std::sync::atomic::{AtomicBool, Ordering};
    static CLOSED: AtomicBool = AtomicBool::new(false);
    if CLOSED.load(Ordering::Relaxed) {
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            CLOSED.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(Failure::Other(anyhow::anyhow!(
            "cannot write to standard output: {e}"
        ))),
    }
}

/// `print!` through [`emit`]: evaluates to `Result<(), Failure>`.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => { $crate::emit(&format!($($t)*)) };
}

/// `println!` through [`emit`]: evaluates to `Result<(), Failure>`.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => { $crate::emit(&format!("{}\n", format_args!($($t)*))) };
}

/// Why a command failed, and so its exit code.
#[derive(Debug)]
pub enum Failure {
    /// Input that cannot be run (exit 2): the message names the field, value and bound.
    BadInput(String),
    /// The run ended with an outcome other than completion (exit 3).
    Outcome(String),
    /// `check` found a condition that fails (exit 1, after the report is printed).
    ConditionsFail,
    /// Anything else: I/O, internal errors (exit 1).
    Other(anyhow::Error),
}

impl From<anyhow::Error> for Failure {
    fn from(e: anyhow::Error) -> Self {
        Failure::Other(e)
    }
}

/// Operator-based robust control (RRCF) of a two-link arm carrying a soft micro-hand:
/// simulate the paper's system and reproduce its figures.
#[derive(Debug, Parser)]
#[command(name = "armhand", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate a scenario (the embedded default without a file) and write run.csv,
    /// summary.json, fig5.png/.svg and fig6.png/.svg.
    Run(RunArgs),
    /// Print the default scenario as a commented TOML file (or a given file, resolved).
    Scenario {
        /// A scenario file to print with its defaults filled in.
        file: Option<PathBuf>,
    },
    /// Verify the paper's conditions (Bezout, unimodularity, robust stability, tracking,
    /// well-posedness, physicality) from the operators of a scenario.
    Check(check_cmd::CheckArgs),
    /// Run a scenario across its declared uncertainty set.
    Sweep(sweep_cmd::SweepArgs),
    /// Join the outputs of sweep shards into one sweep's outputs.
    Merge(sweep_cmd::MergeArgs),
    /// Fit the finger gains of eq. (5) from force-pressure measurements.
    Identify(identify_cmd::IdentifyArgs),
    /// Write a synthetic force-pressure data set following the paper's protocol.
    Synth(identify_cmd::SynthArgs),
    /// Run the RRCF design and classical baselines on the same scenario and compare them.
    Compare(compare_cmd::CompareArgs),
    /// Print a shell completion script (e.g. `armhand completions bash >
    /// ~/.local/share/bash-completion/completions/armhand`).
    Completions {
        /// The shell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// Print the man page (`armhand man | man -l -`), or write one page per command into a
    /// folder (`armhand man --out DIR`: armhand.1, armhand-run.1, …).
    Man {
        /// Folder to write every page into, instead of printing armhand.1.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write report.html into a run folder: one self-contained interactive page (the arm's
    /// animation, plots of every signal, the scenario and outcome; check, compare and sweep
    /// results when given).
    Report(report::ReportArgs),
    /// Search the scenario's `[tune]` design parameters for the best figures over its
    /// uncertainty set, under its constraints; write tuned.toml, tune.json, tune.png/.svg.
    Tune(tune_cmd::TuneArgs),
}

/// Arguments of `armhand run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML, `-` for standard input); without it, the embedded default scenario.
    pub scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Write every N-th sample to run.csv (the last sample is always written).
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::args::whole::<1, { u64::MAX }>)]
    pub every: u64,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also write report.html, the interactive page of the run (as `armhand report`).
    #[arg(long)]
    pub report: bool,
    /// Repeat the run with the error-controlled integrator at tolerances 100 times tighter
    /// and report the metric differences (an estimate of their global error).
    #[arg(long)]
    pub verify: bool,
}

/// Runs the tool on `args` (including the program name) and returns its exit code.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BadInput(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(2)
        }
        Err(Failure::Outcome(m)) => {
            eprintln!("armhand: the run did not complete: {m}");
            ExitCode::from(3)
        }
        Err(Failure::ConditionsFail) => ExitCode::from(1),
        Err(Failure::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn dispatch(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Run(a) => run::run(&a),
        Command::Check(a) => check_cmd::check(&a),
        Command::Sweep(a) => sweep_cmd::sweep(&a),
        Command::Merge(a) => sweep_cmd::merge(&a),
        Command::Identify(a) => identify_cmd::identify(&a),
        Command::Synth(a) => identify_cmd::synth(&a),
        Command::Compare(a) => compare_cmd::compare(&a),
        Command::Completions { shell } => {
            let mut cmd = <Cli as clap::CommandFactory>::command();
            clap_complete::generate(shell, &mut cmd, "armhand", &mut std::io::stdout());
            Ok(())
        }
        Command::Man { out } => man(out.as_deref()),
        Command::Report(a) => report::report(&a),
        Command::Tune(a) => tune_cmd::tune_cmd(&a),
        Command::Scenario { file } => {
            let sc = scenario_file::load(file.as_deref())?;
            crate::out!("{}", scenario_file::commented_toml(sc.spec()))?;
            Ok(())
        }
    }
}

/// `armhand man`: the page of the whole tool on stdout, or every command's page into `out`.
fn man(out: Option<&std::path::Path>) -> Result<(), Failure> {
    use anyhow::Context;
    let cmd = <Cli as clap::CommandFactory>::command();
    match out {
        None => {
            let mut page = Vec::new();
            clap_mangen::Man::new(cmd)
                .render(&mut page)
                .context("cannot render the man page")?;
            std::io::Write::write_all(&mut std::io::stdout(), &page)
                .context("cannot write the man page")?;
        }
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            clap_mangen::generate_to(cmd, dir)
                .with_context(|| format!("cannot write the man pages into {}", dir.display()))?;
        }
    }
    Ok(())
}
