//! The files of `armhand compare`: compare.csv and compare.json of a single comparison, and
//! of a comparison over a sweep (with compare_samples.csv), written from the library's rows
//! as text; shared by the command, `report` (its compare section) and the Python package,
//! which return the same bytes.

use armhand::analysis::baseline::{pi_fingers, tuning_branch, Controller, Loop, PI_LAMBDA_STEPS};
use armhand::analysis::compare::{CompensationRow, Figures, Row, SweepRow, SweepSample};
use armhand::analysis::sweep::{OutcomeKind, Quantiles, Sweep};
use armhand::scenario::Scenario;
use armhand::simulation::summary::OutcomeJson;
use armhand::simulation::summary::{Program, PROGRAM};
use serde::Serialize;
use std::collections::BTreeMap;

/// The files of a single comparison, in the order they are listed.
pub const OUTPUTS: [&str; 4] = ["compare.csv", "compare.json", "compare.png", "compare.svg"];

/// The files of a comparison over a sweep, in the order they are listed.
pub const SWEEP_OUTPUTS: [&str; 5] = [
    "compare.csv",
    "compare_samples.csv",
    "compare.json",
    "compare.png",
    "compare.svg",
];

/// What a column's cells are: a whole number, a number (an empty cell or a null where
/// absent or not finite) or a label.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A whole number (`sample`, a count).
    Index,
    /// A number, possibly absent.
    Number,
    /// A label (a controller's, a loop's, an outcome's or a unit's name).
    Text,
}

/// One cell's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    /// A whole number.
    Index(u64),
    /// A number; `None` (or a value that is not finite) is an empty cell.
    Number(Option<f64>),
    /// A label.
    Text(&'static str),
}

impl Value {
    /// The cell as [`Kind`] says.
    pub fn kind(self) -> Kind {
        match self {
            Value::Index(_) => Kind::Index,
            Value::Number(_) => Kind::Number,
            Value::Text(_) => Kind::Text,
        }
    }

    fn number(self) -> Option<f64> {
        match self {
            Value::Number(v) => v.filter(|v| v.is_finite()),
            _ => None,
        }
    }

    fn push_csv(self, b: &mut ryu::Buffer, out: &mut String) {
        match self {
            Value::Index(i) => out.push_str(&i.to_string()),
            Value::Text(s) => out.push_str(s),
            Value::Number(_) => {
                if let Some(v) = self.number() {
                    out.push_str(b.format_finite(v));
                }
            }
        }
    }
}

/// One column: its name as every file and Python's dictionary spell it, its unit (empty
/// for a count or a label; `the field's` for a swept parameter; `the row's` for a quantile
/// over a sweep, whose unit is the row's `unit`) and what it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Column<C> {
    /// The column's name.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it holds.
    pub cell: C,
}

impl<C> Column<C> {
    fn new(name: impl Into<String>, unit: &'static str, cell: C) -> Column<C> {
        Column {
            name: name.into(),
            unit,
            cell,
        }
    }
}

/// A table by columns: each column's name, unit and cells (for Parquet and Python).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// The columns, in the files' order.
    pub columns: Vec<TableColumn>,
}

/// One column of a [`Table`].
#[derive(Debug, Clone, PartialEq)]
pub struct TableColumn {
    /// The column's name.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// Its cells.
    pub data: Data,
}

/// A column's cells.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// Whole numbers.
    Index(Vec<u64>),
    /// Numbers; `None` where a CSV cell is empty.
    Number(Vec<Option<f64>>),
    /// Labels.
    Text(Vec<&'static str>),
}

/// The CSV text of `rows` under `columns`, each cell from `get`: a header line and one line
/// per row; numbers in their shortest round-trip form.
fn csv_of<C: Copy, R>(columns: &[Column<C>], rows: &[R], get: impl Fn(C, &R) -> Value) -> String {
    let mut out = header(columns);
    out.push('\n');
    let mut b = ryu::Buffer::new();
    for r in rows {
        for (c, col) in columns.iter().enumerate() {
            if c > 0 {
                out.push(',');
            }
            get(col.cell, r).push_csv(&mut b, &mut out);
        }
        out.push('\n');
    }
    out
}

/// The columns' names joined by commas (a CSV header, without its line break).
pub fn header<C>(columns: &[Column<C>]) -> String {
    let names: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    names.join(",")
}

