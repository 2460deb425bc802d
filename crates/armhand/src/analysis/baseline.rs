//! Classical baselines on the same task, as control laws of the same framework.
//!
//! Each baseline is a law the simulator runs in place of the paper's RRCF design, through
//! the same two interfaces ([`crate::control`]): an arm law is an [`Operator`] from
//! [`ArmSignals`] to the torque (N·m), a finger law a [`FingerLaw`](crate::control::FingerLaw). Nothing in the driver
//! knows which law it runs.
//!
//! | law | formula | built as |
//! |---|---|---|
//! | [`pd`] | `τ = Kp e + Kd ė` | [`A1`] with `Ki = 0` after [`TrackingError`] |
//! | [`pid`] | `τ = Kp e + Kd ė + Ki ∫e` | [`A1`] after [`TrackingError`] |
//! | [`computed_torque`] | `τ = M̂(θ)(θ̈d + Kd ė + Kp e + Ki ∫e) + Ĥ(θ̇, θ)` | [`D1`] after [`ServoMotion`] |
//! | [`PiFinger`] | `u_k = Kp e_{k−1} + Ki h Σ_{j<k} e_j` | a [`FingerLaw`](crate::control::FingerLaw) with its tuning [`PiTuning`] |
//!
//! with `e = θd − θ` (rad), the scenario's gains `Kp, Kd, Ki` (`arm.kp`, `arm.kd`,
//! `arm.ki`) and the model `M̂, Ĥ` (`arm.z`), never the true arm. PD and PID use no model
//! at all: PD is the "`A1` alone" design, the paper's feedback without the feedforward
//! `D1(r1)`. Computed torque uses the same (wrong) model as the RRCF design, but at the
//! measured state instead of along the reference.
//!
//! [`Controller`] names the rows of a comparison and runs one, on its own loop alone (the
//! arm without the hand, the hand with the arm at rest), so that neither a row's figures
//! nor its outcome depend on the other loop's controller.

use crate::control::finger_loop::{FingerChannel, FingerFailure, LoopPoint};
use crate::control::{ArmSignals, RrcfArm};
use crate::model::arm::ArmParams;
use crate::model::finger::{Branch, FingerGains, ForceModel};
use crate::model::hysteresis::PrandtlIshlinskii;
use crate::operators::signal::{Jet, Vec2};
use crate::operators::{CausalOperator, Compose, Operator, OperatorExt};
use crate::rcf::arm::{A1, D1};
use crate::scenario::Scenario;
use crate::simulation::{Outcome, Recorder, Simulator};
use nalgebra::Complex;

// ---------------------------------------------------------------------------------------
// The arm.

/// The tracking error `e = r1 − y1` of the arm, with `ė` and `∫e` (rad, rad/s, rad·s;
/// its `ddw` is zero): the part of [`ArmSignals`] an error-feedback law reads.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrackingError;

impl Operator for TrackingError {
    type Input = ArmSignals;
    type Output = Jet;
    #[inline]
    fn apply(&self, s: &ArmSignals) -> Jet {
        s.e
    }
}

/// An error-feedback law without a model, `τ = A1(e) = Kp e + Kd ė + Ki ∫e` (N·m), with
/// `Kp` in N·m/rad, `Kd` in N·m·s/rad, `Ki` in N·m/(rad·s), per joint.
pub type ErrorFeedback = Compose<A1, TrackingError>;

/// PD without a model, the "`A1` alone" design: `τ = Kp e + Kd ė` (N·m) with the
/// scenario's `Kp` (N·m/rad) and `Kd` (N·m·s/rad) on both joints.
///
/// At rest under a constant disturbance torque `τ_d` (N·m) the arm settles where
/// `Kp e + τ_d = 0`, since `θ̇ = θ̈ = 0` makes `H = 0`: the error is
/// `e = θd − θ = −τ_d / Kp` per joint (the disturbance pushes each joint its own way, by
/// `|τ_d| / Kp` rad).
pub fn pd(sc: &Scenario) -> ErrorFeedback {
    let a = &sc.spec().arm;
    pid_with(a.kp, a.kd, 0.0)
}

