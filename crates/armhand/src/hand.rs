//! The micro-hand's outer loop for one finger, solved exactly at every sample.
//!
//! At sample `k` with reference `r`, observer estimate `d̂` and pressure disturbance `u_d`,
//!
//! ```text
//! e = r − A2(y),   u = B2⁻¹(e),   u_p = u − d̂,   y = P̃2(u_p + u_d)
//! ```
//!
//! is an algebraic loop in `y` (no dynamics between pressure and force). Every operator in
//! it is linear on each branch of its argument, so the loop is solved exactly by
//! enumerating the branch combinations, solving the linear equation on each, and keeping
//! the solutions that lie on their own branches. No solution, several, a degenerate
//! (singular) piece, or a pressure off the operating branch is reported, never guessed.

use crate::finger::{Branch, FingerGains, ForceModel};
use crate::observer::{DisturbanceObserver, R};
use crate::operator::{CausalOperator, Operator};
use crate::rcf::hand::{B2Inverse, BranchRule, A2};

/// One solution of the loop at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopPoint {
    /// Force `y_k` (N).
    pub force: f64,
    /// Error `e_k = r − β y_k` (N).
    pub error: f64,
    /// Commanded pressure `u_{p,k}` (kPa), before the disturbance.
    pub pressure: f64,
    /// Pressure at the actuator `v_k = u_{p,k} + u_d` (kPa).
    pub actuator_pressure: f64,
}

/// The solutions of the loop at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopSolutions {
    /// Exactly one solution.
    Unique(LoopPoint),
    /// No solution.
    None,
    /// Several isolated solutions: their number and forces (at most four pieces exist).
    Several {
        /// number of solutions.
        count: usize,
        /// their forces, N (first `count` entries).
        forces: [f64; 4],
    },
    /// A piece on which the loop equation is singular and consistent: a continuum.
    Continuum,
}

/// The algebraic loop of one finger: controllers, true plant and branch rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerLoop {
    /// `A2`.
    pub a2: A2,
    /// `B2⁻¹`.
    pub b2_inverse: B2Inverse,
    /// The true plant `P̃2` (gains `a + Δ`).
    pub plant: ForceModel,
}

impl FingerLoop {
    /// Solves the loop as the branch rule defines it, for reference `r` (N), estimate
    /// `dhat` (kPa) and disturbance `ud` (kPa).
    ///
    /// With a declared operating branch `b` the loop is the linear equation of that branch
    /// (findings.md §1: on one branch the loop is linear and well posed); whether its
    /// solution keeps the actuator pressure on `b` is for the caller to check
    /// ([`FingerChannel::step`] reports an off-branch pressure). With eq. (12)'s
    /// `sgn(e)` rule every piece of `B2⁻¹` and of the plant is tried, and only solutions
    /// that lie on their own pieces count.
    #[inline]
    pub fn solve(&self, r: f64, dhat: f64, ud: f64) -> LoopSolutions {
        match self.b2_inverse.rule.operating() {
            Some(b) => self.solve_branch(r, dhat, ud, b),
            None => self.solve_full(r, dhat, ud),
        }
    }