/// `rows` under `columns` by column, each cell from `get`; a column's kind is that of
/// `kind(cell)`.
fn table_of<C: Copy, R>(
    columns: &[Column<C>],
    rows: &[R],
    kind: impl Fn(C) -> Kind,
    get: impl Fn(C, &R) -> Value,
) -> Table {
    Table {
        columns: columns
            .iter()
            .map(|col| {
                let cells = rows.iter().map(|r| get(col.cell, r));
                let data = match kind(col.cell) {
                    Kind::Index => Data::Index(
                        cells
                            .map(|v| match v {
                                Value::Index(i) => i,
                                _ => 0,
                            })
                            .collect(),
                    ),
                    Kind::Number => Data::Number(cells.map(Value::number).collect()),
                    Kind::Text => Data::Text(
                        cells
                            .map(|v| match v {
                                Value::Text(s) => s,
                                _ => "",
                            })
                            .collect(),
                    ),
                };
                TableColumn {
                    name: col.name.clone(),
                    unit: col.unit,
                    data,
                }
            })
            .collect(),
    }
}

/// A figure of a row ([`Figures`]), one column each, in the files' order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Figure {
    /// `endpoint_error_max_m`.
    EndpointErrorMax,
    /// `endpoint_error_rms_m`.
    EndpointErrorRms,
    /// `jointK_torque_peak_nm` of joint `K = j + 1`.
    TorquePeak(usize),
    /// `force_error_max_n`.
    ForceErrorMax,
    /// `force_error_max_settled_n`.
    ForceErrorMaxSettled,
    /// `force_error_rms_n`.
    ForceErrorRms,
    /// `pressure_peak_kpa`.
    PressurePeak,
}

impl Figure {
    /// Every figure, in the files' order.
    pub const ALL: [Figure; 8] = [
        Figure::EndpointErrorMax,
        Figure::EndpointErrorRms,
        Figure::TorquePeak(0),
        Figure::TorquePeak(1),
        Figure::ForceErrorMax,
        Figure::ForceErrorMaxSettled,
        Figure::ForceErrorRms,
        Figure::PressurePeak,
    ];

    /// The column's name (docs/columns.md).
    pub fn name(self) -> String {
        match self {
            Figure::EndpointErrorMax => "endpoint_error_max_m".into(),
            Figure::EndpointErrorRms => "endpoint_error_rms_m".into(),
            Figure::TorquePeak(j) => format!("joint{}_torque_peak_nm", j + 1),
            Figure::ForceErrorMax => "force_error_max_n".into(),
            Figure::ForceErrorMaxSettled => "force_error_max_settled_n".into(),
            Figure::ForceErrorRms => "force_error_rms_n".into(),
            Figure::PressurePeak => "pressure_peak_kpa".into(),
        }
    }

    /// The figure's unit.
    pub fn unit(self) -> &'static str {
        match self {
            Figure::EndpointErrorMax | Figure::EndpointErrorRms => "m",
            Figure::TorquePeak(_) => "N·m",
            Figure::ForceErrorMax | Figure::ForceErrorMaxSettled | Figure::ForceErrorRms => "N",
            Figure::PressurePeak => "kPa",
        }
    }

    /// The figure of `f`, if the row has it.
    pub fn get(self, f: &Figures) -> Option<f64> {
        match self {
            Figure::EndpointErrorMax => f.endpoint_error_max_m,
            Figure::EndpointErrorRms => f.endpoint_error_rms_m,
            Figure::TorquePeak(j) => f.torque_peak_nm.map(|t| t[j.min(1)]),
            Figure::ForceErrorMax => f.force_error_max_n,
            Figure::ForceErrorMaxSettled => f.force_error_max_settled_n,
            Figure::ForceErrorRms => f.force_error_rms_n,
            Figure::PressurePeak => f.pressure_peak_kpa,
        }
    }
}

/// What a column of `compare.csv` holds (and, after the sample's columns, of
/// `compare_samples.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowCell {
    /// `controller`: the controller's name.
    Controller,
    /// `loop`: `arm` or `hand`.
    Loop,
    /// `outcome`: how its run ended.
    Outcome,
    /// `outcome_t_s`: when its run ended, s.
    OutcomeT,
    /// A figure of its run (empty for the other loop's).
    Figure(Figure),
}

