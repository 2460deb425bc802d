//! The Dormand–Prince 5(4) embedded Runge–Kutta pair with error control and dense output.
//!
//! For `ẋ = f(t, x)` a step of size `h` evaluates seven stages (the last is the first of the
//! next step, "first same as last", so six new evaluations per accepted step), advances with
//! the fifth-order solution and estimates the local error from the difference with the
//! embedded fourth-order one (Dormand & Prince 1980; coefficients and dense output as in
//! Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.5 and §II.6). The error norm is the RMS
//! of `err_i / (atol + rtol · max(|x_i|, |x⁺_i|))`; a step is accepted when it is ≤ 1, and the
//! next step is chosen by the PI controller of Hairer's `dopri5` (exponents 0.2 − 0.75 β and
//! β = 0.04, safety 0.9, factors in [0.2, 10]).
//!
//! Between the ends of the last accepted step, [`Dopri5::dense`] gives the state by the
//! method's fourth-order continuous extension, so a caller reads the solution on its own
//! grid without forcing the step size onto it. A step never crosses the `t_stop` the caller
//! gives (the end of the horizon, or a discontinuity of the right-hand side such as a
//! zero-order-hold control law); after such a discontinuity the caller calls
//! [`Dopri5::restart`].
//!
//! Written here rather than taken from a crate: the simulation interleaves the integrator
//! with the hand's sampled loops and reads the state on the output grid one sample at a
//! time, so it needs a stepper that is advanced one accepted step at a time, allocates
//! nothing, works on nalgebra's fixed-size vectors, and says why it stops; see
//! `docs/numerics.md` for the crates considered.

use crate::numerics::lanes::Lanes;
use crate::numerics::rk4::OdeSystem;
use nalgebra::SVector;
use serde::Serialize;

/// Tolerances and limits of the error control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Settings {
    /// Relative tolerance (dimensionless, > 0).
    pub rtol: f64,
    /// Absolute tolerance (the state's units, > 0).
    pub atol: f64,
    /// Largest step (s, > 0).
    pub max_step: f64,
    /// Smallest step (s, > 0): a step that must shrink below it ends the integration.
    pub min_step: f64,
    /// Most rejections in a row before the integration gives up.
    pub max_rejections: u32,
}

/// Why the error control could not continue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FailureReason {
    /// The step needed to meet the tolerance is below the floor `min_step`.
    StepTooSmall,
    /// `max_rejections` steps in a row were rejected.
    TooManyRejections,
}

impl FailureReason {
    /// A short phrase for messages.
    pub fn describe(self) -> &'static str {
        match self {
            FailureReason::StepTooSmall => "the step fell below its floor",
            FailureReason::TooManyRejections => "too many rejected steps in a row",
        }
    }
}

/// The integrator could not meet its tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5Failure {
    /// Where the integration stood (the last accepted time), s.
    pub t: f64,
    /// The step last tried, s.
    pub step: f64,
    /// The error estimate of the last try (in tolerance units; infinite if the stages were
    /// not finite).
    pub error: f64,
    /// Why.
    pub reason: FailureReason,
}

/// Counts of the work done.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct StepCounts {
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Evaluations of the right-hand side.
    pub rhs_evaluations: u64,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// The stepper: its time, state, derivative there (first same as last), the next step and
/// the dense-output coefficients of the last accepted step.
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    settings: Dopri5Settings,
    t: f64,
    x: SVector<f64, N>,
    f: SVector<f64, N>,
    h: f64,
    /// `ln max(err, 1e-4)` of the last accepted step (the PI controller's memory).
    ln_fac_old: f64,
    last_rejected: bool,
    /// Start of the last accepted step and its size.
    t_old: f64,
    h_old: f64,
    /// Dense output coefficients.
    r: [SVector<f64, N>; 5],
    counts: StepCounts,
    /// Rejections in a row of the step being tried.
    rejections: u32,
}

