//! LTI systems: validation, frequency response, exact ZOH simulation.

use approx::relative_eq;
use nalgebra::{dmatrix, DMatrix, DVector};
use proptest::prelude::*;
use qsr_sched::generators::{self, stable_system};
use qsr_sched::lti::{LtiError, StateSpace};

#[test]
fn first_order_lag_step_response_is_exact() {
    // ẋ = −x + u, y = x, u = 1, x(0) = 0: x(t) = 1 − e^{−t}.
    let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    let times: Vec<f64> = (0..=10).map(|k| 0.3 * k as f64).collect();
    let u = vec![DVector::from_element(1, 1.0); 10];
    let traj = sys
        .simulate_piecewise_constant(&times, &u, &DVector::zeros(1))
        .unwrap();
    for (k, t) in times.iter().enumerate() {
        assert!(relative_eq!(
            traj.outputs[k][0],
            1.0 - (-t).exp(),
            epsilon = 1e-14,
            max_relative = 1e-13
        ));
    }
    let g = sys.freq_response(1.0).unwrap()[(0, 0)];
    assert!(relative_eq!(g.re, 0.5, epsilon = 1e-15) && relative_eq!(g.im, -0.5, epsilon = 1e-15));
    assert!(sys.is_hurwitz());
}

#[test]
fn invalid_systems_are_named_errors() {
    let z = |r, c| DMatrix::<f64>::zeros(r, c);
    assert!(matches!(
        StateSpace::new(z(0, 0), z(0, 1), z(1, 0), z(1, 1)),
        Err(LtiError::Empty { name: "A", .. })
    ));
    assert!(matches!(
        StateSpace::new(z(2, 3), z(2, 1), z(1, 2), z(1, 1)),
        Err(LtiError::Shape { name: "A", .. })
    ));
    assert!(matches!(
        StateSpace::new(z(2, 2), z(3, 1), z(1, 2), z(1, 1)),
        Err(LtiError::Shape { name: "B", .. })
    ));
    assert!(matches!(
        StateSpace::new(z(2, 2), z(2, 1), z(1, 3), z(1, 1)),
        Err(LtiError::Shape { name: "C", .. })
    ));
    assert!(matches!(
        StateSpace::new(z(2, 2), z(2, 1), z(1, 2), z(2, 1)),
        Err(LtiError::Shape { name: "D", .. })
    ));
    assert!(matches!(
        StateSpace::new(dmatrix![f64::NAN], z(1, 1), z(1, 1), z(1, 1)),
        Err(LtiError::NonFinite { name: "A" })
    ));
    let osc = StateSpace::new(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    )
    .unwrap();
    assert!(!osc.is_hurwitz());
    assert!(matches!(
        osc.freq_response(1.0),
        Err(LtiError::PoleOnAxis { .. })
    ));
}

/// $G(j\omega)$ is returned wherever it is representable, and refused by name where it is
/// not, against closed forms:
/// - $A = -0.1$, $B = 1.7\cdot10^{308}$, $C = 1$ at $\omega = 2$: $G = B(0.1 - 2j)/4.01$ has both
///   parts finite, though a plain complex division by $0.1 + 2j$ forms $2B$, which overflows
///   (it was once refused as a pole on the axis);
/// - $1/(s + 1)$ at $\omega = 10^{300}$: $\operatorname{Im}G = -\omega/(1 + \omega^2)
///   = -10^{-300}$, where $|0.1 + j\omega|^2$ overflows;
/// - $A = -1$, $B = 10^{308}$, $C = 10$ at $\omega = 0$: $G = 10^{309}$ is `Overflow`, not a pole,
///   here and by the Hessenberg evaluator of the frequency scans.
#[test]
fn the_response_is_returned_where_representable_and_refused_by_name_elsewhere() {
    let sys = |a: f64, b: f64, c: f64| {
        StateSpace::new(dmatrix![a], dmatrix![b], dmatrix![c], dmatrix![0.0]).unwrap()
    };
    let g = sys(-0.1, 1.7e308, 1.0).freq_response(2.0).unwrap()[(0, 0)];
    let (re, im) = (1.7e308 / 4.01 * 0.1, -(1.7e308 / 4.01) * 2.0);
    assert!(relative_eq!(g.re, re, max_relative = 1e-15), "{g}");
    assert!(relative_eq!(g.im, im, max_relative = 1e-15), "{g}");
    let g = sys(-1.0, 1.0, 1.0).freq_response(1e300).unwrap()[(0, 0)];
    assert!(relative_eq!(g.im, -1e-300, max_relative = 1e-15), "{g}");
    assert!(g.re.abs() <= f64::MIN_POSITIVE, "{g}");
    let big = sys(-1.0, 1e308, 10.0);
    for g in [
        big.freq_response(0.0),
        qsr_sched::__kyp_pencil_testing::hessenberg_response(&big, 0.0),
    ] {
        assert!(
            matches!(g, Err(LtiError::Overflow { omega }) if omega == 0.0),
            "{g:?}"
        );
    }
}

