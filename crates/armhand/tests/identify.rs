//! Identification of the finger gains (eq. 5) from synthetic data that follow the paper's
//! protocol: recovery, interval coverage over many seeds, the tests' calibration, the
//! hysteresis fit, bad data, and writing the result into a scenario.

use armhand::analysis::identify::{
    apply_to_scenario, identify, infer_directions, synthesize, ApplyError, DeltaChoice, Direction,
    Identification, IdentifyError, NoiseTest, Protocol, Reading, Settings, SynthSpec,
    TrueDeviation,
};
use armhand::model::finger::{Branch, FingerGains};
use armhand::scenario::uncertainty::UncertainParameter;
use armhand::scenario::ScenarioSpec;
use statrs::distribution::{Binomial, DiscreteCDF};

/// The default scenario's true gains (model + 0.02 N/kPa).
fn truth() -> Vec<FingerGains> {
    ScenarioSpec::default()
        .hand
        .fingers
        .iter()
        .map(|f| f.truth())
        .collect()
}

fn fit(readings: &[Reading]) -> Identification {
    identify(readings, &Settings::default()).expect("the data are identified")
}

const BRANCHES: [Branch; 2] = [Branch::Positive, Branch::Negative];

/// The fewest successes out of `n` that a procedure of success probability `p` reaches
/// with probability at least `1 − risk`: the largest `k` with `P(X < k) ≤ risk`,
/// `X ~ Binomial(n, p)` (exact).
fn binomial_lower_bound(n: u64, p: f64, risk: f64) -> u64 {
    let b = Binomial::new(p, n).unwrap();
    (0..=n)
        .take_while(|&k| k == 0 || b.cdf(k - 1) <= risk)
        .last()
        .unwrap()
}

/// The most successes out of `n` that a procedure of success probability `p` exceeds with
/// probability at most `risk`: the smallest `k` with `P(X > k) ≤ risk`.
fn binomial_upper_bound(n: u64, p: f64, risk: f64) -> u64 {
    let b = Binomial::new(p, n).unwrap();
    (0..=n).find(|&k| 1.0 - b.cdf(k) <= risk).unwrap()
}

/// The seeds of every statistical test: fixed, so each test is deterministic; with a
/// correct procedure, each bound below fails with probability ≤ 10⁻³ over a random seed set.
const SEEDS: std::ops::RangeInclusive<u64> = 1..=200;
const RISK: f64 = 1e-3;

#[test]
fn the_binomial_bounds_are_what_they_say() {
    // 200 trials at 0.95: mean 190, sd 3.08; 1200 trials: mean 1140, sd 7.55 (the values
    // checked against an exact sum in mpmath).
    assert_eq!(binomial_lower_bound(200, 0.95, RISK), 179);
    assert_eq!(binomial_lower_bound(1200, 0.95, RISK), 1115);
    let b = Binomial::new(0.95, 200).unwrap();
    assert!(b.cdf(178) <= RISK && b.cdf(179) > RISK);
    assert_eq!(binomial_upper_bound(1200, 0.01, RISK), 24);
}

