//! `identify.json`, the document `armhand identify` writes: the data, the settings, how
//! every figure is defined, each finger's fits and tests, the written scenario and the
//! files, as typed serde structs built from the library's
//! [`armhand::analysis::identify::Identification`] (like [`armhand::simulation::summary::RunSummary`] for a run).
//!
//! Fields are declared in the order the file has them, so the bytes are the ones written
//! before the document moved here. Python's `armhand.identify` returns this document too
//! (as Python objects, built from it, not from its text).

use crate::identify::chose_pi;
use armhand::analysis::identify::{
    BranchFit, DeltaChoice, FTest, FingerFit, Hysteresis, Identification, NoiseTest, PiFit,
    Settings, TrueDeviation,
};
use armhand::scenario::ScenarioSpec;
use armhand::simulation::summary::{Program, PROGRAM};
use serde::Serialize;

#[derive(Debug, Clone, Serialize)]
/// The data file's column names (`direction` when the file has one).
pub struct Columns<'a> {
    pub finger: &'a str,
    pub sweep: &'a str,
    pub pressure: &'a str,
    pub force: &'a str,
    pub direction: Option<&'a str>,
}

#[derive(Debug, Clone, Serialize)]
/// How every figure is defined, in words (the document's `definitions`).
pub struct Definitions {
    pub model: &'static str,
    pub zero_pressure: &'static str,
    pub interval: &'static str,
    pub residual_rms: &'static str,
    pub per_sweep: &'static str,
    pub delta_max: &'static str,
    pub delta_quantile: &'static str,
    pub through_origin_test: &'static str,
    pub noise_test: &'static str,
    pub drift_test: &'static str,
    pub hysteresis: &'static str,
    pub pi: &'static str,
    pub pi_start: &'static str,
    pub pi_intervals: &'static str,
    pub lack_of_fit: &'static str,
    pub direction: &'static str,
}

pub const DEFINITIONS: Definitions = Definitions {
    model: "eq. (5): force = a_1 p for p > 0 (a_1 > 0), a_2 p for p < 0 (a_2 < 0); p in kPa, force in N",
    zero_pressure: "readings at p = 0 carry no slope information and are left out of both branches' fits, counts and degrees of freedom; they are summarised on their own",
    interval: "pooled least squares through the origin over all sweeps: a = Σpy/Σp², s² = Σ(y − a p)²/(n − 1), interval a ± t(1 − α/2, n − 1) s/√Σp² (Student t; assumes independent readings)",
    residual_rms: "√(Σ(y − a p)²/n)",
    per_sweep: "the same fit on each sweep's readings alone: a_k; mean, sample std, min, max over the sweeps; between-sweep interval mean ± t(1 − α/2, K − 1) std/√K",
    delta_max: "Δ_max = max_k |a_k − a|: the largest deviation of a per-sweep fit from the pooled fit",
    delta_quantile: "Δ_q = the q-quantile of |a_k − a| over the sweeps (linear interpolation between order statistics)",
    through_origin_test: "best unconstrained line y = c + b p; rejected when |c|/se(c) exceeds the two-sided 1 − origin_alpha quantile of Student t with n − 2 degrees of freedom (intercepts below 1e-9 of the largest force are round-off)",
    noise_test: "lack-of-fit F-test: readings at equal pressure and direction form a group; F = [Σ n_g (ȳ_g − a p_g)²/(G − 1)] / [ΣΣ(y − ȳ_g)²/(n − G)]; the residuals are within the noise when p ≥ noise_alpha",
    drift_test: "one common slope against one slope per sweep: F = [Σ_k S_k (a_k − a)²/(K − 1)] / [ΣΣ(y − a_k p)²/(n − K)], S_k = Σ_k p²; drift when p < noise_alpha, and then the pooled interval understates the uncertainty",
    hysteresis: "least squares y = a p + (w/2) s, s = −1 rising and +1 falling: w is the loop's width (falling minus rising force, N), interval by Student t with n − 2 degrees of freedom; largest gap = max over pressures of |mean falling − mean rising force|",
    pi: "Prandtl–Ishlinskii per finger over all its readings: force = a_1 p⁺ + a_2 p⁻ + Σ w_i F_{r_i}[p], thresholds r_i = i · span · (p_max − p_min) / n (i = 1 … n; r = 0 is collinear with the gains), weights w_i ≥ 0 and the gains free by non-negative least squares (Lawson–Hanson); width W = 2 Σ w_i r_i (N), the constant-width equivalent",
    pi_start: "every sweep starts with every play at the far edge of its band from the sweep's first move: z_i = p_0 + r_i for a rising-first sweep (the state a previous sweep's falling pass leaves), p_0 − r_i for a falling-first one; the plays run over the sweep's readings in file order",
    pi_intervals: "bootstrap over sweeps: B resamples of the finger's sweeps with replacement (ChaCha20, the seed, stream = finger label), the fit repeated; percentile intervals (linear interpolation) of each weight, gain and W",
    lack_of_fit: "three nested models by unconstrained least squares on all the finger's readings: none (p⁺, p⁻), width (+ s/2), pi (+ the plays); F = [(RSS_small − RSS_big)/(q_big − q_small)] / [RSS_big/(N − q_big)], q the rank; chosen: pi if pi_vs_width rejects at noise_alpha, else width if width_vs_none rejects, else none",
    direction: "from the direction column, or inferred: a reading is rising when its pressure is above the previous reading's in its sweep, falling when below; at an equal pressure the next change decides",
};

