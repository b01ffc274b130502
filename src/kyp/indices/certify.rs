//! The certified side of [`super::index`]: the frequency side by level sets (or, when the
//! pencil fails, the grid bound and the index SDP), then a storage at the feasible side backed
//! off by the least relative step for which one passes the rigorous check.
//!
//! **Statement.** If $P \succ 0$ passes [`crate::kyp::check_certificate`] for the supply at
//! $\theta$, the system is dissipative for it, so $\theta$ is on the feasible side of the index;
//! with the frequency side proved by a witness, the bracket contains the index.
//!
//! *Outline.* The level set ([`crate::kyp::levelset`]) gives a feasible level $\theta_f$ and a
//! proved infeasible one. Certification tries $\theta_f$ backed off by $5\cdot10^{-10}$ of the reported index
//! (relative; $10^{-9}$ in $\theta = \gamma^2$ for the gain), then
//! bisects over larger back-offs. Before its first level test the level set is offered the
//! certificate at the smallest back-off from the level that test would take: when the first
//! bound is already at the peak (the usual case), that is the Riccati solve certification would
//! make after the test, with the same $\theta$, so the answer is the same to the bit and one
//! eigenvalue problem of size $2n$ is saved.

use super::family::Family;
use super::{frequency_bound, proved_frequency_side, supply_at, IndexKind, NoFiniteIndex};
use crate::kyp::levelset::LevelSet;
use crate::kyp::lmi::build;
use crate::kyp::primal::{primal_rest, riccati_first_attempt, worth_checking, FirstAttempt};
use crate::kyp::{Certificate, KypError, KypSettings};
use crate::lmi::Problem;
use crate::lti::StateSpace;
use crate::tolerance::RANK_RTOL;

/// Relative width asked of the level-set bracket (the frequency side).
const LEVEL_SET_RTOL: f64 = 1e-10;

/// Relative back-off steps of the reported index from the frequency side (or the SDP optimum),
/// searched by bisection when certifying the index: the first, with the level set's
/// [`LEVEL_SET_RTOL`], keeps the bracket within issue 8's relative width $10^{-9}$ (in $\theta$
/// the steps are doubled where the index is $\sqrt\theta$, [`Family::reports_square_root`]).
const BACKOFF_STEPS: [f64; 7] = [5e-10, 5e-9, 5e-8, 5e-7, 5e-6, 5e-5, 5e-4];

/// Relative back-offs beyond [`BACKOFF_STEPS`], tried when none of those proves a storage: where
/// the frequency optimum admits only indefinite storages (a family with $Q \not\preceq 0$, such
/// as OSP or the largest $\varepsilon$), the best $\theta$ with a storage $P \succeq 0$ lies
/// further from it.
const STORAGE_BACKOFF_STEPS: [f64; 9] = [1e-2, 3e-2, 1e-1, 3e-1, 1.0, 3.0, 10.0, 1e2, 1e3];

/// Bisection steps at most between the largest of those back-offs that failed and the first that
/// proved (each halves the gap; the search stops at [`LEVEL_SET_RTOL`] relative width).
const STORAGE_BISECTION_STEPS: usize = 40;

/// Relative slack of the frequency-bound cap that keeps the index SDP bounded.
const CAP_SLACK: f64 = 0.1;

/// The frequency side of [`super::index`].
pub(super) enum FrequencySide<'a> {
    /// The frequency side `freq` (proved by a witness), where certification starts and the
    /// frequency of `freq`; the attempt offered to the level set, if one was made.
    Bracket {
        freq: f64,
        theta_start: f64,
        omega: f64,
        offered: Option<Box<Offered<'a>>>,
    },
    NoFiniteIndex(NoFiniteIndex),
}

/// The certificate attempt offered to the level set: at `theta`, the first Riccati tightening
/// (proved, or to be resumed by [`certify_near`] when it asks for the same $\theta$).
pub(super) struct Offered<'a> {
    theta: f64,
    attempt: FirstAttempt<'a>,
}

