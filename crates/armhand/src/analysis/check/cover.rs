//! The cover of the δ box's physical part (`check --certify-box`): simplices of true arms,
//! each certified on its own — condition (4)'s bound `U` from a storage affine in δ over the
//! cell and one multiplier, written at its four vertices (so holding on their hull), the true
//! inner loop's storage, and the region by the bound between the cell's vertices
//! ([`super::region`]).
//!
//! **The set.** The arms the cover aims at are the physical ones (`M̃(θ) ≻ 0` for every `θ`)
//! whose fastest inner mode the proof's runs resolve: `λ_min(M̃(θ2)) ≥ λ_res` at both ends of
//! the region's elbow range ([`super::region::least_resolved_inertia`]). Both are convex in
//! `Z̃` (LMIs), so in `δ`, and for fixed `(δ2, δ3)` each is a lower bound on `δ1` (the
//! matrices are affine in `Z̃1` with a positive coefficient): the volumes are integrals over
//! `(δ2, δ3)` of an interval's length, taken on a 400² midpoint grid. The physical arms below
//! `λ_res` (the singular layer) are reported apart, not counted either way.
//!
//! **The cells.** Cones from one interior arm `c` (the set's centroid): the box's surface is
//! cut into triangles (two per face, then halved four ways where it pays) and each surface
//! point `p` is moved along the ray from `c` to the set's boundary (bisection), so every
//! vertex is in the set and, by convexity, every cell too; the triangles with the largest
//! gain in volume are refined first until the cells hold [`TARGET`] of the set or there are
//! the cells asked for. On the box's flat faces the cells are exact; the gap is the curved boundary's
//! chord error, named as `gap_share`.
//!
//! **Work done once.** The vertices' runs of the region proof are made once per arm and step
//! and shared between the cells (and a halved cell's children) through one
//! [`region::RunCache`]. So are the bounds of single arms: when a cell's bound fails, each of
//! its vertices' own bound on `Q` is solved once per arm; a vertex whose bound is `≥ 1` cannot
//! be in any certified cell, so the cell is halved toward it ([`MAX_SPLITS_TOWARD_AN_ARM`])
//! and the half that keeps it fails without an SDP. Each cell solves its own two SDPs: a
//! storage and multiplier found for one cell, carried over to a neighbour and checked at its
//! vertices, did not verify on the paper's arm (the lemma's optimum leaves a relative margin
//! of 1e-7 to 1e-11, measured), so no cell's SDP is shared. A time budget
//! ([`super::CheckWatch`]) stops the work between cells (and an SDP within its limit): those
//! not begun are `not done`.

use super::region::{self, RegionProof, RunCache};
use super::{cert, CheckWatch};
use crate::model::arm::ArmParams;
use crate::rcf::arm::A1;
use crate::scenario::RegionSpec;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The share of the resolvable set the cells' geometry aims at before they are certified.
pub const TARGET: f64 = 0.985;

/// How many times a cell whose proof fails is halved at its longest edge (each half then
/// proved on its own: the bound on `Q` and the region's residual both shrink with the cell).
pub const MAX_SPLITS: usize = 2;

/// How many times a cell that holds an arm whose own bound on `Q` is `≥ 1` (a vertex) is
/// halved toward that arm: at the longest of the edges that meet there, so that one half is
/// free of it. The half that keeps it fails without an SDP (the cell's bound is at least the
/// arm's), so each halving costs one cell's SDPs: the failed volume around such an arm is
/// `2^−MAX_SPLITS_TOWARD_AN_ARM` of its first cell's.
pub const MAX_SPLITS_TOWARD_AN_ARM: usize = 4;

/// The two halves of the simplex `v` cut at the midpoint of its longest edge (with `at`, of
/// the longest of the edges that meet at vertex `at`).
fn bisect(v: &[[f64; 3]; 4], at: Option<usize>) -> [[[f64; 3]; 4]; 2] {
    let mut best = (0, 1, -1.0);
    for i in 0..4 {
        for j in i + 1..4 {
            if at.is_some_and(|a| a != i && a != j) {
                continue;
            }
            let d = sub(&v[i], &v[j]);
            let l = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if l > best.2 {
                best = (i, j, l);
            }
        }
    }
    let (i, j, _) = best;
    let m: [f64; 3] = std::array::from_fn(|k| 0.5 * (v[i][k] + v[j][k]));
    let (mut a, mut b) = (*v, *v);
    a[i] = m;
    b[j] = m;
    [a, b]
}

/// The most cells a cover may be asked for ([`super::CheckSettings::cover_cells`]).
pub const MAX_CELLS: usize = 4096;

/// Where a cell stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CellStatus {
    /// `U < 1`, the inner loop and the region proved for every arm of the cell.
    Certified,
    /// Refused before the LMI (an inner loop not stable frozen at some posture).
    Refused,
    /// No verified bound on `Q` below 1.
    BoundFails,
    /// No verified storage of the inner loop.
    InnerLoopFails,
    /// The region not proved by the bound.
    RegionFails,
    /// Not begun within the time budget.
    NotDone,
}

