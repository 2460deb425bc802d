//! The arm's certificate: the incremental (differential) system of the model closed loop
//! `w = T1⁻¹ v` and of the true arm under its inner loop `θ = P̃′ D′ w`, as a
//! [`Descriptor`] for the bounded real lemma ([`certify_gain`]) on a declared region.
//!
//! State `δx = (δw, δẇ, ∫δw, δe, δė, ξ)` with the error `e = θ − w`, `ξ = ∫δe / κ` (12),
//! unknowns `a = (δẅ, δë)`, input `δv`. Along
//! solutions whose `θ2`, `w2` stay in `[θ2_min, θ2_max]`, speeds in `[−ω̄, ω̄]` and
//! accelerations in `[−ᾱ, ᾱ]` (per joint), the variational equations are, exactly,
//!
//! * `M(w) δẅ = δv − Kp δw − Kd δẇ − Ki ∫δw − g_w δw2 − C_w δẇ`,
//! * `M̃(θ) δθ̈ = δv − A′(δw) − A_in(δθ) − g̃_θ δθ2 − C̃_θ δθ̇`,
//!
//! with `g = ∂M/∂q2 q̈ + ∂H/∂q2`, `C = ∂H/∂q̇` (the terms of the model's own variation cancel
//! from the second row, because the true arm is driven by `D′(w) = v − A′(w)`). The second
//! row is used as its difference with the first, in the error `δe = δθ − δw`:
//! `M̃ δë + (M̃ − M) δẅ + A_in(δe) + g̃_θ δθ2 − g_w δw2 + C̃_θ δθ̇ − C_w δẇ = 0` (the same
//! solutions; `δv` and `A1 = A′ + A_in` cancel). The error is much smaller than `δw`, and in
//! these coordinates the SDP can be scaled to see it (an SDP on `(δw, δθ)` loses the small
//! gain in the solver's tolerance: 0.383 found against 0.0146 exact on the linear test). `M` is affine
//! in `cos θ2`: its two extreme values over the θ2 range are the vertices (4, model × true).
//! Every entry of `g` and `C` is bounded on the region —
//! `|g1| ≤ Z2 (3 ᾱ s̄ + 3 ω̄² c̄)`, `|g2| ≤ Z2 (ᾱ s̄ + ω̄² c̄)`, `|C11|, |C21| ≤ 2 Z2 ω̄ s̄`,
//! `|C12| ≤ 4 Z2 ω̄ s̄` with `s̄ = max |sin θ2|`, `c̄ = max |cos θ2|` on the range — and enters as
//! a bounded time-varying scalar (S-procedure). The output is `A′(δθ − δw) = δQ` (the
//! Lipschitz bound `U` of `Q`). The true inner loop alone — the obligation condition (4) rests
//! on — has its own, smaller system ([`inner_loop_descriptor`]).
//!
//! What this proves (docs/check.md): for inputs `va, vb` in a convex set every member of
//! which drives the model and the true arm along trajectories inside the region, from the
//! same initial state, `‖Q va − Q vb‖ ≤ U ‖va − vb‖` in `L2[0, T]` for every `T` (integrate
//! the differential bound along `v_s = vb + s (va − vb)`). That the region holds is proved for
//! the nominal trajectories from the inner loop's storage ([`super::region`]) and confirmed by
//! simulation for every trajectory `check` evaluates.

use super::lmi::{certify_gain, certify_gain_watched, Descriptor, GainCertificate};
use crate::model::arm::ArmParams;
use crate::rcf::arm::A1;
use crate::scenario::RegionSpec;
use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// `(s̄, c̄)`: the largest `|sin θ2|` and `|cos θ2|` on `[lo, hi] ⊂ [0, π]`.
fn sin_cos_max(r: &RegionSpec) -> (f64, f64) {
    let [lo, hi] = r.theta2;
    let s = if lo <= std::f64::consts::FRAC_PI_2 && hi >= std::f64::consts::FRAC_PI_2 {
        1.0
    } else {
        lo.sin().max(hi.sin())
    };
    (s, lo.cos().abs().max(hi.cos().abs()))
}

