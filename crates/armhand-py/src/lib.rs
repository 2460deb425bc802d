//! `armhand._armhand`: the native part of the Python package `armhand`.
//!
//! Every computation is the library's (`armhand`); scenario TOML, compare's files and the
//! sweep's columns are `armhand-formats`' (the library does no TOML), the crate the
//! command-line tool writes them with, so that texts and messages are the CLI's. This crate
//! only converts between Python and Rust values, releases the GIL around long calls, and
//! turns Ctrl-C into `KeyboardInterrupt`. The public API, with its docstrings, is the
//! pure-Python layer in `python/armhand/__init__.py`.

use armhand::analysis::identify::{self, Direction, Reading};
use armhand::analysis::sweep::{SampleRow, Shard, Sweep};
use armhand::operators::signal::Vec2;
use armhand::scenario::{Scenario, ScenarioSpec};
use armhand::simulation::controller::{Controller, HandLaw, SampledArmLaw};
use armhand::simulation::summary::RunSummary;
use armhand::simulation::{simulate, Metrics, Trajectory};
use armhand_formats::identify_json::{Columns, IdentifyJson, ScenarioJson};
use armhand_formats::journal::Journal;
use armhand_formats::samples::{Cell, Column};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

create_exception!(_armhand, ScenarioError, PyValueError, "A scenario that cannot be run: the message names the field, the value and the bound (the CLI's message).");
create_exception!(
    _armhand,
    InputError,
    PyValueError,
    "Input that cannot be used (a sweep's settings, identification data, a controller call)."
);

create_exception!(
    _armhand,
    OffBranchError,
    PyRuntimeError,
    "A controller's commanded pressure left the finger's operating branch: where `armhand run` ends with the outcome off-branch, `Controller.pressures` raises this (the observers not advanced)."
);

fn scenario_error(label: Option<&str>, e: impl std::fmt::Display) -> PyErr {
    match label {
        Some(l) => ScenarioError::new_err(format!("{l}: invalid scenario: {e}")),
        None => ScenarioError::new_err(format!("invalid scenario: {e}")),
    }
}

/// A validated scenario (the library's `Scenario`).
#[pyclass(module = "armhand._armhand", name = "NativeScenario", frozen)]
#[derive(Clone)]
struct PyScenario {
    inner: Scenario,
}

fn toml_of(spec: &ScenarioSpec) -> toml::Value {
    toml::Value::try_from(spec).expect("a scenario serializes to TOML")
}

fn py_of_toml(py: Python<'_>, v: &toml::Value) -> PyResult<PyObject> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        toml::Value::Array(a) => {
            let items: PyResult<Vec<PyObject>> = a.iter().map(|x| py_of_toml(py, x)).collect();
            PyList::new(py, items?)?.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, py_of_toml(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

fn toml_of_py(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.downcast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract()?, toml_of_py(&x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || v.hasattr("tolist")? {
        let v = if v.hasattr("tolist")? {
            v.call_method0("tolist")?
        } else {
            v.clone()
        };
        if !(v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>()) {
            return toml_of_py(&v);
        }
        let items: PyResult<Vec<toml::Value>> = v.try_iter()?.map(|x| toml_of_py(&x?)).collect();
        return Ok(toml::Value::Array(items?));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "cannot put a {} into a scenario",
        v.get_type().name()?
    )))
}

/// Optional fields a scenario's TOML tree leaves out when absent, which `replace` may add.
const OPTIONAL_SECTIONS: &[&str] = &["hysteresis", "initial"];

/// The parts of a TOML path: `hand.fingers[0].name` or `hand.fingers.0.name`.
fn path_parts(path: &str) -> Vec<String> {
    path.replace('[', ".")
        .replace(']', "")
        .split('.')
        .filter(|s| !s.is_empty())
        .map(String::from)
        .collect()
}

fn walk<'a>(
    mut v: &'a mut toml::Value,
    parts: &[String],
    path: &str,
) -> PyResult<&'a mut toml::Value> {
    for (n, p) in parts.iter().enumerate() {
        let here = parts[..=n].join(".");
        v = match v {
            toml::Value::Table(t) => t.get_mut(p).ok_or_else(|| {
                PyKeyError::new_err(format!("`{path}`: the scenario has no field `{here}`"))
            })?,
            toml::Value::Array(a) => {
                let i: usize = p.parse().map_err(|_| {
                    PyKeyError::new_err(format!("`{path}`: `{here}` must be an index into a list"))
                })?;
                let len = a.len();
                a.get_mut(i).ok_or_else(|| {
                    PyKeyError::new_err(format!(
                        "`{path}`: index {i} is past the list's {len} entries"
                    ))
                })?
            }
            _ => {
                return Err(PyKeyError::new_err(format!(
                    "`{path}`: `{}` is a value, not a table",
                    parts[..n].join(".")
                )))
            }
        };
    }
    Ok(v)
}

#[pymethods]
impl PyScenario {
    #[staticmethod]
    fn default() -> Self {
        PyScenario {
            inner: Scenario::paper(),
        }
    }

    /// Parses and resolves TOML text; `label` (a file name) prefixes messages as the CLI does.
    #[staticmethod]
    #[pyo3(signature = (text, label=None))]
    fn from_toml(text: &str, label: Option<&str>) -> PyResult<Self> {
        let spec = armhand_formats::scenario_toml::parse(text).map_err(|e| match label {
            Some(l) => ScenarioError::new_err(format!("{l}: {e}")),
            None => ScenarioError::new_err(e.to_string()),
        })?;
        let label = label.unwrap_or("the scenario text");
        Scenario::resolve(spec)
            .map(|inner| PyScenario { inner })
            .map_err(|e| scenario_error(Some(label), e))
    }

    fn to_toml(&self) -> String {
        armhand_formats::scenario_toml::commented_toml(self.inner.spec())
    }

