//! The LAPACK routines through their exported symbols: known decompositions, reconstruction
//! identities (A = Z diag(w) Zᵀ, U S Vᵀ = A, L Lᵀ = A), solves checked by residuals,
//! workspace queries, `info` for invalid arguments, non-positive-definite minors, singular
//! pivots and non-finite input; leading dimensions larger than the row count throughout.
// Matrix tests index rows and columns by number: clearer than iterator chains here.
#![allow(clippy::needless_range_loop)]

mod common;

use armhand_lapack::*;
use common::*;
use std::os::raw::c_int;

/// `?syevr` with every output returned: `(info, m, w, z, isuppz)`.
struct Eig {
    info: c_int,
    m: usize,
    w: Vec<f64>,
    z: M,
    isuppz: Vec<c_int>,
}

#[allow(clippy::too_many_arguments)]
fn syevr(
    jobz: u8,
    range: u8,
    uplo: u8,
    a: &M,
    vl: f64,
    vu: f64,
    il: c_int,
    iu: c_int,
    ldz: usize,
) -> Eig {
    let n = a.r;
    let mut a = a.clone();
    let mut w = vec![f64::NAN; n];
    let mut z = M::filled(n, n, ldz, f64::NAN);
    let mut isuppz = vec![-7; 2 * n.max(1)];
    let (mut m, mut info) = (-1, -99);
    let mut work = vec![0.0];
    let mut iwork = vec![0];
    for pass in 0..2 {
        let (lwork, liwork) = if pass == 0 {
            (-1, -1)
        } else {
            (work[0] as c_int, iwork[0])
        };
        if pass == 1 {
            work.resize(lwork as usize, 0.0);
            iwork.resize(liwork as usize, 0);
        }
        // SAFETY: every array has the dimensions LAPACK documents for these arguments.
        unsafe {
            dsyevr_(
                &ch(jobz),
                &ch(range),
                &ch(uplo),
                &int(n),
                a.d.as_mut_ptr(),
                &int(a.ld),
                &vl,
                &vu,
                &il,
                &iu,
                &-1.0,
                &mut m,
                w.as_mut_ptr(),
                z.d.as_mut_ptr(),
                &int(ldz),
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                &liwork,
                &mut info,
            )
        };
        if info != 0 {
            break;
        }
        if pass == 0 {
            assert_eq!(work[0], (26 * n).max(1) as f64, "workspace query");
            assert_eq!(iwork[0], (10 * n).max(1) as c_int);
        }
    }
    Eig {
        info,
        m: m.max(0) as usize,
        w,
        z,
        isuppz,
    }
}

#[test]
fn syevr_clarabel_matrix_and_reconstruction() {
    // Clarabel's own test (syevr.rs): eigenvalues −1, −1, 8, 9.
    let a = M::from_rows(
        &[
            &[3.0, 2.0, 4.0, 0.0],
            &[2.0, 0.0, 2.0, 0.0],
            &[4.0, 2.0, 3.0, 0.0],
            &[0.0, 0.0, 0.0, 9.0],
        ],
        4,
    );
    let e = syevr(b'N', b'A', b'U', &a, 0.0, 0.0, 0, 0, 4);
    assert_eq!((e.info, e.m), (0, 4));
    for (g, w) in e.w.iter().zip([-1.0, -1.0, 8.0, 9.0]) {
        assert!((g - w).abs() < 1e-12, "{:?}", e.w);
    }
    let mut rng = Rng(11);
    for n in [1, 2, 4, 6, 13, 30, 60] {
        for uplo in [b'U', b'L', b'u'] {
            let full = M::sym(n, n + 3, &mut rng);
            let mut a = full.clone();
            a.poison_other_triangle(uplo.eq_ignore_ascii_case(&b'U'), f64::NAN);
            let e = syevr(b'V', b'A', uplo, &a, 0.0, 0.0, 0, 0, n + 2);
            assert_eq!((e.info, e.m), (0, n));
            assert!(e.w.windows(2).all(|p| p[0] <= p[1]), "ascending");
            assert!(e.z.padding_intact());
            let z = e.z.packed();
            let mut zw = z.clone();
            for j in 0..n {
                for i in 0..n {
                    zw.set(i, j, z.get(i, j) * e.w[j]);
                }
            }
            assert!(
                zw.mul(&z.t()).diff(&full.packed()) < 1e-12 * n as f64,
                "A = Z diag(w) Zᵀ"
            );
            assert!(z.t().mul(&z).diff(&M::eye(n)) < 1e-12 * n as f64, "ZᵀZ = I");
            // The values alone are the same.
            let v = syevr(b'N', b'A', uplo, &a, 0.0, 0.0, 0, 0, 1);
            assert_eq!(v.info, 0);
            for (x, y) in v.w.iter().zip(&e.w) {
                assert!((x - y).abs() < 1e-12 * (1.0 + y.abs()));
            }
            // The support of each vector.
            for j in 0..n {
                let first = (0..n).position(|i| z.get(i, j) != 0.0).unwrap() + 1;
                let last = (0..n).rposition(|i| z.get(i, j) != 0.0).unwrap() + 1;
                assert_eq!(
                    (e.isuppz[2 * j], e.isuppz[2 * j + 1]),
                    (int(first), int(last))
                );
            }
        }
    }
}

