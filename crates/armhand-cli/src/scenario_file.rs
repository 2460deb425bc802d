//! Scenario files: a path (or none, the default) in, a checked [`Scenario`] out. The TOML
//! itself, read and written, is `armhand_formats::scenario_toml`'s.

use armhand::scenario::{Scenario, ScenarioSpec};
pub use armhand_formats::scenario_toml::{commented_toml, parse, ParseError};
use std::path::Path;

use crate::Failure;

/// Reads, parses and resolves a scenario file; `None` gives the embedded default.
/// Every failure is a [`Failure::BadInput`] naming the file and the field.
pub fn load(path: Option<&Path>) -> Result<Scenario, Failure> {
    let spec = match path {
        None => ScenarioSpec::default(),
        Some(p) => {
            let bytes =
                crate::output::read_input(p, "scenario file", crate::output::MAX_SCENARIO_BYTES)?;
            let text = String::from_utf8(bytes).map_err(|e| {
                Failure::BadInput(format!(
                    "scenario file {}: not UTF-8 text: {e}",
                    p.display()
                ))
            })?;
            parse(&text).map_err(|e| Failure::BadInput(format!("{}: {e}", p.display())))?
        }
    };
    let label = path.map_or("the default scenario".to_string(), |p| {
        p.display().to_string()
    });
    Scenario::resolve(spec)
        .map_err(|e| Failure::BadInput(format!("{label}: invalid scenario: {e}")))
}
