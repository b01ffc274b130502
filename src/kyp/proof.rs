//! Rigorous acceptance of a storage in floating point.
//!
//! **Statement.** Let $\tilde X$ be a symmetric floating-point matrix of size $d$ and let
//! $X$ be any symmetric matrix with $\|X - \tilde X\|_2 \le e$. If the floating-point Cholesky
//! factorization of $Y = \mathrm{fl}(\tilde X - cI)$ runs to completion, then
//! $$\lambda_{\min}(X) \ \ge\ c - \Big(e + \tfrac{\gamma_{d+1}}{1 - \gamma_{d+1}}\textstyle\sum_i |y_{ii}|
//!   + 2u \max_i |y_{ii}|\Big)(1 + 2(d + 4)u) - \tau_d,$$
//! with $u = 2^{-53}$, $\gamma_k = ku/(1 - ku)$ and $\tau_d$ an absolute term covering underflow.
//!
//! *Proof outline.* A completed Cholesky gives $R^\top R = Y + \Delta Y$ with
//! $|\Delta Y| \le \gamma_{d+1}|R^\top||R|$ (Higham, *Accuracy and Stability of Numerical
//! Algorithms*, Thm 10.3, valid for any completed factorization, definite or not). Hence
//! $\|\Delta Y\|_2 \le \gamma_{d+1}\|R\|_F^2$ and $\|R\|_F^2 = \operatorname{tr}(Y + \Delta Y)
//! \le \operatorname{tr} Y + \gamma_{d+1}\|R\|_F^2$, so $\|\Delta Y\|_2 \le
//! \tfrac{\gamma_{d+1}}{1 - \gamma_{d+1}}\operatorname{tr} Y$. The subtraction of $c$ rounds each
//! diagonal entry once ($\le 2u|y_{ii}|$). So $X \succeq R^\top R + (c - \text{bound})I$ and
//! $R^\top R \succeq 0$. This is the idea of Rump's criterion (S. M. Rump, "Verification of
//! positive definiteness", BIT 46, 2006), written out for our use; the last factor covers the
//! rounding of the bound's own evaluation.
//!
//! **Forming $M(P)$.** The KYP matrix is evaluated in floating point from the exact data
//! $(A, B, C, D, Q, S, R)$ and the floating-point $P$. Every entry is a sum of products along at
//! most $K = n + 2n_y + n_u + 10$ rounded operations, so
//! $|\mathrm{fl}(M) - M| \le 2\gamma_K\,\mathrm{fl}(|M|)$ entrywise, where $|M|$ is the same
//! expression evaluated on absolute values; the spectral norm of that symmetric non-negative
//! bound is at most its largest row sum. [`kyp_with_error`] returns both.
//!
//! **Singular case $D = 0$, $R = 0$** (so $\hat R \equiv 0$: passivity, OSP of strictly
//! proper systems). No floating-point $P$ makes the exact equality $PB = \hat S$ hold, but one
//! close by does whenever one exists at all: $PB = \hat S$ forces $B^\top\hat S = B^\top PB$
//! symmetric, which is decided exactly ([`super::exact`]); then, with $T = \hat S - \tilde PB$
//! and $B^+ = (B^\top B)^{-1}B^\top$, the symmetric
//! $\Delta = TB^+ + (TB^+)^\top - B^{+\top}(B^\top T)B^+$ solves $\Delta B = T$ and
//! $\|\Delta\|_2 \le \|T\|_2\,(2/\sigma_{\min}(B) + \sigma_{\max}(B)/\sigma_{\min}(B)^2)$.
//! If $\lambda_{\min}(\tilde P) > \|\Delta\|_2$ and
//! $\lambda_{\max}(\tilde PA + A^\top \tilde P - \hat Q) < -2\|\Delta\|_2\|A\|_F$ are proved as
//! above, then $P = \tilde P + \Delta \succ 0$ satisfies $M(P) \preceq 0$ exactly: its
//! off-diagonal block is zero, its $(1,1)$ block negative definite, its $(2,2)$ block
//! $-\hat R = 0$.

use nalgebra::DMatrix;

use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// Unit roundoff of `f64`.
pub(crate) const U: f64 = f64::EPSILON / 2.0;

/// $\gamma_k = ku / (1 - ku)$.
pub(crate) fn gamma(k: usize) -> f64 {
    let ku = k as f64 * U;
    ku / (1.0 - ku)
}

