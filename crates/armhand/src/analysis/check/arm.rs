//! The inner loop's conditions, computed from the operators of [`crate::rcf::arm`].

use super::cert;
use super::certificate::{self, ArmCertificate};
use super::lmi;
use super::region::{self, Envelope, RegionSweep};
use super::signals::{Family, SignalGen, TestSignal, FAMILIES};
use super::{l2, CheckSettings, Condition, Item, LoopReport, TrueRun};
use crate::model::arm::ArmParams;
use crate::numerics::rk4::OdeSystem;
use crate::numerics::stepper::{Rk4Stepper, Stepper};
use crate::operators::signal::{Jet, Vec2};
use crate::operators::Operator;
use crate::rcf::arm::{ArmRcf, TrackingInput, A1};
use crate::scenario::uncertainty::ParamId;
use crate::scenario::{Scenario, SineSpec, Tables};
use nalgebra::{DMatrix, SVector, SymmetricEigen};
use rayon::prelude::*;

/// `T1(w) = M(w) ẅ + H(ẇ, w) + Kd ẇ + Kp w + Ki ∫w`, written out from its definition
/// (not from the operators), for the Bezout check.
fn t1_written_out(z: &ArmParams, a: &A1, j: &Jet) -> Vec2 {
    z.mass_matrix(&j.w) * j.ddw
        + z.coriolis(&j.w, &j.dw)
        + a.kd.component_mul(&j.dw)
        + a.kp.component_mul(&j.w)
        + a.ki.component_mul(&j.iw)
}

/// Instants at which whole-signal identities are sampled: 1201 over the horizon.
fn instants(horizon: f64) -> impl Iterator<Item = f64> + Clone {
    (0..=1200).map(move |k| horizon * k as f64 / 1200.0)
}

fn test_quasi_states(sc: &Scenario, s: &CheckSettings, salt: u64) -> Vec<(Family, TestSignal)> {
    let mut g = SignalGen::new(s.seed ^ salt);
    let centre = sc.tables().r1[0].w;
    let horizon = sc.spec().simulation.horizon;
    FAMILIES
        .iter()
        .flat_map(|&f| (0..s.signals).map(move |_| f))
        .map(|f| (f, g.signal(f, 0.5, horizon, centre)))
        .collect()
}

fn bezout(sc: &Scenario, s: &CheckSettings) -> Condition {
    let f = sc.arm_factorization();
    let rcf = f.rcf;
    let t1 = f.t_prime();
    let horizon = sc.spec().simulation.horizon;
    let signals = test_quasi_states(sc, s, 0xB0);
    let mut items = Vec::new();
    let mut worst: f64 = 0.0;
    for fam in FAMILIES {
        let r = signals
            .iter()
            .filter(|(f, _)| *f == fam)
            .flat_map(|(_, sig)| instants(horizon).map(move |t| sig.jet(t)))
            .map(|j| {
                let want = t1_written_out(&rcf.d1.model, &rcf.a1, &j);
                (t1.apply(&j) - want).norm() / (1.0 + want.norm())
            })
            .fold(0.0, f64::max);
        worst = worst.max(r);
        items.push(Item::verdict(
            format!("{fam:?} signals").to_lowercase(),
            r,
            r <= 1e-12,
        ));
    }
    Condition {
        id: "bezout",
        title: "A′ N′ + B′ D′ = T1 (the PD+I-controlled model arm), A′ = A1 − A_in, D′ = D1 + A_in".into(),
        figure: Some(worst),
        unit: "",
        bound: "≤ 1e-12 (relative)".into(),
        holds: worst <= 1e-12,
        counts: true,
        method: format!(
            "{} quasi-states per family (random, smooth, step-like), 1201 instants each over {horizon} s",
            s.signals
        ),
        items,
    }
}

/// Routh-Hurwitz on the model arm linearised at rest: for every eigenvalue λ of M(θ2),
/// `λ s³ + Kd s² + Kp s + Ki` must be Hurwitz. Returns the smallest relative margin
/// `Kd Kp / (λ Ki) − 1` (or `min(Kp, Kd)` when `Ki = 0`), over θ2 on a 1° grid and joints.
fn routh_hurwitz_margin(z: &ArmParams, a: &A1) -> f64 {
    let mut worst = f64::INFINITY;
    for deg in 0..360 {
        let m = z.mass_matrix(&Vec2::new(0.0, (deg as f64).to_radians()));
        let lam_max = SymmetricEigen::new(m).eigenvalues.max();
        for j in 0..2 {
            let (kp, kd, ki) = (a.kp[j], a.kd[j], a.ki[j]);
            let margin = if kp <= 0.0 || kd <= 0.0 || ki < 0.0 {
                -1.0
            } else if ki == 0.0 {
                kp.min(kd)
            } else {
                kd * kp / (lam_max * ki) - 1.0
            };
            worst = worst.min(margin);
        }
    }
    worst
}

fn unimodular(
    sc: &Scenario,
    s: &CheckSettings,
    inverse_gain: Option<f64>,
    pairs: usize,
) -> Condition {
    let rcf = sc.arm_rcf();
    let t1 = rcf.t1();
    let horizon = sc.spec().simulation.horizon;
    let dt = horizon / 1200.0;
    let sig = test_quasi_states(sc, s, 0x01);
    let mut min_ratio = f64::INFINITY;
    let mut max_ratio: f64 = 0.0;
    for pair in sig.chunks_exact(2) {
        let (a, b) = (&pair[0].1, &pair[1].1);
        let (mut num, mut den) = (0.0, 0.0);
        for t in instants(horizon) {
            let (ja, jb) = (a.jet(t), b.jet(t));
            num += (t1.apply(&ja) - t1.apply(&jb)).norm_squared();
            let d = ja - jb;
            den += d.w.norm_squared() + d.dw.norm_squared() + d.ddw.norm_squared();
        }
        let ratio = l2([num], dt) / l2([den], dt);
        min_ratio = min_ratio.min(ratio);
        max_ratio = max_ratio.max(ratio);
    }
    let rh = routh_hurwitz_margin(&rcf.d1.model, &rcf.a1);
    let inv_ok = inverse_gain.is_some_and(|g| g.is_finite());
    let injective = min_ratio > 1e-9;
    let mut items = vec![
        Item::verdict("injective: smallest ‖T1 wa − T1 wb‖ / ‖wa − wb‖_W over sampled pairs", min_ratio, injective),
        Item::value("stable: largest ‖T1 wa − T1 wb‖ / ‖wa − wb‖_W over sampled pairs (N·m per rad, W = (w, ẇ, ẅ))", max_ratio),
        Item::verdict("stable inverse: Routh-Hurwitz margin Kd Kp / (λ_max(M) Ki) − 1 at rest, every θ2", rh, rh > 0.0)
            .with_note("exact for the arm linearised at rest"),
    ];
    match inverse_gain {
        Some(g) => items.push(
            Item::verdict("stable inverse: largest ‖T1⁻¹ va − T1⁻¹ vb‖ / ‖va − vb‖ (rad per N·m, L2 on the horizon)", g, inv_ok)
                .with_note(format!("estimate from {pairs} torque pairs around C1(r1)")),
        ),
        None => items.push(
            Item::verdict("stable inverse: T1⁻¹ diverged on a sampled torque", 0.0, false),
        ),
    }
    Condition {
        id: "unimodular",
        title: "T1 invertible, stable, with a stable inverse".into(),
        figure: Some(min_ratio),
        unit: "N·m/rad",
        bound: "> 0; Hurwitz; finite T1⁻¹ gain".into(),
        holds: injective && rh > 0.0 && inv_ok,
        counts: true,
        method: format!(
            "{} pairs of sampled quasi-states; Routh-Hurwitz on a 1° grid of θ2 (exact for the linearisation); finite-horizon gains are estimates",
            sig.len() / 2
        ),
        items,
    }
}

