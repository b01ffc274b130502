//! The crossings of the Popov function from the Hamiltonian matrix, when $\hat R$ is
//! well conditioned.
//!
//! **Statement.** For invertible $\hat R$ the finite eigenvalues of the even pencil of
//! [`super`] are the eigenvalues of the $2n\times 2n$ Hamiltonian matrix
//! $$H = \begin{bmatrix} F & -G \\ -Q_r & -F^\top \end{bmatrix},\quad
//! F = A - B\hat R^{-1}\hat S^\top,\ G = B\hat R^{-1}B^\top,\ Q_r = \hat Q - \hat S\hat R^{-1}\hat S^\top.$$
//!
//! *Proof outline.* The last block row of $(\mathcal M - s\mathcal N)v = 0$,
//! $v = (x, \lambda, u)$, is $\hat S^\top x + B^\top\lambda + \hat Ru = 0$, so
//! $u = -\hat R^{-1}(\hat S^\top x + B^\top\lambda)$; substituted into the first two rows it gives
//! $sx = Fx - G\lambda$ and $s\lambda = -Q_rx - F^\top\lambda$, i.e. $H(x;\lambda) = s(x;\lambda)$,
//! and conversely. (Equivalently $\det(\mathcal M - s\mathcal N) = \pm\det\hat R\det(sI - H)$.)
//!
//! *Why.* The eigenvalues of $H$ (LAPACK `dgeev` without vectors: balancing, Hessenberg
//! reduction, QR) cost a fraction of the QZ of the $(2n + m)$ pencil, and each level of an index
//! search is one such computation. Forming $\hat R^{-1}$ loses accuracy through
//! $\kappa(\hat R)$ only, so the route is taken when $\kappa(\hat R) \le$
//! [`HAMILTONIAN_MAX_COND`]; the pencil decides otherwise. Nothing here is a proof: the
//! crossings only place the test frequencies at which $\Pi(j\omega)$ is evaluated.

use nalgebra::DMatrix;

use crate::kyp::KypError;
use crate::linalg::{all_finite, sym_eigenvalues, symmetrize};
use crate::tolerance::HAMILTONIAN_MAX_COND;

/// $H$ of the module documentation; `None` when $\hat R$ is singular or worse conditioned than
/// [`HAMILTONIAN_MAX_COND`] (by its eigenvalues), or a non-finite entry appears.
pub(super) fn hamiltonian(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    rh: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let ev = sym_eigenvalues(rh);
    let (lo, hi) = ev.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
        (lo.min(v.abs()), hi.max(v.abs()))
    });
    // Both signs of R̂ are allowed, a mixed one too: only invertibility matters here.
    if !(lo > 0.0 && hi / lo <= HAMILTONIAN_MAX_COND) {
        return None;
    }
    let mut rhs = DMatrix::zeros(rh.nrows(), 2 * n);
    rhs.view_mut((0, 0), (rh.nrows(), n))
        .copy_from(&sh.transpose());
    rhs.view_mut((0, n), (rh.nrows(), n))
        .copy_from(&b.transpose());
    let sol = rh.clone().lu().solve(&rhs)?;
    let (rs, rb) = (sol.columns(0, n), sol.columns(n, n));
    let f = a - b * rs;
    let g = symmetrize(&(b * rb));
    let qr = symmetrize(&(qh - sh * rs));
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&f);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-qr));
    h.view_mut((n, n), (n, n)).copy_from(&(-f.transpose()));
    all_finite(&h).then_some(h)
}

/// Eigenvalues $(\operatorname{Re}, \operatorname{Im})$ of a square matrix by LAPACK `dgeev`
/// (balancing included, no eigenvectors).
pub(super) fn eigenvalues(h: DMatrix<f64>) -> Result<Vec<(f64, f64)>, KypError> {
    crate::linalg::eigenvalues_dgeev(&h)
        .map(|e| e.into_iter().map(|z| (z.re, z.im)).collect())
        .map_err(|f| KypError::Numerical {
            step: "Hamiltonian eigenvalues (dgeev)",
            reason: format!("LAPACK info = {}", f.info),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// The eigenvalues of $H$ are the finite eigenvalues of the even pencil (QZ), for an
    /// indefinite, well-conditioned $\hat R$ on a 3-state, 2-input example.
    #[test]
    fn hamiltonian_spectrum_is_the_finite_pencil_spectrum() {
        let a = dmatrix![-1.0, 2.0, 0.0; -2.0, -0.5, 1.0; 0.3, 0.0, -3.0];
        let b = dmatrix![1.0, 0.0; 0.5, 1.0; 0.0, 2.0];
        let qh = dmatrix![-1.0, 0.2, 0.0; 0.2, -2.0, 0.1; 0.0, 0.1, 0.5];
        let sh = dmatrix![0.3, -0.1; 0.0, 0.4; 0.2, 0.0];
        let rh = dmatrix![2.0, 0.3; 0.3, -1.5];
        let h = hamiltonian(&a, &b, &qh, &sh, &rh).expect("R̂ invertible, well conditioned");
        let from_h = eigenvalues(h).expect("dgeev converges");
        let (mm, nn) = super::super::even_pencil(&a, &b, &qh, &sh, &rh);
        let from_pencil: Vec<(f64, f64)> = super::super::qz(&mm, &nn)
            .expect("QZ converges")
            .into_iter()
            .filter(|(_, _, be)| be.abs() > 1e-10)
            .map(|(ar, ai, be)| (ar / be, ai / be))
            .collect();
        assert_eq!(from_h.len(), 6);
        assert_eq!(from_pencil.len(), 6);
        // Each eigenvalue of H has a pencil eigenvalue within rounding, and conversely.
        let near = |x: &(f64, f64), set: &[(f64, f64)]| {
            set.iter()
                .any(|y| (x.0 - y.0).hypot(x.1 - y.1) < 1e-10 * (1.0 + x.0.hypot(x.1)))
        };
        for x in &from_h {
            assert!(near(x, &from_pencil), "{x:?} not in {from_pencil:?}");
        }
        for y in &from_pencil {
            assert!(near(y, &from_h), "{y:?} not in {from_h:?}");
        }
    }

    /// A singular or ill-conditioned $\hat R$ is left to the pencil.
    #[test]
    fn ill_conditioned_r_hat_is_refused() {
        let a = dmatrix![-1.0];
        let b = dmatrix![1.0];
        let z = dmatrix![0.0];
        assert!(hamiltonian(&a, &b, &z, &z, &dmatrix![0.0]).is_none());
        let two = dmatrix![1.0, 0.0];
        let r = dmatrix![1.0, 0.0; 0.0, 1e-7];
        assert!(hamiltonian(&a, &two, &z, &dmatrix![0.0, 0.0], &r).is_none());
        let r = dmatrix![1.0, 0.0; 0.0, 1e-5];
        assert!(hamiltonian(&a, &two, &z, &dmatrix![0.0, 0.0], &r).is_some());
    }
}
