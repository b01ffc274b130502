//! Tests of the robot example's building blocks (paper Section VI).

use approx::relative_eq;
use nalgebra::{Matrix3, Vector2, Vector3};
use proptest::prelude::*;
use proptest::test_runner::Config;

use qsr_sched::robot::integrator::{solve_ivp_rk45, Rk45Options};
use qsr_sched::robot::manipulator::{ManipulatorParams, PrewrappedPlant};
use qsr_sched::robot::trajectory::{
    scheduling_signals, SchedulingSignal, Trajectory, PAPER_WAYPOINTS_DEG,
};
use qsr_sched::robot::RobotError;

fn proptest_config() -> Config {
    qsr_sched::generators::proptest_config(128, "proptest-regressions/robot.txt")
}

fn angles() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI).prop_map(Vector3::from)
}

fn rates() -> impl Strategy<Value = Vector3<f64>> {
    prop::array::uniform3(-5.0..5.0f64).prop_map(Vector3::from)
}

fn params() -> impl Strategy<Value = ManipulatorParams> {
    (
        prop::array::uniform3(0.05..5.0f64),
        prop::array::uniform3(0.05..2.0f64),
        prop::array::uniform3(0.1..10.0f64),
    )
        .prop_map(|(m, l, d)| {
            ManipulatorParams::new(m, l, d).expect("strategy draws valid parameters")
        })
}

/// Kinetic energy of the three uniform rods computed directly from forward kinematics:
/// absolute link angles $\phi_k = \theta_1 + \dots + \theta_k$, centre of link $k$ at the
/// end of link $k-1$ plus $(L_k/2)(\cos\phi_k, \sin\phi_k)$, $T = \sum \tfrac12 m_k|v_k|^2 +
/// \tfrac12 J_k\dot\phi_k^2$. Independent of the facts-file formula for $M$.
fn kinetic_energy_from_kinematics(
    p: &ManipulatorParams,
    q: &Vector3<f64>,
    qd: &Vector3<f64>,
) -> f64 {
    let m = p.masses();
    let l = p.lengths();
    let j = p.link_inertias();
    let phi = [q[0], q[0] + q[1], q[0] + q[1] + q[2]];
    let phid = [qd[0], qd[0] + qd[1], qd[0] + qd[1] + qd[2]];
    let mut joint_v = [0.0, 0.0]; // velocity of the joint at the start of link k
    let mut t = 0.0;
    for k in 0..3 {
        let (s, c) = phi[k].sin_cos();
        let vc = [
            joint_v[0] - 0.5 * l[k] * s * phid[k],
            joint_v[1] + 0.5 * l[k] * c * phid[k],
        ];
        t += 0.5 * m[k] * (vc[0] * vc[0] + vc[1] * vc[1]) + 0.5 * j[k] * phid[k] * phid[k];
        joint_v = [
            joint_v[0] - l[k] * s * phid[k],
            joint_v[1] + l[k] * c * phid[k],
        ];
    }
    t
}