/// One cell of the cover: a simplex of true arms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoverCell {
    /// Its vertices' `δ`.
    pub vertices: [[f64; 3]; 4],
    /// Its volume's share of the box's physical part.
    pub share: f64,
    /// How many times it was halved from a cell of the first geometry (whose proof failed).
    pub splits: usize,
    /// Whether it is certified, and if not, why not.
    pub status: CellStatus,
    /// The certified bound `U` on `Q` over the cell.
    pub upper_bound: Option<f64>,
    /// The certified incremental gain of the true inner loop over the cell (rad/(N·m)).
    pub inner_gain: Option<f64>,
    /// The decay rate `α` (1/s) of the inner loop's storage the region proof used
    /// ([`cert::certify_inner_loop_decaying`]; 0: a storage that never forgets).
    pub storage_decay: Option<f64>,
    /// The region proof's smallest relative margin (when it holds) and its cells.
    pub region_margin: Option<f64>,
    /// The region proof's cells (halvings where one piece does not close).
    pub region_cells: usize,
    /// `min(1 − U, region margin)` for a certified cell: how far it is from failing.
    pub margin: Option<f64>,
    /// Why not, in words (the bound's value, the solver's status, the proof's reason).
    pub why_not: Option<String>,
    /// After a failed bound on `Q`: the largest of its vertices' own bounds (each arm alone;
    /// `≥ 1`: no cell holding that arm is certified by this bound, however small). `None`:
    /// not computed (the bound held, or the cell was refused) or not verified (`why_not`).
    #[serde(default)]
    pub vertex_bound: Option<f64>,
}

/// The cover and its shares (each of the box's physical part); read back from a check's
/// JSON by `armhand report`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cover {
    /// The declared δ box, `(lo, hi)` per parameter.
    pub delta_box: [(f64, f64); 3],
    /// The physical part's share of the box's volume.
    pub physical_share_of_box: f64,
    /// `λ_res` (kg·m²): the least `λ_min(M̃)` the proof resolves.
    pub resolved_inertia: f64,
    /// Physical arms with `λ_min(M̃) < λ_res`: too close to singular, reported apart.
    pub singular_share: f64,
    /// The cones' apex.
    pub center: [f64; 3],
    /// Certified.
    pub certified_share: f64,
    /// In cells that are not certified (refused, failed).
    pub failed_share: f64,
    /// Of `failed_share`: in cells that hold an arm whose own bound on `Q` is `≥ 1` (or did
    /// not verify): where this bound fails at a point, not for want of a smaller cell.
    #[serde(default)]
    pub failed_at_an_arm_share: f64,
    /// In cells the budget left undone.
    pub not_done_share: f64,
    /// Resolvable arms outside every cell (the chord error at the curved boundary).
    pub gap_share: f64,
    /// `certified_share / (1 − singular_share)`: of the arms the proof can resolve.
    pub certified_share_of_resolved: f64,
    /// SDPs solved (the bound on `Q` and the inner loop's storage per cell, and the bound of
    /// each vertex of a cell whose bound failed, once per arm).
    pub sdps: usize,
    /// The region proof's vertex runs made, and taken from the cache.
    pub runs_made: usize,
    /// Vertex runs reused from the cache.
    pub runs_reused: usize,
    /// The cells, largest first.
    pub cells: Vec<CoverCell>,
}

impl Cover {
    /// The certified cells.
    pub fn certified(&self) -> impl Iterator<Item = &CoverCell> {
        self.cells
            .iter()
            .filter(|c| c.status == CellStatus::Certified)
    }
}

/// The fixed parts of the problem: the model, the loop and the run the proof speaks of.
pub struct Problem<'a> {
    /// The model arm.
    pub model: &'a ArmParams,
    /// `A1`.
    pub a1: &'a A1,
    /// The inner part of `A1`.
    pub inner: &'a A1,
    /// The region.
    pub region: &'a RegionSpec,
    /// `Q`'s exponential weight (1/s) and the horizon (s).
    pub sigma: f64,
    /// The horizon (s).
    pub horizon: f64,
    /// `Q ≡ 0` (no bound on `Q` needed).
    pub all_inner: bool,
    /// The nominal run of the region proof.
    pub nominal: &'a region::Nominal<'a>,
}

/// The arms the cover aims at: for fixed `(δ2, δ3)`, the least `δ1` (`None`: none).
struct Set {
    z: [f64; 3],
    /// The two ends of `cos θ2` over the region.
    cos: [f64; 2],
    /// `λ_res` (0 for the physical part itself).
    lambda: f64,
}

impl Set {
    /// The least `Z̃1` for `(Z̃2, Z̃3)`: `Z̃3 > 0`, `Z̃3 (Z̃1 − Z̃3) > Z̃2²`, `Z̃1 > 2 Z̃2`, and with
    /// `λ > 0`, `M̃(c) − λ I ⪰ 0` at both ends `c`.
    fn z1_floor(&self, z2: f64, z3: f64) -> Option<f64> {
        if z3 <= self.lambda || z3 <= 0.0 {
            return None;
        }
        let mut f = (z3 + z2 * z2 / z3).max(2.0 * z2);
        if self.lambda > 0.0 {
            for c in self.cos {
                let m12 = z3 + z2 * c;
                f = f.max(self.lambda - 2.0 * z2 * c + m12 * m12 / (z3 - self.lambda));
            }
        }
        Some(f)
    }

    /// The least `δ1` at `(δ2, δ3)` (`Z1 > 0` for a physical model).
    fn d1_floor(&self, d2: f64, d3: f64) -> Option<f64> {
        self.z1_floor(self.z[1] * (1.0 + d2), self.z[2] * (1.0 + d3))
            .map(|f| f / self.z[0] - 1.0)
    }

    fn contains(&self, d: &[f64; 3]) -> bool {
        self.d1_floor(d[1], d[2]).is_some_and(|f| d[0] > f)
    }

    /// Its volume inside the box `b`, as a share of the box's.
    fn share_of_box(&self, b: &[(f64, f64); 3]) -> f64 {
        const N: usize = 400;
        let w = [b[1].1 - b[1].0, b[2].1 - b[2].0];
        let mut sum = 0.0;
        for i in 0..N {
            let d2 = b[1].0 + w[0] * (i as f64 + 0.5) / N as f64;
            for j in 0..N {
                let d3 = b[2].0 + w[1] * (j as f64 + 0.5) / N as f64;
                if let Some(f) = self.d1_floor(d2, d3) {
                    sum += (b[0].1 - f.max(b[0].0)).max(0.0);
                }
            }
        }
        sum / (N * N) as f64 / (b[0].1 - b[0].0)
    }
}

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// The volume of the simplex `v`.
fn volume(v: &[[f64; 3]; 4]) -> f64 {
    let (a, b, c) = (sub(&v[1], &v[0]), sub(&v[2], &v[0]), sub(&v[3], &v[0]));
    (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0]))
        .abs()
        / 6.0
}

