//! Speed of `tune` on the paper's problem (`scenarios/tune-paper.toml`'s design box and
//! objective, built here without I/O): `tune/swarm-iteration-{1,2}` evaluates one swarm
//! iteration — 20 candidates on the same 32 uncertainty samples — through
//! [`TuneProblem::evaluate`] on a pool of 1 and 2 threads (criterion reports
//! evaluations/s). A 400 × 256 tune is 20 iterations of 20 candidates on 256 samples, 160
//! times this batch's runs, plus the validation's 2 × 1792 runs.

use armhand::analysis::tune::{
    ConstraintSpec, DesignParameter, Metric, ObjectiveTerm, RequiredCondition, StatisticKind,
    TuneProblem, TuneSpec,
};
use armhand::scenario::{Scenario, ScenarioSpec};
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};

const CANDIDATES: usize = 20;

fn problem() -> TuneProblem {
    let p = |name: &str, lo: f64, hi: f64| DesignParameter {
        name: name.into(),
        bounds: [lo, hi],
    };
    let q99 = |metric, weight| ObjectiveTerm {
        metric,
        statistic: StatisticKind::Quantile,
        q: Some(0.99),
        weight,
    };
    let spec = ScenarioSpec {
        tune: Some(TuneSpec {
            samples: 32,
            parameters: vec![
                p("arm.kp", 100.0, 1600.0),
                p("arm.kd", 10.0, 120.0),
                p("arm.ki", 0.0, 8000.0),
                p("hand.beta", 2.05, 2.95),
            ],
            objective: vec![
                q99(Metric::EndpointErrorMax, 1000.0),
                q99(Metric::ForceErrorMaxSettled, 3333.0),
            ],
            constraints: ConstraintSpec {
                completed: 0.8,
                torque_peak: Some(10.0),
                pressure_peak: Some(50.0),
                conditions: vec![RequiredCondition::RobustStability],
            },
            ..TuneSpec::default()
        }),
        ..ScenarioSpec::default()
    };
    TuneProblem::new(&Scenario::resolve(spec).expect("valid")).expect("a tune problem")
}

fn benches(c: &mut Criterion) {
    let p = problem();
    let xs: Vec<Vec<f64>> = (0..CANDIDATES)
        .map(|k| {
            let u = vec![(k as f64 + 0.5) / CANDIDATES as f64; 4];
            p.from_unit(&u)
        })
        .collect();
    let mut g = c.benchmark_group("tune");
    g.throughput(Throughput::Elements(CANDIDATES as u64));
    g.sample_size(10);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        g.bench_function(format!("swarm-iteration-{threads}"), |b| {
            b.iter(|| black_box(p.evaluate(&pool, black_box(&xs), 1).expect("evaluates")))
        });
    }
    g.finish();
}

criterion_group!(tune_benches, benches);
criterion_main!(tune_benches);
