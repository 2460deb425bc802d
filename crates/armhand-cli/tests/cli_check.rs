//! `armhand check`: every figure of findings.md comes out of the command, computed from the
//! scenario it describes, and the README's section is what the command prints.

use assert_cmd::Command;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `armhand check --json` on a scenario given as TOML text (or the default), with its exit code.
fn check_json(toml: Option<&str>) -> (Value, i32) {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = armhand();
    cmd.arg("check").arg("--json");
    if let Some(t) = toml {
        let p = dir.path().join("s.toml");
        fs::write(&p, t).unwrap();
        cmd.arg(p);
    }
    let out = cmd.output().unwrap();
    let code = out.status.code().unwrap();
    (
        serde_json::from_slice(&out.stdout).expect("check --json prints JSON"),
        code,
    )
}

fn condition<'a>(r: &'a Value, lp: usize, id: &str) -> &'a Value {
    r["loops"][lp]["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no condition {id} in loop {lp}"))
}

fn item<'a>(c: &'a Value, label_starts: &str) -> &'a Value {
    c["items"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["label"].as_str().unwrap().starts_with(label_starts))
        .unwrap_or_else(|| panic!("no item {label_starts:?} in {}", c["id"]))
}

fn digits(v: &Value, n: usize) -> String {
    format!("{:.*}", n, v.as_f64().unwrap())
}

#[test]
fn findings_2_robust_stability_per_branch_and_the_papers_eq_15() {
    let (r, code) = check_json(None);
    assert_eq!(code, 4, "the default scenario has failing conditions");
    let pos = ["0.870", "0.679", "0.555"];
    let neg = ["1.457", "1.137", "0.930"];
    for f in 0..3 {
        let c = condition(&r, f + 1, "robust-stability");
        assert_eq!(
            digits(&item(c, "positive branch (operating)")["value"], 3),
            pos[f]
        );
        assert_eq!(
            digits(&item(c, "negative branch (not operating)")["value"], 3),
            neg[f]
        );
        assert_eq!(c["holds"], true, "the operating (positive) branch decides");
        let eq15 = condition(&r, f + 1, "robust-stability-eq15");
        assert_eq!(digits(&eq15["figure"], 3), "0.050");
        assert_eq!(eq15["counts"], false);
    }
    assert_eq!(
        item(condition(&r, 1, "robust-stability"), "negative")["holds"],
        false
    );
    assert_eq!(
        item(condition(&r, 3, "robust-stability"), "negative")["holds"],
        true
    );

    let (r, code) = check_json(Some("[hand]\nbeta = 3.0\n"));
    assert_eq!(code, 4);
    let c = condition(&r, 1, "robust-stability");
    assert_eq!(digits(&c["figure"], 3), "1.044");
    assert_eq!(c["holds"], false);

    let text = fs::read_to_string(root().join("scenarios/negative-branch.toml")).unwrap();
    let (r, _) = check_json(Some(&text));
    for (f, (v, holds)) in [("1.457", false), ("1.137", false), ("0.930", true)]
        .iter()
        .enumerate()
    {
        let c = condition(&r, f + 1, "robust-stability");
        assert_eq!(digits(&c["figure"], 3), *v);
        assert_eq!(c["holds"], *holds);
    }
}

#[test]
fn findings_1_non_injective_t_and_the_printed_branch_rule() {
    let (r, _) = check_json(None);
    for f in 1..=3 {
        let w = condition(&r, f, "unimodular-whole-space");
        assert_eq!(w["holds"], false);
        assert_eq!(w["figure"], 2.0);
        let soe = condition(&r, f, "well-posed-sign-of-error");
        assert_eq!(soe["figure"], 2.0, "two solutions for every r > 0");
        assert_eq!(digits(&item(soe, "solution 1")["value"], 2), "1.00");
        let wp = condition(&r, f, "well-posed");
        assert_eq!(
            (wp["figure"].as_f64(), wp["holds"].as_bool()),
            (Some(1.0), Some(true))
        );
    }
    let soe = condition(&r, 1, "well-posed-sign-of-error");
    assert_eq!(digits(&item(soe, "solution 2")["value"], 2), "0.20");
    let (r, _) = check_json(Some("[hand]\nbeta = 2.1\n"));
    let soe = condition(&r, 1, "well-posed-sign-of-error");
    assert_eq!(digits(&item(soe, "solution 2")["value"], 2), "0.25");
}

