//! Robustness sweeps: the closed loop run across the scenario's declared uncertainty set.
//!
//! A [`Sweep`] is a base scenario and its sampler ([`crate::sampling`]). Sample `i` is a
//! pure function of the sweep and `i`: its parameter values replace the base scenario's
//! fields, the scenario is checked and shares the base's time tables
//! ([`Scenario::with_spec`]: the joint reference, the feedforward `D1(r1)`, the unit
//! disturbance sines and the force reference are computed once per sweep), and the closed
//! loop runs keeping only [`Metrics`]. The result is a [`SampleRow`]: the values, the outcome
//! ([`OutcomeKind`], its time and a one-line detail) and the metrics. A true arm outside the
//! physical set (findings.md §4) is not run: its outcome is [`OutcomeKind::NonPhysical`],
//! counted like any other. Outcomes are data; nothing here fails once a sweep is built.
//!
//! [`Sweep::run_ordered`] runs a range of indices on a rayon pool and hands the rows to a
//! sink strictly in index order, so what the sink writes does not depend on the number of
//! threads. [`Shard`] splits the indices into disjoint contiguous parts. [`Aggregate`]
//! folds rows into a [`SweepReport`]: counts per outcome, quantiles of the errors over the
//! completed samples, the worst samples. [`Sweep::hash`] identifies a sweep (scenario,
//! uncertainty set, method, count, seed, library version) across processes and machines.

use crate::sampling::{method_name, Sampler, SamplingError};
use crate::scenario::{Scenario, ScenarioError, ScenarioSpec};
use crate::sim::{simulate, Metrics, Outcome};
use crate::uncertainty::{Method, Uncertain};
use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use thiserror::Error;

/// What became of one sample. The first seven are [`Outcome::kind`]s of a run; the last two
/// are samples that were not run. `IntegratorFailure` is a run without a verdict: the
/// numerics could not meet their tolerance, so it is counted apart from the system's
/// failures ([`OutcomeKind::is_failure`] is false for it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OutcomeKind {
    /// The horizon was reached.
    Completed,
    /// A state or signal became non-finite or passed its limit.
    Diverged,
    /// A finger's algebraic loop had no solution.
    NoLoopSolution,
    /// A finger's algebraic loop had several solutions.
    SeveralLoopSolutions,
    /// A finger's algebraic loop was singular (a continuum of solutions).
    LoopContinuum,
    /// A finger's pressure left its operating branch.
    OffBranch,
    /// The integrator could not meet its tolerance (no verdict on the system).
    IntegratorFailure,
    /// Skipped: the sampled true arm is not physical (findings.md §4).
    NonPhysical,
    /// Skipped: the sampled scenario fails another check (for instance `hand.beta = 1`).
    Invalid,
}

impl OutcomeKind {
    /// Every kind, in the order summaries list them.
    pub const ALL: [OutcomeKind; 9] = [
        OutcomeKind::Completed,
        OutcomeKind::Diverged,
        OutcomeKind::NoLoopSolution,
        OutcomeKind::SeveralLoopSolutions,
        OutcomeKind::LoopContinuum,
        OutcomeKind::OffBranch,
        OutcomeKind::IntegratorFailure,
        OutcomeKind::NonPhysical,
        OutcomeKind::Invalid,
    ];

