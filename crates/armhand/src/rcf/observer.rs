//! The operator observers `S` and `R` of the robust perfect tracking scheme (paper
//! Fig. 4(b), Lemma 3.1, eqs. 16, 18, 19), realised with one sample of delay.
//!
//! `S = N2` is the model force map; `R` is the model's inverse on the operating branch, so
//! `R P2 = I` there. The observer forms the input-equivalent estimate of the uncertainty and
//! the disturbance from the previous sample,
//! `d̂_k = R(y_{k−1}) − u_{p,k−1}` with `d̂_0 = 0`; on the branch this equals
//! `R(y_{k−1} − S(u_{p,k−1}))`, the model-output mismatch seen through `R`.

use crate::model::finger::{Branch, FingerGains};
use crate::operators::{CausalOperator, Operator};

/// `R`: the model's inverse on a branch, `R(y) = y / a_b` (kPa per N).
///
/// With no declared branch, `R` picks the gain by the sign of its argument, as eq. (19)
/// is printed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct R {
    /// The model gains.
    pub model: FingerGains,
    /// The branch whose gain is inverted; `None` for eq. (19)'s `sgn` rule.
    pub branch: Option<Branch>,
}

impl Operator for R {
    type Input = f64;
    type Output = f64;
    #[inline]
    fn apply(&self, y: &f64) -> f64 {
        let b = self.branch.unwrap_or_else(|| Branch::of(*y));
        y / self.model.on(b)
    }
}

/// `S = N2`, the model force map (eq. 18).
pub type S = crate::rcf::hand::N2;

/// The delayed observer: fed `(y_k, u_{p,k})`, it returns `d̂_{k+1}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceObserver {
    /// `R`.
    pub r: R,
    estimate: f64,
}

impl DisturbanceObserver {
    /// A new observer with `d̂_0 = 0`.
    pub fn new(r: R) -> Self {
        DisturbanceObserver { r, estimate: 0.0 }
    }
    /// `d̂_k`, the estimate for the current sample (kPa).
    #[inline]
    pub fn estimate(&self) -> f64 {
        self.estimate
    }
}

impl CausalOperator for DisturbanceObserver {
    /// `(y_k, u_{p,k})`: force (N) and commanded pressure (kPa) at sample `k`.
    type Input = (f64, f64);
    /// `d̂_{k+1}` (kPa).
    type Output = f64;
    /// The current `d̂_k`.
    type State = f64;
    #[inline]
    fn step(&mut self, &(y, up): &(f64, f64)) -> f64 {
        self.estimate = self.r.apply(&y) - up;
        self.estimate
    }
    fn state(&self) -> f64 {
        self.estimate
    }
    fn reset(&mut self) {
        self.estimate = 0.0;
    }
}