/// The arm's declared δ box: per Z, `(lo, hi)` from the uncertainty set, or the scenario's
/// value when not declared.
pub(super) fn delta_box(sc: &Scenario) -> [(f64, f64); 3] {
    let spec = sc.spec();
    let mut b = [(0.0, 0.0); 3];
    for (i, bi) in b.iter_mut().enumerate() {
        *bi = (spec.arm.delta[i], spec.arm.delta[i]);
    }
    if let Ok(u) = spec.uncertainty.resolve(spec.hand.fingers.len()) {
        for p in u {
            if let ParamId::ArmDelta(i) = p.id {
                b[i] = p.dist.bounds();
            }
        }
    }
    b
}

pub(super) fn corners(b: &[(f64, f64); 3]) -> Vec<[f64; 3]> {
    let mut out: Vec<[f64; 3]> = Vec::new();
    for mask in 0..8 {
        let c = [0, 1, 2].map(|i| if mask >> i & 1 == 1 { b[i].1 } else { b[i].0 });
        if !out.contains(&c) {
            out.push(c);
        }
    }
    out
}

/// The `physical` condition: `M(θ)` positive definite over the declared box of the arm's `δ`
/// (exact at the corners, the volume fraction on a grid).
pub fn physical(sc: &Scenario, s: &CheckSettings) -> Condition {
    let z = sc.arm_model();
    let b = delta_box(sc);
    let mut items = Vec::new();
    let mut bad_corners = 0;
    let cs = corners(&b);
    for c in &cs {
        let ph = z.perturbed(*c).physicality();
        let ok = ph.holds();
        bad_corners += (!ok) as usize;
        let margin = ph.det_margin.min(ph.z1_margin).min(ph.z3);
        items.push(
            Item::verdict(
                format!("corner δ = ({:+}, {:+}, {:+})", c[0], c[1], c[2]),
                margin,
                ok,
            )
            .with_note(if ok {
                "physical".to_string()
            } else if ph.z3 <= 0.0 {
                "violates Z3 > 0".to_string()
            } else if ph.det_margin <= 0.0 {
                format!("violates Z3 (Z1 − Z3) > Z2²: margin {:.4e}", ph.det_margin)
            } else {
                format!("violates Z1 > 2 Z2: margin {:.4e}", ph.z1_margin)
            }),
        );
    }
    // Non-physical fraction of the box's volume, on a midpoint grid.
    let n = s.grid.max(1);
    let span = |i: usize, k: usize| b[i].0 + (b[i].1 - b[i].0) * (k as f64 + 0.5) / n as f64;
    let mut bad = 0usize;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                bad += !z
                    .perturbed([span(0, i), span(1, j), span(2, k)])
                    .physicality()
                    .holds() as usize;
            }
        }
    }
    let fraction = bad as f64 / (n * n * n) as f64;
    items.push(Item::verdict(
        "non-physical fraction of the box's volume",
        fraction,
        fraction == 0.0,
    ));
    Condition {
        id: "physical",
        title: "M(θ) positive definite for every θ over the uncertainty set".into(),
        figure: Some(bad_corners as f64),
        unit: "corners",
        bound: format!("= 0 non-physical of {} corners", cs.len()),
        holds: bad_corners == 0 && fraction == 0.0,
        counts: true,
        method: format!(
            "exact at each corner of the box δ ∈ [{}, {}] × [{}, {}] × [{}, {}]; volume on a {n}³ midpoint grid",
            b[0].0, b[0].1, b[1].0, b[1].1, b[2].0, b[2].1
        ),
        items,
    }
}

/// The ODE of one evaluation of `Q(v) = A1(ΔN1(T1⁻¹ v))` with `v = C1(r1) + p`:
/// state `(w, ẇ, ∫w, ∫r1, θ, θ̇, ∫(θ − w))`. `w = T1⁻¹ v` is the model closed loop;
/// `θ = P̃(D1 w)` is the true arm (with the disturbance torque when `disturbance` is set)
/// driven by the model's inverse dynamics along `w`, so that `θ − w = ΔN1 w`.
struct Eq4<'a> {
    rcf: ArmRcf,
    /// `A_in`, the part of `A1` inside the plant analysed (zero for the paper's).
    inner: A1,
    truth: ArmParams,
    tables: &'a Tables,
    disturbance: Option<SineSpec>,
    /// The torque perturbation `p` on the half-step grid of the RK4 stages.
    p: &'a [Vec2],
}

type X14 = SVector<f64, 14>;

fn v2(x: &X14, i: usize) -> Vec2 {
    Vec2::new(x[i], x[i + 1])
}

impl OdeSystem<14> for Eq4<'_> {
    fn rhs(&self, t: f64, x: &X14, dx: &mut X14) {
        let j = self.tables.index(t);
        let r = self.tables.r1[j];
        let rjet = Jet { iw: v2(x, 6), ..r };
        // v = C1(r1) + p = A1 N1 (r1) + B1 D1 (r1) + p, with D1(r1) from the table.
        let v = self.rcf.a1.apply(&rjet) + self.tables.feedforward[j] + self.p[j];
        let (w, dw, iw) = (v2(x, 0), v2(x, 2), v2(x, 4));
        let wj = Jet {
            w,
            dw,
            ddw: Vec2::zeros(),
            iw,
        };
        let ddw = self
            .rcf
            .d1
            .model
            .forward_dynamics(&w, &dw, &(v - self.rcf.a1.apply(&wj)));
        let u = self.rcf.d1.apply(&Jet { ddw, ..wj });
        let d = self
            .disturbance
            .map_or(0.0, |s| s.from_unit(self.tables.tau_d_unit[j]));
        let (q, dq) = (v2(x, 8), v2(x, 10));
        // The true arm under its inner loop, driven by D′(w) = D1(w) + A_in(w):
        // torque D1(w) + A_in(w) − A_in(θ) = D1(w) − A_in(θ − w) (A_in is linear).
        let ein = self.inner.apply(&Jet {
            w: q - w,
            dw: dq - dw,
            ddw: Vec2::zeros(),
            iw: v2(x, 12),
        });
        let ddq = self
            .truth
            .forward_dynamics(&q, &dq, &(u - ein + Vec2::new(d, d)));
        let e = q - w;
        *dx = X14::from_column_slice(&[
            dw[0], dw[1], ddw[0], ddw[1], w[0], w[1], r.w[0], r.w[1], dq[0], dq[1], ddq[0], ddq[1],
            e[0], e[1],
        ]);
    }
}

