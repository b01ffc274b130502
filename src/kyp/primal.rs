//! The primal side of [`super::verify`]: candidate storages (Riccati, then the margin SDP)
//! offered to the rigorous check ([`super::assess`]), keeping the best exact and the best
//! `dissipative_within` certificate.

use nalgebra::DMatrix;

use super::{
    assess, certificate_from, kyp_matrix, lmi, riccati, state_scaling, Certificate,
    CertificateCheck, KypError, KypSettings,
};
use crate::linalg::max_abs;
use crate::lmi::{LmiSettings, Problem};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;
use crate::tolerance::RANK_RTOL;

/// Outcome of the primal side of [`super::verify`].
pub(crate) struct PrimalAttempt {
    /// An exact certificate.
    pub certificate: Option<Certificate>,
    /// The best `dissipative_within` certificate, when no exact one was found.
    pub within: Option<Certificate>,
    pub last_check: Option<CertificateCheck>,
    pub last_status: crate::lmi::SolveStatus,
    /// The SDP was not solved ([`KypSettings::sdp_max_states`]).
    pub sdp_skipped: bool,
}

impl PrimalAttempt {
    pub(super) fn new() -> Self {
        PrimalAttempt {
            certificate: None,
            within: None,
            last_check: None,
            last_status: crate::lmi::SolveStatus::Other,
            sdp_skipped: false,
        }
    }

    /// Offer a Riccati candidate (a finite one); true when it is an exact certificate.
    pub(super) fn offer_candidate(
        &mut self,
        sys: &StateSpace,
        supply: &SupplyRate,
        c: &riccati::RiccatiCandidate,
    ) -> bool {
        crate::linalg::all_finite(&c.p) && self.offer(sys, supply, crate::linalg::symmetrize(&c.p))
    }

    /// Record the check of candidate `p`; true when it is an exact certificate.
    fn offer(&mut self, sys: &StateSpace, supply: &SupplyRate, p: DMatrix<f64>) -> bool {
        let check = assess(sys, supply, &p);
        let lmi = kyp_matrix(sys, supply, &p);
        match certificate_from(p, lmi, &check) {
            Some(c) if c.eta == 0.0 => {
                self.certificate = Some(c);
                return true;
            }
            Some(c) if self.within.as_ref().map_or(true, |w| c.eta < w.eta) => {
                self.within = Some(c)
            }
            _ => {}
        }
        self.last_check = Some(check);
        false
    }
}

/// The primal side of [`super::verify`] alone (no frequency scan, no witness search): the Riccati
/// storages, the margin SDP, the repair of the singular case, and the solver-free check. Used
/// directly where only a certificate is wanted (the certified side of an index, whose peak
/// frequency is the hint: see [`riccati::RiccatiSearch::start`]).
pub(crate) fn primal_certificate(
    sys: &StateSpace,
    supply: &SupplyRate,
    settings: &KypSettings,
    hints: &[f64],
) -> Result<PrimalAttempt, KypError> {
    let mut out = PrimalAttempt::new();
    // A failure of the Riccati route (no definite R̂, a LAPACK failure) leaves the SDP to decide.
    let search = if settings.riccati {
        riccati::RiccatiSearch::start(sys, supply, hints, |c| out.offer_candidate(sys, supply, c))
            .unwrap_or(None)
    } else {
        None
    };
    if out.certificate.is_some() {
        return Ok(out);
    }
    primal_rest(sys, supply, settings, out, search.as_ref(), hints)
}

/// The first Riccati tightening's attempt ([`riccati_first_attempt`]): its exact certificate,
/// if one passed the rigorous check, and otherwise what [`primal_rest`] resumes from.
pub(crate) struct FirstAttempt<'a> {
    pub out: PrimalAttempt,
    pub search: Option<riccati::RiccatiSearch<'a>>,
}

/// The first Riccati tightening alone ([`riccati::RiccatiSearch::start`], each candidate
/// through the rigorous check): a cheap attempt, for a supply that is only probably
/// dissipative (the level set's offer, [`super::indices`]), whose Popov function is least at
/// the `hints`, so that the margin is estimated there alone.
pub(crate) fn riccati_first_attempt<'a>(
    sys: &'a StateSpace,
    supply: &SupplyRate,
    hints: &[f64],
) -> FirstAttempt<'a> {
    let mut out = PrimalAttempt::new();
    // A failure (no definite R̂, a LAPACK failure) leaves the rest of the route to decide.
    let search = riccati::RiccatiSearch::start_with(
        sys,
        supply,
        hints,
        riccati::MarginFrequencies::HintsOnly,
        |c| out.offer_candidate(sys, supply, c),
    )
    .unwrap_or(None);
    FirstAttempt { out, search }
}