#[test]
fn syevr_ranges_by_index_and_by_value() {
    let mut rng = Rng(12);
    let n = 9;
    let a = M::sym(n, n, &mut rng);
    let all = syevr(b'V', b'A', b'L', &a, 0.0, 0.0, 0, 0, n);
    // The 3rd to 6th.
    let e = syevr(b'V', b'I', b'L', &a, 0.0, 0.0, 3, 6, n + 1);
    assert_eq!((e.info, e.m), (0, 4));
    for c in 0..4 {
        assert!((e.w[c] - all.w[c + 2]).abs() < 1e-13);
        // The same vector up to sign.
        let dot: f64 = (0..n).map(|i| e.z.get(i, c) * all.z.get(i, c + 2)).sum();
        assert!((dot.abs() - 1.0).abs() < 1e-10);
    }
    // The columns past m are untouched.
    assert!((0..n).all(|i| e.z.get(i, 4).is_nan()));
    // Those in (w[1], w[5]]: w[2..=5].
    let e = syevr(b'V', b'V', b'L', &a, all.w[1], all.w[5], 0, 0, n);
    assert_eq!((e.info, e.m), (0, 4));
    for c in 0..4 {
        assert!((e.w[c] - all.w[c + 2]).abs() < 1e-13);
    }
    let e = syevr(b'N', b'V', b'U', &a, 1e9, 2e9, 0, 0, 1);
    assert_eq!((e.info, e.m), (0, 0));
    // Bad ranges.
    assert_eq!(syevr(b'N', b'V', b'U', &a, 1.0, 1.0, 0, 0, 1).info, -8);
    assert_eq!(syevr(b'N', b'I', b'U', &a, 0.0, 0.0, 0, 3, 1).info, -9);
    assert_eq!(syevr(b'N', b'I', b'U', &a, 0.0, 0.0, 4, 3, 1).info, -10);
    assert_eq!(syevr(b'N', b'I', b'U', &a, 0.0, 0.0, 1, 10, 1).info, -10);
}

#[test]
fn syevr_refuses_bad_arguments_and_small_workspaces() {
    let mut rng = Rng(13);
    let a = M::sym(5, 5, &mut rng);
    assert_eq!(syevr(b'X', b'A', b'U', &a, 0.0, 0.0, 0, 0, 5).info, -1);
    assert_eq!(syevr(b'N', b'X', b'U', &a, 0.0, 0.0, 0, 0, 5).info, -2);
    assert_eq!(syevr(b'N', b'A', b'X', &a, 0.0, 0.0, 0, 0, 5).info, -3);
    assert_eq!(syevr(b'V', b'A', b'U', &a, 0.0, 0.0, 0, 0, 4).info, -15);
    let short = M { ld: 4, ..a.clone() };
    let short = M { r: 5, ..short };
    assert_eq!(syevr(b'N', b'A', b'U', &short, 0.0, 0.0, 0, 0, 5).info, -6);
    // A workspace smaller than the query's answer.
    let mut a = a.clone();
    let mut w = vec![0.0; 5];
    let mut z = vec![0.0; 25];
    let mut isuppz = vec![0; 10];
    let mut work = vec![0.0; 129];
    let mut iwork = vec![0; 50];
    let (mut m, mut info) = (0, 0);
    for (lwork, liwork, want) in [(129, 50, -18), (130, 49, -20), (130, 50, 0)] {
        work.resize(lwork as usize, 0.0);
        // SAFETY: the arrays have the dimensions the arguments imply.
        unsafe {
            dsyevr_(
                &ch(b'V'),
                &ch(b'A'),
                &ch(b'U'),
                &5,
                a.d.as_mut_ptr(),
                &5,
                &0.0,
                &0.0,
                &0,
                &0,
                &0.0,
                &mut m,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &5,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                &liwork,
                &mut info,
            )
        };
        assert_eq!(info, want);
    }
    // n = 0.
    let e = syevr(b'V', b'A', b'U', &M::zeros(0, 0), 0.0, 0.0, 0, 0, 1);
    assert_eq!((e.info, e.m), (0, 0));
}

