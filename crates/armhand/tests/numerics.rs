//! The error-controlled default against the fixed-step RK4 it replaces, integrator failures
//! as their own outcome, and the digital (sampled, zero-order-hold) arm law.

use armhand::operators::signal::Vec2;
use armhand::scenario::{IntegrationMethod, Scenario, ScenarioSpec};
use armhand::simulation::{simulate, Metrics, Outcome, Trajectory};

fn run(spec: ScenarioSpec) -> (Outcome, Metrics, Trajectory) {
    let sc = Scenario::resolve(spec).unwrap();
    let mut rec = (Metrics::for_scenario(&sc), Trajectory::for_scenario(&sc));
    let o = simulate(&sc, &mut rec);
    (o, rec.0, rec.1)
}

fn with_method(mut spec: ScenarioSpec, m: IntegrationMethod) -> ScenarioSpec {
    spec.simulation.method = m;
    spec
}

/// The largest difference over every column of run.csv between two trajectories.
fn largest_difference(a: &Trajectory, b: &Trajectory) -> (f64, &'static str) {
    assert_eq!(a.len(), b.len());
    let mut worst = (0.0, "");
    let mut see = |x: f64, y: f64, name: &'static str| {
        let d = (x - y).abs();
        if d > worst.0 {
            worst = (d, name);
        }
    };
    for k in 0..a.len() {
        see(a.t[k], b.t[k], "t");
        for c in 0..2 {
            see(a.q[k][c], b.q[k][c], "q");
            see(a.q_ref[k][c], b.q_ref[k][c], "q_ref");
            see(a.p[k][c], b.p[k][c], "xy");
            see(a.p_ref[k][c], b.p_ref[k][c], "xy_ref");
            see(a.tau[k][c], b.tau[k][c], "tau");
        }
        see(a.e_xy[k], b.e_xy[k], "e_xy");
        see(a.f_ref[k], b.f_ref[k], "F_ref");
        for i in 0..a.force.len() {
            see(a.force[i][k], b.force[i][k], "F");
            see(a.pressure[i][k], b.pressure[i][k], "p");
        }
    }
    worst
}

fn tightened(spec: &ScenarioSpec, tol: f64) -> ScenarioSpec {
    let mut s = spec.clone();
    s.simulation.rtol = tol;
    s.simulation.atol = tol;
    s
}

/// The default (dopri5 at 1e-9) is within 1e-6 of the converged solution (dopri5 at 1e-12)
/// in every column of run.csv, and so is RK4 in every column but the torque: RK4's own
/// error in `τ` at 1 ms is 1.7e-5 N·m (at t = 3 ms, the start-up transient), which is why
/// the default cannot agree with RK4 to 1e-6 there.
#[test]
fn the_default_agrees_with_the_converged_solution_in_every_column() {
    let spec = ScenarioSpec::default();
    assert_eq!(spec.simulation.method, IntegrationMethod::Dopri5);
    let (o5, m5, t5) = run(spec.clone());
    let (o4, m4, t4) = run(with_method(spec.clone(), IntegrationMethod::Rk4));
    let (oc, _, tc) = run(tightened(&spec, 1e-12));
    assert!(o5.is_completed() && o4.is_completed() && oc.is_completed());
    let (d, col) = largest_difference(&t5, &tc);
    assert!(d < 1e-6, "default vs converged: {d:e} in {col}");
    let (d, col) = largest_difference(&t5, &t4);
    assert_eq!(col, "tau", "default vs RK4: {d:e} in {col}");
    let (d4, col4) = largest_difference(&t4, &tc);
    assert_eq!(col4, "tau");
    assert!(
        d4 > 1e-5 && (d - d4).abs() < 1e-6,
        "RK4 vs converged {d4:e}, default vs RK4 {d:e}"
    );
    // Every other column agrees with RK4 to 1e-6.
    let mut others = t4.clone();
    others.tau = t5.tau.clone();
    let (d, col) = largest_difference(&t5, &others);
    assert!(d < 1e-6, "default vs RK4 without τ: {d:e} in {col}");
    assert!(m5.work.accepted > 0 && m5.work.rhs_evaluations >= 6 * m5.work.accepted);
    assert_eq!(m4.work.accepted, 12_000);
    assert_eq!(m4.work.rhs_evaluations, 48_000);
}

