//! The Hurwitz test's balancing ([`super::balance`]) and its complex-Schur Lyapunov fallback.

use super::*;

/// The Hurwitz test's balancing is a similarity by powers of two: the diagonal is kept and
/// every product $b_{ij}b_{ji}$ equals $a_{ij}a_{ji}$ exactly (so the spectrum is $A$'s), on
/// matrices whose entries span up to 42 decades, where the balancing does rescale.
#[test]
fn balancing_is_an_exact_diagonal_similarity() {
    let mut g = crate::generators::instances::rng(41);
    for n in [2, 3, 5, 8] {
        // Diagonal −1, the entry (i, j) of size 10^(3(j − i)).
        let a = DMatrix::from_fn(n, n, |i, j| {
            let sign = if (i + 2 * j) % 3 == 0 { -1.0 } else { 1.0 };
            let size = rand::Rng::gen_range(&mut g, 0.5..1.5);
            if i == j {
                -size
            } else {
                sign * size * 10f64.powi(3 * (j as i32 - i as i32))
            }
        });
        let b = balance(&a);
        assert_ne!(a, b, "n = {n}: the balancing should rescale this matrix");
        for i in 0..n {
            assert_eq!(b[(i, i)], a[(i, i)]);
            for j in 0..n {
                assert_eq!(
                    b[(i, j)] * b[(j, i)],
                    a[(i, j)] * a[(j, i)],
                    "n = {n}, ({i}, {j})"
                );
            }
        }
    }
}

