//! Certificates of the robot example: per-subcontroller KYP certificates, the scheduling
//! matrices built by the library's general construction, Theorem 2 for each scheduled
//! configuration, and the closed-loop stability condition of `eqn:QSR_Stability_Theorem`.
//!
//! **Subcontroller certificates.** Subcontroller $i$ is the LTI system
//! $(\hat A_i - B_{c,i}C_i,\ B_{c,i},\ K_i,\ 0)$ with supply $(Q_{c,i}, S_c, 0)$; the synthesis
//! $P_i$ is checked with [`kyp::check_certificate`] (Cholesky + eigenvalues, no solver) and the
//! question is also decided from scratch by [`kyp::verify`].
//!
//! **Scheduling matrices.** Every entry of $\bar Z_i(t)$ (eq. `eqn:matrix_scheduling_signals`)
//! is linear in $s(t) = (s_1, s_2, s_3)(t)$, and so is [`scheduling::construct`] in the free
//! blocks (for fixed SVD factors). Hence
//! $\Phi_{u,i}(t) = \sum_k s_k(t)\,\Phi_{u,i}^{(k)}$, $\Phi_{y,i}(t) = \sum_k s_k(t)\,\Phi_{y,i}^{(k)}$,
//! with $(\Phi_{u,i}^{(k)}, \Phi_{y,i}^{(k)})$ = `construct`$(S_c, \text{blocks of }\bar Z_i|_{s = e_k},
//! (U, \Sigma_1, V))$ for $U = I_2$, $\Sigma_1 = \tfrac12 I_2$, $V = [0\,0\,1;1\,0\,0;0\,1\,0]$
//! as printed (eq. `eqn:scheduling_matrices_after_svd`): $Z_{11} = \bar Z_{11,i}$,
//! $Z_{21} = \bar z_{21,i}$, $Z_{22} = \bar z_i$ ($S_c$ has full row rank, so $W_{21}$, $W_{22}$
//! are empty). The "published-code" variant is $\Phi_{u,i} = V^\top\bar Z_iV$ with the same
//! $\Phi_{y,i}$ (facts file).
//!
//! **Pseudo-commutation, exactly.** $D_i(t) = \Phi_{y,i}^\top S_c - S_c\Phi_{u,i}$ is linear in
//! $s(t)$ and $s_1, s_2, s_3$ are linearly independent functions on $[0, 15]$, so $D_i \equiv 0$
//! iff $D_i^{(k)} = 0$ for $k = 1, 2, 3$. The residuals at the unit signals are reported next to
//! the maximum of [`scheduling::pseudo_commutes`] over a fine time grid.
//!
//! **Theorem 2.** The schedules enter [`theorems::theorem2()`] as [`Schedule::Polynomial`] on the
//! common break points $\{0, 1, 4, 7, 9, 15\}$ (each $s_k$ is one quartic per interval, expanded
//! in powers of $t - t_j$), so pseudo-commutation is decided coefficient-wise (exactly) and
//! $\bar\sigma_\Psi$ is a certified upper bound from the coefficients' derivative bounds. The
//! horizon is the simulation's $[0, 15]$ s; for $t > 9$ all signals are constant, so this covers
//! every $t \ge 0$.
//!
//! **Stability** (`eqn:QSR_Stability_Theorem`, $\rho = 1$): plant $\mathcal H_1$ with
//! $Q_P = -D$, $S_P = \tfrac12\hat B$, $R_P = 0$; controller $\mathcal H_2$ with Theorem 2's
//! $(Q, S, R) = (-\varepsilon I, S_c, \delta I)$; the $5\times5$ matrix
//! $\begin{bmatrix}Q_P + R & -S_P + S^\top\\ -S_P^\top + S & R_P + Q\end{bmatrix}$ must be
//! negative definite. With $S = S_c = S_P^\top$ the off-diagonal blocks vanish, so it is
//! $\operatorname{diag}(-D + \delta I, -\varepsilon I)$: negative definite iff $\varepsilon > 0$ and
//! $\delta < \min_i d_i$.

