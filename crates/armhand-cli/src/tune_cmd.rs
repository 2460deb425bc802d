//! `armhand tune`: the scenario's `[tune]` problem solved by the library
//! ([`armhand::analysis::tune`]), re-evaluated out of sample, written to the output folder:
//!
//! | file | content |
//! |---|---|
//! | `tuned.toml` | the scenario with the tuned values (its `[tune]` section kept): runnable, accepted by `check` |
//! | `tune.json` | the settings, every evaluation (parameters, objective, terms, constraints, outcome counts), the best, the status, the validation rows |
//! | `tune.png`, `tune.svg` | objective and best-so-far against evaluation; each parameter against evaluation; endpoint error against peak torque over the feasible candidates, the non-dominated ones marked |
//!
//! While it runs, every evaluation is appended (one flushed JSON line of the fields
//! [`armhand_formats::tune::EVALUATION_FIELDS`] names) to `DIR/journal.jsonl`, after a title
//! line with the tune's hash. `--resume` replays the
//! journal's evaluations to the solver instead of running them again — the solver is
//! deterministic, so it asks for the same points in the same order — and the outputs are the
//! same bytes as an uninterrupted tune. The journal is removed at the end.

use crate::output::OutputSet;
use crate::{plot_tune, scenario_file, Failure};
use anyhow::anyhow;
use armhand::analysis::sweep::fnv1a64;
use armhand::analysis::tune::validation::Validation;
use armhand::analysis::tune::{
    tune, Evaluation, ObserverError, TuneError, TuneObserver, TuneProblem, TuneResult,
};
use std::fmt::Write as _;
use std::fs;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `armhand tune`.
#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Scenario file (TOML) with a `[tune]` section.
    pub scenario: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "tune")]
    pub out: PathBuf,
    /// Worker threads; default: every available core.
    #[arg(long, short = 'j', allow_negative_numbers = true, value_parser = crate::args::threads)]
    pub threads: Option<usize>,
    /// Continue the interrupted tune whose journal is in the output folder.
    #[arg(long)]
    pub resume: bool,
    /// No progress bar, no table on stdout.
    #[arg(long, short)]
    pub quiet: bool,
}

/// The journal of a running tune, in its output folder.
pub const JOURNAL: &str = "journal.jsonl";

/// The tune's identity: FNV-1a of the library version and the whole scenario (with its
/// `[tune]` section) as JSON.
pub fn tune_hash(spec: &armhand::scenario::ScenarioSpec) -> u64 {
    let json = serde_json::to_string(spec).expect("a scenario serializes");
    fnv1a64(
        format!(
            "armhand-tune/1\nlibrary={}\nscenario={json}\n",
            env!("CARGO_PKG_VERSION")
        )
        .as_bytes(),
    )
}

fn title(hash: u64) -> String {
    format!("# armhand tune journal · hash {hash:016x}")
}

/// A journal line that could not be written: the tune stops with it
/// ([`armhand::analysis::tune::TuneError::Observer`]).
#[derive(Debug)]
struct JournalWrite {
    path: PathBuf,
    source: std::io::Error,
}

impl std::fmt::Display for JournalWrite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.source)
    }
}

