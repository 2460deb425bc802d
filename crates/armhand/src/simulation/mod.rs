//! The closed-loop simulation: the arm's ODE, the hand's per-sample loops, the driver, its
//! outcome, and the recorders that observe it.
//!
//! The parts are separate, as in the paper's block diagrams:
//!
//! * [`ClosedArm`] is the inner loop as an ODE `ẋ = f(t, x)` with `x = (θ, θ̇, ∫(θd − θ))`,
//!   the control law (by default the paper's `τ = D1(r1) + A1(r1 − θ)`, [`RrcfArm`])
//!   evaluated at every integrator stage, or sampled every `arm_period` and held (a digital
//!   law, zero-order hold);
//! * each finger's [`FingerLaw`] (by default the RRCF loop with observers,
//!   [`FingerChannel`], solved exactly) is stepped every `hand_period` (by default at every
//!   output sample `t_k = k h`) and its signals are held in between;
//! * [`Simulator`] advances both, one output sample per [`Simulator::step`], integrating
//!   the arm by the scenario's method ([`crate::numerics::dopri5`] with error control and dense
//!   output, or fixed-step [`crate::numerics::rk4`]), and says why it stopped ([`Outcome`]);
//!   [`Simulator::run`] is built on `step`;
//! * a [`Recorder`] watches every sample without the simulator knowing what it keeps:
//!   [`Metrics`] keeps the summary figures, [`Trajectory`] every signal.

pub mod controller;
// Problems with known answers (the free arm, a scalar test equation) for this crate's tests
// and benchmarks, which reach it as `armhand::simulation::known`; not part of the API.
#[doc(hidden)]
pub mod known;
pub mod outcome;
pub mod summary;
pub mod verify;

use crate::control::finger_loop::FingerChannel;
use crate::control::{ArmSignals, FingerLaw, RrcfArm, ZeroOrderHold};
use crate::model::arm::ArmParams;
use crate::numerics::dopri5::{stages, Dopri5, Dopri5Failure, StepCounts, Try, Verdict};
use crate::numerics::lanes::Lanes;
use crate::numerics::rk4::OdeSystem;
use crate::numerics::stepper::{AnyStepper, Rk4Stepper, Stepper};
use crate::operators::signal::{Jet, Vec2};
use crate::operators::Operator;
pub use crate::scenario::{ExactReference, ReferenceEvaluation};
use crate::scenario::{IntegrationMethod, Scenario, Tables};
pub use crate::simulation::outcome::{Outcome, OutcomeKind, Part};
use nalgebra::SVector;
use serde::Serialize;

/// The arm's state `x = (θ1, θ2, θ̇1, θ̇2, ∫(θd1 − θ1), ∫(θd2 − θ2))`.
pub type ArmState = SVector<f64, 6>;

/// The inner loop as an ODE, reading the reference, the feedforward `D1(r1)` and the
/// disturbance as `reference` says; with the control law `L`, continuous or held.
#[derive(Debug, Clone, Copy)]
pub struct ClosedArm<'a, L = RrcfArm> {
    /// The true plant `Z̃`.
    pub truth: ArmParams,
    /// The control law: an operator from [`ArmSignals`] to the torque (N·m).
    pub law: L,
    /// Time tables.
    pub tables: &'a Tables,
    /// The disturbance torque's bias and amplitude (N·m), both joints.
    pub disturbance: crate::scenario::SineSpec,
    /// How `r1`, `D1(r1)` and `τ_d` are read at a time.
    pub reference: ReferenceEvaluation<'a>,
    /// A torque held by a digital law (N·m); `None`: the law is evaluated at every stage.
    pub held: Option<Vec2>,
}

