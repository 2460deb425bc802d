//! armhand's file formats, text in and text out: what the command-line tool writes and
//! reads and the Python package returns, shared so that both give the same bytes.
//!
//! - [`scenario_toml`]: scenario TOML ↔ [`armhand::ScenarioSpec`] (the parse, the default
//!   uncertainty set filled in for the file's hand, the commented writer);
//! - [`compare`]: `compare.csv`, `compare.json` and `compare_samples.csv`;
//! - [`run_csv`]: the columns of `run.csv` (the run's trajectory), name, unit and value;
//! - [`tune`]: `tune.json`, a typed document;
//! - [`sweep_json`]: `summary.json` of a sweep, shard or merge, a typed document;
//! - [`samples`]: the columns of a sweep's sample rows (`samples.csv`, the journal,
//!   `samples.parquet`, Python's column dictionary): name, unit and value, in one table;
//! - [`journal`]: a running sweep's journal (its heading, the reading of its valid
//!   prefix), shared so that either face resumes the other's;
//! - [`identify`]: the scenario that identification writes (`identify --write`);
//! - [`identify_json`]: `identify.json`, a typed document.
//!
//! Like the library, this crate opens no file: reading paths, standard input and output
//! folders is the front ends' part.

pub mod compare;
pub mod identify;
pub mod identify_json;
pub mod journal;
pub mod run_csv;
pub mod samples;
pub mod scenario_toml;
pub mod sweep_json;
pub mod tune;

/// A typed document's file text: pretty-printed JSON with a final line break (every document's
/// `text()`). The documents are plain structs with string keys, which serialize infallibly.
pub(crate) fn pretty_json<T: serde::Serialize>(doc: &T) -> String {
    let mut text = serde_json::to_string_pretty(doc).expect("a typed document serializes");
    text.push('\n');
    text
}
