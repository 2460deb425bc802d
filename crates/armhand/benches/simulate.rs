//! Speed of one closed-loop simulation of the default scenario, without I/O.
//!
//! `simulate/metrics` is the closed loop alone (the default: dopri5 at 1e-9 with the
//! reference functions evaluated at every stage, 3 × 12,001 hand samples, metrics
//! recorded), on a resolved scenario; `simulate/metrics-rk4` the same with fixed-step RK4 on
//! the tables (12,000 steps); `resolve` is the one-off
//! preparation a scenario needs before any run (validation, the joint reference by inverse
//! kinematics and the feedforward `D1(r1)` on the 24,001 RK4 stage times, the disturbance
//! and force tables); `resolve+simulate` is both.

use armhand::numerics::rk4::Rk4;
use armhand::scenario::{Scenario, ScenarioSpec};
use armhand::simulation::known::FreeArm;
use armhand::simulation::{simulate, Metrics, Trajectory};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SVector;

fn benches(c: &mut Criterion) {
    let sc = Scenario::paper();
    c.bench_function("simulate/metrics", |b| {
        b.iter(|| {
            let mut m = Metrics::for_scenario(&sc);
            let o = simulate(black_box(&sc), &mut m);
            black_box((o, m.endpoint_error_max))
        })
    });
    let mut rk4 = ScenarioSpec::default();
    rk4.simulation.method = armhand::scenario::IntegrationMethod::Rk4;
    let sc4 = Scenario::resolve(rk4).unwrap();
    c.bench_function("simulate/metrics-rk4", |b| {
        b.iter(|| {
            let mut m = Metrics::for_scenario(&sc4);
            let o = simulate(black_box(&sc4), &mut m);
            black_box((o, m.endpoint_error_max))
        })
    });
    c.bench_function("simulate/trajectory", |b| {
        b.iter(|| {
            let mut r = (Metrics::for_scenario(&sc), Trajectory::for_scenario(&sc));
            let o = simulate(black_box(&sc), &mut r);
            black_box((o, r.1.len()))
        })
    });
    c.bench_function("resolve", |b| {
        b.iter(|| Scenario::resolve(black_box(ScenarioSpec::default())).unwrap())
    });
    c.bench_function("resolve+simulate", |b| {
        b.iter(|| {
            let sc = Scenario::resolve(black_box(ScenarioSpec::default())).unwrap();
            let mut m = Metrics::for_scenario(&sc);
            black_box(simulate(&sc, &mut m))
        })
    });
    // The arithmetic floor: the same number of RK4 steps of the bare arm dynamics.
    let free = FreeArm {
        params: sc.arm_truth(),
    };
    c.bench_function("floor/free-arm-12000-steps", |b| {
        b.iter(|| {
            let x = SVector::<f64, 4>::new(0.3, 1.2, 0.5, -0.2);
            black_box(Rk4.integrate(&free, 0.0, 1e-3, 12_000, black_box(x)))
        })
    });
}

criterion_group!(simulation, benches);
criterion_main!(simulation);
