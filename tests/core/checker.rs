//! The exact checker: known cases, verdicts and witnesses, invariances, pointwise lemmas (its
//! values against independent references and simulation: `checker_reference.rs`).

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::checker::*;
use qsr_sched::scheduling::SampledSchedule;
use qsr_sched::{StateSpace, SupplyRate};
use rand::Rng;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/checker.txt")
}

/// $1/(s + 1)$.
pub(crate) fn first_order_lag() -> StateSpace {
    StateSpace::new(
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap()
}

pub(crate) fn first_order(p: f64) -> ScheduledLti {
    let sys = first_order_lag();
    let t = vec![0.0, 0.3, 1.0, 2.0];
    let one = SampledSchedule::constant(t, DMatrix::identity(1, 1)).unwrap();
    ScheduledLti::new(
        vec![LtiSubsystem {
            system: sys,
            storage: DMatrix::from_element(1, 1, p),
        }],
        vec![one.clone()],
        vec![one],
    )
    .unwrap()
}

/// A witness is `confirmed` only when its replay is negative **and** agrees with the exact
/// value within `replay_rtol`: for 1/(s + 1) with the storage x² (not a storage for passivity)
/// the replay is negative and close to the exact value, so it is confirmed with the default
/// tolerance and not with a tolerance of the smallest positive float (the replay by sub-steps
/// is not bit-identical to the exact value).
#[test]
fn a_witness_is_confirmed_only_within_the_replay_tolerance() {
    let pas = SupplyRate::passive(1).unwrap();
    let w = check(&first_order(1.0), &pas, &[1.0], &CheckerSettings::default())
        .unwrap()
        .witness
        .unwrap();
    assert!(w.confirmed && w.replay_value < 0.0);
    assert!((w.replay_value - w.exact_value).abs() > 0.0);
    let strict = CheckerSettings {
        replay_rtol: f64::MIN_POSITIVE,
        ..CheckerSettings::default()
    };
    let w = check(&first_order(1.0), &pas, &[1.0], &strict)
        .unwrap()
        .witness
        .unwrap();
    assert!(w.replay_value < 0.0 && !w.confirmed, "{w:?}");
    // The tolerance is relative: the supply and the storage scaled by c (J_k is then c J_k)
    // are confirmed alike, with the exact value scaled by c.
    for c in [1e-8, 1e8] {
        let scaled = SupplyRate::new(
            DMatrix::zeros(1, 1),
            DMatrix::from_element(1, 1, 0.5 * c),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let v = check(
            &first_order(c),
            &scaled,
            &[1.0],
            &CheckerSettings::default(),
        )
        .unwrap()
        .witness
        .unwrap();
        assert!(v.confirmed, "c = {c:e}: {v:?}");
        let w0 = check(&first_order(1.0), &pas, &[1.0], &CheckerSettings::default())
            .unwrap()
            .witness
            .unwrap();
        assert!(relative_eq!(
            v.exact_value,
            c * w0.exact_value,
            max_relative = 1e-9
        ));
    }
}

#[test]
fn passive_first_order_system() {
    // 1/(s+1) is passive with storage x²/2 (KYP: P = 1/2); with storage x² it is not.
    let pas = SupplyRate::passive(1).unwrap();
    let ok = check(&first_order(0.5), &pas, &[1.0], &CheckerSettings::default()).unwrap();
    assert!(ok.holds && ok.witness.is_none());
    let bad = check(&first_order(1.0), &pas, &[1.0], &CheckerSettings::default()).unwrap();
    assert!(!bad.holds);
    let w = bad.witness.unwrap();
    assert!(
        w.confirmed,
        "replay {} exact {}",
        w.replay_value, w.exact_value
    );
    // It is also OSP with ε = 1/2 ... but not with ε = 1.1 (the gain is 1).
    assert!(
        check(
            &first_order(0.5),
            &SupplyRate::osp(1, 0.5).unwrap(),
            &[1.0],
            &CheckerSettings::default()
        )
        .unwrap()
        .holds
    );
    assert!(
        !check(
            &first_order(0.5),
            &SupplyRate::osp(1, 1.1).unwrap(),
            &[1.0],
            &CheckerSettings::default()
        )
        .unwrap()
        .holds
    );
}

/// [`random_plant_sized`] with subsystems of up to 6 states (the regressions' sizes).
fn random_plant(
    seed: u64,
    n: usize,
    nu: usize,
    ny: usize,
    k: usize,
) -> (ScheduledLti, SupplyRate, Vec<f64>) {
    random_plant_sized(seed, n, nu, ny, k, 6)
}

/// [`random_plant_sized`] at user sizes: N subsystems of up to min(6, 12/N) states (n_x ≤ 12).
pub(crate) fn user_plant(
    seed: u64,
    n: usize,
    nu: usize,
    ny: usize,
    k: usize,
) -> (ScheduledLti, SupplyRate, Vec<f64>) {
    random_plant_sized(seed, n, nu, ny, k, (12 / n).min(6))
}

/// N = `n` subsystems of 1..=`nx_max` states each, dissipative by construction, on K = `k`
/// random intervals with pseudo-commuting schedules; Theorem 2's conclusion and weights.
fn random_plant_sized(
    seed: u64,
    n: usize,
    nu: usize,
    ny: usize,
    k: usize,
    nx_max: usize,
) -> (ScheduledLti, SupplyRate, Vec<f64>) {
    let mut g = rng(seed);
    let t = grid(&mut g, k);
    let s = randn(&mut g, ny, nu);
    let parts = (0..n)
        .map(|_| {
            let q = neg_semidef(&mut g, ny);
            let nx = g.gen_range(1..=nx_max);
            let (sys, p, sup) = dissipative(&mut g, nx, &q, &s, 0.0);
            let (u, y) = commuting_schedules(&mut g, &s, &t);
            (sys, p, sup, u, y)
        })
        .collect();
    let inst = instance(parts);
    let th = qsr_sched::theorems::theorem2(&inst.subs, &Default::default()).unwrap();
    (
        inst.plant,
        th.conclusion.unwrap(),
        th.storage_weights.unwrap(),
    )
}

proptest! {
    #![proptest_config(cfg(6))]

    /// At user sizes (N ≤ 6 subsystems of ≤ 6 states, n_x ≤ 12 in all, n_u, n_y ≤ 4, up to 12
    /// intervals), Theorem 2's conclusion passes the exact check (every $J_k \succeq 0$), and
    /// its relative λ_min are normalized.
    #[test]
    fn theorem2_conclusion_holds_at_user_sizes(seed in any::<u64>(), n in 1usize..=6, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=12) {
        theorem2_conclusion_holds(seed, n, nu, ny, k, (12 / n).min(6))?;
    }
}

fn theorem2_conclusion_holds(
    seed: u64,
    n: usize,
    nu: usize,
    ny: usize,
    k: usize,
    nx_max: usize,
) -> Result<(), TestCaseError> {
    let (plant, claim, w) = random_plant_sized(seed, n, nu, ny, k, nx_max);
    prop_assert!(plant.n_x() <= 12);
    let rep = check(&plant, &claim, &w, &CheckerSettings::default()).unwrap();
    prop_assert!(rep.holds, "min relative λ_min {}", rep.min_relative);
    prop_assert!(rep
        .relative_min_eigenvalues
        .iter()
        .all(|r| r.abs() <= 1.0 + 1e-12));
    Ok(())
}

/// The same with one subsystem of up to 12 states (e.g. seed 795688512242872247, n_u = n_y = 3,
/// K = 4: n_x = 11, poles down to −48 on intervals of up to 0.9), where the Van Loan exponential
/// of the whole step once lost the conclusion to cancellation (the interval forms are now
/// computed on a halved step and doubled back).
#[test]
fn theorem2_conclusion_holds_with_twelve_states() {
    let mut runner = proptest::test_runner::TestRunner::new(cfg(64));
    runner
        .run(
            &(any::<u64>(), 1usize..=4, 1usize..=4, 1usize..=12),
            |(seed, nu, ny, k)| theorem2_conclusion_holds(seed, 1, nu, ny, k, 12),
        )
        .unwrap();
    theorem2_conclusion_holds(795688512242872247, 1, 3, 3, 4, 12).unwrap();
}

/// The supply $cQ, cS, cR$.
fn scaled_supply(s: &SupplyRate, c: f64) -> SupplyRate {
    SupplyRate::new(s.q() * c, s.s() * c, s.r() * c).unwrap()
}

/// A claim that is false for the plant: the certified supply with $Q$ made larger by `by`·I.
pub(crate) fn false_claim(claim: &SupplyRate, by: f64) -> SupplyRate {
    let ny = claim.n_y();
    SupplyRate::new(
        claim.q() - DMatrix::identity(ny, ny) * by,
        claim.s().clone(),
        claim.r() - DMatrix::identity(claim.n_u(), claim.n_u()) * by,
    )
    .unwrap()
}

proptest! {
    #![proptest_config(cfg(16))]

    /// The verdict and every relative λ_min(J_k) are invariant under scaling the supply and the
    /// storage weights by c > 0 ($J_k$ is then multiplied by c), for true and false claims.
    #[test]
    fn check_is_invariant_under_scaling_the_claim(seed in any::<u64>(), n in 1usize..=6, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=4, log_c in -6.0..6.0f64, by in 0.0..2.0f64) {
        let (plant, claim, w) = user_plant(seed, n, nu, ny, k);
        let claim = false_claim(&claim, by);
        let c = 10f64.powf(log_c);
        let base = check(&plant, &claim, &w, &CheckerSettings::default()).unwrap();
        let wc: Vec<f64> = w.iter().map(|v| v * c).collect();
        let sc = check(&plant, &scaled_supply(&claim, c), &wc, &CheckerSettings::default()).unwrap();
        prop_assert_eq!(base.holds, sc.holds);
        for (a, b) in base.relative_min_eigenvalues.iter().zip(&sc.relative_min_eigenvalues) {
            // Within the accuracy the checker demands of its exact values (`replay_rtol`, relative
            // to the scale): the Van Loan exponential of c·M rounds differently, by up to ~1e-7
            // of the scale on these instances (more than `CHECKER_RTOL`·dim z: see the report).
            prop_assert!(relative_eq!(*a, *b, epsilon = CheckerSettings::default().replay_rtol), "{} vs {}", a, b);
        }
    }

    /// The scale of λ_min(J_k) dominates ‖J_k‖₂: every relative λ_min lies in [−1, 1], and a
    /// false claim's witness is a unit vector z at the worst horizon with λ_min < 0.
    #[test]
    fn relative_eigenvalues_are_normalized_and_false_claims_have_witnesses(seed in any::<u64>(), n in 1usize..=6, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=4, by in 0.05..2.0f64) {
        let (plant, claim, w) = user_plant(seed, n, nu, ny, k);
        // Lowering R by b makes the claim false for b large enough ($J_k(0, u) \le
        // (C - b\,\min_j h_j)\|u\|^2$): double b until it is.
        let mut b = by;
        let rep = loop {
            let lowered = SupplyRate::new(claim.q().clone(), claim.s().clone(), claim.r() - DMatrix::identity(nu, nu) * b).unwrap();
            let rep = check(&plant, &lowered, &w, &CheckerSettings::default()).unwrap();
            if !rep.holds || b > 1e12 {
                break rep;
            }
            b *= 2.0;
        };
        for r in &rep.relative_min_eigenvalues {
            prop_assert!(r.abs() <= 1.0 + 1e-12, "relative λ_min {}", r);
        }
        let min = rep.relative_min_eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
        prop_assert_eq!(rep.min_relative.to_bits(), min.to_bits());
        prop_assert_eq!(rep.relative_min_eigenvalues[rep.worst_horizon - 1].to_bits(), min.to_bits());
        prop_assert!(!rep.holds, "R lowered by {} still holds: {}", b, min);
        let wit = rep.witness.unwrap();
        prop_assert_eq!(wit.horizon, rep.worst_horizon);
        prop_assert_eq!(wit.inputs.len(), wit.horizon);
        let z2: f64 = wit.x0.iter().chain(&wit.inputs).map(|v| v.norm_squared()).sum();
        prop_assert!(relative_eq!(z2, 1.0, epsilon = 1e-10));
        prop_assert!(wit.exact_value < 0.0);
        prop_assert!(relative_eq!(wit.exact_value / rep.min_relative, wit.exact_value / min, max_relative = 1e-12));
    }

    /// The Monte Carlo's relative minimum and its relative disagreement between replay and exact
    /// values are invariant under scaling the supply and the storage weights by c > 0 (both
    /// $J_k$ scale by c, and so does their scale). The disagreement is a difference of two
    /// approximations of the same $J_k$, so it is invariant only to within the accuracy of the
    /// exact values under scaling (up to ~1e-7 of the scale, the test above); what is asserted
    /// of it is that it stays below `replay_rtol` at both scales (seed 11708295044516853544,
    /// n_u = n_y = 4, gave 1.91286e-8 against 1.91277e-8, beyond the former 1e-13 + 1e-6·|·|).
    #[test]
    fn monte_carlo_is_invariant_under_scaling_the_claim(seed in any::<u64>(), n in 1usize..=6, nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=3, log_c in -4.0..4.0f64) {
        let (plant, claim, w) = user_plant(seed, n, nu, ny, k);
        let c = 10f64.powf(log_c);
        let set = CheckerSettings::default();
        let base = monte_carlo(&plant, &claim, &w, 4, seed, &set).unwrap();
        let wc: Vec<f64> = w.iter().map(|v| v * c).collect();
        let sc = monte_carlo(&plant, &scaled_supply(&claim, c), &wc, 4, seed, &set).unwrap();
        prop_assert_eq!(base.trials, 4);
        prop_assert!(relative_eq!(base.min_relative, sc.min_relative, epsilon = 1e-13, max_relative = 1e-8));
        prop_assert!(base.max_disagreement <= set.replay_rtol && sc.max_disagreement <= set.replay_rtol, "{} vs {}", base.max_disagreement, sc.max_disagreement);
    }

    /// Lemma 2 pointwise: the report is $\max_k\lambda_{\max}(M_k)/(\|\mathrm{blkdiag}\,Q\|_2 +
    /// \varepsilon\|\Psi_k\|_2^2)$ over *every* interval, attained at the interval returned; a
    /// violation at one interval, wherever it is, makes it fail.
    #[test]
    fn lemma2_pointwise_examines_every_interval(seed in any::<u64>(), ny in 1usize..=4, big_n in 1usize..=6, k in 1usize..=8, eps in 0.1..2.0f64) {
        use qsr_sched::checker::pointwise::lemma2_pointwise;
        let mut g = rng(seed);
        let times = grid(&mut g, k);
        let bad = g.gen_range(0..k);
        let qs: Vec<DMatrix<f64>> = (0..big_n).map(|_| neg_def(&mut g, ny)).collect();
        let sch: Vec<SampledSchedule> = (0..big_n)
            .map(|_| {
                let vals = (0..k).map(|j| if j == bad { DMatrix::identity(ny, ny) * 10.0 } else { randn(&mut g, ny, ny) * 0.01 }).collect();
                SampledSchedule::new(times.clone(), vals).unwrap()
            })
            .collect();
        let refs: Vec<&SampledSchedule> = sch.iter().collect();
        let rep = lemma2_pointwise(&qs, &refs, eps).unwrap();
        let mut bq = DMatrix::zeros(ny * big_n, ny * big_n);
        for (i, q) in qs.iter().enumerate() {
            bq.view_mut((i * ny, i * ny), (ny, ny)).copy_from(q);
        }
        let norm = |m: &DMatrix<f64>| m.clone().svd(false, false).singular_values.max();
        let (mut want, mut at) = (f64::NEG_INFINITY, 0);
        for j in 0..k {
            let mut psi = DMatrix::zeros(ny, ny * big_n);
            for (i, s) in sch.iter().enumerate() {
                psi.view_mut((0, i * ny), (ny, ny)).copy_from(&s.values()[j]);
            }
            let m = &bq + psi.transpose() * &psi * eps;
            let r = m.symmetric_eigen().eigenvalues.max() / (norm(&bq) + eps * norm(&psi).powi(2));
            if r > want {
                want = r;
                at = j;
            }
        }
        prop_assert!(relative_eq!(rep.worst_relative, want, epsilon = 1e-12, max_relative = 1e-9));
        prop_assert_eq!(rep.worst_interval, at);
        // The large sample at `bad` violates the lemma (λ_max(M) > 0 there).
        prop_assert!(!rep.holds && at == bad);
    }

    /// Lemma 3 and pseudo-commutation pointwise fail when one interval, wherever it is, violates
    /// them, and report that interval; schedules on different grids are an error.
    #[test]
    fn lemma3_and_pseudo_commutation_examine_every_interval(seed in any::<u64>(), nu in 1usize..=4, ny in 1usize..=4, k in 1usize..=8) {
        use qsr_sched::checker::pointwise::{lemma3_pointwise, pseudo_commute_pointwise};
        let mut g = rng(seed);
        let times = grid(&mut g, k);
        let bad = g.gen_range(0..k);
        let s = randn(&mut g, ny, nu);
        let (pu, py) = commuting_schedules(&mut g, &s, &times);
        let mut vals: Vec<DMatrix<f64>> = pu.values().to_vec();
        vals[bad] += randn(&mut g, nu, nu) + DMatrix::identity(nu, nu);
        let broken = SampledSchedule::new(times.clone(), vals).unwrap();
        prop_assert!(pseudo_commute_pointwise(std::slice::from_ref(&s), &[&pu], &[&py]).unwrap().holds);
        let rep = pseudo_commute_pointwise(std::slice::from_ref(&s), &[&broken], &[&py]).unwrap();
        prop_assert!(!rep.holds);
        prop_assert_eq!(rep.worst_interval, bad);
        // Lemma 3 with R = I and δ just above the largest σ_max² except at `bad`.
        let r = DMatrix::identity(nu, nu);
        let big = SampledSchedule::new(times.clone(), (0..k).map(|j| DMatrix::identity(nu, nu) * if j == bad { 2.0 } else { 1.0 }).collect()).unwrap();
        let rep = lemma3_pointwise(std::slice::from_ref(&r), &[&big], 1.5).unwrap();
        prop_assert!(!rep.holds);
        prop_assert_eq!(rep.worst_interval, bad);
        prop_assert!(relative_eq!(rep.worst_relative, 2.5 / 5.5, epsilon = 1e-12));
        prop_assert!(lemma3_pointwise(std::slice::from_ref(&r), &[&big], 4.5).unwrap().holds);
        let other = SampledSchedule::constant(grid(&mut g, k + 1), DMatrix::identity(nu, nu)).unwrap();
        prop_assert!(lemma3_pointwise(&[r.clone(), r], &[&big, &other], 4.5).is_err());
    }
}

/// A false claim's witness $z$ attains the reported λ_min: $J_k(z)$ re-evaluated along its
/// trajectory equals it, and the replay confirms it (on the case where the witness was once
/// the eigenvector of another eigenvalue, with the claim lowered until it is refuted).
#[test]
fn witness_attains_lambda_min() {
    let (seed, n, nu, ny, k) = (4364017061599221676, 3, 3, 2, 1);
    let (plant, claim, w) = random_plant(seed, n, nu, ny, k);
    let mut refuted = 0;
    for b in [33.56599118567668, 100.0, 1e3, 1e4] {
        let lowered = SupplyRate::new(
            claim.q().clone(),
            claim.s().clone(),
            claim.r() - DMatrix::identity(nu, nu) * b,
        )
        .unwrap();
        let rep = check(&plant, &lowered, &w, &CheckerSettings::default()).unwrap();
        let Some(wit) = rep.witness else { continue };
        refuted += 1;
        let ex = exact_values(&plant, &lowered, &w, &wit.x0, &wit.inputs).unwrap();
        let scale = wit.exact_value / rep.min_relative;
        assert!(
            relative_eq!(ex[wit.horizon - 1], wit.exact_value, epsilon = 1e-9 * scale),
            "b = {b}: J_k(z) = {} but λ_min = {}",
            ex[wit.horizon - 1],
            wit.exact_value
        );
        assert!(wit.confirmed, "b = {b}");
    }
    assert!(refuted > 0, "no lowered claim was refuted");
}

/// A tie reports the first interval attaining the worst value (as `PointwiseReport` states):
/// the same violating sample at every instant, for pseudo-commutation ($\Phi_u = 2$,
/// $\Phi_y = 1$, $S = 1$) and for Lemma 3 ($\sigma_{\max}^2(\Phi_u) = 4 > \delta = 1$). The
/// pseudo-commutation's worst value is the residual over its tolerance,
/// $|1 - 2| / (\tau(1 + 2)\cdot 1)$ with $\tau$ = `PSEUDO_COMMUTE_RTOL`.
#[test]
fn a_tied_worst_interval_is_the_first() {
    use qsr_sched::checker::pointwise::{lemma3_pointwise, pseudo_commute_pointwise};
    let times = vec![0.0, 1.0, 2.0, 3.0];
    let constant = |v: f64| {
        SampledSchedule::new(times.clone(), vec![DMatrix::from_element(1, 1, v); 3]).unwrap()
    };
    let (pu, py) = (constant(2.0), constant(1.0));
    let s = [DMatrix::from_element(1, 1, 1.0)];
    let rep = pseudo_commute_pointwise(&s, &[&pu], &[&py]).unwrap();
    assert!(!rep.holds && rep.worst_relative > 0.0, "{rep:?}");
    assert_eq!(rep.worst_interval, 0);
    let tau = qsr_sched::tolerance::PSEUDO_COMMUTE_RTOL;
    assert!(
        relative_eq!(rep.worst_relative, 1.0 / (3.0 * tau), max_relative = 1e-12),
        "{rep:?}"
    );
    let rep = lemma3_pointwise(&s, &[&pu], 1.0).unwrap();
    assert!(!rep.holds && rep.worst_relative > 0.0, "{rep:?}");
    assert_eq!(rep.worst_interval, 0);
}
