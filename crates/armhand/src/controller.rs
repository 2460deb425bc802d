//! The scenario's controllers as a stepping object, for a plant the library does not own
//! (another simulator, a hardware loop): the caller measures, calls, and applies.
//!
//! * The arm: [`SampledArmLaw`] is what a sampled inner-loop law is — called at the
//!   caller's sample times `t_k` with the measured `(θ_k, θ̇_k)`, it returns the torque
//!   `τ_k` that the caller holds until the next call (zero-order hold). The one here,
//!   [`SampledRrcf`], is **the continuous law `τ = D1(r1) + A1(r1 − θ)` sampled at the
//!   caller's times**:
//!   `τ_k = D1(r1(t_k)) + Kp e_k + Kd ė_k + Ki I_k` with `e_k = θd(t_k) − θ_k`,
//!   `ė_k = θ̇d(t_k) − θ̇_k`, and `A1`'s integral advanced by the rectangle rule on the held
//!   error, `I_0 = 0`, `I_k = I_{k−1} + (t_k − t_{k−1}) e_{k−1}` — the exact integral of the
//!   sampled-and-held error, known at `t_k` without the future. A digital law designed for a
//!   controller period (a discretised `A1`) implements the same trait and plugs into
//!   [`Controller`] unchanged.
//! * The hand: per finger, the RRCF law with its observer, as [`crate::hand::FingerChannel`]
//!   runs it: given the force `y_k` measured at `t_k`, `e_k = r2(t_k) − β y_k`,
//!   `u_k = B2⁻¹(e_k)`, pressure `u_{p,k} = u_k − d̂_k`, then `d̂_{k+1} = R(y_k) − u_{p,k}`
//!   ([`HandLaw`]). In the paper's loop `y_k` is the force *caused by* `u_{p,k}` (an
//!   algebraic loop, solved exactly); a plant that closes it so ([`HandLaw::affine`]
//!   gives the law as `u_p = c − g y` for that) reproduces `armhand run`. A force measured
//!   one sample late makes the iteration of findings §3, which diverges for β in (2, 3).
//!
//! [`simulate_sampled`] is the library's own closed loop of this held law with the
//! scenario's true arm, integrated by RK4 at the scenario's step with `τ_k` held over
//! `[t_k, t_{k+1})` and the disturbance torque evaluated at every RK4 stage: the reference a
//! plant driven through [`Controller`] must reproduce.

use crate::arm::ArmParams;
use crate::hand::FingerChannel;
use crate::kinematics::Links;
use crate::observer::R;
use crate::operator::Operator;
use crate::path::{joint_reference, ReferenceError, TanhPath};
use crate::rcf::arm::{A1, D1};
use crate::rcf::hand::B2Inverse;
use crate::rk4::{OdeSystem, Rk4};
use crate::scenario::{ForceReferenceSpec, Scenario, SineSpec};
use crate::signal::{Jet, Vec2};
use crate::sim::{check, FingerSample, Outcome, Part, Recorder, Sample};
use nalgebra::SVector;
use thiserror::Error;

/// Why a controller call cannot be answered.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControllerError {
    /// Sample times must increase.
    #[error("time t = {t} s is not after the previous call's t = {previous} s")]
    TimeNotIncreasing {
        /// this call's time, s.
        t: f64,
        /// the previous call's, s.
        previous: f64,
    },
    /// A measurement is not finite.
    #[error("measured `{quantity}` = {value} at t = {t} s: must be finite")]
    NonFinite {
        /// which input.
        quantity: &'static str,
        /// its value.
        value: f64,
        /// time, s.
        t: f64,
    },
    /// The joint reference cannot be built at `t` (out of reach, singular).
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The number of forces is not the number of fingers.
    #[error("got {got} forces for {fingers} fingers")]
    FingerCount {
        /// forces given.
        got: usize,
        /// fingers of the scenario.
        fingers: usize,
    },
}

