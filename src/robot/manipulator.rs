//! Planar three-link manipulator with damped joints and its proportional prewrap.
//!
//! Equation of motion (paper eq. `eq:robot_dynamics`) and prewrapped loop
//! (eq. `eq:robot_dynamics_prewrap`):
//!
//! $M(q)\ddot q + D\dot q = f_{\rm non}(q,\dot q) + \tau$, $\quad
//! \tau = K_p(\theta_d - q) + \hat B \bar u$, $\quad K_p = \mathrm{diag}(5,35,35)$,
//! $\hat B = [0\ 0;\ 1\ 0;\ 0\ 1]$,
//!
//! with the Coriolis/centrifugal forces of the Lagrangian $L = \tfrac12 \dot q^\top M(q)\dot q$
//! (no gravity): $f_{{\rm non},k} = -\sum_{ij}\big(\partial_i M_{kj} - \tfrac12\partial_k M_{ij}\big)
//! \dot q_i\dot q_j$, i.e. $f_{\rm non} = -\big(\dot M\dot q - \tfrac12\nabla_q(\dot q^\top M\dot q)\big)$.
//!
//! Derivation outline. Links are uniform rods ($J_k = m_k L_k^2/12$, centre of mass at
//! $L_k/2$); the kinetic energy gives the mass matrix of the facts file, which depends on
//! $\theta_2,\theta_3$ only through $\cos\theta_2$, $\cos\theta_3$, $\cos(\theta_2+\theta_3)$.
//! Writing it as constant terms plus $2k_{12}c_2$, $2k_{23}c_3$, $2k_{13}c_{23}$ pieces
//! ($k_{12} = L_1L_2(m_2/2+m_3)$, $k_{23} = L_2L_3m_3/2$, $k_{13} = L_1L_3m_3/2$) makes the
//! partial derivatives $\partial M/\partial\theta_2$, $\partial M/\partial\theta_3$ immediate
//! ($\partial M/\partial\theta_1 = 0$). Euler–Lagrange,
//! $\frac{d}{dt}(M\dot q) - \tfrac12\nabla_q(\dot q^\top M\dot q) = \tau - D\dot q$, yields the
//! equation of motion with the $f_{\rm non}$ above, and the skew-symmetry
//! $\dot q^\top(f_{\rm non} + \tfrac12\dot M\dot q) = 0$ used by the paper's storage-function
//! argument (eq. `eq:storage_function`) holds identically.

use nalgebra::{Matrix3, Matrix3x2, Vector2, Vector3};

use super::RobotError;

/// Proportional prewrap gains $K_p$ of Table II.
pub const KP_DIAG: [f64; 3] = [5.0, 35.0, 35.0];
/// Damping coefficients $d_k$ of Table I (N·m·s/rad) (same for the true and the measured model).
pub const DAMPING: [f64; 3] = [5.0, 2.5, 2.5];
/// True link masses of Table I (kg).
pub const TRUE_MASSES: [f64; 3] = [2.0, 0.9, 0.3];
/// True link lengths of Table I (m).
pub const TRUE_LENGTHS: [f64; 3] = [1.1, 0.6, 0.5];
/// Measured link masses of Table I (kg) (controller design model).
pub const MEASURED_MASSES: [f64; 3] = [2.4, 0.72, 0.36];
/// Measured link lengths of Table I (m) (controller design model).
pub const MEASURED_LENGTHS: [f64; 3] = [1.21, 0.54, 0.55];

/// $\hat B$ of eq. `eq:robot_dynamics_prewrap`: the controller drives joints 2 and 3 only.
pub fn b_hat() -> Matrix3x2<f64> {
    Matrix3x2::new(0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
}

/// $K_p = \mathrm{diag}(5, 35, 35)$ of Table II.
pub fn proportional_gain() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::from(KP_DIAG))
}

/// Link parameters of the manipulator: masses, lengths, joint damping.
///
/// Fields are private so that every instance has been validated (finite, positive),
/// which makes the mass matrix positive definite for all configurations.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ManipulatorParams {
    masses: [f64; 3],
    lengths: [f64; 3],
    damping: [f64; 3],
}

