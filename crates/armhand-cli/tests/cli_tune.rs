//! `armhand tune`, run as a user runs it: the shipped example (shrunk), its outputs, a real
//! kill and `--resume` to the same bytes, bad `[tune]` input.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::assert_no_seam;

const OUTPUTS: [&str; 4] = ["tuned.toml", "tune.json", "tune.png", "tune.svg"];

fn armhand(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armhand"));
    c.current_dir(dir);
    c
}

fn run(dir: &Path, args: &[&str]) -> Output {
    armhand(dir).args(args).output().unwrap()
}

/// A tune that ran to the end: exit 0 when tune.json's status is `feasible`, 4 (a verdict
/// against, with every output written) when it is `infeasible`.
fn tune_ran(dir: &Path, args: &[&str]) -> Output {
    let o = run(dir, args);
    let out = args[args.iter().position(|a| *a == "--out").unwrap() + 1];
    let text = fs::read_to_string(dir.join(out).join("tune.json")).unwrap_or_else(|e| {
        panic!(
            "armhand {args:?}: {e}: {}",
            String::from_utf8_lossy(&o.stderr)
        )
    });
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let want = match v["status"].as_str().unwrap() {
        "feasible" => 0,
        "infeasible" => 4,
        s => panic!("status {s}"),
    };
    assert_eq!(
        o.status.code(),
        Some(want),
        "armhand {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    if want == 4 {
        assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: infeasible"));
    }
    o
}

fn ok(dir: &Path, args: &[&str]) -> Output {
    let o = run(dir, args);
    assert!(
        o.status.success(),
        "armhand {args:?}: {}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

fn bad_input(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "armhand {args:?}: {err}");
    assert_no_seam(&err);
    err
}

/// scenarios/tune-paper.toml with a smaller budget and sample sets, and a shorter horizon
/// (a `[simulation]` table put before `[tune]`; the example has none: it runs the default
/// integrator).
fn example(dir: &Path, solver: &str, evaluations: u64, horizon: f64) -> PathBuf {
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let key = line.split('=').next().unwrap_or("").trim();
        let l = match key {
            "[simulation]" => panic!("the example pins no [simulation] field"),
            "[tune]" => format!(
                "[simulation]\nhorizon = {horizon:?}\nsettle_time = {:?}\n\n[tune]",
                horizon / 2.0
            ),
            "solver" => format!("solver = \"{solver}\""),
            "evaluations" => format!("evaluations = {evaluations}"),
            "samples" => "samples = 8".into(),
            "particles" => "particles = 4".into(),
            "validation_samples" => "validation_samples = 16".into(),
            _ => line.to_string(),
        };
        out.push_str(&l);
        out.push('\n');
    }
    let p = dir.join("tune.toml");
    fs::write(&p, out).unwrap();
    p
}

fn bytes(dir: &Path) -> Vec<Vec<u8>> {
    OUTPUTS
        .iter()
        .map(|f| fs::read(dir.join(f)).unwrap())
        .collect()
}

#[test]
fn the_example_tunes_and_its_tuned_scenario_runs_and_is_checked() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    example(d, "particle-swarm", 8, 1.0);
    let o = tune_ran(d, &["tune", "tune.toml", "--out", "o", "--threads", "2"]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("status: "), "{table}");
    assert!(table.contains("evaluations/s"), "{table}");
    for f in OUTPUTS {
        assert!(d.join("o").join(f).is_file(), "{f}");
    }
    assert!(!d.join("o/journal.jsonl").exists());
    let v: serde_json::Value =
        serde_json::from_slice(&fs::read(d.join("o/tune.json")).unwrap()).unwrap();
    assert_eq!(v["evaluations"].as_array().unwrap().len(), 9);
    assert_eq!(v["start"]["parameters"]["arm.kp"], 400.0);
    let best = &v["best"]["parameters"];
    // The tuned scenario holds the best values, runs, and check accepts it (exit 0 or 4 for
    // a failing condition, never 2).
    let tuned = fs::read_to_string(d.join("o/tuned.toml")).unwrap();
    assert!(
        tuned.contains(&format!("kp = {:?}", best["arm.kp"].as_f64().unwrap())),
        "{tuned}"
    );
    let r = run(d, &["run", "o/tuned.toml", "--out", "r", "-q"]);
    assert!(matches!(r.status.code(), Some(0 | 3)), "{r:?}");
    let c = run(d, &["check", "o/tuned.toml"]);
    assert!(matches!(c.status.code(), Some(0 | 4)), "{c:?}");
    // Tuning the tuned file again is accepted as it is; one thread gives the same bytes.
    tune_ran(
        d,
        &[
            "tune",
            "tune.toml",
            "--out",
            "o1",
            "--threads",
            "1",
            "--quiet",
        ],
    );
    assert_eq!(bytes(&d.join("o")), bytes(&d.join("o1")));
}