/// The figures the README prints, as it prints them.
fn printed(m: &Metrics) -> Vec<String> {
    let mut v = vec![
        format!("{:.4e}", m.endpoint_error_max),
        format!("{:.3}", m.endpoint_error_max_t),
        format!("{:.4e}", m.endpoint_error_rms),
        format!("{:.4e}", m.endpoint_error_final),
        format!("{:.4}", m.torque_peak[0]),
        format!("{:.4}", m.torque_peak[1]),
    ];
    for f in &m.fingers {
        v.push(format!("{:.4e}", f.force_error_max));
        v.push(format!("{:.4e}", f.force_error_max_settled));
        v.push(format!("{:.4}", f.pressure_min));
        v.push(format!("{:.4}", f.pressure_max));
    }
    v
}

/// The README's figures in the digits shown, with the default: all as RK4 printed them
/// except the final endpoint error, whose fifth digit was RK4's error (2.3506e-7 m); the
/// converged value, the same at 1e-9 and 1e-12, is 2.3501e-7 m.
#[test]
fn the_readme_figures_keep_their_digits() {
    let spec = ScenarioSpec::default();
    let (_, m5, _) = run(spec.clone());
    let (_, m4, _) = run(with_method(spec.clone(), IntegrationMethod::Rk4));
    let (_, mc, _) = run(tightened(&spec, 1e-12));
    let (p5, p4, pc) = (printed(&m5), printed(&m4), printed(&mc));
    assert_eq!(p5, pc, "the default prints the converged figures");
    assert_eq!(p4[3], "2.3506e-7");
    assert_eq!(p5[3], "2.3501e-7");
    for (i, (a, b)) in p5.iter().zip(&p4).enumerate() {
        if i != 3 {
            assert_eq!(a, b, "figure {i}");
        }
    }
    let readme = include_str!("../../../README.md");
    for f in [
        "9.1913e-4",
        "4.445",
        "1.9134e-4",
        "2.3501e-7",
        "1.5200e-2",
        "2.6497e-4",
    ] {
        assert!(readme.contains(f), "README shows {f}");
        assert!(p5.iter().any(|p| p == f));
    }
}

/// An integrator that cannot meet its tolerance ends the run with its own outcome, naming
/// the time, the step and the error. At 1e-15 the default scenario needs steps of about
/// 4e-5 s (0.6 ms at 1e-9, scaled by the fifth root of the ratio), so a floor of 1e-4 s
/// cannot be kept, while a floor of 1e-5 s can: that run completes.
#[test]
fn an_integrator_that_cannot_meet_its_tolerance_says_so() {
    let mut spec = ScenarioSpec::default();
    spec.simulation.rtol = 1e-15;
    spec.simulation.atol = 1e-15;
    spec.simulation.min_step = 1e-5;
    let (o, _, _) = run(spec.clone());
    assert!(o.is_completed(), "{o}");
    spec.simulation.min_step = 1e-4;
    let (o, m, _) = run(spec);
    match &o {
        Outcome::IntegratorFailure { t, step, .. } => {
            assert!(*t >= 0.0 && *t < 12.0 && *step > 0.0, "{o}");
            assert!(m.work.rejected > 0);
        }
        other => panic!("expected an integrator failure, got {other}"),
    }
    assert_eq!(o.kind(), "integrator-failure");
    assert!(o.to_string().contains("not a verdict on the system"), "{o}");
}

