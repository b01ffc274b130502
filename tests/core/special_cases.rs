//! Section V: the special cases against the general theorems, the literature bounds, and
//! Corollary 1.

use crate::common::*;
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::scheduling::{SampledSchedule, Schedule};
use qsr_sched::theorems::literature::*;
use qsr_sched::theorems::special_cases::{conic_r_bar, conic_r_bar_2, osp_theorem1_r};
use qsr_sched::theorems::*;
use qsr_sched::SupplyRate;
use rand::Rng;

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/special_cases.txt")
}

pub(crate) fn st() -> TheoremSettings {
    TheoremSettings::default()
}

proptest! {
    #![proptest_config(cfg(64))]

    /// OSP via Theorem 1: R ⪰ 0 (AM–QM), in either order of sizes.
    #[test]
    fn osp_theorem1_r_nonnegative(eps in prop::collection::vec(0.05f64..5.0, 1..6), seed in any::<u64>()) {
        let mut g = rng(seed);
        let s2: Vec<f64> = eps.iter().map(|_| g.gen_range(0.01..4.0)).collect();
        prop_assert!(osp_theorem1_r(&eps, &s2) >= -1e-12 * (1.0 + s2.iter().sum::<f64>()));
    }

    /// Forbes–Damaren γ² never exceeds Theorem 1's base-case R (AM–QM).
    #[test]
    fn forbes_damaren_never_more_conservative_than_theorem1(gam in prop::collection::vec(0.05f64..5.0, 1..6), seed in any::<u64>(), k in 1usize..8) {
        let mut g = rng(seed);
        let s: Vec<Vec<f64>> = gam.iter().map(|_| (0..k).map(|_| g.gen_range(-2.0..2.0)).collect()).collect();
        let fd = forbes_damaren_gamma(&gam, &s).unwrap();
        let t1 = l2_theorem1_r_base_case(&gam, &s).unwrap();
        prop_assert!(fd * fd <= t1 * (1.0 + 1e-12) + 1e-300);
    }
}

