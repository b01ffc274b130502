//! Newton (defect-correction) refinement of a Riccati solution (step 5 of [`super`]): each step a
//! Lyapunov equation for the closed loop, solved by Bartels–Stewart (`dgees`, `dtrsyl`).

use nalgebra::DMatrix;

use super::super::KypError;
use super::schur::lapack_err;
use super::{Data, NEWTON_STEPS};
use crate::linalg::symmetrize;
use crate::tolerance::RICCATI_NEWTON_RTOL;

/// The tightened Riccati residual $\mathcal R_\eta(P)$, the gain
/// $K = (\hat R - \eta I)^{-1}(B^\top P - \hat S^\top)$ and the relative residual (over the sum
/// of the Frobenius norms of the terms); `None` when $\hat R - \eta I$ is not positive definite.
pub(super) fn riccati_terms(
    data: &Data,
    eta: f64,
    p: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, DMatrix<f64>, f64)> {
    let (n, m) = (data.a.nrows(), data.b.ncols());
    let q_eta = &data.qh - DMatrix::identity(n, n) * eta;
    let chol = (&data.rh - DMatrix::identity(m, m) * eta).cholesky()?;
    let ks = data.b.transpose() * p - data.sh.transpose();
    let k = chol.solve(&ks);
    let quad = symmetrize(&(ks.transpose() * &k));
    let atp = data.a.transpose() * p;
    let res = &atp + atp.transpose() - &q_eta + &quad;
    let denom = q_eta.norm() + 2.0 * atp.norm() + quad.norm();
    let rel = res.norm() / denom.max(f64::MIN_POSITIVE);
    rel.is_finite().then_some((res, k, rel))
}

/// Newton (defect-correction) steps $P \leftarrow P + \Delta$,
/// $(A + BK)^\top\Delta + \Delta(A + BK) = -\mathcal R_\eta(P)$, while the relative residual
/// decreases (at most [`NEWTON_STEPS`]); returns $P$ and its relative residual.
pub(super) fn refine(
    data: &Data,
    eta: f64,
    mut p: DMatrix<f64>,
) -> Result<(DMatrix<f64>, f64), KypError> {
    let Some((mut res, mut k, mut rel)) = riccati_terms(data, eta, &p) else {
        return Ok((p, f64::INFINITY));
    };
    for _ in 0..NEWTON_STEPS {
        if rel <= RICCATI_NEWTON_RTOL {
            break;
        }
        let acl = &data.a + &data.b * &k;
        let Some(delta) = lyapunov(&acl, &(-&res))? else {
            break;
        };
        let next = symmetrize(&(&p + delta));
        match riccati_terms(data, eta, &next) {
            Some((r2, k2, rel2)) if rel2 < rel => (p, res, k, rel) = (next, r2, k2, rel2),
            _ => break,
        }
    }
    Ok((p, rel))
}

/// Solve $A^\top X + XA = C$ (Bartels–Stewart: `dgees`, then `dtrsyl` on the Schur factor);
/// `None` when $A$ and $-A$ have (nearly) common eigenvalues.
pub(super) fn lyapunov(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<Option<DMatrix<f64>>, KypError> {
    let n = a.nrows();
    let ni = n as i32;
    let mut t = a.clone();
    let mut u = DMatrix::zeros(n, n);
    let (mut wr, mut wi, mut bwork) = (vec![0.0; n], vec![0.0; n], vec![0; n]);
    let (mut sdim, mut info) = (0, 0);
    let mut work = vec![0.0; 1];
    for pass in 0..2 {
        let lwork = if pass == 0 { -1 } else { work.len() as i32 };
        // SAFETY: N = LDA = LDVS = n, WR/WI/BWORK of length n, SORT = 'N' (no selection
        // function); the first pass is the workspace query.
        unsafe {
            lapack::dgees(
                b'V',
                b'N',
                None,
                ni,
                t.as_mut_slice(),
                ni,
                &mut sdim,
                &mut wr,
                &mut wi,
                u.as_mut_slice(),
                ni,
                &mut work,
                lwork,
                &mut bwork,
                &mut info,
            );
        }
        if info != 0 {
            return Err(lapack_err("Newton step: Schur form (dgees)", info));
        }
        if pass == 0 {
            work = vec![0.0; (work[0] as usize).max(3 * n + 8)];
        }
    }
    let mut x = u.transpose() * c * &u;
    let mut scale = [1.0];
    // SAFETY: T is n×n quasi-triangular from dgees, X is n×n, all leading dimensions n.
    unsafe {
        lapack::dtrsyl(
            b'T',
            b'N',
            &[1],
            ni,
            ni,
            t.as_slice(),
            ni,
            t.as_slice(),
            ni,
            x.as_mut_slice(),
            ni,
            &mut scale,
            &mut info,
        );
    }
    match info {
        0 if scale[0] > 0.0 => Ok(Some(&u * (x / scale[0]) * u.transpose())),
        0 | 1 => Ok(None),
        _ => Err(lapack_err("Newton step: Sylvester solve (dtrsyl)", info)),
    }
}