impl<const N: usize> Dopri5<N> {
    /// A stepper at `(t0, x0)`; the first step is chosen from the derivatives (Hairer's
    /// `hinit`), capped by `max_step` and by `span` (s, the length of the interval to come).
    pub fn new<S: OdeSystem<N> + ?Sized>(
        settings: Dopri5Settings,
        sys: &S,
        t0: f64,
        x0: SVector<f64, N>,
        span: f64,
    ) -> Self {
        let mut s = Dopri5 {
            settings,
            t: t0,
            x: x0,
            f: SVector::zeros(),
            h: 0.0,
            ln_fac_old: 1e-4f64.ln(),
            last_rejected: false,
            t_old: t0,
            h_old: 0.0,
            r: [
                x0,
                SVector::zeros(),
                SVector::zeros(),
                SVector::zeros(),
                SVector::zeros(),
            ],
            counts: StepCounts::default(),
            rejections: 0,
        };
        sys.rhs(t0, &x0, &mut s.f);
        s.counts.rhs_evaluations += 1;
        s.h = s.initial_step(sys, span);
        s
    }

    fn norm(&self, v: &SVector<f64, N>, scale_of: &SVector<f64, N>) -> f64 {
        let st = &self.settings;
        let mut sum = 0.0;
        for i in 0..N {
            let sk = st.atol + st.rtol * scale_of[i].abs();
            sum += (v[i] / sk).powi(2);
        }
        (sum / N as f64).sqrt()
    }

