//! The scenario's fields, documented once: name, doc, unit and bound of every field the
//! commented TOML writes (`armhand scenario`, `tuned.toml`, Python's `to_toml`). The writer
//! generates its comments from this table ([`FieldDoc::comment`]), and the fields of
//! [`super::ScenarioSpec`]'s sections take their rustdoc from the same entries
//! (`field_doc!`), so a unit or bound is written in one place.

use crate::model::hysteresis::MAX_PLAYS;

/// A field's bound as the scenario's comment states it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Bound {
    /// The bound's text (empty: none stated), e.g. `> 0`.
    pub text: &'static str,
    /// A limit taken from the constant validation uses, written after the text.
    pub limit: Option<usize>,
    /// Written in parentheses after the doc and unit (`m (> 0)`), else after a comma.
    pub parens: bool,
}

impl Bound {
    /// The text with its limit, e.g. `≥ 0, strictly ascending, at most 256`.
    pub fn text(&self) -> String {
        match self.limit {
            Some(l) => format!("{} {l}", self.text),
            None => self.text.to_string(),
        }
    }
}

/// One field of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldDoc {
    /// Its path, e.g. `arm.l1` (`hand.fingers.gains` for every finger's).
    pub key: &'static str,
    /// What it is (empty when the unit says it all).
    pub doc: &'static str,
    /// Its unit (empty: dimensionless or not a number, unless the doc names it).
    pub unit: &'static str,
    /// Its bound.
    pub bound: Bound,
    /// A remark after the bound, with its separator (`; also the RK4 step`).
    pub note: &'static str,
    /// For an optional field: what its absence means.
    pub absent: &'static str,
}

impl FieldDoc {
    /// The name written in the file: the key's last part.
    pub fn name(&self) -> &'static str {
        self.key.rsplit('.').next().unwrap_or(self.key)
    }

    /// The comment written beside the field: doc, unit and bound, then the note, e.g.
    /// `length of link 1, m (> 0)`.
    pub fn comment(&self) -> String {
        let mut s = String::new();
        for part in [self.doc, self.unit] {
            if !part.is_empty() {
                if !s.is_empty() {
                    s.push_str(", ");
                }
                s.push_str(part);
            }
        }
        if !self.bound.text.is_empty() {
            let b = self.bound.text();
            match (self.bound.parens, s.is_empty()) {
                (true, true) => s = format!("({b})"),
                (true, false) => s = format!("{s} ({b})"),
                (false, true) => s = b,
                (false, false) => s = format!("{s}, {b}"),
            }
        }
        s.push_str(self.note);
        s
    }

    /// The comment of an optional field left out: [`FieldDoc::comment`] and what the
    /// absence means.
    pub fn comment_absent(&self) -> String {
        format!("{}; absent: {}", self.comment(), self.absent)
    }
}

macro_rules! text {
    () => {
        ""
    };
    ($t:expr) => {
        $t
    };
}

macro_rules! limit {
    () => {
        None
    };
    ($l:path) => {
        Some($l)
    };
}

macro_rules! parens {
    () => {
        false
    };
    ($t:literal) => {
        true
    };
}

/// Declares the table: one constant per field, [`FIELDS`], and `field_doc!(ID)`, the
/// field's rustdoc from the same literals.
macro_rules! scenario_fields {
    ($(
        $id:ident $key:literal {
            $(doc: $doc:literal,)?
            $(unit: $unit:literal,)?
            $(bound: $bound:literal,)?
            $(bound_in_parens: $pbound:literal,)?
            $(limit: $limit:path,)?
            $(note: $note:literal,)?
            $(absent: $absent:literal,)?
        }
    )*) => {
        $(
            #[doc = concat!("`", $key, "`.")]
            pub const $id: FieldDoc = FieldDoc {
                key: $key,
                doc: text!($($doc)?),
                unit: text!($($unit)?),
                bound: Bound {
                    text: text!($($bound)? $($pbound)?),
                    limit: limit!($($limit)?),
                    parens: parens!($($pbound)?),
                },
                note: text!($($note)?),
                absent: text!($($absent)?),
            };
        )*

        /// Every field of the table, in the order the commented TOML writes them.
        pub const FIELDS: &[FieldDoc] = &[$($id),*];

        /// The rustdoc of a field of the table: `field_doc!(ARM_L1)`.
        macro_rules! field_doc {
            $(
                ($id) => {
                    concat!(
                        "`", $key, "`"
                        $(, ": ", $doc)?
                        $(, "; ", $unit)?
                        $(, "; `", $bound, "`")?
                        $(, " (", $pbound, ")")?
                        $(, " `", stringify!($limit), "`")?
                        $(, $note)?
                        $(, "; absent: ", $absent)?
                        , "."
                    )
                };
            )*
        }
        pub(crate) use field_doc;
    };
}

