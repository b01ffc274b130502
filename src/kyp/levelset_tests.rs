//! One level test ([`super::step`]) and the choice of the next level ([`super::Search::next_level`])
//! on the $\mathcal L_2$ family ($Q = -I$, $S = 0$, $R = \theta I$, minimised: $t = -\theta$,
//! $\bar t(\omega) = -\sigma_{\max}^2(G(j\omega))$), against singular values computed here.

use nalgebra::{Complex, DMatrix};

use super::*;
use crate::generators::instances;

fn l2_family(sys: &StateSpace) -> Family<'_> {
    let (m, p) = (sys.n_u(), sys.n_y());
    let z = |r, c| DMatrix::<f64>::zeros(r, c);
    let (q0, r1) = (-DMatrix::identity(p, p), DMatrix::identity(m, m));
    family(sys, &q0, &z(p, p), &z(p, m), &z(p, m), &z(m, m), &r1, false).expect("valid family")
}

/// $\sigma_{\max}^2(G(j\omega))$ by a dense complex solve and an SVD.
fn gain2(sys: &StateSpace, omega: f64) -> f64 {
    let n = sys.n_x();
    let k = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(-sys.a()[(i, j)], if i == j { omega } else { 0.0 })
    });
    let cx = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let g = cx(sys.c()) * k.lu().solve(&cx(sys.b())).expect("not a pole") + cx(sys.d());
    g.singular_values().max().powi(2)
}

fn systems() -> Vec<StateSpace> {
    (0..4u64)
        .map(|seed| {
            let mut rng = instances::rng(6300 + seed);
            crate::generators::families::lightly_damped(&mut rng, 4, 1, 1, seed % 2 == 0)
        })
        .collect()
}

fn search(ub: f64, t_scale: f64) -> Search {
    Search {
        ub,
        feasible: None,
        infeasible: None,
        undecided: None,
        t_scale,
        quadratic: true,
        down_step: 0.5 * t_scale,
        up_step: 0.0,
    }
}

/// A level $t$ above the index ($\gamma^2 = -t$ below $\|G\|_\infty^2$): the step lowers the
/// upper bound to $\bar t(\omega) = -\sigma_{\max}^2(G(j\omega))$ at a frequency where
/// $\Pi_t \not\succeq 0$ (so below $t$ and at least $-\|G\|_\infty^2$), and the infeasible level
/// it records has $\sigma_{\max}^2(G(j\omega)) > -t_{\rm inf}$ at its frequency.
#[test]
fn a_step_above_the_index_lowers_the_bound_to_a_violated_frequency() {
    for sys in systems() {
        let f = l2_family(&sys);
        let h = crate::kyp::hinf::hinf_norm(&sys).expect("stable");
        let star = -h.upper * h.upper;
        let t = 0.5 * star;
        let mut st = search(0.0, star.abs());
        step(&f, &mut st, t).expect("exact");
        assert!(
            st.ub < t && st.ub >= star * (1.0 + 1e-9),
            "ub {:e}, t {t:e}, t* {star:e}",
            st.ub
        );
        // ub is t̄ at some frequency where Π_t is indefinite: −σ²(G(jω)) = ub there.
        let (ti, w) = st.infeasible.expect("an evaluated infeasible level");
        assert!(
            ti > star * (1.0 + 1e-12) && gain2(&sys, w) > -ti,
            "{ti:e} at ω = {w:e}"
        );
        assert!(st.feasible.is_none());
        // The bound moved to the smallest t̄ among the violated frequencies: below the value
        // at every probe of the interval around the reported infeasible frequency.
        assert!(
            st.ub <= -gain2(&sys, w) * (1.0 - 1e-9),
            "{:e} vs {:e}",
            st.ub,
            -gain2(&sys, w)
        );
        // A second step from the new bound goes on down to the index (quadratic convergence:
        // a few steps reach it to 1e-9).
        for _ in 0..6 {
            let t = st.ub - 1e-12 * star.abs();
            if t <= star * (1.0 - 1e-9) {
                break;
            }
            step(&f, &mut st, t).expect("exact");
        }
        assert!(
            (st.ub - star).abs() <= 1e-9 * star.abs(),
            "{:e} vs {star:e}",
            st.ub
        );
    }
}

