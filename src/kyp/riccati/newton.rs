//! Newton (defect-correction) refinement of a Riccati solution (step 5 of [`super`]): each step a
//! Lyapunov equation for the closed loop, solved by Bartels–Stewart (`dgees`, `dtrsyl`). (A
//! chord variant keeping the first closed loop's Schur form was tried: on a lightly damped
//! 100-state system it stalled at a residual the rigorous check rejects.)
//!
//! **The first step without a Schur form of its own.** Let $H = \begin{bmatrix} F & G \\ \ast
//! & -F^\top\end{bmatrix}$ be the Hamiltonian matrix of the tightened equation
//! ([`super::hamiltonian`]: $F = A - BR^{-1}\hat S^\top$, $G = BR^{-1}B^\top$,
//! $R = \hat R - \eta I$) and $H[U_1; U_2] = [U_1; U_2]T_{11}$ its ordered Schur form, so that
//! $P_0 = U_2U_1^{-1}$. The first block row reads $(F + GP_0)U_1 = U_1T_{11}$, and
//! $F + GP_0 = A + BK(P_0)$ is the closed loop of the first Newton step: it is similar to the
//! quasi-triangular $T_{11}$. Hence $A_{cl}^\top\Delta + \Delta A_{cl} = C$ iff
//! $T_{11}^\top Y + YT_{11} = U_1^\top CU_1$ with $Y = U_1^\top\Delta U_1$: one `dtrsyl` and
//! solves with $U_1^\top$ instead of an $n \times n$ `dgees`. In floating point the similarity
//! holds up to the rounding of $U$ and $P_0$, so the step is an inexact Newton step; when it
//! does not lower the residual it is redone with the closed loop's own Schur form. On the
//! lightly damped 100-state benchmark it gains less than the exact step (the relative
//! residual $1.9\cdot10^{-12} \to 3.2\cdot10^{-13}$ against $1.1\cdot10^{-13}$), and the two
//! exact steps after it end where three exact steps do ($3.4\cdot10^{-15}$, the residual at
//! $0.39\eta$), in half the time of the step it replaces.

use nalgebra::{DMatrix, Dyn, LU};

use super::super::KypError;
use super::schur::lapack_err;
use super::{Data, NEWTON_STEPS};
use crate::linalg::{quasi_triangular_lyapunov, symmetrize, LyapunovSolver};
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

/// The closed loop of the first Newton step as the Hamiltonian's Schur form gives it (module
/// documentation): $T_{11}$, $U_1$ and the LU factors of $U_1^\top$.
pub(super) struct SimilarClosedLoop {
    u1: DMatrix<f64>,
    u1t: LU<f64, Dyn, Dyn>,
    t11: DMatrix<f64>,
}

impl SimilarClosedLoop {
    /// From the basis $[U_1; U_2]$ and $T_{11}$; `None` when $U_1$ is singular in floating point.
    pub(super) fn new(basis: &DMatrix<f64>, t11: DMatrix<f64>) -> Option<Self> {
        let n = basis.ncols();
        let u1 = basis.rows(0, n).into_owned();
        let u1t = u1.transpose().lu();
        u1t.is_invertible().then_some(Self { u1, u1t, t11 })
    }

    /// $\Delta = U_1^{-\top}YU_1^{-1}$ with $T_{11}^\top Y + YT_{11} = U_1^\top CU_1$.
    fn solve(&self, c: &DMatrix<f64>) -> Result<Option<DMatrix<f64>>, KypError> {
        let x = self.u1.transpose() * c * &self.u1;
        let Some(y) = quasi_triangular_lyapunov(&self.t11, x)
            .map_err(|f| lapack_err("Newton step: Sylvester solve (dtrsyl)", f.info))?
        else {
            return Ok(None);
        };
        // Z = U₁⁻ᵀY, then Δᵀ = U₁⁻ᵀZᵀ.
        let Some(z) = self.u1t.solve(&y) else {
            return Ok(None);
        };
        Ok(self.u1t.solve(&z.transpose()).map(|dt| dt.transpose()))
    }
}

