//! The command line's conventions, as users of ripgrep, fd or cargo expect them: shell
//! completions, man pages, `-j`, `--version` on every subcommand, no progress bar off a terminal.

use assert_cmd::Command;
use std::fs;

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

const SUBCOMMANDS: &[&str] = &[
    "run",
    "scenario",
    "check",
    "sweep",
    "merge",
    "identify",
    "synth",
    "compare",
    "completions",
    "man",
    "report",
    "tune",
];

fn stdout(args: &[&str]) -> String {
    let o = armhand().args(args).output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.stderr.is_empty(), "{args:?} wrote to stderr");
    String::from_utf8(o.stdout).unwrap()
}

#[test]
fn completions_for_each_shell_know_every_subcommand_and_option() {
    for (shell, marker) in [
        ("bash", "complete -F _armhand"),
        ("zsh", "#compdef armhand"),
        ("fish", "complete -c armhand"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let script = stdout(&["completions", shell]);
        assert!(script.contains(marker), "{shell}: no {marker}");
        for sub in SUBCOMMANDS {
            assert!(script.contains(sub), "{shell}: no {sub}");
        }
        for opt in ["threads", "samples", "shard", "resume"] {
            let spelled = if shell == "fish" {
                format!("-l {opt}")
            } else {
                format!("--{opt}")
            };
            assert!(script.contains(&spelled), "{shell}: no {spelled}");
        }
    }
    // The bash script is valid bash, and completing `armhand sw` offers `sweep`.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("armhand.bash");
    fs::write(&f, stdout(&["completions", "bash"])).unwrap();
    let o = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "source {} && COMP_WORDS=(armhand sw) COMP_CWORD=1 && _armhand armhand sw armhand \
             && printf '%s\\n' \"${{COMPREPLY[@]}}\"",
            f.display()
        ))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "sweep");

    let o = armhand().args(["completions", "tcsh"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("possible values"));
}

