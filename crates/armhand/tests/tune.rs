//! `tune`: known answers, infeasibility as a status, determinism, common random numbers,
//! replay of recorded evaluations, and validation of the `[tune]` declaration.

use armhand::analysis::sweep::OutcomeKind;
use armhand::analysis::tune::{
    tune, DesignParameter, Evaluation, Metric, ObjectiveTerm, RequiredCondition, Silent,
    SolverKind, StatisticKind, TuneObserver, TuneProblem, TuneSpec, TuneStatus,
};
use armhand::scenario::uncertainty::UncertainParameter;
use armhand::scenario::{Scenario, ScenarioError, ScenarioSpec};

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// The paper's scenario on a short horizon with its uncertainty fixed at one point (the
/// paper's corner: δ = +0.5, Δ = +0.02), written as one-value lists so that a sweep
/// samples it.
fn fixed_point(horizon: f64) -> ScenarioSpec {
    let mut s = ScenarioSpec::default();
    s.simulation.horizon = horizon;
    s.simulation.settle_time = 0.0;
    let one = |name: String, v: f64| UncertainParameter {
        name,
        interval: None,
        normal: None,
        values: Some(vec![v]),
    };
    let mut ps: Vec<_> = (0..3)
        .map(|i| one(format!("arm.delta[{i}]"), 0.5))
        .collect();
    for f in 0..3 {
        ps.push(one(format!("hand.fingers[{f}].delta[0]"), 0.02));
    }
    s.uncertainty.parameters = ps;
    s
}

fn beta_tune(solver: SolverKind) -> TuneSpec {
    TuneSpec {
        solver,
        evaluations: 60,
        samples: 2,
        particles: 10,
        validation_samples: 2,
        parameters: vec![DesignParameter {
            name: "hand.beta".into(),
            bounds: [1.5, 3.0],
        }],
        objective: vec![ObjectiveTerm {
            metric: Metric::ForceErrorMax,
            statistic: StatisticKind::Max,
            q: None,
            weight: 1.0,
        }],
        ..TuneSpec::default()
    }
}

/// The first sample's force error of finger `i` at `β`, in closed form, for true gains
/// `a + delta[i]` on the positive branch. At `t = 0` the observer's estimate is `d̂ = 0`, so
/// `e = r − β y`, `u = e / ((1 − β) a)`, `y = ã (u + w)` with `w = u2d(0)`; with
/// `ρ = ã / a` and `K = ρ r + ρ a w − r` this gives
/// `y − r = K (1 − β) / ((1 − β) + ρ β)`. Its derivative in β is `−K ρ / ((1 − β) + ρ β)²`:
/// for `K > 0` (here: ρ > 1) the magnitude falls on β < 1 and grows on β > 1, and it
/// vanishes at β = 1, the high-gain limit the `[tune]` box may not contain.
fn first_error(s: &ScenarioSpec, delta: &[f64; 3], i: usize, beta: f64) -> f64 {
    let f = &s.hand.fingers[i];
    let a = f.gains[0];
    let rho = (a + delta[i]) / a;
    let r = s.hand.reference.preload;
    let w = s.hand.disturbance.bias;
    ((1.0 - beta) * (rho * r + rho * a * w - r) / ((1.0 - beta) + rho * beta)).abs()
}

/// The largest of the fingers' first-sample errors: the objective `max force_error_max` of
/// a one-point set on a short horizon (the observer's transient then only shrinks the
/// error, by `|c| < 1` a sample, check/hand.rs).
fn first_error_max(s: &ScenarioSpec, delta: &[f64; 3], beta: f64) -> f64 {
    (0..3)
        .map(|i| first_error(s, delta, i, beta))
        .fold(0.0, f64::max)
}

