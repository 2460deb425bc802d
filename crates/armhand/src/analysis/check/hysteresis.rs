//! Condition (4) with a hysteretic true finger, and the largest width scale `ς` it
//! certifies, beside the largest a sweep of simulations over `ς` tolerates.
//!
//! # The bound without compensation
//!
//! The true finger is `Ñ2 = ã_b I + H`, `H = ς Σ w_i F_{r_i}` (docs/hysteresis.md), so the
//! plant's deviation from the model `N2 = a_b I` is the operator `ΔN2 = Δ_b I + H`. Every
//! play is 1-Lipschitz in the sup norm, so `ΔN2` is Lipschitz with constant at most
//! `|Δ_b| + ς Σ |w_i|`, and condition (4), `‖(A2(N2 + ΔN2) − A2 N2) M⁻¹‖ < 1` with `A2 = β`
//! and `M = a_b I`, holds when
//!
//! ```text
//! β (sup_Δ |Δ_b| + ς Σ |w_i|) / |a_b| < 1,
//! ```
//!
//! the memoryless figure of `robust-stability` plus `β ς Σ |w_i| / |a_b|`. The largest `ς`
//! it certifies is `ς* = (|a_b| / β − sup |Δ_b|) / Σ |w_i|` (none when the memoryless
//! figure already fails); `check` finds it by bisection on the bound, and a test holds the
//! bisection to the closed form and to the condition's flip just below and above it.
//!
//! # The bound with the model's inverse in front
//!
//! With compensation `C = Γ_m⁻¹ ∘ a_b`, `Γ_m = a_b I + H_m` (crate::control::finger_loop), the controller
//! drives `Ñ2 C`. From `a_b C = a_b I − H_m C`,
//!
//! ```text
//! Ñ2 C − a_b I = Δ_b I + (H − (ã_b / a_b) H_m) ∘ C,
//! ```
//!
//! so the deviation's Lipschitz constant is at most `|Δ_b| + L(H − (ã_b/a_b) H_m) · L(C)`:
//! `L(H − (ã_b/a_b) H_m) = Σ_r |ς w_r − (ã_b/a_b) ς_m w^m_r|` over the union of the two
//! threshold sets (a threshold in one set only has the other's weight 0), and `L(C) =
//! |a_b| · L(Γ_m⁻¹)`, `L(Γ_m⁻¹)` the sum of the closed-form inverse's weights' magnitudes
//! (`2/|a_b| − 1/|a_b + Σ w^m|` for positive weights). The bound is sound for every `ς`, and
//! it vanishes (but for `|Δ_b|`) at `ς w = (ã_b/a_b) ς_m w^m`, where `Ñ2 C = ã_b I` exactly:
//! the width the compensator cancels is `ã_b/a_b` times the model's, not the model's. It is
//! convex in `ς` (a sum of absolute values of affine functions, maximised over the ends of the
//! Δ interval), so the certified set is an interval `[ς_lo, ς_hi]`, found by a ternary search
//! for the minimum and bisection on both sides. The pressure disturbance is exogenous in
//! condition (4): through the hysteresis it adds a bounded signal (at most `ς Σ |w_i| sup
//! |u2d|`, the plays being 1-Lipschitz), not an incremental gain.
//!
//! # The sweep
//!
//! Beside the bound, the finger's loop is simulated (the RRCF hand with the arm at rest, as
//! `compare`'s row; the hand does not see the arm) on a grid of `ς` from 0 to
//! [`SWEEP_SPAN`] times the larger of the declared and the certified `ς`, with and without
//! the compensator, and a run *tolerates* `ς` when it completes and its settled force error
//! `max |F − r2|` (`t ≥ settle_time`) is at most [`TRACKING_FRACTION`] of the reference's
//! span `peak − preload`. The simulated figure is the largest grid `ς` up to which every
//! run tolerates it, refined by bisection toward the first grid point that does not. A
//! certificate is sufficient, not necessary: the simulated `ς` should not be below the
//! certified one; if it is, `consistent` is false and the report says so.

use crate::analysis::baseline::Controller;
use crate::analysis::compare::Row;
use crate::model::finger::Branch;
use crate::model::hysteresis::PrandtlIshlinskii;
use crate::scenario::uncertainty::ParamId;
use crate::scenario::{CompensationSpec, Scenario, ScenarioSpec};
use crate::simulation::Outcome;
use serde::Serialize;

