//! The `armhand` command-line tool. The library crate `armhand` computes; this crate owns
//! files, figures and the terminal.
//!
//! Exit codes: 0 success; 1 an I/O or internal failure, or a `check` condition that fails; 2 bad input (arguments, scenario
//! file), found before anything runs or is written; 3 a run that ended without reaching its
//! horizon (divergence, an algebraic loop without a unique solution, a pressure off the
//! operating branch), with its outputs written and the outcome in `summary.json`.

pub mod check_cmd;
pub mod compare_cmd;
pub mod identify_cmd;
pub mod output;
pub mod plot;
pub mod plot_compare;
pub mod plot_identify;
pub mod plot_sweep;
pub mod plot_tune;
pub mod run;
pub mod scenario_file;
pub mod summary;
pub mod sweep_cmd;
pub mod tune_cmd;

use clap::{Parser, Subcommand};
use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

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
#[command(name = "armhand", version, about, long_about = None)]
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
    /// Search the scenario's `[tune]` design parameters for the best figures over its
    /// uncertainty set, under its constraints; write tuned.toml, tune.json, tune.png/.svg.
    Tune(tune_cmd::TuneArgs),
}

/// Arguments of `armhand run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Scenario file (TOML); without it, the embedded default scenario.
    pub scenario: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Write every N-th sample to run.csv (the last sample is always written).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: u64,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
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
        Command::Tune(a) => tune_cmd::tune_cmd(&a),
        Command::Scenario { file } => {
            let sc = scenario_file::load(file.as_deref())?;
            print!("{}", scenario_file::commented_toml(sc.spec()));
            Ok(())
        }
    }
}
