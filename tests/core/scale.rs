//! Scale: the certified bounds, the theorems and the pointwise checks are homogeneous under
//! exact powers of two, so that their answers do not depend on the units of the data; and
//! where a result cannot be computed to full precision in doubles (a product that would under-
//! or overflow) it is refused with a `Range` error, never returned wrong. With entries of
//! $10^{80}$ (which the command line accepts) the one-sided Jacobi SVD skipped its rotations,
//! and Theorem 2 returned $R = 2\cdot10^{160}$ where $\delta = 4\cdot10^{160}$.

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::checker::pointwise::{lemma2_pointwise, lemma3_pointwise, PointwiseReport};
use qsr_sched::scheduling::*;
use qsr_sched::theorems::*;
use qsr_sched::SupplyRate;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/scale.txt")
}

fn p2(k: i32) -> f64 {
    2f64.powi(k)
}

/// $2^k\Phi$ for a sampled or polynomial schedule.
fn scaled(s: &Schedule, k: i32) -> Schedule {
    match s {
        Schedule::Sampled(x) => Schedule::Sampled(
            SampledSchedule::new(
                x.times().to_vec(),
                x.values().iter().map(|v| v * p2(k)).collect(),
            )
            .unwrap(),
        ),
        Schedule::Polynomial(x) => Schedule::Polynomial(
            PolySchedule::new(
                x.breaks().to_vec(),
                x.pieces()
                    .iter()
                    .map(|p| p.iter().map(|c| c * p2(k)).collect())
                    .collect(),
            )
            .unwrap(),
        ),
        _ => unreachable!("only sampled and polynomial schedules are scaled here"),
    }
}

/// Subsystems with supplies $2^c(Q_i, S_i, R_i)$ and schedules $2^p(\Phi_{u,i}, \Phi_{y,i})$.
fn scaled_subs(subs: &[ScheduledSubsystem], c: i32, p: i32) -> Vec<ScheduledSubsystem> {
    subs.iter()
        .map(|s| ScheduledSubsystem {
            supply: SupplyRate::new(
                s.supply.q() * p2(c),
                s.supply.s() * p2(c),
                s.supply.r() * p2(c),
            )
            .unwrap(),
            phi_u: scaled(&s.phi_u, p),
            phi_y: scaled(&s.phi_y, p),
        })
        .collect()
}

/// $a = 2^kb$ up to rounding (relative $10^{-12}$, or both below $10^{-12}$ of `size`),
/// compared as $2^{-k}a$ against $b$ (in two steps, so that no power of two overflows).
fn same(a: f64, b: f64, k: i32, size: f64) -> bool {
    let back = a * p2(-k / 2) * p2(-(k - k / 2));
    relative_eq!(back, b, max_relative = 1e-12, epsilon = 1e-12 * size)
}

fn same_matrix(a: &DMatrix<f64>, b: &DMatrix<f64>, k: i32) -> bool {
    let size = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.iter().zip(b.iter()).all(|(x, y)| same(*x, *y, k, size))
}

fn same_supply(a: &SupplyRate, b: &SupplyRate, kq: i32, ks: i32, kr: i32) -> bool {
    same_matrix(a.q(), b.q(), kq) && same_matrix(a.s(), b.s(), ks) && same_matrix(a.r(), b.r(), kr)
}

fn is_range(e: &TheoremError) -> bool {
    matches!(
        e,
        TheoremError::Range { .. } | TheoremError::Schedule(ScheduleError::Range { .. })
    )
}

/// A random schedule on the grid `t`: sampled, or polynomial of degree 3 on each interval.
fn schedule(g: &mut R, n: usize, t: &[f64], poly: bool) -> Schedule {
    let (t, k) = (t.to_vec(), t.len() - 1);
    if poly {
        let pieces = (0..k)
            .map(|_| (0..4).map(|j| randn(g, n, n) * p2(-j)).collect())
            .collect();
        Schedule::Polynomial(PolySchedule::new(t, pieces).unwrap())
    } else {
        let vals = (0..k).map(|_| randn(g, n, n)).collect();
        Schedule::Sampled(SampledSchedule::new(t, vals).unwrap())
    }
}

