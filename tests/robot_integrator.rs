//! Tests of the robot example's RK45 integrator (the step control of scipy's
//! `solve_ivp(method="RK45")`) on problems with known solutions.

use approx::relative_eq;

use qsr_sched::robot::integrator::{solve_ivp_rk45, tableau, Rk45Options};
use qsr_sched::robot::RobotError;

// ---------------------------------------------------------------- integrator

fn rhs_fn(
    f: impl Fn(f64, &[f64], &mut [f64]),
) -> impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), RobotError> {
    move |t, y, dy| {
        f(t, y, dy);
        Ok(())
    }
}

#[test]
fn tableau_dense_output_order_conditions() {
    use tableau::{A, B, C, P};
    // b_s(θ) = Σ_p P[s][p] θ^{p+1}; c_7 = 1 and row 7 of A is b (FSAL).
    let c = [C[0], C[1], C[2], C[3], C[4], C[5], 1.0];
    let a = |s: usize, j: usize| {
        if s == 6 {
            if j < 6 {
                B[j]
            } else {
                0.0
            }
        } else if j < 5 {
            A[s][j]
        } else {
            0.0
        }
    };
    let ac: Vec<f64> = (0..7)
        .map(|s| (0..7).map(|j| a(s, j) * c[j]).sum())
        .collect();
    let ac2: Vec<f64> = (0..7)
        .map(|s| (0..7).map(|j| a(s, j) * c[j] * c[j]).sum())
        .collect();
    let aac: Vec<f64> = (0..7)
        .map(|s| (0..7).map(|j| a(s, j) * ac[j]).sum())
        .collect();
    for theta in [0.1f64, 0.37, 0.5, 0.81, 1.0] {
        let bt: Vec<f64> = (0..7)
            .map(|s| (0..4).map(|p| P[s][p] * theta.powi(p as i32 + 1)).sum())
            .collect();
        let dot = |w: &dyn Fn(usize) -> f64| (0..7).map(|s| bt[s] * w(s)).sum::<f64>();
        let conds = [
            (dot(&|_| 1.0), theta),
            (dot(&|s| c[s]), theta.powi(2) / 2.0),
            (dot(&|s| c[s].powi(2)), theta.powi(3) / 3.0),
            (dot(&|s| c[s].powi(3)), theta.powi(4) / 4.0),
            (dot(&|s| ac[s]), theta.powi(3) / 6.0),
            (dot(&|s| c[s] * ac[s]), theta.powi(4) / 8.0),
            (dot(&|s| ac2[s]), theta.powi(4) / 12.0),
            (dot(&|s| aac[s]), theta.powi(4) / 24.0),
        ];
        for (i, (got, want)) in conds.iter().enumerate() {
            assert!(
                relative_eq!(*got, *want, epsilon = 1e-14),
                "condition {i} at θ = {theta}"
            );
        }
    }
    for s in 0..7 {
        let b_s = if s < 6 { B[s] } else { 0.0 };
        assert!(
            relative_eq!(P[s].iter().sum::<f64>(), b_s, epsilon = 1e-14),
            "row {s}"
        );
    }
}

