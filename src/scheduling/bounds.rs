//! The suprema and infima of singular values of scheduling matrices used by the theorems:
//! $\bar\sigma_{y,i} = \sup_t\sigma_{\max}(\Phi_{y,i}(t))$ (eq. `eqn:QSR_bar_sigma_y`),
//! $\bar\sigma_{u,i}$ and $\bar\nu_{u,i} = \inf_t\sigma_{\min}(\Phi_{u,i}(t))$ (after
//! `eqn:QSR_delta_i`), $\bar\sigma_\Psi = \sup_t\sigma_{\max}([\Phi_{y,1}\cdots\Phi_{y,N}])$
//! (eq. `eqn:Q_epsilon`), $\bar\sigma_u = \sup_t\sum_{i\in\mathcal{R}_{>0}}\sigma_{u,i}^2(t)$ and
//! $\bar\nu_u = \inf_t\sum_{i\in\mathcal{R}_{<0}}\nu_{u,i}^2(t)$ (eq. `eqn:QSR_R`).
//!
//! **Certification.** On sampled (piecewise-constant) schedules the sup / inf is a max / min
//! over the samples: exact. On polynomial and closure schedules each piece is cut into
//! [`BoundSettings::cells_per_piece`] cells $[a, b]$; because $\sigma_{\max}$ and $\sigma_{\min}$
//! are 1-Lipschitz in the matrix w.r.t. the spectral norm (Weyl), every $t$ in a cell is within
//! $h/2$ of an end point $e$ and
//! $|\sigma(\Phi(t)) - \sigma(\Phi(e))| \le L h/2$ with $L \ge \sup_{t \in (a,b)}\|\Phi'\|_2$
//! (from the polynomial coefficients, or the closure's Lipschitz constant). Hence the returned
//! `value` is $\max(\sigma(a), \sigma(b)) + Lh/2$ (sup, never underestimated) or
//! $\max(0, \min(\nu(a),\nu(b)) - Lh/2)$ (inf, never overestimated); for
//! $\Psi = [\Phi_1\cdots\Phi_N]$, $\|\Psi'\|_2 \le (\sum_i\|\Phi_i'\|_2^2)^{1/2}$.
//! Memory is independent of the number of samples for sampled schedules on one grid.
//!
//! **Scale.** Every bound is positively homogeneous in floating point, $b(2^k\Phi) = 2^kb(\Phi)$
//! (the singular-value routines and the Gram matrix work on copies scaled by exact powers of
//! two). The sums of squares are returned only when they are computed to full precision: for
//! schedules whose size is below [`SQUARES_MIN`] (the squares could underflow, and an
//! underflowed supremum is too small to be an upper bound) or a sum that overflows they are
//! [`ScheduleError::Range`].
//!
//! **Sampled fast path.** For sampled schedules on one grid (the common case, and the one the
//! benchmarks measure) every bound streams over the samples once, without allocating per
//! sample: singular values come from [`singular_values_into`](crate::linalg::singular_values_into) (one-sided Jacobi into reused
//! buffers), and $\sigma_{\max}(\Psi)^2 = \lambda_{\max}(\sum_i\Phi_i\Phi_i^\top)$ is read off the
//! $n\times n$ Gram matrix instead of an SVD of the $n\times nN$ block row.

use nalgebra::DMatrix;

use super::grid::{sampled_values, scan, SvScratch};
use super::schedule::Schedule;
use super::ScheduleError;
use crate::linalg::{max_abs, norm2, scaled_norm, singular_values, sv_bounds, unit_pow2};
use crate::tolerance::{GERSHGORIN_PRUNE_RTOL, SQUARES_MIN};

/// A certified bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// The certified bound: an upper bound for a supremum, a lower bound for an infimum.
    pub value: f64,
    /// Distance between `value` and the best value seen on the evaluation points (0 when exact).
    pub certified_margin: f64,
    /// The sup / inf was computed exactly (all schedules piecewise constant).
    pub exact: bool,
}