/// One evaluation of `Q`: its samples, `w`'s samples, the envelope of the trajectories.
type Eq4Run = (Vec<Vec2>, Vec<Vec2>, Envelope);

/// `(Q(v)(t_k), w(t_k), envelope)` on the grid, or `None` if the evaluation diverged.
fn eq4_run(sc: &Scenario, truth: ArmParams, p: &[Vec2], disturbance: bool) -> Option<Eq4Run> {
    let tables = sc.tables();
    let f = sc.arm_factorization();
    let rcf = f.rcf;
    let outer = f.a_outer();
    let sys = Eq4 {
        rcf,
        inner: f.inner,
        truth,
        tables,
        disturbance: disturbance.then_some(sc.spec().arm.disturbance),
        p,
    };
    let r0 = tables.r1[0];
    let mut x = X14::zeros();
    for (i, v) in [r0.w, r0.dw].iter().enumerate() {
        x[2 * i] = v[0];
        x[2 * i + 1] = v[1];
        x[8 + 2 * i] = v[0];
        x[9 + 2 * i] = v[1];
    }
    let h = sc.step();
    let n = sc.steps();
    let mut q = Vec::with_capacity(n + 1);
    let mut ws = Vec::with_capacity(n + 1);
    let mut env = Envelope::empty();
    let mut dx = X14::zeros();
    let out = |x: &X14| {
        outer.apply(&Jet {
            w: v2(x, 8) - v2(x, 0),
            dw: v2(x, 10) - v2(x, 2),
            ddw: Vec2::zeros(),
            iw: v2(x, 12),
        })
    };
    let mut stepper = Rk4Stepper::new(h, 0.0, x);
    for k in 0..=n {
        if !x.iter().all(|v| v.is_finite()) || x.iter().any(|v| v.abs() > 1e9) {
            return None;
        }
        q.push(out(&x));
        ws.push(v2(&x, 0));
        sys.rhs(k as f64 * h, &x, &mut dx);
        env.widen(
            [x[1], x[9]],
            [x[2], x[3], x[10], x[11]],
            [dx[2], dx[3], dx[10], dx[11]],
        );
        if k < n {
            let t1 = (k + 1) as f64 * h;
            let Ok(x1) = stepper.advance_to(&sys, t1, |_| t1);
            x = x1;
        }
    }
    Some((q, ws, env))
}

/// Runs the region sweep (`s.region_samples` physical points, seed `s.seed`), in parallel;
/// the result does not depend on the thread count (the runs are independent and merged in
/// order).
fn region_sweep(sc: &Scenario, s: &CheckSettings) -> SweepRuns {
    let b = delta_box(sc);
    let z = sc.arm_model();
    let region = sc.spec().arm.region;
    let mut g = SignalGen::new(s.seed ^ 0x5EE9_0F4E);
    let mut deltas = Vec::with_capacity(s.region_samples);
    let tries = 100 * s.region_samples.max(1);
    physical_points(&b, &z, &mut g, s.region_samples, tries, &mut deltas);
    // A flat box draws one δ again and again: run it once.
    if b.iter().all(|(lo, hi)| lo == hi) {
        deltas.truncate(1);
    }
    let f = sc.arm_factorization();
    let model = sc.arm_model();
    let nominal = region::Nominal::of(sc, &model, &f.inner);
    let truths: Vec<ArmParams> = deltas.iter().map(|d| z.perturbed(*d)).collect();
    let runs = region::extents(&nominal, sc.tables(), &truths, &region, REGION_LANES);
    deltas.into_iter().zip(runs).collect()
}

/// True arms the region sweep runs side by side in SIMD lanes ([`region::extents`]; the
/// envelopes are the same to the bit at any width). Two: `cargo bench -p armhand --bench
/// check -- region-sweep` (64 arms, one thread) measured 743 ms at one lane, 617 ms at two
/// and 1111 ms at four (`f64x4` is two SSE2 halves in the default build).
const REGION_LANES: usize = 2;

/// Appends to `out` up to `n` physical points drawn uniformly from the δ box `b` (a fixed
/// coordinate where the box is flat), in at most `tries` draws of `g`.
fn physical_points(
    b: &[(f64, f64); 3],
    z: &ArmParams,
    g: &mut SignalGen,
    n: usize,
    tries: usize,
    out: &mut Vec<[f64; 3]>,
) {
    let mut added = 0;
    for _ in 0..tries {
        if added == n {
            break;
        }
        let d = [0, 1, 2].map(|i| {
            if b[i].0 < b[i].1 {
                g.uniform(b[i].0, b[i].1)
            } else {
                b[i].0
            }
        });
        if z.perturbed(d).physicality().holds() {
            out.push(d);
            added += 1;
        }
    }
}

/// The region sweep's runs: each δ and its trajectory's extent.
type SweepRuns = Vec<([f64; 3], Result<Envelope, region::ExtentError>)>;

/// The region sweep's figures, with `hull` the certificate's vertices.
fn region_sweep_summary(
    sc: &Scenario,
    runs: &SweepRuns,
    covers: &dyn Fn(&[f64; 3]) -> bool,
) -> RegionSweep {
    let region = sc.spec().arm.region;
    let mut envelope = Envelope::empty();
    let (mut diverged, mut unresolved, mut in_hull, mut holds_in_hull) = (0, 0, 0, true);
    for (d, e) in runs {
        let e = match e {
            Ok(x) => Some(*x),
            Err(region::ExtentError::Stopped(..)) => {
                diverged += 1;
                None
            }
            Err(region::ExtentError::Unresolved(_)) => {
                unresolved += 1;
                None
            }
        };
        let ok = e.is_some_and(|e| e.margin(&region) > 0.0);
        if let Some(e) = &e {
            envelope.merge(e);
        }
        if covers(d) {
            in_hull += 1;
            holds_in_hull &= ok;
        }
    }
    let margin = if diverged > 0 || runs.len() == unresolved {
        f64::NEG_INFINITY
    } else {
        envelope.margin(&region)
    };
    RegionSweep {
        samples: runs.len(),
        diverged,
        unresolved,
        envelope,
        margin,
        holds: margin > 0.0,
        in_hull,
        holds_in_hull,
    }
}

/// The largest ratio found and the pair that gave it (`None`: an evaluation diverged).
type WorstPair = Option<(f64, String)>;

/// The Lipschitz estimate's figures.
struct Lipschitz {
    /// Per uncertainty point δ: the largest ratio over the pairs, with and without the
    /// disturbance torque in ΔN (`None`: an evaluation diverged).
    per_point: Vec<([f64; 3], WorstPair, WorstPair)>,
    /// The largest incremental gain of `T1⁻¹` seen (rad per N·m).
    inverse_gain: Option<f64>,
    /// Signal pairs per point.
    pairs: usize,
    /// The extent of every trajectory evaluated.
    envelope: Envelope,
    /// The uncertainty points.
    points: Vec<[f64; 3]>,
}

