//! The driver loop: argmin's solver (particle swarm or Nelder–Mead) steps on the problem's
//! cost; an observer sees every evaluation as it is made, and may hand back evaluations
//! recorded by an earlier, interrupted tune (a journal), which are then used instead of
//! running them again.
//!
//! The solvers work in the unit cube `[0, 1]^d` (mapped affinely onto the box), so that
//! parameters of different scales (a `Kp` in the hundreds, a `β` between 2 and 3) move
//! alike. Both are deterministic: the swarm draws from ChaCha8 seeded with `tune.seed`,
//! Nelder–Mead draws nothing; every candidate's figures are a pure function of its design
//! point, so the whole sequence of evaluations is the same for any thread count, and a
//! replayed prefix gives the same decisions as the original run.

use super::problem::{Evaluation, ObserverError, SolverError, SolverStage, TuneError, TuneProblem};
use crate::scenario::tune::SolverKind;
use argmin::core::{
    CostFunction, IterState, PopulationState, Problem, Solver, State, TerminationReason,
    TerminationStatus,
};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::cell::RefCell;

/// Watches the evaluations of a tune (progress, a journal). The solver does not know it.
pub trait TuneObserver {
    /// An evaluation recorded earlier for index `index`, if any (from a journal); the driver
    /// checks that its design point is the one asked for.
    fn recorded(&mut self, _index: u64) -> Option<Evaluation> {
        None
    }
    /// Called once per evaluation, in index order; `replayed` when it came from
    /// [`TuneObserver::recorded`]. An error stops the tune
    /// ([`TuneError::Observer`], the error kept whole).
    fn evaluated(&mut self, e: &Evaluation, replayed: bool) -> Result<(), ObserverError>;
}

/// An observer that watches nothing.
pub struct Silent;
impl TuneObserver for Silent {
    fn evaluated(&mut self, _e: &Evaluation, _replayed: bool) -> Result<(), ObserverError> {
        Ok(())
    }
}

/// Whether a feasible design was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TuneStatus {
    /// The best evaluation meets every constraint.
    Feasible,
    /// No evaluation meets every constraint; the best is the least violated.
    Infeasible,
}

impl TuneStatus {
    /// `feasible`, `infeasible`.
    pub fn name(self) -> &'static str {
        match self {
            TuneStatus::Feasible => "feasible",
            TuneStatus::Infeasible => "infeasible",
        }
    }
}

/// Why a tune stopped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TuneStop {
    /// The evaluation budget was spent.
    Budget,
    /// The solver stopped by itself, for argmin's reason.
    Solver(TerminationReason),
}

impl std::fmt::Display for TuneStop {
    /// `evaluation budget reached`, `the solver stopped: Solver converged`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TuneStop::Budget => f.write_str("evaluation budget reached"),
            TuneStop::Solver(r) => write!(f, "the solver stopped: {r}"),
        }
    }
}

/// What a tune found.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneResult {
    /// Every evaluation, in order (0: the scenario's own design).
    pub evaluations: Vec<Evaluation>,
    /// Index of the best: the feasible one with the smallest objective, else the one with
    /// the smallest violation (lowest index on ties).
    pub best: usize,
    /// Feasible or not.
    pub status: TuneStatus,
    /// Why the solver stopped.
    pub stop: TuneStop,
    /// Evaluations taken from the observer's record.
    pub replayed: u64,
}

impl TuneResult {
    /// The best evaluation.
    pub fn best(&self) -> &Evaluation {
        &self.evaluations[self.best]
    }
}

/// The best of `evals` by [`Evaluation::merit`] (lowest index on ties).
pub fn best_of(evals: &[Evaluation]) -> usize {
    let mut best = 0;
    for (i, e) in evals.iter().enumerate() {
        if e.merit() < evals[best].merit() {
            best = i;
        }
    }
    best
}

struct Log<'o> {
    evaluations: Vec<Evaluation>,
    observer: &'o mut dyn TuneObserver,
    error: Option<TuneError>,
    replayed: u64,
}

/// The cost argmin sees: evaluations in the unit cube, through the problem, recorded.
struct Cost<'a, 'o> {
    problem: &'a TuneProblem,
    pool: &'a rayon::ThreadPool,
    /// Evaluations allowed in all (the scenario's design included).
    budget: u64,
    log: RefCell<Log<'o>>,
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

impl Cost<'_, '_> {
    /// Evaluates the points of the box `xs` (in order), past the budget or after an error
    /// returns `+∞` without evaluating (the driver stops after this step).
    fn request(&self, xs: Vec<Vec<f64>>) -> Vec<f64> {
        let mut log = self.log.borrow_mut();
        let first = log.evaluations.len() as u64;
        let allowed = if log.error.is_some() {
            0
        } else {
            (self.budget.saturating_sub(first) as usize).min(xs.len())
        };
        let mut todo = Vec::new();
        let mut got: Vec<Option<Evaluation>> = Vec::with_capacity(allowed);
        for (k, x) in xs.iter().take(allowed).enumerate() {
            let index = first + k as u64;
            match log.observer.recorded(index) {
                Some(e) if bits(&e.x) == bits(x) && e.index == index => got.push(Some(e)),
                Some(e) => {
                    log.error = Some(TuneError::Replay {
                        index,
                        recorded: e.x,
                        asked: x.clone(),
                    });
                    return vec![f64::INFINITY; xs.len()];
                }
                None => {
                    todo.push(x.clone());
                    got.push(None);
                }
            }
        }
        // Every point not recorded is evaluated in one parallel batch; indices follow the
        // order asked for.
        let start_fresh = first + got.iter().position(Option::is_none).unwrap_or(got.len()) as u64;
        let fresh = if todo.is_empty() {
            Vec::new()
        } else {
            match self.problem.evaluate(self.pool, &todo, start_fresh) {
                Ok(v) => v,
                Err(e) => {
                    log.error = Some(e);
                    return vec![f64::INFINITY; xs.len()];
                }
            }
        };
        let mut fresh = fresh.into_iter();
        let mut costs = Vec::with_capacity(xs.len());
        for (k, g) in got.into_iter().enumerate() {
            let index = first + k as u64;
            let (mut e, replayed) = match g {
                Some(e) => (e, true),
                None => (fresh.next().expect("one per point"), false),
            };
            e.index = index;
            if replayed {
                log.replayed += 1;
            }
            if let Err(m) = log.observer.evaluated(&e, replayed) {
                log.error = Some(TuneError::Observer(m));
                costs.resize(xs.len(), f64::INFINITY);
                return costs;
            }
            costs.push(e.merit());
            log.evaluations.push(e);
        }
        costs.resize(xs.len(), f64::INFINITY);
        costs
    }

