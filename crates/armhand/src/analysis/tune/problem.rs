//! The problem: a design point `x` in the box, evaluated on a fixed set of uncertainty
//! samples through the sweep's runner in lanes ([`Sweep::run_block`]).

use crate::analysis::check::{self, CheckSettings};
use crate::analysis::sweep::{OutcomeKind, SampleRow, Sweep, SweepError};
use crate::scenario::tune::{Metric, RequiredCondition, SolverKind, Statistic, TuneSpec};
use crate::scenario::uncertainty::{Method, ParamId};
use crate::scenario::{Scenario, ScenarioError, ScenarioSpec};
use crate::simulation::Metrics;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use thiserror::Error;

// The statistics' computation stands here, above the sweep's quantile; the scenario declares
// them only.
impl Statistic {
    /// The statistic of `values`, sorted in place; `None` if there is none.
    pub fn of(self, values: &mut [f64]) -> Option<f64> {
        if values.is_empty() {
            return None;
        }
        values.sort_unstable_by(f64::total_cmp);
        Some(match self {
            Statistic::Max => values[values.len() - 1],
            Statistic::Mean => values.iter().sum::<f64>() / values.len() as f64,
            Statistic::Quantile(q) => crate::analysis::sweep::quantile_nearest_rank(values, q),
        })
    }
}

/// Why a tune cannot start, or stopped.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TuneError {
    /// The scenario declares no `[tune]` section.
    #[error("the scenario has no [tune] section: declare the design parameters, the objective and the constraints")]
    NoTune,
    /// The scenario or its `[tune]` section is invalid.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A sample set cannot be built.
    #[error("{0}")]
    Sweep(#[from] SweepError),
    /// A recorded evaluation does not match the one the solver asks for.
    #[error("recorded evaluation {index} was made at another design point ({recorded:?}) than the solver asks for now ({asked:?}): the journal belongs to another tune")]
    Replay {
        /// The evaluation's index.
        index: u64,
        /// The recorded point.
        recorded: Vec<f64>,
        /// The point asked for.
        asked: Vec<f64>,
    },
    /// The observer failed (for instance, writing a journal): its own error, kept whole.
    #[error("{0}")]
    Observer(ObserverError),
    /// The solver reported an error.
    #[error("solver: {0}")]
    Solver(SolverError),
}

/// An observer's error ([`super::TuneObserver::evaluated`]), of the observer's own type:
/// [`ObserverError::source_ref`] hands it back for a downcast. Shown as that error. Two are
/// equal when they are the same error (one `Arc`).
#[derive(Debug, Clone)]
pub struct ObserverError(Arc<dyn std::error::Error + Send + Sync>);

impl ObserverError {
    /// Wraps the observer's error.
    pub fn new(e: impl std::error::Error + Send + Sync + 'static) -> ObserverError {
        ObserverError(Arc::new(e))
    }
    /// The observer's error (`downcast_ref` it to its type).
    pub fn source_ref(&self) -> &(dyn std::error::Error + Send + Sync + 'static) {
        &*self.0
    }
}

impl std::fmt::Display for ObserverError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl std::error::Error for ObserverError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&*self.0)
    }
}

impl PartialEq for ObserverError {
    fn eq(&self, other: &ObserverError) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// Where in the solver's run an error arose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverStage {
    /// Building the solver from the tune's settings (Nelder–Mead's simplex, its tolerance).
    Setup,
    /// The solver's first step (`init`: the swarm, the simplex evaluated).
    Init,
    /// A later iteration.
    Iterate,
}

/// The kind of argmin's error ([`argmin::core::ArgminError`], mirrored: argmin's is
/// neither `Clone` nor `PartialEq`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverErrorKind {
    /// A parameter the solver refuses.
    InvalidParameter,
    /// A function the solver does not implement.
    NotImplemented,
    /// Something used before it was initialised.
    NotInitialized,
    /// A condition the solver requires does not hold.
    ConditionViolated,
    /// A checkpoint was not found.
    CheckpointNotFound,
    /// A likely bug in argmin.
    PotentialBug,
    /// An error argmin deems impossible.
    Impossible,
    /// An error of another type (none of argmin's).
    Other,
}

