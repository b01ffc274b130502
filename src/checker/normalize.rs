//! The claim in units of its largest coefficient.
//!
//! Every $J_k$ is linear in the claim $(Q, S, R, \tilde P)$: $J_k[2^{-e}(Q, S, R, \tilde P)] =
//! 2^{-e}J_k[(Q, S, R, \tilde P)]$. Dividing the claim by a power of two is exact, so it changes
//! neither a verdict $J_k \succeq 0$ nor a ratio $\lambda_{\min}(J_k)/\mathrm{scale}(J_k)$; with
//! $2^e$ the claim's largest coefficient, a supply of $10^{200}$ no longer overflows the form
//! and one of $10^{-200}$ no longer underflows it.

use nalgebra::DMatrix;

use super::{CheckerError, ScheduledLti};
use crate::linalg::{exponent, ldexp, max_abs};
use crate::supply::SupplyRate;

/// The claim divided by $2^e$, $2^e$ about its largest coefficient.
pub(super) struct Normalized {
    /// The plant with storages $w_iP_i/2^e$ (its weights are then all one).
    pub(super) plant: ScheduledLti,
    /// $(Q, S, R)/2^e$.
    pub(super) supply: SupplyRate,
    /// $e$.
    pub(super) exponent: i32,
    /// The claim is zero ($Q = S = R = 0$, $\tilde P = 0$): every $J_k$ is exactly zero.
    pub(super) zero: bool,
}

/// `(Q, S, R, w_iP_i)` divided by $2^e$, $e = \max\lfloor\log_2\rfloor$ of their largest
/// entries (the exponent of $w_i\max|P_i|$ from those of its factors, so the product is never
/// formed and cannot overflow or underflow).
///
/// # Errors
/// [`CheckerError::Supply`] if the scaled supply were refused (it cannot be: the scaling is an
/// exact power of two of a valid, exactly symmetric supply).
pub(super) fn normalized(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
) -> Result<Normalized, CheckerError> {
    // (exponent of w_i, exponent of max|P_i|), each computed once.
    let storage_exps: Vec<(Option<i32>, Option<i32>)> = plant
        .subsystems
        .iter()
        .zip(weights)
        .map(|(s, w)| (exponent(*w), exponent(max_abs(&s.storage))))
        .collect();
    let e = [supply.q(), supply.s(), supply.r()]
        .into_iter()
        .filter_map(|m| exponent(max_abs(m)))
        .chain(storage_exps.iter().filter_map(|&(ew, ep)| Some(ew? + ep?)))
        .max();
    // No nonzero coefficient: the zero claim, whose forms are exactly zero (its storages
    // w_iP_i are zero too, so they are scaled to zero below).
    let zero = e.is_none();
    let e = e.unwrap_or(0);
    let scaled = |m: &DMatrix<f64>, k: i32| m.map(|v| ldexp(v, k));
    let supply_n = SupplyRate::new(
        scaled(supply.q(), -e),
        scaled(supply.s(), -e),
        scaled(supply.r(), -e),
    )?;
    let mut plant_n = plant.clone();
    for ((s, w), &(ew, ep)) in plant_n
        .subsystems
        .iter_mut()
        .zip(weights)
        .zip(&storage_exps)
    {
        // w_i P_i / 2^e = (w_i / 2^{e_w}) (P_i / 2^{e_p}) 2^{e_w + e_p - e}: both factors below 2.
        let (ew, ep) = (ew.unwrap_or(0), ep.unwrap_or(0));
        let wm = ldexp(*w, -ew);
        s.storage = s.storage.map(|v| ldexp(wm * ldexp(v, -ep), ew + ep - e));
    }
    Ok(Normalized {
        plant: plant_n,
        supply: supply_n,
        exponent: e,
        zero,
    })
}
