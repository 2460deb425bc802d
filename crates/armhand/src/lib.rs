//! # armhand
//!
//! Placeholder crate doc; replaced below.

pub mod arm;
pub mod finger;
pub mod hand;
pub mod kinematics;
pub mod known;
pub mod observer;
pub mod operator;
pub mod path;
pub mod rcf;
pub mod rk4;
pub mod scenario;
pub mod signal;
pub mod sim;