    /// The declared-branch loop, written straight: one linear equation (the hot path). On
    /// `b`, `A2(y) = β y` and `B2⁻¹(e) = c e` with `c` = [`B2Inverse::gain_on`]; that this
    /// equals the composite operators is a property test (tests/operators.rs).
    #[inline]
    fn solve_branch(&self, r: f64, dhat: f64, ud: f64, b: Branch) -> LoopSolutions {
        let beta = self.a2.beta;
        let c = self.b2_inverse.gain_on(b);
        let g = self.plant.gains.on(b);
        let gcb = g * c * beta;
        let den = 1.0 + gcb;
        let num = g * (c * r - dhat + ud);
        if den.abs() <= 1e-12 * (1.0 + gcb.abs()) {
            let scale = g.abs() * ((c * r).abs() + dhat.abs() + ud.abs());
            return if num.abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE) {
                LoopSolutions::Continuum
            } else {
                LoopSolutions::None
            };
        }
        let y = num / den;
        let e = r - beta * y;
        let up = c * e - dhat;
        LoopSolutions::Unique(LoopPoint {
            force: y,
            error: e,
            pressure: up,
            actuator_pressure: up + ud,
        })
    }

    /// Every consistent solution of the loop with the true plant's *both* branches (and
    /// both pieces of `B2⁻¹` under the `sgn(e)` rule). With a declared branch this can find
    /// a second, negative-pressure solution besides the operating one: the full piecewise
    /// loop is not well posed, which is why the loop is declared on one branch.
    pub fn solve_full(&self, r: f64, dhat: f64, ud: f64) -> LoopSolutions {
        self.solve_pieces(r, dhat, ud, &[Branch::Positive, Branch::Negative], true)
    }

    fn solve_pieces(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        plant_pieces: &[Branch],
        consistent_plant: bool,
    ) -> LoopSolutions {
        let beta = self.a2.beta;
        let ctrl: &[Option<Branch>] = match self.b2_inverse.rule {
            BranchRule::SignOfError => &[Some(Branch::Positive), Some(Branch::Negative)],
            _ => &[None],
        };
        let mut forces = [0.0; 4];
        let mut first = None;
        let mut count = 0;
        for &q in ctrl {
            // The gain of B2⁻¹ on this piece of e.
            let c = match q {
                Some(Branch::Positive) => self.b2_inverse.gain_for(1.0),
                Some(Branch::Negative) => self.b2_inverse.gain_for(-1.0),
                None => self.b2_inverse.gain_for(0.0),
            };
            for &p in plant_pieces {
                let g = self.plant.gains.on(p);
                // y = g (c (r − β y) − d̂ + u_d)  ⇔  y (1 + g c β) = g (c r − d̂ + u_d)
                let gcb = g * c * beta;
                let den = 1.0 + gcb;
                let num = g * (c * r - dhat + ud);
                if den.abs() <= 1e-12 * (1.0 + gcb.abs()) {
                    let scale = g.abs() * ((c * r).abs() + dhat.abs() + ud.abs());
                    if num.abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE) {
                        return LoopSolutions::Continuum;
                    }
                    continue;
                }
                let y = num / den;
                let e = r - beta * y;
                let up = c * e - dhat;
                let v = up + ud;
                let on_ctrl_piece = q.is_none_or(|b| b.contains(e));
                if on_ctrl_piece && (!consistent_plant || p.contains(v)) {
                    if count < 4 {
                        forces[count] = y;
                    }
                    count += 1;
                    first.get_or_insert(LoopPoint {
                        force: y,
                        error: e,
                        pressure: up,
                        actuator_pressure: v,
                    });
                }
            }
        }
        match (count, first) {
            (1, Some(pt)) => LoopSolutions::Unique(pt),
            (0, _) => LoopSolutions::None,
            _ => LoopSolutions::Several { count, forces },
        }
    }
}

/// What went wrong in a finger's loop at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FingerFailure {
    /// The loop has no solution.
    NoSolution,
    /// The loop has several solutions (their number and forces, N).
    SeveralSolutions {
        /// number of solutions.
        count: usize,
        /// their forces, N.
        forces: [f64; 4],
    },
    /// The loop equation is singular with a continuum of solutions.
    Continuum,
    /// The unique solution puts the actuator pressure (kPa) off the operating branch.
    OffBranch {
        /// the actuator pressure `v`, kPa.
        pressure: f64,
        /// the operating branch.
        branch: Branch,
    },
}

/// One finger in closed loop: the algebraic loop and the observer's memory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FingerChannel {
    /// The loop.
    pub lp: FingerLoop,
    /// The observer (`S`, `R` and the delayed estimate).
    pub observer: DisturbanceObserver,
    /// The operating branch, if declared.
    pub operating: Option<Branch>,
}

impl FingerChannel {
    /// A finger with model gains `model`, true gains `truth`, design `beta` and `rule`.
    pub fn new(model: FingerGains, truth: FingerGains, beta: f64, rule: BranchRule) -> Self {
        let operating = rule.operating();
        FingerChannel {
            lp: FingerLoop {
                a2: A2 { beta },
                b2_inverse: B2Inverse { beta, model, rule },
                plant: ForceModel { gains: truth },
            },
            observer: DisturbanceObserver::new(R {
                model,
                branch: operating,
            }),
            operating,
        }
    }

