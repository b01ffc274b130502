//! The base case $\Phi_{u,i} = \Phi_{y,i} = s_i(t)\mathbf{1}$ and the literature's bounds that
//! Section V compares with, over piecewise-constant scalar signals `s[i][k]` (subsystem $i$,
//! interval $k$), where every sup / inf is exact.
//!
//! * `eqn:QSR_delta_ISP_base_case`: $\delta = \delta_{\min}\inf_t\sum_{i\in\mathcal{F}_u(t)}s_i^2(t)$.
//! * `eqn:ryans_delta_ISP`: $\delta = \sum_i\delta_i\nu_i^2$, $\nu_i = \inf_t|s_i(t)|$. Neither is
//!   always larger (the paper: "not guaranteed"); both directions are tests.
//! * `eqn:QSR_finite_L2_scalar_scheduling_gamma`: $\gamma = \max_i\gamma_i\sup_t\sum_is_i^2(t)$.
//! * `eqn:QSR_finite_L2_using_theorem_1_scalar`: $R = N\sum_i\gamma_i^2\|s_i\|_\infty^4$.
//! * [Forbes–Damaren, Thm 5.2] as reconstructed from the AM–QM comparison of Section V:
//!   $\gamma = \sum_i\gamma_i\|s_i\|_\infty^2$ (the triangle inequality
//!   $\|y\|\le\sum_i\|s_i\|_\infty\gamma_i\|s_i\|_\infty\|u\|$ shows it is a valid gain). Then
//!   $N\sum\gamma_i^2\|s_i\|^4\ge(\sum\gamma_i\|s_i\|^2)^2$: it is never more conservative than
//!   Theorem 1; against `eqn:QSR_finite_L2_scalar_scheduling_gamma` neither always wins.
//! * Conic base case (after `eqn:QSR_conic_r_bar_2`): $c = \sum_ic_i\|s_i\|_\infty^2$,
//!   $\bar r_i = \sigma_i^2r_i$ if $r_i > |c_i|$, else $\sigma_i\sqrt{\nu_i^2r_i^2 + (\sigma_i^2-\nu_i^2)c_i^2}$,
//!   $\sigma_i = \|s_i\|_\infty$, $\nu_i = \inf|s_i|$, $r = (N\sum\bar r_i^2)^{1/2}$.

use super::TheoremError;

fn check(s: &[Vec<f64>], per: usize) -> Result<usize, TheoremError> {
    if s.is_empty() {
        return Err(TheoremError::Empty);
    }
    if s.len() != per {
        return Err(TheoremError::Parameter {
            name: "s",
            reason: format!("needs one signal per subsystem ({per}), got {}", s.len()),
        });
    }
    let k = s[0].len();
    if k == 0 || s.iter().any(|v| v.len() != k) {
        return Err(TheoremError::Parameter {
            name: "s",
            reason: "signals must be non-empty and of equal length".into(),
        });
    }
    if s.iter().flatten().any(|v| !v.is_finite()) {
        return Err(TheoremError::Parameter {
            name: "s",
            reason: "non-finite sample".into(),
        });
    }
    Ok(k)
}

fn sup_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |a, x| a.max(x.abs()))
}
fn inf_abs(v: &[f64]) -> f64 {
    v.iter().fold(f64::INFINITY, |a, x| a.min(x.abs()))
}

/// `eqn:QSR_delta_ISP_base_case` ($s_i\ne0$ is full rank, so the sum over $\mathcal{F}_u(t)$ is the sum over all $i$).
///
/// # Errors
///
/// [`TheoremError::Empty`] without signals, [`TheoremError::Parameter`] naming `s` when there
/// is not one non-empty finite signal per subsystem, all of one length.
///
/// ```
/// use qsr_sched::theorems::literature::isp_delta_base_case;
///
/// // δ_min · inf_t Σ s_i(t)² = 0.5 · min(1 + 0, 0.25 + 1) = 0.5.
/// let d = isp_delta_base_case(&[0.5, 2.0], &[vec![1.0, 0.5], vec![0.0, 1.0]])?;
/// assert_eq!(d, 0.5);
/// # Ok::<(), qsr_sched::theorems::TheoremError>(())
/// ```
pub fn isp_delta_base_case(deltas: &[f64], s: &[Vec<f64>]) -> Result<f64, TheoremError> {
    let k = check(s, deltas.len())?;
    let dmin = deltas.iter().copied().fold(f64::INFINITY, f64::min);
    let inf = (0..k)
        .map(|t| s.iter().map(|x| x[t] * x[t]).sum::<f64>())
        .fold(f64::INFINITY, f64::min);
    Ok(dmin * inf)
}

