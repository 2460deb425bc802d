//! Speed of `check` on the embedded default scenario (the paper's), with the arm's
//! certificate at the scenario's δ: `check/default` (the target: under 10 s on 2
//! cores), on a pool of 2 threads. The id names the dense linear algebra under Clarabel's SDP
//! cone: `check/default/armhand-lapack` (the default build) or `check/default/openblas`
//! (`--features openblas`); run both to compare them.

use armhand::check::{check, CheckSettings};
use armhand::scenario::{Scenario, ScenarioSpec};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let sc = Scenario::resolve(ScenarioSpec::default()).expect("the default scenario resolves");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("a pool of 2 threads");
    let mut g = c.benchmark_group("check");
    g.sample_size(10).measurement_time(Duration::from_secs(60));
    let backend = if cfg!(feature = "openblas") {
        "openblas"
    } else {
        "armhand-lapack"
    };
    g.bench_function(format!("default/{backend}"), |b| {
        b.iter(|| pool.install(|| black_box(check(&sc, &CheckSettings::default()))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