impl<L: Operator<Input = ArmSignals, Output = Vec2>> ClosedArm<'_, L> {
    /// The index in the half-step tables of time `t`.
    #[inline]
    fn index(&self, t: f64) -> usize {
        self.tables.index(t)
    }

    /// The control torque at table index `j` for the state `x` (N·m).
    #[inline]
    pub fn torque_at(&self, j: usize, x: &ArmState) -> Vec2 {
        self.torque_with(self.tables.r1[j], self.tables.feedforward[j], x)
    }

    /// `r1(t)`, `D1(r1)(t)` and the disturbance's unit sine at `t`, as
    /// [`ClosedArm::reference`] says. A reference that cannot be computed (the path out of
    /// reach between two table points) is NaN, which the integrator reports.
    #[inline(always)]
    fn inputs(&self, t: f64) -> (Jet, Vec2, f64) {
        match &self.reference {
            ReferenceEvaluation::Interpolated => {
                let (r, ff) = self.tables.interpolate(t);
                (r, ff, self.tables.tau_d_unit_at(t))
            }
            ReferenceEvaluation::Table => {
                let j = self.index(t);
                (
                    self.tables.r1[j],
                    self.tables.feedforward[j],
                    self.tables.tau_d_unit[j],
                )
            }
            ReferenceEvaluation::Exact(e) => {
                let nan = Vec2::repeat(f64::NAN);
                let r = e
                    .reference
                    .at(t)
                    .unwrap_or(Jet::new(nan, nan, nan, Vec2::zeros()));
                (r, e.d1.apply(&r), self.disturbance.unit(t))
            }
        }
    }

    /// The control torque for the reference `r`, feedforward `d1_r` and state `x` (N·m).
    #[inline]
    fn torque_with(&self, r: Jet, d1_r: Vec2, x: &ArmState) -> Vec2 {
        self.law.apply(&ArmSignals::of(
            r,
            d1_r,
            Vec2::new(x[0], x[1]),
            Vec2::new(x[2], x[3]),
            Vec2::new(x[4], x[5]),
        ))
    }

    /// The control torque at time `t` (N·m): the held torque of a digital law, or the law
    /// at `(t, x)`.
    pub fn torque(&self, t: f64, x: &ArmState) -> Vec2 {
        match self.held {
            Some(u) => u,
            None => {
                let (r, ff, _) = self.inputs(t);
                self.torque_with(r, ff, x)
            }
        }
    }
}

impl<L: Operator<Input = ArmSignals, Output = Vec2>> OdeSystem<6> for ClosedArm<'_, L> {
    /// `ClosedArm::rhs_lanes` on one lane: the one right-hand side of the closed arm.
    #[inline]
    fn rhs(&self, t: f64, x: &ArmState, dx: &mut ArmState) {
        *dx = ArmState::from(Self::rhs_lanes::<f64>(&[self], t, &(*x).into()));
    }
}

impl<L: Operator<Input = ArmSignals, Output = Vec2>> ClosedArm<'_, L> {
    /// The closed arm's right-hand side `ẋ = (θ̇, θ̈, r1 − θ)` in [`Lanes`]: lane `i` at
    /// `(t[i], x[i])` of `arms[i]` (the scalar [`OdeSystem::rhs`] is the one-lane case). The
    /// reference, the law and the disturbance are each lane's own scalar code (they read
    /// tables at the lane's own time); the dynamics, which all lanes share in form, run in
    /// the lanes ([`crate::model::arm::forward_dynamics`]). Every lane operation is the one-lane
    /// operation on that lane's data, so lane `i` is the scalar result to the bit.
    #[inline(always)]
    fn rhs_lanes<T: Lanes>(arms: &[&Self], t: T, x: &[T; 6]) -> [T; 6] {
        let mut tau = [[0.0; 2]; 4];
        let mut r = [[0.0; 2]; 4];
        for (i, a) in arms.iter().enumerate().take(T::WIDTH) {
            let xi = ArmState::from_fn(|c, _| x[c].lane(i));
            let (r1, ff, unit) = a.inputs(t.lane(i));
            let d = a.disturbance.from_unit(unit);
            let u = match a.held {
                Some(u) => u,
                None => a.torque_with(r1, ff, &xi),
            };
            let ti = u + Vec2::new(d, d);
            tau[i] = [ti[0], ti[1]];
            r[i] = [r1.w[0], r1.w[1]];
        }
        let z = [
            T::from_fn(|i| arms[i].truth.z[0]),
            T::from_fn(|i| arms[i].truth.z[1]),
            T::from_fn(|i| arms[i].truth.z[2]),
        ];
        let ddq = crate::model::arm::forward_dynamics(
            z,
            x[1],
            [x[2], x[3]],
            [T::from_fn(|i| tau[i][0]), T::from_fn(|i| tau[i][1])],
        );
        [
            x[2],
            x[3],
            ddq[0],
            ddq[1],
            T::from_fn(|i| r[i][0]) - x[0],
            T::from_fn(|i| r[i][1]) - x[1],
        ]
    }
}

/// One finger's signals at a sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FingerSample {
    /// Force `F_i` (N).
    pub force: f64,
    /// Commanded pressure `p_i = u_p` (kPa), before the disturbance.
    pub pressure: f64,
}

/// Everything observable at one sample `t_k = k h`.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// Sample index `k`.
    pub k: usize,
    /// Time `t_k` (s).
    pub t: f64,
    /// Joint angles `θ` (rad).
    pub q: Vec2,
    /// Joint velocities `θ̇` (rad/s).
    pub dq: Vec2,
    /// Joint reference `θd` (rad).
    pub q_ref: Vec2,
    /// Endpoint `p = FK(θ)` (m).
    pub p: Vec2,
    /// Desired endpoint `p_d` (m).
    pub p_ref: Vec2,
    /// Endpoint error `‖p − p_d‖` (m).
    pub e_xy: f64,
    /// Control torque `τ(t_k)` (N·m).
    pub tau: Vec2,
    /// Force reference `r2(t_k)` (N).
    pub f_ref: f64,
    /// Per finger.
    pub fingers: &'a [FingerSample],
}