impl Bound {
    pub(crate) fn exact(value: f64) -> Self {
        Self {
            value,
            certified_margin: 0.0,
            exact: true,
        }
    }
}

/// Resolution of the certified bounds over non-constant schedules.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundSettings {
    /// Cells per piece (interval of the union of break points); the margin shrinks like $1/m$.
    pub cells_per_piece: usize,
}

impl Default for BoundSettings {
    fn default() -> Self {
        Self {
            cells_per_piece: 64,
        }
    }
}

/// $(\sigma_{\max}, \sigma_{\min})$ from one SVD.
fn extremes(m: &DMatrix<f64>) -> (f64, f64) {
    let sv = singular_values(m);
    (
        sv.first().copied().unwrap_or(0.0),
        sv.last().copied().unwrap_or(0.0),
    )
}

/// The lower triangle of $\sum_i M_iM_i^\top$ into `gram`, mirrored to the upper.
fn gram_into<'a>(gram: &mut DMatrix<f64>, ms: impl Iterator<Item = &'a DMatrix<f64>>) {
    let n = gram.nrows();
    gram.fill(0.0);
    for m in ms {
        for j in 0..n {
            for i in j..n {
                let mut acc = 0.0;
                for l in 0..n {
                    acc += m[(i, l)] * m[(j, l)];
                }
                gram[(i, j)] += acc;
            }
        }
    }
    gram.fill_upper_triangle_with_lower_triangle();
}

/// Diagonal entries of a Gram matrix between these ($2^{\pm800}$) come from squares that did
/// not overflow, and beside which every underflowed product is below rounding.
const GRAM_SAFE_MIN: f64 = 1.499_696_813_895_631e-241;
const GRAM_SAFE_MAX: f64 = 6.668_014_432_879_854e240;

/// A sum of squares of singular values is returned only when it is computed to full
/// precision: `size` (the largest $\|\Phi\|_2$ seen, or an upper estimate of it) is 0 or at
/// least [`SQUARES_MIN`], and the sum is finite (see [`ScheduleError::Range`]).
fn squares_in_range(quantity: &'static str, size: f64, value: f64) -> Result<(), ScheduleError> {
    if value.is_finite() && (size == 0.0 || size >= SQUARES_MIN) {
        Ok(())
    } else {
        Err(ScheduleError::Range {
            quantity,
            size,
            value,
        })
    }
}

struct Acc {
    value: f64,
    seen: f64,
    exact: bool,
}

fn finish(acc: Acc) -> Bound {
    Bound {
        value: acc.value,
        certified_margin: (acc.value - acc.seen).abs(),
        exact: acc.exact,
    }
}

/// $\sup_t \sigma_{\max}(\Phi(t))$, never underestimated.
pub fn sigma_bar(schedule: &Schedule, settings: &BoundSettings) -> Result<Bound, ScheduleError> {
    sigma_bar_psi(&[schedule], settings)
}

/// $\inf_t \sigma_{\min}(\Phi(t))$, never overestimated.
pub fn nu_bar(schedule: &Schedule, settings: &BoundSettings) -> Result<Bound, ScheduleError> {
    if let Some(vals) = sampled_values(&[schedule]) {
        let mut sc = SvScratch::default();
        return Ok(Bound::exact(sc.inf_smin(vals[0]).max(0.0)));
    }
    let mut acc = Acc {
        value: f64::INFINITY,
        seen: f64::INFINITY,
        exact: true,
    };
    scan(&[schedule], settings.cells_per_piece, |c| {
        let lo = extremes(&c.at_a[0]).1.min(extremes(&c.at_b[0]).1);
        acc.seen = acc.seen.min(lo);
        acc.value = acc.value.min((lo - c.lips[0] * c.half()).max(0.0));
        acc.exact &= c.exact;
        Ok(())
    })?;
    Ok(finish(acc))
}

