//! `summary.json` and the terminal summary of a run.

use armhand::scenario::Scenario;
use armhand::simulation::summary::{accuracy, outcome_reached, RunSummary};
pub use armhand::simulation::summary::{Program, PROGRAM};
use armhand::simulation::verify::Verification;
use armhand::simulation::{Metrics, Outcome};
use std::fmt::Write as _;

/// `summary.json`: outcome, metrics, accuracy, the files written, the scenario as resolved,
/// the program version ([`RunSummary`], built by the library). Figures that need a sample
/// (none were recorded) are `null`; the file never holds NaN or infinity.
pub fn json(
    sc: &Scenario,
    outcome: &Outcome,
    m: &Metrics,
    verification: Option<&Verification>,
    files: &[&str],
) -> String {
    let s = RunSummary::new(sc, outcome, m, verification, files);
    let mut text = serde_json::to_string_pretty(&s).expect("summary serializes");
    text.push('\n');
    text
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
        "armhand {} · scenario \"{}\" · {} at h = {} s",
        PROGRAM.version,
        spec.name,
        crate::count(m.samples as u128, "sample"),
        spec.simulation.step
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