/// A sampled inner-loop law: called at increasing times with the measured joint state, it
/// returns the torque to hold until the next call.
pub trait SampledArmLaw {
    /// The torque `τ_k` (N·m) for the measurement `θ_k` (rad), `θ̇_k` (rad/s) at `t_k` (s).
    ///
    /// # Errors
    ///
    /// A time not after the previous call's, a non-finite measurement, a reference that
    /// cannot be built at `t`.
    fn torque(&mut self, t: f64, q: Vec2, dq: Vec2) -> Result<Vec2, ControllerError>;
    /// The law's memory (for the RRCF law, `A1`'s integral `I_k`, rad·s).
    fn integral(&self) -> Vec2;
    /// Returns the law to its initial state.
    fn reset(&mut self);
}

/// The continuous RRCF law `D1(r1) + A1(r1 − θ)` sampled at the caller's times, with
/// `A1`'s integral advanced by the rectangle rule on the held error (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledRrcf {
    /// `A1`.
    pub a1: A1,
    /// `D1` on the model.
    pub d1: D1,
    /// Link lengths (for the joint reference).
    pub links: Links,
    /// The endpoint path.
    pub path: TanhPath,
    integral: Vec2,
    last: Option<(f64, Vec2)>,
}

impl SampledRrcf {
    /// The law of a scenario, at `I = 0`.
    pub fn of(sc: &Scenario) -> Self {
        let rcf = sc.arm_rcf();
        SampledRrcf {
            a1: rcf.a1,
            d1: rcf.d1,
            links: sc.links(),
            path: sc.path(),
            integral: Vec2::zeros(),
            last: None,
        }
    }

    /// The joint reference `r1(t)`.
    ///
    /// # Errors
    ///
    /// The path point out of reach or singular.
    pub fn reference(&self, t: f64) -> Result<Jet, ReferenceError> {
        joint_reference(&self.links, &self.path, t)
    }
}

fn finite(quantity: &'static str, value: f64, t: f64) -> Result<(), ControllerError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ControllerError::NonFinite { quantity, value, t })
    }
}

impl SampledArmLaw for SampledRrcf {
    fn torque(&mut self, t: f64, q: Vec2, dq: Vec2) -> Result<Vec2, ControllerError> {
        finite("t", t, t)?;
        for (name, v) in [
            ("theta_1", q[0]),
            ("theta_2", q[1]),
            ("theta_dot_1", dq[0]),
            ("theta_dot_2", dq[1]),
        ] {
            finite(name, v, t)?;
        }
        let integral = match self.last {
            Some((previous, _)) if t <= previous => {
                return Err(ControllerError::TimeNotIncreasing { t, previous })
            }
            Some((previous, e)) => self.integral + e * (t - previous),
            None => Vec2::zeros(),
        };
        let r = self.reference(t)?;
        let e = Jet {
            w: r.w - q,
            dw: r.dw - dq,
            ddw: Vec2::zeros(),
            iw: integral,
        };
        let tau = self.d1.apply(&r) + self.a1.apply(&e);
        self.integral = integral;
        self.last = Some((t, e.w));
        Ok(tau)
    }
    fn integral(&self) -> Vec2 {
        self.integral
    }
    fn reset(&mut self) {
        self.integral = Vec2::zeros();
        self.last = None;
    }
}

/// One finger's RRCF law with its observer (module doc), without the plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandLaw {
    /// `β` of `A2`.
    pub beta: f64,
    /// `B2⁻¹`.
    pub b2_inverse: B2Inverse,
    /// `R`, the observer's model inverse.
    pub r: R,
    estimate: f64,
}

