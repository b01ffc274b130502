//! KYP certificates of QSR-dissipativity for LTI systems (appendix Lemma `eqn:QSR_LMI_Lemma`).
//!
//! **Statement.** $(A, B, C, D)$ is QSR-dissipative with $(Q, S, R)$ and storage
//! $V(x) = x^\top P x$ iff there is $P = P^\top \succ 0$ with $M(P) \preceq 0$, where $M$ is the
//! matrix of [`kyp_matrix`]. *Proof outline (sufficiency):* $\tfrac{d}{dt}V - w(u, y) =
//! [x; u]^\top M(P) [x; u] \le 0$; integrate over $[0, T]$.
//!
//! [`verify`] answers the question with data, never with a bare boolean ([`verdict`]):
//! * [`Verdict::Dissipative`]: a [`Certificate`] whose $P$ passed [`check_certificate`], a
//!   rigorous floating-point proof ([`proof`]: shifted Cholesky with a-priori rounding bounds,
//!   including the error of forming $M(P)$) that $P \succ 0$ and $M(P) \preceq 0$ for the
//!   supply exactly as given;
//! * [`Verdict::DissipativeWithin`]: only $M(P) \preceq \eta I$ could be proved, for the
//!   reported $\eta > 0$ (lossless directions): a statement about the perturbed supply;
//! * [`Verdict::NotDissipative`]: a [`Witness`] anyone can re-check without a solver: a
//!   frequency where the Popov matrix has a negative eigenvalue ([`popov_matrix`]), or a
//!   Farkas certificate $Z \succeq 0$ of the dual of the LMI;
//! * [`Verdict::Inconclusive`]: the [`InconclusiveReason`].
//!
//! **Singular case** (strictly proper systems with $R = 0$: passive, OSP): see [`lmi`] — the
//! equality $(PB - \hat S)W = 0$ is imposed exactly and the margin only on the reduced LMI.
//!
//! **Best indices** ([`indices`]) come as certified brackets: one side from an LMI certificate,
//! the other from the frequency response (or the Hamiltonian $\mathcal{H}_\infty$ norm, [`hinf`]).

mod exact;
mod golden;
mod hessenberg;
pub mod hinf;
pub mod indices;
pub(crate) mod levelset;
pub mod lmi;
pub(crate) mod pencil;
pub mod popov;
mod primal;
pub(crate) mod proof;
pub(crate) mod riccati;
pub(crate) mod state_scaling;
pub mod verdict;
pub(crate) mod witness_proof;

use primal::primal_rest;
pub(crate) use primal::{primal_certificate, PrimalAttempt};

use nalgebra::DMatrix;
use serde::Serialize;

use crate::linalg::{lambda_max, lambda_min, max_abs, sym_eig};
use crate::lmi::{AffExpr, LmiError, LmiSettings, Problem};
use crate::lti::{LtiError, StateSpace};
use crate::supply::{SupplyError, SupplyRate};
use crate::tolerance::{scaled, CERTIFICATE_RTOL, WITNESS_RTOL};

pub use self::lmi::kyp_matrix;
pub use self::popov::popov_matrix;
pub use self::verdict::{
    Acceptance, Certificate, CertificateCheck, InconclusiveReason, Verdict, Witness,
};

