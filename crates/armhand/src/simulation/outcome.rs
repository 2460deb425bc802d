//! What became of a run or a sweep's sample: why a run ended ([`Outcome`], and the [`Part`] a
//! numerical failure was in; re-exported by `sim`, which produces them), the one table of
//! outcome names ([`OutcomeKind::name`], which [`Outcome::kind`], the sweep's files and counts
//! and summary.json's `kind` all use) and the two renderings of an [`Outcome`]: the sentence
//! for a person (`Display`) and the one-line detail of a sweep's samples ([`Outcome::detail`]).

use crate::control::finger_loop::FingerFailure;
use crate::model::finger::Branch;
use crate::numerics::dopri5::FailureReason;
use serde::Serialize;

/// Which part of the system a numerical failure happened in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Part {
    /// The arm (inner loop).
    Arm,
    /// Finger `i` (1-based) of the hand (outer loop).
    Finger(usize),
}

impl core::fmt::Display for Part {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Part::Arm => write!(f, "arm"),
            Part::Finger(i) => write!(f, "finger {i}"),
        }
    }
}

/// Why a run ended. Only `Completed` is a success; the others are results too, never panics.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Outcome {
    /// The horizon was reached.
    Completed {
        /// the last sample's time, s.
        #[serde(rename = "t_s")]
        t: f64,
    },
    /// A state or signal became non-finite or ran past its limit.
    Diverged {
        /// time of the first bad sample, s.
        #[serde(rename = "t_s")]
        t: f64,
        /// where.
        part: Part,
        /// which quantity (for instance `"theta_dot_2"`).
        quantity: &'static str,
        /// its value, if finite (absent for NaN or infinity).
        value: Option<f64>,
        /// the limit it crossed (absent when the value is non-finite).
        limit: Option<f64>,
    },
    /// A finger's algebraic loop has no solution.
    NoLoopSolution {
        /// time, s.
        #[serde(rename = "t_s")]
        t: f64,
        /// finger (1-based).
        finger: usize,
    },
    /// A finger's algebraic loop has several solutions.
    SeveralLoopSolutions {
        /// time, s.
        #[serde(rename = "t_s")]
        t: f64,
        /// finger (1-based).
        finger: usize,
        /// the forces of the solutions, N.
        #[serde(rename = "forces_n")]
        forces: Vec<f64>,
    },
    /// A finger's algebraic loop is singular with a continuum of solutions.
    LoopContinuum {
        /// time, s.
        #[serde(rename = "t_s")]
        t: f64,
        /// finger (1-based).
        finger: usize,
    },
    /// A finger's actuator pressure left the operating branch.
    OffBranch {
        /// time, s.
        #[serde(rename = "t_s")]
        t: f64,
        /// finger (1-based).
        finger: usize,
        /// the actuator pressure `v = u_p + u_d`, kPa.
        #[serde(rename = "pressure_kpa")]
        pressure: f64,
        /// the operating branch.
        branch: Branch,
    },
    /// The integrator could not meet its tolerance: a failure of the numerics, not of the
    /// modelled system (no verdict on the controller).
    IntegratorFailure {
        /// the last time the integration reached, s.
        t: f64,
        /// the step last tried, s.
        step: f64,
        /// its error estimate, in units of the tolerance (absent if not finite).
        error: Option<f64>,
        /// why it stopped.
        reason: FailureReason,
    },
}

impl Outcome {
    /// The outcome of finger `finger` (1-based) failing at time `t` (s).
    pub fn of_finger(t: f64, finger: usize, e: FingerFailure) -> Outcome {
        match e {
            FingerFailure::NoSolution => Outcome::NoLoopSolution { t, finger },
            FingerFailure::SeveralSolutions { count, forces } => Outcome::SeveralLoopSolutions {
                t,
                finger,
                forces: forces[..count.min(4)].to_vec(),
            },
            FingerFailure::Continuum => Outcome::LoopContinuum { t, finger },
            // A pressure that overflowed is not a branch verdict: the loop's numbers ran out.
            FingerFailure::OffBranch { pressure, .. } if !pressure.is_finite() => {
                Outcome::Diverged {
                    t,
                    part: Part::Finger(finger),
                    quantity: "pressure",
                    value: None,
                    limit: None,
                }
            }
            FingerFailure::OffBranch { pressure, branch } => Outcome::OffBranch {
                t,
                finger,
                pressure,
                branch,
            },
        }
    }

