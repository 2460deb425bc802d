//! The region, by the bound: that the reference, the disturbance and every true arm the
//! certificate was written for keep the model and the true arm inside the declared region —
//! proved from the inner loop's certificate, not only seen in simulation.
//!
//! Along the nominal input `v = C1(r1)` the model follows `w = r1` exactly. The true arm
//! under its inner loop, driven by `u = D1(r1) = M(r1) r̈1 + H(r1, ṙ1)` and the disturbance
//! `d`, is `M̃(θ) θ̈ + H̃(θ, θ̇) + A_in(e) = u + d`, `e = θ − r1`. It is integrated (RK4, the
//! scenario's step, the exact reference), and a smooth trajectory made of the result: a
//! quintic Hermite interpolant `ẑ` of `z = ∫e` through `(∫e, e, ė)` at every node, and
//! `θ̂ = r1 + ẑ′` — so the kinematic rows hold exactly and only the dynamic row has a
//! residual `ρ = M̃(θ̂) θ̂̈ + H̃(θ̂, θ̂̇) + A_in(ẑ′, ẑ″, ẑ) − u − d`. The family
//! `M̃(θ_s) θ̈_s + H̃ + A_in(e_s) = u + d + (1 − s) ρ` is `θ̂` at `s = 0` and the true arm at
//! `s = 1`; `∂x_s/∂s` solves the variational system certified for the inner loop
//! ([`super::cert::inner_loop_descriptor`]) with the torque `δf = ρ`, from zero, as long as `θ_s`
//! stays in the region, and its storage bounds it: `(cᵀ(x_1 − x̂))(t)² ≤ cᵀ W c · E(t)`,
//! `E(t) = ∫₀ᵗ e^{−2α(t−s)} |ρ(s)|² ds` with the storage's decay rate `α ≥ 0`
//! (`V̇ ≤ −2αV + γ²|δf|² − |δθ|²`: the start's transient is forgotten at rate `2α`;
//! [`super::cert::certify_inner_loop_decaying`]). Continuity closes the argument: if these bounds put
//! every `θ_s` strictly inside the region at every `t ≤ T`, no `θ_s` can leave it first.
//! The error of the integration is not assumed small: it is what `ρ` measures.
//!
//! The accelerations are bounded from the dynamics, in interval arithmetic, over the box the
//! bound allows around `θ̂`: `θ̈_s = M̃(θ_s)⁻¹ (u + d + (1 − s) ρ − A_in(e_s) − H̃(θ_s, θ̇_s))`.
//!
//! Between samples: every signal is evaluated at five points of each step (its ends and
//! quarters) and taken, on the step, in the hull of those values widened by a quarter of
//! their largest second difference (the chord's error is `Δ² |x″| / 8` with `Δ` the spacing;
//! this allows twice that). Interval operations are widened outward by two units of
//! round-off. The true arms are the certificate's vertices (the scenario's δ, or with
//! `--certify-box` each cell's vertices, [`super::cover`], or on a box of fewer dimensions
//! its physical corners).
//!
//! Between the vertices (several true arms `Z̃_v`, one storage for their hull): for
//! `Z̃ = Σ λ_v Z̃_v` the same argument runs around `θ̂ = Σ λ_v θ̂_v`, the same combination of
//! the vertices' smooth trajectories (each run with the finest step any of them needs). With
//! `G(Z̃, x) = M̃(θ2) θ̈ + H̃(θ̇, θ2)`, linear in `Z̃`, and `A_in`, `u`, `d` the same for every
//! arm, its residual is `ρ = G(Z̃, x̂) − Σ λ_v G(Z̃_v, x̂_v) + Σ λ_v ρ_v`; Taylor's theorem
//! around `(Z̃, x̂)` leaves only second-order terms (`Σ λ_v Δ_v = 0`): `ρ = Σ λ_v (ρ_v − R_v)`,
//! `R_v = ½ Δ_vᵀ ∇²G(ξ) Δ_v`, bounded whatever `λ` over the box of the vertices' `Z̃` and
//! states. It is a product of the parameters' spread and the trajectories' (`ΔZ̃ Δθ̈`, …): it
//! falls with the square of the hull's size. The acceleration is `θ̂̈` (in the vertices' hull)
//! plus `θ̈_s − θ̂̈ = −M̃(θ_s)⁻¹ (s ρ + ΔH̃ + ΔM̃ θ̂̈ + A_in(δ))`, `δ = x_s − x̂` within the
//! bound, `ΔH̃`, `ΔM̃` by the mean value over the box it allows, `‖M̃⁻¹‖` from the least
//! eigenvalue at the vertices and the ends of `cos θ2` (`M̃` affine in both, `λ_min`
//! concave). The check runs on every RK4 sub-step over the start's transient and on whole
//! scenario steps after it (`check_intervals`). Where a hull does not close in one piece
//! (on the paper's ±0.5 box the vertices' accelerations differ by about 1 rad/s² at `t = 0`: a
//! residual bound of 1.1 N·m), a simplex of arms is halved edgewise (Freudenthal, `2^d`
//! cells, each proved around its own vertices' runs; the storage is the hull's, valid in every
//! cell) up to [`MAX_HALVINGS`] times. Where it still does not close, the region between the
//! vertices is confirmed by simulation only (`check`'s region sweep of the δ box, [`extent`]).

use crate::model::arm::ArmParams;
use crate::numerics::stepper::{Rk4Stepper, Stepper};
use crate::operators::signal::{Jet, Vec2};
use crate::rcf::arm::A1;
use crate::scenario::path::JointReference;
use crate::scenario::{RegionSpec, SineSpec, Tables};
use nalgebra::{DMatrix, DVector, SVector};
use rayon::prelude::*;

/// A closed interval of reals. Written here (a dozen lines) rather than taken from an
/// interval crate: only `+ − × ÷` and a monotone `cos`/`sin` on `[0, π]` are needed, and the
/// maintained crate (`inari`) needs a target CPU feature set the default build does not have.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Iv {
    lo: f64,
    hi: f64,
}

/// Two units of round-off outward: a rounded-to-nearest `+ − × ÷` is within `ε/2` relative.
fn out(lo: f64, hi: f64) -> Iv {
    let u = 2.0 * f64::EPSILON;
    Iv {
        lo: lo - u * lo.abs() - f64::MIN_POSITIVE,
        hi: hi + u * hi.abs() + f64::MIN_POSITIVE,
    }
}

impl Iv {
    fn pt(x: f64) -> Iv {
        Iv { lo: x, hi: x }
    }
    /// The smallest interval holding every value (empty, `lo > hi`, for none).
    fn span(values: impl Iterator<Item = f64>) -> Iv {
        values.fold(
            Iv {
                lo: f64::INFINITY,
                hi: f64::NEG_INFINITY,
            },
            |a, v| Iv {
                lo: a.lo.min(v),
                hi: a.hi.max(v),
            },
        )
    }
    fn around(x: f64, r: f64) -> Iv {
        out(x - r, x + r)
    }
    fn add(self, o: Iv) -> Iv {
        out(self.lo + o.lo, self.hi + o.hi)
    }
    fn sub(self, o: Iv) -> Iv {
        out(self.lo - o.hi, self.hi - o.lo)
    }
    fn mul(self, o: Iv) -> Iv {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        out(
            p.iter().copied().fold(f64::INFINITY, f64::min),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }
    fn scale(self, k: f64) -> Iv {
        self.mul(Iv::pt(k))
    }
    /// `None` if `o` contains zero.
    fn div(self, o: Iv) -> Option<Iv> {
        (o.lo > 0.0 || o.hi < 0.0).then(|| self.mul(out(1.0 / o.hi, 1.0 / o.lo)))
    }
    fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
    fn sq_sup(self) -> f64 {
        let m = self.mag();
        m * m * (1.0 + 4.0 * f64::EPSILON)
    }
    /// `cos` on `[lo, hi] ⊂ [0, π]` (decreasing there).
    fn cos(self) -> Iv {
        out(self.hi.cos(), self.lo.cos()).clamp1()
    }
    /// `sin` on `[lo, hi] ⊂ [0, π]`.
    fn sin(self) -> Iv {
        let top =
            if self.lo <= std::f64::consts::FRAC_PI_2 && self.hi >= std::f64::consts::FRAC_PI_2 {
                1.0
            } else {
                self.lo.sin().max(self.hi.sin())
            };
        out(self.lo.sin().min(self.hi.sin()), top).clamp1()
    }
    fn clamp1(self) -> Iv {
        Iv {
            lo: self.lo.max(-1.0),
            hi: self.hi.min(1.0),
        }
    }
}

type Iv2 = [Iv; 2];

/// `M(θ2)⁻¹ (τ − H)` over boxes (Cramer's rule); `None` if the determinant's box holds 0.
fn forward_dynamics(z: &[Iv; 3], c: Iv, s: Iv, dq: &Iv2, tau: &Iv2) -> Option<Iv2> {
    let m11 = z[0].add(z[1].mul(c).scale(2.0));
    let m12 = z[2].add(z[1].mul(c));
    let z2s = z[1].mul(s);
    let h1 = z2s
        .mul(dq[1].mul(dq[1]).add(dq[0].mul(dq[1]).scale(2.0)))
        .scale(-1.0);
    let h2 = z2s.mul(dq[0].mul(dq[0]));
    let r = [tau[0].sub(h1), tau[1].sub(h2)];
    let det = m11.mul(z[2]).sub(m12.mul(m12));
    Some([
        z[2].mul(r[0]).sub(m12.mul(r[1])).div(det)?,
        m11.mul(r[1]).sub(m12.mul(r[0])).div(det)?,
    ])
}

/// What the bound proves about the region.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RegionProof {
    /// Whether the bound keeps every trajectory strictly inside the region.
    pub holds: bool,
    /// The range of `θ2` (model and true arm) the bound allows (rad).
    pub theta2: [f64; 2],
    /// The largest joint speed it allows (rad/s).
    pub omega: f64,
    /// The largest joint acceleration it allows (rad/s²).
    pub alpha: f64,
    /// The largest tracking error `|θ_i − r1_i|` it allows (rad).
    pub error: f64,
    /// The largest distance `|θ_i − θ̂_i|` of the true arm from the computed trajectory it
    /// allows (rad).
    pub deviation: f64,
    /// `sup |ρ|` over the horizon (N·m), the largest over the true arms.
    pub residual: f64,
    /// The smallest relative margin to the region's bounds (`1 − used / bound`; for `θ2`,
    /// the room left relative to the range's width).
    pub margin: f64,
    /// Why the bound does not prove the region, if it does not (the first reason, with `t`).
    pub why_not: Option<String>,
    /// With several true arms (the vertices of `--certify-box`): the same, for every true arm
    /// in their convex hull (module doc, "Between the vertices"); its verdict is part of
    /// [`RegionProof::holds`]. `None` for one true arm.
    pub between: Option<Box<RegionProof>>,
    /// The cells the proof is made of: 1 at a vertex or over a whole hull, more where the hull
    /// was halved ([`MAX_HALVINGS`]).
    pub cells: usize,
}