use nalgebra::DMatrix;
use serde::Serialize;

use super::configuration::Configuration;
pub use super::configuration::ScheduledConfiguration;
use super::manipulator::b_hat;
use super::schedules::{svd_u, svd_v, z_bar_from_signals, MatrixScheduleVariant};
pub use super::stability::{stability_matrix, stability_report, StabilityReport};
use super::synthesis::SynthesizedSubcontroller;
use super::trajectory::SchedulingSignal;
use super::RobotError;
use crate::kyp::{self, KypSettings, Verdict};
use crate::lti::StateSpace;
use crate::scheduling::{self, FreeBlocks, PolySchedule, Schedule, SvdFactors};
use crate::supply::SupplyRate;
use crate::theorems::{self, ScheduledSubsystem, TheoremSettings};

/// End of the horizon on which schedules are handed to the theorem layer (s): the simulation's.
pub const SCHEDULE_HORIZON: f64 = super::closed_loop::PAPER_T_FINAL;
/// Common break points of $s_1, s_2, s_3$ on $[0, 15]$.
pub const SCHEDULE_BREAKS: [f64; 6] = [0.0, 1.0, 4.0, 7.0, 9.0, SCHEDULE_HORIZON];
/// Points of the fine grid (10 ms spacing on $[0, 15]$) on which the pseudo-commutation
/// residual is also evaluated (the exact decision does not depend on it).
pub const COMMUTATION_GRID_POINTS: usize = 1_501;

/// Serialize a matrix as an array of rows.
///
/// # Errors
/// The serializer's error.
pub fn ser_rows<S: serde::Serializer>(m: &DMatrix<f64>, ser: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeSeq;
    let mut seq = ser.serialize_seq(Some(m.nrows()))?;
    for i in 0..m.nrows() {
        seq.serialize_element(&m.row(i).iter().copied().collect::<Vec<f64>>())?;
    }
    seq.end()
}

