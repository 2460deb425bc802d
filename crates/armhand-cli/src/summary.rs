//! `summary.json` and the terminal summary of a run.

use armhand::scenario::Scenario;
use armhand::sim::{Metrics, Outcome};
use armhand::summary::{outcome_reached, RunSummary};
pub use armhand::summary::{Program, PROGRAM};
use std::fmt::Write as _;

/// `summary.json`: outcome, metrics, the files written, the scenario as resolved, the
/// program version ([`RunSummary`], built by the library). Figures that need a sample
/// (none were recorded) are `null`; the file never holds NaN or infinity.
pub fn json(sc: &Scenario, outcome: &Outcome, m: &Metrics, files: &[&str]) -> String {
    let s = RunSummary::new(sc, outcome, m, files);
    let mut text = serde_json::to_string_pretty(&s).expect("summary serializes");
    text.push('\n');
    text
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
