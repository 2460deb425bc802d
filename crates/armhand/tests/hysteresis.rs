//! A hysteretic true finger in the closed loop (issue 29 items 1–2): zero weights are the
//! paper's run bit for bit, the hysteresis changes the force tracking, the scenario's bounds
//! on `[hand.fingers.hysteresis]` are field errors, and the width scale is an uncertain
//! parameter.

use armhand::scenario::uncertainty::{ParamId, UncertainParameter};
use armhand::scenario::{HysteresisSpec, Scenario, ScenarioError, ScenarioSpec};
use armhand::simulation::known::hysteretic_paper;
use armhand::simulation::{simulate, Metrics, Outcome, Trajectory};

fn run(spec: ScenarioSpec) -> (Outcome, Metrics, Trajectory) {
    let sc = Scenario::resolve(spec).unwrap();
    let mut rec = (Metrics::for_scenario(&sc), Trajectory::for_scenario(&sc));
    let o = simulate(&sc, &mut rec);
    (o, rec.0, rec.1)
}

fn field_error(spec: ScenarioSpec) -> armhand::FieldError {
    match Scenario::resolve(spec) {
        Err(ScenarioError::Invalid(e)) => e,
        other => panic!("expected a field error, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn zero_weights_are_the_papers_run_bit_for_bit() {
    let (o0, m0, t0) = run(ScenarioSpec::default());
    let mut spec = hysteretic_paper(16);
    for f in &mut spec.hand.fingers {
        let h = f.hysteresis.as_mut().unwrap();
        h.weights.iter_mut().for_each(|w| *w = 0.0);
    }
    let (o1, m1, t1) = run(spec.clone());
    assert_eq!(o0, o1);
    for i in 0..3 {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&t0.force[i]), bits(&t1.force[i]), "finger {i}");
        assert_eq!(bits(&t0.pressure[i]), bits(&t1.pressure[i]), "finger {i}");
    }
    assert_eq!(m0.force_error_max.to_bits(), m1.force_error_max.to_bits());
    // So is a width scale of 0 on non-zero weights.
    let mut spec = hysteretic_paper(16);
    for f in &mut spec.hand.fingers {
        f.hysteresis.as_mut().unwrap().width_scale = 0.0;
    }
    let (_, m2, t2) = run(spec);
    assert_eq!(t0.force, t2.force);
    assert_eq!(m0.force_error_rms(), m2.force_error_rms());
}

#[test]
fn hysteresis_changes_the_force_tracking_and_the_run_completes() {
    let (o0, m0, t0) = run(ScenarioSpec::default());
    let (o1, m1, t1) = run(hysteretic_paper(16));
    assert!(matches!(o0, Outcome::Completed { .. }), "{o0}");
    assert!(matches!(o1, Outcome::Completed { .. }), "{o1}");
    // Another force history …
    let diff = t0.force[0]
        .iter()
        .zip(&t1.force[0])
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff > 1e-4, "largest force difference {diff:e} N");
    // … and the observer still rejects the plant's deviation: the settled error stays of
    // the memoryless run's order (the hysteresis is a bounded, Lipschitz perturbation).
    let (e0, e1) = (m0.force_error_max_settled, m1.force_error_max_settled);
    assert!(e1 != e0 && e1 < 0.1, "settled force error {e0} → {e1} N");
    // The arm does not see the hand.
    assert_eq!(t0.e_xy, t1.e_xy);
}

