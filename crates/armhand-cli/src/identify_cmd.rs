//! `armhand identify` (fit the finger gains of eq. 5 from force-pressure measurements) and
//! `armhand synth` (write a synthetic data set that follows the paper's protocol).
//!
//! The data are a tidy CSV with a header, one reading a row: `finger,sweep,pressure_kPa,
//! force_N` and optionally `direction` (`rising` or `falling`; without the column the
//! direction is inferred from the order of each sweep's rows). Other columns are ignored;
//! the names can be mapped by flags. The figures, tests and definitions are those of
//! [`armhand::analysis::identify`].

use crate::output::OutputSet;
use crate::summary::PROGRAM;
use crate::{plot_identify, scenario_file, Failure};
use armhand::analysis::identify::{
    apply_to_scenario, identify as fit, infer_sweep_directions, synthesize_pi, BranchFit,
    DeltaChoice, Direction, HysteresisModel, Identification, IdentifyError, NoiseTest, PiSettings,
    Protocol, Reading, Settings, SynthSpec, TrueDeviation, MIN_BRANCH_PRESSURES,
    MIN_BRANCH_READINGS,
};
use armhand::model::finger::Branch;
use armhand_formats::identify_json::{Columns, IdentifyJson, ScenarioJson};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Which `Δ` goes into the written scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DeltaArg {
    /// The largest |per-sweep gain − pooled gain|.
    Max,
    /// The quantile (`--delta-quantile`) of |per-sweep gain − pooled gain|.
    Quantile,
}

/// What the written scenario's true-plant deviations `hand.fingers[i].delta` become.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TrueDeltaArg {
    /// `+Δ`: the true gains at the edge of the identified set (the paper's direction).
    Bound,
    /// As in the base scenario (an error if a true gain then changes sign).
    Keep,
    /// `0`: the true plant is the identified model.
    Zero,
}

/// Arguments of `armhand identify`.
#[derive(Debug, clap::Args)]
pub struct IdentifyArgs {
    /// Measurements: CSV with a header, one reading a row (finger, sweep, pressure in kPa,
    /// force in N, optionally direction).
    pub data: PathBuf,
    /// Output folder for identify.json, identify.png, identify.svg.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Column of the finger label (a whole number; fingers are taken in increasing order).
    #[arg(long, default_value = "finger")]
    pub finger_col: String,
    /// Column of the sweep label (a whole number).
    #[arg(long, default_value = "sweep")]
    pub sweep_col: String,
    /// Column of the pressure, kPa.
    #[arg(long, default_value = "pressure_kPa")]
    pub pressure_col: String,
    /// Column of the force, N.
    #[arg(long, default_value = "force_N")]
    pub force_col: String,
    /// Column of the direction (`rising` or `falling`); without it (and without a
    /// `direction` column) the direction is inferred from the order within each sweep.
    #[arg(long)]
    pub direction_col: Option<String>,
    /// Base scenario (TOML) for --write; without it, the embedded default.
    #[arg(long, requires = "write")]
    pub scenario: Option<PathBuf>,
    /// Write the base scenario with the identified gains and Δ intervals to this file.
    #[arg(long)]
    pub write: Option<PathBuf>,
    /// Which Δ bound goes into the written scenario's [uncertainty].
    #[arg(long, value_enum, default_value = "max")]
    pub delta: DeltaArg,
    /// The true-plant deviations of the written scenario.
    #[arg(long, value_enum, default_value = "bound")]
    pub true_delta: TrueDeltaArg,
    /// The quantile of |per-sweep gain − pooled gain| reported as Δ_q, in [0, 1].
    #[arg(long, default_value_t = 0.95, allow_negative_numbers = true, value_parser = crate::args::fraction)]
    pub delta_quantile: f64,
    /// Significance level of the through-origin test (0 switches it off).
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true, value_parser = crate::args::level_or_zero)]
    pub origin_alpha: f64,
    /// Significance level of the lack-of-fit (residuals within the noise) and drift tests.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true, value_parser = crate::args::level)]
    pub noise_alpha: f64,
    /// Number of thresholds of the Prandtl–Ishlinskii fit's grid (r_i = i · span · range / n,
    /// i = 1 … n), 1 ..= 256.
    #[arg(long, default_value_t = 8, allow_negative_numbers = true, value_parser = crate::args::whole_usize::<1, 256>)]
    pub pi_thresholds: usize,
    /// The grid's largest threshold as a fraction of the finger's pressure range, in (0, 1].
    #[arg(long, default_value_t = 0.25, allow_negative_numbers = true, value_parser = pi_span)]
    pub pi_span: f64,
    /// Bootstrap replicates (whole sweeps resampled) of the PI fit's intervals, 1 ..= 100000.
    #[arg(long, default_value_t = 1000, allow_negative_numbers = true, value_parser = crate::args::whole_usize::<1, 100_000>)]
    pub bootstrap: usize,
    /// Seed of the bootstrap's ChaCha20 generator.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::args::seed)]
    pub bootstrap_seed: u64,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
}

/// `--pi-span`: a real number in (0, 1].
fn pi_span(s: &str) -> Result<f64, String> {
    let v = crate::args::real(s)?;
    if v > 0.0 && v <= 1.0 {
        Ok(v)
    } else {
        Err(format!(
            "{v} is out of range: must lie in (0, 1] (a fraction of the pressure range)"
        ))
    }
}

