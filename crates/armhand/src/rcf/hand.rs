//! The outer loop's operators for one finger (paper eqs. 6-13 and 20).
//!
//! * `D2(w) = w` (eq. 6), `N2(w) = a_b(w) w` on the model gains (eq. 7);
//! * `A2(y) = β y` (eq. 11);
//! * `B2⁻¹(e) = e / ((1 − β) a_b)` on the declared operating branch `b` (the project's
//!   remedy, findings.md §1), or by `sgn(e)` as eq. (12) prints it ([`BranchRule`]);
//! * `T2 = A2 N2 + B2 D2`, equal to `a_b w` for `w` on branch `b` (eq. 13);
//! * `C2 = I` (eq. 20).

use crate::model::finger::{Branch, FingerGains, ForceModel};
use crate::operators::{Compose, Identity, Invertible, Operator, OperatorExt, Sum};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// How the hand loop chooses the branch of `B2⁻¹`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BranchRule {
    /// Operate on the positive-pressure branch only (default).
    Positive,
    /// Operate on the negative-pressure branch only.
    Negative,
    /// Pick the branch by `sgn(e)`, as eq. (12) is printed (ill-posed, findings.md §1).
    SignOfError,
}

impl BranchRule {
    /// The declared operating branch, if the rule declares one.
    pub fn operating(self) -> Option<Branch> {
        match self {
            BranchRule::Positive => Some(Branch::Positive),
            BranchRule::Negative => Some(Branch::Negative),
            BranchRule::SignOfError => None,
        }
    }
}

/// `N2`: the model force map of eq. (7).
pub type N2 = ForceModel;

/// `D2 = I` (eq. 6).
pub type D2 = Identity<f64>;

/// `C2 = I` (eq. 20).
pub type C2 = Identity<f64>;

/// `A2(y) = β y` (eq. 11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct A2 {
    /// The design parameter `β` (dimensionless).
    pub beta: f64,
}

impl Operator for A2 {
    type Input = f64;
    type Output = f64;
    #[inline]
    fn apply(&self, y: &f64) -> f64 {
        self.beta * y
    }
}

/// `B2⁻¹(e)`: the pressure command (kPa) for the error `e` (N), eq. (12).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct B2Inverse {
    /// `β`.
    pub beta: f64,
    /// The model gains `a_1, a_2` (N/kPa).
    pub model: FingerGains,
    /// Branch rule.
    pub rule: BranchRule,
}

impl B2Inverse {
    /// The gain `1 / ((1 − β) a_b)` (kPa/N) on the branch `b`: `B2⁻¹` is this gain times
    /// `e` wherever the rule puts `e` on `b`. The hand loop's hot path uses it directly.
    #[inline]
    pub fn gain_on(&self, b: Branch) -> f64 {
        1.0 / ((1.0 - self.beta) * self.model.on(b))
    }

    /// The gain `1 / ((1 − β) a)` (kPa/N) used for an error `e`.
    #[inline]
    pub fn gain_for(&self, e: f64) -> f64 {
        let b = match self.rule.operating() {
            Some(b) => b,
            None => Branch::of(e),
        };
        self.gain_on(b)
    }
}

impl Operator for B2Inverse {
    type Input = f64;
    type Output = f64;
    #[inline]
    fn apply(&self, e: &f64) -> f64 {
        self.gain_for(*e) * e
    }
}

/// `B2(u) = (1 − β) a_b u` on a declared branch `b`: the inverse of [`B2Inverse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct B2 {
    /// `β`.
    pub beta: f64,
    /// The model gain `a_b` on the operating branch (N/kPa).
    pub a_b: f64,
}

impl Operator for B2 {
    type Input = f64;
    type Output = f64;
    #[inline]
    fn apply(&self, u: &f64) -> f64 {
        (1.0 - self.beta) * self.a_b * u
    }
}

/// The Bezout operator `T2 = A2 N2 + B2 D2`.
pub type T2 = Sum<Compose<A2, N2>, Compose<B2, D2>>;

/// Why `T2⁻¹(v)` has no unique value.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum T2InverseError {
    /// No quasi-state maps to `v`.
    #[error("T2(w) = {v} has no solution")]
    NoSolution {
        /// the value to invert.
        v: f64,
    },
    /// Two quasi-states map to `v` (one per branch).
    #[error("T2(w) = {v} has two solutions, w = {w1} and w = {w2}")]
    TwoSolutions {
        /// the value to invert.
        v: f64,
        /// the solution on the positive branch.
        w1: f64,
        /// the solution on the negative branch.
        w2: f64,
    },
}