#[derive(Debug, Clone, Serialize)]
/// An F-test.
pub struct FTestJson {
    pub f: Option<f64>,
    pub dof: [usize; 2],
    pub p_value: f64,
    pub numerator_std_n: f64,
    pub denominator_std_n: f64,
    pub alpha: f64,
    pub rejected: bool,
}

impl From<&FTest> for FTestJson {
    fn from(t: &FTest) -> Self {
        FTestJson {
            f: t.f,
            dof: t.dof,
            p_value: t.p_value,
            numerator_std_n: t.numerator_std,
            denominator_std_n: t.denominator_std,
            alpha: t.alpha,
            rejected: t.rejected,
        }
    }
}

#[derive(Debug, Clone, Serialize)]
/// The lack-of-fit test against the replicate noise.
pub struct NoiseJson {
    pub tested: bool,
    pub within_noise: Option<bool>,
    pub groups: Option<usize>,
    pub replicate_std_n: Option<f64>,
    pub residual_to_replicate_ratio: Option<f64>,
    pub f_test: Option<FTestJson>,
    pub note: Option<&'static str>,
}

impl From<&NoiseTest> for NoiseJson {
    fn from(n: &NoiseTest) -> Self {
        match n {
            NoiseTest::Tested {
                test,
                groups,
                ratio,
                within_noise,
            } => NoiseJson {
                tested: true,
                within_noise: Some(*within_noise),
                groups: Some(*groups),
                replicate_std_n: Some(test.denominator_std),
                residual_to_replicate_ratio: *ratio,
                f_test: Some(test.into()),
                note: None,
            },
            NoiseTest::Untested { reason } => NoiseJson {
                tested: false,
                within_noise: None,
                groups: None,
                replicate_std_n: None,
                residual_to_replicate_ratio: None,
                f_test: None,
                note: Some(reason),
            },
        }
    }
}

#[derive(Debug, Clone, Serialize)]
/// The test of the line through the origin.
pub struct OriginJson {
    pub intercept_n: f64,
    pub intercept_std_error_n: f64,
    pub t: f64,
    pub threshold: Option<f64>,
    pub alpha: f64,
    pub best_line_slope_n_per_kpa: f64,
    pub best_line_residual_rms_n: f64,
    pub through_origin_residual_rms_n: f64,
    pub rejected: bool,
}

