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
//! `M̃(θ_s) θ̈_s + H̃ + A_in(e_s) = u + d − (1 − s) ρ` is `θ̂` at `s = 0` and the true arm at
//! `s = 1`; `∂x_s/∂s` solves the variational system certified for the inner loop
//! ([`super::cert::inner_loop_descriptor`]) with the torque `δf = ρ`, from zero, as long as `θ_s`
//! stays in the region, and its storage bounds it: `(cᵀ(x_1 − x̂))(t)² ≤ cᵀ W c · E(t)`,
//! `E(t) = ∫₀ᵗ |ρ(s)|² ds`. Continuity closes the argument: if these bounds put
//! every `θ_s` strictly inside the region at every `t ≤ T`, no `θ_s` can leave it first.
//! The error of the integration is not assumed small: it is what `ρ` measures.
//!
//! The accelerations are bounded from the dynamics, in interval arithmetic, over the box the
//! bound allows around `θ̂`: `θ̈_s = M̃(θ_s)⁻¹ (u + d − (1 − s) ρ − A_in(e_s) − H̃(θ_s, θ̇_s))`.
//!
//! Between samples: every signal is evaluated at five points of each step (its ends and
//! quarters) and taken, on the step, in the hull of those values widened by a quarter of
//! their largest second difference (the chord's error is `Δ² |x″| / 8` with `Δ` the spacing;
//! this allows twice that). Interval operations are widened outward by two units of
//! round-off. The true arms are the certificate's vertices (the scenario's δ, or with
//! `--certify-box` the box's physical corners): between the corners the region is confirmed
//! by simulation (`check`'s region sweep of the δ box, [`extent`]), not proved.

use super::arm::Envelope;
use crate::arm::ArmParams;
use crate::path::JointReference;
use crate::rcf::arm::A1;
use crate::rk4::Rk4;
use crate::scenario::{RegionSpec, SineSpec, Tables};
use crate::signal::{Jet, Vec2};
use nalgebra::{DMatrix, DVector, SVector};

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
) -> Result<(), (f64, String)> {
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
    let cannot = |t: f64| (t, "the reference cannot be evaluated".to_string());
    let (r0, _) = inputs(0.0).ok_or_else(|| cannot(0.0))?;
    let mut y = Y6::from_column_slice(&[r0.w[0], r0.w[1], r0.dw[0], r0.dw[1], 0.0, 0.0]);
    for k in 0..=n {
        let t = k as f64 * h;
        if !y.iter().all(|v| v.is_finite()) {
            return Err((t, "the nominal run diverged".into()));
        }
        if let Some(tb) = bad.get() {
            return Err(cannot(tb));
        }
        let (r, u) = inputs(t).ok_or_else(|| cannot(t))?;
        visit(t, &y, &r, &u);
        if k < n {
            Rk4.step(&rhs, t, h, &mut y);
        }
    }
    Ok(())
}

