//! # armhand
//!
//! Design, simulation and analysis of **operator-based robust nonlinear control** by robust
//! right coprime factorization (RRCF) of a two-link robot arm that carries a soft pneumatic
//! micro-hand, after the paper *Robust control design of a robot arm-and-hand system using
//! robust right coprime factorization approach*. This crate computes and does no I/O; the
//! `armhand` binary (crate `armhand-cli`) owns files, figures and the terminal.
//!
//! ## A primer
//!
//! **Operators.** A plant or controller is an operator `Q: X → Y` between signal spaces.
//! Here every operator is causal and can be evaluated one sample at a time
//! ([`operators::Operator`], [`operators::CausalOperator`]); sums and compositions are
//! operators too ([`operators::Sum`], [`operators::Compose`]), and an invertible operator
//! evaluates its inverse exactly ([`operators::Invertible`]). The same objects run the
//! whole-signal identity checks, and the simulation's hot loop is proven equal to them
//! (tests/operators.rs).
//!
//! **Right factorization.** A plant `P: U → Y` has a right factorization `P = N D⁻¹` when
//! there is a *quasi-state* space `W` and stable operators `N: W → Y`, `D: W → U` with `D`
//! invertible. It is *coprime* when stable controllers `A: Y → U`, `B: U → U` satisfy the
//! **Bezout identity** `A N + B D = T` with `T` unimodular (invertible, stable, with a stable
//! inverse) — eq. (3). With the uncertain plant `(N + ΔN) D⁻¹`, the loop stays BIBO stable
//! if `‖(A(N + ΔN) − A N) M⁻¹‖ < 1` with `M = A N + B D` — eq. (4), *robust* RCF. A
//! tracking controller `C` with `N T⁻¹ C = I` makes the output follow the reference.
//!
//! **The two loops.** The inner loop ([`rcf::arm`]) makes the arm ([`model::arm`], eqs. 1-2) follow
//! the joint reference `r1` that inverse kinematics ([`model::kinematics`]) makes of the endpoint
//! path ([`scenario::path`]). The outer loop ([`rcf::hand`], [`control::finger_loop`]) makes each finger's force
//! ([`model::finger`], eq. 5) follow `r2` with the observers `S`, `R` ([`rcf::observer`], Fig. 4(b)).
//! [`simulation`] integrates the arm with [`numerics::dopri5`] (error-controlled, the default) or [`numerics::rk4`] and
//! solves each finger's algebraic loop exactly at every sample; a run ends with an
//! [`simulation::Outcome`], never a panic or a NaN. An embedder may give the arm its own joint
//! reference ([`scenario::path::JointReference`], [`scenario::Scenario::resolve_with_reference`]) and
//! start it from its own state ([`simulation::Simulator::starting_from`]).
//! [`scenario`] holds every number, with its default, unit and bound.
//!
//! ## Paper symbols and code names
//!
//! | paper | meaning | code |
//! |---|---|---|
//! | `θ`, `θ̇`, `θ̈` | joint angles and derivatives | [`operators::signal::Jet`] `w`, `dw`, `ddw`; [`simulation::ArmState`] |
//! | `M(θ)`, `H(θ̇, θ)` (eq. 2) | inertia matrix, Coriolis-centrifugal vector | [`model::arm::ArmParams::mass_matrix`], [`model::arm::ArmParams::coriolis`] |
//! | `Z1, Z2, Z3` | structural parameters | [`model::arm::ArmParams`] `z`; `arm.z` in a scenario |
//! | `Z̃ = Z ± ΔZ` | true arm | [`model::arm::ArmParams::perturbed`]; `arm.delta` |
//! | `τ`, `τ_d` | torque, disturbance torque | [`simulation::ClosedArm::torque`]; `arm.disturbance` |
//! | `r1 = (θ1d, θ2d)` | joint reference | [`scenario::path::joint_reference`] |
//! | `N1, D1, A1, B1, T1, C1` | inner loop factorization and controllers | [`rcf::arm`] |
//! | `y2 = P2(u2)` (eq. 5) | finger force model | [`model::finger::ForceModel`] |
//! | `α_{i1}, α_{i2}`, `Δ_{i1}, Δ_{i2}` | finger gains and their uncertainty | [`model::finger::FingerGains`]; `hand.fingers[i].gains`, `.delta` |
//! | `D2` (eq. 6), `N2` (eq. 7) | finger factorization | [`rcf::hand::D2`], [`rcf::hand::N2`] |
//! | `A2` (eq. 11), `B2⁻¹` (eq. 12), `β` | finger controllers | [`rcf::hand::A2`], [`rcf::hand::B2Inverse`]; `hand.beta` |
//! | `T = A2 N2 + B2 D2` (eq. 13) | Bezout operator of a finger | [`rcf::hand::T2`], [`rcf::hand::T2OnBranch`] |
//! | `C2 = I` (eq. 20) | tracking controller | [`rcf::hand::C2`] |
//! | `S`, `R` (eqs. 16, 18, 19) | observers | [`rcf::observer::S`], [`rcf::observer::R`], [`rcf::observer::DisturbanceObserver`] |
//! | `u_{2d}` | pressure disturbance | `hand.disturbance` |
//! | `r2 = (F1d, F2d, F3d)` | force reference | [`scenario::ForceReferenceSpec`] |
//! | `sgn(·)` branch choice | operating branch | [`model::finger::Branch`], [`rcf::hand::BranchRule`] |
//!
//! ## What is the paper's and what is reconstructed
//!
//! The arm and finger models, the hand's operators (eqs. 5-20) and the numbers are the
//! paper's. The arm's controllers `A1, B1, C1` (deferred by the paper to its ref. \[3\]), the
//! path's time law, the force reference, the step, the direction of each uncertainty, the
//! one-sample-delay realisation of Fig. 4(b)'s observers and the declared operating branch
//! are this project's reconstruction, fixed by the reference scenario. Where the printed
//! equations fail when taken literally (a non-injective `N2`, the sign-of-error branch
//! choice, condition (15) without the normalisation by `M⁻¹`, a partly non-physical
//! uncertainty box), the code follows the repaired form and keeps the printed one
//! available for analysis ([`rcf::hand::BranchRule::SignOfError`], [`control::finger_loop::FingerLoop::solve_full`]).
//!
//! ## Example
//!
//! What an embedder uses is re-exported at the crate root: build a scenario in code,
//! resolve it, run it.
//!
//! ```
//! use armhand::{simulate, Metrics, Scenario, ScenarioSpec};
//!
//! let sc = Scenario::paper();
//! let mut m = Metrics::for_scenario(&sc);
//! let outcome = simulate(&sc, &mut m);
//! assert!(outcome.is_completed());
//! assert!(m.endpoint_error_max < 1e-3); // metres
//!
//! // A two-fingered hand: without a declared uncertainty set, the scenario gets the
//! // paper's set for the fingers it has.
//! let mut spec = ScenarioSpec::default();
//! spec.hand.fingers.pop();
//! let sc = Scenario::resolve(spec).expect("a valid scenario");
//! let mut m = Metrics::for_scenario(&sc);
//! assert!(simulate(&sc, &mut m).is_completed());
//!
//! // A custom arm law in the same loop: any operator from `ArmSignals` to the torque.
//! use armhand::operators::signal::Vec2;
//! use armhand::{ArmSignals, Operator, Simulator};
//! /// Model feedforward `D1(r1)` plus a PD on the tracking error (N·m).
//! struct FeedforwardPd;
//! impl Operator for FeedforwardPd {
//!     type Input = ArmSignals;
//!     type Output = Vec2;
//!     fn apply(&self, s: &ArmSignals) -> Vec2 {
//!         s.d1_r + 400.0 * s.e.w + 40.0 * s.e.dw
//!     }
//! }
//! let mut m = Metrics::for_scenario(&sc);
//! let outcome = Simulator::with_laws(&sc, FeedforwardPd, sc.finger_channels()).run(&mut m);
//! assert!(outcome.is_completed(), "{outcome:?}");
//! ```
#![warn(missing_docs)]