/// The sampled PD on the linearised arm at rest. With `τ = −Kp q − Kd q̇` held over a period
/// `T`, each mode of `M̃ q̈ = τ` (mass `μ`, an eigenvalue of `M̃(θ*)`) is a double integrator
/// under a ZOH PD, whose discrete characteristic polynomial
/// `z² − (2 − Kp T²/2μ − Kd T/μ) z + (1 − Kd T/μ + Kp T²/2μ)` has both roots inside the unit
/// circle exactly when `Kp T < 2 Kd` and `Kd T < 2 μ` (Jury). So the digital law is stable
/// for `Kd < 2 μ_min / T` and unstable past it; the continuous law is stable for every
/// positive gain. The linearisation is taken at the loaded equilibrium
/// `θ* = θd + τ_d / Kp` (the bias torque deflects the arm; `M̃` there sets the limit).
/// Past the limit the linear loop grows by about 4 % a sample until the Coriolis terms
/// bound it in a limit cycle of about 0.02 rad and 17 rad/s at `Kd = 1.02 × limit`; the
/// joint-speed limit is set to 5 rad/s so that leaving the equilibrium is a divergence,
/// while below the limit the speeds stay below 0.1 rad/s.
#[test]
fn a_sampled_pd_diverges_just_past_its_discrete_stability_limit() {
    let mut base = ScenarioSpec::default();
    base.path.x_end = base.path.x_start; // regulation at the start point
    base.arm.ki = 0.0;
    base.arm.kp = 1000.0;
    base.arm.disturbance.amplitude = 0.0; // the bias's step excites the modes
    base.simulation.horizon = 4.0;
    base.limits.max_joint_speed = 5.0;
    let period = 2e-3;
    let sc = Scenario::resolve(base.clone()).unwrap();
    let q0 = sc.tables().r1[0].w;
    let deflection = base.arm.disturbance.bias / base.arm.kp;
    let m = sc
        .arm_truth()
        .mass_matrix(&Vec2::new(q0[0] + deflection, q0[1] + deflection));
    let mu_min = m.symmetric_eigenvalues().min();
    let kd_limit = 2.0 * mu_min / period;
    assert!(base.arm.kp * period < 2.0 * kd_limit);
    let with = |kd: f64, digital: bool| {
        let mut s = base.clone();
        s.arm.kd = kd;
        s.simulation.arm_period = digital.then_some(period);
        run(s).0
    };
    let below = with(0.98 * kd_limit, true);
    assert!(below.is_completed(), "Kd = 0.98 × limit: {below}");
    let past = with(1.02 * kd_limit, true);
    assert_eq!(past.kind(), "diverged", "Kd = 1.02 × limit: {past}");
    let continuous = with(1.02 * kd_limit, false);
    assert!(continuous.is_completed(), "continuous law: {continuous}");
    // RK4 runs the same digital law to the same verdicts.
    let rk = |kd: f64| {
        let mut s = with_method(base.clone(), IntegrationMethod::Rk4);
        s.arm.kd = kd;
        s.simulation.arm_period = Some(period);
        run(s).0.kind()
    };
    assert_eq!(rk(0.98 * kd_limit), "completed");
    assert_eq!(rk(1.02 * kd_limit), "diverged");
}

/// The hand's own sample period: at `hand_period = 2 step` the hand's signals are held on
/// the odd samples, and the arm is untouched.
#[test]
fn the_hand_runs_at_its_own_period() {
    let mut spec = ScenarioSpec::default();
    spec.simulation.horizon = 1.0;
    let (_, _, a) = run(spec.clone());
    spec.simulation.hand_period = Some(2e-3);
    let (o, _, b) = run(spec);
    assert!(o.is_completed(), "{o}");
    assert_eq!(a.q, b.q);
    for k in (1..b.len()).step_by(2) {
        assert_eq!(b.force[0][k], b.force[0][k - 1]);
        assert_eq!(b.pressure[0][k], b.pressure[0][k - 1]);
    }
    assert_ne!(b.force[0][2], b.force[0][1]);
}

