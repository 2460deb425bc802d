//! `armhand compare`, run as a user runs it.

use assert_cmd::Command;
use std::fs;
use std::path::Path;

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

const OUTPUTS: [&str; 4] = ["compare.csv", "compare.json", "compare.png", "compare.svg"];

const ROWS: [(&str, &str); 8] = [
    ("rrcf-arm", "arm"),
    ("pd", "arm"),
    ("pid", "arm"),
    ("computed-torque", "arm"),
    ("rrcf-hand", "hand"),
    ("rrcf-hand-no-disturbance", "hand"),
    ("pi", "hand"),
    ("pi-no-disturbance", "hand"),
];

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn compare_on_the_default_scenario_has_one_row_per_controller() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let run = armhand()
        .args(["compare", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    for (name, _) in ROWS {
        assert!(
            stdout
                .lines()
                .any(|l| l.trim_start().starts_with(&format!("{name} "))),
            "{name} missing from the table:\n{stdout}"
        );
    }
    assert!(
        stdout.contains("9.1913e-4 m") && stdout.contains("2.6497e-4 N"),
        "{stdout}"
    );

    let mut files: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, OUTPUTS, "exactly the outputs, no temporaries");
    assert!(fs::read(out.join("compare.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    assert!(fs::read_to_string(out.join("compare.svg"))
        .unwrap()
        .contains("<svg"));

    // compare.csv: the header, then one row per controller in order, each loop's figures
    // filled and the other loop's empty.
    let csv = fs::read_to_string(out.join("compare.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "controller",
            "loop",
            "outcome",
            "outcome_t_s",
            "endpoint_error_max_m",
            "endpoint_error_rms_m",
            "joint1_torque_peak_nm",
            "joint2_torque_peak_nm",
            "force_error_max_n",
            "force_error_max_settled_n",
            "force_error_rms_n",
            "pressure_peak_kpa"
        ]
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), ROWS.len());
    for (row, (name, part)) in rows.iter().zip(ROWS) {
        assert_eq!(row.len(), header.len());
        assert_eq!(
            (row[0], row[1], row[2], row[3]),
            (name, part, "completed", "12.0")
        );
        let (arm, hand) = (&row[4..8], &row[8..12]);
        let (filled, empty) = if part == "arm" {
            (arm, hand)
        } else {
            (hand, arm)
        };
        assert!(
            filled
                .iter()
                .all(|c| c.parse::<f64>().is_ok_and(|v| v > 0.0)),
            "{row:?}"
        );
        assert!(empty.iter().all(|c| c.is_empty()), "{row:?}");
    }
    let value = |name: &str, col: &str| -> f64 {
        let c = header.iter().position(|h| *h == col).unwrap();
        rows.iter().find(|r| r[0] == name).unwrap()[c]
            .parse()
            .unwrap()
    };
    assert_eq!(
        format!("{:.4e}", value("rrcf-arm", "endpoint_error_max_m")),
        "9.1913e-4"
    );
    assert_eq!(
        format!("{:.4e}", value("rrcf-hand", "force_error_max_settled_n")),
        "2.6497e-4"
    );
    // Without a model PD keeps the bias error; the RRCF observers beat the PI.
    assert!(value("pd", "endpoint_error_rms_m") > value("pid", "endpoint_error_rms_m"));
    assert!(
        value("pi", "force_error_max_settled_n")
            > 10.0 * value("rrcf-hand", "force_error_max_settled_n")
    );

    // compare.json: the same rows, with nulls for the other loop, and the PI's tuning.
    let j = read_json(&out.join("compare.json"));
    let jrows = j["rows"].as_array().unwrap();
    assert_eq!(jrows.len(), ROWS.len());
    for (r, (name, part)) in jrows.iter().zip(ROWS) {
        assert_eq!(r["controller"], name);
        assert_eq!(r["loop"], part);
        assert_eq!(r["outcome"]["kind"], "completed");
        let null = if part == "arm" {
            "force_error_max_n"
        } else {
            "endpoint_error_max_m"
        };
        assert!(r[null].is_null(), "{r}");
    }
    assert_eq!(j["files"].as_array().unwrap().len(), OUTPUTS.len());
    for f in j["pi"]["fingers"].as_array().unwrap() {
        assert_eq!(f["kp_kpa_per_n"], 0.0);
        let p = f["model_poles"].as_array().unwrap();
        assert_eq!(p[0], 0.0);
        assert!((p[1].as_f64().unwrap() - (-0.1f64).exp()).abs() < 1e-15);
    }

    // The same command writes the same bytes.
    let again = dir.path().join("again");
    armhand()
        .args(["compare", "--quiet", "--out"])
        .arg(&again)
        .assert()
        .success()
        .stdout("");
    for f in OUTPUTS {
        assert!(
            fs::read(out.join(f)).unwrap() == fs::read(again.join(f)).unwrap(),
            "{f} differs between two runs"
        );
    }
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    fs::write(&bad, "[hand]\nbeta = 1.0\n").unwrap();
    let out = dir.path().join("out");
    let assert = armhand()
        .arg("compare")
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    assert!(stderr.contains("hand.beta"), "{stderr}");
    assert!(!out.exists(), "nothing is written for bad input");

    let missing = dir.path().join("missing.toml");
    armhand()
        .arg("compare")
        .arg(&missing)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    armhand()
        .args(["compare", "--no-such-flag", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    assert!(!out.exists());
}

/// `(header, rows)` of a CSV file without quoted fields.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
    let header = split(lines.next().unwrap());
    (header, lines.map(split).collect())
}

#[test]
fn compare_over_a_sweep_runs_the_samples_of_armhand_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let (sweep_out, one, two) = (
        dir.path().join("sweep"),
        dir.path().join("one"),
        dir.path().join("two"),
    );
    armhand()
        .args(["sweep", "--samples", "8", "--seed", "3", "--quiet", "--out"])
        .arg(&sweep_out)
        .assert()
        .success();
    let run = armhand()
        .args(["compare", "--sweep", "--samples", "8", "--seed", "3"])
        .args(["--threads", "1", "--out"])
        .arg(&one)
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    armhand()
        .args(["compare", "--sweep", "--samples", "8", "--seed", "3"])
        .args(["--threads", "2", "--lanes", "4", "--quiet", "--out"])
        .arg(&two)
        .assert()
        .success()
        .stdout("");
    let outputs = [
        "compare.csv",
        "compare_samples.csv",
        "compare.json",
        "compare.png",
        "compare.svg",
    ];
    for f in outputs {
        assert!(
            fs::read(one.join(f)).unwrap() == fs::read(two.join(f)).unwrap(),
            "{f} depends on the thread count or the lane width"
        );
    }

    // The same sweep: its hash, and sample i's parameter values, are `armhand sweep`'s.
    let summary = read_json(&sweep_out.join("summary.json"));
    let hash = summary["sweep"]["hash"].as_str().unwrap();
    let j = read_json(&one.join("compare.json"));
    assert_eq!(j["sweep"]["hash"], hash);
    assert!(stdout.contains(hash), "{stdout}");
    let (sh, srows) = read_csv(&sweep_out.join("samples.csv"));
    let (ch, crows) = read_csv(&one.join("compare_samples.csv"));
    let params = sh.iter().position(|c| c == "outcome").unwrap();
    assert_eq!(sh[..params], ch[..params], "index and parameter columns");
    assert_eq!(crows.len(), 8 * ROWS.len());
    let col = |h: &[String], name: &str| h.iter().position(|c| c == name).unwrap();
    for (i, s) in srows.iter().enumerate() {
        let rows = &crows[i * ROWS.len()..(i + 1) * ROWS.len()];
        for (r, (name, part)) in rows.iter().zip(ROWS) {
            assert_eq!(r[..params], s[..params], "sample {i}: the same values");
            assert_eq!(
                (
                    r[col(&ch, "controller")].as_str(),
                    r[col(&ch, "loop")].as_str()
                ),
                (name, part)
            );
        }
        // Where the sweep's run of the paper's design completed, the RRCF rows (each loop
        // alone) have its figures, to the last digit.
        if s[col(&sh, "outcome")] == "completed" {
            let arm = &rows[0];
            let hand = &rows[4];
            assert_eq!(
                arm[col(&ch, "endpoint_error_max_m")],
                s[col(&sh, "endpoint_error_max_m")]
            );
            assert_eq!(
                hand[col(&ch, "force_error_max_settled_n")],
                s[col(&sh, "force_error_max_settled_n")]
            );
        }
        if s[col(&sh, "outcome")] == "non-physical" {
            assert!(rows
                .iter()
                .all(|r| r[col(&ch, "outcome")] == "non-physical"));
        }
    }

    // compare.csv: one row per controller whose counts add up to the samples.
    let (h, rows) = read_csv(&one.join("compare.csv"));
    assert_eq!(rows.len(), ROWS.len());
    for (r, (name, part)) in rows.iter().zip(ROWS) {
        assert_eq!((r[0].as_str(), r[1].as_str()), (name, part));
        let n = |c: &str| r[col(&h, c)].parse::<u64>().unwrap();
        assert_eq!(n("samples"), 8);
        assert_eq!(n("completed") + n("failed") + n("skipped"), 8, "{r:?}");
    }
    assert_eq!(j["rows"].as_array().unwrap().len(), ROWS.len());

    // Sweep options need --sweep.
    armhand()
        .args(["compare", "--samples", "8", "--out"])
        .arg(dir.path().join("never"))
        .assert()
        .code(2);
    assert!(!dir.path().join("never").exists());
}

fn shipped(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(name)
}

#[test]
fn compare_on_a_hysteretic_hand_has_the_compensation_rows() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let run = armhand()
        .arg("compare")
        .arg(shipped("hysteretic-hand.toml"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    let cases = [
        "memoryless",
        "uncompensated",
        "exact-inverse",
        "inverse-width-0.5",
        "inverse-width-1.5",
    ];
    for name in cases {
        assert!(
            stdout
                .lines()
                .any(|l| l.trim_start().starts_with(&format!("{name} "))),
            "{name} missing from the table:\n{stdout}"
        );
    }
    let j = read_json(&out.join("compare.json"));
    let rows = j["compensation"]["rows"].as_array().unwrap();
    let got: Vec<&str> = rows.iter().map(|r| r["case"].as_str().unwrap()).collect();
    assert_eq!(got, cases);
    for r in rows {
        assert_eq!(r["outcome"]["kind"], "completed", "{r}");
        assert!(r["force_error_rms_n"].as_f64().unwrap() > 0.0, "{r}");
        assert!(r["rejected"].is_null());
    }
    assert!(rows[0]["model_width_factor"].is_null());
    assert_eq!(rows[4]["model_width_factor"], 1.5);
    // The uncompensated row is the declared scenario's rrcf-hand row.
    let hand = j["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["controller"] == "rrcf-hand")
        .unwrap();
    assert_eq!(hand["force_error_rms_n"], rows[1]["force_error_rms_n"]);
    // Without hysteresis there is no such key.
    let out2 = dir.path().join("paper");
    armhand()
        .arg("compare")
        .arg(shipped("beta3.toml"))
        .arg("--out")
        .arg(&out2)
        .assert()
        .success();
    assert!(read_json(&out2.join("compare.json"))
        .get("compensation")
        .is_none());
}

#[test]
fn a_bad_compensation_field_exits_2_naming_field_value_and_bound() {
    let dir = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(shipped("hysteretic-hand.toml")).unwrap();
    for (section, field, value, bound) in [
        (
            "width_scale = -1.0",
            "hand.fingers[0].compensation.width_scale",
            "-1.0",
            "≥ 0",
        ),
        (
            "thresholds = [0.5]\nweights = [-0.1]",
            "hand.fingers[0].compensation.weights[0]",
            "-0.1",
            "must be > 0 on the operating (positive) branch",
        ),
        ("enabled = \"yes\"", "enabled", "", ""),
    ] {
        // The section under the first finger, before the second.
        let body = text.replacen(
            "\n[[hand.fingers]]\nname = \"index\"",
            &format!(
                "\n[hand.fingers.compensation]\n{section}\n\n[[hand.fingers]]\nname = \"index\""
            ),
            1,
        );
        let f = dir.path().join("bad.toml");
        fs::write(&f, body).unwrap();
        let o = armhand()
            .arg("compare")
            .arg(&f)
            .arg("--out")
            .arg(dir.path().join("o"))
            .output()
            .unwrap();
        let e = String::from_utf8(o.stderr).unwrap();
        assert_eq!(o.status.code(), Some(2), "{section}: {e}");
        assert!(
            e.contains(field) && e.contains(value) && e.contains(bound),
            "{section}: {e}"
        );
        assert!(!e.contains("panicked"), "{e}");
    }
}
