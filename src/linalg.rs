//! Dense linear-algebra helpers shared by the crate (all on top of nalgebra).
//!
//! Hermitian matrices are handled through their real embedding
//! $H = H_r + jH_i \mapsto \begin{bmatrix} H_r & -H_i \\ H_i & H_r \end{bmatrix}$, whose spectrum
//! is that of $H$ with every eigenvalue doubled; this keeps every eigenvalue computation on
//! nalgebra's real symmetric solver.

use nalgebra::{Complex, DMatrix};

mod inverse;
mod schur;
pub(crate) use inverse::complex_inverse;
pub(crate) use schur::{
    eigenvalues_dgeev, invariant_subspace_right_of, lyapunov, quasi_triangular_lyapunov,
    real_schur, reordered_schur_vectors, with_workspace, LyapunovSolver, RealSchur,
};

pub(crate) type CMatrix = DMatrix<Complex<f64>>;

/// Largest absolute entry (0 for an empty matrix).
pub(crate) fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()))
}

/// A power of two near $\|M\|_{\max}$ when that lies outside $[2^{-500}, 2^{500}]$, else 1: dividing
/// by it is exact, and leaves ordinary data bit-for-bit unchanged.
fn exact_scale(m: &DMatrix<f64>) -> f64 {
    let s = max_abs(m);
    if s == 0.0 || !s.is_finite() || (2f64.powi(-500)..=2f64.powi(500)).contains(&s) {
        return 1.0;
    }
    pow2(s.log2().floor() as i32)
}

/// A power of two $2^{-e}$ with $2^e \le x < 2^{e+1}$ (clamped to $|e| \le 1000$), or 1 for a
/// zero or non-finite $x$: multiplying data of largest entry $x$ by it is exact (barring entries
/// below $2^{-1000}$ of the largest, which are below rounding) and brings that entry into
/// $[1, 2)$, so that squares and products of entries neither under- nor overflow.
pub(crate) fn unit_pow2(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        2f64.powi(-(x.log2().floor().clamp(-1000.0, 1000.0) as i32))
    } else {
        1.0
    }
}

/// $\lfloor\log_2|x|\rfloor$ for a finite nonzero $x$ (to within one near powers of two, which
/// is all its callers need), `None` for 0 or a non-finite $x$.
pub(crate) fn exponent(x: f64) -> Option<i32> {
    (x != 0.0 && x.is_finite()).then(|| x.abs().log2().floor() as i32)
}

/// $x\cdot2^k$, in steps of at most $2^{\pm1000}$ so that no factor overflows; exact unless
/// the result is subnormal, zero or infinite.
pub(crate) fn ldexp(mut x: f64, mut k: i32) -> f64 {
    while k != 0 && x != 0.0 && x.is_finite() {
        let step = k.clamp(-1000, 1000);
        x *= 2f64.powi(step);
        k -= step;
    }
    x
}

/// $2^e$ exactly for $-1074 \le e \le 1023$ (`powi` overflows in the reciprocal for $e < -1023$).
fn pow2(e: i32) -> f64 {
    if e < -1000 {
        2f64.powi(e + 500) * 2f64.powi(-500)
    } else {
        2f64.powi(e)
    }
}

/// Iteration cap of the bidiagonal SVD behind [`norm2`] and [`singular_values`]; nalgebra's
/// `svd()` iterates without a cap and can loop forever (or panic "Singular value was NaN") on
/// badly scaled matrices.
pub(crate) const SVD_MAX_ITER: usize = 10_000;

