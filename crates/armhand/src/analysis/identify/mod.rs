//! Identification of the finger force model (eq. 5) from force-pressure measurements, and
//! synthetic measurements that follow the paper's protocol (section 4).
//!
//! **The protocol.** Each finger is measured in `sweeps` sweeps; a sweep steps the pressure
//! from −16 kPa to 40 kPa by 1 kPa (57 steady-state readings). [`identify`] fits, per finger
//! and branch, the gain of `y = a_b v` by least squares through the origin, pooled over the
//! sweeps, and reports what the data say about it:
//!
//! - the **gain** `a = Σ v y / Σ v²` with its **confidence interval** `a ± t_{1−α/2, n−1} s /
//!   √(Σ v²)`, `s² = Σ (y − a v)² / (n − 1)` (Student t; valid for independent readings);
//! - the **residual RMS** `√(Σ (y − a v)² / n)`;
//! - the **per-sweep fits** `a_k` (the same fit on one sweep's readings): mean, standard
//!   deviation, minimum, maximum, and a between-sweep interval `ā ± t_{1−α/2, K−1} std / √K`;
//! - the **uncertainty bound** `Δ` the data support: `Δ_max = max_k |a_k − a|`, the largest
//!   deviation of a per-sweep fit from the pooled fit, and `Δ_q`, the `q`-quantile (default
//!   95 %, linear interpolation between order statistics) of the same deviations;
//! - whether a line **through the origin** fits at all: the best unconstrained line
//!   `y = c + b v` is fitted, and the data are rejected when `|c| / se(c)` exceeds the
//!   two-sided `1 − origin_alpha` quantile of Student t with `n − 2` degrees of freedom
//!   (default `origin_alpha = 10⁻⁶`; intercepts below 10⁻⁹ of the largest force are round-off
//!   and never rejected);
//! - whether the residuals are **within the noise**: the lack-of-fit F-test against the
//!   replicate scatter — readings at the same pressure (equal values) and in the same
//!   direction form a group; `F = (Σ_g n_g (ȳ_g − a v_g)² / (G − 1)) / (Σ_g Σ (y − ȳ_g)² /
//!   (n − G))` on `(G − 1, n − G)` degrees of freedom, and the residuals are within the noise
//!   when its p-value is at least `noise_alpha` (default 0.01);
//! - whether the gain **drifts** between sweeps: the F-test of one common slope against one
//!   slope per sweep, `F = (Σ_k S_k (a_k − a)² / (K − 1)) / (Σ_k Σ (y − a_k v)² / (n − K))`,
//!   `S_k = Σ_{sweep k} v²`; when it rejects, the pooled interval understates the uncertainty
//!   and the between-sweep interval is the one to use;
//! - the **hysteresis** when the data hold rising and falling readings: the least-squares
//!   fit of `y = a v + (w / 2) s` with `s = −1` rising, `+1` falling, so `w` (N) is the width of
//!   the loop (falling minus rising force), with its interval (Student t, `n − 2` degrees of
//!   freedom), the largest gap between the mean falling and mean rising force at one
//!   pressure, and the lack-of-fit test of this model;
//! - per finger with both directions, the **Prandtl–Ishlinskii** fit `y = a_b p + Σ w_i
//!   F_{r_i}[p]` (weights ≥ 0 on a threshold grid, bootstrap intervals over sweeps) and the
//!   lack-of-fit choice between no loop, a constant width and PI ([`pi`]).
//!
//! **Zero pressure.** Readings at `v = 0` carry no information about a slope through the
//! origin (`a · 0 = 0` on either branch). They are left out of both branches' fits, counts
//! and degrees of freedom, and reported on their own (count, mean and standard deviation of
//! the force), which is a direct look at the origin. The positive branch is `v > 0`, the
//! negative `v < 0`.
//!
//! **Synthetic data** ([`synthesize`]): from given true gains, per finger and sweep, a rising
//! pass over the protocol's pressures, and with hysteresis `H` also a falling pass back over
//! the same pressures. A reading is `y = ã_b (1 + ε_k) v + h + σ z`: `ε_k ~ N(0, drift²)` once
//! per finger and sweep (both branches), `h = −H/2` rising and `+H/2` falling (0 without
//! hysteresis), `z ~ N(0, 1)` independent per reading, `σ` the force noise (N). The random
//! numbers come from ChaCha20 seeded with the seed, drawn in a fixed order (finger, sweep,
//! `ε`, then one `z` per reading), so a seed gives the same data on every machine.
//! [`synthesize_pi`] adds each finger's PI operator `ς Σ w_i F_{r_i}[v]` (no random numbers
//! of its own).

pub mod pi;

use crate::model::finger::{Branch, FingerGains};
use crate::scenario::uncertainty::{ParamId, UncertainParameter};
use crate::scenario::{HysteresisSpec, Scenario, ScenarioError, ScenarioSpec};
pub use pi::{HysteresisModel, LackOfFit, ModelFit, PiFit, PiIntervals, PiSettings};
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use rand_distr::{Distribution as _, StandardNormal};
use statrs::distribution::{Continuous, ContinuousCDF, FisherSnedecor, StudentsT};
use std::collections::BTreeMap;
use thiserror::Error;

/// Which way the pressure was moving when a reading was taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Direction {
    /// Pressure rising (the paper's protocol: −16 kPa up to 40 kPa).
    Rising,
    /// Pressure falling.
    Falling,
}

impl Direction {
    /// `"rising"` or `"falling"`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Rising => "rising",
            Direction::Falling => "falling",
        }
    }
    /// Parses `"rising"` or `"falling"` (any case).
    pub fn parse(s: &str) -> Option<Direction> {
        if s.eq_ignore_ascii_case("rising") {
            Some(Direction::Rising)
        } else if s.eq_ignore_ascii_case("falling") {
            Some(Direction::Falling)
        } else {
            None
        }
    }
    /// `−1` rising, `+1` falling: the sign of the hysteresis offset.
    fn sign(self) -> f64 {
        match self {
            Direction::Rising => -1.0,
            Direction::Falling => 1.0,
        }
    }
}

/// Sets every reading's direction from the pressures of its own sweep ([`infer_directions`]
/// over the readings of each `(finger, sweep)`, in the order they are in `readings`): for
/// data without a direction column.
pub fn infer_sweep_directions(readings: &mut [Reading]) {
    let mut sweeps: std::collections::BTreeMap<(u64, u64), Vec<usize>> = Default::default();
    for (k, r) in readings.iter().enumerate() {
        sweeps.entry((r.finger, r.sweep)).or_default().push(k);
    }
    for rows in sweeps.values() {
        let p: Vec<f64> = rows.iter().map(|&k| readings[k].pressure).collect();
        for (&k, d) in rows.iter().zip(infer_directions(&p)) {
            readings[k].direction = d;
        }
    }
}

/// The directions of a sweep's readings from their pressures in the order taken: a reading
/// is rising when its pressure is above the previous reading's, falling when below; at an
/// equal pressure (or for the first reading) the step to the next different pressure decides,
/// and a sweep whose pressure never changes is rising.
pub fn infer_directions(pressures: &[f64]) -> Vec<Direction> {
    let n = pressures.len();
    let step = |k: usize| -> Option<Direction> {
        // The direction of the step from reading k − 1 to reading k.
        let d = pressures[k] - pressures[k - 1];
        if d > 0.0 {
            Some(Direction::Rising)
        } else if d < 0.0 {
            Some(Direction::Falling)
        } else {
            None
        }
    };
    let mut out: Vec<Direction> = Vec::with_capacity(n);
    for k in 0..n {
        let own = if k > 0 { step(k) } else { None };
        let dir = own
            .or_else(|| ((k + 1)..n).find_map(step))
            .or_else(|| out.last().copied())
            .unwrap_or(Direction::Rising);
        out.push(dir);
    }
    out
}