    fn to_json(&self) -> String {
        serde_json::to_string(self.inner.spec()).expect("a scenario serializes")
    }

    fn get(&self, py: Python<'_>, path: &str) -> PyResult<PyObject> {
        let mut v = toml_of(self.inner.spec());
        let parts = path_parts(path);
        py_of_toml(py, walk(&mut v, &parts, path)?)
    }

    /// A new scenario with the fields of `changes` (TOML path → value) set, validated.
    fn replace(&self, changes: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut v = toml_of(self.inner.spec());
        for (k, x) in changes.iter() {
            let path: String = k.extract()?;
            let parts = path_parts(&path);
            let value = toml_of_py(&x)?;
            // An optional section a finger leaves out (`hysteresis`, its `initial`) may be
            // added; any other missing name stays a KeyError.
            if let Some((last, parent)) = parts.split_last() {
                if OPTIONAL_SECTIONS.contains(&last.as_str()) {
                    if let toml::Value::Table(t) = walk(&mut v, parent, &path)? {
                        t.insert(last.clone(), value);
                        continue;
                    }
                }
            }
            *walk(&mut v, &parts, &path)? = value;
        }
        let spec: ScenarioSpec = v.try_into().map_err(|e: toml::de::Error| {
            ScenarioError::new_err(e.to_string().trim_end().to_string())
        })?;
        self.inner
            .with_spec(spec)
            .map(|inner| PyScenario { inner })
            .map_err(|e| scenario_error(None, e))
    }

    fn samples(&self) -> usize {
        self.inner.samples()
    }

    fn step(&self) -> f64 {
        self.inner.step()
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner.spec() == other.inner.spec()
    }
}

fn json_loads(py: Python<'_>, text: &str) -> PyResult<PyObject> {
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// A typed document of `armhand_formats` (compare.json, identify.json) as the Python object
/// `json.load` gives of its file, built from the document itself (serde → Python through
/// `pythonize`), not from its text: dicts with the file's keys in the file's order, lists,
/// ints, floats, str, bool and `None`. Two of pythonize's choices are not the JSON data
/// model's and are undone here: a fixed-size array (`[f64; 2]`) becomes a tuple there and is
/// a list in the file, and a figure that is not finite stays a float there and is `null` in
/// the file (serde_json's rule).
fn document<'py, T: serde::Serialize>(py: Python<'py>, doc: &T) -> PyResult<Bound<'py, PyAny>> {
    let obj = pythonize::pythonize(py, doc).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    as_json_model(py, obj)
}

fn as_json_model<'py>(py: Python<'py>, obj: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if let Ok(t) = obj.downcast::<PyTuple>() {
        let items = t
            .iter()
            .map(|x| as_json_model(py, x))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(PyList::new(py, items)?.into_any());
    }
    if let Ok(l) = obj.downcast::<PyList>() {
        for i in 0..l.len() {
            l.set_item(i, as_json_model(py, l.get_item(i)?)?)?;
        }
    } else if let Ok(d) = obj.downcast::<PyDict>() {
        let items: Vec<_> = d.iter().collect();
        for (k, v) in items {
            d.set_item(k, as_json_model(py, v)?)?;
        }
    } else if let Ok(f) = obj.downcast::<PyFloat>() {
        if !f.value().is_finite() {
            return Ok(py.None().into_bound(py));
        }
    }
    Ok(obj)
}

/// run.csv's columns as numpy arrays, in run.csv's order: the columns' schema
/// ([`armhand_formats::run_csv::RunColumns`]) iterated, each column's values read from the
/// trajectory by its cell.
fn trajectory_dict<'py>(py: Python<'py>, tr: Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = tr.len();
    for col in armhand_formats::run_csv::RunColumns::new(tr.force.len()).columns() {
        let v: Vec<f64> = (0..n).map(|k| col.cell.of_trajectory(&tr, k)).collect();
        d.set_item(&col.name, v.into_pyarray(py))?;
    }
    Ok(d)
}

/// Runs a scenario (the GIL released): `(outcome dict, summary json text, trajectory)`.
#[pyfunction]
fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
) -> PyResult<(PyObject, PyObject, Bound<'py, PyDict>)> {
    let sc = &scenario.inner;
    let (outcome, metrics, traj) = py.allow_threads(|| {
        let mut rec = (Metrics::for_scenario(sc), Trajectory::for_scenario(sc));
        let o = simulate(sc, &mut rec);
        (o, rec.0, rec.1)
    });
    let summary = serde_json::to_string(&RunSummary::new(sc, &outcome, &metrics, None, &[]))
        .expect("summary serializes");
    let summary = json_loads(py, &summary)?;
    let outcome = summary.bind(py).get_item("outcome")?.unbind();
    Ok((outcome, summary, trajectory_dict(py, traj)?))
}

