//! The Monte Carlo: its normal samples (Box–Muller) and its invariance under shifting time.

use super::rand_distr_free::standard_normal;
use super::REPLAY_JUMP_FRACTION;

/// Box–Muller gives standard normal samples: over 40 000 seeded draws the mean is within
/// 0.03 of 0, the variance within 0.04 of 1, the fourth moment within 0.2 of 3, and
/// $P(|X| < 1)$ within 0.01 of $\operatorname{erf}(1/\sqrt 2) = 0.6827$ (each about five
/// standard errors).
#[test]
fn box_muller_samples_are_standard_normal() {
    let mut rng = crate::generators::instances::rng(20261217);
    let n = 40_000;
    let xs: Vec<f64> = (0..n).map(|_| standard_normal(&mut rng)).collect();
    let mean = xs.iter().sum::<f64>() / n as f64;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
    let m4 = xs.iter().map(|x| x.powi(4)).sum::<f64>() / n as f64;
    let inside = xs.iter().filter(|x| x.abs() < 1.0).count() as f64 / n as f64;
    assert!(mean.abs() < 0.03, "mean {mean}");
    assert!((var - 1.0).abs() < 0.04, "variance {var}");
    assert!((m4 - 3.0).abs() < 0.2, "fourth moment {m4}");
    assert!((inside - 0.682_689).abs() < 0.01, "P(|X| < 1) = {inside}");
}

/// The Monte Carlo depends on the grid's durations only: on $1/(s + 1)$ with storage
/// $\tfrac12x^2$, the passive supply and a grid shifted by 8 (dyadic times, so the durations
/// are the same floats), the relative minimum and the disagreement are the same, since the scale
/// uses the horizon $t_K - t_0$.
#[test]
fn the_monte_carlo_is_invariant_under_shifting_time() {
    use crate::checker::{monte_carlo, CheckerSettings, LtiSubsystem, ScheduledLti};
    use crate::scheduling::SampledSchedule;
    use crate::{StateSpace, SupplyRate};
    use nalgebra::DMatrix;
    let m = |x: f64| DMatrix::from_element(1, 1, x);
    let plant = |t0: f64| {
        let times: Vec<f64> = [0.0, 0.25, 1.0, 2.0].iter().map(|t| t + t0).collect();
        let one = SampledSchedule::constant(times, m(1.0)).unwrap();
        let system = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0)).unwrap();
        let sub = LtiSubsystem {
            system,
            storage: m(0.5),
        };
        ScheduledLti::new(vec![sub], vec![one.clone()], vec![one]).unwrap()
    };
    let supply = SupplyRate::passive(1).unwrap();
    let set = CheckerSettings::default();
    let at = |t0| monte_carlo(&plant(t0), &supply, &[1.0], 6, 11, &set).unwrap();
    let (base, shifted) = (at(0.0), at(8.0));
    assert!(base.min_relative > 0.0);
    assert!(approx::relative_eq!(
        base.min_relative,
        shifted.min_relative,
        max_relative = 1e-12
    ));
    assert!(approx::relative_eq!(
        base.max_disagreement,
        shifted.max_disagreement,
        epsilon = 1e-15,
        max_relative = 1e-6
    ));
}

/// The refined grid of the replay: on $0 < 0.5 < 2$ with $m = 2$, the sub-steps $0, 0.25$ and
/// $0.5, 1.25$, each interval's extra sample at $t_{j+1} - 10^{-9}h_j$ ($0.5 - 0.5\cdot10^{-9}$,
/// $2 - 1.5\cdot10^{-9}$: relative to the interval, so it stays inside a short one), the end
/// time, the owners of the sub-intervals and the marks of $t_1, t_2$.
#[test]
fn the_refined_grid_places_the_jump_sample_relative_to_its_interval() {
    let g = super::refined_grid(&[0.0, 0.5, 2.0], 2);
    let want = [
        0.0,
        0.25,
        0.5 - 0.5 * REPLAY_JUMP_FRACTION,
        0.5,
        1.25,
        2.0 - 1.5 * REPLAY_JUMP_FRACTION,
        2.0,
    ];
    assert_eq!(g.times.len(), want.len());
    for (got, want) in g.times.iter().zip(want) {
        assert!(approx::relative_eq!(
            *got,
            want,
            epsilon = 0.0,
            max_relative = 1e-15
        ));
    }
    assert_eq!(g.owner, vec![0, 0, 0, 1, 1, 1, 1]);
    assert_eq!(g.marks, vec![3, 6]);
}
