//! Physical invariants on random states, for the IRB 120 and for a general 7-joint arm with
//! non-z axes (so nothing relies on the D-H structure).

mod common;

use armhil::dynamics::{self, euler_lagrange, JointMatrix, JointVector, Workspace};
use armhil::model::RobotModel;
use armhil::rng::Rng;
use nalgebra::Matrix3;

const STATES: usize = 50;

fn random_state<const N: usize>(rng: &mut Rng) -> [JointVector<N>; 4] {
    [
        common::random_vector(rng, std::f64::consts::PI),
        common::random_vector(rng, 3.0),
        common::random_vector(rng, 10.0),
        common::random_vector(rng, 20.0),
    ]
}

/// Relative comparison scaled by the larger magnitude (and at least 1).
fn close<R: nalgebra::Dim, C: nalgebra::Dim, S1, S2>(
    a: &nalgebra::Matrix<f64, R, C, S1>,
    b: &nalgebra::Matrix<f64, R, C, S2>,
    tol: f64,
) -> bool
where
    S1: nalgebra::RawStorage<f64, R, C>,
    S2: nalgebra::RawStorage<f64, R, C>,
{
    let scale = a.amax().max(b.amax()).max(1.0);
    common::max_abs_diff(a, b) <= tol * scale
}

fn mass_matrix_spd<const N: usize>(model: &RobotModel<N>) {
    let mut ws = Workspace::new(model);
    let mut rng = Rng::new(1);
    for _ in 0..STATES {
        let [q, ..] = random_state::<N>(&mut rng);
        let m = *dynamics::crba(model, &mut ws, &q);
        assert!(
            common::max_abs_diff(&m, &m.transpose()) == 0.0,
            "M not symmetric"
        );
        assert!(
            m.cholesky().is_some(),
            "M not positive definite at q = {q}: {m}"
        );
        for i in 0..N {
            assert!(m[(i, i)] > 0.0);
        }
    }
}

fn identities<const N: usize>(model: &RobotModel<N>) {
    let mut ws = Workspace::new(model);
    let mut rng = Rng::new(2);
    let zero = JointVector::<N>::zeros();
    for _ in 0..STATES {
        let [q, qd, qdd, tau] = random_state::<N>(&mut rng);
        let nle = dynamics::nonlinear_effects(model, &mut ws, &q, &qd);
        let g = dynamics::gravity(model, &mut ws, &q);
        assert!(close(
            &nle,
            &dynamics::rnea(model, &mut ws, &q, &qd, &zero),
            1e-12
        ));
        assert!(close(
            &g,
            &dynamics::rnea(model, &mut ws, &q, &zero, &zero),
            1e-12
        ));
        let m = *dynamics::crba(model, &mut ws, &q);
        let c = dynamics::coriolis_matrix(model, &mut ws, &q, &qd);
        assert!(close(&(c * qd + g), &nle, 1e-12), "C qd + g != nle");
        assert!(close(
            &(m * qdd + nle),
            &dynamics::rnea(model, &mut ws, &q, &qd, &qdd),
            1e-12
        ));
        let qdd_fd = dynamics::aba(model, &mut ws, &q, &qd, &tau);
        assert!(
            close(&(m * qdd_fd + nle), &tau, 1e-9),
            "M aba(tau) + nle != tau"
        );
        let ke = dynamics::kinetic_energy(model, &mut ws, &q, &qd);
        assert!((ke - 0.5 * qd.dot(&(m * qd))).abs() <= 1e-12 * ke.max(1.0));
    }
}

/// `Ṁ` by central differences of `M` along `q̇`.
fn mdot_numeric<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
) -> JointMatrix<N> {
    let h = 1e-6;
    (*dynamics::crba(model, ws, &(q + qd * h)) - *dynamics::crba(model, ws, &(q - qd * h)))
        / (2.0 * h)
}

