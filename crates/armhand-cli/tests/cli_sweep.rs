//! `armhand sweep` and `armhand merge`, run as a user runs them: determinism across thread
//! counts and shards, resume after a real kill, skipped non-physical corners, sweeps that
//! fail, bad settings.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::assert_no_seam;

const OUTPUTS: [&str; 5] = [
    "samples.csv",
    "summary.json",
    "sweep.png",
    "sweep.svg",
    "worst.toml",
];

fn armhand(dir: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_armhand"));
    c.current_dir(dir);
    c
}

fn run(dir: &Path, args: &[&str]) -> Output {
    armhand(dir).args(args).output().unwrap()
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

/// Runs a command that must fail with bad input (exit 2) and returns its message.
fn bad_input(dir: &Path, args: &[&str]) -> String {
    let o = run(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "armhand {args:?}: {err}");
    assert_no_seam(&err);
    err
}

/// The paper's scenario and uncertainty set on a short horizon, plus `extra` TOML.
fn scenario(dir: &Path, horizon: f64, extra: &str) -> PathBuf {
    let p = dir.join("scenario.toml");
    fs::write(
        &p,
        format!(
            "[simulation]\nhorizon = {horizon:?}\nsettle_time = {:?}\n{extra}",
            horizon / 2.0
        ),
    )
    .unwrap();
    p
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Every output file of two folders, byte for byte.
fn assert_same_outputs(a: &Path, b: &Path) {
    for f in OUTPUTS {
        let (x, y) = (fs::read(a.join(f)), fs::read(b.join(f)));
        assert!(x.is_ok(), "{} missing", a.join(f).display());
        assert!(
            x.unwrap() == y.unwrap(),
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

fn lines(path: &Path) -> usize {
    fs::read_to_string(path).map_or(0, |t| t.lines().count())
}

#[test]
fn a_sweep_gives_the_same_bytes_on_one_and_two_threads() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (dir, threads) in [(a.path(), "1"), (b.path(), "2")] {
        scenario(dir, 1.0, "[uncertainty]\nmethod = \"latin-hypercube\"\n");
        let o = ok(
            dir,
            &[
                "sweep",
                "scenario.toml",
                "--samples",
                "48",
                "--seed",
                "7",
                "--threads",
                threads,
                "--out",
                "out",
            ],
        );
        // Not a terminal: no progress bar, nothing on stderr.
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains("wrote out: samples.csv"));
    }
    let (oa, ob) = (a.path().join("out"), b.path().join("out"));
    assert_same_outputs(&oa, &ob);
    let mut names: Vec<String> = fs::read_dir(&oa)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "samples.csv",
            "summary.json",
            "sweep.png",
            "sweep.svg",
            "worst.toml"
        ]
    );

    let csv = fs::read_to_string(oa.join("samples.csv")).unwrap();
    let mut rows = csv.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    assert_eq!(head[..2], ["sample", "arm.delta[0]"]);
    assert!(head.contains(&"outcome") && head.contains(&"force_error_max_settled_n"));
    let rows: Vec<Vec<&str>> = rows.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 48);
    assert!(rows
        .iter()
        .enumerate()
        .all(|(i, r)| r[0] == i.to_string() && r.len() == head.len()));

    let s = summary(&oa);
    assert_eq!(s["sweep"]["method"], "latin-hypercube");
    assert_eq!(s["sweep"]["samples"], 48);
    let counts = &s["counts"];
    assert_eq!(counts["total"], 48);
    let sum: u64 = [
        "completed",
        "diverged",
        "no-loop-solution",
        "several-loop-solutions",
        "loop-continuum",
        "off-branch",
        "non-physical",
        "invalid",
    ]
    .iter()
    .map(|k| counts[k].as_u64().unwrap())
    .sum();
    assert_eq!(sum, 48);
    assert!(counts["non-physical"].as_u64().unwrap() > 0);
    let q = &s["quantiles"]["endpoint_error_max_m"];
    let v = |k: &str| q[k].as_f64().unwrap();
    assert!(v("median") <= v("p95") && v("p95") <= v("p99") && v("p99") <= v("max"));
    assert_eq!(q["count"], counts["completed"]);
    assert_eq!(s["worst"]["command"], "armhand run worst.toml --out worst");
}

