//! The classical baselines reproduce their textbook properties, run through the same
//! simulator as the RRCF design.

use armhand::analysis::baseline::{
    computed_torque, pd, pi_fingers, pid, Controller, Loop, PiFinger, PiTuning, PI_LAMBDA_STEPS,
};
use armhand::control::ArmSignals;
use armhand::model::finger::FingerGains;
use armhand::operators::signal::Vec2;
use armhand::operators::{CausalOperator, Operator};
use armhand::scenario::{IntegrationMethod, Scenario, ScenarioSpec};
use armhand::simulation::{simulate, Metrics, Simulator, Trajectory};

/// A regulation task: the path starts where it ends (constant joint reference, no motion),
/// under the constant disturbance torque `τ_d = bias` on both joints, with the true arm
/// 50 % heavier than the model (the reference scenario's `δ`).
fn regulation(bias: f64) -> Scenario {
    let mut spec = ScenarioSpec::default();
    spec.path.x_end = spec.path.x_start;
    spec.arm.disturbance.bias = bias;
    spec.arm.disturbance.amplitude = 0.0;
    // Fixed-step RK4: the figures below are that integrator's (round-off level at rest).
    spec.simulation.method = IntegrationMethod::Rk4;
    Scenario::resolve(spec).unwrap()
}

/// The joint error `θd − θ` at the last sample of a run of `law` on `sc` (rad).
fn final_error<L>(sc: &Scenario, law: L) -> Vec2
where
    L: Operator<Input = ArmSignals, Output = Vec2>,
{
    let mut t = Trajectory::for_scenario(sc);
    let o = Simulator::with_laws(sc, law, sc.finger_channels()).run(&mut t);
    assert!(o.is_completed(), "{o}");
    let k = t.len() - 1;
    t.q_ref[k] - t.q[k]
}

/// `max_k max_j |θd_j − θ_j|` over a run of `law` on `sc` (rad).
fn max_joint_error<L>(sc: &Scenario, law: L) -> f64
where
    L: Operator<Input = ArmSignals, Output = Vec2>,
{
    let mut t = Trajectory::for_scenario(sc);
    let o = Simulator::with_laws(sc, law, sc.finger_channels()).run(&mut t);
    assert!(o.is_completed(), "{o}");
    t.q.iter()
        .zip(&t.q_ref)
        .map(|(q, r)| (r - q).amax())
        .fold(0.0, f64::max)
}

#[test]
fn pd_regulation_error_is_the_disturbance_over_kp() {
    // At rest θ̇ = θ̈ = 0, so H = 0 and M θ̈ + H = τ + τ_d reads 0 = Kp e + τ_d:
    // e = θd − θ = −τ_d / Kp on each joint, whatever the (wrong) inertia.
    for bias in [0.5, -0.8] {
        let sc = regulation(bias);
        let kp = sc.spec().arm.kp;
        let e = final_error(&sc, pd(&sc));
        for j in 0..2 {
            let want = -bias / kp;
            assert!(
                (e[j] - want).abs() <= 1e-9 * want.abs(),
                "τ_d = {bias}: joint {}: e = {:e}, −τ_d/Kp = {want:e}",
                j + 1,
                e[j]
            );
        }
    }
}

#[test]
fn pid_removes_the_constant_disturbance_error() {
    let sc = regulation(0.5);
    let e = final_error(&sc, pid(&sc));
    assert!(e.amax() <= 1e-12, "PID: e = {e:?} rad");
    // The same run without the integral keeps −τ_d/Kp = −1.25e-3 rad.
    let e_pd = final_error(&sc, pd(&sc));
    assert!(e_pd.amax() > 1e-3);
}

/// The reference task with an exact model (true arm = model) and no disturbance torque,
/// at step `h` (s).
fn exact_model(h: f64) -> Scenario {
    let mut spec = ScenarioSpec::default();
    spec.arm.delta = [0.0; 3];
    spec.arm.disturbance.bias = 0.0;
    spec.arm.disturbance.amplitude = 0.0;
    spec.simulation.step = h;
    // The order test below is RK4's.
    spec.simulation.method = IntegrationMethod::Rk4;
    Scenario::resolve(spec).unwrap()
}

