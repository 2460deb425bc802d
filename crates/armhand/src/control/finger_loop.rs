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
//!
//! # A hysteretic true finger
//!
//! With hysteresis ([`crate::model::hysteresis`]) the true finger is `y = ã_b(v) v + H[v]`,
//! `H = Σ w_i F_{r_i}` a Prandtl–Ishlinskii operator of the actuator pressure `v`. At a
//! sample, given the plays' previous outputs `z_i`, `H` is a continuous piecewise-affine
//! function of the current `v` alone: constant on the band `[z_1 − r_1, z_1 + r_1]` where no
//! play moves, and on `[z_j + r_j, z_{j+1} + r_{j+1}]` the plays `1 … j` follow `v − r_i`
//! (below the band, `v + r_i`). The breakpoints are in threshold order (the memory is
//! 1-Lipschitz in the threshold, see [`crate::model::hysteresis`]), so no sorting is needed. On
//! each piece `H(v) = S v + h` and the loop is again one linear equation,
//! `y (1 + (ã + S) c β) = (ã + S)(c r − d̂ + u_d) + h`: the loop is solved exactly piece by
//! piece ([`FingerLoop::solve_hysteretic`]), keeping the solutions that lie on their own
//! pieces. When every piece's slope `1 + (ã + S) c β` has one strict sign, the residual
//! `v + c β y(v) − (c r − d̂ + u_d)` is strictly monotone and the unique root's piece is
//! found by walking from the band outward, the residual evaluated at the breakpoints (a
//! few pieces per sample, as the pressure moves little between samples); otherwise every
//! piece is tried and the solutions are counted, as for the branches. With zero weights
//! the arithmetic is the memoryless loop's, bit for bit.

use crate::model::finger::{Branch, FingerGains, ForceModel};
use crate::model::hysteresis::{PrandtlIshlinskii, Segment};
use crate::operators::{CausalOperator, Operator};
use crate::rcf::hand::{B2Inverse, BranchRule, A2};
use crate::rcf::observer::{DisturbanceObserver, R};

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

/// The solutions found so far, piece by piece.
#[derive(Debug, Default)]
struct Roots {
    count: usize,
    forces: [f64; 4],
    first: Option<LoopPoint>,
    /// The band's solution, while the pieces next to it are tried.
    central: Option<f64>,
}

impl Roots {
    fn push(&mut self, pt: LoopPoint) {
        if self.count < 4 {
            self.forces[self.count] = pt.force;
        }
        self.count += 1;
        self.first.get_or_insert(pt);
    }
    fn solutions(&self) -> LoopSolutions {
        match (self.count, self.first) {
            (1, Some(pt)) => LoopSolutions::Unique(pt),
            (0, _) => LoopSolutions::None,
            _ => LoopSolutions::Several {
                count: self.count,
                forces: self.forces,
            },
        }
    }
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

    /// Solves the loop as [`FingerLoop::solve`] does, with the true finger's hysteresis
    /// `H` (the plays' outputs at the previous sample in `h`; `h`'s linear weight is ignored,
    /// the true gains are the plant's): `y = ã_b(v) v + H[v]`. See the module documentation
    /// for how the loop stays exactly solvable.
    pub fn solve_hysteretic(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        h: &PrandtlIshlinskii,
    ) -> LoopSolutions {
        let sigma = self.walk_sign(h);
        self.solve_hysteretic_with(r, dhat, ud, h, sigma).0
    }

    /// The sign of the residual's slope on every piece of `h` on the declared branch when
    /// it is one strict sign (the walk applies), else `0`.
    fn walk_sign(&self, h: &PrandtlIshlinskii) -> f64 {
        let Some(b) = self.b2_inverse.rule.operating() else {
            return 0.0;
        };
        let c = self.b2_inverse.gain_on(b);
        let g = self.plant.gains.on(b);
        let slope = |s: f64| {
            let gcb = (g + s) * c * self.a2.beta;
            let den = 1.0 + gcb;
            if den.abs() <= 1e-12 * (1.0 + gcb.abs()) {
                0.0
            } else {
                den.signum()
            }
        };
        let sigma = slope(0.0);
        // The pieces' slopes S are the partial sums of the weights, on either side.
        let mut sum = 0.0;
        for &w in h.weights() {
            sum += w;
            if slope(sum) != sigma {
                return 0.0;
            }
        }
        sigma
    }