/// The solver's error: which solver, at which stage, of which kind, and argmin's message.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{message}")]
pub struct SolverError {
    /// The declared solver.
    pub solver: SolverKind,
    /// Where it failed.
    pub stage: SolverStage,
    /// argmin's kind of error.
    pub kind: SolverErrorKind,
    /// argmin's message, as it shows it.
    pub message: String,
}

impl SolverError {
    /// argmin's error `e`, raised by `solver` at `stage`.
    pub fn from_argmin(
        solver: SolverKind,
        stage: SolverStage,
        e: &argmin::core::Error,
    ) -> SolverError {
        use argmin::core::ArgminError as A;
        let kind = match e.downcast_ref::<A>() {
            Some(A::InvalidParameter { .. }) => SolverErrorKind::InvalidParameter,
            Some(A::NotImplemented { .. }) => SolverErrorKind::NotImplemented,
            Some(A::NotInitialized { .. }) => SolverErrorKind::NotInitialized,
            Some(A::ConditionViolated { .. }) => SolverErrorKind::ConditionViolated,
            Some(A::CheckpointNotFound { .. }) => SolverErrorKind::CheckpointNotFound,
            Some(A::PotentialBug { .. }) => SolverErrorKind::PotentialBug,
            Some(A::ImpossibleError { .. }) => SolverErrorKind::Impossible,
            Some(_) | None => SolverErrorKind::Other,
        };
        SolverError {
            solver,
            stage,
            kind,
            message: e.to_string(),
        }
    }
}

/// One constraint's value for one candidate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConstraintValue {
    /// `completed`, `torque_peak_nm`, `pressure_peak_kpa`, `robust-stability finger 1`,
    /// `branch finger 1`, `physical`.
    pub name: String,
    /// The figure (`None` when it cannot be computed, e.g. no completed sample).
    pub value: Option<f64>,
    /// `≥ 0.95`, `≤ 60 N·m`, `< 1`, `≥ 0 into the positive branch`.
    pub bound: String,
    /// Whether it holds.
    pub holds: bool,
    /// How far it is from holding, in the bound's relative units (0 when it holds).
    pub violation: f64,
}

/// One candidate's evaluation on the tuning samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Position in the tune: 0 is the scenario's own design, then the solver's candidates.
    pub index: u64,
    /// The design parameters' values, in declaration order (their units).
    pub x: Vec<f64>,
    /// `Σ weight · statistic`, `None` if a term has no completed sample.
    pub objective: Option<f64>,
    /// Each term's statistic before its weight.
    pub terms: Vec<Option<f64>>,
    /// The constraints, in a fixed order.
    pub constraints: Vec<ConstraintValue>,
    /// Whether every constraint holds and the objective is defined.
    pub feasible: bool,
    /// The sum of the constraints' violations.
    pub violation: f64,
    /// Samples per outcome, in [`OutcomeKind::ALL`]'s order.
    pub counts: Vec<u64>,
    /// 99 % quantile of `endpoint_error_max` over the completed samples (m), for the
    /// trade-off figure.
    pub endpoint_error_q99: Option<f64>,
    /// Largest `torque_peak` over the completed samples (N·m).
    pub torque_peak_max: Option<f64>,
}

impl Evaluation {
    /// The number the solver minimises: every feasible candidate ranks before every
    /// infeasible one; feasible ones by the objective `J` (as `J / (1 + J)`, a monotone map
    /// into [0, 1)), infeasible ones by their violation (as `1 + V`). The solvers compare
    /// costs only, so the map changes none of their decisions.
    pub fn merit(&self) -> f64 {
        match (self.feasible, self.objective) {
            (true, Some(j)) => j / (1.0 + j),
            _ => 1.0 + self.violation.max(f64::MIN_POSITIVE),
        }
    }
}