#[test]
fn hysteresis_bounds_are_field_errors() {
    let base = || {
        let mut s = ScenarioSpec::default();
        s.hand.fingers[1].hysteresis = Some(HysteresisSpec {
            thresholds: vec![0.5, 1.0],
            weights: vec![0.01, 0.01],
            initial: None,
            width_scale: 1.0,
        });
        s
    };
    assert!(Scenario::resolve(base()).is_ok());
    let edit = |f: &dyn Fn(&mut HysteresisSpec)| {
        let mut s = base();
        f(s.hand.fingers[1].hysteresis.as_mut().unwrap());
        field_error(s)
    };
    let e = edit(&|h| {
        h.thresholds = (0..257).map(|k| k as f64).collect();
        h.weights = vec![0.0; 257];
    });
    assert_eq!(e.field, "hand.fingers[1].hysteresis.thresholds");
    assert_eq!(e.value, "\"a list of 257 thresholds\"");
    assert!(e.bound.contains("256"), "{e}");
    let e = edit(&|h| h.thresholds[0] = -0.5);
    assert_eq!(
        (e.field.as_str(), e.value.as_str()),
        ("hand.fingers[1].hysteresis.thresholds[0]", "-0.5")
    );
    let e = edit(&|h| h.thresholds[1] = f64::NAN);
    assert_eq!(e.field, "hand.fingers[1].hysteresis.thresholds[1]");
    let e = edit(&|h| h.thresholds = vec![1.0, 0.5]);
    assert!(e.bound.contains("ascending"), "{e}");
    let e = edit(&|h| h.weights = vec![0.01]);
    assert_eq!(e.field, "hand.fingers[1].hysteresis.weights");
    // A weight that makes the force fall with the pressure on the operating branch:
    // ã_1 = 0.093618, and 0.01 − 0.2 < −0.093618.
    let e = edit(&|h| h.weights[1] = -0.2);
    assert_eq!(
        (e.field.as_str(), e.value.as_str()),
        ("hand.fingers[1].hysteresis.weights[1]", "-0.2")
    );
    assert!(
        e.bound.contains("monotone") && e.bound.contains("> 0"),
        "{e}"
    );
    // A state outside the play's band, or one no history reaches.
    let e = edit(&|h| h.initial = Some(vec![0.6, 0.0]));
    assert_eq!(e.field, "hand.fingers[1].hysteresis.initial[0]");
    assert!(e.bound.contains("band"), "{e}");
    let e = edit(&|h| h.initial = Some(vec![0.5, -0.5]));
    assert_eq!(e.field, "hand.fingers[1].hysteresis.initial[1]");
    let e = edit(&|h| h.width_scale = -1.0);
    assert_eq!(e.field, "hand.fingers[1].hysteresis.width_scale");
    let e = edit(&|h| h.width_scale = f64::INFINITY);
    assert_eq!(e.field, "hand.fingers[1].hysteresis.width_scale");
    // On the negative branch the force must keep falling with the pressure: positive
    // weights past |ã_2| = 0.023959 break it.
    let mut s = base();
    s.hand.branch = armhand::rcf::hand::BranchRule::Negative;
    assert!(Scenario::resolve(s.clone()).is_ok());
    s.hand.fingers[1].hysteresis.as_mut().unwrap().weights = vec![0.01, 0.02];
    let e = field_error(s);
    assert!(e.bound.contains("< 0"), "{e}");
}

#[test]
fn the_width_scale_is_an_uncertain_parameter() {
    let id = ParamId::parse("hand.fingers[2].hysteresis.width_scale").unwrap();
    assert_eq!(id, ParamId::FingerHysteresisScale { finger: 2 });
    assert_eq!(id.name(), "hand.fingers[2].hysteresis.width_scale");
    let mut spec = hysteretic_paper(4);
    assert_eq!(id.get(&spec), Some(1.0));
    id.set(&mut spec, 1.5);
    assert_eq!(id.get(&spec), Some(1.5));
    let declare = |spec: &mut ScenarioSpec, name: &str, lo: f64, hi: f64| {
        spec.uncertainty.parameters = vec![UncertainParameter::interval(name, lo, hi)];
        spec.uncertainty.follows_hand = false;
    };
    let mut s = hysteretic_paper(4);
    declare(&mut s, "hand.fingers[2].hysteresis.width_scale", 0.0, 2.0);
    let sc = Scenario::resolve(s.clone()).unwrap();
    // A sample's scenario carries the sampled scale into the true finger.
    let mut at = s.clone();
    id.set(&mut at, 2.0);
    let pi = at.hand.fingers[2].hysteresis_operator().unwrap();
    let w0 = s.hand.fingers[2].hysteresis.as_ref().unwrap().weights[0];
    assert!((pi.weights()[0] - 2.0 * w0).abs() < 1e-15);
    drop(sc);
    // A finger without the section, a finger the hand lacks, a scale the monotonicity
    // bound rejects: field errors naming the declaration.
    let mut s = ScenarioSpec::default();
    declare(&mut s, "hand.fingers[0].hysteresis.width_scale", 0.0, 2.0);
    let e = field_error(s);
    assert_eq!(e.field, "uncertainty.parameters[0].name");
    assert!(e.bound.contains("no [hand.fingers.hysteresis]"), "{e}");
    let mut s = hysteretic_paper(4);
    declare(&mut s, "hand.fingers[5].hysteresis.width_scale", 0.0, 2.0);
    assert_eq!(field_error(s).field, "uncertainty.parameters[0].name");
    let mut s = hysteretic_paper(4);
    s.hand.fingers[0].hysteresis.as_mut().unwrap().weights[3] = -0.03;
    assert!(Scenario::resolve(s.clone()).is_ok());
    declare(&mut s, "hand.fingers[0].hysteresis.width_scale", 0.0, 10.0);
    let e = field_error(s);
    assert_eq!(e.field, "uncertainty.parameters[0].interval");
    assert!(e.bound.contains("monotone"), "{e}");
}

