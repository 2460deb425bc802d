//! The `armhand` binary, run as a user runs it.

use assert_cmd::Command;
use std::fs;
use std::path::{Path, PathBuf};

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

fn scenario_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("scenario.toml");
    fs::write(&p, text).unwrap();
    p
}

const OUTPUTS: [&str; 6] = [
    "run.csv",
    "summary.json",
    "fig5.png",
    "fig5.svg",
    "fig6.png",
    "fig6.svg",
];

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

fn assert_no_non_finite(out: &Path) {
    for name in ["run.csv", "summary.json", "fig5.svg", "fig6.svg"] {
        let text = fs::read_to_string(out.join(name)).unwrap().to_lowercase();
        for bad in ["nan", "inf"] {
            assert!(
                !text
                    .split(|c: char| !c.is_ascii_alphanumeric())
                    .any(|w| w == bad || w == "infinity"),
                "{name} contains {bad}"
            );
        }
    }
}

#[test]
fn default_run_writes_every_output_and_reproduces_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let assert = armhand()
        .args(["run", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("completed") && stdout.contains("9.1913e-4"),
        "{stdout}"
    );
    for f in OUTPUTS {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(
        fs::read_dir(&out).unwrap().count(),
        OUTPUTS.len(),
        "no stray files"
    );
    let csv = fs::read_to_string(out.join("run.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,q1,q2,q1_ref,q2_ref,x,y,x_ref,y_ref,e_xy,tau1,tau2,F1,F2,F3,F_ref,p1,p2,p3"
    );
    assert_eq!(lines.clone().count(), 12_001);
    assert!(lines.clone().all(|l| l.split(',').count() == 19));
    assert!(lines.last().unwrap().starts_with("12.0,"));
    let s = summary(&out);
    assert_eq!(s["outcome"]["kind"], "completed");
    assert_eq!(s["program"]["version"], env!("CARGO_PKG_VERSION"));
    let m = &s["metrics"];
    assert_eq!(
        format!("{:.4e}", m["endpoint_error_max_m"].as_f64().unwrap()),
        "9.1913e-4"
    );
    assert_eq!(
        format!("{:.4e}", m["endpoint_error_rms_m"].as_f64().unwrap()),
        "1.9134e-4"
    );
    assert_eq!(
        format!("{:.4e}", m["endpoint_error_final_m"].as_f64().unwrap()),
        "2.3501e-7" // the converged value; RK4 at 1 ms printed 2.3506e-7
    );
    assert_eq!(
        format!("{:.4e}", m["force_error_max_n"].as_f64().unwrap()),
        "1.5200e-2"
    );
    assert_eq!(
        format!("{:.4e}", m["force_error_max_settled_n"].as_f64().unwrap()),
        "2.6497e-4"
    );
    assert_eq!(m["fingers"].as_array().unwrap().len(), 3);
    assert!(
        m["fingers"][0]["pressure_range_kpa"]["max"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert_eq!(s["scenario"]["arm"]["kp"], 400.0);
    let png = fs::read(out.join("fig5.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_no_non_finite(&out);
}

#[test]
fn same_scenario_gives_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    for o in [&a, &b] {
        armhand()
            .args(["run", "--quiet", "--out"])
            .arg(o)
            .assert()
            .success();
    }
    for f in OUTPUTS {
        let (x, y) = (fs::read(a.join(f)).unwrap(), fs::read(b.join(f)).unwrap());
        assert!(x == y, "{f} differs between two runs");
    }
}

#[test]
fn a_scenario_file_is_run_and_every_thins_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(
        dir.path(),
        "name = \"lighter\"\n[arm]\nkp = 300\ndelta = [0.2, 0.2, 0.2]\n[hand]\nbeta = 2.2\n",
    );
    let out = dir.path().join("o");
    armhand()
        .arg("run")
        .arg(&file)
        .args(["--every", "10", "--quiet", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout("");
    let csv = fs::read_to_string(out.join("run.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 1201);
    let s = summary(&out);
    assert_eq!(s["scenario"]["name"], "lighter");
    assert_eq!(s["scenario"]["arm"]["kp"], 300.0);
    assert_eq!(
        s["scenario"]["arm"]["kd"], 40.0,
        "absent fields keep their defaults"
    );
    let e = s["metrics"]["endpoint_error_max_m"].as_f64().unwrap();
    assert!(
        (e - 9.1913e-4).abs() > 1e-6,
        "a different scenario gives a different result"
    );
}

#[test]
fn scenario_command_prints_the_shipped_file() {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let shipped = fs::read_to_string(shipped).expect("scenarios/paper.toml is shipped");
    armhand()
        .arg("scenario")
        .assert()
        .success()
        .stdout(shipped.clone());
    // and running the shipped file is running the default
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), &shipped);
    let out = dir.path().join("o");
    armhand()
        .arg("run")
        .arg(&file)
        .arg("--quiet")
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    assert_eq!(
        format!(
            "{:.4e}",
            summary(&out)["metrics"]["endpoint_error_max_m"]
                .as_f64()
                .unwrap()
        ),
        "9.1913e-4"
    );
}

/// Runs a bad scenario: exit 2, the message names all of `needles`, and nothing is written.
fn rejected(toml: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), toml);
    let out = dir.path().join("out");
    let a = armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    for n in needles {
        assert!(err.contains(n), "stderr {err:?} lacks {n:?}");
    }
    assert!(!out.exists(), "nothing may be written for bad input");
}

#[test]
fn bad_scenarios_are_rejected_before_anything_runs() {
    rejected("[arm]\nlength = 0.3\n", &["unknown field", "length"]);
    rejected("[arm]\nkp = nan\n", &["arm.kp", "NaN", "finite"]);
    rejected("[arm]\nl1 = 0.0\n", &["arm.l1", "0.0", "> 0"]);
    rejected("[arm]\nl2 = -0.34\n", &["arm.l2", "-0.34", "> 0"]);
    rejected("[simulation]\nstep = 0.0\n", &["simulation.step", "> 0"]);
    rejected(
        "[simulation]\nrtol = 0.0\n",
        &["simulation.rtol", "0.0", "> 0"],
    );
    rejected(
        "[simulation]\natol = inf\n",
        &["simulation.atol", "inf", "finite"],
    );
    rejected(
        "[simulation]\nmax_step = -1.0\n",
        &["simulation.max_step", "-1.0", "> 0"],
    );
    rejected(
        "[simulation]\nhand_period = 0.0015\n",
        &[
            "simulation.hand_period",
            "0.0015",
            "whole multiple of simulation.step",
        ],
    );
    rejected(
        "[simulation]\narm_period = 0.0025\n",
        &[
            "simulation.arm_period",
            "0.0025",
            "whole multiple of simulation.step",
        ],
    );
    rejected(
        "[simulation]\nmethod = \"euler\"\n",
        &["method", "euler", "dopri5", "rk4"],
    );
    rejected(
        "[simulation]\nhorizon = 12.0004\n",
        &["simulation.horizon", "12.0004", "multiple"],
    );
    rejected(
        "[arm]\ndelta = [-0.5, 0.5, -0.5]\n",
        &["arm.delta", "Z3 (Z1 − Z3) > Z2²"],
    );
    rejected("[path]\nx_end = 0.7\n", &["path", "out of reach", "t = "]);
    rejected(
        "[path]\nscale = 0.0\nx_start = 0.3\nx_end = 0.62999999999999\n",
        &["path", "singular", "t = "],
    );
    rejected(
        "[hand]\nbeta = 1.0\n",
        &["hand.beta", "1.0", "differ from 1"],
    );
    rejected(
        "[[hand.fingers]]\nname = \"f\"\ngains = [0.05, 0.03]\ndelta = [0.0, 0.0]\n",
        &["hand.fingers[0].gains", "a_2", "< 0"],
    );
    rejected(
        "[[hand.fingers]]\nname = \"f\"\ngains = [0.05, -0.03]\ndelta = [0.0, 0.04]\n",
        &["hand.fingers[0].delta", "a_2 + Δ_2", "< 0"],
    );
    rejected("[simulation\n", &["scenario.toml"]);
}

#[test]
fn bad_arguments_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    armhand()
        .args(["run", "--every", "0", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    armhand()
        .args(["run", "/nonexistent/scenario.toml", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("cannot read scenario file"));
    assert!(!out.exists());
}

/// Twice the integral gain past which the linearised inner loop is unstable all along the
/// reference path (Routh–Hurwitz on `μ s³ + Kd s² + Kp s + Ki` per mode of `M̃`, stable
/// exactly when `Kd Kp > μ Ki`; the largest `μ` fails first): a divergence of the
/// continuous-time system, not of the integrator.
fn unstable_ki() -> f64 {
    let spec = armhand::scenario::ScenarioSpec::default();
    let sc = armhand::scenario::Scenario::resolve(spec.clone()).unwrap();
    let truth = sc.arm_truth();
    let mu = sc
        .tables()
        .r1
        .iter()
        .map(|r| truth.mass_matrix(&r.w).symmetric_eigenvalues().max())
        .fold(f64::INFINITY, f64::min);
    2.0 * spec.arm.kd * spec.arm.kp / mu
}

#[test]
fn a_diverging_scenario_ends_with_exit_3_and_a_clean_outcome() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), &format!("[arm]\nki = {}\n", unstable_ki()));
    let out = dir.path().join("out");
    let a = armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(3);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("diverged at t = "), "{err}");
    let s = summary(&out);
    assert_eq!(s["outcome"]["kind"], "diverged");
    assert_eq!(s["outcome"]["part"], "arm");
    let t = s["outcome"]["t_s"].as_f64().unwrap();
    assert!(t > 0.0 && t < 12.0, "t = {t}");
    for f in OUTPUTS {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_no_non_finite(&out);
    let rows = fs::read_to_string(out.join("run.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    assert!(rows < 12_001 && rows > 0);
}

#[test]
fn the_printed_sign_of_error_branch_rule_ends_with_the_solutions_found() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), "[hand]\nbranch = \"sign-of-error\"\n");
    let out = dir.path().join("out");
    let a = armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(3);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("solutions at t = 0 s"), "{err}");
    let s = summary(&out);
    assert_eq!(s["outcome"]["kind"], "several-loop-solutions");
    let finger = s["outcome"]["finger"].as_u64().unwrap();
    assert!((1..=3).contains(&finger));
    assert_eq!(s["outcome"]["forces_n"].as_array().unwrap().len(), 2);
    assert_no_non_finite(&out);
}

#[test]
fn a_pressure_off_the_operating_branch_is_an_outcome() {
    // A negative force reference needs a negative pressure: off the positive branch.
    let dir = tempfile::tempdir().unwrap();
    let file = scenario_file(dir.path(), "[hand.reference]\npreload = -0.05\n");
    let out = dir.path().join("out");
    let a = armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(3);
    let err = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(err.contains("left the positive branch at t = 0 s"), "{err}");
    let s = summary(&out);
    assert_eq!(s["outcome"]["kind"], "off-branch");
    assert_eq!(s["outcome"]["finger"], 1);
    assert!(s["outcome"]["pressure_kpa"].as_f64().unwrap() < 0.0);
    assert!(
        s["metrics"]["endpoint_error_max_m"].is_null(),
        "no sample was recorded"
    );
    assert_no_non_finite(&out);
}

#[test]
fn run_reports_its_accuracy_and_verify_estimates_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let a = armhand()
        .args(["run", "--verify", "--out"])
        .arg(&out)
        .assert()
        .success();
    let text = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(
        text.contains("accuracy: dopri5 rtol 1e-9 atol 1e-9,"),
        "{text}"
    );
    assert!(
        text.contains("verified at rtol 1.00e-11: same outcome"),
        "{text}"
    );
    let s = summary(&out);
    let acc = &s["accuracy"];
    assert_eq!(acc["method"], "dopri5");
    assert_eq!(acc["rtol"], 1e-9);
    assert!(acc["steps_accepted"].as_u64().unwrap() > 1000);
    assert!(acc["rhs_evaluations"].as_u64().unwrap() > 6 * acc["steps_accepted"].as_u64().unwrap());
    let v = &acc["verify"];
    assert_eq!(v["same_verdict"], true);
    assert!((v["rtol"].as_f64().unwrap() / 1e-11 - 1.0).abs() < 1e-12);
    let d = &v["metric_differences"];
    for (k, bound) in [
        ("endpoint_error_max_m", 1e-10),
        ("endpoint_error_final_m", 1e-10),
        ("torque_peak_nm", 1e-6),
        ("force_error_max_settled_n", 1e-12),
    ] {
        let x = d[k].as_f64().unwrap();
        assert!((0.0..bound).contains(&x), "{k} = {x:e}");
    }
}

