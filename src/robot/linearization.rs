//! Linearized prewrapped models and their LQR gains (paper eqs. `eq:linearized_model`,
//! `eq:linearized_model_A_B_C`, Table II `tab:Controller_Properties`).
//!
//! About $\bar q_i$ with $\dot q = 0$ and $\theta_d = \bar q_i$:
//! $A_i = [0\ \ I;\ -\bar M^{-1}K_p\ \ -\bar M^{-1}D]$, $B_i = [0;\ \bar M^{-1}]\hat B$ (6×2),
//! $C_i = [0\ \ I]$ (3×6), $\bar M = \bar M(\bar q_i)$ from the *measured* parameters, and
//! $K_i = R^{-1}B_i^\top X_i$ with $X_i$ the stabilizing CARE solution for Bryson's weights
//! $Q = \mathrm{diag}(a^{-2}I_3, b^{-2}I_3)$, $R = 25^{-2}I_2$, $a = 15°$, $b = 10°/s$ in SI units.
//!
//! Derivation outline. Write the prewrapped loop as $\dot x = F(x, \bar u)$ with
//! $x = (q, \dot q)$, $\ddot q = M(q)^{-1}(f_{\rm non} - D\dot q + \hat B\bar u - K_p(q - \theta_d))$.
//! $f_{\rm non}$ is quadratic in $\dot q$, so its Jacobian vanishes at $\dot q = 0$; the bracket
//! vanishes at the equilibrium, so the derivative of $M(q)^{-1}$ does not contribute. What
//! remains is the constant-coefficient model above. The paper prints $B_i$ without $\hat B$ and
//! names $\bar q_3 = \theta_d(t_3)$; the facts file corrects both ($\bar q_3 = \theta_d(t_4)$).

use nalgebra::{
    DMatrix, Matrix2, Matrix2x6, Matrix3, Matrix3x6, Matrix6, Matrix6x2, SMatrix, Vector3,
};

use super::lqr::{solve_care, CareSolution};
use super::manipulator::{b_hat, ManipulatorParams, PrewrappedPlant};
use super::RobotError;

/// Linearization points $\bar q_1, \bar q_2, \bar q_3$ (deg) (facts file: $\bar q_3 = \theta_d(t_4)$).
pub const LINEARIZATION_POINTS_DEG: [[f64; 3]; 3] =
    [[0.0, 160.0, -90.0], [0.0, 45.0, 45.0], [0.0, -90.0, 160.0]];
/// Bryson's rule: largest acceptable angle deviation $a$ (deg).
pub const BRYSON_MAX_ANGLE_DEG: f64 = 15.0;
/// Bryson's rule: largest acceptable rate deviation $b$ (deg/s).
pub const BRYSON_MAX_RATE_DEG_PER_S: f64 = 10.0;
/// Bryson's rule: largest acceptable input; $R = \mathrm{diag}(25, 25)^{-2}$ (not converted:
/// torques are already SI).
pub const BRYSON_MAX_INPUT: f64 = 25.0;

/// Copies a fixed-size matrix into a dynamically sized one (for the generic solvers).
pub fn to_dmatrix<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_column_slice(R, C, m.as_slice())
}

fn from_dmatrix<const R: usize, const C: usize>(
    m: &DMatrix<f64>,
    what: &'static str,
) -> Result<SMatrix<f64, R, C>, RobotError> {
    if m.shape() != (R, C) {
        return Err(RobotError::DimensionMismatch {
            what,
            expected: (R, C),
            got: m.shape(),
        });
    }
    Ok(SMatrix::<f64, R, C>::from_column_slice(m.as_slice()))
}

/// The linearized prewrapped model $(A_i, B_i, C_i)$ about $\bar q_i$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearizedModel {
    /// Linearization point $\bar q_i$ (rad).
    pub q_bar: Vector3<f64>,
    /// $A_i$.
    pub a: Matrix6<f64>,
    /// $B_i$ (includes $\hat B$).
    pub b: Matrix6x2<f64>,
    /// $C_i = [0\ \ I]$.
    pub c: Matrix3x6<f64>,
}

