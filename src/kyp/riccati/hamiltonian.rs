//! The Hamiltonian route of [`super`] for a well-conditioned $\hat R_\eta = \hat R - \eta I$:
//! $H = \begin{bmatrix} F & G \\ Q_r & -F^\top \end{bmatrix}$ formed explicitly through the
//! Cholesky factor $\hat R_\eta = LL^\top$ ($\tilde B = BL^{-\top}$, $\tilde S = \hat SL^{-\top}$,
//! $F = A - \tilde B\tilde S^\top$, $G = \tilde B\tilde B^\top$,
//! $Q_r = \hat Q - \eta I - \tilde S\tilde S^\top$), its real Schur form by `dgees` and the
//! reordering by `dtrsen` (Laub 1979).
//!
//! *Why.* A standard Schur form of the $2n\times 2n$ matrix costs about half of the QZ of the
//! pencil, which is the bulk of a Riccati solve. Forming $\hat R_\eta^{-1}$ loses accuracy only
//! through $\kappa(\hat R_\eta)$; the route is therefore used only when that condition number
//! is below [`HAMILTONIAN_MAX_COND`], the Newton refinement that follows works on the data
//! themselves, and every candidate is still checked independently.

use nalgebra::DMatrix;

use super::super::KypError;
use super::schur::lapack_err;
use super::{Data, Subspace};
use crate::tolerance::{scaled, HAMILTONIAN_MAX_COND, RICCATI_AXIS_RTOL};

/// $H$ for the data tightened by `eta`; `None` when $\hat R_\eta$ is not (well-conditioned)
/// positive definite.
pub(super) fn hamiltonian(data: &Data, eta: f64) -> Option<DMatrix<f64>> {
    let (n, m) = (data.a.nrows(), data.b.ncols());
    let r_eta = &data.rh - DMatrix::identity(m, m) * eta;
    let chol = r_eta.cholesky()?;
    let l = chol.l();
    let diag: Vec<f64> = (0..m).map(|i| l[(i, i)]).collect();
    let (lo, hi) = diag.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    if !(lo > 0.0) || (hi / lo).powi(2) > HAMILTONIAN_MAX_COND {
        return None;
    }
    // X L^{-T} = (L^{-1} X^T)^T.
    let bt = l.solve_lower_triangular(&data.b.transpose())?.transpose();
    let st = l.solve_lower_triangular(&data.sh.transpose())?.transpose();
    let f = &data.a - &bt * st.transpose();
    let g = &bt * bt.transpose();
    let qr = &data.qh - DMatrix::identity(n, n) * eta - &st * st.transpose();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&f);
    h.view_mut((0, n), (n, n))
        .copy_from(&crate::linalg::symmetrize(&g));
    h.view_mut((n, 0), (n, n))
        .copy_from(&crate::linalg::symmetrize(&qr));
    h.view_mut((n, n), (n, n)).copy_from(&(-f.transpose()));
    crate::linalg::all_finite(&h).then_some(h)
}

/// A real Schur form $H = ZTZ^\top$ with the eigenvalues.
pub(super) struct Schur(crate::linalg::RealSchur);

/// Real Schur form of `h` by `dgees` (no ordering; [`crate::linalg::real_schur`]).
pub(super) fn schur(h: DMatrix<f64>) -> Result<Schur, KypError> {
    let rs = crate::linalg::real_schur(&h)
        .map_err(|f| lapack_err("Riccati Schur form (dgees)", f.info))?;
    Ok(Schur(rs))
}

impl Schur {
    /// An eigenvalue within [`RICCATI_AXIS_RTOL`] (relative to `scale`, the norm of $H$) of the
    /// imaginary axis.
    pub(super) fn has_axis_eigenvalue(&self, scale: f64) -> bool {
        let tol = scaled(RICCATI_AXIS_RTOL, scale, self.0.wr.len());
        self.0.wr.iter().any(|re| re.abs() <= tol)
    }