#[test]
fn zero_noise_recovers_the_gains_to_round_off() {
    let truth = truth();
    for hysteresis in [None, Some(0.04)] {
        let spec = SynthSpec {
            noise: 0.0,
            hysteresis,
            ..SynthSpec::default()
        };
        let id = fit(&synthesize(&truth, &spec).unwrap());
        assert_eq!(id.fingers.len(), 3);
        for (f, t) in id.fingers.iter().zip(&truth) {
            for b in BRANCHES {
                let bf = f.on(b);
                let rel = (bf.gain - t.on(b)).abs() / t.on(b).abs();
                assert!(
                    rel <= 1e-12,
                    "finger {} {b:?}: relative error {rel:e}",
                    f.label
                );
                assert!(bf.delta.max <= 1e-12 * t.on(b).abs());
                let scale = 40.0 * t.on(b).abs();
                match hysteresis {
                    None => {
                        assert!(bf.residual_rms <= 1e-12 * scale);
                        let width = bf.interval[1] - bf.interval[0];
                        assert!(width <= 1e-12 * t.on(b).abs());
                        assert!(bf.hysteresis.is_none());
                        assert_eq!(bf.noise.within_noise(), Some(true), "{:?}", bf.noise);
                    }
                    Some(h) => {
                        let hy = bf.hysteresis.unwrap();
                        assert!((hy.width - h).abs() <= 1e-12 * scale, "{}", hy.width);
                        assert!(hy.significant);
                        assert!((hy.max_gap.unwrap() - h).abs() <= 1e-12 * scale);
                        assert!((hy.gain - t.on(b)).abs() <= 1e-12 * t.on(b).abs());
                        // The line alone misses the loop; the model with it is exact.
                        assert_eq!(bf.noise.within_noise(), Some(false));
                        assert_eq!(hy.noise.within_noise(), Some(true), "{:?}", hy.noise);
                    }
                }
            }
        }
    }
}

#[test]
fn the_confidence_intervals_cover_the_true_gains_at_their_stated_rate() {
    let truth = truth();
    let mut covered = [[0u64; 2]; 3];
    let mut lack_of_fit_alarms = 0u64;
    let mut drift_alarms = 0u64;
    for seed in SEEDS {
        let spec = SynthSpec {
            seed,
            ..SynthSpec::default()
        };
        let id = fit(&synthesize(&truth, &spec).unwrap());
        for (i, (f, t)) in id.fingers.iter().zip(&truth).enumerate() {
            for (j, b) in BRANCHES.into_iter().enumerate() {
                let bf = f.on(b);
                let [lo, hi] = bf.interval;
                covered[i][j] += u64::from(lo <= t.on(b) && t.on(b) <= hi);
                lack_of_fit_alarms += u64::from(bf.noise.within_noise() == Some(false));
                drift_alarms += u64::from(bf.sweeps.drift.unwrap().rejected);
            }
        }
    }
    let n = SEEDS.count() as u64;
    let per_gain = binomial_lower_bound(n, 0.95, RISK);
    for (i, row) in covered.iter().enumerate() {
        for (j, &c) in row.iter().enumerate() {
            assert!(
                c >= per_gain,
                "finger {i} branch {j}: covered {c} of {n}, bound {per_gain}"
            );
        }
    }
    let total: u64 = covered.iter().flatten().sum();
    let (lo, hi) = (
        binomial_lower_bound(6 * n, 0.95, RISK),
        6 * n - binomial_lower_bound(6 * n, 0.05, RISK),
    );
    eprintln!(
        "coverage of the 95 % intervals: {total} of {} = {:.4} (accepted {lo} to {hi}); \
         lack-of-fit alarms {lack_of_fit_alarms}, drift alarms {drift_alarms}",
        6 * n,
        total as f64 / (6 * n) as f64
    );
    assert!(total >= lo, "coverage {total} of {} below {lo}", 6 * n);
    // Not conservative either: a far too wide interval would pass the lower bound alone.
    assert!(total <= hi, "coverage {total} of {} above {hi}", 6 * n);
    // The tests at α = 0.01 do not raise more alarms than their level allows.
    let alarms = binomial_upper_bound(6 * n, 0.01, RISK);
    assert!(
        lack_of_fit_alarms <= alarms,
        "{lack_of_fit_alarms} > {alarms}"
    );
    assert!(drift_alarms <= alarms, "{drift_alarms} > {alarms}");
}

