//! Comparisons: the paper's RRCF design and the classical baselines of [`crate::analysis::baseline`]
//! on the same task, one row per [`Controller`] of [`Controller::ALL`].
//!
//! Each row runs its own loop alone ([`Controller::run`]): an arm controller without the
//! hand, a hand controller with the arm at rest, so one loop's failure cannot end the other
//! loop's rows. A row's figures ([`Figures`]) are its own loop's, from the run's [`Metrics`]
//! (the force error's RMS and the peak pressure included); the other loop's are `None`.
//!
//! Over a sweep, [`run_block`] runs every row on a block of samples of a [`Sweep`], each row's
//! samples side by side in the sweep's SIMD lanes (a sample whose scenario is rejected is
//! skipped with [`OutcomeKind::of_rejected`], as the sweep does), [`run_sweep`] runs the
//! blocks on a rayon pool through the sweep's own ordered runner
//! ([`Sweep::run_ordered_blocks`]) and returns the samples in index order, and [`summarise`] folds
//! them into one [`SweepRow`] per controller: outcome counts and the nearest-rank
//! [`Quantiles`] of the loop's two headline figures over the completed samples.
//!
//! Nothing here does I/O; the command line writes `compare.csv`, `compare.json` and the
//! pictures from these values.

use crate::analysis::baseline::{Controller, Loop};
use crate::analysis::sweep::{OutcomeKind, Quantiles, Sweep};
use crate::scenario::Scenario;
use crate::simulation::{Metrics, Outcome, Recorder, Sample};
use serde::Serialize;
use std::collections::BTreeMap;
use std::ops::Range;

/// Most samples a comparison over a sweep accepts: it keeps every sample's figures.
pub const MAX_COMPARE_SAMPLES: u64 = 1_000_000;

/// A row's curves for a picture: at every recorded sample, the time, the endpoint error and
/// the largest force error over the fingers.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Curves {
    /// `t_k` (s).
    pub t: Vec<f64>,
    /// `‖p − p_d‖` (m).
    pub e_xy: Vec<f64>,
    /// `max_i |F_i − r2|` (N; 0 for a run without fingers).
    pub force_error: Vec<f64>,
}

impl Recorder for Curves {
    fn record(&mut self, s: &Sample<'_>) {
        let worst = s
            .fingers
            .iter()
            .map(|f| (f.force - s.f_ref).abs())
            .fold(0.0f64, f64::max);
        self.t.push(s.t);
        self.e_xy.push(s.e_xy);
        self.force_error.push(worst);
    }
}

impl Curves {
    /// The row's curve of its own loop: the endpoint error (m) for an arm row, the largest
    /// force error (N) for a hand row.
    pub fn of_loop(&self, part: Loop) -> &[f64] {
        match part {
            Loop::Arm => &self.e_xy,
            Loop::Hand => &self.force_error,
        }
    }
}

/// A row's figures; `None` for the other loop's, and for what the run did not reach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Figures {
    /// [`Metrics::endpoint_error_max`] (m), an arm row.
    pub endpoint_error_max_m: Option<f64>,
    /// [`Metrics::endpoint_error_rms`] (m), an arm row.
    pub endpoint_error_rms_m: Option<f64>,
    /// [`Metrics::torque_peak`] (N·m), an arm row.
    pub torque_peak_nm: Option<[f64; 2]>,
    /// [`Metrics::force_error_max`] (N), a hand row.
    pub force_error_max_n: Option<f64>,
    /// [`Metrics::force_error_max_settled`] (N), a hand row that reached the settle time.
    pub force_error_max_settled_n: Option<f64>,
    /// [`Metrics::force_error_rms`] (N), a hand row.
    pub force_error_rms_n: Option<f64>,
    /// [`Metrics::pressure_peak`] (kPa), a hand row.
    pub pressure_peak_kpa: Option<f64>,
}

impl Figures {
    /// The figures of controller `c`'s run with metrics `m`, recorded at step `h` (s).
    pub fn of(c: Controller, m: &Metrics, h: f64) -> Figures {
        let any = m.samples > 0;
        let arm = any && c.part() == Loop::Arm;
        let hand = any && c.part() == Loop::Hand;
        Figures {
            endpoint_error_max_m: arm.then_some(m.endpoint_error_max),
            endpoint_error_rms_m: arm.then_some(m.endpoint_error_rms),
            torque_peak_nm: arm.then_some(m.torque_peak),
            force_error_max_n: hand.then_some(m.force_error_max),
            force_error_max_settled_n: (hand && m.reached_settle_time(h))
                .then_some(m.force_error_max_settled),
            force_error_rms_n: hand.then(|| m.force_error_rms()).flatten(),
            pressure_peak_kpa: hand.then(|| m.pressure_peak()).flatten(),
        }
    }