/// The other Riccati tightenings of `search` (each candidate checked as soon as it is
/// computed, the search stopping at the first exact certificate), then, unless one is
/// accepted, the margin SDP.
pub(super) fn primal_rest(
    sys: &StateSpace,
    supply: &SupplyRate,
    settings: &KypSettings,
    mut out: PrimalAttempt,
    search: Option<&riccati::RiccatiSearch>,
    hints: &[f64],
) -> Result<PrimalAttempt, KypError> {
    if let Some(s) = search {
        // A LAPACK failure in a later tightening leaves the SDP to decide.
        let _ = s.rest_until(hints, |c| out.offer_candidate(sys, supply, c));
        if out.certificate.is_some() {
            return Ok(out);
        }
    }
    if settings.riccati {
        // R̂ = 0 (D = 0, R = 0): Riccati storages of regularised data, corrected to PB = Ŝ.
        let _ = riccati::singular_storages(sys, supply, |p| out.offer(sys, supply, p));
        if out.certificate.is_some() {
            return Ok(out);
        }
    }
    if sys.n_x() > settings.sdp_max_states {
        out.sdp_skipped = true;
        return Ok(out);
    }
    sdp_certificate(sys, supply, settings, out)
}

/// The margin SDP of [`primal_certificate`], solved in balanced state coordinates
/// ([`state_scaling`]); its storage is mapped back and checked in the user's coordinates.
fn sdp_certificate(
    user_sys: &StateSpace,
    supply: &SupplyRate,
    settings: &KypSettings,
    mut out: PrimalAttempt,
) -> Result<PrimalAttempt, KypError> {
    let scaled = state_scaling::balance_states(user_sys);
    let sys = scaled.as_ref().map_or(user_sys, |s| &s.sys);
    let fam = lmi::SupplyFamily::fixed(supply);
    let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    let data_scale = sys
        .scale()
        .max(max_abs(&qh))
        .max(max_abs(&sh))
        .max(max_abs(&rh))
        .max(f64::MIN_POSITIVE);

    // Maximise a common margin t on P ⪰ tI and the reduced LMI ⪯ −tI.
    let mut prob = Problem::new();
    let k = lmi::build(&mut prob, sys, &fam, None, RANK_RTOL)?;
    let t = prob.scalar();
    let n = sys.n_x();
    let eye_n = DMatrix::identity(n, n);
    let nr = k.reduced.shape().0;
    prob.psd("P ⪰ tI", k.p.expr().sub(&t.times(&eye_n))?, 0.0)?;
    prob.nsd(
        "reduced KYP LMI ⪯ −tI",
        k.reduced.add(&t.times(&DMatrix::identity(nr, nr)))?,
        0.0,
    )?;
    if let Some(eq) = &k.equality {
        prob.equal("(PB − Ŝ)W = 0", eq.clone())?;
    }
    prob.scalar_ge("t ≤ cap", t.expr().scale(-1.0), -data_scale)?;
    prob.maximize(&t.expr())?;
    // First the fast, loose solve; if its point is not accepted (a boundary case such as a
    // lossless system needs the solver's full accuracy), once more with the tight settings.
    let attempts: &[&LmiSettings] = if settings.verify_lmi == settings.lmi {
        &[&settings.verify_lmi]
    } else {
        &[&settings.verify_lmi, &settings.lmi]
    };
    for lmi_settings in attempts {
        let sol = prob.solve(lmi_settings)?;
        out.last_status = sol.status;
        if !worth_checking(sol.status, &sol.x) {
            continue;
        }
        let mut p = crate::linalg::symmetrize(&sol.sym(&k.p));
        if k.w.ncols() > 0 {
            let bw = sys.b() * &k.w;
            let target = &sh * &k.w;
            p = crate::linalg::symmetrize(&lmi::repair_equality(&p, &bw, &target));
        }
        if let Some(s) = &scaled {
            p = s.storage(&p);
        }
        if !crate::linalg::all_finite(&p) {
            continue;
        }
        if out.offer(user_sys, supply, p) {
            return Ok(out);
        }
    }
    Ok(out)
}

