//! Robust design: search the design parameters (`arm.kp`, `arm.kd`, `arm.ki`, `hand.beta`)
//! for the best figures over the declared uncertainty set, under the paper's own conditions.
//!
//! Four separate things, as in argmin:
//! - the declaration, [`TuneSpec`] (the scenario's `[tune]` section, validated with it);
//! - the problem, [`TuneProblem`]: a design point evaluated on a fixed set of uncertainty
//!   samples, every candidate on the same samples (common random numbers), through the
//!   sweep's per-sample runner ([`crate::analysis::sweep::Sweep::run_sample_metrics`]); its
//!   [`Evaluation`] holds the objective (weighted statistics of chosen metrics over the
//!   completed samples), the constraints (completed fraction, peak torque, peak pressure,
//!   `check`'s robust stability per finger, the branch, physicality) and the outcome counts;
//! - the solver: argmin's particle swarm or Nelder–Mead, seeded, in the unit cube;
//! - the driver loop, [`tune`], with a [`TuneObserver`] that sees every evaluation (a
//!   progress bar, a journal) and can replay recorded ones after an interruption.
//!
//! An infeasible problem is a status ([`TuneStatus::Infeasible`], with the least-violated
//! candidate), not an error. [`TuneProblem::validate`] re-evaluates the result on an
//! independent larger sample set and on the box's corners ([`validation`]).

mod driver;
mod problem;
pub mod validation;

pub use crate::scenario::tune::{
    ConstraintSpec, DesignParameter, Metric, ObjectiveTerm, RequiredCondition, SolverKind,
    Statistic, StatisticKind, TuneSpec, MAX_BATCH_RUNS, MAX_EVALUATIONS, MAX_RUNS, MAX_SAMPLES,
    TUNABLE,
};
pub use driver::{best_of, tune, Silent, TuneObserver, TuneResult, TuneStatus, TuneStop};
pub use problem::{
    branch_constraint, ConstraintValue, Evaluation, ObserverError, SetRun, SolverError,
    SolverErrorKind, SolverStage, TuneError, TuneProblem,
};
