//! Evaluation of one case: the theorems' bounds, the Section V formulas, and their ratios to
//! the truth (frozen cases: KYP index brackets) or to the exact checker's bisection
//! (time-varying cases), as described in [`crate::campaign`].

use nalgebra::DMatrix;

use super::instances::{Case, Family};
use super::samples::{bisect, checker_plant, frozen_system, idx, BracketResult, Labelled, Samples};
use super::{implied_gain, Finding, Side, TIE_RTOL};
use crate::checker::{check, CheckerSettings};
use crate::kyp::indices::IndexKind;
use crate::kyp::KypSettings;
use crate::linalg::norm2;
use crate::scheduling::{nu_bar_sum, sigma_bar, sigma_bar_psi, sigma_bar_sum, Schedule};
use crate::supply::{SupplyError, SupplyRate};
use crate::theorems::literature::{
    forbes_damaren_gamma, isp_delta_base_case, l2_gamma_base_case, ryan_isp_delta,
};
use crate::theorems::{
    corollary1, theorem1, theorem2, CorollaryCase, NuReading, ScheduledSubsystem, TheoremSettings,
};

/// Which of two bounds is tighter on a case.
#[derive(Debug, Clone, Copy)]
pub(super) enum H2h {
    First,
    Second,
    Tie,
}