    /// The machine name (`completed`, `diverged`, …, `non-physical`, `invalid`).
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Completed => "completed",
            OutcomeKind::Diverged => "diverged",
            OutcomeKind::NoLoopSolution => "no-loop-solution",
            OutcomeKind::SeveralLoopSolutions => "several-loop-solutions",
            OutcomeKind::LoopContinuum => "loop-continuum",
            OutcomeKind::OffBranch => "off-branch",
            OutcomeKind::IntegratorFailure => "integrator-failure",
            OutcomeKind::NonPhysical => "non-physical",
            OutcomeKind::Invalid => "invalid",
        }
    }

    /// The kind of a machine name.
    pub fn parse(name: &str) -> Option<OutcomeKind> {
        OutcomeKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The kind of a run's outcome.
    pub fn of(o: &Outcome) -> OutcomeKind {
        match o {
            Outcome::Completed { .. } => OutcomeKind::Completed,
            Outcome::Diverged { .. } => OutcomeKind::Diverged,
            Outcome::NoLoopSolution { .. } => OutcomeKind::NoLoopSolution,
            Outcome::SeveralLoopSolutions { .. } => OutcomeKind::SeveralLoopSolutions,
            Outcome::LoopContinuum { .. } => OutcomeKind::LoopContinuum,
            Outcome::OffBranch { .. } => OutcomeKind::OffBranch,
            Outcome::IntegratorFailure { .. } => OutcomeKind::IntegratorFailure,
        }
    }

    /// A run that did not reach its horizon because of the modelled system (a verdict on
    /// the controller); an integrator failure is not one.
    pub fn is_failure(self) -> bool {
        !matches!(
            self,
            OutcomeKind::Completed
                | OutcomeKind::IntegratorFailure
                | OutcomeKind::NonPhysical
                | OutcomeKind::Invalid
        )
    }

    /// A run that ended without a verdict: the integrator could not meet its tolerance.
    pub fn is_unresolved(self) -> bool {
        self == OutcomeKind::IntegratorFailure
    }

    /// A sample that was not run.
    pub fn is_skipped(self) -> bool {
        matches!(self, OutcomeKind::NonPhysical | OutcomeKind::Invalid)
    }

    /// The kind of a sample that was not run because its scenario was rejected with `e`:
    /// [`OutcomeKind::NonPhysical`] for a true arm outside the physical set, else
    /// [`OutcomeKind::Invalid`].
    pub fn of_rejected(e: &ScenarioError) -> OutcomeKind {
        match e {
            ScenarioError::NonPhysical { .. } => OutcomeKind::NonPhysical,
            _ => OutcomeKind::Invalid,
        }
    }
}

/// The figures kept of one sample's run.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleMetrics {
    /// `max ‖p − p_d‖`, m.
    pub endpoint_error_max: f64,
    /// RMS of `‖p − p_d‖`, m.
    pub endpoint_error_rms: f64,
    /// `‖p − p_d‖` at the last recorded sample, m.
    pub endpoint_error_final: f64,
    /// `max |F_i − r2|` over the fingers and all samples, N.
    pub force_error_max: f64,
    /// `max |F_i − r2|` over the fingers for `t ≥ settle_time`, N; `None` if the run
    /// stopped before `settle_time`.
    pub force_error_max_settled: Option<f64>,
    /// Per finger, `max |F_i − r2|` for `t ≥ settle_time`, N (empty if the run stopped
    /// before `settle_time`).
    pub finger_force_error_max_settled: Vec<f64>,
    /// `max_k |τ_j(t_k)|` per joint, N·m.
    pub torque_peak: [f64; 2],
}

impl SampleMetrics {
    /// The figures of `m`, recorded at step `h` (s); `None` if nothing was recorded.
    pub fn from_metrics(m: &Metrics, h: f64) -> Option<SampleMetrics> {
        if m.samples == 0 {
            return None;
        }
        let settled = m.reached_settle_time(h);
        Some(SampleMetrics {
            endpoint_error_max: m.endpoint_error_max,
            endpoint_error_rms: m.endpoint_error_rms,
            endpoint_error_final: m.endpoint_error_final,
            force_error_max: m.force_error_max,
            force_error_max_settled: settled.then_some(m.force_error_max_settled),
            finger_force_error_max_settled: if settled {
                m.fingers
                    .iter()
                    .map(|f| f.force_error_max_settled)
                    .collect()
            } else {
                Vec::new()
            },
            torque_peak: m.torque_peak,
        })
    }
}

/// One sample: its index, parameter values, outcome and metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleRow {
    /// The sample index.
    pub index: u64,
    /// The value of each uncertain parameter, in declaration order (the field's unit).
    pub values: Vec<f64>,
    /// What became of it.
    pub kind: OutcomeKind,
    /// When the run ended, s (`None` for a skipped sample).
    pub t: Option<f64>,
    /// One line naming the part, finger or bound; empty for a completed run. Never holds a
    /// comma, a double quote or a line break.
    pub detail: String,
    /// The metrics, if the run recorded any sample.
    pub metrics: Option<SampleMetrics>,
}

/// Why a sweep cannot be built. Found before any sample runs.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SweepError {
    /// The sample count or the method's settings are wrong.
    #[error("{0}")]
    Sampling(#[from] SamplingError),
    /// The uncertainty declaration is invalid.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// A parameter reaches a value that no scenario accepts.
    #[error(
        "`uncertainty.parameters[{index}]` (`{name}`) reaches {value:?}, which the scenario rejects: {reason}"
    )]
    OutOfBounds {
        /// The parameter's position in the declaration.
        index: usize,
        /// Its name.
        name: String,
        /// The value it reaches.
        value: f64,
        /// What the scenario check says.
        reason: String,
    },
}