/// `compare`'s PI baseline runs around the same hysteretic true finger (zero weights: eq. 5
/// bit for bit).
#[test]
fn the_pi_baseline_sees_the_same_true_finger() {
    use armhand::analysis::baseline::pi_fingers;
    use armhand::operators::CausalOperator;
    let forces = |spec: ScenarioSpec| -> Vec<u64> {
        let sc = Scenario::resolve(spec).unwrap();
        let mut laws = pi_fingers(&sc);
        let t = sc.tables();
        let mut out = Vec::new();
        for (&r, &unit) in t.r2.iter().zip(&t.u2d_unit).take(sc.samples()) {
            let ud = sc.spec().hand.disturbance.from_unit(unit);
            for law in &mut laws {
                out.push(law.step(&(r, ud)).unwrap().force.to_bits());
            }
        }
        out
    };
    let plain = forces(ScenarioSpec::default());
    assert_ne!(plain, forces(hysteretic_paper(16)));
    let mut zero = hysteretic_paper(16);
    for f in &mut zero.hand.fingers {
        f.hysteresis.as_mut().unwrap().width_scale = 0.0;
    }
    assert_eq!(plain, forces(zero));
}

/// The hand of scenarios/hysteretic-hand.toml: eight plays per finger.
fn shipped() -> ScenarioSpec {
    hysteretic_paper(8)
}

#[test]
fn compare_has_the_compensation_rows_and_the_mismatched_ones_are_worse() {
    // The exact model: Δ = 0 and no pressure disturbance, so that the exact inverse makes
    // the finger eq. (5) again.
    let mut spec = shipped();
    spec.hand.disturbance.bias = 0.0;
    spec.hand.disturbance.amplitude = 0.0;
    for f in &mut spec.hand.fingers {
        f.delta = [0.0, 0.0];
    }
    let sc = Scenario::resolve(spec).unwrap();
    let rows = armhand::analysis::compare::compensation_rows(&sc, true);
    let names: Vec<&str> = rows.iter().map(|r| r.name).collect();
    assert_eq!(
        names,
        [
            "memoryless",
            "uncompensated",
            "exact-inverse",
            "inverse-width-0.5",
            "inverse-width-1.5"
        ]
    );
    let row = |j: usize| {
        let r = rows[j].row.as_ref().unwrap();
        assert!(
            matches!(r.outcome, Outcome::Completed { .. }),
            "{}",
            r.outcome
        );
        r
    };
    let rms = |j: usize| row(j).figures.force_error_rms_n.unwrap();
    let settled = |j: usize| row(j).figures.force_error_max_settled_n.unwrap();
    // The exact inverse gives the memoryless run's force, sample by sample, to round-off …
    let (m, e) = (
        row(0).curves.as_ref().unwrap(),
        row(2).curves.as_ref().unwrap(),
    );
    let worst = m
        .force_error
        .iter()
        .zip(&e.force_error)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "exact inverse − memoryless: {worst:e} N");
    // … which the hysteresis alone does not …
    assert!(rms(1) > 2.0 * rms(2), "{} vs {}", rms(1), rms(2));
    // … and a mismatched inverse is worse than the exact one, both ways.
    for j in [3, 4] {
        assert!(
            rms(j) > 2.0 * rms(2),
            "{}: {} vs {}",
            names[j],
            rms(j),
            rms(2)
        );
        assert!(settled(j) > settled(2), "{}", names[j]);
    }
    // The uncompensated row is the scenario as declared.
    let plain = armhand::analysis::compare::Row::run(
        armhand::analysis::baseline::Controller::RrcfHand,
        &sc,
        false,
    );
    assert_eq!(plain.figures, row(1).figures);
    // No hysteresis, no rows.
    let paper = Scenario::paper();
    assert!(armhand::analysis::compare::compensation_rows(&paper, false).is_empty());
}