/// Estimates `‖(A1(N1 + ΔN1) − A1 N1) T1⁻¹‖` on the horizon, and the incremental gain of
/// `T1⁻¹`, over uncertainty points × signal pairs, in parallel (the result does not depend
/// on the number of threads: every task is independent and the reduction is a maximum).
fn lipschitz(sc: &Scenario, s: &CheckSettings) -> Lipschitz {
    let b = delta_box(sc);
    let z = sc.arm_model();
    let mut points: Vec<[f64; 3]> = corners(&b)
        .into_iter()
        .filter(|c| z.perturbed(*c).physicality().holds())
        .collect();
    let own = sc.spec().arm.delta;
    if !points.contains(&own) {
        points.push(own);
    }
    let mut g = SignalGen::new(s.seed ^ 0x5EED);
    physical_points(&b, &z, &mut g, s.points, 1000, &mut points);
    let horizon = sc.spec().simulation.horizon;
    // Pairs of torque perturbations around C1(r1), the same at every point: even pairs far
    // apart (two independent signals), odd pairs near (a signal and a 10 % perturbation of it).
    let half = 0.5 * sc.step();
    let stages = sc.tables().r1.len();
    let tab = |sig: &TestSignal| -> Vec<Vec2> {
        (0..stages).map(|j| sig.jet(j as f64 * half).w).collect()
    };
    let mut signals = Vec::new();
    for k in 0..s.pairs {
        let fam = FAMILIES[k % 3];
        let pa = g.signal(fam, 0.5, horizon, Vec2::zeros());
        let pb = if k % 2 == 0 {
            g.signal(FAMILIES[(k + 1) % 3], 0.5, horizon, Vec2::zeros())
        } else {
            let q = g.signal(fam, 0.05, horizon, Vec2::zeros());
            sum_signal(&pa, &q)
        };
        signals.push((pa, pb));
    }
    let tables: Vec<(Vec<Vec2>, Vec<Vec2>)> =
        signals.par_iter().map(|(a, b)| (tab(a), tab(b))).collect();
    let dt = sc.step();
    let tasks: Vec<(usize, usize, bool)> = (0..points.len())
        .flat_map(|p| (0..s.pairs).flat_map(move |k| [(p, k, true), (p, k, false)]))
        .collect();
    let results: Vec<Option<(f64, f64, Envelope)>> = tasks
        .par_iter()
        .map(|&(p, k, dist)| {
            let truth = z.perturbed(points[p]);
            let (ta, tb) = &tables[k];
            let (qa, wa, ea) = eq4_run(sc, truth, ta, dist)?;
            let (qb, wb, eb) = eq4_run(sc, truth, tb, dist)?;
            let dv = l2(
                ta.iter()
                    .zip(tb)
                    .step_by(2)
                    .map(|(a, b)| (a - b).norm_squared()),
                dt,
            );
            let dq = l2(qa.iter().zip(&qb).map(|(a, b)| (a - b).norm_squared()), dt);
            let dw = l2(wa.iter().zip(&wb).map(|(a, b)| (a - b).norm_squared()), dt);
            let mut env = ea;
            env.merge(&eb);
            Some((dq / dv, dw / dv, env))
        })
        .collect();
    let mut envelope = Envelope::empty();
    for r in results.iter().flatten() {
        envelope.merge(&r.2);
    }
    let mut per_point = Vec::new();
    let mut inverse_gain = Some(0.0f64);
    for (p, d) in points.iter().enumerate() {
        let mut best: [Option<(f64, String)>; 2] =
            [Some((0.0, String::new())), Some((0.0, String::new()))];
        for ((&(tp, k, dist), r), _) in tasks.iter().zip(&results).zip(0..) {
            if tp != p {
                continue;
            }
            let slot = &mut best[(!dist) as usize];
            match (r, slot.as_mut()) {
                (None, _) => *slot = None,
                (Some((ratio, wg, _)), Some(cur)) => {
                    inverse_gain = inverse_gain.map(|g| g.max(*wg));
                    if *ratio > cur.0 {
                        let kind = if k % 2 == 0 { "far" } else { "near" };
                        *cur = (*ratio, format!("pair {k} ({kind})"));
                    }
                }
                (Some(_), None) => {}
            }
            if r.is_none() && dist {
                inverse_gain = None;
            }
        }
        let [a, b] = best;
        per_point.push((*d, a, b));
    }
    Lipschitz {
        per_point,
        inverse_gain,
        pairs: s.pairs,
        envelope,
        points,
    }
}

fn sum_signal(a: &TestSignal, b: &TestSignal) -> TestSignal {
    match (a, b) {
        (TestSignal::Sines(x), TestSignal::Sines(y)) => {
            let mut s = x.clone();
            s.offset += y.offset;
            s.terms.extend(y.terms.iter().copied());
            TestSignal::Sines(s)
        }
        (
            TestSignal::Steps { offset, steps },
            TestSignal::Steps {
                offset: o2,
                steps: s2,
            },
        ) => TestSignal::Steps {
            offset: offset + o2,
            steps: [0, 1].map(|i| steps[i].iter().chain(&s2[i]).copied().collect()),
        },
        _ => a.clone(),
    }
}

