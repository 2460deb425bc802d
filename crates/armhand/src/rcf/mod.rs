//! Right factorizations `P = N D⁻¹`, the controllers `A, B, C` and the Bezout operators
//! `T = A N + B D` of both loops (paper section 2.2 and section 3).
//!
//! * [`arm`]: the inner loop, `N1, D1, A1, B1, T1, C1` (reconstructed, scenario.md).
//! * [`hand`]: the outer loop per finger, `N2, D2, A2, B2, T2, C2` (paper eqs. 6-13, 20).
//! * [`observer`]: the observers `S`, `R` of the outer loop (eqs. 16, 18, 19; Fig. 4(b)).

pub mod arm;
pub mod hand;
pub mod observer;
