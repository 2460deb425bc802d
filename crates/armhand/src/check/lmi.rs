//! Linear matrix inequalities solved on Clarabel's semidefinite cone, and the bounded real
//! lemma for a descriptor system with polytopic and norm-bounded uncertainty.
//!
//! An [`Sdp`] is `minimise cᵀx` subject to `F_l(x) = F_l0 + Σ_i x_i F_li ⪯ 0` for each LMI
//! `l` and `x_i ≥ 0` for the listed variables. Clarabel solves `A x + s = b`, `s ∈ K`; the
//! LMI is `s = svec(−F(x))` in the PSD triangle cone (upper triangle by columns, off-diagonal
//! entries scaled by √2). An infeasible problem is a [`SolverStatus`], not an error.
//!
//! [`certify_gain`] is the bounded real lemma used by the arm's certificate: see its doc.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector, SymmetricEigen};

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

/// A semidefinite program in the form above.
#[derive(Debug, Clone)]
pub struct Sdp {
    /// The objective `c` (one entry per variable).
    pub c: Vec<f64>,
    /// The LMIs `F_l(x) ⪯ 0`.
    pub lmis: Vec<Lmi>,
    /// Variables constrained `≥ 0`.
    pub nonneg: Vec<usize>,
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
        let p = CscMatrix::zeros((n, n));
        let settings = DefaultSettingsBuilder::default()
            .verbose(std::env::var("ARMHAND_LMI_VERBOSE").is_ok())
            .max_iter(200)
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
    /// Input dimension `nv`.
    pub nv: usize,
    /// Exponential weight `σ ≥ 0` (1/s): the lemma is applied to `e^{−σt}`-weighted signals,
    /// `δẋ_σ = (S − σ I) δx_σ + T a_σ` with the same dynamic rows; on `[0, T]` it gives
    /// `‖z‖ ≤ e^{σT} γ ‖δv‖`. A marginal mode (an integrator the loop does not feed back)
    /// needs `σ > 0`.
    pub sigma: f64,
}

/// The result of [`certify_gain`].
#[derive(Debug, Clone)]
pub struct GainCertificate {
    /// Clarabel's status, as text (`Solved`, `PrimalInfeasible`, …).
    pub status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// The certified gain `γ` when the solution was verified.
    pub gamma: Option<f64>,
    /// `−max_v λ_max(LMI_v)` at the returned solution, relative to the LMIs' scale
    /// (positive: every vertex LMI holds strictly in floating point).
    pub margin: f64,
    /// `λ_min(P)` of the storage function `V = δxᵀ P δx`.
    pub p_min: f64,
    /// `λ_max(P)`.
    pub p_max: f64,
}

