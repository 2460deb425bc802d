//! The `armhand` command-line tool. The library crate `armhand` computes; this crate owns
//! files, figures and the terminal.
//!
//! Exit codes ([`EXIT_STATUS`], the one table `--help`, the man pages and the README show):
//! 0 success; 1 an I/O or internal failure; 2 bad input (arguments, scenario file), found
//! before anything runs or is written; 3 a run that ended without reaching its horizon
//! (divergence, an algebraic loop without a unique solution, a pressure off the operating
//! branch), with its outputs written and the outcome in `summary.json`; 4 a verdict against:
//! `check` found a counted condition that fails, `tune` found no candidate meeting every
//! constraint (the report and the outputs written).

pub mod args;
pub mod check_cmd;
pub mod compare_cmd;
pub mod identify_cmd;
pub mod output;
pub mod parquet_table;
pub mod plot;
pub mod plot_compare;
pub mod plot_cover;
pub mod plot_hysteresis;
pub mod plot_identify;
pub mod plot_sweep;
pub mod plot_tune;
pub mod progress;
pub mod report;
pub mod report_files;
pub mod report_page;
pub mod run;
pub mod scenario_file;
pub mod summary;
pub mod sweep_args;
pub mod sweep_cmd;
pub mod tune_cmd;

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

/// A count and its noun, plural unless the count is 1: `count(1, "sample")` is `1 sample`,
/// `count(0, "sample")` is `0 samples`.
pub fn count(n: impl Into<u128>, noun: &str) -> String {
    let n = n.into();
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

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

/// Exit code of an I/O or internal failure.
pub const EXIT_IO: u8 = 1;
/// Exit code of bad input (found before anything runs or is written).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code of a run that did not reach its horizon.
pub const EXIT_OUTCOME: u8 = 3;
/// Exit code of a verdict against (a command that judges: `check`, `tune`).
pub const EXIT_FAILS: u8 = 4;

/// The exit codes of every command: (code, meaning). One table, shown by `--help`, the man
/// pages and the README.
pub const EXIT_STATUS: [(u8, &str); 5] = [
    (0, "success (also when standard output was closed by its reader)"),
    (
        EXIT_IO,
        "an I/O or internal failure (a full disk, > /dev/full)",
    ),
    (
        EXIT_BAD_INPUT,
        "bad input, found before anything is written: the message names the field, the value and the bound; also an output folder in use by another armhand command",
    ),
    (
        EXIT_OUTCOME,
        "a run did not reach its horizon (diverged, no or several loop solutions, off-branch, integrator failure): outputs written, the outcome in summary.json",
    ),
    (
        EXIT_FAILS,
        "a verdict against: check found a counted condition that fails, tune found no candidate that meets every constraint (the report and outputs written)",
    ),
];

/// [`EXIT_STATUS`] as the text after `--help`.
pub fn exit_status_help() -> String {
    let mut s = String::from("Exit status:\n");
    for (code, meaning) in EXIT_STATUS {
        s.push_str(&format!("  {code}  {meaning}\n"));
    }
    s
}

/// Why a command failed, and so its exit code.
#[derive(Debug)]
pub enum Failure {
    /// Input that cannot be run (exit 2): the message names the field, value and bound.
    BadInput(String),
    /// The run ended with an outcome other than completion (exit 3).
    Outcome(String),
    /// A verdict against (exit 4, after the report is printed): `check` found a counted
    /// condition that fails, `tune` no feasible candidate. The message says which.
    Fails(String),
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
        /// Print nothing: only validate the file (exit 0 valid, 2 bad input naming the
        /// field, the value and the bound).
        #[arg(long, short)]
        quiet: bool,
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

/// The command line: [`Cli`] with the exit-status table after every command's `--help`.
pub fn command() -> clap::Command {
    let help = exit_status_help();
    let cmd = <Cli as clap::CommandFactory>::command().after_long_help(help.clone());
    cmd.mut_subcommands(|c| c.after_long_help(help.clone()))
}

/// Runs the tool on `args` (including the program name) and returns its exit code.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    use clap::FromArgMatches as _;
    let cli = match command()
        .try_get_matches_from(args)
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { 0 });
        }
    };
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BadInput(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(EXIT_BAD_INPUT)
        }
        Err(Failure::Outcome(m)) => {
            eprintln!("error: the run did not complete: {m}");
            ExitCode::from(EXIT_OUTCOME)
        }
        Err(Failure::Fails(m)) => {
            eprintln!("error: {m}");
            ExitCode::from(EXIT_FAILS)
        }
        Err(Failure::Other(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(EXIT_IO)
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
            let mut cmd = command();
            clap_complete::generate(shell, &mut cmd, "armhand", &mut std::io::stdout());
            Ok(())
        }
        Command::Man { out } => man(out.as_deref()),
        Command::Report(a) => report::report(&a),
        Command::Tune(a) => tune_cmd::tune_cmd(&a),
        Command::Scenario { file, quiet } => {
            let sc = scenario_file::load(file.as_deref())?;
            if !quiet {
                crate::out!("{}", scenario_file::commented_toml(sc.spec()))?;
            }
            Ok(())
        }
    }
}

