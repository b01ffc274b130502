//! The rigorous acceptance ([`super`]) against references computed here: matrices with exactly
//! known spectra (a Hadamard congruence of a dyadic diagonal, no rounding anywhere), the
//! error-free expansion of $M(P)$ ([`crate::kyp::exact`]), storages built with a margin, and
//! the singular case built with $PB = \hat S$ holding for the real-number $P$.

use nalgebra::DMatrix;

use super::*;
use crate::generators::instances;

/// $\tfrac12$ times the Sylvester–Hadamard matrix of order 4: orthogonal, symmetric, entries
/// $\pm\tfrac12$, so $H\Lambda H$ of a dyadic $\Lambda$ is formed without rounding.
fn hadamard4() -> DMatrix<f64> {
    let s = [
        1.0, 1.0, 1.0, 1.0, 1.0, -1.0, 1.0, -1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0,
    ];
    DMatrix::from_row_slice(4, 4, &s) * 0.5
}

/// $X = H\,\mathrm{diag}(\lambda)\,H$, exact in floating point for dyadic $\lambda$ with few
/// significant bits (each entry is $\tfrac14\sum_k \pm\lambda_k$): its spectrum is exactly
/// `lams`.
fn exact_spectrum(lams: [f64; 4]) -> DMatrix<f64> {
    let h = hadamard4();
    let x = &h * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&lams)) * &h;
    // Exactness check of the construction: H X H gives the diagonal back without rounding.
    let back = &h * &x * &h;
    for i in 0..4 {
        for j in 0..4 {
            let want = if i == j { lams[i] } else { 0.0 };
            assert_eq!(back[(i, j)], want, "the construction rounded");
        }
    }
    x
}

/// The spectra of the tests: definite, near-singular (dyadic gaps down to $2^{-40}$),
/// exactly singular and indefinite, each at the scales $2^{-600}$, $1$, $2^{600}$.
fn spectra() -> Vec<[f64; 4]> {
    let base = [
        [0.5, 1.0, 2.0, 3.0],
        [2f64.powi(-40), 1.0, 1.5, 2.0],
        [2f64.powi(-20), 0.25, 4.0, 8.0],
        [0.0, 1.0, 2.0, 3.0],
        [-2f64.powi(-30), 1.0, 1.0, 2.0],
        [-0.75, 0.5, 1.0, 3.0],
    ];
    let mut out = Vec::new();
    for k in [-600, 0, 600] {
        for l in base {
            out.push(l.map(|v| v * 2f64.powi(k)));
        }
    }
    out
}

/// Stated looseness of a proved lower bound on $\lambda_{\min}$ of a $d \times d$ matrix: a
/// few times the Cholesky rounding term $\gamma_{d+1}\operatorname{tr}|X|$ plus the
/// relative shift $10^{-12}|\lambda|$ and $10^{-15}d\max|x_{ij}|$ that place the factorization.
fn looseness(x: &DMatrix<f64>, lam: f64) -> f64 {
    let d = x.nrows();
    let tr: f64 = (0..d).map(|i| x[(i, i)].abs()).sum();
    8.0 * gamma(d + 1) * (tr + d as f64 * lam.abs())
        + 2e-12 * lam.abs()
        + 2e-15 * d as f64 * crate::linalg::max_abs(x)
}

/// For $\|X - \tilde X\|_2 \le e$ the bound is $\le \lambda_{\min}(\tilde X) - e$ (attained by
/// $X = \tilde X - e\,vv^\top$) and within [`looseness`] of it, on exactly known spectra.
#[test]
fn lower_bound_is_sound_and_tight_on_exact_spectra() {
    for lams in spectra() {
        let x = exact_spectrum(lams);
        let lam = lams.iter().copied().fold(f64::INFINITY, f64::min);
        let top = lams.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        for err in [0.0, top * 2f64.powi(-24), top * 0.25] {
            let low = lambda_min_lower_bound(&x, err).expect("finite data");
            let worst = lam - err;
            assert!(low <= worst, "{lams:?}, e = {err:e}: {low:e} > {worst:e}");
            let gap = worst - low;
            assert!(
                gap <= looseness(&x, lam) + 1e-12 * err,
                "{lams:?}, e = {err:e}: bound {low:e} is {gap:e} below λ_min − e"
            );
        }
    }
}

