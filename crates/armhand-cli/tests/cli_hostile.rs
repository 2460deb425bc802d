//! Hostile input and hostile conditions (issue 11): every bad input gets exit 2 with a
//! message naming field, value and bound and nothing written; no panic; outputs all or none
//! under kills and failed renames; a locked output folder; journals that cannot trap.

use std::fs;
use std::io::Write as _;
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

/// Exit 2, no panic, no seam, every needle in the message, and `out` not created.
fn refused(dir: &Path, args: &[&str], needles: &[&str], out: &str) {
    let o = run(dir, args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert!(!e.contains("panicked"), "{e}");
    assert_no_seam(&e);
    for n in needles {
        assert!(e.contains(n), "{args:?}: `{n}` not in: {e}");
    }
    assert!(!dir.join(out).exists(), "{args:?} wrote {out}");
}

fn short(extra: &str) -> String {
    format!("{extra}\n[simulation]\nstep = 0.001\nhorizon = 0.2\nsettle_time = 0.1\n")
}

#[test]
fn too_long_arrays_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let finger = |gains: &str, delta: &str| {
        format!("[[hand.fingers]]\nname = \"f\"\ngains = {gains}\ndelta = {delta}\n")
    };
    for (i, text) in [
        "[arm]\nz = [0.4507, 0.1575, 0.153, 99.0]\n".to_string(),
        "[arm]\ndelta = [0.0, 0.0, 0.0, 0.1]\n".to_string(),
        "[arm]\nz = [0.4507, 0.1575]\n".to_string(),
        finger("[0.05, -0.03, 1.0]", "[0.0, 0.0]"),
        finger("[0.05, -0.03]", "[0.0, 0.0, 7.0]"),
        "[uncertainty]\nparameters = [{ name = \"arm.delta[0]\", interval = [-0.5, 0.0, 0.5] }]\n"
            .to_string(),
    ]
    .iter()
    .enumerate()
    {
        let f = d.path().join(format!("s{i}.toml"));
        fs::write(&f, short(text)).unwrap();
        let f = f.to_str().unwrap();
        refused(d.path(), &["run", f, "--out", "o"], &["exactly"], "o");
        refused(
            d.path(),
            &["sweep", f, "--out", "o", "--samples", "2"],
            &["exactly"],
            "o",
        );
    }
}

