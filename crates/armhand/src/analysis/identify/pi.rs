//! The Prandtl–Ishlinskii (PI) fit of a hysteretic finger from rising and falling
//! force–pressure sweeps (issue 29, item 5), and the test of three nested hysteresis
//! models by their lack of fit.
//!
//! **The model.** Per finger, over every reading of every sweep,
//!
//! ```text
//! y = a_1 p⁺ + a_2 p⁻ + Σ_{i=1}^{n} w_i F_{r_i}[p],     p⁺ = max(p, 0), p⁻ = min(p, 0),
//! ```
//!
//! the true finger of `[hand.fingers.hysteresis]` with `width_scale = 1`
//! ([`crate::model::hysteresis`]). The plays `F_{r_i}` run along each sweep's pressures in the
//! order the readings were taken (the data's order within a sweep).
//!
//! **Where a sweep starts.** Every sweep starts with every play at the far edge of its band
//! from the sweep's first move: for a sweep whose first reading is rising, `z_i = p_0 + r_i`
//! (`p_0` the sweep's first pressure), the state a descent to `p_0` from far above leaves —
//! the state the previous sweep's falling pass leaves in the paper's protocol (−16 → 40 →
//! −16 kPa) for every `r_i ≤ 28` kPa; for a falling-first sweep `z_i = p_0 − r_i`. So the
//! readings at `p_0` lie on the descending (ascending) major branch and every sweep starts
//! from the same state, which the bootstrap over sweeps needs. [`super::synthesize_pi`] draws data
//! from the same convention.
//!
//! **The threshold grid.** `r_i = i · span · (p_max − p_min) / n`, `i = 1 … n`: evenly spaced
//! up to the fraction `span` of the finger's pressure range. The threshold `r = 0` is left
//! out: `F_0[p] = p = p⁺ + p⁻` is a combination of the gains' columns, and its weight would
//! not be identifiable.
//!
//! **The estimate.** The weights are constrained `w_i ≥ 0` (a sum of plays with
//! non-negative weights is the classical PI operator: monotone, with the closed-form
//! inverse), the gains are free in sign, and the fit is the least-squares solution under
//! those constraints: non-negative least squares with two free variables, by the active-set
//! method of Lawson and Hanson (1974, ch. 23) on the normal equations. It is written here
//! rather than taken from a crate: the `nnls` crate works on `ndarray` matrices and
//! constrains every variable, and the bootstrap below solves the problem on sums of
//! per-sweep Gram matrices (`(n + 2)²` numbers a sweep), which is what makes a thousand
//! replicates cheap; Clarabel's QP would build a sparse problem per replicate.
//!
//! **Intervals.** A bootstrap over sweeps: `B` times, draw the finger's `K` sweeps with
//! replacement (ChaCha20 seeded with the seed, stream the finger's label), refit, and take
//! the `(1 − c)/2` and `(1 + c)/2` quantiles (linear interpolation, [`super::quantile_linear`])
//! of each weight, of each gain and of the total loop width `W = 2 Σ w_i r_i` (N: the gap
//! between the falling and the rising branch of a major loop at a pressure where every play
//! is dragged, the quantity the constant-width model's `w` estimates). Whole sweeps are
//! resampled, so a drift of the gains between sweeps and any correlation within a sweep are
//! carried into the intervals.
//!
//! **Which model.** Three nested linear models on all of the finger's readings, fitted by
//! unconstrained least squares (the normal equations scaled to a unit diagonal, rank by
//! their eigenvalues above 10⁻¹² of the largest; the residual sums of squares summed from
//! the residuals):
//! `none` (eq. 5: `p⁺`, `p⁻`), `width` (also `s / 2`, `s = −1` rising, `+1` falling: the
//! constant-width loop) and `pi` (also the plays). The test's `pi` model keeps the width
//! column, so the three are nested and each step is an exact F-test for Gaussian noise and
//! independent readings: `F = ((RSS_small − RSS_big) / (q_big − q_small)) / (RSS_big / (N −
//! q_big))`, `q` the model's rank. The chosen model is `pi` when the plays reduce the
//! residual beyond the constant width (p < α), otherwise `width` when the width reduces it
//! beyond eq. (5), otherwise `none`. The reported PI estimate is the constrained one above
//! (no width column: with `w_i ≥ 0` the plays carry the loop's width themselves).