#[test]
fn the_hand_beta_with_a_closed_form_interior_optimum_is_found_by_both_solvers() {
    // Every force error of the exact algebraic loop vanishes as β → 1 (`first_error`), so
    // no force-error objective has an unconstrained optimum inside a box that excludes 1:
    // the optimum inside the box is made by a constraint, here `check`'s condition (4).
    // With the thumb's true gain 0.1 N/kPa above its model (ρ = 2.74), the objective
    // `max force_error_max` falls on β ∈ [0.3, 0.95] towards 1, and robust stability,
    // β |Δ| / a < 1, holds exactly for β < β* = a / |Δ| = 0.57468 (the other fingers, with
    // Δ = 0.02, allow β < 3.68): the constrained optimum is β*, strictly inside the box
    // (56 % along it), where neither the swarm's clamping nor the box's corners put it.
    // Tolerance: the best candidate is feasible (β < β*) and within 0.2 % of β*.
    let delta = [0.1, 0.02, 0.02];
    for solver in [SolverKind::ParticleSwarm, SolverKind::NelderMead] {
        let mut s = fixed_point(0.05);
        for (f, d) in delta.iter().enumerate() {
            s.uncertainty.parameters[3 + f].values = Some(vec![*d]);
        }
        s.hand.beta = 0.4;
        let mut t = beta_tune(solver);
        t.evaluations = 200;
        t.parameters[0].bounds = [0.3, 0.95];
        t.constraints.conditions = vec![RequiredCondition::RobustStability];
        s.tune = Some(t);
        let sc = Scenario::resolve(s.clone()).unwrap();
        let p = TuneProblem::new(&sc).unwrap();
        let r = tune(&p, &pool(2), &mut Silent).unwrap();
        assert_eq!(r.status, TuneStatus::Feasible, "{solver:?}");
        let a = s.hand.fingers[0].gains[0];
        let beta_star = a / delta[0];
        let best = r.best();
        assert!(
            best.x[0] < beta_star && beta_star - best.x[0] <= 2e-3 * beta_star,
            "{solver:?}: β = {} against β* = {beta_star}",
            best.x[0]
        );
        // Every evaluation's objective is the closed form at its own β, and it is feasible
        // exactly below β*.
        for e in &r.evaluations {
            let want = first_error_max(&s, &delta, e.x[0]);
            let got = e.objective.unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want,
                "{solver:?}: β = {}: {got} vs closed form {want}",
                e.x[0]
            );
            assert_eq!(e.feasible, e.x[0] < beta_star, "β = {}", e.x[0]);
        }
    }
}

#[test]
fn the_robust_stability_constraint_is_condition_4_in_closed_form() {
    // Each candidate's constraint is check's figure, the exact β |Δ| / a of finger 1 on the
    // positive branch, and it decides feasibility: β < a / |Δ| = 2.873.
    let mut s = fixed_point(0.02);
    let mut t = beta_tune(SolverKind::NelderMead);
    t.evaluations = 5;
    t.constraints.conditions = vec![RequiredCondition::RobustStability];
    s.tune = Some(t);
    let sc = Scenario::resolve(s.clone()).unwrap();
    let p = TuneProblem::new(&sc).unwrap();
    let r = tune(&p, &pool(1), &mut Silent).unwrap();
    for e in &r.evaluations {
        let c = e
            .constraints
            .iter()
            .find(|c| c.name == "robust-stability finger 1")
            .unwrap();
        let a = s.hand.fingers[0].gains[0];
        // The declared Δ of finger 1's positive gain is the single value 0.02.
        let want = e.x[0] * 0.02 / a;
        assert!(
            (c.value.unwrap() - want).abs() < 1e-12,
            "{} vs {want}",
            c.value.unwrap()
        );
        assert_eq!(c.holds, want < 1.0);
        assert_eq!(e.feasible, want < 1.0);
    }
}

/// The actuator pressures `v_0, v_1, v_2` of finger `i` at `β`, in closed form, for the true
/// gain `a + delta` on the positive branch, the list stopping at the first below 0 (the run
/// leaves the branch there). Solving the loop of `first_error` with the estimate `d̂_k`:
/// `v_k = (r / a − (1 − β)(d̂_k − w_k)) / ((1 − β) + ρ β)`, and the observer's update
/// `d̂_{k+1} = R(y_k) − u_{p,k} = (ρ − 1) v_k + w_k`, from `d̂_0 = 0`.
fn first_pressures(s: &ScenarioSpec, i: usize, delta: f64, beta: f64) -> Vec<f64> {
    let a = s.hand.fingers[i].gains[0];
    let rho = (a + delta) / a;
    let r = s.hand.reference.preload;
    let den = (1.0 - beta) + rho * beta;
    let mut d = 0.0;
    let mut v = Vec::new();
    for k in 0..3 {
        let w = s.hand.disturbance.at(k as f64 * s.simulation.step);
        let vk = (r / a - (1.0 - beta) * (d - w)) / den;
        v.push(vk);
        if vk < 0.0 {
            break;
        }
        d = (rho - 1.0) * vk + w;
    }
    v
}

