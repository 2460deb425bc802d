//! Hostile input and hostile conditions, second round (issue 27): bounds on the work of
//! `[simulation]`, disturbances and `[tune]` before any work; no panic on a short horizon or
//! a corrupt Parquet shard; `--out .`, `--out /` and `--out` at a link; the folder lock of
//! `tune` and `report`; inputs that are not regular files; one validation for every command;
//! negative option values. Every refusal: exit 2, the field (or option), the value and the
//! bound named, nothing written.

use std::fs;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::assert_no_seam;

fn armhand(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armhand"));
    c.current_dir(dir);
    c
}

fn run(dir: &Path, args: &[&str]) -> Output {
    armhand(dir).args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(dir: &Path, args: &[&str]) -> Output {
    let o = run(dir, args);
    assert!(o.status.success(), "armhand {args:?}: {}", stderr(&o));
    o
}

/// Exit 2, no panic, no seam, every needle in the message, and `out` not created.
fn refused(dir: &Path, args: &[&str], needles: &[&str], out: &str) -> String {
    let o = run(dir, args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{e}");
    assert_no_seam(&e);
    for n in needles {
        assert!(e.contains(n), "{args:?}: `{n}` not in: {e}");
    }
    assert!(!dir.join(out).exists(), "{args:?} wrote {out}");
    e
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

/// A short scenario (0.2 s) with `extra` before its `[simulation]` table.
fn short(extra: &str) -> String {
    format!("{extra}\n[simulation]\nstep = 0.001\nhorizon = 0.2\nsettle_time = 0.1\n")
}

/// Waits for `c` at most `limit` (a guard against a hang, not a timing assertion: the
/// commands under test end in well under a second); kills it past that.
fn wait_bounded(mut c: std::process::Child, limit: Duration) -> Output {
    let t0 = Instant::now();
    loop {
        if c.try_wait().unwrap().is_some() {
            return c.wait_with_output().unwrap();
        }
        if t0.elapsed() > limit {
            let _ = c.kill();
            let o = c.wait_with_output().unwrap();
            panic!("the command hung; killed: {}", stderr(&o));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

// ---------------------------------------------------------------------------------------
// 1. Work without a bound.

#[test]
fn simulation_and_disturbance_work_is_bounded_before_any_work() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let cases = [
        (
            "[simulation]\nmax_step = 1e-9\n",
            &["simulation.max_step", "1e-9", "10000000"][..],
        ),
        (
            "[simulation]\nhand_period = 1e200\n",
            &["simulation.hand_period", "1e200", "simulation.horizon"][..],
        ),
        (
            "[simulation]\narm_period = 50.0\n",
            &["simulation.arm_period", "50", "simulation.horizon"][..],
        ),
        (
            "[arm.disturbance]\nbias = 0.5\namplitude = 0.05\nfrequency = 1e300\n",
            &["arm.disturbance.frequency", "1e300", "1e6 periods"][..],
        ),
        (
            "[simulation]\nmethod = \"rk4\"\n[arm.disturbance]\nbias = 0.5\namplitude = 0.05\nfrequency = 600\n",
            &["arm.disturbance.frequency", "600", "500", "rk4"][..],
        ),
        (
            "[hand.disturbance]\nbias = 0.02\namplitude = 0.02\nfrequency = 1e30\n",
            &["hand.disturbance.frequency", "1e30", "500"][..],
        ),
        (
            "[simulation]\nmax_rejections = 4000000000\n",
            &["simulation.max_rejections", "4000000000", "1000"][..],
        ),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let f = write(d, &format!("w{i}.toml"), text);
        for cmd in [
            &["run", &f, "--out", "o"][..],
            &["sweep", &f, "--samples", "2", "--out", "o"][..],
            &["check", &f][..],
            &["compare", &f, "--out", "o"][..],
        ] {
            refused(d, cmd, needles, "o");
        }
    }
    // The smallest accepted max_step over the default horizon is the bound's: accepted.
    let f = write(d, "edge.toml", "[simulation]\nmax_step = 1.2e-6\n");
    let o = run(d, &["scenario", &f]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn report_check_refuses_a_recorded_scenario_of_unbounded_work() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let f = write(d, "s.toml", &short(""));
    ok(d, &["run", &f, "--out", "r", "-q"]);
    let p = d.join("r/summary.json");
    let mut v: serde_json::Value = serde_json::from_slice(&fs::read(&p).unwrap()).unwrap();
    v["scenario"]["simulation"]["max_step"] = serde_json::json!(1e-12);
    fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let e = refused(
        d,
        &["report", "r", "--check"],
        &["max_step"],
        "r/report.html",
    );
    assert!(e.contains("10000000"), "{e}");
}

/// The example tune, shrunk (as tests/cli_tune.rs), with `[tune]` lines replaced.
fn tune_file(dir: &Path, name: &str, set: &[(&str, &str)]) -> String {
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        let l = match key {
            "[tune]" => {
                "[simulation]\nstep = 0.001\nhorizon = 0.2\nsettle_time = 0.1\n\n[tune]".into()
            }
            "evaluations" => "evaluations = 2".into(),
            "samples" => "samples = 2".into(),
            "particles" => "particles = 2".into(),
            "validation_samples" => "validation_samples = 2".into(),
            _ => line.to_string(),
        };
        let l = match set.iter().find(|(k, _)| *k == key) {
            Some((k, v)) => format!("{k} = {v}"),
            None => l,
        };
        out.push_str(&l);
        out.push('\n');
    }
    write(dir, name, &out)
}

#[test]
fn tune_sizes_and_threads_are_bounded_before_any_work() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    // candidates × samples in one batch.
    let f = tune_file(
        d,
        "batch.toml",
        &[
            ("evaluations", "1000000"),
            ("particles", "100000"),
            ("samples", "1000"),
        ],
    );
    refused(
        d,
        &["tune", &f, "--out", "o"],
        &["tune.particles", "100000", "10000000"],
        "o",
    );
    // The whole tune's runs.
    let f = tune_file(
        d,
        "total.toml",
        &[
            ("evaluations", "1000000"),
            ("particles", "2"),
            ("samples", "100000"),
        ],
    );
    refused(
        d,
        &["tune", &f, "--out", "o"],
        &["tune.evaluations", "1000000", "1000000000"],
        "o",
    );
    let f = tune_file(d, "t.toml", &[]);
    for n in ["257", "100000", "-1", "0"] {
        refused(
            d,
            &["tune", &f, "--out", "o", "--threads", n],
            &["--threads"],
            "o",
        );
    }
    for cmd in [
        &["sweep", "--samples", "2", "--out", "o", "--threads", "257"][..],
        &[
            "compare",
            "--sweep",
            "--samples",
            "2",
            "--out",
            "o",
            "-j",
            "257",
        ][..],
    ] {
        refused(d, cmd, &["--threads 257", "256"], "o");
    }
    // No journal is left by a refusal: a plain rerun runs.
    ok(d, &["tune", &f, "--out", "o", "-q", "--threads", "1"]);
}

#[test]
fn the_readme_bounds_table_lists_every_bound() {
    let readme =
        fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let table: String = readme
        .lines()
        .skip_while(|l| !l.starts_with("| bound | limit | why |"))
        .take_while(|l| l.starts_with('|'))
        .collect::<Vec<_>>()
        .join("\n");
    for bound in [
        "simulation.horizon / step",
        "simulation.horizon / max_step",
        "simulation.hand_period",
        "simulation.arm_period",
        "simulation.max_rejections",
        "disturbance.frequency",
        "tune.evaluations",
        "tune.samples",
        "candidates × samples",
        "corners",
        "--threads",
        "--region-samples",
        "--budget",
        "samples.parquet",
        "line",
        "hysteresis.thresholds",
    ] {
        assert!(
            table.contains(bound),
            "the README's bounds table lacks `{bound}`"
        );
    }
}

// ---------------------------------------------------------------------------------------
// 2. Panics.

#[test]
fn check_on_a_horizon_of_one_or_two_steps_does_not_panic() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    for (i, horizon) in ["0.001", "0.002", "0.003"].iter().enumerate() {
        let f = write(
            d,
            &format!("h{i}.toml"),
            &format!("[simulation]\nstep = 0.001\nhorizon = {horizon}\nsettle_time = 0.0\n"),
        );
        let o = run(d, &["check", &f]);
        let e = stderr(&o);
        assert!(!e.contains("panicked"), "horizon {horizon}: {e}");
        assert!(
            matches!(o.status.code(), Some(0 | 4)),
            "horizon {horizon}: {e}"
        );
        let o = run(d, &["check", &f, "--json"]);
        assert!(matches!(o.status.code(), Some(0 | 4)), "{}", stderr(&o));
    }
}

/// Two Parquet shards of a small sweep in `a` and `b`.
fn parquet_shards(d: &Path) -> String {
    let f = write(d, "s.toml", &short(""));
    for (k, dir) in [("1/2", "a"), ("2/2", "b")] {
        ok(
            d,
            &[
                "sweep",
                &f,
                "--samples",
                "6",
                "--shard",
                k,
                "--format",
                "parquet",
                "--out",
                dir,
                "-q",
            ],
        );
    }
    f
}

#[test]
fn merge_of_a_corrupt_parquet_shard_is_bad_input_naming_the_file() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    parquet_shards(d);
    ok(d, &["merge", "a", "b", "--out", "m", "-q"]);
    let good = fs::read(d.join("b/samples.parquet")).unwrap();
    let p = d.join("b/samples.parquet");
    // Truncated, emptied, another shard's table (a wrong row count or wrong indices), and
    // a byte flipped at positions spread over the whole file.
    let mut cases: Vec<(String, Vec<u8>)> = vec![
        ("truncated".into(), good[..good.len() / 2].to_vec()),
        ("empty".into(), Vec::new()),
        (
            "the other shard's".into(),
            fs::read(d.join("a/samples.parquet")).unwrap(),
        ),
    ];
    for k in 0..24 {
        let at = 4 + (good.len() - 12) * k / 24;
        let mut b = good.clone();
        b[at] ^= 0x5a;
        cases.push((format!("byte {at} flipped"), b));
    }
    let mut refusals = 0;
    for (what, bytes) in &cases {
        fs::write(&p, bytes).unwrap();
        let _ = fs::remove_dir_all(d.join("m2"));
        let o = run(d, &["merge", "a", "b", "--out", "m2", "-q"]);
        let e = stderr(&o);
        assert!(!e.contains("panicked"), "{what}: {e}");
        match o.status.code() {
            Some(0) => {
                // A flip the format cannot see (inside a value, say) merges: the values
                // then differ, but every row is checked against the sweep.
                assert!(d.join("m2/summary.json").is_file(), "{what}");
            }
            Some(2) => {
                refusals += 1;
                assert!(e.contains("samples.parquet"), "{what}: no file named: {e}");
                assert!(!d.join("m2").exists(), "{what}: m2 written on a refusal");
            }
            c => panic!("{what}: exit {c:?}: {e}"),
        }
    }
    assert!(refusals >= 3, "only {refusals} of {} refused", cases.len());
}

// ---------------------------------------------------------------------------------------
// 3. `--out .`, `--out /`, links.

fn strays(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn out_dot_writes_beside_the_users_files_and_nothing_else_moves() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("work");
    fs::create_dir_all(d.join("data/deep")).unwrap();
    fs::write(d.join("mine.txt"), "mine").unwrap();
    fs::write(d.join("data/deep/x.bin"), [1u8, 2, 3]).unwrap();
    let f = write(&d, "s.toml", &short(""));
    ok(&d, &["run", &f, "--out", ".", "-q"]);
    for n in ["run.csv", "summary.json", "fig5.png"] {
        assert!(d.join(n).is_file(), "{n}");
    }
    assert_eq!(fs::read_to_string(d.join("mine.txt")).unwrap(), "mine");
    assert_eq!(fs::read(d.join("data/deep/x.bin")).unwrap(), [1, 2, 3]);
    assert!(strays(&d).is_empty(), "{:?}", strays(&d));
    // Again, and a sweep and a report into the same folder.
    ok(&d, &["run", &f, "--out", ".", "-q", "--every", "2"]);
    ok(&d, &["report", ".", "-q"]);
    assert!(d.join("report.html").is_file());
    ok(&d, &["sweep", &f, "--samples", "2", "--out", ".", "-q"]);
    assert!(d.join("samples.csv").is_file());
    assert_eq!(fs::read_to_string(d.join("mine.txt")).unwrap(), "mine");
    assert!(strays(&d).is_empty(), "{:?}", strays(&d));
    // The folder itself was never replaced: a file opened in it is still in it.
    assert!(d.join("data/deep/x.bin").is_file());
}

#[test]
fn a_root_or_an_ancestor_of_the_working_folder_is_refused_before_work() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path().join("a/b");
    fs::create_dir_all(&d).unwrap();
    let f = write(&d, "s.toml", &short(""));
    let before: Vec<_> = fs::read_dir("/")
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    for out in ["/", "..", "../..", "/.."] {
        let o = run(&d, &["run", &f, "--out", out]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "--out {out}: {e}");
        assert!(e.contains("--out"), "{e}");
    }
    let after: Vec<_> = fs::read_dir("/")
        .unwrap()
        .flatten()
        .map(|e| e.file_name())
        .collect();
    assert_eq!(before, after, "something was written into /");
    assert_eq!(fs::read_dir(t.path().join("a")).unwrap().count(), 1);
    // A file as --out.
    refused(
        &d,
        &["run", &f, "--out", "s.toml"],
        &["not a folder"],
        "nothing",
    );
}

#[cfg(unix)]
#[test]
fn out_at_a_symbolic_link_writes_into_its_target_and_keeps_the_link() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    fs::create_dir(d.join("target")).unwrap();
    std::os::unix::fs::symlink("target", d.join("link")).unwrap();
    let f = write(d, "s.toml", &short(""));
    ok(d, &["run", &f, "--out", "link", "-q"]);
    assert!(fs::symlink_metadata(d.join("link"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(d.join("target/run.csv").is_file());
    // A link to nothing is refused.
    std::os::unix::fs::symlink("nowhere", d.join("dangling")).unwrap();
    let e = refused(
        d,
        &["run", &f, "--out", "dangling"],
        &["symbolic link"],
        "nowhere",
    );
    assert!(e.contains("dangling"), "{e}");
}

// ---------------------------------------------------------------------------------------
// 4. Locks and journals of `tune` and `report`.

/// Holds the advisory lock of folder `dir` as a command does.
fn hold_lock(dir: &Path) -> fs::File {
    let f = fs::File::open(dir).unwrap();
    fs4::FileExt::try_lock(&f).unwrap();
    f
}

#[test]
fn tune_and_report_take_the_folders_lock() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let f = tune_file(d, "t.toml", &[]);
    fs::create_dir(d.join("o")).unwrap();
    let lock = hold_lock(&d.join("o"));
    let e = refused(d, &["tune", &f, "--out", "o"], &["in use"], "o/tune.json");
    assert!(!d.join("o/journal.jsonl").exists(), "{e}");
    drop(lock);
    ok(d, &["tune", &f, "--out", "o", "-q", "--threads", "1"]);

    let s = write(d, "s.toml", &short(""));
    ok(d, &["run", &s, "--out", "r", "-q"]);
    let lock = hold_lock(&d.join("r"));
    refused(d, &["report", "r"], &["in use"], "r/report.html");
    drop(lock);
    ok(d, &["report", "r", "-q"]);
    assert!(d.join("r/report.html").is_file());
}

#[test]
fn tune_removes_stray_temporaries_and_ignores_a_torn_journal_title() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let f = tune_file(d, "t.toml", &[]);
    ok(d, &["tune", &f, "--out", "o", "-q", "--threads", "1"]);
    let want = fs::read(d.join("o/tune.json")).unwrap();
    // A kill inside the final write of an older version left a temporary.
    fs::write(d.join("o/.tuned.toml.4242.tmp"), "half").unwrap();
    for (what, journal) in [
        ("empty", ""),
        ("torn", "# armhand tune jour"),
        ("a title and nothing", "\n"),
    ] {
        for resume in [false, true] {
            fs::write(d.join("o/journal.jsonl"), journal).unwrap();
            let mut args = vec!["tune", f.as_str(), "--out", "o", "-q", "--threads", "1"];
            if resume {
                args.push("--resume");
            }
            let o = run(d, &args);
            assert!(
                o.status.success(),
                "{what} journal, resume {resume}: {}",
                stderr(&o)
            );
            assert!(!d.join("o/journal.jsonl").exists(), "{what}");
            assert_eq!(fs::read(d.join("o/tune.json")).unwrap(), want, "{what}");
            assert!(
                strays(&d.join("o")).is_empty(),
                "{:?}",
                strays(&d.join("o"))
            );
        }
    }
    // A whole title of another tune still refuses a plain run (and is kept).
    fs::write(
        d.join("o/journal.jsonl"),
        "# armhand tune journal · hash 0000000000000001\n",
    )
    .unwrap();
    refused(d, &["tune", &f, "--out", "o"], &["--resume"], "nothing");
    refused(
        d,
        &["tune", &f, "--out", "o", "--resume"],
        &["another tune"],
        "nothing",
    );
    assert!(d.join("o/journal.jsonl").exists());
}

// ---------------------------------------------------------------------------------------
// 5. Inputs that are not what they seem.

#[cfg(unix)]
#[test]
fn report_reads_regular_files_only() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = write(d, "s.toml", &short(""));
    ok(d, &["run", &s, "--out", "r", "-q"]);
    let csv = fs::read(d.join("r/run.csv")).unwrap();
    for (name, how) in [
        ("run.csv", "fifo"),
        ("summary.json", "fifo"),
        ("run.csv", "zero"),
        ("run.csv", "dir"),
        ("run.csv", "binary"),
    ] {
        let p = d.join("r").join(name);
        let keep = fs::read(&p).unwrap();
        fs::remove_file(&p).unwrap();
        match how {
            "fifo" => assert!(Command::new("mkfifo").arg(&p).status().unwrap().success()),
            "zero" => std::os::unix::fs::symlink("/dev/zero", &p).unwrap(),
            "dir" => fs::create_dir(&p).unwrap(),
            _ => fs::write(&p, [0xffu8, 0xfe, 0, 1, 2, 0x80]).unwrap(),
        }
        let c = armhand(d)
            .args(["report", "r"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let o = wait_bounded(c, Duration::from_secs(60));
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name} as {how}: {e}");
        assert!(e.contains(name), "{name} as {how}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(!d.join("r/report.html").exists());
        if how == "dir" {
            fs::remove_dir(&p).unwrap();
        } else {
            fs::remove_file(&p).unwrap();
        }
        fs::write(&p, keep).unwrap();
    }
    assert_eq!(fs::read(d.join("r/run.csv")).unwrap(), csv);
    // A file given as the folder.
    refused(d, &["report", "s.toml"], &["not a folder"], "nothing");
    refused(d, &["report", "nowhere"], &["nowhere"], "nowhere");
}

#[test]
fn report_sweep_reads_a_parquet_sweep() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let s = write(d, "s.toml", &short(""));
    ok(d, &["run", &s, "--out", "r", "-q"]);
    ok(
        d,
        &[
            "sweep",
            &s,
            "--samples",
            "4",
            "--format",
            "parquet",
            "--out",
            "w",
            "-q",
        ],
    );
    ok(d, &["sweep", &s, "--samples", "4", "--out", "c", "-q"]);
    ok(d, &["report", "r", "--sweep", "w", "-q"]);
    let parquet = fs::read_to_string(d.join("r/report.html")).unwrap();
    ok(d, &["report", "r", "--sweep", "c", "-q"]);
    let csv = fs::read_to_string(d.join("r/report.html")).unwrap();
    // The same sweep in either format gives the same page but for the folder's name.
    assert_eq!(parquet.replace("\"w\"", "\"c\""), csv);
    // A corrupt one is bad input naming the file.
    fs::write(d.join("w/samples.parquet"), b"PAR1 not really PAR1").unwrap();
    refused(
        d,
        &["report", "r", "--sweep", "w"],
        &["samples.parquet"],
        "nothing",
    );
}

/// Runs `args` under a file size limit of `blocks` × 512 bytes (SIGXFSZ ignored, so that a
/// write past it fails with EFBIG as on a full disk).
#[cfg(unix)]
fn run_limited(dir: &Path, blocks: u64, args: &[&str]) -> Output {
    let mut line = format!(
        "trap '' XFSZ; ulimit -f {blocks}; exec '{}'",
        env!("CARGO_BIN_EXE_armhand")
    );
    for a in args {
        line.push_str(&format!(" '{a}'"));
    }
    Command::new("sh")
        .current_dir(dir)
        .args(["-c", &line])
        .output()
        .unwrap()
}

#[cfg(unix)]
#[test]
fn a_sweep_or_merge_failing_to_write_leaves_no_empty_folder_and_names_the_file() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let f = parquet_shards(d);
    // Large enough for the journal, too small for the figures.
    for args in [
        &["sweep", &f, "--samples", "6", "--out", "w", "-q"][..],
        &["merge", "a", "b", "--out", "w", "-q"][..],
    ] {
        let o = run_limited(d, 8, args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(e.contains("cannot write"), "{args:?}: {e}");
        assert!(
            e.contains(d.join("w").to_str().unwrap()),
            "{args:?}: no file named: {e}"
        );
        if let Ok(mut entries) = fs::read_dir(d.join("w")) {
            // A sweep keeps its journal to resume; never an empty folder.
            assert!(entries.next().is_some(), "{args:?} left an empty folder");
        }
        let stray: Vec<_> = strays(d)
            .into_iter()
            .filter(|n| n.contains("armhand"))
            .collect();
        assert!(stray.is_empty(), "{stray:?}");
        let _ = fs::remove_dir_all(d.join("w"));
    }
}

// ---------------------------------------------------------------------------------------
// 6. One validation.

#[test]
fn every_command_refuses_what_the_uncertainty_set_can_reach() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let cases = [
        (
            "[uncertainty]\nparameters = [{ name = \"arm.kp\", interval = [-1.0, 100.0] }]\n",
            &["uncertainty.parameters[0]", "-1.0", "arm.kp", "≥ 0"][..],
        ),
        (
            "[uncertainty]\nparameters = [{ name = \"hand.beta\", interval = [0.5, 2.0] }]\n",
            &["uncertainty.parameters[0]", "hand.beta", "β = 1"][..],
        ),
        (
            "[uncertainty]\nparameters = [{ name = \"hand.beta\", values = [2.0, 1.0] }]\n",
            &["uncertainty.parameters[0].values", "hand.beta"][..],
        ),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let f = write(d, &format!("u{i}.toml"), &short(text));
        for cmd in [
            &["run", &f, "--out", "o"][..],
            &["check", &f][..],
            &["sweep", &f, "--samples", "2", "--out", "o"][..],
            &["compare", &f, "--out", "o"][..],
            &["scenario", &f][..],
        ] {
            refused(d, cmd, needles, "o");
        }
    }
}