/// The scale `κ` of the last two states `ξ = ∫δe / κ`: with σ > 0 the marginal mode of ∫δθ
/// (not fed back when Ki′ = 0) needs a storage weight ~ (Ki″)² / 2σ; κ = √(2σ) / Ki″ keeps
/// it O(1).
fn kappa(a1: &A1, inner: &A1, sigma: f64) -> f64 {
    if sigma > 0.0 {
        (2.0 * sigma).sqrt() / (a1.ki - inner.ki).amax().max(1.0)
    } else {
        1.0
    }
}

/// The bounds on the region of the remainder's entries for an arm with `Z2 = z2`, as
/// `(row, column of δq, bound)`: `g1`, `g2` on `δq2`, `C11`, `C12`, `C21` on `δq̇` (module doc).
fn remainder_bounds(z2: f64, region: &RegionSpec) -> [(usize, usize, f64); 5] {
    let (sb, cb) = sin_cos_max(region);
    let (om, al) = (region.omega, region.alpha);
    [
        (0, 1, z2 * (3.0 * al * sb + 3.0 * om * om * cb)),
        (1, 1, z2 * (al * sb + om * om * cb)),
        (0, 2, 2.0 * z2 * om * sb),
        (0, 3, 4.0 * z2 * om * sb),
        (1, 2, 2.0 * z2 * om * sb),
    ]
}

/// The incremental system for the model `model`, the true arm `truth`, the controller `a1`
/// and the inner part `inner` of it, on `region`, in error coordinates (module doc).
pub fn arm_descriptor(
    model: &ArmParams,
    truths: &[ArmParams],
    a1: &A1,
    inner: &A1,
    region: &RegionSpec,
    sigma: f64,
) -> Descriptor {
    let outer = A1 {
        kp: a1.kp - inner.kp,
        kd: a1.kd - inner.kd,
        ki: a1.ki - inner.ki,
    };
    let n = 12;
    let kappa = kappa(a1, inner, sigma);
    let mut s = DMatrix::zeros(n, n);
    for j in 0..2 {
        s[(j, 2 + j)] = 1.0; // d δw = δẇ
        s[(4 + j, j)] = 1.0; // d ∫δw = δw
        s[(6 + j, 8 + j)] = 1.0; // d δe = δė
        s[(10 + j, 6 + j)] = 1.0 / kappa; // d ξ = δe / κ
    }
    let mut t = DMatrix::zeros(n, 4);
    for j in 0..2 {
        t[(2 + j, j)] = 1.0; // d δẇ = δẅ
        t[(8 + j, 2 + j)] = 1.0; // d δė = δë
    }
    let mut c = DMatrix::zeros(2, n);
    for j in 0..2 {
        c[(j, 6 + j)] = outer.kp[j];
        c[(j, 8 + j)] = outer.kd[j];
        c[(j, 10 + j)] = outer.ki[j] * kappa;
    }
    let [lo, hi] = region.theta2;
    let cos_vertices = [lo.cos(), hi.cos()];
    let mut vertices = Vec::new();
    let mut storage = Vec::new();
    // Every true arm given (the vertices of a set of them: the LMI is affine in `M̃`, which
    // is linear in `Z̃`) × the two postures of each arm; a storage per true arm (the true arm
    // is constant, the postures vary in time), so that the storage is affine in `Z̃` over
    // the hull ([`Descriptor::storage`]).
    for (ti, truth) in truths.iter().enumerate() {
        for &cw in &cos_vertices {
            for &ct in &cos_vertices {
                let mut g = DMatrix::zeros(4, n + 4 + 2);
                let m = model.mass_matrix_cos(cw);
                let mt = truth.mass_matrix_cos(ct);
                for j in 0..2 {
                    for k in 0..2 {
                        // model row: −M δẅ; error row (true − model): −M̃ δë − (M̃ − M) δẅ
                        g[(j, n + k)] = -m[(j, k)];
                        g[(2 + j, n + 2 + k)] = -mt[(j, k)];
                        g[(2 + j, n + k)] = m[(j, k)] - mt[(j, k)];
                    }
                    g[(j, j)] = -a1.kp[j];
                    g[(j, 2 + j)] = -a1.kd[j];
                    g[(j, 4 + j)] = -a1.ki[j];
                    g[(j, n + 4 + j)] = 1.0;
                    // A′ + A_in = A1 cancels on δw: only A_in(δe) is left (∫δe = κ ξ).
                    g[(2 + j, 6 + j)] = -inner.kp[j];
                    g[(2 + j, 8 + j)] = -inner.kd[j];
                    g[(2 + j, 10 + j)] = -inner.ki[j] * kappa;
                }
                vertices.push(g);
                storage.push(ti);
            }
        }
    }
    let mut uncertain = Vec::new();
    // The true arm's bounds: the largest `Z̃2` of the set (every bound is proportional to it).
    let z2_truth = truths.iter().map(|t| t.z[1].abs()).fold(0.0, f64::max);
    for (is_truth, z2) in [(false, model.z[1]), (true, z2_truth)] {
        for (r, col, b) in remainder_bounds(z2, region) {
            if b > 0.0 {
                let mut l = DVector::zeros(4);
                let mut rr = DVector::zeros(n);
                rr[col] = 1.0;
                if is_truth {
                    // −g̃ δθ, δθ = δw + δe, in the error row only
                    l[2 + r] = -1.0;
                    rr[6 + col] = 1.0;
                } else {
                    // −g δw in the model row, +g δw in the error row (true − model)
                    l[r] = -1.0;
                    l[2 + r] = 1.0;
                }
                uncertain.push((l, rr, b));
            }
        }
    }
    // The SDP's conditioning (not its answer): a speed is ~ω0 times a position, an integral
    // ~1/ω0, an acceleration ~ω0², with ω0 the model loop's natural frequency √(Kp / m).
    let m_mid = model.mass_matrix_cos(0.5 * (cos_vertices[0] + cos_vertices[1]));
    let w0 = (a1.kp.amax() / (0.5 * m_mid.trace()).max(1e-12))
        .sqrt()
        .max(1.0);
    let mut x_scale = vec![1.0; n];
    for j in 0..2 {
        x_scale[2 + j] = w0;
        x_scale[4 + j] = 1.0 / w0;
        x_scale[8 + j] = w0;
        x_scale[10 + j] = 1.0 / (w0 * kappa);
    }
    Descriptor {
        s,
        t,
        c,
        vertices,
        uncertain,
        storage,
        nv: 2,
        sigma,
        x_scale,
        a_scale: vec![w0 * w0; 4],
    }
}