/// Singular values (unordered) of `m`, computed on $M/2^e$ ([`exact_scale`]) and scaled back so that
/// no intermediate overflows, with an iteration cap; on non-convergence one-sided Jacobi (itself
/// capped) is used. A matrix with a non-finite entry gives NaN singular values.
fn capped_singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    let k = m.nrows().min(m.ncols());
    if !all_finite(m) {
        return vec![f64::NAN; k];
    }
    if max_abs(m) == 0.0 {
        return vec![0.0; k];
    }
    let s = exact_scale(m);
    let scaled = m / s;
    match nalgebra::linalg::SVD::try_new_unordered(
        scaled.clone(),
        false,
        false,
        f64::EPSILON,
        SVD_MAX_ITER,
    ) {
        Some(svd) if svd.singular_values.iter().all(|v| v.is_finite()) => {
            svd.singular_values.iter().map(|v| v * s).collect()
        }
        _ => {
            let (mut work, mut out) = (Vec::new(), Vec::new());
            singular_values_into(&scaled, &mut work, &mut out);
            out.iter().map(|v| v * s).collect()
        }
    }
}

/// Spectral norm $\sigma_{\max}(M)$ (0 for an empty matrix; NaN for a non-finite entry).
pub(crate) fn norm2(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return 0.0;
    }
    capped_singular_values(m).into_iter().fold(0.0_f64, |a, v| {
        if v.is_nan() || a.is_nan() {
            f64::NAN
        } else {
            a.max(v)
        }
    })
}

