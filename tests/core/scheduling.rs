//! Scheduling matrices: construction (both directions of lemma AS = SB), free-entry count,
//! activity, certified bounds.

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::scheduling::construction::{input_schedule_square, rank_case, RankCase};
use qsr_sched::scheduling::*;
use rand::Rng;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/scheduling.txt")
}

/// Null space of the linear map (Φ_u, Φ_y) ↦ Φ_yᵀS − SΦ_u, by eigenvectors of MᵀM (independent of the library).
fn null_pairs(s: &DMatrix<f64>) -> Vec<(DMatrix<f64>, DMatrix<f64>)> {
    let (ny, nu) = (s.nrows(), s.ncols());
    let cols = nu * nu + ny * ny;
    let mut m = DMatrix::zeros(ny * nu, cols);
    for idx in 0..cols {
        let mut x = nalgebra::DVector::zeros(cols);
        x[idx] = 1.0;
        let pu = DMatrix::from_column_slice(nu, nu, &x.as_slice()[..nu * nu]);
        let py = DMatrix::from_column_slice(ny, ny, &x.as_slice()[nu * nu..]);
        let img = py.transpose() * s - s * pu;
        m.set_column(idx, &nalgebra::DVector::from_column_slice(img.as_slice()));
    }
    let e = (m.transpose() * &m).symmetric_eigen();
    let scale = e.eigenvalues.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
    (0..cols)
        .filter(|&i| e.eigenvalues[i].abs() <= 1e-10 * scale)
        .map(|i| {
            let v = e.eigenvectors.column(i);
            (
                DMatrix::from_column_slice(nu, nu, &v.as_slice()[..nu * nu]),
                DMatrix::from_column_slice(ny, ny, &v.as_slice()[nu * nu..]),
            )
        })
        .collect()
}

/// Absolute round-trip tolerance of a well-conditioned $S$ (unit-scale blocks).
const ROUND_TRIP_ATOL: f64 = 1e-8;
/// Units of roundoff, times $\kappa(S)^2$, of the round trip pair → blocks → pair.
const ROUND_TRIP_COND_FACTOR: f64 = 64.0;

