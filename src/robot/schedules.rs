//! Scheduling matrices of the robot example (paper eqs. `eqn:scheduling_matrices_after_svd`,
//! `eqn:matrix_scheduling_signals`) and their pseudo-commutativity with
//! $S_c = \tfrac12\hat B^\top$ (Definition `def:pseudo_commutativity`).
//!
//! $\Phi_{u,i}(t) = V\bar Z_i(t)V^\top$, $\Phi_{y,i}(t) = U\bar Z_{11,i}^\top(t)U^\top = \bar Z_{11,i}^\top(t)$,
//! with $U = I_2$, $V = [0\,0\,1;\ 1\,0\,0;\ 0\,1\,0]$ from $S_c = U[\Sigma_1\ 0]V^\top$, and
//! $\bar Z_1 = [s_1\ \ {-s_1/2}\ \ 0;\ 0\ 0\ 0;\ s_3\ \ s_2\ \ s_1]$,
//! $\bar Z_2 = \mathrm{diag}(s_1+s_2,\ s_2+s_3,\ s_2)$,
//! $\bar Z_3 = [s_3\ 0\ 0;\ s_1\ s_3\ 0;\ 0\ 0\ s_2+s_3]$.
//! Scalar scheduling is $\Phi_{u,i} = s_iI_3$, $\Phi_{y,i} = s_iI_2$.
//!
//! Derivation outline. By Lemma `lemma:AS_eq_SB`, $\Phi_y^\top S = S\Phi_u$ holds iff, in the
//! SVD coordinates, $\Phi_u$ is block lower triangular with leading block $\bar Z_{11}$ and
//! $\Phi_y^\top = \Sigma_1\bar Z_{11}\Sigma_1^{-1} = \bar Z_{11}$ (here $\Sigma_1 = I/2$). The
//! facts file records that the published code formed $V^\top\bar Z_iV$ instead (numpy's third
//! SVD factor is $V^\top$); both are offered as [`MatrixScheduleVariant`]s. Every entry is
//! linear in $(s_1, s_2, s_3)$, and these three functions are linearly independent, so the
//! defect $\Phi_y^\top S - S\Phi_u$ vanishes for all $t$ iff it vanishes for
//! $(s_1,s_2,s_3) = e_1, e_2, e_3$: [`pseudo_commutes`] decides it exactly that way.

use nalgebra::{Matrix2, Matrix2x3, Matrix3};

use super::closed_loop::{ScheduledSubcontroller, Subcontroller};
use super::linearization::to_dmatrix;
use super::manipulator::b_hat;
use super::trajectory::scheduling_signals;
use super::RobotError;

/// See [`crate::tolerance::ROBOT_PSEUDO_COMMUTATION_RTOL`].
pub use crate::tolerance::ROBOT_PSEUDO_COMMUTATION_RTOL as PSEUDO_COMMUTATION_TOL;

/// Which formula builds $\Phi_{u,i}$ from $\bar Z_i$.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum MatrixScheduleVariant {
    /// $\Phi_{u,i} = V\bar Z_iV^\top$, as printed in the paper (pseudo-commutes with $S_c$).
    Paper,
    /// $\Phi_{u,i} = V^\top\bar Z_iV$, as computed by the published code (Table III).
    PublishedCode,
}

/// $U = I_2$ of the SVD of $S_c$.
pub fn svd_u() -> Matrix2<f64> {
    Matrix2::identity()
}

/// $V$ of the SVD of $S_c$ as printed in the paper.
pub fn svd_v() -> Matrix3<f64> {
    Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0)
}

/// $S_c = \tfrac12\hat B^\top$ (2×3).
pub fn s_c() -> Matrix2x3<f64> {
    b_hat().transpose() * 0.5
}

fn check_index(i: usize) -> Result<(), RobotError> {
    if i < 3 {
        Ok(())
    } else {
        Err(RobotError::InvalidParameter {
            name: "subcontroller index",
            value: i as f64,
            reason: "must be 0, 1 or 2",
        })
    }
}