/// Arguments of `armhand synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Scenario file (TOML) whose true gains (gains + delta) generate the data; without it,
    /// the embedded default scenario.
    pub scenario: Option<PathBuf>,
    /// Sweeps per finger (each −16 kPa to 40 kPa by 1 kPa, 57 readings).
    #[arg(long, default_value_t = 50, allow_negative_numbers = true, value_parser = crate::args::whole::<1, { u64::MAX }>)]
    pub sweeps: u64,
    /// Seed of the ChaCha20 generator.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = crate::args::seed)]
    pub seed: u64,
    /// Standard deviation σ of the Gaussian force noise, N.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.005)]
    pub noise: f64,
    /// Standard deviation of the per-sweep relative gain drift ε (each sweep's gains times
    /// 1 + ε), dimensionless.
    #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
    pub drift: f64,
    /// Hysteresis width H, N: each sweep also has a falling pass 40 → −16 kPa, the rising
    /// pass offset by −H/2 and the falling by +H/2.
    #[arg(long, allow_negative_numbers = true)]
    pub hysteresis: Option<f64>,
    /// Draw each finger's hysteresis from the scenario's `[hand.fingers.hysteresis]`
    /// (Prandtl–Ishlinskii: force + ς Σ w_i F_{r_i}[p]); each sweep then also has a falling
    /// pass, and the plays start every sweep at the top of their bands (as after the
    /// previous sweep's falling pass).
    #[arg(long)]
    pub pi: bool,
    /// The CSV file to write (`-`: standard output).
    #[arg(long, default_value = "data.csv")]
    pub out: PathBuf,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The header of the CSV that `synth` writes.
pub const SYNTH_HEADER: &str = "finger,sweep,direction,pressure_kPa,force_N";

// ---------------------------------------------------------------------------------------
// Reading the data.

/// The readings of a data file and the line of each.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// The readings, in file order.
    pub readings: Vec<Reading>,
    /// The line of each reading in the file (1-based).
    pub lines: Vec<u64>,
    /// The column the directions came from, or `None` when they were inferred.
    pub direction_column: Option<String>,
}

/// The columns' names.
#[derive(Debug, Clone)]
pub struct ColumnNames {
    /// Finger label.
    pub finger: String,
    /// Sweep label.
    pub sweep: String,
    /// Pressure, kPa.
    pub pressure: String,
    /// Force, N.
    pub force: String,
    /// Direction: `Some(name)` required, `None` optional under the name `direction`.
    pub direction: Option<String>,
}

impl ColumnNames {
    fn of(a: &IdentifyArgs) -> ColumnNames {
        ColumnNames {
            finger: a.finger_col.clone(),
            sweep: a.sweep_col.clone(),
            pressure: a.pressure_col.clone(),
            force: a.force_col.clone(),
            direction: a.direction_col.clone(),
        }
    }
}

/// A whole number `≥ 0` (also written as `3.0`).
fn parse_label(s: &str) -> Option<u64> {
    if let Ok(v) = s.parse::<u64>() {
        return Some(v);
    }
    let v: f64 = s.parse().ok()?;
    (v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < 9.0e15).then_some(v as u64)
}

