//! `armhand report` and `armhand run --report`: the page's HTML as written (size, nothing
//! loaded from outside, the data embedded exactly). The page's behaviour in a browser is
//! tested by `.ci/report.sh` (tools/report-test/).

use assert_cmd::Command;
use base64::Engine as _;
use serde_json::Value;
use std::fs;
use std::path::Path;

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

fn html(dir: &Path) -> String {
    fs::read_to_string(dir.join("report.html")).unwrap()
}

/// The JSON of `<script id="data">`.
fn page_data(html: &str) -> Value {
    let start = html
        .find(r#"<script id="data" type="application/json">"#)
        .expect("the data element");
    let body = &html[start..];
    let open = body.find('>').unwrap() + 1;
    let close = body.find("</script>").unwrap();
    serde_json::from_str(&body[open..close]).expect("the data is JSON")
}

fn column(data: &Value, name: &str) -> Vec<f64> {
    let c = data["columns"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(c["data"].as_str().unwrap())
        .unwrap();
    bytes
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

fn csv_columns(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = fs::read_to_string(dir.join("run.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); header.len()];
    for line in lines {
        for (c, v) in cols.iter_mut().zip(line.split(',')) {
            c.push(v.parse::<f64>().unwrap());
        }
    }
    (header, cols)
}

fn run_with_report(out: &Path, extra: &[&str]) {
    armhand()
        .arg("run")
        .args(extra)
        .arg("--out")
        .arg(out)
        .arg("--report")
        .arg("--quiet")
        .assert()
        .success();
}

#[test]
fn the_default_runs_page_is_one_file_under_2_mb_with_nothing_from_outside() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run_with_report(&out, &[]);
    let page = html(&out);
    assert!(page.len() < 2 * 1024 * 1024, "{} bytes", page.len());
    assert!(
        page.len() > 500 * 1024,
        "the data is in it: {} bytes",
        page.len()
    );
    // Nothing is loaded: no element or rule that names a resource, and the only address in
    // the file is the vendored library's banner comment.
    for needle in [
        "<link",
        " src=",
        " href=",
        "@import",
        "url(",
        "fetch(",
        "XMLHttpRequest",
        "WebSocket",
        "EventSource",
    ] {
        assert!(!page.contains(needle), "report.html contains `{needle}`");
    }
    let addresses: Vec<&str> = page
        .match_indices("http")
        .map(|(i, _)| &page[i..(i + 40).min(page.len())])
        .filter(|s| s.starts_with("http://") || s.starts_with("https://"))
        .collect();
    assert_eq!(addresses.len(), 1, "{addresses:?}");
    assert!(addresses[0].starts_with("https://github.com/leeoniya/uPlot"));
    // A content security policy that forbids any request.
    assert!(page.contains("default-src 'none'"));
    // The plotting library's licence is in the page with the library.
    assert!(page.contains("Copyright (c) 2022 Leon Sorokin"));
    let summary: Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["files"]
        .as_array()
        .unwrap()
        .iter()
        .any(|f| f == "report.html"));
}

#[test]
fn the_page_holds_every_signal_exactly_at_every_stride_th_sample_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run_with_report(&out, &[]);
    let data = page_data(&html(&out));
    let (header, cols) = csv_columns(&out);
    let n = cols[0].len();
    assert_eq!(n, 12_001);
    assert_eq!(data["rows_in_file"], 12_001);
    assert_eq!(data["stride"], 2);
    assert_eq!(data["rows"], 6001);
    let keep: Vec<usize> = (0..n).filter(|k| k % 2 == 0 || k + 1 == n).collect();
    for (j, name) in header.iter().enumerate() {
        let page = column(&data, name);
        let want: Vec<f64> = keep.iter().map(|&k| cols[j][k]).collect();
        assert_eq!(page, want, "column {name}");
    }
    assert_eq!(
        data["columns"].as_array().unwrap().len(),
        header.len(),
        "every run.csv column is on the page"
    );
    assert_eq!(data["outcome"]["completed"], true);
    assert_eq!(data["links"], serde_json::json!([0.29, 0.34]));
    // The page's script states the decimation from these numbers.
    assert!(html(&out).contains("'Shown: every '"));
}

#[test]
fn report_on_a_run_folder_writes_the_same_page_as_run_report() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run_with_report(&out, &[]);
    let first = fs::read(out.join("report.html")).unwrap();
    fs::remove_file(out.join("report.html")).unwrap();
    armhand()
        .arg("report")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("report.html"));
    assert_eq!(fs::read(out.join("report.html")).unwrap(), first);
    let names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert!(
        !names.iter().any(|n| n.ends_with(".tmp")),
        "no temporary left: {names:?}"
    );
}