/// PID without a model: `τ = Kp e + Kd ė + Ki ∫e` (N·m) with the scenario's gains
/// (N·m/rad, N·m·s/rad, N·m/(rad·s)) on both joints. At rest the integral settles where
/// it cancels a constant disturbance torque, so the regulation error goes to zero.
pub fn pid(sc: &Scenario) -> ErrorFeedback {
    let a = &sc.spec().arm;
    pid_with(a.kp, a.kd, a.ki)
}

/// `τ = Kp e + Kd ė + Ki ∫e` (N·m) with the given gains on both joints (N·m/rad,
/// N·m·s/rad, N·m/(rad·s)).
pub fn pid_with(kp: f64, kd: f64, ki: f64) -> ErrorFeedback {
    A1 {
        kp: Vec2::repeat(kp),
        kd: Vec2::repeat(kd),
        ki: Vec2::repeat(ki),
    }
    .after(TrackingError)
}

/// The commanded motion of computed-torque control: the measured `θ`, `θ̇` with the
/// acceleration `a = θ̈d + Kd ė + Kp e + Ki ∫e` (rad, rad/s, rad/s²; `iw` zero).
///
/// `servo`'s gains are *acceleration* gains here: `Kp` in 1/s², `Kd` in 1/s, `Ki` in 1/s³
/// (the scenario's numbers are used as they stand, so `Kp = 400`, `Kd = 40` is a double
/// pole at −20 rad/s of the PD part). With an exact model each joint's error then obeys
/// `ë + Kd ė + Kp e + Ki ∫e = 0`, characteristic polynomial `s³ + Kd s² + Kp s + Ki`,
/// stable when `Kd Kp > Ki > 0` (Routh; 16000 > 2000 for the reference scenario).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoMotion {
    /// The acceleration servo `Kp e + Kd ė + Ki ∫e` (1/s², 1/s, 1/s³).
    pub servo: A1,
}

impl Operator for ServoMotion {
    type Input = ArmSignals;
    type Output = Jet;
    #[inline]
    fn apply(&self, s: &ArmSignals) -> Jet {
        Jet {
            w: s.y.w,
            dw: s.y.dw,
            ddw: s.r.ddw + self.servo.apply(&s.e),
            iw: Vec2::zeros(),
        }
    }
}

/// Computed-torque control on the model: `τ = D1(θ, θ̇, a) = M̂(θ) a + Ĥ(θ̇, θ)` (N·m) with
/// `a = θ̈d + Kd ė + Kp e + Ki ∫e` ([`ServoMotion`]), the model's inverse dynamics at the
/// *measured* state.
///
/// The integral term is kept (the same three gains as the RRCF design's `A1`, read as
/// acceleration gains), so that a constant disturbance torque and a wrong model leave no
/// steady error at rest; with `arm.ki = 0` this is the textbook PD computed-torque law.
pub type ComputedTorque = Compose<D1, ServoMotion>;

/// [`ComputedTorque`] with the scenario's gains read as acceleration gains (1/s², 1/s,
/// 1/s³) and the scenario's model `Z` (`arm.z`, not the true arm).
pub fn computed_torque(sc: &Scenario) -> ComputedTorque {
    computed_torque_with(sc.arm_model(), sc.arm_rcf().a1)
}

/// [`ComputedTorque`] on the model `model` with the acceleration servo `servo` (gains in
/// 1/s², 1/s, 1/s³).
pub fn computed_torque_with(model: ArmParams, servo: A1) -> ComputedTorque {
    D1 { model }.after(ServoMotion { servo })
}

// ---------------------------------------------------------------------------------------
// The fingers.

