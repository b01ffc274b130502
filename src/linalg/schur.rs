//! Real Schur forms by LAPACK: eigenvalues of a general matrix (`dgeev`) and the Lyapunov
//! equation $A^\top X + XA = C$ by Bartels–Stewart (`dgees`, then `dtrsyl` on the
//! quasi-triangular factor), in $O(n^3)$ real arithmetic.
//!
//! **Statement.** With $A = UTU^\top$ ($U$ orthogonal, $T$ quasi-upper-triangular) and
//! $Y = U^\top XU$, $A^\top X + XA = C$ iff $T^\top Y + YT = U^\top CU$; the triangular system
//! has a unique solution iff no two eigenvalues satisfy $\lambda_i + \lambda_j = 0$
//! (Bartels and Stewart, CACM 15(9), 1972). `dtrsyl` solves it by block substitution and may
//! scale the right-hand side to avoid overflow ($\text{scale} \le 1$); it reports perturbed
//! (nearly common) eigenvalues by `INFO = 1`.
//!
//! Nothing here is trusted by a certificate: callers check residuals and definiteness
//! themselves (for example the Lyapunov certificate of [`crate::lti::StateSpace::is_hurwitz`]).

use nalgebra::{Complex, DMatrix};

/// A LAPACK routine that reported failure (`INFO ≠ 0`, or a dimension out of range).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct LapackFailure {
    pub routine: &'static str,
    pub info: i32,
}

pub(super) fn dim(n: usize, routine: &'static str) -> Result<i32, LapackFailure> {
    i32::try_from(n).map_err(|_| LapackFailure { routine, info: -1 })
}

/// Run `call` once as a workspace query (`lwork = −1`) and once with the workspace it asks
/// for (at least `min` entries).
pub(crate) fn with_workspace(
    call: &mut impl FnMut(&mut [f64], i32) -> i32,
    min: usize,
    routine: &'static str,
) -> Result<(), LapackFailure> {
    let mut query = [0.0; 1];
    let info = call(&mut query, -1);
    if info != 0 {
        return Err(LapackFailure { routine, info });
    }
    let lwork = (query[0] as usize).max(min).max(1);
    let mut work = vec![0.0; lwork];
    match call(&mut work, dim(lwork, routine)?) {
        0 => Ok(()),
        info => Err(LapackFailure { routine, info }),
    }
}

/// Eigenvalues of a square matrix by `dgeev` (balanced, no eigenvectors).
pub(crate) fn eigenvalues_dgeev(m: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, LapackFailure> {
    const ROUTINE: &str = "dgeev";
    let k = m.nrows();
    let ki = dim(k, ROUTINE)?;
    let mut h = m.clone();
    let (mut wr, mut wi) = (vec![0.0; k], vec![0.0; k]);
    let (mut vl, mut vr) = ([0.0; 1], [0.0; 1]);
    let mut call = |work: &mut [f64], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: N = LDA = k with `h` k×k column-major, WR/WI of length k, LDVL = LDVR = 1
        // with JOBVL = JOBVR = 'N', and `work` has `lwork` entries (one for the query).
        unsafe {
            lapack::dgeev(
                b'N',
                b'N',
                ki,
                h.as_mut_slice(),
                ki,
                &mut wr,
                &mut wi,
                &mut vl,
                1,
                &mut vr,
                1,
                work,
                lwork,
                &mut info,
            );
        }
        info
    };
    with_workspace(&mut call, 3 * k, ROUTINE)?;
    Ok(wr
        .into_iter()
        .zip(wi)
        .map(|(re, im)| Complex::new(re, im))
        .collect())
}

/// The real Schur form $A = UTU^\top$ by `dgees` (no ordering), with the eigenvalues.
pub(crate) struct RealSchur {
    pub t: DMatrix<f64>,
    pub u: DMatrix<f64>,
    /// Real and imaginary parts of the eigenvalues, in the order of $T$'s diagonal.
    pub wr: Vec<f64>,
    pub wi: Vec<f64>,
}

/// [`RealSchur`] of `a`.
pub(crate) fn real_schur(a: &DMatrix<f64>) -> Result<RealSchur, LapackFailure> {
    const ROUTINE: &str = "dgees";
    let n = a.nrows();
    let ni = dim(n, ROUTINE)?;
    let mut t = a.clone();
    let mut u = DMatrix::zeros(n, n);
    let (mut wr, mut wi, mut bwork) = (vec![0.0; n], vec![0.0; n], vec![0; n]);
    let mut sdim = 0;
    let mut call = |work: &mut [f64], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: N = LDA = LDVS = n, WR/WI/BWORK of length n, SORT = 'N' (no selection
        // function), and `work` has `lwork` entries (one for the query).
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
                work,
                lwork,
                &mut bwork,
                &mut info,
            );
        }
        info
    };
    with_workspace(&mut call, 3 * n + 16, ROUTINE)?;
    Ok(RealSchur { t, u, wr, wi })
}

