//! The level-2 and level-3 BLAS routines, safe Rust on validated arguments, column-major.
//!
//! Plain loops in the reference BLAS's loop order, not faer's `matmul`: on the matrices
//! Clarabel's PSD cones hand over here (6×6 to 30×30 for armhand) they are faster, because
//! faer's dispatch costs more than the product itself (benches/blas.rs measures both). Inner
//! loops run over contiguous column slices, which the compiler vectorises.
//!
//! Every function expects its slices to have the lengths the dimensions and leading
//! dimensions imply (`ffi::mat_len`); `exports` guarantees it. Like reference BLAS, when
//! `beta = 0` the output is set without being read (NaN on entry does not propagate), and when
//! `alpha = 0` the inputs `A`, `B`, `x` are not read.

use crate::Real;

/// Which triangle of a symmetric matrix is referenced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Uplo {
    /// The upper triangle (`'U'`).
    Upper,
    /// The lower triangle (`'L'`).
    Lower,
}

impl Uplo {
    /// From a BLAS character (already upper-cased).
    pub fn from_char(c: u8) -> Option<Self> {
        match c {
            b'U' => Some(Self::Upper),
            b'L' => Some(Self::Lower),
            _ => None,
        }
    }
}

/// `op(A)`: `A` (`'N'`) or `Aᵀ` (`'T'`, and `'C'`, the same for real matrices).
pub fn trans_from_char(c: u8) -> Option<bool> {
    match c {
        b'N' => Some(false),
        b'T' | b'C' => Some(true),
        _ => None,
    }
}

/// `y ← beta·y` with `beta = 0` writing zeros without reading `y`.
fn scale<T: Real>(y: &mut [T], beta: T) {
    if beta == T::ZERO {
        y.fill(T::ZERO);
    } else if beta != T::ONE {
        for v in y {
            *v *= beta;
        }
    }
}

/// `y ← y + t·x`.
fn axpy<T: Real>(y: &mut [T], t: T, x: &[T]) {
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += t * xi;
    }
}

