//! Candidate storages for the singular case $D = 0$, $R = 0$ ($\hat R = 0$: passivity and OSP of
//! strictly proper systems), where the Riccati equation of the supply does not exist.
//!
//! **Statement.** If some symmetric $P$ satisfies $PB = \hat S$ and
//! $M_{11}(P) = A^\top P + PA - \hat Q \preceq -\eta_1 I$, then the regularised data
//! $(\hat Q - \eta_1 I, \hat S, \rho I)$, $\rho > 0$, satisfy the KYP inequality with the same
//! $P$, so their Riccati equation $M_{11}(P) + \eta_1 I + (PB - \hat S)(PB - \hat S)^\top/\rho = 0$
//! has solutions; any solution has $M_{11}(P) \preceq -\eta_1 I$ and
//! $\|PB - \hat S\|_2^2 \le \rho\,\|M_{11}(P) + \eta_1 I\|_2$.
//!
//! *Proof outline.* The first claim is the Schur complement of the regularised KYP matrix,
//! $\operatorname{diag}(M_{11}(P) + \eta_1 I, -\rho I) \preceq 0$. For a solution,
//! $(PB - \hat S)(PB - \hat S)^\top = -\rho(M_{11}(P) + \eta_1 I) \succeq 0$. So as $\rho \to 0$ the
//! equality defect vanishes like $\sqrt\rho$ while the margin $\eta_1$ of $M_{11}$ stays: the
//! symmetric correction $\Delta$ with $(P + \Delta)B = \hat S$ (of norm $O(\|PB - \hat S\|)$, see
//! [`crate::kyp::proof`]'s singular case) then keeps $M_{11}(P + \Delta) \prec 0$. The corrected
//! $P$ is formed here in floating point ($\Delta = TB^+ + (TB^+)^\top - B^{+\top}B^\top TB^+$,
//! $T = \hat S - PB$); the proof re-derives its own bound on the remaining defect.
//!
//! Nothing is accepted here: every candidate goes through the rigorous check.

use nalgebra::DMatrix;

use super::{balancing, solve_tightened, Data, RiccatiCandidate};
use crate::kyp::{lmi, KypError};
use crate::linalg::{all_finite, max_abs, symmetrize};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// Tightenings $\eta_1$ of $\hat Q$ tried, relative to the scale of $M_{11}$
/// ($\|\hat Q\| + \|\hat S\|\|A\|/\|B\|$), largest first.
const Q_TIGHTENINGS: [f64; 4] = [1e-2, 1e-4, 1e-6, 1e-8];

/// Regularisations $\rho$ of $\hat R$, relative to $\eta_1$ (the defect of $PB = \hat S$ scales
/// like $\sqrt{\rho}$).
const REGULARISATIONS: [f64; 2] = [1e-6, 1e-10];

/// Hands the candidates of the module documentation, each corrected towards $PB = \hat S$, to
/// `accept` (the caller's rigorous check) until it takes one; none outside the singular case or
/// when $B$ is not of full column rank.
pub(crate) fn singular_storages(
    sys: &StateSpace,
    supply: &SupplyRate,
    mut accept: impl FnMut(DMatrix<f64>) -> bool,
) -> Result<(), KypError> {
    let exact_zero = |m: &DMatrix<f64>| m.iter().all(|v| *v == 0.0);
    if !(exact_zero(sys.d()) && exact_zero(supply.r())) {
        return Ok(());
    }
    let (qh, sh, _) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    let b = sys.b();
    let Some(pinv) = pseudo_inverse(b) else {
        return Ok(());
    };
    let (n, m) = (sys.n_x(), sys.n_u());
    let scale = tightening_scale(&qh, &sh, sys.a(), b);
    // Zero (Q̂ = 0, and Ŝ = 0 or A = 0), subnormal, infinite or NaN: no usable tightening.
    if !scale.is_normal() {
        return Ok(());
    }
    for tq in Q_TIGHTENINGS {
        let eta1 = tq * scale;
        for tr in REGULARISATIONS {
            let data = Data {
                a: sys.a().clone(),
                b: b.clone(),
                qh: &qh - DMatrix::identity(n, n) * eta1,
                sh: sh.clone(),
                rh: DMatrix::identity(m, m) * (tr * eta1),
            };
            let d = balancing(&data)?;
            let bal = data.scaled(&d);
            let mut take = |c: &RiccatiCandidate| {
                let p = corrected(&c.p, b, &sh, &pinv);
                all_finite(&p) && accept(p)
            };
            if solve_tightened(sys, supply, &bal, &d, 0.0, &mut take)?.1 {
                return Ok(());
            }
        }
    }
    Ok(())
}

/// The scale of $M_{11}$ the tightenings $\eta_1$ are relative to:
/// $\max|\hat Q_{ij}| + \max|\hat S_{ij}|\,\max|A_{ij}| / \max|B_{ij}|$ (a storage with
/// $PB = \hat S$ has size $\|\hat S\|/\|B\|$, so $PA + A^\top P$ has size
/// $\|\hat S\|\|A\|/\|B\|$; a zero $B$ counts as the least normal float).
fn tightening_scale(
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
) -> f64 {
    max_abs(qh) + max_abs(sh) * max_abs(a) / max_abs(b).max(f64::MIN_POSITIVE)
}

