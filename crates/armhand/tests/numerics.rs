//! The error-controlled default against the fixed-step RK4 it replaces, integrator failures
//! as their own outcome, and the digital (sampled, zero-order-hold) arm law.

use armhand::scenario::{IntegrationMethod, Scenario, ScenarioSpec};
use armhand::sim::{simulate, Metrics, Outcome, Trajectory};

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

#[test]
fn the_default_agrees_with_rk4_in_every_column() {
    let spec = ScenarioSpec::default();
    assert_eq!(spec.simulation.method, IntegrationMethod::Dopri5);
    let (o5, m5, t5) = run(spec.clone());
    let (o4, m4, t4) = run(with_method(spec, IntegrationMethod::Rk4));
    assert!(o5.is_completed() && o4.is_completed());
    let (d, col) = largest_difference(&t5, &t4);
    eprintln!("dopri5 vs rk4: {d:e} in {col}; work {:?}", m5.work);
    assert!(d < 1e-6, "{d:e} in {col}");
    assert!(m5.work.accepted > 0 && m5.work.rhs_evaluations > 6 * m5.work.accepted);
    assert_eq!(m4.work.accepted, 12_000);
}

#[test]
#[ignore]
fn explore() {
    let spec = ScenarioSpec::default();
    let (_, _, t4) = run(with_method(spec.clone(), IntegrationMethod::Rk4));
    let mut s = spec.clone();
    s.simulation.rtol = 1e-12;
    s.simulation.atol = 1e-12;
    let (_, mref, tref) = run(s);
    eprintln!("ref work {:?}; rk4 vs ref {:?}", mref.work, largest_difference(&t4, &tref));
    for tol in [1e-6, 1e-7, 1e-8, 1e-9, 1e-10] {
        let mut s = spec.clone();
        s.simulation.rtol = tol;
        s.simulation.atol = tol;
        let (_, m, t) = run(s);
        let k = (0..t.len()).max_by(|&a, &b| (t.tau[a][0]-t4.tau[a][0]).abs().partial_cmp(&(t.tau[b][0]-t4.tau[b][0]).abs()).unwrap()).unwrap();
        eprintln!("tol {tol:e}: {:?} vs rk4 {:?} (tau worst at t={}) vs ref {:?}", m.work, largest_difference(&t, &t4), t.t[k], largest_difference(&t, &tref));
    }
}

#[test]
#[ignore]
fn timing() {
    for m in [IntegrationMethod::Dopri5, IntegrationMethod::Rk4] {
        let sc = Scenario::resolve(with_method(ScenarioSpec::default(), m)).unwrap();
        let t0 = std::time::Instant::now();
        for _ in 0..20 {
            let mut mm = Metrics::for_scenario(&sc);
            simulate(&sc, &mut mm);
        }
        eprintln!("{m:?}: {:?} per run", t0.elapsed() / 20);
    }
}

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

#[test]
#[ignore]
fn explore_digits() {
    let spec = ScenarioSpec::default();
    let (_, m4, _) = run(with_method(spec.clone(), IntegrationMethod::Rk4));
    eprintln!("rk4 {:?}", printed(&m4));
    for tol in [1e-7, 1e-8, 1e-9, 1e-10, 1e-12] {
        let mut s = spec.clone();
        s.simulation.rtol = tol;
        s.simulation.atol = tol;
        let (_, m, _) = run(s);
        eprintln!("{tol:e} {:?} {}", printed(&m), printed(&m) == printed(&m4));
    }
}
