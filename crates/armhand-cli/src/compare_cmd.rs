//! `armhand compare` (being built).

use crate::Failure;

/// Arguments of `armhand compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Scenario file (TOML); without it, the embedded default scenario.
    pub scenario: Option<std::path::PathBuf>,
}

/// Runs `armhand compare`.
pub fn compare(_args: &CompareArgs) -> Result<(), Failure> {
    Err(Failure::Other(anyhow::anyhow!(
        "`armhand compare` is not built yet"
    )))
}
