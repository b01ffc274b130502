//! Lemma `lemma:QSR-Dissipativity_of_subsystem_i`.
//!
//! **Statement.** If $\mathcal{G}_i$ is QSR-dissipative with $Q_i \prec 0$, $S_i$, $R_i$ and
//! $\Phi_{y,i}^\top S_i = S_i\Phi_{u,i}$, then $\bar{\mathcal{G}}_i: u\mapsto\bar y_i$ is
//! QSR-dissipative with (eq. `eqn:QSR_per_subsystem_Qi_Si_Ri`)
//! $\bar Q_i = -\varepsilon_i\mathbf{1}$, $\bar S_i = \bar\sigma_{y,i}^2S_i$, $\bar R_i = \delta_i\mathbf{1}$
//! and storage $\bar\sigma_{y,i}^2V_i$, where $\varepsilon_i = -\lambda_{\max}(Q_i)$
//! (`eqn:QSR_per_subsystem_epsilon`), $\bar\sigma_{y,i}$ from `eqn:QSR_bar_sigma_y` and
//! $\delta_i$ from `eqn:QSR_delta_i`: $\lambda_{\max}(R_i)\bar\sigma_{y,i}^2\bar\sigma_{u,i}^2$ if
//! $\lambda_{\max}(R_i) > 0$, else $\lambda_{\max}(R_i)\bar\sigma_{y,i}^2\bar\nu_{u,i}^2$.
//!
//! **Proof outline** (checked step by step). Rayleigh on $Q_i$, $R_i$; pseudo-commutation moves
//! $\Phi_{u,i}$ across $S_i$: $\langle y_i, S_i\Phi_{u,i}u\rangle = \langle\Phi_{y,i}y_i, S_iu\rangle$;
//! $\|\bar y_i\|^2 \le \bar\sigma_{y,i}^2\|y_i\|^2$ with $\lambda_{\max}(Q_i) < 0$ turns
//! $\lambda_{\max}(Q_i)\|y_i\|^2$ into $\lambda_{\max}(Q_i)\|\bar y_i\|^2/\bar\sigma_{y,i}^2$;
//! multiply by $\bar\sigma_{y,i}^2 > 0$; bound $\lambda_{\max}(R_i)\|\Phi_{u,i}u\|^2$ by
//! $\bar\sigma_{u,i}^2$ (positive sign) or $\bar\nu_{u,i}^2$ (non-positive sign). Sound as
//! printed. The division needs $\bar\sigma_{y,i} > 0$, a hypothesis here (the paper argues
//! it "by design"). Any upper bound on $\bar\sigma_{y,i},\bar\sigma_{u,i}$ and lower bound on
//! $\bar\nu_{u,i}$ keeps every step valid.

use super::hypothesis::failed;
use super::{
    check_magnitude, dims, hyp_pseudo_commute, hyp_q_negative_definite, scalar_supply,
    CheckedHypothesis, Hypothesis, ScheduledSubsystem, TheoremError, TheoremSettings,
};
use crate::linalg::lambda_max;
use crate::scheduling::{nu_bar, sigma_bar, Bound};
use crate::supply::SupplyRate;

/// Result of Lemma 1 for one subsystem.
#[derive(Debug, Clone)]
pub struct Lemma1 {
    /// Checked hypotheses.
    pub hypotheses: Vec<CheckedHypothesis>,
    /// All hypotheses hold.
    pub applies: bool,
    /// The failing hypotheses, with their measured values.
    pub failed: Vec<Hypothesis>,
    /// $(\bar Q_i, \bar S_i, \bar R_i)$ when `applies`.
    pub conclusion: Option<SupplyRate>,
    /// Storage $\bar\sigma_{y,i}^2 V_i$ as the weight $[\bar\sigma_{y,i}^2]$, when `applies`.
    pub storage_weights: Option<Vec<f64>>,
    /// $\lambda_{\max}(Q_i)$.
    pub lambda_max_q: f64,
    /// $\varepsilon_i = -\lambda_{\max}(Q_i)$.
    pub epsilon: f64,
    /// $\lambda_{\max}(R_i)$.
    pub lambda_max_r: f64,
    /// $\bar\sigma_{y,i}$ (upper bound).
    pub sigma_bar_y: Bound,
    /// $\bar\sigma_{u,i}$ (upper bound).
    pub sigma_bar_u: Bound,
    /// $\bar\nu_{u,i}$ (lower bound).
    pub nu_bar_u: Bound,
    /// $\delta_i$.
    pub delta: f64,
}