proptest! {
    #![proptest_config(proptest_config())]

    /// The mass matrix $M(q)$ is symmetric positive definite at every configuration $q$, for
    /// random, true and measured parameters.
    #[test]
    fn mass_matrix_symmetric_positive_definite(p in params(), q in angles()) {
        for params in [p, ManipulatorParams::true_params(), ManipulatorParams::measured_params()] {
            let m = params.mass_matrix(&q);
            prop_assert!(relative_eq!(m, m.transpose(), epsilon = 0.0, max_relative = 1e-15));
            let eig = m.symmetric_eigenvalues();
            prop_assert!(eig.min() > 0.0, "eigenvalues {eig:?}");
            prop_assert!(m.cholesky().is_some());
        }
    }

    /// $\tfrac12\dot q^\top M(q)\dot q$ equals the kinetic energy summed link by link from the
    /// forward kinematics (translational plus rotational).
    #[test]
    fn mass_matrix_matches_forward_kinematics(p in params(), q in angles(), qd in rates()) {
        let direct = kinetic_energy_from_kinematics(&p, &q, &qd);
        let from_m = p.kinetic_energy(&q, &qd);
        prop_assert!(relative_eq!(from_m, direct, epsilon = 1e-12, max_relative = 1e-10), "{from_m} vs {direct}");
    }

    /// The velocity forces do no work beyond the energy's rate: $\dot q^\top(f_{\rm non} +
    /// \tfrac12\dot M\dot q) = 0$ (skew-symmetry of $\dot M - 2C$).
    #[test]
    fn coriolis_forces_do_no_work(p in params(), q in angles(), qd in rates()) {
        // q̇ᵀ(f_non + ½ Ṁ q̇) = 0, relative to the size of the two terms that cancel.
        let f = p.nonlinear_forces(&q, &qd);
        let mdot = p.mass_matrix_rate(&q, &qd);
        let a = qd.dot(&f);
        let b = 0.5 * qd.dot(&(mdot * qd));
        let scale = a.abs() + b.abs() + f64::MIN_POSITIVE;
        prop_assert!((a + b).abs() <= 1e-10 * scale, "a = {a}, b = {b}");
    }

    /// The analytic partials $\partial M/\partial q_k$ equal central differences of $M$.
    #[test]
    fn mass_matrix_partials_match_central_differences(p in params(), q in angles()) {
        let dm = p.mass_matrix_partials(&q);
        let h = 1e-6;
        for k in 0..3 {
            let mut qp = q; qp[k] += h;
            let mut qm = q; qm[k] -= h;
            let fd = (p.mass_matrix(&qp) - p.mass_matrix(&qm)) / (2.0 * h);
            let scale = p.mass_matrix(&q).norm();
            prop_assert!(relative_eq!(dm[k], fd, epsilon = 1e-8 * scale, max_relative = 1e-7), "k = {k}");
        }
    }

    /// $f_{\rm non}(q, \dot q) = -\dot M\dot q + \tfrac12\nabla_q(\dot q^\top M\dot q)$ (Lagrange's
    /// equations), both terms by central differences of $M$.
    #[test]
    fn coriolis_forces_match_lagrangian_by_finite_differences(p in params(), q in angles(), qd in rates()) {
        // f_non = −Ṁq̇ + ½∇_q(q̇ᵀMq̇), both terms by central differences of M only.
        let h = 1e-6;
        let mdot_fd = (p.mass_matrix(&(q + qd * h)) - p.mass_matrix(&(q - qd * h))) / (2.0 * h);
        let mut grad = Vector3::zeros();
        for k in 0..3 {
            let mut qp = q; qp[k] += h;
            let mut qm = q; qm[k] -= h;
            grad[k] = 0.5 * (qd.dot(&(p.mass_matrix(&qp) * qd)) - qd.dot(&(p.mass_matrix(&qm) * qd))) / (2.0 * h);
        }
        let f_fd = grad - mdot_fd * qd;
        let f = p.nonlinear_forces(&q, &qd);
        let scale = p.mass_matrix(&q).norm() * qd.norm_squared();
        prop_assert!(relative_eq!(f, f_fd, epsilon = 1e-7 * scale, max_relative = 1e-6));
    }
}

#[test]
fn parameters_are_validated() {
    let err = ManipulatorParams::new([1.0, -1.0, 1.0], [1.0; 3], [1.0; 3]).unwrap_err();
    assert!(
        matches!(err, RobotError::InvalidParameter { name: "m2", .. }),
        "{err}"
    );
    let err = ManipulatorParams::new([1.0; 3], [1.0, 1.0, f64::NAN], [1.0; 3]).unwrap_err();
    assert!(
        matches!(err, RobotError::InvalidParameter { name: "L3", .. }),
        "{err}"
    );
    let err = PrewrappedPlant::new(ManipulatorParams::true_params(), [5.0, 0.0, 35.0]).unwrap_err();
    assert!(
        matches!(err, RobotError::InvalidParameter { name: "kp2", .. }),
        "{err}"
    );
    let p = ManipulatorParams::true_params();
    let err = p
        .acceleration(
            &Vector3::zeros(),
            &Vector3::new(f64::INFINITY, 0.0, 0.0),
            &Vector3::zeros(),
        )
        .unwrap_err();
    assert!(matches!(err, RobotError::NonFinite { .. }), "{err}");
}

