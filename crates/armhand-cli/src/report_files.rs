//! What `armhand report` reads: a run folder (`run.csv`, `summary.json`) and, when given,
//! `check`'s, `compare`'s and a sweep's outputs, turned into the data the page shows.
//!
//! This is the ONE module that knows the files' column names and JSON keys. Each table
//! below maps what the page needs (its own fixed vocabulary, [`PageData`]) to the names a
//! file may use; a renamed column or key is one more entry in a table here, and nothing in
//! the page or in [`crate::report`] changes.

use crate::Failure;
use armhand::scenario::ScenarioSpec;
use armhand::OutcomeKind;
use base64::Engine as _;
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

// ---------------------------------------------------------------------------------------
// The mapping tables.

/// The names a file may give a `run.csv` column of the schema
/// ([`armhand_formats::run_csv::RunColumns`], whose name is the page's and the current
/// one): its name, and the name with its unit's suffix that earlier versions wrote
/// (`t_s`, `q1_rad`, `tau1_nm`, `F1_n`, `p1_kpa`, …).
fn accepted_run_names(column: &armhand_formats::run_csv::RunColumn) -> [String; 2] {
    let suffix = match column.unit {
        "N·m" => "nm".to_string(),
        unit => unit.to_lowercase(),
    };
    [column.name.clone(), format!("{}_{suffix}", column.name)]
}
/// The force reference's column (the page's name).
const FORCE_REFERENCE: &str = "F_ref";

/// `summary.json` of a run: where each thing the page needs is.
mod run_keys {
    pub const OUTCOME: &str = "outcome";
    pub const KIND: &str = "kind";
    pub const T: &[&str] = &["t", "t_s"];
    pub const MESSAGE: &str = "message";
    pub const PART: &str = "part";
    pub const FINGER: &str = "finger";
    pub const METRICS: &str = "metrics";
    pub const SCENARIO: &str = "scenario";
    pub const PROGRAM_VERSION: &[&str] = &["program", "version"];
    /// The metrics shown, in order: key, label, unit.
    pub const METRICS_SHOWN: &[(&str, &str, &str)] = &[
        ("samples", "samples recorded", ""),
        ("endpoint_error_max_m", "endpoint error, max", "m"),
        ("endpoint_error_max_t_s", "… at t", "s"),
        ("endpoint_error_rms_m", "endpoint error, RMS", "m"),
        ("endpoint_error_final_m", "endpoint error, final", "m"),
        ("torque_peak_nm", "peak torque τ1, τ2", "N·m"),
        ("force_error_max_n", "force error |F − r2|, max", "N"),
        (
            "force_error_max_settled_n",
            "force error |F − r2|, max after the settle time",
            "N",
        ),
        ("settle_time_s", "settle time", "s"),
    ];
}

/// `armhand check --json` (and the library's `CheckReport` serialized the same way).
mod check_keys {
    pub const LOOPS: &str = "loops";
    pub const NAME: &str = "name";
    pub const CONDITIONS: &str = "conditions";
    pub const ID: &str = "id";
    pub const TITLE: &str = "title";
    pub const FIGURE: &str = "figure";
    pub const UNIT: &str = "unit";
    pub const BOUND: &str = "bound";
    pub const HOLDS: &str = "holds";
    pub const COUNTS: &str = "counts";
    pub const METHOD: &str = "method";
    pub const ITEMS: &str = "items";
    pub const LABEL: &str = "label";
    pub const VALUE: &str = "value";
    pub const NOTE: &str = "note";
    pub const ALL_HOLD: &str = "all_hold";
    pub const ARM_CERTIFICATE: &str = "arm_certificate";
    pub const COVER: &str = "cover";
}

/// `compare.json` of a single comparison.
mod compare_keys {
    pub const ROWS: &str = "rows";
    pub const CONTROLLER: &str = "controller";
    pub const LOOP: &str = "loop";
    pub const LABEL: &str = "label";
    pub const OUTCOME: &str = "outcome";
    pub const MESSAGE: &str = "message";
    pub const KIND: &str = "kind";
    /// The figures shown, in order: key, column header, unit.
    pub const FIGURES: &[(&str, &str, &str)] = &[
        ("endpoint_error_max_m", "endpoint error max", "m"),
        ("endpoint_error_rms_m", "endpoint error RMS", "m"),
        ("torque_peak_nm", "peak torque τ1, τ2", "N·m"),
        ("force_error_max_n", "force error max", "N"),
        ("force_error_max_settled_n", "force error max, settled", "N"),
        ("force_error_rms_n", "force error RMS", "N"),
        ("pressure_peak_kpa", "peak pressure", "kPa"),
    ];
    /// `compare --sweep`'s JSON has this key; its rows have outcome counts and quantiles.
    pub const SWEEP: &str = "sweep";
    pub const COUNTS: &str = "counts";
    /// The quantile blocks of a sweep row: key, column header.
    pub const QUANTILES: &[(&str, &str)] = &[
        ("error_max", "error max over the samples"),
        ("error_rms", "error RMS over the samples"),
    ];
    pub const Q_FIGURE: &str = "figure";
    pub const Q_UNIT: &str = "unit";
    pub const Q_SHOWN: &[(&str, &str)] = &[("median", "median"), ("p95", "95 %"), ("max", "max")];
}