#[derive(Debug, Clone, Serialize)]
/// The per-sweep fits.
pub struct SweepsJson {
    pub sweeps: usize,
    pub mean_n_per_kpa: f64,
    pub std_n_per_kpa: Option<f64>,
    pub min_n_per_kpa: f64,
    pub max_n_per_kpa: f64,
    pub between_sweep_interval_n_per_kpa: Option<[f64; 2]>,
    pub drift_test: Option<FTestJson>,
    pub drift_detected: Option<bool>,
    pub gains_n_per_kpa: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
/// The Δ bounds from the per-sweep fits.
pub struct DeltaJson {
    pub max_n_per_kpa: f64,
    pub quantile_n_per_kpa: f64,
    pub quantile: f64,
}

#[derive(Debug, Clone, Serialize)]
/// The hysteresis (loop width) fit of a branch.
pub struct HysteresisJson {
    pub rising_readings: usize,
    pub falling_readings: usize,
    pub width_n: f64,
    pub std_error_n: f64,
    pub interval_n: [f64; 2],
    pub significant: bool,
    pub gain_n_per_kpa: f64,
    pub common_pressures: usize,
    pub largest_gap_n: Option<f64>,
    pub largest_gap_at_kpa: Option<f64>,
    pub noise_test: NoiseJson,
}

impl From<&Hysteresis> for HysteresisJson {
    fn from(h: &Hysteresis) -> Self {
        HysteresisJson {
            rising_readings: h.rising,
            falling_readings: h.falling,
            width_n: h.width,
            std_error_n: h.std_error,
            interval_n: h.interval,
            significant: h.significant,
            gain_n_per_kpa: h.gain,
            common_pressures: h.common_pressures,
            largest_gap_n: h.max_gap,
            largest_gap_at_kpa: h.max_gap_at,
            noise_test: (&h.noise).into(),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
/// One branch's (positive or negative pressure) fit.
pub struct BranchJson {
    pub readings: usize,
    pub pressures: usize,
    pub pressure_range_kpa: [f64; 2],
    pub gain_n_per_kpa: f64,
    pub std_error_n_per_kpa: f64,
    pub interval_n_per_kpa: [f64; 2],
    pub dof: usize,
    pub t_quantile: f64,
    pub residual_rms_n: f64,
    pub residual_std_n: f64,
    pub through_origin_test: OriginJson,
    pub per_sweep: SweepsJson,
    pub delta: DeltaJson,
    pub noise_test: NoiseJson,
    pub hysteresis: Option<HysteresisJson>,
}

impl From<&BranchFit> for BranchJson {
    fn from(b: &BranchFit) -> Self {
        let o = &b.origin;
        BranchJson {
            readings: b.readings,
            pressures: b.pressures,
            pressure_range_kpa: b.pressure_range,
            gain_n_per_kpa: b.gain,
            std_error_n_per_kpa: b.std_error,
            interval_n_per_kpa: b.interval,
            dof: b.dof,
            t_quantile: b.t_quantile,
            residual_rms_n: b.residual_rms,
            residual_std_n: b.residual_std,
            through_origin_test: OriginJson {
                intercept_n: o.intercept,
                intercept_std_error_n: o.intercept_std_error,
                t: o.t,
                threshold: o.threshold.is_finite().then_some(o.threshold),
                alpha: o.alpha,
                best_line_slope_n_per_kpa: o.slope,
                best_line_residual_rms_n: o.line_residual_rms,
                through_origin_residual_rms_n: o.origin_residual_rms,
                rejected: o.rejected,
            },
            per_sweep: SweepsJson {
                sweeps: b.sweeps.sweeps,
                mean_n_per_kpa: b.sweeps.mean,
                std_n_per_kpa: b.sweeps.std,
                min_n_per_kpa: b.sweeps.min,
                max_n_per_kpa: b.sweeps.max,
                between_sweep_interval_n_per_kpa: b.sweeps.interval,
                drift_test: b.sweeps.drift.as_ref().map(Into::into),
                drift_detected: b.sweeps.drift.map(|d| d.rejected),
                gains_n_per_kpa: b.sweeps.gains.clone(),
            },
            delta: DeltaJson {
                max_n_per_kpa: b.delta.max,
                quantile_n_per_kpa: b.delta.quantile,
                quantile: b.delta.level,
            },
            noise_test: (&b.noise).into(),
            hysteresis: b.hysteresis.as_ref().map(Into::into),
        }
    }
}

#[derive(Debug, Clone, Serialize)]
/// The readings at zero pressure.
pub struct ZeroJson {
    pub readings: usize,
    pub mean_force_n: Option<f64>,
    pub std_force_n: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
/// One finger's fits.
pub struct FingerJson<'a> {
    pub label: u64,
    pub name: &'a str,
    pub readings: usize,
    pub sweeps: usize,
    pub zero_pressure: ZeroJson,
    pub positive: BranchJson,
    pub negative: BranchJson,
    pub pi: Option<PiJson>,
}

#[derive(Debug, Clone, Serialize)]
/// The bootstrap's settings and failures.
pub struct BootstrapJson {
    pub replicates: usize,
    pub failed: usize,
    pub seed: u64,
}

#[derive(Debug, Clone, Serialize)]
/// One nested model of the lack-of-fit comparison.
pub struct ModelJson {
    pub model: &'static str,
    pub parameters: usize,
    pub rss_n2: f64,
    pub residual_std_n: f64,
}

#[derive(Debug, Clone, Serialize)]
/// The lack-of-fit comparison of the three hysteresis models.
pub struct LackOfFitJson {
    pub readings: usize,
    pub models: Vec<ModelJson>,
    pub width_vs_none: FTestJson,
    pub pi_vs_width: FTestJson,
    pub pi_vs_none: FTestJson,
    pub chosen: &'static str,
}

#[derive(Debug, Clone, Serialize)]
/// One finger's Prandtl–Ishlinskii fit.
pub struct PiJson {
    pub readings: usize,
    pub sweeps: usize,
    pub thresholds_kpa: Vec<f64>,
    pub weights_n_per_kpa: Vec<f64>,
    pub weight_intervals_n_per_kpa: Option<Vec<[f64; 2]>>,
    pub gains_n_per_kpa: [f64; 2],
    pub gain_intervals_n_per_kpa: Option<[[f64; 2]; 2]>,
    pub width_n: f64,
    pub width_interval_n: Option<[f64; 2]>,
    pub active_weights: usize,
    pub residual_rms_n: f64,
    pub bootstrap: Option<BootstrapJson>,
    pub lack_of_fit: LackOfFitJson,
}

#[derive(Debug, Clone, Serialize)]
/// The written scenario (`--write`), what went into it.
pub struct ScenarioJson<'a> {
    pub base: String,
    pub written: String,
    pub delta: &'static str,
    pub true_delta: &'static str,
    pub fingers: Vec<[f64; 2]>,
    pub hysteresis_written: Vec<bool>,
    pub delta_bounds_n_per_kpa: Vec<[f64; 2]>,
    pub true_delta_n_per_kpa: Vec<[f64; 2]>,
    pub name: &'a str,
}

#[derive(Debug, Clone, Serialize)]
/// `identify.json`.
pub struct IdentifyJson<'a> {
    pub program: Program,
    pub data: String,
    pub readings: usize,
    pub columns: Columns<'a>,
    pub direction_source: &'static str,
    pub confidence: f64,
    pub delta_quantile: f64,
    pub origin_alpha: f64,
    pub noise_alpha: f64,
    pub pi_thresholds: usize,
    pub pi_span: f64,
    pub bootstrap: usize,
    pub bootstrap_seed: u64,
    pub definitions: Definitions,
    pub fingers: Vec<FingerJson<'a>>,
    pub all_within_noise: bool,
    pub scenario: Option<ScenarioJson<'a>>,
    pub files: Vec<&'a str>,
}

/// Finger `f`'s fits, named `name`.
pub fn finger_json<'a>(f: &FingerFit, name: &'a str) -> FingerJson<'a> {
    FingerJson {
        label: f.label,
        name,
        readings: f.readings,
        sweeps: f.sweeps,
        zero_pressure: ZeroJson {
            readings: f.zero.readings,
            mean_force_n: f.zero.mean,
            std_force_n: f.zero.std,
        },
        positive: (&f.positive).into(),
        negative: (&f.negative).into(),
        pi: f.pi.as_ref().map(pi_json),
    }
}

