//! Scenarios: what is simulated, parsed from a file by the binary, validated here once, and
//! resolved into a [`Scenario`] that cannot be invalid.
//!
//! [`ScenarioSpec`] mirrors the scenario file field by field; every field has the default of
//! the reference scenario (`shared/design/scenario.md`), and unknown fields are rejected by
//! the deserializer. [`Scenario::resolve`] checks every bound (naming the field, the value
//! and the bound), builds the time tables that are the same for every run of the scenario
//! (the joint reference `r1`, the feedforward `D1(r1)`, the disturbances, the force
//! reference), and fails before anything runs if the path leaves the workspace or passes a
//! singular configuration.

pub mod fields;
pub mod path;
pub mod tune;
pub mod uncertainty;

use crate::control::finger_loop::FingerChannel;
use crate::error::{FieldError, Inequality, PhysicalityError};
use crate::model::arm::ArmParams;
use crate::model::finger::FingerGains;
use crate::model::hysteresis::PrandtlIshlinskii;
use crate::model::kinematics::Links;
use crate::numerics::lanes::Lanes;
use crate::operators::signal::{Jet, Vec2};
use crate::operators::Operator;
use crate::rcf::arm::{ArmFactorization, ArmRcf, A1, D1};
use crate::rcf::hand::BranchRule;
use crate::scenario::path::{quintic, JointReference, ReferenceError, TanhPath, TanhReference};
use crate::scenario::uncertainty::{Distribution, ParamId, UncertaintySpec};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use thiserror::Error;
use tune::TuneSpec;

/// A sinusoid with a bias: `bias + amplitude · sin(2π · frequency · t)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineSpec {
    /// Constant part (the signal's unit).
    pub bias: f64,
    /// Amplitude of the sinusoid (the signal's unit).
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency: f64,
}

impl SineSpec {
    /// The value at time `t` (s).
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        self.from_unit(self.unit(t))
    }
    /// `sin(2π · frequency · t)`: the part that does not depend on bias and amplitude.
    #[inline]
    pub fn unit(&self, t: f64) -> f64 {
        (2.0 * core::f64::consts::PI * self.frequency * t).sin()
    }
    /// `bias + amplitude · unit`.
    #[inline]
    pub fn from_unit(&self, unit: f64) -> f64 {
        self.bias + self.amplitude * unit
    }
}

/// The arm: geometry, model and true parameters, controller gains, disturbance torque.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArmSpec {
    #[doc = crate::scenario::fields::field_doc!(ARM_L1)]
    pub l1: f64,
    #[doc = crate::scenario::fields::field_doc!(ARM_L2)]
    pub l2: f64,
    #[doc = crate::scenario::fields::field_doc!(ARM_Z)]
    #[serde(deserialize_with = "exact::array")]
    pub z: [f64; 3],
    /// Relative deviation of the true plant, `Z̃_i = (1 + δ_i) Z_i`.
    #[doc = crate::scenario::fields::field_doc!(ARM_DELTA)]
    #[serde(deserialize_with = "exact::array")]
    pub delta: [f64; 3],
    #[doc = crate::scenario::fields::field_doc!(ARM_KP)]
    pub kp: f64,
    #[doc = crate::scenario::fields::field_doc!(ARM_KD)]
    pub kd: f64,
    #[doc = crate::scenario::fields::field_doc!(ARM_KI)]
    pub ki: f64,
    /// Disturbance torque `τ_d(t)` on both joints, N·m (frequency in Hz).
    pub disturbance: SineSpec,
    /// How `check` factors the same controller (see [`FactorizationSpec`]).
    pub factorization: FactorizationSpec,
    /// The region on which `check` certifies the inner loop (see [`RegionSpec`]).
    pub region: RegionSpec,
}

/// The factorization `check` analyses, as the part `A_in` of `A1` moved inside the plant.
///
/// The plant analysed is the arm under `τ = u − A_in(θ)`, `A_in(y) = Kp′ y + Kd′ ẏ + Ki′ ∫y`;
/// then `N′(w) = w`, `D′ = D1 + A_in`, `A′ = A1 − A_in`, `B′ = I`, and `T′ = A′N′ + B′D′` is
/// `T1`: the controller and the closed loop are the same for every choice. `(0, 0, 0)` is the
/// paper's factorization (`N1 = I`, `D1` the inverse dynamics); `(Kp, Kd, 0)` is the
/// prestabilised one (inner PD, `A′ = Ki ∫`); the default `(Kp, Kd, 0.8 Ki)` keeps most of the
/// integral inside the inner loop, the one `check` can certify (docs/check.md: with `Ki′ = 0`
/// the true inner loop does not feed `∫θ` back and no finite bound was found);
/// `(Kp, Kd, Ki)` puts all of `A1` inside, so that `A′ = 0` and `Q ≡ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FactorizationSpec {
    /// `Kp′`.
    #[doc = crate::scenario::fields::field_doc!(FACTORIZATION_KP)]
    pub kp: f64,
    /// `Kd′`.
    #[doc = crate::scenario::fields::field_doc!(FACTORIZATION_KD)]
    pub kd: f64,
    /// `Ki′`.
    #[doc = crate::scenario::fields::field_doc!(FACTORIZATION_KI)]
    pub ki: f64,
}

impl Default for FactorizationSpec {
    fn default() -> Self {
        FactorizationSpec {
            kp: 400.0,
            kd: 40.0,
            ki: 1600.0,
        }
    }
}

/// The declared region of the certificate: every trajectory of the model and of the true
/// inner loop that the certificate speaks of must keep `θ2` in `theta2`, each joint speed
/// `|θ̇_i| ≤ omega` and each joint acceleration `|θ̈_i| ≤ alpha`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RegionSpec {
    /// `[θ2_min, θ2_max]`.
    #[doc = crate::scenario::fields::field_doc!(REGION_THETA2)]
    #[serde(deserialize_with = "exact::array")]
    pub theta2: [f64; 2],
    /// `ω̄`.
    #[doc = crate::scenario::fields::field_doc!(REGION_OMEGA)]
    pub omega: f64,
    /// `ᾱ`.
    #[doc = crate::scenario::fields::field_doc!(REGION_ALPHA)]
    pub alpha: f64,
}

impl Default for RegionSpec {
    fn default() -> Self {
        RegionSpec {
            theta2: [0.1, 3.0],
            omega: 3.0,
            alpha: 20.0,
        }
    }
}

impl Default for ArmSpec {
    fn default() -> Self {
        ArmSpec {
            l1: 0.29,
            l2: 0.34,
            z: [0.4507, 0.1575, 0.1530],
            delta: [0.5, 0.5, 0.5],
            kp: 400.0,
            kd: 40.0,
            ki: 2000.0,
            disturbance: SineSpec {
                bias: 0.5,
                amplitude: 0.05,
                frequency: 50.0,
            },
            factorization: FactorizationSpec::default(),
            region: RegionSpec::default(),
        }
    }
}

/// The `[path]` section: the model's [`TanhPath`] itself (its fields, units and defaults are
/// the scenario's).
pub type PathSpec = TanhPath;

/// How the arm's ODE is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegrationMethod {
    /// Dormand–Prince 5(4) with error control and dense output ([`crate::numerics::dopri5`]).
    Dopri5,
    /// Classic RK4 at the fixed step `simulation.step` ([`crate::numerics::rk4`]), on the half-step
    /// tables: the project's original integrator, bit for bit.
    Rk4,
}

impl IntegrationMethod {
    /// The name as written in a scenario file.
    pub fn name(self) -> &'static str {
        match self {
            IntegrationMethod::Dopri5 => "dopri5",
            IntegrationMethod::Rk4 => "rk4",
        }
    }
}

/// Integration and sampling.
///
/// `step` is the output grid: the state, the references and the hand's signals are recorded
/// at `t_k = k · step`. The hand's controller runs every `hand_period` (default: `step`), a
/// whole multiple of `step`; an optional digital arm law runs every `arm_period`, also a
/// whole multiple of `step`, and holds its torque in between. The arm's continuous plant is
/// integrated by `method`: `dopri5` to the tolerances `rtol`, `atol` with steps of at most
/// `max_step`, read on the output grid by dense output; `rk4` at the fixed step `step`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSpec {
    #[doc = crate::scenario::fields::field_doc!(SIM_STEP)]
    pub step: f64,
    #[doc = crate::scenario::fields::field_doc!(SIM_HORIZON)]
    pub horizon: f64,
    #[doc = crate::scenario::fields::field_doc!(SIM_SETTLE_TIME)]
    pub settle_time: f64,
    /// A whole multiple of `step`.
    #[doc = crate::scenario::fields::field_doc!(SIM_HAND_PERIOD)]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hand_period: Option<f64>,
    /// A whole multiple of `step`; absent, the law is evaluated at every integrator stage.
    #[doc = crate::scenario::fields::field_doc!(SIM_ARM_PERIOD)]
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arm_period: Option<f64>,
    #[doc = crate::scenario::fields::field_doc!(SIM_METHOD)]
    pub method: IntegrationMethod,
    #[doc = crate::scenario::fields::field_doc!(SIM_RTOL)]
    pub rtol: f64,
    /// In the state's units: rad, rad/s, rad·s.
    #[doc = crate::scenario::fields::field_doc!(SIM_ATOL)]
    pub atol: f64,
    #[doc = crate::scenario::fields::field_doc!(SIM_MAX_STEP)]
    pub max_step: f64,
    #[doc = crate::scenario::fields::field_doc!(SIM_MIN_STEP)]
    pub min_step: f64,
    #[doc = crate::scenario::fields::field_doc!(SIM_MAX_REJECTIONS)]
    pub max_rejections: u32,
}

impl Default for SimulationSpec {
    fn default() -> Self {
        SimulationSpec {
            step: 1e-3,
            horizon: 12.0,
            settle_time: 1.0,
            hand_period: None,
            arm_period: None,
            method: IntegrationMethod::Dopri5,
            rtol: 1e-9,
            atol: 1e-9,
            max_step: 0.01,
            min_step: 1e-10,
            max_rejections: 30,
        }
    }
}