fn refs(v: &[SampledSchedule]) -> Vec<&SampledSchedule> {
    v.iter().collect()
}

fn same_report(a: &PointwiseReport, b: &PointwiseReport) -> bool {
    a.holds == b.holds
        && a.worst_interval == b.worst_interval
        && relative_eq!(
            a.worst_relative,
            b.worst_relative,
            max_relative = 1e-9,
            epsilon = 1e-12
        )
}

proptest! {
    #![proptest_config(cfg(64))]

    /// The certified bounds are positively homogeneous: $\bar\sigma(2^k\Phi) = 2^k\bar\sigma(\Phi)$,
    /// likewise $\bar\nu$ and $\bar\sigma_\Psi$ for $|k| \le 1000$, and the sums of squares scale
    /// by $4^k$ for $|k| \le 400$, on sampled and polynomial schedules.
    #[test]
    fn the_bounds_are_homogeneous_in_powers_of_two(seed in any::<u64>(), n in 1usize..=4, k in 1usize..=5, poly in any::<bool>(), e in -1000i32..=1000) {
        let mut g = rng(seed);
        let t = grid(&mut g, k);
        let (a, b) = (schedule(&mut g, n, &t, poly), schedule(&mut g, n, &t, poly));
        let (sa, sb) = (scaled(&a, e), scaled(&b, e));
        let set = BoundSettings::default();
        let size = sigma_bar(&a, &set).unwrap().value;
        prop_assert!(same(sigma_bar(&sa, &set).unwrap().value, size, e, size));
        prop_assert!(same(nu_bar(&sa, &set).unwrap().value, nu_bar(&a, &set).unwrap().value, e, size));
        let psi = sigma_bar_psi(&[&a, &b], &set).unwrap().value;
        prop_assert!(same(sigma_bar_psi(&[&sa, &sb], &set).unwrap().value, psi, e, psi));
        if e.abs() > 400 {
            return Ok(());
        }
        let sq = sigma_bar_sum(&[&a, &b], &set).unwrap().value;
        prop_assert!(same(sigma_bar_sum(&[&sa, &sb], &set).unwrap().value, sq, 2 * e, sq));
        let nq = nu_bar_sum(&[&a, &b], &set).unwrap().value;
        prop_assert!(same(nu_bar_sum(&[&sa, &sb], &set).unwrap().value, nq, 2 * e, sq));
    }

    /// Beyond that range the sums of squares are refused, not returned under- or overflowed:
    /// for schedules $2^k\Phi$ with $2^k\bar\sigma(\Phi)$ below `SQUARES_MIN` or
    /// $4^k\bar\sigma(\Phi)^2$ above the largest double, `sigma_bar_sum` is a `Range` error, and
    /// `nu_bar_sum` is one too or (when $\bar\nu$ is small enough not to overflow) $4^k$ times the
    /// unscaled value.
    #[test]
    fn sums_of_squares_out_of_range_are_refused(seed in any::<u64>(), n in 1usize..=4, k in 1usize..=5, poly in any::<bool>(), e in prop_oneof![-1000i32..=-470, 530i32..=1000]) {
        let mut g = rng(seed);
        let t = grid(&mut g, k);
        let a = schedule(&mut g, n, &t, poly);
        let sa = scaled(&a, e);
        let set = BoundSettings::default();
        let size = sigma_bar(&a, &set).unwrap().value;
        prop_assume!(size > 1e-3 && size < 1e3);
        let range = |r: Result<Bound, ScheduleError>| matches!(r, Err(ScheduleError::Range { .. }));
        prop_assert!(range(sigma_bar_sum(&[&sa], &set)));
        let nq = nu_bar_sum(&[&a], &set).unwrap().value;
        match nu_bar_sum(&[&sa], &set) {
            Ok(b) => prop_assert!(e > 0 && same(b.value, nq, 2 * e, size * size), "{b:?}"),
            r => prop_assert!(range(r)),
        }
    }

    /// Theorems 1 and 2 are homogeneous in the data's scale: with supplies $2^c(Q_i,S_i,R_i)$ and
    /// schedules $2^p\Phi$, Theorem 2 concludes $(2^{c-2p}Q, 2^cS, 2^{c+2p}R)$ and Theorem 1
    /// $(2^cQ, 2^{c+2p}S, 2^{c+4p}R)$ with storage weights $2^{2p}w_i$, and both apply exactly
    /// when they do unscaled; for $|c|, |p| \le 40$, $p \ge -10$ (the rank floor of the
    /// activity test is absolute).
    #[test]
    fn the_theorems_are_homogeneous_in_powers_of_two(seed in any::<u64>(), n in 1usize..=3, nu in 1usize..=3, ny in 1usize..=3, k in 1usize..=4, c in -40i32..=40, p in -10i32..=40) {
        let i2 = theorem2_instance(seed, n, nu, ny, k, true, true);
        let (t2, s2) = (theorem2(&i2.subs, &TheoremSettings::default()).unwrap(), theorem2(&scaled_subs(&i2.subs, c, p), &TheoremSettings::default()).unwrap());
        prop_assert_eq!(t2.applies, s2.applies);
        if let (Some(a), Some(b)) = (&s2.conclusion, &t2.conclusion) {
            prop_assert!(same_supply(a, b, c - 2 * p, c, c + 2 * p), "{a:?} vs {b:?}");
        }
        let i1 = theorem1_instance(seed, n, nu, ny, k);
        let r = NuReading::InducedLowerBound;
        let (t1, s1) = (theorem1(&i1.subs, r, &TheoremSettings::default()).unwrap(), theorem1(&scaled_subs(&i1.subs, c, p), r, &TheoremSettings::default()).unwrap());
        prop_assert_eq!(t1.applies, s1.applies);
        if let (Some(a), Some(b)) = (&s1.conclusion, &t1.conclusion) {
            prop_assert!(same_supply(a, b, c, c + 2 * p, c + 4 * p), "{a:?} vs {b:?}");
            let (wa, wb) = (s1.storage_weights.as_ref().unwrap(), t1.storage_weights.as_ref().unwrap());
            prop_assert!(wa.iter().zip(wb).all(|(x, y)| same(*x, *y, 2 * p, *y)));
        }
    }

    /// Data whose magnitudes leave $[2^{-100}, 2^{100}]$ are refused with a `Range` error
    /// (supplies scaled by $2^c$ or schedules by $2^p$, $|c|$ or $|p|$ in $[120, 400]$), where a
    /// conclusion computed anyway could be false: by Theorems 1 and 2 and Lemma 1 always (and
    /// so by Section V's formulas, which run after them); by Lemma 3 when it reads a magnitude
    /// (the supplies, or the schedules when $\mathcal R_{>0} \ne \varnothing$: with only
    /// negative $R_i$ it bounds nothing from above, and an underflowed $\bar\nu_u$ errs on the
    /// safe side). Lemma 1 on one subsystem names it, and names the schedule out of range.
    #[test]
    fn the_theorems_refuse_data_out_of_range(seed in any::<u64>(), n in 1usize..=3, nu in 1usize..=3, ny in 1usize..=3, k in 1usize..=4, big in prop_oneof![-400i32..=-120, 120i32..=400], on_supply in any::<bool>()) {
        let (c, p) = if on_supply { (big, 0) } else { (0, big) };
        let inst = theorem2_instance(seed, n, nu, ny, k, true, true);
        let subs = scaled_subs(&inst.subs, c, p);
        let st = TheoremSettings::default();
        let results = [
            theorem2(&subs, &st).err(),
            theorem1(&subs, NuReading::InducedLowerBound, &st).err(),
            lemma1(&subs[0], 0, &st).err(),
        ];
        for r in results {
            prop_assert!(r.as_ref().is_some_and(is_range), "{r:?}");
        }
        // Lemma 1 on one subsystem of a family names that subsystem, and the schedule.
        let last = subs.len() - 1;
        let named = matches!(lemma1(&subs[last], last, &st), Err(TheoremError::Range { subsystem: Some(i), .. }) if i == last);
        prop_assert!(named || !on_supply);
        let one = |py: i32, pu: i32| {
            let s = &inst.subs[last];
            ScheduledSubsystem { supply: s.supply.clone(), phi_u: scaled(&s.phi_u, pu), phi_y: scaled(&s.phi_y, py) }
        };
        for (sub, want) in [(one(big, 0), "σ̄_y,i"), (one(0, big), "σ̄_u,i")] {
            let r = lemma1(&sub, last, &st);
            prop_assert!(matches!(r, Err(TheoremError::Range { quantity, subsystem: Some(i), .. }) if quantity == want && i == last), "{r:?}");
        }
        let positive = lemma3(&inst.subs, &st).unwrap().signs.contains(&RSign::Positive);
        let l3 = lemma3(&subs, &st).err();
        prop_assert!(!(on_supply || positive) || l3.as_ref().is_some_and(is_range), "{l3:?}");
    }

    /// The pointwise checks of Lemmas 2 and 3 are invariant under exact powers of two: the
    /// report for $(2^{t-2p}R_i, 2^p\Phi_{u,i}, 2^t\delta)$ is that for $(R_i, \Phi_{u,i}, \delta)$,
    /// and the report for $(2^{t+2p}Q_i, 2^p\Phi_{y,i}, 2^t\varepsilon)$ is that for
    /// $(Q_i, \Phi_{y,i}, \varepsilon)$, for $|p| \le 600$ and $|t| \le 900$ with the scaled
    /// $R_i$, $Q_i$ representable (in particular where $\|\Phi\|_2^2$ alone under- or overflows).
    #[test]
    fn the_pointwise_checks_are_homogeneous_in_powers_of_two(seed in any::<u64>(), n in 1usize..=3, nu in 1usize..=3, ny in 1usize..=3, k in 1usize..=4, p in -600i32..=600, t in -900i32..=900, slack in 0.5..1.5f64) {
        let (r3, r2) = (t - 2 * p, t + 2 * p);
        prop_assume!(r3.abs() <= 1000 || r2.abs() <= 1000);
        let inst = theorem2_instance(seed, n, nu, ny, k, true, true);
        let th = theorem2(&inst.subs, &TheoremSettings::default()).unwrap();
        let sampled = |s: &Schedule, e: i32| match scaled(s, e) { Schedule::Sampled(x) => x, _ => unreachable!() };
        let (us, ys): (Vec<_>, Vec<_>) = inst.subs.iter().map(|s| (sampled(&s.phi_u, 0), sampled(&s.phi_y, 0))).unzip();
        let (su, sy): (Vec<_>, Vec<_>) = inst.subs.iter().map(|s| (sampled(&s.phi_u, p), sampled(&s.phi_y, p))).unzip();
        let rs: Vec<DMatrix<f64>> = inst.subs.iter().map(|s| s.supply.r().clone()).collect();
        let qs: Vec<DMatrix<f64>> = inst.subs.iter().map(|s| s.supply.q().clone()).collect();
        let scale_all = |v: &[DMatrix<f64>], e: i32| v.iter().map(|m| m * p2(e / 2) * p2(e - e / 2)).collect::<Vec<_>>();
        // `slack` moves δ and ε off the values the theorem computed, to both sides of the verdict.
        let (delta, eps) = (th.lemma3.delta * slack, th.lemma2.epsilon * slack);
        if r3.abs() <= 1000 {
            let a = lemma3_pointwise(&rs, &refs(&us), delta).unwrap();
            let b = lemma3_pointwise(&scale_all(&rs, r3), &refs(&su), delta * p2(t)).unwrap();
            prop_assert!(same_report(&a, &b), "{a:?} vs {b:?}");
        }
        if r2.abs() <= 1000 {
            let a = lemma2_pointwise(&qs, &refs(&ys), eps).unwrap();
            let b = lemma2_pointwise(&scale_all(&qs, r2), &refs(&sy), eps * p2(t)).unwrap();
            prop_assert!(same_report(&a, &b), "{a:?} vs {b:?}");
        }
    }
}