/// Newton (defect-correction) steps $P \leftarrow P + \Delta$,
/// $(A + BK)^\top\Delta + \Delta(A + BK) = -\mathcal R_\eta(P)$, while the relative residual
/// decreases (at most [`NEWTON_STEPS`]) and the residual still eats more than
/// [`RICCATI_NEWTON_MARGIN_FRACTION`] of the margin $\eta$; the first step by `similar` when
/// given (module documentation). Returns $P$ and its relative residual.
pub(super) fn refine(
    data: &Data,
    eta: f64,
    mut p: DMatrix<f64>,
    mut similar: Option<SimilarClosedLoop>,
) -> Result<(DMatrix<f64>, f64), KypError> {
    let Some(mut terms) = riccati_terms(data, eta, &p) else {
        return Ok((p, f64::INFINITY));
    };
    for _ in 0..NEWTON_STEPS {
        let (res, k, rel) = &terms;
        // M(P) + ηI ⪯ diag(E, 0) (see `RICCATI_NEWTON_MARGIN_FRACTION`): the gain K drops out.
        let margin_kept = res.norm() <= RICCATI_NEWTON_MARGIN_FRACTION * eta;
        if *rel <= RICCATI_NEWTON_RTOL || margin_kept {
            break;
        }
        let mut next = None;
        if let Some(s) = similar.take() {
            next = s
                .solve(&(-res))?
                .and_then(|d| lowered(data, eta, &p, d, *rel));
        }
        if next.is_none() {
            let solver = schur_of(&(&data.a + &data.b * k))?;
            next = solve(&solver, &(-res))?.and_then(|d| lowered(data, eta, &p, d, *rel));
        }
        let Some((p2, terms2)) = next else {
            break;
        };
        (p, terms) = (p2, terms2);
    }
    Ok((p, terms.2))
}

