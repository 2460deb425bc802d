//! `tune.json`, the document `armhand tune` writes: the settings, every evaluation, the
//! best, the status and the validation rows, as typed serde structs built from the
//! library's result (like [`armhand::simulation::summary::RunSummary`] for a run); and the fields of an
//! evaluation ([`EVALUATION_FIELDS`]: name, unit and value, in one table), which the
//! running tune's journal (`journal.jsonl`, [`journal_line`] / [`parse_journal_line`])
//! writes and reads and whose names tune.json's evaluations carry.
//!
//! An evaluation's fields ([`EvaluationJson`]) are the vocabulary of docs/columns.md's
//! `tune.json` table. Fields are declared in the order the file has always had them (by
//! name), so the bytes are the ones written before the document was typed. Never NaN or
//! infinity: a figure that is not finite is `null`.

use armhand::analysis::sweep::OutcomeKind;
use armhand::analysis::tune::validation::Validation;
use armhand::analysis::tune::{ConstraintValue, Evaluation, TuneProblem, TuneResult};
use serde::Serialize;
use std::collections::BTreeMap;

/// The files `armhand tune` writes, as `tune.json` lists them.
pub const FILES: [&str; 4] = ["tuned.toml", "tune.json", "tune.png", "tune.svg"];

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|v| v.is_finite())
}

/// What a field of an evaluation holds ([`Evaluation`]'s fields, one each).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EvaluationCell {
    /// The evaluation's number (0 is the scenario's own design).
    Evaluation,
    /// The candidate's parameter values, in declaration order.
    Parameters,
    /// The weighted sum of the terms (`null` when a term has no completed sample).
    Objective,
    /// Each objective term's figure, before its weight.
    Terms,
    /// Each constraint's name, figure, bound, verdict and violation.
    Constraints,
    /// Whether every constraint holds and the objective is defined.
    Feasible,
    /// The sum of the constraints' violations.
    Violation,
    /// The tuning samples per outcome.
    Counts,
    /// 99 % (nearest rank) of `endpoint_error_max_m` over the completed samples, m.
    EndpointErrorQ99,
    /// The largest `torque_peak_nm` over the completed samples, N·m.
    TorquePeakMax,
}

