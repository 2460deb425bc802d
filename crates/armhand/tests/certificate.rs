//! The arm's certificate: known answers.

use armhand::analysis::check::cert::{
    certify, certify_inner_loop, inner_loop_refusal, InnerLoopRefusal,
};
use armhand::model::arm::ArmParams;
use armhand::operators::signal::Vec2;
use armhand::rcf::arm::A1;
use armhand::scenario::RegionSpec;
use nalgebra::{Complex, SymmetricEigen};

fn gains(kp: f64, kd: f64, ki: f64) -> A1 {
    A1 {
        kp: Vec2::repeat(kp),
        kd: Vec2::repeat(kd),
        ki: Vec2::repeat(ki),
    }
}

/// `sup_ω |G_λ(jω)|` over the eigenvalues λ of the constant `M`, for the linear arm with a
/// uniformly scaled true arm `M̃ = (1 + δ) M`: per eigen-direction of `M`,
/// `G_λ(s) = A′(s) · (−δ λ s²) / ((1 + δ) λ s² + A_in(s)) / (λ s² + A1(s))`.
fn hinf_closed_form(m_eig: &[f64], delta: f64, a1: (f64, f64, f64), inner: (f64, f64, f64)) -> f64 {
    let poly = |g: (f64, f64, f64), s: Complex<f64>| g.0 + g.1 * s + g.2 / s;
    let outer = (a1.0 - inner.0, a1.1 - inner.1, a1.2 - inner.2);
    let mag = |lam: f64, om: f64| {
        let s = Complex::new(0.0, om);
        let num = poly(outer, s) * (-delta * lam) * s * s;
        let den = ((1.0 + delta) * lam * s * s + poly(inner, s)) * (lam * s * s + poly(a1, s));
        (num / den).norm()
    };
    let mut best: f64 = 0.0;
    for &lam in m_eig {
        // dense log grid, then golden-section refinement around the best grid point
        let grid: Vec<f64> = (0..=20000)
            .map(|k| 10f64.powf(-3.0 + 7.0 * k as f64 / 20000.0))
            .collect();
        let (k, _) = grid
            .iter()
            .enumerate()
            .map(|(k, &w)| (k, mag(lam, w)))
            .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        let (mut a, mut b) = (grid[k.saturating_sub(1)], grid[(k + 1).min(grid.len() - 1)]);
        let r = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..200 {
            let c = b - r * (b - a);
            let d = a + r * (b - a);
            if mag(lam, c) > mag(lam, d) {
                b = d
            } else {
                a = c
            }
        }
        best = best.max(mag(lam, 0.5 * (a + b)));
    }
    best
}

#[test]
fn linear_arm_bound_is_its_hinf_norm() {
    // Z2 = 0: M constant, the arm linear; M̃ = 1.5 M. An inner PID (Ki′ > 0) has no marginal
    // mode, so the lemma is applied unweighted (σ = 0) and is exact for a linear system.
    let model = ArmParams::new([0.4507, 0.0, 0.1530]);
    let delta = 0.5;
    let truth = model.perturbed([delta; 3]);
    let a1 = gains(400.0, 40.0, 2000.0);
    let inner = gains(400.0, 40.0, 1000.0);
    let region = RegionSpec::default();
    let q = certify(&model, &[truth], &a1, &inner, &region, 0.0);
    let eig = SymmetricEigen::new(model.mass_matrix_cos(1.0)).eigenvalues;
    let h = hinf_closed_form(
        eig.as_slice(),
        delta,
        (400.0, 40.0, 2000.0),
        (400.0, 40.0, 1000.0),
    );
    eprintln!("{q:?} hinf {h}");
    let u = q.gamma.expect("certified");
    assert!(u >= h * (1.0 - 1e-6) && u <= 1.01 * h, "U = {u}, H∞ = {h}");
}

#[test]
fn a_negative_inner_kd_is_refused() {
    let truth = ArmParams::new([0.4507, 0.1575, 0.1530]).perturbed([0.5; 3]);
    let r = inner_loop_refusal(&truth, &gains(400.0, -10.0, 0.0), &RegionSpec::default());
    assert_eq!(
        r,
        Some(InnerLoopRefusal::Gains {
            joint: 1,
            kp: 400.0,
            kd: -10.0,
            ki: 0.0
        })
    );
    assert!(inner_loop_refusal(&truth, &gains(400.0, 40.0, 0.0), &RegionSpec::default()).is_none());
}

