//! Symmetric vectorization in Clarabel's convention for `PSDTriangleConeT`.
//!
//! $\operatorname{svec}(X) = (X_{11}, \sqrt2 X_{12}, X_{22}, \sqrt2 X_{13}, \sqrt2 X_{23}, X_{33}, \dots)$:
//! the upper triangle read column by column, off-diagonal entries scaled by $\sqrt2$, so that
//! $\langle \operatorname{svec} X, \operatorname{svec} Y\rangle = \operatorname{tr}(XY)$ for
//! symmetric $X, Y$ and $X \succeq 0 \iff \operatorname{svec}X \in$ the cone.

use nalgebra::DMatrix;

/// Length $n(n+1)/2$ of the vectorization of an $n\times n$ symmetric matrix.
pub fn triangular_number(n: usize) -> usize {
    n * (n + 1) / 2
}

/// Position of entry $(i, j)$, $i \le j$, in `svec`.
#[inline]
pub fn svec_index(i: usize, j: usize) -> usize {
    debug_assert!(i <= j);
    j * (j + 1) / 2 + i
}

/// Scale of entry $(i, j)$ in `svec`: 1 on the diagonal, $\sqrt2$ off it.
#[inline]
pub fn svec_factor(i: usize, j: usize) -> f64 {
    if i == j {
        1.0
    } else {
        std::f64::consts::SQRT_2
    }
}

/// `svec` of the symmetric part $\tfrac12(X + X^\top)$ of a square matrix.
pub fn svec(x: &DMatrix<f64>) -> Vec<f64> {
    let n = x.nrows();
    let mut out = vec![0.0; triangular_number(n)];
    for j in 0..n {
        for i in 0..=j {
            out[svec_index(i, j)] = svec_factor(i, j) * 0.5 * (x[(i, j)] + x[(j, i)]);
        }
    }
    out
}

/// Inverse of [`svec`]: the symmetric matrix whose vectorization is `v`.
/// Returns `None` when `v.len()` is not a triangular number.
pub fn smat(v: &[f64]) -> Option<DMatrix<f64>> {
    let n = ((((8 * v.len() + 1) as f64).sqrt() - 1.0) / 2.0).round() as usize;
    if triangular_number(n) != v.len() {
        return None;
    }
    let mut x = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in 0..=j {
            let val = v[svec_index(i, j)] / svec_factor(i, j);
            x[(i, j)] = val;
            x[(j, i)] = val;
        }
    }
    Some(x)
}