/// The same on $X$ with tiny entries ($2^{-1000}$ and subnormal $2^{-1060}$ scales): a singular
/// or indefinite $X$ is never proved definite, and the bound is within a few times the stated
/// absolute underflow term $\tau_d = (d + 2)^3 10^{-290}$ of $\lambda_{\min}$.
#[test]
fn lower_bound_is_sound_near_underflow() {
    let tau = 216e-290;
    for k in [-1000, -1060] {
        for lams in [
            [0.0, 1.0, 1.0, 2.0],
            [-1.0, 1.0, 2.0, 3.0],
            [1.0, 1.0, 2.0, 2.0],
        ] {
            let lams = lams.map(|v| v * 2f64.powi(k));
            let x = exact_spectrum(lams);
            let low = lambda_min_lower_bound(&x, 0.0).expect("finite");
            assert!(low <= lams[0], "{lams:?}: {low:e}");
            assert!(low >= lams[0] - 8.0 * tau, "{lams:?}: {low:e}");
        }
    }
}

/// At sizes 1 and 2 the allowance is there too: for $X = \operatorname{diag}(1, 2)_{1..d}\cdot
/// 2^{-1000}$ the bound exists and lies at least $\tau_d = (d + 2)^3 10^{-290}$ (27 and 64 times
/// $10^{-290}$) and at most $8\tau_d$ below $\lambda_{\min} = 2^{-1000}$.
#[test]
fn the_underflow_allowance_holds_at_small_sizes() {
    let lam = 2f64.powi(-1000);
    for d in [1usize, 2] {
        let tau = ((d + 2) as f64).powi(3) * 1e-290;
        let x = DMatrix::from_fn(d, d, |i, j| if i == j { (i + 1) as f64 * lam } else { 0.0 });
        let low = lambda_min_lower_bound(&x, 0.0).expect("finite");
        assert!(
            low <= lam - tau && low >= lam - 8.0 * tau,
            "d = {d}: {low:e}"
        );
    }
}

/// A diagonal congruence $X = DX_0D$ ($D$ powers of two over 18 decades, exact) of an exactly
/// known $X_0$: the entrywise bound (equilibrated) is at most the Rayleigh quotient of
/// $D^{-1}w$ for the eigenvector $w$ of $\lambda_{\min}(X_0)$ and at most $\min_i x_{ii}$,
/// and, for definite $X_0$ with unit-order diagonal, at least $\lambda_{\min}(X_0)\min_i d_i^2/4$.
#[test]
fn entrywise_bound_is_scale_invariant_and_sound() {
    let h = hadamard4();
    let d: Vec<f64> = [-30, -8, 5, 30].iter().map(|&k| 2f64.powi(k)).collect();
    for lams in [
        [0.5, 1.0, 2.0, 3.0],
        [0.25, 0.5, 1.0, 1.5],
        [-0.5, 1.0, 2.0, 3.0],
        [0.0, 1.0, 1.0, 2.0],
    ] {
        let x0 = exact_spectrum(lams);
        let x = DMatrix::from_fn(4, 4, |i, j| x0[(i, j)] * d[i] * d[j]);
        let w = h.column(0).into_owned();
        // Rayleigh quotient of v = D⁻¹w: vᵀXv = wᵀX₀w = λ₀|w|² (w is X₀'s first eigenvector).
        let v2: f64 = (0..4).map(|i| (w[i] / d[i]).powi(2)).sum();
        let rayleigh = lams[0] * w.norm_squared() / v2;
        let diag_min = (0..4).map(|i| x[(i, i)]).fold(f64::INFINITY, f64::min);
        let low = lambda_min_lower_bound_entrywise(&x, &DMatrix::zeros(4, 4)).expect("finite");
        assert!(
            low <= rayleigh && low <= diag_min,
            "{lams:?}: {low:e} vs {rayleigh:e}"
        );
        if lams[0] > 0.0 {
            let dmin2 = d.iter().fold(f64::INFINITY, |a, v| a.min(v * v));
            assert!(
                low >= lams[0] * dmin2 / 4.0,
                "{lams:?}: {low:e} not proved definite"
            );
        }
        // An entrywise radius of |X| ⋅ 2⁻¹⁰ on a definite X₀ with λ_min ≥ 1/4 > 4·2⁻¹⁰·‖|X₀|‖:
        // the radius, scaled with X, still leaves a proof; a radius of |X| does not.
        let e = x.abs() * 2f64.powi(-10);
        let low_e = lambda_min_lower_bound_entrywise(&x, &e).expect("finite");
        assert!(low_e <= low, "{lams:?}: a radius raised the bound");
        if lams[0] >= 0.25 {
            assert!(low_e > 0.0, "{lams:?}: radius 2⁻¹⁰|X| refused");
        }
        let big = lambda_min_lower_bound_entrywise(&x, &x.abs()).expect("finite");
        assert!(
            big <= 0.0,
            "{lams:?}: X − |X| has a zero row sum direction, {big:e}"
        );
    }
}

