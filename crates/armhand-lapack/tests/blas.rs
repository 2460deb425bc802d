//! The BLAS routines through their exported symbols, against naive loops: every `trans` and
//! `uplo`, leading dimensions larger than the row count (padding untouched), alpha/beta
//! including `beta = 0` with NaN in the output on entry, invalid arguments.
// Matrix tests index rows and columns by number: clearer than iterator chains here.
#![allow(clippy::needless_range_loop)]

mod common;

use armhand_lapack::*;
use common::*;
use std::os::raw::c_int;

#[allow(clippy::too_many_arguments)]
fn gemm(
    ta: u8,
    tb: u8,
    m: usize,
    n: usize,
    k: usize,
    alpha: f64,
    a: &M,
    b: &M,
    beta: f64,
    c: &mut M,
) {
    // SAFETY: the arrays have the dimensions the arguments imply (checked by the caller's test).
    unsafe {
        dgemm_(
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
        )
    }
}

fn op(t: u8, a: &M) -> M {
    if t == b'N' || t == b'n' {
        a.packed()
    } else {
        a.t()
    }
}

/// `alpha·x + beta·c` with BLAS's rule that `beta = 0` ignores `c`.
fn combine(alpha: f64, x: f64, beta: f64, c: f64) -> f64 {
    if beta == 0.0 {
        alpha * x
    } else {
        alpha * x + beta * c
    }
}

#[test]
fn gemm_matches_naive_loops_for_every_transpose_and_scaling() {
    let mut rng = Rng(1);
    for &(m, n, k) in &[(3, 4, 5), (7, 6, 30), (30, 30, 30), (1, 1, 1), (5, 2, 1)] {
        for ta in [b'N', b'T', b'C', b'n', b't'] {
            for tb in [b'N', b'T', b'c'] {
                for &(alpha, beta) in &[(1.0, 0.0), (2.5, -0.5), (-1.0, 1.0), (0.3, 0.0)] {
                    let (ra, ca) = if ta == b'N' || ta == b'n' {
                        (m, k)
                    } else {
                        (k, m)
                    };
                    let (rb, cb) = if tb == b'N' { (k, n) } else { (n, k) };
                    let a = M::rand(ra, ca, ra + 3, &mut rng);
                    let b = M::rand(rb, cb, rb + 1, &mut rng);
                    let mut c = M::rand(m, n, m + 2, &mut rng);
                    if beta == 0.0 {
                        c = M::filled(m, n, m + 2, f64::NAN);
                    }
                    let c0 = c.clone();
                    gemm(ta, tb, m, n, k, alpha, &a, &b, beta, &mut c);
                    let p = op(ta, &a).mul(&op(tb, &b));
                    for j in 0..n {
                        for i in 0..m {
                            let want = combine(alpha, p.get(i, j), beta, c0.get(i, j));
                            let got = c.get(i, j);
                            assert!(
                                (got - want).abs() <= 1e-13 * (1.0 + want.abs()),
                                "gemm {} {} {m}x{n}x{k}: {got} vs {want}",
                                ta as char,
                                tb as char
                            );
                        }
                    }
                    assert!(c.padding_intact());
                }
            }
        }
    }
}

#[test]
fn gemm_clarabel_values() {
    // Clarabel's own test of its `mul` (gemm.rs).
    let a = M {
        r: 2,
        c: 3,
        ld: 2,
        d: vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0],
    };
    let b = M {
        r: 3,
        c: 4,
        ld: 3,
        d: vec![
            1.0, 5.0, 9.0, 2.0, 6.0, 10.0, 3.0, 7.0, 11.0, 4.0, 8.0, 12.0,
        ],
    };
    let mut c = M {
        r: 2,
        c: 4,
        ld: 2,
        d: vec![2.0, 7.0, 6.0, 2.0, 0.0, 7.0, 4.0, 2.0],
    };
    gemm(b'N', b'N', 2, 4, 3, 1.0, &a, &b, 1.0, &mut c);
    assert_eq!(c.d, vec![40.0, 90.0, 50.0, 100.0, 50.0, 120.0, 60.0, 130.0]);
    let mut c = M::zeros(4, 2);
    gemm(b'T', b'T', 4, 2, 3, 1.0, &b, &a, 0.0, &mut c);
    assert_eq!(c.d, vec![38.0, 44.0, 50.0, 56.0, 83.0, 98.0, 113.0, 128.0]);
}