impl HandLaw {
    /// The law of finger channel `c`, at `d̂ = 0`.
    pub fn of(c: &FingerChannel) -> Self {
        HandLaw {
            beta: c.lp.a2.beta,
            b2_inverse: c.lp.b2_inverse,
            r: c.observer.r,
            estimate: 0.0,
        }
    }
    /// The pressure `u_p = B2⁻¹(r − β y) − d̂` (kPa) for the force `y` (N) and reference
    /// `r` (N), without advancing the observer.
    pub fn pressure(&self, r: f64, y: f64) -> f64 {
        self.b2_inverse.apply(&(r - self.beta * y)) - self.estimate
    }
    /// The law as `u_p = c − g y` for forces whose error `r − β y` keeps the sign of
    /// `r − β y0` (on a declared branch: every force): `(c, g)` in kPa and kPa/N. A plant
    /// `y = ã (u_p + u_d)` closes the loop at `y = ã (c + u_d) / (1 + ã g)`.
    pub fn affine(&self, r: f64, y0: f64) -> (f64, f64) {
        let k = self.b2_inverse.gain_for(r - self.beta * y0);
        (k * r - self.estimate, k * self.beta)
    }
    /// The pressure for the measured force `y` (N) at reference `r` (N), then the observer's
    /// update `d̂ ← R(y) − u_p`.
    pub fn step(&mut self, r: f64, y: f64) -> f64 {
        let up = self.pressure(r, y);
        self.estimate = self.r.apply(&y) - up;
        up
    }
    /// The observer's delayed estimate `d̂` for the next call (kPa).
    pub fn estimate(&self) -> f64 {
        self.estimate
    }
    /// Returns the observer to `d̂ = 0`.
    pub fn reset(&mut self) {
        self.estimate = 0.0;
    }
}

/// The scenario's arm law and hand loops, stepped by the caller.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller<L = SampledRrcf> {
    /// The arm's sampled law.
    pub arm: L,
    /// One law per finger.
    pub hand: Vec<HandLaw>,
    /// The force reference `r2`.
    pub reference: ForceReferenceSpec,
    last_hand_t: Option<f64>,
}

impl Controller {
    /// The scenario's controllers at their initial state.
    pub fn new(sc: &Scenario) -> Self {
        Controller::with_arm(sc, SampledRrcf::of(sc))
    }
}

impl<L: SampledArmLaw> Controller<L> {
    /// The scenario's hand laws with the arm law `arm`.
    pub fn with_arm(sc: &Scenario, arm: L) -> Self {
        Controller {
            arm,
            hand: sc.finger_channels().iter().map(HandLaw::of).collect(),
            reference: sc.spec().hand.reference,
            last_hand_t: None,
        }
    }

    /// The torques (N·m) for the measured joint state at `t` (s), to hold until the next
    /// call.
    ///
    /// # Errors
    ///
    /// See [`SampledArmLaw::torque`].
    pub fn torques(&mut self, t: f64, q: Vec2, dq: Vec2) -> Result<Vec2, ControllerError> {
        self.arm.torque(t, q, dq)
    }

    /// The force reference `r2(t)` (N).
    pub fn force_reference(&self, t: f64) -> f64 {
        self.reference.at(t)
    }

    /// The pressures (kPa) for the forces (N) measured at `t` (s); advances the observers.
    ///
    /// # Errors
    ///
    /// A time not after the previous call's, a non-finite force, a wrong number of forces.
    pub fn pressures(
        &mut self,
        t: f64,
        forces: &[f64],
        out: &mut [f64],
    ) -> Result<(), ControllerError> {
        self.check_hand(t, forces)?;
        let r = self.force_reference(t);
        for ((law, &y), p) in self.hand.iter_mut().zip(forces).zip(out.iter_mut()) {
            *p = law.step(r, y);
        }
        self.last_hand_t = Some(t);
        Ok(())
    }

    fn check_hand(&self, t: f64, forces: &[f64]) -> Result<(), ControllerError> {
        finite("t", t, t)?;
        if forces.len() != self.hand.len() {
            return Err(ControllerError::FingerCount {
                got: forces.len(),
                fingers: self.hand.len(),
            });
        }
        for &y in forces {
            finite("force", y, t)?;
        }
        match self.last_hand_t {
            Some(previous) if t <= previous => {
                Err(ControllerError::TimeNotIncreasing { t, previous })
            }
            _ => Ok(()),
        }
    }

