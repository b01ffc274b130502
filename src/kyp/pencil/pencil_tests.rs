//! Unit tests of the even pencil: QZ, balancing, crossings, test frequencies, samples.

use super::*;
use nalgebra::dmatrix;

fn sorted_eigs(mm: &DMatrix<f64>, nn: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let mut e: Vec<(f64, f64)> = qz(mm, nn)
        .expect("QZ")
        .into_iter()
        .filter(|&(_, _, b)| b.abs() > 1e-12)
        .map(|(ar, ai, b)| (ar / b, ai / b))
        .collect();
    e.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    e
}

/// `crossings_of` keeps exactly the eigenvalues $(\alpha_r + j\alpha_i)/\beta$ within the
/// stated distance of the closed upper imaginary half-axis, as $\omega = \alpha_i/\beta$, sorted;
/// it marks as near-double those off the axis by more than [`PENCIL_DOUBLE_RTOL`] and those
/// closer than [`NEAR_CROSSING_RTOL`] to a neighbour.
#[test]
fn crossings_are_the_eigenvalues_on_the_upper_imaginary_axis() {
    let norm = 10.0;
    let eig = [
        (0.0, 6.0, 3.0),         // 2j (β ≠ 1)
        (3.0 + 1e-12, 5.0, 1.0), // 3 + 5j: off the axis, though α_r is near an integer
        (4.0, 4.0, 2.0),         // 2 + 2j
        (0.0, -7.0, 1.0),        // −7j: lower half-axis
        (1e-8, 9.0, 1.0),        // within 1e-6 relative, beyond 1e-10: near-double
        (0.0, 4.0 + 4e-6, 1.0),  // 4 + 4e-6 beside 4: near each other
        (0.0, 4.0, 1.0),
        (0.0, 30.0, 1.0),   // 30j, alone
        (5e-10, 1e-3, 1.0), // within the floor 1e-10·norm of 1e-3j: near-double
        (0.0, 0.0, 1.0),    // exactly 0: on the axis
        (1e-4, 1e4, 1e4),   // 1e-8 + j (β ≫ 1): near-double
    ];
    let c = crossings_of(eig.into_iter(), norm);
    let got: Vec<(f64, bool)> = c.iter().map(|c| (c.omega, c.near_double)).collect();
    let want = vec![
        (0.0, false),
        (1e-3, true),
        (1.0, true),
        (2.0, false),
        (4.0, true),
        (4.0 + 4e-6, true),
        (9.0, true),
        (30.0, false),
    ];
    assert_eq!(got, want);
    // Neighbours exactly NEAR_CROSSING_RTOL·ω apart count as near. Built exactly: a gap d
    // on the grid 2⁻⁵³, ω₂ ≈ d/RTOL with fl(RTOL·ω₂) = d, and ω₁ = ω₂ − d (exact on it).
    let ulp = f64::EPSILON / 2.0;
    let pair = (0..64)
        .flat_map(|j| {
            let d = ((NEAR_CROSSING_RTOL / ulp).round() + j as f64) * ulp;
            (-32..32).map(move |k| {
                let w2 = d / NEAR_CROSSING_RTOL + k as f64 * f64::EPSILON;
                (w2 - d, w2)
            })
        })
        .find(|&(w1, w2)| w2 - w1 == NEAR_CROSSING_RTOL * w2)
        .expect("an exact pair");
    let c = crossings_of([(0.0, pair.0, 1.0), (0.0, pair.1, 1.0)].into_iter(), norm);
    assert!(c.iter().all(|c| c.near_double), "{pair:?}: {c:?}");
}

#[test]
fn balancing_keeps_the_eigenvalues() {
    let a = dmatrix![-1.0, 1e4; 0.0, -2.0];
    let b = dmatrix![1e-3; 1.0];
    let c = dmatrix![1.0, 1e-2];
    let sys = StateSpace::new(a, b, c, dmatrix![0.5]).expect("system");
    let (qh, sh, rh) = lmi::hats(&sys, &dmatrix![-1.0], &dmatrix![0.0], &dmatrix![2.0]);
    let (mm, nn) = even_pencil(sys.a(), sys.b(), &qh, &sh, &rh);
    let mut bal = mm.clone();
    balance(&mut bal, 4);
    let (e1, e2) = (sorted_eigs(&mm, &nn), sorted_eigs(&bal, &nn));
    assert_eq!(e1.len(), e2.len());
    for (x, y) in e1.iter().zip(&e2) {
        let size = x.0.hypot(x.1).max(1.0);
        assert!(
            (x.0 - y.0).abs() + (x.1 - y.1).abs() <= 1e-8 * size,
            "{e1:?} vs {e2:?}"
        );
    }
    // The balanced matrix is better scaled.
    assert!(max_abs(&bal) <= max_abs(&mm));
}

