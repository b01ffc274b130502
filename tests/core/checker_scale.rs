//! The exact checker at extreme scales: its verdict is homogeneous in the claim
//! $(Q, S, R, \tilde P)$, whatever the claim's magnitude; and a form it cannot decide in
//! doubles (overflowed, or vanished below `CHECKER_SCALE_MIN`) is refused with
//! [`CheckerError::Range`], never decided. Before the claim was normalized, a false claim
//! scaled by $10^{160}$ was certified (its Frobenius scale overflowed, so every ratio was
//! $-0$), and so was $Q = -1$ on an output of $10^{-200}$ (the form underflowed to zero).

use crate::checker::{false_claim, user_plant};
use approx::relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use proptest::test_runner::Config;
use qsr_sched::checker::*;
use qsr_sched::scheduling::SampledSchedule;
use qsr_sched::{StateSpace, SupplyRate};

fn cfg(cases: u32) -> Config {
    qsr_sched::generators::proptest_config(cases, "proptest-regressions/checker_scale.txt")
}

fn m1(x: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, x)
}

/// $\dot x = ax + u$, $y = cx$ with storage $px^2$, on the grid `t` with unit schedules.
fn scalar_plant(a: f64, c: f64, p: f64, t: Vec<f64>) -> ScheduledLti {
    let sys = StateSpace::new(m1(a), m1(1.0), m1(c), m1(0.0)).unwrap();
    let one = SampledSchedule::constant(t, DMatrix::identity(1, 1)).unwrap();
    ScheduledLti::new(
        vec![LtiSubsystem {
            system: sys,
            storage: m1(p),
        }],
        vec![one.clone()],
        vec![one],
    )
    .unwrap()
}

fn grid() -> Vec<f64> {
    vec![0.0, 0.3, 1.0, 2.0]
}

fn scaled_supply(s: &SupplyRate, c: f64) -> SupplyRate {
    SupplyRate::new(s.q() * c, s.s() * c, s.r() * c).unwrap()
}

proptest! {
    #![proptest_config(cfg(12))]

    /// For Theorem 2's conclusion on a random dissipative plant, made false by lowering $Q$ and
    /// $R$ by `by`·I: scaling the supply and the storage weights by $2^j$, $|j| \le 900$ (far
    /// beyond where $\|J_k\|_F^2$ over- or underflows), multiplies every $J_k$ by $2^j$ and
    /// changes nothing else: the verdict and every ratio $\lambda_{\min}(J_k)/\mathrm{scale}(J_k)$
    /// are those at unit scale, and a witness's exact value is scaled by $2^j$.
    #[test]
    fn the_verdict_is_homogeneous_in_the_claim_at_any_magnitude(seed in any::<u64>(), n in 1usize..=4, nu in 1usize..=3, ny in 1usize..=3, k in 1usize..=3, j in -900i32..=900, by in 0.0..1.0f64) {
        let (plant, claim, w) = user_plant(seed, n, nu, ny, k);
        let claim = false_claim(&claim, by);
        let c = 2f64.powi(j);
        let base = check(&plant, &claim, &w, &CheckerSettings::default()).unwrap();
        let wc: Vec<f64> = w.iter().map(|v| v * c).collect();
        let sc = check(&plant, &scaled_supply(&claim, c), &wc, &CheckerSettings::default()).unwrap();
        prop_assert_eq!(base.holds, sc.holds);
        prop_assert_eq!(base.worst_horizon, sc.worst_horizon);
        for (a, b) in base.relative_min_eigenvalues.iter().zip(&sc.relative_min_eigenvalues) {
            prop_assert!(relative_eq!(*a, *b, epsilon = 1e-300, max_relative = 1e-14), "2^{}: {} vs {}", j, a, b);
        }
        if let (Some(x), Some(y)) = (&base.witness, &sc.witness) {
            prop_assert!(relative_eq!(x.exact_value * c, y.exact_value, max_relative = 1e-14), "{:?} vs {:?}", x, y);
            prop_assert!(relative_eq!(x.replay_value * c, y.replay_value, max_relative = 1e-14), "{:?} vs {:?}", x, y);
            prop_assert_eq!(x.confirmed, y.confirmed);
        }
    }
}