/// The entrywise bound is the module's formula: with the exact equilibration $D$ of the
/// diagonal, $L' = $ `lambda_min_lower_bound`$(DXD, \|DED\|_\infty)$ gives
/// $L'(1 - 2u)/\max_i d_i^2$ when $L' \ge 0$ and $L'(1 + 2u)/\min_i d_i^2$ otherwise, and the
/// better of that and the plain bound is returned. The cases take each branch: a definite
/// matrix over 36 decades (the plain bound cannot prove it), and an indefinite one with
/// subnormal entries, where the plain bound's absolute rounding terms dominate.
#[test]
fn the_entrywise_bound_is_the_stated_formula() {
    let d: Vec<f64> = [-60, -8, 5, 60].iter().map(|&k| 2f64.powi(k)).collect();
    let tiny: Vec<f64> = [-530, -528, -525, -520]
        .iter()
        .map(|&k| 2f64.powi(k))
        .collect();
    for (lams, scale) in [([0.5, 1.0, 2.0, 3.0], &d), ([-0.5, 1.0, 2.0, 3.0], &tiny)] {
        let x0 = exact_spectrum(lams);
        let x = DMatrix::from_fn(4, 4, |i, j| x0[(i, j)] * scale[i] * scale[j]);
        let e = x.abs() * 2f64.powi(-40);
        let s: Vec<f64> = (0..4).map(|i| equilibrating_power(x[(i, i)])).collect();
        let xs = DMatrix::from_fn(4, 4, |i, j| x[(i, j)] * s[i] * s[j]);
        let es = DMatrix::from_fn(4, 4, |i, j| e[(i, j)] * s[i] * s[j]);
        let low = lambda_min_lower_bound(&xs, row_sum_norm(&es)).expect("equilibrated");
        let (smin, smax) = s.iter().fold((f64::INFINITY, 0.0_f64), |(a, b), v| {
            (a.min(v * v), b.max(v * v))
        });
        let scaled = if low >= 0.0 {
            low / smax * (1.0 - 2.0 * U)
        } else {
            low / smin * (1.0 + 2.0 * U)
        };
        let plain = lambda_min_lower_bound(&x, row_sum_norm(&e));
        if lams[0] > 0.0 {
            assert!(
                scaled > 0.0 && plain.map_or(true, |p| p <= 0.0),
                "{scaled:e} {plain:?}"
            );
        } else {
            assert!(
                scaled < 0.0 && plain.map_or(true, |p| p < scaled),
                "{scaled:e} {plain:?}"
            );
        }
        let expected = plain.map_or(scaled, |p| p.max(scaled));
        let got = lambda_min_lower_bound_entrywise(&x, &e).expect("finite");
        approx::assert_ulps_eq!(got, expected, epsilon = 0.0, max_ulps = 0);
    }
}

/// Exactly singular $X = \begin{bmatrix}1 & 1\\1 & 1\end{bmatrix}$ scaled by $2^{\pm k}$ up to
/// the overflow and underflow of the equilibration: never proved definite, by either path.
#[test]
fn entrywise_bound_refuses_singular_matrices_at_extreme_scales() {
    for k in [-1070, -1040, -1000, -520, 0, 520, 1000, 1020] {
        let s = 2f64.powi(k);
        let x = DMatrix::from_row_slice(2, 2, &[s, s, s, s]);
        let low = lambda_min_lower_bound_entrywise(&x, &DMatrix::zeros(2, 2)).expect("finite");
        assert!(low <= 0.0, "2^{k}: {low:e}");
        let x = DMatrix::from_row_slice(2, 2, &[s, 0.0, 0.0, 4.0 * s]);
        let low = lambda_min_lower_bound_entrywise(&x, &DMatrix::zeros(2, 2)).expect("finite");
        assert!(low <= s, "2^{k}: {low:e} above λ_min = {s:e}");
        if k > -1000 {
            assert!(low >= 0.5 * s, "2^{k}: {low:e} far below λ_min = {s:e}");
        }
    }
}

