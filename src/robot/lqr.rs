//! Continuous-time algebraic Riccati equation (CARE) and LQR gain.
//!
//! Solves $A^\top X + XA - XBR^{-1}B^\top X + Q = 0$ for the stabilizing $X = X^\top \succeq 0$
//! and returns $K = R^{-1}B^\top X$, the LQR gain of the paper's Section VI-C
//! (`subsec:QSR-Dissipative_Control_Synthesis`: "the gain matrix $K_i$ is computed ... by
//! solving the algebraic Riccati equation").
//!
//! Derivation outline.
//! 1. With $G = BR^{-1}B^\top$ the Hamiltonian $H = [A\ \ {-G};\ {-Q}\ \ {-A^\top}]$ satisfies
//!    $H[I; X] = [I; X](A - GX)$ exactly when $X$ solves the CARE, so the stabilizing $X$ spans
//!    the stable invariant subspace of $H$.
//! 2. The matrix sign function $W = \mathrm{sign}(H)$ (Newton iteration
//!    $Z \leftarrow \tfrac12(cZ + (cZ)^{-1})$ with determinant scaling
//!    $c = |\det Z|^{-1/2n}$) equals $-I$ on that subspace, hence $(W + I)[I; X] = 0$, i.e.
//!    the overdetermined system $[W_{12};\ W_{22} + I]\,X = -[W_{11} + I;\ W_{21}]$, solved in
//!    the least-squares sense.
//! 3. Newton–Kleinman refinement in defect-correction form: with $A_k = A - GX_k$ solve the
//!    Lyapunov equation $A_k^\top\Delta + \Delta A_k = -\mathcal R(X_k)$ and set
//!    $X_{k+1} = X_k + \Delta$ (quadratic convergence from the sign-function start).
//! 4. The Lyapunov equation $\mathcal A^\top X + X\mathcal A + C = 0$ is solved in Kronecker form
//!    $(I\otimes\mathcal A^\top + \mathcal A^\top\otimes I)\,\mathrm{vec}X = -\mathrm{vec}\,C$,
//!    adequate for the $6\times6$ problems here.
//! 5. The result is accepted only if the relative residual is small, $X$ is symmetric and
//!    positive semidefinite, and $A - BK$ is Hurwitz.

// Negated comparisons such as `!(x > 0.0)` are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{DMatrix, Schur};

use super::RobotError;

pub use crate::tolerance::{
    LQR_CARE_RESIDUAL_RTOL as CARE_RESIDUAL_TOL, LQR_PSD_RTOL as PSD_TOL,
    LQR_SINGULAR_PIVOT_RATIO as SINGULAR_PIVOT_RATIO, LQR_SYMMETRY_RTOL as SYMMETRY_TOL,
};
/// Newton refinement stops once the relative residual is at roundoff level.
pub const NEWTON_STOP_RESIDUAL: f64 = 1e-15;
/// Maximum Newton–Kleinman refinement steps (quadratic convergence needs only a few).
pub const NEWTON_MAX_ITER: usize = 20;
/// Sign iteration stops when the relative change falls below this.
pub const SIGN_TOL: f64 = 1e-13;
/// Below this relative change the iteration is in its roundoff regime: stop as soon as the
/// change no longer decreases (Newton refinement recovers the last digits).
pub const SIGN_STAGNATION_LEVEL: f64 = 1e-8;
/// Determinant scaling is switched off below this relative change (it would slow the
/// final quadratic convergence).
pub const SIGN_SCALING_OFF: f64 = 1e-2;
/// Maximum sign-function iterations.
pub const SIGN_MAX_ITER: usize = 100;
/// Largest Lyapunov size solved in Kronecker form (an `n²×n²` dense solve).
pub const MAX_KRONECKER_DIM: usize = 32;
/// Iteration budget of the real Schur decomposition used for eigenvalues.
pub const SCHUR_MAX_ITER: usize = 10_000;

/// Stabilizing CARE solution and LQR gain.
#[derive(Debug, Clone, PartialEq)]
pub struct CareSolution {
    /// $X = X^\top \succeq 0$.
    pub x: DMatrix<f64>,
    /// $K = R^{-1}B^\top X$.
    pub k: DMatrix<f64>,
    /// Relative residual, [`care_relative_residual`].
    pub relative_residual: f64,
    /// Largest real part of the eigenvalues of $A - BK$ (negative).
    pub closed_loop_max_real_part: f64,
    /// Sign-function iterations used.
    pub sign_iterations: usize,
    /// Newton–Kleinman refinement steps used.
    pub newton_iterations: usize,
}

fn check_finite(m: &DMatrix<f64>, what: &'static str) -> Result<(), RobotError> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(RobotError::NonFinite { what })
    }
}