    /// Advances one sample: solves the loop with the current estimate, then updates it.
    #[inline]
    pub fn step(&mut self, r: f64, ud: f64) -> Result<LoopPoint, FingerFailure> {
        let pt = match self.lp.solve(r, self.observer.estimate(), ud) {
            LoopSolutions::Unique(pt) => pt,
            LoopSolutions::None => return Err(FingerFailure::NoSolution),
            LoopSolutions::Several { count, forces } => {
                return Err(FingerFailure::SeveralSolutions { count, forces })
            }
            LoopSolutions::Continuum => return Err(FingerFailure::Continuum),
        };
        if let Some(b) = self.operating {
            if !b.contains(pt.actuator_pressure) {
                return Err(FingerFailure::OffBranch {
                    pressure: pt.actuator_pressure,
                    branch: b,
                });
            }
        }
        self.observer.step(&(pt.force, pt.pressure));
        Ok(pt)
    }

    /// Returns the observer to `d̂ = 0`.
    pub fn reset(&mut self) {
        self.observer.reset();
    }

    /// The observer's current estimate `d̂_k` (kPa): all the channel remembers.
    pub fn state(&self) -> f64 {
        self.observer.estimate()
    }

    /// The force model `S = N2` of this finger, on the model gains.
    pub fn s(&self) -> ForceModel {
        ForceModel {
            gains: self.lp.b2_inverse.model,
        }
    }

    /// Checks `R(S(u)) = u` for a pressure on the operating branch (Lemma 3.1's `R P = I`
    /// on the model).
    pub fn r_inverts_s(&self, u: f64) -> f64 {
        self.observer.r.apply(&self.s().apply(&u)) - u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn finger(rule: BranchRule) -> FingerChannel {
        let model = FingerGains {
            positive: 0.057468,
            negative: -0.034316,
        };
        let truth = model.perturbed(&FingerGains {
            positive: 0.02,
            negative: 0.02,
        });
        FingerChannel::new(model, truth, 2.5, rule)
    }

    #[test]
    fn first_sample_matches_the_closed_form() {
        let mut f = finger(BranchRule::Positive);
        let pt = f.step(0.05, 0.02).unwrap();
        // y (1 + β g) = g r + ã u_d with g = ã / ((1 − β) a)
        let (a, at, b) = (0.057468, 0.077468, 2.5);
        let g = at / ((1.0 - b) * a);
        let y = (g * 0.05 + at * 0.02) / (1.0 + b * g);
        assert!((pt.force - y).abs() < 1e-15);
    }

    #[test]
    fn a_singular_loop_has_no_solution_or_a_continuum() {
        // ã / a = (β − 1) / β makes 1 + β ã / ((1 − β) a) vanish.
        let model = FingerGains {
            positive: 0.057468,
            negative: -0.034316,
        };
        let truth = FingerGains {
            positive: 0.057468 * 1.5 / 2.5,
            ..model
        };
        let mut f = FingerChannel::new(model, truth, 2.5, BranchRule::Positive);
        assert_eq!(f.step(0.05, 0.02), Err(FingerFailure::NoSolution));
        assert_eq!(f.lp.solve(0.0, 0.0, 0.0), LoopSolutions::Continuum);
    }

    #[test]
    fn full_piecewise_loop_has_a_second_negative_pressure_solution() {
        let f = finger(BranchRule::Positive);
        assert!(matches!(
            f.lp.solve(0.05, 0.0, 0.02),
            LoopSolutions::Unique(_)
        ));
        match f.lp.solve_full(0.05, 0.0, 0.02) {
            LoopSolutions::Several { count: 2, .. } => {}
            other => panic!("expected two solutions, got {other:?}"),
        }
    }

    #[test]
    fn printed_sign_of_error_rule_is_ill_posed_on_the_model() {
        let model = FingerGains {
            positive: 0.057468,
            negative: -0.034316,
        };
        let lp = FingerChannel::new(model, model, 2.5, BranchRule::SignOfError).lp;
        match lp.solve(0.3, 0.0, 0.0) {
            LoopSolutions::Several { count, forces } => {
                assert_eq!(count, 2);
                let mut f = [forces[0] / 0.3, forces[1] / 0.3];
                f.sort_by(f64::total_cmp);
                assert!((f[1] - 1.0).abs() < 1e-12, "{f:?}");
                assert!((f[0] - 0.20).abs() < 0.01, "{f:?}");
            }
            other => panic!("expected two solutions, got {other:?}"),
        }
    }
}
