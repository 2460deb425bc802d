//! `summary.json` of `armhand sweep` (a whole sweep or one shard) and of `armhand merge`:
//! the sweep's settings, the counts per outcome, the quantiles over the completed samples,
//! the samples to look at first, the files and the scenario, as typed serde structs built
//! from the library's [`SweepReport`] (like [`armhand::simulation::summary::RunSummary`] for a run).
//!
//! Fields are declared in the order the file has always had them (by name: the document
//! was once built as a `serde_json::Value`, whose maps sort their keys), so the bytes are
//! the ones written before the document was typed; the scenario, likewise, is kept as a
//! value with its keys sorted. Never NaN or infinity: a figure that is not finite is
//! `null` (serde_json writes a non-finite `f64` so).

use armhand::analysis::sweep::{Quantiles, SampleRow, Shard, Sweep, SweepReport};
use armhand::simulation::summary::{Program, PROGRAM};
use serde::Serialize;
use std::collections::BTreeMap;
use std::ops::Range;

/// Why the worst sample is the worst, when a run failed.
pub const WORST_FAILED: &str = "the first run (lowest index) that did not complete";
/// Why the worst sample is the worst, when none failed.
pub const WORST_COMPLETED: &str =
    "the completed sample with the largest endpoint error (no run failed)";
/// What the quantiles are over.
pub const QUANTILES_OVER: &str = "completed samples";
/// How a quantile is defined.
pub const QUANTILE_RULE: &str =
    "nearest rank: the smallest value with at least the fraction q of the values at or below it";

/// One uncertain parameter's value in a sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterValueJson {
    /// The parameter's scenario field (`hand.fingers[0].delta[0]`).
    pub name: String,
    /// Its value in the sample (the field's unit).
    pub value: f64,
}

/// What became of a sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleOutcomeJson<'a> {
    /// One line naming the part, finger or bound; empty for a completed run.
    pub detail: &'a str,
    /// The outcome's name (`completed`, `off-branch`, …).
    pub kind: &'static str,
    /// When the run ended, s; `null` for a skipped sample.
    pub t_s: Option<f64>,
}

/// A sample's metrics (the columns of samples.csv, by their names in docs/columns.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleMetricsJson {
    /// Endpoint error at the end, m.
    pub endpoint_error_final_m: f64,
    /// Largest endpoint error, m.
    pub endpoint_error_max_m: f64,
    /// RMS endpoint error, m.
    pub endpoint_error_rms_m: f64,
    /// Each finger's largest force error after the settle time, N.
    pub finger_force_error_max_settled_n: Vec<f64>,
    /// Largest force error, N.
    pub force_error_max_n: f64,
    /// Largest force error after the settle time, N; `null` if the run ended before it.
    pub force_error_max_settled_n: Option<f64>,
    /// Each joint's peak torque, N·m.
    pub torque_peak_nm: [f64; 2],
}

/// One sample (`first_failure`, `worst_failure`, `largest_endpoint_error`,
/// `largest_force_error_settled`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SampleJson<'a> {
    /// Its metrics, if the run recorded any sample.
    pub metrics: Option<SampleMetricsJson>,
    /// What became of it.
    pub outcome: SampleOutcomeJson<'a>,
    /// The value of each uncertain parameter, in declaration order.
    pub parameters: Vec<ParameterValueJson>,
    /// The sample index.
    pub sample: u64,
}

impl<'a> SampleJson<'a> {
    /// Row `row` of `sweep`.
    pub fn new(sweep: &Sweep, row: &'a SampleRow) -> SampleJson<'a> {
        SampleJson {
            metrics: row.metrics.as_ref().map(|m| SampleMetricsJson {
                endpoint_error_final_m: m.endpoint_error_final,
                endpoint_error_max_m: m.endpoint_error_max,
                endpoint_error_rms_m: m.endpoint_error_rms,
                finger_force_error_max_settled_n: m.finger_force_error_max_settled.clone(),
                force_error_max_n: m.force_error_max,
                force_error_max_settled_n: m.force_error_max_settled,
                torque_peak_nm: m.torque_peak,
            }),
            outcome: SampleOutcomeJson {
                detail: &row.detail,
                kind: row.kind.name(),
                t_s: row.t,
            },
            parameters: sweep
                .parameter_names()
                .into_iter()
                .zip(&row.values)
                .map(|(name, &value)| ParameterValueJson { name, value })
                .collect(),
            sample: row.index,
        }
    }
}

/// The sample to look at first ([`SweepReport::worst`]), with how to rerun it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WorstJson<'a> {
    /// The command that reruns it, from the folder `command_dir` names.
    pub command: String,
    /// Where `command` runs.
    pub command_dir: &'static str,
    /// Its metrics, if the run recorded any sample.
    pub metrics: Option<SampleMetricsJson>,
    /// What became of it.
    pub outcome: SampleOutcomeJson<'a>,
    /// The value of each uncertain parameter, in declaration order.
    pub parameters: Vec<ParameterValueJson>,
    /// The sample index.
    pub sample: u64,
    /// The file holding its scenario.
    pub scenario_file: &'static str,
    /// Why it is the worst ([`WORST_FAILED`] or [`WORST_COMPLETED`]).
    pub why: &'static str,
}

