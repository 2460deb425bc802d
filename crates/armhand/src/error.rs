//! The structured errors of a scenario's fields: one type for a field out of its bounds
//! ([`FieldError`]), one for an arm that is not physical ([`PhysicalityError`]: which
//! inequality fails and by how much). Code that needs a part of an error reads its fields;
//! nothing parses an error's text.

use thiserror::Error;

/// A field out of its bounds: the field, its value and the bound it breaks.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("`{field}` = {value}: {bound}")]
pub struct FieldError {
    /// The field's path in the scenario file, e.g. `arm.l1` or
    /// `uncertainty.parameters[2].interval`.
    pub field: String,
    /// The offending value, as written (Rust's `{:?}` of the number or text).
    pub value: String,
    /// The bound it violates, e.g. `must be > 0`.
    pub bound: String,
}

impl FieldError {
    /// The error of `field` at `value` (shown with `{:?}`) breaking `bound`.
    pub fn new(
        field: impl Into<String>,
        value: impl core::fmt::Debug,
        bound: impl Into<String>,
    ) -> FieldError {
        FieldError {
            field: field.into(),
            value: format!("{value:?}"),
            bound: bound.into(),
        }
    }
}

/// One of the inequalities of physical realisability of `Z = (Z1, Z2, Z3)` (findings.md §4,
/// [`crate::model::arm::Physicality`]), in the order they are checked. A scenario's own bounds
/// (`Z_i > 0`, `δ_i > −1`) already give `Z3 > 0`, and with `Z2 > 0` the second gives the
/// third (`Z2² < Z3 (Z1 − Z3) ≤ Z1² / 4`), so a scenario fails on the second; the others
/// are named for parameters checked without those bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Inequality {
    /// `Z3 > 0`.
    Z3Positive,
    /// `Z3 (Z1 − Z3) > Z2²`: `M(θ)` positive definite at every `θ`.
    PositiveDefinite,
    /// `Z1 > 2 Z2`: positive masses and inertias.
    PositiveMasses,
}

impl Inequality {
    /// The inequality as written, e.g. `Z3 (Z1 − Z3) > Z2²`.
    pub fn needs(self) -> &'static str {
        match self {
            Inequality::Z3Positive => "Z3 > 0",
            Inequality::PositiveDefinite => "Z3 (Z1 − Z3) > Z2²",
            Inequality::PositiveMasses => "Z1 > 2 Z2",
        }
    }

    /// What it is needed for.
    pub fn purpose(self) -> &'static str {
        match self {
            Inequality::Z3Positive => "a physical arm",
            Inequality::PositiveDefinite => "M(θ) to be positive definite at every θ",
            Inequality::PositiveMasses => "positive masses and inertias",
        }
    }

    /// The margin that must be positive, e.g. `Z3 (Z1 − Z3) − Z2²`.
    pub fn margin_name(self) -> &'static str {
        match self {
            Inequality::Z3Positive => "Z3",
            Inequality::PositiveDefinite => "Z3 (Z1 − Z3) − Z2²",
            Inequality::PositiveMasses => "Z1 − 2 Z2",
        }
    }
}

/// The model or the true arm is not physically realisable (findings.md §4): which
/// inequality fails first and by how much.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("`{field}` = {value:?}: {}", self.bound())]
pub struct PhysicalityError {
    /// `arm.z` (the model) or `arm.delta` (the true arm).
    pub field: String,
    /// The field's value.
    pub value: [f64; 3],
    /// The parameters `(Z1, Z2, Z3)` that fail, kg·m² (the true arm's for `arm.delta`).
    pub z: [f64; 3],
    /// The first inequality that fails.
    pub inequality: Inequality,
    /// Its margin ([`Inequality::margin_name`]), `≤ 0`; in kg·m², or (kg·m²)² for
    /// [`Inequality::PositiveDefinite`].
    pub margin: f64,
}

impl PhysicalityError {
    /// The bound as the error message words it, with the figures.
    pub fn bound(&self) -> String {
        let i = self.inequality;
        let [z1, z2, z3] = self.z;
        match i {
            Inequality::Z3Positive => {
                format!("needs {} for {}; Z3 = {z3:?}", i.needs(), i.purpose())
            }
            _ => format!(
                "needs {} for {}; Z = ({z1:?}, {z2:?}, {z3:?}) gives {} = {:.6e}",
                i.needs(),
                i.purpose(),
                i.margin_name(),
                self.margin
            ),
        }
    }

    /// One line naming the inequality and its margin, e.g.
    /// `violates Z3 (Z1 − Z3) > Z2²: Z3 (Z1 − Z3) − Z2² = -1.2e-3` (a sweep's skip detail).
    pub fn violation(&self) -> String {
        let i = self.inequality;
        match i {
            Inequality::Z3Positive => format!("violates {}", i.needs()),
            _ => format!(
                "violates {}: {} = {:.6e}",
                i.needs(),
                i.margin_name(),
                self.margin
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_error_names_field_value_and_bound() {
        let e = FieldError::new("arm.l1", -0.29, "must be > 0");
        assert_eq!(e.to_string(), "`arm.l1` = -0.29: must be > 0");
    }

    #[test]
    fn physicality_error_words_the_inequality_and_its_margin() {
        let e = PhysicalityError {
            field: "arm.delta".into(),
            value: [-0.5, 0.5, -0.5],
            z: [0.1, 0.15, 0.05],
            inequality: Inequality::PositiveDefinite,
            margin: -0.0225,
        };
        assert_eq!(
            e.to_string(),
            "`arm.delta` = [-0.5, 0.5, -0.5]: needs Z3 (Z1 − Z3) > Z2² for M(θ) to be \
             positive definite at every θ; Z = (0.1, 0.15, 0.05) gives Z3 (Z1 − Z3) − Z2² = \
             -2.250000e-2"
        );
        assert_eq!(
            e.violation(),
            "violates Z3 (Z1 − Z3) > Z2²: Z3 (Z1 − Z3) − Z2² = -2.250000e-2"
        );
        let z3 = PhysicalityError {
            inequality: Inequality::Z3Positive,
            margin: -1.0,
            z: [1.0, 0.1, -1.0],
            ..e
        };
        assert_eq!(z3.violation(), "violates Z3 > 0");
        assert!(z3
            .to_string()
            .ends_with("needs Z3 > 0 for a physical arm; Z3 = -1.0"));
    }
}
