//! The summary of one run, as `armhand run` writes it into `summary.json` and the Python
//! package returns it: outcome, metrics, the files written, the scenario as resolved, the
//! program version. Built here so that every front end shares one construction; the
//! front end serializes it (the library does no I/O).

use crate::scenario::IntegrationMethod;
use crate::scenario::{InterpolationError, Scenario};
use crate::simulation::verify::{MetricDifferences, Verification};
use crate::simulation::{Metrics, Outcome, ReferenceEvaluation};
use serde::Serialize;

/// The program's name and version, as written into every summary.
#[derive(Debug, Clone, Serialize)]
pub struct Program {
    /// `armhand`.
    pub name: &'static str,
    /// The crate version.
    pub version: &'static str,
}

/// This build's [`Program`].
pub const PROGRAM: Program = Program {
    name: "armhand",
    version: env!("CARGO_PKG_VERSION"),
};

/// The outcome with its message.
#[derive(Debug, Serialize)]
pub struct OutcomeJson<'a> {
    #[serde(flatten)]
    outcome: &'a Outcome,
    message: String,
}

impl<'a> OutcomeJson<'a> {
    /// `outcome` and its one-line message ([`Outcome`]'s `Display`).
    pub fn new(outcome: &'a Outcome) -> Self {
        OutcomeJson {
            outcome,
            message: outcome.to_string(),
        }
    }
}

/// A closed range.
#[derive(Debug, Serialize)]
pub struct Range {
    min: f64,
    max: f64,
}

/// One finger's figures.
#[derive(Debug, Serialize)]
pub struct FingerJson<'a> {
    name: &'a str,
    force_error_max_n: Option<f64>,
    force_error_max_settled_n: Option<f64>,
    pressure_range_kpa: Option<Range>,
}

/// The run's figures.
#[derive(Debug, Serialize)]
pub struct MetricsJson<'a> {
    samples: usize,
    endpoint_error_max_m: Option<f64>,
    endpoint_error_max_t_s: Option<f64>,
    endpoint_error_rms_m: Option<f64>,
    endpoint_error_final_m: Option<f64>,
    torque_peak_nm: Option<[f64; 2]>,
    force_error_max_n: Option<f64>,
    force_error_max_settled_n: Option<f64>,
    settle_time_s: f64,
    fingers: Vec<FingerJson<'a>>,
}

/// `summary.json`'s content: outcome, metrics, the files written, the scenario as
/// resolved, the program version. Figures that need a sample (none were recorded) are
/// `None` (`null`); it never holds NaN or infinity.
#[derive(Debug, Serialize)]
pub struct RunSummary<'a> {
    program: Program,
    outcome: OutcomeJson<'a>,
    metrics: MetricsJson<'a>,
    accuracy: AccuracyJson,
    files: Vec<&'a str>,
    scenario: &'a crate::scenario::ScenarioSpec,
}

