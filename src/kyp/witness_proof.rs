//! A frequency witness of non-dissipativity, proved in floating point.
//!
//! **Statement.** Let $\omega \in \mathbb R$ with $j\omega I - A$ invertible, $v \in \mathbb
//! C^{n_u}$, $x = (j\omega I - A)^{-1}Bv$ and $y = Cx + Dv = G(j\omega)v$. If
//! $$\varphi = y^*Qy + 2\operatorname{Re}(y^*Sv) + v^*Rv \;=\; v^*\Pi(j\omega)v \;<\; 0,$$
//! then no symmetric $P$, definite or not, satisfies the KYP inequality $M(P) \preceq 0$ of Lemma
//! `eqn:QSR_LMI_Lemma`: the system is not dissipative with the supply $(Q, S, R)$. At
//! $\omega = \infty$ the same holds with $x = 0$, $y = Dv$, $\varphi = v^*\hat Rv$.
//!
//! *Proof.* $j\omega x = Ax + Bv$, so $x^*(A^\top P + PA)x + 2\operatorname{Re}(x^*PBv) =
//! 2\operatorname{Re}(x^*P(Ax + Bv)) = 2\operatorname{Re}(j\omega\, x^*Px) = 0$ and
//! $[x; v]^*M(P)[x; v] = -\varphi > 0$. At $\omega = \infty$, $[0; v]^*M(P)[0; v] = -v^*\hat Rv$.
//!
//! **In floating point** ([`prove`]). $\omega$ and $v$ are the floating-point numbers given, so
//! only $x$ and $\varphi$ need bounds. In real form $z = [\operatorname{Re}x; \operatorname{Im}x]$
//! solves $Kz = b$ with $K = \begin{bmatrix}-A & -\omega I\\ \omega I & -A\end{bmatrix}$ and
//! $b = [B\operatorname{Re}v; B\operatorname{Im}v]$ (both exact in the data).
//! 1. An approximate inverse $Y \approx K^{-1}$, the real form of $W \approx (j\omega I - A)^{-1}$
//!    (LAPACK's complex QR, size $n$), and $\tilde z = Yb$, refined twice with
//!    residuals $b - K\tilde z$ accumulated by Dot2 (Ogita, Rump and Oishi, "Accurate sum and
//!    dot product", SIAM J. Sci. Comput. 26, 2005: $|\hat r - r| \le u|r| + \gamma_N^2|B||v| +
//!    \gamma_N^2|K||\tilde z|$ with $N$ the number of products), so that $\tilde z$ is accurate
//!    to about $u$ however ill-conditioned $K$ is.
//! 2. $\theta \ge \|I - YK\|_\infty$ is proved from $\mathrm{fl}(I - YK)$ (formed from $W$ with
//!    products of size $n$, [`inverse_defect`]) and the bound $\gamma_{2n}|Y||K|$ on its rounding. If $\theta \le 1/2$, $K$ is invertible and
//!    $z - \tilde z = (YK)^{-1}Yr$, so $\|z - \tilde z\|_\infty \le 2\|Yr\|_\infty$, with
//!    $\|Yr\|_\infty \le \|\mathrm{fl}(Y\hat r)\|_\infty + \||Y|(\gamma_{2n}|\hat r| + |r - \hat r|)\|_\infty$.
//!    This is the classical verified linear solve (Rump, "Verification methods", Acta Numerica
//!    19, 2010, Sec. 10), needing $\kappa(K)\cdot nu \ll 1$, not $\kappa(K)^2$.
//! 3. $\tilde y = \mathrm{fl}(C\tilde x + Dv)$: $|y - \tilde y| \le |C|\mathbf 1\,\|z - \tilde z\|_\infty
//!    + \gamma_{n + n_u}(|C||\tilde x| + |D||v|)$ componentwise; $d_y$ is its largest entry.
//! 4. $\varphi(y) \le \mathrm{fl}(\varphi(\tilde y)) + \gamma_{N'+3}T + 2d_y\mathbf 1^\top g +
//!    2d_y^2\mathbf 1^\top|Q|\mathbf 1$, where $T$ is $\varphi$ evaluated on absolute values, $g =
//!    |Q||\tilde y| + |S||v|$ (real and imaginary parts stacked) and $N'$ the number of its terms.
//!
//! Every bound is a sum of non-negative terms evaluated in round-to-nearest, whose relative
//! error is at most $\gamma_K \ll 1$; each is doubled, which covers that, and an absolute term
//! covers underflow. The proof needs finite data and no overflow (checked).