impl std::error::Error for JournalWrite {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// Progress bar and journal.
struct Watch {
    recorded: Vec<Evaluation>,
    journal: fs::File,
    path: PathBuf,
    bar: Option<indicatif::ProgressBar>,
}

impl TuneObserver for Watch {
    fn recorded(&mut self, index: u64) -> Option<Evaluation> {
        self.recorded.get(index as usize).cloned()
    }
    fn evaluated(&mut self, e: &Evaluation, replayed: bool) -> Result<(), ObserverError> {
        if !replayed {
            let line = armhand_formats::tune::journal_line(e);
            writeln!(self.journal, "{line}")
                .and_then(|()| self.journal.flush())
                .map_err(|source| {
                    ObserverError::new(JournalWrite {
                        path: self.path.clone(),
                        source,
                    })
                })?;
        }
        if let Some(b) = &self.bar {
            b.inc(1);
        }
        Ok(())
    }
}

/// What a folder's journal holds at its head.
enum Heading {
    /// No journal, or one whose title line is empty or torn (a kill while it was being
    /// written): treated as none, as `sweep` does.
    Nothing,
    /// A whole title line.
    Title(String),
}

/// Reads the journal's title line (bounded: [`crate::output::read_line`]); the journal must
/// be a regular file.
fn heading(path: &Path) -> Result<Heading, Failure> {
    if fs::symlink_metadata(path).is_err() {
        return Ok(Heading::Nothing);
    }
    let f = crate::output::open_input(path, "tune journal", u64::MAX)?;
    let mut r = BufReader::new(f);
    let mut line = Vec::new();
    match crate::output::read_line(&mut r, &mut line) {
        Ok(n) if n > 1 && line.last() == Some(&b'\n') => {
            let text = String::from_utf8_lossy(&line[..n - 1]).into_owned();
            let text = text.strip_suffix('\r').unwrap_or(&text).to_string();
            if text.starts_with("# armhand tune journal") {
                Ok(Heading::Title(text))
            } else {
                Ok(Heading::Nothing)
            }
        }
        _ => Ok(Heading::Nothing),
    }
}

/// Reads the journal's valid lines (a line torn by an interruption ends the prefix); its
/// title has been checked ([`heading`]).
fn read_journal(path: &Path, want_title: &str) -> Result<(Vec<Evaluation>, u64), Failure> {
    let f = crate::output::open_input(path, "tune journal", u64::MAX)?;
    let mut r = BufReader::new(f);
    let mut buf = Vec::new();
    let _title = crate::output::read_line(&mut r, &mut buf)
        .map_err(|e| Failure::BadInput(format!("cannot read {}: {e}", path.display())))?;
    let mut len = want_title.len() as u64 + 1;
    let mut evals = Vec::new();
    while let Ok(n) = crate::output::read_line(&mut r, &mut buf) {
        if n == 0 || buf.last() != Some(&b'\n') {
            break;
        }
        let Ok(line) = std::str::from_utf8(&buf[..n - 1]) else {
            break;
        };
        match armhand_formats::tune::parse_journal_line(line) {
            Ok(e) if e.index == evals.len() as u64 => {
                len += n as u64;
                evals.push(e);
            }
            _ => break,
        }
    }
    Ok((evals, len))
}

/// The files `tune` writes; the journal goes with the old folder when they are swapped in.
pub const OUTPUTS: [&str; 4] = ["tuned.toml", "tune.json", "tune.png", "tune.svg"];

/// `armhand tune`.
pub fn tune_cmd(args: &TuneArgs) -> Result<(), Failure> {
    let sc = scenario_file::load(Some(&args.scenario))?;
    let label = args.scenario.display().to_string();
    let problem = TuneProblem::new(&sc).map_err(|e| match e {
        TuneError::NoTune | TuneError::Scenario(_) | TuneError::Sweep(_) => {
            Failure::BadInput(format!("{label}: {e}"))
        }
        e => Failure::Other(anyhow!("{e}")),
    })?;
    let threads = match args.threads {
        Some(0) => return Err(Failure::BadInput("--threads must be at least 1".into())),
        Some(t) if t > crate::args::MAX_THREADS as usize => {
            return Err(Failure::BadInput(format!(
                "--threads {t}: at most {} worker threads are accepted",
                crate::args::MAX_THREADS
            )))
        }
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    // The folder is ours from the journal's first read to the swap: a second tune (or a
    // `--resume` beside another) is refused at once; what a killed one left is removed.
    let lock = crate::output::lock_folder(&args.out)?;
    let result = tune_locked(args, &sc, &problem, threads);
    if result.is_err() && lock.created {
        let _ = fs::remove_dir(&lock.folder.path);
    }
    drop(lock);
    result
}

fn tune_locked(
    args: &TuneArgs,
    sc: &armhand::scenario::Scenario,
    problem: &TuneProblem,
    threads: usize,
) -> Result<(), Failure> {
    let out = &args.out;
    let path = out.join(JOURNAL);
    let hash = tune_hash(sc.spec());
    let head = title(hash);
    let (recorded, keep) = match heading(&path)? {
        Heading::Title(_) if !args.resume => {
            return Err(Failure::BadInput(format!(
            "{} holds the journal of an unfinished tune: continue it with --resume, or remove it",
            path.display()
        )))
        }
        Heading::Title(t) if t != head => {
            return Err(Failure::BadInput(format!(
                "{} belongs to another tune (its title is {t:?}; this scenario's is {head:?}): \
                 run with the same scenario, or remove the folder to start again",
                path.display(),
            )))
        }
        Heading::Title(_) => read_journal(&path, &head)?,
        Heading::Nothing => (Vec::new(), 0),
    };
    let io = |e: std::io::Error| Failure::Other(anyhow!("cannot write {}: {e}", path.display()));
    let journal = if keep > 0 {
        let f = fs::OpenOptions::new().write(true).open(&path).map_err(io)?;
        f.set_len(keep).map_err(io)?;
        let mut f = fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(io)?;
        f.flush().map_err(io)?;
        f
    } else {
        // No journal, or one with an empty or torn title: a fresh one.
        let mut f = fs::File::create(&path).map_err(io)?;
        writeln!(f, "{head}").and_then(|()| f.flush()).map_err(io)?;
        f
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Failure::Other(anyhow!("cannot start {threads} threads: {e}")))?;
    let total = problem.spec().evaluations + 1;
    let mut watch = Watch {
        recorded,
        journal,
        path: path.clone(),
        bar: crate::progress::counting_bar(total, 0, args.quiet, "candidates"),
    };
    let started = Instant::now();
    let result = tune(problem, &pool, &mut watch).map_err(|e| Failure::Other(anyhow!("{e}")))?;
    if let Some(b) = &watch.bar {
        b.finish_and_clear();
    }
    let elapsed = started.elapsed().as_secs_f64();
    let spin = crate::progress::spinner(
        args.quiet,
        &format!(
            "tune · validation on {} and the corners",
            crate::count(problem.spec().validation_samples as u128, "sample")
        ),
    );
    let validation = problem
        .validate(&pool, &result.best().x)
        .map_err(|e| Failure::Other(anyhow!("{e}")));
    if let Some(s) = spin {
        s.finish_and_clear();
    }
    let validation = validation?;

    let mut set = OutputSet::default();
    let spec = problem.design_spec(&result.best().x);
    // The scenario as commented TOML, its `[tune]` section kept.
    set.add("tuned.toml", scenario_file::commented_toml(&spec));
    set.add(
        "tune.json",
        armhand_formats::tune::TuneJson::new(problem, &result, &validation).text(),
    );
    let fig = plot_tune::figure(problem, &result).map_err(Failure::Other)?;
    set.add("tune.png", fig.png);
    set.add("tune.svg", fig.svg);
    // One swap: the outputs appear and the journal goes together.
    let mut replaced: Vec<&str> = OUTPUTS.to_vec();
    replaced.push(JOURNAL);
    set.commit_locked(out, &replaced)?;
    drop(watch);
    if !args.quiet {
        crate::out!("{}", table(problem, &result, &validation, out))?;
        let ran = result.evaluations.len() as u64 - result.replayed;
        let samples = problem.spec().samples;
        crate::outln!(
            "{} × {} in {elapsed:.1} s · {:.2} evaluations/s · {:.0} samples/s on {}",
            crate::count(ran as u128, "evaluation"),
            crate::count(samples as u128, "sample"),
            ran as f64 / elapsed,
            (ran * samples) as f64 / elapsed,
            crate::count(threads as u128, "thread")
        )?;
    }
    if result.status == armhand::analysis::tune::TuneStatus::Infeasible {
        return Err(Failure::Fails(format!(
            "infeasible: no candidate meets every constraint (outputs written to {}; exit {})",
            out.display(),
            crate::EXIT_FAILS
        )));
    }
    Ok(())
}

fn fig(v: Option<f64>) -> String {
    match v {
        Some(v) if v.abs() >= 1e4 || (v != 0.0 && v.abs() < 1e-2) => format!("{v:.4e}"),
        Some(v) => format!("{v:.4}"),
        None => "—".into(),
    }
}

fn table(p: &TuneProblem, r: &TuneResult, v: &Validation, out: &Path) -> String {
    let s = p.spec();
    let mut t = String::new();
    let best = r.best();
    let _ = writeln!(
        t,
        "armhand {} · tune of scenario \"{}\" · {} ({} candidates × {} samples, seed {}) · {}",
        env!("CARGO_PKG_VERSION"),
        p.base().spec().name,
        s.solver.name(),
        r.evaluations.len() - 1,
        s.samples,
        s.seed,
        r.stop
    );
    let _ = writeln!(t, "status: {}", r.status.name());
    let _ = writeln!(
        t,
        "\n  parameter            scenario       tuned          bounds"
    );
    for (i, n) in p.names().iter().enumerate() {
        let _ = writeln!(
            t,
            "  {n:<20} {:<14} {:<14} [{}, {}]",
            fig(Some(p.start()[i])),
            fig(Some(best.x[i])),
            p.lower()[i],
            p.upper()[i]
        );
    }
    if r.status == armhand::analysis::tune::TuneStatus::Infeasible {
        let _ = writeln!(t, "\ninfeasible: no candidate meets every constraint; the least violated (evaluation {}):", best.index);
        for c in best.constraints.iter().filter(|c| !c.holds) {
            let _ = writeln!(
                t,
                "  {} = {} (needs {}) · violation {:.4e}",
                c.name,
                fig(c.value),
                c.bound,
                c.violation
            );
        }
    }
    let _ = writeln!(
        t,
        "\n  validation: {} (seed {}), {}; in-sample: the {}",
        crate::count(s.validation_samples as u128, "sample"),
        s.validation_seed,
        crate::count(
            v.tuned.corners.evaluation.counts.iter().sum::<u64>() as u128,
            "corner"
        ),
        crate::count(s.samples as u128, "tuning sample")
    );
    let _ = writeln!(
        t,
        "  {:<34} {:>12} {:>12} {:>12} {:>12} {:>7}",
        "figure", "scenario", "tuned", "tuned", "tuned", "z"
    );
    let _ = writeln!(
        t,
        "  {:<34} {:>12} {:>12} {:>12} {:>12} {:>7}",
        "", "validation", "validation", "in-sample", "corners", ""
    );
    for row in &v.rows {
        let label = if row.unit.is_empty() {
            row.label.clone()
        } else {
            format!("{} ({})", row.label, row.unit)
        };
        let _ = writeln!(
            t,
            "  {label:<34} {:>12} {:>12} {:>12} {:>12} {:>7}{}",
            fig(row.base_validation),
            fig(row.tuned_validation),
            fig(row.tuned_in_sample),
            fig(row.tuned_corners),
            row.z.map_or("—".into(), |z| format!("{z:+.1}")),
            if row.warn {
                "  ← beyond sampling error"
            } else {
                ""
            }
        );
    }
    let warnings: Vec<_> = v.warnings().collect();
    if !warnings.is_empty() {
        let _ = writeln!(
            t,
            "\nwarning: in-sample and validation figures disagree beyond the sampling error (|z| > {}) for: {}",
            armhand::analysis::tune::validation::WARN_Z,
            warnings.iter().map(|r| r.label.as_str()).collect::<Vec<_>>().join(", ")
        );
    }
    let _ = writeln!(
        t,
        "\nwrote {}: tuned.toml, tune.json, tune.png, tune.svg\n  run it: armhand run {}/tuned.toml",
        out.display(),
        out.display()
    );
    t
}
