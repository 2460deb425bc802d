//! The scenario's declared uncertainty set: which parameters are uncertain, and how.
//!
//! Each uncertain parameter names a scenario field ([`ParamId`]) and gives its values as an
//! interval (uniform), a normal with bounds, or a list. The set is what `check` bounds over
//! and what a sweep samples; a value *replaces* the field's value (for `arm.delta[0]` it is
//! the true `δ1` itself, not an increment). The default declares the paper's set: each `Z`
//! within ±50 % of its model value and each finger gain within ±0.02 N/kPa of its model value.

use crate::error::FieldError;
use serde::{Deserialize, Serialize};

/// Most values per parameter of a grid (each is checked against the scenario's bounds
/// before the sweep starts).
pub const MAX_LEVELS: usize = 10_000;

/// A scenario field that may be declared uncertain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamId {
    /// `arm.delta[i]`: the true arm's `δ_i`, dimensionless.
    ArmDelta(usize),
    /// `hand.fingers[i].delta[b]`: finger `i`'s gain deviation `Δ` on branch `b` (0 positive,
    /// 1 negative), N/kPa.
    FingerDelta {
        /// finger index (0-based).
        finger: usize,
        /// branch index: 0 positive, 1 negative.
        branch: usize,
    },
    /// `hand.fingers[i].hysteresis.width_scale`: the scale `ς` of finger `i`'s hysteresis
    /// weights, dimensionless (the finger must declare `[hand.fingers.hysteresis]`).
    FingerHysteresisScale {
        /// finger index (0-based).
        finger: usize,
    },
    /// `arm.disturbance.bias`, N·m.
    ArmDisturbanceBias,
    /// `arm.disturbance.amplitude`, N·m.
    ArmDisturbanceAmplitude,
    /// `hand.disturbance.bias`, kPa.
    HandDisturbanceBias,
    /// `hand.disturbance.amplitude`, kPa.
    HandDisturbanceAmplitude,
    /// `arm.kp`, N·m/rad.
    ArmKp,
    /// `arm.kd`, N·m·s/rad.
    ArmKd,
    /// `arm.ki`, N·m/(rad·s).
    ArmKi,
    /// `hand.beta`, dimensionless.
    HandBeta,
    /// `simulation.arm_period`, s: the digital arm law's sample period, set to the nearest
    /// whole multiple of `simulation.step` (at least one step).
    ArmPeriod,
}

/// The names that can be declared uncertain (with `i`, `b` indices).
pub const PARAMETER_NAMES: &str = "arm.delta[i] (i = 0, 1, 2), hand.fingers[i].delta[b] (b = 0 positive, 1 negative), \
hand.fingers[i].hysteresis.width_scale, \
arm.disturbance.bias, arm.disturbance.amplitude, hand.disturbance.bias, hand.disturbance.amplitude, \
arm.kp, arm.kd, arm.ki, hand.beta, simulation.arm_period";

fn index_of(s: &str, prefix: &str) -> Option<(usize, String)> {
    let rest = s.strip_prefix(prefix)?;
    let close = rest.find(']')?;
    let i = rest[..close].parse().ok()?;
    Some((i, rest[close + 1..].to_string()))
}

impl ParamId {
    /// Parses a field name such as `arm.delta[0]` or `hand.fingers[2].delta[1]`.
    pub fn parse(name: &str) -> Option<ParamId> {
        Some(match name {
            "arm.disturbance.bias" => ParamId::ArmDisturbanceBias,
            "arm.disturbance.amplitude" => ParamId::ArmDisturbanceAmplitude,
            "hand.disturbance.bias" => ParamId::HandDisturbanceBias,
            "hand.disturbance.amplitude" => ParamId::HandDisturbanceAmplitude,
            "arm.kp" => ParamId::ArmKp,
            "arm.kd" => ParamId::ArmKd,
            "arm.ki" => ParamId::ArmKi,
            "hand.beta" => ParamId::HandBeta,
            "simulation.arm_period" => ParamId::ArmPeriod,
            _ => {
                if let Some((i, rest)) = index_of(name, "arm.delta[") {
                    if rest.is_empty() && i < 3 {
                        return Some(ParamId::ArmDelta(i));
                    }
                    return None;
                }
                let (finger, rest) = index_of(name, "hand.fingers[")?;
                if rest == ".hysteresis.width_scale" {
                    return Some(ParamId::FingerHysteresisScale { finger });
                }
                let (branch, rest) = index_of(&rest, ".delta[")?;
                if !rest.is_empty() || branch > 1 {
                    return None;
                }
                ParamId::FingerDelta { finger, branch }
            }
        })
    }