#[test]
fn huge_names_levels_samples_and_threads_are_refused_before_work() {
    let d = tempfile::tempdir().unwrap();
    let name = d.path().join("name.toml");
    fs::write(&name, format!("name = \"{}\"\n", "n".repeat(70_000))).unwrap();
    let name = name.to_str().unwrap();
    for cmd in ["scenario", "run", "sweep", "check"] {
        refused(
            d.path(),
            &[cmd, name],
            &["`name`", "70000 characters", "256"],
            "out",
        );
    }
    let lv = d.path().join("levels.toml");
    fs::write(
        &lv,
        "[uncertainty]\nmethod = \"grid\"\nlevels = 9223372036854775807\n\
         parameters = [{ name = \"arm.delta[0]\", interval = [-0.5, 0.5] }]\n",
    )
    .unwrap();
    let lv = lv.to_str().unwrap();
    refused(
        d.path(),
        &["sweep", lv, "--out", "o"],
        &["uncertainty.levels", "10000"],
        "o",
    );
    let t0 = Instant::now();
    refused(
        d.path(),
        &[
            "sweep",
            "--method",
            "grid",
            "--levels",
            "1099511627776",
            "--out",
            "o",
        ],
        &["levels"],
        "o",
    );
    refused(
        d.path(),
        &["sweep", "--samples", "18446744073709551615", "--out", "o"],
        &["18446744073709551615", "1000000000"],
        "o",
    );
    refused(
        d.path(),
        &[
            "compare",
            "--sweep",
            "--samples",
            "1000000000000",
            "--out",
            "o",
        ],
        &["1000000000000"],
        "o",
    );
    refused(
        d.path(),
        &["compare", "--sweep", "--samples", "5000000", "--out", "o"],
        &["5000000", "1000000"],
        "o",
    );
    refused(
        d.path(),
        &["sweep", "--samples", "4", "--threads", "5000", "--out", "o"],
        &["--threads 5000", "256"],
        "o",
    );
    refused(
        d.path(),
        &[
            "run",
            &write(d.path(), "h.toml", "[simulation]\nhorizon = 100000.0\n"),
            "--out",
            "o",
        ],
        &["simulation.horizon", "100000000", "10000000"],
        "o",
    );
    assert!(
        t0.elapsed() < Duration::from_secs(60),
        "a refusal did work first"
    );
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn extreme_numbers_are_printed_in_scientific_form_and_blame_their_field() {
    let d = tempfile::tempdir().unwrap();
    let l1 = write(d.path(), "l1.toml", "[arm]\nl1 = 1e308\n");
    refused(
        d.path(),
        &["run", &l1, "--out", "o"],
        &["arm.l1", "1e308", "1000"],
        "o",
    );
    let step = write(d.path(), "step.toml", "[simulation]\nstep = 5e-324\n");
    let o = run(d.path(), &["run", &step, "--out", "o"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("5e-324"), "{e}");
    assert!(!e.contains("00000000000"), "{e}");
    assert!(e.len() < 600, "{e}");
}

#[test]
fn input_that_never_ends_is_refused_without_reading() {
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("fifo");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let t0 = Instant::now();
    let fifo = fifo.to_str().unwrap();
    refused(
        d.path(),
        &["run", fifo, "--out", "o"],
        &["not a regular file"],
        "o",
    );
    refused(
        d.path(),
        &["run", "/dev/zero", "--out", "o"],
        &["not a regular file"],
        "o",
    );
    refused(
        d.path(),
        &["identify", "/dev/zero", "--out", "o"],
        &["not a regular file"],
        "o",
    );
    let big = write(
        d.path(),
        "big.toml",
        &format!("name = \"{}\"\n", "x".repeat(10 << 20)),
    );
    refused(
        d.path(),
        &["run", &big, "--out", "o"],
        &["bytes", "1048576"],
        "o",
    );
    assert!(t0.elapsed() < Duration::from_secs(20));
}

#[test]
fn dash_is_standard_input_and_synth_out_dash_is_standard_output() {
    let d = tempfile::tempdir().unwrap();
    let paper = run(d.path(), &["scenario"]).stdout;
    let mut c = armhand(d.path())
        .args(["scenario", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    c.stdin.take().unwrap().write_all(&paper).unwrap();
    let o = c.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(o.stdout, paper);

    let o = run(d.path(), &["synth", "--out", "-", "--sweeps", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!d.path().join("-").exists());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with("finger,sweep,"), "{text}");
    // The CSV on standard output reads back through `-` on standard input.
    let mut c = armhand(d.path())
        .args(["identify", "-", "--out", "id", "-q"])
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    c.stdin.take().unwrap().write_all(text.as_bytes()).unwrap();
    assert!(c.wait().unwrap().success());
    assert!(d.path().join("id/identify.json").is_file());
}

#[test]
fn a_closed_or_full_stdout_ends_quietly_without_a_panic() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &short(""));
    for args in [
        vec!["run", s.as_str(), "--out", "o"],
        vec!["scenario"],
        vec!["check", "--json"],
    ] {
        // `armhand … | true`: the reader is gone before anything is printed.
        let mut c = armhand(d.path())
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(c.stdout.take());
        let o = c.wait_with_output().unwrap();
        let e = stderr(&o);
        assert!(!e.contains("panicked"), "{args:?}: {e}");
        assert!(
            matches!(o.status.code(), Some(0) | Some(4)),
            "{args:?}: {e}"
        );
        if args[0] != "check" {
            assert_eq!(o.status.code(), Some(0), "{args:?}: {e}");
        }
    }
    assert!(d.path().join("o/summary.json").is_file());
    let full = fs::File::create("/dev/full").unwrap();
    let o = armhand(d.path())
        .arg("scenario")
        .stdout(full)
        .output()
        .unwrap();
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("standard output") && !e.contains("panicked"),
        "{e}"
    );
}

#[test]
fn identify_refuses_nonsense_and_protects_its_input() {
    let d = tempfile::tempdir().unwrap();
    let o = run(
        d.path(),
        &["synth", "--out", "data.csv", "--sweeps", "3", "-q"],
    );
    assert!(o.status.success());
    let good = fs::read_to_string(d.path().join("data.csv")).unwrap();
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    // One force of 1e155 (squares overflow), one outlier of 1e300.
    for huge in ["1e155", "1e300"] {
        let mut l = lines.clone();
        let mut cols: Vec<&str> = l[5].split(',').collect();
        *cols.last_mut().unwrap() = huge;
        l[5] = cols.join(",");
        let f = write(d.path(), "bad.csv", &(l.join("\n") + "\n"));
        refused(
            d.path(),
            &["identify", &f, "--out", "o"],
            &["line 6", huge, "1e100"],
            "o",
        );
    }
    // 17 fingers.
    for (k, line) in lines.iter_mut().enumerate().skip(1) {
        if k % 17 == 0 {
            continue;
        }
        let mut cols: Vec<String> = line.split(',').map(String::from).collect();
        cols[0] = ((k % 17) + 1).to_string();
        *line = cols.join(",");
    }
    let f = write(d.path(), "many.csv", &(lines.join("\n") + "\n"));
    refused(
        d.path(),
        &["identify", &f, "--out", "o"],
        &["17", "16"],
        "o",
    );
    // synth values that would print as infinity.
    refused(
        d.path(),
        &["synth", "--drift", "1e308", "--out", "x.csv"],
        &["drift", "1e308"],
        "x.csv",
    );
    // --write onto the data file.
    let o = run(
        d.path(),
        &["identify", "data.csv", "--out", "o", "--write", "data.csv"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("data file"));
    assert_eq!(fs::read_to_string(d.path().join("data.csv")).unwrap(), good);
    assert!(!d.path().join("o").exists());
}

// ---------------------------------------------------------------------------------------
// All or none.

/// The bytes of every file in `dir` (not recursive), by name.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .flatten()
        .filter(|e| e.path().is_file())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn strays(parent: &Path) -> Vec<String> {
    fs::read_dir(parent)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".armhand-") || n.ends_with(".tmp"))
        .collect()
}

