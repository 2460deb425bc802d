//! Control laws as the simulation loop sees them.
//!
//! The loop does not know which controller it runs. The inner loop's law is an
//! [`Operator`] from [`ArmSignals`] (the reference, the measured output and the tracking
//! error at one instant) to the torque; each finger's law is a [`FingerLaw`], a
//! [`CausalOperator`] stepped once per sample. The paper's RRCF design is [`RrcfArm`] with
//! [`FingerChannel`]; classical baselines ([`crate::analysis::baseline`]) implement the same
//! two interfaces.

pub mod finger_loop;

use crate::control::finger_loop::{FingerChannel, FingerFailure, LoopPoint};
use crate::operators::signal::{Jet, Vec2};
use crate::operators::{CausalOperator, Operator};
use crate::rcf::arm::{ArmFactorization, A1};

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

impl ArmSignals {
    /// The signals at one instant from the reference `r` (its `iw` unused), the feedforward
    /// `d1_r = D1(r)`, the measured `(θ, θ̇)` and the integral `∫e` of the tracking error:
    /// what the simulator's arm ([`crate::simulation::ClosedArm`]) and the stepping controller
    /// ([`crate::simulation::controller::DigitalRrcf`]) hand their law.
    #[inline(always)]
    pub fn of(r: Jet, d1_r: Vec2, q: Vec2, dq: Vec2, integral: Vec2) -> ArmSignals {
        let y = Jet {
            w: q,
            dw: dq,
            ddw: Vec2::zeros(),
            iw: Vec2::zeros(),
        };
        let e = Jet {
            w: r.w - y.w,
            dw: r.dw - y.dw,
            ddw: Vec2::zeros(),
            iw: integral,
        };
        ArmSignals { r, y, e, d1_r }
    }
}

/// The zero-order hold of a digital arm law: at its sample times the law is evaluated and
/// its output held until the next. The one hold of `armhand run` with
/// `simulation.arm_period` ([`crate::simulation::Simulator`], at the output times `t_k = k h`)
/// and of the stepping controller ([`crate::simulation::controller::DigitalRrcf`], at the caller's
/// times).
///
/// A call at `t` is a sample time when it is the first, or at least a period after the
/// last sample, within `10⁻⁶` of the period: so that times computed as `k h` (rounded,
/// over up to [`crate::scenario::MAX_STEPS`] steps) are sample times exactly when `k` is a
/// multiple of `T / h` (this module's tests). Without a period, every call is a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZeroOrderHold {
    period: Option<f64>,
    /// The last sample: its time and the output held since.
    held: Option<(f64, Vec2)>,
}

impl ZeroOrderHold {
    /// The relative tolerance of a sample time.
    pub const TOLERANCE: f64 = 1e-6;

    /// A hold with sample period `period` (s), nothing held.
    pub const fn new(period: Option<f64>) -> Self {
        ZeroOrderHold { period, held: None }
    }

    /// The sample period (s).
    pub fn period(&self) -> Option<f64> {
        self.period
    }

    /// Whether a call at `t` is a sample time.
    pub fn is_due(&self, t: f64) -> bool {
        match (self.held, self.period) {
            (None, _) | (_, None) => true,
            (Some((ts, _)), Some(p)) => t - ts >= p * (1.0 - Self::TOLERANCE),
        }
    }

    /// The output at `t`: `law()`, sampled and held, when `t` is a sample time (then the
    /// flag is `true`), else the held output (`law` not called).
    #[inline]
    pub fn output(&mut self, t: f64, law: impl FnOnce() -> Vec2) -> (Vec2, bool) {
        match self.held {
            Some((_, u)) if !self.is_due(t) => (u, false),
            _ => {
                let u = law();
                self.held = Some((t, u));
                (u, true)
            }
        }
    }

    /// The output held since the last sample, if there was one.
    pub fn held(&self) -> Option<Vec2> {
        self.held.map(|(_, u)| u)
    }

    /// Nothing held: the next call is a sample.
    pub fn reset(&mut self) {
        self.held = None;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::MAX_STEPS;

    #[test]
    fn the_hold_samples_the_multiples_of_the_period_over_the_longest_run() {
        // The simulator calls the hold at t_k = k h for k up to MAX_STEPS; its samples must
        // be the k that are multiples of m = T / h, also with T off m h by the validation's
        // 1e-9 and after 10⁷ roundings of k h (where a tolerance of 1e-9 T fails for m = 1).
        for (h, m) in [(1e-3, 1usize), (1e-4, 1), (1e-3, 2), (2.5e-4, 3), (1e-5, 7)] {
            for skew in [1.0, 1.0 + 1e-9, 1.0 - 1e-9] {
                let mut hold = ZeroOrderHold::new(Some(m as f64 * h * skew));
                let mut calls = 0u64;
                for k in 0..=MAX_STEPS {
                    let (_, sampled) = hold.output(k as f64 * h, || {
                        calls += 1;
                        Vec2::new(k as f64, 0.0)
                    });
                    assert_eq!(
                        sampled,
                        k % m == 0,
                        "h = {h}, m = {m}, skew {skew}, k = {k}"
                    );
                }
                assert_eq!(calls, (MAX_STEPS / m) as u64 + 1);
                assert_eq!(
                    hold.held(),
                    Some(Vec2::new((MAX_STEPS / m * m) as f64, 0.0))
                );
            }
        }
        // Without a period every call is a sample; reset forgets the held output.
        let mut hold = ZeroOrderHold::new(None);
        assert!(hold.output(0.0, || Vec2::new(1.0, 2.0)).1);
        assert_eq!(
            hold.output(1e-12, || Vec2::new(3.0, 4.0)),
            (Vec2::new(3.0, 4.0), true)
        );
        let mut hold = ZeroOrderHold::new(Some(0.5));
        hold.output(0.0, || Vec2::new(1.0, 1.0));
        assert_eq!(
            hold.output(0.25, || unreachable!()),
            (Vec2::new(1.0, 1.0), false)
        );
        hold.reset();
        assert_eq!(hold.held(), None);
        assert!(hold.is_due(0.25));
    }
}
