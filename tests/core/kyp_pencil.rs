//! Exact frequency search (even Popov pencil) and level-set indices, against independent
//! brute-force computations.

use nalgebra::{dmatrix, Complex, DMatrix};
use proptest::prelude::*;
use qsr_sched::__kyp_levelset_testing::{level_set_index, LevelSet};
use qsr_sched::__kyp_pencil_testing::{
    exact_frequency_witness, grid_frequency_witness, hessenberg_response, popov_crossings,
    sample_magnitude,
};
use qsr_sched::generators;
use qsr_sched::kyp::hinf::hinf_norm;
use qsr_sched::kyp::{popov_matrix, verify, KypSettings, Verdict, Witness};
use qsr_sched::{StateSpace, SupplyRate};

/// Property-test cases: `PROPTEST_CASES` from the environment, 24 by default.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(24)
}

pub(super) fn ss(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> StateSpace {
    StateSpace::new(a, b, c, d).unwrap()
}

/// All eigenvalues of a Hermitian matrix, increasing (through the real embedding, which
/// doubles each one).
fn hermitian_eigs(h: &DMatrix<Complex<f64>>) -> Vec<f64> {
    let n = h.nrows();
    let e = DMatrix::from_fn(2 * n, 2 * n, |i, j| {
        let z = h[(i % n, j % n)];
        match (i < n, j < n) {
            (true, true) | (false, false) => z.re,
            (true, false) => -z.im,
            (false, true) => z.im,
        }
    });
    let mut v: Vec<f64> = e.symmetric_eigen().eigenvalues.iter().copied().collect();
    v.sort_by(f64::total_cmp);
    v.into_iter().step_by(2).collect()
}

fn lambda_min(sys: &StateSpace, supply: &SupplyRate, w: f64) -> Option<f64> {
    popov_matrix(sys, supply, w)
        .ok()
        .map(|p| hermitian_eigs(&p)[0])
}

/// Check a frequency witness independently: re-evaluate Π at its frequency.
pub(super) fn assert_witness(sys: &StateSpace, supply: &SupplyRate, w: &Witness) -> f64 {
    let Witness::Frequency {
        omega, eigenvalue, ..
    } = w
    else {
        panic!("not a frequency witness: {w:?}")
    };
    let lam = lambda_min(sys, supply, *omega).expect("not at a pole");
    assert!(
        lam < 0.0 && (lam - eigenvalue).abs() <= 1e-9 * lam.abs().max(1.0),
        "λ_min(Π({omega})) = {lam}, witness says {eigenvalue}"
    );
    *omega
}

/// Dense logarithmic grid on [lo, hi].
fn log_grid(lo: f64, hi: f64, k: usize) -> Vec<f64> {
    (0..k)
        .map(|i| lo * (hi / lo).powf(i as f64 / (k - 1) as f64))
        .collect()
}

/// Golden-section minimum of `f` on [a, b] (test-side reference values).
fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut x1, mut x2) = (b - phi * (b - a), a + phi * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if f1 < f2 {
            b = x2;
            (x2, f2) = (x1, f1);
            x1 = b - phi * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            (x1, f1) = (x2, f2);
            x2 = a + phi * (b - a);
            f2 = f(x2);
        }
    }
    if f1 < f2 {
        (x1, f1)
    } else {
        (x2, f2)
    }
}

/// Minimum of `f` over ω > 0: a dense log grid, then golden refinement around the best point.
pub(super) fn dense_min(f: impl Fn(f64) -> f64 + Copy, lo: f64, hi: f64) -> (f64, f64) {
    let g = log_grid(lo, hi, 20_000);
    let (k, v) =
        g.iter()
            .enumerate()
            .map(|(k, &w)| (k, f(w)))
            .fold(
                (0, f64::INFINITY),
                |acc, (k, v)| if v < acc.1 { (k, v) } else { acc },
            );
    if k == 0 || k + 1 == g.len() {
        return (g[k], v);
    }
    let (x, fx) = golden_min(|x| f(x.exp()), g[k - 1].ln(), g[k + 1].ln());
    if fx < v {
        (x.exp(), fx)
    } else {
        (g[k], v)
    }
}

fn random_supply(q: DMatrix<f64>, s: DMatrix<f64>, r: DMatrix<f64>) -> SupplyRate {
    SupplyRate::new(&q + q.transpose(), s, &r + r.transpose()).unwrap()
}

