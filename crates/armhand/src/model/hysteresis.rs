//! Rate-independent hysteresis: the play (backlash) operator and the Prandtl–Ishlinskii
//! (PI) operator, the model of the soft finger's hysteresis (issue 29; the paper's
//! conclusion names "the hysteresis properties" of the MPCS actuator as its next step).
//!
//! # The play
//!
//! The play of threshold `r ≥ 0`, `z = F_r[v]`, is the causal operator of a backlash of
//! width `2r`: at each sample
//!
//! ```text
//! z_k = max(v_k − r, min(v_k + r, z_{k−1})),    z_{−1} = z_0 (the initial state)
//! ```
//!
//! The output stays put while the input moves inside the band `[z − r, z + r]` and is
//! dragged along by its edge outside it. `F_0` is the identity.
//!
//! # The PI operator
//!
//! `Γ[v] = w_0 v + Σ_{i=1}^{n} w_i F_{r_i}[v]` with `0 < r_1 < … < r_n` (Krasnosel'skii and
//! Pokrovskii 1989; Brokate and Sprekels 1996, ch. 2; Kuhnen 2003). It is rate independent,
//! Lipschitz with constant `|w_0| + Σ |w_i|` (every play is 1-Lipschitz in the sup norm and
//! the constant is reached by an input that leaves every band in the same direction), and
//! its *initial loading curve* (the response from the virgin state `z = 0` to a rising input
//! `v ≥ 0`) is
//!
//! ```text
//! φ(v) = w_0 v + Σ_i w_i (v − r_i)⁺,    φ′(v) = w_0 + Σ_{r_i < v} w_i.
//! ```
//!
//! Negative weights (the *generalized* operator) are allowed while `φ` stays strictly
//! increasing, `w_0 + Σ_{j ≤ i} w_j > 0` for every `i`: then `Γ` is invertible and its
//! inverse is again a PI operator ([`PrandtlIshlinskii::inverse`]), with (Kuhnen 2003,
//! eqs. 17–19; Krejčí 1996 for the continuous form; Brokate and Sprekels 1996, §2.5)
//!
//! ```text
//! r′_i = Σ_{j=0}^{i} w_j (r_i − r_j),                              (r_0 = 0)
//! w′_0 = 1 / w_0,
//! w′_i = −w_i / ((w_0 + Σ_{j=1}^{i} w_j)(w_0 + Σ_{j=1}^{i−1} w_j)),
//! z′_i(0) = Σ_{j=0}^{i} w_j z_i(0) + Σ_{j=i+1}^{n} w_j z_j(0).
//! ```
//!
//! # Memory: the order of the plays
//!
//! A state `z` is one some input history reaches (from the virgin state, with the input at
//! rest at `v`) when `|z_i − v| ≤ r_i` for every play and `r ↦ z(r)` is 1-Lipschitz:
//! `|z_i − z_j| ≤ |r_i − r_j|`. The plays preserve both, so with the thresholds in ascending
//! order the band edges are sorted, `z_1 + r_1 ≤ … ≤ z_n + r_n` and `z_1 − r_1 ≥ … ≥
//! z_n − r_n`. That is what makes the next output, as a function of the next input,
//! a continuous nondecreasing piecewise-affine function with its breakpoints already in
//! order ([`PrandtlIshlinskii::ascending`], [`PrandtlIshlinskii::descending`]): the hand
//! loop ([`crate::control::finger_loop`]) solves its algebraic loop on it exactly, without sorting. The
//! constructor refuses a state that breaks either condition.
//!
//! Every operator here is allocation-free per step: the plays are stored in vectors made at
//! construction.

use crate::error::FieldError;
use crate::operators::CausalOperator;

/// Most plays one PI operator (one finger's hysteresis) may have.
pub const MAX_PLAYS: usize = 256;

/// The play (backlash) operator `F_r` of threshold `r` (the input's unit), with its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Play {
    /// The threshold `r ≥ 0`: half the backlash width.
    pub r: f64,
    z: f64,
    z0: f64,
}

impl Play {
    /// The play of threshold `r` (finite, `≥ 0`) with initial state `z0` (finite).
    pub fn new(r: f64, z0: f64) -> Result<Play, FieldError> {
        if !(r.is_finite() && r >= 0.0) {
            return Err(FieldError::new("r", r, "must be finite and ≥ 0"));
        }
        if !z0.is_finite() {
            return Err(FieldError::new("z0", z0, "must be finite"));
        }
        Ok(Play { r, z: z0, z0 })
    }

