//! The exported symbols: argument checks in LAPACK's order, pointers turned into slices once
//! (`ffi`), then the safe routines of `blas` and `lapack`. Each routine is written once,
//! generic over [`Real`], and exported twice (`d…_` for `f64`, `s…_` for `f32`).
//!
//! # Safety (all exported functions)
//!
//! The caller follows the Fortran interface of the routine (the reference BLAS/LAPACK
//! documentation): every pointer argument is valid for the reads (and, for outputs, writes)
//! that the routine's documented array dimensions imply, and no output argument aliases
//! another argument. Nothing beyond those dimensions is read or written; null or misaligned
//! pointers are refused like an invalid argument, never dereferenced.

use crate::blas::{self, trans_from_char, Uplo};
use crate::ffi::{arg, char_arg, dim_arg, guard, guard_info, mat_len, set_info, slice, slice_mut};
use crate::lapack;
use crate::Real;
use faer::{Mat, MatMut, MatRef};
use std::os::raw::{c_char, c_int};

/// A leading dimension, which must be `≥ max(1, rows)`.
///
/// # Safety
///
/// As [`arg`].
unsafe fn ld_arg(p: *const c_int, rows: usize) -> Option<usize> {
    // SAFETY: forwarded contract.
    let v = unsafe { dim_arg(p) }?;
    (v >= rows.max(1)).then_some(v)
}

/// A vector increment, which must not be 0.
///
/// # Safety
///
/// As [`arg`].
unsafe fn inc_arg(p: *const c_int) -> Option<isize> {
    // SAFETY: forwarded contract.
    let v = unsafe { arg(p) }?;
    (v != 0).then_some(v as isize)
}

/// Position of element `i` of a strided vector of `len` elements (BLAS: a negative increment
/// walks the array backwards from its end).
fn at(i: usize, len: usize, inc: isize) -> usize {
    if inc > 0 {
        i * inc as usize
    } else {
        (len - 1 - i) * inc.unsigned_abs()
    }
}

/// A strided vector, read into a contiguous one.
fn gather<T: Real>(v: &[T], len: usize, inc: isize) -> Vec<T> {
    (0..len).map(|i| v[at(i, len, inc)]).collect()
}

fn scatter<T: Real>(v: &mut [T], from: &[T], inc: isize) {
    for (i, &x) in from.iter().enumerate() {
        v[at(i, from.len(), inc)] = x;
    }
}

fn lapack_int(v: usize) -> i32 {
    i32::try_from(v).unwrap_or(i32::MAX)
}

// ---------------------------------------------------------------------------------------
// BLAS
// ---------------------------------------------------------------------------------------

/// `?gemm`. Covers everything: `transa`, `transb` ∈ {N, T, C}, any leading dimensions,
/// `beta = 0` (C not read) and `alpha = 0` (A, B not read).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn gemm<T: Real>(
    transa: *const c_char,
    transb: *const c_char,
    m: *const c_int,
    n: *const c_int,
    k: *const c_int,
    alpha: *const T,
    a: *const T,
    lda: *const c_int,
    b: *const T,
    ldb: *const c_int,
    beta: *const T,
    c: *mut T,
    ldc: *const c_int,
) {
    guard(|| {
        // SAFETY: scalar arguments, valid for reads by the module's contract.
        let scalars = unsafe {
            (|| {
                let ta = trans_from_char(char_arg(transa)?)?;
                let tb = trans_from_char(char_arg(transb)?)?;
                let (m, n, k) = (dim_arg(m)?, dim_arg(n)?, dim_arg(k)?);
                let (ra, ca) = if ta { (k, m) } else { (m, k) };
                let (rb, cb) = if tb { (n, k) } else { (k, n) };
                let (alpha, beta) = (arg(alpha)?, arg(beta)?);
                let (lda, ldb, ldc) = (ld_arg(lda, ra)?, ld_arg(ldb, rb)?, ld_arg(ldc, m)?);
                Some((ta, tb, m, n, k, ra, ca, rb, cb, alpha, beta, lda, ldb, ldc))
            })()
        };
        let Some((ta, tb, m, n, k, ra, ca, rb, cb, alpha, beta, lda, ldb, ldc)) = scalars else {
            return;
        };
        if m == 0 || n == 0 || ((alpha == T::ZERO || k == 0) && beta == T::ONE) {
            return;
        }
        let read = alpha != T::ZERO;
        // SAFETY: A is (lda, ca), B (ldb, cb), C (ldc, n) by the interface; A and B are only
        // made when read; C aliases neither.
        let arrays = unsafe {
            (|| {
                let a = slice(a, if read { mat_len(ra, ca, lda)? } else { 0 })?;
                let b = slice(b, if read { mat_len(rb, cb, ldb)? } else { 0 })?;
                let c = slice_mut(c, mat_len(m, n, ldc)?)?;
                Some((a, b, c))
            })()
        };
        if let Some((a, b, c)) = arrays {
            blas::gemm(ta, tb, (m, n, k), alpha, (a, lda), (b, ldb), beta, (c, ldc));
        }
    })
}