/// $B^+ = (B^\top B)^{-1}B^\top$ (`None` without full column rank).
fn pseudo_inverse(b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let btb = b.transpose() * b;
    let chol = btb.cholesky()?;
    let pinv = chol.solve(&b.transpose());
    all_finite(&pinv).then_some(pinv)
}

/// $P + \Delta$ with the symmetric $\Delta$ of the module documentation.
fn corrected(
    p: &DMatrix<f64>,
    b: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    pinv: &DMatrix<f64>,
) -> DMatrix<f64> {
    let p = symmetrize(p);
    let t = sh - &p * b;
    let tb = &t * pinv;
    let delta = &tb + tb.transpose() - pinv.transpose() * (b.transpose() * &t) * pinv;
    symmetrize(&(p + delta))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// For the passivity supply $(0, \tfrac12, 0)$ of the strictly proper $G(s) = 1/(s + 1)$
    /// ($\hat R = 0$), the candidates handed to `accept` satisfy $PB = \hat S$, i.e. $P = 1/2$,
    /// to rounding, and `accept` sees every candidate until it takes one (refusing the first
    /// two here), never a candidate after.
    #[test]
    fn every_candidate_goes_to_accept_until_one_is_taken() {
        let m = |x: f64| DMatrix::from_element(1, 1, x);
        let sys = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0)).expect("valid");
        let supply = SupplyRate::new(m(0.0), m(0.5), m(0.0)).expect("valid");
        let mut seen = Vec::new();
        singular_storages(&sys, &supply, |p| {
            seen.push(p[(0, 0)]);
            seen.len() == 3
        })
        .expect("no LAPACK failure");
        assert_eq!(seen.len(), 3, "{seen:?}");
        assert!(seen.iter().all(|p| (p - 0.5).abs() <= 1e-12), "{seen:?}");
        // Outside the singular case (D ≠ 0) nothing is handed over.
        let with_d = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(1.0)).expect("valid");
        let mut calls = 0;
        singular_storages(&with_d, &supply, |_| {
            calls += 1;
            false
        })
        .expect("no LAPACK failure");
        assert_eq!(calls, 0);
    }

    /// The scale of the tightenings is its formula, $\max|\hat Q| + \max|\hat S|\max|A|/\max|B|$,
    /// on data whose four maxima are distinct ($2 + 3 \cdot 5/4$), with the least normal float for
    /// a zero $B$.
    #[test]
    fn the_tightening_scale_is_its_formula() {
        let qh = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 0.5]);
        let sh = DMatrix::from_row_slice(2, 1, &[-3.0, 1.0]);
        let a = DMatrix::from_row_slice(2, 2, &[-5.0, 1.0, 0.0, -2.0]);
        let b = DMatrix::from_row_slice(2, 1, &[4.0, -1.0]);
        assert_relative_eq!(
            tightening_scale(&qh, &sh, &a, &b),
            5.75,
            max_relative = 4.0 * f64::EPSILON
        );
        let zero_b = DMatrix::zeros(2, 1);
        let huge = 2.0 + 15.0 / f64::MIN_POSITIVE;
        assert_relative_eq!(
            tightening_scale(&qh, &sh, &a, &zero_b),
            huge,
            max_relative = 4.0 * f64::EPSILON
        );
    }

    /// The candidates do not depend on the units of the output: with $C$ scaled by $c$ (so
    /// $\hat S$, $M_{11}$ and every storage by $c$), the tightenings $\eta_1$ scale with
    /// $\|\hat Q\| + \|\hat S\|\|A\|/\|B\|$ and the candidates are $c$ times those of the
    /// unscaled data ($c = 2^{\pm 30}$, exact, on $1/(s + 1) + 1/(s + 3)$, every candidate seen).
    #[test]
    fn the_candidates_scale_with_the_output() {
        let all = |c: f64| {
            let sys = StateSpace::new(
                DMatrix::from_row_slice(2, 2, &[-1.0, 0.0, 0.0, -3.0]),
                DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
                DMatrix::from_row_slice(1, 2, &[c, c]),
                DMatrix::zeros(1, 1),
            )
            .expect("valid");
            let supply = SupplyRate::passive(1).expect("valid");
            let mut seen = Vec::new();
            singular_storages(&sys, &supply, |p| {
                seen.push(p);
                false
            })
            .expect("no LAPACK failure");
            seen
        };
        let unit = all(1.0);
        assert!(unit.len() >= 8, "{}", unit.len());
        for c in [2f64.powi(-30), 2f64.powi(30)] {
            let scaled = all(c);
            assert_eq!(scaled.len(), unit.len(), "c = {c:e}");
            for (ps, p1) in scaled.iter().zip(&unit) {
                let gap = (ps / c - p1).norm();
                assert!(gap <= 1e-9 * p1.norm(), "c = {c:e}: {ps} against {p1}");
            }
        }
    }
}
