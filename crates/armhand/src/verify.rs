//! How accurate a run's figures are: the run repeated with the error-controlled integrator
//! at tolerances a factor tighter, and the differences of the metrics.
//!
//! The repeat uses `dopri5` whatever the scenario's method (an `rk4` run is verified against
//! an error-controlled one), with the reference functions evaluated at every stage (not the
//! tables' interpolation); the hand's and a digital arm law's sample periods are kept, so
//! only the numerics change, never the controller. The difference of each metric is an
//! estimate of its global error at the scenario's own settings (the tighter run's own
//! error is smaller by about the factor); a different outcome kind means the verdict was
//! the integrator's.

use crate::scenario::{IntegrationMethod, Scenario, ScenarioError, ScenarioSpec};
use crate::sim::{Metrics, Outcome, ReferenceEvaluation, Simulator};
use serde::Serialize;

/// The factor by which [`verify`] tightens the tolerances by default.
pub const DEFAULT_FACTOR: f64 = 100.0;

/// `spec` with the error-controlled integrator at `rtol / factor`, `atol / factor`.
pub fn tightened(spec: &ScenarioSpec, factor: f64) -> ScenarioSpec {
    let mut s = spec.clone();
    s.simulation.method = IntegrationMethod::Dopri5;
    s.simulation.rtol = spec.simulation.rtol / factor;
    s.simulation.atol = spec.simulation.atol / factor;
    s
}

/// `|a − b|` of each summary figure (the units of the figure).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MetricDifferences {
    /// `max ‖p − p_d‖`, m.
    pub endpoint_error_max_m: f64,
    /// RMS of `‖p − p_d‖`, m.
    pub endpoint_error_rms_m: f64,
    /// final `‖p − p_d‖`, m.
    pub endpoint_error_final_m: f64,
    /// peak torque, the larger over the joints, N·m.
    pub torque_peak_nm: f64,
    /// force error over all samples, N.
    pub force_error_max_n: f64,
    /// force error after the settle time, N.
    pub force_error_max_settled_n: f64,
}

impl MetricDifferences {
    /// The differences between two runs' metrics.
    pub fn between(a: &Metrics, b: &Metrics) -> Self {
        MetricDifferences {
            endpoint_error_max_m: (a.endpoint_error_max - b.endpoint_error_max).abs(),
            endpoint_error_rms_m: (a.endpoint_error_rms - b.endpoint_error_rms).abs(),
            endpoint_error_final_m: (a.endpoint_error_final - b.endpoint_error_final).abs(),
            torque_peak_nm: (a.torque_peak[0] - b.torque_peak[0])
                .abs()
                .max((a.torque_peak[1] - b.torque_peak[1]).abs()),
            force_error_max_n: (a.force_error_max - b.force_error_max).abs(),
            force_error_max_settled_n: (a.force_error_max_settled - b.force_error_max_settled)
                .abs(),
        }
    }
}

/// The repeated run and what it says about the first.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// The tightening factor.
    pub factor: f64,
    /// The repeat's relative tolerance.
    pub rtol: f64,
    /// The repeat's absolute tolerance.
    pub atol: f64,
    /// The repeat's outcome.
    pub outcome: Outcome,
    /// The repeat's metrics (its integrator work included).
    pub metrics: Metrics,
    /// Whether the repeat ended with the same outcome kind.
    pub same_verdict: bool,
    /// The metric differences (meaningful when both runs recorded the same samples).
    pub differences: MetricDifferences,
}

/// Repeats the run of `sc` (which ended with `outcome` and `metrics`) at tolerances
/// `factor` times tighter.
pub fn verify(
    sc: &Scenario,
    outcome: &Outcome,
    metrics: &Metrics,
    factor: f64,
) -> Result<Verification, ScenarioError> {
    let spec = tightened(sc.spec(), factor);
    let tight = sc.with_spec(spec)?;
    let mut m = Metrics::for_scenario(&tight);
    // The reference functions at every stage, so that the repeat checks the tables'
    // interpolation too.
    let o = Simulator::new(&tight)
        .with_reference_evaluation(ReferenceEvaluation::Exact(tight.exact_reference()))
        .run(&mut m);
    Ok(Verification {
        factor,
        rtol: tight.spec().simulation.rtol,
        atol: tight.spec().simulation.atol,
        same_verdict: o.kind() == outcome.kind(),
        differences: MetricDifferences::between(metrics, &m),
        outcome: o,
        metrics: m,
    })
}
