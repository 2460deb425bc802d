//! The accuracy contract (docs/numerics.md): with the default integrator settings, every figure
//! summary.json and samples.csv report is within max(1e-6 × |value|, 1e-12) of the converged
//! solution (dopri5 at 1e-12, the reference evaluated exactly), every run.csv column within
//! 1e-6 × its largest magnitude, every outcome the same; on the default scenario, each
//! scenarios/*.toml and 64 seeded samples of the paper's set. A sweep's sample is run as the
//! sweep runs it (the base scenario's shared tables), so the contract covers `sweep`, `tune`,
//! `compare --sweep` and Python's `sweep`, which all run samples through `Sweep`.

use armhand::analysis::sweep::Sweep;
use armhand::scenario::{Scenario, ScenarioSpec};
use armhand::simulation::verify::{converged_run, metric_breaches, trajectory_breaches, Breach};
use armhand::simulation::{simulate, Metrics, Outcome, Trajectory};
use std::path::Path;

fn recorders(sc: &Scenario) -> (Metrics, Trajectory) {
    (Metrics::for_scenario(sc), Trajectory::for_scenario(sc))
}

/// The breaches of `sc`'s run (tables shared as `sc` has them) against its converged solution.
fn breaches(sc: &Scenario) -> (Outcome, Vec<Breach>) {
    let mut run = recorders(sc);
    let o = simulate(sc, &mut run);
    let mut conv = recorders(sc);
    let oc = converged_run(sc, &mut conv).expect("the converged settings are valid");
    let mut b = metric_breaches((&o, &run.0), (&oc, &conv.0));
    if b.is_empty() {
        b = trajectory_breaches(&run.1, &conv.1);
    }
    (o, b)
}

fn scenario_files() -> Vec<(String, ScenarioSpec)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut out = Vec::new();
    for sub in [dir.clone(), dir.join("sweep")] {
        let mut names: Vec<_> = std::fs::read_dir(&sub)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .collect();
        names.sort();
        for p in names {
            let text = std::fs::read_to_string(&p).unwrap();
            let spec = armhand_cli::scenario_file::parse(&text)
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            out.push((p.display().to_string(), spec));
        }
    }
    assert!(out.len() >= 5, "the shipped scenarios: {out:?}");
    out
}

#[test]
fn the_default_and_every_shipped_scenario_meet_the_contract() {
    let mut cases = vec![("the default".to_string(), ScenarioSpec::default())];
    cases.extend(scenario_files());
    for (name, spec) in cases {
        let sc = Scenario::resolve(spec).unwrap();
        let (o, b) = breaches(&sc);
        assert!(b.is_empty(), "{name} ({}): {b:#?}", o.kind());
    }
}

#[test]
fn sixty_four_samples_of_the_papers_set_meet_the_contract() {
    let sw = Sweep::new(
        Scenario::resolve(ScenarioSpec::default()).unwrap(),
        Some(64),
        7,
    )
    .unwrap();
    let mut kinds = std::collections::BTreeMap::new();
    for i in 0..sw.len() {
        let spec = sw.spec_at(i);
        // Skipped samples (non-physical arms) are not run by the sweep either.
        let Ok(sc) = sw.base().with_spec(spec) else {
            continue;
        };
        let (o, b) = breaches(&sc);
        *kinds.entry(o.kind()).or_insert(0) += 1;
        assert!(b.is_empty(), "sample {i} ({}): {b:#?}", o.kind());
    }
    // The set holds completed runs and failures both, so outcomes are compared too.
    assert!(
        kinds.len() >= 2 && kinds.values().sum::<i32>() >= 32,
        "{kinds:?}"
    );
}

/// The contract's checks can fail: a run at a loose tolerance breaks them.
#[test]
fn a_loose_tolerance_breaks_the_contract() {
    let mut spec = ScenarioSpec::default();
    spec.simulation.rtol = 1e-4;
    spec.simulation.atol = 1e-4;
    let sc = Scenario::resolve(spec).unwrap();
    let (_, b) = breaches(&sc);
    assert!(!b.is_empty());
}
