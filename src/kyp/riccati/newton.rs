//! Newton (defect-correction) refinement of a Riccati solution (step 5 of [`super`]): each step a
//! Lyapunov equation for the closed loop, solved by Bartels–Stewart (`dgees`, `dtrsyl`). (A
//! chord variant keeping the first closed loop's Schur form was tried: on a lightly damped
//! 100-state system it stalled at a residual the rigorous check rejects.)

use nalgebra::DMatrix;

use super::super::KypError;
use super::schur::lapack_err;
use super::{Data, NEWTON_STEPS};
use crate::linalg::{symmetrize, LyapunovSolver};
use crate::tolerance::{RICCATI_NEWTON_MARGIN_FRACTION, RICCATI_NEWTON_RTOL};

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
/// decreases (at most [`NEWTON_STEPS`]) and the residual still eats more than
/// [`RICCATI_NEWTON_MARGIN_FRACTION`] of the margin $\eta$; returns $P$ and its relative residual.
pub(super) fn refine(
    data: &Data,
    eta: f64,
    mut p: DMatrix<f64>,
) -> Result<(DMatrix<f64>, f64), KypError> {
    let Some((mut res, mut k, mut rel)) = riccati_terms(data, eta, &p) else {
        return Ok((p, f64::INFINITY));
    };
    for _ in 0..NEWTON_STEPS {
        let margin_kept =
            res.norm() * (1.0 + k.norm()).powi(2) <= RICCATI_NEWTON_MARGIN_FRACTION * eta;
        if rel <= RICCATI_NEWTON_RTOL || margin_kept {
            break;
        }
        let solver = schur_of(&(&data.a + &data.b * &k))?;
        let Some(delta) = solve(&solver, &(-&res))? else {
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

/// The Lyapunov operator of the closed loop, factored (`dgees`).
fn schur_of(acl: &DMatrix<f64>) -> Result<LyapunovSolver, KypError> {
    LyapunovSolver::new(acl).map_err(|f| lapack_err("Newton step: Schur form (dgees)", f.info))
}

/// $\Delta$ with $A_{cl}^\top\Delta + \Delta A_{cl} = C$; `None` when $A_{cl}$ and $-A_{cl}$
/// have (nearly) common eigenvalues.
fn solve(solver: &LyapunovSolver, c: &DMatrix<f64>) -> Result<Option<DMatrix<f64>>, KypError> {
    solver
        .solve(c)
        .map_err(|f| lapack_err("Newton step: Sylvester solve (dtrsyl)", f.info))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scalar data $a = -1$, $b = 1$, $\hat Q = -1$, $\hat S = 0$, $\hat R = 4$ at $\eta = 0.1$:
    /// the tightened equation $-2p + 1.1 + p^2/3.9 = 0$ has the stabilizing root
    /// $p^\star = (7.8 - \sqrt{43.68})/2$.
    fn scalar() -> (Data, f64, f64) {
        let m = |x: f64| DMatrix::from_element(1, 1, x);
        let data = Data {
            a: m(-1.0),
            b: m(1.0),
            qh: m(-1.0),
            sh: m(0.0),
            rh: m(4.0),
        };
        (data, 0.1, (7.8 - 43.68f64.sqrt()) / 2.0)
    }

    /// $\|E\|_F(1 + \|K\|_F)^2$ for the candidate $p$.
    fn bound(data: &Data, eta: f64, p: f64) -> f64 {
        let (res, k, _) = riccati_terms(data, eta, &DMatrix::from_element(1, 1, p)).unwrap();
        res.norm() * (1.0 + k.norm()).powi(2)
    }

    /// A candidate whose residual keeps all but [`RICCATI_NEWTON_MARGIN_FRACTION`] of the margin
    /// is returned as given; one whose residual eats more (a hundredth of η here, between the
    /// fraction of η and the fraction divided by η) is refined onto the root.
    #[test]
    fn newton_steps_only_while_the_residual_eats_the_margin() {
        let (data, eta, root) = scalar();
        let near = root + 4.4e-5;
        let b = bound(&data, eta, near);
        assert!(
            b < RICCATI_NEWTON_MARGIN_FRACTION * eta
                && b > 1e-2 * RICCATI_NEWTON_MARGIN_FRACTION * eta,
            "{b:e}"
        );
        let (p, _) = refine(&data, eta, DMatrix::from_element(1, 1, near)).unwrap();
        assert_eq!(p[(0, 0)], near, "no step when the margin is kept");
        let far = root + 4.4e-3;
        let b = bound(&data, eta, far);
        assert!(
            b > RICCATI_NEWTON_MARGIN_FRACTION * eta && b < RICCATI_NEWTON_MARGIN_FRACTION / eta,
            "{b:e}"
        );
        let (p, rel) = refine(&data, eta, DMatrix::from_element(1, 1, far)).unwrap();
        assert!(
            (p[(0, 0)] - root).abs() < 1e-2 * 4.4e-3,
            "{} vs {root}",
            p[(0, 0)]
        );
        assert!(bound(&data, eta, p[(0, 0)]) <= RICCATI_NEWTON_MARGIN_FRACTION * eta && rel < 1e-5);
        // Between the fraction of η over (1 + |K|)² and times it: ‖E‖ itself is below the
        // threshold, the bound is not, so a step is taken.
        let mid = root + 5.9e-4;
        let (res, _, _) = riccati_terms(&data, eta, &DMatrix::from_element(1, 1, mid)).unwrap();
        let thr = RICCATI_NEWTON_MARGIN_FRACTION * eta;
        assert!(
            res.norm() < thr && bound(&data, eta, mid) > thr,
            "{:e}",
            res.norm()
        );
        let (p, _) = refine(&data, eta, DMatrix::from_element(1, 1, mid)).unwrap();
        assert!(
            (p[(0, 0)] - root).abs() < 1e-2 * 5.9e-4,
            "{} vs {root}",
            p[(0, 0)]
        );
    }
}
