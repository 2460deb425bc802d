//! The arm model (eqs. 1-2) against two independent rigid-body libraries, Pinocchio and
//! MuJoCo, through fixtures made by `tools/references/make_fixtures.py` (see its header
//! and `tools/references/README.md`; no Python is needed here).
//!
//! * The physical parameters stored in the fixtures give the scenario's `Z` and `Z̃ = 1.5 Z`
//!   through [`ArmParams::from_physical`], to 1e-12 relative.
//! * At every stored state, `M(θ)`, `H(θ̇, θ)` and `θ̈ = M⁻¹ (τ − H)` agree with both
//!   libraries to 1e-10 relative, where the relative error of an entry `a` against the
//!   reference `b` is `|a − b| / max(1, |b|)` and a quantity's error is the worst entry.
//! * A 2 s open-loop run integrated by [`Rk4`] agrees with MuJoCo's RK4: to round-off at
//!   MuJoCo's own step (same scheme, same stage times), and, at a ten times smaller step,
//!   to within MuJoCo's truncation error, estimated in the fixture by Richardson
//!   extrapolation.

use armhand::model::arm::ArmParams;
use armhand::numerics::rk4::Rk4;
use armhand::operators::signal::Vec2;
use armhand::scenario::Scenario;
use nalgebra::{Matrix2, SVector};
use serde::Deserialize;

const STATES: &str = include_str!("fixtures/arm_reference_states.json");
const TRAJECTORY: &str = include_str!("fixtures/arm_reference_trajectory.json");

/// Relative agreement required of `M`, `H` and `θ̈` against each reference.
const TOL_STATES: f64 = 1e-10;

#[derive(Debug, Deserialize)]
struct Generator {
    python: String,
    numpy: String,
    pinocchio: String,
    mujoco: String,
    seed: u64,
    command: String,
}

#[derive(Debug, Deserialize)]
struct Physical {
    /// Link masses, kg.
    m: [f64; 2],
    /// Centre-of-mass distances from the joints, m.
    lg: [f64; 2],
    /// Inertias about the centres of mass, kg·m².
    inertia: [f64; 2],
    /// Link lengths, m.
    l1: f64,
    l2: f64,
}

impl Physical {
    fn params(&self) -> ArmParams {
        ArmParams::from_physical(self.m, self.lg, self.inertia, self.l1)
    }
}

#[derive(Debug, Deserialize)]
struct Dynamics {
    m: [[f64; 2]; 2],
    h: [f64; 2],
    ddq: [f64; 2],
}

#[derive(Debug, Deserialize)]
struct State {
    q: [f64; 2],
    dq: [f64; 2],
    tau: [f64; 2],
    pinocchio: Dynamics,
    mujoco: Dynamics,
}

#[derive(Debug, Deserialize)]
struct Arm {
    name: String,
    z: [f64; 3],
    physical: Physical,
    states: Vec<State>,
}

#[derive(Debug, Deserialize)]
struct StatesFixture {
    generator: Generator,
    arms: Vec<Arm>,
}

#[derive(Debug, Deserialize)]
struct Sample {
    t: f64,
    q: [f64; 2],
    dq: [f64; 2],
}

#[derive(Debug, Deserialize)]
struct TrajectoryFixture {
    generator: Generator,
    arm: String,
    z: [f64; 3],
    physical: Physical,
    q0: [f64; 2],
    dq0: [f64; 2],
    timestep: f64,
    duration: f64,
    sample_every_steps: usize,
    richardson_error_estimate: [f64; 4],
    samples: Vec<Sample>,
}

fn states() -> StatesFixture {
    serde_json::from_str(STATES).expect("arm_reference_states.json parses")
}

fn trajectory() -> TrajectoryFixture {
    serde_json::from_str(TRAJECTORY).expect("arm_reference_trajectory.json parses")
}

/// `|a − b| / max(1, |b|)`.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// The worst entry of `rel` over two equally long slices.
fn worst_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(&x, &y)| rel(x, y))
        .fold(0.0, f64::max)
}

/// The scenario's parameters for an arm of the fixture.
fn scenario_z(name: &str) -> [f64; 3] {
    let paper = Scenario::paper();
    match name {
        "model" => paper.arm_model().z,
        "truth" => paper.arm_truth().z,
        other => panic!("unknown arm {other:?} in the fixture"),
    }
}

fn describe(g: &Generator) -> String {
    format!(
        "pinocchio {}, mujoco {}, numpy {}, python {}, seed {} (regenerate: {})",
        g.pinocchio, g.mujoco, g.numpy, g.python, g.seed, g.command
    )
}