/// The tuning of a digital PI force loop on pressure, and the rule that produces it.
///
/// **The loop.** The finger is static: `y_k = a v_k` (N), `v_k = u_k + u_{d,k}` (kPa),
/// sampled at `t_k = k h`. Because `y_k` depends on `u_k` without delay, a controller that
/// must compute `u_k` before `y_k` is measured can use the errors `e_0 … e_{k−1}` only
/// (`e_j = r_j − y_j`, N); the realisable PI acts on the previous sample's error:
///
/// ```text
/// I_k = I_{k−1} + h e_{k−1},   u_k = Kp e_{k−1} + Ki I_k,   I_0 = 0, e_{−1} = 0,
/// C(z) = U/E = Kp z⁻¹ + Ki h z⁻¹ / (1 − z⁻¹) = (Kp (z − 1) + Ki h z) / (z (z − 1)).
/// ```
///
/// **Its poles.** With the model gain `a` (N/kPa) in the loop, `1 + a C(z) = 0` is
///
/// ```text
/// z² + (a Kp + a Ki h − 1) z − a Kp = 0,
/// ```
///
/// so poles `p1, p2` are placed by `p1 + p2 = 1 − a (Kp + Ki h)`, `p1 p2 = −a Kp`:
///
/// ```text
/// Kp = −p1 p2 / a,   Ki = (1 − p1)(1 − p2) / (a h)            (PiTuning::place)
/// ```
///
/// and the error obeys `e_{k+1} = (p1 + p2) e_k − p1 p2 e_{k−1}` for a constant reference
/// and disturbance; the static gain from a constant reference to the error is zero (the
/// integrator), whatever the poles inside the unit circle.
///
/// **The rule (λ-tuning).** Choose a closed-loop time constant `λ` (s) and put the dominant
/// pole at `p1 = e^{−h/λ}`, the other at `p2 = 0`:
///
/// ```text
/// Kp = 0,   Ki = (1 − e^{−h/λ}) / (a h),   e_{k+1} = e^{−h/λ} e_k    (PiTuning::lambda)
/// ```
///
/// Why `p2 = 0`: the product of the poles is `−a Kp`, so a proportional term of either sign
/// only adds a second mode to a static plant. `Kp > 0` puts it on the negative real axis (a
/// sign-alternating mode); `Kp < 0` with both poles in (0, 1) and `p1 + p2 > 1` gives the
/// closed loop `a C/(1 + a C)` the zero `p1 p2 / (p1 + p2 − 1) > 1`, outside the unit
/// circle (an undershoot). The rule is therefore the integral limit of the PI, the same as
/// Skogestad's SIMC rule gives for a static gain with a delay `θ = h`
/// (`Kc = 0`, `KI = 1/(a (λ + θ))`; here `Ki = 1/(a (λ + h/2)) + O(h²/λ³)`).
/// [`PiTuning::place`] gives a PI with `Kp ≠ 0` for any other pair of poles.
///
/// **The default λ.** `λ = 10 h` ([`PI_LAMBDA_STEPS`]): a closed-loop bandwidth `1/λ` a
/// decade below the sample rate `1/h`, so that the sampled loop behaves like its
/// continuous-time design. With the true gain `ã = g a` the single pole moves to
/// `1 − g (1 − e^{−h/λ})`: stable for `0 < g < 2/(1 − e^{−h/λ})` (≈ 21 at `λ = 10 h`) and
/// without sign alternation for `g < 1/(1 − e^{−h/λ})` (≈ 10.5); the reference scenario's
/// `+0.02` N/kPa is `g` = 1.35, 1.27, 1.22.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiTuning {
    /// Proportional gain `Kp` on the previous error, kPa/N.
    pub kp: f64,
    /// Integral gain `Ki`, kPa/(N·s).
    pub ki: f64,
    /// Sample period `h`, s.
    pub h: f64,
}

/// The default closed-loop time constant of [`PiTuning::lambda`], in sample periods:
/// `λ = 10 h`.
pub const PI_LAMBDA_STEPS: f64 = 10.0;