/// An observer of the simulation loop: sees every sample, and the outcome at the end.
pub trait Recorder {
    /// Called once per sample, in order.
    fn record(&mut self, s: &Sample<'_>);
    /// Called once when the run ends, before [`Recorder::finish`], with the integrator's
    /// work.
    fn integration(&mut self, _work: &StepCounts) {}
    /// Called once when the run ends.
    fn finish(&mut self, _outcome: &Outcome) {}
}

impl<A: Recorder, B: Recorder> Recorder for (A, B) {
    fn record(&mut self, s: &Sample<'_>) {
        self.0.record(s);
        self.1.record(s);
    }
    fn integration(&mut self, w: &StepCounts) {
        self.0.integration(w);
        self.1.integration(w);
    }
    fn finish(&mut self, o: &Outcome) {
        self.0.finish(o);
        self.1.finish(o);
    }
}

impl<R: Recorder + ?Sized> Recorder for &mut R {
    fn record(&mut self, s: &Sample<'_>) {
        (**self).record(s)
    }
    fn integration(&mut self, w: &StepCounts) {
        (**self).integration(w)
    }
    fn finish(&mut self, o: &Outcome) {
        (**self).finish(o)
    }
}

/// A recorder that keeps nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Discard;
impl Recorder for Discard {
    fn record(&mut self, _s: &Sample<'_>) {}
}

/// The closed loop of one scenario, advanced one sample at a time, with the arm's control
/// law `L` and the fingers' laws `F` (by default the paper's RRCF design).
#[derive(Debug, Clone)]
pub struct Simulator<'a, L = RrcfArm, F = FingerChannel> {
    scenario: &'a Scenario,
    arm: ClosedArm<'a, L>,
    /// The digital arm law's hold (`simulation.arm_period`; unused by a continuous law).
    hold: ZeroOrderHold,
    x: ArmState,
    k: usize,
    fingers: Vec<F>,
    samples: Vec<FingerSample>,
    done: Option<Outcome>,
    /// The integrator ([`Stepper`]), made at the first step (the error-controlled one
    /// needs the derivative there).
    stepper: Option<AnyStepper<6>>,
}

/// What one sample's integration spans: to `t1 = t_{k+1}`, with error-controlled steps
/// that never cross `t_end` (the horizon or a digital law's next sample) nor a break of the
/// reference.
#[derive(Debug, Clone, Copy)]
struct Span {
    t1: f64,
    t_end: f64,
}

impl Span {
    /// Where a step from `from` must stop.
    #[inline]
    fn t_stop(&self, tables: &Tables, method: IntegrationMethod, from: f64) -> f64 {
        match method {
            IntegrationMethod::Rk4 => self.t1,
            IntegrationMethod::Dopri5 => tables
                .next_break(from)
                .map_or(self.t_end, |b| b.min(self.t_end)),
        }
    }
}

impl<'a> Simulator<'a> {
    /// The paper's design at `t = 0`: `θ(0) = r1(0)`, `θ̇(0) = 0`, `∫e = 0`, `d̂ = 0`.
    pub fn new(scenario: &'a Scenario) -> Self {
        Simulator::with_laws(
            scenario,
            RrcfArm {
                a1: scenario.arm_rcf().a1,
            },
            scenario.finger_channels(),
        )
    }
}

impl<'a, L, F> Simulator<'a, L, F>
where
    L: Operator<Input = ArmSignals, Output = Vec2>,
    F: FingerLaw,
{
    /// A simulator at `t = 0` with the given control laws (one finger law per finger of the
    /// scenario, in order): `θ(0) = r1(0)`, `θ̇(0) = 0`, `∫e = 0`.
    pub fn with_laws(scenario: &'a Scenario, law: L, fingers: Vec<F>) -> Self {
        let tables = scenario.tables();
        let q0 = tables.r1[0].w;
        let n = fingers.len();
        Simulator {
            scenario,
            arm: ClosedArm {
                truth: scenario.arm_truth(),
                law,
                tables,
                disturbance: scenario.spec().arm.disturbance,
                reference: scenario.reference_evaluation(),
                held: None,
            },
            hold: ZeroOrderHold::new(scenario.spec().simulation.arm_period),
            x: ArmState::new(q0[0], q0[1], 0.0, 0.0, 0.0, 0.0),
            k: 0,
            fingers,
            samples: vec![FingerSample::default(); n],
            done: None,
            stepper: None,
        }
    }

    /// The same simulator restarted at `t = 0` from the arm state `x0 = (θ, θ̇, ∫e)` instead
    /// of at rest on the reference (`θ(0) = r1(0)`, `θ̇(0) = 0`, `∫e = 0`): the sample
    /// counter, the integrator and the fingers' laws (reset to their initial state) start
    /// anew. A state that is not finite ends the run at `t = 0` as a divergence.
    pub fn starting_from(mut self, x0: ArmState) -> Self {
        self.x = x0;
        self.k = 0;
        self.done = None;
        self.stepper = None;
        self.arm.held = None;
        self.hold.reset();
        for f in &mut self.fingers {
            f.reset();
        }
        self
    }

    /// The same simulator reading the reference as `r` says instead of as the scenario's
    /// method does ([`Scenario::reference_evaluation`]); for instance the reference
    /// functions at every stage, to check the interpolation.
    pub fn with_reference_evaluation(mut self, r: ReferenceEvaluation<'a>) -> Self {
        self.arm.reference = r;
        self
    }

    /// The integrator's work so far: steps accepted and rejected, right-hand-side
    /// evaluations.
    pub fn work(&self) -> StepCounts {
        self.stepper
            .as_ref()
            .map_or(StepCounts::default(), |s| s.counts())
    }

    /// The current arm state.
    pub fn state(&self) -> &ArmState {
        &self.x
    }

    /// The current sample index `k`.
    pub fn index(&self) -> usize {
        self.k
    }

    /// Processes sample `k` (hand loops, recording), then integrates the arm to `k + 1`.
    /// Returns `Some(outcome)` once the run has ended; later calls return it again.
    pub fn step<R: Recorder + ?Sized>(&mut self, rec: &mut R) -> Option<&Outcome> {
        if self.done.is_some() {
            return self.done.as_ref();
        }
        let span = match self.prelude(rec) {
            Ok(span) => span,
            Err(o) => return self.finish(o, rec),
        };
        let (tables, method) = (
            self.scenario.tables(),
            self.scenario.spec().simulation.method,
        );
        let d = self.stepper.as_mut().expect("made by the prelude");
        let x = d.advance_to(&self.arm, span.t1, |from| span.t_stop(tables, method, from));
        self.postlude(span, x, rec)
    }

    /// Sample `k`'s work before the arm's integration: the hand loops, the torque (a digital
    /// law samples and holds it), the recording; then the span to integrate (the stepper made
    /// at the first sample). `Err` with the outcome that ends the run here.
    fn prelude<R: Recorder + ?Sized>(&mut self, rec: &mut R) -> Result<Span, Outcome> {
        let k = self.k;
        let sc = self.scenario;
        let tables = sc.tables();
        let h = sc.step();
        let t = k as f64 * h;
        let limits = sc.limits();

        // Outer loop, exactly at t_k, every `hand_every` samples (held in between).
        let r2 = tables.r2[k];
        let ud = sc.spec().hand.disturbance.from_unit(tables.u2d_unit[k]);
        let hand_now = k % sc.hand_every() == 0;
        for (i, f) in self.fingers.iter_mut().enumerate() {
            if !hand_now {
                break;
            }
            let finger = i + 1;
            let pt = f
                .step(&(r2, ud))
                .map_err(|e| Outcome::of_finger(t, finger, e))?;
            let part = Part::Finger(finger);
            if let Some(o) = check(t, part, "force", pt.force, limits.max_force)
                .or_else(|| check(t, part, "pressure", pt.pressure, limits.max_pressure))
            {
                return Err(o);
            }
            self.samples[i] = FingerSample {
                force: pt.force,
                pressure: pt.pressure,
            };
        }

        // Inner loop at t_k: torque (a digital law samples and holds it) and endpoint.
        let j = 2 * k;
        let arm_every = sc.arm_every();
        let tau = match arm_every {
            Some(_) => {
                // The digital law through the controller's zero-order hold: sampled at the
                // multiples of the period, held in between (the integration below stops
                // at each sample).
                let (arm, x) = (&self.arm, &self.x);
                let (u, sampled) = self.hold.output(t, || arm.torque_at(j, x));
                if sampled {
                    self.arm.held = Some(u);
                    if let Some(d) = self.stepper.as_mut() {
                        d.restart(&self.arm, t, self.x);
                    }
                }
                u
            }
            None => self.arm.torque_at(j, &self.x),
        };
        for (c, name) in [(0, "tau_1"), (1, "tau_2")] {
            if let Some(o) = check(t, Part::Arm, name, tau[c], f64::INFINITY) {
                return Err(o);
            }
        }
        let q = Vec2::new(self.x[0], self.x[1]);
        let p = sc.links().forward(&q);
        let p_ref = tables.p_ref[k];
        rec.record(&Sample {
            k,
            t,
            q,
            dq: Vec2::new(self.x[2], self.x[3]),
            q_ref: tables.r1[j].w,
            p,
            p_ref,
            e_xy: (p - p_ref).norm(),
            tau,
            f_ref: r2,
            fingers: &self.samples,
        });

        if k == sc.samples() - 1 {
            return Err(Outcome::Completed { t });
        }
        let t1 = (k + 1) as f64 * h;
        let method = sc.spec().simulation.method;
        // Error-controlled steps never cross the horizon or the next sample of a digital
        // law, nor a break of the reference (where its higher derivatives jump); fixed
        // steps go sample to sample.
        let k_stop = match arm_every {
            Some(m) => ((k / m + 1) * m).min(sc.steps()),
            None => sc.steps(),
        };
        let span = Span {
            t1,
            t_end: k_stop as f64 * h,
        };
        let arm = &self.arm;
        let x = self.x;
        self.stepper.get_or_insert_with(|| match method {
            IntegrationMethod::Rk4 => AnyStepper::Rk4(Rk4Stepper::new(h, t, x)),
            IntegrationMethod::Dopri5 => AnyStepper::Dopri5(Dopri5::new(
                sc.spec().simulation.dopri5(),
                arm,
                t,
                x,
                span.t_stop(tables, method, t) - t,
            )),
        });
        Ok(span)
    }

    /// Sample `k`'s work after the arm's integration to `t_{k+1}` (its result `x`): the
    /// state's checks, and the sample counter moved on.
    fn postlude<R: Recorder + ?Sized>(
        &mut self,
        span: Span,
        x: Result<ArmState, Dopri5Failure>,
        rec: &mut R,
    ) -> Option<&Outcome> {
        match x {
            Ok(x) => self.x = x,
            Err(e) => {
                let o = Outcome::IntegratorFailure {
                    t: e.t,
                    step: e.step,
                    error: e.error.is_finite().then_some(e.error),
                    reason: e.reason,
                };
                return self.finish(o, rec);
            }
        }
        self.k += 1;
        const NAMES: [&str; 6] = [
            "theta_1",
            "theta_2",
            "theta_dot_1",
            "theta_dot_2",
            "integral_error_1",
            "integral_error_2",
        ];
        let limits = self.scenario.limits();
        for (c, name) in NAMES.iter().enumerate() {
            let limit = if c == 2 || c == 3 {
                limits.max_joint_speed
            } else {
                f64::INFINITY
            };
            if let Some(o) = check(span.t1, Part::Arm, name, self.x[c], limit) {
                return self.finish(o, rec);
            }
        }
        None
    }

    fn finish<R: Recorder + ?Sized>(&mut self, o: Outcome, rec: &mut R) -> Option<&Outcome> {
        rec.integration(&self.work());
        rec.finish(&o);
        self.done = Some(o);
        self.done.as_ref()
    }

    /// Runs to the end and returns why it stopped.
    pub fn run<R: Recorder + ?Sized>(mut self, rec: &mut R) -> Outcome {
        loop {
            if self.step(rec).is_some() {
                return self.done.take().expect("set by step");
            }
        }
    }
}

/// One lane's simulator in [`run_in_lanes`], with its recorder, its caller's tag and where
/// its current sample stands.
struct Lane<'a, L, F, R, G> {
    sim: Simulator<'a, L, F>,
    rec: R,
    tag: G,
    span: Option<Span>,
    pending: Option<Try>,
}