/// Parses the CSV text of `label` (the file's name, for messages). Every error is bad input
/// naming the line and the column.
pub fn parse_data(label: &str, bytes: &[u8], names: &ColumnNames) -> Result<Data, Failure> {
    let bad = |m: String| Failure::BadInput(format!("{label}: {m}"));
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(bytes);
    let header = rdr
        .headers()
        .map_err(|e| bad(format!("line 1 (the header): {e}")))?
        .clone();
    if header.iter().all(str::is_empty) {
        return Err(bad(
            "the file is empty: it needs a header line and one row per reading".into(),
        ));
    }
    let columns: Vec<String> = header.iter().map(str::to_string).collect();
    let find = |name: &str, flag: &str| -> Result<Option<usize>, Failure> {
        let at: Vec<usize> = (0..columns.len()).filter(|&k| columns[k] == name).collect();
        match at.as_slice() {
            [] => Ok(None),
            [k] => Ok(Some(*k)),
            [a, b, ..] => Err(bad(format!(
                "line 1: the column `{name}` appears twice (columns {} and {}); {flag} names \
                 another",
                a + 1,
                b + 1
            ))),
        }
    };
    let require = |name: &str, flag: &str, what: &str| -> Result<usize, Failure> {
        find(name, flag)?.ok_or_else(|| {
            bad(format!(
                "line 1: no column `{name}` ({what}) in the header `{}`; {flag} NAME maps it",
                columns.join(",")
            ))
        })
    };
    let c_finger = require(&names.finger, "--finger-col", "the finger label")?;
    let c_sweep = require(&names.sweep, "--sweep-col", "the sweep label")?;
    let c_pressure = require(&names.pressure, "--pressure-col", "the pressure, kPa")?;
    let c_force = require(&names.force, "--force-col", "the force, N")?;
    let c_direction = match &names.direction {
        Some(n) => Some((
            require(n, "--direction-col", "rising or falling")?,
            n.clone(),
        )),
        None => find("direction", "--direction-col")?.map(|k| (k, "direction".to_string())),
    };

    let mut readings = Vec::new();
    let mut lines = Vec::new();
    let mut directions: Vec<Option<Direction>> = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            match e.kind() {
                csv::ErrorKind::UnequalLengths { len, .. } => bad(format!(
                    "line {line}: {len} fields where the header has {}",
                    columns.len()
                )),
                csv::ErrorKind::Utf8 { .. } => bad(format!("line {line}: not valid UTF-8")),
                _ => bad(format!("line {line}: {e}")),
            }
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        let field = |k: usize| rec.get(k).unwrap_or("");
        let at = |k: usize| format!("line {line}, column {} (`{}`)", k + 1, columns[k]);
        let label_of = |k: usize, what: &str| -> Result<u64, Failure> {
            parse_label(field(k)).ok_or_else(|| {
                bad(format!(
                    "{}: `{}` is not a {what} label (a whole number ≥ 0)",
                    at(k),
                    field(k)
                ))
            })
        };
        let number = |k: usize, unit: &str| -> Result<f64, Failure> {
            let s = field(k);
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(bad(format!("{}: `{s}` is not finite ({unit})", at(k)))),
                Err(_) if s.is_empty() => Err(bad(format!("{}: the value is missing", at(k)))),
                Err(_) => Err(bad(format!("{}: `{s}` is not a number ({unit})", at(k)))),
            }
        };
        let finger = label_of(c_finger, "finger")?;
        let sweep = label_of(c_sweep, "sweep")?;
        let pressure = number(c_pressure, "kPa")?;
        let force = number(c_force, "N")?;
        let direction = match &c_direction {
            Some((k, _)) => Some(Direction::parse(field(*k)).ok_or_else(|| {
                bad(format!(
                    "{}: `{}` is not a direction (`rising` or `falling`)",
                    at(*k),
                    field(*k)
                ))
            })?),
            None => None,
        };
        readings.push(Reading {
            finger,
            sweep,
            direction: direction.unwrap_or(Direction::Rising),
            pressure,
            force,
        });
        directions.push(direction);
        lines.push(line);
    }
    if readings.is_empty() {
        return Err(bad(
            "no readings: the file has a header (line 1) and no row after it".into(),
        ));
    }
    if c_direction.is_none() {
        infer_sweep_directions(&mut readings);
    }
    Ok(Data {
        readings,
        lines,
        direction_column: c_direction.map(|(_, n)| n),
    })
}

/// A short list of lines: `3, 7, 9` or `3, 7, 9, … (20 lines)`.
fn line_list(lines: &[u64]) -> String {
    const SHOWN: usize = 8;
    let mut s: Vec<String> = lines.iter().take(SHOWN).map(u64::to_string).collect();
    if lines.len() > SHOWN {
        s.push(format!("… ({} lines)", lines.len()));
    }
    s.join(", ")
}

fn on_branch(b: Branch, v: f64) -> bool {
    match b {
        Branch::Positive => v > 0.0,
        Branch::Negative => v < 0.0,
    }
}

/// The message of a library error, with the lines and columns of the data it is about.
fn explain(e: &IdentifyError, label: &str, data: &Data, names: &ColumnNames) -> String {
    let lines_of = |finger: u64, b: Branch| -> Vec<u64> {
        data.readings
            .iter()
            .zip(&data.lines)
            .filter(|(r, _)| r.finger == finger && on_branch(b, r.pressure))
            .map(|(_, l)| *l)
            .collect()
    };
    match e {
        IdentifyError::TooFewReadings {
            finger,
            branch,
            readings,
            pressures,
        } => {
            let lines = lines_of(*finger, *branch);
            let at = if lines.is_empty() {
                String::new()
            } else {
                format!(" (lines {})", line_list(&lines))
            };
            format!(
                "{label}: column `{}`: finger {finger} has {readings} readings on the {} branch \
                 ({}) at {pressures} distinct pressures{at}; the fit needs at least \
                 {MIN_BRANCH_READINGS} at {MIN_BRANCH_PRESSURES} or more distinct pressures \
                 (readings at 0 kPa belong to neither branch)",
                names.pressure,
                branch.name(),
                match branch {
                    Branch::Positive => "pressure > 0 kPa",
                    Branch::Negative => "pressure < 0 kPa",
                }
            )
        }
        IdentifyError::NotThroughOrigin {
            finger,
            branch,
            evidence,
        } => {
            let lines = lines_of(*finger, *branch);
            let (first, last) = (
                lines.iter().min().copied().unwrap_or(0),
                lines.iter().max().copied().unwrap_or(0),
            );
            format!(
                "{label}: column `{}`: finger {finger}, {} branch ({} readings, lines \
                 {first}–{last}): a line through the origin cannot fit these data: \
                 {evidence}. Eq. (5) has no offset; a sensor offset should be removed from \
                 the data (--origin-alpha 0 switches the test off)",
                names.force,
                branch.name(),
                lines.len()
            )
        }
        IdentifyError::NonFinite {
            index,
            quantity,
            value,
        } => {
            let col = if *quantity == "force" {
                &names.force
            } else {
                &names.pressure
            };
            format!(
                "{label}: line {}, column `{col}`: `{value}` is not finite",
                data.lines.get(*index).copied().unwrap_or(0)
            )
        }
        IdentifyError::TooLarge {
            index,
            quantity,
            value,
        } => {
            let col = if *quantity == "force" {
                &names.force
            } else {
                &names.pressure
            };
            format!(
                "{label}: line {}, column `{col}`: {value:e} is too large: |value| must be ≤ {:e} \
                 (sums of squares must stay finite)",
                data.lines.get(*index).copied().unwrap_or(0),
                armhand::analysis::identify::MAX_READING_MAGNITUDE
            )
        }
        IdentifyError::TooManyFingers { count, max } => format!(
            "{label}: column `{}`: {count} distinct finger labels; a hand has at most {max} fingers",
            names.finger
        ),
        IdentifyError::NonFiniteFit {
            finger,
            branch,
            what,
            index,
            value,
        } => format!(
            "{label}: column `{}`: finger {finger}, {} branch: the {what} is not finite; line {} \
             (force {value:e} N, the largest on the branch) makes the statistics meaningless",
            names.force,
            branch.name(),
            data.lines.get(*index).copied().unwrap_or(0)
        ),
        IdentifyError::Empty => format!("{label}: no readings"),
        IdentifyError::Setting { .. } | IdentifyError::PiTooLarge { .. } => format!("{e}"),
    }
}