use super::{f_test, quantile_linear, Direction, FTest, IdentifyError, Reading};
use crate::model::finger::FingerGains;
use crate::model::hysteresis::{Play, MAX_PLAYS};
use crate::operators::CausalOperator;
use nalgebra::{DMatrix, DVector};
use rand::{Rng as _, SeedableRng};
use rand_chacha::ChaCha20Rng;
use std::collections::BTreeMap;

/// Most bootstrap replicates.
pub const MAX_BOOTSTRAP: usize = 100_000;

/// The settings of the PI fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiSettings {
    /// Number of thresholds `n`, 1 … [`MAX_PLAYS`]; default 8.
    pub thresholds: usize,
    /// The largest threshold as a fraction of the pressure range, in (0, 1]; default 0.25.
    pub span: f64,
    /// Bootstrap replicates `B`, 1 … [`MAX_BOOTSTRAP`]; default 1000.
    pub bootstrap: usize,
    /// Seed of the bootstrap's generator; default 1.
    pub seed: u64,
}

impl Default for PiSettings {
    fn default() -> Self {
        PiSettings {
            thresholds: 8,
            span: 0.25,
            bootstrap: 1000,
            seed: 1,
        }
    }
}

impl PiSettings {
    /// Checks each setting's range.
    pub fn validate(&self) -> Result<(), IdentifyError> {
        let bad = |name, value, bound| Err(IdentifyError::Setting { name, value, bound });
        if !(1..=MAX_PLAYS).contains(&self.thresholds) {
            return bad(
                "pi_thresholds",
                self.thresholds as f64,
                "must lie in 1 … 256 (at most 256 plays per finger)",
            );
        }
        if !(self.span > 0.0 && self.span <= 1.0) {
            return bad(
                "pi_span",
                self.span,
                "must lie in (0, 1] (a fraction of the pressure range)",
            );
        }
        if !(1..=MAX_BOOTSTRAP).contains(&self.bootstrap) {
            return bad("bootstrap", self.bootstrap as f64, "must lie in 1 … 100000");
        }
        Ok(())
    }
}

/// One of the three nested hysteresis models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HysteresisModel {
    /// Eq. (5): `y = a_b p`.
    None,
    /// `y = a_b p + (w / 2) s`: a loop of constant width.
    ConstantWidth,
    /// `y = a_b p + Σ w_i F_{r_i}[p]`.
    PrandtlIshlinskii,
}

impl HysteresisModel {
    /// `"none"`, `"width"` or `"pi"`.
    pub fn name(self) -> &'static str {
        match self {
            HysteresisModel::None => "none",
            HysteresisModel::ConstantWidth => "width",
            HysteresisModel::PrandtlIshlinskii => "pi",
        }
    }
}

/// One model's unconstrained least-squares fit in the lack-of-fit comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelFit {
    /// The model.
    pub model: HysteresisModel,
    /// Its rank (parameters that the data determine).
    pub parameters: usize,
    /// Residual sum of squares, N².
    pub rss: f64,
    /// `√(RSS / (N − parameters))`, N.
    pub residual_std: f64,
}

/// The comparison of the three nested models.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LackOfFit {
    /// Readings in the comparison (all of the finger's).
    pub readings: usize,
    /// `none`, `width`, `pi` (the plays with the width column).
    pub models: [ModelFit; 3],
    /// `width` against `none`.
    pub width_vs_none: FTest,
    /// `pi` against `width`.
    pub pi_vs_width: FTest,
    /// `pi` against `none`.
    pub pi_vs_none: FTest,
    /// The chosen model.
    pub chosen: HysteresisModel,
}