    /// The output the play would give for the next input `v`, without taking it.
    #[inline]
    pub fn trial(&self, v: f64) -> f64 {
        (v - self.r).max((v + self.r).min(self.z))
    }
}

impl CausalOperator for Play {
    type Input = f64;
    type Output = f64;
    /// The play's output `z_{k−1}` (its whole memory).
    type State = f64;
    #[inline]
    fn step(&mut self, v: &f64) -> f64 {
        self.z = self.trial(*v);
        self.z
    }
    fn state(&self) -> f64 {
        self.z
    }
    fn reset(&mut self) {
        self.z = self.z0;
    }
}

/// One affine piece of the PI operator's next output as a function of the next input `v`:
/// `Γ = slope · v + offset` for `v` in `[lo, hi]` (`±∞` at the ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Lower end of the piece (input unit).
    pub lo: f64,
    /// Upper end of the piece (input unit).
    pub hi: f64,
    /// `w_0` plus the weights of the plays the input drags on this piece.
    pub slope: f64,
    /// The output at `v = 0` of the piece's affine function.
    pub offset: f64,
    /// How many plays (the first, in threshold order) the input drags on this piece.
    pub dragged: usize,
    /// Whether they are dragged up (`z_i = v − r_i`) or down (`z_i = v + r_i`).
    pub rising: bool,
}

/// The (generalized) Prandtl–Ishlinskii operator `Γ[v] = w_0 v + Σ w_i F_{r_i}[v]`.
#[derive(Debug, Clone, PartialEq)]
pub struct PrandtlIshlinskii {
    gain: f64,
    r: Vec<f64>,
    w: Vec<f64>,
    z: Vec<f64>,
    z0: Vec<f64>,
    /// `Σ w_i z_i`, kept with the plays.
    held: f64,
    /// `Σ_{i ≤ j} w_i` for `j = 0 … n`.
    wsum: Vec<f64>,
    /// The plays `1 … attached` were dragged (up if `rising`) to the input `last` when they
    /// last moved: their band edges coincide there, and the pieces between them have no
    /// length ([`Pieces`] steps over them at once).
    attached: usize,
    rising: bool,
    last: f64,
}

/// `Σ w_i z_i`.
fn weighted(w: &[f64], z: &[f64]) -> f64 {
    let mut h = 0.0;
    for (w, z) in w.iter().zip(z) {
        h += w * z;
    }
    h
}

impl PrandtlIshlinskii {
    /// The operator from its parts, at the state `z0`, nothing attached.
    fn from_parts(gain: f64, r: Vec<f64>, w: Vec<f64>, z0: Vec<f64>) -> PrandtlIshlinskii {
        let mut wsum = Vec::with_capacity(w.len() + 1);
        let mut acc = 0.0;
        wsum.push(acc);
        for &wi in &w {
            acc += wi;
            wsum.push(acc);
        }
        PrandtlIshlinskii {
            gain,
            held: weighted(&w, &z0),
            wsum,
            r,
            w,
            z: z0.clone(),
            z0,
            attached: 0,
            rising: true,
            last: 0.0,
        }
    }