/// Lower bound by a Jacobian search: the finite-difference derivative of `Q` at `C1(r1)` on a
/// basis of sinusoids per joint (a constant and `sin`, `cos` at 10 log-spaced frequencies
/// from 0.05 to 20 Hz), its top generalised singular direction (`max ‖J c‖ / ‖B c‖`), then
/// the true pair ratio `‖Q(v + ε p*) − Q(v)‖ / ‖ε p*‖` along that direction — a genuine pair,
/// so a genuine lower bound. `None` if an evaluation diverged.
fn jacobian_lower_bound(sc: &Scenario, truth: ArmParams) -> Option<f64> {
    let half = 0.5 * sc.step();
    let stages = sc.tables().r1.len();
    let horizon = sc.spec().simulation.horizon;
    let dt = sc.step();
    let mut basis: Vec<Vec<Vec2>> = Vec::new();
    let freqs: Vec<f64> = (0..10)
        .map(|k| 0.05 * 400f64.powf(k as f64 / 9.0))
        .collect();
    for j in 0..2 {
        let unit = |f: &dyn Fn(f64) -> f64| -> Vec<Vec2> {
            (0..stages)
                .map(|i| {
                    let mut v = Vec2::zeros();
                    v[j] = f(i as f64 * half);
                    v
                })
                .collect()
        };
        basis.push(unit(&|_| 1.0));
        for &fr in &freqs {
            let w = 2.0 * std::f64::consts::PI * fr;
            basis.push(unit(&|t| (w * t).sin()));
            basis.push(unit(&|t| (w * t).cos()));
        }
    }
    let _ = horizon;
    let eps = 1e-3;
    let zero = vec![Vec2::zeros(); stages];
    let (q0, _, _) = eq4_run(sc, truth, &zero, true)?;
    let cols: Vec<Option<Vec<Vec2>>> = basis
        .par_iter()
        .map(|b| {
            let p: Vec<Vec2> = b.iter().map(|v| v * eps).collect();
            let (q, _, _) = eq4_run(sc, truth, &p, true)?;
            Some(q.iter().zip(&q0).map(|(a, b)| (a - b) / eps).collect())
        })
        .collect();
    let cols: Vec<Vec<Vec2>> = cols.into_iter().collect::<Option<_>>()?;
    let m = basis.len();
    // Gram matrices of the outputs and of the inputs (L2 on the grid).
    let mut yty = DMatrix::<f64>::zeros(m, m);
    let mut btb = DMatrix::<f64>::zeros(m, m);
    for a in 0..m {
        for b in a..m {
            let y: f64 = cols[a]
                .iter()
                .zip(&cols[b])
                .map(|(x, y)| x.dot(y))
                .sum::<f64>()
                * dt;
            let u: f64 = basis[a]
                .iter()
                .zip(&basis[b])
                .step_by(2)
                .map(|(x, y)| x.dot(y))
                .sum::<f64>()
                * dt;
            yty[(a, b)] = y;
            yty[(b, a)] = y;
            btb[(a, b)] = u;
            btb[(b, a)] = u;
        }
    }
    // max cᵀ YᵀY c / cᵀ BᵀB c: with BᵀB = L Lᵀ, the top eigenvector of L⁻¹ YᵀY L⁻ᵀ.
    let l = btb.cholesky()?.l();
    let li = l.clone().try_inverse()?;
    let k = &li * &yty * li.transpose();
    let e = SymmetricEigen::new((&k + k.transpose()) * 0.5);
    let top = e.eigenvalues.imax();
    let c = li.transpose() * e.eigenvectors.column(top);
    let dir: Vec<Vec2> = (0..stages)
        .map(|i| (0..m).map(|a| basis[a][i] * c[a]).sum())
        .collect();
    let peak = dir.iter().map(|v| v.amax()).fold(0.0, f64::max).max(1e-300);
    // The genuine pairs: a small step and a large one (peak 0.5 N·m) along p*.
    let mut best: f64 = 0.0;
    for amp in [1e-3, 0.5] {
        let p: Vec<Vec2> = dir.iter().map(|v| v * (amp / peak)).collect();
        let (q, _, _) = eq4_run(sc, truth, &p, true)?;
        let dq = l2(q.iter().zip(&q0).map(|(a, b)| (a - b).norm_squared()), dt);
        let dv = l2(p.iter().step_by(2).map(|v| v.norm_squared()), dt);
        best = best.max(dq / dv);
    }
    Some(best)
}

/// The certificates of condition (4) for the arm, independent of the lower bound's
/// searches (computed beside them).
struct Certificates {
    /// The δ of the true arms the LMIs are written for.
    cert_deltas: Vec<[f64; 3]>,
    /// Why the inner loop was refused before the LMI.
    refusal: Option<cert::InnerLoopRefusal>,
    /// The exponential weight of `Q`'s lemma (1/s).
    sigma: f64,
    /// The true inner loop's certificate.
    inner_c: Option<lmi::GainCertificate>,
    /// `Q`'s certificate (`None` when `Q ≡ 0` or refused).
    q_c: Option<lmi::GainCertificate>,
    /// The region by the bound.
    region_proof: Option<region::RegionProof>,
    /// With `certify_box` on a box of three dimensions: the cover of its physical part, cell
    /// by cell (then the fields above are not used).
    cover: Option<super::cover::Cover>,
}

fn certificates(sc: &Scenario, s: &CheckSettings, watch: &dyn super::CheckWatch) -> Certificates {
    let horizon = sc.spec().simulation.horizon;
    let f = sc.arm_factorization();
    let own = sc.spec().arm.delta;
    let region = sc.spec().arm.region;
    let all_inner = f.all_inner();
    // The certificate's set of true arms: the scenario's own δ; with `certify_box`, the
    // physical corners of the declared δ box (the LMI is affine in M̃, linear in Z̃: one
    // storage function for the corners holds on their convex hull), or the scenario's δ
    // when the box has no physical corner.
    let b = delta_box(sc);
    let z = sc.arm_model();
    // A marginal mode (∫θ, not fed back when Ki′ = 0) needs the weighted lemma on [0, T].
    let sigma = if f.inner.ki.min() > 0.0 {
        0.0
    } else {
        1.0 / horizon
    };
    if s.certify_box && b.iter().all(|(lo, hi)| lo < hi) {
        let model = sc.arm_model();
        let nominal = region::Nominal::of(sc, &model, &f.inner);
        let problem = super::cover::Problem {
            model: &model,
            a1: &f.rcf.a1,
            inner: &f.inner,
            region: &region,
            sigma,
            horizon,
            all_inner,
            nominal: &nominal,
        };
        if let Some(cover) = super::cover::cover(&problem, &b, s.cover_cells, watch) {
            let mut cert_deltas: Vec<[f64; 3]> = Vec::new();
            for c in cover.certified() {
                for v in c.vertices {
                    if !cert_deltas.contains(&v) {
                        cert_deltas.push(v);
                    }
                }
            }
            return Certificates {
                cert_deltas,
                refusal: None,
                sigma,
                inner_c: None,
                q_c: None,
                region_proof: None,
                cover: Some(cover),
            };
        }
    }
    let mut cert_deltas: Vec<[f64; 3]> = if s.certify_box {
        corners(&b)
            .into_iter()
            .filter(|c| z.perturbed(*c).physicality().holds())
            .collect()
    } else {
        Vec::new()
    };
    if cert_deltas.is_empty() {
        cert_deltas.push(own);
    }
    let cert_truths: Vec<ArmParams> = cert_deltas.iter().map(|d| z.perturbed(*d)).collect();
    let refusal = cert_truths
        .iter()
        .find_map(|t| cert::inner_loop_refusal(t, &f.inner, &region));
    let (inner_c, q_c) = if refusal.is_some() {
        (None, None)
    } else {
        let model = sc.arm_model();
        // The two certificates are independent SDPs: solved side by side on rayon's pool.
        watch.progress("the certificates' SDPs", cert_truths.len() as u64);
        let (dn, q) = rayon::join(
            || cert::certify_inner_loop_watched(&cert_truths, &f.inner, &region, watch),
            || {
                (!all_inner).then(|| {
                    cert::certify_watched(
                        &model,
                        &cert_truths,
                        &f.rcf.a1,
                        &f.inner,
                        &region,
                        sigma,
                        watch,
                    )
                })
            },
        );
        (Some(dn), q)
    };
    // The region by the bound, from the inner loop's storage (cert::inner_loop_descriptor).
    let region_proof = inner_c.as_ref().filter(|c| c.gamma.is_some()).map(|c| {
        let model = sc.arm_model();
        let nominal = region::Nominal::of(sc, &model, &f.inner);
        region::prove_watched(
            &nominal,
            &cert_truths,
            &region,
            &c.state_bound,
            0.0,
            region::MAX_HALVINGS,
            watch,
        )
    });
    Certificates {
        cert_deltas,
        refusal,
        sigma,
        inner_c,
        q_c,
        region_proof,
        cover: None,
    }
}