/// The frequency side by level sets (exact frequency tests), the SDP only as a fallback. The
/// level set is offered the certificate at the smallest back-off from the level of its first
/// test: when the first bound is already at the peak (the usual case, see
/// [`crate::kyp::levelset`]), that Riccati solve is the one [`certify_near`] would make after the
/// level test, and the level test is saved.
pub(super) fn frequency_side<'a>(
    sys: &'a StateSpace,
    kind: &IndexKind,
    f: &Family,
    settings: &KypSettings,
) -> Result<FrequencySide<'a>, KypError> {
    let mut offered: Option<Box<Offered<'a>>> = None;
    let mut prove_feasible = |theta: f64, omega: f64| -> Result<Option<f64>, KypError> {
        if !settings.riccati {
            return Ok(None);
        }
        let th = backed_off(
            sys,
            f,
            theta,
            BACKOFF_STEPS[0],
            !relative_first(sys, f, theta),
        );
        let hints: Vec<f64> = [omega].into_iter().filter(|w| w.is_finite()).collect();
        let attempt = riccati_first_attempt(sys, &supply_at(&f.fam, th)?, &hints);
        let proved = attempt.out.certificate.is_some();
        offered = Some(Box::new(Offered { theta: th, attempt }));
        Ok(proved.then_some(th))
    };
    let level_set = crate::kyp::levelset::level_set_index_with(
        sys,
        &f.fam.q0,
        &f.fam.q1,
        &f.fam.s0,
        &f.fam.s1,
        &f.fam.r0,
        &f.fam.r1,
        f.maximize,
        LEVEL_SET_RTOL,
        &mut prove_feasible,
    );
    Ok(match level_set {
        Ok(LevelSet::Bracket {
            feasible,
            infeasible,
            omega,
        }) => FrequencySide::Bracket {
            freq: infeasible,
            theta_start: feasible,
            omega,
            offered,
        },
        Ok(LevelSet::Unbounded { reason }) => {
            FrequencySide::NoFiniteIndex(NoFiniteIndex::NoValue { reason })
        }
        Ok(LevelSet::Empty { reason }) => {
            FrequencySide::NoFiniteIndex(NoFiniteIndex::Unlimited { reason })
        }
        Err(e) if sys.n_x() > settings.sdp_max_states => return Err(e),
        Err(_) => {
            // The pencil failed (a singular pencil, a LAPACK failure): grid bound and the SDP
            // (within the SDP's size limit; beyond it the pencil's error is the answer).
            let (bound, omega) = frequency_bound(sys, f, settings.frequency_points)?;
            let Some(freq) = proved_frequency_side(sys, f, bound, omega)? else {
                return Err(KypError::Numerical {
                    step: "index frequency side",
                    reason: format!(
                        "the pencil failed and the grid bound θ = {bound:e} at ω = {omega:e} could not be proved in floating point"
                    ),
                });
            };
            FrequencySide::Bracket {
                freq,
                theta_start: sdp_optimum(sys, kind, f, freq, settings)?,
                omega,
                offered: None,
            }
        }
    })
}

/// $\theta^\star$ backed off by the relative step `beta` towards the feasible side: relative to
/// $|\theta^\star|$ alone when `floored` is false, else to $\max(|\theta^\star|,
/// 10^{-3}\cdot\text{data scale})$ (which also backs off from $\theta^\star = 0$).
fn backed_off(sys: &StateSpace, f: &Family, theta_star: f64, beta: f64, floored: bool) -> f64 {
    let beta = if f.reports_square_root {
        2.0 * beta
    } else {
        beta
    };
    let size = if floored {
        theta_star.abs().max(data_scale(sys, f) * 1e-3)
    } else {
        theta_star.abs()
    };
    let step = beta * size;
    if f.maximize {
        theta_star - step
    } else {
        theta_star + step
    }
}

/// Whether certification first backs off relative to $|\theta^\star|$ alone: when
/// $\theta^\star \ne 0$ lies below the floor $10^{-3}\cdot$data scale. The data scale (the
/// largest entry of $A, B, C, D$) is not in the units of $\theta$: an L2 gain of $5\cdot10^{-7}$
/// (outputs in small units, a stiff structure's displacement per newton) backed off by the
/// floor was certified only at $2.4\times$ the gain, and with states in other units
/// (the data scale $2^{60}$) at $2.4\times$ as well.
fn relative_first(sys: &StateSpace, f: &Family, theta_star: f64) -> bool {
    theta_star != 0.0 && theta_star.abs() < data_scale(sys, f) * 1e-3
}

/// The size of the data: the largest entry of the system and of the family's $S_0$.
pub(super) fn data_scale(sys: &StateSpace, f: &Family) -> f64 {
    sys.scale()
        .max(f.fam.s0.iter().fold(0.0_f64, |a, v| a.max(v.abs())))
        .max(1e-300)
}

