//! The endpoint path, its time law, and the joint reference `r1` they define.
//!
//! Path (paper, section 4): `y = a (tanh(k (x_c − x) + φ) + 1)` for `x` between the start
//! and the end, with `a = 1/4`, `k = 20 m⁻¹`, `x_c = 0.3 m`, `φ = 0.7` in the paper.
//! Time law (reconstruction, scenario.md): `x(t) = x_0 + (x_1 − x_0) s(t / T_move)` with the
//! quintic `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` on `[0, 1]`, 0 before and 1 after. `y(t)` and its
//! derivatives follow by the chain rule. The joint reference comes from inverse kinematics
//! with `θ2 ≥ 0`, `θ̇d = J⁻¹ ṗ_d`, `θ̈d = J⁻¹ (p̈_d − J̇ θ̇d)`.

use crate::model::kinematics::{solve2, IkError, Links};
use crate::operators::signal::{Jet, Vec2};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The quintic smooth step `s(τ) = 10τ³ − 15τ⁴ + 6τ⁵` on `[0, 1]`, clamped outside, with
/// its first and second derivatives: `(s, s', s'')`.
#[inline]
pub fn quintic(tau: f64) -> (f64, f64, f64) {
    if tau <= 0.0 {
        (0.0, 0.0, 0.0)
    } else if tau >= 1.0 {
        (1.0, 0.0, 0.0)
    } else {
        let t2 = tau * tau;
        let t3 = t2 * tau;
        (
            t3 * (10.0 + tau * (-15.0 + 6.0 * tau)),
            t2 * (30.0 + tau * (-60.0 + 30.0 * tau)),
            tau * (60.0 + tau * (-180.0 + 120.0 * tau)),
        )
    }
}

/// The tanh endpoint path `y = scale · (tanh(steepness · (centre − x) + phase) + 1)` and its
/// quintic time law from `x_start` to `x_end` in `t_move`; also a scenario's `[path]`
/// section ([`crate::scenario::PathSpec`]), whose defaults are the paper's path (section 4)
/// and the reconstructed 8 s motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TanhPath {
    /// Height scale `a`.
    #[doc = crate::scenario::fields::field_doc!(PATH_SCALE)]
    pub scale: f64,
    /// Steepness `k`.
    #[doc = crate::scenario::fields::field_doc!(PATH_STEEPNESS)]
    pub steepness: f64,
    /// Centre of the step `x_c`.
    #[doc = crate::scenario::fields::field_doc!(PATH_CENTRE)]
    pub centre: f64,
    /// Phase `φ` inside the tanh.
    #[doc = crate::scenario::fields::field_doc!(PATH_PHASE)]
    pub phase: f64,
    /// Start abscissa `x_0`.
    #[doc = crate::scenario::fields::field_doc!(PATH_X_START)]
    pub x_start: f64,
    /// End abscissa `x_1`.
    #[doc = crate::scenario::fields::field_doc!(PATH_X_END)]
    pub x_end: f64,
    /// Duration of the motion `T_move`.
    #[doc = crate::scenario::fields::field_doc!(PATH_T_MOVE)]
    pub t_move: f64,
}

impl Default for TanhPath {
    fn default() -> Self {
        TanhPath {
            scale: 0.25,
            steepness: 20.0,
            centre: 0.3,
            phase: 0.7,
            x_start: 0.0,
            x_end: 0.6,
            t_move: 8.0,
        }
    }
}

/// The desired endpoint at one instant: position (m), velocity (m/s), acceleration (m/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EndpointRef {
    /// `p_d(t)`, m.
    pub p: Vec2,
    /// `ṗ_d(t)`, m/s.
    pub dp: Vec2,
    /// `p̈_d(t)`, m/s².
    pub ddp: Vec2,
}

impl TanhPath {
    /// `y(x)`, `dy/dx`, `d²y/dx²` on the path.
    pub fn shape(&self, x: f64) -> (f64, f64, f64) {
        let th = (self.steepness * (self.centre - x) + self.phase).tanh();
        let sech2 = 1.0 - th * th;
        (
            self.scale * (th + 1.0),
            -self.scale * self.steepness * sech2,
            -2.0 * self.scale * self.steepness * self.steepness * th * sech2,
        )
    }

    /// The desired endpoint at time `t` (s).
    pub fn at(&self, t: f64) -> EndpointRef {
        let (s, ds, dds) = quintic(t / self.t_move);
        let span = self.x_end - self.x_start;
        let x = self.x_start + span * s;
        let dx = span * ds / self.t_move;
        let ddx = span * dds / (self.t_move * self.t_move);
        let (y, dy, ddy) = self.shape(x);
        EndpointRef {
            p: Vec2::new(x, y),
            dp: Vec2::new(dx, dy * dx),
            ddp: Vec2::new(ddx, ddy * dx * dx + dy * ddx),
        }
    }
}