#[test]
fn mass_matrix_hand_value_at_straight_arm() {
    // q = 0 (all cosines 1), true parameters: M33 = L3² m3/4 + m3 L3²/12 = m3 L3²/3 = 0.025;
    // M23 = M33 + L2 L3 m3/2 = 0.025 + 0.045 = 0.07.
    let m = ManipulatorParams::true_params().mass_matrix(&Vector3::zeros());
    assert!(relative_eq!(
        m[(2, 2)],
        0.3 * 0.25 / 3.0,
        max_relative = 1e-14
    ));
    assert!(relative_eq!(
        m[(1, 2)],
        0.025 + 0.6 * 0.5 * 0.3 / 2.0,
        max_relative = 1e-14
    ));
    // Straight arm about joint 1: the whole arm's inertia about the base,
    // Σ (J_k + m_k d_k²) with centre distances d = (0.55, 1.4, 1.95).
    let expected = 2.0 * 1.1f64.powi(2) / 3.0
        + 0.9 * 0.6f64.powi(2) / 12.0
        + 0.9 * 1.4f64.powi(2)
        + 0.3 * 0.5f64.powi(2) / 12.0
        + 0.3 * 1.95f64.powi(2);
    assert!(relative_eq!(m[(0, 0)], expected, max_relative = 1e-14));
}

// ---------------------------------------------------------------- energy balance

#[test]
fn prewrapped_plant_energy_balance() {
    // Constant reference θd, smooth ū: V(T) − V(0) = ∫(−q̇ᵀDq̇ + q̇ᵀB̂ū)dt (eq. storage_function);
    // the work integral is integrated as a 7th state.
    let plant = PrewrappedPlant::paper(ManipulatorParams::true_params());
    let theta_d = Vector3::new(0.1, 0.8, -0.4);
    let u_bar = |t: f64| Vector2::new(3.0 * (1.3 * t).sin(), -2.0 * (0.7 * t).cos() + 1.0);
    let rhs = |t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), RobotError> {
        let q = Vector3::from_column_slice(&y[0..3]);
        let qd = Vector3::from_column_slice(&y[3..6]);
        let u = u_bar(t);
        let qdd = plant.acceleration(&q, &qd, &theta_d, &u)?;
        dy[0..3].copy_from_slice(qd.as_slice());
        dy[3..6].copy_from_slice(qdd.as_slice());
        dy[6] = plant.supply_rate(&qd, &u);
        Ok(())
    };
    let y0 = [0.5, -0.3, 1.0, 1.0, -2.0, 0.5, 0.0];
    let t_final = 10.0;
    let tol = 1e-9;
    let sol = solve_ivp_rk45(
        rhs,
        (0.0, t_final),
        &y0,
        &[t_final],
        &Rk45Options::with_tolerances(tol, tol),
    )
    .unwrap();
    let yf = &sol.y[0];
    let v = |y: &[f64]| {
        plant.storage(
            &Vector3::from_column_slice(&y[0..3]),
            &Vector3::from_column_slice(&y[3..6]),
            &theta_d,
        )
    };
    let (v0, v1, work) = (v(&y0), v(yf), yf[6]);
    // Storage of order 10 J; 1e3·tol·V is the integrator's tolerance scale over ~10³ steps.
    let scale = v0.abs().max(v1.abs());
    assert!(
        (v1 - v0 - work).abs() <= 1e3 * tol * scale,
        "ΔV = {}, work = {work}",
        v1 - v0
    );
    // The balance must not hold trivially: energy actually moved.
    assert!(work.abs() > 1e-2 * scale);
    // And a wrong Coriolis term would break it: dropping f_non changes the balance visibly.
    let rhs_wrong = |t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), RobotError> {
        let q = Vector3::from_column_slice(&y[0..3]);
        let qd = Vector3::from_column_slice(&y[3..6]);
        let u = u_bar(t);
        let p = plant.params();
        let tau = plant.torque(&q, &theta_d, &u) - p.nonlinear_forces(&q, &qd);
        let qdd = p.acceleration(&q, &qd, &tau)?;
        dy[0..3].copy_from_slice(qd.as_slice());
        dy[3..6].copy_from_slice(qdd.as_slice());
        dy[6] = plant.supply_rate(&qd, &u);
        Ok(())
    };
    let sol = solve_ivp_rk45(
        rhs_wrong,
        (0.0, t_final),
        &y0,
        &[t_final],
        &Rk45Options::with_tolerances(tol, tol),
    )
    .unwrap();
    let yw = &sol.y[0];
    assert!((v(yw) - v0 - yw[6]).abs() > 1e6 * tol * scale);
}