/// The Schur form of `schur` reordered by `dtrsen` so that the eigenvalues `select`ed (one
/// flag per diagonal entry; a complex pair moves whole) come first: the Schur vectors, the
/// reordered quasi-triangular factor and the number selected; `None` when the reordering
/// fails (eigenvalues too close to swap).
pub(crate) fn reordered_schur_vectors(
    schur: &RealSchur,
    select: &[i32],
) -> Result<Option<(DMatrix<f64>, DMatrix<f64>, usize)>, LapackFailure> {
    const ROUTINE: &str = "dtrsen";
    let n = schur.t.nrows();
    let ni = dim(n, ROUTINE)?;
    let (mut t, mut u) = (schur.t.clone(), schur.u.clone());
    let (mut wr, mut wi) = (schur.wr.clone(), schur.wi.clone());
    let (mut m, mut sv, mut sep, mut info) = (0, [0.0; 1], [0.0; 1], 0);
    let mut work = vec![0.0; n.max(1)];
    let mut iwork = [0; 1];
    // SAFETY: JOB = 'N', COMPQ = 'V'; T, Q are n × n with LDT = LDQ = n; SELECT, WR, WI have
    // length n; LWORK = n ≥ max(1, n) and LIWORK = 1, the minima for JOB = 'N'.
    unsafe {
        lapack::dtrsen(
            b'N',
            b'V',
            select,
            ni,
            t.as_mut_slice(),
            ni,
            u.as_mut_slice(),
            ni,
            &mut wr,
            &mut wi,
            &mut m,
            &mut sv,
            &mut sep,
            &mut work,
            ni.max(1),
            &mut iwork,
            1,
            &mut info,
        );
    }
    match info {
        0 => Ok(Some((u, t, m as usize))),
        1 => Ok(None),
        _ => Err(LapackFailure {
            routine: ROUTINE,
            info,
        }),
    }
}

/// An orthonormal basis of $A$'s invariant subspace for its eigenvalues with
/// $\operatorname{Re}\lambda >$ `threshold` (`dgees`, then [`reordered_schur_vectors`]).
/// $n \times 0$ when there are none; `None` when the reordering fails.
pub(crate) fn invariant_subspace_right_of(
    a: &DMatrix<f64>,
    threshold: f64,
) -> Result<Option<DMatrix<f64>>, LapackFailure> {
    let schur = real_schur(a)?;
    let select: Vec<i32> = schur
        .wr
        .iter()
        .map(|&re| i32::from(re > threshold))
        .collect();
    if select.iter().all(|&s| s == 0) {
        return Ok(Some(DMatrix::zeros(a.nrows(), 0)));
    }
    Ok(reordered_schur_vectors(&schur, &select)?.map(|(u, _, m)| u.columns(0, m).into_owned()))
}

/// The Lyapunov operator $X \mapsto A^\top X + XA$ of one $A$, factored once
/// (`dgees`; an upper-triangular $A$ is its own Schur form, $U = I$, so that no rotation blurs
/// a stiff triangular system), for solves with several right-hand sides.
pub(crate) struct LyapunovSolver {
    t: DMatrix<f64>,
    u: Option<DMatrix<f64>>,
}

impl LyapunovSolver {
    pub(crate) fn new(a: &DMatrix<f64>) -> Result<Self, LapackFailure> {
        let n = a.nrows();
        dim(n, "dgees")?;
        let triangular = (0..n).all(|j| (j + 1..n).all(|i| a[(i, j)] == 0.0));
        if triangular {
            return Ok(Self {
                t: a.clone(),
                u: None,
            });
        }
        let RealSchur { t, u, .. } = real_schur(a)?;
        Ok(Self { t, u: Some(u) })
    }

    /// $X$ with $A^\top X + XA = C$ (module statement); `Ok(None)` when it has no unique
    /// solution in floating point. A triangular $A$ is solved by plain substitution, which
    /// stops only at an exactly zero $t_{ii} + t_{jj}$; otherwise `dtrsyl`, which replaces a
    /// $t_{ii} + t_{jj}$ below $\epsilon\|T\|$ by that floor (`INFO = 1`: a stiff
    /// $\mathrm{diag}(-10^{-8}, -10^{8})$ is such a case) — its solution is returned all the
    /// same, for the caller to judge by its residual.
    pub(crate) fn solve(&self, c: &DMatrix<f64>) -> Result<Option<DMatrix<f64>>, LapackFailure> {
        let Some(u) = &self.u else {
            dim(self.t.nrows(), "dtrsyl")?;
            return Ok(triangular_lyapunov(&self.t, c));
        };
        let y = quasi_triangular_lyapunov(&self.t, u.transpose() * c * u)?;
        Ok(y.map(|y| u * y * u.transpose()))
    }
}