    /// The field's name, as [`ParamId::parse`] reads it.
    pub fn name(&self) -> String {
        match self {
            ParamId::ArmDelta(i) => format!("arm.delta[{i}]"),
            ParamId::FingerDelta { finger, branch } => {
                format!("hand.fingers[{finger}].delta[{branch}]")
            }
            ParamId::FingerHysteresisScale { finger } => {
                format!("hand.fingers[{finger}].hysteresis.width_scale")
            }
            ParamId::ArmDisturbanceBias => "arm.disturbance.bias".into(),
            ParamId::ArmDisturbanceAmplitude => "arm.disturbance.amplitude".into(),
            ParamId::HandDisturbanceBias => "hand.disturbance.bias".into(),
            ParamId::HandDisturbanceAmplitude => "hand.disturbance.amplitude".into(),
            ParamId::ArmKp => "arm.kp".into(),
            ParamId::ArmKd => "arm.kd".into(),
            ParamId::ArmKi => "arm.ki".into(),
            ParamId::HandBeta => "hand.beta".into(),
            ParamId::ArmPeriod => "simulation.arm_period".into(),
        }
    }

    /// The field's unit, as figures and tables print it (`""` for a dimensionless field:
    /// the arm's `δ_i` and `β`).
    pub fn unit(&self) -> &'static str {
        match self {
            ParamId::ArmDelta(_) | ParamId::HandBeta | ParamId::FingerHysteresisScale { .. } => "",
            ParamId::FingerDelta { .. } => "N/kPa",
            ParamId::ArmDisturbanceBias | ParamId::ArmDisturbanceAmplitude => "N·m",
            ParamId::HandDisturbanceBias | ParamId::HandDisturbanceAmplitude => "kPa",
            ParamId::ArmKp => "N·m/rad",
            ParamId::ArmKd => "N·m·s/rad",
            ParamId::ArmKi => "N·m/(rad·s)",
            ParamId::ArmPeriod => "s",
        }
    }

    /// The field's name with its unit in parentheses (`arm.kp (N·m/rad)`), or marked
    /// dimensionless (`arm.delta[0] (dimensionless)`): an axis description.
    pub fn name_with_unit(&self) -> String {
        match self.unit() {
            "" => format!("{} (dimensionless)", self.name()),
            u => format!("{} ({u})", self.name()),
        }
    }
}

/// A normal distribution truncated to `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalSpec {
    /// Mean (the field's unit).
    pub mean: f64,
    /// Standard deviation (the field's unit), > 0.
    pub std: f64,
    /// Lower bound (the field's unit).
    pub min: f64,
    /// Upper bound (the field's unit), > `min`.
    pub max: f64,
}

/// How one uncertain parameter's values are given.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on `[lo, hi]`.
    Interval(f64, f64),
    /// Truncated normal.
    Normal(NormalSpec),
    /// One of a list of values, each equally likely.
    Values(Vec<f64>),
}

impl Distribution {
    /// The smallest and largest value it can give.
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Distribution::Interval(lo, hi) => (*lo, *hi),
            Distribution::Normal(n) => (n.min, n.max),
            Distribution::Values(v) => (
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            ),
        }
    }
}