    /// The operator with linear weight `gain` (`w_0`, the weight of the threshold-0 play),
    /// thresholds `r` (strictly ascending, finite, `r_1 ≥ 0`), weights `w` (finite) and the
    /// plays' initial states `z0` (`None`: the virgin state `0`). At most [`MAX_PLAYS`] plays;
    /// the initial state must be one an input history at rest at `0` reaches: `|z0_i| ≤ r_i`
    /// and `|z0_i − z0_{i−1}| ≤ r_i − r_{i−1}`. The field names of an error are
    /// `thresholds[i]`, `weights[i]`, `initial[i]` (a caller prefixes its own path).
    pub fn new(
        gain: f64,
        r: &[f64],
        w: &[f64],
        z0: Option<&[f64]>,
    ) -> Result<PrandtlIshlinskii, FieldError> {
        let n = r.len();
        if n > MAX_PLAYS {
            return Err(FieldError::new(
                "thresholds",
                format!("a list of {n} thresholds"),
                format!("at most {MAX_PLAYS} plays per finger"),
            ));
        }
        if w.len() != n {
            return Err(FieldError::new(
                "weights",
                format!("a list of {} weights", w.len()),
                format!("needs one weight per threshold ({n})"),
            ));
        }
        if !gain.is_finite() {
            return Err(FieldError::new("gain", gain, "must be finite"));
        }
        for (i, &ri) in r.iter().enumerate() {
            if !(ri.is_finite() && ri >= 0.0) {
                return Err(FieldError::new(
                    format!("thresholds[{i}]"),
                    ri,
                    "must be finite and ≥ 0",
                ));
            }
            if i > 0 && ri <= r[i - 1] {
                return Err(FieldError::new(
                    format!("thresholds[{i}]"),
                    ri,
                    format!(
                        "must exceed thresholds[{}] = {:?} (thresholds strictly ascending)",
                        i - 1,
                        r[i - 1]
                    ),
                ));
            }
        }
        for (i, &wi) in w.iter().enumerate() {
            if !wi.is_finite() {
                return Err(FieldError::new(
                    format!("weights[{i}]"),
                    wi,
                    "must be finite",
                ));
            }
        }
        let z0: Vec<f64> = match z0 {
            None => vec![0.0; n],
            Some(z) => {
                if z.len() != n {
                    return Err(FieldError::new(
                        "initial",
                        format!("a list of {} states", z.len()),
                        format!("needs one state per threshold ({n})"),
                    ));
                }
                for (i, &zi) in z.iter().enumerate() {
                    if !(zi.is_finite() && zi.abs() <= r[i]) {
                        return Err(FieldError::new(
                            format!("initial[{i}]"),
                            zi,
                            format!(
                                "must lie in the play's band [−r, r] = [{:?}, {:?}] around \
                                 the resting input 0",
                                -r[i], r[i]
                            ),
                        ));
                    }
                    if i > 0 && (zi - z[i - 1]).abs() > (r[i] - r[i - 1]) * (1.0 + 1e-12) {
                        return Err(FieldError::new(
                            format!("initial[{i}]"),
                            zi,
                            format!(
                                "must be within thresholds[{i}] − thresholds[{}] = {:?} of \
                                 initial[{}] = {:?}: a state no input history reaches otherwise",
                                i - 1,
                                r[i] - r[i - 1],
                                i - 1,
                                z[i - 1]
                            ),
                        ));
                    }
                }
                z.to_vec()
            }
        };
        Ok(PrandtlIshlinskii::from_parts(
            gain,
            r.to_vec(),
            w.to_vec(),
            z0,
        ))
    }

    /// Number of plays `n`.
    pub fn len(&self) -> usize {
        self.r.len()
    }
    /// Whether it has no plays (then `Γ = w_0 v`).
    pub fn is_empty(&self) -> bool {
        self.r.is_empty()
    }
    /// The linear weight `w_0`.
    pub fn gain(&self) -> f64 {
        self.gain
    }
    /// The thresholds `r_i`.
    pub fn thresholds(&self) -> &[f64] {
        &self.r
    }
    /// The weights `w_i`.
    pub fn weights(&self) -> &[f64] {
        &self.w
    }
    /// The plays' current outputs `z_i` (what the operator remembers).
    pub fn plays(&self) -> &[f64] {
        &self.z
    }
    /// The plays' initial states.
    pub fn initial(&self) -> &[f64] {
        &self.z0
    }

    /// The Lipschitz constant `|w_0| + Σ |w_i|` (sup norm of the input's increments to the
    /// output's).
    pub fn lipschitz(&self) -> f64 {
        self.gain.abs() + self.w.iter().map(|w| w.abs()).sum::<f64>()
    }

