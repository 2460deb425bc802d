//! `armhand identify` and `armhand synth` (being built).

use crate::Failure;

/// Arguments of `armhand identify`.
#[derive(Debug, clap::Args)]
pub struct IdentifyArgs {
    /// Measurements (CSV).
    pub data: std::path::PathBuf,
}

/// Arguments of `armhand synth`.
#[derive(Debug, clap::Args)]
pub struct SynthArgs {
    /// Scenario file (TOML); without it, the embedded default scenario.
    pub scenario: Option<std::path::PathBuf>,
}

/// Runs `armhand identify`.
pub fn identify(_args: &IdentifyArgs) -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!(
        "`armhand identify` is not built yet"
    )))
}

/// Runs `armhand synth`.
pub fn synth(_args: &SynthArgs) -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!(
        "`armhand synth` is not built yet"
    )))
}
