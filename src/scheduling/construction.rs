//! Construction of pseudo-commuting scheduling matrices (Lemma `lemma:AS_eq_SB`,
//! eq. `eqn:scheduling_matrices_for_general_case`).
//!
//! With the SVD $S = U\begin{bmatrix}\Sigma_1 & 0\\ 0 & 0\end{bmatrix}V^\top$, $\varrho = \operatorname{rank} S$,
//! the appendix lemma says $AS = SB$ iff
//! $A = U\begin{bmatrix}\Sigma_1\bar B_{11}\Sigma_1^{-1} & \bar A_{12}\\ 0 & \bar A_{22}\end{bmatrix}U^\top$,
//! $B = V\begin{bmatrix}\bar B_{11} & 0\\ \bar B_{21} & \bar B_{22}\end{bmatrix}V^\top$.
//! Pseudo-commutation $\Phi_y^\top S = S\Phi_u$ is this with $A = \Phi_y^\top$, $B = \Phi_u$, so
//! $\Phi_y = A^\top = U\begin{bmatrix}\Sigma_1^{-1}\bar B_{11}^\top\Sigma_1 & 0\\ \bar A_{12}^\top & \bar A_{22}^\top\end{bmatrix}U^\top$
//! (using $\Sigma_1 = \Sigma_1^\top$). Naming $Z_{11} = \bar B_{11}$, $Z_{21} = \bar B_{21}$,
//! $Z_{22} = \bar B_{22}$, $W_{21} = \bar A_{12}^\top$, $W_{22} = \bar A_{22}^\top$ gives
//! $$\Phi_u = V\begin{bmatrix}Z_{11} & 0\\ Z_{21} & Z_{22}\end{bmatrix}V^\top,\qquad
//! \Phi_y = U\begin{bmatrix}\Sigma_1^{-1}Z_{11}^\top\Sigma_1 & 0\\ W_{21} & W_{22}\end{bmatrix}U^\top,$$
//! which is **exactly the printed** eq. `eqn:scheduling_matrices_for_general_case`: the block
//! positions are right (the zero block of $\Phi_y$ is upper right because $\Phi_y$ is the
//! *transpose* of the lemma's $A$; copying the lemma's $A$ pattern for $\Phi_y$, with the zero
//! lower left and $\Sigma_1 Z_{11}\Sigma_1^{-1}$, is wrong, and a test shows it fails).
//!
//! Free entries: $\varrho^2 + \varrho(n_u - \varrho) + (n_u-\varrho)^2 + (n_y - \varrho)\varrho + (n_y-\varrho)^2
//! = n_u^2 + n_y^2 + \varrho^2 - \varrho(n_u + n_y)$ (also for $\varrho = 0$, where $S = 0$ and both
//! matrices are free). The SVD factors are not unique (signs, repeated singular values), so they
//! may be passed in; blocks are always relative to the factors used.

use nalgebra::DMatrix;

use super::{check_finite, ScheduleError};
use crate::linalg::{max_abs, norm2, orthogonal_complement, singular_values};
use crate::tolerance::{scaled, RANK_RTOL};

/// Full SVD factors $S = U\,\mathrm{diag}(\Sigma_1, 0)\,V^\top$ with $U$, $V$ square orthogonal.
#[derive(Debug, Clone, PartialEq)]
pub struct SvdFactors {
    /// $U$, $n_y\times n_y$ orthogonal.
    pub u: DMatrix<f64>,
    /// Diagonal of $\Sigma_1$ (the $\varrho$ nonzero singular values, positive).
    pub sigma1: Vec<f64>,
    /// $V$, $n_u\times n_u$ orthogonal.
    pub v: DMatrix<f64>,
}

impl SvdFactors {
    /// $\varrho$.
    pub fn rank(&self) -> usize {
        self.sigma1.len()
    }
    fn rebuild(&self) -> DMatrix<f64> {
        let (ny, nu, r) = (self.u.nrows(), self.v.nrows(), self.rank());
        let mut mid = DMatrix::zeros(ny, nu);
        for i in 0..r {
            mid[(i, i)] = self.sigma1[i];
        }
        &self.u * mid * self.v.transpose()
    }
}