/// $P + \Delta$ (symmetrized) and its Riccati terms when its relative residual is below `rel`.
#[allow(clippy::type_complexity)]
fn lowered(
    data: &Data,
    eta: f64,
    p: &DMatrix<f64>,
    delta: DMatrix<f64>,
    rel: f64,
) -> Option<(DMatrix<f64>, (DMatrix<f64>, DMatrix<f64>, f64))> {
    let next = symmetrize(&(p + delta));
    let terms = riccati_terms(data, eta, &next)?;
    (terms.2 < rel).then_some((next, terms))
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

    /// $\|E\|_F$ for the candidate $p$.
    fn bound(data: &Data, eta: f64, p: f64) -> f64 {
        let (res, _, _) = riccati_terms(data, eta, &DMatrix::from_element(1, 1, p)).unwrap();
        res.norm()
    }

    /// The Riccati terms of the scalar data at $p = 3$, by hand: $K = p/3.9$, the residual
    /// $-2p + 1.1 + p^2/3.9$ and the relative residual over
    /// $|\hat Q - \eta| + 2|ap| + p^2/3.9$ (the sum of the terms' norms, $A^\top P$ twice).
    #[test]
    fn the_riccati_terms_of_scalar_data_are_the_closed_forms() {
        let (data, eta, _) = scalar();
        let p = 3.0;
        let (res, k, rel) = riccati_terms(&data, eta, &DMatrix::from_element(1, 1, p)).unwrap();
        let want_res = -2.0 * p + 1.1 + p * p / 3.9;
        let want_rel = want_res.abs() / (1.1 + 2.0 * p + p * p / 3.9);
        let close = |a: f64, b: f64| approx::relative_eq!(a, b, max_relative = 1e-14);
        assert!(close(k[(0, 0)], p / 3.9), "{k}");
        assert!(close(res[(0, 0)], want_res), "{res}");
        assert!(close(rel, want_rel), "{rel} vs {want_rel}");
    }

    /// A candidate whose residual keeps all but [`RICCATI_NEWTON_MARGIN_FRACTION`] of the margin
    /// is returned as given, also where $\|E\|(1 + \|K\|)^2$ is above it (the gain does not enter
    /// the bound); one whose residual eats more (between the fraction of η and the fraction
    /// divided by η) is refined onto the root.
    #[test]
    fn newton_steps_only_while_the_residual_eats_the_margin() {
        let (data, eta, root) = scalar();
        let thr = RICCATI_NEWTON_MARGIN_FRACTION * eta;
        for near in [root + 4.4e-5, root + 5.9e-4] {
            let b = bound(&data, eta, near);
            assert!(b < thr && b > 1e-2 * thr, "{b:e}");
            let (p, _) = refine(&data, eta, DMatrix::from_element(1, 1, near), None).unwrap();
            assert_eq!(
                p[(0, 0)].to_bits(),
                near.to_bits(),
                "no step when the margin is kept"
            );
        }
        let (_, k, _) =
            riccati_terms(&data, eta, &DMatrix::from_element(1, 1, root + 5.9e-4)).unwrap();
        assert!(bound(&data, eta, root + 5.9e-4) * (1.0 + k.norm()).powi(2) > thr);
        let far = root + 4.4e-3;
        let b = bound(&data, eta, far);
        assert!(b > thr && b < RICCATI_NEWTON_MARGIN_FRACTION / eta, "{b:e}");
        let (p, rel) = refine(&data, eta, DMatrix::from_element(1, 1, far), None).unwrap();
        assert!(
            (p[(0, 0)] - root).abs() < 1e-2 * 4.4e-3,
            "{} vs {root}",
            p[(0, 0)]
        );
        assert!(bound(&data, eta, p[(0, 0)]) <= thr && rel < 1e-5);
    }

    /// The first step's Lyapunov solve through the Hamiltonian's Schur form is the closed
    /// loop's own: for random data ($n = 3, 6$, $m = 2$, $\hat R - \eta I \succ 0$) whose
    /// Hamiltonian splits $n$/$n$, [`SimilarClosedLoop`] and Bartels–Stewart on
    /// $A + BK(P_0)$ give the same $\Delta$ for a random symmetric right-hand side, to $10^{-8}$
    /// relative, for the stabilizing and the anti-stabilizing solution.
    #[test]
    fn the_similar_closed_loop_solves_the_first_newton_equation() {
        let mut rng = crate::generators::instances::rng(91);
        let mut compared = 0;
        for n in [3, 6, 3, 6] {
            let m = 2;
            let rn = |rng: &mut _, r, c| crate::generators::instances::randn(rng, r, c);
            let data = Data {
                a: rn(&mut rng, n, n) - DMatrix::identity(n, n) * 2.0,
                b: rn(&mut rng, n, m),
                qh: -symmetrize(&(rn(&mut rng, n, n) * rn(&mut rng, n, n).transpose())),
                sh: rn(&mut rng, n, m) * 0.1,
                rh: crate::generators::instances::spd(&mut rng, m, 0.5) + DMatrix::identity(m, m),
            };
            let eta = 0.1;
            let h = super::super::hamiltonian::hamiltonian(&data, eta).expect("well conditioned");
            let schur = super::super::hamiltonian::schur(h).expect("dgees");
            for stable in [true, false] {
                let Some(sub) = schur.ordered_basis(stable).expect("dtrsen") else {
                    continue;
                };
                let p0 = super::super::schur::graph_solution(&sub.basis).expect("U₁ invertible");
                let similar =
                    SimilarClosedLoop::new(&sub.basis, sub.t11.expect("T₁₁")).expect("U₁");
                let (_, k, _) = riccati_terms(&data, eta, &p0).expect("R − ηI ≻ 0");
                let c = symmetrize(&rn(&mut rng, n, n));
                let want = solve(&schur_of(&(&data.a + &data.b * &k)).unwrap(), &c)
                    .unwrap()
                    .expect("unique");
                let got = similar.solve(&c).unwrap().expect("unique");
                let err = (&got - &want).norm() / want.norm();
                assert!(err < 1e-8, "n = {n}, stable = {stable}: {err:e}");
                compared += 1;
            }
        }
        assert!(compared >= 6, "{compared}");
    }

    /// The stopping rule's bound: for every symmetric $P$ (here random, with random data and
    /// $\hat R - \eta I \succ 0$), $M_\eta(P) = M(P) + \eta I \preceq \operatorname{diag}(E, 0)$
    /// with $E$ the tightened Riccati residual, so
    /// $\lambda_{\max}(M(P)) \le \max(\lambda_{\max}(E), 0) - \eta$, whatever the gain $K$.
    #[test]
    fn the_tightened_lmi_is_below_its_riccati_residual() {
        let mut rng = crate::generators::instances::rng(77);
        for (n, m) in [(1, 1), (3, 2), (6, 3)] {
            let rn = |rng: &mut _, r, c| crate::generators::instances::randn(rng, r, c);
            let sym = |x: DMatrix<f64>| symmetrize(&x);
            let rh = crate::generators::instances::spd(&mut rng, m, 0.5);
            let data = Data {
                a: rn(&mut rng, n, n),
                b: rn(&mut rng, n, m),
                qh: sym(rn(&mut rng, n, n)),
                sh: rn(&mut rng, n, m),
                rh,
            };
            let eta = 0.25 * crate::linalg::lambda_min(&data.rh);
            for _ in 0..20 {
                let p = sym(rn(&mut rng, n, n) * 3.0);
                let (res, k, _) = riccati_terms(&data, eta, &p).unwrap();
                let atp = data.a.transpose() * &p;
                let mut lmi = DMatrix::zeros(n + m, n + m);
                let top = &atp + atp.transpose() - &data.qh;
                lmi.view_mut((0, 0), (n, n)).copy_from(&top);
                let off = &p * &data.b - &data.sh;
                lmi.view_mut((0, n), (n, m)).copy_from(&off);
                lmi.view_mut((n, 0), (m, n)).copy_from(&off.transpose());
                lmi.view_mut((n, n), (m, m)).copy_from(&(-&data.rh));
                let lhs = crate::linalg::lambda_max(&lmi);
                let rhs = crate::linalg::lambda_max(&res).max(0.0) - eta;
                let scale = lmi.norm() + res.norm() + k.norm() * off.norm();
                assert!(lhs <= rhs + 1e-12 * scale, "n = {n}: {lhs:e} > {rhs:e}");
            }
        }
    }
}
