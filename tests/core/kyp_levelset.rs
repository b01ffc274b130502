//! Level-set indices (`kyp::levelset`) on the hard cases: python-control's example, lossless
//! and unstable systems without a finite index, the zero system, poles at 1e12 rad/s, and a
//! lightly damped resonance with a gain known in closed form.

use nalgebra::dmatrix;
use qsr_sched::__kyp_levelset_testing::{level_set_index, LevelSet};
use qsr_sched::__kyp_pencil_testing::{exact_frequency_witness, popov_crossings};
use qsr_sched::{StateSpace, SupplyRate};

use super::kyp_pencil::{assert_witness, dense_min, resonance, ss};

/// The level set of the SISO $\mathcal L_2$ family ($Q = -1$, $S = 0$, $R = \theta$) at the
/// relative width $10^{-9}$: `(feasible, infeasible, ω)` (panics unless it is a bracket).
fn l2_bracket(sys: &StateSpace) -> (f64, f64, f64) {
    let z = dmatrix![0.0];
    let (q0, r1) = (dmatrix![-1.0], dmatrix![1.0]);
    match level_set_index(sys, &q0, &z, &z, &z, &z, &r1, false, 1e-9).unwrap() {
        LevelSet::Bracket {
            feasible,
            infeasible,
            omega,
        } => (feasible, infeasible, omega),
        ls => panic!("{ls:?}"),
    }
}

/// python-control's example tf([1, 1, 5, 0.1], [1, 2, 3, 4]) in controllable canonical form.
fn python_control_example() -> StateSpace {
    // num − den = −s² + 2s − 3.9, so D = 1 and C = [−3.9, 2, −1].
    ss(
        dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -4.0, -3.0, -2.0],
        dmatrix![0.0; 0.0; 1.0],
        dmatrix![-3.9, 2.0, -1.0],
        dmatrix![1.0],
    )
}

#[test]
fn osp_index_of_python_control_example() {
    let sys = python_control_example();
    // SISO: Π_ε = Re G − ε|G|², so ε* = inf_ω Re G/|G|² (G has no zero on the axis).
    let ratio = |w: f64| {
        let g = sys.freq_response(w).unwrap()[(0, 0)];
        g.re / g.norm_sqr()
    };
    let (w_star, dense) = dense_min(ratio, 1e-3, 1e3);
    let eps_star = dense.min(ratio(0.0)).min(1.0);
    let (z, one) = (dmatrix![0.0], dmatrix![1.0]);
    let ls = level_set_index(&sys, &z, &(-&one), &dmatrix![0.5], &z, &z, &z, true, 1e-9).unwrap();
    let LevelSet::Bracket {
        feasible,
        infeasible,
        omega,
    } = ls
    else {
        panic!("{ls:?}")
    };
    println!("OSP: [{feasible:e}, {infeasible:e}] at {omega}; dense {eps_star:e} at {w_star}");
    assert!(
        feasible <= eps_star * (1.0 + 1e-12) && infeasible >= eps_star - 1e-9 * eps_star.abs(),
        "[{feasible}, {infeasible}] vs {eps_star} at ω = {w_star}"
    );
    assert!(infeasible - feasible <= 1e-9 * eps_star.abs().max(1.0));
    assert!(
        (omega - w_star).abs() <= 1e-3 * w_star,
        "ω {omega} vs {w_star}"
    );
    let supply = SupplyRate::osp(1, eps_star + 1e-6).unwrap();
    let w = exact_frequency_witness(&sys, &supply)
        .unwrap()
        .expect("a witness just past the OSP index");
    assert_witness(&sys, &supply, &w);
    let supply = SupplyRate::osp(1, eps_star - 1e-6).unwrap();
    assert!(exact_frequency_witness(&sys, &supply).unwrap().is_none());
}

fn isp_family(sys: &StateSpace) -> LevelSet {
    let (z, one) = (dmatrix![0.0], dmatrix![1.0]);
    level_set_index(sys, &z, &z, &dmatrix![0.5], &z, &z, &(-one), true, 1e-9).unwrap()
}

#[test]
fn isp_has_no_finite_index_for_lossless_or_unstable() {
    let lossless = ss(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    assert!(
        matches!(isp_family(&lossless), LevelSet::Unbounded { .. }),
        "{:?}",
        isp_family(&lossless)
    );
    let unstable = ss(dmatrix![1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]);
    assert!(
        matches!(isp_family(&unstable), LevelSet::Unbounded { .. }),
        "{:?}",
        isp_family(&unstable)
    );
    // The L2 gain of the unstable one: no finite index either.
    let z = dmatrix![0.0];
    let l2 = level_set_index(
        &unstable,
        &dmatrix![-1.0],
        &z,
        &z,
        &z,
        &z,
        &dmatrix![1.0],
        false,
        1e-9,
    )
    .unwrap();
    assert!(matches!(l2, LevelSet::Unbounded { .. }), "{l2:?}");
}

/// G ≡ 0: Π does not depend on the OSP parameter, and Π₀ = 0 ⪰ 0: no ε fails.
#[test]
fn osp_of_zero_system_is_empty() {
    let sys = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![0.0], dmatrix![0.0]);
    let (z, one) = (dmatrix![0.0], dmatrix![1.0]);
    let ls = level_set_index(&sys, &z, &(-&one), &dmatrix![0.5], &z, &z, &z, true, 1e-9).unwrap();
    assert!(matches!(ls, LevelSet::Empty { .. }), "{ls:?}");
}