/// Which case of Section III's construction $S$ falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum RankCase {
    /// $S = 0$: $\Phi_u$, $\Phi_y$ free.
    Zero,
    /// $S = c\mathbf{1}$, $c \ne 0$: $\Phi_u = \Phi_y^\top$.
    ScalarIdentity,
    /// Square, invertible: $\Phi_u = S^{-1}\Phi_y^\top S$.
    SquareFullRank,
    /// $\varrho = n_y < n_u$: $W_{21}$, $W_{22}$ empty.
    FullRowRank,
    /// $\varrho = n_u < n_y$: $Z_{21}$, $Z_{22}$ empty.
    FullColumnRank,
    /// $0 < \varrho < \min(n_u, n_y)$.
    RankDeficient,
}

fn rank_tol(s: &DMatrix<f64>) -> f64 {
    scaled(RANK_RTOL, norm2(s), s.nrows().max(s.ncols()))
}

/// Numerical rank of $S$ and its case.
pub fn rank_case(s: &DMatrix<f64>) -> Result<(usize, RankCase), ScheduleError> {
    check_finite("S", s)?;
    let tol = rank_tol(s);
    let r = singular_values(s).iter().filter(|&&v| v > tol).count();
    let (ny, nu) = (s.nrows(), s.ncols());
    let case = if r == 0 {
        RankCase::Zero
    } else if ny == nu && r == nu {
        let c = s[(0, 0)];
        if max_abs(&(s - DMatrix::identity(nu, nu) * c)) <= tol {
            RankCase::ScalarIdentity
        } else {
            RankCase::SquareFullRank
        }
    } else if r == ny && ny < nu {
        RankCase::FullRowRank
    } else if r == nu && nu < ny {
        RankCase::FullColumnRank
    } else {
        RankCase::RankDeficient
    };
    Ok((r, case))
}

/// Full SVD factors of $S$, singular values decreasing, rank by [`RANK_RTOL`].
pub fn svd_factors(s: &DMatrix<f64>) -> Result<SvdFactors, ScheduleError> {
    check_finite("S", s)?;
    let (ny, nu) = (s.nrows(), s.ncols());
    if ny == 0 || nu == 0 {
        return Err(ScheduleError::Parameter {
            name: "S",
            reason: "must be at least 1×1".into(),
        });
    }
    let tol = rank_tol(s);
    // nalgebra 0.33's SVD returns wrong singular *vectors* for some rank-deficient matrices
    // (its singular values are right), so the factors come from the symmetric eigenproblem of
    // the Jordan–Wielandt matrix $\begin{bmatrix}0 & S\\ S^\top & 0\end{bmatrix}$, whose eigenpairs
    // are $(\pm\sigma_i, [u_i; \pm v_i]/\sqrt2)$; the result is checked to reproduce $S$.
    let m = ny + nu;
    let mut jw = DMatrix::zeros(m, m);
    jw.view_mut((0, ny), (ny, nu)).copy_from(s);
    jw.view_mut((ny, 0), (nu, ny)).copy_from(&s.transpose());
    let (vals, vecs) = crate::linalg::sym_eig(&jw);
    let idx: Vec<usize> = (0..m).rev().filter(|&i| vals[i] > tol).collect();
    let r = idx.len();
    let mut u1 = DMatrix::zeros(ny, r);
    let mut v1 = DMatrix::zeros(nu, r);
    for (k, &i) in idx.iter().enumerate() {
        let col = vecs.column(i);
        let (cu, cv) = (col.rows(0, ny).into_owned(), col.rows(ny, nu).into_owned());
        u1.set_column(k, &(&cu / cu.norm()));
        v1.set_column(k, &(&cv / cv.norm()));
    }
    // Re-orthonormalize (repeated singular values): QR keeps the span of each leading block,
    // and each column's orientation, since nalgebra's R has a non-negative diagonal (`QR::r`
    // takes the moduli), so σ_k = u_kᵀSv_k stays positive.
    if r > 0 {
        u1 = u1.clone().qr().q();
        v1 = v1.clone().qr().q();
    }
    let sigma1: Vec<f64> = (0..r)
        .map(|k| (u1.column(k).transpose() * s * v1.column(k))[(0, 0)])
        .collect();
    let u = concat_cols(&u1, &orthogonal_complement(&u1, ny));
    let v = concat_cols(&v1, &orthogonal_complement(&v1, nu));
    let f = SvdFactors { u, sigma1, v };
    check_factors(s, &f)?;
    Ok(f)
}

