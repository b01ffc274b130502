//! Frequency responses $G(j\omega)$ of one system in $O(n^2m)$ per frequency (for the exact
//! frequency search of [`super`]).

use nalgebra::{Complex, DMatrix};

use super::super::popov;
use super::SAFETY_GRID_POINTS;
use crate::linalg::{to_complex, CMatrix};
use crate::lti::{LtiError, StateSpace};

/// $G(j\omega)$ in $O(n^2 m)$ per frequency after one Hessenberg reduction $A = UHU^\top$:
/// $G(j\omega) = CU(j\omega I - H)^{-1}U^\top B + D$, the Hessenberg system solved by Gaussian
/// elimination with partial pivoting between adjacent rows. Also holds the safety-net grid
/// (which needs the poles, an $O(n^3)$ computation done once).
pub(crate) struct Evaluator<'a> {
    pub sys: &'a StateSpace,
    h: DMatrix<f64>,
    ub: DMatrix<f64>,
    cu: DMatrix<f64>,
    /// $|CU|$ entrywise, for the size of the terms of $G$ ([`Self::response_with_size`]).
    cu_abs: DMatrix<f64>,
    pub grid: Vec<f64>,
}

impl<'a> Evaluator<'a> {
    pub(crate) fn new(sys: &'a StateSpace) -> Self {
        let (u, h) = sys.a().clone().hessenberg().unpack();
        let ub = u.transpose() * sys.b();
        let cu = sys.c() * &u;
        let grid = popov::frequency_grid(sys, SAFETY_GRID_POINTS);
        let cu_abs = cu.abs();
        Self {
            sys,
            h,
            ub,
            cu,
            cu_abs,
            grid,
        }
    }

    /// $G(j\omega)$; `omega = ∞` gives $D$; [`LtiError::PoleOnAxis`] when $j\omega I - H$ is
    /// singular in floating point.
    pub(crate) fn response(&self, omega: f64) -> Result<CMatrix, LtiError> {
        if !omega.is_finite() {
            return self.sys.freq_response(omega);
        }
        let x = self.solve(omega)?;
        Ok(to_complex(&self.cu) * x + to_complex(self.sys.d()))
    }

    /// $G(j\omega)$ and the size of the terms it is summed from,
    /// $\max_{ij}\,(|CU|\,|X| + |D|)_{ij}$ with $X = (j\omega I - H)^{-1}U^\top B$: what the rounding
    /// of $G$ is relative to. It exceeds $\max|G_{ij}|$ when $C(j\omega I - A)^{-1}B$ and $D$
    /// cancel (a zero near $j\omega$, e.g. $s/(s+1) = 1 - 1/(s+1)$ near $\omega = 0$), where a
    /// threshold relative to $|G|$ alone would take rounding for a sign.
    pub(crate) fn response_with_size(&self, omega: f64) -> Result<(CMatrix, f64), LtiError> {
        if !omega.is_finite() {
            let g = self.sys.freq_response(omega)?;
            return Ok((g, crate::linalg::max_abs(self.sys.d())));
        }
        let x = self.solve(omega)?;
        let x_abs = x.map(|z| z.norm());
        let size = crate::linalg::max_abs(&(&self.cu_abs * x_abs + self.sys.d().abs()));
        Ok((to_complex(&self.cu) * x + to_complex(self.sys.d()), size))
    }

    /// $X = (j\omega I - H)^{-1}U^\top B$ for finite `omega` ([`LtiError::PoleOnAxis`] when the
    /// Hessenberg system is singular in floating point).
    fn solve(&self, omega: f64) -> Result<CMatrix, LtiError> {
        let n = self.h.nrows();
        let mut m: CMatrix = self.h.map(|v| Complex::new(-v, 0.0));
        for i in 0..n {
            m[(i, i)] += Complex::new(0.0, omega);
        }
        let mut x = to_complex(&self.ub);
        for k in 0..n.saturating_sub(1) {
            if m[(k + 1, k)].norm() > m[(k, k)].norm() {
                m.swap_rows(k, k + 1);
                x.swap_rows(k, k + 1);
            }
            if m[(k, k)].norm() == 0.0 {
                return Err(LtiError::PoleOnAxis { omega });
            }
            let l = m[(k + 1, k)] / m[(k, k)];
            for j in k..n {
                let v = m[(k, j)];
                m[(k + 1, j)] -= l * v;
            }
            for j in 0..x.ncols() {
                let v = x[(k, j)];
                x[(k + 1, j)] -= l * v;
            }
        }
        for j in 0..x.ncols() {
            for i in (0..n).rev() {
                let mut acc = x[(i, j)];
                for k in i + 1..n {
                    acc -= m[(i, k)] * x[(k, j)];
                }
                x[(i, j)] = acc / m[(i, i)];
            }
        }
        if !x.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
            return Err(LtiError::PoleOnAxis { omega });
        }
        Ok(x)
    }
}