#[test]
fn integrator_reproduces_scipy_step_sequence() {
    // Reference numbers from scipy 1.17.1, solve_ivp(method="RK45"), Van der Pol μ = 1,
    // y0 = (2, 0), t ∈ [0, 10], rtol = 1e-6, atol = 1e-9: 89 accepted steps, nfev = 710.
    let vdp = rhs_fn(|_, y, dy| {
        dy[0] = y[1];
        dy[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
    });
    let t_eval = [0.0, 0.3, 2.5, 5.0, 7.5, 9.99];
    let sol = solve_ivp_rk45(
        vdp,
        (0.0, 10.0),
        &[2.0, 0.0],
        &t_eval,
        &Rk45Options::with_tolerances(1e-6, 1e-9),
    )
    .unwrap();
    assert_eq!(sol.stats.n_accepted, 89);
    assert_eq!(sol.stats.nfev, 710);
    let first = [
        0.0,
        0.0004997501249375313,
        0.0054972513743128445,
        0.044089574548406396,
        0.10053889438774012,
        0.1665272074011992,
    ];
    for (got, want) in sol.step_times.iter().zip(first) {
        assert!(
            relative_eq!(*got, want, epsilon = 1e-300, max_relative = 1e-10),
            "{got} vs {want}"
        );
    }
    let n = sol.step_times.len();
    assert!(relative_eq!(
        sol.step_times[n - 2],
        9.958493420986551,
        max_relative = 1e-10
    ));
    let reference = [
        [2.0, 0.0],
        [1.931832132100386, -0.3973953944361055],
        [-0.8409666497153305, -2.6774773906787677],
        [-0.8370762898709829, 1.307090252837956],
        [1.6300512082430532, -0.7027651633646183],
        [-2.008573197287011, 0.013531864372320984],
    ];
    for (y, want) in sol.y.iter().zip(reference) {
        assert!(
            relative_eq!(y[0], want[0], epsilon = 1e-11, max_relative = 1e-9),
            "{y:?} vs {want:?}"
        );
        assert!(
            relative_eq!(y[1], want[1], epsilon = 1e-11, max_relative = 1e-9),
            "{y:?} vs {want:?}"
        );
    }

    // A mildly stiff problem with a rejected step: y' = −50(y − cos t), y(0) = 0, [0, 3],
    // rtol = atol = 1e-5 (the paper's tolerances): scipy takes 88 steps, nfev = 536.
    let stiff = rhs_fn(|t, y, dy| dy[0] = -50.0 * (y[0] - t.cos()));
    let sol = solve_ivp_rk45(
        stiff,
        (0.0, 3.0),
        &[0.0],
        &[0.5, 1.0, 2.999],
        &Rk45Options::with_tolerances(1e-5, 1e-5),
    )
    .unwrap();
    assert_eq!(sol.stats.n_accepted, 88);
    assert_eq!(sol.stats.nfev, 536);
    assert_eq!(sol.stats.n_rejected, 1);
    for (y, want) in sol
        .y
        .iter()
        .zip([0.8868206034486886, 0.5569031025842472, -0.9866051127059506])
    {
        assert!(relative_eq!(
            y[0],
            want,
            epsilon = 1e-12,
            max_relative = 1e-10
        ));
    }
}

#[test]
fn integrator_exponential_decay_within_tolerance_scale() {
    let t_eval: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
    let mut last_err = f64::INFINITY;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let sol = solve_ivp_rk45(
            rhs_fn(|_, y, dy| dy[0] = -y[0]),
            (0.0, 10.0),
            &[1.0],
            &t_eval,
            &Rk45Options::with_tolerances(tol, tol),
        )
        .unwrap();
        let mut max_scaled = 0.0f64;
        for (t, y) in sol.t.iter().zip(&sol.y) {
            let exact = (-t).exp();
            max_scaled = max_scaled.max((y[0] - exact).abs() / (tol + tol * exact));
        }
        // Global error of a tolerance-controlled method: a small multiple of the local scale.
        assert!(
            max_scaled <= 10.0,
            "tol {tol}: error {max_scaled} × tolerance scale"
        );
        let err_abs = sol
            .t
            .iter()
            .zip(&sol.y)
            .map(|(t, y)| (y[0] - (-t).exp()).abs())
            .fold(0.0, f64::max);
        assert!(err_abs < last_err, "error must shrink with the tolerance");
        last_err = err_abs;
    }
}

#[test]
fn integrator_harmonic_oscillator_energy() {
    let omega = 2.0;
    let t_final = 20.0;
    let t_eval: Vec<f64> = (0..=200).map(|k| k as f64 * 0.1).collect();
    let tol = 1e-8;
    let sol = solve_ivp_rk45(
        rhs_fn(move |_, y, dy| {
            dy[0] = y[1];
            dy[1] = -omega * omega * y[0];
        }),
        (0.0, t_final),
        &[1.0, 0.0],
        &t_eval,
        &Rk45Options::with_tolerances(tol, tol),
    )
    .unwrap();
    let energy = |y: &[f64]| 0.5 * y[1] * y[1] + 0.5 * omega * omega * y[0] * y[0];
    let e0 = energy(&[1.0, 0.0]);
    for (t, y) in sol.t.iter().zip(&sol.y) {
        assert!(
            (energy(y) - e0).abs() <= 100.0 * tol * e0,
            "energy drift at t = {t}"
        );
        assert!(relative_eq!(y[0], (omega * t).cos(), epsilon = 100.0 * tol));
    }
}

