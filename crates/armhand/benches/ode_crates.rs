//! The hand-written `dopri5` against the maintained crate `ode_solvers` (its `Dopri5` and
//! `Dop853`) on one and the same ODE: the default scenario's inner loop
//! ([`ClosedArm`], the right-hand side the simulator integrates, reading the interpolated
//! reference tables), from 0 to 12 s, the state read on the 1 ms output grid by each method's
//! dense output, `rtol = atol = 1e-9`. No hand, no metrics: integration alone.
//!
//! Before timing it prints each method's work and its largest distance on the grid from a
//! converged solution (the hand-written pair at 1e-13), so that speed is compared at a
//! stated accuracy.
//!
//! `ode_solvers`' `Dop853` (0.5.0, and 0.6.2 alike) sets the node of its twelfth stage to
//! `c12 = 0` instead of 1 (every other node is the sum of its row of `a`; this row sums to 1),
//! so on a right-hand side that depends on `t` it evaluates that stage at the start of the
//! step instead of its end, the method loses its order, and the step collapses (on the arm
//! loop, 1,565 steps in the first 0.05 s; then `StiffnessDetected`, or its step budget
//! spent). Reported upstream as srenevey/ode-solvers pull request #42. Made autonomous (the
//! time as a seventh state, `ṫ = 1`, so that the stage times are never read), the crate's
//! pair runs; that is `ode_solvers Dop853 (t as a state)` below, measured on its own step
//! ends as well as on the grid (its dense output).

use armhand::control::RrcfArm;
use armhand::numerics::dopri5::{Dopri5, Dopri5Settings};
use armhand::numerics::rk4::OdeSystem;
use armhand::scenario::Scenario;
use armhand::simulation::{ArmState, ClosedArm, ReferenceEvaluation};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use nalgebra::SVector;

const TOL: f64 = 1e-9;
const H: f64 = 1e-3;
const N: usize = 12_000;

/// The arm loop as `ode_solvers` sees it.
struct ForCrate<'a>(ClosedArm<'a>);

impl ode_solvers::System<f64, ArmState> for ForCrate<'_> {
    fn system(&self, t: f64, y: &ArmState, dy: &mut ArmState) {
        self.0.rhs(t, y, dy)
    }
}

fn arm(sc: &Scenario) -> ClosedArm<'_> {
    ClosedArm {
        truth: sc.arm_truth(),
        law: RrcfArm {
            a1: sc.arm_rcf().a1,
        },
        tables: sc.tables(),
        disturbance: sc.spec().arm.disturbance,
        reference: ReferenceEvaluation::Interpolated,
        held: None,
    }
}

fn x0(sc: &Scenario) -> ArmState {
    let q = sc.tables().r1[0].w;
    ArmState::new(q[0], q[1], 0.0, 0.0, 0.0, 0.0)
}

/// The hand-written pair, stepped as the simulator steps it; the grid states and the work.
fn ours(sc: &Scenario, tol: f64) -> (Vec<ArmState>, u64, u64) {
    let a = arm(sc);
    let settings = Dopri5Settings {
        rtol: tol,
        atol: tol,
        max_step: 0.01,
        min_step: 1e-14,
        max_rejections: 30,
    };
    let end = N as f64 * H;
    let mut d = Dopri5::new(settings, &a, 0.0, x0(sc), end);
    let mut out = Vec::with_capacity(N + 1);
    out.push(x0(sc));
    for k in 1..=N {
        let t1 = k as f64 * H;
        while d.t() < t1 {
            d.step(&a, end).expect("the default scenario integrates");
        }
        out.push(d.dense(t1));
    }
    let c = d.counts();
    (out, c.accepted + c.rejected, c.rhs_evaluations)
}

fn crate_dopri5(sc: &Scenario) -> (Vec<ArmState>, u64, u64) {
    let mut s = ode_solvers::Dopri5::new(ForCrate(arm(sc)), 0.0, N as f64 * H, H, x0(sc), TOL, TOL);
    let st = s.integrate().expect("ode_solvers' Dopri5 integrates");
    let y = s.y_out().clone();
    (
        y,
        (st.accepted_steps + st.rejected_steps) as u64,
        st.num_eval as u64,
    )
}

/// The arm loop with the time as a seventh state (`ṫ = 1`): an autonomous system, whose
/// right-hand side never reads the stage times a method passes.
struct Autonomous<'a>(ClosedArm<'a>);

type X7 = SVector<f64, 7>;

impl ode_solvers::System<f64, X7> for Autonomous<'_> {
    fn system(&self, _t: f64, y: &X7, dy: &mut X7) {
        let x = ArmState::from_fn(|i, _| y[i]);
        let mut dx = ArmState::zeros();
        self.0.rhs(y[6], &x, &mut dx);
        *dy = X7::from_fn(|i, _| if i < 6 { dx[i] } else { 1.0 });
    }
}

/// The crate's `Dop853` on the autonomous form, its defaults but the largest step (0.01 s, as
/// ours): the states it outputs (`Dense`: on the grid by its dense output; `Sparse`: at its
/// step ends, the time in the seventh component), and the work.
fn crate_dop853_autonomous(
    sc: &Scenario,
    tol: f64,
    out: ode_solvers::dop_shared::OutputType,
) -> Result<(Vec<X7>, u64, u64), String> {
    let x0 = x0(sc);
    let y0 = X7::from_fn(|i, _| if i < 6 { x0[i] } else { 0.0 });
    let mut s = ode_solvers::Dop853::from_param(
        Autonomous(arm(sc)),
        0.0,
        N as f64 * H,
        H,
        y0,
        tol,
        tol,
        0.9,
        0.0,
        0.333,
        6.0,
        0.01,
        0.0,
        100_000,
        1000,
        out,
    );
    let st = s.integrate().map_err(|e| format!("{e:?}"))?;
    Ok((
        s.y_out().clone(),
        (st.accepted_steps + st.rejected_steps) as u64,
        st.num_eval as u64,
    ))
}

