//! `check`: the paper's conditions, computed from the operators and parameters of a
//! scenario — a linter for an operator-based design. It computes; it does not restate.
//!
//! For each loop (the arm; each finger) a [`LoopReport`] lists [`Condition`]s with the figure
//! computed, the bound, whether it holds, and how it was computed (exact, or a sampled
//! estimate with its sample size). Conditions marked `counts = false` are shown for
//! comparison — the paper's printed forms beside the repaired ones — and do not decide
//! whether the design passes.

pub mod arm;
pub mod cert;
pub mod certificate;
pub mod cover;
pub mod hand;
pub mod hysteresis;
pub mod lmi;
pub mod region;
pub mod signals;

use crate::scenario::Scenario;
use crate::simulation::{simulate, Metrics, Outcome, Recorder, Sample};
use serde::Serialize;

/// The scenario's true closed loop, simulated once for the `tracking-true` figures.
#[derive(Debug, Clone)]
pub struct TrueRun {
    /// How the run ended.
    pub outcome: Outcome,
    /// Its metrics.
    pub metrics: Metrics,
    /// `max_k |θ(t_k) − θd(t_k)|` (rad).
    pub joint_error_max: f64,
}

struct JointError(f64);
impl Recorder for JointError {
    fn record(&mut self, s: &Sample<'_>) {
        self.0 = self.0.max((s.q - s.q_ref).norm());
    }
}

impl TrueRun {
    /// Simulates `sc`.
    pub fn of(sc: &Scenario) -> TrueRun {
        let mut rec = (Metrics::for_scenario(sc), JointError(0.0));
        let outcome = simulate(sc, &mut rec);
        TrueRun {
            outcome,
            metrics: rec.0,
            joint_error_max: rec.1 .0,
        }
    }
}

/// One figure inside a condition (a branch, a corner, a worst pair, …).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Item {
    /// What it is.
    pub label: String,
    /// The figure (finite), in the condition's unit unless the label says otherwise.
    pub value: f64,
    /// Whether it satisfies the condition's bound, where that applies.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub holds: Option<bool>,
    /// A remark.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

impl Item {
    /// An item with a value only.
    pub fn value(label: impl Into<String>, value: f64) -> Self {
        Item {
            label: label.into(),
            value,
            holds: None,
            note: None,
        }
    }
    /// An item with a verdict.
    pub fn verdict(label: impl Into<String>, value: f64, holds: bool) -> Self {
        Item {
            holds: Some(holds),
            ..Item::value(label, value)
        }
    }
    /// Adds a remark.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }
}

/// One condition of one loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Condition {
    /// Stable identifier, e.g. `robust-stability` (see [`CONDITIONS`]).
    pub id: &'static str,
    /// One line in the paper's notation.
    pub title: String,
    /// The headline figure (absent when it could not be computed, e.g. a diverged estimate).
    pub figure: Option<f64>,
    /// Its unit (`""` for dimensionless).
    pub unit: &'static str,
    /// The bound, as text (`"< 1"`, `"≤ 1e-12"`, `"= 1 solution"`).
    pub bound: String,
    /// Whether the condition holds.
    pub holds: bool,
    /// Whether it decides the verdict (false: shown for comparison only).
    pub counts: bool,
    /// How the figure was computed: exact, or an estimate with its sample.
    pub method: String,
    /// The figures behind the headline.
    pub items: Vec<Item>,
}

/// The conditions of one loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopReport {
    /// `arm`, or `finger 1 (thumb)`.
    pub name: String,
    /// The conditions, in a fixed order.
    pub conditions: Vec<Condition>,
}

impl LoopReport {
    /// The condition with this id.
    pub fn get(&self, id: &str) -> Option<&Condition> {
        self.conditions.iter().find(|c| c.id == id)
    }
}

/// Every loop's conditions for one scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckReport {
    /// The scenario's name.
    pub scenario: String,
    /// The settings used.
    pub settings: CheckSettings,
    /// The arm first, then each finger.
    pub loops: Vec<LoopReport>,
    /// Whether every counting condition holds.
    pub all_hold: bool,
    /// The arm's condition (4): verdict, lower and upper bounds, region, LMI margin, solver
    /// status.
    pub arm_certificate: certificate::ArmCertificate,
    /// What a time budget ([`CheckWatch::seconds_left`]) cut short: the conditions it would
    /// have certified are estimated only. Empty (and absent from the JSON) without one.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub not_done: Vec<String>,
    /// Each hysteretic finger's condition (4) with its hysteresis, with and without the
    /// model's inverse in front, and the largest width scale certified and simulated
    /// ([`hysteresis`]). Empty (and absent from the JSON) without hysteretic fingers.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub hysteresis: Vec<hysteresis::FingerHysteresis>,
}

