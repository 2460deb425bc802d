//! `check`'s branch condition predicts the sweep's off-branch runs on the same set.

use armhand::analysis::check::check_finger_branch_boundary;
use armhand::analysis::sweep::{OutcomeKind, Sweep};
use armhand::scenario::{Scenario, ScenarioSpec};

/// A sweep of the paper's set over a short horizon (the branch is left at the first update,
/// t = 1 ms) and `check` on the same scenario: every run the check predicts off-branch (the
/// first finger whose Δ_1 is below the boundary it names) ends off-branch at that finger,
/// and every other run completes.
#[test]
fn the_branch_condition_and_the_sweep_agree() {
    let mut spec = ScenarioSpec::default();
    spec.simulation.horizon = 0.05;
    spec.simulation.settle_time = 0.0;
    let sc = Scenario::resolve(spec).unwrap();
    let boundaries: Vec<Option<f64>> = (0..3)
        .map(|i| check_finger_branch_boundary(&sc, i))
        .collect();
    // The paper's set: the thumb leaves below about −0.0145, the index below about −0.019,
    // the middle finger never.
    let thumb = boundaries[0].expect("the thumb has a boundary");
    assert!((-0.0150..-0.0140).contains(&thumb), "{thumb}");
    assert!(boundaries[1].is_some() && boundaries[2].is_none());
    let report = armhand::analysis::check::check(&sc, &Default::default());
    let verdict = |i: usize| report.loops[i + 1].get("branch").unwrap().holds;
    assert!(!verdict(0) && !verdict(1) && verdict(2));

    let sweep = Sweep::new(sc, Some(600), 3).unwrap();
    let names = sweep.parameter_names();
    let col = |f: usize| {
        names
            .iter()
            .position(|n| n == &format!("hand.fingers[{f}].delta[0]"))
            .unwrap()
    };
    let (mut off, mut done) = (0, 0);
    for i in 0..sweep.len() {
        let row = sweep.run_sample(i);
        if row.kind.is_skipped() {
            continue;
        }
        let predicted = (0..3).find(|&f| boundaries[f].is_some_and(|b| row.values[col(f)] < b));
        match predicted {
            Some(f) => {
                assert_eq!(row.kind, OutcomeKind::OffBranch, "sample {i}: {row:?}");
                assert!(
                    row.detail.starts_with(&format!("finger {}:", f + 1)),
                    "{row:?}"
                );
                off += 1;
            }
            None => {
                assert_eq!(row.kind, OutcomeKind::Completed, "sample {i}: {row:?}");
                done += 1;
            }
        }
    }
    assert!(off > 30 && done > 100, "off-branch {off}, completed {done}");
}
