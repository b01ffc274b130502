//! Tests of the robot example's control design and closed loop (paper Section VI): the
//! Riccati and Lyapunov solvers, the linearizations and LQR gains, and the scheduled closed
//! loop.

use approx::relative_eq;
use nalgebra::{DMatrix, Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use qsr_sched::robot::closed_loop::{
    simulate, ScheduledSubcontroller, SimulationConfig, Subcontroller,
};
use qsr_sched::robot::linearization::{
    bryson_weights, linearize, paper_designs, to_dmatrix, LINEARIZATION_POINTS_DEG,
};
use qsr_sched::robot::lqr::{
    care_relative_residual, solve_care, solve_lyapunov, spectral_abscissa,
};
use qsr_sched::robot::manipulator::{b_hat, ManipulatorParams, PrewrappedPlant};
use qsr_sched::robot::RobotError;

// ---------------------------------------------------------------- Riccati

#[test]
fn care_scalar_closed_form() {
    // a = 1, b = 2, q = 3, r = 4: 2ax − b²x²/r + q = 0 ⇒ x = r(a + √(a² + b²q/r))/b² = 1 + 2 = 3,
    // k = bx/r = 1.5, closed loop a − bk = −2.
    let d = |v: f64| DMatrix::from_element(1, 1, v);
    let sol = solve_care(&d(1.0), &d(2.0), &d(3.0), &d(4.0)).unwrap();
    assert!(relative_eq!(sol.x[(0, 0)], 3.0, max_relative = 1e-13));
    assert!(relative_eq!(sol.k[(0, 0)], 1.5, max_relative = 1e-13));
    assert!(relative_eq!(
        sol.closed_loop_max_real_part,
        -2.0,
        max_relative = 1e-12
    ));
}

#[test]
fn care_double_integrator_closed_form() {
    // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1. With X = [x1 x2; x2 x3] the CARE reads
    // 1 − x2² = 0, x1 − x2x3 = 0, 2x2 − x3² + 1 = 0 ⇒ x2 = 1, x3 = √3, x1 = √3; K = [1, √3].
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let sol = solve_care(&a, &b, &DMatrix::identity(2, 2), &DMatrix::identity(1, 1)).unwrap();
    let s3 = 3f64.sqrt();
    let x_expected = DMatrix::from_row_slice(2, 2, &[s3, 1.0, 1.0, s3]);
    assert!(relative_eq!(
        sol.x,
        x_expected,
        epsilon = 1e-13,
        max_relative = 1e-13
    ));
    assert!(relative_eq!(
        sol.k,
        DMatrix::from_row_slice(1, 2, &[1.0, s3]),
        epsilon = 1e-13,
        max_relative = 1e-13
    ));
}

#[test]
fn care_random_stabilizable_systems() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x005e_ed1a);
    for trial in 0..60 {
        let n = 1 + trial % 8;
        let m = 1 + trial % 3;
        let scale = [0.1, 1.0, 10.0][trial % 3];
        let a = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0) * scale);
        let b = DMatrix::from_fn(n, m, |_, _| rng.gen_range(-1.0..1.0));
        let c = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let q = c.transpose() * &c * scale;
        let rr = DMatrix::from_fn(m, m, |_, _| rng.gen_range(-1.0..1.0));
        let r = &rr * rr.transpose() + DMatrix::identity(m, m) * 0.1;
        let sol = solve_care(&a, &b, &q, &r).unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        let res = care_relative_residual(&a, &b, &q, &r, &sol.x).unwrap();
        assert!(res <= 1e-10, "trial {trial}: residual {res:e}");
        assert!(relative_eq!(
            sol.x,
            sol.x.transpose(),
            epsilon = 0.0,
            max_relative = 1e-10
        ));
        assert!(sol.x.clone().symmetric_eigen().eigenvalues.min() >= -1e-10 * sol.x.norm());
        assert!(
            spectral_abscissa(&(&a - &b * &sol.k)).unwrap() < 0.0,
            "trial {trial}"
        );
        // K = R⁻¹BᵀX.
        assert!(relative_eq!(
            &r * &sol.k,
            b.transpose() * &sol.x,
            epsilon = 1e-9 * sol.x.norm(),
            max_relative = 1e-9
        ));
    }
}

