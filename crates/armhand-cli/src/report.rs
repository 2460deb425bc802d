//! `armhand report DIR` and `armhand run --report`: one self-contained interactive page,
//! `report.html`, with the arm's animation, interactive plots of every `run.csv` signal,
//! the scenario, the outcome and, when given, `check`'s, `compare`'s and a sweep's results.
//!
//! The page holds all its script, style and data inline: the plotting library (uPlot,
//! vendored under `assets/uplot/` with its licence), the page's own script and style
//! (`assets/report/`), and the data as JSON with the signals as base64 little-endian f64
//! (exact, so a readout equals `run.csv`'s value). What the files hold is read by
//! [`crate::report_files`] alone.

use crate::output::OutputSet;
use crate::report_files;
use crate::report_page::{html, FILE};
use crate::Failure;
use armhand::analysis::check::{check as run_check, CheckSettings};
use armhand::scenario::Scenario;
use armhand_formats::compare as compare_files;
use std::path::PathBuf;

/// Arguments of `armhand report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// A folder written by `armhand run` (its run.csv and summary.json); report.html is
    /// written into it.
    pub dir: PathBuf,
    /// Compute `check` on the run's scenario and show its table (without this flag, a
    /// check.json in the folder, from `armhand check --json > DIR/check.json`, is shown,
    /// with the cover's shares, cells and figure when it is `check --certify-box`'s).
    #[arg(long)]
    pub check: bool,
    /// Run `compare`'s controllers on the run's scenario and overlay their curves (without
    /// this flag, a compare.json in the folder is shown as a table).
    #[arg(long)]
    pub compare: bool,
    /// A sweep's output folder: its histograms and the worst sample's rerun command.
    #[arg(long, value_name = "SWEEP_DIR")]
    pub sweep: Option<PathBuf>,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `armhand report`.
pub fn report(args: &ReportArgs) -> Result<(), Failure> {
    let dir = &args.dir;
    // The folder's lock from the first read to the swap: a `run` replacing the folder
    // meanwhile is refused (or this is), so the page never mixes two runs.
    report_files::folder(dir)?;
    let _lock = crate::output::lock_folder(dir)?;
    let csv = report_files::read_text(dir, "run.csv")?;
    let summary = report_files::read_text(dir, "summary.json")?;
    let mut page = report_files::run_page(&csv, &summary, Some(dir))?;
    page.hysteresis_svg = report_files::hysteresis_file(dir)?;
    let needs_scenario = args.check || args.compare;
    let sc = if needs_scenario {
        let spec = report_files::run_spec(&summary, Some(dir))?;
        Some(Scenario::resolve(spec).map_err(|e| {
            Failure::BadInput(format!(
                "{}: invalid scenario: {e}",
                dir.join("summary.json").display()
            ))
        })?)
    } else {
        None
    };

    if let Some(sc) = sc.as_ref().filter(|_| args.check) {
        let spin =
            crate::progress::spinner(args.quiet, "report · check (the searches and certificates)");
        let r = run_check(sc, &CheckSettings::default());
        if let Some(s) = spin {
            s.finish_and_clear();
        }
        let v = serde_json::to_value(&r).map_err(anyhow::Error::from)?;
        page.check = Some(report_files::check_data(
            &v,
            "computed by `armhand report --check` (default settings)",
        )?);
    } else if dir.join("check.json").exists() {
        let text = report_files::read_text(dir, "check.json")?;
        let v = serde_json::from_str(&text).map_err(|e| {
            Failure::BadInput(format!(
                "{}: not valid JSON: {e}",
                dir.join("check.json").display()
            ))
        })?;
        page.check = Some(report_files::check_data(&v, "check.json")?);
        // The cover of `check --certify-box`: its figure, drawn over the run's scenario
        // (the boundaries of its physical and resolved arms) as `check --plot` draws it.
        if let Some(cover) = report_files::cover_of(&v, "check.json")? {
            let resolved;
            let sc = match sc.as_ref() {
                Some(sc) => sc,
                None => {
                    let spec = report_files::run_spec(&summary, Some(dir))?;
                    resolved = Scenario::resolve(spec).map_err(|e| {
                        Failure::BadInput(format!(
                            "{}: invalid scenario: {e}",
                            dir.join("summary.json").display()
                        ))
                    })?;
                    &resolved
                }
            };
            let fig = crate::plot_cover::cover_figure(&cover, cover.delta_box, sc)?;
            if let Some(c) = page.check.as_mut().and_then(|c| c.cover.as_mut()) {
                c.svg = Some(report_files::cover_image(&fig.svg));
            }
        }
    }

    if let Some(sc) = sc.as_ref().filter(|_| args.compare) {
        let (json, curves) = overlay(sc);
        let v = serde_json::from_str(&json).map_err(anyhow::Error::from)?;
        let mut data = report_files::compare_data(&v, "computed by `armhand report --compare`")?;
        data.curves = Some(report_files::compare_curves(&page, &curves));
        page.compare = Some(data);
    } else if dir.join("compare.json").exists() {
        let text = report_files::read_text(dir, "compare.json")?;
        let v = serde_json::from_str(&text).map_err(|e| {
            Failure::BadInput(format!(
                "{}: not valid JSON: {e}",
                dir.join("compare.json").display()
            ))
        })?;
        page.compare = Some(report_files::compare_data(&v, "compare.json")?);
    }

    if let Some(sw) = &args.sweep {
        // The sweep's folder is read under its lock too (unless it is the run's folder).
        report_files::folder(sw)?;
        let same = std::fs::canonicalize(sw).ok() == std::fs::canonicalize(dir).ok();
        let _sweep_lock = if same {
            None
        } else {
            Some(crate::output::lock_folder(sw)?)
        };
        page.sweep = Some(report_files::sweep_data(sw)?);
    }

    let mut set = OutputSet::default();
    set.add(FILE, html(&page));
    // The run folder's other files stay; report.html is swapped in with them, all or none,
    // under the folder's lock.
    set.commit_locked(dir, &[FILE])?;
    if !args.quiet {
        crate::outln!("wrote {}", dir.join(FILE).display())?;
    }
    Ok(())
}

/// A single comparison for `armhand report --compare`: `compare.json`'s text and each
/// row's curve (label, loop, time, and the endpoint error for an arm row or the largest
/// force error over the fingers for a hand row), from the same runs `compare` makes.
fn overlay(sc: &Scenario) -> (String, Vec<report_files::OverlayCurve>) {
    let rows = armhand::analysis::compare::compare(sc);
    let json = compare_files::json(
        sc,
        &rows,
        &armhand::analysis::compare::compensation_rows(sc, false),
        &compare_files::OUTPUTS,
    );
    let curves = rows
        .into_iter()
        .map(|r| {
            let part = r.controller.part();
            let c = r.curves.expect("kept by compare");
            report_files::OverlayCurve {
                label: r.controller.label().to_string(),
                part: part.name().to_string(),
                y: c.of_loop(part).to_vec(),
                t: c.t,
            }
        })
        .collect();
    (json, curves)
}
