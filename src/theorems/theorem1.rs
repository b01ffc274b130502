//! Theorem `theorem:1` (Case 1: every $Q_i \prec 0$).
//!
//! **Statement.** If every $\mathcal{G}_i$ is QSR-dissipative with $Q_i\prec 0$ and every pair
//! pseudo-commutes with its $S_i$, then $\bar{\mathcal{G}}$ is QSR-dissipative with
//! (eq. `eqn:QSR_Q_S_R_for_case_1_expanded`) $Q = -\varepsilon_{\min}\mathbf{1}$,
//! $S = \varepsilon_{\min}\bar S$, $R = \hat\delta\mathbf{1}$, where
//! $\bar S = \sum_i(\bar\sigma_{y,i}^2/\varepsilon_i)S_i$,
//! $\bar\delta = \sum_i(\delta_i + \bar\sigma_{y,i}^4\sigma_{S_i}^2/\varepsilon_i)$ (`eqn:QSR_hat_delta`),
//! $\hat\delta = N\bar\delta - \varepsilon_{\min}\nu_{\bar S}^2$, and storage
//! $\tilde V = N\sum_i\bar\sigma_{y,i}^2 V_i$.
//!
//! **Proof outline.** Lemma 1 for each $i$; complete the square with
//! $\tilde y_i = \bar y_i - (\bar\sigma_{y,i}^2/\varepsilon_i)S_iu$ (`eqn:QSR_y_tilde`); Rayleigh
//! $\|S_iu\|\le\sigma_{S_i}\|u\|$; sum and use $\varepsilon_i\ge\varepsilon_{\min}$; AM–QM
//! (Lemma `lemma:AM-QM`) and the triangle inequality give
//! $N\sum\hat V_i \le -\varepsilon_{\min}\|y - \bar Su\|^2 + N\bar\delta\|u\|^2$; expand and bound
//! $-\varepsilon_{\min}\|\bar Su\|^2 \le -\varepsilon_{\min}\nu_{\bar S}^2\|u\|^2$.
//!
//! **Ambiguity: $\nu_{\bar S}$.** The last step needs $\|\bar Su\|\ge\nu_{\bar S}\|u\|$ for
//! *every* $u$, i.e. $\nu_{\bar S} = \min_{\|u\|=1}\|\bar Su\| = \sigma_{n_u}(\bar S)$ when
//! $n_u\le n_y$ and $0$ when $n_u > n_y$ ($\bar S$ then has a kernel). "The smallest singular
//! value" of a wide $\bar S$ read as the smallest of its $\min(n_u,n_y)$ singular values is
//! positive for a full-row-rank $\bar S$ and makes that step false for $u\in\ker\bar S$.
//! [`NuReading::InducedLowerBound`] (default) is the sound reading;
//! [`NuReading::SmallestOfMinDimension`] is offered only to study the other one: a search with
//! the exact checker (2000 random instances, $N = 2..4$, $n_u = n_y + 1$, zero KYP margin) found
//! no instance where the *conclusion* fails under it — the slack of the Rayleigh, AM–QM and
//! triangle steps absorbed the false step every time — so it is a gap in the proof, not a
//! demonstrated false statement.

use nalgebra::DMatrix;

use super::hypothesis::failed;
use super::lemma1::{lemma1, Lemma1};
use super::{
    dims, scalar_supply, CheckedHypothesis, Hypothesis, ScheduledSubsystem, TheoremError,
    TheoremSettings,
};
use crate::linalg::{norm2, singular_values};
use crate::supply::SupplyRate;

/// How $\nu_{\bar S}$ ("the smallest singular value of $\bar S$") is read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NuReading {
    /// $\min_{\|u\|=1}\|\bar Su\|$: $\sigma_{n_u}(\bar S)$ if $n_u\le n_y$, else 0. Sound.
    #[default]
    InducedLowerBound,
    /// The smallest of the $\min(n_u,n_y)$ singular values. Unsound when $n_u > n_y$.
    SmallestOfMinDimension,
}