impl SimulationSpec {
    /// The error-control settings of `dopri5`.
    pub fn dopri5(&self) -> crate::numerics::dopri5::Dopri5Settings {
        crate::numerics::dopri5::Dopri5Settings {
            rtol: self.rtol,
            atol: self.atol,
            max_step: self.max_step,
            min_step: self.min_step,
            max_rejections: self.max_rejections,
        }
    }
}

/// One finger: identified (model) gains and the deviation of the true gains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerSpec {
    #[doc = crate::scenario::fields::field_doc!(FINGER_NAME)]
    pub name: String,
    /// Eq. (5)'s positive and negative branch.
    #[doc = crate::scenario::fields::field_doc!(FINGER_GAINS)]
    #[serde(deserialize_with = "exact::array")]
    pub gains: [f64; 2],
    /// `[Δ_1, Δ_2]`, `ã = a + Δ`.
    #[doc = crate::scenario::fields::field_doc!(FINGER_DELTA)]
    #[serde(deserialize_with = "exact::array")]
    pub delta: [f64; 2],
    /// The true finger's hysteresis (`[hand.fingers.hysteresis]`): absent, the true finger
    /// is eq. (5)'s; the controller's model is eq. (5)'s either way.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<HysteresisSpec>,
    /// Inverse compensation (`[hand.fingers.compensation]`): the PI inverse of the
    /// hysteresis the controller believes in, put between the controller's pressure command
    /// and the actuator. Absent (or `enabled = false`): none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub compensation: Option<CompensationSpec>,
}

/// A finger's inverse compensation: the controller believes the finger is
/// `y = a_b v + ς_m Σ_i w_i^m F_{r_i^m}[v]` (the model gain `a_b` of eq. (5) plus the
/// *model's* hysteresis `H_m`) and puts `C = Γ_m⁻¹ ∘ a_b`, `Γ_m = a_b I + H_m`, between its
/// pressure command `u_p` and the actuator: `v = C[u_p] + u2d`. With an exact model (`ã_b =
/// a_b`, `H_m = H`) and no disturbance the finger is eq. (5) again, `y = a_b u_p`
/// ([`crate::control::finger_loop`] for the loop, docs/hysteresis.md for what a mismatch leaves).
///
/// The model's thresholds, weights and initial state default to the true finger's
/// `[hand.fingers.hysteresis]` (the thresholds and weights come together: both or
/// neither), and its width scale to 1 (not to the true one: the controller's belief is
/// fixed while a sweep varies the truth).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompensationSpec {
    /// The switch: `false` keeps the section but runs without the compensator.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// The model's thresholds `r_i^m`, kPa (absent: the true hysteresis's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thresholds: Option<Vec<f64>>,
    /// The model's weights `w_i^m`, N/kPa (absent: the true hysteresis's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weights: Option<Vec<f64>>,
    /// The model's plays at `t = 0`, kPa (absent: the true hysteresis's when the thresholds
    /// are inherited, else the virgin state `0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Vec<f64>>,
    /// The model's width scale `ς_m`, dimensionless, `≥ 0` (default 1).
    #[serde(default = "one")]
    pub width_scale: f64,
}

fn yes() -> bool {
    true
}

impl Default for CompensationSpec {
    fn default() -> Self {
        CompensationSpec {
            enabled: true,
            thresholds: None,
            weights: None,
            initial: None,
            width_scale: 1.0,
        }
    }
}

impl CompensationSpec {
    /// The model's hysteresis `H_m = ς_m Σ w_i^m F_{r_i^m}` (linear weight 0) for a finger
    /// whose true hysteresis is `truth`, or the field error (its field relative to the
    /// section, e.g. `weights[2]`).
    pub fn model_operator(
        &self,
        truth: Option<&HysteresisSpec>,
    ) -> Result<PrandtlIshlinskii, FieldError> {
        let (r, w, z0) = match (&self.thresholds, &self.weights) {
            (Some(r), Some(w)) => (r.as_slice(), w.as_slice(), self.initial.as_deref()),
            (None, None) => match truth {
                Some(t) => (
                    t.thresholds.as_slice(),
                    t.weights.as_slice(),
                    self.initial.as_deref().or(t.initial.as_deref()),
                ),
                None => {
                    return Err(FieldError::new(
                        "thresholds",
                        "absent",
                        "the model's thresholds and weights are needed when the finger \
                         declares no [hand.fingers.hysteresis] to inherit them from",
                    ))
                }
            },
            (Some(_), None) => {
                return Err(FieldError::new(
                    "weights",
                    "absent",
                    "needed with thresholds (the model's plays come together: both or neither)",
                ))
            }
            (None, Some(_)) => {
                return Err(FieldError::new(
                    "thresholds",
                    "absent",
                    "needed with weights (the model's plays come together: both or neither)",
                ))
            }
        };
        let pi = PrandtlIshlinskii::new(0.0, r, w, z0)?;
        Ok(pi.scaled(self.width_scale))
    }
}

/// A finger's hysteresis, true plant only: `y = ã_b(v) v + ς Σ_i w_i F_{r_i}[v]`, a
/// Prandtl–Ishlinskii operator of the actuator pressure `v` added to eq. (5)
/// ([`crate::model::hysteresis`]). Zero weights (or `width_scale = 0`) give eq. (5) exactly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HysteresisSpec {
    /// The plays' thresholds `r_i`, finite.
    #[doc = crate::scenario::fields::field_doc!(HYSTERESIS_THRESHOLDS)]
    pub thresholds: Vec<f64>,
    /// The plays' weights `w_i`; negative ones are allowed while the force stays monotone
    /// in the pressure on the operating branch.
    #[doc = crate::scenario::fields::field_doc!(HYSTERESIS_WEIGHTS)]
    pub weights: Vec<f64>,
    /// Absent: the virgin state `0`. Also `|z_i − z_{i−1}| ≤ r_i − r_{i−1}` (a state some
    /// pressure history reaches).
    #[doc = crate::scenario::fields::field_doc!(HYSTERESIS_INITIAL)]
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Vec<f64>>,
    /// `ς`: the gap between the rising and falling branches at a pressure scales with it;
    /// `0` removes the hysteresis. Uncertain as `hand.fingers[i].hysteresis.width_scale`.
    #[doc = crate::scenario::fields::field_doc!(HYSTERESIS_WIDTH_SCALE)]
    #[serde(default = "one")]
    pub width_scale: f64,
}

fn one() -> f64 {
    1.0
}

impl HysteresisSpec {
    /// The operator `ς Σ w_i F_{r_i}` (linear weight 0), or the field error (its field
    /// relative to the section, e.g. `thresholds[2]`).
    pub fn operator(&self) -> Result<PrandtlIshlinskii, FieldError> {
        let pi = PrandtlIshlinskii::new(
            0.0,
            &self.thresholds,
            &self.weights,
            self.initial.as_deref(),
        )?;
        Ok(pi.scaled(self.width_scale))
    }
}

impl FingerSpec {
    /// The model gains.
    pub fn model(&self) -> FingerGains {
        FingerGains {
            positive: self.gains[0],
            negative: self.gains[1],
        }
    }
    /// The true gains `a + Δ`.
    pub fn truth(&self) -> FingerGains {
        FingerGains {
            positive: self.gains[0] + self.delta[0],
            negative: self.gains[1] + self.delta[1],
        }
    }
    /// The true finger's hysteresis operator, if it has a valid one.
    pub fn hysteresis_operator(&self) -> Option<PrandtlIshlinskii> {
        self.hysteresis.as_ref()?.operator().ok()
    }
    /// The model's hysteresis `H_m` of an enabled, valid `[hand.fingers.compensation]`.
    pub fn compensation_operator(&self) -> Option<PrandtlIshlinskii> {
        let c = self.compensation.as_ref().filter(|c| c.enabled)?;
        c.model_operator(self.hysteresis.as_ref()).ok()
    }
}

/// The force reference `r2(t) = preload + (peak − preload)(s((t − rise_start)/rise_time)
/// − s((t − fall_start)/fall_time))`, with `s` the clamped quintic, the same for every
/// finger.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceReferenceSpec {
    /// Preload force `F0`.
    #[doc = crate::scenario::fields::field_doc!(REFERENCE_PRELOAD)]
    pub preload: f64,
    /// Grasp force `F1`.
    #[doc = crate::scenario::fields::field_doc!(REFERENCE_PEAK)]
    pub peak: f64,
    /// Start of the rise.
    #[doc = crate::scenario::fields::field_doc!(REFERENCE_RISE_START)]
    pub rise_start: f64,
    /// Duration of the rise.
    #[doc = crate::scenario::fields::field_doc!(REFERENCE_RISE_TIME)]
    pub rise_time: f64,
    /// Start of the fall.
    #[doc = crate::scenario::fields::field_doc!(REFERENCE_FALL_START)]
    pub fall_start: f64,
    /// Duration of the fall.
    #[doc = crate::scenario::fields::field_doc!(REFERENCE_FALL_TIME)]
    pub fall_time: f64,
}

impl Default for ForceReferenceSpec {
    fn default() -> Self {
        ForceReferenceSpec {
            preload: 0.05,
            peak: 0.4,
            rise_start: 8.5,
            rise_time: 1.0,
            fall_start: 10.5,
            fall_time: 1.0,
        }
    }
}

impl ForceReferenceSpec {
    /// `r2(t)`, N.
    pub fn at(&self, t: f64) -> f64 {
        let up = quintic((t - self.rise_start) / self.rise_time).0;
        let down = quintic((t - self.fall_start) / self.fall_time).0;
        self.preload + (self.peak - self.preload) * (up - down)
    }
}