/// Errors of the KYP layer: bad input, or a solver that failed in a way the verdict cannot carry.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum KypError {
    #[error("system: {0}")]
    System(#[from] LtiError),
    #[error("supply: {0}")]
    Supply(#[from] SupplyError),
    #[error("LMI: {0}")]
    Lmi(#[from] LmiError),
    /// The supply does not fit the system.
    #[error("supply is for n_u = {supply_nu}, n_y = {supply_ny} but the system has n_u = {system_nu}, n_y = {system_ny}")]
    Dimension {
        supply_nu: usize,
        supply_ny: usize,
        system_nu: usize,
        system_ny: usize,
    },
    /// An index that needs $A$ Hurwitz.
    #[error("A is not Hurwitz (spectral abscissa {spectral_abscissa:e}): the index is infinite")]
    NotStable { spectral_abscissa: f64 },
    /// A parameter of an index is out of range.
    #[error("{name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    /// A numerical step failed.
    #[error("{step}: {reason}")]
    Numerical { step: &'static str, reason: String },
}

/// Settings of [`verify`] and the index computations.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct KypSettings {
    /// Clarabel settings of the optimisation behind an index (the optimum's accuracy sets the
    /// width of the bracket).
    pub lmi: LmiSettings,
    /// Clarabel settings of [`verify`]'s SDPs. Looser by default: acceptance rests on the
    /// solver-free check, so the solver only has to land inside the feasible set.
    pub verify_lmi: LmiSettings,
    /// Number of logarithmically spaced frequencies in the Popov scan (plus 0, the poles and ∞).
    pub frequency_points: usize,
    /// Try Riccati storages ([`riccati`], $O(n^3)$) before the SDP.
    pub riccati: bool,
    /// Largest state dimension for which the SDP (whose cost grows like $n^6$) is solved when
    /// the Riccati route did not give an exact certificate; beyond it the answer is
    /// [`InconclusiveReason::TooLargeForSdp`].
    pub sdp_max_states: usize,
}

/// Default of [`KypSettings::sdp_max_states`] (a 40-state SDP takes tens of seconds).
pub const SDP_MAX_STATES: usize = 40;

/// Gap and feasibility tolerance of [`verify`]'s SDPs (see [`KypSettings::verify_lmi`]).
pub const VERIFY_GAP_TOL: f64 = 1e-7;

impl Default for KypSettings {
    fn default() -> Self {
        Self {
            lmi: LmiSettings::default(),
            verify_lmi: LmiSettings {
                tol_gap_abs: VERIFY_GAP_TOL,
                tol_gap_rel: VERIFY_GAP_TOL,
                tol_feas: VERIFY_GAP_TOL,
                ..LmiSettings::default()
            },
            frequency_points: 60,
            riccati: true,
            sdp_max_states: SDP_MAX_STATES,
        }
    }
}

impl KypSettings {
    /// Validate the settings.
    pub fn validate(&self) -> Result<(), KypError> {
        self.lmi.validate()?;
        self.verify_lmi.validate()?;
        if self.frequency_points < 2 {
            return Err(KypError::Parameter {
                name: "frequency_points",
                reason: "must be ≥ 2".into(),
            });
        }
        Ok(())
    }
}

pub(crate) fn check_dims(sys: &StateSpace, supply: &SupplyRate) -> Result<(), KypError> {
    if sys.n_u() != supply.n_u() || sys.n_y() != supply.n_y() {
        return Err(KypError::Dimension {
            supply_nu: supply.n_u(),
            supply_ny: supply.n_y(),
            system_nu: sys.n_u(),
            system_ny: sys.n_y(),
        });
    }
    Ok(())
}

/// Check a candidate storage matrix $P$ for Lemma `eqn:QSR_LMI_Lemma` without any solver:
/// rigorous shifted-Cholesky proofs of $P \succ 0$ and $M(P) \preceq 0$ (or $\preceq \eta I$)
/// that account for every rounding error ([`proof`]).
///
/// # Errors
/// [`KypError::Dimension`] when the supply does not fit the system, [`KypError::Parameter`]
/// when `P` has the wrong size, a non-finite entry or is not symmetric.
pub fn check_certificate(
    sys: &StateSpace,
    supply: &SupplyRate,
    p: &DMatrix<f64>,
) -> Result<CertificateCheck, KypError> {
    check_dims(sys, supply)?;
    let n = sys.n_x();
    if p.nrows() != n || p.ncols() != n {
        return Err(KypError::Parameter {
            name: "P",
            reason: format!("must be {n}×{n}, got {}×{}", p.nrows(), p.ncols()),
        });
    }
    if !crate::linalg::all_finite(p) {
        return Err(KypError::Parameter {
            name: "P",
            reason: "has a non-finite entry".into(),
        });
    }
    crate::supply::checked_symmetric("P", p)?;
    Ok(assess(sys, supply, &crate::linalg::symmetrize(p)))
}

/// The decision of [`check_certificate`] for a symmetric, finite, well-sized `p`.
pub(crate) fn assess(sys: &StateSpace, supply: &SupplyRate, p: &DMatrix<f64>) -> CertificateCheck {
    let eval = proof::kyp_with_error(sys, supply, p);
    // The diagnostics λ_min(P) and λ_max(M(P)) are the eigenvalues the proofs computed to
    // place their shifts, where they did.
    let (p_lower_bound, p_eig) =
        proof::entrywise_bound_and_estimate(p, &DMatrix::zeros(p.nrows(), p.ncols()));
    // Small systems: M(P) evaluated exactly (exact zeros stay zero); otherwise the a-priori
    // bound on the error of forming it.
    let (lmi_upper_bound, neg_m_eig) = match exact::kyp_exact(sys, supply, p) {
        Some((m, err)) => (proof::lmi_upper_bound_exact(&m, &err), None),
        None => larger_system_bound(sys, supply, p, &eval),
    };
    let p_ok = p_lower_bound.is_some_and(|b| b > 0.0);
    let mut check = CertificateCheck {
        p_min_eig: p_eig.unwrap_or_else(|| lambda_min(p)),
        lmi_max_eig: neg_m_eig.map_or_else(|| lambda_max(&eval.m), |v| -v),
        p_lower_bound,
        lmi_upper_bound,
        formation_error: eval.error,
        lmi_scale: eval.magnitude,
        correction: 0.0,
        acceptance: Acceptance::Rejected,
        accepted: false,
    };
    if p_ok && lmi_upper_bound.is_some_and(|b| b <= 0.0) {
        check.acceptance = Acceptance::Exact;
    } else if let Some(sp) = proof::singular_case(sys, supply, p, &eval) {
        check.acceptance = Acceptance::Exact;
        check.correction = sp.correction;
        check.p_lower_bound = Some(sp.p_lower);
        check.lmi_upper_bound = Some(0.0);
    } else if let (true, Some(b)) = (p_ok, lmi_upper_bound) {
        if b <= CERTIFICATE_RTOL * eval.magnitude {
            check.acceptance = Acceptance::Within { eta: b };
        }
    }
    check.accepted = check.acceptance == Acceptance::Exact;
    check
}

/// The proved bound on $\lambda_{\max}(M(P))$ beyond the exact evaluation's size: from the
/// a-priori bound on forming $M(P)$ in floating point, and, when that does not prove
/// $M(P) \preceq 0$, from the compensated evaluation ([`exact::kyp_compensated`], about
/// $O(n^3)$ more work, whose error is about $u|M(P)|$ rather than $\gamma_K|P||A|$): the
/// smaller of the two proved bounds; with the computed $\lambda_{\min}(-M(P))$ the first proof
/// placed its shifts from. When [`proof::a_priori_hopeless`] shows that the a-priori bound cannot
/// prove $M(P) \preceq 0$, the compensated evaluation goes first and the a-priori bound is
/// computed only if it fails.
fn larger_system_bound(
    sys: &StateSpace,
    supply: &SupplyRate,
    p: &DMatrix<f64>,
    eval: &proof::KypEvaluation,
) -> (Option<f64>, Option<f64>) {
    if proof::a_priori_hopeless(&eval.m, &eval.error_entries, sys.n_x()) {
        let compensated = exact::kyp_compensated(sys, supply, p)
            .and_then(|(m, err)| proof::lmi_upper_bound_exact(&m, &err));
        if compensated.is_some() {
            return (compensated, None);
        }
    }
    let (lower, neg_m_eig) = proof::entrywise_bound_and_estimate(&(-&eval.m), &eval.error_entries);
    let plain = lower.map(|l| -l);
    if plain.is_some_and(|b| b <= 0.0) {
        return (plain, neg_m_eig);
    }
    let compensated = exact::kyp_compensated(sys, supply, p)
        .and_then(|(m, err)| proof::lmi_upper_bound_exact(&m, &err));
    let bound = match (plain, compensated) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    };
    (bound, neg_m_eig)
}

/// The exact certificate of a storage `p` when the rigorous check proves it (`None` otherwise).
pub(crate) fn prove_storage(
    sys: &StateSpace,
    supply: &SupplyRate,
    p: &DMatrix<f64>,
) -> Option<Certificate> {
    let p = crate::linalg::symmetrize(p);
    let check = assess(sys, supply, &p);
    let lmi = kyp_matrix(sys, supply, &p);
    certificate_from(p, lmi, &check).filter(|c| c.eta == 0.0)
}

/// The certificate of an accepted check (`None` when rejected).
fn certificate_from(
    p: DMatrix<f64>,
    lmi: DMatrix<f64>,
    check: &CertificateCheck,
) -> Option<Certificate> {
    let eta = match check.acceptance {
        Acceptance::Exact => 0.0,
        Acceptance::Within { eta } => eta,
        Acceptance::Rejected => return None,
    };
    Some(Certificate {
        p,
        lmi,
        p_min_eig: check.p_min_eig,
        lmi_max_eig: check.lmi_max_eig,
        p_lower_bound: check.p_lower_bound?,
        lmi_upper_bound: check.lmi_upper_bound?,
        formation_error: check.formation_error,
        correction: check.correction,
        eta,
    })
}

/// Decide QSR-dissipativity of `sys` with `supply` (Lemma `eqn:QSR_LMI_Lemma`).
///
/// Riccati storages at a first tightening are checked first by [`check_certificate`]'s
/// rigorous test; then a frequency witness is looked for (exactly: the crossings of the Popov
/// function from the even pencil or the Hamiltonian); then further Riccati tightenings, the
/// regularised storages of the singular case $\hat R = 0$ and the margin SDP (each candidate
/// through the same test); then a dual (Farkas) witness.
///
/// # Errors
///
/// [`KypError::Parameter`] or [`KypError::Lmi`] for bad settings, [`KypError::Dimension`] for a
/// supply that does not fit the system, or [`KypError::Numerical`] / [`KypError::Lmi`] for a
/// solver failure the verdict cannot carry. A system that is not dissipative is an `Ok`
/// verdict, not an error.
///
/// ```
/// use nalgebra::DMatrix;
/// use qsr_sched::kyp::KypSettings;
/// use qsr_sched::{verify, StateSpace, SupplyRate, Verdict};
///
/// let m = |x: f64| DMatrix::from_element(1, 1, x);
/// let lag = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0))?; // 1/(s + 1)
/// let passive = SupplyRate::passive(1)?;
/// assert!(matches!(verify(&lag, &passive, &KypSettings::default())?, Verdict::Dissipative(_)));
/// // Its L2 gain is 1: the gain 1/2 is refuted (with a witness).
/// let half = SupplyRate::l2_gain(1, 1, 0.5)?;
/// assert!(matches!(verify(&lag, &half, &KypSettings::default())?, Verdict::NotDissipative(_)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn verify(
    sys: &StateSpace,
    supply: &SupplyRate,
    settings: &KypSettings,
) -> Result<Verdict, KypError> {
    settings.validate()?;
    check_dims(sys, supply)?;
    let mut attempt = PrimalAttempt::new();
    // The first Riccati tightening (one QZ) decides most dissipative supplies; the frequency
    // search is then not needed.
    let search = if settings.riccati {
        // A failure of the Riccati route (a LAPACK failure) leaves the SDP to decide.
        riccati::RiccatiSearch::start(sys, supply, &[], |c| {
            attempt.offer_candidate(sys, supply, c)
        })
        .unwrap_or(None)
    } else {
        None
    };
    if let Some(c) = attempt.certificate.take() {
        return Ok(Verdict::Dissipative(c));
    }
    // Exact frequency search: the imaginary-axis eigenvalues of the even pencil are where an
    // eigenvalue of Π(jω) crosses zero; Π is tested between them ([`pencil`]).
    let found = pencil::frequency_search(sys, supply)?;
    if let Some(w) = found.witness {
        return Ok(Verdict::NotDissipative(w));
    }
    // The later tightenings start from the margin at the frequencies where Π is least: on a
    // narrow resonance the grid's estimate overshoots it by orders of magnitude.
    let attempt = primal_rest(
        sys,
        supply,
        settings,
        attempt,
        search.as_ref(),
        &found.hints,
    )?;
    if let Some(c) = attempt.certificate {
        return Ok(Verdict::Dissipative(c));
    }
    // No exact certificate: look for a Farkas certificate of infeasibility (an SDP of the same
    // size as the primal one, so under the same size limit).
    let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    if sys.n_x() <= settings.sdp_max_states {
        if let Some(w) = dual_witness(sys, &qh, &sh, &rh, settings)? {
            return Ok(Verdict::NotDissipative(w));
        }
    }
    if let Some(c) = attempt.within {
        return Ok(Verdict::DissipativeWithin(c));
    }
    if attempt.sdp_skipped {
        let reason = InconclusiveReason::TooLargeForSdp {
            states: sys.n_x(),
            limit: settings.sdp_max_states,
        };
        let last = attempt.last_check.as_ref();
        return Ok(Verdict::Inconclusive {
            reason,
            p_min_eig: last.map(|c| c.p_min_eig),
            lmi_max_eig: last.map(|c| c.lmi_max_eig),
        });
    }
    Ok(inconclusive(attempt.last_check, attempt.last_status))
}