#[test]
fn a_killed_tune_resumes_to_the_same_bytes() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    example(d, "nelder-mead", 40, 12.0);
    tune_ran(d, &["tune", "tune.toml", "--out", "whole", "--quiet"]);
    let mut child = armhand(d)
        .args(["tune", "tune.toml", "--out", "cut", "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let journal = d.join("cut/journal.jsonl");
    let start = Instant::now();
    loop {
        let lines = fs::read_to_string(&journal).map_or(0, |s| s.lines().count());
        if lines >= 6 {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the tune ended before it could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // A line torn by the kill is dropped on resume.
    let mut j = fs::read_to_string(&journal).unwrap();
    j.push_str("{\"index\":99,\"x\":[1");
    fs::write(&journal, j).unwrap();
    // Without --resume the folder is refused.
    let err = bad_input(d, &["tune", "tune.toml", "--out", "cut", "--quiet"]);
    assert!(err.contains("--resume"), "{err}");
    tune_ran(
        d,
        &["tune", "tune.toml", "--out", "cut", "--resume", "--quiet"],
    );
    assert_eq!(bytes(&d.join("whole")), bytes(&d.join("cut")));
    assert!(!journal.exists());
}

#[test]
fn bad_tune_input_exits_2_naming_the_field_and_writes_nothing() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let p = example(d, "particle-swarm", 8, 1.0);
    let good = fs::read_to_string(&p).unwrap();
    let cases = [
        (
            "bounds = [2.05, 2.95]",
            "bounds = [0.5, 1.5]",
            "tune.parameters[3].bounds",
        ),
        (
            "name = \"hand.beta\"",
            "name = \"hand.gamma\"",
            "tune.parameters[3].name",
        ),
        (
            "weight = 1000.0 ",
            "weight = -1.0 ",
            "tune.objective[0].weight",
        ),
        (
            "completed = 0.8 ",
            "completed = 1.2 ",
            "tune.constraints.completed",
        ),
        (
            "validation_seed = 1",
            "validation_seed = 0",
            "tune.validation_seed",
        ),
        ("particles = 4", "particles = 4\nswarm = 3", "swarm"),
        (
            "statistic = \"quantile\"\nq = 0.99\nweight = 1000.0",
            "statistic = \"max\"\nq = 0.99\nweight = 1000.0",
            "tune.objective[0].q",
        ),
    ];
    for (from, to, field) in cases {
        assert!(good.contains(from), "{from}");
        fs::write(d.join("bad.toml"), good.replacen(from, to, 1)).unwrap();
        let err = bad_input(d, &["tune", "bad.toml", "--out", "never"]);
        assert!(err.contains(field), "{field}: {err}");
        assert!(!d.join("never").exists());
    }
    fs::write(d.join("plain.toml"), "name = \"plain\"\n").unwrap();
    let err = bad_input(d, &["tune", "plain.toml", "--out", "never"]);
    assert!(err.contains("[tune]"), "{err}");
    assert!(!d.join("never").exists());
}

#[test]
fn the_scenario_command_keeps_the_tune_section() {
    let t = tempfile::tempdir().unwrap();
    let d = t.path();
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    );
    let o = ok(d, &["scenario", shipped]);
    let printed = String::from_utf8(o.stdout).unwrap();
    for part in [
        "\n[tune]\n",
        "evaluations = 400\n",
        "[[tune.parameters]]\nname = \"hand.beta\"\nbounds = [2.05, 2.95]\n",
        "[[tune.objective]]\nmetric = \"force_error_max_settled_n\"\nstatistic = \"quantile\"\nq = 0.99\nweight = 3333.0\n",
        "[tune.constraints]\ncompleted = 0.8\ntorque_peak_nm = 10.0\npressure_peak_kpa = 50.0\nconditions = [\"robust-stability\"]\n",
    ] {
        assert!(printed.contains(part), "{part}\nnot in\n{printed}");
    }
    // The printed file is the same scenario: printed again it gives the same text, and
    // `tune` reads its `[tune]` (a bad budget in it is named).
    fs::write(d.join("printed.toml"), &printed).unwrap();
    let again = ok(d, &["scenario", "printed.toml"]);
    assert_eq!(String::from_utf8(again.stdout).unwrap(), printed);
    fs::write(
        d.join("bad.toml"),
        printed.replacen("evaluations = 400", "evaluations = 0", 1),
    )
    .unwrap();
    let err = bad_input(d, &["tune", "bad.toml", "--out", "never"]);
    assert!(err.contains("tune.evaluations"), "{err}");
}