/// The best of `repeats` wall times (s) of the library's `simulate` with a `Trajectory`
/// recorder on the scenario, measured in Rust with the GIL released: the reference for the
/// speed of `run` (bench/speed.py interleaves the two).
#[pyfunction]
fn simulate_seconds(py: Python<'_>, scenario: &PyScenario, repeats: usize) -> f64 {
    let sc = &scenario.inner;
    py.allow_threads(|| {
        (0..repeats.max(1))
            .map(|_| {
                let t0 = std::time::Instant::now();
                let mut rec = (Metrics::for_scenario(sc), Trajectory::for_scenario(sc));
                let o = simulate(sc, &mut rec);
                std::hint::black_box((o, rec));
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    })
}

/// `armhand check`'s report as JSON text (the CLI's `--json`).
#[pyfunction]
#[pyo3(signature = (scenario, seed=None, pairs=None, certify_box=false, region_samples=None, cover_cells=None, budget=None))]
#[allow(clippy::too_many_arguments)]
fn check(
    py: Python<'_>,
    scenario: &PyScenario,
    seed: Option<u64>,
    pairs: Option<usize>,
    certify_box: bool,
    region_samples: Option<usize>,
    cover_cells: Option<usize>,
    budget: Option<f64>,
) -> PyResult<PyObject> {
    let mut settings = armhand::analysis::check::CheckSettings {
        certify_box,
        ..armhand::analysis::check::CheckSettings::default()
    };
    if cover_cells.is_some() && !certify_box {
        return Err(InputError::new_err(
            "`cover_cells` is the cover's (certify_box=True): without it there is no cover",
        ));
    }
    settings.cover_cells = cover_cells.unwrap_or(settings.cover_cells);
    if let Some(b) = budget {
        if !(b.is_finite() && b > 0.0 && b <= 3.2e7) {
            return Err(InputError::new_err(format!(
                "`budget` = {b}: must be a positive number of seconds, at most a year"
            )));
        }
    }
    if let Some(s) = seed {
        settings.seed = s;
    }
    settings.pairs = pairs.unwrap_or(settings.pairs);
    settings.region_samples = region_samples.unwrap_or(settings.region_samples);
    settings
        .validate()
        .map_err(|e| InputError::new_err(e.to_string()))?;
    let sc = &scenario.inner;
    // The budget's clock is the front end's (the library reads none).
    struct Deadline(Option<std::time::Instant>);
    impl armhand::analysis::check::CheckWatch for Deadline {
        fn seconds_left(&self) -> Option<f64> {
            self.0.map(|d| {
                d.saturating_duration_since(std::time::Instant::now())
                    .as_secs_f64()
            })
        }
    }
    let watch =
        Deadline(budget.map(|b| std::time::Instant::now() + std::time::Duration::from_secs_f64(b)));
    let report =
        py.allow_threads(|| armhand::analysis::check::check_watched(sc, &settings, &watch));
    #[derive(serde::Serialize)]
    struct J<'a> {
        program: armhand::simulation::summary::Program,
        #[serde(flatten)]
        report: &'a armhand::analysis::check::CheckReport,
    }
    let text = serde_json::to_string(&J {
        program: armhand::simulation::summary::PROGRAM,
        report: &report,
    })
    .expect("report serializes");
    json_loads(py, &text)
}

fn opt(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// The sweep of `armhand sweep` for these settings (the method and levels replace the
/// scenario's `uncertainty.method` and `uncertainty.levels`, as the CLI's options do).
fn build_sweep(
    py: Python<'_>,
    scenario: &PyScenario,
    samples: Option<u64>,
    seed: u64,
    method: Option<&str>,
    levels: Option<usize>,
) -> PyResult<Sweep> {
    let mut base = scenario.clone();
    let changes = PyDict::new(py);
    if let Some(m) = method {
        changes.set_item("uncertainty.method", m)?;
    }
    if let Some(l) = levels {
        changes.set_item("uncertainty.levels", l)?;
    }
    if !changes.is_empty() {
        base = base.replace(&changes)?;
    }
    Sweep::new(base.inner, samples, seed).map_err(|e| {
        // The library's message names no option: Python's words for the count.
        use armhand::analysis::sweep::sampling::SamplingError as S;
        let hint = match &e {
            armhand::analysis::sweep::SweepError::Sampling(S::NoSamples { .. }) => " (samples=N)",
            armhand::analysis::sweep::SweepError::Sampling(S::CountMismatch { .. }) => {
                " (leave samples=None)"
            }
            armhand::analysis::sweep::SweepError::Sampling(S::TooManySamples { .. }) => {
                " (samples=)"
            }
            _ => "",
        };
        InputError::new_err(format!("{e}{hint}"))
    })
}

/// A pool of `threads` workers (default: every core).
fn thread_pool(threads: Option<usize>) -> PyResult<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(InputError::new_err("`threads` = 0: must be at least 1"));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Every `64` samples and at the last: Ctrl-C becomes `KeyboardInterrupt` (which stops the
/// workers), and the progress callback sees `(done, total)`.
fn tick(done: u64, total: u64, progress: &Option<PyObject>) -> PyResult<()> {
    if done % 64 == 0 || done == total {
        Python::with_gil(|py| -> PyResult<()> {
            py.check_signals()?;
            if let Some(cb) = progress {
                cb.call1(py, (done, total))?;
            }
            Ok(())
        })?;
    }
    Ok(())
}

/// The shard `shard` names: `"K/N"`, or `None` for the whole sweep.
fn shard_of(shard: Option<&str>) -> PyResult<Shard> {
    match shard {
        None => Ok(Shard::WHOLE),
        Some(s) => {
            Shard::parse(s).map_err(|e| InputError::new_err(format!("`shard` = {s:?}: {e}")))
        }
    }
}

/// A journal opened to continue: the rows it holds (its valid prefix) and the file, cut
/// after them and positioned at its end; or a new journal with its heading.
fn open_journal(
    path: &std::path::Path,
    journal: &Journal<'_>,
    resume: bool,
) -> PyResult<(Vec<SampleRow>, std::fs::File)> {
    use std::io::{Seek, SeekFrom, Write};
    let io = |what: &str, e: std::io::Error| {
        pyo3::exceptions::PyOSError::new_err(format!("cannot {what} {}: {e}", path.display()))
    };
    let bytes = match std::fs::read(path) {
        Ok(b) => Some(b),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(io("read", e)),
    };
    // Lines with their line breaks; a journal without its two whole heading lines (a kill
    // at the start) holds no sample: it is no journal, as for `armhand sweep`.
    let lines: Vec<&[u8]> = bytes
        .as_deref()
        .map(|b| b.split_inclusive(|&c| c == b'\n').collect())
        .unwrap_or_default();
    let headed = lines.len() >= 2 && lines[..2].iter().all(|l| l.ends_with(b"\n"));
    if headed {
        if !resume {
            return Err(InputError::new_err(format!(
                "{} holds an interrupted sweep: continue it with resume=True, or remove it to start again",
                path.display()
            )));
        }
        let mut offset = 0usize;
        for (n, l) in lines[..2].iter().enumerate() {
            let text = String::from_utf8_lossy(l);
            if let Err(m) = journal.check_heading(n, &text) {
                return Err(InputError::new_err(format!(
                    "{} belongs to another sweep or shard: its {} line is\n  {}\nbut this sweep's is\n  {}\n\
                     (resume with the same scenario, samples, seed, method, levels and shard, \
                     or remove the journal to start again)",
                    path.display(),
                    m.what,
                    m.found,
                    m.expected
                )));
            }
            offset += l.len();
        }
        let mut rows = Vec::new();
        for l in &lines[2..] {
            match journal.row(l, rows.len() as u64) {
                Some(row) => rows.push(row),
                None => break,
            }
            offset += l.len();
        }
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| io("open", e))?;
        f.set_len(offset as u64).map_err(|e| io("cut", e))?;
        f.seek(SeekFrom::End(0)).map_err(|e| io("seek in", e))?;
        Ok((rows, f))
    } else {
        let mut f = std::fs::File::create(path).map_err(|e| io("create", e))?;
        f.write_all(journal.heading().as_bytes())
            .and_then(|()| f.flush())
            .map_err(|e| io("write", e))?;
        Ok((Vec::new(), f))
    }
}

/// Runs a sweep (or one shard of it): samples.csv's columns (`None` cells as NaN / empty
/// strings). With a journal, every finished sample is appended to it as `armhand sweep`
/// does, and `resume` continues from the rows it holds.
#[pyfunction]
#[pyo3(signature = (scenario, samples=None, seed=0, method=None, levels=None, threads=None, progress=None, lanes=None, shard=None, journal=None, resume=false))]
#[allow(clippy::too_many_arguments)]
fn sweep<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    samples: Option<u64>,
    seed: u64,
    method: Option<&str>,
    levels: Option<usize>,
    threads: Option<usize>,
    progress: Option<PyObject>,
    lanes: Option<usize>,
    shard: Option<&str>,
    journal: Option<std::path::PathBuf>,
    resume: bool,
) -> PyResult<(Bound<'py, PyDict>, Vec<String>)> {
    let mut sweep = build_sweep(py, scenario, samples, seed, method, levels)?;
    if let Some(l) = lanes {
        sweep = sweep
            .with_lanes(l)
            .map_err(|e| InputError::new_err(format!("`lanes` = {l}: {e}")))?;
    }
    let shard = shard_of(shard)?;
    if resume && journal.is_none() {
        return Err(InputError::new_err(
            "resume=True continues a journal: give journal=PATH",
        ));
    }
    let pool = thread_pool(threads)?;
    let book = Journal::new(&sweep, shard);
    let range = book.range();
    let (done, mut file) = match &journal {
        Some(path) => {
            let (rows, f) = open_journal(path, &book, resume)?;
            (rows, Some(std::io::BufWriter::new(f)))
        }
        None => (Vec::new(), None),
    };
    let n = range.end - range.start;
    // The columns of samples.csv (`armhand_formats::samples`): the numeric ones after the
    // outcome (`outcome_t_s` and the figures) are gathered by their cell.
    let schema = book.columns().clone();
    let numeric: Vec<&Column> = schema
        .columns()
        .iter()
        .filter(|c| matches!(c.cell, Cell::OutcomeT | Cell::Metric(_)))
        .collect();
    let dims = sweep.parameters().len();
    let mut index = Vec::with_capacity(n as usize);
    let mut values: Vec<Vec<f64>> = vec![Vec::with_capacity(n as usize); dims];
    let mut kind = Vec::with_capacity(n as usize);
    let mut detail = Vec::with_capacity(n as usize);
    let mut num: Vec<Vec<f64>> = vec![Vec::with_capacity(n as usize); numeric.len()];
    let mut take = |row: &SampleRow| {
        index.push(row.index);
        for (c, v) in values.iter_mut().zip(&row.values) {
            c.push(*v);
        }
        kind.push(row.kind.name().to_string());
        detail.push(row.detail.clone());
        for (c, col) in num.iter_mut().zip(&numeric) {
            c.push(opt(col.cell.number(row)));
        }
    };
    let first = range.start + done.len() as u64;
    for row in &done {
        take(row);
    }
    let had = done.len() as u64;
    let result = py.allow_threads(|| {
        let mut ran = 0u64;
        sweep.run_ordered(&pool, first..range.end, |row| {
            if let Some(w) = file.as_mut() {
                use std::io::Write;
                w.write_all(book.line(&row).as_bytes())
                    .and_then(|()| w.flush())
                    .map_err(|e| {
                        pyo3::exceptions::PyOSError::new_err(format!(
                            "cannot write the journal: {e}"
                        ))
                    })?;
            }
            take(&row);
            ran += 1;
            tick(had + ran, n, &progress)
        })
    });
    result?;
    if let Some(w) = file {
        w.into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .map_err(|e| {
                pyo3::exceptions::PyOSError::new_err(format!("cannot write the journal: {e}"))
            })?;
    }
    // Set in this order (the index, the parameters, the text columns, the numbers); the
    // list of names returned is the files' order.
    let d = PyDict::new(py);
    let mut parameters = values.into_iter();
    for col in schema.columns() {
        match col.cell {
            Cell::Sample => d.set_item(&col.name, std::mem::take(&mut index).into_pyarray(py))?,
            Cell::Parameter(_) => {
                let c = parameters.next().unwrap_or_default();
                d.set_item(&col.name, c.into_pyarray(py))?
            }
            _ => {}
        }
    }
    for col in schema.columns() {
        match col.cell {
            Cell::Outcome => d.set_item(&col.name, std::mem::take(&mut kind))?,
            Cell::OutcomeDetail => d.set_item(&col.name, std::mem::take(&mut detail))?,
            _ => {}
        }
    }
    for (col, c) in numeric.iter().zip(num) {
        d.set_item(&col.name, c.into_pyarray(py))?;
    }
    Ok((d, schema.names()))
}

fn direction_name(d: Direction) -> &'static str {
    d.name()
}