/// `armhand man`: the page of the whole tool on stdout, or every command's page into `out`.
/// Each page has clap's sections and an EXIT STATUS section ([`EXIT_STATUS`]); the pages
/// refer only to each other (no `armhand-help(1)`: `help` is clap's, not a command of ours).
fn man(out: Option<&std::path::Path>) -> Result<(), Failure> {
    use anyhow::Context;
    let mut cmd = command().disable_help_subcommand(true);
    cmd.build();
    match out {
        None => {
            let page = man_page(&cmd).context("cannot render the man page")?;
            crate::emit(&page)?;
        }
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            // A built subcommand's display name is `armhand-run`: its page's title and file.
            let mut pages = vec![cmd.clone()];
            pages.extend(cmd.get_subcommands().filter(|s| !s.is_hide_set()).cloned());
            let pages = pages.into_iter().map(|c| {
                let file = clap_mangen::Man::new(c.clone()).get_filename();
                (file, man_page(&c))
            });
            for (file, page) in pages {
                let page = page.context("cannot render the man pages")?;
                let path = dir.join(&file);
                std::fs::write(&path, page)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
    }
    Ok(())
}

/// Escapes text for roff: backslashes, and a leading `.` or `'` that would read as a request.
fn roff_text(s: &str) -> String {
    let s = s.replace('\\', "\\e").replace('-', "\\-");
    if s.starts_with('.') || s.starts_with('\'') {
        format!("\\&{s}")
    } else {
        s
    }
}

/// The EXAMPLES of each command's man page: (command line, what it does). Each line parses
/// as written up to a `>` or `|` (a test runs them through the parser).
pub fn examples(command: &str) -> &'static [(&'static str, &'static str)] {
    match command {
        "armhand" => &[
            (
                "armhand run",
                "simulate the embedded default scenario into out/",
            ),
            (
                "armhand scenario > my.toml",
                "the default scenario as a commented file, to edit",
            ),
            (
                "armhand check my.toml",
                "the paper's conditions on it (exit 4 when one fails)",
            ),
            (
                "armhand sweep my.toml --samples 1000 -j 2",
                "the closed loop across its uncertainty set",
            ),
        ],
        "armhand-run" => &[
            (
                "armhand run",
                "the default scenario: run.csv, summary.json, fig5, fig6 in out/",
            ),
            (
                "armhand run my.toml --out my-out --report",
                "a scenario of yours, with report.html",
            ),
            (
                "armhand run my.toml --verify -q",
                "repeat at 100 times tighter tolerances, print nothing",
            ),
        ],
        "armhand-scenario" => &[
            (
                "armhand scenario > my.toml",
                "the default scenario, every field commented",
            ),
            (
                "armhand scenario my.toml",
                "a partial file with its defaults filled in",
            ),
            (
                "armhand scenario -q my.toml",
                "validate only: exit 0, or 2 naming the field",
            ),
        ],
        "armhand-check" => &[
            (
                "armhand check",
                "the default scenario's conditions, as tables",
            ),
            (
                "armhand check my.toml --json > check.json",
                "as JSON (report reads check.json)",
            ),
            (
                "armhand check my.toml -q",
                "nothing printed: 0 every counted condition holds, 4 one fails",
            ),
            (
                "armhand check --explain robust-stability",
                "what a condition means",
            ),
        ],
        "armhand-sweep" => &[
            (
                "armhand sweep my.toml --samples 1000 --seed 0 --out sweep",
                "1000 Monte Carlo samples",
            ),
            (
                "armhand sweep my.toml --method corners --out corners",
                "every corner of the box",
            ),
            (
                "armhand sweep my.toml --samples 1000000 --shard 3/64 --resume --out shard-3",
                "one shard of a cluster job, resumable",
            ),
        ],
        "armhand-merge" => &[(
            "armhand merge shard-1 shard-2 shard-3 --out merged",
            "join a sweep's shards (refused if one is missing or from another sweep)",
        )],
        "armhand-identify" => &[(
            "armhand identify data.csv --out fit --write new.toml",
            "fit the finger gains, write a scenario with them",
        )],
        "armhand-synth" => &[(
            "armhand synth --sweeps 50 --seed 1 --noise 0.005 --out data.csv",
            "a synthetic data set from the default scenario's true gains",
        )],
        "armhand-compare" => &[
            (
                "armhand compare my.toml --out cmp",
                "RRCF against PD, PID, computed torque and PI",
            ),
            (
                "armhand compare --sweep --samples 200 -j 2",
                "the same over a sweep's samples",
            ),
        ],
        "armhand-completions" => &[(
            "armhand completions bash > ~/.local/share/bash-completion/completions/armhand",
            "bash completion",
        )],
        "armhand-man" => &[
            ("armhand man | man -l -", "read the tool's page"),
            ("armhand man --out man1", "a page per command into man1/"),
        ],
        "armhand-report" => &[
            (
                "armhand report out --check --compare",
                "report.html of a run folder, with check and compare",
            ),
            (
                "armhand report out --sweep sweep",
                "with a sweep's histograms",
            ),
        ],
        "armhand-tune" => &[
            (
                "armhand tune scenarios/tune-paper.toml --out tuned -j 2",
                "tune the paper's design (exit 4 when infeasible)",
            ),
            (
                "armhand tune my.toml --out tuned --resume",
                "continue a killed tune",
            ),
        ],
        _ => &[],
    }
}

