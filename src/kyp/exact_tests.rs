//! The accumulators of [`super`] on sums whose exact value is known by construction, and the
//! decisions of exact symmetry / exact equality against data built to satisfy them.

use nalgebra::DMatrix;

use super::*;

const U: f64 = f64::EPSILON / 2.0;

/// Sums $\sum_i a_ib_i$ with an exactly known value $h + \ell$ ($h$, $\ell$ floats, $|\ell| \ll |h|$):
/// heavy cancellation and tails below the last bit of $h$, at the scales $1$, $2^{-600}$, $2^{600}$.
fn sums() -> Vec<(Vec<(f64, f64)>, f64, f64)> {
    let t = |k: i32| 2f64.powi(k);
    let base: Vec<(Vec<(f64, f64)>, f64, f64)> = vec![
        // 3 + 1 + 2⁻⁶⁰ − 3·2⁻⁷⁰ = 4 + (2⁻⁶⁰ − 3·2⁻⁷⁰).
        (
            vec![(3.0, 1.0), (1.0, 1.0), (t(-30), t(-30)), (-3.0, t(-70))],
            4.0,
            t(-60) - 3.0 * t(-70),
        ),
        // (1 + 2⁻³⁰)² − 1 − 2⁻²⁹ = 2⁻⁶⁰.
        (
            vec![(1.0 + t(-30), 1.0 + t(-30)), (-1.0, 1.0), (-t(-29), 1.0)],
            t(-60),
            0.0,
        ),
        // 1e16·3 − 3e16 + 0.5·1e-3 + 1·2⁻⁸⁰: the products 3e16 cancel exactly.
        (
            vec![(1e16, 3.0), (-3e16, 1.0), (1.0, t(-80)), (0.5, 0.5)],
            0.25,
            t(-80),
        ),
    ];
    let mut out = Vec::new();
    for k in [0, -600, 600] {
        for (terms, h, l) in &base {
            let s = t(k);
            out.push((
                terms.iter().map(|&(a, b)| (a * s, b)).collect(),
                h * s,
                l * s,
            ));
        }
    }
    out
}

fn check<A: Accumulator>(name: &str, stated: impl Fn(&A, f64, f64, usize) -> (f64, f64)) {
    for (terms, h, l) in sums() {
        let mut acc = A::default();
        for &(a, b) in &terms {
            acc.add_product(a, b);
        }
        let (v, e) = acc.result();
        // |v − (h + ℓ)| evaluated without rounding: v − h is exact (Sterbenz) when v ≈ h.
        let dist = ((v - h) - l).abs();
        assert!(
            dist <= e,
            "{name} {terms:?}: |{v:e} − exact| = {dist:e} > {e:e}"
        );
        let mass: f64 = terms.iter().map(|(a, b)| (a * b).abs()).sum();
        let (lo, hi) = stated(&acc, v, mass, 2 * terms.len());
        assert!(
            lo <= e && e <= hi,
            "{name} {terms:?}: bound {e:e} outside [{lo:e}, {hi:e}]"
        );
    }
}

/// Both accumulators contain the exact sum, with the stated bounds: the expansion's
/// $\gamma_k\sum|t_i|$ over its $k$ terms (at most $2\gamma_{2K}$ of the products' mass), Dot2's
/// $u|\mathrm{res}| + \gamma_K^2\sum|a_ib_i|$ (within a factor 2).
#[test]
fn accumulators_contain_the_exact_sum_with_the_stated_bounds() {
    check::<Expansion>("expansion", |acc, _v, mass, k2| {
        let k = acc.0.len() as f64;
        let tmass: f64 = acc.0.iter().map(|v| v.abs()).sum();
        let g = |k: f64| k * U / (1.0 - k * U);
        (
            g(k) * tmass,
            2.0 * g(k2 as f64) * mass * (1.0 + 1e-12) + f64::MIN_POSITIVE * 2.0,
        )
    });
    check::<Dot2>("dot2", |acc, v, mass, _| {
        let g = |k: f64| k * U / (1.0 - k * U);
        let k = acc.terms as f64;
        let stated = U * v.abs() + g(k).powi(2) * mass;
        (stated, 2.0 * stated + f64::MIN_POSITIVE * 2.0)
    });
}