/// One uncertain parameter as written in a scenario file: a `name` and exactly one of
/// `interval`, `normal`, `values`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertainParameter {
    /// The field, e.g. `arm.delta[0]`; see [`PARAMETER_NAMES`].
    pub name: String,
    /// Uniform on `[lo, hi]` (the field's unit).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "crate::scenario::exact::opt_array"
    )]
    pub interval: Option<[f64; 2]>,
    /// A normal with bounds (the field's unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<NormalSpec>,
    /// A list of values (the field's unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

impl UncertainParameter {
    /// Uniform on `[lo, hi]`.
    pub fn interval(name: impl Into<String>, lo: f64, hi: f64) -> Self {
        UncertainParameter {
            name: name.into(),
            interval: Some([lo, hi]),
            normal: None,
            values: None,
        }
    }
}

/// How a sweep samples the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Independent draws, seeded.
    #[default]
    MonteCarlo,
    /// Latin hypercube, seeded.
    LatinHypercube,
    /// The corners of the box of bounds (2^d samples).
    Corners,
    /// A full grid with `levels` values per parameter.
    Grid,
}

impl Method {
    /// The name as a scenario file writes it.
    pub fn name(self) -> &'static str {
        match self {
            Method::MonteCarlo => "monte-carlo",
            Method::LatinHypercube => "latin-hypercube",
            Method::Corners => "corners",
            Method::Grid => "grid",
        }
    }
}

/// The `[uncertainty]` part of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintySpec {
    #[doc = crate::scenario::fields::field_doc!(UNCERTAINTY_METHOD)]
    pub method: Method,
    #[doc = crate::scenario::fields::field_doc!(UNCERTAINTY_LEVELS)]
    pub levels: usize,
    /// The uncertain parameters.
    pub parameters: Vec<UncertainParameter>,
    /// `true` when no set was declared (the default, and a scenario file without an
    /// `[uncertainty]` section): while `parameters` is left as the default has it, the set
    /// is the paper's for the fingers the hand has when the scenario is resolved
    /// ([`UncertaintySpec::for_fingers`]); edited parameters count as declared. Never read
    /// from or written to a file.
    #[serde(skip, default)]
    pub follows_hand: bool,
}

impl Default for UncertaintySpec {
    /// No declared set: the paper's set for the fingers the hand has (`parameters` holds it
    /// for the paper's three fingers until the scenario is resolved).
    fn default() -> Self {
        UncertaintySpec {
            follows_hand: true,
            ..UncertaintySpec::paper(3)
        }
    }
}

impl UncertaintySpec {
    /// The declared set for a hand of `fingers` fingers: this one if it was declared (or its
    /// parameters edited), else (`follows_hand`) the paper's set for those fingers, with this
    /// `method` and `levels`.
    /// [`crate::scenario::Scenario::resolve`] applies it, so removing a finger from a
    /// default spec and resolving it works.
    pub fn for_fingers(&self, fingers: usize) -> UncertaintySpec {
        if !self.follows_hand || self.parameters != UncertaintySpec::default().parameters {
            return UncertaintySpec {
                follows_hand: false,
                ..self.clone()
            };
        }
        UncertaintySpec {
            method: self.method,
            levels: self.levels,
            ..UncertaintySpec::paper(fingers)
        }
    }

    /// The paper's set for a hand of `fingers` fingers: each arm `δ` in [−0.5, 0.5] and each
    /// finger gain deviation `Δ` in [−0.02, 0.02] N/kPa, declared (`follows_hand` false). A
    /// scenario without a declared set gets this set for the fingers it has.
    pub fn paper(fingers: usize) -> Self {
        let mut parameters: Vec<UncertainParameter> = (0..3)
            .map(|i| UncertainParameter::interval(format!("arm.delta[{i}]"), -0.5, 0.5))
            .collect();
        for f in 0..fingers {
            for b in 0..2 {
                parameters.push(UncertainParameter::interval(
                    format!("hand.fingers[{f}].delta[{b}]"),
                    -0.02,
                    0.02,
                ));
            }
        }
        UncertaintySpec {
            method: Method::MonteCarlo,
            levels: 3,
            parameters,
            follows_hand: false,
        }
    }
}