/// The optimum $\theta^\star$ of the index SDP (a loose cap from the frequency side keeps
/// degenerate problems bounded), solved in balanced state coordinates: $\theta^\star$ does not
/// depend on the coordinates ([`crate::kyp::state_scaling`]), and it is certified afterwards
/// in the user's.
fn sdp_optimum(
    user_sys: &StateSpace,
    kind: &IndexKind,
    f: &Family,
    freq: f64,
    settings: &KypSettings,
) -> Result<f64, KypError> {
    let scaled = crate::kyp::state_scaling::balance_states(user_sys);
    let sys = scaled.as_ref().map_or(user_sys, |s| &s.sys);
    let data_cap = sys.scale().max(f64::MIN_POSITIVE);
    let mut prob = Problem::new();
    let theta = prob.scalar();
    let k = build(&mut prob, sys, &f.fam, Some(theta), RANK_RTOL)?;
    prob.psd("P ⪰ 0", k.p.expr(), 0.0)?;
    prob.nsd("reduced KYP LMI ⪯ 0", k.reduced.clone(), 0.0)?;
    if let Some(eq) = &k.equality {
        prob.equal("(PB − Ŝ)W = 0", eq.clone())?;
    }
    if f.maximize {
        if freq.is_finite() {
            // A loose cap only keeps degenerate problems bounded: a cap active at the optimum
            // would make the SDP degenerate (two constraints tight at once).
            prob.scalar_ge(
                "θ ≤ relaxed frequency bound",
                theta.expr().scale(-1.0),
                -(freq + CAP_SLACK * freq.abs().max(data_cap)),
            )?;
        }
        prob.maximize(&theta.expr())?;
    } else {
        if freq.is_finite() {
            prob.scalar_ge(
                "θ ≥ relaxed frequency bound",
                theta.expr(),
                freq - CAP_SLACK * freq.abs().max(data_cap),
            )?;
        }
        prob.minimize(&theta.expr())?;
    }
    let sol = prob.solve(&settings.lmi)?;
    // Certification is independent of the solver, so a finite last iterate of a solve that
    // stopped on a numerical difficulty is as good a starting point as a converged one.
    if !worth_checking(sol.status, &sol.x) {
        return Err(KypError::Numerical {
            step: "index SDP",
            reason: format!(
                "no supply of the family '{}' is certifiable (solver status {:?})",
                kind.name(),
                sol.status
            ),
        });
    }
    Ok(sol.scalar(theta))
}

/// Back off from $\theta^\star$ until [`crate::kyp::primal_certificate`] proves the supply exactly;
/// failing that, the smallest back-off with a `dissipative_within` certificate. Where
/// [`relative_first`], the back-offs relative to $|\theta^\star|$ are tried first and their
/// exact certificate taken; failing one, the floored back-offs decide (they reach further).
pub(super) fn certify_near(
    sys: &StateSpace,
    kind: &IndexKind,
    f: &Family,
    theta_star: f64,
    omega_star: f64,
    settings: &KypSettings,
    offered: Option<Box<Offered>>,
) -> Result<(f64, Certificate), KypError> {
    let search = |offered, floored| {
        certify_near_with(
            sys, kind, f, theta_star, omega_star, settings, offered, floored,
        )
    };
    if !relative_first(sys, f, theta_star) {
        return search(offered, true);
    }
    let relative = search(offered, false);
    if matches!(&relative, Ok((_, c)) if c.eta == 0.0) {
        return relative;
    }
    // A `within` certificate so close to θ* can lie past the index itself (where Π is singular
    // at it, `kyp::a_bracket_is_never_inverted_where_pi_is_singular_everywhere`): only an exact
    // one is taken from the relative back-offs.
    search(None, true)
}