/// One steady-state measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// The finger's label (any non-negative integer; fingers are ordered by label).
    pub finger: u64,
    /// The sweep's label within its finger.
    pub sweep: u64,
    /// Whether the pressure was rising or falling.
    pub direction: Direction,
    /// Pressure `v`, kPa.
    pub pressure: f64,
    /// Force `y`, N.
    pub force: f64,
}

/// The thresholds of [`identify`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Confidence level of every interval, in (0, 1); default 0.95.
    pub confidence: f64,
    /// The quantile `q` of the per-sweep deviations that gives `Δ_q`, in [0, 1]; default 0.95.
    pub delta_quantile: f64,
    /// Significance level of the through-origin test, in [0, 1); 0 switches the test off;
    /// default 10⁻⁶.
    pub origin_alpha: f64,
    /// Significance level of the lack-of-fit (residuals within the noise) and drift tests,
    /// in (0, 1); default 0.01; also the level of the hysteresis models' lack-of-fit tests.
    pub noise_alpha: f64,
    /// The Prandtl–Ishlinskii fit's grid and bootstrap ([`pi`]).
    pub pi: PiSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            confidence: 0.95,
            delta_quantile: 0.95,
            origin_alpha: 1e-6,
            noise_alpha: 0.01,
            pi: PiSettings::default(),
        }
    }
}

/// The fewest readings a branch's fit needs (the best unconstrained line, for the
/// through-origin test, needs one residual degree of freedom).
pub const MIN_BRANCH_READINGS: usize = 3;
/// The fewest distinct pressures a branch's fit needs.
pub const MIN_BRANCH_PRESSURES: usize = 2;
/// Values below this fraction of the branch's largest force (N) are round-off.
pub const ROUND_OFF: f64 = 1e-9;

/// Largest |pressure| or |force| accepted in a reading: sums of squares over many readings
/// stay far from overflow below it.
pub const MAX_READING_MAGNITUDE: f64 = 1e100;

/// Why the data cannot be identified.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentifyError {
    /// There is no reading.
    #[error("there are no readings")]
    Empty,
    /// A pressure or force is NaN or infinite.
    #[error("reading {index}: the {quantity} {value:?} is not finite")]
    NonFinite {
        /// Index of the reading (0-based, in the order given).
        index: usize,
        /// `"pressure"` or `"force"`.
        quantity: &'static str,
        /// The value.
        value: f64,
    },
    /// A pressure or force so large that sums of squares could overflow.
    #[error("reading {index}: the {quantity} {value:e} is too large: |value| must be ≤ {MAX_READING_MAGNITUDE:e}")]
    TooLarge {
        /// Index of the reading (0-based, in the order given).
        index: usize,
        /// `"pressure"` or `"force"`.
        quantity: &'static str,
        /// The value.
        value: f64,
    },
    /// The data have more fingers than a scenario may have.
    #[error("the data have {count} fingers; at most {max} are accepted")]
    TooManyFingers {
        /// The number of distinct finger labels.
        count: usize,
        /// The bound ([`crate::scenario::MAX_FINGERS`]).
        max: usize,
    },
    /// A figure of a branch's fit is not finite (the statistics would be meaningless).
    #[error(
        "finger {finger}, {} branch: the {what} is not finite; reading {index} (the largest \
         force on the branch, {value:e} N) makes the statistics meaningless",
        branch.name()
    )]
    NonFiniteFit {
        /// The finger's label.
        finger: u64,
        /// The branch.
        branch: Branch,
        /// The figure, e.g. `gain interval`.
        what: &'static str,
        /// Index of the reading with the largest |force| on the branch.
        index: usize,
        /// Its force.
        value: f64,
    },
    /// A branch has too few readings or distinct pressures to fit.
    #[error(
        "finger {finger}, {} branch: {readings} readings at {pressures} distinct pressures; the \
         fit needs at least {MIN_BRANCH_READINGS} readings at {MIN_BRANCH_PRESSURES} or more \
         distinct pressures ({})",
        branch.name(),
        branch_range(*branch)
    )]
    TooFewReadings {
        /// The finger's label.
        finger: u64,
        /// The branch.
        branch: Branch,
        /// Readings on the branch.
        readings: usize,
        /// Distinct pressures among them.
        pressures: usize,
    },
    /// A branch's data are not a line through the origin.
    #[error(
        "finger {finger}, {} branch: the data are not a line through the origin: {evidence}",
        branch.name()
    )]
    NotThroughOrigin {
        /// The finger's label.
        finger: u64,
        /// The branch.
        branch: Branch,
        /// The test and its figures.
        evidence: OriginTest,
    },
    /// The PI fit's per-sweep Gram matrices would be too large.
    #[error(
        "finger {finger}: the Prandtl–Ishlinskii fit with {thresholds} thresholds over {sweeps} \
         sweeps needs {sweeps} × ({thresholds} + 3)² numbers for its bootstrap; at most {} \
         (256 MiB) are allowed: use fewer thresholds (--pi-thresholds)",
        pi::MAX_GRAM_NUMBERS
    )]
    PiTooLarge {
        /// The finger's label.
        finger: u64,
        /// The grid's thresholds.
        thresholds: usize,
        /// The finger's sweeps.
        sweeps: usize,
    },
    /// A setting is out of its range.
    #[error("setting `{name}` = {value:?}: {bound}")]
    Setting {
        /// The setting's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The range it must lie in.
        bound: &'static str,
    },
}

fn branch_range(b: Branch) -> &'static str {
    match b {
        Branch::Positive => "pressure > 0 kPa",
        Branch::Negative => "pressure < 0 kPa",
    }
}

/// The through-origin test: the best unconstrained line `y = c + b v` and its intercept's
/// t-statistic against the threshold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OriginTest {
    /// Intercept `c` of the best line, N.
    pub intercept: f64,
    /// Its standard error, N.
    pub intercept_std_error: f64,
    /// `c / se(c)` (0 when `c` is round-off; infinite when `se(c) = 0` and `c` is not).
    pub t: f64,
    /// The two-sided `1 − alpha` quantile of Student t with `n − 2` degrees of freedom
    /// (infinite when the test is off).
    pub threshold: f64,
    /// The significance level.
    pub alpha: f64,
    /// Slope `b` of the best line, N/kPa.
    pub slope: f64,
    /// Residual RMS of the best line, N.
    pub line_residual_rms: f64,
    /// Residual RMS of the fit through the origin, N.
    pub origin_residual_rms: f64,
    /// Whether the data are rejected (`|t| > threshold` and `|c|` above round-off).
    pub rejected: bool,
}

impl core::fmt::Display for OriginTest {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the best line force = c + b·pressure has intercept c = {:.4e} N (standard error \
             {:.3e} N, |t| = {:.4e} > {:.4}, the two-sided {:e} level of Student t) and slope \
             b = {:.4e} N/kPa; residual RMS {:.4e} N through the origin against {:.4e} N for \
             the best line",
            self.intercept,
            self.intercept_std_error,
            self.t.abs(),
            self.threshold,
            self.alpha,
            self.slope,
            self.origin_residual_rms,
            self.line_residual_rms
        )
    }
}