/// Whether `p` lies in the simplex `v` (barycentric coordinates ≥ −1e-12).
pub fn in_cell(v: &[[f64; 3]; 4], p: &[f64; 3]) -> bool {
    let m = nalgebra::Matrix3::from_fn(|i, j| v[j + 1][i] - v[0][i]);
    let Some(inv) = m.try_inverse() else {
        return false;
    };
    let l = inv * nalgebra::Vector3::from(sub(p, &v[0]));
    l.iter().all(|x| *x >= -1e-12) && l.sum() <= 1.0 + 1e-12
}

/// Where the ray from `c` to `p` leaves `set` (the last point of 60 bisection steps inside
/// it), or `p` itself when it is inside.
fn exit_point(set: &Set, c: [f64; 3], p: &[f64; 3]) -> [f64; 3] {
    if set.contains(p) {
        return *p;
    }
    let at = |t: f64| std::array::from_fn(|i| c[i] + t * (p[i] - c[i]));
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        if set.contains(&at(m)) {
            lo = m;
        } else {
            hi = m;
        }
    }
    at(lo)
}

/// The cells' geometry: cones from `c` over the box's surface triangles, moved onto the set.
fn cells(
    set: &Set,
    b: &[(f64, f64); 3],
    c: [f64; 3],
    target_volume: f64,
    max_cells: usize,
) -> Vec<[[f64; 3]; 4]> {
    // Each surface point's exit, found once: the triangles' corners and midpoints are shared
    // by neighbours, and a triangle's children are measured before it is split.
    let exits = std::cell::RefCell::new(std::collections::HashMap::<[u64; 3], [f64; 3]>::new());
    let exit = |p: &[f64; 3]| -> [f64; 3] {
        let key = p.map(f64::to_bits);
        if let Some(e) = exits.borrow().get(&key) {
            return *e;
        }
        let e = exit_point(set, c, p);
        exits.borrow_mut().insert(key, e);
        e
    };
    let cone = |t: &[[f64; 3]; 3]| -> ([[f64; 3]; 4], f64) {
        let v = [c, exit(&t[0]), exit(&t[1]), exit(&t[2])];
        let vol = volume(&v);
        (v, vol)
    };
    let mid = |a: &[f64; 3], b: &[f64; 3]| std::array::from_fn(|i| 0.5 * (a[i] + b[i]));
    let split = |t: &[[f64; 3]; 3]| -> [[[f64; 3]; 3]; 4] {
        let (m01, m12, m20) = (mid(&t[0], &t[1]), mid(&t[1], &t[2]), mid(&t[2], &t[0]));
        [
            [t[0], m01, m20],
            [m01, t[1], m12],
            [m20, m12, t[2]],
            [m01, m12, m20],
        ]
    };
    // Two triangles per face of the box.
    let mut tris: Vec<[[f64; 3]; 3]> = Vec::new();
    for ax in 0..3 {
        let (o1, o2) = ((ax + 1) % 3, (ax + 2) % 3);
        for s in [b[ax].0, b[ax].1] {
            let q = |u: usize, w: usize| {
                let mut x = [0.0; 3];
                x[ax] = s;
                x[o1] = if u == 0 { b[o1].0 } else { b[o1].1 };
                x[o2] = if w == 0 { b[o2].0 } else { b[o2].1 };
                x
            };
            tris.push([q(0, 0), q(1, 0), q(1, 1)]);
            tris.push([q(0, 0), q(1, 1), q(0, 1)]);
        }
    }
    // Refine the triangle whose four children gain the most volume, until the target.
    struct Tri {
        t: [[f64; 3]; 3],
        vol: f64,
        gain: f64,
    }
    let make = |t: [[f64; 3]; 3]| {
        let vol = cone(&t).1;
        let kids: f64 = split(&t).iter().map(|k| cone(k).1).sum();
        Tri {
            t,
            vol,
            gain: kids - vol,
        }
    };
    let mut live: Vec<Tri> = tris.into_iter().map(make).collect();
    loop {
        let total: f64 = live.iter().map(|t| t.vol).sum();
        if total >= target_volume || live.len() + 3 > max_cells {
            break;
        }
        let Some((i, best)) = live
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.gain.total_cmp(&b.1.gain))
        else {
            break;
        };
        if best.gain <= 1e-15 * target_volume {
            break;
        }
        let t = live.swap_remove(i).t;
        live.extend(split(&t).into_iter().map(make));
    }
    let tiny = 1e-12 * (b[0].1 - b[0].0) * (b[1].1 - b[1].0) * (b[2].1 - b[2].0);
    let mut out: Vec<([[f64; 3]; 4], f64)> = live
        .iter()
        .map(|t| cone(&t.t))
        .filter(|(_, v)| *v > tiny)
        .collect();
    // Largest first (what a budget leaves undone is the smallest); ties by their vertices.
    out.sort_by(|a, b| {
        b.1.total_cmp(&a.1)
            .then_with(|| format!("{:?}", a.0).cmp(&format!("{:?}", b.0)))
    });
    out.into_iter().map(|(v, _)| v).collect()
}

