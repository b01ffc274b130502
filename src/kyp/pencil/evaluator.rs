//! Frequency responses $G(j\omega)$ of one system in $O(n^2m)$ per frequency (for the exact
//! frequency search of [`super`]).

use nalgebra::DMatrix;

use super::super::hessenberg::ShiftedHessenberg;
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
    h: ShiftedHessenberg,
    ub: CMatrix,
    cu: CMatrix,
    d: CMatrix,
    /// $|CU|$ entrywise, for the size of the terms of $G$ ([`Self::response_with_size`]).
    cu_abs: DMatrix<f64>,
    pub grid: Vec<f64>,
}

impl<'a> Evaluator<'a> {
    pub(crate) fn new(sys: &'a StateSpace) -> Self {
        let (u, h) = sys.a().clone().hessenberg().unpack();
        let ub = to_complex(&(u.transpose() * sys.b()));
        let cu = sys.c() * &u;
        let grid = popov::frequency_grid(sys, SAFETY_GRID_POINTS);
        let cu_abs = cu.abs();
        let (cu, d) = (to_complex(&cu), to_complex(sys.d()));
        Self {
            sys,
            h: ShiftedHessenberg::new(&h),
            ub,
            cu,
            d,
            cu_abs,
            grid,
        }
    }

    /// $G(j\omega)$; `omega = ∞` gives $D$; [`LtiError::PoleOnAxis`] when $j\omega I - H$ is
    /// singular in floating point, [`LtiError::Overflow`] when an entry of $G$ is not finite.
    pub(crate) fn response(&self, omega: f64) -> Result<CMatrix, LtiError> {
        if !omega.is_finite() {
            return self.sys.freq_response(omega);
        }
        let x = self.solve(omega)?;
        crate::lti::representable(&self.cu * x + &self.d, omega)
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
        Ok((
            crate::lti::representable(&self.cu * x + &self.d, omega)?,
            size,
        ))
    }

    /// $X = (j\omega I - H)^{-1}U^\top B$ for finite `omega` ([`LtiError::PoleOnAxis`] when the
    /// Hessenberg system is singular in floating point).
    fn solve(&self, omega: f64) -> Result<CMatrix, LtiError> {
        self.h
            .solve(omega, &self.ub)
            .ok_or(LtiError::PoleOnAxis { omega })
    }
}
