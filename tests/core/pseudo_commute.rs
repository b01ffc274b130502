//! Pseudo-commutation (Definition `def:pseudo_commutativity`) of two schedules over their
//! horizon: shapes, the exact cases (one grid, common break points) and the gridded one, and
//! the worst pair each reports.

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::scheduling::*;
use rand::Rng;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/scheduling.txt")
}

proptest! {
    #![proptest_config(cfg(64))]

    /// For polynomial schedules on common break points, the reported worst pair is the
    /// coefficient pair with the largest residual/tolerance ratio, and `holds` iff every
    /// coefficient pair pseudo-commutes.
    #[test]
    fn polynomial_pseudo_commutation_worst_is_the_largest_ratio(seed in any::<u64>(), nu in 1usize..=3, ny in 1usize..=3, pieces in 1usize..=4) {
        let mut g = rng(seed);
        let rank = g.gen_range(1..=nu.min(ny));
        let s = rank_matrix(&mut g, ny, nu, rank);
        let f = svd_factors(&s).unwrap();
        let breaks = grid(&mut g, pieces);
        let mut cu = Vec::new();
        let mut cy = Vec::new();
        for _ in 0..pieces {
            let (mut pu, mut py) = (Vec::new(), Vec::new());
            for _ in 0..3 {
                let (a, b) = construct(&s, &free_blocks(&mut g, nu, ny, rank, 1.0), Some(&f)).unwrap();
                // Perturb some coefficients off the solution space.
                let bad = g.gen_bool(0.3);
                pu.push(if bad { a + randn(&mut g, nu, nu) * g.gen_range(1e-6..1.0) } else { a });
                py.push(b);
            }
            cu.push(pu);
            cy.push(py);
        }
        let mut want = 0.0f64;
        let mut all = true;
        for (pu, py) in cu.iter().zip(&cy) {
            for (a, b) in pu.iter().zip(py) {
                let pc = pseudo_commutes(a, b, &s).unwrap();
                all &= pc.holds;
                want = want.max(if pc.tolerance > 0.0 { pc.residual / pc.tolerance } else { 0.0 });
            }
        }
        let su = Schedule::Polynomial(PolySchedule::new(breaks.clone(), cu).unwrap());
        let sy = Schedule::Polynomial(PolySchedule::new(breaks, cy).unwrap());
        let r = qsr_sched::scheduling::pseudo_commute::schedules_pseudo_commute(&su, &sy, &s, 8).unwrap();
        prop_assert!(r.exact);
        prop_assert_eq!(r.holds, all);
        prop_assert!(relative_eq!(r.worst.residual / r.worst.tolerance, want, epsilon = 1e-12, max_relative = 1e-9));
    }
}