#[test]
fn over_long_fixed_length_lists_are_refused_not_truncated() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let f = write(
        d,
        "r.toml",
        &short("[arm.region]\ntheta2 = [0.1, 3.0, 9.0]\n"),
    );
    for cmd in [&["check", &f][..], &["run", &f, "--out", "o"][..]] {
        refused(d, cmd, &["exactly 2"], "o");
    }
    let f = tune_file(d, "t.toml", &[("bounds", "[100.0, 1600.0, 5000.0]")]);
    refused(d, &["tune", &f, "--out", "o"], &["exactly 2"], "o");
}

// ---------------------------------------------------------------------------------------
// 7. Negative option values.

#[test]
fn negative_option_values_name_the_option_and_the_bound() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let data = write(d, "d.csv", "pressure,force\n");
    for (args, option, bound) in [
        (
            &["run", "--every", "-1", "--out", "o"][..],
            "--every",
            "≥ 1",
        ),
        (&["check", "--seed", "-3"][..], "--seed", "≥ 0"),
        (
            &["check", "--region-samples", "-1"][..],
            "--region-samples",
            "1 ..= 99999",
        ),
        (&["check", "--pairs", "-1"][..], "--pairs", "1 ..= 9999"),
        (
            &["identify", &data, "--origin-alpha", "-1", "--out", "o"][..],
            "--origin-alpha",
            "[0, 1)",
        ),
        (
            &["identify", &data, "--noise-alpha", "-0.5", "--out", "o"][..],
            "--noise-alpha",
            "(0, 1)",
        ),
        (
            &["synth", "--seed", "-1", "--out", "o"][..],
            "--seed",
            "≥ 0",
        ),
        (
            &["sweep", "--samples", "-4", "--out", "o"][..],
            "--samples",
            "≥ 0",
        ),
        (
            &["sweep", "--seed", "-4", "--out", "o"][..],
            "--seed",
            "≥ 0",
        ),
        (&["sweep", "-j", "-2", "--out", "o"][..], "--threads", "256"),
        (
            &["check", "--certify-box", "--budget", "-5"][..],
            "--budget",
            "seconds",
        ),
        (
            &["check", "--certify-box", "--cover-cells", "11"][..],
            "--cover-cells",
            "12 ..= 4096",
        ),
    ] {
        let e = refused(d, args, &[option, "-", bound], "o");
        assert!(!e.contains("tip:"), "{e}");
        assert!(!e.contains("unexpected argument"), "{e}");
    }
}

