//! `armhand synth --pi` → `armhand identify` → `--write`: the Prandtl–Ishlinskii fit of a
//! hysteretic finger, run as a user runs it, and its settings' bounds.

mod common;

use armhand::scenario::ScenarioSpec;
use assert_cmd::Command;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

/// One hysteretic finger: four plays on the grid `identify --pi-thresholds 4` chooses for
/// −16 … 40 kPa (r_i = 3.5 i kPa).
const THUMB: &str = "name = \"thumb-pi\"\n\
[[hand.fingers]]\nname = \"thumb\"\ngains = [0.057468, -0.034316]\ndelta = [0.02, 0.02]\n\
[hand.fingers.hysteresis]\nthresholds = [3.5, 7.0, 10.5, 14.0]\n\
weights = [0.004, 0.002, 0.002, 0.001]\n";

fn scenario(dir: &Path) -> PathBuf {
    let p = dir.join("thumb.toml");
    fs::write(&p, THUMB).unwrap();
    p
}

fn synth_pi(dir: &Path, sc: &Path) -> PathBuf {
    let data = dir.join("data.csv");
    let a = armhand()
        .arg("synth")
        .arg(sc)
        .args(["--pi", "--sweeps", "20", "--seed", "3", "--out"])
        .arg(&data)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("4 plays") && stdout.contains("falling pass"),
        "{stdout}"
    );
    data
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

#[test]
fn synth_pi_identify_write_and_the_written_scenario_runs() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path());
    let data = synth_pi(dir.path(), &sc);
    let out = dir.path().join("out");
    let written = dir.path().join("fitted.toml");
    let a = armhand()
        .arg("identify")
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .args(["--pi-thresholds", "4", "--bootstrap", "300", "--scenario"])
        .arg(&sc)
        .arg("--write")
        .arg(&written)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("Prandtl–Ishlinskii, thumb"), "{stdout}");
    assert!(stdout.contains("chosen: pi"), "{stdout}");
    assert!(stdout.contains("w (r = 3.5000)"), "{stdout}");

    // identify.json: the fit, its intervals (containing the truth) and the test.
    let j: Value =
        serde_json::from_str(&fs::read_to_string(out.join("identify.json")).unwrap()).unwrap();
    assert_eq!(j["pi_thresholds"], 4);
    assert_eq!(j["bootstrap"], 300);
    let pi = &j["fingers"][0]["pi"];
    assert_eq!(pi["lack_of_fit"]["chosen"], "pi");
    assert_eq!(pi["bootstrap"]["replicates"], 300);
    let truth = [0.004, 0.002, 0.002, 0.001];
    for (i, (r, w)) in [3.5, 7.0, 10.5, 14.0].iter().zip(truth).enumerate() {
        assert_eq!(f(&pi["thresholds_kpa"][i]), *r);
        let iv = &pi["weight_intervals_n_per_kpa"][i];
        assert!(
            f(&iv[0]) <= w && w <= f(&iv[1]),
            "weight {i}: {w} outside {iv}"
        );
    }
    let width = 2.0 * (3.5 * 0.004 + 7.0 * 0.002 + 10.5 * 0.002 + 14.0 * 0.001);
    let iv = &pi["width_interval_n"];
    assert!(
        f(&iv[0]) <= width && width <= f(&iv[1]),
        "{width} outside {iv}"
    );
    let models = pi["lack_of_fit"]["models"].as_array().unwrap();
    assert_eq!(models.len(), 3);
    assert!(pi["lack_of_fit"]["pi_vs_width"]["rejected"]
        .as_bool()
        .unwrap());
    assert_eq!(j["scenario"]["hysteresis_written"][0], true);

    // The written scenario has the fitted section and the PI gains, parses, and runs.
    let text = fs::read_to_string(&written).unwrap();
    let spec: ScenarioSpec = toml::from_str(&text).unwrap();
    let h = spec.hand.fingers[0]
        .hysteresis
        .as_ref()
        .expect("a hysteresis section");
    assert_eq!(h.thresholds, [3.5, 7.0, 10.5, 14.0]);
    assert_eq!(h.width_scale, 1.0);
    assert_eq!(h.initial.as_deref(), Some(&[0.0; 4][..]));
    for (k, w) in h.weights.iter().enumerate() {
        assert_eq!(*w, f(&pi["weights_n_per_kpa"][k]));
    }
    assert_eq!(spec.hand.fingers[0].gains[0], f(&pi["gains_n_per_kpa"][0]));
    let run = dir.path().join("run");
    let a = armhand()
        .arg("run")
        .arg(&written)
        .arg("--out")
        .arg(&run)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("hysteresis"), "{stdout}");
    assert!(run.join("hysteresis.svg").exists());
}