    /// The loop's two figures a summary over a sweep is made of: the largest error (the
    /// endpoint error, or the settled force error) and its RMS (m or N).
    pub fn headline(&self, part: Loop) -> (Option<f64>, Option<f64>) {
        match part {
            Loop::Arm => (self.endpoint_error_max_m, self.endpoint_error_rms_m),
            Loop::Hand => (self.force_error_max_settled_n, self.force_error_rms_n),
        }
    }
}

/// One controller's run on a scenario: its outcome, metrics and (if kept) curves.
#[derive(Debug, Clone)]
pub struct Row {
    /// Which controller.
    pub controller: Controller,
    /// How its run ended.
    pub outcome: Outcome,
    /// Its run's metrics.
    pub metrics: Metrics,
    /// Its curves, when asked for.
    pub curves: Option<Curves>,
    /// Its figures.
    pub figures: Figures,
}

impl Row {
    /// Runs `c` on `sc` ([`Controller::run`]); `keep_curves` records the [`Curves`].
    pub fn run(c: Controller, sc: &Scenario, keep_curves: bool) -> Row {
        let mut metrics = Metrics::for_scenario(sc);
        let (outcome, curves) = if keep_curves {
            let mut rec = (&mut metrics, Curves::default());
            let o = c.run(sc, &mut rec);
            (o, Some(rec.1))
        } else {
            (c.run(sc, &mut metrics), None)
        };
        let figures = Figures::of(c, &metrics, sc.step());
        Row {
            controller: c,
            outcome,
            metrics,
            curves,
            figures,
        }
    }
}

/// Every row of [`Controller::ALL`] on `sc`, in order, with their curves.
pub fn compare(sc: &Scenario) -> Vec<Row> {
    Controller::ALL
        .iter()
        .map(|&c| Row::run(c, sc, true))
        .collect()
}

/// The cases of [`compensation_rows`]: the row's name, label and the model's width scale
/// as a multiple of the true one (`None`: no compensator; the first row also drops the
/// hysteresis, eq. (5)'s memoryless finger).
pub const COMPENSATION_CASES: [(&str, &str, Option<f64>); 5] = [
    ("memoryless", "eq. (5), no hysteresis", None),
    ("uncompensated", "hysteresis, no compensation", None),
    (
        "exact-inverse",
        "PI inverse of the true hysteresis",
        Some(1.0),
    ),
    (
        "inverse-width-0.5",
        "PI inverse, model width 0.5 × true",
        Some(0.5),
    ),
    (
        "inverse-width-1.5",
        "PI inverse, model width 1.5 × true",
        Some(1.5),
    ),
];

/// One row of the hysteretic hand's comparison ([`compensation_rows`]).
#[derive(Debug, Clone)]
pub struct CompensationRow {
    /// The case's name in tables and files ([`COMPENSATION_CASES`]).
    pub name: &'static str,
    /// A label for legends.
    pub label: &'static str,
    /// The model's width scale as a multiple of the true one; `None` without compensator.
    pub model_width_factor: Option<f64>,
    /// The RRCF hand row ([`Controller::RrcfHand`]) on the case's scenario, or why the case's
    /// scenario was refused (a mismatched model that is not monotone, say).
    pub row: Result<Row, crate::scenario::ScenarioError>,
}

/// The hysteretic hand without compensation, with the exact PI inverse (the model is the
/// true hysteresis: its thresholds, weights, initial state and width scale), and with
/// mismatched inverses (the model's width scale 0.5 and 1.5 times the true one), beside
/// the memoryless finger of eq. (5): each the RRCF hand row with the arm at rest, on the
/// scenario with every hysteretic finger's `[hand.fingers.compensation]` set to the case
/// (a declared section is replaced). Empty when no finger is hysteretic. The exact inverse
/// makes the finger the controller drives `ã_b C + H C`, which is eq. (5) only when also
/// `ã_b = a_b` and `u2d = 0` (docs/hysteresis.md): with the paper's `Δ` and disturbance the
/// rows show what the compensation buys, not an identity.
pub fn compensation_rows(sc: &Scenario, keep_curves: bool) -> Vec<CompensationRow> {
    use crate::scenario::CompensationSpec;
    let spec = sc.spec();
    if spec.hand.fingers.iter().all(|f| f.hysteresis.is_none()) {
        return Vec::new();
    }
    COMPENSATION_CASES
        .iter()
        .enumerate()
        .map(|(j, &(name, label, factor))| {
            let mut case = spec.clone();
            for f in &mut case.hand.fingers {
                f.compensation = None;
                let Some(h) = f.hysteresis.clone() else {
                    continue;
                };
                if j == 0 {
                    f.hysteresis = None;
                } else if let Some(k) = factor {
                    f.compensation = Some(CompensationSpec {
                        enabled: true,
                        thresholds: Some(h.thresholds),
                        weights: Some(h.weights),
                        initial: h.initial,
                        width_scale: h.width_scale * k,
                    });
                }
            }
            let row = sc
                .with_spec(case)
                .map(|s| Row::run(Controller::RrcfHand, &s, keep_curves));
            CompensationRow {
                name,
                label,
                model_width_factor: factor,
                row,
            }
        })
        .collect()
}