/// Singular values in decreasing order (nalgebra returns them unordered).
pub(crate) fn singular_values(m: &DMatrix<f64>) -> Vec<f64> {
    if m.is_empty() {
        return Vec::new();
    }
    let mut s = capped_singular_values(m);
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

pub(crate) fn all_finite(m: &DMatrix<f64>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// Both parts of every entry finite (one infinite part makes a complex value unusable).
pub(crate) fn all_finite_complex<'a>(entries: impl IntoIterator<Item = &'a Complex<f64>>) -> bool {
    entries
        .into_iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
}

/// $\tfrac12(M + M^\top)$.
pub(crate) fn symmetrize(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Largest entry of $|M - M^\top|$.
pub(crate) fn asymmetry(m: &DMatrix<f64>) -> f64 {
    max_abs(&(m - m.transpose()))
}

/// Eigenvalues of a symmetric matrix in increasing order, with orthonormal eigenvectors as
/// columns (column $k$ belongs to eigenvalue $k$).
///
/// LAPACK `dsyev` (`JOBZ = 'V'`: Householder tridiagonalization and implicit QL/QR, with
/// LAPACK's own iteration limit) on $M/2^e$ with $2^e \approx \|M\|_{\max}$ when that is far
/// from 1 ([`exact_scale`]: no overflow of intermediates, and no rounding from the scaling).
/// A non-finite entry or non-convergence gives NaN eigenvalues (callers must read NaN as a
/// failure; the command line refuses any verdict printed with a NaN).
pub(crate) fn sym_eig(m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let n = m.nrows();
    match scaled_dsyev(m, b'V') {
        Some((w, vecs)) => (w, vecs),
        None => (vec![f64::NAN; n], DMatrix::identity(n, n)),
    }
}

/// `dsyev` on $M/2^e$ ([`exact_scale`]), eigenvalues scaled back; the identity for a zero
/// matrix, `None` for a non-finite entry or a LAPACK failure.
fn scaled_dsyev(m: &DMatrix<f64>, jobz: u8) -> Option<(Vec<f64>, DMatrix<f64>)> {
    let n = m.nrows();
    if !all_finite(m) {
        return None;
    }
    if n == 0 || max_abs(m) == 0.0 {
        return Some((vec![0.0; n], DMatrix::identity(n, n)));
    }
    let scale = exact_scale(m);
    let mut a = symmetrize(&(m / scale));
    let mut w = dsyev(jobz, &mut a)?;
    w.iter_mut().for_each(|v| *v *= scale);
    Some((w, a))
}

/// LAPACK `dsyev` on the lower triangle of `a` (overwritten by the eigenvectors when `jobz` is
/// `b'V'`); the eigenvalues in increasing order, `None` when LAPACK reports a failure.
fn dsyev(jobz: u8, a: &mut DMatrix<f64>) -> Option<Vec<f64>> {
    let n = a.nrows();
    let ni = n as i32;
    let mut w = vec![0.0; n];
    // LWORK ≥ max(1, 3N − 1); a few blocks more lets the tridiagonalization use level 3 BLAS.
    let mut work = vec![0.0; 34 * n + 2];
    let lwork = work.len() as i32;
    let mut info = 0;
    // SAFETY: `a` is N×N column-major with LDA = N, `w` has N entries, `work` has LWORK
    // entries as passed; LAPACK reads and writes only within those bounds.
    unsafe {
        lapack::dsyev(
            jobz,
            b'L',
            ni,
            a.as_mut_slice(),
            ni,
            &mut w,
            &mut work,
            lwork,
            &mut info,
        );
    }
    (info == 0).then_some(w)
}

pub(crate) fn lambda_min(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return f64::INFINITY;
    }
    sym_eigenvalues(m)[0]
}

pub(crate) fn lambda_max(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() {
        return f64::NEG_INFINITY;
    }
    *sym_eigenvalues(m).last().expect("non-empty")
}

/// Eigenvalues of a symmetric matrix in increasing order, without eigenvectors: LAPACK `dsyev`
/// (`JOBZ = 'N'`: tridiagonal reduction and the root-free QR of `dsterf`, about $\tfrac43 n^3$
/// flops, a few times cheaper than [`sym_eig`]), on $M/2^e$ as in [`sym_eig`]. NaN eigenvalues
/// for a non-finite entry or when LAPACK reports non-convergence.
pub(crate) fn sym_eigenvalues(m: &DMatrix<f64>) -> Vec<f64> {
    scaled_dsyev(m, b'N').map_or_else(|| vec![f64::NAN; m.nrows()], |(w, _)| w)
}

/// The real form $\begin{bmatrix}\operatorname{Re}H & -\operatorname{Im}H\\ \operatorname{Im}H &
/// \operatorname{Re}H\end{bmatrix}$ of a complex matrix: a Hermitian $H$'s eigenvalues, each
/// twice, or (any $H$) the real form of a complex linear map.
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

/// Cholesky succeeds in floating point (a search heuristic, not a proof: see `kyp::proof`).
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
pub(crate) fn block2(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
) -> DMatrix<f64> {
    let (r1, c1) = (a.nrows(), a.ncols());
    let mut out = DMatrix::zeros(r1 + c.nrows(), c1 + b.ncols());
    out.view_mut((0, 0), (r1, c1)).copy_from(a);
    out.view_mut((0, c1), (b.nrows(), b.ncols())).copy_from(b);
    out.view_mut((r1, 0), (c.nrows(), c.ncols())).copy_from(c);
    out.view_mut((r1, c1), (d.nrows(), d.ncols())).copy_from(d);
    out
}

/// Singular values of `m` in decreasing order, written into `out` (resized to
/// $\min(r, c)$), by one-sided (Hestenes) Jacobi on a copy held in `work`.
///
/// For the small matrices of the scheduling layer (sampled $\Phi(t_k)$, evaluated at every
/// sample) this is several times faster than nalgebra's bidiagonal SVD and allocation-free
/// once `work` and `out` have their capacity; it is also at least as accurate (one-sided
/// Jacobi computes every singular value to high relative accuracy for well-scaled columns).
/// Columns are orthogonalised pairwise until every pair satisfies
/// $|a_p^\top a_q| \le \epsilon\,\|a_p\|\|a_q\|$; the singular values are then the column norms.
/// Wide matrices are transposed first, so at most $\min(r, c)$ columns are rotated.
pub(crate) fn singular_values_into(m: &DMatrix<f64>, work: &mut Vec<f64>, out: &mut Vec<f64>) {
    let (r, c) = (m.nrows(), m.ncols());
    out.clear();
    if r == 0 || c == 0 {
        return;
    }
    work.clear();
    // Column-major copy with the long side as rows; outside 2^±200 scaled by an exact power of
    // two to a largest entry in [1, 2): the dot products below would otherwise overflow for
    // entries above about 1e77 (and skip every rotation) or underflow below 1e-154.
    let s = max_abs(m);
    let a = if (JACOBI_SAFE_MIN..=JACOBI_SAFE_MAX).contains(&s) {
        1.0
    } else {
        unit_pow2(s)
    };
    let (rows, cols) = if r >= c {
        if a == 1.0 {
            work.extend_from_slice(m.as_slice());
        } else {
            work.extend(m.iter().map(|v| v * a));
        }
        (r, c)
    } else {
        for i in 0..r {
            for j in 0..c {
                work.push(m[(i, j)] * a);
            }
        }
        (c, r)
    };
    jacobi_column_norms(work, rows, cols, out);
    out.iter_mut().for_each(|v| *v /= a);
    out.sort_by(|a, b| b.total_cmp(a));
}

/// Largest entries between these ($2^{\pm200}$) leave the Jacobi dot products and their products
/// ($2^{\pm800}$ times the dimension) representable: no scaling is needed.
const JACOBI_SAFE_MIN: f64 = 6.223_015_277_861_142e-61;
const JACOBI_SAFE_MAX: f64 = 1.606_938_044_258_990_3e60;

/// One-sided Jacobi on the `rows`×`cols` column-major `a` (`rows ≥ cols`); column norms to `out`.
fn jacobi_column_norms(a: &mut [f64], rows: usize, cols: usize, out: &mut Vec<f64>) {
    const MAX_SWEEPS: usize = 60;
    // A pair counts as orthogonal below `rows`·ε relative (rounding of the dot products).
    let eps = f64::EPSILON * rows as f64;
    if cols > 1 {
        for _ in 0..MAX_SWEEPS {
            let mut rotated = false;
            for p in 0..cols - 1 {
                for q in p + 1..cols {
                    let (head, tail) = a.split_at_mut(q * rows);
                    let ap = &mut head[p * rows..(p + 1) * rows];
                    let aq = &mut tail[..rows];
                    let (mut alpha, mut beta, mut gamma) = (0.0, 0.0, 0.0);
                    for k in 0..rows {
                        alpha += ap[k] * ap[k];
                        beta += aq[k] * aq[k];
                        gamma += ap[k] * aq[k];
                    }
                    if gamma == 0.0 || gamma.abs() <= eps * (alpha * beta).sqrt() {
                        continue;
                    }
                    rotated = true;
                    let zeta = (beta - alpha) / (2.0 * gamma);
                    let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                    let cs = 1.0 / (1.0 + t * t).sqrt();
                    let sn = cs * t;
                    for k in 0..rows {
                        let (x, y) = (ap[k], aq[k]);
                        ap[k] = cs * x - sn * y;
                        aq[k] = sn * x + cs * y;
                    }
                }
            }
            if !rotated {
                break;
            }
        }
    }
    out.extend((0..cols).map(|j| scaled_norm(&a[j * rows..(j + 1) * rows])));
}

/// $(\sum_iv_i^2)^{1/2}$ computed as $s(\sum_i(v_i/s)^2)^{1/2}$, $s = \max_i|v_i|$: immune to
/// overflow and underflow of the squares (0 or a non-finite $s$ is returned as is).
pub(crate) fn scaled_norm(v: &[f64]) -> f64 {
    let s = v.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()));
    if s == 0.0 || !s.is_finite() {
        s
    } else {
        s * v.iter().map(|x| (x / s) * (x / s)).sum::<f64>().sqrt()
    }
}

