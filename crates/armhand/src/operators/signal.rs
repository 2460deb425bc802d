//! Signals and their samples.
//!
//! The arm's operators are differential: `D1(w) = M(w) ẅ + H(ẇ, w)` needs the first two
//! derivatives of the quasi-state at an instant, and `A1(y) = Kp y + Kd ẏ + Ki ∫y` the
//! running integral. A [`Jet`] carries exactly that, so that these operators are
//! memoryless functions of one sample (see [`Operator`](crate::operators::Operator)).

use core::ops::{Add, Neg, Sub};
use nalgebra::Vector2;

/// A vector of the two joints, `(·₁, ·₂)`.
pub type Vec2 = Vector2<f64>;

/// One sample of a twice-differentiable joint-space signal `w(t)`: its value, first and
/// second derivatives and running integral `∫₀ᵗ w`.
///
/// Units follow the signal: for joint angles, rad, rad/s, rad/s² and rad·s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Jet {
    /// `w(t)`.
    pub w: Vec2,
    /// `ẇ(t)`.
    pub dw: Vec2,
    /// `ẅ(t)`.
    pub ddw: Vec2,
    /// `∫₀ᵗ w(s) ds`.
    pub iw: Vec2,
}

impl Jet {
    /// A jet from its four parts.
    pub fn new(w: Vec2, dw: Vec2, ddw: Vec2, iw: Vec2) -> Self {
        Jet { w, dw, ddw, iw }
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet::new(
            self.w + o.w,
            self.dw + o.dw,
            self.ddw + o.ddw,
            self.iw + o.iw,
        )
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet::new(
            self.w - o.w,
            self.dw - o.dw,
            self.ddw - o.ddw,
            self.iw - o.iw,
        )
    }
}

impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet::new(-self.w, -self.dw, -self.ddw, -self.iw)
    }
}

/// A smooth test signal `w(t) = c + Σ_j a_j sin(ω_j t + φ_j)` per joint, with its
/// derivatives and integral in closed form. Used to test operator identities on
/// quasi-states that are not the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoids {
    /// Constant part `c`, per joint.
    pub offset: Vec2,
    /// Terms `(a, ω, φ)` per joint: amplitude, angular frequency (rad/s), phase (rad).
    pub terms: Vec<[(f64, f64, f64); 2]>,
}

impl Sinusoids {
    /// The jet of the signal at time `t` (s).
    pub fn jet(&self, t: f64) -> Jet {
        let mut j = Jet {
            w: self.offset,
            iw: self.offset * t,
            ..Jet::default()
        };
        for term in &self.terms {
            for (i, &(a, om, ph)) in term.iter().enumerate() {
                let (s, c) = (om * t + ph).sin_cos();
                j.w[i] += a * s;
                j.dw[i] += a * om * c;
                j.ddw[i] -= a * om * om * s;
                if om != 0.0 {
                    j.iw[i] += a / om * (ph.cos() - c);
                } else {
                    j.iw[i] += a * ph.sin() * t;
                }
            }
        }
        j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sinusoid_jet_parts_are_consistent() {
        let s = Sinusoids {
            offset: Vec2::new(0.3, -0.2),
            terms: vec![
                [(0.5, 2.0, 0.1), (0.2, 7.0, -1.0)],
                [(0.1, 0.0, 0.4), (0.3, 1.0, 0.0)],
            ],
        };
        let (t, h) = (0.7, 1e-5);
        let (a, b, c) = (s.jet(t - h), s.jet(t), s.jet(t + h));
        assert!(((c.w - a.w) / (2.0 * h) - b.dw).norm() < 1e-8);
        assert!(((c.dw - a.dw) / (2.0 * h) - b.ddw).norm() < 1e-7);
        assert!(((c.iw - a.iw) / (2.0 * h) - b.w).norm() < 1e-8);
        assert_eq!(s.jet(0.0).iw, Vec2::zeros());
    }
}