/// Finds a common quadratic storage `V = δxᵀ P δx`, `P ⪰ 0`, with
/// `V̇ + |z|² − γ² |δv|² ≤ 0` along every solution of the [`Descriptor`] system, and the
/// smallest such `γ` (bounded real lemma).
///
/// With `ζ = (δx, a, δv, q)` the requirement is a quadratic form `ζᵀ Θ ζ ≤ 0` on the subspace
/// `[G_v, L] ζ = 0`; it is imposed, for every vertex, by Finsler's lemma with one constant
/// multiplier `X` (`Θ + X [G_v, L] + (·)ᵀ ⪯ 0`: sufficient, since the added term vanishes on
/// the subspace), and the bounded terms by the S-procedure (`τ_k (b_k² (r_kᵀ δx)² − q_k²) ≥ 0`,
/// `τ_k ≥ 0`). The LMI is affine in the scheduling parameters for fixed `(P, X, τ, γ²)`, so
/// holding at the vertices it holds on their convex hull. Integrating over `[0, T]` from
/// `δx(0) = 0`: `‖z‖ ≤ γ ‖δv‖` in `L2[0, T]` for every `T`.
///
/// The solution is verified independently: every vertex LMI is evaluated at the returned
/// variables and its largest eigenvalue computed in `f64`; `gamma` is `Some` only if all are
/// negative and `P ⪰ 0`.
pub fn certify_gain(d: &Descriptor) -> GainCertificate {
    let n = d.s.nrows();
    let na = d.t.ncols();
    let nv = d.nv;
    let nk = d.uncertain.len();
    let nr = d.vertices.first().map_or(0, |g| g.nrows());
    let nz = n + na + nv + nk;
    let np = n * (n + 1) / 2;
    let nvars = 1 + np + nk + nz * nr;
    // Selection matrices.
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
    // Scale of the problem, for a relative strictness and margin.
    let scale = d
        .vertices
        .iter()
        .map(|g| g.amax())
        .fold(ctc.amax(), f64::max)
        .max(1.0);
    let eps = 1e-10;
    let sym = |a: DMatrix<f64>| &a + a.transpose();
    let mut base: Vec<DMatrix<f64>> = Vec::with_capacity(1 + np + nk);
    base.push(-(pv.transpose() * &pv));
    for j in 0..n {
        for i in 0..=j {
            let mut e = DMatrix::zeros(n, n);
            e[(i, j)] = 1.0;
            e[(j, i)] = 1.0;
            base.push(sym(pi.transpose() * e * &k));
        }
    }
    for (kk, (_, r, b)) in d.uncertain.iter().enumerate() {
        let rp = r.transpose() * &pi;
        let mut m = rp.transpose() * rp * (b * b);
        m[(n + na + nv + kk, n + na + nv + kk)] -= 1.0;
        base.push(m);
    }
    let mut lmis = Vec::new();
    for g in &d.vertices {
        let mut gf = DMatrix::zeros(nr, nz);
        gf.view_mut((0, 0), (nr, n + na + nv)).copy_from(g);
        for (kk, (l, _, _)) in d.uncertain.iter().enumerate() {
            gf.view_mut((0, n + na + nv + kk), (nr, 1)).copy_from(l);
        }
        let mut f = base.clone();
        for a in 0..nz {
            for bb in 0..nr {
                let mut m = DMatrix::zeros(nz, nz);
                m.row_mut(a).copy_from(&gf.row(bb));
                f.push(sym(m));
            }
        }
        lmis.push(Lmi {
            f0: &ctc + DMatrix::identity(nz, nz) * eps,
            f,
        });
    }
    // P ⪰ ε I.
    let mut fp = vec![DMatrix::zeros(n, n)];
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
        f0: DMatrix::identity(n, n) * 1e-9,
        f: fp,
    });
    let mut c = vec![0.0; nvars];
    c[0] = 1.0;
    let sdp = Sdp {
        c,
        lmis,
        nonneg: std::iter::once(0).chain((1 + np)..(1 + np + nk)).collect(),
    };
    let first = sdp.solve();
    let solved = |s: &SdpSolution| {
        matches!(s.status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            && s.x.iter().all(|x| x.is_finite())
    };
    // Second solve: γ² fixed 0.2 % above the optimum, the smallest eigenvalue margin t of
    // every vertex LMI maximised (t ≤ 1), so that the point verified below is strictly inside.
    let g_fix = first.x.first().copied().unwrap_or(0.0).max(0.0) * 1.004 + 1e-12;
    let mut sol = first.clone();
    if solved(&first) {
        let mut second = sdp.clone();
        let nv2 = nvars + 1;
        for l in second.lmis.iter_mut() {
            let d = l.f0.nrows();
            l.f.push(DMatrix::identity(d, d));
        }
        for l in second.lmis.iter_mut().skip(d.vertices.len()) {
            let last = l.f.len() - 1;
            l.f[last] = DMatrix::zeros(l.f0.nrows(), l.f0.nrows());
        }
        let mut cap_g = vec![DMatrix::zeros(1, 1); nv2];
        cap_g[0] = DMatrix::from_element(1, 1, 1.0);
        second.lmis.push(Lmi {
            f0: DMatrix::from_element(1, 1, -g_fix),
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
        let s2 = second.solve();
        if solved(&s2) {
            sol = SdpSolution {
                x: s2.x[..nvars].to_vec(),
                iterations: first.iterations + s2.iterations,
                ..s2
            };
        }
    }
    let status = format!("{:?}", sol.status);
    // Independent verification at the returned point, without the strictness term.
    let mut worst = f64::NEG_INFINITY;
    for l in &sdp.lmis[..d.vertices.len()] {
        let mut m = l.at(&sol.x);
        m -= DMatrix::identity(nz, nz) * eps;
        let m = (&m + m.transpose()) * 0.5;
        worst = worst.max(SymmetricEigen::new(m).eigenvalues.max());
    }
    let mut p = DMatrix::zeros(n, n);
    let mut v = 1;
    for j in 0..n {
        for i in 0..=j {
            p[(i, j)] = sol.x[v];
            p[(j, i)] = sol.x[v];
            v += 1;
        }
    }
    let pe = SymmetricEigen::new(p).eigenvalues;
    let (p_min, p_max) = (pe.min(), pe.max());
    let solved = matches!(
        sol.status,
        SolverStatus::Solved | SolverStatus::AlmostSolved
    );
    let margin = -worst / scale;
    let ok = solved && worst < 0.0 && p_min >= 0.0 && sol.x.iter().all(|x| x.is_finite());
    GainCertificate {
        status,
        iterations: sol.iterations,
        gamma: ok.then(|| sol.x[0].max(0.0).sqrt()),
        margin: if margin.is_finite() { margin } else { -1.0 },
        p_min,
        p_max,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_lag_has_its_dc_gain() {
        // ẋ = −x + v, z = x: H∞ norm 1. Descriptor: δẋ = a, −a − x + v = 0.
        let d = Descriptor {
            s: DMatrix::zeros(1, 1),
            t: DMatrix::identity(1, 1),
            c: DMatrix::identity(1, 1),
            vertices: vec![DMatrix::from_row_slice(1, 3, &[-1.0, -1.0, 1.0])],
            uncertain: vec![],
            nv: 1,
            sigma: 0.0,
        };
        let g = certify_gain(&d);
        let gamma = g.gamma.expect("certified");
        assert!((1.0..1.005).contains(&gamma), "{gamma} {g:?}");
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
            nv: 1,
            sigma: 0.0,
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
            nv: 1,
            sigma: 0.0,
        };
        let gamma = certify_gain(&d).gamma.expect("certified");
        assert!((2.0..2.01).contains(&gamma), "{gamma}");
    }
}

#[cfg(test)]
mod second_order {
    use super::*;

    #[test]
    fn mass_spring_damper_has_its_resonance_peak() {
        // a + ẋ + x = v, z = x: H∞ = 1 / √(1/4 + 1/2) = 1.1547 at ω² = 1/2.
        let mut s = DMatrix::zeros(2, 2);
        s[(0, 1)] = 1.0;
        let mut t = DMatrix::zeros(2, 1);
        t[(1, 0)] = 1.0;
        let mut c = DMatrix::zeros(1, 2);
        c[(0, 0)] = 1.0;
        let d = Descriptor {
            s,
            t,
            c,
            vertices: vec![DMatrix::from_row_slice(1, 4, &[-1.0, -1.0, -1.0, 1.0])],
            uncertain: vec![],
            nv: 1,
            sigma: 0.0,
        };
        let g = certify_gain(&d);
        let gamma = g.gamma.expect("certified");
        assert!(
            (1.1547005..1.1547005 * 1.005).contains(&gamma),
            "{gamma} {g:?}"
        );
    }
}