impl RowCell {
    /// What the column's cells are.
    pub fn kind(self) -> Kind {
        match self {
            RowCell::Controller | RowCell::Loop | RowCell::Outcome => Kind::Text,
            RowCell::OutcomeT | RowCell::Figure(_) => Kind::Number,
        }
    }

    fn value(self, r: &Row) -> Value {
        match self {
            RowCell::Controller => Value::Text(r.controller.name()),
            RowCell::Loop => Value::Text(r.controller.part().name()),
            RowCell::Outcome => Value::Text(r.outcome.kind()),
            RowCell::OutcomeT => Value::Number(Some(r.outcome.t())),
            RowCell::Figure(k) => Value::Number(k.get(&r.figures)),
        }
    }
}

/// The columns of `compare.csv` (one row per controller).
pub fn columns() -> Vec<Column<RowCell>> {
    let mut v = vec![
        Column::new("controller", "", RowCell::Controller),
        Column::new("loop", "", RowCell::Loop),
        Column::new("outcome", "", RowCell::Outcome),
        Column::new("outcome_t_s", "s", RowCell::OutcomeT),
    ];
    v.extend(
        Figure::ALL
            .iter()
            .map(|&k| Column::new(k.name(), k.unit(), RowCell::Figure(k))),
    );
    v
}

/// `compare.csv`: [`columns`] and one row per controller; numbers in their shortest
/// round-trip form, empty cells for the other loop's figures.
pub fn csv(rows: &[Row]) -> String {
    csv_of(&columns(), rows, |c, r| c.value(r))
}

/// `compare.csv`'s table by column.
pub fn table(rows: &[Row]) -> Table {
    table_of(&columns(), rows, RowCell::kind, |c, r| c.value(r))
}

#[derive(Serialize)]
pub struct RowJson<'a> {
    pub controller: &'static str,
    #[serde(rename = "loop")]
    pub part: &'static str,
    pub label: &'static str,
    pub law: &'static str,
    pub pressure_disturbance: bool,
    pub outcome: OutcomeJson<'a>,
    #[serde(flatten)]
    pub figures: Figures,
}

#[derive(Serialize)]
pub struct PiFingerJson<'a> {
    pub name: &'a str,
    pub model_gain_n_per_kpa: f64,
    pub kp_kpa_per_n: f64,
    pub ki_kpa_per_n_s: f64,
    pub model_poles: [f64; 2],
}

#[derive(Serialize)]
pub struct PiJson<'a> {
    pub rule: &'static str,
    pub branch: &'static str,
    pub lambda_s: f64,
    pub fingers: Vec<PiFingerJson<'a>>,
}

#[derive(Serialize)]
pub struct ArmGainsJson {
    pub kp: f64,
    pub kd: f64,
    pub ki: f64,
    pub units: &'static str,
}

#[derive(Serialize)]
pub struct CompareJson<'a> {
    pub program: Program,
    pub rows_are: &'static str,
    pub samples: usize,
    pub step_s: f64,
    pub settle_time_s: f64,
    pub arm_gains: ArmGainsJson,
    pub pi: PiJson<'a>,
    pub rows: Vec<RowJson<'a>>,
    /// The hysteretic hand's rows ([`armhand::analysis::compare::compensation_rows`]); absent without hysteresis.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compensation: Option<CompensationJson<'a>>,
    pub files: Vec<&'a str>,
    pub scenario: &'a armhand::scenario::ScenarioSpec,
}

/// `compare.json`'s `compensation`: how the rows are made, and the rows.
#[derive(Serialize)]
pub struct CompensationJson<'a> {
    pub rows_are: &'static str,
    pub rows: Vec<CompensationRowJson<'a>>,
}

/// One row of the hysteretic hand's comparison.
#[derive(Serialize)]
pub struct CompensationRowJson<'a> {
    pub case: &'static str,
    pub label: &'static str,
    /// The model's width scale as a multiple of the true one; null without compensator.
    pub model_width_factor: Option<f64>,
    /// The case's scenario refused (a field error's text), else null.
    pub rejected: Option<String>,
    pub outcome: Option<OutcomeJson<'a>>,
    #[serde(flatten)]
    pub figures: Option<Figures>,
}

/// How the compensation rows are defined, for the JSON and the terminal.
const COMPENSATION_ROWS_ARE: &str = "the RRCF hand (arm at rest) on the scenario with every \
hysteretic finger's [hand.fingers.compensation] set to the case: memoryless (no hysteresis, \
eq. 5), uncompensated, the PI inverse of the true hysteresis (the model's plays and width \
scale the true ones), and mismatched inverses (the model's width scale 0.5 and 1.5 times the \
true one); the compensator inverts a_b v + H_m[v] with the model gain a_b, so the exact \
inverse gives eq. (5) only with Δ = 0 and no pressure disturbance";