/// Percentile intervals from the bootstrap over sweeps.
#[derive(Debug, Clone, PartialEq)]
pub struct PiIntervals {
    /// Replicates drawn.
    pub replicates: usize,
    /// Replicates whose fit failed (a resample without readings on a branch) and are left out.
    pub failed: usize,
    /// The seed.
    pub seed: u64,
    /// One interval per weight, N/kPa.
    pub weights: Vec<[f64; 2]>,
    /// The gains' intervals `[a_1, a_2]`, N/kPa.
    pub gains: [[f64; 2]; 2],
    /// The total width's interval, N.
    pub width: [f64; 2],
}

/// The PI fit of one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct PiFit {
    /// Readings fitted (all of the finger's).
    pub readings: usize,
    /// Sweeps.
    pub sweeps: usize,
    /// The thresholds `r_i`, kPa.
    pub thresholds: Vec<f64>,
    /// The weights `w_i ≥ 0`, N/kPa.
    pub weights: Vec<f64>,
    /// The gains `a_1`, `a_2` fitted with them, N/kPa.
    pub gains: FingerGains,
    /// `W = 2 Σ w_i r_i`, N.
    pub width: f64,
    /// Weights above zero.
    pub active: usize,
    /// `√(RSS / N)` of the constrained fit, N.
    pub residual_rms: f64,
    /// The bootstrap's intervals (`None` with a single sweep).
    pub intervals: Option<PiIntervals>,
    /// The three models' comparison.
    pub lack_of_fit: LackOfFit,
}

/// The threshold grid of [`PiSettings`] on the pressure range `[lo, hi]`, kPa.
pub fn threshold_grid(lo: f64, hi: f64, s: &PiSettings) -> Vec<f64> {
    let top = s.span * (hi - lo);
    (1..=s.thresholds)
        .map(|i| i as f64 * top / s.thresholds as f64)
        .collect()
}

/// The plays' initial state of a sweep that starts at `p0` in direction `d` (module doc).
pub fn sweep_start(p0: f64, d: Direction, r: f64) -> f64 {
    match d {
        Direction::Rising => p0 + r,
        Direction::Falling => p0 - r,
    }
}

/// The sweeps of a finger's readings: in order of first appearance, each a list of indices
/// into the readings in data order.
fn sweeps_of(readings: &[&Reading]) -> Vec<Vec<usize>> {
    let mut index: BTreeMap<u64, usize> = BTreeMap::new();
    let mut order: Vec<Vec<usize>> = Vec::new();
    for (k, rd) in readings.iter().enumerate() {
        let next = index.len();
        let i = *index.entry(rd.sweep).or_insert(next);
        if i == order.len() {
            order.push(Vec::new());
        }
        order[i].push(k);
    }
    order
}

/// Calls `f(row, y, sweep)` for every reading, sweep by sweep, with `row` its regressors:
/// `p⁺`, `p⁻`, `s / 2`, then the plays (run along the sweep from its start, module doc). One
/// row buffer: nothing of the size of the data is made.
fn for_each_row(
    readings: &[&Reading],
    sweeps: &[Vec<usize>],
    r: &[f64],
    mut f: impl FnMut(&[f64], f64, usize),
) {
    let mut row = vec![0.0; 3 + r.len()];
    let mut plays: Vec<Play> = Vec::with_capacity(r.len());
    for (si, rows) in sweeps.iter().enumerate() {
        let first = readings[rows[0]];
        plays.clear();
        for &ri in r {
            let z0 = sweep_start(first.pressure, first.direction, ri);
            // The grid's thresholds are finite and ≥ 0 and the start is finite: `new` accepts
            // them; the fallback (the identity play) is never taken.
            plays.push(Play::new(ri, z0).unwrap_or(
                Play::new(0.0, 0.0).unwrap_or_else(|_| {
                    unreachable!("the play of threshold 0 at state 0 is valid")
                }),
            ));
        }
        for &k in rows {
            let rd = readings[k];
            let p = rd.pressure;
            row[0] = p.max(0.0);
            row[1] = p.min(0.0);
            row[2] = 0.5 * rd.direction.sign();
            for (j, pl) in plays.iter_mut().enumerate() {
                row[3 + j] = CausalOperator::step(pl, &p);
            }
            f(&row, rd.force, si);
        }
    }
}

