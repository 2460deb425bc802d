//! `armhand run`: simulate, streaming `run.csv` into the staged output folder as the run
//! goes, then write the figures and the summary and commit the folder in one swap.
//!
//! Memory does not grow with the horizon beyond the scenario's tables: `run.csv` is written
//! sample by sample, the summary comes from the bounded [`Metrics`] recorder, and the
//! figures from at most [`MAX_PLOT_SAMPLES`] samples (every k-th, and the last).

use crate::output::{csv_header, lock_folder, Staging};
use crate::{plot, report_page, scenario_file, summary, Failure, RunArgs};
use anyhow::anyhow;
use armhand::simulation::{simulate, Metrics, Outcome, Recorder, Sample, Trajectory};
use armhand_formats::run_csv::RunColumns;
use std::io::{BufWriter, Write};

/// Most samples the figures are drawn from; a longer run is decimated (every k-th sample,
/// and the last) for the figures only.
pub const MAX_PLOT_SAMPLES: usize = 100_001;

/// The files `run` writes (`report.html` with `--report`; an old one is removed without).
pub const OUTPUTS: [&str; 9] = [
    "run.csv",
    "report.html",
    "summary.json",
    "fig5.png",
    "fig5.svg",
    "fig6.png",
    "fig6.svg",
    "hysteresis.png",
    "hysteresis.svg",
];

/// Writes `run.csv` rows as the samples come: every `every`-th sample, and the last.
struct CsvStream<W: Write> {
    w: W,
    columns: RunColumns,
    every: usize,
    pending: Option<String>,
    err: Option<std::io::Error>,
}

impl<W: Write> CsvStream<W> {
    fn row(&self, s: &Sample<'_>) -> String {
        self.columns.format_sample(s)
    }
    fn put(&mut self, text: &str) {
        if self.err.is_none() {
            if let Err(e) = self.w.write_all(text.as_bytes()) {
                self.err = Some(e);
            }
        }
    }
}

impl<W: Write> Recorder for CsvStream<W> {
    fn record(&mut self, s: &Sample<'_>) {
        let row = self.row(s);
        if s.k % self.every == 0 {
            self.pending = None;
            self.put(&row);
        } else {
            self.pending = Some(row);
        }
    }
    fn finish(&mut self, _o: &Outcome) {
        if let Some(row) = self.pending.take() {
            self.put(&row);
        }
    }
}

/// A trajectory of every `stride`-th sample and the last one.
struct Decimated {
    traj: Trajectory,
    stride: usize,
    tentative: bool,
}

impl Recorder for Decimated {
    fn record(&mut self, s: &Sample<'_>) {
        let t = &mut self.traj;
        if self.tentative {
            t.t.pop();
            t.q.pop();
            t.q_ref.pop();
            t.p.pop();
            t.p_ref.pop();
            t.e_xy.pop();
            t.tau.pop();
            t.f_ref.pop();
            for v in t.force.iter_mut().chain(t.pressure.iter_mut()) {
                v.pop();
            }
        }
        t.record(s);
        self.tentative = s.k % self.stride != 0;
    }
}

/// Runs a scenario and writes its outputs into `args.out`.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let sc = scenario_file::load(args.scenario.as_deref())?;
    let every = usize::try_from(args.every).unwrap_or(usize::MAX);
    let lock = lock_folder(&args.out)?;
    let result = write_run(args, &sc, every);
    if result.is_err() && lock.created {
        let _ = std::fs::remove_dir(&args.out);
    }
    drop(lock);
    result
}

