//! A fuzz test of the scenario parser (the whole file, and its `[simulation]` and `[tune]`
//! sections through `run` and `tune`), the identify CSV reader and Parquet shards (a seeded
//! byte-flipper over a real shard, through `merge`), on the stable toolchain: proptest
//! mutates valid files (numbers replaced by extreme or malformed values, lines deleted,
//! duplicated, swapped, bytes inserted, files truncated, bytes flipped) and runs the real
//! binary on each. Every case must end without a panic, with an exit code in {0, 1, 2, 3}, with nothing
//! written on exit 2, and with no NaN or infinity in any text output.
//!
//! The seed is `ARMHAND_FUZZ_SEED` (CI fixes it; unset, each run draws a new one). The number
//! of cases per input kind is `ARMHAND_FUZZ_CASES` (default 24), so CI bounds the
//! time; a longer local run: `ARMHAND_FUZZ_CASES=500 cargo test --release --test fuzz_inputs`.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::fs;
use std::path::Path;
use std::process::Command;

const NASTY: [&str; 18] = [
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "5e-324",
    "0",
    "-0.0",
    "99999999999999999999",
    "-1",
    "[1.0, 2.0, 3.0, 4.0]",
    "[]",
    "\"x\"",
    "1e155",
    "\u{0}",
    "9223372036854775807",
    "\r",
    ",,,",
];

#[derive(Debug, Clone)]
enum Op {
    /// Replace the `n`-th number-like token of line `line` with a nasty token.
    Replace {
        line: usize,
        token: usize,
    },
    Delete(usize),
    Duplicate(usize),
    Swap(usize, usize),
    Insert {
        at: usize,
        token: usize,
    },
    Truncate(usize),
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        4 => (0..400usize, 0..NASTY.len()).prop_map(|(line, token)| Op::Replace { line, token }),
        1 => (0..400usize).prop_map(Op::Delete),
        1 => (0..400usize).prop_map(Op::Duplicate),
        1 => (0..400usize, 0..400usize).prop_map(|(a, b)| Op::Swap(a, b)),
        1 => (0..100_000usize, 0..NASTY.len()).prop_map(|(at, token)| Op::Insert { at, token }),
        1 => (0..100_000usize).prop_map(Op::Truncate),
    ]
}

fn mutate(text: &str, ops: &[Op], sep: char) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    for o in ops {
        let n = lines.len().max(1);
        match *o {
            Op::Replace { line, token } => {
                if let Some(l) = lines.get_mut(line % n) {
                    // The last value after `=` (TOML) or the last field (CSV).
                    let cut = l.rfind(['=', sep]).map_or(0, |i| i + 1);
                    let end = l.find('#').filter(|&e| e > cut).unwrap_or(l.len());
                    l.replace_range(cut..end, &format!(" {} ", NASTY[token]));
                }
            }
            Op::Delete(i) if !lines.is_empty() => {
                lines.remove(i % n);
            }
            Op::Duplicate(i) if !lines.is_empty() => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Op::Swap(a, b) if !lines.is_empty() => lines.swap(a % n, b % n),
            Op::Insert { at, token } => {
                let mut s = lines.join("\n");
                let mut at = at % (s.len() + 1);
                while !s.is_char_boundary(at) {
                    at -= 1;
                }
                s.insert_str(at, NASTY[token]);
                lines = s.lines().map(String::from).collect();
            }
            Op::Truncate(at) => {
                let mut s = lines.join("\n");
                let mut at = at % (s.len() + 1);
                while !s.is_char_boundary(at) {
                    at -= 1;
                }
                s.truncate(at);
                lines = s.lines().map(String::from).collect();
            }
            _ => {}
        }
    }
    let mut s = lines.join("\n");
    s.push('\n');
    s
}

fn cases() -> u32 {
    std::env::var("ARMHAND_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24)
}

/// The generator's seed: `ARMHAND_FUZZ_SEED` (a number) for a fixed run, so that CI repeats
/// the same cases and a failure reproduces; unset, a fresh random seed each run (exploration).
fn seed() -> proptest::test_runner::RngSeed {
    match std::env::var("ARMHAND_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        Some(n) => proptest::test_runner::RngSeed::Fixed(n),
        None => proptest::test_runner::RngSeed::Random,
    }
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        rng_seed: seed(),
        ..Config::default()
    })
}

/// Runs `args` in `dir` and checks the promises; `out` is the output folder.
fn check_run(dir: &Path, args: &[&str], out: &str, input: &str) -> Result<(), TestCaseError> {
    let _ = fs::remove_dir_all(dir.join(out));
    let o = Command::new(env!("CARGO_BIN_EXE_armhand"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let code = o.status.code();
    prop_assert!(
        !err.contains("panicked"),
        "{args:?} panicked on\n{input}\n{err}"
    );
    prop_assert!(
        matches!(code, Some(0..=4)),
        "{args:?}: exit {code:?} on\n{input}\n{err}"
    );
    let out = dir.join(out);
    if code == Some(2) {
        prop_assert!(!out.exists(), "{args:?}: exit 2 but {out:?} was written");
    }
    if let Ok(entries) = fs::read_dir(&out) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.ends_with(".png") {
                continue;
            }
            let text = fs::read_to_string(e.path()).unwrap_or_default();
            for word in text.split(|c: char| !c.is_ascii_alphanumeric()) {
                let w = word.to_ascii_lowercase();
                prop_assert!(
                    w != "nan" && w != "inf" && w != "infinity",
                    "{name} holds `{word}` after {args:?} on\n{input}"
                );
            }
        }
    }
    Ok(())
}