/// The micro-hand: design parameter, branch rule, fingers, disturbance, reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandSpec {
    /// Design parameter `β`.
    #[doc = crate::scenario::fields::field_doc!(HAND_BETA)]
    pub beta: f64,
    /// Of `B2⁻¹` and `R`; eq. 12 as printed is ill-posed, reported as an outcome.
    #[doc = crate::scenario::fields::field_doc!(HAND_BRANCH)]
    pub branch: BranchRule,
    /// Pressure disturbance `u2d(t)` at the actuator, kPa (frequency in Hz).
    pub disturbance: SineSpec,
    /// The force reference, N.
    pub reference: ForceReferenceSpec,
    /// The fingers.
    pub fingers: Vec<FingerSpec>,
}

impl Default for HandSpec {
    fn default() -> Self {
        let finger = |name: &str, a1: f64, a2: f64| FingerSpec {
            name: name.to_string(),
            gains: [a1, a2],
            delta: [0.02, 0.02],
            hysteresis: None,
            compensation: None,
        };
        HandSpec {
            beta: 2.5,
            branch: BranchRule::Positive,
            disturbance: SineSpec {
                bias: 0.02,
                amplitude: 0.02,
                frequency: 1.0,
            },
            reference: ForceReferenceSpec::default(),
            fingers: vec![
                finger("thumb", 0.057468, -0.034316),
                finger("index", 0.073618, -0.043959),
                finger("middle", 0.090054, -0.053773),
            ],
        }
    }
}

/// Limits past which a run is declared diverged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSpec {
    /// Largest joint speed.
    #[doc = crate::scenario::fields::field_doc!(LIMITS_MAX_JOINT_SPEED)]
    pub max_joint_speed: f64,
    /// Largest finger force.
    #[doc = crate::scenario::fields::field_doc!(LIMITS_MAX_FORCE)]
    pub max_force: f64,
    /// Largest commanded pressure.
    #[doc = crate::scenario::fields::field_doc!(LIMITS_MAX_PRESSURE)]
    pub max_pressure: f64,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        LimitsSpec {
            max_joint_speed: 100.0,
            max_force: 100.0,
            max_pressure: 1000.0,
        }
    }
}

/// A scenario as written in a file: every field has the reference scenario's default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioSpec {
    #[doc = crate::scenario::fields::field_doc!(NAME)]
    pub name: String,
    /// The arm.
    pub arm: ArmSpec,
    /// The endpoint path.
    pub path: PathSpec,
    /// Integration and sampling.
    pub simulation: SimulationSpec,
    /// The hand.
    pub hand: HandSpec,
    /// Divergence limits.
    pub limits: LimitsSpec,
    /// The declared uncertainty set (what `check` bounds over and a sweep samples).
    pub uncertainty: UncertaintySpec,
    /// What `armhand tune` may change, what it minimises and under which constraints
    /// ([`crate::analysis::tune`]); absent unless declared, and ignored by every other command.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tune: Option<TuneSpec>,
}

impl Default for ScenarioSpec {
    fn default() -> Self {
        ScenarioSpec {
            name: "paper".to_string(),
            arm: ArmSpec::default(),
            path: PathSpec::default(),
            simulation: SimulationSpec::default(),
            hand: HandSpec::default(),
            limits: LimitsSpec::default(),
            uncertainty: UncertaintySpec::default(),
            tune: None,
        }
    }
}

/// Why a scenario cannot be run. Found before anything runs.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ScenarioError {
    /// A field is out of its bounds (the `[uncertainty]` and `[tune]` declarations' fields
    /// included).
    #[error(transparent)]
    Invalid(#[from] FieldError),
    /// The model or the true arm is not physically realisable (findings.md §4).
    #[error(transparent)]
    NonPhysical(#[from] PhysicalityError),
    /// The joint reference cannot be built.
    #[error("`path`: {0}")]
    Path(#[from] ReferenceError),
}

/// A field error: the field, its value and the bound it breaks.
pub(crate) fn invalid(
    field: impl Into<String>,
    value: impl core::fmt::Debug,
    bound: impl Into<String>,
) -> ScenarioError {
    FieldError::new(field, value, bound).into()
}

fn finite(field: &str, v: f64) -> Result<f64, ScenarioError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid(field, v, "must be finite"))
    }
}

fn positive(field: &str, v: f64) -> Result<f64, ScenarioError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, v, "must be > 0"))
    }
}

fn non_negative(field: &str, v: f64) -> Result<f64, ScenarioError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(field, v, "must be ≥ 0"))
    }
}

/// The most periods of the arm's disturbance over the horizon (Dormand–Prince), so that the
/// steps they cost stay of the order of [`MAX_STEPS`].
pub const MAX_DISTURBANCE_PERIODS: f64 = 1e6;

/// Largest number of steps accepted: the time tables hold about 180 bytes per step
/// (about 1.8 GB at this bound), and are built before the run starts.
pub const MAX_STEPS: usize = 10_000_000;
/// Most rejected steps in a row `simulation.max_rejections` may allow.
pub const MAX_REJECTIONS: u32 = 1000;
/// Longest `name` (of the scenario or of a finger) accepted, in characters.
pub const MAX_NAME: usize = 256;
/// Largest link length accepted, m: beyond it the kinematics' squares lose all precision.
pub const MAX_LINK: f64 = 1e3;

/// Fixed-length arrays that refuse a list of any other length (serde's own arrays let the
/// TOML reader drop extra elements silently).
pub(crate) mod exact {
    use serde::de::{Deserialize, Deserializer, Error};

    /// Exactly `N` numbers.
    pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        let len = v.len();
        v.try_into().map_err(|_| {
            D::Error::invalid_length(len, &format!("a list of exactly {N} numbers").as_str())
        })
    }

    /// An optional list of exactly `N` numbers.
    pub fn opt_array<'de, D: Deserializer<'de>, const N: usize>(
        d: D,
    ) -> Result<Option<[f64; N]>, D::Error> {
        match Option::<Vec<f64>>::deserialize(d)? {
            None => Ok(None),
            Some(v) => {
                let len = v.len();
                v.try_into().map(Some).map_err(|_| {
                    D::Error::invalid_length(
                        len,
                        &format!("a list of exactly {N} numbers").as_str(),
                    )
                })
            }
        }
    }
}

fn check_name(field: &str, name: &str) -> Result<(), ScenarioError> {
    let n = name.chars().count();
    if n > MAX_NAME {
        return Err(FieldError {
            field: field.into(),
            value: format!("a text of {n} characters"),
            bound: format!("at most {MAX_NAME} characters"),
        }
        .into());
    }
    Ok(())
}
/// Largest number of fingers accepted.
pub const MAX_FINGERS: usize = 16;

fn check_physical(field: &str, value: [f64; 3], p: ArmParams) -> Result<(), ScenarioError> {
    let ph = p.physicality();
    let failed = [
        (Inequality::Z3Positive, ph.z3),
        (Inequality::PositiveDefinite, ph.det_margin),
        (Inequality::PositiveMasses, ph.z1_margin),
    ]
    .into_iter()
    .find(|&(_, margin)| margin <= 0.0);
    match failed {
        None => Ok(()),
        Some((inequality, margin)) => Err(PhysicalityError {
            field: field.to_string(),
            value,
            z: p.z,
            inequality,
            margin,
        }
        .into()),
    }
}

