//! The simulation's hot paths equal the composite operators they specialise: the arm law
//! `RrcfArm` (`D1(r1) + A1(e)`, with `D1(r1)` tabulated once per scenario) against
//! `C1(r1) − A1(y1)` built from `rcf::arm`'s operators, and the hand loop's one linear
//! equation (`FingerChannel`) against `A2`, `B2⁻¹`, the plant, `R`, and `T2⁻¹`, `N2` from
//! `rcf::hand`.

use armhand::control::finger_loop::FingerChannel;
use armhand::control::{ArmSignals, RrcfArm};
use armhand::model::finger::{Branch, FingerGains, ForceModel};
use armhand::operators::signal::{Jet, Vec2};
use armhand::operators::{CausalOperator, Invertible, Operator};
use armhand::rcf::arm::{ArmRcf, A1, D1};
use armhand::rcf::hand::{BranchRule, FingerRcf};
use armhand::rcf::observer::R;
use armhand::scenario::Scenario;
use proptest::prelude::*;
use std::sync::LazyLock;

/// The paper's inner loop (its model arm `D1`), built once.
static PAPER_ARM: LazyLock<ArmRcf> = LazyLock::new(|| Scenario::paper().arm_rcf());

fn vec2(bound: f64) -> impl Strategy<Value = Vec2> {
    (-bound..bound, -bound..bound).prop_map(|(a, b)| Vec2::new(a, b))
}

fn jet() -> impl Strategy<Value = Jet> {
    (vec2(3.0), vec2(5.0), vec2(20.0), vec2(2.0)).prop_map(|(w, dw, ddw, iw)| Jet {
        w,
        dw,
        ddw,
        iw,
    })
}

fn gains() -> impl Strategy<Value = Vec2> {
    (0.0..500.0f64, 0.0..500.0f64).prop_map(|(a, b)| Vec2::new(a, b))
}

/// `|a − b| ≤ 1e-12 · scale` per component.
fn close(a: Vec2, b: Vec2, scale: f64) -> bool {
    (a - b).amax() <= 1e-12 * scale.max(1.0)
}

/// What the simulator hands the law at one instant: `e = r − y`, `∫e = ∫r − ∫y`, and
/// `D1(r)` as the tabulated feedforward.
fn signals(d1: &D1, r: Jet, y: Jet) -> ArmSignals {
    let y = Jet {
        ddw: Vec2::zeros(),
        ..y
    };
    ArmSignals {
        r,
        y,
        e: Jet {
            w: r.w - y.w,
            dw: r.dw - y.dw,
            ddw: Vec2::zeros(),
            iw: r.iw - y.iw,
        },
        d1_r: d1.apply(&r),
    }
}