/// `?gemv`. Covers everything: `trans` ∈ {N, T, C}, any leading dimension, any non-zero
/// increments (negative ones walk backwards), `beta = 0` (y not read).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn gemv<T: Real>(
    trans: *const c_char,
    m: *const c_int,
    n: *const c_int,
    alpha: *const T,
    a: *const T,
    lda: *const c_int,
    x: *const T,
    incx: *const c_int,
    beta: *const T,
    y: *mut T,
    incy: *const c_int,
) {
    guard(|| {
        // SAFETY: scalar arguments, valid for reads by the module's contract.
        let scalars = unsafe {
            (|| {
                let t = trans_from_char(char_arg(trans)?)?;
                let (m, n) = (dim_arg(m)?, dim_arg(n)?);
                let lda = ld_arg(lda, m)?;
                let (incx, incy) = (inc_arg(incx)?, inc_arg(incy)?);
                Some((t, m, n, arg(alpha)?, lda, incx, arg(beta)?, incy))
            })()
        };
        let Some((t, m, n, alpha, lda, incx, beta, incy)) = scalars else {
            return;
        };
        if m == 0 || n == 0 || (alpha == T::ZERO && beta == T::ONE) {
            return;
        }
        let (lenx, leny) = if t { (m, n) } else { (n, m) };
        let read = alpha != T::ZERO;
        // SAFETY: A is (lda, n), x spans 1 + (lenx − 1)·|incx|, y 1 + (leny − 1)·|incy|; y
        // aliases neither A nor x.
        let arrays = unsafe {
            (|| {
                let a = slice(a, if read { mat_len(m, n, lda)? } else { 0 })?;
                let x = slice(
                    x,
                    if read {
                        crate::ffi::vec_len(lenx, incx)?
                    } else {
                        0
                    },
                )?;
                let y = slice_mut(y, crate::ffi::vec_len(leny, incy)?)?;
                Some((a, x, y))
            })()
        };
        let Some((a, x, y)) = arrays else { return };
        let xv;
        let x = if incx == 1 || !read {
            x
        } else {
            xv = gather(x, lenx, incx);
            &xv[..]
        };
        if incy == 1 {
            blas::gemv(t, (m, n), alpha, (a, lda), x, beta, y);
        } else {
            let mut yv = if beta == T::ZERO {
                vec![T::ZERO; leny]
            } else {
                gather(y, leny, incy)
            };
            blas::gemv(t, (m, n), alpha, (a, lda), x, beta, &mut yv);
            scatter(y, &yv, incy);
        }
    })
}

/// `?symv`. Covers everything: `uplo` ∈ {U, L} (only that triangle of A is read), any leading
/// dimension, any non-zero increments, `beta = 0` (y not read).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn symv<T: Real>(
    uplo: *const c_char,
    n: *const c_int,
    alpha: *const T,
    a: *const T,
    lda: *const c_int,
    x: *const T,
    incx: *const c_int,
    beta: *const T,
    y: *mut T,
    incy: *const c_int,
) {
    guard(|| {
        // SAFETY: scalar arguments, valid for reads by the module's contract.
        let scalars = unsafe {
            (|| {
                let uplo = Uplo::from_char(char_arg(uplo)?)?;
                let n = dim_arg(n)?;
                let lda = ld_arg(lda, n)?;
                let (incx, incy) = (inc_arg(incx)?, inc_arg(incy)?);
                Some((uplo, n, arg(alpha)?, lda, incx, arg(beta)?, incy))
            })()
        };
        let Some((uplo, n, alpha, lda, incx, beta, incy)) = scalars else {
            return;
        };
        if n == 0 || (alpha == T::ZERO && beta == T::ONE) {
            return;
        }
        let read = alpha != T::ZERO;
        // SAFETY: A is (lda, n), x and y span 1 + (n − 1)·|inc|; y aliases neither.
        let arrays = unsafe {
            (|| {
                let a = slice(a, if read { mat_len(n, n, lda)? } else { 0 })?;
                let x = slice(
                    x,
                    if read {
                        crate::ffi::vec_len(n, incx)?
                    } else {
                        0
                    },
                )?;
                let y = slice_mut(y, crate::ffi::vec_len(n, incy)?)?;
                Some((a, x, y))
            })()
        };
        let Some((a, x, y)) = arrays else { return };
        let xv;
        let x = if incx == 1 || !read {
            x
        } else {
            xv = gather(x, n, incx);
            &xv[..]
        };
        if incy == 1 {
            blas::symv(uplo, n, alpha, (a, lda), x, beta, y);
        } else {
            let mut yv = if beta == T::ZERO {
                vec![T::ZERO; n]
            } else {
                gather(y, n, incy)
            };
            blas::symv(uplo, n, alpha, (a, lda), x, beta, &mut yv);
            scatter(y, &yv, incy);
        }
    })
}

