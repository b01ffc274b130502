//! Definition `def:pseudo_commutativity`: $\Phi_y^\top(t) S = S\Phi_u(t)$ for all $t$.

use nalgebra::DMatrix;

use super::grid::{union_grid, SvScratch};
use super::schedule::{SampledSchedule, Schedule};
use super::{check_finite, ScheduleError};
use crate::linalg::{max_abs, norm2, smax_lower, unit_pow2};
use crate::tolerance::{scaled, PSEUDO_COMMUTE_RTOL};

/// The residual $\|\Phi_y^\top S - S\Phi_u\|_F$ of one pair, its scaled tolerance, the verdict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PseudoCommutation {
    /// $\|\Phi_y^\top S - S\Phi_u\|_F$.
    pub residual: f64,
    /// `PSEUDO_COMMUTE_RTOL`$\cdot(\|\Phi_y\|_2 + \|\Phi_u\|_2)\|S\|_2\cdot\max(n_u, n_y)$.
    pub tolerance: f64,
    /// `residual <= tolerance`.
    pub holds: bool,
}

/// Check $\Phi_y^\top S = S\Phi_u$ for $\Phi_u$ ($n_u\times n_u$), $\Phi_y$ ($n_y\times n_y$), $S$ ($n_y\times n_u$).
pub fn pseudo_commutes(
    phi_u: &DMatrix<f64>,
    phi_y: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> Result<PseudoCommutation, ScheduleError> {
    check_finite("phi_u", phi_u)?;
    check_finite("phi_y", phi_y)?;
    check_finite("S", s)?;
    let (ny, nu) = (s.nrows(), s.ncols());
    if phi_u.nrows() != nu || phi_u.ncols() != nu {
        return Err(ScheduleError::Shape {
            name: "phi_u",
            expected_rows: nu,
            expected_cols: nu,
            rows: phi_u.nrows(),
            cols: phi_u.ncols(),
        });
    }
    if phi_y.nrows() != ny || phi_y.ncols() != ny {
        return Err(ScheduleError::Shape {
            name: "phi_y",
            expected_rows: ny,
            expected_cols: ny,
            rows: phi_y.nrows(),
            cols: phi_y.ncols(),
        });
    }
    Ok(residual_unchecked(phi_u, phi_y, s))
}

/// [`pseudo_commutes`] without its shape and finiteness checks.
///
/// Decided on $2^aS$ and $(2^b\Phi_u, 2^b\Phi_y)$ with powers of two that bring their largest
/// entries near 1 (exact, and the condition is homogeneous in each): with entries of $10^{-160}$
/// the residual $10^{-320}$ would square to 0 in the Frobenius norm beside a tolerance that
/// underflows too, and with entries of $10^{160}$ both would overflow, either way a `holds`
/// that is not true. The residual and tolerance reported are scaled back (and may under- or
/// overflow; the verdict does not).
pub(crate) fn residual_unchecked(
    phi_u: &DMatrix<f64>,
    phi_y: &DMatrix<f64>,
    s: &DMatrix<f64>,
) -> PseudoCommutation {
    let a = unit_pow2(max_abs(s));
    let b = unit_pow2(max_abs(phi_u).max(max_abs(phi_y)));
    let (s, phi_u, phi_y) = (s * a, phi_u * b, phi_y * b);
    let residual = (phi_y.transpose() * &s - &s * &phi_u).norm();
    let tolerance = scaled(
        PSEUDO_COMMUTE_RTOL,
        (norm2(&phi_y) + norm2(&phi_u)) * norm2(&s),
        s.nrows().max(s.ncols()),
    );
    PseudoCommutation {
        residual: residual / a / b,
        tolerance: tolerance / a / b,
        holds: residual <= tolerance,
    }
}

/// Whether products of entries of sizes `phi` and `s` (the largest of each) and their sums
/// stay far from underflow and overflow, so that the streamed check needs no scaling.
fn in_safe_range(phi: f64, s: f64) -> bool {
    let p = phi * s;
    p == 0.0 || (p > SAFE_PRODUCT_MIN && p < SAFE_PRODUCT_MAX)
}

/// Products of entries between these bounds leave the residual's squares and the tolerance
/// representable with room to spare (2⁻⁴⁰⁰ and 2⁴⁰⁰; squares at 2^±800, far from 2^±1022).
const SAFE_PRODUCT_MIN: f64 = 3.872_591_914_849_318_3e-121;
const SAFE_PRODUCT_MAX: f64 = 2.582_249_878_086_908_6e120;

/// The residual over its tolerance; $+\infty$ for a nonzero residual whose tolerance is zero
/// (underflowed: $(\|\Phi_y\| + \|\Phi_u\|)\|S\|$ below the smallest double), 0 for none.
pub(crate) fn ratio_of(p: &PseudoCommutation) -> f64 {
    if p.tolerance > 0.0 {
        p.residual / p.tolerance
    } else if p.residual > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// $\|\Phi_y^\top S - S\Phi_u\|_F$ without temporaries.
fn residual_fro(phi_u: &DMatrix<f64>, phi_y: &DMatrix<f64>, s: &DMatrix<f64>) -> f64 {
    let (ny, nu) = (s.nrows(), s.ncols());
    let mut sum = 0.0;
    for j in 0..nu {
        for i in 0..ny {
            let mut v = 0.0;
            for l in 0..ny {
                v += phi_y[(l, i)] * s[(l, j)];
            }
            for l in 0..nu {
                v -= s[(i, l)] * phi_u[(l, j)];
            }
            sum += v * v;
        }
    }
    sum.sqrt()
}

/// Pseudo-commutation of two schedules over their whole horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleCommutation {
    /// The worst pair (largest residual / tolerance ratio).
    pub worst: PseudoCommutation,
    /// The first time at which the worst pair occurs (of the times examined).
    pub worst_time: f64,
    /// Decided for every $t$ (samples on a common grid, or coefficient-wise for polynomials on
    /// common break points: $\Phi_y^\top S - S\Phi_u$ is then a polynomial, zero iff its
    /// coefficients are), rather than on an evaluation grid only.
    pub exact: bool,
    /// Every pair checked holds.
    pub holds: bool,
}

/// Check Definition `def:pseudo_commutativity` for a pair of schedules. Exact for two sampled
/// schedules on one grid and for two polynomial schedules on one set of break points;
/// otherwise evaluated at `resolution` points per interval of the union of break points
/// (then `exact = false`).
pub fn schedules_pseudo_commute(
    phi_u: &Schedule,
    phi_y: &Schedule,
    s: &DMatrix<f64>,
    resolution: usize,
) -> Result<ScheduleCommutation, ScheduleError> {
    check_finite("S", s)?;
    if phi_u.n() != s.ncols() || phi_y.n() != s.nrows() {
        return Err(ScheduleError::Shape {
            name: "S",
            expected_rows: phi_y.n(),
            expected_cols: phi_u.n(),
            rows: s.nrows(),
            cols: s.ncols(),
        });
    }
    let mut worst: Option<(PseudoCommutation, f64)> = None;
    let mut all = true;
    let mut push = |pc: PseudoCommutation, t: f64| {
        all &= pc.holds;
        if worst
            .as_ref()
            .map_or(true, |(w, _)| ratio_of(&pc) > ratio_of(w))
        {
            worst = Some((pc, t));
        }
    };
    let exact = match (phi_u, phi_y) {
        (Schedule::Sampled(a), Schedule::Sampled(b)) if a.times() == b.times() => {
            return Ok(sampled_commute(a, b, s));
        }
        (Schedule::Polynomial(a), Schedule::Polynomial(b)) if a.breaks() == b.breaks() => {
            for (k, (pa, pb)) in a.pieces().iter().zip(b.pieces()).enumerate() {
                let deg = pa.len().max(pb.len());
                for j in 0..deg {
                    let cu = pa
                        .get(j)
                        .cloned()
                        .unwrap_or_else(|| DMatrix::zeros(s.ncols(), s.ncols()));
                    let cy = pb
                        .get(j)
                        .cloned()
                        .unwrap_or_else(|| DMatrix::zeros(s.nrows(), s.nrows()));
                    push(residual_unchecked(&cu, &cy, s), a.breaks()[k]);
                }
            }
            true
        }
        _ => {
            let grid = union_grid(&[phi_u, phi_y])?;
            let m = resolution.max(1);
            for w in grid.windows(2) {
                for p in 0..=m {
                    // Clamped: the last point can round one ulp past the cell (and the horizon).
                    let t = (w[0] + (w[1] - w[0]) * p as f64 / m as f64).min(w[1]);
                    let mid = 0.5 * (w[0] + w[1]);
                    push(
                        residual_unchecked(
                            &phi_u.eval_in_cell(t, mid)?,
                            &phi_y.eval_in_cell(t, mid)?,
                            s,
                        ),
                        t,
                    );
                }
            }
            false
        }
    };
    let (worst, worst_time) = worst.expect("at least one interval");
    Ok(ScheduleCommutation {
        worst,
        worst_time,
        exact,
        holds: all,
    })
}

/// Two sampled schedules on one grid: decided sample by sample, exactly.
fn sampled_commute(
    a: &SampledSchedule,
    b: &SampledSchedule,
    s: &DMatrix<f64>,
) -> ScheduleCommutation {
    // Streamed: ‖S‖₂ once, residual per sample without allocation; the exact norms
    // (for the tolerance) only where cheap lower bounds on ‖Φ‖₂ cannot already show
    // that the pair holds and cannot be the worst one (the result equals the unpruned one).
    let snorm = norm2(s);
    let dim = s.nrows().max(s.ncols());
    let mut sc = SvScratch::default();
    let mut best: Option<(PseudoCommutation, f64, f64)> = None; // (pair, time, ratio)
    let mut every = true;
    let s_max = crate::linalg::max_abs(s);
    for (k, (pu, py)) in a.values().iter().zip(b.values()).enumerate() {
        let phi_max = crate::linalg::max_abs(pu).max(crate::linalg::max_abs(py));
        let pc = if in_safe_range(phi_max, s_max) {
            let residual = residual_fro(pu, py, s);
            let tol_lo = scaled(
                PSEUDO_COMMUTE_RTOL,
                (smax_lower(py) + smax_lower(pu)) * snorm,
                dim,
            );
            if let Some((_, _, w)) = best {
                if tol_lo > 0.0 && residual <= tol_lo && residual / tol_lo <= w {
                    continue;
                }
            }
            let tolerance = scaled(
                PSEUDO_COMMUTE_RTOL,
                (sc.smax(py) + sc.smax(pu)) * snorm,
                dim,
            );
            PseudoCommutation {
                residual,
                tolerance,
                holds: residual <= tolerance,
            }
        } else {
            // Tiny or huge entries: the scaled check of `residual_unchecked`.
            residual_unchecked(pu, py, s)
        };
        every &= pc.holds;
        let r = ratio_of(&pc);
        if best.as_ref().map_or(true, |(_, _, w)| r > *w) {
            best = Some((pc, a.times()[k], r));
        }
    }
    let (worst, worst_time, _) = best.expect("at least one interval");
    ScheduleCommutation {
        worst,
        worst_time,
        exact: true,
        holds: every,
    }
}
