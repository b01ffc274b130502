//! What [`super::verify`] answers: typed verdicts, certificates and witnesses.
//!
//! * [`Verdict::Dissipative`]: a proof, in floating point, that the system is dissipative with
//!   the supply **exactly as given**: $P \succ 0$ and $M(P) \preceq 0$ are established by
//!   shifted Cholesky factorizations with rigorous rounding bounds ([`super::proof`]), including
//!   the error of forming $M(P)$ from the data.
//! * [`Verdict::DissipativeWithin`]: $P \succ 0$ is proved and $M(P) \preceq \eta I$ is proved
//!   for the reported $\eta > 0$, which certifies the perturbed inequality
//!   $\dot V \le w(u, y) + \eta(|x|^2 + |u|^2)$ — and nothing about the supply alone. This is
//!   what floating point can show for lossless directions (an LC network, $s/(s^2+1)$) or a
//!   singular $\hat R$ with several inputs.
//! * [`Verdict::NotDissipative`]: a [`Witness`] anyone can re-check without a solver.
//! * [`Verdict::Inconclusive`]: an [`InconclusiveReason`].

use nalgebra::DMatrix;
use serde::Serialize;

use crate::lmi::SolveStatus;

/// A storage $V(x) = x^\top P x$ with what was proved about it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Certificate {
    /// The floating-point $\tilde P = \tilde P^\top$. When `correction` > 0 the proved storage
    /// is $\tilde P + \Delta$ for a symmetric $\Delta$ with $\|\Delta\|_2 \le$ `correction`.
    pub p: DMatrix<f64>,
    /// $\mathrm{fl}(M(\tilde P))$, the KYP matrix of Lemma `eqn:QSR_LMI_Lemma` as computed.
    pub lmi: DMatrix<f64>,
    /// $\lambda_{\min}(\tilde P)$ as computed by an eigenvalue routine (informative).
    pub p_min_eig: f64,
    /// $\lambda_{\max}(\mathrm{fl}(M(\tilde P)))$ as computed (informative).
    pub lmi_max_eig: f64,
    /// Proved: $\lambda_{\min}(P) \ge$ `p_lower_bound` $> 0$.
    pub p_lower_bound: f64,
    /// Proved: $\lambda_{\max}(M(P)) \le$ `lmi_upper_bound` (≤ 0 for an exact certificate; equal
    /// to `eta` for [`Verdict::DissipativeWithin`]).
    pub lmi_upper_bound: f64,
    /// Rigorous bound on $\|\mathrm{fl}(M(\tilde P)) - M(\tilde P)\|_2$.
    pub formation_error: f64,
    /// Bound on the correction $\|\Delta\|_2$ of the singular case $D = 0$, $R = 0$ (0 otherwise).
    pub correction: f64,
    /// The perturbation $\eta$ certified: 0 for an exact certificate.
    pub eta: f64,
}

/// Evidence of non-dissipativity that needs no solver to re-check.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Witness {
    /// $v^*\Pi(\omega)v < 0$ ($\omega = \infty$ is encoded as `null` in JSON; there $\Pi = \hat R$),
    /// proved in floating point for the exact data ([`super::witness_proof`]): with
    /// $x = (j\omega I - A)^{-1}Bv$, $[x; v]^*M(P)[x; v] = -v^*\Pi(\omega)v > 0$ for every symmetric $P$.
    Frequency {
        omega: f64,
        /// $\lambda_{\min}(\Pi(\omega))$ as computed (informative).
        eigenvalue: f64,
        /// Real and imaginary parts of the unit vector $v$ (the floating-point numbers the
        /// proof is for).
        direction_re: Vec<f64>,
        direction_im: Vec<f64>,
        /// The size of the terms of $\Pi(\omega)$, $|Q|g^2 + 2|S|g + |R|$ with $g = \max|G_{ij}|$
        /// (informative: what `eigenvalue` is small or large against).
        scale: f64,
        /// Proved: $v^*\Pi(\omega)v \le$ `value_bound` $< 0$.
        value_bound: f64,
    },
    /// $Z \succeq 0$ with $A Z_{11} + Z_{11}A^\top + BZ_{12}^\top + Z_{12}B^\top \succeq 0$ and
    /// $\langle Z, M_0\rangle > 0$, $M_0 = M(0)$: then $\langle Z, -M(P)\rangle < 0$ for every
    /// $P \succeq 0$, so no $P \succeq 0$ makes $M(P) \preceq 0$.
    Dual {
        z: DMatrix<f64>,
        inner_product: f64,
        z_min_eig: f64,
        gradient_min_eig: f64,
    },
}