#[test]
fn the_branch_constraint_is_checks_branch_condition_in_closed_form() {
    // The thumb's true gain 0.02 N/kPa below its model (ρ = 0.65), the other fingers 0.02
    // above: the thumb leaves the branch for the larger β of [1.5, 2.5] (docs/tune.md).
    let mut s = fixed_point(0.05);
    s.uncertainty.parameters[3].values = Some(vec![-0.02]);
    let mut t = beta_tune(SolverKind::NelderMead);
    t.parameters[0].bounds = [1.5, 2.5];
    t.constraints.completed = 0.0;
    t.constraints.conditions = vec![RequiredCondition::Branch];
    s.tune = Some(t);
    let sc = Scenario::resolve(s.clone()).unwrap();
    assert_eq!(sc.hand_every(), 1);
    let p = TuneProblem::new(&sc).unwrap();
    let xs: Vec<Vec<f64>> = (0..=40).map(|k| vec![1.5 + 0.025 * k as f64]).collect();
    let evals = p.evaluate(&pool(2), &xs, 0).unwrap();
    let (mut holds, mut fails) = (0, 0);
    for e in &evals {
        let beta = e.x[0];
        let c = e
            .constraints
            .iter()
            .find(|c| c.name == "branch finger 1")
            .unwrap();
        // The figure: the worst of the first pressures (kPa).
        let v = first_pressures(&s, 0, -0.02, beta);
        let worst = v.iter().copied().fold(f64::INFINITY, f64::min);
        let got = c.value.unwrap();
        assert!(
            (got - worst).abs() <= 1e-9 * worst.abs().max(1.0),
            "β = {beta}: {got} vs closed form {worst}"
        );
        // The verdict: on the branch at those samples, and the observer's transient
        // contracts, |c| = |(ρ − 1)(β − 1) / ((1 − β) + ρ β)| < 1 (the steady state
        // r / ã > 0 is on the branch for every β).
        let a = s.hand.fingers[0].gains[0];
        let rho = (a - 0.02) / a;
        let factor = ((rho - 1.0) * (beta - 1.0) / ((1.0 - beta) + rho * beta)).abs();
        assert_eq!(c.holds, worst >= 0.0 && factor < 1.0, "β = {beta}");
        assert_eq!(c.holds, c.violation == 0.0);
        if worst < 0.0 {
            assert!((c.violation + worst).abs() <= 1e-12, "β = {beta}");
        }
        // The other fingers stay on the branch.
        for f in ["branch finger 2", "branch finger 3"] {
            assert!(e.constraints.iter().find(|c| c.name == f).unwrap().holds);
        }
        // It is check's own condition for the design.
        let mut d = p.design_spec(&e.x);
        d.tune = None;
        let dsc = Scenario::resolve(d).unwrap();
        let report = armhand::analysis::check::hand::check_finger(
            &dsc,
            0,
            &armhand::analysis::check::CheckSettings::default(),
            &armhand::analysis::check::TrueRun::of(&dsc),
        );
        let cond = report.get("branch").unwrap();
        assert_eq!((cond.figure, cond.holds), (c.value, c.holds));
        // And the run agrees where the condition is decisive: a design that holds it
        // completes; one whose first pressures leave the branch goes off it.
        let off = e.counts[OutcomeKind::ALL
            .iter()
            .position(|k| *k == OutcomeKind::OffBranch)
            .unwrap()];
        if c.holds {
            assert_eq!(off, 0, "β = {beta}");
            holds += 1;
        } else {
            assert!(!e.feasible);
            fails += 1;
        }
        if worst < 0.0 {
            assert_eq!(off, 2, "β = {beta}");
        }
    }
    // Both verdicts occur on the grid.
    assert!(holds > 0 && fails > 0, "{holds} hold, {fails} fail");
}

