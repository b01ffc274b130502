//! The grid-and-golden-section frequency bound ([`super::frequency_bound`], the fallback when the
//! pencil fails) on systems whose indices are known in closed form.

use nalgebra::{dmatrix, DMatrix};

use super::*;

fn ss(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> StateSpace {
    StateSpace::new(a, b, c, d).expect("valid")
}

/// $G(s) = 2\zeta\omega_0^2/(s^2 + 2\zeta\omega_0 s + \omega_0^2)$.
fn resonance(zeta: f64, w0: f64) -> StateSpace {
    ss(
        dmatrix![0.0, 1.0; -w0 * w0, -2.0 * zeta * w0],
        dmatrix![0.0; 1.0],
        dmatrix![2.0 * zeta * w0 * w0, 0.0],
        dmatrix![0.0],
    )
}

fn bound(sys: &StateSpace, kind: IndexKind) -> (f64, f64) {
    let f = family::family(sys, &kind).expect("square");
    frequency_bound(sys, &f, 120).expect("no error")
}

/// $1/(s + a)$: $\mathcal L_2$ gain $\gamma^2 = 1/a^2$ attained at $\omega = 0$; $(s + b)/(s + a)$
/// with $b < a$: ISP index $\min_\omega \operatorname{Re} G = b/a$ at $\omega = 0$; with $b > a$:
/// $\inf_\omega \operatorname{Re} G = 1$ approached at $\omega = \infty$ (from above).
#[test]
fn first_order_indices_in_closed_form() {
    for a in [0.5, 2.0, 30.0] {
        let lag = ss(dmatrix![-a], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]);
        let (g2, w) = bound(&lag, IndexKind::L2Gain);
        assert!(
            (g2 - 1.0 / (a * a)).abs() <= 1e-12 / (a * a) && w == 0.0,
            "{g2} at {w}"
        );
        for b in [0.25 * a, 4.0 * a] {
            // (s + b)/(s + a) = 1 + (b − a)/(s + a).
            let sys = ss(dmatrix![-a], dmatrix![1.0], dmatrix![b - a], dmatrix![1.0]);
            let (delta, w) = bound(&sys, IndexKind::Isp);
            if b < a {
                assert!(
                    (delta - b / a).abs() <= 1e-12 && w == 0.0,
                    "b = {b}: {delta} at {w}"
                );
            } else {
                assert!(
                    (delta - 1.0).abs() <= 1e-12 && delta >= 1.0 - 1e-15,
                    "b = {b}: {delta}"
                );
            }
        }
    }
}

/// The resonance: $\max_\omega |G|^2 = 1/(1 - \zeta^2)$ at $\omega_0\sqrt{1 - 2\zeta^2}$, an
/// interior maximum that the refinement must find to $10^{-10}$ (the grid alone is $10^{-3}$ off);
/// and $\min_\omega \operatorname{Re} G$ of $G + d$: the ISP index of a peak that is a minimum.
#[test]
fn interior_extrema_are_refined() {
    for (zeta, w0) in [(0.3, 2.0), (0.1, 0.05), (0.45, 700.0)] {
        let sys = resonance(zeta, w0);
        let (g2, w) = bound(&sys, IndexKind::L2Gain);
        let want = 1.0 / (1.0 - zeta * zeta);
        let w_peak = w0 * (1.0 - 2.0 * zeta * zeta).sqrt();
        assert!(
            (g2 - want).abs() <= 1e-10 * want,
            "ζ = {zeta}: {g2} vs {want}"
        );
        assert!(
            (w - w_peak).abs() <= 1e-3 * w_peak,
            "ζ = {zeta}: ω = {w} vs {w_peak}"
        );
        // Re G(jω) = 2ζω₀²(ω₀² − ω²)/((ω₀² − ω²)² + 4ζ²ω₀²ω²): with x = ω²/ω₀² its minimum over
        // x > 1 is at x = 1 + 2ζ, value −1/(2(1 + ζ)).
        let shifted = ss(
            sys.a().clone(),
            sys.b().clone(),
            sys.c().clone(),
            dmatrix![1.0],
        );
        let (delta, w) = bound(&shifted, IndexKind::Isp);
        let want = 1.0 - 1.0 / (2.0 * (1.0 + zeta));
        let w_min = w0 * (1.0 + 2.0 * zeta).sqrt();
        assert!(
            (delta - want).abs() <= 1e-10,
            "ζ = {zeta}: ISP {delta} vs {want}"
        );
        assert!(
            (w - w_min).abs() <= 1e-3 * w_min,
            "ζ = {zeta}: ω = {w} vs {w_min}"
        );
    }
}

/// `supply_at` is the affine family at θ in every block, including an $S$ that depends on θ
/// (no `IndexKind` builds one, so only this test sees that block's θ-part).
#[test]
fn the_supply_at_theta_is_affine_in_every_block() {
    let fam = SupplyFamily {
        q0: dmatrix![1.0],
        q1: dmatrix![-2.0],
        s0: dmatrix![0.5],
        s1: dmatrix![0.25],
        r0: dmatrix![3.0],
        r1: dmatrix![-1.0],
    };
    let s = supply_at(&fam, 2.0).expect("a supply");
    for (got, want) in [(s.q(), -3.0), (s.s(), 1.0), (s.r(), 1.0)] {
        assert!(
            approx::relative_eq!(got[(0, 0)], want, epsilon = 0.0),
            "{got} vs {want}"
        );
    }
}