#[test]
fn the_closed_loop_is_the_same_whichever_factorization() {
    use armhand::control::{FactoredArm, RrcfArm};
    use armhand::scenario::{FactorizationSpec, IntegrationMethod, Scenario, ScenarioSpec};
    use armhand::simulation::{Recorder, Sample, Simulator};
    struct Rec(Vec<(Vec2, Vec2)>);
    impl Recorder for Rec {
        fn record(&mut self, s: &Sample<'_>) {
            self.0.push((s.q, s.tau));
        }
    }
    // RK4 (fixed steps): dopri5's accepted steps depend on round-off, which would blur the
    // comparison to the error tolerance.
    let mut spec0 = ScenarioSpec::default();
    spec0.simulation.method = IntegrationMethod::Rk4;
    let base = Scenario::resolve(spec0.clone()).unwrap();
    let mut reference = Rec(Vec::new());
    let law = RrcfArm {
        a1: base.arm_rcf().a1,
    };
    let _ = Simulator::with_laws(&base, law, base.finger_channels()).run(&mut reference);
    for (kp, kd, ki) in [
        (0.0, 0.0, 0.0),
        (400.0, 40.0, 0.0),
        (400.0, 40.0, 2000.0),
        (100.0, -5.0, 7.0),
    ] {
        let mut spec = spec0.clone();
        spec.arm.factorization = FactorizationSpec { kp, kd, ki };
        let sc = Scenario::resolve(spec).unwrap();
        let mut rec = Rec(Vec::new());
        let law = FactoredArm {
            f: sc.arm_factorization(),
        };
        let _ = Simulator::with_laws(&sc, law, sc.finger_channels()).run(&mut rec);
        assert_eq!(rec.0.len(), reference.0.len());
        let worst = rec
            .0
            .iter()
            .zip(&reference.0)
            .map(|(a, b)| {
                ((a.0 - b.0).norm() / (1.0 + b.0.norm()))
                    .max((a.1 - b.1).norm() / (1.0 + b.1.norm()))
            })
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "A_in = ({kp}, {kd}, {ki}): {worst:e}");
    }
}

#[test]
fn one_certificate_covers_the_hull_of_its_true_arms() {
    // The linear arm of `linear_arm_bound_is_its_hinf_norm` with M̃ = (1 + δ) M for every δ in
    // [0.2, 0.5]: one storage function written at the two ends must bound the H∞ norm at
    // every δ between them (soundness). It is not tight: one storage function and one
    // Finsler multiplier for both ends gave 7.7× the worst norm (measured: U = 0.1125 against
    // 0.01456); the second assertion guards that figure, not a theorem.
    let model = ArmParams::new([0.4507, 0.0, 0.1530]);
    let ends = [0.2, 0.5];
    let truths = ends.map(|d| model.perturbed([d; 3]));
    let (a1, inner) = ((400.0, 40.0, 2000.0), (400.0, 40.0, 1000.0));
    let region = RegionSpec::default();
    let q = certify(
        &model,
        &truths,
        &gains(a1.0, a1.1, a1.2),
        &gains(inner.0, inner.1, inner.2),
        &region,
        0.0,
    );
    let eig = SymmetricEigen::new(model.mass_matrix_cos(1.0)).eigenvalues;
    let worst = (0..=30)
        .map(|k| ends[0] + (ends[1] - ends[0]) * k as f64 / 30.0)
        .map(|d| hinf_closed_form(eig.as_slice(), d, a1, inner))
        .fold(0.0, f64::max);
    let u = q.gamma.expect("certified");
    eprintln!("hull: U = {u}, worst H∞ over δ ∈ [0.2, 0.5] = {worst}");
    assert!(
        u >= worst * (1.0 - 1e-6),
        "U = {u} below the worst H∞ {worst}"
    );
    assert!(u <= 8.0 * worst, "U = {u}, worst H∞ = {worst}");
    // and the points the hull covers
    let v = [[0.2; 3], [0.5; 3]];
    assert!(armhand::analysis::check::cert::in_hull(&v, &[0.3; 3]));
    assert!(!armhand::analysis::check::cert::in_hull(
        &v,
        &[0.3, 0.3, 0.31]
    ));
    assert!(!armhand::analysis::check::cert::in_hull(&v, &[0.6; 3]));
}