#[cfg(test)]
mod jacobi_tests;

/// Cheap two-sided bounds on the extreme singular values of `m`, for pruning exact
/// computations: `(lo_max, hi_max, lo_min)` with $lo_{\max} \le \sigma_{\max} \le hi_{\max}$ and
/// $\sigma_{\min} \ge lo_{\min}$ (square $n\le3$ only; 0 otherwise), each widened by a relative
/// $10^{-10}$ so that rounding in either computation cannot reverse an inequality.
/// $\|M\|_F/\sqrt{\min(r,c)} \le \sigma_{\max} \le \min(\|M\|_F, \sqrt{\|M\|_1\|M\|_\infty})$ and
/// $\sigma_{\min} = |\det M| / \prod_{i<n}\sigma_i \ge |\det M| / \sigma_{\max}^{n-1}$.
pub(crate) fn sv_bounds(m: &DMatrix<f64>) -> (f64, f64, f64) {
    let (r, c) = (m.nrows(), m.ncols());
    if r == 0 || c == 0 {
        return (0.0, 0.0, 0.0);
    }
    let fro2 = m.iter().map(|v| v * v).sum::<f64>();
    // ‖M‖_F within 2^±300: the squares and the determinant's products of three entries are
    // far from under- and overflow (a product that underflows is far below `det_err`).
    // Otherwise (rare) the bounds are those of M·a, a an exact power of two, divided by a.
    if (SV_BOUNDS_FRO2_MIN..=SV_BOUNDS_FRO2_MAX).contains(&fro2) {
        return sv_bounds_unscaled(m, fro2.sqrt());
    }
    let s = max_abs(m);
    if s == 0.0 || !s.is_finite() {
        return sv_bounds_unscaled(m, fro2.sqrt());
    }
    let a = unit_pow2(s);
    let ms = m * a;
    let (lo, hi, lo_min) = sv_bounds_unscaled(&ms, ms.iter().map(|v| v * v).sum::<f64>().sqrt());
    (lo / a, hi / a, lo_min / a)
}

