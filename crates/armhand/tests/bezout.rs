//! The Bezout identities and the tracking condition, checked on signals by applying the
//! operators themselves.

use armhand::model::finger::{Branch, FingerGains};
use armhand::operators::signal::{Sinusoids, Vec2};
use armhand::operators::{Invertible, Operator};
use armhand::rcf::arm::{ArmRcf, TrackingInput};
use armhand::rcf::hand::FingerRcf;
use armhand::scenario::path::joint_reference;
use armhand::scenario::Scenario;
use proptest::prelude::*;

fn term() -> impl Strategy<Value = (f64, f64, f64)> {
    (-1.0..1.0f64, 0.0..20.0f64, -3.0..3.0f64)
}

fn quasi_state() -> impl Strategy<Value = Sinusoids> {
    (
        (-2.0..2.0f64, -2.0..2.0f64),
        prop::collection::vec((term(), term()), 1..4),
    )
        .prop_map(|((c1, c2), terms)| Sinusoids {
            offset: Vec2::new(c1, c2),
            terms: terms.into_iter().map(|(a, b)| [a, b]).collect(),
        })
}

proptest! {
    /// A1 N1 + B1 D1 = T1, with T1 written out as the paper's PD+I-controlled arm.
    #[test]
    fn arm_bezout_identity_holds_on_random_quasi_states(w in quasi_state(), t in 0.0..12.0f64) {
        let sc = Scenario::paper();
        let rcf = sc.arm_rcf();
        let (z, a) = (sc.arm_model(), rcf.a1);
        let j = w.jet(t);
        let built = rcf.t1().apply(&j);
        let direct = z.mass_matrix(&j.w) * j.ddw + z.coriolis(&j.w, &j.dw)
            + a.kd.component_mul(&j.dw) + a.kp.component_mul(&j.w) + a.ki.component_mul(&j.iw);
        prop_assert!((built - direct).norm() <= 1e-12 * (1.0 + direct.norm()), "{built} vs {direct}");
    }

    /// A2 N2 + B2 D2 = a_b w on the operating branch, for every finger and both branches.
    #[test]
    fn hand_bezout_identity_holds_on_the_branch(w in 0.0..50.0f64, beta in 0.1..3.0f64, finger in 0usize..3) {
        prop_assume!((beta - 1.0).abs() > 1e-3);
        let g = Scenario::paper().spec().hand.fingers[finger].model();
        for (branch, w) in [(Branch::Positive, w), (Branch::Negative, -w)] {
            let rcf = FingerRcf { model: g, beta, branch };
            let lhs = rcf.t2().apply(&w);
            let rhs = g.on(branch) * w;
            prop_assert!((lhs - rhs).abs() <= 1e-13 * (1.0 + rhs.abs()), "{lhs} vs {rhs}");
        }
    }
}

#[test]
fn hand_bezout_identity_fails_off_the_branch() {
    // The identity is a statement on W_b; eq. (7)'s N2 switches gain on the other branch.
    let g = FingerGains {
        positive: 0.057468,
        negative: -0.034316,
    };
    let rcf = FingerRcf {
        model: g,
        beta: 2.5,
        branch: Branch::Positive,
    };
    let w = -3.0;
    assert!((rcf.t2().apply(&w) - g.positive * w).abs() > 1e-2);
}

#[test]
fn arm_tracking_condition_holds_on_the_model() {
    // N1 T1⁻¹ C1 (r1) = r1: C1 applied to the joint reference, inverted through T1 by
    // integrating the model closed loop, returns the reference.
    let sc = Scenario::paper();
    let rcf: ArmRcf = sc.arm_rcf();
    let (links, path) = (sc.links(), sc.path());
    let r = |t: f64| joint_reference(&links, &path, t).unwrap();
    let input = TrackingInput {
        rcf: &rcf,
        reference: r,
    };
    let (h, n) = (sc.step(), sc.steps());
    let r0 = r(0.0);
    let w = rcf.t1_inverse(&input, r0.w, r0.dw, h, n);
    let worst = w
        .iter()
        .enumerate()
        .map(|(k, wk)| (wk - r(k as f64 * h).w).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |N1 T1⁻¹ C1 r1 − r1| = {worst:e} rad");

    // On the true plant the identity does not hold: the same operators with Z̃ in D1 give a
    // visibly different quasi-state.
    let true_rcf = ArmRcf {
        d1: armhand::rcf::arm::D1 {
            model: sc.arm_truth(),
        },
        ..rcf
    };
    let wt = true_rcf.t1_inverse(&input, r0.w, r0.dw, h, n);
    let off = wt
        .iter()
        .enumerate()
        .map(|(k, wk)| (wk - r(k as f64 * h).w).norm())
        .fold(0.0, f64::max);
    assert!(off > 1e-4, "true-plant residual {off:e} rad");
}

#[test]
fn hand_tracking_condition_holds_on_the_model() {
    // N2 T2⁻¹ C2 = I on the branch: for every reference force in the scenario's range.
    let sc = Scenario::paper();
    for f in &sc.spec().hand.fingers {
        let rcf = FingerRcf {
            model: f.model(),
            beta: sc.spec().hand.beta,
            branch: Branch::Positive,
        };
        let t2 = rcf.t2_on_branch();
        for &r in &sc.tables().r2 {
            let y = rcf
                .n2()
                .apply(&t2.apply_inverse(&rcf.c2().apply(&r)).unwrap());
            assert!((y - r).abs() <= 1e-15 * (1.0 + r), "{y} vs {r}");
        }
        // With the true gains in N2 it does not hold.
        let truth = FingerRcf {
            model: f.truth(),
            ..rcf
        };
        let w = t2.apply_inverse(&0.3).unwrap();
        assert!((truth.n2().apply(&w) - 0.3).abs() > 1e-2);
    }
}