/// A checked uncertain parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertain {
    /// Which field.
    pub id: ParamId,
    /// Its values.
    pub dist: Distribution,
}

/// Why an uncertainty declaration is invalid: a [`FieldError`] naming the declaration's field.
pub type UncertaintyError = FieldError;

/// Most uncertain parameters a set may declare (each named parameter once: 3 arm δ, two per
/// finger of at most 16, and 7 scalars).
pub const MAX_PARAMETERS: usize = 64;

fn err(field: String, value: impl core::fmt::Debug, bound: impl Into<String>) -> UncertaintyError {
    FieldError::new(field, value, bound)
}

impl UncertaintySpec {
    /// Checks the declaration against a scenario with `fingers` fingers and returns the
    /// parameters, in order.
    pub fn resolve(&self, fingers: usize) -> Result<Vec<Uncertain>, UncertaintyError> {
        if self.method == Method::Grid && self.levels < 2 {
            return Err(err(
                "uncertainty.levels".into(),
                self.levels,
                "must be ≥ 2 for a grid",
            ));
        }
        if self.levels > MAX_LEVELS {
            return Err(err(
                "uncertainty.levels".into(),
                self.levels,
                format!("at most {} values per parameter", MAX_LEVELS),
            ));
        }
        if self.parameters.len() > MAX_PARAMETERS {
            return Err(err(
                "uncertainty.parameters".into(),
                self.parameters.len(),
                format!("at most {MAX_PARAMETERS} parameters"),
            ));
        }
        let mut out: Vec<Uncertain> = Vec::with_capacity(self.parameters.len());
        for (k, p) in self.parameters.iter().enumerate() {
            let at = format!("uncertainty.parameters[{k}]");
            let id = ParamId::parse(&p.name).ok_or_else(|| {
                err(
                    format!("{at}.name"),
                    &p.name,
                    format!("unknown parameter; the names are {PARAMETER_NAMES}"),
                )
            })?;
            if let ParamId::FingerDelta { finger, .. } | ParamId::FingerHysteresisScale { finger } =
                id
            {
                if finger >= fingers {
                    return Err(err(
                        format!("{at}.name"),
                        &p.name,
                        format!(
                            "the scenario has {fingers} fingers (indices 0 to {})",
                            fingers.saturating_sub(1)
                        ),
                    ));
                }
            }
            if out.iter().any(|u| u.id == id) {
                return Err(err(format!("{at}.name"), &p.name, "is declared twice"));
            }
            let given =
                p.interval.is_some() as u8 + p.normal.is_some() as u8 + p.values.is_some() as u8;
            if given != 1 {
                return Err(err(
                    at,
                    &p.name,
                    "needs exactly one of `interval`, `normal`, `values`",
                ));
            }
            if let Some(v) = &p.values {
                if v.len() > MAX_LEVELS {
                    return Err(err(
                        format!("{at}.values"),
                        format!("a list of {} values", v.len()),
                        format!("at most {} values", MAX_LEVELS),
                    ));
                }
            }
            let dist = if let Some([lo, hi]) = p.interval {
                if !(lo.is_finite() && hi.is_finite()) || lo >= hi {
                    return Err(err(
                        format!("{at}.interval"),
                        [lo, hi],
                        "needs finite lo < hi",
                    ));
                }
                Distribution::Interval(lo, hi)
            } else if let Some(n) = p.normal {
                let ok = [n.mean, n.std, n.min, n.max].iter().all(|v| v.is_finite());
                if !ok || n.std <= 0.0 || n.min >= n.max {
                    return Err(err(
                        format!("{at}.normal"),
                        n,
                        "needs finite values, std > 0 and min < max",
                    ));
                }
                Distribution::Normal(n)
            } else {
                let v = p.values.clone().unwrap_or_default();
                if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
                    return Err(err(
                        format!("{at}.values"),
                        &v,
                        "needs at least one value, all finite",
                    ));
                }
                Distribution::Values(v)
            };
            out.push(Uncertain { id, dist });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Scenario, ScenarioSpec};