proptest! {
    #![proptest_config(cfg(32))]

    /// Off a common grid (a closure schedule against a piecewise-constant one, horizon away
    /// from 0, the closure's departure from pseudo-commuting a narrow bump on an interior
    /// sample point): the worst pair is the largest residual/tolerance ratio over the
    /// `resolution` + 1 equally spaced points of each cell of the union grid, found at one of
    /// those points (inside the horizon), and `holds` iff every point's pair pseudo-commutes.
    #[test]
    fn gridded_pseudo_commutation_samples_each_cell(seed in any::<u64>(), nu in 1usize..=3, ny in 1usize..=3, resolution in 2usize..=8) {
        let mut g = rng(seed);
        let rank = g.gen_range(1..=nu.min(ny));
        let s = rank_matrix(&mut g, ny, nu, rank);
        let (a, b) = construct(&s, &free_blocks(&mut g, nu, ny, rank, 1.0), None).unwrap();
        let e = randn(&mut g, nu, nu) * g.gen_range(1e-9..1.0);
        let (t0, len) = (g.gen_range(0.5..3.0), g.gen_range(0.5..4.0));
        let t1 = t0 + len;
        let inner = t0 + len * g.gen_range(0.2..0.8);
        // A narrow bump on an interior sample point of the first cell: the worst pair is there,
        // not at an end of a cell. (1/(1 + x²) has slope at most 0.65.)
        let peak = t0 + (inner - t0) * g.gen_range(1..resolution) as f64 / resolution as f64;
        let width = (inner - t0) / (4.0 * resolution as f64);
        let phi = {
            let (a, e) = (a.clone(), e.clone());
            move |t: f64| &a + &e / (1.0 + ((t - peak) / width).powi(2))
        };
        let su = Schedule::closure(nu, t0, t1, e.norm() / width, phi.clone()).unwrap();
        let sy = Schedule::Polynomial(PolySchedule::new(vec![t0, inner, t1], vec![vec![b.clone()], vec![b.clone()]]).unwrap());
        let mut want = 0.0f64;
        let mut all = true;
        for w in [t0, inner, t1].windows(2) {
            for p in 0..=resolution {
                let t = w[0] + (w[1] - w[0]) * p as f64 / resolution as f64;
                let pc = pseudo_commutes(&phi(t), &b, &s).unwrap();
                all &= pc.holds;
                want = want.max(if pc.tolerance > 0.0 { pc.residual / pc.tolerance } else { 0.0 });
            }
        }
        let r = qsr_sched::scheduling::pseudo_commute::schedules_pseudo_commute(&su, &sy, &s, resolution).unwrap();
        prop_assert!(!r.exact);
        prop_assert_eq!(r.holds, all);
        prop_assert!((t0..=t1).contains(&r.worst_time), "worst time {} outside [{t0}, {t1}]", r.worst_time);
        prop_assert!(relative_eq!(r.worst.residual / r.worst.tolerance, want, epsilon = 1e-12, max_relative = 1e-9));
    }
}

/// On sampled schedules the reported worst pair is the sample of largest residual / tolerance
/// (brute force over the samples with `pseudo_commutes`), reported at that sample's time, also
/// when every pair holds: $\Phi_{u,k} = c_kI + \epsilon_kE_k$, $\Phi_{y,k} = c_kI$ give residuals
/// $\epsilon_k\|SE_k\|_F$ below the tolerance, with ratios spread over two decades.
#[test]
fn sampled_worst_pair_is_the_largest_ratio_at_its_time() {
    let mut rng = rng(20261217);
    let (nu, ny, k) = (3, 2, 24);
    let s = randn(&mut rng, ny, nu);
    let times: Vec<f64> = (0..=k).map(|i| i as f64 * 0.5).collect();
    let mut vu = Vec::new();
    let mut vy = Vec::new();
    for _ in 0..k {
        let c = rng.gen_range(0.5..2.0);
        let eps = 10f64.powf(rng.gen_range(-13.0..-11.0));
        vu.push(DMatrix::identity(nu, nu) * c + randn(&mut rng, nu, nu) * eps);
        vy.push(DMatrix::identity(ny, ny) * c);
    }
    let ratios: Vec<f64> = vu
        .iter()
        .zip(&vy)
        .map(|(a, b)| {
            let pc = pseudo_commutes(a, b, &s).unwrap();
            assert!(pc.holds && pc.residual > 0.0);
            pc.residual / pc.tolerance
        })
        .collect();
    let (arg, want) =
        ratios.iter().enumerate().fold(
            (0, 0.0f64),
            |(i, m), (j, &r)| if r > m { (j, r) } else { (i, m) },
        );
    let su = Schedule::Sampled(SampledSchedule::new(times.clone(), vu).unwrap());
    let sy = Schedule::Sampled(SampledSchedule::new(times.clone(), vy).unwrap());
    let r = pseudo_commute::schedules_pseudo_commute(&su, &sy, &s, 8).unwrap();
    assert!(r.exact && r.holds);
    assert!(
        // The streamed tolerance uses its own σ_max routine: equal to a few parts in 10⁶.
        relative_eq!(
            r.worst.residual / r.worst.tolerance,
            want,
            max_relative = 1e-5
        ),
        "worst ratio {} vs {want}",
        r.worst.residual / r.worst.tolerance
    );
    assert!(
        relative_eq!(r.worst_time, times[arg]),
        "at t = {} vs {}",
        r.worst_time,
        times[arg]
    );
    let spread = ratios.iter().copied().fold(f64::INFINITY, f64::min) / want;
    assert!(spread < 0.1, "ratios not spread: {spread}");
}

