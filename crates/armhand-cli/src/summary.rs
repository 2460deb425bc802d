//! `summary.json` and the terminal summary of a run.

use armhand::scenario::{IntegrationMethod, Scenario};
use armhand::sim::{Metrics, Outcome};
use armhand::verify::{MetricDifferences, Verification};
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
    endpoint_error_max_at_s: Option<f64>,
    endpoint_error_rms_m: Option<f64>,
    endpoint_error_final_m: Option<f64>,
    torque_peak_nm: Option<[f64; 2]>,
    force_error_max_n: Option<f64>,
    force_error_max_settled_n: Option<f64>,
    settle_time_s: f64,
    fingers: Vec<FingerJson<'a>>,
}

#[derive(Serialize)]
struct VerifyJson {
    how: String,
    rtol: f64,
    atol: f64,
    outcome: &'static str,
    same_verdict: bool,
    steps_accepted: u64,
    steps_rejected: u64,
    rhs_evaluations: u64,
    /// `None` when the two runs did not record the same samples.
    metric_differences: Option<MetricDifferences>,
}

#[derive(Serialize)]
struct AccuracyJson {
    method: &'static str,
    output_step_s: f64,
    hand_period_s: f64,
    arm_period_s: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    max_step_s: Option<f64>,
    steps_accepted: u64,
    steps_rejected: u64,
    rhs_evaluations: u64,
    /// The global error estimate of the metrics: `null` unless the run was verified.
    verify: Option<VerifyJson>,
}

/// The method, the settings and the work of a run, and its verification.
fn accuracy(sc: &Scenario, m: &Metrics, v: Option<&Verification>) -> AccuracyJson {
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
        steps_accepted: m.work.accepted,
        steps_rejected: m.work.rejected,
        rhs_evaluations: m.work.rhs_evaluations,
        verify: v.map(|v| VerifyJson {
            how: format!(
                "the run repeated with dopri5 at tolerances {} times tighter; each difference estimates the metric's global error",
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

/// The terminal's accuracy line(s).
fn accuracy_lines(s: &mut String, sc: &Scenario, m: &Metrics, v: Option<&Verification>) {
    let a = accuracy(sc, m, v);
    let tol = match (a.rtol, a.atol) {
        (Some(r), Some(t)) => format!(" rtol {r:e} atol {t:e},"),
        _ => String::new(),
    };
    let _ = writeln!(
        s,
        "accuracy: {}{tol} {} steps accepted, {} rejected, {} rhs evaluations; hand every {} s",
        a.method, a.steps_accepted, a.steps_rejected, a.rhs_evaluations, a.hand_period_s
    );
    if let Some(v) = &a.verify {
        match &v.metric_differences {
            Some(d) => {
                let _ = writeln!(
                    s,
                    "verified at rtol {:.2e}: {}; differences endpoint max {:.2e} m, RMS {:.2e} m, final {:.2e} m, torque {:.2e} N·m, force {:.2e} N (settled {:.2e} N)",
                    v.rtol,
                    if v.same_verdict { "same outcome" } else { "OUTCOME CHANGED" },
                    d.endpoint_error_max_m,
                    d.endpoint_error_rms_m,
                    d.endpoint_error_final_m,
                    d.torque_peak_nm,
                    d.force_error_max_n,
                    d.force_error_max_settled_n
                );
            }
            None => {
                let _ =
                    writeln!(
                    s,
                    "verified at rtol {:.2e}: the tighter run ended {} ({}); no metric comparison",
                    v.rtol,
                    v.outcome,
                    if v.same_verdict { "same outcome" } else { "OUTCOME CHANGED" }
                );
            }
        }
    }
}

#[derive(Serialize)]
struct SummaryJson<'a> {
    program: Program,
    outcome: OutcomeJson<'a>,
    metrics: MetricsJson<'a>,
    accuracy: AccuracyJson,
    files: Vec<&'a str>,
    scenario: &'a armhand::scenario::ScenarioSpec,
}

/// `summary.json`: outcome, metrics, the files written, the scenario as resolved, the
/// program version. Figures that need a sample (none were recorded) are `null`; the file
/// never holds NaN or infinity.
pub fn json(
    sc: &Scenario,
    outcome: &Outcome,
    m: &Metrics,
    verification: Option<&Verification>,
    files: &[&str],
) -> String {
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
            endpoint_error_max_at_s: some(m.endpoint_error_max_t),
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
pub fn table(
    sc: &Scenario,
    outcome: &Outcome,
    m: &Metrics,
    verification: Option<&Verification>,
    dir: &str,
    files: &[&str],
) -> String {
    let mut s = String::new();
    let spec = sc.spec();
    let _ = writeln!(
        s,
        "armhand {} · scenario \"{}\" · {} samples at h = {} s",
        PROGRAM.version, spec.name, m.samples, spec.simulation.step
    );
    let _ = writeln!(s, "outcome: {outcome}");
    accuracy_lines(&mut s, sc, m, verification);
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
