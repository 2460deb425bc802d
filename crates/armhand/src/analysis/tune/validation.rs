//! No overfitting to the samples: the chosen design is re-evaluated on an independent,
//! larger sample set (another seed) and on the corners of the box, beside the scenario's
//! own design, and its in-sample figures are compared with the out-of-sample ones.
//!
//! The comparison of a quantile is distribution-free. If the in-sample value is the
//! `r`-th smallest of `n` values, the probability `π` that a new sample exceeds it is
//! `Beta(n − r + 1, r)` distributed (for a continuous distribution; the maximum is `r = n`),
//! so the number `k` of the `m` validation samples above it is beta-binomial, with mean
//! `m μ`, `μ = (n − r + 1)/(n + 1)`, and variance `m μ (1 − μ) (n + 1 + m)/(n + 2)`. A
//! mean is compared by Welch's standard error, a fraction by the pooled two-proportion
//! standard error. A row is flagged when the standardised difference exceeds
//! [`WARN_Z`]; a design fitted to its samples shows as more validation samples above its
//! in-sample quantile than chance allows.

use super::problem::{SetRun, TuneError, TuneProblem};
use crate::analysis::sweep::OutcomeKind;
use crate::scenario::tune::{Metric, Statistic};
use crate::scenario::uncertainty::Method;

/// Standardised difference beyond which in-sample and out-of-sample figures are said to
/// disagree (about a 0.3 % two-sided false-alarm rate per row under the normal
/// approximation).
pub const WARN_Z: f64 = 3.0;

/// One design on the three sets.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRuns {
    /// The design point.
    pub x: Vec<f64>,
    /// On the tuning samples.
    pub in_sample: SetRun,
    /// On the validation samples.
    pub validation: SetRun,
    /// On the box's corners.
    pub corners: SetRun,
}

/// What a row of the comparison measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RowKind {
    /// A statistic of a metric over the completed samples.
    Metric(Metric, Statistic),
    /// The fraction of run samples with an outcome.
    Fraction(OutcomeKind),
    /// The objective.
    Objective,
}

/// One row: a figure of the scenario's design and the tuned one on the sets.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// `q0.99 endpoint_error_max_m`, `completed`, `objective`.
    pub label: String,
    /// The unit (`""` for fractions and the objective).
    pub unit: &'static str,
    /// What it measures.
    pub kind: RowKind,
    /// The scenario's design on the validation set.
    pub base_validation: Option<f64>,
    /// The tuned design on the tuning samples.
    pub tuned_in_sample: Option<f64>,
    /// The tuned design on the validation set.
    pub tuned_validation: Option<f64>,
    /// The tuned design on the corners.
    pub tuned_corners: Option<f64>,
    /// In-sample against validation, standardised (`None` when not comparable).
    pub z: Option<f64>,
    /// `|z| > WARN_Z`.
    pub warn: bool,
}

/// The re-evaluation of the tuned design beside the scenario's own.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// The scenario's own design.
    pub base: DesignRuns,
    /// The tuned design.
    pub tuned: DesignRuns,
    /// The comparison, row by row.
    pub rows: Vec<Row>,
}

impl Validation {
    /// The rows flagged as disagreeing beyond the sampling error.
    pub fn warnings(&self) -> impl Iterator<Item = &Row> {
        self.rows.iter().filter(|r| r.warn)
    }
}

fn slot(m: Metric) -> usize {
    Metric::ALL.iter().position(|k| *k == m).expect("listed")
}

fn stat(run: &SetRun, m: Metric, s: Statistic) -> Option<f64> {
    s.of(&mut run.values[slot(m)].clone())
}

fn fraction(run: &SetRun, k: OutcomeKind) -> Option<f64> {
    let i = OutcomeKind::ALL
        .iter()
        .position(|o| *o == k)
        .expect("listed");
    (run.run > 0).then(|| run.evaluation.counts[i] as f64 / run.run as f64)
}

/// `z` of a quantile: validation samples above the in-sample `q`-quantile, against the
/// beta-binomial law (module docs).
pub fn quantile_z(in_sorted: &[f64], q: f64, validation: &[f64]) -> Option<f64> {
    let n = in_sorted.len();
    let m = validation.len();
    if n == 0 || m == 0 {
        return None;
    }
    let r = ((q * n as f64).ceil() as usize).clamp(1, n);
    let t = in_sorted[r - 1];
    let k = validation.iter().filter(|&&v| v > t).count() as f64;
    let (n, m, r) = (n as f64, m as f64, r as f64);
    let mu = (n - r + 1.0) / (n + 1.0);
    let var = m * mu * (1.0 - mu) * (n + 1.0 + m) / (n + 2.0);
    Some((k - m * mu) / var.sqrt())
}

fn mean_z(a: &[f64], b: &[f64]) -> Option<f64> {
    if a.len() < 2 || b.len() < 2 {
        return None;
    }
    let mv = |v: &[f64]| {
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        let s2 = v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
        (m, s2 / n)
    };
    let ((ma, va), (mb, vb)) = (mv(a), mv(b));
    let se = (va + vb).sqrt();
    if se > 0.0 {
        Some((mb - ma) / se)
    } else if ma == mb {
        Some(0.0)
    } else {
        None
    }
}

fn fraction_z(c1: f64, n1: f64, c2: f64, n2: f64) -> Option<f64> {
    if n1 == 0.0 || n2 == 0.0 {
        return None;
    }
    let p = (c1 + c2) / (n1 + n2);
    let se = (p * (1.0 - p) * (1.0 / n1 + 1.0 / n2)).sqrt();
    let d = c2 / n2 - c1 / n1;
    if se > 0.0 {
        Some(d / se)
    } else {
        Some(0.0)
    }
}