/// Absolute term covering gradual underflow in a factorization of size `d` (each operation
/// adds at most $2^{-1074}$ absolutely; this is many orders of magnitude above that).
fn underflow_term(d: usize) -> f64 {
    let d = d as f64 + 2.0;
    d * d * d * 1e-290
}

/// Floating-point Cholesky of the symmetric `x` (lower triangle read), plain column order.
/// Returns whether it ran to completion with positive pivots.
fn cholesky_completes(x: &DMatrix<f64>) -> bool {
    let d = x.nrows();
    // Row-major lower factor: row i holds L[i][0..=i].
    let mut l = vec![0.0_f64; d * d];
    for j in 0..d {
        let (row_j, _) = l.split_at(j * d + j);
        let lj = &row_j[j * d..];
        let s = x[(j, j)] - lj.iter().map(|v| v * v).sum::<f64>();
        if !(s > 0.0) || !s.is_finite() {
            return false;
        }
        // The pivot is only divided by: row j's diagonal slot is never read, so it stays 0.
        let rjj = s.sqrt();
        for i in j + 1..d {
            let dot: f64 = (0..j).map(|k| l[i * d + k] * l[j * d + k]).sum();
            let v = (x[(i, j)] - dot) / rjj;
            if !v.is_finite() {
                return false;
            }
            l[i * d + j] = v;
        }
    }
    true
}

/// The bound of the module statement for a completed factorization of `y`.
fn cholesky_error_bound(y: &DMatrix<f64>, err: f64) -> f64 {
    let d = y.nrows();
    let sum: f64 = (0..d).map(|i| y[(i, i)].abs()).sum();
    let top = (0..d).map(|i| y[(i, i)].abs()).fold(0.0_f64, f64::max);
    let g = gamma(d + 1);
    (err + g / (1.0 - g) * sum + 2.0 * U * top) * (1.0 + 2.0 * (d as f64 + 4.0) * U)
        + underflow_term(d)
}

/// An estimate of $\lambda_{\min}$ used only to place the shift (never trusted): a capped
/// symmetric eigenvalue computation (LAPACK `dsyev`, no eigenvectors), or Gershgorin's bound
/// when it does not converge; with the `dsyev` value itself (what [`crate::linalg::lambda_min`]
/// returns for `x`, NaN when it failed), which callers may report as a diagnostic.
fn lambda_min_estimate(x: &DMatrix<f64>) -> (f64, f64) {
    let sym = crate::linalg::symmetrize(x);
    let computed = crate::linalg::sym_eigenvalues(&sym)
        .first()
        .copied()
        .unwrap_or(f64::NAN);
    if computed.is_finite() {
        return (computed, computed);
    }
    (gershgorin_lower_bound(&sym), computed)
}

