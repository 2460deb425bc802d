//! The LAPACK factorizations and decompositions, safe Rust on faer, on validated arguments.
//!
//! Self-adjoint eigendecomposition (`faer::linalg::evd::self_adjoint_evd`), Cholesky
//! (`faer::linalg::cholesky::llt`), SVD (`faer::linalg::svd::svd`) and LU with partial
//! pivoting (`faer::linalg::lu::partial_pivoting`), all serial. Matrices are faer views on the
//! caller's column-major arrays with their leading dimensions (no copy); the `'U'` triangle of
//! a symmetric matrix is the `'L'` triangle of its transposed view.

use crate::blas::Uplo;
use crate::{Real, INTERNAL_ERROR};
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch, LltError};
use faer::linalg::evd::{self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors};
use faer::linalg::lu::partial_pivoting::factor::{lu_in_place, lu_in_place_scratch};
use faer::linalg::svd::{svd as faer_svd, svd_scratch, ComputeSvdVectors};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
    solve_upper_triangular_in_place,
};
use faer::reborrow::*;
use faer::{ColMut, MatMut, MatRef, Par};
use std::cell::RefCell;

/// Runs `f` on faer scratch memory of at least `req`: a per-thread buffer reused across calls
/// (Clarabel calls these routines thousands of times on the same sizes), grown when a request
/// does not fit. `None` when the memory cannot be allocated.
fn with_stack<R>(req: StackReq, f: impl FnOnce(&mut MemStack) -> R) -> Option<R> {
    thread_local! {
        static BUF: RefCell<Option<MemBuffer>> = const { RefCell::new(None) };
    }
    let mut f = Some(f);
    let reused = BUF
        .try_with(|cell| {
            let mut slot = cell.try_borrow_mut().ok()?;
            let fits = match slot.as_mut() {
                Some(buf) => MemStack::new(buf).can_hold(req),
                None => false,
            };
            if !fits {
                *slot = None;
                *slot = Some(MemBuffer::try_new(req).ok()?);
            }
            let buf = slot.as_mut()?;
            let f = f.take()?;
            Some(f(MemStack::new(buf)))
        })
        .ok()
        .flatten();
    match (reused, f) {
        (Some(r), _) => Some(r),
        // The thread's buffer is unusable (re-entered, or being torn down): a fresh one.
        (None, Some(f)) => {
            let mut buf = MemBuffer::try_new(req).ok()?;
            Some(f(MemStack::new(&mut buf)))
        }
        (None, None) => None,
    }
}

fn view<T: Real>(a: &[T], rows: usize, cols: usize, ld: usize) -> MatRef<'_, T> {
    MatRef::from_column_major_slice_with_stride(a, rows, cols, ld)
}

fn view_mut<T: Real>(a: &mut [T], rows: usize, cols: usize, ld: usize) -> MatMut<'_, T> {
    MatMut::from_column_major_slice_with_stride_mut(a, rows, cols, ld)
}

/// The rows of column `j` in the strict triangle opposite to `uplo`.
fn other_rows(uplo: Uplo, j: usize, n: usize) -> std::ops::Range<usize> {
    match uplo {
        Uplo::Upper => j + 1..n,
        Uplo::Lower => 0..j,
    }
}

/// The referenced triangle of the n×n symmetric `A` holds only finite numbers.
fn triangle_finite<T: Real>(uplo: Uplo, n: usize, a: &[T], lda: usize) -> bool {
    (0..n).all(|j| {
        let (r0, r1) = match uplo {
            Uplo::Upper => (0, j + 1),
            Uplo::Lower => (j, n),
        };
        a[j * lda + r0..j * lda + r1].iter().all(|v| v.finite())
    })
}

