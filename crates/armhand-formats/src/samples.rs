//! The columns of a sweep's sample rows ([`SampleRow`]), one table of name, unit and value:
//! `samples.csv` and the journal (written by [`SampleColumns::format_row`], read by
//! [`SampleColumns::parse_row`]), `samples.parquet`'s schema and cells, and the Python
//! package's column dictionary all iterate [`SampleColumns::columns`], so a column is named
//! and placed once.
//!
//! The order: `sample`, the swept parameters (by their scenario field), `outcome`,
//! `outcome_t_s`, `outcome_detail`, then the run's figures ([`Metric::all`]).

use armhand::analysis::sweep::{OutcomeKind, SampleMetrics, SampleRow, Sweep};
use std::fmt;

/// A figure of a sample's run ([`SampleMetrics`]), one column each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// `endpoint_error_max_m`.
    EndpointErrorMax,
    /// `endpoint_error_rms_m`.
    EndpointErrorRms,
    /// `endpoint_error_final_m`.
    EndpointErrorFinal,
    /// `force_error_max_n`.
    ForceErrorMax,
    /// `force_error_max_settled_n` (absent when the run stopped before `settle_time`).
    ForceErrorMaxSettled,
    /// `fingerK_force_error_max_settled_n` of finger `K = i + 1` (absent as above).
    FingerForceErrorMaxSettled(usize),
    /// `jointK_torque_peak_nm` of joint `K = j + 1`.
    TorquePeak(usize),
}

impl Metric {
    /// The figures of a hand with `fingers` fingers, in the files' order.
    pub fn all(fingers: usize) -> Vec<Metric> {
        let mut v = vec![
            Metric::EndpointErrorMax,
            Metric::EndpointErrorRms,
            Metric::EndpointErrorFinal,
            Metric::ForceErrorMax,
            Metric::ForceErrorMaxSettled,
        ];
        v.extend((0..fingers).map(Metric::FingerForceErrorMaxSettled));
        v.extend((0..2).map(Metric::TorquePeak));
        v
    }

    /// The column's name (docs/columns.md).
    pub fn name(self) -> String {
        match self {
            Metric::EndpointErrorMax => "endpoint_error_max_m".into(),
            Metric::EndpointErrorRms => "endpoint_error_rms_m".into(),
            Metric::EndpointErrorFinal => "endpoint_error_final_m".into(),
            Metric::ForceErrorMax => "force_error_max_n".into(),
            Metric::ForceErrorMaxSettled => "force_error_max_settled_n".into(),
            Metric::FingerForceErrorMaxSettled(i) => {
                format!("finger{}_force_error_max_settled_n", i + 1)
            }
            Metric::TorquePeak(j) => format!("joint{}_torque_peak_nm", j + 1),
        }
    }

    /// The figure's unit.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::EndpointErrorMax | Metric::EndpointErrorRms | Metric::EndpointErrorFinal => "m",
            Metric::ForceErrorMax
            | Metric::ForceErrorMaxSettled
            | Metric::FingerForceErrorMaxSettled(_) => "N",
            Metric::TorquePeak(_) => "N·m",
        }
    }

    /// Whether every run with metrics has it (the settled figures need the run to reach
    /// `settle_time`).
    pub fn required(self) -> bool {
        !matches!(
            self,
            Metric::ForceErrorMaxSettled | Metric::FingerForceErrorMaxSettled(_)
        )
    }

    /// The figure of `m`, if it has one.
    pub fn get(self, m: &SampleMetrics) -> Option<f64> {
        match self {
            Metric::EndpointErrorMax => Some(m.endpoint_error_max),
            Metric::EndpointErrorRms => Some(m.endpoint_error_rms),
            Metric::EndpointErrorFinal => Some(m.endpoint_error_final),
            Metric::ForceErrorMax => Some(m.force_error_max),
            Metric::ForceErrorMaxSettled => m.force_error_max_settled,
            Metric::FingerForceErrorMaxSettled(i) => {
                m.finger_force_error_max_settled.get(i).copied()
            }
            Metric::TorquePeak(j) => m.torque_peak.get(j).copied(),
        }
    }
}

