//! Scheduling matrices: construction (both directions of lemma AS = SB), free-entry count,
//! activity, the rank cases, user factors (the certified bounds: `scheduling_bounds`).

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
    assert!(approx::abs_diff_eq!(pu.abs().max(), 0.0, epsilon = 0.0) && py.abs().max() > 0.5);
    assert!(pseudo_commutes(&pu, &py, &s).unwrap().holds);
    // True for square invertible S: Φ_u = 0 forces Φ_y = 0.
    let sq = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 0.0, 1.0]);
    assert_eq!(solution_space_dimension(&sq).unwrap(), 4);
    let py0 = DMatrix::zeros(2, 2);
    assert!(approx::abs_diff_eq!(
        input_schedule_square(&sq, &py0).unwrap().abs().max(),
        0.0,
        epsilon = 0.0
    ));
}

/// Activity on sampled schedules: $\Phi_a = (I, 0)$, $\Phi_b = (0, \operatorname{diag}(1, 0))$
/// on $[0, 1), [1, 2)$ are active everywhere but not strongly active at $t = 1$ (no full-rank
/// matrix there), decided exactly; with $\Phi_c = \operatorname{diag}(1, 0)$ first and
/// $\Phi_d = I$ second at every sample, a full-rank matrix after a rank-deficient one makes
/// $\mathcal F(t) \ne \varnothing$ (strongly active). `full_rank_set` lists the full-rank
/// matrices; an all-zero schedule is inactive.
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
    assert_eq!(
        act.not_strongly_active_at.map(f64::to_bits),
        Some(1.0f64.to_bits())
    );
    let i = DMatrix::<f64>::identity(2, 2);
    let z = DMatrix::<f64>::zeros(2, 2);
    assert_eq!(full_rank_set(&[&i, &z, &(&i * 1e-3)]), vec![0, 2]);
    // A tiny but nonzero schedule is rank zero for the named tolerance (absolute floor).
    assert_eq!(numerical_rank(&(&i * 1e-14)), 0);
    let e11 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
    let sampled = |m: &DMatrix<f64>| {
        Schedule::Sampled(SampledSchedule::new(t.clone(), vec![m.clone(), m.clone()]).unwrap())
    };
    let act = activity(&[&sampled(&e11), &sampled(&i)], &BoundSettings::default()).unwrap();
    assert!(act.active && act.strongly_active && act.exact, "{act:?}");
    assert!(act.inactive_at.is_none() && act.not_strongly_active_at.is_none());
    let c = Schedule::Sampled(SampledSchedule::new(t, vec![z.clone(), z]).unwrap());
    assert!(!activity(&[&c], &BoundSettings::default()).unwrap().active);
}