/// Gershgorin's bound $\min_i \bigl(x_{ii} - \sum_{j \ne i} |x_{ij}|\bigr) \le \lambda_{\min}(X)$
/// for a symmetric $X$ (an estimate in floating point, like `dsyev`'s value: the shift it
/// suggests is proved or refuted by the Cholesky factorisation).
fn gershgorin_lower_bound(sym: &DMatrix<f64>) -> f64 {
    (0..sym.nrows())
        .map(|i| {
            sym[(i, i)]
                - (0..sym.ncols())
                    .filter(|&j| j != i)
                    .map(|j| sym[(i, j)].abs())
                    .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A proved lower bound on $\lambda_{\min}(X)$ for every symmetric $X$ with
/// $\|X - \tilde X\|_2 \le$ `err` (see the module statement), or `None` when no shift tried let
/// the factorization complete or the data are not finite. An empty matrix gives $+\infty$.
pub(crate) fn lambda_min_lower_bound(x_tilde: &DMatrix<f64>, err: f64) -> Option<f64> {
    bound_and_estimate(x_tilde, err).0
}

/// [`lambda_min_lower_bound`] and the `dsyev` value of $\lambda_{\min}(\tilde X)$ it placed
/// its shifts from (`None` when it did not get that far).
fn bound_and_estimate(x_tilde: &DMatrix<f64>, err: f64) -> (Option<f64>, Option<f64>) {
    let d = x_tilde.nrows();
    if d == 0 {
        return (Some(f64::INFINITY), None);
    }
    if !crate::linalg::all_finite(x_tilde) || !err.is_finite() || err < 0.0 {
        return (None, None);
    }
    // Exactly symmetric input: the proof reads one triangle.
    let x = crate::linalg::symmetrize(x_tilde);
    let (est, computed) = lambda_min_estimate(&x);
    (shifted_bound(&x, err, est), Some(computed))
}

/// The bound from shifts just below the estimate `est` of $\lambda_{\min}$ of the exactly
/// symmetric `x` (`None` when `est` is not finite or no shift lets the factorization complete).
fn shifted_bound(x: &DMatrix<f64>, err: f64, est: f64) -> Option<f64> {
    let d = x.nrows();
    if !est.is_finite() {
        return None;
    }
    let scale = crate::linalg::max_abs(x).max(err).max(f64::MIN_POSITIVE);
    let base = cholesky_error_bound(x, 0.0);
    // Shifts from just below the estimate downwards: the first that completes gives the bound.
    for k in 0..8 {
        let slack = (4.0 * base + 1e-12 * est.abs() + scale * 1e-15 * d as f64) * 100f64.powi(k);
        let c = est - slack;
        let mut y = x.clone();
        for i in 0..d {
            y[(i, i)] -= c;
        }
        if cholesky_completes(&y) {
            let bound = cholesky_error_bound(&y, err);
            let lower = c - bound;
            return Some(lower - 2.0 * U * (c.abs() + bound));
        }
    }
    None
}

/// The power of two nearest $1/\sqrt{|x|}$ (1 for zero or non-finite $x$): an exact scaling.
fn equilibrating_power(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return 1.0;
    }
    let k = (-0.5 * x.abs().log2()).round().clamp(-500.0, 500.0) as i32;
    2f64.powi(k)
}

/// [`lambda_min_lower_bound`] for every symmetric $X$ with $|X - \tilde X| \le E$ entrywise,
/// after an exact diagonal equilibration $D$ (powers of two, so $D\tilde XD$ and $DED$ carry
/// no rounding): $\lambda_{\min}(DXD) \ge L'$ gives $X \succeq L'D^{-2}$, hence
/// $\lambda_{\min}(X) \ge L'/\max_i d_i^2$ when $L' \ge 0$ and $\ge L'/\min_i d_i^2$ otherwise.
/// The proof of definiteness then depends on how definite the unit-diagonal matrix is, not on
/// the units of the states (a storage of a system with time scales over decades has entries
/// over many decades).
pub(crate) fn lambda_min_lower_bound_entrywise(
    x_tilde: &DMatrix<f64>,
    err: &DMatrix<f64>,
) -> Option<f64> {
    entrywise_bound_and_estimate(x_tilde, err).0
}

/// [`lambda_min_lower_bound_entrywise`] and the `dsyev` value of $\lambda_{\min}(\tilde X)$
/// (unscaled) it computed on the way, for a caller that reports it as a diagnostic (`None`
/// when it did not get that far).
pub(crate) fn entrywise_bound_and_estimate(
    x_tilde: &DMatrix<f64>,
    err: &DMatrix<f64>,
) -> (Option<f64>, Option<f64>) {
    let d = x_tilde.nrows();
    if d == 0 {
        return (Some(f64::INFINITY), None);
    }
    if err.shape() != x_tilde.shape() || !crate::linalg::all_finite(err) {
        return (None, None);
    }
    let x = crate::linalg::symmetrize(x_tilde);
    let scale: Vec<f64> = (0..d).map(|i| equilibrating_power(x[(i, i)])).collect();
    let xs = DMatrix::from_fn(d, d, |i, j| x[(i, j)] * scale[i] * scale[j]);
    let es = DMatrix::from_fn(d, d, |i, j| err[(i, j)] * scale[i] * scale[j]);
    // Powers of two are exact unless a product under- or overflows: then do without scaling.
    let exact = (0..d).all(|i| {
        (0..d).all(|j| {
            (x[(i, j)] == 0.0 || xs[(i, j)].abs() >= f64::MIN_POSITIVE)
                && xs[(i, j)].is_finite()
                && es[(i, j)].is_finite()
        })
    });
    if !exact {
        return bound_and_estimate(&x, row_sum_norm(err));
    }
    let (smin, smax) = scale.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), &v| {
        (a.min(v * v), b.max(v * v))
    });
    let scaled_bound = lambda_min_lower_bound(&xs, row_sum_norm(&es)).map(|low| {
        if low >= 0.0 {
            low / smax * (1.0 - 2.0 * U)
        } else {
            low / smin * (1.0 + 2.0 * U)
        }
    });
    // A negative bound through D⁻² can be far weaker than the plain one: keep the better.
    let (plain, computed) = bound_and_estimate(&x, row_sum_norm(err));
    let better = match (scaled_bound, plain) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    (better, computed)
}