proptest! {
    /// `RrcfArm` = `C1(r) − A1(y)` with `C1 = T1 = A1 N1 + B1 D1` built from the operators,
    /// on the paper's model arm and random gains and jets.
    #[test]
    fn rrcf_arm_is_c1_of_r_minus_a1_of_y(
        r in jet(),
        y in jet(),
        kp in gains(),
        kd in gains(),
        ki in gains(),
    ) {
        let rcf = ArmRcf { a1: A1 { kp, kd, ki }, ..*PAPER_ARM };
        let s = signals(&rcf.d1, r, y);
        let hot = RrcfArm { a1: rcf.a1 }.apply(&s);
        let composite = rcf.c1().apply(&s.r) - rcf.a1.apply(&s.y);
        let scale = rcf.c1().apply(&s.r).amax() + rcf.a1.apply(&s.y).amax();
        prop_assert!(close(hot, composite, scale), "{hot} vs {composite}");
    }

    /// The hand loop on a declared branch, stepped through a random sequence of references
    /// and disturbances: every sample it returns satisfies the loop written with the
    /// operators, `e = r − A2(y)`, `u_p = B2⁻¹(e) − d̂`, `y = P̃2(u_p + u_d)`, and the
    /// observer then holds `d̂ = R(y) − u_p`.
    #[test]
    fn finger_channel_is_the_loop_of_the_operators(
        positive in 0.02..0.1f64,
        negative in -0.06..-0.01f64,
        dp in -0.015..0.015f64,
        dn in -0.008..0.008f64,
        beta in prop_oneof![1.2..5.0f64, 0.0..0.8f64],
        negative_branch in any::<bool>(),
        inputs in prop::collection::vec((-0.5..0.5f64, -2.0..2.0f64), 1..30),
    ) {
        let model = FingerGains { positive, negative };
        let truth = model.perturbed(&FingerGains { positive: dp, negative: dn });
        let (rule, branch) = if negative_branch {
            (BranchRule::Negative, Branch::Negative)
        } else {
            (BranchRule::Positive, Branch::Positive)
        };
        let mut ch = FingerChannel::new(model, truth, beta, rule);
        let rcf = FingerRcf { model, beta, branch };
        let (a2, b2_inverse) = (rcf.a2(), rcf.b2_inverse());
        let plant = ForceModel { gains: truth };
        let r_obs = R { model, branch: Some(branch) };
        for &(r, ud) in &inputs {
            let dhat = ch.state();
            let Ok(pt) = CausalOperator::step(&mut ch, &(r, ud)) else { break };
            let scale = 1.0 + r.abs() + ud.abs() + pt.pressure.abs() + dhat.abs();
            prop_assert!((pt.error - (r - a2.apply(&pt.force))).abs() <= 1e-12 * scale);
            let up = b2_inverse.apply(&pt.error) - dhat;
            prop_assert!((pt.pressure - up).abs() <= 1e-10 * scale, "{} vs {up}", pt.pressure);
            prop_assert_eq!(pt.actuator_pressure, pt.pressure + ud);
            let y = plant.apply(&pt.actuator_pressure);
            prop_assert!((pt.force - y).abs() <= 1e-12 * scale, "{} vs {y}", pt.force);
            prop_assert!(branch.contains(pt.actuator_pressure));
            let dnext = r_obs.apply(&pt.force) - pt.pressure;
            prop_assert!((ch.state() - dnext).abs() <= 1e-10 * scale);
        }
    }

    /// On the model with no disturbance, the first sample (`d̂ = 0`) is the tracking
    /// solution `w = T2⁻¹(C2 r)`, `u = D2(w)`, `y = N2(w)` of the Bezout operator
    /// `T2 = A2 N2 + B2 D2` on the operating branch.
    #[test]
    fn finger_channel_on_the_model_is_t2_inverse(
        positive in 0.02..0.1f64,
        negative in -0.06..-0.01f64,
        beta in prop_oneof![1.2..5.0f64, 0.0..0.8f64],
        negative_branch in any::<bool>(),
        r in 0.001..0.5f64,
    ) {
        let model = FingerGains { positive, negative };
        let (rule, branch) = if negative_branch {
            (BranchRule::Negative, Branch::Negative)
        } else {
            (BranchRule::Positive, Branch::Positive)
        };
        let mut ch = FingerChannel::new(model, model, beta, rule);
        let rcf = FingerRcf { model, beta, branch };
        let pt = CausalOperator::step(&mut ch, &(r, 0.0)).expect("the model loop is well posed");
        let w = rcf.t2_on_branch().apply_inverse(&rcf.c2().apply(&r)).expect("T2 on its branch");
        let scale = 1.0 + w.abs();
        prop_assert!((pt.pressure - rcf.d2().apply(&w)).abs() <= 1e-12 * scale, "{} vs {w}", pt.pressure);
        prop_assert!((pt.force - rcf.n2().apply(&w)).abs() <= 1e-12 * scale);
        prop_assert!((pt.force - r).abs() <= 1e-12 * (1.0 + r));
    }
}

/// The feedforward the simulator tabulates once per scenario is `D1(r1)` of the operator.
#[test]
fn tabulated_feedforward_is_d1_of_the_reference() {
    {
        let sc = Scenario::paper();
        let d1 = sc.arm_rcf().d1;
        let t = sc.tables();
        assert_eq!(t.r1.len(), t.feedforward.len());
        for (r, ff) in t.r1.iter().zip(&t.feedforward) {
            assert_eq!(*ff, d1.apply(r));
        }
    }
}