/// How the rows are defined, for the JSON and the terminal.
const ROWS_ARE: &str = "one row per controller, each on its own loop alone: an arm controller \
without the hand, a hand controller with the arm at rest (the RRCF inner loop on a constant \
reference at the path's start, no disturbance torque); the loops do not interact in the \
model, so these are the figures each loop has in the whole system, and one loop's failure \
cannot end the other's rows; a row's figures and outcome are its own loop's (the other \
loop's figures are null)";

/// The law of a row, in words.
fn law(c: Controller) -> &'static str {
    match c {
        Controller::RrcfArm => "tau = D1(r1) + Kp e + Kd de + Ki int e (model feedforward along the reference)",
        Controller::Pd => "tau = Kp e + Kd de (no model)",
        Controller::Pid => "tau = Kp e + Kd de + Ki int e (no model)",
        Controller::ComputedTorque => {
            "tau = M(q) (dd qd + Kd de + Kp e + Ki int e) + H(dq, q) on the model; gains as acceleration gains (1/s^2, 1/s, 1/s^3)"
        }
        Controller::RrcfHand | Controller::RrcfHandUndisturbed => {
            "e = r2 - beta y, u = B2^-1(e), u_p = u - d_hat, observers S = N2, R = N2^-1 (paper eqs. 11-20)"
        }
        Controller::Pi | Controller::PiUndisturbed => {
            "u_k = Kp e_(k-1) + Ki h sum_(j<k) e_j on pressure, lambda-tuned (poles exp(-h/lambda), 0)"
        }
    }
}

/// The PI's tuning, per finger, as the rows ran it.
fn pi_json(sc: &Scenario) -> PiJson<'_> {
    let b = tuning_branch(sc);
    PiJson {
        rule: "lambda-tuning: poles exp(-h/lambda) and 0, so Kp = 0, Ki = (1 - exp(-h/lambda)) / (a h)",
        branch: b.name(),
        lambda_s: PI_LAMBDA_STEPS * sc.step(),
        fingers: sc
            .spec()
            .hand
            .fingers
            .iter()
            .zip(pi_fingers(sc))
            .map(|(f, law)| {
                let a = f.model().on(b);
                let p = law.tuning.poles(a);
                PiFingerJson {
                    name: &f.name,
                    model_gain_n_per_kpa: a,
                    kp_kpa_per_n: law.tuning.kp,
                    ki_kpa_per_n_s: law.tuning.ki,
                    model_poles: [p[0].re, p[1].re],
                }
            })
            .collect(),
    }
}

/// The arm's gains and how each law reads them.
fn arm_gains(sc: &Scenario) -> ArmGainsJson {
    let a = &sc.spec().arm;
    ArmGainsJson {
        kp: a.kp,
        kd: a.kd,
        ki: a.ki,
        units:
            "N·m/rad, N·m·s/rad, N·m/(rad·s) for RRCF, PD, PID; 1/s², 1/s, 1/s³ for computed torque",
    }
}

/// `compare.json`: the rows, how they are defined, the gains and the PI's tuning, the
/// files, the scenario. Never NaN or infinity: figures a run did not reach are `null`.
/// (`files` is the list the command writes, [`OUTPUTS`].)
pub fn json(sc: &Scenario, rows: &[Row], comp: &[CompensationRow], files: &[&str]) -> String {
    CompareJson::new(sc, rows, comp, files).text()
}