/// Builds a row's metrics from its figures' cells, in [`Metric::all`]'s order (`cells[k]`
/// is `metrics[k]`'s): none when `endpoint_error_max_m` is empty (the run recorded no
/// sample); else every [`Metric::required`] figure must be there (`Err` names the first
/// missing one), and the fingers' settled figures are those present.
pub fn metrics_from_cells(
    metrics: &[Metric],
    cells: &[Option<f64>],
) -> Result<Option<SampleMetrics>, Metric> {
    if cells.first().copied().flatten().is_none() {
        return Ok(None);
    }
    let mut m = SampleMetrics {
        endpoint_error_max: 0.0,
        endpoint_error_rms: 0.0,
        endpoint_error_final: 0.0,
        force_error_max: 0.0,
        force_error_max_settled: None,
        finger_force_error_max_settled: Vec::new(),
        torque_peak: [0.0; 2],
    };
    for (&k, &cell) in metrics.iter().zip(cells) {
        let v = match cell {
            Some(v) => v,
            None if k.required() => return Err(k),
            None => continue,
        };
        match k {
            Metric::EndpointErrorMax => m.endpoint_error_max = v,
            Metric::EndpointErrorRms => m.endpoint_error_rms = v,
            Metric::EndpointErrorFinal => m.endpoint_error_final = v,
            Metric::ForceErrorMax => m.force_error_max = v,
            Metric::ForceErrorMaxSettled => m.force_error_max_settled = Some(v),
            Metric::FingerForceErrorMaxSettled(_) => m.finger_force_error_max_settled.push(v),
            Metric::TorquePeak(j) => m.torque_peak[j.min(1)] = v,
        }
    }
    Ok(Some(m))
}

/// What a column holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// `sample`: the sample's number (a whole number).
    Sample,
    /// A swept parameter's value, by its position in the declaration (a number).
    Parameter(usize),
    /// `outcome`: the outcome's name (text).
    Outcome,
    /// `outcome_t_s`: when the run ended, s (a number; empty for a skipped sample).
    OutcomeT,
    /// `outcome_detail`: what failed (text; empty for a completed run).
    OutcomeDetail,
    /// A figure of the run (a number; empty without metrics).
    Metric(Metric),
}

impl Cell {
    /// The number the column holds for `row` (`None` for an empty cell and for the text
    /// and index columns).
    pub fn number(self, row: &SampleRow) -> Option<f64> {
        match self {
            Cell::Parameter(i) => row.values.get(i).copied(),
            Cell::OutcomeT => row.t,
            Cell::Metric(k) => row.metrics.as_ref().and_then(|m| k.get(m)),
            Cell::Sample | Cell::Outcome | Cell::OutcomeDetail => None,
        }
    }

    /// The text the column holds for `row` (`None` for the numeric columns).
    pub fn text(self, row: &SampleRow) -> Option<&str> {
        match self {
            Cell::Outcome => Some(row.kind.name()),
            Cell::OutcomeDetail => Some(&row.detail),
            _ => None,
        }
    }
}

/// One column: its name, its unit (empty for a count, a label or text; `the field's` for a
/// swept parameter) and what it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The column's name, as written in every file.
    pub name: String,
    /// Its unit.
    pub unit: &'static str,
    /// What it holds.
    pub cell: Cell,
}

/// Why a line of `samples.csv` (or of the journal) does not read as a row. The texts are
/// the ones the command prints after the file and line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RowError {
    /// The line has the wrong number of fields.
    Fields {
        /// Fields found.
        found: usize,
        /// Fields the columns need.
        expected: usize,
    },
    /// A number column holds something else (an empty required figure included).
    NotANumber(String),
    /// The `sample` field is not a whole number.
    Index(String),
    /// The `outcome` field names no outcome.
    Outcome(String),
}

impl fmt::Display for RowError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RowError::Fields { found, expected } => {
                write!(f, "{found} fields, expected {expected}")
            }
            RowError::NotANumber(s) => write!(f, "`{s}` is not a number"),
            RowError::Index(s) => write!(f, "index `{s}` is not a whole number"),
            RowError::Outcome(s) => write!(f, "unknown outcome `{s}`"),
        }
    }
}

impl std::error::Error for RowError {}

/// The columns of a sweep's sample rows.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleColumns {
    columns: Vec<Column>,
    metrics: Vec<Metric>,
    dims: usize,
}