#[test]
fn gemm_alpha_zero_reads_neither_a_nor_b_and_k_zero_scales_c() {
    let a = M::filled(3, 2, 3, f64::NAN);
    let b = M::filled(2, 4, 2, f64::NAN);
    let mut c = M::filled(3, 4, 5, 2.0);
    gemm(b'N', b'N', 3, 4, 2, 0.0, &a, &b, 3.0, &mut c);
    assert!(c.diff(&M::filled(3, 4, 3, 6.0)) == 0.0 && c.padding_intact());
    let mut c = M::filled(3, 4, 3, f64::NAN);
    gemm(b'N', b'N', 3, 4, 2, 0.0, &a, &b, 0.0, &mut c);
    assert!(c.diff(&M::zeros(3, 4)) == 0.0);
    // k = 0: C ← beta·C.
    let mut c = M::filled(3, 4, 3, 2.0);
    gemm(b'N', b'N', 3, 4, 0, 1.0, &a, &b, -1.0, &mut c);
    assert!(c.diff(&M::filled(3, 4, 3, -2.0)) == 0.0);
}

#[test]
fn gemm_invalid_arguments_leave_c_untouched() {
    let mut rng = Rng(2);
    let a = M::rand(3, 3, 3, &mut rng);
    let b = M::rand(3, 3, 3, &mut rng);
    let c0 = M::rand(3, 3, 3, &mut rng);
    let cases: [(u8, u8, usize, usize); 4] = [
        (b'X', b'N', 3, 3),
        (b'N', b'?', 3, 3),
        (b'N', b'N', 2, 3),
        (b'N', b'N', 3, 2),
    ];
    for (ta, tb, lda, ldc) in cases {
        let a = M {
            ld: lda,
            ..a.clone()
        };
        let mut c = M {
            ld: ldc,
            ..c0.clone()
        };
        gemm(ta, tb, 3, 3, 3, 1.0, &a, &b, 0.0, &mut c);
        assert_eq!(c.d, c0.d);
    }
    // A negative dimension.
    let mut c = c0.clone();
    // SAFETY: the call is refused before any array is read.
    unsafe {
        dgemm_(
            &ch(b'N'),
            &ch(b'N'),
            &-1,
            &3,
            &3,
            &1.0,
            a.d.as_ptr(),
            &3,
            b.d.as_ptr(),
            &3,
            &0.0,
            c.d.as_mut_ptr(),
            &3,
        )
    };
    assert_eq!(c.d, c0.d);
    // Null arrays are refused, not dereferenced.
    // SAFETY: as above.
    unsafe {
        dgemm_(
            &ch(b'N'),
            &ch(b'N'),
            &3,
            &3,
            &3,
            &1.0,
            std::ptr::null(),
            &3,
            b.d.as_ptr(),
            &3,
            &0.0,
            c.d.as_mut_ptr(),
            &3,
        )
    };
    assert_eq!(c.d, c0.d);
}

/// A strided vector: element `i` of `v` at `at(i)`, the rest PAD.
fn strided(v: &[f64], inc: c_int) -> Vec<f64> {
    let len = v.len();
    let step = inc.unsigned_abs() as usize;
    let mut out = vec![PAD; 1 + (len - 1) * step];
    for (i, &x) in v.iter().enumerate() {
        let p = if inc > 0 {
            i * step
        } else {
            (len - 1 - i) * step
        };
        out[p] = x;
    }
    out
}