/// A sweep's `summary.json` and `samples.csv`.
mod sweep_keys {
    pub const SUMMARY: &str = "summary.json";
    pub const SAMPLES: &str = "samples.csv";
    pub const SWEEP: &str = "sweep";
    pub const METHOD: &str = "method";
    pub const SAMPLES_N: &str = "samples";
    pub const SEED: &str = "seed";
    pub const HASH: &str = "hash";
    pub const COUNTS: &str = "counts";
    pub const WORST: &str = "worst";
    pub const INDEX: &[&str] = &["index", "sample"];
    pub const WHY: &str = "why";
    pub const COMMAND: &str = "command";
    pub const OUTCOME: &str = "outcome";
    pub const KIND: &str = "kind";
    pub const T: &[&str] = &["t_s", "t"];
    pub const DETAIL: &str = "detail";
    pub const PARAMETERS: &str = "parameters";
    pub const NAME: &str = "name";
    pub const VALUE: &str = "value";
    /// `samples.csv`: the sample's number and its outcome.
    pub const COL_INDEX: &[&str] = &["index", "sample"];
    pub const COL_OUTCOME: &[&str] = &["outcome"];
    /// The histograms: accepted column names, title, unit.
    pub const HISTOGRAMS: &[(&[&str], &str, &str)] = &[
        (
            &["endpoint_error_max", "endpoint_error_max_m"],
            "endpoint error, max",
            "m",
        ),
        (
            &["endpoint_error_rms", "endpoint_error_rms_m"],
            "endpoint error, RMS",
            "m",
        ),
        (
            &["force_error_max", "force_error_max_n"],
            "force error, max",
            "N",
        ),
        (
            &["force_error_max_settled", "force_error_max_settled_n"],
            "force error, max after the settle time",
            "N",
        ),
    ];
}

/// The most rows the page holds: longer runs are shown at every `stride`-th sample (the
/// last always), which keeps the default run's page under 2 MB.
pub const MAX_ROWS: usize = 6001;

// ---------------------------------------------------------------------------------------
// What the page gets.

/// Everything the page shows, in the page's own vocabulary.
#[derive(Debug, Clone, Serialize)]
pub struct PageData {
    /// The program version that wrote the run.
    pub version: String,
    /// The scenario's name.
    pub name: String,
    /// Link lengths l1, l2, m.
    pub links: [f64; 2],
    /// The scenario's horizon, s.
    pub horizon: f64,
    /// The settle time, s.
    pub settle_time: f64,
    /// The fingers' names.
    pub fingers: Vec<String>,
    /// Rows of `run.csv`.
    pub rows_in_file: usize,
    /// Every `stride`-th row is on the page (and the last).
    pub stride: usize,
    /// Rows on the page.
    pub rows: usize,
    /// The signals: page name → base64 of little-endian f64, one per row on the page.
    pub columns: Vec<Column>,
    /// How the run ended.
    pub outcome: OutcomeData,
    /// The run's metrics as label, value, unit.
    pub metrics: Vec<(String, String, String)>,
    /// Every scenario field.
    pub scenario: Vec<Field>,
    /// `check`'s table, when provided.
    pub check: Option<CheckData>,
    /// `compare`'s rows (and curves), when provided.
    pub compare: Option<CompareData>,
    /// A sweep's histograms and worst sample, when provided.
    pub sweep: Option<SweepData>,
    /// The fingers' force–pressure loop (`hysteresis.svg`, base64), for a run whose fingers
    /// are hysteretic.
    pub hysteresis_svg: Option<String>,
}

/// One signal.
#[derive(Debug, Clone, Serialize)]
pub struct Column {
    /// The page's name (`t`, `x`, `F1`, …).
    pub name: String,
    /// The column's name in `run.csv`.
    pub file_name: String,
    /// base64 of the values as little-endian f64.
    pub data: String,
}

/// How the run ended.
#[derive(Debug, Clone, Serialize)]
pub struct OutcomeData {
    /// `completed`, `diverged`, …
    pub kind: String,
    /// Whether it reached its horizon.
    pub completed: bool,
    /// The end time, s.
    pub t: f64,
    /// The message (`summary.json`'s).
    pub message: String,
    /// The part (`arm`, `finger 2 (index)`), if one is named.
    pub part: Option<String>,
}

/// One scenario field.
#[derive(Debug, Clone, Serialize)]
pub struct Field {
    /// Its path, e.g. `arm.kp`, `hand.fingers[1].gains`.
    pub path: String,
    /// Its value in the run.
    pub value: String,
    /// The reference scenario's value (`None` where it has no such field).
    pub default: Option<String>,
    /// Whether it differs from the reference scenario.
    pub changed: bool,
}

/// `check`'s report.
#[derive(Debug, Clone, Serialize)]
pub struct CheckData {
    /// Where it came from (`check.json`, or computed by `--check`).
    pub source: String,
    /// Whether every counting condition holds.
    pub all_hold: bool,
    /// The arm, then each finger.
    pub loops: Vec<CheckLoop>,
    /// The cover of `check --certify-box`, when the check made one.
    pub cover: Option<CoverData>,
}