    /// The slopes of the initial loading curve, `w_0 + Σ_{j ≤ i} w_j` for `i = 0 … n`: all
    /// of one strict sign is what makes the operator strictly monotone (and invertible).
    pub fn loading_slopes(&self) -> impl Iterator<Item = f64> + '_ {
        core::iter::once(self.gain).chain(self.w.iter().scan(self.gain, |s, &w| {
            *s += w;
            Some(*s)
        }))
    }

    /// The output the operator would give for the next input `v`, without taking it.
    #[inline]
    pub fn trial(&self, v: f64) -> f64 {
        let mut y = self.gain * v;
        for i in 0..self.r.len() {
            let r = self.r[i];
            y += self.w[i] * (v - r).max((v + r).min(self.z[i]));
        }
        y
    }

    /// `Σ w_i z_i`, the output's part held by the plays while the input stays in every band.
    pub fn held(&self) -> f64 {
        self.held
    }

    /// The band where no play moves: `[z_1 − r_1, z_1 + r_1]` (the whole line without plays),
    /// as the first piece of [`PrandtlIshlinskii::ascending`] and
    /// [`PrandtlIshlinskii::descending`].
    #[inline]
    pub fn central(&self) -> Segment {
        let (lo, hi) = match (self.r.first(), self.z.first()) {
            (Some(&r), Some(&z)) => (z - r, z + r),
            _ => (f64::NEG_INFINITY, f64::INFINITY),
        };
        Segment {
            lo,
            hi,
            slope: self.gain,
            offset: self.held,
            dragged: 0,
            rising: true,
        }
    }

    /// The next output as a function of the next input above the central band: the central
    /// piece, then the piece `[z_j + r_j, z_{j+1} + r_{j+1}]` on which plays `1 … j` are
    /// dragged up (`z_i = v − r_i`), for `j = 1 … n` (the last one unbounded).
    pub fn ascending(&self) -> Pieces<'_> {
        Pieces {
            pi: self,
            j: 0,
            up: true,
            current: self.central(),
        }
    }

    /// The same below the central band: the central piece, then `[z_{j+1} − r_{j+1},
    /// z_j − r_j]` on which plays `1 … j` are dragged down (`z_i = v + r_i`).
    pub fn descending(&self) -> Pieces<'_> {
        Pieces {
            pi: self,
            j: 0,
            up: false,
            current: self.central(),
        }
    }

    /// The inverse operator `Γ⁻¹` in closed form (see the module documentation: Kuhnen 2003;
    /// Krejčí 1996; Brokate and Sprekels 1996), at this operator's *initial* state: it needs
    /// `w_0 > 0` and every loading slope `w_0 + Σ_{j ≤ i} w_j > 0`. `Γ⁻¹[Γ[v]] = v` from the
    /// initial states on.
    pub fn inverse(&self) -> Result<PrandtlIshlinskii, FieldError> {
        if let Some((i, s)) = self
            .loading_slopes()
            .enumerate()
            .find(|&(_, s)| s.partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater))
        {
            return Err(FieldError::new(
                if i == 0 {
                    "gain".to_string()
                } else {
                    format!("weights[{}]", i - 1)
                },
                s,
                "the loading slope w_0 + Σ_{j ≤ i} w_j must be > 0 for the inverse to exist",
            ));
        }
        let n = self.r.len();
        let (w0, r, w, z0) = (self.gain, &self.r, &self.w, &self.z0);
        let mut ri = Vec::with_capacity(n);
        let mut wi = Vec::with_capacity(n);
        let mut zi = Vec::with_capacity(n);
        let mut before = w0; // w_0 + Σ_{j < i} w_j
        for i in 0..n {
            let mut rr = w0 * r[i];
            for j in 0..i {
                rr += w[j] * (r[i] - r[j]);
            }
            ri.push(rr);
            let after = before + w[i];
            wi.push(-w[i] / (after * before));
            before = after;
            let mut z = w0 * z0[i];
            for j in 0..n {
                z += w[j] * if j <= i { z0[i] } else { z0[j] };
            }
            zi.push(z);
        }
        // Its resting input is Γ's output at the resting input 0, `Σ w_i z_i(0)`, about which
        // these states lie in their bands.
        Ok(PrandtlIshlinskii::from_parts(1.0 / w0, ri, wi, zi))
    }

    /// Takes the next input `v` and returns the output (the same as
    /// [`CausalOperator::step`]).
    #[inline]
    pub fn advance(&mut self, v: f64) -> f64 {
        let mut h = 0.0;
        for i in 0..self.r.len() {
            let r = self.r[i];
            let z = (v - r).max((v + r).min(self.z[i]));
            self.z[i] = z;
            h += self.w[i] * z;
        }
        self.held = h;
        self.attached = 0;
        self.gain * v + h
    }

    /// Takes the next input `v`, known to lie on the piece `s` of
    /// [`PrandtlIshlinskii::ascending`] or [`PrandtlIshlinskii::descending`] at the current
    /// state: only the `s.dragged` plays it drags move (the others' bands hold `v`, by the
    /// order of the band edges), and the held sum is the piece's value at `v`, so this costs
    /// `O(s.dragged)` plain writes, not `O(n)` (round-off of order `ε |Σ w z|` a step).
    #[inline]
    pub fn advance_on(&mut self, v: f64, s: &Segment) {
        let d = s.dragged.min(self.r.len());
        if d == 0 {
            return;
        }
        let (r, z) = (&self.r[..d], &mut self.z[..d]);
        if s.rising {
            for (z, r) in z.iter_mut().zip(r) {
                *z = (v - r).max(*z);
            }
        } else {
            for (z, r) in z.iter_mut().zip(r) {
                *z = (v + r).min(*z);
            }
        }
        self.held = (s.slope - self.gain) * v + s.offset;
        self.attached = d;
        self.rising = s.rising;
        self.last = v;
    }

    /// The same operator with every weight (not `w_0`) multiplied by `s` (the loop's width
    /// in the output's direction scales with it; `s = 0` leaves `w_0 v`).
    pub fn scaled(self, s: f64) -> PrandtlIshlinskii {
        let w = self.w.iter().map(|w| w * s).collect();
        let mut out = PrandtlIshlinskii::from_parts(self.gain, self.r, w, self.z0);
        out.z = self.z;
        out.held = weighted(&out.w, &out.z);
        out
    }
}

