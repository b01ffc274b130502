//! The inverse of a general complex square matrix by LAPACK's blocked Householder QR
//! (`zgeqrf`, `zungqr`, then `ztrtrs` for $A^{-1} = R^{-1}Q^*$): an approximate inverse for
//! verified computations, which never trust it (they bound $\|I - YA\|$ themselves, as
//! [`crate::kyp::witness_proof`] does).
//!
//! Not LU: OpenBLAS's threaded `dgetrf` (`dgetrf_parallel`) keeps its per-thread job tables on
//! the calling thread's stack and overflows the 2 MiB stack of a spawned thread (a test
//! thread, a caller's worker) at a few hundred unknowns — a segmentation fault, not an error.
//! QR costs twice the flops of LU and goes through the ordinary blocked BLAS-3 kernels.

use nalgebra::Complex;

use super::CMatrix;

use super::schur::{dim, LapackFailure};

/// [`super::schur::with_workspace`] for a routine with a complex workspace.
fn with_complex_workspace(
    call: &mut impl FnMut(&mut [Complex<f64>], i32) -> i32,
    min: usize,
    routine: &'static str,
) -> Result<(), LapackFailure> {
    let mut query = [Complex::new(0.0, 0.0); 1];
    let info = call(&mut query, -1);
    if info != 0 {
        return Err(LapackFailure { routine, info });
    }
    let lwork = (query[0].re as usize).max(min).max(1);
    let mut work = vec![Complex::new(0.0, 0.0); lwork];
    match call(&mut work, dim(lwork, routine)?) {
        0 => Ok(()),
        info => Err(LapackFailure { routine, info }),
    }
}

/// $A^{-1}$ as computed; `Ok(None)` when $R$ has an exact zero on its diagonal. The
/// inverse of the real form $\begin{bmatrix}X_r & -X_i\\ X_i & X_r\end{bmatrix}$ of $X$ is
/// the real form of $X^{-1}$, at half the flops of the real form's own inverse.
pub(crate) fn complex_inverse(a: &CMatrix) -> Result<Option<CMatrix>, LapackFailure> {
    let n = a.nrows();
    let ni = dim(n, "zgeqrf")?;
    let lda = ni.max(1);
    let mut qr = a.clone();
    let mut tau = vec![Complex::new(0.0, 0.0); n];
    let mut geqrf = |work: &mut [Complex<f64>], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: M = N = LDA = n with `qr` n×n column-major, TAU of length n, `work` of
        // `lwork` entries (one for the query).
        unsafe {
            lapack::zgeqrf(
                ni,
                ni,
                qr.as_mut_slice(),
                lda,
                &mut tau,
                work,
                lwork,
                &mut info,
            )
        };
        info
    };
    with_complex_workspace(&mut geqrf, n, "zgeqrf")?;
    if (0..n).any(|i| qr[(i, i)] == Complex::new(0.0, 0.0)) {
        return Ok(None);
    }
    let r = qr.upper_triangle();
    let mut ungqr = |work: &mut [Complex<f64>], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: M = N = K = LDA = n, `qr` holds zgeqrf's reflectors and TAU their factors.
        unsafe {
            lapack::zungqr(
                ni,
                ni,
                ni,
                qr.as_mut_slice(),
                lda,
                &tau,
                work,
                lwork,
                &mut info,
            )
        };
        info
    };
    with_complex_workspace(&mut ungqr, n, "zungqr")?;
    let mut y = qr.adjoint();
    let mut info = 0;
    // SAFETY: N = NRHS = LDA = LDB = n, `r` upper triangular n×n, `y` n×n column-major.
    unsafe {
        lapack::ztrtrs(
            b'U',
            b'N',
            b'N',
            ni,
            ni,
            r.as_slice(),
            lda,
            y.as_mut_slice(),
            lda,
            &mut info,
        )
    };
    match info {
        0 => Ok(Some(y)),
        i if i > 0 => Ok(None),
        i => Err(LapackFailure {
            routine: "ztrtrs",
            info: i,
        }),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Complex, DMatrix};

    use crate::linalg::CMatrix;

    /// $AA^{-1} = I$ to rounding on a matrix that needs pivoting, and on a 400 × 400 random
    /// one from a spawned thread with the default 2 MiB stack (where OpenBLAS's threaded LU
    /// crashed); a singular matrix has no inverse.
    #[test]
    fn inverts_and_detects_exact_singularity() {
        let c = |re: f64, im: f64| Complex::new(re, im);
        let a = CMatrix::from_row_slice(
            3,
            3,
            &[
                c(0.0, 0.0),
                c(2.0, 1.0),
                c(1.0, 0.0),
                c(1.0, -1.0),
                c(1.0, 0.0),
                c(0.0, 0.5),
                c(3.0, 0.0),
                c(0.0, 2.0),
                c(-1.0, 0.0),
            ],
        );
        let y = super::complex_inverse(&a).unwrap().unwrap();
        let e = &a * &y - CMatrix::identity(3, 3);
        assert!(e.iter().all(|z| z.norm() < 1e-14), "{e}");
        let s =
            CMatrix::from_row_slice(2, 2, &[c(1.0, 1.0), c(2.0, 0.0), c(0.0, 0.0), c(0.0, 0.0)]);
        assert_eq!(super::complex_inverse(&s).unwrap(), None);
        let big = std::thread::spawn(|| {
            let mut g = crate::generators::instances::rng(3);
            let re = crate::generators::instances::randn(&mut g, 400, 400);
            let im = crate::generators::instances::randn(&mut g, 400, 400);
            let a = CMatrix::from_fn(400, 400, |i, j| Complex::new(re[(i, j)], im[(i, j)]));
            let y = super::complex_inverse(&a).unwrap().unwrap();
            let e: DMatrix<f64> = (&a * &y - CMatrix::identity(400, 400)).map(|z| z.norm());
            e.amax()
        });
        let err = big.join().expect("no crash on a spawned thread");
        assert!(err < 1e-9, "{err}");
    }
}
