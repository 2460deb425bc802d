//! Sweeps in SIMD lanes: a sample's row and metrics do not depend on its lane width, its
//! lane-mates, how the samples are cut into blocks or the number of threads — they are the
//! scalar run's, to the bit (docs/numerics.md).

use armhand::analysis::baseline::Controller;
use armhand::analysis::compare::{self, Row};
use armhand::analysis::sweep::{OutcomeKind, SampleRow, Sweep, SweepError};
use armhand::scenario::{IntegrationMethod, Scenario, ScenarioSpec};
use armhand::simulation::Metrics;
use std::collections::BTreeSet;

fn sweep(spec: ScenarioSpec, samples: u64, seed: u64) -> Sweep {
    Sweep::new(Scenario::resolve(spec).unwrap(), Some(samples), seed).unwrap()
}

/// Every bit of a row and its metrics: `{:?}` prints each f64 so that it reads back to the
/// same double (and tells −0 from 0), which `==` on floats would not.
fn bits(r: &(SampleRow, Option<Metrics>)) -> String {
    format!("{r:?}")
}

fn scalar(sw: &Sweep) -> Vec<String> {
    (0..sw.len())
        .map(|i| bits(&sw.run_sample_metrics(i)))
        .collect()
}

fn in_lanes(sw: &Sweep, lanes: usize, cuts: &[u64]) -> Vec<String> {
    let sw = sw.clone().with_lanes(lanes).unwrap();
    let mut out = Vec::new();
    let mut edges = vec![0];
    edges.extend_from_slice(cuts);
    edges.push(sw.len());
    for w in edges.windows(2) {
        out.extend(sw.run_block(w[0]..w[1]).iter().map(bits));
    }
    out
}

fn first_difference(a: &[String], b: &[String]) -> Option<(usize, String, String)> {
    a.iter()
        .zip(b)
        .enumerate()
        .find(|(_, (x, y))| x != y)
        .map(|(i, (x, y))| (i, x.clone(), y.clone()))
}

#[test]
fn the_paper_s_set_in_lanes_is_the_scalar_run_to_the_bit() {
    // 256 samples of the paper's set over the whole horizon: completions, skipped
    // non-physical arms and runs that leave their branch, side by side in the lanes.
    let sw = sweep(ScenarioSpec::default(), 256, 11);
    let want = scalar(&sw);
    let kinds: BTreeSet<_> = (0..sw.len())
        .map(|i| sw.run_sample(i).kind.name())
        .collect();
    assert!(kinds.contains(OutcomeKind::Completed.name()), "{kinds:?}");
    assert!(
        kinds.len() >= 2,
        "only {kinds:?}: lanes must also end early"
    );
    for (lanes, cuts) in [
        (1, &[][..]),
        (2, &[1, 100][..]),
        (4, &[][..]),
        (4, &[3, 7, 130, 131][..]),
    ] {
        let got = in_lanes(&sw, lanes, cuts);
        assert_eq!(got.len(), want.len());
        if let Some((i, a, b)) = first_difference(&want, &got) {
            panic!("lanes {lanes}, cuts {cuts:?}: sample {i}\n scalar {a}\n lanes  {b}");
        }
    }
}

#[test]
fn rows_in_lanes_are_the_same_on_one_and_two_threads() {
    let mut spec = ScenarioSpec::default();
    spec.simulation.horizon = 2.0;
    spec.simulation.settle_time = 1.0;
    let sw = sweep(spec, 96, 5);
    let want: Vec<SampleRow> = (0..sw.len()).map(|i| sw.run_sample(i)).collect();
    for lanes in [1, 2, 4] {
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let sw = sw.clone().with_lanes(lanes).unwrap();
            let mut got = Vec::new();
            sw.run_ordered(&pool, 0..sw.len(), |r| {
                got.push(r);
                Ok::<(), ()>(())
            })
            .unwrap();
            assert_eq!(
                got.iter().map(|r| format!("{r:?}")).collect::<Vec<_>>(),
                want.iter().map(|r| format!("{r:?}")).collect::<Vec<_>>(),
                "lanes {lanes}, threads {threads}"
            );
        }
    }
}

/// A digital arm law (the torque held between samples, the stepper restarted at each) and
/// fixed RK4 steps (the scalar path inside a lane) are the scalar run too.
#[test]
fn held_torques_and_fixed_steps_in_lanes_are_the_scalar_run() {
    for variant in 0..2 {
        let mut spec = ScenarioSpec::default();
        spec.simulation.horizon = 1.5;
        spec.simulation.settle_time = 0.5;
        if variant == 0 {
            spec.simulation.arm_period = Some(4.0 * spec.simulation.step);
        } else {
            spec.simulation.method = IntegrationMethod::Rk4;
        }
        let sw = sweep(spec, 40, 2);
        let want = scalar(&sw);
        let got = in_lanes(&sw, 4, &[5]);
        if let Some((i, a, b)) = first_difference(&want, &got) {
            panic!("variant {variant}: sample {i}\n scalar {a}\n lanes  {b}");
        }
    }
}

/// A comparison over a sweep in lanes: every controller's run of every sample (arm rows,
/// hand rows on the arm at rest, with and without the pressure disturbance) is
/// [`Row::run`] of that sample's scenario, to the bit, whatever the width and the blocks.
#[test]
fn every_controller_in_lanes_is_its_scalar_run() {
    let sw = sweep(ScenarioSpec::default(), 40, 13);
    let want: Vec<String> = (0..sw.len())
        .map(|i| match sw.base().with_spec(sw.spec_at(i)) {
            Ok(sc) => format!(
                "{:?}",
                Controller::ALL
                    .iter()
                    .map(|&c| {
                        let r = Row::run(c, &sc, false);
                        (OutcomeKind::of(&r.outcome), r.outcome.t(), r.figures)
                    })
                    .collect::<Vec<_>>()
            ),
            Err(e) => format!("skipped {:?}", OutcomeKind::of_rejected(&e)),
        })
        .collect();
    assert!(
        want.iter().any(|w| w.starts_with("skipped")),
        "no skipped sample"
    );
    for (lanes, cuts) in [
        (1, &[][..]),
        (2, &[9][..]),
        (4, &[][..]),
        (4, &[1, 2, 23][..]),
    ] {
        let sw = sw.clone().with_lanes(lanes).unwrap();
        let mut edges = vec![0];
        edges.extend_from_slice(cuts);
        edges.push(sw.len());
        let got: Vec<String> = edges
            .windows(2)
            .flat_map(|w| compare::run_block(&sw, w[0]..w[1]))
            .map(|s| match s.skipped {
                Some(k) => format!("skipped {k:?}"),
                None => format!(
                    "{:?}",
                    s.rows
                        .iter()
                        .map(|r| (r.kind, r.t_end, r.figures))
                        .collect::<Vec<_>>()
                ),
            })
            .collect();
        if let Some((i, a, b)) = first_difference(&want, &got) {
            panic!("lanes {lanes}, cuts {cuts:?}: sample {i}\n scalar {a}\n lanes  {b}");
        }
    }
}

#[test]
fn an_unsupported_lane_width_is_refused() {
    let sw = sweep(ScenarioSpec::default(), 4, 1);
    for w in [0, 3, 8] {
        assert_eq!(sw.clone().with_lanes(w).unwrap_err(), SweepError::Lanes(w));
    }
    assert_eq!(sw.lanes(), armhand::numerics::lanes::DEFAULT_WIDTH);
}
