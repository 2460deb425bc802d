//! An embedder's own joint reference and initial state: the default is unchanged when the
//! paper's reference is supplied explicitly, another reference is tracked and tabulated
//! like the paper's, a reference that gives no finite value is refused naming the time, and
//! a run can start away from the reference.

use armhand::model::kinematics::Links;
use armhand::operators::signal::{Jet, Vec2};
use armhand::scenario::path::{JointReference, ReferenceError, TanhReference};
use armhand::scenario::{IntegrationMethod, Scenario, ScenarioError, ScenarioSpec};
use armhand::simulation::{simulate, ArmState, Metrics, Simulator, Trajectory};
use std::sync::Arc;

fn run(sc: &Scenario) -> (armhand::simulation::Outcome, Metrics, Trajectory) {
    let mut rec = (Metrics::for_scenario(sc), Trajectory::for_scenario(sc));
    let o = simulate(sc, &mut rec);
    (o, rec.0, rec.1)
}

/// Joint-space sines about a posture: `θd = θ0 + A sin(ω t)`.
#[derive(Debug)]
struct Sines {
    theta0: Vec2,
    amplitude: Vec2,
    omega: f64,
}

impl JointReference for Sines {
    fn at(&self, t: f64) -> Result<Jet, ReferenceError> {
        let (s, c) = (self.omega * t).sin_cos();
        let w = self.omega;
        Ok(Jet::new(
            self.theta0 + self.amplitude * s,
            self.amplitude * (w * c),
            self.amplitude * (-w * w * s),
            Vec2::zeros(),
        ))
    }
}

#[test]
fn the_paper_reference_supplied_is_the_default_bit_for_bit() {
    for method in [IntegrationMethod::Dopri5, IntegrationMethod::Rk4] {
        let mut spec = ScenarioSpec::default();
        spec.simulation.method = method;
        let default = Scenario::resolve(spec.clone()).unwrap();
        let supplied = Scenario::resolve_with_reference(
            spec,
            Arc::new(TanhReference {
                links: default.links(),
                path: default.path(),
            }),
        )
        .unwrap();
        assert!(supplied.has_supplied_reference() && !default.has_supplied_reference());
        assert_eq!(default.tables(), supplied.tables());
        let (oa, ma, ta) = run(&default);
        let (ob, mb, tb) = run(&supplied);
        assert_eq!(oa, ob);
        assert_eq!(ma, mb);
        assert_eq!(ta.q, tb.q);
        assert_eq!(ta.tau, tb.tau);
        assert_eq!(ta.p_ref, tb.p_ref);
    }
}

#[test]
fn another_reference_is_tracked_and_kept_by_with_spec() {
    let mut spec = ScenarioSpec::default();
    spec.simulation.horizon = 3.0;
    let reference = Arc::new(Sines {
        theta0: Vec2::new(0.4, 1.6),
        amplitude: Vec2::new(0.1, -0.2),
        omega: 2.0,
    });
    let sc = Scenario::resolve_with_reference(spec.clone(), reference.clone()).unwrap();
    assert!(sc.tables().breaks.is_empty());
    // The tables hold the reference, and the desired endpoint is its forward kinematics.
    let links: Links = sc.links();
    let r = reference.at(1.25).unwrap();
    assert_eq!(sc.tables().r1[2500].w, r.w);
    assert_eq!(sc.tables().p_ref[1250], links.forward(&r.w));
    let (o, m, t) = run(&sc);
    assert!(o.is_completed(), "{o}");
    // θ(0) = r1(0) at rest while θ̇d(0) = A ω: a start-up transient, then tracking to the
    // disturbance's millimetre.
    assert!(t.q[0] == reference.at(0.0).unwrap().w);
    assert!(m.endpoint_error_final < 1e-3, "{}", m.endpoint_error_final);
    // RK4 on the same tables finds the same run.
    let mut s4 = spec.clone();
    s4.simulation.method = IntegrationMethod::Rk4;
    let sc4 = sc.with_spec(s4).unwrap();
    assert!(sc4.has_supplied_reference() && sc4.shares_tables_with(&sc));
    let (_, m4, _) = run(&sc4);
    assert!((m4.endpoint_error_max - m.endpoint_error_max).abs() < 1e-8);
    // A spec that needs new tables keeps the supplied reference.
    let mut s2 = spec;
    s2.simulation.step = 5e-4;
    let sc2 = sc.with_spec(s2).unwrap();
    assert!(sc2.has_supplied_reference() && !sc2.shares_tables_with(&sc));
    assert_eq!(sc2.tables().r1[5000].w, r.w);
}

#[derive(Debug)]
struct Broken;

impl JointReference for Broken {
    fn at(&self, t: f64) -> Result<Jet, ReferenceError> {
        let w = if t > 0.5 { f64::NAN } else { 1.0 };
        Ok(Jet::new(
            Vec2::repeat(w),
            Vec2::zeros(),
            Vec2::zeros(),
            Vec2::zeros(),
        ))
    }
}

#[test]
fn a_reference_without_a_finite_value_is_refused_naming_the_time() {
    let e =
        Scenario::resolve_with_reference(ScenarioSpec::default(), Arc::new(Broken)).unwrap_err();
    match e {
        // The first node past 0.5 s of the half-step grid.
        ScenarioError::Path(ReferenceError::NotFinite { t }) => {
            assert!((t - 0.5005).abs() < 1e-12, "{t}")
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("t = 0.500500 s"), "{e}");
}

#[test]
fn a_run_can_start_away_from_the_reference() {
    let sc = Scenario::paper();
    let q0 = sc.tables().r1[0].w;
    // Starting where the default starts is the default, bit for bit.
    let mut a = Metrics::for_scenario(&sc);
    let oa = Simulator::new(&sc)
        .starting_from(ArmState::new(q0[0], q0[1], 0.0, 0.0, 0.0, 0.0))
        .run(&mut a);
    let (ob, b, _) = run(&sc);
    assert_eq!((oa, &a), (ob, &b));
    // 0.02 rad off on each joint: a larger error early, the same tracking later.
    let mut c = Metrics::for_scenario(&sc);
    let oc = Simulator::new(&sc)
        .starting_from(ArmState::new(
            q0[0] + 0.02,
            q0[1] - 0.02,
            0.0,
            0.0,
            0.0,
            0.0,
        ))
        .run(&mut c);
    assert!(oc.is_completed());
    assert!(c.endpoint_error_max > 5e-3, "{}", c.endpoint_error_max);
    assert!((c.endpoint_error_final - b.endpoint_error_final).abs() < 1e-9);
    // A state that is not finite is a divergence at t = 0, not a panic.
    let mut d = Metrics::for_scenario(&sc);
    let od = Simulator::new(&sc)
        .starting_from(ArmState::repeat(f64::NAN))
        .run(&mut d);
    assert_eq!(od.kind(), "diverged");
    assert_eq!(od.t(), 0.0);
}