/// A run with hysteretic fingers shows their force–pressure loop: the page carries the very
/// hysteresis.svg the run wrote (as an image), from `run --report` and from `report` alike;
/// a run without hysteresis has none.
#[test]
fn a_hysteretic_run_shows_its_loop_and_a_memoryless_one_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let scenario = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/hysteretic-hand.toml"
    );
    run_with_report(&out, &[scenario]);
    let page = html(&out);
    let data = page_data(&page);
    let svg = fs::read(out.join("hysteresis.svg")).unwrap();
    let shown = base64::engine::general_purpose::STANDARD
        .decode(
            data["hysteresis_svg"]
                .as_str()
                .expect("the loop is on the page"),
        )
        .unwrap();
    assert!(shown == svg, "the page's loop is not hysteresis.svg");
    assert!(page.contains(r#"id="hysteresis-img""#));
    fs::remove_file(out.join("report.html")).unwrap();
    armhand().arg("report").arg(&out).assert().success();
    assert_eq!(html(&out), page, "report and run --report differ");

    let plain = dir.path().join("plain");
    run_with_report(&plain, &[]);
    assert!(!plain.join("hysteresis.svg").exists());
    assert_eq!(page_data(&html(&plain))["hysteresis_svg"], Value::Null);
}

/// A check.json of `check --certify-box` shows its cover: the shares, every cell, and the
/// figure `check --plot` draws (the same SVG). A cover that is not one is refused by name.
#[test]
fn a_check_json_with_a_cover_shows_the_cover() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    armhand()
        .args(["run", "-q", "--out"])
        .arg(&out)
        .assert()
        .success();
    let fig = dir.path().join("fig");
    // A budget too small for any cell: every cell not done, quickly.
    let check = armhand()
        .args(["check", "--certify-box", "--budget", "0.5", "--pairs", "1"])
        .args(["--region-samples", "1", "--json", "--plot"])
        .arg(&fig)
        .output()
        .unwrap();
    assert_eq!(check.status.code(), Some(4));
    let v: Value = serde_json::from_slice(&check.stdout).unwrap();
    let cells = v["arm_certificate"]["cover"]["cells"].as_array().unwrap();
    fs::write(out.join("check.json"), &check.stdout).unwrap();
    armhand()
        .arg("report")
        .arg(&out)
        .arg("-q")
        .assert()
        .success();
    let page = html(&out);
    let data = page_data(&page);
    let cover = &data["check"]["cover"];
    assert_eq!(cover["cells"].as_array().unwrap().len(), cells.len());
    assert!(
        cover["cells"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["status"] == "not-done"),
        "{cover}"
    );
    let shares = cover["shares"].as_array().unwrap();
    assert_eq!(shares[0], serde_json::json!(["certified", "0.0 %"]));
    assert_eq!(shares[2][0], "of them, holding an arm whose own U ≥ 1");
    assert_eq!(shares[3][0], "not done (the budget)");
    let shown = base64::engine::general_purpose::STANDARD
        .decode(
            cover["svg"]
                .as_str()
                .expect("the cover's figure is on the page"),
        )
        .unwrap();
    let drawn = fs::read(fig.join("cover.svg")).unwrap();
    assert!(
        shown == drawn,
        "the page's cover is not check --plot's cover.svg"
    );
    assert!(page.contains("cover-img"));

    // A cover the report cannot read: an error naming the file and the key, nothing written.
    let mut bad = v.clone();
    bad["arm_certificate"]["cover"]["cells"] = Value::from("none");
    fs::write(out.join("check.json"), bad.to_string()).unwrap();
    fs::remove_file(out.join("report.html")).unwrap();
    let o = armhand().arg("report").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("check.json") && err.contains("`arm_certificate.cover`"),
        "{err}"
    );
    assert!(!out.join("report.html").exists());
}