/// `check --certify-box` end to end on a box that is a segment of δ₁ (the other two fixed at
/// the scenario's 0.5): the LMI is written for the segment's two ends, their hull is the
/// whole box, so every point `check` evaluates is covered. Without `certify_box` only the
/// scenario's own δ is: the other points evaluated are reported as uncertified.
#[test]
fn certify_box_covers_the_box_when_the_box_is_its_hull() {
    use armhand::analysis::check::{check, CheckSettings};
    use armhand::scenario::uncertainty::UncertainParameter;
    use armhand::scenario::{Scenario, ScenarioSpec};
    let mut spec = ScenarioSpec::default();
    spec.simulation.horizon = 2.0;
    spec.simulation.settle_time = 0.0;
    spec.uncertainty.parameters = vec![UncertainParameter::interval("arm.delta[0]", 0.4, 0.5)];
    spec.uncertainty.follows_hand = false;
    let sc = Scenario::resolve(spec).unwrap();
    assert_eq!(sc.spec().arm.delta, [0.5, 0.5, 0.5]);

    let boxed = check(
        &sc,
        &CheckSettings {
            certify_box: true,
            pairs: 2,
            ..CheckSettings::default()
        },
    )
    .arm_certificate;
    let mut ends = boxed.certified_vertices.clone();
    ends.sort_by(|a, b| a[0].total_cmp(&b[0]));
    assert_eq!(ends, vec![[0.4, 0.5, 0.5], [0.5, 0.5, 0.5]]);
    assert!(boxed.excluded_corners.is_empty());
    assert_eq!(boxed.covered_fraction, Some(1.0));
    assert!(boxed.uncertified_points.is_empty(), "{boxed:?}");
    assert!(boxed.covered_points.len() >= 2, "{boxed:?}");
    assert!(boxed.covered_points.iter().any(|p| p[0] < 0.5));
    let u_box = boxed
        .upper_bound
        .expect("a verified bound over the segment");

    let settings = CheckSettings {
        pairs: 2,
        ..CheckSettings::default()
    };
    let own = check(&sc, &settings).arm_certificate;
    assert_eq!(own.certified_vertices, vec![[0.5, 0.5, 0.5]]);
    assert_eq!(own.covered_fraction, None);
    assert_eq!(own.covered_points, vec![[0.5, 0.5, 0.5]]);
    assert!(!own.uncertified_points.is_empty());
    let u_own = own
        .upper_bound
        .expect("a verified bound at the scenario's δ");
    // One storage function for more arms proves no less than one for the scenario's alone
    // (up to the solver's tolerance).
    assert!(u_box >= u_own * (1.0 - 1e-6), "{u_box} < {u_own}");
}

/// The region by the bound, on the paper's scenario: proved, and sound and tight against the
/// simulated closed loop (the same loop, `the_closed_loop_is_the_same_whichever_factorization`):
/// the error the bound allows is at least the simulated one, and within 1.5× of it. A region
/// whose speed bound the reference itself exceeds is not proved, and the reason says so.
#[test]
fn the_region_is_proved_around_the_nominal_run() {
    use armhand::analysis::check::region::{prove, Nominal};
    use armhand::analysis::check::TrueRun;
    use armhand::scenario::{Scenario, ScenarioSpec};
    let sc = Scenario::resolve(ScenarioSpec::default()).unwrap();
    let f = sc.arm_factorization();
    let (model, truth) = (sc.arm_model(), sc.arm_truth());
    let nominal = Nominal::of(&sc, &model, &f.inner);
    let run = |region: &RegionSpec| {
        let c = certify_inner_loop(&[truth], &f.inner, region);
        assert!(c.gamma.is_some(), "{c:?}");
        prove(&nominal, &[truth], region, &c.state_bound, 0)
    };
    let region = sc.spec().arm.region;
    let p = run(&region);
    assert!(p.holds, "{p:?}");
    let sim = TrueRun::of(&sc).joint_error_max;
    assert!(
        p.error * std::f64::consts::SQRT_2 >= sim,
        "bound {} < simulated {sim}",
        p.error
    );
    assert!(p.error <= 1.5 * sim, "bound {} vs simulated {sim}", p.error);
    assert!(p.deviation < 1e-3 && p.alpha < region.alpha, "{p:?}");

    let slow = RegionSpec {
        omega: 2.0,
        ..region
    };
    let q = run(&slow);
    assert!(!q.holds, "{q:?}");
    assert!(
        q.why_not
            .as_deref()
            .is_some_and(|w| w.contains("joint speed")),
        "{q:?}"
    );
}