#[test]
fn osp_r_zero_iff_claim_is_false() {
    // Paper: R = 0 iff σ̄²/√ε = k. Here σ̄²/√ε = 1 for both, yet R ≠ 0.
    let r = osp_theorem1_r(&[1.0, 4.0], &[1.0, 2.0]);
    assert!(relative_eq!(
        r,
        0.4375,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    // Correct condition: equal ε and equal σ̄ ⇒ R = 0.
    assert!(relative_eq!(
        osp_theorem1_r(&[2.0, 2.0, 2.0], &[1.5, 1.5, 1.5]),
        0.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    // Equal ε alone is not enough.
    assert!(osp_theorem1_r(&[2.0, 2.0], &[1.0, 2.0]) > 1e-3);
}

#[test]
fn isp_base_case_and_ryan_neither_dominates() {
    // Switching: inf of sum beats sum of infima.
    let s = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
    let d = [1.0, 1.0];
    assert!(isp_delta_base_case(&d, &s).unwrap() > ryan_isp_delta(&d, &s).unwrap());
    // Constant schedules with unequal δ_i: the sum of δ_i beats δ_min.
    let s = vec![vec![1.0, 1.0], vec![1.0, 1.0]];
    let d = [1.0, 10.0];
    assert!(ryan_isp_delta(&d, &s).unwrap() > isp_delta_base_case(&d, &s).unwrap());
}

#[test]
fn l2_gamma_base_case_and_forbes_damaren_neither_dominates() {
    let s = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
    assert!(
        l2_gamma_base_case(&[1.0, 1.0], &s).unwrap()
            < forbes_damaren_gamma(&[1.0, 1.0], &s).unwrap()
    );
    let s = vec![vec![1.0], vec![1.0]];
    assert!(
        l2_gamma_base_case(&[1.0, 10.0], &s).unwrap()
            > forbes_damaren_gamma(&[1.0, 10.0], &s).unwrap()
    );
}

pub(crate) fn scalar_subs(
    supplies: Vec<SupplyRate>,
    s: &[Vec<f64>],
    times: &[f64],
    n: usize,
) -> Vec<ScheduledSubsystem> {
    supplies
        .into_iter()
        .zip(s)
        .map(|(sup, si)| {
            let sch = Schedule::Sampled(SampledSchedule::scalar(times.to_vec(), si, n).unwrap());
            ScheduledSubsystem {
                supply: sup,
                phi_u: sch.clone(),
                phi_y: sch,
            }
        })
        .collect()
}

fn same(a: &SupplyRate, b: &SupplyRate) -> bool {
    let eq = |x: &DMatrix<f64>, y: &DMatrix<f64>| {
        x.iter()
            .zip(y.iter())
            .all(|(p, q)| relative_eq!(*p, *q, epsilon = 1e-10, max_relative = 1e-9))
    };
    eq(a.q(), b.q()) && eq(a.s(), b.s()) && eq(a.r(), b.r())
}

/// The base case of Section V: three subsystems scalar-scheduled by $s_i$ on three intervals.
pub(crate) fn base_case() -> (Vec<f64>, Vec<Vec<f64>>, usize) {
    let times = vec![0.0, 1.0, 2.5, 3.0];
    let s = vec![
        vec![1.0, 0.5, 0.0],
        vec![0.2, 1.0, 2.0],
        vec![0.0, 0.3, 1.0],
    ];
    (times, s, 2)
}

pub(crate) fn close(a: f64, b: f64) -> bool {
    relative_eq!(a, b, epsilon = 1e-12, max_relative = 1e-12)
}

/// ISP: Theorem 2's conclusion is the simplified formula and $-\delta$ is
/// `eqn:QSR_delta_ISP_base_case`, positive when strongly active.
#[test]
fn special_case_isp_matches_theorem2_and_the_base_case() {
    let (times, s, n) = base_case();
    let supplies = [0.5, 2.0, 1.0].map(|d| SupplyRate::isp(n, d).unwrap());
    let subs = scalar_subs(supplies.to_vec(), &s, &times, n);
    let sc = special_cases(&subs, &st()).unwrap();
    assert!(matches!(sc.kind, SpecialCaseKind::Isp { .. }));
    let t2 = sc.theorem2.as_ref().unwrap();
    assert!(same(
        t2.conclusion.as_ref().unwrap(),
        sc.simplified_theorem2.as_ref().unwrap()
    ));
    let lit = isp_delta_base_case(&[0.5, 2.0, 1.0], &s).unwrap();
    assert!(close(-t2.lemma3.delta, lit));
    assert!(lit > 0.0); // strongly active ⇒ ISP
}

/// OSP and $\mathcal L_2$: both theorems give their simplified formulas; Theorem 2's
/// $1/\varepsilon$ and scaled gain are the $\gamma$ of
/// `eqn:QSR_finite_L2_scalar_scheduling_gamma`, Theorem 1's $R$ is
/// `eqn:QSR_finite_L2_using_theorem_1_scalar`.
#[test]
fn special_case_osp_and_l2_match_both_theorems_and_the_base_case() {
    let (times, s, n) = base_case();
    // γ_max = 2.5: a largest gain of 2 would have γ² = 2γ and hide a wrong square.
    let eps = [0.4, 2.0, 1.0];
    let subs = scalar_subs(
        eps.iter()
            .map(|e| SupplyRate::osp(n, *e).unwrap())
            .collect(),
        &s,
        &times,
        n,
    );
    let sc = special_cases(&subs, &st()).unwrap();
    assert!(same(
        sc.theorem2.as_ref().unwrap().conclusion.as_ref().unwrap(),
        sc.simplified_theorem2.as_ref().unwrap()
    ));
    assert!(same(
        sc.theorem1.as_ref().unwrap().conclusion.as_ref().unwrap(),
        sc.simplified_theorem1.as_ref().unwrap()
    ));
    // ε = 1/γ with γ of eqn:QSR_finite_L2_scalar_scheduling_gamma, ε_i = 1/γ_i.
    let gam: Vec<f64> = eps.iter().map(|e| 1.0 / e).collect();
    let e = sc.theorem2.as_ref().unwrap().lemma2.epsilon;
    assert!(close(1.0 / e, l2_gamma_base_case(&gam, &s).unwrap()));
    assert!(e > 0.0);
    // L2: Theorem 2's scaled gain equals the same γ ("the exact same γ").
    let subs = scalar_subs(
        gam.iter()
            .map(|g| SupplyRate::l2_gain(n, n, *g).unwrap())
            .collect(),
        &s,
        &times,
        n,
    );
    let sc = special_cases(&subs, &st()).unwrap();
    assert!(same(
        sc.theorem2.as_ref().unwrap().conclusion.as_ref().unwrap(),
        sc.simplified_theorem2.as_ref().unwrap()
    ));
    assert!(same(
        sc.theorem1.as_ref().unwrap().conclusion.as_ref().unwrap(),
        sc.simplified_theorem1.as_ref().unwrap()
    ));
    let gamma = l2_gamma_base_case(&gam, &s).unwrap();
    assert!(close(sc.l2_gain_theorem2.unwrap(), gamma));
    let r1 = sc.theorem1.as_ref().unwrap().delta_hat;
    assert!(close(r1, l2_theorem1_r_base_case(&gam, &s).unwrap()));
}

/// $\mathcal L_2$ with fewer inputs than outputs ($S = 0$ is $2 \times 1$): still the
/// $\mathcal L_2$ special case, and Theorem 2's scaled gain is the same γ of
/// `eqn:QSR_finite_L2_scalar_scheduling_gamma` as in the square case.
#[test]
fn special_case_l2_with_a_rectangular_s() {
    let (times, s, _) = base_case();
    let gam = [2.5, 0.5, 1.0];
    let subs: Vec<ScheduledSubsystem> = gam
        .iter()
        .zip(&s)
        .map(|(g, si)| ScheduledSubsystem {
            supply: SupplyRate::l2_gain(1, 2, *g).unwrap(),
            phi_u: Schedule::Sampled(SampledSchedule::scalar(times.clone(), si, 1).unwrap()),
            phi_y: Schedule::Sampled(SampledSchedule::scalar(times.clone(), si, 2).unwrap()),
        })
        .collect();
    let sc = special_cases(&subs, &st()).unwrap();
    assert!(
        matches!(&sc.kind, SpecialCaseKind::L2 { gammas } if gammas.len() == 3),
        "{:?}",
        sc.kind
    );
    let gamma = l2_gamma_base_case(&gam, &s).unwrap();
    assert!(close(sc.l2_gain_theorem2.unwrap(), gamma));
}

/// VSP and passive: Theorem 2's conclusion is the simplified formula (passive stays passive).
#[test]
fn special_case_vsp_and_passive_match_theorem2() {
    let (times, s, n) = base_case();
    let vsp = [(1.0, 0.5), (0.3, 2.0), (2.0, 1.0)].map(|(e, d)| SupplyRate::vsp(n, e, d).unwrap());
    let sc = special_cases(&scalar_subs(vsp.to_vec(), &s, &times, n), &st()).unwrap();
    assert!(same(
        sc.theorem2.as_ref().unwrap().conclusion.as_ref().unwrap(),
        sc.simplified_theorem2.as_ref().unwrap()
    ));
    let subs = scalar_subs(vec![SupplyRate::passive(n).unwrap(); 3], &s, &times, n);
    let sc = special_cases(&subs, &st()).unwrap();
    assert!(same(
        sc.theorem2.as_ref().unwrap().conclusion.as_ref().unwrap(),
        &SupplyRate::passive(n).unwrap()
    ));
}

/// Conic: general Theorem 1 = simplified formula = the literature base case; $\bar r_i$ by
/// `eqn:QSR_conic_r_bar` and `eqn:QSR_conic_r_bar_2` agree.
#[test]
fn special_case_conic_matches_theorem1_and_the_base_case() {
    let (times, mut s, n) = base_case();
    // ‖s₂‖∞ = 3, not 2 (where σ + σ = σ·σ would hide a wrong operator), and ‖s₁‖∞ = 1.5, not
    // 1 (where σ̄²r = r would hide one in the case r > |c| ≠ 0 of the first subsystem).
    s[1][2] = 3.0;
    s[0][0] = 1.5;
    // The second is the case r < |c|, with c² ≠ 1 so that every power of c is seen.
    let (cs, rs) = ([0.5, -1.5, 0.0], [1.0, 0.5, 2.0]);
    let subs = scalar_subs(
        cs.iter()
            .zip(&rs)
            .map(|(c, r)| SupplyRate::conic_cr(n, *c, *r).unwrap())
            .collect(),
        &s,
        &times,
        n,
    );
    let sc = special_cases(&subs, &st()).unwrap();
    assert!(same(
        sc.theorem1.as_ref().unwrap().conclusion.as_ref().unwrap(),
        sc.simplified_theorem1.as_ref().unwrap()
    ));
    for (a, b) in sc.conic_r_bar.iter().zip(&sc.conic_r_bar_2) {
        assert!(close(*a, *b));
    }
    let (c, r) = conic_base_case(&cs, &rs, &s).unwrap();
    let concl = sc.theorem1.as_ref().unwrap().conclusion.clone().unwrap();
    assert!(close(concl.s()[(0, 0)], c));
    assert!(close(concl.r()[(0, 0)], r * r - c * c));
}

/// `eqn:QSR_conic_r_bar_2` case by case against `eqn:QSR_conic_r_bar`: at $c = 0 < r$ it is
/// $\bar\sigma_y\bar\sigma_u r$ with the two norms different ($3 \cdot 5 \cdot 2 = 30$, where
/// $\bar\sigma_y^2 r = 18$); at $0 \ne |c| < r$ with shared norms $\bar\sigma^2 r$ (read from
/// $\bar\sigma_y$); at
/// $r \le |c|$ with shared norms $\bar\sigma\sqrt{\bar\nu^2 r^2 + (\bar\sigma^2 - \bar\nu^2)c^2}$.
#[test]
fn the_simplified_conic_radius_is_the_general_one_case_by_case() {
    assert!(close(conic_r_bar_2(0.0, 2.0, 3.0, 5.0, 0.5), 30.0));
    assert!(close(conic_r_bar(0.0, 2.0, 3.0, 5.0, 0.5), 30.0));
    for (c, r) in [(0.5, 2.0), (-1.5, 1.0), (1.5, 1.5)] {
        let (sigma, nu) = (3.0, 0.5);
        let general = conic_r_bar(c, r, sigma, sigma, nu);
        assert!(
            close(conic_r_bar_2(c, r, sigma, sigma, nu), general),
            "c = {c}, r = {r}"
        );
    }
    assert!(close(conic_r_bar_2(0.5, 2.0, 3.0, 3.0, 0.5), 18.0));
    // For $c \ne 0$ the shared norm is read from $\bar\sigma_y$, whatever $\bar\sigma_u$ says.
    assert!(close(conic_r_bar_2(0.5, 2.0, 3.0, 5.0, 0.5), 18.0));
    let want = 3.0 * (0.25f64 * 1.0 + (9.0 - 0.25) * 2.25).sqrt();
    assert!(close(conic_r_bar_2(-1.5, 1.0, 3.0, 3.0, 0.5), want));
}

/// Strong activity on the samples is not enough for the strict case: ISP subsystems scheduled
/// by the constant 1 declared as closures with a Lipschitz constant so large that the certified
/// $\underline\nu$ is 0 are only `NonPositive` ($\delta \le 0$), consistently; the same
/// schedules with a small constant are `Negative`.
#[test]
fn a_certified_zero_nu_bar_is_not_the_strict_case() {
    let subs = |lip: f64| -> Vec<ScheduledSubsystem> {
        [1.0, 2.0]
            .iter()
            .map(|d| {
                let one = Schedule::closure(1, 0.0, 1.0, lip, |_| DMatrix::identity(1, 1));
                ScheduledSubsystem {
                    supply: SupplyRate::isp(1, *d).unwrap(),
                    phi_u: one.clone().unwrap(),
                    phi_y: one.unwrap(),
                }
            })
            .collect()
    };
    let loose = corollary1(&subs(1e9), &st()).unwrap();
    let nu = loose.lemma3.nu_bar_u.value;
    assert!(
        relative_eq!(nu, 0.0, epsilon = 0.0),
        "{:?}",
        loose.lemma3.nu_bar_u
    );
    assert_eq!(loose.case, CorollaryCase::NonPositive);
    assert!(loose.consistent);
    let tight = corollary1(&subs(1e-3), &st()).unwrap();
    assert!(tight.lemma3.nu_bar_u.value > 0.0);
    assert_eq!(tight.case, CorollaryCase::Negative);
    assert!(tight.consistent);
}

/// The positive case likewise ($R_i = 1, 2 > 0$): inputs scheduled by $\Phi_u \equiv 0$ declared with a large
/// Lipschitz constant have a certified $\bar\sigma_u > 0$ but nothing seen, so the case is
/// `NonNegative` ($R \succeq 0$), not `Positive`; $\Phi_u \equiv 1$ is `Positive`.
#[test]
fn a_certified_positive_sigma_bar_of_zero_schedules_is_not_the_strict_case() {
    let subs = |value: f64, lip: f64| -> Vec<ScheduledSubsystem> {
        [1.0, 2.0]
            .iter()
            .map(|r| {
                let phi =
                    Schedule::closure(1, 0.0, 1.0, lip, move |_| DMatrix::identity(1, 1) * value);
                let m = |x: f64| DMatrix::from_element(1, 1, x);
                ScheduledSubsystem {
                    supply: SupplyRate::new(m(0.0), m(0.5), m(*r)).unwrap(),
                    phi_u: phi.clone().unwrap(),
                    phi_y: Schedule::closure(1, 0.0, 1.0, 0.0, |_| DMatrix::identity(1, 1))
                        .unwrap(),
                }
            })
            .collect()
    };
    let zero = corollary1(&subs(0.0, 1e3), &st()).unwrap();
    assert!(
        zero.lemma3.sigma_bar_u.value > 0.0,
        "{:?}",
        zero.lemma3.sigma_bar_u
    );
    assert_eq!(zero.case, CorollaryCase::NonNegative);
    let one = corollary1(&subs(1.0, 1e-3), &st()).unwrap();
    assert_eq!(one.case, CorollaryCase::Positive);
}

#[test]
fn isp_not_strongly_active_gives_delta_zero() {
    let times = vec![0.0, 1.0, 2.0];
    let s = vec![vec![1.0, 0.0], vec![0.5, 0.0]]; // nobody active on the second interval
    let subs = scalar_subs(
        vec![
            SupplyRate::isp(1, 1.0).unwrap(),
            SupplyRate::isp(1, 2.0).unwrap(),
        ],
        &s,
        &times,
        1,
    );
    let c = corollary1(&subs, &st()).unwrap();
    assert_eq!(c.case, CorollaryCase::NonPositive);
    assert!(approx::abs_diff_eq!(c.lemma3.delta, 0.0, epsilon = 0.0));
    let s = vec![vec![1.0, 0.0], vec![0.0, 0.5]];
    let subs = scalar_subs(
        vec![
            SupplyRate::isp(1, 1.0).unwrap(),
            SupplyRate::isp(1, 2.0).unwrap(),
        ],
        &s,
        &times,
        1,
    );
    let c = corollary1(&subs, &st()).unwrap();
    assert_eq!(c.case, CorollaryCase::Negative);
    assert!(c.consistent && c.lemma3.delta < 0.0);
}

/// Corollary 1's cases read off the data, each with a $\delta$ of the sign it claims: 1.1 (a
/// nonzero $\Phi_u$ with $R > 0$), 1 ($\Phi_u = 0$ where $R > 0$, so $\delta = 0$), 3 (every
/// $R = 0$: $\delta = 0$), and mixed signs undetermined ($\delta$ of either sign).
#[test]
fn corollary1_cases_decided_from_data() {
    let times = vec![0.0, 1.0, 2.0];
    let mk = |r: &[f64], s: &[Vec<f64>]| {
        let sup: Vec<SupplyRate> = r
            .iter()
            .map(|v| {
                SupplyRate::new(
                    DMatrix::identity(1, 1) * -1.0,
                    DMatrix::zeros(1, 1),
                    DMatrix::identity(1, 1) * *v,
                )
                .unwrap()
            })
            .collect();
        corollary1(&scalar_subs(sup, s, &times, 1), &st()).unwrap()
    };
    let c = mk(&[1.0, 0.0], &[vec![0.0, 0.5], vec![1.0, 1.0]]);
    assert_eq!(c.case, CorollaryCase::Positive);
    assert!(c.consistent && c.lemma3.delta > 0.0);
    let c = mk(&[1.0, 0.0], &[vec![0.0, 0.0], vec![1.0, 1.0]]);
    assert_eq!(c.case, CorollaryCase::NonNegative);
    assert!(c.consistent && approx::abs_diff_eq!(c.lemma3.delta, 0.0, epsilon = 0.0));
    let c = mk(&[0.0, 0.0], &[vec![1.0, 1.0], vec![1.0, 1.0]]);
    assert_eq!(c.case, CorollaryCase::Zero);
    assert!(c.consistent && approx::abs_diff_eq!(c.lemma3.delta, 0.0, epsilon = 0.0));
    let c = mk(&[1.0, -3.0], &[vec![1.0, 1.0], vec![1.0, 1.0]]);
    assert_eq!(c.case, CorollaryCase::Undetermined);
    assert!(c.lemma3.delta < 0.0); // 1·1 − 3·1: the mixed case can be negative ...
    let c = mk(&[3.0, -1.0], &[vec![1.0, 1.0], vec![1.0, 1.0]]);
    assert!(c.lemma3.delta > 0.0); // ... or positive.
}

#[test]
fn corollary_2_1_fails_on_an_infinite_horizon() {
    // Φ_u(t) = e^{-t}: strongly active for every t, but inf_t ν² → 0 as the horizon grows.
    let b = qsr_sched::scheduling::BoundSettings {
        cells_per_piece: 256,
    };
    let mut last = f64::INFINITY;
    for &t1 in &[1.0, 5.0, 20.0] {
        let sch =
            Schedule::closure(1, 0.0, t1, 1.0, |t| DMatrix::identity(1, 1) * (-t).exp()).unwrap();
        let nb = qsr_sched::scheduling::nu_bar_sum(&[&sch], &b).unwrap();
        assert!(nb.value <= (-2.0f64 * t1).exp() + 1e-15);
        assert!(nb.value <= last);
        last = nb.value;
    }
    assert!(last < 1e-16);
}

/// Corollary 1, case 2.1 (every R_i ≺ 0, strongly active): with schedules whose activity is not
/// decided sample by sample (closures), the case is decided by the certified ν̄_u > 0 of Lemma 3:
/// Φ_u,i = (1 + sin(t)/10)I on [0, 2] gives ν̄ = inf Σν² = 2 > 0, so δ < 0 (`Negative`); with
/// Φ_u,2 = 0 it is ν̄ = 1, still `Negative`.
#[test]
fn corollary1_negative_from_a_certified_nu_bar() {
    // Varying (Lipschitz 0.1), so that activity is decided on a grid, not exactly.
    let wave = |t: f64| DMatrix::identity(1, 1) * (1.0 + 0.1 * t.sin());
    let zero = |_: f64| DMatrix::zeros(1, 1);
    let sub = |r: f64, on: bool| ScheduledSubsystem {
        supply: SupplyRate::isp(1, r).unwrap(),
        phi_u: if on {
            Schedule::closure(1, 0.0, 2.0, 0.1, wave).unwrap()
        } else {
            Schedule::closure(1, 0.0, 2.0, 0.1, zero).unwrap()
        },
        phi_y: Schedule::closure(1, 0.0, 2.0, 0.1, wave).unwrap(),
    };
    for second_on in [true, false] {
        let subs = vec![sub(1.0, true), sub(2.0, second_on)];
        let c = corollary1(&subs, &st()).unwrap();
        assert_eq!(
            c.case,
            CorollaryCase::Negative,
            "second active: {second_on}"
        );
        assert!(
            c.lemma3.nu_bar_u.value > 0.0 && c.lemma3.delta < 0.0,
            "{c:?}"
        );
    }
}

/// `consistent` compares the sign Corollary 1 claims with the δ computed, so that a claim the
/// arithmetic cannot represent is flagged: case 2.1 with $R_i = \operatorname{diag}(-10^{-307}c_i,
/// -1)$, $c = (1, 2)$, and schedules $10^{-9}\mathbf 1$ (strongly active on every sample, so
/// the case is `Negative`: δ < 0 in exact arithmetic) has
/// $\delta = -10^{-307}\cdot 2\cdot10^{-18}$, which underflows to 0, so the claim δ < 0 is
/// **not** consistent with the computed δ; with schedules $10^{-3}$ it is. Case 1.1 the same
/// with $R_i = \operatorname{diag}(10^{-307}c_i, -1)$ ($\lambda_{\max}(R_i) > 0$, `Positive`:
/// δ > 0 claimed, $10^{-307}\cdot2\cdot2\cdot10^{-18}$ computed as 0). The data are within
/// the theorems' magnitude range (largest entries 1 and $10^{-9}$); with $R_i = -10^{-307}c_i$
/// alone they are not, and are refused, naming $R_0$.
#[test]
fn corollary1_flags_a_strict_sign_lost_to_underflow() {
    let times = vec![0.0, 1.0, 2.0];
    let supply = |c: f64, n: usize| {
        let r = DMatrix::from_fn(n, n, |i, j| match (i, j) {
            (0, 0) => 1e-307 * c,
            (i, j) if i == j => -1.0,
            _ => 0.0,
        });
        SupplyRate::new(DMatrix::zeros(n, n), DMatrix::identity(n, n) * 0.5, r).unwrap()
    };
    let at = |size: f64, sign: f64, n: usize| {
        let s = vec![vec![size, size], vec![size, size]];
        corollary1(
            &scalar_subs(vec![supply(sign, n), supply(2.0 * sign, n)], &s, &times, n),
            &st(),
        )
    };
    for (sign, case) in [
        (-1.0, CorollaryCase::Negative),
        (1.0, CorollaryCase::Positive),
    ] {
        let c = at(1e-9, sign, 2).unwrap();
        assert_eq!(c.case, case);
        assert!(
            approx::abs_diff_eq!(c.lemma3.delta, 0.0, epsilon = 0.0) && !c.consistent,
            "{case:?}: {:?}",
            c.lemma3.delta
        );
        let c = at(1e-3, sign, 2).unwrap();
        assert_eq!(c.case, case);
        assert!(
            c.lemma3.delta * sign > 0.0 && c.consistent,
            "{case:?}: {c:?}"
        );
    }
    match at(1e-3, -1.0, 1) {
        Err(TheoremError::Range {
            quantity,
            subsystem: Some(0),
            ..
        }) => assert!(quantity.starts_with("R_i"), "{quantity}"),
        other => panic!("{other:?}"),
    }
}

/// The literature bounds take one finite, non-empty signal per subsystem, all of one length:
/// signals of unequal length, an empty signal, a missing one or a NaN sample are refused
/// naming `s` (an unequal length used to be read past its end), by every bound alike.
#[test]
fn literature_bounds_refuse_signals_that_are_not_one_per_subsystem_of_one_length() {
    let bounds: [fn(&[f64], &[Vec<f64>]) -> Result<f64, TheoremError>; 5] = [
        isp_delta_base_case,
        ryan_isp_delta,
        l2_gamma_base_case,
        l2_theorem1_r_base_case,
        forbes_damaren_gamma,
    ];
    let bad: [Vec<Vec<f64>>; 4] = [
        vec![vec![1.0, 0.5], vec![1.0]],
        vec![vec![], vec![]],
        vec![vec![1.0, 0.5]],
        vec![vec![1.0, f64::NAN], vec![1.0, 0.5]],
    ];
    for f in bounds {
        assert!(f(&[0.5, 2.0], &[vec![1.0, 0.5], vec![0.0, 1.0]]).is_ok());
        for s in &bad {
            match f(&[0.5, 2.0], s) {
                Err(TheoremError::Parameter { name: "s", .. }) => {}
                other => panic!("{s:?}: {other:?}"),
            }
        }
    }
}
