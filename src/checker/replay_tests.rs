//! The Monte Carlo's normal samples (Box–Muller).

use super::rand_distr_free::standard_normal;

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