/// An F-test of a larger model against a smaller one (or of a model against the replicate
/// scatter): `F = (SS₁ / dof₁) / (SS₂ / dof₂)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FTest {
    /// The statistic; `None` when the denominator is round-off (then `p_value` is 1 if the
    /// numerator is round-off too, 0 otherwise).
    pub f: Option<f64>,
    /// Degrees of freedom of numerator and denominator.
    pub dof: [usize; 2],
    /// `P(F' ≥ F)` for `F'` with the F distribution on `dof`.
    pub p_value: f64,
    /// `√(SS₁ / dof₁)`, N.
    pub numerator_std: f64,
    /// `√(SS₂ / dof₂)`, N.
    pub denominator_std: f64,
    /// The significance level.
    pub alpha: f64,
    /// `p_value < alpha`.
    pub rejected: bool,
}

fn f_test(
    num_ss: f64,
    num_dof: usize,
    den_ss: f64,
    den_dof: usize,
    scale: f64,
    alpha: f64,
) -> FTest {
    let num = num_ss.max(0.0) / num_dof as f64;
    let den = den_ss.max(0.0) / den_dof as f64;
    let tol = (ROUND_OFF * scale).powi(2);
    let (f, p_value) = if den <= tol {
        (None, if num <= tol { 1.0 } else { 0.0 })
    } else {
        let f = num / den;
        let p = FisherSnedecor::new(num_dof as f64, den_dof as f64)
            .map(|d| d.sf(f))
            .unwrap_or(f64::NAN);
        (
            Some(f),
            if p.is_finite() {
                p.clamp(0.0, 1.0)
            } else {
                0.0
            },
        )
    };
    FTest {
        f,
        dof: [num_dof, den_dof],
        p_value,
        numerator_std: num.sqrt(),
        denominator_std: den.sqrt(),
        alpha,
        rejected: p_value < alpha,
    }
}

/// Whether a model's residuals are within the noise (the lack-of-fit test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NoiseTest {
    /// The test was made: numerator the lack of fit of the group means, denominator the
    /// replicate scatter within the groups.
    Tested {
        /// The F-test.
        test: FTest,
        /// Number of groups (pressure and direction).
        groups: usize,
        /// The model's residual standard deviation over the replicate scatter; `None` when
        /// the replicate scatter is round-off.
        ratio: Option<f64>,
        /// Whether the residuals are within the noise (the test does not reject).
        within_noise: bool,
    },
    /// The test cannot be made: no replicated pressure, or too few groups.
    Untested {
        /// Why.
        reason: &'static str,
    },
}

impl NoiseTest {
    /// `Some(true)` within the noise, `Some(false)` not, `None` not tested.
    pub fn within_noise(&self) -> Option<bool> {
        match self {
            NoiseTest::Tested { within_noise, .. } => Some(*within_noise),
            NoiseTest::Untested { .. } => None,
        }
    }
}

/// The spread of the per-sweep fits of one branch.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSpread {
    /// The sweeps with readings on the branch.
    pub sweeps: usize,
    /// The per-sweep gains `a_k`, in the order of the sweeps' labels, N/kPa.
    pub gains: Vec<f64>,
    /// Mean of `a_k`, N/kPa.
    pub mean: f64,
    /// Sample standard deviation of `a_k` (`None` for one sweep), N/kPa.
    pub std: Option<f64>,
    /// Smallest `a_k`, N/kPa.
    pub min: f64,
    /// Largest `a_k`, N/kPa.
    pub max: f64,
    /// `mean ± t_{1−α/2, K−1} std / √K` (`None` for one sweep), N/kPa.
    pub interval: Option<[f64; 2]>,
    /// The common-slope test (`None` for one sweep, or no residual degree of freedom).
    pub drift: Option<FTest>,
}

/// The bound `Δ` on a gain's deviation that the per-sweep fits support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeltaEstimate {
    /// `max_k |a_k − a|`, N/kPa.
    pub max: f64,
    /// The `quantile`-quantile of `|a_k − a|`, N/kPa.
    pub quantile: f64,
    /// Which quantile, in [0, 1].
    pub level: f64,
}

/// Which `Δ` to write into a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeltaChoice {
    /// [`DeltaEstimate::max`].
    #[default]
    Max,
    /// [`DeltaEstimate::quantile`].
    Quantile,
}

impl DeltaEstimate {
    /// The chosen bound, N/kPa.
    pub fn get(&self, c: DeltaChoice) -> f64 {
        match c {
            DeltaChoice::Max => self.max,
            DeltaChoice::Quantile => self.quantile,
        }
    }
}

/// The hysteresis of one branch: `y = a v + (w / 2) s`, `s = −1` rising, `+1` falling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hysteresis {
    /// Rising readings.
    pub rising: usize,
    /// Falling readings.
    pub falling: usize,
    /// The loop's width `w`: falling minus rising force, N.
    pub width: f64,
    /// Its standard error, N.
    pub std_error: f64,
    /// Its confidence interval (Student t, `n − 2` degrees of freedom), N.
    pub interval: [f64; 2],
    /// Whether the interval excludes 0 (and `w` is above round-off).
    pub significant: bool,
    /// The gain `a` of this model, N/kPa.
    pub gain: f64,
    /// Pressures with both rising and falling readings.
    pub common_pressures: usize,
    /// The largest `|ȳ_falling(v) − ȳ_rising(v)|` over those pressures, N (`None` if there
    /// is none).
    pub max_gap: Option<f64>,
    /// The pressure of that gap, kPa.
    pub max_gap_at: Option<f64>,
    /// The lack-of-fit test of this model (two parameters).
    pub noise: NoiseTest,
}

/// The fit of one branch of one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchFit {
    /// Which branch.
    pub branch: Branch,
    /// Readings on the branch (zero pressure excluded).
    pub readings: usize,
    /// Distinct pressures among them.
    pub pressures: usize,
    /// Smallest and largest pressure, kPa.
    pub pressure_range: [f64; 2],
    /// The pooled gain `a`, N/kPa.
    pub gain: f64,
    /// Its standard error `s / √(Σ v²)`, N/kPa.
    pub std_error: f64,
    /// Residual degrees of freedom `n − 1`.
    pub dof: usize,
    /// The Student t quantile of the interval.
    pub t_quantile: f64,
    /// The confidence interval `a ± t · se`, N/kPa.
    pub interval: [f64; 2],
    /// `√(Σ r² / n)`, N.
    pub residual_rms: f64,
    /// `s = √(Σ r² / (n − 1))`, N.
    pub residual_std: f64,
    /// The through-origin test (passed: a rejected branch is an error, except on a finger
    /// whose lack-of-fit test chooses a hysteresis loop, [`FingerFit::pi`]: its branches are
    /// offset from the origin by the loop, and the rejected test is kept as evidence).
    pub origin: OriginTest,
    /// The per-sweep fits.
    pub sweeps: SweepSpread,
    /// The bound `Δ` from the per-sweep fits.
    pub delta: DeltaEstimate,
    /// Whether the residuals are within the noise.
    pub noise: NoiseTest,
    /// The hysteresis, when the branch has rising and falling readings.
    pub hysteresis: Option<Hysteresis>,
}

/// The readings at zero pressure of one finger (not in either branch's fit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZeroPressure {
    /// How many.
    pub readings: usize,
    /// Mean force, N (`None` without readings).
    pub mean: Option<f64>,
    /// Sample standard deviation of the force, N (`None` with fewer than two).
    pub std: Option<f64>,
}

