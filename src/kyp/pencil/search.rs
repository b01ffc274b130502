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
    // The refined minima first (least first), then the least samples. A hint only guides the
    // Riccati search: a failed evaluation while refining it is no error of `verify`.
    let mut refined: Vec<(f64, f64)> = Vec::new();
    if witness.is_none() {
        refined = pole_minima(&ev, supply);
        if let Ok(Some(w)) = refined_minimum(&ev, supply, &samples) {
            refined.push(w);
        }
        refined.sort_by(|a, b| a.1.total_cmp(&b.1));
    }
    let sampled = samples.iter().map(|s| s.omega).filter(|w| w.is_finite());
    let hints = (refined.iter().map(|r| r.0).take(WITNESS_PROOF_TRIES))
        .chain(sampled.take(WITNESS_PROOF_TRIES))
        .collect();
    Ok(FrequencySearch { witness, hints })
}

/// Damping ratio $\zeta = -\operatorname{Re}\lambda/|\lambda|$ below which a pole's resonance is
/// searched for the minimum of Π on its own ([`pole_minima`]): better damped resonances are
/// wider than the safety-net grid's spacing.
const LIGHT_DAMPING: f64 = 0.05;

/// Half-width of the bracket around a lightly damped pole $\lambda$, in units of
/// $|\operatorname{Re}\lambda|$ (the resonance's half-power half-width): the extremes of
/// $\operatorname{Re}$ and $|\cdot|$ of a modal term $r/(j\omega - \lambda)$ lie within one.
const POLE_BRACKET_WIDTHS: f64 = 8.0;

/// Points of the coarse scan of a pole's bracket that seeds the golden-section search.
const POLE_BRACKET_POINTS: usize = 16;

/// For each lightly damped pole $\lambda$ of $A$ (upper half plane, $\zeta <$ [`LIGHT_DAMPING`]):
/// the least relative $\lambda_{\min}(\Pi)$ on $|\omega - \operatorname{Im}\lambda| \le$
/// [`POLE_BRACKET_WIDTHS`]$\,|\operatorname{Re}\lambda|$, by a coarse scan and golden-section
/// steps between the neighbours of its least point; with its value. A dissipative supply's
/// margin on a narrow resonance is least there, between any grid's samples.
fn pole_minima(ev: &Evaluator, supply: &SupplyRate) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for z in ev.sys.poles() {
        let (wp, half) = (z.im, POLE_BRACKET_WIDTHS * z.re.abs());
        if !(wp > 0.0 && z.re < 0.0 && -z.re < LIGHT_DAMPING * z.norm() && half < wp) {
            continue;
        }
        let (lo, hi) = ((wp - half).ln(), (wp + half).ln());
        let step = (hi - lo) / POLE_BRACKET_POINTS as f64;
        let xs: Vec<f64> = (0..=POLE_BRACKET_POINTS)
            .map(|k| lo + step * k as f64)
            .collect();
        let scan: Option<Vec<f64>> = xs
            .iter()
            .map(|&x| relative_at(ev, supply, x).ok())
            .collect();
        let Some(values) = scan else { continue };
        let k = (0..values.len()).fold(0, |b, k| if values[k] < values[b] { k } else { b });
        // Between the least sample's neighbours (the bracket's end beyond the last sample).
        let (a, b) = (
            xs[k.saturating_sub(1)],
            xs.get(k + 1).map_or(hi, |b| b.min(hi)),
        );
        let best = crate::kyp::golden::minimize(
            |x| relative_at(ev, supply, x),
            a,
            b,
            HINT_REFINEMENT_ITERS,
        );
        if let Ok((x, v)) = best {
            let (x, v) = if v < values[k] {
                (x, v)
            } else {
                (xs[k], values[k])
            };
            out.push((x.exp(), v));
        }
    }
    out
}

