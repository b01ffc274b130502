//! Wrappers for the integration tests (`tests/core/kyp_pencil.rs`); not part of the API.

use super::*;

/// [`super::popov_crossings`] for the supply $(Q, S, R)$ (hats formed here).
pub fn popov_crossings(sys: &StateSpace, supply: &SupplyRate) -> Result<Vec<f64>, KypError> {
    super::super::check_dims(sys, supply)?;
    let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    super::popov_crossings(sys, &qh, &sh, &rh)
}

/// [`super::exact_frequency_witness`].
pub fn exact_frequency_witness(
    sys: &StateSpace,
    supply: &SupplyRate,
) -> Result<Option<Witness>, KypError> {
    super::exact_frequency_witness(sys, supply)
}

/// $G(j\omega)$ by the Hessenberg [`super::Evaluator`] (compare with `freq_response`).
pub fn hessenberg_response(
    sys: &StateSpace,
    omega: f64,
) -> Result<DMatrix<Complex<f64>>, LtiError> {
    super::Evaluator::new(sys).response(omega)
}

/// The existing grid scan of [`super::super::verify`], for comparison.
pub fn grid_frequency_witness(
    sys: &StateSpace,
    supply: &SupplyRate,
    points: usize,
) -> Result<Option<Witness>, KypError> {
    plain_grid_witness(sys, supply, points)
}

/// Scan the Popov matrix over a frequency grid and return the most negative eigenvalue found,
/// if it is negative beyond [`crate::tolerance::WITNESS_RTOL`].
fn plain_grid_witness(
    sys: &StateSpace,
    supply: &SupplyRate,
    points: usize,
) -> Result<Option<Witness>, KypError> {
    let mut worst: Option<Witness> = None;
    let mut worst_rel = 0.0;
    for omega in popov::frequency_grid(sys, points) {
        let g = match sys.freq_response(omega) {
            Ok(g) => g,
            Err(LtiError::PoleOnAxis { .. }) => continue,
            Err(e) => return Err(e.into()),
        };
        let pi = popov::popov_from_g(&g, supply.q(), supply.s(), supply.r());
        let gnorm = g.iter().fold(0.0_f64, |a, z| a.max(z.norm()));
        let scale = supply.scale().max(f64::MIN_POSITIVE) * (1.0 + gnorm).powi(2);
        let (lam, v) = crate::linalg::hermitian_min_eig(&pi);
        let rel = lam / scale;
        if lam < -scaled(crate::tolerance::WITNESS_RTOL, scale, pi.nrows()) && rel < worst_rel {
            worst_rel = rel;
            worst = Some(Witness::Frequency {
                omega,
                eigenvalue: lam,
                direction_re: v.iter().map(|z| z.re).collect(),
                direction_im: v.iter().map(|z| z.im).collect(),
                scale,
                // A comparison scan, not a proof.
                value_bound: f64::NAN,
            });
        }
    }
    Ok(worst)
}

/// The normalization of a sample of the exact search at `omega` (the `scale` its witnesses
/// carry: the size of the terms of $\Pi(j\omega)$, see [`super::sample`]); `None` at a pole.
pub fn sample_magnitude(
    sys: &StateSpace,
    supply: &SupplyRate,
    omega: f64,
) -> Result<Option<f64>, KypError> {
    let ev = super::Evaluator::new(sys);
    Ok(super::sample(
        &ev,
        supply.q(),
        supply.s(),
        supply.r(),
        supply.scale(),
        omega,
    )?
    .map(|s| s.magnitude))
}

/// The floating-point proof of a frequency witness ([`super::super::witness_proof::prove`]):
/// a proved upper bound on $v^*\Pi(j\omega)v$ when it is negative.
pub fn prove_frequency_witness(
    sys: &StateSpace,
    supply: &SupplyRate,
    omega: f64,
    v_re: &[f64],
    v_im: &[f64],
) -> Option<f64> {
    super::super::witness_proof::prove(sys, supply, omega, v_re, v_im)
}

/// Dot2 of [`super::super::witness_proof`]: $\sum_k a_kb_k$ and its proved error bound.
pub fn dot2_with_error(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (s, abs) = super::super::witness_proof::dot2(a.iter().copied().zip(b.iter().copied()));
    (s, super::super::witness_proof::dot2_error(s, abs, a.len()))
}
