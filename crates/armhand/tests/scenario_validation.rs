//! Every bad scenario is an error naming the field, the value and the bound, found before
//! anything runs.

use armhand::error::{FieldError, Inequality, PhysicalityError};
use armhand::scenario::path::ReferenceError;
use armhand::scenario::{Scenario, ScenarioError, ScenarioSpec};

fn invalid(edit: impl FnOnce(&mut ScenarioSpec)) -> (String, String, String) {
    let mut s = ScenarioSpec::default();
    edit(&mut s);
    match Scenario::resolve(s) {
        Err(ScenarioError::Invalid(FieldError {
            field,
            value,
            bound,
        })) => (field, value, bound),
        Err(ScenarioError::NonPhysical(e)) => {
            (e.field.clone(), format!("{:?}", e.value), e.bound())
        }
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn each_bad_field_is_named_with_value_and_bound() {
    let (f, v, b) = invalid(|s| s.arm.l1 = -0.29);
    assert_eq!((f.as_str(), v.as_str()), ("arm.l1", "-0.29"));
    assert!(b.contains("> 0"));

    let (f, _, b) = invalid(|s| s.simulation.step = 0.0);
    assert_eq!(f, "simulation.step");
    assert!(b.contains("> 0"));

    let (f, v, _) = invalid(|s| s.arm.kp = f64::NAN);
    assert_eq!((f.as_str(), v.as_str()), ("arm.kp", "NaN"));

    let (f, _, b) = invalid(|s| s.simulation.horizon = 12.0005);
    assert_eq!(f, "simulation.horizon");
    assert!(b.contains("multiple"), "{b}");

    let (f, v, b) = invalid(|s| s.hand.beta = 1.0);
    assert_eq!((f.as_str(), v.as_str()), ("hand.beta", "1.0"));
    assert!(b.contains("differ from 1"));

    let (f, _, b) = invalid(|s| s.hand.fingers[1].gains = [0.07, 0.04]);
    assert_eq!(f, "hand.fingers[1].gains");
    assert!(b.contains("a_2") && b.contains("< 0"), "{b}");

    let (f, _, b) = invalid(|s| s.hand.fingers[0].delta = [-0.06, 0.0]);
    assert_eq!(f, "hand.fingers[0].delta");
    assert!(b.contains("> 0"), "{b}");
}

#[test]
fn non_physical_arm_parameters_are_rejected_with_the_violated_inequality() {
    // A corner of the ±50 % box (findings.md §4): Z1 and Z3 halved, Z2 increased.
    let (f, _, b) = invalid(|s| s.arm.delta = [-0.5, 0.5, -0.5]);
    assert_eq!(f, "arm.delta");
    assert!(b.contains("Z3 (Z1 − Z3) > Z2²"), "{b}");
    let (f, _, _) = invalid(|s| s.arm.z = [0.2, 0.1575, 0.153]);
    assert_eq!(f, "arm.z");
}

fn non_physical(edit: impl FnOnce(&mut ScenarioSpec)) -> PhysicalityError {
    let mut s = ScenarioSpec::default();
    edit(&mut s);
    match Scenario::resolve(s) {
        Err(ScenarioError::NonPhysical(e)) => e,
        other => panic!("expected a non-physical arm, got {other:?}"),
    }
}

#[test]
fn a_non_physical_arm_names_the_inequality_and_its_margin() {
    // The true arm of the corner: Z̃ = (0.5 Z1, 1.5 Z2, 0.5 Z3).
    let d = [-0.5, 0.5, -0.5];
    let e = non_physical(|s| s.arm.delta = d);
    let z = ScenarioSpec::default().arm.z;
    let zt = [z[0] * 0.5, z[1] * 1.5, z[2] * 0.5];
    assert_eq!((e.field.as_str(), e.value, e.z), ("arm.delta", d, zt));
    assert_eq!(e.inequality, Inequality::PositiveDefinite);
    assert_eq!(e.margin, zt[2] * (zt[0] - zt[2]) - zt[1] * zt[1]);
    assert!(e.margin < 0.0);

    // The model itself: Z3 (Z1 − Z3) − Z2² = 0.153 · 0.047 − 0.1575² < 0.
    let e = non_physical(|s| s.arm.z = [0.2, 0.1575, 0.153]);
    assert_eq!((e.field.as_str(), e.z), ("arm.z", [0.2, 0.1575, 0.153]));
    assert_eq!(e.inequality, Inequality::PositiveDefinite);
    assert_eq!(e.margin, 0.153 * (0.2 - 0.153) - 0.1575 * 0.1575);
}

#[test]
fn a_path_out_of_reach_is_rejected_with_time_and_point() {
    let mut s = ScenarioSpec::default();
    s.path.x_end = 0.7;
    match Scenario::resolve(s) {
        Err(ScenarioError::Path(ReferenceError::OutOfReach { t, .. })) => {
            assert!(t > 0.0 && t <= 8.0)
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_path_through_a_singular_configuration_is_rejected() {
    // A straight line y = 0 out to the fully stretched arm (θ2 = 0) at the end.
    let mut s = ScenarioSpec::default();
    s.path.scale = 0.0;
    s.path.x_start = 0.3;
    s.path.x_end = 0.63 - 1e-14;
    let e = Scenario::resolve(s).unwrap_err();
    assert!(
        matches!(e, ScenarioError::Path(ReferenceError::Singular { t, .. }) if t >= 8.0 - 1e-3),
        "{e:?}"
    );
    assert!(e.to_string().contains("singular"), "{e}");
}

#[test]
fn with_spec_shares_tables_only_when_they_would_be_the_same() {
    let base = Scenario::paper();
    let mut s = ScenarioSpec::default();
    s.arm.delta = [0.1, -0.2, 0.3];
    s.arm.kp = 350.0;
    s.hand.fingers[0].delta = [0.01, -0.01];
    s.arm.disturbance.amplitude = 0.1;
    let v = base.with_spec(s.clone()).unwrap();
    assert!(v.shares_tables_with(&base));
    // sharing gives the same run as resolving from scratch
    let fresh = Scenario::resolve(s.clone()).unwrap();
    let run = |sc: &Scenario| {
        let mut m = armhand::simulation::Metrics::for_scenario(sc);
        armhand::simulation::simulate(sc, &mut m);
        m
    };
    assert_eq!(run(&v), run(&fresh));
    s.path.t_move = 7.0;
    assert!(!base.with_spec(s).unwrap().shares_tables_with(&base));
    let mut bad = ScenarioSpec::default();
    bad.arm.delta = [-0.5, 0.5, -0.5];
    assert!(matches!(
        base.with_spec(bad),
        Err(ScenarioError::NonPhysical { .. })
    ));
}

#[test]
fn the_default_scenario_is_valid() {
    assert!(ScenarioSpec::default().validate().is_ok());
}