/// All eigenvalues (ascending, into `w`, length n) and optionally the eigenvectors (columns
/// of `z`, n×n) of the n×n symmetric `A`, of which only the `uplo` triangle is read. A
/// non-finite entry gives NaN values and vectors (see the crate doc). `Err(info)` on faer's
/// non-convergence (`info = 1`) or [`INTERNAL_ERROR`].
pub fn symmetric_eigen<T: Real>(
    uplo: Uplo,
    n: usize,
    (a, lda): (&[T], usize),
    w: &mut [T],
    z: Option<MatMut<'_, T>>,
) -> Result<(), i32> {
    if n == 0 {
        return Ok(());
    }
    if !triangle_finite(uplo, n, a, lda) {
        w.fill(T::NAN);
        if let Some(mut z) = z {
            z.fill(T::NAN);
        }
        return Ok(());
    }
    let a = view(a, n, n, lda);
    // faer reads the lower triangle; the upper one is the lower one of the transpose.
    let a = match uplo {
        Uplo::Lower => a,
        Uplo::Upper => a.transpose(),
    };
    let jobz = if z.is_some() {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let req = self_adjoint_evd_scratch::<T>(n, jobz, Par::Seq, Default::default());
    let s = ColMut::from_slice_mut(w).as_diagonal_mut();
    match with_stack(req, |stack| {
        self_adjoint_evd(a, s, z, Par::Seq, stack, Default::default())
    }) {
        Some(Ok(())) => Ok(()),
        Some(Err(_)) => Err(1),
        None => Err(INTERNAL_ERROR),
    }
}

/// Cholesky factorization in place of the `uplo` triangle: `A = L·Lᵀ` (`'L'`) or
/// `A = Uᵀ·U` (`'U'`); the other triangle is not touched. Returns LAPACK's `info`: 0, or
/// `k > 0` when the leading minor of order `k` is not positive definite (its pivot is `≤ 0`
/// or NaN; the factorization then stops, with the columns before `k` factored).
pub fn cholesky<T: Real>(uplo: Uplo, n: usize, (a, lda): (&mut [T], usize)) -> i32 {
    if n == 0 {
        return 0;
    }
    // faer's in-place factorization uses the strict other triangle as scratch; LAPACK leaves
    // it as it was, and callers may keep data there, so it is saved and put back.
    let other: Vec<T> = (0..n)
        .flat_map(|j| other_rows(uplo, j, n).map(move |i| (i, j)))
        .map(|(i, j)| a[j * lda + i])
        .collect();
    let mut m = view_mut(a, n, n, lda);
    let m = match uplo {
        Uplo::Lower => m.rb_mut(),
        Uplo::Upper => m.rb_mut().transpose_mut(),
    };
    let req = cholesky_in_place_scratch::<T>(n, Par::Seq, Default::default());
    let result = with_stack(req, |stack| {
        cholesky_in_place(m, Default::default(), Par::Seq, stack, Default::default())
    });
    let mut saved = other.into_iter();
    for j in 0..n {
        for i in other_rows(uplo, j, n) {
            if let Some(v) = saved.next() {
                a[j * lda + i] = v;
            }
        }
    }
    match result {
        Some(Ok(_)) => 0,
        Some(Err(LltError::NonPositivePivot { index })) => {
            i32::try_from(index + 1).unwrap_or(INTERNAL_ERROR)
        }
        None => INTERNAL_ERROR,
    }
}

/// Solves `A·X = B` in place of the n×nrhs `B`, `A` given by its Cholesky factor in the
/// `uplo` triangle (as [`cholesky`] leaves it).
pub fn cholesky_solve<T: Real>(
    uplo: Uplo,
    (n, nrhs): (usize, usize),
    (a, lda): (&[T], usize),
    (b, ldb): (&mut [T], usize),
) {
    if n == 0 || nrhs == 0 {
        return;
    }
    let f = view(a, n, n, lda);
    let mut rhs = view_mut(b, n, nrhs, ldb);
    let l = match uplo {
        Uplo::Lower => f,
        Uplo::Upper => f.transpose(),
    };
    solve_lower_triangular_in_place(l, rhs.rb_mut(), Par::Seq);
    solve_upper_triangular_in_place(l.transpose(), rhs, Par::Seq);
}

/// The thin or full SVD `A = U·diag(s)·Vᵀ` of the m×n `A`, singular values descending into
/// `s` (min(m, n)); `u` (m×m or m×min) and `v` (n×n or n×min: `Vᵀ`'s transposed view) as
/// asked. A non-finite entry gives NaN values and vectors (see the crate doc). `Err(info)` on
/// faer's non-convergence (`info = 1`) or [`INTERNAL_ERROR`].
pub fn svd<T: Real>(
    a: MatRef<'_, T>,
    s: &mut [T],
    u: Option<MatMut<'_, T>>,
    v: Option<MatMut<'_, T>>,
) -> Result<(), i32> {
    let (m, n) = (a.nrows(), a.ncols());
    if m == 0 || n == 0 {
        return Ok(());
    }
    let finite = (0..n).all(|j| a.col(j).iter().all(|x| x.finite()));
    if !finite {
        s.fill(T::NAN);
        for mut x in [u, v].into_iter().flatten() {
            x.fill(T::NAN);
        }
        return Ok(());
    }
    let job = |x: &Option<MatMut<'_, T>>, full: usize| match x {
        None => ComputeSvdVectors::No,
        Some(x) if x.ncols() == full && full != m.min(n) => ComputeSvdVectors::Full,
        Some(_) => ComputeSvdVectors::Thin,
    };
    let req = svd_scratch::<T>(m, n, job(&u, m), job(&v, n), Par::Seq, Default::default());
    let s = ColMut::from_slice_mut(s).as_diagonal_mut();
    match with_stack(req, |stack| {
        faer_svd(a, s, u, v, Par::Seq, stack, Default::default())
    }) {
        Some(Ok(())) => Ok(()),
        Some(Err(_)) => Err(1),
        None => Err(INTERNAL_ERROR),
    }
}

