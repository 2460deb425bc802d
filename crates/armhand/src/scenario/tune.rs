//! The `[tune]` declaration: what may change, what is minimised, under which constraints.

use super::invalid as bad;
use super::{ScenarioError, ScenarioSpec};
use crate::scenario::uncertainty::{Method, ParamId};
use serde::{Deserialize, Serialize};

/// Which maintained optimiser searches the design box (both from the argmin crate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// argmin's particle swarm: `particles` candidates per iteration, evaluated together.
    #[default]
    ParticleSwarm,
    /// argmin's Nelder–Mead simplex, started at the scenario's design.
    NelderMead,
}

impl SolverKind {
    /// The name as a scenario file writes it.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::ParticleSwarm => "particle-swarm",
            SolverKind::NelderMead => "nelder-mead",
        }
    }
}

/// A per-sample figure the objective and the constraints are built from: the columns of
/// `samples.csv` of the same name (`endpoint_error_max_m`, …), plus `torque_peak_nm` (the
/// larger joint's) and `pressure_peak_kpa` (compare.csv's). Named with the unit suffix of
/// docs/columns.md; a scenario file may also write the names without it
/// (`endpoint_error_max`), which earlier versions read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Metric {
    /// `max ‖p − p_d‖`, m.
    #[serde(rename = "endpoint_error_max_m", alias = "endpoint_error_max")]
    EndpointErrorMax,
    /// RMS of `‖p − p_d‖`, m.
    #[serde(rename = "endpoint_error_rms_m", alias = "endpoint_error_rms")]
    EndpointErrorRms,
    /// `‖p − p_d‖` at the horizon, m.
    #[serde(rename = "endpoint_error_final_m", alias = "endpoint_error_final")]
    EndpointErrorFinal,
    /// `max |F_i − r2|` over the fingers and all samples, N.
    #[serde(rename = "force_error_max_n", alias = "force_error_max")]
    ForceErrorMax,
    /// `max |F_i − r2|` over the fingers for `t ≥ settle_time`, N.
    #[serde(
        rename = "force_error_max_settled_n",
        alias = "force_error_max_settled"
    )]
    ForceErrorMaxSettled,
    /// `max_k |τ_j(t_k)|`, the larger joint, N·m.
    #[serde(rename = "torque_peak_nm", alias = "torque_peak")]
    TorquePeak,
    /// `max_k |p_i(t_k)|` of the commanded pressure, the largest finger, kPa.
    #[serde(rename = "pressure_peak_kpa", alias = "pressure_peak")]
    PressurePeak,
}

impl Metric {
    /// Every metric.
    pub const ALL: [Metric; 7] = [
        Metric::EndpointErrorMax,
        Metric::EndpointErrorRms,
        Metric::EndpointErrorFinal,
        Metric::ForceErrorMax,
        Metric::ForceErrorMaxSettled,
        Metric::TorquePeak,
        Metric::PressurePeak,
    ];

    /// The name as a scenario file writes it.
    pub fn name(self) -> &'static str {
        match self {
            Metric::EndpointErrorMax => "endpoint_error_max_m",
            Metric::EndpointErrorRms => "endpoint_error_rms_m",
            Metric::EndpointErrorFinal => "endpoint_error_final_m",
            Metric::ForceErrorMax => "force_error_max_n",
            Metric::ForceErrorMaxSettled => "force_error_max_settled_n",
            Metric::TorquePeak => "torque_peak_nm",
            Metric::PressurePeak => "pressure_peak_kpa",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::EndpointErrorMax | Metric::EndpointErrorRms | Metric::EndpointErrorFinal => "m",
            Metric::ForceErrorMax | Metric::ForceErrorMaxSettled => "N",
            Metric::TorquePeak => "N·m",
            Metric::PressurePeak => "kPa",
        }
    }
}

/// How a metric's values over the completed samples are reduced to one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StatisticKind {
    /// The largest value.
    Max,
    /// The arithmetic mean.
    Mean,
    /// The nearest-rank `q`-quantile; needs `q`.
    Quantile,
}

/// A statistic with its level: the value type the evaluation uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Statistic {
    /// The largest value.
    Max,
    /// The mean.
    Mean,
    /// The nearest-rank quantile at level `q ∈ (0, 1]`.
    Quantile(f64),
}

impl Statistic {
    /// `max`, `mean`, `q0.99`.
    pub fn label(self) -> String {
        match self {
            Statistic::Max => "max".into(),
            Statistic::Mean => "mean".into(),
            Statistic::Quantile(q) => format!("q{q}"),
        }
    }
}

