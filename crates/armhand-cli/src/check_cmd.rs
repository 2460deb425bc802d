//! `armhand check` (being built).

use crate::Failure;

/// Arguments of `armhand check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// Scenario file (TOML); without it, the embedded default scenario.
    pub scenario: Option<std::path::PathBuf>,
}

/// Runs `armhand check`.
pub fn check(_args: &CheckArgs) -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!(
        "`armhand check` is not built yet"
    )))
}