#[test]
fn man_prints_the_tool_page_and_writes_one_page_per_command() {
    let page = stdout(&["man"]);
    assert!(page.contains(".TH armhand 1"), "{}", &page[..200]);
    assert!(page.contains(".SH NAME") && page.contains(".SH SUBCOMMANDS"));
    for sub in SUBCOMMANDS {
        assert!(page.contains(&format!("armhand\\-{}", sub)), "no {sub}");
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("man");
    stdout(&["man", "--out", out.to_str().unwrap()]);
    let mut names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let mut want: Vec<String> = SUBCOMMANDS
        .iter()
        .map(|s| format!("armhand-{s}.1"))
        .chain(["armhand.1".to_string()])
        .collect();
    want.sort();
    assert_eq!(names, want);
    let sweep = fs::read_to_string(out.join("armhand-sweep.1")).unwrap();
    assert!(sweep.contains(".TH armhand-sweep 1"));
    assert!(sweep.contains("\\-j\\fR, \\fB\\-\\-threads"), "{sweep}");
    // groff renders it (UTF-8 through preconv, `-k`) without a warning, where groff is installed.
    if let Ok(o) = std::process::Command::new("groff")
        .args(["-k", "-man", "-Tutf8", "-ww"])
        .arg(out.join("armhand-sweep.1"))
        .output()
    {
        assert!(o.status.success());
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(String::from_utf8_lossy(&o.stdout).contains("interrupted"));
    }
}

#[test]
fn every_subcommand_has_version_and_j_is_threads() {
    let version = env!("CARGO_PKG_VERSION");
    assert_eq!(stdout(&["--version"]).trim(), format!("armhand {version}"));
    for sub in SUBCOMMANDS {
        assert_eq!(
            stdout(&[sub, "--version"]).trim(),
            format!("armhand-{sub} {version}")
        );
    }
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        armhand()
            .current_dir(dir.path())
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&["sweep", "--samples", "4", "-j", "1", "--out", "a", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&[
        "sweep",
        "--samples",
        "4",
        "--threads",
        "2",
        "--out",
        "b",
        "-q",
    ]);
    assert!(o.status.success());
    assert_eq!(
        fs::read(dir.path().join("a/samples.csv")).unwrap(),
        fs::read(dir.path().join("b/samples.csv")).unwrap()
    );
    let o = run(&["sweep", "--samples", "4", "-j", "0", "--out", "c"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads must be at least 1"));
    assert!(!dir.path().join("c").exists());
    let o = run(&[
        "compare",
        "--sweep",
        "--samples",
        "2",
        "-j",
        "0",
        "--out",
        "d",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--threads must be at least 1"));
}

#[test]
fn compare_sweep_draws_no_progress_bar_off_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let o = armhand()
        .current_dir(dir.path())
        .args([
            "compare",
            "--sweep",
            "--samples",
            "2",
            "-j",
            "1",
            "--out",
            "o",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        o.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn compare_sweep_draws_sweeps_progress_bar_on_a_terminal() {
    // util-linux's `script` gives the command a pseudo-terminal; where it is missing there is
    // no terminal to test on.
    let bin = assert_cmd::cargo::cargo_bin("armhand");
    let dir = tempfile::tempdir().unwrap();
    let cmd = format!(
        "{} compare --sweep --samples 8 -j 1 --out o >/dev/null",
        bin.display()
    );
    let Ok(o) = std::process::Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .current_dir(dir.path())
        .output()
    else {
        eprintln!("no `script` (util-linux): terminal progress bar not tested");
        return;
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let drawn = String::from_utf8_lossy(&o.stdout);
    assert!(drawn.contains("/8 samples"), "{drawn}");
    assert!(
        drawn.contains("samples/s") && drawn.contains("ETA"),
        "{drawn}"
    );
    assert!(dir.path().join("o/compare.csv").is_file());
}

/// The names of docs/columns.md's table (its first column), one entry per backticked name.
fn documented_names() -> std::collections::BTreeSet<String> {
    let doc = fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/columns.md"),
    )
    .unwrap();
    let mut names = std::collections::BTreeSet::new();
    for line in doc.lines().filter(|l| l.starts_with("| `")) {
        let first = line.split('|').nth(1).unwrap();
        for (i, part) in first.split('`').enumerate() {
            if i % 2 == 1 {
                names.insert(part.to_string());
            }
        }
    }
    names
}

/// The units docs/columns.md's tables give each name (its second column; `—` for none),
/// for the rows with one unit for all their names: a set, as one name may be in two files
/// with two meanings (`x`: run.csv's endpoint, m; the tune journal's parameters).
fn documented_units() -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    let doc = fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/columns.md"),
    )
    .unwrap();
    let mut units = std::collections::BTreeMap::<String, std::collections::BTreeSet<String>>::new();
    for line in doc.lines().filter(|l| l.starts_with("| `")) {
        let mut cells = line.split('|').skip(1);
        let (first, unit) = (cells.next().unwrap(), cells.next().unwrap().trim());
        if unit.contains(',') {
            continue;
        }
        for (i, part) in first.split('`').enumerate() {
            if i % 2 == 1 {
                units
                    .entry(part.to_string())
                    .or_default()
                    .insert(unit.to_string());
            }
        }
    }
    units
}

/// The sweep's sample columns as `armhand_formats::samples` defines them (the one table
/// that samples.csv, the journal, samples.parquet and Python's `sweep` iterate), for hands
/// of one to five fingers: every name is in docs/columns.md with the unit the schema gives
/// it. (The test below also reads samples.csv as written; this one needs no run and covers
/// finger counts the default scenario does not have.)
#[test]
fn the_sweep_sample_columns_are_in_the_vocabulary_table_with_their_units() {
    use armhand_formats::samples::{Cell, SampleColumns};
    let names = documented_names();
    let units = documented_units();
    let parameters = ["arm.delta[0]".to_string(), "hand.beta".to_string()];
    let mut missing = Vec::new();
    let mut wrong_unit = Vec::new();
    for fingers in 1..=5 {
        let schema = SampleColumns::new(&parameters, fingers);
        assert_eq!(schema.columns().len(), 1 + 2 + 3 + 5 + fingers + 2);
        for c in schema.columns() {
            if matches!(c.cell, Cell::Parameter(_)) {
                // Named by their scenario field; the table lists them as examples.
                assert_eq!(c.unit, "the field's", "{}", c.name);
                continue;
            }
            let name = as_documented(&c.name);
            if !names.contains(&name) {
                missing.push(c.name.clone());
                continue;
            }
            let unit = if c.unit.is_empty() { "—" } else { c.unit };
            if !units.get(&name).is_some_and(|u| u.contains(unit)) {
                wrong_unit.push(format!("{}: {unit} vs {:?}", c.name, units.get(&name)));
            }
        }
    }
    assert!(missing.is_empty(), "not in docs/columns.md: {missing:?}");
    assert!(wrong_unit.is_empty(), "units differ: {wrong_unit:?}");
    // The check can fail: a name the table does not have is found missing.
    assert!(!names.contains(&as_documented("finger2_force_error_rms_settled_n")));
}

/// The columns of compare's tables (compare.csv, compare.csv over a sweep,
/// compare_samples.csv), of run.csv and of a tune's evaluations (tune.json's and the
/// journal's names) as `armhand_formats` defines them (the schemas their CSV writers,
/// compare's Parquet table, Python's column dictionaries, `report`'s run.csv reader and the
/// tune journal's writer and reader iterate), run.csv for hands of one to five fingers:
/// every written name is in docs/columns.md with the unit the schema gives it.
#[test]
fn the_compare_run_and_tune_columns_are_in_the_vocabulary_table_with_their_units() {
    use armhand_formats::compare::{columns, samples_columns, sweep_columns};
    use armhand_formats::run_csv::RunColumns;
    use armhand_formats::tune::EVALUATION_FIELDS;
    let names = documented_names();
    let units = documented_units();
    let mut written: Vec<(String, String, &'static str)> = Vec::new();
    for c in columns() {
        written.push(("compare.csv".into(), c.name, c.unit));
    }
    for c in sweep_columns() {
        written.push(("compare.csv of --sweep".into(), c.name, c.unit));
    }
    let parameters = ["arm.delta[0]".to_string()];
    for c in samples_columns(&parameters) {
        if c.unit == "the field's" {
            // Named by their scenario field; the table lists them as examples.
            continue;
        }
        written.push(("compare_samples.csv".into(), c.name, c.unit));
    }
    for fingers in 1..=5 {
        let run = RunColumns::new(fingers);
        assert_eq!(run.columns().len(), 13 + 2 * fingers);
        for c in run.columns() {
            written.push(("run.csv".into(), c.name.clone(), c.unit));
        }
    }
    for f in &EVALUATION_FIELDS {
        written.push(("tune.json evaluations".into(), f.name.into(), f.unit));
        written.push(("tune journal.jsonl".into(), f.journal.into(), f.unit));
    }
    let mut missing = Vec::new();
    let mut wrong_unit = Vec::new();
    for (file, name, unit) in &written {
        let doc = as_documented(&run_as_documented(name));
        if !names.contains(&doc) {
            missing.push(format!("{file}: {name}"));
            continue;
        }
        // A quantile's unit is its row's `unit` column.
        let unit = match *unit {
            "" => "—",
            "the row's" => "the row's `unit`",
            u => u,
        };
        if !units.get(&doc).is_some_and(|u| u.contains(unit)) {
            wrong_unit.push(format!("{file}: {name}: {unit} vs {:?}", units.get(&doc)));
        }
    }
    assert!(missing.is_empty(), "not in docs/columns.md: {missing:?}");
    assert!(wrong_unit.is_empty(), "units differ: {wrong_unit:?}");
    // The check can fail: a name the table does not have is found missing.
    assert!(!names.contains(&as_documented(&run_as_documented("F_refs"))));
    assert!(!names.contains(&as_documented("force_error_rms_settled_n")));
    assert!(!names.contains("parameter_values"));
    assert!(!units["x"].contains("N·m"));
}

/// A run.csv name as the table lists it: finger K's force `FK` and pressure `pK` as finger
/// 1's.
fn run_as_documented(name: &str) -> String {
    for part in ["F", "p"] {
        if let Some(k) = name.strip_prefix(part) {
            if k.parse::<u32>().is_ok() {
                return format!("{part}1");
            }
        }
    }
    name.to_string()
}

/// A written name as the table lists it: finger K's columns as finger 1's, joint K's as
/// joint 1's.
fn as_documented(name: &str) -> String {
    for part in ["finger", "joint"] {
        if let Some((k, rest)) = name.strip_prefix(part).and_then(|r| r.split_once('_')) {
            if k.parse::<u32>().is_ok() {
                return format!("{part}1_{rest}");
            }
        }
    }
    name.to_string()
}

/// A name that puts a part's number after the quantity (`torque_peak_1_nm`), where the
/// vocabulary puts the part and its number first (`joint1_torque_peak_nm`,
/// `finger1_force_error_max_settled_n`).
fn numbered_after_the_quantity(name: &str) -> bool {
    name.split('_')
        .skip(1)
        .any(|w| !w.is_empty() && w.chars().all(|c| c.is_ascii_digit()))
}

#[test]
fn every_column_and_metric_field_written_is_in_the_vocabulary_table() {
    let names = documented_names();
    assert!(names.contains("endpoint_error_max_m") && names.contains("sample"));
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ok = |args: &[&str]| {
        let o = armhand().current_dir(d).args(args).output().unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    ok(&["run", "--out", "r", "-q", "--every", "1000"]);
    ok(&["sweep", "--samples", "6", "-j", "1", "--out", "s", "-q"]);
    ok(&["compare", "--out", "c", "-q"]);
    ok(&[
        "compare",
        "--sweep",
        "--samples",
        "3",
        "-j",
        "1",
        "--out",
        "cs",
        "-q",
    ]);

    let mut written: Vec<(String, String)> = Vec::new();
    for csv in [
        "r/run.csv",
        "s/samples.csv",
        "c/compare.csv",
        "cs/compare.csv",
        "cs/compare_samples.csv",
    ] {
        let text = fs::read_to_string(d.join(csv)).unwrap();
        for col in text.lines().next().unwrap().split(',') {
            // Swept parameters are named by their scenario field (`arm.delta[0]`).
            if !col.contains('.') {
                written.push((csv.to_string(), col.to_string()));
            }
        }
    }
    let json = |p: &str| -> serde_json::Value {
        serde_json::from_str(&fs::read_to_string(d.join(p)).unwrap()).unwrap()
    };
    let mut keys = |file: &str, v: &serde_json::Value, skip: &[&str]| {
        for k in v.as_object().unwrap().keys() {
            if !skip.contains(&k.as_str()) {
                written.push((file.to_string(), k.clone()));
            }
        }
    };
    let run = json("r/summary.json");
    keys("run summary.json metrics", &run["metrics"], &["fingers"]);
    keys(
        "run summary.json fingers",
        &run["metrics"]["fingers"][0],
        &[],
    );
    keys("run summary.json outcome", &run["outcome"], &[]);
    let sweep = json("s/summary.json");
    keys("sweep summary.json quantiles", &sweep["quantiles"], &[]);
    for row in ["worst", "largest_endpoint_error"] {
        keys("sweep summary.json", &sweep[row]["metrics"], &[]);
        keys("sweep summary.json", &sweep[row]["outcome"], &[]);
        let sample = sweep[row]["sample"].as_u64();
        assert!(sample.is_some(), "{row} has no sample number");
    }
    let compare = json("c/compare.json");
    for r in compare["rows"].as_array().unwrap() {
        keys(
            "compare.json rows",
            r,
            &["label", "law", "pressure_disturbance", "outcome"],
        );
        keys("compare.json outcome", &r["outcome"], &[]);
    }
    keys(
        "compare.json",
        &compare,
        &[
            "program",
            "rows_are",
            "arm_gains",
            "pi",
            "rows",
            "files",
            "scenario",
        ],
    );
    let missing: Vec<String> = written
        .iter()
        .filter(|(_, n)| !names.contains(&as_documented(n)))
        .map(|(f, n)| format!("{f}: {n}"))
        .collect();
    assert!(missing.is_empty(), "not in docs/columns.md: {missing:?}");
    assert!(
        written.iter().all(|(_, n)| n != "index"),
        "a column named index"
    );
    // One place for a part's number: first, with the part (`joint1_…`, `finger1_…`).
    let misplaced: Vec<&(String, String)> = written
        .iter()
        .filter(|(_, n)| numbered_after_the_quantity(n))
        .collect();
    assert!(
        misplaced.is_empty(),
        "numbered after the quantity: {misplaced:?}"
    );
    assert!(!numbered_after_the_quantity("joint1_torque_peak_nm"));
    assert!(numbered_after_the_quantity("torque_peak_1_nm"));
    assert!(written.iter().any(|(_, n)| n == "joint2_torque_peak_nm"));
}

/// A failed condition has its own exit code, 4, distinct from an I/O failure (1) and bad
/// input (2), and the same for every command that judges (`check`, `tune`); `--help`, the
/// man pages and the README list the one table, and every failure says `error:` first.
#[test]
fn a_verdict_against_exits_4_apart_from_io_failure_on_every_judging_command() {
    // `check` on the paper's scenario (cheap settings: the verdict is the same, the box's
    // `physical` fails whatever the budget).
    let quick = [
        "check",
        "--budget",
        "0.1",
        "--pairs",
        "1",
        "--region-samples",
        "1",
    ];
    let o = armhand().args(quick).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert!(
        e.starts_with("error: ") && e.contains("conditions fail"),
        "{e}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("verdict:"));
    // The same command into a full standard output: an I/O failure, 1.
    if let Ok(full) = fs::OpenOptions::new().write(true).open("/dev/full") {
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_armhand"))
            .args(quick)
            .stdout(full)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert!(e.starts_with("error: "), "{e}");
    }
    // `tune` with a constraint no design meets: every output written, exit 4.
    let d = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let mut s = String::new();
    for line in text.lines() {
        let l = match line.split('=').next().unwrap_or("").trim() {
            "[tune]" => "[simulation]\nhorizon = 0.5\nsettle_time = 0.25\n\n[tune]".into(),
            "solver" => "solver = \"nelder-mead\"".into(),
            "evaluations" => "evaluations = 3".into(),
            "samples" => "samples = 4".into(),
            "validation_samples" => "validation_samples = 4".into(),
            "torque_peak_nm" => "torque_peak_nm = 0.001".into(),
            _ => line.to_string(),
        };
        s.push_str(&l);
        s.push('\n');
    }
    fs::write(d.path().join("t.toml"), s).unwrap();
    let o = armhand()
        .current_dir(d.path())
        .args(["tune", "t.toml", "--out", "o", "--quiet"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert!(e.starts_with("error: infeasible"), "{e}");
    assert!(d.path().join("o/tuned.toml").is_file());
    let j: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.path().join("o/tune.json")).unwrap()).unwrap();
    assert_eq!(j["status"], "infeasible");

    // The table: in every command's --help, every man page, the README and robustness.md.
    let readme =
        fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let robust = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/robustness.md"
    ))
    .unwrap();
    let man = tempfile::tempdir().unwrap();
    stdout(&["man", "--out", man.path().to_str().unwrap()]);
    for code in 0..=4 {
        assert!(
            readme.contains(&format!("| `{code}` |")),
            "README lacks exit {code}"
        );
        assert!(
            robust.contains(&format!("| {code} |")),
            "robustness.md lacks exit {code}"
        );
    }
    for sub in SUBCOMMANDS {
        let help = stdout(&[sub, "--help"]);
        assert!(help.contains("Exit status:"), "{sub} --help");
        for code in 0..=4 {
            assert!(
                help.contains(&format!("\n  {code}  ")),
                "{sub} --help lacks {code}"
            );
        }
        let page = fs::read_to_string(man.path().join(format!("armhand-{sub}.1"))).unwrap();
        assert!(
            page.contains(".SH \"EXIT STATUS\"\n.TP\n0\n"),
            "armhand-{sub}.1"
        );
        assert!(
            page.contains(".TP\n4\na verdict against"),
            "armhand-{sub}.1"
        );
    }
    assert!(stdout(&["--help"]).contains("  4  a verdict against"));
}

/// Conventions one command had and another lacked: `-j` on tune, `--quiet` on check and
/// scenario, one `error:` prefix (exit 3 included), counts in the singular for one, the
/// compare `--format` help naming its own file, and the README's sample run output being
/// what `run` prints.
#[test]
fn j_quiet_error_prefix_plurals_and_the_readmes_sample_are_one_convention() {
    let d = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| armhand().current_dir(d.path()).args(args).output().unwrap();
    // -j on tune: parsed as --threads (0 is refused naming --threads, before any work).
    fs::write(d.path().join("t.toml"), "[tune]\n").unwrap();
    let o = run(&["tune", "t.toml", "-j", "0", "--out", "tj"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("--threads") && !e.contains("unexpected argument"),
        "{e}"
    );
    // --quiet on check: nothing on stdout, the verdict in the exit code; on scenario: validates.
    let o = run(&[
        "check",
        "-q",
        "--budget",
        "0.1",
        "--pairs",
        "1",
        "--region-samples",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(4));
    assert!(o.stdout.is_empty());
    let o = run(&["scenario", "--quiet"]);
    assert!(o.status.success() && o.stdout.is_empty() && o.stderr.is_empty());
    fs::write(d.path().join("bad.toml"), "[hand]\nbeta = 1.0\n").unwrap();
    let o = run(&["scenario", "-q", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: bad.toml"));
    // Exit 3 says `error:` as every failure does.
    fs::write(
        d.path().join("soe.toml"),
        "[hand]\nbranch = \"sign-of-error\"\n",
    )
    .unwrap();
    let o = run(&["run", "soe.toml", "--out", "soe", "-q"]);
    assert_eq!(o.status.code(), Some(3));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.starts_with("error: the run did not complete: "), "{e}");
    // Plurals: a one-sample sweep says "1 sample", check's well-posedness "1 solution".
    let o = run(&["sweep", "--samples", "1", "-j", "1", "--out", "one"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("· 1 sample (") && !text.contains(" 1 samples"),
        "{text}"
    );
    assert!(!text.contains(" 1 threads"), "{text}");
    let o = run(&[
        "check",
        "--budget",
        "0.1",
        "--pairs",
        "1",
        "--region-samples",
        "1",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains(" 1 solution ") && !text.contains(" 1 solutions"),
        "{text}"
    );
    // compare --format names compare's own table.
    let help = stdout(&["compare", "--help"]);
    assert!(help.contains("compare_samples.csv"), "{help}");
    for line in help.lines().filter(|l| l.trim_start().starts_with("- csv")) {
        assert!(!line.contains("`samples.csv`"), "{line}");
    }
    // The README's sample output is what `run` prints, the accuracy line included.
    let readme =
        fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let start = readme
        .find("```\narmhand 0.1.0 · scenario \"paper\"")
        .unwrap()
        + 4;
    let sample = &readme[start..start + readme[start..].find("```").unwrap()];
    let o = run(&["run"]);
    assert!(o.status.success());
    let printed = String::from_utf8(o.stdout).unwrap();
    assert!(printed.contains("\naccuracy: "));
    assert_eq!(sample, printed, "the README's sample run output is stale");
}

/// Every string literal of the sources reads as one line where it is one: a literal that
/// breaks a line without `\` (its next line's indentation becomes part of the message), or a
/// message with a run of spaces inside it, is a seam. Literals that start with white space or
/// `\n` are table layout and keep their columns.
#[test]
fn no_string_literal_has_a_seam_from_wrapping() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let mut files = Vec::new();
    for dir in ["armhand-cli/src", "armhand/src"] {
        let mut stack = vec![std::path::Path::new(root).join(dir)];
        while let Some(d) = stack.pop() {
            for e in fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    files.push(p);
                }
            }
        }
    }
    assert!(files.len() > 40, "{} files", files.len());
    let mut seams = Vec::new();
    let mut literals = 0;
    for f in &files {
        let src = fs::read_to_string(f).unwrap();
        for (line, lit) in string_literals(&src) {
            literals += 1;
            // `\` + newline + indentation is skipped by the compiler.
            let mut flat = String::new();
            let mut rest = lit.as_str();
            while let Some(i) = rest.find("\\\n") {
                flat.push_str(&rest[..i]);
                rest = rest[i + 2..].trim_start();
            }
            flat.push_str(rest);
            let raw_break = flat.contains("\n ") || flat.contains("\n\t");
            let layout = flat.starts_with([' ', '\t']) || flat.starts_with("\\n");
            let run = !layout && flat.trim_end().contains("   ");
            if raw_break || run {
                seams.push(format!("{}:{line}: {flat:?}", f.display()));
            }
        }
    }
    assert!(literals > 1000, "{literals} literals read");
    assert!(seams.is_empty(), "seams:\n{}", seams.join("\n"));
}

/// The ordinary (not raw) string literals of Rust source with their line numbers, comments
/// and character literals skipped.
fn string_literals(src: &str) -> Vec<(usize, String)> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < b.len() && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
            }
            b'r' if (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#'))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) =>
            {
                let mut j = i + 1;
                let mut hashes = 0;
                while b.get(j) == Some(&b'#') {
                    hashes += 1;
                    j += 1;
                }
                if b.get(j) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let close = format!("\"{}", "#".repeat(hashes));
                i = j + 1 + src[j + 1..].find(&close).unwrap() + close.len();
            }
            b'\'' => {
                // A character literal ('x', '\n', '\'', '\u{..}') or a lifetime.
                if b.get(i + 1) == Some(&b'\\') {
                    i += 2;
                    while i < b.len() && b[i] != b'\'' {
                        i += 1;
                    }
                    i += 1;
                } else {
                    let c = src[i + 1..].chars().next().map_or(1, char::len_utf8);
                    if b.get(i + 1 + c) == Some(&b'\'') {
                        i += 2 + c;
                    } else {
                        i += 1;
                    }
                }
            }
            b'"' => {
                let line = src[..i].matches('\n').count() + 1;
                let mut j = i + 1;
                while j < b.len() && b[j] != b'"' {
                    j += if b[j] == b'\\' { 2 } else { 1 };
                }
                out.push((line, src[i + 1..j].to_string()));
                i = j + 1;
            }
            _ => i += 1,
        }
    }
    out
}

/// Every man page has EXIT STATUS and EXAMPLES; every example parses as written; no page
/// refers to a page `man --out` does not write (`armhand-help(1)`).
#[test]
fn man_pages_have_exit_status_and_examples_that_parse_and_refer_to_written_pages() {
    let dir = tempfile::tempdir().unwrap();
    stdout(&["man", "--out", dir.path().to_str().unwrap()]);
    let written: Vec<String> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    let mut pages = vec![("armhand".to_string(), stdout(&["man"]))];
    for f in &written {
        let name = f.strip_suffix(".1").unwrap().to_string();
        pages.push((name, fs::read_to_string(dir.path().join(f)).unwrap()));
    }
    for (name, page) in &pages {
        assert!(page.contains(".SH \"EXIT STATUS\""), "{name}");
        assert!(page.contains(".SH EXAMPLES\n.TP\n\\fBarmhand"), "{name}");
        // Every `armhand-x(1)` named is a page that was written.
        for (i, _) in page.match_indices("armhand\\-") {
            let rest = &page[i + "armhand\\-".len()..];
            if let Some(end) = rest.find("(1)") {
                let sub = &rest[..end];
                if sub.bytes().all(|b| b.is_ascii_lowercase()) {
                    let file = format!("armhand-{sub}.1");
                    assert!(written.contains(&file), "{name} refers to {file}");
                }
            }
        }
        assert!(!page.contains("armhand\\-help"), "{name}");
        let examples = armhand_cli::examples(name);
        assert!(!examples.is_empty(), "{name} has no examples");
        for (line, _) in examples {
            let words: Vec<&str> = line
                .split_whitespace()
                .take_while(|w| *w != ">" && *w != "|")
                .collect();
            if name != "armhand" {
                assert_eq!(words[1], &name["armhand-".len()..], "{line}");
            }
            if let Err(e) = armhand_cli::command().try_get_matches_from(&words) {
                panic!("{name}: example `{line}` does not parse: {e}");
            }
        }
    }
    assert_eq!(pages.len(), SUBCOMMANDS.len() + 2);
}

/// Long work without a count shows a spinner with a name on a terminal (`check`, tune's
/// validation, `report --check`), and nothing off one.
#[test]
fn long_silent_stages_show_a_named_spinner_on_a_terminal_only() {
    let bin = assert_cmd::cargo::cargo_bin("armhand");
    let d = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let mut s = String::new();
    for line in text.lines() {
        let l = match line.split('=').next().unwrap_or("").trim() {
            "[tune]" => "[simulation]\nhorizon = 2.0\nsettle_time = 1.0\n\n[tune]".into(),
            "solver" => "solver = \"nelder-mead\"".into(),
            "evaluations" => "evaluations = 2".into(),
            "samples" => "samples = 4".into(),
            "validation_samples" => "validation_samples = 4".into(),
            _ => line.to_string(),
        };
        s.push_str(&l);
        s.push('\n');
    }
    fs::write(d.path().join("t.toml"), s).unwrap();
    // Off a terminal: nothing on stderr but what a failure says.
    let o = armhand()
        .current_dir(d.path())
        .args(["tune", "t.toml", "--out", "plain", "-q"])
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0 | 4)));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("validation on"));
    let o = armhand()
        .current_dir(d.path())
        .args(["run", "--out", "r", "-q"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let on_terminal = |args: &str| {
        let cmd = format!("{} {args} >/dev/null", bin.display());
        std::process::Command::new("script")
            .args(["-qec", &cmd, "/dev/null"])
            .current_dir(d.path())
            .output()
            .ok()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let Some(drawn) = on_terminal("tune t.toml --out o") else {
        eprintln!("no `script` (util-linux): terminal spinners not tested");
        return;
    };
    assert!(
        drawn.contains("tune · validation on 4 samples and the corners"),
        "{drawn}"
    );
    let drawn = on_terminal("check --budget 0.5 --pairs 1 --region-samples 1").unwrap();
    assert!(drawn.contains("check · "), "{drawn}");
    let drawn = on_terminal("report r --check").unwrap();
    assert!(drawn.contains("report · check"), "{drawn}");
    assert!(d.path().join("r/report.html").is_file());
    // Quiet: no spinner even on a terminal.
    let drawn = on_terminal("report r --check -q").unwrap();
    assert!(!drawn.contains("report · check"), "{drawn}");
}

/// tune.json's evaluation fields are in docs/columns.md, figures with their unit suffixes.
#[test]
fn tune_json_fields_are_in_the_vocabulary_table_with_units() {
    let d = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let mut s = String::new();
    for line in text.lines() {
        let l = match line.split('=').next().unwrap_or("").trim() {
            "[tune]" => "[simulation]\nhorizon = 0.5\nsettle_time = 0.25\n\n[tune]".into(),
            "solver" => "solver = \"nelder-mead\"".into(),
            "evaluations" => "evaluations = 2".into(),
            "samples" => "samples = 4".into(),
            "validation_samples" => "validation_samples = 4".into(),
            _ => line.to_string(),
        };
        s.push_str(&l);
        s.push('\n');
    }
    fs::write(d.path().join("t.toml"), s).unwrap();
    let o = armhand()
        .current_dir(d.path())
        .args(["tune", "t.toml", "--out", "o", "-q"])
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0 | 4)));
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.path().join("o/tune.json")).unwrap()).unwrap();
    let names = documented_names();
    let e = &v["best"];
    let mut keys: Vec<&String> = e.as_object().unwrap().keys().collect();
    keys.extend(e["terms"][0].as_object().unwrap().keys());
    keys.extend(e["constraints"][0].as_object().unwrap().keys());
    for k in keys {
        assert!(
            names.contains(k.as_str()),
            "tune.json `{k}` not in docs/columns.md"
        );
        assert!(k != "index", "tune.json names its evaluation `index`");
    }
    assert!(e.get("endpoint_error_q99_m").is_some() && e.get("torque_peak_max_nm").is_some());
    // The objective's metrics and the constraints' bounds are the vocabulary's names, with
    // their units: `q0.99 endpoint_error_max_m`, `torque_peak_nm`, `pressure_peak_kpa`.
    for t in e["terms"].as_array().unwrap() {
        let term = t["term"].as_str().unwrap();
        let metric = term.rsplit(' ').next().unwrap();
        assert!(
            names.contains(metric),
            "tune.json term {term:?} not in docs/columns.md"
        );
        assert!(
            ["_m", "_n", "_nm", "_kpa"]
                .iter()
                .any(|u| metric.ends_with(u)),
            "tune.json term {term:?} without a unit"
        );
    }
    let constraints: Vec<&str> = e["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    for c in &constraints {
        // `robust-stability finger 1`, … are check's conditions, by their names there.
        if !c.contains(' ') {
            assert!(
                names.contains(*c),
                "tune.json constraint {c:?} not in docs/columns.md"
            );
        }
    }
    assert!(constraints.contains(&"torque_peak_nm") && constraints.contains(&"pressure_peak_kpa"));
    assert!(text.contains("metric = \"endpoint_error_max_m\""));
}

