//! Robustness sweeps: the closed loop run across the scenario's declared uncertainty set.
//!
//! A [`Sweep`] is a base scenario and its sampler ([`crate::analysis::sweep::sampling`]). Sample `i` is a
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

pub use crate::simulation::outcome::OutcomeKind;
pub mod sampling;
pub mod stats;

pub use stats::{quantile_nearest_rank, Aggregate, Quantiles, SweepReport};

use crate::scenario::uncertainty::{Method, Uncertain};
use crate::scenario::{Scenario, ScenarioError, ScenarioSpec};
use crate::simulation::{run_in_lanes, simulate, Metrics, Outcome, Simulator};
use sampling::{Sampler, SamplingError};
use std::collections::BTreeMap;
use std::ops::Range;
use std::panic::AssertUnwindSafe;
use thiserror::Error;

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
        // The same comparison `Metrics` makes for each sample.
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
    /// A lane width outside [`crate::numerics::lanes::SUPPORTED_WIDTHS`].
    #[error("lane width {0} is not supported: it must be one of 1, 2, 4")]
    Lanes(usize),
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
        reason: Box<ScenarioError>,
    },
}

/// The rows and metrics of a block of samples, in index order ([`Sweep::run_block`]).
pub type Block = Vec<(SampleRow, Option<Metrics>)>;