/// $S$ must be $n_y \times n_u$ for $\Phi_u$ of size $n_u$ and $\Phi_y$ of size $n_y$: a wrong
/// row count alone, or a wrong column count alone, is refused naming `S` and the shape that
/// would be accepted; the right shape is checked.
#[test]
fn s_of_the_wrong_shape_is_refused_naming_the_accepted_shape() {
    let constant = |n: usize| {
        Schedule::Sampled(
            SampledSchedule::constant(vec![0.0, 1.0], DMatrix::identity(n, n)).unwrap(),
        )
    };
    let (su, sy) = (constant(2), constant(3));
    for (rows, cols) in [(2, 2), (3, 3), (2, 3)] {
        let err =
            pseudo_commute::schedules_pseudo_commute(&su, &sy, &DMatrix::zeros(rows, cols), 4)
                .unwrap_err();
        assert!(
            matches!(
                err,
                ScheduleError::Shape { name: "S", expected_rows: 3, expected_cols: 2, rows: r, cols: c }
                    if (r, c) == (rows, cols)
            ),
            "{err:?}"
        );
    }
    let ok = pseudo_commute::schedules_pseudo_commute(&su, &sy, &DMatrix::zeros(3, 2), 4).unwrap();
    assert!(ok.exact && ok.holds);
}

/// Where both schedules vanish the pair commutes exactly (residual and tolerance both 0) and
/// is never the worst: schedules that are 0 on $[0, 1)$ and fail to pseudo-commute on $[1, 2)$
/// report their worst pair at $t = 1$.
#[test]
fn a_vanishing_pair_is_never_the_worst() {
    let s = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 2.0]);
    let phi = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.3, 1.0]);
    let sch = Schedule::Sampled(
        SampledSchedule::new(vec![0.0, 1.0, 2.0], vec![DMatrix::zeros(2, 2), phi]).unwrap(),
    );
    let r = pseudo_commute::schedules_pseudo_commute(&sch, &sch, &s, 4).unwrap();
    assert!(!r.holds && r.worst.residual > 0.0, "{r:?}");
    assert!(relative_eq!(r.worst_time, 1.0), "{r:?}");
}

/// The worst pair is reported at the first time it occurs: constant schedules give the same
/// pair at every time examined, and it is reported at the start of the horizon, on one sampled
/// grid, on common polynomial break points, and off a common grid.
#[test]
fn the_worst_pair_is_reported_at_its_first_time() {
    let s = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 2.0]);
    let phi = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.3, 1.0]);
    let sampled =
        |t: Vec<f64>| Schedule::Sampled(SampledSchedule::constant(t, phi.clone()).unwrap());
    let poly = |b: Vec<f64>| {
        let pieces = vec![vec![phi.clone()]; b.len() - 1];
        Schedule::Polynomial(PolySchedule::new(b, pieces).unwrap())
    };
    let pairs = [
        (sampled(vec![1.0, 2.0, 3.5]), sampled(vec![1.0, 2.0, 3.5])),
        (poly(vec![1.0, 2.0, 3.5]), poly(vec![1.0, 2.0, 3.5])),
        (poly(vec![1.0, 3.5]), sampled(vec![1.0, 2.0, 3.5])),
    ];
    for (su, sy) in &pairs {
        let r = pseudo_commute::schedules_pseudo_commute(su, sy, &s, 4).unwrap();
        assert!(!r.holds && r.worst.residual > 0.0, "{r:?}");
        assert!(relative_eq!(r.worst_time, 1.0), "{r:?}");
    }
}