#[test]
fn a_short_run_csv_is_shown_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run_with_report(&out, &["--every", "10"]);
    let data = page_data(&html(&out));
    assert_eq!(data["rows_in_file"], 1201);
    assert_eq!(data["stride"], 1);
    assert_eq!(data["rows"], 1201);
}

#[test]
fn a_run_that_ended_early_has_its_outcome_and_rows_up_to_the_stop() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    fs::write(
        &file,
        // An integral gain twice the Routh–Hurwitz limit of the linearised loop (see
        // cli.rs): the continuous-time system diverges, at t ≈ 1.79 s.
        "[arm]\nki = 51682\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--report")
        .arg("-q")
        .assert()
        .code(3);
    let data = page_data(&html(&out));
    let (_, cols) = csv_columns(&out);
    assert_eq!(data["outcome"]["completed"], false);
    assert_eq!(data["outcome"]["kind"], "diverged");
    assert_eq!(data["outcome"]["part"], "arm");
    assert_eq!(data["rows_in_file"], cols[0].len());
    let t = column(&data, "t");
    assert_eq!(t.last(), cols[0].last());
    assert!(data["outcome"]["t"].as_f64().unwrap() >= *t.last().unwrap());
    // The changed scenario fields are marked, the others not.
    let fields = data["scenario"].as_array().unwrap();
    let changed: Vec<&str> = fields
        .iter()
        .filter(|f| f["changed"] == true)
        .map(|f| f["path"].as_str().unwrap())
        .collect();
    assert_eq!(changed, ["arm.ki"]);
    assert!(fields.len() > 40, "every field: {}", fields.len());
}

#[test]
fn a_scenario_name_cannot_end_the_data_element() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    fs::write(&file, "name = \"a</script><b>&\"\n").unwrap();
    let out = dir.path().join("out");
    armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--report")
        .arg("-q")
        .assert()
        .success();
    let page = html(&out);
    let data = page_data(&page);
    assert_eq!(data["name"], "a</script><b>&");
    assert!(
        page.contains("<title>armhand report — scenario “a&lt;/script&gt;&lt;b&gt;&amp;”</title>")
    );
}

#[test]
fn check_compare_and_sweep_context_is_embedded() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let sweep = dir.path().join("sweep");
    armhand()
        .args(["run", "-q", "--out"])
        .arg(&out)
        .assert()
        .success();
    armhand()
        .args(["sweep", "-q", "--samples", "12", "--out"])
        .arg(&sweep)
        .assert()
        .success();
    armhand()
        .arg("report")
        .arg(&out)
        .args(["--check", "--compare", "--sweep"])
        .arg(&sweep)
        .arg("-q")
        .assert()
        .success();
    let data = page_data(&html(&out));
    // check: the arm and each finger, each condition with what it means.
    let loops = data["check"]["loops"].as_array().unwrap();
    assert_eq!(loops.len(), 4);
    let conditions: Vec<&Value> = loops
        .iter()
        .flat_map(|l| l["conditions"].as_array().unwrap())
        .collect();
    assert!(conditions.len() > 10);
    for c in &conditions {
        assert!(
            c["explain"].as_str().unwrap().len() > 40,
            "{} has its explanation",
            c["id"]
        );
    }
    // compare: a row per controller, and each row's curve on the page's time base.
    let rows = data["compare"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8);
    let curves = data["compare"]["curves"]["rows"].as_array().unwrap();
    assert_eq!(curves.len(), 8);
    // The RRCF arm row is this run's arm loop alone: its curve is this run's e_xy.
    let rrcf = &curves[0];
    assert_eq!(rrcf[1], "arm");
    let decode = |s: &Value| -> Vec<f64> {
        base64::engine::general_purpose::STANDARD
            .decode(s.as_str().unwrap())
            .unwrap()
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect()
    };
    assert_eq!(decode(&rrcf[2]), column(&data, "e_xy"));
    // sweep: the worst sample's command as the sweep wrote it, and histogram values.
    let sw: Value =
        serde_json::from_str(&fs::read_to_string(sweep.join("summary.json")).unwrap()).unwrap();
    assert_eq!(data["sweep"]["worst"]["command"], sw["worst"]["command"]);
    assert_eq!(data["sweep"]["samples"], 12);
    let completed = sw["counts"]["completed"].as_u64().unwrap() as usize;
    for h in data["sweep"]["histograms"]
        .as_array()
        .unwrap()
        .iter()
        .take(3)
    {
        assert_eq!(h[2].as_array().unwrap().len(), completed, "{}", h[0]);
    }
}