/// Fits eq. (5) to readings given as columns; `direction` may be `None` (inferred per sweep
/// from the order taken, as the CLI does). Returns identify.json's document
/// ([`armhand_formats::identify_json::IdentifyJson`], the one `armhand identify` writes) as
/// Python objects: its `data` is `the table`, its `columns` the names the columns were
/// taken by (`columns`: finger, sweep, pressure, force, direction or `None`), its `files`
/// empty (nothing but the `write` scenario is written, which `scenario` names).
#[pyfunction]
#[pyo3(signature = (finger, sweep, pressure, force, direction=None, confidence=0.95, delta_quantile=0.95, pi_thresholds=8, pi_span=0.25, bootstrap=1000, bootstrap_seed=1, origin_alpha=1e-6, noise_alpha=0.01, scenario=None, write=None, delta="max", true_delta="bound", columns=None))]
#[allow(clippy::too_many_arguments)]
fn identify_fit(
    py: Python<'_>,
    finger: Vec<u64>,
    sweep: Vec<u64>,
    pressure: PyReadonlyArray1<'_, f64>,
    force: PyReadonlyArray1<'_, f64>,
    direction: Option<Vec<String>>,
    confidence: f64,
    delta_quantile: f64,
    pi_thresholds: i64,
    pi_span: f64,
    bootstrap: i64,
    bootstrap_seed: u64,
    origin_alpha: f64,
    noise_alpha: f64,
    scenario: Option<PyRef<'_, PyScenario>>,
    write: Option<std::path::PathBuf>,
    delta: &str,
    true_delta: &str,
    columns: Option<(String, String, String, String, Option<String>)>,
) -> PyResult<PyObject> {
    // The written scenario's choices, named as `armhand identify --delta` / `--true-delta`.
    let choice = match delta {
        "max" => identify::DeltaChoice::Max,
        "quantile" => identify::DeltaChoice::Quantile,
        other => {
            return Err(InputError::new_err(format!(
                "delta = {other:?}: must be \"max\" or \"quantile\""
            )))
        }
    };
    let truth = match true_delta {
        "bound" => identify::TrueDeviation::AtBound,
        "keep" => identify::TrueDeviation::Keep,
        "zero" => identify::TrueDeviation::Zero,
        other => {
            return Err(InputError::new_err(format!(
                "true_delta = {other:?}: must be \"bound\", \"keep\" or \"zero\""
            )))
        }
    };
    if scenario.is_some() && write.is_none() {
        return Err(InputError::new_err(
            "scenario= is the base of the written scenario: give write=PATH too",
        ));
    }
    // Counts arrive as Python ints of any sign: a negative one is named with its bound here
    // (the library checks the rest).
    let count = |name: &str, v: i64, hi: usize| -> PyResult<usize> {
        usize::try_from(v)
            .ok()
            .filter(|c| (1..=hi).contains(c))
            .ok_or_else(|| {
                InputError::new_err(format!("{name} = {v}: must be a whole number in 1 … {hi}"))
            })
    };
    let pi = identify::PiSettings {
        thresholds: count(
            "pi_thresholds",
            pi_thresholds,
            armhand::model::hysteresis::MAX_PLAYS,
        )?,
        span: pi_span,
        bootstrap: count("bootstrap", bootstrap, identify::pi::MAX_BOOTSTRAP)?,
        seed: bootstrap_seed,
    };
    let pressure = pressure.as_slice()?.to_vec();
    let force = force.as_slice()?.to_vec();
    let n = pressure.len();
    if finger.len() != n || sweep.len() != n || force.len() != n {
        return Err(InputError::new_err("the columns must have the same length"));
    }
    let dirs: Option<Vec<Direction>> = direction
        .map(|d| {
            d.iter()
                .enumerate()
                .map(|(i, s)| {
                    Direction::parse(s).ok_or_else(|| {
                        InputError::new_err(format!(
                            "direction `{s}` of reading {i}: must be rising or falling"
                        ))
                    })
                })
                .collect::<PyResult<Vec<_>>>()
        })
        .transpose()?;
    if dirs.as_ref().is_some_and(|d| d.len() != n) {
        return Err(InputError::new_err("the columns must have the same length"));
    }
    let mut readings: Vec<Reading> = (0..n)
        .map(|i| Reading {
            finger: finger[i],
            sweep: sweep[i],
            direction: dirs.as_ref().map_or(Direction::Rising, |d| d[i]),
            pressure: pressure[i],
            force: force[i],
        })
        .collect();
    if dirs.is_none() {
        // Per (finger, sweep), in the order taken, as `armhand identify` reads a file
        // without a direction column.
        identify::infer_sweep_directions(&mut readings);
    }
    let settings = identify::Settings {
        confidence,
        delta_quantile,
        origin_alpha,
        noise_alpha,
        pi,
    };
    let fit = py
        .allow_threads(|| identify::identify(&readings, &settings))
        .map_err(|e| InputError::new_err(e.to_string()))?;
    // The scenario `armhand identify --write` writes, from the same text function.
    let mut written: Option<(ScenarioSpec, &str)> = None;
    if let Some(path) = &write {
        let (base, base_label) = match &scenario {
            Some(s) => (s.inner.spec().clone(), "the given scenario"),
            None => (ScenarioSpec::default(), "the default scenario"),
        };
        let spec = identify::apply_to_scenario(&base, &fit, choice, truth)
            .map_err(|e| InputError::new_err(format!("the readings into {base_label}: {e}")))?;
        let text = armhand_formats::identify::identified_scenario_toml(
            "armhand.identify",
            base_label,
            &spec,
            &fit,
            choice,
            truth,
            delta_quantile,
        );
        std::fs::write(path, text).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })?;
        written = Some((spec, base_label));
    }
    // The fingers are named as `armhand identify` names them: by the written scenario's
    // fingers, else by their labels.
    let finger_names: Vec<String> = match &written {
        Some((spec, _)) => spec.hand.fingers.iter().map(|f| f.name.clone()).collect(),
        None => fit
            .fingers
            .iter()
            .map(|f| format!("finger {}", f.label))
            .collect(),
    };
    let (fc, sc, pc, yc, dc) = columns.unwrap_or_else(|| {
        let name = |s: &str| s.to_string();
        (
            name("finger"),
            name("sweep"),
            name("pressure_kPa"),
            name("force_N"),
            dirs.is_some().then(|| name("direction")),
        )
    });
    let doc = IdentifyJson::new(
        "the table".to_string(),
        &fit,
        Columns {
            finger: &fc,
            sweep: &sc,
            pressure: &pc,
            force: &yc,
            direction: if dirs.is_some() { dc.as_deref() } else { None },
        },
        &settings,
        &finger_names,
        written.as_ref().map(|(spec, base_label)| {
            ScenarioJson::new(
                base_label.to_string(),
                write
                    .as_deref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default(),
                spec,
                &fit,
                choice,
                truth,
            )
        }),
        Vec::new(),
    );
    Ok(document(py, &doc)?.unbind())
}