    /// The first `n` Schur vectors after moving the stable (or unstable) eigenvalues to the
    /// top by `dtrsen`, with the leading $n \times n$ block $T_{11}$ of the reordered Schur
    /// factor ($HU = UT_{11}$ for the basis $U$); `None` when the reordering fails or the split
    /// is not `n`/`n`.
    pub(super) fn ordered_basis(&self, stable: bool) -> Result<Option<Subspace>, KypError> {
        let k = self.0.wr.len();
        let select: Vec<i32> = self
            .0
            .wr
            .iter()
            .map(|re| i32::from((*re < 0.0) == stable))
            .collect();
        let reordered = crate::linalg::reordered_schur_vectors(&self.0, &select)
            .map_err(|f| lapack_err("Riccati reordering (dtrsen)", f.info))?;
        Ok(match reordered {
            Some((z, t, msel)) if 2 * msel == k => Some(Subspace {
                basis: z.columns(0, k / 2).into_owned(),
                t11: Some(t.view((0, 0), (k / 2, k / 2)).into_owned()),
            }),
            _ => None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn data(rh: DMatrix<f64>) -> Data {
        Data {
            a: dmatrix![-1.0, 2.0; 0.0, -3.0],
            b: dmatrix![1.0, 0.5; 0.0, 2.0],
            qh: dmatrix![-1.0, 0.2; 0.2, -2.0],
            sh: dmatrix![0.3, -0.1; 0.4, 0.2],
            rh,
        }
    }

    /// $H = \begin{bmatrix} F & BR^{-1}B^\top \\ \hat Q - \eta I - \hat SR^{-1}\hat S^\top & -F^\top\end{bmatrix}$
    /// with $F = A - BR^{-1}\hat S^\top$ and $R = \hat R - \eta I$ (against an explicit inverse),
    /// built while $\kappa(R) \le$ [`HAMILTONIAN_MAX_COND`] and refused beyond it.
    #[test]
    fn the_hamiltonian_is_built_only_for_a_well_conditioned_r() {
        let eta = 0.25;
        let d = data(dmatrix![2.0, 0.3; 0.3, 1.5]);
        let h = hamiltonian(&d, eta).expect("well conditioned");
        let r = &d.rh - DMatrix::identity(2, 2) * eta;
        let ri = r.clone().try_inverse().unwrap();
        let f = &d.a - &d.b * &ri * d.sh.transpose();
        let g = &d.b * &ri * d.b.transpose();
        let q = &d.qh - DMatrix::identity(2, 2) * eta - &d.sh * &ri * d.sh.transpose();
        let want = crate::linalg::block2(&f, &g, &q, &(-f.transpose()));
        assert!((&h - &want).amax() <= 1e-14 * want.amax(), "{h} vs {want}");
        // κ(R̂) = 1e5 is built, 1e7 is not (nor an indefinite R̂ − ηI).
        assert!(hamiltonian(&data(dmatrix![1.0, 0.0; 0.0, 1e-5]), 0.0).is_some());
        assert!(hamiltonian(&data(dmatrix![1.0, 0.0; 0.0, 1e-7]), 0.0).is_none());
        assert!(hamiltonian(&data(dmatrix![1.0, 0.0; 0.0, 0.2]), 0.25).is_none());
    }

    /// A reordering that does not split the spectrum $n/n$ gives no basis: the Schur form of
    /// $\operatorname{diag}(-1, -2, -3, 4)$ has three stable eigenvalues of four. With two of
    /// each the stable basis spans the coordinates of the stable eigenvalues.
    #[test]
    fn an_uneven_split_gives_no_basis() {
        use crate::kyp::riccati::schur::tests::{assert_only_an_even_split_gives_a_basis, diag};
        let uneven = schur(diag([-1.0, -2.0, -3.0, 4.0])).unwrap();
        let even = schur(diag([-1.0, 3.0, -2.0, 4.0])).unwrap();
        assert_only_an_even_split_gives_a_basis(
            |s| uneven.ordered_basis(s).unwrap().map(|b| b.basis),
            |s| even.ordered_basis(s).unwrap().map(|b| b.basis),
        );
    }

    /// An eigenvalue within [`RICCATI_AXIS_RTOL`]$\cdot n$ of the axis, relative to the scale,
    /// is on it: $\pm j$ (a rotation block) is, and beside $\pm 2$ at scale 1 so is
    /// $\pm 10^{-14}$ (the tolerance is $4\cdot10^{-13}$); $\pm 10^{-12}$ and $\pm 1$ are not.
    #[test]
    fn axis_eigenvalues_are_found_within_the_tolerance() {
        use crate::kyp::riccati::schur::tests::diag;
        let rotation = schur(dmatrix![0.0, 1.0; -1.0, 0.0]).unwrap();
        assert!(rotation.has_axis_eigenvalue(1.0));
        for (re, axis) in [(1e-14, true), (1e-12, false), (1.0, false)] {
            let s = schur(diag([-re, re, -2.0, 2.0])).unwrap();
            assert_eq!(s.has_axis_eigenvalue(1.0), axis, "±{re:e}");
        }
    }
}