/// `?syrk`. Covers everything: `uplo` ∈ {U, L} (only that triangle of C is read and
/// written), `trans` ∈ {N, T, C}, any leading dimensions, `beta = 0` (C not read).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn syrk<T: Real>(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const T,
    a: *const T,
    lda: *const c_int,
    beta: *const T,
    c: *mut T,
    ldc: *const c_int,
) {
    guard(|| {
        // SAFETY: scalar arguments, valid for reads by the module's contract.
        let scalars = unsafe {
            (|| {
                let uplo = Uplo::from_char(char_arg(uplo)?)?;
                let t = trans_from_char(char_arg(trans)?)?;
                let (n, k) = (dim_arg(n)?, dim_arg(k)?);
                let (ra, ca) = if t { (k, n) } else { (n, k) };
                let (lda, ldc) = (ld_arg(lda, ra)?, ld_arg(ldc, n)?);
                Some((uplo, t, n, k, ra, ca, arg(alpha)?, lda, arg(beta)?, ldc))
            })()
        };
        let Some((uplo, t, n, k, ra, ca, alpha, lda, beta, ldc)) = scalars else {
            return;
        };
        if n == 0 || ((alpha == T::ZERO || k == 0) && beta == T::ONE) {
            return;
        }
        let read = alpha != T::ZERO;
        // SAFETY: A is (lda, ca), C (ldc, n); C does not alias A.
        let arrays = unsafe {
            (|| {
                let a = slice(a, if read { mat_len(ra, ca, lda)? } else { 0 })?;
                let c = slice_mut(c, mat_len(n, n, ldc)?)?;
                Some((a, c))
            })()
        };
        if let Some((a, c)) = arrays {
            blas::syrk(uplo, t, (n, k), alpha, (a, lda), beta, (c, ldc));
        }
    })
}

/// `?syr2k`. Covers everything: `uplo` ∈ {U, L} (only that triangle of C is read and
/// written), `trans` ∈ {N, T, C}, any leading dimensions, `beta = 0` (C not read).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn syr2k<T: Real>(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const T,
    a: *const T,
    lda: *const c_int,
    b: *const T,
    ldb: *const c_int,
    beta: *const T,
    c: *mut T,
    ldc: *const c_int,
) {
    guard(|| {
        // SAFETY: scalar arguments, valid for reads by the module's contract.
        let scalars = unsafe {
            (|| {
                let uplo = Uplo::from_char(char_arg(uplo)?)?;
                let t = trans_from_char(char_arg(trans)?)?;
                let (n, k) = (dim_arg(n)?, dim_arg(k)?);
                let (ra, ca) = if t { (k, n) } else { (n, k) };
                let (lda, ldb, ldc) = (ld_arg(lda, ra)?, ld_arg(ldb, ra)?, ld_arg(ldc, n)?);
                Some((
                    uplo,
                    t,
                    n,
                    k,
                    ra,
                    ca,
                    arg(alpha)?,
                    lda,
                    ldb,
                    arg(beta)?,
                    ldc,
                ))
            })()
        };
        let Some((uplo, t, n, k, ra, ca, alpha, lda, ldb, beta, ldc)) = scalars else {
            return;
        };
        if n == 0 || ((alpha == T::ZERO || k == 0) && beta == T::ONE) {
            return;
        }
        let read = alpha != T::ZERO;
        // SAFETY: A is (lda, ca), B (ldb, ca), C (ldc, n); C aliases neither.
        let arrays = unsafe {
            (|| {
                let a = slice(a, if read { mat_len(ra, ca, lda)? } else { 0 })?;
                let b = slice(b, if read { mat_len(ra, ca, ldb)? } else { 0 })?;
                let c = slice_mut(c, mat_len(n, n, ldc)?)?;
                Some((a, b, c))
            })()
        };
        if let Some((a, b, c)) = arrays {
            blas::syr2k(uplo, t, (n, k), alpha, (a, lda), (b, ldb), beta, (c, ldc));
        }
    })
}

// ---------------------------------------------------------------------------------------
// LAPACK
// ---------------------------------------------------------------------------------------

/// Runs a LAPACK body (`Err(info)` for a refused argument or a failure) under the panic
/// guard, and stores its `info`.
///
/// # Safety
///
/// `info` is null or valid for one write.
unsafe fn run(info: *mut c_int, body: impl FnOnce() -> Result<(), i32>) {
    let code = guard_info(|| match body() {
        Ok(()) => 0,
        Err(e) => e,
    });
    // SAFETY: forwarded contract.
    unsafe { set_info(info, code) };
}

