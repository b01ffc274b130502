//! Section IV: the conclusions of Lemma 1 and Theorems 1 and 2 validated by the exact checker,
//! their hypotheses (typed failures), and counterexamples without them. Section V is in
//! `tests/core/special_cases.rs`.

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use qsr_sched::checker::pointwise::{lemma2_pointwise, lemma3_pointwise};
use qsr_sched::checker::{check, CheckerSettings};
use qsr_sched::scheduling::{SampledSchedule, Schedule};
use qsr_sched::theorems::*;
use qsr_sched::SupplyRate;
use rand::Rng;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/theorems.txt")
}

fn st() -> TheoremSettings {
    TheoremSettings::default()
}

proptest! {
    #![proptest_config(cfg(48))]

    /// Theorem 1: $Q_i \prec 0$ and pseudo-commutation ⇒ its $(Q, S, R)$ holds (exact checker).
    #[test]
    fn theorem1_conclusion_checks(seed in any::<u64>(), n in 1usize..=4, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=5) {
        let inst = theorem1_instance(seed, n, nu, ny, k);
        let th = theorem1(&inst.subs, NuReading::InducedLowerBound, &st()).unwrap();
        prop_assert!(th.applies, "{:?}", th.failed);
        let rep = check(&inst.plant, th.conclusion.as_ref().unwrap(), th.storage_weights.as_ref().unwrap(), &CheckerSettings::default()).unwrap();
        prop_assert!(rep.holds, "min relative eigenvalue {} (tol {})", rep.min_relative, rep.tolerance);
        if nu > ny { prop_assert!(approx::abs_diff_eq!(th.nu_s_bar, 0.0, epsilon = 0.0)); }
    }

    /// Lemma 1: $Q_i \prec 0$ and pseudo-commutation ⇒ $(\bar Q_i, \bar S_i, \bar R_i)$ holds.
    #[test]
    fn lemma1_conclusion_checks(seed in any::<u64>(), nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=6) {
        let inst = theorem1_instance(seed, 1, nu, ny, k);
        let l = lemma1(&inst.subs[0], 0, &st()).unwrap();
        prop_assert!(l.applies);
        let rep = check(&inst.plant, l.conclusion.as_ref().unwrap(), l.storage_weights.as_ref().unwrap(), &CheckerSettings::default()).unwrap();
        prop_assert!(rep.holds, "min relative eigenvalue {}", rep.min_relative);
    }

    /// Theorem 2's $(-\varepsilon\mathbf 1, S, \delta\mathbf 1)$ holds; Lemmas 2, 3 hold pointwise;
    /// Lemma 2's $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$ and $Q = -\varepsilon I$.
    #[test]
    fn theorem2_conclusion_and_pointwise_lemmas(seed in any::<u64>(), n in 1usize..=4, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=5) {
        let inst = theorem2_instance(seed, n, nu, ny, k, true, true);
        let th = theorem2(&inst.subs, &st()).unwrap();
        prop_assert!(th.applies, "{:?}", th.failed);
        let rep = check(&inst.plant, th.conclusion.as_ref().unwrap(), th.storage_weights.as_ref().unwrap(), &CheckerSettings::default()).unwrap();
        prop_assert!(rep.holds, "min relative eigenvalue {}", rep.min_relative);
        let ys: Vec<&SampledSchedule> = inst.subs.iter().map(|s| match &s.phi_y { Schedule::Sampled(x) => x, _ => unreachable!() }).collect();
        let us: Vec<&SampledSchedule> = inst.subs.iter().map(|s| match &s.phi_u { Schedule::Sampled(x) => x, _ => unreachable!() }).collect();
        let qs: Vec<DMatrix<f64>> = inst.subs.iter().map(|s| s.supply.q().clone()).collect();
        let rs: Vec<DMatrix<f64>> = inst.subs.iter().map(|s| s.supply.r().clone()).collect();
        prop_assert!(lemma2_pointwise(&qs, &ys, th.lemma2.epsilon).unwrap().holds);
        prop_assert!(lemma3_pointwise(&rs, &us, th.lemma3.delta).unwrap().holds);
        // Lemma 2's ε is ε_min/σ̄_Ψ², ε_min = min_i(−λ_max(Q_i)) and σ̄_Ψ the largest σ_max of
        // the block row [Φ_y1,k ⋯ Φ_yN,k] over the samples (both computed here).
        let eps_min = qs.iter().map(|q| -q.symmetric_eigenvalues().max()).fold(f64::INFINITY, f64::min).max(0.0);
        let big_n = ys.len();
        let mut sigma = 0.0f64;
        for k in 0..ys[0].values().len() {
            let mut row = DMatrix::zeros(ny, ny * big_n);
            for (i, y) in ys.iter().enumerate() {
                row.view_mut((0, i * ny), (ny, ny)).copy_from(&y.values()[k]);
            }
            sigma = sigma.max(row.singular_values().max());
        }
        prop_assert!(relative_eq!(th.lemma2.epsilon, eps_min / (sigma * sigma), epsilon = 1e-14, max_relative = 1e-9), "ε = {} vs {eps_min}/{sigma}²", th.lemma2.epsilon);
        // Its conclusion is Q = −εI exactly.
        let q = th.lemma2.q.clone().unwrap();
        prop_assert!(relative_eq!(q, DMatrix::identity(ny, ny) * -th.lemma2.epsilon, epsilon = 0.0), "{q}");
    }
}

