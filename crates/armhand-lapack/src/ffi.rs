//! The FFI boundary: scalar arguments read from pointers, arrays turned into slices of the
//! lengths the dimensions imply, and the panic guard. Nothing else in the crate is `unsafe`.

use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Reads a scalar argument; `None` for a null or misaligned pointer.
///
/// # Safety
///
/// `p` is null or valid for one read of `T` (Fortran passes every scalar by reference).
pub unsafe fn arg<T: Copy>(p: *const T) -> Option<T> {
    if p.is_null() || !p.is_aligned() {
        return None;
    }
    // SAFETY: non-null and aligned here; valid for reads by the caller's contract.
    Some(unsafe { *p })
}

/// A character argument, upper-cased (LAPACK's `lsame` is case-insensitive).
///
/// # Safety
///
/// As [`arg`].
pub unsafe fn char_arg(p: *const c_char) -> Option<u8> {
    // SAFETY: forwarded contract.
    unsafe { arg(p) }.map(|c| (c as u8).to_ascii_uppercase())
}

/// An integer dimension argument that must be `≥ 0`, as `usize`.
///
/// # Safety
///
/// As [`arg`].
pub unsafe fn dim_arg(p: *const c_int) -> Option<usize> {
    // SAFETY: forwarded contract.
    unsafe { arg(p) }.and_then(|v| usize::try_from(v).ok())
}

/// The number of elements a column-major `rows × cols` array with leading dimension `ld`
/// spans: `ld·(cols − 1) + rows`, or 0 when it has no element. `None` on overflow.
pub fn mat_len(rows: usize, cols: usize, ld: usize) -> Option<usize> {
    if rows == 0 || cols == 0 {
        return Some(0);
    }
    ld.checked_mul(cols - 1)?.checked_add(rows)
}

/// The number of elements a vector of `len` entries with increment `inc` spans.
pub fn vec_len(len: usize, inc: isize) -> Option<usize> {
    if len == 0 {
        return Some(0);
    }
    inc.unsigned_abs().checked_mul(len - 1)?.checked_add(1)
}

fn fits<T>(p: *const T, len: usize) -> bool {
    !p.is_null()
        && p.is_aligned()
        && len
            .checked_mul(core::mem::size_of::<T>().max(1))
            .is_some_and(|b| b <= isize::MAX as usize)
}

/// A shared slice of `len` elements at `p`; the empty slice when `len = 0` (`p` is then not
/// read, and may be anything); `None` for a null or misaligned `p` with `len > 0`.
///
/// # Safety
///
/// When `len > 0`, `p` is valid for reads of `len` elements of `T` for `'a`, and nothing
/// writes them during `'a`. Fortran's argument rules forbid an output argument to alias any
/// other argument, so an input array the caller passes beside an output one is not written.
pub unsafe fn slice<'a, T>(p: *const T, len: usize) -> Option<&'a [T]> {
    if len == 0 {
        return Some(&[]);
    }
    if !fits(p, len) {
        return None;
    }
    // SAFETY: non-null, aligned, at most isize::MAX bytes; valid by the caller's contract.
    Some(unsafe { std::slice::from_raw_parts(p, len) })
}

/// A mutable slice of `len` elements at `p`, as [`slice()`].
///
/// # Safety
///
/// When `len > 0`, `p` is valid for reads and writes of `len` elements of `T` for `'a`, and
/// no other reference reaches them during `'a` (Fortran's rule: an output argument aliases no
/// other argument).
pub unsafe fn slice_mut<'a, T>(p: *mut T, len: usize) -> Option<&'a mut [T]> {
    if len == 0 {
        return Some(&mut []);
    }
    if !fits(p, len) {
        return None;
    }
    // SAFETY: non-null, aligned, at most isize::MAX bytes; exclusive by the caller's contract.
    Some(unsafe { std::slice::from_raw_parts_mut(p, len) })
}

/// Writes `info` if the pointer is usable (a LAPACK routine has no other way to report).
///
/// # Safety
///
/// `p` is null or valid for one write of `c_int`.
pub unsafe fn set_info(p: *mut c_int, value: i32) {
    if !p.is_null() && p.is_aligned() {
        // SAFETY: non-null, aligned, writable by the caller's contract.
        unsafe { *p = value };
    }
}

/// Runs a LAPACK routine's body, turning a panic into [`crate::INTERNAL_ERROR`]: a panic must
/// not unwind into the Fortran caller (it would abort).
pub fn guard_info(f: impl FnOnce() -> i32) -> i32 {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(crate::INTERNAL_ERROR)
}

/// Runs a BLAS routine's body; a panic is swallowed (the output is then unspecified).
pub fn guard(f: impl FnOnce()) {
    let _ = catch_unwind(AssertUnwindSafe(f));
}
