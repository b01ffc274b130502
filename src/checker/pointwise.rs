//! Per-sample checks of the results that are pointwise in time: Lemma 2
//! ($\operatorname{blkdiag}(Q_i) + \varepsilon\Psi_k^\top\Psi_k\preceq 0$), Lemma 3
//! ($\sum_i\Phi_{u,i,k}^\top R_i\Phi_{u,i,k}\preceq\delta\mathbf{1}$) and Lemma `lemma:AS_eq_SB`
//! (pseudo-commutation at every sample). On piecewise-constant schedules these are exact
//! checks of the lemmas for all $t$: they are the integrands of the lemmas' inequalities.
//!
//! **Scaling.** Each sample's inequality is decided on a copy multiplied by exact powers of two
//! ([`Scales`]): the schedule by $2^{-e_\Phi}$ and the two terms by $2^{-E}$, $E$ the exponent of
//! the larger. Both inequalities are homogeneous in these, so the verdict and the relative
//! $\lambda_{\max}$ are unchanged; without it, schedules of $10^{-170}$ make
//! $\Phi^\top R\Phi$ underflow to 0 beside a scale that underflows too, and a violated
//! inequality would read as holding.

use nalgebra::DMatrix;

use super::CheckerError;
use crate::linalg::{block_diag, exponent, lambda_max, ldexp, max_abs, norm2, symmetrize};
use crate::scheduling::pseudo_commute::{ratio_of, residual_unchecked};
use crate::scheduling::SampledSchedule;
use crate::tolerance::{scaled, POINTWISE_RTOL};

/// Worst sample of a pointwise matrix inequality $M_k\preceq0$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointwiseReport {
    /// $\max_k\lambda_{\max}(M_k)/\mathrm{scale}_k$.
    pub worst_relative: f64,
    /// Its interval $k$ (the first, when several attain it).
    pub worst_interval: usize,
    /// Every sample within `POINTWISE_RTOL`$\cdot\dim$.
    pub holds: bool,
}

fn grid_check(schedules: &[&SampledSchedule]) -> Result<usize, CheckerError> {
    let first = schedules.first().ok_or(CheckerError::Empty)?;
    for (i, s) in schedules.iter().enumerate() {
        if s.times() != first.times() {
            return Err(CheckerError::Grid {
                name: "schedule",
                index: i,
            });
        }
    }
    Ok(first.intervals())
}

fn report(vals: impl Iterator<Item = (f64, f64, usize)>) -> PointwiseReport {
    let mut worst = PointwiseReport {
        worst_relative: f64::NEG_INFINITY,
        worst_interval: 0,
        holds: true,
    };
    for (k, (l, scale, dim)) in vals.enumerate() {
        let r = l / scale.max(f64::MIN_POSITIVE);
        if r > worst.worst_relative {
            worst.worst_relative = r;
            worst.worst_interval = k;
        }
        worst.holds &= r <= scaled(POINTWISE_RTOL, 1.0, dim);
    }
    worst
}

/// Exact powers of two for one sample of $A + cB^\top XB$ (Lemma 2: $A = \operatorname{blkdiag}(Q_i)$,
/// $c = \varepsilon$, $B = \Psi$, $X = \mathbf 1$; Lemma 3: $A = -\delta\mathbf 1$, and
/// $\sum_i\Phi_i^\top R_i\Phi_i$ with $c = 1$): $B$ is multiplied by `b`, and $A$ and $cX$ by
/// `a` and `x` chosen so that the larger of the two terms has its largest entry near 1.
struct Scales {
    b: i32,
    a: i32,
    x: i32,
}

impl Scales {
    /// From the exponents of $\|A\|_{\max}$, of $\|cX\|_{\max}$ and of $\|B\|_{\max}$ (`None` for a
    /// zero term).
    fn new(a: Option<i32>, cx: Option<i32>, b: Option<i32>) -> Self {
        let eb = b.unwrap_or(0);
        let quad = cx.map(|e| e + 2 * eb);
        let big = a.into_iter().chain(quad).max().unwrap_or(0);
        Self {
            b: -eb,
            a: -big,
            x: 2 * eb - big,
        }
    }
}

