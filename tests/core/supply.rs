//! Supply rates: validation, the special cases of Definition `def:QSR-Dissipativity`, and
//! truncated inner products.

use approx::relative_eq;
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;
use qsr_sched::generators::{self, matrix};
use qsr_sched::supply::{
    truncated_inner_products, Interpolation, SpecialCase, SupplyError, SupplyRate,
};

/// A finite $\mathcal L_2$ gain needs $R \succ 0$: $(Q, S, R) = c(-I, 0, \rho I)$ with $\rho \le 0$
/// (the supply $-c\|y\|^2 + c\rho\|u\|^2$, "gain" $\sqrt\rho$ not positive) is not one, at any
/// scale $c > 0$; with $\rho > 0$ it is, with $\gamma = \sqrt\rho$.
#[test]
fn a_finite_l2_gain_needs_a_positive_r() {
    for c in [1e-3, 1.0, 1e3] {
        let supply = |rho: f64| {
            SupplyRate::new(
                -DMatrix::identity(2, 2) * c,
                DMatrix::zeros(2, 2),
                DMatrix::identity(2, 2) * (rho * c),
            )
            .unwrap()
        };
        for rho in [0.0, -0.5] {
            let kinds = supply(rho).classify();
            assert!(
                !kinds
                    .iter()
                    .any(|k| matches!(k, SpecialCase::FiniteL2Gain { .. })),
                "c = {c}, ρ = {rho}: {kinds:?}"
            );
        }
        let kinds = supply(0.25).classify();
        assert!(kinds.iter().any(|k| matches!(k, SpecialCase::FiniteL2Gain { gamma } if relative_eq!(*gamma, 0.5, epsilon = 0.0, max_relative = 1e-12))), "c = {c}: {kinds:?}");
    }
}