impl<'a> CompareJson<'a> {
    /// The document of scenario `sc`'s rows `rows` and compensation rows `comp` (empty
    /// without hysteresis), naming `files`.
    pub fn new(
        sc: &'a Scenario,
        rows: &'a [Row],
        comp: &'a [CompensationRow],
        files: &[&'a str],
    ) -> CompareJson<'a> {
        let spec = sc.spec();
        CompareJson {
            program: PROGRAM,
            rows_are: ROWS_ARE,
            samples: sc.samples(),
            step_s: sc.step(),
            settle_time_s: spec.simulation.settle_time,
            arm_gains: arm_gains(sc),
            pi: pi_json(sc),
            rows: rows
                .iter()
                .map(|r| RowJson {
                    controller: r.controller.name(),
                    part: r.controller.part().name(),
                    label: r.controller.label(),
                    law: law(r.controller),
                    pressure_disturbance: !r.controller.undisturbed(),
                    outcome: OutcomeJson::new(&r.outcome),
                    figures: r.figures,
                })
                .collect(),
            compensation: (!comp.is_empty()).then(|| CompensationJson {
                rows_are: COMPENSATION_ROWS_ARE,
                rows: comp
                    .iter()
                    .map(|c| CompensationRowJson {
                        case: c.name,
                        label: c.label,
                        model_width_factor: c.model_width_factor,
                        rejected: c.row.as_ref().err().map(|e| e.to_string()),
                        outcome: c.row.as_ref().ok().map(|r| OutcomeJson::new(&r.outcome)),
                        figures: c.row.as_ref().ok().map(|r| r.figures),
                    })
                    .collect(),
            }),
            files: files.to_vec(),
            scenario: spec,
        }
    }

    /// The file's text: pretty-printed, with a final line break.
    pub fn text(&self) -> String {
        crate::pretty_json(self)
    }
}

/// A statistic of a sweep row's figure over the completed samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stat {
    /// `median`.
    Median,
    /// `p95`.
    P95,
    /// `p99`.
    P99,
    /// `max`.
    Max,
}

impl Stat {
    /// Every statistic, in the files' order.
    pub const ALL: [Stat; 4] = [Stat::Median, Stat::P95, Stat::P99, Stat::Max];

    fn name(self) -> &'static str {
        match self {
            Stat::Median => "median",
            Stat::P95 => "p95",
            Stat::P99 => "p99",
            Stat::Max => "max",
        }
    }

    fn of(self, q: &Quantiles) -> f64 {
        match self {
            Stat::Median => q.median,
            Stat::P95 => q.p95,
            Stat::P99 => q.p99,
            Stat::Max => q.max,
        }
    }
}

/// What a column of `compare.csv` over a sweep holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepCell {
    /// `controller`.
    Controller,
    /// `loop`.
    Loop,
    /// `samples`: the sweep's samples.
    Samples,
    /// `completed`: the samples the controller's run completed.
    Completed,
    /// `failed`: those whose run failed.
    Failed,
    /// `skipped`: those not run (non-physical or invalid).
    Skipped,
    /// `unit`: the unit of the row's `error_*` columns.
    Unit,
    /// `error_max_<stat>`: a quantile of the row's largest error.
    ErrorMax(Stat),
    /// `error_rms_<stat>`: a quantile of the row's RMS error.
    ErrorRms(Stat),
}

impl SweepCell {
    /// What the column's cells are.
    pub fn kind(self) -> Kind {
        match self {
            SweepCell::Controller | SweepCell::Loop | SweepCell::Unit => Kind::Text,
            SweepCell::Samples | SweepCell::Completed | SweepCell::Failed | SweepCell::Skipped => {
                Kind::Index
            }
            SweepCell::ErrorMax(_) | SweepCell::ErrorRms(_) => Kind::Number,
        }
    }

    fn value(self, (r, total): &(&SweepRow, u64)) -> Value {
        let part = r.controller.part();
        match self {
            SweepCell::Controller => Value::Text(r.controller.name()),
            SweepCell::Loop => Value::Text(part.name()),
            SweepCell::Samples => Value::Index(*total),
            SweepCell::Completed => Value::Index(r.count(|k| k == OutcomeKind::Completed)),
            SweepCell::Failed => Value::Index(r.count(OutcomeKind::is_failure)),
            SweepCell::Skipped => Value::Index(r.count(OutcomeKind::is_skipped)),
            SweepCell::Unit => Value::Text(headline_names(part, 0.0).2),
            SweepCell::ErrorMax(s) => Value::Number(r.error_max.map(|q| s.of(&q))),
            SweepCell::ErrorRms(s) => Value::Number(r.error_rms.map(|q| s.of(&q))),
        }
    }
}

