//! QSR-dissipative subcontroller synthesis of Section VI-C
//! (`subsec:QSR-Dissipative_Control_Synthesis`, SDP `eqn:SDP_with_R_eq_0`).
//!
//! For each linearization point $\bar q_i$ with LQR design $(A_i, B_i, C_i, K_i)$
//! ([`super::linearization`]), $\hat A_i = A_i - B_iK_i$, $S_c = \tfrac12\hat B^\top$,
//! $R_c = 0$ and $F_i = \hat S_i = K_i^\top S_c$ (eq. `eqn:SDP_change_of_variables`), find
//! $P_i = P_i^\top$ and $Q_{c,i} = Q_{c,i}^\top$ with
//! $$P_i \succeq 10^{-6} I,\qquad Q_{c,i} \preceq \pm 10^{-6} I,\qquad
//! P_i\hat A_i + \hat A_i^\top P_i - F_iC_i - C_i^\top F_i^\top - K_i^\top Q_{c,i}K_i \preceq 0,$$
//! zero objective; then $B_{c,i} = P_i^{-1}F_i$ and the subcontroller is
//! $\dot x_i = (\hat A_i - B_{c,i}C_i)x_i + B_{c,i}v_i$, output $K_ix_i$.
//!
//! **Why this is a QSR certificate.** For $(A, B, C, 0) = (\hat A_i - B_{c,i}C_i, B_{c,i}, K_i, 0)$
//! and supply $(Q_{c,i}, S_c, 0)$ the KYP matrix of `eqn:QSR_LMI_Lemma` is
//! $\begin{bmatrix}PA + A^\top P - K^\top Q_cK & PB_c - K^\top S_c\\ \cdot & 0\end{bmatrix}$;
//! $PB_c = F = K^\top S_c$ kills the off-diagonal block and the (1,1) block is the LMI above.
//! [`super::certificates`] re-checks this without the solver.
//!
//! **The $Q_c$ bound.** The paper asks for $Q_{c,i} \in \mathbb S^2_{--}$. The published code
//! imposes $Q_{c,i} \preceq +10^{-6}I$ (facts file), which does *not* force $Q_{c,i} \prec 0$:
//! [`QcBound::Published`] reproduces it and the result reports $\operatorname{eig}(Q_{c,i})$ and
//! whether $Q_{c,i} \prec 0$ actually holds. [`QcBound::Paper`] is the paper's reading,
//! $Q_{c,i} \preceq -10^{-6}I$.
//!
//! **Which solution.** The SDP has a zero objective and an unbounded feasible set (for any
//! fixed $Q_c$, a large Lyapunov $P$ dominates the fixed indefinite term), so "the" solution
//! is whatever point the solver stops at. The published numbers came from MOSEK's point; this
//! project takes **Clarabel's point for the published zero-objective problem**, solved through
//! [`crate::lmi`] with its default settings, and nothing is tuned to move it towards Table III.
//! Reason: any other choice (an objective such as $\min\operatorname{tr}P$, or a maximal margin)
//! would be a *different* problem from the published one, and matching Table III by choosing
//! among feasible points would make the comparison circular. The consequence, documented in
//! the facts file, is that the RMS values of Table III move by a few percent.

use nalgebra::{DMatrix, Matrix2x3};
use serde::Serialize;

use super::closed_loop::Subcontroller;
use super::linearization::{to_dmatrix, LqrDesign};
use super::manipulator::b_hat;
use super::RobotError;
use crate::linalg::{lambda_max, lambda_min, sym_eig, symmetrize};
use crate::lmi::{AffExpr, LmiSettings, Problem, SolveStatus};

/// Lower bound on $P_i$: $P_i \succeq$ `P_MIN` $I$ (facts file).
pub const P_MIN: f64 = 1e-6;
/// Magnitude of the bound on $Q_{c,i}$: $Q_{c,i} \preceq \pm$`QC_BOUND` $I$.
pub const QC_BOUND: f64 = 1e-6;

/// The bound imposed on $Q_{c,i}$ in the synthesis SDP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum QcBound {
    /// $Q_{c,i} \preceq +10^{-6}I$, as the published code has it (does not force $Q_c \prec 0$).
    #[default]
    Published,
    /// $Q_{c,i} \preceq -10^{-6}I$: the paper's requirement $Q_{c,i} \in \mathbb S^2_{--}$.
    Paper,
}

