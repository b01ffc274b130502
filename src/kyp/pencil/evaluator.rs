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
    pub grid: Vec<f64>,
}

impl<'a> Evaluator<'a> {
    pub(crate) fn new(sys: &'a StateSpace) -> Self {
        let (u, h) = sys.a().clone().hessenberg().unpack();
        let ub = u.transpose() * sys.b();
        let cu = sys.c() * &u;
        let grid = popov::frequency_grid(sys, SAFETY_GRID_POINTS);
        Self {
            sys,
            h,
            ub,
            cu,
            grid,
        }
    }

    /// $G(j\omega)$; `omega = ∞` gives $D$; [`LtiError::PoleOnAxis`] when $j\omega I - H$ is
    /// singular in floating point.
    pub(crate) fn response(&self, omega: f64) -> Result<CMatrix, LtiError> {
        if !omega.is_finite() {
            return self.sys.freq_response(omega);
        }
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
        Ok(to_complex(&self.cu) * x + to_complex(self.sys.d()))
    }
}