/// A scenario swept across its uncertainty set; see the module docs.
#[derive(Debug, Clone)]
pub struct Sweep {
    base: Scenario,
    params: Vec<Uncertain>,
    sampler: Sampler,
    hash: u64,
}

/// A sweep's identity: FNV-1a (64 bit) of a canonical text of the library version, the
/// sample count, the seed and the whole scenario as JSON (uncertainty set, method and
/// levels included). Independent of the Rust version, the platform and the thread count.
pub fn sweep_hash(spec: &ScenarioSpec, samples: u64, seed: u64) -> u64 {
    let json = serde_json::to_string(spec).expect("a scenario serializes");
    let text = format!(
        "armhand-sweep/1\nlibrary={}\nsamples={samples}\nseed={seed}\nscenario={json}\n",
        env!("CARGO_PKG_VERSION")
    );
    fnv1a64(text.as_bytes())
}

/// 64-bit FNV-1a.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

impl Sweep {
    /// A sweep of `base` across its declared uncertainty set, by the method and levels of
    /// its `[uncertainty]`; `samples` as for [`Sampler::new`]. Every value a parameter can
    /// reach at its bounds (and every listed, corner or grid value) is checked against the
    /// scenario's bounds first, alone; only the physicality of the true arm, which depends on
    /// the three `δ` together, is left to each sample (skipped and counted).
    pub fn new(base: Scenario, samples: Option<u64>, seed: u64) -> Result<Sweep, SweepError> {
        let spec = base.spec();
        let params = spec
            .uncertainty
            .resolve(spec.hand.fingers.len())
            .map_err(ScenarioError::from)?;
        let sampler = Sampler::new(
            &params,
            spec.uncertainty.method,
            spec.uncertainty.levels,
            samples,
            seed,
        )?;
        for (j, u) in params.iter().enumerate() {
            for v in sampler.extremes(j) {
                let mut s = spec.clone();
                u.id.set(&mut s, v);
                match s.validate() {
                    Ok(()) | Err(ScenarioError::NonPhysical { .. }) => {}
                    Err(e) => {
                        return Err(SweepError::OutOfBounds {
                            index: j,
                            name: u.id.name(),
                            value: v,
                            reason: e.to_string(),
                        })
                    }
                }
            }
        }
        let hash = sweep_hash(spec, sampler.len(), seed);
        Ok(Sweep {
            base,
            params,
            sampler,
            hash,
        })
    }

    /// The base scenario.
    pub fn base(&self) -> &Scenario {
        &self.base
    }

    /// The uncertain parameters, in order.
    pub fn parameters(&self) -> &[Uncertain] {
        &self.params
    }

    /// The parameters' names, in order.
    pub fn parameter_names(&self) -> Vec<String> {
        self.params.iter().map(|u| u.id.name()).collect()
    }

    /// The number of samples.
    pub fn len(&self) -> u64 {
        self.sampler.len()
    }

    /// Whether the sweep has no sample (never: it has at least one).
    pub fn is_empty(&self) -> bool {
        self.sampler.is_empty()
    }

    /// The sampling method.
    pub fn method(&self) -> Method {
        self.sampler.method()
    }