fn unstrided(s: &[f64], len: usize, inc: c_int) -> Vec<f64> {
    let step = inc.unsigned_abs() as usize;
    (0..len)
        .map(|i| {
            s[if inc > 0 {
                i * step
            } else {
                (len - 1 - i) * step
            }]
        })
        .collect()
}

#[test]
fn gemv_matches_naive_loops_with_strides() {
    let mut rng = Rng(3);
    for &(m, n) in &[(5, 3), (3, 5), (30, 30), (1, 7)] {
        for t in [b'N', b'T', b'C'] {
            for incx in [1, 2, -1, -3] {
                for incy in [1, 3, -2] {
                    for &(alpha, beta) in &[(1.0, 0.0), (-2.0, 0.5), (0.0, 2.0)] {
                        let a = M::rand(m, n, m + 2, &mut rng);
                        let (lx, ly) = if t == b'N' { (n, m) } else { (m, n) };
                        let x: Vec<f64> = (0..lx).map(|_| rng.next()).collect();
                        let y0: Vec<f64> = if beta == 0.0 {
                            vec![f64::NAN; ly]
                        } else {
                            (0..ly).map(|_| rng.next()).collect()
                        };
                        let xs = strided(&x, incx);
                        let mut ys = strided(&y0, incy);
                        // SAFETY: the arrays have the dimensions the arguments imply.
                        unsafe {
                            dgemv_(
                                &ch(t),
                                &int(m),
                                &int(n),
                                &alpha,
                                a.d.as_ptr(),
                                &int(a.ld),
                                xs.as_ptr(),
                                &incx,
                                &beta,
                                ys.as_mut_ptr(),
                                &incy,
                            )
                        };
                        let opa = op(t, &a);
                        let got = unstrided(&ys, ly, incy);
                        for i in 0..ly {
                            let s: f64 = (0..lx).map(|l| opa.get(i, l) * x[l]).sum();
                            let want = combine(alpha, s, beta, y0[i]);
                            assert!((got[i] - want).abs() <= 1e-13 * (1.0 + want.abs()));
                        }
                        // The gaps between strided entries are untouched.
                        let untouched = ys
                            .iter()
                            .enumerate()
                            .filter(|(p, _)| p % incy.unsigned_abs() as usize != 0)
                            .all(|(_, &v)| v == PAD);
                        assert!(untouched && a.padding_intact());
                    }
                }
            }
        }
    }
    // Clarabel's own test (gemv.rs).
    let a = M::from_rows(&[&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]], 2);
    let x = [1.0, 2.0, 3.0];
    let mut y = [-1.0, -2.0];
    // SAFETY: as above.
    unsafe {
        dgemv_(
            &ch(b'N'),
            &2,
            &3,
            &2.0,
            a.d.as_ptr(),
            &2,
            x.as_ptr(),
            &1,
            &3.0,
            y.as_mut_ptr(),
            &1,
        )
    };
    assert_eq!(y, [25.0, 58.0]);
    // incx = 0 is refused.
    let mut y = [1.0, 1.0];
    // SAFETY: refused before any array is read.
    unsafe {
        dgemv_(
            &ch(b'N'),
            &2,
            &3,
            &2.0,
            a.d.as_ptr(),
            &2,
            x.as_ptr(),
            &0,
            &0.0,
            y.as_mut_ptr(),
            &1,
        )
    };
    assert_eq!(y, [1.0, 1.0]);
}