/// Grid points of the simulated sweep over `ς`.
pub const SWEEP_POINTS: usize = 31;
/// The sweep's span as a multiple of the larger of the declared and certified `ς`.
pub const SWEEP_SPAN: f64 = 3.0;
/// A run tolerates `ς` when its settled force error is at most this fraction of `peak −
/// preload`.
pub const TRACKING_FRACTION: f64 = 0.1;
/// Bisection steps (on the bound and on the simulations).
const BISECTIONS: usize = 60;
const SIM_BISECTIONS: usize = 10;

/// One side (with or without compensation) of a finger's hysteresis certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HysteresisBound {
    /// Whether the model's PI inverse is in front of the finger.
    pub compensated: bool,
    /// The model's width scale `ς_m` (compensated side), else absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_width_scale: Option<f64>,
    /// The hysteresis's Lipschitz constant in the deviation at the declared `ς`, N/kPa:
    /// `ς Σ |w_i|` (uncompensated) or `sup_Δ L(H − (ã/a) H_m) L(C)` (compensated).
    pub lipschitz_n_per_kpa: f64,
    /// Condition (4)'s figure with it at the declared `ς`, dimensionless (`< 1` certifies).
    pub figure: f64,
    /// Whether the declared hysteresis is certified (`figure < 1`).
    pub certified: bool,
    /// The largest `ς` the bound certifies (bisection), none if no `ς ≥ 0` is.
    pub width_scale_certified: Option<f64>,
    /// The smallest `ς` the bound certifies (compensated: the interval's lower end; 0
    /// without compensation when any is).
    pub width_scale_certified_low: Option<f64>,
    /// The largest `ς` every simulated run up to it tolerates (the sweep, refined by
    /// bisection), none if the run at `ς = 0` does not.
    pub width_scale_simulated: Option<f64>,
    /// The sweep's grid: `[0, ς_max]` with [`SWEEP_POINTS`] points.
    pub sweep_max: f64,
    /// Grid points whose runs tolerate `ς`.
    pub sweep_tolerated: usize,
    /// Whether the sweep's `ς` is at least the certified one (the certificate is
    /// sufficient); `true` when nothing is certified.
    pub consistent: bool,
}

/// One hysteretic finger's certificate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FingerHysteresis {
    /// The finger's index.
    pub finger: usize,
    /// Its name.
    pub name: String,
    /// The operating branch's model gain `a_b`, N/kPa.
    pub model_gain_n_per_kpa: f64,
    /// `sup |Δ_b|` over the declared interval, N/kPa.
    pub delta_sup_n_per_kpa: f64,
    /// The declared width scale `ς`.
    pub width_scale: f64,
    /// `Σ |w_i|`, N/kPa.
    pub weights_abs_sum_n_per_kpa: f64,
    /// The settled force error a run must stay under to tolerate `ς`, N.
    pub tracking_tolerance_n: f64,
    /// Without compensation.
    pub uncompensated: HysteresisBound,
    /// With the model's PI inverse in front (the declared `[hand.fingers.compensation]`,
    /// else the true plays with `ς_m = 1`).
    pub compensated: HysteresisBound,
}

/// What the bound needs of a finger.
#[derive(Debug, Clone)]
struct Finger {
    a: f64,
    beta: f64,
    /// Ends of the declared Δ interval of the operating branch.
    delta: (f64, f64),
    /// The true plays (thresholds, unscaled weights).
    r: Vec<f64>,
    w: Vec<f64>,
    /// The model's plays, weights already scaled by ς_m.
    rm: Vec<f64>,
    wm: Vec<f64>,
    /// L(C).
    lip_c: f64,
}