#[test]
fn syevr_non_finite_input_gives_nan_not_a_failure() {
    let mut rng = Rng(14);
    let mut a = M::sym(6, 6, &mut rng);
    a.set(2, 4, f64::NAN);
    a.set(4, 2, f64::NAN);
    let e = syevr(b'V', b'A', b'U', &a, 0.0, 0.0, 0, 0, 6);
    assert_eq!((e.info, e.m), (0, 6));
    assert!(e.w.iter().all(|v| v.is_nan()));
    let mut a = M::sym(6, 6, &mut rng);
    a.set(0, 0, f64::INFINITY);
    let e = syevr(b'N', b'A', b'L', &a, 0.0, 0.0, 0, 0, 1);
    assert_eq!(e.info, 0);
    assert!(e.w.iter().all(|v| v.is_nan()));
}

fn potrf(uplo: u8, a: &mut M) -> c_int {
    let mut info = -99;
    // SAFETY: A is (ld, n).
    unsafe {
        dpotrf_(
            &ch(uplo),
            &int(a.r),
            a.d.as_mut_ptr(),
            &int(a.ld),
            &mut info,
        )
    };
    info
}

fn potrs(uplo: u8, f: &M, b: &mut M) -> c_int {
    let mut info = -99;
    // SAFETY: A is (ld, n), B (ld, nrhs).
    unsafe {
        dpotrs_(
            &ch(uplo),
            &int(f.r),
            &int(b.c),
            f.d.as_ptr(),
            &int(f.ld),
            b.d.as_mut_ptr(),
            &int(b.ld),
            &mut info,
        )
    };
    info
}

#[test]
fn potrf_known_factor_both_triangles() {
    // A = L Lᵀ with a known L.
    let l = M::from_rows(
        &[
            &[2.0, 0.0, 0.0, 0.0],
            &[1.0, 3.0, 0.0, 0.0],
            &[-1.0, 0.5, 1.5, 0.0],
            &[4.0, -2.0, 1.0, 0.5],
        ],
        4,
    );
    let a0 = l.mul(&l.t());
    let mut a = M::filled(4, 4, 6, 0.0);
    for j in 0..4 {
        for i in 0..4 {
            a.set(i, j, a0.get(i, j));
        }
    }
    a.poison_other_triangle(false, -42.0);
    assert_eq!(potrf(b'L', &mut a), 0);
    let mut got = a.packed();
    got.poison_other_triangle(false, 0.0);
    assert!(got.diff(&l) < 1e-14, "L");
    assert!(
        (0..4).all(|j| (0..j).all(|i| a.get(i, j) == -42.0)),
        "upper triangle untouched"
    );
    assert!(a.padding_intact());
    // 'U': A = Uᵀ U with U = Lᵀ.
    let mut a = M::filled(4, 4, 5, 0.0);
    for j in 0..4 {
        for i in 0..4 {
            a.set(i, j, a0.get(i, j));
        }
    }
    a.poison_other_triangle(true, -42.0);
    assert_eq!(potrf(b'u', &mut a), 0);
    let mut got = a.packed();
    got.poison_other_triangle(true, 0.0);
    assert!(got.diff(&l.t()) < 1e-14, "U");
    assert!(
        (0..4).all(|j| (j + 1..4).all(|i| a.get(i, j) == -42.0)),
        "lower triangle untouched"
    );
}