impl<'a, L, F, R, G> Lane<'a, L, F, R, G>
where
    L: Operator<Input = ArmSignals, Output = Vec2>,
    F: FingerLaw,
    R: Recorder,
{
    /// Runs the lane's simulator on its own (scalar code) until its error-controlled arm
    /// needs a try of a step: `Ok(try)`, or `Err(outcome)` once the run has ended.
    fn next_try(&mut self) -> Result<Try, Outcome> {
        loop {
            if let Some(o) = self.sim.done.take() {
                return Err(o);
            }
            let span = match self.span {
                Some(span) => span,
                None => match self.sim.prelude(&mut self.rec) {
                    Ok(span) => *self.span.insert(span),
                    Err(o) => {
                        self.sim.finish(o, &mut self.rec);
                        continue;
                    }
                },
            };
            let sc = self.sim.scenario;
            let Some(AnyStepper::Dopri5(d)) = self.sim.stepper.as_ref() else {
                // Fixed steps: the scalar step, the lanes have nothing to share.
                self.span = None;
                let x = self
                    .sim
                    .stepper
                    .as_mut()
                    .expect("made by the prelude")
                    .advance_to(&self.sim.arm, span.t1, |_| span.t1);
                self.sim.postlude(span, x, &mut self.rec);
                continue;
            };
            if d.t() < span.t1 {
                let method = sc.spec().simulation.method;
                return Ok(d.propose(span.t_stop(sc.tables(), method, d.t())));
            }
            // `Stepper::advance_to`'s end: the state at t1 by the last step's dense output.
            let x = d.interpolate(span.t1);
            self.span = None;
            self.sim.postlude(span, Ok(x), &mut self.rec);
        }
    }

    fn dopri5(&self) -> &Dopri5<6> {
        match self.sim.stepper.as_ref() {
            Some(AnyStepper::Dopri5(d)) => d,
            _ => unreachable!("a lane with a try steps by dopri5"),
        }
    }

    /// Accepts or rejects the pending try by its stages; a failure ends the run.
    fn conclude<T: Lanes>(
        &mut self,
        p: &Try,
        st: &crate::numerics::dopri5::Stages<T, 6>,
        lane: usize,
    ) {
        let Some(AnyStepper::Dopri5(d)) = self.sim.stepper.as_mut() else {
            unreachable!("a lane with a try steps by dopri5")
        };
        match d.conclude_lane(p, st, lane) {
            Ok(Verdict::Accepted | Verdict::Rejected) => {}
            Err(e) => {
                let span = self.span.take().expect("a try belongs to a sample's span");
                self.sim.postlude(span, Err(e), &mut self.rec);
            }
        }
    }
}