/// The integral gain at which the linearised inner loop stops being stable somewhere on the
/// reference path: each mode of `M̃(θ) ë + Kd ė + Kp e + Ki ∫e = 0` (mass `μ`, an eigenvalue
/// of `M̃`) has the characteristic polynomial `μ s³ + Kd s² + Kp s + Ki`, Hurwitz exactly when
/// `Kd Kp > μ Ki` (Routh). The largest `μ` fails first, so along the path the loop is
/// unstable everywhere once `Ki > Kd Kp / min_θ μ_max(M̃(θ))`.
fn routh_hurwitz_ki(spec: &ScenarioSpec) -> f64 {
    let sc = Scenario::resolve(spec.clone()).unwrap();
    let truth = sc.arm_truth();
    let mu = sc
        .tables()
        .r1
        .iter()
        .map(|r| truth.mass_matrix(&r.w).symmetric_eigenvalues().max())
        .fold(f64::INFINITY, f64::min);
    spec.arm.kd * spec.arm.kp / mu
}

/// Past the Routh–Hurwitz limit the continuous loop diverges; its divergence time is a
/// property of the system: it converges as the tolerance tightens (to the output sample),
/// and RK4 at 1 ms finds it too.
#[test]
fn a_continuous_time_divergence_converges_with_the_tolerance() {
    let mut spec = ScenarioSpec::default();
    let limit = routh_hurwitz_ki(&spec);
    spec.arm.ki = 2.0 * limit;
    let mut below = spec.clone();
    below.arm.ki = 0.5 * limit;
    assert!(run(below).0.is_completed(), "Ki = limit / 2 completes");
    let times: Vec<f64> = [1e-6, 1e-8, 1e-10, 1e-12]
        .iter()
        .map(|&tol| {
            let (o, _, _) = run(tightened(&spec, tol));
            assert_eq!(o.kind(), "diverged", "tol {tol:e}: {o}");
            o.t()
        })
        .collect();
    let last = *times.last().unwrap();
    assert!(last > 0.0 && last < 12.0);
    for (i, t) in times.iter().enumerate().skip(1) {
        assert!(
            (t - last).abs() <= 1.5e-3,
            "tolerance step {i}: {t} vs {last}"
        );
    }
    let rk = run(with_method(spec, IntegrationMethod::Rk4)).0;
    assert_eq!(rk.kind(), "diverged");
    assert!((rk.t() - last).abs() <= 5e-3, "RK4 {} vs {last}", rk.t());
    eprintln!(
        "Ki limit {limit:.1}; divergence times {times:?}; RK4 {}",
        rk.t()
    );
}

/// The digital law's period as an uncertain parameter of a sweep: values are quantised to the
/// output grid, and the sweep finds the sampled-data loop's limit between the periods.
#[test]
fn the_arm_period_can_be_swept() {
    use armhand::analysis::sweep::{OutcomeKind, Sweep};
    use armhand::scenario::uncertainty::{Method, UncertainParameter, UncertaintySpec};
    let mut spec = ScenarioSpec::default();
    spec.path.x_end = spec.path.x_start;
    spec.arm.ki = 0.0;
    spec.arm.kp = 1000.0;
    spec.arm.disturbance.amplitude = 0.0;
    spec.simulation.horizon = 2.0;
    spec.simulation.settle_time = 0.0;
    spec.limits.max_joint_speed = 5.0;
    let sc = Scenario::resolve(spec.clone()).unwrap();
    let q0 = sc.tables().r1[0].w;
    let d = spec.arm.disturbance.bias / spec.arm.kp;
    let mu = sc
        .arm_truth()
        .mass_matrix(&Vec2::new(q0[0] + d, q0[1] + d))
        .symmetric_eigenvalues()
        .min();
    // The limit Kd T < 2 μ at Kd = 100: T* = 2 μ / Kd, between 2 and 3 ms for this arm.
    spec.arm.kd = 100.0;
    let t_star = 2.0 * mu / spec.arm.kd;
    assert!(t_star > 2e-3 && t_star < 3e-3, "{t_star}");
    spec.uncertainty = UncertaintySpec {
        method: Method::Grid,
        levels: 2,
        parameters: vec![UncertainParameter {
            values: Some(vec![1e-3, 2.0004e-3, 3e-3, 4e-3]),
            interval: None,
            ..UncertainParameter::interval("simulation.arm_period", 0.0, 0.0)
        }],
        follows_hand: false,
    };
    let sweep = Sweep::new(Scenario::resolve(spec).unwrap(), None, 0).unwrap();
    let rows: Vec<_> = (0..sweep.len()).map(|i| sweep.run_sample(i)).collect();
    let kind = |p: f64| {
        rows.iter()
            .find(|r| (r.values[0] - p).abs() < 1e-6)
            .unwrap_or_else(|| panic!("period {p}: {rows:?}"))
            .kind
    };
    assert_eq!(kind(1e-3), OutcomeKind::Completed);
    assert_eq!(kind(2.0004e-3), OutcomeKind::Completed);
    assert_eq!(kind(3e-3), OutcomeKind::Diverged);
    assert_eq!(kind(4e-3), OutcomeKind::Diverged);
}