/// $\bar Z_i$ as a function of the signal values $s = (s_1, s_2, s_3)$; `i` is 0-based.
///
/// # Errors
/// [`RobotError::InvalidParameter`] for a subcontroller index other than 0, 1, 2.
pub fn z_bar_from_signals(i: usize, s: [f64; 3]) -> Result<Matrix3<f64>, RobotError> {
    check_index(i)?;
    let [s1, s2, s3] = s;
    Ok(match i {
        0 => Matrix3::new(s1, -0.5 * s1, 0.0, 0.0, 0.0, 0.0, s3, s2, s1),
        1 => Matrix3::new(s1 + s2, 0.0, 0.0, 0.0, s2 + s3, 0.0, 0.0, 0.0, s2),
        _ => Matrix3::new(s3, 0.0, 0.0, s1, s3, 0.0, 0.0, 0.0, s2 + s3),
    })
}

/// $\bar Z_i(t)$.
///
/// # Errors
/// As [`z_bar_from_signals`].
pub fn z_bar(i: usize, t: f64) -> Result<Matrix3<f64>, RobotError> {
    z_bar_from_signals(i, scheduling_signals(t))
}

fn phi_u_from_z(z: &Matrix3<f64>, variant: MatrixScheduleVariant) -> Matrix3<f64> {
    let v = svd_v();
    match variant {
        MatrixScheduleVariant::Paper => v * z * v.transpose(),
        MatrixScheduleVariant::PublishedCode => v.transpose() * z * v,
    }
}

fn phi_y_from_z(z: &Matrix3<f64>) -> Matrix2<f64> {
    let u = svd_u();
    u * z.fixed_view::<2, 2>(0, 0).transpose() * u.transpose()
}

/// Matrix-scheduling input matrix $\Phi_{u,i}(t)$ (3×3).
///
/// # Errors
/// As [`z_bar_from_signals`].
pub fn matrix_phi_u(
    i: usize,
    t: f64,
    variant: MatrixScheduleVariant,
) -> Result<Matrix3<f64>, RobotError> {
    Ok(phi_u_from_z(&z_bar(i, t)?, variant))
}

/// Matrix-scheduling output matrix $\Phi_{y,i}(t) = \bar Z_{11,i}^\top(t)$ (2×2).
///
/// # Errors
/// As [`z_bar_from_signals`].
pub fn matrix_phi_y(i: usize, t: f64) -> Result<Matrix2<f64>, RobotError> {
    Ok(phi_y_from_z(&z_bar(i, t)?))
}

/// Relative pseudo-commutation defect of one pair with respect to `s` (see
/// [`PSEUDO_COMMUTATION_TOL`]); 0 when both schedules are zero.
pub fn pseudo_commutation_defect(
    phi_y: &Matrix2<f64>,
    phi_u: &Matrix3<f64>,
    s: &Matrix2x3<f64>,
) -> f64 {
    let defect = (phi_y.transpose() * s - s * phi_u).norm();
    let scale = s.norm() * (phi_y.norm() + phi_u.norm());
    if scale == 0.0 {
        defect
    } else {
        defect / scale
    }
}

/// Whether subcontroller `i`'s matrix schedules pseudo-commute with $S_c$ for all $t$
/// (exact decision through the unit signal vectors, see the module documentation).
///
/// # Errors
/// As [`z_bar_from_signals`].
pub fn pseudo_commutes(i: usize, variant: MatrixScheduleVariant) -> Result<bool, RobotError> {
    let s = s_c();
    for k in 0..3 {
        let mut sig = [0.0; 3];
        sig[k] = 1.0;
        let z = z_bar_from_signals(i, sig)?;
        if pseudo_commutation_defect(&phi_y_from_z(&z), &phi_u_from_z(&z, variant), &s)
            > PSEUDO_COMMUTATION_TOL
        {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Subcontroller `i` (0-based) with the matrix schedules of eq. `eqn:matrix_scheduling_signals`.
///
/// # Errors
/// As [`z_bar_from_signals`].
pub fn matrix_scheduled(
    controller: Subcontroller,
    i: usize,
    variant: MatrixScheduleVariant,
) -> Result<ScheduledSubcontroller<'static>, RobotError> {
    check_index(i)?;
    Ok(ScheduledSubcontroller {
        controller,
        // The index was checked above, so z_bar cannot fail inside the closures.
        phi_u: Box::new(move |t| {
            to_dmatrix(&phi_u_from_z(
                &z_bar_from_signals(i, scheduling_signals(t)).unwrap_or_default(),
                variant,
            ))
        }),
        phi_y: Box::new(move |t| {
            to_dmatrix(&phi_y_from_z(
                &z_bar_from_signals(i, scheduling_signals(t)).unwrap_or_default(),
            ))
        }),
    })
}