/// The five samples' hull widened by a quarter of their largest second difference.
fn enclose(v: &[f64; 5]) -> Iv {
    let d2 = (0..3)
        .map(|i| (v[i + 2] - 2.0 * v[i + 1] + v[i]).abs())
        .fold(0.0, f64::max);
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    out(lo - 0.25 * d2, hi + 0.25 * d2)
}

/// `(p, p′, p″, p‴)` at `τ ∈ [0, 1]` of the quintic through `(p, p′, p″)` at both ends
/// (derivatives per unit of `τ`), per unit of `t` for a step `h`.
fn quintic_hermite(a: [f64; 3], b: [f64; 3], h: f64, tau: f64) -> [f64; 4] {
    let (p0, v0, a0) = (a[0], a[1] * h, a[2] * h * h);
    let (p1, v1, a1) = (b[0], b[1] * h, b[2] * h * h);
    let dp = p1 - p0;
    let c3 = 10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1;
    let c4 = -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1;
    let c5 = 6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1;
    let c = [p0, v0, 0.5 * a0, c3, c4, c5];
    let t = tau;
    let p = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
    let d1 = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
    let d2 = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
    let d3 = 6.0 * c[3] + t * (24.0 * c[4] + t * 60.0 * c[5]);
    [p, d1 / h, d2 / (h * h), d3 / (h * h * h)]
}

/// `Kd′ / λ_min(M̃)` over the region's elbow range (1/s): the rate of the true inner loop's
/// fastest mode.
fn fastest_mode(truth: &ArmParams, inner: &A1, region: &RegionSpec) -> f64 {
    let lam_min = [region.theta2[0], region.theta2[1]]
        .iter()
        .map(|th| {
            nalgebra::SymmetricEigen::new(truth.mass_matrix_cos(th.cos()))
                .eigenvalues
                .min()
        })
        .fold(f64::INFINITY, f64::min)
        .max(1e-12);
    inner.kd.max() / lam_min
}

/// The nominal run's inputs at `t`: the reference `r1` and the feedforward `D1(r1)` (N·m),
/// `None` where they cannot be evaluated.
type Inputs<'a> = &'a dyn Fn(f64) -> Option<(Jet, Vec2)>;

/// The exact inputs: the reference function and the model's inverse dynamics along it.
fn exact_inputs<'a>(nm: &'a Nominal<'a>) -> impl Fn(f64) -> Option<(Jet, Vec2)> + 'a {
    move |t| {
        let r = nm.reference.at(t).ok()?;
        Some((r, nm.model.inverse_dynamics(&r.w, &r.dw, &r.ddw)))
    }
}

/// `(θ̇, θ̈, e)` of the true inner loop driven by the feedforward `u = D1(r1)` and the
/// disturbance, at `(t, y)`, `y = (θ, θ̇, ∫e)`.
fn inner_rhs(nm: &Nominal<'_>, truth: &ArmParams, t: f64, r: &Jet, u: &Vec2, y: &Y6) -> Y6 {
    let inner = nm.inner;
    let (q, dq, ie) = (
        Vec2::new(y[0], y[1]),
        Vec2::new(y[2], y[3]),
        Vec2::new(y[4], y[5]),
    );
    let (e, de) = (q - r.w, dq - r.dw);
    let ain =
        inner.kp.component_mul(&e) + inner.kd.component_mul(&de) + inner.ki.component_mul(&ie);
    let d = nm.disturbance_at(t);
    let ddq = truth.forward_dynamics(&q, &dq, &(u + Vec2::new(d, d) - ain));
    Y6::from_column_slice(&[dq[0], dq[1], ddq[0], ddq[1], e[0], e[1]])
}

/// Integrates [`inner_rhs`] from rest on the reference (RK4, `sub` steps per scenario step)
/// and shows `visit` every node `(t, y, r1, D1(r1))`; `Err((t, why))` where it stopped.
fn inner_loop_run(
    nm: &Nominal<'_>,
    truth: &ArmParams,
    sub: usize,
    inputs: Inputs<'_>,
    mut visit: impl FnMut(f64, &Y6, &Jet, &Vec2),
) -> Result<(), (f64, RunStop)> {
    let bad = std::cell::Cell::new(None::<f64>);
    let rhs = |t: f64, y: &Y6, dy: &mut Y6| match inputs(t) {
        Some((r, u)) => *dy = inner_rhs(nm, truth, t, &r, &u, y),
        None => {
            bad.set(Some(t));
            *dy = Y6::zeros();
        }
    };
    let h = nm.step / sub as f64;
    let n = (nm.horizon / nm.step).round() as usize * sub;
    let cannot = |t: f64| (t, RunStop::ReferenceUnavailable);
    let (r0, _) = inputs(0.0).ok_or_else(|| cannot(0.0))?;
    let mut y = Y6::from_column_slice(&[r0.w[0], r0.w[1], r0.dw[0], r0.dw[1], 0.0, 0.0]);
    let mut stepper = Rk4Stepper::new(h, 0.0, y);
    for k in 0..=n {
        let t = k as f64 * h;
        if !y.iter().all(|v| v.is_finite()) {
            return Err((t, RunStop::Diverged));
        }
        if let Some(tb) = bad.get() {
            return Err(cannot(tb));
        }
        let (r, u) = inputs(t).ok_or_else(|| cannot(t))?;
        visit(t, &y, &r, &u);
        if k < n {
            let t1 = (k + 1) as f64 * h;
            let Ok(y1) = stepper.advance_to(&rhs, t1, |_| t1);
            y = y1;
        }
    }
    Ok(())
}

/// The extent of the trajectories seen: `θ2` and `w2` range, largest joint speed and
/// acceleration of the model and of the true arm (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Envelope {
    /// `[min, max]` of `θ2` and `w2`.
    pub theta2: [f64; 2],
    /// `max |θ̇_i|, |ẇ_i|`.
    pub omega: f64,
    /// `max |θ̈_i|, |ẅ_i|`.
    pub alpha: f64,
}

impl Envelope {
    pub(crate) fn empty() -> Self {
        Envelope {
            theta2: [f64::INFINITY, f64::NEG_INFINITY],
            omega: 0.0,
            alpha: 0.0,
        }
    }
    /// Widened by one node: the elbow angles `θ2` (rad), the joint rates (rad/s) and
    /// accelerations (rad/s²) seen there, of the true arm and of the model.
    pub(crate) fn widen(&mut self, theta2: [f64; 2], omega: [f64; 4], alpha: [f64; 4]) {
        for v in theta2 {
            self.theta2[0] = self.theta2[0].min(v);
            self.theta2[1] = self.theta2[1].max(v);
        }
        self.omega = omega.iter().fold(self.omega, |a, v| a.max(v.abs()));
        self.alpha = alpha.iter().fold(self.alpha, |a, v| a.max(v.abs()));
    }
    pub(crate) fn merge(&mut self, o: &Envelope) {
        self.theta2[0] = self.theta2[0].min(o.theta2[0]);
        self.theta2[1] = self.theta2[1].max(o.theta2[1]);
        self.omega = self.omega.max(o.omega);
        self.alpha = self.alpha.max(o.alpha);
    }
    /// The smallest relative margin to the region's bounds (`1 − used / bound`; for `θ2`, the
    /// room left relative to the range's width), as [`RegionProof::margin`].
    pub fn margin(&self, r: &RegionSpec) -> f64 {
        let width = r.theta2[1] - r.theta2[0];
        (1.0 - self.omega / r.omega)
            .min(1.0 - self.alpha / r.alpha)
            .min((self.theta2[0] - r.theta2[0]) / width)
            .min((r.theta2[1] - self.theta2[1]) / width)
    }