#[test]
fn computed_torque_with_an_exact_model_tracks_to_integration_accuracy() {
    // With M̂ = M, Ĥ = H and no disturbance, θ̈ = θ̈d + Kd ė + Kp e + Ki ∫e, so the error
    // obeys ë + Kd ė + Kp e + Ki ∫e = 0 from e(0) = ė(0) = 0: it is zero, and what the
    // run shows is RK4's global error, O(h⁴). At h = 1 ms, h⁴ = 1e-12 s⁴; the bound
    // 1e-9 rad allows a constant of 1000 rad/s⁴ (the run gives about 4e-11 rad). That it
    // is integration error is shown by its order: halving h divides it by about 2⁴ = 16.
    let sc = exact_model(1e-3);
    let ct = max_joint_error(&sc, computed_torque(&sc));
    assert!(ct <= 1e-9, "computed torque, exact model: {ct:e} rad");
    let half = exact_model(5e-4);
    let ct_half = max_joint_error(&half, computed_torque(&half));
    let ratio = ct / ct_half;
    assert!(
        (12.0..=20.0).contains(&ratio),
        "error {ct:e} at h, {ct_half:e} at h/2: ratio {ratio}, not fourth order"
    );
    // PD on the same run has no feedforward: its error is that of a spring Kp pulled by
    // M θ̈d, millimetres of radian, orders of magnitude above.
    let pd_err = max_joint_error(&sc, pd(&sc));
    assert!(pd_err > 1e-3, "PD: {pd_err:e} rad");
    assert!(ct < 1e-6 * pd_err, "CT {ct:e} rad, PD {pd_err:e} rad");
}

/// The error sequence of `law` around a static plant for the constant reference `r` (N)
/// and disturbance `ud` (kPa), `n` samples.
fn errors(law: &mut PiFinger, r: f64, ud: f64, n: usize) -> Vec<f64> {
    (0..n).map(|_| law.step(&(r, ud)).unwrap().error).collect()
}

const THUMB: FingerGains = FingerGains {
    positive: 0.057468,
    negative: -0.034316,
};

#[test]
fn pi_model_loop_has_the_poles_of_its_tuning_rule() {
    let (a, h) = (THUMB.positive, 1e-3);
    // λ-tuning: poles e^{−h/λ} and 0, so the error falls by e^{−h/λ} every sample.
    let lambda = PI_LAMBDA_STEPS * h;
    let q = (-h / lambda).exp();
    let tuning = PiTuning::lambda(a, h, lambda);
    assert_eq!(tuning.kp, 0.0);
    assert!((tuning.ki - (1.0 - q) / (a * h)).abs() <= 1e-12 * tuning.ki);
    let [p0, p1] = tuning.poles(a);
    assert!(p0.norm() <= 1e-15 && (p1.re - q).abs() <= 1e-15 && p1.im == 0.0);
    let e = errors(&mut PiFinger::new(tuning, THUMB), 0.3, 0.0, 200);
    assert_eq!(e[0], 0.3, "e_0 = r: the first pressure is zero");
    for k in 0..e.len() - 1 {
        assert!(
            (e[k + 1] - q * e[k]).abs() <= 1e-12 * 0.3,
            "k = {k}: e_(k+1) = {:e}, q e_k = {:e}",
            e[k + 1],
            q * e[k]
        );
    }
    // Any placed pair: the error obeys e_(k+1) = (p1 + p2) e_k − p1 p2 e_(k−1), which is
    // the characteristic polynomial (z − p1)(z − p2); here with Kp > 0.
    let (p1, p2) = (0.9, -0.3);
    let placed = PiTuning::place(a, h, p1, p2);
    assert!(placed.kp > 0.0);
    let e = errors(&mut PiFinger::new(placed, THUMB), 0.3, 0.0, 200);
    for k in 1..e.len() - 1 {
        let want = (p1 + p2) * e[k] - p1 * p2 * e[k - 1];
        assert!((e[k + 1] - want).abs() <= 1e-12 * 0.3, "k = {k}");
    }
}