/// One design parameter: a scenario field and the box it is searched in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignParameter {
    /// `arm.kp`, `arm.kd`, `arm.ki` or `hand.beta`.
    pub name: String,
    /// `[lower, upper]`, the field's unit.
    #[serde(deserialize_with = "crate::scenario::exact::array")]
    pub bounds: [f64; 2],
}

/// One term of the objective: `weight · statistic(metric)` over the completed samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveTerm {
    /// The per-sample figure.
    pub metric: Metric,
    /// `max`, `mean` or `quantile`.
    pub statistic: StatisticKind,
    /// The quantile's level for `statistic = "quantile"`, in (0, 1].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<f64>,
    /// Weight, in 1 / the metric's unit (> 0); the objective is dimensionless.
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

impl ObjectiveTerm {
    /// The statistic with its level (valid after [`TuneSpec::validate`]).
    pub fn stat(&self) -> Statistic {
        match self.statistic {
            StatisticKind::Max => Statistic::Max,
            StatisticKind::Mean => Statistic::Mean,
            StatisticKind::Quantile => Statistic::Quantile(self.q.unwrap_or(1.0)),
        }
    }

    /// `q0.99 endpoint_error_max_m`.
    pub fn label(&self) -> String {
        format!("{} {}", self.stat().label(), self.metric.name())
    }
}

/// A condition of `armhand check` that a candidate must satisfy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RequiredCondition {
    /// Each finger's normalised condition (4) over the declared Δ interval.
    RobustStability,
    /// Every finger's pressure stays on the declared branch.
    Branch,
    /// The true arm is physical over the declared box (does not depend on the gains).
    Physical,
}

impl RequiredCondition {
    /// The name as a scenario file writes it.
    pub fn name(self) -> &'static str {
        match self {
            RequiredCondition::RobustStability => "robust-stability",
            RequiredCondition::Branch => "branch",
            RequiredCondition::Physical => "physical",
        }
    }
}

/// The constraints a candidate must meet to be feasible.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintSpec {
    /// Smallest fraction of the run samples (skipped ones not counted) that must complete,
    /// in [0, 1].
    pub completed: f64,
    /// Largest peak joint torque over the completed samples, N·m (`torque_peak_nm`; also
    /// read as `torque_peak`).
    #[serde(
        rename = "torque_peak_nm",
        alias = "torque_peak",
        skip_serializing_if = "Option::is_none"
    )]
    pub torque_peak: Option<f64>,
    /// Largest peak commanded pressure over the completed samples, kPa
    /// (`pressure_peak_kpa`; also read as `pressure_peak`).
    #[serde(
        rename = "pressure_peak_kpa",
        alias = "pressure_peak",
        skip_serializing_if = "Option::is_none"
    )]
    pub pressure_peak: Option<f64>,
    /// `check` conditions that must hold: `robust-stability`, `branch`, `physical`.
    pub conditions: Vec<RequiredCondition>,
}

impl Default for ConstraintSpec {
    fn default() -> Self {
        ConstraintSpec {
            completed: 1.0,
            torque_peak: None,
            pressure_peak: None,
            conditions: Vec::new(),
        }
    }
}

/// The `[tune]` section of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TuneSpec {
    /// `particle-swarm` (default) or `nelder-mead`.
    pub solver: SolverKind,
    /// Candidates the solver may evaluate (the scenario's own design is evaluated besides).
    pub evaluations: u64,
    /// Uncertainty samples per candidate, the same for every candidate.
    pub samples: u64,
    /// Seed of the samples and of the solver.
    pub seed: u64,
    /// Particles of the swarm (candidates per iteration).
    pub particles: u64,
    /// Samples of the independent validation set.
    pub validation_samples: u64,
    /// Seed of the validation set (must differ from `seed`).
    pub validation_seed: u64,
    /// The design parameters and their bounds.
    pub parameters: Vec<DesignParameter>,
    /// The objective's terms, summed.
    pub objective: Vec<ObjectiveTerm>,
    /// The constraints.
    pub constraints: ConstraintSpec,
}

impl Default for TuneSpec {
    fn default() -> Self {
        TuneSpec {
            solver: SolverKind::default(),
            evaluations: 400,
            samples: 256,
            seed: 0,
            particles: 20,
            validation_samples: 1024,
            validation_seed: 1,
            parameters: Vec::new(),
            objective: Vec::new(),
            constraints: ConstraintSpec::default(),
        }
    }
}

/// The fields that may be tuned.
pub const TUNABLE: &str = "arm.kp, arm.kd, arm.ki, hand.beta";

