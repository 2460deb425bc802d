//! `tune`: known answers, infeasibility as a status, determinism, common random numbers,
//! replay of recorded evaluations, and validation of the `[tune]` declaration.

use armhand::scenario::{Scenario, ScenarioError, ScenarioSpec};
use armhand::tune::{
    tune, DesignParameter, Evaluation, Metric, ObjectiveTerm, RequiredCondition, Silent,
    SolverKind, StatisticKind, TuneObserver, TuneProblem, TuneSpec, TuneStatus,
};
use armhand::uncertainty::UncertainParameter;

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

/// The first sample's force error of finger `i` at `β`, in closed form. At `t = 0` the
/// observer's estimate is `d̂ = 0`, so `e = r − β y`, `u = e / ((1 − β) a)`,
/// `y = ã (u + w)` with `w = u2d(0)`; with `ρ = ã / a` this gives
/// `y − r = (1 − β)(ρ r + ρ a w − r) / ((1 − β) + ρ β)`, whose magnitude grows with β on
/// β > 1 (its derivative is `ρ |ρ r + ρ a w − r| / ((1 − β) + ρ β)²`).
fn first_error(s: &ScenarioSpec, i: usize, beta: f64) -> f64 {
    let f = &s.hand.fingers[i];
    let a = f.gains[0];
    let rho = (a + 0.02) / a;
    let r = s.hand.reference.preload;
    let w = s.hand.disturbance.bias;
    ((1.0 - beta) * (rho * r + rho * a * w - r) / ((1.0 - beta) + rho * beta)).abs()
}

#[test]
fn the_hand_beta_with_a_closed_form_optimum_is_found_by_both_solvers() {
    for solver in [SolverKind::ParticleSwarm, SolverKind::NelderMead] {
        let mut s = fixed_point(0.05);
        s.tune = Some(beta_tune(solver));
        let sc = Scenario::resolve(s.clone()).unwrap();
        let p = TuneProblem::new(&sc).unwrap();
        let r = tune(&p, &pool(2), &mut Silent).unwrap();
        assert_eq!(r.status, TuneStatus::Feasible);
        let best = r.best();
        // The optimum is the lower bound β = 1.5; the objective there is the largest of the
        // fingers' first-sample errors.
        assert!(
            (best.x[0] - 1.5).abs() <= 1e-3 * 1.5,
            "{solver:?}: β = {}",
            best.x[0]
        );
        let want = (0..3)
            .map(|i| first_error(&s, i, best.x[0]))
            .fold(0.0, f64::max);
        let got = best.objective.unwrap();
        assert!(
            (got - want).abs() <= 1e-9 * want,
            "{solver:?}: {got} vs closed form {want}"
        );
        // And the closed form is what every evaluation reports, at its own β.
        for e in &r.evaluations {
            let want = (0..3)
                .map(|i| first_error(&s, i, e.x[0]))
                .fold(0.0, f64::max);
            assert!((e.objective.unwrap() - want).abs() <= 1e-9 * want);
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
        .find(|c| c.name == "pressure_peak")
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
        constraints: armhand::tune::ConstraintSpec {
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
    fn evaluated(&mut self, e: &Evaluation, replayed: bool) -> Result<(), String> {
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
        Err(armhand::tune::TuneError::Replay { index: 2, .. })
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
    assert!(v.rows.iter().any(|r| r.label == "q0.9 endpoint_error_max"));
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
        "tune.constraints.torque_peak"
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