/// The balancing reaches its fixed point on ill-scaled pencils: a state similarity by
/// $2^{\pm 30}$ and inputs of size $2^{30}$, as is, with every entry of the data scaled by
/// $2^{-40}$ (slow poles: entries far below 1), and with $R = 2^{60}I$ (a $u$ block far
/// above the rest, which only the $u$ scaling can bring down). After it, on the $x$,
/// $\lambda$ indices every off-diagonal row sum is within a factor 4 of its column sum (a
/// larger ratio would still be improved by more than 5 %), the $u$ rows and columns are
/// within a factor 2 of the size of the leading block, and the scaling is a similarity
/// there ($L_iR_i = 1$, so $L\mathcal NR = \mathcal N$): every $m_{ij}m_{ji}$ of the leading
/// block is unchanged.
#[test]
fn balancing_reaches_its_fixed_point() {
    let tiny = 2f64.powi(-60);
    for (scale, r_size, b_size) in [
        (1.0, 1.0, 1.0),
        (2f64.powi(-40), 1.0, 1.0),
        (1.0, 2f64.powi(60), 1.0),
        (1.0, tiny, tiny),
    ] {
        let mut g = crate::generators::instances::rng(47);
        let (n, m) = (4, 2);
        let t: Vec<f64> = (0..n)
            .map(|i| 2f64.powi(30 * (i as i32 % 3) - 30))
            .collect();
        let a0 = crate::generators::instances::randn(&mut g, n, n) - DMatrix::identity(n, n) * 3.0;
        let a = DMatrix::from_fn(n, n, |i, j| a0[(i, j)] * t[j] / t[i] * scale);
        let b = DMatrix::from_fn(n, m, |i, j| {
            (1.0 + (i + j) as f64) / t[i] * 2f64.powi(30) * scale * b_size
        });
        let c = DMatrix::from_fn(1, n, |_, j| t[j] * scale);
        let sys = StateSpace::new(a, b, c, DMatrix::zeros(1, m)).expect("system");
        let q = dmatrix![-1.0];
        let r = DMatrix::identity(m, m) * r_size;
        let (qh, sh, rh) = lmi::hats(&sys, &q, &DMatrix::zeros(1, m), &r);
        let (mm, _) = even_pencil(sys.a(), sys.b(), &qh, &sh, &rh);
        let mut bal = mm.clone();
        let n2 = 2 * n;
        balance(&mut bal, n2);
        let dim = n2 + m;
        for i in 0..n2 {
            let col: f64 = (0..dim)
                .filter(|&k| k != i)
                .map(|k| bal[(k, i)].abs())
                .sum();
            let row: f64 = (0..dim)
                .filter(|&k| k != i)
                .map(|k| bal[(i, k)].abs())
                .sum();
            assert!(
                row <= 4.0 * col && col <= 4.0 * row,
                "{scale:e}, {r_size:e}: index {i}: row {row:e}, column {col:e}"
            );
            for j in 0..n2 {
                assert_eq!(bal[(i, j)] * bal[(j, i)], mm[(i, j)] * mm[(j, i)]);
            }
        }
        let lead = max_abs(&bal.view((0, 0), (n2, n2)).into_owned());
        for k in n2..dim {
            let r = bal.row(k).iter().fold(0.0_f64, |x, v| x.max(v.abs()));
            let c = bal.column(k).iter().fold(0.0_f64, |x, v| x.max(v.abs()));
            assert!(
                r <= 2.0 * lead && r >= 0.5 * lead,
                "{scale:e}, {r_size:e}: u row {k}: {r:e} vs {lead:e}"
            );
            assert!(
                c <= 2.0 * lead && c >= 0.5 * lead,
                "{scale:e}, {r_size:e}: u column {k}: {c:e} vs {lead:e}"
            );
        }
    }
}

