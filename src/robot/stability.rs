//! The closed-loop stability condition of the robot example (`eqn:QSR_Stability_Theorem`,
//! $\rho = 1$): plant $\mathcal H_1$ with $(Q_P, S_P, R_P) = (-D, \tfrac12\hat B, 0)$ and
//! controller $\mathcal H_2$ with supply $(Q, S, R)$; the $5\times5$ matrix
//! $\begin{bmatrix}Q_P + R & -S_P + S^\top\\ -S_P^\top + S & R_P + Q\end{bmatrix}$ must be
//! negative definite (module doc of [`crate::robot::certificates`] for why it reduces to
//! $\operatorname{diag}(-D + \delta I, -\varepsilon I)$ here).

use nalgebra::DMatrix;
use serde::Serialize;

use super::configuration::Configuration;
use super::manipulator::{b_hat, ManipulatorParams};
use crate::linalg::{lambda_max, sym_eig, symmetrize};
use crate::supply::SupplyRate;

/// The closed-loop condition of `eqn:QSR_Stability_Theorem` with $\rho = 1$.
#[derive(Debug, Clone, Serialize)]
pub struct StabilityReport {
    /// The configuration.
    pub configuration: Configuration,
    /// $\rho$.
    pub rho: f64,
    /// Eigenvalues of the 5×5 matrix, increasing.
    pub eigenvalues: Vec<f64>,
    /// Largest eigenvalue < 0.
    pub negative_definite: bool,
    /// The controller triple was certified by Theorem 2 (else the matrix uses the formula only).
    pub certified: bool,
}

/// The stability matrix for the plant $(-D, \tfrac12\hat B, 0)$ and controller `controller`.
pub fn stability_matrix(
    plant: &ManipulatorParams,
    controller: &SupplyRate,
    rho: f64,
) -> DMatrix<f64> {
    let d = super::linearization::to_dmatrix(&plant.damping_matrix());
    let q1 = -d;
    let s1 = super::linearization::to_dmatrix(&b_hat()) * 0.5;
    let r1 = DMatrix::<f64>::zeros(2, 2);
    let (q2, s2, r2) = (controller.q(), controller.s(), controller.r());
    let m11 = &q1 * rho + r2;
    let m12 = &s1 * -rho + s2.transpose();
    let m22 = &r1 * rho + q2;
    symmetrize(&crate::linalg::block2(&m11, &m12, &m12.transpose(), &m22))
}

/// Stability check of one controller triple.
pub fn stability_report(
    configuration: Configuration,
    controller: &SupplyRate,
    certified: bool,
) -> StabilityReport {
    let m = stability_matrix(&ManipulatorParams::measured_params(), controller, 1.0);
    let (mut eig, _) = sym_eig(&m);
    eig.sort_by(f64::total_cmp);
    StabilityReport {
        configuration,
        rho: 1.0,
        negative_definite: lambda_max(&m) < 0.0,
        eigenvalues: eig,
        certified,
    }
}
