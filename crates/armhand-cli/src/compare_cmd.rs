//! `armhand compare`: the paper's RRCF design and classical baselines on the same task.
//!
//! The rows are [`armhand::analysis::baseline::Controller::ALL`]: the arm controllers (RRCF, PD, PID, computed torque)
//! and the hand controllers (RRCF, PI, each with and without the pressure disturbance).
//! Each row runs its own loop alone ([`armhand::analysis::baseline::Controller::run`]): an arm controller without the
//! hand, a hand controller with the arm at rest. The runs, their figures, the skipped
//! samples and the quantiles over a sweep are [`armhand::analysis::compare`]'s; this module writes
//! and prints them. The loops do not interact in the model,
//! so these are the figures each loop has in the whole system, and one loop's failure
//! cannot end the other's rows. A row's figures are its own loop's, the other loop's cells
//! are empty, and its outcome is its own. The laws, their gains and the PI's tuning rule
//! are those of [`armhand::analysis::baseline`].
//!
//! Outputs (written together, all or none): `compare.csv` and `compare.json` (one row per
//! controller), `compare.png` / `compare.svg` (the overlays of [`crate::plot_compare`]).
//! A row whose run did not complete is a result, not a failure: the command exits 0 once
//! the outputs are written, and the row's outcome says what happened and when.
//!
//! With `--sweep`, every row runs on every sample of the scenario's uncertainty set, the
//! samples of `armhand sweep` with the same scenario, `--samples`, `--seed`, `--method`
//! and `--levels` ([`Sweep::spec_at`]; the sweep's hash is printed to match them up).
//! Then `compare.csv` has one row per controller with its outcome counts and the
//! quantiles of its loop's figures over the completed samples, `compare_samples.csv` one
//! row per sample and controller, and the picture shows each controller's distribution.

use crate::output::OutputSet;
use crate::plot_compare::{self, Curve};
use crate::summary::PROGRAM;
use crate::sweep_args::{MethodArg, TableFormat};
use crate::{scenario_file, Failure};
use anyhow::anyhow;
use armhand::analysis::baseline::Loop;
pub use armhand::analysis::compare::MAX_COMPARE_SAMPLES;
use armhand::analysis::compare::{self as lib, CompensationRow, Row, SweepRow};
use armhand::analysis::sweep::{OutcomeKind, Sweep};
use armhand::scenario::Scenario;
use armhand_formats::compare::{
    csv, headline_names, json, samples_csv, samples_table, sweep_csv, sweep_json, OUTPUTS,
    SWEEP_OUTPUTS,
};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `armhand compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Scenario file (TOML, `-` for standard input); without it, the embedded default scenario.
    pub scenario: Option<PathBuf>,
    /// Output folder for compare.csv, compare.json, compare.png, compare.svg (and, with
    /// --sweep, compare_samples.csv).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Run every controller on every sample of the scenario's uncertainty set: the samples
    /// of `armhand sweep` with the same scenario, --samples, --seed, --method, --levels.
    #[arg(long)]
    pub sweep: bool,
    /// With --sweep: the number of samples (monte-carlo, latin-hypercube; corners and grid
    /// determine their own).
    #[arg(long, requires = "sweep", allow_negative_numbers = true, value_parser = crate::args::whole::<0, { u64::MAX }>)]
    pub samples: Option<u64>,
    /// With --sweep: the base seed (default 0, as `armhand sweep`).
    #[arg(long, requires = "sweep", allow_negative_numbers = true, value_parser = crate::args::seed)]
    pub seed: Option<u64>,
    /// With --sweep: the sampling method; default: the scenario's `uncertainty.method`.
    #[arg(long, value_enum, requires = "sweep")]
    pub method: Option<MethodArg>,
    /// With --sweep: values per parameter of a grid; default: `uncertainty.levels`.
    #[arg(long, requires = "sweep", allow_negative_numbers = true, value_parser = crate::args::whole_usize::<0, { u64::MAX }>)]
    pub levels: Option<usize>,
    /// With --sweep: worker threads; default: every available core.
    #[arg(long, short = 'j', requires = "sweep", allow_negative_numbers = true, value_parser = crate::args::threads)]
    pub threads: Option<usize>,
    /// With --sweep: samples run side by side in SIMD lanes, 1, 2 or 4, as `armhand sweep
    /// --lanes`. The rows are the same to the bit whatever the width; only the time differs.
    #[arg(long, requires = "sweep", default_value_t = armhand::numerics::lanes::DEFAULT_WIDTH, allow_negative_numbers = true, value_parser = crate::args::lanes)]
    pub lanes: usize,
    /// With --sweep: format of the per-sample table, `compare_samples.csv` or
    /// `compare_samples.parquet` (the same columns, exact f64 values).
    #[arg(long, value_enum, requires = "sweep", default_value_t = TableFormat::Csv)]
    pub format: TableFormat,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `armhand compare`.