#[test]
fn a_check_json_in_the_folder_is_shown() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    armhand()
        .args(["run", "-q", "--out"])
        .arg(&out)
        .assert()
        .success();
    let check = armhand().args(["check", "--json"]).output().unwrap();
    fs::write(out.join("check.json"), &check.stdout).unwrap();
    armhand()
        .arg("report")
        .arg(&out)
        .arg("-q")
        .assert()
        .success();
    let data = page_data(&html(&out));
    assert_eq!(data["check"]["source"], "check.json");
    assert_eq!(data["check"]["loops"].as_array().unwrap().len(), 4);
    // A check at the scenario's δ alone has no cover.
    assert!(data["check"]["cover"].is_null());
    assert!(data["compare"].is_null());
    assert!(data["sweep"].is_null());
}

#[test]
fn a_folder_without_a_run_is_bad_input_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    armhand()
        .arg("report")
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicates::str::contains("run.csv: no such file"));
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_run_csv_without_a_column_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    armhand()
        .args(["run", "-q", "--out"])
        .arg(&out)
        .assert()
        .success();
    let text = fs::read_to_string(out.join("run.csv")).unwrap();
    fs::write(out.join("run.csv"), text.replacen(",e_xy,", ",err,", 1)).unwrap();
    armhand()
        .arg("report")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::contains(format!(
            "{}: no column `e_xy`",
            out.join("run.csv").display()
        )));
    assert!(!out.join("report.html").exists());
    // A summary.json that is not JSON is named with its folder, as every file is.
    fs::write(out.join("run.csv"), &text).unwrap();
    fs::write(out.join("summary.json"), "{bad").unwrap();
    armhand()
        .arg("report")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicates::str::starts_with(format!(
            "error: {}: not valid JSON",
            out.join("summary.json").display()
        )));
    assert!(!out.join("report.html").exists());
}

#[test]
fn a_run_that_ended_before_its_first_sample_still_gets_its_page() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    fs::write(&file, "[hand]\nbranch = \"sign-of-error\"\n").unwrap();
    let out = dir.path().join("out");
    armhand()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--report")
        .arg("-q")
        .assert()
        .code(3);
    let data = page_data(&html(&out));
    assert_eq!(data["rows"], 0);
    assert_eq!(data["outcome"]["completed"], false);
    assert_eq!(data["outcome"]["kind"], "several-loop-solutions");
    assert!(out.join("run.csv").exists() && out.join("summary.json").exists());
}

#[test]
fn a_compare_over_a_sweep_in_the_folder_is_shown_with_its_counts() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    armhand()
        .args(["run", "-q", "--out"])
        .arg(&out)
        .assert()
        .success();
    armhand()
        .args(["compare", "-q", "--sweep", "--samples", "4", "--out"])
        .arg(&out)
        .assert()
        .success();
    armhand()
        .arg("report")
        .arg(&out)
        .arg("-q")
        .assert()
        .success();
    let data = page_data(&html(&out));
    let rows = data["compare"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 8);
    assert!(rows[0]["outcome"].as_str().unwrap().contains("completed"));
    assert!(rows[0]["figures"][0].as_str().unwrap().contains("median"));
    assert!(data["compare"]["curves"].is_null());
}