    /// Whether it lies inside the declared region.
    pub fn inside(&self, r: &RegionSpec) -> bool {
        self.theta2[0] >= r.theta2[0]
            && self.theta2[1] <= r.theta2[1]
            && self.omega <= r.omega
            && self.alpha <= r.alpha
    }
}

/// The region confirmed over a sweep of the declared uncertainty set: seeded δ drawn
/// uniformly from the box's physical part, each true arm driven by the nominal input
/// `C1(r1)` and the disturbance (the trajectories the region proof speaks of).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RegionSweep {
    /// Physical samples run.
    pub samples: usize,
    /// Samples whose run diverged (counted outside the region).
    pub diverged: usize,
    /// Samples whose fastest mode the run's step cannot resolve (left out, not counted
    /// either way: [`ExtentError::Unresolved`]).
    pub unresolved: usize,
    /// The extent of every trajectory of the sweep (model and true arm).
    pub envelope: Envelope,
    /// Its smallest relative margin to the region ([`Envelope::margin`]); `-inf` if a run
    /// diverged.
    pub margin: f64,
    /// Whether every sample stayed strictly inside the region.
    pub holds: bool,
    /// Of the samples, those inside the certificate's hull (the certified true arms).
    pub in_hull: usize,
    /// Whether every sample inside the hull stayed strictly inside the region.
    pub holds_in_hull: bool,
}

/// Why a nominal run (a true arm's inner loop on the reference) stopped before its horizon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStop {
    /// A state became non-finite.
    Diverged,
    /// The reference (or its feedforward) cannot be evaluated at that time.
    ReferenceUnavailable,
}

impl core::fmt::Display for RunStop {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            RunStop::Diverged => "the nominal run diverged",
            RunStop::ReferenceUnavailable => "the reference cannot be evaluated",
        })
    }
}

/// Why a true arm's run was not used: its run stopped (`Stopped`, the system's outcome: a
/// non-finite state), or its fastest mode is beyond what the run's step resolves
/// (`Unresolved`, the numerics': more than [`MAX_SUBSTEPS`] RK4 steps per scenario step).
#[derive(Debug, Clone, PartialEq)]
pub enum ExtentError {
    /// The run stopped at `t` (s), why.
    Stopped(f64, RunStop),
    /// `h · Kd′ / λ_min(M̃)` at [`MAX_SUBSTEPS`] steps per scenario step.
    Unresolved(f64),
}

/// The most RK4 steps per scenario step a sweep run takes.
pub const MAX_SUBSTEPS: usize = 128;

/// The extent of the true inner loop's trajectory for `truth`, and of the model's (`w = r1`),
/// under the nominal input and the disturbance (what the region proof speaks of), for the
/// region's sweep: RK4 with at least one step per time constant of the fastest mode
/// (`h · Kd′ / λ_min(M̃) ≤ 1`, inside RK4's stability interval `2.79`, a local error of
/// `1/120` of that mode's part a step), `r1` and `D1(r1)` interpolated from the scenario's
/// tables (`Tables::interpolate`, within about 1e-13 of the functions; the functions
/// themselves on a horizon too short to interpolate); a confirmation by simulation, not a
/// proof.
pub fn extent(
    nm: &Nominal<'_>,
    tables: &Tables,
    truth: &ArmParams,
    region: &RegionSpec,
) -> Result<Envelope, ExtentError> {
    let fast = fastest_mode(truth, nm.inner, region);
    let need = (nm.step * fast).ceil();
    if need > MAX_SUBSTEPS as f64 {
        return Err(ExtentError::Unresolved(
            nm.step * fast / MAX_SUBSTEPS as f64,
        ));
    }
    let sub = (need as usize).max(1);
    let mut x = Envelope::empty();
    // A horizon of a few steps has too few nodes to interpolate: the functions themselves.
    let interpolated = |t: f64| Some(tables.interpolate(t));
    let exact = exact_inputs(nm);
    let inputs: Inputs<'_> = if tables.interpolates() {
        &interpolated
    } else {
        &exact
    };
    inner_loop_run(nm, truth, sub, inputs, |t, y, r, u| {
        let dy = inner_rhs(nm, truth, t, r, u, y);
        widen(&mut x, y[1], [y[2], y[3]], [dy[2], dy[3]], r);
    })
    .map_err(|(t, w)| ExtentError::Stopped(t, w))?;
    Ok(x)
}

/// `x` widened by one node of a run: the elbow angle `θ2` (rad), the rates (rad/s) and
/// accelerations (rad/s²) of the true arm, and the model's, `r`.
fn widen(x: &mut Envelope, theta2: f64, omega: [f64; 2], alpha: [f64; 2], r: &Jet) {
    x.widen(
        [theta2, r.w[1]],
        [omega[0], omega[1], r.dw[0], r.dw[1]],
        [alpha[0], alpha[1], r.ddw[0], r.ddw[1]],
    );
}

/// [`extent`] of each of `truths`, in their order, `lanes` true arms side by side in SIMD
/// lanes (one of [`crate::numerics::lanes::SUPPORTED_WIDTHS`]) and the groups of lanes on rayon's
/// pool: arms whose runs take the same number of RK4 sub-steps share one time grid, so the
/// reference, its feedforward and the disturbance are evaluated once per stage for all of
/// them. Each result is, to the bit, [`extent`] of that arm alone, whatever the width, the
/// lane-mates and the thread count (`tests`: 96 arms of the paper's box).
pub fn extents(
    nm: &Nominal<'_>,
    tables: &Tables,
    truths: &[ArmParams],
    region: &RegionSpec,
    lanes: usize,
) -> Vec<Result<Envelope, ExtentError>> {
    let mut out: Vec<Option<Result<Envelope, ExtentError>>> = vec![None; truths.len()];
    // Arms by their sub-step count, in their order.
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, truth) in truths.iter().enumerate() {
        let fast = fastest_mode(truth, nm.inner, region);
        let need = (nm.step * fast).ceil();
        if need > MAX_SUBSTEPS as f64 {
            out[i] = Some(Err(ExtentError::Unresolved(
                nm.step * fast / MAX_SUBSTEPS as f64,
            )));
        } else {
            groups.entry((need as usize).max(1)).or_default().push(i);
        }
    }
    let interpolated = |t: f64| Some(tables.interpolate(t));
    let exact = exact_inputs(nm);
    let inputs: &(dyn Fn(f64) -> Option<(Jet, Vec2)> + Sync) = if tables.interpolates() {
        &interpolated
    } else {
        &exact
    };
    let width = lanes.clamp(1, 4);
    let chunks: Vec<(usize, &[usize])> = groups
        .iter()
        .flat_map(|(&sub, idx)| idx.chunks(width).map(move |c| (sub, c)))
        .collect();
    let done: Vec<(usize, Result<Envelope, ExtentError>)> = chunks
        .par_iter()
        .flat_map_iter(|&(sub, idx)| {
            let arms: Vec<&ArmParams> = idx.iter().map(|&i| &truths[i]).collect();
            let got = match width {
                1 => extent_in_lanes::<f64>(nm, inputs, &arms, sub),
                2 => extent_in_lanes::<wide::f64x2>(nm, inputs, &arms, sub),
                _ => extent_in_lanes::<wide::f64x4>(nm, inputs, &arms, sub),
            };
            idx.iter().copied().zip(got).collect::<Vec<_>>()
        })
        .collect();
    for (i, r) in done {
        out[i] = Some(r);
    }
    out.into_iter()
        .map(|r| r.expect("every arm ran or was unresolved"))
        .collect()
}