impl PiTuning {
    /// The PI whose loop with the model gain `a` (N/kPa), sampled at `h` (s), has the real
    /// poles `p1`, `p2`: `Kp = −p1 p2 / a` (kPa/N), `Ki = (1 − p1)(1 − p2) / (a h)`
    /// (kPa/(N·s)).
    pub fn place(a: f64, h: f64, p1: f64, p2: f64) -> PiTuning {
        let product = p1 * p2;
        PiTuning {
            // `0.0`, not `−0.0`, for a pole at the origin.
            kp: if product == 0.0 { 0.0 } else { -product / a },
            ki: (1.0 - p1) * (1.0 - p2) / (a * h),
            h,
        }
    }

    /// The λ-tuning rule: the closed-loop time constant `lambda` (s) for the model gain `a`
    /// (N/kPa) at the sample period `h` (s), poles `e^{−h/λ}` and `0`: `Kp = 0`,
    /// `Ki = (1 − e^{−h/λ}) / (a h)`.
    pub fn lambda(a: f64, h: f64, lambda: f64) -> PiTuning {
        PiTuning::place(a, h, (-h / lambda).exp(), 0.0)
    }

    /// The poles of the loop with the plant gain `a` (N/kPa): the roots of
    /// `z² + (a Kp + a Ki h − 1) z − a Kp`, in increasing order of their real part (the
    /// imaginary parts are `±` for a complex pair).
    pub fn poles(&self, a: f64) -> [Complex<f64>; 2] {
        let b = a * (self.kp + self.ki * self.h) - 1.0;
        let c = -a * self.kp;
        let disc = b * b - 4.0 * c;
        if disc >= 0.0 {
            // The root of larger magnitude without cancellation, the other from the product.
            let s = disc.sqrt();
            let big = if b >= 0.0 {
                -(b + s) / 2.0
            } else {
                (s - b) / 2.0
            };
            let small = if big != 0.0 { c / big } else { 0.0 };
            let (lo, hi) = if big <= small {
                (big, small)
            } else {
                (small, big)
            };
            [Complex::new(lo, 0.0), Complex::new(hi, 0.0)]
        } else {
            let (re, im) = (-b / 2.0, (-disc).sqrt() / 2.0);
            [Complex::new(re, -im), Complex::new(re, im)]
        }
    }
}

/// A digital PI force loop on pressure for one finger, in closed loop with the finger's
/// true plant `y = P̃2(v)` (eq. 5, both branches), stepped once per sample (see
/// [`PiTuning`] for the law, its poles and the tuning rule):
///
/// ```text
/// I_k = I_{k−1} + h e_{k−1},  u_k = Kp e_{k−1} + Ki I_k,  v_k = u_k + u_{d,k},
/// y_k = P̃2(v_k),  e_k = r_k − y_k.
/// ```
///
/// The pressure `u_k` (kPa) is computed from past errors only, so the loop is explicit:
/// a step never fails. The law assumes no branch; a pressure that crosses zero meets the
/// other branch's gain, whose sign reverses the loop, and the run's limits catch what
/// follows.
#[derive(Debug, Clone, PartialEq)]
pub struct PiFinger {
    /// The gains and the sample period.
    pub tuning: PiTuning,
    /// The true plant (gains `a + Δ`, N/kPa).
    pub plant: ForceModel,
    /// The true plant's hysteresis `H` (`y = P̃2(v) + H[v]`), if it has one
    /// ([`crate::model::hysteresis`]; its linear weight is not used).
    pub hysteresis: Option<PrandtlIshlinskii>,
    integral: f64,
    last_error: f64,
}

impl PiFinger {
    /// A PI loop with `tuning` around the true plant with gains `truth`, at `I = 0`,
    /// `e_{−1} = 0`.
    pub fn new(tuning: PiTuning, truth: FingerGains) -> PiFinger {
        PiFinger {
            tuning,
            plant: ForceModel { gains: truth },
            hysteresis: None,
            integral: 0.0,
            last_error: 0.0,
        }
    }

