//! Golden-section search for the minimum of a function of one variable on an interval.
//!
//! **Statement.** For $f$ unimodal on $[a, b]$, each step keeps a sub-interval of relative
//! length $\varphi = (\sqrt5 - 1)/2$ that contains the minimizer, reusing one of the two
//! interior evaluations; after $k$ steps the interval has length $\varphi^k(b - a)$. For any
//! other $f$ the result is still the best of the points evaluated, which is all its callers
//! use (a frequency where a function is small: a bound that is attained, or a hint).

/// The best point evaluated by `iters` golden-section steps on $[a, b]$ and its value
/// (`f` may fail; the first error is returned).
pub(crate) fn minimize<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    iters: usize,
) -> Result<(f64, f64), E> {
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let (mut lo, mut hi) = (a, b);
    let (mut x1, mut x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    let mut best = if f1 <= f2 { (x1, f1) } else { (x2, f2) };
    for _ in 0..iters {
        if f1 < f2 {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - phi * (hi - lo);
            f1 = f(x1)?;
        } else {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + phi * (hi - lo);
            f2 = f(x2)?;
        }
        for (x, v) in [(x1, f1), (x2, f2)] {
            if v < best.1 {
                best = (x, v);
            }
        }
    }
    Ok(best)
}

/// [`minimize`] on $\log\omega$ over the frequencies $[\omega_{lo}, \omega_{hi}]$ (both positive
/// and finite), `f` taking $\omega$: the best frequency evaluated and its value. A resonance's
/// width is relative to its frequency, so the steps are.
pub(crate) fn minimize_log_frequency<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    omega_lo: f64,
    omega_hi: f64,
    iters: usize,
) -> Result<(f64, f64), E> {
    let (x, v) = minimize(|x| f(x.exp()), omega_lo.ln(), omega_hi.ln(), iters)?;
    Ok((x.exp(), v))
}

#[cfg(test)]
mod tests {
    use super::minimize;

    /// The minimizer of $(x - 0.3)^2$ on $[-1, 2]$ is found to within $10^{-7}$ in 40 steps
    /// ($\varphi^{40}\cdot 3 \approx 1.3\cdot10^{-8}$), and of a decreasing function at the right end.
    #[test]
    fn finds_the_minimizer_of_unimodal_functions() {
        let (x, v) = minimize(|x| Ok::<_, ()>((x - 0.3) * (x - 0.3)), -1.0, 2.0, 40).unwrap();
        assert!((x - 0.3).abs() < 1e-7 && v < 1e-14, "{x} {v}");
        let (x, _) = minimize(|x| Ok::<_, ()>(-x), 0.0, 1.0, 40).unwrap();
        assert!(x > 1.0 - 1e-7, "{x}");
        let (x, _) = minimize(Ok::<_, ()>, 0.0, 1.0, 40).unwrap();
        assert!(x < 1e-7, "{x}");
        assert_eq!(minimize(|_| Err::<f64, _>("no"), 0.0, 1.0, 5), Err("no"));
    }

    /// With no steps the result is the better of the two interior points $b - \varphi(b - a)$
    /// and $a + \varphi(b - a)$, whichever side the minimum is on.
    #[test]
    fn without_steps_the_better_interior_point_is_returned() {
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let (lo, hi) = (1.0 - phi, phi);
        let (x, _) = minimize(|x| Ok::<_, ()>((x - 0.1).abs()), 0.0, 1.0, 0).unwrap();
        assert!((x - lo).abs() < 1e-15, "{x}");
        let (x, _) = minimize(|x| Ok::<_, ()>((x - 0.9).abs()), 0.0, 1.0, 0).unwrap();
        assert!((x - hi).abs() < 1e-15, "{x}");
    }
}