/// The columns of `compare.csv` over a sweep (one row per controller).
pub fn sweep_columns() -> Vec<Column<SweepCell>> {
    let mut v = vec![
        Column::new("controller", "", SweepCell::Controller),
        Column::new("loop", "", SweepCell::Loop),
        Column::new("samples", "", SweepCell::Samples),
        Column::new("completed", "", SweepCell::Completed),
        Column::new("failed", "", SweepCell::Failed),
        Column::new("skipped", "", SweepCell::Skipped),
        Column::new("unit", "", SweepCell::Unit),
    ];
    for (figure, cell) in [
        ("error_max", SweepCell::ErrorMax as fn(Stat) -> SweepCell),
        ("error_rms", SweepCell::ErrorRms),
    ] {
        v.extend(
            Stat::ALL
                .iter()
                .map(|&s| Column::new(format!("{figure}_{}", s.name()), "the row's", cell(s))),
        );
    }
    v
}

fn sweep_lines(rows: &[SweepRow], total: u64) -> Vec<(&SweepRow, u64)> {
    rows.iter().map(|r| (r, total)).collect()
}

/// `compare.csv` over a sweep: [`sweep_columns`] and one row per controller, of `total`
/// samples.
pub fn sweep_csv(rows: &[SweepRow], total: u64) -> String {
    csv_of(&sweep_columns(), &sweep_lines(rows, total), |c, r| {
        c.value(r)
    })
}

/// `compare.csv` over a sweep by column.
pub fn sweep_table(rows: &[SweepRow], total: u64) -> Table {
    table_of(
        &sweep_columns(),
        &sweep_lines(rows, total),
        SweepCell::kind,
        |c, r| c.value(r),
    )
}

/// What a column of `compare_samples.csv` holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SampleCell {
    /// `sample`: the sample's number.
    Sample,
    /// A swept parameter's value, by its position in the declaration.
    Parameter(usize),
    /// A column of the controller's row, as in `compare.csv`.
    Row(RowCell),
}

impl SampleCell {
    /// What the column's cells are.
    pub fn kind(self) -> Kind {
        match self {
            SampleCell::Sample => Kind::Index,
            SampleCell::Parameter(_) => Kind::Number,
            SampleCell::Row(c) => c.kind(),
        }
    }

    fn value(self, (s, j): &(&SweepSample, usize)) -> Value {
        let c = Controller::ALL[*j];
        let result = match (s.skipped, s.rows.get(*j)) {
            (None, Some(r)) => Some(r),
            _ => None,
        };
        match self {
            SampleCell::Sample => Value::Index(s.index),
            SampleCell::Parameter(i) => Value::Number(s.values.get(i).copied()),
            SampleCell::Row(RowCell::Controller) => Value::Text(c.name()),
            SampleCell::Row(RowCell::Loop) => Value::Text(c.part().name()),
            SampleCell::Row(RowCell::Outcome) => Value::Text(
                result
                    .map_or(s.skipped.unwrap_or(OutcomeKind::Invalid), |r| r.kind)
                    .name(),
            ),
            SampleCell::Row(RowCell::OutcomeT) => Value::Number(result.map(|r| r.t_end)),
            SampleCell::Row(RowCell::Figure(k)) => {
                Value::Number(result.and_then(|r| k.get(&r.figures)))
            }
        }
    }
}

/// The columns of `compare_samples.csv` of a sweep over the parameters `parameter_names`:
/// `sample`, the parameters (by their scenario field), then [`columns`].
pub fn samples_columns(parameter_names: &[String]) -> Vec<Column<SampleCell>> {
    let mut v = vec![Column::new("sample", "", SampleCell::Sample)];
    v.extend(
        parameter_names
            .iter()
            .enumerate()
            .map(|(i, n)| Column::new(n.clone(), "the field's", SampleCell::Parameter(i))),
    );
    v.extend(
        columns()
            .into_iter()
            .map(|c| Column::new(c.name, c.unit, SampleCell::Row(c.cell))),
    );
    v
}

fn sample_lines(samples: &[SweepSample]) -> Vec<(&SweepSample, usize)> {
    samples
        .iter()
        .flat_map(|s| (0..Controller::ALL.len()).map(move |j| (s, j)))
        .collect()
}

/// `compare_samples.csv`: one row per sample and controller: the sample's index and
/// parameter values, the controller, its outcome and its figures ([`samples_columns`]).
pub fn samples_csv(sweep: &Sweep, samples: &[SweepSample]) -> String {
    csv_of(
        &samples_columns(&sweep.parameter_names()),
        &sample_lines(samples),
        |c, r| c.value(r),
    )
}

