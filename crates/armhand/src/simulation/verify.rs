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
use crate::simulation::{Metrics, Outcome, Recorder, ReferenceEvaluation, Simulator, Trajectory};
use serde::Serialize;

/// The accuracy contract's relative bound: every figure within `CONTRACT_RELATIVE` of the
/// converged solution's (relative to the figure; a run.csv column relative to its largest
/// magnitude). See docs/numerics.md.
pub const CONTRACT_RELATIVE: f64 = 1e-6;
/// The contract's absolute floor for a figure, in the figure's own unit (m, N·m, N, kPa, s):
/// a figure whose converged value is zero (an error that vanishes) is held to this.
pub const CONTRACT_FLOOR: f64 = 1e-12;
/// The tolerance (`rtol = atol`) of the converged solution the contract is stated against.
pub const CONVERGED_TOLERANCE: f64 = 1e-12;

/// `spec` integrated as the contract's converged solution: `dopri5` at
/// [`CONVERGED_TOLERANCE`], the scenario's sample periods kept. Run it with
/// [`ReferenceEvaluation::Exact`] (as [`converged_run`] does).
pub fn converged_spec(spec: &ScenarioSpec) -> ScenarioSpec {
    let mut s = spec.clone();
    s.simulation.method = IntegrationMethod::Dopri5;
    s.simulation.rtol = CONVERGED_TOLERANCE;
    s.simulation.atol = CONVERGED_TOLERANCE;
    s
}

/// The converged solution of `sc`'s run, recorded by `rec`: [`converged_spec`] with the
/// reference functions evaluated at every stage.
pub fn converged_run<R: Recorder>(sc: &Scenario, rec: &mut R) -> Result<Outcome, ScenarioError> {
    let tight = sc.with_spec(converged_spec(sc.spec()))?;
    Ok(Simulator::new(&tight)
        .with_reference_evaluation(ReferenceEvaluation::Exact(tight.exact_reference()))
        .run(rec))
}

/// One figure of a run that breaks the accuracy contract.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Breach {
    /// The figure, as summary.json / samples.csv / run.csv names it.
    pub name: String,
    /// The run's value.
    pub value: f64,
    /// The converged solution's value.
    pub converged: f64,
    /// The bound `|value − converged|` had to meet.
    pub bound: f64,
}

/// The figures `summary.json` and `samples.csv` report, by their names there.
pub fn reported_figures(m: &Metrics) -> Vec<(String, f64)> {
    let mut v = vec![
        ("endpoint_error_max_m".to_string(), m.endpoint_error_max),
        ("endpoint_error_max_t_s".into(), m.endpoint_error_max_t),
        ("endpoint_error_rms_m".into(), m.endpoint_error_rms),
        ("endpoint_error_final_m".into(), m.endpoint_error_final),
        ("joint1_torque_peak_nm".into(), m.torque_peak[0]),
        ("joint2_torque_peak_nm".into(), m.torque_peak[1]),
        ("force_error_max_n".into(), m.force_error_max),
        (
            "force_error_max_settled_n".into(),
            m.force_error_max_settled,
        ),
    ];
    for (i, f) in m.fingers.iter().enumerate() {
        let n = i + 1;
        v.push((format!("finger{n}_force_error_max_n"), f.force_error_max));
        v.push((
            format!("finger{n}_force_error_max_settled_n"),
            f.force_error_max_settled,
        ));
        v.push((format!("finger{n}_pressure_min_kpa"), f.pressure_min));
        v.push((format!("finger{n}_pressure_max_kpa"), f.pressure_max));
    }
    v
}

/// What breaks the contract between a run and its converged solution: a different outcome
/// (kind or time), a different number of samples, a reported figure off by more than
/// `max(CONTRACT_RELATIVE · |converged|, CONTRACT_FLOOR)`. Empty when the contract holds.
pub fn metric_breaches(
    (outcome, m): (&Outcome, &Metrics),
    (converged_outcome, c): (&Outcome, &Metrics),
) -> Vec<Breach> {
    let mut out = Vec::new();
    if outcome.kind() != converged_outcome.kind()
        || (outcome.t() - converged_outcome.t()).abs() > CONTRACT_FLOOR * outcome.t().abs().max(1.0)
    {
        out.push(Breach {
            name: format!("outcome {} vs {}", outcome.kind(), converged_outcome.kind()),
            value: outcome.t(),
            converged: converged_outcome.t(),
            bound: 0.0,
        });
    }
    if m.samples != c.samples {
        out.push(Breach {
            name: "samples".into(),
            value: m.samples as f64,
            converged: c.samples as f64,
            bound: 0.0,
        });
        return out;
    }
    for ((name, a), (_, b)) in reported_figures(m).into_iter().zip(reported_figures(c)) {
        let bound = (CONTRACT_RELATIVE * b.abs()).max(CONTRACT_FLOOR);
        // A NaN on either side breaks it too.
        if (a - b).is_nan() || (a - b).abs() > bound {
            out.push(Breach {
                name,
                value: a,
                converged: b,
                bound,
            });
        }
    }
    out
}

/// The columns of run.csv whose largest difference from the converged solution exceeds
/// `CONTRACT_RELATIVE ×` the column's largest magnitude (each reported once, at its largest
/// difference). Both trajectories must have the same samples (see [`metric_breaches`]).
pub fn trajectory_breaches(run: &Trajectory, converged: &Trajectory) -> Vec<Breach> {
    let mut columns: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    let mut push = |name: String, a: Vec<f64>, b: Vec<f64>| columns.push((name, a, b));
    let xy =
        |v: &[crate::operators::signal::Vec2], i: usize| v.iter().map(|p| p[i]).collect::<Vec<_>>();
    push("t".into(), run.t.clone(), converged.t.clone());
    for i in 0..2 {
        let n = i + 1;
        let axis = ["x", "y"][i];
        push(format!("q{n}"), xy(&run.q, i), xy(&converged.q, i));
        push(
            format!("q{n}_ref"),
            xy(&run.q_ref, i),
            xy(&converged.q_ref, i),
        );
        push(axis.into(), xy(&run.p, i), xy(&converged.p, i));
        push(
            format!("{axis}_ref"),
            xy(&run.p_ref, i),
            xy(&converged.p_ref, i),
        );
        push(format!("tau{n}"), xy(&run.tau, i), xy(&converged.tau, i));
    }
    push("e_xy".into(), run.e_xy.clone(), converged.e_xy.clone());
    push("F_ref".into(), run.f_ref.clone(), converged.f_ref.clone());
    for (i, (a, b)) in run.force.iter().zip(&converged.force).enumerate() {
        push(format!("F{}", i + 1), a.clone(), b.clone());
    }
    for (i, (a, b)) in run.pressure.iter().zip(&converged.pressure).enumerate() {
        push(format!("p{}", i + 1), a.clone(), b.clone());
    }
    let mut out = Vec::new();
    for (name, a, b) in columns {
        let scale = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        let bound = (CONTRACT_RELATIVE * scale).max(CONTRACT_FLOOR);
        let worst =
            a.iter()
                .zip(&b)
                .map(|(x, y)| ((x - y).abs(), *x, *y))
                .fold((0.0, 0.0, 0.0), |w, d| {
                    if d.0.is_nan() || d.0 > w.0 {
                        d
                    } else {
                        w
                    }
                });
        if a.len() != b.len() || worst.0.is_nan() || worst.0 > bound {
            out.push(Breach {
                name,
                value: worst.1,
                converged: worst.2,
                bound,
            });
        }
    }
    out
}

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