/// Why the joint reference could not be built at some instant.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ReferenceError {
    /// The path leaves the workspace.
    #[error("path point at t = {t:?} s: {source}")]
    OutOfReach {
        /// time, s.
        t: f64,
        /// the inverse-kinematics failure.
        source: IkError,
    },
    /// The path passes through (or too near) a singular configuration.
    #[error("path point ({}, {}) m at t = {t:?} s is at a singular configuration: |sin θ2| = {sin_q2:.3e}, must be ≥ {bound:.1e}", crate::model::kinematics::fixed6(*x), crate::model::kinematics::fixed6(*y))]
    Singular {
        /// time, s.
        t: f64,
        /// x, m.
        x: f64,
        /// y, m.
        y: f64,
        /// `|sin θ2|` there.
        sin_q2: f64,
        /// the smallest `|sin θ2|` accepted.
        bound: f64,
    },
    /// A supplied reference gave a value that is not finite.
    #[error("the joint reference at t = {} s is not finite", crate::model::kinematics::fixed6(*t))]
    NotFinite {
        /// time, s.
        t: f64,
    },
}

/// A joint reference `r1(t) = (θd, θ̇d, θ̈d)`: what the inner loop follows. The default is
/// the paper's tanh path through the inverse kinematics ([`TanhReference`]); an embedder
/// supplies another with [`crate::scenario::Scenario::resolve_with_reference`].
///
/// The scenario tabulates it once (on the half-step grid of the output step), so it is
/// evaluated about `4 T / h` times per scenario, not on the hot path; the error-controlled
/// integrator interpolates the tables between its nodes, and evaluates the reference itself
/// where that interpolation is not accurate enough (see `docs/numerics.md`).
pub trait JointReference: core::fmt::Debug + Send + Sync {
    /// `r1(t)` (its `iw` is not used), or why it cannot be computed at `t` (s).
    fn at(&self, t: f64) -> Result<Jet, ReferenceError>;
    /// The desired endpoint `p_d(t)` (m), for the endpoint error; by default `FK(θd(t))`.
    fn endpoint(&self, links: &Links, t: f64) -> Result<Vec2, ReferenceError> {
        Ok(links.forward(&self.at(t)?.w))
    }
    /// The times where the reference's higher derivatives jump (s, increasing): the
    /// interpolation of its tables never reaches across one, and the error-controlled
    /// integrator never steps across one. By default none.
    fn breaks(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// The paper's joint reference: the tanh path and its quintic time law, through the
/// closed-form inverse kinematics of the links ([`joint_reference`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhReference {
    /// The links.
    pub links: Links,
    /// The endpoint path and its time law.
    pub path: TanhPath,
}

impl JointReference for TanhReference {
    fn at(&self, t: f64) -> Result<Jet, ReferenceError> {
        joint_reference(&self.links, &self.path, t)
    }
    /// The path's own point (the inverse kinematics is not undone).
    fn endpoint(&self, _links: &Links, t: f64) -> Result<Vec2, ReferenceError> {
        Ok(self.path.at(t).p)
    }
    /// The end of the time law, `T_move`, where the jerk jumps.
    fn breaks(&self) -> Vec<f64> {
        vec![self.path.t_move]
    }
}

/// The smallest `|sin θ2|` at which the joint reference is computed: nearer to a singular
/// configuration `θ̇d = J⁻¹ ṗ_d` amplifies round-off by more than 10⁶.
pub const MIN_SIN_Q2: f64 = 1e-6;

/// The joint reference `r1(t) = (θd, θ̇d, θ̈d)` as a [`Jet`] (its `iw` is left zero: the
/// loop integrates the tracking error, not the reference).
pub fn joint_reference(links: &Links, path: &TanhPath, t: f64) -> Result<Jet, ReferenceError> {
    let e = path.at(t);
    let q = links
        .inverse(&e.p)
        .map_err(|source| ReferenceError::OutOfReach { t, source })?;
    let singular = |sin_q2: f64| ReferenceError::Singular {
        t,
        x: e.p[0],
        y: e.p[1],
        sin_q2,
        bound: MIN_SIN_Q2,
    };
    let sin_q2 = q[1].sin().abs();
    if sin_q2 < MIN_SIN_Q2 {
        return Err(singular(sin_q2));
    }
    let j = links.jacobian(&q);
    let dq = solve2(&j, &e.dp).ok_or_else(|| singular(sin_q2))?;
    let jd = links.jacobian_dot(&q, &dq);
    let ddq = solve2(&j, &(e.ddp - jd * dq)).ok_or_else(|| singular(sin_q2))?;
    Ok(Jet::new(q, dq, ddq, Vec2::zeros()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quintic_ends() {
        assert_eq!(quintic(0.0), (0.0, 0.0, 0.0));
        assert_eq!(quintic(1.0), (1.0, 0.0, 0.0));
        let (s, ds, _) = quintic(0.5);
        assert!((s - 0.5).abs() < 1e-15 && (ds - 1.875).abs() < 1e-12);
    }
}
