//! `armhand sweep` and `armhand merge`: a scenario run across its declared uncertainty set,
//! on one machine (all cores) or in shards joined afterwards.
//!
//! While a sweep runs, every finished sample is appended, in index order, to
//! `journal.csv` in the output folder (one flushed line per sample: the line it will have
//! in `samples.csv`). An interrupted sweep (Ctrl-C, a kill, a lost node) keeps every sample
//! up to the first unfinished one; `--resume` checks that the journal belongs to the same
//! sweep (its hash and shard), drops a torn last line, and runs the rest. When all samples
//! are done the outputs are made from the journal alone, so a resumed sweep ends with the
//! same bytes as an uninterrupted one, and the journal is removed:
//!
//! | file | content |
//! |---|---|
//! | `samples.csv` | one row per sample: index, the sampled parameters, outcome, metrics |
//! | `summary.json` | the sweep's identity, counts per outcome, quantiles, the worst samples with the command that reruns one |
//! | `sweep.png`, `sweep.svg` | histograms of the errors, and each error against each parameter, failures marked |
//! | `worst.toml` | the whole scenario of the worst sample, for `armhand run` |
//!
//! A shard (`--shard K/N`) writes the same files for its part; `armhand merge` joins the
//! parts of one sweep (same hash, every index exactly once) into the outputs the unsharded
//! sweep writes, byte for byte.

