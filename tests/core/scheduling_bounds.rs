//! Certified bounds of scheduling matrices: $\bar\sigma$, $\underline\nu$, their sums and
//! $\bar\sigma_\Psi$ on sampled (exact) and polynomial (certified margin) schedules.

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::scheduling::*;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/scheduling.txt")
}

proptest! {
    #![proptest_config(cfg(128))]

    /// Certified bounds on polynomial schedules never underestimate a sup nor overestimate an inf,
    /// and none of them claims to be exact (each schedule varies on every piece).
    #[test]
    fn polynomial_bounds_are_certified(seed in any::<u64>(), n in 1usize..=3, pieces in 1usize..=3, cells in 1usize..=16) {
        let mut g = rng(seed);
        let breaks = grid(&mut g, pieces);
        let coeffs: Vec<Vec<DMatrix<f64>>> = (0..pieces).map(|_| (0..5).map(|j| randn(&mut g, n, n) * (2.0f64).powi(-j)).collect()).collect();
        let p = PolySchedule::new(breaks.clone(), coeffs).unwrap();
        let sch = Schedule::Polynomial(p.clone());
        let set = BoundSettings { cells_per_piece: cells };
        let sb = sigma_bar(&sch, &set).unwrap();
        let nb = nu_bar(&sch, &set).unwrap();
        let sq = sigma_bar_sum(&[&sch, &sch], &set).unwrap();
        let nq = nu_bar_sum(&[&sch], &set).unwrap();
        prop_assert!(!sb.exact && sb.certified_margin >= 0.0);
        for (name, b) in [("ν̄", &nb), ("Σσ̄²", &sq), ("Σν̄²", &nq)] {
            prop_assert!(!b.exact && b.certified_margin >= 0.0, "{name}: {b:?}");
        }
        let (t0, t1) = (breaks[0], breaks[pieces]);
        for i in 0..=4000 {
            let t = t0 + (t1 - t0) * i as f64 / 4000.0;
            let sv = p.eval(t).svd(false, false).singular_values;
            let (mx, mn) = (sv.max(), sv.min());
            prop_assert!(mx <= sb.value + 1e-12);
            prop_assert!(mn >= nb.value - 1e-12);
            prop_assert!(2.0 * mx * mx <= sq.value + 1e-12);
            prop_assert!(mn * mn >= nq.value - 1e-12);
        }
    }
}