// ---------------------------------------------------------------------------------------
// The terminal table.

/// A p-value: three decimals down to 0.001, then a mantissa and exponent.
fn p_text(p: f64) -> String {
    if p >= 1e-3 {
        format!("p = {p:.3}")
    } else if p >= 1e-300 {
        format!("p = {p:.1e}")
    } else {
        "p < 1e-300".to_string()
    }
}

fn noise_cell(n: &NoiseTest) -> String {
    match n {
        NoiseTest::Tested {
            test, within_noise, ..
        } => {
            let word = if *within_noise {
                "within"
            } else {
                "NOT within"
            };
            format!("{word} ({})", p_text(test.p_value))
        }
        NoiseTest::Untested { .. } => "not tested".to_string(),
    }
}

fn table(
    data_label: &str,
    id: &Identification,
    data: &Data,
    names: &[String],
    written: &[String],
) -> String {
    let mut s = String::new();
    let dir = match &data.direction_column {
        Some(c) => format!("direction from column `{c}`"),
        None => "direction inferred from the order within each sweep".to_string(),
    };
    let _ = writeln!(
        s,
        "armhand {} · identify {data_label} · {} readings · {} fingers · {dir}",
        PROGRAM.version,
        id.readings,
        id.fingers.len()
    );
    let conf = 100.0 * id.settings.confidence;
    let _ = writeln!(
        s,
        "eq. (5): force = a₁ p (p > 0), a₂ p (p < 0); readings at p = 0 are in neither fit\n\
         gains: pooled least squares through the origin, {conf} % intervals by Student t"
    );
    let rows = || {
        id.fingers
            .iter()
            .enumerate()
            .flat_map(|(i, f)| [(i, &f.positive), (i, &f.negative)])
    };
    let first = |b: &BranchFit, i: usize| -> String {
        if b.branch == Branch::Positive {
            names[i].clone()
        } else {
            String::new()
        }
    };
    let _ = writeln!(
        s,
        "\n  {:<10} {:<9} {:>8} {:>15}   {:<28} {:>12}   noise (lack of fit, α = {})",
        "finger",
        "branch",
        "readings",
        "gain (N/kPa)",
        format!("{conf} % interval"),
        "resid. RMS",
        id.settings.noise_alpha
    );
    for (i, b) in rows() {
        let _ = writeln!(
            s,
            "  {:<10} {:<9} {:>8} {:>15}   {:<28} {:>12}   {}",
            first(b, i),
            b.branch.name(),
            b.readings,
            format!("{:.5e}", b.gain),
            format!("[{:.5e}, {:.5e}]", b.interval[0], b.interval[1]),
            format!("{:.3e} N", b.residual_rms),
            noise_cell(&b.noise)
        );
    }
    let q = 100.0 * id.settings.delta_quantile;
    let _ = writeln!(
        s,
        "\nper-sweep fits a_k and the bound Δ: Δ max = max |a_k − a|, Δ q{q} = the {q} % \
         quantile of |a_k − a|"
    );
    let _ = writeln!(
        s,
        "  {:<10} {:<9} {:>6} {:>12} {:>10}   {:<26} {:>10} {:>10}   drift between sweeps",
        "finger",
        "branch",
        "sweeps",
        "mean",
        "std",
        "[min, max]",
        "Δ max",
        format!("Δ q{q}")
    );
    for (i, b) in rows() {
        let sw = &b.sweeps;
        let drift = match &sw.drift {
            Some(d) if d.rejected => format!("YES ({})", p_text(d.p_value)),
            Some(d) => format!("no ({})", p_text(d.p_value)),
            None => "not tested".to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<10} {:<9} {:>6} {:>12} {:>10}   {:<26} {:>10} {:>10}   {drift}",
            first(b, i),
            b.branch.name(),
            sw.sweeps,
            format!("{:.5e}", sw.mean),
            sw.std.map_or("—".to_string(), |v| format!("{v:.2e}")),
            format!("[{:.5e}, {:.5e}]", sw.min, sw.max),
            format!("{:.2e}", b.delta.max),
            format!("{:.2e}", b.delta.quantile),
        );
    }
    let any_loop = rows().any(|(_, b)| b.hysteresis.is_some());
    if any_loop {
        let _ = writeln!(
            s,
            "\nhysteresis: y = a p + (w/2) s, s = −1 rising, +1 falling; w = falling − rising \
             force"
        );
        let _ = writeln!(
            s,
            "  {:<10} {:<9} {:>12}   {:<24} {:>22}   noise with the loop",
            "finger",
            "branch",
            "width w",
            format!("{conf} % interval"),
            "largest gap"
        );
        for (i, b) in rows() {
            let Some(h) = &b.hysteresis else {
                let _ = writeln!(
                    s,
                    "  {:<10} {:<9} {:>12}",
                    first(b, i),
                    b.branch.name(),
                    "one direction only"
                );
                continue;
            };
            let gap = match (h.max_gap, h.max_gap_at) {
                (Some(g), Some(p)) => format!("{g:.3e} N at {p} kPa"),
                _ => "—".to_string(),
            };
            let _ = writeln!(
                s,
                "  {:<10} {:<9} {:>12}   {:<24} {:>22}   {}",
                first(b, i),
                b.branch.name(),
                format!("{:.3e} N", h.width),
                format!("[{:.3e}, {:.3e}]", h.interval[0], h.interval[1]),
                gap,
                noise_cell(&h.noise)
            );
        }
    } else {
        let _ = writeln!(
            s,
            "\nhysteresis: not measured (every reading is {}; it needs rising and falling \
             readings)",
            id.fingers
                .first()
                .and_then(|f| data
                    .readings
                    .iter()
                    .find(|r| r.finger == f.label)
                    .map(|r| r.direction.name()))
                .unwrap_or("rising")
        );
    }

    pi_table(&mut s, id, names);

    // Verdicts, said plainly.
    let _ = writeln!(s);
    let mut misfits = 0;
    for (i, b) in rows() {
        if let NoiseTest::Tested {
            test,
            ratio,
            within_noise: false,
            ..
        } = &b.noise
        {
            misfits += 1;
            let loop_note = match &b.hysteresis {
                Some(h) if h.noise.within_noise() == Some(true) => format!(
                    " With the hysteresis loop (w = {:.3e} N) the residuals are within the noise.",
                    h.width
                ),
                Some(h) if h.significant => format!(
                    " The hysteresis loop (w = {:.3e} N) does not explain it all either.",
                    h.width
                ),
                _ => String::new(),
            };
            let loop_note = match &id.fingers[i].pi {
                Some(p) if p.lack_of_fit.chosen == HysteresisModel::PrandtlIshlinskii => format!(
                    "{loop_note} The Prandtl–Ishlinskii fit (W = {:.3e} N, residual std {:.3e} N) \
                     is the model the lack-of-fit test chose.",
                    p.width, p.lack_of_fit.models[2].residual_std
                ),
                _ => loop_note,
            };
            let _ = writeln!(
                s,
                "NOT WITHIN THE NOISE: {}, {} branch: the line of eq. (5) leaves a lack of fit \
                 (F = {}, {} < {}): residual std {:.3e} N against a replicate scatter \
                 of {:.3e} N{}. The linear model does not explain these data.{loop_note}",
                names[i],
                b.branch.name(),
                test.f.map_or("∞".to_string(), |f| format!("{f:.4}")),
                p_text(test.p_value),
                test.alpha,
                b.residual_std,
                test.denominator_std,
                ratio.map_or(String::new(), |r| format!(" ({r:.2}×)")),
            );
        }
    }
    let untested = rows()
        .filter(|(_, b)| b.noise.within_noise().is_none())
        .count();
    if misfits == 0 && untested == 0 {
        let _ = writeln!(
            s,
            "residuals within the noise for every finger and branch (lack-of-fit F-test \
             against the replicate scatter, α = {})",
            id.settings.noise_alpha
        );
    } else if untested > 0 {
        let _ = writeln!(
            s,
            "{untested} branch(es) could not be tested against the noise: no pressure was \
             measured twice in the same direction"
        );
    }
    for (i, b) in rows() {
        if let (Some(d), Some(iv)) = (&b.sweeps.drift, b.sweeps.interval) {
            if d.rejected {
                let _ = writeln!(
                    s,
                    "GAIN DRIFT: {}, {} branch: the per-sweep gains differ more than the noise \
                     explains (F = {}, {}); the pooled interval understates the \
                     uncertainty, the between-sweep interval is [{:.5e}, {:.5e}] N/kPa",
                    names[i],
                    b.branch.name(),
                    d.f.map_or("∞".to_string(), |f| format!("{f:.4}")),
                    p_text(d.p_value),
                    iv[0],
                    iv[1]
                );
            }
        }
    }
    let single: Vec<String> = rows()
        .filter(|(_, b)| b.sweeps.sweeps < 2)
        .map(|(i, b)| format!("{} {}", names[i], b.branch.name()))
        .collect();
    if !single.is_empty() {
        let _ = writeln!(
            s,
            "ONE SWEEP ONLY: {}: the per-sweep spread and Δ need two or more sweeps (Δ = 0 \
             here says nothing about the uncertainty)",
            single.join(", ")
        );
    }
    for line in written {
        let _ = writeln!(s, "{line}");
    }
    s
}