/// The region sweep's runs (`region::extent`, a confirmation by simulation): at the scenario's
/// δ the trajectory lies inside what the bound proves (the proof is sound against it) and
/// reaches most of it (the bound's speed and elbow range within 1 % of it; the bound's
/// acceleration, an interval evaluation, at most 1.5× the simulated one), and its figures do
/// not depend on the run's step once the fastest mode is resolved; a physical arm whose
/// fastest mode RK4 cannot resolve at the step's limit is reported as unresolved, not as a
/// divergence of the system.
#[test]
fn the_region_sweep_runs_agree_with_the_bound_and_name_what_they_cannot_resolve() {
    use armhand::analysis::check::region::{extent, prove, ExtentError, Nominal};
    use armhand::scenario::{Scenario, ScenarioSpec};
    let sc = Scenario::resolve(ScenarioSpec::default()).unwrap();
    let f = sc.arm_factorization();
    let (model, truth) = (sc.arm_model(), sc.arm_truth());
    let nominal = Nominal::of(&sc, &model, &f.inner);
    let region = sc.spec().arm.region;
    let c = certify_inner_loop(&[truth], &f.inner, &region);
    let p = prove(&nominal, &[truth], &region, &c.state_bound, 0);
    assert!(p.holds, "{p:?}");
    let x = extent(&nominal, sc.tables(), &truth, &region).unwrap();
    assert!(
        x.theta2[0] >= p.theta2[0] && x.theta2[1] <= p.theta2[1],
        "{x:?} {p:?}"
    );
    assert!(x.omega <= p.omega && x.alpha <= p.alpha, "{x:?} {p:?}");
    assert!(p.omega <= 1.01 * x.omega, "{x:?} {p:?}");
    assert!(p.theta2[0] >= x.theta2[0] - 0.01 && p.theta2[1] <= x.theta2[1] + 0.01);
    assert!(p.alpha <= 1.5 * x.alpha, "{x:?} {p:?}");
    // A finer step: the same figures to 1e-5 (the extremes are taken at the nodes, so a
    // finer grid also samples the peaks more closely).
    let fine = Nominal {
        step: sc.step() / 4.0,
        ..nominal
    };
    let y = extent(&fine, sc.tables(), &truth, &region).unwrap();
    for (a, b) in [
        (x.theta2[0], y.theta2[0]),
        (x.theta2[1], y.theta2[1]),
        (x.omega, y.omega),
        (x.alpha, y.alpha),
    ] {
        assert!((a - b).abs() < 1e-5 * b.abs().max(1.0), "{x:?} {y:?}");
    }
    // Z3 (Z1 − Z3) barely above Z2²: physical, with λ_min(M̃) ≈ 3e-6 kg·m² at θ2 = 0 (a
    // region whose elbow range starts there), so Kd′ / λ_min ≈ 1.4e7 /s.
    let z3 = 0.153;
    let z1 = z3 + (truth.z[1] * truth.z[1] + 2e-6) / z3;
    let stiff = ArmParams::new([z1, truth.z[1], z3]);
    assert!(stiff.physicality().holds());
    let straight = RegionSpec {
        theta2: [0.0, 3.0],
        ..region
    };
    match extent(&nominal, sc.tables(), &stiff, &straight) {
        Err(ExtentError::Unresolved(h_lambda)) => assert!(h_lambda > 1.0, "{h_lambda}"),
        other => panic!("{other:?}"),
    }
}