/// A finger's `[hand.fingers.hysteresis]`: the operator's own bounds
/// ([`PrandtlIshlinskii::new`]), `width_scale`, and a force monotone in the pressure on the
/// operating branch (the design's assumption: the loading slope `ã_b + ς Σ_{j ≤ i} w_j` keeps
/// the sign of `ã_b`); without a declared branch (the sign-of-error rule) only the bounds.
fn check_hysteresis(
    i: usize,
    hs: &HysteresisSpec,
    truth: FingerGains,
    rule: BranchRule,
) -> Result<(), ScenarioError> {
    let at = format!("hand.fingers[{i}].hysteresis");
    non_negative(&format!("{at}.width_scale"), hs.width_scale)?;
    let pi = hs.operator().map_err(|e| FieldError {
        field: format!("{at}.{}", e.field),
        ..e
    })?;
    if let Some(b) = rule.operating() {
        let a = truth.on(b);
        for (j, s) in pi.loading_slopes().enumerate().skip(1) {
            let slope = a + s;
            if !(slope.is_finite() && slope * a.signum() > 0.0) {
                return Err(invalid(
                    format!("{at}.weights[{}]", j - 1),
                    hs.weights[j - 1],
                    format!(
                        "the true loading slope ã_b + ς Σ_(j ≤ {}) w_j = {slope:?} N/kPa (ã_b = \
                         {a:?}, ς = width_scale = {:?}) must be {} 0 on the operating ({}) \
                         branch: the force must stay monotone in the pressure there",
                        j - 1,
                        hs.width_scale,
                        if a > 0.0 { ">" } else { "<" },
                        b.name()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// A finger's `[hand.fingers.compensation]`: the model operator's own bounds, `width_scale`,
/// a declared operating branch (the compensator inverts the model on it), and a model force
/// strictly monotone in the pressure there (`a_b + ς_m Σ_{j ≤ i} w_j^m` keeps the sign of
/// `a_b`: what makes `Γ_m` invertible). Checked when the section is switched off too.
fn check_compensation(
    i: usize,
    f: &FingerSpec,
    cs: &CompensationSpec,
    rule: BranchRule,
) -> Result<(), ScenarioError> {
    let at = format!("hand.fingers[{i}].compensation");
    non_negative(&format!("{at}.width_scale"), cs.width_scale)?;
    let pi = cs
        .model_operator(f.hysteresis.as_ref())
        .map_err(|e| FieldError {
            field: format!("{at}.{}", e.field),
            ..e
        })?;
    let Some(b) = rule.operating() else {
        return Err(invalid(
            format!("{at}.enabled"),
            cs.enabled,
            "inverse compensation needs a declared operating branch (hand.branch = \
             \"positive\" or \"negative\"): the sign-of-error rule has none to invert on",
        ));
    };
    let a = f.model().on(b);
    for (j, s) in pi.loading_slopes().enumerate().skip(1) {
        let slope = a + s;
        if !(slope.is_finite() && slope * a.signum() > 0.0) {
            let value = match &cs.weights {
                Some(w) => w[j - 1],
                None => f.hysteresis.as_ref().map_or(f64::NAN, |h| h.weights[j - 1]),
            };
            return Err(invalid(
                format!("{at}.weights[{}]", j - 1),
                value,
                format!(
                    "the model's loading slope a_b + ς_m Σ_(j ≤ {}) w_j = {slope:?} N/kPa (a_b = \
                     {a:?}, ς_m = width_scale = {:?}) must be {} 0 on the operating ({}) \
                     branch: the compensator inverts the model, which must be strictly \
                     monotone there",
                    j - 1,
                    cs.width_scale,
                    if a > 0.0 { ">" } else { "<" },
                    b.name()
                ),
            ));
        }
    }
    Ok(())
}

impl ScenarioSpec {
    /// Checks every field against its bounds (the first violation is returned): each field
    /// alone, the work the `[simulation]` section and the disturbances imply, every value
    /// the `[uncertainty]` set can reach ([`ScenarioSpec::validate_uncertain_values`]) and
    /// the `[tune]` section. The one validation every command, the sweep and the Python
    /// package call (through [`Scenario::resolve`]).
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validate_fields()?;
        self.validate_uncertain_values()?;
        if let Some(t) = &self.tune {
            t.validate(self)?;
        }
        Ok(())
    }

    /// Every value each declared uncertain parameter can reach is one the scenario accepts:
    /// the ends of an interval, of a normal's bounds and of a list of values (the values a
    /// single field accepts form an interval, so its ends decide, except `hand.beta`, which
    /// must avoid 1: an interval or normal over 1 is refused, and so is a listed 1). Only
    /// the physicality of the true arm, which depends on the three `δ` together, is left to
    /// each sample (a sweep skips and counts a non-physical one).
    pub fn validate_uncertain_values(&self) -> Result<(), ScenarioError> {
        let fingers = self.hand.fingers.len();
        let params = self.uncertainty.for_fingers(fingers).resolve(fingers)?;
        if params.is_empty() {
            return Ok(());
        }
        // The scenario without its sets: cheap to copy, and its check does not recurse.
        let core = ScenarioSpec {
            name: String::new(),
            arm: self.arm.clone(),
            path: self.path,
            simulation: self.simulation,
            hand: self.hand.clone(),
            limits: self.limits,
            uncertainty: UncertaintySpec {
                parameters: Vec::new(),
                follows_hand: false,
                ..UncertaintySpec::default()
            },
            tune: None,
        };
        for (k, u) in params.iter().enumerate() {
            if let ParamId::FingerHysteresisScale { finger } = u.id {
                if self.hand.fingers[finger].hysteresis.is_none() {
                    return Err(invalid(
                        format!("uncertainty.parameters[{k}].name"),
                        u.id.name(),
                        format!("hand.fingers[{finger}] has no [hand.fingers.hysteresis] section"),
                    ));
                }
            }
            let (kind, value): (&str, String) = match &u.dist {
                Distribution::Interval(lo, hi) => ("interval", format!("{:?}", [*lo, *hi])),
                Distribution::Normal(n) => ("normal", format!("{n:?}")),
                Distribution::Values(v) => ("values", format!("{v:?}")),
            };
            let field = format!("uncertainty.parameters[{k}].{kind}");
            let at = |bound: String| -> ScenarioError {
                FieldError {
                    field: field.clone(),
                    value: if value.len() > 200 {
                        format!("a list of {} values", value.matches(',').count() + 1)
                    } else {
                        value.clone()
                    },
                    bound,
                }
                .into()
            };
            let (lo, hi) = u.dist.bounds();
            if u.id == ParamId::HandBeta {
                let one = |v: f64| (v - 1.0).abs() < 1e-12;
                let hits = match &u.dist {
                    Distribution::Values(v) => v.iter().copied().find(|&v| one(v)),
                    _ => (lo <= 1.0 && hi >= 1.0).then_some(1.0),
                };
                if let Some(v) = hits {
                    return Err(at(format!(
                        "reaches hand.beta = {v:?}, which the scenario rejects: B2⁻¹(e) = e / \
                         ((1 − β) a) is undefined at β = 1"
                    )));
                }
            }
            for v in [lo, hi] {
                let mut s = core.clone();
                u.id.set(&mut s, v);
                match s.validate_fields() {
                    Ok(()) | Err(ScenarioError::NonPhysical { .. }) => {}
                    Err(e) => {
                        return Err(at(format!(
                            "reaches {v:?}, which the scenario rejects: {e}"
                        )))
                    }
                }
            }
        }
        Ok(())
    }

    /// Every field alone and the work they imply, without the values of the `[uncertainty]`
    /// set and without `[tune]` (each bound of which is checked with this).
    pub fn validate_fields(&self) -> Result<(), ScenarioError> {
        check_name("name", &self.name)?;
        let a = &self.arm;
        for (field, l) in [("arm.l1", a.l1), ("arm.l2", a.l2)] {
            if positive(field, l)? > MAX_LINK {
                return Err(invalid(field, l, format!("must be ≤ {MAX_LINK:?} m")));
            }
        }
        for (i, &z) in a.z.iter().enumerate() {
            positive(&format!("arm.z[{i}]"), z)?;
        }
        for (i, &d) in a.delta.iter().enumerate() {
            let f = format!("arm.delta[{i}]");
            finite(&f, d)?;
            if d <= -1.0 {
                return Err(invalid(
                    f,
                    d,
                    "must be > −1 (Z̃ = (1 + δ) Z must stay positive)",
                ));
            }
        }
        check_physical("arm.z", a.z, ArmParams::new(a.z))?;
        check_physical("arm.delta", a.delta, ArmParams::new(a.z).perturbed(a.delta))?;
        non_negative("arm.kp", a.kp)?;
        non_negative("arm.kd", a.kd)?;
        non_negative("arm.ki", a.ki)?;
        finite("arm.disturbance.bias", a.disturbance.bias)?;
        finite("arm.disturbance.amplitude", a.disturbance.amplitude)?;
        non_negative("arm.disturbance.frequency", a.disturbance.frequency)?;
        finite("arm.factorization.kp", a.factorization.kp)?;
        finite("arm.factorization.kd", a.factorization.kd)?;
        finite("arm.factorization.ki", a.factorization.ki)?;
        let [lo, hi] = a.region.theta2;
        finite("arm.region.theta2[0]", lo)?;
        finite("arm.region.theta2[1]", hi)?;
        if lo < 0.0 {
            return Err(invalid("arm.region.theta2[0]", lo, "must be ≥ 0"));
        }
        if hi > core::f64::consts::PI || hi <= lo {
            return Err(invalid(
                "arm.region.theta2[1]",
                hi,
                format!("must be > arm.region.theta2[0] = {lo} and ≤ π"),
            ));
        }
        positive("arm.region.omega", a.region.omega)?;
        positive("arm.region.alpha", a.region.alpha)?;

        let p = &self.path;
        finite("path.scale", p.scale)?;
        finite("path.steepness", p.steepness)?;
        finite("path.centre", p.centre)?;
        finite("path.phase", p.phase)?;
        finite("path.x_start", p.x_start)?;
        finite("path.x_end", p.x_end)?;
        positive("path.t_move", p.t_move)?;

        let s = &self.simulation;
        let h = positive("simulation.step", s.step)?;
        let horizon = positive("simulation.horizon", s.horizon)?;
        let n = (horizon / h).round();
        if n > MAX_STEPS as f64 {
            return Err(invalid(
                "simulation.horizon",
                horizon,
                format!(
                    "with simulation.step = {h:?} s, horizon / step = {n:?} steps; at most \
                     {MAX_STEPS} are accepted"
                ),
            ));
        }
        if (n * h - horizon).abs() > 1e-9 * horizon.max(h) || n < 1.0 {
            return Err(invalid(
                "simulation.horizon",
                horizon,
                format!(
                    "must be a whole multiple of simulation.step = {h:?} s (horizon / step = {:?})",
                    horizon / h
                ),
            ));
        }
        let multiple = |field: &str, v: f64| -> Result<(), ScenarioError> {
            positive(field, v)?;
            let m = (v / h).round();
            if m < 1.0 || (m * h - v).abs() > 1e-9 * v.max(h) {
                return Err(invalid(
                    field,
                    v,
                    format!(
                        "must be a whole multiple of simulation.step = {h} s ({field} / step = {})",
                        v / h
                    ),
                ));
            }
            Ok(())
        };
        // A sample period past the horizon is never sampled again: the hand (or the arm)
        // would run open loop, and a huge one overflows the count of steps it spans.
        let within = |field: &str, v: f64| -> Result<(), ScenarioError> {
            multiple(field, v)?;
            if v > horizon * (1.0 + 1e-12) {
                return Err(invalid(
                    field,
                    v,
                    format!("must be ≤ simulation.horizon = {horizon:?} s"),
                ));
            }
            Ok(())
        };
        if let Some(v) = s.hand_period {
            within("simulation.hand_period", v)?;
        }
        if let Some(v) = s.arm_period {
            within("simulation.arm_period", v)?;
        }
        for (field, v) in [("simulation.rtol", s.rtol), ("simulation.atol", s.atol)] {
            positive(field, v)?;
        }
        if s.rtol >= 1.0 {
            return Err(invalid("simulation.rtol", s.rtol, "must be < 1"));
        }
        positive("simulation.max_step", s.max_step)?;
        // The error-controlled integrator takes at least horizon / max_step steps.
        let least = horizon / s.max_step;
        if s.method == IntegrationMethod::Dopri5 && least > MAX_STEPS as f64 {
            return Err(invalid(
                "simulation.max_step",
                s.max_step,
                format!(
                    "with simulation.horizon = {horizon:?} s, horizon / max_step = {least:.4e} \
                     integrator steps at least; at most {MAX_STEPS} are accepted (max_step ≥ \
                     {:.4e} s)",
                    horizon / MAX_STEPS as f64
                ),
            ));
        }
        positive("simulation.min_step", s.min_step)?;
        if s.min_step >= s.max_step {
            return Err(invalid(
                "simulation.min_step",
                s.min_step,
                format!("must be < simulation.max_step = {} s", s.max_step),
            ));
        }
        if s.max_rejections == 0 || s.max_rejections > MAX_REJECTIONS {
            return Err(invalid(
                "simulation.max_rejections",
                s.max_rejections,
                format!("must be in 1 ..= {MAX_REJECTIONS}"),
            ));
        }
        non_negative("simulation.settle_time", s.settle_time)?;
        if s.settle_time > horizon {
            return Err(invalid(
                "simulation.settle_time",
                s.settle_time,
                format!("must be ≤ simulation.horizon = {horizon:?} s"),
            ));
        }

        let hd = &self.hand;
        let beta = finite("hand.beta", hd.beta)?;
        if (beta - 1.0).abs() < 1e-12 {
            return Err(invalid(
                "hand.beta",
                beta,
                "must differ from 1: B2⁻¹(e) = e / ((1 − β) a) is undefined at β = 1",
            ));
        }
        finite("hand.disturbance.bias", hd.disturbance.bias)?;
        finite("hand.disturbance.amplitude", hd.disturbance.amplitude)?;
        non_negative("hand.disturbance.frequency", hd.disturbance.frequency)?;
        let r = &hd.reference;
        finite("hand.reference.preload", r.preload)?;
        finite("hand.reference.peak", r.peak)?;
        finite("hand.reference.rise_start", r.rise_start)?;
        positive("hand.reference.rise_time", r.rise_time)?;
        finite("hand.reference.fall_start", r.fall_start)?;
        positive("hand.reference.fall_time", r.fall_time)?;
        if hd.fingers.is_empty() || hd.fingers.len() > MAX_FINGERS {
            return Err(invalid(
                "hand.fingers",
                hd.fingers.len(),
                format!("the hand needs 1 to {MAX_FINGERS} fingers"),
            ));
        }
        for (i, f) in hd.fingers.iter().enumerate() {
            check_name(&format!("hand.fingers[{i}].name"), &f.name)?;
            let g = format!("hand.fingers[{i}].gains");
            let d = format!("hand.fingers[{i}].delta");
            finite(&g, f.gains[0])?;
            finite(&g, f.gains[1])?;
            finite(&d, f.delta[0])?;
            finite(&d, f.delta[1])?;
            if f.gains[0] <= 0.0 {
                return Err(invalid(&g, f.gains, format!(
                    "the positive-branch gain a_1 = {:?} must be > 0 (force grows with positive pressure)", f.gains[0])));
            }
            if f.gains[1] >= 0.0 {
                return Err(invalid(&g, f.gains, format!(
                    "the negative-branch gain a_2 = {:?} must be < 0 (force grows as pressure falls below 0)", f.gains[1])));
            }
            let t = f.truth();
            if t.positive <= 0.0 {
                return Err(invalid(
                    &d,
                    f.delta,
                    format!(
                        "the true positive-branch gain a_1 + Δ_1 = {:?} must be > 0",
                        t.positive
                    ),
                ));
            }
            if t.negative >= 0.0 {
                return Err(invalid(
                    &d,
                    f.delta,
                    format!(
                        "the true negative-branch gain a_2 + Δ_2 = {:?} must be < 0",
                        t.negative
                    ),
                ));
            }
            if let Some(hs) = &f.hysteresis {
                check_hysteresis(i, hs, t, hd.branch)?;
            }
            if let Some(cs) = &f.compensation {
                check_compensation(i, f, cs, hd.branch)?;
            }
        }
        let l = &self.limits;
        positive("limits.max_joint_speed", l.max_joint_speed)?;
        positive("limits.max_force", l.max_force)?;
        positive("limits.max_pressure", l.max_pressure)?;
        // The arm's disturbance enters the integrated dynamics: Dormand–Prince resolves any
        // frequency with its own steps (a few tens a period), so what bounds its work is the
        // number of periods over the horizon; RK4 steps on the output grid, which must then
        // hold at least two samples a period (a faster sine is not integrated but aliased).
        // The hand's disturbance is only sampled, on the output grid: the same two samples.
        let nyquist = 0.5 / h;
        let f_arm = a.disturbance.frequency;
        match s.method {
            IntegrationMethod::Dopri5 => {
                let bound = MAX_DISTURBANCE_PERIODS / horizon;
                if f_arm > bound {
                    return Err(invalid(
                        "arm.disturbance.frequency",
                        f_arm,
                        format!(
                            "must be ≤ {MAX_DISTURBANCE_PERIODS:e} periods / simulation.horizon = \
                             {bound:?} Hz: each period costs the integrator tens of steps"
                        ),
                    ));
                }
            }
            IntegrationMethod::Rk4 => {
                if f_arm > nyquist {
                    return Err(invalid(
                        "arm.disturbance.frequency",
                        f_arm,
                        format!(
                            "must be ≤ 1 / (2 · simulation.step) = {nyquist:?} Hz with \
                             method = \"rk4\", which steps on the output grid: at least two \
                             steps a period"
                        ),
                    ));
                }
            }
        }
        let f_hand = self.hand.disturbance.frequency;
        if f_hand > nyquist {
            return Err(invalid(
                "hand.disturbance.frequency",
                f_hand,
                format!(
                    "must be ≤ 1 / (2 · simulation.step) = {nyquist:?} Hz: the hand loop samples \
                     it on the output grid, at least two samples a period"
                ),
            ));
        }
        self.uncertainty
            .for_fingers(hd.fingers.len())
            .resolve(hd.fingers.len())?;
        Ok(())
    }
}

/// A [`ParamId`] names a field of a [`ScenarioSpec`]; its accessors live beside the spec so
/// that `uncertainty` does not depend on `scenario`.
impl ParamId {
    /// The field's value in `spec`; `None` for a finger the spec does not have, or an
    /// `arm_period` it does not declare.
    pub fn get(&self, spec: &ScenarioSpec) -> Option<f64> {
        Some(match *self {
            ParamId::ArmDelta(i) => spec.arm.delta[i],
            ParamId::FingerDelta { finger, branch } => spec.hand.fingers.get(finger)?.delta[branch],
            ParamId::FingerHysteresisScale { finger } => {
                spec.hand
                    .fingers
                    .get(finger)?
                    .hysteresis
                    .as_ref()?
                    .width_scale
            }
            ParamId::ArmDisturbanceBias => spec.arm.disturbance.bias,
            ParamId::ArmDisturbanceAmplitude => spec.arm.disturbance.amplitude,
            ParamId::HandDisturbanceBias => spec.hand.disturbance.bias,
            ParamId::HandDisturbanceAmplitude => spec.hand.disturbance.amplitude,
            ParamId::ArmKp => spec.arm.kp,
            ParamId::ArmKd => spec.arm.kd,
            ParamId::ArmKi => spec.arm.ki,
            ParamId::HandBeta => spec.hand.beta,
            ParamId::ArmPeriod => spec.simulation.arm_period?,
        })
    }

    /// Sets the field in `spec` (a finger the spec does not have is ignored; validation of
    /// the uncertainty set rejects it first).
    pub fn set(&self, spec: &mut ScenarioSpec, v: f64) {
        match *self {
            ParamId::ArmDelta(i) => spec.arm.delta[i] = v,
            ParamId::FingerDelta { finger, branch } => {
                if let Some(f) = spec.hand.fingers.get_mut(finger) {
                    f.delta[branch] = v;
                }
            }
            ParamId::FingerHysteresisScale { finger } => {
                if let Some(h) = spec
                    .hand
                    .fingers
                    .get_mut(finger)
                    .and_then(|f| f.hysteresis.as_mut())
                {
                    h.width_scale = v;
                }
            }
            ParamId::ArmDisturbanceBias => spec.arm.disturbance.bias = v,
            ParamId::ArmDisturbanceAmplitude => spec.arm.disturbance.amplitude = v,
            ParamId::HandDisturbanceBias => spec.hand.disturbance.bias = v,
            ParamId::HandDisturbanceAmplitude => spec.hand.disturbance.amplitude = v,
            ParamId::ArmKp => spec.arm.kp = v,
            ParamId::ArmKd => spec.arm.kd = v,
            ParamId::ArmKi => spec.arm.ki = v,
            ParamId::HandBeta => spec.hand.beta = v,
            ParamId::ArmPeriod => {
                let h = spec.simulation.step;
                // Quantised to the output grid, so that every sampled period is a valid one;
                // a non-finite or non-positive value is kept as is for validation to reject.
                spec.simulation.arm_period = Some(if v.is_finite() && v > 0.0 && h > 0.0 {
                    (v / h).round().max(1.0) * h
                } else {
                    v
                });
            }
        }
    }
}

/// Signals that are the same for every run of a scenario, on the grid of RK4 stages.
///
/// The arm's tables have `2n + 1` entries at `t_j = j h / 2` (RK4 evaluates the inner loop
/// at `t_k`, `t_k + h/2` and `t_k + h`); the hand's have `n + 1` entries at `t_k = k h`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    /// `2 / h`, for the index of a stage time (1/s).
    pub inv_half_step: f64,
    /// The joint reference `r1(t_j)` (rad, rad/s, rad/s²).
    pub r1: Vec<Jet>,
    /// The feedforward `D1(r1)(t_j)` on the model (N·m).
    pub feedforward: Vec<Vec2>,
    /// `sin(2π f t_j)` of the disturbance torque (`τ_d = bias + amplitude · this`, both
    /// joints), so that bias and amplitude may vary between runs that share the tables.
    pub tau_d_unit: Vec<f64>,
    /// `cos(2π f t_j)` of the disturbance torque, for [`Tables::tau_d_unit_at`].
    pub tau_d_cos: Vec<f64>,
    /// `2π f` of the disturbance torque (rad/s).
    pub tau_d_omega: f64,
    /// The desired endpoint `p_d(t_k)` (m).
    pub p_ref: Vec<Vec2>,
    /// The force reference `r2(t_k)` (N).
    pub r2: Vec<f64>,
    /// `sin(2π f t_k)` of the pressure disturbance (`u2d = bias + amplitude · this`).
    pub u2d_unit: Vec<f64>,
    /// The times inside the horizon where the reference's higher derivatives jump (the end
    /// of the time law, `T_move`), in increasing order (s). The interpolation never
    /// reaches across one, and the error-controlled integrator never steps across one.
    pub breaks: Vec<f64>,
    /// How far [`Tables::interpolate`] is from the reference functions, measured at
    /// resolve time at the midpoint of every half-step interval.
    pub interpolation_error: InterpolationError,
    /// Each break in half steps `u_b = b · inv_half_step`, with `⌊u_b⌋` and `⌈u_b⌉`: made
    /// once here so that [`Tables::interpolate`], on the hot path, calls no `floor` or
    /// `ceil` (the same values as computing them there).
    break_nodes: Vec<BreakNode>,
    /// `1 / inv_half_step` (s), made once: [`Tables::tau_d_unit_at`] needs it at every
    /// right-hand side, and a division there cost more than the rest of its arithmetic.
    half_step: f64,
    /// [`Tables::interpolate`]'s polynomials, one per half-step interval (empty when the
    /// tables do not interpolate); see [`Piecewise`].
    piecewise: Piecewise,
}

/// The eight channels `r1.w`, `r1.dw`, `r1.ddw` (two joints each) and `D1(r1)` as one
/// polynomial of degree 5 per half-step interval `[j, j + 1]` (in half steps), in powers of
/// `σ = u − j`: the Lagrange interpolant of the six-node stencil [`Tables::interpolate_lagrange`]
/// uses on that interval, expanded once at resolve time so that the hot path is five Horner
/// steps over the channels side by side (no weights, no stencil search). An interval that
/// holds a break has a second polynomial for the part past it.
#[derive(Debug, Clone, PartialEq, Default)]
struct Piecewise {
    /// `coef[j][k][c]`: the coefficient of `σ^k` of channel `c` on interval `j`.
    coef: Vec<[[f64; 8]; 6]>,
    /// `(j, u_b, coefficients)`: interval `j` past the break at `u_b`.
    splits: Vec<(usize, f64, [[f64; 8]; 6])>,
}

/// `Σ c[k] σ^k`, channel by channel, by Horner's rule in any number of [`Lanes`] (lane `i`
/// evaluates its own coefficients at its own `σ`): the one evaluation of
/// [`Tables::interpolate`], on one sample and in a sweep's lanes.
#[inline(always)]
pub(crate) fn horner<T: Lanes>(c: &[[T; 8]; 6], sigma: T) -> [T; 8] {
    let mut acc = c[5];
    for ck in c[..5].iter().rev() {
        for (a, &x) in acc.iter_mut().zip(ck) {
            *a = *a * sigma + x;
        }
    }
    acc
}

/// The monomial coefficients in `σ` of the Lagrange basis polynomials `ℓ_m` (`m = 0..5`) of
/// the six nodes at `σ_m = m − o`.
fn lagrange_basis(o: f64) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    for (m, row) in out.iter_mut().enumerate() {
        // ∏_{l≠m} (σ − σ_l) / (σ_m − σ_l), multiplied out factor by factor.
        let mut poly = [0.0; 6];
        poly[0] = 1.0;
        let mut den = 1.0;
        let mut deg = 0;
        for l in 0..6 {
            if l == m {
                continue;
            }
            let root = l as f64 - o;
            for k in (0..=deg).rev() {
                poly[k + 1] += poly[k];
                poly[k] *= -root;
            }
            deg += 1;
            den *= m as f64 - l as f64;
        }
        for k in 0..6 {
            row[k] = poly[k] / den;
        }
    }
    out
}

/// A break of the reference in half steps, and the nodes on either side of it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BreakNode {
    u: f64,
    floor: usize,
    ceil: usize,
}

/// The largest difference between [`Tables::interpolate`] and the reference functions
/// themselves, over the midpoints of every half-step interval of the horizon (where the
/// interpolation error of a degree-5 polynomial is largest).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct InterpolationError {
    /// In `θd` (rad).
    #[serde(rename = "theta_rad")]
    pub w: f64,
    /// In `θ̇d` (rad/s).
    #[serde(rename = "theta_dot_rad_s")]
    pub dw: f64,
    /// In `θ̈d` (rad/s²).
    #[serde(rename = "theta_ddot_rad_s2")]
    pub ddw: f64,
    /// In the feedforward `D1(r1)` (N·m).
    #[serde(rename = "feedforward_nm")]
    pub feedforward: f64,
}

impl InterpolationError {
    /// The largest of the four, each in its own unit.
    pub fn largest(&self) -> f64 {
        self.w.max(self.dw).max(self.ddw).max(self.feedforward)
    }
}

/// The largest distance of the tables' interpolation from the reference functions, as a
/// fraction of the absolute tolerance, at which the error-controlled integrator reads the
/// interpolation instead of evaluating the functions at every stage.
pub const INTERPOLATION_TOLERANCE: f64 = 1e-2;

impl Tables {
    /// `r1(t)` and `D1(r1)(t)` at any `t` in `[0, T]`, by degree-5 Lagrange interpolation of
    /// the half-step tables on the six nodes around `t`, all on `t`'s side of every break
    /// (one-sided at the ends and at the breaks): what an
    /// error-controlled integrator reads at its stage times. Evaluated from the stencil's
    /// polynomials, expanded once per half-step interval when the tables are built (in
    /// powers of the offset from the interval's left node, so a node's value is returned
    /// as stored) by Horner's rule; [`Tables::interpolate_lagrange`] is the same
    /// interpolant from its Lagrange weights, and a test holds the two together. Written
    /// out here (rather than taken from an interpolation crate) because it is on the hot
    /// path: one offset serves all eight channels, and nothing is allocated.
    ///
    /// The tables hold `joint_reference` and `D1` exactly at the nodes; between them the
    /// interpolant's distance from the functions is [`Tables::interpolation_error`].
    /// Needs at least six nodes (callers check [`Tables::interpolates`]).
    #[inline]
    pub fn interpolate(&self, t: f64) -> (Jet, Vec2) {
        if self.piecewise.coef.is_empty() {
            return self.interpolate_lagrange(t);
        }
        let (c, sigma) = self.piece_at(t);
        let acc = horner(c, sigma);
        let r = Jet::new(
            Vec2::new(acc[0], acc[1]),
            Vec2::new(acc[2], acc[3]),
            Vec2::new(acc[4], acc[5]),
            Vec2::zeros(),
        );
        (r, Vec2::new(acc[6], acc[7]))
    }

    /// The polynomial [`Tables::interpolate`] evaluates at `t` and its argument `σ ∈ [0, 1)`
    /// (past the last interval, beyond 1): the coefficients of `σ^k`, channel by channel
    /// (`r1`, `ṙ1`, `r̈1`, `D1(r1)`, two joints each). Needs the piecewise form (six nodes or
    /// more; [`Tables::interpolates`]).
    #[inline]
    pub(crate) fn piece_at(&self, t: f64) -> (&[[f64; 8]; 6], f64) {
        let u = (t * self.inv_half_step).max(0.0);
        let last = self.piecewise.coef.len() - 1;
        let j = (u as usize).min(last);
        let sigma = u - j as f64;
        let mut c = &self.piecewise.coef[j];
        for (js, ub, cs) in &self.piecewise.splits {
            if *js == j && u >= *ub {
                c = cs;
            }
        }
        (c, sigma)
    }

    /// The stencil interpolation [`Tables::interpolate`]'s polynomials are expanded from,
    /// evaluated directly (Lagrange weights at `t`): the definition the hot path is tested
    /// against.
    pub fn interpolate_lagrange(&self, t: f64) -> (Jet, Vec2) {
        let u = (t * self.inv_half_step).max(0.0);
        let (lo, hi) = self.piece(u);
        // The stencil j0..j0+5 around u, shifted inside its piece at the piece's ends.
        let j0 = (u as usize).saturating_sub(2).clamp(lo, hi - 5);
        let s = u - j0 as f64;
        let d = [s, s - 1.0, s - 2.0, s - 3.0, s - 4.0, s - 5.0];
        // Lagrange weights ∏_{l≠m} (s − l)/(m − l): prefix and suffix products over the
        // other nodes, divided by the constant denominators of six unit-spaced nodes.
        let mut pre = [1.0; 6];
        let mut suf = [1.0; 6];
        for m in 1..6 {
            pre[m] = pre[m - 1] * d[m - 1];
            suf[5 - m] = suf[6 - m] * d[6 - m];
        }
        const INV_DEN: [f64; 6] = [
            -1.0 / 120.0,
            1.0 / 24.0,
            -1.0 / 12.0,
            1.0 / 12.0,
            -1.0 / 24.0,
            1.0 / 120.0,
        ];
        // Summed as the nearest node plus weighted differences from it, so that a node is
        // returned exactly (every other weight is then exactly 0) and constant data stay
        // exactly constant (a sum of weights off 1 by round-off would move an arm held at
        // rest).
        let b = ((s + 0.5) as usize).min(5);
        let base = &self.r1[j0 + b];
        let ff_base = self.feedforward[j0 + b];
        let z = Vec2::zeros();
        let mut r = Jet::new(base.w, base.dw, base.ddw, z);
        let mut ff = ff_base;
        for m in 0..6 {
            if m == b {
                continue;
            }
            let wm = pre[m] * suf[m] * INV_DEN[m];
            let node = &self.r1[j0 + m];
            r.w += (node.w - base.w) * wm;
            r.dw += (node.dw - base.dw) * wm;
            r.ddw += (node.ddw - base.ddw) * wm;
            ff += (self.feedforward[j0 + m] - ff_base) * wm;
        }
        (r, ff)
    }

    /// The index of the node nearest to time `t` ≥ 0 (s), clamped to the table: where RK4's
    /// stage times read the tables.
    #[inline]
    pub fn index(&self, t: f64) -> usize {
        // t ≥ 0, so adding ½ and truncating rounds to nearest, without a libm call.
        ((t * self.inv_half_step + 0.5) as usize).min(self.r1.len() - 1)
    }

    /// [`Piecewise`] for these tables: on each interval `j`, the stencil
    /// [`Tables::interpolate_lagrange`] takes for `u ∈ [j, j + 1)`, as `y_b + Σ (y_m − y_b) ℓ_m`
    /// around its node `b` nearest to `j` (so that a node is its value exactly and constant
    /// data stay exactly constant, as there).
    fn expand(&self) -> Piecewise {
        let channels = |i: usize| -> [f64; 8] {
            let (r, f) = (&self.r1[i], &self.feedforward[i]);
            [
                r.w[0], r.w[1], r.dw[0], r.dw[1], r.ddw[0], r.ddw[1], f[0], f[1],
            ]
        };
        let mut bases: Vec<(i64, [[f64; 6]; 6])> = Vec::new();
        let mut poly = |j: usize, u: f64| -> [[f64; 8]; 6] {
            let (lo, hi) = self.piece(u);
            let j0 = j.saturating_sub(2).clamp(lo, hi - 5);
            let o = j as i64 - j0 as i64;
            let basis = match bases.iter().find(|(oo, _)| *oo == o) {
                Some((_, b)) => *b,
                None => {
                    let b = lagrange_basis(o as f64);
                    bases.push((o, b));
                    b
                }
            };
            let b = o.clamp(0, 5) as usize;
            let yb = channels(j0 + b);
            let mut c = [[0.0; 8]; 6];
            c[0] = yb;
            for (m, lm) in basis.iter().enumerate() {
                if m == b {
                    continue;
                }
                let ym = channels(j0 + m);
                for (k, ck) in c.iter_mut().enumerate() {
                    for ch in 0..8 {
                        ck[ch] += (ym[ch] - yb[ch]) * lm[k];
                    }
                }
            }
            c
        };
        let intervals = self.r1.len() - 1;
        let coef = (0..intervals).map(|j| poly(j, j as f64)).collect();
        let splits = self
            .break_nodes
            .iter()
            .filter(|b| b.floor != b.ceil && b.floor < intervals)
            .map(|b| (b.floor, b.u, poly(b.floor, b.u)))
            .collect();
        Piecewise { coef, splits }
    }

    /// The first and last node of the smooth piece that holds `u` (in half steps).
    #[inline]
    fn piece(&self, u: f64) -> (usize, usize) {
        let (mut lo, mut hi) = (0, self.r1.len() - 1);
        for b in &self.break_nodes {
            if u < b.u {
                hi = hi.min(b.floor);
                break;
            }
            lo = b.ceil;
        }
        (lo, hi)
    }

    /// `sin(2π f t)` of the disturbance torque at any `t` in `[0, T]`: from the nearest node
    /// `t_j` by the angle-addition formula, `sin(ω t_j) cos(ω δ) + cos(ω t_j) sin(ω δ)` with
    /// `δ = t − t_j`, the small angle's sine and cosine by their Taylor series (to 1e-19
    /// for `|ω δ| ≤ 0.2`, which `|δ| ≤ h/4` keeps when `ω h ≤ 0.8`); by `f64::sin` on a
    /// coarser grid. Written out (rather than calling `sin`) because it is on the hot path:
    /// about a fifth of an error-controlled run's time went to `sin`.
    #[inline]
    pub fn tau_d_unit_at(&self, t: f64) -> f64 {
        let half = self.half_step;
        if self.tau_d_omega * half > 0.4 {
            return (self.tau_d_omega * t).sin();
        }
        let j = self.index(t.max(0.0));
        let x = self.tau_d_omega * (t - j as f64 * half);
        let x2 = x * x;
        // sin x = x (1 − x²/3! + x⁴/5! − …), cos x = 1 − x²/2! + x⁴/4! − …, Horner form.
        // Reciprocal constants: a division costs several multiplications.
        const S: [f64; 5] = [1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0, 1.0 / 110.0];
        const C: [f64; 6] = [
            1.0 / 2.0,
            1.0 / 12.0,
            1.0 / 30.0,
            1.0 / 56.0,
            1.0 / 90.0,
            1.0 / 132.0,
        ];
        let mut sin = 1.0;
        for c in S.iter().rev() {
            sin = 1.0 - x2 * c * sin;
        }
        let sin = x * sin;
        let mut cos = 1.0;
        for c in C.iter().rev() {
            cos = 1.0 - x2 * c * cos;
        }
        self.tau_d_unit[j] * cos + self.tau_d_cos[j] * sin
    }

    /// Whether every smooth piece of the tables has the six nodes [`Tables::interpolate`]
    /// needs.
    pub fn interpolates(&self) -> bool {
        let last = self.r1.len() as f64 - 1.0;
        let mut edges = vec![0.0];
        for &b in &self.breaks {
            let ub = b * self.inv_half_step;
            edges.push(ub.floor());
            edges.push(ub.ceil());
        }
        edges.push(last);
        edges.chunks(2).all(|p| p[1] - p[0] >= 5.0)
    }

    /// The first break after `t` (s), if any.
    pub fn next_break(&self, t: f64) -> Option<f64> {
        self.breaks.iter().copied().find(|&b| b > t)
    }
}

/// A validated scenario with its tables: ready to simulate, and impossible to make invalid.
#[derive(Debug, Clone)]
pub struct Scenario {
    spec: ScenarioSpec,
    n: usize,
    tables: Arc<Tables>,
    /// The joint reference the tables were built from.
    reference: Arc<dyn JointReference>,
    /// Whether it was supplied ([`Scenario::resolve_with_reference`]) rather than the
    /// spec's tanh path.
    supplied: bool,
}

impl PartialEq for Scenario {
    /// The same spec and tables, and the same reference (the spec's path, or the very same
    /// supplied one).
    fn eq(&self, other: &Scenario) -> bool {
        self.spec == other.spec
            && self.n == other.n
            && self.tables == other.tables
            && self.supplied == other.supplied
            && (!self.supplied || Arc::ptr_eq(&self.reference, &other.reference))
    }
}

impl Scenario {
    /// Validates `spec` and builds its tables.
    /// Without a declared uncertainty set ([`UncertaintySpec::follows_hand`]), the
    /// scenario's set is the paper's for the fingers `spec.hand` has.
    pub fn resolve(spec: ScenarioSpec) -> Result<Scenario, ScenarioError> {
        let reference = Arc::new(TanhReference {
            links: Links {
                l1: spec.arm.l1,
                l2: spec.arm.l2,
            },
            path: path_of(&spec.path),
        });
        Scenario::build(spec, reference, false)
    }

    /// Like [`Scenario::resolve`], with the joint reference `reference` instead of the
    /// spec's tanh path (`[path]` is then not used; the initial state is still at rest at
    /// `r1(0)` unless the simulator is started elsewhere,
    /// `Simulator::starting_from`). The reference is tabulated here; a value
    /// it cannot give, or that is not finite, is an error naming the time.
    pub fn resolve_with_reference(
        spec: ScenarioSpec,
        reference: Arc<dyn JointReference>,
    ) -> Result<Scenario, ScenarioError> {
        Scenario::build(spec, reference, true)
    }

    fn build(
        mut spec: ScenarioSpec,
        reference: Arc<dyn JointReference>,
        supplied: bool,
    ) -> Result<Scenario, ScenarioError> {
        spec.uncertainty = spec.uncertainty.for_fingers(spec.hand.fingers.len());
        spec.validate()?;
        let h = spec.simulation.step;
        let n = (spec.simulation.horizon / h).round() as usize;
        let links = Links {
            l1: spec.arm.l1,
            l2: spec.arm.l2,
        };
        let at = |t: f64| -> Result<Jet, ReferenceError> {
            let r = reference.at(t)?;
            let finite = [r.w, r.dw, r.ddw]
                .iter()
                .all(|v| v.iter().all(|x| x.is_finite()));
            if finite {
                Ok(r)
            } else {
                Err(ReferenceError::NotFinite { t })
            }
        };
        let d1 = D1 {
            model: ArmParams::new(spec.arm.z),
        };
        let half = 0.5 * h;
        let mut r1 = Vec::with_capacity(2 * n + 1);
        let mut feedforward = Vec::with_capacity(2 * n + 1);
        let mut tau_d_unit = Vec::with_capacity(2 * n + 1);
        let tau_d_omega = 2.0 * core::f64::consts::PI * spec.arm.disturbance.frequency;
        let mut tau_d_cos = Vec::with_capacity(2 * n + 1);
        for j in 0..=2 * n {
            let t = j as f64 * half;
            let r = at(t)?;
            feedforward.push(d1.apply(&r));
            r1.push(r);
            tau_d_unit.push(spec.arm.disturbance.unit(t));
            tau_d_cos.push((tau_d_omega * t).cos());
        }
        let times = (0..=n).map(|k| k as f64 * h);
        let p_ref = times
            .clone()
            .map(|t| reference.endpoint(&links, t))
            .collect::<Result<_, _>>()?;
        let r2 = times.clone().map(|t| spec.hand.reference.at(t)).collect();
        let u2d_unit = times.map(|t| spec.hand.disturbance.unit(t)).collect();
        let mut tables = Tables {
            inv_half_step: 1.0 / half,
            r1,
            feedforward,
            tau_d_unit,
            tau_d_cos,
            tau_d_omega,
            p_ref,
            r2,
            u2d_unit,
            breaks: {
                let horizon = spec.simulation.horizon;
                let mut b: Vec<f64> = reference
                    .breaks()
                    .into_iter()
                    .filter(|&b| b > 0.0 && b < horizon)
                    .collect();
                b.sort_by(f64::total_cmp);
                b.dedup();
                b
            },
            interpolation_error: InterpolationError::default(),
            break_nodes: Vec::new(),
            half_step: 0.0,
            piecewise: Piecewise::default(),
        };
        tables.half_step = 1.0 / tables.inv_half_step;
        tables.break_nodes = tables
            .breaks
            .iter()
            .map(|&b| {
                let u = b * tables.inv_half_step;
                BreakNode {
                    u,
                    floor: u.floor() as usize,
                    ceil: u.ceil() as usize,
                }
            })
            .collect();
        if tables.interpolates() {
            tables.piecewise = tables.expand();
            let mut e = InterpolationError::default();
            for j in 0..2 * n {
                let t = (j as f64 + 0.5) * half;
                let r = at(t)?;
                let (ri, ffi) = tables.interpolate(t);
                let far = |a: Vec2, b: Vec2| (a - b).abs().max();
                e.w = e.w.max(far(ri.w, r.w));
                e.dw = e.dw.max(far(ri.dw, r.dw));
                e.ddw = e.ddw.max(far(ri.ddw, r.ddw));
                e.feedforward = e.feedforward.max(far(ffi, d1.apply(&r)));
            }
            tables.interpolation_error = e;
        }
        Ok(Scenario {
            spec,
            n,
            tables: Arc::new(tables),
            reference,
            supplied,
        })
    }

    /// Another scenario that shares this one's tables when the fields they depend on (links,
    /// model `Z`, path, step, horizon, disturbance frequencies, force reference) are the
    /// same, and builds its own otherwise. A sweep varies the uncertain parameters this way
    /// without recomputing the joint reference or the feedforward.
    /// A supplied joint reference is kept.
    pub fn with_spec(&self, spec: ScenarioSpec) -> Result<Scenario, ScenarioError> {
        if tables_key(&spec) != tables_key(&self.spec) {
            return if self.supplied {
                Scenario::resolve_with_reference(spec, Arc::clone(&self.reference))
            } else {
                Scenario::resolve(spec)
            };
        }
        spec.validate()?;
        Ok(Scenario {
            spec,
            n: self.n,
            tables: Arc::clone(&self.tables),
            reference: Arc::clone(&self.reference),
            supplied: self.supplied,
        })
    }

    /// The joint reference `r1` the scenario follows (the spec's tanh path, or the one
    /// supplied).
    pub fn joint_reference(&self) -> &dyn JointReference {
        &*self.reference
    }

    /// The joint reference, shared (for a controller that outlives the borrow).
    pub fn joint_reference_arc(&self) -> Arc<dyn JointReference> {
        Arc::clone(&self.reference)
    }

    /// Whether the joint reference was supplied rather than the spec's `[path]`.
    pub fn has_supplied_reference(&self) -> bool {
        self.supplied
    }

    /// Whether two scenarios share their tables (one was made from the other by
    /// [`Scenario::with_spec`]).
    pub fn shares_tables_with(&self, other: &Scenario) -> bool {
        Arc::ptr_eq(&self.tables, &other.tables)
    }

    /// The reference scenario of `scenario.md`.
    pub fn paper() -> Scenario {
        Scenario::resolve(ScenarioSpec::default()).expect("the default scenario is valid")
    }

    /// The specification it was resolved from.
    pub fn spec(&self) -> &ScenarioSpec {
        &self.spec
    }
    /// The tables.
    pub fn tables(&self) -> &Tables {
        &self.tables
    }
    /// Step `h` (s).
    pub fn step(&self) -> f64 {
        self.spec.simulation.step
    }
    /// The hand's sample period as a number of output steps (≥ 1).
    pub fn hand_every(&self) -> usize {
        self.spec
            .simulation
            .hand_period
            .map_or(1, |v| (v / self.step()).round() as usize)
    }
    /// The digital arm law's sample period as a number of output steps, if it has one.
    pub fn arm_every(&self) -> Option<usize> {
        self.spec
            .simulation
            .arm_period
            .map(|v| (v / self.step()).round() as usize)
    }
    /// Number of steps `n`; there are `n + 1` samples.
    pub fn steps(&self) -> usize {
        self.n
    }
    /// Number of samples `n + 1`.
    pub fn samples(&self) -> usize {
        self.n + 1
    }
    /// Link lengths.
    pub fn links(&self) -> Links {
        Links {
            l1: self.spec.arm.l1,
            l2: self.spec.arm.l2,
        }
    }
    /// The endpoint path.
    pub fn path(&self) -> TanhPath {
        path_of(&self.spec.path)
    }
    /// The model parameters `Z`.
    pub fn arm_model(&self) -> ArmParams {
        ArmParams::new(self.spec.arm.z)
    }
    /// The true parameters `Z̃ = (1 + δ) Z`.
    pub fn arm_truth(&self) -> ArmParams {
        self.arm_model().perturbed(self.spec.arm.delta)
    }
    /// The inner loop's operators.
    pub fn arm_rcf(&self) -> ArmRcf {
        let a = &self.spec.arm;
        ArmRcf {
            a1: A1 {
                kp: Vec2::repeat(a.kp),
                kd: Vec2::repeat(a.kd),
                ki: Vec2::repeat(a.ki),
            },
            d1: D1 {
                model: self.arm_model(),
            },
        }
    }
    /// The factorization `check` analyses (the same controller as [`Scenario::arm_rcf`]).
    pub fn arm_factorization(&self) -> ArmFactorization {
        let f = &self.spec.arm.factorization;
        ArmFactorization {
            rcf: self.arm_rcf(),
            inner: A1 {
                kp: Vec2::repeat(f.kp),
                kd: Vec2::repeat(f.kd),
                ki: Vec2::repeat(f.ki),
            },
        }
    }
    /// One closed-loop channel per finger, at `d̂ = 0`.
    pub fn finger_channels(&self) -> Vec<FingerChannel> {
        let h = &self.spec.hand;
        h.fingers
            .iter()
            .map(|f| {
                let ch = FingerChannel::new(f.model(), f.truth(), h.beta, h.branch);
                let ch = match f.hysteresis_operator() {
                    Some(pi) => ch.with_hysteresis(pi),
                    None => ch,
                };
                match f.compensation_operator() {
                    Some(m) => ch.with_compensation(m),
                    None => ch,
                }
            })
            .collect()
    }
    /// The reference functions, for evaluating `r1` and `D1(r1)` at any time.
    pub fn exact_reference(&self) -> ExactReference<'_> {
        ExactReference {
            reference: &*self.reference,
            d1: self.arm_rcf().d1,
        }
    }
    /// How the arm's ODE reads the reference with this scenario's method: the tables at
    /// RK4's stages; with dopri5, the tables' interpolation when its measured distance from
    /// the functions ([`Tables::interpolation_error`]) is at most
    /// [`INTERPOLATION_TOLERANCE`] `× atol` in every channel, the functions themselves
    /// otherwise.
    pub fn reference_evaluation(&self) -> ReferenceEvaluation<'_> {
        use ReferenceEvaluation as R;
        let sim = &self.spec.simulation;
        match sim.method {
            IntegrationMethod::Rk4 => R::Table,
            IntegrationMethod::Dopri5 => {
                let t = &self.tables;
                if t.interpolates()
                    && t.interpolation_error.largest() <= INTERPOLATION_TOLERANCE * sim.atol
                {
                    R::Interpolated
                } else {
                    R::Exact(self.exact_reference())
                }
            }
        }
    }
    /// Divergence limits.
    pub fn limits(&self) -> &LimitsSpec {
        &self.spec.limits
    }
}

