//! `armhand sweep` and `armhand merge` (being built).

use crate::Failure;

/// Arguments of `armhand sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Scenario file (TOML); without it, the embedded default scenario.
    pub scenario: Option<std::path::PathBuf>,
}

/// Arguments of `armhand merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard output folders.
    pub dirs: Vec<std::path::PathBuf>,
}

/// Runs `armhand sweep`.
pub fn sweep(_args: &SweepArgs) -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!(
        "`armhand sweep` is not built yet"
    )))
}

/// Runs `armhand merge`.
pub fn merge(_args: &MergeArgs) -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!(
        "`armhand merge` is not built yet"
    )))
}