/// The Prandtl–Ishlinskii fit and the lack-of-fit table of each finger that has one.
fn pi_table(s: &mut String, id: &Identification, names: &[String]) {
    let conf = 100.0 * id.settings.confidence;
    for (f, name) in id.fingers.iter().zip(names) {
        let Some(p) = &f.pi else { continue };
        let iv = p.intervals.as_ref();
        let _ = writeln!(
            s,
            "\nPrandtl–Ishlinskii, {name}: force = a₁ p⁺ + a₂ p⁻ + Σ w_i F_r_i[p], w_i ≥ 0; {} \
             readings, {} sweeps; {}",
            p.readings,
            p.sweeps,
            match iv {
                Some(i) => format!(
                    "{conf} % intervals by a bootstrap over sweeps (B = {}, seed {}{})",
                    i.replicates,
                    i.seed,
                    if i.failed > 0 {
                        format!(", {} failed", i.failed)
                    } else {
                        String::new()
                    }
                ),
                None => "no intervals (one sweep)".to_string(),
            }
        );
        let cell = |v: f64, b: Option<[f64; 2]>| match b {
            Some(b) => format!(
                "{v:>12.4e}{}",
                format_args!("   [{:.4e}, {:.4e}]", b[0], b[1])
            ),
            None => format!("{v:>12.4e}"),
        };
        let _ = writeln!(s, "  {:<14} {:>12}   {conf} % interval", "", "estimate");
        let _ = writeln!(
            s,
            "  {:<14} {} N/kPa",
            "a₁",
            cell(p.gains.positive, iv.map(|i| i.gains[0]))
        );
        let _ = writeln!(
            s,
            "  {:<14} {} N/kPa",
            "a₂",
            cell(p.gains.negative, iv.map(|i| i.gains[1]))
        );
        for (k, (r, w)) in p.thresholds.iter().zip(&p.weights).enumerate() {
            let _ = writeln!(
                s,
                "  {:<14} {} N/kPa",
                format!("w (r = {r:.4})"),
                cell(*w, iv.map(|i| i.weights[k]))
            );
        }
        let _ = writeln!(
            s,
            "  {:<14} {} N   (2 Σ w_i r_i; {} of {} weights > 0; residual RMS {:.3e} N)",
            "width W",
            cell(p.width, iv.map(|i| i.width)),
            p.active,
            p.weights.len(),
            p.residual_rms
        );
        let l = &p.lack_of_fit;
        let _ = writeln!(
            s,
            "  lack of fit (nested least squares, α = {}):",
            id.settings.noise_alpha
        );
        let _ = writeln!(
            s,
            "    {:<6} {:>6} {:>14} {:>14}   F-test against the model above",
            "model", "params", "RSS (N²)", "resid. std"
        );
        for (k, m) in l.models.iter().enumerate() {
            let test = match k {
                1 => Some(&l.width_vs_none),
                2 => Some(&l.pi_vs_width),
                _ => None,
            };
            let t = test.map_or(String::new(), |t| {
                format!(
                    "F = {} on {:?}, {}{}",
                    t.f.map_or("∞".to_string(), |f| format!("{f:.4}")),
                    t.dof,
                    p_text(t.p_value),
                    if t.rejected { " (better)" } else { "" }
                )
            });
            let _ = writeln!(
                s,
                "    {:<6} {:>6} {:>14} {:>14}   {t}",
                m.model.name(),
                m.parameters,
                format!("{:.5e}", m.rss),
                format!("{:.4e} N", m.residual_std)
            );
        }
        let _ = writeln!(
            s,
            "  chosen: {}",
            match l.chosen {
                HysteresisModel::None => "none (eq. 5; no loop beyond the noise)",
                HysteresisModel::ConstantWidth =>
                    "width (a loop of constant width; the plays add nothing beyond it)",
                HysteresisModel::PrandtlIshlinskii =>
                    "pi (the plays explain what a constant width does not)",
            }
        );
    }
}

