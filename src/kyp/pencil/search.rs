//! The exact frequency search of [`super::super::verify`]: witnesses proved by
//! [`super::super::witness_proof`], and the frequencies where a dissipative supply's margin is
//! least (hints for the Riccati search).

use super::{sample, scan, Evaluator, Sample};
use crate::kyp::{KypError, Witness};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// Negative samples tried by the witness proof, most negative first (each an $O(n^3)$
/// verified solve; a supply whose worst samples cannot be proved is rarely saved by others).
const WITNESS_PROOF_TRIES: usize = 3;

/// What the exact frequency search of [`crate::kyp::verify`] found.
pub(crate) struct FrequencySearch {
    /// A proved [`Witness::Frequency`], if any.
    pub witness: Option<Witness>,
    /// The frequencies where $\lambda_{\min}(\Pi)$ is least relative to the size of its terms
    /// (at most [`WITNESS_PROOF_TRIES`], least first): where the margin of a dissipative supply
    /// is smallest, the hints of the Riccati search's later tightenings.
    pub hints: Vec<f64>,
}

/// The exact frequency search of [`crate::kyp::verify`]: the samples of Π at the exact test
/// frequencies (plus the safety-net grid), least eigenvalue first relative to the size of the
/// terms of Π; those negative beyond the rounding of $G$ are tried by the floating-point proof
/// of [`crate::kyp::witness_proof`] (at most [`WITNESS_PROOF_TRIES`]), and the first one proved is
/// the [`Witness::Frequency`]. A negative sample that cannot be proved is no witness (rounding,
/// or a system too ill-conditioned at that frequency for the verified solve).
pub(crate) fn frequency_search(
    sys: &StateSpace,
    supply: &SupplyRate,
) -> Result<FrequencySearch, KypError> {
    let ev = Evaluator::new(sys);
    let (mut samples, _) = scan(&ev, supply)?;
    // Relative to the size of the terms of Π(jω), μ = |Q||G|² + 2|S||G| + |R| (what rounding in
    // forming Π is relative to), not |(Q, S, R)|·(1 + |G|)²: the latter grows like γ⁴ for an
    // L2 supply whose violation grows like γ².
    samples.sort_by(|a, b| (a.eigenvalue / a.magnitude).total_cmp(&(b.eigenvalue / b.magnitude)));
    let witness = samples
        .iter()
        .take_while(|s| s.eigenvalue < 0.0)
        .filter(|s| s.eigenvalue < -s.g_rounding)
        .take(WITNESS_PROOF_TRIES)
        .find_map(|s| {
            let bound =
                crate::kyp::witness_proof::prove_direction(sys, supply, s.omega, &s.direction)?;
            Some(Witness::Frequency {
                omega: s.omega,
                eigenvalue: s.eigenvalue,
                direction_re: s.direction.iter().map(|z| z.re).collect(),
                direction_im: s.direction.iter().map(|z| z.im).collect(),
                scale: s.magnitude,
                value_bound: bound,
            })
        });
    let mut hints: Vec<f64> = samples
        .iter()
        .map(|s| s.omega)
        .filter(|w| w.is_finite())
        .take(WITNESS_PROOF_TRIES)
        .collect();
    if witness.is_none() {
        // A hint only guides the Riccati search: a failed evaluation while refining it is no
        // error of `verify`.
        if let Ok(Some(w)) = refined_minimum(&ev, supply, &samples) {
            hints.insert(0, w);
        }
    }
    Ok(FrequencySearch { witness, hints })
}

/// Golden-section steps on $\log\omega$ for the minimum of $\lambda_{\min}(\Pi)$ relative to
/// the size of its terms.
const HINT_REFINEMENT_ITERS: usize = 40;

/// The frequency of the least relative sample refined by golden-section search between its
/// neighbouring sample frequencies (`None` at $0$ or $\infty$, or without neighbours): on a
/// lightly damped resonance the minimum of a dissipative supply's Popov function lies between
/// the samples, and the Riccati search's margin estimate needs it within the resonance width.
fn refined_minimum(
    ev: &Evaluator,
    supply: &SupplyRate,
    sorted: &[Sample],
) -> Result<Option<f64>, KypError> {
    let Some(best) = sorted.first().map(|s| s.omega) else {
        return Ok(None);
    };
    let below = sorted
        .iter()
        .map(|s| s.omega)
        .filter(|&w| w < best)
        .fold(0.0_f64, f64::max);
    let above = sorted
        .iter()
        .map(|s| s.omega)
        .filter(|&w| w > best && w.is_finite())
        .fold(f64::INFINITY, f64::min);
    if !(best > 0.0 && best.is_finite() && below > 0.0 && above.is_finite()) {
        return Ok(None);
    }
    let relative = |x: f64| -> Result<f64, KypError> {
        let s = sample(
            ev,
            supply.q(),
            supply.s(),
            supply.r(),
            supply.scale(),
            x.exp(),
        )?;
        Ok(s.map_or(f64::INFINITY, |s| s.eigenvalue / s.magnitude))
    };
    let (x, _) =
        crate::kyp::golden::minimize(relative, below.ln(), above.ln(), HINT_REFINEMENT_ITERS)?;
    Ok(Some(x.exp()))
}

/// The witness of [`frequency_search`].
pub(crate) fn exact_frequency_witness(
    sys: &StateSpace,
    supply: &SupplyRate,
) -> Result<Option<Witness>, KypError> {
    Ok(frequency_search(sys, supply)?.witness)
}
