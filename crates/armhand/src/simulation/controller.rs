//! The scenario's controllers as a stepping object, for a plant the library does not own
//! (another simulator, a hardware loop): the caller measures, calls, and applies.
//!
//! * The arm: [`SampledArmLaw`] is what a sampled inner-loop law is — called at the
//!   caller's times `t_i` with the measured `(θ_i, θ̇_i)`, it returns the torque the caller
//!   holds until the next call. The one here, [`DigitalRrcf`], is **the digital law that
//!   `armhand run` runs with `simulation.arm_period` set** ([`crate::simulation::Simulator::step`]):
//!   at its sample times `t_k = k T` (`T` the scenario's `arm_period`; without one, every
//!   call is a sample) it evaluates `τ_k = D1(r1(t_k)) + Kp e_k + Kd ė_k + Ki I(t_k)` with
//!   `e = θd − θ`, `ė = θ̇d − θ̇`, `I(t) = ∫₀ᵗ e`, and holds `τ_k` until `t_{k+1}` (zero-order
//!   hold); a call between two sample times returns the held torque. The law and the hold
//!   are the simulator's own: [`RrcfArm`] on [`ArmSignals::of`] through [`ZeroOrderHold`].
//!
//!   The simulator integrates `I` as a state of the arm's ODE, from the continuous error
//!   between samples. A stepping controller sees the plant only at its calls, so it cannot
//!   have that integral exactly: the continuous `θ(t)` between two calls depends on the
//!   plant's accelerations, which it never measures. Two ways, both here:
//!   - **the plant's integral**: a plant that integrates `∫(θd − θ)` as a state of its own
//!     ODE, as the simulator does ([`SampledArmLaw::torque_with_integral`], the reference
//!     from [`DigitalRrcf::reference`]), gets `armhand run`'s law exactly: the project's own
//!     plant driven so reproduces `armhand run` to round-off;
//!   - **the controller's own integrator** ([`SampledArmLaw::torque`]): `I` advanced between
//!     consecutive calls `t_{i−1}, t_i` (every call, sample or not, is a measurement) by the
//!     cubic Hermite rule on the measured error and its rate,
//!     `I_i = I_{i−1} + Δ/2 (e_{i−1} + e_i) + Δ²/12 (ė_{i−1} − ė_i)`, `Δ = t_i − t_{i−1}`,
//!     exact when `e` is a cubic in `t` on `[t_{i−1}, t_i]` and `O(Δ⁵)` per interval for a
//!     smooth `e` (the torque is held over the interval, so `θ` is smooth there). How close
//!     it comes to the simulator's integral is measured by this module's tests and
//!     docs/python.md.
//! * The hand: per finger, the RRCF law with its observer, as [`crate::control::finger_loop::FingerChannel`]
//!   runs it: given the force `y_k` measured at `t_k`, `e_k = r2(t_k) − β y_k`,
//!   `u_k = B2⁻¹(e_k)`, pressure `u_{p,k} = u_k − d̂_k`, then `d̂_{k+1} = R(y_k) − u_{p,k}`
//!   ([`HandLaw`]). In the paper's loop `y_k` is the force *caused by* `u_{p,k}` (an
//!   algebraic loop, solved exactly); a plant that closes it so ([`HandLaw::affine`]
//!   gives the law as `u_p = c − g y` for that) reproduces `armhand run`. A force measured
//!   one sample late makes the iteration of findings §3, which diverges for β in (2, 3).