/// The error-controlled default reads `r1` and `D1(r1)` from the tables' degree-5
/// interpolation: within 1e-12 of the functions at any time (the end of the time law, where
/// the jerk jumps, included: the interpolation never reaches across it), and at a
/// tolerance of 1e-12 a run with the functions evaluated at every stage gives the same
/// figures to 1e-11 relative.
#[test]
fn the_interpolated_reference_is_the_reference() {
    use armhand::operators::Operator;
    use armhand::simulation::{ReferenceEvaluation, Simulator};
    let mut spec = ScenarioSpec::default();
    // The end of the motion between two nodes of the half-step grid.
    spec.path.t_move = 7.99987;
    let sc = Scenario::resolve(spec).unwrap();
    assert_eq!(sc.tables().breaks, vec![7.99987]);
    assert_eq!(sc.reference_evaluation(), ReferenceEvaluation::Interpolated);
    let e = sc.exact_reference();
    let mut worst: f64 = 0.0;
    let n = 200_000;
    for i in 0..=n {
        // Every part of the horizon, and densely around the break.
        let t = if i % 2 == 0 {
            12.0 * i as f64 / n as f64
        } else {
            7.99987 + 2e-3 * (i as f64 / n as f64 - 0.5)
        };
        let r = e.reference.at(t).unwrap();
        let (ri, ff) = sc.tables().interpolate(t);
        for d in [
            ri.w - r.w,
            ri.dw - r.dw,
            ri.ddw - r.ddw,
            ff - e.d1.apply(&r),
        ] {
            worst = worst.max(d.abs().max());
        }
    }
    assert!(worst < 1e-12, "interpolation off by {worst:e}");
    assert!(sc.tables().interpolation_error.largest() <= worst);

    // At a tolerance where the integration's own error is below the figures' digits, the
    // two ways of reading the reference give the same figures.
    let mut tight = sc.spec().clone();
    tight.simulation.rtol = 1e-12;
    tight.simulation.atol = 1e-12;
    let sc = sc.with_spec(tight).unwrap();
    let mut a = Metrics::for_scenario(&sc);
    let oa = Simulator::new(&sc)
        .with_reference_evaluation(ReferenceEvaluation::Interpolated)
        .run(&mut a);
    assert!(a.work.rhs_evaluations > 0);
    let mut b = Metrics::for_scenario(&sc);
    let ob = Simulator::new(&sc)
        .with_reference_evaluation(ReferenceEvaluation::Exact(e))
        .run(&mut b);
    assert!(oa.is_completed() && ob.is_completed());
    for (x, y) in [
        (a.endpoint_error_max, b.endpoint_error_max),
        (a.endpoint_error_rms, b.endpoint_error_rms),
        (a.endpoint_error_final, b.endpoint_error_final),
        (a.torque_peak[0], b.torque_peak[0]),
        (a.torque_peak[1], b.torque_peak[1]),
    ] {
        assert!((x - y).abs() < 1e-11 * (1.0 + y.abs()), "{x:e} vs {y:e}");
    }
}