fn robust_stability(
    sc: &Scenario,
    s: &CheckSettings,
    watch: &dyn super::CheckWatch,
) -> (Condition, Option<f64>, usize, ArmCertificate) {
    let horizon = sc.spec().simulation.horizon;
    // The lower bound's searches and the certificates are independent: side by side.
    let ((est, jac_l, sweep_runs), certs) = rayon::join(
        || {
            let ((est, jac_l), sweep_runs) = rayon::join(
                || (lipschitz(sc, s), jacobian_lower_bound(sc, sc.arm_truth())),
                || region_sweep(sc, s),
            );
            (est, jac_l, sweep_runs)
        },
        || certificates(sc, s, watch),
    );
    let fmt_d = |d: &[f64; 3]| format!("δ = ({:+.4}, {:+.4}, {:+.4})", d[0], d[1], d[2]);
    let worst = |which: usize| -> Option<(f64, String)> {
        let mut w: Option<(f64, String)> = Some((0.0, String::new()));
        for (d, a, b) in &est.per_point {
            let x = if which == 0 { a } else { b };
            match (x, w.as_mut()) {
                (None, _) => return None,
                (Some((r, label)), Some(cur)) if *r > cur.0 => {
                    *cur = (*r, format!("{label} at {}", fmt_d(d)))
                }
                _ => {}
            }
        }
        w
    };
    let mut items = Vec::new();
    for (which, what) in [
        (
            0,
            "ΔN with the disturbance torque (as the paper summarises it)",
        ),
        (1, "ΔN from the structural uncertainty alone"),
    ] {
        items.push(match worst(which) {
            Some((r, at)) => Item::verdict(format!("{what}: largest ratio"), r, r < 1.0)
                .with_note(format!("worst pair: {at}")),
            None => Item::verdict(format!("{what}: an evaluation diverged"), 0.0, false),
        });
    }
    for (d, a, b) in &est.per_point {
        for (x, what) in [(a, "with the disturbance"), (b, "structural alone")] {
            items.push(match x {
                Some((r, label)) => Item::verdict(format!("at {}, {what}", fmt_d(d)), *r, *r < 1.0)
                    .with_note(format!("worst: {label}")),
                None => Item::verdict(
                    format!("at {}, {what}: an evaluation diverged", fmt_d(d)),
                    0.0,
                    false,
                ),
            });
        }
    }
    let pairs_l = worst(0).map(|w| w.0);
    let npairs = est.pairs * est.per_point.len();
    let f = sc.arm_factorization();
    let own = sc.spec().arm.delta;
    let lower = match (pairs_l, jac_l) {
        (Some(a), Some(b)) => Some(a.max(b)),
        _ => None,
    };
    let region = sc.spec().arm.region;
    let region_holds = est.envelope.inside(&region);
    let ig = |g: Vec2| g[0];
    let inner_gains = [ig(f.inner.kp), ig(f.inner.kd), ig(f.inner.ki)];
    let all_inner = f.all_inner();
    let Certificates {
        cert_deltas,
        refusal,
        sigma,
        inner_c,
        q_c,
        region_proof,
        cover,
    } = certs;
    // The arms the certificate covers: the hull of its vertices, or the cover's certified
    // cells.
    let covers = |d: &[f64; 3]| -> bool {
        match &cover {
            Some(c) => c.certified().any(|c| super::cover::in_cell(&c.vertices, d)),
            None => cert::in_hull(&cert_deltas, d),
        }
    };
    let sweep = region_sweep_summary(sc, &sweep_runs, &covers);
    let b = delta_box(sc);
    let z = sc.arm_model();
    let weight = (sigma * horizon).exp();
    // The inner loop alone is asymptotically stable (σ = 0): its bound holds for every horizon.
    let certified = || cover.iter().flat_map(|c| c.certified());
    let largest = |x: &mut dyn Iterator<Item = f64>| x.reduce(f64::max);
    let inner_gain = if cover.is_some() {
        largest(&mut certified().filter_map(|c| c.inner_gain))
    } else {
        inner_c.as_ref().and_then(|c| c.gamma)
    };
    let upper = if all_inner {
        inner_gain.map(|_| 0.0)
    } else if cover.is_some() {
        largest(&mut certified().filter_map(|c| c.upper_bound))
    } else {
        q_c.as_ref().and_then(|c| c.gamma).map(|g| g * weight)
    };
    // With the cover: the scenario's own δ in a certified cell.
    let region_proved = if cover.is_some() {
        covers(&own)
    } else {
        region_proof.as_ref().is_some_and(|p| p.holds)
    };
    let verdict = if lower.is_none_or(|l| l >= 1.0) {
        certificate::Verdict::Fails
    } else if upper.is_some_and(|u| u < 1.0)
        && inner_gain.is_some()
        && region_holds
        && region_proved
        && sweep.holds_in_hull
    {
        certificate::Verdict::Certified
    } else {
        certificate::Verdict::EstimatedOnly
    };
    let excluded: Vec<[f64; 3]> = corners(&b)
        .into_iter()
        .filter(|c| !z.perturbed(*c).physicality().holds())
        .collect();
    // Which of the points evaluated (the scenario's δ first) the certificate covers.
    let mut tested = vec![own];
    tested.extend(est.points.iter().copied().filter(|p| *p != own));
    let (covered, uncertified): (Vec<[f64; 3]>, Vec<[f64; 3]>) =
        tested.into_iter().partition(|p| covers(p));
    // The share of the box's physical part the hull covers, on a 10³ midpoint grid (the
    // hull is convex and inside the physical part, which is convex: M ≻ 0 is an LMI in Z).
    let covered_fraction = if let Some(c) = &cover {
        Some(c.certified_share)
    } else if s.certify_box {
        let n = 10;
        let span = |i: usize, k: usize| b[i].0 + (b[i].1 - b[i].0) * (k as f64 + 0.5) / n as f64;
        let physical: Vec<[f64; 3]> = (0..n * n * n)
            .map(|k| [span(0, k / (n * n)), span(1, k / n % n), span(2, k % n)])
            .filter(|d| z.perturbed(*d).physicality().holds())
            .collect();
        let inside = physical
            .par_iter()
            .filter(|d| cert::in_hull(&cert_deltas, d))
            .count();
        (!physical.is_empty()).then(|| inside as f64 / physical.len() as f64)
    } else {
        None
    };
    let status = |c: &Option<lmi::GainCertificate>| certificate::SdpRun::of(c.as_ref());
    let certificate = ArmCertificate {
        verdict,
        factorization: inner_gains,
        q_identically_zero: all_inner,
        lower_bound: lower,
        lower_bound_pairs: pairs_l,
        lower_bound_jacobian: jac_l,
        upper_bound: upper,
        inner_gain,
        delta: own,
        region,
        region_seen: est.envelope,
        region_holds,
        region_proof: region_proof.clone(),
        region_sweep: sweep.clone(),
        sigma,
        horizon,
        lmi_margin: q_c.as_ref().map(|c| c.margin),
        inner_lmi_margin: inner_c.as_ref().map(|c| c.margin),
        solver_status: match &cover {
            Some(c) => certificate::CertificateStatus::Cover { sdps: c.sdps },
            None => certificate::CertificateStatus::Lmi {
                q: if all_inner {
                    certificate::SdpRun::NotNeeded
                } else {
                    status(&q_c)
                },
                inner: status(&inner_c),
            },
        },
        refusal,
        excluded_corners: excluded,
        certified_vertices: cert_deltas.clone(),
        covered_fraction,
        covered_points: covered,
        uncertified_points: uncertified,
        cover: cover.clone(),
    };
    items.insert(
        0,
        Item::value(
            "lower bound L, Jacobian search at C1(r1) (top singular direction, genuine pair)",
            jac_l.unwrap_or(0.0),
        )
        .with_note(if jac_l.is_some() {
            "at the scenario's δ, with the disturbance".to_string()
        } else {
            "an evaluation diverged".to_string()
        }),
    );
    let env = est.envelope;
    items.insert(
        1,
        Item::verdict(
            format!(
                "region: every trajectory evaluated inside θ2 ∈ [{}, {}], |θ̇| ≤ {}, |θ̈| ≤ {}",
                region.theta2[0], region.theta2[1], region.omega, region.alpha
            ),
            (env.omega / region.omega).max(env.alpha / region.alpha),
            region_holds,
        )
        .with_note(format!(
            "seen θ2 ∈ [{:.4}, {:.4}], |θ̇| ≤ {:.4}, |θ̈| ≤ {:.4} (value: largest fraction of ω̄, ᾱ used)",
            env.theta2[0], env.theta2[1], env.omega, env.alpha
        )),
    );
    items.insert(
        2,
        match (&cover, &region_proof) {
            (Some(c), _) => {
                let m = certified()
                    .filter_map(|c| c.region_margin)
                    .reduce(f64::min);
                let n = certified().count();
                Item::verdict(
                    "region, by the bound, cell by cell: the reference, the disturbance and every true arm of each certified cell keep the state inside",
                    m.unwrap_or(0.0),
                    region_proved,
                )
                .with_note(format!(
                    "{n} of {} cells proved ({} region cells in all, vertex runs: {} made, {} reused); \
                     the scenario's δ {} a certified cell (value: smallest relative margin)",
                    c.cells.len(),
                    certified().map(|c| c.region_cells).sum::<usize>(),
                    c.runs_made,
                    c.runs_reused,
                    if region_proved { "lies in" } else { "lies in no" }
                ))
            }
            (None, region_proof) => match region_proof {
            Some(p) => Item::verdict(
                "region, by the bound: the reference, the disturbance and every true arm certified keep the state inside",
                p.margin,
                p.holds,
            )
            .with_note(format!(
                "a computed nominal run and the inner loop's storage: |θ − θ̂| ≤ {:.3e} rad around it \
                 (residual ≤ {:.3e} N·m), |θ − r1| ≤ {:.3e} rad, θ2 ∈ [{:.4}, {:.4}], |θ̇| ≤ {:.4}, \
                 |θ̈| ≤ {:.4} (value: smallest relative margin){}",
                p.deviation,
                p.residual,
                p.error,
                p.theta2[0],
                p.theta2[1],
                p.omega,
                p.alpha,
                p.why_not.as_ref().map_or(String::new(), |w| format!("; not proved {w}"))
            ) + &p.between.as_ref().map_or(String::new(), |b| match &b.why_not {
                None => format!(
                    "; between the vertices (every true arm in their hull, {} cells): proved, \
                     residual ≤ {:.3e} N·m, |θ − θ̂| ≤ {:.3e} rad, |θ̈| ≤ {:.4}, margin {:.3}",
                    b.cells, b.residual, b.deviation, b.alpha, b.margin
                ),
                Some(w) => format!(
                    "; between the vertices ({} cells): not proved {w} (residual ≤ {:.3e} N·m; \
                     confirmed by the sweep only)",
                    b.cells, b.residual
                ),
            })),
            None => Item::verdict("region, by the bound: no inner-loop storage to bound it", 0.0, false),
        },
        },
    );
    let se = sweep.envelope;
    items.insert(
        3,
        Item::verdict(
            format!(
                "region, over a sweep of the δ box: {} physical true arms under C1(r1) and the disturbance stay inside",
                sweep.samples
            ),
            sweep.margin,
            sweep.holds,
        )
        .with_note(format!(
            "seen θ2 ∈ [{:.4}, {:.4}], |θ̇| ≤ {:.4}, |θ̈| ≤ {:.4}; {} diverged, {} too stiff for the run's step; \
             {} inside the certificate's hull{} (value: smallest relative margin; seed {})",
            se.theta2[0],
            se.theta2[1],
            se.omega,
            se.alpha,
            sweep.diverged,
            sweep.unresolved,
            sweep.in_hull,
            if sweep.holds_in_hull { "" } else { ", not all inside the region" },
            s.seed
        )),
    );
    let mut cert_item = match (&refusal, all_inner, upper) {
        (Some(r), _, _) => {
            Item::verdict("upper bound U: refused", 0.0, false).with_note(r.to_string())
        }
        (None, true, _) => Item::value("upper bound U: Q ≡ 0 (A′ = 0)", 0.0).with_note(
            "condition (4) is vacuous: the obligation lies wholly in the inner loop (its certificate below)",
        ),
        (None, false, Some(u)) => Item::verdict("upper bound U (certified on the region)", u, u < 1.0),
        (None, false, None) => Item::verdict("upper bound U: no certificate", 0.0, false),
    };
    let cert_set = if let Some(c) = &cover {
        format!(
            "over each cell of the cover of the box's physical part ({} cells, {:.1} % of it certified)",
            c.cells.len(),
            100.0 * c.certified_share
        )
    } else if s.certify_box && cert_deltas.len() > 1 {
        format!(
            "for every true arm in the hull of the box's {} physical corners",
            cert_deltas.len()
        )
    } else {
        "at the scenario's δ".to_string()
    };
    if refusal.is_none() && !all_inner {
        cert_item = cert_item.with_note(match &cover {
            Some(_) => format!(
                "LMI {cert_set}, σ = {sigma:.4} /s; the largest over the certified cells; {}",
                certificate.solver_status
            ),
            None => format!(
                "LMI {cert_set}, σ = {sigma:.4} /s; Clarabel: {}; margin {:.3e}",
                status(&q_c),
                q_c.as_ref().map_or(0.0, |c| c.margin)
            ),
        });
    }
    items.insert(3, cert_item);
    let n_points = certificate.covered_points.len() + certificate.uncertified_points.len();
    items.insert(
        4,
        Item::value(
            "points evaluated that the certificate covers",
            certificate.covered_points.len() as f64,
        )
        .with_note(format!(
            "of {n_points} (the scenario's δ, the box's physical corners, random physical points); \
             excluded non-physical corners: {}{}",
            certificate.excluded_corners.len(),
            match certificate.covered_fraction {
                Some(f) if cover.is_some() => format!(
                    "; the certified cells hold {:.1} % of the box's physical part",
                    100.0 * f
                ),
                Some(f) => format!(
                    "; the hull holds {:.1} % of the box's physical part (10³ grid)",
                    100.0 * f
                ),
                None => "; certifying the box (`certify_box`) covers the box's physical hull".to_string(),
            }
        )),
    );
    items.insert(
        5,
        match inner_gain {
            Some(g) => Item::verdict(
                "inner loop: the true inner loop's certified incremental gain, added torque ↦ θ (rad per N·m)",
                g,
                true,
            ),
            None => Item::verdict("inner loop: no contraction certificate", 0.0, false),
        }
        .with_note(if cover.is_some() {
            "the largest over the certified cells (one SDP per cell)".to_string()
        } else {
            format!("Clarabel: {}", status(&inner_c))
        }),
    );
    if let Some(c) = &cover {
        items.insert(
            6,
            Item::value("the cover: share of the box's physical part certified", c.certified_share)
                .with_note(format!(
                    "{} cells (cones from δ = ({:+.3}, {:+.3}, {:+.3})); {:.1} % of the arms the proof resolves \
                     (λ_min(M̃) ≥ {:.3e} kg·m²); apart: {:.1} % too close to singular, {:.1} % between the cells \
                     and the curved boundary, {:.1} % in cells not certified ({:.1} % holding an arm whose own \
                     bound is ≥ 1), {:.1} % not done",
                    c.cells.len(),
                    c.center[0],
                    c.center[1],
                    c.center[2],
                    100.0 * c.certified_share_of_resolved,
                    c.resolved_inertia,
                    100.0 * c.singular_share,
                    100.0 * c.gap_share,
                    100.0 * c.failed_share,
                    100.0 * c.failed_at_an_arm_share,
                    100.0 * c.not_done_share
                )),
        );
    }
    let figure = if verdict == certificate::Verdict::Certified {
        upper
    } else {
        lower
    };
    let verdict_text = match verdict {
        certificate::Verdict::Certified => "holds (certified: U < 1)",
        certificate::Verdict::EstimatedOnly => "holds (estimated only: L < 1, no certificate)",
        certificate::Verdict::Fails => "fails",
    };
    let cond = Condition {
        id: "robust-stability",
        title: format!(
            "‖(A′(N′ + ΔN′) − A′ N′) M⁻¹‖ < 1, M = T′ = T1 (eq. 4); A_in = ({}, {}, {}): {verdict_text}",
            inner_gains[0], inner_gains[1], inner_gains[2]
        ),
        figure,
        unit: "",
        bound: "< 1".into(),
        holds: verdict != certificate::Verdict::Fails,
        counts: true,
        method: format!(
            "lower bound L: Lipschitz ratio ‖Q(va) − Q(vb)‖ / ‖va − vb‖ in L2[0, {horizon} s], Q = A′ ΔN′ T′⁻¹, \
             ΔN′ = P̃′ D′ − N′, over {} signal pairs (random, smooth, step-like torques around C1(r1)) at each of {} \
             physical points of the δ box ({npairs} pairs), and a Jacobian search; upper bound U: bounded real \
             lemma on the declared region (Clarabel), {cert_set}",
            est.pairs,
            est.per_point.len()
        ),
        items,
    };
    (cond, est.inverse_gain, npairs, certificate)
}