use crate::control::finger_loop::FingerChannel;
use crate::control::{ArmSignals, RrcfArm, ZeroOrderHold};
use crate::operators::signal::{Jet, Vec2};
use crate::operators::Operator;
use crate::rcf::arm::{A1, D1};
use crate::rcf::hand::B2Inverse;
use crate::rcf::observer::R;
use crate::scenario::path::{JointReference, ReferenceError};
use crate::scenario::{ForceReferenceSpec, Scenario};
use std::sync::Arc;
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
    /// A commanded pressure left the finger's operating branch: where `armhand run` ends
    /// with the outcome `off-branch`, the controller refuses the sample (its observers not
    /// advanced), so that a loop driving it stops there too.
    #[error(
        "off-branch at t = {t} s: finger {finger}'s pressure {pressure} kPa is off its {} \
         operating branch (armhand run ends here with the outcome off-branch)",
        branch.name()
    )]
    OffBranch {
        /// time, s.
        t: f64,
        /// finger (1-based).
        finger: usize,
        /// the commanded pressure `u_p`, kPa.
        pressure: f64,
        /// the operating branch.
        branch: crate::model::finger::Branch,
    },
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
    /// The torque (N·m) for the measurement `θ` (rad), `θ̇` (rad/s) at `t` (s), with the
    /// law's own memory.
    ///
    /// # Errors
    ///
    /// A time not after the previous call's, a non-finite measurement, a reference that
    /// cannot be built at `t`.
    fn torque(&mut self, t: f64, q: Vec2, dq: Vec2) -> Result<Vec2, ControllerError>;
    /// The torque (N·m) as [`SampledArmLaw::torque`], with the integral of the tracking
    /// error `∫₀ᵗ (θd − θ)` (rad·s) given by the plant instead of the law's own.
    ///
    /// # Errors
    ///
    /// As [`SampledArmLaw::torque`]; a non-finite integral.
    fn torque_with_integral(
        &mut self,
        t: f64,
        q: Vec2,
        dq: Vec2,
        integral: Vec2,
    ) -> Result<Vec2, ControllerError>;
    /// The law's memory (for the RRCF law, `A1`'s integral `I`, rad·s, at the last call).
    fn integral(&self) -> Vec2;
    /// Returns the law to its initial state.
    fn reset(&mut self);
}

/// The digital RRCF arm law of `armhand run` with `simulation.arm_period` (module doc).
#[derive(Debug, Clone)]
pub struct DigitalRrcf {
    /// `A1`.
    pub a1: A1,
    /// `D1` on the model.
    pub d1: D1,
    /// The joint reference `r1` (the scenario's: its tanh path, or the one supplied).
    pub joint_reference: Arc<dyn JointReference>,
    integral: Vec2,
    /// The last call: its time, error and error rate.
    last: Option<(f64, Vec2, Vec2)>,
    /// The simulator's zero-order hold (its period `T`, s; `None`: every call is a sample).
    hold: ZeroOrderHold,
}

/// `∫` over `[0, Δ]` of the cubic with values `e0`, `e1` and slopes `de0`, `de1` at the
/// ends (the cubic Hermite rule).
pub fn hermite_integral(dt: f64, e0: Vec2, de0: Vec2, e1: Vec2, de1: Vec2) -> Vec2 {
    (e0 + e1) * (0.5 * dt) + (de0 - de1) * (dt * dt / 12.0)
}

impl DigitalRrcf {
    /// The law of a scenario (its `arm_period`), at `I = 0`, nothing held.
    pub fn of(sc: &Scenario) -> Self {
        let rcf = sc.arm_rcf();
        DigitalRrcf {
            a1: rcf.a1,
            d1: rcf.d1,
            joint_reference: sc.joint_reference_arc(),
            integral: Vec2::zeros(),
            last: None,
            hold: ZeroOrderHold::new(sc.spec().simulation.arm_period),
        }
    }

    /// The sample period `T` (s); `None`: every call is a sample.
    pub fn period(&self) -> Option<f64> {
        self.hold.period()
    }

    /// The joint reference `r1(t)`.
    ///
    /// # Errors
    ///
    /// The path point out of reach or singular.
    pub fn reference(&self, t: f64) -> Result<Jet, ReferenceError> {
        self.joint_reference.at(t)
    }