/// Whether a solve's point is worth the rigorous check. Acceptance rests only on the
/// solver-free check, so the last finite iterate of a solve that stopped on a numerical
/// difficulty is checked too (badly scaled, stiff systems such as the robot's subcontrollers end
/// that way within a small gap of the optimum); a point the solver calls infeasible is not.
pub(crate) fn worth_checking(status: crate::lmi::SolveStatus, x: &[f64]) -> bool {
    status.has_solution() || (!status.is_infeasible() && x.iter().all(|v| v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::super::Acceptance;
    use super::*;

    /// Clarabel 0.11.1's chordal decomposition panics (an index out of bounds in
    /// `augment_compact`; it prints its message) on the margin SDP of $G = CB/s$, $A = 0$,
    /// $CB = \begin{bmatrix} 0 & 1 \\ -1 & 0 \end{bmatrix}$, for the supply $(0, \tfrac12 I,
    /// 3.36\cdot10^{161} I)$, which the ISP level set once ran off to. The solve is repeated
    /// without the decomposition, so the attempt ends with a solver status, not an error.
    #[test]
    fn a_chordal_decomposition_panic_is_solved_without_it() {
        use nalgebra::dmatrix;
        let eye = DMatrix::identity(2, 2);
        let skew = dmatrix![0.0, 1.0; -1.0, 0.0];
        let sys = StateSpace::new(
            DMatrix::zeros(2, 2),
            eye.clone(),
            skew,
            DMatrix::zeros(2, 2),
        );
        let supply = SupplyRate::new(
            DMatrix::zeros(2, 2),
            &eye * 0.5,
            &eye * 3.358243309590752e161,
        );
        let settings = KypSettings {
            riccati: false,
            ..KypSettings::default()
        };
        let out = primal_certificate(&sys.unwrap(), &supply.unwrap(), &settings, &[]);
        assert!(out.is_ok(), "{:?}", out.err());
    }

    /// A solved point is always checked; an unsolved one only if finite and not called
    /// infeasible.
    #[test]
    fn points_worth_checking_are_solved_or_finite_and_not_infeasible() {
        use crate::lmi::SolveStatus as S;
        let (finite, nan) = ([1.0, -2.0], [1.0, f64::NAN]);
        assert!(worth_checking(S::Solved, &finite) && worth_checking(S::AlmostSolved, &nan));
        for stuck in [S::InsufficientProgress, S::NumericalError, S::MaxIterations] {
            assert!(worth_checking(stuck, &finite), "{stuck:?}");
            assert!(!worth_checking(stuck, &nan), "{stuck:?} with a NaN");
        }
        for infeasible in [S::PrimalInfeasible, S::AlmostPrimalInfeasible] {
            assert!(!worth_checking(infeasible, &finite), "{infeasible:?}");
        }
    }

    /// Of the storages proved only within $\eta$, the one with the least $\eta$ is kept, in
    /// whatever order they are offered. On $1/(s+1)$ with the L2 supply at $\gamma = 2$ the
    /// storages are $P \in [4 - 2\sqrt 3, 4 + 2\sqrt 3]$; just below the lower end $M(P)$ has
    /// one small positive eigenvalue, growing with the distance.
    #[test]
    fn the_within_certificate_kept_is_the_least_eta() {
        let m = |x: f64| DMatrix::from_element(1, 1, x);
        let sys = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0)).unwrap();
        let supply = SupplyRate::l2_gain(1, 1, 2.0).unwrap();
        let lower = 4.0 - 2.0 * 3f64.sqrt();
        let (near, far) = (m(lower - 1e-12), m(lower - 1e-11));
        let eta = |p: &DMatrix<f64>| match assess(&sys, &supply, p).acceptance {
            Acceptance::Within { eta } => eta,
            other => panic!("expected a within certificate, got {other:?}"),
        };
        let (eta_near, eta_far) = (eta(&near), eta(&far));
        assert!(0.0 < eta_near && eta_near < eta_far, "{eta_near} {eta_far}");
        for order in [[&far, &near, &far], [&near, &far, &far]] {
            let mut attempt = PrimalAttempt::new();
            for p in order {
                assert!(!attempt.offer(&sys, &supply, p.clone()));
            }
            let kept = attempt.within.expect("a within certificate");
            // The same storage evaluated twice: equal up to nothing but the order offered.
            approx::assert_relative_eq!(kept.eta, eta_near, max_relative = 1e-12);
            approx::assert_relative_eq!(kept.p[(0, 0)], near[(0, 0)], max_relative = 1e-15);
        }
    }
}
