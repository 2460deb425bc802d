//! `armhand synth` and `armhand identify`, run as a user runs them.

use armhand::scenario::ScenarioSpec;
use assert_cmd::Command;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

const OUTPUTS: [&str; 3] = ["identify.json", "identify.png", "identify.svg"];

/// Runs `armhand synth` with `extra` arguments into `dir/name` and returns the path.
fn synth(dir: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    armhand()
        .arg("synth")
        .args(extra)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .assert()
        .success();
    out
}

/// Runs `armhand identify data --out out` with `extra` and returns stdout.
fn identify(data: &Path, out: &Path, extra: &[&str]) -> String {
    let a = armhand()
        .arg("identify")
        .arg(data)
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
        .success();
    String::from_utf8(a.get_output().stdout.clone()).unwrap()
}

fn json(out: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(out.join("identify.json")).unwrap()).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// The true gains `[a_1, a_2]` of the default scenario's fingers.
fn truth() -> Vec<[f64; 2]> {
    ScenarioSpec::default()
        .hand
        .fingers
        .iter()
        .map(|f| {
            let t = f.truth();
            [t.positive, t.negative]
        })
        .collect()
}

#[test]
fn synth_then_identify_writes_every_output_deterministically() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data.csv", &[]);
    let text = fs::read_to_string(&data).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("finger,sweep,direction,pressure_kPa,force_N")
    );
    assert_eq!(lines.clone().count(), 3 * 50 * 57);
    assert!(lines.next().unwrap().starts_with("1,1,rising,-16.0,"));
    // The same seed gives the same bytes; another seed other bytes.
    let again = synth(dir.path(), "again.csv", &[]);
    assert_eq!(fs::read(&again).unwrap(), text.as_bytes());
    let other = synth(dir.path(), "other.csv", &["--seed", "2"]);
    assert_ne!(fs::read(&other).unwrap(), text.as_bytes());

    let out = dir.path().join("out");
    let stdout = identify(&data, &out, &[]);
    for s in [
        "8550 readings",
        "3 fingers",
        "95 % interval",
        "Δ max",
        "residuals within the noise for every finger and branch",
        "hysteresis: not measured",
        "wrote ",
    ] {
        assert!(stdout.contains(s), "stdout lacks {s:?}:\n{stdout}");
    }
    let mut names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(names, OUTPUTS, "exactly the three outputs, no stray files");
    let j = json(&out);
    assert_eq!(j["readings"], 8550);
    assert_eq!(j["direction_source"], "column");
    assert_eq!(j["all_within_noise"], true);
    assert!(j["definitions"]["delta_max"]
        .as_str()
        .unwrap()
        .contains("largest deviation of a per-sweep fit from the pooled fit"));
    let fingers = j["fingers"].as_array().unwrap();
    assert_eq!(fingers.len(), 3);
    for (fj, t) in fingers.iter().zip(truth()) {
        for (b, branch) in ["positive", "negative"].into_iter().enumerate() {
            let bj = &fj[branch];
            let iv = bj["interval_n_per_kpa"].as_array().unwrap();
            let (lo, hi, gain) = (f(&iv[0]), f(&iv[1]), f(&bj["gain_n_per_kpa"]));
            assert!(lo < gain && gain < hi);
            // Seed 1 is one draw: each interval holds the truth with probability 0.95 (the
            // rate is tested over 200 seeds in the library's tests); here, a loose check.
            let se = f(&bj["std_error_n_per_kpa"]);
            assert!(
                (gain - t[b]).abs() < 5.0 * se,
                "{branch}: {gain} against {}",
                t[b]
            );
            assert_eq!(bj["per_sweep"]["sweeps"], 50);
            let d = &bj["delta"];
            assert!(f(&d["quantile_n_per_kpa"]) <= f(&d["max_n_per_kpa"]));
            assert!(f(&d["max_n_per_kpa"]) > 0.0);
            assert_eq!(bj["noise_test"]["within_noise"], true);
            assert!(bj["hysteresis"].is_null());
        }
        assert_eq!(fj["zero_pressure"]["readings"], 50);
        assert_eq!(fj["positive"]["readings"], 2000);
        assert_eq!(fj["negative"]["readings"], 800);
    }
    // The same data give the same bytes.
    let out2 = dir.path().join("out2");
    identify(&data, &out2, &["--quiet"]);
    for name in OUTPUTS {
        assert_eq!(
            fs::read(out.join(name)).unwrap(),
            fs::read(out2.join(name)).unwrap(),
            "{name} differs between two identical runs"
        );
    }
    let png = fs::read(out.join("identify.png")).unwrap();
    assert!(png.starts_with(&[0x89, b'P', b'N', b'G']));
    let svg = fs::read_to_string(out.join("identify.svg")).unwrap();
    assert!(svg.contains("force against pressure") && svg.contains("residual (N)"));
}