/// The affine pieces of the next output as a function of the next input, from the central
/// band outward ([`PrandtlIshlinskii::ascending`], [`PrandtlIshlinskii::descending`]).
#[derive(Debug, Clone)]
pub struct Pieces<'a> {
    pi: &'a PrandtlIshlinskii,
    /// plays dragged by the current piece
    j: usize,
    up: bool,
    current: Segment,
}

impl Iterator for Pieces<'_> {
    type Item = Segment;
    #[inline]
    fn next(&mut self) -> Option<Segment> {
        let pi = self.pi;
        let n = pi.r.len();
        if self.j > n {
            return None;
        }
        let out = self.current;
        if self.j == 0 && pi.attached > 0 && pi.rising == self.up {
            // The attached plays' edges coincide at `last`: straight to the piece past them.
            let m = pi.attached.min(n);
            self.j = m;
            let c = &mut self.current;
            c.slope = pi.gain + pi.wsum[m];
            c.offset = pi.held - pi.last * pi.wsum[m];
            c.dragged = m;
            c.rising = self.up;
            if self.up {
                c.lo = pi.last;
                c.hi = if m < n {
                    pi.z[m] + pi.r[m]
                } else {
                    f64::INFINITY
                };
            } else {
                c.hi = pi.last;
                c.lo = if m < n {
                    pi.z[m] - pi.r[m]
                } else {
                    f64::NEG_INFINITY
                };
            }
            return Some(out);
        }
        self.j += 1;
        let j = self.j;
        if j <= n {
            // Play j joins: on the next piece z_j = v ∓ r_j instead of its held value.
            let (r, z, w) = (pi.r[j - 1], pi.z[j - 1], pi.w[j - 1]);
            let c = &mut self.current;
            c.slope += w;
            c.dragged = j;
            c.rising = self.up;
            if self.up {
                c.offset -= w * (z + r);
                c.lo = c.hi;
                c.hi = if j < n {
                    pi.z[j] + pi.r[j]
                } else {
                    f64::INFINITY
                };
            } else {
                c.offset -= w * (z - r);
                c.hi = c.lo;
                c.lo = if j < n {
                    pi.z[j] - pi.r[j]
                } else {
                    f64::NEG_INFINITY
                };
            }
        }
        Some(out)
    }
}