/// A small pseudo-random sequence (the test must not depend on a seed file).
fn delays(n: usize, max_ms: u64) -> Vec<u64> {
    let mut x = 0x9e37_79b9_7f4a_7c15u64 ^ u64::from(std::process::id());
    (0..n)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x % max_ms
        })
        .collect()
}

fn kill_after(mut c: std::process::Child, ms: u64) -> bool {
    std::thread::sleep(Duration::from_millis(ms));
    let finished = c.try_wait().unwrap().is_some();
    let _ = c.kill(); // SIGKILL
    let _ = c.wait();
    finished
}

#[test]
fn run_outputs_are_all_old_or_all_new_under_sigkill_at_random_moments() {
    let d = tempfile::tempdir().unwrap();
    let a = write(d.path(), "a.toml", &short("name = \"A\"\n"));
    let b = write(
        d.path(),
        "b.toml",
        &short("name = \"B\"\n[arm]\nkp = 350.0\n"),
    );
    assert!(run(d.path(), &["run", &b, "--out", "ref", "-q"])
        .status
        .success());
    let new = snapshot(&d.path().join("ref"));
    assert!(run(d.path(), &["run", &a, "--out", "o", "-q"])
        .status
        .success());
    let old = snapshot(&d.path().join("o"));
    assert_eq!(old.len(), 6);
    assert_ne!(old, new);
    let mut saw = [0usize; 2];
    for ms in delays(16, 400) {
        let c = armhand(d.path())
            .args(["run", &b, "--out", "o", "-q"])
            .spawn()
            .unwrap();
        kill_after(c, ms);
        let now = snapshot(&d.path().join("o"));
        if now == old {
            saw[0] += 1;
        } else if now == new {
            saw[1] += 1;
            // Back to the old files for the next kill.
            assert!(run(d.path(), &["run", &a, "--out", "o", "-q"])
                .status
                .success());
        } else {
            panic!(
                "after a kill at {ms} ms: a mix: {:?}",
                now.iter().map(|f| &f.0).collect::<Vec<_>>()
            );
        }
    }
    eprintln!("kills: {} left the old files, {} the new", saw[0], saw[1]);
    assert!(run(d.path(), &["run", &a, "--out", "o", "-q"])
        .status
        .success());
    assert_eq!(snapshot(&d.path().join("o")), old);
    assert!(strays(d.path()).is_empty(), "{:?}", strays(d.path()));
}

