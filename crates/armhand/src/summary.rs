//! The summary of one run, as `armhand run` writes it into `summary.json` and the Python
//! package returns it: outcome, metrics, the files written, the scenario as resolved, the
//! program version. Built here so that every front end shares one construction; the
//! front end serializes it (the library does no I/O).

use crate::scenario::Scenario;
use crate::sim::{Metrics, Outcome};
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
    files: Vec<&'a str>,
    scenario: &'a crate::scenario::ScenarioSpec,
}

impl<'a> RunSummary<'a> {
    /// The summary of a run of `sc` that ended with `outcome` and recorded `m`; `files`
    /// are the names of the files the front end writes (empty when it writes none).
    pub fn new(sc: &'a Scenario, outcome: &'a Outcome, m: &'a Metrics, files: &[&'a str]) -> Self {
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
            files: files.to_vec(),
            scenario: sc.spec(),
        }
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