    fn step(
        &mut self,
        t: f64,
        q: Vec2,
        dq: Vec2,
        given: Option<Vec2>,
    ) -> Result<Vec2, ControllerError> {
        finite("t", t, t)?;
        for (name, v) in [
            ("theta_1", q[0]),
            ("theta_2", q[1]),
            ("theta_dot_1", dq[0]),
            ("theta_dot_2", dq[1]),
        ] {
            finite(name, v, t)?;
        }
        if let Some(i) = given {
            finite("integral_error_1", i[0], t)?;
            finite("integral_error_2", i[1], t)?;
        }
        if let Some((previous, _, _)) = self.last {
            if t <= previous {
                return Err(ControllerError::TimeNotIncreasing { t, previous });
            }
        }
        let r = self.reference(t)?;
        let (e, de) = (r.w - q, r.dw - dq);
        let integral = match (given, self.last) {
            (Some(i), _) => i,
            (None, Some((t0, e0, de0))) => self.integral + hermite_integral(t - t0, e0, de0, e, de),
            (None, None) => Vec2::zeros(),
        };
        // The simulator's law (`RrcfArm` on `ArmSignals::of`) through its hold.
        let (law, d1) = (RrcfArm { a1: self.a1 }, &self.d1);
        let (tau, _) = self.hold.output(t, || {
            law.apply(&ArmSignals::of(r, d1.apply(&r), q, dq, integral))
        });
        self.integral = integral;
        self.last = Some((t, e, de));
        Ok(tau)
    }
}

fn finite(quantity: &'static str, value: f64, t: f64) -> Result<(), ControllerError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ControllerError::NonFinite { quantity, value, t })
    }
}

