//! The exact and compensated evaluations of $M(P)$ ([`super::kyp_exact`],
//! [`super::kyp_compensated`]) against each other, the plain bound and their definitions.

use super::*;

#[test]
fn sums_are_exact_where_floating_point_is_not() {
    let mut e = Expansion::default();
    for v in [1e16, 1.0, -1e16, -1.0] {
        e.add(v);
    }
    assert!(e.is_zero());
    let mut e = Expansion::default();
    for v in [1e16, 1.0, -1e16] {
        e.add(v);
    }
    assert!(!e.is_zero(), "1e16 + 1 − 1e16 = 1 exactly");
    // 0.1·3 − 0.3 is not zero for the floats 0.1, 0.3 (fl(0.1·3) happens to differ too).
    let mut e = Expansion::default();
    e.add_product(0.1, 3.0);
    e.add(-0.3);
    assert!(!e.is_zero());
}

#[test]
fn colocated_passive_data_is_exactly_symmetric() {
    let b = DMatrix::from_row_slice(2, 2, &[0.1, 0.7, 1.3, -2.9]);
    let c = b.transpose();
    let s = DMatrix::identity(2, 2) * 0.5;
    assert_eq!(btcts_is_symmetric(&b, &c, &s), Some(true));
    let mut c2 = c.clone();
    c2[(0, 1)] = f64::from_bits(c2[(0, 1)].to_bits() + 1);
    assert_eq!(btcts_is_symmetric(&b, &c2, &s), Some(false));
}

/// The compensated evaluation's entrywise bound contains the exact $M(P)$: against the
/// error-free expansion, $|M_{\rm comp} - M_{\rm exact}| \le e_{\rm comp} + e_{\rm exact}$
/// on lightly damped systems whose Riccati storages make $PA + A^\top P$ cancel, and the
/// bound is at least 20 times below the a-priori bound of the plain evaluation (a factor of
/// the order of the number of terms).
#[test]
fn compensated_bound_contains_the_exact_matrix() {
    let (mut tighter, mut evaluated) = (0, 0);
    for seed in 0..12u64 {
        let mut rng = crate::generators::instances::rng(900 + seed);
        let sys = crate::generators::families::lightly_damped(&mut rng, 6, 2, 2, seed % 2 == 0);
        let g = crate::kyp::hinf::hinf_norm(&sys).expect("stable").upper;
        let supply = crate::supply::SupplyRate::l2_gain(2, 2, g * (1.0 + 1e-6)).expect("γ > 0");
        let cands = crate::kyp::riccati::riccati_storages(&sys, &supply).expect("no error");
        let Some(c) = cands.first() else { continue };
        evaluated += 1;
        let p = crate::linalg::symmetrize(&c.p);
        let (ve, ee) = kyp_exact(&sys, &supply, &p).expect("small and safe");
        let (vc, ec) = kyp_compensated(&sys, &supply, &p).expect("safe");
        let plain = crate::kyp::proof::kyp_with_error(&sys, &supply, &p);
        for i in 0..ve.nrows() {
            for j in 0..ve.ncols() {
                let d = (vc[(i, j)] - ve[(i, j)]).abs();
                assert!(
                    d <= ec[(i, j)] + ee[(i, j)],
                    "seed {seed} ({i}, {j}): {d:e} > {:e}",
                    ec[(i, j)]
                );
            }
        }
        let (sum_c, sum_p) = (ec.sum(), plain.error_entries.sum());
        assert!(
            sum_c <= sum_p,
            "seed {seed}: compensated {sum_c:e} vs plain {sum_p:e}"
        );
        // About u|M| + γ_K²|P||A| against γ_K|P||A|: a factor of order K (≈ 2n) at least.
        if sum_c * 20.0 < sum_p {
            tighter += 1;
        }
    }
    assert!(
        evaluated >= 6,
        "only {evaluated} of 12 systems had a Riccati storage"
    );
    assert_eq!(
        tighter, evaluated,
        "the compensated bound is not K times tighter everywhere"
    );
}