/// The identification of one finger.
#[derive(Debug, Clone, PartialEq)]
pub struct FingerFit {
    /// The finger's label in the data.
    pub label: u64,
    /// All its readings.
    pub readings: usize,
    /// Its sweeps (distinct labels).
    pub sweeps: usize,
    /// Readings at zero pressure.
    pub zero: ZeroPressure,
    /// The positive branch (`v > 0`).
    pub positive: BranchFit,
    /// The negative branch (`v < 0`).
    pub negative: BranchFit,
    /// The Prandtl–Ishlinskii fit and the three hysteresis models' comparison, when the
    /// finger has rising and falling readings ([`pi`]).
    pub pi: Option<PiFit>,
}

impl FingerFit {
    /// The identified gains.
    pub fn gains(&self) -> FingerGains {
        FingerGains {
            positive: self.positive.gain,
            negative: self.negative.gain,
        }
    }
    /// The branch's fit.
    pub fn on(&self, b: Branch) -> &BranchFit {
        match b {
            Branch::Positive => &self.positive,
            Branch::Negative => &self.negative,
        }
    }
}

/// The identification of every finger, ordered by label.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The settings used.
    pub settings: Settings,
    /// Readings in all.
    pub readings: usize,
    /// One per finger label, in increasing order of label.
    pub fingers: Vec<FingerFit>,
}

impl Settings {
    /// Checks every setting's range.
    pub fn validate(&self) -> Result<(), IdentifyError> {
        let bad = |name, value, bound| Err(IdentifyError::Setting { name, value, bound });
        if !(self.confidence > 0.0 && self.confidence < 1.0) {
            return bad("confidence", self.confidence, "must lie in (0, 1)");
        }
        if !(0.0..=1.0).contains(&self.delta_quantile) {
            return bad("delta_quantile", self.delta_quantile, "must lie in [0, 1]");
        }
        if !(0.0..1.0).contains(&self.origin_alpha) {
            return bad(
                "origin_alpha",
                self.origin_alpha,
                "must lie in [0, 1) (0 switches the test off)",
            );
        }
        if !(self.noise_alpha > 0.0 && self.noise_alpha < 1.0) {
            return bad("noise_alpha", self.noise_alpha, "must lie in (0, 1)");
        }
        self.pi.validate()
    }
}

/// The two-sided Student t quantile `t_{1 − alpha/2, dof}`.
pub fn t_quantile(alpha: f64, dof: usize) -> f64 {
    let Ok(t) = StudentsT::new(0.0, 1.0, dof as f64) else {
        return f64::INFINITY;
    };
    let tail = 0.5 * alpha;
    let mut q = t.inverse_cdf(1.0 - tail);
    // The inverse loses digits at large `dof`: two Newton steps on the upper tail restore
    // them (checked against mpmath to 1e-11 for 1 to 10⁵ degrees of freedom).
    for _ in 0..2 {
        let density = t.pdf(q);
        let next = q + (t.sf(q) - tail) / density;
        if density > 0.0 && next.is_finite() {
            q = next;
        }
    }
    q
}

/// The linearly interpolated `q`-quantile of `values` (any order): with the values sorted
/// as `v_0 ≤ … ≤ v_{n−1}` and `h = q (n − 1)`, it is `v_⌊h⌋ + (h − ⌊h⌋)(v_⌊h⌋+1 − v_⌊h⌋)`,
/// R's type 7; 0 for no values. For the nearest-rank definition see
/// [`crate::analysis::sweep::quantile_nearest_rank`].
pub fn quantile_linear(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        1 => v[0],
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let lo = h.floor() as usize;
            let hi = (lo + 1).min(n - 1);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        }
    }
}

/// A branch's readings, as pressure, force, direction and sweep.
struct Points {
    /// Index of each reading in the data.
    index: Vec<usize>,
    v: Vec<f64>,
    y: Vec<f64>,
    dir: Vec<Direction>,
    sweep: Vec<u64>,
}

impl Points {
    fn len(&self) -> usize {
        self.v.len()
    }
    fn scale(&self) -> f64 {
        self.y.iter().fold(0.0f64, |m, y| m.max(y.abs()))
    }
}

/// The least-squares slope through the origin.
fn origin_slope(v: &[f64], y: &[f64]) -> f64 {
    let svv: f64 = v.iter().map(|v| v * v).sum();
    let svy: f64 = v.iter().zip(y).map(|(v, y)| v * y).sum();
    svy / svv
}

/// The lack-of-fit test of a prediction against the replicate scatter; groups are equal
/// pressure and direction.
fn noise_test(
    p: &Points,
    predict: impl Fn(f64, Direction) -> f64,
    params: usize,
    alpha: f64,
) -> NoiseTest {
    let mut groups: BTreeMap<(u64, Direction), (usize, f64)> = BTreeMap::new();
    for k in 0..p.len() {
        let g = groups
            .entry((p.v[k].to_bits(), p.dir[k]))
            .or_insert((0, 0.0));
        g.0 += 1;
        g.1 += p.y[k];
    }
    let n = p.len();
    let count = groups.len();
    if count == n {
        return NoiseTest::Untested {
            reason: "no pressure was measured twice in the same direction",
        };
    }
    if count <= params {
        return NoiseTest::Untested {
            reason: "too few distinct pressures for a lack-of-fit test",
        };
    }
    let mut pure = 0.0;
    for k in 0..n {
        let (c, s) = groups[&(p.v[k].to_bits(), p.dir[k])];
        pure += (p.y[k] - s / c as f64).powi(2);
    }
    let mut lack = 0.0;
    for (&(vb, d), &(c, s)) in &groups {
        let mean = s / c as f64;
        lack += c as f64 * (mean - predict(f64::from_bits(vb), d)).powi(2);
    }
    let test = f_test(lack, count - params, pure, n - count, p.scale(), alpha);
    let residual: f64 = (0..n)
        .map(|k| (p.y[k] - predict(p.v[k], p.dir[k])).powi(2))
        .sum::<f64>();
    let residual_std = (residual / (n - params) as f64).sqrt();
    let ratio =
        (test.denominator_std > ROUND_OFF * p.scale()).then(|| residual_std / test.denominator_std);
    NoiseTest::Tested {
        test,
        groups: count,
        ratio,
        within_noise: !test.rejected,
    }
}