/// Sums of subnormal products are exact: the bound is non-negative and the value is the sum.
#[test]
fn subnormal_sums_are_exact() {
    let t = |k: i32| 2f64.powi(k);
    let terms = [(t(-1000), t(-70)), (t(-1000), t(-73)), (-t(-1000), t(-72))];
    let exact = t(-1070) + t(-1073) - t(-1072);
    let mut e = Expansion::default();
    let mut d = Dot2::default();
    for (a, b) in terms {
        Accumulator::add_product(&mut e, a, b);
        Accumulator::add_product(&mut d, a, b);
    }
    for (v, err) in [e.result(), d.result()] {
        assert!(
            err >= 0.0 && (v - exact).abs() <= err,
            "{v:e} ± {err:e} vs {exact:e}"
        );
    }
}

/// $B^\top C^\top S$ is decided exactly up to [`MAX_TERMS`] accumulated products per entry
/// ($4np$) and declined (`None`) beyond.
#[test]
fn symmetry_test_is_decided_up_to_its_size_limit() {
    let p = 100;
    for (n, want) in [
        (MAX_TERMS / (4 * p), true),
        (MAX_TERMS / (4 * p) + 1, false),
    ] {
        let b = DMatrix::from_fn(n, 1, |i, _| 1.0 + i as f64);
        let c = DMatrix::from_fn(p, n, |k, i| ((k + i) % 7) as f64 - 3.0);
        let s = DMatrix::from_fn(p, 1, |k, _| 0.5 + k as f64);
        let got = btcts_is_symmetric(&b, &c, &s);
        assert_eq!(got.is_some(), want, "n = {n}, p = {p}: {got:?}");
        if want {
            assert_eq!(got, Some(true), "one input: BᵀCᵀS is 1 × 1");
        }
    }
}

/// $C = WB^\top$ with $W$ symmetric and $S = \tfrac12 I$ ($B^\top C^\top S = \tfrac12 B^\top W B$): exactly
/// symmetric in exact arithmetic of the stored floats only when $C$ is formed without rounding
/// (dyadic data); one ulp changed anywhere in $C$, $B$ or $S$ breaks it.
#[test]
fn symmetry_is_decided_exactly() {
    let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.5, -2.0, 0.25, 3.0, -1.5]);
    let w = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.0, 1.0, -1.0, 0.5, 0.0, 0.5, 4.0]);
    // C = (WB)ᵀ (2 × 3) exactly (dyadic): BᵀCᵀS = ½BᵀWB.
    let c2 = (&w * &b).transpose();
    let s2 = DMatrix::identity(2, 2) * 0.5;
    assert_eq!(btcts_is_symmetric(&b, &c2, &s2), Some(true));
    let bump = |x: f64| f64::from_bits(x.to_bits() + 1);
    for (i, j) in [(0, 1), (1, 2), (1, 0)] {
        assert!(c2[(i, j)] != 0.0, "a bump of 0 leaves the safe range");
        let mut cc = c2.clone();
        cc[(i, j)] = bump(cc[(i, j)]);
        assert_eq!(
            btcts_is_symmetric(&b, &cc, &s2),
            Some(false),
            "C({i}, {j}) + 1 ulp"
        );
    }
    let mut ss = s2.clone();
    ss[(1, 1)] = bump(0.5);
    assert_eq!(
        btcts_is_symmetric(&b, &c2, &ss),
        Some(false),
        "S(1, 1) + 1 ulp"
    );
    // S must be p × m: a wrong row or column count alone is declined.
    for (r, c) in [(2, 3), (3, 2), (1, 2), (2, 1)] {
        let bad = DMatrix::from_element(r, c, 0.5);
        assert_eq!(
            btcts_is_symmetric(&b, &c2, &bad),
            None,
            "S of shape {r} × {c}"
        );
    }
    let mut big = b.clone();
    big[(0, 0)] = 1e100;
    assert_eq!(
        btcts_is_symmetric(&big, &c2, &s2),
        None,
        "outside the safe range"
    );
    let mut tiny = c2.clone();
    tiny[(0, 0)] = 1e-100;
    assert_eq!(
        btcts_is_symmetric(&b, &tiny, &s2),
        None,
        "outside the safe range"
    );
}