/// Largest candidate budget accepted.
pub const MAX_EVALUATIONS: u64 = 1_000_000;
/// Largest sample count accepted (per candidate, or for validation, or the corners of the
/// box the tuned design is validated on).
pub const MAX_SAMPLES: u64 = 10_000_000;
/// Most runs one batch holds at once (a swarm's iteration: particles × samples; the
/// validation of a design: samples + validation samples + corners): every run's figures are
/// kept until the batch is summarised.
pub const MAX_BATCH_RUNS: u64 = 10_000_000;
/// Most runs a whole tune may make: (evaluations + 3) × samples + 2 × (validation samples +
/// corners), the scenario's design and the tuned one validated.
pub const MAX_RUNS: u64 = 1_000_000_000;

fn count(field: &str, v: u64, lo: u64, hi: u64) -> Result<(), ScenarioError> {
    if v < lo || v > hi {
        return Err(bad(
            format!("tune.{field}"),
            v,
            format!("must be in {lo} ..= {hi}"),
        ));
    }
    Ok(())
}

impl TuneSpec {
    /// The corners of the declared uncertainty box the tuned design is validated on: `2^d`
    /// for `d` uncertain parameters (saturating).
    pub fn corners(spec: &ScenarioSpec) -> u64 {
        let d = spec
            .uncertainty
            .for_fingers(spec.hand.fingers.len())
            .parameters
            .len();
        1u64.checked_shl(d as u32).unwrap_or(u64::MAX)
    }

    /// The runs a tune makes, counted before any runs: every batch and the whole within
    /// their bounds ([`MAX_BATCH_RUNS`], [`MAX_RUNS`]).
    fn check_work(&self, spec: &ScenarioSpec) -> Result<(), ScenarioError> {
        let corners = Self::corners(spec);
        if corners > MAX_SAMPLES {
            let d = spec
                .uncertainty
                .for_fingers(spec.hand.fingers.len())
                .parameters
                .len();
            return Err(bad(
                "uncertainty.parameters",
                format!("{d} parameters"),
                format!(
                    "tune validates the tuned design on the box's 2^{d} corners; at most \
                     {MAX_SAMPLES} corners (23 parameters) are accepted"
                ),
            ));
        }
        let per_batch = match self.solver {
            SolverKind::ParticleSwarm => self.particles,
            SolverKind::NelderMead => self.parameters.len() as u64 + 1,
        };
        let search = per_batch as u128 * self.samples as u128;
        let check = self.samples as u128 + self.validation_samples as u128 + corners as u128;
        let batch = search.max(check);
        if batch > MAX_BATCH_RUNS as u128 {
            let (field, value) = match self.solver {
                _ if search < check => ("tune.validation_samples", self.validation_samples),
                SolverKind::ParticleSwarm => ("tune.particles", self.particles),
                SolverKind::NelderMead => ("tune.samples", self.samples),
            };
            return Err(bad(
                field,
                value,
                format!(
                    "with tune.samples = {}, tune.validation_samples = {} and {corners} corners, \
                     one batch holds {batch} runs at once (candidates × samples, or samples + \
                     validation samples + corners); at most {MAX_BATCH_RUNS} are accepted",
                    self.samples, self.validation_samples
                ),
            ));
        }
        let total = (self.evaluations as u128 + 3) * self.samples as u128
            + 2 * (self.validation_samples as u128 + corners as u128);
        if total > MAX_RUNS as u128 {
            return Err(bad(
                "tune.evaluations",
                self.evaluations,
                format!(
                    "with tune.samples = {}, the tune makes (evaluations + 3) × samples + 2 × \
                     (validation_samples + corners) = {total} runs; at most {MAX_RUNS} are \
                     accepted",
                    self.samples
                ),
            ));
        }
        Ok(())
    }

    /// The design parameters' fields, in order (valid after [`TuneSpec::validate`]).
    pub fn ids(&self) -> Vec<ParamId> {
        self.parameters
            .iter()
            .filter_map(|p| ParamId::parse(&p.name))
            .collect()
    }