/// Runs simulators side by side in the `T::WIDTH` lanes of [`Lanes`]: `next` hands out the
/// runs (a simulator, its recorder and a tag of the caller's), each lane takes the next one
/// as its run ends, and `done` receives every run's tag, outcome and recorder as it ends
/// (in the order runs end, not the order they were handed out).
///
/// Each lane keeps its own step size, acceptance, hand loops, checks and outcome; only the
/// six stages of a Dormand–Prince try are computed for all lanes at once
/// ([`crate::numerics::dopri5::stages`] in lanes, the arm's right-hand side with the dynamics in
/// lanes). Every lane operation is the scalar run's IEEE operation on that lane's own data,
/// so a run's outcome and recording are the same, to the bit, as [`Simulator::run`]'s
/// whatever its lane and lane-mates (docs/numerics.md; tested by `tests/lanes.rs`). A run
/// stepping by RK4 goes on the scalar path inside its lane.
pub fn run_in_lanes<'a, T, L, F, R, G>(
    mut next: impl FnMut() -> Option<(Simulator<'a, L, F>, R, G)>,
    mut done: impl FnMut(G, Outcome, R),
) where
    T: Lanes,
    L: Operator<Input = ArmSignals, Output = Vec2>,
    F: FingerLaw,
    R: Recorder,
{
    let w = T::WIDTH;
    assert!(w <= 4, "at most four lanes");
    let mut lanes: Vec<Option<Lane<'a, L, F, R, G>>> = (0..w).map(|_| None).collect();
    let mut exhausted = false;
    loop {
        for slot in lanes.iter_mut() {
            loop {
                if slot.is_none() {
                    if exhausted {
                        break;
                    }
                    match next() {
                        Some((sim, rec, tag)) => {
                            *slot = Some(Lane {
                                sim,
                                rec,
                                tag,
                                span: None,
                                pending: None,
                            })
                        }
                        None => {
                            exhausted = true;
                            break;
                        }
                    }
                }
                let lane = slot.as_mut().expect("filled above");
                if lane.pending.is_some() {
                    break;
                }
                match lane.next_try() {
                    Ok(p) => {
                        lane.pending = Some(p);
                        break;
                    }
                    Err(o) => {
                        let lane = slot.take().expect("filled above");
                        done(lane.tag, o, lane.rec);
                    }
                }
            }
        }
        // The lanes with a try; an idle lane computes a copy of the first one's (unread).
        let Some(first) = lanes.iter().position(|l| l.is_some()) else {
            return;
        };
        let live = |i: usize| lanes[i].as_ref().or(lanes[first].as_ref()).expect("live");
        // At most four lanes: fixed arrays, nothing allocated per try.
        let tries: [Try; 4] = core::array::from_fn(|i| {
            live(i.min(w - 1))
                .pending
                .expect("every live lane has a try")
        });
        let x0: [[f64; 6]; 4] = core::array::from_fn(|i| live(i.min(w - 1)).dopri5().x_array());
        let f0: [[f64; 6]; 4] = core::array::from_fn(|i| live(i.min(w - 1)).dopri5().f_array());
        let arms: [&ClosedArm<'a, L>; 4] = core::array::from_fn(|i| &live(i.min(w - 1)).sim.arm);
        let st = stages(
            &mut |t: T, x: &[T; 6]| ClosedArm::rhs_lanes(&arms, t, x),
            T::from_fn(|i| tries[i].t),
            &core::array::from_fn(|c| T::from_fn(|i| x0[i][c])),
            &core::array::from_fn(|c| T::from_fn(|i| f0[i][c])),
            T::from_fn(|i| tries[i].h),
            T::from_fn(|i| tries[i].t_new),
        );
        for (i, slot) in lanes.iter_mut().enumerate() {
            if let Some(lane) = slot.as_mut() {
                let p = lane.pending.take().expect("every live lane has a try");
                lane.conclude(&p, &st, i);
            }
        }
    }
}

#[inline]
pub(crate) fn check(
    t: f64,
    part: Part,
    quantity: &'static str,
    v: f64,
    limit: f64,
) -> Option<Outcome> {
    if !v.is_finite() {
        Some(Outcome::Diverged {
            t,
            part,
            quantity,
            value: None,
            limit: None,
        })
    } else if v.abs() > limit {
        Some(Outcome::Diverged {
            t,
            part,
            quantity,
            value: Some(v),
            limit: Some(limit),
        })
    } else {
        None
    }
}

/// Runs a scenario to its end with a recorder.
pub fn simulate<R: Recorder + ?Sized>(scenario: &Scenario, rec: &mut R) -> Outcome {
    Simulator::new(scenario).run(rec)
}

/// A per-finger summary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FingerMetrics {
    /// `max |F_i − r2|` over all recorded samples (N).
    pub force_error_max: f64,
    /// `max |F_i − r2|` over the samples with `t ≥ settle_time` (N).
    pub force_error_max_settled: f64,
    /// Smallest commanded pressure (kPa).
    pub pressure_min: f64,
    /// Largest commanded pressure (kPa).
    pub pressure_max: f64,
}