/// Per-sweep Gram matrices over every column (`p⁺, p⁻, s/2`, plays): `G = XᵀX`, `b = Xᵀy`.
struct Grams {
    g: Vec<DMatrix<f64>>,
    b: Vec<DVector<f64>>,
}

fn grams(readings: &[&Reading], sweeps: &[Vec<usize>], r: &[f64]) -> Grams {
    let dim = 3 + r.len();
    let mut g = vec![DMatrix::<f64>::zeros(dim, dim); sweeps.len()];
    let mut b = vec![DVector::<f64>::zeros(dim); sweeps.len()];
    for_each_row(readings, sweeps, r, |row, y, s| {
        for i in 0..dim {
            b[s][i] += row[i] * y;
            for j in 0..=i {
                g[s][(i, j)] += row[i] * row[j];
            }
        }
    });
    for m in &mut g {
        for i in 0..dim {
            for j in 0..i {
                m[(j, i)] = m[(i, j)];
            }
        }
    }
    Grams { g, b }
}

/// The columns of `g`, `b` in `cols`.
fn select(g: &DMatrix<f64>, b: &DVector<f64>, cols: &[usize]) -> (DMatrix<f64>, DVector<f64>) {
    let m = cols.len();
    (
        DMatrix::from_fn(m, m, |i, j| g[(cols[i], cols[j])]),
        DVector::from_fn(m, |i, _| b[cols[i]]),
    )
}

/// The normal equations scaled to a unit diagonal: `s_i = 1/√G_ii` (0 for an all-zero
/// column), `S G S` and `S b`.
fn unit_diagonal(g: &DMatrix<f64>, b: &DVector<f64>) -> (Vec<f64>, DMatrix<f64>, DVector<f64>) {
    let n = g.nrows();
    let scale: Vec<f64> = (0..n)
        .map(|i| {
            let d = g[(i, i)];
            if d > 0.0 {
                1.0 / d.sqrt()
            } else {
                0.0
            }
        })
        .collect();
    let gs = DMatrix::from_fn(n, n, |i, j| g[(i, j)] * scale[i] * scale[j]);
    let bs = DVector::from_fn(n, |i, _| b[i] * scale[i]);
    (scale, gs, bs)
}

/// Unconstrained least squares from the normal equations on the columns `cols`: the rank
/// (eigenvalues of the unit-diagonal Gram above 10⁻¹² of the largest, singular values above
/// 10⁻⁶ of the largest) and the minimum-norm coefficients (zero for an all-zero column).
fn unconstrained(g: &DMatrix<f64>, b: &DVector<f64>, cols: &[usize]) -> (usize, DVector<f64>) {
    let (g, b) = select(g, b, cols);
    let m = cols.len();
    let (scale, gs, bs) = unit_diagonal(&g, &b);
    let eig = gs.symmetric_eigen();
    let lmax = eig.eigenvalues.amax();
    let tol = 1e-12 * lmax;
    let mut x = DVector::<f64>::zeros(m);
    let mut rank = 0;
    for (k, &l) in eig.eigenvalues.iter().enumerate() {
        if l > tol && l > 0.0 {
            rank += 1;
            let v = eig.eigenvectors.column(k);
            x += v * (v.dot(&bs) / l);
        }
    }
    (rank, DVector::from_fn(m, |i, _| x[i] * scale[i]))
}

/// Most numbers the per-sweep Gram matrices of one finger may hold (2²⁵, 256 MiB): the
/// bootstrap keeps one `(n + 3)²` matrix a sweep.
pub const MAX_GRAM_NUMBERS: usize = 1 << 25;

