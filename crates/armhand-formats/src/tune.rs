//! `tune.json`, the document `armhand tune` writes: the settings, every evaluation, the
//! best, the status and the validation rows, as typed serde structs built from the
//! library's result (like [`armhand::simulation::summary::RunSummary`] for a run).
//!
//! An evaluation's fields ([`EvaluationJson`]) are the vocabulary of docs/columns.md's
//! `tune.json` table. Fields are declared in the order the file has always had them (by
//! name), so the bytes are the ones written before the document was typed. Never NaN or
//! infinity: a figure that is not finite is `null`.

use armhand::analysis::sweep::OutcomeKind;
use armhand::analysis::tune::validation::Validation;
use armhand::analysis::tune::{Evaluation, TuneProblem, TuneResult};
use serde::Serialize;
use std::collections::BTreeMap;

/// The files `armhand tune` writes, as `tune.json` lists them.
pub const FILES: [&str; 4] = ["tuned.toml", "tune.json", "tune.png", "tune.svg"];

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|v| v.is_finite())
}

/// One objective term's figure.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TermJson {
    /// The term's label: the statistic and the metric (`q0.99 endpoint_error_max_m`).
    pub term: String,
    /// Its figure; `null` when no sample completed.
    pub value: Option<f64>,
}

/// One constraint's verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintJson {
    /// The bound, in words.
    pub bound: String,
    /// Whether it holds.
    pub holds: bool,
    /// The bound's name (`completed`, `torque_peak_nm`, …).
    pub name: String,
    /// The figure the bound is on.
    pub value: Option<f64>,
    /// How far it is violated (0 when it holds).
    pub violation: f64,
}

/// One evaluation (`best`, `start` and each of `evaluations`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvaluationJson {
    /// Each constraint's verdict.
    pub constraints: Vec<ConstraintJson>,
    /// The tuning samples per outcome, by the outcome's name.
    pub counts: BTreeMap<&'static str, u64>,
    /// 99 % (nearest rank) of `endpoint_error_max_m` over the completed tuning samples, m.
    pub endpoint_error_q99_m: Option<f64>,
    /// The evaluation's number (0 is the scenario's own design).
    pub evaluation: u64,
    /// Whether every constraint holds.
    pub feasible: bool,
    /// The weighted sum of the terms (`null` when no sample completed).
    pub objective: Option<f64>,
    /// The candidate's value of each `[[tune.parameters]]` name.
    pub parameters: BTreeMap<String, f64>,
    /// Each objective term's label and figure.
    pub terms: Vec<TermJson>,
    /// The largest `torque_peak_nm` over the tuning samples, N·m.
    pub torque_peak_max_nm: Option<f64>,
    /// The sum of the constraints' violations.
    pub violation: f64,
}

impl EvaluationJson {
    /// Evaluation `e` of problem `p`.
    pub fn new(p: &TuneProblem, e: &Evaluation) -> EvaluationJson {
        EvaluationJson {
            constraints: e
                .constraints
                .iter()
                .map(|c| ConstraintJson {
                    bound: c.bound.clone(),
                    holds: c.holds,
                    name: c.name.clone(),
                    value: finite(c.value),
                    violation: c.violation,
                })
                .collect(),
            counts: OutcomeKind::ALL
                .iter()
                .zip(&e.counts)
                .map(|(k, &c)| (k.name(), c))
                .collect(),
            endpoint_error_q99_m: finite(e.endpoint_error_q99),
            evaluation: e.index,
            feasible: e.feasible,
            objective: finite(e.objective),
            parameters: p.names().into_iter().zip(e.x.iter().copied()).collect(),
            terms: p
                .spec()
                .objective
                .iter()
                .zip(&e.terms)
                .map(|(t, &v)| TermJson {
                    term: t.label(),
                    value: finite(v),
                })
                .collect(),
            torque_peak_max_nm: finite(e.torque_peak_max),
            violation: e.violation,
        }
    }
}

/// A tuned parameter and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterJson {
    /// `[lower, upper]`.
    pub bounds: [f64; 2],
    /// The parameter's scenario field.
    pub name: String,
}

/// An objective term and its weight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectiveJson {
    /// The term's label.
    pub term: String,
    /// Its weight.
    pub weight: f64,
}

