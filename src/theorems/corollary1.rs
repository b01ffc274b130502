//! Corollary `col:QSR-Dissipative_of_GS_wrt_R`: the sign of Lemma 3's $\delta$.
//!
//! 1. $\mathcal{R}_{>0}\ne\varnothing$, $\mathcal{R}_{<0}=\varnothing$ ⇒ $\delta\ge 0$;
//!    1.1 and $\exists t, i\in\mathcal{R}_{>0}: \Phi_{u,i}(t)\ne 0$ ⇒ $\delta > 0$.
//! 2. $\mathcal{R}_{>0}=\varnothing$, $\mathcal{R}_{<0}\ne\varnothing$ ⇒ $\delta\le 0$;
//!    2.1 and $\mathcal{R}_{<0}\cap\mathcal{F}_u(t)\ne\varnothing\ \forall t$ ⇒ $\delta < 0$.
//! 3. both empty ⇒ $\delta = 0$. Otherwise (both non-empty) the sign is not determined.
//!
//! **Proof outline.** Read off $\delta = \delta_{\max}\bar\sigma_u - \delta_{\min}\bar\nu_u$ with
//! empty sums zero. **Caveat on 2.1:** "$\mathcal{F}_u(t)\ne\varnothing$ for all $t$" gives
//! $\sum\nu_{u,i}^2(t) > 0$ at every $t$, not $\inf_t > 0$: on $t\in\mathbb{R}_{\ge0}$,
//! $\Phi_{u,1}(t) = e^{-t}\mathbf{1}$ is strongly active for all $t$ and $\bar\nu_u = 0$, so
//! $\delta = 0$, not $< 0$. On a sampled (finitely-valued) schedule the infimum is a minimum and
//! the claim holds; on continuous schedules over a compact horizon it holds when the schedule is
//! continuous. Here case 2.1 is decided by the certified lower bound $\bar\nu_u > 0$ where the
//! schedules are not sampled.

use super::lemma3::{lemma3, Lemma3, RSign};
use super::{ScheduledSubsystem, TheoremError, TheoremSettings};
use crate::scheduling::{activity, sigma_bar_sum, Schedule};

/// Which case of Corollary 1 the data fall in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum CorollaryCase {
    /// Case 1: $\delta \ge 0$.
    NonNegative,
    /// Case 1.1: $\delta > 0$.
    Positive,
    /// Case 2: $\delta \le 0$.
    NonPositive,
    /// Case 2.1: $\delta < 0$.
    Negative,
    /// Case 3: $\delta = 0$.
    Zero,
    /// Both sets non-empty: no sign claimed.
    Undetermined,
}

/// Result of Corollary 1.
#[derive(Debug, Clone)]
pub struct Corollary1 {
    /// The case decided from the data.
    pub case: CorollaryCase,
    /// Lemma 3's result ($\delta$ and intermediates).
    pub lemma3: Lemma3,
    /// The computed $\delta$ has the sign the case claims.
    pub consistent: bool,
}

/// Corollary 1: the sign of Lemma 3's $\delta$ decided from the data.
///
/// # Errors
///
/// Those of [`lemma3`](super::lemma3()) and of the bounds it evaluates.
///
/// ```
/// use qsr_sched::generators::instances::theorem2_instance;
/// use qsr_sched::theorems::{corollary1, TheoremSettings};
///
/// let inst = theorem2_instance(7, 2, 2, 2, 3, true, true);
/// let c = corollary1(&inst.subs, &TheoremSettings::default())?;
/// assert!(c.consistent);
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn corollary1(
    subsystems: &[ScheduledSubsystem],
    settings: &TheoremSettings,
) -> Result<Corollary1, TheoremError> {
    let l3 = lemma3(subsystems, settings)?;
    let has = |s: RSign| l3.signs.contains(&s);
    let sel = |s: RSign| -> Vec<&Schedule> {
        subsystems
            .iter()
            .zip(&l3.signs)
            .filter(|(_, x)| **x == s)
            .map(|(x, _)| &x.phi_u)
            .collect()
    };
    let case = match (has(RSign::Positive), has(RSign::Negative)) {
        (true, false) => {
            // 1.1: some Φ_u,i nonzero somewhere ⇔ the sampled sup of Σσ² is positive.
            // Lemma 3 checked the magnitude of this sum (the same schedules).
            let b = sigma_bar_sum(&sel(RSign::Positive), &settings.bounds)?;
            if b.value - b.certified_margin > 0.0 {
                CorollaryCase::Positive
            } else {
                CorollaryCase::NonNegative
            }
        }
        (false, true) => {
            let neg = sel(RSign::Negative);
            let act = activity(&neg, &settings.bounds)?;
            if act.strongly_active && (act.exact || l3.nu_bar_u.value > 0.0) {
                CorollaryCase::Negative
            } else {
                CorollaryCase::NonPositive
            }
        }
        (false, false) => CorollaryCase::Zero,
        (true, true) => CorollaryCase::Undetermined,
    };
    let d = l3.delta;
    let consistent = match case {
        CorollaryCase::NonNegative => d >= 0.0,
        CorollaryCase::Positive => d > 0.0,
        CorollaryCase::NonPositive => d <= 0.0,
        CorollaryCase::Negative => d < 0.0,
        CorollaryCase::Zero => d == 0.0,
        CorollaryCase::Undetermined => true,
    };
    Ok(Corollary1 {
        case,
        lemma3: l3,
        consistent,
    })
}