// ---------------------------------------------------------------------------------------
// The commands.

fn path_label(p: &Path) -> String {
    p.display().to_string()
}

/// The folder and file name of a file path, for [`OutputSet::commit`].
fn split_file(path: &Path, flag: &str) -> Result<(PathBuf, String), Failure> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .filter(|n| !n.is_empty())
        .ok_or_else(|| Failure::BadInput(format!("{flag} {}: not a file name", path.display())))?
        .to_string();
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((dir, name))
}

/// Whether two paths name one existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

/// Runs `armhand identify`.
pub fn identify(args: &IdentifyArgs) -> Result<(), Failure> {
    let label = path_label(&args.data);
    let bytes = crate::output::read_input(&args.data, "data file", crate::output::MAX_DATA_BYTES)?;
    let names = ColumnNames::of(args);
    let data = parse_data(&label, &bytes, &names)?;
    let settings = Settings {
        confidence: 0.95,
        delta_quantile: args.delta_quantile,
        origin_alpha: args.origin_alpha,
        noise_alpha: args.noise_alpha,
        pi: PiSettings {
            thresholds: args.pi_thresholds,
            span: args.pi_span,
            bootstrap: args.bootstrap,
            seed: args.bootstrap_seed,
        },
    };
    let id = fit(&data.readings, &settings)
        .map_err(|e| Failure::BadInput(explain(&e, &label, &data, &names)))?;

    // The scenario, checked before anything is written.
    let delta_choice = match args.delta {
        DeltaArg::Max => DeltaChoice::Max,
        DeltaArg::Quantile => DeltaChoice::Quantile,
    };
    let truth = match args.true_delta {
        TrueDeltaArg::Bound => TrueDeviation::AtBound,
        TrueDeltaArg::Keep => TrueDeviation::Keep,
        TrueDeltaArg::Zero => TrueDeviation::Zero,
    };
    let mut finger_names: Vec<String> = id
        .fingers
        .iter()
        .map(|f| format!("finger {}", f.label))
        .collect();
    let mut scenario_out: Option<(PathBuf, String, String, armhand::scenario::ScenarioSpec)> = None;
    if let Some(target) = &args.write {
        let base = scenario_file::load(args.scenario.as_deref())?;
        let base_label = args
            .scenario
            .as_deref()
            .map_or("the default scenario".to_string(), path_label);
        let spec = apply_to_scenario(base.spec(), &id, delta_choice, truth)
            .map_err(|e| Failure::BadInput(format!("{label} into {base_label}: {e}")))?;
        finger_names = spec.hand.fingers.iter().map(|f| f.name.clone()).collect();
        let text = armhand_formats::identify::identified_scenario_toml(
            &format!("armhand identify {label}"),
            &base_label,
            &spec,
            &id,
            delta_choice,
            truth,
            args.delta_quantile,
        );
        if same_file(target, &args.data) {
            return Err(Failure::BadInput(format!(
                "--write {}: that is the data file being read; choose another file name",
                target.display()
            )));
        }
        let (dir, name) = split_file(target, "--write")?;
        scenario_out = Some((dir, name, text, spec));
    }

    // Outputs.
    let mut set = OutputSet::default();
    let title = format!("Identification of eq. (5) from {label}");
    let fig = plot_identify::identify_figure(&id, &data.readings, &finger_names, &title)?;
    set.add("identify.png", fig.png);
    set.add("identify.svg", fig.svg);
    let mut files: Vec<&str> = set.names().collect();
    files.push("identify.json");
    let json = IdentifyJson::new(
        label.clone(),
        &id,
        Columns {
            finger: &names.finger,
            sweep: &names.sweep,
            pressure: &names.pressure,
            force: &names.force,
            direction: data.direction_column.as_deref(),
        },
        &settings,
        &finger_names,
        scenario_out.as_ref().map(|(_, _, _, spec)| {
            ScenarioJson::new(
                args.scenario
                    .as_deref()
                    .map_or("the default scenario".to_string(), path_label),
                args.write.as_deref().map(path_label).unwrap_or_default(),
                spec,
                &id,
                delta_choice,
                truth,
            )
        }),
        files.clone(),
    );
    let text = json.text();
    let mut written = vec![format!(
        "\nwrote {}: {}",
        args.out.display(),
        files.join(", ")
    )];
    set.add("identify.json", text);

    // The scenario first (one file), then the folder; a failed folder removes a new
    // scenario file again.
    if let Some((dir, name, toml, _)) = &scenario_out {
        let target = dir.join(name);
        let existed = target.exists();
        let mut one = OutputSet::default();
        one.add(name, toml.as_str());
        one.commit(dir)?;
        if let Err(e) = set.commit(&args.out) {
            if !existed {
                let _ = std::fs::remove_file(&target);
            }
            return Err(e.into());
        }
        written.push(format!(
            "wrote {}: the scenario with the identified gains and Δ intervals",
            args.write.as_deref().unwrap_or(&target).display()
        ));
    } else {
        set.commit(&args.out)?;
    }
    if !args.quiet {
        crate::out!("{}", table(&label, &id, &data, &finger_names, &written))?;
    }
    Ok(())
}