/// A field's value in an [`Evaluation`], typed; serialized as the journal writes it (a
/// number, `null`, a flag or an array).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum EvaluationValue<'a> {
    /// A count or a number of the evaluation.
    Whole(u64),
    /// A finite figure.
    Number(f64),
    /// A figure that may be missing.
    Figure(Option<f64>),
    /// A flag.
    Flag(bool),
    /// Numbers, in order (the parameter values).
    Numbers(&'a [f64]),
    /// Figures that may be missing, in order (the terms).
    Figures(&'a [Option<f64>]),
    /// Counts, in order (per outcome, in [`OutcomeKind::ALL`]'s order).
    Wholes(&'a [u64]),
    /// The constraints' verdicts.
    Constraints(&'a [ConstraintValue]),
}

impl EvaluationCell {
    /// The field's value in `e`.
    pub fn get(self, e: &Evaluation) -> EvaluationValue<'_> {
        match self {
            EvaluationCell::Evaluation => EvaluationValue::Whole(e.index),
            EvaluationCell::Parameters => EvaluationValue::Numbers(&e.x),
            EvaluationCell::Objective => EvaluationValue::Figure(e.objective),
            EvaluationCell::Terms => EvaluationValue::Figures(&e.terms),
            EvaluationCell::Constraints => EvaluationValue::Constraints(&e.constraints),
            EvaluationCell::Feasible => EvaluationValue::Flag(e.feasible),
            EvaluationCell::Violation => EvaluationValue::Number(e.violation),
            EvaluationCell::Counts => EvaluationValue::Wholes(&e.counts),
            EvaluationCell::EndpointErrorQ99 => EvaluationValue::Figure(e.endpoint_error_q99),
            EvaluationCell::TorquePeakMax => EvaluationValue::Figure(e.torque_peak_max),
        }
    }

    /// Sets the field in `e` from its JSON value (as [`get`](Self::get) writes it).
    fn set(self, e: &mut Evaluation, v: serde_json::Value) -> Result<(), serde_json::Error> {
        use serde_json::from_value as read;
        match self {
            EvaluationCell::Evaluation => e.index = read(v)?,
            EvaluationCell::Parameters => e.x = read(v)?,
            EvaluationCell::Objective => e.objective = read(v)?,
            EvaluationCell::Terms => e.terms = read(v)?,
            EvaluationCell::Constraints => e.constraints = read(v)?,
            EvaluationCell::Feasible => e.feasible = read(v)?,
            EvaluationCell::Violation => e.violation = read(v)?,
            EvaluationCell::Counts => e.counts = read(v)?,
            EvaluationCell::EndpointErrorQ99 => e.endpoint_error_q99 = read(v)?,
            EvaluationCell::TorquePeakMax => e.torque_peak_max = read(v)?,
        }
        Ok(())
    }
}

/// One field of an evaluation: its name in tune.json's evaluations, its name in the
/// journal, its unit (empty for a count, a flag or a dimensionless figure) and what it
/// holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvaluationField {
    /// The name in tune.json's evaluations ([`EvaluationJson`]; docs/columns.md).
    pub name: &'static str,
    /// The name in the journal: four differ from tune.json's (`index`, `x` and the two
    /// figures without their unit suffix), kept so that the journal of an interrupted tune
    /// made by an earlier build still resumes.
    pub journal: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// What it holds.
    pub cell: EvaluationCell,
}

/// The fields of an evaluation, in the journal line's order.
pub const EVALUATION_FIELDS: [EvaluationField; 10] = {
    const fn field(
        name: &'static str,
        journal: &'static str,
        unit: &'static str,
        cell: EvaluationCell,
    ) -> EvaluationField {
        EvaluationField {
            name,
            journal,
            unit,
            cell,
        }
    }
    use EvaluationCell as C;
    [
        field("evaluation", "index", "", C::Evaluation),
        field("parameters", "x", "each parameter's", C::Parameters),
        field("objective", "objective", "", C::Objective),
        field("terms", "terms", "the term's metric", C::Terms),
        field(
            "constraints",
            "constraints",
            "the constraint's",
            C::Constraints,
        ),
        field("feasible", "feasible", "", C::Feasible),
        field("violation", "violation", "", C::Violation),
        field("counts", "counts", "", C::Counts),
        field(
            "endpoint_error_q99_m",
            "endpoint_error_q99",
            "m",
            C::EndpointErrorQ99,
        ),
        field(
            "torque_peak_max_nm",
            "torque_peak_max",
            "N·m",
            C::TorquePeakMax,
        ),
    ]
};

/// The journal's line of evaluation `e`: a JSON object of [`EVALUATION_FIELDS`] by their
/// journal names, in order, compact, without its line break.
pub fn journal_line(e: &Evaluation) -> String {
    let mut line = String::from("{");
    for (k, f) in EVALUATION_FIELDS.iter().enumerate() {
        if k > 0 {
            line.push(',');
        }
        line.push('"');
        line.push_str(f.journal);
        line.push_str("\":");
        line.push_str(
            &serde_json::to_string(&f.cell.get(e)).expect("an evaluation's field serializes"),
        );
    }
    line.push('}');
    line
}

/// Why a journal line does not read as an evaluation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JournalLineError {
    /// The line is not a JSON object.
    NotAnObject(String),
    /// A field is missing.
    Missing(&'static str),
    /// A field holds a value of the wrong type.
    Field {
        /// The field's journal name.
        field: &'static str,
        /// What serde said.
        message: String,
    },
}

impl std::fmt::Display for JournalLineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JournalLineError::NotAnObject(m) => write!(f, "not a JSON object: {m}"),
            JournalLineError::Missing(k) => write!(f, "no field `{k}`"),
            JournalLineError::Field { field, message } => write!(f, "field `{field}`: {message}"),
        }
    }
}