use nalgebra::Complex;
use nalgebra::{DMatrix, DVector};

use super::proof::{gamma, U};
use crate::linalg::CMatrix;
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

/// Absolute term covering gradual underflow (each operation loses at most $2^{-1074}$).
const UNDERFLOW: f64 = 1e-290;

/// Refinement steps of the approximate solution (each gains about $\kappa(K)u$ relative).
const REFINEMENTS: usize = 2;

/// A proved upper bound on $v^*\Pi(j\omega)v$ for the exact data when it is negative, else
/// `None` (not proved: the quadratic form may be $\ge 0$, or too close to 0, or $K$ too
/// ill-conditioned for the verified solve). `omega = ∞` evaluates $v^*\hat R v$. `v_re`, `v_im`
/// have length $n_u$; any other length gives `None`.
pub(crate) fn prove(
    sys: &StateSpace,
    supply: &SupplyRate,
    omega: f64,
    v_re: &[f64],
    v_im: &[f64],
) -> Option<f64> {
    let m = sys.n_u();
    let dims_ok = supply.n_u() == m && supply.n_y() == sys.n_y();
    if !dims_ok || v_re.len() != m || v_im.len() != m || omega.is_nan() {
        return None;
    }
    let v = DVector::from_iterator(2 * m, v_re.iter().chain(v_im).copied());
    // At ω = ∞ the state part vanishes: Π(∞) = [D; I]ᵀ[Q S; Sᵀ R][D; I] (a state space has
    // n_x ≥ 1).
    let (z, z_err) = if omega.is_finite() {
        state_response(sys, omega, &v)?
    } else {
        (DVector::zeros(2 * sys.n_x()), 0.0)
    };
    let (y, y_err) = output(sys, &z, z_err, &v);
    let (phi, err) = form_bound(supply, &y, y_err, &v)?;
    // φ(y) ≤ phi + err exactly, so `phi < -err` (an exact comparison) proves φ(y) < 0; the
    // value reported is fl(phi + err) moved up by more than its rounding.
    (phi < -err).then_some((phi + err) * (1.0 - 4.0 * U))
}

/// The approximate inverse $Y$ of $K = \begin{bmatrix}-A & -\omega I\\ \omega I &
/// -A\end{bmatrix}$, the real form of $X = j\omega I - A$: $Y$ is the real form
/// $\begin{bmatrix}W_r & -W_i\\ W_i & W_r\end{bmatrix}$ of $W \approx X^{-1}$ (a complex QR of
/// size $n$, half the flops of a real one of size $2n$), and $W$ itself.
fn approximate_inverse(a: &DMatrix<f64>, omega: f64) -> Option<(DMatrix<f64>, CMatrix)> {
    let n = a.nrows();
    let x = CMatrix::from_fn(n, n, |i, j| {
        Complex::new(-a[(i, j)], if i == j { omega } else { 0.0 })
    });
    let w = crate::linalg::complex_inverse(&x).ok().flatten()?;
    Some((crate::linalg::hermitian_embedding(&w), w))
}