fn check_crossings(sys: &StateSpace, supply: &SupplyRate) -> Result<(), TestCaseError> {
    let crossings = popov_crossings(sys, supply).unwrap();
    let grid = log_grid(1e-3, 1e3, 6000);
    let lams: Vec<f64> = grid
        .iter()
        .map(|&w| lambda_min(sys, supply, w).unwrap())
        .collect();
    let floor = 1e-8 * supply.scale();
    for k in 1..grid.len() {
        if lams[k - 1].abs() > floor
            && lams[k].abs() > floor
            && lams[k - 1].signum() != lams[k].signum()
        {
            let found = crossings
                .iter()
                .any(|&c| c >= grid[k - 1] * (1.0 - 1e-9) && c <= grid[k] * (1.0 + 1e-9));
            prop_assert!(
                found,
                "sign change in [{}, {}] missed; crossings {:?}",
                grid[k - 1],
                grid[k],
                crossings
            );
        }
    }
    for &c in &crossings {
        let pi = popov_matrix(sys, supply, c).unwrap();
        let g = sys
            .freq_response(c)
            .unwrap()
            .iter()
            .fold(0.0_f64, |a, z| a.max(z.norm()));
        let eigs = hermitian_eigs(&pi);
        let smallest = eigs.iter().fold(f64::INFINITY, |a, v| a.min(v.abs()));
        prop_assert!(
            smallest <= 1e-6 * supply.scale() * (1.0 + g).powi(2),
            "Π({c}) is not singular: eigenvalues {eigs:?}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(generators::proptest_config(cases(), "proptest-regressions/kyp_pencil.txt"))]

    /// Every sign change of λ_min(Π(jω)) on a dense grid brackets a computed crossing, and
    /// Π is singular (to rounding) at every computed crossing of a generic system.
    #[test]
    fn crossings_match_brute_force(
        sys in generators::stable_system(4, 2, 2),
        q in generators::matrix(2, 2), s in generators::matrix(2, 2), r in generators::matrix(2, 2),
    ) {
        check_crossings(&sys, &random_supply(q, s, r))?;
    }

    /// The same with a singular R̂ (D = 0, R = 0: the OSP supply), where no Hamiltonian exists.
    #[test]
    fn crossings_with_singular_r_hat(sys in generators::stable_strictly_proper(4, 2, 2), eps in -1.0..1.0f64) {
        let eye = DMatrix::<f64>::identity(2, 2);
        let supply = SupplyRate::new(&eye * -eps, &eye * 0.5, DMatrix::zeros(2, 2)).unwrap();
        check_crossings(&sys, &supply)?;
    }

    /// Drop-in replacement: whenever the 60-point grid finds a witness, the exact search finds
    /// one at least as negative relative to the size of the terms of Π (its own normalization).
    #[test]
    fn exact_witness_dominates_grid(
        sys in generators::stable_system(3, 2, 2),
        q in generators::matrix(2, 2), s in generators::matrix(2, 2), r in generators::matrix(2, 2),
    ) {
        let supply = random_supply(q, s, r);
        let exact = exact_frequency_witness(&sys, &supply).unwrap();
        if let Some(exact) = &exact {
            assert_witness(&sys, &supply, exact);
        }
        if let Some(Witness::Frequency { eigenvalue, scale, omega, .. }) = grid_frequency_witness(&sys, &supply, 60).unwrap() {
            let Some(Witness::Frequency { eigenvalue: e, scale: sc, .. }) = exact else { panic!("the exact search missed the grid's witness") };
            // Both in the exact search's normalization (the size of the terms of Π at each
            // frequency): its test frequencies include the grid's.
            let mag = sample_magnitude(&sys, &supply, omega).unwrap().expect("no pole at a grid witness");
            prop_assert!(e / sc <= eigenvalue / mag * (1.0 - 1e-12), "{e} / {sc} vs {eigenvalue} / {mag} (grid scale {scale})");
        }
    }

    /// A badly scaled realization of the same G (state similarity by diag(10^k), k ∈ [−5, 5])
    /// has the same crossings: the balancing of the pencil undoes the spread.
    #[test]
    fn crossings_survive_state_scaling(
        sys in generators::stable_system(5, 2, 2),
        q in generators::matrix(2, 2), s in generators::matrix(2, 2), r in generators::matrix(2, 2),
    ) {
        let supply = random_supply(q, s, r);
        let t: Vec<f64> = (0..5).map(|k| 10f64.powf(-5.0 + 2.5 * k as f64)).collect();
        let (tm, ti) = (DMatrix::from_diagonal(&t.clone().into()), DMatrix::from_diagonal(&t.iter().map(|v| 1.0 / v).collect::<Vec<_>>().into()));
        let spread = ss(&ti * sys.a() * &tm, &ti * sys.b(), sys.c() * &tm, sys.d().clone());
        let (c1, c2) = (popov_crossings(&sys, &supply).unwrap(), popov_crossings(&spread, &supply).unwrap());
        for c in &c1 {
            prop_assert!(c2.iter().any(|d| (d - c).abs() <= 1e-6 * c.max(1e-3)), "crossing {c} of the original lost after scaling: {c2:?}");
        }
    }

    /// The O(n²) Hessenberg evaluation of G(jω) agrees with the LU one.
    #[test]
    fn hessenberg_response_matches_lu(sys in generators::stable_system(6, 2, 3), w in -3.0..3.0f64) {
        let omega = 10f64.powf(w);
        let (g1, g2) = (sys.freq_response(omega).unwrap(), hessenberg_response(&sys, omega).unwrap());
        let size = g1.iter().fold(0.0_f64, |a, z| a.max(z.norm()));
        let diff = (&g1 - &g2).iter().fold(0.0_f64, |a, z| a.max(z.norm()));
        prop_assert!(diff <= 1e-11 * size.max(1e-300), "|ΔG| = {diff} vs |G| = {size}");
    }

    /// The L2 gain by level sets agrees with the Hamiltonian H∞ norm and is narrow.
    #[test]
    fn l2_level_set_matches_hinf(sys in generators::stable_system(4, 2, 2)) {
        let (m, p) = (2, 2);
        let z = |r, c| DMatrix::<f64>::zeros(r, c);
        let ls = level_set_index(&sys, &(-DMatrix::identity(p, p)), &z(p, p), &z(p, m), &z(p, m), &z(m, m), &DMatrix::identity(m, m), false, 1e-9).unwrap();
        let LevelSet::Bracket { feasible, infeasible, omega } = ls else { panic!("{ls:?}") };
        let h = hinf_norm(&sys).unwrap();
        prop_assert!(infeasible <= h.upper * h.upper && feasible >= h.lower * h.lower, "[{infeasible}, {feasible}] vs H∞² in [{}, {}]", h.lower * h.lower, h.upper * h.upper);
        prop_assert!(feasible - infeasible <= 1e-9 * feasible, "width {}", feasible - infeasible);
        let supply = SupplyRate::l2_gain(m, p, infeasible.sqrt()).unwrap();
        prop_assert!(lambda_min(&sys, &supply, omega).unwrap() < 0.0);
    }

    /// The ISP index by level sets contains the dense-grid minimum of λ_min(He G)/2.
    #[test]
    fn isp_level_set_matches_dense_grid(sys in generators::stable_system(3, 2, 2)) {
        let (z, eye) = (DMatrix::<f64>::zeros(2, 2), DMatrix::<f64>::identity(2, 2));
        let ls = level_set_index(&sys, &z, &z, &(&eye * 0.5), &z, &z, &(-&eye), true, 1e-9).unwrap();
        let LevelSet::Bracket { feasible, infeasible, .. } = ls else { panic!("{ls:?}") };
        let passive = SupplyRate::new(z.clone(), &eye * 0.5, z.clone()).unwrap();
        let f = |w: f64| lambda_min(&sys, &passive, w).unwrap();
        let (_, grid_min) = dense_min(f, 1e-3, 1e3);
        let reference = grid_min.min(f(0.0)).min(f(1e9));
        let size = reference.abs().max(1.0);
        prop_assert!(feasible <= reference + 1e-12 * size, "feasible {feasible} above the grid minimum {reference}");
        prop_assert!(infeasible >= reference - 1e-6 * size, "infeasible {infeasible} far below the grid minimum {reference}");
        prop_assert!(infeasible - feasible <= 1e-9 * size);
    }
}

/// $G(s) = 2\zeta\omega_0^2/(s^2 + 2\zeta\omega_0 s + \omega_0^2)$ (peak gain 1).
pub(super) fn resonance(zeta: f64, w0: f64) -> StateSpace {
    ss(
        dmatrix![0.0, 1.0; -w0 * w0, -2.0 * zeta * w0],
        dmatrix![0.0; 1.0],
        dmatrix![2.0 * zeta * w0 * w0, 0.0],
        dmatrix![0.0],
    )
}

/// The conic radius about c = 1/2 of a resonance with ζ = 1e-4 (Nyquist circle through 0 and
/// −j) is attained on the flank of the circle, away from every pole frequency; 0.1 % below
/// it, Π < 0 only in a band of relative width ~1e-5, which the 60-point grid misses and the
/// pencil finds.
#[test]
fn narrow_resonance_witness() {
    let (zeta, w0) = (1e-4, 10.0);
    let sys = resonance(zeta, w0);
    let c = 0.5;
    let dist = |w: f64| {
        let g = sys.freq_response(w).unwrap()[(0, 0)];
        -(g - c).norm()
    };
    let (_, neg_r) = dense_min(dist, w0 * (1.0 - 50.0 * zeta), w0 * (1.0 + 50.0 * zeta));
    let r_star = -neg_r;
    let r = r_star * 0.999;
    let supply = SupplyRate::new(dmatrix![-1.0], dmatrix![c], dmatrix![r * r - c * c]).unwrap();
    assert!(
        grid_frequency_witness(&sys, &supply, 60).unwrap().is_none(),
        "the grid should miss this band"
    );
    let w = exact_frequency_witness(&sys, &supply)
        .unwrap()
        .expect("the pencil finds the band");
    let omega = assert_witness(&sys, &supply, &w);
    assert!((omega / w0 - 1.0).abs() < 10.0 * zeta, "ω = {omega}");
    // Just above the index, nothing.
    let r = r_star * 1.001;
    let supply = SupplyRate::new(dmatrix![-1.0], dmatrix![c], dmatrix![r * r - c * c]).unwrap();
    assert!(exact_frequency_witness(&sys, &supply).unwrap().is_none());
    // The level set (θ = r²) brackets r*².
    let z = dmatrix![0.0];
    let ls = level_set_index(
        &sys,
        &dmatrix![-1.0],
        &z,
        &dmatrix![c],
        &z,
        &dmatrix![-c * c],
        &dmatrix![1.0],
        false,
        1e-9,
    )
    .unwrap();
    let LevelSet::Bracket {
        feasible,
        infeasible,
        ..
    } = ls
    else {
        panic!("{ls:?}")
    };
    assert!(
        infeasible <= r_star * r_star * (1.0 + 1e-12) && feasible >= r_star * r_star * (1.0 - 1e-7),
        "[{infeasible}, {feasible}] vs {}",
        r_star * r_star
    );
    assert!(feasible - infeasible <= 1e-9 * feasible);
}

/// `verify` proves the conic supply of [`narrow_resonance_witness`] just outside its radius,
/// $r = (1 + 10^{-7})r^*$: its tightened margin is least on the flank of the resonance, away
/// from every frequency of the grid, six decades below the grid's estimate (more than the
/// tenfold steps of the Riccati search cover); its later tightenings must start from the
/// frequency search's hints to get there.
#[test]
fn a_margin_on_the_flank_is_reached_from_the_hints() {
    let (zeta, w0, c) = (1e-4, 10.0, 0.5);
    let sys = resonance(zeta, w0);
    let dist = |w: f64| -(sys.freq_response(w).unwrap()[(0, 0)] - c).norm();
    let (_, neg_r) = dense_min(dist, w0 * (1.0 - 50.0 * zeta), w0 * (1.0 + 50.0 * zeta));
    let r = -neg_r * (1.0 + 1e-7);
    let supply = SupplyRate::new(dmatrix![-1.0], dmatrix![c], dmatrix![r * r - c * c]).unwrap();
    let verdict = verify(&sys, &supply, &KypSettings::default()).unwrap();
    assert!(matches!(verdict, Verdict::Dissipative(_)), "{verdict:?}");
}

/// Timing of the exact witness search (release: `cargo test --release --test core -- --ignored --nocapture kyp_pencil::timing`).
#[test]
#[ignore]
fn timing_exact_frequency_witness() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for n in [10, 100, 400] {
        let x = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let y = DMatrix::from_fn(n, n, |_, _| rng.gen_range(-1.0..1.0));
        let a =
            -(&x * x.transpose() / n as f64 + DMatrix::identity(n, n) * 0.1) + (&y - y.transpose());
        let b = DMatrix::from_fn(n, 2, |_, _| rng.gen_range(-1.0..1.0));
        let c = DMatrix::from_fn(2, n, |_, _| rng.gen_range(-1.0..1.0));
        let sys = ss(a, b, c, DMatrix::zeros(2, 2));
        let supply = SupplyRate::l2_gain(2, 2, 1.0).unwrap();
        let t = std::time::Instant::now();
        let crossings = popov_crossings(&sys, &supply).unwrap();
        let t_qz = t.elapsed().as_secs_f64();
        let t1 = std::time::Instant::now();
        sys.freq_response(1.0).unwrap();
        let t_g = t1.elapsed().as_secs_f64();
        let t2 = std::time::Instant::now();
        sys.poles();
        println!(
            "n = {n}: pencil {t_qz:.3} s, {} crossings, one G(jω) {t_g:.4} s, poles {:.3} s",
            crossings.len(),
            t2.elapsed().as_secs_f64()
        );
        let t = std::time::Instant::now();
        let w = exact_frequency_witness(&sys, &supply).unwrap();
        println!(
            "n = {n}: exact_frequency_witness {:.3} s (witness: {})",
            t.elapsed().as_secs_f64(),
            w.is_some()
        );
    }
}

/// A zero at s = 0 realised with cancellation, G(s) = s/(s + a) = 1 − a/(s + a): Re G(jω) =
/// ω²/(a² + ω²) ≥ 0, so no frequency witnesses non-passivity, although near ω = 0 the computed
/// Re G is rounding (C(jωI − A)⁻¹B and D cancel) and can come out negative.
#[test]
fn cancellation_in_g_is_not_a_witness() {
    for a in [1e-3, 1.0, 1e3, 1e6] {
        let sys = ss(dmatrix![-a], dmatrix![1.0], dmatrix![-a], dmatrix![1.0]);
        let passive = SupplyRate::passive(1).unwrap();
        let w = exact_frequency_witness(&sys, &passive).unwrap();
        assert!(w.is_none(), "a = {a}: false witness {w:?}");
        // OSP: Π_ε = (1 − ε)ω²/(a² + ω²) ≥ 0 exactly for ε ≤ 1.
        let eye = DMatrix::<f64>::identity(1, 1);
        let osp = SupplyRate::new(&eye * -0.999, &eye * 0.5, DMatrix::zeros(1, 1)).unwrap();
        let w = exact_frequency_witness(&sys, &osp).unwrap();
        assert!(w.is_none(), "a = {a}, ε = 0.999: false witness {w:?}");
    }
}

/// The size of the terms of Π that every sign threshold is relative to is
/// $|Q|g^2 + 2|S|g + |R|$ with $g = \max_{ij}|G_{ij}(j\omega)|$ (max-entry norms): for
/// $G = 1/(s + 1)$ at $\omega = 1$, $g = 1/\sqrt 2$, and for a MIMO $G$ the largest entry.
#[test]
fn the_size_of_the_terms_of_pi_is_the_stated_formula() {
    let sys = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]);
    let supply = SupplyRate::new(dmatrix![-2.0], dmatrix![0.3], dmatrix![5.0]).unwrap();
    let g = 0.5f64.sqrt();
    let expect = 2.0 * g * g + 2.0 * 0.3 * g + 5.0;
    let got = sample_magnitude(&sys, &supply, 1.0).unwrap().unwrap();
    assert!((got - expect).abs() <= 1e-14 * expect, "{got} vs {expect}");
    // Diagonal G = diag(1/(s + 1), 3/(s + 2)) at ω = 0: g = 3/2; |Q| = 4, |S| = 0.25, |R| = 7.
    let sys = ss(
        dmatrix![-1.0, 0.0; 0.0, -2.0],
        dmatrix![1.0, 0.0; 0.0, 3.0],
        dmatrix![1.0, 0.0; 0.0, 1.0],
        DMatrix::zeros(2, 2),
    );
    let supply = SupplyRate::new(
        dmatrix![-4.0, 0.0; 0.0, 1.0],
        dmatrix![0.25, 0.0; 0.0, -0.1],
        dmatrix![7.0, 1.0; 1.0, 3.0],
    )
    .unwrap();
    let expect = 4.0 * 2.25 + 2.0 * 0.25 * 1.5 + 7.0;
    let got = sample_magnitude(&sys, &supply, 0.0).unwrap().unwrap();
    assert!((got - expect).abs() <= 1e-14 * expect, "{got} vs {expect}");
}