impl SampleColumns {
    /// The columns of a sweep over the parameters `parameter_names` of a hand with
    /// `fingers` fingers.
    pub fn new(parameter_names: &[String], fingers: usize) -> SampleColumns {
        let metrics = Metric::all(fingers);
        let mut columns = vec![Column {
            name: "sample".into(),
            unit: "",
            cell: Cell::Sample,
        }];
        columns.extend(parameter_names.iter().enumerate().map(|(i, n)| Column {
            name: n.clone(),
            unit: "the field's",
            cell: Cell::Parameter(i),
        }));
        for (name, unit, cell) in [
            ("outcome", "", Cell::Outcome),
            ("outcome_t_s", "s", Cell::OutcomeT),
            ("outcome_detail", "", Cell::OutcomeDetail),
        ] {
            columns.push(Column {
                name: name.into(),
                unit,
                cell,
            });
        }
        columns.extend(metrics.iter().map(|&k| Column {
            name: k.name(),
            unit: k.unit(),
            cell: Cell::Metric(k),
        }));
        SampleColumns {
            columns,
            metrics,
            dims: parameter_names.len(),
        }
    }

    /// The columns of `sweep`'s rows.
    pub fn of(sweep: &Sweep) -> SampleColumns {
        SampleColumns::new(
            &sweep.parameter_names(),
            sweep.base().spec().hand.fingers.len(),
        )
    }

    /// Every column, in the files' order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The columns' names, in order.
    pub fn names(&self) -> Vec<String> {
        self.columns.iter().map(|c| c.name.clone()).collect()
    }

    /// The run's figures, in order (the [`Cell::Metric`] columns).
    pub fn metrics(&self) -> &[Metric] {
        &self.metrics
    }

    /// The header line of `samples.csv` (and of the journal), without its line break.
    pub fn header(&self) -> String {
        let names: Vec<&str> = self.columns.iter().map(|c| c.name.as_str()).collect();
        names.join(",")
    }

    /// One row of `samples.csv`, with its line break. Numbers are in their shortest
    /// round-trip form, so a row read back and written again gives the same bytes; an
    /// absent value is an empty cell.
    pub fn format_row(&self, row: &SampleRow) -> String {
        let mut b = ryu::Buffer::new();
        let mut s = String::with_capacity(256);
        for (c, col) in self.columns.iter().enumerate() {
            if c > 0 {
                s.push(',');
            }
            match col.cell {
                Cell::Sample => s.push_str(&row.index.to_string()),
                Cell::Outcome | Cell::OutcomeDetail => {
                    s.push_str(col.cell.text(row).unwrap_or_default())
                }
                cell => {
                    if let Some(v) = cell.number(row) {
                        s.push_str(b.format(v));
                    }
                }
            }
        }
        s.push('\n');
        s
    }

    /// Reads a row written by [`format_row`](Self::format_row) (without its line break).
    pub fn parse_row(&self, line: &str) -> Result<SampleRow, RowError> {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != self.columns.len() {
            return Err(RowError::Fields {
                found: f.len(),
                expected: self.columns.len(),
            });
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .map_err(|_| RowError::NotANumber(s.to_string()))
        };
        let mut row = SampleRow {
            index: 0,
            values: Vec::with_capacity(self.dims),
            kind: OutcomeKind::Completed,
            t: None,
            detail: String::new(),
            metrics: None,
        };
        let mut cells = Vec::with_capacity(self.metrics.len());
        for (col, &s) in self.columns.iter().zip(&f) {
            match col.cell {
                Cell::Sample => {
                    row.index = s.parse().map_err(|_| RowError::Index(s.to_string()))?
                }
                Cell::Parameter(_) => row.values.push(num(s)?),
                Cell::Outcome => {
                    row.kind =
                        OutcomeKind::parse(s).ok_or_else(|| RowError::Outcome(s.to_string()))?
                }
                Cell::OutcomeT => row.t = (!s.is_empty()).then(|| num(s)).transpose()?,
                Cell::OutcomeDetail => row.detail = s.to_string(),
                Cell::Metric(_) => cells.push((!s.is_empty()).then(|| num(s)).transpose()?),
            }
        }
        // An empty required figure is an empty cell where a number must be.
        row.metrics = metrics_from_cells(&self.metrics, &cells)
            .map_err(|_| RowError::NotANumber(String::new()))?;
        Ok(row)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        vec!["arm.delta[0]".into(), "hand.beta".into()]
    }

    fn row(metrics: Option<SampleMetrics>) -> SampleRow {
        SampleRow {
            index: 17,
            values: vec![0.125, -2.5e-7],
            kind: if metrics.is_some() {
                OutcomeKind::Completed
            } else {
                OutcomeKind::NonPhysical
            },
            t: metrics.as_ref().map(|_| 12.0),
            detail: if metrics.is_some() {
                String::new()
            } else {
                "m11 > 0 fails by 0.1".into()
            },
            metrics,
        }
    }