/// A finger's Prandtl–Ishlinskii fit.
pub fn pi_json(p: &PiFit) -> PiJson {
    let l = &p.lack_of_fit;
    PiJson {
        readings: p.readings,
        sweeps: p.sweeps,
        thresholds_kpa: p.thresholds.clone(),
        weights_n_per_kpa: p.weights.clone(),
        weight_intervals_n_per_kpa: p.intervals.as_ref().map(|i| i.weights.clone()),
        gains_n_per_kpa: [p.gains.positive, p.gains.negative],
        gain_intervals_n_per_kpa: p.intervals.as_ref().map(|i| i.gains),
        width_n: p.width,
        width_interval_n: p.intervals.as_ref().map(|i| i.width),
        active_weights: p.active,
        residual_rms_n: p.residual_rms,
        bootstrap: p.intervals.as_ref().map(|i| BootstrapJson {
            replicates: i.replicates,
            failed: i.failed,
            seed: i.seed,
        }),
        lack_of_fit: LackOfFitJson {
            readings: l.readings,
            models: l
                .models
                .iter()
                .map(|m| ModelJson {
                    model: m.model.name(),
                    parameters: m.parameters,
                    rss_n2: m.rss,
                    residual_std_n: m.residual_std,
                })
                .collect(),
            width_vs_none: (&l.width_vs_none).into(),
            pi_vs_width: (&l.pi_vs_width).into(),
            pi_vs_none: (&l.pi_vs_none).into(),
            chosen: l.chosen.name(),
        },
    }
}