/// Sample sizes and the seed of the estimates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CheckSettings {
    /// Seed of every sampled signal and parameter point.
    pub seed: u64,
    /// Test signals per family for the identity checks.
    pub signals: usize,
    /// Signal pairs per uncertainty point for the arm's Lipschitz estimate.
    pub pairs: usize,
    /// Random uncertainty points besides the box's physical corners.
    pub points: usize,
    /// Grid points per axis for the physical fraction of the arm's box.
    pub grid: usize,
    /// Physical points of the δ box swept to confirm the arm's region by simulation.
    pub region_samples: usize,
    /// The arm's certificate over the declared δ box, not at the scenario's δ alone (4): on
    /// a box of three dimensions, cell by cell over a cover of its physical part
    /// ([`cover`]); otherwise for the convex hull of its physical corners.
    pub certify_box: bool,
    /// The most cells of the cover (`certify_box`), in `12 ..= cover::MAX_CELLS`; each costs
    /// two SDPs and a region proof. Absent from the JSON at its default.
    #[serde(skip_serializing_if = "is_default_cover_cells")]
    pub cover_cells: usize,
}

/// The cover's default number of cells.
pub const DEFAULT_COVER_CELLS: usize = 24;

fn is_default_cover_cells(n: &usize) -> bool {
    *n == DEFAULT_COVER_CELLS
}

/// Most signal pairs per uncertainty point [`CheckSettings::pairs`] takes.
pub const MAX_PAIRS: usize = 9_999;

/// Most physical points [`CheckSettings::region_samples`] takes.
pub const MAX_REGION_SAMPLES: usize = 99_999;

impl CheckSettings {
    /// The settings' bounds, for every front end that takes them from a user: `pairs` in
    /// `1 ..= MAX_PAIRS`, `region_samples` in `1 ..= MAX_REGION_SAMPLES`, `cover_cells` in
    /// `12 ..= cover::MAX_CELLS`.
    pub fn validate(&self) -> Result<(), crate::error::FieldError> {
        for (field, v, max) in [
            ("pairs", self.pairs, MAX_PAIRS),
            ("region_samples", self.region_samples, MAX_REGION_SAMPLES),
            ("cover_cells", self.cover_cells, cover::MAX_CELLS),
        ] {
            let min = if field == "cover_cells" { 12 } else { 1 };
            if !(min..=max).contains(&v) {
                return Err(crate::error::FieldError::new(
                    field,
                    v,
                    format!("must lie in {min} ..= {max}"),
                ));
            }
        }
        Ok(())
    }
}

impl Default for CheckSettings {
    fn default() -> Self {
        CheckSettings {
            seed: 1,
            signals: 8,
            pairs: 12,
            points: 2,
            grid: 100,
            region_samples: 64,
            certify_box: false,
            cover_cells: DEFAULT_COVER_CELLS,
        }
    }
}

/// Every condition's id with a one-line summary; [`explain`] gives the long text.
pub const CONDITIONS: [(&str, &str); 13] = [
    ("bezout", "A N + B D = T on test signals"),
    ("unimodular", "T invertible, stable, with a stable inverse"),
    (
        "unimodular-whole-space",
        "T invertible on the whole quasi-state space (eq. 13 as printed)",
    ),
    (
        "robust-stability",
        "‖(A(N + ΔN) − A N) M⁻¹‖ < 1 over the uncertainty set (eq. 4)",
    ),
    (
        "robust-stability-eq15",
        "the paper's own form of the hand's condition, β Δ < 1 (eq. 15)",
    ),
    ("tracking-model", "N T⁻¹ C = I on the model"),
    ("tracking-true", "N T⁻¹ C = I on the true plant"),
    (
        "well-posed",
        "the algebraic loop has exactly one solution on the declared branch",
    ),
    (
        "well-posed-sign-of-error",
        "the loop with eq. (12)'s sgn(e) branch choice",
    ),
    (
        "physical",
        "M(θ) positive definite over the uncertainty set",
    ),
    ("loop-gain", "the hand loop's gain and a one-sample delay"),
    (
        "branch",
        "the commanded pressure stays on the declared branch over the declared Δ",
    ),
    (
        "robust-stability-hysteresis",
        "condition (4) with the finger's hysteresis as a Lipschitz-bounded operator",
    ),
];