#[test]
fn on_the_papers_hand_every_compensation_row_completes() {
    // With the paper's Δ = 0.02 and disturbance the exact inverse is not eq. (5) (the
    // compensator inverts a_b, the plant is ã_b); the rows complete, and the figures are
    // what docs/compare.md reports.
    let sc = Scenario::resolve(shipped()).unwrap();
    for r in armhand::analysis::compare::compensation_rows(&sc, false) {
        let row = r.row.unwrap();
        assert!(
            matches!(row.outcome, Outcome::Completed { .. }),
            "{}: {}",
            r.name,
            row.outcome
        );
        eprintln!(
            "{}: rms {:e} settled {:e}",
            r.name,
            row.figures.force_error_rms_n.unwrap(),
            row.figures.force_error_max_settled_n.unwrap()
        );
    }
}

#[test]
fn compensation_bounds_are_field_errors() {
    use armhand::rcf::hand::BranchRule;
    use armhand::scenario::CompensationSpec;
    fn comp(s: &mut ScenarioSpec) -> &mut CompensationSpec {
        s.hand.fingers[1].compensation.as_mut().unwrap()
    }
    let with = |f: &dyn Fn(&mut ScenarioSpec)| {
        let mut s = shipped();
        s.hand.fingers[1].compensation = Some(CompensationSpec::default());
        f(&mut s);
        s
    };
    // The default model is the true hysteresis: valid.
    assert!(Scenario::resolve(with(&|_| {})).is_ok());
    let e = field_error(with(&|s| comp(s).width_scale = -0.5));
    assert_eq!(
        (e.field.as_str(), e.value.as_str(), e.bound.as_str()),
        (
            "hand.fingers[1].compensation.width_scale",
            "-0.5",
            "must be ≥ 0"
        )
    );
    let e = field_error(with(&|s| comp(s).width_scale = f64::NAN));
    assert_eq!(e.field, "hand.fingers[1].compensation.width_scale");
    let e = field_error(with(&|s| comp(s).thresholds = Some(vec![0.5, 0.25])));
    assert_eq!(e.field, "hand.fingers[1].compensation.weights");
    assert!(e.bound.contains("both or neither"), "{e}");
    let e = field_error(with(&|s| {
        comp(s).thresholds = Some(vec![0.5, 0.25]);
        comp(s).weights = Some(vec![0.01, 0.01]);
    }));
    assert_eq!(e.field, "hand.fingers[1].compensation.thresholds[1]");
    assert!(e.bound.contains("ascending"), "{e}");
    let e = field_error(with(&|s| {
        comp(s).thresholds = Some(vec![0.5, 1.0]);
        comp(s).weights = Some(vec![0.01, -0.2]);
    }));
    assert_eq!(
        (e.field.as_str(), e.value.as_str()),
        ("hand.fingers[1].compensation.weights[1]", "-0.2")
    );
    assert!(
        e.bound.contains("> 0 on the operating (positive) branch"),
        "{e}"
    );
    let e = field_error(with(&|s| comp(s).initial = Some(vec![9.0; 8])));
    assert_eq!(e.field, "hand.fingers[1].compensation.initial[0]");
    // Without a true hysteresis to inherit from, the model's plays are needed.
    let e = field_error(with(&|s| s.hand.fingers[1].hysteresis = None));
    assert_eq!(
        (e.field.as_str(), e.value.as_str()),
        ("hand.fingers[1].compensation.thresholds", "\"absent\"")
    );
    // The sign-of-error rule has no branch to invert on.
    let e = field_error(with(&|s| s.hand.branch = BranchRule::SignOfError));
    assert_eq!(e.field, "hand.fingers[1].compensation.enabled");
    // Switched off, the section's bounds still hold and the run is the uncompensated one.
    let off = with(&|s| comp(s).enabled = false);
    let (_, m_off, _) = run(off);
    let (_, m_plain, _) = run(shipped());
    assert_eq!(m_off.force_error_rms(), m_plain.force_error_rms());
}

mod certificate {
    use super::*;
    use armhand::analysis::check::hysteresis::{finger_hysteresis, hysteresis_figure};