    /// Returns every law to its initial state (`I = 0`, `d̂ = 0`).
    pub fn reset(&mut self) {
        self.arm.reset();
        for h in &mut self.hand {
            h.reset();
        }
        self.last_hand_t = None;
    }
}

/// The true arm under a held torque and the scenario's disturbance torque, as an ODE in
/// `(θ, θ̇)`.
#[derive(Debug, Clone, Copy)]
pub struct HeldArm {
    /// The true plant.
    pub truth: ArmParams,
    /// The held torque (N·m).
    pub tau: Vec2,
    /// The disturbance torque (both joints), evaluated at the stage's time.
    pub disturbance: SineSpec,
}

impl OdeSystem<4> for HeldArm {
    fn rhs(&self, t: f64, x: &SVector<f64, 4>, dx: &mut SVector<f64, 4>) {
        let d = self.disturbance.at(t);
        let q = Vec2::new(x[0], x[1]);
        let dq = Vec2::new(x[2], x[3]);
        let ddq = self
            .truth
            .forward_dynamics(&q, &dq, &(self.tau + Vec2::new(d, d)));
        *dx = SVector::<f64, 4>::new(dq[0], dq[1], ddq[0], ddq[1]);
    }
}

/// The closed loop of the scenario's true arm and hand with [`Controller`]'s held arm law
/// at the scenario's step (module doc); the hand loops as in [`crate::sim::simulate`].
/// Records as the simulator does; ends with the same outcomes.
pub fn simulate_sampled<R: Recorder + ?Sized>(sc: &Scenario, rec: &mut R) -> Outcome {
    let outcome = run_sampled(sc, rec);
    rec.finish(&outcome);
    outcome
}