/// Synthetic readings from a scenario's true gains: the columns of `armhand synth`'s CSV.
#[pyfunction]
#[pyo3(signature = (scenario, sweeps=50, seed=1, noise=0.005, drift=0.0, hysteresis=None, pi=false))]
#[allow(clippy::too_many_arguments)]
fn synth<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    sweeps: usize,
    seed: u64,
    noise: f64,
    drift: f64,
    hysteresis: Option<f64>,
    pi: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sections: Vec<_> = if pi {
        let s: Vec<_> = scenario
            .inner
            .spec()
            .hand
            .fingers
            .iter()
            .map(|f| f.hysteresis.clone())
            .collect();
        if s.iter().all(Option::is_none) {
            return Err(InputError::new_err(
                "pi=True: the scenario has no [hand.fingers.hysteresis] section",
            ));
        }
        s
    } else {
        Vec::new()
    };
    let truth: Vec<_> = scenario
        .inner
        .spec()
        .hand
        .fingers
        .iter()
        .map(|f| f.truth())
        .collect();
    let spec = identify::SynthSpec {
        sweeps,
        noise,
        drift,
        hysteresis,
        seed,
        ..identify::SynthSpec::default()
    };
    let rs = py
        .allow_threads(|| {
            let refs: Vec<_> = sections.iter().map(Option::as_ref).collect();
            identify::synthesize_pi(&truth, &refs, &spec)
        })
        .map_err(|e| InputError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item(
        "finger",
        rs.iter()
            .map(|r| r.finger)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "sweep",
        rs.iter()
            .map(|r| r.sweep)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "direction",
        rs.iter()
            .map(|r| direction_name(r.direction))
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "pressure_kPa",
        rs.iter()
            .map(|r| r.pressure)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "force_N",
        rs.iter()
            .map(|r| r.force)
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    Ok(d)
}

/// One row's curve `(t, y)` as numpy arrays.
type Curve<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A table of compare's ([`armhand_formats::compare::Table`]) as Python's column
/// dictionary, iterating its columns: numbers (whole numbers too) as float64 arrays with NaN
/// for an empty cell, labels as lists of str.
fn table_dict<'py>(
    py: Python<'py>,
    table: &armhand_formats::compare::Table,
) -> PyResult<Bound<'py, PyDict>> {
    use armhand_formats::compare::Data;
    let d = PyDict::new(py);
    for col in &table.columns {
        match &col.data {
            Data::Index(v) => d.set_item(
                &col.name,
                v.iter()
                    .map(|&i| i as f64)
                    .collect::<Vec<_>>()
                    .into_pyarray(py),
            )?,
            Data::Number(v) => d.set_item(
                &col.name,
                v.iter()
                    .map(|c| c.unwrap_or(f64::NAN))
                    .collect::<Vec<_>>()
                    .into_pyarray(py),
            )?,
            Data::Text(v) => d.set_item(&col.name, v.to_vec())?,
        }
    }
    Ok(d)
}