/// Linearizes the prewrapped plant (use the measured parameters for design) about `q_bar` (rad).
///
/// # Errors
/// [`RobotError`] when the mass matrix at the operating point is not invertible or the data are not
/// finite.
pub fn linearize(
    plant: &PrewrappedPlant,
    q_bar: &Vector3<f64>,
) -> Result<LinearizedModel, RobotError> {
    if !q_bar.iter().all(|v| v.is_finite()) {
        return Err(RobotError::NonFinite {
            what: "linearization point",
        });
    }
    let m_bar = plant.params().mass_matrix(q_bar);
    let m_inv = m_bar
        .cholesky()
        .ok_or(RobotError::MassMatrixNotPositiveDefinite {
            q: [q_bar[0], q_bar[1], q_bar[2]],
        })?
        .inverse();
    let mut a = Matrix6::zeros();
    a.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    a.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(-m_inv * plant.kp()));
    a.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(-m_inv * plant.params().damping_matrix()));
    let mut b = Matrix6x2::zeros();
    b.fixed_view_mut::<3, 2>(3, 0).copy_from(&(m_inv * b_hat()));
    let mut c = Matrix3x6::zeros();
    c.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    Ok(LinearizedModel {
        q_bar: *q_bar,
        a,
        b,
        c,
    })
}

/// Bryson's-rule weights $(Q_{\rm LQR}, R_{\rm LQR})$ of Table II in SI units.
pub fn bryson_weights() -> (Matrix6<f64>, Matrix2<f64>) {
    let a = BRYSON_MAX_ANGLE_DEG.to_radians();
    let b = BRYSON_MAX_RATE_DEG_PER_S.to_radians();
    let qa = 1.0 / (a * a);
    let qb = 1.0 / (b * b);
    let q = Matrix6::from_diagonal(&nalgebra::Vector6::new(qa, qa, qa, qb, qb, qb));
    let r = Matrix2::identity() / (BRYSON_MAX_INPUT * BRYSON_MAX_INPUT);
    (q, r)
}

/// A linearized model with its LQR gain.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrDesign {
    /// The model the gain was designed for.
    pub model: LinearizedModel,
    /// $K_i$ (2×6).
    pub k: Matrix2x6<f64>,
    /// Riccati solution $X_i$.
    pub x: Matrix6<f64>,
    /// Relative CARE residual achieved.
    pub relative_residual: f64,
    /// Largest real part of the eigenvalues of $\hat A_i = A_i - B_iK_i$.
    pub closed_loop_max_real_part: f64,
}

impl LqrDesign {
    /// $\hat A_i = A_i - B_iK_i$ (eq. `eqn:SDP_change_of_variables`).
    pub fn a_hat(&self) -> Matrix6<f64> {
        self.model.a - self.model.b * self.k
    }
}

/// LQR gain of `model` for weights `q` (6×6, symmetric PSD) and `r` (2×2, SPD).
///
/// # Errors
/// [`RobotError`] when the Riccati equation has no stabilizing solution (see
/// [`crate::robot::lqr::solve_care`]).
pub fn design_lqr(
    model: &LinearizedModel,
    q: &Matrix6<f64>,
    r: &Matrix2<f64>,
) -> Result<LqrDesign, RobotError> {
    let CareSolution {
        x,
        k,
        relative_residual,
        closed_loop_max_real_part,
        ..
    } = solve_care(
        &to_dmatrix(&model.a),
        &to_dmatrix(&model.b),
        &to_dmatrix(q),
        &to_dmatrix(r),
    )?;
    Ok(LqrDesign {
        model: *model,
        k: from_dmatrix::<2, 6>(&k, "LQR gain K")?,
        x: from_dmatrix::<6, 6>(&x, "Riccati solution X")?,
        relative_residual,
        closed_loop_max_real_part,
    })
}

/// The paper's three designs: measured parameters, $K_p$ of Table II, points
/// [`LINEARIZATION_POINTS_DEG`], Bryson weights.
///
/// # Errors
/// [`RobotError`] when a linearization or an LQR design fails.
pub fn paper_designs() -> Result<[LqrDesign; 3], RobotError> {
    let plant = PrewrappedPlant::paper(ManipulatorParams::measured_params());
    let (q, r) = bryson_weights();
    let design = |p: [f64; 3]| -> Result<LqrDesign, RobotError> {
        let q_bar = Vector3::new(p[0].to_radians(), p[1].to_radians(), p[2].to_radians());
        design_lqr(&linearize(&plant, &q_bar)?, &q, &r)
    };
    Ok([
        design(LINEARIZATION_POINTS_DEG[0])?,
        design(LINEARIZATION_POINTS_DEG[1])?,
        design(LINEARIZATION_POINTS_DEG[2])?,
    ])
}