#[test]
fn care_rejects_bad_problems() {
    let d = |v: f64| DMatrix::from_element(1, 1, v);
    // Unstable mode that B cannot reach: not stabilizable.
    let err = solve_care(&d(1.0), &d(0.0), &d(1.0), &d(1.0)).unwrap_err();
    assert!(
        matches!(
            err,
            RobotError::Singular { .. }
                | RobotError::SignIterationNotConverged { .. }
                | RobotError::NotStabilizing { .. }
        ),
        "{err}"
    );
    // Undetectable imaginary-axis mode: A = [0 1; −1 0], B = [0; 1], Q = 0 → Hamiltonian
    // eigenvalues on the imaginary axis.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    assert!(solve_care(&a, &b, &DMatrix::zeros(2, 2), &d(1.0)).is_err());
    assert!(matches!(
        solve_care(&d(1.0), &d(1.0), &d(1.0), &d(-1.0)).unwrap_err(),
        RobotError::NotPositiveDefinite { what: "R", .. }
    ));
    assert!(matches!(
        solve_care(&d(1.0), &DMatrix::zeros(2, 1), &d(1.0), &d(1.0)).unwrap_err(),
        RobotError::DimensionMismatch { what: "B", .. }
    ));
    let q_asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
    assert!(matches!(
        solve_care(&a, &b, &q_asym, &d(1.0)).unwrap_err(),
        RobotError::NotSymmetric { what: "Q", .. }
    ));
}

#[test]
fn lyapunov_solver_residual_and_singularity() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for n in 1..=8 {
        let a =
            DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0)) - DMatrix::identity(n, n) * 2.0;
        let c = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let x = solve_lyapunov(&a, &c).unwrap();
        let res = a.transpose() * &x + &x * &a + &c;
        assert!(
            res.norm() <= 1e-12 * (a.norm() * x.norm() + c.norm()),
            "n = {n}"
        );
    }
    // A = diag(1, −1): λ1 + λ2 = 0 makes the operator singular.
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    assert!(matches!(
        solve_lyapunov(&a, &DMatrix::identity(2, 2)).unwrap_err(),
        RobotError::Singular { .. }
    ));
}

// ---------------------------------------------------------------- linearization

#[test]
fn paper_linearizations_and_lqr_gains() {
    let designs = paper_designs().unwrap();
    let plant = PrewrappedPlant::paper(ManipulatorParams::measured_params());
    let (q, r) = bryson_weights();
    // Bryson weights in SI units: 1/(15°)² and 1/(10°/s)² in rad.
    assert!(relative_eq!(
        q[(0, 0)],
        1.0 / 15f64.to_radians().powi(2),
        max_relative = 1e-15
    ));
    assert!(relative_eq!(
        q[(5, 5)],
        1.0 / 10f64.to_radians().powi(2),
        max_relative = 1e-15
    ));
    assert!(relative_eq!(r[(1, 1)], 1.0 / 625.0, max_relative = 1e-15));
    for (design, p) in designs.iter().zip(LINEARIZATION_POINTS_DEG) {
        let m = design.model;
        assert!(relative_eq!(
            m.q_bar.map(f64::to_degrees),
            Vector3::from(p),
            epsilon = 1e-12
        ));
        // Structure: A = [0 I; −M̄⁻¹Kp −M̄⁻¹D], B = [0; M̄⁻¹B̂], C = [0 I].
        let m_bar = plant.params().mass_matrix(&m.q_bar);
        let lower_a = m.a.fixed_view::<3, 6>(3, 0).into_owned();
        let mut expected = nalgebra::Matrix3x6::zeros();
        expected
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(-plant.kp()));
        expected
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(-plant.params().damping_matrix()));
        assert!(relative_eq!(m_bar * lower_a, expected, epsilon = 1e-12));
        assert!(relative_eq!(
            m_bar * m.b.fixed_view::<3, 2>(3, 0),
            b_hat(),
            epsilon = 1e-12
        ));
        assert!(relative_eq!(
            m.a.fixed_view::<3, 3>(0, 3).into_owned(),
            Matrix3::identity(),
            epsilon = 0.0
        ));
        assert!(approx::abs_diff_eq!(
            m.b.fixed_view::<3, 2>(0, 0).amax(),
            0.0,
            epsilon = 0.0
        ));
        assert!(relative_eq!(
            m.c.fixed_view::<3, 3>(0, 3).into_owned(),
            Matrix3::identity(),
            epsilon = 0.0
        ));
        // LQR quality.
        assert!(design.relative_residual <= 1e-10);
        let res = care_relative_residual(
            &to_dmatrix(&m.a),
            &to_dmatrix(&m.b),
            &to_dmatrix(&q),
            &to_dmatrix(&r),
            &to_dmatrix(&design.x),
        )
        .unwrap();
        assert!(res <= 1e-10);
        assert!(spectral_abscissa(&to_dmatrix(&design.a_hat())).unwrap() < 0.0);
        assert!(relative_eq!(
            r * design.k,
            m.b.transpose() * design.x,
            epsilon = 1e-9 * design.x.norm()
        ));
    }
    // The three points give genuinely different models.
    assert!((designs[0].k - designs[1].k).norm() > 1e-3 * designs[0].k.norm());
    // Linearizing the true plant differs from the measured one (model uncertainty).
    let true_plant = PrewrappedPlant::paper(ManipulatorParams::true_params());
    let lt = linearize(&true_plant, &designs[0].model.q_bar).unwrap();
    assert!((lt.a - designs[0].model.a).norm() > 1e-2);
}

// ---------------------------------------------------------------- closed loop

