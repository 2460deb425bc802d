//! The two-link arm in the horizontal plane (paper eqs. 1-2).
//!
//! `M(θ) θ̈ + H(θ̇, θ) = τ` with
//!
//! ```text
//! M = [ Z1 + 2 Z2 cos θ2   Z3 + Z2 cos θ2 ]      H = [ −Z2 sin θ2 (θ̇2² + 2 θ̇1 θ̇2) ]
//!     [ Z3 + Z2 cos θ2     Z3             ]          [  Z2 θ̇1² sin θ2              ]
//! ```
//!
//! `Z1, Z2, Z3` (kg·m²) are the structural parameters. The same type serves the model (what
//! the controller knows) and the true plant (what is simulated).

use crate::numerics::lanes::Lanes;
use crate::operators::signal::Vec2;
use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};

/// Structural parameters `Z = (Z1, Z2, Z3)` of the arm, in kg·m².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ArmParams {
    /// `(Z1, Z2, Z3)`, kg·m².
    pub z: [f64; 3],
}

/// How far a parameter set is from violating physical realisability (findings.md §4).
///
/// `M(θ)` is positive definite for every `θ` exactly when `Z3 > 0` and
/// `Z3 (Z1 − Z3) > Z2²`; masses and inertias that are positive also give `Z1 > 2 Z2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Physicality {
    /// `Z3`, kg·m²; must be `> 0`.
    pub z3: f64,
    /// `Z3 (Z1 − Z3) − Z2²`, (kg·m²)²; must be `> 0`.
    pub det_margin: f64,
    /// `Z1 − 2 Z2`, kg·m²; must be `> 0`.
    pub z1_margin: f64,
}

impl Physicality {
    /// Whether all three margins are positive.
    pub fn holds(&self) -> bool {
        self.z3 > 0.0 && self.det_margin > 0.0 && self.z1_margin > 0.0
    }
}

impl ArmParams {
    /// Parameters from `(Z1, Z2, Z3)` in kg·m².
    pub const fn new(z: [f64; 3]) -> Self {
        ArmParams { z }
    }

    /// The parameters `(1 + δ_i) Z_i`.
    pub fn perturbed(&self, delta: [f64; 3]) -> Self {
        ArmParams::new([
            self.z[0] * (1.0 + delta[0]),
            self.z[1] * (1.0 + delta[1]),
            self.z[2] * (1.0 + delta[2]),
        ])
    }

    /// The physical-realisability margins of these parameters.
    pub fn physicality(&self) -> Physicality {
        let [z1, z2, z3] = self.z;
        Physicality {
            z3,
            det_margin: z3 * (z1 - z3) - z2 * z2,
            z1_margin: z1 - 2.0 * z2,
        }
    }

    /// Parameters of a physical arm: link masses `m` (kg), centre-of-mass distances `lg`
    /// from the joints (m), inertias `inertia` about the centres of mass (kg·m²) and the
    /// length `l1` of link 1 (m), as in the paper's definitions under eq. (2).
    pub fn from_physical(m: [f64; 2], lg: [f64; 2], inertia: [f64; 2], l1: f64) -> Self {
        let z1 = m[0] * lg[0] * lg[0] + m[1] * (l1 * l1 + lg[1] * lg[1]) + inertia[0] + inertia[1];
        let z2 = m[1] * l1 * lg[1];
        let z3 = m[1] * lg[1] * lg[1] + inertia[1];
        ArmParams::new([z1, z2, z3])
    }

    /// The inertia matrix `M(θ)` (kg·m²); depends on `θ2` only.
    #[inline]
    pub fn mass_matrix(&self, q: &Vec2) -> Matrix2<f64> {
        self.mass_matrix_cos(q[1].cos())
    }

    /// `M` from `cos θ2`.
    #[inline]
    pub fn mass_matrix_cos(&self, c2: f64) -> Matrix2<f64> {
        let [z1, z2, z3] = self.z;
        let m12 = z3 + z2 * c2;
        Matrix2::new(z1 + 2.0 * z2 * c2, m12, m12, z3)
    }

    /// The Coriolis-centrifugal vector `H(θ̇, θ)` (N·m).
    #[inline]
    pub fn coriolis(&self, q: &Vec2, dq: &Vec2) -> Vec2 {
        self.coriolis_sin(q[1].sin(), dq)
    }

    /// `H` from `sin θ2`.
    #[inline]
    pub fn coriolis_sin(&self, s2: f64, dq: &Vec2) -> Vec2 {
        let z2s = self.z[1] * s2;
        Vec2::new(
            -z2s * (dq[1] * dq[1] + 2.0 * dq[0] * dq[1]),
            z2s * dq[0] * dq[0],
        )
    }