/// $\tilde z$ and a proved bound on $\|z - \tilde z\|_\infty$ (steps 1 and 2).
fn state_response(sys: &StateSpace, omega: f64, v: &DVector<f64>) -> Option<(DVector<f64>, f64)> {
    let (n, m) = (sys.n_x(), sys.n_u());
    // LAPACK's blocked QR (`linalg::complex_inverse`), not nalgebra's unblocked LU.
    let (y, w) = approximate_inverse(sys.a(), omega)?;
    let b = sys.b();
    let rhs = DVector::from_iterator(
        2 * n,
        (b * v.rows(0, m))
            .iter()
            .chain((b * v.rows(m, m)).iter())
            .copied(),
    );
    let mut z = &y * rhs;
    for _ in 0..REFINEMENTS {
        let (r, _) = residual(sys, omega, v, &z);
        z += &y * r;
    }
    if !z.iter().chain(y.iter()).all(|x| x.is_finite()) {
        return None;
    }
    let theta = inverse_defect(sys.a(), omega, &w, &y);
    if !(theta <= 0.5) {
        return None;
    }
    let (r, r_err) = residual(sys, omega, v, &z);
    let y_abs = y.abs();
    let lifted = r.abs() * gamma(2 * n) + r_err;
    let yr = (&y * &r).amax() + (&y_abs * lifted).amax();
    let err = 2.0 * (2.0 * yr);
    err.is_finite().then_some((z, err))
}

/// A proved $\theta \ge \|I - YK\|_\infty$: $\|\mathrm{fl}(I - YK)\|_\infty(1 + u) +
/// \gamma_{2n}\||Y||K|\mathbf 1\|_\infty$, doubled. With $Y$ the real form of $W$,
/// $I - YK$ is the real form of $E = I - WX = I + WA - j\omega W$, whose real-form rows have
/// the absolute sums $\sum_j |\operatorname{Re}E_{ij}| + |\operatorname{Im}E_{ij}|$; each entry
/// of $WX$ is a sum of $n + 1$ products (the zeros of $K$ left out), within the bound
/// $\gamma_{2n}$ of a sum of $2n$ in any order.
fn inverse_defect(a: &DMatrix<f64>, omega: f64, w: &CMatrix, y: &DMatrix<f64>) -> f64 {
    let n = a.nrows();
    let (wr, wi) = (w.map(|z| z.re), w.map(|z| z.im));
    // Re E = I + W_r A + ω W_i, Im E = W_i A − ω W_r.
    let (er, ei) = (&wr * a + &wi * omega, &wi * a - &wr * omega);
    let e_norm = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    let delta = if i == j { 1.0 } else { 0.0 };
                    (delta + er[(i, j)]).abs() + ei[(i, j)].abs()
                })
                .sum::<f64>()
        })
        .fold(0.0_f64, f64::max);
    // Row sums of |K|: Σ_j |a_ij| + |ω|, the same in both halves.
    let a_rows: Vec<f64> = (0..n)
        .map(|i| a.row(i).iter().map(|x| x.abs()).sum::<f64>() + omega.abs())
        .collect();
    let k_rows = DVector::from_iterator(2 * n, a_rows.iter().chain(&a_rows).copied());
    let yk = (y.abs() * k_rows).amax();
    let theta = 2.0 * (e_norm * (1.0 + U) + gamma(2 * n) * yk);
    if theta.is_finite() {
        theta
    } else {
        f64::INFINITY
    }
}

/// $\hat r = b - K\tilde z$ by Dot2, with a componentwise bound on $|r - \hat r|$.
fn residual(
    sys: &StateSpace,
    omega: f64,
    v: &DVector<f64>,
    z: &DVector<f64>,
) -> (DVector<f64>, DVector<f64>) {
    let (a, b) = (sys.a(), sys.b());
    let (n, m) = (sys.n_x(), sys.n_u());
    let terms = m + n + 1;
    let mut r = DVector::zeros(2 * n);
    let mut err = DVector::zeros(2 * n);
    for part in 0..2 {
        let (zo, vo) = (part * n, part * m);
        // Row i of the real part: B vr + A xr + ω xi; of the imaginary part: B vi + A xi − ω xr.
        let (w, zw) = if part == 0 { (omega, n) } else { (-omega, 0) };
        for i in 0..n {
            let products = (0..m)
                .map(|k| (b[(i, k)], v[vo + k]))
                .chain((0..n).map(|k| (a[(i, k)], z[zo + k])))
                .chain(std::iter::once((w, z[zw + i])));
            let (s, abs) = dot2(products);
            r[zo + i] = s;
            err[zo + i] = dot2_error(s, abs, terms);
        }
    }
    (r, err)
}