/// What a condition means, in the paper's notation; `None` for an unknown id.
pub fn explain(id: &str) -> Option<&'static str> {
    Some(match id {
        "bezout" => "Bezout identity (eq. 3): the factorization P = N D⁻¹ is right coprime when stable \
controllers A, B give A N + B D = T with T unimodular. The check applies the operators of the code — \
A N and B D composed and summed as operators — to test quasi-states (random, smooth and step-like \
signals for the arm; samples on the operating branch for a finger) and compares with T written out \
independently: T1(w) = M(w) ẅ + H(ẇ, w) + Kd ẇ + Kp w + Ki ∫w for the arm, T2(w) = a_b w for a finger. \
The figure is the largest relative residual |A N + B D − T| / (1 + |T|).",
        "unimodular" => "T must be invertible, stable, with a stable inverse (T ∈ u(W, U)). For a finger T2 \
is linear on the operating branch, T2(w) = a_b w: the check computes the slope from the operators and \
decides invertibility exactly; gains are |a_b| and 1/|a_b|. For the arm T1 is the PD+I-controlled model \
arm: injectivity is tested on pairs of distinct sampled quasi-states (the smallest ratio \
‖T1 wa − T1 wb‖ / ‖wa − wb‖ must be > 0), the stability of T1⁻¹ by Routh-Hurwitz on the arm linearised \
at rest for every θ2 (λ s³ + Kd s² + Kp s + Ki per eigenvalue λ of M(θ2)), and by the finite-horizon \
incremental gain of T1⁻¹ on sampled torque pairs (an estimate).",
        "unimodular-whole-space" => "Eq. (13) claims T = A2 N2 + B2 D2 is unimodular. With eq. (7)'s N2, \
which switches gain with the sign of w, T2 is linear on each branch with different slopes; a value v has \
one preimage per branch whose slope has the sign of v/w. When both branches give a preimage, T2 is not \
injective on the whole quasi-state space (findings §1): the check finds both preimages exactly.",
        "robust-stability" => "Robust stability (eq. 4): with M = A N + B D the nominal Bezout operator, the \
loop with the uncertain plant (N + ΔN) D⁻¹ is BIBO stable if ‖(A(N + ΔN) − A N) M⁻¹‖ < 1. For a finger \
the operators are static and linear per branch: A2 = β, ΔN2 = Δ_b w, M = a_b w, so the operator is \
w ↦ β Δ_b w / a_b with norm β |Δ_b| / |a_b|, computed exactly for each branch over the declared Δ \
interval (the operating branch decides). For the arm, the factorization is the scenario's [arm.factorization]: a part A_in of A1 moved \
into the plant (0 is the paper's; the same controller and closed loop for every choice), \
ΔN′ = P̃′ D′ − N′ (the true arm under its inner loop, driven by the model's feedforward, with the \
disturbance torque) and Q = A′ ΔN′ T′⁻¹ with A′ = A1 − A_in. Lower bound L: the Lipschitz ratio in \
L2[0, T] over signal pairs around C1(r1) at the physical corners of the declared box and random \
physical points, and a Jacobian search (the top singular direction of Q's finite-difference \
Jacobian on a sinusoid basis, then a genuine pair along it). Upper bound U: the bounded real lemma \
for the incremental system of the model and the true inner loop on the declared [arm.region], \
an LMI solved by Clarabel and verified independently (docs/check.md says what it proves). \
Verdict: holds (certified: U < 1, region proved by the bound for the nominal run and confirmed \
by simulation), holds (estimated only: L < 1), or fails (L ≥ 1).",
        "robust-stability-eq15" => "Eq. (15) writes ‖A2(N + ΔN) − A2 N‖ = β Δ and concludes stability from \
β Δ < 1. It drops the normalisation by M⁻¹ of condition (4); the normalised figure is β |Δ| / |a_b| \
(see robust-stability). Shown for comparison, with the branches where the two disagree.",
        "tracking-model" => "Tracking (eq. 17 and its arm analogue): N T⁻¹ C = I on the model. For the arm, \
C1 = T1 is applied to the joint reference r1 and T1⁻¹ is evaluated by integrating the model closed loop; \
the figure is max |N1 T1⁻¹ C1 r1 − r1| over the horizon (rad). For a finger, max |N2 T2⁻¹ C2 r2 − r2| \
over the reference's samples (N).",
        "tracking-true" => "The same identity on the true plant, which it does not satisfy exactly: for the \
arm the largest joint error of the true closed loop |θ − θd| (rad); for a finger the steady ratio y/r of \
the loop without observers (Fig. 4(a)) at the ends of the declared Δ interval, and the largest force error \
of the simulated loop with the observers S, R (Fig. 4(b)) after the settle time.",
        "well-posed" => "The hand loop e = r − A2(y), u = B2⁻¹(e), y = P2(u) is algebraic: it must have exactly \
one solution at every sample. On the declared operating branch the loop is one linear equation; the \
check counts its solutions over the reference's range on the model, and whether each keeps the pressure \
on the branch. It also counts the solutions with both branches of the plant, which the declared branch \
excludes.",
        "well-posed-sign-of-error" => "The loop with B2⁻¹ choosing its branch by sgn(e), as eq. (12) is \
printed: every piece of B2⁻¹ and of the plant is solved and the consistent solutions counted over the \
reference's range on the model. Two solutions (y = r and y ≈ 0.2 r) mean a simulator's result depends on \
its start value (findings §1).",
        "physical" => "M(θ) is positive definite for every θ exactly when Z3 > 0 and Z3 (Z1 − Z3) > Z2² \
(positive masses and inertias also give Z1 > 2 Z2). The check tests the corners of the declared box of the \
arm's δ, names the violating corners, and gives the non-physical fraction of the box's volume on a grid \
(findings §4).",
        "branch" => "Whether the hand's loop stays on its declared branch (findings §1, §6). The loop is \
static and piecewise linear per sample, so the finger's own loop is stepped exactly: at t = 0 (observer estimate \
d̂ = 0) and at the observers' first two updates (one and two hand periods later), for the true gain a_b + Δ_b at 2001 points of the \
declared interval of Δ_b (refined by bisection where the sign changes). In the steady state the observer gives \
y = r, so v* = r / ã, on the branch when ã has the branch's sign; between the first update and the steady state \
the estimate's error is multiplied by c = (g − 1)(β − 1)/(1 − β + β g), g = ã / a, each sample: it alternates \
and shrinks only if |c| < 1. The condition holds when the first three samples are on the branch over the whole \
interval (with |c| < 1 they bound every later sample under slowly varying signals), |c| < 1 there, and the steady state is on the branch; it names the worst Δ and the Δ where the run \
leaves the branch (its first samples or |c| = 1).",
        "loop-gain" => "The gain around the hand's algebraic loop, e → u → y → β y, is \
A2 P2 B2⁻¹ = β a / ((1 − β) a) = −β / (β − 1): for β in (2, 3) it is positive feedback of magnitude \
1.5 to 2. The loop tracks exactly only while solved as an algebraic equation; with a one-sample delay the \
iteration y_k = (β y_{k−1} − r) / (β − 1) grows by |β / (β − 1)| per step (findings §3).",
        "robust-stability-hysteresis" => "Condition (4) for a hysteretic finger (docs/hysteresis.md, \
docs/check.md): the true finger's deviation from the model is Δ_b I + H, H = ς Σ w_i F_(r_i) \
Lipschitz with constant ς Σ |w_i| (each play is 1-Lipschitz), so condition (4) holds when \
β (sup |Δ_b| + ς Σ |w_i|) / |a_b| < 1. With the model's PI inverse C in front, the deviation is \
Δ_b I + (H − (ã_b/a_b) H_m) C, bounded by sup |Δ_b| + Σ_r |ς w_r − (ã_b/a_b) ς_m w^m_r| L(C), L(C) = |a_b| \
times the inverse's weight sum. The figure is the declared configuration's (compensated when \
[hand.fingers.compensation] is on); the items give both, the largest width scale ς each certifies \
(bisection on the bound) and the largest a sweep of simulations tolerates (runs that complete with \
the settled force error within 10 % of the reference's span).",
        _ => return None,
    })
}