/// `λ_min(M̃)` of the arm `a` at the worse of the region's two ends of `cos θ2` (kg·m²): how
/// far it is from the singular boundary.
fn least_inertia(a: &ArmParams, cos: &[f64; 2]) -> f64 {
    cos.iter()
        .map(|c| {
            nalgebra::SymmetricEigen::new(a.mass_matrix_cos(*c))
                .eigenvalues
                .min()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A cell waiting in the [`WorkQueue`].
#[derive(Debug, Clone, Copy)]
struct Queued {
    v: [[f64; 3]; 4],
    /// How many times it was halved.
    depth: usize,
    /// Its place in the first geometry (largest first); halves: 0.
    rank: usize,
    /// The bound `U` its failed parent reached (∞: none verified); 0 for the first geometry.
    parent_u: f64,
    /// The least `λ_min(M̃)` over its vertices (kg·m²).
    inertia: f64,
    /// A vertex whose own bound on `Q` is `≥ 1` (`None`: not verified), found when its parent
    /// failed: the cell fails without an SDP.
    arm: Option<ArmBound>,
}

/// An arm (a vertex) and its own bound on `Q`, `None` when no bound verified.
type ArmBound = ([f64; 3], Option<f64>);

/// Whether an arm's own bound on `Q` fails (`≥ 1`, or none verified): no cell holding it is
/// certified.
fn fails_alone(u: Option<f64>) -> bool {
    u.is_none_or(|u| u >= 1.0)
}

impl Queued {
    fn initial(v: [[f64; 3]; 4], rank: usize) -> Self {
        Queued {
            v,
            depth: 0,
            rank,
            parent_u: 0.0,
            inertia: 0.0,
            arm: None,
        }
    }

    fn half(v: [[f64; 3]; 4], depth: usize, parent_u: f64, inertia: f64) -> Self {
        Queued {
            v,
            depth,
            rank: 0,
            parent_u,
            inertia,
            arm: None,
        }
    }

    /// The same cell, known to hold `arm` when it holds it as a vertex.
    fn holding(mut self, arm: Option<ArmBound>) -> Self {
        self.arm = arm.filter(|(d, _)| self.v.contains(d));
        self
    }

    /// Which of two cells is taken first: level by level (every cell of the first geometry,
    /// in its order, largest first; then every half, then every quarter); within a level,
    /// the larger (the share at stake), then the one whose failed parent came nearest to
    /// `U < 1` (a bound that was never verified last), then the one farther from the
    /// singular boundary (the larger least `λ_min(M̃)` of its vertices: `U` grows as it
    /// falls; the two halves of one cell are told apart by it), then by the vertices' bits
    /// (a total order of the cells alone: the same cells are taken in the same order
    /// whatever the threads' timing).
    fn first(&self, o: &Self) -> std::cmp::Ordering {
        let bits = |q: &Self| q.v.map(|p| p.map(f64::to_bits));
        // The volume to 1e-6 in its logarithm: two halves of one cell are equal.
        let size = |q: &Self| (volume(&q.v).log2() * 1e6).round() as i64;
        self.depth
            .cmp(&o.depth)
            .then(self.rank.cmp(&o.rank))
            .then(size(o).cmp(&size(self)))
            .then(self.parent_u.total_cmp(&o.parent_u))
            .then(o.inertia.total_cmp(&self.inertia))
            .then_with(|| bits(self).cmp(&bits(o)))
    }
}

/// The cells waiting to be certified, taken in [`Queued::first`]'s order.
///
/// The budget goes where a cell can succeed, measured on the paper's box (docs/check.md): a
/// cell not yet tried at a level is twice the size of one of the next level, so a level is
/// finished before the next (taking the quarters of a near miss before the halves of the
/// other failures spent the budget on cells of 0.7 % that missed again at `U = 1.01`);
/// within a level the larger first (ordering the halves by their parent's `U` alone took a
/// half of 0.2 % before halves of 4.5 %, and certified less at the same CPU time); among
/// equals, a half of a cell whose `U` missed 1 by little before a half of one far above 1,
/// and the half farther from the singular boundary (where one arm alone has `U ≥ 1` below
/// `λ_min ≈ 5e-3 kg·m²`) first. Before (2026-12-24) the halves were taken in the order their
/// parents failed, which the threads' timing sets.
#[derive(Default)]
struct WorkQueue(Vec<Queued>);

impl WorkQueue {
    fn push(&mut self, q: Queued) {
        self.0.push(q);
    }

    /// The first cell by [`Queued::first`] (a scan: the queue holds at most a few hundred).
    fn pop(&mut self) -> Option<Queued> {
        let i = (0..self.0.len()).min_by(|&a, &b| self.0[a].first(&self.0[b]))?;
        Some(self.0.swap_remove(i))
    }
}

/// A cell, how many times it was halved, and what its certification found.
type Done = ([[f64; 3]; 4], usize, Option<CellWork>);

/// What one cell's certification found (`None` fields: not reached).
struct CellWork {
    refusal: Option<String>,
    upper: Option<f64>,
    bound_why_not: Option<String>,
    /// After a failed bound: its worst vertex's own bound (the vertex, `≥ 1` or unverified),
    /// or `Some((_, Some(u)))` with `u < 1` the largest when every vertex holds alone.
    arm: Option<(usize, ArmBound)>,
    inner: Option<f64>,
    decay: f64,
    proof: Option<RegionProof>,
}

/// Builds and certifies the cover of the box `b` (every side of positive width) with at most
/// `max_cells` cells (at least the box's twelve surface triangles), `None` when the box has no
/// resolvable interior arm. `watch`: progress and the budget.
pub fn cover(
    p: &Problem<'_>,
    b: &[(f64, f64); 3],
    max_cells: usize,
    watch: &dyn CheckWatch,
) -> Option<Cover> {
    let cos = [p.region.theta2[0].cos(), p.region.theta2[1].cos()];
    let lambda = region::least_resolved_inertia(p.nominal);
    let [physical, set] = [0.0, lambda].map(|lambda| Set {
        z: p.model.z,
        cos,
        lambda,
    });
    let box_volume = (b[0].1 - b[0].0) * (b[1].1 - b[1].0) * (b[2].1 - b[2].0);
    let phys_share = physical.share_of_box(b);
    let res_share = set.share_of_box(b);
    if box_volume.is_nan() || box_volume <= 0.0 || res_share <= 0.0 {
        return None;
    }
    let phys_volume = phys_share * box_volume;
    // The apex: the centroid of the set's points of a 24³ midpoint grid.
    const G: usize = 24;
    let span = |i: usize, k: usize| b[i].0 + (b[i].1 - b[i].0) * (k as f64 + 0.5) / G as f64;
    let (mut sum, mut n) = ([0.0; 3], 0usize);
    for k in 0..G * G * G {
        let d = [span(0, k / (G * G)), span(1, k / G % G), span(2, k % G)];
        if set.contains(&d) {
            (0..3).for_each(|i| sum[i] += d[i]);
            n += 1;
        }
    }
    if n == 0 {
        return None;
    }
    let center = sum.map(|s| s / n as f64);
    if !set.contains(&center) {
        return None;
    }
    let geometry = cells(&set, b, center, TARGET * res_share * box_volume, max_cells);
    let weight = (p.sigma * p.horizon).exp();
    let cache = RunCache::default();
    let done = std::sync::atomic::AtomicU64::new(0);
    let sdps = std::sync::atomic::AtomicU64::new(0);
    // Each cell on its own: its bound on Q and its inner loop's storage (two SDPs, side by
    // side), then its region from that storage. The cells are taken from one queue
    // ([`WorkQueue`]: level by level, the first geometry largest first, then the halves by
    // their estimate of success) by as many workers as the pool has threads; a cell that
    // fails for want of size (its bound, its inner loop or its region) is halved at its
    // longest edge and its two halves queued, up to MAX_SPLITS times.
    // Each arm's own bound on `Q` (the certificate of that true arm alone), once per arm,
    // solved at the vertices of a cell whose bound fails: it tells an arm no cell holding it
    // can certify (its own bound `≥ 1`: a cell's is at least its vertices') from a hull the
    // cell's storage is too loose on. `Err`: the budget stopped its SDP.
    let arms: std::sync::Mutex<std::collections::HashMap<[u64; 3], Option<f64>>> =
        Default::default();
    let arm_bound = |d: &[f64; 3]| -> Result<Option<f64>, ()> {
        let key = d.map(f64::to_bits);
        if let Some(u) = arms.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(*u);
        }
        let t = [p.model.perturbed(*d)];
        let g = cert::certify_watched(p.model, &t, p.a1, p.inner, p.region, p.sigma, watch);
        if g.status == super::lmi::SdpStatus::MaxTime {
            return Err(());
        }
        let u = g.gamma.map(|g| g * weight);
        arms.lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, u);
        Ok(u)
    };
    let arm_words = |(d, u): &ArmBound| {
        let at = format!(
            "the arm at its vertex δ = ({:.3}, {:.3}, {:.3})",
            d[0], d[1], d[2]
        );
        match u {
            Some(u) => format!(
                "{at} alone has U = {u:.4} ≥ 1: no cell holding it is certified by this bound"
            ),
            None => format!("{at} alone has no verified bound on Q"),
        }
    };
    let one = |q: &Queued| -> Option<CellWork> {
        let v = &q.v;
        if watch.seconds_left().is_some_and(|s| s <= 0.0) {
            watch.stopped("the cover: cells not begun within the time budget (estimated)");
            return None;
        }
        let ts: Vec<ArmParams> = v.iter().map(|d| p.model.perturbed(*d)).collect();
        if let Some(r) = ts
            .iter()
            .find_map(|t| cert::inner_loop_refusal(t, p.inner, p.region))
        {
            return Some(CellWork {
                refusal: Some(r.to_string()),
                upper: None,
                bound_why_not: None,
                arm: None,
                inner: None,
                decay: 0.0,
                proof: None,
            });
        }
        // A vertex its parent found failing alone: no SDP.
        if let Some(arm) = q.arm {
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            watch.progress("the cover: cells done", k);
            return Some(CellWork {
                refusal: None,
                upper: None,
                bound_why_not: Some(arm_words(&arm)),
                arm: v.iter().position(|d| *d == arm.0).map(|i| (i, arm)),
                inner: None,
                decay: 0.0,
                proof: None,
            });
        }
        sdps.fetch_add(
            1 + !p.all_inner as u64,
            std::sync::atomic::Ordering::Relaxed,
        );
        let (bound, (inner, decay)) = rayon::join(
            || {
                (!p.all_inner).then(|| {
                    cert::certify_watched(p.model, &ts, p.a1, p.inner, p.region, p.sigma, watch)
                })
            },
            || cert::certify_inner_loop_decaying(&ts, p.inner, p.region, watch),
        );
        // An SDP the budget stopped leaves the cell not done, not failed.
        let stopped = |s: super::lmi::SdpStatus| s == super::lmi::SdpStatus::MaxTime;
        if stopped(inner.status) || bound.as_ref().is_some_and(|g| stopped(g.status)) {
            return None;
        }
        let (upper, mut bound_why_not) = match &bound {
            None => (Some(0.0), None),
            Some(g) => {
                let u = g.gamma.map(|g| g * weight);
                let why = match u {
                    Some(u) if u < 1.0 => None,
                    Some(u) => Some(format!("U = {u:.4} ≥ 1 (Clarabel {})", g.status)),
                    None => Some(format!("no verified bound on Q (Clarabel {})", g.status)),
                };
                (u, why)
            }
        };
        // A failed bound: its vertices alone, the worst first (unverified worst, then the
        // larger `U`, then the first vertex).
        let mut arm = None;
        if let Some(why) = bound_why_not.as_mut() {
            let key = |u: Option<f64>| u.unwrap_or(f64::INFINITY);
            let mut worst: Option<(usize, ArmBound)> = None;
            for (i, d) in v.iter().enumerate() {
                let u = arm_bound(d).ok()?;
                if worst.is_none_or(|(_, (_, w))| key(u) > key(w)) {
                    worst = Some((i, (*d, u)));
                }
            }
            if let Some((_, a)) = &worst {
                why.push_str("; ");
                match a.1 {
                    Some(u) if !fails_alone(a.1) => why.push_str(&format!(
                        "each vertex alone has U < 1 (at most {u:.4}): the hull's bound is loose"
                    )),
                    _ => why.push_str(&arm_words(a)),
                }
            }
            arm = worst;
        }
        // The region only where the rest holds (it is the longest part).
        let proof = (bound_why_not.is_none() && inner.gamma.is_some()).then(|| {
            region::prove_cached(
                p.nominal,
                &ts,
                p.region,
                region::Storage {
                    bound: &inner.state_bound,
                    decay,
                },
                region::MAX_HALVINGS,
                watch,
                &cache,
            )
        });
        let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        watch.progress("the cover: cells done", k);
        Some(CellWork {
            refusal: None,
            upper,
            bound_why_not,
            arm,
            inner: inner.gamma,
            decay,
            proof,
        })
    };
    let queue = std::sync::Mutex::new(WorkQueue::default());
    {
        let mut q = queue.lock().unwrap_or_else(|e| e.into_inner());
        for (rank, v) in geometry.iter().enumerate() {
            q.push(Queued::initial(*v, rank));
        }
    }
    let least_inertia = |v: &[[f64; 3]; 4]| {
        v.iter()
            .map(|d| least_inertia(&p.model.perturbed(*d), &cos))
            .fold(f64::INFINITY, f64::min)
    };
    let busy = std::sync::atomic::AtomicUsize::new(0);
    let results: std::sync::Mutex<Vec<Done>> = std::sync::Mutex::new(Vec::new());
    (0..rayon::current_num_threads().max(1))
        .into_par_iter()
        .for_each(|_| loop {
            use std::sync::atomic::Ordering::SeqCst;
            let next = {
                let mut q = queue.lock().unwrap_or_else(|e| e.into_inner());
                let n = q.pop();
                if n.is_some() {
                    busy.fetch_add(1, SeqCst);
                }
                n
            };
            let Some(queued) = next else {
                if busy.load(SeqCst) == 0 {
                    break;
                }
                std::thread::sleep(std::time::Duration::from_millis(5));
                continue;
            };
            let (v, depth) = (queued.v, queued.depth);
            let w = one(&queued);
            // Toward a vertex that fails alone, or at the longest edge.
            let toward = w
                .as_ref()
                .and_then(|w| w.arm)
                .filter(|(_, (_, u))| fails_alone(*u));
            let most = if toward.is_some() {
                MAX_SPLITS_TOWARD_AN_ARM
            } else {
                MAX_SPLITS
            };
            let split = depth < most
                && w.as_ref().is_some_and(|w| {
                    w.refusal.is_none()
                        && (w.bound_why_not.is_some()
                            || w.inner.is_none()
                            || !w.proof.as_ref().is_some_and(|p| p.holds))
                })
                && !watch.seconds_left().is_some_and(|s| s <= 0.0);
            if split {
                let parent_u = w.as_ref().and_then(|w| w.upper).unwrap_or(f64::INFINITY);
                let halves = bisect(&v, toward.map(|t| t.0)).map(|h| {
                    Queued::half(h, depth + 1, parent_u, least_inertia(&h))
                        .holding(toward.map(|t| t.1))
                });
                let mut q = queue.lock().unwrap_or_else(|e| e.into_inner());
                for h in halves {
                    q.push(h);
                }
            } else {
                results
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push((v, depth, w));
            }
            busy.fetch_sub(1, SeqCst);
        });
    let mut work = results.into_inner().unwrap_or_else(|e| e.into_inner());
    // In a fixed order (the queue's depends on the threads' timing): largest first, then by
    // the vertices.
    work.sort_by(|a, b| {
        volume(&b.0)
            .total_cmp(&volume(&a.0))
            .then_with(|| format!("{:?}", a.0).cmp(&format!("{:?}", b.0)))
    });
    let mut cells = Vec::with_capacity(work.len());
    let (mut cert, mut failed, mut undone, mut in_cells) = (0.0, 0.0, 0.0, 0.0);
    let mut at_an_arm = 0.0;
    for (v, depth, w) in work {
        let share = volume(&v) / phys_volume;
        in_cells += share;
        let mut cell = CoverCell {
            vertices: v,
            share,
            splits: depth,
            status: CellStatus::NotDone,
            upper_bound: None,
            inner_gain: None,
            storage_decay: None,
            region_margin: None,
            region_cells: 0,
            margin: None,
            why_not: Some("not begun within the time budget".into()),
            vertex_bound: None,
        };
        if let Some(w) = w {
            cell.upper_bound = w.upper;
            cell.vertex_bound = w.arm.and_then(|(_, (_, u))| u);
            if w.arm.is_some_and(|(_, (_, u))| fails_alone(u)) {
                at_an_arm += share;
            }
            cell.inner_gain = w.inner;
            cell.storage_decay = w.inner.map(|_| w.decay);
            if let Some(pr) = &w.proof {
                cell.region_cells = pr.between.as_ref().map_or(pr.cells, |b| b.cells);
                cell.region_margin = pr.holds.then_some(pr.margin);
            }
            let (status, why) = if let Some(r) = w.refusal {
                (CellStatus::Refused, Some(r))
            } else if let Some(why) = w.bound_why_not {
                (CellStatus::BoundFails, Some(why))
            } else if w.inner.is_none() {
                (
                    CellStatus::InnerLoopFails,
                    Some("no verified storage of the inner loop".to_string()),
                )
            } else {
                match w.proof {
                    Some(pr) if pr.holds => (CellStatus::Certified, None),
                    Some(pr) => (
                        CellStatus::RegionFails,
                        pr.why_not
                            .or_else(|| pr.between.and_then(|b| b.why_not))
                            .or(Some("the region's margin is not positive".into())),
                    ),
                    None => (CellStatus::RegionFails, Some("no region proof".into())),
                }
            };
            cell.status = status;
            cell.why_not = why;
        }
        match cell.status {
            CellStatus::Certified => {
                cert += share;
                cell.margin = cell
                    .upper_bound
                    .zip(cell.region_margin)
                    .map(|(u, m)| (1.0 - u).min(m));
            }
            CellStatus::NotDone => undone += share,
            _ => failed += share,
        }
        cells.push(cell);
    }
    let singular = (phys_share - res_share).max(0.0) / phys_share;
    let arm_sdps = arms.lock().unwrap_or_else(|e| e.into_inner()).len();
    Some(Cover {
        delta_box: *b,
        physical_share_of_box: phys_share.min(1.0),
        resolved_inertia: lambda,
        singular_share: singular,
        center,
        certified_share: cert,
        failed_share: failed,
        failed_at_an_arm_share: at_an_arm,
        not_done_share: undone,
        gap_share: (1.0 - singular - in_cells).max(0.0),
        certified_share_of_resolved: cert / (1.0 - singular),
        sdps: sdps.into_inner() as usize + arm_sdps,
        runs_made: cache.made(),
        runs_reused: cache.reused(),
        cells,
    })
}

/// The least `δ1` of the arms at `(δ2, δ3)` that are physical (`lambda = 0`) or that the
/// proof resolves (`lambda` = [`Cover::resolved_inertia`]), for the scenario's model and
/// region: the boundary a figure of the cover draws. `None`: no such arm at `(δ2, δ3)`.
pub fn least_delta1(sc: &crate::scenario::Scenario, lambda: f64, d2: f64, d3: f64) -> Option<f64> {
    let r = sc.spec().arm.region;
    Set {
        z: sc.arm_model().z,
        cos: [r.theta2[0].cos(), r.theta2[1].cos()],
        lambda,
    }
    .d1_floor(d2, d3)
}

/// The cross-section of the cell `v` with the plane `δ3 = s`: a convex polygon in `(δ1, δ2)`,
/// its corners in order (empty when the plane misses the cell).
pub fn cross_section(v: &[[f64; 3]; 4], s: f64) -> Vec<[f64; 2]> {
    let mut pts: Vec<[f64; 2]> = Vec::new();
    for i in 0..4 {
        for j in i + 1..4 {
            let (a, b) = (v[i], v[j]);
            let (da, db) = (a[2] - s, b[2] - s);
            if da == 0.0 {
                pts.push([a[0], a[1]]);
            }
            if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
                let t = da / (da - db);
                pts.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
    }
    if v[3][2] == s {
        pts.push([v[3][0], v[3][1]]);
    }
    if pts.len() < 3 {
        return Vec::new();
    }
    let n = pts.len() as f64;
    let c = [
        pts.iter().map(|p| p[0]).sum::<f64>() / n,
        pts.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    pts.sort_by(|p, q| {
        let a = (p[1] - c[1]).atan2(p[0] - c[0]);
        let b = (q[1] - c[1]).atan2(q[0] - c[0]);
        a.total_cmp(&b)
    });
    pts.dedup_by(|p, q| (p[0] - q[0]).abs() < 1e-14 && (p[1] - q[1]).abs() < 1e-14);
    pts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's model and region, with the proof's `λ_res` at the paper's step and `Kd′`.
    fn paper_set() -> Set {
        Set {
            z: [0.4507, 0.1575, 0.153],
            cos: [0.1f64.cos(), 3.0f64.cos()],
            lambda: 0.00625,
        }
    }

    #[test]
    fn the_sets_volume_is_the_grids() {
        // The exact-in-δ1 integral against a plain 3-D grid count of the same set.
        let set = paper_set();
        let b = [(-0.5, 0.5); 3];
        let n = 60;
        let mut inside = 0;
        for k in 0..n * n * n {
            let g = |i: usize| -0.5 + (i as f64 + 0.5) / n as f64;
            inside += set.contains(&[g(k / (n * n)), g(k / n % n), g(k % n)]) as usize;
        }
        let grid = inside as f64 / (n * n * n) as f64;
        let exact = set.share_of_box(&b);
        assert!((grid - exact).abs() < 5e-3, "{grid} {exact}");
        // Each point of the set has λ_min ≥ λ at both ends of cos θ2, and is physical.
        let a = ArmParams::new(set.z).perturbed([0.4, 0.1, 0.3]);
        assert!(set.contains(&[0.4, 0.1, 0.3]));
        for c in set.cos {
            let m = a.mass_matrix_cos(c);
            assert!(nalgebra::SymmetricEigen::new(m).eigenvalues.min() >= set.lambda);
        }
        assert!(a.physicality().holds());
    }

    #[test]
    fn cells_lie_in_the_set_and_fill_it() {
        let set = paper_set();
        let b = [(-0.5, 0.5); 3];
        let share = set.share_of_box(&b);
        let c = [0.1, -0.05, 0.05];
        assert!(set.contains(&c));
        let cs = cells(&set, &b, c, 0.97 * share, 400);
        let total: f64 = cs.iter().map(volume).sum();
        assert!(
            total >= 0.97 * share && total <= share * (1.0 + 1e-9),
            "{total} {share}"
        );
        // Every vertex in the set (so every cell, the set being convex); cells do not overlap:
        // random points lie in at most one cell's interior.
        for v in &cs {
            for d in &v[1..] {
                assert!(set.contains(d), "{d:?}");
            }
        }
        let mut g = crate::analysis::check::signals::SignalGen::new(7);
        for _ in 0..2000 {
            let p = [
                g.uniform(-0.5, 0.5),
                g.uniform(-0.5, 0.5),
                g.uniform(-0.5, 0.5),
            ];
            let n = cs.iter().filter(|v| in_cell(v, &p)).count();
            assert!(n <= 1 || cs.iter().any(|v| on_face(v, &p)), "{p:?} in {n}");
        }
    }

    #[test]
    fn a_cross_section_is_the_cells_slice() {
        let v = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        // At δ3 = 0.5: the triangle (0, 0), (0.5, 0), (0, 0.5), area 1/8.
        let p = cross_section(&v, 0.5);
        assert_eq!(p.len(), 3, "{p:?}");
        let area: f64 = (0..p.len())
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % p.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
            * 0.5;
        assert!((area - 0.125).abs() < 1e-12, "{area}");
        assert!(cross_section(&v, 1.5).is_empty());
    }

    #[test]
    fn the_queue_takes_the_first_geometry_then_the_halves_likeliest_to_hold() {
        // Cells told apart by their first vertex; pushed in the order parents might fail.
        let cell = |x: f64, size: f64| {
            [
                [x, 0.0, 0.0],
                [x + size, 0.0, 0.0],
                [x, size, 0.0],
                [x, 0.0, size],
            ]
        };
        let pushed = [
            Queued::half(cell(1.0, 0.1), 1, 1.345, 0.02),
            Queued::half(cell(2.0, 0.1), 2, 1.02, 0.02),
            Queued::half(cell(3.0, 0.1), 1, 1.02, 0.02),
            Queued::half(cell(4.0, 0.1), 1, f64::INFINITY, 0.05),
            Queued::initial(cell(5.0, 0.2), 1),
            Queued::half(cell(6.0, 0.1), 1, 0.9, 0.01),
            Queued::half(cell(7.0, 0.2), 1, 1.02, 0.007),
            Queued::initial(cell(8.0, 0.3), 0),
            Queued::half(cell(9.0, 0.1), 1, 1.02, 0.03),
        ];
        // The first geometry in its order, then the halves: the larger first; among equal
        // sizes a region that failed under U < 1, a near miss (the one farther from
        // singular first), a bound far above 1, none verified; then the quarters.
        let expected = [8.0, 5.0, 7.0, 6.0, 9.0, 3.0, 1.0, 4.0, 2.0];
        // The same order whatever the order of the pushes (the threads' timing).
        for rotate in 0..pushed.len() {
            let mut q = WorkQueue::default();
            let mut order = pushed;
            order.rotate_left(rotate);
            order.iter().for_each(|c| q.push(*c));
            let taken: Vec<f64> = std::iter::from_fn(|| q.pop()).map(|c| c.v[0][0]).collect();
            assert_eq!(taken, expected, "pushed rotated by {rotate}");
        }
    }

    #[test]
    fn a_cells_least_inertia_is_the_mass_matrixs_at_the_worse_end() {
        let set = paper_set();
        let model = ArmParams::new(set.z);
        // On the resolved set's boundary λ_min is λ_res at one end of cos θ2, above at the other.
        let d1 = set.d1_floor(-0.3, 0.2).unwrap();
        let at = least_inertia(&model.perturbed([d1, -0.3, 0.2]), &set.cos);
        assert!((at - set.lambda).abs() < 1e-9, "{at}");
        let inside = least_inertia(&model.perturbed([d1 + 0.2, -0.3, 0.2]), &set.cos);
        assert!(inside > set.lambda + 1e-3, "{inside}");
    }

    /// Halving toward an arm that fails alone: the cut is the longest edge that meets at it
    /// (not the cell's longest), so one half is free of the arm and the other keeps it, and
    /// only that half is known to hold it.
    #[test]
    fn a_cell_is_halved_toward_an_arm_that_fails_alone() {
        // The longest edge is v1–v2 (length 4); at v0 the longest is v0–v3 (length 3).
        let v = [
            [0.0, 0.0, 0.0],
            [2.0, -1.0, 0.0],
            [-2.0, -1.0, 0.0],
            [0.0, 0.0, 3.0],
        ];
        let [a, b] = bisect(&v, None);
        assert!(a.contains(&v[0]) && b.contains(&v[0]), "the longest edge");
        let halves = bisect(&v, Some(0));
        let m = [0.0, 0.0, 1.5];
        let with: Vec<_> = halves.iter().filter(|h| h.contains(&v[0])).collect();
        assert_eq!(with.len(), 1);
        for h in &halves {
            assert!(h.contains(&m), "cut at the midpoint of v0–v3: {h:?}");
            assert!((volume(h) - 0.5 * volume(&v)).abs() < 1e-12);
        }
        let arm = Some((v[0], Some(1.31)));
        let known: Vec<_> = halves
            .iter()
            .map(|h| Queued::half(*h, 1, 1.31, 0.0).holding(arm).arm)
            .collect();
        assert_eq!(known.iter().filter(|a| a.is_some()).count(), 1);
        for (h, k) in halves.iter().zip(&known) {
            assert_eq!(k.is_some(), h.contains(&v[0]));
        }
    }

    /// Whether `p` is within 1e-9 of a face of `v` (points shared by two cells).
    fn on_face(v: &[[f64; 3]; 4], p: &[f64; 3]) -> bool {
        let m = nalgebra::Matrix3::from_fn(|i, j| v[j + 1][i] - v[0][i]);
        let l = m.try_inverse().unwrap() * nalgebra::Vector3::from(sub(p, &v[0]));
        l.iter().any(|x| x.abs() < 1e-9) || (1.0 - l.sum()).abs() < 1e-9
    }
}