/// A scenario swept across its uncertainty set; see the module docs.
#[derive(Debug, Clone)]
pub struct Sweep {
    base: Scenario,
    params: Vec<Uncertain>,
    sampler: Sampler,
    hash: u64,
    lanes: usize,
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
                            reason: Box::new(e),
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
            lanes: crate::numerics::lanes::DEFAULT_WIDTH,
        })
    }

    /// The same sweep run `lanes` samples side by side ([`crate::simulation::run_in_lanes`]): one
    /// of [`crate::numerics::lanes::SUPPORTED_WIDTHS`] (by default [`crate::numerics::lanes::DEFAULT_WIDTH`]). The rows are the same
    /// to the bit whatever the width; only the time differs.
    pub fn with_lanes(mut self, lanes: usize) -> Result<Sweep, SweepError> {
        if !crate::numerics::lanes::SUPPORTED_WIDTHS.contains(&lanes) {
            return Err(SweepError::Lanes(lanes));
        }
        self.lanes = lanes;
        Ok(self)
    }

    /// How many samples run side by side.
    pub fn lanes(&self) -> usize {
        self.lanes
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
        self.sampler.method().name()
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
    /// `factor` times tighter ([`crate::simulation::verify::tightened`]); the sample periods, and so the
    /// controllers, are unchanged. A verdict that changes was the integrator's.
    pub fn verify_sample(&self, index: u64, factor: f64) -> SampleRow {
        self.run_sample_with(index, |s| {
            *s = crate::simulation::verify::tightened(s, factor)
        })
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
        match self.prepare(index, adjust) {
            Err(row) => (*row, None),
            Ok((values, sc)) => {
                let mut m = Metrics::for_scenario(&sc);
                let outcome = simulate(&sc, &mut m);
                Self::row(index, values, &outcome, m, &sc)
            }
        }
    }

    /// Sample `index`'s values and scenario (adjusted by `adjust`), or its row if it is
    /// skipped (non-physical or invalid).
    fn prepare(
        &self,
        index: u64,
        adjust: impl Fn(&mut ScenarioSpec),
    ) -> Result<(Vec<f64>, Scenario), Box<SampleRow>> {
        let values = self.point(index);
        let mut spec = self.base.spec().clone();
        for (u, &v) in self.params.iter().zip(&values) {
            u.id.set(&mut spec, v);
        }
        adjust(&mut spec);
        let skipped = |kind, detail: String| {
            Box::new(SampleRow {
                index,
                values: values.clone(),
                kind,
                t: None,
                detail: clean(&detail),
                metrics: None,
            })
        };
        match self.base.with_spec(spec) {
            Ok(sc) => Ok((values, sc)),
            Err(ScenarioError::NonPhysical(e)) => {
                Err(skipped(OutcomeKind::NonPhysical, e.violation()))
            }
            Err(e) => Err(skipped(OutcomeKind::Invalid, e.to_string())),
        }
    }

    /// The row of a sample that ran.
    fn row(
        index: u64,
        values: Vec<f64>,
        outcome: &Outcome,
        m: Metrics,
        sc: &Scenario,
    ) -> (SampleRow, Option<Metrics>) {
        let metrics = SampleMetrics::from_metrics(&m, sc.step());
        let row = SampleRow {
            index,
            kind: OutcomeKind::of(outcome),
            t: Some(outcome.t()),
            detail: clean(&outcome.detail()),
            metrics,
            values,
        };
        (row, Some(m))
    }

    /// Runs the samples of `range` in [`Sweep::lanes`] lanes and returns their rows and
    /// metrics in index order: the same, to the bit, as [`Sweep::run_sample_metrics`] of
    /// each index, whatever the lane width and the range.
    ///
    /// # Panics
    ///
    /// If `range` reaches past [`Sweep::len`].
    pub fn run_block(&self, range: Range<u64>) -> Vec<(SampleRow, Option<Metrics>)> {
        assert!(range.end <= self.len(), "range past the sweep's samples");
        match self.lanes {
            1 => self.run_block_in::<f64>(range),
            2 => self.run_block_in::<wide::f64x2>(range),
            _ => self.run_block_in::<wide::f64x4>(range),
        }
    }

    fn run_block_in<T: crate::numerics::lanes::Lanes>(
        &self,
        range: Range<u64>,
    ) -> Vec<(SampleRow, Option<Metrics>)> {
        let start = range.start;
        let mut out: Vec<Option<(SampleRow, Option<Metrics>)>> =
            range.clone().map(|_| None).collect();
        let mut runs = Vec::new();
        for i in range {
            match self.prepare(i, |_| {}) {
                Ok((values, sc)) => runs.push((i, values, sc)),
                Err(row) => out[(i - start) as usize] = Some((*row, None)),
            }
        }
        let mut queue = runs.iter();
        run_in_lanes::<T, _, _, _, _>(
            || {
                queue.next().map(|(i, values, sc)| {
                    (
                        Simulator::new(sc),
                        Metrics::for_scenario(sc),
                        (*i, values, sc),
                    )
                })
            },
            |(i, values, sc), outcome, m| {
                out[(i - start) as usize] = Some(Self::row(i, values.clone(), &outcome, m, sc));
            },
        );
        out.into_iter()
            .map(|r| r.expect("every sample of the block ran or was skipped"))
            .collect()
    }

    /// Runs the samples of `range` on `pool` (each of its threads takes the next sample as it
    /// becomes free) and calls `sink` with each row in increasing index order, on the
    /// calling thread, as soon as every lower index has been handed over. A sink error stops
    /// the sweep (no further sample starts; the few in flight finish and are dropped) and is
    /// returned.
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
        let threads = pool.current_num_threads();
        let (blocks, job) = self.block_jobs(range);
        pool.in_place_scope(|s| self.ordered_in(s, threads, blocks, &job, Self::unblock(sink)))
    }

    /// How many samples a task runs, in [`Sweep::lanes`] lanes: enough that a lane whose
    /// run ends early is refilled many times before the block drains.
    fn block_len(&self) -> u64 {
        16 * self.lanes as u64
    }

    /// `range` cut into the blocks a task runs in lanes ([`Sweep::run_block`]), in order.
    pub fn blocks(&self, range: Range<u64>) -> impl Iterator<Item = Range<u64>> + '_ {
        let b = self.block_len();
        let end = range.end;
        range
            .step_by(b as usize)
            .map(move |lo| lo..(lo + b).min(end))
    }

    /// `range` cut into blocks of [`Sweep::block_len`] (their indices, from 0) and the job
    /// that runs block `b` ([`Sweep::run_block`]).
    fn block_jobs(&self, range: Range<u64>) -> (Range<u64>, impl Fn(u64) -> Block + Sync + '_) {
        assert!(range.end <= self.len(), "range past the sweep's samples");
        let b = self.block_len();
        let (start, end) = (range.start, range.end.max(range.start));
        let job = move |k: u64| {
            let lo = start + k * b;
            self.run_block(lo..(lo + b).min(end))
        };
        (0..(end - start).div_ceil(b), job)
    }

    /// A row sink as a sink of blocks.
    fn unblock<E>(
        mut sink: impl FnMut(SampleRow) -> Result<(), E>,
    ) -> impl FnMut(Block) -> Result<(), E> {
        move |rows| {
            for (row, _) in rows {
                sink(row)?;
            }
            Ok(())
        }
    }

    /// The per-sample runner behind [`Sweep::run_ordered`], for any job on a sample:
    /// `job(i)` runs sample `i` (for instance every row of a comparison,
    /// [`crate::analysis::compare::run_sample`]) on `pool`, and `sink` receives the results strictly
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
        sink: impl FnMut(T) -> Result<(), E>,
    ) -> Result<(), E> {
        assert!(range.end <= self.len(), "range past the sweep's samples");
        let threads = pool.current_num_threads();
        pool.in_place_scope(|s| self.ordered_in(s, threads, range, &job, sink))
    }

    /// [`Sweep::run_ordered_with`] for a job on a block of samples: `range` is cut into
    /// [`Sweep::blocks`], `job(block)` runs one block (its samples side by side in
    /// [`Sweep::lanes`] lanes, for instance every row of a comparison,
    /// [`crate::analysis::compare::run_block`]) and returns one result per sample in index order, and
    /// `sink` receives them strictly in increasing index order, on the calling thread.
    ///
    /// # Panics
    ///
    /// If `range` reaches past [`Sweep::len`].
    pub fn run_ordered_blocks<T: Send, E>(
        &self,
        pool: &rayon::ThreadPool,
        range: Range<u64>,
        job: impl Fn(Range<u64>) -> Vec<T> + Sync,
        mut sink: impl FnMut(T) -> Result<(), E>,
    ) -> Result<(), E> {
        assert!(range.end <= self.len(), "range past the sweep's samples");
        let threads = pool.current_num_threads();
        let b = self.block_len();
        let (start, end) = (range.start, range.end.max(range.start));
        let block = |k: u64| {
            let lo = start + k * b;
            job(lo..(lo + b).min(end))
        };
        let blocks = 0..(end - start).div_ceil(b);
        pool.in_place_scope(|s| {
            self.ordered_in(s, threads, blocks, &block, |rows: Vec<T>| {
                rows.into_iter().try_for_each(&mut sink)
            })
        })
    }

    /// [`Sweep::run_ordered`] on the rayon pool the caller runs in: the pool whose
    /// `install` the call is inside, otherwise rayon's global pool (which rayon builds on
    /// first use, unless the embedder built it with `ThreadPoolBuilder::build_global`). The
    /// library builds no pool. Called from one of the pool's own threads, that thread runs
    /// samples too while it waits for the next row, so a pool of one thread does not stall.
    ///
    /// ```
    /// use armhand::{Aggregate, Scenario, ScenarioSpec, Sweep};
    ///
    /// let mut spec = ScenarioSpec::default(); // the paper's uncertainty set
    /// spec.simulation.horizon = 0.1; // s, to keep the example short
    /// spec.simulation.settle_time = 0.05;
    /// let sweep = Sweep::new(Scenario::resolve(spec)?, Some(4), 7)?;
    /// let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build()?;
    /// let mut agg = Aggregate::new();
    /// pool.install(|| {
    ///     sweep.run_ordered_current(0..sweep.len(), |row| {
    ///         agg.push(&row);
    ///         Ok::<(), std::convert::Infallible>(())
    ///     })
    /// })?;
    /// assert_eq!(agg.finish().total, 4);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Panics
    ///
    /// If `range` reaches past [`Sweep::len`].
    pub fn run_ordered_current<E>(
        &self,
        range: Range<u64>,
        sink: impl FnMut(SampleRow) -> Result<(), E>,
    ) -> Result<(), E> {
        let threads = rayon::current_num_threads();
        let (blocks, job) = self.block_jobs(range);
        rayon::in_place_scope(|s| self.ordered_in(s, threads, blocks, &job, Self::unblock(sink)))
    }

    /// The ordered run on scope `s` of a pool of `threads` threads: one task per job index of
    /// `range` (a sample, or a block of them), at most `4 × threads` of them started and not yet handed to `sink`, so memory stays
    /// bounded however far the fastest sample runs ahead of the slowest.
    fn ordered_in<'s, T: Send + 's, E>(
        &'s self,
        s: &rayon::Scope<'s>,
        threads: usize,
        range: Range<u64>,
        job: &'s (impl Fn(u64) -> T + Sync),
        mut sink: impl FnMut(T) -> Result<(), E>,
    ) -> Result<(), E> {
        let window = 4 * threads.max(1) as u64;
        // A sample's row, or the panic it raised (re-raised here, on the calling thread).
        type Sent<T> = (u64, std::thread::Result<T>);
        let (tx, rx) = std::sync::mpsc::channel::<Sent<T>>();
        let mut pending: BTreeMap<u64, T> = BTreeMap::new();
        let (mut next, mut want) = (range.start, range.start);
        while want < range.end {
            while next < range.end && next < want + window {
                let (tx, i) = (tx.clone(), next);
                // The receiver outlives every task (the scope waits for them before
                // `rx` is dropped), so a send cannot fail.
                s.spawn(move |_| {
                    let row = std::panic::catch_unwind(AssertUnwindSafe(|| job(i)));
                    drop(tx.send((i, row)));
                });
                next += 1;
            }
            let sent = loop {
                match rx.try_recv() {
                    Ok(row) => break row,
                    // On one of the pool's threads: run a pending sample meanwhile. With none
                    // left to run here, every started sample is running elsewhere (or done):
                    // wait for its row.
                    Err(_) => match rayon::yield_now() {
                        Some(rayon::Yield::Executed) => {}
                        Some(rayon::Yield::Idle) | None => {
                            break rx.recv().expect("a sender is alive while rows are owed")
                        }
                    },
                }
            };
            let (i, row) = sent;
            let row = row.unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            pending.insert(i, row);
            while let Some(r) = pending.remove(&want) {
                sink(r)?;
                want += 1;
            }
        }
        Ok(())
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

/// Why a set of shards does not hold every sample of a sweep exactly once
/// ([`shard_coverage`]); shards are named by their position in the list given.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CoverageError {
    /// Shards `a` and `b` hold some of the same samples.
    #[error("shards {a} and {b} overlap")]
    Overlap {
        /// The earlier shard (by its samples).
        a: usize,
        /// The later one.
        b: usize,
    },
    /// The same shard is given twice (an empty one too).
    #[error("shard {a} is given twice (also as {b})")]
    Twice {
        /// Its first position.
        a: usize,
        /// Its second.
        b: usize,
    },
    /// Every shard is a part of `n`, but not all `n` are there.
    #[error("missing shards {missing:?} (samples {gaps:?})")]
    Missing {
        /// The parts not given.
        missing: Vec<Shard>,
        /// The samples no shard holds.
        gaps: Vec<Range<u64>>,
    },
    /// Some samples are in no shard (shards of different splits).
    #[error("no shard holds samples {gaps:?}")]
    Gaps {
        /// The samples no shard holds.
        gaps: Vec<Range<u64>>,
    },
}