/// $\sum_k a_kb_k$ by Dot2 (error-free products by FMA, compensated summation), and
/// $\sum_k |\mathrm{fl}(a_kb_k)|$.
pub(crate) fn dot2(products: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let (mut p, mut s, mut abs) = (0.0_f64, 0.0_f64, 0.0_f64);
    for (a, b) in products {
        let h = a * b;
        let lo = a.mul_add(b, -h);
        let t = p + h;
        let bb = t - p;
        let q = (p - (t - bb)) + (h - bb);
        p = t;
        s += q + lo;
        abs += h.abs();
    }
    (p + s, abs)
}

/// Bound on $|\hat s - s|$ for a Dot2 result $\hat s$ of `terms` products whose absolute
/// values sum to `abs`: $u|s| + \gamma_N^2\sum|a_kb_k|$ with $|s| \le |\hat s| + $ error, and
/// $\sum|a_kb_k| \le (1 + \gamma_N)$`abs`, all doubled.
pub(crate) fn dot2_error(s: f64, abs: f64, terms: usize) -> f64 {
    let g = gamma(terms + 1);
    2.0 * (2.0 * U * s.abs() + 2.0 * g * g * abs) + (terms as f64 + 1.0) * UNDERFLOW
}

/// $\tilde y = [\operatorname{Re}y; \operatorname{Im}y]$ and $d_y$ (step 3).
fn output(sys: &StateSpace, z: &DVector<f64>, z_err: f64, v: &DVector<f64>) -> (DVector<f64>, f64) {
    let (c, d) = (sys.c(), sys.d());
    let (n, m, p) = (sys.n_x(), sys.n_u(), sys.n_y());
    let mut y = DVector::zeros(2 * p);
    let mut err = 0.0_f64;
    let g = gamma(n + m + 1);
    for part in 0..2 {
        let (x, vv) = (z.rows(part * n, n), v.rows(part * m, m));
        let val = c * x + d * vv;
        let size = c.abs() * x.abs() + d.abs() * vv.abs();
        for i in 0..p {
            y[part * p + i] = val[i];
            let c_row: f64 = c.row(i).iter().map(|x| x.abs()).sum();
            err = err.max(c_row * z_err + g * size[i]);
        }
    }
    (y, 2.0 * err + UNDERFLOW)
}

/// $\mathrm{fl}(\varphi(\tilde y))$ and a bound $e$ with $\varphi(y) \le \mathrm{fl}(\varphi(\tilde y))
/// + e$ for every $y$ within $d_y$ of $\tilde y$ (step 4); `None` on overflow.
fn form_bound(
    supply: &SupplyRate,
    y: &DVector<f64>,
    dy: f64,
    v: &DVector<f64>,
) -> Option<(f64, f64)> {
    let (q, s, r) = (supply.q(), supply.s(), supply.r());
    let (p, m) = (q.nrows(), r.nrows());
    let (mut phi, mut abs, mut grad) = (0.0_f64, 0.0_f64, 0.0_f64);
    for part in 0..2 {
        let (yy, vv) = (y.rows(part * p, p), v.rows(part * m, m));
        for i in 0..p {
            for j in 0..p {
                phi += yy[i] * q[(i, j)] * yy[j];
                abs += (yy[i] * q[(i, j)] * yy[j]).abs();
                grad += (q[(i, j)] * yy[j]).abs();
            }
            for j in 0..m {
                phi += 2.0 * yy[i] * s[(i, j)] * vv[j];
                abs += (2.0 * yy[i] * s[(i, j)] * vv[j]).abs();
                grad += (s[(i, j)] * vv[j]).abs();
            }
        }
        for i in 0..m {
            for j in 0..m {
                phi += vv[i] * r[(i, j)] * vv[j];
                abs += (vv[i] * r[(i, j)] * vv[j]).abs();
            }
        }
    }
    let q_sum: f64 = q.iter().map(|x| x.abs()).sum();
    let terms = 2 * (p * p + p * m + m * m);
    let err = 2.0 * (gamma(terms + 3) * abs + 2.0 * dy * grad + 2.0 * dy * dy * q_sum) + UNDERFLOW;
    (phi.is_finite() && err.is_finite()).then_some((phi, err))
}