    /// [`FingerLoop::solve_hysteretic`] with the walk's sign given, and the piece of the
    /// unique solution when the walk found it.
    #[inline]
    fn solve_hysteretic_with(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        h: &PrandtlIshlinskii,
        sigma: f64,
    ) -> (LoopSolutions, Option<Segment>) {
        match self.b2_inverse.rule.operating() {
            Some(b) => {
                let c = self.b2_inverse.gain_on(b);
                let g = self.plant.gains.on(b);
                if sigma != 0.0 {
                    if let Some((pt, piece)) = self.walk(r, dhat, ud, c, g, h, sigma) {
                        return (LoopSolutions::Unique(pt), Some(piece));
                    }
                }
                let mut acc = Roots::default();
                if self.every_piece(r, dhat, ud, c, g, h, None, None, &mut acc) {
                    return (LoopSolutions::Continuum, None);
                }
                (acc.solutions(), None)
            }
            None => (self.solve_full_hysteretic(r, dhat, ud, h), None),
        }
    }

    /// Every consistent solution with the true plant's both branches and hysteresis (and
    /// both pieces of `B2⁻¹` under the `sgn(e)` rule): the hysteretic
    /// [`FingerLoop::solve_full`].
    pub fn solve_full_hysteretic(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        h: &PrandtlIshlinskii,
    ) -> LoopSolutions {
        let ctrl: &[Option<Branch>] = match self.b2_inverse.rule {
            BranchRule::SignOfError => &[Some(Branch::Positive), Some(Branch::Negative)],
            _ => &[None],
        };
        let mut acc = Roots::default();
        for &q in ctrl {
            let c = match q {
                Some(Branch::Positive) => self.b2_inverse.gain_for(1.0),
                Some(Branch::Negative) => self.b2_inverse.gain_for(-1.0),
                None => self.b2_inverse.gain_for(0.0),
            };
            for p in [Branch::Positive, Branch::Negative] {
                let g = self.plant.gains.on(p);
                if self.every_piece(r, dhat, ud, c, g, h, q, Some(p), &mut acc) {
                    return LoopSolutions::Continuum;
                }
            }
        }
        acc.solutions()
    }

    /// The loop on one affine piece `H(v) = S v + h` of the hysteresis, with controller
    /// gain `c` and true gain `g`: its solution, or `Err(consistent)` for a singular piece.
    /// With `S = 0` and `h = 0` this is [`FingerLoop::solve_branch`]'s arithmetic.
    #[inline]
    fn on_piece(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        c: f64,
        g: f64,
        s: &Segment,
    ) -> Result<LoopPoint, bool> {
        let beta = self.a2.beta;
        let gs = g + s.slope;
        let gcb = gs * c * beta;
        let den = 1.0 + gcb;
        let mut num = gs * (c * r - dhat + ud);
        if s.offset != 0.0 {
            num += s.offset;
        }
        if den.abs() <= 1e-12 * (1.0 + gcb.abs()) {
            let scale = gs.abs() * ((c * r).abs() + dhat.abs() + ud.abs()) + s.offset.abs();
            return Err(num.abs() <= 1e-12 * scale.max(f64::MIN_POSITIVE));
        }
        let y = num / den;
        let e = r - beta * y;
        let up = c * e - dhat;
        Ok(LoopPoint {
            force: y,
            error: e,
            pressure: up,
            actuator_pressure: up + ud,
        })
    }

