//! Problems with known answers, shared by the tests and the benchmarks.

use crate::arm::ArmParams;
use crate::rk4::OdeSystem;
use crate::signal::Vec2;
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
