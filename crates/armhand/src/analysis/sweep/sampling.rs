//! Deterministic sampling of a declared uncertainty set.
//!
//! A [`Sampler`] maps a sample index `i` to one point of the set, and nothing else: the
//! point is a pure function of the base seed, the index and the sweep settings (method,
//! sample count, levels, the parameters' distributions). Any thread, process or cluster
//! node computes the same sample `i`, so a sweep split across threads or shards gives the
//! same numbers as one run through all indices.
//!
//! | method | sample `i` |
//! |---|---|
//! | Monte Carlo | each parameter drawn independently from ChaCha8 stream `i` of the seed |
//! | Latin hypercube | parameter `j` in stratum `π_j(i)` of `N` equal-probability strata, at a uniform position inside it drawn from stream `i`; `π_j` is a seeded permutation of `0..N` computed per index (below) |
//! | corners | digit `j` of `i` in base 2 (the first parameter varies slowest) picks the lower or upper bound |
//! | grid | digit `j` of `i` in base `levels` picks one of `levels` equally spaced values from the lower to the upper bound (a list of values gives its own values) |
//!
//! The Latin-hypercube permutation `π_j` is a balanced Feistel network on the smallest
//! domain `4^b ≥ N`, keyed from the seed and `j`, restricted to `0..N` by cycle walking
//! (apply it again while the image is `≥ N`): a bijection of `0..N` that needs no `O(N)`
//! table, evaluated in a few rounds of a 64-bit mixer.
//!
//! A truncated normal is drawn by inversion, `x = Φ⁻¹(Φ(a) + u (Φ(b) − Φ(a)))`, with
//! Acklam's rational approximation of `Φ⁻¹` (relative error below 1.2·10⁻⁹) and a
//! Chebyshev-fitted `erfc` (relative error below 1.2·10⁻⁷), then clamped to `[min, max]`;
//! these use the platform's `exp` and `ln`, so normal draws are reproducible on one
//! platform, uniform and discrete ones on every platform.

use crate::scenario::uncertainty::{Distribution, Method, NormalSpec, Uncertain};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use thiserror::Error;

/// Most samples a sweep may have (any method); checked before any sample is drawn.
pub const MAX_SAMPLES: u64 = 1_000_000_000;

pub use crate::scenario::uncertainty::MAX_LEVELS;

/// Why a sampler cannot be built.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum SamplingError {
    /// A random method was asked for no sample count, or for zero samples.
    #[error("the {method} method needs a sample count ≥ 1; got {given}")]
    NoSamples {
        /// The method's name.
        method: &'static str,
        /// What was given (`none` or `0`).
        given: String,
    },
    /// A method that determines its own count was given another.
    #[error(
        "the {method} method gives exactly {count} samples for this set; a count of {given} differs (give none)"
    )]
    CountMismatch {
        /// The method's name.
        method: &'static str,
        /// The count the method gives.
        count: u64,
        /// The count given.
        given: u64,
    },
    /// More samples were asked for than [`MAX_SAMPLES`].
    #[error("{given} samples asked for: at most {MAX_SAMPLES} are accepted")]
    TooManySamples {
        /// The count given.
        given: u64,
    },
    /// The corners or the grid have more points than [`MAX_SAMPLES`].
    #[error("the {method} method has more than {MAX_SAMPLES} points, the most a sweep accepts ({levels})")]
    TooMany {
        /// The method's name.
        method: &'static str,
        /// The number of values per parameter, in order.
        levels: String,
    },
}

/// One parameter's sampling data.
#[derive(Debug, Clone)]
struct Dim {
    dist: Distribution,
    /// The values of corners or grid (empty for the random methods).
    levels: Vec<f64>,
    /// `Φ` at the standardised bounds of a normal, mirrored to the lower tail when both
    /// bounds are above the mean (`mirror`), for accuracy.
    normal: Option<Truncated>,
    /// The Latin-hypercube permutation of this parameter.
    perm: Permutation,
}