#[test]
fn symv_reads_one_triangle_only() {
    let mut rng = Rng(4);
    for n in [1, 4, 13, 30] {
        for uplo in [b'U', b'L', b'u', b'l'] {
            for (incx, incy) in [(1, 1), (2, -1), (-2, 3)] {
                for &(alpha, beta) in &[(1.0, 0.0), (0.7, -1.5), (0.0, 0.5)] {
                    let full = M::sym(n, n + 1, &mut rng);
                    let mut a = full.clone();
                    a.poison_other_triangle(uplo.eq_ignore_ascii_case(&b'U'), f64::NAN);
                    let x: Vec<f64> = (0..n).map(|_| rng.next()).collect();
                    let y0: Vec<f64> = if beta == 0.0 {
                        vec![f64::NAN; n]
                    } else {
                        (0..n).map(|_| rng.next()).collect()
                    };
                    let xs = strided(&x, incx);
                    let mut ys = strided(&y0, incy);
                    // SAFETY: the arrays have the dimensions the arguments imply.
                    unsafe {
                        dsymv_(
                            &ch(uplo),
                            &int(n),
                            &alpha,
                            a.d.as_ptr(),
                            &int(a.ld),
                            xs.as_ptr(),
                            &incx,
                            &beta,
                            ys.as_mut_ptr(),
                            &incy,
                        )
                    };
                    let got = unstrided(&ys, n, incy);
                    for i in 0..n {
                        let s: f64 = (0..n).map(|l| full.get(i, l) * x[l]).sum();
                        let want = combine(alpha, s, beta, y0[i]);
                        assert!(
                            (got[i] - want).abs() <= 1e-13 * (1.0 + want.abs()),
                            "{got:?}"
                        );
                    }
                }
            }
        }
    }
    // Clarabel's own test (symv.rs).
    let a = M::from_rows(&[&[1.0, 2.0, 4.0], &[0.0, 3.0, 5.0], &[0.0, 0.0, 6.0]], 3);
    let x = [1.0, -2.0, 3.0];
    let mut y = [-4.0, -1.0, 3.0];
    // SAFETY: as above.
    unsafe {
        dsymv_(
            &ch(b'U'),
            &3,
            &2.0,
            a.d.as_ptr(),
            &3,
            x.as_ptr(),
            &1,
            &3.0,
            y.as_mut_ptr(),
            &1,
        )
    };
    assert_eq!(y, [6.0, 19.0, 33.0]);
}

/// The `uplo` triangle of `C` against `want`, the other triangle and the padding unchanged
/// from `c0`.
fn check_triangle(uplo: u8, c: &M, c0: &M, want: impl Fn(usize, usize) -> f64) {
    let upper = uplo.eq_ignore_ascii_case(&b'U');
    for j in 0..c.c {
        for i in 0..c.r {
            if (upper && i <= j) || (!upper && i >= j) {
                let w = want(i, j);
                assert!(
                    (c.get(i, j) - w).abs() <= 1e-13 * (1.0 + w.abs()),
                    "{i},{j}: {} vs {w}",
                    c.get(i, j)
                );
            } else {
                assert_eq!(
                    c.get(i, j).to_bits(),
                    c0.get(i, j).to_bits(),
                    "other triangle touched"
                );
            }
        }
    }
    assert!(c.padding_intact());
}