/// The region between the vertices, by the bound (`RegionProof::between`): on the paper's
/// tetrahedron of physical corners scaled by a sixth towards `(0.5, 0.5, 0.5)` it is proved in
/// one cell, and sound against a true arm inside that hull (its simulated envelope inside what
/// the bound allows); the residual falls with the square of the hull's size (a twelfth: about
/// a quarter of a sixth's — a first-order bound would halve it); half the tetrahedron
/// is not proved whole and is proved in its 8 halves; the whole tetrahedron taken whole is
/// not proved, and the reason names the acceleration.
#[test]
fn the_region_between_the_vertices_is_proved_on_small_cells_and_not_on_the_whole_box() {
    use armhand::analysis::check::region::{extent, prove, Nominal};
    use armhand::scenario::{Scenario, ScenarioSpec};
    let sc = Scenario::resolve(ScenarioSpec::default()).unwrap();
    let f = sc.arm_factorization();
    let model = sc.arm_model();
    let nominal = Nominal::of(&sc, &model, &f.inner);
    let region = sc.spec().arm.region;
    let tet = [
        [-0.5, -0.5, -0.5],
        [0.5, -0.5, -0.5],
        [0.5, -0.5, 0.5],
        [0.5, 0.5, 0.5],
    ];
    let hull = |w: f64| tet.map(|d: [f64; 3]| d.map(|x| 0.5 + w * (x - 0.5)));
    let prove_on = |ds: &[[f64; 3]], halvings: usize| {
        let truths: Vec<ArmParams> = ds.iter().map(|d| model.perturbed(*d)).collect();
        assert!(truths.iter().all(|t| t.physicality().holds()));
        let c = certify_inner_loop(&truths, &f.inner, &region);
        assert!(c.gamma.is_some(), "{c:?}");
        prove(&nominal, &truths, &region, &c.state_bound, halvings)
    };
    let small = hull(1.0 / 6.0);
    let p = prove_on(&small, 0);
    let b = p
        .between
        .as_deref()
        .expect("several vertices: the hull's proof");
    assert!(b.holds && p.holds && b.cells == 1, "{p:?}");
    let centroid: [f64; 3] = std::array::from_fn(|i| small.iter().map(|d| d[i]).sum::<f64>() / 4.0);
    let x = extent(&nominal, sc.tables(), &model.perturbed(centroid), &region).unwrap();
    assert!(
        x.theta2[0] >= b.theta2[0] && x.theta2[1] <= b.theta2[1],
        "{x:?} {b:?}"
    );
    assert!(x.omega <= b.omega && x.alpha <= b.alpha, "{x:?} {b:?}");

    let finer = prove_on(&hull(1.0 / 12.0), 0);
    let bf = finer.between.as_deref().unwrap();
    assert!(bf.holds, "{finer:?}");
    let ratio = b.residual / bf.residual;
    assert!(
        (3.0..5.0).contains(&ratio),
        "{} / {}",
        b.residual,
        bf.residual
    );

    let half = hull(0.5);
    let whole_half = prove_on(&half, 0);
    assert!(!whole_half.holds, "{whole_half:?}");
    let halved = prove_on(&half, 1);
    let bh = halved.between.as_deref().unwrap();
    assert!(bh.holds && halved.holds && bh.cells == 8, "{halved:?}");

    let whole = prove_on(&hull(1.0), 0);
    let bw = whole.between.as_deref().unwrap();
    assert!(!bw.holds && !whole.holds, "{whole:?}");
    assert!(
        bw.why_not
            .as_deref()
            .is_some_and(|w| w.contains("acceleration")),
        "{bw:?}"
    );
    // The vertices themselves are proved: what fails is between them.
    assert!(whole.why_not.is_none(), "{whole:?}");
}