/// Why the true inner loop cannot be certified, found before the LMI ([`inner_loop_refusal`]).
/// Written (and shown) as its message.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum InnerLoopRefusal {
    /// A joint's gains make `λ s² + Kd′ s + Kp′ (+ Ki′/s)` not Hurwitz for any `λ > 0`
    /// (`Kd′ ≤ 0`, a negative gain, or `Ki′ > 0` with `Kp′ = 0`).
    #[error(
        "the true inner loop is not stable: inner gains Kp′ = {kp}, Kd′ = {kd}, Ki′ = {ki} \
         (joint {joint}) — λ s² + Kd′ s + Kp′ (+ Ki′/s) is not Hurwitz"
    )]
    Gains {
        /// The joint (1 or 2).
        joint: usize,
        /// Its `Kp′`.
        kp: f64,
        /// Its `Kd′`.
        kd: f64,
        /// Its `Ki′`.
        ki: f64,
    },
    /// At a posture of the region, the joint's frozen loop fails Routh–Hurwitz:
    /// `Kd′ Kp′ ≤ λ_max(M̃(θ2)) Ki′`.
    #[error(
        "the true inner loop is not stable at θ2 = {theta2:.3} rad: \
         Kd′ Kp′ = {} ≤ λ_max(M̃) Ki′ = {}",
        .kd * .kp,
        .lambda_max * .ki
    )]
    Posture {
        /// The joint (1 or 2).
        joint: usize,
        /// The posture (rad).
        theta2: f64,
        /// Its `Kp′`.
        kp: f64,
        /// Its `Kd′`.
        kd: f64,
        /// Its `Ki′`.
        ki: f64,
        /// `λ_max(M̃)` at `θ2` (kg·m²).
        lambda_max: f64,
    },
}