impl SampledArmLaw for DigitalRrcf {
    fn torque(&mut self, t: f64, q: Vec2, dq: Vec2) -> Result<Vec2, ControllerError> {
        self.step(t, q, dq, None)
    }
    fn torque_with_integral(
        &mut self,
        t: f64,
        q: Vec2,
        dq: Vec2,
        integral: Vec2,
    ) -> Result<Vec2, ControllerError> {
        self.step(t, q, dq, Some(integral))
    }
    fn integral(&self) -> Vec2 {
        self.integral
    }
    fn reset(&mut self) {
        self.integral = Vec2::zeros();
        self.last = None;
        self.hold.reset();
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
    /// The operating branch the scenario declares (`None`: the sign-of-error rule, which
    /// follows either).
    pub operating: Option<crate::model::finger::Branch>,
    estimate: f64,
}

impl HandLaw {
    /// The law of finger channel `c`, at `d̂ = 0`.
    pub fn of(c: &FingerChannel) -> Self {
        HandLaw {
            beta: c.lp.a2.beta,
            b2_inverse: c.lp.b2_inverse,
            r: c.observer.r,
            operating: c.operating,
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
pub struct Controller<L = DigitalRrcf> {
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
        Controller::with_arm(sc, DigitalRrcf::of(sc))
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

    /// The torques (N·m) as [`Controller::torques`], with the plant's integral of the
    /// tracking error `∫₀ᵗ (θd − θ)` (rad·s) instead of the law's own.
    ///
    /// # Errors
    ///
    /// See [`SampledArmLaw::torque_with_integral`].
    pub fn torques_with_integral(
        &mut self,
        t: f64,
        q: Vec2,
        dq: Vec2,
        integral: Vec2,
    ) -> Result<Vec2, ControllerError> {
        self.arm.torque_with_integral(t, q, dq, integral)
    }

    /// The force reference `r2(t)` (N).
    pub fn force_reference(&self, t: f64) -> f64 {
        self.reference.at(t)
    }

    /// The pressures (kPa) for the forces (N) measured at `t` (s); advances the observers.
    ///
    /// # Errors
    ///
    /// A time not after the previous call's, a non-finite force, a wrong number of forces;
    /// a commanded pressure off the finger's declared operating branch
    /// ([`ControllerError::OffBranch`], as `armhand run` ends `off-branch`; the controller
    /// knows the pressure it commands, not the plant's disturbance `u_d` that `run` adds).
    /// On an error no observer is advanced.
    pub fn pressures(
        &mut self,
        t: f64,
        forces: &[f64],
        out: &mut [f64],
    ) -> Result<(), ControllerError> {
        self.check_hand(t, forces)?;
        let r = self.force_reference(t);
        for (i, (law, &y)) in self.hand.iter().zip(forces).enumerate() {
            let pressure = law.pressure(r, y);
            if let Some(branch) = law.operating {
                if !branch.contains(pressure) {
                    return Err(ControllerError::OffBranch {
                        t,
                        finger: i + 1,
                        pressure,
                        branch,
                    });
                }
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::arm::ArmParams;
    use crate::numerics::rk4::{OdeSystem, Rk4};
    use crate::scenario::{IntegrationMethod, SineSpec};
    use crate::simulation::{simulate, Trajectory};
    use nalgebra::SVector;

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

    /// The force fed one sample late (the plant's response to the previous pressure, the
    /// obvious mistake) drives a finger's commanded pressure off its operating branch; the
    /// controller refuses that sample, as `armhand run` ends `off-branch`, and leaves its
    /// observers where they were.
    #[test]
    fn a_pressure_off_the_operating_branch_is_refused_not_settled_on() {
        use crate::model::finger::{Branch, ForceModel};
        use crate::operators::Operator;
        let sc = Scenario::paper();
        let mut c = Controller::new(&sc);
        let plants: Vec<ForceModel> = sc.finger_channels().iter().map(|f| f.lp.plant).collect();
        let mut late = vec![0.0; 3];
        let mut p = vec![0.0; 3];
        let mut refused = None;
        for k in 0..sc.samples() {
            let t = k as f64 * sc.step();
            let ud = sc.spec().hand.disturbance.at(t);
            match c.pressures(t, &late, &mut p) {
                Ok(()) => {
                    for i in 0..3 {
                        assert!(c.hand[i].operating.unwrap().contains(p[i]), "k {k}");
                        late[i] = plants[i].apply(&(p[i] + ud));
                    }
                }
                Err(e) => {
                    refused = Some((k, e));
                    break;
                }
            }
        }
        let (k, e) = refused.expect("the late force leaves the branch");
        let ControllerError::OffBranch {
            t,
            finger,
            pressure,
            branch,
        } = e.clone()
        else {
            panic!("{e}");
        };
        assert_eq!(t, k as f64 * sc.step());
        assert_eq!(branch, Branch::Positive);
        assert!(pressure < 0.0 && (1..=3).contains(&finger), "{e}");
        assert!(e.to_string().contains("off-branch"), "{e}");
        // Refused: the observers did not move, so the same call is refused again.
        let estimates: Vec<f64> = c.hand.iter().map(HandLaw::estimate).collect();
        let t_next = t + 0.5 * sc.step();
        assert!(matches!(
            c.pressures(t_next, &late, &mut p),
            Err(ControllerError::OffBranch { .. })
        ));
        let after: Vec<f64> = c.hand.iter().map(HandLaw::estimate).collect();
        assert_eq!(estimates, after);
    }

    /// A plant outside the simulator: the true arm under the held torque and the
    /// disturbance torque, with the integral of the tracking error as a state of its ODE
    /// (the reference from the controller).
    struct Plant<'a> {
        truth: ArmParams,
        disturbance: SineSpec,
        law: &'a DigitalRrcf,
        tau: Vec2,
    }

    impl OdeSystem<6> for Plant<'_> {
        fn rhs(&self, t: f64, x: &SVector<f64, 6>, dx: &mut SVector<f64, 6>) {
            let d = self.disturbance.at(t);
            let q = Vec2::new(x[0], x[1]);
            let dq = Vec2::new(x[2], x[3]);
            let ddq = self
                .truth
                .forward_dynamics(&q, &dq, &(self.tau + Vec2::new(d, d)));
            let r = self.law.reference(t).unwrap().w;
            *dx = SVector::<f64, 6>::new(dq[0], dq[1], ddq[0], ddq[1], r[0] - q[0], r[1] - q[1]);
        }
    }

    /// The paper's scenario integrated by RK4, with a digital arm law every `every` steps.
    fn digital(every: usize, horizon: f64) -> Scenario {
        let mut spec = Scenario::paper().spec().clone();
        spec.simulation.method = IntegrationMethod::Rk4;
        spec.simulation.horizon = horizon;
        spec.simulation.arm_period = Some(every as f64 * spec.simulation.step);
        Scenario::resolve(spec).unwrap()
    }

    /// Drives the plant through the controller, calling it at every step of the scenario:
    /// with the plant's integral, or with the controller's own. Returns `θ`, `τ`, the
    /// plant's integral and the controller's at every sample.
    fn drive(sc: &Scenario, plant_integral: bool) -> [Vec<Vec2>; 4] {
        let h = sc.step();
        let mut c = Controller::new(sc);
        let q0 = sc.tables().r1[0].w;
        let mut x = SVector::<f64, 6>::new(q0[0], q0[1], 0.0, 0.0, 0.0, 0.0);
        let (mut qs, mut taus, mut is, mut own) = (vec![], vec![], vec![], vec![]);
        for k in 0..sc.samples() {
            let t = k as f64 * h;
            let q = Vec2::new(x[0], x[1]);
            let dq = Vec2::new(x[2], x[3]);
            let i = Vec2::new(x[4], x[5]);
            let tau = if plant_integral {
                c.torques_with_integral(t, q, dq, i).unwrap()
            } else {
                c.torques(t, q, dq).unwrap()
            };
            qs.push(q);
            taus.push(tau);
            is.push(i);
            own.push(c.arm.integral());
            let plant = Plant {
                truth: sc.arm_truth(),
                disturbance: sc.spec().arm.disturbance,
                law: &c.arm,
                tau,
            };
            Rk4.step(&plant, t, h, &mut x);
        }
        [qs, taus, is, own]
    }

    fn largest(a: &[Vec2], b: &[Vec2]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).amax())
            .fold(0.0, f64::max)
    }

    #[test]
    fn with_the_plants_integral_the_controller_reproduces_armhand_run() {
        let sc = digital(2, 12.0);
        let mut tr = Trajectory::for_scenario(&sc);
        assert!(simulate(&sc, &mut tr).is_completed());
        let [q, tau, _, _] = drive(&sc, true);
        let dq = largest(&q, &tr.q);
        let dtau = largest(&tau, &tr.tau);
        eprintln!("plant's integral: θ {dq:e} rad, τ {dtau:e} N·m");
        // Round-off: the reference and the disturbance evaluated at the stage times instead
        // of read from the scenario's tables.
        // Measured 3.3e-16 rad and 1.0e-13 N·m.
        assert!(dq < 1e-14, "θ differs by {dq:e} rad");
        assert!(dtau < 1e-12, "τ differs by {dtau:e} N·m");
        // One hold in both: the torque is held over the period (calls between two sample
        // times return it), and the simulator's samples are the controller's.
        let held = |tau: &[Vec2]| -> Vec<usize> {
            (1..tau.len()).filter(|&k| tau[k] == tau[k - 1]).collect()
        };
        assert!(tau.chunks(2).all(|p| p.len() < 2 || p[0] == p[1]));
        assert!(tr.tau.chunks(2).all(|p| p.len() < 2 || p[0] == p[1]));
        assert_eq!(held(&tau), held(&tr.tau));
        assert_eq!(held(&tau), (1..tau.len()).step_by(2).collect::<Vec<_>>());
    }

    #[test]
    fn the_controllers_own_integral_comes_within_its_quadrature_error() {
        // The controller's own integral (cubic Hermite between calls) against the plant's
        // continuous one: the whole difference of the two drives below. Measured on the
        // paper's 12 s run by RK4 at h = 1 ms, T = 2 ms: the integral within 8.5e-13 rad·s
        // of the simulator's, θ within 9.7e-13 rad, τ within 4.5e-10 N·m.
        let sc = digital(2, 12.0);
        let mut tr = Trajectory::for_scenario(&sc);
        assert!(simulate(&sc, &mut tr).is_completed());
        let [q, tau, plant_i, own_i] = drive(&sc, false);
        let di = largest(&own_i, &plant_i);
        let dq = largest(&q, &tr.q);
        let dtau = largest(&tau, &tr.tau);
        eprintln!("own integral: I {di:e} rad·s, θ {dq:e} rad, τ {dtau:e} N·m");
        assert!(di < 2e-12, "I differs by {di:e} rad·s");
        assert!(dq < 2e-12, "θ differs by {dq:e} rad");
        assert!(dtau < 1e-9, "τ differs by {dtau:e} N·m");
        // Not round-off: the rule's error is there, and Ki carries it to the torque.
        assert!(dtau > 1e-12, "τ differs by only {dtau:e} N·m");
    }

    #[test]
    fn hermite_rule_is_exact_for_cubics_and_the_law_holds_its_torque() {
        let (a, b, c, d) = (0.3, -1.2, 2.5, -4.0);
        let f = |t: f64| a + b * t + c * t * t + d * t * t * t;
        let df = |t: f64| b + 2.0 * c * t + 3.0 * d * t * t;
        let big_f = |t: f64| a * t + b * t * t / 2.0 + c * t.powi(3) / 3.0 + d * t.powi(4) / 4.0;
        let (t0, t1) = (0.2, 0.35);
        let v = |x: f64| Vec2::new(x, -x);
        let got = hermite_integral(t1 - t0, v(f(t0)), v(df(t0)), v(f(t1)), v(df(t1)));
        let want = big_f(t1) - big_f(t0);
        assert!((got[0] - want).abs() < 1e-15 && (got[1] + want).abs() < 1e-15);

        let sc = digital(3, 1.0);
        let mut law = DigitalRrcf::of(&sc);
        let q = Vec2::new(0.1, 0.2);
        let t = |k: usize| k as f64 * 1e-3;
        let tau0 = law.torque(t(0), q, Vec2::zeros()).unwrap();
        assert_eq!(law.torque(t(1), q, Vec2::zeros()).unwrap(), tau0);
        assert_eq!(law.torque(t(2), q, Vec2::zeros()).unwrap(), tau0);
        let tau3 = law.torque(t(3), q, Vec2::zeros()).unwrap();
        assert_ne!(tau3, tau0);
        // Every call is a measurement: the integral went through t1 and t2.
        let mut lone = DigitalRrcf::of(&sc);
        lone.torque(t(0), q, Vec2::zeros()).unwrap();
        lone.torque(t(3), q, Vec2::zeros()).unwrap();
        assert_ne!(lone.integral(), law.integral());
        assert!((lone.integral() - law.integral()).amax() < 1e-9);
    }

    #[test]
    fn bad_calls_are_errors_and_reset_returns_to_the_start() {
        let sc = Scenario::paper();
        let mut c = Controller::new(&sc);
        let tau = c.torques(0.0, Vec2::zeros(), Vec2::zeros()).unwrap();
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
        assert!(matches!(
            c.torques_with_integral(
                1.0,
                Vec2::zeros(),
                Vec2::zeros(),
                Vec2::new(0.0, f64::INFINITY)
            ),
            Err(ControllerError::NonFinite {
                quantity: "integral_error_2",
                ..
            })
        ));
        let mut p = [0.0; 2];
        assert!(matches!(
            c.pressures(0.0, &[0.0, 0.0], &mut p),
            Err(ControllerError::FingerCount { got: 2, fingers: 3 })
        ));
        c.torques(0.5, Vec2::new(0.1, 0.1), Vec2::zeros()).unwrap();
        assert_ne!(c.arm.integral(), Vec2::zeros());
        c.reset();
        assert_eq!(c.arm.integral(), Vec2::zeros());
        assert_eq!(c.torques(0.0, Vec2::zeros(), Vec2::zeros()).unwrap(), tau);
    }
}