/// The magnitude matrix $|M|$ of the module statement, computed here from the absolute values:
/// $\begin{bmatrix}|P||A| + |A|^\top|P| + |C|^\top|Q||C| & |P||B| + |C|^\top|S| + |C|^\top|Q||D| \\
/// \cdot & |D|^\top|Q||D| + |D|^\top|S| + |S|^\top|D| + |R|\end{bmatrix}$, symmetrized.
fn magnitude(sys: &StateSpace, supply: &SupplyRate, p: &DMatrix<f64>) -> DMatrix<f64> {
    let (a, b, c, d) = (sys.a().abs(), sys.b().abs(), sys.c().abs(), sys.d().abs());
    let (q, s, r) = (supply.q().abs(), supply.s().abs(), supply.r().abs());
    let p = p.abs();
    let m11 = &p * &a + a.transpose() * &p + c.transpose() * &q * &c;
    let m12 = &p * &b + c.transpose() * &s + c.transpose() * &q * &d;
    let m22 = d.transpose() * &q * &d + d.transpose() * &s + s.transpose() * &d + r;
    let m = crate::linalg::block2(&m11, &m12, &m12.transpose(), &m22);
    (&m + m.transpose()) * 0.5
}

/// Systems, supplies and storages of the formation tests: random data with a heavy
/// cancellation in $PA + A^\top P$ (the storage of the construction, where $M_{11} = -2X$).
fn formation_cases() -> Vec<(StateSpace, SupplyRate, DMatrix<f64>)> {
    let mut out = Vec::new();
    for seed in 0..6u64 {
        let mut rng = instances::rng(4000 + seed);
        let (n, ny, nu) = (
            3 + seed as usize % 4,
            1 + seed as usize % 2,
            1 + seed as usize % 3,
        );
        let q = -instances::spd(&mut rng, ny, 0.5);
        let s = instances::randn(&mut rng, ny, nu);
        let (sys, p, supply) = instances::dissipative(&mut rng, n, &q, &s, 0.05);
        out.push((sys, supply, crate::linalg::symmetrize(&p)));
    }
    out
}

/// $|\mathrm{fl}(M(P)) - M(P)| \le E$ entrywise against the error-free expansion, with $E$ the
/// stated a-priori bound: $(2\gamma_K + 2u)|M| + u|\mathrm{fl}(M)| \le E \le (2\gamma_K + 3u)|M|$
/// ($K = n + 2n_y + n_u + 10$; $u|\mathrm{fl}(M)|$ the symmetrization, $2u|M|$ for $\mathrm{fl}(|M|)$),
/// `error` the largest row sum of $E$ (so $\ge \|E\|_2$), `magnitude` the largest entry of $|M|$.
#[test]
fn formation_bound_contains_the_exact_matrix_and_is_the_stated_one() {
    for (sys, supply, p) in formation_cases() {
        let eval = kyp_with_error(&sys, &supply, &p);
        let (exact, exact_err) =
            crate::kyp::exact::kyp_exact(&sys, &supply, &p).expect("small, safe");
        let mag = magnitude(&sys, &supply, &p);
        let k = sys.n_x() + 2 * sys.n_y() + sys.n_u() + 10;
        let dim = exact.nrows();
        let n = sys.n_x();
        for i in 0..dim {
            for j in 0..dim {
                let diff = (eval.m[(i, j)] - exact[(i, j)]).abs();
                let e = eval.error_entries[(i, j)];
                assert!(
                    diff <= e + exact_err[(i, j)],
                    "({i}, {j}): {diff:e} > {e:e}"
                );
                let lo = ((2.0 * gamma(k) + 2.0 * U) * mag[(i, j)] + U * eval.m[(i, j)].abs())
                    * (1.0 - 1e-12);
                let hi = (2.0 * gamma(k) + 3.0 * U) * mag[(i, j)] * (1.0 + 1e-12);
                assert!(
                    lo <= e && e <= hi,
                    "({i}, {j}): {e:e} outside [{lo:e}, {hi:e}]"
                );
                if i < n && j < n {
                    assert_eq!(eval.m11[(i, j)], eval.m[(i, j)], "M₁₁ is the (1,1) block");
                }
            }
        }
        let rows: Vec<f64> = (0..dim).map(|i| eval.error_entries.row(i).sum()).collect();
        let top = rows.iter().copied().fold(0.0_f64, f64::max);
        let norm = crate::linalg::lambda_max(&eval.error_entries);
        assert!(
            eval.error >= top && eval.error >= norm,
            "{} < {top:e}",
            eval.error
        );
        assert!(eval.error <= top * (1.0 + 4.0 * (dim as f64 + 2.0) * U));
        let mag_top = crate::linalg::max_abs(&mag);
        assert!(
            (eval.magnitude - mag_top).abs() <= 1e-12 * mag_top,
            "{}",
            eval.magnitude
        );
    }
}