    /// Whether the run reached its horizon.
    pub fn is_completed(&self) -> bool {
        matches!(self, Outcome::Completed { .. })
    }
    /// The time the run ended at, s: the last sample's for a completed run, the failing
    /// sample's otherwise.
    pub fn t(&self) -> f64 {
        match self {
            Outcome::Completed { t }
            | Outcome::Diverged { t, .. }
            | Outcome::NoLoopSolution { t, .. }
            | Outcome::SeveralLoopSolutions { t, .. }
            | Outcome::LoopContinuum { t, .. }
            | Outcome::OffBranch { t, .. }
            | Outcome::IntegratorFailure { t, .. } => *t,
        }
    }
    /// A short machine name: `completed`, `diverged`, `no-loop-solution`, … (the table of
    /// [`OutcomeKind::name`]).
    pub fn kind(&self) -> &'static str {
        OutcomeKind::of(self).name()
    }
}

/// What became of one sample. The first seven are [`Outcome::kind`]s of a run; the last two
/// are samples that were not run. `IntegratorFailure` is a run without a verdict: the
/// numerics could not meet their tolerance, so it is counted apart from the system's
/// failures ([`OutcomeKind::is_failure`] is false for it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OutcomeKind {
    /// The horizon was reached.
    Completed,
    /// A state or signal became non-finite or passed its limit.
    Diverged,
    /// A finger's algebraic loop had no solution.
    NoLoopSolution,
    /// A finger's algebraic loop had several solutions.
    SeveralLoopSolutions,
    /// A finger's algebraic loop was singular (a continuum of solutions).
    LoopContinuum,
    /// A finger's pressure left its operating branch.
    OffBranch,
    /// The integrator could not meet its tolerance (no verdict on the system).
    IntegratorFailure,
    /// Skipped: the sampled true arm is not physical (findings.md §4).
    NonPhysical,
    /// Skipped: the sampled scenario fails another check (for instance `hand.beta = 1`).
    Invalid,
}

impl OutcomeKind {
    /// The kind of a sample that was not run because its scenario was rejected with `e`:
    /// [`OutcomeKind::NonPhysical`] for a true arm outside the physical set, else
    /// [`OutcomeKind::Invalid`].
    pub fn of_rejected(e: &crate::scenario::ScenarioError) -> OutcomeKind {
        match e {
            crate::scenario::ScenarioError::NonPhysical(_) => OutcomeKind::NonPhysical,
            _ => OutcomeKind::Invalid,
        }
    }

    /// Every kind, in the order summaries list them.
    pub const ALL: [OutcomeKind; 9] = [
        OutcomeKind::Completed,
        OutcomeKind::Diverged,
        OutcomeKind::NoLoopSolution,
        OutcomeKind::SeveralLoopSolutions,
        OutcomeKind::LoopContinuum,
        OutcomeKind::OffBranch,
        OutcomeKind::IntegratorFailure,
        OutcomeKind::NonPhysical,
        OutcomeKind::Invalid,
    ];

