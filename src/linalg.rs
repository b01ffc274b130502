//! Dense linear-algebra helpers shared by the crate (all on top of nalgebra).
//!
//! Hermitian matrices are handled through their real embedding
//! $H = H_r + jH_i \mapsto \begin{bmatrix} H_r & -H_i \\ H_i & H_r \end{bmatrix}$, whose spectrum
//! is that of $H$ with every eigenvalue doubled; this keeps every eigenvalue computation on
//! nalgebra's real symmetric solver.

use nalgebra::{Complex, DMatrix};

pub(crate) type CMatrix = DMatrix<Complex<f64>>;

/// Largest absolute entry (0 for an empty matrix).
pub(crate) fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()))
}

/// Spectral norm $\sigma_{\max}(M)$ (0 for an empty matrix).
pub(crate) fn norm2(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    m.clone().svd(false, false).singular_values.max()
}

/// Singular values in decreasing order (nalgebra returns them unordered).
pub(crate) fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    if m.is_empty() {
        return Vec::new();
    }
    let mut s: Vec<f64> = m.clone().svd(false, false).singular_values.iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

pub(crate) fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// $\tfrac12(M + M^\top)$.
pub(crate) fn symmetrize(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Largest entry of $|M - M^\top|$.
pub(crate) fn asymmetry(m: &DMatrix<f64>) -> f64 {
    max_abs(&(m - m.transpose()))
}

/// Eigenvalues of a symmetric matrix in increasing order, with eigenvectors as columns.
pub(crate) fn sym_eig(m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let e = symmetrize(m).symmetric_eigen();
    let mut idx: Vec<usize> = (0..e.eigenvalues.len()).collect();
    idx.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let vals = idx.iter().map(|&i| e.eigenvalues[i]).collect();
    let mut vecs = DMatrix::zeros(m.nrows(), m.nrows());
    for (k, &i) in idx.iter().enumerate() {
        vecs.set_column(k, &e.eigenvectors.column(i));
    }
    (vals, vecs)
}

pub(crate) fn lambda_min(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return f64::INFINITY;
    }
    sym_eig(m).0[0]
}

pub(crate) fn lambda_max(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return f64::NEG_INFINITY;
    }
    *sym_eig(m).0.last().expect("non-empty")
}

/// Real embedding of a Hermitian matrix.
pub(crate) fn hermitian_embedding(h: &CMatrix) -> DMatrix<f64> {
    let n = h.nrows();
    let mut out = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            let z = h[(i, j)];
            out[(i, j)] = z.re;
            out[(i + n, j + n)] = z.re;
            out[(i, j + n)] = -z.im;
            out[(i + n, j)] = z.im;
        }
    }
    out
}

/// Smallest eigenvalue of a Hermitian matrix and a unit eigenvector.
pub(crate) fn hermitian_min_eig(h: &CMatrix) -> (f64, Vec<Complex<f64>>) {
    let n = h.nrows();
    let (vals, vecs) = sym_eig(&hermitian_embedding(h));
    let col = vecs.column(0);
    let mut v: Vec<Complex<f64>> = (0..n).map(|i| Complex::new(col[i], col[i + n])).collect();
    let norm = v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    if norm > 0.0 {
        for z in &mut v {
            *z /= norm;
        }
    }
    (vals[0], v)
}

/// Orthonormal complement of the columns of an orthonormal `w` in $\mathbb{R}^n$.
pub(crate) fn orthogonal_complement(w: &DMatrix<f64>, n: usize) -> DMatrix<f64> {
    if w.ncols() == 0 {
        return DMatrix::identity(n, n);
    }
    let proj = DMatrix::identity(n, n) - w * w.transpose();
    let (vals, vecs) = sym_eig(&proj);
    let cols: Vec<usize> = (0..n).filter(|&i| vals[i] > 0.5).collect();
    let mut out = DMatrix::zeros(n, cols.len());
    for (k, &i) in cols.iter().enumerate() {
        out.set_column(k, &vecs.column(i));
    }
    out
}

pub(crate) fn to_complex(m: &DMatrix<f64>) -> CMatrix {
    m.map(|v| Complex::new(v, 0.0))
}

/// Cholesky succeeds iff the symmetric matrix is positive definite in floating point.
pub(crate) fn is_positive_definite(m: &DMatrix<f64>) -> bool {
    if m.is_empty() {
        return true;
    }
    nalgebra::Cholesky::new(symmetrize(m)).is_some()
}

/// Block diagonal matrix of the arguments.
pub(crate) fn block_diag(blocks: &[&DMatrix<f64>]) -> DMatrix<f64> {
    let r: usize = blocks.iter().map(|b| b.nrows()).sum();
    let c: usize = blocks.iter().map(|b| b.ncols()).sum();
    let mut out = DMatrix::zeros(r, c);
    let (mut i, mut j) = (0, 0);
    for b in blocks {
        out.view_mut((i, j), (b.nrows(), b.ncols())).copy_from(b);
        i += b.nrows();
        j += b.ncols();
    }
    out
}

/// $\begin{bmatrix} A & B \\ C & D \end{bmatrix}$ for conforming blocks.
pub(crate) fn block2(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: &DMatrix<f64>) -> DMatrix<f64> {
    let (r1, c1) = (a.nrows(), a.ncols());
    let mut out = DMatrix::zeros(r1 + c.nrows(), c1 + b.ncols());
    out.view_mut((0, 0), (r1, c1)).copy_from(a);
    out.view_mut((0, c1), (b.nrows(), b.ncols())).copy_from(b);
    out.view_mut((r1, 0), (c.nrows(), c.ncols())).copy_from(c);
    out.view_mut((r1, c1), (d.nrows(), d.ncols())).copy_from(d);
    out
}