    /// A one-finger hand with a margin: Δ = 0.005 on the thumb (the memoryless figure
    /// β Δ / a = 0.2175), eight plays of 0.002 N/kPa.
    fn margin_spec() -> ScenarioSpec {
        let mut spec = shipped();
        spec.hand.fingers.truncate(1);
        let f = &mut spec.hand.fingers[0];
        f.delta = [0.005, 0.005];
        f.hysteresis.as_mut().unwrap().weights = vec![0.002; 8];
        // The declared Δ interval of the operating branch: [−0.005, 0.005].
        spec.uncertainty.parameters = vec![UncertainParameter::interval(
            "hand.fingers[0].delta[0]",
            -0.005,
            0.005,
        )];
        spec.uncertainty.follows_hand = false;
        spec
    }

    #[test]
    fn the_bound_is_the_hand_computed_one_and_bisection_sits_on_the_flip() {
        let sc = Scenario::resolve(margin_spec()).unwrap();
        let c = finger_hysteresis(&sc, 0).unwrap();
        let (a, beta, d, sum) = (0.057468, 2.5, 0.005, 8.0 * 0.002);
        assert_eq!(c.weights_abs_sum_n_per_kpa, sum);
        let u = &c.uncompensated;
        // ς Σ |w| at ς = 1, and condition (4)'s figure β (|Δ| + ς Σ |w|) / a.
        assert!((u.lipschitz_n_per_kpa - sum).abs() < 1e-15);
        let want = beta * (d + sum) / a;
        assert!((u.figure - want).abs() < 1e-12, "{} vs {want}", u.figure);
        assert_eq!(u.certified, want < 1.0);
        // The largest certified ς: the closed form (a / β − Δ) / Σ |w| …
        let star = (a / beta - d) / sum;
        let got = u.width_scale_certified.unwrap();
        assert!((got - star).abs() < 1e-9, "{got} vs {star}");
        assert_eq!(u.width_scale_certified_low, Some(0.0));
        // … where the condition flips: just below holds, just above fails.
        let fig = |s: f64, comp: bool| hysteresis_figure(&sc, 0, s, comp).unwrap();
        assert!(fig(got * (1.0 - 1e-6), false) < 1.0);
        assert!(fig(got * (1.0 + 1e-6), false) > 1.0);
        // The compensated interval's ends flip the compensated condition the same way.
        let k = &c.compensated;
        let (lo, hi) = (
            k.width_scale_certified_low.unwrap(),
            k.width_scale_certified.unwrap(),
        );
        assert!(lo < hi, "{lo} {hi}");
        assert!(fig(hi * (1.0 - 1e-6), true) < 1.0 && fig(hi * (1.0 + 1e-6), true) > 1.0);
        if lo > 0.0 {
            assert!(fig(lo * (1.0 + 1e-6), true) < 1.0 && fig(lo * (1.0 - 1e-6), true) > 1.0);
        }
        // The compensated bound by hand: L(C) = a L(Γ_m⁻¹) = 2 − a / (a + Σ w) for positive
        // weights; at ς = (ã / a) ς_m with ã = a + d the Δ = +d end cancels exactly, the
        // Δ = −d end leaves Σ |w| |(1 + d/a) − (1 − d/a)| = 2 d Σ |w| / a.
        let lc = 2.0 - a / (a + sum);
        let cancel = (a + d) / a;
        let want = beta * (d + 2.0 * d * sum / a * lc) / a;
        assert!(
            (fig(cancel, true) - want).abs() < 1e-12,
            "{} vs {want}",
            fig(cancel, true)
        );
        assert!(lo < cancel && cancel < hi);
        eprintln!("{c:#?}");
    }

    #[test]
    fn the_simulated_width_is_at_least_the_certified_one() {
        let sc = Scenario::resolve(margin_spec()).unwrap();
        let c = finger_hysteresis(&sc, 0).unwrap();
        for side in [&c.uncompensated, &c.compensated] {
            let cert = side.width_scale_certified.unwrap();
            let sim = side.width_scale_simulated.unwrap();
            assert!(
                sim >= cert,
                "compensated {}: simulated {sim} < certified {cert}",
                side.compensated
            );
            assert!(side.consistent);
        }
    }

    #[test]
    fn a_memoryless_finger_has_no_certificate() {
        let sc = Scenario::paper();
        assert!(finger_hysteresis(&sc, 0).is_none());
    }
}