/// A storage built with a margin ($M(P) \preceq -\text{margin}$, $P \succ 0$) is proved exactly:
/// `prove_storage` returns it with $\eta = 0$, a lower bound $0 < \ell \le \lambda_{\min}(P)$
/// and an upper bound $\lambda_{\max}(M(P)) \le b \le 0$; $-P$ is never proved.
#[test]
fn constructed_storages_are_proved() {
    for (sys, supply, p) in formation_cases() {
        let cert = crate::kyp::prove_storage(&sys, &supply, &p).expect("margin storage proved");
        let lam_p = crate::linalg::lambda_min(&p);
        let lam_m = crate::linalg::lambda_max(&crate::kyp::kyp_matrix(&sys, &supply, &p));
        assert_eq!(cert.eta, 0.0);
        assert!(cert.p_lower_bound > 0.0 && cert.p_lower_bound <= lam_p * (1.0 + 1e-12));
        assert!(cert.lmi_upper_bound <= 0.0);
        assert!(
            cert.lmi_upper_bound >= lam_m - 1e-9 * lam_m.abs(),
            "{}",
            cert.lmi_upper_bound
        );
        assert!(crate::kyp::prove_storage(&sys, &supply, &(-&p)).is_none());
    }
}

#[path = "proof_singular_tests.rs"]
mod singular;

/// The constants of the module statement as stated: $u = 2^{-53}$, and the bound of a completed
/// factorization $(e + \tfrac{\gamma}{1-\gamma}\sum_i|y_{ii}| + 2u\max_i|y_{ii}|)(1 + 2(d+4)u)$
/// plus the underflow term $(d+2)^3\cdot 10^{-290}$, $\gamma = \gamma_{d+1}$, written out here
/// independently. (A smaller bound is unsound; a larger one only loses completeness, which no
/// acceptance test can see.)
#[test]
fn the_cholesky_bound_is_the_stated_formula() {
    assert_eq!(U, 2f64.powi(-53));
    let u = 2f64.powi(-53);
    let cases: [(Vec<f64>, f64); 2] = [
        (vec![3.0, -1.5, 0.25], 0.0),
        (vec![1e-3, 2.0, 7.0, 4.5, 1.0], 1e-9),
    ];
    for (diag, err) in cases {
        let d = diag.len();
        let y = DMatrix::from_fn(d, d, |i, j| if i == j { diag[i] } else { 0.1 });
        let k = (d + 1) as f64 * u;
        let g = k / (1.0 - k);
        let sum: f64 = diag.iter().map(|v| v.abs()).sum();
        let top = diag.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let want = (err + g / (1.0 - g) * sum + 2.0 * u * top) * (1.0 + 2.0 * (d as f64 + 4.0) * u)
            + (d as f64 + 2.0).powi(3) * 1e-290;
        let got = cholesky_error_bound(&y, err);
        assert!(
            // A few rounding units: the inflation factor's own terms are of order (d + 4)u.
            approx::relative_eq!(got, want, epsilon = 0.0, max_relative = 4.0 * f64::EPSILON),
            "d = {d}: {got:e} against {want:e}"
        );
    }
}