#[test]
fn potrf_and_potrs_solve_random_spd_systems() {
    let mut rng = Rng(15);
    for n in [1, 3, 4, 7, 30, 70] {
        for uplo in [b'U', b'L'] {
            let a0 = M::spd(n, n + 2, &mut rng);
            let mut f = a0.clone();
            assert_eq!(potrf(uplo, &mut f), 0);
            // L Lᵀ = A (or Uᵀ U).
            let mut t = f.packed();
            t.poison_other_triangle(uplo == b'U', 0.0);
            let recon = if uplo == b'L' {
                t.mul(&t.t())
            } else {
                t.t().mul(&t)
            };
            assert!(recon.diff(&a0.packed()) < 1e-11 * n as f64);
            let x = M::rand(n, 3, n, &mut rng);
            let bp = a0.packed().mul(&x);
            let mut b = M::filled(n, 3, n + 4, 0.0);
            for j in 0..3 {
                for i in 0..n {
                    b.set(i, j, bp.get(i, j));
                }
            }
            assert_eq!(potrs(uplo, &f, &mut b), 0);
            assert!(b.packed().diff(&x) < 1e-10, "solve");
            assert!(b.padding_intact());
        }
    }
}

#[test]
fn potrf_reports_the_first_minor_that_is_not_positive_definite() {
    // The leading 2×2 is positive definite, the 3×3 is not.
    let mut a = M::from_rows(
        &[
            &[4.0, 2.0, 2.0, 0.0],
            &[2.0, 5.0, 3.0, 0.0],
            &[2.0, 3.0, 2.0, 0.0],
            &[0.0, 0.0, 0.0, 1.0],
        ],
        4,
    );
    assert_eq!(potrf(b'L', &mut a), 3);
    let mut a = M::from_rows(
        &[
            &[4.0, 2.0, 2.0, 0.0],
            &[2.0, 5.0, 3.0, 0.0],
            &[2.0, 3.0, 2.0, 0.0],
            &[0.0, 0.0, 0.0, 1.0],
        ],
        4,
    );
    assert_eq!(potrf(b'U', &mut a), 3);
    let mut a = M::from_rows(&[&[-1.0, 0.0], &[0.0, 1.0]], 2);
    assert_eq!(potrf(b'L', &mut a), 1);
    let mut a = M::from_rows(&[&[1.0, 0.0], &[0.0, 0.0]], 2);
    assert_eq!(potrf(b'L', &mut a), 2);
    // A NaN pivot is not positive.
    let mut rng = Rng(16);
    let mut a = M::spd(5, 5, &mut rng);
    a.set(3, 3, f64::NAN);
    assert_eq!(potrf(b'L', &mut a), 4);
    // Bad arguments.
    let mut a = M::spd(3, 3, &mut rng);
    assert_eq!(potrf(b'X', &mut a), -1);
    let mut short = M { ld: 2, ..a.clone() };
    assert_eq!(potrf(b'L', &mut short), -4);
    let mut b = M::zeros(3, 1);
    assert_eq!(potrs(b'Q', &a, &mut b), -1);
    let mut b2 = M {
        ld: 2,
        ..M::zeros(3, 1)
    };
    assert_eq!(potrs(b'L', &a, &mut b2), -7);
    let mut info = 0;
    // SAFETY: a negative n is refused before any array is read.
    unsafe { dpotrf_(&ch(b'L'), &-2, a.d.as_mut_ptr(), &3, &mut info) };
    assert_eq!(info, -2);
    // A null A with n > 0.
    // SAFETY: a null array is refused, not dereferenced.
    unsafe { dpotrf_(&ch(b'L'), &3, std::ptr::null_mut(), &3, &mut info) };
    assert_eq!(info, -3);
}