fn inconclusive(last_check: Option<CertificateCheck>, status: crate::lmi::SolveStatus) -> Verdict {
    let reason = match (&last_check, status) {
        (Some(c), _) if !c.p_lower_bound.is_some_and(|b| b > 0.0) => {
            InconclusiveReason::StorageNotPositive {
                p_lower_bound: c.p_lower_bound,
            }
        }
        (Some(c), _) => InconclusiveReason::LmiNotProved {
            lmi_upper_bound: c.lmi_upper_bound,
            magnitude: c.lmi_scale,
        },
        (None, s) if s.is_infeasible() => InconclusiveReason::InfeasibleWithoutWitness,
        (None, s) => InconclusiveReason::SolverStopped { status: s },
    };
    Verdict::Inconclusive {
        reason,
        p_min_eig: last_check.as_ref().map(|c| c.p_min_eig),
        lmi_max_eig: last_check.as_ref().map(|c| c.lmi_max_eig),
    }
}

/// Solve the alternative SDP $\max \langle Z, M_0\rangle$ s.t. $Z \succeq 0$, $\operatorname{tr}Z = 1$,
/// $AZ_{11} + Z_{11}A^\top + BZ_{12}^\top + Z_{12}B^\top \succeq 0$, then re-check the point by
/// eigenvalues after projecting it on the PSD cone.
fn dual_witness(
    sys: &StateSpace,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    rh: &DMatrix<f64>,
    settings: &KypSettings,
) -> Result<Option<Witness>, KypError> {
    let (n, m) = (sys.n_x(), sys.n_u());
    let m0 = crate::linalg::symmetrize(&crate::linalg::block2(
        &(-qh),
        &(-sh),
        &(-sh.transpose()),
        &(-rh),
    ));
    let mut prob = Problem::new();
    let z = prob.symmetric(n + m);
    let ze = z.expr();
    let gradient = |ze: &AffExpr| -> Result<AffExpr, LmiError> {
        let z11 = ze.sub_block(0, 0, n, n)?;
        let z12 = ze.sub_block(0, n, n, m)?;
        z11.lmul(sys.a())?
            .he()?
            .add(&z12.rmul(&sys.b().transpose())?.he()?)
    };
    prob.psd("Z ⪰ 0", ze.clone(), 0.0)?;
    // A margin on the gradient block keeps it PSD after the solver's rounding is removed.
    let grad_margin = DUAL_GRADIENT_RTOL * (max_abs(sys.a()) + max_abs(sys.b()));
    prob.psd(
        "AZ11 + Z11Aᵀ + BZ12ᵀ + Z12Bᵀ ⪰ μI",
        gradient(&ze)?,
        grad_margin,
    )?;
    prob.equal(
        "tr Z = 1",
        ze.trace()?
            .add_constant(&DMatrix::from_element(1, 1, -1.0))?,
    )?;
    prob.maximize(&ze.inner(&m0)?)?;
    let sol = prob.solve(&settings.verify_lmi)?;
    if !sol.status.has_solution() {
        return Ok(None);
    }
    // Project on the PSD cone, then evaluate everything from the projected matrix.
    let (vals, vecs) = sym_eig(&sol.sym(&z));
    let clipped = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        vals.len(),
        vals.iter().map(|v| v.max(0.0)),
    ));
    let zp = &vecs * clipped * vecs.transpose();
    let zp = crate::linalg::symmetrize(&zp);
    let grad = gradient(&AffExpr::constant(zp.clone()))?.eval(&[]);
    let inner = zp.dot(&m0);
    let scale = max_abs(&m0).max(f64::MIN_POSITIVE);
    let gmin = lambda_min(&grad);
    let zmin = lambda_min(&zp);
    let ok = inner > scaled(WITNESS_RTOL, scale, n + m) && gmin >= 0.0;
    Ok(ok.then_some(Witness::Dual {
        z: zp,
        inner_product: inner,
        z_min_eig: zmin,
        gradient_min_eig: gmin,
    }))
}

