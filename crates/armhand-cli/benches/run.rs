//! `armhand run` end to end on the default scenario: simulation, CSV, summary, and the four
//! pictures (fig5/fig6 as PNG and SVG), written to a temporary folder.

use criterion::{criterion_group, criterion_main, Criterion};
use std::process::ExitCode;

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap().to_string();
    let mut g = c.benchmark_group("armhand-run");
    g.sample_size(20);
    g.bench_function("default-scenario", |b| {
        b.iter(|| {
            let code = armhand_cli::main_with_args(["armhand", "run", "--quiet", "--out", &out]);
            assert_eq!(code, ExitCode::SUCCESS);
        })
    });
    g.finish();
}

criterion_group!(run, bench);
criterion_main!(run);