/// LU factorization with partial pivoting `P·A = L·U` of the n×n `A` in place (L unit lower
/// below the diagonal, U on and above it), the row interchanges into `ipiv` as LAPACK writes
/// them (1-based: row `i` was interchanged with row `ipiv[i]`), then, if `U` has no zero on
/// its diagonal, `B ← A⁻¹·B`. Returns LAPACK's `info`: 0, or `i > 0` when `U(i, i)` is exactly
/// zero (B is then not touched; faer has divided by that zero pivot, so the entries of L
/// below it, and the trailing block, are not LAPACK's).
pub fn lu_solve<T: Real>(
    (n, nrhs): (usize, usize),
    (a, lda): (&mut [T], usize),
    ipiv: &mut [i32],
    (b, ldb): (&mut [T], usize),
) -> i32 {
    if n == 0 {
        return 0;
    }
    let mut lu = view_mut(a, n, n, lda);
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let req = lu_in_place_scratch::<usize, T>(n, n, Par::Seq, Default::default());
    let done = with_stack(req, |stack| {
        lu_in_place(
            lu.rb_mut(),
            &mut perm,
            &mut perm_inv,
            Par::Seq,
            stack,
            Default::default(),
        );
    });
    if done.is_none() {
        return INTERNAL_ERROR;
    }
    // faer returns the permutation (row i of P·A is row perm[i] of A); LAPACK's ipiv is the
    // sequence of interchanges (i, p_i), p_i ≥ i, that builds it, which is unique: at step i
    // position i must receive row perm[i] and no later interchange moves it.
    let mut at: Vec<usize> = (0..n).collect(); // at[pos] = the original row now at pos
    let mut pos: Vec<usize> = (0..n).collect(); // pos[row] = where the original row is
    for i in 0..n {
        let p = pos[perm[i]];
        ipiv[i] = i32::try_from(p + 1).unwrap_or(INTERNAL_ERROR);
        let (ri, rp) = (at[i], at[p]);
        at.swap(i, p);
        pos[ri] = p;
        pos[rp] = i;
    }
    if let Some(i) = (0..n).find(|&i| lu[(i, i)] == T::ZERO) {
        return i32::try_from(i + 1).unwrap_or(INTERNAL_ERROR);
    }
    if nrhs == 0 {
        return 0;
    }
    let mut rhs = view_mut(b, n, nrhs, ldb);
    for (i, &p) in ipiv.iter().enumerate() {
        let p = (p - 1) as usize;
        if p != i {
            for c in 0..nrhs {
                let t = rhs[(i, c)];
                rhs[(i, c)] = rhs[(p, c)];
                rhs[(p, c)] = t;
            }
        }
    }
    solve_unit_lower_triangular_in_place(lu.rb(), rhs.rb_mut(), Par::Seq);
    solve_upper_triangular_in_place(lu.rb(), rhs, Par::Seq);
    0
}