#[test]
fn findings_3_loop_gain_and_the_loop_without_observers() {
    let (r, _) = check_json(None);
    let g = condition(&r, 1, "loop-gain");
    assert_eq!(digits(&g["figure"], 4), "-1.6667");
    assert_eq!(g["holds"], false);
    let up = ["0.72", "0.76", "0.79"];
    let down = ["5.0", "2.3", "1.7"];
    for f in 0..3 {
        let t = condition(&r, f + 1, "tracking-true");
        assert_eq!(
            digits(
                &item(
                    t,
                    "without observers (Fig. 4(a)), steady y / r at Δ = +0.02"
                )["value"],
                2
            ),
            up[f]
        );
        assert_eq!(
            digits(
                &item(
                    t,
                    "without observers (Fig. 4(a)), steady y / r at Δ = -0.02"
                )["value"],
                1
            ),
            down[f]
        );
    }
    // 0 < β < 1/2: negative feedback, contracting under a delay, smaller robustness number.
    let (r, _) = check_json(Some("[hand]\nbeta = 0.4\n"));
    let g = condition(&r, 1, "loop-gain");
    assert!(g["figure"].as_f64().unwrap() > 0.0 && g["holds"] == true);
    let rs = condition(&r, 1, "robust-stability")["figure"]
        .as_f64()
        .unwrap();
    assert!(rs < 0.870 && rs > 0.0);
}

#[test]
fn findings_4_the_arms_box_is_partly_non_physical() {
    let (r, _) = check_json(None);
    let p = condition(&r, 0, "physical");
    assert_eq!(p["figure"], 4.0, "4 of the 8 corners");
    assert_eq!(p["holds"], false);
    let frac = item(p, "non-physical fraction")["value"].as_f64().unwrap();
    assert_eq!(format!("{:.0}", frac * 100.0), "27");
    let bad: Vec<&str> = p["items"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|i| i["holds"] == false && i["label"].as_str().unwrap().starts_with("corner"))
        .map(|i| i["label"].as_str().unwrap())
        .collect();
    assert!(bad.contains(&"corner δ = (-0.5, +0.5, -0.5)"), "{bad:?}");
}

#[test]
fn the_arm_conditions_are_computed_and_reported_with_their_method() {
    let (r, _) = check_json(None);
    assert_eq!(condition(&r, 0, "bezout")["holds"], true);
    assert_eq!(condition(&r, 0, "unimodular")["holds"], true);
    assert_eq!(condition(&r, 0, "tracking-model")["holds"], true);
    let rs = condition(&r, 0, "robust-stability");
    let method = rs["method"].as_str().unwrap();
    assert!(
        method.contains("lower bound")
            && method.contains("L2[0, 12 s]")
            && method.contains("pairs"),
        "{method}"
    );
    assert!(item(rs, "ΔN with the disturbance")["note"]
        .as_str()
        .unwrap()
        .starts_with("worst pair"));
    // The region confirmed over a sweep of the δ box: 64 physical true arms by default.
    let sweep = &r["arm_certificate"]["region_sweep"];
    assert_eq!(sweep["samples"], 64, "{sweep}");
    assert_eq!(sweep["holds"], true, "{sweep}");
    assert!(sweep["margin"].as_f64().unwrap() > 0.1, "{sweep}");
    assert_eq!(item(rs, "region, over a sweep of the δ box")["holds"], true);
    // Same seed, same figures.
    let (again, _) = check_json(None);
    assert_eq!(rs, condition(&again, 0, "robust-stability"));
}