/// [`prove`] for a complex direction.
pub(crate) fn prove_direction(
    sys: &StateSpace,
    supply: &SupplyRate,
    omega: f64,
    v: &[Complex<f64>],
) -> Option<f64> {
    let re: Vec<f64> = v.iter().map(|z| z.re).collect();
    let im: Vec<f64> = v.iter().map(|z| z.im).collect();
    prove(sys, supply, omega, &re, &im)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{dmatrix, dvector};

    /// At $\omega = \infty$ only $D$ counts: for $D = 1$ and the supply $(1, 0, -2)$,
    /// $\Pi(\infty) = 1 - 2 = -1$ is proved negative for $v = 1$, and for $D = 2$
    /// ($\Pi(\infty) = 2$) it is not.
    #[test]
    fn a_witness_at_infinity_is_proved_from_d() {
        let supply = SupplyRate::new(dmatrix![1.0], dmatrix![0.0], dmatrix![-2.0]).unwrap();
        let lag = |d: f64| {
            StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![d]).unwrap()
        };
        let v = prove(&lag(1.0), &supply, f64::INFINITY, &[1.0], &[0.0]).expect("proved");
        assert!(v < 0.0 && v > -1.0 - 1e-12, "{v}");
        assert!(prove(&lag(2.0), &supply, f64::INFINITY, &[1.0], &[0.0]).is_none());
    }

    /// Step 2's residual is $Bv - (j\omega I - A)\tilde x$ in real form (real parts, then
    /// imaginary), exact here since every product and sum is dyadic, and each row's bound is
    /// [`dot2_error`] over its $N = n_u + n + 1$ products: for $n = 2$, $n_u = 1$, $\omega = 3$,
    /// $N = 4$, with $\sum_k|a_kb_k|$ summed by hand.
    #[test]
    fn the_residual_is_the_stated_formula() {
        let (a, b) = (dmatrix![-1.0, 2.0; 0.5, -4.0], dmatrix![1.0; -2.0]);
        let sys = StateSpace::new(a.clone(), b.clone(), dmatrix![1.0, 0.0], dmatrix![0.0]).unwrap();
        let (omega, v) = (3.0, dvector![0.5, -0.25]);
        let z = dvector![1.0, -0.5, 0.25, 2.0];
        let (r, err) = residual(&sys, omega, &v, &z);
        let x = |i: usize| Complex::new(z[i], z[2 + i]);
        let vc = Complex::new(v[0], v[1]);
        for i in 0..2 {
            let ax: Complex<f64> = (0..2).map(|k| x(k) * a[(i, k)]).sum();
            let want = vc * b[(i, 0)] + ax - Complex::new(0.0, omega) * x(i);
            assert_relative_eq!(r[i], want.re, epsilon = 0.0);
            assert_relative_eq!(r[2 + i], want.im, epsilon = 0.0);
            let mass = |part: usize| {
                (b[(i, 0)] * v[part]).abs()
                    + (0..2)
                        .map(|k| (a[(i, k)] * z[2 * part + k]).abs())
                        .sum::<f64>()
                    + (omega * z[2 * (1 - part) + i]).abs()
            };
            for part in 0..2 {
                let want = dot2_error(r[2 * part + i], mass(part), 4);
                assert_relative_eq!(err[2 * part + i], want, epsilon = 0.0);
            }
        }
    }

    /// The bound on $\|I - YK\|_\infty$ is the stated formula $2(\|\mathrm{fl}(I - YK)\|_\infty
    /// (1 + u) + \gamma_{2n}\||Y||K|\mathbf 1\|_\infty)$, on data where $I - YK$ is exact:
    /// $A = 1$, $\omega = 1$ ($X = j - 1$) and $W = -(1 - 2^{-10})(1 + j)/2$ give
    /// $I - WX = 2^{-10}$, $|Y|$ with row sums $1 - 2^{-10}$ and $|K|$ with row sums 2.
    #[test]
    fn the_inverse_defect_is_the_stated_formula() {
        let a = dmatrix![1.0];
        let h = -0.5 + 2f64.powi(-11);
        let w = CMatrix::from_element(1, 1, Complex::new(h, h));
        let y = dmatrix![h, -h; h, h];
        let want = 2.0 * (2f64.powi(-10) * (1.0 + U) + gamma(2) * 2.0 * (1.0 - 2f64.powi(-10)));
        assert_relative_eq!(
            inverse_defect(&a, 1.0, &w, &y),
            want,
            epsilon = 0.0,
            max_relative = 1e-15
        );
    }

    /// The structured defect (products with $A$ of size $n$) bounds the defect of the dense
    /// real form: on random $A$ of sizes 1 to 12, $\omega$ from $10^{-3}$ to $10^3$ and the
    /// computed $W$, it is at least $\|I - YK\|_\infty$ evaluated densely (with $K$ the real
    /// form $\begin{bmatrix}-A & -\omega I\\ \omega I & -A\end{bmatrix}$), and within a factor
    /// $2(1 + 10^{-6})$ of the dense formula's own value.
    #[test]
    fn the_structured_defect_bounds_the_dense_one() {
        let mut g = crate::generators::instances::rng(41);
        for n in 1..=12 {
            for omega in [1e-3, 0.7, 1e3] {
                let a = crate::generators::instances::randn(&mut g, n, n);
                let (y, w) = approximate_inverse(&a, omega).expect("invertible");
                let mut k = DMatrix::zeros(2 * n, 2 * n);
                k.view_mut((0, 0), (n, n)).copy_from(&(-&a));
                k.view_mut((n, n), (n, n)).copy_from(&(-&a));
                for i in 0..n {
                    k[(i, n + i)] = -omega;
                    k[(n + i, i)] = omega;
                }
                let e = DMatrix::identity(2 * n, 2 * n) - &y * &k;
                let dense = (0..2 * n)
                    .map(|i| e.row(i).iter().map(|x| x.abs()).sum::<f64>())
                    .fold(0.0_f64, f64::max);
                let yk = (y.abs() * k.abs() * DVector::from_element(2 * n, 1.0)).amax();
                let dense_formula = 2.0 * (dense * (1.0 + U) + gamma(2 * n) * yk);
                let theta = inverse_defect(&a, omega, &w, &y);
                assert!(
                    theta >= dense,
                    "n = {n}, ω = {omega}: {theta:e} < {dense:e}"
                );
                assert!(
                    theta <= dense_formula * 2.0 * (1.0 + 1e-6)
                        && dense_formula <= theta * 2.0 * (1.0 + 1e-6),
                    "n = {n}, ω = {omega}: {theta:e} vs {dense_formula:e}"
                );
            }
        }
    }

    /// The Dot2 bound is the stated formula $2(2u|\hat s| + 2\gamma_{N+1}^2\,\text{abs}) +
    /// (N + 1)\tau$, so it is positive even when every product is zero (the underflow term).
    #[test]
    fn the_dot2_bound_is_the_stated_formula() {
        let g = gamma(4);
        let want = 2.0 * (2.0 * U * 1.5 + 2.0 * g * g * 6.0) + 4.0 * UNDERFLOW;
        assert_relative_eq!(
            dot2_error(-1.5, 6.0, 3),
            want,
            epsilon = 0.0,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            dot2_error(0.0, 0.0, 3),
            4.0 * UNDERFLOW,
            epsilon = 0.0,
            max_relative = 1e-15
        );
    }

    /// Step 3's bound is the stated formula: $d_y = 2\max_i(\sum_k|C_{ik}|\,e_z +
    /// \gamma_{n+n_u+1}(|C||\tilde x| + |D||v|)_i) + \tau$, over the real and imaginary parts,
    /// with $\tilde y = C\tilde x + Dv$ in each part.
    #[test]
    fn the_output_bound_is_the_stated_formula() {
        let sys =
            StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![2.0], dmatrix![3.0]).unwrap();
        let (z, v) = (dvector![0.5, 0.25], dvector![1.0, -1.0]);
        let g = gamma(3);
        for z_err in [0.0, 1e-10] {
            let (y, dy) = output(&sys, &z, z_err, &v);
            assert_relative_eq!(y[0], 4.0);
            assert_relative_eq!(y[1], -2.5);
            // Real part: |C||x_r| + |D||v_r| = 1 + 3; imaginary: 0.5 + 3.
            let want = 2.0 * (2.0 * z_err + g * 4.0) + UNDERFLOW;
            assert_relative_eq!(dy, want, max_relative = 1e-14);
        }
    }

    /// Step 4's bound is the stated formula: $\varphi(\tilde y)$ and $e = 2(\gamma_{N'+3}T +
    /// 2d_y\mathbf 1^\top g + 2d_y^2\mathbf 1^\top|Q|\mathbf 1) + \tau$, on a hand-computed case
    /// ($Q = 2$, $S = 1/2$, $R = -3$, $\tilde y = 1 + 2j$, $v = 1 + j/2$: $\varphi = 8.25$,
    /// $T = 15.75$, $\mathbf 1^\top g = 6.75$, $N' = 6$).
    #[test]
    fn the_form_bound_is_the_stated_formula() {
        let supply = SupplyRate::new(dmatrix![2.0], dmatrix![0.5], dmatrix![-3.0]).unwrap();
        let (y, v, dy) = (dvector![1.0, 2.0], dvector![1.0, 0.5], 1e-3);
        let (phi, err) = form_bound(&supply, &y, dy, &v).unwrap();
        assert_relative_eq!(phi, 8.25, max_relative = 1e-15);
        let want = 2.0 * (gamma(9) * 15.75 + 2.0 * dy * 6.75 + 2.0 * dy * dy * 2.0) + UNDERFLOW;
        assert_relative_eq!(err, want, max_relative = 1e-14);
    }

    /// The product count of step 4 for $p = 2$ outputs and $m = 3$ inputs:
    /// $N' = 2(p^2 + pm + m^2) = 38$, each of the $N'$ terms' magnitudes summed into $T$ (at
    /// $d_y = 0$ the bound is $2\gamma_{N'+3}T + \tau$).
    #[test]
    fn the_form_bound_counts_every_product_of_a_mimo_supply() {
        let (p, m) = (2, 3);
        let q = DMatrix::from_fn(p, p, |i, j| 1.0 + (i + j) as f64);
        let sm = DMatrix::from_fn(p, m, |i, j| 0.5 - (i * m + j) as f64 * 0.25);
        let r = DMatrix::from_fn(m, m, |i, j| if i == j { -2.0 } else { 0.125 });
        let supply = SupplyRate::new(q.clone(), sm.clone(), r.clone()).unwrap();
        let y = DVector::from_fn(2 * p, |i, _| 0.5 + i as f64);
        let v = DVector::from_fn(2 * m, |i, _| 1.0 - 0.375 * i as f64);
        let (_, err) = form_bound(&supply, &y, 0.0, &v).unwrap();
        let mut t = 0.0;
        for part in 0..2 {
            let (yy, vv) = (y.rows(part * p, p), v.rows(part * m, m));
            t += (0..p)
                .flat_map(|i| (0..p).map(move |j| (i, j)))
                .map(|(i, j)| (yy[i] * q[(i, j)] * yy[j]).abs())
                .sum::<f64>();
            t += (0..p)
                .flat_map(|i| (0..m).map(move |j| (i, j)))
                .map(|(i, j)| (2.0 * yy[i] * sm[(i, j)] * vv[j]).abs())
                .sum::<f64>();
            t += (0..m)
                .flat_map(|i| (0..m).map(move |j| (i, j)))
                .map(|(i, j)| (vv[i] * r[(i, j)] * vv[j]).abs())
                .sum::<f64>();
        }
        assert_relative_eq!(
            err,
            2.0 * gamma(38 + 3) * t + UNDERFLOW,
            max_relative = 1e-13
        );
    }
}
