//! Control laws as the simulation loop sees them.
//!
//! The loop does not know which controller it runs. The inner loop's law is an
//! [`Operator`] from [`ArmSignals`] (the reference, the measured output and the tracking
//! error at one instant) to the torque; each finger's law is a [`FingerLaw`], a
//! [`CausalOperator`] stepped once per sample. The paper's RRCF design is [`RrcfArm`] with
//! [`FingerChannel`]; classical baselines ([`crate::baseline`]) implement the same
//! two interfaces.

use crate::hand::{FingerChannel, FingerFailure, LoopPoint};
use crate::operator::{CausalOperator, Operator};
use crate::rcf::arm::{ArmFactorization, A1};
use crate::signal::{Jet, Vec2};

/// What an inner-loop control law sees at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmSignals {
    /// The joint reference `r1 = (θd, θ̇d, θ̈d)` (its `iw` is not used).
    pub r: Jet,
    /// The measured output `y1 = (θ, θ̇)` (its `ddw` and `iw` are zero).
    pub y: Jet,
    /// The tracking error `e = r1 − y1` with its integral `∫e` (its `ddw` is zero).
    pub e: Jet,
    /// `D1(r1)`, the model's inverse dynamics along the reference (N·m), computed once per
    /// scenario; laws that do not use it ignore it.
    pub d1_r: Vec2,
}

/// The paper's inner loop: `τ = C1(r1) − A1(y1)`. With `C1 = A1 N1 + B1 D1` and `A1`
/// linear, this is `D1(r1) + A1(r1 − y1)`, evaluated so.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrcfArm {
    /// `A1`.
    pub a1: A1,
}

impl Operator for RrcfArm {
    type Input = ArmSignals;
    type Output = Vec2;
    #[inline]
    fn apply(&self, s: &ArmSignals) -> Vec2 {
        s.d1_r + self.a1.apply(&s.e)
    }
}

/// The same inner-loop law written in a factorization's own operators:
/// `τ = u − A_in(y1)` with `u = C′(r1) − A′(y1)`, `C′ = T′ = A′ N′ + B′ D′`.
///
/// `A_in` and `A′` are linear, so their integral parts only need `∫(r1 − y1) = ∫e`: the
/// reference is given `∫e` as its integral and the output `0` (the common part cancels).
/// A test proves it equal to [`RrcfArm`] to round-off for every factorization.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FactoredArm {
    /// The factorization.
    pub f: ArmFactorization,
}

impl Operator for FactoredArm {
    type Input = ArmSignals;
    type Output = Vec2;
    fn apply(&self, s: &ArmSignals) -> Vec2 {
        let r = Jet { iw: s.e.iw, ..s.r };
        let y = Jet {
            iw: Vec2::zeros(),
            ..s.y
        };
        let u = self.f.t_prime().apply(&r) - self.f.a_outer().apply(&y);
        u - self.f.inner.apply(&y)
    }
}

/// One finger's controller in closed loop with its true plant, a [`CausalOperator`] stepped
/// once per sample: fed `(r, u_d)`, the reference (N) and the pressure disturbance (kPa) at
/// `t_k`, it returns the force and pressure at `t_k`, or why the loop has no unique solution
/// there. Every such causal operator is a finger law (blanket implementation).
pub trait FingerLaw:
    CausalOperator<Input = (f64, f64), Output = Result<LoopPoint, FingerFailure>>
{
}

impl<T> FingerLaw for T where
    T: CausalOperator<Input = (f64, f64), Output = Result<LoopPoint, FingerFailure>>
{
}

impl CausalOperator for FingerChannel {
    /// `(r, u_d)`: force reference (N) and pressure disturbance (kPa).
    type Input = (f64, f64);
    /// The loop's solution at the sample.
    type Output = Result<LoopPoint, FingerFailure>;
    /// The observer's estimate `d̂_k` (kPa).
    type State = f64;
    #[inline]
    fn step(&mut self, &(r, ud): &(f64, f64)) -> Result<LoopPoint, FingerFailure> {
        FingerChannel::step(self, r, ud)
    }
    fn state(&self) -> f64 {
        FingerChannel::state(self)
    }
    fn reset(&mut self) {
        FingerChannel::reset(self)
    }
}