/// Everything a case contributes to the report.
#[derive(Debug, Default)]
pub(super) struct CaseOutcome {
    pub(super) index: usize,
    pub(super) family: Option<Family>,
    pub(super) frozen: bool,
    pub(super) base_case: bool,
    pub(super) checker: bool,
    pub(super) samples: Vec<Labelled>,
    pub(super) h2h: Vec<(usize, H2h)>,
    pub(super) findings: Vec<Finding>,
    pub(super) corollary: Option<(&'static str, bool)>,
    pub(super) error: Option<String>,
    pub(super) panicked: bool,
    pub(super) seconds: f64,
}

/// The bounds of the theorems on one case: Theorem 2 with its Lemmas 2 and 3, and the
/// $\mathcal L_2$ gains implied by Theorem 1's and Theorem 2's supplies.
struct TheoremBounds {
    /// Theorem 2's (common) $S$.
    s: DMatrix<f64>,
    /// Theorem 2's concluded supply.
    conclusion: SupplyRate,
    /// $\varepsilon$ of Lemma 2.
    eps: f64,
    /// $\delta$ of Lemma 3.
    delta: f64,
    gamma1: Option<f64>,
    gamma2: Option<f64>,
}

/// The Section V formulas of the special families (each `None` where it does not apply).
#[derive(Default)]
struct SectionV {
    /// $\bar\sigma_\Psi$.
    sbp: f64,
    eps_osp: Option<f64>,
    delta_isp: Option<f64>,
    delta_ryan: Option<f64>,
    gamma_l2_t2: Option<f64>,
    gamma_l2_t1: Option<f64>,
    gamma_fd: Option<f64>,
}

/// Evaluate one case into `out`: the corollary, head-to-heads, findings and ratio samples.
/// What is recorded before an error stays recorded (the aggregation counts it).
pub(super) fn evaluate(case: &Case, out: &mut CaseOutcome) -> Result<(), String> {
    let ts = TheoremSettings::default();
    let subs: Vec<ScheduledSubsystem> = case
        .parts
        .iter()
        .map(|p| ScheduledSubsystem {
            supply: p.supply.clone(),
            phi_u: Schedule::Sampled(p.u.clone()),
            phi_y: Schedule::Sampled(p.y.clone()),
        })
        .collect();
    let tb = theorem_bounds(case, &subs, &ts, out)?;
    let sv = section_v(case, &subs, &ts, &mut out.h2h)?;
    let mut samples = Samples::new(out.index, out.frozen, case.family);
    if out.frozen {
        frozen_samples(case, &tb, &sv, &mut samples, &mut out.findings)?;
        out.samples = samples.samples;
    } else if out.checker {
        checker_samples(case, &tb, &sv, &mut samples, &mut out.findings)?;
        out.samples = samples.samples;
    }
    Ok(())
}

/// Theorem 2 (which must apply), Corollary 1's case, and Theorem 1 where $Q_i \prec 0$; the
/// Theorem 1 vs Theorem 2 head-to-head.
fn theorem_bounds(
    case: &Case,
    subs: &[ScheduledSubsystem],
    ts: &TheoremSettings,
    out: &mut CaseOutcome,
) -> Result<TheoremBounds, String> {
    let t2 = theorem2(subs, ts).map_err(|e| e.to_string())?;
    let c1 = corollary1(subs, ts).map_err(|e| e.to_string())?;
    out.corollary = Some((corollary_name(c1.case), c1.consistent));
    // Every family has Q_i ≺ 0 except ISP (Q_i = 0): Theorem 1 applies there.
    let t1 = if case.family != Family::Isp {
        Some(theorem1(subs, NuReading::InducedLowerBound, ts).map_err(|e| e.to_string())?)
    } else {
        None
    };
    if !t2.applies {
        return Err(format!("Theorem 2 does not apply: {:?}", t2.failed));
    }
    let conclusion = t2
        .conclusion
        .clone()
        .ok_or("Theorem 2 applies without a conclusion")?;
    let eps = t2.lemma2.epsilon;
    let delta = t2.lemma3.delta;
    let gamma2 = implied_gain(eps, norm2(&t2.s), delta);
    let gamma1 = match &t1 {
        Some(t) if t.applies => {
            implied_gain(t.epsilon_min, t.epsilon_min * norm2(&t.s_bar), t.delta_hat)
        }
        _ => None,
    };
    if let (Some(a), Some(b)) = (gamma1, gamma2) {
        out.h2h.push((0, h2h_min(a, b)));
    }
    Ok(TheoremBounds {
        s: t2.s,
        conclusion,
        eps,
        delta,
        gamma1,
        gamma2,
    })
}

/// The Section V formulas of the case's family, and the literature head-to-heads of the
/// base case.
fn section_v(
    case: &Case,
    subs: &[ScheduledSubsystem],
    ts: &TheoremSettings,
    h2h: &mut Vec<(usize, H2h)>,
) -> Result<SectionV, String> {
    let us: Vec<&Schedule> = subs.iter().map(|s| &s.phi_u).collect();
    let ys: Vec<&Schedule> = subs.iter().map(|s| &s.phi_y).collect();
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let sbp = sigma_bar_psi(&ys, &ts.bounds)
        .map_err(|e| e.to_string())?
        .value;
    let mut sv = SectionV {
        sbp,
        ..SectionV::default()
    };
    match case.family {
        Family::Osp => sv.eps_osp = Some(min(&case.params) / (sbp * sbp)),
        Family::Isp => {
            let d = min(&case.params)
                * nu_bar_sum(&us, &ts.bounds)
                    .map_err(|e| e.to_string())?
                    .value;
            sv.delta_isp = Some(d);
            if let Some(s) = &case.signals {
                let base = isp_delta_base_case(&case.params, s).map_err(|e| e.to_string())?;
                let ryan = ryan_isp_delta(&case.params, s).map_err(|e| e.to_string())?;
                sv.delta_ryan = Some(ryan);
                // Larger δ is tighter.
                h2h.push((1, h2h_min(-ryan, -base)));
            }
        }
        Family::L2 => l2_formulas(case, &us, &ys, ts, &mut sv, h2h)?,
        Family::General => {}
    }
    Ok(sv)
}

/// The $\mathcal L_2$ family's gains: Theorem 2 after scaling, Theorem 1, and in the base case
/// the scalar-scheduling formula against [Forbes–Damaren].
fn l2_formulas(
    case: &Case,
    us: &[&Schedule],
    ys: &[&Schedule],
    ts: &TheoremSettings,
    sv: &mut SectionV,
    h2h: &mut Vec<(usize, H2h)>,
) -> Result<(), String> {
    let max = |v: &[f64]| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sbu = sigma_bar_sum(us, &ts.bounds)
        .map_err(|e| e.to_string())?
        .value;
    let gmax = max(&case.params);
    sv.gamma_l2_t2 = Some(sv.sbp * sbu.sqrt() * gmax);
    let n = case.parts.len() as f64;
    let mut r = 0.0;
    for (i, gi) in case.params.iter().enumerate() {
        let sy = sigma_bar(ys[i], &ts.bounds)
            .map_err(|e| e.to_string())?
            .value;
        let su = sigma_bar(us[i], &ts.bounds)
            .map_err(|e| e.to_string())?
            .value;
        r += gi * gi * sy * sy * su * su;
    }
    sv.gamma_l2_t1 = Some((n * r).sqrt());
    if let Some(s) = &case.signals {
        let eq = l2_gamma_base_case(&case.params, s).map_err(|e| e.to_string())?;
        let fd = forbes_damaren_gamma(&case.params, s).map_err(|e| e.to_string())?;
        sv.gamma_fd = Some(fd);
        h2h.push((2, h2h_min(eq, fd)));
    }
    Ok(())
}

/// Frozen case: every bound against the certified bracket of the frozen LTI system's index.
fn frozen_samples(
    case: &Case,
    tb: &TheoremBounds,
    sv: &SectionV,
    out: &mut Samples,
    f: &mut Vec<Finding>,
) -> Result<(), String> {
    let ks = KypSettings::default();
    let sys = frozen_system(&case.parts)?;
    let l2 = if case.family == Family::Isp {
        None
    } else {
        Some(idx(&sys, IndexKind::L2Gain, &ks))
    };
    match case.family {
        Family::General => {
            let (s, r) = (tb.s.clone(), tb.conclusion.r().clone());
            let br = idx(&sys, IndexKind::MaxQ { s, r }, &ks);
            out.max(
                "eps_theorem2",
                "ε of Theorem 2 / best ε with Theorem 2's S, R (MaxQ)",
                tb.eps,
                &br,
                f,
            );
            let (q, s) = (tb.conclusion.q().clone(), tb.s.clone());
            let br = idx(&sys, IndexKind::MinR { q, s }, &ks);
            out.min(
                "delta_lemma3",
                "δ of Lemma 3 vs best R = ρI with Theorem 2's Q, S (MinR); conservatism factor",
                tb.delta,
                &br,
                f,
            );
        }
        Family::Osp => {
            let br = idx(&sys, IndexKind::Osp, &ks);
            if let Some(e) = sv.eps_osp {
                let desc = "eqn:QSR_epsilon_OSP / best OSP ε";
                out.max("eps_osp_theorem2", desc, e, &br, f);
            }
        }
        Family::Isp => {
            let br = idx(&sys, IndexKind::Isp, &ks);
            if let Some(d) = sv.delta_isp {
                let desc = "eqn:QSR_delta_ISP_not_strictly_active / best ISP δ";
                out.max("delta_isp_theorem2", desc, d, &br, f);
            }
            if let Some(d) = sv.delta_ryan {
                let desc = "eqn:ryans_delta_ISP / best ISP δ (base case)";
                out.max("delta_isp_ryan", desc, d, &br, f);
            }
        }
        Family::L2 => {
            let Some(br) = l2.as_ref() else {
                return Err("L2 gain not computed".into());
            };
            frozen_l2_samples(sv, br, out, f);
        }
    }
    // For the L2 family the implied gains are the Section V formulas above.
    if let (Some(br), false) = (&l2, case.family == Family::L2) {
        frozen_implied_gains(tb, br, out, f);
    }
    Ok(())
}

/// Frozen case outside the $\mathcal L_2$ family: the gains implied by Theorem 1's and
/// Theorem 2's supplies against the frozen system's gain.
fn frozen_implied_gains(
    tb: &TheoremBounds,
    br: &BracketResult,
    out: &mut Samples,
    f: &mut Vec<Finding>,
) {
    for (name, desc, v) in [
        (
            "gamma_theorem2",
            "L2 gain implied by Theorem 2's supply / L2 gain",
            tb.gamma2,
        ),
        (
            "gamma_theorem1",
            "L2 gain implied by Theorem 1's supply / L2 gain",
            tb.gamma1,
        ),
    ] {
        if let Some(v) = v {
            out.min(name, desc, v, br, f);
        }
    }
}

/// Frozen $\mathcal L_2$ family: the Section V gains against the frozen system's gain.
fn frozen_l2_samples(sv: &SectionV, br: &BracketResult, out: &mut Samples, f: &mut Vec<Finding>) {
    for (name, desc, v) in [
        (
            "gamma_l2_theorem2",
            "γ of eqn:QSR_finite_L2_after_scaling / L2 gain",
            sv.gamma_l2_t2,
        ),
        (
            "gamma_l2_theorem1",
            "γ of eqn:QSR_finite_L2_using_theorem_1_general / L2 gain",
            sv.gamma_l2_t1,
        ),
        (
            "gamma_l2_forbes_damaren",
            "[Forbes_Damaren] γ / L2 gain (base case)",
            sv.gamma_fd,
        ),
    ] {
        if let Some(v) = v {
            out.min(name, desc, v, br, f);
        }
    }
}

/// Time-varying case on which the checker runs: each bound against the exact checker's
/// bisection of the same quantity with the theorem's own storage.
fn checker_samples(
    case: &Case,
    tb: &TheoremBounds,
    sv: &SectionV,
    out: &mut Samples,
    f: &mut Vec<Finding>,
) -> Result<(), String> {
    let plant = checker_plant(&case.parts)?;
    let cs = CheckerSettings {
        replay_substeps: 1,
        ..CheckerSettings::default()
    };
    let w1 = vec![1.0; case.parts.len()];
    let (nu, ny) = (tb.s.ncols(), tb.s.nrows());
    let eye_u = DMatrix::<f64>::identity(nu, nu);
    let eye_y = DMatrix::<f64>::identity(ny, ny);
    let passes = |sup: Result<SupplyRate, SupplyError>, w: &[f64]| -> Result<bool, String> {
        let sup = sup.map_err(|e| e.to_string())?;
        Ok(check(&plant, &sup, w, &cs)
            .map_err(|e| e.to_string())?
            .holds)
    };
    match case.family {
        Family::General => {
            let (s, r, q) = (&tb.s, tb.conclusion.r(), tb.conclusion.q());
            let res = bisect(tb.eps, true, |e| {
                passes(SupplyRate::new(&eye_y * -e, s.clone(), r.clone()), &w1)
            });
            out.checked("eps_theorem2", "ε of Theorem 2 / largest ε the exact checker accepts with Theorem 2's S, R and storage", Side::AtMostOne, tb.eps, res, f);
            let res = bisect(tb.delta, false, |d| {
                passes(SupplyRate::new(q.clone(), s.clone(), &eye_u * d), &w1)
            });
            out.checked("delta_lemma3", "δ of Lemma 3 vs smallest δ the exact checker accepts with Theorem 2's Q, S and storage; conservatism factor", Side::AtLeastOne, tb.delta, res, f);
        }
        Family::Osp => {
            let e = sv.eps_osp.ok_or("missing OSP ε")?;
            let r = bisect(e, true, |x| passes(SupplyRate::osp(nu, x), &w1));
            out.checked(
                "eps_osp_theorem2",
                "eqn:QSR_epsilon_OSP / largest OSP ε the exact checker accepts with storage ΣV_i",
                Side::AtMostOne,
                e,
                r,
                f,
            );
        }
        Family::Isp => {
            let d = sv.delta_isp.ok_or("missing ISP δ")?;
            let r = if d > 0.0 {
                bisect(d, true, |x| passes(SupplyRate::isp(nu, x), &w1))
            } else {
                Ok(Some(f64::INFINITY))
            };
            out.checked("delta_isp_theorem2", "eqn:QSR_delta_ISP_not_strictly_active / largest ISP δ the exact checker accepts with storage ΣV_i", Side::AtMostOne, d, r, f);
        }
        Family::L2 => {
            // Theorem 2 scaled by σ̄_Ψ² (eqn:QSR_finite_L2_after_scaling): storage σ̄_Ψ² ΣV_i.
            let gam = sv.gamma_l2_t2.ok_or("missing L2 γ")?;
            let w = vec![sv.sbp * sv.sbp; case.parts.len()];
            let r = bisect(gam * gam, false, |g2| {
                passes(
                    SupplyRate::new(-eye_y.clone(), DMatrix::zeros(ny, nu), &eye_u * g2),
                    &w,
                )
            })
            .map(|o| o.map(|g2| g2.max(0.0).sqrt()));
            out.checked("gamma_l2_theorem2", "γ of eqn:QSR_finite_L2_after_scaling / smallest γ the exact checker accepts with storage σ̄_Ψ²ΣV_i", Side::AtLeastOne, gam, r, f);
        }
    }
    Ok(())
}

fn h2h_min(first: f64, second: f64) -> H2h {
    let scale = first.abs().max(second.abs());
    if (first - second).abs() <= TIE_RTOL * scale {
        H2h::Tie
    } else if first < second {
        H2h::First
    } else {
        H2h::Second
    }
}

fn corollary_name(c: CorollaryCase) -> &'static str {
    match c {
        CorollaryCase::NonNegative => "1 (δ ≥ 0)",
        CorollaryCase::Positive => "1.1 (δ > 0)",
        CorollaryCase::NonPositive => "2 (δ ≤ 0)",
        CorollaryCase::Negative => "2.1 (δ < 0)",
        CorollaryCase::Zero => "3 (δ = 0)",
        CorollaryCase::Undetermined => "undetermined",
    }
}