/// Why [`super::verify`] could neither prove nor refute.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum InconclusiveReason {
    /// The best storage found could not be proved positive definite.
    StorageNotPositive {
        /// The proved lower bound on $\lambda_{\min}(P)$ (`None`: no factorization completed).
        p_lower_bound: Option<f64>,
    },
    /// The best storage found leaves $M(P) \preceq \eta I$ unproved for every $\eta$ up to the
    /// reporting limit ([`crate::tolerance::CERTIFICATE_RTOL`] relative to `magnitude`).
    LmiNotProved {
        /// The proved upper bound on $\lambda_{\max}(M(P))$ (`None`: none could be proved).
        lmi_upper_bound: Option<f64>,
        /// Largest entry of $|M(P)|$, the size of what was computed.
        magnitude: f64,
    },
    /// The solver reports the LMI infeasible, but no checkable witness was found.
    InfeasibleWithoutWitness,
    /// The SDP solver stopped without a usable point.
    SolverStopped { status: SolveStatus },
    /// The Riccati route gave no exact certificate and the system is larger than the SDP
    /// fallback is run for ([`super::KypSettings::sdp_max_states`]).
    TooLargeForSdp { states: usize, limit: usize },
}

impl std::fmt::Display for InconclusiveReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::StorageNotPositive { p_lower_bound: Some(b) } => write!(f, "the best storage found is not provably positive definite (proved λ_min(P) ≥ {b:e}); no witness of non-dissipativity either: the supply may be on the boundary within floating point, or admit only storages that are not positive definite (which no frequency witness refutes)"),
            Self::StorageNotPositive { p_lower_bound: None } => write!(f, "the best storage found is not provably positive definite; no witness of non-dissipativity either"),
            Self::LmiNotProved { lmi_upper_bound: Some(b), magnitude } => write!(f, "the best storage found proves only λ_max(M(P)) ≤ {b:e} (|M| up to {magnitude:e}); no witness of non-dissipativity either: the supply may be on the boundary within floating point"),
            Self::LmiNotProved { lmi_upper_bound: None, .. } => write!(f, "no bound on λ_max(M(P)) could be proved for the best storage found; no witness of non-dissipativity either"),
            Self::InfeasibleWithoutWitness => write!(f, "the solver reports the LMI infeasible but no checkable witness was found (boundary case)"),
            Self::SolverStopped { status } => write!(f, "the SDP solver stopped with status {status:?}"),
            Self::TooLargeForSdp { states, limit } => write!(f, "no Riccati storage could be proved and the SDP fallback is limited to {limit} states (the system has {states}; raise KypSettings::sdp_max_states to run it)"),
        }
    }
}

/// The answer of [`super::verify`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Verdict {
    /// Proved for the supply exactly as given (`certificate.eta == 0`).
    Dissipative(Certificate),
    /// Proved only with the perturbation $\eta(|x|^2 + |u|^2)$ added to the supply
    /// (`certificate.eta > 0`).
    DissipativeWithin(Certificate),
    NotDissipative(Witness),
    Inconclusive {
        reason: InconclusiveReason,
        p_min_eig: Option<f64>,
        lmi_max_eig: Option<f64>,
    },
}

impl Verdict {
    /// The certificate, when proved dissipative for the supply exactly as given.
    pub fn certificate(&self) -> Option<&Certificate> {
        match self {
            Verdict::Dissipative(c) => Some(c),
            _ => None,
        }
    }
    /// The certificate of a `dissipative_within` answer.
    pub fn certificate_within(&self) -> Option<&Certificate> {
        match self {
            Verdict::DissipativeWithin(c) => Some(c),
            _ => None,
        }
    }
    /// Short name: `dissipative`, `dissipative_within`, `not_dissipative`, `inconclusive`.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Dissipative(_) => "dissipative",
            Verdict::DissipativeWithin(_) => "dissipative_within",
            Verdict::NotDissipative(_) => "not_dissipative",
            Verdict::Inconclusive { .. } => "inconclusive",
        }
    }
}

/// What the solver-free check of a candidate $P$ established.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Acceptance {
    /// $P \succ 0$ and $M(P) \preceq 0$ proved (possibly for $\tilde P + \Delta$, see
    /// [`Certificate::correction`]).
    Exact,
    /// $P \succ 0$ and $M(P) \preceq \eta I$ proved, $\eta > 0$.
    Within { eta: f64 },
    /// Neither.
    Rejected,
}

/// Result of checking a candidate $P$ without any solver ([`super::check_certificate`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertificateCheck {
    /// Estimates by eigenvalue routines (informative, not part of the proof).
    pub p_min_eig: f64,
    pub lmi_max_eig: f64,
    /// Proved lower bound on $\lambda_{\min}(P)$ (`None`: no factorization completed).
    pub p_lower_bound: Option<f64>,
    /// Proved upper bound on $\lambda_{\max}(M(P))$.
    pub lmi_upper_bound: Option<f64>,
    /// Rigorous bound on the error of forming $M(P)$.
    pub formation_error: f64,
    /// Largest entry of $|M(P)|$: what the reporting limit of `Within` is relative to.
    pub lmi_scale: f64,
    /// $\|\Delta\|_2$ bound of the singular-case correction (0 when not used).
    pub correction: f64,
    pub acceptance: Acceptance,
    /// `acceptance == Exact`.
    pub accepted: bool,
}