fn coriolis_is_christoffel<const N: usize>(model: &RobotModel<N>) {
    let mut ws = Workspace::new(model);
    let mut rng = Rng::new(3);
    for _ in 0..STATES {
        let [q, qd, ..] = random_state::<N>(&mut rng);
        let c = dynamics::coriolis_matrix(model, &mut ws, &q, &qd);
        let mdot = mdot_numeric(model, &mut ws, &q, &qd);
        let n = mdot - c * 2.0;
        assert!(
            close(&(n + n.transpose()), &JointMatrix::<N>::zeros(), 1e-7),
            "Mdot - 2C not skew"
        );
        // Christoffel symbols are symmetric in (j, k): C(q, u) v == C(q, v) u.
        let [u, v, ..] = random_state::<N>(&mut rng);
        let cu = dynamics::coriolis_matrix(model, &mut ws, &q, &u);
        let cv = dynamics::coriolis_matrix(model, &mut ws, &q, &v);
        assert!(
            close(&(cu * v), &(cv * u), 1e-12),
            "C is not the Christoffel form"
        );
    }
}

fn formulations_agree<const N: usize>(model: &RobotModel<N>) {
    let mut ws = Workspace::new(model);
    let mut rng = Rng::new(4);
    for _ in 0..STATES {
        let [q, qd, _, tau] = random_state::<N>(&mut rng);
        assert!(close(
            &euler_lagrange::mass_matrix(model, &mut ws, &q),
            dynamics::crba(model, &mut ws, &q),
            1e-12
        ));
        assert!(close(
            &euler_lagrange::gravity(model, &mut ws, &q),
            &dynamics::gravity(model, &mut ws, &q),
            1e-12
        ));
        assert!(close(
            &euler_lagrange::coriolis_matrix(model, &mut ws, &q, &qd),
            &dynamics::coriolis_matrix(model, &mut ws, &q, &qd),
            1e-12
        ));
        let a = euler_lagrange::forward_dynamics(model, &mut ws, &q, &qd, &tau).unwrap();
        let b = dynamics::aba(model, &mut ws, &q, &qd, &tau);
        assert!(close(&a, &b, 1e-9));
        // Analytic dM/dq against central differences.
        let dm = euler_lagrange::mass_matrix_derivatives(model, &mut ws, &q);
        for (k, dm_k) in dm.iter().enumerate() {
            let mut e = JointVector::<N>::zeros();
            e[k] = 1e-6;
            let numeric = (*dynamics::crba(model, &mut ws, &(q + e))
                - *dynamics::crba(model, &mut ws, &(q - e)))
                / 2e-6;
            assert!(close(dm_k, &numeric, 1e-7), "dM/dq{k} wrong");
        }
    }
}

/// Rotation vector of a small rotation matrix `R ≈ exp([w]x)`.
fn small_rotation_vector(r: &Matrix3<f64>) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5
}

fn jacobian_matches_finite_differences<const N: usize>(model: &RobotModel<N>) {
    let mut ws = Workspace::new(model);
    let mut rng = Rng::new(5);
    let h = 1e-6;
    for _ in 0..STATES {
        let [q, ..] = random_state::<N>(&mut rng);
        let jac = dynamics::flange_jacobian(model, &mut ws, &q);
        for k in 0..N {
            let mut e = JointVector::<N>::zeros();
            e[k] = h;
            dynamics::forward_kinematics(model, &mut ws, &(q + e));
            let plus = dynamics::flange_pose(model, &ws);
            dynamics::forward_kinematics(model, &mut ws, &(q - e));
            let minus = dynamics::flange_pose(model, &ws);
            let dp = (plus.fixed_view::<3, 1>(0, 3) - minus.fixed_view::<3, 1>(0, 3)) / (2.0 * h);
            let r_rel = plus.fixed_view::<3, 3>(0, 0) * minus.fixed_view::<3, 3>(0, 0).transpose();
            let dw = small_rotation_vector(&r_rel) / (2.0 * h);
            let col = jac.column(k);
            assert!(
                (col.fixed_rows::<3>(0) - dp).amax() < 1e-8,
                "linear column {k}"
            );
            assert!(
                (col.fixed_rows::<3>(3) - dw).amax() < 1e-8,
                "angular column {k}"
            );
        }
    }
}