/// [`inner_loop_run`] and [`inner_rhs`] for up to `T::WIDTH` true arms on one time grid
/// (`sub` RK4 steps per scenario step), each lane's arithmetic that of the scalar run
/// (`crate::numerics::lanes`: lane by lane the same IEEE operations in the same order), its envelope
/// widened as [`extent`] does. A lane whose run stops is left to run on (its values are
/// not read); the inputs, a function of time alone, stop every lane at once.
fn extent_in_lanes<T: crate::numerics::lanes::Lanes>(
    nm: &Nominal<'_>,
    inputs: &(dyn Fn(f64) -> Option<(Jet, Vec2)> + Sync),
    truths: &[&ArmParams],
    sub: usize,
) -> Vec<Result<Envelope, ExtentError>> {
    let arms = truths.len();
    assert!((1..=T::WIDTH).contains(&arms), "one arm per lane");
    // Spare lanes repeat the last arm.
    let z = [0, 1, 2].map(|j| T::from_fn(|i| truths[i.min(arms - 1)].z[j]));
    let inner = nm.inner;
    let s = T::splat;
    let rhs = |t: f64, inp: Option<&(Jet, Vec2)>, y: &[T; 6]| -> [T; 6] {
        let Some((r, u)) = inp else {
            return [s(0.0); 6];
        };
        let e = [y[0] - s(r.w[0]), y[1] - s(r.w[1])];
        let de = [y[2] - s(r.dw[0]), y[3] - s(r.dw[1])];
        let d = nm.disturbance_at(t);
        let tau = [0, 1].map(|j| {
            let ain = s(inner.kp[j]) * e[j] + s(inner.kd[j]) * de[j] + s(inner.ki[j]) * y[4 + j];
            s(u[j] + d) - ain
        });
        let a = crate::model::arm::forward_dynamics(z, y[1], [y[2], y[3]], tau);
        [y[2], y[3], a[0], a[1], e[0], e[1]]
    };
    let axpy =
        |y: &[T; 6], k: &[T; 6], h: f64| -> [T; 6] { core::array::from_fn(|c| y[c] + k[c] * s(h)) };
    let h = nm.step / sub as f64;
    let n = (nm.horizon / nm.step).round() as usize * sub;
    let cannot = |t: f64| ExtentError::Stopped(t, RunStop::ReferenceUnavailable);
    let Some((r0, _)) = inputs(0.0) else {
        return vec![Err(cannot(0.0)); arms];
    };
    let mut y = [r0.w[0], r0.w[1], r0.dw[0], r0.dw[1], 0.0, 0.0].map(s);
    let mut out: Vec<Option<Result<Envelope, ExtentError>>> = vec![None; arms];
    let mut env = vec![Envelope::empty(); arms];
    let mut bad = None::<f64>;
    for k in 0..=n {
        let t = k as f64 * h;
        let inp = inputs(t);
        for (i, o) in out.iter_mut().enumerate() {
            if o.is_some() {
                continue;
            }
            if !y.iter().all(|v| v.lane(i).is_finite()) {
                *o = Some(Err(ExtentError::Stopped(t, RunStop::Diverged)));
            } else if let Some(tb) = bad {
                *o = Some(Err(cannot(tb)));
            } else if inp.is_none() {
                *o = Some(Err(cannot(t)));
            }
        }
        let Some(now) = inp.as_ref().filter(|_| out.iter().any(Option::is_none)) else {
            break;
        };
        let k1 = rhs(t, Some(now), &y);
        for (i, x) in env.iter_mut().enumerate() {
            if out[i].is_none() {
                let l = |v: T| v.lane(i);
                widen(x, l(y[1]), [l(y[2]), l(y[3])], [l(k1[2]), l(k1[3])], &now.0);
            }
        }
        if k < n {
            // `Rk4::step` from `t` by `h`, the inputs of the two later stage times shared.
            let half = 0.5 * h;
            let mid = inputs(t + half);
            if mid.is_none() {
                bad = Some(t + half);
            }
            let k2 = rhs(t + half, mid.as_ref(), &axpy(&y, &k1, half));
            let k3 = rhs(t + half, mid.as_ref(), &axpy(&y, &k2, half));
            let end = inputs(t + h);
            if end.is_none() {
                bad = Some(t + h);
            }
            let k4 = rhs(t + h, end.as_ref(), &axpy(&y, &k3, h));
            y = core::array::from_fn(|c| {
                y[c] + (k1[c] + (k2[c] + k3[c]) * s(2.0) + k4[c]) * s(h / 6.0)
            });
        }
    }
    out.into_iter()
        .zip(env)
        .map(|(o, x)| o.unwrap_or(Ok(x)))
        .collect()
}

/// The settings of the nominal run the bound is built around.
pub struct Nominal<'a> {
    /// The model (what `D1` knows).
    pub model: &'a ArmParams,
    /// The inner part `A_in` of `A1`.
    pub inner: &'a A1,
    /// The exact joint reference `r1`.
    pub reference: &'a dyn JointReference,
    /// The disturbance torque, both joints.
    pub disturbance: &'a SineSpec,
    /// The horizon (s) and the step (s).
    pub horizon: f64,
    /// The integration step (s).
    pub step: f64,
}

impl<'a> Nominal<'a> {
    /// The scenario's nominal run: its reference, disturbance, horizon and step, for the
    /// model `model` and the inner part `inner` of `A1`.
    pub fn of(sc: &'a crate::scenario::Scenario, model: &'a ArmParams, inner: &'a A1) -> Self {
        Nominal {
            model,
            inner,
            reference: sc.joint_reference(),
            disturbance: &sc.spec().arm.disturbance,
            horizon: sc.spec().simulation.horizon,
            step: sc.step(),
        }
    }

    /// The disturbance torque at `t` (N·m, both joints).
    fn disturbance_at(&self, t: f64) -> f64 {
        self.disturbance
            .from_unit((2.0 * std::f64::consts::PI * self.disturbance.frequency * t).sin())
    }
}

type Y6 = SVector<f64, 6>;

/// Proves (or not) that the nominal trajectories stay in `region` (module doc), for each of
/// `truths` and, when there are several, for every true arm in their convex hull
/// ([`RegionProof::between`]; a simplex of arms is halved up to `halvings` times where the
/// proof over a cell does not close, other hulls are taken whole). `bound`: the inner loop certificate's state bound
/// ([`super::lmi::GainCertificate::state_bound`], states `δθ, δθ̇` and, when `Ki′ > 0`,
/// `∫δθ`; the certificate has no exponential weight: decay 0), written for the hull of
/// `truths`; [`prove_watched`] takes a decaying storage.
pub fn prove(
    nominal: &Nominal<'_>,
    truths: &[ArmParams],
    region: &RegionSpec,
    bound: &DMatrix<f64>,
    halvings: usize,
) -> RegionProof {
    prove_watched(
        nominal,
        truths,
        region,
        bound,
        0.0,
        halvings,
        &super::Unwatched,
    )
}

/// The inner loop's storage as the region proof reads it: the state bound `W`
/// ([`super::lmi::GainCertificate::state_bound`]) and its decay rate `α` (1/s; 0 for a storage
/// that never forgets, [`super::cert::certify_inner_loop_decaying`]).
#[derive(Debug, Clone, Copy)]
pub struct Storage<'a> {
    /// `W`.
    pub bound: &'a DMatrix<f64>,
    /// `α`.
    pub decay: f64,
}

/// What a cell the time budget cut says ([`prove_watched`]).
pub const BUDGET_CUT: &str =
    "the region between the vertices: cells not proved within the time budget (estimated)";

/// The cells proved so far, for the watch's progress.
struct Cells<'a> {
    watch: &'a dyn super::CheckWatch,
    done: std::sync::atomic::AtomicU64,
}

impl Cells<'_> {
    /// Whether the budget is spent (then reported once per cut cell's reason).
    fn spent(&self) -> bool {
        let spent = self.watch.seconds_left().is_some_and(|s| s <= 0.0);
        if spent {
            self.watch.stopped(BUDGET_CUT);
        }
        spent
    }
    fn proved(&self) {
        let n = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        self.watch
            .progress("the region between the vertices: cells proved", n);
    }
}

/// [`prove`] watched: the halving stops where the budget of `watch` is spent (each cell not
/// begun then does not hold, with [`BUDGET_CUT`] as its reason, so the region is estimated,
/// not certified), and each cell proved is reported as progress. `bound` and `decay`: the
/// inner loop's storage ([`Storage`]).
pub fn prove_watched(
    nominal: &Nominal<'_>,
    truths: &[ArmParams],
    region: &RegionSpec,
    bound: &DMatrix<f64>,
    decay: f64,
    halvings: usize,
    watch: &dyn super::CheckWatch,
) -> RegionProof {
    prove_cached(
        nominal,
        truths,
        region,
        Storage { bound, decay },
        halvings,
        watch,
        &RunCache::default(),
    )
}

/// [`prove_watched`] with the vertices' runs taken from (and kept in) `cache`, which the
/// cells of a cover share ([`super::cover`]): a run depends only on the true arm and its step.
pub fn prove_cached(
    nominal: &Nominal<'_>,
    truths: &[ArmParams],
    region: &RegionSpec,
    storage: Storage<'_>,
    halvings: usize,
    watch: &dyn super::CheckWatch,
    cache: &RunCache,
) -> RegionProof {
    let mut proof = RegionProof::empty();
    let with_integral = nominal.inner.ki.max() > 0.0;
    if storage.bound.nrows() != if with_integral { 6 } else { 4 } || truths.is_empty() {
        proof.why_not = Some("no verified storage of the inner loop".into());
        return proof;
    }
    // One step for every run (the finest any true arm needs), so that the runs can be
    // combined node by node between the vertices.
    let sub = common_substeps(nominal, truths, region);
    let runs: Vec<std::sync::Arc<VertexRun>> = if truths.len() > 1 {
        truths
            .par_iter()
            .map(|t| cache.run(nominal, t, sub))
            .collect()
    } else {
        vec![cache.run(nominal, &truths[0], sub)]
    };
    for (truth, run) in truths.iter().zip(&runs) {
        match run.as_ref() {
            Ok(nodes) => one_truth(nominal, truth, region, storage, nodes, sub, &mut proof),
            Err((t, why)) => fail(&mut proof, *t, why.to_string()),
        }
    }
    proof.close(region);
    if truths.len() > 1 {
        let counter = Cells {
            watch,
            done: std::sync::atomic::AtomicU64::new(0),
        };
        let hull = if affinely_independent(truths) {
            cells(nominal, truths, cache, region, storage, halvings, &counter)
        } else {
            between_cell(nominal, truths, cache, region, storage)
        };
        proof.holds &= hull.holds;
        proof.between = Some(Box::new(hull));
    }
    proof
}

/// A vertex's run: its nodes, or where and why it stopped.
type VertexRun = Result<Nodes, (f64, RunStop)>;

/// The vertices' runs, made once per true arm and step and shared (a cover's cells meet at
/// their vertices, and a halved cell's children at its edges' midpoints). Holds at most
/// [`MAX_CACHED_NODES`] nodes; past that a run is made and not kept.
#[derive(Default)]
pub struct RunCache {
    runs: std::sync::Mutex<RunMap>,
    held: std::sync::atomic::AtomicUsize,
    made: std::sync::atomic::AtomicUsize,
    reused: std::sync::atomic::AtomicUsize,
}