/// `[tune]` scenario files of earlier versions, with the metric and bound names without
/// units, still read: the same tune.json as with the unit-suffixed names.
#[test]
fn tune_reads_the_metric_names_without_units_too() {
    let d = tempfile::tempdir().unwrap();
    let body = |metric: &str, torque: &str| {
        format!(
            "[simulation]\nhorizon = 0.5\nsettle_time = 0.25\n\n[tune]\nsolver = \"nelder-mead\"\n\
             evaluations = 1\nsamples = 2\nvalidation_samples = 2\n\n[[tune.parameters]]\n\
             name = \"arm.kp\"\nbounds = [100.0, 1600.0]\n\n[[tune.objective]]\nmetric = \"{metric}\"\n\
             statistic = \"max\"\n\n[tune.constraints]\ncompleted = 0.0\n{torque} = 100.0\n"
        )
    };
    fs::write(
        d.path().join("new.toml"),
        body("endpoint_error_max_m", "torque_peak_nm"),
    )
    .unwrap();
    fs::write(
        d.path().join("old.toml"),
        body("endpoint_error_max", "torque_peak"),
    )
    .unwrap();
    let mut json = Vec::new();
    for f in ["new", "old"] {
        let o = armhand()
            .current_dir(d.path())
            .args(["tune", &format!("{f}.toml"), "--out", f, "-q", "-j", "1"])
            .output()
            .unwrap();
        assert!(
            matches!(o.status.code(), Some(0 | 4)),
            "{f}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let v: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(d.path().join(f).join("tune.json")).unwrap())
                .unwrap();
        json.push(v["best"].clone());
    }
    assert_eq!(json[0], json[1]);
    assert_eq!(json[0]["terms"][0]["term"], "max endpoint_error_max_m");
}

/// The Python package's `OUTCOMES` (the keys of `SweepResult.counts()`, zeros included) is the
/// library's one table of outcome names, in its order.
#[test]
fn the_python_outcome_names_are_the_librarys() {
    let py = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../armhand-py/python/armhand/__init__.py"
    ))
    .unwrap();
    let start = py
        .find("\nOUTCOMES = (\n")
        .expect("OUTCOMES in __init__.py")
        + 13;
    let body = &py[start..start + py[start..].find("\n)").unwrap()];
    let names: Vec<&str> = body
        .lines()
        .map(|l| l.trim().trim_end_matches(',').trim_matches('"'))
        .filter(|l| !l.is_empty())
        .collect();
    let want: Vec<&str> = armhand::OutcomeKind::ALL.iter().map(|k| k.name()).collect();
    assert_eq!(names, want);
}