/// Five quantiles of a metric over the completed samples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct QuantilesJson {
    /// How many values.
    pub count: u64,
    /// The largest.
    pub max: f64,
    /// 50 %.
    pub median: f64,
    /// 95 %.
    pub p95: f64,
    /// 99 %.
    pub p99: f64,
}

impl From<Quantiles> for QuantilesJson {
    fn from(q: Quantiles) -> Self {
        QuantilesJson {
            count: q.count,
            max: q.max,
            median: q.median,
            p95: q.p95,
            p99: q.p99,
        }
    }
}

/// The quantiles of the headline metrics; each `null` when no sample completed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepQuantilesJson {
    /// Of `endpoint_error_max_m`.
    pub endpoint_error_max_m: Option<QuantilesJson>,
    /// Of `endpoint_error_rms_m`.
    pub endpoint_error_rms_m: Option<QuantilesJson>,
    /// Of `force_error_max_n`.
    pub force_error_max_n: Option<QuantilesJson>,
    /// Of `force_error_max_settled_n`.
    pub force_error_max_settled_n: Option<QuantilesJson>,
    /// What they are over ([`QUANTILES_OVER`]).
    pub over: &'static str,
    /// How a quantile is defined ([`QUANTILE_RULE`]).
    pub rule: &'static str,
}

/// A shard's part of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShardJson {
    /// One past its last sample index.
    pub end: u64,
    /// Its first sample index.
    pub first: u64,
    /// The shard's number, 1 … `n`.
    pub k: u64,
    /// How many shards.
    pub n: u64,
}

/// The sweep's settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepSettingsJson {
    /// The sweep's hash (16 hexadecimal digits): equal for equal settings.
    pub hash: String,
    /// The uncertainty set's grid levels.
    pub levels: usize,
    /// The sampling method's name.
    pub method: &'static str,
    /// The uncertain parameters, in declaration order.
    pub parameters: Vec<String>,
    /// The samples of the whole sweep.
    pub samples: u64,
    /// The sampling seed.
    pub seed: u64,
    /// The shard, `null` for a whole sweep (or a merge).
    pub shard: Option<ShardJson>,
}

/// `summary.json` of a sweep, shard or merge.
#[derive(Debug, Clone, Serialize)]
pub struct SweepSummaryJson<'a> {
    /// The samples per outcome by the outcome's name (zeros included), with `total`,
    /// `failed`, `unresolved` and `skipped`.
    pub counts: BTreeMap<&'static str, u64>,
    /// The files written, in order.
    pub files: Vec<&'a str>,
    /// The run that failed first (lowest index), if any did.
    pub first_failure: Option<SampleJson<'a>>,
    /// The completed sample with the largest endpoint error.
    pub largest_endpoint_error: Option<SampleJson<'a>>,
    /// The completed sample with the largest settled force error.
    pub largest_force_error_settled: Option<SampleJson<'a>>,
    /// The program that wrote it.
    pub program: Program,
    /// The headline metrics' quantiles.
    pub quantiles: SweepQuantilesJson,
    /// The base scenario, every field (keys sorted).
    pub scenario: serde_json::Value,
    /// The sweep's settings.
    pub sweep: SweepSettingsJson,
    /// The sample to look at first; `null` if every sample was skipped.
    pub worst: Option<WorstJson<'a>>,
    /// The most severe failed run, if any failed.
    pub worst_failure: Option<SampleJson<'a>>,
}

