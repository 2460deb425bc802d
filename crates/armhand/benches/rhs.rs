//! The cost of one right-hand side: the closed loop's (`rhs/closed-loop`: the reference and
//! `D1(r1)` interpolated from the tables, the RRCF law, the disturbance, the dynamics, as the
//! default integrator reads them) against the bare arm's (`rhs/bare-arm`: the dynamics alone
//! at a given torque), each over the same 1,000 times and states, so that criterion's time
//! divided by 1,000 is ns per evaluation (printed at the end with the ratio).

use armhand::control::RrcfArm;
use armhand::numerics::rk4::OdeSystem;
use armhand::operators::signal::Vec2;
use armhand::scenario::Scenario;
use armhand::simulation::{ArmState, ClosedArm};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::time::Instant;

const N: usize = 1000;

fn points() -> Vec<(f64, ArmState)> {
    (0..N)
        .map(|i| {
            let s = i as f64 / N as f64;
            // Times over the horizon (not on the table's nodes), states near the reference.
            let t = 11.99 * s + 1.3e-4;
            let x = ArmState::new(0.4 + 0.1 * s, 1.2 - 0.2 * s, 0.3 * s, -0.1, 1e-4 * s, -2e-4);
            (t, x)
        })
        .collect()
}

fn closed(sc: &Scenario) -> ClosedArm<'_> {
    ClosedArm {
        truth: sc.arm_truth(),
        law: RrcfArm {
            a1: sc.arm_rcf().a1,
        },
        tables: sc.tables(),
        disturbance: sc.spec().arm.disturbance,
        reference: sc.reference_evaluation(),
        held: None,
    }
}

fn closed_sum(arm: &ClosedArm<'_>, pts: &[(f64, ArmState)]) -> f64 {
    let mut dx = ArmState::zeros();
    let mut acc = 0.0;
    for (t, x) in pts {
        arm.rhs(*t, x, &mut dx);
        acc += dx[2] + dx[3];
    }
    acc
}

fn bare_sum(sc: &Scenario, pts: &[(f64, ArmState)]) -> f64 {
    let truth = sc.arm_truth();
    let mut acc = 0.0;
    for (t, x) in pts {
        let tau = Vec2::new(0.5 + 1e-3 * t, -0.2);
        let a = truth.forward_dynamics(&Vec2::new(x[0], x[1]), &Vec2::new(x[2], x[3]), &tau);
        acc += a[0] + a[1];
    }
    acc
}

fn benches(c: &mut Criterion) {
    let sc = Scenario::paper();
    let arm = closed(&sc);
    let pts = points();
    c.bench_function("rhs/closed-loop", |b| {
        b.iter(|| black_box(closed_sum(black_box(&arm), black_box(&pts))))
    });
    c.bench_function("rhs/bare-arm", |b| {
        b.iter(|| black_box(bare_sum(black_box(&sc), black_box(&pts))))
    });
    // The two side by side in one figure (ns per evaluation, best of 200 repetitions each).
    let best = |f: &dyn Fn() -> f64| {
        (0..200)
            .map(|_| {
                let t0 = Instant::now();
                black_box(f());
                t0.elapsed().as_secs_f64() * 1e9 / N as f64
            })
            .fold(f64::INFINITY, f64::min)
    };
    let c_ns = best(&|| closed_sum(&arm, &pts));
    let b_ns = best(&|| bare_sum(&sc, &pts));
    println!(
        "rhs: closed loop {c_ns:.1} ns, bare arm {b_ns:.1} ns per evaluation, ratio {:.2}",
        c_ns / b_ns
    );
}

criterion_group!(rhs, benches);
criterion_main!(rhs);