/// `check --certify-box` on a box of three dimensions: the cover of its physical part, cell
/// by cell. On a box that is physical throughout, with `A′ = 0` (`Q ≡ 0`: each cell's
/// obligation is its inner loop's storage and its region), every cell is certified, the
/// cells fill the box (shares summing to one), every point `check` evaluates lies in a
/// certified cell, and each cell's arms are its vertices' convex hull inside the box. With
/// the budget spent before the first cell, nothing is certified and every cell says so.
#[test]
fn the_cover_certifies_a_physical_box_cell_by_cell() {
    use armhand::analysis::check::cover::{in_cell, CellStatus};
    use armhand::analysis::check::{check, check_watched, CheckSettings, CheckWatch};
    use armhand::scenario::uncertainty::UncertainParameter;
    use armhand::scenario::{Scenario, ScenarioSpec};
    let mut spec = ScenarioSpec::default();
    spec.simulation.horizon = 2.0;
    spec.simulation.settle_time = 0.0;
    spec.arm.factorization.ki = spec.arm.ki;
    spec.uncertainty.parameters = (0..3)
        .map(|i| UncertainParameter::interval(format!("arm.delta[{i}]"), 0.3, 0.5))
        .collect();
    spec.uncertainty.follows_hand = false;
    let sc = Scenario::resolve(spec).unwrap();
    let settings = CheckSettings {
        certify_box: true,
        cover_cells: 12,
        pairs: 2,
        region_samples: 16,
        ..CheckSettings::default()
    };
    let c = check(&sc, &settings).arm_certificate;
    let cover = c
        .cover
        .as_ref()
        .expect("a box of three dimensions has a cover");
    assert_eq!(cover.cells.len(), 12);
    assert!(
        cover
            .cells
            .iter()
            .all(|c| c.status == CellStatus::Certified),
        "{cover:?}"
    );
    let total: f64 = cover.cells.iter().map(|c| c.share).sum();
    assert!((total - 1.0).abs() < 1e-9, "{total}");
    assert!((cover.certified_share - 1.0).abs() < 1e-9);
    assert_eq!((cover.singular_share, cover.failed_share), (0.0, 0.0));
    assert!(cover.runs_reused > 0, "{cover:?}");
    assert!(c.uncertified_points.is_empty(), "{c:?}");
    assert_eq!(c.region_sweep.in_hull, 16);
    assert_eq!(c.upper_bound, Some(0.0));
    for cell in &cover.cells {
        for v in cell.vertices {
            assert!(
                v.iter().all(|x| (0.3 - 1e-12..=0.5 + 1e-12).contains(x)),
                "{v:?}"
            );
        }
        let mid: [f64; 3] =
            std::array::from_fn(|i| cell.vertices.iter().map(|v| v[i]).sum::<f64>() / 4.0);
        assert!(in_cell(&cell.vertices, &mid));
        assert!(cell.margin.is_some_and(|m| m > 0.0));
    }

    struct Spent;
    impl CheckWatch for Spent {
        fn seconds_left(&self) -> Option<f64> {
            Some(0.0)
        }
    }
    let report = check_watched(&sc, &settings, &Spent);
    let cover = report.arm_certificate.cover.as_ref().expect("a cover");
    assert!(cover.cells.iter().all(|c| c.status == CellStatus::NotDone));
    assert!((cover.not_done_share - 1.0).abs() < 1e-9);
    assert_eq!(cover.certified_share, 0.0);
    assert!(
        report.not_done.iter().any(|w| w.contains("the cover")),
        "{:?}",
        report.not_done
    );
    assert_ne!(
        report.arm_certificate.verdict,
        armhand::analysis::check::certificate::Verdict::Certified
    );
}