/// 256 samples of the paper's set over its whole horizon in 1, 2 and 4 SIMD lanes, on one
/// and two threads: the same samples.csv byte for byte (the lanes compute each sample's
/// scalar run to the bit), and the worst sample's `worst.toml` reruns to its row's figures.
#[test]
fn samples_in_any_lane_width_and_thread_count_give_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut first: Option<Vec<u8>> = None;
    for (lanes, threads) in [("1", "1"), ("2", "2"), ("4", "1"), ("4", "2")] {
        let out = format!("out-{lanes}-{threads}");
        ok(
            d,
            &[
                "sweep",
                "--samples",
                "256",
                "--seed",
                "3",
                "--lanes",
                lanes,
                "--threads",
                threads,
                "--out",
                &out,
            ],
        );
        let bytes = fs::read(d.join(&out).join("samples.csv")).unwrap();
        match &first {
            None => first = Some(bytes),
            Some(f) => assert!(
                *f == bytes,
                "--lanes {lanes} --threads {threads}: samples.csv differs"
            ),
        }
    }
    // The worst sample rerun by itself (`armhand run worst.toml`, exit 3 if it failed):
    // its figures are the sweep's, to the last bit.
    let out = d.join("out-4-2");
    let worst = summary(&out)["worst"].clone();
    let o = run(&out, &["run", "worst.toml", "--out", "worst"]);
    assert!(matches!(o.status.code(), Some(0 | 3)), "{o:?}");
    let rerun = summary(&out.join("worst"));
    assert_eq!(rerun["outcome"]["kind"], worst["outcome"]["kind"]);
    assert_eq!(rerun["outcome"]["t_s"], worst["outcome"]["t_s"]);
    for key in [
        "endpoint_error_max_m",
        "endpoint_error_rms_m",
        "endpoint_error_final_m",
        "force_error_max_n",
        "force_error_max_settled_n",
        "torque_peak_nm",
    ] {
        assert_eq!(rerun["metrics"][key], worst["metrics"][key], "{key}");
    }
    let err = bad_input(
        d,
        &["sweep", "--samples", "4", "--lanes", "3", "--out", "x"],
    );
    assert!(
        err.contains("--lanes 3") && err.contains("1, 2, 4"),
        "{err}"
    );
    assert!(!d.join("x").exists());
}

