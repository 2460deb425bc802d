//! One interface over the integrators: [`Stepper`], implemented by the error-controlled
//! [`Dopri5`] and by fixed-step [`Rk4Stepper`], so that a caller advances either the same
//! way. The shape follows diffsol's `OdeSolverMethod`: take one step toward a stop time the
//! step never crosses, read the state at any time of the last step, count the work, and say
//! why the integration could not go on ([`Stepper::Failure`]: [`Dopri5Failure`]; fixed steps
//! cannot fail, their failure type is uninhabited, and a state that is not finite is the
//! caller's to judge).

use crate::numerics::dopri5::{Dopri5, Dopri5Failure, StepCounts};
use crate::numerics::rk4::{OdeSystem, Rk4};
use nalgebra::SVector;

/// An integrator of `ẋ = f(t, x)` advanced one accepted step at a time.
pub trait Stepper<const N: usize> {
    /// Why a step could not be taken.
    type Failure;
    /// The time reached, s.
    fn t(&self) -> f64;
    /// The state at [`Stepper::t`].
    fn x(&self) -> &SVector<f64, N>;
    /// The work done so far.
    fn counts(&self) -> StepCounts;
    /// One accepted step from [`Stepper::t`], never past `t_stop` (> t).
    fn step<S: OdeSystem<N> + ?Sized>(&mut self, sys: &S, t_stop: f64)
        -> Result<(), Self::Failure>;
    /// The state at `t` within the last step (at its ends, its end states exactly).
    fn interpolate(&self, t: f64) -> SVector<f64, N>;
    /// Goes on from `(t, x)` after a discontinuity of the right-hand side.
    fn restart<S: OdeSystem<N> + ?Sized>(&mut self, sys: &S, t: f64, x: SVector<f64, N>);

    /// Steps until `t_out` is reached and returns the state there; `t_stop(t)` is the stop
    /// time of a step starting at `t` (the next discontinuity, or `t_out`'s horizon).
    fn advance_to<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t_out: f64,
        t_stop: impl Fn(f64) -> f64,
    ) -> Result<SVector<f64, N>, Self::Failure> {
        while self.t() < t_out {
            self.step(sys, t_stop(self.t()))?;
        }
        Ok(self.interpolate(t_out))
    }
}

impl<const N: usize> Stepper<N> for Dopri5<N> {
    type Failure = Dopri5Failure;
    fn t(&self) -> f64 {
        Dopri5::t(self)
    }
    fn x(&self) -> &SVector<f64, N> {
        Dopri5::x(self)
    }
    fn counts(&self) -> StepCounts {
        Dopri5::counts(self)
    }
    fn step<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t_stop: f64,
    ) -> Result<(), Dopri5Failure> {
        Dopri5::step(self, sys, t_stop)
    }
    fn interpolate(&self, t: f64) -> SVector<f64, N> {
        self.dense(t)
    }
    fn restart<S: OdeSystem<N> + ?Sized>(&mut self, sys: &S, t: f64, x: SVector<f64, N>) {
        Dopri5::restart(self, sys, t, x)
    }
}

/// Classic RK4 with a fixed step `h` on the grid `t0 + k h` (the times computed from the
/// count, so that they do not drift by round-off), shortened only to end exactly at a stop
/// time closer than `h`. Between a step's ends the state is interpolated linearly: callers
/// that need it accurately read fixed steps at their nodes.
#[derive(Debug, Clone)]
pub struct Rk4Stepper<const N: usize> {
    h: f64,
    t0: f64,
    k: u64,
    t: f64,
    x: SVector<f64, N>,
    t_old: f64,
    x_old: SVector<f64, N>,
    counts: StepCounts,
}

impl<const N: usize> Rk4Stepper<N> {
    /// A stepper at `(t0, x0)` with step `h` (> 0).
    pub fn new(h: f64, t0: f64, x0: SVector<f64, N>) -> Self {
        Rk4Stepper {
            h,
            t0,
            k: 0,
            t: t0,
            x: x0,
            t_old: t0,
            x_old: x0,
            counts: StepCounts::default(),
        }
    }
}