/// A stand-in for the SDP-synthesized $B_{c,i}$ (which needs an SDP solver): $B_c = 10\,C^\top$,
/// a rate-error injection that keeps $\hat A_i - B_cC_i$ Hurwitz and the loop bounded.
fn stand_in_subcontroller(i: usize) -> Subcontroller {
    let designs = paper_designs().unwrap();
    let d = &designs[i];
    let b_c = d.model.c.transpose() * 10.0;
    Subcontroller::from_design(d, &to_dmatrix(&b_c)).unwrap()
}

#[test]
fn closed_loop_paper_grid_and_split_controller_equivalence() {
    let config = SimulationConfig::paper();
    let c3 = stand_in_subcontroller(2);
    let single = simulate(&config, &[ScheduledSubcontroller::unscheduled(c3)]).unwrap();
    assert_eq!(single.t.len(), 15_000);
    assert!(relative_eq!(single.t[14_999], 14.999, max_relative = 1e-15));
    assert!(relative_eq!(
        single.q[0],
        config.trajectory.theta_d(0.0),
        epsilon = 0.0
    ));
    assert!(relative_eq!(
        single.q_dot[0],
        Vector3::zeros(),
        epsilon = 0.0
    ));
    // Recorded torque is the prewrap law.
    let k = 7_654;
    let tau = config.plant.kp() * (single.theta_d[k] - single.q[k]) + b_hat() * single.u_bar[k];
    assert!(relative_eq!(single.tau[k], tau, epsilon = 1e-12));
    // RMS recomputed from the series.
    let e2 = (single
        .q
        .iter()
        .zip(&single.theta_d)
        .map(|(q, t)| (q[1] - t[1]).to_degrees().powi(2))
        .sum::<f64>()
        / 15_000.0)
        .sqrt();
    assert!(relative_eq!(single.rms.e[1], e2, max_relative = 1e-12));
    assert!(
        single.rms.e[1] > 0.0 && single.rms.e[1] < 20.0,
        "rms e2 = {}",
        single.rms.e[1]
    );

    // Splitting the controller into two copies with Φ_u = I, Φ_y = I/2 gives the same ū.
    let half = |c| ScheduledSubcontroller {
        controller: c,
        phi_u: Box::new(|_| DMatrix::identity(3, 3)),
        phi_y: Box::new(|_| DMatrix::identity(2, 2) * 0.5),
    };
    let split = simulate(&config, &[half(c3), half(c3)]).unwrap();
    for (a, b) in single.rms.table_row().iter().zip(split.rms.table_row()) {
        assert!(relative_eq!(*a, b, max_relative = 1e-3), "{a} vs {b}");
    }
    for k in (0..15_000).step_by(997) {
        assert!(
            relative_eq!(single.q[k], split.q[k], epsilon = 1e-4),
            "sample {k}"
        );
        assert!(relative_eq!(
            split.controller_states[0][k],
            split.controller_states[1][k],
            epsilon = 1e-12
        ));
    }
    // Without feedback (all schedules zero) tracking is worse than with it.
    let off = |c| ScheduledSubcontroller {
        controller: c,
        phi_u: Box::new(|_| DMatrix::zeros(3, 3)),
        phi_y: Box::new(|_| DMatrix::zeros(2, 2)),
    };
    let open = simulate(&config, &[off(c3)]).unwrap();
    assert!(open.rms.e_dot[1] > single.rms.e_dot[1]);
}

#[test]
fn closed_loop_rejects_wrong_schedule_shapes() {
    let config = SimulationConfig {
        t_final: 0.1,
        n_samples: 10,
        ..SimulationConfig::paper()
    };
    let bad = ScheduledSubcontroller {
        controller: stand_in_subcontroller(0),
        phi_u: Box::new(|_| DMatrix::identity(2, 2)),
        phi_y: Box::new(|_| DMatrix::identity(2, 2)),
    };
    let err = simulate(&config, &[bad]).unwrap_err();
    match &err {
        RobotError::Simulation { t, source } => {
            assert!(
                approx::abs_diff_eq!(*t, 0.0, epsilon = 0.0),
                "fails at the first evaluation, not at {t}"
            );
            assert!(
                matches!(
                    **source,
                    RobotError::DimensionMismatch {
                        what: "input schedule Phi_u(t)",
                        ..
                    }
                ),
                "{err}"
            );
        }
        other => panic!("unexpected {other}"),
    }
    let config = SimulationConfig {
        t_final: 0.001,
        n_samples: 10,
        ..SimulationConfig::paper()
    };
    assert!(matches!(
        simulate(&config, &[]).unwrap_err(),
        RobotError::InvalidTimeGrid { .. }
    ));
    let err = Subcontroller::new(
        &DMatrix::zeros(6, 6),
        &DMatrix::zeros(6, 2),
        &DMatrix::zeros(2, 6),
    )
    .unwrap_err();
    assert!(matches!(
        err,
        RobotError::DimensionMismatch {
            what: "subcontroller Bc",
            ..
        }
    ));
}
