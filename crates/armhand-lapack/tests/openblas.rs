//! Every double-precision routine against the system OpenBLAS, loaded at run time with
//! `dlopen` (Debian's `libopenblas.so.0`), on the same random arguments: BLAS results to a few
//! ulps of the data's scale, factorizations and solves to round-off, eigenvalues and singular
//! values to round-off, eigen/singular vectors up to sign. Only with the `compare-openblas`
//! feature (`.ci/cert.sh` runs it after installing OpenBLAS); the crate links nothing either
//! way, so the two implementations live side by side in this one test binary.
// Matrix tests index rows and columns by number: clearer than iterator chains here.
#![allow(clippy::needless_range_loop)]
#![cfg(feature = "compare-openblas")]

mod common;

use armhand_lapack as ours;
use common::*;
use std::ffi::CString;
use std::os::raw::{c_char, c_int, c_void};

type Ch = *const c_char;
type I = *const c_int;
type IM = *mut c_int;
type R = *const f64;
type RM = *mut f64;

/// The library, opened once; `None` prints why and the test fails.
fn library() -> *mut c_void {
    let name = CString::new("libopenblas.so.0").expect("no NUL");
    // SAFETY: a valid C string; RTLD_NOW resolves every symbol at once.
    let h = unsafe { libc::dlopen(name.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    assert!(
        !h.is_null(),
        "libopenblas.so.0 not found: install libopenblas0 (or libopenblas-dev) to run this test"
    );
    h
}

/// The address of `name` in OpenBLAS.
fn symbol(name: &str) -> *mut c_void {
    let c = CString::new(name).expect("no NUL");
    // SAFETY: a handle from dlopen and a valid C string.
    let p = unsafe { libc::dlsym(library(), c.as_ptr()) };
    assert!(!p.is_null(), "{name} not in libopenblas.so.0");
    p
}

macro_rules! reference {
    ($name:ident : fn($($t:ty),*)) => {
        #[allow(non_snake_case)]
        fn $name() -> unsafe extern "C" fn($($t),*) {
            // SAFETY: the symbol is the Fortran routine with this (lapack-sys) signature.
            unsafe { std::mem::transmute::<*mut c_void, unsafe extern "C" fn($($t),*)>(symbol(stringify!($name))) }
        }
    };
}

reference!(dgemm_: fn(Ch, Ch, I, I, I, R, R, I, R, I, R, RM, I));
reference!(dgemv_: fn(Ch, I, I, R, R, I, R, I, R, RM, I));
reference!(dsymv_: fn(Ch, I, R, R, I, R, I, R, RM, I));
reference!(dsyrk_: fn(Ch, Ch, I, I, R, R, I, R, RM, I));
reference!(dsyr2k_: fn(Ch, Ch, I, I, R, R, I, R, I, R, RM, I));
reference!(dpotrf_: fn(Ch, I, RM, I, IM));
reference!(dpotrs_: fn(Ch, I, I, R, I, RM, I, IM));
reference!(dgesv_: fn(I, I, RM, I, IM, RM, I, IM));
reference!(dsyevr_: fn(Ch, Ch, Ch, I, RM, I, R, R, I, I, R, IM, RM, RM, I, IM, RM, I, IM, I, IM));
reference!(dgesdd_: fn(Ch, I, I, RM, I, RM, RM, I, RM, I, RM, I, IM, IM));
reference!(dgesvd_: fn(Ch, Ch, I, I, RM, I, RM, RM, I, RM, I, RM, I, IM));

/// The largest entry of `a − b` over the array, relative to the largest magnitude in `b`.
fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(1e-300_f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// The sizes Clarabel hands over for armhand's cones, and a few odd ones.
const SIZES: [usize; 6] = [1, 2, 3, 6, 13, 30];

#[test]
fn level_3_blas_matches_openblas() {
    let mut rng = Rng(11);
    for &n in &SIZES {
        let (m, k) = (n + 1, (n + 2) / 2);
        for (ta, tb) in [(b'N', b'N'), (b'T', b'N'), (b'N', b'T'), (b'T', b'T')] {
            let (ar, ac) = if ta == b'N' { (m, k) } else { (k, m) };
            let (br, bc) = if tb == b'N' { (k, n) } else { (n, k) };
            let a = M::rand(ar, ac, ar + 1, &mut rng);
            let b = M::rand(br, bc, br + 2, &mut rng);
            let c0 = M::rand(m, n, m + 1, &mut rng);
            let (alpha, beta) = (0.7, -1.3);
            let (mut c1, mut c2) = (c0.clone(), c0.clone());
            let args =
                |c: &mut M, f: unsafe extern "C" fn(Ch, Ch, I, I, I, R, R, I, R, I, R, RM, I)| {
                    // SAFETY: arrays of the documented sizes.
                    unsafe {
                        f(
                            &ch(ta),
                            &ch(tb),
                            &int(m),
                            &int(n),
                            &int(k),
                            &alpha,
                            a.d.as_ptr(),
                            &int(a.ld),
                            b.d.as_ptr(),
                            &int(b.ld),
                            &beta,
                            c.d.as_mut_ptr(),
                            &int(c.ld),
                        );
                    }
                };
            args(&mut c1, ours::dgemm_);
            args(&mut c2, dgemm_());
            assert!(
                rel(&c1.d, &c2.d) < 1e-14,
                "dgemm {} {} n={n}",
                ta as char,
                tb as char
            );
        }
        for uplo in [b'U', b'L'] {
            for trans in [b'N', b'T'] {
                let (ar, ac) = if trans == b'N' { (n, k) } else { (k, n) };
                let a = M::rand(ar, ac, ar + 1, &mut rng);
                let b = M::rand(ar, ac, ar + 3, &mut rng);
                let c0 = M::sym(n, n + 1, &mut rng);
                let (mut c1, mut c2, mut c3, mut c4) =
                    (c0.clone(), c0.clone(), c0.clone(), c0.clone());
                // SAFETY: arrays of the documented sizes.
                unsafe {
                    ours::dsyrk_(
                        &ch(uplo),
                        &ch(trans),
                        &int(n),
                        &int(k),
                        &0.9,
                        a.d.as_ptr(),
                        &int(a.ld),
                        &0.5,
                        c1.d.as_mut_ptr(),
                        &int(c1.ld),
                    );
                    dsyrk_()(
                        &ch(uplo),
                        &ch(trans),
                        &int(n),
                        &int(k),
                        &0.9,
                        a.d.as_ptr(),
                        &int(a.ld),
                        &0.5,
                        c2.d.as_mut_ptr(),
                        &int(c2.ld),
                    );
                    ours::dsyr2k_(
                        &ch(uplo),
                        &ch(trans),
                        &int(n),
                        &int(k),
                        &-1.1,
                        a.d.as_ptr(),
                        &int(a.ld),
                        b.d.as_ptr(),
                        &int(b.ld),
                        &2.0,
                        c3.d.as_mut_ptr(),
                        &int(c3.ld),
                    );
                    dsyr2k_()(
                        &ch(uplo),
                        &ch(trans),
                        &int(n),
                        &int(k),
                        &-1.1,
                        a.d.as_ptr(),
                        &int(a.ld),
                        b.d.as_ptr(),
                        &int(b.ld),
                        &2.0,
                        c4.d.as_mut_ptr(),
                        &int(c4.ld),
                    );
                }
                assert!(
                    rel(&c1.d, &c2.d) < 1e-14,
                    "dsyrk {} {} n={n}",
                    uplo as char,
                    trans as char
                );
                assert!(
                    rel(&c3.d, &c4.d) < 1e-14,
                    "dsyr2k {} {} n={n}",
                    uplo as char,
                    trans as char
                );
            }
        }
    }
}

#[test]
fn level_2_blas_matches_openblas() {
    let mut rng = Rng(12);
    for &n in &SIZES {
        let m = n + 2;
        for trans in [b'N', b'T'] {
            let a = M::rand(m, n, m + 1, &mut rng);
            let (xl, yl) = if trans == b'N' { (n, m) } else { (m, n) };
            for (incx, incy) in [(1, 1), (2, -1), (-3, 2)] {
                let x: Vec<f64> = (0..xl * 3).map(|_| rng.next()).collect();
                let y0: Vec<f64> = (0..yl * 3).map(|_| rng.next()).collect();
                let (mut y1, mut y2) = (y0.clone(), y0.clone());
                // SAFETY: vectors longer than `len·|inc|`.
                unsafe {
                    ours::dgemv_(
                        &ch(trans),
                        &int(m),
                        &int(n),
                        &1.5,
                        a.d.as_ptr(),
                        &int(a.ld),
                        x.as_ptr(),
                        &incx,
                        &-0.5,
                        y1.as_mut_ptr(),
                        &incy,
                    );
                    dgemv_()(
                        &ch(trans),
                        &int(m),
                        &int(n),
                        &1.5,
                        a.d.as_ptr(),
                        &int(a.ld),
                        x.as_ptr(),
                        &incx,
                        &-0.5,
                        y2.as_mut_ptr(),
                        &incy,
                    );
                }
                assert!(
                    rel(&y1, &y2) < 1e-14,
                    "dgemv {} n={n} inc=({incx},{incy})",
                    trans as char
                );
            }
        }
        for uplo in [b'U', b'L'] {
            let mut a = M::sym(n, n + 2, &mut rng);
            a.poison_other_triangle(uplo == b'U', f64::NAN);
            let x: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            let y0: Vec<f64> = (0..n).map(|_| rng.next()).collect();
            let (mut y1, mut y2) = (y0.clone(), y0.clone());
            // SAFETY: as above.
            unsafe {
                ours::dsymv_(
                    &ch(uplo),
                    &int(n),
                    &0.3,
                    a.d.as_ptr(),
                    &int(a.ld),
                    x.as_ptr(),
                    &1,
                    &1.0,
                    y1.as_mut_ptr(),
                    &1,
                );
                dsymv_()(
                    &ch(uplo),
                    &int(n),
                    &0.3,
                    a.d.as_ptr(),
                    &int(a.ld),
                    x.as_ptr(),
                    &1,
                    &1.0,
                    y2.as_mut_ptr(),
                    &1,
                );
            }
            assert!(rel(&y1, &y2) < 1e-14, "dsymv {} n={n}", uplo as char);
        }
    }
}

#[test]
fn cholesky_and_lu_match_openblas() {
    let mut rng = Rng(13);
    for &n in &SIZES {
        for uplo in [b'U', b'L'] {
            let a0 = M::spd(n, n + 1, &mut rng);
            let b0 = M::rand(n, 3, n + 2, &mut rng);
            let (mut a1, mut a2) = (a0.clone(), a0.clone());
            let (mut b1, mut b2) = (b0.clone(), b0.clone());
            let (mut i1, mut i2) = (-9, -9);
            // SAFETY: arrays of the documented sizes.
            unsafe {
                ours::dpotrf_(&ch(uplo), &int(n), a1.d.as_mut_ptr(), &int(a1.ld), &mut i1);
                dpotrf_()(&ch(uplo), &int(n), a2.d.as_mut_ptr(), &int(a2.ld), &mut i2);
            }
            assert_eq!((i1, i2), (0, 0));
            assert!(rel(&a1.d, &a2.d) < 1e-13, "dpotrf {} n={n}", uplo as char);
            // SAFETY: as above.
            unsafe {
                ours::dpotrs_(
                    &ch(uplo),
                    &int(n),
                    &3,
                    a1.d.as_ptr(),
                    &int(a1.ld),
                    b1.d.as_mut_ptr(),
                    &int(b1.ld),
                    &mut i1,
                );
                dpotrs_()(
                    &ch(uplo),
                    &int(n),
                    &3,
                    a2.d.as_ptr(),
                    &int(a2.ld),
                    b2.d.as_mut_ptr(),
                    &int(b2.ld),
                    &mut i2,
                );
            }
            assert_eq!((i1, i2), (0, 0));
            assert!(rel(&b1.d, &b2.d) < 1e-12, "dpotrs {} n={n}", uplo as char);
        }
        // Not positive definite: the same failing minor.
        let mut a1 = M::spd(n, n, &mut rng);
        let last = n - 1;
        a1.set(last, last, -1.0);
        let mut a2 = a1.clone();
        let (mut i1, mut i2) = (-9, -9);
        // SAFETY: as above.
        unsafe {
            ours::dpotrf_(&ch(b'L'), &int(n), a1.d.as_mut_ptr(), &int(n), &mut i1);
            dpotrf_()(&ch(b'L'), &int(n), a2.d.as_mut_ptr(), &int(n), &mut i2);
        }
        assert_eq!(i1, i2, "dpotrf's failing minor n={n}");
        // General solve.
        let a0 = M::rand(n, n, n + 1, &mut rng);
        let b0 = M::rand(n, 2, n, &mut rng);
        let (mut a1, mut a2, mut b1, mut b2) = (a0.clone(), a0.clone(), b0.clone(), b0.clone());
        let (mut p1, mut p2) = (vec![0; n], vec![0; n]);
        // SAFETY: as above.
        unsafe {
            ours::dgesv_(
                &int(n),
                &2,
                a1.d.as_mut_ptr(),
                &int(a1.ld),
                p1.as_mut_ptr(),
                b1.d.as_mut_ptr(),
                &int(b1.ld),
                &mut i1,
            );
            dgesv_()(
                &int(n),
                &2,
                a2.d.as_mut_ptr(),
                &int(a2.ld),
                p2.as_mut_ptr(),
                b2.d.as_mut_ptr(),
                &int(b2.ld),
                &mut i2,
            );
        }
        assert_eq!((i1, i2), (0, 0));
        assert_eq!(p1, p2, "dgesv's pivots n={n}");
        assert!(rel(&b1.d, &b2.d) < 1e-10, "dgesv n={n}");
    }
}

/// `dsyevr` with a workspace query, all eigenvalues and vectors: `(w, z)`.
fn eig(
    f: unsafe extern "C" fn(
        Ch,
        Ch,
        Ch,
        I,
        RM,
        I,
        R,
        R,
        I,
        I,
        R,
        IM,
        RM,
        RM,
        I,
        IM,
        RM,
        I,
        IM,
        I,
        IM,
    ),
    a: &M,
) -> (Vec<f64>, M) {
    let n = a.r;
    let mut a = a.clone();
    let (mut w, mut z) = (vec![0.0; n], M::zeros(n, n));
    let mut isuppz = vec![0; 2 * n];
    let (mut m, mut info) = (0, 0);
    let (mut work, mut iwork) = (vec![0.0], vec![0]);
    for query in [true, false] {
        let (lw, liw) = if query {
            (-1, -1)
        } else {
            (work[0] as c_int, iwork[0])
        };
        if !query {
            work.resize(lw as usize, 0.0);
            iwork.resize(liw as usize, 0);
        }
        // SAFETY: arrays of the documented sizes (after the query).
        unsafe {
            f(
                &ch(b'V'),
                &ch(b'A'),
                &ch(b'L'),
                &int(n),
                a.d.as_mut_ptr(),
                &int(a.ld),
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.d.as_mut_ptr(),
                &int(n),
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &lw,
                iwork.as_mut_ptr(),
                &liw,
                &mut info,
            );
        }
        assert_eq!(info, 0);
    }
    assert_eq!(m as usize, n);
    (w, z)
}

/// The columns of `a` with signs chosen so that each column's largest entry is positive.
fn signed(mut a: M) -> M {
    for j in 0..a.c {
        let p = (0..a.r)
            .max_by(|&x, &y| a.get(x, j).abs().total_cmp(&a.get(y, j).abs()))
            .unwrap_or(0);
        if a.get(p, j) < 0.0 {
            for i in 0..a.r {
                a.set(i, j, -a.get(i, j));
            }
        }
    }
    a
}

#[test]
fn eigen_and_singular_decompositions_match_openblas() {
    let mut rng = Rng(14);
    for &n in &SIZES {
        let a = M::sym(n, n + 1, &mut rng);
        let (w1, z1) = eig(ours::dsyevr_, &a);
        let (w2, z2) = eig(dsyevr_(), &a);
        assert!(rel(&w1, &w2) < 1e-13, "dsyevr values n={n}");
        // Random symmetric matrices have well-separated eigenvalues, so vectors agree up to sign.
        assert!(
            rel(&signed(z1).d, &signed(z2).d) < 1e-9,
            "dsyevr vectors n={n}"
        );
        for (rows, cols) in [(n, n), (n + 3, n), (n, n + 2)] {
            let a = M::rand(rows, cols, rows + 1, &mut rng);
            let mn = rows.min(cols);
            let mut out = Vec::new();
            for dd in [true, false] {
                for lib in 0..2 {
                    let mut a = a.clone();
                    let (mut s, mut u, mut vt) =
                        (vec![0.0; mn], M::zeros(rows, mn), M::zeros(mn, cols));
                    let mut iwork = vec![0; 8 * mn];
                    let mut work = vec![0.0];
                    let mut info = 0;
                    for query in [true, false] {
                        let lw: c_int = if query { -1 } else { work[0] as c_int };
                        if !query {
                            work.resize(lw as usize, 0.0);
                        }
                        // SAFETY: arrays of the documented sizes (after the query).
                        unsafe {
                            if dd {
                                let f = if lib == 0 { ours::dgesdd_ } else { dgesdd_() };
                                f(
                                    &ch(b'S'),
                                    &int(rows),
                                    &int(cols),
                                    a.d.as_mut_ptr(),
                                    &int(a.ld),
                                    s.as_mut_ptr(),
                                    u.d.as_mut_ptr(),
                                    &int(u.ld),
                                    vt.d.as_mut_ptr(),
                                    &int(vt.ld),
                                    work.as_mut_ptr(),
                                    &lw,
                                    iwork.as_mut_ptr(),
                                    &mut info,
                                );
                            } else {
                                let f = if lib == 0 { ours::dgesvd_ } else { dgesvd_() };
                                f(
                                    &ch(b'S'),
                                    &ch(b'S'),
                                    &int(rows),
                                    &int(cols),
                                    a.d.as_mut_ptr(),
                                    &int(a.ld),
                                    s.as_mut_ptr(),
                                    u.d.as_mut_ptr(),
                                    &int(u.ld),
                                    vt.d.as_mut_ptr(),
                                    &int(vt.ld),
                                    work.as_mut_ptr(),
                                    &lw,
                                    &mut info,
                                );
                            }
                        }
                        assert_eq!(info, 0);
                    }
                    out.push((s, signed(u), signed(vt.t()).t()));
                }
            }
            for pair in out.chunks(2) {
                let ((s1, u1, _), (s2, u2, _)) = (&pair[0], &pair[1]);
                assert!(rel(s1, s2) < 1e-13, "singular values {rows}×{cols}");
                assert!(
                    rel(&u1.d, &u2.d) < 1e-9,
                    "left singular vectors {rows}×{cols}"
                );
            }
        }
    }
}