/// `?syevr`: eigenvalues, and eigenvectors with `jobz = 'V'`, of a symmetric matrix, from
/// the `uplo` triangle (U or L), by faer's self-adjoint eigendecomposition (tridiagonal QR).
///
/// * `range = 'A'` (all; what Clarabel uses), `'V'` (those in `(vl, vu]`) and `'I'` (the
///   `il`-th to `iu`-th) are implemented: all are computed, the selected ones returned
///   in ascending order, `m` their number.
/// * `abstol` is not used: faer iterates to machine precision (LAPACK's `abstol ≤ 0`).
/// * `isuppz` (with `jobz = 'V'`): the first and last non-zero row (1-based) of each
///   returned eigenvector, for every `range`.
/// * `a` is read, not destroyed (LAPACK leaves it destroyed: callers may not rely on it).
/// * `lwork`/`liwork`: the query returns LAPACK's minimum `26·n` / `10·n`; smaller is refused
///   (`info = -18` / `-20`).
/// * `info > 0`: no convergence (1), or [`crate::INTERNAL_ERROR`]. A non-finite entry gives
///   NaN values and vectors with `info = 0` (see the crate doc).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn syevr<T: Real>(
    jobz: *const c_char,
    range: *const c_char,
    uplo: *const c_char,
    n: *const c_int,
    a: *mut T,
    lda: *const c_int,
    vl: *const T,
    vu: *const T,
    il: *const c_int,
    iu: *const c_int,
    _abstol: *const T,
    m: *mut c_int,
    w: *mut T,
    z: *mut T,
    ldz: *const c_int,
    isuppz: *mut c_int,
    work: *mut T,
    lwork: *const c_int,
    iwork: *mut c_int,
    liwork: *const c_int,
    info: *mut c_int,
) {
    enum Sel<T> {
        All,
        Value(T, T),
        Index(usize, usize),
    }
    // SAFETY: every pointer is read or written only through `ffi` with the lengths the
    // interface gives it: A (lda, n), W (n), Z (ldz, m), ISUPPZ (2m), WORK and IWORK at least
    // one element (LAPACK's max(1, lwork)); `m` and `info` single integers.
    unsafe {
        run(info, || {
            let wantz = match char_arg(jobz) {
                Some(b'V') => true,
                Some(b'N') => false,
                _ => return Err(-1),
            };
            let range = char_arg(range).ok_or(-2)?;
            if !matches!(range, b'A' | b'V' | b'I') {
                return Err(-2);
            }
            let uplo = char_arg(uplo).and_then(Uplo::from_char).ok_or(-3)?;
            let n = dim_arg(n).ok_or(-4)?;
            let lda = ld_arg(lda, n).ok_or(-6)?;
            let sel = match range {
                b'V' => {
                    let vl = arg(vl).ok_or(-7)?;
                    let vu = arg(vu).ok_or(-8)?;
                    if n > 0 && vu <= vl {
                        return Err(-8);
                    }
                    Sel::Value(vl, vu)
                }
                b'I' => {
                    let il = arg(il).ok_or(-9)?;
                    let iu = arg(iu).ok_or(-10)?;
                    let ni = lapack_int(n);
                    if il < 1 || il > ni.max(1) {
                        return Err(-9);
                    }
                    if iu < ni.min(il) || iu > ni {
                        return Err(-10);
                    }
                    Sel::Index(il as usize - 1, iu as usize)
                }
                _ => Sel::All,
            };
            let ldz = arg(ldz).ok_or(-15)?;
            if ldz < 1 || (wantz && (ldz as usize) < n) {
                return Err(-15);
            }
            let ldz = ldz as usize;
            let lwork = arg(lwork).ok_or(-18)?;
            let liwork = arg(liwork).ok_or(-20)?;
            let lquery = lwork == -1 || liwork == -1;
            let lwmin = lapack_int(26usize.saturating_mul(n).max(1));
            let liwmin = lapack_int(10usize.saturating_mul(n).max(1));
            let work0 = slice_mut(work, 1).ok_or(-17)?;
            let iwork0 = slice_mut(iwork, 1).ok_or(-19)?;
            work0[0] = T::from_i32(lwmin);
            iwork0[0] = liwmin;
            if !lquery && lwork < lwmin {
                return Err(-18);
            }
            if !lquery && liwork < liwmin {
                return Err(-20);
            }
            if lquery {
                return Ok(());
            }
            let m_out = slice_mut(m, 1).ok_or(-12)?;
            m_out[0] = 0;
            if n == 0 {
                work0[0] = T::ONE;
                iwork0[0] = 1;
                return Ok(());
            }
            let a = slice(a, mat_len(n, n, lda).ok_or(-6)?).ok_or(-5)?;
            let w = slice_mut(w, n).ok_or(-13)?;
            let (lo, hi, zs) = match sel {
                Sel::All => {
                    let mut zs = None;
                    let zv = if wantz {
                        let zsl = slice_mut(z, mat_len(n, n, ldz).ok_or(-15)?).ok_or(-14)?;
                        Some(MatMut::from_column_major_slice_with_stride_mut(
                            zsl, n, n, ldz,
                        ))
                    } else {
                        None
                    };
                    lapack::symmetric_eigen(uplo, n, (a, lda), w, zv)?;
                    if wantz {
                        zs = Some(slice_mut(z, mat_len(n, n, ldz).ok_or(-15)?).ok_or(-14)?);
                    }
                    (0, n, zs)
                }
                ref s => {
                    let mut zall = if wantz {
                        vec![T::ZERO; n * n]
                    } else {
                        Vec::new()
                    };
                    let zv = wantz.then(|| {
                        MatMut::from_column_major_slice_with_stride_mut(&mut zall, n, n, n)
                    });
                    lapack::symmetric_eigen(uplo, n, (a, lda), w, zv)?;
                    let (lo, hi) = match *s {
                        Sel::Index(lo, hi) => (lo, hi),
                        Sel::Value(vl, vu) => (
                            w.iter().take_while(|&&x| x <= vl).count(),
                            w.iter().take_while(|&&x| x <= vu).count(),
                        ),
                        Sel::All => (0, n),
                    };
                    let hi = hi.max(lo);
                    w.copy_within(lo..hi, 0);
                    let count = hi - lo;
                    let mut zs = None;
                    if wantz && count > 0 {
                        let zsl = slice_mut(z, mat_len(n, count, ldz).ok_or(-15)?).ok_or(-14)?;
                        for c in 0..count {
                            zsl[c * ldz..c * ldz + n]
                                .copy_from_slice(&zall[(lo + c) * n..(lo + c + 1) * n]);
                        }
                        zs = Some(zsl);
                    }
                    (0, count, zs)
                }
            };
            let count = hi - lo;
            m_out[0] = lapack_int(count);
            if let Some(zs) = zs {
                let supp = slice_mut(isuppz, 2 * count).ok_or(-16)?;
                for c in 0..count {
                    let column = &zs[c * ldz..c * ldz + n];
                    let first = column.iter().position(|&x| x != T::ZERO);
                    let last = column.iter().rposition(|&x| x != T::ZERO);
                    supp[2 * c] = first.map_or(0, |i| lapack_int(i + 1));
                    supp[2 * c + 1] = last.map_or(0, |i| lapack_int(i + 1));
                }
            }
            work0[0] = T::from_i32(lwmin);
            iwork0[0] = liwmin;
            Ok(())
        })
    }
}