/// A proved upper bound on $\lambda_{\max}(M)$ from an exactly evaluated KYP matrix
/// ([`super::exact::kyp_exact`]: nearest floats `m` and entrywise distances `err`). Rows and
/// columns that are exactly zero are set aside — a symmetric matrix with a zero row is
/// $\preceq 0$ iff the rest is — so boundary cases whose exact $M(P)$ has zero blocks (the
/// singular case with $PB = \hat S$ holding exactly, or $M(P) = 0$) are proved.
pub(crate) fn lmi_upper_bound_exact(m: &DMatrix<f64>, err: &DMatrix<f64>) -> Option<f64> {
    let d = m.nrows();
    let keep: Vec<usize> = (0..d)
        .filter(|&i| (0..d).any(|j| m[(i, j)] != 0.0 || err[(i, j)] != 0.0))
        .collect();
    let rest = m.select_rows(&keep).select_columns(&keep);
    let rest_err = err.select_rows(&keep).select_columns(&keep);
    let upper = -lambda_min_lower_bound_entrywise(&(-rest), &rest_err)?;
    // A zero row is an exact zero eigenvalue.
    Some(if keep.len() < d {
        upper.max(0.0)
    } else {
        upper
    })
}

/// Whether the a-priori error `err` of a computed KYP matrix `m` (states first, `n` of them)
/// is too large for [`entrywise_bound_and_estimate`] to prove $-M \succ 0$, shown by a
/// Rayleigh quotient instead of an eigenvalue solve: with $X = -M = \begin{bmatrix}X_{11} &
/// X_{12}\\ X_{21} & X_{22}\end{bmatrix}$, $X_{22} \succ 0$ and $v_i = [e_i;
/// -X_{22}^{-1}X_{21}e_i]$, $\lambda_{\min}(X) \le v_i^\top Xv_i/\|v_i\|^2 = S_{ii}/\|v_i\|^2$
/// with $S$ the Schur complement of $X_{22}$ (at a Riccati storage, $\eta I$ minus the
/// residual: tiny). The proof needs $\lambda_{\min}$ above the error's row-sum norm, in the
/// user's units or after the power-of-two equilibration; when the least quotient is below it
/// in both, only the compensated evaluation can decide. A heuristic of cost $O(n^2)$ for the
/// order of two proofs, each sound: it decides no verdict.
pub(crate) fn a_priori_hopeless(m: &DMatrix<f64>, err: &DMatrix<f64>, n: usize) -> bool {
    let d = m.nrows();
    if n == 0 || n >= d {
        return false;
    }
    let quotient_below = |x: &DMatrix<f64>, e: &DMatrix<f64>| -> bool {
        let Some(chol) = x.view((n, n), (d - n, d - n)).into_owned().cholesky() else {
            return false;
        };
        let w = chol.solve(&x.view((n, 0), (d - n, n)).into_owned());
        let least = (0..n)
            .map(|i| {
                let s = x[(i, i)] - x.view((i, n), (1, d - n)).dot(&w.column(i).transpose());
                s / (1.0 + w.column(i).norm_squared())
            })
            .fold(f64::INFINITY, f64::min);
        let top = (0..d).map(|i| e.row(i).sum()).fold(0.0_f64, f64::max);
        least.is_finite() && least <= top
    };
    let x = -m;
    let scale: Vec<f64> = (0..d).map(|i| equilibrating_power(x[(i, i)])).collect();
    let xs = DMatrix::from_fn(d, d, |i, j| x[(i, j)] * scale[i] * scale[j]);
    let es = DMatrix::from_fn(d, d, |i, j| err[(i, j)] * scale[i] * scale[j]);
    quotient_below(&x, err) && quotient_below(&xs, &es)
}