use crate::output::{lock_folder, remove_stale_temporaries, Staging};
use crate::progress::progress_bar;
use crate::sweep_args::{sweep_of, MethodArg, TableFormat};
use crate::{parquet_table, plot_sweep, scenario_file, summary, Failure};
use anyhow::{anyhow, Context as _};
use armhand::analysis::sweep::{
    shard_coverage, CoverageError, OutcomeKind, SampleRow, Shard, Sweep, SweepReport,
};
use armhand::scenario::{Scenario, ScenarioSpec};
use armhand_formats::journal::{check_row, checked_row, Journal};
use armhand_formats::samples::SampleColumns;
use armhand_formats::sweep_json::SweepSummaryJson;
use serde_json::Value;
use std::fmt::Write as _;
use std::fs;
use std::io::{BufRead, BufReader, BufWriter, Read as _, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `armhand sweep`.
#[derive(Debug, clap::Args)]
pub struct SweepArgs {
    /// Scenario file (TOML, `-` for standard input); without it, the embedded default scenario (the paper's
    /// uncertainty set: each arm δ in [−0.5, 0.5], each finger Δ in [−0.02, 0.02] N/kPa).
    pub scenario: Option<PathBuf>,
    /// Number of samples for monte-carlo and latin-hypercube. Corners and grid determine
    /// their own count (2^d, levels^d); leave it out for them, or give exactly that count.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::args::whole::<0, { u64::MAX }>)]
    pub samples: Option<u64>,
    /// Base seed: sample i's parameters are a function of the seed and i alone.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = crate::args::seed)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "sweep")]
    pub out: PathBuf,
    /// Sampling method; default: the scenario's `uncertainty.method`.
    #[arg(long, value_enum)]
    pub method: Option<MethodArg>,
    /// Values per parameter of a grid; default: the scenario's `uncertainty.levels`.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::args::whole_usize::<0, { u64::MAX }>)]
    pub levels: Option<usize>,
    /// Worker threads; default: every available core.
    #[arg(long, short = 'j', allow_negative_numbers = true, value_parser = crate::args::threads)]
    pub threads: Option<usize>,
    /// Samples run side by side in SIMD lanes: 1, 2 or 4. The rows are the same to the bit
    /// whatever the width (docs/numerics.md); only the time differs.
    #[arg(long, default_value_t = armhand::numerics::lanes::DEFAULT_WIDTH, allow_negative_numbers = true, value_parser = crate::args::lanes)]
    pub lanes: usize,
    /// Continue the interrupted sweep whose journal is in the output folder.
    #[arg(long)]
    pub resume: bool,
    /// Run only part K of N (1 ≤ K ≤ N) of the samples; join the parts with `armhand merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Print nothing on success (no progress bar, no summary).
    #[arg(long, short)]
    pub quiet: bool,
    /// Format of the samples table: `samples.csv` or `samples.parquet` (the same columns,
    /// exact f64 values).
    #[arg(long, value_enum, default_value_t = TableFormat::Csv)]
    pub format: TableFormat,
    /// Rerun every sample that did not complete with the error-controlled integrator at
    /// tolerances 100 times tighter, write `verified.csv` and say how many verdicts changed.
    #[arg(long)]
    pub verify_failures: bool,
}

/// Arguments of `armhand merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// The output folders of the shards of one sweep.
    #[arg(required = true, num_args = 1..)]
    pub dirs: Vec<PathBuf>,
    /// Output folder of the joined sweep.
    #[arg(long)]
    pub out: PathBuf,
    /// Format of the joined samples table; default: that of the first shard.
    #[arg(long, value_enum)]
    pub format: Option<TableFormat>,
    /// Print nothing on success.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Most worker threads `--threads` accepts (starting thousands of threads takes longer
/// than the work they would share).
pub const MAX_THREADS: usize = crate::args::MAX_THREADS as usize;

/// The journal of a running sweep, in its output folder.
pub const JOURNAL: &str = "journal.csv";
/// The files a finished sweep (or shard) writes.
pub const OUTPUTS: [&str; 5] = [
    "samples.csv",
    "summary.json",
    "sweep.png",
    "sweep.svg",
    "worst.toml",
];

fn bad(m: impl Into<String>) -> Failure {
    Failure::BadInput(m.into())
}

// ---------------------------------------------------------------------------------------
// Rows.

// The columns, header, rows' text and their reading are `armhand_formats::samples`'
// (`SampleColumns`), shared with `samples.parquet` and the Python package.

// ---------------------------------------------------------------------------------------
// Sweep.

/// The scenario of a sweep with the command line's overrides of method and levels.
fn configured(args: &SweepArgs) -> Result<Sweep, Failure> {
    let base = scenario_file::load(args.scenario.as_deref())?;
    sweep_of(
        base,
        args.scenario.as_deref(),
        args.method,
        args.levels,
        args.samples,
        args.seed,
    )
}

/// Reads the journal's valid prefix: returns how many samples it holds and its length in
/// bytes up to the end of the last whole, valid row.
fn scan_journal(path: &Path, journal: &Journal) -> Result<(u64, u64), Failure> {
    let file = crate::output::open_input(path, "sweep journal", u64::MAX)?;
    let mut r = BufReader::new(file);
    let mut line = Vec::new();
    let read_line = |r: &mut BufReader<fs::File>, line: &mut Vec<u8>| {
        crate::output::read_line(r, line)
            .map_err(|e| bad(format!("cannot read {}: {e}", path.display())))
    };
    let mut offset = 0u64;
    for heading in 0..2 {
        let n = read_line(&mut r, &mut line)?;
        let text = String::from_utf8_lossy(&line);
        if let Err(m) = journal.check_heading(heading, &text) {
            return Err(bad(format!(
                "{} belongs to another sweep or shard: its {} line is\n  {}\nbut this sweep's is\n  {}\n\
                 (resume with the same scenario, --samples, --seed, --method, --levels and --shard, \
                 or remove the journal to start again)",
                path.display(),
                m.what,
                m.found,
                m.expected
            )));
        }
        offset += n as u64;
    }
    let mut done = 0u64;
    loop {
        let n = read_line(&mut r, &mut line)?;
        // The end, a line torn by the interruption, or one that is not the next sample.
        if n == 0 || journal.row(&line[..n], done).is_none() {
            break;
        }
        done += 1;
        offset += n as u64;
    }
    Ok((done, offset))
}

/// Runs `armhand sweep`.
pub fn sweep(args: &SweepArgs) -> Result<(), Failure> {
    let sweep = configured(args)?
        .with_lanes(args.lanes)
        .map_err(|e| bad(format!("--lanes: {e}")))?;
    let shard = match &args.shard {
        None => Shard::WHOLE,
        Some(s) => Shard::parse(s).map_err(|e| bad(format!("--shard: {e}")))?,
    };
    let threads = match args.threads {
        Some(0) => return Err(bad("--threads must be at least 1")),
        Some(t) if t > MAX_THREADS => {
            return Err(bad(format!(
                "--threads {t}: at most {MAX_THREADS} worker threads are accepted"
            )))
        }
        Some(t) => t,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let range = shard.range(sweep.len());

    // The folder is ours until the outputs are committed: a second sweep is refused here.
    let out = &args.out;
    let lock = lock_folder(out)?;
    let result = run_locked(args, &sweep, shard, range, threads);
    if result.is_err() && lock.created {
        let _ = fs::remove_dir(out);
    }
    drop(lock);
    result
}

fn run_locked(
    args: &SweepArgs,
    sweep: &Sweep,
    shard: Shard,
    range: Range<u64>,
    threads: usize,
) -> Result<(), Failure> {
    let out = &args.out;
    let journal = out.join(JOURNAL);
    let book = Journal::new(sweep, shard);
    let columns = book.columns();
    remove_stale_temporaries(out);

    // Decide where to start before anything is written. A journal without its two
    // heading lines (a disk full or a kill at the start) holds no sample: it is no journal.
    let start_done = if journal.exists() && journal_has_heading(&journal) {
        if !args.resume {
            return Err(bad(format!(
                "{} holds an interrupted sweep: continue it with --resume, or remove it to start again",
                journal.display()
            )));
        }
        Some(scan_journal(&journal, &book)?)
    } else {
        if args.resume {
            match finished_here(out, sweep, shard) {
                Finished::Same => {
                    if !args.quiet {
                        crate::outln!(
                            "{}: this sweep is already complete (hash {:016x}); nothing to do",
                            out.display(),
                            sweep.hash()
                        )?;
                    }
                    return Ok(());
                }
                Finished::Other(what) => {
                    return Err(bad(format!(
                        "{}: --resume continues the same sweep, but this folder holds a finished \
                         {what}, not this one (hash {:016x}, shard {shard}); leave out --resume to \
                         replace it, or choose another --out",
                        out.display(),
                        sweep.hash()
                    )));
                }
                Finished::Nothing => {}
            }
        }
        None
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Failure::Other(anyhow!("cannot start {threads} threads: {e}")))?;

    let io = |e: std::io::Error| Failure::Other(anyhow!("cannot write {}: {e}", journal.display()));
    let (done, file) = match start_done {
        Some((done, len)) => {
            let mut f = fs::OpenOptions::new()
                .write(true)
                .open(&journal)
                .map_err(io)?;
            f.set_len(len).map_err(io)?;
            f.seek(SeekFrom::End(0)).map_err(io)?;
            (done, f)
        }
        None => {
            fs::create_dir_all(out).map_err(|e| {
                Failure::Other(anyhow!(
                    "cannot create output folder {}: {e}",
                    out.display()
                ))
            })?;
            let mut f = fs::File::create(&journal).map_err(io)?;
            f.write_all(book.heading().as_bytes()).map_err(io)?;
            (0, f)
        }
    };

    let total = range.end - range.start;
    let bar = progress_bar(total, done, args.quiet);
    let started = Instant::now();
    let mut w = BufWriter::new(file);
    sweep
        .run_ordered(&pool, range.start + done..range.end, |row| {
            w.write_all(columns.format_row(&row).as_bytes())?;
            w.flush()?;
            if let Some(b) = &bar {
                b.inc(1);
            }
            Ok::<(), std::io::Error>(())
        })
        .map_err(io)?;
    let file = w.into_inner().map_err(|e| io(e.into_error()))?;
    file.sync_all().map_err(io)?;
    drop(file);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let elapsed = started.elapsed().as_secs_f64();

    // Verified before the journal leaves with the old folder in the swap below.
    let verified = if args.verify_failures {
        Some(verify_failures(&journal, 2, sweep, &range, &pool)?)
    } else {
        None
    };
    // The journal leaves with the old folder when the outputs are swapped in.
    let report = finish(
        out,
        sweep,
        shard,
        range.clone(),
        args.format,
        &|each: &mut dyn FnMut(SampleRow) -> anyhow::Result<()>| {
            read_rows(&journal, 2, sweep, range.start, each)
        },
    )?;
    if let Some((_, text)) = &verified {
        let path = out.join("verified.csv");
        fs::write(&path, text)
            .map_err(|e| Failure::Other(anyhow!("cannot write {}: {e}", path.display())))?;
    }
    if !args.quiet {
        crate::out!("{}", table(sweep, shard, &range, &report, out))?;
        if let Some((line, _)) = &verified {
            crate::outln!("{line}")?;
        }
        let ran = total - done;
        if ran > 0 && elapsed > 0.0 {
            crate::outln!(
                "{} in {elapsed:.1} s · {:.0} samples/s on {}",
                crate::count(ran as u128, "sample"),
                ran as f64 / elapsed,
                crate::count(threads as u128, "thread")
            )?;
        }
    }
    Ok(())
}

/// What finished sweep a folder holds.
enum Finished {
    /// None.
    Nothing,
    /// This sweep and shard.
    Same,
    /// Another sweep or shard (described).
    Other(String),
}

/// Whether `out` holds the finished outputs of this sweep and shard, or of another.
fn finished_here(out: &Path, sweep: &Sweep, shard: Shard) -> Finished {
    let Ok(text) = crate::output::read_text(
        &out.join("summary.json"),
        "summary",
        crate::output::MAX_DATA_BYTES,
    ) else {
        return Finished::Nothing;
    };
    let Ok(v) = serde_json::from_str::<Value>(&text) else {
        return Finished::Nothing;
    };
    let Some(hash) = v["sweep"]["hash"].as_str() else {
        return Finished::Nothing;
    };
    let same_shard = match &v["sweep"]["shard"] {
        Value::Null => shard.is_whole(),
        s => s["k"] == shard.k && s["n"] == shard.n,
    };
    if hash == format!("{:016x}", sweep.hash()) && same_shard && TableFormat::of_dir(out).is_some()
    {
        Finished::Same
    } else {
        Finished::Other(format!("sweep (hash {hash})"))
    }
}

/// Whether a journal holds its two heading lines (title and columns), whole.
fn journal_has_heading(path: &Path) -> bool {
    let Ok(f) = crate::output::open_input(path, "sweep journal", u64::MAX) else {
        return false;
    };
    let mut r = BufReader::new(f).take(1 << 20);
    let mut line = Vec::new();
    for _ in 0..2 {
        line.clear();
        match r.read_until(b'\n', &mut line) {
            Ok(n) if n > 0 && line.last() == Some(&b'\n') => {}
            _ => return false,
        }
    }
    true
}

/// Calls `each` with the rows of a file (after `skip` lines), checking each against the
/// sweep from index `first` on. Stops at the first line that is not a whole row.
fn read_rows(
    path: &Path,
    skip: usize,
    sweep: &Sweep,
    first: u64,
    each: &mut dyn FnMut(SampleRow) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let file = crate::output::open_input(path, "samples table", u64::MAX).map_err(|e| match e {
        Failure::BadInput(m) => anyhow!(m),
        Failure::Other(e) => e,
        _ => anyhow!("cannot read {}", path.display()),
    })?;
    let mut r = BufReader::new(file);
    let columns = SampleColumns::of(sweep);
    let mut buf = Vec::new();
    let mut n = 0usize;
    let mut want = first;
    loop {
        let len = crate::output::read_line(&mut r, &mut buf)
            .with_context(|| format!("cannot read {} line {}", path.display(), n + 1))?;
        if len == 0 {
            break;
        }
        n += 1;
        if n <= skip {
            continue;
        }
        let line = std::str::from_utf8(&buf)
            .map_err(|_| anyhow!("{} line {n}: not UTF-8 text", path.display()))?;
        let line = line.strip_suffix('\n').unwrap_or(line);
        let line = line.strip_suffix('\r').unwrap_or(line);
        let row = checked_row(sweep, &columns, line, want)
            .map_err(|e| anyhow!("{} line {n}: {e}", path.display()))?;
        each(row)?;
        want += 1;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// The outputs, from rows in index order.

type RowSource<'a> =
    dyn Fn(&mut dyn FnMut(SampleRow) -> anyhow::Result<()>) -> anyhow::Result<()> + 'a;

/// Where the samples table goes.
enum TableWriter {
    Csv(BufWriter<fs::File>),
    Parquet(Box<parquet_table::Writer<BufWriter<fs::File>>>),
}

/// Writes every output of a sweep (or shard) into `out` from `rows` (called twice: once
/// for the table, the counts and the quantiles, once for the figure).
fn finish(
    out: &Path,
    sweep: &Sweep,
    shard: Shard,
    range: Range<u64>,
    format: TableFormat,
    rows: &RowSource<'_>,
) -> Result<SweepReport, Failure> {
    let columns = SampleColumns::of(sweep);
    let stage = Staging::new(out)?;
    let table_file = format.file();
    let tmp = stage.path().join(table_file);
    let result = (|| -> anyhow::Result<SweepReport> {
        let f =
            fs::File::create(&tmp).with_context(|| format!("cannot write {}", tmp.display()))?;
        let mut w = match format {
            TableFormat::Csv => {
                let mut w = BufWriter::new(f);
                writeln!(w, "{}", columns.header())?;
                TableWriter::Csv(w)
            }
            TableFormat::Parquet => TableWriter::Parquet(Box::new(parquet_table::Writer::new(
                BufWriter::new(f),
                &columns,
            )?)),
        };
        let mut agg = armhand::analysis::sweep::Aggregate::new();
        let mut ranges = plot_sweep::Ranges::new(sweep);
        let mut count = 0u64;
        rows(&mut |row| {
            if row.index != range.start + count {
                return Err(anyhow!(
                    "sample {} where sample {} was expected",
                    row.index,
                    range.start + count
                ));
            }
            agg.push(&row);
            ranges.observe(&row);
            match &mut w {
                TableWriter::Csv(w) => w.write_all(columns.format_row(&row).as_bytes())?,
                TableWriter::Parquet(w) => w.push(row)?,
            }
            count += 1;
            Ok(())
        })?;
        if count != range.end - range.start {
            return Err(anyhow!(
                "{} of the {} samples {}..{} were found",
                count,
                range.end - range.start,
                range.start,
                range.end
            ));
        }
        let f = match w {
            TableWriter::Csv(w) => w.into_inner().map_err(|e| e.into_error())?,
            TableWriter::Parquet(w) => w.finish()?.into_inner().map_err(|e| e.into_error())?,
        };
        f.sync_all()?;
        let report = agg.finish();

        let mut plot = plot_sweep::SweepPlot::new(sweep, shard, &report, ranges);
        rows(&mut |row| {
            plot.bin(&row);
            Ok(())
        })?;
        let fig = plot.render()?;

        let mut files: Vec<&str> = vec![table_file];
        stage.write("sweep.png", &fig.png)?;
        stage.write("sweep.svg", fig.svg.as_bytes())?;
        files.extend(["sweep.png", "sweep.svg"]);
        // No sample ran: no worst.toml (one left by an earlier sweep would mislead).
        if let Some(i) = report.worst().map(|w| w.index) {
            let mut spec = sweep.spec_at(i);
            spec.name = format!("{}, sweep sample {i}", spec.name);
            stage.write(
                "worst.toml",
                scenario_file::commented_toml(&spec).as_bytes(),
            )?;
            files.push("worst.toml");
        }
        files.push("summary.json");
        let json = summary_json(sweep, shard, &range, &report, &files);
        stage.write("summary.json", json.as_bytes())?;
        Ok(report)
    })();
    // An I/O failure (a full disk) names the file being written.
    let report = result.map_err(|e| {
        if e.downcast_ref::<std::io::Error>().is_some() {
            Failure::Other(e.context(format!("cannot write {}", stage.describe(table_file))))
        } else {
            Failure::Other(e)
        }
    })?;
    // The outputs (both table formats, so that one of the other format left by an earlier
    // sweep goes), the journal and an earlier verification are replaced.
    let mut replaced: Vec<&str> = OUTPUTS.to_vec();
    replaced.extend([JOURNAL, "samples.parquet", "verified.csv"]);
    stage.commit(&replaced)?;
    Ok(report)
}

/// Reruns every sample of the sweep's journal (`path`, rows after `skip` heading lines) that
/// did not complete (a failure of the system or of the integrator) at tolerances
/// [`armhand::simulation::verify::DEFAULT_FACTOR`] times tighter; returns the line that says how many
/// verdicts changed and the text of `verified.csv` (`sample,outcome,verified_outcome,changed`).
fn verify_failures(
    path: &Path,
    skip: usize,
    sweep: &Sweep,
    range: &Range<u64>,
    pool: &rayon::ThreadPool,
) -> Result<(String, String), Failure> {
    use rayon::prelude::*;
    let mut rerun: Vec<(u64, OutcomeKind)> = Vec::new();
    read_rows(path, skip, sweep, range.start, &mut |row| {
        if row.kind.is_failure() || row.kind.is_unresolved() {
            rerun.push((row.index, row.kind));
        }
        Ok(())
    })
    .map_err(Failure::Other)?;
    let factor = armhand::simulation::verify::DEFAULT_FACTOR;
    let again: Vec<OutcomeKind> = pool.install(|| {
        rerun
            .par_iter()
            .map(|&(i, _)| sweep.verify_sample(i, factor).kind)
            .collect()
    });
    let mut text = String::from("sample,outcome,verified_outcome,changed\n");
    let mut changed = 0;
    for (&(i, k), &v) in rerun.iter().zip(&again) {
        changed += usize::from(k != v);
        let _ = writeln!(text, "{i},{},{},{}", k.name(), v.name(), k != v);
    }
    let line = format!(
        "verified {} non-completed samples at tolerances {factor} times tighter: {changed} verdicts changed (verified.csv)",
        rerun.len()
    );
    Ok((line, text))
}

/// A path as a POSIX shell reads it: as is when it holds only safe characters, else quoted.
fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./+:=@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The command that reruns the worst sample as one `armhand run` with full output, with its
/// paths under `out`. `summary.json` holds it with `out` empty (run from the sweep's own folder),
/// so the file does not depend on where the sweep was written.
pub fn rerun_command(out: &Path) -> String {
    let toml = shell_word(&out.join("worst.toml").display().to_string());
    let dir = shell_word(&out.join("worst").display().to_string());
    format!("armhand run {toml} --out {dir}")
}

/// `summary.json` of a sweep or shard.
fn summary_json(
    sweep: &Sweep,
    shard: Shard,
    range: &Range<u64>,
    report: &SweepReport,
    files: &[&str],
) -> String {
    SweepSummaryJson::new(
        sweep,
        shard,
        range,
        report,
        files,
        rerun_command(Path::new("")),
    )
    .text()
}

/// The lines printed after a sweep or merge.
fn table(
    sweep: &Sweep,
    shard: Shard,
    range: &Range<u64>,
    report: &SweepReport,
    out: &Path,
) -> String {
    let mut s = String::new();
    let spec = sweep.base().spec();
    let _ = writeln!(
        s,
        "armhand {} · sweep of scenario \"{}\" · {} ({}, seed {}) · hash {:016x}",
        summary::PROGRAM.version,
        spec.name,
        crate::count(sweep.len() as u128, "sample"),
        sweep.method_name(),
        sweep.seed(),
        sweep.hash()
    );
    if !shard.is_whole() {
        let _ = writeln!(
            s,
            "shard {shard}: samples {}..{} ({})",
            range.start,
            range.end,
            crate::count((range.end - range.start) as u128, "sample")
        );
    }
    let _ = writeln!(s, "outcomes: {}", report.outcome_counts());
    let _ = writeln!(
        s,
        "\n  over completed samples        median          95 %          99 %           max"
    );
    let settle = spec.simulation.settle_time;
    for (name, q, unit) in [
        ("endpoint error max", report.endpoint_error_max, "m"),
        ("endpoint error RMS", report.endpoint_error_rms, "m"),
        ("force error max", report.force_error_max, "N"),
        (
            &*format!("force error max t ≥ {settle} s"),
            report.force_error_max_settled,
            "N",
        ),
    ] {
        match q {
            Some(q) => {
                let _ = writeln!(
                    s,
                    "  {name:<26} {:>12.4e} {:>13.4e} {:>13.4e} {:>13.4e} {unit}",
                    q.median, q.p95, q.p99, q.max
                );
            }
            None => {
                let _ = writeln!(s, "  {name:<26} {:>12}", "—");
            }
        }
    }
    match report.worst() {
        Some(w) => {
            let params: Vec<String> = sweep
                .parameter_names()
                .iter()
                .zip(&w.values)
                .map(|(n, v)| format!("{n} = {v}"))
                .collect();
            let t = w.t.map_or(String::new(), |t| {
                format!(" at t = {} s", armhand::simulation::outcome::Seconds(t))
            });
            let what = if w.kind.is_failure() {
                format!("{}{t} ({})", w.kind.name(), w.detail)
            } else {
                let e = w
                    .metrics
                    .as_ref()
                    .map_or(f64::NAN, |m| m.endpoint_error_max);
                format!("completed, the largest endpoint error {e:.4e} m")
            };
            let _ = writeln!(
                s,
                "\nworst (the most severe failure, else the largest endpoint error; docs/sweep.md): sample {} · {what}",
                w.index
            );
            if !params.is_empty() {
                let _ = writeln!(s, "  {}", params.join(", "));
            }
            let _ = writeln!(s, "  rerun: {}", rerun_command(out));
            if let Some(c) = report
                .worst_endpoint
                .as_ref()
                .filter(|_| w.kind.is_failure())
            {
                let e = c
                    .metrics
                    .as_ref()
                    .map_or(f64::NAN, |m| m.endpoint_error_max);
                let _ = writeln!(
                    s,
                    "  of the completed runs, the largest endpoint error: sample {} · {e:.4e} m",
                    c.index
                );
            }
        }
        None => {
            let _ = writeln!(s, "\nno sample ran: every one was skipped");
        }
    }
    let mut files: Vec<&str> = OUTPUTS.to_vec();
    if report.worst().is_none() {
        files.retain(|f| *f != "worst.toml");
    }
    let _ = writeln!(s, "\nwrote {}: {}", out.display(), files.join(", "));
    s
}

// ---------------------------------------------------------------------------------------
// Merge.

/// One shard's folder, read.
struct ShardDir {
    dir: PathBuf,
    hash: String,
    samples: u64,
    seed: u64,
    shard: Shard,
    range: Range<u64>,
    spec: ScenarioSpec,
    format: TableFormat,
}

fn read_shard(dir: &Path) -> Result<ShardDir, Failure> {
    let path = dir.join("summary.json");
    if dir.join(JOURNAL).exists() {
        return Err(bad(format!(
            "{}: this shard is unfinished (it has {JOURNAL}): finish it with the same \
             `armhand sweep … --shard K/N --out {}` and --resume",
            dir.display(),
            dir.display()
        )));
    }
    let text = match crate::output::read_text(&path, "summary", crate::output::MAX_DATA_BYTES) {
        Ok(t) => t,
        Err(Failure::BadInput(e)) | Err(Failure::Outcome(e)) => {
            return Err(bad(format!(
                "{}: not the output of a sweep or shard ({e})",
                dir.display()
            )))
        }
        Err(e) => return Err(e),
    };
    let malformed = |what: &str| bad(format!("{}: {what}", path.display()));
    let v: Value = serde_json::from_str(&text).map_err(|e| malformed(&format!("not JSON: {e}")))?;
    let sw = &v["sweep"];
    let hash = sw["hash"]
        .as_str()
        .ok_or_else(|| malformed("no sweep hash: not a sweep summary"))?
        .to_string();
    let samples = sw["samples"]
        .as_u64()
        .ok_or_else(|| malformed("no sweep.samples"))?;
    let seed = sw["seed"]
        .as_u64()
        .ok_or_else(|| malformed("no sweep.seed"))?;
    let shard = match &sw["shard"] {
        Value::Null => Shard::WHOLE,
        s => {
            let k = s["k"]
                .as_u64()
                .ok_or_else(|| malformed("no sweep.shard.k"))?;
            let n = s["n"]
                .as_u64()
                .ok_or_else(|| malformed("no sweep.shard.n"))?;
            Shard::new(k, n).map_err(|e| malformed(&e.to_string()))?
        }
    };
    let spec: ScenarioSpec = serde_json::from_value(v["scenario"].clone())
        .map_err(|e| malformed(&format!("its scenario cannot be read: {e}")))?;
    let Some(format) = TableFormat::of_dir(dir) else {
        return Err(bad(format!(
            "{}: samples.csv (or samples.parquet) is missing",
            dir.display()
        )));
    };
    Ok(ShardDir {
        format,
        dir: dir.to_path_buf(),
        hash,
        samples,
        seed,
        range: shard.range(samples),
        shard,
        spec,
    })
}

/// Runs `armhand merge`.
pub fn merge(args: &MergeArgs) -> Result<(), Failure> {
    let mut shards = args
        .dirs
        .iter()
        .map(|d| read_shard(d))
        .collect::<Result<Vec<_>, _>>()?;
    let first = &shards[0];
    let hash = first.hash.clone();
    for s in &shards[1..] {
        if s.hash != first.hash {
            return Err(bad(format!(
                "{} is from another sweep (hash {}) than {} (hash {}): shards of different sweeps cannot be merged",
                s.dir.display(),
                s.hash,
                first.dir.display(),
                first.hash
            )));
        }
    }
    let base = Scenario::resolve(first.spec.clone()).map_err(|e| {
        bad(format!(
            "{}: its scenario is invalid: {e}",
            first.dir.join("summary.json").display()
        ))
    })?;
    let sweep = Sweep::new(base, Some(first.samples), first.seed)
        .map_err(|e| bad(format!("{}: {e}", first.dir.display())))?;
    if format!("{:016x}", sweep.hash()) != first.hash {
        return Err(bad(format!(
            "{}: its settings give hash {:016x}, not the recorded {}: the shards were written by \
             another armhand version, or edited",
            first.dir.display(),
            sweep.hash(),
            first.hash
        )));
    }
    shards.sort_by_key(|s| (s.range.start, s.range.end));
    let total = sweep.len();
    // Every index exactly once.
    let parts: Vec<(Shard, Range<u64>)> =
        shards.iter().map(|s| (s.shard, s.range.clone())).collect();
    let spans = |gaps: &[Range<u64>]| -> Vec<String> {
        gaps.iter()
            .map(|g| format!("{}..{}", g.start, g.end))
            .collect()
    };
    match shard_coverage(&parts, total) {
        Ok(()) => {}
        Err(CoverageError::Overlap { a, b }) => {
            let (other, s) = (&shards[a], &shards[b]);
            return Err(bad(format!(
                "{} (shard {}, samples {}..{}) and {} (shard {}, samples {}..{}) overlap",
                other.dir.display(),
                other.shard,
                other.range.start,
                other.range.end,
                s.dir.display(),
                s.shard,
                s.range.start,
                s.range.end
            )));
        }
        Err(CoverageError::Twice { a, b }) => {
            return Err(bad(format!(
                "shard {} is given twice: {} and {}",
                shards[b].shard,
                shards[a].dir.display(),
                shards[b].dir.display()
            )));
        }
        Err(CoverageError::Missing { missing, gaps }) => {
            let samples = spans(&gaps);
            let missing: Vec<String> = missing.iter().map(|s| s.to_string()).collect();
            return Err(bad(format!(
                "incomplete set of shards of sweep {}: missing shard{} {}{}",
                hash,
                if missing.len() == 1 { "" } else { "s" },
                missing.join(", "),
                if samples.is_empty() {
                    String::new()
                } else {
                    format!(" (samples {})", samples.join(", "))
                }
            )));
        }
        Err(CoverageError::Gaps { gaps }) => {
            return Err(bad(format!(
                "incomplete set of shards of sweep {}: no shard holds samples {}",
                hash,
                spans(&gaps).join(", ")
            )));
        }
    }
    // Check every shard's rows before anything is written.
    let columns = SampleColumns::of(&sweep);
    let head = columns.header();
    let shard_rows = |s: &ShardDir, each: &mut dyn FnMut(SampleRow) -> anyhow::Result<()>| {
        let path = s.dir.join(s.format.file());
        match s.format {
            TableFormat::Csv => read_rows(&path, 1, &sweep, s.range.start, each),
            TableFormat::Parquet => {
                let mut want = s.range.start;
                parquet_table::read_rows(&path, &columns, &mut |row| {
                    check_row(&sweep, &row, want)
                        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
                    want += 1;
                    each(row)
                })
            }
        }
    };
    for s in &shards {
        let path = s.dir.join(s.format.file());
        if s.format == TableFormat::Parquet {
            // The footer's count against the shard's summary first, then every row.
            let declared = parquet_table::row_count(&path).map_err(|e| bad(format!("{e:#}")))?;
            let expected = s.range.end - s.range.start;
            if declared != expected {
                return Err(bad(format!(
                    "{}: holds {declared} rows, its shard {} (summary.json) has {expected} \
                     (samples {}..{}): the file is corrupt or from another shard",
                    path.display(),
                    s.shard,
                    s.range.start,
                    s.range.end
                )));
            }
            let mut want = s.range.start;
            shard_rows(s, &mut |_| {
                want += 1;
                Ok(())
            })
            .map_err(|e| bad(format!("{e:#}")))?;
            if want != s.range.end {
                return Err(bad(format!(
                    "{}: holds samples {}..{want}, its shard {} has {}..{}",
                    path.display(),
                    s.range.start,
                    s.shard,
                    s.range.start,
                    s.range.end
                )));
            }
            continue;
        }
        let file = crate::output::open_input(&path, "samples table", u64::MAX)?;
        let mut r = BufReader::new(file);
        let mut buf = Vec::new();
        let mut line = |r: &mut BufReader<fs::File>, n: u64| -> Result<Option<String>, Failure> {
            let len = crate::output::read_line(r, &mut buf)
                .map_err(|e| bad(format!("{} line {n}: {e}", path.display())))?;
            if len == 0 {
                return Ok(None);
            }
            let text = std::str::from_utf8(&buf)
                .map_err(|_| bad(format!("{} line {n}: not UTF-8 text", path.display())))?;
            Ok(Some(
                text.trim_end_matches('\n')
                    .trim_end_matches('\r')
                    .to_string(),
            ))
        };
        if line(&mut r, 1)?.as_deref() != Some(head.as_str()) {
            return Err(bad(format!(
                "{}: its columns are not this sweep's",
                path.display()
            )));
        }
        let mut want = s.range.start;
        let mut n = 2u64;
        while let Some(text) = line(&mut r, n)? {
            checked_row(&sweep, &columns, &text, want)
                .map_err(|e| bad(format!("{} line {n}: {e}", path.display())))?;
            want += 1;
            n += 1;
        }
        if want != s.range.end {
            return Err(bad(format!(
                "{}: holds samples {}..{want}, its shard {} has {}..{}",
                path.display(),
                s.range.start,
                s.shard,
                s.range.start,
                s.range.end
            )));
        }
    }
    let format = args.format.unwrap_or(shards[0].format);
    let lock = lock_folder(&args.out)?;
    let report = finish(
        &args.out,
        &sweep,
        Shard::WHOLE,
        0..total,
        format,
        &|each: &mut dyn FnMut(SampleRow) -> anyhow::Result<()>| {
            for s in &shards {
                shard_rows(s, each)?;
            }
            Ok(())
        },
    );
    // A failure (a full disk) leaves no folder it created.
    if report.is_err() && lock.created {
        let _ = fs::remove_dir(&lock.folder.path);
    }
    drop(lock);
    let report = report?;
    if !args.quiet {
        crate::outln!(
            "merged {} shard{} of sweep {:016x}",
            shards.len(),
            if shards.len() == 1 { "" } else { "s" },
            sweep.hash()
        )?;
        crate::out!(
            "{}",
            table(&sweep, Shard::WHOLE, &(0..total), &report, &args.out)
        )?;
    }
    Ok(())
}