/// One man page: clap_mangen's sections, then EXIT STATUS, EXAMPLES and the version.
fn man_page(cmd: &clap::Command) -> std::io::Result<String> {
    use std::fmt::Write as _;
    let man = clap_mangen::Man::new(cmd.clone());
    let mut page = Vec::new();
    man.render_title(&mut page)?;
    man.render_name_section(&mut page)?;
    man.render_synopsis_section(&mut page)?;
    man.render_description_section(&mut page)?;
    if cmd.get_arguments().any(|a| !a.is_hide_set()) {
        man.render_options_section(&mut page)?;
    }
    if cmd.get_subcommands().any(|s| !s.is_hide_set()) {
        man.render_subcommands_section(&mut page)?;
    }
    let mut s = String::from_utf8_lossy(&page).into_owned();
    let _ = writeln!(s, ".SH \"EXIT STATUS\"");
    for (code, meaning) in EXIT_STATUS {
        let _ = writeln!(s, ".TP\n{code}\n{}", roff_text(meaning));
    }
    let name = cmd.get_display_name().unwrap_or_else(|| cmd.get_name());
    let examples = examples(name);
    if !examples.is_empty() {
        let _ = writeln!(s, ".SH EXAMPLES");
        for (line, what) in examples {
            let _ = writeln!(s, ".TP\n\\fB{}\\fR\n{}", roff_text(line), roff_text(what));
        }
    }
    let mut version = Vec::new();
    man.render_version_section(&mut version)?;
    s.push_str(&String::from_utf8_lossy(&version));
    Ok(s)
}
