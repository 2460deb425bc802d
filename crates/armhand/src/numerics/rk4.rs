//! Fixed-step classic fourth-order Runge-Kutta.
//!
//! For `ẋ = f(t, x)`: `k1 = f(t, x)`, `k2 = f(t + h/2, x + h/2 k1)`,
//! `k3 = f(t + h/2, x + h/2 k2)`, `k4 = f(t + h, x + h k3)`,
//! `x⁺ = x + h/6 (k1 + 2 k2 + 2 k3 + k4)`. The state is a fixed-size vector on the stack;
//! a step allocates nothing.

use nalgebra::SVector;

/// A system of ordinary differential equations `ẋ = f(t, x)` of dimension `N`.
pub trait OdeSystem<const N: usize> {
    /// Writes `f(t, x)` into `dx`.
    fn rhs(&self, t: f64, x: &SVector<f64, N>, dx: &mut SVector<f64, N>);
}

impl<const N: usize, F> OdeSystem<N> for F
where
    F: Fn(f64, &SVector<f64, N>, &mut SVector<f64, N>),
{
    fn rhs(&self, t: f64, x: &SVector<f64, N>, dx: &mut SVector<f64, N>) {
        self(t, x, dx)
    }
}

/// The classic RK4 method.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rk4;

impl Rk4 {
    /// Advances `x` from `t` to `t + h` in place.
    #[inline]
    pub fn step<const N: usize, S: OdeSystem<N> + ?Sized>(
        &self,
        sys: &S,
        t: f64,
        h: f64,
        x: &mut SVector<f64, N>,
    ) {
        let half = 0.5 * h;
        let mut k1 = SVector::<f64, N>::zeros();
        let mut k2 = SVector::<f64, N>::zeros();
        let mut k3 = SVector::<f64, N>::zeros();
        let mut k4 = SVector::<f64, N>::zeros();
        sys.rhs(t, x, &mut k1);
        sys.rhs(t + half, &(*x + k1 * half), &mut k2);
        sys.rhs(t + half, &(*x + k2 * half), &mut k3);
        sys.rhs(t + h, &(*x + k3 * h), &mut k4);
        *x += (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
    }

    /// Integrates `n` steps of size `h` from `(t0, x0)` and returns the final state.
    pub fn integrate<const N: usize, S: OdeSystem<N> + ?Sized>(
        &self,
        sys: &S,
        t0: f64,
        h: f64,
        n: usize,
        mut x: SVector<f64, N>,
    ) -> SVector<f64, N> {
        for k in 0..n {
            self.step(sys, t0 + k as f64 * h, h, &mut x);
        }
        x
    }
}