fn err(step: &str, e: impl std::fmt::Display) -> RobotError {
    RobotError::Pipeline {
        step: step.to_string(),
        reason: e.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// Subcontroller certificates.

/// The two independent checks of one subcontroller's QSR triple $(Q_{c,i}, S_c, 0)$.
#[derive(Debug, Clone, Serialize)]
pub struct SubcontrollerCertificate {
    /// 0-based index.
    pub index: usize,
    /// [`kyp::check_certificate`] proved the synthesis $P_i$ exactly (`Exact`), only with a
    /// perturbation $\eta$ (`Within`: $R = 0$ with $D = 0$ makes $\hat R$ singular, and
    /// $PB = \hat S$ cannot hold exactly in floating point for several inputs), or not at all.
    pub synthesis_acceptance: kyp::Acceptance,
    /// `synthesis_acceptance` is `Exact` or `Within`.
    pub synthesis_p_accepted: bool,
    /// $\lambda_{\min}(P_i)$.
    pub p_min_eig: f64,
    /// $\lambda_{\max}(M(P_i))$ of the KYP matrix as computed (informative).
    pub lmi_max_eig: f64,
    /// Proved upper bound on $\lambda_{\max}(M(P_i))$ (`None`: none could be proved).
    pub lmi_upper_bound: Option<f64>,
    /// The certified $\eta$ of `synthesis_acceptance` (0 when exact, `None` when rejected).
    pub synthesis_eta: Option<f64>,
    /// [`kyp::verify`]'s verdict (`dissipative`, `dissipative_within`, `not_dissipative`,
    /// `inconclusive`).
    pub verify_verdict: String,
    /// $\lambda_{\min}$ of the storage `verify` found, when dissipative.
    pub verify_p_min_eig: Option<f64>,
    /// $\lambda_{\max}(M(P))$ of that storage, when dissipative.
    pub verify_lmi_max_eig: Option<f64>,
}

/// The subcontroller as an LTI system and its supply $(Q_{c,i}, S_c, 0)$.
///
/// # Errors
/// [`RobotError`] when the subcontroller's matrices do not form a state-space system.
pub fn subcontroller_system(
    s: &SynthesizedSubcontroller,
) -> Result<(StateSpace, SupplyRate), RobotError> {
    let step = "subcontroller system";
    let sys = StateSpace::new(
        s.a_c.clone(),
        s.b_c.clone(),
        s.k.clone(),
        DMatrix::zeros(2, 3),
    )
    .map_err(|e| RobotError::Synthesis {
        step: "subcontroller state space",
        subcontroller: s.index,
        reason: e.to_string(),
    })?;
    let supply = SupplyRate::new(s.qc.clone(), s.sc.clone(), DMatrix::zeros(3, 3))
        .map_err(|e| err(step, e))?;
    Ok((sys, supply))
}

/// Check subcontroller `s` with its synthesis $P_i$ and by [`kyp::verify`].
///
/// # Errors
/// [`RobotError`] when the subcontroller system or its supply cannot be built, or the KYP check or
/// `kyp::verify` fails to run.
pub fn certify_subcontroller(
    s: &SynthesizedSubcontroller,
    settings: &KypSettings,
) -> Result<SubcontrollerCertificate, RobotError> {
    let (sys, supply) = subcontroller_system(s)?;
    let kerr = |step: &'static str| {
        move |e: kyp::KypError| RobotError::Synthesis {
            step,
            subcontroller: s.index,
            reason: e.to_string(),
        }
    };
    let check = kyp::check_certificate(&sys, &supply, &s.p)
        .map_err(kerr("KYP check of the synthesis P"))?;
    let verdict = kyp::verify(&sys, &supply, settings).map_err(kerr("KYP verify"))?;
    let (vp, vl) = match &verdict {
        Verdict::Dissipative(c) | Verdict::DissipativeWithin(c) => {
            (Some(c.p_min_eig), Some(c.lmi_max_eig))
        }
        _ => (None, None),
    };
    Ok(SubcontrollerCertificate {
        index: s.index,
        synthesis_acceptance: check.acceptance,
        synthesis_p_accepted: check.acceptance != kyp::Acceptance::Rejected,
        p_min_eig: check.p_min_eig,
        lmi_max_eig: check.lmi_max_eig,
        lmi_upper_bound: check.lmi_upper_bound,
        synthesis_eta: match check.acceptance {
            kyp::Acceptance::Exact => Some(0.0),
            kyp::Acceptance::Within { eta } => Some(eta),
            _ => None,
        },
        verify_verdict: verdict.name().to_string(),
        verify_p_min_eig: vp,
        verify_lmi_max_eig: vl,
    })
}

// ---------------------------------------------------------------------------------------------
// Scheduling matrices.

/// $\Phi_{u,i}(t) = \sum_k s_k(t)\,$`u[k]`, $\Phi_{y,i}(t) = \sum_k s_k(t)\,$`y[k]` for one subcontroller.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSchedule {
    /// $\Phi_{u,i}^{(k)}$, 3×3.
    pub u: [nalgebra::Matrix3<f64>; 3],
    /// $\Phi_{y,i}^{(k)}$, 2×2.
    pub y: [nalgebra::Matrix2<f64>; 3],
}

impl LinearSchedule {
    /// $\Phi_{u,i}$ at signal values `s`.
    pub fn phi_u(&self, s: [f64; 3]) -> nalgebra::Matrix3<f64> {
        self.u[0] * s[0] + self.u[1] * s[1] + self.u[2] * s[2]
    }
    /// $\Phi_{y,i}$ at signal values `s`.
    pub fn phi_y(&self, s: [f64; 3]) -> nalgebra::Matrix2<f64> {
        self.y[0] * s[0] + self.y[1] * s[1] + self.y[2] * s[2]
    }
}