/// Solves `min ½ xᵀ G x − bᵀ x` with `x_j ≥ 0` for `j ≥ free` (Lawson–Hanson's active set
/// on the normal equations, the problem scaled to a unit diagonal). `None` when the free
/// variables alone are not determined.
pub(crate) fn nnls_gram(g: &DMatrix<f64>, b: &DVector<f64>, free: usize) -> Option<DVector<f64>> {
    let n = g.nrows();
    let (scale, gs, bs) = unit_diagonal(g, b);
    if scale[..free].contains(&0.0) {
        return None;
    }
    let bnorm = bs.amax().max(f64::MIN_POSITIVE);
    let tol = 1e-12 * bnorm * n as f64;
    let solve = |set: &[usize]| -> Option<DVector<f64>> {
        let m = set.len();
        let a = DMatrix::from_fn(m, m, |i, j| gs[(set[i], set[j])]);
        let rhs = DVector::from_fn(m, |i, _| bs[set[i]]);
        let ch = a.cholesky()?;
        let z = ch.solve(&rhs);
        // A nearly singular pivot gives a useless solution: refuse it.
        z.iter().all(|v| v.is_finite()).then_some(z)
    };
    let mut passive: Vec<usize> = (0..free).collect();
    let mut excluded = vec![false; n];
    let mut x = DVector::<f64>::zeros(n);
    if free > 0 {
        let z = solve(&passive)?;
        for (i, &j) in passive.iter().enumerate() {
            x[j] = z[i];
        }
    }
    for _ in 0..(3 * n + 10) {
        let grad = &bs - &gs * &x;
        let pick = (free..n)
            .filter(|&j| !passive.contains(&j) && !excluded[j] && scale[j] > 0.0)
            .max_by(|&i, &j| grad[i].total_cmp(&grad[j]));
        let Some(j) = pick.filter(|&j| grad[j] > tol) else {
            break;
        };
        passive.push(j);
        let mut inner = 0;
        loop {
            inner += 1;
            let Some(z) = solve(&passive).filter(|_| inner < 3 * n + 10) else {
                // A column dependent on the passive ones: leave it out for good.
                passive.retain(|&k| k != j);
                excluded[j] = true;
                break;
            };
            let bad: Vec<usize> = (0..passive.len())
                .filter(|&i| passive[i] >= free && z[i] <= 0.0)
                .collect();
            if bad.is_empty() {
                x.fill(0.0);
                for (i, &k) in passive.iter().enumerate() {
                    x[k] = z[i];
                }
                break;
            }
            let mut alpha = f64::INFINITY;
            for &i in &bad {
                let k = passive[i];
                let den = x[k] - z[i];
                if den > 0.0 {
                    alpha = alpha.min(x[k] / den);
                }
            }
            if !alpha.is_finite() {
                alpha = 0.0;
            }
            for (i, &k) in passive.iter().enumerate() {
                x[k] += alpha * (z[i] - x[k]);
            }
            passive.retain(|&k| k < free || x[k] > 0.0);
            for k in free..n {
                if !passive.contains(&k) {
                    x[k] = 0.0;
                }
            }
        }
    }
    Some(DVector::from_fn(n, |i, _| x[i] * scale[i]))
}

fn solve_counts(gr: &Grams, counts: &[usize], cols: &[usize]) -> Option<DVector<f64>> {
    let dim = gr.b.first().map_or(0, |b| b.len());
    let mut g = DMatrix::<f64>::zeros(dim, dim);
    let mut b = DVector::<f64>::zeros(dim);
    for (k, &c) in counts.iter().enumerate() {
        if c > 0 {
            let cf = c as f64;
            g += &gr.g[k] * cf;
            b += &gr.b[k] * cf;
        }
    }
    let (g, b) = select(&g, &b, cols);
    nnls_gram(&g, &b, 2)
}