/// $\gamma_k = ku/(1 - ku)$ (Higham's constant): $\gamma_k(1 - ku) = ku$ to rounding, and
/// $\gamma_k > ku$, the strict excess that makes it a bound on $k$ roundings.
#[test]
fn gamma_is_ku_over_one_minus_ku() {
    for k in [16_usize, 1000, 1 << 20, 1 << 40] {
        let ku = k as f64 * U;
        let g = gamma(k);
        assert!(g > ku, "γ_{k} = {g:e} ≤ ku");
        approx::assert_relative_eq!(g * (1.0 - ku), ku, epsilon = 0.0, max_relative = 4.0 * U);
    }
}

/// Only rows that are zero in both the exactly evaluated $M$ and its error bound are set aside
/// by [`lmi_upper_bound_exact`]: the exact $M = \operatorname{diag}(-1, 1)$ with no error has
/// $\lambda_{\max} = 1$, and a row that is zero in $M$ but carries an error $10^{-3}$ allows
/// $\lambda_{\max} = 10^{-3}$; neither bound may be $\le 0$ (setting such a row aside would
/// prove $M \preceq 0$ for a matrix that is not).
#[test]
fn a_row_is_set_aside_only_when_it_is_zero_in_m_and_in_the_error() {
    let m = nalgebra::dmatrix![-1.0, 0.0; 0.0, 1.0];
    let b = lmi_upper_bound_exact(&m, &DMatrix::zeros(2, 2)).expect("a bound");
    assert!(b >= 1.0 - 1e-12, "{b:e}");
    let m = nalgebra::dmatrix![-1.0, 0.0; 0.0, 0.0];
    let mut err = DMatrix::zeros(2, 2);
    err[(1, 1)] = 1e-3;
    let b = lmi_upper_bound_exact(&m, &err).expect("a bound");
    assert!(b >= 1e-3 * (1.0 - 1e-12), "{b:e}");
    let m = nalgebra::dmatrix![-1.0, 0.0; 0.0, 0.0];
    let b = lmi_upper_bound_exact(&m, &DMatrix::zeros(2, 2)).expect("a bound");
    assert!(
        b.abs() <= 1e-300,
        "an exact zero row is an exact zero eigenvalue: {b:e}"
    );
}

/// [`a_priori_hopeless`] reads the Rayleigh quotients of the Schur complement of the input
/// block: for $-M = \begin{bmatrix} \delta I + ww^\top/r & w \\ w^\top & r\end{bmatrix}$ (Schur
/// complement $\delta I$, here $n = 3$) with the a-priori error $10^{-6}$ in every entry, a
/// margin $\delta = 10^{-8}$ is below the error's row sums (hopeless) and $\delta = 10^{-2}$ above
/// them; a matrix without a definite input block ($r \le 0$) is never called hopeless, nor one
/// whose equilibrated quotients clear the error though its unscaled ones do not.
#[test]
fn the_a_priori_bound_is_hopeless_only_below_its_error() {
    let w = nalgebra::dvector![0.7, -1.3, 2.1];
    let minus_m = |delta: f64, r: f64| {
        let mut x = DMatrix::zeros(4, 4);
        let top = DMatrix::identity(3, 3) * delta + &w * w.transpose() / r.abs().max(1e-300);
        x.view_mut((0, 0), (3, 3)).copy_from(&top);
        x.view_mut((0, 3), (3, 1)).copy_from(&w);
        x.view_mut((3, 0), (1, 3)).copy_from(&w.transpose());
        x[(3, 3)] = r;
        x
    };
    let err = DMatrix::from_element(4, 4, 1e-6);
    assert!(a_priori_hopeless(&(-minus_m(1e-8, 2.0)), &err, 3));
    assert!(!a_priori_hopeless(&(-minus_m(1e-2, 2.0)), &err, 3));
    assert!(!a_priori_hopeless(&(-minus_m(1e-8, -2.0)), &err, 3));
    assert!(!a_priori_hopeless(&(-minus_m(1e-8, 2.0)), &err, 0));
    // Badly scaled states: the unscaled quotient of the first (10⁻¹⁰) is below the error, the
    // equilibrated ones are not, and it takes both to be hopeless.
    let dsc = DMatrix::from_diagonal(&nalgebra::dvector![1e-4, 1.0, 1.0, 1.0]);
    let (x, e) = (&dsc * minus_m(1e-2, 2.0) * &dsc, &dsc * &err * &dsc);
    assert!(!a_priori_hopeless(&(-x), &e, 3));
    // The same with the first state scaled up (10⁴): its error row dominates unscaled, and the
    // equilibration scales the error as it scales the matrix, D E D, so again not hopeless.
    let dsc = DMatrix::from_diagonal(&nalgebra::dvector![1e4, 1.0, 1.0, 1.0]);
    let (x, e) = (&dsc * minus_m(1e-2, 2.0) * &dsc, &dsc * &err * &dsc);
    assert!(!a_priori_hopeless(&(-x), &e, 3));
    // Where it is hopeless the a-priori bound indeed proves nothing, and where it is not, it does.
    let proves = |delta: f64| {
        entrywise_bound_and_estimate(&minus_m(delta, 2.0), &err)
            .0
            .is_some_and(|b| b > 0.0)
    };
    assert!(!proves(1e-8) && proves(1e-2));
}