impl CausalOperator for PrandtlIshlinskii {
    type Input = f64;
    type Output = f64;
    /// The plays' outputs `z_i`.
    type State = Vec<f64>;
    #[inline]
    fn step(&mut self, v: &f64) -> f64 {
        self.advance(*v)
    }
    fn state(&self) -> Vec<f64> {
        self.z.clone()
    }
    fn reset(&mut self) {
        self.z.clone_from(&self.z0);
        self.held = weighted(&self.w, &self.z0);
        self.attached = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn pi(gain: f64, r: &[f64], w: &[f64]) -> PrandtlIshlinskii {
        PrandtlIshlinskii::new(gain, r, w, None).unwrap()
    }

    /// A triangle wave between `lo` and `hi`, `m` samples a leg.
    fn triangle(lo: f64, hi: f64, m: usize, legs: usize) -> Vec<f64> {
        let mut v = Vec::new();
        for l in 0..legs {
            for k in 0..m {
                let s = k as f64 / m as f64;
                v.push(if l % 2 == 0 {
                    lo + (hi - lo) * s
                } else {
                    hi - (hi - lo) * s
                });
            }
        }
        v
    }

    #[test]
    fn one_play_is_a_backlash_of_width_2r() {
        let mut p = Play::new(1.5, 0.0).unwrap();
        // Rising from 0: held until v = r, then v − r.
        assert_eq!(p.step(&1.0), 0.0);
        assert_eq!(p.step(&1.5), 0.0);
        assert_eq!(p.step(&4.0), 2.5);
        // Turning back: held over the whole width 2r = 3, then v + r.
        assert_eq!(p.step(&1.0), 2.5);
        assert!((p.step(&(1.0 - 1e-9)) - (2.5 - 1e-9)).abs() < 1e-15);
        assert_eq!(p.step(&-2.0), -0.5);
        // The ascending and descending branches are 2r apart at every output.
        for y in [-3.0, 0.0, 2.0] {
            let up = y + p.r;
            let down = y - p.r;
            assert_eq!(up - down, 3.0);
        }
        p.reset();
        assert_eq!(p.state(), 0.0);
        assert!(Play::new(-1.0, 0.0).is_err());
        assert!(Play::new(f64::NAN, 0.0).is_err());
    }

    #[test]
    fn a_periodic_input_closes_the_loop_after_the_first_period() {
        let mut g = pi(0.5, &[0.2, 0.7, 1.3, 2.0], &[0.3, 0.2, -0.1, 0.15]);
        // A sine from the resting input 0: its first quarter is the initial loading curve.
        let period: Vec<f64> = (0..100)
            .map(|k| 3.0 * (core::f64::consts::TAU * k as f64 / 100.0).sin())
            .collect();
        let first: Vec<f64> = period.iter().map(|v| g.step(v)).collect();
        let second: Vec<f64> = period.iter().map(|v| g.step(v)).collect();
        let third: Vec<f64> = period.iter().map(|v| g.step(v)).collect();
        // The first period starts from the virgin state (the initial loading curve): not
        // closed yet; from the second on the loop repeats exactly.
        assert!(first.iter().zip(&second).any(|(a, b)| a != b));
        assert_eq!(second, third);
        // A loop, not a curve: two outputs at the same input.
        assert!((second[25] - second[75]).abs() > 0.1);
    }

    /// Drives `g` along straight legs through the points `pts`, from the input `0`, and
    /// returns the last output.
    fn legs(g: &mut PrandtlIshlinskii, pts: &[f64]) -> f64 {
        let mut v0 = 0.0;
        let mut y = 0.0;
        for &v1 in pts {
            for k in 1..=40 {
                y = g.step(&(v0 + (v1 - v0) * k as f64 / 40.0));
            }
            v0 = v1;
        }
        y
    }

    #[test]
    fn wiping_out_and_return_point_memory() {
        let g = pi(
            0.4,
            &[0.1, 0.5, 0.9, 1.6, 2.5],
            &[0.2, 0.3, 0.1, 0.25, 0.05],
        );
        // Wiping out (Madelung): a rise past an earlier maximum erases it and the minimum
        // that followed it. (4, −3, 2, −1, 3) remembers what (4, −3, 3) does.
        let mut a = g.clone();
        legs(&mut a, &[4.0, -3.0, 2.0, -1.0, 3.0]);
        let mut b = g.clone();
        legs(&mut b, &[4.0, -3.0, 3.0]);
        assert_eq!(a.plays(), b.plays());
        // … and a rise past every maximum erases all: (4, −3, 2, −1, 5) is (5).
        let mut a = g.clone();
        legs(&mut a, &[4.0, -3.0, 2.0, -1.0, 5.0]);
        let mut b = g.clone();
        legs(&mut b, &[5.0]);
        assert_eq!(a.plays(), b.plays());
        // Without the wipe-out the memory differs: (4, −3, 2, −1, 1.5) is not (4, −3, 1.5).
        let mut a = g.clone();
        legs(&mut a, &[4.0, -3.0, 2.0, -1.0, 1.5]);
        let mut b = g.clone();
        legs(&mut b, &[4.0, -3.0, 1.5]);
        assert_ne!(a.plays(), b.plays());
        // Return-point memory: a minor loop from the reversal at 2 down to −1 and back to 2
        // returns to the reversal's output and memory, and goes on as if it never happened.
        let mut c = g.clone();
        let y2 = legs(&mut c, &[4.0, -3.0, 2.0]);
        let z2 = c.plays().to_vec();
        let mut v0 = 2.0;
        for &v1 in &[-1.0, 2.0, 3.0] {
            for k in 1..=40 {
                c.step(&(v0 + (v1 - v0) * k as f64 / 40.0));
            }
            if v1 == 2.0 {
                assert!((c.trial(2.0) - y2).abs() < 1e-12);
                for (z, w) in c.plays().iter().zip(&z2) {
                    assert!((z - w).abs() < 1e-12);
                }
            }
            v0 = v1;
        }
        let mut d = g.clone();
        legs(&mut d, &[4.0, -3.0, 2.0, 3.0]);
        for (z, w) in c.plays().iter().zip(d.plays()) {
            assert!((z - w).abs() < 1e-12);
        }
    }

    #[test]
    fn the_closed_form_inverse_composes_to_the_identity() {
        let r = [0.0, 0.3, 0.8, 1.4, 2.2, 3.1];
        let w = [0.25, 0.4, -0.1, 0.3, 0.1, -0.05];
        let mut g = PrandtlIshlinskii::new(0.6, &r[1..], &w[1..], None).unwrap();
        // A non-virgin initial state: the memory after some history back to the input 0.
        legs(&mut g, &[2.5, -2.0, 1.0, -0.5, 0.0]);
        let z0 = g.plays().to_vec();
        let mut g = PrandtlIshlinskii::new(0.6, &r[1..], &w[1..], Some(&z0)).unwrap();
        let mut inv = g.inverse().unwrap();
        let input: Vec<f64> = (0..2000)
            .map(|k| {
                let t = k as f64 * 0.01;
                3.0 * (0.7 * t).sin() + 1.2 * (2.3 * t).cos() - 1.2
            })
            .collect();
        let mut worst: f64 = 0.0;
        for v in &input {
            let y = g.step(v);
            let back = inv.step(&y);
            worst = worst.max((back - v).abs());
        }
        assert!(worst < 1e-12, "Γ⁻¹ Γ v − v = {worst:e}");
        // And the other way round: Γ Γ⁻¹ y = y.
        g.reset();
        inv.reset();
        let mut worst: f64 = 0.0;
        for y in &input {
            let v = inv.step(y);
            worst = worst.max((g.step(&v) - y).abs());
        }
        assert!(worst < 1e-12, "Γ Γ⁻¹ y − y = {worst:e}");
        // Negative slopes have no inverse.
        let bad = PrandtlIshlinskii::new(0.2, &[0.5], &[-0.3], None).unwrap();
        assert_eq!(bad.inverse().unwrap_err().field, "weights[0]");
    }

    #[test]
    fn the_lipschitz_constant_is_reached() {
        let g0 = pi(0.3, &[0.2, 0.6, 1.0], &[0.5, -0.2, 0.4]);
        assert!((g0.lipschitz() - 1.4).abs() < 1e-15);
        // Every ratio |ΔΓ| / |Δv| of two inputs from one state is ≤ L …
        let mut g = g0.clone();
        for v in triangle(-2.0, 2.0, 20, 3) {
            g.step(&v);
            for dv in [-3.0, -0.05, 0.01, 0.4, 5.0] {
                let ratio = (g.trial(v + dv) - g.trial(v)) / dv;
                assert!(ratio.abs() <= g.lipschitz() + 1e-12);
            }
        }
        // … and two input signals that differ by one increment at the end of a common rise
        // past every threshold, one of them reversing, give the constant for the sup norms
        // with positive weights (all plays move together): L = w_0 + Σ w_i.
        let g1 = pi(0.3, &[0.2, 0.6, 1.0], &[0.5, 0.2, 0.4]);
        let (mut a, mut b) = (g1.clone(), g1.clone());
        for k in 0..=30 {
            let v = k as f64 * 0.1;
            a.step(&v);
            b.step(&v);
        }
        let dv = 0.25;
        let ya = a.step(&(3.0 + dv));
        let yb = b.step(&3.0);
        assert!(((ya - yb) / dv - g1.lipschitz()).abs() < 1e-12);
    }

    #[test]
    fn the_pieces_are_the_trial_output() {
        let mut g = pi(0.1, &[0.2, 0.5, 0.9, 1.7], &[0.3, -0.05, 0.2, 0.1]);
        for v in triangle(-2.0, 1.5, 17, 5) {
            g.step(&v);
            for pieces in [g.ascending(), g.descending()] {
                let mut count = 0;
                for s in pieces {
                    count += 1;
                    assert!(s.lo <= s.hi + 1e-12, "{s:?}");
                    for x in [s.lo, s.hi, 0.5 * (s.lo + s.hi)] {
                        if x.is_finite() {
                            let y = s.slope * x + s.offset;
                            assert!((y - g.trial(x)).abs() < 1e-12, "{s:?} at {x}");
                            // Moving only the dragged plays is stepping them all.
                            let (mut all, mut some) = (g.clone(), g.clone());
                            all.advance(x);
                            some.advance_on(x, &s);
                            for (a, b) in all.plays().iter().zip(some.plays()) {
                                assert!((a - b).abs() < 1e-12, "{s:?} at {x}");
                            }
                            assert!((all.held() - some.held()).abs() < 1e-12);
                        }
                    }
                }
                assert_eq!(count, g.len() + 1);
            }
        }
        // Stepped piece by piece (only the dragged plays moved, attached plays stepped over),
        // the pieces stay the trial output and the memory the fully stepped one.
        let mut full = g.clone();
        for v in triangle(-2.5, 2.0, 23, 7) {
            let piece = g
                .ascending()
                .chain(g.descending())
                .find(|s| s.lo <= v && v <= s.hi)
                .unwrap();
            assert!((piece.slope * v + piece.offset - g.trial(v)).abs() < 1e-12);
            g.advance_on(v, &piece);
            full.advance(v);
            for (a, b) in g.plays().iter().zip(full.plays()) {
                assert!((a - b).abs() < 1e-12, "at {v}");
            }
            assert!((g.held() - full.held()).abs() < 1e-12);
            for s in g.ascending().chain(g.descending()) {
                for x in [s.lo, s.hi, 0.5 * (s.lo + s.hi)] {
                    if x.is_finite() {
                        assert!((s.slope * x + s.offset - g.trial(x)).abs() < 1e-12);
                    }
                }
            }
        }
    }

    #[test]
    fn bad_declarations_are_field_errors() {
        let e = PrandtlIshlinskii::new(0.0, &[0.0; MAX_PLAYS + 1], &[0.0; MAX_PLAYS + 1], None);
        assert_eq!(e.unwrap_err().field, "thresholds");
        let e = PrandtlIshlinskii::new(0.0, &[0.1, -0.2], &[0.0, 0.0], None).unwrap_err();
        assert_eq!(e.field, "thresholds[1]");
        let e = PrandtlIshlinskii::new(0.0, &[0.1, f64::INFINITY], &[0.0, 0.0], None);
        assert_eq!(e.unwrap_err().field, "thresholds[1]");
        let e = PrandtlIshlinskii::new(0.0, &[0.3, 0.2], &[0.0, 0.0], None).unwrap_err();
        assert!(e.bound.contains("ascending"), "{e}");
        let e = PrandtlIshlinskii::new(0.0, &[0.3], &[f64::NAN], None).unwrap_err();
        assert_eq!(e.field, "weights[0]");
        let e = PrandtlIshlinskii::new(0.0, &[0.3], &[0.1], Some(&[0.4])).unwrap_err();
        assert_eq!((e.field.as_str(), e.value.as_str()), ("initial[0]", "0.4"));
        let e = PrandtlIshlinskii::new(0.0, &[0.3, 0.4], &[0.1, 0.1], Some(&[0.3, -0.3]));
        assert_eq!(e.unwrap_err().field, "initial[1]");
        assert!(PrandtlIshlinskii::new(0.0, &[0.3, 0.4], &[0.1, 0.1], Some(&[0.3, 0.35])).is_ok());
    }

    proptest! {
        /// Rate independence and the order of the band edges, over random operators and
        /// inputs: the pieces' breakpoints stay sorted (to round-off), and a resampled
        /// input (each sample repeated) gives the same outputs.
        #[test]
        fn band_edges_stay_sorted_and_the_operator_is_rate_independent(
            steps in proptest::collection::vec(-1.0f64..1.0, 1..120),
            r in proptest::collection::vec(0.01f64..0.5, 1..12),
            w in proptest::collection::vec(-0.1f64..0.5, 12),
        ) {
            let mut th = Vec::new();
            let mut acc = 0.0;
            for dr in &r {
                acc += dr;
                th.push(acc);
            }
            let n = th.len();
            let mut g = PrandtlIshlinskii::new(1.0, &th, &w[..n], None).unwrap();
            let mut slow = g.clone();
            let mut v = 0.0;
            for s in steps {
                v += 2.0 * s;
                let y = g.step(&v);
                slow.step(&(0.5 * (v + (v - 2.0 * s))));
                slow.step(&v);
                prop_assert!((slow.step(&v) - y).abs() < 1e-12);
                let z = g.plays();
                for i in 1..n {
                    prop_assert!(z[i] + th[i] >= z[i - 1] + th[i - 1] - 1e-12);
                    prop_assert!(z[i] - th[i] <= z[i - 1] - th[i - 1] + 1e-12);
                }
            }
        }
    }
}
