//! Problems with known answers, shared by the tests and the benchmarks.

use crate::model::arm::ArmParams;
use crate::numerics::rk4::OdeSystem;
use crate::operators::signal::Vec2;
use nalgebra::SVector;

/// The free arm, `τ = 0` and no disturbance: `M(θ) θ̈ + H(θ̇, θ) = 0`. Its kinetic energy
/// `½ θ̇ᵀ M(θ) θ̇` is conserved (no gravity in the horizontal plane, no friction).
/// State `(θ1, θ2, θ̇1, θ̇2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeArm {
    /// The arm's parameters.
    pub params: ArmParams,
}

impl OdeSystem<4> for FreeArm {
    fn rhs(&self, _t: f64, x: &SVector<f64, 4>, dx: &mut SVector<f64, 4>) {
        let q = Vec2::new(x[0], x[1]);
        let dq = Vec2::new(x[2], x[3]);
        let ddq = self.params.forward_dynamics(&q, &dq, &Vec2::zeros());
        *dx = SVector::<f64, 4>::new(dq[0], dq[1], ddq[0], ddq[1]);
    }
}

impl FreeArm {
    /// Kinetic energy of a state (J).
    pub fn energy(&self, x: &SVector<f64, 4>) -> f64 {
        self.params
            .kinetic_energy(&Vec2::new(x[0], x[1]), &Vec2::new(x[2], x[3]))
    }
}

/// `ẏ = y cos t`, `y(0) = 1`, with the solution `y(t) = exp(sin t)`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExpSin;

impl OdeSystem<1> for ExpSin {
    fn rhs(&self, t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>) {
        dx[0] = x[0] * t.cos();
    }
}

impl ExpSin {
    /// The exact solution at `t`.
    pub fn exact(t: f64) -> f64 {
        t.sin().exp()
    }
}

/// The paper's scenario with a hysteretic true finger: `plays` plays per finger on the
/// thresholds `0.25 k` kPa (`k = 1 … plays`), each weighing `0.3 a_1 / plays` (the rising
/// and falling branches about 30 % of the positive-branch gain apart over the run's few
/// kPa), from the virgin state.
pub fn hysteretic_paper(plays: usize) -> crate::scenario::ScenarioSpec {
    let mut spec = crate::scenario::ScenarioSpec::default();
    for f in &mut spec.hand.fingers {
        let w = 0.3 * f.gains[0] / plays.max(1) as f64;
        f.hysteresis = Some(crate::scenario::HysteresisSpec {
            thresholds: (1..=plays).map(|k| 0.25 * k as f64).collect(),
            weights: vec![w; plays],
            initial: None,
            width_scale: 1.0,
        });
    }
    spec
}