/// Lemma 1 for `sub` (its index `index` is only used to name it in the hypotheses).
///
/// # Errors
///
/// [`TheoremError::Dimension`] when a supply or a
/// schedule does not have the common $n_u$, $n_y$, and [`TheoremError::Schedule`] when a bound
/// or the pseudo-commutation test cannot be computed. A hypothesis that fails is not an error:
/// it is listed in `failed`.
///
/// ```
/// use qsr_sched::generators::instances::theorem1_instance;
/// use qsr_sched::theorems::{lemma1, TheoremSettings};
///
/// // Q_i ≺ 0 and schedules that pseudo-commute with S_i: the lemma applies.
/// let inst = theorem1_instance(7, 1, 2, 2, 3);
/// let l = lemma1(&inst.subs[0], 0, &TheoremSettings::default())?;
/// assert!(l.applies && l.failed.is_empty() && l.epsilon > 0.0);
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn lemma1(
    sub: &ScheduledSubsystem,
    index: usize,
    settings: &TheoremSettings,
) -> Result<Lemma1, TheoremError> {
    let (nu, ny) = dims(std::slice::from_ref(sub)).map_err(|e| e.for_subsystem(index))?;
    let (q, s, r) = (sub.supply.q(), sub.supply.s(), sub.supply.r());
    let (hq, lq) = hyp_q_negative_definite(index, q);
    let hc = hyp_pseudo_commute(index, sub, s, settings)?;
    let sigma_bar_y = sigma_bar(&sub.phi_y, &settings.bounds)?;
    let sigma_bar_u = sigma_bar(&sub.phi_u, &settings.bounds)?;
    let nu_bar_u = nu_bar(&sub.phi_u, &settings.bounds)?;
    check_magnitude("σ̄_y,i", Some(index), sigma_bar_y.value)?;
    check_magnitude("σ̄_u,i", Some(index), sigma_bar_u.value)?;
    let hs = CheckedHypothesis {
        hypothesis: Hypothesis::OutputScheduleNonzero {
            subsystem: index,
            sigma_bar_y: sigma_bar_y.value,
        },
        holds: sigma_bar_y.value > 0.0,
        exact: sigma_bar_y.exact,
    };
    let lr = lambda_max(r);
    let sy2 = sigma_bar_y.value.powi(2);
    // Exact sign test: a tiny positive λ_max(R_i) must use σ̄_u (the sound branch).
    let delta = if lr > 0.0 {
        lr * sy2 * sigma_bar_u.value.powi(2)
    } else {
        lr * sy2 * nu_bar_u.value.powi(2)
    };
    let hypotheses = vec![hq, hc, hs];
    let failed = failed(&hypotheses);
    let applies = failed.is_empty();
    let epsilon = -lq;
    let (conclusion, storage_weights) = if applies {
        (
            Some(scalar_supply(ny, nu, -epsilon, s * sy2, delta)?),
            Some(vec![sy2]),
        )
    } else {
        (None, None)
    };
    Ok(Lemma1 {
        hypotheses,
        applies,
        failed,
        conclusion,
        storage_weights,
        lambda_max_q: lq,
        epsilon,
        lambda_max_r: lr,
        sigma_bar_y,
        sigma_bar_u,
        nu_bar_u,
        delta,
    })
}
