//! $\mathcal{H}_\infty$ norm by Hamiltonian eigenvalues (Bruinsma–Steinbuch), independent of any SDP.
//!
//! For $A$ Hurwitz and $\gamma > \sigma_{\max}(D)$, $\gamma$ is a singular value of $G(j\omega)$ iff
//! $j\omega$ is an eigenvalue of
//! $$H(\gamma) = \begin{bmatrix} A + BR^{-1}D^\top C & BR^{-1}B^\top \\ -C^\top(I + DR^{-1}D^\top)C & -(A + BR^{-1}D^\top C)^\top\end{bmatrix}\!\!,
//! \quad R = \gamma^2 I - D^\top D.$$ The iteration keeps a lower bound
//! $\gamma_{lb}$ attained at known frequencies, tests $\gamma = (1 + 2\tau)\gamma_{lb}$, and when
//! $H(\gamma)$ has imaginary eigenvalues $j\omega_1 < \dots < j\omega_k$ raises $\gamma_{lb}$ to the
//! largest $\sigma_{\max}(G(j m_i))$ at the midpoints $m_i$; it stops when none remain, giving
//! $\|G\|_\infty \in [\gamma_{lb}, (1+2\tau)\gamma_{lb}]$.

use nalgebra::DMatrix;

use crate::linalg::max_abs;
use crate::lti::StateSpace;
use crate::tolerance::{HINF_RTOL, IMAG_AXIS_RTOL};

use super::KypError;

/// A two-sided bracket of $\|G\|_\infty$ and the frequency where the lower side is attained.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HinfBracket {
    pub lower: f64,
    pub upper: f64,
    pub omega_peak: f64,
}

fn sigma_max_at(sys: &StateSpace, omega: f64) -> Result<f64, KypError> {
    let g = sys.freq_response(omega)?;
    let h = g.adjoint() * &g;
    let e = crate::linalg::sym_eig(&crate::linalg::hermitian_embedding(&h)).0;
    Ok(e.last().copied().unwrap_or(0.0).max(0.0).sqrt())
}

/// $\|G\|_\infty$ of a stable system.
pub fn hinf_norm(sys: &StateSpace) -> Result<HinfBracket, KypError> {
    if !sys.is_hurwitz() {
        return Err(KypError::NotStable { spectral_abscissa: sys.spectral_abscissa() });
    }
    // Initial lower bound: D, DC gain, and the poles' frequencies.
    let mut cands = vec![0.0, f64::INFINITY];
    for p in sys.poles().into_iter().filter(|p| p.re.is_finite() && p.im.is_finite()) {
        cands.push(p.norm());
        cands.push(p.im.abs());
    }
    let (mut lb, mut w_peak) = (0.0, 0.0);
    for w in cands {
        let s = sigma_max_at(sys, w)?;
        if s > lb {
            lb = s;
            w_peak = w;
        }
    }
    if lb == 0.0 {
        return Ok(HinfBracket { lower: 0.0, upper: 0.0, omega_peak: 0.0 });
    }
    for _ in 0..100 {
        let gamma = (1.0 + 2.0 * HINF_RTOL) * lb;
        let mut omegas = imaginary_frequencies(sys, gamma)?;
        if omegas.is_empty() {
            return Ok(HinfBracket { lower: lb, upper: gamma, omega_peak: w_peak });
        }
        omegas.sort_by(f64::total_cmp);
        let mut mids: Vec<f64> = omegas.windows(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        mids.extend_from_slice(&omegas);
        let mut improved = false;
        for m in mids {
            let s = sigma_max_at(sys, m)?;
            if s > lb {
                lb = s;
                w_peak = m;
                improved = true;
            }
        }
        if !improved {
            // Imaginary eigenvalues that σ_max(G(jω)) does not confirm: H(γ) is ill-conditioned
            // (typically γ ≈ σ_max(D), the peak at ω = ∞). Widen the test until it is clean.
            return widen_upper(sys, lb, w_peak);
        }
    }
    Err(KypError::Numerical { step: "H∞ Hamiltonian iteration", reason: "did not converge in 100 iterations".into() })
}

/// Does $H(\gamma)$ have an eigenvalue on the imaginary axis (with a positive imaginary part)?
fn imaginary_frequencies(sys: &StateSpace, gamma: f64) -> Result<Vec<f64>, KypError> {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let n = sys.n_x();
    let r = DMatrix::identity(sys.n_u(), sys.n_u()) * (gamma * gamma) - d.transpose() * d;
    let rinv = r.try_inverse().ok_or(KypError::Numerical { step: "H∞ Hamiltonian", reason: "γ²I − DᵀD is singular".into() })?;
    let ak = a + b * &rinv * d.transpose() * c;
    let h12 = b * &rinv * b.transpose();
    let h21 = -(c.transpose() * (DMatrix::identity(sys.n_y(), sys.n_y()) + d * &rinv * d.transpose()) * c);
    let h = crate::linalg::block2(&ak, &h12, &h21, &(-ak.transpose()));
    let scale = max_abs(&h).max(f64::MIN_POSITIVE);
    let eig = crate::linalg::eigenvalues(&h).ok_or(KypError::Numerical { step: "H∞ Hamiltonian", reason: "the Schur decomposition of H(γ) did not converge".into() })?;
    Ok(eig.iter().filter(|z| z.re.abs() <= IMAG_AXIS_RTOL * scale * (2 * n) as f64 && z.im > 0.0).map(|z| z.im).collect())
}

/// Upper side when the Hamiltonian test is unreliable just above `lb`: the smallest
/// $\gamma = (1 + 2\tau 10^k)\,\gamma_{lb}$ with a clean test.
fn widen_upper(sys: &StateSpace, lb: f64, w_peak: f64) -> Result<HinfBracket, KypError> {
    for k in 1..=8 {
        let gamma = lb * (1.0 + 2.0 * HINF_RTOL * 10f64.powi(k));
        if imaginary_frequencies(sys, gamma)?.is_empty() {
            return Ok(HinfBracket { lower: lb, upper: gamma, omega_peak: w_peak });
        }
    }
    Err(KypError::Numerical { step: "H∞ Hamiltonian iteration", reason: format!("imaginary-axis eigenvalues persist up to γ = {:e} without a matching σ_max(G(jω))", lb * (1.0 + 2e8 * HINF_RTOL)) })
}