/// One row's result on one sample of a sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleResult {
    /// How the run ended.
    pub kind: OutcomeKind,
    /// When it ended (s).
    pub t_end: f64,
    /// Its figures.
    pub figures: Figures,
}

/// One sample of a comparison over a sweep: its parameter values, and either why it was
/// not run or each row's result, in [`Controller::ALL`]'s order.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSample {
    /// The sample index.
    pub index: u64,
    /// The value of each uncertain parameter, in declaration order (the field's unit).
    pub values: Vec<f64>,
    /// Why the sample was not run ([`OutcomeKind::of_rejected`]); `None` if it was.
    pub skipped: Option<OutcomeKind>,
    /// Each row's result (empty for a skipped sample).
    pub rows: Vec<SampleResult>,
}

impl SweepSample {
    /// Row `j`'s outcome kind: the skip's kind for a skipped sample.
    pub fn kind(&self, j: usize) -> OutcomeKind {
        self.skipped.unwrap_or_else(|| self.rows[j].kind)
    }
}

/// Runs every row on sample `index` of `sweep` (metrics only, no curves).
pub fn run_sample(sweep: &Sweep, index: u64) -> SweepSample {
    run_block(sweep, index..index + 1)
        .pop()
        .expect("a block of one sample gives one sample")
}

/// Runs every row on the samples of `range` (metrics only, no curves) and returns them in
/// index order: each row runs its samples [`Sweep::lanes`] at a time side by side in SIMD
/// lanes ([`Controller::run_in_lanes`]), and each sample's results are, to the bit, those of
/// [`Row::run`] on its scenario, whatever the lane width and the block.
///
/// # Panics
///
/// If `range` reaches past [`Sweep::len`].
pub fn run_block(sweep: &Sweep, range: Range<u64>) -> Vec<SweepSample> {
    match sweep.lanes() {
        1 => run_block_in::<f64>(sweep, range),
        2 => run_block_in::<wide::f64x2>(sweep, range),
        _ => run_block_in::<wide::f64x4>(sweep, range),
    }
}

fn run_block_in<T: crate::numerics::lanes::Lanes>(
    sweep: &Sweep,
    range: Range<u64>,
) -> Vec<SweepSample> {
    assert!(range.end <= sweep.len(), "range past the sweep's samples");
    let mut samples = Vec::with_capacity(range.clone().count());
    let mut scenarios = Vec::new();
    for index in range {
        let values = sweep.point(index);
        match sweep.base().with_spec(sweep.spec_at(index)) {
            Ok(sc) => {
                scenarios.push((samples.len(), sc));
                samples.push(SweepSample {
                    index,
                    values,
                    skipped: None,
                    rows: Vec::with_capacity(Controller::ALL.len()),
                });
            }
            Err(e) => samples.push(SweepSample {
                index,
                values,
                skipped: Some(OutcomeKind::of_rejected(&e)),
                rows: Vec::new(),
            }),
        }
    }
    for &c in Controller::ALL.iter() {
        // The scenario each run's loop is on: a hand row's arm at rest, built once per sample
        // and kept alive while the lanes borrow it.
        let loops: Vec<Option<Scenario>> = scenarios
            .iter()
            .map(|(_, sc)| c.loop_scenario(sc))
            .collect();
        let mut results: Vec<Option<SampleResult>> = vec![None; scenarios.len()];
        c.run_in_lanes::<T, _, _>(
            scenarios
                .iter()
                .zip(&loops)
                .enumerate()
                .map(|(k, ((_, sc), l))| {
                    // The metrics are set up from the sample's scenario, as [`Row::run`] does.
                    let on = l.as_ref().unwrap_or(sc);
                    (on, Metrics::for_scenario(sc), (k, sc.step()))
                }),
            |(k, h), outcome, m| {
                results[k] = Some(SampleResult {
                    kind: OutcomeKind::of(&outcome),
                    t_end: outcome.t(),
                    figures: Figures::of(c, &m, h),
                })
            },
        );
        for ((at, _), r) in scenarios.iter().zip(results) {
            samples[*at]
                .rows
                .push(r.expect("every run of the block ended"));
        }
    }
    samples
}