impl<'a> SweepSummaryJson<'a> {
    /// The summary of `sweep`'s `report` over samples `range` of `shard`, naming `files`;
    /// `rerun` is the command that reruns the worst sample (`armhand run worst.toml …`).
    pub fn new(
        sweep: &Sweep,
        shard: Shard,
        range: &Range<u64>,
        report: &'a SweepReport,
        files: &[&'a str],
        rerun: String,
    ) -> SweepSummaryJson<'a> {
        let spec = sweep.base().spec();
        let mut counts = BTreeMap::new();
        counts.insert("total", report.total);
        for (k, c) in &report.counts {
            counts.insert(k.name(), *c);
        }
        counts.insert("failed", report.failed());
        counts.insert("unresolved", report.unresolved());
        counts.insert("skipped", report.skipped());
        let sample = |r: &'a Option<SampleRow>| r.as_ref().map(|r| SampleJson::new(sweep, r));
        let q = |q: Option<Quantiles>| q.map(QuantilesJson::from);
        SweepSummaryJson {
            counts,
            files: files.to_vec(),
            first_failure: sample(&report.first_failure),
            largest_endpoint_error: sample(&report.worst_endpoint),
            largest_force_error_settled: sample(&report.worst_force),
            program: PROGRAM,
            quantiles: SweepQuantilesJson {
                endpoint_error_max_m: q(report.endpoint_error_max),
                endpoint_error_rms_m: q(report.endpoint_error_rms),
                force_error_max_n: q(report.force_error_max),
                force_error_max_settled_n: q(report.force_error_max_settled),
                over: QUANTILES_OVER,
                rule: QUANTILE_RULE,
            },
            scenario: serde_json::to_value(spec).expect("the scenario serializes"),
            sweep: SweepSettingsJson {
                hash: format!("{:016x}", sweep.hash()),
                levels: spec.uncertainty.levels,
                method: sweep.method_name(),
                parameters: sweep.parameter_names(),
                samples: sweep.len(),
                seed: sweep.seed(),
                shard: (!shard.is_whole()).then_some(ShardJson {
                    end: range.end,
                    first: range.start,
                    k: shard.k,
                    n: shard.n,
                }),
            },
            worst: report.worst().map(|w| {
                let s = SampleJson::new(sweep, w);
                WorstJson {
                    command: rerun,
                    command_dir: "the folder of this summary.json",
                    metrics: s.metrics,
                    outcome: s.outcome,
                    parameters: s.parameters,
                    sample: s.sample,
                    scenario_file: "worst.toml",
                    why: if w.kind.is_failure() {
                        WORST_FAILED
                    } else {
                        WORST_COMPLETED
                    },
                }
            }),
            worst_failure: sample(&report.worst_failure),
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
    use armhand::analysis::sweep::{Aggregate, OutcomeKind, SampleMetrics};
    use armhand::scenario::{Scenario, ScenarioSpec};

    fn row(index: u64, kind: OutcomeKind, error: f64) -> SampleRow {
        let completed = kind == OutcomeKind::Completed;
        SampleRow {
            index,
            values: vec![0.125, f64::NAN],
            kind,
            t: (kind != OutcomeKind::NonPhysical).then_some(1.5),
            detail: if completed { "" } else { "joint 1" }.to_string(),
            metrics: (kind != OutcomeKind::NonPhysical).then(|| SampleMetrics {
                endpoint_error_max: error,
                endpoint_error_rms: error / 2.0,
                endpoint_error_final: error / 4.0,
                force_error_max: 0.03,
                force_error_max_settled: completed.then_some(0.002),
                finger_force_error_max_settled: vec![0.002, f64::INFINITY],
                torque_peak: [12.25, 3.5],
            }),
        }
    }

    /// The document as the file was built before it was typed: through a
    /// `serde_json::Value`, whose maps sort their keys. Equal text means every struct's
    /// fields are declared in sorted order, at every depth, so the bytes did not change.
    #[test]
    fn fields_are_in_the_files_sorted_order() {
        let sweep = Sweep::new(
            Scenario::resolve(ScenarioSpec::default()).unwrap(),
            Some(8),
            7,
        )
        .unwrap();
        for (rows, shard) in [
            (
                vec![
                    row(3, OutcomeKind::Completed, 0.01),
                    row(4, OutcomeKind::Diverged, 0.5),
                    row(5, OutcomeKind::NonPhysical, 0.0),
                ],
                Shard::new(2, 2).unwrap(),
            ),
            (vec![row(0, OutcomeKind::Completed, 0.01)], Shard::WHOLE),
            (Vec::new(), Shard::WHOLE),
        ] {
            let mut agg = Aggregate::new();
            for r in &rows {
                agg.push(r);
            }
            let report = agg.finish();
            let range = shard.range(sweep.len());
            let doc = SweepSummaryJson::new(
                &sweep,
                shard,
                &range,
                &report,
                &["samples.csv", "summary.json"],
                "armhand run worst.toml --out worst".to_string(),
            );
            let text = doc.text();
            let value = serde_json::to_value(&doc).unwrap();
            assert_eq!(text, serde_json::to_string_pretty(&value).unwrap() + "\n");
            assert_eq!(value["counts"]["total"], rows.len() as u64);
            assert_eq!(value["sweep"]["shard"].is_null(), shard.is_whole());
            match rows.len() {
                3 => {
                    assert_eq!(value["worst"]["why"], WORST_FAILED);
                    assert_eq!(value["worst"]["sample"], 4);
                    assert_eq!(value["counts"]["failed"], 1);
                    assert_eq!(value["counts"]["skipped"], 1);
                    assert_eq!(value["sweep"]["shard"]["first"], range.start);
                    // Not finite: null, as JSON has no NaN.
                    assert!(value["worst"]["parameters"][1]["value"].is_null());
                }
                1 => assert_eq!(value["worst"]["why"], WORST_COMPLETED),
                _ => assert!(
                    value["worst"].is_null()
                        && value["quantiles"]["endpoint_error_max_m"].is_null()
                ),
            }
        }
    }
}