/// $Y$ with $T^\top Y + YT = X$ for a quasi-upper-triangular $T$ (a real Schur factor), by
/// `dtrsyl`, which replaces a $t_{ii} + t_{jj}$ below $\epsilon\|T\|$ by that floor
/// (`INFO = 1`; its solution is returned all the same, for the caller to judge by its
/// residual); `Ok(None)` when `dtrsyl` scaled the solution to zero.
pub(crate) fn quasi_triangular_lyapunov(
    t: &DMatrix<f64>,
    mut x: DMatrix<f64>,
) -> Result<Option<DMatrix<f64>>, LapackFailure> {
    const ROUTINE: &str = "dtrsyl";
    let ni = dim(t.nrows(), ROUTINE)?;
    let (mut scale, mut info) = ([1.0], 0);
    // SAFETY: T is n×n quasi-triangular (dgees or dtrsen, or triangular), X is n×n, all
    // leading dimensions n.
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
        0 | 1 if scale[0] > 0.0 => Ok(Some(x / scale[0])),
        0 | 1 => Ok(None),
        _ => Err(LapackFailure {
            routine: ROUTINE,
            info,
        }),
    }
}

/// $T^\top Y + YT = C$ for an upper-triangular $T$ by substitution in the order of the entries
/// (column by column, rows upwards from the first): `None` at an exactly zero or non-finite
/// $t_{ii} + t_{jj}$ — a tiny one gives a huge $Y$, which the caller's residual check judges.
fn triangular_lyapunov(t: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = t.nrows();
    let mut y = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            let mut rhs = c[(i, j)];
            for k in 0..i {
                rhs -= t[(k, i)] * y[(k, j)];
            }
            for k in 0..j {
                rhs -= y[(i, k)] * t[(k, j)];
            }
            let d = t[(i, i)] + t[(j, j)];
            if d == 0.0 || !d.is_finite() {
                return None;
            }
            y[(i, j)] = rhs / d;
        }
    }
    Some(y)
}

/// $X$ with $A^\top X + XA = C$ ([`LyapunovSolver`], one right-hand side).
pub(crate) fn lyapunov(
    a: &DMatrix<f64>,
    c: &DMatrix<f64>,
) -> Result<Option<DMatrix<f64>>, LapackFailure> {
    LyapunovSolver::new(a)?.solve(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// The residual of the Lyapunov solve is at rounding level, for a general and for a
    /// triangular $A$; $A$ with eigenvalues $\pm 1$ has no unique solution.
    #[test]
    fn lyapunov_solves_and_refuses() {
        let c = dmatrix![-1.0, 0.2, 0.0; 0.2, -2.0, 0.1; 0.0, 0.1, -0.5];
        for a in [
            dmatrix![-1.0, 2.0, 0.0; -2.0, -0.5, 1.0; 0.3, 0.0, -3.0],
            dmatrix![-1.0, 5.0, 1.0; 0.0, -1e-3, 2.0; 0.0, 0.0, -1e3],
        ] {
            let x = lyapunov(&a, &c).expect("LAPACK").expect("unique");
            let r = a.transpose() * &x + &x * &a - &c;
            let size = 2.0 * a.norm() * x.norm() + c.norm();
            assert!(r.norm() <= 1e-13 * size, "{a}: residual {}", r.norm());
        }
        let a = dmatrix![1.0, 0.0; 0.0, -1.0];
        assert_eq!(
            lyapunov(&a, &DMatrix::identity(2, 2)).expect("LAPACK"),
            None
        );
    }

    /// The invariant subspace right of 0 of a matrix with eigenvalues $2$, $-1$ and $1 \pm j$
    /// (a similarity of a block-diagonal form) has dimension 3, is orthonormal and invariant:
    /// $AV = V(V^\top AV)$ to rounding; right of 5 it is empty.
    #[test]
    fn the_unstable_subspace_is_invariant() {
        let d = DMatrix::from_row_slice(
            4,
            4,
            &[
                2.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, -1.0, 1.0,
            ],
        );
        let t = DMatrix::from_fn(4, 4, |i, j| {
            if i == j {
                1.0
            } else {
                0.3 * (i as f64 - j as f64)
            }
        });
        let a = &t * d * t.clone().try_inverse().unwrap();
        let v = invariant_subspace_right_of(&a, 0.0).unwrap().unwrap();
        assert_eq!(v.ncols(), 3);
        assert!((v.transpose() * &v - DMatrix::identity(3, 3)).norm() < 1e-13);
        let av = &a * &v;
        assert!((&av - &v * (v.transpose() * &av)).norm() < 1e-12 * a.norm());
        assert_eq!(
            invariant_subspace_right_of(&a, 5.0)
                .unwrap()
                .unwrap()
                .ncols(),
            0
        );
    }

    /// `dgeev` gives the spectrum of a rotation-scaling block and a real eigenvalue.
    #[test]
    fn eigenvalues_of_a_known_spectrum() {
        let m = dmatrix![-1.0, 2.0, 0.0; -2.0, -1.0, 0.0; 0.0, 0.0, 3.0];
        let mut e = eigenvalues_dgeev(&m).expect("converges");
        e.sort_by(|x, y| x.im.total_cmp(&y.im));
        let want = [
            Complex::new(-1.0, -2.0),
            Complex::new(3.0, 0.0),
            Complex::new(-1.0, 2.0),
        ];
        for (z, w) in e.iter().zip(want) {
            assert!((z - w).norm() < 1e-14, "{e:?}");
        }
    }
}