    /// The method's name.
    pub fn method_name(&self) -> &'static str {
        method_name(self.sampler.method())
    }

    /// The base seed.
    pub fn seed(&self) -> u64 {
        self.sampler.seed()
    }

    /// The sweep's identity ([`sweep_hash`]).
    pub fn hash(&self) -> u64 {
        self.hash
    }

    /// Sample `index`'s parameter values.
    pub fn point(&self, index: u64) -> Vec<f64> {
        self.sampler.point(index)
    }

    /// The whole scenario of sample `index` (the base with the sampled values), for a
    /// single run with full output.
    pub fn spec_at(&self, index: u64) -> ScenarioSpec {
        let mut spec = self.base.spec().clone();
        for (u, v) in self.params.iter().zip(self.point(index)) {
            u.id.set(&mut spec, v);
        }
        spec
    }

    /// Runs sample `index`: metrics only, no trajectory.
    pub fn run_sample(&self, index: u64) -> SampleRow {
        self.run_sample_metrics(index).0
    }

    /// Runs sample `index` again with the error-controlled integrator at tolerances
    /// `factor` times tighter ([`crate::verify::tightened`]); the sample periods, and so the
    /// controllers, are unchanged. A verdict that changes was the integrator's.
    pub fn verify_sample(&self, index: u64, factor: f64) -> SampleRow {
        self.run_sample_with(index, |s| *s = crate::verify::tightened(s, factor))
            .0
    }

    /// Runs sample `index` like [`Sweep::run_sample`], and also returns the run's whole
    /// [`Metrics`] (per-finger pressures included; `None` for a skipped sample).
    pub fn run_sample_metrics(&self, index: u64) -> (SampleRow, Option<Metrics>) {
        self.run_sample_with(index, |_| {})
    }

    fn run_sample_with(
        &self,
        index: u64,
        adjust: impl Fn(&mut ScenarioSpec),
    ) -> (SampleRow, Option<Metrics>) {
        let values = self.point(index);
        let mut spec = self.base.spec().clone();
        for (u, &v) in self.params.iter().zip(&values) {
            u.id.set(&mut spec, v);
        }
        adjust(&mut spec);
        let skipped = |kind, detail: String| {
            let row = SampleRow {
                index,
                values: values.clone(),
                kind,
                t: None,
                detail: clean(&detail),
                metrics: None,
            };
            (row, None)
        };
        let sc = match self.base.with_spec(spec) {
            Ok(sc) => sc,
            Err(e) => {
                let detail = match &e {
                    ScenarioError::NonPhysical { bound, .. } => non_physical_detail(bound),
                    e => e.to_string(),
                };
                return skipped(OutcomeKind::of_rejected(&e), detail);
            }
        };
        let mut m = Metrics::for_scenario(&sc);
        let outcome = simulate(&sc, &mut m);
        let metrics = SampleMetrics::from_metrics(&m, sc.step());
        let row = SampleRow {
            index,
            kind: OutcomeKind::of(&outcome),
            t: Some(outcome.t()),
            detail: clean(&outcome_detail(&outcome)),
            metrics,
            values,
        };
        (row, Some(m))
    }

    /// Runs the samples of `range` on `pool` (each of its threads takes the next index as it
    /// becomes free) and calls `sink` with each row in increasing index order, on the
    /// calling thread, as soon as every lower index has been handed over. A sink error stops
    /// the workers (samples in flight are dropped) and is returned.
    ///
    /// # Panics
    ///
    /// If `range` reaches past [`Sweep::len`].
    pub fn run_ordered<E>(
        &self,
        pool: &rayon::ThreadPool,
        range: Range<u64>,
        sink: impl FnMut(SampleRow) -> Result<(), E>,
    ) -> Result<(), E> {
        self.run_ordered_with(pool, range, |i| self.run_sample(i), sink)
    }

    /// The per-sample runner behind [`Sweep::run_ordered`], for any job on a sample:
    /// `job(i)` runs sample `i` (for instance every row of a comparison,
    /// [`crate::compare::run_sample`]) on `pool`, and `sink` receives the results strictly
    /// in increasing index order, on the calling thread, as [`Sweep::run_ordered`] says.
    ///
    /// # Panics
    ///
    /// If `range` reaches past [`Sweep::len`].
    pub fn run_ordered_with<T: Send, E>(
        &self,
        pool: &rayon::ThreadPool,
        range: Range<u64>,
        job: impl Fn(u64) -> T + Sync,
        mut sink: impl FnMut(T) -> Result<(), E>,
    ) -> Result<(), E> {
        assert!(range.end <= self.len(), "range past the sweep's samples");
        if range.is_empty() {
            return Ok(());
        }
        let next = AtomicU64::new(range.start);
        let stop = AtomicBool::new(false);
        let threads = pool.current_num_threads().max(1);
        let (tx, rx) = std::sync::mpsc::sync_channel::<(u64, T)>(4 * threads);
        let (next, stop, end, job) = (&next, &stop, range.end, &job);
        std::thread::scope(|scope| {
            scope.spawn(move || {
                pool.broadcast(|_| {
                    let tx = tx.clone();
                    while !stop.load(Ordering::Relaxed) {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= end || tx.send((i, job(i))).is_err() {
                            break;
                        }
                    }
                });
            });
            let mut pending: BTreeMap<u64, T> = BTreeMap::new();
            let mut want = range.start;
            for (i, row) in rx {
                pending.insert(i, row);
                while let Some(r) = pending.remove(&want) {
                    if let Err(e) = sink(r) {
                        stop.store(true, Ordering::Relaxed);
                        return Err(e);
                    }
                    want += 1;
                }
            }
            Ok(())
        })
    }
}