/// The case that was false before: $\Phi = 10^{80}[1\ 1; 1\ 1]$ on both sides, $(Q, S, R) =
/// (-1, 0, 1)$. Theorem 2's $R = \delta = \lambda_{\max}(R)\bar\sigma_u^2 = 4\cdot10^{160}$ was
/// returned as $2\cdot10^{160}$; it is now refused (σ̄ is beyond $2^{100}$), and at $10^{20}$ it
/// is $4\cdot10^{40}$.
#[test]
fn theorem2_at_entries_of_1e80_is_refused_not_halved() {
    let at = |c: f64| {
        let m = DMatrix::from_element(2, 2, c);
        let s = Schedule::Sampled(SampledSchedule::new(vec![0.0, 1.0], vec![m]).unwrap());
        let supply = SupplyRate::new(
            -DMatrix::identity(2, 2),
            DMatrix::zeros(2, 2),
            DMatrix::identity(2, 2),
        )
        .unwrap();
        let subs = [ScheduledSubsystem {
            supply,
            phi_u: s.clone(),
            phi_y: s,
        }];
        theorem2(&subs, &TheoremSettings::default())
    };
    assert!(at(1e80).as_ref().is_err_and(is_range));
    let r = at(1e20).unwrap().conclusion.unwrap().r()[(0, 0)];
    assert!(relative_eq!(r, 4e40, max_relative = 1e-14), "{r}");
}

