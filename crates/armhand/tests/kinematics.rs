//! Forward and inverse kinematics, Jacobians, and the joint reference along the path.

use armhand::model::kinematics::Links;
use armhand::operators::signal::Vec2;
use armhand::scenario::path::{joint_reference, TanhPath};
use armhand::scenario::Scenario;
use proptest::prelude::*;

fn setup() -> (Links, TanhPath) {
    let sc = Scenario::paper();
    (sc.links(), sc.path())
}

#[test]
fn fk_of_ik_is_the_identity_along_the_path() {
    let (links, path) = setup();
    for k in 0..=1200 {
        let t = k as f64 * 0.01;
        let p = path.at(t).p;
        let q = links.inverse(&p).unwrap();
        assert!(q[1] >= 0.0, "elbow branch θ2 ≥ 0 at t = {t}");
        assert!((links.forward(&q) - p).norm() < 1e-14, "t = {t}");
    }
}

#[test]
fn path_ends_are_where_scenario_md_says() {
    let (_, path) = setup();
    let a = path.at(0.0).p;
    let b = path.at(12.0).p;
    assert!((a - Vec2::new(0.0, 0.4999992)).norm() < 1e-7, "{a}");
    assert!((b - Vec2::new(0.6, 0.0000125)).norm() < 1e-7, "{b}");
}

proptest! {
    #[test]
    fn jacobian_and_its_derivative_match_finite_differences(
        q1 in -3.0..3.0f64, q2 in -3.0..3.0f64, w1 in -3.0..3.0f64, w2 in -3.0..3.0f64,
    ) {
        let (links, _) = setup();
        let (q, dq) = (Vec2::new(q1, q2), Vec2::new(w1, w2));
        let s = 1e-6;
        let j = links.jacobian(&q);
        for c in 0..2 {
            let mut e = Vec2::zeros();
            e[c] = s;
            let col = (links.forward(&(q + e)) - links.forward(&(q - e))) / (2.0 * s);
            prop_assert!((col - j.column(c)).norm() < 1e-8);
        }
        let jd = (links.jacobian(&(q + dq * s)) - links.jacobian(&(q - dq * s))) / (2.0 * s);
        prop_assert!((jd - links.jacobian_dot(&q, &dq)).norm() < 1e-7);
    }
}

#[test]
fn joint_reference_derivatives_match_finite_differences_of_its_position() {
    let (links, path) = setup();
    let s = 1e-5;
    let mut checked = 0;
    for k in 1..1200 {
        let t = k as f64 * 0.01;
        let r = joint_reference(&links, &path, t).unwrap();
        let (a, b) = (
            joint_reference(&links, &path, t - s).unwrap(),
            joint_reference(&links, &path, t + s).unwrap(),
        );
        let vel = (b.w - a.w) / (2.0 * s);
        let acc = (b.w - 2.0 * r.w + a.w) / (s * s);
        assert!(
            (vel - r.dw).norm() < 1e-7 * (1.0 + r.dw.norm()),
            "t = {t}: {vel} vs {}",
            r.dw
        );
        assert!(
            (acc - r.ddw).norm() < 1e-3 * (1.0 + r.ddw.norm()),
            "t = {t}: {acc} vs {}",
            r.ddw
        );
        checked += (r.dw.norm() > 1e-3) as usize;
    }
    assert!(
        checked > 500,
        "the reference moves over most of the checked instants"
    );
}