fn fit_branch(
    finger: u64,
    branch: Branch,
    p: &Points,
    s: &Settings,
) -> Result<BranchFit, IdentifyError> {
    let n = p.len();
    let mut distinct: Vec<f64> = p.v.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    if n < MIN_BRANCH_READINGS || distinct.len() < MIN_BRANCH_PRESSURES {
        return Err(IdentifyError::TooFewReadings {
            finger,
            branch,
            readings: n,
            pressures: distinct.len(),
        });
    }
    let alpha = 1.0 - s.confidence;
    let scale = p.scale();
    let nf = n as f64;

    // Through the origin.
    let svv: f64 = p.v.iter().map(|v| v * v).sum();
    let a = origin_slope(&p.v, &p.y);
    let ssr: f64 = p.v.iter().zip(&p.y).map(|(v, y)| (y - a * v).powi(2)).sum();
    let dof = n - 1;
    let residual_std = (ssr / dof as f64).sqrt();
    let std_error = residual_std / svv.sqrt();
    let tq = t_quantile(alpha, dof);

    // The best unconstrained line.
    let vm = p.v.iter().sum::<f64>() / nf;
    let ym = p.y.iter().sum::<f64>() / nf;
    let sxx: f64 = p.v.iter().map(|v| (v - vm).powi(2)).sum();
    let sxy: f64 = p.v.iter().zip(&p.y).map(|(v, y)| (v - vm) * (y - ym)).sum();
    let b = sxy / sxx;
    let c = ym - b * vm;
    let ssr_line: f64 =
        p.v.iter()
            .zip(&p.y)
            .map(|(v, y)| (y - c - b * v).powi(2))
            .sum();
    let se_c = (ssr_line / (n - 2) as f64).sqrt() * (1.0 / nf + vm * vm / sxx).sqrt();
    let guard = ROUND_OFF * scale;
    let t = if c.abs() <= guard {
        0.0
    } else if se_c > 0.0 {
        c / se_c
    } else {
        f64::INFINITY.copysign(c)
    };
    let threshold = if s.origin_alpha > 0.0 {
        t_quantile(s.origin_alpha, n - 2)
    } else {
        f64::INFINITY
    };
    let origin = OriginTest {
        intercept: c,
        intercept_std_error: se_c,
        t,
        threshold,
        alpha: s.origin_alpha,
        slope: b,
        line_residual_rms: (ssr_line / nf).sqrt(),
        origin_residual_rms: (ssr / nf).sqrt(),
        rejected: t.abs() > threshold,
    };
    if origin.rejected {
        return Err(IdentifyError::NotThroughOrigin {
            finger,
            branch,
            evidence: origin,
        });
    }

    // Per sweep.
    let mut by_sweep: BTreeMap<u64, (f64, f64)> = BTreeMap::new();
    for k in 0..n {
        let e = by_sweep.entry(p.sweep[k]).or_insert((0.0, 0.0));
        e.0 += p.v[k] * p.v[k];
        e.1 += p.v[k] * p.y[k];
    }
    let slopes: BTreeMap<u64, f64> = by_sweep
        .iter()
        .map(|(&k, &(vv, vy))| (k, vy / vv))
        .collect();
    let gains: Vec<f64> = slopes.values().copied().collect();
    let kf = gains.len() as f64;
    let mean = gains.iter().sum::<f64>() / kf;
    let std = (gains.len() > 1)
        .then(|| (gains.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / (kf - 1.0)).sqrt());
    let interval = std.map(|sd| {
        let h = t_quantile(alpha, gains.len() - 1) * sd / kf.sqrt();
        [mean - h, mean + h]
    });
    let drift = (gains.len() > 1 && n > gains.len()).then(|| {
        let between: f64 = by_sweep
            .iter()
            .map(|(k, &(vv, _))| vv * (slopes[k] - a).powi(2))
            .sum();
        let within: f64 = (0..n)
            .map(|k| (p.y[k] - slopes[&p.sweep[k]] * p.v[k]).powi(2))
            .sum();
        f_test(
            between,
            gains.len() - 1,
            within,
            n - gains.len(),
            scale,
            s.noise_alpha,
        )
    });
    let deviations: Vec<f64> = gains.iter().map(|g| (g - a).abs()).collect();
    let delta = DeltaEstimate {
        max: deviations.iter().fold(0.0f64, |m, d| m.max(*d)),
        quantile: quantile_linear(&deviations, s.delta_quantile),
        level: s.delta_quantile,
    };
    let sweeps = SweepSpread {
        sweeps: gains.len(),
        mean,
        std,
        min: gains.iter().copied().fold(f64::INFINITY, f64::min),
        max: gains.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        interval,
        drift,
        gains,
    };

    let interval = [a - tq * std_error, a + tq * std_error];
    for (what, v) in [
        ("gain", a),
        ("gain's standard error", std_error),
        ("gain interval", interval[0]),
        ("gain interval", interval[1]),
        ("residual", ssr),
        ("intercept", c),
        ("intercept's standard error", se_c),
        ("between-sweep mean", mean),
    ] {
        if !v.is_finite() {
            let k = (0..n)
                .max_by(|&i, &j| p.y[i].abs().total_cmp(&p.y[j].abs()))
                .unwrap_or(0);
            return Err(IdentifyError::NonFiniteFit {
                finger,
                branch,
                what,
                index: p.index.get(k).copied().unwrap_or(0),
                value: p.y.get(k).copied().unwrap_or(f64::NAN),
            });
        }
    }
    let noise = noise_test(p, |v, _| a * v, 1, s.noise_alpha);
    let hysteresis = fit_hysteresis(p, s);
    Ok(BranchFit {
        branch,
        readings: n,
        pressures: distinct.len(),
        pressure_range: [distinct[0], distinct[distinct.len() - 1]],
        gain: a,
        std_error,
        dof,
        t_quantile: tq,
        interval,
        residual_rms: (ssr / nf).sqrt(),
        residual_std,
        origin,
        sweeps,
        delta,
        noise,
        hysteresis,
    })
}