/// The true gain deviation `Δ_b` of finger `i`'s operating branch at which the first samples
/// leave the branch (the `branch` condition's boundary), if one lies in the declared interval.
pub fn check_finger_branch_boundary(sc: &Scenario, i: usize) -> Option<f64> {
    hand::branch_boundary(sc, i)
}

/// What watches a check while it runs (argmin's observers): its progress, and a time
/// budget the caller keeps. The library reads no clock: `seconds_left` is the caller's.
/// The long stages (the certificate's SDPs, the proof of the region cell by cell) ask it
/// before they start, and an SDP is given what is left as its time limit; a stage the
/// budget cuts is reported to [`CheckWatch::stopped`] and in [`CheckReport::not_done`], and
/// what it would have proved is then estimated only (never certified).
pub trait CheckWatch: Sync {
    /// Seconds of the budget left (`None`: no budget; `≤ 0`: spent).
    fn seconds_left(&self) -> Option<f64> {
        None
    }
    /// A stage of the check began, or made progress: `done` units (cells, vertices) so far.
    fn progress(&self, _stage: &str, _done: u64) {}
    /// The budget cut `what` short.
    fn stopped(&self, _what: &str) {}
}

/// No progress, no budget.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unwatched;

impl CheckWatch for Unwatched {}

/// Collects what the budget cut, around the caller's watch.
struct Collect<'a> {
    inner: &'a dyn CheckWatch,
    cut: std::sync::Mutex<Vec<String>>,
}