    /// The strictly monotone case (`sigma`, the residual's slope sign, from
    /// [`FingerLoop::walk_sign`]): the unique root's piece found by walking outward from the
    /// band where no play moves, the residual `F(v) = v + c β y(v) − (c r − d̂ + u_d)`
    /// evaluated at the breakpoints; the solution and its piece.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn walk(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        c: f64,
        g: f64,
        h: &PrandtlIshlinskii,
        sigma: f64,
    ) -> Option<(LoopPoint, Segment)> {
        let cb = c * self.a2.beta;
        let k = c * r - dhat + ud;
        let f = |s: &Segment, v: f64| sigma * (v + cb * ((g + s.slope) * v + s.offset) - k);
        let central = h.central();
        let piece = if central.hi.is_finite() && f(&central, central.hi) < 0.0 {
            let mut pick = central;
            for s in h.ascending().skip(1) {
                pick = s;
                if !s.hi.is_finite() || f(&s, s.hi) >= 0.0 {
                    break;
                }
            }
            pick
        } else if central.lo.is_finite() && f(&central, central.lo) > 0.0 {
            let mut pick = central;
            for s in h.descending().skip(1) {
                pick = s;
                if !s.lo.is_finite() || f(&s, s.lo) <= 0.0 {
                    break;
                }
            }
            pick
        } else {
            central
        };
        let pt = self.on_piece(r, dhat, ud, c, g, &piece).ok()?;
        Some((pt, piece))
    }

    /// Tries every piece of the hysteresis (the band, then outward above it, then below),
    /// keeping the solutions on their own piece, on the plant branch `p` and the
    /// controller piece `q` when given. Returns `true` for a consistent singular piece (a
    /// continuum).
    #[allow(clippy::too_many_arguments)]
    fn every_piece(
        &self,
        r: f64,
        dhat: f64,
        ud: f64,
        c: f64,
        g: f64,
        h: &PrandtlIshlinskii,
        q: Option<Branch>,
        p: Option<Branch>,
        acc: &mut Roots,
    ) -> bool {
        for up in [true, false] {
            let pieces = if up { h.ascending() } else { h.descending() };
            // The band is tried once; a root on a breakpoint is found on both its pieces
            // and counted once.
            let mut prev: Option<f64> = acc.central;
            for (j, s) in pieces.enumerate() {
                if j == 0 && !up {
                    continue;
                }
                match self.on_piece(r, dhat, ud, c, g, &s) {
                    Err(true) if s.hi > s.lo => return true,
                    Err(_) => prev = None,
                    Ok(pt) => {
                        let v = pt.actuator_pressure;
                        let tol = 1e-12 * (1.0 + v.abs() + s.lo.abs().min(s.hi.abs()));
                        let on_piece = v >= s.lo - tol && v <= s.hi + tol;
                        let consistent = on_piece
                            && p.is_none_or(|b| b.contains(v))
                            && q.is_none_or(|b| b.contains(pt.error));
                        if !consistent {
                            prev = None;
                            continue;
                        }
                        if prev.is_none_or(|u| (u - v).abs() > tol) {
                            acc.push(pt);
                        }
                        prev = Some(v);
                        if j == 0 {
                            acc.central = Some(v);
                        }
                    }
                }
            }
        }
        acc.central = None;
        false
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

/// One finger in closed loop: the algebraic loop and the observer's memory (and, for a
/// hysteretic true finger, the plant's).
#[derive(Debug, Clone, PartialEq)]
pub struct FingerChannel {
    /// The loop.
    pub lp: FingerLoop,
    /// The observer (`S`, `R` and the delayed estimate).
    pub observer: DisturbanceObserver,
    /// The operating branch, if declared.
    pub operating: Option<Branch>,
    /// The true finger's hysteresis `H` (its linear weight unused: the true gains are
    /// `lp.plant`'s), if it has one: `y = ã_b(v) v + H[v]`. The controller's model stays
    /// eq. (5).
    hysteresis: Option<PrandtlIshlinskii>,
    /// [`FingerLoop::walk_sign`] of `hysteresis`, computed once.
    walk_sign: f64,
    /// The inverse compensator, if declared.
    compensator: Option<Compensator>,
}

/// The inverse compensator `C = Γ_m⁻¹ ∘ a_b` of one finger, realised by the model's
/// hysteresis `H_m` stepped with the compensator's output (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct Compensator {
    /// The model's hysteresis `H_m` (linear weight 0; `Γ_m = a_b I + H_m`): its plays are
    /// the compensator's memory.
    pub model: PrandtlIshlinskii,
    /// The residual's slope sign when one strict sign on every piece, else 0.
    sigma: f64,
    /// The slope of the residual outside every band (all plays dragged).
    outer: f64,
    /// The merged breakpoints (made once, `2 (n_m + n + 1)` long at most).
    points: Vec<f64>,
}