/// `?potrf`: Cholesky factorization by faer, `uplo` ∈ {U, L} (`A = Uᵀ·U` or `L·Lᵀ`, only that
/// triangle read and written; the other one is not touched). `info = k > 0`: the leading
/// minor of order `k` is not positive definite (a pivot `≤ 0` or NaN), the factorization
/// stopped there. Covers everything LAPACK's does.
///
/// # Safety
///
/// See the module doc.
pub(crate) unsafe fn potrf<T: Real>(
    uplo: *const c_char,
    n: *const c_int,
    a: *mut T,
    lda: *const c_int,
    info: *mut c_int,
) {
    // SAFETY: A is (lda, n); `info` one integer.
    unsafe {
        run(info, || {
            let uplo = char_arg(uplo).and_then(Uplo::from_char).ok_or(-1)?;
            let n = dim_arg(n).ok_or(-2)?;
            let lda = ld_arg(lda, n).ok_or(-4)?;
            if n == 0 {
                return Ok(());
            }
            let a = slice_mut(a, mat_len(n, n, lda).ok_or(-4)?).ok_or(-3)?;
            match lapack::cholesky(uplo, n, (a, lda)) {
                0 => Ok(()),
                k => Err(k),
            }
        })
    }
}

/// `?potrs`: solves `A·X = B` from `?potrf`'s factor, `uplo` ∈ {U, L}, `nrhs` right-hand sides,
/// by faer's triangular solves. Covers everything LAPACK's does (like LAPACK it does not check
/// the factor's diagonal: a zero there gives infinities).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn potrs<T: Real>(
    uplo: *const c_char,
    n: *const c_int,
    nrhs: *const c_int,
    a: *const T,
    lda: *const c_int,
    b: *mut T,
    ldb: *const c_int,
    info: *mut c_int,
) {
    // SAFETY: A is (lda, n), B (ldb, nrhs) and does not alias A; `info` one integer.
    unsafe {
        run(info, || {
            let uplo = char_arg(uplo).and_then(Uplo::from_char).ok_or(-1)?;
            let n = dim_arg(n).ok_or(-2)?;
            let nrhs = dim_arg(nrhs).ok_or(-3)?;
            let lda = ld_arg(lda, n).ok_or(-5)?;
            let ldb = ld_arg(ldb, n).ok_or(-7)?;
            if n == 0 || nrhs == 0 {
                return Ok(());
            }
            let a = slice(a, mat_len(n, n, lda).ok_or(-5)?).ok_or(-4)?;
            let b = slice_mut(b, mat_len(n, nrhs, ldb).ok_or(-7)?).ok_or(-6)?;
            lapack::cholesky_solve(uplo, (n, nrhs), (a, lda), (b, ldb));
            Ok(())
        })
    }
}

/// Where the singular vectors of an SVD go.
enum Out {
    /// Not computed.
    None,
    /// The full square factor, in the output array.
    Full,
    /// The `min(m, n)` thin factor, in the output array.
    Thin,
    /// The thin factor, over the input matrix `A`.
    OverA,
}

/// The SVD of `?gesdd` and `?gesvd` once the arguments are checked: `A` (lda, n); U into `u`
/// (ldu) or over `A`; Vᵀ into `vt` (ldvt) or over `A`.
///
/// # Safety
///
/// As the module doc, with the dimensions the jobs imply.
#[allow(clippy::too_many_arguments)]
unsafe fn svd_into<T: Real>(
    (m, n): (usize, usize),
    (a, lda): (*mut T, usize),
    s: *mut T,
    (ju, u, ldu): (Out, *mut T, usize),
    (jv, vt, ldvt): (Out, *mut T, usize),
    pos: [i32; 4], // positions of a, s, u, vt in the argument list
) -> Result<(), i32> {
    let mn = m.min(n);
    // SAFETY: forwarded contract: A (lda, n), S (mn), U (ldu, m or mn), VT (ldvt, n).
    unsafe {
        let a_all = slice_mut(a, mat_len(m, n, lda).ok_or(pos[0])?).ok_or(pos[0])?;
        let s = slice_mut(s, mn).ok_or(pos[1])?;
        let over_a = matches!(ju, Out::OverA) || matches!(jv, Out::OverA);
        // With a factor written over A, A is read from a copy.
        let copy: Option<Mat<T>> = over_a
            .then(|| MatRef::from_column_major_slice_with_stride(&*a_all, m, n, lda).to_owned());
        let (input, mut a_out): (MatRef<'_, T>, Option<MatMut<'_, T>>) = match &copy {
            Some(c) => (
                c.as_ref(),
                Some(MatMut::from_column_major_slice_with_stride_mut(
                    a_all, m, n, lda,
                )),
            ),
            None => (
                MatRef::from_column_major_slice_with_stride(&*a_all, m, n, lda),
                None,
            ),
        };
        let uv = match ju {
            Out::None => None,
            Out::Full | Out::Thin => {
                let cols = if matches!(ju, Out::Full) { m } else { mn };
                let us = slice_mut(u, mat_len(m, cols, ldu).ok_or(pos[2])?).ok_or(pos[2])?;
                Some(MatMut::from_column_major_slice_with_stride_mut(
                    us, m, cols, ldu,
                ))
            }
            Out::OverA => a_out.take().map(|x| x.submatrix_mut(0, 0, m, mn)),
        };
        let vv = match jv {
            Out::None => None,
            Out::Full | Out::Thin => {
                let rows = if matches!(jv, Out::Full) { n } else { mn };
                let vs = slice_mut(vt, mat_len(rows, n, ldvt).ok_or(pos[3])?).ok_or(pos[3])?;
                Some(
                    MatMut::from_column_major_slice_with_stride_mut(vs, rows, n, ldvt)
                        .transpose_mut(),
                )
            }
            Out::OverA => a_out
                .take()
                .map(|x| x.submatrix_mut(0, 0, mn, n).transpose_mut()),
        };
        lapack::svd(input, s, uv, vv)
    }
}