/// The summary figures of a run, computed as it goes (no trajectory kept).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Samples recorded.
    pub samples: usize,
    /// `max ‖p − p_d‖` (m).
    pub endpoint_error_max: f64,
    /// Time of the largest endpoint error (s).
    pub endpoint_error_max_t: f64,
    /// RMS of `‖p − p_d‖` over the recorded samples (m).
    pub endpoint_error_rms: f64,
    /// `‖p − p_d‖` at the last recorded sample (m).
    pub endpoint_error_final: f64,
    /// `max_k |τ_j(t_k)|` per joint (N·m).
    pub torque_peak: [f64; 2],
    /// Force error: the largest over the fingers, all samples (N).
    pub force_error_max: f64,
    /// Force error: the largest over the fingers, samples with `t ≥ settle_time` (N).
    pub force_error_max_settled: f64,
    /// The settle time used (s).
    pub settle_time: f64,
    /// Per finger.
    pub fingers: Vec<FingerMetrics>,
    /// The integrator's work for the run.
    pub work: StepCounts,
    #[serde(skip)]
    sum_sq: f64,
    /// `Σ (F_i − r2)²` over the fingers and samples, for [`Metrics::force_error_rms`].
    #[serde(skip)]
    force_sum_sq: f64,
    /// How many finger samples `force_sum_sq` holds.
    #[serde(skip)]
    force_count: usize,
}