/// Why a true arm's run was not used: its run stopped (`Stopped`, the system's outcome: a
/// non-finite state), or its fastest mode is beyond what the run's step resolves
/// (`Unresolved`, the numerics': more than [`MAX_SUBSTEPS`] RK4 steps per scenario step).
#[derive(Debug, Clone, PartialEq)]
pub enum ExtentError {
    /// The run stopped at `t` (s), why.
    Stopped(f64, String),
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
/// tables (`Tables::interpolate`, within about 1e-13 of the functions; a confirmation by
/// simulation, not a proof).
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
    let inputs = |t: f64| Some(tables.interpolate(t));
    inner_loop_run(nm, truth, sub, &inputs, |t, y, r, u| {
        let dy = inner_rhs(nm, truth, t, r, u, y);
        for v in [y[1], r.w[1]] {
            x.theta2 = [x.theta2[0].min(v), x.theta2[1].max(v)];
        }
        x.omega = [y[2], y[3], r.dw[0], r.dw[1]]
            .iter()
            .fold(x.omega, |a, v| a.max(v.abs()));
        x.alpha = [dy[2], dy[3], r.ddw[0], r.ddw[1]]
            .iter()
            .fold(x.alpha, |a, v| a.max(v.abs()));
    })
    .map_err(|(t, w)| ExtentError::Stopped(t, w))?;
    Ok(x)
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
/// `truths`. `bound`: the inner loop certificate's state bound
/// ([`super::lmi::GainCertificate::state_bound`], states `δθ, δθ̇` and, when `Ki′ > 0`,
/// `∫δθ`; the certificate has no exponential weight).
pub fn prove(
    nominal: &Nominal<'_>,
    truths: &[ArmParams],
    region: &RegionSpec,
    bound: &DMatrix<f64>,
) -> RegionProof {
    let mut proof = RegionProof {
        holds: false,
        theta2: [f64::INFINITY, f64::NEG_INFINITY],
        omega: 0.0,
        alpha: 0.0,
        error: 0.0,
        deviation: 0.0,
        residual: 0.0,
        margin: f64::INFINITY,
        why_not: None,
    };
    let with_integral = nominal.inner.ki.max() > 0.0;
    if bound.nrows() != if with_integral { 6 } else { 4 } || truths.is_empty() {
        proof.why_not = Some("no verified storage of the inner loop".into());
        return proof;
    }
    for truth in truths {
        one_truth(nominal, truth, region, bound, &mut proof);
    }
    let [lo_r, hi_r] = region.theta2;
    proof.margin = proof
        .margin
        .min((proof.theta2[0] - lo_r).min(hi_r - proof.theta2[1]) / (hi_r - lo_r));
    proof.holds = proof.why_not.is_none() && proof.margin > 0.0;
    proof
}

fn fail(proof: &mut RegionProof, t: f64, what: String) {
    if proof.why_not.is_none() {
        proof.why_not = Some(format!("at t = {t:.4} s: {what}"));
    }
}

fn one_truth(
    nm: &Nominal<'_>,
    truth: &ArmParams,
    region: &RegionSpec,
    bound: &DMatrix<f64>,
    proof: &mut RegionProof,
) {
    let inner = nm.inner;
    let ain = |e: &Vec2, de: &Vec2, ie: &Vec2| {
        inner.kp.component_mul(e) + inner.kd.component_mul(de) + inner.ki.component_mul(ie)
    };
    // The run's step resolves the true inner loop's fastest mode (≈ Kd′ / λ_min(M̃)): ten
    // steps per time constant. The residual measures what it misses; a step too long for the
    // transient leaves a residual too large to prove anything.
    let fast = fastest_mode(truth, inner, region);
    let sub = ((nm.step * fast / 0.1).ceil() as usize).clamp(1, 64);
    // (∫e, e, ė) at every node.
    let mut nodes: Vec<[[f64; 3]; 2]> = Vec::new();
    let run = inner_loop_run(nm, truth, sub, &exact_inputs(nm), |_, y, r, _| {
        nodes.push(std::array::from_fn(|j| {
            [y[4 + j], y[j] - r.w[j], y[2 + j] - r.dw[j]]
        }))
    });
    if let Err((t, why)) = run {
        return fail(proof, t, why);
    }
    let h = nm.step / sub as f64;
    let n = nodes.len() - 1;
    let dist = |t: f64| nm.disturbance_at(t);
    let zt = truth.z.map(Iv::pt);
    let mut energy = 0.0;
    let [lo_r, hi_r] = region.theta2;
    let ain_gain: [f64; 2] = std::array::from_fn(|j| {
        let mut c = DVector::zeros(bound.nrows());
        c[j] = inner.kp[j];
        c[2 + j] = inner.kd[j];
        if bound.nrows() == 6 {
            c[4 + j] = inner.ki[j];
        }
        (c.transpose() * bound * &c)[(0, 0)].max(0.0).sqrt()
    });
    let gain = |i: usize| bound[(i, i)].max(0.0).sqrt();
    for k in 0..n {
        let t0 = k as f64 * h;
        // Five samples of the interpolant, the reference, the residual.
        let mut smp = [[0.0; 5]; 14];
        for (i, tau) in [0.0, 0.25, 0.5, 0.75, 1.0].into_iter().enumerate() {
            let t = t0 + tau * h;
            let Ok(r) = nm.reference.at(t) else {
                return fail(proof, t, "the reference cannot be evaluated".into());
            };
            let zj: [[f64; 4]; 2] =
                std::array::from_fn(|j| quintic_hermite(nodes[k][j], nodes[k + 1][j], h, tau));
            let ie = Vec2::new(zj[0][0], zj[1][0]);
            let e = Vec2::new(zj[0][1], zj[1][1]);
            let de = Vec2::new(zj[0][2], zj[1][2]);
            let dde = Vec2::new(zj[0][3], zj[1][3]);
            let (q, dq, ddq) = (r.w + e, r.dw + de, r.ddw + dde);
            let u = nm.model.inverse_dynamics(&r.w, &r.dw, &r.ddw);
            let d = dist(t);
            let tau_applied = u + Vec2::new(d, d);
            let rho = truth.inverse_dynamics(&q, &dq, &ddq) + ain(&e, &de, &ie) - tau_applied;
            let ai = ain(&e, &de, &ie);
            let vals = [
                r.w[1],
                r.dw[0],
                r.dw[1],
                r.ddw[0],
                r.ddw[1],
                q[1],
                dq[0],
                dq[1],
                rho[0],
                rho[1],
                e[0],
                e[1],
                tau_applied[0] - ai[0],
                tau_applied[1] - ai[1],
            ];
            for (c, v) in smp.iter_mut().zip(vals) {
                c[i] = v;
            }
        }
        let en: [Iv; 14] = std::array::from_fn(|c| enclose(&smp[c]));
        let t1 = t0 + h;
        let rho2 = en[8].sq_sup() + en[9].sq_sup();
        proof.residual = proof.residual.max(en[8].mag()).max(en[9].mag());
        energy += h * rho2;
        let amp = energy.sqrt() * (1.0 + 1e-12);
        let dev = [gain(0) * amp, gain(1) * amp];
        let ddev = [gain(2) * amp, gain(3) * amp];
        proof.deviation = proof.deviation.max(dev[0]).max(dev[1]);
        proof.error = proof
            .error
            .max(en[10].mag() + dev[0])
            .max(en[11].mag() + dev[1]);
        // The model: w = r1.
        let w2 = en[0];
        let th2 = en[5].add(Iv::around(0.0, dev[1]));
        for th in [w2, th2] {
            proof.theta2[0] = proof.theta2[0].min(th.lo);
            proof.theta2[1] = proof.theta2[1].max(th.hi);
            if th.lo < lo_r || th.hi > hi_r {
                fail(
                    proof,
                    t1,
                    format!("θ2 may reach [{:.4}, {:.4}]", th.lo, th.hi),
                );
            }
        }
        let dth: Iv2 = [
            en[6].add(Iv::around(0.0, ddev[0])),
            en[7].add(Iv::around(0.0, ddev[1])),
        ];
        for v in [en[1], en[2], dth[0], dth[1]] {
            proof.omega = proof.omega.max(v.mag());
            proof.margin = proof.margin.min(1.0 - v.mag() / region.omega);
        }
        if proof.omega >= region.omega {
            let m = format!("a joint speed may reach {:.4} rad/s", proof.omega);
            fail(proof, t1, m);
        }
        for v in [en[3], en[4]] {
            proof.alpha = proof.alpha.max(v.mag());
            proof.margin = proof.margin.min(1.0 - v.mag() / region.alpha);
        }
        // The family's acceleration over the box the bound allows.
        let tc = Iv {
            lo: th2.lo.max(0.0),
            hi: th2.hi.min(std::f64::consts::PI),
        };
        let rho_box = [Iv::around(0.0, en[8].mag()), Iv::around(0.0, en[9].mag())];
        let tau: Iv2 = std::array::from_fn(|j| {
            en[12 + j]
                .sub(rho_box[j])
                .add(Iv::around(0.0, ain_gain[j] * amp))
        });
        match forward_dynamics(&zt, tc.cos(), tc.sin(), &dth, &tau) {
            Some(a) => {
                for v in a {
                    proof.alpha = proof.alpha.max(v.mag());
                    proof.margin = proof.margin.min(1.0 - v.mag() / region.alpha);
                }
            }
            None => fail(
                proof,
                t1,
                "the inertia's box holds a singular matrix".into(),
            ),
        }
        if proof.alpha >= region.alpha {
            let m = format!("a joint acceleration may reach {:.4} rad/s²", proof.alpha);
            fail(proof, t1, m);
        }
    }
}