/// `?gesdd` (`dd = true`) or `?gesvd` with a workspace query first. Returns
/// `(info, s, u, vt, a after)`.
fn svd(
    dd: bool,
    jobu: u8,
    jobvt: u8,
    a: &M,
    ldu: usize,
    ldvt: usize,
) -> (c_int, Vec<f64>, M, M, M) {
    let (m, n) = (a.r, a.c);
    let mn = m.min(n);
    let ucols = if jobu == b'A' { m } else { mn };
    let vrows = if jobvt == b'A' { n } else { mn };
    let mut a = a.clone();
    let mut s = vec![f64::NAN; mn];
    let mut u = M::filled(m, ucols, ldu, f64::NAN);
    let mut vt = M::filled(vrows, n, ldvt, f64::NAN);
    let mut work = vec![0.0];
    let mut iwork = vec![0; 8 * mn.max(1)];
    let mut info = -99;
    for pass in 0..2 {
        let lwork: c_int = if pass == 0 { -1 } else { work[0] as c_int };
        if pass == 1 {
            work.resize(lwork as usize, 0.0);
        }
        // SAFETY: every array has the dimensions LAPACK documents for these arguments.
        unsafe {
            if dd {
                dgesdd_(
                    &ch(jobu),
                    &int(m),
                    &int(n),
                    a.d.as_mut_ptr(),
                    &int(a.ld),
                    s.as_mut_ptr(),
                    u.d.as_mut_ptr(),
                    &int(ldu),
                    vt.d.as_mut_ptr(),
                    &int(ldvt),
                    work.as_mut_ptr(),
                    &lwork,
                    iwork.as_mut_ptr(),
                    &mut info,
                )
            } else {
                dgesvd_(
                    &ch(jobu),
                    &ch(jobvt),
                    &int(m),
                    &int(n),
                    a.d.as_mut_ptr(),
                    &int(a.ld),
                    s.as_mut_ptr(),
                    u.d.as_mut_ptr(),
                    &int(ldu),
                    vt.d.as_mut_ptr(),
                    &int(ldvt),
                    work.as_mut_ptr(),
                    &lwork,
                    &mut info,
                )
            }
        };
        if info != 0 {
            break;
        }
    }
    (info, s, u, vt, a)
}

fn check_svd(a: &M, s: &[f64], u: &M, vt: &M) {
    let mn = s.len();
    assert!(
        s.windows(2).all(|p| p[0] >= p[1]) && s.iter().all(|&v| v >= 0.0),
        "{s:?}"
    );
    // Only the first mn columns of U and rows of Vᵀ enter A.
    let mut us = M::zeros(a.r, mn);
    let mut v = M::zeros(mn, a.c);
    for k in 0..mn {
        for i in 0..a.r {
            us.set(i, k, u.get(i, k) * s[k]);
        }
        for j in 0..a.c {
            v.set(k, j, vt.get(k, j));
        }
    }
    let tol = 1e-12 * (a.r + a.c) as f64;
    assert!(us.mul(&v).diff(&a.packed()) < tol, "U S Vᵀ = A");
    let up = u.packed();
    assert!(up.t().mul(&up).diff(&M::eye(u.c)) < tol, "UᵀU = I");
    let vp = vt.packed();
    assert!(vp.mul(&vp.t()).diff(&M::eye(vt.r)) < tol, "Vᵀ V = I");
}

#[test]
fn gesdd_and_gesvd_reconstruct_every_shape() {
    let mut rng = Rng(17);
    // A known one: singular values 3 and 2.
    let a = M::from_rows(&[&[2.0, 0.0], &[0.0, -3.0]], 2);
    let (info, s, ..) = svd(true, b'N', b'N', &a, 1, 1);
    assert_eq!(info, 0);
    assert!((s[0] - 3.0).abs() < 1e-15 && (s[1] - 2.0).abs() < 1e-15);
    for &(m, n) in &[
        (2, 2),
        (4, 4),
        (2, 4),
        (4, 2),
        (6, 6),
        (30, 30),
        (30, 7),
        (7, 30),
        (1, 5),
    ] {
        let a = M::rand(m, n, m + 3, &mut rng);
        let mn = m.min(n);
        for dd in [true, false] {
            for job in [b'S', b'A'] {
                let (info, s, u, vt, after) = svd(dd, job, job, &a, m + 1, n + 2);
                assert_eq!(info, 0);
                check_svd(&a, &s, &u, &vt);
                assert!(u.padding_intact() && vt.padding_intact());
                assert_eq!(after, a, "A is read, not written");
            }
            // Values only: the same values.
            let (info, s0, ..) = svd(dd, b'N', b'N', &a, 1, 1);
            let (_, s1, ..) = svd(dd, b'S', b'S', &a, m, mn);
            assert_eq!(info, 0);
            for (x, y) in s0.iter().zip(&s1) {
                assert!((x - y).abs() < 1e-13 * (1.0 + y));
            }
        }
        // 'O': one factor over A.
        let (info, s, u, vt, after) = svd(true, b'O', b'O', &a, m, n);
        assert_eq!(info, 0);
        if m >= n {
            let over = M {
                r: m,
                c: n,
                ..after.clone()
            };
            check_svd(&a, &s, &over, &vt);
        } else {
            let over = M {
                r: m,
                c: n,
                ..after.clone()
            };
            check_svd(&a, &s, &u, &over);
        }
        let (info, s, _, vt, after) = svd(false, b'O', b'S', &a, 1, mn);
        assert_eq!(info, 0);
        let over = M {
            r: m,
            c: mn,
            ..after.clone()
        };
        check_svd(&a, &s, &over, &vt);
        let (info, s, u, _, after) = svd(false, b'S', b'O', &a, m, 1);
        assert_eq!(info, 0);
        let over = M {
            r: mn,
            c: n,
            ..after.clone()
        };
        check_svd(&a, &s, &u, &over);
    }
}