/// Checks that `shards` (each with its samples, [`Shard::range`] of `total`) hold every index
/// of `0..total` exactly once, as `merge` needs before it joins them: first overlaps (by
/// samples, in order of their start), then a shard given twice, then missing parts of one
/// split, then samples that no shard holds.
pub fn shard_coverage(shards: &[(Shard, Range<u64>)], total: u64) -> Result<(), CoverageError> {
    let mut order: Vec<usize> = (0..shards.len()).collect();
    order.sort_by_key(|&i| (shards[i].1.start, shards[i].1.end));
    let mut next = 0u64;
    let mut gaps: Vec<Range<u64>> = Vec::new();
    for (j, &i) in order.iter().enumerate() {
        let r = &shards[i].1;
        if r.is_empty() {
            continue;
        }
        if r.start < next {
            let a = order[..j]
                .iter()
                .rev()
                .copied()
                .find(|&o| shards[o].1.end > r.start)
                .expect("an earlier shard reaches past this one's start");
            return Err(CoverageError::Overlap { a, b: i });
        }
        if r.start > next {
            gaps.push(next..r.start);
        }
        next = r.end;
    }
    if next < total {
        gaps.push(next..total);
    }
    for (j, &i) in order.iter().enumerate() {
        if let Some(&a) = order[..j].iter().find(|&&o| shards[o].0 == shards[i].0) {
            return Err(CoverageError::Twice { a, b: i });
        }
    }
    if let Some((first, _)) = shards.first() {
        let n = first.n;
        if shards.iter().all(|(s, _)| s.n == n) && shards.len() as u64 != n {
            let missing = (1..=n)
                .filter(|k| !shards.iter().any(|(s, _)| s.k == *k))
                .map(|k| Shard { k, n })
                .collect();
            return Err(CoverageError::Missing { missing, gaps });
        }
    }
    if !gaps.is_empty() {
        return Err(CoverageError::Gaps { gaps });
    }
    Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(ks: &[(u64, u64)], total: u64) -> Vec<(Shard, Range<u64>)> {
        ks.iter()
            .map(|&(k, n)| {
                let s = Shard::new(k, n).unwrap();
                (s, s.range(total))
            })
            .collect()
    }

    #[test]
    fn shard_coverage_names_overlaps_repeats_missing_parts_and_gaps() {
        assert_eq!(
            shard_coverage(&parts(&[(2, 3), (1, 3), (3, 3)], 10), 10),
            Ok(())
        );
        assert_eq!(shard_coverage(&parts(&[(1, 1)], 0), 0), Ok(()));
        // 1/2 is 0..5, 1/3 is 0..3: they overlap (the later start is the second).
        assert_eq!(
            shard_coverage(&parts(&[(1, 2), (2, 2), (2, 3)], 10), 10),
            Err(CoverageError::Overlap { a: 0, b: 2 })
        );
        // Of 2 samples in 3 parts, 1/3 is empty: given twice it is still a repeat.
        assert_eq!(
            shard_coverage(&parts(&[(1, 3), (2, 3), (3, 3), (1, 3)], 2), 2),
            Err(CoverageError::Twice { a: 0, b: 3 })
        );
        assert_eq!(
            shard_coverage(&parts(&[(1, 4), (3, 4)], 8), 8),
            Err(CoverageError::Missing {
                missing: vec![Shard { k: 2, n: 4 }, Shard { k: 4, n: 4 }],
                gaps: vec![2..4, 6..8],
            })
        );
        // Parts of different splits that leave samples out.
        assert_eq!(
            shard_coverage(&parts(&[(1, 2), (3, 3)], 9), 9),
            Err(CoverageError::Gaps {
                gaps: std::iter::once(4..6).collect()
            })
        );
    }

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
    fn fnv_matches_its_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn details_never_need_csv_quoting() {
        assert_eq!(clean("a, \"b\"\nc"), "a; 'b' c");
    }
}