// ---------------------------------------------------------------- trajectory and schedules

#[test]
fn trajectory_hits_waypoints_and_holds() {
    let traj = Trajectory::paper();
    for (&t, p) in traj.times().iter().zip(PAPER_WAYPOINTS_DEG.iter()) {
        let th = traj.theta_d(t).map(f64::to_degrees);
        assert!(
            relative_eq!(th, Vector3::from(*p), epsilon = 1e-12),
            "t = {t}: {th:?}"
        );
        assert!(relative_eq!(
            traj.theta_d_dot(t),
            Vector3::zeros(),
            epsilon = 1e-12
        ));
    }
    for t in [0.0, 1.0, 1.999, 3.5, 5.0, 6.9, 9.0, 12.0, 15.0] {
        assert!(
            relative_eq!(traj.theta_d_dot(t), Vector3::zeros(), epsilon = 1e-12),
            "t = {t}"
        );
    }
    // Midpoint of [7, 9]: p5(1/2) = 1/2, rate = (15/8)Δθ/Δt.
    let mid = traj.sample(8.0);
    assert!(relative_eq!(
        mid.theta.map(f64::to_degrees),
        Vector3::new(0.0, -22.5, 102.5),
        epsilon = 1e-12
    ));
    let expected_rate = Vector3::new(0.0, -135.0, 115.0).map(f64::to_radians) * (15.0 / 8.0 / 2.0);
    assert!(relative_eq!(mid.theta_dot, expected_rate, epsilon = 1e-12));
}

#[test]
fn trajectory_derivatives_match_finite_differences() {
    let traj = Trajectory::paper();
    let h = 1e-6;
    let mut t = 0.0;
    while t < 10.0 {
        let s = traj.sample(t);
        let fd1 = (traj.theta_d(t + h) - traj.theta_d(t - h)) / (2.0 * h);
        let fd2 = (traj.theta_d_dot(t + h) - traj.theta_d_dot(t - h)) / (2.0 * h);
        assert!(relative_eq!(s.theta_dot, fd1, epsilon = 1e-7), "t = {t}");
        assert!(relative_eq!(s.theta_ddot, fd2, epsilon = 1e-6), "t = {t}");
        t += 0.0123;
    }
    // C² across the waypoints: one-sided values agree.
    for &tk in traj.times() {
        let (l, r) = (traj.sample(tk - 1e-9), traj.sample(tk + 1e-9));
        assert!(relative_eq!(l.theta, r.theta, epsilon = 1e-7));
        assert!(relative_eq!(l.theta_ddot, r.theta_ddot, epsilon = 1e-5));
    }
    assert!(Trajectory::new(&[0.0, 0.0], &[[0.0; 3], [1.0; 3]]).is_err());
    assert!(Trajectory::new(&[0.0, 1.0], &[[0.0; 3]]).is_err());
}