    fn initial_step<S: OdeSystem<N> + ?Sized>(&mut self, sys: &S, span: f64) -> f64 {
        let cap = self
            .settings
            .max_step
            .min(span.abs())
            .max(self.settings.min_step);
        let d0 = self.norm(&self.x, &self.x);
        let d1 = self.norm(&self.f, &self.x);
        let mut h = if d0 < 1e-10 || d1 < 1e-10 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h = h.min(cap);
        let x1 = self.x + self.f * h;
        let mut f1 = SVector::zeros();
        sys.rhs(self.t + h, &x1, &mut f1);
        self.counts.rhs_evaluations += 1;
        let d2 = self.norm(&(f1 - self.f), &self.x) / h;
        let m = d1.max(d2);
        let h1 = if m <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / m).powf(0.2)
        };
        let h = (100.0 * h).min(h1).min(cap);
        if h.is_finite() && h > 0.0 {
            h
        } else {
            cap
        }
    }

    /// Restarts at `(t, x)` after a discontinuity of the right-hand side: the derivative is
    /// evaluated anew; the step size is kept.
    pub fn restart<S: OdeSystem<N> + ?Sized>(&mut self, sys: &S, t: f64, x: SVector<f64, N>) {
        self.t = t;
        self.x = x;
        sys.rhs(t, &x, &mut self.f);
        self.counts.rhs_evaluations += 1;
        self.last_rejected = false;
    }

    /// The time reached, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The state at [`Dopri5::t`].
    pub fn x(&self) -> &SVector<f64, N> {
        &self.x
    }

    /// The work done so far.
    pub fn counts(&self) -> StepCounts {
        self.counts
    }

    /// The state at `t` in the last accepted step `[t_old, t_old + h]` by the continuous
    /// extension (at the step's ends, its end states exactly).
    pub fn dense(&self, t: f64) -> SVector<f64, N> {
        if t == self.t {
            return self.x;
        }
        if self.h_old == 0.0 {
            return self.r[0];
        }
        let th = (t - self.t_old) / self.h_old;
        let th1 = 1.0 - th;
        let r = &self.r;
        r[0] + (r[1] + (r[2] + (r[3] + r[4] * th1) * th) * th1) * th
    }

    /// Takes one accepted step from [`Dopri5::t`], never past `t_stop` (> t), rejecting and
    /// shrinking as the tolerance needs: [`Dopri5::propose`], [`stages`] and
    /// [`Dopri5::conclude`] until a try is accepted or the control gives up.
    pub fn step<S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t_stop: f64,
    ) -> Result<(), Dopri5Failure> {
        let mut rhs = |t: f64, x: &[f64; N]| {
            let mut dx = SVector::<f64, N>::zeros();
            sys.rhs(t, &SVector::from(*x), &mut dx);
            dx.into()
        };
        loop {
            let p = self.propose(t_stop);
            let st = stages(&mut rhs, p.t, &self.x.into(), &self.f.into(), p.h, p.t_new);
            match self.conclude(&p, &st)? {
                Verdict::Accepted => return Ok(()),
                Verdict::Rejected => {}
            }
        }
    }

    /// The next try from [`Dopri5::t`] toward `t_stop` (> t): the controller's step, capped
    /// by `max_step`, and the exact rest to `t_stop` when that is within reach (or nearly:
    /// no sliver step).
    pub fn propose(&self, t_stop: f64) -> Try {
        let st = &self.settings;
        let mut h = self.h.min(st.max_step);
        let rest = t_stop - self.t;
        let last = h >= rest * (1.0 - 1e-12) || rest - h < 1e-3 * st.min_step;
        if last {
            h = rest;
        }
        Try {
            t: self.t,
            h,
            t_new: if last { t_stop } else { self.t + h },
            last,
        }
    }

    /// The state, as an array (what [`stages`] starts from).
    pub fn x_array(&self) -> [f64; N] {
        self.x.into()
    }

    /// The derivative at [`Dopri5::t`] (the try's first stage), as an array.
    pub fn f_array(&self) -> [f64; N] {
        self.f.into()
    }

    /// Accepts or rejects the try `p` whose [`stages`] are `s` (computed from this stepper's
    /// state): on acceptance the stepper moves to its end with the dense output of the step;
    /// on rejection it shrinks the step; past `max_rejections` in a row, or below
    /// `min_step`, it gives up.
    pub fn conclude(&mut self, p: &Try, s: &Stages<f64, N>) -> Result<Verdict, Dopri5Failure> {
        self.conclude_lane(p, s, 0)
    }

    /// [`Dopri5::conclude`] with the stages of lane `lane` of `s` (read in place, not
    /// copied out first).
    #[inline]
    pub fn conclude_lane<T: Lanes>(
        &mut self,
        p: &Try,
        s: &Stages<T, N>,
        lane: usize,
    ) -> Result<Verdict, Dopri5Failure> {
        let st = self.settings;
        let expo1 = 0.2 - 0.04 * 0.75;
        let (t, h) = (p.t, p.h);
        self.counts.rhs_evaluations += 6;
        let x = self.x;
        let x_new = SVector::<f64, N>::from_fn(|i, _| s.x_new[i].lane(lane));
        let mut err = {
            let mut sum = 0.0;
            for i in 0..N {
                let sk = st.atol + st.rtol * x[i].abs().max(x_new[i].abs());
                sum += (s.e[i].lane(lane) / sk).powi(2);
            }
            (sum / N as f64).sqrt()
        };
        if !err.is_finite() || !x_new.iter().all(|v| v.is_finite()) {
            err = f64::INFINITY;
        }
        // err^expo1 and err_old^β by one logarithm and two exponentials: `powf` twice a
        // step was a tenth of a run's time.
        let ln_err = err.ln();
        let fac11 = (expo1 * ln_err).exp();
        if err <= 1.0 {
            let fac = (fac11 / (0.04 * self.ln_fac_old).exp() / 0.9).clamp(0.1, 5.0);
            let mut h_new = h / fac;
            if self.last_rejected {
                h_new = h_new.min(h);
            }
            self.ln_fac_old = ln_err.max(1e-4f64.ln());
            self.last_rejected = false;
            self.rejections = 0;
            let k = |j: usize| SVector::<f64, N>::from_fn(|i, _| s.k[j][i].lane(lane));
            let (k1, k3, k4, k5, k6, k7) = (k(0), k(2), k(3), k(4), k(5), k(6));
            // Dense output (Hairer's dopri5 `contd5`).
            let dx = x_new - x;
            let bspl = k1 * h - dx;
            self.r = [
                x,
                dx,
                bspl,
                dx - k7 * h - bspl,
                (k1 * D1 + k3 * D3 + k4 * D4 + k5 * D5 + k6 * D6 + k7 * D7) * h,
            ];
            self.t_old = t;
            self.h_old = h;
            self.t = p.t_new;
            self.x = x_new;
            self.f = k7;
            self.counts.accepted += 1;
            // A last step clipped to t_stop keeps the step the controller wanted.
            self.h = if p.last { h_new.max(self.h) } else { h_new };
            return Ok(Verdict::Accepted);
        }
        self.counts.rejected += 1;
        self.rejections += 1;
        self.last_rejected = true;
        let h_new = if err.is_finite() {
            h / (fac11 / 0.9).min(5.0)
        } else {
            0.1 * h
        };
        let fail = |reason| Dopri5Failure {
            t,
            step: h,
            error: err,
            reason,
        };
        if self.rejections >= st.max_rejections {
            self.rejections = 0;
            return Err(fail(FailureReason::TooManyRejections));
        }
        if h_new < st.min_step {
            self.rejections = 0;
            return Err(fail(FailureReason::StepTooSmall));
        }
        self.h = h_new;
        Ok(Verdict::Rejected)
    }
}