#[test]
fn memoryless_data_choose_no_hysteresis_and_write_no_section() {
    let dir = tempfile::tempdir().unwrap();
    let sc = dir.path().join("plain.toml");
    fs::write(
        &sc,
        "[[hand.fingers]]\nname = \"only\"\ngains = [0.05, -0.03]\ndelta = [0.01, 0.0]\n",
    )
    .unwrap();
    let data = dir.path().join("flat.csv");
    armhand()
        .arg("synth")
        .arg(&sc)
        .args(["--hysteresis", "0", "--sweeps", "20", "--quiet", "--out"])
        .arg(&data)
        .assert()
        .success();
    let out = dir.path().join("out");
    let written = dir.path().join("w.toml");
    let a = armhand()
        .arg("identify")
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .args(["--bootstrap", "50", "--scenario"])
        .arg(&sc)
        .arg("--write")
        .arg(&written)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("chosen: none"), "{stdout}");
    let spec: ScenarioSpec = toml::from_str(&fs::read_to_string(&written).unwrap()).unwrap();
    assert!(spec.hand.fingers[0].hysteresis.is_none());
}

#[test]
fn bad_pi_settings_exit_2_naming_the_flag_the_value_and_the_bound() {
    let dir = tempfile::tempdir().unwrap();
    let sc = scenario(dir.path());
    let data = synth_pi(dir.path(), &sc);
    let out = dir.path().join("out");
    for (args, needles) in [
        (
            vec!["--pi-thresholds", "0"],
            vec!["--pi-thresholds", "0", "1 ..= 256"],
        ),
        (
            vec!["--pi-thresholds", "257"],
            vec!["--pi-thresholds", "257", "1 ..= 256"],
        ),
        (
            vec!["--bootstrap", "0"],
            vec!["--bootstrap", "0", "1 ..= 100000"],
        ),
        (
            vec!["--bootstrap", "1000000000"],
            vec!["--bootstrap", "1000000000", "1 ..= 100000"],
        ),
        (
            vec!["--pi-span", "nan"],
            vec!["--pi-span", "NaN", "not finite"],
        ),
        (vec!["--pi-span", "0"], vec!["--pi-span", "0", "(0, 1]"]),
        (vec!["--pi-span", "1.5"], vec!["--pi-span", "1.5", "(0, 1]"]),
        (
            vec!["--bootstrap-seed", "-1"],
            vec!["--bootstrap-seed", "-1"],
        ),
    ] {
        let a = armhand()
            .arg("identify")
            .arg(&data)
            .arg("--out")
            .arg(&out)
            .args(&args)
            .assert()
            .code(2);
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        for n in needles {
            assert!(stderr.contains(n), "{args:?}: {n:?} not in {stderr}");
        }
        assert!(!out.exists(), "{args:?}");
    }
    // `synth --pi` on a scenario without a section says so.
    let plain = dir.path().join("plain.toml");
    fs::write(
        &plain,
        "[[hand.fingers]]\nname = \"only\"\ngains = [0.05, -0.03]\ndelta = [0.01, 0.0]\n",
    )
    .unwrap();
    let a = armhand()
        .arg("synth")
        .arg(&plain)
        .args(["--pi", "--out"])
        .arg(dir.path().join("x.csv"))
        .assert()
        .code(2);
    let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    common::assert_no_seam(&stderr);
    assert!(stderr.contains("[hand.fingers.hysteresis]"), "{stderr}");
}