// Clarabel's SDP cone (check::lmi) calls BLAS/LAPACK symbols that some crate must define. By
// default it is armhand-lapack (pure Rust on faer). Nothing here calls it by name, and Rust
// links no crate that is not used, so this `use` is what puts its symbols in the binary. With
// the `openblas` feature the system OpenBLAS defines them and the shim stays out (the same
// symbols twice would not link).
#[cfg(not(feature = "openblas"))]
use armhand_lapack as _;

// The modules stand in layers, each using only those above it in this list (the house drawn
// from the imports has no circle and no arrow back up):
pub mod analysis;
pub mod control;
pub mod error;
pub mod model;
pub mod numerics;
pub mod operators;
pub mod rcf;
pub mod scenario;
pub mod simulation;

pub use analysis::check::{check, CheckReport, CheckSettings};
pub use analysis::sweep::{
    Aggregate, SampleMetrics, SampleRow, Shard, Sweep, SweepError, SweepReport,
};
pub use control::finger_loop::FingerChannel;
pub use control::{ArmSignals, FingerLaw, RrcfArm};
pub use error::{FieldError, Inequality, PhysicalityError};
pub use operators::{CausalOperator, Invertible, Operator, OperatorExt};
pub use scenario::uncertainty::UncertaintySpec;
pub use scenario::{Scenario, ScenarioError, ScenarioSpec};
pub use simulation::controller::{
    Controller, ControllerError, DigitalRrcf, HandLaw, SampledArmLaw,
};
pub use simulation::outcome::OutcomeKind;
pub use simulation::summary::RunSummary;
pub use simulation::{simulate, Metrics, Outcome, Recorder, Simulator, Trajectory};