proptest! {
    #![proptest_config(cfg(128))]

    /// "If": every choice of free blocks gives a pseudo-commuting pair, and the blocks are recovered.
    #[test]
    fn construction_pseudo_commutes_and_round_trips(seed in any::<u64>(), nu in 1usize..=4, ny in 1usize..=4) {
        let mut g = rng(seed);
        let rank = g.gen_range(0..=nu.min(ny));
        let s = rank_matrix(&mut g, ny, nu, rank);
        let f = svd_factors(&s).unwrap();
        prop_assert_eq!(f.rank(), rank);
        let b = free_blocks(&mut g, nu, ny, rank, 1.0);
        prop_assert_eq!(b.len(), free_entry_count(nu, ny, rank));
        prop_assert_eq!(b.is_empty(), free_entry_count(nu, ny, rank) == 0);
        let (pu, py) = construct(&s, &b, Some(&f)).unwrap();
        prop_assert!(pseudo_commutes(&pu, &py, &s).unwrap().holds);
        let back = recover(&s, &pu, &py, Some(&f)).unwrap();
        for (x, y) in [(&back.z11, &b.z11), (&back.z21, &b.z21), (&back.z22, &b.z22), (&back.w21, &b.w21), (&back.w22, &b.w22)] {
            prop_assert!(x.iter().zip(y.iter()).all(|(p, q)| relative_eq!(*p, *q, epsilon = 1e-9, max_relative = 1e-8)));
        }
    }

    /// "Only if": every pseudo-commuting pair (a basis of the solution space, computed
    /// independently) is reproduced by its recovered blocks.
    #[test]
    fn every_pseudo_commuting_pair_has_blocks(seed in any::<u64>(), nu in 1usize..=3, ny in 1usize..=3) {
        let mut g = rng(seed);
        let rank = g.gen_range(0..=nu.min(ny));
        let s = rank_matrix(&mut g, ny, nu, rank);
        let f = svd_factors(&s).unwrap();
        let pairs = null_pairs(&s);
        prop_assert_eq!(pairs.len(), free_entry_count(nu, ny, rank));
        // The basis from the SVD of the map is accurate to u·κ(S) (its gap is σ_min(S)), and
        // the round trip applies Σ⁻¹(·)Σ once more: u·κ(S)², beside the old absolute 1e-8.
        let sv = s.singular_values();
        let (smax, smin) = (sv.max(), sv.iter().copied().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min));
        let kappa = if smin.is_finite() { smax / smin } else { 1.0 };
        let tol = ROUND_TRIP_ATOL.max(ROUND_TRIP_COND_FACTOR * f64::EPSILON * kappa * kappa);
        for (pu, py) in pairs {
            let b = recover(&s, &pu, &py, Some(&f)).unwrap();
            let (pu2, py2) = construct(&s, &b, Some(&f)).unwrap();
            let (eu, ey) = ((pu2 - &pu).abs().max(), (py2 - &py).abs().max());
            prop_assert!(eu < tol && ey < tol, "round trip {eu:e}, {ey:e} > {tol:e} (κ(S) = {kappa:e})");
        }
    }

    /// The count of free entries equals the dimension of the solution space (SVD rank of the map).
    #[test]
    fn free_entries_equal_solution_space_dimension(seed in any::<u64>(), nu in 1usize..=5, ny in 1usize..=5) {
        let mut g = rng(seed);
        let rank = g.gen_range(0..=nu.min(ny));
        let s = rank_matrix(&mut g, ny, nu, rank);
        prop_assert_eq!(solution_space_dimension(&s).unwrap(), free_entry_count(nu, ny, rank));
    }

    /// Certified bounds on polynomial schedules never underestimate a sup nor overestimate an inf.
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
    assert!(sb.exact && sb.certified_margin == 0.0);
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

#[test]
fn printed_construction_is_right_and_the_lemma_pattern_copied_is_wrong() {
    let mut g = rng(3);
    // S 3×2 of rank 1 with a non-trivial U, V.
    let s = rank_matrix(&mut g, 3, 2, 1);
    let f = svd_factors(&s).unwrap();
    let b = free_blocks(&mut g, 2, 3, 1, 1.0);
    let (pu, py) = construct(&s, &b, Some(&f)).unwrap();
    assert!(pseudo_commutes(&pu, &py, &s).unwrap().holds);
    // Copying the lemma's A pattern for Φ_y (zero block lower left, Σ Z11 Σ⁻¹) fails.
    let r = f.rank();
    let mut wrong = DMatrix::zeros(3, 3);
    for i in 0..r {
        for j in 0..r {
            wrong[(i, j)] = f.sigma1[i] * b.z11[(i, j)] / f.sigma1[j];
        }
    }
    wrong
        .view_mut((0, r), (r, 3 - r))
        .copy_from(&b.w21.transpose());
    wrong.view_mut((r, r), (3 - r, 3 - r)).copy_from(&b.w22);
    let py_wrong = &f.u * wrong * f.u.transpose();
    assert!(!pseudo_commutes(&pu, &py_wrong, &s).unwrap().holds);
    // ... while it is right for A = Φ_yᵀ.
    assert!(
        pseudo_commutes(&pu, &py_wrong.transpose(), &s)
            .unwrap()
            .holds
    );
}