fn fit_hysteresis(p: &Points, s: &Settings) -> Option<Hysteresis> {
    let n = p.len();
    let rising = p.dir.iter().filter(|d| **d == Direction::Rising).count();
    let falling = n - rising;
    if rising == 0 || falling == 0 || n < 3 {
        return None;
    }
    // Normal equations of y = a v + w (s / 2).
    let (mut svv, mut svs, mut sss, mut svy, mut ssy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for k in 0..n {
        let (v, h, y) = (p.v[k], 0.5 * p.dir[k].sign(), p.y[k]);
        svv += v * v;
        svs += v * h;
        sss += h * h;
        svy += v * y;
        ssy += h * y;
    }
    let det = svv * sss - svs * svs;
    if det <= 1e-12 * svv * sss {
        return None;
    }
    let a = (svy * sss - ssy * svs) / det;
    let w = (ssy * svv - svy * svs) / det;
    let predict = |v: f64, d: Direction| a * v + 0.5 * w * d.sign();
    let ssr: f64 = (0..n)
        .map(|k| (p.y[k] - predict(p.v[k], p.dir[k])).powi(2))
        .sum();
    let sd = (ssr / (n - 2) as f64).sqrt();
    let std_error = sd * (svv / det).sqrt();
    let tq = t_quantile(1.0 - s.confidence, n - 2);
    let interval = [w - tq * std_error, w + tq * std_error];
    let guard = ROUND_OFF * p.scale();
    // Gaps between mean falling and mean rising force at a pressure.
    let mut means: BTreeMap<u64, [(usize, f64); 2]> = BTreeMap::new();
    for k in 0..n {
        let e = means.entry(p.v[k].to_bits()).or_insert([(0, 0.0); 2]);
        let i = usize::from(p.dir[k] == Direction::Falling);
        e[i].0 += 1;
        e[i].1 += p.y[k];
    }
    let mut common = 0;
    let mut max_gap: Option<(f64, f64)> = None;
    let mut levels: Vec<(f64, [(usize, f64); 2])> = means
        .into_iter()
        .map(|(b, m)| (f64::from_bits(b), m))
        .collect();
    levels.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (v, [(nr, sr), (nf, sf)]) in levels {
        if nr > 0 && nf > 0 {
            common += 1;
            let gap = sf / nf as f64 - sr / nr as f64;
            if max_gap.is_none_or(|(g, _)| gap.abs() > g) {
                max_gap = Some((gap.abs(), v));
            }
        }
    }
    Some(Hysteresis {
        rising,
        falling,
        width: w,
        std_error,
        interval,
        significant: w.abs() > guard && (interval[0] > 0.0 || interval[1] < 0.0),
        gain: a,
        common_pressures: common,
        max_gap: max_gap.map(|g| g.0),
        max_gap_at: max_gap.map(|g| g.1),
        noise: noise_test(p, predict, 2, s.noise_alpha),
    })
}

/// Fits every finger of `readings` (see the module doc for every figure and test).
///
/// # Errors
///
/// No readings, a non-finite value, a branch with too few readings or pressures, a branch
/// that a line through the origin cannot fit, or a setting out of range.
pub fn identify(
    readings: &[Reading],
    settings: &Settings,
) -> Result<Identification, IdentifyError> {
    settings.validate()?;
    if readings.is_empty() {
        return Err(IdentifyError::Empty);
    }
    for (index, r) in readings.iter().enumerate() {
        for (quantity, value) in [("pressure", r.pressure), ("force", r.force)] {
            if !value.is_finite() {
                return Err(IdentifyError::NonFinite {
                    index,
                    quantity,
                    value,
                });
            }
            if value.abs() > MAX_READING_MAGNITUDE {
                return Err(IdentifyError::TooLarge {
                    index,
                    quantity,
                    value,
                });
            }
        }
    }
    let mut by_finger: BTreeMap<u64, Vec<(usize, &Reading)>> = BTreeMap::new();
    for (i, r) in readings.iter().enumerate() {
        by_finger.entry(r.finger).or_default().push((i, r));
    }
    if by_finger.len() > crate::scenario::MAX_FINGERS {
        return Err(IdentifyError::TooManyFingers {
            count: by_finger.len(),
            max: crate::scenario::MAX_FINGERS,
        });
    }
    let mut fingers = Vec::with_capacity(by_finger.len());
    for (&label, rs) in &by_finger {
        let points = |keep: fn(f64) -> bool| {
            let sel: Vec<&(usize, &Reading)> = rs.iter().filter(|r| keep(r.1.pressure)).collect();
            let index = sel.iter().map(|r| r.0).collect();
            let sel: Vec<&Reading> = sel.iter().map(|r| r.1).collect();
            Points {
                index,
                v: sel.iter().map(|r| r.pressure).collect(),
                y: sel.iter().map(|r| r.force).collect(),
                dir: sel.iter().map(|r| r.direction).collect(),
                sweep: sel.iter().map(|r| r.sweep).collect(),
            }
        };
        let all: Vec<&Reading> = rs.iter().map(|r| r.1).collect();
        let pi = pi::fit_pi(
            label,
            &all,
            settings.confidence,
            settings.noise_alpha,
            &settings.pi,
        )?;
        // A hysteretic finger's branches are not lines through the origin (a play's output
        // is offset from its input): when the lack-of-fit test chooses a loop, a rejected
        // through-origin test is kept as evidence, not an error.
        let hysteretic = pi
            .as_ref()
            .is_some_and(|p| p.lack_of_fit.chosen != HysteresisModel::None);
        let branch = |b: Branch, keep: fn(f64) -> bool| {
            let p = points(keep);
            match fit_branch(label, b, &p, settings) {
                Err(IdentifyError::NotThroughOrigin { evidence, .. }) if hysteretic => {
                    let off = Settings {
                        origin_alpha: 0.0,
                        ..*settings
                    };
                    fit_branch(label, b, &p, &off).map(|mut f| {
                        f.origin = evidence;
                        f
                    })
                }
                other => other,
            }
        };
        let positive = branch(Branch::Positive, |v| v > 0.0)?;
        let negative = branch(Branch::Negative, |v| v < 0.0)?;
        let zero: Vec<f64> = rs
            .iter()
            .filter(|r| r.1.pressure == 0.0)
            .map(|r| r.1.force)
            .collect();
        let zn = zero.len() as f64;
        let zmean = (!zero.is_empty()).then(|| zero.iter().sum::<f64>() / zn);
        let zstd = zmean
            .filter(|_| zero.len() > 1)
            .map(|m| (zero.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (zn - 1.0)).sqrt());
        let mut sweeps: Vec<u64> = rs.iter().map(|r| r.1.sweep).collect();
        sweeps.sort_unstable();
        sweeps.dedup();
        fingers.push(FingerFit {
            label,
            readings: rs.len(),
            sweeps: sweeps.len(),
            zero: ZeroPressure {
                readings: zero.len(),
                mean: zmean,
                std: zstd,
            },
            positive,
            negative,
            pi,
        });
    }
    Ok(Identification {
        settings: *settings,
        readings: readings.len(),
        fingers,
    })
}

// ---------------------------------------------------------------------------------------
// Writing the result into a scenario.

/// Why an identification cannot be written into a scenario.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ApplyError {
    /// The data and the scenario have different numbers of fingers.
    #[error(
        "the data have {data} fingers and the scenario has {scenario}; they must match (the \
         k-th smallest finger label in the data becomes hand.fingers[k])"
    )]
    FingerCount {
        /// Fingers in the data.
        data: usize,
        /// Fingers in the scenario.
        scenario: usize,
    },
    /// An identified gain has the wrong sign for its branch.
    #[error(
        "finger {label} (hand.fingers[{index}]): the identified {} gain {gain:e} N/kPa has \
         the wrong sign for eq. (5) ({})",
        branch.name(),
        match branch { Branch::Positive => "a_1 > 0", Branch::Negative => "a_2 < 0" }
    )]
    WrongSign {
        /// The finger's label in the data.
        label: u64,
        /// Its index in the scenario.
        index: usize,
        /// The branch.
        branch: Branch,
        /// The identified gain, N/kPa.
        gain: f64,
    },
    /// The interval `[−Δ, Δ]` lets the true gain change sign.
    #[error(
        "finger {label} (hand.fingers[{index}]): the {} gain {gain:e} N/kPa with the bound \
         Δ = {delta:e} N/kPa would let the true gain a + Δ change sign; the data do not bound \
         the gain away from zero",
        branch.name()
    )]
    BoundCrossesZero {
        /// The finger's label in the data.
        label: u64,
        /// Its index in the scenario.
        index: usize,
        /// The branch.
        branch: Branch,
        /// The identified gain, N/kPa.
        gain: f64,
        /// The bound, N/kPa.
        delta: f64,
    },
    /// The scenario with the identified gains does not resolve.
    #[error("the scenario with the identified gains is invalid: {0}")]
    Invalid(#[from] ScenarioError),
}

/// What the written scenario's true-plant deviations `hand.fingers[i].delta` become.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrueDeviation {
    /// `+Δ` on each branch: the true gains `a + Δ` at the edge of the identified set, in the
    /// direction the reference scenario takes (the paper's `a + 0.02`). Always valid, since
    /// `Δ < |a|` is checked.
    #[default]
    AtBound,
    /// As in the base scenario (an error if `a + Δ` then changes sign).
    Keep,
    /// `0`: the true plant is the identified model.
    Zero,
}