/// A simulation needs at least two strictly increasing finite instants, one finite input of
/// length $n_u$ per interval and a finite `x0` of length $n_x$; anything else is refused by the name of the argument, and
/// the shortest valid signal (two instants, one input) runs.
#[test]
fn invalid_signals_are_named_errors() {
    let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    let u1 = vec![DVector::from_element(1, 1.0)];
    let x0 = DVector::zeros(1);
    let refused = |times: &[f64], u: &[DVector<f64>], x0: &DVector<f64>| match sys
        .simulate_piecewise_constant(times, u, x0)
    {
        Err(LtiError::Signal { name, .. }) => Some(name),
        _ => None,
    };
    assert_eq!(refused(&[], &[], &x0), Some("times"));
    assert_eq!(refused(&[0.0], &[], &x0), Some("times"));
    assert_eq!(refused(&[0.0, 0.0], &u1, &x0), Some("times"));
    assert_eq!(refused(&[f64::NAN, 1.0], &u1, &x0), Some("times"));
    assert_eq!(refused(&[0.0, 1.0, 2.0], &u1, &x0), Some("inputs"));
    assert_eq!(refused(&[0.0, 1.0], &u1, &DVector::zeros(2)), Some("x0"));
    let short = vec![DVector::zeros(0)];
    assert_eq!(refused(&[0.0, 1.0], &short, &x0), Some("inputs"));
    let nan = vec![DVector::from_element(1, f64::NAN)];
    assert_eq!(refused(&[0.0, 1.0], &nan, &x0), Some("inputs"));
    let traj = sys
        .simulate_piecewise_constant(&[0.0, 1.0], &u1, &x0)
        .unwrap();
    assert_eq!(traj.outputs.len(), 2);
    assert!(relative_eq!(
        traj.outputs[1][0],
        1.0 - (-1.0_f64).exp(),
        max_relative = 1e-13
    ));
}

/// The output at each instant is $y_k = Cx_k + Du_k$ with the input of the interval that starts
/// there, and at the last instant (where no interval starts) with the last input held: checked on
/// a two-state system with $D \ne 0$ and a different input on each interval.
#[test]
fn outputs_read_the_state_and_the_input_held_at_each_instant() {
    let sys = StateSpace::new(
        dmatrix![-1.0, 0.5; 0.0, -2.0],
        dmatrix![1.0, 0.0; 0.5, 1.0],
        dmatrix![1.0, -1.0],
        dmatrix![3.0, -2.0],
    )
    .unwrap();
    let times = [0.0, 0.25, 0.75, 1.0];
    let u: Vec<DVector<f64>> = (0..3)
        .map(|k| DVector::from_vec(vec![1.0 + k as f64, 0.5 - k as f64]))
        .collect();
    let traj = sys
        .simulate_piecewise_constant(&times, &u, &DVector::from_vec(vec![0.5, -1.0]))
        .unwrap();
    assert_eq!(traj.outputs.len(), times.len());
    for (k, (x, y)) in traj.states.iter().zip(&traj.outputs).enumerate() {
        let held = &u[k.min(u.len() - 1)];
        let want = sys.c() * x + sys.d() * held;
        assert!(
            relative_eq!(*y, want, epsilon = 1e-15, max_relative = 1e-14),
            "k = {k}: {y} against {want}"
        );
    }
}

