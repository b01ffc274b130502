//! The KYP matrix of Lemma `eqn:QSR_LMI_Lemma` as an affine expression, with the reduction of
//! its singular case.
//!
//! $$M(P) = \begin{bmatrix} PA + A^\top P - \hat Q & PB - \hat S \\ (PB - \hat S)^\top & -\hat R \end{bmatrix},
//! \quad \hat Q = C^\top Q C,\ \hat S = C^\top S + C^\top Q D,\ \hat R = D^\top Q D + D^\top S + S^\top D + R.$$
//!
//! **Singular case.** If $\hat R w = 0$ then $M(P) \preceq 0$ forces $(PB - \hat S)w = 0$ (a zero
//! diagonal entry of a negative semidefinite matrix has a zero row). With $W$ an orthonormal
//! basis of the null space of $\hat R$ and $W_\perp$ of its complement, $M(P) \preceq 0$ iff
//! $(PB - \hat S)W = 0$ and the *reduced* matrix
//! $M_r(P) = \begin{bmatrix} PA + A^\top P - \hat Q & (PB - \hat S)W_\perp \\ \cdot & -W_\perp^\top \hat R W_\perp\end{bmatrix} \preceq 0$
//! (congruence by the orthogonal $[I, 0; 0, [W_\perp\ W]]$). The reduced matrix can be
//! strictly negative, so a margin can be imposed on it and the equality kept exact.

use nalgebra::DMatrix;

use crate::lmi::{AffExpr, LmiError, Problem, Scalar, SymVar};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// A family of supply rates affine in one parameter $\theta$:
/// $(Q_0 + \theta Q_1,\ S_0 + \theta S_1,\ R_0 + \theta R_1)$.
#[derive(Debug, Clone)]
pub(crate) struct SupplyFamily {
    pub q0: DMatrix<f64>,
    pub q1: DMatrix<f64>,
    pub s0: DMatrix<f64>,
    pub s1: DMatrix<f64>,
    pub r0: DMatrix<f64>,
    pub r1: DMatrix<f64>,
}

impl SupplyFamily {
    pub fn fixed(s: &SupplyRate) -> Self {
        let (ny, nu) = (s.n_y(), s.n_u());
        Self {
            q0: s.q().clone(),
            q1: DMatrix::zeros(ny, ny),
            s0: s.s().clone(),
            s1: DMatrix::zeros(ny, nu),
            r0: s.r().clone(),
            r1: DMatrix::zeros(nu, nu),
        }
    }
}

/// $(\hat Q, \hat S, \hat R)$ of a fixed supply.
pub(crate) fn hats(
    sys: &StateSpace,
    q: &DMatrix<f64>,
    s: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let (c, d) = (sys.c(), sys.d());
    let qh = c.transpose() * q * c;
    let sh = c.transpose() * s + c.transpose() * q * d;
    let rh = d.transpose() * q * d + d.transpose() * s + s.transpose() * d + r;
    (
        crate::linalg::symmetrize(&qh),
        sh,
        crate::linalg::symmetrize(&rh),
    )
}

/// The KYP matrix $M(P)$ at a given $P$ (no solver involved).
pub fn kyp_matrix(sys: &StateSpace, supply: &SupplyRate, p: &DMatrix<f64>) -> DMatrix<f64> {
    let (qh, sh, rh) = hats(sys, supply.q(), supply.s(), supply.r());
    let m11 = p * sys.a() + sys.a().transpose() * p - qh;
    let m12 = p * sys.b() - sh;
    crate::linalg::symmetrize(&crate::linalg::block2(&m11, &m12, &m12.transpose(), &(-rh)))
}

/// The pieces of a KYP LMI in a problem: the storage variable and the constraint expressions.
pub(crate) struct KypLmi {
    pub p: SymVar,
    /// Reduced matrix $M_r(P, \theta)$ (must be $\preceq 0$).
    pub reduced: AffExpr,
    /// $(PB - \hat S(\theta))W$ (must be $0$), `None` when $\hat R$ has no common null space.
    pub equality: Option<AffExpr>,
    /// $W$, the null space of $\hat R$.
    pub w: DMatrix<f64>,
}