/// $\mathrm{fl}(M(P))$ (symmetrized) and a bound on $\|\mathrm{fl}(M(P)) - M(P)\|_2$.
pub(crate) struct KypEvaluation {
    /// The computed KYP matrix.
    pub m: DMatrix<f64>,
    /// The computed $(1,1)$ block $PA + A^\top P - \hat Q$.
    pub m11: DMatrix<f64>,
    /// Bound on the spectral-norm error of `m`.
    pub error: f64,
    /// Entrywise bound on $|\mathrm{fl}(M) - M|$.
    pub error_entries: DMatrix<f64>,
    /// Largest entry of the magnitude matrix $|M|$ (the size of what was computed).
    pub magnitude: f64,
}

fn abs(m: &DMatrix<f64>) -> DMatrix<f64> {
    m.abs()
}

/// Upper bound on the spectral norm of a non-negative symmetric matrix: its largest row sum.
fn row_sum_norm(e: &DMatrix<f64>) -> f64 {
    let d = e.nrows();
    let top = (0..d)
        .map(|i| e.row(i).iter().sum::<f64>())
        .fold(0.0_f64, f64::max);
    top * (1.0 + 2.0 * (d as f64 + 2.0) * U)
}

/// Evaluate $M(P)$ with a rigorous bound on the rounding error of forming it (module doc).
pub(crate) fn kyp_with_error(
    sys: &StateSpace,
    supply: &SupplyRate,
    p: &DMatrix<f64>,
) -> KypEvaluation {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let (q, s, r) = (supply.q(), supply.s(), supply.r());
    let (qh, sh, rh) = super::lmi::hats(sys, q, s, r);
    let m11 = p * a + a.transpose() * p - &qh;
    let m12 = p * b - &sh;
    let m = crate::linalg::symmetrize(&crate::linalg::block2(
        &m11,
        &m12,
        &m12.transpose(),
        &(-&rh),
    ));
    let m11 = crate::linalg::symmetrize(&m11);
    let (pa, aa, ba, ca, da) = (abs(p), abs(a), abs(b), abs(c), abs(d));
    let (qa, sa, ra) = (abs(q), abs(s), abs(r));
    let qha = ca.transpose() * &qa * &ca;
    let sha = ca.transpose() * &sa + ca.transpose() * &qa * &da;
    let rha = da.transpose() * &qa * &da + da.transpose() * &sa + sa.transpose() * &da + &ra;
    let a11 = &pa * &aa + aa.transpose() * &pa + qha;
    let a12 = &pa * &ba + sha;
    let mag = crate::linalg::block2(&a11, &a12, &a12.transpose(), &rha);
    let k = sys.n_x() + 2 * sys.n_y() + sys.n_u() + 10;
    // The symmetrization adds one rounding per entry (u|M|); fl(|M|) underestimates |M| by at
    // most a factor 1 − γ_K, absorbed by the factor 2.
    let f = 2.0 * gamma(k) + 2.0 * U;
    let e = (&mag + mag.transpose()) * (0.5 * f) + abs(&m) * U;
    KypEvaluation {
        error: row_sum_norm(&e),
        magnitude: crate::linalg::max_abs(&mag),
        m,
        m11,
        error_entries: e,
    }
}

