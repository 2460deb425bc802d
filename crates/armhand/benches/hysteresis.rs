//! The cost of a hysteretic true finger (issue 29's bound: 16 plays per finger cost at most
//! 10 % more than none): one closed-loop run of the paper's scenario, metrics recorded, as
//! `simulate/metrics` in simulate.rs, without hysteresis (`hysteresis/none`), with 16 plays
//! per finger (`hysteresis/16-plays`) and with 256 (`hysteresis/256-plays`, the bound).
//! The finger laws are the same objects; only the true plant's loop solve differs.
//! `hysteresis/hand-only/…` steps the three fingers' loops alone over the run's samples
//! (no arm), which is where the difference lies.

use armhand::scenario::{Scenario, ScenarioSpec};
use armhand::simulation::known::hysteretic_paper;
use armhand::simulation::{simulate, Metrics};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("hysteresis");
    g.sample_size(30);
    for (name, spec) in [
        ("none", ScenarioSpec::default()),
        ("16-plays", hysteretic_paper(16)),
        ("256-plays", hysteretic_paper(256)),
    ] {
        let sc = Scenario::resolve(spec).unwrap();
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut m = Metrics::for_scenario(&sc);
                let o = simulate(black_box(&sc), &mut m);
                black_box((o, m.force_error_max))
            })
        });
        // The hand alone: the three fingers' loops over the run's samples, no arm.
        let fingers = sc.finger_channels();
        let r2 = &sc.tables().r2;
        let ud: Vec<f64> = sc
            .tables()
            .u2d_unit
            .iter()
            .map(|&u| sc.spec().hand.disturbance.from_unit(u))
            .collect();
        g.bench_function(format!("hand-only/{name}"), |b| {
            b.iter(|| {
                let mut fs = fingers.clone();
                let mut sum = 0.0;
                for k in 0..sc.samples() {
                    for f in &mut fs {
                        if let Ok(pt) = f.step(r2[k], ud[k]) {
                            sum += pt.force;
                        }
                    }
                }
                black_box(sum)
            })
        });
    }
    g.finish();
}

criterion_group!(hysteresis, benches);
criterion_main!(hysteresis);