impl TuneProblem {
    /// Design `x` on the tuning samples, the validation samples and the box's corners.
    pub fn runs_of(&self, pool: &rayon::ThreadPool, x: &[f64]) -> Result<DesignRuns, TuneError> {
        let s = self.spec();
        let sweeps = vec![
            self.sweep(x, s.samples, s.seed, None)?,
            self.sweep(x, s.validation_samples, s.validation_seed, None)?,
            self.sweep(x, 0, 0, Some(Method::Corners))?,
        ];
        let mut runs = self.run_sets(pool, &sweeps).into_iter();
        let mut next = || {
            let mut r = runs.next().expect("three sets");
            r.evaluation.x = x.to_vec();
            r
        };
        Ok(DesignRuns {
            x: x.to_vec(),
            in_sample: next(),
            validation: next(),
            corners: next(),
        })
    }

    /// Re-evaluates the scenario's own design and `tuned` on every set and compares them.
    pub fn validate(
        &self,
        pool: &rayon::ThreadPool,
        tuned: &[f64],
    ) -> Result<Validation, TuneError> {
        let base = self.runs_of(pool, self.start())?;
        let tuned = self.runs_of(pool, tuned)?;
        let mut kinds: Vec<(String, &'static str, RowKind)> =
            vec![("objective".into(), "", RowKind::Objective)];
        for t in &self.spec().objective {
            kinds.push((
                t.label(),
                t.metric.unit(),
                RowKind::Metric(t.metric, t.stat()),
            ));
        }
        for (m, s) in [
            (Metric::EndpointErrorMax, Statistic::Quantile(0.99)),
            (Metric::EndpointErrorMax, Statistic::Max),
            (Metric::EndpointErrorRms, Statistic::Mean),
            (Metric::ForceErrorMaxSettled, Statistic::Quantile(0.99)),
            (Metric::ForceErrorMaxSettled, Statistic::Max),
            (Metric::TorquePeak, Statistic::Max),
            (Metric::PressurePeak, Statistic::Max),
        ] {
            let k = RowKind::Metric(m, s);
            if !kinds.iter().any(|(_, _, x)| *x == k) {
                kinds.push((format!("{} {}", s.label(), m.name()), m.unit(), k));
            }
        }
        for o in [
            OutcomeKind::Completed,
            OutcomeKind::OffBranch,
            OutcomeKind::Diverged,
        ] {
            kinds.push((format!("fraction {}", o.name()), "", RowKind::Fraction(o)));
        }
        let rows = kinds
            .into_iter()
            .map(|(label, unit, kind)| {
                let fig = |r: &SetRun| match kind {
                    RowKind::Objective => r.evaluation.objective,
                    RowKind::Metric(m, s) => stat(r, m, s),
                    RowKind::Fraction(o) => fraction(r, o),
                };
                let (a, b) = (&tuned.in_sample, &tuned.validation);
                let z = match kind {
                    RowKind::Objective => None,
                    RowKind::Metric(m, Statistic::Mean) => {
                        mean_z(&a.values[slot(m)], &b.values[slot(m)])
                    }
                    RowKind::Metric(m, Statistic::Max) => {
                        quantile_z(&a.values[slot(m)], 1.0, &b.values[slot(m)])
                    }
                    RowKind::Metric(m, Statistic::Quantile(q)) => {
                        quantile_z(&a.values[slot(m)], q, &b.values[slot(m)])
                    }
                    RowKind::Fraction(o) => {
                        let i = OutcomeKind::ALL
                            .iter()
                            .position(|k| *k == o)
                            .expect("listed");
                        fraction_z(
                            a.evaluation.counts[i] as f64,
                            a.run as f64,
                            b.evaluation.counts[i] as f64,
                            b.run as f64,
                        )
                    }
                };
                Row {
                    label,
                    unit,
                    kind,
                    base_validation: fig(&base.validation),
                    tuned_in_sample: fig(&tuned.in_sample),
                    tuned_validation: fig(&tuned.validation),
                    tuned_corners: fig(&tuned.corners),
                    warn: z.is_some_and(|z| z.abs() > WARN_Z),
                    z,
                }
            })
            .collect();
        Ok(Validation { base, tuned, rows })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_distribution_stays_within_the_sampling_error() {
        // Two interleaved halves of one smooth distribution.
        let all: Vec<f64> = (0..3000).map(|i| ((i * 7919) % 3000) as f64).collect();
        let mut a: Vec<f64> = all.iter().step_by(3).copied().collect();
        let b: Vec<f64> = all.iter().skip(1).step_by(3).copied().collect();
        a.sort_unstable_by(f64::total_cmp);
        for q in [0.5, 0.9, 0.99, 1.0] {
            let z = quantile_z(&a, q, &b).unwrap();
            assert!(z.abs() < WARN_Z, "q {q}: z {z}");
        }
        // A shifted validation set is flagged.
        let shifted: Vec<f64> = b.iter().map(|v| v + 300.0).collect();
        assert!(quantile_z(&a, 0.5, &shifted).unwrap() > WARN_Z);
        assert!(fraction_z(30.0, 100.0, 300.0, 1000.0).unwrap().abs() < WARN_Z);
        assert!(fraction_z(0.0, 100.0, 300.0, 1000.0).unwrap() > WARN_Z);
    }
}
