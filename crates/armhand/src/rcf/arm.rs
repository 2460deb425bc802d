//! The inner loop's operators (reconstruction; the paper defers them to its ref. \[3\]).
//!
//! Right factorization of the arm, quasi-state `w` in joint space:
//!
//! * `N1(w) = w`, the output is the quasi-state;
//! * `D1(w) = M(w) ẅ + H(ẇ, w)`, the inverse dynamics on the *model* parameters;
//! * `A1(y) = Kp y + Kd ẏ + Ki ∫₀ᵗ y`, `B1 = I`;
//! * `T1 = A1 N1 + B1 D1`: `T1(w) = M(w) ẅ + H(ẇ, w) + Kd ẇ + Kp w + Ki ∫w`, the
//!   PD+I-controlled model arm, invertible with a stable inverse;
//! * `C1 = T1` on the reference, so that `N1 T1⁻¹ C1 = I` on the model.
//!
//! The control law is `τ = C1(r1) − A1(y1)`. Since `A1` is linear and `C1 = A1 + D1`,
//! `τ = D1(r1) + A1(r1 − y1)`: the simulation integrates the tracking error
//! `∫(θd − θ)` as a state and applies `A1` to the error jet.

use crate::model::arm::ArmParams;
use crate::numerics::stepper::{Rk4Stepper, Stepper};
use crate::operators::signal::{Jet, Vec2};
use crate::operators::{Compose, Identity, Operator, OperatorExt, Sum};
use nalgebra::SVector;

/// `N1(w) = w`: the arm's output is its quasi-state (joint angles).
pub type N1 = Identity<Jet>;

/// `B1 = I` on torques.
pub type B1 = Identity<Vec2>;

/// `D1(w) = M(w) ẅ + H(ẇ, w)` on the model parameters (N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct D1 {
    /// The model parameters `Z`.
    pub model: ArmParams,
}

impl Operator for D1 {
    type Input = Jet;
    type Output = Vec2;
    #[inline]
    fn apply(&self, w: &Jet) -> Vec2 {
        self.model.inverse_dynamics(&w.w, &w.dw, &w.ddw)
    }
}

/// `A1(y) = Kp y + Kd ẏ + Ki ∫₀ᵗ y` (N·m), gains per joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct A1 {
    /// Proportional gain `Kp`, N·m/rad.
    pub kp: Vec2,
    /// Derivative gain `Kd`, N·m·s/rad.
    pub kd: Vec2,
    /// Integral gain `Ki`, N·m/(rad·s).
    pub ki: Vec2,
}

impl Operator for A1 {
    type Input = Jet;
    type Output = Vec2;
    #[inline]
    fn apply(&self, y: &Jet) -> Vec2 {
        self.kp.component_mul(&y.w) + self.kd.component_mul(&y.dw) + self.ki.component_mul(&y.iw)
    }
}

/// The Bezout operator `T1 = A1 N1 + B1 D1`.
pub type T1 = Sum<Compose<A1, N1>, Compose<B1, D1>>;

/// The inner loop's factorization and controllers together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmRcf {
    /// `A1`.
    pub a1: A1,
    /// `D1` (on the model parameters).
    pub d1: D1,
}

impl ArmRcf {
    /// `N1`.
    pub fn n1(&self) -> N1 {
        Identity::new()
    }
    /// `B1`.
    pub fn b1(&self) -> B1 {
        Identity::new()
    }
    /// `T1 = A1 N1 + B1 D1`, built from the operators.
    pub fn t1(&self) -> T1 {
        self.a1.after(self.n1()).plus(self.b1().after(self.d1))
    }
    /// `C1 = T1`, the tracking controller applied to the reference.
    pub fn c1(&self) -> T1 {
        self.t1()
    }

    /// `T1⁻¹(v)` as a whole-signal operator: the solution `w` of
    /// `M(w) ẅ + H(ẇ, w) + Kd ẇ + Kp w + Ki ∫w = v(t)` from `w(0) = w0`, `ẇ(0) = dw0`,
    /// `∫w(0) = 0`, by RK4 with step `h`, at the `n + 1` instants `k h`.
    ///
    /// `v` is evaluated at the RK4 stage times; it receives the current solution state so
    /// that `v = C1(r)` may carry `∫r` as part of its own state (see [`T1InverseInput`]).
    pub fn t1_inverse<V: T1InverseInput>(
        &self,
        v: &V,
        w0: Vec2,
        dw0: Vec2,
        h: f64,
        n: usize,
    ) -> Vec<Vec2> {
        let a = self.a1;
        let m = self.d1.model;
        // State: (w, ẇ, ∫w, aux₁, aux₂); aux is the input's own integral state.
        let sys = |t: f64, x: &SVector<f64, 8>, dx: &mut SVector<f64, 8>| {
            let w = Vec2::new(x[0], x[1]);
            let dw = Vec2::new(x[2], x[3]);
            let iw = Vec2::new(x[4], x[5]);
            let aux = Vec2::new(x[6], x[7]);
            let (vt, daux) = v.eval(t, aux);
            let rest =
                vt - a.kp.component_mul(&w) - a.kd.component_mul(&dw) - a.ki.component_mul(&iw);
            let ddw = m.forward_dynamics(&w, &dw, &rest);
            dx.copy_from_slice(&[dw[0], dw[1], ddw[0], ddw[1], w[0], w[1], daux[0], daux[1]]);
        };
        let mut x = SVector::<f64, 8>::zeros();
        x[0] = w0[0];
        x[1] = w0[1];
        x[2] = dw0[0];
        x[3] = dw0[1];
        let mut out = Vec::with_capacity(n + 1);
        out.push(w0);
        let mut stepper = Rk4Stepper::new(h, 0.0, x);
        for k in 0..n {
            let t1 = (k + 1) as f64 * h;
            let Ok(x1) = stepper.advance_to(&sys, t1, |_| t1);
            x = x1;
            out.push(Vec2::new(x[0], x[1]));
        }
        out
    }
}