impl<const N: usize> Stepper<N> for Rk4Stepper<N> {
    type Failure = core::convert::Infallible;
    fn t(&self) -> f64 {
        self.t
    }
    fn x(&self) -> &SVector<f64, N> {
        &self.x
    }
    fn counts(&self) -> StepCounts {
        self.counts
    }
    fn step<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t_stop: f64,
    ) -> Result<(), Self::Failure> {
        let rest = t_stop - self.t;
        // A stop within round-off of a whole step (times of order k h carry k ulps) is one.
        let short = rest < self.h * (1.0 - 1e-6);
        let h = if short { rest } else { self.h };
        self.t_old = self.t;
        self.x_old = self.x;
        Rk4.step(sys, self.t, h, &mut self.x);
        self.counts.accepted += 1;
        self.counts.rhs_evaluations += 4;
        if short {
            // Off the grid: a new grid starts at the stop.
            self.t0 = t_stop;
            self.k = 0;
            self.t = t_stop;
        } else {
            self.k += 1;
            self.t = self.t0 + self.k as f64 * self.h;
        }
        Ok(())
    }
    fn interpolate(&self, t: f64) -> SVector<f64, N> {
        if t == self.t || self.t == self.t_old {
            return self.x;
        }
        if t == self.t_old {
            return self.x_old;
        }
        let s = (t - self.t_old) / (self.t - self.t_old);
        self.x_old + (self.x - self.x_old) * s
    }
    fn restart<S: OdeSystem<N> + ?Sized>(&mut self, _sys: &S, t: f64, x: SVector<f64, N>) {
        // At the time reached the grid goes on; elsewhere a new one starts at `t`.
        if t != self.t {
            self.t0 = t;
            self.k = 0;
            self.t = t;
            self.t_old = t;
            self.x_old = x;
        }
        self.x = x;
    }
}

/// Either integrator, chosen at run time (a scenario's `simulation.method`).
#[derive(Debug, Clone)]
pub enum AnyStepper<const N: usize> {
    /// Fixed steps.
    Rk4(Rk4Stepper<N>),
    /// Error-controlled steps.
    Dopri5(Dopri5<N>),
}

macro_rules! each {
    ($self:expr, $s:ident => $e:expr) => {
        match $self {
            AnyStepper::Rk4($s) => $e,
            AnyStepper::Dopri5($s) => $e,
        }
    };
}

impl<const N: usize> Stepper<N> for AnyStepper<N> {
    type Failure = Dopri5Failure;
    fn t(&self) -> f64 {
        each!(self, s => s.t())
    }
    fn x(&self) -> &SVector<f64, N> {
        each!(self, s => Stepper::x(s))
    }
    fn counts(&self) -> StepCounts {
        each!(self, s => Stepper::counts(s))
    }
    fn step<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t_stop: f64,
    ) -> Result<(), Dopri5Failure> {
        match self {
            AnyStepper::Rk4(s) => {
                let Ok(()) = Stepper::step(s, sys, t_stop);
                Ok(())
            }
            AnyStepper::Dopri5(s) => Stepper::step(s, sys, t_stop),
        }
    }
    fn interpolate(&self, t: f64) -> SVector<f64, N> {
        each!(self, s => s.interpolate(t))
    }
    fn restart<S: OdeSystem<N> + ?Sized>(&mut self, sys: &S, t: f64, x: SVector<f64, N>) {
        each!(self, s => Stepper::restart(s, sys, t, x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::dopri5::Dopri5Settings;

    fn oscillator(_t: f64, x: &SVector<f64, 2>, dx: &mut SVector<f64, 2>) {
        dx[0] = x[1];
        dx[1] = -x[0];
    }

    #[test]
    fn fixed_steps_through_the_interface_are_rk4_on_its_grid() {
        let h = 1e-3;
        let x0 = SVector::<f64, 2>::new(1.0, 0.0);
        let mut s = Rk4Stepper::new(h, 0.0, x0);
        let mut x = x0;
        for k in 0..1000 {
            let t1 = (k + 1) as f64 * h;
            let Ok(got) = s.advance_to(&oscillator, t1, |_| t1);
            Rk4.step(&oscillator, k as f64 * h, h, &mut x);
            assert_eq!(got, x, "step {k}");
            assert_eq!(s.t(), t1);
        }
        assert_eq!(s.counts().accepted, 1000);
        assert_eq!(s.counts().rhs_evaluations, 4000);
        // A stop closer than a step shortens the last one to end on it.
        let Ok(()) = s.step(&oscillator, 1.0 + 0.25 * h);
        assert_eq!(s.t(), 1.0 + 0.25 * h);
        let exact = (1.0 + 0.25 * h).cos();
        assert!((s.x()[0] - exact).abs() < 1e-10, "{}", s.x()[0] - exact);
    }

    #[test]
    fn the_error_controlled_stepper_through_the_interface_is_itself() {
        let settings = Dopri5Settings {
            rtol: 1e-9,
            atol: 1e-9,
            max_step: 0.1,
            min_step: 1e-12,
            max_rejections: 50,
        };
        let x0 = SVector::<f64, 2>::new(1.0, 0.0);
        let mut a = Dopri5::new(settings, &oscillator, 0.0, x0, 1.0);
        let mut b = a.clone();
        let mut outs = vec![];
        for k in 1..=100 {
            let t = k as f64 * 0.01;
            outs.push(Stepper::advance_to(&mut a, &oscillator, t, |_| 1.0).unwrap());
        }
        for (k, out) in outs.iter().enumerate() {
            let t = (k + 1) as f64 * 0.01;
            while b.t() < t {
                Dopri5::step(&mut b, &oscillator, 1.0).unwrap();
            }
            assert_eq!(*out, b.dense(t));
            assert!((out[0] - t.cos()).abs() < 1e-8);
        }
        assert_eq!(Stepper::counts(&a), b.counts());
    }
}