    /// The same loop around a hysteretic true plant `y = P̃2(v) + H[v]`, as the scenario's
    /// `[hand.fingers.hysteresis]` declares it.
    pub fn with_hysteresis(mut self, h: PrandtlIshlinskii) -> PiFinger {
        self.hysteresis = Some(h);
        self
    }

    /// The integral `I_k = h Σ_{j<k} e_j` of the errors so far (N·s).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The previous sample's error `e_{k−1}` (N).
    pub fn last_error(&self) -> f64 {
        self.last_error
    }
}

impl CausalOperator for PiFinger {
    /// `(r, u_d)`: force reference (N) and pressure disturbance (kPa).
    type Input = (f64, f64);
    /// The loop's values at the sample (never an error: the loop is explicit).
    type Output = Result<LoopPoint, FingerFailure>;
    /// `(I_k, e_{k−1})`: the error integral (N·s) and the previous error (N).
    type State = (f64, f64);
    #[inline]
    fn step(&mut self, &(r, ud): &(f64, f64)) -> Result<LoopPoint, FingerFailure> {
        let PiTuning { kp, ki, h } = self.tuning;
        self.integral += h * self.last_error;
        let u = kp * self.last_error + ki * self.integral;
        let v = u + ud;
        let mut y = self.plant.apply(&v);
        if let Some(h) = &mut self.hysteresis {
            let part = h.advance(v);
            // Zero weights leave eq. (5)'s value untouched, bit for bit.
            if part != 0.0 {
                y += part;
            }
        }
        let e = r - y;
        self.last_error = e;
        Ok(LoopPoint {
            force: y,
            error: e,
            pressure: u,
            actuator_pressure: v,
        })
    }

    fn state(&self) -> (f64, f64) {
        (self.integral, self.last_error)
    }

    fn reset(&mut self) {
        self.integral = 0.0;
        self.last_error = 0.0;
        if let Some(h) = &mut self.hysteresis {
            h.reset();
        }
    }
}

/// The branch a PI is tuned on: the scenario's declared operating branch, or the positive
/// branch under eq. (12)'s sign-of-error rule (which declares none).
pub fn tuning_branch(sc: &Scenario) -> Branch {
    sc.spec()
        .hand
        .branch
        .operating()
        .unwrap_or(Branch::Positive)
}

/// One [`PiFinger`] per finger of the scenario, each λ-tuned ([`PiTuning::lambda`]) on its
/// model gain on [`tuning_branch`] with `λ = PI_LAMBDA_STEPS · h`, around its true plant (with
/// its hysteresis, if declared: `compare`'s rows share the true fingers).
pub fn pi_fingers(sc: &Scenario) -> Vec<PiFinger> {
    let h = sc.step();
    let b = tuning_branch(sc);
    sc.spec()
        .hand
        .fingers
        .iter()
        .map(|f| {
            let tuning = PiTuning::lambda(f.model().on(b), h, PI_LAMBDA_STEPS * h);
            let law = PiFinger::new(tuning, f.truth());
            match f.hysteresis_operator() {
                Some(pi) => law.with_hysteresis(pi),
                None => law,
            }
        })
        .collect()
}

/// The scenario without its pressure disturbance (`hand.disturbance` bias and amplitude
/// zero), sharing its tables.
pub fn without_pressure_disturbance(sc: &Scenario) -> Scenario {
    let mut spec = sc.spec().clone();
    spec.hand.disturbance.bias = 0.0;
    spec.hand.disturbance.amplitude = 0.0;
    sc.with_spec(spec)
        .expect("a valid scenario stays valid without its pressure disturbance")
}

/// The scenario with the arm at rest: the path starts and ends at its start point
/// (`path.x_end = path.x_start`, a constant joint reference) and no disturbance torque.
/// The paper's inner loop then holds the arm exactly at `θ(0) = r1(0)` (`τ = D1(r1) +
/// A1(0) = 0`), so a run of this scenario is the hand's alone: the hand's tables (force
/// reference, pressure disturbance) and finger plants are the scenario's own.
pub fn arm_at_rest(sc: &Scenario) -> Scenario {
    let mut spec = sc.spec().clone();
    spec.path.x_end = spec.path.x_start;
    spec.arm.disturbance.bias = 0.0;
    spec.arm.disturbance.amplitude = 0.0;
    sc.with_spec(spec)
        .expect("the start of a valid path is a valid constant reference")
}

