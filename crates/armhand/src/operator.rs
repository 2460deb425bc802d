//! The operator framework of the paper (section 2.2).
//!
//! A plant or controller is an operator `Q: X → Y` between signal spaces. Everything in
//! this crate is built from causal operators that can be evaluated one sample at a time:
//! the simulation's hot loop steps them sample by sample, and the whole-signal checks
//! (Bezout residuals, tracking residuals) apply the *same* objects to every sample of a
//! test signal, so there is one copy of each control law.
//!
//! * [`Operator`] is a memoryless (static) causal operator, `y(t) = Q(x(t))`. It takes
//!   `&self`. For the arm, a sample is a [`Jet`](crate::signal::Jet): the value of a
//!   signal together with its derivatives and running integral, which is what a
//!   differential operator such as `D1(w) = M(w) ẅ + H(ẇ, w)` needs at one instant.
//! * [`CausalOperator`] has memory (delays, observers): it takes `&mut self`, exposes its
//!   state and can be reset.
//! * [`Compose`], [`Sum`], [`Difference`], [`Scaled`] and [`Identity`] build new operators
//!   from old ones, as the paper writes `A N + B D`.
//! * [`Invertible`] is an operator with a (left and right) inverse `Q⁻¹`, evaluated
//!   exactly where it exists; [`Inverse`] wraps it so that the inverse is an operator too.
//!
//! ```
//! use armhand::operator::{Operator, OperatorExt, Identity, Scaled};
//! // (2 I + 3 I)(x) = 5 x
//! let q = Scaled::new(2.0, Identity::<f64>::new()).plus(Scaled::new(3.0, Identity::new()));
//! assert_eq!(q.apply(&1.5), 7.5);
//! ```

use core::marker::PhantomData;
use core::ops::{Add, Mul, Sub};

/// A memoryless causal operator `Q: X → Y`, evaluated at one instant: `y(t) = Q(x)(t)`.
///
/// "Memoryless" means that the output at `t` depends on the input sample at `t` only; a
/// sample may carry derivatives and the running integral of the signal (see
/// [`Jet`](crate::signal::Jet)), so differential and integral operators of finite order
/// are memoryless in this sense.
pub trait Operator {
    /// The input sample type (an element of the input space at one instant).
    type Input;
    /// The output sample type.
    type Output;
    /// `Q(x)(t)` for the sample `x = x(t)`.
    fn apply(&self, x: &Self::Input) -> Self::Output;

    /// Applies the operator to every sample of a signal, writing into `out`.
    ///
    /// `out` is cleared first; its capacity is reused.
    fn apply_signal(&self, x: &[Self::Input], out: &mut Vec<Self::Output>) {
        out.clear();
        out.extend(x.iter().map(|s| self.apply(s)));
    }
}

/// A causal operator with memory, stepped one sample at a time.
pub trait CausalOperator {
    /// The input sample type.
    type Input;
    /// The output sample type.
    type Output;
    /// The internal state of the operator (what it remembers of the past).
    type State: Copy;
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
    /// `self − other`, sample by sample.
    fn minus<G>(self, other: G) -> Difference<Self, G>
    where
        G: Operator<Input = Self::Input>,
    {
        Difference::new(self, other)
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

/// Difference `F − G`: `x ↦ F(x) − G(x)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Difference<F, G> {
    /// The minuend.
    pub left: F,
    /// The subtrahend.
    pub right: G,
}

impl<F, G> Difference<F, G> {
    /// `left − right`.
    pub fn new(left: F, right: G) -> Self {
        Difference { left, right }
    }
}

impl<F, G> Operator for Difference<F, G>
where
    F: Operator,
    G: Operator<Input = F::Input>,
    F::Output: Sub<G::Output>,
{
    type Input = F::Input;
    type Output = <F::Output as Sub<G::Output>>::Output;
    fn apply(&self, x: &F::Input) -> Self::Output {
        self.left.apply(x) - self.right.apply(x)
    }
}

/// A scalar multiple `c Q`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scaled<Q> {
    /// The factor `c`.
    pub factor: f64,
    /// The operator `Q`.
    pub op: Q,
}

impl<Q> Scaled<Q> {
    /// `factor · op`.
    pub fn new(factor: f64, op: Q) -> Self {
        Scaled { factor, op }
    }
}

impl<Q> Operator for Scaled<Q>
where
    Q: Operator,
    f64: Mul<Q::Output>,
{
    type Input = Q::Input;
    type Output = <f64 as Mul<Q::Output>>::Output;
    fn apply(&self, x: &Q::Input) -> Self::Output {
        self.factor * self.op.apply(x)
    }
}

/// The inverse `Q⁻¹` of an [`Invertible`] operator, as an operator of its own.
///
/// Its output is a `Result`: an inverse that does not exist at a sample is reported, never
/// guessed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inverse<Q>(pub Q);

impl<Q: Invertible> Operator for Inverse<Q> {
    type Input = Q::Output;
    type Output = Result<Q::Input, Q::Error>;
    fn apply(&self, y: &Q::Output) -> Self::Output {
        self.0.apply_inverse(y)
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
        assert_eq!(Square.after(Scaled::new(3.0, id)).apply(&2.0), 36.0);
        assert_eq!(Square.plus(id).apply(&2.0), 6.0);
        assert_eq!(Square.minus(id).apply(&2.0), 2.0);
        let mut out = Vec::new();
        Square.apply_signal(&[1.0, 2.0, 3.0], &mut out);
        assert_eq!(out, vec![1.0, 4.0, 9.0]);
        assert_eq!(Inverse(id).apply(&4.0), Ok(4.0));
    }
}