impl serde::Serialize for InnerLoopRefusal {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

/// Why the true inner loop cannot be certified, found before the LMI: frozen at any posture
/// of the region, `M̃ s² + Kd′ s + Kp′` (with `+ Ki′/s`) must be Hurwitz for every eigenvalue
/// of `M̃` — a necessary condition (Routh-Hurwitz, exact for the frozen linearisation).
pub fn inner_loop_refusal(
    truth: &ArmParams,
    inner: &A1,
    region: &RegionSpec,
) -> Option<InnerLoopRefusal> {
    for j in 0..2 {
        let (kp, kd, ki) = (inner.kp[j], inner.kd[j], inner.ki[j]);
        if kd <= 0.0 || kp < 0.0 || ki < 0.0 || (kp == 0.0 && ki > 0.0) {
            return Some(InnerLoopRefusal::Gains {
                joint: j + 1,
                kp,
                kd,
                ki,
            });
        }
        if ki > 0.0 {
            let [lo, hi] = region.theta2;
            for k in 0..=64 {
                let th = lo + (hi - lo) * k as f64 / 64.0;
                let lam = SymmetricEigen::new(truth.mass_matrix_cos(th.cos()))
                    .eigenvalues
                    .max();
                if kd * kp <= lam * ki {
                    return Some(InnerLoopRefusal::Posture {
                        joint: j + 1,
                        theta2: th,
                        kp,
                        kd,
                        ki,
                        lambda_max: lam,
                    });
                }
            }
        }
    }
    None
}

/// Bounds `Q`'s incremental L2 gain (its Lipschitz norm) on the region (see the module doc), for
/// every true arm in the convex hull of `truths` (one storage function for all of them).
pub fn certify(
    model: &ArmParams,
    truths: &[ArmParams],
    a1: &A1,
    inner: &A1,
    region: &RegionSpec,
    sigma: f64,
) -> GainCertificate {
    certify_gain(&arm_descriptor(model, truths, a1, inner, region, sigma))
}

/// [`certify`] within the time `watch` leaves ([`super::CheckWatch`]).
pub fn certify_watched(
    model: &ArmParams,
    truths: &[ArmParams],
    a1: &A1,
    inner: &A1,
    region: &RegionSpec,
    sigma: f64,
    watch: &dyn super::CheckWatch,
) -> GainCertificate {
    certify_gain_watched(
        &arm_descriptor(model, truths, a1, inner, region, sigma),
        watch,
    )
}

/// The true inner loop alone, for the arms in the hull of `truths`: the variational system of
/// `M̃(θ) θ̈ + H̃(θ, θ̇) + A_in(θ − r) = τ(t) + f` for a fixed reference `r` and torque `τ`,
/// `M̃ δθ̈ + g̃ δθ2 + C̃ δθ̇ + A_in(δθ) = δf`, state `(δθ, δθ̇, ∫δθ)` (the integral only when
/// `Ki′ > 0`), output `δθ`. A bound `γ` is its incremental L2 gain from an added torque `f`:
/// the true inner loop's incremental stability (contraction) on the region, the obligation
/// condition (4) rests on; its storage bounds the state pointwise ([`super::region`]).
pub fn inner_loop_descriptor(truths: &[ArmParams], inner: &A1, region: &RegionSpec) -> Descriptor {
    decaying_inner_loop_descriptor(truths, inner, region, 0.0)
}

/// [`inner_loop_descriptor`] with a storage that decays at rate `decay` = `α ≥ 0` (1/s): the
/// lemma on `e^{αt}`-weighted signals (`σ = −α`), so that `V̇ ≤ −2αV + γ²|δf|² − |δθ|²` and the
/// state bound holds with `E(t) = ∫₀ᵗ e^{−2α(t−s)} |δf(s)|² ds`.
fn decaying_inner_loop_descriptor(
    truths: &[ArmParams],
    inner: &A1,
    region: &RegionSpec,
    decay: f64,
) -> Descriptor {
    let with_integral = inner.ki.max() > 0.0;
    let n = if with_integral { 6 } else { 4 };
    let mut s = DMatrix::zeros(n, n);
    let mut t = DMatrix::zeros(n, 2);
    let mut c = DMatrix::zeros(2, n);
    for j in 0..2 {
        s[(j, 2 + j)] = 1.0; // d δθ = δθ̇
        t[(2 + j, j)] = 1.0; // d δθ̇ = δθ̈
        if with_integral {
            s[(4 + j, j)] = 1.0; // d ∫δθ = δθ
        }
        c[(j, j)] = 1.0;
    }
    let [lo, hi] = region.theta2;
    let mut vertices = Vec::new();
    for truth in truths {
        for ct in [lo.cos(), hi.cos()] {
            let mt = truth.mass_matrix_cos(ct);
            let mut g = DMatrix::zeros(2, n + 2 + 2);
            for j in 0..2 {
                for k in 0..2 {
                    g[(j, n + k)] = -mt[(j, k)];
                }
                g[(j, j)] = -inner.kp[j];
                g[(j, 2 + j)] = -inner.kd[j];
                if with_integral {
                    g[(j, 4 + j)] = -inner.ki[j];
                }
                g[(j, n + 2 + j)] = 1.0;
            }
            vertices.push(g);
        }
    }
    let z2 = truths.iter().map(|t| t.z[1].abs()).fold(0.0, f64::max);
    let mut uncertain = Vec::new();
    for (r, col, b) in remainder_bounds(z2, region) {
        if b > 0.0 {
            let mut l = DVector::zeros(2);
            l[r] = -1.0;
            let mut rr = DVector::zeros(n);
            rr[col] = 1.0;
            uncertain.push((l, rr, b));
        }
    }
    // Conditioning only (see `arm_descriptor`): ω0 = √(Kp′ / m).
    let m_mid = truths
        .iter()
        .map(|t| t.mass_matrix_cos(0.5 * (lo.cos() + hi.cos())).trace() * 0.5)
        .fold(0.0, f64::max);
    let w0 = (inner.kp.amax() / m_mid.max(1e-12)).sqrt().max(1.0);
    let mut x_scale = vec![1.0; n];
    for j in 0..2 {
        x_scale[2 + j] = w0;
        if with_integral {
            x_scale[4 + j] = 1.0 / w0;
        }
    }
    Descriptor {
        s,
        t,
        c,
        vertices,
        uncertain,
        storage: Vec::new(),
        nv: 2,
        sigma: -decay,
        x_scale,
        a_scale: vec![w0 * w0; 2],
    }
}

/// [`certify_gain`] of [`inner_loop_descriptor`].
pub fn certify_inner_loop(
    truths: &[ArmParams],
    inner: &A1,
    region: &RegionSpec,
) -> GainCertificate {
    certify_gain(&inner_loop_descriptor(truths, inner, region))
}

/// [`certify_inner_loop`] within the time `watch` leaves ([`super::CheckWatch`]).
pub fn certify_inner_loop_watched(
    truths: &[ArmParams],
    inner: &A1,
    region: &RegionSpec,
    watch: &dyn super::CheckWatch,
) -> GainCertificate {
    certify_gain_watched(&inner_loop_descriptor(truths, inner, region), watch)
}

/// The fractions of the inner loop's slowest rate ([`slowest_rate`]) tried as the decay rate of
/// its storage, largest first ([`certify_inner_loop_decaying`]).
pub const DECAY_FRACTIONS: [f64; 2] = [0.4, 0.2];

/// How much larger than the non-decaying storage's gain a decaying one's may be and still be
/// taken: near the start, where nothing has decayed yet, its bound is that much wider.
pub const DECAY_GAIN_RATIO: f64 = 2.0;

/// The slowest decay rate (1/s) of the inner loop's frozen linearisation in the limit of no
/// inertia, per joint `Kd′ s² + Kp′ s + Ki′` (or `Kd′ s + Kp′` without an integral), the least
/// `|Re s|` over the joints; 0 when a joint has no restoring gain.
pub fn slowest_rate(inner: &A1) -> f64 {
    (0..2)
        .map(|j| {
            let (kp, kd, ki) = (inner.kp[j], inner.kd[j], inner.ki[j]);
            if kd <= 0.0 {
                0.0
            } else if ki > 0.0 {
                let disc = kp * kp - 4.0 * kd * ki;
                if disc < 0.0 {
                    kp / (2.0 * kd)
                } else {
                    (kp - disc.sqrt()) / (2.0 * kd)
                }
            } else {
                kp.max(0.0) / kd
            }
        })
        .fold(f64::INFINITY, f64::min)
        .max(0.0)
}

/// The inner loop's storage for the region proof, with a decay rate where one pays: the
/// non-decaying certificate, then the rates [`DECAY_FRACTIONS`] × [`slowest_rate`] largest
/// first; the first that verifies with a gain at most [`DECAY_GAIN_RATIO`] times the
/// non-decaying one's is taken (a storage that forgets the start's transient: on a cell of the
/// paper's box 0.3 wide, with α = 1 /s, the region between its vertices closes in 8 cells
/// instead of 71, 23 s instead of 74 s). Returns the certificate
/// and its decay rate `α` (0: the non-decaying one, also when it alone verifies).
pub fn certify_inner_loop_decaying(
    truths: &[ArmParams],
    inner: &A1,
    region: &RegionSpec,
    watch: &dyn super::CheckWatch,
) -> (GainCertificate, f64) {
    let plain = certify_inner_loop_watched(truths, inner, region, watch);
    let Some(g0) = plain.gamma else {
        return (plain, 0.0);
    };
    let rate = slowest_rate(inner);
    for f in DECAY_FRACTIONS {
        let alpha = f * rate;
        if alpha <= 0.0 {
            break;
        }
        let c = certify_gain_watched(
            &decaying_inner_loop_descriptor(truths, inner, region, alpha),
            watch,
        );
        if c.gamma.is_some_and(|g| g <= DECAY_GAIN_RATIO * g0) {
            let iterations = plain.iterations + c.iterations;
            return (GainCertificate { iterations, ..c }, alpha);
        }
    }
    (plain, 0.0)
}

/// Whether `p` lies in the convex hull of `vertices` (to 1e-9 in δ): the linear program
/// `Σ λ_i v_i = p, Σ λ_i = 1, λ ≥ 0`, feasible or not (Clarabel).
pub fn in_hull(vertices: &[[f64; 3]], p: &[f64; 3]) -> bool {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    if vertices.iter().any(|v| v == p) {
        return true;
    }
    let k = vertices.len();
    if k == 0 {
        return false;
    }
    // Rows: the 3 coordinates and Σλ = 1 (zero cone), then −λ ≤ 0 (non-negative cone).
    let (mut colptr, mut rowval, mut nzval) = (vec![0], Vec::new(), Vec::new());
    for (j, v) in vertices.iter().enumerate() {
        for (i, &vi) in v.iter().enumerate() {
            if vi != 0.0 {
                rowval.push(i);
                nzval.push(vi);
            }
        }
        rowval.push(3);
        nzval.push(1.0);
        rowval.push(4 + j);
        nzval.push(-1.0);
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(4 + k, k, colptr, rowval, nzval);
    let pm = CscMatrix::zeros((k, k));
    let mut b = vec![p[0], p[1], p[2], 1.0];
    b.extend(std::iter::repeat_n(0.0, k));
    let cones = [
        SupportedConeT::ZeroConeT(4),
        SupportedConeT::NonnegativeConeT(k),
    ];
    let Ok(settings) = DefaultSettingsBuilder::default().verbose(false).build() else {
        return false;
    };
    let Ok(mut solver) = DefaultSolver::new(&pm, &vec![0.0; k], &a, &b, &cones, settings) else {
        return false;
    };
    solver.solve();
    if !matches!(
        solver.solution.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    ) {
        return false;
    }
    // The solver's point, checked: λ ≥ 0 (clipped), Σ λ v within 1e-9 of p.
    let lam: Vec<f64> = solver.solution.x.iter().map(|l| l.max(0.0)).collect();
    let sum: f64 = lam.iter().sum();
    if sum <= 0.0 {
        return false;
    }
    (0..3).all(|i| {
        let x: f64 = vertices
            .iter()
            .zip(&lam)
            .map(|(v, l)| v[i] * l)
            .sum::<f64>()
            / sum;
        (x - p[i]).abs() <= 1e-9
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_refusal_is_written_as_its_sentence() {
        let g = InnerLoopRefusal::Gains {
            joint: 2,
            kp: 400.0,
            kd: -10.0,
            ki: 0.0,
        };
        assert_eq!(
            serde_json::to_value(g).unwrap(),
            "the true inner loop is not stable: inner gains Kp′ = 400, Kd′ = -10, Ki′ = 0 \
             (joint 2) — λ s² + Kd′ s + Kp′ (+ Ki′/s) is not Hurwitz"
        );
        let p = InnerLoopRefusal::Posture {
            joint: 1,
            theta2: 1.23456,
            kp: 2.0,
            kd: 3.0,
            ki: 4.0,
            lambda_max: 5.0,
        };
        assert_eq!(
            p.to_string(),
            "the true inner loop is not stable at θ2 = 1.235 rad: Kd′ Kp′ = 6 ≤ λ_max(M̃) Ki′ = 20"
        );
    }
}
