//! Sweeps across the uncertainty set: determinism across threads and shards, skipped
//! non-physical samples, reports of sweeps that fail, bad settings.

use armhand::analysis::sweep::sampling::SamplingError;
use armhand::analysis::sweep::{
    Aggregate, OutcomeKind, SampleMetrics, SampleRow, Shard, Sweep, SweepError,
};
use armhand::scenario::uncertainty::{Method, UncertainParameter};
use armhand::scenario::{Scenario, ScenarioSpec};
use armhand::simulation::{simulate, Metrics};

/// The paper's scenario and uncertainty set on a short horizon (the set, and which of its
/// samples are physical, do not depend on the horizon).
fn short(horizon: f64) -> ScenarioSpec {
    let mut s = ScenarioSpec::default();
    s.simulation.horizon = horizon;
    s.simulation.settle_time = s.simulation.settle_time.min(horizon / 2.0);
    s
}

fn sweep(spec: ScenarioSpec, samples: Option<u64>, seed: u64) -> Sweep {
    Sweep::new(Scenario::resolve(spec).unwrap(), samples, seed).unwrap()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

fn rows(sw: &Sweep, threads: usize, range: std::ops::Range<u64>) -> Vec<SampleRow> {
    let mut out = Vec::new();
    sw.run_ordered(&pool(threads), range, |r| {
        out.push(r);
        Ok::<(), ()>(())
    })
    .unwrap();
    out
}

#[test]
fn rows_are_the_same_on_one_and_two_threads_and_in_index_order() {
    let sw = sweep(short(1.0), Some(60), 3);
    let one = rows(&sw, 1, 0..60);
    let two = rows(&sw, 2, 0..60);
    assert_eq!(one, two);
    assert!(one.iter().enumerate().all(|(i, r)| r.index == i as u64));
    // Some of the paper's set completes, some is skipped as non-physical.
    assert!(one.iter().any(|r| r.kind == OutcomeKind::Completed));
    assert!(one.iter().any(|r| r.kind == OutcomeKind::NonPhysical));
}

#[test]
fn a_sweep_runs_on_the_callers_pool_the_same_rows_in_order() {
    let sw = sweep(short(0.5), Some(24), 5);
    let alone: Vec<SampleRow> = (0..24).map(|i| sw.run_sample(i)).collect();
    let collect = || {
        let mut out = Vec::new();
        sw.run_ordered_current(0..24, |r| {
            out.push(r);
            Ok::<(), ()>(())
        })
        .unwrap();
        out
    };
    // Inside `install` of a pool of one thread (the caller is that thread: it must run the
    // samples itself) and of two threads, and outside any pool (rayon's global pool).
    assert_eq!(pool(1).install(collect), alone);
    assert_eq!(pool(2).install(collect), alone);
    assert_eq!(collect(), alone);
    // The pool given, called from inside another pool.
    assert_eq!(pool(1).install(|| rows(&sw, 2, 0..24)), alone);

    // A sink error stops the sweep and is returned; nothing after it is handed over.
    let mut seen = Vec::new();
    let r = pool(2).install(|| {
        sw.run_ordered_current(0..24, |row| {
            seen.push(row.index);
            if row.index == 6 {
                Err(row.index)
            } else {
                Ok(())
            }
        })
    });
    assert_eq!(r, Err(6));
    assert_eq!(seen, (0..=6).collect::<Vec<u64>>());
}

#[test]
fn shards_are_disjoint_parts_whose_rows_make_the_whole_sweep() {
    for method in [Method::MonteCarlo, Method::LatinHypercube] {
        let mut spec = short(0.5);
        spec.uncertainty.method = method;
        let sw = sweep(spec, Some(50), 11);
        let whole = rows(&sw, 2, 0..50);
        let mut joined = Vec::new();
        for k in 1..=4 {
            joined.extend(rows(&sw, 1, Shard::new(k, 4).unwrap().range(sw.len())));
        }
        assert_eq!(whole, joined, "{method:?}");
    }
}

#[test]
fn a_sample_is_a_function_of_the_seed_and_its_index_alone() {
    let a = sweep(short(0.5), Some(1000), 5);
    let b = sweep(short(0.5), Some(1000), 5);
    let c = sweep(short(0.5), Some(1000), 6);
    assert_eq!(a.point(123), b.point(123));
    assert_eq!(a.run_sample(123), b.run_sample(123));
    assert_ne!(a.point(123), c.point(123));
    assert_eq!(a.hash(), b.hash());
    assert_ne!(a.hash(), c.hash());
    assert_ne!(a.hash(), sweep(short(0.5), Some(999), 5).hash());
    assert_ne!(a.hash(), sweep(short(1.0), Some(1000), 5).hash());
}

#[test]
fn a_sample_rerun_alone_from_its_scenario_gives_the_same_metrics() {
    let sw = sweep(short(2.0), Some(40), 1);
    let i = (0..40)
        .find(|&i| sw.run_sample(i).kind == OutcomeKind::Completed)
        .unwrap();
    let row = sw.run_sample(i);
    let sc = Scenario::resolve(sw.spec_at(i)).unwrap();
    let shared = sw.base().with_spec(sw.spec_at(i)).unwrap();
    assert!(
        shared.shares_tables_with(sw.base()),
        "per-sweep tables are reused"
    );
    assert_eq!(sc.tables(), shared.tables());
    let mut m = Metrics::for_scenario(&sc);
    assert!(simulate(&sc, &mut m).is_completed());
    assert_eq!(SampleMetrics::from_metrics(&m, sc.step()), row.metrics);
}

#[test]
fn the_corners_of_the_paper_box_skip_the_four_non_physical_arm_corners() {
    let mut spec = short(0.2);
    spec.uncertainty.method = Method::Corners;
    let sw = sweep(spec, None, 0);
    assert_eq!(sw.len(), 512);
    let all = rows(&sw, 2, 0..512);
    let skipped: Vec<&SampleRow> = all
        .iter()
        .filter(|r| r.kind == OutcomeKind::NonPhysical)
        .collect();
    assert_eq!(skipped.len(), 256);
    let mut arms: Vec<[i8; 3]> = skipped
        .iter()
        .map(|r| [0, 1, 2].map(|j| r.values[j].signum() as i8))
        .collect();
    arms.sort();
    arms.dedup();
    assert_eq!(
        arms,
        vec![[-1, -1, 1], [-1, 1, -1], [-1, 1, 1], [1, 1, -1]],
        "findings §4: these four arm corners violate Z3 (Z1 − Z3) > Z2² or Z1 > 2 Z2"
    );
    assert!(skipped
        .iter()
        .all(|r| r.metrics.is_none() && r.t.is_none() && r.detail.starts_with("violates")));
    let mut agg = Aggregate::new();
    all.iter().for_each(|r| agg.push(r));
    let rep = agg.finish();
    assert_eq!(rep.count(OutcomeKind::NonPhysical), 256);
    assert_eq!(rep.total, 512);
}

#[test]
fn a_sweep_whose_every_run_fails_still_has_a_full_report() {
    let mut spec = short(0.5);
    spec.limits.max_joint_speed = 1e-9;
    let sw = sweep(spec, Some(12), 0);
    let all = rows(&sw, 2, 0..12);
    let mut agg = Aggregate::new();
    all.iter().for_each(|r| agg.push(r));
    let rep = agg.finish();
    assert_eq!(rep.total, 12);
    assert_eq!(
        rep.count(OutcomeKind::Diverged) + rep.count(OutcomeKind::NonPhysical),
        12
    );
    assert!(rep.count(OutcomeKind::Diverged) > 0);
    assert_eq!(rep.counts.len(), OutcomeKind::ALL.len());
    assert!(rep.endpoint_error_max.is_none() && rep.force_error_max_settled.is_none());
    let worst = rep.worst().unwrap();
    assert_eq!(worst.kind, OutcomeKind::Diverged);
    assert_eq!(
        Some(worst.index),
        all.iter()
            .find(|r| r.kind == OutcomeKind::Diverged)
            .map(|r| r.index)
    );
    assert!(worst.detail.contains("theta_dot"), "{}", worst.detail);
}

/// The library's sample-count errors name no command-line flag (`--samples`): the CLI and
/// the Python package add their own words for the option.
#[test]
fn sample_count_errors_name_no_flag() {
    let mut spec = ScenarioSpec::default();
    spec.uncertainty.method = Method::Corners;
    let corners = Scenario::resolve(spec).unwrap();
    let errors = [
        Sweep::new(Scenario::paper(), Some(0), 0).unwrap_err(),
        Sweep::new(Scenario::paper(), None, 0).unwrap_err(),
        Sweep::new(Scenario::paper(), Some(u64::MAX), 0).unwrap_err(),
        Sweep::new(corners, Some(100), 0).unwrap_err(),
    ];
    for e in errors {
        let text = e.to_string();
        assert!(!text.contains("--"), "{text}");
        assert!(text.contains("sample"), "{text}");
    }
}

#[test]
fn bad_settings_are_errors_naming_the_setting() {
    let base = || Scenario::paper();
    assert!(matches!(
        Sweep::new(base(), Some(0), 0),
        Err(SweepError::Sampling(SamplingError::NoSamples { .. }))
    ));
    assert!(matches!(
        Sweep::new(base(), None, 0),
        Err(SweepError::Sampling(SamplingError::NoSamples { .. }))
    ));
    let mut spec = ScenarioSpec::default();
    spec.uncertainty.method = Method::Corners;
    let e = Sweep::new(Scenario::resolve(spec).unwrap(), Some(100), 0).unwrap_err();
    assert!(e.to_string().contains("exactly 512 samples"), "{e}");
    let mut spec = ScenarioSpec::default();
    spec.uncertainty
        .parameters
        .push(UncertainParameter::interval("arm.kp", -10.0, 10.0));
    // Refused by the one validation every command calls, before any sweep is made.
    let e = Scenario::resolve(spec).unwrap_err().to_string();
    assert!(e.contains("uncertainty.parameters[9]"), "{e}");
    assert!(e.contains("reaches -10.0") && e.contains("`arm.kp`"), "{e}");
    let mut spec = ScenarioSpec::default();
    spec.uncertainty.parameters[0].interval = Some([0.3, 0.3]);
    let e = Scenario::resolve(spec).unwrap_err();
    assert!(e.to_string().contains("needs finite lo < hi"), "{e}");
}