/// A candidate's figures on one sample set, with the per-sample values kept (for the
/// out-of-sample comparison).
#[derive(Debug, Clone, PartialEq)]
pub struct SetRun {
    /// The evaluation (index 0).
    pub evaluation: Evaluation,
    /// Per metric ([`Metric::ALL`]'s order), its values over the completed samples, sorted.
    pub values: Vec<Vec<f64>>,
    /// Samples that were run (not skipped).
    pub run: u64,
}

/// The values of every metric of one completed sample.
fn metric_values(row: &SampleRow, m: Option<&Metrics>) -> Option<[Option<f64>; 7]> {
    let s = row.metrics.as_ref()?;
    let pressure = m.map(|m| {
        m.fingers
            .iter()
            .map(|f| f.pressure_min.abs().max(f.pressure_max.abs()))
            .fold(0.0, f64::max)
    });
    Some([
        Some(s.endpoint_error_max),
        Some(s.endpoint_error_rms),
        Some(s.endpoint_error_final),
        Some(s.force_error_max),
        s.force_error_max_settled,
        Some(s.torque_peak[0].max(s.torque_peak[1])),
        pressure,
    ])
}

/// The tuning problem: the base scenario, the design box, the objective and constraints.
#[derive(Debug, Clone)]
pub struct TuneProblem {
    base: Scenario,
    spec: TuneSpec,
    ids: Vec<ParamId>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    start: Vec<f64>,
    physical: Option<check::Condition>,
}

impl TuneProblem {
    /// The problem a scenario declares in its `[tune]` section.
    pub fn new(sc: &Scenario) -> Result<TuneProblem, TuneError> {
        let spec = sc.spec().tune.clone().ok_or(TuneError::NoTune)?;
        spec.validate(sc.spec())?;
        let mut base_spec = sc.spec().clone();
        base_spec.tune = None;
        let base = sc.with_spec(base_spec)?;
        let ids = spec.ids();
        let lo = spec.parameters.iter().map(|p| p.bounds[0]).collect();
        let hi = spec.parameters.iter().map(|p| p.bounds[1]).collect();
        let start = ids
            .iter()
            .map(|id| id.get(base.spec()).expect("a tunable field"))
            .collect();
        // M(θ) over the declared box does not depend on any tunable field: computed once.
        let physical = spec
            .constraints
            .conditions
            .contains(&RequiredCondition::Physical)
            .then(|| check::arm::physical(&base, &CheckSettings::default()));
        let p = TuneProblem {
            base,
            spec,
            ids,
            lo,
            hi,
            start,
            physical,
        };
        // Every sample set is buildable at the box's bounds before anything runs.
        p.sweep(&p.lo.clone(), p.spec.samples, p.spec.seed, None)?;
        Ok(p)
    }

    /// The `[tune]` declaration.
    pub fn spec(&self) -> &TuneSpec {
        &self.spec
    }

    /// The design parameters' names.
    pub fn names(&self) -> Vec<String> {
        self.ids.iter().map(|id| id.name()).collect()
    }

    /// Lower bounds of the box.
    pub fn lower(&self) -> &[f64] {
        &self.lo
    }

    /// Upper bounds of the box.
    pub fn upper(&self) -> &[f64] {
        &self.hi
    }

    /// The scenario's own design (the paper's, for the paper's scenario).
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// The base scenario (without its `[tune]` section).
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// `x` clamped into the box.
    pub fn clamp(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
            .collect()
    }

