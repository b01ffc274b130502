//! The margin estimate of step 4 of [`super`]: how much the supply can be tightened, from the
//! Popov matrix on a frequency grid (one Hessenberg reduction, $O(n^2)$ solves per frequency).

use nalgebra::{Complex, DMatrix};

use super::super::hessenberg::ShiftedHessenberg;
use super::super::{popov, KypError};
use super::{Data, ETA_GRID_POINTS};
use crate::linalg::{lambda_min, to_complex, CMatrix};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// Where the first margin estimate of [`super::RiccatiSearch::start_with`] evaluates the Popov
/// function ([`margin_estimate`]; $\omega = \infty$ always).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum MarginFrequencies {
    /// The system's frequency grid and the hints.
    GridAndHints,
    /// The hints alone: for a supply whose Popov function is known to be least there (just
    /// inside an index, at its peak), and 60 frequencies fewer. A wrong guess can only
    /// overestimate the margin, and the candidates of a too large tightening then fail.
    HintsOnly,
}

/// $\min_\omega \lambda_{\min}(L^{-1}\Pi(j\omega)L^{-*})$ with $LL^* = I + X^*X$,
/// $X = (j\omega I - A)^{-1}B$ (the largest $\eta$ with $\Pi - \eta(I + X^*X) \succeq 0$ at
/// $\omega$: the Popov matrix of the tightened data), over the frequency grid of the system,
/// for the data balanced by `d` = $[T; V]$, together with the frequencies `extra` (where the
/// caller knows the Popov function to be smallest: the peak of an index, the exact test
/// frequencies of the pencil, which a grid misses on a lightly damped resonance); at most
/// $\lambda_{\min}(\hat R)$ (the value at $\omega = \infty$). With [`MarginFrequencies::HintsOnly`]
/// the grid is left out.
///
/// With $A$ in Hessenberg form $U^\top \tilde A U = H$, $\tilde X = UY$ and
/// $(j\omega I - H)Y = U^\top\tilde B$ costs $O(n^2m)$ per frequency; the Popov matrix is formed
/// from the outputs, $\tilde\Pi = V\Pi V$ with $\Pi = [G; I]^*\begin{bmatrix}Q & S\\ S^\top & R\end{bmatrix}[G; I]$
/// and $G = CT\tilde XV^{-1} + D$ ($O(pnm)$), and $\tilde X^*\tilde X = Y^*Y$ ($U$ orthogonal).
pub(super) fn margin_estimate(
    sys: &StateSpace,
    supply: &SupplyRate,
    data: &Data,
    d: &[f64],
    extra: &[f64],
    at: MarginFrequencies,
) -> Result<f64, KypError> {
    let (n, m) = (sys.n_x(), sys.n_u());
    let (t, v) = d.split_at(n);
    let (u, h) = data.a.clone().hessenberg().unpack();
    let h = ShiftedHessenberg::new(&h);
    let rhs = to_complex(&(u.transpose() * &data.b));
    let ct = DMatrix::from_fn(sys.n_y(), n, |i, j| sys.c()[(i, j)] * t[j]);
    let ctu = to_complex(&(ct * &u));
    let dc = to_complex(sys.d());
    let vc = CMatrix::from_fn(m, m, |i, j| {
        Complex::new(if i == j { v[i] } else { 0.0 }, 0.0)
    });
    let vinv = CMatrix::from_fn(m, m, |i, j| {
        Complex::new(if i == j { 1.0 / v[i] } else { 0.0 }, 0.0)
    });
    let mut mu = lambda_min(&data.rh);
    let grid = match at {
        MarginFrequencies::GridAndHints => popov::frequency_grid(sys, ETA_GRID_POINTS),
        MarginFrequencies::HintsOnly => Vec::new(),
    };
    for &omega in grid.iter().chain(extra) {
        if !(omega.is_finite() && omega >= 0.0) {
            continue;
        }
        let Some(y) = h.solve(omega, &rhs) else {
            continue;
        };
        let g: CMatrix = &ctu * &y * &vinv + &dc;
        let pi = &vc * popov::popov_from_g(&g, supply.q(), supply.s(), supply.r()) * &vc;
        let weight: CMatrix = y.adjoint() * &y + CMatrix::identity(m, m);
        match weighted_min_eig(&pi, weight) {
            Some(v) if v.is_finite() => mu = mu.min(v),
            _ => {
                return Err(KypError::Numerical {
                    step: "Riccati margin estimate",
                    reason: format!("no finite Popov eigenvalue at ω = {omega:e}"),
                })
            }
        }
    }
    Ok(mu)
}

/// $\lambda_{\min}(L^{-1}\Pi L^{-*})$ for $LL^* = W$ (`None` when $W$ is not definite).
fn weighted_min_eig(pi: &CMatrix, weight: CMatrix) -> Option<f64> {
    let c = weight.cholesky()?;
    let l = c.l();
    let half = l.solve_lower_triangular(pi)?;
    let w = l.solve_lower_triangular(&half.adjoint())?;
    Some(crate::linalg::hermitian_min_eig(&((&w + w.adjoint()) * Complex::new(0.5, 0.0))).0)
}

#[cfg(test)]
#[path = "margin_tests.rs"]
mod margin_tests;