/// `xᵀy`, four partial sums (a fixed order: the result does not depend on anything but the
/// data).
fn dot<T: Real>(x: &[T], y: &[T]) -> T {
    let mut s = [T::ZERO; 4];
    let mut xc = x.chunks_exact(4);
    let mut yc = y.chunks_exact(4);
    for (a, b) in (&mut xc).zip(&mut yc) {
        for l in 0..4 {
            s[l] += a[l] * b[l];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (&a, &b) in xc.remainder().iter().zip(yc.remainder()) {
        t += a * b;
    }
    t
}

/// `c ← alpha·t + beta·c`, `c` not read when `beta = 0`.
fn update<T: Real>(c: &mut T, alpha: T, t: T, beta: T) {
    *c = if beta == T::ZERO {
        alpha * t
    } else {
        alpha * t + beta * *c
    };
}

/// Column `j` (rows `r0..r1`) of a column-major array with leading dimension `ld`.
fn col<T>(a: &[T], ld: usize, j: usize, r0: usize, r1: usize) -> &[T] {
    &a[j * ld + r0..j * ld + r1]
}

fn col_mut<T>(a: &mut [T], ld: usize, j: usize, r0: usize, r1: usize) -> &mut [T] {
    &mut a[j * ld + r0..j * ld + r1]
}

/// `C ← alpha·op(A)·op(B) + beta·C`, `C` m×n, `op(A)` m×k, `op(B)` k×n.
#[allow(clippy::too_many_arguments)]
pub fn gemm<T: Real>(
    ta: bool,
    tb: bool,
    (m, n, k): (usize, usize, usize),
    alpha: T,
    (a, lda): (&[T], usize),
    (b, ldb): (&[T], usize),
    beta: T,
    (c, ldc): (&mut [T], usize),
) {
    if m == 0 || n == 0 || ((alpha == T::ZERO || k == 0) && beta == T::ONE) {
        return;
    }
    // With k = 0 the product is empty and `A`, `B` may be zero-length slices.
    if alpha == T::ZERO || k == 0 {
        for j in 0..n {
            scale(col_mut(c, ldc, j, 0, m), beta);
        }
        return;
    }
    match (ta, tb) {
        (false, false) => {
            for j in 0..n {
                let cj = col_mut(c, ldc, j, 0, m);
                scale(cj, beta);
                for (l, &blj) in col(b, ldb, j, 0, k).iter().enumerate() {
                    axpy(cj, alpha * blj, col(a, lda, l, 0, m));
                }
            }
        }
        (true, false) => {
            for j in 0..n {
                let bj = col(b, ldb, j, 0, k);
                for i in 0..m {
                    let t = dot(col(a, lda, i, 0, k), bj);
                    update(&mut c[j * ldc + i], alpha, t, beta);
                }
            }
        }
        (false, true) => {
            for j in 0..n {
                let cj = col_mut(c, ldc, j, 0, m);
                scale(cj, beta);
                for l in 0..k {
                    axpy(cj, alpha * b[l * ldb + j], col(a, lda, l, 0, m));
                }
            }
        }
        (true, true) => {
            // Row j of B is strided: gather it once per column of C.
            let mut bj = vec![T::ZERO; k];
            for j in 0..n {
                for (l, v) in bj.iter_mut().enumerate() {
                    *v = b[l * ldb + j];
                }
                for i in 0..m {
                    let t = dot(col(a, lda, i, 0, k), &bj);
                    update(&mut c[j * ldc + i], alpha, t, beta);
                }
            }
        }
    }
}

/// `y ← alpha·op(A)·x + beta·y`, `A` m×n; `x` and `y` contiguous (`exports` gathers strided
/// vectors).
pub fn gemv<T: Real>(
    trans: bool,
    (m, n): (usize, usize),
    alpha: T,
    (a, lda): (&[T], usize),
    x: &[T],
    beta: T,
    y: &mut [T],
) {
    if m == 0 || n == 0 || (alpha == T::ZERO && beta == T::ONE) {
        return;
    }
    if !trans {
        scale(y, beta);
        if alpha == T::ZERO {
            return;
        }
        for (j, &xj) in x.iter().enumerate().take(n) {
            axpy(y, alpha * xj, col(a, lda, j, 0, m));
        }
    } else {
        if alpha == T::ZERO {
            scale(y, beta);
            return;
        }
        for (j, yj) in y.iter_mut().enumerate().take(n) {
            let t = dot(col(a, lda, j, 0, m), x);
            update(yj, alpha, t, beta);
        }
    }
}

/// `y ← alpha·A·x + beta·y`, `A` n×n symmetric, only its `uplo` triangle read; `x`, `y`
/// contiguous.
pub fn symv<T: Real>(
    uplo: Uplo,
    n: usize,
    alpha: T,
    (a, lda): (&[T], usize),
    x: &[T],
    beta: T,
    y: &mut [T],
) {
    if n == 0 || (alpha == T::ZERO && beta == T::ONE) {
        return;
    }
    scale(y, beta);
    if alpha == T::ZERO {
        return;
    }
    match uplo {
        Uplo::Upper => {
            for j in 0..n {
                let aj = col(a, lda, j, 0, j + 1);
                let t1 = alpha * x[j];
                let (head, diag) = aj.split_at(j);
                axpy(&mut y[..j], t1, head);
                let t2 = dot(head, &x[..j]);
                y[j] += t1 * diag[0] + alpha * t2;
            }
        }
        Uplo::Lower => {
            for j in 0..n {
                let aj = col(a, lda, j, j, n);
                let t1 = alpha * x[j];
                let (diag, tail) = aj.split_at(1);
                axpy(&mut y[j + 1..], t1, tail);
                let t2 = dot(tail, &x[j + 1..]);
                y[j] += t1 * diag[0] + alpha * t2;
            }
        }
    }
}

/// The rows `r0..r1` of column `j` in the `uplo` triangle of an n×n matrix.
fn tri_rows(uplo: Uplo, j: usize, n: usize) -> (usize, usize) {
    match uplo {
        Uplo::Upper => (0, j + 1),
        Uplo::Lower => (j, n),
    }
}

/// `C ← alpha·A·Aᵀ + beta·C` (`trans = false`, `A` n×k) or `C ← alpha·Aᵀ·A + beta·C`
/// (`trans = true`, `A` k×n); only the `uplo` triangle of `C` is read and written.
#[allow(clippy::too_many_arguments)]
pub fn syrk<T: Real>(
    uplo: Uplo,
    trans: bool,
    (n, k): (usize, usize),
    alpha: T,
    (a, lda): (&[T], usize),
    beta: T,
    (c, ldc): (&mut [T], usize),
) {
    if n == 0 || ((alpha == T::ZERO || k == 0) && beta == T::ONE) {
        return;
    }
    for j in 0..n {
        let (r0, r1) = tri_rows(uplo, j, n);
        // With k = 0 the update is empty and `A`, `B` may be zero-length slices.
        if alpha == T::ZERO || k == 0 {
            scale(col_mut(c, ldc, j, r0, r1), beta);
        } else if !trans {
            let cj = col_mut(c, ldc, j, r0, r1);
            scale(cj, beta);
            for l in 0..k {
                axpy(cj, alpha * a[l * lda + j], col(a, lda, l, r0, r1));
            }
        } else {
            let aj = col(a, lda, j, 0, k);
            for i in r0..r1 {
                let t = dot(col(a, lda, i, 0, k), aj);
                update(&mut c[j * ldc + i], alpha, t, beta);
            }
        }
    }
}

/// `C ← alpha·(A·Bᵀ + B·Aᵀ) + beta·C` (`trans = false`, `A`, `B` n×k) or
/// `C ← alpha·(Aᵀ·B + Bᵀ·A) + beta·C` (`trans = true`, `A`, `B` k×n); only the `uplo`
/// triangle of `C` is read and written.
#[allow(clippy::too_many_arguments)]
pub fn syr2k<T: Real>(
    uplo: Uplo,
    trans: bool,
    (n, k): (usize, usize),
    alpha: T,
    (a, lda): (&[T], usize),
    (b, ldb): (&[T], usize),
    beta: T,
    (c, ldc): (&mut [T], usize),
) {
    if n == 0 || ((alpha == T::ZERO || k == 0) && beta == T::ONE) {
        return;
    }
    for j in 0..n {
        let (r0, r1) = tri_rows(uplo, j, n);
        // With k = 0 the update is empty and `A`, `B` may be zero-length slices.
        if alpha == T::ZERO || k == 0 {
            scale(col_mut(c, ldc, j, r0, r1), beta);
        } else if !trans {
            let cj = col_mut(c, ldc, j, r0, r1);
            scale(cj, beta);
            for l in 0..k {
                axpy(cj, alpha * b[l * ldb + j], col(a, lda, l, r0, r1));
                axpy(cj, alpha * a[l * lda + j], col(b, ldb, l, r0, r1));
            }
        } else {
            let aj = col(a, lda, j, 0, k);
            let bj = col(b, ldb, j, 0, k);
            for i in r0..r1 {
                let t1 = dot(col(a, lda, i, 0, k), bj);
                let t2 = dot(col(b, ldb, i, 0, k), aj);
                let cij = &mut c[j * ldc + i];
                *cij = if beta == T::ZERO {
                    alpha * t1 + alpha * t2
                } else {
                    alpha * t1 + alpha * t2 + beta * *cij
                };
            }
        }
    }
}