impl Metrics {
    /// Empty metrics for `fingers` fingers, counting force errors after `settle_time` (s).
    pub fn new(fingers: usize, settle_time: f64) -> Self {
        Metrics {
            samples: 0,
            endpoint_error_max: 0.0,
            endpoint_error_max_t: 0.0,
            endpoint_error_rms: 0.0,
            endpoint_error_final: 0.0,
            torque_peak: [0.0; 2],
            force_error_max: 0.0,
            force_error_max_settled: 0.0,
            settle_time,
            fingers: vec![
                FingerMetrics {
                    force_error_max: 0.0,
                    force_error_max_settled: 0.0,
                    pressure_min: f64::INFINITY,
                    pressure_max: f64::NEG_INFINITY,
                };
                fingers
            ],
            work: StepCounts::default(),
            sum_sq: 0.0,
            force_sum_sq: 0.0,
            force_count: 0,
        }
    }

    /// Whether a sample at or after `settle_time` was recorded, on the output grid of step
    /// `h` (s): the same comparison [`Metrics`] makes for each sample, so the `*_settled`
    /// figures hold something exactly when this is true.
    pub fn reached_settle_time(&self, h: f64) -> bool {
        self.samples > 0 && (self.samples - 1) as f64 * h >= self.settle_time
    }