/// $C^\top S - PB = 0$ exactly for dyadic $P$, $B$ and $C = (PB S^{-1})^\top$ ($S = \tfrac12 I$):
/// `Some(true)`; one ulp off in $P$: `Some(false)`; any one of the four matrices outside the
/// safe range: `None`. More outputs than states is decided too: $n = 1$, $q = 3$,
/// $C^\top S = 2\cdot\tfrac12 + 0 + 2\cdot\tfrac12 = 2 = PB$.
#[test]
fn ps_hat_equality_is_decided_exactly() {
    let one = |v: &[f64]| DMatrix::from_column_slice(v.len(), 1, v);
    let (c3, s3) = (one(&[2.0, 0.0, 2.0]), one(&[0.5, 0.5, 0.5]));
    assert_eq!(
        cts_minus_pb_is_zero(&c3, &s3, &one(&[2.0]), &one(&[1.0])),
        Some(true)
    );
    assert_eq!(
        cts_minus_pb_is_zero(&c3, &s3, &one(&[3.0]), &one(&[1.0])),
        Some(false)
    );
    let p = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.25, 0.0, 0.25, 3.0]);
    let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.5, -2.0, 0.25, 3.0, -1.5]);
    let s = DMatrix::identity(2, 2) * 0.5;
    let c = (&p * &b * 2.0).transpose();
    assert_eq!(cts_minus_pb_is_zero(&c, &s, &p, &b), Some(true));
    let mut p2 = p.clone();
    p2[(2, 1)] = f64::from_bits(p2[(2, 1)].to_bits() + 1);
    assert_eq!(cts_minus_pb_is_zero(&c, &s, &p2, &b), Some(false));
    let mut c2 = c.clone();
    c2[(1, 2)] = -c2[(1, 2)];
    assert_eq!(cts_minus_pb_is_zero(&c2, &s, &p, &b), Some(false));
    for big in [1e100, 1e-100] {
        // One entry of one matrix outside the safe range, the others as they were.
        let with = |m: &DMatrix<f64>, (i, j): (usize, usize)| {
            let mut x = m.clone();
            x[(i, j)] = big;
            x
        };
        assert_eq!(
            cts_minus_pb_is_zero(&c, &s, &with(&p, (0, 2)), &b),
            None,
            "P"
        );
        assert_eq!(
            cts_minus_pb_is_zero(&c, &with(&s, (0, 1)), &p, &b),
            None,
            "S"
        );
        assert_eq!(
            cts_minus_pb_is_zero(&c, &s, &p, &with(&b, (1, 0))),
            None,
            "B"
        );
        assert_eq!(
            cts_minus_pb_is_zero(&with(&c, (0, 1)), &s, &p, &b),
            None,
            "C"
        );
    }
}

/// The diagonal signs of $B^\top C^\top S$ are exact where floating point loses them: with
/// $C = (1, 2^{-60}, -1)$, $B = (1, 1, 1)^\top$ the float sum $1 + 2^{-60} - 1$ is 0 but
/// $CB = 2^{-60} > 0$; negated, $-2^{-60} < 0$; and $(1, -1)\cdot(1, 1)$ is exactly 0. With
/// $S = (\tfrac12, -3)$ on two inputs the second sign flips.
#[test]
fn diagonal_signs_are_exact() {
    use std::cmp::Ordering::{Equal, Greater, Less};
    let t = 2f64.powi(-60);
    let b = DMatrix::from_element(3, 1, 1.0);
    for (c, want) in [
        ([1.0, t, -1.0], Greater),
        ([-1.0, -t, 1.0], Less),
        ([1.0, -t, 0.0], Greater),
        ([-1.0, t, 0.0], Less),
        ([1.0, 0.0, -1.0], Equal),
    ] {
        let c = DMatrix::from_row_slice(1, 3, &c);
        assert_eq!(
            btcts_diagonal_signs(&b, &c, &DMatrix::from_element(1, 1, 0.5)),
            Some(vec![want])
        );
    }
    let b2 = DMatrix::from_element(3, 2, 1.0);
    let c = DMatrix::from_row_slice(1, 3, &[1.0, t, -1.0]);
    let s = DMatrix::from_row_slice(1, 2, &[0.5, -3.0]);
    assert_eq!(btcts_diagonal_signs(&b2, &c, &s), Some(vec![Greater, Less]));
}

/// `product_zero_columns` decides only on data in its safe range: $CB$ with one factor holding
/// an entry beyond $10^{90}$ (or below $10^{-90}$), the other ordinary, is undecided (`None`),
/// whichever factor it is; both ordinary, the zero column of $CB$ is found.
#[test]
fn product_zero_columns_refuses_one_unsafe_factor() {
    let ordinary = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, -1.0, 0.0]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    assert_eq!(product_zero_columns(&c, &ordinary), Some(vec![true, true]));
    for bad in [1e91, 1e-91] {
        let mut b = ordinary.clone();
        b[(0, 1)] = bad;
        assert_eq!(product_zero_columns(&c, &b), None, "b with {bad:e}");
        let mut cb = c.clone();
        cb[(0, 0)] = bad;
        assert_eq!(product_zero_columns(&cb, &ordinary), None, "c with {bad:e}");
    }
}