impl<'a> RunSummary<'a> {
    /// The summary of a run of `sc` that ended with `outcome` and recorded `m`; `files`
    /// are the names of the files the front end writes (empty when it writes none);
    /// `verification` the run repeated at tighter tolerances, if it was.
    pub fn new(
        sc: &'a Scenario,
        outcome: &'a Outcome,
        m: &'a Metrics,
        verification: Option<&Verification>,
        files: &[&'a str],
    ) -> Self {
        let any = m.samples > 0;
        let some = |v: f64| any.then_some(v);
        let settled_any = any && outcome_reached(outcome, m.settle_time);
        let fingers = sc
            .spec()
            .hand
            .fingers
            .iter()
            .zip(&m.fingers)
            .map(|(f, fm)| FingerJson {
                name: &f.name,
                force_error_max_n: some(fm.force_error_max),
                force_error_max_settled_n: settled_any.then_some(fm.force_error_max_settled),
                pressure_range_kpa: any.then_some(Range {
                    min: fm.pressure_min,
                    max: fm.pressure_max,
                }),
            })
            .collect();
        RunSummary {
            program: PROGRAM,
            outcome: OutcomeJson {
                outcome,
                message: outcome.to_string(),
            },
            metrics: MetricsJson {
                samples: m.samples,
                endpoint_error_max_m: some(m.endpoint_error_max),
                endpoint_error_max_t_s: some(m.endpoint_error_max_t),
                endpoint_error_rms_m: some(m.endpoint_error_rms),
                endpoint_error_final_m: some(m.endpoint_error_final),
                torque_peak_nm: any.then_some(m.torque_peak),
                force_error_max_n: some(m.force_error_max),
                force_error_max_settled_n: settled_any.then_some(m.force_error_max_settled),
                settle_time_s: m.settle_time,
                fingers,
            },
            accuracy: accuracy(sc, m, verification),
            files: files.to_vec(),
            scenario: sc.spec(),
        }
    }
}

/// The verification of a run: the tighter repetition and the metric differences.
#[derive(Debug, Serialize)]
pub struct VerifyJson {
    /// How the verification was made.
    pub how: String,
    /// Relative tolerance (of the tighter run, or of this run).
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// The outcome kind of the tighter run.
    pub outcome: &'static str,
    /// Whether the tighter run ended with the same outcome kind.
    pub same_verdict: bool,
    /// Steps accepted.
    pub steps_accepted: u64,
    /// Steps rejected.
    pub steps_rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// The differences of the metrics (`None` when the two runs did not record the same samples).
    pub metric_differences: Option<MetricDifferences>,
}

/// The method, the settings and the work of a run, and its verification.
#[derive(Debug, Serialize)]
pub struct AccuracyJson {
    /// The integration method.
    pub method: &'static str,
    /// The output grid step, s.
    pub output_step_s: f64,
    /// The hand's sample period, s.
    pub hand_period_s: f64,
    /// The digital arm law's sample period, s (`None`: the continuous law).
    pub arm_period_s: Option<f64>,
    /// Relative tolerance (of the tighter run, or of this run).
    pub rtol: Option<f64>,
    /// Absolute tolerance.
    pub atol: Option<f64>,
    /// The largest step of the error-controlled method, s.
    pub max_step_s: Option<f64>,
    /// How the arm's ODE read `r1` and `D1(r1)`: `"table"` (RK4, on its stage grid),
    /// `"interpolated"` (degree 5 on the half-step tables) or `"exact"` (the functions at
    /// every stage).
    pub reference: &'static str,
    /// The interpolation's largest distance from the reference functions, measured at the
    /// midpoints of the half-step grid (`None` when the reference is not interpolated).
    pub reference_interpolation_error: Option<InterpolationError>,
    /// Steps accepted.
    pub steps_accepted: u64,
    /// Steps rejected.
    pub steps_rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evaluations: u64,
    /// The verification, if the run was verified (the global error estimate of the metrics).
    pub verify: Option<VerifyJson>,
}

/// The method, the settings and the work of a run, and its verification.
pub fn accuracy(sc: &Scenario, m: &Metrics, v: Option<&Verification>) -> AccuracyJson {
    let s = &sc.spec().simulation;
    let dopri = s.method == IntegrationMethod::Dopri5;
    AccuracyJson {
        method: s.method.name(),
        output_step_s: s.step,
        hand_period_s: sc.hand_every() as f64 * s.step,
        arm_period_s: s.arm_period,
        rtol: dopri.then_some(s.rtol),
        atol: dopri.then_some(s.atol),
        max_step_s: dopri.then_some(s.max_step),
        reference: sc.reference_evaluation().name(),
        reference_interpolation_error: matches!(
            sc.reference_evaluation(),
            ReferenceEvaluation::Interpolated
        )
        .then_some(sc.tables().interpolation_error),
        steps_accepted: m.work.accepted,
        steps_rejected: m.work.rejected,
        rhs_evaluations: m.work.rhs_evaluations,
        verify: v.map(|v| VerifyJson {
            how: format!(
                "the run repeated with dopri5 at tolerances {} times tighter, the reference functions evaluated at every stage; each difference estimates the metric's global error",
                v.factor
            ),
            rtol: v.rtol,
            atol: v.atol,
            outcome: v.outcome.kind(),
            same_verdict: v.same_verdict,
            steps_accepted: v.metrics.work.accepted,
            steps_rejected: v.metrics.work.rejected,
            rhs_evaluations: v.metrics.work.rhs_evaluations,
            metric_differences: (v.metrics.samples == m.samples && m.samples > 0)
                .then_some(v.differences),
        }),
    }
}

/// Whether the run recorded samples at or after `t`.
pub fn outcome_reached(o: &Outcome, t: f64) -> bool {
    let end = o.t();
    if o.is_completed() {
        end >= t
    } else {
        end > t
    }
}
