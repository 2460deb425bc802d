//! A running sweep's journal (`journal.csv` of `armhand sweep`, the file `journal=` of
//! Python's `sweep`): a title naming the sweep and shard, samples.csv's header, then one
//! line per finished sample in index order, each written by
//! [`SampleColumns::format_row`] and flushed. A journal left by an interruption holds a
//! valid prefix of its rows (the last line may be torn); both faces read that prefix with
//! [`Journal::row`] and run the rest, so a resumed sweep has the rows of an uninterrupted
//! one, and either face resumes the other's journal.

use crate::samples::{RowError, SampleColumns};
use armhand::analysis::sweep::{SampleRow, Shard, Sweep};
use std::fmt;
use std::ops::Range;

/// Why a row does not belong to a sweep at its place.
#[derive(Debug, Clone, PartialEq)]
pub enum RowCheckError {
    /// The line does not read as a row.
    Row(RowError),
    /// The row carries another index.
    Index {
        /// The row's index.
        found: u64,
        /// The index expected at this place.
        expected: u64,
    },
    /// The row's parameter values are not the ones the sweep gives its index.
    Parameters {
        /// The index.
        index: u64,
        /// The row's values.
        found: Vec<f64>,
        /// The sweep's values.
        expected: Vec<f64>,
    },
}

impl fmt::Display for RowCheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RowCheckError::Row(e) => write!(f, "{e}"),
            RowCheckError::Index { found, expected } => {
                write!(f, "sample {found} where sample {expected} was expected")
            }
            RowCheckError::Parameters {
                index,
                found,
                expected,
            } => write!(
                f,
                "sample {index}'s parameters are not this sweep's ({found:?} instead of {expected:?})"
            ),
        }
    }
}

impl std::error::Error for RowCheckError {}

/// Checks a row (of any of the sample tables' formats): the expected index and this sweep's
/// parameter values, to the bit.
///
/// # Errors
///
/// The index or the parameters differ.
pub fn check_row(sweep: &Sweep, row: &SampleRow, want: u64) -> Result<(), RowCheckError> {
    if row.index != want {
        return Err(RowCheckError::Index {
            found: row.index,
            expected: want,
        });
    }
    let point = sweep.point(want);
    if row
        .values
        .iter()
        .map(|v| v.to_bits())
        .ne(point.iter().map(|v| v.to_bits()))
    {
        return Err(RowCheckError::Parameters {
            index: want,
            found: row.values.clone(),
            expected: point,
        });
    }
    Ok(())
}

/// Parses one line (without its line break) and checks it as the sweep's sample `want`.
///
/// # Errors
///
/// The line does not parse, or the row is not this sweep's sample `want`.
pub fn checked_row(
    sweep: &Sweep,
    columns: &SampleColumns,
    line: &str,
    want: u64,
) -> Result<SampleRow, RowCheckError> {
    let row = columns.parse_row(line).map_err(RowCheckError::Row)?;
    check_row(sweep, &row, want)?;
    Ok(row)
}

/// Which heading line of a journal differs from this sweep's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeadingMismatch {
    /// `"title"` or `"columns"`.
    pub what: &'static str,
    /// The journal's line (its line break and trailing blanks removed).
    pub found: String,
    /// This sweep's line.
    pub expected: String,
}

/// The journal of one sweep and shard: its heading, and the reading of its rows.
#[derive(Debug, Clone)]
pub struct Journal<'a> {
    sweep: &'a Sweep,
    columns: SampleColumns,
    range: Range<u64>,
    title: String,
    header: String,
}

impl<'a> Journal<'a> {
    /// The journal of `shard` of `sweep`.
    pub fn new(sweep: &'a Sweep, shard: Shard) -> Journal<'a> {
        let range = shard.range(sweep.len());
        let columns = SampleColumns::of(sweep);
        let title = format!(
            "# armhand sweep journal · hash {:016x} · shard {shard} · samples {}..{} of {}",
            sweep.hash(),
            range.start,
            range.end,
            sweep.len()
        );
        let header = columns.header();
        Journal {
            sweep,
            columns,
            range,
            title,
            header,
        }
    }

    /// The shard's indices.
    pub fn range(&self) -> Range<u64> {
        self.range.clone()
    }

    /// The columns of its rows.
    pub fn columns(&self) -> &SampleColumns {
        &self.columns
    }

    /// The two heading lines, each ended by a line break: what a new journal starts with.
    pub fn heading(&self) -> String {
        format!("{}\n{}\n", self.title, self.header)
    }

    /// Checks heading line `n` (0 the title, 1 the columns), given without its line break.
    ///
    /// # Errors
    ///
    /// The line is another sweep's or shard's.
    pub fn check_heading(&self, n: usize, line: &str) -> Result<(), HeadingMismatch> {
        let (expected, what) = if n == 0 {
            (&self.title, "title")
        } else {
            (&self.header, "columns")
        };
        if line.trim_end_matches('\n').trim_end_matches('\r') == expected {
            Ok(())
        } else {
            Err(HeadingMismatch {
                what,
                found: line.trim_end().to_string(),
                expected: expected.clone(),
            })
        }
    }

    /// Row `done` of the journal's body from its line `line` (with its line break): the
    /// row when the line is whole, valid and the shard's sample `range.start + done`;
    /// `None` where the valid prefix ends (a torn or foreign line, or past the shard).
    pub fn row(&self, line: &[u8], done: u64) -> Option<SampleRow> {
        let body = line.strip_suffix(b"\n")?;
        let text = std::str::from_utf8(body).ok()?;
        let text = text.strip_suffix('\r').unwrap_or(text);
        let want = self.range.start + done;
        if want >= self.range.end {
            return None;
        }
        checked_row(self.sweep, &self.columns, text, want).ok()
    }

    /// A row's line, with its line break.
    pub fn line(&self, row: &SampleRow) -> String {
        self.columns.format_row(row)
    }
}