#[test]
fn constraints_no_candidate_meets_give_infeasible_with_the_least_violated() {
    let mut s = fixed_point(0.05);
    let mut t = beta_tune(SolverKind::ParticleSwarm);
    t.evaluations = 20;
    t.constraints.pressure_peak = Some(1e-9);
    s.tune = Some(t);
    let sc = Scenario::resolve(s).unwrap();
    let p = TuneProblem::new(&sc).unwrap();
    let r = tune(&p, &pool(2), &mut Silent).unwrap();
    assert_eq!(r.status, TuneStatus::Infeasible);
    assert!(r.evaluations.iter().all(|e| !e.feasible));
    let least = r
        .evaluations
        .iter()
        .map(|e| e.violation)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(r.best().violation, least);
    let c = r
        .best()
        .constraints
        .iter()
        .find(|c| c.name == "pressure_peak_kpa")
        .unwrap();
    assert!(!c.holds && c.violation > 0.0);
}

fn paper_tune(evaluations: u64) -> Scenario {
    let mut s = ScenarioSpec::default();
    s.simulation.horizon = 0.5;
    s.simulation.settle_time = 0.2;
    s.tune = Some(TuneSpec {
        evaluations,
        samples: 12,
        particles: 4,
        validation_samples: 24,
        parameters: vec![
            DesignParameter {
                name: "arm.kp".into(),
                bounds: [100.0, 1000.0],
            },
            DesignParameter {
                name: "hand.beta".into(),
                bounds: [2.05, 2.95],
            },
        ],
        objective: vec![ObjectiveTerm {
            metric: Metric::EndpointErrorMax,
            statistic: StatisticKind::Quantile,
            q: Some(0.9),
            weight: 1000.0,
        }],
        constraints: armhand::analysis::tune::ConstraintSpec {
            completed: 0.5,
            ..Default::default()
        },
        ..TuneSpec::default()
    });
    Scenario::resolve(s).unwrap()
}

#[test]
fn every_candidate_sees_the_same_samples_and_threads_do_not_change_a_bit() {
    let sc = paper_tune(12);
    let p = TuneProblem::new(&sc).unwrap();
    let a = p.sweep(&[150.0, 2.1], 12, 0, None).unwrap();
    let b = p.sweep(&[900.0, 2.9], 12, 0, None).unwrap();
    for i in 0..12 {
        assert_eq!(a.point(i), b.point(i));
    }
    let one = tune(&p, &pool(1), &mut Silent).unwrap();
    let two = tune(&p, &pool(2), &mut Silent).unwrap();
    assert_eq!(one, two);
    assert_eq!(one.evaluations.len(), 13);
}

struct Replay {
    have: Vec<Evaluation>,
    seen: Vec<(u64, bool)>,
}
impl TuneObserver for Replay {
    fn recorded(&mut self, index: u64) -> Option<Evaluation> {
        self.have.get(index as usize).cloned()
    }
    fn evaluated(
        &mut self,
        e: &Evaluation,
        replayed: bool,
    ) -> Result<(), armhand::analysis::tune::ObserverError> {
        self.seen.push((e.index, replayed));
        Ok(())
    }
}

#[test]
fn a_replayed_prefix_gives_the_same_tune() {
    let sc = paper_tune(10);
    let p = TuneProblem::new(&sc).unwrap();
    let full = tune(&p, &pool(2), &mut Silent).unwrap();
    let mut obs = Replay {
        have: full.evaluations[..6].to_vec(),
        seen: Vec::new(),
    };
    let again = tune(&p, &pool(2), &mut obs).unwrap();
    assert_eq!(again.evaluations, full.evaluations);
    assert_eq!(again.replayed, 6);
    assert!(obs.seen.iter().all(|&(i, r)| r == (i < 6)));
    // A record from another tune is refused.
    let mut wrong = full.evaluations[..3].to_vec();
    wrong[2].x[0] += 1.0;
    let mut obs = Replay {
        have: wrong,
        seen: Vec::new(),
    };
    assert!(matches!(
        tune(&p, &pool(1), &mut obs),
        Err(armhand::analysis::tune::TuneError::Replay { index: 2, .. })
    ));
}