/// A declared region the uncertain arms leave: the sweep says so (negative margin) and the
/// arm is not certified, whatever the bound at the scenario's δ says.
#[test]
fn a_region_the_box_leaves_fails_the_region_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("tight.toml");
    // The paper's arms reach 2.33 rad/s over the box; 2.1 is not enough room.
    fs::write(
        &p,
        "[arm.region]
omega = 2.1
",
    )
    .unwrap();
    let out = armhand()
        .args(["check", "--json", "--pairs", "1", "--region-samples", "8"])
        .arg(&p)
        .output()
        .unwrap();
    let r: Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = &r["arm_certificate"];
    assert_eq!(c["region_sweep"]["samples"], 8, "{c}");
    assert_eq!(c["region_sweep"]["holds"], false, "{c}");
    assert!(c["region_sweep"]["margin"].as_f64().unwrap() < 0.0, "{c}");
    assert_ne!(c["verdict"], "certified", "{c}");
    armhand()
        .args(["check", "--region-samples", "0"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--region-samples"));
}

#[test]
fn a_design_without_uncertainty_passes_and_exits_0() {
    // The true arm is the model, no disturbance torque, only the fingers' gains uncertain.
    let toml = "[arm]\ndelta = [0.0, 0.0, 0.0]\n[arm.disturbance]\nbias = 0.0\namplitude = 0.0\nfrequency = 50.0\n\
                [uncertainty]\nparameters = [{ name = \"hand.fingers[0].delta[0]\", interval = [-0.01, 0.01] }]\n";
    let (r, code) = check_json(Some(toml));
    assert_eq!(
        r["all_hold"],
        true,
        "{}",
        serde_json::to_string_pretty(&r).unwrap()
    );
    assert_eq!(code, 0);
    // With the true arm the model, ΔN′ = 0: the lower bound is round-off; the figure is the
    // certified upper bound, which does not know that (its remainder terms bound the model's
    // own nonlinearity on the region) but is below 1.
    let rs = condition(&r, 0, "robust-stability");
    let lower = item(rs, "lower bound L")["value"].as_f64().unwrap();
    assert!(lower < 1e-6, "{lower}");
    let upper = rs["figure"].as_f64().unwrap();
    assert!(upper < 1.0, "{upper}");
    // No arm uncertainty: the region sweep runs the one true arm once.
    assert_eq!(r["arm_certificate"]["region_sweep"]["samples"], 1);
    assert_eq!(
        item(rs, "upper bound U")["value"].as_f64(),
        Some(upper),
        "the figure is the certified bound"
    );
}

#[test]
fn explain_and_bad_input() {
    armhand()
        .args(["check", "--explain", "robust-stability"])
        .assert()
        .success()
        .stdout(predicates::str::contains("‖(A(N + ΔN) − A N) M⁻¹‖ < 1"));
    armhand()
        .args(["check", "--explain", "nonsense"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("unknown condition `nonsense`"));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    fs::write(&p, "[hand]\nbeta = 1.0\n").unwrap();
    armhand().arg("check").arg(&p).assert().code(2);
    fs::write(
        &p,
        "[uncertainty]\nparameters = [{ name = \"arm.mass\", interval = [0.0, 1.0] }]\n",
    )
    .unwrap();
    armhand()
        .arg("check")
        .arg(&p)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("uncertainty.parameters[0].name"));
    let out = armhand().arg("check").output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains(
            "verdict: 3 of 23 conditions fail: arm physical, finger 1 (thumb) branch, \
             finger 2 (index) branch"
        ),
        "{text}"
    );
}

#[test]
fn readme_section_is_what_check_prints_on_the_shipped_scenarios() {
    let readme = fs::read_to_string(root().join("README.md")).unwrap();
    let (begin, end) = ("<!-- check:begin -->\n", "<!-- check:end -->");
    let a = readme
        .find(begin)
        .expect("README has the check section markers")
        + begin.len();
    let b = readme.find(end).unwrap();
    let mut files: Vec<PathBuf> = fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let out = armhand()
        .arg("check")
        .arg("--markdown")
        .args(&files)
        .output()
        .unwrap();
    assert!(out.status.success());
    let generated = String::from_utf8(out.stdout).unwrap();
    assert!(
        readme[a..b] == generated,
        "README section is stale: regenerate with `armhand check --markdown scenarios/*.toml`"
    );
}