/// $S_c = \tfrac12\hat B^\top$ as a dynamic matrix.
pub fn s_c_dyn() -> DMatrix<f64> {
    super::linearization::to_dmatrix(&(b_hat().transpose() * 0.5))
}

/// The SVD factors printed in the paper: $U = I_2$, $\Sigma_1 = \tfrac12 I_2$, $V$.
pub fn paper_svd_factors() -> SvdFactors {
    use super::linearization::to_dmatrix;
    SvdFactors {
        u: to_dmatrix(&svd_u()),
        sigma1: vec![0.5, 0.5],
        v: to_dmatrix(&svd_v()),
    }
}

fn to3(m: &DMatrix<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::from_column_slice(m.as_slice())
}
fn to2(m: &DMatrix<f64>) -> nalgebra::Matrix2<f64> {
    nalgebra::Matrix2::from_column_slice(m.as_slice())
}

/// The unit-signal matrices of each subcontroller for a configuration, built by
/// [`scheduling::construct`] (matrix variants) or directly (scalar).
///
/// # Errors
/// [`RobotError`] when the general construction rejects the blocks of $\bar Z_i$ at a unit signal.
pub fn linear_schedules(config: ScheduledConfiguration) -> Result<Vec<LinearSchedule>, RobotError> {
    let step = "scheduling matrices (scheduling::construct)";
    let s = s_c_dyn();
    let factors = paper_svd_factors();
    let v = svd_v();
    (0..3)
        .map(|i| {
            let mut u = [nalgebra::Matrix3::zeros(); 3];
            let mut y = [nalgebra::Matrix2::zeros(); 3];
            for k in 0..3 {
                let mut e = [0.0; 3];
                e[k] = 1.0;
                match config {
                    ScheduledConfiguration::Scalar => {
                        if k == i {
                            u[k] = nalgebra::Matrix3::identity();
                            y[k] = nalgebra::Matrix2::identity();
                        }
                    }
                    ScheduledConfiguration::MatrixPaper
                    | ScheduledConfiguration::MatrixPublishedCode => {
                        let z = z_bar_from_signals(i, e)?;
                        let zd = super::linearization::to_dmatrix(&z);
                        let blocks = FreeBlocks {
                            z11: zd.view((0, 0), (2, 2)).into_owned(),
                            z21: zd.view((2, 0), (1, 2)).into_owned(),
                            z22: zd.view((2, 2), (1, 1)).into_owned(),
                            w21: DMatrix::zeros(0, 2),
                            w22: DMatrix::zeros(0, 0),
                        };
                        // The upper-right block of Z̄_i must be zero for the construction; it is by
                        // design (eq. eqn:scheduling_matrices_after_svd).
                        if zd.view((0, 2), (2, 1)).iter().any(|&x| x != 0.0) {
                            return Err(err(
                                step,
                                format!("Z̄_{} has a nonzero upper-right block", i + 1),
                            ));
                        }
                        let (pu, py) = scheduling::construct(&s, &blocks, Some(&factors))
                            .map_err(|e| err(step, e))?;
                        y[k] = to2(&py);
                        u[k] = match config {
                            ScheduledConfiguration::MatrixPaper => to3(&pu),
                            _ => v.transpose() * z * v,
                        };
                    }
                }
            }
            Ok(LinearSchedule { u, y })
        })
        .collect()
}