/// Osborne's balancing undoes a diagonal similarity: for $A = D^{-1}A_0D$ with $A_0$ a full
/// random matrix (entries of size 1) and $D$ spanning $2^{\pm 50}$, the balanced matrix has
/// every off-diagonal row sum within a factor 4 of its column sum and no entry above
/// $2^{6}\max|A_0|$ (the iteration moves each scale by any power of two per step, not one
/// factor of two: forty sweeps of those could not undo $2^{50}$).
#[test]
fn balancing_reaches_osbornes_balance() {
    let mut g = crate::generators::instances::rng(43);
    for n in [3, 5, 8] {
        let a0 = crate::generators::instances::randn(&mut g, n, n);
        let e: Vec<i32> = (0..n)
            .map(|i| if i % 2 == 0 { 50 } else { -50 } * (i as i32 % 3))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| a0[(i, j)] * 2f64.powi(e[j] - e[i]));
        let b = balance(&a);
        let top = crate::linalg::max_abs(&a0);
        assert!(crate::linalg::max_abs(&b) <= 64.0 * top, "n = {n}: {b}");
        for i in 0..n {
            let c: f64 = (0..n).filter(|&k| k != i).map(|k| b[(k, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&k| k != i).map(|k| b[(i, k)].abs()).sum();
            assert!(r <= 4.0 * c && c <= 4.0 * r, "n = {n}, row {i}: {r} vs {c}");
        }
    }
}

/// The complex-Schur fallback of the Hurwitz certificate solves $A^\top X + XA = -I$: on
/// random stable, non-triangular $A$ (shifted so that the spectral abscissa is at most $-0.1$,
/// $n \le 8$) the residual is a few rounding units of $\|A\|\|X\|$, $X$ is symmetric, and it
/// agrees with the real solution of the Kronecker system
/// $(I \otimes A^\top + A^\top \otimes I)\,\mathrm{vec}\,X = -\mathrm{vec}\,I$ (an independent
/// dense solve).
#[test]
fn the_complex_schur_lyapunov_solve_is_the_solution() {
    let mut g = crate::generators::instances::rng(543);
    for n in [2, 3, 5, 8] {
        let m = crate::generators::instances::randn(&mut g, n, n);
        let shift = crate::linalg::eigenvalues(&m)
            .unwrap()
            .iter()
            .fold(f64::NEG_INFINITY, |s, z| s.max(z.re));
        let a = m - DMatrix::identity(n, n) * (shift + 0.1);
        let x = solve_lyapunov_complex(&a).expect("stable A");
        let res = a.transpose() * &x + &x * &a + DMatrix::identity(n, n);
        let scale = a.norm() * x.norm();
        assert!(
            res.norm() <= 1e-12 * scale,
            "n = {n}: residual {:e}",
            res.norm()
        );
        assert!((&x - x.transpose()).norm() <= 1e-12 * x.norm());
        let id = DMatrix::<f64>::identity(n, n);
        let kron = id.kronecker(&a.transpose()) + a.transpose().kronecker(&id);
        let rhs = DMatrix::from_fn(n * n, 1, |k, _| if k % (n + 1) == 0 { -1.0 } else { 0.0 });
        let vx = kron.lu().solve(&rhs).expect("unique solution");
        let want = DMatrix::from_column_slice(n, n, vx.as_slice());
        assert!(
            approx::relative_eq!(x, want, epsilon = 1e-9 * want.norm(), max_relative = 1e-9),
            "n = {n}"
        );
    }
}

/// The Hurwitz certificate counts $X$ as shown positive definite only when $\lambda_{\min}$ of
/// its unit-diagonal scaling exceeds $n\,$[`LYAPUNOV_PD_RTOL`]: for
/// $X = \begin{bmatrix}1 & \rho\\ \rho & 1\end{bmatrix}$ and $A = -X^{-1}/2$ (Hurwitz, with
/// $A^\top X + XA = -I$ up to rounding), $1 - \rho = 2^{-40} < 2\cdot10^{-12}$ is refused and
/// $1 - \rho = 2^{-30}$ is shown; the same for $X = \begin{bmatrix}4 & \rho\\ \rho &
/// \tfrac14\end{bmatrix}$, whose unit-diagonal scaling is the first $X$ exactly.
#[test]
fn the_certificate_needs_lambda_min_above_n_times_its_tolerance() {
    let case = |gap: f64, d: f64| {
        let rho = 1.0 - gap;
        let x = DMatrix::from_row_slice(2, 2, &[d * d, rho, rho, 1.0 / (d * d)]);
        let a = x.clone().try_inverse().expect("invertible") * -0.5;
        let r = a.transpose() * &x + &x * &a + DMatrix::identity(2, 2);
        assert!(r.norm() < 1e-2 * LYAPUNOV_RESIDUAL_MAX, "gap {gap:e}: {r}");
        lyapunov_certifies(&a, x)
    };
    assert!(2f64.powi(-40) < 2.0 * LYAPUNOV_PD_RTOL && 2f64.powi(-30) > 2.0 * LYAPUNOV_PD_RTOL);
    for d in [1.0, 2.0] {
        assert!(!case(2f64.powi(-40), d), "d = {d}");
        assert!(case(2f64.powi(-30), d), "d = {d}");
    }
}

/// The complex-Schur fallback solves an upper-triangular $A$ by substitution on $A$ itself, so
/// each entry of a stiff solution is exact to rounding: for
/// $A = \begin{bmatrix} a & b \\ 0 & d\end{bmatrix}$, $x_{11} = -1/(2a)$,
/// $x_{12} = -bx_{11}/(a + d)$, $x_{22} = -(1 + 2bx_{12})/(2d)$, with
/// $(a, b, d) = (-10^{-8}, 1, -10^{8})$ (entries of $X$ over 16 decades) and two more.
#[test]
fn a_stiff_triangular_lyapunov_solve_is_exact_entrywise() {
    for (a, b, d) in [(-1e-8, 1.0, -1e8), (-1e-6, 1e3, -1e6), (-2.0, -1e-9, -3e9)] {
        let m = DMatrix::from_row_slice(2, 2, &[a, b, 0.0, d]);
        let x = solve_lyapunov_complex(&m).expect("stable A");
        let x11 = -1.0 / (2.0 * a);
        let x12 = -b * x11 / (a + d);
        let x22 = -(1.0 + 2.0 * b * x12) / (2.0 * d);
        for (got, want) in [
            (x[(0, 0)], x11),
            (x[(0, 1)], x12),
            (x[(1, 0)], x12),
            (x[(1, 1)], x22),
        ] {
            assert!(
                approx::relative_eq!(got, want, epsilon = 0.0, max_relative = 1e-12),
                "({a}, {b}, {d}): {got:e} against {want:e}"
            );
        }
    }
}

/// The Hurwitz certificate counts the a-priori rounding of forming $A^\top X + XA + I$, not only
/// the computed residual. For $A = \begin{bmatrix}-1 & k\\ 0 & -1\end{bmatrix}$ the solution of
/// $A^\top X + XA = -I$ is $X = \begin{bmatrix}1/2 & k/4\\ k/4 & k^2/4 + 1/2\end{bmatrix}$,
/// dyadic for $k = 2^j$, so its residual is formed without rounding and is 0. At $k = 2^{25}$
/// the bound $(n + 3)\varepsilon\,\||A^\top||X| + |X||A| + I\|_F = 1.25$ exceeds
/// [`LYAPUNOV_RESIDUAL_MAX`] and nothing is proved (a fifth of it would be); at $k = 2^{24}$
/// (the bound grows like $k^3$: an eighth of it) and at $k = 2^3$ the certificate holds.
#[test]
fn the_hurwitz_certificate_counts_its_rounding_bound() {
    let case = |k: f64| {
        let a = DMatrix::from_row_slice(2, 2, &[-1.0, k, 0.0, -1.0]);
        let x = DMatrix::from_row_slice(2, 2, &[0.5, k / 4.0, k / 4.0, k * k / 4.0 + 0.5]);
        let r = a.transpose() * &x + &x * &a + DMatrix::identity(2, 2);
        assert!(r.iter().all(|v| v.to_bits() == 0.0_f64.to_bits()), "{r}");
        let bound = (a.abs().transpose() * x.abs() + x.abs() * a.abs() + DMatrix::identity(2, 2))
            .norm()
            * 5.0
            * f64::EPSILON;
        (lyapunov_certifies(&a, x), bound)
    };
    let (proved, bound) = case(2f64.powi(25));
    assert!(!proved && bound > LYAPUNOV_RESIDUAL_MAX && bound / 5.0 < LYAPUNOV_RESIDUAL_MAX);
    let (proved, bound) = case(2f64.powi(24));
    assert!(proved && bound < LYAPUNOV_RESIDUAL_MAX, "{bound}");
    assert!(case(8.0).0);
}

/// The complex-Schur Lyapunov solve has no solution when some $\bar\lambda_i + \lambda_j$ is
/// exactly 0 (here $A$ is triangular with the eigenvalue 0, and with $\pm 1$): `None`, not a
/// matrix of infinities.
#[test]
fn a_zero_divisor_of_the_lyapunov_solve_is_no_solution() {
    for a in [
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -1.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, -1.0]),
    ] {
        assert!(solve_lyapunov_complex(&a).is_none(), "{a}");
    }
}