impl Finger {
    /// The uncompensated deviation's Lipschitz constant at `ς` and Δ.
    fn lip_plain(&self, s: f64) -> f64 {
        s * self.w.iter().map(|w| w.abs()).sum::<f64>()
    }
    /// `L(H − (ã/a) H_m)` at `ς` and Δ, over the union of the thresholds.
    fn lip_residual(&self, s: f64, d: f64) -> f64 {
        let k = (self.a + d) / self.a;
        let (mut i, mut j, mut sum) = (0, 0, 0.0);
        while i < self.r.len() || j < self.rm.len() {
            let ri = self.r.get(i).copied().unwrap_or(f64::INFINITY);
            let rj = self.rm.get(j).copied().unwrap_or(f64::INFINITY);
            if ri == rj {
                sum += (s * self.w[i] - k * self.wm[j]).abs();
                i += 1;
                j += 1;
            } else if ri < rj {
                sum += (s * self.w[i]).abs();
                i += 1;
            } else {
                sum += (k * self.wm[j]).abs();
                j += 1;
            }
        }
        sum
    }
    /// Condition (4)'s figure at `ς`: the sup over the ends of the Δ interval.
    fn figure(&self, s: f64, compensated: bool) -> f64 {
        [self.delta.0, self.delta.1]
            .iter()
            .map(|&d| {
                let l = if compensated {
                    self.lip_residual(s, d) * self.lip_c
                } else {
                    self.lip_plain(s)
                };
                self.beta.abs() * (d.abs() + l) / self.a.abs()
            })
            .fold(0.0, f64::max)
    }
    /// The Lipschitz constant at `ς` (sup over Δ) that enters the figure.
    fn lipschitz(&self, s: f64, compensated: bool) -> f64 {
        if compensated {
            [self.delta.0, self.delta.1]
                .iter()
                .map(|&d| self.lip_residual(s, d) * self.lip_c)
                .fold(0.0, f64::max)
        } else {
            self.lip_plain(s)
        }
    }
}