/// Activity of polynomial schedules (the scanned path): $\Phi_a(t) = tI$, $\Phi_b = 0$ on
/// $[0, 2]$ are all zero at $t = 0$ (inactive and not strongly active there, first seen at the
/// left end); $\Phi_a + I$ is full rank everywhere; $\operatorname{diag}(1, 0)(t + 1)$ alone is
/// active but never full rank. The verdicts are exact only where every piece is constant.
#[test]
fn polynomial_schedules_are_scanned_for_activity() {
    let i = DMatrix::<f64>::identity(2, 2);
    let z = DMatrix::<f64>::zeros(2, 2);
    let poly = |c0: &DMatrix<f64>, c1: &DMatrix<f64>| {
        Schedule::Polynomial(
            PolySchedule::new(vec![0.0, 2.0], vec![vec![c0.clone(), c1.clone()]]).unwrap(),
        )
    };
    let settings = BoundSettings::default();
    let (ramp, zero) = (poly(&z, &i), poly(&z, &z));
    let act = activity(&[&ramp, &zero], &settings).unwrap();
    assert!(!act.active && !act.strongly_active && !act.exact, "{act:?}");
    let bits = |t: Option<f64>| t.map(f64::to_bits);
    assert_eq!(bits(act.inactive_at), Some(0.0f64.to_bits()));
    assert_eq!(bits(act.not_strongly_active_at), Some(0.0f64.to_bits()));
    let act = activity(&[&poly(&i, &i), &zero], &settings).unwrap();
    assert!(act.active && act.strongly_active, "{act:?}");
    assert!(act.inactive_at.is_none() && act.not_strongly_active_at.is_none());
    let e11 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
    let act = activity(&[&poly(&e11, &e11)], &settings).unwrap();
    assert!(act.active && !act.strongly_active && !act.exact, "{act:?}");
    assert!(act.inactive_at.is_none());
    // A constant piece is decided exactly (its Lipschitz bound is 0).
    let act = activity(&[&poly(&e11, &z)], &settings).unwrap();
    assert!(act.active && !act.strongly_active && act.exact, "{act:?}");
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

proptest! {
    #![proptest_config(cfg(64))]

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

/// The horizon of a schedule is $(t_0, t_K)$ of its grid, break points or closure interval (a
/// closure's size, horizon and Lipschitz constant read back), and its break points are the grid.
#[test]
fn horizon_is_the_first_and_last_time() {
    let bits2 = |(a, b): (f64, f64)| (a.to_bits(), b.to_bits());
    let sampled = Schedule::Sampled(
        SampledSchedule::constant(vec![0.5, 1.0, 4.0], DMatrix::identity(2, 2)).unwrap(),
    );
    assert_eq!(bits2(sampled.horizon()), bits2((0.5, 4.0)));
    assert!(approx::abs_diff_eq!(
        sampled.breakpoints().as_slice(),
        [0.5, 1.0, 4.0].as_slice(),
        epsilon = 0.0
    ));
    let poly =
        Schedule::Polynomial(PolySchedule::scalar(vec![-2.0, 3.0], &[vec![1.0, 0.5]], 1).unwrap());
    assert_eq!(bits2(poly.horizon()), bits2((-2.0, 3.0)));
    let closure = Schedule::closure(1, 2.0, 7.0, 0.0, |_| DMatrix::identity(1, 1)).unwrap();
    assert_eq!(bits2(closure.horizon()), bits2((2.0, 7.0)));
    // The closure's own accessors read back what it was built with.
    let Schedule::Closure(lip) =
        Schedule::closure(3, -1.5, 0.25, 2.0, |_| DMatrix::identity(3, 3)).unwrap()
    else {
        panic!("a closure schedule")
    };
    assert_eq!(
        (lip.n(), bits2(lip.horizon()), lip.lipschitz().to_bits()),
        (3, bits2((-1.5, 0.25)), 2.0f64.to_bits())
    );
    // The midpoint sampling must stay inside the horizon (at either end), and may cover part of it.
    assert!(poly.sample_midpoints(&[-2.0, 0.0, 3.0]).is_ok());
    assert!(poly.sample_midpoints(&[-3.0, 0.0, 3.0]).is_err());
    assert!(poly.sample_midpoints(&[-2.0, 0.0, 4.0]).is_err());
    // Each interval holds the schedule's value at its midpoint: Φ(t) = 1 + (t + 2)/2 at −1/2 and 1.
    let mid = poly.sample_midpoints(&[-1.0, 0.0, 2.0]).unwrap();
    let held: Vec<f64> = mid.values().iter().map(|v| v[(0, 0)]).collect();
    assert!(approx::abs_diff_eq!(
        held.as_slice(),
        [1.75, 2.5].as_slice(),
        epsilon = 0.0
    ));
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

/// The orthogonality test of user factors is strict at its tolerance: for
/// $S = \begin{bmatrix}2 & 0\\0 & 0\\0 & 0\end{bmatrix}$ with $U = I_3$, $V = I_2$, tilting a
/// column outside the rank by exactly the tolerance times the unit vector before it makes
/// $\max|U^\top U - I|$ (or $V$'s) equal to the tolerance exactly (the cross term is the tilt
/// itself, its square is below rounding of 1), which passes; the next float above is refused,
/// naming the factor.
#[test]
fn user_factors_are_orthogonal_up_to_their_tolerance_inclusive() {
    let mut g = rng(13);
    let s = DMatrix::from_row_slice(3, 2, &[2.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let b = free_blocks(&mut g, 2, 3, 1, 1.0);
    let exact = SvdFactors {
        u: DMatrix::identity(3, 3),
        sigma1: vec![2.0],
        v: DMatrix::identity(2, 2),
    };
    assert!(construct(&s, &b, Some(&exact)).is_ok());
    let orth_tol = 10.0 * qsr_sched::tolerance::scaled(qsr_sched::tolerance::RANK_RTOL, 1.0, 3);
    for (name_want, from, to) in [("factors.u", 1, 2), ("factors.v", 0, 1)] {
        for (eps, ok) in [(orth_tol, true), (orth_tol.next_up(), false)] {
            let mut tilted = exact.clone();
            let m = if name_want == "factors.u" {
                &mut tilted.u
            } else {
                &mut tilted.v
            };
            m[(from, to)] = eps;
            match construct(&s, &b, Some(&tilted)) {
                Ok(_) => assert!(ok, "{name_want}: tilt {eps:e} accepted"),
                Err(ScheduleError::Parameter { name, .. }) => {
                    assert!(!ok && name == name_want, "tilt {eps:e} refused as {name}")
                }
                Err(e) => panic!("{e:?}"),
            }
        }
    }
}

/// $\Sigma_1$ holds the $\varrho$ *positive* singular values: factors of a rank-1 $S$ that list a
/// second value 0 reproduce $S$ exactly but claim rank 2, and are refused naming
/// `factors.sigma1`, as are a negative and a NaN value.
#[test]
fn user_factors_with_a_zero_singular_value_are_refused() {
    let mut g = rng(12);
    let s = rank_matrix(&mut g, 3, 2, 1);
    let b = free_blocks(&mut g, 2, 3, 2, 1.0);
    for extra in [0.0, -1.0, f64::NAN] {
        let mut f = svd_factors(&s).unwrap();
        f.sigma1.push(extra);
        match construct(&s, &b, Some(&f)) {
            Err(ScheduleError::Parameter { name, .. }) => assert_eq!(name, "factors.sigma1"),
            other => panic!("σ = {extra}: {other:?}"),
        }
    }
}