/// One try of a step: from `t` by `h` to `t_new` (exactly `t_stop` for the `last` try).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Try {
    /// Start, s.
    pub t: f64,
    /// Size, s.
    pub h: f64,
    /// End, s.
    pub t_new: f64,
    /// Whether the try ends at the caller's `t_stop`.
    pub last: bool,
}

/// What [`Dopri5::conclude`] made of a try.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The stepper moved to the try's end.
    Accepted,
    /// The step was shrunk; try again.
    Rejected,
}

/// The stages of one try in [`Lanes`]: `k[0] … k[6]` (`k1 = f(t, x)` given, `k7` at the
/// new point, the next step's first), the fifth-order solution and the error estimate
/// (the difference from the embedded fourth-order one).
#[derive(Debug, Clone, Copy)]
pub struct Stages<T, const N: usize> {
    /// The stage derivatives.
    pub k: [[T; N]; 7],
    /// The fifth-order solution at the try's end.
    pub x_new: [T; N],
    /// Its local error estimate.
    pub e: [T; N],
}

impl<T: Lanes, const N: usize> Stages<T, N> {
    /// Lane `i`'s stages.
    pub fn lane(&self, i: usize) -> Stages<f64, N> {
        let a = |v: &[T; N]| core::array::from_fn(|c| v[c].lane(i));
        Stages {
            k: core::array::from_fn(|j| a(&self.k[j])),
            x_new: a(&self.x_new),
            e: a(&self.e),
        }
    }
}

#[inline(always)]
fn comb<T: Lanes, const N: usize, const M: usize>(
    x: &[T; N],
    k: [&[T; N]; M],
    a: [f64; M],
    h: T,
) -> [T; N] {
    core::array::from_fn(|i| {
        let mut s = k[0][i] * T::splat(a[0]);
        for m in 1..M {
            s = s + k[m][i] * T::splat(a[m]);
        }
        x[i] + s * h
    })
}