/// `compare_samples.csv` by column (its Parquet file and Python's dictionary).
pub fn samples_table(sweep: &Sweep, samples: &[SweepSample]) -> Table {
    table_of(
        &samples_columns(&sweep.parameter_names()),
        &sample_lines(samples),
        SampleCell::kind,
        |c, r| c.value(r),
    )
}

#[derive(Serialize)]
pub struct QuantilesJson {
    pub figure: String,
    pub unit: &'static str,
    pub over: &'static str,
    #[serde(flatten)]
    pub quantiles: Quantiles,
}

#[derive(Serialize)]
pub struct SweepRowJson {
    pub controller: &'static str,
    #[serde(rename = "loop")]
    pub part: &'static str,
    pub label: &'static str,
    pub law: &'static str,
    pub pressure_disturbance: bool,
    pub counts: BTreeMap<&'static str, u64>,
    pub error_max: Option<QuantilesJson>,
    pub error_rms: Option<QuantilesJson>,
}

#[derive(Serialize)]
pub struct SweepJson {
    pub hash: String,
    pub method: &'static str,
    pub samples: u64,
    pub seed: u64,
    pub levels: usize,
    pub parameters: Vec<String>,
}

#[derive(Serialize)]
pub struct CompareSweepJson<'a> {
    pub program: Program,
    pub rows_are: &'static str,
    pub sweep: SweepJson,
    pub quantiles: &'static str,
    pub arm_gains: ArmGainsJson,
    pub pi: PiJson<'a>,
    pub rows: Vec<SweepRowJson>,
    pub files: Vec<&'a str>,
    pub scenario: &'a armhand::scenario::ScenarioSpec,
}

/// `compare.json` over a sweep: the sweep, the rows' counts and quantiles, the gains, the
/// PI's tuning, the files (`files`, [`SWEEP_OUTPUTS`] with the table's format), the scenario.
pub fn sweep_json(sweep: &Sweep, rows: &[SweepRow], files: &[&str]) -> String {
    CompareSweepJson::new(sweep, rows, files).text()
}

impl<'a> CompareSweepJson<'a> {
    /// The document of `sweep`'s rows `rows`, naming `files`.
    pub fn new(sweep: &'a Sweep, rows: &[SweepRow], files: &[&'a str]) -> CompareSweepJson<'a> {
        let sc = sweep.base();
        let spec = sc.spec();
        let settle = spec.simulation.settle_time;
        CompareSweepJson {
            program: PROGRAM,
            rows_are: ROWS_ARE,
            sweep: SweepJson {
                hash: format!("{:016x}", sweep.hash()),
                method: sweep.method_name(),
                samples: sweep.len(),
                seed: sweep.seed(),
                levels: spec.uncertainty.levels,
                parameters: sweep.parameter_names(),
            },
            quantiles:
                "over the completed samples, nearest rank: the smallest value with at least \
the fraction q of the values at or below it",
            arm_gains: arm_gains(sc),
            pi: pi_json(sc),
            rows: rows
                .iter()
                .map(|r| {
                    let part = r.controller.part();
                    let (max_name, rms_name, unit) = headline_names(part, settle);
                    let q = |q: &Option<Quantiles>, figure: String| {
                        q.map(|quantiles| QuantilesJson {
                            figure,
                            unit,
                            over: "completed samples",
                            quantiles,
                        })
                    };
                    SweepRowJson {
                        controller: r.controller.name(),
                        part: part.name(),
                        label: r.controller.label(),
                        law: law(r.controller),
                        pressure_disturbance: !r.controller.undisturbed(),
                        counts: r.counts.iter().map(|(k, n)| (k.name(), *n)).collect(),
                        error_max: q(&r.error_max, max_name),
                        error_rms: q(&r.error_rms, rms_name.to_string()),
                    }
                })
                .collect(),
            files: files.to_vec(),
            scenario: spec,
        }
    }

    /// The file's text: pretty-printed, with a final line break.
    pub fn text(&self) -> String {
        crate::pretty_json(self)
    }
}

/// What a loop's two summary figures are, and their unit.
pub fn headline_names(part: Loop, settle: f64) -> (String, &'static str, &'static str) {
    match part {
        Loop::Arm => (
            "endpoint error ‖p − p_d‖ max".to_string(),
            "endpoint error RMS",
            "m",
        ),
        Loop::Hand => (
            format!("force error max over the fingers, t ≥ {settle} s"),
            "force error RMS over the fingers and samples",
            "N",
        ),
    }
}