/// Search for a counterexample with `TestRunner` (persistence off, cases and shrinking pinned);
/// returns the shrunk failing input.
fn search<S: Strategy>(
    strategy: S,
    cases: u32,
    prop: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> Option<S::Value>
where
    S::Value: std::fmt::Debug + Clone,
{
    // Pinned: a deterministic RNG, no persistence, fixed case and shrink limits, so the search
    // finds the same counterexample on every run.
    let config = Config {
        cases,
        failure_persistence: None,
        max_shrink_iters: 64,
        ..Config::default()
    };
    let mut runner = TestRunner::new_with_rng(
        config,
        proptest::test_runner::TestRng::deterministic_rng(
            proptest::test_runner::RngAlgorithm::ChaCha,
        ),
    );
    match runner.run(&strategy, prop) {
        Err(proptest::test_runner::TestError::Fail(_, v)) => Some(v),
        _ => None,
    }
}

fn violation(inst: &Instance, claim: &SupplyRate, w: &[f64]) -> Result<(), TestCaseError> {
    let rep = check(&inst.plant, claim, w, &CheckerSettings::default()).unwrap();
    if rep.holds {
        Ok(())
    } else {
        Err(TestCaseError::fail(format!(
            "J_k not PSD: {}",
            rep.min_relative
        )))
    }
}

fn assert_witness(inst: &Instance, claim: &SupplyRate, w: &[f64]) {
    let rep = check(&inst.plant, claim, w, &CheckerSettings::default()).unwrap();
    assert!(!rep.holds);
    let wit = rep.witness.expect("witness");
    assert!(
        wit.confirmed,
        "replay {} vs exact {}",
        wit.replay_value, wit.exact_value
    );
    // Independent re-check: exact per-trajectory value and a finer replay.
    let ex = qsr_sched::checker::exact_values(&inst.plant, claim, w, &wit.x0, &wit.inputs).unwrap();
    let rp = qsr_sched::checker::replay(&inst.plant, claim, w, &wit.x0, &wit.inputs, 64).unwrap();
    assert!(ex[wit.horizon - 1] < 0.0 && rp[wit.horizon - 1] < 0.0);
    assert!(relative_eq!(
        ex[wit.horizon - 1],
        rp[wit.horizon - 1],
        epsilon = 1e-9,
        max_relative = 1e-5
    ));
    println!(
        "witness: horizon {} x0 {:?} inputs {:?} J = {:e}",
        wit.horizon, wit.x0, wit.inputs, wit.exact_value
    );
}

#[test]
fn theorem2_formula_without_pseudo_commutation_has_counterexample() {
    let strat = (any::<u64>(), 1usize..=3, 1usize..=3, 1usize..=3, 1usize..=4);
    let found = search(strat, 64, |(seed, n, nu, ny, k)| {
        let inst = theorem2_instance(seed, n, nu, ny, k, true, false);
        let th = theorem2(&inst.subs, &st()).unwrap();
        if th.applies {
            return Ok(()); // the random pair happened to commute
        }
        assert!(th
            .failed
            .iter()
            .any(|f| matches!(f, Hypothesis::PseudoCommute { residual, tolerance, .. } if residual > tolerance)));
        let claim = SupplyRate::new(
            DMatrix::identity(ny, ny) * -th.lemma2.epsilon,
            th.s.clone(),
            th.lemma3.r.clone(),
        )
        .unwrap();
        violation(&inst, &claim, &vec![1.0; n])
    });
    let (seed, n, nu, ny, k) = found.expect("a counterexample");
    println!("shrunk counterexample: seed {seed} N {n} n_u {nu} n_y {ny} K {k}");
    let inst = theorem2_instance(seed, n, nu, ny, k, true, false);
    let th = theorem2(&inst.subs, &st()).unwrap();
    let claim = SupplyRate::new(
        DMatrix::identity(ny, ny) * -th.lemma2.epsilon,
        th.s.clone(),
        th.lemma3.r.clone(),
    )
    .unwrap();
    assert_witness(&inst, &claim, &vec![1.0; n]);
}

#[test]
fn theorem2_formula_without_common_s_has_counterexample() {
    let strat = (any::<u64>(), 2usize..=3, 1usize..=3, 1usize..=3, 1usize..=4);
    let found = search(strat, 64, |(seed, n, nu, ny, k)| {
        let inst = theorem2_instance(seed, n, nu, ny, k, false, true);
        let th = theorem2(&inst.subs, &st()).unwrap();
        assert!(
            !th.applies
                && th.failed.iter().any(|f| matches!(
                    f,
                    Hypothesis::CommonS { max_deviation, tolerance } if max_deviation > tolerance
                ))
        );
        let claim = SupplyRate::new(
            DMatrix::identity(ny, ny) * -th.lemma2.epsilon,
            th.s.clone(),
            th.lemma3.r.clone(),
        )
        .unwrap();
        violation(&inst, &claim, &vec![1.0; n])
    });
    let (seed, n, nu, ny, k) = found.expect("a counterexample");
    println!("shrunk counterexample: seed {seed} N {n} n_u {nu} n_y {ny} K {k}");
    let inst = theorem2_instance(seed, n, nu, ny, k, false, true);
    let th = theorem2(&inst.subs, &st()).unwrap();
    let claim = SupplyRate::new(
        DMatrix::identity(ny, ny) * -th.lemma2.epsilon,
        th.s.clone(),
        th.lemma3.r.clone(),
    )
    .unwrap();
    assert_witness(&inst, &claim, &vec![1.0; n]);
}

#[test]
fn theorem1_formula_without_pseudo_commutation_has_counterexample() {
    let strat = (any::<u64>(), 1usize..=3, 1usize..=3, 1usize..=3, 1usize..=4);
    let build = |seed: u64, n: usize, nu: usize, ny: usize, k: usize| {
        let mut g = rng(seed);
        let t = grid(&mut g, k);
        let parts = (0..n)
            .map(|_| {
                let q = neg_def(&mut g, ny);
                let s = randn(&mut g, ny, nu) * 2.0;
                let nx = g.gen_range(1..=3);
                let (sys, p, sup) = dissipative(&mut g, nx, &q, &s, 0.0);
                let (u, y) = independent_schedules(&mut g, nu, ny, &t);
                (sys, p, sup, u, y)
            })
            .collect();
        instance(parts)
    };
    let claim_of = |inst: &Instance, nu: usize, ny: usize| {
        let th = theorem1(&inst.subs, NuReading::InducedLowerBound, &st()).unwrap();
        assert!(!th.applies);
        let w: Vec<f64> = th
            .per_subsystem
            .iter()
            .map(|l| inst.subs.len() as f64 * l.sigma_bar_y.value.powi(2))
            .collect();
        (
            SupplyRate::new(
                DMatrix::identity(ny, ny) * -th.epsilon_min,
                &th.s_bar * th.epsilon_min,
                DMatrix::identity(nu, nu) * th.delta_hat,
            )
            .unwrap(),
            w,
        )
    };
    let found = search(strat, 64, |(seed, n, nu, ny, k)| {
        let inst = build(seed, n, nu, ny, k);
        let (c, w) = claim_of(&inst, nu, ny);
        violation(&inst, &c, &w)
    });
    let (seed, n, nu, ny, k) = found.expect("a counterexample");
    println!("shrunk counterexample: seed {seed} N {n} n_u {nu} n_y {ny} K {k}");
    let inst = build(seed, n, nu, ny, k);
    let (c, w) = claim_of(&inst, nu, ny);
    assert_witness(&inst, &c, &w);
}

/// Lemma 1 needs $Q_i \prec 0$, and $Q_i = 0$ is not negative definite: the sign tolerance,
/// relative to $\max|Q_{ij}|$, is 0 there, and $\lambda_{\max} = 0$ is not below $-0$.
#[test]
fn a_zero_q_is_not_negative_definite() {
    let inst = qsr_sched::generators::instances::theorem1_instance(7, 1, 2, 2, 3);
    let mut sub = inst.subs[0].clone();
    let (s, r) = (sub.supply.s().clone(), sub.supply.r().clone());
    sub.supply = SupplyRate::new(DMatrix::zeros(2, 2), s, r).unwrap();
    let l = lemma1(&sub, 0, &TheoremSettings::default()).unwrap();
    assert!(!l.applies, "{l:?}");
    assert!(
        l.failed.iter().any(|f| matches!(
            f,
            Hypothesis::QNegativeDefinite { subsystem: 0, lambda_max_q, tolerance }
                if approx::abs_diff_eq!(*lambda_max_q, 0.0, epsilon = 0.0)
                    && approx::abs_diff_eq!(*tolerance, 0.0, epsilon = 0.0)
        )),
        "{:?}",
        l.failed
    );
}

#[test]
fn failing_hypotheses_are_named() {
    let mut g = rng(7);
    let t = grid(&mut g, 2);
    let q = DMatrix::identity(2, 2) * 0.5; // not negative (semi)definite
    let s = randn(&mut g, 2, 2);
    let (sys, p, sup) = dissipative(&mut g, 2, &q, &s, 0.1);
    let (u, y) = independent_schedules(&mut g, 2, 2, &t);
    let inst = instance(vec![(sys, p, sup, u, y)]);
    let t1 = theorem1(&inst.subs, NuReading::InducedLowerBound, &st()).unwrap();
    assert!(!t1.applies && t1.conclusion.is_none() && t1.storage_weights.is_none());
    // Which hypothesis, for which subsystem, with the measured value: λ_max(Q_0) = 0.5.
    let q_fails = |f: &Hypothesis| match f {
        Hypothesis::QNegativeDefinite {
            subsystem: 0,
            lambda_max_q,
            ..
        }
        | Hypothesis::QNegativeSemidefinite {
            subsystem: 0,
            lambda_max_q,
            ..
        } => relative_eq!(*lambda_max_q, 0.5, max_relative = 1e-12),
        _ => false,
    };
    assert!(t1.failed.iter().any(q_fails), "{:?}", t1.failed);
    assert!(t1
        .failed
        .iter()
        .any(|f| matches!(f, Hypothesis::PseudoCommute { subsystem: 0, .. })));
    let names: Vec<String> = t1.failed.iter().map(ToString::to_string).collect();
    assert!(names.contains(&"Q_i negative definite (subsystem 0)".to_string()));
    assert!(names.contains(&"schedules pseudo-commute with S_i (subsystem 0)".to_string()));
    // The detail states the measured value behind the verdict.
    let details: Vec<String> = t1.failed.iter().map(Hypothesis::detail).collect();
    assert!(
        details.iter().any(|d| d.starts_with("λ_max(Q_0) = 5")),
        "{details:?}"
    );
    assert!(
        details.iter().any(|d| d.starts_with("worst residual ")),
        "{details:?}"
    );
    let t2 = theorem2(&inst.subs, &st()).unwrap();
    assert!(t2.failed.iter().any(q_fails), "{:?}", t2.failed);
    assert!(t2
        .failed
        .iter()
        .any(|f| f.to_string() == "Q_i negative semidefinite (subsystem 0)"));
}

#[test]
fn nu_s_bar_readings_differ_only_for_wide_s_bar() {
    let wide = DMatrix::from_row_slice(1, 2, &[3.0, 4.0]);
    let tall = wide.transpose();
    use qsr_sched::theorems::theorem1::nu_of;
    assert!(approx::abs_diff_eq!(
        nu_of(&wide, NuReading::InducedLowerBound),
        0.0,
        epsilon = 0.0
    ));
    assert!(relative_eq!(
        nu_of(&wide, NuReading::SmallestOfMinDimension),
        5.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    assert!(relative_eq!(
        nu_of(&tall, NuReading::InducedLowerBound),
        5.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    // The step ‖S̄u‖ ≥ ν‖u‖ fails for u ∈ ker S̄ under the second reading.
    let u = nalgebra::DVector::from_column_slice(&[4.0, -3.0]);
    assert!((&wide * &u).norm() < nu_of(&wide, NuReading::SmallestOfMinDimension) * u.norm());
}

proptest! {
    #![proptest_config(cfg(64))]

    /// Theorems 1 and 2 on the full ranges: each conclusion holds (exact checker).
    ///
    /// The full ranges of the brief (N 1..5, state sizes 1..6, n_u and n_y 1..4 both ways,
    /// horizons up to 8 intervals): expensive, so ignored in the default run; CI runs it in
    /// release mode with `--ignored`.
    #[test]
    #[ignore]
    fn theorem1_and_theorem2_full_ranges(seed in any::<u64>(), n in 1usize..=5, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=8) {
        let inst = qsr_sched::generators::instances::theorem1_instance_sized(seed, n, nu, ny, k, 6);
        let th = theorem1(&inst.subs, NuReading::InducedLowerBound, &st()).unwrap();
        prop_assert!(th.applies, "{:?}", th.failed);
        let rep = check(&inst.plant, th.conclusion.as_ref().unwrap(), th.storage_weights.as_ref().unwrap(), &CheckerSettings::default()).unwrap();
        prop_assert!(rep.holds, "Theorem 1: min relative eigenvalue {} (tol {})", rep.min_relative, rep.tolerance);
        let inst = qsr_sched::generators::instances::theorem2_instance_sized(seed, n, nu, ny, k, true, true, 6);
        let th = theorem2(&inst.subs, &st()).unwrap();
        prop_assert!(th.applies, "{:?}", th.failed);
        let rep = check(&inst.plant, th.conclusion.as_ref().unwrap(), th.storage_weights.as_ref().unwrap(), &CheckerSettings::default()).unwrap();
        prop_assert!(rep.holds, "Theorem 2: min relative eigenvalue {} (tol {})", rep.min_relative, rep.tolerance);
    }
}

/// Lemma 2 needs the output schedules active (Σ Φ_yᵀΦ_y ≻ 0 everywhere) once some Q_i ≺ 0
/// (ε_min > 0): with every Φ_y zero on the middle interval it does not apply, and the failed
/// hypothesis is the activity one; with Q_i = 0 for one subsystem (ε_min = 0) the activity
/// hypothesis is vacuous and the lemma applies with ε = 0.
#[test]
fn lemma2_needs_active_outputs_unless_some_q_is_zero() {
    let times = vec![0.0, 1.0, 2.0, 3.0];
    let one = || {
        Schedule::Sampled(
            SampledSchedule::constant(times.clone(), DMatrix::identity(1, 1)).unwrap(),
        )
    };
    let gap = || {
        let v = [1.0, 0.0, 1.0].map(|x| DMatrix::from_element(1, 1, x));
        Schedule::Sampled(SampledSchedule::new(times.clone(), v.to_vec()).unwrap())
    };
    let sub = |supply: SupplyRate| ScheduledSubsystem {
        supply,
        phi_u: one(),
        phi_y: gap(),
    };
    let osp = || SupplyRate::osp(1, 0.5).unwrap();
    let l = lemma2(&[sub(osp()), sub(osp())], &st()).unwrap();
    assert!(l.epsilon_min > 0.0);
    assert!(
        !l.applies,
        "Lemma 2 applied with inactive outputs on [1, 2]"
    );
    assert!(
        matches!(l.failed[..], [Hypothesis::OutputSchedulesActive { .. }]),
        "{:?}",
        l.failed
    );
    let l = lemma2(&[sub(osp()), sub(SupplyRate::passive(1).unwrap())], &st()).unwrap();
    assert!(approx::abs_diff_eq!(l.epsilon_min, 0.0, epsilon = 0.0));
    assert!(
        l.applies && approx::abs_diff_eq!(l.epsilon, 0.0, epsilon = 0.0),
        "{:?}",
        l.failed
    );
}