#[test]
fn pi_has_zero_steady_error_to_a_constant_reference() {
    let h = 1e-3;
    let tuning = PiTuning::lambda(THUMB.positive, h, PI_LAMBDA_STEPS * h);
    let truth = THUMB.perturbed(&FingerGains {
        positive: 0.02,
        negative: 0.02,
    });
    // On the model and on the true plant (35 % more gain), without a disturbance and
    // with a constant one (integral action): after 1 s (100 λ) the error is round-off.
    for gains in [THUMB, truth] {
        for ud in [0.0, 0.02] {
            let mut law = PiFinger::new(tuning, gains);
            let e = errors(&mut law, 0.3, ud, 1000);
            assert!(
                e[999].abs() <= 1e-12,
                "gains {gains:?}, u_d = {ud}: {:e}",
                e[999]
            );
        }
    }
    // Through the simulator: a constant force reference, the scenario without its pressure
    // disturbance, the PI on the true fingers.
    let mut spec = ScenarioSpec::default();
    spec.hand.reference.peak = spec.hand.reference.preload;
    let sc = Scenario::resolve(spec).unwrap();
    let mut t = Trajectory::for_scenario(&sc);
    assert!(Controller::PiUndisturbed.run(&sc, &mut t).is_completed());
    for (i, f) in t.force.iter().enumerate() {
        let e = t.f_ref.last().unwrap() - f.last().unwrap();
        assert!(e.abs() <= 1e-12, "finger {}: {e:e} N", i + 1);
    }
    // The tuning is the rule's, per finger, on the model gains.
    for (law, f) in pi_fingers(&sc).iter().zip(&sc.spec().hand.fingers) {
        assert_eq!(law.tuning, PiTuning::lambda(f.gains[0], h, 10.0 * h));
        assert_eq!(law.plant.gains, f.truth());
    }
}

#[test]
fn every_row_of_the_comparison_runs_the_reference_scenario() {
    let sc = Scenario::paper();
    let names: Vec<&str> = Controller::ALL.iter().map(|c| c.name()).collect();
    assert_eq!(
        names,
        [
            "rrcf-arm",
            "pd",
            "pid",
            "computed-torque",
            "rrcf-hand",
            "rrcf-hand-no-disturbance",
            "pi",
            "pi-no-disturbance"
        ]
    );
    let mut rows = Vec::new();
    for c in Controller::ALL {
        let mut m = Metrics::for_scenario(&sc);
        let o = c.run(&sc, &mut m);
        assert!(o.is_completed(), "{}: {o}", c.name());
        rows.push((c, m));
    }
    let get = |c: Controller| &rows.iter().find(|(r, _)| *r == c).unwrap().1;
    // Each loop run alone gives the figures of the paper's run of both together
    // (scenario.md's): the loops do not interact.
    let mut both = Metrics::for_scenario(&sc);
    assert!(simulate(&sc, &mut both).is_completed());
    let (arm, hand) = (get(Controller::RrcfArm), get(Controller::RrcfHand));
    assert_eq!(format!("{:.4e}", arm.endpoint_error_max), "9.1913e-4");
    assert_eq!(format!("{:.4e}", hand.force_error_max_settled), "2.6497e-4");
    assert_eq!(arm.endpoint_error_max, both.endpoint_error_max);
    assert_eq!(arm.endpoint_error_rms, both.endpoint_error_rms);
    assert_eq!(arm.torque_peak, both.torque_peak);
    assert_eq!(hand.fingers, both.fingers);
    // An arm row runs no finger; a hand row's arm stays at rest.
    for (c, m) in &rows {
        match c.part() {
            Loop::Arm => assert_eq!(m.force_error_max, 0.0, "{}", c.name()),
            Loop::Hand => {
                // FK(r1(0)) − p_d(0) is round-off; the torque holds the arm at rest.
                assert!(m.endpoint_error_max <= 1e-15, "{}", c.name());
                assert!(m.torque_peak.iter().all(|t| *t <= 1e-12), "{}", c.name());
            }
        }
    }
    // Without the model, PD keeps the bias error τ_d/Kp; PID's integral removes most of
    // it; the RRCF feedforward does better than both on the 50 % heavier arm.
    let (pd_m, pid_m) = (get(Controller::Pd), get(Controller::Pid));
    assert!(pd_m.endpoint_error_rms > pid_m.endpoint_error_rms);
    assert!(pid_m.endpoint_error_max > arm.endpoint_error_max);
}

#[test]
fn a_failing_loop_does_not_end_the_other_loops_rows() {
    // A true thumb gain 0.02 N/kPa below its model: the RRCF finger loop leaves the
    // positive branch at once (the first sample's estimate is zero). The arm rows do not
    // run the hand, so they complete; the PI has no branch to leave.
    let mut spec = ScenarioSpec::default();
    spec.hand.fingers[0].delta = [-0.02, 0.02];
    let sc = Scenario::resolve(spec).unwrap();
    let mut m = Metrics::for_scenario(&sc);
    let o = Controller::RrcfHand.run(&sc, &mut m);
    assert_eq!(o.kind(), "off-branch", "{o}");
    for c in [Controller::RrcfArm, Controller::Pd, Controller::Pi] {
        let mut m = Metrics::for_scenario(&sc);
        let o = c.run(&sc, &mut m);
        assert!(o.is_completed(), "{}: {o}", c.name());
    }
}