/// $G(s) = (s^2 + 2\zeta_z\omega_z s + \omega_z^2)/(s^2 + s + 1)$ with its zeros a hundred times
/// slower than its poles: the OSP index $\inf_\omega \operatorname{Re}(1/G(j\omega))$ is an
/// interior minimum just past $\omega_z$, below the grid's first positive point but one, so the
/// refinement's left end is the grid's $0$ replaced by half the best point. The grid alone is
/// 25 % off; refined, the bound is the minimum of the closed form on a dense scan to $10^{-8}$.
#[test]
fn a_minimum_next_to_the_grids_zero_is_refined() {
    let (zeta, first) = (0.2, 1e-2);
    let wz = first / 1.4;
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, -1.0],
        dmatrix![0.0; 1.0],
        dmatrix![wz * wz - 1.0, 2.0 * zeta * wz - 1.0],
        dmatrix![1.0],
    );
    // Re(1/G(jω)) from the numerator and denominator polynomials at s = jω.
    let re_inverse = |w: f64| {
        let num = nalgebra::Complex::new(wz * wz - w * w, 2.0 * zeta * wz * w);
        let den = nalgebra::Complex::new(1.0 - w * w, w);
        (den / num).re
    };
    let grid = popov::frequency_grid(&sys, 120);
    let k_best = (1..grid.len() - 1)
        .min_by(|&i, &j| re_inverse(grid[i]).total_cmp(&re_inverse(grid[j])))
        .expect("a finite grid point");
    assert_eq!(
        k_best, 1,
        "the premise: the best grid point is the first positive one"
    );
    let reference = (0..=400_000)
        .map(|i| re_inverse(0.3 * wz * 10f64.powf(i as f64 / 400_000.0)))
        .fold(f64::INFINITY, f64::min);
    assert!(
        re_inverse(grid[1]) > reference * 0.8,
        "the grid alone is far off"
    );
    let (eps, w) = bound(&sys, IndexKind::Osp);
    assert!(
        approx::relative_eq!(eps, reference, epsilon = 0.0, max_relative = 1e-8),
        "{eps} at {w} vs {reference}"
    );
}

/// The grid bound becomes a side only when proved: at the OSP index 1 of $1/(s + 1)$ the side
/// found is at or just beyond 1 and the witness proof holds there; an infinite bound is kept as
/// the (empty) claim it is, and a NaN is never a side.
#[test]
fn only_a_proved_grid_bound_is_a_side() {
    let lag = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]);
    let f = family::family(&lag, &IndexKind::Osp).expect("square");
    let side = proved_frequency_side(&lag, &f, 1.0, 2.0)
        .expect("no error")
        .expect("proved");
    assert!((1.0..=1.0 + 1e-13).contains(&side), "{side}");
    assert_eq!(
        proved_frequency_side(&lag, &f, f64::INFINITY, 2.0)
            .expect("no error")
            .map(f64::to_bits),
        Some(f64::INFINITY.to_bits())
    );
    assert_eq!(
        proved_frequency_side(&lag, &f, f64::NAN, 2.0).expect("no error"),
        None
    );
}

/// Where the θ-part $\Pi_1$ of the Popov function vanishes the frequency test constrains
/// nothing: for the OSP family ($\Pi_1 = -G^*G$) of the strictly proper $1/(s + 1)$ at
/// $\omega = \infty$ ($G = 0$) the bound is `None`; at $\omega = 1$ it is the bound of that
/// frequency, $\operatorname{Re}G/|G|^2 = 1$.
#[test]
fn a_vanishing_theta_part_constrains_nothing() {
    let lag = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]);
    let f = family(&lag, &IndexKind::Osp).expect("square");
    assert_eq!(bound_at(&lag, &f, f64::INFINITY).expect("evaluated"), None);
    let at_one = bound_at(&lag, &f, 1.0)
        .expect("evaluated")
        .expect("a bound");
    assert!(
        approx::relative_eq!(at_one, 1.0, epsilon = 0.0, max_relative = 1e-12),
        "{at_one}"
    );
}

/// A bracket's sides are reported only in order: an inverted pair and a NaN on either side
/// are refused (a NaN compares false, so `lower > upper` alone would pass it); equal and
/// infinite sides are accepted.
#[test]
fn only_ordered_sides_are_reported() {
    for (lower, upper) in [(1.0, 1.0), (0.0, f64::INFINITY), (f64::NEG_INFINITY, -1.0)] {
        assert!(ordered_sides(lower, upper).is_ok(), "[{lower}, {upper}]");
    }
    for (lower, upper) in [
        (2.0, 1.0),
        (f64::NAN, 1.0),
        (0.0, f64::NAN),
        (f64::NAN, f64::NAN),
    ] {
        assert!(ordered_sides(lower, upper).is_err(), "[{lower}, {upper}]");
    }
}
