//! Linear matrix inequalities solved on Clarabel's semidefinite cone, and the bounded real
//! lemma for a descriptor system with polytopic and norm-bounded uncertainty.
//!
//! An [`Sdp`] is `minimise cᵀx` subject to `F_l(x) = F_l0 + Σ_i x_i F_li ⪯ 0` for each LMI
//! `l` and `x_i ≥ 0` for the listed variables. Clarabel solves `A x + s = b`, `s ∈ K`; the
//! LMI is `s = svec(−F(x))` in the PSD triangle cone (upper triangle by columns, off-diagonal
//! entries scaled by √2). An infeasible problem is a [`SolverStatus`], not an error; a
//! certificate keeps it as an [`SdpStatus`] (the same variants, serializable).
//!
//! [`certify_gain`] is the bounded real lemma used by the arm's certificate: see its doc.

use super::{CheckWatch, Unwatched};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

/// Clarabel's [`SolverStatus`], mirrored variant for variant so that a certificate can be
/// serialized: written (and shown) as the variant's name, `Solved`, `PrimalInfeasible`, ….
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SdpStatus {
    /// The solver has not run.
    Unsolved,
    /// A solution.
    Solved,
    /// Primal infeasible (the solution is a certificate of it).
    PrimalInfeasible,
    /// Dual infeasible (the solution is a certificate of it).
    DualInfeasible,
    /// A solution of reduced accuracy.
    AlmostSolved,
    /// Primal infeasible, to reduced accuracy.
    AlmostPrimalInfeasible,
    /// Dual infeasible, to reduced accuracy.
    AlmostDualInfeasible,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The time limit was reached first (a budget stopped the solve).
    MaxTime,
    /// A numerical error.
    NumericalError,
    /// No progress.
    InsufficientProgress,
    /// Stopped by a callback.
    CallbackTerminated,
}

impl From<SolverStatus> for SdpStatus {
    fn from(s: SolverStatus) -> SdpStatus {
        match s {
            SolverStatus::Unsolved => SdpStatus::Unsolved,
            SolverStatus::Solved => SdpStatus::Solved,
            SolverStatus::PrimalInfeasible => SdpStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible => SdpStatus::DualInfeasible,
            SolverStatus::AlmostSolved => SdpStatus::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible => SdpStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible => SdpStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations => SdpStatus::MaxIterations,
            SolverStatus::MaxTime => SdpStatus::MaxTime,
            SolverStatus::NumericalError => SdpStatus::NumericalError,
            SolverStatus::InsufficientProgress => SdpStatus::InsufficientProgress,
            SolverStatus::CallbackTerminated => SdpStatus::CallbackTerminated,
        }
    }
}

impl std::fmt::Display for SdpStatus {
    /// The variant's name, as Clarabel's `Debug` writes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        std::fmt::Debug::fmt(self, f)
    }
}

/// `F(x) = f0 + Σ x_i f[i]`, symmetric, constrained `⪯ 0`.
#[derive(Debug, Clone)]
pub struct Lmi {
    /// The constant part.
    pub f0: DMatrix<f64>,
    /// One coefficient per variable (all the same size as `f0`).
    pub f: Vec<DMatrix<f64>>,
}

impl Lmi {
    /// `F(x)`.
    pub fn at(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = self.f0.clone();
        for (fi, xi) in self.f.iter().zip(x) {
            if *xi != 0.0 {
                m += fi * *xi;
            }
        }
        m
    }
}

// With the `openblas` feature: OpenBLAS's own threads (Debian's default build is the pthread
// one) spin in `sched_yield` beside rayon's workers on the small dense blocks of the PSD cone:
// `check` on the default scenario took 19.8 s wall / 31 s CPU with them, 12.9 s / 19.8 s with
// one. The SDPs are already solved side by side on rayon's pool, so OpenBLAS runs serial in
// every caller. (The default backend, armhand-lapack, is serial already.)
#[cfg(feature = "openblas")]
extern "C" {
    fn openblas_set_num_threads(num_threads: std::os::raw::c_int);
}

#[cfg(feature = "openblas")]
fn serial_blas() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    // SAFETY: OpenBLAS's documented setter, linked by `openblas-src`; it only stores the
    // thread count, and `Once` makes it run before any solve and never concurrently with one.
    ONCE.call_once(|| unsafe { openblas_set_num_threads(1) });
}

#[cfg(not(feature = "openblas"))]
fn serial_blas() {}

/// A semidefinite program in the form above.
#[derive(Debug, Clone)]
pub struct Sdp {
    /// The objective `c` (one entry per variable).
    pub c: Vec<f64>,
    /// The LMIs `F_l(x) ⪯ 0`.
    pub lmis: Vec<Lmi>,
    /// Variables constrained `≥ 0`.
    pub nonneg: Vec<usize>,
    /// A small quadratic regularisation `Σ w_i x_i² / 2` added to the objective (variables
    /// the constraints leave undetermined make the interior-point KKT system singular).
    pub reg: Vec<(usize, f64)>,
}