/// The cover of `check --certify-box` on the page: its shares, its cells and its figure.
#[derive(Debug, Clone, Serialize)]
pub struct CoverData {
    /// Each share of the box's physical part: what, and the percentage as text.
    pub shares: Vec<(String, String)>,
    /// The work: SDPs, vertex runs.
    pub work: String,
    /// The cells, largest first.
    pub cells: Vec<CoverRow>,
    /// The figure (`check --plot`'s `cover.svg`, drawn for the run's scenario), base64.
    pub svg: Option<String>,
}

/// One cell of the cover.
#[derive(Debug, Clone, Serialize)]
pub struct CoverRow {
    /// Its share of the physical part, as text.
    pub share: String,
    /// How many times it was halved.
    pub splits: usize,
    /// `certified`, `bound-fails`, … (the JSON's).
    pub status: String,
    /// Its bound `U` on `Q`, its margin, its region proof's cells: text, `—` where none.
    pub upper_bound: String,
    /// `min(1 − U, region margin)`.
    pub margin: String,
    /// The region proof's cells.
    pub region_cells: usize,
    /// Why not, in words (empty when certified).
    pub why_not: String,
}

/// One loop of `check`.
#[derive(Debug, Clone, Serialize)]
pub struct CheckLoop {
    /// `arm`, `finger 1 (thumb)`.
    pub name: String,
    /// Its conditions.
    pub conditions: Vec<CheckCondition>,
}

/// One condition.
#[derive(Debug, Clone, Serialize)]
pub struct CheckCondition {
    /// Its identifier.
    pub id: String,
    /// One line in the paper's notation.
    pub title: String,
    /// The figure with its unit, or `—`.
    pub figure: String,
    /// The bound.
    pub bound: String,
    /// Whether it holds.
    pub holds: bool,
    /// Whether it is part of the verdict.
    pub counts: bool,
    /// How it is computed.
    pub method: String,
    /// What it means (`armhand check --explain`).
    pub explain: String,
    /// The figures behind it, as text.
    pub items: Vec<String>,
}

/// `compare`'s rows and, when computed, their curves.
#[derive(Debug, Clone, Serialize)]
pub struct CompareData {
    /// Where it came from.
    pub source: String,
    /// Column headers (with units) of the figures.
    pub headers: Vec<String>,
    /// One per controller.
    pub rows: Vec<CompareRow>,
    /// The curves, when computed (`--compare`).
    pub curves: Option<CompareCurves>,
}

/// One controller.
#[derive(Debug, Clone, Serialize)]
pub struct CompareRow {
    /// The controller's identifier.
    pub controller: String,
    /// Its label.
    pub label: String,
    /// `arm` or `hand`.
    pub part: String,
    /// Its outcome kind.
    pub outcome_kind: String,
    /// Its outcome's message.
    pub outcome: String,
    /// Its figures, as text (`—` where none), in the order of `headers`.
    pub figures: Vec<String>,
}

/// Curves of compare's rows on the page's time base.
#[derive(Debug, Clone, Serialize)]
pub struct CompareCurves {
    /// Time, base64 f64.
    pub t: String,
    /// This run's largest force error over the fingers, `|F_i − F_ref|`, on the same
    /// time base (base64 f64).
    pub run_force_error: String,
    /// This run's endpoint error on the same time base.
    pub run_e_xy: String,
    /// One per row: label, part, values (base64 f64, up to the row's end).
    pub rows: Vec<(String, String, String)>,
}

/// A sweep's figures.
#[derive(Debug, Clone, Serialize)]
pub struct SweepData {
    /// The sweep folder.
    pub source: String,
    /// Sampling method, sample count, seed, hash.
    pub method: String,
    /// Samples.
    pub samples: u64,
    /// Base seed.
    pub seed: u64,
    /// The sweep's hash.
    pub hash: String,
    /// Outcome counts (non-zero), name and count.
    pub counts: Vec<(String, u64)>,
    /// Per histogram: title, unit, values over completed samples.
    pub histograms: Vec<(String, String, Vec<f64>)>,
    /// The worst sample.
    pub worst: Option<WorstData>,
}

/// The worst sample of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct WorstData {
    /// Its index.
    pub index: u64,
    /// Why it is the worst.
    pub why: String,
    /// The command that reruns it.
    pub command: String,
    /// Its outcome.
    pub outcome: String,
    /// Its parameters as `name = value`.
    pub parameters: Vec<String>,
}

// ---------------------------------------------------------------------------------------
// Reading.

fn bad(m: String) -> Failure {
    Failure::BadInput(m)
}