#[test]
fn zero_noise_data_recover_the_gains_to_round_off() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "exact.csv", &["--noise", "0"]);
    let out = dir.path().join("out");
    let new = dir.path().join("exact.toml");
    identify(&data, &out, &["--write", new.to_str().unwrap(), "--quiet"]);
    let j = json(&out);
    for (fj, t) in j["fingers"].as_array().unwrap().iter().zip(truth()) {
        for (b, branch) in ["positive", "negative"].into_iter().enumerate() {
            let gain = f(&fj[branch]["gain_n_per_kpa"]);
            let rel = (gain - t[b]).abs() / t[b].abs();
            assert!(rel <= 1e-12, "{branch}: relative error {rel:e}");
        }
    }
    // Δ is round-off: the written scenario declares no interval for the gains.
    let spec: ScenarioSpec = toml::from_str(&fs::read_to_string(&new).unwrap()).unwrap();
    assert!(spec
        .uncertainty
        .parameters
        .iter()
        .all(|p| !p.name.starts_with("hand.fingers")));
    for (fs_, t) in spec.hand.fingers.iter().zip(truth()) {
        assert!((fs_.gains[0] - t[0]).abs() <= 1e-12 * t[0].abs());
    }
}

#[test]
fn the_written_scenario_runs_and_passes_check() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data.csv", &["--drift", "0.01"]);
    // A base with an extra uncertain parameter, which must be kept.
    let base = dir.path().join("base.toml");
    fs::write(
        &base,
        "name = \"lab\"\n[uncertainty]\nparameters = [\n  { name = \"arm.delta[0]\", interval = [-0.1, 0.1] },\n  \
         { name = \"hand.fingers[1].delta[0]\", interval = [-0.01, 0.01] },\n  \
         { name = \"hand.beta\", interval = [2.2, 2.8] },\n]\n",
    )
    .unwrap();
    let new = dir.path().join("new.toml");
    let out = dir.path().join("out");
    let stdout = identify(
        &data,
        &out,
        &[
            "--scenario",
            base.to_str().unwrap(),
            "--write",
            new.to_str().unwrap(),
        ],
    );
    assert!(stdout.contains("new.toml"), "{stdout}");
    assert!(stdout.contains("GAIN DRIFT"), "{stdout}");
    let text = fs::read_to_string(&new).unwrap();
    assert!(text.starts_with("# Written by `armhand identify"));
    let spec: ScenarioSpec = toml::from_str(&text).unwrap();
    assert_eq!(spec.name, "lab");
    let j = json(&out);
    let names: Vec<&str> = spec
        .uncertainty
        .parameters
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    // Kept in place: arm.delta[0] first, the replaced finger entry second, hand.beta third;
    // the five other finger entries appended.
    assert_eq!(
        &names[..3],
        ["arm.delta[0]", "hand.fingers[1].delta[0]", "hand.beta"]
    );
    assert_eq!(names.len(), 3 + 5);
    for (i, (fspec, fj)) in spec
        .hand
        .fingers
        .iter()
        .zip(j["fingers"].as_array().unwrap())
        .enumerate()
    {
        assert_eq!(fj["name"], fspec.name.as_str());
        for (b, branch) in ["positive", "negative"].into_iter().enumerate() {
            // serde_json's default float parser may miss the last bit of the exact text.
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * a.abs();
            assert!(close(fspec.gains[b], f(&fj[branch]["gain_n_per_kpa"])));
            let delta = f(&fj[branch]["delta"]["max_n_per_kpa"]);
            assert!(close(fspec.delta[b], delta), "true = a + Δ by default");
            let name = format!("hand.fingers[{i}].delta[{b}]");
            let p = spec
                .uncertainty
                .parameters
                .iter()
                .find(|p| p.name == name)
                .unwrap();
            let [lo, hi] = p.interval.unwrap();
            assert!(lo == -hi && close(hi, delta), "{name}: [{lo}, {hi}]");
        }
    }
    assert_eq!(j["scenario"]["true_delta"], "bound");

    // It runs ...
    let run_out = dir.path().join("run");
    armhand()
        .arg("run")
        .arg(&new)
        .arg("--out")
        .arg(&run_out)
        .arg("--quiet")
        .assert()
        .code(0);
    assert!(run_out.join("summary.json").is_file());
    // ... and `check` accepts it: 0 (every condition holds) or 4 (a condition fails — the
    // reference arm's ±50 % box does), never 2 (bad input).
    let check = armhand()
        .arg("check")
        .arg(&new)
        .arg("--json")
        .output()
        .unwrap();
    let code = check.status.code().unwrap();
    assert!(
        code == 0 || code == 4,
        "check exited {code}: {}",
        String::from_utf8_lossy(&check.stderr)
    );
    // Every counted condition of the hand's loops holds with the identified gains.
    if let Ok(v) = serde_json::from_slice::<Value>(&check.stdout) {
        if let Some(loops) = v["loops"].as_array() {
            let hand: Vec<&Value> = loops.iter().filter(|l| l["name"] != "arm").collect();
            assert!(!hand.is_empty());
            for l in hand {
                for c in l["conditions"].as_array().unwrap() {
                    if c["counts"] == true {
                        assert_eq!(c["holds"], true, "{} {}", l["name"], c["id"]);
                    }
                }
            }
        }
    }
}