#[test]
fn square_and_scalar_identity_cases() {
    let mut g = rng(5);
    let s = randn(&mut g, 3, 3) + DMatrix::identity(3, 3) * 3.0;
    assert_eq!(rank_case(&s).unwrap().1, RankCase::SquareFullRank);
    let py = randn(&mut g, 3, 3);
    let pu = input_schedule_square(&s, &py).unwrap();
    assert!(pseudo_commutes(&pu, &py, &s).unwrap().holds);
    // Similarity preserves eigenvalues: Φ_u full rank iff Φ_y is.
    assert_eq!(numerical_rank(&pu), numerical_rank(&py));
    let c = DMatrix::identity(3, 3) * -0.7;
    assert_eq!(rank_case(&c).unwrap().1, RankCase::ScalarIdentity);
    let pu = input_schedule_square(&c, &py).unwrap();
    assert!((pu - py.transpose()).abs().max() < 1e-12);
    assert!(input_schedule_square(&rank_matrix(&mut g, 3, 3, 2), &py).is_err());
    assert_eq!(rank_case(&DMatrix::zeros(2, 3)).unwrap().1, RankCase::Zero);
    assert_eq!(
        rank_case(&randn(&mut g, 2, 3)).unwrap().1,
        RankCase::FullRowRank
    );
    assert_eq!(
        rank_case(&randn(&mut g, 3, 2)).unwrap().1,
        RankCase::FullColumnRank
    );
    assert_eq!(
        rank_case(&rank_matrix(&mut g, 3, 3, 1)).unwrap().1,
        RankCase::RankDeficient
    );
}

#[test]
fn full_rank_s_with_nu_lt_ny_allows_zero_input_schedule() {
    // Paper (after eqn:QSR_delta_i): "If S_i is full rank and n_u ≤ n_y, ... σ̄_u,i > 0".
    // False for n_u < n_y: S full column rank, Φ_u = 0, Φ_y ≠ 0 pseudo-commute.
    let s = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
    let f = svd_factors(&s).unwrap();
    let mut b = FreeBlocks::zeros(1, 2, 1);
    b.w22[(0, 0)] = 1.0;
    let (pu, py) = construct(&s, &b, Some(&f)).unwrap();
    assert!(pu.abs().max() == 0.0 && py.abs().max() > 0.5);
    assert!(pseudo_commutes(&pu, &py, &s).unwrap().holds);
    // True for square invertible S: Φ_u = 0 forces Φ_y = 0.
    let sq = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 0.0, 1.0]);
    assert_eq!(solution_space_dimension(&sq).unwrap(), 4);
    let py0 = DMatrix::zeros(2, 2);
    assert!(input_schedule_square(&sq, &py0).unwrap().abs().max() == 0.0);
}

#[test]
fn activity_and_f_sets() {
    let t = vec![0.0, 1.0, 2.0];
    let a = Schedule::Sampled(
        SampledSchedule::new(
            t.clone(),
            vec![DMatrix::identity(2, 2), DMatrix::zeros(2, 2)],
        )
        .unwrap(),
    );
    let b = Schedule::Sampled(
        SampledSchedule::new(
            t.clone(),
            vec![
                DMatrix::zeros(2, 2),
                DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
            ],
        )
        .unwrap(),
    );
    let act = activity(&[&a, &b], &BoundSettings::default()).unwrap();
    assert!(act.active && !act.strongly_active && act.exact);
    assert_eq!(act.not_strongly_active_at, Some(1.0));
    let i = DMatrix::<f64>::identity(2, 2);
    let z = DMatrix::<f64>::zeros(2, 2);
    assert_eq!(full_rank_set(&[&i, &z, &(&i * 1e-3)]), vec![0, 2]);
    // A tiny but nonzero schedule is rank zero for the named tolerance (absolute floor).
    assert_eq!(numerical_rank(&(&i * 1e-14)), 0);
    let c = Schedule::Sampled(SampledSchedule::new(t, vec![z.clone(), z]).unwrap());
    assert!(!activity(&[&c], &BoundSettings::default()).unwrap().active);
}