/// `base` with the identified model gains in `hand.fingers[i].gains` (for a finger whose
/// lack-of-fit test chooses PI, the PI fit's gains, and its `[hand.fingers.hysteresis]`:
/// the thresholds, the weights, `initial` the virgin state 0 and `width_scale = 1`; other
/// fingers keep the base's section), the true-plant
/// deviations set by `truth`, and, for each gain with `Δ > 0`, the interval `[−Δ, Δ]` for
/// `hand.fingers[i].delta[b]` in `[uncertainty]` (an entry of the same name is replaced in
/// place, others are kept, new ones appended; a gain whose `Δ` is round-off, at most
/// [`ROUND_OFF`] `|a|`, keeps no entry). The
/// result is checked by [`Scenario::resolve`].
///
/// # Errors
///
/// A finger count that differs, a gain of the wrong sign, a bound that lets a true gain
/// change sign, or a scenario that does not resolve (e.g. a kept true-plant deviation that
/// changes the sign of `a + Δ`).
pub fn apply_to_scenario(
    base: &ScenarioSpec,
    id: &Identification,
    choice: DeltaChoice,
    truth: TrueDeviation,
) -> Result<ScenarioSpec, ApplyError> {
    if base.hand.fingers.len() != id.fingers.len() {
        return Err(ApplyError::FingerCount {
            data: id.fingers.len(),
            scenario: base.hand.fingers.len(),
        });
    }
    let mut spec = base.clone();
    // Declare the set this hand has before editing it.
    spec.uncertainty = spec.uncertainty.for_fingers(spec.hand.fingers.len());
    for (index, (f, fit)) in spec.hand.fingers.iter_mut().zip(&id.fingers).enumerate() {
        // A finger whose lack-of-fit test chooses PI gets the PI fit's gains (the plays
        // carry part of the slope) and its `[hand.fingers.hysteresis]`.
        let pi_fit = fit
            .pi
            .as_ref()
            .filter(|p| p.lack_of_fit.chosen == HysteresisModel::PrandtlIshlinskii);
        if let Some(p) = pi_fit {
            f.hysteresis = Some(HysteresisSpec {
                thresholds: p.thresholds.clone(),
                weights: p.weights.clone(),
                initial: Some(vec![0.0; p.thresholds.len()]),
                width_scale: 1.0,
            });
        }
        for (b, branch) in [Branch::Positive, Branch::Negative].into_iter().enumerate() {
            let bf = fit.on(branch);
            let gain = match pi_fit {
                Some(p) => p.gains.on(branch),
                None => bf.gain,
            };
            let sign_ok = match branch {
                Branch::Positive => gain > 0.0,
                Branch::Negative => gain < 0.0,
            };
            if !sign_ok {
                return Err(ApplyError::WrongSign {
                    label: fit.label,
                    index,
                    branch,
                    gain,
                });
            }
            let delta = bf.delta.get(choice);
            if delta >= gain.abs() {
                return Err(ApplyError::BoundCrossesZero {
                    label: fit.label,
                    index,
                    branch,
                    gain,
                    delta,
                });
            }
            f.gains[b] = gain;
            match truth {
                TrueDeviation::AtBound => f.delta[b] = delta,
                TrueDeviation::Keep => {}
                TrueDeviation::Zero => f.delta[b] = 0.0,
            }
            let id = ParamId::FingerDelta {
                finger: index,
                branch: b,
            };
            let at = spec
                .uncertainty
                .parameters
                .iter()
                .position(|p| ParamId::parse(&p.name) == Some(id));
            // A bound at round-off (data without noise or drift) declares no interval.
            let entry = (delta > ROUND_OFF * gain.abs())
                .then(|| UncertainParameter::interval(id.name(), -delta, delta));
            match (at, entry) {
                (Some(k), Some(e)) => spec.uncertainty.parameters[k] = e,
                (Some(k), None) => {
                    spec.uncertainty.parameters.remove(k);
                }
                (None, Some(e)) => spec.uncertainty.parameters.push(e),
                (None, None) => {}
            }
        }
    }
    Scenario::resolve(spec.clone())?;
    Ok(spec)
}

// ---------------------------------------------------------------------------------------
// Synthetic data.

/// The pressure sequence of one rising pass: `from`, `from + step`, … `to`, kPa.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Protocol {
    /// First pressure, kPa.
    pub from: f64,
    /// Last pressure, kPa; `to − from` a whole multiple of `step`.
    pub to: f64,
    /// Step, kPa, > 0.
    pub step: f64,
}

impl Protocol {
    /// The paper's: −16 kPa to 40 kPa by 1 kPa (57 pressures).
    pub const PAPER: Protocol = Protocol {
        from: -16.0,
        to: 40.0,
        step: 1.0,
    };

    /// The pressures of a rising pass, kPa (`from + k · step`).
    ///
    /// # Errors
    ///
    /// A non-finite value, `step ≤ 0`, `to ≤ from`, `to − from` not a whole multiple of
    /// `step`, or more than [`MAX_READINGS`] pressures.
    pub fn pressures(&self) -> Result<Vec<f64>, SynthError> {
        let bad = |field: &'static str, value: f64, bound: String| SynthError {
            field,
            value: format!("{value}"),
            bound,
        };
        for (field, v) in [("from", self.from), ("to", self.to), ("step", self.step)] {
            if !v.is_finite() {
                return Err(bad(field, v, "must be finite".into()));
            }
        }
        if self.step <= 0.0 {
            return Err(bad("step", self.step, "must be > 0 kPa".into()));
        }
        if self.to <= self.from {
            return Err(bad(
                "to",
                self.to,
                format!("must be > from = {} kPa", self.from),
            ));
        }
        let steps = ((self.to - self.from) / self.step).round();
        if (self.from + steps * self.step - self.to).abs() > 1e-9 * self.step {
            return Err(bad(
                "to",
                self.to,
                format!(
                    "to − from must be a whole multiple of step = {} kPa",
                    self.step
                ),
            ));
        }
        if steps + 1.0 > MAX_READINGS as f64 {
            return Err(bad(
                "step",
                self.step,
                format!("more than {MAX_READINGS} pressures"),
            ));
        }
        Ok((0..=steps as usize)
            .map(|k| self.from + k as f64 * self.step)
            .collect())
    }
}

/// Largest number of synthetic readings.
pub const MAX_READINGS: usize = 20_000_000;

/// A synthetic data set: protocol, sweeps and noise model (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthSpec {
    /// The pressures of a rising pass.
    pub protocol: Protocol,
    /// Sweeps per finger, ≥ 1.
    pub sweeps: usize,
    /// Standard deviation `σ` of the Gaussian force noise, N, ≥ 0.
    pub noise: f64,
    /// Standard deviation of the per-sweep relative gain drift `ε`, dimensionless, ≥ 0.
    pub drift: f64,
    /// The hysteresis width `H`, N: with it, each sweep has a rising and a falling pass,
    /// offset by `−H/2` and `+H/2`; without it, a rising pass only.
    pub hysteresis: Option<f64>,
    /// The seed of the ChaCha20 generator.
    pub seed: u64,
}

impl Default for SynthSpec {
    fn default() -> Self {
        SynthSpec {
            protocol: Protocol::PAPER,
            sweeps: 50,
            noise: 0.005,
            drift: 0.0,
            hysteresis: None,
            seed: 1,
        }
    }
}

/// A synthetic data set's parameter out of its range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("`{field}` = {value}: {bound}")]
pub struct SynthError {
    /// The parameter: `sweeps`, `noise`, `drift`, `hysteresis`, `from`, `to`, `step`,
    /// `gains`.
    pub field: &'static str,
    /// Its value.
    pub value: String,
    /// The range it must lie in.
    pub bound: String,
}

/// Synthetic readings from the true gains `truth` (finger labels 1, 2, …; sweep labels 1,
/// 2, …), in the order taken: finger, sweep, rising pass, then the falling pass.
///
/// # Errors
///
/// A parameter out of range, a non-finite gain, or more than [`MAX_READINGS`] readings.
pub fn synthesize(truth: &[FingerGains], spec: &SynthSpec) -> Result<Vec<Reading>, SynthError> {
    synthesize_pi(truth, &[], spec)
}