    /// RMS of the force error `F_i − r2` over every finger and every recorded sample (N);
    /// `None` if no finger sample was recorded.
    pub fn force_error_rms(&self) -> Option<f64> {
        (self.force_count > 0).then(|| (self.force_sum_sq / self.force_count as f64).sqrt())
    }

    /// The largest commanded pressure magnitude `max |u_p|` over the fingers and the
    /// recorded samples (kPa); `None` if the hand has no finger or nothing was recorded.
    pub fn pressure_peak(&self) -> Option<f64> {
        (self.samples > 0 && !self.fingers.is_empty()).then(|| {
            self.fingers
                .iter()
                .map(|f| f.pressure_min.abs().max(f.pressure_max.abs()))
                .fold(0.0f64, f64::max)
        })
    }

    /// Metrics sized for a scenario.
    pub fn for_scenario(sc: &Scenario) -> Self {
        Metrics::new(
            sc.spec().hand.fingers.len(),
            sc.spec().simulation.settle_time,
        )
    }
}

impl Recorder for Metrics {
    fn integration(&mut self, w: &StepCounts) {
        self.work = *w;
    }
    #[inline]
    fn record(&mut self, s: &Sample<'_>) {
        self.samples += 1;
        if s.e_xy > self.endpoint_error_max {
            self.endpoint_error_max = s.e_xy;
            self.endpoint_error_max_t = s.t;
        }
        self.sum_sq += s.e_xy * s.e_xy;
        self.endpoint_error_rms = (self.sum_sq / self.samples as f64).sqrt();
        self.endpoint_error_final = s.e_xy;
        for j in 0..2 {
            self.torque_peak[j] = self.torque_peak[j].max(s.tau[j].abs());
        }
        let settled = s.t >= self.settle_time;
        for (m, f) in self.fingers.iter_mut().zip(s.fingers) {
            let e = (f.force - s.f_ref).abs();
            self.force_sum_sq += e * e;
            self.force_count += 1;
            m.force_error_max = m.force_error_max.max(e);
            self.force_error_max = self.force_error_max.max(e);
            if settled {
                m.force_error_max_settled = m.force_error_max_settled.max(e);
                self.force_error_max_settled = self.force_error_max_settled.max(e);
            }
            m.pressure_min = m.pressure_min.min(f.pressure);
            m.pressure_max = m.pressure_max.max(f.pressure);
        }
    }
}

/// Every signal of a run, one entry per recorded sample (buffers reserved up front).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// `t_k` (s).
    pub t: Vec<f64>,
    /// `θ` (rad).
    pub q: Vec<Vec2>,
    /// `θd` (rad).
    pub q_ref: Vec<Vec2>,
    /// Endpoint (m).
    pub p: Vec<Vec2>,
    /// Desired endpoint (m).
    pub p_ref: Vec<Vec2>,
    /// `‖p − p_d‖` (m).
    pub e_xy: Vec<f64>,
    /// `τ` (N·m).
    pub tau: Vec<Vec2>,
    /// `r2` (N).
    pub f_ref: Vec<f64>,
    /// Per finger: force (N).
    pub force: Vec<Vec<f64>>,
    /// Per finger: commanded pressure (kPa).
    pub pressure: Vec<Vec<f64>>,
}

impl Trajectory {
    /// An empty trajectory with room for `samples` samples of `fingers` fingers.
    pub fn with_capacity(samples: usize, fingers: usize) -> Self {
        Trajectory {
            t: Vec::with_capacity(samples),
            q: Vec::with_capacity(samples),
            q_ref: Vec::with_capacity(samples),
            p: Vec::with_capacity(samples),
            p_ref: Vec::with_capacity(samples),
            e_xy: Vec::with_capacity(samples),
            tau: Vec::with_capacity(samples),
            f_ref: Vec::with_capacity(samples),
            force: vec![Vec::with_capacity(samples); fingers],
            pressure: vec![Vec::with_capacity(samples); fingers],
        }
    }

    /// Sized for a scenario.
    pub fn for_scenario(sc: &Scenario) -> Self {
        Trajectory::with_capacity(sc.samples(), sc.spec().hand.fingers.len())
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

impl Recorder for Trajectory {
    fn record(&mut self, s: &Sample<'_>) {
        self.t.push(s.t);
        self.q.push(s.q);
        self.q_ref.push(s.q_ref);
        self.p.push(s.p);
        self.p_ref.push(s.p_ref);
        self.e_xy.push(s.e_xy);
        self.tau.push(s.tau);
        self.f_ref.push(s.f_ref);
        for (i, f) in s.fingers.iter().enumerate() {
            self.force[i].push(f.force);
            self.pressure[i].push(f.pressure);
        }
    }
}