/// The part, finger or quantity an outcome names, on one line without commas.
fn outcome_detail(o: &Outcome) -> String {
    match o {
        Outcome::Completed { .. } => String::new(),
        Outcome::Diverged {
            part,
            quantity,
            value,
            limit,
            ..
        } => match (value, limit) {
            (Some(v), Some(l)) => format!("{part} {quantity} = {v:e} exceeds {l:e}"),
            _ => format!("{part} {quantity} not finite"),
        },
        Outcome::NoLoopSolution { finger, .. } => format!("finger {finger}: no solution"),
        Outcome::SeveralLoopSolutions { finger, forces, .. } => {
            format!("finger {finger}: {} solutions", forces.len())
        }
        Outcome::LoopContinuum { finger, .. } => format!("finger {finger}: continuum"),
        Outcome::OffBranch {
            finger,
            pressure,
            branch,
            ..
        } => format!(
            "finger {finger}: pressure {pressure:e} kPa left the {} branch",
            branch.name()
        ),
        Outcome::IntegratorFailure {
            step,
            error,
            reason,
            ..
        } => format!(
            "{}: step {step:e} s; error {}",
            reason.describe(),
            error.map_or("not finite".to_string(), |e| format!("{e:e}"))
        ),
    }
}

/// The inequality a non-physical arm violates, from the scenario check's message.
fn non_physical_detail(bound: &str) -> String {
    // "needs Z3 (Z1 − Z3) > Z2² for …; Z = (…) gives Z3 (Z1 − Z3) − Z2² = -1.2e-3"
    let needs = bound
        .strip_prefix("needs ")
        .and_then(|s| s.split(" for ").next())
        .unwrap_or(bound);
    match bound.rsplit_once(" gives ") {
        Some((_, figure)) => format!("violates {needs}: {figure}"),
        None => format!("violates {needs}"),
    }
}

/// One line without commas, double quotes or line breaks, so a CSV field needs no quoting.
fn clean(s: &str) -> String {
    s.chars()
        .map(|c| match c {
            ',' => ';',
            '"' => '\'',
            '\n' | '\r' => ' ',
            c => c,
        })
        .collect()
}

/// Why a shard specification is wrong.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ShardError {
    /// Not of the form `K/N` with two whole numbers.
    #[error("shard `{text}`: expected K/N with whole numbers 1 ≤ K ≤ N (for example 2/8)")]
    Malformed {
        /// What was given.
        text: String,
    },
    /// `K` or `N` is zero.
    #[error("shard {k}/{n}: K and N count from 1 (1 ≤ K ≤ N)")]
    Zero {
        /// K.
        k: u64,
        /// N.
        n: u64,
    },
    /// `K > N`.
    #[error("shard {k}/{n}: K must be ≤ N")]
    PastLast {
        /// K.
        k: u64,
        /// N.
        n: u64,
    },
}

/// Part `k` of `n` of a sweep: the contiguous indices `⌊(k−1)S/n⌋ .. ⌊kS/n⌋` of `S` samples.
/// The parts are disjoint and cover every index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Shard {
    /// Which part, `1 ≤ k ≤ n`.
    pub k: u64,
    /// How many parts.
    pub n: u64,
}

impl Shard {
    /// The whole sweep, `1/1`.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };

    /// A checked shard.
    pub fn new(k: u64, n: u64) -> Result<Shard, ShardError> {
        if k == 0 || n == 0 {
            Err(ShardError::Zero { k, n })
        } else if k > n {
            Err(ShardError::PastLast { k, n })
        } else {
            Ok(Shard { k, n })
        }
    }

    /// Parses `K/N`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError::Malformed {
            text: text.to_string(),
        };
        let (k, n) = text.trim().split_once('/').ok_or_else(bad)?;
        let num = |s: &str| {
            let s = s.trim();
            if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
                return Err(bad());
            }
            s.parse::<u64>().map_err(|_| bad())
        };
        Shard::new(num(k)?, num(n)?)
    }

    /// This part's indices among `total` samples.
    pub fn range(&self, total: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(total) / u128::from(self.n)) as u64;
        at(self.k - 1)..at(self.k)
    }

    /// Whether it is the whole sweep.
    pub fn is_whole(&self) -> bool {
        self.n == 1
    }
}