/// The fields the tables depend on.
fn tables_key(s: &ScenarioSpec) -> impl PartialEq + '_ {
    (
        (s.arm.l1, s.arm.l2, s.arm.z),
        &s.path,
        (s.simulation.step, s.simulation.horizon),
        (s.arm.disturbance.frequency, s.hand.disturbance.frequency),
        &s.hand.reference,
    )
}

/// The path a scenario runs (the `[path]` section is the path).
fn path_of(p: &PathSpec) -> TanhPath {
    *p
}

/// The reference functions themselves, for an integrator whose stage times are not on the
/// tables' half-step grid.
#[derive(Debug, Clone, Copy)]
pub struct ExactReference<'a> {
    /// The joint reference `r1` (by default the tanh path through the inverse kinematics).
    pub reference: &'a dyn JointReference,
    /// The model's inverse dynamics, for the feedforward.
    pub d1: D1,
}

impl PartialEq for ExactReference<'_> {
    /// The same model and the very same reference.
    fn eq(&self, other: &Self) -> bool {
        self.d1 == other.d1 && core::ptr::addr_eq(self.reference, other.reference)
    }
}

/// How the inner loop reads `r1`, `D1(r1)` and the disturbance at a time `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ReferenceEvaluation<'a> {
    /// The nearest entry of the half-step tables: exact for RK4, whose stages are on
    /// that grid.
    Table,
    /// [`Tables::interpolate`] for `r1` and `D1(r1)` (degree 5 on the half-step tables,
    /// its distance from the functions measured at resolve time), the disturbance's sine
    /// by [`Tables::tau_d_unit_at`]: what the error-controlled integrator reads at its stage times.
    Interpolated,
    /// The reference functions themselves at every stage (inverse kinematics, Jacobians
    /// and `D1` each time): the check on [`ReferenceEvaluation::Interpolated`].
    Exact(ExactReference<'a>),
}

impl ReferenceEvaluation<'_> {
    /// `"table"`, `"interpolated"` or `"exact"`.
    pub fn name(&self) -> &'static str {
        match self {
            ReferenceEvaluation::Table => "table",
            ReferenceEvaluation::Interpolated => "interpolated",
            ReferenceEvaluation::Exact(_) => "exact",
        }
    }
}