#[test]
fn physical_parameters_give_the_scenario_z() {
    let fixture = states();
    let links = Scenario::paper().links();
    let mut names: Vec<&str> = fixture.arms.iter().map(|a| a.name.as_str()).collect();
    names.sort_unstable();
    assert_eq!(names, ["model", "truth"]);
    for arm in &fixture.arms {
        let p = &arm.physical;
        assert_eq!((p.l1, p.l2), (links.l1, links.l2), "{}", arm.name);
        assert!(p.m.iter().chain(&p.inertia).all(|&v| v > 0.0));
        assert!(p.lg[0] > 0.0 && p.lg[0] < p.l1 && p.lg[1] > 0.0 && p.lg[1] < p.l2);
        let z = p.params().z;
        let want = scenario_z(&arm.name);
        assert!(
            worst_rel(&z, &want) < 1e-12,
            "{}: {z:?} vs {want:?}",
            arm.name
        );
        assert!(
            worst_rel(&arm.z, &want) < 1e-12,
            "{}: {:?}",
            arm.name,
            arm.z
        );
    }
    let traj = trajectory();
    let want = scenario_z(&traj.arm);
    assert!(worst_rel(&traj.physical.params().z, &want) < 1e-12);
    assert!(worst_rel(&traj.z, &want) < 1e-12);
}

/// The worst relative errors of (`M`, `H`, `θ̈`) against one library over an arm's states.
fn worst_against(arm: &Arm, reference: impl Fn(&State) -> &Dynamics) -> [f64; 3] {
    let params = arm.physical.params();
    let mut worst = [0.0_f64; 3];
    for s in &arm.states {
        let (q, dq, tau) = (Vec2::from(s.q), Vec2::from(s.dq), Vec2::from(s.tau));
        let r = reference(s);
        let m = params.mass_matrix(&q);
        let m_ref = Matrix2::new(r.m[0][0], r.m[0][1], r.m[1][0], r.m[1][1]);
        worst[0] = worst[0].max(worst_rel(m.as_slice(), m_ref.as_slice()));
        let h = params.coriolis(&q, &dq);
        worst[1] = worst[1].max(worst_rel(h.as_slice(), &r.h));
        let ddq = params.forward_dynamics(&q, &dq, &tau);
        worst[2] = worst[2].max(worst_rel(ddq.as_slice(), &r.ddq));
    }
    worst
}

#[test]
fn mass_matrix_coriolis_and_forward_dynamics_match_pinocchio_and_mujoco() {
    let fixture = states();
    let about = describe(&fixture.generator);
    for arm in &fixture.arms {
        assert!(
            arm.states.len() >= 200,
            "{}: {}",
            arm.name,
            arm.states.len()
        );
        for (library, worst) in [
            ("pinocchio", worst_against(arm, |s| &s.pinocchio)),
            ("mujoco", worst_against(arm, |s| &s.mujoco)),
        ] {
            eprintln!(
                "{} arm vs {library}, {} states: worst relative error M {:.2e}, H {:.2e}, \
                 ddq {:.2e}",
                arm.name,
                arm.states.len(),
                worst[0],
                worst[1],
                worst[2]
            );
            for (what, w) in ["M", "H", "ddq"].iter().zip(worst) {
                assert!(
                    w < TOL_STATES,
                    "{} arm: {what} differs from {library} by {w:e} relative; {about}",
                    arm.name
                );
            }
        }
    }
}

#[test]
fn references_exercise_the_whole_circle_and_real_velocities() {
    // Guards against a fixture that agrees trivially (θ2 near 0, θ̇ near 0).
    for arm in &states().arms {
        let q2_min = arm
            .states
            .iter()
            .map(|s| s.q[1])
            .fold(f64::INFINITY, f64::min);
        let q2_max = arm
            .states
            .iter()
            .map(|s| s.q[1])
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(q2_min < -3.0 && q2_max > 3.0, "{}", arm.name);
        let h_max = arm
            .states
            .iter()
            .map(|s| s.mujoco.h[0].abs())
            .fold(0.0, f64::max);
        assert!(h_max > 1.0, "{}: largest |H1| {h_max}", arm.name);
    }
}

/// The open-loop torque of the trajectory fixture, `τ(t) = (0.3 sin 2t, 0.1 cos 3t)` N·m.
fn torque(t: f64) -> Vec2 {
    Vec2::new(0.3 * (2.0 * t).sin(), 0.1 * (3.0 * t).cos())
}

/// Integrates the fixture's run with [`Rk4`] at step `fixture.timestep / refine` and
/// returns the worst deviation from the MuJoCo samples per component `(θ1, θ2, θ̇1, θ̇2)`
/// and the number of steps taken.
fn deviation_from_mujoco(fixture: &TrajectoryFixture, refine: usize) -> ([f64; 4], usize) {
    let params = fixture.physical.params();
    let plant = move |t: f64, x: &SVector<f64, 4>, dx: &mut SVector<f64, 4>| {
        let q = Vec2::new(x[0], x[1]);
        let dq = Vec2::new(x[2], x[3]);
        let ddq = params.forward_dynamics(&q, &dq, &torque(t));
        *dx = SVector::<f64, 4>::new(dq[0], dq[1], ddq[0], ddq[1]);
    };
    let h = fixture.timestep / refine as f64;
    let every = fixture.sample_every_steps * refine;
    let n = (fixture.duration / h).round() as usize;
    assert_eq!(n % every, 0);
    assert_eq!(fixture.samples.len(), n / every + 1);
    let mut x =
        SVector::<f64, 4>::new(fixture.q0[0], fixture.q0[1], fixture.dq0[0], fixture.dq0[1]);
    let mut worst = [0.0_f64; 4];
    let mut compare = |k: usize, x: &SVector<f64, 4>| {
        let s = &fixture.samples[k / every];
        assert!((s.t - k as f64 * h).abs() < 1e-9, "sample time {}", s.t);
        let want = [s.q[0], s.q[1], s.dq[0], s.dq[1]];
        for i in 0..4 {
            worst[i] = worst[i].max((x[i] - want[i]).abs());
        }
    };
    compare(0, &x);
    for k in 0..n {
        Rk4.step(&plant, k as f64 * h, h, &mut x);
        if (k + 1) % every == 0 {
            compare(k + 1, &x);
        }
    }
    (worst, n)
}