/// The schedules of the paper's simulation (`robot::schedules`) vs. the construction:
/// largest entrywise difference over the fine grid.
///
/// # Errors
/// [`RobotError`] when the unit-signal matrices or `robot::schedules` cannot be evaluated.
pub fn compare_with_robot_schedules(
    config: ScheduledConfiguration,
    lin: &[LinearSchedule],
) -> Result<f64, RobotError> {
    let variant = match config {
        ScheduledConfiguration::Scalar => return Ok(0.0),
        ScheduledConfiguration::MatrixPaper => MatrixScheduleVariant::Paper,
        ScheduledConfiguration::MatrixPublishedCode => MatrixScheduleVariant::PublishedCode,
    };
    let mut worst = 0.0_f64;
    for j in 0..COMMUTATION_GRID_POINTS {
        let t = SCHEDULE_HORIZON * j as f64 / (COMMUTATION_GRID_POINTS - 1) as f64;
        let s = super::trajectory::scheduling_signals(t);
        for (i, l) in lin.iter().enumerate() {
            let du = (l.phi_u(s) - super::schedules::matrix_phi_u(i, t, variant)?)
                .abs()
                .max();
            let dy = (l.phi_y(s) - super::schedules::matrix_phi_y(i, t)?)
                .abs()
                .max();
            worst = worst.max(du).max(dy);
        }
    }
    Ok(worst)
}

/// Pseudo-commutation residuals of one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct CommutationReport {
    /// $\max_{i,t}\|\Phi_{y,i}^\top S_c - S_c\Phi_{u,i}\|_F$ over the fine grid ([`scheduling::pseudo_commutes`]).
    pub grid_max_residual: f64,
    /// The largest tolerance of [`scheduling::pseudo_commutes`] on the grid.
    pub grid_tolerance: f64,
    /// Every grid point passed.
    pub grid_holds: bool,
    /// $\max_{i,k}\|D_i^{(k)}\|_F$ at the unit signals: zero iff $D_i \equiv 0$ (linearity).
    pub exact_max_residual: f64,
    /// The exact decision (linearity argument, tolerance of [`scheduling::pseudo_commutes`]).
    pub exact_holds: bool,
    /// `robot::schedules::pseudo_commutes` for every subcontroller (matrix variants only).
    pub robot_schedules_agree: Option<bool>,
    /// Largest entrywise difference between the construction and `robot::schedules`.
    pub max_difference_from_robot_schedules: f64,
}

/// Residuals of a configuration's schedules.
///
/// # Errors
/// [`RobotError`] when a pseudo-commutation test cannot be evaluated (shapes, schedules).
pub fn commutation_report(
    config: ScheduledConfiguration,
    lin: &[LinearSchedule],
) -> Result<CommutationReport, RobotError> {
    let step = "pseudo-commutation";
    let s = s_c_dyn();
    let d = |m: &nalgebra::Matrix3<f64>| super::linearization::to_dmatrix(m);
    let d2 = |m: &nalgebra::Matrix2<f64>| super::linearization::to_dmatrix(m);
    let (mut gmax, mut gtol, mut gholds) = (0.0_f64, 0.0_f64, true);
    for j in 0..COMMUTATION_GRID_POINTS {
        let t = SCHEDULE_HORIZON * j as f64 / (COMMUTATION_GRID_POINTS - 1) as f64;
        let sig = super::trajectory::scheduling_signals(t);
        for l in lin {
            let pc = scheduling::pseudo_commutes(&d(&l.phi_u(sig)), &d2(&l.phi_y(sig)), &s)
                .map_err(|e| err(step, e))?;
            gmax = gmax.max(pc.residual);
            gtol = gtol.max(pc.tolerance);
            gholds &= pc.holds;
        }
    }
    let (mut emax, mut eholds) = (0.0_f64, true);
    for l in lin {
        for k in 0..3 {
            let pc = scheduling::pseudo_commutes(&d(&l.u[k]), &d2(&l.y[k]), &s)
                .map_err(|e| err(step, e))?;
            emax = emax.max(pc.residual);
            eholds &= pc.holds;
        }
    }
    let robot = match config {
        ScheduledConfiguration::Scalar => None,
        ScheduledConfiguration::MatrixPaper => Some(
            (0..3)
                .map(|i| super::schedules::pseudo_commutes(i, MatrixScheduleVariant::Paper))
                .collect::<Result<Vec<_>, _>>()?
                .iter()
                .all(|&b| b)
                == eholds,
        ),
        ScheduledConfiguration::MatrixPublishedCode => Some(
            (0..3)
                .map(|i| super::schedules::pseudo_commutes(i, MatrixScheduleVariant::PublishedCode))
                .collect::<Result<Vec<_>, _>>()?
                .iter()
                .all(|&b| b)
                == eholds,
        ),
    };
    Ok(CommutationReport {
        grid_max_residual: gmax,
        grid_tolerance: gtol,
        grid_holds: gholds,
        exact_max_residual: emax,
        exact_holds: eholds,
        robot_schedules_agree: robot,
        max_difference_from_robot_schedules: compare_with_robot_schedules(config, lin)?,
    })
}

