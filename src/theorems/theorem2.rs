//! Theorem `theorem:2` (Case 2: every $Q_i\preceq 0$, common $S_i = S$).
//!
//! **Statement.** If every $\mathcal{G}_i$ is QSR-dissipative with $Q_i\preceq0$, $S_i = S$,
//! $R_i$, the output schedules are active and every pair pseudo-commutes with $S$, then
//! $\bar{\mathcal{G}}$ is QSR-dissipative with $Q = -\varepsilon\mathbf{1}$ (Lemma 2), $S$, and
//! $R = \delta\mathbf{1}$ (Lemma 3), storage $\tilde V = \sum_iV_i$.
//!
//! **Proof outline.** Sum the $N$ inequalities (`eqn:th2_start`); pseudo-commutation turns
//! $\sum_i\langle y_i, S\Phi_{u,i}u\rangle$ into $\langle\sum_i\Phi_{y,i}y_i, Su\rangle = \langle y, Su\rangle$
//! (`eqn:th2_S_y_to_u`) — this is where a *common* $S$ is essential; Lemmas 2 and 3 bound the
//! other two sums. Sound as printed.

use nalgebra::DMatrix;

use super::hypothesis::failed;
use super::lemma2::{lemma2, Lemma2};
use super::lemma3::{lemma3, Lemma3};
use super::{
    dims, hyp_pseudo_commute, CheckedHypothesis, Hypothesis, ScheduledSubsystem, TheoremError,
    TheoremSettings,
};
use crate::linalg::{max_abs, norm2};
use crate::supply::SupplyRate;
use crate::tolerance::{scaled, RANK_RTOL};

/// Result of Theorem 2.
#[derive(Debug, Clone)]
pub struct Theorem2 {
    /// Checked hypotheses (Lemma 2's, common $S$, pseudo-commutation).
    pub hypotheses: Vec<CheckedHypothesis>,
    /// All hold.
    pub applies: bool,
    /// The failing hypotheses, with their measured values.
    pub failed: Vec<Hypothesis>,
    /// $(-\varepsilon\mathbf{1}, S, \delta\mathbf{1})$, when `applies`.
    pub conclusion: Option<SupplyRate>,
    /// $w_i = 1$, when `applies`.
    pub storage_weights: Option<Vec<f64>>,
    /// Lemma 2 ($\varepsilon_i$, $\varepsilon_{\min}$, $\bar\sigma_\Psi$, $\varepsilon$).
    pub lemma2: Lemma2,
    /// Lemma 3 (sets, $\delta_{\max}$, $\delta_{\min}$, $\bar\sigma_u$, $\bar\nu_u$, $\delta$).
    pub lemma3: Lemma3,
    /// The common $S$ (that of subsystem 0).
    pub s: DMatrix<f64>,
}

/// Theorem 2: $(-\varepsilon\mathbf 1, S, \delta\mathbf 1)$ with storage $\sum_i V_i$, or the
/// failed hypotheses.
///
/// # Errors
///
/// [`TheoremError::Empty`] without subsystems, [`TheoremError::Dimension`] when a supply or a
/// schedule does not have the common $n_u$, $n_y$, and [`TheoremError::Schedule`] when a bound
/// or the pseudo-commutation test cannot be computed. A hypothesis that fails is not an error:
/// it is listed in `failed`. A [`TheoremError::Supply`] if the conclusion cannot be
/// formed (a non-finite $\varepsilon$ or $\delta$).
///
/// ```
/// use qsr_sched::generators::instances::theorem2_instance;
/// use qsr_sched::theorems::{theorem2, Hypothesis, TheoremSettings};
///
/// // Q_i ⪯ 0 and a common S, but the schedules do not pseudo-commute with it.
/// let inst = theorem2_instance(7, 2, 2, 2, 3, true, false);
/// let t = theorem2(&inst.subs, &TheoremSettings::default())?;
/// if !t.applies {
///     assert!(t.failed.iter().all(|h| matches!(h, Hypothesis::PseudoCommute { .. })));
/// }
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn theorem2(
    subsystems: &[ScheduledSubsystem],
    settings: &TheoremSettings,
) -> Result<Theorem2, TheoremError> {
    let (nu, ny) = dims(subsystems)?;
    let l2 = lemma2(subsystems, settings)?;
    let l3 = lemma3(subsystems, settings)?;
    let s = subsystems[0].supply.s().clone();
    let mut hypotheses = l2.hypotheses.clone();
    let tol = scaled(RANK_RTOL, norm2(&s).max(f64::MIN_POSITIVE), ny.max(nu));
    let worst = subsystems
        .iter()
        .map(|x| max_abs(&(x.supply.s() - &s)))
        .fold(0.0, f64::max);
    hypotheses.push(CheckedHypothesis {
        hypothesis: Hypothesis::CommonS {
            max_deviation: worst,
            tolerance: tol,
        },
        holds: worst <= tol,
        exact: true,
    });
    for (i, x) in subsystems.iter().enumerate() {
        hypotheses.push(hyp_pseudo_commute(i, x, &s, settings)?);
    }
    let failed = failed(&hypotheses);
    let applies = failed.is_empty();
    let conclusion = if applies {
        Some(SupplyRate::new(
            DMatrix::identity(ny, ny) * -l2.epsilon,
            s.clone(),
            l3.r.clone(),
        )?)
    } else {
        None
    };
    let storage_weights = applies.then(|| vec![1.0; subsystems.len()]);
    Ok(Theorem2 {
        hypotheses,
        applies,
        failed,
        conclusion,
        storage_weights,
        lemma2: l2,
        lemma3: l3,
        s,
    })
}