#[test]
fn under_gain_drift_the_between_sweep_interval_covers_and_drift_is_detected() {
    let truth = truth();
    let mut covered = 0u64;
    let mut detected = 0u64;
    let mut lack_of_fit_alarms = 0u64;
    for seed in SEEDS {
        let spec = SynthSpec {
            seed,
            drift: 0.02,
            ..SynthSpec::default()
        };
        let id = fit(&synthesize(&truth, &spec).unwrap());
        for (f, t) in id.fingers.iter().zip(&truth) {
            for b in BRANCHES {
                let bf = f.on(b);
                let [lo, hi] = bf.sweeps.interval.unwrap();
                covered += u64::from(lo <= t.on(b) && t.on(b) <= hi);
                detected += u64::from(bf.sweeps.drift.unwrap().rejected);
                // Drift is scatter between sweeps, not a misfit of the line.
                lack_of_fit_alarms += u64::from(bf.noise.within_noise() == Some(false));
                // Δ sees the drift: 2 % of the gain per sweep, up to about 2.5 σ over 50.
                assert!(bf.delta.max > 0.01 * t.on(b).abs() && bf.delta.max < 0.1 * t.on(b).abs());
                assert!(bf.delta.quantile <= bf.delta.max);
            }
        }
    }
    let n = 6 * SEEDS.count() as u64;
    let bound = binomial_lower_bound(n, 0.95, RISK);
    eprintln!("between-sweep interval coverage under drift: {covered} of {n} (bound {bound})");
    assert!(covered >= bound, "{covered} < {bound}");
    assert_eq!(detected, n, "a 2 % drift is found in every data set");
    let alarms = binomial_upper_bound(n, 0.01, RISK);
    assert!(
        lack_of_fit_alarms <= alarms,
        "{lack_of_fit_alarms} > {alarms}"
    );
}

#[test]
fn hysteresis_is_fitted_and_the_linear_model_is_said_not_to_explain_it() {
    let truth = truth();
    let h = 0.02;
    let mut covered = 0u64;
    let mut hysteresis_model_alarms = 0u64;
    for seed in SEEDS {
        let spec = SynthSpec {
            seed,
            hysteresis: Some(h),
            ..SynthSpec::default()
        };
        let id = fit(&synthesize(&truth, &spec).unwrap());
        for (f, t) in id.fingers.iter().zip(&truth) {
            for b in BRANCHES {
                let bf = f.on(b);
                let hy = bf.hysteresis.expect("rising and falling readings");
                assert_eq!((hy.rising, hy.falling), (bf.readings / 2, bf.readings / 2));
                assert!(hy.significant);
                covered += u64::from(hy.interval[0] <= h && h <= hy.interval[1]);
                // A symmetric loop leaves the pooled slope unbiased ...
                assert!((bf.gain - t.on(b)).abs() < 6.0 * bf.std_error.max(1e-5));
                // ... but the line alone does not explain the data, and the output says so.
                assert_eq!(bf.noise.within_noise(), Some(false), "{:?}", bf.noise);
                hysteresis_model_alarms += u64::from(hy.noise.within_noise() == Some(false));
            }
        }
    }
    let n = 6 * SEEDS.count() as u64;
    let bound = binomial_lower_bound(n, 0.95, RISK);
    eprintln!("hysteresis width interval coverage: {covered} of {n} (bound {bound})");
    assert!(covered >= bound, "{covered} < {bound}");
    let alarms = binomial_upper_bound(n, 0.01, RISK);
    assert!(
        hysteresis_model_alarms <= alarms,
        "{hysteresis_model_alarms} > {alarms}"
    );
}

#[test]
fn zero_pressure_is_in_neither_branch() {
    let truth = truth();
    let data = synthesize(&truth, &SynthSpec::default()).unwrap();
    let id = fit(&data);
    let f = &id.fingers[0];
    assert_eq!((f.readings, f.sweeps), (50 * 57, 50));
    assert_eq!(f.positive.readings, 50 * 40);
    assert_eq!(f.negative.readings, 50 * 16);
    assert_eq!(f.positive.dof, 50 * 40 - 1);
    assert_eq!(f.positive.pressure_range, [1.0, 40.0]);
    assert_eq!(f.negative.pressure_range, [-16.0, -1.0]);
    assert_eq!(f.zero.readings, 50);
    // The mean force at zero pressure is pure noise: σ / √50 ≈ 7e-4 N.
    assert!(f.zero.mean.unwrap().abs() < 5.0 * 0.005 / 50f64.sqrt());
    assert!((f.zero.std.unwrap() - 0.005).abs() < 0.002);
    // Without the zero-pressure readings, every fit is the same.
    let nonzero: Vec<Reading> = data.iter().copied().filter(|r| r.pressure != 0.0).collect();
    let without = fit(&nonzero);
    for (a, b) in id.fingers.iter().zip(&without.fingers) {
        assert_eq!(a.positive, b.positive);
        assert_eq!(a.negative, b.negative);
        assert_eq!(b.zero.readings, 0);
    }
}