/// The CSV that `synth` writes: [`SYNTH_HEADER`], then one row per reading, numbers in
/// their shortest round-trip form.
pub fn synth_csv(readings: &[Reading]) -> String {
    let mut out = String::with_capacity(readings.len() * 40 + 64);
    out.push_str(SYNTH_HEADER);
    out.push('\n');
    let mut buf = ryu::Buffer::new();
    for r in readings {
        let _ = write!(out, "{},{},{},", r.finger, r.sweep, r.direction.name());
        out.push_str(buf.format_finite(r.pressure));
        out.push(',');
        out.push_str(buf.format_finite(r.force));
        out.push('\n');
    }
    out
}

/// Runs `armhand synth`.
pub fn synth(args: &SynthArgs) -> Result<(), Failure> {
    let sc = scenario_file::load(args.scenario.as_deref())?;
    let truth: Vec<_> = sc.spec().hand.fingers.iter().map(|f| f.truth()).collect();
    let sections: Vec<_> = sc
        .spec()
        .hand
        .fingers
        .iter()
        .map(|f| f.hysteresis.as_ref())
        .collect();
    if args.pi && sections.iter().all(Option::is_none) {
        return Err(Failure::BadInput(format!(
            "synth --pi: scenario \"{}\" has no [hand.fingers.hysteresis] section; declare \
             one under a [[hand.fingers]] (docs/hysteresis.md)",
            sc.spec().name
        )));
    }
    let pis: &[Option<&armhand::scenario::HysteresisSpec>] = if args.pi { &sections } else { &[] };
    let spec = SynthSpec {
        protocol: Protocol::PAPER,
        sweeps: usize::try_from(args.sweeps)
            .map_err(|_| Failure::BadInput(format!("--sweeps {}: too many", args.sweeps)))?,
        noise: args.noise,
        drift: args.drift,
        hysteresis: args.hysteresis,
        seed: args.seed,
    };
    let readings = synthesize_pi(&truth, pis, &spec)
        .map_err(|e| Failure::BadInput(format!("synth: --{} {}: {}", e.field, e.value, e.bound)))?;
    if args.out.as_os_str() == "-" {
        // Standard output: the data themselves, nothing else.
        return crate::emit(&synth_csv(&readings));
    }
    let (dir, name) = split_file(&args.out, "--out")?;
    let mut set = OutputSet::default();
    set.add(&name, synth_csv(&readings));
    set.commit(&dir)?;
    if !args.quiet {
        let passes = if spec.hysteresis.is_some() || args.pi {
            "a rising pass −16 → 40 kPa and a falling pass 40 → −16 kPa"
        } else {
            "one rising pass −16 → 40 kPa"
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            "armhand {} · synth · scenario \"{}\" · seed {}",
            PROGRAM.version,
            sc.spec().name,
            args.seed
        );
        let _ = writeln!(
            s,
            "{} readings: {} fingers × {} sweeps, each {passes} by 1 kPa",
            readings.len(),
            truth.len(),
            spec.sweeps
        );
        let _ = writeln!(
            s,
            "noise model: force = ã_b (1 + ε) p + h + σ z, ã = gains + delta, σ = {} N, \
             ε ~ N(0, {}²) per finger and sweep, h = {}, z ~ N(0, 1) per reading",
            spec.noise,
            spec.drift,
            match spec.hysteresis {
                Some(h) => format!("∓{} N (rising −H/2, falling +H/2)", 0.5 * h),
                None => "0".to_string(),
            }
        );
        if args.pi {
            let _ = writeln!(
                s,
                "hysteresis: + ς Σ w_i F_r_i[p] from [hand.fingers.hysteresis], the plays at the \
                 top of their bands at each sweep's start (z_i = −16 kPa + r_i)"
            );
        }
        for (f, g) in sc.spec().hand.fingers.iter().zip(&truth) {
            let plays = match (&f.hysteresis, args.pi) {
                (Some(h), true) => format!(
                    "; {} plays, ς = {}, W = 2 ς Σ w_i r_i = {:.4e} N",
                    h.thresholds.len(),
                    h.width_scale,
                    2.0 * h.width_scale
                        * h.thresholds
                            .iter()
                            .zip(&h.weights)
                            .map(|(r, w)| r * w)
                            .sum::<f64>()
                ),
                _ => String::new(),
            };
            let _ = writeln!(
                s,
                "  {:<10} true a₁ = {:.6e}, a₂ = {:.6e} N/kPa{plays}",
                f.name, g.positive, g.negative
            );
        }
        let _ = writeln!(s, "wrote {}", args.out.display());
        crate::out!("{s}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> ColumnNames {
        ColumnNames {
            finger: "finger".into(),
            sweep: "sweep".into(),
            pressure: "pressure_kPa".into(),
            force: "force_N".into(),
            direction: None,
        }
    }

    #[test]
    fn labels_are_whole_numbers() {
        assert_eq!(parse_label("3"), Some(3));
        assert_eq!(parse_label("3.0"), Some(3));
        assert_eq!(parse_label("3.5"), None);
        assert_eq!(parse_label("-1"), None);
        assert_eq!(parse_label("x"), None);
        assert_eq!(parse_label("inf"), None);
    }

    #[test]
    fn synth_csv_reads_back() {
        let truth = [armhand::model::finger::FingerGains {
            positive: 0.07,
            negative: -0.02,
        }];
        let spec = SynthSpec {
            sweeps: 2,
            hysteresis: Some(0.01),
            ..SynthSpec::default()
        };
        let r = armhand::analysis::identify::synthesize(&truth, &spec).unwrap();
        let text = synth_csv(&r);
        let back = parse_data("x.csv", text.as_bytes(), &names()).unwrap();
        assert_eq!(back.readings, r);
        assert_eq!(back.direction_column.as_deref(), Some("direction"));
        assert_eq!(back.lines[0], 2);
        // Without the direction column, the order tells the same directions.
        let stripped: String = text
            .lines()
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{},{},{},{}\n", f[0], f[1], f[3], f[4])
            })
            .collect();
        let inferred = parse_data("x.csv", stripped.as_bytes(), &names()).unwrap();
        assert_eq!(inferred.readings, r);
        assert_eq!(inferred.direction_column, None);
    }
}
