//! The command line's conventions, as users of ripgrep, fd or cargo expect them: shell
//! completions, man pages, `-j`, `--version` on every subcommand, no progress bar off a terminal.

use assert_cmd::Command;
use std::fs;

fn armhand() -> Command {
    Command::cargo_bin("armhand").unwrap()
}

const SUBCOMMANDS: [&str; 10] = [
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