/// With a vanishing leading block (no $x$, $\lambda$ entries to measure against) the $u$
/// rows and columns are measured against the largest entry: when the $x$, $\lambda$ row and
/// column sums are already equal and each $u$ row and column holds an entry of that size,
/// nothing is scaled.
#[test]
fn balancing_without_a_leading_block_measures_against_the_largest_entry() {
    let mm = dmatrix![0.0, 0.0, 2.0; 0.0, 0.0, 3.0; 2.0, 3.0, 4.0];
    let mut bal = mm.clone();
    balance(&mut bal, 2);
    assert_eq!(bal, mm);
}

/// Osborne's step on an $x$, $\lambda$ index is taken only when it lowers that index's
/// off-diagonal column and row sums $c + r$ by at least 5 %: with index 0 at $r/c = 2.2$ the
/// nearest power of two to $\sqrt{r/c}$ is $f = 2$, and $2c + r/2 = 3.1c$ is above
/// $0.95(c + r) = 3.04c$, so the pencil is left as it is (the other two indices, coupled by
/// entries of 10, are balanced within a factor $\sqrt 2$); at $r/c = 4$
/// ($2c + r/2 = 4c < 4.75c$) index 0 is scaled by 2, which balances it.
#[test]
fn an_osborne_step_needs_a_five_percent_gain() {
    let pencil = |a: f64| dmatrix![0.0, 0.0, a; 0.0, 0.0, 10.0; 1.0, 10.0, 0.0];
    let mm = pencil(2.2);
    let mut bal = mm.clone();
    balance(&mut bal, 3);
    assert_eq!(bal, mm);
    let mut bal = pencil(4.0);
    balance(&mut bal, 3);
    assert_eq!(bal, dmatrix![0.0, 0.0, 2.0; 0.0, 0.0, 10.0; 2.0, 10.0, 0.0]);
}

/// The $u$ rows and columns are scaled, separately, by the power of two nearest to
/// $t/r$ exactly when their largest entry $r$ is outside $[t/2, 2t]$, $t$ the size of the
/// leading block: inside it they are left as they are, however far from $t$ (pencils
/// whose $x$, $\lambda$ sums are already balanced, at $t = 4$ and $t = 1/4$), and outside
/// it one step brings them to $t$.
#[test]
fn u_rows_and_columns_move_only_from_outside_a_factor_two() {
    let pencil = |t: f64, row: [f64; 2], col: [f64; 2]| dmatrix![0.0, t, col[0]; t, 0.0, col[1]; row[0], row[1], 0.0];
    for (t, row, col) in [
        (4.0, [7.0, 1.0], [2.4, 1.0]),
        (4.0, [2.4, 1.0], [7.0, 1.0]),
        (0.25, [0.14, 0.1], [0.45, 0.1]),
        (0.25, [0.45, 0.1], [0.14, 0.1]),
    ] {
        let mm = pencil(t, row, col);
        let mut bal = mm.clone();
        balance(&mut bal, 2);
        assert_eq!(bal, mm, "t = {t}, row {row:?}, column {col:?}");
    }
    let mut bal = pencil(1.0, [16.0, 1.0], [16.0, 1.0]);
    balance(&mut bal, 2);
    assert_eq!(bal, pencil(1.0, [1.0, 1.0 / 16.0], [1.0, 1.0 / 16.0]));
}