impl core::fmt::Display for Shard {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl core::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Shard, ShardError> {
        Shard::parse(s)
    }
}

/// Median, 95 %, 99 % and largest value of a sample of numbers, by the nearest-rank rule
/// (the `q`-quantile is the smallest value with at least a fraction `q` of the values at or
/// below it: always one of the values, no interpolation).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Quantiles {
    /// How many values.
    pub count: u64,
    /// 50 %.
    pub median: f64,
    /// 95 %.
    pub p95: f64,
    /// 99 %.
    pub p99: f64,
    /// The largest.
    pub max: f64,
}

/// The nearest-rank `q`-quantile of `sorted` (ascending, not empty), `0 < q ≤ 1`: the value
/// of rank `⌈q n⌉` (clamped to `1..=n`), always one of the values, never interpolated. For
/// the interpolated definition see [`crate::identify::quantile_linear`].
pub fn quantile_nearest_rank(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    sorted[rank - 1]
}

impl Quantiles {
    /// The quantiles of `values` (sorted in place); `None` if it is empty.
    pub fn of(values: &mut [f64]) -> Option<Quantiles> {
        if values.is_empty() {
            return None;
        }
        values.sort_unstable_by(f64::total_cmp);
        Some(Quantiles {
            count: values.len() as u64,
            median: quantile_nearest_rank(values, 0.5),
            p95: quantile_nearest_rank(values, 0.95),
            p99: quantile_nearest_rank(values, 0.99),
            max: values[values.len() - 1],
        })
    }
}

/// Folds sample rows into a [`SweepReport`]. Memory: four numbers per completed sample.
#[derive(Debug, Clone, Default)]
pub struct Aggregate {
    total: u64,
    counts: [u64; 9],
    endpoint_max: Vec<f64>,
    endpoint_rms: Vec<f64>,
    force_max: Vec<f64>,
    force_settled: Vec<f64>,
    first_failure: Option<SampleRow>,
    worst_endpoint: Option<SampleRow>,
    worst_force: Option<SampleRow>,
}

/// The figures of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepReport {
    /// Samples counted.
    pub total: u64,
    /// How many samples had each outcome, in [`OutcomeKind::ALL`]'s order (zeros included).
    pub counts: Vec<(OutcomeKind, u64)>,
    /// Over the completed samples: `endpoint_error_max`, m.
    pub endpoint_error_max: Option<Quantiles>,
    /// Over the completed samples: `endpoint_error_rms`, m.
    pub endpoint_error_rms: Option<Quantiles>,
    /// Over the completed samples: `force_error_max`, N.
    pub force_error_max: Option<Quantiles>,
    /// Over the completed samples: `force_error_max_settled`, N.
    pub force_error_max_settled: Option<Quantiles>,
    /// The run that failed first (lowest index), if any did.
    pub first_failure: Option<SampleRow>,
    /// The completed sample with the largest `endpoint_error_max` (lowest index on ties).
    pub worst_endpoint: Option<SampleRow>,
    /// The completed sample with the largest `force_error_max_settled` (lowest index on ties).
    pub worst_force: Option<SampleRow>,
}

impl SweepReport {
    /// The sample to look at first: the first failed run if any run failed, else the
    /// completed sample with the largest endpoint error; `None` if every sample was skipped.
    pub fn worst(&self) -> Option<&SampleRow> {
        self.first_failure.as_ref().or(self.worst_endpoint.as_ref())
    }

    /// How many samples had outcome `kind`.
    pub fn count(&self, kind: OutcomeKind) -> u64 {
        self.counts
            .iter()
            .find(|(k, _)| *k == kind)
            .map_or(0, |(_, c)| *c)
    }

    /// How many runs failed (every failure outcome together).
    pub fn failed(&self) -> u64 {
        self.counts
            .iter()
            .filter(|(k, _)| k.is_failure())
            .map(|(_, c)| c)
            .sum()
    }

    /// How many runs ended without a verdict (integrator failures).
    pub fn unresolved(&self) -> u64 {
        self.count(OutcomeKind::IntegratorFailure)
    }

    /// How many samples were skipped (not run: non-physical, or rejected as a scenario).
    pub fn skipped(&self) -> u64 {
        self.counts
            .iter()
            .filter(|(k, _)| k.is_skipped())
            .map(|(_, c)| c)
            .sum()
    }
}