/// The sums of squares name what they refuse: $\Phi = 10^{-170}\mathbf 1$ is a `Range` error
/// carrying the schedules' size (its square, $10^{-340}$, is not a double), not $\bar\sigma_u = 0$.
#[test]
fn a_sum_of_squares_that_would_underflow_names_the_size() {
    let s = Schedule::Sampled(
        SampledSchedule::new(vec![0.0, 1.0], vec![DMatrix::identity(2, 2) * 1e-170]).unwrap(),
    );
    match sigma_bar_sum(&[&s], &BoundSettings::default()) {
        Err(ScheduleError::Range { size, value, .. }) => {
            assert!(relative_eq!(size, 1e-170, max_relative = 1e-9) && value < 1e-300);
        }
        other => panic!("{other:?}"),
    }
}

/// The pointwise pseudo-commutation report at entries of $10^{-160}$: the verdict is decided on
/// scaled copies, while the residual and tolerance are reported in the user's units, where the
/// tolerance ($\sim10^{-329}$) underflows to 0 beside a nonzero residual ($\sim10^{-320}$). The
/// worst ratio is then $+\infty$ and the check fails; for a commuting pair at the same scale
/// (residual exactly 0) the ratio is 0 and it holds.
#[test]
fn the_pointwise_pseudo_commutation_ratio_is_infinite_where_its_tolerance_underflows() {
    use qsr_sched::checker::pointwise::pseudo_commute_pointwise;
    let at = |pu: DMatrix<f64>, py: DMatrix<f64>| {
        let one = |m: DMatrix<f64>| SampledSchedule::new(vec![0.0, 1.0], vec![m * 1e-160]).unwrap();
        let (pu, py) = (one(pu), one(py));
        let s = DMatrix::identity(2, 2) * 1e-160;
        pseudo_commute_pointwise(std::slice::from_ref(&s), &[&pu], &[&py]).unwrap()
    };
    let diag = DMatrix::from_diagonal(&nalgebra::dvector![1.0, 2.0]);
    let bad = at(
        diag.clone(),
        DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 2.0]),
    );
    assert!(
        !bad.holds && bad.worst_relative.is_infinite() && bad.worst_relative > 0.0,
        "{bad:?}"
    );
    let good = at(diag.clone(), diag);
    assert!(
        good.holds && approx::abs_diff_eq!(good.worst_relative, 0.0, epsilon = 0.0),
        "{good:?}"
    );
}
