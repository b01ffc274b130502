//! Lemma `lemma:QSR-Dissipative_of_GS_wrt_R`.
//!
//! **Statement.** $\sum_i\langle u_i, R_iu_i\rangle_T\le\langle u, Ru\rangle_T$ with
//! $R = \delta\mathbf{1}$, $\delta = \delta_{\max}\bar\sigma_u - \delta_{\min}\bar\nu_u$
//! (eq. `eqn:QSR_R`), $\delta_i = |\lambda_{\max}(R_i)|$, $\delta_{\max} = \max_{\mathcal{R}_{>0}}\delta_i$,
//! $\delta_{\min} = \min_{\mathcal{R}_{<0}}\delta_i$, $\bar\sigma_u =
//! \sup_t\sum_{\mathcal{R}_{>0}}\sigma_{u,i}^2$,
//! $\bar\nu_u = \inf_t\sum_{\mathcal{R}_{<0}}\nu_{u,i}^2$, sets from eq. `eqn:R_sets`.
//!
//! **Proof outline, checked.** Rayleigh gives $\lambda_{\max}(R_i)\|\Phi_{u,i}u\|^2$. For
//! $i\in\mathcal{R}_{>0}$: $\lambda_{\max}(R_i)\le\delta_{\max}$ and $\|\Phi_{u,i}u\|^2\ge0$, so
//! $\sum_{\mathcal{R}_{>0}}\lambda_{\max}(R_i)\|\Phi_{u,i}u\|^2\le\delta_{\max}\int\sum\sigma_{u,i}^2\|u\|^2
//! \le\delta_{\max}\bar\sigma_u\|u\|^2$: sound ($\bar\sigma_u$ is a sup of a *sum of squares*,
//! matching $\sum\|\Phi_{u,i}u\|^2$, not a square of a sup). For $i\in\mathcal{R}_{<0}$:
//! $\lambda_{\max}(R_i) = -\delta_i\le-\delta_{\min}$ and $\|\Phi_{u,i}u\|^2\ge\nu_{u,i}^2\|u\|^2$: sound.
//! Empty sets contribute 0 (empty sums). Pointwise form, checked per sample by
//! [`crate::checker::pointwise::lemma3_pointwise`]:
//! $\sum_i\Phi_{u,i}^\top R_i\Phi_{u,i}\preceq\delta\mathbf{1}$.
//!
//! The sets use the *exact* sign of $\lambda_{\max}(R_i)$: putting a tiny positive value in
//! $\mathcal{R}_0$ would drop a positive term and be unsound.

use nalgebra::DMatrix;

use super::{check_magnitude, dims, ScheduledSubsystem, TheoremError, TheoremSettings};
use crate::linalg::lambda_max;
use crate::scheduling::{nu_bar_sum, sigma_bar_sum, Bound, Schedule};

/// Membership of $\mathcal{R}_{>0}$, $\mathcal{R}_{<0}$, $\mathcal{R}_0$.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RSign {
    /// $\lambda_{\max}(R_i) > 0$.
    Positive,
    /// $\lambda_{\max}(R_i) < 0$.
    Negative,
    /// $\lambda_{\max}(R_i) = 0$.
    Zero,
}

/// Result of Lemma 3 (no hypotheses beyond consistent dimensions).
#[derive(Debug, Clone)]
pub struct Lemma3 {
    /// $\lambda_{\max}(R_i)$.
    pub lambda_max_r: Vec<f64>,
    /// Set membership of each $i$.
    pub signs: Vec<RSign>,
    /// $\delta_{\max}$ (0 if $\mathcal{R}_{>0} = \varnothing$).
    pub delta_max: f64,
    /// $\delta_{\min}$ (0 if $\mathcal{R}_{<0} = \varnothing$).
    pub delta_min: f64,
    /// $\bar\sigma_u$ (upper bound).
    pub sigma_bar_u: Bound,
    /// $\bar\nu_u$ (lower bound).
    pub nu_bar_u: Bound,
    /// $\delta$.
    pub delta: f64,
    /// $R = \delta\mathbf{1}$.
    pub r: DMatrix<f64>,
}

/// Lemma 3: $R = \delta\mathbf 1$ with $\delta = \delta_{\max}\bar\sigma_u -
/// \delta_{\min}\bar\nu_u$.
///
/// # Errors
///
/// [`TheoremError::Empty`] without subsystems, [`TheoremError::Dimension`] for sizes that do
/// not fit, and [`TheoremError::Schedule`] when a bound cannot be computed.
///
/// ```
/// use qsr_sched::generators::instances::theorem2_instance;
/// use qsr_sched::theorems::{lemma3, TheoremSettings};
///
/// let inst = theorem2_instance(7, 2, 2, 2, 3, true, true);
/// let l = lemma3(&inst.subs, &TheoremSettings::default())?;
/// assert_eq!(l.r.nrows(), 2);
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn lemma3(
    subsystems: &[ScheduledSubsystem],
    settings: &TheoremSettings,
) -> Result<Lemma3, TheoremError> {
    let (nu, _) = dims(subsystems)?;
    let lambda_max_r: Vec<f64> = subsystems
        .iter()
        .map(|s| lambda_max(s.supply.r()))
        .collect();
    let signs: Vec<RSign> = lambda_max_r
        .iter()
        .map(|&l| {
            if l > 0.0 {
                RSign::Positive
            } else if l < 0.0 {
                RSign::Negative
            } else {
                RSign::Zero
            }
        })
        .collect();
    let pos: Vec<&Schedule> = subsystems
        .iter()
        .zip(&signs)
        .filter(|(_, s)| **s == RSign::Positive)
        .map(|(s, _)| &s.phi_u)
        .collect();
    let neg: Vec<&Schedule> = subsystems
        .iter()
        .zip(&signs)
        .filter(|(_, s)| **s == RSign::Negative)
        .map(|(s, _)| &s.phi_u)
        .collect();
    let delta_max = lambda_max_r
        .iter()
        .zip(&signs)
        .filter(|(_, s)| **s == RSign::Positive)
        .map(|(l, _)| *l)
        .fold(0.0, f64::max);
    let delta_min = lambda_max_r
        .iter()
        .zip(&signs)
        .filter(|(_, s)| **s == RSign::Negative)
        .map(|(l, _)| -*l)
        .fold(f64::INFINITY, f64::min);
    let delta_min = if delta_min.is_finite() {
        delta_min
    } else {
        0.0
    };
    let sigma_bar_u = sigma_bar_sum(&pos, &settings.bounds)?;
    let nu_bar_u = nu_bar_sum(&neg, &settings.bounds)?;
    // σ̄_u is a sum of squares: its root is the schedules' magnitude. ν̄_u needs no check: a
    // small one (a nearly singular Φ_u,i at some t) is data, an underflow in δ_min·ν̄_u raises
    // δ (the safe side), and an overflow makes R non-finite, which `SupplyRate::new` refuses.
    check_magnitude("σ̄_u^(1/2)", None, sigma_bar_u.value.sqrt())?;
    let delta = delta_max * sigma_bar_u.value - delta_min * nu_bar_u.value;
    Ok(Lemma3 {
        lambda_max_r,
        signs,
        delta_max,
        delta_min,
        sigma_bar_u,
        nu_bar_u,
        delta,
        r: DMatrix::identity(nu, nu) * delta,
    })
}