// ---------------------------------------------------------------------------------------
// 8. `check --certify-box` under a time budget.

/// A budget too small for the certificate's SDPs stops them cleanly: the check ends with
/// its verdict, the arm's condition estimated only (never certified), and what was cut
/// listed under `not_done`.
#[test]
fn a_spent_budget_leaves_the_certificate_estimated_and_says_what_was_not_done() {
    let t = tempfile::tempdir().unwrap();
    let o = run(
        t.path(),
        &[
            "check",
            "--certify-box",
            "--budget",
            "0.5",
            "--pairs",
            "1",
            "--region-samples",
            "1",
            "--json",
            "--plot",
            "fig",
        ],
    );
    // The paper's box fails conditions whatever the budget: a verdict against, not an error.
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cut = v["not_done"].as_array().expect("not_done listed");
    assert!(!cut.is_empty(), "{v}");
    assert!(
        cut.iter()
            .all(|c| c.as_str().unwrap().contains("estimated")),
        "{cut:?}"
    );
    let cert = &v["arm_certificate"];
    assert_eq!(cert["verdict"], "estimated-only", "{cert}");
    assert!(cert["upper_bound"].is_null(), "{cert}");
    // The cover of the box's physical part, nothing of it certified, and its figure.
    let cover = &cert["cover"];
    assert_eq!(cover["certified_share"], 0.0, "{cover}");
    let cells = cover["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 24, "{cover}");
    assert!(cells.iter().all(|c| c["status"] != "certified"), "{cover}");
    let png = std::fs::read(t.path().join("fig/cover.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    let svg = std::fs::read_to_string(t.path().join("fig/cover.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("δ3"), "{svg:.200}");
    // The figure needs the cover.
    let o = run(t.path(), &["check", "--plot", "fig2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--certify-box"), "{}", stderr(&o));
    assert!(!t.path().join("fig2").exists());
    // A file where the figure's folder should be is refused before the work, by its option.
    std::fs::write(t.path().join("f"), "").unwrap();
    let o = run(t.path(), &["check", "--certify-box", "--plot", "f"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--plot f: not a folder"),
        "{}",
        stderr(&o)
    );
    // Without a budget nothing is listed as not done.
    let o = run(
        t.path(),
        &["check", "--pairs", "1", "--region-samples", "1", "--json"],
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v.get("not_done").is_none(), "{v}");
}
