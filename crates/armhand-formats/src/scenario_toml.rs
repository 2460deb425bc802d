//! Scenario TOML: text in, a [`ScenarioSpec`] out ([`parse`]), and the commented TOML that
//! `armhand scenario` prints (shipped as `scenarios/paper.toml`) and Python's `to_toml`
//! returns ([`commented_toml`]). Reading a file or standard input is the front end's.

use armhand::scenario::fields::{self as doc, FieldDoc};
use armhand::scenario::uncertainty::Method;
use armhand::scenario::{ScenarioSpec, SineSpec};
use std::fmt::{self, Write as _};

/// Why scenario TOML does not read as a [`ScenarioSpec`]: a TOML syntax error, a field of
/// the wrong type, or an unknown field. Its text is TOML's (line, column, the line itself,
/// what was expected), without a trailing line break.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError(toml::de::Error);

impl ParseError {
    /// TOML's message, without the location and the quoted line.
    pub fn message(&self) -> &str {
        self.0.message()
    }

    /// Where in the text (byte range), when TOML knows.
    pub fn span(&self) -> Option<std::ops::Range<usize>> {
        self.0.span()
    }
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.0.to_string().trim_end())
    }
}

impl std::error::Error for ParseError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.0)
    }
}

/// Parses scenario TOML (unknown fields are errors; absent fields take their defaults). A
/// file without an `[uncertainty]` section declares no set, so the library gives it the
/// paper's set for the fingers it has (`UncertaintySpec::follows_hand`); the set as
/// declared for the file's hand is filled in here, so that what the file means is printed.
pub fn parse(text: &str) -> Result<ScenarioSpec, ParseError> {
    let mut spec = toml::from_str::<ScenarioSpec>(text).map_err(ParseError)?;
    spec.uncertainty = spec.uncertainty.for_fingers(spec.hand.fingers.len());
    Ok(spec)
}

/// A float as TOML writes it: the shortest text that reads back to the same number.
fn num(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

fn arr(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("[{}]", parts.join(", "))
}

fn quote(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

/// Writes `key = value  # comment` lines, aligned.
struct Section<'a> {
    out: &'a mut String,
}

impl Section<'_> {
    fn field(&mut self, key: &str, value: String, doc: &str) {
        // Padded by hand: a formatting width is limited to u16::MAX.
        let line = format!("{key} = {value}");
        let pad = 24usize.saturating_sub(line.chars().count()).max(2);
        let _ = writeln!(self.out, "{line}{:pad$}# {doc}", "");
    }
    /// A field of the table ([`doc::FIELDS`]): its name and its comment.
    fn doc(&mut self, f: &FieldDoc, value: String) {
        self.field(f.name(), value, &f.comment());
    }
    /// An optional field left out: commented out, with `example` as its value.
    fn absent(&mut self, f: &FieldDoc, example: String) {
        self.field(&format!("# {}", f.name()), example, &f.comment_absent());
    }
    fn sine(&mut self, s: &SineSpec, [bias, amplitude, frequency]: [&FieldDoc; 3]) {
        self.doc(bias, num(s.bias));
        self.doc(amplitude, num(s.amplitude));
        self.doc(frequency, num(s.frequency));
    }
}