/// Coefficients of $s_k$ on $[t_j, t_{j+1}]$ in powers of $\tau = t - t_j$ (degree ≤ 4).
fn signal_coefficients(signal: SchedulingSignal, t_start: f64, t_end: f64) -> [f64; 5] {
    let mid = 0.5 * (t_start + t_end);
    let pieces = signal.pieces();
    let piece = pieces
        .iter()
        .find(|p| p.start <= mid && mid < p.end)
        .copied()
        .unwrap_or(pieces[pieces.len() - 1]);
    // a + b((τ + d)/w)^4, d = t_j − c: binomial expansion.
    let d = t_start - piece.center;
    let g = piece.gain / piece.width.powi(4);
    let binom = [1.0, 4.0, 6.0, 4.0, 1.0];
    let mut c = [0.0; 5];
    for (j, cj) in c.iter_mut().enumerate() {
        *cj = g * binom[j] * d.powi(4 - j as i32);
    }
    c[0] += piece.offset;
    c
}

/// $\Phi_{u,i}$ and $\Phi_{y,i}$ as exact piecewise-quartic [`PolySchedule`]s on [`SCHEDULE_BREAKS`].
///
/// # Errors
/// [`RobotError`] when the polynomial schedules cannot be built on the break points.
pub fn polynomial_schedules(l: &LinearSchedule) -> Result<(Schedule, Schedule), RobotError> {
    let step = "polynomial schedules";
    let mut pu = Vec::new();
    let mut py = Vec::new();
    for w in SCHEDULE_BREAKS.windows(2) {
        let coeffs: Vec<[f64; 5]> = SchedulingSignal::ALL
            .iter()
            .map(|&s| signal_coefficients(s, w[0], w[1]))
            .collect();
        let mut cu = Vec::with_capacity(5);
        let mut cy = Vec::with_capacity(5);
        for j in 0..5 {
            let sj = [coeffs[0][j], coeffs[1][j], coeffs[2][j]];
            cu.push(super::linearization::to_dmatrix(&l.phi_u(sj)));
            cy.push(super::linearization::to_dmatrix(&l.phi_y(sj)));
        }
        pu.push(cu);
        py.push(cy);
    }
    let u = PolySchedule::new(SCHEDULE_BREAKS.to_vec(), pu).map_err(|e| err(step, e))?;
    let y = PolySchedule::new(SCHEDULE_BREAKS.to_vec(), py).map_err(|e| err(step, e))?;
    Ok((Schedule::Polynomial(u), Schedule::Polynomial(y)))
}

// ---------------------------------------------------------------------------------------------
// Theorem 2 and stability.

/// One hypothesis, serializable.
#[derive(Debug, Clone, Serialize)]
pub struct HypothesisReport {
    /// Name.
    pub name: String,
    /// 0-based subsystem, if any.
    pub subsystem: Option<usize>,
    /// Verdict.
    pub holds: bool,
    /// Decided for all $t$.
    pub exact: bool,
    /// Numbers.
    pub detail: String,
}