/// The texts of compare.csv and compare.json, compare.json's document, compare.csv's
/// columns and each row's curve.
type CompareOut<'py> = (
    String,
    String,
    Bound<'py, PyAny>,
    Bound<'py, PyDict>,
    Vec<Curve<'py>>,
);

/// `armhand compare` on the scenario (the GIL released): the texts of compare.csv and
/// compare.json it writes, compare.json's document as Python objects (from the typed
/// document that the text is printed from), compare.csv's columns (a dict, from the rows
/// through the columns' schema), and each row's curve `(t, y)` (the endpoint error for an
/// arm row, the largest force error for a hand row).
#[pyfunction]
fn compare<'py>(py: Python<'py>, scenario: &PyScenario) -> PyResult<CompareOut<'py>> {
    use armhand_formats::compare as compare_files;
    let sc = &scenario.inner;
    let (csv, table, rows, comp) = py.allow_threads(|| {
        let rows = armhand::analysis::compare::compare(sc);
        let comp = armhand::analysis::compare::compensation_rows(sc, false);
        (
            compare_files::csv(&rows),
            compare_files::table(&rows),
            rows,
            comp,
        )
    });
    let doc = compare_files::CompareJson::new(sc, &rows, &comp, &compare_files::OUTPUTS);
    let (json, obj) = (doc.text(), document(py, &doc)?);
    let curves = rows
        .into_iter()
        .map(|r| {
            let part = r.controller.part();
            let c = r.curves.expect("kept by compare");
            let y = c.of_loop(part).to_vec();
            (c.t.into_pyarray(py), y.into_pyarray(py))
        })
        .collect();
    Ok((csv, json, obj, table_dict(py, &table)?, curves))
}

