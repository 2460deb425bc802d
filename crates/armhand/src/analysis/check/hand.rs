//! Each finger's conditions, computed exactly from the piecewise-linear operators of
//! [`crate::rcf::hand`] and [`crate::control::finger_loop`].

use super::{CheckSettings, Condition, Item, LoopReport, TrueRun};
use crate::control::finger_loop::{FingerChannel, FingerFailure, FingerLoop, LoopSolutions};
use crate::model::finger::{Branch, FingerGains, ForceModel};
use crate::operators::{Invertible, Operator};
use crate::rcf::hand::{B2Inverse, BranchRule, FingerRcf, A2};
use crate::scenario::uncertainty::ParamId;
use crate::scenario::Scenario;

const BRANCHES: [Branch; 2] = [Branch::Positive, Branch::Negative];

/// A unit quasi-state on branch `b`.
fn unit(b: Branch) -> f64 {
    match b {
        Branch::Positive => 1.0,
        Branch::Negative => -1.0,
    }
}

struct Finger {
    model: FingerGains,
    beta: f64,
    rule: BranchRule,
    /// Declared Δ bounds per branch `(lo, hi)`, or the scenario's Δ when not declared.
    delta: [(f64, f64); 2],
    /// The scenario's true gains.
    truth: FingerGains,
    r_range: (f64, f64),
}

