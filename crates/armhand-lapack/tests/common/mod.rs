//! Test helpers: column-major matrices with a leading dimension (padding rows hold a sentinel
//! that no routine may touch), a fixed pseudo-random generator, naive reference products.

#![allow(dead_code)]

use std::os::raw::{c_char, c_int};

/// What padding rows (below `rows`, up to `ld`) hold.
pub const PAD: f64 = 7777.0;

pub fn ch(c: u8) -> c_char {
    c as c_char
}

pub fn int(v: usize) -> c_int {
    c_int::try_from(v).expect("small")
}

/// A fixed linear congruential generator: uniform in [−1, 1).
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct M {
    pub r: usize,
    pub c: usize,
    pub ld: usize,
    pub d: Vec<f64>,
}

impl M {
    pub fn filled(r: usize, c: usize, ld: usize, v: f64) -> Self {
        let mut d = vec![PAD; ld * c.max(1)];
        // `ld < r` is a dummy array (an output the routine must not reference, such as `Z`
        // for `jobz = 'N'`): only its first `ld` rows exist.
        for j in 0..c {
            for i in 0..r.min(ld) {
                d[j * ld + i] = v;
            }
        }
        M { r, c, ld, d }
    }
    pub fn zeros(r: usize, c: usize) -> Self {
        M::filled(r, c, r.max(1), 0.0)
    }
    pub fn rand(r: usize, c: usize, ld: usize, rng: &mut Rng) -> Self {
        let mut m = M::filled(r, c, ld, 0.0);
        for j in 0..c {
            for i in 0..r {
                m.set(i, j, rng.next());
            }
        }
        m
    }
    /// From rows (as written on paper).
    pub fn from_rows(rows: &[&[f64]], ld: usize) -> Self {
        let (r, c) = (rows.len(), rows[0].len());
        let mut m = M::filled(r, c, ld, 0.0);
        for (i, row) in rows.iter().enumerate() {
            for (j, &v) in row.iter().enumerate() {
                m.set(i, j, v);
            }
        }
        m
    }
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.d[j * self.ld + i]
    }
    pub fn set(&mut self, i: usize, j: usize, v: f64) {
        self.d[j * self.ld + i] = v;
    }
    pub fn t(&self) -> M {
        let mut o = M::zeros(self.c, self.r);
        for j in 0..self.c {
            for i in 0..self.r {
                o.set(j, i, self.get(i, j));
            }
        }
        o
    }
    pub fn mul(&self, b: &M) -> M {
        assert_eq!(self.c, b.r);
        let mut o = M::zeros(self.r, b.c);
        for i in 0..self.r {
            for j in 0..b.c {
                let mut s = 0.0;
                for l in 0..self.c {
                    s += self.get(i, l) * b.get(l, j);
                }
                o.set(i, j, s);
            }
        }
        o
    }
    pub fn eye(n: usize) -> M {
        let mut o = M::zeros(n, n);
        for i in 0..n {
            o.set(i, i, 1.0);
        }
        o
    }
    /// A symmetric matrix, both triangles filled.
    pub fn sym(n: usize, ld: usize, rng: &mut Rng) -> M {
        let mut m = M::filled(n, n, ld, 0.0);
        for j in 0..n {
            for i in 0..=j {
                let v = rng.next();
                m.set(i, j, v);
                m.set(j, i, v);
            }
        }
        m
    }
    /// A symmetric positive definite matrix `B Bᵀ + n I`.
    pub fn spd(n: usize, ld: usize, rng: &mut Rng) -> M {
        let b = M::rand(n, n, n, rng);
        let p = b.mul(&b.t());
        let mut m = M::filled(n, n, ld, 0.0);
        for j in 0..n {
            for i in 0..n {
                m.set(i, j, p.get(i, j) + if i == j { n as f64 } else { 0.0 });
            }
        }
        m
    }
    /// The other triangle (strictly) set to `v`: `upper = true` keeps the upper one.
    pub fn poison_other_triangle(&mut self, upper: bool, v: f64) {
        for j in 0..self.c {
            for i in 0..self.r {
                if (upper && i > j) || (!upper && i < j) {
                    self.set(i, j, v);
                }
            }
        }
    }
    /// The largest |difference| over the `r × c` entries.
    pub fn diff(&self, o: &M) -> f64 {
        assert_eq!((self.r, self.c), (o.r, o.c));
        let mut m: f64 = 0.0;
        for j in 0..self.c {
            for i in 0..self.r {
                m = m.max((self.get(i, j) - o.get(i, j)).abs());
            }
        }
        m
    }
    /// The padding rows still hold [`PAD`].
    pub fn padding_intact(&self) -> bool {
        (0..self.c).all(|j| (self.r..self.ld).all(|i| self.d[j * self.ld + i] == PAD))
    }
    /// Copied to leading dimension `r` (no padding).
    pub fn packed(&self) -> M {
        let mut o = M::zeros(self.r, self.c);
        for j in 0..self.c {
            for i in 0..self.r {
                o.set(i, j, self.get(i, j));
            }
        }
        o
    }
}