/// The texts of compare.csv, compare_samples.csv and compare.json over a sweep,
/// compare.json's document, and the two tables' columns.
type CompareSweepOut<'py> = (
    String,
    String,
    String,
    Bound<'py, PyAny>,
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
);

/// `armhand compare --sweep` (the GIL released, Ctrl-C stops the workers): the texts of
/// compare.csv, compare_samples.csv and compare.json it writes, compare.json's document as
/// Python objects (from the typed document the text is printed from), and the columns of
/// compare.csv and compare_samples.csv (dicts, from the rows through the columns' schemas).
#[pyfunction]
#[pyo3(signature = (scenario, samples=None, seed=0, method=None, levels=None, threads=None, progress=None, lanes=None))]
#[allow(clippy::too_many_arguments)]
fn compare_sweep<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    samples: Option<u64>,
    seed: u64,
    method: Option<&str>,
    levels: Option<usize>,
    threads: Option<usize>,
    progress: Option<PyObject>,
    lanes: Option<usize>,
) -> PyResult<CompareSweepOut<'py>> {
    use armhand::analysis::compare::{self as lib, MAX_COMPARE_SAMPLES};
    use armhand_formats::compare as compare_files;
    let mut sweep = build_sweep(py, scenario, samples, seed, method, levels)?;
    if let Some(l) = lanes {
        sweep = sweep
            .with_lanes(l)
            .map_err(|e| InputError::new_err(format!("`lanes` = {l}: {e}")))?;
    }
    if sweep.len() > MAX_COMPARE_SAMPLES {
        return Err(InputError::new_err(format!(
            "compare --sweep: {} samples; at most {MAX_COMPARE_SAMPLES} are accepted",
            sweep.len()
        )));
    }
    let pool = thread_pool(threads)?;
    let n = sweep.len();
    let (csv, samples_csv, table, samples_table, rows) = py.allow_threads(|| {
        let mut done = 0u64;
        let samples = lib::run_sweep(&sweep, &pool, |_| {
            done += 1;
            tick(done, n, &progress)
        })?;
        let rows = lib::summarise(&samples);
        Ok::<_, PyErr>((
            compare_files::sweep_csv(&rows, n),
            compare_files::samples_csv(&sweep, &samples),
            compare_files::sweep_table(&rows, n),
            compare_files::samples_table(&sweep, &samples),
            rows,
        ))
    })?;
    let doc = compare_files::CompareSweepJson::new(&sweep, &rows, &compare_files::SWEEP_OUTPUTS);
    Ok((
        csv,
        samples_csv,
        doc.text(),
        document(py, &doc)?,
        table_dict(py, &table)?,
        table_dict(py, &samples_table)?,
    ))
}

/// The scenario's arm law and hand loops, stepped by the caller.
#[pyclass(module = "armhand._armhand", name = "NativeController")]
struct PyController {
    inner: Controller,
    out: Vec<f64>,
}

fn controller_err(e: armhand::simulation::controller::ControllerError) -> PyErr {
    match e {
        armhand::simulation::controller::ControllerError::OffBranch { .. } => {
            OffBranchError::new_err(e.to_string())
        }
        e => InputError::new_err(e.to_string()),
    }
}

#[pymethods]
impl PyController {
    #[new]
    fn new(scenario: &PyScenario) -> Self {
        let inner = Controller::new(&scenario.inner);
        let n = inner.hand.len();
        PyController {
            inner,
            out: vec![0.0; n],
        }
    }

    #[pyo3(signature = (t, q1, q2, dq1, dq2, integral=None))]
    #[allow(clippy::too_many_arguments)]
    fn torques(
        &mut self,
        t: f64,
        q1: f64,
        q2: f64,
        dq1: f64,
        dq2: f64,
        integral: Option<(f64, f64)>,
    ) -> PyResult<(f64, f64)> {
        let (q, dq) = (Vec2::new(q1, q2), Vec2::new(dq1, dq2));
        let tau = match integral {
            Some((i1, i2)) => self
                .inner
                .torques_with_integral(t, q, dq, Vec2::new(i1, i2)),
            None => self.inner.torques(t, q, dq),
        }
        .map_err(controller_err)?;
        Ok((tau[0], tau[1]))
    }

    fn period(&self) -> Option<f64> {
        self.inner.arm.period()
    }

    fn pressures(&mut self, t: f64, forces: Vec<f64>) -> PyResult<Vec<f64>> {
        self.inner
            .pressures(t, &forces, &mut self.out)
            .map_err(controller_err)?;
        Ok(self.out.clone())
    }

    fn affine(&self, t: f64) -> Vec<(f64, f64)> {
        let r = self.inner.force_reference(t);
        self.inner
            .hand
            .iter()
            .map(|h: &HandLaw| h.affine(r, 0.0))
            .collect()
    }

    fn force_reference(&self, t: f64) -> f64 {
        self.inner.force_reference(t)
    }

    fn reference(&self, t: f64) -> PyResult<(f64, f64, f64, f64)> {
        let r = self
            .inner
            .arm
            .reference(t)
            .map_err(|e| InputError::new_err(e.to_string()))?;
        Ok((r.w[0], r.w[1], r.dw[0], r.dw[1]))
    }

    fn integral(&self) -> (f64, f64) {
        let i = self.inner.arm.integral();
        (i[0], i[1])
    }

    fn estimates(&self) -> Vec<f64> {
        self.inner.hand.iter().map(|h| h.estimate()).collect()
    }

    fn reset(&mut self) {
        self.inner.reset();
    }
}