/// `[a, b, c, d]` in scientific notation.
fn sci(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.2e}")).collect();
    format!("[{}]", parts.join(", "))
}

/// The largest magnitude of each state component over the MuJoCo samples.
fn state_scale(fixture: &TrajectoryFixture) -> [f64; 4] {
    let mut scale = [0.0_f64; 4];
    for s in &fixture.samples {
        for (i, v) in [s.q[0], s.q[1], s.dq[0], s.dq[1]].into_iter().enumerate() {
            scale[i] = scale[i].max(v.abs());
        }
    }
    scale
}

/// Rounding committed in one RK4 step, relative to `max(1, |x|)`: a few ulps from the four
/// stages, their weighted sum, and `sin`/`cos` of the torque and of `θ2`, taken as `16 ε`.
const ROUND_OFF_PER_STEP: f64 = 16.0 * f64::EPSILON;

/// Worst-case round-off after `n` steps: the per-step errors added linearly.
fn round_off_bound(n: usize, scale: f64) -> f64 {
    ROUND_OFF_PER_STEP * n as f64 * scale.max(1.0)
}

/// Typical round-off after `n` steps: two implementations that order their arithmetic
/// differently make independent rounding errors, which add up like a random walk, `∝ √n`.
/// (The linear bound would be `≈ 2e-10` at 20 000 steps, two hundred times the truncation
/// error the finer-step test is meant to resolve.)
fn round_off_typical(n: usize, scale: f64) -> f64 {
    ROUND_OFF_PER_STEP * (n as f64).sqrt() * scale.max(1.0)
}

#[test]
fn open_loop_trajectory_at_mujocos_step_matches_to_round_off() {
    // MuJoCo's RK4 evaluates the torque at the stage times t, t + h/2, t + h/2, t + h
    // (the script sets it in a control callback and checks the times), so it computes the
    // same classic RK4 as `Rk4` at the same step: the runs differ by round-off only, within
    // `round_off_bound` (≈ 1e-11 here; observed ≈ 1e-13).
    let fixture = trajectory();
    let (worst, n) = deviation_from_mujoco(&fixture, 1);
    let scale = state_scale(&fixture);
    eprintln!(
        "open loop, h = {} s ({n} steps), same step as MuJoCo: worst |Δx| {}",
        fixture.timestep,
        sci(&worst)
    );
    for i in 0..4 {
        let tol = round_off_bound(n, scale[i]);
        assert!(
            worst[i] <= tol,
            "component {i}: {:e} > {tol:e}; {}",
            worst[i],
            describe(&fixture.generator)
        );
    }
    // The arm really moved.
    let last = fixture.samples.last().expect("samples");
    assert!((last.q[1] - fixture.q0[1]).abs() > 1.0);
}

#[test]
fn open_loop_trajectory_at_a_finer_step_agrees_within_mujocos_truncation_error() {
    // At h/10, `Rk4`'s own truncation error is 10⁴ times smaller than MuJoCo's at h (fourth
    // order), so the deviation is MuJoCo's truncation error, which the fixture estimates
    // by Richardson extrapolation from a second run at h/2 (e ≈ |x_h − x_{h/2}| · 16/15).
    // Allowed: twice that estimate, plus round-off over the steps of both runs. (Observed
    // with the committed fixture: 0.8 to 0.97 times the estimate, as it should be.)
    let fixture = trajectory();
    let (worst, n) = deviation_from_mujoco(&fixture, 10);
    let scale = state_scale(&fixture);
    let n_mujoco = n / 10;
    eprintln!(
        "open loop, h = {} s ({n} steps) vs MuJoCo at {} s: worst |Δx| {}, \
         Richardson estimate of MuJoCo's error {}",
        fixture.timestep / 10.0,
        fixture.timestep,
        sci(&worst),
        sci(&fixture.richardson_error_estimate)
    );
    for i in 0..4 {
        let estimate = fixture.richardson_error_estimate[i];
        assert!(
            estimate < 1e-10,
            "component {i}: MuJoCo's step is too coarse"
        );
        let tol = 2.0 * estimate + round_off_typical(n + n_mujoco, scale[i]);
        assert!(
            worst[i] <= tol,
            "component {i}: {:e} > {tol:e}; {}",
            worst[i],
            describe(&fixture.generator)
        );
    }
}