/// Theorem 2 for one scheduled configuration.
#[derive(Debug, Clone, Serialize)]
pub struct Theorem2Report {
    /// The configuration.
    pub configuration: Configuration,
    /// All hypotheses hold.
    pub applies: bool,
    /// The failing hypotheses.
    pub failed: Vec<String>,
    /// All hypotheses.
    pub hypotheses: Vec<HypothesisReport>,
    /// $\varepsilon_i = -\lambda_{\max}(Q_{c,i})$ (clipped at 0).
    pub epsilons: Vec<f64>,
    /// $\varepsilon_{\min}$.
    pub epsilon_min: f64,
    /// Certified upper bound on $\bar\sigma_\Psi$.
    pub sigma_bar_psi: f64,
    /// $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$.
    pub epsilon: f64,
    /// $\delta$ of Lemma 3.
    pub delta: f64,
    /// $Q = -\varepsilon I$ (2×2), the formula's value (also when the theorem does not apply).
    #[serde(serialize_with = "ser_rows")]
    pub q: DMatrix<f64>,
    /// $S = S_c$ (2×3).
    #[serde(serialize_with = "ser_rows")]
    pub s: DMatrix<f64>,
    /// $R = \delta I$ (3×3).
    #[serde(serialize_with = "ser_rows")]
    pub r: DMatrix<f64>,
}

impl Theorem2Report {
    /// The supply $(Q, S, R)$ of the formula.
    ///
    /// # Errors
    /// [`RobotError::Pipeline`] when $(Q, S, R)$ is not a valid supply (shapes, symmetry,
    /// finiteness).
    pub fn supply(&self) -> Result<SupplyRate, RobotError> {
        SupplyRate::new(self.q.clone(), self.s.clone(), self.r.clone())
            .map_err(|e| err("Theorem 2 supply", e))
    }
}

/// Theorem 2 for subcontrollers `synth` scheduled by `lin`.
///
/// # Errors
/// [`RobotError`] when the schedules or supplies cannot be built or Theorem 2 fails to evaluate.
pub fn theorem2_report(
    config: ScheduledConfiguration,
    synth: &[SynthesizedSubcontroller],
    lin: &[LinearSchedule],
    settings: &TheoremSettings,
) -> Result<Theorem2Report, RobotError> {
    let step = "Theorem 2";
    let mut subs = Vec::with_capacity(synth.len());
    for (s, l) in synth.iter().zip(lin) {
        let (phi_u, phi_y) = polynomial_schedules(l)?;
        let supply = SupplyRate::new(s.qc.clone(), s.sc.clone(), DMatrix::zeros(3, 3))
            .map_err(|e| err(step, e))?;
        subs.push(ScheduledSubsystem {
            supply,
            phi_u,
            phi_y,
        });
    }
    let t2 = theorems::theorem2(&subs, settings).map_err(|e| err(step, e))?;
    let hypotheses = t2
        .hypotheses
        .iter()
        .map(|h| HypothesisReport {
            name: h.hypothesis.name().to_string(),
            subsystem: h.hypothesis.subsystem(),
            holds: h.holds,
            exact: h.exact,
            detail: h.hypothesis.detail(),
        })
        .collect();
    let delta = t2.lemma3.delta;
    Ok(Theorem2Report {
        configuration: config.into(),
        applies: t2.applies,
        failed: t2.failed.iter().map(ToString::to_string).collect(),
        hypotheses,
        epsilons: t2.lemma2.epsilons.clone(),
        epsilon_min: t2.lemma2.epsilon_min,
        sigma_bar_psi: t2.lemma2.sigma_bar_psi.value,
        epsilon: t2.lemma2.epsilon,
        delta,
        q: DMatrix::identity(2, 2) * -t2.lemma2.epsilon,
        s: t2.s.clone(),
        r: DMatrix::identity(3, 3) * delta,
    })
}