/// Add the variable $P$ and build the reduced KYP LMI for a supply family, with $\theta$ either
/// a decision variable or absent (fixed supply).
pub(crate) fn build(
    problem: &mut Problem,
    sys: &StateSpace,
    fam: &SupplyFamily,
    theta: Option<Scalar>,
    null_rtol: f64,
) -> Result<KypLmi, LmiError> {
    let n = sys.n_x();
    let nu = sys.n_u();
    let p = problem.symmetric(n);
    let pe = p.expr();
    let (qh0, sh0, rh0) = hats(sys, &fam.q0, &fam.s0, &fam.r0);
    // The θ-parts are linear (no constant): hats of (Q1, S1, R1).
    let (qh1, sh1, rh1) = hats(sys, &fam.q1, &fam.s1, &fam.r1);
    let with_theta = |c0: &DMatrix<f64>, c1: &DMatrix<f64>| -> Result<AffExpr, LmiError> {
        let base = AffExpr::constant(c0.clone());
        match theta {
            Some(t) if crate::linalg::max_abs(c1) > 0.0 => base.add(&t.times(c1)),
            _ => Ok(base),
        }
    };
    let qh = with_theta(&qh0, &qh1)?;
    let sh = with_theta(&sh0, &sh1)?;
    let rh = with_theta(&rh0, &rh1)?;
    let w = r_hat_null_space(sys, fam, &rh0, theta.is_some().then_some(&rh1), null_rtol);
    let w_perp = crate::linalg::orthogonal_complement(&w, nu);
    let m11 = pe.rmul(sys.a())?.he()?.sub(&qh)?;
    let pb_s = pe.rmul(sys.b())?.sub(&sh)?;
    let reduced = if w_perp.ncols() == 0 {
        m11
    } else {
        let m12 = pb_s.rmul(&w_perp)?;
        let m22 = rh.lmul(&w_perp.transpose())?.rmul(&w_perp)?.scale(-1.0);
        AffExpr::block(&[vec![m11, m12.clone()], vec![m12.transpose(), m22]])?
    };
    let equality = if w.ncols() == 0 {
        None
    } else {
        Some(pb_s.rmul(&w)?)
    };
    Ok(KypLmi {
        p,
        reduced,
        equality,
        w,
    })
}

/// An orthonormal basis $W$ of the common null space of $\hat R_0$ and (when $\theta$ is a
/// variable) $\hat R_1$: the directions in which $\hat R(\theta)$ vanishes for every $\theta$,
/// the eigenvalues of $\hat R_0^2 + \hat R_1^2$ at most $(\rho\, s\, n_u)^2$, with $\rho$ =
/// `null_rtol` and $s$ the [`r_hat_term_scale`]. Judged against the size of the terms $\hat R$
/// is formed from, not against $\|A\|$ or $\|\hat Q\|$: a fast pole or a large $C$ must not
/// make a definite $\hat R = R$ look singular.
pub(crate) fn r_hat_null_space(
    sys: &StateSpace,
    fam: &SupplyFamily,
    rh0: &DMatrix<f64>,
    rh1: Option<&DMatrix<f64>>,
    null_rtol: f64,
) -> DMatrix<f64> {
    let mut stacked = rh0 * rh0;
    let mut scale = r_hat_term_scale(sys, &fam.q0, &fam.s0, &fam.r0);
    if let Some(rh1) = rh1 {
        stacked += rh1 * rh1;
        scale = scale.max(r_hat_term_scale(sys, &fam.q1, &fam.s1, &fam.r1));
    }
    null_space_of_squares(
        &stacked,
        crate::tolerance::scaled(null_rtol, scale, sys.n_u()),
    )
}

/// The largest entry of $|D|^\top|Q||D| + |D|^\top|S| + |S|^\top|D| + |R|$: a bound on the
/// terms $\hat R = D^\top QD + D^\top S + S^\top D + R$ is summed from, the scale of its rounding.
fn r_hat_term_scale(sys: &StateSpace, q: &DMatrix<f64>, s: &DMatrix<f64>, r: &DMatrix<f64>) -> f64 {
    let (d, q, s, r) = (sys.d().abs(), q.abs(), s.abs(), r.abs());
    let dts = d.transpose() * &s;
    crate::linalg::max_abs(&(d.transpose() * q * &d + &dts + dts.transpose() + r))
}