/// The Hurwitz certificate is proved by either Lyapunov route: $A = \operatorname{diag}(-10^{-300},
/// -1)$ is Hurwitz, and LAPACK's real Schur route proves it ($x_{11} = 1/(2\cdot 10^{-300})$ is
/// finite), while the complex route does not (its complex division squares $|t_{11} + t_{11}|$,
/// which underflows), so the certificate must be their disjunction.
#[test]
fn the_hurwitz_certificate_needs_only_one_lyapunov_route() {
    let a = DMatrix::from_row_slice(2, 2, &[-1e-300, 0.0, 0.0, -1.0]);
    assert!(solve_lyapunov(&a).is_some_and(|x| lyapunov_certifies(&a, x)));
    assert!(!solve_lyapunov_complex(&a).is_some_and(|x| lyapunov_certifies(&a, x)));
    assert!(lyapunov_certificate(&a));
    let sys = StateSpace::new(
        a,
        DMatrix::zeros(2, 1),
        DMatrix::zeros(1, 2),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    assert!(sys.is_hurwitz());
}

/// The Hurwitz certificate of $A$ or of $A^\top$ suffices (same spectrum), and each is needed
/// somewhere: for the lower-triangular
/// $A = \begin{bmatrix} -10^{-12} & 0 \\ 10^3 & -10^6\end{bmatrix}$ only $A$'s own Lyapunov
/// solve certifies, for
/// $\begin{bmatrix} -10^{-300} & 0 \\ 10^{-300} & -1\end{bmatrix}$ only the transpose's
/// (upper-triangular, solved by substitution); both are Hurwitz.
#[test]
fn the_hurwitz_certificate_of_a_or_of_its_transpose_suffices() {
    for (entries, own) in [
        ([-1e-12, 0.0, 1e3, -1e6], true),
        ([-1e-300, 0.0, 1e-300, -1.0], false),
    ] {
        let a = DMatrix::from_row_slice(2, 2, &entries);
        let ab = balance(&a);
        assert_eq!(lyapunov_certificate(&ab), own, "{a}");
        assert_eq!(lyapunov_certificate(&ab.transpose()), !own, "{a}");
        let sys = StateSpace::new(
            a.clone(),
            DMatrix::zeros(2, 1),
            DMatrix::zeros(1, 2),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        assert!(sys.is_hurwitz(), "{a}");
    }
}