/// Writes `text` as `bad.csv`, runs identify with `extra` and a --write target, and checks
/// exit 2, that stderr holds every `needle`, and that nothing was written.
fn rejected(text: &str, extra: &[&str], needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("bad.csv");
    fs::write(&data, text).unwrap();
    let out = dir.path().join("out");
    let new = dir.path().join("new.toml");
    let a = armhand()
        .arg("identify")
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .arg("--write")
        .arg(&new)
        .args(extra)
        .assert()
        .code(2);
    let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks {n:?}:\n{stderr}");
    }
    assert!(!out.exists(), "the output folder was created");
    assert!(!new.exists(), "the scenario was written");
}

const HEADER: &str = "finger,sweep,pressure_kPa,force_N\n";

/// A small valid data set: one finger, two sweeps, pressures −3..3.
fn small() -> String {
    let mut s = HEADER.to_string();
    for sweep in 1..=2 {
        for p in -3i32..=3 {
            let a = if p >= 0 { 0.07 } else { -0.02 };
            let noise = 1e-4 * f64::from((p * 7 + sweep * 3) % 5 - 2);
            s.push_str(&format!("1,{sweep},{p},{}\n", a * f64::from(p) + noise));
        }
    }
    s
}

#[test]
fn a_small_valid_data_set_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("small.csv");
    fs::write(&data, small()).unwrap();
    let out = dir.path().join("out");
    let stdout = identify(&data, &out, &[]);
    assert!(stdout.contains("direction inferred"), "{stdout}");
    let j = json(&out);
    assert!((f(&j["fingers"][0]["positive"]["gain_n_per_kpa"]) - 0.07).abs() < 1e-3);
}