/// Configuration-independent coefficients of $M(q)$ (see the module documentation).
#[derive(Debug, Clone, Copy)]
struct MassCoefficients {
    /// Constant parts of $M_{11}, M_{12}, M_{13}, M_{22}, M_{23}, M_{33}$.
    c11: f64,
    c12: f64,
    c13: f64,
    c22: f64,
    c23: f64,
    c33: f64,
    /// $k_{12} = L_1L_2(m_2/2+m_3)$, multiplies $\cos\theta_2$.
    k12: f64,
    /// $k_{23} = L_2L_3m_3/2$, multiplies $\cos\theta_3$.
    k23: f64,
    /// $k_{13} = L_1L_3m_3/2$, multiplies $\cos(\theta_2+\theta_3)$.
    k13: f64,
}

impl ManipulatorParams {
    /// Validated constructor: every mass, length and damping coefficient must be finite and > 0.
    ///
    /// # Errors
    /// [`RobotError::InvalidParameter`] for a mass, length or damping that is not finite and
    /// positive.
    pub fn new(masses: [f64; 3], lengths: [f64; 3], damping: [f64; 3]) -> Result<Self, RobotError> {
        const NAMES: [[&str; 3]; 3] = [["m1", "m2", "m3"], ["L1", "L2", "L3"], ["d1", "d2", "d3"]];
        for (group, names) in [masses, lengths, damping].iter().zip(NAMES.iter()) {
            for (&value, &name) in group.iter().zip(names.iter()) {
                if !(value.is_finite() && value > 0.0) {
                    return Err(RobotError::InvalidParameter {
                        name,
                        value,
                        reason: "must be finite and positive",
                    });
                }
            }
        }
        Ok(Self {
            masses,
            lengths,
            damping,
        })
    }

    /// The simulated ("true") plant of Table I.
    pub fn true_params() -> Self {
        Self {
            masses: TRUE_MASSES,
            lengths: TRUE_LENGTHS,
            damping: DAMPING,
        }
    }

    /// The controller-design ("measured") model of Table I.
    pub fn measured_params() -> Self {
        Self {
            masses: MEASURED_MASSES,
            lengths: MEASURED_LENGTHS,
            damping: DAMPING,
        }
    }

    /// Link masses $m_k$ (kg).
    pub fn masses(&self) -> [f64; 3] {
        self.masses
    }

    /// Link lengths $L_k$ (m).
    pub fn lengths(&self) -> [f64; 3] {
        self.lengths
    }

    /// Damping coefficients $d_k$.
    pub fn damping(&self) -> [f64; 3] {
        self.damping
    }