#[test]
fn a_sensor_offset_is_rejected_with_the_evidence() {
    let mut data = synthesize(&truth(), &SynthSpec::default()).unwrap();
    for r in data.iter_mut().filter(|r| r.finger == 2) {
        r.force += 0.05;
    }
    match identify(&data, &Settings::default()) {
        Err(IdentifyError::NotThroughOrigin {
            finger,
            branch,
            evidence,
        }) => {
            assert_eq!((finger, branch), (2, Branch::Positive));
            assert!((evidence.intercept - 0.05).abs() < 6.0 * evidence.intercept_std_error);
            assert!(evidence.t > evidence.threshold && evidence.rejected);
            assert!(evidence.origin_residual_rms > 2.0 * evidence.line_residual_rms);
            let msg = IdentifyError::NotThroughOrigin {
                finger,
                branch,
                evidence,
            }
            .to_string();
            assert!(
                msg.contains("intercept c = 5.0") && msg.contains("not a line through the origin"),
                "{msg}"
            );
        }
        other => panic!("expected NotThroughOrigin, got {other:?}"),
    }
    // A test switched off accepts the same data.
    let off = Settings {
        origin_alpha: 0.0,
        ..Settings::default()
    };
    assert!(identify(&data, &off).is_ok());
}

#[test]
fn bad_data_are_named() {
    let one = |finger, sweep, pressure, force| Reading {
        finger,
        sweep,
        direction: Direction::Rising,
        pressure,
        force,
    };
    assert_eq!(
        identify(&[], &Settings::default()),
        Err(IdentifyError::Empty)
    );
    // No negative pressure at all.
    let positive_only: Vec<Reading> = (1..=5)
        .map(|k| one(1, 1, k as f64, 0.05 * k as f64))
        .collect();
    assert_eq!(
        identify(&positive_only, &Settings::default()),
        Err(IdentifyError::TooFewReadings {
            finger: 1,
            branch: Branch::Negative,
            readings: 0,
            pressures: 0
        })
    );
    // Three negative readings at one pressure.
    let mut one_pressure = positive_only.clone();
    one_pressure.extend((0..3).map(|_| one(1, 1, -2.0, 0.06)));
    let e = identify(&one_pressure, &Settings::default()).unwrap_err();
    assert_eq!(
        e,
        IdentifyError::TooFewReadings {
            finger: 1,
            branch: Branch::Negative,
            readings: 3,
            pressures: 1
        }
    );
    assert!(e.to_string().contains("pressure < 0 kPa"), "{e}");
    let mut nan = positive_only.clone();
    nan[3].force = f64::NAN;
    assert!(matches!(
        identify(&nan, &Settings::default()),
        Err(IdentifyError::NonFinite {
            index: 3,
            quantity: "force",
            ..
        })
    ));
    let bad = Settings {
        confidence: 1.0,
        ..Settings::default()
    };
    assert!(matches!(
        identify(&positive_only, &bad),
        Err(IdentifyError::Setting {
            name: "confidence",
            ..
        })
    ));
}

