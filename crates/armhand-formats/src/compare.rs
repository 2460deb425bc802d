//! The files of `armhand compare`: compare.csv and compare.json of a single comparison, and
//! of a comparison over a sweep (with compare_samples.csv), written from the library's rows
//! as text; shared by the command, `report` (its compare section) and the Python package,
//! which return the same bytes.

use armhand::baseline::{pi_fingers, tuning_branch, Controller, Loop, PI_LAMBDA_STEPS};
use armhand::compare::{CompensationRow, Figures, Row, SweepRow, SweepSample};
use armhand::scenario::Scenario;
use armhand::summary::OutcomeJson;
use armhand::summary::{Program, PROGRAM};
use armhand::sweep::{OutcomeKind, Quantiles, Sweep};
use serde::Serialize;
use std::collections::BTreeMap;

/// The files of a single comparison, in the order they are listed.
pub const OUTPUTS: [&str; 4] = ["compare.csv", "compare.json", "compare.png", "compare.svg"];

/// The columns of `compare.csv`.
pub const CSV_HEADER: &str = "controller,loop,outcome,outcome_t_s,endpoint_error_max_m,\
endpoint_error_rms_m,joint1_torque_peak_nm,joint2_torque_peak_nm,force_error_max_n,\
force_error_max_settled_n,force_error_rms_n,pressure_peak_kpa";

/// The files of a comparison over a sweep, in the order they are listed.
pub const SWEEP_OUTPUTS: [&str; 5] = [
    "compare.csv",
    "compare_samples.csv",
    "compare.json",
    "compare.png",
    "compare.svg",
];

fn num(buf: &mut ryu::Buffer, v: Option<f64>) -> String {
    match v {
        Some(v) if v.is_finite() => buf.format_finite(v).to_string(),
        _ => String::new(),
    }
}

/// The figure cells of a CSV row, in [`CSV_HEADER`]'s order after `outcome_t_s`.
fn figure_cells(b: &mut ryu::Buffer, f: &Figures) -> [String; 8] {
    [
        num(b, f.endpoint_error_max_m),
        num(b, f.endpoint_error_rms_m),
        num(b, f.torque_peak_nm.map(|t| t[0])),
        num(b, f.torque_peak_nm.map(|t| t[1])),
        num(b, f.force_error_max_n),
        num(b, f.force_error_max_settled_n),
        num(b, f.force_error_rms_n),
        num(b, f.pressure_peak_kpa),
    ]
}

/// `compare.csv`: [`CSV_HEADER`] and one row per controller; numbers in their shortest
/// round-trip form, empty cells for the other loop's figures.
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from(CSV_HEADER);
    out.push('\n');
    let mut b = ryu::Buffer::new();
    for r in rows {
        let mut cells = vec![
            r.controller.name().to_string(),
            r.controller.part().name().to_string(),
            r.outcome.kind().to_string(),
            num(&mut b, Some(r.outcome.t())),
        ];
        cells.extend(figure_cells(&mut b, &r.figures));
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[derive(Serialize)]
struct RowJson<'a> {
    controller: &'static str,
    #[serde(rename = "loop")]
    part: &'static str,
    label: &'static str,
    law: &'static str,
    pressure_disturbance: bool,
    outcome: OutcomeJson<'a>,
    #[serde(flatten)]
    figures: Figures,
}

#[derive(Serialize)]
struct PiFingerJson<'a> {
    name: &'a str,
    model_gain_n_per_kpa: f64,
    kp_kpa_per_n: f64,
    ki_kpa_per_n_s: f64,
    model_poles: [f64; 2],
}

#[derive(Serialize)]
struct PiJson<'a> {
    rule: &'static str,
    branch: &'static str,
    lambda_s: f64,
    fingers: Vec<PiFingerJson<'a>>,
}

#[derive(Serialize)]
struct ArmGainsJson {
    kp: f64,
    kd: f64,
    ki: f64,
    units: &'static str,
}

#[derive(Serialize)]
struct CompareJson<'a> {
    program: Program,
    rows_are: &'static str,
    samples: usize,
    step_s: f64,
    settle_time_s: f64,
    arm_gains: ArmGainsJson,
    pi: PiJson<'a>,
    rows: Vec<RowJson<'a>>,
    /// The hysteretic hand's rows ([`armhand::compare::compensation_rows`]); absent without hysteresis.
    #[serde(skip_serializing_if = "Option::is_none")]
    compensation: Option<CompensationJson<'a>>,
    files: Vec<&'a str>,
    scenario: &'a armhand::scenario::ScenarioSpec,
}

/// `compare.json`'s `compensation`: how the rows are made, and the rows.
#[derive(Serialize)]
struct CompensationJson<'a> {
    rows_are: &'static str,
    rows: Vec<CompensationRowJson<'a>>,
}