/// `eqn:ryans_delta_ISP`.
///
/// # Errors
///
/// [`TheoremError::Empty`] without signals, [`TheoremError::Parameter`] naming `s` when there
/// is not one non-empty finite signal per subsystem, all of one length.
pub fn ryan_isp_delta(deltas: &[f64], s: &[Vec<f64>]) -> Result<f64, TheoremError> {
    check(s, deltas.len())?;
    Ok(deltas
        .iter()
        .zip(s)
        .map(|(d, x)| d * inf_abs(x).powi(2))
        .sum())
}

/// `eqn:QSR_finite_L2_scalar_scheduling_gamma`.
///
/// # Errors
///
/// [`TheoremError::Empty`] without signals, [`TheoremError::Parameter`] naming `s` when there
/// is not one non-empty finite signal per subsystem, all of one length.
pub fn l2_gamma_base_case(gammas: &[f64], s: &[Vec<f64>]) -> Result<f64, TheoremError> {
    let k = check(s, gammas.len())?;
    let gmax = gammas.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sup = (0..k)
        .map(|t| s.iter().map(|x| x[t] * x[t]).sum::<f64>())
        .fold(0.0, f64::max);
    Ok(gmax * sup)
}

/// `eqn:QSR_finite_L2_using_theorem_1_scalar`: $R = N\sum\gamma_i^2\|s_i\|_\infty^4$.
///
/// # Errors
///
/// [`TheoremError::Empty`] without signals, [`TheoremError::Parameter`] naming `s` when there
/// is not one non-empty finite signal per subsystem, all of one length.
pub fn l2_theorem1_r_base_case(gammas: &[f64], s: &[Vec<f64>]) -> Result<f64, TheoremError> {
    check(s, gammas.len())?;
    let n = gammas.len() as f64;
    Ok(n * gammas
        .iter()
        .zip(s)
        .map(|(g, x)| g * g * sup_abs(x).powi(4))
        .sum::<f64>())
}

/// [Forbes–Damaren, Thm 5.2] (reconstructed): $\gamma = \sum_i\gamma_i\|s_i\|_\infty^2$.
///
/// # Errors
///
/// [`TheoremError::Empty`] without signals, [`TheoremError::Parameter`] naming `s` when there
/// is not one non-empty finite signal per subsystem, all of one length.
pub fn forbes_damaren_gamma(gammas: &[f64], s: &[Vec<f64>]) -> Result<f64, TheoremError> {
    check(s, gammas.len())?;
    Ok(gammas
        .iter()
        .zip(s)
        .map(|(g, x)| g * sup_abs(x).powi(2))
        .sum())
}

/// Conic base case: $(c, r)$ of the scheduled system.
///
/// # Errors
///
/// [`TheoremError::Empty`] without signals, [`TheoremError::Parameter`] naming `s` when there
/// is not one non-empty finite signal per subsystem, all of one length.
/// Also naming `radii` when there is not one radius per centre.
pub fn conic_base_case(
    centres: &[f64],
    radii: &[f64],
    s: &[Vec<f64>],
) -> Result<(f64, f64), TheoremError> {
    check(s, centres.len())?;
    if radii.len() != centres.len() {
        return Err(TheoremError::Parameter {
            name: "radii",
            reason: "one radius per centre".into(),
        });
    }
    let n = centres.len() as f64;
    let c = centres
        .iter()
        .zip(s)
        .map(|(c, x)| c * sup_abs(x).powi(2))
        .sum();
    let r2: f64 = (0..centres.len())
        .map(|i| {
            let (sg, nu, ci, ri) = (sup_abs(&s[i]), inf_abs(&s[i]), centres[i], radii[i]);
            let rb = if ri > ci.abs() {
                sg * sg * ri
            } else {
                sg * (nu * nu * ri * ri + (sg * sg - nu * nu) * ci * ci).sqrt()
            };
            rb * rb
        })
        .sum();
    Ok((c, (n * r2).sqrt()))
}