const HYSTERETIC: &str = "[[hand.fingers]]\nname = \"thumb\"\ngains = [0.057468, -0.034316]\n\
delta = [0.02, 0.02]\n\n[hand.fingers.hysteresis]\nthresholds = [0.25, 0.5, 0.75, 1.0]\n\
weights = [0.004, 0.004, 0.004, 0.004]\n";

/// A hysteretic true finger runs, and `run` sets its force tracking beside the same run
/// without the hysteresis; `armhand scenario`'s commented file keeps the section.
#[test]
fn a_hysteretic_finger_runs_and_run_shows_the_effect() {
    let dir = tempfile::tempdir().unwrap();
    let f = scenario_file(dir.path(), HYSTERETIC);
    let out = dir.path().join("out");
    let a = armhand()
        .args(["run"])
        .arg(&f)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("completed"), "{stdout}");
    let line = stdout
        .lines()
        .skip_while(|l| !l.contains("hysteresis (true fingers only"))
        .find(|l| l.trim_start().starts_with("thumb"))
        .unwrap_or_else(|| panic!("no hysteresis table: {stdout}"));
    let cells: Vec<&str> = line.split_whitespace().collect();
    // thumb, plays, scale, with (value, N), without (value, N)
    assert_eq!(&cells[..3], ["thumb", "4", "1"], "{line}");
    let with: f64 = cells[3].parse().unwrap();
    let without: f64 = cells[5].parse().unwrap();
    assert!(with != without && with > 0.0 && without > 0.0, "{line}");
    // The force–pressure loop as a figure, listed in summary.json.
    for f in ["hysteresis.png", "hysteresis.svg"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let svg = fs::read_to_string(out.join("hysteresis.svg")).unwrap();
    assert!(svg.contains("thumb: with hysteresis"), "legend missing");
    let files = summary(&out)["files"].to_string();
    assert!(files.contains("hysteresis.png"), "{files}");
    // The default scenario prints no such table and draws no such figure.
    let plain = armhand()
        .args(["run", "--out"])
        .arg(dir.path().join("plain"))
        .assert()
        .success();
    let stdout = String::from_utf8(plain.get_output().stdout.clone()).unwrap();
    assert!(!stdout.contains("hysteresis"), "{stdout}");
    assert!(!dir.path().join("plain/hysteresis.png").exists());
}

