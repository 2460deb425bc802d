//! Families of test signals for the whole-signal checks: random (many sinusoids up to a
//! high frequency), smooth (a few slow sinusoids) and step-like (sums of short quintic
//! steps), each with its derivatives and running integral in closed form.

use crate::operators::signal::{Jet, Sinusoids, Vec2};
use crate::scenario::path::quintic;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// A family of test signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// Eight sinusoids per joint, frequencies up to 60 rad/s.
    Random,
    /// Two sinusoids per joint, frequencies up to 3 rad/s.
    Smooth,
    /// Four quintic steps per joint, rise times 20 ms to 200 ms.
    StepLike,
}

/// The three families, in order.
pub const FAMILIES: [Family; 3] = [Family::Random, Family::Smooth, Family::StepLike];

/// A joint-space test signal with closed-form derivatives and integral.
#[derive(Debug, Clone, PartialEq)]
pub enum TestSignal {
    /// A sum of sinusoids.
    Sines(Sinusoids),
    /// An offset plus quintic steps, per joint.
    Steps {
        /// constant part.
        offset: Vec2,
        /// the steps, per joint.
        steps: [Vec<(f64, f64, f64)>; 2],
    },
}

/// `∫₀ˣ s` for the clamped quintic `s`.
fn quintic_integral(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        0.5 + (x - 1.0)
    } else {
        x * x * x * x * (2.5 + x * (-3.0 + x))
    }
}

impl TestSignal {
    /// The jet at time `t` (s).
    pub fn jet(&self, t: f64) -> Jet {
        match self {
            TestSignal::Sines(s) => s.jet(t),
            TestSignal::Steps { offset, steps } => {
                let mut j = Jet {
                    w: *offset,
                    iw: offset * t,
                    ..Jet::default()
                };
                for (i, list) in steps.iter().enumerate() {
                    for &(h, t0, tau) in list {
                        let x = (t - t0) / tau;
                        let (s, ds, dds) = quintic(x);
                        j.w[i] += h * s;
                        j.dw[i] += h * ds / tau;
                        j.ddw[i] += h * dds / (tau * tau);
                        // ∫₀ᵗ s((u − t0)/τ) du = τ (S((t − t0)/τ) − S(−t0/τ))
                        j.iw[i] += h * tau * (quintic_integral(x) - quintic_integral(-t0 / tau));
                    }
                }
                j
            }
        }
    }
}

/// A deterministic generator of test signals.
#[derive(Debug, Clone)]
pub struct SignalGen {
    rng: ChaCha8Rng,
}

impl SignalGen {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SignalGen {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// A signal of `family` with values of size about `scale` (the signal's unit) over a
    /// horizon of `horizon` s, around `centre`.
    pub fn signal(&mut self, family: Family, scale: f64, horizon: f64, centre: Vec2) -> TestSignal {
        let r = &mut self.rng;
        match family {
            Family::Random | Family::Smooth => {
                let (n, max_om) = if family == Family::Random {
                    (8, 60.0)
                } else {
                    (2, 3.0)
                };
                let term = |r: &mut ChaCha8Rng| {
                    (
                        scale * r.random_range(-1.0..1.0) / (n as f64).sqrt(),
                        r.random_range(0.05..max_om),
                        r.random_range(-3.2..3.2),
                    )
                };
                let terms = (0..n).map(|_| [term(r), term(r)]).collect();
                TestSignal::Sines(Sinusoids {
                    offset: centre,
                    terms,
                })
            }
            Family::StepLike => {
                let list = |r: &mut ChaCha8Rng| {
                    (0..4)
                        .map(|_| {
                            (
                                scale * r.random_range(-1.0..1.0) / 2.0,
                                r.random_range(0.0..horizon),
                                r.random_range(0.02..0.2),
                            )
                        })
                        .collect::<Vec<_>>()
                };
                TestSignal::Steps {
                    offset: centre,
                    steps: [list(r), list(r)],
                }
            }
        }
    }

    /// A scalar in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.rng.random_range(lo..hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_jets_are_consistent() {
        let mut g = SignalGen::new(3);
        let s = g.signal(Family::StepLike, 1.0, 2.0, Vec2::new(0.1, -0.2));
        let h = 1e-6;
        for k in 1..200 {
            let t = k as f64 * 0.01;
            let (a, b, c) = (s.jet(t - h), s.jet(t), s.jet(t + h));
            assert!(((c.w - a.w) / (2.0 * h) - b.dw).norm() < 1e-5 * (1.0 + b.dw.norm()));
            assert!(((c.iw - a.iw) / (2.0 * h) - b.w).norm() < 1e-6);
        }
        assert!(s.jet(0.0).iw.norm() < 1e-15);
    }
}