/// Reads a file of a folder as text: the folder must be one, the file a regular file of at
/// most [`crate::output::MAX_DATA_BYTES`] (a FIFO or a device is refused unread), UTF-8
/// text; a missing one is bad input naming it.
pub fn read_text(dir: &Path, name: &str) -> Result<String, Failure> {
    folder(dir)?;
    let p = dir.join(name);
    if std::fs::symlink_metadata(&p).is_err() {
        return Err(bad(format!(
            "{}: no such file (`armhand report` takes a folder written by `armhand run`)",
            p.display()
        )));
    }
    crate::output::read_text(&p, name, crate::output::MAX_DATA_BYTES)
}

/// `dir` is a folder (bad input naming it otherwise).
pub fn folder(dir: &Path) -> Result<(), Failure> {
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(bad(format!(
            "{}: not a folder (`armhand report` takes the folder `armhand run` wrote)",
            dir.display()
        ))),
        Err(e) => Err(bad(format!("{}: {e}", dir.display()))),
    }
}

fn get<'a>(v: &'a Value, keys: &[&str]) -> Option<&'a Value> {
    keys.iter().find_map(|k| v.get(*k))
}

fn path<'a>(v: &'a Value, keys: &[&str]) -> Option<&'a Value> {
    keys.iter().try_fold(v, |v, k| v.get(*k))
}

fn text(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => "—".into(),
        Some(Value::String(s)) => s.clone(),
        Some(v) => short(v),
    }
}

/// A JSON value as one short line: arrays of numbers as `[a, b]`.
fn short(v: &Value) -> String {
    match v {
        Value::Array(a) => format!("[{}]", a.iter().map(short).collect::<Vec<_>>().join(", ")),
        Value::String(s) => format!("\"{s}\""),
        Value::Number(n) => n.to_string(),
        other => other.to_string(),
    }
}

