//! The sweep a command's arguments name, shared by `sweep` and `compare --sweep` so that both
//! run the same samples: the sampling method as `--method` takes it, the samples table's
//! format, and the sweep of a resolved scenario with those overrides.

use crate::Failure;
use armhand::analysis::sweep::Sweep;
use armhand::scenario::uncertainty::Method;
use std::path::Path;

/// The sampling methods, as `--method` takes them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// Independent seeded draws (`--samples` of them).
    MonteCarlo,
    /// A seeded Latin hypercube of `--samples` points.
    LatinHypercube,
    /// Every corner of the box of bounds: 2^d samples.
    Corners,
    /// A full grid, `levels` values per parameter.
    Grid,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::MonteCarlo => Method::MonteCarlo,
            MethodArg::LatinHypercube => Method::LatinHypercube,
            MethodArg::Corners => Method::Corners,
            MethodArg::Grid => Method::Grid,
        }
    }
}

/// The format of a sweep's samples table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    /// CSV text (`.csv`).
    Csv,
    /// Apache Parquet (`.parquet`), the same columns with exact f64 values.
    Parquet,
}

impl TableFormat {
    /// The table's file name.
    pub fn file(self) -> &'static str {
        match self {
            TableFormat::Csv => "samples.csv",
            TableFormat::Parquet => "samples.parquet",
        }
    }

    /// The format of the table in a sweep's output folder (Parquet if only it is there).
    pub(crate) fn of_dir(dir: &Path) -> Option<TableFormat> {
        if dir.join("samples.csv").is_file() {
            Some(TableFormat::Csv)
        } else if dir.join("samples.parquet").is_file() {
            Some(TableFormat::Parquet)
        } else {
            None
        }
    }
}

/// The sweep of a resolved scenario (read from `file`, or the default) with overrides of
/// its method and levels; shared by `sweep` and `compare --sweep`, so that both run the
/// same samples.
pub(crate) fn sweep_of(
    base: armhand::scenario::Scenario,
    file: Option<&std::path::Path>,
    method: Option<MethodArg>,
    levels: Option<usize>,
    samples: Option<u64>,
    seed: u64,
) -> Result<Sweep, Failure> {
    let label = file.map_or("the default scenario".to_string(), |p| {
        p.display().to_string()
    });
    let bad = |m: String| Failure::BadInput(m);
    let mut spec = base.spec().clone();
    if let Some(m) = method {
        spec.uncertainty.method = m.into();
    }
    if let Some(l) = levels {
        spec.uncertainty.levels = l;
    }
    let base = if spec == *base.spec() {
        base
    } else {
        base.with_spec(spec)
            .map_err(|e| bad(format!("{label}: invalid scenario: {e}")))?
    };
    Sweep::new(base, samples, seed).map_err(|e| bad(format!("{label}: {e}{}", samples_hint(&e))))
}

/// The command line's words for a sample count the library refused (the library's message
/// names no flag): which option gives the count.
pub fn samples_hint(e: &armhand::analysis::sweep::SweepError) -> &'static str {
    use armhand::analysis::sweep::sampling::SamplingError as S;
    match e {
        armhand::analysis::sweep::SweepError::Sampling(S::NoSamples { .. }) => " (--samples N)",
        armhand::analysis::sweep::SweepError::Sampling(S::CountMismatch { .. }) => {
            " (leave --samples out)"
        }
        armhand::analysis::sweep::SweepError::Sampling(S::TooManySamples { .. }) => " (--samples)",
        _ => "",
    }
}