// ---------------------------------------------------------------------------------------
// The rows of a comparison.

/// The loop a controller of a comparison acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Loop {
    /// The inner loop (arm).
    Arm,
    /// The outer loop (hand).
    Hand,
}

impl Loop {
    /// `"arm"` or `"hand"`.
    pub fn name(self) -> &'static str {
        match self {
            Loop::Arm => "arm",
            Loop::Hand => "hand",
        }
    }
}

/// A row of a comparison: one controller on its own loop, run alone.
///
/// The two loops do not interact in the model (the hand sees the force reference and the
/// pressure disturbance, never the arm's state), so each row runs one loop only: an arm
/// controller without fingers (the simulator with no finger law), a hand controller on
/// [`arm_at_rest`] with the paper's inner loop. A row's figures and outcome are then its
/// own loop's: a hand that fails at the first sample cannot end an arm row's run, nor an
/// arm that diverges a hand row's. (Run together, each loop's signals are the same as run
/// alone, up to the time the other loop stops the run.)
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Controller {
    /// The paper's inner loop, `τ = D1(r1) + A1(e)` ([`RrcfArm`]).
    RrcfArm,
    /// [`pd`]: `τ = Kp e + Kd ė`, no model.
    Pd,
    /// [`pid`]: `τ = Kp e + Kd ė + Ki ∫e`, no model.
    Pid,
    /// [`computed_torque`]: `τ = M̂(θ)(θ̈d + Kd ė + Kp e + Ki ∫e) + Ĥ(θ̇, θ)`.
    ComputedTorque,
    /// The paper's outer loop with its observers ([`FingerChannel`]).
    RrcfHand,
    /// The paper's outer loop on the scenario without its pressure disturbance.
    RrcfHandUndisturbed,
    /// [`pi_fingers`]: the λ-tuned digital PI on pressure.
    Pi,
    /// [`pi_fingers`] on the scenario without its pressure disturbance.
    PiUndisturbed,
}

impl Controller {
    /// Every row, arm controllers first, in the order of a comparison's table.
    pub const ALL: [Controller; 8] = [
        Controller::RrcfArm,
        Controller::Pd,
        Controller::Pid,
        Controller::ComputedTorque,
        Controller::RrcfHand,
        Controller::RrcfHandUndisturbed,
        Controller::Pi,
        Controller::PiUndisturbed,
    ];