#[test]
fn svd_arguments_workspaces_and_non_finite_input() {
    let mut rng = Rng(18);
    let a = M::rand(4, 3, 4, &mut rng);
    assert_eq!(svd(true, b'X', b'X', &a, 4, 3).0, -1);
    assert_eq!(svd(true, b'S', b'S', &a, 3, 3).0, -8);
    assert_eq!(svd(true, b'S', b'S', &a, 4, 2).0, -10);
    assert_eq!(svd(false, b'X', b'S', &a, 4, 3).0, -1);
    assert_eq!(svd(false, b'S', b'X', &a, 4, 3).0, -2);
    assert_eq!(svd(false, b'O', b'O', &a, 4, 3).0, -2);
    assert_eq!(svd(false, b'A', b'S', &a, 3, 3).0, -9);
    assert_eq!(svd(false, b'S', b'A', &a, 4, 2).0, -11);
    // The query's answers are LAPACK's documented minima; one less is refused.
    for (dd, job, want) in [
        (true, b'S', 4 * 9 + 21),
        (true, b'N', 9 + 21),
        (true, b'A', 4 * 9 + 18 + 4),
        (false, b'S', 15),
    ] {
        let mut a = a.clone();
        let (mut s, mut u, mut vt) = (vec![0.0; 3], vec![0.0; 16], vec![0.0; 9]);
        let mut work = vec![0.0; want as usize];
        let mut iwork = vec![0; 24];
        let mut info = 0;
        for lwork in [-1, want - 1, want] {
            // SAFETY: the arrays have the dimensions the arguments imply.
            unsafe {
                if dd {
                    dgesdd_(
                        &ch(job),
                        &4,
                        &3,
                        a.d.as_mut_ptr(),
                        &4,
                        s.as_mut_ptr(),
                        u.as_mut_ptr(),
                        &4,
                        vt.as_mut_ptr(),
                        &3,
                        work.as_mut_ptr(),
                        &lwork,
                        iwork.as_mut_ptr(),
                        &mut info,
                    )
                } else {
                    dgesvd_(
                        &ch(job),
                        &ch(job),
                        &4,
                        &3,
                        a.d.as_mut_ptr(),
                        &4,
                        s.as_mut_ptr(),
                        u.as_mut_ptr(),
                        &4,
                        vt.as_mut_ptr(),
                        &3,
                        work.as_mut_ptr(),
                        &lwork,
                        &mut info,
                    )
                }
            };
            match lwork {
                -1 => assert_eq!((info, work[0]), (0, f64::from(want))),
                l if l < want => assert_eq!(info, if dd { -12 } else { -13 }),
                _ => assert_eq!(info, 0),
            }
        }
    }
    // NaN in, NaN out, no failure.
    let mut b = a.clone();
    b.set(1, 1, f64::NAN);
    let (info, s, u, vt, _) = svd(true, b'S', b'S', &b, 4, 3);
    assert_eq!(info, 0);
    assert!(s
        .iter()
        .chain(&u.packed().d)
        .chain(&vt.packed().d)
        .all(|v| v.is_nan()));
    // Empty.
    let (info, ..) = svd(true, b'S', b'S', &M::zeros(0, 3), 1, 1);
    assert_eq!(info, 0);
}

fn gesv(a: &mut M, ipiv: &mut [c_int], b: &mut M) -> c_int {
    let mut info = -99;
    // SAFETY: A (ld, n), IPIV (n), B (ld, nrhs).
    unsafe {
        dgesv_(
            &int(a.r),
            &int(b.c),
            a.d.as_mut_ptr(),
            &int(a.ld),
            ipiv.as_mut_ptr(),
            b.d.as_mut_ptr(),
            &int(b.ld),
            &mut info,
        )
    };
    info
}

