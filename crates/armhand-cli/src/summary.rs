//! `summary.json` and the terminal summary of a run.

use armhand::scenario::Scenario;
use armhand::sim::{Metrics, Outcome};
use serde::Serialize;
use std::fmt::Write as _;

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

#[derive(Serialize)]
struct OutcomeJson<'a> {
    #[serde(flatten)]
    outcome: &'a Outcome,
    message: String,
}

#[derive(Serialize)]
struct Range {
    min: f64,
    max: f64,
}

#[derive(Serialize)]
struct FingerJson<'a> {
    name: &'a str,
    force_error_max_n: Option<f64>,
    force_error_max_settled_n: Option<f64>,
    pressure_range_kpa: Option<Range>,
}

#[derive(Serialize)]
struct MetricsJson<'a> {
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

#[derive(Serialize)]
struct SummaryJson<'a> {
    program: Program,
    outcome: OutcomeJson<'a>,
    metrics: MetricsJson<'a>,
    files: Vec<&'a str>,
    scenario: &'a armhand::scenario::ScenarioSpec,
}

/// `summary.json`: outcome, metrics, the files written, the scenario as resolved, the
/// program version. Figures that need a sample (none were recorded) are `null`; the file
/// never holds NaN or infinity.
pub fn json(sc: &Scenario, outcome: &Outcome, m: &Metrics, files: &[&str]) -> String {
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
    let s = SummaryJson {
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
    };
    let mut text = serde_json::to_string_pretty(&s).expect("summary serializes");
    text.push('\n');
    text
}

/// Whether the run recorded samples at or after `t`.
fn outcome_reached(o: &Outcome, t: f64) -> bool {
    let end = o.t();
    if o.is_completed() {
        end >= t
    } else {
        end > t
    }
}

/// The short table printed on the terminal after a run.
pub fn table(sc: &Scenario, outcome: &Outcome, m: &Metrics, dir: &str, files: &[&str]) -> String {
    let mut s = String::new();
    let spec = sc.spec();
    let _ = writeln!(
        s,
        "armhand {} · scenario \"{}\" · {} samples at h = {} s",
        PROGRAM.version, spec.name, m.samples, spec.simulation.step
    );
    let _ = writeln!(s, "outcome: {outcome}");
    if m.samples > 0 {
        let _ = writeln!(s, "\narm");
        let _ = writeln!(
            s,
            "  endpoint error   max {:.4e} m at t = {:.3} s · RMS {:.4e} m · final {:.4e} m",
            m.endpoint_error_max,
            m.endpoint_error_max_t,
            m.endpoint_error_rms,
            m.endpoint_error_final
        );
        let _ = writeln!(
            s,
            "  peak torque      τ1 {:.4} N·m · τ2 {:.4} N·m",
            m.torque_peak[0], m.torque_peak[1]
        );
        let settled = outcome_reached(outcome, m.settle_time);
        let _ = writeln!(
            s,
            "\n  {:<10} {:>16} {:>16}   pressure range",
            "finger",
            "|F − r2| max",
            format!("t ≥ {} s", m.settle_time),
        );
        for (f, fm) in spec.hand.fingers.iter().zip(&m.fingers) {
            let after = if settled {
                format!("{:.4e} N", fm.force_error_max_settled)
            } else {
                "—".to_string()
            };
            let _ = writeln!(
                s,
                "  {:<10} {:>16} {:>16}   [{:.4}, {:.4}] kPa",
                f.name,
                format!("{:.4e} N", fm.force_error_max),
                after,
                fm.pressure_min,
                fm.pressure_max
            );
        }
    }
    let _ = writeln!(s, "\nwrote {}: {}", dir, files.join(", "));
    s
}