    /// Damping matrix $D = \mathrm{diag}(d_1, d_2, d_3)$.
    pub fn damping_matrix(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::from(self.damping))
    }

    /// Centroidal inertias of uniform rods, $J_k = m_k L_k^2 / 12$.
    pub fn link_inertias(&self) -> [f64; 3] {
        let [m1, m2, m3] = self.masses;
        let [l1, l2, l3] = self.lengths;
        [
            m1 * l1 * l1 / 12.0,
            m2 * l2 * l2 / 12.0,
            m3 * l3 * l3 / 12.0,
        ]
    }

    fn coefficients(&self) -> MassCoefficients {
        let [m1, m2, m3] = self.masses;
        let [l1, l2, l3] = self.lengths;
        let [j1, j2, j3] = self.link_inertias();
        let c33 = l3 * l3 * m3 / 4.0 + j3;
        let c22 = l2 * l2 * (m2 / 4.0 + m3) + c33 + j2;
        let c11 = l1 * l1 * (m1 / 4.0 + m2 + m3) + c22 + j1;
        MassCoefficients {
            c11,
            c12: c22,
            c13: c33,
            c22,
            c23: c33,
            c33,
            k12: l1 * l2 * (m2 / 2.0 + m3),
            k23: l2 * l3 * m3 / 2.0,
            k13: l1 * l3 * m3 / 2.0,
        }
    }

    /// Mass matrix $M(q)$ of the facts file; $\theta_1$ does not enter.
    pub fn mass_matrix(&self, q: &Vector3<f64>) -> Matrix3<f64> {
        let k = self.coefficients();
        let (c2, c3, c23) = (q[1].cos(), q[2].cos(), (q[1] + q[2]).cos());
        let m11 = k.c11 + 2.0 * k.k12 * c2 + 2.0 * k.k23 * c3 + 2.0 * k.k13 * c23;
        let m12 = k.c12 + k.k12 * c2 + 2.0 * k.k23 * c3 + k.k13 * c23;
        let m13 = k.c13 + k.k23 * c3 + k.k13 * c23;
        let m22 = k.c22 + 2.0 * k.k23 * c3;
        let m23 = k.c23 + k.k23 * c3;
        let m33 = k.c33;
        Matrix3::new(m11, m12, m13, m12, m22, m23, m13, m23, m33)
    }

    /// Analytic partial derivatives $[\partial M/\partial\theta_1, \partial M/\partial\theta_2,
    /// \partial M/\partial\theta_3]$ (the first is zero).
    pub fn mass_matrix_partials(&self, q: &Vector3<f64>) -> [Matrix3<f64>; 3] {
        let k = self.coefficients();
        let (s2, s3, s23) = (q[1].sin(), q[2].sin(), (q[1] + q[2]).sin());
        // d/dθ2 acts on cos θ2 and cos(θ2+θ3).
        let a11 = -2.0 * k.k12 * s2 - 2.0 * k.k13 * s23;
        let a12 = -k.k12 * s2 - k.k13 * s23;
        let a13 = -k.k13 * s23;
        let d2 = Matrix3::new(a11, a12, a13, a12, 0.0, 0.0, a13, 0.0, 0.0);
        // d/dθ3 acts on cos θ3 and cos(θ2+θ3).
        let b11 = -2.0 * k.k23 * s3 - 2.0 * k.k13 * s23;
        let b12 = -2.0 * k.k23 * s3 - k.k13 * s23;
        let b13 = -k.k23 * s3 - k.k13 * s23;
        let b22 = -2.0 * k.k23 * s3;
        let b23 = -k.k23 * s3;
        let d3 = Matrix3::new(b11, b12, b13, b12, b22, b23, b13, b23, 0.0);
        [Matrix3::zeros(), d2, d3]
    }

    /// $\dot M = \sum_k (\partial M/\partial q_k)\,\dot q_k$.
    pub fn mass_matrix_rate(&self, q: &Vector3<f64>, qdot: &Vector3<f64>) -> Matrix3<f64> {
        let dm = self.mass_matrix_partials(q);
        dm[0] * qdot[0] + dm[1] * qdot[1] + dm[2] * qdot[2]
    }

    /// Coriolis/centrifugal forces $f_{\rm non} = -\dot M\dot q + \tfrac12[\dot q^\top
    /// (\partial M/\partial q_k)\dot q]_k$.
    pub fn nonlinear_forces(&self, q: &Vector3<f64>, qdot: &Vector3<f64>) -> Vector3<f64> {
        let dm = self.mass_matrix_partials(q);
        let mdot = dm[0] * qdot[0] + dm[1] * qdot[1] + dm[2] * qdot[2];
        let half_grad = Vector3::new(
            0.5 * qdot.dot(&(dm[0] * qdot)),
            0.5 * qdot.dot(&(dm[1] * qdot)),
            0.5 * qdot.dot(&(dm[2] * qdot)),
        );
        half_grad - mdot * qdot
    }

    /// Joint accelerations from $M\ddot q = f_{\rm non} - D\dot q + \tau$.
    ///
    /// Solved by Cholesky; fails only if $M(q)$ is not positive definite (impossible for
    /// validated parameters and finite `q`) or the inputs are not finite.
    ///
    /// # Errors
    /// [`RobotError`] when the mass matrix is not positive definite or the result is not finite.
    pub fn acceleration(
        &self,
        q: &Vector3<f64>,
        qdot: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>, RobotError> {
        let m = self.mass_matrix(q);
        let rhs = self.nonlinear_forces(q, qdot) - self.damping_matrix() * qdot + tau;
        if !rhs.iter().all(|v| v.is_finite()) {
            return Err(RobotError::NonFinite {
                what: "manipulator acceleration right-hand side",
            });
        }
        let chol = m
            .cholesky()
            .ok_or(RobotError::MassMatrixNotPositiveDefinite {
                q: [q[0], q[1], q[2]],
            })?;
        Ok(chol.solve(&rhs))
    }

    /// Kinetic energy $\tfrac12\dot q^\top M(q)\dot q$.
    pub fn kinetic_energy(&self, q: &Vector3<f64>, qdot: &Vector3<f64>) -> f64 {
        0.5 * qdot.dot(&(self.mass_matrix(q) * qdot))
    }
}