fn concat_cols(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    out.view_mut((0, 0), (a.nrows(), a.ncols())).copy_from(a);
    out.view_mut((0, a.ncols()), (b.nrows(), b.ncols()))
        .copy_from(b);
    out
}

/// Validate user factors against $S$: orthogonality (entrywise
/// $|U^\top U - I| \le 10\,$[`RANK_RTOL`]$\max(n_u, n_y)$, the same for $V$) and
/// $S = U\,\mathrm{diag}(\Sigma_1,0)V^\top$.
fn check_factors(s: &DMatrix<f64>, f: &SvdFactors) -> Result<(), ScheduleError> {
    let (ny, nu) = (s.nrows(), s.ncols());
    if f.u.nrows() != ny || f.u.ncols() != ny {
        return Err(ScheduleError::Shape {
            name: "factors.u",
            expected_rows: ny,
            expected_cols: ny,
            rows: f.u.nrows(),
            cols: f.u.ncols(),
        });
    }
    if f.v.nrows() != nu || f.v.ncols() != nu {
        return Err(ScheduleError::Shape {
            name: "factors.v",
            expected_rows: nu,
            expected_cols: nu,
            rows: f.v.nrows(),
            cols: f.v.ncols(),
        });
    }
    if f.rank() > ny.min(nu) || f.sigma1.iter().any(|&v| !(v.is_finite() && v > 0.0)) {
        return Err(ScheduleError::Parameter {
            name: "factors.sigma1",
            reason: "must hold at most min(n_u, n_y) finite positive values".into(),
        });
    }
    let orth_tol = scaled(RANK_RTOL, 1.0, ny.max(nu)) * 10.0;
    if max_abs(&(f.u.transpose() * &f.u - DMatrix::identity(ny, ny))) > orth_tol {
        return Err(ScheduleError::Parameter {
            name: "factors.u",
            reason: "is not orthogonal".into(),
        });
    }
    if max_abs(&(f.v.transpose() * &f.v - DMatrix::identity(nu, nu))) > orth_tol {
        return Err(ScheduleError::Parameter {
            name: "factors.v",
            reason: "is not orthogonal".into(),
        });
    }
    let err = max_abs(&(f.rebuild() - s));
    if err > rank_tol(s).max(orth_tol * norm2(s)) * 10.0 {
        return Err(ScheduleError::Parameter {
            name: "factors",
            reason: format!("do not reproduce S (max error {err:e})"),
        });
    }
    Ok(())
}

/// The free design blocks of eq. `eqn:scheduling_matrices_for_general_case`
/// (sizes: $Z_{11}$ $\varrho\times\varrho$, $Z_{21}$ $(n_u-\varrho)\times\varrho$, $Z_{22}$
/// $(n_u-\varrho)^2$, $W_{21}$ $(n_y-\varrho)\times\varrho$, $W_{22}$ $(n_y-\varrho)^2$).
#[derive(Debug, Clone, PartialEq)]
pub struct FreeBlocks {
    /// $Z_{11}$.
    pub z11: DMatrix<f64>,
    /// $Z_{21}$.
    pub z21: DMatrix<f64>,
    /// $Z_{22}$.
    pub z22: DMatrix<f64>,
    /// $W_{21}$.
    pub w21: DMatrix<f64>,
    /// $W_{22}$.
    pub w22: DMatrix<f64>,
}