/// $1/(s+1)$ with storage $x^2$ is not passive (the storage of passivity is $x^2/2$): the claim
/// $(0, c/2, 0)$ with storage $cx^2$ is refuted at every magnitude $c$, with the ratio and the
/// confirmed witness of $c = 1$. At $c = 10^{160}$ and $10^{200}$ it was certified. So is the
/// claim with a subnormal $R = -2^{-1060}$ beside $S = 1/2$ (the claim is normalized by its
/// largest coefficient, not its smallest: by the smallest, $P/2^{-1060}$ would overflow).
#[test]
fn a_false_claim_is_refuted_at_every_magnitude() {
    let pas = |c: f64| SupplyRate::new(m1(0.0), m1(0.5 * c), m1(0.0)).unwrap();
    let spread =
        SupplyRate::new(m1(0.0), m1(0.5), m1(-(2f64.powi(-1030) * 2f64.powi(-30)))).unwrap();
    let unit = check(
        &scalar_plant(-1.0, 1.0, 1.0, grid()),
        &pas(1.0),
        &[1.0],
        &CheckerSettings::default(),
    )
    .unwrap();
    assert!(!unit.holds && unit.min_relative < -1e-3);
    let cases = [1e150, 1e160, 1e200, 1e300, 1e-160, 1e-300]
        .map(|c| (c, pas(c)))
        .into_iter()
        .chain([(1.0, spread)]);
    for (c, claim) in cases {
        let r = check(
            &scalar_plant(-1.0, 1.0, c, grid()),
            &claim,
            &[1.0],
            &CheckerSettings::default(),
        )
        .unwrap();
        assert!(!r.holds, "c = {c:e}: {r:?}");
        assert!(
            relative_eq!(r.min_relative, unit.min_relative, max_relative = 1e-12),
            "c = {c:e}: {} vs {}",
            r.min_relative,
            unit.min_relative
        );
        let w = r.witness.expect("a refutation has a witness");
        assert!(w.confirmed && w.exact_value < 0.0, "c = {c:e}: {w:?}");
    }
}

/// The supply $-y^2$ on $y = cx$ is not dissipative for any $c \ne 0$ ($J_1(x_0, 0) =
/// -c^2\int_0^{t_1}x^2 < 0$), but with $c = 10^{-160}$ or $10^{-200}$ and no storage the form
/// ($\approx c^2$) underflows, to zero at $10^{-200}$, and was certified. It is refused, naming
/// the horizon; at $c = 10^{-85}$ (a form of $10^{-170}$, above the floor, whose squares in
/// $\|J_1\|_F$ underflow) it is refuted.
#[test]
fn a_form_below_the_floor_is_refused_not_certified() {
    let neg = SupplyRate::new(m1(-1.0), m1(0.0), m1(0.0)).unwrap();
    for c in [1e-160, 1e-200, 1e-300] {
        let r = check(
            &scalar_plant(-1.0, c, 0.0, grid()),
            &neg,
            &[1.0],
            &CheckerSettings::default(),
        );
        match r {
            Err(CheckerError::Range { horizon, time, .. }) => {
                assert_eq!(horizon, 1);
                assert!(relative_eq!(time, 0.3));
            }
            other => panic!("c = {c:e}: {other:?}"),
        }
    }
    let r = check(
        &scalar_plant(-1.0, 1e-85, 0.0, grid()),
        &neg,
        &[1.0],
        &CheckerSettings::default(),
    )
    .unwrap();
    assert!(!r.holds && r.witness.unwrap().exact_value < 0.0);
}