#[test]
fn synthetic_data_follow_the_protocol_and_the_seed() {
    let truth = truth();
    let spec = SynthSpec::default();
    let a = synthesize(&truth, &spec).unwrap();
    assert_eq!(a.len(), 3 * 50 * 57);
    assert_eq!(a, synthesize(&truth, &spec).unwrap());
    let b = synthesize(&truth, &SynthSpec { seed: 2, ..spec }).unwrap();
    assert_ne!(a, b);
    let first: Vec<f64> = a[..57].iter().map(|r| r.pressure).collect();
    assert_eq!(first, (-16..=40).map(f64::from).collect::<Vec<_>>());
    assert!(a[..57]
        .iter()
        .all(|r| r.finger == 1 && r.sweep == 1 && r.direction == Direction::Rising));
    assert_eq!((a.last().unwrap().finger, a.last().unwrap().sweep), (3, 50));
    // With hysteresis: a rising pass, then a falling pass back over the same pressures,
    // whose directions the sequence itself tells.
    let h = synthesize(
        &truth,
        &SynthSpec {
            hysteresis: Some(0.01),
            noise: 0.0,
            ..spec
        },
    )
    .unwrap();
    assert_eq!(h.len(), 3 * 50 * 114);
    let sweep: Vec<Reading> = h[..114].to_vec();
    assert_eq!(sweep[57].pressure, 40.0);
    assert_eq!(sweep[113].pressure, -16.0);
    let told: Vec<Direction> = sweep.iter().map(|r| r.direction).collect();
    let pressures: Vec<f64> = sweep.iter().map(|r| r.pressure).collect();
    assert_eq!(infer_directions(&pressures), told);
    assert!((sweep[57].force - sweep[56].force - 0.01).abs() < 1e-15);
    // Zero noise and no drift: the readings are the model.
    let exact = synthesize(&truth, &SynthSpec { noise: 0.0, ..spec }).unwrap();
    assert!(exact.iter().all(|r| {
        let g = truth[r.finger as usize - 1];
        r.force == g.on(Branch::of(r.pressure)) * r.pressure
    }));
}

#[test]
fn synthetic_parameters_are_checked() {
    let truth = truth();
    let cases: [(SynthSpec, &str); 6] = [
        (
            SynthSpec {
                sweeps: 0,
                ..SynthSpec::default()
            },
            "sweeps",
        ),
        (
            SynthSpec {
                noise: -1.0,
                ..SynthSpec::default()
            },
            "noise",
        ),
        (
            SynthSpec {
                drift: f64::NAN,
                ..SynthSpec::default()
            },
            "drift",
        ),
        (
            SynthSpec {
                hysteresis: Some(f64::INFINITY),
                ..SynthSpec::default()
            },
            "hysteresis",
        ),
        (
            SynthSpec {
                protocol: Protocol {
                    from: 0.0,
                    to: 10.5,
                    step: 1.0,
                },
                ..SynthSpec::default()
            },
            "to",
        ),
        (
            SynthSpec {
                sweeps: 1_000_000,
                ..SynthSpec::default()
            },
            "sweeps",
        ),
    ];
    for (spec, field) in cases {
        assert_eq!(synthesize(&truth, &spec).unwrap_err().field, field);
    }
    assert_eq!(Protocol::PAPER.pressures().unwrap().len(), 57);
}