#[test]
fn special_cases_are_built_and_recognised() {
    assert!(SupplyRate::passive(2)
        .unwrap()
        .classify()
        .contains(&SpecialCase::Passive));
    assert!(SupplyRate::isp(2, 0.3).unwrap().classify().iter().any(|c| matches!(c, SpecialCase::InputStrictlyPassive { delta } if relative_eq!(*delta, 0.3, epsilon = 1e-12, max_relative = 1e-12))));
    assert!(SupplyRate::osp(2, 0.4).unwrap().classify().iter().any(|c| matches!(c, SpecialCase::OutputStrictlyPassive { epsilon } if relative_eq!(*epsilon, 0.4, epsilon = 1e-12, max_relative = 1e-12))));
    assert!(SupplyRate::vsp(1, 0.4, 0.2)
        .unwrap()
        .classify()
        .iter()
        .any(|c| matches!(c, SpecialCase::VeryStrictlyPassive { .. })));
    let l2 = SupplyRate::l2_gain(3, 2, 1.5).unwrap().classify();
    assert!(l2.iter().any(|c| matches!(c, SpecialCase::FiniteL2Gain { gamma } if relative_eq!(*gamma, 1.5, epsilon = 1e-12, max_relative = 1e-12))));
    // a = -1, b = 3: c = 1, r = 2, R = -ab = 3 = r² - c².
    let conic = SupplyRate::conic_ab(2, -1.0, 3.0).unwrap();
    assert!(relative_eq!(
        conic.r()[(0, 0)],
        3.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
    assert_eq!(conic, SupplyRate::conic_cr(2, 1.0, 2.0).unwrap());
    // A centre other than ±1 (a scaling by 1/c would pass above): a = 1, b = 3 is c = 2, r = 1.
    assert_eq!(
        SupplyRate::conic_ab(1, 1.0, 3.0).unwrap(),
        SupplyRate::conic_cr(1, 2.0, 1.0).unwrap()
    );
    assert!(conic.classify().iter().any(|c| matches!(c, SpecialCase::Conic { a, b, .. } if relative_eq!(*a, -1.0, epsilon = 1e-12, max_relative = 1e-12) && relative_eq!(*b, 3.0, epsilon = 1e-12, max_relative = 1e-12))));
    // A positive scaling of the triple is the same property.
    let scaled = SupplyRate::new(
        DMatrix::zeros(2, 2),
        DMatrix::identity(2, 2) * 3.0,
        DMatrix::identity(2, 2) * -1.2,
    )
    .unwrap();
    assert!(scaled.classify().iter().any(|c| matches!(c, SpecialCase::InputStrictlyPassive { delta } if relative_eq!(*delta, 0.2, epsilon = 1e-12, max_relative = 1e-12))));
    // A generic triple is none of them.
    assert!(SupplyRate::new(
        dmatrix![-1.0, 0.2; 0.2, -2.0],
        dmatrix![1.0; 0.0],
        dmatrix![0.5]
    )
    .unwrap()
    .classify()
    .is_empty());
}

#[test]
fn invalid_parameters_and_matrices_are_named() {
    assert!(matches!(
        SupplyRate::isp(2, 0.0),
        Err(SupplyError::Parameter { name: "delta", .. })
    ));
    assert!(matches!(
        SupplyRate::osp(2, f64::NAN),
        Err(SupplyError::Parameter {
            name: "epsilon",
            ..
        })
    ));
    assert!(matches!(
        SupplyRate::l2_gain(1, 1, -1.0),
        Err(SupplyError::Parameter { name: "gamma", .. })
    ));
    assert!(matches!(
        SupplyRate::conic_cr(1, 0.0, 0.0),
        Err(SupplyError::Parameter { name: "r", .. })
    ));
    assert!(matches!(
        SupplyRate::conic_ab(1, 2.0, 1.0),
        Err(SupplyError::Parameter { name: "b", .. })
    ));
    assert!(matches!(
        SupplyRate::passive(0),
        Err(SupplyError::Parameter { .. })
    ));
    assert!(matches!(
        SupplyRate::new(
            dmatrix![0.0, 1.0; 0.0, 0.0],
            DMatrix::zeros(2, 1),
            dmatrix![0.0]
        ),
        Err(SupplyError::NotSymmetric { name: "Q", .. })
    ));
    assert!(matches!(
        SupplyRate::new(dmatrix![0.0], DMatrix::zeros(2, 1), dmatrix![0.0]),
        Err(SupplyError::Shape { name: "Q", .. })
    ));
    assert!(matches!(
        SupplyRate::new(
            DMatrix::zeros(2, 2),
            DMatrix::zeros(2, 1),
            DMatrix::zeros(2, 2)
        ),
        Err(SupplyError::Shape { name: "R", .. })
    ));
    assert!(matches!(
        SupplyRate::new(dmatrix![f64::INFINITY], dmatrix![0.0], dmatrix![0.0]),
        Err(SupplyError::NonFinite { name: "Q" })
    ));
}

#[test]
fn truncated_inner_products_are_exact_for_their_interpolation() {
    // u(t) = t, y(t) = 1 − t on [0, 1], sampled at 0, ½, 1: ∫ t(1 − t) dt = 1/6 exactly for
    // linear interpolation (a product of two linear pieces is integrated exactly).
    let t = [0.0, 0.5, 1.0];
    let u: Vec<Vec<f64>> = t.iter().map(|&s| vec![s]).collect();
    let y: Vec<Vec<f64>> = t.iter().map(|&s| vec![1.0 - s]).collect();
    let lin = truncated_inner_products(&t, &u, &dmatrix![1.0], &y, Interpolation::PiecewiseLinear)
        .unwrap();
    assert!(relative_eq!(
        lin[2],
        1.0 / 6.0,
        epsilon = 1e-15,
        max_relative = 1e-14
    ));
    // Held samples: ½·(0·1) + ½·(½·½) = 1/8.
    let pc = truncated_inner_products(&t, &u, &dmatrix![1.0], &y, Interpolation::PiecewiseConstant)
        .unwrap();
    assert!(relative_eq!(
        pc[2],
        0.125,
        epsilon = 1e-15,
        max_relative = 1e-14
    ));
    assert!(matches!(
        truncated_inner_products(
            &[0.0, 0.0],
            &u[..2],
            &dmatrix![1.0],
            &y[..2],
            Interpolation::PiecewiseLinear
        ),
        Err(SupplyError::Signal { name: "times", .. })
    ));
}

proptest! {
    #![proptest_config(generators::proptest_config(64, "proptest-regressions/supply.txt"))]

    /// The supply integral of constant signals is T·w(u, y), and w is bilinear-quadratic.
    #[test]
    fn supply_integral_of_constant_signals((q, s, r, u, y) in (1usize..=3, 1usize..=3).prop_flat_map(|(ny, nu)| (matrix(ny, ny), matrix(ny, nu), matrix(nu, nu), proptest::collection::vec(-2.0..2.0f64, nu), proptest::collection::vec(-2.0..2.0f64, ny)))) {
        let supply = SupplyRate::new((&q + q.transpose()) * 0.5, s, (&r + r.transpose()) * 0.5).unwrap();
        let w = supply.evaluate(&u, &y).unwrap();
        let times = [0.0, 0.7, 2.0];
        for interp in [Interpolation::PiecewiseConstant, Interpolation::PiecewiseLinear] {
            let total = supply.supply_integral(&times, &vec![u.clone(); 3], &vec![y.clone(); 3], interp).unwrap();
            prop_assert!(relative_eq!(total[2], 2.0 * w, epsilon = 1e-12, max_relative = 1e-12));
        }
    }

    /// `classify` names exactly the cases of Definition `def:QSR-Dissipativity` a scaled
    /// passivity-family triple $c\,(Q, S, R)$ is, $c > 0$: passive is only passive; ISP($\delta$)
    /// only ISP; OSP($\varepsilon$) is OSP and the cone $[0, 1/\varepsilon]$; VSP($\varepsilon,
    /// \delta$) is VSP, and conic exactly when $\varepsilon\delta < 1/4$ (then $r^2 = 1/(4\varepsilon^2)
    /// - \delta/\varepsilon > 0$); L2 gain $\gamma$ is the gain $\gamma$ and the cone $[-\gamma, \gamma]$.
    /// Never VSP with a zero index, never ISP and OSP at once. Each index ($\delta$, $\varepsilon$,
    /// both of VSP) is read back whatever $c$.
    #[test]
    fn classify_names_exactly_the_cases_of_the_definition(n in 1usize..=4, log_c in -3.0..3.0f64, log_eps in -2.0..2.0f64, log_del in -2.0..2.0f64) {
        // Log-uniform: the ratios of scale to index, where a tolerance in the wrong units shows.
        let (c, eps, del) = (10f64.powf(log_c), 10f64.powf(log_eps), 10f64.powf(log_del));
        let scaled = |sr: SupplyRate| SupplyRate::new(sr.q() * c, sr.s() * c, sr.r() * c).unwrap();
        let kinds = |sr: SupplyRate| -> Vec<&'static str> {
            scaled(sr).classify().iter().map(|k| match k {
                SpecialCase::Passive => "passive",
                SpecialCase::InputStrictlyPassive { .. } => "isp",
                SpecialCase::OutputStrictlyPassive { .. } => "osp",
                SpecialCase::VeryStrictlyPassive { .. } => "vsp",
                SpecialCase::FiniteL2Gain { .. } => "l2",
                SpecialCase::Conic { .. } => "conic",
                _ => "other",
            }).collect()
        };
        prop_assert_eq!(kinds(SupplyRate::passive(n).unwrap()), vec!["passive"]);
        prop_assert_eq!(kinds(SupplyRate::isp(n, del).unwrap()), vec!["isp"]);
        prop_assert_eq!(kinds(SupplyRate::osp(n, eps).unwrap()), vec!["osp", "conic"]);
        let vsp = kinds(SupplyRate::vsp(n, eps, del).unwrap());
        // Away from the boundary εδ = 1/4, where the sign of r² is decided by rounding.
        if (eps * del - 0.25).abs() > 1e-6 {
            let expected = if eps * del < 0.25 { vec!["vsp", "conic"] } else { vec!["vsp"] };
            prop_assert_eq!(vsp, expected);
        }
        // L2 gain γ = ε: the cone [−γ, γ] too, and γ is read back whatever the scaling.
        prop_assert_eq!(kinds(SupplyRate::l2_gain(n, n, eps).unwrap()), vec!["l2", "conic"]);
        let l2 = scaled(SupplyRate::l2_gain(n, n, eps).unwrap()).classify();
        let near = |a: f64, b: f64| relative_eq!(a, b, max_relative = 1e-12);
        let gain = l2.iter().any(|k| matches!(k, SpecialCase::FiniteL2Gain { gamma } if near(*gamma, eps)));
        prop_assert!(gain, "{:?}", l2);
        let isp = scaled(SupplyRate::isp(n, del).unwrap()).classify();
        let read = isp.iter().any(|k| matches!(k, SpecialCase::InputStrictlyPassive { delta } if near(*delta, del)));
        prop_assert!(read, "{:?}", isp);
        let osp = scaled(SupplyRate::osp(n, eps).unwrap()).classify();
        let read = osp.iter().any(|k| matches!(k, SpecialCase::OutputStrictlyPassive { epsilon } if near(*epsilon, eps)));
        prop_assert!(read, "{:?}", osp);
        let vsp = scaled(SupplyRate::vsp(n, eps, del).unwrap()).classify();
        let read = vsp.iter().any(|k| matches!(k, SpecialCase::VeryStrictlyPassive { epsilon, delta } if near(*epsilon, eps) && near(*delta, del)));
        prop_assert!(read, "{:?}", vsp);
        let cone = scaled(SupplyRate::osp(n, eps).unwrap()).classify();
        let found = cone.iter().any(|k| matches!(k, SpecialCase::Conic { a, b, .. } if a.abs() <= 1e-9 / eps && relative_eq!(*b, 1.0 / eps, max_relative = 1e-9)));
        prop_assert!(found, "{:?}", cone);
    }
}

/// Deserialization cannot bypass validation: a 1×2 `Q` is refused with an error naming `Q`, an
/// asymmetric `R` naming `R`, and a valid supply round-trips.
#[test]
fn deserialization_validates_like_the_constructor() {
    let osp = SupplyRate::osp(1, 1.0).unwrap();
    let mut v = serde_json::to_value(&osp).unwrap();
    assert_eq!(
        serde_json::from_value::<SupplyRate>(v.clone()).unwrap(),
        osp
    );
    v["q"] = serde_json::to_value(DMatrix::<f64>::zeros(1, 2)).unwrap();
    let err = serde_json::from_value::<SupplyRate>(v.clone())
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("Q must be 1×1, got 1×2"), "{err}");
    let l2 = SupplyRate::l2_gain(2, 1, 1.0).unwrap();
    let mut v = serde_json::to_value(&l2).unwrap();
    v["r"] = serde_json::to_value(dmatrix![1.0, 1.0; 0.0, 1.0]).unwrap();
    let err = serde_json::from_value::<SupplyRate>(v)
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("R must be symmetric"), "{err}");
}