/// As [`synthesize`], with finger `i`'s force also `ς Σ_j w_j F_{r_j}[v]` from
/// `hysteresis[i]` (a missing or `None` entry: no plays; the section's `initial` is the
/// run's, not the protocol's, and is not used). With any plays, each sweep has a rising and
/// a falling pass, and the plays start every sweep at the top of their bands, `z_j = from
/// + r_j` (as after the previous sweep's falling pass; [`pi`]'s convention). The plays draw
/// no random numbers: without them the data are [`synthesize`]'s, number for number.
///
/// # Errors
///
/// As [`synthesize`], and a hysteresis section whose thresholds or weights are not finite,
/// negative thresholds, or lists of different lengths (`hysteresis`).
pub fn synthesize_pi(
    truth: &[FingerGains],
    hysteresis: &[Option<&HysteresisSpec>],
    spec: &SynthSpec,
) -> Result<Vec<Reading>, SynthError> {
    let bad = |field: &'static str, value: String, bound: &str| SynthError {
        field,
        value,
        bound: bound.to_string(),
    };
    let rising = spec.protocol.pressures()?;
    if spec.sweeps == 0 {
        return Err(bad("sweeps", "0".into(), "must be ≥ 1"));
    }
    if !(spec.noise.is_finite() && spec.noise >= 0.0) {
        return Err(bad(
            "noise",
            spec.noise.to_string(),
            "must be finite and ≥ 0 N",
        ));
    }
    if !(spec.drift.is_finite() && spec.drift >= 0.0) {
        return Err(bad(
            "drift",
            spec.drift.to_string(),
            "must be finite and ≥ 0",
        ));
    }
    if let Some(h) = spec.hysteresis {
        if !h.is_finite() {
            return Err(bad("hysteresis", h.to_string(), "must be finite (N)"));
        }
    }
    if truth
        .iter()
        .any(|g| !(g.positive.is_finite() && g.negative.is_finite()))
    {
        return Err(bad("gains", format!("{truth:?}"), "must be finite"));
    }
    let mut plays: Vec<Vec<(crate::model::hysteresis::Play, f64)>> =
        Vec::with_capacity(truth.len());
    for i in 0..truth.len() {
        let mut row = Vec::new();
        if let Some(Some(h)) = hysteresis.get(i) {
            if h.weights.len() != h.thresholds.len() {
                return Err(bad(
                    "hysteresis",
                    format!("{} weights", h.weights.len()),
                    &format!(
                        "finger {}: one weight per threshold ({} thresholds)",
                        i + 1,
                        h.thresholds.len()
                    ),
                ));
            }
            if !(h.width_scale.is_finite() && h.width_scale >= 0.0) {
                return Err(bad(
                    "hysteresis",
                    h.width_scale.to_string(),
                    "the width scale must be finite and ≥ 0",
                ));
            }
            for (&r, &w) in h.thresholds.iter().zip(&h.weights) {
                if !w.is_finite() {
                    return Err(bad("hysteresis", w.to_string(), "a weight must be finite"));
                }
                let p = crate::model::hysteresis::Play::new(
                    r,
                    pi::sweep_start(rising[0], Direction::Rising, r),
                )
                .map_err(|_| {
                    bad(
                        "hysteresis",
                        r.to_string(),
                        "a threshold must be finite and ≥ 0 kPa",
                    )
                })?;
                row.push((p, h.width_scale * w));
            }
        }
        plays.push(row);
    }
    let any_plays = plays.iter().any(|p| !p.is_empty());
    let passes = if spec.hysteresis.is_some() || any_plays {
        2
    } else {
        1
    };
    let total = (truth.len() as f64) * (spec.sweeps as f64) * (passes * rising.len()) as f64;
    if total > MAX_READINGS as f64 {
        return Err(bad(
            "sweeps",
            spec.sweeps.to_string(),
            &format!("gives more readings than the limit of {MAX_READINGS}"),
        ));
    }
    let mut rng = ChaCha20Rng::seed_from_u64(spec.seed);
    let mut out = Vec::with_capacity(total as usize);
    let half = 0.5 * spec.hysteresis.unwrap_or(0.0);
    for (i, g) in truth.iter().enumerate() {
        let finger_plays = &mut plays[i];
        for sweep in 1..=spec.sweeps as u64 {
            let z: f64 = StandardNormal.sample(&mut rng);
            let scale = 1.0 + spec.drift * z;
            for (p, _) in finger_plays.iter_mut() {
                crate::operators::CausalOperator::reset(p);
            }
            let mut pass = |out: &mut Vec<Reading>, v: f64, direction: Direction, offset: f64| {
                let z: f64 = StandardNormal.sample(&mut rng);
                let gain = g.on(Branch::of(v)) * scale;
                let mut h = 0.0;
                for (p, w) in finger_plays.iter_mut() {
                    h += *w * crate::operators::CausalOperator::step(p, &v);
                }
                out.push(Reading {
                    finger: i as u64 + 1,
                    sweep,
                    direction,
                    pressure: v,
                    force: gain * v + h + offset + spec.noise * z,
                });
            };
            for &v in &rising {
                pass(&mut out, v, Direction::Rising, -half);
            }
            if passes == 2 {
                for &v in rising.iter().rev() {
                    pass(&mut out, v, Direction::Falling, half);
                }
            }
        }
    }
    // A force `identify` would refuse (or one that is not finite and would not print as a
    // number) is blamed on the settings that scale the forces.
    if let Some(r) = out
        .iter()
        .find(|r| !r.force.is_finite() || r.force.abs() > MAX_READING_MAGNITUDE)
    {
        return Err(SynthError {
            field: "drift",
            value: format!("{:e}", spec.drift),
            bound: format!(
                "with noise {:e} N and hysteresis {:e} N it gives a force of {:e} N (finger {}, \
                 sweep {}, {} kPa); forces must stay within ±{MAX_READING_MAGNITUDE:e} N",
                spec.noise,
                spec.hysteresis.unwrap_or(0.0),
                r.force,
                r.finger,
                r.sweep,
                r.pressure
            ),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn student_t_and_quantiles() {
        // Two-sided 95 % quantiles and an F tail, computed independently (mpmath).
        assert!((t_quantile(0.05, 10) - 2.228_138_851_986).abs() < 1e-9);
        assert!((t_quantile(0.05, 1) - 12.706_204_736_17).abs() < 1e-7);
        let big = t_quantile(0.05, 100_000);
        assert!((big - 1.959_987_707_5).abs() < 1e-9, "{big}");
        assert!((t_quantile(1e-6, 1999) - 4.906_930_032_013).abs() < 1e-9);
        assert_eq!(quantile_linear(&[3.0, 1.0, 2.0, 4.0, 5.0], 0.5), 3.0);
        assert!((quantile_linear(&[1.0, 2.0], 0.95) - 1.95).abs() < 1e-15);
        assert_eq!(quantile_linear(&[], 0.9), 0.0);
    }

    #[test]
    fn directions_follow_the_steps() {
        use Direction::{Falling as F, Rising as R};
        assert_eq!(
            infer_directions(&[1.0, 2.0, 3.0, 3.0, 2.0, 1.0]),
            [R, R, R, F, F, F]
        );
        assert_eq!(infer_directions(&[5.0, 5.0, 4.0]), [F, F, F]);
        assert_eq!(infer_directions(&[5.0, 5.0]), [R, R]);
        assert_eq!(infer_directions(&[]), Vec::<Direction>::new());
    }

    #[test]
    fn f_test_is_guarded_against_round_off() {
        let t = f_test(1e-40, 3, 1e-40, 10, 1.0, 0.01);
        assert_eq!((t.f, t.p_value, t.rejected), (None, 1.0, false));
        let t = f_test(1e-2, 3, 1e-40, 10, 1.0, 0.01);
        assert_eq!((t.f, t.p_value, t.rejected), (None, 0.0, true));
        let t = f_test(3.0, 3, 10.0, 10, 1.0, 0.01);
        assert_eq!(t.f, Some(1.0));
        assert!(
            (t.p_value - 0.432_337_203_021_7).abs() < 1e-10,
            "{}",
            t.p_value
        );
    }
}
