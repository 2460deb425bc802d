//! `armhand check`: the paper's conditions, computed from a scenario's operators.

use crate::{scenario_file, summary::PROGRAM, Failure};
use armhand::analysis::check::{
    check as run_check, check_watched, explain, CheckReport, CheckSettings, CheckWatch, Condition,
    CONDITIONS,
};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `armhand check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scenario file (TOML, `-` for standard input); without it, the embedded default scenario.
    pub scenario: Option<PathBuf>,
    /// Print the report as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Print what a condition means, in the paper's notation, and exit.
    #[arg(long, value_name = "CONDITION")]
    pub explain: Option<String>,
    /// Show each condition's items and method.
    #[arg(long, short)]
    pub verbose: bool,
    /// Print nothing (no spinner, no table): the verdict is the exit code (0 every counted
    /// condition holds, 4 one fails); errors still go to standard error.
    #[arg(long, short, conflicts_with_all = ["json", "verbose"])]
    pub quiet: bool,
    /// Seed of the sampled signals and uncertainty points.
    #[arg(long, default_value_t = CheckSettings::default().seed, allow_negative_numbers = true, value_parser = crate::args::seed)]
    pub seed: u64,
    /// Signal pairs per uncertainty point for the arm's Lipschitz estimate.
    #[arg(long, default_value_t = CheckSettings::default().pairs as u64, allow_negative_numbers = true, value_parser = crate::args::whole::<1, { armhand::analysis::check::MAX_PAIRS as u64 }>)]
    pub pairs: u64,
    /// Physical points of the arm's δ box swept to confirm its region by simulation (each
    /// true arm under the nominal input and the disturbance).
    #[arg(long, default_value_t = CheckSettings::default().region_samples as u64, allow_negative_numbers = true, value_parser = crate::args::whole::<1, { armhand::analysis::check::MAX_REGION_SAMPLES as u64 }>)]
    pub region_samples: u64,
    /// Certify the arm's condition (4) over the declared δ box instead of at the scenario's δ
    /// alone: cell by cell over a cover of the box's physical part (a box of three
    /// dimensions; else the hull of its physical corners). Minutes rather than seconds.
    #[arg(long)]
    pub certify_box: bool,
    /// The most cells of --certify-box's cover (each: two SDPs and a region proof).
    #[arg(long, value_name = "N", requires = "certify_box", default_value_t = armhand::analysis::check::DEFAULT_COVER_CELLS as u64, allow_negative_numbers = true, value_parser = crate::args::whole::<12, { armhand::analysis::check::cover::MAX_CELLS as u64 }>)]
    pub cover_cells: u64,
    /// Write the cover's figure (cover.png, cover.svg: slices of the δ box, the cells
    /// coloured by margin) into this folder (with --certify-box).
    #[arg(long, value_name = "DIR", requires = "certify_box")]
    pub plot: Option<PathBuf>,
    /// A time budget for the long stages (the certificate's SDPs, the proof of the region
    /// cell by cell; with --certify-box, minutes otherwise): past it they stop cleanly and
    /// what they would have certified is reported as estimated (listed under "not done").
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = crate::args::seconds)]
    pub budget: Option<f64>,
    /// Print the README section "What the paper claims, and what holds" for these scenario
    /// files (ignores the other options).
    #[arg(long, num_args = 1.., value_name = "SCENARIO")]
    pub markdown: Option<Vec<PathBuf>>,
}

#[derive(Serialize)]
struct JsonReport<'a> {
    program: crate::summary::Program,
    #[serde(flatten)]
    report: &'a CheckReport,
}

/// Runs `armhand check`: exit 0 when every counting condition holds, 4 when one fails.
pub fn check(args: &CheckArgs) -> Result<(), Failure> {
    if let Some(id) = &args.explain {
        return match explain(id) {
            Some(text) => {
                crate::outln!("{id}: {text}")?;
                Ok(())
            }
            None => Err(Failure::BadInput(format!(
                "unknown condition `{id}`; the conditions are: {}",
                CONDITIONS.map(|c| c.0).join(", ")
            ))),
        };
    }
    if let Some(files) = &args.markdown {
        crate::out!("{}", markdown(files)?)?;
        return Ok(());
    }
    let sc = scenario_file::load(args.scenario.as_deref())?;
    // The figure's folder is checked before the work, not after minutes of it.
    if let Some(dir) = &args.plot {
        if dir.exists() && !dir.is_dir() {
            return Err(Failure::BadInput(format!(
                "--plot {}: not a folder (it is a file; choose a folder)",
                dir.display()
            )));
        }
    }
    let settings = CheckSettings {
        seed: args.seed,
        pairs: args.pairs as usize,
        region_samples: args.region_samples as usize,
        certify_box: args.certify_box,
        cover_cells: args.cover_cells as usize,
        ..CheckSettings::default()
    };
    let watch = Watch::new(args.budget, args.quiet);
    let report = check_watched(&sc, &settings, &watch);
    if let Some(b) = &watch.bar {
        b.finish_and_clear();
    }
    if let Some(dir) = &args.plot {
        let cover = report.arm_certificate.cover.as_ref().ok_or_else(|| {
            Failure::BadInput(
                "--plot: the declared δ box is not three-dimensional, so check certifies the hull \
                 of its physical corners and there is no cover to draw"
                    .into(),
            )
        })?;
        let fig = crate::plot_cover::cover_figure(cover, cover.delta_box, &sc)?;
        let mut set = crate::output::OutputSet::default();
        set.add("cover.png", fig.png);
        set.add("cover.svg", fig.svg);
        set.commit_folder(dir, &["cover.png", "cover.svg"])?;
    }
    if args.json && !args.quiet {
        let j = JsonReport {
            program: PROGRAM,
            report: &report,
        };
        crate::outln!(
            "{}",
            serde_json::to_string_pretty(&j).map_err(anyhow::Error::from)?
        )?;
    } else if !args.quiet {
        crate::out!("{}", table(&report, args.verbose))?;
    }
    if report.all_hold {
        Ok(())
    } else {
        let counted: Vec<_> = report
            .loops
            .iter()
            .flat_map(|l| &l.conditions)
            .filter(|c| c.counts)
            .collect();
        let failing = counted.iter().filter(|c| !c.holds).count();
        Err(Failure::Fails(format!(
            "{failing} of {} conditions fail (exit {})",
            counted.len(),
            crate::EXIT_FAILS
        )))
    }
}

/// `check`'s watch: the budget's deadline, and a spinner on a terminal (stderr) naming the
/// stage and the time spent.
struct Watch {
    deadline: Option<std::time::Instant>,
    bar: Option<indicatif::ProgressBar>,
}

impl Watch {
    fn new(budget: Option<f64>, quiet: bool) -> Watch {
        use std::io::IsTerminal as _;
        let now = std::time::Instant::now();
        let deadline = budget.map(|b| now + std::time::Duration::from_secs_f64(b));
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(
                None,
                indicatif::ProgressDrawTarget::stderr(),
            );
            let budget = budget.map_or(String::new(), |b| format!(" of {b} s"));
            bar.set_style(
                indicatif::ProgressStyle::with_template(&format!(
                    "{{spinner}} check · {{elapsed_precise}}{budget} · {{msg}}"
                ))
                .expect("a valid template"),
            );
            bar.set_message("the lower bound's searches and the certificates");
            bar.enable_steady_tick(std::time::Duration::from_millis(250));
            bar
        });
        Watch { deadline, bar }
    }
}

impl CheckWatch for Watch {
    fn seconds_left(&self) -> Option<f64> {
        self.deadline.map(|d| {
            d.saturating_duration_since(std::time::Instant::now())
                .as_secs_f64()
        })
    }
    fn progress(&self, stage: &str, done: u64) {
        if let Some(b) = &self.bar {
            b.set_message(format!("{stage}: {done}"));
        }
    }
    fn stopped(&self, what: &str) {
        if let Some(b) = &self.bar {
            b.set_message(format!("budget spent: {what}"));
        }
    }
}

fn fmt_figure(c: &Condition) -> String {
    match c.figure {
        None => "—".into(),
        Some(v) => {
            let num = fmt_num(v);
            if c.unit.is_empty() {
                num
            } else {
                format!("{num} {}", unit_for(v, c.unit))
            }
        }
    }
}

/// A count unit (`solutions`, `preimages`, `corners`) in the singular for exactly one.
fn unit_for(v: f64, unit: &str) -> &str {
    match unit {
        "solutions" | "preimages" | "corners" | "samples" if v == 1.0 => &unit[..unit.len() - 1],
        u => u,
    }
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        format!("{v:.3e}")
    }
}

fn verdict(c: &Condition) -> &'static str {
    match (c.holds, c.counts) {
        (true, true) => "holds",
        (false, true) => "FAILS",
        (true, false) => "holds (shown)",
        (false, false) => "fails (shown)",
    }
}

/// The terminal tables.
/// The cover's shares and (verbose) its cells.
fn cover_table(s: &mut String, c: &armhand::analysis::check::cover::Cover, verbose: bool) {
    use armhand::analysis::check::cover::CellStatus;
    let pc = |x: f64| format!("{:.1} %", 100.0 * x);
    let _ = writeln!(
        s,
        "\narm's cover (--certify-box): {} cells over the δ box's physical part ({} of the box)",
        c.cells.len(),
        pc(c.physical_share_of_box)
    );
    let _ = writeln!(
        s,
        "  certified {}   in cells not certified {} ({} holding an arm whose own U ≥ 1)   not \
         done {}   between the cells and the boundary {}   too close to singular \
         (λ_min(M̃) < {:.3e} kg·m²) {}",
        pc(c.certified_share),
        pc(c.failed_share),
        pc(c.failed_at_an_arm_share),
        pc(c.not_done_share),
        pc(c.gap_share),
        c.resolved_inertia,
        pc(c.singular_share)
    );
    let _ = writeln!(
        s,
        "  of the arms the proof resolves: {} certified; {} SDPs, vertex runs {} made, {} reused",
        pc(c.certified_share_of_resolved),
        c.sdps,
        c.runs_made,
        c.runs_reused
    );
    if !verbose {
        return;
    }
    let _ = writeln!(
        s,
        "  {:>4} {:>8}  {:<17} {:>8} {:>10} {:>8} {:>6}  why not",
        "cell", "share", "status", "U", "inner γ", "region", "cells"
    );
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
    for (k, cell) in c.cells.iter().enumerate() {
        let status = match cell.status {
            CellStatus::Certified => "certified",
            CellStatus::Refused => "refused",
            CellStatus::BoundFails => "bound fails",
            CellStatus::InnerLoopFails => "inner loop fails",
            CellStatus::RegionFails => "region fails",
            CellStatus::NotDone => "not done",
        };
        let _ = writeln!(
            s,
            "  {:>4} {:>8}  {:<17} {:>8} {:>10} {:>8} {:>6}  {}",
            k + 1,
            format!("{:.2} %", 100.0 * cell.share),
            status,
            opt(cell.upper_bound),
            opt(cell.inner_gain),
            opt(cell.region_margin),
            cell.region_cells,
            cell.why_not.as_deref().unwrap_or("")
        );
    }
}

pub fn table(r: &CheckReport, verbose: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "armhand {} · check · scenario \"{}\"",
        PROGRAM.version, r.scenario
    );
    let mut failing = Vec::new();
    for l in &r.loops {
        let _ = writeln!(s, "\n{}", l.name);
        let _ = writeln!(
            s,
            "  {:<26} {:>22}  {:<34} verdict",
            "condition", "figure", "bound"
        );
        for c in &l.conditions {
            let _ = writeln!(
                s,
                "  {:<26} {:>22}  {:<34} {}",
                c.id,
                fmt_figure(c),
                c.bound,
                verdict(c)
            );
            if c.counts && !c.holds {
                failing.push(format!("{} {}", l.name, c.id));
            }
            if verbose {
                let _ = writeln!(s, "      {}", c.title);
                let _ = writeln!(s, "      how: {}", c.method);
                for it in &c.items {
                    let mark = match it.holds {
                        Some(true) => " ✓",
                        Some(false) => " ✗",
                        None => "",
                    };
                    let _ = write!(s, "      · {}: {}{mark}", it.label, fmt_num(it.value));
                    if let Some(n) = &it.note {
                        let _ = write!(s, " — {n}");
                    }
                    s.push('\n');
                }
            }
        }
    }
    if !r.hysteresis.is_empty() {
        let _ = writeln!(
            s,
            "\nhysteresis: condition (4) with the hysteresis, and the largest width scale ς it \
certifies (bisection on the bound) beside the largest the simulations tolerate (sweep)"
        );
        let _ = writeln!(
            s,
            "  {:<12} {:<14} {:>8} {:>9} {:>11}  {:>19} {:>12}",
            "finger", "", "ς", "figure", "certified", "ς certified", "ς simulated"
        );
        let opt = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
        for h in &r.hysteresis {
            for b in [&h.uncompensated, &h.compensated] {
                let side = if b.compensated {
                    format!("inverse ς_m={}", b.model_width_scale.unwrap_or(1.0))
                } else {
                    "uncompensated".to_string()
                };
                let range = match (b.width_scale_certified_low, b.width_scale_certified) {
                    (Some(lo), Some(hi)) => format!("[{lo:.4}, {hi:.4}]"),
                    _ => "none".to_string(),
                };
                let _ = writeln!(
                    s,
                    "  {:<12} {:<14} {:>8} {:>9.4} {:>11}  {:>19} {:>12}{}",
                    h.name,
                    side,
                    h.width_scale,
                    b.figure,
                    if b.certified { "yes" } else { "no" },
                    range,
                    opt(b.width_scale_simulated),
                    if b.consistent {
                        ""
                    } else {
                        "  (below the certified ς: the certificate is not borne out)"
                    }
                );
            }
        }
    }
    if let Some(c) = &r.arm_certificate.cover {
        cover_table(&mut s, c, verbose);
    }
    let counting = r
        .loops
        .iter()
        .flat_map(|l| &l.conditions)
        .filter(|c| c.counts)
        .count();
    if failing.is_empty() {
        let _ = writeln!(s, "\nverdict: all {counting} conditions hold");
    } else {
        let _ = writeln!(
            s,
            "\nverdict: {} of {counting} conditions fail: {}",
            failing.len(),
            failing.join(", ")
        );
    }
    if !r.not_done.is_empty() {
        let _ = writeln!(
            s,
            "\nnot done within the time budget (--budget), so estimated, not certified:"
        );
        for w in &r.not_done {
            let _ = writeln!(s, "  · {w}");
        }
    }
    let _ = writeln!(
        s,
        "(\"shown\": the paper's printed form or a figure for comparison, not part of the verdict; \
         `armhand check --explain CONDITION` says what each means; --verbose lists the figures behind each)"
    );
    s
}

/// The README section generated from `check` on the given scenario files.
pub fn markdown(files: &[PathBuf]) -> Result<String, Failure> {
    let mut s = String::new();
    s.push_str(
        "Generated by `armhand check --markdown scenarios/*.toml` (a test keeps it current). \
         Each cell: the figure `check` computed, and whether the condition holds (✓) or fails (✗); \
         *italic* rows are the paper's printed forms or figures shown for comparison, not part of \
         the verdict. `armhand check --explain CONDITION` says how each is computed.\n",
    );
    for f in files {
        let sc = scenario_file::load(Some(f))?;
        let r = run_check(&sc, &CheckSettings::default());
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "\n**`scenarios/{name}`** — scenario \"{}\": {}\n",
            r.scenario,
            if r.all_hold {
                "every condition holds"
            } else {
                "some conditions fail"
            }
        );
        let _ = write!(s, "| condition |");
        for l in &r.loops {
            let _ = write!(s, " {} |", l.name);
        }
        s.push_str("\n|---|");
        for _ in &r.loops {
            s.push_str("---|");
        }
        s.push('\n');
        for (id, _) in CONDITIONS {
            let cells: Vec<Option<&Condition>> = r.loops.iter().map(|l| l.get(id)).collect();
            let Some(first) = cells.iter().flatten().next() else {
                continue;
            };
            let label = if first.counts {
                format!("`{id}`")
            } else {
                format!("*`{id}`*")
            };
            let _ = write!(s, "| {label} |");
            for c in cells {
                match c {
                    Some(c) => {
                        let mark = if c.holds { "✓" } else { "✗" };
                        let _ = write!(s, " {} {mark} |", fmt_figure(c));
                    }
                    None => s.push_str(" — |"),
                }
            }
            s.push('\n');
        }
    }
    Ok(s)
}