type RunMap = std::collections::HashMap<
    ([u64; 3], usize),
    std::sync::Arc<std::sync::OnceLock<std::sync::Arc<VertexRun>>>,
>;

/// The most nodes a [`RunCache`] keeps (48 bytes each: 2.4 GB).
pub const MAX_CACHED_NODES: usize = 50_000_000;

impl RunCache {
    /// The run of `truth` at `sub` RK4 steps per scenario step: made, or taken from the cache.
    fn run(&self, nm: &Nominal<'_>, truth: &ArmParams, sub: usize) -> std::sync::Arc<VertexRun> {
        use std::sync::atomic::Ordering::Relaxed;
        let nodes = (nm.horizon / nm.step).round() as usize * sub + 1;
        let key = (truth.z.map(f64::to_bits), sub);
        let slot = {
            let mut map = self.runs.lock().unwrap_or_else(|e| e.into_inner());
            match map.get(&key) {
                Some(slot) => Some(slot.clone()),
                None if self.held.load(Relaxed) + nodes <= MAX_CACHED_NODES => {
                    self.held.fetch_add(nodes, Relaxed);
                    let slot = std::sync::Arc::new(std::sync::OnceLock::new());
                    map.insert(key, slot.clone());
                    Some(slot)
                }
                None => None,
            }
        };
        let mut fresh = false;
        let mut make = || {
            fresh = true;
            std::sync::Arc::new(vertex_nodes(nm, truth, sub))
        };
        let run = match slot {
            Some(slot) => slot.get_or_init(make).clone(),
            None => make(),
        };
        if fresh {
            self.made.fetch_add(1, Relaxed);
        } else {
            self.reused.fetch_add(1, Relaxed);
        }
        run
    }

    /// Runs made.
    pub fn made(&self) -> usize {
        self.made.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Runs taken from the cache instead of made again.
    pub fn reused(&self) -> usize {
        self.reused.load(std::sync::atomic::Ordering::Relaxed)
    }
}

/// How many times `check` halves a cell of the hull whose proof does not close (edgewise,
/// into `2^d` cells) before the failure stands: cells down to a sixteenth of the hull's size.
pub const MAX_HALVINGS: usize = 4;

/// The region between the vertices of the simplex `truths`: proved on it, or, where that does
/// not close, on its edgewise halves (the residual falls with the square of a cell's size),
/// `halvings` times at most.
fn cells(
    nm: &Nominal<'_>,
    truths: &[ArmParams],
    cache: &RunCache,
    region: &RegionSpec,
    storage: Storage<'_>,
    halvings: usize,
    counter: &Cells<'_>,
) -> RegionProof {
    if counter.spent() {
        let mut cut = RegionProof::empty();
        cut.why_not = Some(BUDGET_CUT.into());
        cut.cells = 0;
        return cut;
    }
    let whole = between_cell(nm, truths, cache, region, storage);
    counter.proved();
    if whole.holds || halvings == 0 {
        return whole;
    }
    let parts: Vec<RegionProof> = halve(truths)
        .par_iter()
        .map(|c| cells(nm, c, cache, region, storage, halvings - 1, counter))
        .collect();
    let mut out = RegionProof::empty();
    out.cells = 0;
    for p in &parts {
        out.theta2 = [
            out.theta2[0].min(p.theta2[0]),
            out.theta2[1].max(p.theta2[1]),
        ];
        out.omega = out.omega.max(p.omega);
        out.alpha = out.alpha.max(p.alpha);
        out.error = out.error.max(p.error);
        out.deviation = out.deviation.max(p.deviation);
        out.residual = out.residual.max(p.residual);
        out.margin = out.margin.min(p.margin);
        out.cells += p.cells;
        if out.why_not.is_none() {
            out.why_not.clone_from(&p.why_not);
        }
    }
    out.holds = parts.iter().all(|p| p.holds);
    out
}

/// The proof between the vertices `truths` over their whole hull (one cell), their runs at
/// [`common_substeps`] from `cache`.
fn between_cell(
    nm: &Nominal<'_>,
    truths: &[ArmParams],
    cache: &RunCache,
    region: &RegionSpec,
    storage: Storage<'_>,
) -> RegionProof {
    let mut hull = RegionProof::empty();
    let sub = common_substeps(nm, truths, region);
    let nodes_per_run = (nm.horizon / nm.step).round() as usize * sub + 1;
    if nodes_per_run.saturating_mul(truths.len()) > MAX_HULL_NODES {
        hull.why_not = Some(format!(
            "the vertices' runs ({nodes_per_run} nodes each) are too long to be held together \
             (at most {MAX_HULL_NODES} nodes in all)"
        ));
        return hull;
    }
    let runs: Vec<std::sync::Arc<VertexRun>> =
        truths.iter().map(|t| cache.run(nm, t, sub)).collect();
    match runs
        .iter()
        .map(|r| r.as_ref().as_ref())
        .collect::<Result<Vec<&Nodes>, _>>()
    {
        Ok(held) => between_vertices(nm, truths, &held, region, storage, sub, &mut hull),
        Err((t, why)) => fail(&mut hull, *t, format!("a vertex's run: {why}")),
    }
    hull.close(region);
    hull
}

/// Whether the true arms' `Z̃` span a simplex (`n` points, `n − 1` independent differences).
fn affinely_independent(truths: &[ArmParams]) -> bool {
    let n = truths.len();
    if n > 4 {
        return false;
    }
    let d = DMatrix::from_fn(3, n - 1, |i, j| truths[j + 1].z[i] - truths[0].z[i]);
    let scale = d.abs().max().max(f64::MIN_POSITIVE);
    let sv = d.singular_values();
    sv.iter().all(|v| *v > 1e-9 * scale)
}

/// The edgewise halving of a simplex (`d + 1` vertices, `d ≤ 3`) into `2^d` simplices:
/// with `p(x) = v0 + Σ_j x_j (v_j − v_{j−1})` on `1 ≥ x_1 ≥ … ≥ x_d ≥ 0`, the Kuhn simplices of
/// the half grid (a corner `a ∈ {0, 1}^d`, an order `π`: `a, a + e_π1, a + e_π1 + e_π2, …`)
/// that lie in it (Freudenthal's subdivision).
fn halve(v: &[ArmParams]) -> Vec<Vec<ArmParams>> {
    let d = v.len() - 1;
    let perms: &[&[usize]] = match d {
        1 => &[&[0]],
        2 => &[&[0, 1], &[1, 0]],
        _ => &[
            &[0, 1, 2],
            &[0, 2, 1],
            &[1, 0, 2],
            &[1, 2, 0],
            &[2, 0, 1],
            &[2, 1, 0],
        ],
    };
    let inside = |x: &[usize]| (0..d).all(|j| x[j] <= 2 && (j + 1 == d || x[j] >= x[j + 1]));
    let point = |x: &[usize]| {
        let mut z = v[0].z;
        for j in 0..d {
            for (i, zi) in z.iter_mut().enumerate() {
                *zi += 0.5 * x[j] as f64 * (v[j + 1].z[i] - v[j].z[i]);
            }
        }
        ArmParams::new(z)
    };
    let mut out = Vec::new();
    for a in 0..(1usize << d) {
        for perm in perms {
            let mut x: Vec<usize> = (0..d).map(|j| (a >> j) & 1).collect();
            let mut verts = vec![x.clone()];
            for &j in perm.iter() {
                x[j] += 1;
                verts.push(x.clone());
            }
            if verts.iter().all(|x| inside(x)) {
                out.push(verts.iter().map(|x| point(x)).collect());
            }
        }
    }
    out
}

/// The most nodes the runs of the hull's vertices may hold together (48 bytes each).
const MAX_HULL_NODES: usize = 40_000_000;

/// `(∫e, e, ė)` per joint at every node of a run.
type Nodes = Vec<[[f64; 3]; 2]>;

impl RegionProof {
    fn empty() -> Self {
        RegionProof {
            holds: false,
            theta2: [f64::INFINITY, f64::NEG_INFINITY],
            omega: 0.0,
            alpha: 0.0,
            error: 0.0,
            deviation: 0.0,
            residual: 0.0,
            margin: f64::INFINITY,
            why_not: None,
            between: None,
            cells: 1,
        }
    }

