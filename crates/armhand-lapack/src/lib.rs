//! # armhand-lapack
//!
//! The BLAS and LAPACK routines that Clarabel's semidefinite (PSD) cone calls, in pure Rust,
//! exported with the Fortran ABI under the names the reference libraries use: `?syevr_`,
//! `?potrf_`, `?potrs_`, `?gesdd_`, `?gesvd_`, `?gesv_` (on faer) and `?gemm_`, `?gemv_`,
//! `?symv_`, `?syrk_`, `?syr2k_` (plain loops), each for `f64` (`d`) and `f32` (`s`).
//!
//! ## Why it is hand-written
//!
//! Clarabel reaches BLAS/LAPACK through `blas-sys 0.7` / `lapack-sys 0.14`, which only declare
//! the Fortran symbols; something must define them. No maintained pure-Rust LAPACK exports
//! these symbols with this ABI, and the system libraries (OpenBLAS, which also needs
//! libgfortran) make a fresh machine fail to link `cargo run` and `cargo test`. These eleven
//! routines, written on faer (which Clarabel's `faer-sparse` KKT solver already compiles), keep
//! armhand's default build free of system libraries. The crate exists **only for Clarabel's SDP
//! cone**: it is not a general BLAS/LAPACK, nothing else calls it, and it covers what Clarabel
//! uses (each routine's doc says what it covers and what it refuses). armhand's opt-in feature
//! `openblas` links the system OpenBLAS instead, and then this crate is not linked at all
//! (duplicate symbols).
//!
//! ## Common rules
//!
//! * The ABI is `lapack-sys 0.14`'s and `blas-sys 0.7`'s: every argument is a pointer, integers
//!   are `c_int`, there are no hidden string-length arguments. Character arguments are read
//!   case-insensitively, like LAPACK's `lsame`.
//! * Invalid arguments: a LAPACK routine sets `info = -i` for the first invalid argument `i`
//!   (LAPACK's order) and touches nothing else; a BLAS routine returns without touching its
//!   output (reference BLAS would call `xerbla`). A null or misaligned pointer where an array
//!   with elements is needed counts as an invalid argument.
//! * No panic crosses the boundary (a panic in `extern "C"` aborts): arguments are checked
//!   before any slice is made, every slice has exactly the length the dimensions and leading
//!   dimension imply, and a panic that would still happen inside (none is known) is caught; a
//!   LAPACK routine then returns [`INTERNAL_ERROR`] in `info`, a BLAS routine leaves its output
//!   unspecified. The same `info` reports a failed allocation of faer's workspace.
//! * Workspace queries (`lwork = -1`, `liwork = -1`) return LAPACK's documented minimum in
//!   `work[0]` (`iwork[0]`); a call with less than that minimum is refused like LAPACK. The
//!   routines never use the caller's workspace beyond its first element: faer's scratch memory
//!   is a per-thread buffer that grows to the largest request seen.
//! * Computation is serial (faer's `Par::Seq`), so results do not depend on a thread count.
//! * Non-finite input: `?potrf` reports the pivot as not positive (as LAPACK does for a NaN
//!   pivot); `?syevr`, `?gesdd` and `?gesvd` return NaN eigen/singular values and vectors
//!   with `info = 0` rather than a failure, because Clarabel `expect`s these two to succeed
//!   and would panic, while NaN reaches its own checks and ends the solve with a status.
//!
//! ## Safety
//!
//! `unsafe` is confined to the FFI boundary ([`ffi`] turns pointers into slices once, with the
//! lengths the arguments imply); the routines themselves ([`blas`], [`lapack`]) are safe Rust.

#![deny(unsafe_op_in_unsafe_fn)]

pub mod blas;
mod exports;
pub mod ffi;
pub mod lapack;

pub use exports::*;

/// `info` returned by a LAPACK routine when faer's workspace could not be allocated or a panic
/// was caught (neither is known to happen). Distinct from every LAPACK `info`.
pub const INTERNAL_ERROR: i32 = i32::MAX;

/// The two real types the routines are generic over (`f64` for the `d` routines, `f32` for the
/// `s` ones).
pub trait Real:
    faer_traits::RealField
    + Copy
    + core::ops::AddAssign
    + core::ops::MulAssign
    + core::fmt::Debug
    + Default
    + 'static
{
    /// `0`.
    const ZERO: Self;
    /// `1`.
    const ONE: Self;
    /// Not a number.
    const NAN: Self;
    /// A workspace size as LAPACK writes it into `work[0]`.
    fn from_i32(v: i32) -> Self;
    /// Neither infinite nor NaN.
    fn finite(self) -> bool;
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAN: Self = f64::NAN;
    fn from_i32(v: i32) -> Self {
        f64::from(v)
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAN: Self = f32::NAN;
    fn from_i32(v: i32) -> Self {
        v as f32
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
}