#[test]
fn a_bad_hysteresis_field_is_exit_2_naming_field_value_and_bound() {
    let dir = tempfile::tempdir().unwrap();
    for (from, to, field, bound) in [
        (
            "thresholds = [0.25, 0.5,",
            "thresholds = [0.25, -0.5,",
            "hand.fingers[0].hysteresis.thresholds[1]` = -0.5",
            "≥ 0",
        ),
        (
            "weights = [0.004, 0.004,",
            "weights = [0.004, -0.5,",
            "hand.fingers[0].hysteresis.weights[1]` = -0.5",
            "monotone",
        ),
        (
            "weights = [0.004, 0.004, 0.004, 0.004]\n",
            "weights = [0.004, 0.004, 0.004, 0.004]\ninitial = [0.3, 0.0, 0.0, 0.0]\n",
            "hand.fingers[0].hysteresis.initial[0]` = 0.3",
            "band",
        ),
        (
            "weights = [0.004, 0.004, 0.004, 0.004]\n",
            "weights = [0.004, 0.004, 0.004, 0.004]\nwidth_scale = -1.0\n",
            "hand.fingers[0].hysteresis.width_scale` = -1.0",
            "≥ 0",
        ),
    ] {
        let text = HYSTERETIC.replace(from, to);
        assert_ne!(text, HYSTERETIC);
        let f = scenario_file(dir.path(), &text);
        let a = armhand()
            .arg("run")
            .arg(&f)
            .arg("--out")
            .arg(dir.path().join("o"))
            .assert()
            .code(2);
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(
            stderr.contains(field) && stderr.contains(bound),
            "{field}: {stderr}"
        );
        assert!(!dir.path().join("o").exists());
    }
    // More than 256 plays.
    let many: Vec<String> = (1..=257).map(|k| format!("{}.0", k)).collect();
    let zeros = vec!["0.0"; 257].join(", ");
    let text = format!(
        "[[hand.fingers]]\nname = \"f\"\ngains = [0.05, -0.03]\ndelta = [0.0, 0.0]\n\
         [hand.fingers.hysteresis]\nthresholds = [{}]\nweights = [{zeros}]\n",
        many.join(", ")
    );
    let f = scenario_file(dir.path(), &text);
    let a = armhand().arg("check").arg(&f).assert().code(2);
    let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("hand.fingers[0].hysteresis.thresholds")
            && stderr.contains("257")
            && stderr.contains("at most 256"),
        "{stderr}"
    );
}

/// `sweep` varies the hysteresis width scale as an uncertain parameter.
#[test]
fn sweep_varies_the_hysteresis_width_scale() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{HYSTERETIC}\n[uncertainty]\nmethod = \"grid\"\nlevels = 2\n[[uncertainty.parameters]]\n\
         name = \"hand.fingers[0].hysteresis.width_scale\"\ninterval = [0.0, 2.0]\n"
    );
    let f = scenario_file(dir.path(), &text);
    let out = dir.path().join("sw");
    armhand()
        .arg("sweep")
        .arg(&f)
        .args(["--threads", "1", "-q", "--out"])
        .arg(&out)
        .assert()
        .success();
    let csv = fs::read_to_string(out.join("samples.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("hand.fingers[0].hysteresis.width_scale"),
        "{header}"
    );
    assert_eq!(csv.lines().count(), 3, "{csv}");
}