fn tracking_model(sc: &Scenario) -> Condition {
    let rcf = sc.arm_rcf();
    // The path was checked when the scenario was resolved; the stage times lie on its grid.
    let r = |t: f64| sc.joint_reference().at(t).unwrap_or_default();
    let input = TrackingInput {
        rcf: &rcf,
        reference: r,
    };
    let (h, n) = (sc.step(), sc.steps());
    let r0 = sc.tables().r1[0];
    let w = rcf.t1_inverse(&input, r0.w, r0.dw, h, n);
    let worst = w
        .iter()
        .enumerate()
        .map(|(k, wk)| (wk - sc.tables().r1[2 * k].w).norm())
        .fold(0.0, f64::max);
    let worst = if worst.is_finite() { worst } else { f64::MAX };
    Condition {
        id: "tracking-model",
        title: "N1 T1⁻¹ C1 = I on the model".into(),
        figure: Some(worst),
        unit: "rad",
        bound: "≤ 1e-8 rad".into(),
        holds: worst <= 1e-8,
        counts: true,
        method: format!(
            "C1 applied to r1, T1⁻¹ by RK4 at h = {h} s over the horizon; max |w − r1|"
        ),
        items: vec![],
    }
}

fn tracking_true(run: &TrueRun) -> Condition {
    Condition {
        id: "tracking-true",
        title: "N1 T1⁻¹ C1 = I on the true plant (the simulated closed loop)".into(),
        figure: Some(run.joint_error_max),
        unit: "rad",
        bound: "shown, not required".into(),
        holds: true,
        counts: false,
        method: format!(
            "the true arm with the disturbance, simulated: max |θ − θd| over {} samples; outcome: {}",
            run.metrics.samples, run.outcome
        ),
        items: vec![Item::value("largest endpoint error ‖p − p_d‖ (m)", run.metrics.endpoint_error_max)],
    }
}