/// Where `got` and `want` differ: equal strings, booleans and nulls, the same keys and lengths,
/// numbers within `rel` of the larger magnitude (`abs` below it, for round-off residues such as
/// a Bezout identity's 1e-15). `None` when they agree.
fn json_difference(got: &Value, want: &Value, rel: f64, abs: f64, path: &str) -> Option<String> {
    match (got, want) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64()?, b.as_f64()?);
            let tol = (rel * a.abs().max(b.abs())).max(abs);
            ((a - b).abs() > tol).then(|| format!("{path}: {a:e} vs {b:e}"))
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                return Some(format!("{path}: {} vs {} entries", a.len(), b.len()));
            }
            a.iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| json_difference(x, y, rel, abs, &format!("{path}[{i}]")))
        }
        (Value::Object(a), Value::Object(b)) => {
            let keys = |o: &serde_json::Map<String, Value>| o.keys().cloned().collect::<Vec<_>>();
            if keys(a) != keys(b) {
                return Some(format!("{path}: keys {:?} vs {:?}", keys(a), keys(b)));
            }
            a.iter()
                .find_map(|(k, x)| json_difference(x, &b[k], rel, abs, &format!("{path}.{k}")))
        }
        (Value::String(a), Value::String(b)) => {
            // Notes print figures to 4 significant digits: the same words, the numbers within
            // the last digit.
            let (ta, tb) = (tokens(a), tokens(b));
            let same = ta.len() == tb.len()
                && ta.iter().zip(&tb).all(|(x, y)| match (x, y) {
                    (Ok(u), Ok(v)) => (u - v).abs() <= 1e-3 * u.abs().max(v.abs()),
                    _ => x == y,
                });
            (!same).then(|| format!("{path}: {a:?} vs {b:?}"))
        }
        _ => (got != want).then(|| format!("{path}: {got} vs {want}")),
    }
}

/// A text as numbers (`Ok`) and the words between them (`Err`).
fn tokens(s: &str) -> Vec<Result<f64, String>> {
    let mut out = Vec::new();
    let mut word = String::new();
    let mut rest = s;
    while let Some(c) = rest.chars().next() {
        let len = rest
            .find(|ch: char| !(ch.is_ascii_digit() || "+-.e".contains(ch)))
            .unwrap_or(rest.len());
        match (c.is_ascii_digit(), rest[..len].parse::<f64>()) {
            (true, Ok(v)) => {
                if !word.is_empty() {
                    out.push(Err(std::mem::take(&mut word)));
                }
                out.push(Ok(v));
                rest = &rest[len..];
            }
            _ => {
                word.push(c);
                rest = &rest[c.len_utf8()..];
            }
        }
    }
    if !word.is_empty() {
        out.push(Err(word));
    }
    out
}

/// The certificate's dense linear algebra is armhand-lapack by default and the system OpenBLAS
/// with the `openblas` feature (`.ci/cert.sh` runs this test in both builds): `check --json`
/// on the paper's scenario is the committed fixture (made with OpenBLAS) in every verdict,
/// status and word, whichever backend solved the SDPs. Figures computed without the SDPs are
/// the same bits; the SDPs' optima (the inner loop's gain, the region's deviation) are
/// Clarabel's to its stopping tolerance 1e-8 and move by up to 4e-8 relative between the
/// backends (measured, docs/check.md), margins near zero by round-off (1e-13 absolute): the
/// bound is 1e-6 relative.
#[test]
fn check_json_is_the_same_on_either_linear_algebra_backend() {
    let (got, code) = check_json(None);
    assert_eq!(code, 4);
    let fixture = root().join("crates/armhand-cli/tests/fixtures/check-paper.json");
    let want: Value = serde_json::from_str(&fs::read_to_string(&fixture).unwrap()).unwrap();
    if let Some(d) = json_difference(&got, &want, 1e-6, 1e-13, "") {
        panic!("check --json differs from {}: {d}", fixture.display());
    }
    // The comparison can fail: a figure moved by 1e-5 relative, or a status, is caught.
    let mut moved = want.clone();
    let f = &mut moved["loops"][0]["conditions"][1]["figure"];
    *f = serde_json::json!(f.as_f64().unwrap() * (1.0 + 1e-5));
    assert!(json_difference(&moved, &want, 1e-6, 1e-13, "").is_some());
    let mut moved = want.clone();
    moved["arm_certificate"]["solver_status"] = "Q: AlmostSolved; inner loop: Solved".into();
    assert!(json_difference(&moved, &want, 1e-6, 1e-13, "").is_some());
    assert_eq!(
        tokens("δ 6.043e-7 rad, 2 x"),
        vec![
            Err("δ ".into()),
            Ok(6.043e-7),
            Err(" rad, ".into()),
            Ok(2.0),
            Err(" x".into())
        ]
    );
}