#[test]
fn syrk_matches_naive_loops_on_its_triangle() {
    let mut rng = Rng(5);
    for &(n, k) in &[(1, 1), (4, 3), (6, 30), (30, 6), (30, 30)] {
        for uplo in [b'U', b'L'] {
            for t in [b'N', b'T', b'C'] {
                for &(alpha, beta) in &[(1.0, 0.0), (-0.5, 2.0), (0.0, 0.5), (1.0, 1.0)] {
                    let (ra, ca) = if t == b'N' { (n, k) } else { (k, n) };
                    let a = M::rand(ra, ca, ra + 2, &mut rng);
                    let mut c = if beta == 0.0 {
                        M::filled(n, n, n + 1, f64::NAN)
                    } else {
                        M::rand(n, n, n + 1, &mut rng)
                    };
                    // The other triangle holds a marker that must survive.
                    c.poison_other_triangle(uplo == b'U', -42.0);
                    let c0 = c.clone();
                    // SAFETY: the arrays have the dimensions the arguments imply.
                    unsafe {
                        dsyrk_(
                            &ch(uplo),
                            &ch(t),
                            &int(n),
                            &int(k),
                            &alpha,
                            a.d.as_ptr(),
                            &int(a.ld),
                            &beta,
                            c.d.as_mut_ptr(),
                            &int(c.ld),
                        )
                    };
                    let oa = op(t, &a);
                    let p = oa.mul(&oa.t());
                    check_triangle(uplo, &c, &c0, |i, j| {
                        combine(alpha, p.get(i, j), beta, c0.get(i, j))
                    });
                }
            }
        }
    }
    // Clarabel's own test (syrk.rs).
    let a = M::from_rows(&[&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]], 2);
    let mut c = M::zeros(2, 2);
    // SAFETY: as above.
    unsafe {
        dsyrk_(
            &ch(b'U'),
            &ch(b'N'),
            &2,
            &3,
            &1.0,
            a.d.as_ptr(),
            &2,
            &0.0,
            c.d.as_mut_ptr(),
            &2,
        )
    };
    assert_eq!(c.d, vec![14.0, 0.0, 32.0, 77.0]);
    let mut c = M::filled(3, 3, 3, 1.0);
    // SAFETY: as above.
    unsafe {
        dsyrk_(
            &ch(b'U'),
            &ch(b'T'),
            &3,
            &2,
            &2.0,
            a.d.as_ptr(),
            &2,
            &1.0,
            c.d.as_mut_ptr(),
            &3,
        )
    };
    assert_eq!(c.d, vec![35.0, 1.0, 1.0, 45.0, 59.0, 1.0, 55.0, 73.0, 91.0]);
}

#[test]
fn syr2k_matches_naive_loops_on_its_triangle() {
    let mut rng = Rng(6);
    for &(n, k) in &[(1, 1), (4, 3), (6, 30), (30, 6), (30, 30)] {
        for uplo in [b'U', b'L'] {
            for t in [b'N', b'T'] {
                for &(alpha, beta) in &[(1.0, 0.0), (-0.5, 2.0), (0.0, 0.5), (0.5, 1.0)] {
                    let (ra, ca) = if t == b'N' { (n, k) } else { (k, n) };
                    let a = M::rand(ra, ca, ra + 2, &mut rng);
                    let b = M::rand(ra, ca, ra + 3, &mut rng);
                    let mut c = if beta == 0.0 {
                        M::filled(n, n, n + 1, f64::NAN)
                    } else {
                        M::rand(n, n, n + 1, &mut rng)
                    };
                    c.poison_other_triangle(uplo == b'U', -42.0);
                    let c0 = c.clone();
                    // SAFETY: the arrays have the dimensions the arguments imply.
                    unsafe {
                        dsyr2k_(
                            &ch(uplo),
                            &ch(t),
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
                        )
                    };
                    let (oa, ob) = (op(t, &a), op(t, &b));
                    let p1 = oa.mul(&ob.t());
                    let p2 = ob.mul(&oa.t());
                    check_triangle(uplo, &c, &c0, |i, j| {
                        combine(alpha, p1.get(i, j) + p2.get(i, j), beta, c0.get(i, j))
                    });
                }
            }
        }
    }
    // Clarabel's own test (syr2k.rs).
    let a = M::from_rows(&[&[1.0, -5.0], &[-4.0, 3.0], &[2.0, 6.0]], 3);
    let b = M::from_rows(&[&[4.0, 5.0], &[2.0, -2.0], &[-3.0, -2.0]], 3);
    let mut c = M::eye(3);
    // SAFETY: as above.
    unsafe {
        dsyr2k_(
            &ch(b'U'),
            &ch(b'N'),
            &3,
            &2,
            &2.0,
            a.d.as_ptr(),
            &3,
            b.d.as_ptr(),
            &3,
            &1.0,
            c.d.as_mut_ptr(),
            &3,
        )
    };
    let want = M::from_rows(
        &[
            &[-83.0, 22.0, 90.0],
            &[0.0, -55.0, -4.0],
            &[0.0, 0.0, -71.0],
        ],
        3,
    );
    assert_eq!(c.d, want.d);
}