/// The arm's report.
pub fn check_arm(
    sc: &Scenario,
    s: &CheckSettings,
    run: &TrueRun,
    watch: &dyn super::CheckWatch,
) -> (LoopReport, ArmCertificate) {
    let (rs, inv_gain, pairs, certificate) = robust_stability(sc, s, watch);
    let report = LoopReport {
        name: "arm".into(),
        conditions: vec![
            bezout(sc, s),
            unimodular(sc, s, inv_gain, pairs),
            rs,
            tracking_model(sc),
            tracking_true(run),
            physical(sc, s),
        ],
    };
    (report, certificate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delta_n_vanishes_when_the_true_arm_is_the_model() {
        // With Z̃ = Z and no disturbance, P̃ D1 = N1: θ ≡ w and Q(v) = 0 for every v.
        let sc = Scenario::paper();
        let mut g = SignalGen::new(7);
        let p = g.signal(Family::Random, 0.5, 12.0, Vec2::zeros());
        let half = 0.5 * sc.step();
        let tab: Vec<Vec2> = (0..sc.tables().r1.len())
            .map(|j| p.jet(j as f64 * half).w)
            .collect();
        let (q, w, _) = eq4_run(&sc, sc.arm_model(), &tab, false).unwrap();
        let worst = q.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(worst < 1e-9, "{worst:e}");
        // and T1⁻¹ really moved: w is not the reference
        let moved = w
            .iter()
            .zip(sc.tables().r1.iter().step_by(2))
            .map(|(a, r)| (a - r.w).norm())
            .fold(0.0, f64::max);
        assert!(moved > 1e-4, "{moved:e}");
        // all of A1 inside the plant: A′ = 0, so Q ≡ 0 exactly whatever the true arm
        let mut spec = sc.spec().clone();
        spec.arm.factorization = crate::scenario::FactorizationSpec {
            kp: spec.arm.kp,
            kd: spec.arm.kd,
            ki: spec.arm.ki,
        };
        let all = Scenario::resolve(spec).unwrap();
        assert!(all.arm_factorization().all_inner());
        let (q0, _, _) = eq4_run(&all, all.arm_truth(), &tab, true).unwrap();
        assert!(q0.iter().all(|v| *v == Vec2::zeros()));
        // with the true arm it does not vanish
        let (q, _, _) = eq4_run(&sc, sc.arm_truth(), &tab, false).unwrap();
        assert!(q.iter().map(|v| v.norm()).fold(0.0, f64::max) > 1e-3);
    }
}
