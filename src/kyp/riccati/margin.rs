//! The margin estimate of step 4 of [`super`]: how much the supply can be tightened, from the
//! Popov matrix on a frequency grid (one Hessenberg reduction, $O(n^2)$ solves per frequency).

use nalgebra::{Complex, DMatrix};

use super::super::{popov, KypError};
use super::{Data, ETA_GRID_POINTS};
use crate::linalg::{lambda_min, to_complex, CMatrix};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// $\min_\omega \lambda_{\min}(L^{-1}\Pi(j\omega)L^{-*})$ with $LL^* = I + X^*X$,
/// $X = (j\omega I - A)^{-1}B$ (the largest $\eta$ with $\Pi - \eta(I + X^*X) \succeq 0$ at
/// $\omega$: the Popov matrix of the tightened data), over the frequency grid of the system,
/// for the data balanced by `d` = $[T; V]$, together with the frequencies `extra` (where the
/// caller knows the Popov function to be smallest: the peak of an index, the exact test
/// frequencies of the pencil, which a grid misses on a lightly damped resonance); at most
/// $\lambda_{\min}(\hat R)$ (the value at $\omega = \infty$).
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
) -> Result<f64, KypError> {
    let (n, m) = (sys.n_x(), sys.n_u());
    let (t, v) = d.split_at(n);
    let (u, h) = data.a.clone().hessenberg().unpack();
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
    let grid = popov::frequency_grid(sys, ETA_GRID_POINTS);
    for &omega in grid.iter().chain(extra) {
        if !(omega.is_finite() && omega >= 0.0) {
            continue;
        }
        let Some(y) = hessenberg_solve(&h, omega, &rhs) else {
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

/// Solve $(j\omega I - H)Y = R$ for upper Hessenberg $H$ by Gaussian elimination with
/// adjacent-row pivoting, $O(n^2)$ per column; `None` on an exactly zero pivot.
pub(super) fn hessenberg_solve(h: &DMatrix<f64>, omega: f64, rhs: &CMatrix) -> Option<CMatrix> {
    let n = h.nrows();
    let mut k: CMatrix = DMatrix::from_fn(n, n, |i, j| {
        let v = if i <= j + 1 { -h[(i, j)] } else { 0.0 };
        Complex::new(v, if i == j { omega } else { 0.0 })
    });
    let mut y = rhs.clone();
    for c in 0..n.saturating_sub(1) {
        if l1(k[(c + 1, c)]) > l1(k[(c, c)]) {
            k.swap_rows(c, c + 1);
            y.swap_rows(c, c + 1);
        }
        let piv = k[(c, c)];
        if l1(piv) == 0.0 {
            return None;
        }
        let l = k[(c + 1, c)] / piv;
        if l1(l) != 0.0 {
            for j in c..n {
                let v = k[(c, j)];
                k[(c + 1, j)] -= l * v;
            }
            for j in 0..y.ncols() {
                let v = y[(c, j)];
                y[(c + 1, j)] -= l * v;
            }
        }
    }
    back_substitute(&k, &mut y).then_some(y)
}

/// In-place solve of an upper triangular system; false on a zero pivot.
pub(super) fn back_substitute(k: &CMatrix, y: &mut CMatrix) -> bool {
    let n = k.nrows();
    for col in 0..y.ncols() {
        for i in (0..n).rev() {
            let mut acc = y[(i, col)];
            for j in i + 1..n {
                acc -= k[(i, j)] * y[(j, col)];
            }
            let piv = k[(i, i)];
            if l1(piv) == 0.0 {
                return false;
            }
            y[(i, col)] = acc / piv;
        }
    }
    true
}

/// $|\operatorname{Re} z| + |\operatorname{Im} z|$: a pivot size without `hypot` (no overflow or
/// underflow of a square).
fn l1(z: Complex<f64>) -> f64 {
    z.re.abs() + z.im.abs()
}

#[cfg(test)]
#[path = "margin_tests.rs"]
mod margin_tests;
