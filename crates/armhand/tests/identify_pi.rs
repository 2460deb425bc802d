//! The Prandtl–Ishlinskii fit of `identify` (issue 29, item 5): a known PI model recovered
//! from synthesized data inside its bootstrap intervals, their coverage over 200 seeds, and
//! the lack-of-fit choice between no hysteresis, a constant width and PI.

use armhand::analysis::identify::{
    identify, synthesize, synthesize_pi, HysteresisModel, IdentifyError, PiSettings, Settings,
    SynthSpec,
};
use armhand::model::finger::FingerGains;
use armhand::scenario::HysteresisSpec;

const TRUTH: FingerGains = FingerGains {
    positive: 0.057468 + 0.02,
    negative: -0.034316 + 0.02,
};

/// Four plays on the grid `identify` chooses for −16 … 40 kPa with 4 thresholds and span
/// 0.25: 3.5, 7, 10.5, 14 kPa.
fn truth_pi() -> HysteresisSpec {
    HysteresisSpec {
        thresholds: vec![3.5, 7.0, 10.5, 14.0],
        weights: vec![0.004, 0.002, 0.002, 0.001],
        initial: None,
        width_scale: 1.0,
    }
}

fn settings(bootstrap: usize) -> Settings {
    Settings {
        pi: PiSettings {
            thresholds: 4,
            span: 0.25,
            bootstrap,
            seed: 7,
        },
        ..Settings::default()
    }
}

fn spec(seed: u64) -> SynthSpec {
    SynthSpec {
        sweeps: 30,
        noise: 0.005,
        seed,
        ..SynthSpec::default()
    }
}

/// `2 Σ w r`, N.
fn width(h: &HysteresisSpec) -> f64 {
    2.0 * h
        .thresholds
        .iter()
        .zip(&h.weights)
        .map(|(r, w)| r * w)
        .sum::<f64>()
}

#[test]
fn a_known_pi_model_is_recovered_inside_its_intervals() {
    let h = truth_pi();
    let data = synthesize_pi(&[TRUTH], &[Some(&h)], &spec(3)).expect("synth");
    let id = identify(&data, &settings(1000)).expect("identify");
    let pi = id.fingers[0].pi.as_ref().expect("a PI fit");
    assert_eq!(pi.thresholds, h.thresholds);
    assert_eq!(pi.lack_of_fit.chosen, HysteresisModel::PrandtlIshlinskii);
    let iv = pi.intervals.as_ref().expect("intervals");
    for (i, (w, b)) in h.weights.iter().zip(&iv.weights).enumerate() {
        assert!(b[0] <= *w && *w <= b[1], "weight {i}: {w} outside {b:?}");
        assert!(
            (pi.weights[i] - w).abs() < 0.25 * w,
            "weight {i}: {} vs {w}",
            pi.weights[i]
        );
    }
    let w = width(&h);
    assert!(
        iv.width[0] <= w && w <= iv.width[1],
        "{w} outside {:?}",
        iv.width
    );
    for (b, (g, t)) in [
        (0, (iv.gains[0], TRUTH.positive)),
        (1, (iv.gains[1], TRUTH.negative)),
    ] {
        assert!(g[0] <= t && t <= g[1], "gain {b}: {t} outside {g:?}");
    }
}

#[test]
fn the_lack_of_fit_test_picks_each_model_on_its_own_data() {
    // Memoryless (rising and falling passes, no loop).
    let flat = synthesize(
        &[TRUTH],
        &SynthSpec {
            hysteresis: Some(0.0),
            ..spec(5)
        },
    )
    .expect("synth");
    let id = identify(&flat, &settings(50)).expect("identify");
    let lof = id.fingers[0].pi.as_ref().expect("a PI fit").lack_of_fit;
    assert_eq!(lof.chosen, HysteresisModel::None);
    // A constant width.
    let box_loop = synthesize(
        &[TRUTH],
        &SynthSpec {
            hysteresis: Some(0.05),
            ..spec(5)
        },
    )
    .expect("synth");
    let id = identify(&box_loop, &settings(50)).expect("identify");
    let lof = id.fingers[0].pi.as_ref().expect("a PI fit").lack_of_fit;
    assert_eq!(lof.chosen, HysteresisModel::ConstantWidth, "{lof:#?}");
    // PI.
    let h = truth_pi();
    let data = synthesize_pi(&[TRUTH], &[Some(&h)], &spec(5)).expect("synth");
    let id = identify(&data, &settings(50)).expect("identify");
    let lof = id.fingers[0].pi.as_ref().expect("a PI fit").lack_of_fit;
    assert_eq!(lof.chosen, HysteresisModel::PrandtlIshlinskii, "{lof:#?}");
}