#[test]
fn a_directory_in_place_of_an_output_does_not_leave_a_mix() {
    // Today's main left run.csv and the figures beside the old summary.json when the rename
    // of summary.json failed. The folder swap replaces the whole set.
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &short(""));
    fs::create_dir_all(d.path().join("o/summary.json/inner")).unwrap();
    fs::write(d.path().join("o/keep.txt"), "mine").unwrap();
    let o = run(d.path(), &["run", &s, "--out", "o", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.path().join("o/summary.json").is_file());
    assert_eq!(
        fs::read_to_string(d.path().join("o/keep.txt")).unwrap(),
        "mine"
    );
    assert!(strays(d.path()).is_empty());
}

#[test]
fn sweep_outputs_are_all_old_or_all_new_under_sigkill() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &short(""));
    let sweep = |seed: &str| {
        vec![
            "sweep".to_string(),
            s.clone(),
            "--samples".into(),
            "12".into(),
            "--seed".into(),
            seed.into(),
            "--out".into(),
            "o".into(),
            "-q".into(),
            "--threads".into(),
            "1".into(),
        ]
    };
    let outputs = |dir: &Path| {
        snapshot(dir)
            .into_iter()
            .filter(|(n, _)| n != "journal.csv")
            .collect::<Vec<_>>()
    };
    assert!(armhand(d.path())
        .args(sweep("2"))
        .status()
        .unwrap()
        .success());
    let new = outputs(&d.path().join("o"));
    assert!(armhand(d.path())
        .args(sweep("1"))
        .status()
        .unwrap()
        .success());
    let old = outputs(&d.path().join("o"));
    assert_ne!(old, new);
    for ms in delays(10, 1500) {
        let c = armhand(d.path()).args(sweep("2")).spawn().unwrap();
        kill_after(c, ms);
        let now = outputs(&d.path().join("o"));
        assert!(now == old || now == new, "after a kill at {ms} ms: a mix");
        // Finish the interrupted sweep (or start afresh) and go back to the old one. A kill
        // before the new sweep wrote its journal's heading leaves the old finished sweep,
        // which `--resume` rightly refuses to continue as another: then start afresh.
        let journal = std::fs::read_to_string(d.path().join("o/journal.csv")).unwrap_or_default();
        let mut again = armhand(d.path());
        again.args(sweep("2"));
        if journal.lines().count() >= 2 || now == new {
            again.arg("--resume");
        }
        let o = again.output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(outputs(&d.path().join("o")), new);
        assert!(armhand(d.path())
            .args(sweep("1"))
            .status()
            .unwrap()
            .success());
    }
    assert!(strays(d.path()).is_empty(), "{:?}", strays(d.path()));
    assert!(!d.path().join("o/journal.csv").exists());
}