/// A truncated normal prepared for inversion.
#[derive(Debug, Clone, Copy)]
struct Truncated {
    spec: NormalSpec,
    mirror: bool,
    p_lo: f64,
    p_hi: f64,
}

impl Truncated {
    fn new(spec: NormalSpec) -> Truncated {
        let a = (spec.min - spec.mean) / spec.std;
        let b = (spec.max - spec.mean) / spec.std;
        // In the lower tail Φ is accurate relative to its value; mirror an upper-tail range.
        let mirror = a > 0.0;
        let (lo, hi) = if mirror { (-b, -a) } else { (a, b) };
        Truncated {
            spec,
            mirror,
            p_lo: normal_cdf(lo),
            p_hi: normal_cdf(hi),
        }
    }

    /// The value at probability `u ∈ [0, 1)` of the truncated distribution.
    fn quantile(&self, u: f64) -> f64 {
        let p = self.p_lo + u * (self.p_hi - self.p_lo);
        let z = normal_quantile(p.clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0));
        let z = if self.mirror { -z } else { z };
        (self.spec.mean + self.spec.std * z).clamp(self.spec.min, self.spec.max)
    }
}

impl Dim {
    /// The value at probability `u ∈ [0, 1)`.
    fn at(&self, u: f64) -> f64 {
        match &self.dist {
            Distribution::Interval(lo, hi) => (lo + u * (hi - lo)).min(*hi),
            Distribution::Normal(_) => self.normal.expect("prepared").quantile(u),
            Distribution::Values(v) => v[((u * v.len() as f64) as usize).min(v.len() - 1)],
        }
    }
}

/// Maps a sample index to a point of the uncertainty set; see the module docs.
#[derive(Debug, Clone)]
pub struct Sampler {
    method: Method,
    seed: u64,
    count: u64,
    dims: Vec<Dim>,
}

impl Sampler {
    /// A sampler of `params` by `method`. `samples` is the count for Monte Carlo and Latin
    /// hypercube (required, ≥ 1); corners and grid determine their own count (`2^d`, and
    /// the product of the levels), and `samples`, if given, must equal it. `levels` is the
    /// grid's number of values per interval or normal parameter (a list of values gives its
    /// own).
    pub fn new(
        params: &[Uncertain],
        method: Method,
        levels: usize,
        samples: Option<u64>,
        seed: u64,
    ) -> Result<Sampler, SamplingError> {
        let name = method.name();
        let mut dims: Vec<Dim> = params
            .iter()
            .map(|u| Dim {
                dist: u.dist.clone(),
                levels: Vec::new(),
                normal: match u.dist {
                    Distribution::Normal(n) => Some(Truncated::new(n)),
                    _ => None,
                },
                perm: Permutation::new(0, 0),
            })
            .collect();
        let count = match method {
            Method::MonteCarlo | Method::LatinHypercube => match samples {
                Some(n) if n > MAX_SAMPLES => {
                    return Err(SamplingError::TooManySamples { given: n })
                }
                Some(n) if n >= 1 => n,
                other => {
                    return Err(SamplingError::NoSamples {
                        method: name,
                        given: other.map_or("none".into(), |n| n.to_string()),
                    })
                }
            },
            Method::Corners | Method::Grid => {
                if method == Method::Grid && levels > MAX_LEVELS {
                    return Err(SamplingError::TooMany {
                        method: name,
                        levels: format!("{levels} levels per parameter; at most {MAX_LEVELS}"),
                    });
                }
                // The count first, from the number of values per parameter, so that no
                // list of levels is built for a grid too large to run.
                let lens: Vec<u64> = dims
                    .iter()
                    .map(|d| match (&d.dist, method) {
                        (Distribution::Values(v), Method::Grid) => v.len() as u64,
                        (dist, Method::Corners) => {
                            let (lo, hi) = dist.bounds();
                            1 + u64::from(lo < hi)
                        }
                        _ => (levels as u64).max(2),
                    })
                    .collect();
                let count = lens.iter().try_fold(1u64, |acc, &l| {
                    acc.checked_mul(l).filter(|&c| c <= MAX_SAMPLES)
                });
                let count = count.ok_or_else(|| SamplingError::TooMany {
                    method: name,
                    levels: lens
                        .iter()
                        .map(|l| l.to_string())
                        .collect::<Vec<_>>()
                        .join(" × "),
                })?;
                for d in &mut dims {
                    d.levels = match (&d.dist, method) {
                        (Distribution::Values(v), Method::Grid) => v.clone(),
                        (dist, Method::Corners) => {
                            let (lo, hi) = dist.bounds();
                            if lo < hi {
                                vec![lo, hi]
                            } else {
                                vec![lo]
                            }
                        }
                        (dist, _) => {
                            let (lo, hi) = dist.bounds();
                            let m = levels.max(2);
                            (0..m)
                                .map(|k| {
                                    if k + 1 == m {
                                        hi
                                    } else {
                                        lo + (hi - lo) * k as f64 / (m - 1) as f64
                                    }
                                })
                                .collect()
                        }
                    };
                }
                if let Some(given) = samples {
                    if given != count {
                        return Err(SamplingError::CountMismatch {
                            method: name,
                            count,
                            given,
                        });
                    }
                }
                count
            }
        };
        if method == Method::LatinHypercube {
            for (j, d) in dims.iter_mut().enumerate() {
                d.perm = Permutation::new(count, mix(seed ^ mix(0x4c48_5300 + j as u64)));
            }
        }
        Ok(Sampler {
            method,
            seed,
            count,
            dims,
        })
    }