/// A level below the index is feasible: the step records the largest feasible level and
/// leaves the bound alone.
#[test]
fn a_step_below_the_index_is_feasible() {
    for sys in systems() {
        let f = l2_family(&sys);
        let h = crate::kyp::hinf::hinf_norm(&sys).expect("stable");
        let star = -h.lower * h.lower;
        let mut st = search(0.5 * star, star.abs());
        step(&f, &mut st, 1.5 * star).expect("exact");
        assert_eq!(st.feasible, Some(1.5 * star));
        step(&f, &mut st, 2.0 * star).expect("exact");
        assert_eq!(st.feasible, Some(1.5 * star), "feasible levels only go up");
        assert_eq!(st.ub, 0.5 * star);
        assert!(st.infeasible.is_none());
    }
}

/// The next level lies strictly inside the bracket (feasible, lowest non-feasible) once both
/// ends are known; bisection halves it; without an infeasible level the levels climb above
/// every feasible one by growing steps, without a feasible one they descend by growing steps.
#[test]
fn next_level_stays_inside_the_bracket_and_escapes_geometrically() {
    let target = 1e-3;
    let mut st = search(-1.0, 1.0);
    st.feasible = Some(-3.0);
    st.infeasible = Some((-0.9, 1.0));
    let t = st.next_level(target);
    assert!(
        t > -3.0 && t < -0.9 && t <= -1.0 - 0.5 * target * (1.0 - 1e-12),
        "{t}"
    );
    // With the bound near the feasible end the quadratic step is not taken below the midpoint:
    // a feasible answer at least halves the bracket.
    st.ub = -2.9;
    assert_eq!(st.next_level(target), -1.95, "midpoint of [−3, −0.9]");
    st.ub = -1.0;
    st.quadratic = false;
    assert_eq!(st.next_level(target), -1.95, "bisection of [−3, −0.9]");
    st.undecided = Some(-2.0);
    assert_eq!(st.next_level(target), -2.5, "bisection of [−3, −2]");
    // Climbing from a feasible level with nothing infeasible yet.
    let mut st = search(-1.0, 1.0);
    st.feasible = Some(-2.0);
    let mut last = -1.0;
    let mut inc = 0.0;
    for k in 0..6 {
        let t = st.next_level(target);
        assert!(t > last || k == 0 && t > -1.0, "{t} after {last}");
        let up = t - (-1.0);
        assert!(
            k == 0 && (up - target).abs() <= 1e-15 || up >= 2.0 * inc,
            "{up} after {inc}"
        );
        inc = up;
        last = t;
    }
    // Descending with nothing feasible yet (bisection mode).
    let mut st = search(-1.0, 1.0);
    st.quadratic = false;
    st.infeasible = Some((-1.0, 1.0));
    let (mut last, mut gap) = (-1.0, 0.0);
    for _ in 0..5 {
        let t = st.next_level(target);
        assert!(t < last && (-1.0 - t) >= 2.0 * gap, "{t} after {last}");
        gap = -1.0 - t;
        last = t;
    }
    // Quadratic mode, nothing feasible: just below the bound by half the width.
    let mut st = search(-1.0, 1.0);
    st.infeasible = Some((-0.5, 1.0));
    assert!((st.next_level(target) - (-1.0 - 0.5 * target)).abs() <= 1e-15);
}

/// The initial bound is refined onto the peak of a narrow resonance: for
/// $G(s) = 1/(s^2 + 2\zeta\omega_n s + \omega_n^2)$ with $\zeta = 10^{-3}$,
/// $\max_\omega|G(j\omega)|^2 = 1/(4\zeta^2\omega_n^4(1 - \zeta^2))$ (at $\omega_n\sqrt{1 - 2\zeta^2}$),
/// and $-\bar t_{ub}$ is within $10^{-10}$ of it, where the best grid sample (at
/// $\operatorname{Im}\lambda$) is $\zeta^2/4 = 2.5\cdot10^{-7}$ short; its frequency is where
/// $|G|^2$, evaluated here, equals $-\bar t_{ub}$.
#[test]
fn the_initial_bound_is_refined_onto_the_peak_of_a_narrow_resonance() {
    let (zeta, wn) = (1e-3, 2.0);
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let sys = StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).expect("valid");
    let f = l2_family(&sys);
    let (ub, w, _) = initial_bound(&f).expect("finite").expect("a bound");
    let peak = 1.0 / (4.0 * zeta * zeta * wn.powi(4) * (1.0 - zeta * zeta));
    let rel = (peak + ub) / peak;
    // Below the peak (an evaluated value), up to rounding.
    assert!(
        (-1e-13..=1e-10).contains(&rel),
        "−t_ub = {:e}, peak {peak:e}, rel {rel:e}",
        -ub
    );
    let g2 = gain2(&sys, w);
    assert!(
        (g2 + ub).abs() <= 1e-10 * peak,
        "|G(j{w})|² = {g2:e}, −t_ub = {:e}",
        -ub
    );
}