/// The state block of the compensated $M(P)$, accumulated four entries at a time, is to the
/// bit the plain entry-by-entry `Dot2` of its definition,
/// $\sum_k p_{ik}a_{kj} + a_{ki}p_{kj}$ then $-\sum_{k,l} c_{ki}q_{kl}c_{lj}$, value and bound, for
/// sizes with and without a remainder of the four.
#[test]
fn the_state_block_is_the_entrywise_dot2() {
    for (n, seed) in [(4, 1u64), (9, 2), (13, 3)] {
        let mut g = crate::generators::instances::rng(9100 + seed);
        let rnd = |g: &mut _, r, c| crate::generators::instances::randn(g, r, c);
        let (a, b, c, d) = (
            rnd(&mut g, n, n),
            rnd(&mut g, n, 2),
            rnd(&mut g, 3, n),
            rnd(&mut g, 3, 2),
        );
        let sys = crate::lti::StateSpace::new(a, b, c, d).expect("system");
        let q0 = rnd(&mut g, 3, 3);
        let supply = crate::supply::SupplyRate::new(
            &q0 + q0.transpose(),
            rnd(&mut g, 3, 2),
            DMatrix::identity(2, 2),
        )
        .expect("supply");
        let p0 = rnd(&mut g, n, n);
        let p = &p0 + p0.transpose();
        let (v, e) = kyp_compensated(&sys, &supply, &p).expect("safe");
        let (a, c, q) = (sys.a(), sys.c(), supply.q());
        for i in 0..n {
            for j in i..n {
                let mut acc = Dot2::default();
                for k in 0..n {
                    acc.add_product(p[(i, k)], a[(k, j)]);
                    acc.add_product(a[(k, i)], p[(k, j)]);
                }
                for k in 0..3 {
                    for l in 0..3 {
                        acc.add_triple(-c[(k, i)], q[(k, l)], c[(l, j)]);
                    }
                }
                let (want_v, want_e) = acc.result();
                for (x, y) in [(i, j), (j, i)] {
                    assert_eq!(
                        (v[(x, y)].to_bits(), e[(x, y)].to_bits()),
                        (want_v.to_bits(), want_e.to_bits()),
                        "n = {n} ({x}, {y})"
                    );
                }
            }
        }
    }
}

/// On a sum with heavy cancellation the compensated result is the exact one up to its
/// bound, where plain summation loses every digit; the bound counts every product: it is at
/// least $\gamma_K^2\sum_k|a_kb_k|$ with $K = 4$ (Ogita–Rump–Oishi's term for the
/// cancellation, which no computed residual shows).
#[test]
fn dot2_survives_cancellation() {
    let mut d = Dot2::default();
    let mut e = Expansion::default();
    let products = [(1e16, 3.0), (1.0, 1.0), (-3e16, 1.0), (0.5, 1e-3)];
    for (a, b) in products {
        Accumulator::add_product(&mut d, a, b);
        Accumulator::add_product(&mut e, a, b);
    }
    let (vd, ed) = d.result();
    let (ve, ee) = e.result();
    assert!((vd - ve).abs() <= ed + ee, "{vd} vs {ve}");
    assert!(ed < 1e-13, "{ed}");
    let u = f64::EPSILON / 2.0;
    let gamma4 = 4.0 * u / (1.0 - 4.0 * u);
    let mass: f64 = products.iter().map(|(a, b)| (a * b).abs()).sum();
    assert!(ed >= gamma4 * gamma4 * mass, "{ed:e}");
    assert_eq!(Dot2::default().result(), (0.0, 0.0));
}

/// Dot2's bound is the stated formula, term for term: for $K$ products with computed result
/// $\mathrm{res}$ and computed mass $m = \mathrm{fl}(\sum_k|\mathrm{fl}(a_kb_k)|)$,
/// $\mathrm{err} = (u|\mathrm{res}| + \gamma_K^2\,m(1 + \gamma_{K+2}))/(1 - u)\cdot(1 + 8u)$ plus
/// the least normal float. On $3\cdot10^{16} - 3\cdot10^{16}$ (res $= 0$, so the mass term
/// alone is seen, with its factor $1 + \gamma_{K+2}$) and on a sum without cancellation.
#[test]
fn dot2_bound_is_the_stated_formula() {
    let u = f64::EPSILON / 2.0;
    let gamma = |k: f64| k * u / (1.0 - k * u);
    for products in [
        vec![(1e16, 3.0), (-3e16, 1.0)],
        vec![(1.5, 2.0), (0.25, 3.0), (7.0, 0.125)],
    ] {
        let mut d = Dot2::default();
        for &(a, b) in &products {
            Accumulator::add_product(&mut d, a, b);
        }
        let (res, err) = d.result();
        let k = products.len() as f64;
        let mass: f64 = products.iter().map(|(a, b)| (a * b).abs()).sum();
        let want = (u * res.abs() + gamma(k).powi(2) * (mass * (1.0 + gamma(k + 2.0)))) / (1.0 - u)
            * (1.0 + 8.0 * u)
            + f64::MIN_POSITIVE;
        // Within half an ulp: the factor $1 + \gamma_{K-2}$ for $1 + \gamma_{K+2}$ moves it by $4u$.
        assert!(
            approx::relative_eq!(err, want, epsilon = 0.0, max_relative = u),
            "{products:?}: {err:e} vs {want:e}"
        );
    }
}