/// The scenario as a commented TOML file that [`parse`] reads back to the same spec.
pub fn commented_toml(s: &ScenarioSpec) -> String {
    let mut out = String::new();
    out.push_str(
        "# armhand scenario. Units: SI, pressure in kPa, angles in rad.\n\
         # Every field may be left out: it then takes the value shown here, the reference\n\
         # scenario (the paper's numbers where it gives them, the project's choices elsewhere;\n\
         # see README). Unknown fields are errors. Without an [uncertainty] section, the paper's\n\
         # uncertainty set is declared for the fingers the file has.\n\n",
    );
    let mut w = Section { out: &mut out };
    w.doc(&doc::NAME, quote(&s.name));

    w.out
        .push_str("\n# The two-link arm, M(θ) θ̈ + H(θ̇, θ) = τ + τ_d (paper eqs. 1-2).\n[arm]\n");
    let a = &s.arm;
    w.doc(&doc::ARM_L1, num(a.l1));
    w.doc(&doc::ARM_L2, num(a.l2));
    w.doc(&doc::ARM_Z, arr(&a.z));
    w.doc(&doc::ARM_DELTA, arr(&a.delta));
    w.doc(&doc::ARM_KP, num(a.kp));
    w.doc(&doc::ARM_KD, num(a.kd));
    w.doc(&doc::ARM_KI, num(a.ki));
    w.out.push_str("\n# Disturbance torque on both joints: bias + amplitude sin(2π frequency t).\n[arm.disturbance]\n");
    w.sine(
        &a.disturbance,
        [
            &doc::ARM_DISTURBANCE_BIAS,
            &doc::ARM_DISTURBANCE_AMPLITUDE,
            &doc::ARM_DISTURBANCE_FREQUENCY,
        ],
    );
    w.out.push_str(
        "\n# The factorization `armhand check` analyses: the part A_in(y) = kp y + kd ẏ + ki ∫y of A1\n\
         # moved inside the plant (τ = u − A_in(θ)); the controller and the closed loop are the\n\
         # same for every choice. 0, 0, 0 is the paper's (N1 = I, D1 = inverse dynamics);\n\
         # arm.kp, arm.kd, 0 the prestabilised one (no certificate: docs/check.md); the default keeps\n\
         # 0.8 arm.ki inside, the one check certifies; arm.kp, arm.kd, arm.ki leaves A′ = 0 (Q ≡ 0).\n\
         [arm.factorization]\n",
    );
    let f = &a.factorization;
    w.doc(&doc::FACTORIZATION_KP, num(f.kp));
    w.doc(&doc::FACTORIZATION_KD, num(f.kd));
    w.doc(&doc::FACTORIZATION_KI, num(f.ki));
    w.out.push_str(
        "\n# The region on which `armhand check` certifies the inner loop: every trajectory it\n\
         # speaks of keeps θ2 in theta2, |θ̇_i| ≤ omega and |θ̈_i| ≤ alpha (proved by the bound for\n\
         # the nominal run, checked by simulation for every trajectory it evaluates).\n\
         [arm.region]\n",
    );
    let r = &a.region;
    w.doc(&doc::REGION_THETA2, arr(&r.theta2));
    w.doc(&doc::REGION_OMEGA, num(r.omega));
    w.doc(&doc::REGION_ALPHA, num(r.alpha));

    let p = &s.path;
    w.out.push_str(
        "\n# Endpoint path y = scale (tanh(steepness (centre − x) + phase) + 1), x from x_start to\n\
         # x_end along the quintic time law s(t / t_move) = 10τ³ − 15τ⁴ + 6τ⁵.\n[path]\n",
    );
    w.doc(&doc::PATH_SCALE, num(p.scale));
    w.doc(&doc::PATH_STEEPNESS, num(p.steepness));
    w.doc(&doc::PATH_CENTRE, num(p.centre));
    w.doc(&doc::PATH_PHASE, num(p.phase));
    w.doc(&doc::PATH_X_START, num(p.x_start));
    w.doc(&doc::PATH_X_END, num(p.x_end));
    w.doc(&doc::PATH_T_MOVE, num(p.t_move));

    let m = &s.simulation;
    w.out.push_str(
        "\n# Output grid, sample periods and the arm's integrator. Samples are recorded at\n\
         # t_k = k step; the hand's controller runs every hand_period, a digital arm law (when\n\
         # arm_period is given) every arm_period, both whole multiples of step. The continuous\n\
         # arm is integrated by dopri5 (error-controlled, read on the grid by dense output) or\n\
         # rk4 (fixed step = step, the original integrator).\n[simulation]\n",
    );
    w.doc(&doc::SIM_STEP, num(m.step));
    w.doc(&doc::SIM_HORIZON, num(m.horizon));
    w.doc(&doc::SIM_SETTLE_TIME, num(m.settle_time));
    match m.hand_period {
        Some(v) => w.doc(&doc::SIM_HAND_PERIOD, num(v)),
        None => w.absent(&doc::SIM_HAND_PERIOD, num(m.step)),
    }
    match m.arm_period {
        Some(v) => w.doc(&doc::SIM_ARM_PERIOD, num(v)),
        None => w.absent(&doc::SIM_ARM_PERIOD, num(0.002)),
    }
    w.doc(&doc::SIM_METHOD, quote(m.method.name()));
    w.doc(&doc::SIM_RTOL, num(m.rtol));
    w.doc(&doc::SIM_ATOL, num(m.atol));
    w.doc(&doc::SIM_MAX_STEP, num(m.max_step));
    w.doc(&doc::SIM_MIN_STEP, num(m.min_step));
    w.doc(&doc::SIM_MAX_REJECTIONS, m.max_rejections.to_string());

    let h = &s.hand;
    w.out
        .push_str("\n# The micro-hand's force loops (paper eqs. 5-20).\n[hand]\n");
    w.doc(&doc::HAND_BETA, num(h.beta));
    w.doc(
        &doc::HAND_BRANCH,
        quote(match h.branch {
            armhand::rcf::hand::BranchRule::Positive => "positive",
            armhand::rcf::hand::BranchRule::Negative => "negative",
            armhand::rcf::hand::BranchRule::SignOfError => "sign-of-error",
        }),
    );
    w.out.push_str("\n# Pressure disturbance at the actuator: bias + amplitude sin(2π frequency t).\n[hand.disturbance]\n");
    w.sine(
        &h.disturbance,
        [
            &doc::HAND_DISTURBANCE_BIAS,
            &doc::HAND_DISTURBANCE_AMPLITUDE,
            &doc::HAND_DISTURBANCE_FREQUENCY,
        ],
    );
    let r = &h.reference;
    w.out.push_str(
        "\n# Force reference, every finger: preload + (peak − preload)(s((t − rise_start)/rise_time)\n\
         # − s((t − fall_start)/fall_time)), s the quintic clamped to [0, 1].\n[hand.reference]\n",
    );
    w.doc(&doc::REFERENCE_PRELOAD, num(r.preload));
    w.doc(&doc::REFERENCE_PEAK, num(r.peak));
    w.doc(&doc::REFERENCE_RISE_START, num(r.rise_start));
    w.doc(&doc::REFERENCE_RISE_TIME, num(r.rise_time));
    w.doc(&doc::REFERENCE_FALL_START, num(r.fall_start));
    w.doc(&doc::REFERENCE_FALL_TIME, num(r.fall_time));
    for f in &h.fingers {
        w.out.push_str("\n# A finger: force = a v, a = gains[0] for pressure v ≥ 0, gains[1] for v < 0 (eq. 5).\n[[hand.fingers]]\n");
        w.doc(&doc::FINGER_NAME, quote(&f.name));
        w.doc(&doc::FINGER_GAINS, arr(&f.gains));
        w.doc(&doc::FINGER_DELTA, arr(&f.delta));
        if let Some(hy) = &f.hysteresis {
            w.out.push_str(
                "# The true finger's hysteresis (the controller's model stays eq. 5): force =\n\
                 # a v + width_scale Σ weights[i] F_i[v], F_i the play (backlash) of half-width\n\
                 # thresholds[i] (docs/hysteresis.md).\n[hand.fingers.hysteresis]\n",
            );
            w.doc(&doc::HYSTERESIS_THRESHOLDS, arr(&hy.thresholds));
            w.doc(&doc::HYSTERESIS_WEIGHTS, arr(&hy.weights));
            if let Some(z) = &hy.initial {
                w.doc(&doc::HYSTERESIS_INITIAL, arr(z));
            }
            w.doc(&doc::HYSTERESIS_WIDTH_SCALE, num(hy.width_scale));
        }
    }

    let l = &s.limits;
    w.out
        .push_str("\n# A run whose state passes these is reported as diverged.\n[limits]\n");
    w.doc(&doc::LIMITS_MAX_JOINT_SPEED, num(l.max_joint_speed));
    w.doc(&doc::LIMITS_MAX_FORCE, num(l.max_force));
    w.doc(&doc::LIMITS_MAX_PRESSURE, num(l.max_pressure));

    let u = &s.uncertainty;
    w.out.push_str(
        "\n# The declared uncertainty set: what `check` bounds over and `sweep` samples. A value\n\
         # replaces the field's value (arm.delta[i] is the true δ_i itself). Per parameter, one of\n\
         # interval = [lo, hi] (uniform), normal = { mean, std, min, max }, values = [...].\n\
         # Names: arm.delta[i], hand.fingers[i].delta[b] (b = 0 positive, 1 negative branch),\n\
         # hand.fingers[i].hysteresis.width_scale,\n\
         # arm.disturbance.bias/amplitude, hand.disturbance.bias/amplitude, arm.kp/kd/ki, hand.beta.\n\
         [uncertainty]\n",
    );
    w.doc(
        &doc::UNCERTAINTY_METHOD,
        quote(match u.method {
            Method::MonteCarlo => "monte-carlo",
            Method::LatinHypercube => "latin-hypercube",
            Method::Corners => "corners",
            Method::Grid => "grid",
        }),
    );
    w.doc(&doc::UNCERTAINTY_LEVELS, u.levels.to_string());
    w.out.push_str("parameters = [\n");
    for p in &u.parameters {
        let mut item = format!("  {{ name = {}", quote(&p.name));
        if let Some(i) = p.interval {
            let _ = write!(item, ", interval = {}", arr(&i));
        }
        if let Some(n) = p.normal {
            let _ = write!(
                item,
                ", normal = {{ mean = {}, std = {}, min = {}, max = {} }}",
                num(n.mean),
                num(n.std),
                num(n.min),
                num(n.max)
            );
        }
        if let Some(v) = &p.values {
            let _ = write!(item, ", values = {}", arr(v));
        }
        item.push_str(" },");
        w.out.push_str(&item);
        w.out.push('\n');
    }
    w.out.push_str("]\n");
    if let Some(t) = &s.tune {
        out.push_str(&tune_toml(t));
    }
    out
}