    /// The row's name in tables and files.
    pub fn name(self) -> &'static str {
        match self {
            Controller::RrcfArm => "rrcf-arm",
            Controller::Pd => "pd",
            Controller::Pid => "pid",
            Controller::ComputedTorque => "computed-torque",
            Controller::RrcfHand => "rrcf-hand",
            Controller::RrcfHandUndisturbed => "rrcf-hand-no-disturbance",
            Controller::Pi => "pi",
            Controller::PiUndisturbed => "pi-no-disturbance",
        }
    }

    /// A label for legends.
    pub fn label(self) -> &'static str {
        match self {
            Controller::RrcfArm => "RRCF (D1(r1) + A1(e))",
            Controller::Pd => "PD (A1 alone, Ki = 0)",
            Controller::Pid => "PID (A1, no model)",
            Controller::ComputedTorque => "computed torque (model)",
            Controller::RrcfHand => "RRCF with observers",
            Controller::RrcfHandUndisturbed => "RRCF, no pressure disturbance",
            Controller::Pi => "PI (λ = 10 h)",
            Controller::PiUndisturbed => "PI, no pressure disturbance",
        }
    }

    /// The loop this controller acts on.
    pub fn part(self) -> Loop {
        match self {
            Controller::RrcfArm | Controller::Pd | Controller::Pid | Controller::ComputedTorque => {
                Loop::Arm
            }
            _ => Loop::Hand,
        }
    }

    /// Whether the row runs the scenario without its pressure disturbance.
    pub fn undisturbed(self) -> bool {
        matches!(
            self,
            Controller::RrcfHandUndisturbed | Controller::PiUndisturbed
        )
    }

    /// Runs the row on `sc`, its loop alone (see [`Controller`]), and returns its outcome;
    /// `rec` observes every sample (an arm row's samples have no fingers; a hand row's arm
    /// is at rest).
    pub fn run<R: Recorder + ?Sized>(self, sc: &Scenario, rec: &mut R) -> Outcome {
        let no_hand = Vec::<FingerChannel>::new;
        let rrcf = |sc: &Scenario| RrcfArm {
            a1: sc.arm_rcf().a1,
        };
        match self {
            Controller::RrcfArm => Simulator::with_laws(sc, rrcf(sc), no_hand()).run(rec),
            Controller::Pd => Simulator::with_laws(sc, pd(sc), no_hand()).run(rec),
            Controller::Pid => Simulator::with_laws(sc, pid(sc), no_hand()).run(rec),
            Controller::ComputedTorque => {
                Simulator::with_laws(sc, computed_torque(sc), no_hand()).run(rec)
            }
            Controller::RrcfHand | Controller::RrcfHandUndisturbed => {
                let mut rest = arm_at_rest(sc);
                if self.undisturbed() {
                    rest = without_pressure_disturbance(&rest);
                }
                Simulator::new(&rest).run(rec)
            }
            Controller::Pi | Controller::PiUndisturbed => {
                let mut rest = arm_at_rest(sc);
                if self.undisturbed() {
                    rest = without_pressure_disturbance(&rest);
                }
                Simulator::with_laws(&rest, rrcf(&rest), pi_fingers(&rest)).run(rec)
            }
        }
    }

    /// The scenario the row's loop runs on, when it is not `sc` itself: a hand row's arm at
    /// rest (without the pressure disturbance for an undisturbed row); `None` for an arm row,
    /// which runs on `sc`. What [`Controller::run`] builds for itself, for callers that keep
    /// it alive over several runs ([`Controller::run_in_lanes`]).
    pub fn loop_scenario(self, sc: &Scenario) -> Option<Scenario> {
        (self.part() == Loop::Hand).then(|| {
            let rest = arm_at_rest(sc);
            if self.undisturbed() {
                without_pressure_disturbance(&rest)
            } else {
                rest
            }
        })
    }

    /// Runs the row on every scenario `runs` yields, `T::WIDTH` of them side by side in SIMD
    /// lanes ([`crate::simulation::run_in_lanes`]), and hands each run's tag, outcome and recorder to
    /// `done` as its run ends. Each scenario is the one the row's loop runs on
    /// ([`Controller::loop_scenario`], or the sample's own for an arm row); each run is, to
    /// the bit, [`Controller::run`] of its sample, whatever the width and the lane-mates.
    pub fn run_in_lanes<'a, T, R, G>(
        self,
        mut runs: impl Iterator<Item = (&'a Scenario, R, G)>,
        done: impl FnMut(G, Outcome, R),
    ) where
        T: crate::numerics::lanes::Lanes,
        R: Recorder,
    {
        use crate::simulation::run_in_lanes;
        let rrcf = |sc: &Scenario| RrcfArm {
            a1: sc.arm_rcf().a1,
        };
        let no_hand = Vec::<FingerChannel>::new;
        match self {
            Controller::RrcfArm => run_in_lanes::<T, _, _, _, _>(
                || {
                    let (sc, r, g) = runs.next()?;
                    Some((Simulator::with_laws(sc, rrcf(sc), no_hand()), r, g))
                },
                done,
            ),
            Controller::Pd => run_in_lanes::<T, _, _, _, _>(
                || {
                    let (sc, r, g) = runs.next()?;
                    Some((Simulator::with_laws(sc, pd(sc), no_hand()), r, g))
                },
                done,
            ),
            Controller::Pid => run_in_lanes::<T, _, _, _, _>(
                || {
                    let (sc, r, g) = runs.next()?;
                    Some((Simulator::with_laws(sc, pid(sc), no_hand()), r, g))
                },
                done,
            ),
            Controller::ComputedTorque => run_in_lanes::<T, _, _, _, _>(
                || {
                    let (sc, r, g) = runs.next()?;
                    Some((
                        Simulator::with_laws(sc, computed_torque(sc), no_hand()),
                        r,
                        g,
                    ))
                },
                done,
            ),
            Controller::RrcfHand | Controller::RrcfHandUndisturbed => {
                run_in_lanes::<T, _, _, _, _>(
                    || {
                        let (sc, r, g) = runs.next()?;
                        Some((Simulator::new(sc), r, g))
                    },
                    done,
                )
            }
            Controller::Pi | Controller::PiUndisturbed => run_in_lanes::<T, _, _, _, _>(
                || {
                    let (sc, r, g) = runs.next()?;
                    Some((Simulator::with_laws(sc, rrcf(sc), pi_fingers(sc)), r, g))
                },
                done,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signals() -> ArmSignals {
        let r = Jet::new(
            Vec2::new(0.3, 1.2),
            Vec2::new(-0.4, 0.7),
            Vec2::new(2.0, -3.0),
            Vec2::zeros(),
        );
        let y = Jet::new(
            Vec2::new(0.31, 1.17),
            Vec2::new(-0.38, 0.75),
            Vec2::zeros(),
            Vec2::zeros(),
        );
        let mut e = r - y;
        e.ddw = Vec2::zeros();
        e.iw = Vec2::new(1e-3, -2e-3);
        ArmSignals {
            r,
            y,
            e,
            d1_r: Vec2::new(9.0, 9.0),
        }
    }

    #[test]
    fn arm_laws_follow_their_formulas() {
        let sc = Scenario::paper();
        let s = signals();
        let (kp, kd, ki) = (400.0, 40.0, 2000.0);
        let pd_t = kp * s.e.w + kd * s.e.dw;
        assert!((pd(&sc).apply(&s) - pd_t).norm() < 1e-12);
        assert!((pid(&sc).apply(&s) - (pd_t + ki * s.e.iw)).norm() < 1e-12);
        let m = sc.arm_model();
        let a = s.r.ddw + kp * s.e.w + kd * s.e.dw + ki * s.e.iw;
        let ct = m.mass_matrix(&s.y.w) * a + m.coriolis(&s.y.w, &s.y.dw);
        assert!((computed_torque(&sc).apply(&s) - ct).norm() < 1e-12);
    }

    #[test]
    fn placed_poles_are_the_roots_of_the_loop() {
        let a = 0.057468;
        for (p1, p2) in [(0.9, 0.0), (0.9, -0.3), (0.8, 0.5), (0.95, 0.95)] {
            let t = PiTuning::place(a, 1e-3, p1, p2);
            let [lo, hi] = t.poles(a);
            let (mut want_lo, mut want_hi) = (p1.min(p2), p1.max(p2));
            if (want_lo - want_hi).abs() < 1e-12 {
                want_lo = p1;
                want_hi = p1;
            }
            assert!((lo.re - want_lo).abs() < 1e-7 && lo.im.abs() < 1e-7, "{lo}");
            assert!((hi.re - want_hi).abs() < 1e-7 && hi.im.abs() < 1e-7, "{hi}");
        }
        let t = PiTuning::lambda(a, 1e-3, 1e-2);
        assert_eq!(t.kp, 0.0);
        // A negative gain product gives a complex pair: check it is conjugate.
        let c = PiTuning {
            kp: -15.0,
            ki: 1000.0,
            h: 1e-3,
        }
        .poles(a);
        assert!(c[0].im < 0.0 && (c[0].conj() - c[1]).norm() < 1e-15);
    }
}
