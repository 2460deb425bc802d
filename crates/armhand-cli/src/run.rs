//! `armhand run`: simulate, then write every output at once.

use crate::output::{csv, OutputSet};
use crate::{plot, report, scenario_file, summary, Failure, RunArgs};
use armhand::sim::{simulate, Metrics, Trajectory};

/// Runs a scenario and writes its outputs into `args.out`.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let sc = scenario_file::load(args.scenario.as_deref())?;
    let mut rec = (Metrics::for_scenario(&sc), Trajectory::for_scenario(&sc));
    let outcome = simulate(&sc, &mut rec);
    let (metrics, traj) = rec;
    let verification = if args.verify {
        Some(
            armhand::verify::verify(&sc, &outcome, &metrics, armhand::verify::DEFAULT_FACTOR)
                .map_err(|e| Failure::BadInput(e.to_string()))?,
        )
    } else {
        None
    };

    let mut set = OutputSet::default();
    set.add("run.csv", csv(&traj, args.every as usize));
    let f5 = plot::fig5(&traj, &sc)?;
    let f6 = plot::fig6(&traj, &sc)?;
    set.add("fig5.png", f5.png);
    set.add("fig5.svg", f5.svg);
    set.add("fig6.png", f6.png);
    set.add("fig6.svg", f6.svg);
    let mut names: Vec<&str> = set.names().collect();
    names.push("summary.json");
    if args.report {
        names.push(report::FILE);
    }
    let json = summary::json(&sc, &outcome, &metrics, verification.as_ref(), &names);
    // The page is made from the files' own texts, as `armhand report` reads them.
    let page = if args.report {
        let csv = std::str::from_utf8(set.get("run.csv").unwrap_or_default())
            .map_err(anyhow::Error::from)?;
        Some(report::run_report(csv, &json)?)
    } else {
        None
    };
    let table = summary::table(
        &sc,
        &outcome,
        &metrics,
        verification.as_ref(),
        &args.out.display().to_string(),
        &names,
    );
    set.add("summary.json", json);
    if let Some(page) = page {
        set.add(report::FILE, page);
    }
    set.commit(&args.out)?;

    if !args.quiet {
        print!("{table}");
    }
    if outcome.is_completed() {
        Ok(())
    } else {
        Err(Failure::Outcome(outcome.to_string()))
    }
}