/// The `[tune]` section (what `armhand tune` may change, what it minimises, the
/// constraints) as TOML, after a comment line.
fn tune_toml(t: &armhand::analysis::tune::TuneSpec) -> String {
    #[derive(serde::Serialize)]
    struct Wrap<'a> {
        tune: &'a armhand::analysis::tune::TuneSpec,
    }
    let mut s = String::from(
        "\n# What `armhand tune` may change, what it minimises, and the constraints.\n",
    );
    // A validated `TuneSpec` is plain numbers, strings and lists, which TOML always writes;
    // the fallback keeps this total rather than panicking.
    match toml::to_string(&Wrap { tune: t }) {
        Ok(text) => s.push_str(&text),
        Err(e) => s.push_str(&format!("# the [tune] section could not be written: {e}\n")),
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use armhand::scenario::Scenario;

    /// Every field is written: a spec whose every number differs from the default reads back
    /// identical, as a TOML tree and as a spec.
    #[test]
    fn commented_toml_round_trips_every_field() {
        let mut s = ScenarioSpec {
            name: "other \"quoted\"".into(),
            ..Default::default()
        };
        s.arm.l1 = 0.31;
        s.arm.l2 = 0.33;
        s.arm.z = [0.5, 0.1, 0.2];
        s.arm.delta = [0.1, -0.1, 0.2];
        s.arm.kp = 401.0;
        s.arm.kd = 41.0;
        s.arm.ki = 2001.0;
        s.arm.disturbance = SineSpec {
            bias: 0.4,
            amplitude: 0.06,
            frequency: 49.0,
        };
        s.path.scale = 0.26;
        s.path.steepness = 21.0;
        s.path.centre = 0.31;
        s.path.phase = 0.71;
        s.path.x_start = 0.01;
        s.path.x_end = 0.59;
        s.path.t_move = 7.5;
        s.simulation.step = 2e-3;
        s.simulation.horizon = 10.0;
        s.simulation.settle_time = 1.5;
        s.hand.beta = 2.6;
        s.hand.branch = armhand::rcf::hand::BranchRule::SignOfError;
        s.hand.disturbance = SineSpec {
            bias: 0.03,
            amplitude: 0.01,
            frequency: 2.0,
        };
        s.hand.reference.preload = 0.06;
        s.hand.reference.peak = 0.5;
        s.hand.reference.rise_start = 8.0;
        s.hand.reference.rise_time = 0.5;
        s.hand.reference.fall_start = 9.5;
        s.hand.reference.fall_time = 0.7;
        s.hand.fingers.truncate(2);
        s.hand.fingers[1].delta = [0.01, -0.001];
        s.hand.fingers[0].hysteresis = Some(armhand::scenario::HysteresisSpec {
            thresholds: vec![0.0, 0.5, 1.25],
            weights: vec![0.01, -0.002, 0.003],
            initial: Some(vec![0.0, 0.25, -0.5]),
            width_scale: 0.75,
        });
        s.limits.max_joint_speed = 50.0;
        s.limits.max_force = 10.0;
        s.limits.max_pressure = 500.0;
        s.uncertainty.method = Method::LatinHypercube;
        s.uncertainty.levels = 4;
        s.uncertainty.parameters.truncate(4);
        s.uncertainty.parameters[1].interval = None;
        s.uncertainty.parameters[1].normal = Some(armhand::scenario::uncertainty::NormalSpec {
            mean: 0.1,
            std: 0.2,
            min: -0.4,
            max: 0.45,
        });
        s.uncertainty.parameters[2].interval = None;
        s.uncertainty.parameters[2].values = Some(vec![-0.1, 0.0, 0.25]);
        // Edited parameters are a declared set, as the file will be.
        s.uncertainty = s.uncertainty.for_fingers(s.hand.fingers.len());
        let text = commented_toml(&s);
        let tree: toml::Value = toml::from_str(&text).unwrap();
        assert_eq!(tree, toml::Value::try_from(&s).unwrap());
        assert_eq!(parse(&text).unwrap(), s);
    }

    /// The `[tune]` section is kept: `armhand scenario`, `tuned.toml`, `worst.toml` and
    /// Python's `to_toml` write it, and it reads back identical.
    #[test]
    fn commented_toml_keeps_the_tune_section() {
        let text = include_str!("../../../scenarios/tune-paper.toml");
        let s = parse(text).unwrap();
        assert!(s.tune.is_some());
        let written = commented_toml(&s);
        assert!(written.contains("\n[tune]\n"), "{written}");
        assert_eq!(parse(&written).unwrap(), s);
        let tree: toml::Value = toml::from_str(&written).unwrap();
        assert_eq!(tree, toml::Value::try_from(&s).unwrap());
        // Without one, none is written.
        assert!(!commented_toml(&ScenarioSpec::default()).contains("[tune"));
    }

    #[test]
    fn without_an_uncertainty_section_the_papers_set_follows_the_fingers() {
        let one = "[[hand.fingers]]\nname = \"f\"\ngains = [0.05, -0.03]\ndelta = [0.01, 0.0]\n";
        let spec = parse(one).unwrap();
        assert_eq!(spec.uncertainty.parameters.len(), 3 + 2);
        assert!(Scenario::resolve(spec).is_ok());
        // a declared section is kept as written
        let spec = parse("[uncertainty]\nparameters = []\n").unwrap();
        assert!(spec.uncertainty.parameters.is_empty());
    }

    #[test]
    fn unknown_field_is_named() {
        let e = parse("[arm]\nlength = 1.0\n").unwrap_err();
        assert!(e.message().contains("length"), "{e}");
        // The text is TOML's, its trailing line break dropped.
        assert!(!e.to_string().ends_with('\n'), "{e:?}");
        assert!(e.span().is_some());
    }
}