#[test]
fn sampled_bounds_are_exact() {
    let t = vec![0.0, 1.0, 2.0, 3.0];
    let vals = vec![
        DMatrix::from_row_slice(2, 2, &[3.0, 0.0, 0.0, 1.0]),
        DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 2.0]),
        DMatrix::identity(2, 2) * 0.25,
    ];
    let sch = Schedule::Sampled(SampledSchedule::new(t, vals).unwrap());
    let b = BoundSettings::default();
    let sb = sigma_bar(&sch, &b).unwrap();
    assert!(sb.exact && approx::abs_diff_eq!(sb.certified_margin, 0.0, epsilon = 0.0));
    assert!(relative_eq!(
        sb.value,
        3.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    assert!(relative_eq!(
        nu_bar(&sch, &b).unwrap().value,
        0.25,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    assert!(relative_eq!(
        sigma_bar_sum(&[&sch, &sch], &b).unwrap().value,
        18.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    assert!(relative_eq!(
        sigma_bar_psi(&[&sch, &sch], &b).unwrap().value,
        3.0 * 2f64.sqrt(),
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
}

#[test]
fn margin_shrinks_with_resolution() {
    let p = PolySchedule::scalar(vec![0.0, 2.0], &[vec![0.0, 1.0, 0.0, 0.0, -0.1]], 1).unwrap();
    let sch = Schedule::Polynomial(p);
    let coarse = sigma_bar(&sch, &BoundSettings { cells_per_piece: 4 }).unwrap();
    let fine = sigma_bar(
        &sch,
        &BoundSettings {
            cells_per_piece: 256,
        },
    )
    .unwrap();
    assert!(fine.certified_margin < coarse.certified_margin / 10.0);
    assert!(fine.value <= coarse.value);
}

/// $\|C\|_2$ by an SVD of the test's own (nalgebra), independent of the library's routines.
fn spec(m: &DMatrix<f64>) -> f64 {
    m.clone().svd(false, false).singular_values.max()
}

/// The stated derivative bound of piece coefficients on $[0, h]$: $\sum_j j\|C_j\|_2h^{j-1}$.
fn stated_lipschitz(coeffs: &[DMatrix<f64>], h: f64) -> f64 {
    coeffs
        .iter()
        .enumerate()
        .skip(1)
        .map(|(j, c)| j as f64 * spec(c) * h.powi(j as i32 - 1))
        .sum()
}

proptest! {
    #![proptest_config(cfg(64))]

    /// On one polynomial piece cut into one cell, the certified σ̄ is the larger end-point
    /// σ_max plus $\tfrac h2\sum_j j\|C_j\|_2h^{j-1}$, that derivative bound is ≥ every
    /// finite-difference estimate of $\|\Phi'\|_2$, and σ̄ − margin ≤ sup σ_max(Φ(t)) ≤ σ̄.
    #[test]
    fn one_cell_margin_is_the_stated_derivative_bound(seed in any::<u64>(), n in 1usize..=4, deg in 1usize..=5, h in 0.2..3.0f64) {
        let mut g = rng(seed);
        let coeffs: Vec<DMatrix<f64>> = (0..=deg).map(|j| randn(&mut g, n, n) * 1.5f64.powi(-(j as i32))).collect();
        let p = PolySchedule::new(vec![1.0, 1.0 + h], vec![coeffs.clone()]).unwrap();
        let sch = Schedule::Polynomial(p.clone());
        let sb = sigma_bar(&sch, &BoundSettings { cells_per_piece: 1 }).unwrap();
        let l = stated_lipschitz(&coeffs, h);
        let ends = spec(&p.eval(1.0)).max(spec(&p.eval(1.0 + h)));
        prop_assert!(relative_eq!(sb.value, ends + 0.5 * h * l, epsilon = 1e-12, max_relative = 1e-10));
        prop_assert!(relative_eq!(sb.certified_margin, 0.5 * h * l, epsilon = 1e-12, max_relative = 1e-9));
        let m = 2000;
        let mut sup = 0.0f64;
        for i in 0..=m {
            let t = 1.0 + h * i as f64 / m as f64;
            sup = sup.max(spec(&p.eval(t)));
            if i < m {
                let dt = h / m as f64;
                let fd = spec(&((p.eval(t + dt) - p.eval(t)) / dt));
                prop_assert!(fd <= l * (1.0 + 1e-9) + 1e-12, "finite difference {} > bound {}", fd, l);
            }
        }
        prop_assert!(sup <= sb.value + 1e-12);
        prop_assert!(sb.value - sb.certified_margin <= sup + 1e-12);
    }

    /// The same on the second piece of a two-piece schedule whose first piece is a small
    /// constant: each cell's margin is its own piece's stated derivative bound,
    /// $\bar\sigma = \max(\|C\|_2, \text{end points} + \tfrac h2 L_2)$.
    #[test]
    fn a_later_piece_has_its_own_derivative_margin(seed in any::<u64>(), n in 1usize..=3, deg in 1usize..=4, h in 0.2..2.0f64) {
        let mut g = rng(seed);
        let coeffs: Vec<DMatrix<f64>> = (0..=deg).map(|j| randn(&mut g, n, n) * 1.5f64.powi(-(j as i32))).collect();
        let small = DMatrix::identity(n, n) * 1e-3;
        let p = PolySchedule::new(vec![0.0, 1.0, 1.0 + h], vec![vec![small.clone()], coeffs.clone()]).unwrap();
        let sb = sigma_bar(&Schedule::Polynomial(p.clone()), &BoundSettings { cells_per_piece: 1 }).unwrap();
        let second = spec(&p.eval(1.0)).max(spec(&p.eval(1.0 + h))) + 0.5 * h * stated_lipschitz(&coeffs, h);
        prop_assert!(relative_eq!(sb.value, second.max(spec(&small)), epsilon = 1e-12, max_relative = 1e-10), "{} vs {}", sb.value, second);
    }

    /// The certified ν̄ of one polynomial cell is $\max(0, \min$ end-point $\sigma_{\min} -
    /// \tfrac h2 L)$ with the stated $L$, hence ≤ inf σ_min(Φ(t)).
    #[test]
    fn one_cell_nu_bar_subtracts_the_stated_margin(seed in any::<u64>(), n in 1usize..=3, h in 0.05..0.5f64) {
        let mut g = rng(seed);
        let c0 = DMatrix::identity(n, n) * 3.0 + randn(&mut g, n, n) * 0.3;
        let coeffs = vec![c0, randn(&mut g, n, n), randn(&mut g, n, n) * 0.5];
        let p = PolySchedule::new(vec![0.0, h], vec![coeffs.clone()]).unwrap();
        let nb = nu_bar(&Schedule::Polynomial(p.clone()), &BoundSettings { cells_per_piece: 1 }).unwrap();
        let smin = |m: &DMatrix<f64>| m.clone().svd(false, false).singular_values.min();
        let lo = smin(&p.eval(0.0)).min(smin(&p.eval(h)));
        let want = (lo - 0.5 * h * stated_lipschitz(&coeffs, h)).max(0.0);
        prop_assert!(relative_eq!(nb.value, want, epsilon = 1e-12, max_relative = 1e-10));
        for i in 0..=200 {
            prop_assert!(smin(&p.eval(h * i as f64 / 200.0)) >= nb.value - 1e-12);
        }
    }

    /// On sampled schedules on one grid, σ̄_Ψ is exactly $\max_k\sigma_{\max}([\Phi_{1,k}\cdots
    /// \Phi_{N,k}])$ (computed here by an SVD of the block row).
    #[test]
    fn sampled_sigma_bar_psi_is_the_block_row_maximum(seed in any::<u64>(), n in 1usize..=4, big_n in 1usize..=6, k in 1usize..=12) {
        let mut g = rng(seed);
        let times = grid(&mut g, k);
        let schedules: Vec<Schedule> = (0..big_n)
            .map(|_| Schedule::Sampled(SampledSchedule::new(times.clone(), (0..k).map(|_| randn(&mut g, n, n)).collect()).unwrap()))
            .collect();
        let refs: Vec<&Schedule> = schedules.iter().collect();
        let b = sigma_bar_psi(&refs, &BoundSettings::default()).unwrap();
        let mut want = 0.0f64;
        for idx in 0..k {
            let mut row = DMatrix::zeros(n, n * big_n);
            for (i, s) in schedules.iter().enumerate() {
                row.view_mut((0, i * n), (n, n)).copy_from(&s.eval(0.5 * (times[idx] + times[idx + 1])).unwrap());
            }
            want = want.max(spec(&row));
        }
        prop_assert!(b.exact && approx::abs_diff_eq!(b.certified_margin, 0.0, epsilon = 0.0));
        prop_assert!(relative_eq!(b.value, want, epsilon = 1e-12, max_relative = 1e-10));
    }

    /// For polynomial Φ_1..Φ_N on one cell, the margin of σ̄_Ψ is $\tfrac h2(\sum_iL_i^2)^{1/2}$
    /// with each $L_i$ the stated derivative bound, and σ̄_Ψ ≥ sup σ_max(Ψ(t)).
    #[test]
    fn one_cell_sigma_bar_psi_margin(seed in any::<u64>(), n in 1usize..=3, big_n in 2usize..=4, h in 0.2..2.0f64) {
        let mut g = rng(seed);
        let coeffs: Vec<Vec<DMatrix<f64>>> = (0..big_n).map(|_| (0..3).map(|_| randn(&mut g, n, n)).collect()).collect();
        let ps: Vec<PolySchedule> = coeffs.iter().map(|c| PolySchedule::new(vec![0.0, h], vec![c.clone()]).unwrap()).collect();
        let schedules: Vec<Schedule> = ps.iter().cloned().map(Schedule::Polynomial).collect();
        let refs: Vec<&Schedule> = schedules.iter().collect();
        let b = sigma_bar_psi(&refs, &BoundSettings { cells_per_piece: 1 }).unwrap();
        let l = coeffs.iter().map(|c| stated_lipschitz(c, h).powi(2)).sum::<f64>().sqrt();
        prop_assert!(relative_eq!(b.certified_margin, 0.5 * h * l, epsilon = 1e-12, max_relative = 1e-9));
        for i in 0..=400 {
            let t = h * i as f64 / 400.0;
            let mut row = DMatrix::zeros(n, n * big_n);
            for (j, p) in ps.iter().enumerate() {
                row.view_mut((0, j * n), (n, n)).copy_from(&p.eval(t));
            }
            prop_assert!(spec(&row) <= b.value + 1e-12);
        }
    }
}

/// The scalar schedule $f$ on $[0, 1]$ with Lipschitz constant `l`.
fn scalar(f: fn(f64) -> f64, l: f64) -> Schedule {
    Schedule::closure(1, 0.0, 1.0, l, move |t| DMatrix::from_element(1, 1, f(t))).unwrap()
}

/// The scalar schedules $\Phi_1(t) = 3(1 + t)$ and $\Phi_2(t) = 2 - t$ on $[0, 1]$, with their
/// Lipschitz constants 3 and 1.
fn linear_pair() -> (Schedule, Schedule) {
    (scalar(|t| 3.0 * (1.0 + t), 3.0), scalar(|t| 2.0 - t, 1.0))
}

/// [`linear_pair`] mirrored, $t \mapsto 1 - t$: the supremum 37 is at $t = 0$, the left end of
/// the first cell.
fn mirrored_linear_pair() -> (Schedule, Schedule) {
    (scalar(|t| 3.0 * (2.0 - t), 3.0), scalar(|t| 1.0 + t, 1.0))
}

/// The certified margin of $\bar\sigma$ sums is measured from an attained value: for
/// $\Phi_1(t) = 3(1 + t)$, $\Phi_2(t) = 2 - t$ on $[0, 1]$, $\sum_i\sigma_{\max}^2(\Phi_i(t)) =
/// 9(1 + t)^2 + (2 - t)^2$ is largest at $t = 1$, an evaluation point, so `value` −
/// `certified_margin` is that supremum, 37, and `value` ≥ 37 with a margin that shrinks with the
/// cells (about $1/m$); likewise for the mirrored pair, largest at $t = 0$.
#[test]
fn sigma_bar_sum_margin_is_measured_from_the_attained_supremum() {
    for ((a, b), cells) in [linear_pair(), mirrored_linear_pair()]
        .into_iter()
        .flat_map(|pair| [(pair.clone(), 16), (pair, 256)])
    {
        let set = BoundSettings {
            cells_per_piece: cells,
        };
        let s = sigma_bar_sum(&[&a, &b], &set).unwrap();
        assert!(s.value >= 37.0, "{s:?}");
        assert!(
            relative_eq!(s.value - s.certified_margin, 37.0, max_relative = 1e-12),
            "{s:?}"
        );
        assert!(s.certified_margin <= 400.0 / cells as f64, "{s:?}");
    }
}

/// The certified margin of $\underline\nu$ sums is measured from an attained value: for
/// $\Phi_1(t) = 3(1 + t)$, $\Phi_2(t) = 2 - t$ on $[0, 1]$, $\sum_i\sigma_{\min}^2(\Phi_i(t)) =
/// 9(1 + t)^2 + (2 - t)^2$ is least at $t = 0$ (its derivative $14 + 20t > 0$), an evaluation
/// point, so `value` + `certified_margin` is that infimum, 13, and `value` ≤ 13 with a margin
/// that shrinks with the cells.
#[test]
fn nu_bar_sum_margin_is_measured_from_the_attained_infimum() {
    let (a, b) = linear_pair();
    for cells in [16, 256] {
        let set = BoundSettings {
            cells_per_piece: cells,
        };
        let s = nu_bar_sum(&[&a, &b], &set).unwrap();
        assert!(s.value <= 13.0, "{s:?}");
        assert!(
            relative_eq!(s.value + s.certified_margin, 13.0, max_relative = 1e-12),
            "{s:?}"
        );
        assert!(s.certified_margin <= 400.0 / cells as f64, "{s:?}");
    }
}

/// The sampled σ̄_Ψ's pruning never drops a sample that raises the maximum, however little:
/// $\Phi_1 = (1, 1 + 4\cdot10^{-11})$, $\Phi_2 = 0$ on two intervals (a diagonal Gram matrix,
/// whose Gershgorin bound is exact) gives $1 + 4\cdot10^{-11}$, not the first sample's 1.
#[test]
fn sampled_sigma_bar_psi_keeps_a_slightly_larger_sample() {
    let times = vec![0.0, 1.0, 2.0];
    let one = |v: f64| DMatrix::from_element(1, 1, v);
    let top = 1.0 + 4e-11;
    let phi1 =
        Schedule::Sampled(SampledSchedule::new(times.clone(), vec![one(1.0), one(top)]).unwrap());
    let phi2 = Schedule::Sampled(SampledSchedule::new(times, vec![one(0.0), one(0.0)]).unwrap());
    let b = sigma_bar_psi(&[&phi1, &phi2], &BoundSettings::default()).unwrap();
    assert!(
        relative_eq!(b.value, top, epsilon = 0.0, max_relative = 1e-15),
        "{}",
        b.value
    );
}

/// Bounds over several schedules need one horizon: schedules on $[0, 2]$ and $[0, 3]$ (same
/// start) or on $[0, 2]$ and $[1, 2]$ (same end) are refused as incompatible, naming both
/// horizons; on $[0, 2]$ twice the bound is computed.
#[test]
fn schedules_on_different_horizons_are_refused() {
    let poly = |a: f64, b: f64| {
        Schedule::Polynomial(PolySchedule::scalar(vec![a, b], &[vec![1.0, 0.5]], 1).unwrap())
    };
    let base = poly(0.0, 2.0);
    for other in [poly(0.0, 3.0), poly(1.0, 2.0)] {
        let e = sigma_bar_sum(&[&base, &other], &BoundSettings::default()).unwrap_err();
        assert!(
            matches!(&e, ScheduleError::Incompatible { reason } if reason.contains("differ")),
            "{e}"
        );
    }
    assert!(sigma_bar_sum(&[&base, &poly(0.0, 2.0)], &BoundSettings::default()).is_ok());
}