impl CheckWatch for Collect<'_> {
    fn seconds_left(&self) -> Option<f64> {
        self.inner.seconds_left()
    }
    fn progress(&self, stage: &str, done: u64) {
        self.inner.progress(stage, done);
    }
    fn stopped(&self, what: &str) {
        self.inner.stopped(what);
        let mut cut = self.cut.lock().unwrap_or_else(|e| e.into_inner());
        if !cut.iter().any(|c| c == what) {
            cut.push(what.to_string());
        }
    }
}

/// Runs every check on a scenario. The arm's Lipschitz estimate uses all threads of the
/// current rayon pool; its result does not depend on their number.
pub fn check(sc: &Scenario, settings: &CheckSettings) -> CheckReport {
    check_watched(sc, settings, &Unwatched)
}

/// [`check`] watched by `watch`: progress, and a time budget (see [`CheckWatch`]).
pub fn check_watched(
    sc: &Scenario,
    settings: &CheckSettings,
    watch: &dyn CheckWatch,
) -> CheckReport {
    let watch = Collect {
        inner: watch,
        cut: std::sync::Mutex::new(Vec::new()),
    };
    let run = TrueRun::of(sc);
    let (arm_loop, arm_certificate) = arm::check_arm(sc, settings, &run, &watch);
    let mut loops = vec![arm_loop];
    for i in 0..sc.spec().hand.fingers.len() {
        loops.push(hand::check_finger(sc, i, settings, &run));
    }
    let hysteresis: Vec<hysteresis::FingerHysteresis> = (0..sc.spec().hand.fingers.len())
        .filter_map(|i| hysteresis::finger_hysteresis(sc, i))
        .collect();
    for h in &hysteresis {
        let declared = sc.spec().hand.fingers[h.finger]
            .compensation
            .as_ref()
            .is_some_and(|c| c.enabled);
        loops[h.finger + 1]
            .conditions
            .push(hysteresis::condition(h, declared));
    }
    let all_hold = loops
        .iter()
        .flat_map(|l| &l.conditions)
        .all(|c| !c.counts || c.holds);
    let mut not_done = watch.cut.into_inner().unwrap_or_else(|e| e.into_inner());
    not_done.sort();
    CheckReport {
        hysteresis,
        scenario: sc.spec().name.clone(),
        settings: *settings,
        loops,
        all_hold,
        arm_certificate,
        not_done,
    }
}

/// `sqrt(Σ |x_k|² Δt)`: the L2[0, T] norm of a sampled signal.
pub(crate) fn l2<I: IntoIterator<Item = f64>>(squares: I, dt: f64) -> f64 {
    (squares.into_iter().sum::<f64>() * dt).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_outside_their_bounds_name_the_field_and_the_bound() {
        assert_eq!(CheckSettings::default().validate(), Ok(()));
        let at = |pairs, region_samples| {
            CheckSettings {
                pairs,
                region_samples,
                ..CheckSettings::default()
            }
            .validate()
        };
        assert_eq!(at(MAX_PAIRS, MAX_REGION_SAMPLES), Ok(()));
        let e = at(0, 64).unwrap_err();
        assert_eq!((e.field.as_str(), e.value.as_str()), ("pairs", "0"));
        assert_eq!(e.bound, "must lie in 1 ..= 9999");
        let e = at(12, MAX_REGION_SAMPLES + 1).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`region_samples` = 100000: must lie in 1 ..= 99999"
        );
    }
}