fn run_sampled<R: Recorder + ?Sized>(sc: &Scenario, rec: &mut R) -> Outcome {
    let h = sc.step();
    let tables = sc.tables();
    let limits = sc.limits();
    let mut law = SampledRrcf::of(sc);
    let mut fingers = sc.finger_channels();
    let mut samples = vec![FingerSample::default(); fingers.len()];
    let q0 = tables.r1[0].w;
    let mut x = SVector::<f64, 4>::new(q0[0], q0[1], 0.0, 0.0);
    let mut arm = HeldArm {
        truth: sc.arm_truth(),
        tau: Vec2::zeros(),
        disturbance: sc.spec().arm.disturbance,
    };
    for k in 0..sc.samples() {
        let t = k as f64 * h;
        let r2 = tables.r2[k];
        let ud = sc.spec().hand.disturbance.from_unit(tables.u2d_unit[k]);
        for (i, f) in fingers.iter_mut().enumerate() {
            let finger = i + 1;
            let pt = match f.step(r2, ud) {
                Ok(pt) => pt,
                Err(e) => return Outcome::of_finger(t, finger, e),
            };
            let part = Part::Finger(finger);
            if let Some(o) = check(t, part, "force", pt.force, limits.max_force)
                .or_else(|| check(t, part, "pressure", pt.pressure, limits.max_pressure))
            {
                return o;
            }
            samples[i] = FingerSample {
                force: pt.force,
                pressure: pt.pressure,
            };
        }
        let q = Vec2::new(x[0], x[1]);
        let dq = Vec2::new(x[2], x[3]);
        let tau = match law.torque(t, q, dq) {
            Ok(tau) => tau,
            // The state was checked finite and the scenario's reference exists on its grid.
            Err(_) => {
                return Outcome::Diverged {
                    t,
                    part: Part::Arm,
                    quantity: "tau",
                    value: None,
                    limit: None,
                }
            }
        };
        for (c, name) in [(0, "tau_1"), (1, "tau_2")] {
            if let Some(o) = check(t, Part::Arm, name, tau[c], f64::INFINITY) {
                return o;
            }
        }
        let p = sc.links().forward(&q);
        let p_ref = tables.p_ref[k];
        rec.record(&Sample {
            k,
            t,
            q,
            dq,
            q_ref: tables.r1[2 * k].w,
            p,
            p_ref,
            e_xy: (p - p_ref).norm(),
            tau,
            f_ref: r2,
            fingers: &samples,
        });
        if k == sc.samples() - 1 {
            return Outcome::Completed { t };
        }
        arm.tau = tau;
        Rk4.step(&arm, t, h, &mut x);
        let t1 = (k + 1) as f64 * h;
        const NAMES: [&str; 4] = ["theta_1", "theta_2", "theta_dot_1", "theta_dot_2"];
        for (c, name) in NAMES.iter().enumerate() {
            let limit = if c >= 2 {
                limits.max_joint_speed
            } else {
                f64::INFINITY
            };
            if let Some(o) = check(t1, Part::Arm, name, x[c], limit) {
                return o;
            }
        }
    }
    unreachable!("the loop returns at the last sample")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{simulate, Metrics, Trajectory};

    #[test]
    fn hand_law_closed_algebraically_reproduces_the_simulators_hand() {
        let sc = Scenario::paper();
        let mut traj = Trajectory::for_scenario(&sc);
        assert!(simulate(&sc, &mut traj).is_completed());
        let mut c = Controller::new(&sc);
        let truth: Vec<f64> = sc
            .spec()
            .hand
            .fingers
            .iter()
            .map(|f| f.truth().positive)
            .collect();
        let mut forces = vec![0.0; 3];
        let mut p = vec![0.0; 3];
        for k in 0..sc.samples() {
            let t = k as f64 * sc.step();
            let ud = sc.spec().hand.disturbance.at(t);
            let r = c.force_reference(t);
            for i in 0..3 {
                let (cc, g) = c.hand[i].affine(r, 0.0);
                forces[i] = truth[i] * (cc + ud) / (1.0 + truth[i] * g);
            }
            c.pressures(t, &forces, &mut p).unwrap();
            for i in 0..3 {
                assert!((forces[i] - traj.force[i][k]).abs() < 1e-14, "k {k}");
                assert!((p[i] - traj.pressure[i][k]).abs() < 1e-12, "k {k}");
            }
        }
    }

    #[test]
    fn held_law_is_near_the_continuous_law_and_errors_are_reported() {
        let sc = Scenario::paper();
        let mut m = Metrics::for_scenario(&sc);
        assert!(simulate_sampled(&sc, &mut m).is_completed());
        let mut cont = Metrics::for_scenario(&sc);
        simulate(&sc, &mut cont);
        // The held torque differs from the continuous law within a step; both track to a mm.
        assert!(m.endpoint_error_max < 2e-3, "{}", m.endpoint_error_max);
        assert_ne!(m.endpoint_error_max, cont.endpoint_error_max);
        assert_eq!(m.fingers, cont.fingers);

        let mut c = Controller::new(&sc);
        c.torques(0.0, Vec2::zeros(), Vec2::zeros()).unwrap();
        let e = c.torques(0.0, Vec2::zeros(), Vec2::zeros()).unwrap_err();
        assert_eq!(
            e,
            ControllerError::TimeNotIncreasing {
                t: 0.0,
                previous: 0.0
            }
        );
        assert!(matches!(
            c.torques(1.0, Vec2::new(f64::NAN, 0.0), Vec2::zeros()),
            Err(ControllerError::NonFinite {
                quantity: "theta_1",
                ..
            })
        ));
        let mut p = [0.0; 2];
        assert!(matches!(
            c.pressures(0.0, &[0.0, 0.0], &mut p),
            Err(ControllerError::FingerCount { got: 2, fingers: 3 })
        ));
        c.reset();
        assert_eq!(c.arm.integral(), Vec2::zeros());
    }

    #[test]
    fn integral_is_the_rectangle_rule_on_the_held_error() {
        let sc = Scenario::paper();
        let mut law = SampledRrcf::of(&sc);
        let q = Vec2::new(0.1, 0.2);
        law.torque(0.0, q, Vec2::zeros()).unwrap();
        let e0 = law.reference(0.0).unwrap().w - q;
        law.torque(0.01, q, Vec2::zeros()).unwrap();
        assert_eq!(law.integral(), e0 * 0.01);
    }
}