/// `?gesdd`: the SVD `A = U·diag(s)·Vᵀ` by faer (divide and conquer like LAPACK's, on the
/// bidiagonal form), singular values descending.
///
/// * `jobz` ∈ {A, S, O, N} are all implemented (`'O'` writes U (m ≥ n) or Vᵀ (m < n) over A;
///   otherwise A is read, not destroyed).
/// * `lwork`: the query returns LAPACK's documented minimum for `jobz`; smaller is refused
///   (`info = -12`). `iwork` is not used.
/// * `info > 0`: no convergence (1), or [`crate::INTERNAL_ERROR`]. A non-finite entry gives
///   NaN values and vectors with `info = 0` (reference LAPACK returns `info = -4` for a NaN;
///   see the crate doc).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn gesdd<T: Real>(
    jobz: *const c_char,
    m: *const c_int,
    n: *const c_int,
    a: *mut T,
    lda: *const c_int,
    s: *mut T,
    u: *mut T,
    ldu: *const c_int,
    vt: *mut T,
    ldvt: *const c_int,
    work: *mut T,
    lwork: *const c_int,
    _iwork: *mut c_int,
    info: *mut c_int,
) {
    // SAFETY: A (lda, n), S (min(m, n)), U (ldu, ·) and VT (ldvt, n) as `jobz` implies, WORK at
    // least one element; `info` one integer.
    unsafe {
        run(info, || {
            let job = char_arg(jobz).ok_or(-1)?;
            if !matches!(job, b'A' | b'S' | b'O' | b'N') {
                return Err(-1);
            }
            let m = dim_arg(m).ok_or(-2)?;
            let n = dim_arg(n).ok_or(-3)?;
            let lda = ld_arg(lda, m).ok_or(-5)?;
            let (mn, mx) = (m.min(n), m.max(n));
            let ldu = arg(ldu).ok_or(-8)?;
            let ldu_ok = ldu >= 1
                && !(matches!(job, b'A' | b'S') && (ldu as usize) < m)
                && !(job == b'O' && m < n && (ldu as usize) < m);
            if !ldu_ok {
                return Err(-8);
            }
            let ldvt = arg(ldvt).ok_or(-10)?;
            let ldvt_ok = ldvt >= 1
                && !(job == b'A' && (ldvt as usize) < n)
                && !(job == b'S' && (ldvt as usize) < mn)
                && !(job == b'O' && m >= n && (ldvt as usize) < n);
            if !ldvt_ok {
                return Err(-10);
            }
            let lwork = arg(lwork).ok_or(-12)?;
            let (mn64, mx64) = (mn as i64, mx as i64);
            let minwrk = if mn == 0 {
                1
            } else {
                match job {
                    b'N' => 3 * mn64 + mx64.max(7 * mn64),
                    b'O' => 3 * mn64 + mx64.max(5 * mn64 * mn64 + 4 * mn64),
                    b'S' => 4 * mn64 * mn64 + 7 * mn64,
                    _ => 4 * mn64 * mn64 + 6 * mn64 + mx64,
                }
            };
            let minwrk = i32::try_from(minwrk).unwrap_or(i32::MAX);
            let work0 = slice_mut(work, 1).ok_or(-11)?;
            work0[0] = T::from_i32(minwrk);
            if lwork == -1 {
                return Ok(());
            }
            if lwork < minwrk {
                return Err(-12);
            }
            if mn == 0 {
                return Ok(());
            }
            let (ldu, ldvt) = (ldu as usize, ldvt as usize);
            let (ju, jv) = match job {
                b'N' => (Out::None, Out::None),
                b'S' => (Out::Thin, Out::Thin),
                b'A' => (Out::Full, Out::Full),
                _ if m >= n => (Out::OverA, Out::Full),
                _ => (Out::Full, Out::OverA),
            };
            svd_into(
                (m, n),
                (a, lda),
                s,
                (ju, u, ldu),
                (jv, vt, ldvt),
                [-4, -6, -7, -9],
            )?;
            work0[0] = T::from_i32(minwrk);
            Ok(())
        })
    }
}