/// The range `[min, max]` of the partial sums `0, w_1, w_1 + w_2, …`.
fn partial_range(w: &[f64]) -> (f64, f64) {
    let (mut lo, mut hi, mut s) = (0.0f64, 0.0f64, 0.0);
    for &x in w {
        s += x;
        lo = lo.min(s);
        hi = hi.max(s);
    }
    (lo, hi)
}

/// Pushes an operator's breakpoints (finite ends of its pieces, shifted by `-shift`).
fn push_breakpoints(points: &mut Vec<f64>, h: &PrandtlIshlinskii, shift: f64) {
    if h.is_empty() {
        return;
    }
    for s in h.ascending() {
        if s.hi.is_finite() {
            points.push(s.hi - shift);
        }
    }
    for s in h.descending() {
        if s.lo.is_finite() {
            points.push(s.lo - shift);
        }
    }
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
            hysteresis: None,
            walk_sign: 0.0,
            compensator: None,
        }
    }

    /// The same finger with inverse compensation of the model's hysteresis `m` (`H_m`,
    /// linear weight 0): `v = C[u_p] + u_d`, `C = (a_b I + H_m)⁻¹ ∘ a_b` on the operating
    /// branch. Without a declared branch the compensator is not applied (the scenario
    /// refuses that combination).
    pub fn with_compensation(mut self, m: PrandtlIshlinskii) -> Self {
        let Some(b) = self.operating else {
            return self;
        };
        let a = self.lp.b2_inverse.model.on(b);
        let g = self.lp.plant.gains.on(b);
        let cb = self.lp.b2_inverse.gain_on(b) * self.lp.a2.beta;
        let (mlo, mhi) = partial_range(m.weights());
        let (hlo, hhi) = self
            .hysteresis
            .as_ref()
            .map_or((0.0, 0.0), |h| partial_range(h.weights()));
        let slope = |sm: f64, sh: f64| (a + sm) / a + cb * (g + sh);
        let corners = [
            slope(mlo, hlo),
            slope(mlo, hhi),
            slope(mhi, hlo),
            slope(mhi, hhi),
        ];
        let sigma = if corners.iter().all(|&x| x > 0.0) {
            1.0
        } else if corners.iter().all(|&x| x < 0.0) {
            -1.0
        } else {
            0.0
        };
        let msum: f64 = m.weights().iter().sum();
        let hsum: f64 = self
            .hysteresis
            .as_ref()
            .map_or(0.0, |h| h.weights().iter().sum());
        let n = 2 * (m.len() + self.hysteresis.as_ref().map_or(0, |h| h.len()) + 1);
        self.compensator = Some(Compensator {
            sigma,
            outer: slope(msum, hsum),
            points: Vec::with_capacity(n),
            model: m,
        });
        self
    }

    /// The inverse compensator, if the finger has one (its model's plays are its memory).
    pub fn compensator(&self) -> Option<&Compensator> {
        self.compensator.as_ref()
    }

    /// The compensated loop at one sample (see the module documentation): its solutions,
    /// and the compensator's output `x` of the unique one.
    fn solve_compensated(&mut self, r: f64, dhat: f64, ud: f64) -> (LoopSolutions, f64) {
        let Some(b) = self.operating else {
            return (LoopSolutions::None, f64::NAN);
        };
        let Some(comp) = self.compensator.as_mut() else {
            return (LoopSolutions::None, f64::NAN);
        };
        let lp = &self.lp;
        let beta = lp.a2.beta;
        let c = lp.b2_inverse.gain_on(b);
        let a = lp.b2_inverse.model.on(b);
        let g = lp.plant.gains.on(b);
        let h = self.hysteresis.as_ref();
        let m = &comp.model;
        let k = c * r - dhat;
        let force = |x: f64| {
            let v = x + ud;
            g * v + h.map_or(0.0, |h| h.trial(v))
        };
        let command = |x: f64| (a * x + m.trial(x)) / a;
        let resid = |x: f64| command(x) + c * beta * force(x) - k;
        let points = &mut comp.points;
        points.clear();
        push_breakpoints(points, m, 0.0);
        if let Some(h) = h {
            push_breakpoints(points, h, ud);
        }
        if points.is_empty() {
            points.push(0.0);
        }
        points.sort_unstable_by(f64::total_cmp);
        let point = |x: f64| {
            let y = force(x);
            let e = r - beta * y;
            let up = c * e - dhat;
            LoopPoint {
                force: y,
                error: e,
                pressure: up,
                actuator_pressure: x + ud,
            }
        };
        let n = points.len();
        let s = comp.outer;
        // The root on [x0, x1] of the affine piece with values f0, f1 there.
        let between = |x0: f64, x1: f64, f0: f64, f1: f64| {
            if f0 == f1 {
                x0
            } else {
                x0 + (x1 - x0) * (f0 / (f0 - f1))
            }
        };
        if comp.sigma != 0.0 {
            let sg = comp.sigma;
            let (first, last) = (points[0], points[n - 1]);
            let f_first = resid(first);
            if sg * f_first > 0.0 {
                let x = first - f_first / s;
                return (LoopSolutions::Unique(point(x)), x);
            }
            let f_last = resid(last);
            if sg * f_last < 0.0 {
                let x = last - f_last / s;
                return (LoopSolutions::Unique(point(x)), x);
            }
            // sg F(points[lo]) ≤ 0 ≤ sg F(points[hi]).
            let (mut lo, mut hi, mut flo, mut fhi) = (0, n - 1, f_first, f_last);
            while hi - lo > 1 {
                let mid = (lo + hi) / 2;
                let fm = resid(points[mid]);
                if sg * fm <= 0.0 {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                    fhi = fm;
                }
            }
            let x = if flo == 0.0 {
                points[lo]
            } else if fhi == 0.0 {
                points[hi]
            } else {
                between(points[lo], points[hi], flo, fhi)
            };
            return (LoopSolutions::Unique(point(x)), x);
        }
        // Not monotone: every piece, the roots counted.
        let mut acc = Roots::default();
        let mut xs = [f64::NAN; 4];
        let mut push = |x: f64, acc: &mut Roots| {
            if acc.count < 4 {
                xs[acc.count] = x;
            }
            acc.push(point(x));
        };
        let mut prev = resid(points[0]);
        if s != 0.0 {
            let x = points[0] - prev / s;
            if x < points[0] {
                push(x, &mut acc);
            }
        } else if prev == 0.0 {
            return (LoopSolutions::Continuum, f64::NAN);
        }
        if prev == 0.0 {
            push(points[0], &mut acc);
        }
        for j in 1..n {
            let f = resid(points[j]);
            if f == 0.0 {
                if prev == 0.0 && points[j] > points[j - 1] {
                    return (LoopSolutions::Continuum, f64::NAN);
                }
                if prev != 0.0 || points[j] > points[j - 1] {
                    push(points[j], &mut acc);
                }
            } else if prev != 0.0 && (f > 0.0) != (prev > 0.0) {
                push(between(points[j - 1], points[j], prev, f), &mut acc);
            }
            prev = f;
        }
        if s != 0.0 {
            let x = points[n - 1] - prev / s;
            if x > points[n - 1] {
                push(x, &mut acc);
            }
        } else if prev == 0.0 {
            return (LoopSolutions::Continuum, f64::NAN);
        }
        (acc.solutions(), xs[0])
    }

    /// The same finger with a hysteretic true plant `y = ã_b(v) v + H[v]` (`h`'s linear
    /// weight is not used).
    pub fn with_hysteresis(mut self, h: PrandtlIshlinskii) -> Self {
        self.walk_sign = self.lp.walk_sign(&h);
        self.hysteresis = Some(h);
        self
    }

    /// The true finger's hysteresis `H`, if it has one (its plays' outputs are the plant's
    /// memory).
    pub fn hysteresis(&self) -> Option<&PrandtlIshlinskii> {
        self.hysteresis.as_ref()
    }

    /// Advances one sample: solves the loop with the current estimate, then updates it.
    #[inline]
    pub fn step(&mut self, r: f64, ud: f64) -> Result<LoopPoint, FingerFailure> {
        let dhat = self.observer.estimate();
        if self.compensator.is_some() {
            return self.step_compensated(r, dhat, ud);
        }
        let (solutions, piece) = match &self.hysteresis {
            None => (self.lp.solve(r, dhat, ud), None),
            Some(h) => self
                .lp
                .solve_hysteretic_with(r, dhat, ud, h, self.walk_sign),
        };
        let pt = match solutions {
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
        if let Some(h) = &mut self.hysteresis {
            // The walk's piece says which plays move; otherwise all are stepped.
            match piece {
                Some(s) => h.advance_on(pt.actuator_pressure, &s),
                None => {
                    h.advance(pt.actuator_pressure);
                }
            }
        }
        Ok(pt)
    }

    /// [`FingerChannel::step`] with the compensator: the loop solved in the compensator's
    /// output, then the observer, the compensator's and the plant's plays advanced.
    fn step_compensated(&mut self, r: f64, dhat: f64, ud: f64) -> Result<LoopPoint, FingerFailure> {
        let (solutions, x) = self.solve_compensated(r, dhat, ud);
        let pt = match solutions {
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
        if let Some(c) = &mut self.compensator {
            c.model.advance(x);
        }
        if let Some(h) = &mut self.hysteresis {
            h.advance(pt.actuator_pressure);
        }
        Ok(pt)
    }

    /// Returns the observer to `d̂ = 0` (and a hysteretic plant and a compensator to their
    /// initial states).
    pub fn reset(&mut self) {
        self.observer.reset();
        if let Some(h) = &mut self.hysteresis {
            h.reset();
        }
        if let Some(c) = &mut self.compensator {
            c.model.reset();
        }
    }

    /// The observer's current estimate `d̂_k` (kPa): all the controller remembers (a
    /// hysteretic true plant's memory is [`PrandtlIshlinskii::plays`] of `hysteresis`).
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

    /// Sixteen plays on thresholds 0.5 … 8 kPa with weights of about a fifth of the gain.
    fn plays(scale: f64) -> PrandtlIshlinskii {
        let r: Vec<f64> = (1..=16).map(|i| 0.5 * i as f64).collect();
        let w: Vec<f64> = (1..=16)
            .map(|i| scale * 0.001 * (1.0 + (i % 3) as f64))
            .collect();
        PrandtlIshlinskii::new(0.0, &r, &w, None).unwrap()
    }

    /// A reference and a disturbance that move the pressure up and down across many plays.
    fn drive(k: usize) -> (f64, f64) {
        let t = k as f64 * 0.01;
        (
            0.05 + 0.35 * (0.5 - 0.5 * (0.9 * t).cos()),
            0.02 + 0.5 * (3.1 * t).sin(),
        )
    }

    #[test]
    fn zero_weights_are_the_memoryless_finger_bit_for_bit() {
        for rule in [BranchRule::Positive, BranchRule::Negative] {
            // (On the negative branch the paper's Δ = 0.02 makes this drive's observer loop
            // diverge; a smaller Δ keeps it finite.)
            let plain = match rule {
                BranchRule::Negative => {
                    let model = finger(rule).lp.b2_inverse.model;
                    let truth = model.perturbed(&FingerGains {
                        positive: 0.0,
                        negative: 0.005,
                    });
                    FingerChannel::new(model, truth, 2.5, rule)
                }
                _ => finger(rule),
            };
            let mut a = plain.clone();
            let mut b = plain.clone().with_hysteresis(plays(0.0));
            let mut solved = 0;
            for k in 0..2000 {
                let (r, ud) = drive(k);
                let (pa, pb) = (a.step(r, ud), b.step(r, ud));
                match (pa, pb) {
                    (Ok(pa), Ok(pb)) => {
                        solved += 1;
                        for (x, y) in [
                            (pa.force, pb.force),
                            (pa.error, pb.error),
                            (pa.pressure, pb.pressure),
                            (pa.actuator_pressure, pb.actuator_pressure),
                        ] {
                            assert_eq!(x.to_bits(), y.to_bits(), "k = {k}");
                        }
                    }
                    (x, y) => assert_eq!(x, y, "{rule:?}, k = {k}"),
                }
                assert!(a.state().is_finite(), "{rule:?}, k = {k}");
                assert_eq!(a.state().to_bits(), b.state().to_bits());
            }
            assert!(solved > 1000, "{rule:?}: {solved}");
        }
    }

    #[test]
    fn the_hysteretic_loop_is_solved_exactly_and_the_walk_agrees_with_every_piece() {
        let mut ch = finger(BranchRule::Positive).with_hysteresis(plays(1.0));
        assert_eq!(ch.walk_sign, -1.0);
        // Every play stepped at every sample, beside the channel's moves of the dragged ones.
        let mut every = plays(1.0);
        let mut widths = 0.0f64;
        for k in 0..3000 {
            let (r, ud) = drive(k);
            let h = ch.hysteresis().unwrap().clone();
            let dhat = ch.state();
            // Every piece tried gives the walk's one solution.
            let mut acc = Roots::default();
            let (c, g) = (
                ch.lp.b2_inverse.gain_on(Branch::Positive),
                ch.lp.plant.gains.positive,
            );
            assert!(!ch
                .lp
                .every_piece(r, dhat, ud, c, g, &h, None, None, &mut acc));
            let LoopSolutions::Unique(all) = acc.solutions() else {
                panic!("k = {k}: {:?}", acc.solutions());
            };
            let pt = ch.step(r, ud).unwrap();
            assert!((pt.force - all.force).abs() < 1e-12 * (1.0 + pt.force.abs()));
            // The loop's equations hold with the plant's hysteretic output.
            let v = pt.actuator_pressure;
            let y = g * v + h.trial(v);
            assert!((pt.force - y).abs() < 1e-12, "k = {k}: {} vs {y}", pt.force);
            assert!((pt.error - (r - 2.5 * pt.force)).abs() < 1e-15);
            widths = widths.max((y - g * v).abs());
            every.advance(v);
            let own = ch.hysteresis().unwrap();
            for (a, b) in every.plays().iter().zip(own.plays()) {
                assert!((a - b).abs() < 1e-12, "k = {k}");
            }
            assert!((every.held() - own.held()).abs() < 1e-12, "k = {k}");
        }
        // The hysteresis did something.
        assert!(widths > 0.01, "{widths}");
    }

    /// The paper's thumb with `Δ = 0`: the true finger is the model's.
    fn exact_finger() -> FingerChannel {
        let model = FingerGains {
            positive: 0.057468,
            negative: -0.034316,
        };
        FingerChannel::new(model, model, 2.5, BranchRule::Positive)
    }

    #[test]
    fn exact_compensation_gives_the_memoryless_loop_and_is_the_closed_form_inverse() {
        let plain = exact_finger();
        let mut comp = exact_finger()
            .with_hysteresis(plays(1.0))
            .with_compensation(plays(1.0));
        assert_ne!(comp.compensator().unwrap().sigma, 0.0);
        let mut bare = plain.clone().with_hysteresis(plays(1.0));
        let mut memoryless = plain.clone();
        // The compensator is the closed-form PI inverse of Γ_m = a I + H_m, stepped on a u_p.
        let a = 0.057468;
        let gamma =
            PrandtlIshlinskii::new(a, plays(1.0).thresholds(), plays(1.0).weights(), None).unwrap();
        let mut inverse = gamma.inverse().unwrap();
        let (mut worst, mut worst_inv, mut effect) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..3000 {
            let (r, _) = drive(k);
            let pm = memoryless.step(r, 0.0).unwrap();
            let pc = comp.step(r, 0.0).unwrap();
            let pb = bare.step(r, 0.0).unwrap();
            worst = worst.max((pm.force - pc.force).abs());
            effect = effect.max((pm.force - pb.force).abs());
            let x = inverse.step(&(a * pc.pressure));
            worst_inv = worst_inv.max((x - pc.actuator_pressure).abs());
        }
        // Eq. (5) again, to round-off; without the compensator the hysteresis shows.
        assert!(worst < 1e-13, "compensated − memoryless force: {worst:e} N");
        assert!(effect > 1e-3, "{effect}");
        assert!(
            worst_inv < 1e-10,
            "closed-form inverse − compensator: {worst_inv:e} kPa"
        );
        // A reset returns the compensator to its initial state.
        comp.reset();
        assert_eq!(
            comp.compensator().unwrap().model.plays(),
            plays(1.0).plays()
        );
    }

    #[test]
    fn the_compensated_bisection_agrees_with_every_piece() {
        // Mismatched model (width 0.5 of the truth) and the disturbance on: the bisection's
        // root is the one root every piece finds.
        let base = finger(BranchRule::Positive)
            .with_hysteresis(plays(1.0))
            .with_compensation(plays(0.5));
        let mut fast = base.clone();
        let mut every = base.clone();
        every.compensator.as_mut().unwrap().sigma = 0.0;
        for k in 0..3000 {
            let (r, ud) = drive(k);
            let (pf, pe) = (fast.step(r, ud).unwrap(), every.step(r, ud).unwrap());
            assert!((pf.force - pe.force).abs() < 1e-12, "k = {k}");
            // The loop's equations hold: y = ã v + H[v], e = r − β y, Γ_m(x) = a u_p.
            assert!((pf.error - (r - 2.5 * pf.force)).abs() < 1e-15);
        }
        // The same at the compensated finger's loop equation, sample by sample.
        let mut ch = base.clone();
        for k in 0..500 {
            let (r, ud) = drive(k);
            let comp = ch.compensator().unwrap().model.clone();
            let h = ch.hysteresis().unwrap().clone();
            let pt = ch.step(r, ud).unwrap();
            let x = pt.actuator_pressure - ud;
            let a = 0.057468;
            assert!(
                ((a * x + comp.trial(x)) / a - pt.pressure).abs() < 1e-12,
                "k = {k}"
            );
            let y = 0.077468 * pt.actuator_pressure + h.trial(pt.actuator_pressure);
            assert!((y - pt.force).abs() < 1e-12, "k = {k}");
        }
    }

    #[test]
    fn a_non_monotone_hysteretic_loop_is_counted_not_guessed() {
        // Weights that turn the loop's slope 1 + (ã + S) c β over on the outer pieces:
        // c β = β / ((1 − β) a) ≈ −29 N⁻¹ kPa makes it 1 − 29 ã < 0 on the band, and a
        // negative S past −0.4 a turns it positive outside.
        let model = FingerGains {
            positive: 0.057468,
            negative: -0.034316,
        };
        let ch = FingerChannel::new(model, model, 2.5, BranchRule::Positive);
        let w = [0.0, -0.05];
        let h = PrandtlIshlinskii::new(0.0, &[0.1, 0.2], &w, None).unwrap();
        // The walk refuses it; every piece is tried.
        let c = ch.lp.b2_inverse.gain_on(Branch::Positive);
        let g = model.positive;
        assert_eq!(ch.lp.walk_sign(&h), 0.0);
        // The count is the residual's sign changes on a fine grid, over a family of
        // references (between none and several solutions).
        let cb = c * 2.5;
        let mut seen = [false; 3];
        for i in 0..40 {
            let r = -0.2 + 0.02 * i as f64;
            let k = c * r;
            let grid = (0..=400_000).map(|j| -20.0 + 1e-4 * j as f64);
            let f = |v: f64| v + cb * (g * v + h.trial(v)) - k;
            let mut changes = 0;
            let mut last = f(-20.0);
            for v in grid.skip(1) {
                let x = f(v);
                if (x > 0.0) != (last > 0.0) {
                    changes += 1;
                }
                last = x;
            }
            let count = match ch.lp.solve_hysteretic(r, 0.0, 0.0, &h) {
                LoopSolutions::Unique(_) => 1,
                LoopSolutions::None => 0,
                LoopSolutions::Several { count, .. } => count,
                LoopSolutions::Continuum => panic!("r = {r}: a continuum"),
            };
            assert_eq!(count, changes, "r = {r}");
            seen[count.min(2)] = true;
        }
        assert!(seen[1] && seen[2], "{seen:?}");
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