/// $\dot x = x + u$ over $t \in [0, 400]$: $e^{400}$ overflows, so $J_2$ is not finite. The
/// check is refused at horizon 2 (where a NaN ratio used to be skipped, so a claim failing only
/// there would have been certified). At $t = 230$ the entries of $J_2$ ($\approx e^{460} \approx
/// 10^{200}$) are finite though their squares overflow: it is decided.
#[test]
fn an_overflowing_form_is_refused() {
    let pas = SupplyRate::passive(1).unwrap();
    let err = check(
        &scalar_plant(1.0, 1.0, 1.0, vec![0.0, 1.0, 400.0]),
        &pas,
        &[1.0],
        &CheckerSettings::default(),
    )
    .unwrap_err();
    assert!(
        matches!(err, CheckerError::Range { horizon: 2, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("not finite"), "{err}");
    let ok = check(
        &scalar_plant(1.0, 1.0, 1.0, vec![0.0, 1.0, 230.0]),
        &pas,
        &[1.0],
        &CheckerSettings::default(),
    );
    assert_eq!(ok.unwrap().relative_min_eigenvalues.len(), 2);
}

/// $\dot x = x + u$, $y = x$ is lossless for the supply $2y^2 + 2yu$ with storage $x^2$
/// ($\tfrac{d}{dt}x^2 = 2x^2 + 2xu$): $J_1 = 0$, computed as the difference of an accumulated
/// supply and a final storage of about $e^{2t}$. At $t = 354.6$ both are finite, and so is
/// $\lambda_{\min}(J_1)$ (rounding noise of about $10^{292}$), but their norms sum past the
/// largest double: the ratio would be $\lambda_{\min}/\infty = 0$ whatever $J_1$ is, so the
/// form is refused, not decided.
#[test]
fn a_form_whose_scale_overflows_is_refused() {
    let lossless = SupplyRate::new(m1(2.0), m1(1.0), m1(0.0)).unwrap();
    let at = |t: f64| {
        check(
            &scalar_plant(1.0, 1.0, 1.0, vec![0.0, t]),
            &lossless,
            &[1.0],
            &CheckerSettings::default(),
        )
    };
    assert!(matches!(
        at(354.6),
        Err(CheckerError::Range { horizon: 1, .. })
    ));
    assert!(at(354.0).unwrap().holds);
}

/// The zero claim ($Q = S = R = 0$, storage weight 0) holds exactly: every $J_k = 0$, decided
/// without the floor (which is relative to the claim's largest coefficient, here none).
#[test]
fn the_zero_claim_holds() {
    let zero = SupplyRate::new(m1(0.0), m1(0.0), m1(0.0)).unwrap();
    let r = check(
        &scalar_plant(-1.0, 1.0, 1.0, grid()),
        &zero,
        &[0.0],
        &CheckerSettings::default(),
    )
    .unwrap();
    assert!(r.holds && r.witness.is_none());
    assert!(r
        .relative_min_eigenvalues
        .iter()
        .all(|v| relative_eq!(*v, 0.0)));
}

/// A lightly damped mode, $\ddot q + 2\zeta\dot q + q = u$, $y = \dot q$, $\zeta = 10^{-3}$, with
/// the energy $V = (q^2 + \dot q^2)/2$: $\dot V = uy - 2\zeta y^2$ exactly. So the claim
/// $uy - \varepsilon y^2$ (with storage $V$) holds for $\varepsilon \le 2\zeta$, losslessly at
/// $\varepsilon = 2\zeta$ ($J_k = 0$), and fails for $\varepsilon = 1.01\cdot2\zeta$
/// ($J_k(x_0, 0) = -0.02\zeta\int y^2 < 0$). Scaled by $c$ from $10^{-300}$ to $10^{300}$ (claim
/// and storage alike) the verdicts are these, and each refutation has a witness confirmed by
/// simulation.
#[test]
fn a_lightly_damped_mode_is_decided_at_every_magnitude() {
    let z = 1e-3;
    let sys = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -2.0 * z]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
        m1(0.0),
    )
    .unwrap();
    let t: Vec<f64> = (0..=8).map(|k| f64::from(k) * 2.5).collect();
    let one = SampledSchedule::constant(t, DMatrix::identity(1, 1)).unwrap();
    for c in [1.0, 1e160, 1e300, 1e-160, 1e-300] {
        let plant = ScheduledLti::new(
            vec![LtiSubsystem {
                system: sys.clone(),
                storage: DMatrix::identity(2, 2) * (0.5 * c),
            }],
            vec![one.clone()],
            vec![one.clone()],
        )
        .unwrap();
        for (eps, holds) in [(0.0, true), (2.0 * z, true), (1.01 * 2.0 * z, false)] {
            let claim = SupplyRate::new(m1(-eps * c), m1(0.5 * c), m1(0.0)).unwrap();
            let r = check(&plant, &claim, &[1.0], &CheckerSettings::default()).unwrap();
            assert_eq!(r.holds, holds, "c = {c:e}, ε = {eps:e}: {r:?}");
            if !holds {
                let w = r.witness.expect("a refutation has a witness");
                assert!(w.confirmed && w.exact_value < 0.0, "c = {c:e}: {w:?}");
            }
        }
    }
}
