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

fn dim(n: usize, routine: &'static str) -> Result<i32, LapackFailure> {
    i32::try_from(n).map_err(|_| LapackFailure { routine, info: -1 })
}

/// Run `call` once as a workspace query (`lwork = −1`) and once with the workspace it asks
/// for (at least `min` entries).
fn with_workspace(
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

/// The real Schur form $A = UTU^\top$ by `dgees` (no ordering): $(T, U)$.
fn real_schur(a: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), LapackFailure> {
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
    with_workspace(&mut call, 3 * n + 8, ROUTINE)?;
    Ok((t, u))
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
        let (t, u) = real_schur(a)?;
        Ok(Self { t, u: Some(u) })
    }

    /// $X$ with $A^\top X + XA = C$ (module statement): `Ok(None)` when `dtrsyl` reports
    /// nearly common eigenvalues of $A$ and $-A$ or scales the solution to zero.
    pub(crate) fn solve(&self, c: &DMatrix<f64>) -> Result<Option<DMatrix<f64>>, LapackFailure> {
        const ROUTINE: &str = "dtrsyl";
        let n = self.t.nrows();
        let ni = dim(n, ROUTINE)?;
        let mut x = match &self.u {
            Some(u) => u.transpose() * c * u,
            None => c.clone(),
        };
        let (mut scale, mut info) = ([1.0], 0);
        // SAFETY: T is n×n quasi-triangular (dgees, or triangular), X is n×n, all leading
        // dimensions n.
        unsafe {
            lapack::dtrsyl(
                b'T',
                b'N',
                &[1],
                ni,
                ni,
                self.t.as_slice(),
                ni,
                self.t.as_slice(),
                ni,
                x.as_mut_slice(),
                ni,
                &mut scale,
                &mut info,
            );
        }
        match info {
            0 if scale[0] > 0.0 => {
                let y = x / scale[0];
                Ok(Some(match &self.u {
                    Some(u) => u * y * u.transpose(),
                    None => y,
                }))
            }
            0 | 1 => Ok(None),
            _ => Err(LapackFailure {
                routine: ROUTINE,
                info,
            }),
        }
    }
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
