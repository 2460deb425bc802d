//! The reference scenario reproduces the figures of scenario.md ("What a correct run
//! shows"), and nothing is tied to the default.

use armhand::scenario::{Scenario, ScenarioSpec};
use armhand::simulation::{simulate, Metrics, Outcome};

/// `value` rounds to `expected` at `expected`'s printed significant digits.
fn same_digits(value: f64, expected: &str) {
    let digits = expected
        .split(['e', 'E'])
        .next()
        .unwrap()
        .chars()
        .filter(|c| c.is_ascii_digit())
        .count();
    let got = format!("{:.*e}", digits - 1, value);
    let want = format!("{:.*e}", digits - 1, expected.parse::<f64>().unwrap());
    assert_eq!(got, want, "computed {value:e}, expected {expected}");
}

#[test]
fn paper_scenario_reproduces_the_published_figures() {
    let sc = Scenario::paper();
    let mut m = Metrics::for_scenario(&sc);
    let o = simulate(&sc, &mut m);
    assert!(
        matches!(o, Outcome::Completed { t } if (t - 12.0).abs() < 1e-12),
        "{o}"
    );
    assert_eq!(m.samples, 12_001);
    same_digits(m.endpoint_error_max, "9.1913e-4");
    same_digits(m.endpoint_error_rms, "1.9134e-4");
    // scenario.md's 2.3506e-7 is RK4's at 1 ms (its fifth digit is RK4's error); the
    // error-controlled default gives the converged 2.3501e-7 (tests/numerics.rs).
    same_digits(m.endpoint_error_final, "2.3501e-7");
    same_digits(m.force_error_max, "1.5200e-2");
    same_digits(m.force_error_max_settled, "2.6497e-4");
    let mut rk4 = ScenarioSpec::default();
    rk4.simulation.method = armhand::scenario::IntegrationMethod::Rk4;
    let sc4 = Scenario::resolve(rk4).unwrap();
    let mut m4 = Metrics::for_scenario(&sc4);
    assert!(simulate(&sc4, &mut m4).is_completed());
    same_digits(m4.endpoint_error_max, "9.1913e-4");
    same_digits(m4.endpoint_error_rms, "1.9134e-4");
    same_digits(m4.endpoint_error_final, "2.3506e-7");
    same_digits(m4.force_error_max, "1.5200e-2");
    same_digits(m4.force_error_max_settled, "2.6497e-4");
}

#[test]
fn other_gains_and_uncertainties_run_and_differ() {
    let base = {
        let sc = Scenario::paper();
        let mut m = Metrics::for_scenario(&sc);
        assert!(simulate(&sc, &mut m).is_completed());
        m
    };
    let mut spec = ScenarioSpec::default();
    spec.arm.kp = 250.0;
    spec.arm.kd = 30.0;
    spec.arm.delta = [-0.2, 0.1, 0.3];
    spec.hand.beta = 2.2;
    for f in &mut spec.hand.fingers {
        f.delta = [-0.01, 0.005];
    }
    let sc = Scenario::resolve(spec).unwrap();
    let mut m = Metrics::for_scenario(&sc);
    let o = simulate(&sc, &mut m);
    assert!(o.is_completed(), "{o}");
    assert!((m.endpoint_error_max - base.endpoint_error_max).abs() > 1e-6);
    assert!((m.force_error_max - base.force_error_max).abs() > 1e-4);
    assert!(m.endpoint_error_max < 1e-2 && m.force_error_max_settled < 1e-2);
}