/// Replaces `slot` by `row` when `row`'s `key` is larger, or equal at a lower index.
fn keep_largest(slot: &mut Option<SampleRow>, row: &SampleRow, key: impl Fn(&SampleRow) -> f64) {
    let better = match slot {
        None => true,
        Some(cur) => {
            let (a, b) = (key(row), key(cur));
            a > b || (a == b && row.index < cur.index)
        }
    };
    if better {
        *slot = Some(row.clone());
    }
}

impl Aggregate {
    /// An empty aggregate.
    pub fn new() -> Aggregate {
        Aggregate::default()
    }

    /// Counts one row.
    pub fn push(&mut self, row: &SampleRow) {
        self.total += 1;
        let slot = OutcomeKind::ALL
            .iter()
            .position(|k| *k == row.kind)
            .expect("listed");
        self.counts[slot] += 1;
        if row.kind.is_failure() {
            if self
                .first_failure
                .as_ref()
                .is_none_or(|f| row.index < f.index)
            {
                self.first_failure = Some(row.clone());
            }
            return;
        }
        let (OutcomeKind::Completed, Some(m)) = (row.kind, &row.metrics) else {
            return;
        };
        self.endpoint_max.push(m.endpoint_error_max);
        self.endpoint_rms.push(m.endpoint_error_rms);
        self.force_max.push(m.force_error_max);
        let settled = |r: &SampleRow| {
            r.metrics
                .as_ref()
                .and_then(|m| m.force_error_max_settled)
                .unwrap_or(f64::NEG_INFINITY)
        };
        if let Some(s) = m.force_error_max_settled {
            self.force_settled.push(s);
            keep_largest(&mut self.worst_force, row, settled);
        }
        keep_largest(&mut self.worst_endpoint, row, |r| {
            r.metrics
                .as_ref()
                .map_or(f64::NEG_INFINITY, |m| m.endpoint_error_max)
        });
    }

    /// The report.
    pub fn finish(mut self) -> SweepReport {
        SweepReport {
            total: self.total,
            counts: OutcomeKind::ALL.iter().copied().zip(self.counts).collect(),
            endpoint_error_max: Quantiles::of(&mut self.endpoint_max),
            endpoint_error_rms: Quantiles::of(&mut self.endpoint_rms),
            force_error_max: Quantiles::of(&mut self.force_max),
            force_error_max_settled: Quantiles::of(&mut self.force_settled),
            first_failure: self.first_failure,
            worst_endpoint: self.worst_endpoint,
            worst_force: self.worst_force,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_are_disjoint_and_cover() {
        for total in [0u64, 1, 7, 100, 1001] {
            for n in 1..=9u64 {
                let mut next = 0;
                for k in 1..=n {
                    let r = Shard::new(k, n).unwrap().range(total);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, total);
            }
        }
        assert_eq!(Shard::parse("2/8"), Ok(Shard { k: 2, n: 8 }));
        assert!(matches!(Shard::parse("0/3"), Err(ShardError::Zero { .. })));
        assert!(matches!(
            Shard::parse("4/3"),
            Err(ShardError::PastLast { .. })
        ));
        for bad in ["", "3", "a/b", "1/", "/2", "-1/2", "1/2/3", "+1/2"] {
            assert!(
                matches!(Shard::parse(bad), Err(ShardError::Malformed { .. })),
                "{bad}"
            );
        }
    }

    #[test]
    fn nearest_rank_quantiles() {
        let mut v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        let q = Quantiles::of(&mut v).unwrap();
        assert_eq!((q.median, q.p95, q.p99, q.max), (50.0, 95.0, 99.0, 100.0));
        assert_eq!(quantile_nearest_rank(&[3.0], 0.5), 3.0);
        assert!(Quantiles::of(&mut []).is_none());
    }

    #[test]
    fn fnv_matches_its_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn details_never_need_csv_quoting() {
        assert_eq!(clean("a, \"b\"\nc"), "a; 'b' c");
        let d = non_physical_detail(
            "needs Z3 (Z1 − Z3) > Z2² for M(θ) to be positive definite at every θ; \
             Z = (1, 2, 3) gives Z3 (Z1 − Z3) − Z2² = -1e-3",
        );
        assert_eq!(d, "violates Z3 (Z1 − Z3) > Z2²: Z3 (Z1 − Z3) − Z2² = -1e-3");
    }
}