/// Proof of the singular case $D = 0$, $R = 0$ (so $\hat R \equiv 0$, module doc): when
/// $B^\top C^\top S$ is exactly symmetric ([`super::exact`]) and $B$ has full column rank, the
/// symmetric $\Delta = TB^+ + (TB^+)^\top - B^{+\top}(B^\top T)B^+$ with $T = \hat S - \tilde PB$
/// solves $\Delta B = T$, and $\|\Delta\|_2 \le \|T\|_2(2/\sigma_{\min}(B) +
/// \sigma_{\max}(B)/\sigma_{\min}(B)^2)$. Returns the bound and the proved lower bound on
/// $\lambda_{\min}(\tilde P + \Delta)$ when both block inequalities are proved.
pub(crate) fn singular_case(
    sys: &StateSpace,
    supply: &SupplyRate,
    p: &DMatrix<f64>,
    eval: &KypEvaluation,
) -> Option<SingularProof> {
    let d_zero = sys.d().iter().all(|v| *v == 0.0);
    let r_zero = supply.r().iter().all(|v| *v == 0.0);
    if !d_zero || !r_zero || !super::exact::btcts_is_symmetric(sys.b(), sys.c(), supply.s())? {
        return None;
    }
    let (n, m) = (sys.n_x(), sys.n_u());
    let b = sys.b();
    if super::exact::cts_minus_pb_is_zero(sys.c(), supply.s(), p, b) == Some(true) {
        // PB = Ŝ holds exactly already: no correction, whatever the rank of B.
        return reduced_block_proof(sys, p, eval, 0.0);
    }
    let (_, sh, _) = super::lmi::hats(sys, supply.q(), supply.s(), supply.r());
    let t = &sh - p * b;
    // |fl(T) − T| ≤ 2γ_K (|C|ᵀ|S| + |P||B|) entrywise.
    let mag = abs(sys.c()).transpose() * abs(supply.s()) + abs(p) * abs(b);
    let f = 2.0 * gamma(n + sys.n_y() + 6);
    let t_norm = (t.norm() + f * mag.norm()) * (1.0 + 2.0 * (n as f64 * m as f64 + 2.0) * U);
    // σ_min(B)² = λ_min(BᵀB), proved from fl(BᵀB) with its rounding bound.
    let btb = crate::linalg::symmetrize(&(b.transpose() * b));
    let btb_err = row_sum_norm(&(abs(b).transpose() * abs(b) * (2.0 * gamma(n + 2))));
    let smin2 = lambda_min_lower_bound(&btb, btb_err)?;
    if !(smin2 > 0.0) || !t_norm.is_finite() {
        return None;
    }
    let smin = smin2.sqrt() * (1.0 - 4.0 * U);
    let smax = frobenius_upper(b);
    let delta = t_norm * (2.0 / smin + smax / (smin * smin)) * (1.0 + 8.0 * U);
    reduced_block_proof(sys, p, eval, delta)
}

/// An upper bound on the exact Frobenius norm of `m` from the computed one: the sum of its
/// $N$ squares carries a relative error below $\gamma_N$ and the square root halves it and adds
/// $u$ (Higham, *Accuracy and Stability of Numerical Algorithms*, §3.1), which the factor
/// $1 + 2(N + 2)u$ covers with the rounding of the product.
fn frobenius_upper(m: &DMatrix<f64>) -> f64 {
    m.norm() * (1.0 + 2.0 * (m.len() as f64 + 2.0) * U)
}

/// With a correction of norm at most `delta` making $PB = \hat S$ exact: prove $\tilde P + \Delta
/// \succ 0$ and $M_{11}(\tilde P + \Delta) \prec 0$.
fn reduced_block_proof(
    sys: &StateSpace,
    p: &DMatrix<f64>,
    eval: &KypEvaluation,
    delta: f64,
) -> Option<SingularProof> {
    let n = sys.n_x();
    let a_fro = frobenius_upper(sys.a());
    let zero = DMatrix::zeros(n, n);
    let p_low = lambda_min_lower_bound_entrywise(p, &zero)? - delta * (1.0 + 2.0 * U);
    let e11 = eval.error_entries.view((0, 0), (n, n)).into_owned();
    let m11_low = lambda_min_lower_bound_entrywise(&(-&eval.m11), &e11)?
        - 2.0 * delta * a_fro * (1.0 + 4.0 * U);
    (p_low > 0.0 && m11_low > 0.0).then_some(SingularProof {
        correction: delta,
        p_lower: p_low,
    })
}