#[test]
fn gesv_clarabel_system_and_random_residuals() {
    // Clarabel's own test (lu.rs): an exact solution.
    let mut a = M::from_rows(&[&[3.0, 2.0, 4.0], &[2.0, 0.0, 2.0], &[4.0, 2.0, 3.0]], 3);
    let mut b = M::from_rows(&[&[-5.0, 13.0], &[-2.0, 4.0], &[-2.0, 9.0]], 3);
    let mut ipiv = vec![0; 3];
    assert_eq!(gesv(&mut a, &mut ipiv, &mut b), 0);
    let x = M::from_rows(&[&[1.0, -1.0], &[0.0, 2.0], &[-2.0, 3.0]], 3);
    assert!(b.diff(&x) < 1e-14, "{b:?}");
    let mut rng = Rng(19);
    for n in [1, 2, 5, 8, 30, 80] {
        let a0 = M::rand(n, n, n + 2, &mut rng);
        let x = M::rand(n, 2, n, &mut rng);
        let bp = a0.packed().mul(&x);
        let mut b = M::filled(n, 2, n + 1, 0.0);
        for j in 0..2 {
            for i in 0..n {
                b.set(i, j, bp.get(i, j));
            }
        }
        let mut a = a0.clone();
        let mut ipiv = vec![0; n];
        assert_eq!(gesv(&mut a, &mut ipiv, &mut b), 0);
        assert!(b.packed().diff(&x) < 1e-9, "solve n = {n}");
        assert!(a.padding_intact() && b.padding_intact());
        // ipiv and the factors: applying the interchanges to A gives L U.
        let mut pa = a0.packed();
        for (i, &p) in ipiv.iter().enumerate() {
            let p = (p - 1) as usize;
            assert!(p >= i && p < n);
            for j in 0..n {
                let t = pa.get(i, j);
                pa.set(i, j, pa.get(p, j));
                pa.set(p, j, t);
            }
        }
        let (mut l, mut u) = (M::eye(n), M::zeros(n, n));
        for j in 0..n {
            for i in 0..n {
                if i > j {
                    l.set(i, j, a.get(i, j));
                } else {
                    u.set(i, j, a.get(i, j));
                }
            }
        }
        assert!(l.mul(&u).diff(&pa) < 1e-12 * n as f64, "P A = L U");
        // Partial pivoting: |L| ≤ 1.
        assert!((0..n).all(|j| (j + 1..n).all(|i| l.get(i, j).abs() <= 1.0)));
    }
}

#[test]
fn gesv_singular_and_bad_arguments() {
    // Column 2 = 2 × column 1: U(2, 2) = 0 exactly.
    let mut a = M::from_rows(&[&[1.0, 2.0, 0.0], &[2.0, 4.0, 1.0], &[4.0, 8.0, 3.0]], 3);
    let mut b = M::from_rows(&[&[1.0], &[2.0], &[3.0]], 3);
    let b0 = b.clone();
    let mut ipiv = vec![0; 3];
    assert_eq!(gesv(&mut a, &mut ipiv, &mut b), 2);
    assert_eq!(b, b0, "B is not solved");
    let mut a = M::zeros(3, 3);
    assert_eq!(gesv(&mut a, &mut ipiv, &mut b), 1);
    let mut a = M {
        ld: 2,
        ..M::zeros(3, 3)
    };
    assert_eq!(gesv(&mut a, &mut ipiv, &mut b), -4);
    let mut a = M::eye(3);
    let mut b2 = M { ld: 2, ..b.clone() };
    assert_eq!(gesv(&mut a, &mut ipiv, &mut b2), -7);
    let mut info = 0;
    // SAFETY: a negative n is refused before any array is read.
    unsafe {
        dgesv_(
            &-1,
            &1,
            a.d.as_mut_ptr(),
            &3,
            ipiv.as_mut_ptr(),
            b.d.as_mut_ptr(),
            &3,
            &mut info,
        )
    };
    assert_eq!(info, -1);
}