/// Lemma 2 at every sample.
///
/// # Errors
/// [`CheckerError`] for schedules or supplies of incompatible shapes.
pub fn lemma2_pointwise(
    qs: &[DMatrix<f64>],
    phi_y: &[&SampledSchedule],
    epsilon: f64,
) -> Result<PointwiseReport, CheckerError> {
    let kk = grid_check(phi_y)?;
    if qs.len() != phi_y.len() {
        return Err(CheckerError::Count {
            name: "Q_i",
            expected: phi_y.len(),
            got: qs.len(),
        });
    }
    let qrefs: Vec<&DMatrix<f64>> = qs.iter().collect();
    let bq = block_diag(&qrefs);
    let ny = phi_y[0].n();
    let eq = exponent(max_abs(&bq));
    Ok(report((0..kk).map(|k| {
        let mut psi = DMatrix::zeros(ny, ny * phi_y.len());
        for (i, s) in phi_y.iter().enumerate() {
            psi.view_mut((0, i * ny), (ny, ny))
                .copy_from(&s.values()[k]);
        }
        let sc = Scales::new(eq, exponent(epsilon), exponent(max_abs(&psi)));
        let psi = psi.map(|v| ldexp(v, sc.b));
        let (bq, eps) = (bq.map(|v| ldexp(v, sc.a)), ldexp(epsilon, sc.x));
        let m = &bq + psi.transpose() * &psi * eps;
        (
            lambda_max(&symmetrize(&m)),
            norm2(&bq) + eps.abs() * norm2(&psi).powi(2),
            m.nrows(),
        )
    })))
}

/// Lemma 3 at every sample.
///
/// # Errors
/// [`CheckerError`] for schedules or supplies of incompatible shapes.
pub fn lemma3_pointwise(
    rs: &[DMatrix<f64>],
    phi_u: &[&SampledSchedule],
    delta: f64,
) -> Result<PointwiseReport, CheckerError> {
    let kk = grid_check(phi_u)?;
    if rs.len() != phi_u.len() {
        return Err(CheckerError::Count {
            name: "R_i",
            expected: phi_u.len(),
            got: rs.len(),
        });
    }
    let nu = phi_u[0].n();
    let er = exponent(rs.iter().map(max_abs).fold(0.0, f64::max));
    Ok(report((0..kk).map(|k| {
        let ep = exponent(
            phi_u
                .iter()
                .map(|s| max_abs(&s.values()[k]))
                .fold(0.0, f64::max),
        );
        let sc = Scales::new(exponent(delta), er, ep);
        let d = ldexp(delta, sc.a);
        let mut m = DMatrix::identity(nu, nu) * -d;
        let mut scale = d.abs();
        for (r, s) in rs.iter().zip(phi_u) {
            let (p, r) = (
                s.values()[k].map(|v| ldexp(v, sc.b)),
                r.map(|v| ldexp(v, sc.x)),
            );
            m += p.transpose() * &r * &p;
            scale += norm2(&r) * norm2(&p).powi(2);
        }
        (lambda_max(&symmetrize(&m)), scale, nu)
    })))
}

/// Pseudo-commutation of every pair at every sample: the worst residual over its tolerance.
///
/// # Errors
/// [`CheckerError`] for schedules or $S$ of incompatible shapes.
pub fn pseudo_commute_pointwise(
    s: &[DMatrix<f64>],
    phi_u: &[&SampledSchedule],
    phi_y: &[&SampledSchedule],
) -> Result<PointwiseReport, CheckerError> {
    let kk = grid_check(phi_u)?;
    grid_check(phi_y)?;
    let mut worst = PointwiseReport {
        worst_relative: 0.0,
        worst_interval: 0,
        holds: true,
    };
    for k in 0..kk {
        for i in 0..s.len() {
            let pc = residual_unchecked(&phi_u[i].values()[k], &phi_y[i].values()[k], &s[i]);
            let r = ratio_of(&pc);
            if r > worst.worst_relative {
                worst.worst_relative = r;
                worst.worst_interval = k;
            }
            worst.holds &= pc.holds;
        }
    }
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The report is the largest $\lambda/\text{scale}$ at the first interval attaining it, and
    /// holds iff every interval is within the tolerance.
    #[test]
    fn the_worst_interval_is_the_first_to_attain_the_largest_ratio() {
        let tie = report([(2.0, 4.0, 1), (-1.0, 1.0, 1), (1.0, 2.0, 1)].into_iter());
        assert_eq!(tie.worst_interval, 0);
        assert!(approx::relative_eq!(tie.worst_relative, 0.5) && !tie.holds);
        let ok = report([(-3.0, 1.0, 2), (-1.0, 2.0, 2), (0.0, 1.0, 2)].into_iter());
        assert_eq!(ok.worst_interval, 2);
        assert!(ok.holds);
    }
}
