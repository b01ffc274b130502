//! The inverse of a general square matrix by LAPACK's blocked Householder QR
//! (`dgeqrf`, `dorgqr`, then `dtrtrs` for $A^{-1} = R^{-1}Q^\top$): an approximate inverse for
//! verified computations, which never trust it (they bound $\|I - YA\|$ themselves, as
//! [`crate::kyp::witness_proof`] does).
//!
//! Not LU: OpenBLAS's threaded `dgetrf` (`dgetrf_parallel`) keeps its per-thread job tables on
//! the calling thread's stack and overflows the 2 MiB stack of a spawned thread (a test
//! thread, a caller's worker) at a few hundred unknowns — a segmentation fault, not an error.
//! QR costs twice the flops of LU and goes through the ordinary blocked BLAS-3 kernels.

use nalgebra::DMatrix;

use super::schur::{dim, with_workspace, LapackFailure};

/// $A^{-1}$ as computed; `Ok(None)` when $R$ has an exact zero on its diagonal.
pub(crate) fn inverse(a: &DMatrix<f64>) -> Result<Option<DMatrix<f64>>, LapackFailure> {
    let n = a.nrows();
    let ni = dim(n, "dgeqrf")?;
    let lda = ni.max(1);
    let mut qr = a.clone();
    let mut tau = vec![0.0; n];
    let mut geqrf = |work: &mut [f64], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: M = N = LDA = n with `qr` n×n column-major, TAU of length n, `work` of
        // `lwork` entries (one for the query).
        unsafe {
            lapack::dgeqrf(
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
    with_workspace(&mut geqrf, n, "dgeqrf")?;
    if (0..n).any(|i| qr[(i, i)] == 0.0) {
        return Ok(None);
    }
    let r = qr.upper_triangle();
    let mut orgqr = |work: &mut [f64], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: M = N = K = LDA = n, `qr` holds dgeqrf's reflectors and TAU their factors.
        unsafe {
            lapack::dorgqr(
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
    with_workspace(&mut orgqr, n, "dorgqr")?;
    let mut y = qr.transpose();
    let mut info = 0;
    // SAFETY: N = NRHS = LDA = LDB = n, `r` upper triangular n×n, `y` n×n column-major.
    unsafe {
        lapack::dtrtrs(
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
            routine: "dtrtrs",
            info: i,
        }),
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::dmatrix;

    /// $AA^{-1} = I$ to rounding on a matrix that needs pivoting, and on a 400 × 400 random
    /// one from a spawned thread with the default 2 MiB stack (where OpenBLAS's threaded LU
    /// crashed); a singular matrix has no inverse.
    #[test]
    fn inverts_and_detects_exact_singularity() {
        let a = dmatrix![0.0, 2.0, 1.0; 1.0, 1.0, 0.0; 3.0, 0.0, -1.0];
        let y = super::inverse(&a).unwrap().unwrap();
        let e = &a * &y - nalgebra::DMatrix::<f64>::identity(3, 3);
        assert!(e.amax() < 1e-14, "{e}");
        let s = dmatrix![1.0, 2.0; 0.0, 0.0];
        assert_eq!(super::inverse(&s).unwrap(), None);
        let big = std::thread::spawn(|| {
            let mut g = crate::generators::instances::rng(3);
            let a = crate::generators::instances::randn(&mut g, 400, 400);
            let y = super::inverse(&a).unwrap().unwrap();
            (&a * &y - nalgebra::DMatrix::<f64>::identity(400, 400)).amax()
        });
        let err = big.join().expect("no crash on a spawned thread");
        assert!(err < 1e-9, "{err}");
    }
}