    /// The `θ2` margin, and the verdict.
    fn close(&mut self, region: &RegionSpec) {
        let [lo_r, hi_r] = region.theta2;
        self.margin = self
            .margin
            .min((self.theta2[0] - lo_r).min(hi_r - self.theta2[1]) / (hi_r - lo_r));
        self.holds = self.why_not.is_none() && self.margin > 0.0;
    }
}

fn fail(proof: &mut RegionProof, t: f64, what: String) {
    if proof.why_not.is_none() {
        proof.why_not = Some(format!("at t = {t:.4} s: {what}"));
    }
}

/// RK4 steps per scenario step for a true arm's run: ten per time constant of its fastest
/// mode (≈ Kd′ / λ_min(M̃)). The residual measures what the run misses; a step too long for
/// the transient leaves a residual too large to prove anything.
fn run_substeps(nm: &Nominal<'_>, truth: &ArmParams, region: &RegionSpec) -> usize {
    let fast = fastest_mode(truth, nm.inner, region);
    ((nm.step * fast / 0.1).ceil() as usize).clamp(1, MAX_RUN_SUBSTEPS)
}

/// The most RK4 steps per scenario step a run of the proof takes (`run_substeps`).
pub const MAX_RUN_SUBSTEPS: usize = 64;

/// The least `λ_min(M̃)` over the region's elbow range (kg·m²) whose fastest mode the proof's
/// runs resolve (ten steps per time constant at [`MAX_RUN_SUBSTEPS`] steps per scenario
/// step): arms below it are too close to singular for the bound to be made.
pub fn least_resolved_inertia(nm: &Nominal<'_>) -> f64 {
    nm.inner.kd.max() * nm.step / (0.1 * MAX_RUN_SUBSTEPS as f64)
}

/// The finest of `truths`' [`run_substeps`]: one step for runs combined node by node.
fn common_substeps(nm: &Nominal<'_>, truths: &[ArmParams], region: &RegionSpec) -> usize {
    truths
        .iter()
        .map(|t| run_substeps(nm, t, region))
        .max()
        .unwrap_or(1)
}

/// The run of `truth`'s inner loop (`sub` RK4 steps per scenario step), node by node.
fn vertex_nodes(nm: &Nominal<'_>, truth: &ArmParams, sub: usize) -> Result<Nodes, (f64, RunStop)> {
    let mut nodes: Nodes = Vec::new();
    inner_loop_run(nm, truth, sub, &exact_inputs(nm), |_, y, r, _| {
        nodes.push(std::array::from_fn(|j| {
            [y[4 + j], y[j] - r.w[j], y[2 + j] - r.dw[j]]
        }))
    })?;
    Ok(nodes)
}

/// The smooth trajectory `θ̂` of a run at one instant, and what it leaves.
struct Sample {
    /// The reference `r1`.
    r: Jet,
    /// `θ̂`, `θ̂̇`, `θ̂̈`.
    q: Vec2,
    dq: Vec2,
    ddq: Vec2,
    /// `ê = θ̂ − r1` and `∫ê`.
    e: Vec2,
    /// `u + d − A_in(ê)` (N·m).
    drive: Vec2,
    /// `ρ` (N·m), the dynamic row's residual for the run's true arm.
    rho: Vec2,
}

/// [`Sample`] at `τ ∈ [0, 1]` of step `k` (length `h`) of a run of `truth`; `Err(t)` where
/// the reference cannot be evaluated.
fn sample(
    nm: &Nominal<'_>,
    truth: &ArmParams,
    nodes: &Nodes,
    k: usize,
    h: f64,
    tau: f64,
) -> Result<Sample, f64> {
    let inner = nm.inner;
    let t = k as f64 * h + tau * h;
    let r = nm.reference.at(t).map_err(|_| t)?;
    let zj: [[f64; 4]; 2] =
        std::array::from_fn(|j| quintic_hermite(nodes[k][j], nodes[k + 1][j], h, tau));
    let ie = Vec2::new(zj[0][0], zj[1][0]);
    let e = Vec2::new(zj[0][1], zj[1][1]);
    let de = Vec2::new(zj[0][2], zj[1][2]);
    let dde = Vec2::new(zj[0][3], zj[1][3]);
    let (q, dq, ddq) = (r.w + e, r.dw + de, r.ddw + dde);
    let u = nm.model.inverse_dynamics(&r.w, &r.dw, &r.ddw);
    let d = nm.disturbance_at(t);
    let ain =
        inner.kp.component_mul(&e) + inner.kd.component_mul(&de) + inner.ki.component_mul(&ie);
    let applied = u + Vec2::new(d, d);
    let drive = applied - ain;
    let rho = truth.inverse_dynamics(&q, &dq, &ddq) + ain - applied;
    Ok(Sample {
        r,
        q,
        dq,
        ddq,
        e,
        drive,
        rho,
    })
}

/// `|cᵀ δx|` per unit of `√E` for `A_in(δθ)` (per joint) and `√W_ii` (per state).
struct Gains {
    ain: [f64; 2],
    state: Vec<f64>,
    /// The storage's decay rate `α` (1/s): its bound holds with `E(t) = ∫₀ᵗ e^{−2α(t−s)} |ρ|² ds`.
    decay: f64,
}

fn gains(nm: &Nominal<'_>, storage: Storage<'_>) -> Gains {
    let (bound, decay) = (storage.bound, storage.decay);
    let inner = nm.inner;
    let ain = std::array::from_fn(|j| {
        let mut c = DVector::zeros(bound.nrows());
        c[j] = inner.kp[j];
        c[2 + j] = inner.kd[j];
        if bound.nrows() == 6 {
            c[4 + j] = inner.ki[j];
        }
        (c.transpose() * bound * &c)[(0, 0)].max(0.0).sqrt()
    });
    let state = (0..bound.nrows())
        .map(|i| bound[(i, i)].max(0.0).sqrt())
        .collect();
    Gains { ain, state, decay }
}

/// One step of the storage's bound: the residual `rho`'s energy over `len` seconds added to
/// `energy`; returns `√E` and the distances `|δθ_j|`, `|δθ̇_j|` it allows, recorded in
/// `proof` with the tracking error they allow beside `|ê_j| ≤ err_j`.
fn storage_step(
    energy: &mut f64,
    len: f64,
    rho: [Iv; 2],
    err: [f64; 2],
    g: &Gains,
    proof: &mut RegionProof,
) -> (f64, [f64; 2], [f64; 2]) {
    proof.residual = proof.residual.max(rho[0].mag()).max(rho[1].mag());
    // On the step, `E ≤ E(t_k) + ∫|ρ|²` (the kernel `e^{−2α(t−s)}` is at most 1); at its end
    // the past has decayed: `E(t_{k+1}) ≤ e^{−2α len} E(t_k) + ∫|ρ|²` (the exponential rounded
    // up by a relative 1e-12, far above its error).
    let add = len * (rho[0].sq_sup() + rho[1].sq_sup());
    let amp = (*energy + add).sqrt() * (1.0 + 1e-12);
    *energy = *energy * ((-2.0 * g.decay * len).exp() * (1.0 + 1e-12)).min(1.0) + add;
    let dev = [g.state[0] * amp, g.state[1] * amp];
    let ddev = [g.state[2] * amp, g.state[3] * amp];
    proof.deviation = proof.deviation.max(dev[0]).max(dev[1]);
    proof.error = proof.error.max(err[0] + dev[0]).max(err[1] + dev[1]);
    (amp, dev, ddev)
}

/// The model's `θ2 = r1₂` and the speeds and accelerations of the reference, on a step.
fn check_reference(en: &[Iv], t1: f64, region: &RegionSpec, proof: &mut RegionProof) {
    let w2 = en[0];
    proof.theta2[0] = proof.theta2[0].min(w2.lo);
    proof.theta2[1] = proof.theta2[1].max(w2.hi);
    let [lo_r, hi_r] = region.theta2;
    if w2.lo < lo_r || w2.hi > hi_r {
        fail(
            proof,
            t1,
            format!("θ2 may reach [{:.4}, {:.4}]", w2.lo, w2.hi),
        );
    }
    for v in [en[1], en[2]] {
        proof.omega = proof.omega.max(v.mag());
        proof.margin = proof.margin.min(1.0 - v.mag() / region.omega);
    }
    for v in [en[3], en[4]] {
        proof.alpha = proof.alpha.max(v.mag());
        proof.margin = proof.margin.min(1.0 - v.mag() / region.alpha);
    }
}

/// The true arm's `θ2` and speeds on a step, and the accelerations `accel`; failures named.
fn check_state(
    th2: Iv,
    dth: &Iv2,
    accel: &[f64],
    t1: f64,
    region: &RegionSpec,
    proof: &mut RegionProof,
) {
    let [lo_r, hi_r] = region.theta2;
    proof.theta2[0] = proof.theta2[0].min(th2.lo);
    proof.theta2[1] = proof.theta2[1].max(th2.hi);
    if th2.lo < lo_r || th2.hi > hi_r {
        fail(
            proof,
            t1,
            format!("θ2 may reach [{:.4}, {:.4}]", th2.lo, th2.hi),
        );
    }
    for v in dth {
        proof.omega = proof.omega.max(v.mag());
        proof.margin = proof.margin.min(1.0 - v.mag() / region.omega);
    }
    if proof.omega >= region.omega {
        let m = format!("a joint speed may reach {:.4} rad/s", proof.omega);
        fail(proof, t1, m);
    }
    for a in accel {
        proof.alpha = proof.alpha.max(*a);
        proof.margin = proof.margin.min(1.0 - a / region.alpha);
    }
    if proof.alpha >= region.alpha {
        let m = format!("a joint acceleration may reach {:.4} rad/s²", proof.alpha);
        fail(proof, t1, m);
    }
}

const TAUS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

fn one_truth(
    nm: &Nominal<'_>,
    truth: &ArmParams,
    region: &RegionSpec,
    storage: Storage<'_>,
    nodes: &Nodes,
    sub: usize,
    proof: &mut RegionProof,
) {
    let h = nm.step / sub as f64;
    let n = nodes.len() - 1;
    let zt = truth.z.map(Iv::pt);
    let mut energy = 0.0;
    let g = gains(nm, storage);
    for k in 0..n {
        // Five samples of the interpolant, the reference, the residual.
        let mut smp = [[0.0; 5]; 14];
        for (i, tau) in TAUS.into_iter().enumerate() {
            let s = match sample(nm, truth, nodes, k, h, tau) {
                Ok(s) => s,
                Err(t) => return fail(proof, t, "the reference cannot be evaluated".into()),
            };
            let vals = [
                s.r.w[1], s.r.dw[0], s.r.dw[1], s.r.ddw[0], s.r.ddw[1], s.q[1], s.dq[0], s.dq[1],
                s.rho[0], s.rho[1], s.e[0], s.e[1], s.drive[0], s.drive[1],
            ];
            for (c, v) in smp.iter_mut().zip(vals) {
                c[i] = v;
            }
        }
        let en: [Iv; 14] = std::array::from_fn(|c| enclose(&smp[c]));
        let t1 = k as f64 * h + h;
        let err = [en[10].mag(), en[11].mag()];
        let (amp, dev, ddev) = storage_step(&mut energy, h, [en[8], en[9]], err, &g, proof);
        check_reference(&en, t1, region, proof);
        let th2 = en[5].add(Iv::around(0.0, dev[1]));
        let dth: Iv2 = [
            en[6].add(Iv::around(0.0, ddev[0])),
            en[7].add(Iv::around(0.0, ddev[1])),
        ];
        // The family's acceleration over the box the bound allows.
        let tc = Iv {
            lo: th2.lo.max(0.0),
            hi: th2.hi.min(std::f64::consts::PI),
        };
        let rho_box = [Iv::around(0.0, en[8].mag()), Iv::around(0.0, en[9].mag())];
        let tau: Iv2 = std::array::from_fn(|j| {
            en[12 + j]
                .sub(rho_box[j])
                .add(Iv::around(0.0, g.ain[j] * amp))
        });
        match forward_dynamics(&zt, tc.cos(), tc.sin(), &dth, &tau) {
            Some(a) => check_state(th2, &dth, &[a[0].mag(), a[1].mag()], t1, region, proof),
            None => {
                check_state(th2, &dth, &[], t1, region, proof);
                fail(
                    proof,
                    t1,
                    "the inertia's box holds a singular matrix".into(),
                )
            }
        }
    }
}

/// The intervals `(first sub-step, sub-steps)` the check between the vertices takes at once:
/// single sub-steps over the first 200 (twenty time constants of the fastest mode, the start's
/// transient, at ten sub-steps per time constant), whole scenario steps (`sub` sub-steps)
/// after it, where every signal is smooth on that scale (the reference, the disturbance's
/// sine and the loop's forced response).
fn check_intervals(n: usize, sub: usize) -> Vec<(usize, usize)> {
    let start = 200usize.div_ceil(sub) * sub;
    let mut out: Vec<(usize, usize)> = (0..start.min(n)).map(|k| (k, 1)).collect();
    let mut k = start;
    while k < n {
        let m = sub.min(n - k);
        out.push((k, m));
        k += m;
    }
    out
}

/// The smallest eigenvalue of `M̃(θ2)` over the arms in the hull of `truths` and `cos θ2` in
/// `c` (`M̃` is affine in `Z̃` and in `cos θ2`, `λ_min` concave: the least is at a vertex),
/// lowered by a relative 1e-12 for round-off.
fn least_inertia(truths: &[ArmParams], c: Iv) -> f64 {
    truths
        .iter()
        .flat_map(|t| [c.lo, c.hi].map(|ct| t.mass_matrix_cos(ct)))
        .map(|m| {
            let (a, b, d) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
            0.5 * (a + d) - (0.25 * (a - d) * (a - d) + b * b).sqrt()
        })
        .fold(f64::INFINITY, f64::min)
        * (1.0 - 1e-12)
}

/// The region for every true arm `Z̃ = Σ λ_v Z̃_v` in the hull of the vertices `truths`
/// (module doc, "Between the vertices"): around `θ̂ = Σ λ_v θ̂_v`, the same combination of
/// the vertices' smooth trajectories, whose residual for `Z̃` is
/// `ρ = Σ λ_v (ID_v(x̂) − ID_v(x̂_v) + ρ_v)` (`ID_v = M̃_v θ̈ + H̃_v`, linear in `Z̃`; `A_in`,
/// `u` and `d` are the same for every arm) and is bounded, whatever `λ`, by the largest over
/// `v` of `|ID_v(B) − ID_v(x̂_v) + ρ_v|` with `B` the box of the vertices' states.
fn between_vertices(
    nm: &Nominal<'_>,
    truths: &[ArmParams],
    runs: &[&Nodes],
    region: &RegionSpec,
    storage: Storage<'_>,
    sub: usize,
    proof: &mut RegionProof,
) {
    let h = nm.step / sub as f64;
    let n = runs[0].len() - 1;
    let g = gains(nm, storage);
    let zbox: [Iv; 3] = std::array::from_fn(|i| Iv::span(truths.iter().map(|t| t.z[i])));
    let z2 = zbox[1];
    let mut energy = 0.0;
    let mut s = Vec::with_capacity(truths.len());
    for (k, m) in check_intervals(n, sub) {
        // Per sample: the reference (5), the hull's θ2 low and high, |θ̇_j|, |θ̈_j| (6), |ê_j|
        // (2), the residual's bound (2).
        let mut smp = [[0.0; 5]; 15];
        for (i, tau) in TAUS.into_iter().enumerate() {
            s.clear();
            // The sub-step holding this sample, and the sample's place in it.
            let kk = (k + (tau * m as f64).floor() as usize).min(k + m - 1);
            let local = tau * m as f64 - (kk - k) as f64;
            for (truth, nodes) in truths.iter().zip(runs) {
                match sample(nm, truth, nodes, kk, h, local) {
                    Ok(x) => s.push(x),
                    Err(t) => return fail(proof, t, "the reference cannot be evaluated".into()),
                }
            }
            let hull = |f: &dyn Fn(&Sample) -> f64| Iv::span(s.iter().map(f));
            let q2 = hull(&|x| x.q[1]);
            let dq = [hull(&|x| x.dq[0]), hull(&|x| x.dq[1])];
            let ddq = [hull(&|x| x.ddq[0]), hull(&|x| x.ddq[1])];
            let tc = Iv {
                lo: q2.lo.max(0.0),
                hi: q2.hi.min(std::f64::consts::PI),
            };
            let (c, sn) = (tc.cos(), tc.sin());
            let mut rb = [0.0f64; 2];
            for (truth, x) in truths.iter().zip(&s) {
                let rem = second_order(truth, &zbox, x, c, sn, q2, &dq, &ddq);
                for j in 0..2 {
                    rb[j] = rb[j].max(Iv::pt(x.rho[j]).sub(rem[j]).mag());
                }
            }
            let r = &s[0].r;
            let vals = [
                r.w[1],
                r.dw[0],
                r.dw[1],
                r.ddw[0],
                r.ddw[1],
                q2.lo,
                q2.hi,
                dq[0].mag(),
                dq[1].mag(),
                ddq[0].mag(),
                ddq[1].mag(),
                hull(&|x| x.e[0]).mag(),
                hull(&|x| x.e[1]).mag(),
                rb[0],
                rb[1],
            ];
            for (col, v) in smp.iter_mut().zip(vals) {
                col[i] = v;
            }
        }
        let en: [Iv; 15] = std::array::from_fn(|c| enclose(&smp[c]));
        let t1 = (k + m) as f64 * h;
        let rho = [en[13].mag(), en[14].mag()];
        let err = [en[11].mag(), en[12].mag()];
        let len = m as f64 * h;
        let (amp, dev, ddev) = storage_step(&mut energy, len, [en[13], en[14]], err, &g, proof);
        check_reference(&en, t1, region, proof);
        let th2 = Iv {
            lo: en[5].lo,
            hi: en[6].hi,
        }
        .add(Iv::around(0.0, dev[1]));
        let dth: Iv2 = [
            Iv::around(0.0, en[7].mag() + ddev[0]),
            Iv::around(0.0, en[8].mag() + ddev[1]),
        ];
        let acc_hat = [Iv::around(0.0, en[9].mag()), Iv::around(0.0, en[10].mag())];
        // θ̈_s − θ̂̈ = −M̃(θ_s)⁻¹ (s ρ + ΔH + ΔM θ̂̈ + A_in(δ)), δ = x_s − x̂ within the bound;
        // ΔH and ΔM θ̂̈ by the mean value over the box the bound allows.
        let tc = Iv {
            lo: th2.lo.max(0.0),
            hi: th2.hi.min(std::f64::consts::PI),
        };
        let (c, sn) = (tc.cos(), tc.sin());
        let d2 = Iv::around(0.0, dev[1]);
        let dd = [Iv::around(0.0, ddev[0]), Iv::around(0.0, ddev[1])];
        let [w1, w2] = dth;
        let z2c = z2.mul(c);
        let z2s = z2.mul(sn);
        // H1 = −z2 s (θ̇2² + 2 θ̇1 θ̇2), H2 = z2 s θ̇1².
        let dh1 = z2c
            .mul(w2.mul(w2).add(w1.mul(w2).scale(2.0)))
            .mul(d2)
            .add(z2s.mul(w2).scale(2.0).mul(dd[0]))
            .add(z2s.mul(w1.add(w2)).scale(2.0).mul(dd[1]));
        let dh2 = z2c
            .mul(w1.mul(w1))
            .mul(d2)
            .add(z2s.mul(w1).scale(2.0).mul(dd[0]));
        // ∂M/∂θ2 = −z2 sin θ2 [[2, 1], [1, 0]].
        let dm1 = z2s.mul(acc_hat[0].scale(2.0).add(acc_hat[1])).mul(d2);
        let dm2 = z2s.mul(acc_hat[0]).mul(d2);
        let num = [
            rho[0] + dh1.mag() + dm1.mag() + g.ain[0] * amp,
            rho[1] + dh2.mag() + dm2.mag() + g.ain[1] * amp,
        ];
        let lam = least_inertia(truths, c);
        if lam.is_nan() || lam <= 0.0 {
            check_state(th2, &dth, &[], t1, region, proof);
            fail(proof, t1, "an inertia in the hull may be singular".into());
            continue;
        }
        let extra = (num[0] * num[0] + num[1] * num[1]).sqrt() * (1.0 + 1e-12) / lam;
        let accel = [acc_hat[0].mag() + extra, acc_hat[1].mag() + extra];
        check_state(th2, &dth, &accel, t1, region, proof);
    }
}

/// The second-order remainder `R_v` of `G(Z̃, x) = M̃(θ2) θ̈ + H̃(θ̇, θ2)` (linear in `Z̃`)
/// between `(Z̃, x̂)` and the vertex `(Z̃_v, x̂_v)`: `G(Z̃_v, x̂_v) = G(Z̃, x̂) + ∇G(Z̃, x̂) Δ + R_v`,
/// `R_v = ½ Δᵀ ∇²G(ξ) Δ` with `ξ` on the segment, over `Z̃` in `zbox` and `x̂` in the box
/// `(q2, dq, ddq)` (`c`, `s`: `cos`, `sin` over `q2`). The first-order terms vanish in
/// `Σ λ_v` (`Σ λ_v Δ_v = 0`), so `ρ = Σ λ_v (ρ_v − R_v)`.
#[allow(clippy::too_many_arguments)]
fn second_order(
    truth: &ArmParams,
    zbox: &[Iv; 3],
    x: &Sample,
    c: Iv,
    s: Iv,
    q2: Iv,
    dq: &Iv2,
    ddq: &Iv2,
) -> Iv2 {
    let dz: [Iv; 3] = std::array::from_fn(|i| Iv::pt(truth.z[i]).sub(zbox[i]));
    let d2 = Iv::pt(x.q[1]).sub(q2);
    let dv = [Iv::pt(x.dq[0]).sub(dq[0]), Iv::pt(x.dq[1]).sub(dq[1])];
    let da = [Iv::pt(x.ddq[0]).sub(ddq[0]), Iv::pt(x.ddq[1]).sub(ddq[1])];
    let [w1, w2] = *dq;
    let [a1, a2] = *ddq;
    let two = |v: Iv| v.scale(2.0);
    let half = |v: Iv| v.scale(0.5);
    // G1 = Z1 θ̈1 + Z2 P + Z3 θ̈2, P = c (2 θ̈1 + θ̈2) − s (θ̇2² + 2 θ̇1 θ̇2).
    let a12 = two(a1).add(a2);
    let w22 = w2.mul(w2).add(two(w1.mul(w2)));
    let w12 = w1.add(w2);
    let p_x = s
        .mul(a12)
        .add(c.mul(w22))
        .scale(-1.0)
        .mul(d2)
        .sub(two(s.mul(w2)).mul(dv[0]))
        .sub(two(s.mul(w12)).mul(dv[1]))
        .add(two(c).mul(da[0]))
        .add(c.mul(da[1]));
    let p_xx = half(s.mul(w22).sub(c.mul(a12)))
        .mul(d2.mul(d2))
        .sub(two(c.mul(w2)).mul(d2.mul(dv[0])))
        .sub(two(c.mul(w12)).mul(d2.mul(dv[1])))
        .sub(two(s).mul(d2.mul(da[0])))
        .sub(s.mul(d2.mul(da[1])))
        .sub(two(s).mul(dv[0].mul(dv[1])))
        .sub(s.mul(dv[1].mul(dv[1])));
    let r1 = dz[0]
        .mul(da[0])
        .add(dz[2].mul(da[1]))
        .add(dz[1].mul(p_x))
        .add(zbox[1].mul(p_xx));
    // G2 = Z2 Q + Z3 (θ̈1 + θ̈2), Q = c θ̈1 + s θ̇1².
    let q_x = c
        .mul(w1.mul(w1))
        .sub(s.mul(a1))
        .mul(d2)
        .add(two(s.mul(w1)).mul(dv[0]))
        .add(c.mul(da[0]));
    let q_xx = half(c.mul(a1).add(s.mul(w1.mul(w1))))
        .scale(-1.0)
        .mul(d2.mul(d2))
        .add(two(c.mul(w1)).mul(d2.mul(dv[0])))
        .sub(s.mul(d2.mul(da[0])))
        .add(s.mul(dv[0].mul(dv[0])));
    let r2 = dz[1]
        .mul(q_x)
        .add(dz[2].mul(da[0].add(da[1])))
        .add(zbox[1].mul(q_xx));
    [r1, r2]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The region sweep's runs in lanes are [`extent`]'s, to the bit: 96 arms of the paper's
    /// δ box (several sub-step counts, so several time grids; arms near singular ones among
    /// them), at every width, on the interpolated inputs and on the exact ones.
    #[test]
    fn extents_in_lanes_are_each_arm_s_run_alone() {
        let sc = crate::scenario::Scenario::paper();
        let model = sc.arm_model();
        let f = sc.arm_factorization();
        let nm = Nominal::of(&sc, &model, &f.inner);
        let region = sc.spec().arm.region;
        let mut truths = Vec::new();
        for a in 0..6 {
            for b in 0..6 {
                for c in 0..6 {
                    let d = [a, b, c].map(|k| -0.5 + 0.2 * f64::from(k));
                    let t = model.perturbed(d);
                    if t.physicality().holds() && truths.len() < 96 {
                        truths.push(t);
                    }
                }
            }
        }
        let subs: std::collections::BTreeSet<_> = truths
            .iter()
            .map(|t| (nm.step * fastest_mode(t, nm.inner, &region)).ceil() as i64)
            .collect();
        assert!(subs.len() >= 3, "one time grid only: {subs:?}");
        let want: Vec<String> = truths
            .iter()
            .map(|t| format!("{:?}", extent(&nm, sc.tables(), t, &region)))
            .collect();
        for lanes in [1, 2, 4] {
            let got = extents(&nm, sc.tables(), &truths, &region, lanes);
            assert_eq!(got.len(), want.len());
            for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                assert_eq!(&format!("{g:?}"), w, "lanes {lanes}, arm {i}");
            }
        }
        // Without tables (a horizon too short to interpolate): the exact inputs.
        let mut spec = sc.spec().clone();
        spec.simulation.horizon = spec.simulation.step;
        spec.simulation.settle_time = spec.simulation.horizon;
        let short = crate::scenario::Scenario::resolve(spec).unwrap();
        assert!(!short.tables().interpolates());
        let nm = Nominal::of(&short, &model, &f.inner);
        let got = extents(&nm, short.tables(), &truths[..9], &region, 4);
        for (t, g) in truths.iter().zip(&got) {
            assert_eq!(
                format!("{g:?}"),
                format!("{:?}", extent(&nm, short.tables(), t, &region))
            );
        }
    }