fn b64(values: &[f64]) -> String {
    let mut bytes = Vec::with_capacity(values.len() * 8);
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// The run's data for the page, from the texts of `run.csv` and `summary.json`.
///
/// `dir` is the folder they were read from: every message names the file by its path in it
/// (`out/summary.json: not valid JSON`); `None` names them alone (`run --report`, whose
/// files are being written).
pub fn run_page(
    csv_text: &str,
    summary_text: &str,
    dir: Option<&Path>,
) -> Result<PageData, Failure> {
    let (csv_name, summary_name) = (in_dir(dir, "run.csv"), in_dir(dir, "summary.json"));
    let summary: Value = serde_json::from_str(summary_text)
        .map_err(|e| bad(format!("{summary_name}: not valid JSON: {e}")))?;
    let scenario = summary
        .get(run_keys::SCENARIO)
        .ok_or_else(|| bad(format!("{summary_name}: no `scenario`")))?;
    let spec: ScenarioSpec = serde_json::from_value(scenario.clone())
        .map_err(|e| bad(format!("{summary_name}: `scenario`: {e}")))?;
    let fingers: Vec<String> = spec.hand.fingers.iter().map(|f| f.name.clone()).collect();

    // run.csv: the header mapped to the page's names, then the rows.
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(csv_text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| bad(format!("{csv_name}: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let find = |accepted: &[&str]| -> Result<usize, Failure> {
        accepted
            .iter()
            .find_map(|a| header.iter().position(|h| h == a))
            .ok_or_else(|| {
                bad(format!(
                    "{csv_name}: no column `{}` (accepted names: {}; the header is `{}`)",
                    accepted[0],
                    accepted.join(", "),
                    header.join(",")
                ))
            })
    };
    let mut wanted: Vec<(String, usize)> = Vec::new();
    for col in armhand_formats::run_csv::RunColumns::new(fingers.len()).columns() {
        let accepted = accepted_run_names(col);
        let accepted: Vec<&str> = accepted.iter().map(String::as_str).collect();
        wanted.push((col.name.clone(), find(&accepted)?));
    }
    let mut values: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    for (line, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| bad(format!("{csv_name}: {e}")))?;
        for (slot, (name, col)) in values.iter_mut().zip(&wanted) {
            let cell = rec.get(*col).unwrap_or("");
            let v: f64 = cell.parse().map_err(|_| {
                bad(format!(
                    "{csv_name} line {}: column `{}` = `{cell}`: not a number",
                    line + 2,
                    header[*col]
                ))
            })?;
            if !v.is_finite() {
                return Err(bad(format!(
                    "{csv_name} line {}: column `{name}` = {cell}: must be finite",
                    line + 2
                )));
            }
            slot.push(v);
        }
    }
    // A run that ended before its first sample has no rows: the page shows its outcome.
    let n = values.first().map_or(0, Vec::len);
    let stride = n.saturating_sub(1).div_ceil(MAX_ROWS - 1).max(1);
    let keep: Vec<usize> = (0..n).filter(|k| k % stride == 0 || k + 1 == n).collect();
    let columns = wanted
        .iter()
        .zip(&values)
        .map(|((name, col), v)| Column {
            name: name.clone(),
            file_name: header[*col].clone(),
            data: b64(&keep.iter().map(|&k| v[k]).collect::<Vec<_>>()),
        })
        .collect();

    // summary.json: outcome, metrics, scenario.
    let o = summary
        .get(run_keys::OUTCOME)
        .ok_or_else(|| bad(format!("{summary_name}: no `outcome`")))?;
    let kind = text(o.get(run_keys::KIND));
    let part = match (o.get(run_keys::PART), o.get(run_keys::FINGER)) {
        (Some(Value::String(p)), _) => Some(p.clone()),
        (_, Some(Value::Number(f))) => {
            let i = f.as_u64().unwrap_or(0) as usize;
            Some(match fingers.get(i.wrapping_sub(1)) {
                Some(name) => format!("finger {i} ({name})"),
                None => format!("finger {i}"),
            })
        }
        _ => None,
    };
    let outcome = OutcomeData {
        completed: kind == OutcomeKind::Completed.name(),
        kind,
        t: get(o, run_keys::T).and_then(Value::as_f64).unwrap_or(0.0),
        message: text(o.get(run_keys::MESSAGE)),
        part,
    };
    let m = summary.get(run_keys::METRICS);
    let metrics = run_keys::METRICS_SHOWN
        .iter()
        .filter_map(|(key, label, unit)| {
            m.and_then(|m| m.get(*key))
                .map(|v| (label.to_string(), text(Some(v)), unit.to_string()))
        })
        .collect();
    let version = text(path(&summary, run_keys::PROGRAM_VERSION));

    Ok(PageData {
        version,
        name: spec.name.clone(),
        links: [spec.arm.l1, spec.arm.l2],
        horizon: spec.simulation.horizon,
        settle_time: spec.simulation.settle_time,
        fingers,
        rows_in_file: n,
        stride,
        rows: keep.len(),
        columns,
        outcome,
        metrics,
        scenario: scenario_fields(scenario),
        check: None,
        compare: None,
        sweep: None,
        hysteresis_svg: None,
    })
}

/// The page's copy of a hysteresis figure's SVG text (base64: the page shows it as an image,
/// so nothing in the file can act as markup or script on the page).
pub fn hysteresis_image(svg: &str) -> String {
    base64::engine::general_purpose::STANDARD.encode(svg.as_bytes())
}

/// `hysteresis.svg` of a run folder, if the run drew one (its fingers are hysteretic).
pub fn hysteresis_file(dir: &Path) -> Result<Option<String>, Failure> {
    const NAME: &str = "hysteresis.svg";
    if std::fs::symlink_metadata(dir.join(NAME)).is_err() {
        return Ok(None);
    }
    Ok(Some(hysteresis_image(&read_text(dir, NAME)?)))
}

/// The scenario's scenario spec, from `summary.json` (for `--check` and `--compare`).
pub fn run_spec(summary_text: &str, dir: Option<&Path>) -> Result<ScenarioSpec, Failure> {
    let summary_name = in_dir(dir, "summary.json");
    let summary: Value = serde_json::from_str(summary_text)
        .map_err(|e| bad(format!("{summary_name}: not valid JSON: {e}")))?;
    let scenario = summary
        .get(run_keys::SCENARIO)
        .ok_or_else(|| bad(format!("{summary_name}: no `scenario`")))?;
    serde_json::from_value(scenario.clone())
        .map_err(|e| bad(format!("{summary_name}: `scenario`: {e}")))
}

/// `name` in `dir` as a message names it (`out/run.csv`), or `name` alone.
fn in_dir(dir: Option<&Path>, name: &str) -> String {
    dir.map_or_else(|| name.to_string(), |d| d.join(name).display().to_string())
}

/// Every field of a scenario with the reference scenario's value beside it.
fn scenario_fields(scenario: &Value) -> Vec<Field> {
    let reference = serde_json::to_value(ScenarioSpec::default()).expect("the spec serializes");
    let mut ours = Vec::new();
    flatten("", scenario, &mut ours);
    let mut theirs = Vec::new();
    flatten("", &reference, &mut theirs);
    ours.into_iter()
        .map(|(path, v)| {
            let d = theirs.iter().find(|(p, _)| *p == path).map(|(_, d)| d);
            Field {
                changed: d != Some(&v),
                value: text(Some(&v)),
                default: d.map(|d| text(Some(d))),
                path,
            }
        })
        .collect()
}

/// Leaves of a JSON tree: objects and arrays of objects are descended into, arrays of
/// plain values are one leaf.
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Object(m) => {
            for (k, v) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&p, v, out);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_object()) => {
            for (i, v) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), v, out);
            }
        }
        _ => out.push((prefix.to_string(), v.clone())),
    }
}

fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.3e}")
    }
}

