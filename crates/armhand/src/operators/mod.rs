//! The operator framework of the paper (section 2.2).
//!
//! A plant or controller is an operator `Q: X → Y` between signal spaces. Everything in
//! this crate is built from causal operators that can be evaluated one sample at a time:
//! the simulation's hot loop steps them sample by sample, and the whole-signal checks
//! (Bezout residuals, tracking residuals) apply the *same* objects to every sample of a
//! test signal, so there is one copy of each control law.
//!
//! * [`Operator`] is a memoryless (static) causal operator, `y(t) = Q(x(t))`. It takes
//!   `&self`. For the arm, a sample is a [`Jet`](crate::operators::signal::Jet): the value of a
//!   signal together with its derivatives and running integral, which is what a
//!   differential operator such as `D1(w) = M(w) ẅ + H(ẇ, w)` needs at one instant.
//! * [`CausalOperator`] has memory (delays, observers, a finger's closed loop): it takes
//!   `&mut self`, is stepped one sample at a time, exposes its state and can be reset. It is
//!   the one trait for stateful laws: the observer ([`crate::rcf::observer`]) and every finger
//!   law ([`crate::control::FingerLaw`]) implement it.
//! * [`Compose`], [`Sum`] and [`Identity`] build new operators from old ones, as the paper
//!   writes `A N + B D` ([`crate::rcf::arm::T1`], [`crate::rcf::hand::T2`]).
//! * [`Invertible`] is an operator with a (left and right) inverse `Q⁻¹`, evaluated
//!   exactly where it exists ([`crate::rcf::hand::T2OnBranch`]).
//!
//! ```
//! use armhand::operators::{Identity, Operator, OperatorExt};
//! // (I + I ∘ I)(x) = 2 x
//! let id = Identity::<f64>::new();
//! let q = id.plus(id.after(id));
//! assert_eq!(q.apply(&1.5), 3.0);
//! ```

pub mod signal;

use core::marker::PhantomData;
use core::ops::Add;

/// A memoryless causal operator `Q: X → Y`, evaluated at one instant: `y(t) = Q(x)(t)`.
///
/// "Memoryless" means that the output at `t` depends on the input sample at `t` only; a
/// sample may carry derivatives and the running integral of the signal (see
/// [`Jet`](crate::operators::signal::Jet)), so differential and integral operators of finite order
/// are memoryless in this sense.
pub trait Operator {
    /// The input sample type (an element of the input space at one instant).
    type Input;
    /// The output sample type.
    type Output;
    /// `Q(x)(t)` for the sample `x = x(t)`.
    fn apply(&self, x: &Self::Input) -> Self::Output;
}

/// A causal operator with memory, stepped one sample at a time.
pub trait CausalOperator {
    /// The input sample type.
    type Input;
    /// The output sample type.
    type Output;
    /// The internal state of the operator (what it remembers of the past).
    type State: Clone;
    /// Feeds the sample `x_k` and returns the output `y_k`.
    fn step(&mut self, x: &Self::Input) -> Self::Output;
    /// The current state.
    fn state(&self) -> Self::State;
    /// Returns the operator to its initial state (the paper's `ω0 = 0` at `t0 = 0`).
    fn reset(&mut self);
}

/// An operator with an inverse, evaluated exactly.
pub trait Invertible: Operator {
    /// Why an inverse could not be evaluated.
    type Error;
    /// `Q⁻¹(y)`: the unique `x` with `Q(x) = y`, or an error if there is none or several.
    fn apply_inverse(&self, y: &Self::Output) -> Result<Self::Input, Self::Error>;
}

/// Combinators available on every [`Operator`].
pub trait OperatorExt: Operator + Sized {
    /// `self ∘ inner`: first `inner`, then `self`.
    fn after<G>(self, inner: G) -> Compose<Self, G>
    where
        G: Operator<Output = Self::Input>,
    {
        Compose::new(self, inner)
    }
    /// `self + other`, sample by sample.
    fn plus<G>(self, other: G) -> Sum<Self, G>
    where
        G: Operator<Input = Self::Input>,
    {
        Sum::new(self, other)
    }
}
impl<Q: Operator> OperatorExt for Q {}

/// The identity operator `I` on samples of type `X`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Identity<X>(PhantomData<fn(X) -> X>);

impl<X> Identity<X> {
    /// The identity operator.
    pub fn new() -> Self {
        Identity(PhantomData)
    }
}

impl<X: Clone> Operator for Identity<X> {
    type Input = X;
    type Output = X;
    fn apply(&self, x: &X) -> X {
        x.clone()
    }
}

impl<X: Clone> Invertible for Identity<X> {
    type Error = core::convert::Infallible;
    fn apply_inverse(&self, y: &X) -> Result<X, Self::Error> {
        Ok(y.clone())
    }
}

/// Composition `F ∘ G`: `x ↦ F(G(x))`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compose<F, G> {
    /// The outer operator, applied second.
    pub outer: F,
    /// The inner operator, applied first.
    pub inner: G,
}

impl<F, G> Compose<F, G> {
    /// `outer ∘ inner`.
    pub fn new(outer: F, inner: G) -> Self {
        Compose { outer, inner }
    }
}

impl<F, G> Operator for Compose<F, G>
where
    G: Operator,
    F: Operator<Input = G::Output>,
{
    type Input = G::Input;
    type Output = F::Output;
    fn apply(&self, x: &G::Input) -> F::Output {
        self.outer.apply(&self.inner.apply(x))
    }
}

/// Sum `F + G`: `x ↦ F(x) + G(x)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sum<F, G> {
    /// The first term.
    pub left: F,
    /// The second term.
    pub right: G,
}

impl<F, G> Sum<F, G> {
    /// `left + right`.
    pub fn new(left: F, right: G) -> Self {
        Sum { left, right }
    }
}

impl<F, G> Operator for Sum<F, G>
where
    F: Operator,
    G: Operator<Input = F::Input>,
    F::Output: Add<G::Output>,
{
    type Input = F::Input;
    type Output = <F::Output as Add<G::Output>>::Output;
    fn apply(&self, x: &F::Input) -> Self::Output {
        self.left.apply(x) + self.right.apply(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Square;
    impl Operator for Square {
        type Input = f64;
        type Output = f64;
        fn apply(&self, x: &f64) -> f64 {
            x * x
        }
    }

    #[test]
    fn combinators_follow_their_definitions() {
        let id = Identity::<f64>::new();
        assert_eq!(Square.after(Square.plus(id)).apply(&2.0), 36.0);
        assert_eq!(Square.plus(id).apply(&2.0), 6.0);
        assert_eq!(id.after(Square).apply(&3.0), 9.0);
        assert_eq!(id.apply_inverse(&4.0), Ok(4.0));
    }
}