/// The manipulator with its proportional prewrap $\tau = K_p(\theta_d - q) + \hat B\bar u$
/// (the inner loop $\bar{\mathcal G}_0$ of the paper's Fig. `fig:GS_feedback_control_system`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrewrappedPlant {
    params: ManipulatorParams,
    kp: Matrix3<f64>,
}

impl PrewrappedPlant {
    /// Plant with the given link parameters and diagonal prewrap gains (finite, > 0).
    ///
    /// # Errors
    /// [`RobotError::InvalidParameter`] for a non-finite or non-positive gain.
    pub fn new(params: ManipulatorParams, kp_diag: [f64; 3]) -> Result<Self, RobotError> {
        for (&value, name) in kp_diag.iter().zip(["kp1", "kp2", "kp3"]) {
            if !(value.is_finite() && value > 0.0) {
                return Err(RobotError::InvalidParameter {
                    name,
                    value,
                    reason: "prewrap gain must be finite and positive",
                });
            }
        }
        Ok(Self {
            params,
            kp: Matrix3::from_diagonal(&Vector3::from(kp_diag)),
        })
    }

    /// The paper's plant: given parameters with $K_p = \mathrm{diag}(5,35,35)$.
    pub fn paper(params: ManipulatorParams) -> Self {
        Self {
            params,
            kp: proportional_gain(),
        }
    }

    /// Link parameters.
    pub fn params(&self) -> &ManipulatorParams {
        &self.params
    }

    /// $K_p$.
    pub fn kp(&self) -> Matrix3<f64> {
        self.kp
    }

    /// Joint torque $\tau = K_p(\theta_d - q) + \hat B\bar u$.
    pub fn torque(
        &self,
        q: &Vector3<f64>,
        theta_d: &Vector3<f64>,
        ubar: &Vector2<f64>,
    ) -> Vector3<f64> {
        self.kp * (theta_d - q) + b_hat() * ubar
    }

    /// $\ddot q$ of the prewrapped loop, eq. `eq:robot_dynamics_prewrap`.
    ///
    /// # Errors
    /// As [`ManipulatorParams::acceleration`].
    pub fn acceleration(
        &self,
        q: &Vector3<f64>,
        qdot: &Vector3<f64>,
        theta_d: &Vector3<f64>,
        ubar: &Vector2<f64>,
    ) -> Result<Vector3<f64>, RobotError> {
        self.params
            .acceleration(q, qdot, &self.torque(q, theta_d, ubar))
    }

    /// Storage function $V = \tfrac12\dot q^\top M\dot q + \tfrac12 e^\top K_p e$, $e = q - \theta_d$.
    pub fn storage(&self, q: &Vector3<f64>, qdot: &Vector3<f64>, theta_d: &Vector3<f64>) -> f64 {
        let e = q - theta_d;
        self.params.kinetic_energy(q, qdot) + 0.5 * e.dot(&(self.kp * e))
    }

    /// Supply rate of eq. `eq:storage_function`: $-\dot q^\top D\dot q + \dot q^\top\hat B\bar u$.
    pub fn supply_rate(&self, qdot: &Vector3<f64>, ubar: &Vector2<f64>) -> f64 {
        -qdot.dot(&(self.params.damping_matrix() * qdot)) + qdot.dot(&(b_hat() * ubar))
    }
}