/// $\|M\|_F^2$ between these ($2^{\pm600}$) lets [`sv_bounds`] work on $M$ unscaled.
const SV_BOUNDS_FRO2_MIN: f64 = 2.409_919_865_102_884e-181;
const SV_BOUNDS_FRO2_MAX: f64 = 4.149_515_568_880_993e180;

/// [`sv_bounds`] on data that need no scaling, with $\|M\|_F$ given.
fn sv_bounds_unscaled(m: &DMatrix<f64>, fro: f64) -> (f64, f64, f64) {
    const WIDEN: f64 = 1e-10;
    let (r, c) = (m.nrows(), m.ncols());
    let norm1 = (0..c)
        .map(|j| m.column(j).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let norminf = (0..r)
        .map(|i| m.row(i).iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let hi = fro.min((norm1 * norminf).sqrt()) * (1.0 + WIDEN);
    let lo = fro / (r.min(c) as f64).sqrt() * (1.0 - WIDEN);
    let det = match (r, c) {
        (1, 1) => m[(0, 0)].abs(),
        (2, 2) => (m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)]).abs(),
        (3, 3) => (m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
            - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
            + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)]))
            .abs(),
        _ => return (lo, hi, 0.0),
    };
    // The determinant's own rounding is ~ n·ε·‖M‖^n: subtract it before dividing.
    let det_err = 8.0 * f64::EPSILON * fro.powi(r as i32);
    let lo_min = if hi > 0.0 && det > det_err {
        (det - det_err) / hi.powi(r as i32 - 1) * (1.0 - WIDEN)
    } else {
        0.0
    };
    (lo, hi, lo_min)
}