/// `?gesvd`: the SVD `A = U·diag(s)·Vᵀ` by faer, singular values descending (the same
/// decomposition as [`gesdd`]; LAPACK's QR iteration is not reproduced, only its result).
///
/// * `jobu`, `jobvt` ∈ {A, S, O, N} are all implemented (`'O'` writes the thin factor over
///   A; both `'O'` is refused with `info = -2`, like LAPACK).
/// * `lwork`: the query returns LAPACK's minimum `max(1, 3·min(m,n) + max(m,n), 5·min(m,n))`;
///   smaller is refused (`info = -13`).
/// * `info > 0`: no convergence (1: LAPACK's count of unconverged superdiagonals is not
///   available), or [`crate::INTERNAL_ERROR`]. A non-finite entry gives NaN values and vectors
///   with `info = 0` (see the crate doc).
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn gesvd<T: Real>(
    jobu: *const c_char,
    jobvt: *const c_char,
    m: *const c_int,
    n: *const c_int,
    a: *mut T,
    lda: *const c_int,
    s: *mut T,
    u: *mut T,
    ldu: *const c_int,
    vt: *mut T,
    ldvt: *const c_int,
    work: *mut T,
    lwork: *const c_int,
    info: *mut c_int,
) {
    // SAFETY: A (lda, n), S (min(m, n)), U (ldu, ·) and VT (ldvt, n) as the jobs imply, WORK at
    // least one element; `info` one integer.
    unsafe {
        run(info, || {
            let ju = char_arg(jobu).ok_or(-1)?;
            if !matches!(ju, b'A' | b'S' | b'O' | b'N') {
                return Err(-1);
            }
            let jv = char_arg(jobvt).ok_or(-2)?;
            if !matches!(jv, b'A' | b'S' | b'O' | b'N') || (ju == b'O' && jv == b'O') {
                return Err(-2);
            }
            let m = dim_arg(m).ok_or(-3)?;
            let n = dim_arg(n).ok_or(-4)?;
            let lda = ld_arg(lda, m).ok_or(-6)?;
            let (mn, mx) = (m.min(n), m.max(n));
            let ldu = arg(ldu).ok_or(-9)?;
            if ldu < 1 || (matches!(ju, b'A' | b'S') && (ldu as usize) < m) {
                return Err(-9);
            }
            let ldvt = arg(ldvt).ok_or(-11)?;
            if ldvt < 1
                || (jv == b'A' && (ldvt as usize) < n)
                || (jv == b'S' && (ldvt as usize) < mn)
            {
                return Err(-11);
            }
            let lwork = arg(lwork).ok_or(-13)?;
            let minwrk = lapack_int((3 * mn + mx).max(5 * mn).max(1));
            let work0 = slice_mut(work, 1).ok_or(-12)?;
            work0[0] = T::from_i32(minwrk);
            if lwork == -1 {
                return Ok(());
            }
            if lwork < minwrk {
                return Err(-13);
            }
            if mn == 0 {
                return Ok(());
            }
            let out = |j: u8| match j {
                b'A' => Out::Full,
                b'S' => Out::Thin,
                b'O' => Out::OverA,
                _ => Out::None,
            };
            svd_into(
                (m, n),
                (a, lda),
                s,
                (out(ju), u, ldu as usize),
                (out(jv), vt, ldvt as usize),
                [-5, -7, -8, -10],
            )?;
            work0[0] = T::from_i32(minwrk);
            Ok(())
        })
    }
}

/// `?gesv`: solves `A·X = B` by LU with partial pivoting (faer), `ipiv` LAPACK's 1-based row
/// interchanges. `info = i > 0`: `U(i, i)` is exactly zero, B is not solved (faer's L below
/// that pivot differs from LAPACK's, which leaves it unscaled). Covers everything LAPACK's
/// does.
///
/// # Safety
///
/// See the module doc.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn gesv<T: Real>(
    n: *const c_int,
    nrhs: *const c_int,
    a: *mut T,
    lda: *const c_int,
    ipiv: *mut c_int,
    b: *mut T,
    ldb: *const c_int,
    info: *mut c_int,
) {
    // SAFETY: A (lda, n), IPIV (n), B (ldb, nrhs), none aliasing another; `info` one integer.
    unsafe {
        run(info, || {
            let n = dim_arg(n).ok_or(-1)?;
            let nrhs = dim_arg(nrhs).ok_or(-2)?;
            let lda = ld_arg(lda, n).ok_or(-4)?;
            let ldb = ld_arg(ldb, n).ok_or(-7)?;
            if n == 0 {
                return Ok(());
            }
            let a = slice_mut(a, mat_len(n, n, lda).ok_or(-4)?).ok_or(-3)?;
            let ipiv = slice_mut(ipiv, n).ok_or(-5)?;
            let b = slice_mut(b, mat_len(n, nrhs, ldb).ok_or(-7)?).ok_or(-6)?;
            match lapack::lu_solve((n, nrhs), (a, lda), ipiv, (b, ldb)) {
                0 => Ok(()),
                i => Err(i),
            }
        })
    }
}

// ---------------------------------------------------------------------------------------
// The symbols
// ---------------------------------------------------------------------------------------