fn write_run(
    args: &RunArgs,
    sc: &armhand::scenario::Scenario,
    every: usize,
) -> Result<(), Failure> {
    let stage = Staging::new(&args.out)?;
    let csv_path = stage.path().join("run.csv");
    let io =
        |e: std::io::Error| Failure::Other(anyhow!("cannot write {}: {e}", csv_path.display()));
    let file = std::fs::File::create(&csv_path).map_err(io)?;
    let mut w = BufWriter::with_capacity(1 << 20, file);
    let fingers = sc.spec().hand.fingers.len();
    writeln!(w, "{}", csv_header(fingers)).map_err(io)?;
    let samples = sc.samples();
    let stride = samples.div_ceil(MAX_PLOT_SAMPLES).max(1);
    let mut rec = (
        Metrics::for_scenario(sc),
        (
            Decimated {
                traj: Trajectory::with_capacity(samples / stride + 2, fingers),
                stride,
                tentative: false,
            },
            CsvStream {
                w,
                columns: RunColumns::new(fingers),
                every,
                pending: None,
                err: None,
            },
        ),
    );
    let outcome = simulate(sc, &mut rec);
    let (metrics, (dec, stream)) = rec;
    if let Some(e) = stream.err {
        return Err(io(e));
    }
    let file = stream.w.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    drop(file);
    let traj = dec.traj;
    let verification = if args.verify {
        Some(
            armhand::simulation::verify::verify(
                sc,
                &outcome,
                &metrics,
                armhand::simulation::verify::DEFAULT_FACTOR,
            )
            .map_err(|e| Failure::BadInput(e.to_string()))?,
        )
    } else {
        None
    };

    let f5 = plot::fig5(&traj, sc)?;
    let f6 = plot::fig6(&traj, sc)?;
    let mut names = vec!["run.csv"];
    for (name, bytes) in [
        ("fig5.png", f5.png.as_slice()),
        ("fig5.svg", f5.svg.as_bytes()),
        ("fig6.png", f6.png.as_slice()),
        ("fig6.svg", f6.svg.as_bytes()),
    ] {
        stage.write(name, bytes)?;
        names.push(name);
    }
    let hysteresis = crate::plot_hysteresis::hysteresis_figure(&traj, sc)?;
    if let Some(fh) = &hysteresis {
        for (name, bytes) in [
            ("hysteresis.png", fh.png.as_slice()),
            ("hysteresis.svg", fh.svg.as_bytes()),
        ] {
            stage.write(name, bytes)?;
            names.push(name);
        }
    }
    names.push("summary.json");
    if args.report {
        names.push(report_page::FILE);
    }
    let json = summary::json(sc, &outcome, &metrics, verification.as_ref(), &names);
    // The page is made from the files' own texts, as `armhand report` reads them.
    let page = if args.report {
        let csv = std::fs::read_to_string(&csv_path).map_err(io)?;
        let svg = hysteresis.as_ref().map(|f| f.svg.as_str());
        Some(report_page::run_report(&csv, &json, svg)?)
    } else {
        None
    };
    let table = summary::table(
        sc,
        &outcome,
        &metrics,
        verification.as_ref(),
        &args.out.display().to_string(),
        &names,
    );
    stage.write("summary.json", json.as_bytes())?;
    if let Some(page) = page {
        stage.write(report_page::FILE, page.as_bytes())?;
    }
    stage.commit(&OUTPUTS)?;

    if !args.quiet {
        crate::out!("{table}")?;
        if let Some(text) = hysteresis_effect(sc, &metrics) {
            crate::out!("{text}")?;
        }
    }
    if outcome.is_completed() {
        Ok(())
    } else {
        Err(Failure::Outcome(outcome.to_string()))
    }
}

/// With hysteretic true fingers, the force tracking beside the same run without their
/// hysteresis (the paper's memoryless eq. 5), per finger: the effect the hysteresis has.
fn hysteresis_effect(sc: &armhand::scenario::Scenario, with: &Metrics) -> Option<String> {
    use std::fmt::Write as _;
    let fingers = &sc.spec().hand.fingers;
    if fingers.iter().all(|f| f.hysteresis.is_none()) {
        return None;
    }
    let mut spec = sc.spec().clone();
    for f in &mut spec.hand.fingers {
        // Eq. (5): no hysteresis and no compensator (a compensator inheriting its model
        // from the hysteresis would have none).
        f.hysteresis = None;
        f.compensation = None;
    }
    let plain = sc.with_spec(spec).ok()?;
    let mut without = Metrics::for_scenario(&plain);
    let o = simulate(&plain, &mut without);
    let mut t = format!(
        "\n  hysteresis (true fingers only; the controller's model is eq. 5): |F − r2| max, \
         t ≥ {} s\n  {:<10} {:>6} {:>12} {:>16} {:>20}\n",
        with.settle_time, "finger", "plays", "width scale", "with", "without hysteresis"
    );
    for (i, f) in fingers.iter().enumerate() {
        let (plays, scale) = f
            .hysteresis
            .as_ref()
            .map_or((0, 0.0), |h| (h.thresholds.len(), h.width_scale));
        let a = with.fingers.get(i).map(|m| m.force_error_max_settled);
        let b = without.fingers.get(i).map(|m| m.force_error_max_settled);
        let cell = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.4e} N"));
        let _ = writeln!(
            t,
            "  {:<10} {:>6} {:>12} {:>16} {:>20}",
            f.name,
            plays,
            scale,
            cell(a),
            cell(b)
        );
    }
    if !o.is_completed() {
        let _ = writeln!(t, "  (without hysteresis the run ends: {o})");
    }
    let compensated: Vec<&str> = fingers
        .iter()
        .filter(|f| f.compensation.as_ref().is_some_and(|c| c.enabled))
        .map(|f| f.name.as_str())
        .collect();
    if !compensated.is_empty() {
        let _ = writeln!(
            t,
            "  (with: the PI inverse of the model's hysteresis in front of {}; without: eq. 5, no compensator)",
            compensated.join(", ")
        );
    }
    Some(t)
}