#[test]
fn each_bad_input_is_named_by_line_and_column_and_nothing_is_written() {
    let good = small();
    let replace_line = |k: usize, with: &str| -> String {
        let mut l: Vec<&str> = good.lines().collect();
        l[k - 1] = with;
        l.join("\n") + "\n"
    };
    rejected(
        &replace_line(3, "1,1,abc,0.1"),
        &[],
        &[
            "bad.csv: line 3, column 3 (`pressure_kPa`)",
            "`abc` is not a number",
        ],
    );
    rejected(
        &replace_line(4, "1,1,-1,inf"),
        &[],
        &["line 4, column 4 (`force_N`)", "`inf` is not finite"],
    );
    rejected(
        &replace_line(5, "1,1,0,NaN"),
        &[],
        &["line 5, column 4 (`force_N`)", "`NaN` is not finite"],
    );
    rejected(
        &replace_line(2, "1.5,1,-3,0.06"),
        &[],
        &["line 2, column 1 (`finger`)", "`1.5` is not a finger label"],
    );
    rejected(
        &replace_line(6, "1,x,1,0.07"),
        &[],
        &["line 6, column 2 (`sweep`)", "`x` is not a sweep label"],
    );
    rejected(
        &replace_line(6, "1,1,,0.07"),
        &[],
        &["line 6, column 3 (`pressure_kPa`)", "the value is missing"],
    );
    rejected(
        &replace_line(7, "1,1,2"),
        &[],
        &["line 7: 3 fields where the header has 4"],
    );
    // Fewer points on a branch than the fit needs: no negative pressure at all, then two.
    let positive_only: String = std::iter::once(HEADER.to_string())
        .chain((1..=5).map(|p| format!("1,1,{p},{}\n", 0.07 * f64::from(p))))
        .collect();
    rejected(
        &positive_only,
        &[],
        &[
            "column `pressure_kPa`",
            "finger 1 has 0 readings on the negative branch (pressure < 0 kPa)",
            "at least 3",
        ],
    );
    let two_negative = format!("{positive_only}1,1,-1,0.02\n1,1,-2,0.04\n");
    rejected(
        &two_negative,
        &[],
        &["2 readings on the negative branch", "(lines 7, 8)"],
    );
    // Not a line through the origin: a 0.05 N offset on the positive branch.
    let mut offset = HEADER.to_string();
    for sweep in 1..=3 {
        for p in -5i32..=10 {
            let y = if p > 0 {
                0.07 * f64::from(p) + 0.05
            } else {
                -0.02 * f64::from(p)
            };
            let wiggle = 1e-4 * f64::from((p * 3 + sweep) % 3 - 1);
            offset.push_str(&format!("1,{sweep},{p},{}\n", y + wiggle));
        }
    }
    rejected(
        &offset,
        &[],
        &[
            "column `force_N`: finger 1, positive branch (30 readings, lines",
            "a line through the origin cannot fit these data",
            "intercept c = 5.0",
            "residual RMS",
            "--origin-alpha 0",
        ],
    );
    rejected("", &[], &["bad.csv: the file is empty"]);
    rejected(HEADER, &[], &["no readings", "header (line 1)"]);
    rejected(
        &good.replacen("pressure_kPa", "pressure", 1),
        &[],
        &["line 1: no column `pressure_kPa`", "--pressure-col"],
    );
    rejected(
        &good.replacen("force_N", "force_N,force_N", 1),
        &[],
        &["the column `force_N` appears twice (columns 4 and 5)"],
    );
    rejected(
        &good
            .replacen(HEADER, "finger,sweep,pressure_kPa,force_N,direction\n", 1)
            .lines()
            .enumerate()
            .map(|(k, l)| {
                if k == 0 {
                    l.to_string()
                } else {
                    format!("{l},{}", if k == 3 { "up" } else { "rising" })
                }
            })
            .collect::<Vec<_>>()
            .join("\n"),
        &[],
        &["line 4, column 5 (`direction`)", "`up` is not a direction"],
    );
    rejected(&good, &["--direction-col", "dir"], &["no column `dir`"]);
    rejected(
        &good,
        &["--origin-alpha", "2"],
        &["--origin-alpha", "[0, 1)"],
    );
}

#[test]
fn a_missing_data_file_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    armhand()
        .arg("identify")
        .arg(dir.path().join("nope.csv"))
        .arg("--out")
        .arg(dir.path().join("out"))
        .assert()
        .code(2)
        .stderr(predicates::str::contains("cannot read data file"));
    assert!(!dir.path().join("out").exists());
}

#[test]
fn columns_are_mapped_by_flags_and_extra_columns_ignored() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = "note,hand,run,p,F,temperature\n".to_string();
    for (k, l) in small().lines().skip(1).enumerate() {
        let c: Vec<&str> = l.split(',').collect();
        text.push_str(&format!("r{k},{},{},{},{},21.5\n", c[0], c[1], c[2], c[3]));
    }
    let data = dir.path().join("lab.csv");
    fs::write(&data, text).unwrap();
    let out = dir.path().join("out");
    identify(
        &data,
        &out,
        &[
            "--finger-col",
            "hand",
            "--sweep-col",
            "run",
            "--pressure-col",
            "p",
            "--force-col",
            "F",
            "--quiet",
        ],
    );
    let j = json(&out);
    assert_eq!(j["columns"]["pressure"], "p");
    assert_eq!(j["fingers"][0]["readings"], 14);
}