/// The largest `x` in `[lo, hi]` with `ok(x)` when `ok(lo)` and not `ok(hi)`, by bisection.
fn flip(mut lo: f64, mut hi: f64, steps: usize, mut ok: impl FnMut(f64) -> bool) -> f64 {
    for _ in 0..steps {
        let mid = 0.5 * (lo + hi);
        if ok(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The certified interval `[ς_lo, ς_hi]` of `figure(ς) < 1` (convex in `ς`), or none.
fn certified(f: &Finger, compensated: bool) -> Option<(f64, f64)> {
    let g = |s: f64| f.figure(s, compensated);
    // A span past which the bound surely fails: where the hysteresis alone exceeds |a|/β.
    let per = if compensated {
        f.lip_residual(1.0, f.delta.0)
            .min(f.lip_residual(1.0, f.delta.1))
            * f.lip_c
    } else {
        f.lip_plain(1.0)
    };
    let mut top = if per > 0.0 {
        4.0 * (f.a.abs() / f.beta.abs()) / per
    } else {
        1.0
    };
    if compensated {
        // The cancelling ς (ã/a ς_m times the model's weights) lies inside.
        top = top.max(4.0);
    }
    // Ternary search for the minimum of the convex figure on [0, top].
    let (mut lo, mut hi) = (0.0, top);
    for _ in 0..200 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if g(m1) <= g(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    let best = if g(0.0) <= g(0.5 * (lo + hi)) {
        0.0
    } else {
        0.5 * (lo + hi)
    };
    if g(best) >= 1.0 {
        return None;
    }
    let mut far = top.max(2.0 * best + 1.0);
    while g(far) < 1.0 {
        far *= 2.0;
    }
    let upper = flip(best, far, BISECTIONS, |s| g(s) < 1.0);
    let lower = if g(0.0) < 1.0 {
        0.0
    } else {
        // The smallest certified ς: the flip from the failing 0 to the passing best.
        let (mut a, mut b) = (0.0, best);
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (a + b);
            if g(mid) < 1.0 {
                b = mid;
            } else {
                a = mid;
            }
        }
        b
    };
    Some((lower, upper))
}

/// The scenario with finger `i`'s true width scale `s` and its compensation on or off (the
/// model `model` when on).
fn with_scale(
    spec: &ScenarioSpec,
    i: usize,
    s: f64,
    model: Option<&CompensationSpec>,
) -> ScenarioSpec {
    let mut spec = spec.clone();
    // Only this finger's parameter: the uncertainty set is not the sweep's here.
    let f = &mut spec.hand.fingers[i];
    if let Some(h) = f.hysteresis.as_mut() {
        h.width_scale = s;
    }
    f.compensation = model.cloned();
    spec
}

/// Whether finger `i`'s run at width scale `s` tolerates it.
fn tolerates(sc: &Scenario, i: usize, s: f64, model: Option<&CompensationSpec>, tol: f64) -> bool {
    let Ok(case) = sc.with_spec(with_scale(sc.spec(), i, s, model)) else {
        return false;
    };
    let row = Row::run(Controller::RrcfHand, &case, false);
    matches!(row.outcome, Outcome::Completed { .. })
        && row.metrics.fingers.get(i).is_some_and(|m| {
            m.force_error_max_settled.is_finite() && m.force_error_max_settled <= tol
        })
}

/// The sweep's figure: the largest grid `ς` up to which every run tolerates it, refined by
/// bisection; the number of tolerating grid points.
fn simulated(
    sc: &Scenario,
    i: usize,
    max: f64,
    model: Option<&CompensationSpec>,
    tol: f64,
) -> (Option<f64>, usize) {
    let grid: Vec<f64> = (0..SWEEP_POINTS)
        .map(|k| max * k as f64 / (SWEEP_POINTS - 1) as f64)
        .collect();
    let oks: Vec<bool> = grid
        .iter()
        .map(|&s| tolerates(sc, i, s, model, tol))
        .collect();
    let count = oks.iter().filter(|&&o| o).count();
    let Some(first_bad) = oks.iter().position(|&o| !o) else {
        return (Some(max), count);
    };
    if first_bad == 0 {
        return (None, count);
    }
    let edge = flip(grid[first_bad - 1], grid[first_bad], SIM_BISECTIONS, |s| {
        tolerates(sc, i, s, model, tol)
    });
    (Some(edge), count)
}

/// Finger `i`'s data for the bound (its model gain, the ends of Δ's declared interval, the
/// true and the model's plays, `L(C)`) and the model the compensator inverts; none for a
/// finger that is not hysteretic or declares no operating branch. One construction for
/// [`finger_hysteresis`] and [`hysteresis_figure`].
fn finger_bound(sc: &Scenario, i: usize) -> Option<(Finger, CompensationSpec)> {
    let spec = sc.spec();
    let fs = &spec.hand.fingers[i];
    let h = fs.hysteresis.as_ref()?;
    let b = spec.hand.branch.operating()?;
    let bi = (b == Branch::Negative) as usize;
    let a = fs.model().on(b);
    let mut delta = (fs.delta[bi], fs.delta[bi]);
    if let Ok(u) = spec.uncertainty.resolve(spec.hand.fingers.len()) {
        for p in u {
            if let ParamId::FingerDelta { finger, branch } = p.id {
                if finger == i && branch == bi {
                    delta = p.dist.bounds();
                }
            }
        }
    }
    let model = fs
        .compensation
        .clone()
        .map(|c| CompensationSpec { enabled: true, ..c })
        .unwrap_or_default();
    let hm = model.model_operator(Some(h)).ok()?;
    // L(C) = |a| L(Γ_m⁻¹), Γ_m written with positive slopes.
    let sg = a.signum();
    let wpos: Vec<f64> = hm.weights().iter().map(|w| w * sg).collect();
    let gamma = PrandtlIshlinskii::new(a.abs(), hm.thresholds(), &wpos, None).ok()?;
    let lip_c = a.abs() * gamma.inverse().ok()?.lipschitz();
    let f = Finger {
        a,
        beta: spec.hand.beta,
        delta,
        r: h.thresholds.clone(),
        w: h.weights.clone(),
        rm: hm.thresholds().to_vec(),
        wm: hm.weights().to_vec(),
        lip_c,
    };
    Some((f, model))
}

/// Finger `i`'s hysteresis certificate, if it is hysteretic and declares an operating
/// branch.
pub fn finger_hysteresis(sc: &Scenario, i: usize) -> Option<FingerHysteresis> {
    let (f, model) = finger_bound(sc, i)?;
    let spec = sc.spec();
    let fs = &spec.hand.fingers[i];
    let h = fs.hysteresis.as_ref()?;
    let (a_gain, delta) = (f.a, f.delta);
    let r = &spec.hand.reference;
    let tol = TRACKING_FRACTION * (r.peak - r.preload).abs().max(f64::MIN_POSITIVE);
    let side = |compensated: bool| {
        let cert = certified(&f, compensated);
        let top = cert.map_or(0.0, |c| c.1).max(h.width_scale).max(0.1);
        let max = SWEEP_SPAN * top;
        let m = compensated.then_some(&model);
        let (sim, count) = simulated(sc, i, max, m, tol);
        let figure = f.figure(h.width_scale, compensated);
        HysteresisBound {
            compensated,
            model_width_scale: compensated.then_some(model.width_scale),
            lipschitz_n_per_kpa: f.lipschitz(h.width_scale, compensated),
            figure,
            certified: figure < 1.0,
            width_scale_certified: cert.map(|c| c.1),
            width_scale_certified_low: cert.map(|c| c.0),
            width_scale_simulated: sim,
            sweep_max: max,
            sweep_tolerated: count,
            consistent: match (cert, sim) {
                (None, _) => true,
                (Some(c), Some(s)) => s >= c.1,
                (Some(_), None) => false,
            },
        }
    };
    Some(FingerHysteresis {
        finger: i,
        name: fs.name.clone(),
        model_gain_n_per_kpa: a_gain,
        delta_sup_n_per_kpa: delta.0.abs().max(delta.1.abs()),
        width_scale: h.width_scale,
        weights_abs_sum_n_per_kpa: h.weights.iter().map(|w| w.abs()).sum(),
        tracking_tolerance_n: tol,
        uncompensated: side(false),
        compensated: side(true),
    })
}

/// Condition (4)'s figure for finger `i` at true width scale `s`, with or without the
/// compensator (what [`finger_hysteresis`] bisects on); none for a finger it does not
/// cover.
pub fn hysteresis_figure(sc: &Scenario, i: usize, s: f64, compensated: bool) -> Option<f64> {
    let (f, _) = finger_bound(sc, i)?;
    Some(f.figure(s, compensated))
}

/// The finger's `robust-stability-hysteresis` condition from its certificate: the declared
/// configuration's figure (`compensated` when the scenario's compensation is on) decides;
/// both sides' figures, certified and simulated width scales are its items.
pub fn condition(h: &FingerHysteresis, compensated: bool) -> super::Condition {
    use super::{Condition, Item};
    let decide = if compensated {
        &h.compensated
    } else {
        &h.uncompensated
    };
    let mut items = Vec::new();
    for s in [&h.uncompensated, &h.compensated] {
        let tag = if s.compensated {
            format!(
                "with the model's PI inverse (ς_m = {})",
                s.model_width_scale.unwrap_or(1.0)
            )
        } else {
            "without compensation".to_string()
        };
        items.push(
            Item::verdict(
                format!("{tag}: figure at ς = {}", h.width_scale),
                s.figure,
                s.certified,
            )
            .with_note(format!(
                "hysteresis Lipschitz constant {:.4e} N/kPa",
                s.lipschitz_n_per_kpa
            )),
        );
        let cert = match (s.width_scale_certified_low, s.width_scale_certified) {
            (Some(lo), Some(hi)) => format!("certified ς ∈ [{lo:.4}, {hi:.4}]"),
            _ => "no ς ≥ 0 certified".to_string(),
        };
        items.push(
            Item::value(
                format!("{tag}: largest ς certified (bisection on the bound)"),
                s.width_scale_certified.unwrap_or(0.0),
            )
            .with_note(cert),
        );
        items.push(
            Item::verdict(
                format!("{tag}: largest ς the simulations tolerate (sweep)"),
                s.width_scale_simulated.unwrap_or(0.0),
                s.consistent,
            )
            .with_note(format!(
                "{} of {SWEEP_POINTS} runs on [0, {:.4}] tolerate; at least the certified ς: {}",
                s.sweep_tolerated, s.sweep_max, s.consistent
            )),
        );
    }
    Condition {
        id: "robust-stability-hysteresis",
        title: "condition (4) with the hysteresis: β (sup|Δ| + L_H) / |a_b| < 1".into(),
        figure: Some(decide.figure),
        unit: "",
        bound: "< 1".into(),
        holds: decide.certified,
        counts: true,
        method: format!(
            "exact Lipschitz bound: L_H = ς Σ |w_i| = {:.4e} N/kPa without compensation, the \
             mismatch's residual through the inverse with it; the width scales by bisection on \
             the bound and by a sweep of {SWEEP_POINTS} simulated runs over ς",
            h.uncompensated.lipschitz_n_per_kpa
        ),
        items,
    }
}