    /// The point of the unit cube `u` in the box: `lo + u (hi − lo)`, clamped.
    pub fn from_unit(&self, u: &[f64]) -> Vec<f64> {
        let x: Vec<f64> = u
            .iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(&u, (&lo, &hi))| lo + u.clamp(0.0, 1.0) * (hi - lo))
            .collect();
        self.clamp(&x)
    }

    /// `x` in the unit cube.
    pub fn to_unit(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .map(|(&v, (&lo, &hi))| ((v - lo) / (hi - lo)).clamp(0.0, 1.0))
            .collect()
    }

    /// The whole scenario with design `x` (its `[tune]` section kept, so that the file is
    /// tuned again as it is).
    pub fn design_spec(&self, x: &[f64]) -> ScenarioSpec {
        let mut s = self.base.spec().clone();
        for (id, &v) in self.ids.iter().zip(x) {
            id.set(&mut s, v);
        }
        s.tune = Some(self.spec.clone());
        s
    }

    /// The sample set of design `x`: `samples` samples of the declared set from `seed`, or
    /// the box's corners (`method = Some(Method::Corners)`). The samples do not depend on
    /// `x`: every candidate sees the same ones (common random numbers).
    pub fn sweep(
        &self,
        x: &[f64],
        samples: u64,
        seed: u64,
        method: Option<Method>,
    ) -> Result<Sweep, TuneError> {
        let mut s = self.design_spec(x);
        s.tune = None;
        let count = match method {
            Some(m) => {
                s.uncertainty.method = m;
                None
            }
            None => Some(samples),
        };
        let sc = self.base.with_spec(s)?;
        Ok(Sweep::new(sc, count, seed)?)
    }

    /// Evaluates designs `xs` on the tuning samples, every (candidate, sample) pair on
    /// `pool` at once; the result is in the order of `xs`, and does not depend on the
    /// number of threads. `first` is the index of the first.
    pub fn evaluate(
        &self,
        pool: &rayon::ThreadPool,
        xs: &[Vec<f64>],
        first: u64,
    ) -> Result<Vec<Evaluation>, TuneError> {
        let sweeps = xs
            .iter()
            .map(|x| self.sweep(x, self.spec.samples, self.spec.seed, None))
            .collect::<Result<Vec<_>, _>>()?;
        let runs = self.run_sets(pool, &sweeps);
        Ok(runs
            .into_iter()
            .zip(xs)
            .enumerate()
            .map(|(k, (r, x))| {
                let mut e = r.evaluation;
                e.index = first + k as u64;
                e.x = x.clone();
                e
            })
            .collect())
    }

    /// Runs every sample of every sweep on `pool` and summarises each sweep.
    pub fn run_sets(&self, pool: &rayon::ThreadPool, sweeps: &[Sweep]) -> Vec<SetRun> {
        let lens: Vec<u64> = sweeps.iter().map(|s| s.len()).collect();
        // One task per block of samples, run in the sweep's lanes (the rows are each
        // sample's own run to the bit, whatever the lanes: `Sweep::run_block`).
        let tasks: Vec<(usize, std::ops::Range<u64>)> = sweeps
            .iter()
            .enumerate()
            .flat_map(|(c, s)| s.blocks(0..s.len()).map(move |r| (c, r)))
            .collect();
        let (rows, checks): (Vec<_>, Vec<_>) = pool.install(|| {
            rayon::join(
                || {
                    tasks
                        .par_iter()
                        .map(|(c, r)| sweeps[*c].run_block(r.clone()))
                        .collect::<Vec<_>>()
                        .into_iter()
                        .flatten()
                        .collect::<Vec<_>>()
                },
                || {
                    sweeps
                        .par_iter()
                        .map(|s| self.check_constraints(s.base()))
                        .collect::<Vec<_>>()
                },
            )
        });
        let mut out = Vec::with_capacity(sweeps.len());
        let mut rows = rows.into_iter();
        for (n, checks) in lens.into_iter().zip(checks) {
            let set: Vec<_> = rows.by_ref().take(n as usize).collect();
            out.push(self.summarise(&set, checks));
        }
        out
    }

    /// The constraints that `check` computes for the design's nominal scenario, in the
    /// order of the declared conditions, per finger: `robust-stability` and `branch`
    /// (physicality does not depend on the design: see [`TuneProblem::summarise`]). Each is
    /// `check`'s own condition for that finger, computed without the simulation `check`
    /// runs for its tracking figures.
    fn check_constraints(&self, sc: &Scenario) -> Vec<ConstraintValue> {
        let fingers = sc.spec().hand.fingers.len();
        let mut out = Vec::new();
        for k in &self.spec.constraints.conditions {
            match k {
                RequiredCondition::RobustStability => {
                    for i in 0..fingers {
                        let c = check::hand::robust_stability_condition(sc, i);
                        let violation = match c.figure {
                            _ if c.holds => 0.0,
                            Some(f) => (f - 1.0).max(1e-12),
                            None => 1.0,
                        };
                        out.push(ConstraintValue {
                            name: format!("robust-stability finger {}", i + 1),
                            value: c.figure,
                            bound: c.bound.clone(),
                            holds: c.holds,
                            violation,
                        });
                    }
                }
                RequiredCondition::Branch => {
                    out.extend((0..fingers).map(|i| branch_constraint(sc, i)));
                }
                RequiredCondition::Physical => {}
            }
        }
        out
    }

    /// The evaluation of one design from its samples' rows and its `check` constraints.
    fn summarise(
        &self,
        set: &[(SampleRow, Option<Metrics>)],
        checks: Vec<ConstraintValue>,
    ) -> SetRun {
        let mut counts = vec![0u64; OutcomeKind::ALL.len()];
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); Metric::ALL.len()];
        for (row, m) in set {
            let k = OutcomeKind::ALL
                .iter()
                .position(|k| *k == row.kind)
                .expect("listed");
            counts[k] += 1;
            if row.kind != OutcomeKind::Completed {
                continue;
            }
            if let Some(v) = metric_values(row, m.as_ref()) {
                for (slot, v) in values.iter_mut().zip(v) {
                    if let Some(v) = v {
                        slot.push(v);
                    }
                }
            }
        }
        for v in &mut values {
            v.sort_unstable_by(f64::total_cmp);
        }
        let of = |m: Metric, s: Statistic| {
            let mut v = values[Metric::ALL.iter().position(|k| *k == m).expect("listed")].clone();
            s.of(&mut v)
        };
        let terms: Vec<Option<f64>> = self
            .spec
            .objective
            .iter()
            .map(|t| of(t.metric, t.stat()))
            .collect();
        let objective = terms
            .iter()
            .zip(&self.spec.objective)
            .try_fold(0.0, |acc, (v, t)| v.map(|v| acc + t.weight * v));
        let skipped: u64 = OutcomeKind::ALL
            .iter()
            .zip(&counts)
            .filter(|(k, _)| k.is_skipped())
            .map(|(_, c)| c)
            .sum();
        let run = set.len() as u64 - skipped;
        let completed = counts[0];
        let c = &self.spec.constraints;
        let mut constraints = Vec::new();
        let frac = if run == 0 {
            0.0
        } else {
            completed as f64 / run as f64
        };
        constraints.push(ConstraintValue {
            name: "completed".into(),
            value: Some(frac),
            bound: format!("≥ {}", c.completed),
            holds: frac >= c.completed,
            violation: (c.completed - frac).max(0.0),
        });
        for (name, bound, m, unit) in [
            ("torque_peak_nm", c.torque_peak, Metric::TorquePeak, "N·m"),
            (
                "pressure_peak_kpa",
                c.pressure_peak,
                Metric::PressurePeak,
                "kPa",
            ),
        ] {
            let Some(b) = bound else { continue };
            let v = of(m, Statistic::Max);
            let (holds, violation) = match v {
                Some(v) => (v <= b, (v / b - 1.0).max(0.0)),
                None => (false, 1.0),
            };
            constraints.push(ConstraintValue {
                name: name.into(),
                value: v,
                bound: format!("≤ {b} {unit}"),
                holds,
                violation,
            });
        }
        let mut checks = checks.into_iter();
        for k in &c.conditions {
            match k {
                RequiredCondition::RobustStability | RequiredCondition::Branch => {
                    let fingers = self.base.spec().hand.fingers.len();
                    constraints.extend(checks.by_ref().take(fingers));
                }
                RequiredCondition::Physical => {
                    let p = self.physical.as_ref().expect("computed when required");
                    constraints.push(ConstraintValue {
                        name: "physical".into(),
                        value: p.figure,
                        bound: p.bound.clone(),
                        holds: p.holds,
                        violation: if p.holds { 0.0 } else { 1.0 },
                    });
                }
            }
        }
        let violation: f64 = constraints.iter().map(|c| c.violation).sum();
        let feasible = objective.is_some() && constraints.iter().all(|c| c.holds);
        SetRun {
            evaluation: Evaluation {
                index: 0,
                x: Vec::new(),
                objective,
                terms,
                constraints,
                feasible,
                violation,
                counts,
                endpoint_error_q99: of(Metric::EndpointErrorMax, Statistic::Quantile(0.99)),
                torque_peak_max: of(Metric::TorquePeak, Statistic::Max),
            },
            values,
            run,
        }
    }
}

