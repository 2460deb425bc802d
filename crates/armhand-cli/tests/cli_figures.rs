//! Every figure the tool writes, read back as a reviewer reads it: from the SVG each command
//! writes (`run`'s fig5/fig6, `sweep`, `compare` and `compare --sweep`, `tune` feasible and
//! infeasible, `identify`), the tick labels of every axis are distinct, every tick label reads
//! as a number, and the axes carry their descriptions with units.
//!
//! Tick labels are told apart from other text by their content (digits, a sign, a decimal
//! point, `×10` and superscripts only). Plotters writes an x axis's labels centred at one
//! height and a y axis's right-aligned (left axis) or left-aligned (right axis) at one
//! abscissa; panels side by side share the height, so the labels of one height are split
//! into axes where their value stops increasing from left to right. Two equal neighbours
//! (`2, 2`) are a duplicate in either case.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn armhand(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_armhand"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn ok(dir: &Path, args: &[&str]) {
    let o = armhand(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// One `<text>` of an SVG: position, anchor, rotation and content.
#[derive(Debug, Clone)]
struct Text {
    x: i64,
    y: i64,
    anchor: String,
    rotated: bool,
    text: String,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(tag[start..end].to_string())
}

/// Every text element of a plotters SVG.
fn texts(svg: &str) -> Vec<Text> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find("<text") {
        rest = &rest[i..];
        let close = rest.find('>').unwrap();
        let tag = &rest[..close];
        let end = rest.find("</text>").unwrap();
        let text = rest[close + 1..end].trim().to_string();
        let num = |n: &str| {
            attr(tag, n)
                .and_then(|v| v.parse::<f64>().ok())
                .unwrap_or(0.0)
                .round() as i64
        };
        out.push(Text {
            x: num("x"),
            y: num("y"),
            anchor: attr(tag, "text-anchor").unwrap_or_default(),
            rotated: tag.contains("rotate("),
            text: text
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&amp;", "&"),
        });
        rest = &rest[end..];
    }
    out
}

/// Whether a text is a tick label: a number as the figures write it.
fn is_tick(s: &str) -> bool {
    !s.is_empty()
        && s.chars().any(|c| c.is_ascii_digit())
        && s.chars()
            .all(|c| c.is_ascii_digit() || ".−-×⁰¹²³⁴⁵⁶⁷⁸⁹⁻".contains(c))
}

/// The value of a tick label (`−1.5`, `2×10⁻⁴`, `10⁻³`).
fn value(s: &str) -> f64 {
    let s = s.replace('−', "-");
    let sup = |e: &str| -> i32 {
        let digits: String = e
            .chars()
            .map(|c| match c {
                '⁻' => '-',
                c => "⁰¹²³⁴⁵⁶⁷⁸⁹"
                    .chars()
                    .position(|d| d == c)
                    .map(|d| char::from_digit(d as u32, 10).unwrap())
                    .unwrap_or_else(|| panic!("{s:?} is not a tick label")),
            })
            .collect();
        digits.parse().unwrap()
    };
    if let Some((m, e)) = s.split_once("×10") {
        m.parse::<f64>().unwrap() * 10f64.powi(sup(e))
    } else if let Some(e) = s
        .strip_prefix("10")
        .filter(|e| e.starts_with(['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹', '⁻']))
    {
        10f64.powi(sup(e))
    } else {
        s.parse::<f64>()
            .unwrap_or_else(|_| panic!("{s:?} is not a number"))
    }
}