pub fn compare(args: &CompareArgs) -> Result<(), Failure> {
    let sc = scenario_file::load(args.scenario.as_deref())?;
    if args.sweep {
        return compare_sweep(args, sc);
    }
    let rows = lib::compare(&sc);
    let comp = lib::compensation_rows(&sc, false);

    let mut set = OutputSet::default();
    set.add("compare.csv", csv(&rows));
    let curves = |part: Loop| -> Vec<Curve> {
        rows.iter()
            .filter(|r| r.controller.part() == part)
            .map(|r| {
                let c = r.curves.as_ref().expect("kept by compare");
                Curve {
                    label: r.controller.label().to_string(),
                    x: c.t.clone(),
                    y: c.of_loop(part).to_vec(),
                    colour: plot_compare::colour_of(r.controller),
                }
            })
            .collect()
    };
    let title = format!(
        "RRCF and classical baselines — scenario “{}”",
        sc.spec().name
    );
    let fig = plot_compare::time_figure(&title, &curves(Loop::Arm), &curves(Loop::Hand))?;
    set.add("compare.png", fig.png);
    set.add("compare.svg", fig.svg);
    let json = json(&sc, &rows, &comp, &OUTPUTS);
    set.add("compare.json", json);
    set.commit_folder(&args.out, &OUTPUTS)?;
    if !args.quiet {
        crate::out!(
            "{}",
            table(&sc, &rows, &comp, &args.out.display().to_string())
        )?;
    }
    Ok(())
}

fn cell(v: Option<f64>, unit: &str) -> String {
    v.map_or("—".to_string(), |v| format!("{v:.4e} {unit}"))
}

/// The header line of a table of hand rows titled `title`, settled from `settle` (s).
fn hand_header(s: &mut String, title: &str, settle: f64) {
    let _ = writeln!(
        s,
        "\n  {:<26} {:>14} {:>14} {:>14} {:>11}   outcome",
        title,
        "|F − r2| max",
        format!("t ≥ {settle} s"),
        "RMS",
        "peak |p|"
    );
}

/// The table printed on the terminal.
fn table(sc: &Scenario, rows: &[Row], comp: &[CompensationRow], dir: &str) -> String {
    let spec = sc.spec();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "armhand {} · compare · scenario \"{}\" · {} at h = {} s",
        PROGRAM.version,
        spec.name,
        crate::count(sc.samples() as u128, "sample"),
        spec.simulation.step
    );
    let _ = writeln!(
        s,
        "each row runs its own loop alone: an arm controller without the hand, a hand \
controller with the arm at rest"
    );
    let _ = writeln!(
        s,
        "\n  {:<26} {:>14} {:>14} {:>11} {:>11}   outcome",
        "arm controller", "‖p − p_d‖ max", "RMS", "peak τ1", "peak τ2"
    );
    for r in rows.iter().filter(|r| r.controller.part() == Loop::Arm) {
        let f = r.figures;
        let tau = |j: usize| {
            f.torque_peak_nm
                .map_or("—".to_string(), |t| format!("{:.4} N·m", t[j]))
        };
        let _ = writeln!(
            s,
            "  {:<26} {:>14} {:>14} {:>11} {:>11}   {}",
            r.controller.name(),
            cell(f.endpoint_error_max_m, "m"),
            cell(f.endpoint_error_rms_m, "m"),
            tau(0),
            tau(1),
            r.outcome
        );
    }
    hand_header(&mut s, "hand controller", spec.simulation.settle_time);
    for r in rows.iter().filter(|r| r.controller.part() == Loop::Hand) {
        let f = r.figures;
        let _ = writeln!(
            s,
            "  {:<26} {:>14} {:>14} {:>14} {:>11}   {}",
            r.controller.name(),
            cell(f.force_error_max_n, "N"),
            cell(f.force_error_max_settled_n, "N"),
            cell(f.force_error_rms_n, "N"),
            f.pressure_peak_kpa
                .map_or("—".to_string(), |p| format!("{p:.4} kPa")),
            r.outcome
        );
    }
    if !comp.is_empty() {
        hand_header(
            &mut s,
            "hysteretic hand (RRCF)",
            spec.simulation.settle_time,
        );
        for c in comp {
            match &c.row {
                Ok(r) => {
                    let f = r.figures;
                    let _ = writeln!(
                        s,
                        "  {:<26} {:>14} {:>14} {:>14} {:>11}   {}",
                        c.name,
                        cell(f.force_error_max_n, "N"),
                        cell(f.force_error_max_settled_n, "N"),
                        cell(f.force_error_rms_n, "N"),
                        f.pressure_peak_kpa
                            .map_or("—".to_string(), |p| format!("{p:.4} kPa")),
                        r.outcome
                    );
                }
                Err(e) => {
                    let _ = writeln!(s, "  {:<26} refused: {e}", c.name);
                }
            }
        }
        let _ = writeln!(
            s,
            "  (the compensator inverts the model a_b v + H_m[v]: eq. 5 again only with Δ = 0 and \
no pressure disturbance; docs/compare.md)"
        );
    }
    let _ = writeln!(s, "\nwrote {}: {}", dir, OUTPUTS.join(", "));
    s
}

// ---------------------------------------------------------------------------------------
// Over a sweep.