proptest! {
    #![proptest_config(generators::proptest_config(48, "proptest-regressions/lti.txt"))]

    /// Simulating K steps of h equals one step of Kh for a constant input (semigroup property
    /// of the exact discretization), and the steady state of a constant input is −CA⁻¹Bu + Du.
    #[test]
    fn zoh_is_exact(sys in (1usize..=5, 1usize..=3, 1usize..=3).prop_flat_map(|(n, nu, ny)| stable_system(n, nu, ny)), h in 0.01..0.5f64) {
        let (ad1, bd1) = sys.zoh(4.0 * h).unwrap();
        let times: Vec<f64> = (0..=4).map(|k| h * k as f64).collect();
        let u = DVector::from_element(sys.n_u(), 1.0);
        let x0 = DVector::from_element(sys.n_x(), 0.5);
        let traj = sys.simulate_piecewise_constant(&times, &vec![u.clone(); 4], &x0).unwrap();
        let direct = &ad1 * &x0 + &bd1 * &u;
        prop_assert!(relative_eq!(traj.states[4], direct, epsilon = 1e-12, max_relative = 1e-10));
        let (ad, bd) = sys.zoh(200.0).unwrap();
        let xs = &ad * &x0 + &bd * &u;
        let ainv = sys.a().clone().try_inverse().unwrap();
        let expected = -(&ainv * sys.b() * &u);
        prop_assert!(relative_eq!(xs, expected, epsilon = 1e-8, max_relative = 1e-8));
    }
}

/// Deserialization cannot bypass validation: a 1×2 `A` is refused with an error naming `A`,
/// and a valid system round-trips.
#[test]
fn deserialization_validates_like_the_constructor() {
    let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    let mut v = serde_json::to_value(&sys).unwrap();
    assert_eq!(
        serde_json::from_value::<StateSpace>(v.clone()).unwrap(),
        sys
    );
    v["a"] = serde_json::to_value(DMatrix::<f64>::zeros(1, 2)).unwrap();
    let err = serde_json::from_value::<StateSpace>(v.clone())
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("A must be 1×1, got 1×2"), "{err}");
    v["a"] = serde_json::to_value(dmatrix![-1.0]).unwrap();
    v["e"] = serde_json::json!(1.0);
    assert!(serde_json::from_value::<StateSpace>(v).is_err());
}

/// The zero-order hold needs a step h > 0: h = 0 (and negative or non-finite steps) is an
/// error naming `h`, the smallest positive step is accepted.
#[test]
fn zoh_refuses_a_zero_step() {
    let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(
            matches!(sys.zoh(h), Err(LtiError::Signal { name: "h", .. })),
            "h = {h}"
        );
    }
    assert!(sys.zoh(f64::MIN_POSITIVE).is_ok());
}

/// The data scale is the largest absolute entry of $A$, $B$, $C$ and $D$, wherever it is.
#[test]
fn the_scale_is_the_largest_entry() {
    let m = |x: f64| DMatrix::from_element(1, 1, x);
    let mats = [m(-1.0), m(2.0), m(0.5), m(-3.0)];
    for k in 0..4 {
        let mut d = mats.clone();
        d[k] = m(-7.5);
        let sys = StateSpace::new(d[0].clone(), d[1].clone(), d[2].clone(), d[3].clone()).unwrap();
        assert_eq!(sys.scale().to_bits(), 7.5f64.to_bits(), "entry {k}");
    }
}