#[test]
fn mutated_scenario_files_get_a_clear_answer() {
    let dir = tempfile::tempdir().unwrap();
    let paper = Command::new(env!("CARGO_BIN_EXE_armhand"))
        .arg("scenario")
        .output()
        .unwrap();
    let paper: String = String::from_utf8(paper.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            if l.starts_with("horizon =") {
                "horizon = 0.2".to_string()
            } else if l.starts_with("settle_time =") {
                "settle_time = 0.1".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = dir.path().join("s.toml");
    runner()
        .run(&prop::collection::vec(op(), 1..4), |ops| {
            let text = mutate(&paper, &ops, ',');
            fs::write(&file, &text).unwrap();
            check_run(
                dir.path(),
                &["run", "s.toml", "--out", "o", "-q"],
                "o",
                &text,
            )?;
            check_run(
                dir.path(),
                &["sweep", "s.toml", "--samples", "2", "--out", "w", "-q"],
                "w",
                &text,
            )
        })
        .unwrap();
}

#[test]
fn mutated_identify_data_get_a_clear_answer() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_armhand"))
        .current_dir(dir.path())
        .args([
            "synth", "--sweeps", "2", "--noise", "0.002", "--out", "base.csv", "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let base = fs::read_to_string(dir.path().join("base.csv")).unwrap();
    let file = dir.path().join("d.csv");
    runner()
        .run(&prop::collection::vec(op(), 1..4), |ops| {
            let text = mutate(&base, &ops, ',');
            fs::write(&file, &text).unwrap();
            check_run(
                dir.path(),
                &["identify", "d.csv", "--out", "o", "-q"],
                "o",
                &text,
            )
        })
        .unwrap();
}

/// The shipped tune example shrunk to seconds: 2 candidates × 2 samples on a 0.2 s horizon,
/// its `[simulation]` section written out in full (every field, for the mutations to reach).
fn small_tune() -> String {
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        let l = match key {
            "[tune]" => "[simulation]\nstep = 0.001\nhorizon = 0.2\nsettle_time = 0.1\n\
                         method = \"dopri5\"\nrtol = 1e-9\natol = 1e-9\nmax_step = 0.001\n\
                         min_step = 1e-12\nmax_rejections = 50\nhand_period = 0.001\n\
                         arm_period = 0.001\n\n[tune]"
                .to_string(),
            "evaluations" => "evaluations = 2".into(),
            "samples" => "samples = 2".into(),
            "particles" => "particles = 2".into(),
            "validation_samples" => "validation_samples = 2".into(),
            _ => line.to_string(),
        };
        out.push_str(&l);
        out.push('\n');
    }
    out
}

/// Mutations aimed at the `[simulation]` and `[tune]` sections: a nasty value in one of
/// their lines (most cases), or any of the generic mutations.
#[test]
fn mutated_simulation_and_tune_sections_get_a_clear_answer() {
    let dir = tempfile::tempdir().unwrap();
    let base = small_tune();
    // The lines of the two sections (0-based), for the targeted replacements.
    let mut targets = Vec::new();
    let mut inside = false;
    for (i, l) in base.lines().enumerate() {
        if l.starts_with('[') {
            inside =
                l.starts_with("[simulation]") || l.starts_with("[tune") || l.starts_with("[[tune");
        } else if inside && l.contains('=') {
            targets.push(i);
        }
    }
    assert!(targets.len() > 20, "{targets:?}");
    let file = dir.path().join("t.toml");
    let targeted = (0..targets.len(), 0..NASTY.len()).prop_map(|(k, token)| (k, token));
    runner()
        .run(
            &(
                prop::collection::vec(targeted, 1..3),
                prop::collection::vec(op(), 0..2),
            ),
            |(picks, ops)| {
                let mut ops: Vec<Op> = ops;
                for (k, token) in picks {
                    ops.push(Op::Replace {
                        line: targets[k],
                        token,
                    });
                }
                let text = mutate(&base, &ops, ',');
                fs::write(&file, &text).unwrap();
                check_run(
                    dir.path(),
                    &["tune", "t.toml", "--out", "o", "-q", "--threads", "2"],
                    "o",
                    &text,
                )?;
                check_run(
                    dir.path(),
                    &["run", "t.toml", "--out", "r", "-q"],
                    "r",
                    &text,
                )
            },
        )
        .unwrap();
}

/// A seeded byte-flipper over a real Parquet shard: `merge` must end without a panic, with
/// an exit code in {0, 1, 2, 3} and nothing written on exit 2, whatever bytes are flipped.
#[test]
fn flipped_bytes_in_a_parquet_shard_get_a_clear_answer() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::write(
        d.join("s.toml"),
        "[simulation]\nstep = 0.001\nhorizon = 0.2\nsettle_time = 0.1\n",
    )
    .unwrap();
    for (k, out) in [("1/2", "a"), ("2/2", "b")] {
        let o = Command::new(env!("CARGO_BIN_EXE_armhand"))
            .current_dir(d)
            .args([
                "sweep",
                "s.toml",
                "--samples",
                "6",
                "--shard",
                k,
                "--format",
                "parquet",
                "--out",
                out,
                "-q",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let path = d.join("b/samples.parquet");
    let good = fs::read(&path).unwrap();
    let n = good.len();
    let flips = prop::collection::vec((0..n, 1..=255u8), 1..4);
    runner()
        .run(&flips, |flips| {
            let mut bytes = good.clone();
            for &(at, x) in &flips {
                bytes[at] ^= x;
            }
            fs::write(&path, &bytes).unwrap();
            check_run(
                d,
                &["merge", "a", "b", "--out", "m", "-q"],
                "m",
                &format!("{flips:?}"),
            )
        })
        .unwrap();
    fs::write(&path, &good).unwrap();
}