/// What [`singular_case`] proved.
pub(crate) struct SingularProof {
    /// $\|\Delta\|_2$ bound of the correction that makes $P b = \hat s$ exact.
    pub correction: f64,
    /// Proved lower bound on $\lambda_{\min}(\tilde P + \Delta)$.
    pub p_lower: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `frobenius_upper` is at least the exact Frobenius norm: on integer matrices whose norm
    /// is an integer (3, 5, 13, 25: one entry, a row, a column, a full block), and on random
    /// integer matrices up to 6 × 6, where $h^2 \ge \sum a_{ij}^2$ is decided exactly in integers
    /// from the bits of $h$.
    #[test]
    fn the_frobenius_bound_is_above_the_exact_norm() {
        let cases: [(usize, usize, &[f64], f64); 4] = [
            (1, 1, &[3.0], 3.0),
            (1, 2, &[3.0, 4.0], 5.0),
            (2, 1, &[5.0, 12.0], 13.0),
            (2, 2, &[7.0, 24.0, 0.0, 0.0], 25.0),
        ];
        for (r, c, v, exact) in cases {
            assert!(
                frobenius_upper(&DMatrix::from_row_slice(r, c, v)) >= exact,
                "{v:?}"
            );
        }
        let mut rng = crate::generators::instances::rng(91);
        for n in 1..=6 {
            for _ in 0..50 {
                let a = DMatrix::from_fn(n, n, |_, _| {
                    (rand::Rng::gen_range(&mut rng, -1000i64..=1000)) as f64
                });
                let sum: u128 = a.iter().map(|v| (*v as i128 * *v as i128) as u128).sum();
                let h = frobenius_upper(&a);
                // h = mant · 2^exp exactly; h² ≥ sum ⟺ mant² · 2^(2 exp) ≥ sum.
                let bits = h.to_bits();
                let exp = ((bits >> 52) & 0x7ff) as i64 - 1075;
                let mant = ((bits & ((1u64 << 52) - 1)) | (1u64 << 52)) as u128;
                let holds = if exp >= 0 {
                    true
                } else {
                    mant * mant >= sum << (-2 * exp) as u32
                };
                assert!(holds, "n = {n}: {h} below the norm of {a}");
            }
        }
    }

    #[test]
    fn bound_is_below_the_smallest_eigenvalue_and_close_to_it() {
        let x = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0]);
        let lam = crate::linalg::lambda_min(&x);
        let low = lambda_min_lower_bound(&x, 0.0).unwrap();
        assert!(low <= lam && low > lam - 1e-9 * lam, "{low} vs {lam}");
    }

    #[test]
    fn a_singular_matrix_is_never_proved_definite() {
        // [[1, 1], [1, 1]] is exactly singular: the bound must not be positive.
        let x = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        assert!(lambda_min_lower_bound(&x, 0.0).unwrap() <= 0.0);
        // A rank-one Gram matrix of an irrational-looking vector, singular in exact arithmetic
        // of its rounded entries only approximately: still no positive bound.
        let v = nalgebra::DVector::from_vec(vec![0.1, 0.7, 1.3, 2.9]);
        let g = &v * v.transpose();
        assert!(lambda_min_lower_bound(&g, 0.0).unwrap() <= 0.0);
    }

    #[test]
    fn the_error_radius_is_respected() {
        let x = DMatrix::<f64>::identity(4, 4);
        assert!(lambda_min_lower_bound(&x, 0.5).unwrap() <= 0.5);
        assert!(lambda_min_lower_bound(&x, 0.5).unwrap() > 0.49);
        assert!(lambda_min_lower_bound(&x, 1.0).unwrap() <= 0.0);
    }

    /// No bound is given for a matrix or an error radius that is not finite, nor for a
    /// negative radius (a radius below the truth would make the bound too high).
    #[test]
    fn non_finite_input_is_refused() {
        let mut x = DMatrix::<f64>::identity(2, 2);
        assert!(lambda_min_lower_bound(&x, 0.0).is_some());
        for err in [f64::NAN, f64::INFINITY, -1e-3] {
            assert!(lambda_min_lower_bound(&x, err).is_none(), "err = {err}");
        }
        x[(0, 1)] = f64::NAN;
        assert!(lambda_min_lower_bound(&x, 0.0).is_none());
    }

    /// Where the equilibration would overflow an entry ($x_{12}/\sqrt{x_{11}x_{22}} =
    /// 10^{310}$ for $X = [10^{-300}, 10^{10}; 10^{10}, 10^{-300}]$) the entrywise bound is the
    /// plain one of the unscaled matrix: below $\lambda_{\min} = 10^{-300} - 10^{10}$ and within a
    /// relative $10^{-9}$ of it, not "no bound".
    #[test]
    fn an_overflowing_equilibration_falls_back_to_the_unscaled_bound() {
        let x = DMatrix::from_row_slice(2, 2, &[1e-300, 1e10, 1e10, 1e-300]);
        let lam = 1e-300 - 1e10;
        let low = lambda_min_lower_bound_entrywise(&x, &DMatrix::zeros(2, 2)).expect("a bound");
        assert!(
            low <= lam && low >= lam * (1.0 + 1e-9),
            "{low:e} vs {lam:e}"
        );
    }
}

#[cfg(test)]
#[path = "proof_tests.rs"]
mod proof_tests;