/// Runs every sample of `sweep` on `pool` ([`Sweep::run_ordered_blocks`] with
/// [`run_block`]) and returns them in index order, whatever the thread count and the lane
/// width; `each` sees every sample in that order as it arrives (a progress bar, a check for
/// an interrupt) and stops the run with its error.
pub fn run_sweep<E>(
    sweep: &Sweep,
    pool: &rayon::ThreadPool,
    mut each: impl FnMut(&SweepSample) -> Result<(), E>,
) -> Result<Vec<SweepSample>, E> {
    let mut out = Vec::with_capacity(usize::try_from(sweep.len()).unwrap_or(0));
    sweep.run_ordered_blocks(
        pool,
        0..sweep.len(),
        |r| run_block(sweep, r),
        |s| {
            each(&s)?;
            out.push(s);
            Ok(())
        },
    )?;
    Ok(out)
}

/// One controller's summary over a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Which controller.
    pub controller: Controller,
    /// How many samples had each outcome (only the kinds that occurred).
    pub counts: BTreeMap<OutcomeKind, u64>,
    /// Over the completed samples: the loop's largest error ([`Figures::headline`]).
    pub error_max: Option<Quantiles>,
    /// Over the completed samples: the loop's RMS error ([`Figures::headline`]).
    pub error_rms: Option<Quantiles>,
    /// The largest error of each completed sample, in index order (for a picture).
    pub maxima: Vec<f64>,
}

impl SweepRow {
    /// How many samples had an outcome that `pick` accepts.
    pub fn count(&self, pick: impl Fn(OutcomeKind) -> bool) -> u64 {
        self.counts
            .iter()
            .filter(|(k, _)| pick(**k))
            .map(|(_, n)| n)
            .sum()
    }
}

