//! Forward and inverse kinematics of the two-link arm, with velocity and acceleration.
//!
//! Endpoint `p = (l1 cos θ1 + l2 cos(θ1 + θ2), l1 sin θ1 + l2 sin(θ1 + θ2))` (m), Jacobian
//! `J = ∂p/∂θ`, so that `ṗ = J θ̇` and `p̈ = J θ̈ + J̇ θ̇`.

use crate::operators::signal::Vec2;
use nalgebra::Matrix2;
use thiserror::Error;

/// Link lengths `l1, l2` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Links {
    /// Length of link 1, m.
    pub l1: f64,
    /// Length of link 2, m.
    pub l2: f64,
}

/// Why a point has no inverse kinematics on the chosen elbow branch.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum IkError {
    /// The point is farther than `l1 + l2` or nearer than `|l1 − l2|` from the base.
    #[error("point ({}, {}) m is out of reach: distance {} m, reachable [{}, {}] m", fixed6(*x), fixed6(*y), fixed6(*distance), fixed6(*min), fixed6(*max))]
    OutOfReach {
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
        /// distance from the base, m.
        distance: f64,
        /// nearest reachable distance `|l1 − l2|`, m.
        min: f64,
        /// farthest reachable distance `l1 + l2`, m.
        max: f64,
    },
}

impl Links {
    /// Endpoint position `p(θ)` (m).
    #[inline]
    pub fn forward(&self, q: &Vec2) -> Vec2 {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Vec2::new(self.l1 * c1 + self.l2 * c12, self.l1 * s1 + self.l2 * s12)
    }

    /// Jacobian `J(θ) = ∂p/∂θ` (m/rad).
    pub fn jacobian(&self, q: &Vec2) -> Matrix2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        Matrix2::new(
            -self.l1 * s1 - self.l2 * s12,
            -self.l2 * s12,
            self.l1 * c1 + self.l2 * c12,
            self.l2 * c12,
        )
    }

    /// Time derivative of the Jacobian along `θ̇`, `J̇(θ, θ̇)` (m/(rad·s)).
    pub fn jacobian_dot(&self, q: &Vec2, dq: &Vec2) -> Matrix2<f64> {
        let (s1, c1) = q[0].sin_cos();
        let (s12, c12) = (q[0] + q[1]).sin_cos();
        let w12 = dq[0] + dq[1];
        Matrix2::new(
            -self.l1 * c1 * dq[0] - self.l2 * c12 * w12,
            -self.l2 * c12 * w12,
            -self.l1 * s1 * dq[0] - self.l2 * s12 * w12,
            -self.l2 * s12 * w12,
        )
    }

    /// `det J = l1 l2 sin θ2` (m²); zero at the singular configurations `θ2 = 0, π`.
    pub fn jacobian_det(&self, q: &Vec2) -> f64 {
        self.l1 * self.l2 * q[1].sin()
    }

    /// Inverse kinematics on the elbow branch `θ2 ∈ [0, π]` (closed form).
    pub fn inverse(&self, p: &Vec2) -> Result<Vec2, IkError> {
        let (x, y) = (p[0], p[1]);
        let r2 = x * x + y * y;
        let (min, max) = ((self.l1 - self.l2).abs(), self.l1 + self.l2);
        let c2 = (r2 - self.l1 * self.l1 - self.l2 * self.l2) / (2.0 * self.l1 * self.l2);
        if !(-1.0..=1.0).contains(&c2) || !c2.is_finite() {
            return Err(IkError::OutOfReach {
                x,
                y,
                distance: r2.sqrt(),
                min,
                max,
            });
        }
        let q2 = c2.acos();
        let (s2, c2) = q2.sin_cos();
        let q1 = y.atan2(x) - (self.l2 * s2).atan2(self.l1 + self.l2 * c2);
        Ok(Vec2::new(q1, q2))
    }
}

/// `J⁻¹ v` for a 2×2 `J`, by Cramer's rule; `None` when `J` is singular to round-off.
pub fn solve2(j: &Matrix2<f64>, v: &Vec2) -> Option<Vec2> {
    let det = j[(0, 0)] * j[(1, 1)] - j[(0, 1)] * j[(1, 0)];
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    Some(Vec2::new(
        (j[(1, 1)] * v[0] - j[(0, 1)] * v[1]) / det,
        (j[(0, 0)] * v[1] - j[(1, 0)] * v[0]) / det,
    ))
}

/// A number with six decimals for a message, or in scientific form when it is so large or
/// small that six decimals would print hundreds of digits or none.
pub(crate) fn fixed6(v: f64) -> String {
    if v == 0.0 || (1e-3..1e9).contains(&v.abs()) || !v.is_finite() {
        format!("{v:.6}")
    } else {
        format!("{v:.6e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_of_reach_point_is_reported() {
        let l = Links { l1: 0.29, l2: 0.34 };
        assert!(matches!(
            l.inverse(&Vec2::new(0.7, 0.0)),
            Err(IkError::OutOfReach { .. })
        ));
        let q = l.inverse(&Vec2::new(0.3, 0.2)).unwrap();
        assert!((l.forward(&q) - Vec2::new(0.3, 0.2)).norm() < 1e-14);
        assert!(q[1] >= 0.0);
    }
}