scenario_fields! {
    NAME "name" { doc: "a name for reports", }

    ARM_L1 "arm.l1" { doc: "length of link 1", unit: "m", bound_in_parens: "> 0", }
    ARM_L2 "arm.l2" { doc: "length of link 2", unit: "m", bound_in_parens: "> 0", }
    ARM_Z "arm.z" { doc: "model Z1, Z2, Z3 (what the controller knows)", unit: "kg·m²", }
    ARM_DELTA "arm.delta" {
        doc: "true plant Z̃ = (1 + δ) Z per parameter",
        note: "; must stay physical",
    }
    ARM_KP "arm.kp" { doc: "A1 proportional gain, both joints", unit: "N·m/rad", }
    ARM_KD "arm.kd" { doc: "A1 derivative gain, both joints", unit: "N·m·s/rad", }
    ARM_KI "arm.ki" { doc: "A1 integral gain, both joints", unit: "N·m/(rad·s)", }
    ARM_DISTURBANCE_BIAS "arm.disturbance.bias" { unit: "N·m", }
    ARM_DISTURBANCE_AMPLITUDE "arm.disturbance.amplitude" { unit: "N·m", }
    ARM_DISTURBANCE_FREQUENCY "arm.disturbance.frequency" { unit: "Hz", }

    FACTORIZATION_KP "arm.factorization.kp" {
        doc: "inner proportional gain, both joints",
        unit: "N·m/rad",
    }
    FACTORIZATION_KD "arm.factorization.kd" {
        doc: "inner derivative gain, both joints",
        unit: "N·m·s/rad",
    }
    FACTORIZATION_KI "arm.factorization.ki" {
        doc: "inner integral gain, both joints",
        unit: "N·m/(rad·s)",
    }

    REGION_THETA2 "arm.region.theta2" {
        doc: "elbow angle range",
        unit: "rad",
        bound: "inside [0, π]",
    }
    REGION_OMEGA "arm.region.omega" {
        doc: "joint speed bound",
        unit: "rad/s",
        bound_in_parens: "> 0",
    }
    REGION_ALPHA "arm.region.alpha" {
        doc: "joint acceleration bound",
        unit: "rad/s²",
        bound_in_parens: "> 0",
    }

    PATH_SCALE "path.scale" { unit: "m", }
    PATH_STEEPNESS "path.steepness" { unit: "1/m", }
    PATH_CENTRE "path.centre" { unit: "m", }
    PATH_PHASE "path.phase" { unit: "dimensionless", }
    PATH_X_START "path.x_start" { unit: "m", }
    PATH_X_END "path.x_end" { unit: "m", }
    PATH_T_MOVE "path.t_move" {
        doc: "duration of the motion",
        unit: "s",
        bound_in_parens: "> 0",
    }

    SIM_STEP "simulation.step" {
        doc: "output grid h",
        unit: "s",
        bound_in_parens: "> 0",
        note: "; also the RK4 step",
    }
    SIM_HORIZON "simulation.horizon" { unit: "s", bound: "a whole multiple of step", }
    SIM_SETTLE_TIME "simulation.settle_time" {
        doc: "force errors are also summarised for t ≥ this",
        unit: "s",
    }
    SIM_HAND_PERIOD "simulation.hand_period" {
        doc: "the hand's sample period",
        unit: "s",
        absent: "step",
    }
    SIM_ARM_PERIOD "simulation.arm_period" {
        doc: "digital arm law (zero-order hold)",
        unit: "s",
        absent: "continuous law",
    }
    SIM_METHOD "simulation.method" {
        doc: "\"dopri5\" (error-controlled) or \"rk4\" (fixed step)",
    }
    SIM_RTOL "simulation.rtol" {
        doc: "dopri5 relative tolerance",
        bound_in_parens: "0 < rtol < 1",
    }
    SIM_ATOL "simulation.atol" { doc: "dopri5 absolute tolerance", bound_in_parens: "> 0", }
    SIM_MAX_STEP "simulation.max_step" {
        doc: "dopri5 largest step",
        unit: "s",
        bound_in_parens: "> 0",
    }
    SIM_MIN_STEP "simulation.min_step" {
        doc: "dopri5 step floor",
        unit: "s",
        note: ": below it the run ends as an integrator failure",
    }
    SIM_MAX_REJECTIONS "simulation.max_rejections" {
        doc: "dopri5 rejected steps in a row before an integrator failure",
        bound_in_parens: "≥ 1",
    }

    HAND_BETA "hand.beta" {
        doc: "A2(y) = β y",
        unit: "dimensionless",
        bound: "≠ 1",
        note: " (the paper: 2 < β < 3)",
    }
    HAND_BRANCH "hand.branch" {
        doc: "operating branch: \"positive\", \"negative\" or \"sign-of-error\" (eq. 12 as printed)",
    }
    HAND_DISTURBANCE_BIAS "hand.disturbance.bias" { unit: "kPa", }
    HAND_DISTURBANCE_AMPLITUDE "hand.disturbance.amplitude" { unit: "kPa", }
    HAND_DISTURBANCE_FREQUENCY "hand.disturbance.frequency" { unit: "Hz", }

    REFERENCE_PRELOAD "hand.reference.preload" { unit: "N", }
    REFERENCE_PEAK "hand.reference.peak" { unit: "N", }
    REFERENCE_RISE_START "hand.reference.rise_start" { unit: "s", }
    REFERENCE_RISE_TIME "hand.reference.rise_time" { unit: "s", bound_in_parens: "> 0", }
    REFERENCE_FALL_START "hand.reference.fall_start" { unit: "s", }
    REFERENCE_FALL_TIME "hand.reference.fall_time" { unit: "s", bound_in_parens: "> 0", }

    FINGER_NAME "hand.fingers.name" { doc: "for tables and legends", }
    FINGER_GAINS "hand.fingers.gains" { doc: "model [a_1 > 0, a_2 < 0]", unit: "N/kPa", }
    FINGER_DELTA "hand.fingers.delta" {
        doc: "true gains a + Δ",
        unit: "N/kPa",
        note: "; signs must stay",
    }

    HYSTERESIS_THRESHOLDS "hand.fingers.hysteresis.thresholds" {
        unit: "kPa",
        bound: "≥ 0, strictly ascending, at most",
        limit: MAX_PLAYS,
    }
    HYSTERESIS_WEIGHTS "hand.fingers.hysteresis.weights" {
        unit: "N/kPa",
        bound: "one per threshold",
        note: "; the force must stay monotone",
    }
    HYSTERESIS_INITIAL "hand.fingers.hysteresis.initial" {
        doc: "the plays' outputs at t = 0",
        unit: "kPa",
        bound: "|initial[i]| ≤ thresholds[i]",
    }
    HYSTERESIS_WIDTH_SCALE "hand.fingers.hysteresis.width_scale" {
        doc: "scales the weights (the loop's width in force)",
        bound: "≥ 0",
    }

    LIMITS_MAX_JOINT_SPEED "limits.max_joint_speed" { doc: "|θ̇_i|", unit: "rad/s", }
    LIMITS_MAX_FORCE "limits.max_force" { doc: "|F_i|", unit: "N", }
    LIMITS_MAX_PRESSURE "limits.max_pressure" { doc: "|p_i|", unit: "kPa", }

    UNCERTAINTY_METHOD "uncertainty.method" {
        doc: "sweep sampling: \"monte-carlo\", \"latin-hypercube\", \"corners\", \"grid\"",
    }
    UNCERTAINTY_LEVELS "uncertainty.levels" {
        doc: "values per parameter for \"grid\"",
        bound_in_parens: "≥ 2",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_comment_is_doc_unit_bound_and_note() {
        assert_eq!(ARM_L1.comment(), "length of link 1, m (> 0)");
        assert_eq!(SIM_HORIZON.comment(), "s, a whole multiple of step");
        assert_eq!(REFERENCE_RISE_TIME.comment(), "s (> 0)");
        assert_eq!(
            SIM_HAND_PERIOD.comment_absent(),
            "the hand's sample period, s; absent: step"
        );
        assert_eq!(
            HAND_BETA.comment(),
            "A2(y) = β y, dimensionless, ≠ 1 (the paper: 2 < β < 3)"
        );
        // The bound validation uses, from its constant.
        assert_eq!(
            HYSTERESIS_THRESHOLDS.comment(),
            format!("kPa, ≥ 0, strictly ascending, at most {MAX_PLAYS}")
        );
        assert_eq!(HYSTERESIS_THRESHOLDS.name(), "thresholds");
        assert_eq!(field_doc!(ARM_L1), "`arm.l1`: length of link 1; m (> 0).");
    }

    #[test]
    fn every_key_is_once_in_the_table() {
        let mut keys: Vec<&str> = FIELDS.iter().map(|f| f.key).collect();
        keys.sort_unstable();
        let n = keys.len();
        keys.dedup();
        assert_eq!(keys.len(), n);
    }
}