macro_rules! export {
    ($(#[$doc:meta])* $generic:ident => $d:ident, $s:ident ($($p:ident : $t:ident),* $(,)?)) => {
        export!(@one $(#[$doc])* $generic, $d, f64, ($($p: $t),*));
        export!(@one $(#[$doc])* $generic, $s, f32, ($($p: $t),*));
    };
    (@one $(#[$doc:meta])* $generic:ident, $name:ident, $real:ty, ($($p:ident : $t:ident),*)) => {
        $(#[$doc])*
        ///
        /// # Safety
        ///
        /// The Fortran interface's contract: every pointer valid for the reads and writes its
        /// documented dimensions imply, no output aliasing another argument.
        #[no_mangle]
        #[allow(clippy::too_many_arguments)]
        pub unsafe extern "C" fn $name($($p: export!(@ty $t, $real)),*) {
            // SAFETY: the caller's contract is the generic routine's.
            unsafe { $generic::<$real>($($p),*) }
        }
    };
    (@ty R, $real:ty) => { *const $real };
    (@ty RM, $real:ty) => { *mut $real };
    (@ty $t:ident, $real:ty) => { $t };
}

type Ch = *const c_char;
type I = *const c_int;
type IM = *mut c_int;

export!(
    /// `dgemm`/`sgemm`: `C ← alpha·op(A)·op(B) + beta·C`; all of BLAS's cases.
    gemm => dgemm_, sgemm_ (transa: Ch, transb: Ch, m: I, n: I, k: I, alpha: R, a: R, lda: I,
        b: R, ldb: I, beta: R, c: RM, ldc: I)
);
export!(
    /// `dgemv`/`sgemv`: `y ← alpha·op(A)·x + beta·y`; all of BLAS's cases.
    gemv => dgemv_, sgemv_ (trans: Ch, m: I, n: I, alpha: R, a: R, lda: I, x: R, incx: I,
        beta: R, y: RM, incy: I)
);
export!(
    /// `dsymv`/`ssymv`: `y ← alpha·A·x + beta·y`, A symmetric from one triangle; all of BLAS's
    /// cases.
    symv => dsymv_, ssymv_ (uplo: Ch, n: I, alpha: R, a: R, lda: I, x: R, incx: I, beta: R,
        y: RM, incy: I)
);
export!(
    /// `dsyrk`/`ssyrk`: `C ← alpha·A·Aᵀ + beta·C` (or `Aᵀ·A`), one triangle of C; all of
    /// BLAS's cases.
    syrk => dsyrk_, ssyrk_ (uplo: Ch, trans: Ch, n: I, k: I, alpha: R, a: R, lda: I, beta: R,
        c: RM, ldc: I)
);
export!(
    /// `dsyr2k`/`ssyr2k`: `C ← alpha·(A·Bᵀ + B·Aᵀ) + beta·C` (or the transposed form), one
    /// triangle of C; all of BLAS's cases.
    syr2k => dsyr2k_, ssyr2k_ (uplo: Ch, trans: Ch, n: I, k: I, alpha: R, a: R, lda: I, b: R,
        ldb: I, beta: R, c: RM, ldc: I)
);
export!(
    /// `dsyevr`/`ssyevr`: symmetric eigendecomposition; see the generic routine's doc for what
    /// is covered (`range` A, V and I; `abstol` unused).
    syevr => dsyevr_, ssyevr_ (jobz: Ch, range: Ch, uplo: Ch, n: I, a: RM, lda: I, vl: R,
        vu: R, il: I, iu: I, abstol: R, m: IM, w: RM, z: RM, ldz: I, isuppz: IM, work: RM,
        lwork: I, iwork: IM, liwork: I, info: IM)
);
export!(
    /// `dpotrf`/`spotrf`: Cholesky factorization (`info = k > 0`: minor `k` not positive
    /// definite).
    potrf => dpotrf_, spotrf_ (uplo: Ch, n: I, a: RM, lda: I, info: IM)
);
export!(
    /// `dpotrs`/`spotrs`: solve from a Cholesky factor.
    potrs => dpotrs_, spotrs_ (uplo: Ch, n: I, nrhs: I, a: R, lda: I, b: RM, ldb: I, info: IM)
);
export!(
    /// `dgesdd`/`sgesdd`: SVD; `jobz` A, S, O and N.
    gesdd => dgesdd_, sgesdd_ (jobz: Ch, m: I, n: I, a: RM, lda: I, s: RM, u: RM, ldu: I,
        vt: RM, ldvt: I, work: RM, lwork: I, iwork: IM, info: IM)
);
export!(
    /// `dgesvd`/`sgesvd`: SVD; `jobu`, `jobvt` A, S, O and N (not both O).
    gesvd => dgesvd_, sgesvd_ (jobu: Ch, jobvt: Ch, m: I, n: I, a: RM, lda: I, s: RM, u: RM,
        ldu: I, vt: RM, ldvt: I, work: RM, lwork: I, info: IM)
);
export!(
    /// `dgesv`/`sgesv`: LU solve with partial pivoting (`info = i > 0`: `U(i, i) = 0`).
    gesv => dgesv_, sgesv_ (n: I, nrhs: I, a: RM, lda: I, ipiv: IM, b: RM, ldb: I, info: IM)
);