/// Two systems beyond the exact evaluation's size (seeds 31 and 32): 30 lightly damped modes
/// (ζ down to 1e-4, 60 states) and 60 poles spread over five decades, each with the L2 supply
/// $10^{-6}$ above its gain.
fn sixty_state_cases() -> Vec<(u64, crate::lti::StateSpace, crate::supply::SupplyRate)> {
    [(31u64, false), (32, true)]
        .into_iter()
        .map(|(seed, spread)| {
            let mut rng = crate::generators::instances::rng(seed);
            let sys = if spread {
                crate::generators::families::spread(&mut rng, 60, 1, 1, 5.0, true)
            } else {
                crate::generators::families::lightly_damped(&mut rng, 30, 1, 1, true)
            };
            let g = crate::kyp::hinf::hinf_norm(&sys).expect("stable").upper;
            let supply = crate::supply::SupplyRate::l2_gain(1, 1, g * (1.0 + 1e-6)).expect("γ > 0");
            (seed, sys, supply)
        })
        .collect()
}

/// The same containment beyond the exact evaluation's size limit, where the compensated
/// bound is what the proof uses: 60 states, lightly damped (ζ down to 1e-4) and poles spread
/// over five decades, with the L2 supply 1e-6 above the gain (storages with heavy
/// cancellation in $PA + A^\top P$), against the error-free expansion run without its guard.
#[test]
fn compensated_bound_contains_the_exact_matrix_at_sixty_states() {
    for (seed, sys, supply) in sixty_state_cases() {
        assert!(sys.n_x() + sys.n_u() > EXACT_KYP_MAX_DIM);
        let cands = crate::kyp::riccati::riccati_storages(&sys, &supply).expect("no error");
        let c = cands.first().expect("a Riccati storage");
        let p = crate::linalg::symmetrize(&c.p);
        let (ve, ee) = kyp_accumulated::<Expansion>(&sys, &supply, &p);
        let (vc, ec) = kyp_compensated(&sys, &supply, &p).expect("safe");
        for i in 0..ve.nrows() {
            for j in 0..ve.ncols() {
                let d = (vc[(i, j)] - ve[(i, j)]).abs();
                assert!(
                    d <= ec[(i, j)] + ee[(i, j)],
                    "seed {seed} ({i}, {j}): {d:e}"
                );
            }
        }
    }
}

/// Beyond the exact evaluation's size the proof takes the better of two bounds: on the two
/// 60-state systems above, `check_certificate` accepts the storage `verify` certifies, the
/// compensated evaluation proves $M(P) \preceq 0$ for it, and where the plain a-priori bound
/// does *not* (its $\gamma_K|P||A|$ exceeds the margin: on at least one of the two, checked as
/// the premise) the accepted bound is the compensated one.
#[test]
fn a_storage_beyond_the_plain_bound_is_proved_by_the_compensated_one() {
    let mut plain_failed = 0;
    for (seed, sys, supply) in sixty_state_cases() {
        let verdict = crate::kyp::verify(&sys, &supply, &crate::kyp::KypSettings::default())
            .expect("no error");
        let crate::kyp::Verdict::Dissipative(cert) = verdict else {
            panic!("seed {seed}: {verdict:?}")
        };
        let p = crate::linalg::symmetrize(&cert.p);
        let eval = crate::kyp::proof::kyp_with_error(&sys, &supply, &p);
        let plain =
            crate::kyp::proof::lambda_min_lower_bound_entrywise(&(-&eval.m), &eval.error_entries)
                .map(|l| -l);
        let check = crate::kyp::check_certificate(&sys, &supply, &p).expect("dimensions");
        assert!(check.accepted, "seed {seed}: {check:?}");
        let (vc, ec) = kyp_compensated(&sys, &supply, &p).expect("safe");
        let compensated = crate::kyp::proof::lmi_upper_bound_exact(&vc, &ec);
        assert!(
            compensated.is_some_and(|b| b <= 0.0),
            "seed {seed}: {compensated:?}"
        );
        if plain.map_or(true, |b| b > 0.0) {
            plain_failed += 1;
            assert_eq!(check.lmi_upper_bound, compensated, "seed {seed}");
        }
    }
    assert!(plain_failed > 0, "the premise: the plain bound proves both");
}