/// Result of Theorem 1.
#[derive(Debug, Clone)]
pub struct Theorem1 {
    /// Checked hypotheses (those of Lemma 1 for every subsystem).
    pub hypotheses: Vec<CheckedHypothesis>,
    /// All hypotheses hold.
    pub applies: bool,
    /// The failing hypotheses, with their measured values.
    pub failed: Vec<Hypothesis>,
    /// $(Q, S, R)$ when `applies`.
    pub conclusion: Option<SupplyRate>,
    /// $w_i = N\bar\sigma_{y,i}^2$, when `applies`.
    pub storage_weights: Option<Vec<f64>>,
    /// Lemma 1 for every subsystem ($\varepsilon_i$, $\bar\sigma$'s, $\delta_i$).
    pub per_subsystem: Vec<Lemma1>,
    /// $\sigma_{S_i} = \sigma_{\max}(S_i)$.
    pub sigma_s: Vec<f64>,
    /// $\varepsilon_{\min}$.
    pub epsilon_min: f64,
    /// $\bar S$.
    pub s_bar: DMatrix<f64>,
    /// $\bar\delta$.
    pub delta_bar: f64,
    /// $\nu_{\bar S}$ under the reading used.
    pub nu_s_bar: f64,
    /// The reading used.
    pub reading: NuReading,
    /// $\hat\delta = N\bar\delta - \varepsilon_{\min}\nu_{\bar S}^2$.
    pub delta_hat: f64,
}

/// $\nu_{\bar S}$ under a reading.
pub fn nu_of(s_bar: &DMatrix<f64>, reading: NuReading) -> f64 {
    let sv = singular_values(s_bar);
    let (ny, nu) = (s_bar.nrows(), s_bar.ncols());
    match reading {
        NuReading::InducedLowerBound if nu > ny => 0.0,
        _ => sv.last().copied().unwrap_or(0.0),
    }
}

/// Theorem 1 with the sound reading of $\nu_{\bar S}$ unless told otherwise.
///
/// # Errors
///
/// [`TheoremError::Empty`] without subsystems, [`TheoremError::Dimension`] when a supply or a
/// schedule does not have the common $n_u$, $n_y$, and [`TheoremError::Schedule`] when a bound
/// or the pseudo-commutation test cannot be computed. A hypothesis that fails is not an error:
/// it is listed in `failed`.
///
/// ```
/// use qsr_sched::generators::instances::theorem1_instance;
/// use qsr_sched::theorems::{theorem1, NuReading, TheoremSettings};
///
/// let inst = theorem1_instance(7, 2, 2, 2, 3);
/// let t = theorem1(&inst.subs, NuReading::InducedLowerBound, &TheoremSettings::default())?;
/// assert!(t.applies && t.conclusion.is_some() && t.storage_weights.is_some());
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn theorem1(
    subsystems: &[ScheduledSubsystem],
    reading: NuReading,
    settings: &TheoremSettings,
) -> Result<Theorem1, TheoremError> {
    let (nu, ny) = dims(subsystems)?;
    let n = subsystems.len() as f64;
    let per: Vec<Lemma1> = subsystems
        .iter()
        .enumerate()
        .map(|(i, s)| lemma1(s, i, settings))
        .collect::<Result<_, _>>()?;
    let hypotheses: Vec<CheckedHypothesis> =
        per.iter().flat_map(|l| l.hypotheses.clone()).collect();
    let failed = failed(&hypotheses);
    let applies = failed.is_empty();
    let sigma_s: Vec<f64> = subsystems.iter().map(|s| norm2(s.supply.s())).collect();
    let epsilon_min = per.iter().map(|l| l.epsilon).fold(f64::INFINITY, f64::min);
    let mut s_bar = DMatrix::zeros(ny, nu);
    let mut delta_bar = 0.0;
    for (i, l) in per.iter().enumerate() {
        let sy2 = l.sigma_bar_y.value.powi(2);
        s_bar += subsystems[i].supply.s() * (sy2 / l.epsilon);
        delta_bar += l.delta + sy2 * sy2 * sigma_s[i].powi(2) / l.epsilon;
    }
    let nu_s_bar = nu_of(&s_bar, reading);
    let delta_hat = n * delta_bar - epsilon_min * nu_s_bar * nu_s_bar;
    let (conclusion, storage_weights) = if applies {
        (
            Some(scalar_supply(
                ny,
                nu,
                -epsilon_min,
                &s_bar * epsilon_min,
                delta_hat,
            )?),
            Some(
                per.iter()
                    .map(|l| n * l.sigma_bar_y.value.powi(2))
                    .collect(),
            ),
        )
    } else {
        (None, None)
    };
    Ok(Theorem1 {
        hypotheses,
        applies,
        failed,
        conclusion,
        storage_weights,
        per_subsystem: per,
        sigma_s,
        epsilon_min,
        s_bar,
        delta_bar,
        nu_s_bar,
        reading,
        delta_hat,
    })
}