fn energy_balance<const N: usize>(model: &RobotModel<N>) {
    // dE/dt = qdᵀ τ for the frictionless arm: check with a central difference along the motion.
    let mut ws = Workspace::new(model);
    let mut rng = Rng::new(6);
    let h = 1e-6;
    for _ in 0..STATES {
        let [q, qd, _, tau] = random_state::<N>(&mut rng);
        let qdd = dynamics::aba(model, &mut ws, &q, &qd, &tau);
        let energy = |ws: &mut Workspace<N>, q: &JointVector<N>, qd: &JointVector<N>| {
            dynamics::kinetic_energy(model, ws, q, qd) + dynamics::potential_energy(model, ws, q)
        };
        let e_plus = energy(
            &mut ws,
            &(q + qd * h + qdd * (h * h / 2.0)),
            &(qd + qdd * h),
        );
        let e_minus = energy(
            &mut ws,
            &(q - qd * h + qdd * (h * h / 2.0)),
            &(qd - qdd * h),
        );
        let power = (e_plus - e_minus) / (2.0 * h);
        let expected = qd.dot(&tau);
        assert!(
            (power - expected).abs() < 1e-4 * expected.abs().max(1.0),
            "{power} vs {expected}"
        );
    }
}

#[test]
fn irb120_mass_matrix_is_symmetric_positive_definite() {
    mass_matrix_spd(&common::irb120());
}

#[test]
fn general_arm_mass_matrix_is_symmetric_positive_definite() {
    mass_matrix_spd(&common::general_arm());
}

#[test]
fn irb120_identities_between_algorithms() {
    identities(&common::irb120());
}

#[test]
fn general_arm_identities_between_algorithms() {
    identities(&common::general_arm());
}

#[test]
fn irb120_coriolis_is_christoffel_and_mdot_minus_2c_skew() {
    coriolis_is_christoffel(&common::irb120());
}

#[test]
fn general_arm_coriolis_is_christoffel_and_mdot_minus_2c_skew() {
    coriolis_is_christoffel(&common::general_arm());
}

#[test]
fn irb120_euler_lagrange_and_recursive_formulations_agree() {
    formulations_agree(&common::irb120());
}

#[test]
fn general_arm_euler_lagrange_and_recursive_formulations_agree() {
    formulations_agree(&common::general_arm());
}

#[test]
fn irb120_jacobian_matches_finite_differences() {
    jacobian_matches_finite_differences(&common::irb120());
}

#[test]
fn general_arm_jacobian_matches_finite_differences() {
    jacobian_matches_finite_differences(&common::general_arm());
}

#[test]
fn irb120_energy_rate_equals_joint_power() {
    energy_balance(&common::irb120());
}

#[test]
fn general_arm_energy_rate_equals_joint_power() {
    energy_balance(&common::general_arm());
}

#[test]
fn armature_adds_to_the_mass_matrix_diagonal_in_every_algorithm() {
    let plain = common::irb120();
    let mut geared = plain.clone();
    let armature = [0.3, 0.25, 0.2, 0.02, 0.02, 0.01];
    for (j, a) in geared.joints.iter_mut().zip(armature) {
        j.armature = a;
    }
    let mut ws = Workspace::new(&plain);
    let mut rng = Rng::new(7);
    let [q, qd, qdd, tau] = random_state::<6>(&mut rng);
    let m0 = *dynamics::crba(&plain, &mut ws, &q);
    let m1 = *dynamics::crba(&geared, &mut ws, &q);
    assert!(close(
        &(m1 - m0),
        &JointMatrix::<6>::from_diagonal(&JointVector::<6>::from(armature)),
        1e-14
    ));
    let tau_id = dynamics::rnea(&geared, &mut ws, &q, &qd, &qdd);
    assert!(close(
        &tau_id,
        &(m1 * qdd + dynamics::nonlinear_effects(&geared, &mut ws, &q, &qd)),
        1e-12
    ));
    let qdd_fd = dynamics::aba(&geared, &mut ws, &q, &qd, &tau);
    let nle = dynamics::nonlinear_effects(&geared, &mut ws, &q, &qd);
    assert!(close(&(m1 * qdd_fd + nle), &tau, 1e-10));
    assert!(close(
        &euler_lagrange::mass_matrix(&geared, &mut ws, &q),
        &m1,
        1e-12
    ));
}