/// The six new stages of a try from `(t, x)` with `k1 = f(t, x)` by `h` to `t_new`, in any
/// number of [`Lanes`] (each lane its own `t`, `x` and `h`): the one implementation of the
/// method's arithmetic, used by [`Dopri5::step`] on one sample and by a sweep on several.
#[inline(always)]
pub fn stages<T: Lanes, const N: usize>(
    rhs: &mut impl FnMut(T, &[T; N]) -> [T; N],
    t: T,
    x: &[T; N],
    k1: &[T; N],
    h: T,
    t_new: T,
) -> Stages<T, N> {
    let s = T::splat;
    // Stage 2, written as `x + k1 (a21 h)`, as before the split.
    let x2: [T; N] = core::array::from_fn(|i| x[i] + k1[i] * (s(A21) * h));
    let k2 = rhs(t + s(C2) * h, &x2);
    let k3 = rhs(t + s(C3) * h, &comb(x, [k1, &k2], [A31, A32], h));
    let k4 = rhs(t + s(C4) * h, &comb(x, [k1, &k2, &k3], [A41, A42, A43], h));
    let k5 = rhs(
        t + s(C5) * h,
        &comb(x, [k1, &k2, &k3, &k4], [A51, A52, A53, A54], h),
    );
    let k6 = rhs(
        t_new,
        &comb(x, [k1, &k2, &k3, &k4, &k5], [A61, A62, A63, A64, A65], h),
    );
    let x_new = comb(x, [k1, &k3, &k4, &k5, &k6], [A71, A73, A74, A75, A76], h);
    let k7 = rhs(t_new, &x_new);
    let zero = [s(0.0); N];
    let e = comb(
        &zero,
        [k1, &k3, &k4, &k5, &k6, &k7],
        [E1, E3, E4, E5, E6, E7],
        h,
    );
    // `0 + v` is `v` for every v but −0, which the error norm squares away.
    Stages {
        k: [*k1, k2, k3, k4, k5, k6, k7],
        x_new,
        e,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(tol: f64) -> Dopri5Settings {
        Dopri5Settings {
            rtol: tol,
            atol: tol,
            max_step: 1.0,
            min_step: 1e-12,
            max_rejections: 50,
        }
    }

    /// The harmonic oscillator: error falls with the tolerance, dense output is accurate
    /// between the steps.
    #[test]
    fn oscillator_meets_its_tolerance_with_dense_output() {
        let sys = |_t: f64, x: &SVector<f64, 2>, dx: &mut SVector<f64, 2>| {
            *dx = SVector::<f64, 2>::new(x[1], -x[0]);
        };
        let mut last = f64::INFINITY;
        for tol in [1e-6, 1e-8, 1e-10] {
            let mut s = Dopri5::new(
                settings(tol),
                &sys,
                0.0,
                SVector::<f64, 2>::new(1.0, 0.0),
                10.0,
            );
            let mut worst: f64 = 0.0;
            let mut grid = 0.0;
            while s.t() < 10.0 {
                s.step(&sys, 10.0).unwrap();
                while grid <= s.t() {
                    let x = s.dense(grid);
                    worst = worst.max((x[0] - grid.cos()).abs());
                    grid += 0.01;
                }
            }
            assert_eq!(s.t(), 10.0);
            assert!(worst < 200.0 * tol, "tol {tol}: error {worst}");
            assert!(worst < last);
            last = worst;
            let c = s.counts();
            assert_eq!(c.rhs_evaluations, 2 + 6 * (c.accepted + c.rejected));
        }
    }

    /// A right-hand side that is NaN past a time makes the integration give up with a
    /// reason, never loop.
    #[test]
    fn a_non_finite_rhs_is_a_failure() {
        let sys = |t: f64, x: &SVector<f64, 1>, dx: &mut SVector<f64, 1>| {
            dx[0] = if t > 0.5 { f64::NAN } else { -x[0] };
        };
        let mut s = Dopri5::new(settings(1e-8), &sys, 0.0, SVector::<f64, 1>::new(1.0), 1.0);
        let mut r = Ok(());
        while r.is_ok() && s.t() < 1.0 {
            r = s.step(&sys, 1.0);
        }
        let e = r.unwrap_err();
        assert!(e.t <= 0.5 && e.error.is_infinite(), "{e:?}");
    }
}