/// [`certify_near`] with the back-offs of [`backed_off`] (`floored` or not).
#[allow(clippy::too_many_arguments)]
fn certify_near_with(
    sys: &StateSpace,
    kind: &IndexKind,
    f: &Family,
    theta_star: f64,
    omega_star: f64,
    settings: &KypSettings,
    mut offered: Option<Box<Offered>>,
    floored: bool,
) -> Result<(f64, Certificate), KypError> {
    // Identity, not closeness, here and below: the level set returns the offered θ itself as
    // its feasible side when the offer was proved.
    let same = |o: &Offered, th: f64| o.theta.to_bits() == th.to_bits();
    if let Some(o) = offered.as_mut().filter(|o| same(o, theta_star)) {
        if let Some(c) = o.attempt.out.certificate.take() {
            return Ok((o.theta, c));
        }
    }
    // Where the index is attained the Popov function of a backed-off supply is smallest: the
    // margin estimate of the Riccati route must see that frequency.
    let hints: Vec<f64> = [omega_star].into_iter().filter(|w| w.is_finite()).collect();
    let at = |beta: f64| backed_off(sys, f, theta_star, beta, floored);
    let mut within: Option<(usize, f64, Certificate)> = None;
    let mut best: Option<(f64, Certificate)> = None;
    let mut attempt_at = |k: usize| -> Result<bool, KypError> {
        let th = at(BACKOFF_STEPS[k]);
        let supply = supply_at(&f.fam, th)?;
        // Only a certificate is wanted here: no frequency scan, no witness search. The offered
        // attempt at the same θ is resumed after its first tightening, not repeated.
        let attempt = match offered.take_if(|o| same(o, th)) {
            Some(o) => {
                let FirstAttempt { out, search } = o.attempt;
                primal_rest(sys, &supply, settings, out, search.as_ref(), &hints)?
            }
            None => crate::kyp::primal_certificate(sys, &supply, settings, &hints)?,
        };
        if let Some(c) = attempt.certificate {
            best = Some((th, c));
            return Ok(true);
        }
        // The tightest `within` certificate is the one from the smallest step tried (the steps
        // grow with k).
        if let Some(c) = attempt.within {
            if within.as_ref().map_or(true, |(kw, _, _)| k < *kw) {
                within = Some((k, th, c));
            }
        }
        Ok(false)
    };
    // The smallest step first (with the peak frequency as the hint it usually proves, in one
    // Riccati solve); otherwise bisection over the larger steps (a larger back-off is easier to
    // prove), and the smallest step that proves is the one reported.
    if !attempt_at(0)? {
        let (mut lo, mut hi) = (1usize, BACKOFF_STEPS.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            if attempt_at(mid)? {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
    }
    if best.is_none() && within.is_none() {
        best = beyond_the_backoffs(sys, f, theta_star, settings, &hints, floored)?;
    }
    best.or(within.map(|(_, th, c)| (th, c)))
        .ok_or_else(|| KypError::Numerical {
        step: "index certification",
        reason: format!(
            "the optimum θ* = {theta_star:e} of '{}' could not be certified: no storage passed the rigorous check at relative back-offs up to {:e}",
            kind.name(),
            STORAGE_BACKOFF_STEPS[STORAGE_BACKOFF_STEPS.len() - 1]
        ),
    })
}

/// When no back-off up to $5\cdot10^{-4}$ of the reported index proves a storage: the larger back-offs of
/// [`STORAGE_BACKOFF_STEPS`] (Riccati and regularised storages only, each through the rigorous
/// check), then bisection between the last that failed and the first that proved, so that the
/// certified side approaches the best $\theta$ with a storage the check accepts. `None` when
/// none proves.
fn beyond_the_backoffs(
    sys: &StateSpace,
    f: &Family,
    theta_star: f64,
    settings: &KypSettings,
    hints: &[f64],
    floored: bool,
) -> Result<Option<(f64, Certificate)>, KypError> {
    // The SDP (n⁶) is not solved for each of up to 49 values; its size limit of zero skips it.
    let riccati_only = KypSettings {
        sdp_max_states: 0,
        ..settings.clone()
    };
    let proved = |th: f64| -> Result<Option<Certificate>, KypError> {
        let supply = supply_at(&f.fam, th)?;
        Ok(crate::kyp::primal_certificate(sys, &supply, &riccati_only, hints)?.certificate)
    };
    let at = |beta: f64| backed_off(sys, f, theta_star, beta, floored);
    storage_side_search(at, proved)
}

/// The search of [`beyond_the_backoffs`] for any proof `proved(θ)`: the first of
/// [`STORAGE_BACKOFF_STEPS`] (as $\theta$ = `at(β)`) that proves, then bisection towards the
/// last that failed (at first the largest of [`BACKOFF_STEPS`]) until the two are within
/// [`LEVEL_SET_RTOL`] relative or [`STORAGE_BISECTION_STEPS`] steps are spent; the last
/// proved $\theta$ and its proof.
fn storage_side_search<C>(
    at: impl Fn(f64) -> f64,
    mut proved: impl FnMut(f64) -> Result<Option<C>, KypError>,
) -> Result<Option<(f64, C)>, KypError> {
    let mut failed = at(BACKOFF_STEPS[BACKOFF_STEPS.len() - 1]);
    for beta in STORAGE_BACKOFF_STEPS {
        let th = at(beta);
        let Some(mut cert) = proved(th)? else {
            failed = th;
            continue;
        };
        let mut good = th;
        for _ in 0..STORAGE_BISECTION_STEPS {
            if (good - failed).abs() <= LEVEL_SET_RTOL * (good.abs() + failed.abs()) {
                break;
            }
            let mid = 0.5 * (failed + good);
            match proved(mid)? {
                Some(c) => (good, cert) = (mid, c),
                None => failed = mid,
            }
        }
        return Ok(Some((good, cert)));
    }
    Ok(None)
}

#[cfg(test)]
#[path = "certify_tests.rs"]
mod certify_tests;