/// The `branch` constraint of finger `i`: `check`'s `branch` condition for the design's
/// nominal scenario `sc`, a worst case over the declared Δ interval of the operating
/// branch (the commanded pressure at `t = 0` and at the observers' first two updates, the
/// observer's transient contraction, the steady state; check/hand.rs). It is not the
/// share of tuning samples that leave the branch: that share is reported with the outcome
/// counts, and the condition can fail when no tuning sample happens to lie in the part of
/// the interval that leaves. The value is the worst pressure into the branch (kPa, ≥ 0 on
/// it); the violation is how far below the branch it goes, per kPa, or 1 when the
/// pressures stay on the branch but the transient or the steady state does not.
pub fn branch_constraint(sc: &Scenario, i: usize) -> ConstraintValue {
    let c = check::hand::branch_condition(sc, i);
    let violation = match c.figure {
        _ if c.holds => 0.0,
        Some(f) if f < 0.0 => (-f).max(1e-12),
        _ => 1.0,
    };
    ConstraintValue {
        name: format!("branch finger {}", i + 1),
        value: c.figure,
        bound: c.bound.clone(),
        holds: c.holds,
        violation,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replay_mismatch_keeps_both_points() {
        let e = TuneError::Replay {
            index: 2,
            recorded: vec![400.0, 2.5],
            asked: vec![401.0, 2.5],
        };
        assert_eq!(
            e.to_string(),
            "recorded evaluation 2 was made at another design point ([400.0, 2.5]) than the \
             solver asks for now ([401.0, 2.5]): the journal belongs to another tune"
        );
    }

    #[test]
    fn an_argmin_error_keeps_its_kind_stage_and_message() {
        let e: argmin::core::Error = argmin::core::ArgminError::InvalidParameter {
            text: "`Nelder-Mead`: sd_tolerance must be >= 0.".into(),
        }
        .into();
        let s = SolverError::from_argmin(SolverKind::NelderMead, SolverStage::Setup, &e);
        assert_eq!(s.kind, SolverErrorKind::InvalidParameter);
        assert_eq!(s.stage, SolverStage::Setup);
        assert_eq!(s.solver, SolverKind::NelderMead);
        // Shown as before: argmin's own message after `solver: `.
        assert_eq!(TuneError::Solver(s).to_string(), format!("solver: {e}"));
        let other = argmin::core::Error::msg("a cost that failed");
        let s = SolverError::from_argmin(SolverKind::ParticleSwarm, SolverStage::Iterate, &other);
        assert_eq!(s.kind, SolverErrorKind::Other);
        assert_eq!(s.message, "a cost that failed");
    }
}