impl QcBound {
    /// The signed bound $b$ in $Q_{c,i} \preceq bI$.
    pub fn value(self) -> f64 {
        match self {
            QcBound::Published => QC_BOUND,
            QcBound::Paper => -QC_BOUND,
        }
    }
}

/// $S_c = \tfrac12\hat B^\top$ (2×3).
pub fn s_c() -> Matrix2x3<f64> {
    b_hat().transpose() * 0.5
}

/// One synthesized subcontroller with everything the certificates need.
#[derive(Debug, Clone, Serialize)]
pub struct SynthesizedSubcontroller {
    /// 0-based index $i - 1$.
    pub index: usize,
    /// $P_i$ (6×6).
    pub p: DMatrix<f64>,
    /// $Q_{c,i}$ (2×2).
    pub qc: DMatrix<f64>,
    /// $S_c$ (2×3).
    pub sc: DMatrix<f64>,
    /// $F_i = K_i^\top S_c$ (6×3).
    pub f: DMatrix<f64>,
    /// $B_{c,i} = P_i^{-1}F_i$ (6×3).
    pub b_c: DMatrix<f64>,
    /// $\hat A_i - B_{c,i}C_i$ (6×6).
    pub a_c: DMatrix<f64>,
    /// $K_i$ (2×6).
    pub k: DMatrix<f64>,
    /// Eigenvalues of $Q_{c,i}$, increasing.
    pub qc_eigenvalues: Vec<f64>,
    /// $Q_{c,i} \prec 0$ (largest eigenvalue below zero), as the paper requires.
    pub qc_negative_definite: bool,
    /// $\lambda_{\min}(P_i)$.
    pub p_min_eig: f64,
    /// $\lambda_{\max}$ of the synthesis LMI at the solver's point.
    pub lmi_max_eig: f64,
    /// The bound used.
    pub qc_bound: QcBound,
    /// Clarabel's status.
    pub status: SolveStatus,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl SynthesizedSubcontroller {
    /// The simulation's view of it.
    ///
    /// # Errors
    /// As [`crate::robot::closed_loop::Subcontroller::new`].
    pub fn subcontroller(&self) -> Result<Subcontroller, RobotError> {
        Subcontroller::new(&self.a_c, &self.b_c, &self.k)
    }
}

fn lmi_err(i: usize, step: &'static str) -> impl Fn(crate::lmi::LmiError) -> RobotError {
    move |e| RobotError::Synthesis {
        step,
        subcontroller: i,
        reason: e.to_string(),
    }
}

/// The synthesis LMI's left-hand side at given $P$, $Q_c$ (for re-checking the solver's point).
pub fn synthesis_lmi(design: &LqrDesign, p: &DMatrix<f64>, qc: &DMatrix<f64>) -> DMatrix<f64> {
    let a_hat = to_dmatrix(&design.a_hat());
    let k = to_dmatrix(&design.k);
    let c = to_dmatrix(&design.model.c);
    let f = k.transpose() * to_dmatrix(&s_c());
    let m = p * &a_hat + a_hat.transpose() * p
        - &f * &c
        - c.transpose() * f.transpose()
        - k.transpose() * qc * &k;
    symmetrize(&m)
}

/// The step named in the synthesis SDP's errors.
const SYNTHESIS_STEP: &str = "synthesis SDP eqn:SDP_with_R_eq_0";

/// $P$ and $Q_c$ of a solved synthesis SDP (symmetrized), or the error naming why there is
/// no usable solution: the solver's status, or a non-finite entry.
fn solved_values(
    sol: &crate::lmi::LmiSolution,
    p: &crate::lmi::SymVar,
    qc: &crate::lmi::SymVar,
    index: usize,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RobotError> {
    if !sol.status.has_solution() {
        let what = if sol.status.is_infeasible() {
            "the solver reports the SDP infeasible"
        } else {
            "the solver did not reach a solution"
        };
        return Err(RobotError::Synthesis {
            step: SYNTHESIS_STEP,
            subcontroller: index,
            reason: format!("{what} (status {:?})", sol.status),
        });
    }
    let p_val = symmetrize(&sol.sym(p));
    let qc_val = symmetrize(&sol.sym(qc));
    if !crate::linalg::all_finite(&p_val) || !crate::linalg::all_finite(&qc_val) {
        return Err(RobotError::Synthesis {
            step: SYNTHESIS_STEP,
            subcontroller: index,
            reason: "non-finite solution".into(),
        });
    }
    Ok((p_val, qc_val))
}

/// Solve the SDP of `eqn:SDP_with_R_eq_0` for design `design` (subcontroller `index`, 0-based).
///
/// # Errors
/// [`RobotError::Synthesis`] when the SDP cannot be built or solved.
pub fn synthesize(
    design: &LqrDesign,
    index: usize,
    bound: QcBound,
    settings: &LmiSettings,
) -> Result<SynthesizedSubcontroller, RobotError> {
    let a_hat = to_dmatrix(&design.a_hat());
    let k = to_dmatrix(&design.k);
    let c = to_dmatrix(&design.model.c);
    let sc = to_dmatrix(&s_c());
    let f = k.transpose() * &sc;
    let err = lmi_err(index, SYNTHESIS_STEP);

    let mut prob = Problem::new();
    let p = prob.symmetric(6);
    let qc = prob.symmetric(2);
    let pe = p.expr();
    // P Â + Âᵀ P − (F C + Cᵀ Fᵀ) − Kᵀ Q_c K ⪯ 0.
    let fixed = &f * &c;
    let fixed = &fixed + fixed.transpose();
    let lmi = pe
        .rmul(&a_hat)
        .and_then(|e| e.he())
        .and_then(|e| e.add_constant(&(-fixed)))
        .and_then(|e| e.sub(&qc.expr().lmul(&k.transpose())?.rmul(&k)?))
        .map_err(&err)?;
    prob.psd("P ⪰ 1e-6 I", pe, P_MIN).map_err(&err)?;
    // Q_c ⪯ bI  ⟺  bI − Q_c ⪰ 0.
    let qc_slack = AffExpr::constant(DMatrix::identity(2, 2) * bound.value())
        .sub(&qc.expr())
        .map_err(&err)?;
    prob.psd("Q_c ⪯ bI", qc_slack, 0.0).map_err(&err)?;
    prob.nsd("P Â + Âᵀ P − F C − Cᵀ Fᵀ − Kᵀ Q_c K ⪯ 0", lmi, 0.0)
        .map_err(&err)?;
    // Zero objective: a feasibility problem, as published.
    let sol = prob.solve(settings).map_err(&err)?;
    let (p_val, qc_val) = solved_values(&sol, &p, &qc, index)?;
    let chol = p_val
        .clone()
        .cholesky()
        .ok_or_else(|| RobotError::Synthesis {
            step: "B_c = P⁻¹F (Cholesky of P)",
            subcontroller: index,
            reason: format!(
                "P is not positive definite (λ_min = {:e})",
                lambda_min(&p_val)
            ),
        })?;
    let b_c = chol.solve(&f);
    let a_c = &a_hat - &b_c * &c;
    let (mut qc_eigenvalues, _) = sym_eig(&qc_val);
    qc_eigenvalues.sort_by(f64::total_cmp);
    let qc_max = qc_eigenvalues.last().copied().unwrap_or(f64::NAN);
    Ok(SynthesizedSubcontroller {
        index,
        lmi_max_eig: lambda_max(&synthesis_lmi(design, &p_val, &qc_val)),
        p_min_eig: lambda_min(&p_val),
        p: p_val,
        qc: qc_val,
        sc,
        f,
        b_c,
        a_c,
        k,
        qc_negative_definite: qc_max < 0.0,
        qc_eigenvalues,
        qc_bound: bound,
        status: sol.status,
        iterations: sol.iterations,
    })
}

/// The three subcontrollers of the paper, in order.
///
/// # Errors
/// As [`synthesize`], for the first subcontroller that fails.
pub fn synthesize_all(
    designs: &[LqrDesign],
    bound: QcBound,
    settings: &LmiSettings,
) -> Result<Vec<SynthesizedSubcontroller>, RobotError> {
    designs
        .iter()
        .enumerate()
        .map(|(i, d)| synthesize(d, i, bound, settings))
        .collect()
}