/// The axes of an SVG's tick labels, each as its labels in drawing order: an x axis's from
/// left to right, a y axis's from bottom to top.
fn axes(svg: &str) -> Vec<Vec<String>> {
    let mut groups: BTreeMap<(String, i64), Vec<Text>> = BTreeMap::new();
    for t in texts(svg)
        .into_iter()
        .filter(|t| !t.rotated && is_tick(&t.text))
    {
        let key = if t.anchor == "middle" {
            ("x".to_string(), t.y)
        } else {
            (format!("y-{}", t.anchor), t.x)
        };
        groups.entry(key).or_default().push(t);
    }
    let mut out = Vec::new();
    for ((kind, _), mut g) in groups {
        if kind == "x" {
            g.sort_by_key(|t| t.x);
        } else {
            g.sort_by_key(|t| -t.y);
        }
        // Panels side by side share a label height (x) or abscissa (y, stacked panels):
        // a new axis starts where the values stop increasing.
        let mut axis: Vec<String> = Vec::new();
        let mut last = f64::NEG_INFINITY;
        for t in g {
            let v = value(&t.text);
            if v < last && !axis.is_empty() {
                out.push(std::mem::take(&mut axis));
            }
            last = v;
            axis.push(t.text);
        }
        out.push(axis);
    }
    out
}

/// Checks every axis of `file`'s SVG (at least `min_axes` of them, each with two labelled
/// ticks or more) and that it holds each of `descriptions`.
fn check_figure(file: &Path, min_axes: usize, descriptions: &[&str]) -> String {
    let svg = fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let axes = axes(&svg);
    // Every axis that has ticks is found (a parser that found none would pass anything).
    assert!(
        axes.len() >= min_axes,
        "{}: {} axes with tick labels, {min_axes} expected: {axes:?}",
        file.display(),
        axes.len()
    );
    assert!(
        axes.iter().all(|a| a.len() >= 2),
        "{}: {axes:?}",
        file.display()
    );
    for a in &axes {
        for w in a.windows(2) {
            assert!(
                w[0] != w[1] && value(&w[0]) != value(&w[1]),
                "{}: duplicated tick labels {w:?} on an axis {a:?}",
                file.display()
            );
        }
    }
    let all: Vec<String> = texts(&svg).into_iter().map(|t| t.text).collect();
    for d in descriptions {
        assert!(
            all.iter().any(|t| t.contains(d)),
            "{}: no text contains {d:?}",
            file.display()
        );
    }
    svg
}

#[test]
fn the_parser_finds_a_duplicated_label() {
    let svg = r#"<svg><text x="10" y="500" dy="0.76em" text-anchor="middle">
0×10⁻⁴
</text><text x="60" y="500" text-anchor="middle">
1
</text><text x="110" y="500" text-anchor="middle">
2
</text><text x="160" y="500" text-anchor="middle">
2
</text><text x="210" y="500" text-anchor="middle">
2×10⁻⁴
</text><text x="5" y="400" text-anchor="end">
0.5
</text><text x="5" y="300" text-anchor="end">
1.0
</text></svg>"#;
    let a = axes(svg);
    // The old sweep panels' labels, as the issue found them, do not pass as one axis.
    let dup = a.iter().any(|a| a.windows(2).any(|w| w[0] == w[1]));
    let split = a.len() > 2;
    assert!(dup || split, "{a:?}");
    assert_eq!(value("2×10⁻⁴"), 2e-4);
    assert_eq!(value("10⁻³"), 1e-3);
    assert_eq!(value("−1.5"), -1.5);
}