/// The bootstrap's 95 % intervals cover the true total width and each true weight in about
/// 95 % of 200 data sets. With 200 independent seeds a coverage count is binomial: its
/// standard deviation at p = 0.95 is √(0.95 · 0.05 / 200) = 1.54 %, so the test allows
/// three of them (±4.6 %) around 95 % for the total width and each weight, and the
/// percentile bootstrap over 30 sweeps is expected a little below nominal (its coverage
/// error is of order 1/K).
#[test]
fn the_intervals_cover_the_truth_near_95_percent_over_200_seeds() {
    let h = truth_pi();
    let w_true = width(&h);
    let seeds = 200u64;
    let mut width_hits = 0usize;
    let mut weight_hits = [0usize; 4];
    let mut gain_hits = [0usize; 2];
    for seed in 0..seeds {
        let data = synthesize_pi(&[TRUTH], &[Some(&h)], &spec(1000 + seed)).expect("synth");
        let id = identify(&data, &settings(1000)).expect("identify");
        let pi = id.fingers[0].pi.as_ref().expect("a PI fit");
        let iv = pi.intervals.as_ref().expect("intervals");
        let inside = |b: [f64; 2], v: f64| usize::from(b[0] <= v && v <= b[1]);
        width_hits += inside(iv.width, w_true);
        for ((hits, b), w) in weight_hits.iter_mut().zip(&iv.weights).zip(&h.weights) {
            *hits += inside(*b, *w);
        }
        gain_hits[0] += inside(iv.gains[0], TRUTH.positive);
        gain_hits[1] += inside(iv.gains[1], TRUTH.negative);
    }
    let cover = |hits: usize| hits as f64 / seeds as f64;
    eprintln!(
        "coverage over {seeds} seeds: width {:.3}, weights {:?}, gains {:?}",
        cover(width_hits),
        weight_hits.map(cover),
        gain_hits.map(cover)
    );
    let tolerance = 3.0 * (0.95f64 * 0.05 / seeds as f64).sqrt();
    for (what, hits) in [("width", width_hits)]
        .into_iter()
        .chain((0..4).map(|i| ("weight", weight_hits[i])))
    {
        let c = cover(hits);
        assert!(
            (c - 0.95).abs() <= tolerance,
            "{what}: coverage {c} outside 0.95 ± {tolerance}"
        );
    }
}

/// 256 thresholds over 501 sweeps would need 501 · 259² > 2²⁵ numbers of per-sweep Gram
/// matrices: refused with the figures, before any is made; 500 of the sweeps with 8
/// thresholds are accepted.
#[test]
fn too_large_a_bootstrap_store_is_refused_before_it_is_made() {
    let h = truth_pi();
    let s = Settings {
        pi: PiSettings {
            thresholds: 256,
            bootstrap: 1,
            ..PiSettings::default()
        },
        ..Settings::default()
    };
    let data = synthesize_pi(
        &[TRUTH],
        &[Some(&h)],
        &SynthSpec {
            sweeps: 501,
            ..spec(1)
        },
    )
    .expect("synth");
    match identify(&data, &s) {
        Err(e @ IdentifyError::PiTooLarge { .. }) => {
            let m = e.to_string();
            assert!(m.contains("256 thresholds over 501 sweeps"), "{m}");
            assert!(m.contains("--pi-thresholds"), "{m}");
        }
        other => panic!("expected PiTooLarge, got {other:?}"),
    }
    let fewer: Vec<_> = data.iter().filter(|r| r.sweep <= 500).copied().collect();
    let eight = Settings {
        pi: PiSettings {
            thresholds: 8,
            ..s.pi
        },
        ..s
    };
    let fit = identify(&fewer, &eight).expect("500 sweeps, 8 thresholds");
    assert_eq!(fit.fingers[0].pi.as_ref().map(|p| p.sweeps), Some(500));
}