/// The `[tune]` settings the run used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettingsJson {
    /// Evaluations asked for.
    pub evaluations: u64,
    /// The objective's terms.
    pub objective: Vec<ObjectiveJson>,
    /// The tuned parameters.
    pub parameters: Vec<ParameterJson>,
    /// The swarm's particles.
    pub particles: u64,
    /// Tuning samples per evaluation.
    pub samples: u64,
    /// The tuning samples' seed.
    pub seed: u64,
    /// The solver's name.
    pub solver: &'static str,
    /// Validation samples.
    pub validation_samples: u64,
    /// Their seed.
    pub validation_seed: u64,
}

/// One validation row: a figure of the start and of the tuned design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationRowJson {
    /// The figure, in words.
    pub figure: String,
    /// The start's, on the validation samples.
    pub start_validation: Option<f64>,
    /// The tuned design's, on the corners.
    pub tuned_corners: Option<f64>,
    /// The tuned design's, on the tuning samples.
    pub tuned_in_sample: Option<f64>,
    /// The tuned design's, on the validation samples.
    pub tuned_validation: Option<f64>,
    /// The figure's unit.
    pub unit: &'static str,
    /// Whether the row warns.
    pub warning: bool,
    /// The row's z figure.
    pub z: Option<f64>,
}

/// The validation of the tuned design against the start.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationJson {
    /// The rows.
    pub rows: Vec<ValidationRowJson>,
    /// Whether the start meets every constraint on the validation samples.
    pub start_feasible_on_validation: bool,
    /// Whether the tuned design does on the corners.
    pub tuned_feasible_on_corners: bool,
    /// Whether it does on the validation samples.
    pub tuned_feasible_on_validation: bool,
}

/// `tune.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneJson {
    /// The best evaluation.
    pub best: EvaluationJson,
    /// Every evaluation, in order.
    pub evaluations: Vec<EvaluationJson>,
    /// The files written ([`FILES`]).
    pub files: [&'static str; 4],
    /// The scenario's own design (evaluation 0).
    pub start: EvaluationJson,
    /// The result's status.
    pub status: &'static str,
    /// Why the solver stopped.
    pub stop: String,
    /// The settings.
    pub tune: SettingsJson,
    /// The validation.
    pub validation: ValidationJson,
}

impl TuneJson {
    /// The document of problem `p`'s result `r` and its validation `v`.
    pub fn new(p: &TuneProblem, r: &TuneResult, v: &Validation) -> TuneJson {
        let s = p.spec();
        TuneJson {
            best: EvaluationJson::new(p, r.best()),
            evaluations: r
                .evaluations
                .iter()
                .map(|e| EvaluationJson::new(p, e))
                .collect(),
            files: FILES,
            start: EvaluationJson::new(p, &r.evaluations[0]),
            status: r.status.name(),
            stop: r.stop.to_string(),
            tune: SettingsJson {
                evaluations: s.evaluations,
                objective: s
                    .objective
                    .iter()
                    .map(|t| ObjectiveJson {
                        term: t.label(),
                        weight: t.weight,
                    })
                    .collect(),
                parameters: p
                    .names()
                    .into_iter()
                    .zip(p.lower().iter().zip(p.upper()))
                    .map(|(name, (&lo, &hi))| ParameterJson {
                        bounds: [lo, hi],
                        name,
                    })
                    .collect(),
                particles: s.particles,
                samples: s.samples,
                seed: s.seed,
                solver: s.solver.name(),
                validation_samples: s.validation_samples,
                validation_seed: s.validation_seed,
            },
            validation: ValidationJson {
                rows: v
                    .rows
                    .iter()
                    .map(|row| ValidationRowJson {
                        figure: row.label.clone(),
                        start_validation: finite(row.base_validation),
                        tuned_corners: finite(row.tuned_corners),
                        tuned_in_sample: finite(row.tuned_in_sample),
                        tuned_validation: finite(row.tuned_validation),
                        unit: row.unit,
                        warning: row.warn,
                        z: finite(row.z),
                    })
                    .collect(),
                start_feasible_on_validation: v.base.validation.evaluation.feasible,
                tuned_feasible_on_corners: v.tuned.corners.evaluation.feasible,
                tuned_feasible_on_validation: v.tuned.validation.evaluation.feasible,
            },
        }
    }

    /// The file's text: pretty-printed, with a final line break.
    pub fn text(&self) -> String {
        crate::pretty_json(self)
    }
}