#[test]
fn the_identification_is_written_into_a_scenario() {
    let mut base = ScenarioSpec::default();
    // An entry of one of the names written, an unrelated entry, and a spaced name.
    base.uncertainty
        .parameters
        .retain(|p| p.name != "hand.fingers[0].delta[0]");
    base.uncertainty
        .parameters
        .push(UncertainParameter::interval("hand.beta", 2.1, 2.9));
    let spec = SynthSpec {
        drift: 0.01,
        ..SynthSpec::default()
    };
    let id = fit(&synthesize(&truth(), &spec).unwrap());
    let out = apply_to_scenario(&base, &id, DeltaChoice::Max, TrueDeviation::AtBound).unwrap();
    for (i, (f, fit)) in out.hand.fingers.iter().zip(&id.fingers).enumerate() {
        assert_eq!(f.gains, [fit.positive.gain, fit.negative.gain]);
        assert_eq!(
            f.delta,
            [fit.positive.delta.max, fit.negative.delta.max],
            "true = a + Δ"
        );
        for (b, bf) in [&fit.positive, &fit.negative].into_iter().enumerate() {
            let name = format!("hand.fingers[{i}].delta[{b}]");
            let p: Vec<&UncertainParameter> = out
                .uncertainty
                .parameters
                .iter()
                .filter(|p| p.name == name)
                .collect();
            assert_eq!(p.len(), 1, "{name}");
            assert_eq!(p[0].interval, Some([-bf.delta.max, bf.delta.max]));
        }
    }
    // Others are kept, in order; the missing entry is appended.
    let names: Vec<&str> = out
        .uncertainty
        .parameters
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(
        &names[..3],
        ["arm.delta[0]", "arm.delta[1]", "arm.delta[2]"]
    );
    assert!(names.contains(&"hand.beta"));
    assert_eq!(names.last(), Some(&"hand.fingers[0].delta[0]"));
    assert_eq!(names.len(), base.uncertainty.parameters.len() + 1);
    armhand::scenario::Scenario::resolve(out.clone()).unwrap();
    // The quantile bound is the smaller one.
    let q = apply_to_scenario(&base, &id, DeltaChoice::Quantile, TrueDeviation::Zero).unwrap();
    assert!(q.hand.fingers.iter().all(|f| f.delta == [0.0, 0.0]));
    assert!(
        q.uncertainty.parameters.last().unwrap().interval.unwrap()[1]
            <= id.fingers[0].positive.delta.max
    );

    // Zero noise and drift: Δ = 0, so no interval is declared for the gains.
    let exact = fit(&synthesize(
        &truth(),
        &SynthSpec {
            noise: 0.0,
            ..SynthSpec::default()
        },
    )
    .unwrap());
    let out = apply_to_scenario(
        &ScenarioSpec::default(),
        &exact,
        DeltaChoice::Max,
        TrueDeviation::AtBound,
    )
    .unwrap();
    assert!(out
        .uncertainty
        .parameters
        .iter()
        .all(|p| !p.name.starts_with("hand.fingers")));

    // Two fingers in the data, three in the scenario.
    let two: Vec<FingerGains> = truth()[..2].to_vec();
    let id2 = fit(&synthesize(&two, &SynthSpec::default()).unwrap());
    assert_eq!(
        apply_to_scenario(&base, &id2, DeltaChoice::Max, TrueDeviation::AtBound),
        Err(ApplyError::FingerCount {
            data: 2,
            scenario: 3
        })
    );
    // The default scenario's kept deviation +0.02 flips the sign of finger 1's identified
    // negative gain (−0.0143 N/kPa, the default's true gain): a clear error.
    let e = apply_to_scenario(
        &ScenarioSpec::default(),
        &id,
        DeltaChoice::Max,
        TrueDeviation::Keep,
    )
    .unwrap_err();
    assert!(matches!(e, ApplyError::Invalid(_)), "{e}");
    assert!(e.to_string().contains("hand.fingers[0].delta"), "{e}");
    // A gain whose bound reaches zero.
    let mut wide = id.clone();
    wide.fingers[1].negative.delta.max = 1.0;
    assert!(matches!(
        apply_to_scenario(&base, &wide, DeltaChoice::Max, TrueDeviation::AtBound),
        Err(ApplyError::BoundCrossesZero {
            index: 1,
            branch: Branch::Negative,
            ..
        })
    ));
}

#[test]
fn noise_test_needs_replicates() {
    // One sweep: every pressure once.
    let spec = SynthSpec {
        sweeps: 1,
        ..SynthSpec::default()
    };
    let id = fit(&synthesize(&truth(), &spec).unwrap());
    let bf = &id.fingers[0].positive;
    assert!(matches!(bf.noise, NoiseTest::Untested { .. }));
    assert_eq!(bf.sweeps.sweeps, 1);
    assert_eq!(
        (bf.sweeps.std, bf.sweeps.interval, bf.sweeps.drift),
        (None, None, None)
    );
    assert_eq!(bf.delta.max, 0.0);
}