fn six(v: &X7) -> ArmState {
    ArmState::from_fn(|i, _| v[i])
}

/// The converged solution (the hand-written pair at 1e-13) at the increasing times `ts` in
/// `[0, 12 s]`, by its dense output.
fn converged_at(sc: &Scenario, ts: &[f64]) -> Vec<ArmState> {
    let a = arm(sc);
    let settings = Dopri5Settings {
        rtol: 1e-13,
        atol: 1e-13,
        max_step: 0.01,
        min_step: 1e-14,
        max_rejections: 30,
    };
    let end = N as f64 * H;
    let mut d = Dopri5::new(settings, &a, 0.0, x0(sc), end);
    ts.iter()
        .map(|&t| {
            let t = t.min(end);
            while d.t() < t {
                d.step(&a, end).expect("the default scenario integrates");
            }
            d.dense(t)
        })
        .collect()
}

fn crate_dop853(sc: &Scenario) -> Result<(Vec<ArmState>, u64, u64), String> {
    // Its defaults but the largest step (0.01 s, as ours) and no stiffness test: with the
    // test on, it stops at t = 0.032 s with `StiffnessDetected`; the cause is its node
    // `c12 = 0` (see the module's documentation), not the loop's fast mode.
    let mut s = ode_solvers::Dop853::from_param(
        ForCrate(arm(sc)),
        0.0,
        N as f64 * H,
        H,
        x0(sc),
        TOL,
        TOL,
        0.9,
        0.0,
        0.333,
        6.0,
        0.01,
        0.0,
        1_000_000,
        u32::MAX,
        ode_solvers::dop_shared::OutputType::Dense,
    );
    let st = s.integrate().map_err(|e| format!("{e:?}"))?;
    let y = s.y_out().clone();
    Ok((
        y,
        (st.accepted_steps + st.rejected_steps) as u64,
        st.num_eval as u64,
    ))
}

fn largest_distance(a: &[ArmState], b: &[ArmState]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs().max())
        .fold(0.0, f64::max)
}

fn benches(c: &mut Criterion) {
    let sc = Scenario::paper();
    let (converged, _, _) = ours(&sc, 1e-13);
    let report = |name: &str, (y, steps, rhs): (Vec<ArmState>, u64, u64)| {
        assert_eq!(y.len(), N + 1, "{name}: the 1 ms grid");
        println!(
            "{name} at {TOL:e}: {steps} steps, {rhs} right-hand sides, largest distance on the grid from the converged solution {:.2e}",
            largest_distance(&y, &converged)
        );
    };
    report("armhand dopri5", ours(&sc, TOL));
    report("ode_solvers Dopri5", crate_dopri5(&sc));
    let dop853 = match crate_dop853(&sc) {
        Ok(r) => {
            report("ode_solvers Dop853", r);
            true
        }
        Err(e) => {
            println!("ode_solvers Dop853 at {TOL:e}: fails, {e}");
            false
        }
    };
    for tol in [1e-8, TOL, 1e-10] {
        use ode_solvers::dop_shared::OutputType;
        let run = crate_dop853_autonomous(&sc, tol, OutputType::Dense)
            .and_then(|d| Ok((d, crate_dop853_autonomous(&sc, tol, OutputType::Sparse)?.0)));
        match run {
            Ok(((grid, steps, rhs), ends)) => {
                let grid: Vec<ArmState> = grid.iter().map(six).collect();
                let ts: Vec<f64> = ends.iter().map(|e| e[6]).collect();
                let at_ends: Vec<ArmState> = ends.iter().map(six).collect();
                println!(
                    "ode_solvers Dop853 (t as a state) at {tol:e}: {steps} steps, {rhs} right-hand sides, largest distance from the converged solution on the grid (dense output) {:.2e}, at its step ends {:.2e}",
                    largest_distance(&grid, &converged),
                    largest_distance(&at_ends, &converged_at(&sc, &ts))
                );
            }
            Err(e) => println!("ode_solvers Dop853 (t as a state) at {tol:e}: fails, {e}"),
        }
    }
    let mut g = c.benchmark_group("ode");
    g.bench_function("armhand-dopri5", |b| b.iter(|| black_box(ours(&sc, TOL).2)));
    g.bench_function("ode_solvers-dopri5", |b| {
        b.iter(|| black_box(crate_dopri5(&sc).2))
    });
    g.bench_function("ode_solvers-dop853-t-as-state", |b| {
        b.iter(|| {
            black_box(
                crate_dop853_autonomous(&sc, TOL, ode_solvers::dop_shared::OutputType::Dense)
                    .map(|r| r.2),
            )
        })
    });
    if dop853 {
        g.bench_function("ode_solvers-dop853", |b| {
            b.iter(|| black_box(crate_dop853(&sc).map(|r| r.2)))
        });
    }
    g.finish();
}

criterion_group!(ode, benches);
criterion_main!(ode);