/// Gershgorin's bound is the stated formula, $\min_i (x_{ii} - \sum_{j \ne i}|x_{ij}|)$, exactly
/// on a small example, and never above $\lambda_{\min}$ on the exact spectra of
/// [`exact_spectrum`] (where the bound is far from tight, but on the safe side).
#[test]
fn gershgorin_bounds_lambda_min_from_below() {
    let x = DMatrix::from_row_slice(3, 3, &[3.0, -1.0, 0.5, -1.0, 2.0, 0.0, 0.5, 0.0, -4.0]);
    // Compared exactly: sums of a few dyadic numbers have no rounding.
    assert_eq!(gershgorin_lower_bound(&x), -4.5);
    let y = DMatrix::from_row_slice(2, 2, &[3.0, -1.0, -1.0, 2.0]);
    assert_eq!(gershgorin_lower_bound(&y), 1.0);
    for lams in [
        [1.0, 2.0, 0.5, 4.0],
        [-3.0, 0.25, 8.0, 1.0],
        [2.0, 2.0, 2.0, 2.0],
    ] {
        let min = lams.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            gershgorin_lower_bound(&exact_spectrum(lams)) <= min,
            "{lams:?}"
        );
    }
}

/// The factorization test is the proof, not the estimate: `shifted_bound` handed an
/// estimate of $\lambda_{\min}$ far too high ($10$ for $\operatorname{diag}(1, 2)$) backs its
/// shift off until the Cholesky factorization of $X - cI$ completes, so the bound it returns is
/// still at most $\lambda_{\min} = 1$; with the right estimate it is within $10^{-11}$ of 1 (the
/// first shift lies $10^{-12}|\hat\lambda|$ plus a few rounding bounds below the estimate).
#[test]
fn a_wrong_estimate_does_not_move_the_proved_bound_above_the_eigenvalue() {
    let x = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 2.0]));
    let low = shifted_bound(&x, 0.0, 10.0).expect("a shift completes");
    assert!(low <= 1.0, "{low}");
    let tight = shifted_bound(&x, 0.0, 1.0).expect("a shift completes");
    assert!(tight <= 1.0 && tight > 1.0 - 1e-11, "{tight}");
}

/// `cholesky_completes` is true exactly for the matrices whose plain Cholesky factorization
/// runs with positive, finite pivots: a positive definite one; not a semidefinite one (a
/// zero pivot), an indefinite one, one with a NaN, nor one whose off-diagonal quotient
/// overflows (a pivot of $10^{-300}$ under an entry $10^{300}$).
#[test]
fn the_cholesky_test_completes_only_with_positive_finite_pivots() {
    let m = |r: &[f64]| DMatrix::from_row_slice(2, 2, r);
    assert!(cholesky_completes(&m(&[4.0, 1.0, 1.0, 3.0])));
    for bad in [
        m(&[1.0, 1.0, 1.0, 1.0]),
        m(&[1.0, 2.0, 2.0, 1.0]),
        m(&[1.0, f64::NAN, f64::NAN, 1.0]),
        m(&[1e-300, 1e300, 1e300, 1.0]),
        m(&[-1.0, 0.0, 0.0, 1.0]),
    ] {
        assert!(!cholesky_completes(&bad), "{bad}");
    }
}