    fn exhausted(&self) -> bool {
        let log = self.log.borrow();
        log.error.is_some() || log.evaluations.len() as u64 >= self.budget
    }
}

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.request(vec![self.problem.from_unit(u)])[0])
    }

    fn bulk_cost<P>(&self, us: &[P]) -> Result<Vec<f64>, argmin::core::Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
    {
        Ok(self.request(
            us.iter()
                .map(|u| self.problem.from_unit(u.borrow()))
                .collect(),
        ))
    }
}

/// Steps `solver` (the declared `kind`) from `state` until the budget is spent or the solver
/// stops by itself.
fn drive<S, St>(
    kind: SolverKind,
    mut solver: S,
    problem: &mut Problem<Cost<'_, '_>>,
    state: St,
) -> Result<TuneStop, TuneError>
where
    S: for<'a, 'o> Solver<Cost<'a, 'o>, St>,
    St: State,
{
    let err = |stage| {
        move |e: argmin::core::Error| TuneError::Solver(SolverError::from_argmin(kind, stage, &e))
    };
    let (mut state, _) = solver
        .init(problem, state)
        .map_err(err(SolverStage::Init))?;
    loop {
        let cost = problem.problem.as_ref().expect("the problem is in place");
        if cost.exhausted() {
            return Ok(TuneStop::Budget);
        }
        if let TerminationStatus::Terminated(reason) = solver.terminate(&state) {
            return Ok(TuneStop::Solver(reason));
        }
        let (next, _) = solver
            .next_iter(problem, state)
            .map_err(err(SolverStage::Iterate))?;
        state = next;
    }
}

/// Tunes `problem` on `pool`: evaluates the scenario's own design, then lets the declared
/// solver spend the candidate budget; returns every evaluation and the best.
pub fn tune(
    problem: &TuneProblem,
    pool: &rayon::ThreadPool,
    observer: &mut dyn TuneObserver,
) -> Result<TuneResult, TuneError> {
    let spec = problem.spec();
    let cost = Cost {
        problem,
        pool,
        budget: spec.evaluations + 1,
        log: RefCell::new(Log {
            evaluations: Vec::new(),
            observer,
            error: None,
            replayed: 0,
        }),
    };
    // Evaluation 0: the design as the scenario declares it.
    cost.request(vec![problem.start().to_vec()]);
    let d = problem.start().len();
    let mut argmin_problem = Problem::new(cost);
    let stop = match spec.solver {
        SolverKind::ParticleSwarm => {
            let swarm = ParticleSwarm::new((vec![0.0; d], vec![1.0; d]), spec.particles as usize)
                .with_rng_generator(ChaCha8Rng::seed_from_u64(spec.seed));
            drive::<_, PopulationState<Particle<Vec<f64>, f64>, f64>>(
                spec.solver,
                swarm,
                &mut argmin_problem,
                PopulationState::new(),
            )?
        }
        SolverKind::NelderMead => {
            let u0 = problem.to_unit(problem.start());
            let mut simplex = vec![u0.clone()];
            for i in 0..d {
                let mut v = u0.clone();
                v[i] = if v[i] + 0.25 <= 1.0 {
                    v[i] + 0.25
                } else {
                    v[i] - 0.25
                };
                simplex.push(v);
            }
            let nm = NelderMead::new(simplex)
                .with_sd_tolerance(1e-12)
                .map_err(|e| {
                    TuneError::Solver(SolverError::from_argmin(
                        spec.solver,
                        SolverStage::Setup,
                        &e,
                    ))
                })?;
            drive::<_, IterState<Vec<f64>, (), (), (), (), f64>>(
                spec.solver,
                nm,
                &mut argmin_problem,
                IterState::new(),
            )?
        }
    };
    let cost = argmin_problem
        .take_problem()
        .expect("the problem is in place");
    let log = cost.log.into_inner();
    if let Some(e) = log.error {
        return Err(e);
    }
    let evaluations = log.evaluations;
    let best = best_of(&evaluations);
    let status = if evaluations[best].feasible {
        TuneStatus::Feasible
    } else {
        TuneStatus::Infeasible
    };
    Ok(TuneResult {
        evaluations,
        best,
        status,
        stop,
        replayed: log.replayed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stop_is_shown_as_before() {
        assert_eq!(TuneStop::Budget.to_string(), "evaluation budget reached");
        assert_eq!(
            TuneStop::Solver(TerminationReason::SolverConverged).to_string(),
            "the solver stopped: Solver converged"
        );
    }
}