/// $\sup_t\sigma_{\max}([\Phi_1(t)\cdots\Phi_N(t)])$ for matrices with a common row count
/// ($\bar\sigma_\Psi$ of eq. `eqn:Q_epsilon`), never underestimated.
pub fn sigma_bar_psi(
    schedules: &[&Schedule],
    settings: &BoundSettings,
) -> Result<Bound, ScheduleError> {
    if schedules.is_empty() {
        return Err(ScheduleError::Parameter {
            name: "schedules",
            reason: "needs at least one schedule".into(),
        });
    }
    let n = schedules[0].n();
    if let Some(s) = schedules.iter().find(|s| s.n() != n) {
        return Err(ScheduleError::Incompatible {
            reason: format!("Ψ needs equal sizes, got {n} and {}", s.n()),
        });
    }
    let hcat = |ms: &[DMatrix<f64>]| {
        let mut out = DMatrix::zeros(n, n * ms.len());
        for (i, m) in ms.iter().enumerate() {
            out.view_mut((0, i * n), (n, n)).copy_from(m);
        }
        out
    };
    if let Some(vals) = sampled_values(schedules) {
        let mut sc = SvScratch::default();
        let mut best = 0.0_f64;
        if vals.len() == 1 {
            best = sc.sup_smax(vals[0]);
        } else {
            // σ_max([Φ_1 … Φ_N])² = λ_max(Σ_i Φ_i Φ_iᵀ), the n×n Gram matrix (PSD, so its
            // singular values are its eigenvalues).
            let mut gram = DMatrix::<f64>::zeros(n, n);
            for k in 0..vals[0].len() {
                gram_into(&mut gram, vals.iter().map(|v| &v[k]));
                // A largest diagonal entry (Σ of squares) outside 2^±800, or 0 from nonzero
                // samples, may have under- or overflowed: then (rarely) the Gram matrix of the
                // samples times an exact power of two, and σ divided back by it.
                let dmax = (0..n).map(|i| gram[(i, i)]).fold(0.0, f64::max);
                let mut a = 1.0;
                if !(GRAM_SAFE_MIN..=GRAM_SAFE_MAX).contains(&dmax) {
                    a = unit_pow2(vals.iter().map(|v| max_abs(&v[k])).fold(0.0, f64::max));
                    if a != 1.0 {
                        let scaled: Vec<DMatrix<f64>> = vals.iter().map(|v| &v[k] * a).collect();
                        gram_into(&mut gram, scaled.iter());
                    }
                }
                // λ_max(G) ≤ max row sum of |G| (Gershgorin): skip samples that cannot raise the max.
                let gersh = (0..n)
                    .map(|i| gram.row(i).iter().map(|v| v.abs()).sum::<f64>())
                    .fold(0.0, f64::max);
                if gersh.sqrt() / a * (1.0 + GERSHGORIN_PRUNE_RTOL) <= best {
                    continue;
                }
                best = best.max(sc.smax(&gram).sqrt() / a);
            }
        }
        return Ok(Bound::exact(best));
    }
    let mut acc = Acc {
        value: 0.0,
        seen: 0.0,
        exact: true,
    };
    scan(schedules, settings.cells_per_piece, |c| {
        let hi = norm2(&hcat(&c.at_a)).max(norm2(&hcat(&c.at_b)));
        let l = scaled_norm(&c.lips);
        acc.seen = acc.seen.max(hi);
        acc.value = acc.value.max(hi + l * c.half());
        acc.exact &= c.exact;
        Ok(())
    })?;
    Ok(finish(acc))
}