/// What the solver returned.
#[derive(Debug, Clone)]
pub struct SdpSolution {
    /// Clarabel's status.
    pub status: SolverStatus,
    /// The primal solution.
    pub x: Vec<f64>,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl Sdp {
    /// Solves with Clarabel's defaults (quiet).
    pub fn solve(&self) -> SdpSolution {
        self.solve_within(None)
    }

    /// [`Sdp::solve`] stopped after `seconds` (Clarabel's time limit; status `MaxTime`),
    /// and not started when `seconds ≤ 0`.
    pub fn solve_within(&self, seconds: Option<f64>) -> SdpSolution {
        self.solve_ordered(seconds, None)
    }

    /// [`Sdp::solve_within`]; `apart` overrides whether [`structural_zeros`] keep the cones
    /// apart in the factorization (by default: above [`MERGED_FRONT_ROWS`] LMI rows).
    fn solve_ordered(&self, seconds: Option<f64>, apart: Option<bool>) -> SdpSolution {
        if seconds.is_some_and(|s| s <= 0.0) {
            return SdpSolution {
                status: SolverStatus::MaxTime,
                x: vec![0.0; self.c.len()],
                iterations: 0,
            };
        }
        serial_blas();
        let n = self.c.len();
        // Column-wise triplets of A; rows: each LMI's svec, then the non-negative variables.
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut row = 0;
        let r2 = std::f64::consts::SQRT_2;
        for l in &self.lmis {
            let d = l.f0.nrows();
            let mut k = row;
            for j in 0..d {
                for i in 0..=j {
                    let sc = if i == j { 1.0 } else { r2 };
                    b.push(-l.f0[(i, j)] * sc);
                    for (v, fv) in l.f.iter().enumerate() {
                        let a = fv[(i, j)] * sc;
                        if a != 0.0 {
                            cols[v].push((k, a));
                        }
                    }
                    k += 1;
                }
            }
            row = k;
            cones.push(SupportedConeT::PSDTriangleConeT(d));
        }
        if !self.nonneg.is_empty() {
            for &v in &self.nonneg {
                cols[v].push((row, -1.0));
                b.push(0.0);
                row += 1;
            }
            cones.push(SupportedConeT::NonnegativeConeT(self.nonneg.len()));
        }
        let cone_rows = row - self.nonneg.len();
        if apart.unwrap_or(cone_rows > MERGED_FRONT_ROWS) {
            structural_zeros(&mut cols, cone_rows, n + row);
        }
        let mut colptr = vec![0];
        let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
        for c in &mut cols {
            c.sort_by_key(|e| e.0);
            for &(r, a) in c.iter() {
                rowval.push(r);
                nzval.push(a);
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(row, n, colptr, rowval, nzval);
        let mut reg = self.reg.clone();
        reg.sort_by_key(|r| r.0);
        let mut pcol = vec![0];
        let (mut prow, mut pval) = (Vec::new(), Vec::new());
        let mut it = reg.iter().peekable();
        for j in 0..n {
            while let Some(&&(i, w)) = it.peek() {
                if i != j {
                    break;
                }
                prow.push(j);
                pval.push(w);
                it.next();
            }
            pcol.push(prow.len());
        }
        let p = CscMatrix::new(n, n, pcol, prow, pval);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(200)
            .tol_gap_abs(1e-8)
            .tol_gap_rel(1e-8)
            .tol_feas(1e-8)
            // faer's supernodal LDLᵀ: the PSD cones make the KKT system's blocks dense, where
            // QDLDL (the default) is 8× slower on the arm's certificate (measured).
            .direct_solve_method("faer".to_string())
            // One thread: the solves run in parallel on rayon's pool instead, and a serial
            // factorization keeps the result the same bytes on any machine.
            .max_threads(1)
            .time_limit(seconds.unwrap_or(f64::INFINITY))
            .build()
            .expect("Clarabel's default settings are valid");
        match DefaultSolver::new(&p, &self.c, &a, &b, &cones, settings) {
            Ok(mut solver) => {
                solver.solve();
                SdpSolution {
                    status: solver.solution.status,
                    x: solver.solution.x.clone(),
                    iterations: solver.solution.iterations,
                }
            }
            // Dimensions are consistent by construction; report rather than panic.
            Err(_) => SdpSolution {
                status: SolverStatus::NumericalError,
                x: vec![0.0; n],
                iterations: 0,
            },
        }
    }
}

/// Above this many LMI rows (svec entries), [`structural_zeros`] keeps the cones apart in the
/// factorization. Below it the merged front is cheap (one arm's bound on `Q`: 4 cones, 1,624
/// rows, 0.2 s an iteration), and the single-arm certificate keeps the committed figures of
/// `check --json` (tests/fixtures/check-paper.json).
const MERGED_FRONT_ROWS: usize = 2048;

/// Explicit zeros in every variable's column of `A`, spread over the `cone_rows` LMI rows,
/// up to the degree at which AMD (Clarabel's fill-reducing ordering of the KKT system, `kkt`
/// rows) counts a node as dense: `15 √kkt` (AMD's default `10 √n`, which Clarabel scales by
/// 1.5). AMD orders dense nodes last.
///
/// Why: a PSD cone's barrier Hessian is a dense block of its svec size (406 rows for the
/// arm's 28 × 28 LMI), while a variable the LMIs share (the storage, the multiplier, `γ²`)
/// touches a few dozen rows of each. AMD, by least degree, eliminates such a variable first,
/// and the fill of that joins every cone into one dense front: a cell of the cover (4 arms,
/// 16 cones, 6,496 rows) factored as one 6,500-row block, 5.8 s an iteration (profiled: 70 %
/// in faer's supernodal LDLᵀ). With the variables ordered after the cones, each cone's block
/// is factored on its own and only the variables' Schur complement is dense: 0.45 s an
/// iteration on the same SDP (`cargo bench --bench check`, docs/check.md). The zeros are
/// values, not constraints: the program is the same; only the pivot order changes, and with
/// it the round-off.
fn structural_zeros(cols: &mut [Vec<(usize, f64)>], cone_rows: usize, kkt: usize) {
    let target = (15.0 * (kkt as f64).sqrt()).ceil() as usize + 8;
    let mut present = vec![false; cone_rows];
    for c in cols.iter_mut() {
        if c.len() >= target {
            continue;
        }
        c.iter()
            .filter(|e| e.0 < cone_rows)
            .for_each(|e| present[e.0] = true);
        let need = (target - c.len()).min(cone_rows);
        let stride = (cone_rows / (need + c.len()).max(1)).max(1);
        let (mut r, mut added) = (0, 0);
        // Every `stride`-th row, then (if those were taken) the rest in order.
        for pass in 0..2 {
            while added < need && r < cone_rows {
                if !present[r] {
                    present[r] = true;
                    c.push((r, 0.0));
                    added += 1;
                }
                r += if pass == 0 { stride } else { 1 };
            }
            r = 0;
        }
        c.iter()
            .filter(|e| e.0 < cone_rows)
            .for_each(|e| present[e.0] = false);
    }
}

/// An incremental (differential) system in descriptor form, for [`certify_gain`]:
///
/// * `δẋ = S δx + T a` — the kinematic rows, with `a` the unknowns of the dynamic rows
///   (accelerations);
/// * `G_v [δx; a; δv] + Σ_k l_k q_k = 0`, `q_k = ρ_k r_kᵀ δx`, `|ρ_k(t)| ≤ b_k` — the dynamic
///   rows, `G` affine in the scheduling parameters, given at the vertices `v` of their box,
///   and rank-one time-varying terms bounded in magnitude;
/// * `z = C δx` — the output.
#[derive(Debug, Clone)]
pub struct Descriptor {
    /// `S` (n × n).
    pub s: DMatrix<f64>,
    /// `T` (n × na).
    pub t: DMatrix<f64>,
    /// `C` (p × n).
    pub c: DMatrix<f64>,
    /// `G_v` at each vertex (nr × (n + na + nv)).
    pub vertices: Vec<DMatrix<f64>>,
    /// `(l_k, r_k, b_k)`: `l_k` (nr), `r_k` (n), bound `b_k ≥ 0`.
    pub uncertain: Vec<(DVector<f64>, DVector<f64>, f64)>,
    /// The storage each vertex uses (one entry per vertex; vertices with the same value share
    /// one storage `P_g` and one set of S-procedure multipliers `τ_g`); empty (or of another
    /// length): one storage for all. A storage per group is sound when the groups are the
    /// vertices of *constant* parameters and each group lists the vertices of the
    /// time-varying ones: the system at constant weights `α` and time-varying postures is
    /// `G(t) = Σ_g α_g G_g(t)`, `G_g(t)` in the hull of group `g`'s vertices. Then the storage
    /// `Σ_g α_g P_g` — affine in the constant parameters, constant in time — proves the bound
    /// there, with the multipliers `Σ_g α_g τ_g ≥ 0` and the common Finsler multiplier `X`
    /// (the vertex LMIs averaged with the weights are the LMI at that point: it is affine in
    /// `(P, τ)` and, for fixed `(P, τ, X)`, in `G`).
    pub storage: Vec<usize>,
    /// Input dimension `nv`.
    pub nv: usize,
    /// Exponential weight `σ ≥ 0` (1/s): the lemma is applied to `e^{−σt}`-weighted signals,
    /// `δẋ_σ = (S − σ I) δx_σ + T a_σ` with the same dynamic rows; on `[0, T]` it gives
    /// `‖z‖ ≤ e^{σT} γ ‖δv‖`. A marginal mode (an integrator the loop does not feed back)
    /// needs `σ > 0`.
    pub sigma: f64,
    /// Typical magnitude of each state per unit of the first (e.g. `ω0` for a speed, `1/ω0`
    /// for an integral), `n` entries; empty for all ones. Only the conditioning of the SDP
    /// depends on it: it is rounded to powers of two, so that the scaled system is the same
    /// system exactly in floating point, and the certificate is verified on it.
    pub x_scale: Vec<f64>,
    /// The same for the unknowns `a` (`na` entries, e.g. `ω0²` for accelerations).
    pub a_scale: Vec<f64>,
}

/// The result of [`certify_gain`].
#[derive(Debug, Clone)]
pub struct GainCertificate {
    /// Clarabel's status of the solve whose point was verified (or of the last one).
    pub status: SdpStatus,
    /// Interior-point iterations, all solves together.
    pub iterations: u32,
    /// The certified gain `γ`, only when the returned point passed the independent check.
    pub gamma: Option<f64>,
    /// The solver's optimum `γ` (not verified; for reporting).
    pub gamma_solver: Option<f64>,
    /// `−max_v λ_max(LMI_v)` at the verified point, relative to the LMIs' magnitude (positive:
    /// every vertex LMI holds strictly, by more than the floating-point error bound).
    pub margin: f64,
    /// `λ_min(P)` of the storage function `V = δxᵀ P δx` (scaled coordinates; the least over
    /// the storage groups).
    pub p_min: f64,
    /// `λ_max(P)` (the largest over the groups).
    pub p_max: f64,
    /// `W` (n × n, original coordinates) with `(cᵀ δx(t))² ≤ cᵀ W c · E(t)` for every
    /// functional `c`, `E(t) = ∫₀ᵗ e^{2σ(t−s)} |δv(s)|² ds`, from `δx(0) = 0`: the storage
    /// bounds the state pointwise (`V̇ ≤ 2σ V + γ² |δv|²`, so `V(t) ≤ γ² E(t)`, and
    /// `(cᵀ x)² ≤ V cᵀ P⁻¹ c`); `W = γ² P⁻¹` in these coordinates (`γ² Σ_g P_g⁻¹` with storage
    /// groups, which bounds every storage of the hull), from the eigenvalues of `P`
    /// less a bound on their floating-point error (empty without a verified point).
    pub state_bound: DMatrix<f64>,
}

/// The nearest power of two (exact scaling in floating point).
fn pow2(x: f64) -> f64 {
    if x.is_finite() && x > 0.0 {
        2f64.powi(x.log2().round().clamp(-200.0, 200.0) as i32)
    } else {
        1.0
    }
}

/// The descriptor in scaled coordinates `δx = D x̃`, `a = D_a ã`, `z = c0 z̃`,
/// dynamic rows multiplied by powers of two: every factor is a power of two, so every entry
/// is the original's exactly, and a certificate `γ̃` of the scaled system is `γ = γ̃ c0`
/// of the original (`V = x̃ᵀ P̃ x̃ = δxᵀ D⁻¹ P̃ D⁻¹ δx`).
fn scaled(d: &Descriptor, c_unscaled: bool) -> (Descriptor, f64) {
    let n = d.s.nrows();
    let na = d.t.ncols();
    let xs: Vec<f64> = (0..n)
        .map(|i| pow2(d.x_scale.get(i).copied().unwrap_or(1.0)))
        .collect();
    let az: Vec<f64> = (0..na)
        .map(|i| pow2(d.a_scale.get(i).copied().unwrap_or(1.0)))
        .collect();
    let s = DMatrix::from_fn(n, n, |i, j| d.s[(i, j)] * xs[j] / xs[i]);
    let t = DMatrix::from_fn(n, na, |i, k| d.t[(i, k)] * az[k] / xs[i]);
    let cd = DMatrix::from_fn(d.c.nrows(), n, |p, j| d.c[(p, j)] * xs[j]);
    let c0 = pow2(if c_unscaled { d.c.amax() } else { cd.amax() }.max(1e-300));
    let c = cd / c0;
    let col = |j: usize| {
        if j < n {
            xs[j]
        } else if j < n + na {
            az[j - n]
        } else {
            1.0
        }
    };
    let mut vertices: Vec<DMatrix<f64>> = d
        .vertices
        .iter()
        .map(|g| DMatrix::from_fn(g.nrows(), g.ncols(), |r, j| g[(r, j)] * col(j)))
        .collect();
    let nr = vertices.first().map_or(0, |g| g.nrows());
    let rs: Vec<f64> = (0..nr)
        .map(|r| {
            let m = vertices
                .iter()
                .flat_map(|g| {
                    g.row(r)
                        .iter()
                        .take(n + na)
                        .map(|x| x.abs())
                        .collect::<Vec<_>>()
                })
                .fold(0.0, f64::max);
            pow2(1.0 / m)
        })
        .collect();
    for g in &mut vertices {
        for (r, f) in rs.iter().enumerate() {
            g.row_mut(r).scale_mut(*f);
        }
    }
    let uncertain = d
        .uncertain
        .iter()
        .map(|(l, r, b)| {
            (
                DVector::from_fn(nr, |i, _| l[i] * rs[i]),
                DVector::from_fn(n, |j, _| r[j] * xs[j]),
                *b,
            )
        })
        .collect();
    let ds = Descriptor {
        s,
        t,
        c,
        vertices,
        uncertain,
        storage: d.storage.clone(),
        nv: d.nv,
        sigma: d.sigma,
        x_scale: Vec::new(),
        a_scale: Vec::new(),
    };
    (ds, c0)
}

/// Each vertex's storage group ([`Descriptor::storage`]), numbered in order of first
/// appearance, and the number of groups (one when `storage` does not name every vertex).
fn storage_groups(d: &Descriptor) -> (Vec<usize>, usize) {
    let nvert = d.vertices.len();
    if d.storage.len() != nvert || nvert == 0 {
        return (vec![0; nvert], 1);
    }
    let mut seen: Vec<usize> = Vec::new();
    let group = d
        .storage
        .iter()
        .map(|s| {
            seen.iter().position(|x| x == s).unwrap_or_else(|| {
                seen.push(*s);
                seen.len() - 1
            })
        })
        .collect();
    (group, seen.len())
}

/// The LMIs of the lemma for a (scaled) descriptor: variables
/// `x = (γ², svec P_0, …, svec P_{ng−1}, τ_0, …, τ_{ng−1}, X)`, one storage and one set of
/// multipliers per storage group ([`Descriptor::storage`]).
struct Lemma {
    sdp: Sdp,
    /// `[G_v, L]` of every vertex (nr × nz).
    g: Vec<DMatrix<f64>>,
    /// Where `δv` starts in `ζ`, and its size.
    v_at: usize,
    nv: usize,
    nvert: usize,
    n: usize,
    np: usize,
    nk: usize,
    /// The number of storage groups.
    ng: usize,
}

fn lemma(d: &Descriptor) -> Lemma {
    let n = d.s.nrows();
    let na = d.t.ncols();
    let nv = d.nv;
    let nk = d.uncertain.len();
    let nr = d.vertices.first().map_or(0, |g| g.nrows());
    let nz = n + na + nv + nk;
    let np = n * (n + 1) / 2;
    let (group, ng) = storage_groups(d);
    let x_at = 1 + ng * (np + nk);
    let nvars = x_at + nz * nr;
    let mut pi = DMatrix::zeros(n, nz);
    for i in 0..n {
        pi[(i, i)] = 1.0;
    }
    let mut k = DMatrix::zeros(n, nz);
    k.view_mut((0, 0), (n, n))
        .copy_from(&(&d.s - DMatrix::identity(n, n) * d.sigma));
    k.view_mut((0, n), (n, na)).copy_from(&d.t);
    let mut pv = DMatrix::zeros(nv, nz);
    for i in 0..nv {
        pv[(i, n + na + i)] = 1.0;
    }
    let ctc = pi.transpose() * d.c.transpose() * &d.c * &pi;
    let sym = |a: DMatrix<f64>| &a + a.transpose();
    // The storage's terms (one per entry of `P`), then the bounded terms' (one per `τ_k`):
    // the same in every group, at the group's place among the variables.
    let mut storage_terms: Vec<DMatrix<f64>> = Vec::with_capacity(np);
    for j in 0..n {
        for i in 0..=j {
            let mut e = DMatrix::zeros(n, n);
            e[(i, j)] = 1.0;
            e[(j, i)] = 1.0;
            storage_terms.push(sym(pi.transpose() * e * &k));
        }
    }
    let mut bounded_terms: Vec<DMatrix<f64>> = Vec::with_capacity(nk);
    for (kk, (_, r, b)) in d.uncertain.iter().enumerate() {
        let rp = r.transpose() * &pi;
        let mut m = rp.transpose() * rp * (b * b);
        m[(n + na + nv + kk, n + na + nv + kk)] -= 1.0;
        bounded_terms.push(m);
    }
    let mut lmis = Vec::new();
    let mut gs = Vec::new();
    for (g, &grp) in d.vertices.iter().zip(&group) {
        let mut gf = DMatrix::zeros(nr, nz);
        gf.view_mut((0, 0), (nr, n + na + nv)).copy_from(g);
        for (kk, (l, _, _)) in d.uncertain.iter().enumerate() {
            gf.view_mut((0, n + na + nv + kk), (nr, 1)).copy_from(l);
        }
        let mut f = vec![DMatrix::zeros(nz, nz); x_at];
        f[0] = -(pv.transpose() * &pv);
        for (i, m) in storage_terms.iter().enumerate() {
            f[1 + grp * np + i] = m.clone();
        }
        for (kk, m) in bounded_terms.iter().enumerate() {
            f[1 + ng * np + grp * nk + kk] = m.clone();
        }
        for a in 0..nz {
            for bb in 0..nr {
                let mut m = DMatrix::zeros(nz, nz);
                m.row_mut(a).copy_from(&gf.row(bb));
                f.push(sym(m));
            }
        }
        lmis.push(Lmi { f0: ctc.clone(), f });
        gs.push(gf);
    }
    // P_g ⪰ 0.
    for grp in 0..ng {
        let mut fp = vec![DMatrix::zeros(n, n); 1 + grp * np];
        for j in 0..n {
            for i in 0..=j {
                let mut e = DMatrix::zeros(n, n);
                e[(i, j)] = -1.0;
                e[(j, i)] = -1.0;
                fp.push(e);
            }
        }
        fp.resize(nvars, DMatrix::zeros(n, n));
        lmis.push(Lmi {
            f0: DMatrix::zeros(n, n),
            f: fp,
        });
    }
    let mut c = vec![0.0; nvars];
    c[0] = 1.0;
    let nvert = d.vertices.len();
    Lemma {
        g: gs,
        v_at: n + na,
        nv,
        sdp: Sdp {
            c,
            lmis,
            nonneg: std::iter::once(0).chain((1 + ng * np)..x_at).collect(),
            // X is undetermined along `Gᵀ A`, `A` skew (no effect on the LMI).
            reg: (x_at..nvars).map(|i| (i, 1e-7)).collect(),
        },
        nvert,
        n,
        np,
        nk,
        ng,
    }
}

fn usable(s: &SdpSolution) -> bool {
    matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
        && s.x.iter().all(|x| x.is_finite())
}

/// Second solve: `γ²` fixed at `g2`, the common margin `t ≤ 1` of every vertex LMI
/// maximised: with one distinct vertex in the state directions only (`F_v + t Πxᵀ Πx ⪯ 0`: a
/// storage with a strict decrease, whose margin is not limited by the slack in `γ²`, since
/// [`verify`] then works on the kernel and recomputes `γ`); with several in every direction
/// (`F_v + t I ⪯ 0`, the point checked with its multiplier).
fn with_margin(l: &Lemma, g2: f64, watch: &dyn CheckWatch) -> SdpSolution {
    let full = !l.g.iter().all(|g| g == &l.g[0]);
    let nvars = l.sdp.c.len();
    let mut second = l.sdp.clone();
    let nv2 = nvars + 1;
    for (i, lmi) in second.lmis.iter_mut().enumerate() {
        let d = lmi.f0.nrows();
        let mut e = DMatrix::zeros(d, d);
        if i < l.nvert {
            let upto = if full { d } else { l.n };
            for k in 0..upto {
                e[(k, k)] = 1.0;
            }
        }
        lmi.f.push(e);
    }
    let mut cap_g = vec![DMatrix::zeros(1, 1); nv2];
    cap_g[0] = DMatrix::from_element(1, 1, 1.0);
    second.lmis.push(Lmi {
        f0: DMatrix::from_element(1, 1, -g2),
        f: cap_g,
    });
    let mut cap_t = vec![DMatrix::zeros(1, 1); nv2];
    cap_t[nvars] = DMatrix::from_element(1, 1, 1.0);
    second.lmis.push(Lmi {
        f0: DMatrix::from_element(1, 1, -1.0),
        f: cap_t,
    });
    second.c = vec![0.0; nv2];
    second.c[nvars] = -1.0;
    let mut s2 = second.solve_within(watch.seconds_left());
    s2.x.truncate(nvars);
    s2
}

/// The independent check of a point `x` of the lemma, in `f64`, which also computes the
/// smallest `γ²` that this storage proves. `P` is made positive semidefinite (`P + μ I`).
/// With several distinct vertices the check is of the whole LMI `Θ_v(γ²) + X G_v + (·)ᵀ` with
/// the solver's common multiplier `X` (the hull argument needs it common). With one, the form
/// of the lemma `Θ_v(γ²)` (the storage's part, `X` not used) is restricted to the kernel of
/// `[G_v, L]` — the constraint Finsler's multiplier stands for, exactly — on an orthonormal
/// basis `N̂` computed in `f64`. In both cases the smallest `γ²` for which every
/// restriction is negative definite is found by bisection and backed off by 0.1 %; then the
/// restriction's largest eigenvalue, plus a bound on the floating-point error of forming `Θ`
/// and of the eigen-solver, plus a bound on the error of `N̂` as a kernel basis, must be
/// negative at every vertex. The check is made after an exact congruence (powers of two)
/// that balances `γ² |δv|²` against the rest. Returns `(γ², relative margin, λ_min(P),
/// λ_max(P))`, `γ²` only if verified.
fn verify(l: &Lemma, x: &[f64], g2_hint: f64) -> Verified {
    let n = l.n;
    // Each group's storage, made positive definite by its own shift `μ_g`.
    let mut ps = Vec::with_capacity(l.ng);
    let mut mus = Vec::with_capacity(l.ng);
    let (mut p_min, mut p_max) = (f64::INFINITY, f64::NEG_INFINITY);
    for grp in 0..l.ng {
        let mut p = DMatrix::zeros(n, n);
        let mut v = 1 + grp * l.np;
        for j in 0..n {
            for i in 0..=j {
                p[(i, j)] = x[v];
                p[(j, i)] = x[v];
                v += 1;
            }
        }
        let pe = SymmetricEigen::new(p.clone()).eigenvalues;
        let pmag = p.iter().map(|e| e.abs()).fold(0.0, f64::max).max(1e-300);
        mus.push((-pe.min()).max(0.0) + 1e-9 * pmag);
        p_min = p_min.min(pe.min());
        p_max = p_max.max(pe.max());
        ps.push(p);
    }
    // With one distinct vertex the kernel of its rows is the exact constraint (Finsler's
    // multiplier is not needed, so not trusted); with several, the hull argument needs the
    // solver's common multiplier `X`, and the check is made on the whole space with it.
    let one_vertex = l.g.iter().all(|g| g == &l.g[0]);
    let nfixed = if one_vertex {
        1 + l.ng * (l.np + l.nk)
    } else {
        l.sdp.c.len()
    };
    let mut x: Vec<f64> = x[..nfixed].to_vec();
    x.resize(l.sdp.c.len(), 0.0);
    for (grp, mu) in mus.iter().enumerate() {
        let mut v = 1 + grp * l.np;
        for j in 0..n {
            for i in 0..=j {
                if i == j {
                    x[v] += mu;
                }
                v += 1;
            }
        }
    }
    let u = f64::EPSILON / 2.0;
    // The check is made on `Tᵀ Θ T` with `T` diagonal, a power of two `1/γ` on the `δv`
    // coordinates and one elsewhere: an exact congruence in floating point that balances
    // `−γ² |δv|²` against the rest.
    let nz = l.g.first().map_or(0, |g| g.ncols());
    let dv = pow2(1.0 / g2_hint.max(1e-300).sqrt());
    let tv: Vec<f64> = (0..nz)
        .map(|i| {
            if (l.v_at..l.v_at + l.nv).contains(&i) {
                dv
            } else {
                1.0
            }
        })
        .collect();
    let cong = |m: &DMatrix<f64>| DMatrix::from_fn(nz, nz, |i, j| m[(i, j)] * tv[i] * tv[j]);
    // `Tᵀ Θ(γ²) T` (X = 0) and the entrywise sum of the magnitudes of its terms.
    let form = |lmi: &Lmi, g2: f64| {
        let mut xx = x.clone();
        xx[0] = g2;
        let mut m = lmi.f0.clone();
        let mut mag = lmi.f0.abs();
        for (fi, xi) in lmi.f.iter().zip(&xx).take(nfixed) {
            if *xi != 0.0 {
                m += fi * *xi;
                mag += fi.abs() * xi.abs();
            }
        }
        (cong(&((&m + m.transpose()) * 0.5)), cong(&mag))
    };
    // Kernel bases of every vertex's `[G_v, L] T` (eigenvectors of `Tᵀ Gᵀ G T` for its
    // nz − nr smallest eigenvalues), and `σ_min(G T)²` (its nr-th largest).
    let mut kernels = Vec::new();
    for g in &l.g {
        let gt = DMatrix::from_fn(g.nrows(), nz, |r, j| g[(r, j)] * tv[j]);
        let e = SymmetricEigen::new(gt.transpose() * &gt);
        let mut idx: Vec<usize> = (0..nz).collect();
        idx.sort_by(|a, b| e.eigenvalues[*a].total_cmp(&e.eigenvalues[*b]));
        let k = nz - g.nrows();
        if one_vertex {
            let nb = DMatrix::from_fn(nz, k, |r, c| e.eigenvectors[(r, idx[c])]);
            let sig2 = e.eigenvalues[idx[k]];
            kernels.push((gt, nb, sig2));
        } else {
            // The whole space: `N̂ = I`, `R = 0`.
            let nb = DMatrix::identity(nz, nz);
            kernels.push((DMatrix::zeros(1, nz), nb, 1.0));
        }
    }
    let worst_on_kernel = |g2: f64| {
        let mut w = f64::NEG_INFINITY;
        for (lmi, (_, nb, _)) in l.sdp.lmis[..l.nvert].iter().zip(&kernels) {
            let (m, mag) = form(lmi, g2);
            let r = nb.transpose() * m * nb;
            let r = (&r + r.transpose()) * 0.5;
            w = w.max(SymmetricEigen::new(r).eigenvalues.max() / mag.norm().max(1e-300));
        }
        w
    };
    let fails = Verified {
        g2: None,
        margin: -1.0,
        p_min,
        p_max,
        p: Vec::new(),
    };
    let mut hi = g2_hint.max(1e-300);
    let mut k = 0;
    while worst_on_kernel(hi) >= 0.0 {
        hi *= 4.0;
        k += 1;
        if k > 30 {
            return fails;
        }
    }
    let mut lo = 0.0;
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if worst_on_kernel(mid) < 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-7 * hi {
            break;
        }
    }
    let g2 = hi * 1.001;
    let mut margin = f64::INFINITY;
    for (lmi, (g, nb, sig2)) in l.sdp.lmis[..l.nvert].iter().zip(&kernels) {
        let (m, mag) = form(lmi, g2);
        let terms = (nfixed + 1) as f64;
        // Forming `Θ` and the eigen-solver: ‖E‖₂ ≤ ‖|E|‖_F ≤ 4 (terms + nz) u ‖Σ |term|‖_F.
        let eta = 4.0 * (terms + nz as f64) * u * mag.norm();
        // The computed basis is a kernel basis up to `R = G N̂`: any exact kernel vector is
        // `N̂ y + w`, `|w| ≤ ρ |y|`, `ρ = 2 ‖R‖_F / σ_min(G)` (`N̂` orthonormal to round-off,
        // checked), so `ζᵀ Θ ζ ≤ (λ_max(N̂ᵀ Θ N̂) + ‖Θ‖ (2ρ + ρ²)) |y|²`.
        let r = g * nb;
        let orth = (nb.transpose() * nb - DMatrix::identity(nb.ncols(), nb.ncols())).norm();
        let rho = 2.0 * r.norm() / sig2.max(1e-300).sqrt() * (1.0 + orth);
        let red = nb.transpose() * &m * nb;
        let red = (&red + red.transpose()) * 0.5;
        let lam = SymmetricEigen::new(red).eigenvalues.max();
        let lam = lam * if lam < 0.0 { 1.0 - orth } else { 1.0 + orth };
        let bound = lam + eta * (1.0 + orth) + m.norm() * (2.0 * rho + rho * rho);
        if !(bound < 0.0 && orth < 1e-6) {
            return fails;
        }
        margin = margin.min(-bound / mag.norm().max(1e-300));
    }
    for (p, mu) in ps.iter_mut().zip(&mus) {
        for i in 0..n {
            p[(i, i)] += mu;
        }
    }
    Verified {
        g2: Some(g2),
        margin,
        p_min,
        p_max,
        p: ps,
    }
}

/// `W = γ² D (Σ_g P_g⁻¹) D` (see [`GainCertificate::state_bound`]; one term per storage
/// group, which bounds `γ² P(α)⁻¹` for every storage `P(α) = Σ_g α_g P_g` of the hull, since
/// the inverse is operator convex and each `P_g⁻¹ ⪰ 0`): `P = Σ λ_k v_k v_kᵀ`,
/// `P⁻¹ = Σ_k v_k v_kᵀ / λ_k`, each `λ_k` lowered by `4 n ε ‖P‖_F` (the eigen-solver's
/// backward error, generously), and the result raised by 1e-12 relative: empty if a
/// lowered `λ_k ≤ 0`.
fn state_bound(ps: &[DMatrix<f64>], g2: f64, xs: &[f64]) -> DMatrix<f64> {
    let n = xs.len();
    if n == 0 || ps.is_empty() || ps.iter().any(|p| p.nrows() != n) {
        return DMatrix::zeros(0, 0);
    }
    let mut w = DMatrix::zeros(n, n);
    for p in ps {
        let e = SymmetricEigen::new(p.clone());
        let pad = 4.0 * n as f64 * f64::EPSILON * p.norm();
        if e.eigenvalues.iter().any(|l| *l - pad <= 0.0) {
            return DMatrix::zeros(0, 0);
        }
        w += DMatrix::from_fn(n, n, |i, j| {
            let inv: f64 = (0..n)
                .map(|k| e.eigenvectors[(i, k)] * e.eigenvectors[(j, k)] / (e.eigenvalues[k] - pad))
                .sum();
            g2 * xs[i] * xs[j] * inv * (1.0 + 1e-12)
        });
    }
    w
}

/// What [`verify`] found: the verified `γ²` (scaled), the relative margin, `λ_min(P)`,
/// `λ_max(P)` of the solver's storages, and the storage matrices verified (`P_g + μ_g I`, one
/// per group; empty if not).
#[derive(Debug, Clone)]
struct Verified {
    g2: Option<f64>,
    margin: f64,
    p_min: f64,
    p_max: f64,
    p: Vec<DMatrix<f64>>,
}

/// Finds a quadratic storage `V = δxᵀ P δx`, `P ⪰ 0`, with
/// `V̇ + |z|² − γ² |δv|² ≤ 0` along every solution of the [`Descriptor`] system, and the
/// smallest such `γ` (bounded real lemma). `P` is common to every vertex, or, with
/// [`Descriptor::storage`], one `P_g` per group: the storage of a point of the hull is then
/// the groups' storages averaged with its weights (affine in the constant parameters).
///
/// With `ζ = (δx, a, δv, q)` the requirement is a quadratic form `ζᵀ Θ ζ ≤ 0` on the subspace
/// `[G_v, L] ζ = 0`; it is imposed, for every vertex, by Finsler's lemma with one constant
/// multiplier `X` (`Θ + X [G_v, L] + (·)ᵀ ⪯ 0`: sufficient, since the added term vanishes on
/// the subspace, and lossless for a strict inequality), and the bounded terms by the
/// S-procedure (`τ_k (b_k² (r_kᵀ δx)² − q_k²) ≥ 0`, `τ_k ≥ 0`, per group). The LMI is
/// affine in the scheduling parameters for fixed `(P, X, τ, γ²)` and in `(P, τ)`, so holding
/// at the vertices it holds on their convex hull. Integrating over `[0, T]` from `δx(0) = 0`: `‖z‖ ≤ γ ‖δv‖` in
/// `L2[0, T]` for every `T`.
///
/// Numerics, by construction: the system is rescaled exactly (powers of two, see
/// [`Descriptor::x_scale`]) so that the dynamic rows are of order one, the output either
/// normalised before the state scaling or, if that point does not verify, after it; the minimum `γ̃²` is found, then a second
/// solve at `γ̃²` 1 % above it maximises the storage's strict decrease; the `γ` that this
/// storage proves is then recomputed and **verified independently** (`verify`: largest
/// eigenvalue of every vertex LMI, with an explicit multiplier, in `f64` below minus a
/// floating-point error bound; `P ⪰ 0`). `gamma` is `Some` only for a verified point.
pub fn certify_gain(d: &Descriptor) -> GainCertificate {
    certify_gain_watched(d, &Unwatched)
}

/// [`certify_gain`] within the time `watch` leaves ([`CheckWatch::seconds_left`]): a solve
/// it stops gives no certificate (status `MaxTime`), reported to `watch`.
pub fn certify_gain_watched(d: &Descriptor, watch: &dyn CheckWatch) -> GainCertificate {
    let c = certify_gain_in(d, watch);
    if c.status == SdpStatus::MaxTime {
        watch.stopped("an SDP of the certificate (no certificate: estimated)");
    }
    c
}

fn certify_gain_in(d: &Descriptor, watch: &dyn CheckWatch) -> GainCertificate {
    // Two output scalings (the SDP's conditioning depends on it, the answer does not). They
    // differ only in the output's factor `c0`: when it is the same power of two, so is every
    // matrix, and one scaling does.
    if scaled(d, false).1 == scaled(d, true).1 {
        let a = first_solve(d, false, watch);
        return finish(a, true, watch);
    }
    // The output's factor taken before the state scaling first: on every system measured
    // (the paper's arm, the linear arm, the hulls of tests/certificate.rs) it is the one whose
    // point verifies, with the same bound as the best of both; the other is solved only when
    // it does not (one SDP instead of two on the usual path).
    let a = finish(first_solve(d, true, watch), true, watch);
    if a.gamma.is_some() {
        return a;
    }
    let b = finish(first_solve(d, false, watch), true, watch);
    let iterations = a.iterations + b.iterations;
    let best = if b.gamma.is_some() { b } else { a };
    GainCertificate { iterations, ..best }
}

/// One scaling's first solve (least `γ²`) and the check of its point.
struct FirstSolve {
    lemma: Lemma,
    c0: f64,
    first: SdpSolution,
    /// The solver's least `γ²` (scaled).
    g2: f64,
    /// [`verify`] of the first point.
    verified: Verified,
    /// The state scaling (powers of two): `δx_i = xs_i x̃_i`.
    xs: Vec<f64>,
}

fn first_solve(d: &Descriptor, c_unscaled: bool, watch: &dyn CheckWatch) -> FirstSolve {
    let (ds, c0) = scaled(d, c_unscaled);
    let lemma = lemma(&ds);
    let first = lemma.sdp.solve_within(watch.seconds_left());
    let g2 = first.x.first().copied().unwrap_or(0.0).max(0.0);
    let verified = if usable(&first) {
        verify(&lemma, &first.x, g2 * 1.01 + 1e-14)
    } else {
        Verified {
            g2: None,
            margin: -1.0,
            p_min: 0.0,
            p_max: 0.0,
            p: Vec::new(),
        }
    };
    let xs = (0..d.s.nrows())
        .map(|i| pow2(d.x_scale.get(i).copied().unwrap_or(1.0)))
        .collect();
    FirstSolve {
        lemma,
        c0,
        first,
        g2,
        verified,
        xs,
    }
}

/// The certificate of one scaling: the first point if it verified; otherwise (when `retry`)
/// the SDP solved again at `γ²` 1 % above the least (the least lies on the boundary of the
/// feasible set, where round-off can leave it just outside) for a point with a strict
/// margin, and that point checked.
fn finish(f: FirstSolve, retry: bool, watch: &dyn CheckWatch) -> GainCertificate {
    let FirstSolve {
        lemma: l,
        c0,
        first,
        g2,
        verified,
        xs,
    } = f;
    if !usable(&first) {
        return GainCertificate {
            status: first.status.into(),
            iterations: first.iterations,
            gamma: None,
            gamma_solver: None,
            margin: -1.0,
            p_min: 0.0,
            p_max: 0.0,
            state_bound: DMatrix::zeros(0, 0),
        };
    }
    let g2m = g2 * 1.01 + 1e-14;
    let mut best = verified;
    let mut status = first.status;
    let mut iterations = first.iterations;
    if best.g2.is_none() && retry {
        let second = with_margin(&l, g2m, watch);
        iterations += second.iterations;
        if usable(&second) {
            let v2 = verify(&l, &second.x, g2m);
            if v2.g2.is_some() {
                best = v2;
                status = second.status;
            }
        }
    }
    let state_bound = best.g2.map_or_else(
        || DMatrix::zeros(0, 0),
        |g2v| state_bound(&best.p, g2v, &xs),
    );
    let Verified {
        g2: g2v,
        margin: m,
        p_min,
        p_max,
        ..
    } = best;
    GainCertificate {
        status: status.into(),
        iterations,
        gamma: g2v.map(|g2v| g2v.sqrt() * c0),
        gamma_solver: Some(g2.sqrt() * c0),
        margin: m,
        p_min,
        p_max,
        state_bound,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_status_is_written_as_clarabels_name() {
        use SolverStatus as C;
        for c in [
            C::Unsolved,
            C::Solved,
            C::PrimalInfeasible,
            C::DualInfeasible,
            C::AlmostSolved,
            C::AlmostPrimalInfeasible,
            C::AlmostDualInfeasible,
            C::MaxIterations,
            C::MaxTime,
            C::NumericalError,
            C::InsufficientProgress,
            C::CallbackTerminated,
        ] {
            let s = SdpStatus::from(c);
            assert_eq!(s.to_string(), format!("{c:?}"));
            assert_eq!(serde_json::to_value(s).unwrap(), format!("{c:?}"));
        }
    }

    #[test]
    fn first_order_lag_has_its_dc_gain() {
        // ẋ = −x + v, z = x: H∞ norm 1. Descriptor: δẋ = a, −a − x + v = 0.
        let d = Descriptor {
            s: DMatrix::zeros(1, 1),
            t: DMatrix::identity(1, 1),
            c: DMatrix::identity(1, 1),
            vertices: vec![DMatrix::from_row_slice(1, 3, &[-1.0, -1.0, 1.0])],
            uncertain: vec![],
            storage: vec![],
            nv: 1,
            sigma: 0.0,
            x_scale: vec![],
            a_scale: vec![],
        };
        let g = certify_gain(&d);
        let gamma = g.gamma.expect("certified");
        assert!((1.0..1.005).contains(&gamma), "{gamma} {g:?}");
        // Pointwise: `sup |x(t)| / ‖v‖_{L2[0,t]} = (∫ e^{−2s} ds)^{1/2} = 1/√2`, reached by
        // `v(s) = e^{s − t}`; the storage (P = 1 at γ = 1) proves `k = γ / √P ≈ 1`.
        let k = g.state_bound[(0, 0)].sqrt();
        assert!(
            (std::f64::consts::FRAC_1_SQRT_2..1.1).contains(&k),
            "{k} {g:?}"
        );
    }

    #[test]
    fn unstable_lag_is_refused() {
        // ẋ = +x + v has no finite L2 gain.
        let d = Descriptor {
            s: DMatrix::zeros(1, 1),
            t: DMatrix::identity(1, 1),
            c: DMatrix::identity(1, 1),
            vertices: vec![DMatrix::from_row_slice(1, 3, &[1.0, -1.0, 1.0])],
            uncertain: vec![],
            storage: vec![],
            nv: 1,
            sigma: 0.0,
            x_scale: vec![],
            a_scale: vec![],
        };
        assert!(certify_gain(&d).gamma.is_none());
    }

    #[test]
    fn bounded_time_varying_pole_is_covered() {
        // ẋ = −(1 + ρ) x + v, |ρ(t)| ≤ 0.5: ρ ≡ −0.5 has gain 1 / 0.5 = 2, and the quadratic
        // storage proves 2 for every time-varying ρ in the bound.
        let d = Descriptor {
            s: DMatrix::zeros(1, 1),
            t: DMatrix::identity(1, 1),
            c: DMatrix::identity(1, 1),
            vertices: vec![DMatrix::from_row_slice(1, 3, &[-1.0, -1.0, 1.0])],
            uncertain: vec![(
                DVector::from_element(1, -1.0),
                DVector::from_element(1, 1.0),
                0.5,
            )],
            storage: vec![],
            nv: 1,
            sigma: 0.0,
            x_scale: vec![],
            a_scale: vec![],
        };
        let gamma = certify_gain(&d).gamma.expect("certified");
        assert!((2.0..2.01).contains(&gamma), "{gamma}");
    }
}

#[cfg(test)]
mod ordering {
    use super::*;
    use crate::model::arm::ArmParams;
    use crate::scenario::Scenario;

    #[test]
    fn structural_zeros_reach_the_dense_degree_and_keep_every_entry() {
        let mut cols = vec![vec![(3, 1.5), (7, -2.0)], vec![], vec![(0, 1.0); 0]];
        cols[2] = (0..500).map(|r| (r, 1.0)).collect();
        let before = cols.clone();
        structural_zeros(&mut cols, 400, 1000);
        let target = (15.0 * 1000f64.sqrt()).ceil() as usize + 8;
        for (c, b) in cols.iter().zip(&before) {
            // Every original entry kept, every added one a zero in a new LMI row.
            assert_eq!(&c[..b.len()], &b[..]);
            let mut rows: Vec<usize> = c.iter().map(|e| e.0).collect();
            rows.sort_unstable();
            rows.dedup();
            assert_eq!(rows.len(), c.len(), "a row twice");
            assert!(c[b.len()..].iter().all(|e| e.1 == 0.0 && e.0 < 400));
            assert_eq!(c.len(), b.len().max(target.min(400)));
        }
    }

    #[test]
    fn keeping_the_cones_apart_solves_the_same_program() {
        // The bound on Q of the paper's arm (4 LMIs of 406 rows), solved in both orders.
        let sc = Scenario::paper();
        let f = sc.arm_factorization();
        let region = sc.spec().arm.region;
        let model = sc.arm_model();
        let truth: ArmParams = model.perturbed(sc.spec().arm.delta);
        let d =
            super::super::cert::arm_descriptor(&model, &[truth], &f.rcf.a1, &f.inner, &region, 0.0);
        let l = lemma(&scaled(&d, true).0);
        let [a, b] = [false, true].map(|apart| l.sdp.solve_ordered(None, Some(apart)));
        assert!(usable(&a) && usable(&b), "{:?} {:?}", a.status, b.status);
        let (ga, gb) = (a.x[0], b.x[0]);
        // To the solver's accuracy (5e-5 relative at its reduced tolerance); a program the
        // zeros changed would move γ² by far more.
        assert!(
            (ga - gb).abs() <= 1e-5 * ga.abs(),
            "γ² {ga} merged ({:?}, {} it), {gb} apart ({:?}, {} it)",
            a.status,
            a.iterations,
            b.status,
            b.iterations
        );
    }
}

#[cfg(test)]
mod second_order {
    use super::*;

    /// The kinematic rows and output of a second-order system: state `(x, ẋ)`, `a = ẍ`,
    /// `z = x`.
    fn second_order_rows() -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let mut s = DMatrix::zeros(2, 2);
        s[(0, 1)] = 1.0;
        let mut t = DMatrix::zeros(2, 1);
        t[(1, 0)] = 1.0;
        let mut c = DMatrix::zeros(1, 2);
        c[(0, 0)] = 1.0;
        (s, t, c)
    }

    #[test]
    fn mass_spring_damper_has_its_resonance_peak() {
        // a + ẋ + x = v, z = x: H∞ = 1 / √(1/4 + 1/2) = 1.1547 at ω² = 1/2.
        let (s, t, c) = second_order_rows();
        let d = Descriptor {
            s,
            t,
            c,
            vertices: vec![DMatrix::from_row_slice(1, 4, &[-1.0, -1.0, -1.0, 1.0])],
            uncertain: vec![],
            storage: vec![],
            nv: 1,
            sigma: 0.0,
            x_scale: vec![],
            a_scale: vec![],
        };
        let g = certify_gain(&d);
        let gamma = g.gamma.expect("certified");
        assert!(
            (1.1547005..1.1547005 * 1.005).contains(&gamma),
            "{gamma} {g:?}"
        );
    }

    /// `a + c ẋ + k x = v` with a constant but unknown stiffness `k ∈ [1, k_hi]`: its energy
    /// `(k x² + ẋ²) / 2` is affine in `k`, so a storage per vertex (affine in `k` over the
    /// segment) proves the worst gain, `1 / (c √(k − c²/4))` at `k = 1`, to the solver's
    /// accuracy. One storage for both vertices is loose on `[1, 2]` (measured 10.06 against
    /// 2.073) and finds none on `[1, 10]`.
    #[test]
    fn a_storage_per_vertex_of_a_constant_parameter_proves_the_worst_gain() {
        let c_damp = 0.5;
        let peak = |k: f64| 1.0 / (c_damp * (k - c_damp * c_damp / 4.0).sqrt());
        let (s, t, c) = second_order_rows();
        let gain = |k_hi: f64, storage: Vec<usize>| {
            let d = Descriptor {
                s: s.clone(),
                t: t.clone(),
                c: c.clone(),
                vertices: [1.0, k_hi]
                    .map(|k| DMatrix::from_row_slice(1, 4, &[-k, -c_damp, -1.0, 1.0]))
                    .to_vec(),
                uncertain: vec![],
                storage,
                nv: 1,
                sigma: 0.0,
                x_scale: vec![],
                a_scale: vec![],
            };
            certify_gain(&d).gamma
        };
        for k_hi in [2.0, 10.0] {
            let worst = (0..=90)
                .map(|i| peak(1.0 + i as f64 * (k_hi - 1.0) / 90.0))
                .fold(0.0, f64::max);
            assert!((peak(1.0) - worst).abs() < 1e-12);
            // The groups' labels are any numbers: the vertices with the same one share.
            let per_vertex = gain(k_hi, vec![7, 3]).expect("certified");
            assert!(
                (worst..worst * 1.005).contains(&per_vertex),
                "[1, {k_hi}]: per vertex {per_vertex}, worst {worst}"
            );
            assert_eq!(gain(k_hi, vec![4, 4]), gain(k_hi, vec![]));
            match gain(k_hi, vec![]) {
                Some(common) => {
                    assert!(common >= worst * (1.0 - 1e-9), "common {common} < {worst}");
                    assert!(k_hi < 5.0 && common > 2.0 * per_vertex, "common {common}");
                }
                None => assert!(k_hi > 5.0, "[1, {k_hi}]: no common storage"),
            }
        }
    }
}