/// A sample's sizes are the formulas stated on [`Sample`] and in [`sample`]:
/// `magnitude` $= \|Q\|g^2 + 2\|S\|g + \|R\|$, `scale` $= s(1 + g)^2$ ($s$ the supply's
/// scale), `g_rounding` $= 16(n + 2)\cdot 2\epsilon(\|Q\|g + \|S\|)\,g_{\rm terms}$, with
/// $g = \|G(j\omega)\|_{\max}$, $g_{\rm terms}$ the size of the terms $G$ is summed from,
/// and max-entry norms; the eigenvalue is $\lambda_{\min}(\Pi(j\omega))$ with its unit
/// eigenvector.
#[test]
fn sample_sizes_are_the_stated_formulas() {
    let sys = StateSpace::new(
        dmatrix![-1.0, 2.0, 0.0; 0.0, -3.0, 1.0; 0.5, 0.0, -2.0],
        dmatrix![1.0, 0.0; 0.3, 2.0; 0.0, 1.5],
        dmatrix![1.0, 0.5, 0.0; 0.0, 2.0, 1.0],
        dmatrix![0.1, 0.0; 0.2, 0.3],
    )
    .expect("system");
    let (q, s, r) = (
        dmatrix![-3.0, 0.5; 0.5, -1.0],
        dmatrix![0.7, -0.2; 0.1, 0.4],
        dmatrix![2.0, 0.3; 0.3, 1.0],
    );
    let ev = Evaluator::new(&sys);
    let (omega, supply_scale) = (0.8, 5.0);
    let got = sample(&ev, &q, &s, &r, supply_scale, omega)
        .expect("no failure")
        .expect("not a pole");
    let (g, g_terms) = ev.response_with_size(omega).expect("not a pole");
    let gn = g.iter().fold(0.0_f64, |a, z| a.max(z.norm()));
    assert!(
        gn > 1.2 && g_terms > gn,
        "a fixture with g ≠ 1: {gn}, {g_terms}"
    );
    let (mq, ms, mr) = (3.0, 0.7, 2.0);
    let eq = |x: f64, y: f64| {
        approx::relative_eq!(x, y, epsilon = 0.0, max_relative = 8.0 * f64::EPSILON)
    };
    assert!(
        eq(got.magnitude, mq * gn * gn + 2.0 * ms * gn + mr),
        "{got:?}"
    );
    assert!(eq(got.scale, supply_scale * (1.0 + gn).powi(2)), "{got:?}");
    let rounding = crate::tolerance::G_ROUNDING_ALLOWANCE
        * 5.0
        * 2.0
        * f64::EPSILON
        * (mq * gn + ms)
        * g_terms;
    assert!(
        eq(got.g_rounding, rounding),
        "{} vs {rounding}",
        got.g_rounding
    );
    let pi = popov::popov_from_g(&g, &q, &s, &r);
    let lam = crate::linalg::hermitian_min_eig(&pi).0;
    assert!(
        eq(got.eigenvalue, lam) && got.omega.to_bits() == omega.to_bits(),
        "{got:?}"
    );
}

#[test]
fn test_frequencies_from_crossings() {
    let c = [
        Crossing {
            omega: 1.0,
            near_double: false,
        },
        Crossing {
            omega: 4.0,
            near_double: true,
        },
    ];
    let w = frequencies_from_crossings(&c);
    for x in [
        0.0,
        0.5,
        1.0,
        2.0,
        4.0 * (1.0 - NEAR_CROSSING_RTOL),
        4.0,
        4.0 * (1.0 + NEAR_CROSSING_RTOL),
        8.0,
        f64::INFINITY,
    ] {
        assert!(w.contains(&x), "{x} missing from {w:?}");
    }
    assert!(w.windows(2).all(|p| p[0] < p[1]));
    assert_eq!(frequencies_from_crossings(&[]), vec![0.0, f64::INFINITY]);
    // Between consecutive crossings, one of them at ω = 0, the sign of Π is tested at a
    // frequency strictly inside: the arithmetic midpoint when the geometric one is 0.
    let at = |omega: f64| Crossing {
        omega,
        near_double: false,
    };
    let c = [at(0.0), at(3.0), at(12.0)];
    let w = frequencies_from_crossings(&c);
    for p in c.windows(2) {
        let (lo, hi) = (p[0].omega, p[1].omega);
        assert!(w.iter().any(|&x| lo < x && x < hi), "({lo}, {hi}): {w:?}");
    }
    assert!(w.contains(&1.5) && w.contains(&6.0), "{w:?}");
    // A lone crossing at ω = 0 still leaves a test frequency beyond it.
    let w = frequencies_from_crossings(&[at(0.0)]);
    assert_eq!(w, vec![0.0, 1.0, f64::INFINITY]);
}

#[test]
fn first_order_lag_l2_crossing() {
    // |1/(jω + 1)|² = γ² at ω = √(1/γ² − 1).
    let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0])
        .expect("system");
    let gamma: f64 = 0.5;
    let (qh, sh, rh) = lmi::hats(
        &sys,
        &dmatrix![-1.0],
        &dmatrix![0.0],
        &dmatrix![gamma * gamma],
    );
    let c = popov_crossings(&sys, &qh, &sh, &rh).expect("crossings");
    assert_eq!(c.len(), 1, "{c:?}");
    assert!((c[0] - 3f64.sqrt()).abs() < 1e-12, "{c:?}");
}