/// The eigenvectors of `squares` (a sum of squares $\sum_k \hat R_k^2$) whose eigenvalues are at
/// most `tol`$^2$: the tolerance is on the singular values of the stacked $[\hat R_0; \hat R_1]$,
/// not on their squares (which would make it $\sqrt{\texttt{tol}}$ relative).
fn null_space_of_squares(squares: &DMatrix<f64>, tol: f64) -> DMatrix<f64> {
    let n = squares.nrows();
    if n == 0 {
        return DMatrix::zeros(0, 0);
    }
    let (vals, vecs) = crate::linalg::sym_eig(squares);
    let cols: Vec<usize> = (0..n).filter(|&i| vals[i].abs() <= tol * tol).collect();
    let mut out = DMatrix::zeros(n, cols.len());
    for (k, &i) in cols.iter().enumerate() {
        out.set_column(k, &vecs.column(i));
    }
    out
}

/// Eigenvalues of $LL^\top$ (squared singular values of the repair's linear map) below this
/// fraction of the largest count as zero: directions in which no symmetric $\Delta P$ moves
/// $\Delta P\,BW$ are left alone rather than divided by rounding.
const EQUALITY_REPAIR_EIG_RTOL: f64 = 1e-12;

/// Least-norm symmetric correction making $P B W = \hat S W$ hold to rounding: the solver's
/// point satisfies the equality only to its own tolerance, and an exactly zero block is what
/// makes the full $M(P)$ negative semidefinite rather than nearly so.
pub(crate) fn repair_equality(
    p: &DMatrix<f64>,
    bw: &DMatrix<f64>,
    target: &DMatrix<f64>,
) -> DMatrix<f64> {
    let n = p.nrows();
    let k = bw.ncols();
    if k == 0 {
        return p.clone();
    }
    let resid = target - p * bw; // n×k
    let nv = crate::lmi::svec::triangular_number(n);
    // Matrix of the linear map svec-coordinates(ΔP) ↦ vec(ΔP·BW), with ΔP = Σ v_ij E_ij.
    let mut l = DMatrix::zeros(n * k, nv);
    for j in 0..n {
        for i in 0..=j {
            let col = crate::lmi::svec::svec_index(i, j);
            let mut e = DMatrix::zeros(n, n);
            e[(i, j)] = 1.0;
            e[(j, i)] = 1.0;
            let img = e * bw;
            for c in 0..k {
                for r in 0..n {
                    l[(c * n + r, col)] = img[(r, c)];
                }
            }
        }
    }
    let rhs = nalgebra::DVector::from_iterator(
        n * k,
        (0..k)
            .flat_map(|c| (0..n).map(move |r| (c, r)))
            .map(|(c, r)| resid[(r, c)]),
    );
    // Least-norm solution v = Lᵀ(LLᵀ)⁺r through a symmetric eigendecomposition (nalgebra's SVD
    // has been seen to return wrong singular vectors for rank-deficient matrices).
    let llt = &l * l.transpose();
    let (vals, vecs) = crate::linalg::sym_eig(&llt);
    let top = vals.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut y = nalgebra::DVector::zeros(n * k);
    for (i, &lam) in vals.iter().enumerate() {
        if lam > EQUALITY_REPAIR_EIG_RTOL * top {
            let q = vecs.column(i);
            y += q * (q.dot(&rhs) / lam);
        }
    }
    let v = l.transpose() * y;
    let mut dp = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in 0..=j {
            let val = v[crate::lmi::svec::svec_index(i, j)];
            dp[(i, j)] = val;
            dp[(j, i)] = val;
        }
    }
    p + dp
}

#[cfg(test)]
mod tests {
    use super::{hats, r_hat_null_space, r_hat_term_scale, repair_equality, SupplyFamily};
    use crate::lti::StateSpace;
    use crate::supply::SupplyRate;
    use crate::tolerance::RANK_RTOL;
    use nalgebra::{dmatrix, DMatrix};