    /// A Coriolis matrix `C(θ, θ̇)` with `C θ̇ = H` and `Ṁ − 2C` skew-symmetric
    /// (the Christoffel-symbol choice).
    pub fn coriolis_matrix(&self, q: &Vec2, dq: &Vec2) -> Matrix2<f64> {
        let h = -self.z[1] * q[1].sin();
        Matrix2::new(h * dq[1], h * (dq[0] + dq[1]), -h * dq[0], 0.0)
    }

    /// Inverse dynamics `M(θ) θ̈ + H(θ̇, θ)` (N·m).
    #[inline]
    pub fn inverse_dynamics(&self, q: &Vec2, dq: &Vec2, ddq: &Vec2) -> Vec2 {
        let (s2, c2) = q[1].sin_cos();
        self.mass_matrix_cos(c2) * ddq + self.coriolis_sin(s2, dq)
    }

    /// Forward dynamics `θ̈ = M(θ)⁻¹ (τ − H(θ̇, θ))` (rad/s²) for the applied torque `τ` (N·m).
    ///
    /// The 2×2 system is solved by Cramer's rule, written out: it is the hot spot of the
    /// simulation, and a general LU costs several times as much for the same digits.
    #[inline]
    pub fn forward_dynamics(&self, q: &Vec2, dq: &Vec2, tau: &Vec2) -> Vec2 {
        let z = self.z;
        let a = forward_dynamics(z, q[1], [dq[0], dq[1]], [tau[0], tau[1]]);
        Vec2::new(a[0], a[1])
    }

    /// Kinetic energy `½ θ̇ᵀ M(θ) θ̇` (J).
    pub fn kinetic_energy(&self, q: &Vec2, dq: &Vec2) -> f64 {
        0.5 * dq.dot(&(self.mass_matrix(q) * dq))
    }
}

/// `θ̈ = M(θ)⁻¹ (τ − H(θ̇, θ))` for the structural parameters `z` (`Z1, Z2, Z3`), the elbow
/// angle `q2` (rad), the rates `dq` (rad/s) and the torque `tau` (N·m), in any number of
/// [`Lanes`]: the one arm dynamics of the simulator, of a sweep's lanes and of
/// [`ArmParams::forward_dynamics`]. `sin θ2` and `cos θ2` by [`crate::numerics::lanes::sin_cos`], the
/// 2×2 system by Cramer's rule (`M` is symmetric and positive definite on a physical arm).
#[inline(always)]
pub fn forward_dynamics<T: Lanes>(z: [T; 3], q2: T, dq: [T; 2], tau: [T; 2]) -> [T; 2] {
    let (s2, c2) = crate::numerics::lanes::sin_cos(q2);
    let [z1, z2, z3] = z;
    let m11 = z1 + T::splat(2.0) * z2 * c2;
    let m12 = z3 + z2 * c2;
    // H, as `coriolis_sin` writes it.
    let z2s = z2 * s2;
    let h = [
        z2s.neg() * (dq[1] * dq[1] + T::splat(2.0) * dq[0] * dq[1]),
        z2s * dq[0] * dq[0],
    ];
    let rhs = [tau[0] - h[0], tau[1] - h[1]];
    let det = m11 * z3 - m12 * m12;
    [
        (z3 * rhs[0] - m12 * rhs[1]) / det,
        (m11 * rhs[1] - m12 * rhs[0]) / det,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_dynamics_inverts_inverse_dynamics() {
        let p = ArmParams::new([0.4507, 0.1575, 0.1530]);
        let (q, dq, ddq) = (
            Vec2::new(0.3, 1.1),
            Vec2::new(-0.7, 2.0),
            Vec2::new(3.0, -1.0),
        );
        let tau = p.inverse_dynamics(&q, &dq, &ddq);
        assert!((p.forward_dynamics(&q, &dq, &tau) - ddq).norm() < 1e-12);
    }

    #[test]
    fn coriolis_matrix_reproduces_h() {
        let p = ArmParams::new([0.4507, 0.1575, 0.1530]);
        let (q, dq) = (Vec2::new(0.3, 1.1), Vec2::new(-0.7, 2.0));
        assert!((p.coriolis_matrix(&q, &dq) * dq - p.coriolis(&q, &dq)).norm() < 1e-14);
    }

    #[test]
    fn paper_parameters_are_physical_and_half_z3_box_corner_is_not() {
        let p = ArmParams::new([0.4507, 0.1575, 0.1530]);
        assert!(p.physicality().holds());
        assert!(!p.perturbed([-0.5, -0.5, 0.5]).physicality().holds());
    }
}