/// `check`'s report for the page, from its JSON (`armhand check --json`).
pub fn check_data(report: &Value, source: &str) -> Result<CheckData, Failure> {
    use check_keys as k;
    let loops = report
        .get(k::LOOPS)
        .and_then(Value::as_array)
        .ok_or_else(|| bad(format!("{source}: no `{}`", k::LOOPS)))?;
    let loops = loops
        .iter()
        .map(|l| CheckLoop {
            name: text(l.get(k::NAME)),
            conditions: l
                .get(k::CONDITIONS)
                .and_then(Value::as_array)
                .map(|cs| {
                    cs.iter()
                        .map(|c| {
                            let id = text(c.get(k::ID));
                            let unit = c.get(k::UNIT).and_then(Value::as_str).unwrap_or("");
                            let figure = match c.get(k::FIGURE).and_then(Value::as_f64) {
                                Some(v) if unit.is_empty() => fmt_num(v),
                                Some(v) => format!("{} {unit}", fmt_num(v)),
                                None => "—".into(),
                            };
                            CheckCondition {
                                explain: armhand::analysis::check::explain(&id)
                                    .unwrap_or("")
                                    .to_string(),
                                id,
                                title: text(c.get(k::TITLE)),
                                figure,
                                bound: text(c.get(k::BOUND)),
                                holds: c.get(k::HOLDS).and_then(Value::as_bool).unwrap_or(false),
                                counts: c.get(k::COUNTS).and_then(Value::as_bool).unwrap_or(true),
                                method: text(c.get(k::METHOD)),
                                items: c
                                    .get(k::ITEMS)
                                    .and_then(Value::as_array)
                                    .map(|items| {
                                        items
                                            .iter()
                                            .map(|it| {
                                                let mark =
                                                    match it.get(k::HOLDS).and_then(Value::as_bool)
                                                    {
                                                        Some(true) => " ✓",
                                                        Some(false) => " ✗",
                                                        None => "",
                                                    };
                                                let value = it
                                                    .get(k::VALUE)
                                                    .and_then(Value::as_f64)
                                                    .map_or("—".into(), fmt_num);
                                                let note = it
                                                    .get(k::NOTE)
                                                    .and_then(Value::as_str)
                                                    .map_or(String::new(), |n| format!(" — {n}"));
                                                format!(
                                                    "{}: {value}{mark}{note}",
                                                    text(it.get(k::LABEL))
                                                )
                                            })
                                            .collect()
                                    })
                                    .unwrap_or_default(),
                            }
                        })
                        .collect()
                })
                .unwrap_or_default(),
        })
        .collect();
    let cover = cover_of(report, source)?.map(|c| cover_data(&c));
    Ok(CheckData {
        source: source.to_string(),
        cover,
        all_hold: report
            .get(k::ALL_HOLD)
            .and_then(Value::as_bool)
            .unwrap_or(false),
        loops,
    })
}

/// The cover of `check --certify-box` in a check's JSON (`arm_certificate.cover`), if it has
/// one.
pub fn cover_of(
    report: &Value,
    source: &str,
) -> Result<Option<armhand::analysis::check::cover::Cover>, Failure> {
    use check_keys as k;
    match path(report, &[k::ARM_CERTIFICATE, k::COVER]) {
        None | Some(Value::Null) => Ok(None),
        Some(c) => serde_json::from_value(c.clone()).map(Some).map_err(|e| {
            bad(format!(
                "{source}: `{}.{}`: {e}",
                k::ARM_CERTIFICATE,
                k::COVER
            ))
        }),
    }
}

/// The cover's shares and cells for the page (its figure is drawn apart, from the scenario).
fn cover_data(c: &armhand::analysis::check::cover::Cover) -> CoverData {
    let pc = |x: f64| format!("{:.1} %", 100.0 * x);
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
    CoverData {
        shares: vec![
            ("certified".into(), pc(c.certified_share)),
            ("in cells not certified".into(), pc(c.failed_share)),
            (
                "of them, holding an arm whose own U ≥ 1".into(),
                pc(c.failed_at_an_arm_share),
            ),
            ("not done (the budget)".into(), pc(c.not_done_share)),
            ("between the cells and the boundary".into(), pc(c.gap_share)),
            (
                format!(
                    "too close to singular (λ_min(M̃) < {:.3e} kg·m²)",
                    c.resolved_inertia
                ),
                pc(c.singular_share),
            ),
            (
                "certified, of the arms the proof resolves".into(),
                pc(c.certified_share_of_resolved),
            ),
            (
                "the physical part, of the δ box".into(),
                pc(c.physical_share_of_box),
            ),
        ],
        work: format!(
            "{} cells, {} SDPs, vertex runs {} made, {} reused",
            c.cells.len(),
            c.sdps,
            c.runs_made,
            c.runs_reused
        ),
        cells: c
            .cells
            .iter()
            .map(|cell| CoverRow {
                share: pc(cell.share),
                splits: cell.splits,
                status: serde_json::to_value(cell.status)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default(),
                upper_bound: opt(cell.upper_bound),
                margin: opt(cell.margin),
                region_cells: cell.region_cells,
                why_not: cell.why_not.clone().unwrap_or_default(),
            })
            .collect(),
        svg: None,
    }
}

/// The page's copy of the cover's figure (base64, shown as an image like the hysteresis').
pub fn cover_image(svg: &str) -> String {
    hysteresis_image(svg)
}

