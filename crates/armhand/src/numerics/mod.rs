//! Numerics the models and the loop are integrated with, independent of the paper.
//!
//! * [`lanes`]: numbers in SIMD lanes, one sample of a sweep per lane.
//! * [`rk4`]: the fixed-step classical Runge–Kutta method, and the ODE interface.
//! * [`dopri5`]: the Dormand–Prince 5(4) pair with error control (the default integrator).
//! * [`stepper`]: one interface over both, as the simulation loop steps them.

pub mod dopri5;
pub mod lanes;
pub mod rk4;
pub mod stepper;