impl<'a> ScenarioJson<'a> {
    /// The written scenario `spec` (the result of `apply_to_scenario` with `choice` and
    /// `truth` on `id`): `base` names the base scenario, `written` the file written.
    pub fn new(
        base: String,
        written: String,
        spec: &'a ScenarioSpec,
        id: &Identification,
        choice: DeltaChoice,
        truth: TrueDeviation,
    ) -> ScenarioJson<'a> {
        ScenarioJson {
            base,
            written,
            delta: match choice {
                DeltaChoice::Max => "max",
                DeltaChoice::Quantile => "quantile",
            },
            true_delta: match truth {
                TrueDeviation::AtBound => "bound",
                TrueDeviation::Keep => "keep",
                TrueDeviation::Zero => "zero",
            },
            fingers: spec.hand.fingers.iter().map(|f| f.gains).collect(),
            hysteresis_written: id.fingers.iter().map(chose_pi).collect(),
            delta_bounds_n_per_kpa: id
                .fingers
                .iter()
                .map(|f| [f.positive.delta.get(choice), f.negative.delta.get(choice)])
                .collect(),
            true_delta_n_per_kpa: spec.hand.fingers.iter().map(|f| f.delta).collect(),
            name: &spec.name,
        }
    }
}

impl<'a> IdentifyJson<'a> {
    /// The document of identification `id` with `settings` of the data labelled `data`
    /// (`readings` read through `columns`), the fingers named `finger_names`, the written
    /// scenario if any, naming `files`.
    pub fn new(
        data: String,
        id: &Identification,
        columns: Columns<'a>,
        settings: &Settings,
        finger_names: &'a [String],
        scenario: Option<ScenarioJson<'a>>,
        files: Vec<&'a str>,
    ) -> IdentifyJson<'a> {
        IdentifyJson {
            program: PROGRAM,
            data,
            readings: id.readings,
            direction_source: if columns.direction.is_some() {
                "column"
            } else {
                "inferred from the order within each sweep"
            },
            columns,
            confidence: settings.confidence,
            delta_quantile: settings.delta_quantile,
            origin_alpha: settings.origin_alpha,
            noise_alpha: settings.noise_alpha,
            pi_thresholds: settings.pi.thresholds,
            pi_span: settings.pi.span,
            bootstrap: settings.pi.bootstrap,
            bootstrap_seed: settings.pi.seed,
            definitions: DEFINITIONS,
            fingers: id
                .fingers
                .iter()
                .zip(finger_names)
                .map(|(f, name)| finger_json(f, name))
                .collect(),
            all_within_noise: id.fingers.iter().all(|f| {
                f.positive.noise.within_noise() == Some(true)
                    && f.negative.noise.within_noise() == Some(true)
            }),
            scenario,
            files,
        }
    }

    /// The file's text: pretty-printed, with a final line break.
    pub fn text(&self) -> String {
        crate::pretty_json(self)
    }
}