impl Finger {
    fn of(sc: &Scenario, i: usize) -> Finger {
        let spec = sc.spec();
        let f = &spec.hand.fingers[i];
        let mut delta = [(f.delta[0], f.delta[0]), (f.delta[1], f.delta[1])];
        if let Ok(u) = spec.uncertainty.resolve(spec.hand.fingers.len()) {
            for p in u {
                if let ParamId::FingerDelta { finger, branch } = p.id {
                    if finger == i {
                        delta[branch] = p.dist.bounds();
                    }
                }
            }
        }
        let r2 = &sc.tables().r2;
        let r_range = (
            r2.iter().copied().fold(f64::INFINITY, f64::min),
            r2.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        Finger {
            model: f.model(),
            beta: spec.hand.beta,
            rule: spec.hand.branch,
            delta,
            truth: f.truth(),
            r_range,
        }
    }
    fn rcf(&self, b: Branch) -> FingerRcf {
        FingerRcf {
            model: self.model,
            beta: self.beta,
            branch: b,
        }
    }
    /// The branch the loop operates on (positive under the `sgn(e)` rule, for the figures
    /// that need one).
    fn operating(&self) -> Option<Branch> {
        self.rule.operating()
    }
    fn counts_branch(&self, b: Branch) -> bool {
        self.operating().is_none_or(|o| o == b)
    }
    fn references(&self) -> Vec<f64> {
        let (lo, hi) = self.r_range;
        if hi > lo {
            (0..=100)
                .map(|k| lo + (hi - lo) * k as f64 / 100.0)
                .collect()
        } else {
            vec![lo]
        }
    }
    fn model_loop(&self, rule: BranchRule, plant: FingerGains) -> FingerLoop {
        FingerLoop {
            a2: A2 { beta: self.beta },
            b2_inverse: B2Inverse {
                beta: self.beta,
                model: self.model,
                rule,
            },
            plant: ForceModel { gains: plant },
        }
    }
}

fn branch_label(f: &Finger, b: Branch) -> String {
    let tag = match f.operating() {
        Some(o) if o == b => " (operating)",
        Some(_) => " (not operating)",
        None => "",
    };
    format!("{} branch{tag}", b.name())
}

fn bezout(f: &Finger) -> Condition {
    // Quasi-states on each branch: a uniform grid, a smooth sweep and step-like levels.
    let samples: Vec<f64> = (1..=400)
        .map(|k| k as f64 * 0.1)
        .chain((0..200).map(|k| 20.0 * (1.0 + (k as f64 * 0.05).sin())))
        .chain([0.0, 1e-9, 1e3, 1e6])
        .collect();
    let mut items = Vec::new();
    let mut worst_counting: f64 = 0.0;
    for b in BRANCHES {
        let rcf = f.rcf(b);
        let t2 = rcf.t2();
        let a_b = f.model.on(b);
        let on = samples
            .iter()
            .map(|&w| w * unit(b))
            .map(|w| (t2.apply(&w) - a_b * w).abs() / (1.0 + (a_b * w).abs()))
            .fold(0.0, f64::max);
        let off = samples
            .iter()
            .map(|&w| -w * unit(b))
            .map(|w| (t2.apply(&w) - a_b * w).abs() / (1.0 + (a_b * w).abs()))
            .fold(0.0, f64::max);
        if f.counts_branch(b) {
            worst_counting = worst_counting.max(on);
        }
        items.push(
            Item::verdict(format!("{}: on W_b", branch_label(f, b)), on, on <= 1e-12).with_note(format!(
                "off the branch (w on the other branch) the residual is {off:.3e}: the identity is a statement on W_b"
            )),
        );
    }
    Condition {
        id: "bezout",
        title: "A2 N2 + B2 D2 = a_b w on the branch (eq. 13)".into(),
        figure: Some(worst_counting),
        unit: "",
        bound: "≤ 1e-12 (relative)".into(),
        holds: worst_counting <= 1e-12,
        counts: true,
        method: format!(
            "{} quasi-states per branch: a grid, a smooth sweep and step-like levels",
            samples.len()
        ),
        items,
    }
}

/// `T2`'s slope on the quasi-states of branch `b`, from the operators.
fn slope(rcf: &FingerRcf, b: Branch) -> f64 {
    rcf.t2().apply(&unit(b)) * unit(b)
}

fn unimodular(f: &Finger) -> (Condition, Condition) {
    let mut items = Vec::new();
    let mut holds = true;
    for b in BRANCHES {
        let rcf = f.rcf(b);
        let s = slope(&rcf, b);
        let tb = rcf.t2_on_branch();
        let w0 = 0.3 * unit(b);
        let inv = tb.apply_inverse(&tb.apply(&w0)).ok();
        let ok = s != 0.0 && inv.is_some_and(|w| (w - w0).abs() < 1e-12 && b.contains(w));
        if f.counts_branch(b) {
            holds &= ok;
        }
        items.push(
            Item::verdict(
                format!("{}: slope a_b of T2 on W_b (N/kPa)", branch_label(f, b)),
                s,
                ok,
            )
            .with_note(format!(
                "gain |a_b| = {:.6}, inverse gain 1/|a_b| = {:.4} kPa/N",
                s.abs(),
                1.0 / s.abs()
            )),
        );
    }
    let op = f.operating().unwrap_or(Branch::Positive);
    let rcf = f.rcf(op);
    let t2 = rcf.t2();
    let v = 0.1 * slope(&rcf, op);
    let whole = t2.apply_inverse(&v);
    let (whole_ok, whole_item) = match whole {
        Ok(w) => (
            true,
            Item::verdict("v = T2(0.1) has one preimage on all of W", w, true),
        ),
        Err(e) => (
            false,
            Item::verdict("v = T2(0.1): preimages on all of W", 2.0, false)
                .with_note(e.to_string()),
        ),
    };
    let slopes: Vec<String> = BRANCHES
        .iter()
        .map(|&b| format!("{} w: {:.6}", b.name(), slope(&rcf, b)))
        .collect();
    (
        Condition {
            id: "unimodular",
            title: "T2 invertible, stable, with a stable inverse on the branch".into(),
            figure: Some(slope(&f.rcf(op), op)),
            unit: "N/kPa",
            bound: "≠ 0, preimages on the branch".into(),
            holds,
            counts: true,
            method: "exact: T2 is linear on each branch of w; slope from the operators".into(),
            items,
        },
        Condition {
            id: "unimodular-whole-space",
            title: "T2 invertible on the whole quasi-state space (eq. 13 as printed)".into(),
            figure: Some(if whole_ok { 1.0 } else { 2.0 }),
            unit: "preimages",
            bound: "= 1".into(),
            holds: whole_ok,
            counts: false,
            method: format!(
                "exact: with eq. (7)'s N2, T2 on the {} branch design has slopes {}",
                op.name(),
                slopes.join(", ")
            ),
            items: vec![whole_item],
        },
    )
}

fn robust_stability(f: &Finger) -> (Condition, Condition) {
    let mut items = Vec::new();
    let mut items15 = Vec::new();
    let mut figure: f64 = 0.0;
    let mut figure15: f64 = 0.0;
    for b in BRANCHES {
        let rcf = f.rcf(b);
        let (a2, n2) = (rcf.a2(), rcf.n2());
        let w = unit(b);
        let m = rcf.t2().apply(&w);
        let (lo, hi) = f.delta[(b == Branch::Negative) as usize];
        let mut norm: f64 = 0.0;
        let mut norm15: f64 = 0.0;
        for d in [lo, hi] {
            let dn = FingerGains {
                positive: f.model.positive + if b == Branch::Positive { d } else { 0.0 },
                negative: f.model.negative + if b == Branch::Negative { d } else { 0.0 },
            };
            let diff = a2.apply(&ForceModel { gains: dn }.apply(&w)) - a2.apply(&n2.apply(&w));
            norm = norm.max((diff / m).abs());
            norm15 = norm15.max((diff / w).abs());
        }
        let counts = f.counts_branch(b);
        if counts {
            figure = figure.max(norm);
            figure15 = figure15.max(norm15);
        }
        items.push(
            Item::verdict(branch_label(f, b), norm, norm < 1.0).with_note(format!(
                "β sup|Δ| / |a_b| with Δ ∈ [{lo}, {hi}] N/kPa, a_b = {}",
                f.model.on(b)
            )),
        );
        let agree = (norm < 1.0) == (norm15 < 1.0);
        items15.push(
            Item::verdict(branch_label(f, b), norm15, norm15 < 1.0).with_note(if agree {
                format!("agrees with the normalised figure {norm:.3}")
            } else {
                format!("disagrees with the normalised figure {norm:.3}")
            }),
        );
    }
    (
        Condition {
            id: "robust-stability",
            title: "‖(A2(N2 + ΔN2) − A2 N2) M⁻¹‖ < 1, M = a_b w (eq. 4)".into(),
            figure: Some(figure),
            unit: "",
            bound: "< 1".into(),
            holds: figure < 1.0,
            counts: true,
            method: "exact: the operator is w ↦ β Δ_b w / a_b on each branch; sup over the declared Δ interval".into(),
            items,
        },
        Condition {
            id: "robust-stability-eq15",
            title: "the paper's form ‖A2(N2 + ΔN2) − A2 N2‖ = β Δ < 1 (eq. 15)".into(),
            figure: Some(figure15),
            unit: "N/kPa",
            bound: "< 1 (the paper's conclusion)".into(),
            holds: figure15 < 1.0,
            counts: false,
            method: "exact, without the normalisation by M⁻¹ that eq. (4) has".into(),
            items: items15,
        },
    )
}

fn tracking_model(f: &Finger, sc: &Scenario) -> Condition {
    let op = f.operating().unwrap_or(Branch::Positive);
    let rcf = f.rcf(op);
    let tb = rcf.t2_on_branch();
    let mut worst: f64 = 0.0;
    let mut failed = None;
    for &r in &sc.tables().r2 {
        match tb.apply_inverse(&rcf.c2().apply(&r)) {
            Ok(w) => worst = worst.max((rcf.n2().apply(&w) - r).abs() / (1.0 + r.abs())),
            Err(e) => {
                failed = Some(e.to_string());
                break;
            }
        }
    }
    let holds = failed.is_none() && worst <= 1e-12;
    Condition {
        id: "tracking-model",
        title: "N2 T2⁻¹ C2 = I on the model (eq. 17)".into(),
        figure: failed.is_none().then_some(worst),
        unit: "",
        bound: "≤ 1e-12 (relative)".into(),
        holds,
        counts: true,
        method: format!(
            "exact inverse of T2 on the {} branch, at every sample of r2 (N)",
            op.name()
        ),
        items: failed
            .map(
                |e| vec![Item::verdict("T2⁻¹ has no value on the branch", 0.0, false).with_note(e)],
            )
            .unwrap_or_default(),
    }
}

fn tracking_true(f: &Finger, i: usize, run: &TrueRun) -> Condition {
    let op = f.operating().unwrap_or(Branch::Positive);
    let k = (op == Branch::Negative) as usize;
    let mut items = Vec::new();
    let (lo, hi) = f.delta[k];
    let r = unit(op) * f.r_range.1.abs().max(1e-3);
    for d in [hi, lo] {
        let mut truth = f.model;
        match op {
            Branch::Positive => truth.positive += d,
            Branch::Negative => truth.negative += d,
        }
        let lp = f.model_loop(
            match op {
                Branch::Positive => BranchRule::Positive,
                Branch::Negative => BranchRule::Negative,
            },
            truth,
        );
        match lp.solve(r, 0.0, 0.0) {
            LoopSolutions::Unique(pt) => items.push(Item::value(
                format!("without observers (Fig. 4(a)), steady y / r at Δ = {d:+}"),
                pt.force / r,
            )),
            other => items.push(
                Item::verdict(
                    format!("without observers, Δ = {d:+}: no unique solution"),
                    0.0,
                    false,
                )
                .with_note(format!("{other:?}")),
            ),
        }
    }
    let fm = run.metrics.fingers.get(i);
    let settled = fm.map_or(0.0, |m| m.force_error_max_settled);
    items.push(Item::value(
        format!(
            "with the observers S, R (Fig. 4(b)), simulated: max |F − r2| for t ≥ {} s (N)",
            run.metrics.settle_time
        ),
        settled,
    ));
    Condition {
        id: "tracking-true",
        title: "N2 T2⁻¹ C2 = I on the true plant".into(),
        figure: Some(settled),
        unit: "N",
        bound: "shown, not required".into(),
        holds: true,
        counts: false,
        method: format!(
            "exact steady state of the loop without observers at the ends of the Δ interval; the simulated loop with observers ({})",
            run.outcome
        ),
        items,
    }
}

fn count(s: &LoopSolutions) -> (usize, Vec<f64>) {
    match s {
        LoopSolutions::Unique(pt) => (1, vec![pt.force]),
        LoopSolutions::None => (0, vec![]),
        LoopSolutions::Several { count, forces } => (*count, forces[..(*count).min(4)].to_vec()),
        LoopSolutions::Continuum => (usize::MAX, vec![]),
    }
}

fn ratios(forces: &[f64], r: f64) -> String {
    let mut v: Vec<f64> = forces.iter().map(|y| y / r).collect();
    v.sort_by(|a, b| b.total_cmp(a));
    v.iter()
        .map(|x| format!("{x:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn well_posed(f: &Finger) -> (Condition, Condition) {
    let refs = f.references();
    let rmax = *refs.last().unwrap_or(&1.0);
    let declared = f.operating();
    let counting_declared = declared.is_some();
    let op = declared.unwrap_or(Branch::Positive);
    let rule = match op {
        Branch::Positive => BranchRule::Positive,
        Branch::Negative => BranchRule::Negative,
    };
    let mut items = Vec::new();
    let mut holds = true;
    let (mut cmin, mut cmax) = (usize::MAX, 0);
    let (mut fmin, mut fmax) = (usize::MAX, 0);
    for (label, plant) in [("model", f.model), ("true plant", f.truth)] {
        let lp = f.model_loop(rule, plant);
        let (mut lo, mut hi, mut off) = (usize::MAX, 0, 0);
        let (mut flo, mut fhi) = (usize::MAX, 0);
        let mut full_forces = vec![];
        for &r in &refs {
            let s = lp.solve(r, 0.0, 0.0);
            let (n, _) = count(&s);
            let on = matches!(s, LoopSolutions::Unique(pt) if op.contains(pt.actuator_pressure));
            off += (n == 1 && !on) as usize;
            lo = lo.min(n);
            hi = hi.max(n);
            let (nf, forces) = count(&lp.solve_full(r, 0.0, 0.0));
            flo = flo.min(nf);
            fhi = fhi.max(nf);
            if r == rmax {
                full_forces = forces;
            }
        }
        let ok = lo == 1 && hi == 1 && off == 0;
        if label == "model" {
            holds = ok;
            cmin = lo;
            cmax = hi;
            fmin = flo;
            fmax = fhi;
        }
        items.push(
            Item::verdict(
                format!("{label}: solutions on the declared {} branch", op.name()),
                hi as f64,
                ok,
            )
            .with_note(format!(
                "from {lo} to {hi} over r2 ∈ [{}, {}] N; {off} off the branch",
                f.r_range.0, f.r_range.1
            )),
        );
        items.push(
            Item::value(
                format!("{label}: solutions with both plant branches (no branch declared)"),
                fhi as f64,
            )
            .with_note(format!(
                "from {flo} to {fhi}; at r = {rmax:.4} N: y / r = {}",
                ratios(&full_forces, rmax)
            )),
        );
    }
    let _ = (cmin, fmin, fmax);
    // Eq. (12) as printed.
    let lp = f.model_loop(BranchRule::SignOfError, f.model);
    let (mut lo, mut hi) = (usize::MAX, 0);
    let mut forces_at_max = vec![];
    for &r in &refs {
        let (n, forces) = count(&lp.solve(r, 0.0, 0.0));
        lo = lo.min(n);
        hi = hi.max(n);
        if r == rmax {
            forces_at_max = forces;
        }
    }
    let soe_ok = lo == 1 && hi == 1;
    let mut soe_items =
        vec![
            Item::verdict("model: solutions with B2⁻¹ by sgn(e)", hi as f64, soe_ok).with_note(
                format!(
                    "from {lo} to {hi} over r2 ∈ [{}, {}] N",
                    f.r_range.0, f.r_range.1
                ),
            ),
        ];
    let mut sorted = forces_at_max.iter().map(|y| y / rmax).collect::<Vec<_>>();
    sorted.sort_by(|a, b| b.total_cmp(a));
    for (k, q) in sorted.iter().enumerate() {
        soe_items.push(Item::value(
            format!("solution {}: y / r at r = {rmax:.4} N", k + 1),
            *q,
        ));
    }
    (
        Condition {
            id: "well-posed",
            title: format!("the algebraic loop has one solution on the declared {} branch", op.name()),
            figure: Some(cmax as f64),
            unit: "solutions",
            bound: "= 1 for every r".into(),
            holds,
            counts: counting_declared,
            method: format!("exact: every branch piece solved, {} references over r2's range, model gains, d̂ = 0", refs.len()),
            items,
        },
        Condition {
            id: "well-posed-sign-of-error",
            title: "the loop with eq. (12)'s sgn(e) branch choice".into(),
            figure: Some(hi as f64),
            unit: "solutions",
            bound: "= 1 for every r".into(),
            holds: soe_ok,
            counts: !counting_declared,
            method: format!("exact: every piece of B2⁻¹ and of the plant, {} references, model gains, d̂ = 0", refs.len()),
            items: soe_items,
        },
    )
}

fn loop_gain(f: &Finger) -> Condition {
    let op = f.operating().unwrap_or(Branch::Positive);
    let rcf = f.rcf(op);
    // L = A2 P2 B2⁻¹ on the model, evaluated on a unit error of the operating sign.
    let e = if rcf.b2_inverse().apply(&1.0) * unit(op) > 0.0 {
        1.0
    } else {
        -1.0
    };
    let l = rcf.a2().apply(&rcf.n2().apply(&rcf.b2_inverse().apply(&e))) / e;
    Condition {
        id: "loop-gain",
        title: "gain around the hand loop e → u → y → β y, and a one-sample delay".into(),
        figure: Some(l),
        unit: "",
        bound: "|L| < 1 (contracts under a delay)".into(),
        holds: l.abs() < 1.0,
        counts: false,
        method: "exact, from A2, N2 and B2⁻¹ on the operating branch".into(),
        items: vec![
            Item::value(
                if l < 0.0 {
                    "positive feedback: the loop gain is negative"
                } else {
                    "negative feedback"
                },
                l,
            ),
            Item::verdict(
                "growth per step of y_k = (β y_{k−1} − r) / (β − 1) under a one-sample delay",
                l.abs(),
                l.abs() < 1.0,
            ),
        ],
    }
}

/// The actuator pressures `v_0` (at `t = 0`, `d̂ = 0`), `v_1` and `v_2` (the observers' first
/// and second updates, one and two hand periods later) of the finger's own loop
/// ([`FingerChannel`], as the simulation steps it) with the true gain of branch `b` at
/// `a_b + delta`; the list stops at the first sample that fails.
fn first_pressures(f: &Finger, sc: &Scenario, b: Branch, delta: f64) -> Vec<f64> {
    let mut truth = f.truth;
    match b {
        Branch::Positive => truth.positive = f.model.positive + delta,
        Branch::Negative => truth.negative = f.model.negative + delta,
    }
    let spec = sc.spec();
    let m = sc.hand_every();
    let t = sc.tables();
    let ud = |k: usize| spec.hand.disturbance.from_unit(t.u2d_unit[k]);
    let mut ch = FingerChannel::new(f.model, truth, f.beta, f.rule);
    let pressure = |r: Result<crate::control::finger_loop::LoopPoint, FingerFailure>| match r {
        Ok(pt) => Some(pt.actuator_pressure),
        Err(FingerFailure::OffBranch { pressure, .. }) => Some(pressure),
        Err(_) => None,
    };
    let mut v = Vec::with_capacity(3);
    for j in 0..3 {
        let k = (j * m).min(t.r2.len() - 1);
        let r = ch.step(t.r2[k], ud(k));
        let ok = r.is_ok();
        v.push(pressure(r).unwrap_or(f64::NAN));
        if !ok {
            break;
        }
    }
    v
}

/// Points of the Δ grid of [`branch`].
const BRANCH_GRID: usize = 2000;

/// Whether the commanded pressure stays on the operating branch over the declared interval
/// of that branch's Δ: at the first sample and the observers' first two updates, in the
/// steady state `v* = r / ã` over the force reference's range, and whether the observer's
/// transient contracts in between (`|c| < 1`: it then alternates around `v*` with a
/// shrinking amplitude, so `v_1` and `v_2` bound every later sample under slowly varying
/// signals).
fn branch(f: &Finger, sc: &Scenario) -> Condition {
    let id = "branch";
    let title = "the commanded pressure stays on the operating branch over the declared Δ".into();
    let Some(b) = f.operating() else {
        return Condition {
            id,
            title,
            figure: None,
            unit: "kPa",
            bound: "v on the branch".into(),
            holds: true,
            counts: false,
            method: "not applicable: the sign-of-error rule declares no branch".into(),
            items: vec![],
        };
    };
    let bi = match b {
        Branch::Positive => 0,
        Branch::Negative => 1,
    };
    let a = match b {
        Branch::Positive => f.model.positive,
        Branch::Negative => f.model.negative,
    };
    let (lo, hi) = f.delta[bi];
    // Signed distance into the branch: ≥ 0 on it.
    let inside = |v: f64| v * unit(b);
    // Observer transient: d̂_{k+1} − d̂* = c (d̂_k − d̂*), c = (g − 1)(β − 1) / (1 − β + β g),
    // g = ã / a; it alternates and shrinks exactly when |c| < 1.
    let c = |d: f64| {
        let g = (a + d) / a;
        (g - 1.0) * (f.beta - 1.0) / (1.0 - f.beta + f.beta * g)
    };
    let margin = |d: f64| {
        first_pressures(f, sc, b, d)
            .into_iter()
            .map(|v| {
                if v.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    inside(v)
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    let on = |d: f64| margin(d) >= 0.0 && c(d).abs() < 1.0;
    let n = if hi > lo { BRANCH_GRID } else { 0 };
    let grid: Vec<f64> = (0..=n)
        .map(|k| {
            if n == 0 {
                lo
            } else {
                lo + (hi - lo) * k as f64 / n as f64
            }
        })
        .collect();
    let margins: Vec<f64> = grid.iter().map(|&d| margin(d)).collect();
    let (wi, worst) =
        margins
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (i, m)| if m < acc.1 { (i, m) } else { acc },
            );
    let worst_delta = grid[wi];
    // The boundary: where the run starts or stops staying on the branch between grid
    // points, by bisection.
    let ons: Vec<bool> = grid.iter().map(|&d| on(d)).collect();
    let mut boundary = None;
    for k in 0..n {
        let (o0, o1) = (ons[k], ons[k + 1]);
        if o0 != o1 {
            let (mut x0, mut x1) = (grid[k], grid[k + 1]);
            for _ in 0..60 {
                let mid = 0.5 * (x0 + x1);
                if on(mid) == o0 {
                    x0 = mid;
                } else {
                    x1 = mid;
                }
            }
            boundary = Some(0.5 * (x0 + x1));
            break;
        }
    }
    let c_worst = grid.iter().map(|&d| c(d).abs()).fold(0.0, f64::max);
    let r_lo = f.r_range.0;
    let steady = grid
        .iter()
        .map(|&d| inside(r_lo / (a + d)))
        .fold(f64::INFINITY, f64::min);
    let holds = worst >= 0.0 && c_worst < 1.0 && steady >= 0.0;
    let name = match b {
        Branch::Positive => "positive",
        Branch::Negative => "negative",
    };
    let mut items = vec![
        Item::verdict(
            format!(
                "worst pressure into the {name} branch at t = 0 and the first two updates (Δ_{} = {worst_delta:.6} N/kPa)",
                bi + 1
            ),
            worst,
            worst >= 0.0,
        ),
        Item::verdict(
            "observer transient factor max |c| over the interval (alternating; must be < 1)",
            c_worst,
            c_worst < 1.0,
        ),
        Item::verdict(
            "steady state v* = r / ã, smallest over the reference's range (kPa)",
            steady,
            steady >= 0.0,
        ),
    ];
    if let Some(x) = boundary {
        items.push(Item::value(
            format!(
                "Δ_{} at which the run leaves the branch (first samples or |c| = 1; N/kPa)",
                bi + 1
            ),
            x,
        ));
    }
    Condition {
        id,
        title,
        figure: Some(worst),
        unit: "kPa",
        bound: format!("≥ 0 into the {name} branch"),
        holds,
        counts: true,
        method: format!(
            "the finger's own loop stepped at t = 0 and at the observers' first two updates, on {} points of the declared Δ_{} interval [{lo}, {hi}] N/kPa (bisection at a sign change); the steady state and the observer's contraction in closed form",
            grid.len(),
            bi + 1
        ),
        items,
    }
}

/// The Δ at which finger `i`'s first samples leave the branch, from `branch`.
pub fn branch_boundary(sc: &Scenario, i: usize) -> Option<f64> {
    let f = Finger::of(sc, i);
    branch(&f, sc)
        .items
        .iter()
        .find(|it| it.label.contains("leaves the branch"))
        .map(|it| it.value)
}

/// Finger `i`'s report.
pub fn check_finger(sc: &Scenario, i: usize, _s: &CheckSettings, run: &TrueRun) -> LoopReport {
    let f = Finger::of(sc, i);
    let (uni, uni_whole) = unimodular(&f);
    let (rs, rs15) = robust_stability(&f);
    let (wp, wp_soe) = well_posed(&f);
    LoopReport {
        name: format!("finger {} ({})", i + 1, sc.spec().hand.fingers[i].name),
        conditions: vec![
            bezout(&f),
            uni,
            uni_whole,
            rs,
            rs15,
            tracking_model(&f, sc),
            tracking_true(&f, i, run),
            wp,
            wp_soe,
            loop_gain(&f),
            branch(&f, sc),
        ],
    }
}

/// Finger `i`'s `robust-stability` condition alone, as [`check_finger`] reports it (the
/// normalised condition (4) over the declared Δ; needs no simulation).
pub fn robust_stability_condition(sc: &Scenario, i: usize) -> Condition {
    robust_stability(&Finger::of(sc, i)).0
}

/// Finger `i`'s `branch` condition alone, as [`check_finger`] reports it (the commanded
/// pressure's worst case over the declared Δ of the operating branch; needs no simulation).
pub fn branch_condition(sc: &Scenario, i: usize) -> Condition {
    branch(&Finger::of(sc, i), sc)
}