/// The hot path's piecewise polynomials are the stencil interpolation they are expanded from
/// (to round-off, relative to each channel's scale), on either side of a break between two
/// nodes, at the ends and past them; at a node both are the node's value exactly.
#[test]
fn the_piecewise_polynomials_are_the_stencil_interpolation() {
    let mut spec = ScenarioSpec::default();
    spec.path.t_move = 7.99987;
    let sc = Scenario::resolve(spec).unwrap();
    let tb = sc.tables();
    let channels = |r: &armhand::operators::signal::Jet, f: &Vec2| {
        [
            r.w[0], r.w[1], r.dw[0], r.dw[1], r.ddw[0], r.ddw[1], f[0], f[1],
        ]
    };
    let mut scale = [0.0_f64; 8];
    for (r, f) in tb.r1.iter().zip(&tb.feedforward) {
        for (s, v) in scale.iter_mut().zip(channels(r, f)) {
            *s = s.max(v.abs());
        }
    }
    let n = 100_000;
    let mut worst: f64 = 0.0;
    for i in 0..=n {
        let t = match i % 3 {
            0 => 12.0005 * i as f64 / n as f64,
            1 => 7.99987 + 2e-3 * (i as f64 / n as f64 - 0.5),
            _ => 1e-3 * i as f64 / n as f64,
        };
        let (a, fa) = tb.interpolate(t);
        let (b, fb) = tb.interpolate_lagrange(t);
        for ((x, y), s) in channels(&a, &fa)
            .into_iter()
            .zip(channels(&b, &fb))
            .zip(scale)
        {
            worst = worst.max((x - y).abs() / s.max(1e-300));
        }
    }
    assert!(
        worst < 1e-13,
        "piecewise vs stencil: {worst:e} of the channel's scale"
    );
    let mut nodes = 0;
    for j in (0..tb.r1.len()).step_by(97) {
        let t = j as f64 / tb.inv_half_step;
        // Only where the time maps back onto the node exactly.
        if t * tb.inv_half_step != j as f64 {
            continue;
        }
        nodes += 1;
        let (a, fa) = tb.interpolate(t);
        assert_eq!(
            channels(&a, &fa),
            channels(&tb.r1[j], &tb.feedforward[j]),
            "node {j}"
        );
    }
    assert!(nodes > 100, "{nodes} nodes checked");
}

/// Where the tables are too coarse for the interpolation to stay within its tolerance (a
/// fast motion on a 20 ms output grid), the integrator evaluates the functions instead,
/// and says so.
#[test]
fn a_coarse_table_falls_back_to_the_functions() {
    use armhand::simulation::ReferenceEvaluation;
    let mut spec = ScenarioSpec::default();
    spec.simulation.step = 0.02;
    spec.path.t_move = 0.5;
    spec.simulation.horizon = 1.0;
    let sc = Scenario::resolve(spec).unwrap();
    let err = sc.tables().interpolation_error.largest();
    assert!(
        err > armhand::scenario::INTERPOLATION_TOLERANCE * sc.spec().simulation.atol,
        "{err:e}"
    );
    assert!(matches!(
        sc.reference_evaluation(),
        ReferenceEvaluation::Exact(_)
    ));
    let acc = armhand::simulation::summary::accuracy(&sc, &Metrics::for_scenario(&sc), None);
    assert_eq!(acc.reference, "exact");
    assert!(acc.reference_interpolation_error.is_none());
    let mut m = Metrics::for_scenario(&sc);
    assert!(simulate(&sc, &mut m).is_completed());
}

/// The disturbance's sine from the tables (angle addition from the nearest node) is `sin`
/// to round-off at any time, on the default grid and on a grid too coarse for the series.
#[test]
fn the_tabulated_disturbance_sine_is_sin() {
    for (step, frequency) in [(1e-3, 50.0), (1e-3, 127.3), (2e-2, 50.0)] {
        let mut spec = ScenarioSpec::default();
        spec.simulation.step = step;
        spec.simulation.horizon = 2.0;
        spec.arm.disturbance.frequency = frequency;
        let sc = Scenario::resolve(spec).unwrap();
        let n = 100_003;
        for i in 0..=n {
            let t = 2.0 * i as f64 / n as f64;
            let exact = (2.0 * std::f64::consts::PI * frequency * t).sin();
            let d = (sc.tables().tau_d_unit_at(t) - exact).abs();
            assert!(
                d < 1e-12,
                "f = {frequency} Hz, h = {step} s, t = {t}: off by {d:e}"
            );
        }
    }
}