/// Sampled schedules on one grid are decided at every sample whatever the size of $S$: with
/// $\Phi_y = 1$, $\Phi_u = 1 + \delta_k$ and $S = \sigma$ the residual is $\sigma\delta_k$ and the
/// tolerance $10^{-9}(2 + \delta_k)\sigma$, so a sample at half its tolerance followed by one at
/// twice it does not pseudo-commute, and the second is the worst, for $\sigma$ from $10^{-3}$ to
/// $10^{3}$ (the pruning's lower bound on the tolerance must scale with $\|S\|$ as it does).
#[test]
fn a_failing_sample_after_a_holding_one_is_seen_at_any_scale_of_s() {
    let times = vec![0.0, 1.0, 2.0];
    let one = DMatrix::from_element(1, 1, 1.0);
    let phi_y =
        Schedule::Sampled(SampledSchedule::new(times.clone(), vec![one.clone(); 2]).unwrap());
    let ratio = |d: f64| d / (qsr_sched::tolerance::PSEUDO_COMMUTE_RTOL * (2.0 + d));
    let (d0, d1) = (1e-9, 4e-9);
    let phi_u = Schedule::Sampled(
        SampledSchedule::new(times, vec![&one * (1.0 + d0), &one * (1.0 + d1)]).unwrap(),
    );
    assert!(ratio(d0) < 1.0 && ratio(d1) > 1.5, "the premise");
    for sigma in [1e-3, 1.0, 1e3] {
        let s = DMatrix::from_element(1, 1, sigma);
        let r = pseudo_commute::schedules_pseudo_commute(&phi_u, &phi_y, &s, 8).unwrap();
        assert!(!r.holds && r.exact, "σ = {sigma}: {r:?}");
        assert_eq!(r.worst_time.to_bits(), 1.0f64.to_bits(), "σ = {sigma}");
        assert!(!r.worst.holds, "σ = {sigma}");
    }
}

/// Pseudo-commutation is decided whatever the size of the entries: for $\Phi_y = c\Phi$,
/// $\Phi_u = c\Phi^\top$ and $S = cI$ the pair holds and for $\Phi_y = 2c\Phi$ it does not,
/// at $c = 10^{-160}$ (where the residual $\approx 10^{-320}$ squares to 0 and the tolerance
/// underflows: an unscaled check says `holds`), $c = 1$ and $c = 10^{160}$ (where both
/// overflow), for one pair ([`pseudo_commutes`]), for sampled schedules on one grid (the
/// streamed check) and for polynomial schedules on common break points.
#[test]
fn pseudo_commutation_is_decided_at_any_scale_of_the_entries() {
    let phi = DMatrix::from_row_slice(2, 2, &[1.0, 0.25, -0.5, 2.0]);
    for c in [1e-160, 1.0, 1e160] {
        let s = DMatrix::identity(2, 2) * c;
        for (factor, holds) in [(1.0, true), (2.0, false)] {
            let (pu, py) = (phi.transpose() * c, &phi * (c * factor));
            let one = pseudo_commutes(&pu, &py, &s).unwrap();
            assert_eq!(one.holds, holds, "c = {c:e}, factor {factor}: {one:?}");
            let sampled = |m: &DMatrix<f64>| {
                Schedule::Sampled(
                    SampledSchedule::constant(vec![0.0, 1.0, 2.0], m.clone()).unwrap(),
                )
            };
            let r = pseudo_commute::schedules_pseudo_commute(&sampled(&pu), &sampled(&py), &s, 4)
                .unwrap();
            assert_eq!(r.holds, holds, "c = {c:e}, factor {factor}: {r:?}");
            let poly = |m: &DMatrix<f64>| {
                Schedule::Polynomial(
                    PolySchedule::new(vec![0.0, 2.0], vec![vec![m.clone()]]).unwrap(),
                )
            };
            let r =
                pseudo_commute::schedules_pseudo_commute(&poly(&pu), &poly(&py), &s, 4).unwrap();
            assert_eq!(
                r.holds, holds,
                "polynomial, c = {c:e}, factor {factor}: {r:?}"
            );
        }
    }
}