/// $\sup_t\sum_i\sigma_{\max}^2(\Phi_i(t))$ ($\bar\sigma_u$ of eq. `eqn:sigma_bar_u` when the
/// schedules are $\Phi_{u,i}$, $i \in \mathcal{R}_{>0}$); 0 for an empty family.
pub fn sigma_bar_sum(
    schedules: &[&Schedule],
    settings: &BoundSettings,
) -> Result<Bound, ScheduleError> {
    const QUANTITY: &str = "sup_t Σ_i σ_max²(Φ_i(t))";
    if let Some(vals) = sampled_values(schedules) {
        let mut sc = SvScratch::default();
        let (mut best, mut size) = (0.0_f64, 0.0_f64);
        for k in 0..vals[0].len() {
            // Skip samples whose cheap upper bound cannot raise the maximum.
            let mut upper = 0.0;
            for v in &vals {
                let hi = sv_bounds(&v[k]).1;
                size = size.max(hi);
                upper += hi * hi;
            }
            if upper <= best {
                continue;
            }
            best = best.max(vals.iter().map(|v| sc.smax(&v[k]).powi(2)).sum::<f64>());
        }
        squares_in_range(QUANTITY, size, best)?;
        return Ok(Bound::exact(best));
    }
    let mut acc = Acc {
        value: 0.0,
        seen: 0.0,
        exact: true,
    };
    let mut size = 0.0_f64;
    scan(schedules, settings.cells_per_piece, |c| {
        let (mut seen_a, mut seen_b, mut cert) = (0.0, 0.0, 0.0);
        for i in 0..c.at_a.len() {
            let (sa, sb) = (norm2(&c.at_a[i]), norm2(&c.at_b[i]));
            seen_a += sa * sa;
            seen_b += sb * sb;
            let up = sa.max(sb) + c.lips[i] * c.half();
            size = size.max(up);
            cert += up * up;
        }
        acc.seen = acc.seen.max(f64::max(seen_a, seen_b));
        acc.value = acc.value.max(cert);
        acc.exact &= c.exact;
        Ok(())
    })?;
    squares_in_range(QUANTITY, size, acc.value)?;
    Ok(finish(acc))
}

/// $\inf_t\sum_i\sigma_{\min}^2(\Phi_i(t))$ ($\bar\nu_u$ of eq. `eqn:QSR_R` when the schedules
/// are $\Phi_{u,i}$, $i\in\mathcal{R}_{<0}$); 0 for an empty family (an empty sum).
pub fn nu_bar_sum(
    schedules: &[&Schedule],
    settings: &BoundSettings,
) -> Result<Bound, ScheduleError> {
    if schedules.is_empty() {
        return Ok(Bound::exact(0.0));
    }
    const QUANTITY: &str = "inf_t Σ_i σ_min²(Φ_i(t))";
    if let Some(vals) = sampled_values(schedules) {
        let mut sc = SvScratch::default();
        let (mut best, mut size) = (f64::INFINITY, 0.0_f64);
        for k in 0..vals[0].len() {
            // Skip samples whose cheap lower bound cannot lower the minimum.
            let mut lower = 0.0;
            for v in &vals {
                let (_, hi, lo_min) = sv_bounds(&v[k]);
                size = size.max(hi);
                lower += lo_min * lo_min;
            }
            if lower >= best {
                continue;
            }
            best = best.min(vals.iter().map(|v| sc.smin(&v[k]).powi(2)).sum::<f64>());
        }
        squares_in_range(QUANTITY, size, best)?;
        return Ok(Bound::exact(best));
    }
    let mut acc = Acc {
        value: f64::INFINITY,
        seen: f64::INFINITY,
        exact: true,
    };
    let mut size = 0.0_f64;
    scan(schedules, settings.cells_per_piece, |c| {
        let (mut seen_a, mut seen_b, mut cert) = (0.0, 0.0, 0.0);
        for i in 0..c.at_a.len() {
            let ((xa, na), (xb, nb)) = (extremes(&c.at_a[i]), extremes(&c.at_b[i]));
            size = size.max(xa).max(xb);
            seen_a += na * na;
            seen_b += nb * nb;
            let lo = (na.min(nb) - c.lips[i] * c.half()).max(0.0);
            cert += lo * lo;
        }
        acc.seen = acc.seen.min(f64::min(seen_a, seen_b));
        acc.value = acc.value.min(cert);
        acc.exact &= c.exact;
        Ok(())
    })?;
    squares_in_range(QUANTITY, size, acc.value)?;
    Ok(finish(acc))
}