impl FreeBlocks {
    /// All-zero blocks of the right sizes.
    pub fn zeros(n_u: usize, n_y: usize, rank: usize) -> Self {
        let (a, b) = (n_u.saturating_sub(rank), n_y.saturating_sub(rank));
        Self {
            z11: DMatrix::zeros(rank, rank),
            z21: DMatrix::zeros(a, rank),
            z22: DMatrix::zeros(a, a),
            w21: DMatrix::zeros(b, rank),
            w22: DMatrix::zeros(b, b),
        }
    }
    /// Number of scalar entries $= n_u^2 + n_y^2 + \varrho^2 - \varrho(n_u+n_y)$.
    pub fn len(&self) -> usize {
        self.z11.len() + self.z21.len() + self.z22.len() + self.w21.len() + self.w22.len()
    }
    /// No entries (only for $n_u = n_y = 0$, which no caller builds).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// $n_u^2 + n_y^2 + \varrho^2 - \varrho(n_u + n_y)$.
pub fn free_entry_count(n_u: usize, n_y: usize, rank: usize) -> usize {
    n_u * n_u + n_y * n_y + rank * rank - rank * (n_u + n_y)
}

fn factors_for(
    s: &DMatrix<f64>,
    factors: Option<&SvdFactors>,
) -> Result<SvdFactors, ScheduleError> {
    check_finite("S", s)?;
    match factors {
        Some(f) => {
            check_factors(s, f)?;
            Ok(f.clone())
        }
        None => svd_factors(s),
    }
}

/// $(\Phi_u, \Phi_y)$ from free blocks by eq. `eqn:scheduling_matrices_for_general_case`.
pub fn construct(
    s: &DMatrix<f64>,
    blocks: &FreeBlocks,
    factors: Option<&SvdFactors>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), ScheduleError> {
    let f = factors_for(s, factors)?;
    let (ny, nu, r) = (s.nrows(), s.ncols(), f.rank());
    let want = FreeBlocks::zeros(nu, ny, r);
    for (name, got, exp) in [
        ("Z11", &blocks.z11, &want.z11),
        ("Z21", &blocks.z21, &want.z21),
        ("Z22", &blocks.z22, &want.z22),
        ("W21", &blocks.w21, &want.w21),
        ("W22", &blocks.w22, &want.w22),
    ] {
        if got.shape() != exp.shape() {
            return Err(ScheduleError::Shape {
                name,
                expected_rows: exp.nrows(),
                expected_cols: exp.ncols(),
                rows: got.nrows(),
                cols: got.ncols(),
            });
        }
        check_finite(name, got)?;
    }
    let mut bu = DMatrix::zeros(nu, nu);
    bu.view_mut((0, 0), (r, r)).copy_from(&blocks.z11);
    bu.view_mut((r, 0), (nu - r, r)).copy_from(&blocks.z21);
    bu.view_mut((r, r), (nu - r, nu - r)).copy_from(&blocks.z22);
    let mut by = DMatrix::zeros(ny, ny);
    // $\Sigma_1^{-1} Z_{11}^\top \Sigma_1$, entrywise: $(Z_{11})_{ji}\,\sigma_j/\sigma_i$.
    for i in 0..r {
        for j in 0..r {
            by[(i, j)] = blocks.z11[(j, i)] * f.sigma1[j] / f.sigma1[i];
        }
    }
    by.view_mut((r, 0), (ny - r, r)).copy_from(&blocks.w21);
    by.view_mut((r, r), (ny - r, ny - r)).copy_from(&blocks.w22);
    Ok((&f.v * bu * f.v.transpose(), &f.u * by * f.u.transpose()))
}

/// The converse of [`construct`]: for a pseudo-commuting pair, the unique blocks (relative to
/// the factors) that reproduce it. Errors with [`ScheduleError::NotPseudoCommuting`] otherwise.
pub fn recover(
    s: &DMatrix<f64>,
    phi_u: &DMatrix<f64>,
    phi_y: &DMatrix<f64>,
    factors: Option<&SvdFactors>,
) -> Result<FreeBlocks, ScheduleError> {
    let pc = super::pseudo_commutes(phi_u, phi_y, s)?;
    if !pc.holds {
        return Err(ScheduleError::NotPseudoCommuting {
            residual: pc.residual,
            tolerance: pc.tolerance,
        });
    }
    let f = factors_for(s, factors)?;
    let (ny, nu, r) = (s.nrows(), s.ncols(), f.rank());
    let bu = f.v.transpose() * phi_u * &f.v;
    let by = f.u.transpose() * phi_y * &f.u;
    Ok(FreeBlocks {
        z11: bu.view((0, 0), (r, r)).into_owned(),
        z21: bu.view((r, 0), (nu - r, r)).into_owned(),
        z22: bu.view((r, r), (nu - r, nu - r)).into_owned(),
        w21: by.view((r, 0), (ny - r, r)).into_owned(),
        w22: by.view((r, r), (ny - r, ny - r)).into_owned(),
    })
}

/// $\Phi_u = S^{-1}\Phi_y^\top S$ for square invertible $S$ (Section III, the similarity case;
/// $S = c\mathbf{1}$ gives $\Phi_u = \Phi_y^\top$).
pub fn input_schedule_square(
    s: &DMatrix<f64>,
    phi_y: &DMatrix<f64>,
) -> Result<DMatrix<f64>, ScheduleError> {
    check_finite("S", s)?;
    check_finite("phi_y", phi_y)?;
    let (r, case) = rank_case(s)?;
    if s.nrows() != s.ncols() || r != s.nrows() {
        return Err(ScheduleError::Parameter {
            name: "S",
            reason: format!(
                "must be square and invertible, is {}×{} of rank {r} ({case:?})",
                s.nrows(),
                s.ncols()
            ),
        });
    }
    if phi_y.shape() != s.shape() {
        return Err(ScheduleError::Shape {
            name: "phi_y",
            expected_rows: s.nrows(),
            expected_cols: s.nrows(),
            rows: phi_y.nrows(),
            cols: phi_y.ncols(),
        });
    }
    s.clone()
        .lu()
        .solve(&(phi_y.transpose() * s))
        .ok_or(ScheduleError::Parameter {
            name: "S",
            reason: "LU solve failed (singular)".into(),
        })
}

/// Dimension of the solution space $\{(\Phi_u, \Phi_y) : \Phi_y^\top S = S\Phi_u\}$ computed
/// directly as the nullity of the linear map $(\Phi_u,\Phi_y)\mapsto\Phi_y^\top S - S\Phi_u$
/// (SVD of its $n_yn_u\times(n_u^2+n_y^2)$ matrix, rank by [`RANK_RTOL`]).
pub fn solution_space_dimension(s: &DMatrix<f64>) -> Result<usize, ScheduleError> {
    check_finite("S", s)?;
    let (ny, nu) = (s.nrows(), s.ncols());
    let cols = nu * nu + ny * ny;
    let mut m = DMatrix::zeros(ny * nu, cols);
    for idx in 0..cols {
        let (pu, py) = if idx < nu * nu {
            let mut pu = DMatrix::zeros(nu, nu);
            pu[(idx / nu, idx % nu)] = 1.0;
            (pu, DMatrix::zeros(ny, ny))
        } else {
            let j = idx - nu * nu;
            let mut py = DMatrix::zeros(ny, ny);
            py[(j / ny, j % ny)] = 1.0;
            (DMatrix::zeros(nu, nu), py)
        };
        let img = py.transpose() * s - s * pu;
        m.set_column(idx, &nalgebra::DVector::from_column_slice(img.as_slice()));
    }
    let sv = singular_values(&m);
    let tol = scaled(RANK_RTOL, sv.first().copied().unwrap_or(0.0), cols);
    let rank = sv.iter().filter(|&&v| v > tol).count();
    Ok(cols - rank)
}