/// Polynomial schedules on different break points are compared where both are defined, not
/// piece by piece: $\Phi_u$ is $I$ then $2I$ with the switch at $t = 1$, $\Phi_y$ the same with
/// the switch at $t = 1/2$, and $S = I$ (pseudo-commutation is then $\Phi_y^\top = \Phi_u$). On
/// $[1/2, 1)$ the pair is $(I, 2I)$, which does not pseudo-commute: the check fails there,
/// evaluated on the union of the break points (`exact = false`). Zipping the pieces would
/// compare $(I, I)$ and $(2I, 2I)$ and report an exact pass.
#[test]
fn polynomial_schedules_on_different_breaks_are_compared_where_both_are_defined() {
    let eye = DMatrix::<f64>::identity(2, 2);
    let poly = |switch: f64| {
        Schedule::Polynomial(
            PolySchedule::new(
                vec![0.0, switch, 2.0],
                vec![vec![eye.clone()], vec![&eye * 2.0]],
            )
            .unwrap(),
        )
    };
    let r = pseudo_commute::schedules_pseudo_commute(&poly(1.0), &poly(0.5), &eye, 4).unwrap();
    assert!(!r.holds && !r.exact, "{r:?}");
    assert!((0.5..=1.0).contains(&r.worst_time), "{r:?}");
    // On common break points the same pieces pass, exactly.
    let same = pseudo_commute::schedules_pseudo_commute(&poly(1.0), &poly(1.0), &eye, 4).unwrap();
    assert!(same.holds && same.exact, "{same:?}");
}

/// The same for sampled schedules on different grids: $\Phi_u$ switches from $I$ to $2I$ at
/// $t = 1$, $\Phi_y$ at $t = 1/2$, $S = I$. On $[1/2, 1)$ the pair is $(I, 2I)$: the check fails
/// there, on the union of the grids (`exact = false`); pairing the samples by index would compare
/// $(I, I)$ and $(2I, 2I)$ and report an exact pass. On one grid the same samples pass, exactly.
#[test]
fn sampled_schedules_on_different_grids_are_compared_where_both_are_defined() {
    let eye = DMatrix::<f64>::identity(2, 2);
    let sampled = |switch: f64| {
        Schedule::Sampled(
            SampledSchedule::new(vec![0.0, switch, 2.0], vec![eye.clone(), &eye * 2.0]).unwrap(),
        )
    };
    let r =
        pseudo_commute::schedules_pseudo_commute(&sampled(1.0), &sampled(0.5), &eye, 4).unwrap();
    assert!(!r.holds && !r.exact, "{r:?}");
    assert!((0.5..=1.0).contains(&r.worst_time), "{r:?}");
    let same =
        pseudo_commute::schedules_pseudo_commute(&sampled(1.0), &sampled(1.0), &eye, 4).unwrap();
    assert!(same.holds && same.exact, "{same:?}");
}

/// A scheduling matrix must be square of its side's size: for $S$ of $3\times2$, a $\Phi_u$ or
/// $\Phi_y$ with only its row count wrong, or only its column count, is refused naming it and the
/// accepted shape ($2\times2$ and $3\times3$); the right shapes are decided.
#[test]
fn a_scheduling_matrix_with_one_wrong_dimension_is_refused_naming_it() {
    let s = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 0.5, 0.5]);
    let (eu, ey) = (DMatrix::identity(2, 2), DMatrix::identity(3, 3));
    for (rows, cols) in [(2, 3), (3, 2), (1, 2), (2, 1)] {
        let wrong = DMatrix::zeros(rows, cols);
        let e = pseudo_commutes(&wrong, &ey, &s).unwrap_err();
        assert!(
            matches!(
                e,
                ScheduleError::Shape {
                    name: "phi_u",
                    expected_rows: 2,
                    expected_cols: 2,
                    ..
                }
            ),
            "{e:?}"
        );
    }
    for (rows, cols) in [(3, 2), (2, 3), (3, 4), (4, 3)] {
        let wrong = DMatrix::zeros(rows, cols);
        let e = pseudo_commutes(&eu, &wrong, &s).unwrap_err();
        assert!(
            matches!(
                e,
                ScheduleError::Shape {
                    name: "phi_y",
                    expected_rows: 3,
                    expected_cols: 3,
                    ..
                }
            ),
            "{e:?}"
        );
    }
    assert!(pseudo_commutes(&eu, &ey, &s).is_ok());
}