#[test]
fn errors_name_the_argument() {
    let e = SampledSchedule::new(
        vec![0.0, 1.0],
        vec![DMatrix::identity(2, 2), DMatrix::identity(2, 2)],
    )
    .unwrap_err();
    assert!(matches!(e, ScheduleError::Count { .. }));
    let e = SampledSchedule::new(vec![0.0, 0.0], vec![DMatrix::identity(2, 2)]).unwrap_err();
    assert!(matches!(e, ScheduleError::Grid { name: "times", .. }));
    let e = pseudo_commutes(
        &DMatrix::identity(2, 2),
        &DMatrix::identity(3, 3),
        &DMatrix::zeros(2, 2),
    )
    .unwrap_err();
    assert!(matches!(e, ScheduleError::Shape { name: "phi_y", .. }));
    let e = recover(
        &DMatrix::identity(2, 2),
        &DMatrix::identity(2, 2),
        &(DMatrix::identity(2, 2) * 2.0),
        None,
    )
    .unwrap_err();
    assert!(matches!(e, ScheduleError::NotPseudoCommuting { .. }));
    // A Lipschitz constant must be finite and ≥ 0: NaN, ∞ and a negative value are refused by
    // name, 0 (a constant schedule) is accepted.
    for bad in [f64::NAN, f64::INFINITY, -1.0] {
        let e = Schedule::closure(1, 0.0, 1.0, bad, |_| DMatrix::identity(1, 1)).unwrap_err();
        assert!(
            matches!(
                e,
                ScheduleError::Parameter {
                    name: "lipschitz",
                    ..
                }
            ),
            "{bad}: {e:?}"
        );
    }
    assert!(Schedule::closure(1, 0.0, 1.0, 0.0, |_| DMatrix::identity(1, 1)).is_ok());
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
        prop_assert!(b.exact && b.certified_margin == 0.0);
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

    /// rank_case matches rank(S) for every shape (tall, wide, square; full rank, rank-deficient,
    /// zero) and names the case of the construction that the shape and rank select.
    #[test]
    fn rank_case_matches_rank_for_every_shape(seed in any::<u64>(), nu in 1usize..=5, ny in 1usize..=5) {
        let mut g = rng(seed);
        for rank in 0..=nu.min(ny) {
            let s = rank_matrix(&mut g, ny, nu, rank);
            let (r, case) = rank_case(&s).unwrap();
            prop_assert_eq!(r, rank);
            let want = if rank == 0 {
                RankCase::Zero
            } else if ny == nu && rank == nu {
                // A nonzero 1×1 S is c·1; a random larger one is not.
                if nu == 1 { RankCase::ScalarIdentity } else { RankCase::SquareFullRank }
            } else if rank == ny && ny < nu {
                RankCase::FullRowRank
            } else if rank == nu && nu < ny {
                RankCase::FullColumnRank
            } else {
                RankCase::RankDeficient
            };
            prop_assert_eq!(case, want, "S {}×{} of rank {}", ny, nu, rank);
            prop_assert_eq!(svd_factors(&s).unwrap().rank(), rank);
        }
        let c = g.gen_range(0.1..3.0) * if g.gen_bool(0.5) { 1.0 } else { -1.0 };
        prop_assert_eq!(rank_case(&(DMatrix::identity(nu, nu) * c)).unwrap(), (nu, RankCase::ScalarIdentity));
    }
}