    /// The paper's set's finger parameters of a resolved scenario: `(finger, branch)`.
    fn finger_params(sc: &Scenario) -> Vec<(usize, usize)> {
        let u = sc.spec().uncertainty.resolve(sc.spec().hand.fingers.len());
        u.unwrap()
            .iter()
            .filter_map(|p| match p.id {
                ParamId::FingerDelta { finger, branch } => Some((finger, branch)),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn without_a_declared_set_the_papers_set_follows_the_fingers() {
        for n in [1, 2, 5] {
            let mut spec = ScenarioSpec::default();
            let finger = spec.hand.fingers[0].clone();
            spec.hand.fingers.resize(n, finger);
            let sc = Scenario::resolve(spec).unwrap_or_else(|e| panic!("{n} fingers: {e}"));
            let want: Vec<_> = (0..n).flat_map(|f| [(f, 0), (f, 1)]).collect();
            assert_eq!(finger_params(&sc), want, "{n} fingers");
            assert_eq!(sc.spec().uncertainty, UncertaintySpec::paper(n));
        }
        // The embedder's case: drop a finger from the default and resolve.
        let mut spec = ScenarioSpec::default();
        spec.hand.fingers.pop();
        spec.uncertainty.method = Method::Corners;
        let sc = Scenario::resolve(spec).unwrap();
        assert_eq!(finger_params(&sc).len(), 4);
        assert_eq!(sc.spec().uncertainty.method, Method::Corners);
    }

    #[test]
    fn a_declared_or_edited_set_is_kept_and_checked() {
        // Declared (as a file's [uncertainty] section is): a missing finger is an error.
        let mut spec = ScenarioSpec {
            uncertainty: UncertaintySpec::paper(3),
            ..ScenarioSpec::default()
        };
        spec.hand.fingers.pop();
        let e = Scenario::resolve(spec).unwrap_err().to_string();
        assert!(e.contains("hand.fingers[2]"), "{e}");
        // Edited in code: kept as edited.
        let mut spec = ScenarioSpec::default();
        spec.uncertainty.parameters.truncate(3);
        spec.hand.fingers.pop();
        let sc = Scenario::resolve(spec).unwrap();
        assert_eq!(sc.spec().uncertainty.parameters.len(), 3);
        assert!(finger_params(&sc).is_empty());
    }

    #[test]
    fn names_round_trip() {
        for id in [
            ParamId::ArmDelta(2),
            ParamId::FingerDelta {
                finger: 1,
                branch: 1,
            },
            ParamId::HandBeta,
            ParamId::ArmDisturbanceAmplitude,
        ] {
            assert_eq!(ParamId::parse(&id.name()), Some(id));
        }
        for bad in [
            "arm.delta[3]",
            "hand.fingers[0].delta[2]",
            "arm.z[0]",
            "hand.fingers[x].delta[0]",
        ] {
            assert_eq!(ParamId::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn default_is_the_papers_set() {
        let u = UncertaintySpec::default().resolve(3).unwrap();
        assert_eq!(u.len(), 9);
        assert_eq!(u[0].dist.bounds(), (-0.5, 0.5));
        assert_eq!(u[8].dist.bounds(), (-0.02, 0.02));
    }

    #[test]
    fn bad_declarations_are_named() {
        let mut s = UncertaintySpec::default();
        s.parameters[1].interval = Some([0.3, 0.3]);
        assert_eq!(
            s.resolve(3).unwrap_err().field,
            "uncertainty.parameters[1].interval"
        );
        let mut s = UncertaintySpec::default();
        s.parameters[0].name = "arm.mass".into();
        assert!(s
            .resolve(3)
            .unwrap_err()
            .bound
            .contains("unknown parameter"));
        assert!(UncertaintySpec::default().resolve(2).is_err());
    }
}