/// `compare`'s rows for the page, from `compare.json`.
pub fn compare_data(json: &Value, source: &str) -> Result<CompareData, Failure> {
    use compare_keys as k;
    let rows = json
        .get(k::ROWS)
        .and_then(Value::as_array)
        .ok_or_else(|| bad(format!("{source}: no `{}`", k::ROWS)))?;
    if json.get(k::SWEEP).is_some() {
        return Ok(compare_sweep_data(rows, source));
    }
    let rows = rows
        .iter()
        .map(|r| CompareRow {
            controller: text(r.get(k::CONTROLLER)),
            label: text(r.get(k::LABEL)),
            part: text(r.get(k::LOOP)),
            outcome_kind: text(r.get(k::OUTCOME).and_then(|o| o.get(k::KIND))),
            outcome: text(r.get(k::OUTCOME).and_then(|o| o.get(k::MESSAGE))),
            figures: k::FIGURES
                .iter()
                .map(|(key, _, _)| match r.get(*key) {
                    Some(Value::Number(n)) => {
                        n.as_f64().map_or("—".into(), |v| format!("{v:.4e}"))
                    }
                    Some(Value::Array(a)) => a
                        .iter()
                        .map(|v| v.as_f64().map_or("—".into(), |v| format!("{v:.4e}")))
                        .collect::<Vec<_>>()
                        .join(", "),
                    _ => "—".into(),
                })
                .collect(),
        })
        .collect();
    Ok(CompareData {
        source: source.to_string(),
        headers: k::FIGURES
            .iter()
            .map(|(_, h, u)| format!("{h} ({u})"))
            .collect(),
        rows,
        curves: None,
    })
}

/// `compare --sweep`'s rows: outcome counts and the quantiles of each row's loop's errors.
fn compare_sweep_data(rows: &[Value], source: &str) -> CompareData {
    use compare_keys as k;
    let rows = rows
        .iter()
        .map(|r| {
            let counts = r
                .get(k::COUNTS)
                .and_then(Value::as_object)
                .map(|m| {
                    m.iter()
                        .map(|(name, c)| format!("{name} {}", text(Some(c))))
                        .collect::<Vec<_>>()
                        .join(" · ")
                })
                .unwrap_or_else(|| "—".into());
            let figures = k::QUANTILES
                .iter()
                .map(|(key, _)| match r.get(*key).filter(|q| !q.is_null()) {
                    Some(q) => {
                        let unit = q.get(k::Q_UNIT).and_then(Value::as_str).unwrap_or("");
                        let cells: Vec<String> = k::Q_SHOWN
                            .iter()
                            .map(|(qk, ql)| {
                                let v = q.get(*qk).and_then(Value::as_f64);
                                format!("{ql} {}", v.map_or("—".into(), |v| format!("{v:.4e}")))
                            })
                            .collect();
                        format!("{}: {} {unit}", text(q.get(k::Q_FIGURE)), cells.join(", "))
                    }
                    None => "—".into(),
                })
                .collect();
            CompareRow {
                controller: text(r.get(k::CONTROLLER)),
                label: text(r.get(k::LABEL)),
                part: text(r.get(k::LOOP)),
                outcome_kind: "sweep".into(),
                outcome: counts,
                figures,
            }
        })
        .collect();
    CompareData {
        source: format!(
            "{source} (over a sweep: outcome counts and quantiles over the completed samples)"
        ),
        headers: k::QUANTILES.iter().map(|(_, h)| h.to_string()).collect(),
        rows,
        curves: None,
    }
}

/// One row's curve of `report --compare` (`crate::report`'s overlay of compare's rows).
#[derive(Debug, Clone)]
pub struct OverlayCurve {
    /// The controller's label.
    pub label: String,
    /// `arm` or `hand`.
    pub part: String,
    /// Time at every sample, s.
    pub t: Vec<f64>,
    /// The endpoint error (m, an arm row) or the largest force error (N, a hand row).
    pub y: Vec<f64>,
}

/// Compare's curves on the page's time base. `rows` are the rows' curves at
/// every sample of each row's own run, on the scenario's grid `t_k = k h`; the page takes
/// each of its times from it by sample index, up to the row's end (the page
/// leaves the rest empty). This run's curves
/// beside them: its endpoint error, and its largest force error over the fingers
/// `max_i |F_i − F_ref|`, the quantity compare's hand rows show.
pub fn compare_curves(page: &PageData, rows: &[OverlayCurve]) -> CompareCurves {
    let t = column(page, "t").unwrap_or_default();
    let e_xy = column(page, "e_xy").unwrap_or_default();
    let f_ref = column(page, FORCE_REFERENCE).unwrap_or_default();
    let forces: Vec<Vec<f64>> = (1..=page.fingers.len())
        .filter_map(|i| column(page, &format!("F{i}")))
        .collect();
    let force_error: Vec<f64> = (0..t.len())
        .map(|k| {
            forces
                .iter()
                .map(|f| (f[k] - f_ref[k]).abs())
                .fold(0.0, f64::max)
        })
        .collect();
    let curves = rows
        .iter()
        .map(|r| {
            let (rt, y) = (&r.t, &r.y);
            let h = if rt.len() > 1 { rt[1] - rt[0] } else { 1.0 };
            // The page's times increase: those within the row's run are a prefix.
            let vals: Vec<f64> = t
                .iter()
                .map(|&tp| (tp / h).round())
                .take_while(|&k| k >= 0.0 && (k as usize) < y.len())
                .map(|k| y[k as usize])
                .collect();
            (r.label.clone(), r.part.clone(), b64(&vals))
        })
        .collect();
    CompareCurves {
        t: b64(&t),
        run_force_error: b64(&force_error),
        run_e_xy: b64(&e_xy),
        rows: curves,
    }
}