#[test]
fn integrator_polynomial_solution_is_exact() {
    // y' = 4t³ has y = t⁴: both the 5th-order step and the 4th-order dense output are exact
    // for it, so the error is at rounding level even at a loose tolerance.
    let t_eval: Vec<f64> = (0..=56).map(|k| k as f64 * 0.0351).collect();
    let sol = solve_ivp_rk45(
        rhs_fn(|t, _, dy| dy[0] = 4.0 * t * t * t),
        (0.0, 2.0),
        &[0.0],
        &t_eval,
        &Rk45Options::with_tolerances(1e-3, 1e-6),
    )
    .unwrap();
    for (t, y) in sol.t.iter().zip(&sol.y) {
        assert!(
            relative_eq!(y[0], t.powi(4), epsilon = 1e-13, max_relative = 1e-12),
            "t = {t}"
        );
    }
    // A quintic solution is exact at step ends (5th order) but not in between (4th-order output).
    let sol = solve_ivp_rk45(
        rhs_fn(|t, _, dy| dy[0] = 5.0 * t.powi(4)),
        (0.0, 2.0),
        &[0.0],
        &[2.0],
        &Rk45Options::with_tolerances(1e-3, 1e-6),
    )
    .unwrap();
    assert!(relative_eq!(sol.y[0][0], 32.0, max_relative = 1e-13));
}

#[test]
fn integrator_reports_step_collapse_and_bad_input() {
    // y' = y², y(0) = 1 blows up at t = 1.
    let err = solve_ivp_rk45(
        rhs_fn(|_, y, dy| dy[0] = y[0] * y[0]),
        (0.0, 2.0),
        &[1.0],
        &[],
        &Rk45Options::with_tolerances(1e-6, 1e-6),
    )
    .unwrap_err();
    match err {
        RobotError::StepSizeTooSmall { t, .. } => {
            assert!((t - 1.0).abs() < 1e-3, "collapse at {t}")
        }
        other => panic!("unexpected {other}"),
    }
    let f = || rhs_fn(|_, y, dy| dy[0] = -y[0]);
    let o = Rk45Options::default();
    assert!(matches!(
        solve_ivp_rk45(f(), (0.0, 1.0), &[1.0], &[0.5, 0.2], &o).unwrap_err(),
        RobotError::InvalidTimeGrid { .. }
    ));
    assert!(matches!(
        solve_ivp_rk45(f(), (0.0, 1.0), &[1.0], &[1.5], &o).unwrap_err(),
        RobotError::InvalidTimeGrid { .. }
    ));
    assert!(matches!(
        solve_ivp_rk45(f(), (1.0, 0.0), &[1.0], &[], &o).unwrap_err(),
        RobotError::InvalidTimeGrid { .. }
    ));
    let bad = Rk45Options { atol: -1.0, ..o };
    assert!(matches!(
        solve_ivp_rk45(f(), (0.0, 1.0), &[1.0], &[], &bad).unwrap_err(),
        RobotError::InvalidParameter { name: "atol", .. }
    ));
    // Errors from the right-hand side pass through unchanged.
    let failing = |t: f64, _: &[f64], dy: &mut [f64]| -> Result<(), RobotError> {
        dy[0] = 1.0;
        if t > 0.5 {
            Err(RobotError::NonFinite { what: "test rhs" })
        } else {
            Ok(())
        }
    };
    assert_eq!(
        solve_ivp_rk45(failing, (0.0, 1.0), &[0.0], &[], &o).unwrap_err(),
        RobotError::NonFinite { what: "test rhs" }
    );
}
