//! Section V's classification of the subsystems' supplies into one special case (passive,
//! ISP, OSP, VSP, $\mathcal L_2$, conic), each read off the exact, unscaled form of its
//! definition: $(Q, S, R) = (-\varepsilon I, \tfrac12 I, 0)$ is OSP only for $\varepsilon > 0$.

use super::special_cases::{base_case, close, scalar_subs, st};
use qsr_sched::theorems::*;
use qsr_sched::SupplyRate;

/// A cone about a non-zero centre is no $\mathcal L_2$ supply ($S \ne 0$), even where its
/// $R = r^2 - c^2 > 0$: three cones about $c = 1/2$ are classified as conic, with their centres
/// and radii, not as finite gains $\sqrt R$.
#[test]
fn a_cone_off_the_origin_is_not_a_finite_gain() {
    let (times, s, n) = base_case();
    let rs = [1.0, 2.0, 1.5];
    let supplies = rs.map(|r| SupplyRate::conic_cr(n, 0.5, r).unwrap());
    let sc = special_cases(&scalar_subs(supplies.to_vec(), &s, &times, n), &st()).unwrap();
    match &sc.kind {
        SpecialCaseKind::Conic { centres, radii } => {
            assert!(centres.iter().all(|c| close(*c, 0.5)), "{centres:?}");
            assert!(radii.iter().zip(rs).all(|(a, b)| close(*a, b)), "{radii:?}");
        }
        other => panic!("expected the conic case, got {other:?}"),
    }
}

/// The strictly passive cases need strictly negative coefficients: $(q I, \tfrac12 I, 0)$ is OSP
/// for $q = -\tfrac12$ (with $\varepsilon = \tfrac12$) but no special case for $q = +\tfrac12$
/// (it would be OSP with $\varepsilon < 0$), and likewise $(0, \tfrac12 I, r I)$ is ISP only for
/// $r < 0$ and $(qI, \tfrac12 I, rI)$ VSP only for $q, r < 0$.
#[test]
fn a_strictly_passive_case_needs_negative_coefficients() {
    let (times, s, n) = base_case();
    let kind = |q: f64, r: f64| {
        let eye = nalgebra::DMatrix::<f64>::identity(n, n);
        let sup = SupplyRate::new(&eye * q, &eye * 0.5, &eye * r).unwrap();
        special_cases(&scalar_subs(vec![sup; 3], &s, &times, n), &st())
            .unwrap()
            .kind
    };
    match kind(-0.5, 0.0) {
        SpecialCaseKind::Osp { epsilons } => assert!(epsilons.iter().all(|e| close(*e, 0.5))),
        other => panic!("expected OSP, got {other:?}"),
    }
    assert!(matches!(kind(-0.5, -0.25), SpecialCaseKind::Vsp { .. }));
    assert!(matches!(kind(0.0, -0.25), SpecialCaseKind::Isp { .. }));
    for (q, r) in [(0.5, 0.0), (0.0, 0.25), (0.5, -0.25), (-0.5, 0.25)] {
        assert_eq!(kind(q, r), SpecialCaseKind::None, "q = {q}, r = {r}");
    }
}