/// The page's values of column `name` (decoded back from the page data).
pub fn column(page: &PageData, name: &str) -> Option<Vec<f64>> {
    let c = page.columns.iter().find(|c| c.name == name)?;
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(&c.data)
        .ok()?;
    Some(
        bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect(),
    )
}

/// A sweep's histograms and worst sample, from its folder.
pub fn sweep_data(dir: &Path) -> Result<SweepData, Failure> {
    use sweep_keys as k;
    let source = dir.display().to_string();
    let summary: Value = serde_json::from_str(&read_text(dir, k::SUMMARY)?)
        .map_err(|e| bad(format!("{source}/{}: not valid JSON: {e}", k::SUMMARY)))?;
    let sw = summary.get(k::SWEEP).ok_or_else(|| {
        bad(format!(
            "{source}/{}: no `{}` (is this a sweep's folder?)",
            k::SUMMARY,
            k::SWEEP
        ))
    })?;
    let counts = summary
        .get(k::COUNTS)
        .and_then(Value::as_object)
        .map(|m| {
            m.iter()
                .filter_map(|(name, c)| c.as_u64().filter(|&c| c > 0).map(|c| (name.clone(), c)))
                .collect()
        })
        .unwrap_or_default();
    let worst = summary.get(k::WORST).filter(|w| !w.is_null()).map(|w| {
        let o = w.get(k::OUTCOME);
        let kind = text(o.and_then(|o| o.get(k::KIND)));
        let t = o.and_then(|o| get(o, k::T)).and_then(Value::as_f64);
        let detail = o
            .and_then(|o| o.get(k::DETAIL))
            .and_then(Value::as_str)
            .unwrap_or("");
        let mut outcome = kind;
        if let Some(t) = t {
            outcome.push_str(&format!(" at t = {t} s"));
        }
        if !detail.is_empty() {
            outcome.push_str(&format!(": {detail}"));
        }
        WorstData {
            index: get(w, k::INDEX).and_then(Value::as_u64).unwrap_or(0),
            why: text(w.get(k::WHY)),
            command: text(w.get(k::COMMAND)),
            outcome,
            parameters: w
                .get(k::PARAMETERS)
                .and_then(Value::as_array)
                .map(|ps| {
                    ps.iter()
                        .map(|p| format!("{} = {}", text(p.get(k::NAME)), text(p.get(k::VALUE))))
                        .collect()
                })
                .unwrap_or_default(),
        }
    });

    // A Parquet sweep's table is read as the same text (`samples.parquet` alone there).
    let parquet = dir.join("samples.parquet");
    let samples = if std::fs::symlink_metadata(dir.join(k::SAMPLES)).is_err() && parquet.exists() {
        crate::parquet_table::to_csv(&parquet, crate::output::MAX_DATA_BYTES as usize)
            .map_err(|e| bad(format!("{e:#}")))?
    } else {
        read_text(dir, k::SAMPLES)?
    };
    let mut reader = csv::ReaderBuilder::new().from_reader(samples.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(|e| bad(format!("{source}/{}: {e}", k::SAMPLES)))?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |accepted: &[&str]| -> Result<usize, Failure> {
        accepted
            .iter()
            .find_map(|a| header.iter().position(|h| h == a))
            .ok_or_else(|| {
                bad(format!(
                    "{source}/{}: no column `{}`",
                    k::SAMPLES,
                    accepted[0]
                ))
            })
    };
    let _index = col(k::COL_INDEX)?;
    let outcome_col = col(k::COL_OUTCOME)?;
    let hist_cols: Vec<usize> = k::HISTOGRAMS
        .iter()
        .map(|(acc, _, _)| col(acc))
        .collect::<Result<_, _>>()?;
    let mut hist: Vec<Vec<f64>> = vec![Vec::new(); hist_cols.len()];
    for rec in reader.records() {
        let rec = rec.map_err(|e| bad(format!("{source}/{}: {e}", k::SAMPLES)))?;
        if rec.get(outcome_col) != Some(OutcomeKind::Completed.name()) {
            continue;
        }
        for (h, &c) in hist.iter_mut().zip(&hist_cols) {
            if let Some(v) = rec.get(c).and_then(|s| s.parse::<f64>().ok()) {
                if v.is_finite() {
                    h.push(v);
                }
            }
        }
    }
    Ok(SweepData {
        source,
        method: text(sw.get(k::METHOD)),
        samples: sw.get(k::SAMPLES_N).and_then(Value::as_u64).unwrap_or(0),
        seed: sw.get(k::SEED).and_then(Value::as_u64).unwrap_or(0),
        hash: text(sw.get(k::HASH)),
        counts,
        histograms: k::HISTOGRAMS
            .iter()
            .zip(hist)
            .map(|((_, title, unit), v)| (title.to_string(), unit.to_string(), v))
            .collect(),
        worst,
    })
}