    /// The rounding scale of $\hat R$ is the largest entry of
    /// $|D|^\top|Q||D| + |D|^\top|S| + |S|^\top|D| + |R|$, here (by hand, in integers)
    /// $\begin{bmatrix} 7 & 15 \\ 15 & 41 \end{bmatrix}$: 41, although signs cancel in $\hat R$.
    #[test]
    fn the_r_hat_term_scale_sums_absolute_terms() {
        let eye = DMatrix::identity(2, 2);
        let d = dmatrix![1.0, -2.0; 0.0, 3.0];
        let sys = StateSpace::new(-&eye, eye.clone(), eye.clone(), d).unwrap();
        let q = dmatrix![-1.0, 1.0; 1.0, -2.0];
        let s = dmatrix![1.0, -1.0; 2.0, 0.0];
        let r = dmatrix![4.0, 1.0; 1.0, -3.0];
        let scale = r_hat_term_scale(&sys, &q, &s, &r);
        assert!(approx::abs_diff_eq!(scale, 41.0, epsilon = 0.0), "{scale}");
    }

    fn null_dim(sys: &StateSpace, fam: &SupplyFamily, with_theta: bool) -> usize {
        let (_, _, rh0) = hats(sys, &fam.q0, &fam.s0, &fam.r0);
        let (_, _, rh1) = hats(sys, &fam.q1, &fam.s1, &fam.r1);
        r_hat_null_space(sys, fam, &rh0, with_theta.then_some(&rh1), RANK_RTOL).ncols()
    }

    /// A fast pole and a large $C$ ($A = -10^9$, $C = 10^9$, so $\hat Q = -10^{18}$) leave the
    /// $\mathcal L_2$ supply's $\hat R = \gamma^2 = 1.21$ definite: no null direction.
    #[test]
    fn a_fast_pole_leaves_a_definite_r_hat_definite() {
        let sys = StateSpace::new(dmatrix![-1e9], dmatrix![1.0], dmatrix![1e9], dmatrix![0.0]);
        let fam = SupplyFamily::fixed(&SupplyRate::l2_gain(1, 1, 1.1).unwrap());
        assert_eq!(null_dim(&sys.unwrap(), &fam, false), 0);
    }