/// The sweep of `armhand sweep` for these arguments (the same construction).
fn configured(args: &CompareArgs, base: Scenario) -> Result<Sweep, Failure> {
    crate::sweep_args::sweep_of(
        base,
        args.scenario.as_deref(),
        args.method,
        args.levels,
        args.samples,
        args.seed.unwrap_or(0),
    )?
    .with_lanes(args.lanes)
    .map_err(|e| Failure::BadInput(format!("--lanes: {e}")))
}

fn sweep_table(sweep: &Sweep, rows: &[SweepRow], dir: &str, outputs: &[&str]) -> String {
    let spec = sweep.base().spec();
    let settle = spec.simulation.settle_time;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "armhand {} · compare over a sweep of scenario \"{}\" · {} ({}, seed {}) · hash {:016x}",
        PROGRAM.version,
        spec.name,
        crate::count(sweep.len() as u128, "sample"),
        sweep.method_name(),
        sweep.seed(),
        sweep.hash()
    );
    let _ = writeln!(
        s,
        "each row runs its own loop alone (the arm without the hand, the hand with the arm at \
rest) on every sample; quantiles over the completed samples"
    );
    for part in [Loop::Arm, Loop::Hand] {
        let (max_name, _, unit) = headline_names(part, settle);
        let _ = writeln!(
            s,
            "\n  {:<26} {:>9} {:>7} {:>8}   {max_name}: median, 95 %, max ({unit})",
            format!("{} controller", part.name()),
            "completed",
            "failed",
            "skipped"
        );
        for r in rows.iter().filter(|r| r.controller.part() == part) {
            let q = r.error_max.map_or("—".to_string(), |q| {
                format!("{:.4e} {:.4e} {:.4e}", q.median, q.p95, q.max)
            });
            let _ = writeln!(
                s,
                "  {:<26} {:>9} {:>7} {:>8}   {q}",
                r.controller.name(),
                r.count(|k| k == OutcomeKind::Completed),
                r.count(OutcomeKind::is_failure),
                r.count(OutcomeKind::is_skipped),
            );
        }
    }
    let _ = writeln!(s, "\nwrote {}: {}", dir, outputs.join(", "));
    s
}

/// `armhand compare --sweep`.
fn compare_sweep(args: &CompareArgs, base: Scenario) -> Result<(), Failure> {
    let sweep = configured(args, base)?;
    if sweep.len() > MAX_COMPARE_SAMPLES {
        return Err(Failure::BadInput(format!(
            "compare --sweep: {} samples; at most {MAX_COMPARE_SAMPLES} are accepted (every \
             sample's figures are kept for the quantiles; use `armhand sweep` for more)",
            sweep.len()
        )));
    }
    let threads = match args.threads {
        Some(0) => return Err(Failure::BadInput("--threads must be at least 1".into())),
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Failure::Other(anyhow!("cannot start {threads} threads: {e}")))?;
    // Each sample is a function of the sweep and its index, handed over in index order:
    // the outputs do not depend on the thread count.
    let bar = crate::progress::progress_bar(sweep.len(), 0, args.quiet);
    let samples = lib::run_sweep(&sweep, &pool, |_| {
        if let Some(b) = &bar {
            b.inc(1);
        }
        Ok::<(), std::convert::Infallible>(())
    })
    .unwrap_or_else(|never| match never {});
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let rows = lib::summarise(&samples);

    let mut set = OutputSet::default();
    set.add("compare.csv", sweep_csv(&rows, sweep.len()));
    let table_file = match args.format {
        TableFormat::Csv => {
            set.add("compare_samples.csv", samples_csv(&sweep, &samples));
            "compare_samples.csv"
        }
        TableFormat::Parquet => {
            set.add(
                "compare_samples.parquet",
                crate::parquet_table::from_table(&samples_table(&sweep, &samples))
                    .map_err(Failure::Other)?,
            );
            "compare_samples.parquet"
        }
    };
    let mut outputs = SWEEP_OUTPUTS;
    outputs[1] = table_file;
    let curves = |part: Loop| -> Vec<Curve> {
        rows.iter()
            .filter(|r| r.controller.part() == part)
            .map(|r| Curve {
                label: r.controller.label().to_string(),
                x: r.maxima.clone(),
                y: Vec::new(),
                colour: plot_compare::colour_of(r.controller),
            })
            .collect()
    };
    let title = format!(
        "RRCF and classical baselines over {} ({}) — scenario “{}”",
        crate::count(sweep.len() as u128, "sample"),
        sweep.method_name(),
        sweep.base().spec().name
    );
    let fig = plot_compare::distribution_figure(&title, &curves(Loop::Arm), &curves(Loop::Hand))?;
    set.add("compare.png", fig.png);
    set.add("compare.svg", fig.svg);
    set.add("compare.json", sweep_json(&sweep, &rows, &outputs));
    // Both table formats are replaced, so that one of the other format left earlier goes.
    let mut replaced = SWEEP_OUTPUTS.to_vec();
    replaced.push("compare_samples.parquet");
    set.commit_folder(&args.out, &replaced)?;
    if !args.quiet {
        crate::out!(
            "{}",
            sweep_table(&sweep, &rows, &args.out.display().to_string(), &outputs)
        )?;
    }
    Ok(())
}
