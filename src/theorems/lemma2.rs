//! Lemma `lemma:QSR-Dissipative_of_GS_wrt_Q`.
//!
//! **Statement.** If every $Q_i\preceq 0$ and the output schedules are active, then
//! $\sum_i\langle y_i, Q_iy_i\rangle_T \le \langle y, Qy\rangle_T$ with $Q = -\varepsilon\mathbf{1}$,
//! $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$ (eq. `eqn:Q_epsilon`),
//! $\varepsilon_i = -\lambda_{\max}(Q_i)$, $\Psi = [\Phi_{y,1}\cdots\Phi_{y,N}]$
//! (`eqn:augmented_matrcies_for_Q`).
//!
//! **Proof outline.** Rayleigh, $\varepsilon_i\ge\varepsilon_{\min}$, and
//! $\|y(t)\|^2 = \|\Psi(t)\upsilon(t)\|^2\le\bar\sigma_\Psi^2\|\upsilon(t)\|^2$. It is a pointwise
//! matrix inequality: $\operatorname{blkdiag}(Q_i) + \varepsilon\Psi(t)^\top\Psi(t)\preceq 0$ for
//! every $t$ (checked per sample by [`crate::checker::pointwise::lemma2_pointwise`]).
//!
//! **Remark.** The proof divides by $\sigma_\Psi(t)$ pointwise, hence "active"; the bound
//! $\|\Psi\upsilon\|^2\le\bar\sigma_\Psi^2\|\upsilon\|^2$ needs only $\bar\sigma_\Psi > 0$, so the
//! hypothesis is sufficient but stronger than necessary. It is checked as stated. When
//! $\varepsilon_{\min} = 0$ the conclusion is $Q = 0$ and activity is not needed (the paper's
//! remark in Section V's passive case); the hypothesis is then reported as holding.

use nalgebra::DMatrix;

use super::hypothesis::failed;
use super::{
    check_magnitude, dims, hyp_q_negative_semidefinite, CheckedHypothesis, Hypothesis,
    ScheduledSubsystem, TheoremError, TheoremSettings,
};
use crate::scheduling::{activity, sigma_bar_psi, Bound, Schedule};

/// Result of Lemma 2.
#[derive(Debug, Clone)]
pub struct Lemma2 {
    /// Checked hypotheses.
    pub hypotheses: Vec<CheckedHypothesis>,
    /// All hold.
    pub applies: bool,
    /// The failing hypotheses, with their measured values.
    pub failed: Vec<Hypothesis>,
    /// $Q = -\varepsilon\mathbf{1}$, when `applies`.
    pub q: Option<DMatrix<f64>>,
    /// $\varepsilon_i = \max(0, -\lambda_{\max}(Q_i))$.
    pub epsilons: Vec<f64>,
    /// $\varepsilon_{\min}$.
    pub epsilon_min: f64,
    /// $\bar\sigma_\Psi$ (upper bound).
    pub sigma_bar_psi: Bound,
    /// $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$ (0 when $\varepsilon_{\min} = 0$).
    pub epsilon: f64,
}

/// Lemma 2: $Q = -\varepsilon\mathbf 1$ with $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$.
///
/// # Errors
///
/// [`TheoremError::Empty`] without subsystems, [`TheoremError::Dimension`] when a supply or a
/// schedule does not have the common $n_u$, $n_y$, and [`TheoremError::Schedule`] when a bound
/// or the pseudo-commutation test cannot be computed. A hypothesis that fails is not an error:
/// it is listed in `failed`.
///
/// ```
/// use qsr_sched::generators::instances::theorem2_instance;
/// use qsr_sched::theorems::{lemma2, TheoremSettings};
///
/// let inst = theorem2_instance(7, 2, 2, 2, 3, true, true);
/// let l = lemma2(&inst.subs, &TheoremSettings::default())?;
/// assert!(l.applies && l.epsilon >= 0.0);
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn lemma2(
    subsystems: &[ScheduledSubsystem],
    settings: &TheoremSettings,
) -> Result<Lemma2, TheoremError> {
    let (_, ny) = dims(subsystems)?;
    let mut hypotheses = Vec::new();
    let mut epsilons = Vec::new();
    for (i, s) in subsystems.iter().enumerate() {
        let (h, l) = hyp_q_negative_semidefinite(i, s.supply.q());
        hypotheses.push(h);
        epsilons.push((-l).max(0.0));
    }
    let epsilon_min = epsilons.iter().copied().fold(f64::INFINITY, f64::min);
    let ys: Vec<&Schedule> = subsystems.iter().map(|s| &s.phi_y).collect();
    let act = activity(&ys, &settings.bounds)?;
    let sbp = sigma_bar_psi(&ys, &settings.bounds)?;
    check_magnitude("σ̄_Ψ", None, sbp.value)?;
    hypotheses.push(CheckedHypothesis {
        hypothesis: Hypothesis::OutputSchedulesActive {
            inactive_at: act.inactive_at,
            epsilon_min,
        },
        holds: act.active || epsilon_min == 0.0,
        exact: act.exact,
    });
    let epsilon = if epsilon_min == 0.0 {
        0.0
    } else {
        epsilon_min / sbp.value.powi(2)
    };
    let failed = failed(&hypotheses);
    let applies = failed.is_empty();
    let q = applies.then(|| DMatrix::identity(ny, ny) * -epsilon);
    Ok(Lemma2 {
        hypotheses,
        applies,
        failed,
        q,
        epsilons,
        epsilon_min,
        sigma_bar_psi: sbp,
        epsilon,
    })
}