    fn edges(v: &[ArmParams]) -> nalgebra::Matrix3<f64> {
        nalgebra::Matrix3::from_fn(|i, j| v[j + 1].z[i] - v[0].z[i])
    }

    fn volume(v: &[ArmParams]) -> f64 {
        edges(v).determinant().abs() / 6.0
    }

    /// Freudenthal's halving: `2^d` simplices, each of the parent's volume over `2^d`, whose
    /// vertices lie in the parent (barycentric weights in [0, 1]); a flat set of arms is not
    /// a simplex.
    #[test]
    fn halving_a_simplex_gives_two_to_the_d_equal_parts_inside_it() {
        let tet = [
            ArmParams::new([1.0, 0.1, 0.2]),
            ArmParams::new([1.5, 0.1, 0.2]),
            ArmParams::new([1.5, 0.1, 0.3]),
            ArmParams::new([1.5, 0.2, 0.3]),
        ];
        assert!(affinely_independent(&tet));
        let parts = halve(&tet);
        assert_eq!(parts.len(), 8);
        let whole = volume(&tet);
        for p in &parts {
            assert!((volume(p) - whole / 8.0).abs() < 1e-12 * whole, "{p:?}");
            let inv = edges(&tet).try_inverse().unwrap();
            for q in p {
                let l = inv * nalgebra::Vector3::from_fn(|i, _| q.z[i] - tet[0].z[i]);
                assert!(
                    l.iter().all(|x| *x >= -1e-12) && l.sum() <= 1.0 + 1e-12,
                    "{l}"
                );
            }
        }
        let total: f64 = parts.iter().map(|p| volume(p)).sum();
        assert!((total - whole).abs() < 1e-12 * whole);
        assert_eq!(halve(&tet[..3]).len(), 4);
        assert_eq!(halve(&tet[..2]).len(), 2);
        let flat = [tet[0], tet[1], ArmParams::new([2.0, 0.1, 0.2])];
        assert!(!affinely_independent(&flat));
    }
}