/// One row of the hysteretic hand's comparison.
#[derive(Serialize)]
struct CompensationRowJson<'a> {
    case: &'static str,
    label: &'static str,
    /// The model's width scale as a multiple of the true one; null without compensator.
    model_width_factor: Option<f64>,
    /// The case's scenario refused (a field error's text), else null.
    rejected: Option<String>,
    outcome: Option<OutcomeJson<'a>>,
    #[serde(flatten)]
    figures: Option<Figures>,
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
    let spec = sc.spec();
    let s = CompareJson {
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
    };
    let mut text = serde_json::to_string_pretty(&s).expect("the comparison serializes");
    text.push('\n');
    text
}

/// The columns of `compare.csv` over a sweep.
pub const SWEEP_CSV_HEADER: &str = "controller,loop,samples,completed,failed,skipped,unit,\
error_max_median,error_max_p95,error_max_p99,error_max_max,\
error_rms_median,error_rms_p95,error_rms_p99,error_rms_max";

/// `compare.csv` over a sweep: [`SWEEP_CSV_HEADER`] and one row per controller, of `total`
/// samples.
pub fn sweep_csv(rows: &[SweepRow], total: u64) -> String {
    let mut out = String::from(SWEEP_CSV_HEADER);
    out.push('\n');
    let mut b = ryu::Buffer::new();
    for r in rows {
        let part = r.controller.part();
        let mut cells = vec![
            r.controller.name().to_string(),
            part.name().to_string(),
            total.to_string(),
            r.count(|k| k == OutcomeKind::Completed).to_string(),
            r.count(OutcomeKind::is_failure).to_string(),
            r.count(OutcomeKind::is_skipped).to_string(),
            headline_names(part, 0.0).2.to_string(),
        ];
        for q in [&r.error_max, &r.error_rms] {
            for v in [
                q.map(|q| q.median),
                q.map(|q| q.p95),
                q.map(|q| q.p99),
                q.map(|q| q.max),
            ] {
                cells.push(num(&mut b, v));
            }
        }
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// `compare_samples.csv`: one row per sample and controller: the sample's index and
/// parameter values, the controller, its outcome and the figures of [`CSV_HEADER`].
pub fn samples_csv(sweep: &Sweep, samples: &[SweepSample]) -> String {
    let mut head = vec!["sample".to_string()];
    head.extend(sweep.parameter_names());
    let rest: Vec<&str> = CSV_HEADER.split(',').collect();
    head.extend(rest.iter().map(|s| s.to_string()));
    let mut out = head.join(",");
    out.push('\n');
    let mut b = ryu::Buffer::new();
    for s in samples {
        let mut lead = vec![s.index.to_string()];
        for &v in &s.values {
            lead.push(num(&mut b, Some(v)));
        }
        for (j, c) in Controller::ALL.iter().enumerate() {
            let mut cells = lead.clone();
            cells.push(c.name().to_string());
            cells.push(c.part().name().to_string());
            match (s.skipped, s.rows.get(j)) {
                (None, Some(r)) => {
                    cells.push(r.kind.name().to_string());
                    cells.push(num(&mut b, Some(r.t_end)));
                    cells.extend(figure_cells(&mut b, &r.figures));
                }
                (skipped, _) => {
                    let kind = skipped.unwrap_or(OutcomeKind::Invalid);
                    cells.push(kind.name().to_string());
                    cells.extend(vec![String::new(); 9]);
                }
            }
            out.push_str(&cells.join(","));
            out.push('\n');
        }
    }
    out
}

#[derive(Serialize)]
struct QuantilesJson {
    figure: String,
    unit: &'static str,
    over: &'static str,
    #[serde(flatten)]
    quantiles: Quantiles,
}

#[derive(Serialize)]
struct SweepRowJson {
    controller: &'static str,
    #[serde(rename = "loop")]
    part: &'static str,
    label: &'static str,
    law: &'static str,
    pressure_disturbance: bool,
    counts: BTreeMap<&'static str, u64>,
    error_max: Option<QuantilesJson>,
    error_rms: Option<QuantilesJson>,
}

#[derive(Serialize)]
struct SweepJson {
    hash: String,
    method: &'static str,
    samples: u64,
    seed: u64,
    levels: usize,
    parameters: Vec<String>,
}

#[derive(Serialize)]
struct CompareSweepJson<'a> {
    program: Program,
    rows_are: &'static str,
    sweep: SweepJson,
    quantiles: &'static str,
    arm_gains: ArmGainsJson,
    pi: PiJson<'a>,
    rows: Vec<SweepRowJson>,
    files: Vec<&'a str>,
    scenario: &'a armhand::scenario::ScenarioSpec,
}

/// `compare.json` over a sweep: the sweep, the rows' counts and quantiles, the gains, the
/// PI's tuning, the files (`files`, [`SWEEP_OUTPUTS`] with the table's format), the scenario.
pub fn sweep_json(sweep: &Sweep, rows: &[SweepRow], files: &[&str]) -> String {
    let sc = sweep.base();
    let spec = sc.spec();
    let settle = spec.simulation.settle_time;
    let s = CompareSweepJson {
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
        quantiles: "over the completed samples, nearest rank: the smallest value with at least \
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
    };
    let mut text = serde_json::to_string_pretty(&s).expect("the comparison serializes");
    text.push('\n');
    text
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