#[test]
fn every_figure_has_distinct_labelled_ticks_and_described_axes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(d, &["run", "--out", "r", "-q"]);
    ok(
        d,
        &[
            "sweep",
            "--samples",
            "40",
            "--seed",
            "7",
            "-j",
            "1",
            "--out",
            "s",
            "-q",
        ],
    );
    ok(d, &["compare", "--out", "c", "-q"]);
    ok(
        d,
        &[
            "compare",
            "--sweep",
            "--samples",
            "6",
            "-j",
            "1",
            "--out",
            "cs",
            "-q",
        ],
    );

    check_figure(
        &d.join("r/fig5.svg"),
        6,
        &[
            "x (m)",
            "y (m)",
            "t (s)",
            "torque (N·m)",
            "endpoint error (m)",
        ],
    );
    let fig6 = check_figure(
        &d.join("r/fig6.svg"),
        11,
        &[
            "force (N)",
            "pressure (kPa)",
            "t (s)",
            "|Fᵢ − r₂| (N, log)",
            "reference r₂",
            "force error of each finger",
        ],
    );
    assert!(!fig6.contains("F_ref"), "fig6 names the reference F_ref");
    check_figure(
        &d.join("s/sweep.svg"),
        22,
        &[
            "endpoint error max (m)",
            "completed runs",
            "arm.delta[0] (dimensionless)",
            "hand.fingers[0].delta[0] (N/kPa)",
            "settled force error (N)",
        ],
    );
    let compare = check_figure(
        &d.join("c/compare.svg"),
        4,
        &["‖p − p_d‖ (m)", "max |Fᵢ − r₂| (N)", "t (s)"],
    );
    // One colour per controller: the two panels' legends share none (the paper's design,
    // blue in both, aside).
    assert!(compare.contains("RRCF, no pressure disturbance"));
    check_figure(
        &d.join("cs/compare.svg"),
        4,
        &["max ‖p − p_d‖ (m)", "fraction of completed samples"],
    );

    // A tune, feasible and infeasible (a torque bound no design meets).
    let text = fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/tune-paper.toml"
    ))
    .unwrap();
    let shrunk = |torque: Option<&str>| -> String {
        let mut s = String::new();
        for line in text.lines() {
            let key = line.split('=').next().unwrap_or("").trim();
            let l = match key {
                "[tune]" => "[simulation]\nhorizon = 2.0\nsettle_time = 1.0\n\n[tune]".into(),
                "evaluations" => "evaluations = 16".into(),
                "samples" => "samples = 4".into(),
                "particles" => "particles = 8".into(),
                "validation_samples" => "validation_samples = 4".into(),
                "torque_peak_nm" => match torque {
                    Some(t) => format!("torque_peak_nm = {t}"),
                    None => line.to_string(),
                },
                _ => line.to_string(),
            };
            s.push_str(&l);
            s.push('\n');
        }
        s
    };
    fs::write(d.join("t.toml"), shrunk(None)).unwrap();
    fs::write(d.join("inf.toml"), shrunk(Some("0.001"))).unwrap();
    let o = armhand(d, &["tune", "t.toml", "--out", "t", "-q", "-j", "1"]);
    assert!(matches!(o.status.code(), Some(0 | 4)), "{o:?}");
    check_figure(
        &d.join("t/tune.svg"),
        12,
        &[
            "objective J (dimensionless, log)",
            "evaluation",
            "arm.kp (N·m/rad)",
            "arm.kd (N·m·s/rad)",
            "hand.beta (dimensionless)",
            "(N·m, log)",
            "99 % endpoint error max (m, log)",
        ],
    );
    let o = armhand(d, &["tune", "inf.toml", "--out", "i", "-q", "-j", "1"]);
    assert_eq!(o.status.code(), Some(4), "{o:?}");
    let svg = check_figure(&d.join("i/tune.svg"), 9, &["no feasible candidate"]);
    // Says why: the torque bound fails.
    assert!(svg.contains("torque_peak_nm fails in"), "no reason drawn");
    // Evaluation numbers are whole numbers.
    for t in texts(&svg) {
        if is_tick(&t.text) && t.anchor == "middle" && !t.rotated {
            let v = value(&t.text);
            assert!(v.fract() == 0.0 && !t.text.contains('.'), "{:?}", t.text);
        }
    }

    // identify, on synthetic data.
    ok(d, &["synth", "--out", "data.csv"]);
    let o = armhand(d, &["identify", "data.csv", "--out", "id", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let id = fs::read_dir(d.join("id"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "svg"))
        .expect("identify writes an SVG");
    check_figure(&id, 12, &["(kPa)", "(N)"]);
}