/// A lower bound on $\sigma_{\max}(M)$ from two power steps on $M^\top M$ started at the
/// column of largest norm: $\sigma_{\max} \ge \|Mv\|/\|v\|$ for every $v \ne 0$; widened by a
/// relative $10^{-10}$ against rounding. Usually within a percent of $\sigma_{\max}$. Computed
/// on $M$ times an exact power of two when its entries are far from 1, so that no product
/// under- or overflows.
pub(crate) fn smax_lower(m: &DMatrix<f64>) -> f64 {
    let (r, c) = (m.nrows(), m.ncols());
    if r == 0 || c == 0 || r > 8 || c > 8 {
        return crate::linalg::max_col_norm(m) * (1.0 - 1e-10);
    }
    // Its products have six factors: outside 2^±150 on M·a, a an exact power of two.
    let s = max_abs(m);
    if s == 0.0 || !s.is_finite() || (SMAX_LOWER_SAFE_MIN..=SMAX_LOWER_SAFE_MAX).contains(&s) {
        return smax_lower_unscaled(m);
    }
    let a = unit_pow2(s);
    smax_lower_unscaled(&(m * a)) / a
}

/// Largest entries between these ($2^{\pm150}$) keep [`smax_lower`]'s products of six entries
/// within $2^{\pm900}$.
const SMAX_LOWER_SAFE_MIN: f64 = 7.006_492_321_624_085e-46;
const SMAX_LOWER_SAFE_MAX: f64 = 1.427_247_692_705_96e45;

fn smax_lower_unscaled(m: &DMatrix<f64>) -> f64 {
    let (r, c) = (m.nrows(), m.ncols());
    let mut best_j = 0;
    let mut best = -1.0;
    for j in 0..c {
        let n2: f64 = m.column(j).iter().map(|v| v * v).sum();
        if n2 > best {
            best = n2;
            best_j = j;
        }
    }
    if best <= 0.0 {
        return 0.0;
    }
    // v = Mᵀ a_j (a_j the largest column), then w = M v: σ_max ≥ ‖w‖/‖v‖.
    let mut v = [0.0f64; 8];
    for (k, vk) in v.iter_mut().enumerate().take(c) {
        *vk = (0..r).map(|i| m[(i, k)] * m[(i, best_j)]).sum();
    }
    let vn: f64 = v[..c].iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut wn2 = 0.0;
    for i in 0..r {
        let wi: f64 = (0..c).map(|k| m[(i, k)] * v[k]).sum();
        wn2 += wi * wi;
    }
    let est = if vn > 0.0 { wn2.sqrt() / vn } else { 0.0 };
    est.max(best.sqrt()) * (1.0 - 1e-10)
}

/// The largest column norm, each by [`scaled_norm`].
fn max_col_norm(m: &DMatrix<f64>) -> f64 {
    let r = m.nrows();
    (0..m.ncols())
        .map(|j| scaled_norm(&m.as_slice()[j * r..(j + 1) * r]))
        .fold(0.0, f64::max)
}

/// Iteration cap of the Schur decompositions behind [`eigenvalues`]; nalgebra's own
/// `complex_eigenvalues()` iterates without a cap and can loop forever on some matrices.
pub(crate) const SCHUR_MAX_ITER: usize = 10_000;

/// Eigenvalues of a square matrix: LAPACK `dgeev` ([`eigenvalues_dgeev`]); should it fail,
/// nalgebra's Schur decomposition with an iteration cap, retried on the transpose (same
/// spectrum); `None` when neither converges.
pub(crate) fn eigenvalues(m: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if m.is_empty() || !all_finite(m) {
        return None;
    }
    if let Ok(e) = eigenvalues_dgeev(m) {
        if all_finite_complex(&e) {
            return Some(e);
        }
    }
    let attempt = |x: DMatrix<f64>| {
        nalgebra::linalg::Schur::try_new(x, f64::EPSILON, SCHUR_MAX_ITER)
            .map(|s| s.complex_eigenvalues().iter().copied().collect::<Vec<_>>())
    };
    attempt(m.clone()).or_else(|| attempt(m.transpose()))
}

#[cfg(test)]
mod scale_tests;

#[cfg(test)]
mod extreme_scale_tests;