    /// The machine name (`completed`, `diverged`, …, `non-physical`, `invalid`).
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Completed => "completed",
            OutcomeKind::Diverged => "diverged",
            OutcomeKind::NoLoopSolution => "no-loop-solution",
            OutcomeKind::SeveralLoopSolutions => "several-loop-solutions",
            OutcomeKind::LoopContinuum => "loop-continuum",
            OutcomeKind::OffBranch => "off-branch",
            OutcomeKind::IntegratorFailure => "integrator-failure",
            OutcomeKind::NonPhysical => "non-physical",
            OutcomeKind::Invalid => "invalid",
        }
    }

    /// The kind of a machine name.
    pub fn parse(name: &str) -> Option<OutcomeKind> {
        OutcomeKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The kind of a run's outcome.
    pub fn of(o: &Outcome) -> OutcomeKind {
        match o {
            Outcome::Completed { .. } => OutcomeKind::Completed,
            Outcome::Diverged { .. } => OutcomeKind::Diverged,
            Outcome::NoLoopSolution { .. } => OutcomeKind::NoLoopSolution,
            Outcome::SeveralLoopSolutions { .. } => OutcomeKind::SeveralLoopSolutions,
            Outcome::LoopContinuum { .. } => OutcomeKind::LoopContinuum,
            Outcome::OffBranch { .. } => OutcomeKind::OffBranch,
            Outcome::IntegratorFailure { .. } => OutcomeKind::IntegratorFailure,
        }
    }

    /// A run that did not reach its horizon because of the modelled system (a verdict on
    /// the controller); an integrator failure is not one.
    pub fn is_failure(self) -> bool {
        !matches!(
            self,
            OutcomeKind::Completed
                | OutcomeKind::IntegratorFailure
                | OutcomeKind::NonPhysical
                | OutcomeKind::Invalid
        )
    }

    /// A run that ended without a verdict: the integrator could not meet its tolerance.
    pub fn is_unresolved(self) -> bool {
        self == OutcomeKind::IntegratorFailure
    }

    /// A sample that was not run.
    pub fn is_skipped(self) -> bool {
        matches!(self, OutcomeKind::NonPhysical | OutcomeKind::Invalid)
    }
}

/// A time in seconds as a message shows it: the sample time without the round-off of `k h`
/// (at most nine decimals, trailing zeros dropped).
pub struct Seconds(pub f64);

impl core::fmt::Display for Seconds {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = format!("{:.9}", self.0);
        let s = s.trim_end_matches('0').trim_end_matches('.');
        f.write_str(if s == "-0" { "0" } else { s })
    }
}

impl core::fmt::Display for Outcome {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let t = Seconds(self.t());
        match self {
            Outcome::Completed { .. } => write!(f, "completed at t = {t} s"),
            Outcome::Diverged {
                part,
                quantity,
                value,
                limit,
                ..
            } => match (value, limit) {
                (Some(v), Some(l)) => write!(
                    f,
                    "diverged at t = {t} s: {part} {quantity} = {v:.6e} exceeds its limit {l:e}"
                ),
                _ => write!(f, "diverged at t = {t} s: {part} {quantity} is not finite"),
            },
            Outcome::NoLoopSolution { finger, .. } => write!(
                f,
                "finger {finger}: the algebraic loop has no solution at t = {t} s"
            ),
            Outcome::SeveralLoopSolutions { finger, forces, .. } => write!(
                f,
                "finger {finger}: the algebraic loop has {} solutions at t = {t} s (forces {:?} N); none is picked",
                forces.len(),
                forces
            ),
            Outcome::LoopContinuum { finger, .. } => write!(
                f,
                "finger {finger}: the algebraic loop is singular (a continuum of solutions) at t = {t} s"
            ),
            Outcome::OffBranch {
                finger,
                pressure,
                branch,
                ..
            } => write!(
                f,
                "finger {finger}: actuator pressure {pressure:.6} kPa left the {} branch at t = {t} s",
                branch.name()
            ),
            Outcome::IntegratorFailure {
                step,
                error,
                reason,
                ..
            } => {
                write!(
                    f,
                    "integrator failure at t = {t} s (not a verdict on the system): dopri5 could not meet its tolerance, {}; step {step:.3e} s",
                    reason.describe()
                )?;
                match error {
                    Some(e) => write!(f, ", error estimate {e:.3e} × tolerance"),
                    None => write!(f, ", error estimate not finite"),
                }
            }
        }
    }
}