/// The names of docs/columns.md's tables (first column, in backticks).
fn columns_vocabulary() -> std::collections::BTreeSet<String> {
    let text = fs::read_to_string(root().join("docs/columns.md")).unwrap();
    let mut names = std::collections::BTreeSet::new();
    for line in text.lines().filter(|l| l.starts_with("| `")) {
        let first = line.split(" | ").next().unwrap();
        for part in first.split('`').skip(1).step_by(2) {
            names.insert(part.to_string());
        }
    }
    names
}

#[test]
fn check_on_a_hysteretic_hand_certifies_the_width_scale_and_sweeps_it() {
    let text = fs::read_to_string(root().join("scenarios/hysteretic-hand.toml")).unwrap();
    let (r, code) = check_json(Some(&text));
    // The declared hysteresis is not certified without compensation: a verdict against.
    assert_eq!(code, 4);
    let h = r["hysteresis"].as_array().unwrap();
    assert_eq!(h.len(), 3);
    let names = columns_vocabulary();
    for f in h {
        for k in f.as_object().unwrap().keys() {
            assert!(
                names.contains(k),
                "hysteresis key {k} not in docs/columns.md"
            );
        }
        for side in ["uncompensated", "compensated"] {
            for k in f[side].as_object().unwrap().keys() {
                assert!(names.contains(k), "{side} key {k} not in docs/columns.md");
            }
            // The certificate is sufficient: the sweep tolerates at least as much.
            assert_eq!(f[side]["consistent"], true, "{f}");
        }
        // ς Σ |w| at ς = 1, and condition (4)'s figure with it.
        let u = &f["uncompensated"];
        let sum = f["weights_abs_sum_n_per_kpa"].as_f64().unwrap();
        assert!((u["lipschitz_n_per_kpa"].as_f64().unwrap() - sum).abs() < 1e-15);
        let (a, d) = (
            f["model_gain_n_per_kpa"].as_f64().unwrap(),
            f["delta_sup_n_per_kpa"].as_f64().unwrap(),
        );
        let want = 2.5 * (d + sum) / a;
        assert!((u["figure"].as_f64().unwrap() - want).abs() < 1e-12);
        let star = (a / 2.5 - d) / sum;
        assert!((u["width_scale_certified"].as_f64().unwrap() - star).abs() < 1e-9);
    }
    // The counted condition, per finger, decided by the uncompensated side here.
    for lp in 1..=3 {
        let c = condition(&r, lp, "robust-stability-hysteresis");
        assert_eq!(c["counts"], true);
        assert_eq!(c["figure"], h[lp - 1]["uncompensated"]["figure"]);
    }
    // Without hysteresis, neither the key nor the condition.
    let (p, _) = check_json(Some(
        &fs::read_to_string(root().join("scenarios/beta3.toml")).unwrap(),
    ));
    assert!(p.get("hysteresis").is_none());
    assert!(p["loops"][1]["conditions"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["id"] != "robust-stability-hysteresis"));
    // The terminal shows the table.
    let out = armhand()
        .arg("check")
        .arg(root().join("scenarios/hysteretic-hand.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.contains("ς certified") && stdout.contains("ς simulated"),
        "{stdout}"
    );
    assert!(stdout.contains("inverse ς_m=1"), "{stdout}");
}