#[test]
fn a_second_sweep_into_a_busy_folder_is_refused_and_a_killed_ones_lock_is_gone() {
    let d = tempfile::tempdir().unwrap();
    let args = [
        "sweep",
        "--samples",
        "400",
        "--threads",
        "1",
        "--out",
        "o",
        "-q",
    ];
    let first = armhand(d.path()).args(args).spawn().unwrap();
    let t0 = Instant::now();
    while !d.path().join("o/journal.csv").exists() {
        assert!(t0.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(20));
    }
    let t1 = Instant::now();
    let o = run(d.path(), &args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("in use"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("(wait for it to finish, or choose another --out)"),
        "{}",
        stderr(&o)
    );
    assert_no_seam(&stderr(&o));
    let o = run(d.path(), &[&args[..], &["--resume"]].concat());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(t1.elapsed() < Duration::from_secs(10));
    // Killed: the kernel drops its lock; the sweep resumes.
    kill_after(first, 0);
    let o = run(
        d.path(),
        &[
            "sweep",
            "--samples",
            "400",
            "--threads",
            "2",
            "--out",
            "o",
            "-q",
            "--resume",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.path().join("o/samples.csv").is_file());
}

#[test]
fn journals_cannot_trap_a_sweep() {
    let d = tempfile::tempdir().unwrap();
    let s = write(d.path(), "s.toml", &short(""));
    let base = ["sweep", s.as_str(), "--samples", "6", "--out", "o", "-q"];
    // An empty journal (a disk full at the start) is no journal, with or without --resume.
    fs::create_dir(d.path().join("o")).unwrap();
    fs::write(d.path().join("o/journal.csv"), "").unwrap();
    let o = run(d.path(), &[&base[..], &["--resume"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let done = snapshot(&d.path().join("o"));
    fs::write(d.path().join("o/journal.csv"), "# armhand sweep jour").unwrap();
    let o = run(d.path(), &base);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(snapshot(&d.path().join("o")), done);

    // A finished sweep is not overwritten by --resume with other settings.
    let o = run(
        d.path(),
        &[&base[..], &["--seed", "2", "--resume"]].concat(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("finished"), "{}", stderr(&o));
    assert_eq!(snapshot(&d.path().join("o")), done);

    // A journal with CRLF line endings is this sweep's.
    let summary = String::from_utf8(
        done.iter()
            .find(|f| f.0 == "summary.json")
            .unwrap()
            .1
            .clone(),
    )
    .unwrap();
    let hash = summary
        .split("\"hash\": \"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    let samples = String::from_utf8(
        done.iter()
            .find(|f| f.0 == "samples.csv")
            .unwrap()
            .1
            .clone(),
    )
    .unwrap();
    let rows: Vec<&str> = samples.lines().collect();
    let mut journal =
        format!("# armhand sweep journal · hash {hash} · shard 1/1 · samples 0..6 of 6\r\n");
    for r in &rows[..4] {
        journal.push_str(r);
        journal.push_str("\r\n");
    }
    fs::write(d.path().join("o/journal.csv"), journal).unwrap();
    let o = run(d.path(), &[&base[..], &["--resume"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(snapshot(&d.path().join("o")), done);
}

/// Found by the fuzz test: a force reference of −1e308 overflows the commanded pressure to
/// −inf at t = 0; that is a divergence of the finger's numbers, not a branch verdict, and
/// summary.json must not hold `inf`.
#[test]
fn an_overflowing_pressure_is_a_divergence_and_summary_holds_no_inf() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("s.toml"),
        "[simulation]\nhorizon = 0.2\nsettle_time = 0.1\n[hand.reference]\npreload = -1e308\n",
    )
    .unwrap();
    let o = armhand(dir.path())
        .args(["run", "s.toml", "--out", "o", "-q"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3));
    let s = fs::read_to_string(dir.path().join("o/summary.json")).unwrap();
    assert!(!s.contains("inf") && !s.contains("NaN"), "{s}");
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(v["outcome"]["kind"], "diverged");
    assert_eq!(v["outcome"]["part"]["finger"], 1);
}