/// The L2 family's matrices, $(Q_0, Q_1, S_0, S_1, R_0, R_1)$ (minimised).
type FamilyData = [DMatrix<f64>; 6];

fn l2_data(sys: &StateSpace) -> FamilyData {
    let (m, p) = (sys.n_u(), sys.n_y());
    let z = |r, c| DMatrix::<f64>::zeros(r, c);
    [
        -DMatrix::identity(p, p),
        z(p, p),
        z(p, m),
        z(p, m),
        z(m, m),
        DMatrix::identity(m, m),
    ]
}

fn with_proof(
    sys: &StateSpace,
    d: &FamilyData,
    prove: &mut dyn FnMut(f64, f64) -> Result<Option<f64>, KypError>,
) -> LevelSet {
    level_set_index_with(
        sys, &d[0], &d[1], &d[2], &d[3], &d[4], &d[5], false, 1e-10, prove,
    )
    .expect("a bracket")
}

/// A feasible side proved by the caller replaces the first level test: `prove_feasible` is
/// called once, at the frequency of the bracket's infeasible side and at
/// $\theta = \sigma(\bar t_{ub} - w/2)$, the level the plain search tests first (on these
/// systems the first bound is at the peak, so that test passes and $\theta$ is the plain
/// bracket's feasible side). A $\theta'$ it proves on the feasible side of $\theta$ becomes the
/// feasible side, the infeasible side unchanged; one beyond the bound ($\gamma^2$ below it)
/// is ignored, and so is `None`.
#[test]
fn a_proved_feasible_side_replaces_the_first_level_test() {
    for sys in systems() {
        let d = l2_data(&sys);
        let plain = with_proof(&sys, &d, &mut |_, _| Ok(None));
        let LevelSet::Bracket {
            feasible,
            infeasible,
            omega,
        } = plain.clone()
        else {
            panic!("a bracket: {plain:?}")
        };
        let mut calls = Vec::new();
        let none = with_proof(&sys, &d, &mut |th, w| {
            calls.push((th, w));
            Ok(None)
        });
        assert_eq!(none, plain);
        assert_eq!(calls.len(), 1, "{calls:?}");
        let (th, w) = calls[0];
        assert!(
            th.to_bits() == feasible.to_bits() && w.to_bits() == omega.to_bits(),
            "offered θ = {th:e} at ω = {w:e}, plain bracket {plain:?}"
        );
        let proved = th * (1.0 + 1e-6);
        let replaced = with_proof(&sys, &d, &mut |_, _| Ok(Some(proved)));
        let want = LevelSet::Bracket {
            feasible: proved,
            infeasible,
            omega,
        };
        assert_eq!(replaced, want);
        let beyond = with_proof(&sys, &d, &mut |_, _| Ok(Some(0.5 * infeasible)));
        assert_eq!(beyond, plain);
    }
}

