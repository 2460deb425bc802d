//! What is computed from many runs or from the operators themselves, above the simulation.
//!
//! * [`check`]: the paper's conditions (Bezout identities, robust stability (4), (15), the
//!   tracking condition), proved or estimated.
//! * [`sweep`]: the closed loop across the declared uncertainty set, with its statistics.
//! * [`tune`]: robust design over that set, under the paper's conditions.
//! * [`compare`] and [`baseline`]: the RRCF design against classical laws on the same task.
//! * [`identify`]: the finger gains (and hysteresis) from force-pressure sweeps.

pub mod baseline;
pub mod check;
pub mod compare;
pub mod identify;
pub mod sweep;
pub mod tune;