    /// Checks every field against its bounds and against the scenario `spec` it belongs to;
    /// the error names the field, the value and the bound.
    pub fn validate(&self, spec: &ScenarioSpec) -> Result<(), ScenarioError> {
        count("evaluations", self.evaluations, 1, MAX_EVALUATIONS)?;
        count("samples", self.samples, 1, MAX_SAMPLES)?;
        count(
            "validation_samples",
            self.validation_samples,
            1,
            MAX_SAMPLES,
        )?;
        if self.solver == SolverKind::ParticleSwarm {
            count("particles", self.particles, 2, self.evaluations.max(2))?;
        }
        self.check_work(spec)?;
        if self.validation_seed == self.seed {
            return Err(bad(
                "tune.validation_seed",
                self.validation_seed,
                format!(
                    "must differ from tune.seed = {}: the validation set must be independent of the tuning samples",
                    self.seed
                ),
            ));
        }
        if !matches!(
            spec.uncertainty.method,
            Method::MonteCarlo | Method::LatinHypercube
        ) {
            return Err(bad(
                "uncertainty.method",
                spec.uncertainty.method.name(),
                "tune needs a sampled set (monte-carlo or latin-hypercube); the box's corners are re-evaluated after tuning anyway",
            ));
        }
        if self.parameters.is_empty() {
            return Err(bad(
                "tune.parameters",
                "[]",
                format!("declare at least one design parameter ({TUNABLE})"),
            ));
        }
        let uncertain: Vec<ParamId> = spec
            .uncertainty
            .parameters
            .iter()
            .filter_map(|u| ParamId::parse(&u.name))
            .collect();
        let mut seen = Vec::new();
        for (i, p) in self.parameters.iter().enumerate() {
            let field = format!("tune.parameters[{i}].name");
            let id = match ParamId::parse(&p.name) {
                Some(
                    id @ (ParamId::ArmKp | ParamId::ArmKd | ParamId::ArmKi | ParamId::HandBeta),
                ) => id,
                _ => return Err(bad(field, &p.name, format!("must be one of {TUNABLE}"))),
            };
            if seen.contains(&id) {
                return Err(bad(field, &p.name, "is declared twice"));
            }
            if uncertain.contains(&id) {
                return Err(bad(
                    field,
                    &p.name,
                    "is also declared in [uncertainty]: a sampled value would replace the tuned one",
                ));
            }
            seen.push(id);
            let field = format!("tune.parameters[{i}].bounds");
            let [lo, hi] = p.bounds;
            if !lo.is_finite() || !hi.is_finite() || lo >= hi {
                return Err(bad(field, p.bounds, "must be finite with lower < upper"));
            }
            if id == ParamId::HandBeta && lo <= 1.0 && hi >= 1.0 {
                return Err(bad(
                    field,
                    p.bounds,
                    "must not contain 1: B2⁻¹(e) = e / ((1 − β) a) is undefined at β = 1",
                ));
            }
            for v in [lo, hi] {
                let mut s = spec.clone();
                s.tune = None;
                id.set(&mut s, v);
                match s.validate_fields() {
                    Ok(()) | Err(ScenarioError::NonPhysical { .. }) => {}
                    Err(e) => {
                        return Err(bad(
                            field,
                            p.bounds,
                            format!("reaches {v}, which the scenario rejects: {e}"),
                        ))
                    }
                }
            }
        }
        if self.objective.is_empty() {
            return Err(bad(
                "tune.objective",
                "[]",
                "declare at least one term (metric, statistic, weight)",
            ));
        }
        for (i, t) in self.objective.iter().enumerate() {
            if !(t.weight.is_finite() && t.weight > 0.0) {
                return Err(bad(
                    format!("tune.objective[{i}].weight"),
                    t.weight,
                    "must be finite and > 0",
                ));
            }
            match (t.statistic, t.q) {
                (StatisticKind::Quantile, None) => {
                    return Err(bad(
                        format!("tune.objective[{i}].q"),
                        "none",
                        "statistic = \"quantile\" needs q in (0, 1]",
                    ))
                }
                (StatisticKind::Quantile, Some(q)) if !(q > 0.0 && q <= 1.0) => {
                    return Err(bad(
                        format!("tune.objective[{i}].q"),
                        q,
                        "must be in (0, 1]",
                    ))
                }
                (StatisticKind::Max | StatisticKind::Mean, Some(q)) => {
                    return Err(bad(
                        format!("tune.objective[{i}].q"),
                        q,
                        "applies only to statistic = \"quantile\"",
                    ))
                }
                _ => {}
            }
        }
        let c = &self.constraints;
        if !(0.0..=1.0).contains(&c.completed) {
            return Err(bad(
                "tune.constraints.completed",
                c.completed,
                "must be a fraction in [0, 1]",
            ));
        }
        for (name, v) in [
            ("torque_peak_nm", c.torque_peak),
            ("pressure_peak_kpa", c.pressure_peak),
        ] {
            if let Some(v) = v {
                if !(v.is_finite() && v > 0.0) {
                    return Err(bad(
                        format!("tune.constraints.{name}"),
                        v,
                        "must be finite and > 0",
                    ));
                }
            }
        }
        for (i, k) in c.conditions.iter().enumerate() {
            if c.conditions[..i].contains(k) {
                return Err(bad(
                    format!("tune.constraints.conditions[{i}]"),
                    k.name(),
                    "is listed twice",
                ));
            }
        }
        Ok(())
    }
}