/// The search stops exactly when the feasible level is within the width of the lowest level
/// known not to be feasible (proved infeasible or undecided), or the bound within the width of
/// the feasible level with the infeasible one within the width above the bound; boundaries
/// included, and never without a feasible and a proved infeasible level.
#[test]
fn the_search_settles_exactly_at_the_stated_widths() {
    // Levels relative to a base of −7, so that no difference equals its sum.
    let b = -7.0;
    let at = |ub: f64, fe: Option<f64>, ti: Option<f64>, undecided: Option<f64>| {
        let mut st = search(b + ub, 1.0);
        st.feasible = fe.map(|x| b + x);
        st.infeasible = ti.map(|t| (b + t, 3.0));
        st.undecided = undecided.map(|x| b + x);
        st.settled(1.0)
    };
    let yes = |fe: f64, ti: f64| Some((b + fe, b + ti, 3.0));
    // Bisection converged, the bound far above.
    assert_eq!(at(10.0, Some(0.0), Some(0.5), None), yes(0.0, 0.5));
    assert_eq!(at(10.0, Some(0.0), Some(1.0), None), yes(0.0, 1.0));
    assert_eq!(at(10.0, Some(0.0), Some(1.5), None), None);
    // An undecided level lower than the infeasible one counts as not feasible.
    assert_eq!(at(10.0, Some(0.0), Some(5.0), Some(0.8)), yes(0.0, 5.0));
    assert_eq!(at(10.0, Some(0.0), Some(5.0), Some(1.5)), None);
    // The bound within the width of both sides.
    assert_eq!(at(0.6, Some(0.0), Some(1.2), None), yes(0.0, 1.2));
    assert_eq!(at(1.0, Some(0.0), Some(2.0), None), yes(0.0, 2.0));
    assert_eq!(at(0.5, Some(0.0), Some(5.0), None), None);
    assert_eq!(at(1.5, Some(0.0), Some(2.0), None), None);
    // One side missing.
    assert_eq!(at(0.5, None, Some(0.6), None), None);
    assert_eq!(at(0.5, Some(0.0), None, Some(0.2)), None);
}

/// A level test's worst sample is the most negative relative to its magnitude among the
/// samples beyond the proof threshold (recomputed here from the same samples), and every
/// frequency below the feasibility threshold is listed.
#[test]
fn the_worst_sample_of_a_level_is_the_most_negative_relative_one() {
    let mut several = 0;
    for sys in systems() {
        let f = l2_family(&sys);
        let h = crate::kyp::hinf::hinf_norm(&sys).expect("stable");
        for frac in [0.5, 0.25, 0.1, 0.01] {
            let t = -frac * h.upper * h.upper;
            let ls = scan_level(&f, t).expect("scan");
            // The same two-stage scan (the grid only if no crossing frequency is negative).
            let enough = |s: &Sample| s.eigenvalue < -f.feasible_threshold(s);
            let (samples, _) = scan_until(&f.ev, &f.supply(t).unwrap(), enough).unwrap();
            let rel = |s: &Sample| s.eigenvalue / s.magnitude;
            let beyond: Vec<f64> = (samples.iter())
                .filter(|s| s.eigenvalue < -f.threshold(s))
                .map(rel)
                .collect();
            several += usize::from(beyond.len() >= 2);
            let least = beyond.iter().copied().fold(f64::INFINITY, f64::min);
            let worst = ls.worst.as_ref().expect("a worst sample");
            assert_eq!(rel(worst).to_bits(), least.to_bits());
            for s in samples.iter().filter(|s| enough(s)) {
                assert!(ls.negative.contains(&s.omega), "ω = {} not listed", s.omega);
            }
        }
    }
    assert!(
        several >= 4,
        "only {several} levels with two samples to choose from"
    );
}

/// The stopping width is `rtol` relative to the bound, floored at `THETA_FLOOR` of the data
/// scale, and it scales with the data: $w(c\,\bar t, c\,s) = c\,w(\bar t, s)$ for $c > 0$ (an
/// index at $0$ on data of size $10^{-6}$ or $10^{6}$ is bracketed to the same relative width).
#[test]
fn the_stopping_width_scales_with_the_data() {
    let rtol = 1e-10;
    for (ub, t_scale) in [(0.0, 1.0), (2.5, 1.0), (-3e-5, 0.2), (0.0, 7.0)] {
        let w = stopping_width(rtol, ub, t_scale);
        let want = rtol * ub.abs().max(THETA_FLOOR * t_scale);
        assert!(
            approx::relative_eq!(w, want, epsilon = 0.0),
            "{w} vs {want}"
        );
        for c in [1e-6, 1e6] {
            let scaled = stopping_width(rtol, c * ub, c * t_scale);
            assert!(
                approx::relative_eq!(scaled, c * w, epsilon = 0.0, max_relative = 1e-15),
                "c = {c}: {scaled} vs {}",
                c * w
            );
        }
    }
}
