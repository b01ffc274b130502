//! The Popov (frequency-domain) side of the KYP lemma.
//!
//! For $j\omega$ not an eigenvalue of $A$, the input $u(t) = \operatorname{Re}(v e^{j\omega t})$ with
//! the initial state $x_0 = \operatorname{Re}((j\omega I - A)^{-1} B v)$ produces the periodic
//! response $y = \operatorname{Re}(G(j\omega) v e^{j\omega t})$, and over one period
//! $\int w(u, y)\,dt = \tfrac{\pi}{\omega} v^* \Pi(\omega) v$ with
//! $$\Pi(\omega) = \begin{bmatrix} G(j\omega) \\ I \end{bmatrix}^* \begin{bmatrix} Q & S \\ S^\top & R\end{bmatrix} \begin{bmatrix} G(j\omega) \\ I \end{bmatrix}.$$
//! Since $x$ returns to $x_0$ after each period, $V(x(T)) = V(x(0))$ at whole periods; a negative
//! eigenvalue of $\Pi(\omega)$ therefore refutes dissipativity for *every* storage function, and
//! anyone can re-check it from $(\omega, v)$ alone. At $\omega = \infty$, $\Pi = \hat R$.

use nalgebra::Complex;

use crate::linalg::{to_complex, CMatrix};
use crate::lti::StateSpace;

/// $\Pi(\omega)$ from a frequency response $G$ and a supply $(Q, S, R)$.
pub(crate) fn popov_from_g(
    g: &CMatrix,
    q: &nalgebra::DMatrix<f64>,
    s: &nalgebra::DMatrix<f64>,
    r: &nalgebra::DMatrix<f64>,
) -> CMatrix {
    let (qc, sc, rc) = (to_complex(q), to_complex(s), to_complex(r));
    let gh = g.adjoint();
    let gs = &gh * &sc;
    let h = &gh * qc * g + &gs + gs.adjoint() + rc;
    // Hermitian part only: rounding leaves a tiny skew-Hermitian residue.
    (&h + h.adjoint()) * Complex::new(0.5, 0.0)
}

/// $\Pi(\omega)$ for a system and supply; `omega = ∞` gives $\hat R$.
pub fn popov_matrix(
    sys: &StateSpace,
    supply: &crate::supply::SupplyRate,
    omega: f64,
) -> Result<CMatrix, crate::lti::LtiError> {
    let g = sys.freq_response(omega)?;
    Ok(popov_from_g(&g, supply.q(), supply.s(), supply.r()))
}

/// $\lambda_{\min}$ of a Hermitian matrix such as $\Pi(\omega)$.
pub fn hermitian_min_eigenvalue(pi: &CMatrix) -> f64 {
    crate::linalg::hermitian_min_eig(pi).0
}

/// A frequency grid adapted to the system: 0, the pole magnitudes and imaginary parts, a
/// logarithmic sweep two decades beyond the slowest and fastest poles, and $\infty$.
pub(crate) fn frequency_grid(sys: &StateSpace, points: usize) -> Vec<f64> {
    let poles = sys.poles();
    let mags: Vec<f64> = poles
        .iter()
        .map(|p| p.norm())
        .filter(|m| *m > 0.0 && m.is_finite())
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = mags.iter().copied().fold(0.0, f64::max);
    let (lo, hi) = if mags.is_empty() {
        (1e-3, 1e3)
    } else {
        (lo * 1e-2, hi * 1e2)
    };
    let (a, b) = (lo.log10(), hi.log10());
    let mut w: Vec<f64> = (0..points.max(2))
        .map(|k| 10f64.powf(a + (b - a) * k as f64 / (points.max(2) - 1) as f64))
        .collect();
    w.push(0.0);
    for p in poles
        .iter()
        .filter(|p| p.re.is_finite() && p.im.is_finite())
    {
        w.push(p.norm());
        if p.im.abs() > 0.0 {
            w.push(p.im.abs());
        }
    }
    w.sort_by(f64::total_cmp);
    w.dedup();
    w.push(f64::INFINITY);
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    /// The grid is sorted, starts at 0 and ends at $\infty$, holds every pole magnitude, and its
    /// sweep runs from two decades below the slowest non-zero pole to two above the fastest: an
    /// integrator's pole at 0 does not enter the sweep's range.
    #[test]
    fn the_grid_sweeps_two_decades_beyond_the_non_zero_poles() {
        let a = dmatrix![0.0, 0.0, 0.0; 0.0, -0.5, 0.0; 0.0, 0.0, -40.0];
        let sys = StateSpace::new(
            a,
            dmatrix![1.0; 1.0; 1.0],
            dmatrix![1.0, 1.0, 1.0],
            dmatrix![0.0],
        )
        .unwrap();
        let w = frequency_grid(&sys, 30);
        assert_eq!(w.first().map(|x| x.to_bits()), Some(0.0_f64.to_bits()));
        assert_eq!(w.last().copied(), Some(f64::INFINITY));
        assert!(w.windows(2).all(|p| p[0] < p[1]), "{w:?}");
        let sweep: Vec<f64> = w[1..w.len() - 1].to_vec();
        assert!(sweep.iter().all(|x| x.is_finite() && *x > 0.0), "{sweep:?}");
        approx::assert_relative_eq!(sweep[0], 0.5e-2, max_relative = 1e-12);
        approx::assert_relative_eq!(sweep[sweep.len() - 1], 40.0e2, max_relative = 1e-12);
        for p in [0.5, 40.0] {
            assert!(w
                .iter()
                .any(|x| approx::relative_eq!(*x, p, max_relative = 1e-12)));
        }
    }

    /// The grid holds each complex pole's imaginary part beside its magnitude (the resonance
    /// of a lightly damped mode lies near the former): for $s^2 + 2\zeta\omega_0 s + \omega_0^2$
    /// with $\zeta = 0.3$, $\omega_0 = 2$, both $\omega_0$ and $\omega_0\sqrt{1 - \zeta^2}$.
    #[test]
    fn the_grid_holds_the_damped_frequency_of_a_complex_pole() {
        let (zeta, w0) = (0.3, 2.0);
        let sys = StateSpace::new(
            dmatrix![0.0, 1.0; -w0 * w0, -2.0 * zeta * w0],
            dmatrix![0.0; 1.0],
            dmatrix![1.0, 0.0],
            dmatrix![0.0],
        )
        .unwrap();
        let w = frequency_grid(&sys, 5);
        for p in [w0, w0 * (1.0f64 - zeta * zeta).sqrt()] {
            assert!(
                w.iter()
                    .any(|x| approx::relative_eq!(*x, p, max_relative = 1e-12)),
                "{p} not in {w:?}"
            );
        }
    }
}