/// The counterexample proptest shrank to (session 7): $598.012\cdot$OSP($89.92$) is OSP and the
/// cone $[0, 1/89.92]$. `classify` compared the normalised $r^2 = 1/(4\varepsilon^2) \approx
/// 3.1\cdot10^{-5}$ with the unnormalised tolerance $\approx 5.4\cdot10^{-5}$ and lost the cone.
#[test]
fn a_scaled_osp_supply_keeps_its_cone() {
    let (c, eps) = (598.0120709461063, 89.91995500527634);
    let osp = SupplyRate::osp(1, eps).unwrap();
    let scaled = SupplyRate::new(osp.q() * c, osp.s() * c, osp.r() * c).unwrap();
    let cases = scaled.classify();
    assert!(
        cases.iter().any(|k| matches!(k, SpecialCase::Conic { b, .. } if relative_eq!(*b, 1.0 / eps, max_relative = 1e-9))),
        "{cases:?}"
    );
}

/// The zero supply (Q, S, R all zero) is no special case of the passivity family: S = sI needs
/// s beyond the (positive) tolerance, and s = 0 is not.
#[test]
fn the_zero_supply_is_not_passive() {
    let z = DMatrix::zeros(2, 2);
    let cases = SupplyRate::new(z.clone(), z.clone(), z).unwrap().classify();
    assert!(
        !cases.iter().any(|c| matches!(
            c,
            SpecialCase::Passive
                | SpecialCase::InputStrictlyPassive { .. }
                | SpecialCase::OutputStrictlyPassive { .. }
                | SpecialCase::VeryStrictlyPassive { .. }
        )),
        "{cases:?}"
    );
}