fn check_shape(
    m: &DMatrix<f64>,
    what: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), RobotError> {
    if m.shape() == (rows, cols) {
        Ok(())
    } else {
        Err(RobotError::DimensionMismatch {
            what,
            expected: (rows, cols),
            got: m.shape(),
        })
    }
}

/// Relative asymmetry $\|M - M^\top\|_F / \|M\|_F$ (0 for the zero matrix).
pub fn relative_asymmetry(m: &DMatrix<f64>) -> f64 {
    let norm = m.norm();
    if norm == 0.0 {
        0.0
    } else {
        (m - m.transpose()).norm() / norm
    }
}

fn symmetrized(m: &DMatrix<f64>, what: &'static str) -> Result<DMatrix<f64>, RobotError> {
    let asymmetry = relative_asymmetry(m);
    if asymmetry > SYMMETRY_TOL {
        return Err(RobotError::NotSymmetric { what, asymmetry });
    }
    Ok((m + m.transpose()) * 0.5)
}

/// Smallest eigenvalue of a symmetric matrix.
fn min_symmetric_eigenvalue(m: &DMatrix<f64>) -> f64 {
    m.clone()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// Largest real part of the eigenvalues of a square matrix.
///
/// # Errors
/// [`RobotError`] when the eigenvalues cannot be computed (non-square or non-finite input, no
/// convergence).
pub fn spectral_abscissa(m: &DMatrix<f64>) -> Result<f64, RobotError> {
    check_finite(m, "matrix for eigenvalues")?;
    let schur = Schur::try_new(m.clone(), f64::EPSILON, SCHUR_MAX_ITER)
        .ok_or(RobotError::EigenvalueFailure { what: "A - BK" })?;
    Ok(schur
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max))
}

/// Solves $\mathcal A^\top X + X\mathcal A + C = 0$ (Kronecker form, `n ≤ MAX_KRONECKER_DIM`).
///
/// Errors if the operator is singular, i.e. $\mathcal A$ has eigenvalues $\lambda_i + \lambda_j = 0$.
///
/// # Errors
/// [`RobotError`] for shapes that do not match, a system too large for the Kronecker form, or a
/// singular Lyapunov operator.
pub fn solve_lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<DMatrix<f64>, RobotError> {
    let n = a.nrows();
    check_shape(a, "Lyapunov A", n, n)?;
    check_shape(c, "Lyapunov C", n, n)?;
    check_finite(a, "Lyapunov A")?;
    check_finite(c, "Lyapunov C")?;
    if n > MAX_KRONECKER_DIM {
        return Err(RobotError::TooLarge {
            n,
            max: MAX_KRONECKER_DIM,
        });
    }
    if n == 0 {
        return Ok(DMatrix::zeros(0, 0));
    }
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    // Column-major vec: vec(AᵀX) = (I ⊗ Aᵀ) vec X, vec(XA) = (Aᵀ ⊗ I) vec X.
    let op = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = DMatrix::from_column_slice(n * n, 1, (-c).as_slice());
    let lu = op.full_piv_lu();
    let diag = lu.u().diagonal();
    let max_pivot = diag.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let min_pivot = diag.iter().map(|v| v.abs()).fold(f64::INFINITY, f64::min);
    if !(max_pivot > 0.0) || min_pivot < SINGULAR_PIVOT_RATIO * max_pivot {
        return Err(RobotError::Singular {
            what: "Lyapunov operator (eigenvalues with λi + λj ≈ 0)",
        });
    }
    let v = lu.solve(&rhs).ok_or(RobotError::Singular {
        what: "Lyapunov operator",
    })?;
    Ok(DMatrix::from_column_slice(n, n, v.as_slice()))
}