/// Relative margin imposed on the gradient block of the dual SDP.
const DUAL_GRADIENT_RTOL: f64 = 1e-7;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lmi::SolveStatus;

    /// A storage of the wrong size is refused as a parameter naming `P` and the size that would
    /// be accepted, whichever dimension is wrong: $2 \times 3$, $3 \times 2$ and $2 \times 2$ for
    /// a 3-state system.
    #[test]
    fn a_storage_of_the_wrong_size_is_refused_naming_the_size_wanted() {
        let sys = StateSpace::new(
            DMatrix::identity(3, 3) * -1.0,
            DMatrix::from_element(3, 1, 1.0),
            DMatrix::from_element(1, 3, 1.0),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let supply = SupplyRate::l2_gain(1, 1, 10.0).unwrap();
        for (r, c) in [(2, 3), (3, 2), (2, 2)] {
            match check_certificate(&sys, &supply, &DMatrix::zeros(r, c)) {
                Err(KypError::Parameter { name: "P", reason }) => {
                    assert!(reason.contains("3×3"), "{r}×{c}: {reason}")
                }
                other => panic!("{r}×{c}: {other:?}"),
            }
        }
    }

    /// The reason of an inconclusive verdict is the last obstacle met: a storage not proved
    /// positive, else an LMI not proved; with no candidate at all, an SDP that was infeasible
    /// (with no witness found) or one that stopped, carrying its status.
    #[test]
    fn the_inconclusive_reason_is_the_last_obstacle() {
        let m = |x: f64| DMatrix::from_element(1, 1, x);
        let sys = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0)).unwrap();
        let supply = SupplyRate::l2_gain(1, 1, 2.0).unwrap();
        // Storages are P ∈ [4 − 2√3, 4 + 2√3]: P = −1 is not positive, P = 10 violates M(P) ⪯ 0.
        let reason = |check: Option<CertificateCheck>, status| match inconclusive(check, status) {
            Verdict::Inconclusive { reason, .. } => reason,
            other => panic!("{other:?}"),
        };
        let negative = assess(&sys, &supply, &m(-1.0));
        let beyond = assess(&sys, &supply, &m(10.0));
        assert!(matches!(
            reason(Some(negative), SolveStatus::Solved),
            InconclusiveReason::StorageNotPositive { .. }
        ));
        assert!(matches!(
            reason(Some(beyond), SolveStatus::Solved),
            InconclusiveReason::LmiNotProved { lmi_upper_bound: Some(b), .. } if b > 0.0
        ));
        assert!(matches!(
            reason(None, SolveStatus::PrimalInfeasible),
            InconclusiveReason::InfeasibleWithoutWitness
        ));
        for status in [SolveStatus::MaxIterations, SolveStatus::DualInfeasible] {
            assert!(matches!(
                reason(None, status),
                InconclusiveReason::SolverStopped { status: s } if s == status
            ));
        }
    }
}