#[test]
fn shards_run_as_separate_processes_merge_into_the_unsharded_sweep() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let common = [
        "sweep",
        "scenario.toml",
        "--samples",
        "40",
        "--seed",
        "3",
        "--threads",
        "1",
    ];
    scenario(a.path(), 1.0, "");
    scenario(b.path(), 1.0, "");
    ok(a.path(), &[&common[..], &["--out", "out"]].concat());
    let children: Vec<_> = (1..=3)
        .map(|k| {
            let shard = format!("{k}/3");
            let out = format!("s{k}");
            armhand(b.path())
                .args(common)
                .args(["--shard", &shard, "--out", &out])
                .stdout(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let part = summary(&b.path().join("s2"));
    assert_eq!(part["sweep"]["shard"]["k"], 2);
    assert_eq!(part["counts"]["total"], 13); // samples 13..26 of 40
    assert_eq!(
        part["sweep"]["hash"],
        summary(&a.path().join("out"))["sweep"]["hash"]
    );
    assert_eq!(lines(&b.path().join("s2/samples.csv")), 14);

    // Into a folder of another name: no output holds its own folder, so the bytes are the same.
    ok(b.path(), &["merge", "s3", "s1", "s2", "--out", "merged"]);
    assert_same_outputs(&a.path().join("out"), &b.path().join("merged"));

    // An incomplete set names what is missing, and writes nothing.
    let e = bad_input(b.path(), &["merge", "s1", "s3", "--out", "bad"]);
    assert!(
        e.contains("missing shard 2/3") && e.contains("samples 13..26"),
        "{e}"
    );
    // The same shard twice.
    let e = bad_input(b.path(), &["merge", "s1", "s2", "s2", "s3", "--out", "bad"]);
    assert!(e.contains("overlap") || e.contains("twice"), "{e}");
    // A shard of another sweep (another seed).
    ok(
        b.path(),
        &[
            "sweep",
            "scenario.toml",
            "--samples",
            "40",
            "--seed",
            "4",
            "--threads",
            "1",
            "--shard",
            "2/3",
            "--out",
            "other",
        ],
    );
    let e = bad_input(b.path(), &["merge", "s1", "other", "s3", "--out", "bad"]);
    assert!(e.contains("another sweep"), "{e}");
    // An unfinished shard.
    fs::create_dir(b.path().join("unfinished")).unwrap();
    fs::write(
        b.path().join("unfinished/journal.csv"),
        "# armhand sweep journal\n",
    )
    .unwrap();
    let e = bad_input(
        b.path(),
        &["merge", "s1", "s2", "unfinished", "--out", "bad"],
    );
    assert!(e.contains("unfinished") && e.contains("--resume"), "{e}");
    // Not a sweep at all.
    let e = bad_input(b.path(), &["merge", "s1", "nowhere", "--out", "bad"]);
    assert!(e.contains("nowhere"), "{e}");
    assert!(!b.path().join("bad").exists());
}

#[test]
fn a_killed_sweep_resumes_to_the_same_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let args = ["sweep", "--samples", "1500", "--seed", "2", "--out", "out"];
    ok(a.path(), &[&args[..], &["--threads", "2"]].concat());

    let journal = b.path().join("out/journal.csv");
    let mut child = armhand(b.path())
        .args(args)
        .args(["--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while lines(&journal) < 2 + 40 {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the sweep wrote no rows"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let kept = lines(&journal);
    assert!((42..1502).contains(&kept), "{kept} journal lines");
    assert!(
        !b.path().join("out/samples.csv").exists(),
        "killed before the end"
    );
    // A line torn by the kill is dropped on resume.
    let mut text = fs::read(&journal).unwrap();
    text.extend_from_slice(b"99999,0.1,0.2");
    fs::write(&journal, &text).unwrap();

    let e = bad_input(b.path(), &[&args[..], &["--threads", "2"]].concat());
    assert!(e.contains("--resume"), "{e}");
    let e = bad_input(
        b.path(),
        &[
            "sweep",
            "--samples",
            "1500",
            "--seed",
            "5",
            "--out",
            "out",
            "--resume",
        ],
    );
    assert!(e.contains("another sweep"), "{e}");
    assert!(journal.exists(), "a refused resume keeps the journal");

    ok(
        b.path(),
        &[&args[..], &["--threads", "2", "--resume"]].concat(),
    );
    assert_same_outputs(&a.path().join("out"), &b.path().join("out"));
    assert!(!journal.exists(), "the journal is removed at the end");
    let o = ok(b.path(), &[&args[..], &["--resume"]].concat());
    assert!(String::from_utf8_lossy(&o.stdout).contains("already complete"));
    assert_same_outputs(&a.path().join("out"), &b.path().join("out"));
}

#[test]
fn the_non_physical_corners_of_the_paper_box_are_skipped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    scenario(dir.path(), 0.2, "");
    ok(
        dir.path(),
        &[
            "sweep",
            "scenario.toml",
            "--method",
            "corners",
            "--out",
            "out",
        ],
    );
    let s = summary(&dir.path().join("out"));
    assert_eq!(s["sweep"]["samples"], 512);
    assert_eq!(s["counts"]["total"], 512);
    assert_eq!(
        s["counts"]["non-physical"], 256,
        "4 of the 8 arm corners, × 2^6 finger corners"
    );
    assert_eq!(s["counts"]["skipped"], 256);
    let csv = fs::read_to_string(dir.path().join("out/samples.csv")).unwrap();
    let skipped = csv
        .lines()
        .filter(|l| l.contains(",non-physical,,violates "))
        .count();
    assert_eq!(skipped, 256);
    let e = bad_input(
        dir.path(),
        &[
            "sweep",
            "scenario.toml",
            "--method",
            "corners",
            "--samples",
            "100",
            "--out",
            "bad",
        ],
    );
    assert!(e.contains("exactly 512 samples"), "{e}");
}

#[test]
fn a_sweep_whose_every_run_fails_still_writes_a_complete_summary() {
    let dir = tempfile::tempdir().unwrap();
    scenario(dir.path(), 0.5, "[limits]\nmax_joint_speed = 1e-9\n");
    let o = ok(
        dir.path(),
        &["sweep", "scenario.toml", "--samples", "20", "--out", "out"],
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("\nworst (the most severe failure"));
    let out = dir.path().join("out");
    let s = summary(&out);
    let c = &s["counts"];
    assert_eq!(
        c["diverged"].as_u64().unwrap() + c["non-physical"].as_u64().unwrap(),
        20
    );
    assert_eq!(c["completed"], 0);
    for q in [
        "endpoint_error_max_m",
        "endpoint_error_rms_m",
        "force_error_max_n",
        "force_error_max_settled_n",
    ] {
        assert!(s["quantiles"][q].is_null(), "{q}");
    }
    let worst = &s["worst"];
    assert_eq!(worst["outcome"]["kind"], "diverged");
    assert_eq!(worst["parameters"].as_array().unwrap().len(), 9);
    for f in OUTPUTS {
        assert!(out.join(f).is_file(), "{f}");
    }
    // The command, run in the sweep's folder, reruns that sample alone, with full output, and
    // it fails the same way.
    let cmd = worst["command"].as_str().unwrap();
    let words: Vec<&str> = cmd.split(' ').collect();
    assert_eq!(words[..2], ["armhand", "run"]);
    let o = run(&out, &words[1..]);
    assert_eq!(o.status.code(), Some(3));
    let single = summary(&out.join("worst"));
    assert_eq!(single["outcome"]["kind"], "diverged");
    assert_eq!(single["outcome"]["t_s"], worst["outcome"]["t_s"]);

    // Every sample skipped: still a complete summary, without a worst sample.
    let dir = tempfile::tempdir().unwrap();
    scenario(
        dir.path(),
        0.5,
        "[uncertainty]\nparameters = [\n  { name = \"arm.delta[0]\", values = [-0.5] },\n  \
         { name = \"arm.delta[1]\", values = [0.5] },\n  { name = \"arm.delta[2]\", interval = [-0.5, 0.5] },\n]\n",
    );
    ok(
        dir.path(),
        &["sweep", "scenario.toml", "--samples", "10", "--out", "out"],
    );
    let s = summary(&dir.path().join("out"));
    assert_eq!(s["counts"]["non-physical"], 10);
    assert!(s["worst"].is_null());
    assert!(!dir.path().join("out/worst.toml").exists());
    assert!(dir.path().join("out/sweep.svg").is_file());
}

#[test]
fn bad_settings_are_clear_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = |name: &str, text: &str| {
        fs::write(d.join(name), text).unwrap();
    };
    file(
        "empty.toml",
        "[uncertainty]\nparameters = [{ name = \"arm.delta[0]\", interval = [0.3, 0.3] }]\n",
    );
    file(
        "unknown.toml",
        "[uncertainty]\nparameters = [{ name = \"arm.mass\", interval = [0.1, 0.3] }]\n",
    );
    file(
        "kp.toml",
        "[uncertainty]\nparameters = [{ name = \"arm.kp\", interval = [-10.0, 10.0] }]\n",
    );
    let cases: [(&[&str], &str); 11] = [
        (
            &["--samples", "0"],
            "needs a sample count ≥ 1; got 0 (--samples N)",
        ),
        (&[], "needs a sample count ≥ 1; got none (--samples N)"),
        (
            &["empty.toml", "--samples", "5"],
            "`uncertainty.parameters[0].interval` = [0.3, 0.3]: needs finite lo < hi",
        ),
        (
            &["unknown.toml", "--samples", "5"],
            "unknown parameter; the names are",
        ),
        (
            &["kp.toml", "--samples", "5"],
            "reaches -10.0, which the scenario rejects: `arm.kp`",
        ),
        (
            &["--samples", "5", "--shard", "0/3"],
            "shard 0/3: K and N count from 1",
        ),
        (
            &["--samples", "5", "--shard", "4/3"],
            "shard 4/3: K must be ≤ N",
        ),
        (
            &["--samples", "5", "--shard", "2-3"],
            "shard `2-3`: expected K/N",
        ),
        (
            &["--samples", "5", "--shard", "1/0"],
            "K and N count from 1",
        ),
        (
            &["--samples", "5", "--threads", "0"],
            "--threads must be at least 1",
        ),
        (&["--method", "grid", "--levels", "1"], "uncertainty.levels"),
    ];
    for (args, needle) in cases {
        let all = [&["sweep"][..], args, &["--out", "out"]].concat();
        let e = bad_input(d, &all);
        assert!(e.contains(needle), "{args:?}: {e}");
        assert!(!d.join("out").exists(), "{args:?} wrote something");
    }
}

#[test]
fn the_shipped_sweep_example_runs() {
    let dir = tempfile::tempdir().unwrap();
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sweep/gains.toml");
    let example = example.to_str().unwrap();
    ok(
        dir.path(),
        &["sweep", example, "--samples", "6", "--out", "out"],
    );
    let s = summary(&dir.path().join("out"));
    assert_eq!(s["sweep"]["method"], "latin-hypercube");
    assert_eq!(s["sweep"]["parameters"].as_array().unwrap().len(), 8);
    assert_eq!(s["counts"]["total"], 6);
}

/// The worst sample follows docs/sweep.md's rule over samples.csv (the most severe kind, then
/// the earliest failure, then the largest endpoint error, then the lowest index), and the
/// terminal prints its numbers as `run` does (`-3.298791 kPa`, not `-3.2987912125134686e0`).
#[test]
fn the_worst_sample_is_the_stated_rules_and_reads_like_run() {
    let dir = tempfile::tempdir().unwrap();
    let o = ok(
        dir.path(),
        &[
            "sweep",
            "--samples",
            "60",
            "--seed",
            "0",
            "-j",
            "2",
            "--out",
            "out",
        ],
    );
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    let s = summary(&dir.path().join("out"));
    let csv = fs::read_to_string(dir.path().join("out/samples.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (ks, kt, ke, kd) = (
        col("outcome"),
        col("outcome_t_s"),
        col("endpoint_error_max_m"),
        col("outcome_detail"),
    );
    let severity = |k: &str| match k {
        "diverged" => 3,
        "no-loop-solution" | "several-loop-solutions" | "loop-continuum" => 2,
        "off-branch" => 1,
        _ => 0,
    };
    let mut best: Option<(i32, f64, f64, i64, Vec<String>)> = None;
    for l in lines {
        let c: Vec<String> = l.split(',').map(str::to_string).collect();
        let sev = severity(&c[ks]);
        if sev == 0 {
            continue;
        }
        let key = (
            sev,
            -c[kt].parse::<f64>().unwrap(),
            c[ke].parse::<f64>().unwrap_or(f64::NEG_INFINITY),
            -c[0].parse::<i64>().unwrap(),
            c,
        );
        let better = match &best {
            None => true,
            Some(b) => (key.0, key.1, key.2, key.3)
                .partial_cmp(&(b.0, b.1, b.2, b.3))
                .unwrap()
                .is_gt(),
        };
        if better {
            best = Some(key);
        }
    }
    let best = best.expect("the paper's set has failed samples");
    assert_eq!(s["worst"]["sample"].as_i64(), Some(-best.3), "{text}");
    assert_eq!(s["worst_failure"]["sample"], s["worst"]["sample"]);
    let detail = &best.4[kd];
    assert!(text.contains(detail.as_str()), "{detail} not in {text}");
    // Numbers as run writes them: a pressure to 6 decimals, never Rust's `e0` form.
    assert!(
        !text.contains("e0 kPa") && !csv.contains("e0 kPa"),
        "{text}"
    );
    if detail.contains("kPa") {
        let p = detail
            .split("pressure ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap();
        assert_eq!(p.split('.').nth(1).map(str::len), Some(6), "{detail}");
    }
    assert!(
        text.contains(" s ("),
        "the worst line gives the time: {text}"
    );
    // One vocabulary: sweep.png/.svg's title counts the outcomes by the terminal's names
    // ("off-branch 6", not "6 failed").
    let outcomes = text
        .lines()
        .find_map(|l| l.strip_prefix("outcomes: "))
        .unwrap();
    let svg = fs::read_to_string(dir.path().join("out/sweep.svg")).unwrap();
    assert!(svg.contains(&format!("— {outcomes}")), "{outcomes}");
    assert!(!svg.contains(" failed · "));
    // A failure is the worst, and the largest completed error is named beside it.
    assert!(
        text.contains("of the completed runs, the largest endpoint error: sample"),
        "{text}"
    );
}

/// docs/sweep.md sizes cluster jobs from the per-sample CPU time it measures, not from an
/// older figure: the cluster section's bold figure is the measured one.
#[test]
fn the_cluster_section_sizes_jobs_from_the_measured_per_sample_time() {
    let doc =
        fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/sweep.md")).unwrap();
    let figure = |text: &str| {
        let end = text
            .find(" ms of CPU per")
            .expect("a per-sample CPU figure");
        let start = text[..end].rfind("**").expect("in bold") + 2;
        text[start..end].to_string()
    };
    let cluster = &doc[doc.find("Resources come from the submitter").unwrap()..];
    let cluster = &cluster[..cluster.find("\n\n").unwrap()];
    // The figure is the Speed table's measurement with today's default integrator, and the
    // section says how it was measured.
    let measured = &doc[doc
        .find("| 400 samples of the paper's set, 1 thread")
        .unwrap()..];
    let measured = &measured[..measured.find('\n').unwrap()];
    assert_eq!(figure(cluster), figure(measured), "{cluster}");
    assert!(
        cluster.contains("--samples 400 --seed 7 --threads 1"),
        "{cluster}"
    );
    assert!(!cluster.contains("about 1 ms of CPU per sample"));
    // The worked example is that figure's arithmetic: 15,625 samples a task on 2 CPUs.
    let ms: f64 = figure(cluster).parse().unwrap();
    let secs = 1_000_000.0 / 64.0 * ms * 1e-3 / 2.0;
    assert!(
        cluster.contains(&format!("≈ {secs:.0} s a task")),
        "{secs}: {cluster}"
    );
}