/// CARE residual $\mathcal R(X) = A^\top X + XA - XGX + Q$.
fn care_residual_matrix(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> DMatrix<f64> {
    let atx = a.transpose() * x;
    &atx + atx.transpose() - x * g * x + q
}

/// Shapes of a CARE $(A, B, Q, R)$: $A, Q$ are $n\times n$, $B$ is $n\times m$, $R$ is $m\times m$.
fn check_care_shapes(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(usize, usize), RobotError> {
    let (n, m) = (a.nrows(), b.ncols());
    check_shape(a, "A", n, n)?;
    check_shape(b, "B", n, m)?;
    check_shape(q, "Q", n, n)?;
    check_shape(r, "R", m, m)?;
    Ok((n, m))
}

/// Relative residual $\|\mathcal R(X)\|_F / (\|Q\|_F + 2\|A^\top X\|_F + \|XGX\|_F)$ with
/// $G = BR^{-1}B^\top$: the residual measured against the size of the terms that cancel.
///
/// # Errors
/// [`RobotError::DimensionMismatch`] for matrices of incompatible shapes.
pub fn care_relative_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> Result<f64, RobotError> {
    let (n, _) = check_care_shapes(a, b, q, r)?;
    check_shape(x, "X", n, n)?;
    let g = gain_weight(b, r)?;
    Ok(relative_residual_with_g(a, &g, q, x))
}

fn relative_residual_with_g(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let res = care_residual_matrix(a, g, q, x).norm();
    let scale = q.norm() + 2.0 * (a.transpose() * x).norm() + (x * g * x).norm();
    if scale == 0.0 {
        res
    } else {
        res / scale
    }
}

/// $G = BR^{-1}B^\top$ via Cholesky of $R$ (which must be symmetric positive definite).
fn gain_weight(b: &DMatrix<f64>, r: &DMatrix<f64>) -> Result<DMatrix<f64>, RobotError> {
    let r = symmetrized(r, "R")?;
    let chol = r
        .clone()
        .cholesky()
        .ok_or(RobotError::NotPositiveDefinite {
            what: "R",
            kind: "definite",
            min_eigenvalue: min_symmetric_eigenvalue(&r),
        })?;
    let rinv_bt = chol.solve(&b.transpose());
    Ok(b * rinv_bt)
}

/// Matrix sign function by scaled Newton iteration; returns (sign, iterations).
fn matrix_sign(h: &DMatrix<f64>) -> Result<(DMatrix<f64>, usize), RobotError> {
    let dim = h.nrows();
    let mut z = h.clone();
    let mut scaling = true;
    let mut last_change = f64::INFINITY;
    for iter in 1..=SIGN_MAX_ITER {
        let lu = z.clone().lu();
        // |det Z|^{-1/dim} from the LU diagonal in log form (avoids overflow).
        let log_det: f64 = lu.u().diagonal().iter().map(|u| u.abs().ln()).sum();
        let zinv = lu.try_inverse().ok_or(RobotError::Singular {
            what: "sign iteration (Hamiltonian has an eigenvalue at 0)",
        })?;
        let c = if scaling {
            let c = (-log_det / dim as f64).exp();
            if c.is_finite() && c > 0.0 {
                c
            } else {
                1.0
            }
        } else {
            1.0
        };
        let z_new = (&z * c + zinv / c) * 0.5;
        check_finite(&z_new, "sign iteration iterate")?;
        let change = (&z_new - &z).lp_norm(1) / z_new.lp_norm(1).max(f64::MIN_POSITIVE);
        z = z_new;
        if change <= SIGN_TOL || (change <= SIGN_STAGNATION_LEVEL && change >= last_change) {
            return Ok((z, iter));
        }
        if change < SIGN_SCALING_OFF {
            scaling = false;
        }
        last_change = change;
    }
    Err(RobotError::SignIterationNotConverged {
        iterations: SIGN_MAX_ITER,
        last_change,
    })
}

/// Stabilizing solution of the CARE and the LQR gain, with [`CARE_RESIDUAL_TOL`].
///
/// # Errors
/// As [`solve_care_with_tolerance`].
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, RobotError> {
    solve_care_with_tolerance(a, b, q, r, CARE_RESIDUAL_TOL)
}

/// As [`solve_care`] with a caller-chosen relative residual tolerance (must be finite, > 0).
///
/// # Errors
/// [`RobotError`] for invalid data (shapes, finiteness, symmetry, $Q \succeq 0$, $R \succ 0$), a
/// sign iteration or stable-subspace solve that fails, a residual above `residual_tol`, or a
/// solution that does not stabilize.
pub fn solve_care_with_tolerance(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    residual_tol: f64,
) -> Result<CareSolution, RobotError> {
    if !(residual_tol.is_finite() && residual_tol > 0.0) {
        return Err(RobotError::InvalidParameter {
            name: "residual_tol",
            value: residual_tol,
            reason: "must be finite and positive",
        });
    }
    let (q, g) = care_inputs(a, b, q, r)?;
    let (x, sign_iterations) = sign_solution(a, &g, &q)?;
    let (x, residual, newton_iterations) = newton_kleinman(a, &g, &q, x);
    let (x, k, closed_loop_max_real_part) = accept(a, b, r, x, residual, residual_tol)?;
    Ok(CareSolution {
        x,
        k,
        relative_residual: residual,
        closed_loop_max_real_part,
        sign_iterations,
        newton_iterations,
    })
}

/// The checks of the CARE data; the symmetrized $Q$ and $G = BR^{-1}B^\top$.
fn care_inputs(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), RobotError> {
    let (n, m) = check_care_shapes(a, b, q, r)?;
    if n == 0 || m == 0 {
        return Err(RobotError::DimensionMismatch {
            what: "A, B (must be non-empty)",
            expected: (1, 1),
            got: (n, m),
        });
    }
    if n > MAX_KRONECKER_DIM {
        return Err(RobotError::TooLarge {
            n,
            max: MAX_KRONECKER_DIM,
        });
    }
    for (mat, what) in [(a, "A"), (b, "B"), (q, "Q"), (r, "R")] {
        check_finite(mat, what)?;
    }
    let q = symmetrized(q, "Q")?;
    let q_min = min_symmetric_eigenvalue(&q);
    if q_min < -PSD_TOL * q.norm() {
        return Err(RobotError::NotPositiveDefinite {
            what: "Q",
            kind: "semidefinite",
            min_eigenvalue: q_min,
        });
    }
    let g = gain_weight(b, r)?;

    Ok((q, g))
}

/// Steps 1–2: the stabilizing solution from the matrix sign of the Hamiltonian.
fn sign_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), RobotError> {
    let n = a.nrows();
    // Step 1-2: Hamiltonian and its sign.
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let (w, sign_iterations) = matrix_sign(&h)?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let svd = lhs.svd(true, true);
    let s_max = svd.singular_values.max();
    let s_min = svd.singular_values.min();
    if !(s_max > 0.0) || s_min < SINGULAR_PIVOT_RATIO * s_max {
        return Err(RobotError::Singular {
            what: "stable-subspace system of the Hamiltonian sign",
        });
    }
    let x0 = svd.solve(&rhs, 0.0).map_err(|_| RobotError::Singular {
        what: "stable-subspace system of the Hamiltonian sign",
    })?;
    Ok(((&x0 + x0.transpose()) * 0.5, sign_iterations))
}

/// Step 3: Newton–Kleinman defect correction while it lowers the relative residual; the
/// solution, its residual and the iterations.
fn newton_kleinman(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    mut x: DMatrix<f64>,
) -> (DMatrix<f64>, f64, usize) {
    let mut residual = relative_residual_with_g(a, g, q, &x);
    let mut newton_iterations = 0;
    while newton_iterations < NEWTON_MAX_ITER && residual > NEWTON_STOP_RESIDUAL {
        let ak = a - g * &x;
        let res = care_residual_matrix(a, g, q, &x);
        let delta = match solve_lyapunov(&ak, &res) {
            Ok(d) => d,
            // A singular correction step means X is far from stabilizing; keep the best so far
            // and let the acceptance checks below decide.
            Err(_) => break,
        };
        let candidate = {
            let c = &x + &delta;
            (&c + c.transpose()) * 0.5
        };
        let cand_residual = relative_residual_with_g(a, g, q, &candidate);
        newton_iterations += 1;
        if !(cand_residual < residual) {
            break; // roundoff floor reached
        }
        x = candidate;
        residual = cand_residual;
    }

    (x, residual, newton_iterations)
}

/// Step 5: acceptance of $X$ (residual, symmetry, $X \succeq 0$) and the gain
/// $K = R^{-1}B^\top X$, which must stabilize.
fn accept(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: DMatrix<f64>,
    residual: f64,
    residual_tol: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>, f64), RobotError> {
    // Step 5: acceptance.
    if !(residual <= residual_tol) {
        return Err(RobotError::RiccatiNotConverged {
            residual,
            tolerance: residual_tol,
        });
    }
    let asymmetry = relative_asymmetry(&x);
    if asymmetry > SYMMETRY_TOL {
        return Err(RobotError::NotSymmetric {
            what: "Riccati solution X",
            asymmetry,
        });
    }
    let x_min = min_symmetric_eigenvalue(&x);
    let x_norm = x.clone().symmetric_eigen().eigenvalues.amax();
    if x_min < -PSD_TOL * x_norm.max(f64::MIN_POSITIVE) {
        return Err(RobotError::NotPositiveDefinite {
            what: "Riccati solution X",
            kind: "semidefinite",
            min_eigenvalue: x_min,
        });
    }
    let r_sym = (r + r.transpose()) * 0.5;
    let k = r_sym
        .cholesky()
        .ok_or(RobotError::NotPositiveDefinite {
            what: "R",
            kind: "definite",
            min_eigenvalue: f64::NAN,
        })?
        .solve(&(b.transpose() * &x));
    let closed_loop_max_real_part = spectral_abscissa(&(a - b * &k))?;
    if !(closed_loop_max_real_part < 0.0) {
        return Err(RobotError::NotStabilizing {
            max_real_part: closed_loop_max_real_part,
        });
    }
    Ok((x, k, closed_loop_max_real_part))
}
