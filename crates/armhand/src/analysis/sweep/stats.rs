//! A sweep's statistics: [`Aggregate`] folds [`SampleRow`]s into a [`SweepReport`] (counts
//! per outcome, nearest-rank [`Quantiles`] of the errors over the completed samples, the
//! first failure and the worst samples).

use super::{OutcomeKind, SampleRow};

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
/// the interpolated definition see [`crate::analysis::identify::quantile_linear`].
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
    worst_failure: Option<SampleRow>,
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
    /// The most severe failed run, by [`worse_failure`]'s rule, if any failed.
    pub worst_failure: Option<SampleRow>,
    /// The completed sample with the largest `endpoint_error_max` (lowest index on ties).
    pub worst_endpoint: Option<SampleRow>,
    /// The completed sample with the largest `force_error_max_settled` (lowest index on ties).
    pub worst_force: Option<SampleRow>,
}

impl SweepReport {
    /// The counts per outcome by the outcome's name, zeros left out (`completed 172 ·
    /// off-branch 28 · non-physical 55`): what a front end prints as the sweep's outcomes,
    /// in one wording for the terminal and the figure's title.
    pub fn outcome_counts(&self) -> String {
        let counts: Vec<String> = self
            .counts
            .iter()
            .filter(|(_, c)| *c > 0)
            .map(|(k, c)| format!("{} {c}", k.name()))
            .collect();
        counts.join(" · ")
    }

    /// The sample to look at first: a failed run outranks every completed one, so it is the
    /// most severe failure ([`worse_failure`]) if any run failed, else the completed sample
    /// with the largest endpoint error (lowest index on ties); `None` if every sample was
    /// skipped. Integrator failures are no verdict on the system and are never the worst.
    pub fn worst(&self) -> Option<&SampleRow> {
        self.worst_failure.as_ref().or(self.worst_endpoint.as_ref())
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

/// How severe a failure's kind is: a diverged state (3) before an algebraic loop without a
/// unique solution (2) before a pressure off its branch (1); 0 for what is not a failure.
pub fn failure_severity(kind: OutcomeKind) -> u8 {
    match kind {
        OutcomeKind::Diverged => 3,
        OutcomeKind::NoLoopSolution
        | OutcomeKind::SeveralLoopSolutions
        | OutcomeKind::LoopContinuum => 2,
        OutcomeKind::OffBranch => 1,
        _ => 0,
    }
}

/// Whether failed run `a` is worse than failed run `b`, the rule of the sweep's "worst":
/// the more severe kind ([`failure_severity`]); then the earlier failure (it held less of
/// its path); then the larger endpoint error recorded up to the failure; then the lower
/// index.
pub fn worse_failure(a: &SampleRow, b: &SampleRow) -> bool {
    let t = |r: &SampleRow| r.t.unwrap_or(f64::INFINITY);
    let e = |r: &SampleRow| {
        r.metrics
            .as_ref()
            .map_or(f64::NEG_INFINITY, |m| m.endpoint_error_max)
    };
    let (sa, sb) = (failure_severity(a.kind), failure_severity(b.kind));
    if sa != sb {
        return sa > sb;
    }
    if t(a) != t(b) {
        return t(a) < t(b);
    }
    if e(a) != e(b) {
        return e(a) > e(b);
    }
    a.index < b.index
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
            if self
                .worst_failure
                .as_ref()
                .is_none_or(|w| worse_failure(row, w))
            {
                self.worst_failure = Some(row.clone());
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
            worst_failure: self.worst_failure,
            worst_endpoint: self.worst_endpoint,
            worst_force: self.worst_force,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(index: u64, kind: OutcomeKind, t: f64, endpoint: f64) -> SampleRow {
        SampleRow {
            index,
            values: vec![],
            kind,
            t: Some(t),
            detail: String::new(),
            metrics: Some(crate::analysis::sweep::SampleMetrics {
                endpoint_error_max: endpoint,
                endpoint_error_rms: endpoint,
                endpoint_error_final: endpoint,
                force_error_max: 0.0,
                force_error_max_settled: None,
                finger_force_error_max_settled: vec![],
                torque_peak: [0.0; 2],
            }),
        }
    }

    /// The worst sample is the rule's, not the lowest index: a divergence before any
    /// off-branch run, an earlier failure before a later one of its kind, a larger endpoint
    /// error on a tie; a completed run only when none failed; integrator failures never.
    #[test]
    fn the_worst_sample_ranks_severity_then_time_then_endpoint_error() {
        use OutcomeKind::*;
        let worst = |rows: &[SampleRow]| {
            let mut a = Aggregate::new();
            for r in rows {
                a.push(r);
            }
            a.finish().worst().map(|w| w.index)
        };
        let off0 = row(0, OffBranch, 0.001, 1e-17);
        let div = row(5, Diverged, 3.0, 1e-2);
        let done = row(2, Completed, 12.0, 5e-3);
        assert_eq!(worst(&[off0.clone(), done.clone(), div.clone()]), Some(5));
        let off_late = row(1, OffBranch, 0.5, 1e-3);
        assert_eq!(worst(&[off_late.clone(), off0.clone()]), Some(0));
        let off_tie = row(7, OffBranch, 0.001, 1e-16);
        assert_eq!(worst(&[off0.clone(), off_tie.clone()]), Some(7));
        let loop_fail = row(9, NoLoopSolution, 6.0, 0.0);
        assert_eq!(worst(&[off0.clone(), loop_fail]), Some(9));
        let integ = row(3, IntegratorFailure, 0.1, 1.0);
        assert_eq!(worst(&[done.clone(), integ.clone()]), Some(2));
        assert_eq!(worst(&[integ, off_late]), Some(1));
        // The report keeps the first failure by index apart from the worst.
        let mut a = Aggregate::new();
        for r in [off0, div] {
            a.push(&r);
        }
        let r = a.finish();
        assert_eq!(r.first_failure.map(|f| f.index), Some(0));
        assert_eq!(r.worst_failure.map(|f| f.index), Some(5));
    }

    #[test]
    fn nearest_rank_quantiles() {
        let mut v: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        let q = Quantiles::of(&mut v).unwrap();
        assert_eq!((q.median, q.p95, q.p99, q.max), (50.0, 95.0, 99.0, 100.0));
        assert_eq!(quantile_nearest_rank(&[3.0], 0.5), 3.0);
        assert!(Quantiles::of(&mut []).is_none());
    }
}