impl Outcome {
    /// The part, finger or quantity the outcome names, on one line without commas (empty
    /// for a completed run): the `detail` column of a sweep's samples. [`Outcome`]'s
    /// `Display` is the sentence for a person; the numbers are written as it writes them
    /// (a pressure to 6 decimals, a diverged value to 7 significant digits).
    pub fn detail(&self) -> String {
        match self {
            Outcome::Completed { .. } => String::new(),
            Outcome::Diverged {
                part,
                quantity,
                value: Some(v),
                limit: Some(l),
                ..
            } => format!("{part} {quantity} = {v:.6e} exceeds {l:e}"),
            Outcome::Diverged { part, quantity, .. } => format!("{part} {quantity} not finite"),
            Outcome::NoLoopSolution { finger, .. } => format!("finger {finger}: no solution"),
            Outcome::SeveralLoopSolutions { finger, forces, .. } => {
                format!("finger {finger}: {} solutions", forces.len())
            }
            Outcome::LoopContinuum { finger, .. } => format!("finger {finger}: continuum"),
            Outcome::OffBranch {
                finger,
                pressure,
                branch,
                ..
            } => format!(
                "finger {finger}: pressure {pressure:.6} kPa left the {} branch",
                branch.name()
            ),
            Outcome::IntegratorFailure {
                step,
                error,
                reason,
                ..
            } => format!(
                "{}: step {step:.3e} s; error {}",
                reason.describe(),
                error.map_or("not finite".to_string(), |e| format!("{e:.3e}"))
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::finger::Branch;
    use crate::numerics::dopri5::FailureReason;
    use crate::simulation::Part;

    /// One outcome of every variant.
    fn every_outcome() -> Vec<Outcome> {
        vec![
            Outcome::Completed { t: 12.0 },
            Outcome::Diverged {
                t: 1.0,
                part: Part::Arm,
                quantity: "theta_dot_2",
                value: Some(2e3),
                limit: Some(1e3),
            },
            Outcome::NoLoopSolution { t: 1.0, finger: 2 },
            Outcome::SeveralLoopSolutions {
                t: 1.0,
                finger: 1,
                forces: vec![0.1, 0.2],
            },
            Outcome::LoopContinuum { t: 1.0, finger: 3 },
            Outcome::OffBranch {
                t: 1.0,
                finger: 1,
                pressure: -3.0,
                branch: Branch::Positive,
            },
            Outcome::IntegratorFailure {
                t: 1.0,
                step: 1e-9,
                error: None,
                reason: FailureReason::StepTooSmall,
            },
        ]
    }

    #[test]
    fn the_serialized_kind_is_the_tables_name() {
        let outcomes = every_outcome();
        for o in &outcomes {
            let json = serde_json::to_value(o).unwrap();
            assert_eq!(json["kind"], o.kind(), "{o:?}");
            assert_eq!(OutcomeKind::parse(o.kind()), Some(OutcomeKind::of(o)));
        }
        // Every run outcome's kind is in the table once, and the names are distinct.
        let run_kinds: Vec<OutcomeKind> = outcomes.iter().map(OutcomeKind::of).collect();
        assert_eq!(run_kinds, OutcomeKind::ALL[..7]);
        let mut names: Vec<&str> = OutcomeKind::ALL.iter().map(|k| k.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), OutcomeKind::ALL.len());
    }

    #[test]
    fn the_detail_is_one_line_naming_the_part() {
        let d: Vec<String> = every_outcome().iter().map(Outcome::detail).collect();
        assert_eq!(d[0], "");
        assert_eq!(d[1], "arm theta_dot_2 = 2.000000e3 exceeds 1e3");
        assert_eq!(d[2], "finger 2: no solution");
        assert_eq!(d[3], "finger 1: 2 solutions");
        assert_eq!(d[4], "finger 3: continuum");
        assert_eq!(
            d[5],
            "finger 1: pressure -3.000000 kPa left the positive branch"
        );
        assert_eq!(
            d[6],
            "the step fell below its floor: step 1.000e-9 s; error not finite"
        );
        assert!(d.iter().all(|s| !s.contains(['\n', ','])));
    }
}
