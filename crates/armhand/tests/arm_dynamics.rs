//! The arm model (eqs. 1-2): energy, skew-symmetry, positive definiteness.

use armhand::model::arm::ArmParams;
use armhand::numerics::rk4::Rk4;
use armhand::operators::signal::Vec2;
use armhand::simulation::known::FreeArm;
use nalgebra::{SVector, SymmetricEigen};
use proptest::prelude::*;

const PAPER: ArmParams = ArmParams::new([0.4507, 0.1575, 0.1530]);

#[test]
fn free_arm_conserves_kinetic_energy_over_10_s() {
    let arm = FreeArm { params: PAPER };
    let x0 = SVector::<f64, 4>::new(0.3, 1.2, 1.5, -2.0);
    let e0 = arm.energy(&x0);
    let h = 1e-4;
    let mut x = x0;
    let mut worst: f64 = 0.0;
    for k in 0..100_000 {
        Rk4.step(&arm, k as f64 * h, h, &mut x);
        worst = worst.max((arm.energy(&x) - e0).abs() / e0);
    }
    assert!(worst < 1e-8, "relative energy drift {worst:e}");
    // The arm really moved: the test is not satisfied by a frozen state.
    assert!((x - x0).norm() > 1.0);
}

#[test]
fn energy_test_detects_a_wrong_model() {
    // A mass matrix whose Coriolis terms do not match it (H scaled by 2) does not conserve
    // energy: the same measurement must see it.
    let wrong = |_t: f64, x: &SVector<f64, 4>, dx: &mut SVector<f64, 4>| {
        let q = Vec2::new(x[0], x[1]);
        let dq = Vec2::new(x[2], x[3]);
        let tau = PAPER.coriolis(&q, &dq); // adds +H: net −2H ≠ −H
        let ddq = PAPER.forward_dynamics(&q, &dq, &(-tau));
        *dx = SVector::<f64, 4>::new(dq[0], dq[1], ddq[0], ddq[1]);
    };
    let arm = FreeArm { params: PAPER };
    let x0 = SVector::<f64, 4>::new(0.3, 1.2, 1.5, -2.0);
    let x = Rk4.integrate(&wrong, 0.0, 1e-4, 10_000, x0);
    assert!((arm.energy(&x) - arm.energy(&x0)).abs() / arm.energy(&x0) > 1e-3);
}

fn mass_matrix_dot(p: &ArmParams, q: &Vec2, dq: &Vec2) -> nalgebra::Matrix2<f64> {
    // Central finite difference of M along the motion: Ṁ = dM(θ + s θ̇)/ds at s = 0.
    let s = 1e-6;
    (p.mass_matrix(&(q + dq * s)) - p.mass_matrix(&(q - dq * s))) / (2.0 * s)
}

proptest! {
    #[test]
    fn m_dot_minus_2c_is_skew_symmetric(
        q1 in -3.0..3.0f64, q2 in -3.0..3.0f64, w1 in -5.0..5.0f64, w2 in -5.0..5.0f64,
    ) {
        let (q, dq) = (Vec2::new(q1, q2), Vec2::new(w1, w2));
        let n = mass_matrix_dot(&PAPER, &q, &dq) - 2.0 * PAPER.coriolis_matrix(&q, &dq);
        prop_assert!((n + n.transpose()).norm() < 1e-8, "{n}");
        // and x ᵀ (Ṁ − 2C) x = 0 for every x
        let x = Vec2::new(w2 - 1.0, q1 + 0.5);
        prop_assert!(x.dot(&(n * x)).abs() < 1e-8);
    }

    #[test]
    fn m_is_symmetric_positive_definite_on_physical_parameters(
        m1 in 0.1..5.0f64, m2 in 0.1..5.0f64,
        f1 in 0.05..0.95f64, f2 in 0.05..0.95f64,
        i1 in 0.0..0.1f64, i2 in 0.0..0.1f64,
        q2 in -std::f64::consts::PI..std::f64::consts::PI,
    ) {
        let (l1, l2) = (0.29, 0.34);
        let p = ArmParams::from_physical([m1, m2], [f1 * l1, f2 * l2], [i1, i2], l1);
        prop_assert!(p.physicality().holds());
        let m = p.mass_matrix(&Vec2::new(0.0, q2));
        prop_assert_eq!(m, m.transpose());
        let eig = SymmetricEigen::new(m).eigenvalues;
        prop_assert!(eig.min() > 0.0, "eigenvalues {}", eig);
    }
}

#[test]
fn a_non_physical_corner_has_an_indefinite_mass_matrix_somewhere() {
    // findings.md §4: independent ±50 % perturbations break positive definiteness.
    let p = PAPER.perturbed([-0.5, 0.5, -0.5]);
    assert!(!p.physicality().holds());
    let worst = (0..=360)
        .map(|d| {
            let m = p.mass_matrix(&Vec2::new(0.0, (d as f64).to_radians()));
            SymmetricEigen::new(m).eigenvalues.min()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(worst < 0.0);
}
