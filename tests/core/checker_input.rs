//! The exact checker's input contract: invalid settings, inputs of the wrong size or count and
//! supplies for other dimensions are errors that name what was wrong, never panics.

use super::checker::{first_order, first_order_lag};
use nalgebra::DMatrix;
use qsr_sched::checker::*;
use qsr_sched::scheduling::SampledSchedule;
use qsr_sched::SupplyRate;

/// Invalid settings are refused by name, by the exact check and by the Monte Carlo alike:
/// zero replay sub-steps, a replay tolerance that is zero, negative or not finite.
#[test]
fn invalid_settings_are_refused_by_name() {
    let plant = first_order(0.5);
    let pas = SupplyRate::passive(1).unwrap();
    let bad = [
        (
            "replay_substeps",
            CheckerSettings {
                replay_substeps: 0,
                ..CheckerSettings::default()
            },
        ),
        (
            "replay_rtol",
            CheckerSettings {
                replay_rtol: 0.0,
                ..CheckerSettings::default()
            },
        ),
        (
            "replay_rtol",
            CheckerSettings {
                replay_rtol: -1e-3,
                ..CheckerSettings::default()
            },
        ),
        (
            "replay_rtol",
            CheckerSettings {
                replay_rtol: f64::NAN,
                ..CheckerSettings::default()
            },
        ),
        (
            "replay_rtol",
            CheckerSettings {
                replay_rtol: f64::INFINITY,
                ..CheckerSettings::default()
            },
        ),
    ];
    for (field, settings) in bad {
        assert!(
            matches!(settings.validate(), Err(CheckerError::Parameter { name, .. }) if name == field),
            "{settings:?}"
        );
        let e = check(&plant, &pas, &[1.0], &settings).unwrap_err();
        assert!(
            matches!(e, CheckerError::Parameter { name, .. } if name == field),
            "{e}"
        );
        let e = monte_carlo(&plant, &pas, &[1.0], 2, 7, &settings).unwrap_err();
        assert!(
            matches!(e, CheckerError::Parameter { name, .. } if name == field),
            "{e}"
        );
    }
    assert!(CheckerSettings::default().validate().is_ok());
}

/// Bad input is an error, not a panic, and names what was wrong: a supply for other dimensions
/// (both dimensions wrong, or one of them), a weight count that does not match the subsystems.
#[test]
fn errors_are_reported_not_panicked() {
    let plant = first_order(0.5);
    let e = check(
        &plant,
        &SupplyRate::passive(2).unwrap(),
        &[1.0],
        &CheckerSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(e, CheckerError::Parameter { name: "supply", .. }));
    assert_eq!(
        e.to_string(),
        "supply: is for n_u = 2, n_y = 2; the interconnection has n_u = 1, n_y = 1"
    );
    // One dimension wrong is as wrong as both (either shape).
    for (ny, nu) in [(2, 1), (1, 2)] {
        let supply = SupplyRate::new(
            -DMatrix::identity(ny, ny),
            DMatrix::zeros(ny, nu),
            DMatrix::identity(nu, nu),
        )
        .unwrap();
        let e = check(&plant, &supply, &[1.0], &CheckerSettings::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "supply: is for n_u = {nu}, n_y = {ny}; the interconnection has n_u = 1, n_y = 1"
            )
        );
    }
    let e = check(
        &plant,
        &SupplyRate::passive(1).unwrap(),
        &[1.0, 2.0],
        &CheckerSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(
        e,
        CheckerError::Count {
            name: "storage weights",
            ..
        }
    ));
    let e = check(
        &plant,
        &SupplyRate::passive(1).unwrap(),
        &[-1.0],
        &CheckerSettings::default(),
    )
    .unwrap_err();
    assert!(matches!(e, CheckerError::Parameter { .. }));
    let sys = first_order_lag();
    let a = SampledSchedule::constant(vec![0.0, 1.0], DMatrix::identity(1, 1)).unwrap();
    let b = SampledSchedule::constant(vec![0.0, 2.0], DMatrix::identity(1, 1)).unwrap();
    let e = ScheduledLti::new(
        vec![LtiSubsystem {
            system: sys,
            storage: DMatrix::identity(1, 1),
        }],
        vec![a],
        vec![b],
    )
    .unwrap_err();
    assert!(matches!(e, CheckerError::Grid { name: "phi_y", .. }));
}

/// The exact values $J_k$ are asked for $1 \le$ `inputs.len()` $\le K$ intervals: no input, or
/// more inputs than intervals ($K = 3$ here), is a `Count` error naming the inputs, while
/// one to three inputs give one value each.
#[test]
fn exact_values_take_one_to_k_inputs() {
    let plant = first_order(0.5);
    let supply = SupplyRate::passive(1).unwrap();
    let x0 = [nalgebra::DVector::from_element(1, 0.3)];
    let u = |k: usize| vec![nalgebra::DVector::from_element(1, 1.0); k];
    for k in [0, 4] {
        let e = exact_values(&plant, &supply, &[0.5], &x0, &u(k)).unwrap_err();
        assert!(
            matches!(e, CheckerError::Count { name, .. } if name.starts_with("inputs")),
            "{k} inputs: {e}"
        );
    }
    for k in 1..=3 {
        assert_eq!(
            exact_values(&plant, &supply, &[0.5], &x0, &u(k))
                .unwrap()
                .len(),
            k
        );
    }
}