/// $\lambda_{\min}(\Pi(j e^x))$ relative to the size of its terms ($+\infty$ at a pole).
fn relative_at(ev: &Evaluator, supply: &SupplyRate, x: f64) -> Result<f64, KypError> {
    let s = sample(
        ev,
        supply.q(),
        supply.s(),
        supply.r(),
        supply.scale(),
        x.exp(),
    )?;
    Ok(s.map_or(f64::INFINITY, |s| s.eigenvalue / s.magnitude))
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
) -> Result<Option<(f64, f64)>, KypError> {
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
    // 0 < below < best < above < ∞: best is positive and finite as well.
    if !(below > 0.0 && above.is_finite()) {
        return Ok(None);
    }
    let (x, v) = crate::kyp::golden::minimize(
        |x| relative_at(ev, supply, x),
        below.ln(),
        above.ln(),
        HINT_REFINEMENT_ITERS,
    )?;
    // Golden-section steps never evaluate the sample itself, which may be the minimum.
    let at_best = relative_at(ev, supply, best.ln())?;
    Ok(Some(if v < at_best {
        (x.exp(), v)
    } else {
        (best, at_best)
    }))
}

/// The witness of [`frequency_search`].
pub(crate) fn exact_frequency_witness(
    sys: &StateSpace,
    supply: &SupplyRate,
) -> Result<Option<Witness>, KypError> {
    Ok(frequency_search(sys, supply)?.witness)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{dmatrix, DMatrix};

    /// On $G = 1 - c\,s/(s^2 + 2\zeta s + 1)$ with $\zeta = 10^{-4}$ (a resonance far narrower
    /// than any grid spacing) and the ISP supply just inside its index $1 - c/(2\zeta)$, the
    /// minimum found on the pole's bracket is at most the least of a brute-force scan of 20 001
    /// points over the resonance (to a relative 1e-9 of the function's range), and lies within
    /// two half-widths of the pole. A well damped pole ($\zeta = 0.3$, and $\zeta = 0.06$ just
    /// above [`LIGHT_DAMPING`]) gets no bracket.
    #[test]
    fn a_pole_bracket_finds_the_least_margin_on_a_narrow_resonance() {
        let (zeta, c) = (1e-4, 0.5);
        let resonator = |zeta: f64| {
            let a = dmatrix![0.0, 1.0; -1.0, -2.0 * zeta];
            StateSpace::new(a, dmatrix![0.0; 1.0], dmatrix![0.0, -c], dmatrix![1.0]).unwrap()
        };
        let sys = resonator(zeta);
        let delta = (1.0 - c / (2.0 * zeta)) * (1.0 + 1e-6);
        // Q = 0, S = ½, R = −δ (δ < 0 here, which `SupplyRate::isp` does not build).
        let supply =
            SupplyRate::new(DMatrix::zeros(1, 1), dmatrix![0.5], dmatrix![-delta]).unwrap();
        let ev = Evaluator::new(&sys);
        let found = pole_minima(&ev, &supply);
        assert_eq!(found.len(), 1, "{found:?}");
        let (w, v) = found[0];
        let (lo, hi) = ((1.0 - 10.0 * zeta).ln(), (1.0 + 10.0 * zeta).ln());
        let scan: Vec<f64> = (0..=20_000)
            .map(|k| relative_at(&ev, &supply, lo + (hi - lo) * k as f64 / 20_000.0).unwrap())
            .collect();
        let least = scan.iter().copied().fold(f64::INFINITY, f64::min);
        let range = scan.iter().copied().fold(f64::NEG_INFINITY, f64::max) - least;
        assert!(v <= least + 1e-9 * range, "{v:e} vs scan {least:e}");
        assert!((w - 1.0).abs() <= 2.0 * zeta, "at ω = {w}");
        assert!(pole_minima(&Evaluator::new(&resonator(0.3)), &supply).is_empty());
        // ζ = 0.06, just above LIGHT_DAMPING, gets none either, although its bracket
        // (half-width 8ζ = 0.48) would fit below the pole's frequency.
        assert!(pole_minima(&Evaluator::new(&resonator(0.06)), &supply).is_empty());
    }

    /// The relative margin is $\lambda_{\min}(\Pi)$ over the size of its terms, so it does not
    /// change when the supply is scaled by $c > 0$: for $G = 1 - 0.5\,s/(s^2 + 0.12s + 9)$ and
    /// $(0, c/2, c)$ it is $(\operatorname{Re}G + 1)/(|G| + 1)$ at every $\omega$.
    #[test]
    fn the_relative_margin_is_the_eigenvalue_over_the_term_size() {
        let a = dmatrix![0.0, 1.0; -9.0, -0.12];
        let sys =
            StateSpace::new(a, dmatrix![0.0; 1.0], dmatrix![0.0, -0.5], dmatrix![1.0]).unwrap();
        let ev = Evaluator::new(&sys);
        for w in [0.5_f64, 3.0, 40.0] {
            let s = nalgebra::Complex::new(0.0, w);
            let g = 1.0 - 0.5 * s / (s * s + 0.12 * s + 9.0);
            let want = (g.re + 1.0) / (g.norm() + 1.0);
            for c in [1e-3, 1.0, 1e3] {
                let supply =
                    SupplyRate::new(DMatrix::zeros(1, 1), dmatrix![0.5 * c], dmatrix![c]).unwrap();
                let got = relative_at(&ev, &supply, w.ln()).unwrap();
                assert!(
                    approx::relative_eq!(got, want, epsilon = 0.0, max_relative = 1e-12),
                    "ω = {w}, c = {c}: {got} vs {want}"
                );
            }
        }
    }

    /// The least value of the relative Popov function on `points + 1` equally spaced $\ln\omega$
    /// in $[lo, hi]$, and the range of its values there.
    fn scan_least(
        ev: &Evaluator,
        supply: &SupplyRate,
        lo: f64,
        hi: f64,
        points: usize,
    ) -> (f64, f64) {
        let scan: Vec<f64> = (0..=points)
            .map(|k| relative_at(ev, supply, lo + (hi - lo) * k as f64 / points as f64).unwrap())
            .collect();
        let least = scan.iter().copied().fold(f64::INFINITY, f64::min);
        (
            least,
            scan.iter().copied().fold(f64::NEG_INFINITY, f64::max) - least,
        )
    }

    /// On resonances of several frequencies and dampings the minimum found is the least value
    /// of a 20 001-point scan of the whole bracket, wherever it falls between the coarse
    /// samples (left or right of the least one).
    #[test]
    fn pole_minima_finds_the_bracket_minimum_on_either_side() {
        let supply = SupplyRate::new(DMatrix::zeros(1, 1), dmatrix![0.5], dmatrix![0.0]).unwrap();
        for (wn, zeta) in [
            (1.0, 3e-3),
            (1.37, 1e-3),
            (2.9, 0.02),
            (0.61, 0.011),
            (5.3, 4e-4),
        ] {
            let a = dmatrix![0.0, 1.0; -wn * wn, -2.0 * zeta * wn];
            let sys =
                StateSpace::new(a, dmatrix![0.0; 1.0], dmatrix![1.0, -0.5], dmatrix![0.2]).unwrap();
            let ev = Evaluator::new(&sys);
            let found = pole_minima(&ev, &supply);
            assert_eq!(found.len(), 1, "{found:?}");
            let (_, v) = found[0];
            let z = sys.poles().into_iter().find(|z| z.im > 0.0).unwrap();
            let half = POLE_BRACKET_WIDTHS * z.re.abs();
            let (lo, hi) = ((z.im - half).ln(), (z.im + half).ln());
            let (least, range) = scan_least(&ev, &supply, lo, hi, 20_000);
            assert!(
                v <= least + 1e-9 * range,
                "ω_n = {wn}, ζ = {zeta}: {v:e} vs scan {least:e}"
            );
        }
    }

    /// Two resonances, the sharper one ($\omega = 0.986$, $\zeta = 10^{-3}$) inside the bracket
    /// of the other ($\omega = 1$, $\zeta = 2\cdot10^{-3}$, bracket $1 \pm 0.016$) near its
    /// lower end, so that the least coarse sample of that bracket is its second: each pole's
    /// minimum is still the least value of a 20 001-point scan of its bracket.
    #[test]
    fn pole_minima_finds_a_minimum_at_the_low_end_of_a_bracket() {
        let mode = |wn: f64, zeta: f64| dmatrix![0.0, 1.0; -wn * wn, -2.0 * zeta * wn];
        let mut a = DMatrix::zeros(4, 4);
        a.view_mut((0, 0), (2, 2)).copy_from(&mode(1.0, 2e-3));
        a.view_mut((2, 2), (2, 2)).copy_from(&mode(0.986, 1e-3));
        let b = dmatrix![0.0; 1.0; 0.0; 1.0];
        let c = dmatrix![1.0, 0.0, 0.986 * 0.986, 0.0];
        let sys = StateSpace::new(a, b, c, dmatrix![0.0]).unwrap();
        let supply = SupplyRate::l2_gain(1, 1, 2000.0).unwrap();
        let ev = Evaluator::new(&sys);
        let found = pole_minima(&ev, &supply);
        let poles: Vec<_> = sys.poles().into_iter().filter(|z| z.im > 0.0).collect();
        assert_eq!(found.len(), poles.len(), "{found:?}");
        for ((_, v), z) in found.iter().zip(&poles) {
            let half = POLE_BRACKET_WIDTHS * z.re.abs();
            let (lo, hi) = ((z.im - half).ln(), (z.im + half).ln());
            let (least, range) = scan_least(&ev, &supply, lo, hi, 20_000);
            assert!(
                v.is_finite() && *v <= least + 1e-9 * range,
                "pole {z}: {v:e} vs scan {least:e}"
            );
        }
    }

    /// The least sample's refinement lies between its neighbouring sample frequencies, is no
    /// larger than that sample, and is the least value of a 4 001-point scan between the
    /// neighbours (to $10^{-9}$ of its range), on either side of the least sample: resonances at
    /// $\omega_n = 2.9 \ldots 3.3$, $\zeta = 0.02$ (the neighbours are found here by a plain
    /// pass). For the ISP-like supply of $1 - 0.5\,s/(s^2 + 2\zeta\omega_ns + \omega_n^2)$ the
    /// minimum is at $\omega_n$, a sample (the pole's magnitude); for the L2 supply just above
    /// the peak of the high-pass $s^2/(s^2 + 2\zeta\omega_ns + \omega_n^2)$, whose gain peaks at
    /// $\omega_n/\sqrt{1 - 2\zeta^2}$, it lies right of every pole sample, and for the
    /// low-pass $\omega_n^2/(\ldots)$, peaking at $\omega_n\sqrt{1 - 2\zeta^2}$, left of them.
    #[test]
    fn the_refined_minimum_lies_between_the_least_samples_neighbours() {
        for wn in [2.9, 3.0, 3.1, 3.2, 3.3] {
            let a = dmatrix![0.0, 1.0; -wn * wn, -0.04 * wn];
            let b = dmatrix![0.0; 1.0];
            let sys = StateSpace::new(a.clone(), b.clone(), dmatrix![0.0, -0.5], dmatrix![1.0]);
            let isp = SupplyRate::new(DMatrix::zeros(1, 1), dmatrix![0.5], dmatrix![1.0]).unwrap();
            refined_minimum_at(&sys.unwrap(), &isp, 0);
            let peak = 1.0 / (0.04 * (1.0 - 0.0004_f64).sqrt());
            let l2 = SupplyRate::l2_gain(1, 1, peak * 1.001).unwrap();
            let c_high = dmatrix![-wn * wn, -0.04 * wn];
            let high = StateSpace::new(a.clone(), b.clone(), c_high, dmatrix![1.0]).unwrap();
            refined_minimum_at(&high, &l2, 1);
            let low = StateSpace::new(a, b, dmatrix![wn * wn, 0.0], dmatrix![0.0]).unwrap();
            refined_minimum_at(&low, &l2, -1);
        }
    }

    /// [`refined_minimum`] is `None` when the least sample lacks a neighbour on one side: the
    /// lowest and the highest finite sample frequencies of a lightly damped resonance's scan,
    /// each put first (as the least), refine to nothing.
    #[test]
    fn the_refined_minimum_needs_a_neighbour_on_each_side() {
        let a = dmatrix![0.0, 1.0; -9.0, -0.12];
        let sys = StateSpace::new(a, dmatrix![0.0; 1.0], dmatrix![9.0, 0.0], dmatrix![0.0]);
        let sys = sys.unwrap();
        let supply = SupplyRate::l2_gain(1, 1, 30.0).unwrap();
        let ev = Evaluator::new(&sys);
        let (samples, _) = scan(&ev, &supply).unwrap();
        let finite: Vec<usize> = (0..samples.len())
            .filter(|&k| samples[k].omega.is_finite())
            .collect();
        let by = |k: &&usize| samples[**k].omega;
        let lowest = *finite
            .iter()
            .min_by(|x, y| by(x).total_cmp(&by(y)))
            .unwrap();
        let highest = *finite
            .iter()
            .max_by(|x, y| by(x).total_cmp(&by(y)))
            .unwrap();
        for pick in [lowest, highest] {
            let mut sorted = samples.clone();
            sorted.swap(0, pick);
            let refined = refined_minimum(&ev, &supply, &sorted).unwrap();
            assert!(refined.is_none(), "ω = {}: {refined:?}", sorted[0].omega);
        }
        assert!(refined_minimum(&ev, &supply, &samples[..1])
            .unwrap()
            .is_none());
    }

    /// [`refined_minimum`] on `sys` and `supply`, checked as stated above; `side` is the sign
    /// of $\omega^\star - \omega_{\text{best}}$ wanted (0: the least sample itself).
    fn refined_minimum_at(sys: &StateSpace, supply: &SupplyRate, side: i32) {
        let ev = Evaluator::new(sys);
        let (mut samples, _) = scan(&ev, supply).unwrap();
        let rel = |s: &Sample| s.eigenvalue / s.magnitude;
        samples.sort_by(|a, b| rel(a).total_cmp(&rel(b)));
        let best = samples[0].omega;
        let (mut below, mut above) = (0.0_f64, f64::INFINITY);
        for w in samples.iter().map(|s| s.omega) {
            if w < best && w > below {
                below = w;
            }
            if w > best && w < above {
                above = w;
            }
        }
        assert!(below > 0.0 && above.is_finite(), "{below} {best} {above}");
        let (w, v) = refined_minimum(&ev, supply, &samples).unwrap().unwrap();
        assert!(below < w && w < above, "{below} < {w} < {above}");
        assert!(v <= rel(&samples[0]), "{v:e} vs {:e}", rel(&samples[0]));
        // … and never above the value at the least sample's own frequency, as evaluated there.
        let at_best = relative_at(&ev, supply, best.ln()).unwrap();
        assert!(v <= at_best, "{v:e} vs {at_best:e} at the sample");
        let (least, range) = scan_least(&ev, supply, below.ln(), above.ln(), 4_000);
        assert!(v <= least + 1e-9 * range, "{v:e} vs scan {least:e}");
        let moved = (w - best) / best;
        match side {
            0 => assert!(moved.abs() < 1e-9, "{w} vs the sample {best}"),
            s => assert!(
                moved * f64::from(s) > 1e-6,
                "{w} on the wrong side of {best}"
            ),
        }
    }
}