/// A = diag(−3e12, −2e12), G(s) = 3e12/(s + 3e12) − 2e12/(s + 2e12) + 1/2, whose gain peaks at
/// |G|² = 0.49 near ω = 2.449e12 (x = ω/1e12: |G|² = 1/4 + x²/((9 + x²)(4 + x²)), maximal at
/// x² = 6). Note: `hinf_norm` returns [0.6934, 0.6934] here, below the true 0.7.
#[test]
fn ill_scaled_fast_poles() {
    let sys = ss(
        dmatrix![-3e12, 0.0; 0.0, -2e12],
        dmatrix![1.0; 1.0],
        dmatrix![3e12, -2e12],
        dmatrix![0.5],
    );
    let exact = 0.49;
    let (feasible, infeasible, omega) = l2_bracket(&sys);
    assert!(
        infeasible <= exact && feasible >= exact * (1.0 - 1e-12),
        "[{infeasible}, {feasible}] vs {exact}"
    );
    assert!(feasible - infeasible <= 1e-9 * feasible);
    assert!(
        (omega / (6f64.sqrt() * 1e12) - 1.0).abs() < 1e-3,
        "ω = {omega}"
    );
    // Just below the gain a witness, just above none; the crossings are where |G| = γ.
    let below = SupplyRate::l2_gain(1, 1, 0.7 * (1.0 - 1e-6)).unwrap();
    let w = exact_frequency_witness(&sys, &below)
        .unwrap()
        .expect("witness");
    assert_witness(&sys, &below, &w);
    let above = SupplyRate::l2_gain(1, 1, 0.7 * (1.0 + 1e-6)).unwrap();
    assert!(exact_frequency_witness(&sys, &above).unwrap().is_none());
    let gamma = 0.6;
    let mid = SupplyRate::l2_gain(1, 1, gamma).unwrap();
    let crossings = popov_crossings(&sys, &mid).unwrap();
    assert_eq!(crossings.len(), 2, "{crossings:?}");
    for c in crossings {
        let g = sys.freq_response(c).unwrap()[(0, 0)].norm();
        assert!((g / gamma - 1.0).abs() < 1e-9, "|G(j{c})| = {g}");
    }
}

/// The L2 gain of the normalised resonance is exactly 1/√(1 − ζ²) (peak at ω₀√(1 − 2ζ²)).
#[test]
fn l2_level_set_of_lightly_damped_resonance() {
    let (zeta, w0) = (1e-4, 10.0);
    let sys = resonance(zeta, w0);
    let exact = 1.0 / (1.0 - zeta * zeta);
    let (feasible, infeasible, omega) = l2_bracket(&sys);
    assert!(
        infeasible <= exact && feasible >= exact * (1.0 - 1e-12),
        "[{infeasible}, {feasible}] vs {exact}"
    );
    assert!(
        feasible - infeasible <= 1e-9 * feasible,
        "width {}",
        feasible - infeasible
    );
    assert!(
        (omega / (w0 * (1.0 - 2.0 * zeta * zeta).sqrt()) - 1.0).abs() < 1e-5,
        "ω = {omega}"
    );
}

/// The singular-input rule (no storage $P \succeq 0$ when $D = 0$, $\hat R_\theta e_l = 0$,
/// $CBe_l = 0$, $C^\top S_\theta e_l \ne 0$) needs $S_\theta e_l$ constant in θ. Here
/// $G = 1/(s+1)^2$ with $Q = -\theta$, $S = \tfrac12 + 10^{-13}\theta$, $R = 0$ (a θ-part that
/// passes the family's sign check within its tolerance): at $\theta = -5\cdot10^{12}$ the supply
/// is $5\cdot10^{12}y^2 \ge 0$ and $P = 0$ is a storage, so "no value" would be false.
#[test]
fn a_theta_dependent_s_column_is_not_a_singular_input() {
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, -2.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    let (z, one) = (dmatrix![0.0], dmatrix![1.0]);
    let ls = level_set_index(
        &sys,
        &z,
        &(-&one),
        &dmatrix![0.5],
        &dmatrix![1e-13],
        &z,
        &z,
        true,
        1e-9,
    );
    assert!(matches!(ls, Ok(LevelSet::Bracket { .. })), "{ls:?}");
    // Without the θ-dependence the rule applies.
    let ls = level_set_index(&sys, &z, &(-&one), &dmatrix![0.5], &z, &z, &z, true, 1e-9).unwrap();
    assert!(matches!(ls, LevelSet::Unbounded { .. }), "{ls:?}");
}

/// The wanted relative width must be positive and finite: 0, −1, ∞ and NaN are refused naming
/// `rtol`, 10⁻⁹ is accepted.
#[test]
fn the_level_set_width_must_be_positive_and_finite() {
    let sys = python_control_example();
    let (z, one) = (dmatrix![0.0], dmatrix![1.0]);
    let run =
        |rtol: f64| level_set_index(&sys, &z, &(-&one), &dmatrix![0.5], &z, &z, &z, true, rtol);
    for bad in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(
            matches!(
                run(bad),
                Err(qsr_sched::kyp::KypError::Parameter { name: "rtol", .. })
            ),
            "rtol = {bad}"
        );
    }
    assert!(run(1e-9).is_ok());
}