/// The scenario's true plant, for a loop driven from Python.
/// The generalized Prandtl–Ishlinskii operator `Γ[v] = gain·v + Σ w_i F_{r_i}[v]`
/// (`armhand::model::hysteresis`, docs/hysteresis.md), stepped one input at a time: the hysteresis
/// a hysteretic finger adds to eq. (5).
#[pyclass(module = "armhand", name = "PrandtlIshlinskii")]
struct PyPrandtlIshlinskii {
    inner: armhand::model::hysteresis::PrandtlIshlinskii,
}

#[pymethods]
impl PyPrandtlIshlinskii {
    /// `gain` (the linear weight), `thresholds` (strictly ascending, ≥ 0), `weights` (one per
    /// threshold), `initial` (the plays' states; default the virgin state 0). At most 256
    /// plays; a bad value raises InputError naming the field, the value and the bound.
    #[new]
    #[pyo3(signature = (gain, thresholds, weights, initial=None))]
    fn new(
        gain: f64,
        thresholds: Vec<f64>,
        weights: Vec<f64>,
        initial: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        armhand::model::hysteresis::PrandtlIshlinskii::new(
            gain,
            &thresholds,
            &weights,
            initial.as_deref(),
        )
        .map(|inner| PyPrandtlIshlinskii { inner })
        .map_err(|e| InputError::new_err(e.to_string()))
    }

    /// The output for the next input `v`.
    fn step(&mut self, v: f64) -> f64 {
        self.inner.advance(v)
    }

    /// The outputs for the inputs in order (a 1-D array), stepping the operator.
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        inputs: PyReadonlyArray1<'py, f64>,
    ) -> Bound<'py, PyArray1<f64>> {
        let out: Vec<f64> = inputs
            .as_array()
            .iter()
            .map(|&v| self.inner.advance(v))
            .collect();
        out.into_pyarray(py)
    }

    /// Back to the initial state.
    fn reset(&mut self) {
        armhand::operators::CausalOperator::reset(&mut self.inner);
    }

    /// The exact inverse (a Prandtl–Ishlinskii operator of its own), from the current state;
    /// InputError unless `gain` > 0 and every loading slope is positive.
    fn inverse(&self) -> PyResult<Self> {
        self.inner
            .inverse()
            .map(|inner| PyPrandtlIshlinskii { inner })
            .map_err(|e| InputError::new_err(e.to_string()))
    }

    /// The Lipschitz constant `|gain| + Σ |w_i|`.
    #[getter]
    fn lipschitz(&self) -> f64 {
        self.inner.lipschitz()
    }

    /// The linear weight.
    #[getter]
    fn gain(&self) -> f64 {
        self.inner.gain()
    }

    /// The thresholds `r_i`.
    #[getter]
    fn thresholds(&self) -> Vec<f64> {
        self.inner.thresholds().to_vec()
    }

    /// The weights `w_i`.
    #[getter]
    fn weights(&self) -> Vec<f64> {
        self.inner.weights().to_vec()
    }

    /// The plays' current outputs `z_i`.
    #[getter]
    fn plays(&self) -> Vec<f64> {
        self.inner.plays().to_vec()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "PrandtlIshlinskii(gain={:?}, thresholds={:?}, weights={:?})",
            self.inner.gain(),
            self.inner.thresholds(),
            self.inner.weights()
        )
    }
}

#[pyclass(module = "armhand._armhand", name = "NativePlant", frozen)]
struct PyPlant {
    sc: Scenario,
}

#[pymethods]
impl PyPlant {
    #[new]
    fn new(scenario: &PyScenario) -> Self {
        PyPlant {
            sc: scenario.inner.clone(),
        }
    }

    /// `θ̈` of the true arm under the total torque `τ` (N·m).
    fn arm_acceleration(
        &self,
        q1: f64,
        q2: f64,
        dq1: f64,
        dq2: f64,
        tau1: f64,
        tau2: f64,
    ) -> (f64, f64) {
        let a = self.sc.arm_truth().forward_dynamics(
            &Vec2::new(q1, q2),
            &Vec2::new(dq1, dq2),
            &Vec2::new(tau1, tau2),
        );
        (a[0], a[1])
    }

    fn disturbance_torque(&self, t: f64) -> f64 {
        self.sc.spec().arm.disturbance.at(t)
    }

    fn pressure_disturbance(&self, t: f64) -> f64 {
        self.sc.spec().hand.disturbance.at(t)
    }

    /// The true force of finger `i` (0-based) at actuator pressure `v` (kPa), N.
    fn finger_force(&self, i: usize, v: f64) -> PyResult<f64> {
        use armhand::operators::Operator;
        let f = self.sc.spec().hand.fingers.get(i).ok_or_else(|| {
            InputError::new_err(format!(
                "finger index {i}: the scenario has {} fingers",
                self.sc.spec().hand.fingers.len()
            ))
        })?;
        Ok(armhand::model::finger::ForceModel { gains: f.truth() }.apply(&v))
    }

    fn true_gains(&self) -> Vec<(f64, f64)> {
        self.sc
            .spec()
            .hand
            .fingers
            .iter()
            .map(|f| (f.truth().positive, f.truth().negative))
            .collect()
    }

    fn forward_kinematics(&self, q1: f64, q2: f64) -> (f64, f64) {
        let p = self.sc.links().forward(&Vec2::new(q1, q2));
        (p[0], p[1])
    }

    fn initial_angles(&self) -> (f64, f64) {
        let r = self.sc.tables().r1[0].w;
        (r[0], r[1])
    }

    fn true_z(&self) -> (f64, f64, f64) {
        let z = self.sc.arm_truth().z;
        (z[0], z[1], z[2])
    }
}

#[pymodule]
fn _armhand(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("OffBranchError", m.py().get_type::<OffBranchError>())?;
    m.add("__version__", armhand::simulation::summary::PROGRAM.version)?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyPlant>()?;
    m.add_class::<PyPrandtlIshlinskii>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(identify_fit, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    m.add_function(wrap_pyfunction!(compare, m)?)?;
    m.add_function(wrap_pyfunction!(compare_sweep, m)?)?;
    Ok(())
}
