//! Speed of a sweep of the default scenario across the paper's uncertainty set (Monte
//! Carlo; about a quarter of the samples are non-physical and skipped, as in a real sweep).
//!
//! * `sweep/sample` — one sample: draw, check, share the tables, run the closed loop
//!   keeping metrics only (compare with `simulate/metrics` and the floor
//!   `floor/free-arm-12000-steps` of the `simulate` bench);
//! * `sweep/completed-sample` — one sample that is physical and runs its whole horizon;
//! * `sweep/threads-1`, `sweep/threads-2` — the first 128 samples (the same every iteration: 73
//!   run to the horizon, 33 are skipped as non-physical, 22 stop early) through
//!   [`Sweep::run_ordered`] on a pool of 1 and 2 threads, rows handed over in order (criterion
//!   reports samples/s);
//! * `sweep/lanes-1`, `lanes-2`, `lanes-4` — the same 128 samples on one thread with 1, 2
//!   and 4 samples side by side in SIMD lanes ([`Sweep::with_lanes`]; the rows are the same
//!   to the bit).

use armhand::analysis::sweep::{OutcomeKind, Sweep};
use armhand::scenario::Scenario;
use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};

const BATCH: u64 = 128;

/// Prints the distribution of the integrator's steps (accepted + rejected) per run over the
/// first `n` samples that run to their horizon.
fn steps_per_sample(sweep: &Sweep, n: u64) {
    let mut steps: Vec<u64> = (0..n)
        .filter_map(|i| {
            let sc = sweep.base().with_spec(sweep.spec_at(i)).ok()?;
            let mut m = armhand::simulation::Metrics::for_scenario(&sc);
            let o = armhand::simulation::simulate(&sc, &mut m);
            o.is_completed()
                .then_some(m.work.accepted + m.work.rejected)
        })
        .collect();
    steps.sort_unstable();
    let q = |f: f64| steps[((f * steps.len() as f64).ceil() as usize).clamp(1, steps.len()) - 1];
    println!(
        "steps per completed sample over the first {n} samples ({} completed): min {} · median {} · 95 % {} · 99 % {} · max {}",
        steps.len(),
        steps[0],
        q(0.5),
        q(0.95),
        q(0.99),
        steps[steps.len() - 1]
    );
}

/// The first `BATCH` samples through [`Sweep::run_ordered`] on `pool`, rows in order.
fn ordered_batch(sweep: &Sweep, pool: &rayon::ThreadPool) -> u64 {
    let mut n = 0u64;
    sweep
        .run_ordered(pool, 0..BATCH, |row| {
            n += black_box(row.index) & 1;
            Ok::<(), ()>(())
        })
        .unwrap();
    n
}

fn benches(c: &mut Criterion) {
    let sweep = Sweep::new(Scenario::paper(), Some(1_000_000), 0).expect("the paper's sweep");
    steps_per_sample(&sweep, 400);
    let completed = (0..)
        .find(|&i| sweep.run_sample(i).kind == OutcomeKind::Completed)
        .expect("a completed sample");
    let mut i = 0u64;
    c.bench_function("sweep/sample", |b| {
        b.iter(|| {
            i = (i + 1) % sweep.len();
            black_box(sweep.run_sample(black_box(i)))
        })
    });
    c.bench_function("sweep/completed-sample", |b| {
        b.iter(|| black_box(sweep.run_sample(black_box(completed))))
    });
    let mut g = c.benchmark_group("sweep");
    g.throughput(Throughput::Elements(BATCH));
    g.sample_size(10);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool");
        g.bench_function(format!("threads-{threads}"), |b| {
            b.iter(|| ordered_batch(&sweep, &pool))
        });
    }
    for lanes in armhand::numerics::lanes::SUPPORTED_WIDTHS {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("a thread pool");
        let sweep = sweep.clone().with_lanes(lanes).expect("a supported width");
        g.bench_function(format!("lanes-{lanes}"), |b| {
            b.iter(|| ordered_batch(&sweep, &pool))
        });
    }
    g.finish();
}

criterion_group!(sweep, benches);
criterion_main!(sweep);