    fn full() -> SampleMetrics {
        SampleMetrics {
            endpoint_error_max: 1.5e-3,
            endpoint_error_rms: 2.0e-4,
            endpoint_error_final: 1.0e-5,
            force_error_max: 0.03,
            force_error_max_settled: Some(0.002),
            finger_force_error_max_settled: vec![0.002, 0.001, 0.0015],
            torque_peak: [12.25, 3.5],
        }
    }

    /// The header the files have always had (bytes as written by the sweep before the
    /// columns were one table).
    #[test]
    fn the_header_is_the_files() {
        let c = SampleColumns::new(&names(), 3);
        assert_eq!(
            c.header(),
            "sample,arm.delta[0],hand.beta,outcome,outcome_t_s,outcome_detail,\
endpoint_error_max_m,endpoint_error_rms_m,endpoint_error_final_m,force_error_max_n,\
force_error_max_settled_n,finger1_force_error_max_settled_n,finger2_force_error_max_settled_n,\
finger3_force_error_max_settled_n,joint1_torque_peak_nm,joint2_torque_peak_nm"
        );
        assert_eq!(c.columns().len(), 1 + 2 + 3 + 5 + 3 + 2);
    }

    #[test]
    fn rows_round_trip_byte_for_byte() {
        let c = SampleColumns::new(&names(), 3);
        let unsettled = SampleMetrics {
            force_error_max_settled: None,
            finger_force_error_max_settled: Vec::new(),
            ..full()
        };
        for r in [row(Some(full())), row(Some(unsettled)), row(None)] {
            let line = c.format_row(&r);
            assert!(line.ends_with('\n'));
            let back = c.parse_row(line.trim_end_matches('\n')).unwrap();
            assert_eq!(back, r);
            assert_eq!(c.format_row(&back), line);
        }
        assert_eq!(
            c.format_row(&row(None)),
            "17,0.125,-2.5e-7,non-physical,,m11 > 0 fails by 0.1,,,,,,,,,,\n"
        );
        assert_eq!(
            c.format_row(&row(Some(full()))),
            "17,0.125,-2.5e-7,completed,12.0,,0.0015,0.0002,0.00001,0.03,0.002,0.002,0.001,0.0015,12.25,3.5\n"
        );
    }

    #[test]
    fn bad_rows_are_named() {
        let c = SampleColumns::new(&names(), 1);
        let good = c.format_row(&row(Some(SampleMetrics {
            finger_force_error_max_settled: vec![0.002],
            ..full()
        })));
        let good = good.trim_end();
        assert_eq!(
            c.parse_row("1,2").unwrap_err().to_string(),
            format!("2 fields, expected {}", c.columns().len())
        );
        let with = |k: usize, v: &str| {
            let mut f: Vec<&str> = good.split(',').collect();
            f[k] = v;
            c.parse_row(&f.join(",")).unwrap_err().to_string()
        };
        assert_eq!(with(0, "x"), "index `x` is not a whole number");
        assert_eq!(with(1, "y"), "`y` is not a number");
        assert_eq!(with(3, "done"), "unknown outcome `done`");
        // A required figure left empty in a row with metrics.
        assert_eq!(with(7, ""), "`` is not a number");
        // An unsettled figure may be empty.
        assert!(c
            .parse_row(&{
                let mut f: Vec<&str> = good.split(',').collect();
                f[10] = "";
                f.join(",")
            })
            .is_ok());
    }

    #[test]
    fn every_metric_reads_its_own_field() {
        let m = full();
        let got: Vec<Option<f64>> = Metric::all(3).iter().map(|k| k.get(&m)).collect();
        assert_eq!(
            got,
            [1.5e-3, 2.0e-4, 1.0e-5, 0.03, 0.002, 0.002, 0.001, 0.0015, 12.25, 3.5].map(Some)
        );
        let cells: Vec<Option<f64>> = got.clone();
        assert_eq!(metrics_from_cells(&Metric::all(3), &cells), Ok(Some(m)));
        let mut missing = cells;
        missing[8] = None;
        assert_eq!(
            metrics_from_cells(&Metric::all(3), &missing),
            Err(Metric::TorquePeak(0))
        );
    }
}