#[test]
fn validation_reports_the_three_sets() {
    let sc = paper_tune(4);
    let p = TuneProblem::new(&sc).unwrap();
    let r = tune(&p, &pool(2), &mut Silent).unwrap();
    let v = p.validate(&pool(2), &r.best().x).unwrap();
    assert_eq!(v.tuned.in_sample.evaluation.counts.iter().sum::<u64>(), 12);
    assert_eq!(v.tuned.validation.evaluation.counts.iter().sum::<u64>(), 24);
    assert_eq!(v.tuned.corners.evaluation.counts.iter().sum::<u64>(), 512);
    // The in-sample re-evaluation is the tune's own evaluation of the same point.
    assert_eq!(v.tuned.in_sample.evaluation.objective, r.best().objective);
    assert!(v
        .rows
        .iter()
        .any(|r| r.label == "q0.9 endpoint_error_max_m"));
}

fn field_of(spec: ScenarioSpec) -> String {
    match Scenario::resolve(spec) {
        Err(ScenarioError::Invalid(e)) => e.field,
        other => panic!("expected an invalid field, got {other:?}"),
    }
}

#[test]
fn bad_tune_declarations_name_the_field() {
    let base = || {
        let mut s = fixed_point(0.05);
        s.tune = Some(beta_tune(SolverKind::ParticleSwarm));
        s
    };
    let with = |f: &dyn Fn(&mut TuneSpec)| {
        let mut s = base();
        f(s.tune.as_mut().unwrap());
        field_of(s)
    };
    assert_eq!(
        with(&|t| t.parameters[0].bounds = [0.5, 1.5]),
        "tune.parameters[0].bounds"
    );
    assert_eq!(
        with(&|t| t.parameters[0].bounds = [2.0, 2.0]),
        "tune.parameters[0].bounds"
    );
    assert_eq!(
        with(&|t| t.parameters[0].name = "arm.delta[0]".into()),
        "tune.parameters[0].name"
    );
    assert_eq!(
        with(&|t| t.parameters.push(t.parameters[0].clone())),
        "tune.parameters[1].name"
    );
    assert_eq!(
        with(&|t| t.parameters.push(DesignParameter {
            name: "arm.kp".into(),
            bounds: [-1.0, 10.0]
        })),
        "tune.parameters[1].bounds"
    );
    assert_eq!(
        with(&|t| t.objective[0].weight = 0.0),
        "tune.objective[0].weight"
    );
    assert_eq!(
        with(&|t| t.objective[0].statistic = StatisticKind::Quantile),
        "tune.objective[0].q"
    );
    assert_eq!(with(&|t| t.objective.clear()), "tune.objective");
    assert_eq!(
        with(&|t| t.constraints.completed = 1.5),
        "tune.constraints.completed"
    );
    assert_eq!(
        with(&|t| t.constraints.torque_peak = Some(-1.0)),
        "tune.constraints.torque_peak_nm"
    );
    assert_eq!(
        with(&|t| t.validation_seed = t.seed),
        "tune.validation_seed"
    );
    assert_eq!(with(&|t| t.samples = 0), "tune.samples");
    assert_eq!(with(&|t| t.particles = 1), "tune.particles");
    // A tuned field must not also be uncertain.
    let mut s = base();
    s.uncertainty
        .parameters
        .push(UncertainParameter::interval("hand.beta", 2.0, 2.5));
    assert_eq!(field_of(s), "tune.parameters[0].name");
}

/// An observer whose every call fails, with an error of its own type.
struct Refuses;
#[derive(Debug, PartialEq)]
struct Full(u64);
impl std::fmt::Display for Full {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "no room for evaluation {}", self.0)
    }
}
impl std::error::Error for Full {}
impl TuneObserver for Refuses {
    fn evaluated(
        &mut self,
        e: &Evaluation,
        _replayed: bool,
    ) -> Result<(), armhand::analysis::tune::ObserverError> {
        Err(armhand::analysis::tune::ObserverError::new(Full(e.index)))
    }
}

#[test]
fn an_observers_error_stops_the_tune_and_is_handed_back_whole() {
    let sc = paper_tune(4);
    let p = TuneProblem::new(&sc).unwrap();
    let Err(armhand::analysis::tune::TuneError::Observer(e)) = tune(&p, &pool(1), &mut Refuses)
    else {
        panic!("the observer's error is not the tune's");
    };
    // The first evaluation (the scenario's own design) is refused: the error is the
    // observer's own value, shown as it shows itself.
    assert_eq!(e.source_ref().downcast_ref::<Full>(), Some(&Full(0)));
    assert_eq!(e.to_string(), "no room for evaluation 0");
}