    /// The number of samples.
    pub fn len(&self) -> u64 {
        self.count
    }

    /// Whether there is no sample (never: a sampler has at least one).
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The number of parameters.
    pub fn dims(&self) -> usize {
        self.dims.len()
    }

    /// The method.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The base seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Writes sample `index`'s parameter values into `out` (one per parameter, in order).
    ///
    /// # Panics
    ///
    /// If `index ≥ len()` or `out` has the wrong length.
    pub fn point_into(&self, index: u64, out: &mut [f64]) {
        assert!(index < self.count, "sample {index} of {}", self.count);
        assert_eq!(out.len(), self.dims.len());
        match self.method {
            Method::MonteCarlo => {
                let mut rng = stream(self.seed, index);
                for (d, o) in self.dims.iter().zip(out.iter_mut()) {
                    *o = d.at(rng.random::<f64>());
                }
            }
            Method::LatinHypercube => {
                let mut rng = stream(self.seed, index);
                let n = self.count as f64;
                for (d, o) in self.dims.iter().zip(out.iter_mut()) {
                    let stratum = d.perm.apply(index) as f64;
                    let u = ((stratum + rng.random::<f64>()) / n).min(1.0 - f64::EPSILON / 2.0);
                    *o = d.at(u);
                }
            }
            Method::Corners | Method::Grid => {
                // The last parameter varies fastest.
                let mut rest = index;
                for (d, o) in self.dims.iter().zip(out.iter_mut()).rev() {
                    let m = d.levels.len() as u64;
                    *o = d.levels[(rest % m) as usize];
                    rest /= m;
                }
            }
        }
    }

    /// Sample `index`'s parameter values.
    pub fn point(&self, index: u64) -> Vec<f64> {
        let mut v = vec![0.0; self.dims.len()];
        self.point_into(index, &mut v);
        v
    }

    /// The values a parameter can take that are worth checking up front: its bounds, and
    /// every value of a list, of the corners or of the grid.
    pub fn extremes(&self, param: usize) -> Vec<f64> {
        let d = &self.dims[param];
        if !d.levels.is_empty() {
            return d.levels.clone();
        }
        match &d.dist {
            Distribution::Values(v) => v.clone(),
            dist => {
                let (lo, hi) = dist.bounds();
                vec![lo, hi]
            }
        }
    }
}

