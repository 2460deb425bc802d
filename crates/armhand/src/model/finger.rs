//! The force model of one soft finger (a miniature pneumatic curling actuator, paper eq. 5).
//!
//! `y = a_b v`: the force `y` (N) is linear in the pressure `v` (kPa) on each branch, with
//! the positive-branch gain `a_1 > 0` for `v ≥ 0` and the negative-branch gain `a_2 < 0`
//! for `v < 0`. Both branches give a non-negative force, so the map is not injective
//! (findings.md §1).

use crate::operators::Operator;
use serde::{Deserialize, Serialize};

/// A branch of the piecewise-linear force model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Branch {
    /// Pressure `v ≥ 0`, gain `a_1`.
    Positive,
    /// Pressure `v < 0`, gain `a_2`.
    Negative,
}

impl Branch {
    /// The branch a pressure (or quasi-state) `v` lies on.
    #[inline]
    pub fn of(v: f64) -> Branch {
        if v >= 0.0 {
            Branch::Positive
        } else {
            Branch::Negative
        }
    }
    /// Whether `v` lies on this branch.
    #[inline]
    pub fn contains(self, v: f64) -> bool {
        Branch::of(v) == self
    }
    /// The other branch.
    pub fn other(self) -> Branch {
        match self {
            Branch::Positive => Branch::Negative,
            Branch::Negative => Branch::Positive,
        }
    }
    /// `"positive"` or `"negative"`.
    pub fn name(self) -> &'static str {
        match self {
            Branch::Positive => "positive",
            Branch::Negative => "negative",
        }
    }
}

/// The two gains of eq. (5), N/kPa.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FingerGains {
    /// Positive-branch gain `a_1` (N/kPa), `> 0`.
    pub positive: f64,
    /// Negative-branch gain `a_2` (N/kPa), `< 0`.
    pub negative: f64,
}

impl FingerGains {
    /// The gain on branch `b`.
    #[inline]
    pub fn on(&self, b: Branch) -> f64 {
        match b {
            Branch::Positive => self.positive,
            Branch::Negative => self.negative,
        }
    }
    /// The gains `a + Δ`.
    pub fn perturbed(&self, delta: &FingerGains) -> FingerGains {
        FingerGains {
            positive: self.positive + delta.positive,
            negative: self.negative + delta.negative,
        }
    }
}

/// The force map `P2(v) = a_b(v) v` of eq. (5) (or `N2` of eq. 7 on model gains).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceModel {
    /// The gains.
    pub gains: FingerGains,
}

impl Operator for ForceModel {
    type Input = f64;
    type Output = f64;
    #[inline]
    fn apply(&self, v: &f64) -> f64 {
        self.gains.on(Branch::of(*v)) * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn force_is_non_negative_on_both_branches() {
        let p = ForceModel {
            gains: FingerGains {
                positive: 0.057468,
                negative: -0.034316,
            },
        };
        assert!(p.apply(&10.0) > 0.0 && p.apply(&-10.0) > 0.0);
        assert_eq!(p.apply(&0.0), 0.0);
        // Not injective: two pressures, one force.
        let v_neg = -p.apply(&1.0) / 0.034316;
        assert!((p.apply(&v_neg) - p.apply(&1.0)).abs() < 1e-15);
    }
}