#[test]
fn scheduling_signals_values_continuity_and_bounds() {
    let s = |t| scheduling_signals(t);
    assert!(approx::abs_diff_eq!(
        s(0.0).map(|v| (v * 1e12).round()).as_slice(),
        [1e12, 0.0, 0.0].as_slice(),
        epsilon = 0.0
    ));
    assert!(relative_eq!(
        s(2.5)[0],
        1.0 - 0.5f64.powi(4),
        max_relative = 1e-15
    ));
    assert!(relative_eq!(s(5.0)[1], 1.0, max_relative = 1e-15));
    assert!(relative_eq!(
        s(8.0)[2],
        1.0 - 0.5f64.powi(4),
        max_relative = 1e-15
    ));
    assert!(relative_eq!(
        s(3.0)[1],
        1.0 - 0.5f64.powi(4),
        max_relative = 1e-15
    ));
    for sig in SchedulingSignal::ALL {
        // Continuity at every breakpoint.
        for piece in sig.pieces() {
            if piece.end.is_finite() {
                let (l, r) = (sig.value(piece.end - 1e-12), sig.value(piece.end + 1e-12));
                assert!(
                    relative_eq!(l, r, epsilon = 1e-10),
                    "{sig:?} at {}",
                    piece.end
                );
            }
        }
        // Derivative against central differences away from breakpoints; sup bounds are tight.
        let mut max_abs = 0.0f64;
        let mut max_rate = 0.0f64;
        for k in 0..=16_000 {
            let t = k as f64 * 1e-3;
            max_abs = max_abs.max(sig.value(t).abs());
            max_rate = max_rate.max(sig.derivative(t).abs());
            let near_break = sig
                .pieces()
                .iter()
                .any(|p| (t - p.start).abs() < 1e-5 || (t - p.end).abs() < 1e-5);
            if !near_break {
                let fd = (sig.value(t + 1e-7) - sig.value(t - 1e-7)) / 2e-7;
                assert!(
                    relative_eq!(sig.derivative(t), fd, epsilon = 1e-6),
                    "{sig:?} at {t}"
                );
            }
        }
        assert!(max_abs <= sig.sup_abs() && max_abs >= sig.sup_abs() - 1e-12);
        assert!(
            max_rate <= sig.sup_abs_derivative() + 1e-12
                && max_rate >= sig.sup_abs_derivative() - 1e-2
        );
    }
    // At least one signal is active at every time (needed by Theorem 2).
    for k in 0..=20_000 {
        let t = k as f64 * 1e-3;
        assert!(s(t).iter().any(|v| *v > 0.0), "no active signal at {t}");
    }
}

// ---------------------------------------------------------------- scheduling matrices

#[test]
fn matrix_schedules_pseudo_commutation_and_activity() {
    use qsr_sched::robot::schedules::{
        matrix_phi_u, matrix_phi_y, pseudo_commutation_defect, pseudo_commutes, s_c, svd_u, svd_v,
        z_bar, MatrixScheduleVariant,
    };
    // The SVD factors reproduce S_c = U [Σ1 0] Vᵀ with Σ1 = I/2.
    let sigma = nalgebra::Matrix2x3::new(0.5, 0.0, 0.0, 0.0, 0.5, 0.0);
    assert!(relative_eq!(
        svd_u() * sigma * svd_v().transpose(),
        s_c(),
        epsilon = 1e-15
    ));
    assert!(relative_eq!(
        svd_v() * svd_v().transpose(),
        Matrix3::identity(),
        epsilon = 1e-15
    ));
    for i in 0..3 {
        assert!(
            pseudo_commutes(i, MatrixScheduleVariant::Paper).unwrap(),
            "paper variant, i = {i}"
        );
    }
    // The published code's V^T Z V does not pseudo-commute (facts file).
    assert!((0..3).any(|i| !pseudo_commutes(i, MatrixScheduleVariant::PublishedCode).unwrap()));
    // Pointwise check on a time grid agrees with the exact decision.
    for k in 0..=120 {
        let t = k as f64 * 0.1;
        for i in 0..3 {
            let d = pseudo_commutation_defect(
                &matrix_phi_y(i, t).unwrap(),
                &matrix_phi_u(i, t, MatrixScheduleVariant::Paper).unwrap(),
                &s_c(),
            );
            assert!(d <= 1e-12, "t = {t}, i = {i}: {d}");
        }
        // Output schedules are active (Theorem 2): some Φ_y,i ≠ 0 at every time.
        assert!(
            (0..3).any(|i| matrix_phi_y(i, t).unwrap().norm() > 0.0),
            "t = {t}"
        );
    }
    // Structure of eq. (79): Z̄1 rank deficient, Z̄2 diagonal, Z̄3 lower triangular.
    let z1 = z_bar(0, 3.0).unwrap();
    assert!(z1.determinant().abs() <= 1e-15);
    let z3 = z_bar(2, 8.0).unwrap();
    assert!(relative_eq!(z3, z3.lower_triangle(), epsilon = 0.0));
    assert!(z3[(1, 0)] > 0.0 || z3[(2, 2)] > 0.0);
    let z2 = z_bar(1, 5.0).unwrap();
    assert!(relative_eq!(
        z2,
        Matrix3::from_diagonal(&z2.diagonal()),
        epsilon = 0.0
    ));
    assert!(z_bar(3, 0.0).is_err());
}