/// ChaCha8 stream `index` of `seed`: independent per index, the same on every platform.
fn stream(seed: u64, index: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    rng
}

/// The SplitMix64 finaliser: a bijective 64-bit mixer.
#[inline]
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A seeded permutation of `0..n`, evaluated per index: a 4-round balanced Feistel network
/// on `b + b` bits (`4^b ≥ n`) with cycle walking. `O(1)` memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Permutation {
    n: u64,
    half: u32,
    keys: [u64; 4],
}

impl Permutation {
    /// The permutation of `0..n` with key `key`.
    pub fn new(n: u64, key: u64) -> Permutation {
        let bits = 64 - n.saturating_sub(1).leading_zeros();
        let half = bits.div_ceil(2).max(1);
        let mut keys = [0; 4];
        let mut k = key;
        for slot in &mut keys {
            k = mix(k);
            *slot = k;
        }
        Permutation { n, half, keys }
    }

    fn feistel(&self, x: u64) -> u64 {
        let mask = (1u64 << self.half) - 1;
        let (mut l, mut r) = (x >> self.half, x & mask);
        for k in self.keys {
            let f = mix(r ^ k) & mask;
            (l, r) = (r, l ^ f);
        }
        (l << self.half) | r
    }

    /// The image of `i < n`.
    pub fn apply(&self, i: u64) -> u64 {
        debug_assert!(i < self.n);
        let mut x = self.feistel(i);
        while x >= self.n {
            x = self.feistel(x);
        }
        x
    }
}

/// The standard normal distribution function `Φ(z) = erfc(−z/√2)/2`, relative error below
/// 1.2·10⁻⁷ (Chebyshev fit of `erfc`, Numerical Recipes' `erfcc`).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / core::f64::consts::SQRT_2)
}

fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// The standard normal quantile `Φ⁻¹(p)` for `p ∈ (0, 1)`, Acklam's rational
/// approximation (relative error below 1.2·10⁻⁹).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p <= 1.0 - P_LOW {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_many_corners_or_samples_are_refused_before_any_list_is_built() {
        let params: Vec<Uncertain> = (0..40)
            .map(|_| Uncertain {
                id: crate::scenario::uncertainty::ParamId::ArmKp,
                dist: Distribution::Interval(0.0, 1.0),
            })
            .collect();
        assert!(matches!(
            Sampler::new(&params, Method::Corners, 2, None, 0),
            Err(SamplingError::TooMany { .. })
        ));
        assert!(matches!(
            Sampler::new(&params[..1], Method::Grid, 1 << 40, None, 0),
            Err(SamplingError::TooMany { .. })
        ));
        assert!(matches!(
            Sampler::new(&params[..1], Method::MonteCarlo, 2, Some(u64::MAX), 0),
            Err(SamplingError::TooManySamples { .. })
        ));
    }
    use crate::scenario::uncertainty::{ParamId, UncertaintySpec};

    fn paper() -> Vec<Uncertain> {
        UncertaintySpec::default().resolve(3).unwrap()
    }

    #[test]
    fn permutation_is_a_bijection_for_every_size() {
        for n in [1u64, 2, 3, 5, 16, 17, 100, 1000, 4097] {
            let p = Permutation::new(n, 42 + n);
            let mut seen = vec![false; n as usize];
            for i in 0..n {
                let j = p.apply(i) as usize;
                assert!(!seen[j], "n = {n}: {j} twice");
                seen[j] = true;
            }
        }
    }

    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let n = 200u64;
        let s = Sampler::new(&paper(), Method::LatinHypercube, 3, Some(n), 7).unwrap();
        for j in 0..s.dims() {
            let (lo, hi) = s.dims[j].dist.bounds();
            let mut hit = vec![0u32; n as usize];
            for i in 0..n {
                let v = s.point(i)[j];
                let k = (((v - lo) / (hi - lo)) * n as f64).floor() as usize;
                hit[k.min(n as usize - 1)] += 1;
            }
            assert!(hit.iter().all(|&c| c == 1), "parameter {j}");
        }
    }

    #[test]
    fn monte_carlo_is_a_pure_function_of_seed_and_index() {
        let a = Sampler::new(&paper(), Method::MonteCarlo, 3, Some(1000), 5).unwrap();
        let b = Sampler::new(&paper(), Method::MonteCarlo, 3, Some(10), 5).unwrap();
        assert_eq!(a.point(3), b.point(3));
        let c = Sampler::new(&paper(), Method::MonteCarlo, 3, Some(10), 6).unwrap();
        assert_ne!(a.point(3), c.point(3));
        assert_ne!(a.point(3), a.point(4));
        for i in 0..1000 {
            for (v, u) in a.point(i).iter().zip(paper()) {
                let (lo, hi) = u.dist.bounds();
                assert!((lo..=hi).contains(v));
            }
        }
    }

    #[test]
    fn corners_and_grid_enumerate_the_box() {
        let s = Sampler::new(&paper(), Method::Corners, 3, None, 0).unwrap();
        assert_eq!(s.len(), 512);
        assert_eq!(
            s.point(0),
            vec![-0.5, -0.5, -0.5, -0.02, -0.02, -0.02, -0.02, -0.02, -0.02]
        );
        assert_eq!(s.point(1)[8], 0.02);
        assert_eq!(s.point(256)[0], 0.5);
        let g = Sampler::new(&paper(), Method::Grid, 3, Some(19_683), 0).unwrap();
        assert_eq!(g.len(), 3u64.pow(9));
        assert_eq!(g.point(1)[8], 0.0);
        assert!(matches!(
            Sampler::new(&paper(), Method::Corners, 3, Some(10), 0),
            Err(SamplingError::CountMismatch { count: 512, .. })
        ));
        assert!(matches!(
            Sampler::new(&paper(), Method::MonteCarlo, 3, Some(0), 0),
            Err(SamplingError::NoSamples { .. })
        ));
    }

    #[test]
    fn truncated_normal_stays_in_bounds_and_centres_on_its_mean() {
        let n = NormalSpec {
            mean: 1.0,
            std: 0.5,
            min: 0.0,
            max: 2.0,
        };
        let u = vec![Uncertain {
            id: ParamId::HandBeta,
            dist: Distribution::Normal(n),
        }];
        let s = Sampler::new(&u, Method::LatinHypercube, 3, Some(4000), 1).unwrap();
        let v: Vec<f64> = (0..4000).map(|i| s.point(i)[0]).collect();
        assert!(v.iter().all(|x| (0.0..=2.0).contains(x)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean - 1.0).abs() < 1e-3, "{mean}");
        // A range far in the upper tail is still sampled inside it.
        let tail = Truncated::new(NormalSpec {
            mean: 0.0,
            std: 1.0,
            min: 9.0,
            max: 9.5,
        });
        for k in 0..10 {
            let x = tail.quantile(k as f64 / 10.0);
            assert!((9.0..=9.5).contains(&x), "{x}");
        }
    }

    #[test]
    fn normal_functions_invert_each_other() {
        for &p in &[1e-10, 1e-4, 0.01, 0.3, 0.5, 0.8, 0.99, 1.0 - 1e-6] {
            let z = normal_quantile(p);
            let back = normal_cdf(z);
            assert!(((back - p) / p.min(1.0 - p)).abs() < 1e-6, "{p}: {back}");
        }
        assert!((normal_cdf(1.959_963_984_540_054) - 0.975).abs() < 1e-7);
    }
}
