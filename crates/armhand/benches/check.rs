//! Speed of `check` on the embedded default scenario (the paper's), with the arm's
//! certificate at the scenario's δ: `check/default` (the target: under 10 s on 2
//! cores), on a pool of 2 threads. The id names the dense linear algebra under Clarabel's SDP
//! cone: `check/default/armhand-lapack` (the default build) or `check/default/openblas`
//! (`--features openblas`); run both to compare them.
//!
//! `check/cell-bound/4-arms`: one cell of `check --certify-box`'s cover, the bound on `Q` for
//! the hull of 4 true arms (16 LMIs of 406 rows; the cones kept apart in the KKT system's
//! ordering, `lmi::structural_zeros`).
//!
//! `check/region-sweep/lanes-N`: the region sweep's runs of 64 physical true arms of the
//! paper's δ box ([`armhand::analysis::check::region::extents`]) on one thread, `N` arms side by side
//! in SIMD lanes (the envelopes are the same to the bit at every width).

use armhand::analysis::check::{cert, check, region, CheckSettings};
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

    let model = sc.arm_model();
    let f = sc.arm_factorization();
    let region_spec = sc.spec().arm.region;
    let cell: Vec<_> = [[0.0; 3], [0.2, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.2]]
        .iter()
        .map(|d| model.perturbed(*d))
        .collect();
    let mut g = c.benchmark_group("check/cell-bound");
    g.sample_size(10).measurement_time(Duration::from_secs(120));
    g.bench_function("4-arms", |b| {
        b.iter(|| {
            black_box(cert::certify(
                &model,
                &cell,
                &f.rcf.a1,
                &f.inner,
                &region_spec,
                0.0,
            ))
        })
    });
    g.finish();

    let nm = region::Nominal::of(&sc, &model, &f.inner);
    let truths: Vec<_> = (0..512)
        .map(|k| {
            let d = [k % 8, (k / 8) % 8, k / 64].map(|i| -0.5 + f64::from(i) / 7.0);
            model.perturbed(d)
        })
        .filter(|t| t.physicality().holds())
        .take(64)
        .collect();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of 1 thread");
    let mut g = c.benchmark_group("check/region-sweep");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for lanes in [1, 2, 4] {
        g.bench_function(format!("lanes-{lanes}"), |b| {
            b.iter(|| {
                one.install(|| {
                    black_box(region::extents(
                        &nm,
                        sc.tables(),
                        &truths,
                        &region_spec,
                        lanes,
                    ))
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