impl std::error::Error for JournalLineError {}

/// Reads a journal line ([`journal_line`]'s text, without its line break) back into the
/// evaluation; fields the table does not have are ignored.
pub fn parse_journal_line(line: &str) -> Result<Evaluation, JournalLineError> {
    let mut map: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(line).map_err(|e| JournalLineError::NotAnObject(e.to_string()))?;
    let mut e = Evaluation {
        index: 0,
        x: Vec::new(),
        objective: None,
        terms: Vec::new(),
        constraints: Vec::new(),
        feasible: false,
        violation: 0.0,
        counts: Vec::new(),
        endpoint_error_q99: None,
        torque_peak_max: None,
    };
    for f in &EVALUATION_FIELDS {
        let v = map
            .remove(f.journal)
            .ok_or(JournalLineError::Missing(f.journal))?;
        f.cell
            .set(&mut e, v)
            .map_err(|err| JournalLineError::Field {
                field: f.journal,
                message: err.to_string(),
            })?;
    }
    Ok(e)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn evaluation() -> Evaluation {
        Evaluation {
            index: 3,
            x: vec![401.5, 0.1 + 0.2],
            objective: None,
            terms: vec![Some(1.0e-3), None],
            constraints: vec![ConstraintValue {
                name: "torque_peak_nm".into(),
                value: Some(61.25),
                bound: "≤ 60 N·m".into(),
                holds: false,
                violation: 0.020833333333333332,
            }],
            feasible: false,
            violation: 0.020833333333333332,
            counts: vec![3, 0, 1, 0, 0, 0, 0, 0, 0],
            endpoint_error_q99: Some(2.5e-4),
            torque_peak_max: None,
        }
    }

    /// The journal's line is the one the library's serde derive wrote before the fields
    /// were a table (so a journal of an earlier build resumes), and reads back whole.
    #[test]
    fn a_journal_line_is_the_derived_one_and_reads_back() {
        let e = evaluation();
        let line = journal_line(&e);
        assert_eq!(line, serde_json::to_string(&e).unwrap());
        assert_eq!(parse_journal_line(&line).unwrap(), e);
        // The derive's own reading agrees.
        assert_eq!(serde_json::from_str::<Evaluation>(&line).unwrap(), e);
        let mut first = EvaluationJson {
            constraints: Vec::new(),
            counts: BTreeMap::new(),
            endpoint_error_q99_m: None,
            evaluation: 0,
            feasible: false,
            objective: None,
            parameters: BTreeMap::new(),
            terms: Vec::new(),
            torque_peak_max_nm: None,
            violation: 0.0,
        };
        first.evaluation = 1;
        // tune.json's evaluations carry the table's names, and only them.
        let v = serde_json::to_value(&first).unwrap();
        let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut names: Vec<&str> = EVALUATION_FIELDS.iter().map(|f| f.name).collect();
        keys.sort_unstable();
        names.sort_unstable();
        assert_eq!(keys, names);
    }

    #[test]
    fn a_bad_journal_line_names_its_field() {
        let line = journal_line(&evaluation());
        assert_eq!(
            parse_journal_line(&line.replace("\"x\":", "\"y\":")),
            Err(JournalLineError::Missing("x"))
        );
        match parse_journal_line(&line.replace("\"feasible\":false", "\"feasible\":1")) {
            Err(JournalLineError::Field { field, .. }) => assert_eq!(field, "feasible"),
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            parse_journal_line("[1,2]"),
            Err(JournalLineError::NotAnObject(_))
        ));
        // A line cut short by an interruption does not read.
        assert!(parse_journal_line(&line[..line.len() - 1]).is_err());
    }
}