#[test]
fn single_precision_lapack_routines() {
    let mut rng = Rng(20);
    let n = 5usize;
    let a = M::spd(n, n, &mut rng);
    let a32: Vec<f32> = a.d.iter().map(|&v| v as f32).collect();
    let ni = int(n);
    let mut info = -99;
    // syevr: the eigenvalues of the SPD matrix, compared with f64's.
    let e = syevr(b'N', b'A', b'U', &a, 0.0, 0.0, 0, 0, 1);
    let mut w = vec![0.0f32; n];
    let mut z = vec![0.0f32; n * n];
    let mut isuppz = vec![0; 2 * n];
    let mut work = vec![0.0f32; 26 * n];
    let mut iwork = vec![0; 10 * n];
    let mut m = 0;
    let mut ac = a32.clone();
    // SAFETY: every array has the dimensions LAPACK documents for these arguments.
    unsafe {
        ssyevr_(
            &ch(b'V'),
            &ch(b'A'),
            &ch(b'U'),
            &ni,
            ac.as_mut_ptr(),
            &ni,
            &0.0,
            &0.0,
            &0,
            &0,
            &0.0,
            &mut m,
            w.as_mut_ptr(),
            z.as_mut_ptr(),
            &ni,
            isuppz.as_mut_ptr(),
            work.as_mut_ptr(),
            &int(26 * n),
            iwork.as_mut_ptr(),
            &int(10 * n),
            &mut info,
        )
    };
    assert_eq!((info, m), (0, ni));
    for (x, y) in w.iter().zip(&e.w) {
        assert!((f64::from(*x) - y).abs() < 1e-4 * y.abs());
    }
    // potrf + potrs.
    let mut f = a32.clone();
    // SAFETY: as above.
    unsafe { spotrf_(&ch(b'L'), &ni, f.as_mut_ptr(), &ni, &mut info) };
    assert_eq!(info, 0);
    let mut b: Vec<f32> = (0..n).map(|i| i as f32).collect();
    let b0 = b.clone();
    // SAFETY: as above.
    unsafe {
        spotrs_(
            &ch(b'L'),
            &ni,
            &1,
            f.as_ptr(),
            &ni,
            b.as_mut_ptr(),
            &ni,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    for i in 0..n {
        let r: f64 = (0..n).map(|j| a.get(i, j) * f64::from(b[j])).sum::<f64>() - f64::from(b0[i]);
        assert!(r.abs() < 1e-4);
    }
    // gesv.
    let mut lu = a32.clone();
    let mut ipiv = vec![0; n];
    let mut b = b0.clone();
    // SAFETY: as above.
    unsafe {
        sgesv_(
            &ni,
            &1,
            lu.as_mut_ptr(),
            &ni,
            ipiv.as_mut_ptr(),
            b.as_mut_ptr(),
            &ni,
            &mut info,
        )
    };
    assert_eq!(info, 0);
    for i in 0..n {
        let r: f64 = (0..n).map(|j| a.get(i, j) * f64::from(b[j])).sum::<f64>() - f64::from(b0[i]);
        assert!(r.abs() < 1e-4);
    }
    // gesdd and gesvd: the eigenvalues of an SPD matrix are its singular values.
    for dd in [true, false] {
        let mut ac = a32.clone();
        let mut s = vec![0.0f32; n];
        let mut u = vec![0.0f32; n * n];
        let mut vt = vec![0.0f32; n * n];
        let mut work = vec![0.0f32; 4 * n * n + 7 * n];
        let mut iwork = vec![0; 8 * n];
        let lwork = int(work.len());
        // SAFETY: as above.
        unsafe {
            if dd {
                sgesdd_(
                    &ch(b'S'),
                    &ni,
                    &ni,
                    ac.as_mut_ptr(),
                    &ni,
                    s.as_mut_ptr(),
                    u.as_mut_ptr(),
                    &ni,
                    vt.as_mut_ptr(),
                    &ni,
                    work.as_mut_ptr(),
                    &lwork,
                    iwork.as_mut_ptr(),
                    &mut info,
                )
            } else {
                sgesvd_(
                    &ch(b'S'),
                    &ch(b'S'),
                    &ni,
                    &ni,
                    ac.as_mut_ptr(),
                    &ni,
                    s.as_mut_ptr(),
                    u.as_mut_ptr(),
                    &ni,
                    vt.as_mut_ptr(),
                    &ni,
                    work.as_mut_ptr(),
                    &lwork,
                    &mut info,
                )
            }
        };
        assert_eq!(info, 0);
        for (x, y) in s.iter().zip(e.w.iter().rev()) {
            assert!((f64::from(*x) - y).abs() < 1e-4 * y.abs());
        }
    }
}