/// The horizon of a schedule is $(t_0, t_K)$ of its grid, break points or closure interval, and
/// its break points are the grid.
#[test]
fn horizon_is_the_first_and_last_time() {
    let sampled = Schedule::Sampled(
        SampledSchedule::constant(vec![0.5, 1.0, 4.0], DMatrix::identity(2, 2)).unwrap(),
    );
    assert_eq!(sampled.horizon(), (0.5, 4.0));
    assert_eq!(sampled.breakpoints(), vec![0.5, 1.0, 4.0]);
    let poly =
        Schedule::Polynomial(PolySchedule::scalar(vec![-2.0, 3.0], &[vec![1.0, 0.5]], 1).unwrap());
    assert_eq!(poly.horizon(), (-2.0, 3.0));
    let closure = Schedule::closure(1, 2.0, 7.0, 0.0, |_| DMatrix::identity(1, 1)).unwrap();
    assert_eq!(closure.horizon(), (2.0, 7.0));
    // The midpoint sampling must stay inside the horizon (at either end), and may cover part of it.
    assert!(poly.sample_midpoints(&[-2.0, 0.0, 3.0]).is_ok());
    assert!(poly.sample_midpoints(&[-3.0, 0.0, 3.0]).is_err());
    assert!(poly.sample_midpoints(&[-2.0, 0.0, 4.0]).is_err());
    assert!(poly.sample_midpoints(&[-1.0, 0.0, 2.0]).is_ok());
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

/// User factors are accepted only if they reproduce $S = U\operatorname{diag}(\Sigma_1, 0)V^\top$
/// to rounding: the exact SVD factors of a rank-1 $S$ pass, and the same with $\Sigma_1$ off by
/// a relative $10^{-6}$ (an error of $10^{-6}\|S\|$, far above rounding and far below
/// $\|S\|$) are refused, naming the field `factors`, for $S$ scaled by $10^{-4}$, 1 and $10^4$.
#[test]
fn user_factors_must_reproduce_s_to_rounding() {
    let mut g = rng(11);
    let s = rank_matrix(&mut g, 3, 2, 1);
    let f = svd_factors(&s).unwrap();
    let b = free_blocks(&mut g, 2, 3, 1, 1.0);
    // The same at every scale of S (the tolerance is relative to ‖S‖).
    for k in [1e-4, 1.0, 1e4] {
        let sk = &s * k;
        let fk = svd_factors(&sk).unwrap();
        assert!(construct(&sk, &b, Some(&fk)).is_ok(), "k = {k}");
        let mut off = fk.clone();
        off.sigma1[0] *= 1.0 + 1e-6;
        match construct(&sk, &b, Some(&off)) {
            Err(ScheduleError::Parameter { name, reason }) => {
                assert_eq!(name, "factors", "{reason}");
            }
            other => panic!("k = {k}: factors off by 1e-6 accepted: {other:?}"),
        }
    }
    // Orthogonality is required to 10·RANK_RTOL·max(n_u, n_y) entrywise in UᵀU − I and VᵀV − I:
    // tilting a column outside the rank (U's last, V's column 1, so S is still reproduced) by a
    // neighbour times half of that passes, by twice that is refused naming the factor.
    let orth_tol = 10.0 * qsr_sched::tolerance::scaled(qsr_sched::tolerance::RANK_RTOL, 1.0, 3);
    for (name_want, from, to) in [("factors.u", 1, 2), ("factors.v", 0, 1)] {
        for (eps, ok) in [(0.5 * orth_tol, true), (2.0 * orth_tol, false)] {
            let mut tilted = f.clone();
            let m = if name_want == "factors.u" {
                &mut tilted.u
            } else {
                &mut tilted.v
            };
            let neighbour = m.column(from).into_owned();
            let mut col = m.column_mut(to);
            col += neighbour * eps;
            match construct(&s, &b, Some(&tilted)) {
                Ok(_) => assert!(ok, "{name_want}: tilt {eps:e} accepted"),
                Err(ScheduleError::Parameter { name, .. }) => {
                    assert!(!ok && name == name_want, "tilt {eps:e} refused as {name}")
                }
                Err(e) => panic!("{e:?}"),
            }
        }
    }
    // U must be n_y × n_y and V n_u × n_u: one wrong dimension is enough to be refused, by
    // the name of the factor and the accepted shape.
    for (which, rows, cols) in [("u", 3, 2), ("u", 2, 3), ("v", 2, 3), ("v", 3, 2)] {
        let mut bad = f.clone();
        let m = DMatrix::zeros(rows, cols);
        let (want_name, want) = if which == "u" {
            bad.u = m;
            ("factors.u", (3, 3))
        } else {
            bad.v = m;
            ("factors.v", (2, 2))
        };
        let err = construct(&s, &b, Some(&bad)).unwrap_err();
        assert!(
            matches!(err, ScheduleError::Shape { name, expected_rows, expected_cols, .. }
                if name == want_name && (expected_rows, expected_cols) == want),
            "{which} {rows}×{cols}: {err:?}"
        );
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