/// An input signal `v(t)` to [`ArmRcf::t1_inverse`] that may carry an integral state:
/// `eval(t, aux)` returns `v(t)` and `d(aux)/dt`.
pub trait T1InverseInput {
    /// `(v(t), d aux / dt)` given the integral state `aux(t)`.
    fn eval(&self, t: f64, aux: Vec2) -> (Vec2, Vec2);
}

/// `C1(r)(t)` for a reference `r` given as a jet-valued function of time: the reference's
/// integral `∫r`, which `C1 = T1` needs, is integrated alongside as the auxiliary state.
pub struct TrackingInput<'a, F: Fn(f64) -> Jet> {
    /// The inner loop.
    pub rcf: &'a ArmRcf,
    /// The reference `r(t)`; its `iw` is ignored and replaced by the integrated `∫r`.
    pub reference: F,
}

impl<F: Fn(f64) -> Jet> T1InverseInput for TrackingInput<'_, F> {
    fn eval(&self, t: f64, aux: Vec2) -> (Vec2, Vec2) {
        let mut r = (self.reference)(t);
        r.iw = aux;
        (self.rcf.c1().apply(&r), r.w)
    }
}

/// `D′ = B1 D1 + A_in N1`: the inverse dynamics of the arm under the inner law `A_in`.
pub type DPrime = Sum<Compose<B1, D1>, Compose<A1, N1>>;

/// `T′ = A′ N′ + B′ D′` with `N′ = N1`, `B′ = B1`.
pub type TPrime = Sum<Compose<A1, N1>, Compose<B1, DPrime>>;

/// Another factorization of the same controller: the part `A_in` of `A1` is moved inside
/// the plant.
///
/// The plant is the arm under `τ = u − A_in(θ)`, `P′: u ↦ θ`; its factorization is
/// `N′ = N1`, `D′ = D1 + A_in` (so `P′ = N′ D′⁻¹`), with controllers `A′ = A1 − A_in` and
/// `B′ = I`. Then `T′ = A′ N′ + B′ D′ = A1 N1 + B1 D1 = T1` and `C′ = T′ = C1`: the law
/// `τ = C′(r1) − A′(θ) − A_in(θ) = C1(r1) − A1(θ)` is the same controller, and the closed loop
/// is the same. Only what condition (4) is asked of changes: `ΔN′ = P̃′ D′ − N′` is the true
/// arm *under its inner loop* driven by the model's feedforward, and
/// `Q = A′ ΔN′ T′⁻¹`. `A_in = 0` is the paper's factorization; `A_in = A1` gives `A′ = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmFactorization {
    /// The controller (`A1`, `D1`).
    pub rcf: ArmRcf,
    /// `A_in`, the part of `A1` inside the plant.
    pub inner: A1,
}

impl ArmFactorization {
    /// `A′ = A1 − A_in`.
    pub fn a_outer(&self) -> A1 {
        let (a, i) = (self.rcf.a1, self.inner);
        A1 {
            kp: a.kp - i.kp,
            kd: a.kd - i.kd,
            ki: a.ki - i.ki,
        }
    }
    /// `D′ = D1 + A_in`.
    pub fn d_prime(&self) -> DPrime {
        self.rcf
            .b1()
            .after(self.rcf.d1)
            .plus(self.inner.after(self.rcf.n1()))
    }
    /// `T′ = A′ N′ + B′ D′`, built from the operators.
    pub fn t_prime(&self) -> TPrime {
        self.a_outer()
            .after(self.rcf.n1())
            .plus(self.rcf.b1().after(self.d_prime()))
    }
    /// Whether `A′ = 0` exactly (all of `A1` inside: `Q ≡ 0`).
    pub fn all_inner(&self) -> bool {
        let o = self.a_outer();
        o.kp == Vec2::zeros() && o.kd == Vec2::zeros() && o.ki == Vec2::zeros()
    }
    /// Whether `A_in = 0` (the paper's factorization).
    pub fn is_paper(&self) -> bool {
        let i = self.inner;
        i.kp == Vec2::zeros() && i.kd == Vec2::zeros() && i.ki == Vec2::zeros()
    }
}