/// `classify` decides "S is zero" and "S = sI with s > 0" with one threshold, the rank
/// tolerance $\tau$ = `RANK_RTOL`$\cdot\|(Q, S, R)\|_{\max}\cdot\max(n_u, n_y)$: with $Q = 0$ and
/// $R = -1$, $S = \tau$ counts as zero (no special case, exactly as $S = 0$), while $S = 2\tau$
/// is input strictly passive with $\delta = -R/(2S) = 1/(4\tau)$ after normalising $S$ to $1/2$.
#[test]
fn classify_counts_s_at_the_rank_tolerance_as_zero() {
    let tau = qsr_sched::tolerance::RANK_RTOL;
    let at = |s: f64| SupplyRate::new(dmatrix![0.0], dmatrix![s], dmatrix![-1.0]).unwrap();
    assert!(at(0.0).classify().is_empty());
    assert!(at(tau).classify().is_empty(), "{:?}", at(tau).classify());
    let above = at(2.0 * tau).classify();
    assert!(
        above.iter().any(|c| matches!(c, SpecialCase::InputStrictlyPassive { delta } if relative_eq!(*delta, 0.25 / tau, max_relative = 1e-12))),
        "{above:?}"
    );
}

/// A finite L2 gain needs $R$ above the same rank tolerance $\tau$: with $Q = -1$ and $S = 0$,
/// $R = \tau$ is no gain supply (the strict threshold, as for $S$), while $R = 2\tau$ is one with
/// $\gamma = \sqrt{R/(-Q)} = \sqrt{2\tau}$; the same for the conic reading ($c = 0$, radius
/// $\sqrt{2\tau}$).
#[test]
fn classify_needs_r_above_the_rank_tolerance_for_a_gain_or_a_cone() {
    let tau = qsr_sched::tolerance::RANK_RTOL;
    let at = |r: f64| SupplyRate::new(dmatrix![-1.0], dmatrix![0.0], dmatrix![r]).unwrap();
    let gain = |r: f64| {
        at(r).classify().into_iter().find_map(|c| match c {
            SpecialCase::FiniteL2Gain { gamma } => Some(gamma),
            _ => None,
        })
    };
    assert_eq!(gain(tau), None, "{:?}", at(tau).classify());
    let g = gain(2.0 * tau).expect("R = 2τ is a gain supply");
    assert!(
        relative_eq!(g, (2.0 * tau).sqrt(), max_relative = 1e-12),
        "{g}"
    );
    // The same threshold for the conic reading (here c = 0, r² = R).
    let radius = |r: f64| {
        at(r).classify().into_iter().find_map(|c| match c {
            SpecialCase::Conic { r, .. } => Some(r),
            _ => None,
        })
    };
    assert_eq!(radius(tau), None, "{:?}", at(tau).classify());
    let r = radius(2.0 * tau).expect("R = 2τ is a conic supply");
    assert!(
        relative_eq!(r, (2.0 * tau).sqrt(), max_relative = 1e-12),
        "{r}"
    );
}