/// A storage per cell is tighter than one for the whole set: the linear arm of
/// `one_certificate_covers_the_hull_of_its_true_arms`, its δ segment [0.2, 0.5] cut into
/// two cells as the cover cuts the box, each with its own storage. Each cell's bound is at
/// least the closed-form H∞ norm over its own δ (soundness) and no more than the whole
/// segment's bound; the looseness factor before and after is printed (docs/check.md). The
/// storage is affine in δ (one per true arm at the ends): the whole segment's bound is
/// within 1.5× of the worst H∞ (measured 1.25×; 7.73× with one storage for both ends).
#[test]
fn a_storage_per_cell_is_tighter_than_one_for_the_hull() {
    let model = ArmParams::new([0.4507, 0.0, 0.1530]);
    let (a1, inner) = ((400.0, 40.0, 2000.0), (400.0, 40.0, 1000.0));
    let region = RegionSpec::default();
    let eig = SymmetricEigen::new(model.mass_matrix_cos(1.0)).eigenvalues;
    let bound = |lo: f64, hi: f64| {
        let truths = [lo, hi].map(|d| model.perturbed([d; 3]));
        let q = certify(
            &model,
            &truths,
            &gains(a1.0, a1.1, a1.2),
            &gains(inner.0, inner.1, inner.2),
            &region,
            0.0,
        );
        let worst = (0..=30)
            .map(|k| lo + (hi - lo) * k as f64 / 30.0)
            .map(|d| hinf_closed_form(eig.as_slice(), d, a1, inner))
            .fold(0.0, f64::max);
        (q.gamma.expect("certified"), worst)
    };
    let (whole, worst) = bound(0.2, 0.5);
    let cells = [bound(0.2, 0.35), bound(0.35, 0.5)];
    let per_cell = cells.iter().map(|c| c.0).fold(0.0, f64::max);
    for (u, w) in cells {
        assert!(u >= w * (1.0 - 1e-6), "U = {u} below the cell's H∞ {w}");
    }
    eprintln!(
        "looseness: one storage {:.2}×, a storage per cell {:.2}× (U {whole:.5} → {per_cell:.5}, worst H∞ {worst:.5})",
        whole / worst,
        per_cell / worst
    );
    assert!(per_cell <= whole * (1.0 + 1e-6), "{per_cell} > {whole}");
    assert!(
        whole < 1.5 * worst,
        "U = {whole} against the worst H∞ {worst}"
    );
}

/// A storage that decays (`cert::certify_inner_loop_decaying`): at the scenario's δ the
/// paper's inner loop (slowest frozen rate 5 /s) takes α = 2 /s (0.4 of it, at a gain of
/// 0.0087 against 0.0046 without decay), its region proof holds and is sound against the
/// simulated extent, and by forgetting the start's transient its largest deviation bound is
/// less than half the non-decaying storage's (measured 2.1e-7 against 6.0e-7 rad).
#[test]
fn a_decaying_storage_forgets_the_start_and_stays_sound() {
    use armhand::analysis::check::cert::{certify_inner_loop_decaying, slowest_rate};
    use armhand::analysis::check::region::{extent, prove, prove_watched, Nominal};
    use armhand::analysis::check::Unwatched;
    use armhand::scenario::{Scenario, ScenarioSpec};
    let sc = Scenario::resolve(ScenarioSpec::default()).unwrap();
    let f = sc.arm_factorization();
    let (model, truth) = (sc.arm_model(), sc.arm_truth());
    let nominal = Nominal::of(&sc, &model, &f.inner);
    let region = sc.spec().arm.region;
    assert!((slowest_rate(&f.inner) - 5.0).abs() < 1e-12);
    let plain = certify_inner_loop(&[truth], &f.inner, &region);
    let (c, alpha) = certify_inner_loop_decaying(&[truth], &f.inner, &region, &Unwatched);
    assert_eq!(alpha, 2.0);
    let (g0, g) = (plain.gamma.unwrap(), c.gamma.unwrap());
    assert!(g > g0 && g <= 2.0 * g0, "{g} {g0}");
    let p0 = prove(&nominal, &[truth], &region, &plain.state_bound, 0);
    let p = prove_watched(
        &nominal,
        &[truth],
        &region,
        &c.state_bound,
        alpha,
        0,
        &Unwatched,
    );
    assert!(p0.holds && p.holds, "{p0:?} {p:?}");
    assert!(
        p.deviation < 0.5 * p0.deviation,
        "{} {}",
        p.deviation,
        p0.deviation
    );
    let x = extent(&nominal, sc.tables(), &truth, &region).unwrap();
    assert!(
        x.theta2[0] >= p.theta2[0] && x.theta2[1] <= p.theta2[1],
        "{x:?} {p:?}"
    );
    assert!(x.omega <= p.omega && x.alpha <= p.alpha, "{x:?} {p:?}");
    // The same storage read as if it never forgot is the same bound or wider.
    let q = prove_watched(
        &nominal,
        &[truth],
        &region,
        &c.state_bound,
        0.0,
        0,
        &Unwatched,
    );
    assert!(q.deviation > p.deviation, "{} {}", q.deviation, p.deviation);
}