/// One [`SweepRow`] per controller of [`Controller::ALL`], from samples in index order.
pub fn summarise(samples: &[SweepSample]) -> Vec<SweepRow> {
    Controller::ALL
        .iter()
        .enumerate()
        .map(|(j, &c)| {
            let mut counts = BTreeMap::new();
            let (mut maxima, mut rms) = (Vec::new(), Vec::new());
            for s in samples {
                let kind = s.kind(j);
                *counts.entry(kind).or_insert(0) += 1;
                if kind == OutcomeKind::Completed {
                    let (m, r) = s.rows[j].figures.headline(c.part());
                    maxima.extend(m);
                    rms.extend(r);
                }
            }
            SweepRow {
                controller: c,
                counts,
                error_max: Quantiles::of(&mut maxima.clone()),
                error_rms: Quantiles::of(&mut rms),
                maxima,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Trajectory;

    /// A shorter paper scenario, so that the eight rows run quickly.
    fn short() -> Scenario {
        let mut spec = Scenario::paper().spec().clone();
        spec.simulation.horizon = 1.5;
        spec.simulation.settle_time = 1.0;
        Scenario::resolve(spec).unwrap()
    }

    #[test]
    fn figures_are_the_runs_metrics_recomputed_from_its_trajectory() {
        let sc = short();
        for c in Controller::ALL {
            let row = Row::run(c, &sc, true);
            let mut tr = Trajectory::for_scenario(&sc);
            assert_eq!(c.run(&sc, &mut tr), row.outcome, "{}", c.name());
            let f = row.figures;
            let curves = row.curves.as_ref().unwrap();
            assert_eq!(curves.t, tr.t);
            assert_eq!(curves.e_xy, tr.e_xy);
            match c.part() {
                Loop::Arm => {
                    let max = tr.e_xy.iter().copied().fold(0.0, f64::max);
                    assert_eq!(f.endpoint_error_max_m, Some(max));
                    let rms =
                        (tr.e_xy.iter().map(|e| e * e).sum::<f64>() / tr.t.len() as f64).sqrt();
                    assert!((f.endpoint_error_rms_m.unwrap() - rms).abs() <= 1e-12 * rms);
                    assert!(f.force_error_max_n.is_none() && f.force_error_rms_n.is_none());
                    assert!(f.pressure_peak_kpa.is_none());
                }
                Loop::Hand => {
                    assert!(f.endpoint_error_max_m.is_none() && f.torque_peak_nm.is_none());
                    // The RMS over every finger and sample, in the recorder's order.
                    let (mut sum, mut n) = (0.0, 0usize);
                    for k in 0..tr.t.len() {
                        for force in &tr.force {
                            let e = force[k] - tr.f_ref[k];
                            sum += e * e;
                            n += 1;
                        }
                    }
                    assert_eq!(n, 3 * tr.t.len());
                    assert_eq!(f.force_error_rms_n, Some((sum / n as f64).sqrt()));
                    let peak = tr
                        .pressure
                        .iter()
                        .flatten()
                        .fold(0.0f64, |a, p| a.max(p.abs()));
                    assert_eq!(f.pressure_peak_kpa, Some(peak));
                    let worst: Vec<f64> = (0..tr.t.len())
                        .map(|k| {
                            (0..3)
                                .map(|i| (tr.force[i][k] - tr.f_ref[k]).abs())
                                .fold(0.0, f64::max)
                        })
                        .collect();
                    assert_eq!(curves.of_loop(Loop::Hand), &worst[..]);
                    let settled = (0..tr.t.len())
                        .filter(|&k| tr.t[k] >= 1.0)
                        .map(|k| worst[k])
                        .fold(0.0, f64::max);
                    assert_eq!(f.force_error_max_settled_n, Some(settled));
                }
            }
        }
    }

    #[test]
    fn a_run_that_stops_before_the_settle_time_has_no_settled_figure() {
        let sc = short();
        let mut m = Metrics::for_scenario(&sc);
        assert!(!m.reached_settle_time(sc.step()));
        assert_eq!(m.force_error_rms(), None);
        assert_eq!(m.pressure_peak(), None);
        let f = Figures::of(Controller::RrcfHand, &m, sc.step());
        assert_eq!(f.force_error_max_settled_n, None);
        assert_eq!(f.pressure_peak_kpa, None);
        m.samples = 1001;
        assert!(m.reached_settle_time(1e-3));
        m.samples = 1000;
        assert!(!m.reached_settle_time(1e-3));
    }

    #[test]
    fn sweep_samples_summary_and_skips() {
        // The paper's box is partly non-physical (findings.md §4): some samples are skipped.
        let sweep = Sweep::new(short(), Some(12), 5).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut seen = Vec::new();
        let samples = run_sweep(&sweep, &pool, |s| {
            seen.push(s.index);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!(seen, (0..12).collect::<Vec<_>>());
        // Each sample is the function of the sweep and its index.
        for s in &samples {
            assert_eq!(*s, run_sample(&sweep, s.index));
            match s.skipped {
                Some(kind) => {
                    assert!(s.rows.is_empty());
                    let e = sweep.base().with_spec(sweep.spec_at(s.index)).unwrap_err();
                    assert_eq!(kind, OutcomeKind::of_rejected(&e));
                }
                None => {
                    let sc = sweep.base().with_spec(sweep.spec_at(s.index)).unwrap();
                    for (j, &c) in Controller::ALL.iter().enumerate() {
                        let r = Row::run(c, &sc, false);
                        assert_eq!(s.rows[j].figures, r.figures);
                        assert_eq!(s.rows[j].kind, OutcomeKind::of(&r.outcome));
                    }
                }
            }
        }
        let skipped = samples.iter().filter(|s| s.skipped.is_some()).count();
        assert!(0 < skipped && skipped < 12, "{skipped} of 12 skipped");
        let rows = summarise(&samples);
        assert_eq!(rows.len(), Controller::ALL.len());
        for (j, r) in rows.iter().enumerate() {
            assert_eq!(r.count(|_| true), 12);
            let mut maxima: Vec<f64> = samples
                .iter()
                .filter(|s| s.kind(j) == OutcomeKind::Completed)
                .filter_map(|s| s.rows[j].figures.headline(r.controller.part()).0)
                .collect();
            assert_eq!(r.maxima, maxima);
            assert_eq!(r.error_max, Quantiles::of(&mut maxima));
        }
        // A stop from the observer ends the run with its error.
        let mut n = 0;
        let stopped = run_sweep(&sweep, &pool, |_| {
            n += 1;
            if n == 3 {
                Err("stop")
            } else {
                Ok(())
            }
        });
        assert_eq!(stopped, Err("stop"));
    }
}