/// A finite L2 gain needs $-Q$ above the rank tolerance $\tau$ too: with $S = 0$ and $R = 1$,
/// $Q = -\tau$ counts as $Q = 0$ (no gain supply: the strict threshold, as for $R$ and $S$),
/// while $Q = -2\tau$ is one with $\gamma = \sqrt{R/(-Q)} = (2\tau)^{-1/2}$.
#[test]
fn classify_needs_minus_q_above_the_rank_tolerance_for_a_gain() {
    let tau = qsr_sched::tolerance::RANK_RTOL;
    let gain = |q: f64| {
        let cases = SupplyRate::new(dmatrix![q], dmatrix![0.0], dmatrix![1.0])
            .unwrap()
            .classify();
        let g = cases.iter().find_map(|c| match c {
            SpecialCase::FiniteL2Gain { gamma } => Some(*gamma),
            _ => None,
        });
        (g, cases)
    };
    let (g, cases) = gain(-tau);
    assert_eq!(g, None, "{cases:?}");
    let g = gain(-2.0 * tau).0.expect("Q = -2τ is a gain supply");
    assert!(
        relative_eq!(g, (2.0 * tau).sqrt().recip(), max_relative = 1e-12),
        "{g}"
    );
}

/// Very strict passivity needs both indices above the normalised tolerance $\tau_k$ (here
/// $S = 1/2$, so $\tau_k = \tau = $ `RANK_RTOL`$\cdot 1/2$): with $\delta = 1/2$ and
/// $Q = -\varepsilon$, $\varepsilon = \tau$ counts as $Q = 0$ (input strictly passive only),
/// $\varepsilon = 2\tau$ is very strictly passive; the same with the roles of $Q$ and $R$
/// exchanged.
#[test]
fn very_strict_passivity_needs_both_indices_above_the_tolerance() {
    let tau = 0.5 * qsr_sched::tolerance::RANK_RTOL;
    let vsp = |q: f64, r: f64| {
        let cases = SupplyRate::new(dmatrix![q], dmatrix![0.5], dmatrix![r])
            .unwrap()
            .classify();
        let strict = cases
            .iter()
            .any(|c| matches!(c, SpecialCase::VeryStrictlyPassive { .. }));
        (strict, cases)
    };
    for small in [-tau, -2.0 * tau] {
        let above = small < -tau;
        for (q, r) in [(small, -0.5), (-0.5, small)] {
            let (strict, cases) = vsp(q, r);
            assert_eq!(strict, above, "Q = {q:e}, R = {r:e}: {cases:?}");
            let one_sided = cases.iter().any(|c| {
                matches!(
                    c,
                    SpecialCase::InputStrictlyPassive { .. }
                        | SpecialCase::OutputStrictlyPassive { .. }
                )
            });
            assert_eq!(one_sided, !above, "Q = {q:e}, R = {r:e}: {cases:?}");
        }
    }
}
