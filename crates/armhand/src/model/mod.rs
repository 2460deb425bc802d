//! The plant: what the controllers act on, with the paper's numbers.
//!
//! * [`arm`]: the two-link arm's dynamics (eqs. 1-2) and its structural parameters.
//! * [`kinematics`]: forward and inverse kinematics of the two links.
//! * [`finger`]: a soft finger's force model with its sign-dependent gain (eq. 5).
//! * [`hysteresis`]: the actuator's rate-independent hysteresis (the paper's future work).

pub mod arm;
pub mod finger;
pub mod hysteresis;
pub mod kinematics;