/// The preimages of `v` under `T2`, one candidate per branch of `w` (`T2` is linear on
/// each), kept when it lies on its branch: `(candidates, count)`.
fn t2_preimages(t2: &T2, v: f64) -> ([(f64, Branch); 2], usize) {
    let mut found = [(0.0, Branch::Positive); 2];
    let mut n = 0;
    for (b, unit) in [(Branch::Positive, 1.0), (Branch::Negative, -1.0)] {
        let slope = t2.apply(&unit) * unit;
        if slope == 0.0 {
            continue;
        }
        let w = v / slope;
        if b.contains(w) {
            found[n] = (w, b);
            n += 1;
        }
    }
    (found, n)
}

impl Invertible for T2 {
    type Error = T2InverseError;
    /// Decided exactly on the whole quasi-state space: `T2` is linear on each branch of `w`,
    /// so each branch has at most one candidate. With eq. (7)'s sign-dependent `N2` both
    /// branches usually have one, so `T2` is not injective (findings.md §1).
    fn apply_inverse(&self, v: &f64) -> Result<f64, T2InverseError> {
        match t2_preimages(self, *v) {
            (_, 0) => Err(T2InverseError::NoSolution { v: *v }),
            (f, 1) => Ok(f[0].0),
            (f, _) => Err(T2InverseError::TwoSolutions {
                v: *v,
                w1: f[0].0,
                w2: f[1].0,
            }),
        }
    }
}

/// `T2` restricted to the quasi-states on one branch, `W_b`: there `T2(w) = a_b w`,
/// invertible with the stable inverse `v / a_b` (unimodular on the branch, eq. 13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct T2OnBranch {
    /// `T2`.
    pub t2: T2,
    /// The branch `b`.
    pub branch: Branch,
}

impl Operator for T2OnBranch {
    type Input = f64;
    type Output = f64;
    fn apply(&self, w: &f64) -> f64 {
        self.t2.apply(w)
    }
}

impl Invertible for T2OnBranch {
    type Error = T2InverseError;
    fn apply_inverse(&self, v: &f64) -> Result<f64, T2InverseError> {
        let (f, n) = t2_preimages(&self.t2, *v);
        f[..n]
            .iter()
            .find(|(_, b)| *b == self.branch)
            .map(|(w, _)| *w)
            .ok_or(T2InverseError::NoSolution { v: *v })
    }
}

/// One finger's factorization and controllers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerRcf {
    /// The model gains.
    pub model: FingerGains,
    /// `β`.
    pub beta: f64,
    /// The operating branch `b`.
    pub branch: Branch,
}

impl FingerRcf {
    /// `N2`.
    pub fn n2(&self) -> N2 {
        ForceModel { gains: self.model }
    }
    /// `D2`.
    pub fn d2(&self) -> D2 {
        Identity::new()
    }
    /// `A2`.
    pub fn a2(&self) -> A2 {
        A2 { beta: self.beta }
    }
    /// `B2` on the operating branch.
    pub fn b2(&self) -> B2 {
        B2 {
            beta: self.beta,
            a_b: self.model.on(self.branch),
        }
    }
    /// `B2⁻¹` on the operating branch.
    pub fn b2_inverse(&self) -> B2Inverse {
        B2Inverse {
            beta: self.beta,
            model: self.model,
            rule: match self.branch {
                Branch::Positive => BranchRule::Positive,
                Branch::Negative => BranchRule::Negative,
            },
        }
    }
    /// `T2 = A2 N2 + B2 D2`, built from the operators.
    pub fn t2(&self) -> T2 {
        self.a2().after(self.n2()).plus(self.b2().after(self.d2()))
    }
    /// `T2` restricted to the operating branch.
    pub fn t2_on_branch(&self) -> T2OnBranch {
        T2OnBranch {
            t2: self.t2(),
            branch: self.branch,
        }
    }
    /// `C2 = I`.
    pub fn c2(&self) -> C2 {
        Identity::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rcf(branch: Branch) -> FingerRcf {
        FingerRcf {
            model: FingerGains {
                positive: 0.057468,
                negative: -0.034316,
            },
            beta: 2.5,
            branch,
        }
    }

    #[test]
    fn b2_inverts_b2_inverse() {
        let f = rcf(Branch::Positive);
        let u = f.b2_inverse().apply(&0.3);
        assert!((f.b2().apply(&u) - 0.3).abs() < 1e-15);
    }

    #[test]
    fn t2_is_a_b_w_on_the_branch_and_not_off_it() {
        let f = rcf(Branch::Positive);
        let t2 = f.t2();
        assert!((t2.apply(&2.0) - 0.057468 * 2.0).abs() < 1e-15);
        assert!((t2.apply(&-2.0) - 0.057468 * -2.0).abs() > 1e-3);
        // On all of W, T2 is not injective: a positive and a negative preimage.
        assert!(matches!(
            t2.apply_inverse(&t2.apply(&2.0)),
            Err(T2InverseError::TwoSolutions { .. })
        ));
        // On the operating branch it is: T2⁻¹(a_b w) = w.
        let tb = f.t2_on_branch();
        assert!((tb.apply_inverse(&tb.apply(&2.0)).unwrap() - 2.0).abs() < 1e-14);
    }
}