#[test]
fn single_precision_blas_agrees_with_double() {
    let mut rng = Rng(7);
    let (m, n, k) = (5usize, 4usize, 6usize);
    let a = M::rand(m, k, m, &mut rng);
    let b = M::rand(k, n, k, &mut rng);
    let a32: Vec<f32> = a.d.iter().map(|&v| v as f32).collect();
    let b32: Vec<f32> = b.d.iter().map(|&v| v as f32).collect();
    let mut c32 = vec![f32::NAN; m * n];
    // SAFETY: the arrays have the dimensions the arguments imply.
    unsafe {
        sgemm_(
            &ch(b'N'),
            &ch(b'N'),
            &int(m),
            &int(n),
            &int(k),
            &1.0,
            a32.as_ptr(),
            &int(m),
            b32.as_ptr(),
            &int(k),
            &0.0,
            c32.as_mut_ptr(),
            &int(m),
        )
    };
    let p = a.mul(&b);
    for j in 0..n {
        for i in 0..m {
            assert!((f64::from(c32[j * m + i]) - p.get(i, j)).abs() < 1e-5);
        }
    }
    // One call each of the other single-precision BLAS symbols.
    let x32: Vec<f32> = (0..k).map(|_| rng.next() as f32).collect();
    let mut y32 = vec![0.0f32; m];
    let s = M::sym(k, k, &mut rng);
    let s32: Vec<f32> = s.d.iter().map(|&v| v as f32).collect();
    let mut c2 = vec![0.0f32; k * k];
    let mut c3 = vec![0.0f32; k * k];
    let mut ys = vec![0.0f32; k];
    // SAFETY: as above.
    unsafe {
        sgemv_(
            &ch(b'N'),
            &int(m),
            &int(k),
            &1.0,
            a32.as_ptr(),
            &int(m),
            x32.as_ptr(),
            &1,
            &0.0,
            y32.as_mut_ptr(),
            &1,
        );
        ssymv_(
            &ch(b'L'),
            &int(k),
            &1.0,
            s32.as_ptr(),
            &int(k),
            x32.as_ptr(),
            &1,
            &0.0,
            ys.as_mut_ptr(),
            &1,
        );
        ssyrk_(
            &ch(b'U'),
            &ch(b'T'),
            &int(k),
            &int(m),
            &1.0,
            a32.as_ptr(),
            &int(m),
            &0.0,
            c2.as_mut_ptr(),
            &int(k),
        );
        ssyr2k_(
            &ch(b'L'),
            &ch(b'N'),
            &int(k),
            &int(k),
            &1.0,
            s32.as_ptr(),
            &int(k),
            s32.as_ptr(),
            &int(k),
            &0.0,
            c3.as_mut_ptr(),
            &int(k),
        );
    }
    for (i, &yi) in y32.iter().enumerate().take(m) {
        let want: f64 = (0..k).map(|l| a.get(i, l) * f64::from(x32[l])).sum();
        assert!((f64::from(yi) - want).abs() < 1e-5);
    }
    let ata = a.t().mul(&a);
    let ss = s.mul(&s);
    for j in 0..k {
        let want: f64 = (0..k).map(|l| s.get(j, l) * f64::from(x32[l])).sum();
        assert!((f64::from(ys[j]) - want).abs() < 1e-5);
        for i in 0..=j {
            assert!((f64::from(c2[j * k + i]) - ata.get(i, j)).abs() < 1e-5);
            assert!((f64::from(c3[i * k + j]) - 2.0 * ss.get(j, i)).abs() < 1e-4);
        }
    }
}