/// The PI fit of one finger's readings (module doc): `Ok(None)` when they do not have both
/// directions or the gains are not determined.
///
/// # Errors
///
/// [`IdentifyError::PiTooLarge`] when the per-sweep Gram matrices would hold more than
/// [`MAX_GRAM_NUMBERS`] numbers.
pub(crate) fn fit_pi(
    label: u64,
    readings: &[&Reading],
    confidence: f64,
    alpha: f64,
    s: &PiSettings,
) -> Result<Option<PiFit>, IdentifyError> {
    let has = |d| readings.iter().any(|r| r.direction == d);
    if !has(Direction::Rising) || !has(Direction::Falling) {
        return Ok(None);
    }
    let lo = readings
        .iter()
        .map(|r| r.pressure)
        .fold(f64::INFINITY, f64::min);
    let hi = readings
        .iter()
        .map(|r| r.pressure)
        .fold(f64::NEG_INFINITY, f64::max);
    if hi <= lo || !(hi - lo).is_finite() {
        return Ok(None);
    }
    let sweeps = sweeps_of(readings);
    let dim = 3 + s.thresholds;
    if (sweeps.len() as f64) * (dim * dim) as f64 > MAX_GRAM_NUMBERS as f64 {
        return Err(IdentifyError::PiTooLarge {
            finger: label,
            thresholds: s.thresholds,
            sweeps: sweeps.len(),
        });
    }
    let r = threshold_grid(lo, hi, s);
    let n = readings.len();
    let gr = grams(readings, &sweeps, &r);
    let all = vec![1; sweeps.len()];
    // The PI estimate's columns: p⁺, p⁻, the plays (no width column).
    let pi_cols: Vec<usize> = [0, 1].into_iter().chain(3..dim).collect();
    let Some(x) = solve_counts(&gr, &all, &pi_cols) else {
        return Ok(None);
    };
    let weights: Vec<f64> = x.iter().skip(2).copied().collect();
    let width = 2.0 * weights.iter().zip(&r).map(|(w, r)| w * r).sum::<f64>();

    // The three nested models, unconstrained, from the pooled normal equations; every
    // residual sum of squares is summed from the residuals themselves (a second pass over
    // the plays), not as yᵀy − bᵀx, which cancels.
    let mut g = DMatrix::<f64>::zeros(dim, dim);
    let mut b = DVector::<f64>::zeros(dim);
    for k in 0..sweeps.len() {
        g += &gr.g[k];
        b += &gr.b[k];
    }
    let none_cols = vec![0, 1];
    let width_cols = vec![0, 1, 2];
    let all_cols: Vec<usize> = (0..dim).collect();
    let fits: Vec<(usize, DVector<f64>)> = [&none_cols, &width_cols, &all_cols]
        .iter()
        .map(|c| unconstrained(&g, &b, c))
        .collect();
    let mut rss = [0.0f64; 4];
    let mut scale = 0.0f64;
    for_each_row(readings, &sweeps, &r, |row, y, _| {
        scale = scale.max(y.abs());
        for (m, cols) in [&none_cols, &width_cols, &all_cols].iter().enumerate() {
            let f: f64 = cols
                .iter()
                .zip(fits[m].1.iter())
                .map(|(&c, x)| row[c] * x)
                .sum();
            rss[m] += (y - f).powi(2);
        }
        let f: f64 = pi_cols.iter().zip(x.iter()).map(|(&c, x)| row[c] * x).sum();
        rss[3] += (y - f).powi(2);
    });
    let model = |i: usize, m| ModelFit {
        model: m,
        parameters: fits[i].0,
        rss: rss[i],
        residual_std: (rss[i] / n.saturating_sub(fits[i].0).max(1) as f64).sqrt(),
    };
    let models = [
        model(0, HysteresisModel::None),
        model(1, HysteresisModel::ConstantWidth),
        model(2, HysteresisModel::PrandtlIshlinskii),
    ];
    let nested = |small: &ModelFit, big: &ModelFit| {
        let q = big.parameters.saturating_sub(small.parameters).max(1);
        let den = n.saturating_sub(big.parameters).max(1);
        f_test(small.rss - big.rss, q, big.rss, den, scale, alpha)
    };
    let width_vs_none = nested(&models[0], &models[1]);
    let pi_vs_width = nested(&models[1], &models[2]);
    let pi_vs_none = nested(&models[0], &models[2]);
    let chosen = if pi_vs_width.rejected {
        HysteresisModel::PrandtlIshlinskii
    } else if width_vs_none.rejected {
        HysteresisModel::ConstantWidth
    } else {
        HysteresisModel::None
    };

    // The bootstrap over sweeps.
    let k = sweeps.len();
    let intervals = (k > 1).then(|| {
        let mut rng = ChaCha20Rng::seed_from_u64(s.seed);
        rng.set_stream(label);
        let mut draws: Vec<Vec<f64>> = vec![Vec::with_capacity(s.bootstrap); r.len() + 3];
        let mut counts = vec![0usize; k];
        let mut failed = 0;
        for _ in 0..s.bootstrap {
            counts.fill(0);
            for _ in 0..k {
                counts[rng.random_range(0..k)] += 1;
            }
            let Some(xb) = solve_counts(&gr, &counts, &pi_cols) else {
                failed += 1;
                continue;
            };
            draws[0].push(xb[0]);
            draws[1].push(xb[1]);
            let mut wb = 0.0;
            for (j, ri) in r.iter().enumerate() {
                draws[3 + j].push(xb[2 + j]);
                wb += 2.0 * xb[2 + j] * ri;
            }
            draws[2].push(wb);
        }
        let lo_q = 0.5 * (1.0 - confidence);
        let hi_q = 0.5 * (1.0 + confidence);
        let iv = |v: &[f64]| [quantile_linear(v, lo_q), quantile_linear(v, hi_q)];
        PiIntervals {
            replicates: s.bootstrap,
            failed,
            seed: s.seed,
            weights: draws[3..].iter().map(|v| iv(v)).collect(),
            gains: [iv(&draws[0]), iv(&draws[1])],
            width: iv(&draws[2]),
        }
    });
    Ok(Some(PiFit {
        readings: n,
        sweeps: k,
        active: weights.iter().filter(|w| **w > 0.0).count(),
        thresholds: r,
        weights,
        gains: FingerGains {
            positive: x[0],
            negative: x[1],
        },
        width,
        residual_rms: (rss[3] / n as f64).sqrt(),
        intervals,
        lack_of_fit: LackOfFit {
            readings: n,
            models,
            width_vs_none,
            pi_vs_width,
            pi_vs_none,
            chosen,
        },
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nnls_matches_a_known_answer() {
        // min ‖A x − y‖², x_2, x_3 ≥ 0, x_1 free: A = I₃, y = (−1, 2, −3) → (−1, 2, 0).
        let g = DMatrix::<f64>::identity(3, 3);
        let b = DVector::from_vec(vec![-1.0, 2.0, -3.0]);
        let x = nnls_gram(&g, &b, 1).expect("determined");
        assert_eq!(x.as_slice(), &[-1.0, 2.0, 0.0]);
        // A correlated problem: A = [[1, 1], [0, 1], [1, 0]], y = (1, −1, 2), x_2 ≥ 0.
        // The unconstrained solution has x_2 = −4/3 < 0, so x_2 = 0 and x_1 = 3/2.
        let a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 0.0, 1.0, 1.0, 0.0]);
        let y = DVector::from_vec(vec![1.0, -1.0, 2.0]);
        let x = nnls_gram(&(a.transpose() * &a), &(a.transpose() * y), 1).expect("determined");
        assert!((x[0] - 1.5).abs() < 1e-14 && x[1] == 0.0, "{x}");
    }

    #[test]
    fn the_grid_leaves_out_zero() {
        let s = PiSettings {
            thresholds: 4,
            span: 0.25,
            ..PiSettings::default()
        };
        assert_eq!(threshold_grid(-16.0, 40.0, &s), [3.5, 7.0, 10.5, 14.0]);
    }
}