#[test]
fn hysteresis_is_fitted_and_said_plainly_and_directions_can_be_inferred() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(
        dir.path(),
        "loop.csv",
        &["--hysteresis", "0.02", "--sweeps", "20"],
    );
    let out = dir.path().join("out");
    let stdout = identify(&data, &out, &[]);
    assert!(
        stdout.contains("NOT WITHIN THE NOISE: finger 1, positive branch"),
        "{stdout}"
    );
    assert!(stdout.contains("The linear model does not explain these data"));
    assert!(stdout.contains("With the hysteresis loop"));
    let j = json(&out);
    assert_eq!(j["all_within_noise"], false);
    let h = &j["fingers"][0]["positive"]["hysteresis"];
    let iv = h["interval_n"].as_array().unwrap();
    assert!(f(&iv[0]) < 0.02 && 0.02 < f(&iv[1]), "{h}");
    assert_eq!(h["significant"], true);
    assert_eq!(h["rising_readings"], 20 * 40);

    // Without the direction column, the order of each sweep tells the directions.
    let stripped: String = fs::read_to_string(&data)
        .unwrap()
        .lines()
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            format!("{},{},{},{}\n", c[0], c[1], c[3], c[4])
        })
        .collect();
    let data2 = dir.path().join("loop-no-direction.csv");
    fs::write(&data2, stripped).unwrap();
    let out2 = dir.path().join("out2");
    identify(&data2, &out2, &["--quiet"]);
    let j2 = json(&out2);
    assert_eq!(
        j2["direction_source"],
        "inferred from the order within each sweep"
    );
    assert_eq!(j2["fingers"], j["fingers"]);
}

#[test]
fn scenario_mismatches_are_bad_input_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let data = synth(dir.path(), "data.csv", &["--sweeps", "5"]);
    let two = dir.path().join("two.toml");
    fs::write(
        &two,
        "[[hand.fingers]]\nname = \"a\"\ngains = [0.05, -0.03]\ndelta = [0.0, 0.0]\n\
         [[hand.fingers]]\nname = \"b\"\ngains = [0.05, -0.03]\ndelta = [0.0, 0.0]\n\
         [uncertainty]\nparameters = []\n",
    )
    .unwrap();
    let new = dir.path().join("new.toml");
    let out = dir.path().join("out");
    let run = |extra: &[&str], needle: &str| {
        let a = armhand()
            .arg("identify")
            .arg(&data)
            .arg("--out")
            .arg(&out)
            .arg("--write")
            .arg(&new)
            .args(extra)
            .assert()
            .code(2);
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(
            stderr.contains(needle),
            "stderr lacks {needle:?}:\n{stderr}"
        );
        assert!(!out.exists() && !new.exists());
    };
    run(
        &["--scenario", two.to_str().unwrap()],
        "the data have 3 fingers and the scenario has 2",
    );
    // Keeping the default's true deviation +0.02 flips the sign of finger 1's identified
    // negative gain (−0.0143 N/kPa).
    run(&["--true-delta", "keep"], "hand.fingers[0].delta");
    // --scenario needs --write.
    armhand()
        .arg("identify")
        .arg(&data)
        .arg("--scenario")
        .arg(&two)
        .assert()
        .code(2);
}

#[test]
fn synth_arguments_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    for (args, needle) in [
        (
            vec!["--noise", "-1"],
            "--noise -1: must be finite and ≥ 0 N",
        ),
        (vec!["--drift", "nan"], "--drift"),
        (vec!["--hysteresis", "inf"], "--hysteresis"),
        (vec!["--sweeps", "0"], "sweeps"),
    ] {
        let a = armhand()
            .arg("synth")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2);
        let stderr = String::from_utf8(a.get_output().stderr.clone()).unwrap();
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
        assert!(!out.exists());
    }
    // A scenario file's true gains are used.
    let sc = dir.path().join("one.toml");
    fs::write(
        &sc,
        "[[hand.fingers]]\nname = \"only\"\ngains = [0.05, -0.03]\ndelta = [0.01, 0.0]\n\
         [uncertainty]\nparameters = []\n",
    )
    .unwrap();
    let data = dir.path().join("one.csv");
    let a = armhand()
        .arg("synth")
        .arg(&sc)
        .args(["--noise", "0", "--sweeps", "1", "--out"])
        .arg(&data)
        .assert()
        .success();
    let stdout = String::from_utf8(a.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("57 readings") && stdout.contains("6.000000e-2"),
        "{stdout}"
    );
    let text = fs::read_to_string(&data).unwrap();
    assert_eq!(text.lines().count(), 58);
    assert!(
        text.contains("\n1,1,rising,40.0,2.4000000000000004\n")
            || text.contains("\n1,1,rising,40.0,2.4\n"),
        "{text}"
    );
    // One sweep: the table says plainly that Δ means nothing.
    let out = dir.path().join("one-out");
    let stdout = identify(&data, &out, &[]);
    assert!(
        stdout.contains("ONE SWEEP ONLY: finger 1 positive, finger 1 negative"),
        "{stdout}"
    );
    assert!(
        stdout.contains("could not be tested against the noise"),
        "{stdout}"
    );
}