    /// $\hat R = I - D^\top D$ with $D = \operatorname{diag}(1, 0.5)\,V$, $V$ the rotation by 0.3
    /// ($\gamma = 1$), is singular in exact arithmetic, with its zero eigenvalue left nonzero by
    /// rounding: it has one null direction, $V^\top e_1 = (\cos 0.3, -\sin 0.3)$ to rounding.
    #[test]
    fn a_rounded_singular_r_hat_has_its_null_direction() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let d = dmatrix![1.0, 0.0; 0.0, 0.5] * dmatrix![c, -s; s, c];
        let eye = DMatrix::identity(2, 2);
        let sys = StateSpace::new(-&eye, eye.clone(), eye.clone(), d).unwrap();
        let supply = SupplyRate::l2_gain(2, 2, 1.0).unwrap();
        let fam = SupplyFamily::fixed(&supply);
        let (_, _, rh0) = hats(&sys, &fam.q0, &fam.s0, &fam.r0);
        let smallest = crate::linalg::sym_eig(&rh0)
            .0
            .iter()
            .fold(f64::INFINITY, |m, v| m.min(v.abs()));
        assert!(smallest > 0.0 && smallest < 1e-15, "{smallest}");
        let w = r_hat_null_space(&sys, &fam, &rh0, None, RANK_RTOL);
        assert_eq!(w.ncols(), 1);
        let along = (w[(0, 0)] * c - w[(1, 0)] * s).abs();
        assert!(approx::abs_diff_eq!(along, 1.0, epsilon = 1e-12), "{w}");
    }

    /// The tolerance is on $|\lambda(\hat R)|$, not on $\lambda(\hat R)^2$: with $D = 0$ and
    /// $R = \operatorname{diag}(10^6, r)$ the threshold is $10^{-9}\cdot 10^6\cdot 2 = 2\cdot
    /// 10^{-3}$, so $r = 10^{-2}$ is definite and $r = 10^{-4}$ a null direction (on the
    /// squares, $10^{-2}$ and even $r = 1$ would count as zero: $1 \le 2\cdot10^{3}$).
    #[test]
    fn the_null_tolerance_is_on_the_eigenvalues_of_r_hat() {
        let eye = DMatrix::identity(2, 2);
        let sys = StateSpace::new(-&eye, eye.clone(), eye.clone(), DMatrix::zeros(2, 2));
        let sys = sys.unwrap();
        for (r, null) in [(1.0, 0), (1e-2, 0), (1e-4, 1)] {
            let supply = SupplyRate::new(-&eye, DMatrix::zeros(2, 2), dmatrix![1e6, 0.0; 0.0, r]);
            let fam = SupplyFamily::fixed(&supply.unwrap());
            assert_eq!(null_dim(&sys, &fam, false), null, "r = {r:e}");
        }
    }

    /// With $\theta$ a variable, a direction is null only if both $\hat R_0$ and $\hat R_1$
    /// vanish on it: $R_0 = 0$, $R_1 = I$ ($D = 0$) has a two-dimensional null space at fixed
    /// $\theta$ and none when $\theta$ varies; $R_0 = I$, $R_1 = -\tfrac12 I$ (where
    /// $R_0^2 + 2R_1$ would vanish) has none.
    #[test]
    fn the_null_space_of_a_family_is_common_to_both_parts() {
        let eye = DMatrix::identity(2, 2);
        let sys = StateSpace::new(-&eye, eye.clone(), eye.clone(), DMatrix::zeros(2, 2));
        let sys = sys.unwrap();
        let zero = DMatrix::zeros(2, 2);
        let fam = SupplyFamily {
            q0: -&eye,
            q1: zero.clone(),
            s0: zero.clone(),
            s1: zero.clone(),
            r0: zero,
            r1: eye.clone(),
        };
        assert_eq!(null_dim(&sys, &fam, false), 2);
        assert_eq!(null_dim(&sys, &fam, true), 0);
        let opposed = SupplyFamily {
            r0: eye.clone(),
            r1: -0.5 * eye,
            ..fam
        };
        assert_eq!(null_dim(&sys, &opposed, true), 0);
    }

    /// The repair's cut-off is relative to the largest eigenvalue of $LL^\top$: for a $2 \times 2$
    /// $BW$ (the map from the three coordinates of a symmetric $\Delta P$ into four, so $LL^\top$
    /// has an exact zero eigenvalue that rounding makes tiny), scaling $BW$ and the target $T$
    /// by $c = 10^{-4}, 1, 10^4$ leaves the problem $P'BW = T$ as it is, and the repaired $P'$ is
    /// the same (to $10^{-10}$) and solves it.
    #[test]
    fn the_equality_repair_does_not_depend_on_the_scale_of_bw() {
        let p = dmatrix![2.0, 0.5; 0.5, 1.0];
        let p0 = dmatrix![1.0, -0.4; -0.4, 2.5];
        let bw = dmatrix![1.0, 2.0; 3.0, 4.0];
        let unscaled = repair_equality(&p, &bw, &(&p0 * &bw));
        for c in [1e-4, 1.0, 1e4] {
            let (bwc, target) = (&bw * c, &p0 * &bw * c);
            let repaired = repair_equality(&p, &bwc, &target);
            assert!(
                (&repaired * &bwc - &target).amax() <= 1e-12 * target.amax(),
                "c = {c}: {repaired}"
            );
            assert!(
                (&repaired - &unscaled).amax() < 1e-10,
                "c = {c}: {repaired}"
            );
        }
    }

    /// The repair solves $P'BW = T$ for a target reachable by a symmetric $P_0$ ($T = P_0BW$),
    /// keeps $P'$ symmetric, moves $P$ no further than $P_0$ is (least norm), and leaves $P$
    /// as it is when $BW = 0$ (nothing can be corrected).
    #[test]
    fn the_equality_repair_is_the_least_norm_symmetric_solution() {
        let p = dmatrix![2.0, 0.5, -0.3; 0.5, 1.0, 0.2; -0.3, 0.2, 3.0];
        let p0 = dmatrix![1.0, -0.4, 0.1; -0.4, 2.5, 0.6; 0.1, 0.6, 0.7];
        let bw = dmatrix![1.0, 0.0; 0.5, 2.0; -1.0, 0.3];
        let target = &p0 * &bw;
        let repaired = repair_equality(&p, &bw, &target);
        assert!((&repaired * &bw - &target).amax() < 1e-13, "{repaired}");
        assert!(approx::relative_eq!(
            repaired,
            repaired.transpose(),
            epsilon = 0.0
        ));
        assert!((&repaired - &p).norm() <= (&p0 - &p).norm() + 1e-13);
        let zero = DMatrix::zeros(3, 2);
        let same = repair_equality(&p, &zero, &zero);
        assert!(same
            .iter()
            .zip(p.iter())
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}
