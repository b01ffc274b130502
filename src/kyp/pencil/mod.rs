//! Exact frequency search: the crossings of the Popov function from an even pencil.
//!
//! **Statement.** For $s$ not an eigenvalue of $A$ or $-A^\top$, $\Pi(s)u = 0$ with $u \ne 0$
//! iff $s$ is a finite eigenvalue of the even $(2n+m)\times(2n+m)$ pencil
//! $$\mathcal M - s\mathcal N, \quad
//! \mathcal M = \begin{bmatrix} A & 0 & B \\ -\hat Q & -A^\top & -\hat S \\ \hat S^\top & B^\top & \hat R\end{bmatrix}\!,
//! \quad \mathcal N = \begin{bmatrix} I & & \\ & I & \\ & & 0\end{bmatrix}\!,$$
//! with $\Pi(s) = \begin{bmatrix}(sI-A)^{-1}B \\ I\end{bmatrix}^{\sim}\begin{bmatrix}\hat Q & \hat S \\ \hat S^\top & \hat R\end{bmatrix}\begin{bmatrix}(sI-A)^{-1}B \\ I\end{bmatrix}$.
//! So the frequencies $\omega \ge 0$ where $\Pi(j\omega)$ is singular are among the imaginary
//! eigenvalues $j\omega$ of the pencil, and between two consecutive ones the inertia of
//! $\Pi(j\omega)$ is constant.
//!
//! *Proof outline.* Put $x = (sI - A)^{-1}Bu$ and $\lambda = (-sI - A^\top)^{-1}(\hat Qx + \hat Su)$.
//! Then $\Pi(s)u = \hat S^\top x + B^\top\lambda + \hat Ru$, and the three block rows of
//! $\mathcal M v = s\mathcal N v$, $v = (x, \lambda, u)$, are $sx = Ax + Bu$,
//! $s\lambda = -\hat Qx - A^\top\lambda - \hat Su$, $0 = \Pi(s)u$. Conversely an eigenvector
//! with $u = 0$ would make $s$ an eigenvalue of $A$ or $-A^\top$. Nothing inverts $\hat R$,
//! so the singular case ($D = 0$, $R = 0$: passivity, OSP) needs no special treatment. The
//! eigenvalues of $\Pi(j\omega)$ are continuous in $\omega$ between poles, so their signs can
//! only change at a crossing: testing $\lambda_{\min}(\Pi)$ at $0$, at each crossing, between
//! consecutive crossings, beyond the last one and at $\infty$ ($\Pi = \hat R$) decides
//! $\Pi(j\omega) \succeq 0\ \forall\omega$, however narrow a resonance is.
//!
//! The eigenvalues come from LAPACK's QZ (`dggev`) after a diagonal scaling by powers of two
//! that keeps $\mathcal N$ unchanged (similarity on the $x$, $\lambda$ blocks, free row and
//! column scaling on the $u$ block); when $\hat R$ is well conditioned, from the $2n\times 2n$
//! Hamiltonian matrix instead ([`hamiltonian`], the same finite spectrum at a fraction of the
//! cost). Each evaluated sample carries the size of the terms of $\Pi(j\omega)$, including
//! those $G(j\omega)$ is summed from, so that rounding in a cancelling $G$ (a zero near
//! $j\omega$) is never taken for a negative eigenvalue. QZ does not preserve the pencil's symmetry, so crossings
//! are accepted generously ([`PENCIL_IMAG_RTOL`]): an extra test frequency is harmless.
//!
//! References: N. A. Bruinsma and M. Steinbuch, "A fast algorithm to compute the
//! $H_\infty$-norm of a transfer function matrix", Systems & Control Letters 14 (1990);
//! S. Boyd, V. Balakrishnan and P. Kabamba, "A bisection method for computing the $H_\infty$
//! norm of a transfer matrix and related problems", Math. Control Signals Systems 2 (1989);
//! P. Benner, R. Byers, V. Mehrmann and H. Xu, "Numerical computation of deflating subspaces
//! of skew-Hamiltonian/Hamiltonian pencils", SIAM J. Matrix Anal. Appl. 24 (2002).

use nalgebra::{Complex, DMatrix};

use super::{lmi, popov, KypError, Witness};
use crate::linalg::max_abs;
use crate::lti::{LtiError, StateSpace};
use crate::supply::SupplyRate;
use crate::tolerance::{
    scaled, G_ROUNDING_ALLOWANCE, NEAR_CROSSING_RTOL, PENCIL_DOUBLE_RTOL, PENCIL_IMAG_FLOOR_RTOL,
    PENCIL_IMAG_RTOL, PENCIL_INFINITE_RTOL, PENCIL_SINGULAR_RTOL,
};

/// Sweeps of the diagonal scaling of the pencil.
const BALANCE_SWEEPS: usize = 12;

/// Points of the logarithmic safety-net grid added to the exact test frequencies.
const SAFETY_GRID_POINTS: usize = 60;

/// A crossing frequency and whether it may be a double (touching) root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Crossing {
    pub omega: f64,
    pub near_double: bool,
}

/// One evaluation of $\lambda_{\min}(\Pi(j\omega))$.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sample {
    pub omega: f64,
    pub eigenvalue: f64,
    pub direction: Vec<Complex<f64>>,
    /// $\|(Q, S, R)\|(1 + \|G(j\omega)\|_{\max})^2$, the scale of the grid witness of
    /// the tests ([`crate::tolerance::WITNESS_RTOL`]).
    pub scale: f64,
    /// $\|Q\|g^2 + 2\|S\|g + \|R\|$ with $g = \|G(j\omega)\|_{\max}$ (max-entry norms): the size
    /// of the terms summed into $\Pi$, hence of its rounding error (tighter than `scale`).
    pub magnitude: f64,
    /// Bound on the rounding of $\Pi$ caused by the rounding of $G(j\omega)$ (see [`sample`]).
    pub g_rounding: f64,
}

/// The pencil $(\mathcal M, \mathcal N)$ of the module documentation.
fn even_pencil(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    rh: &DMatrix<f64>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let dim = 2 * n + m;
    let mut mm = DMatrix::zeros(dim, dim);
    mm.view_mut((0, 0), (n, n)).copy_from(a);
    mm.view_mut((0, 2 * n), (n, m)).copy_from(b);
    mm.view_mut((n, 0), (n, n)).copy_from(&(-qh));
    mm.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    mm.view_mut((n, 2 * n), (n, m)).copy_from(&(-sh));
    mm.view_mut((2 * n, 0), (m, n)).copy_from(&sh.transpose());
    mm.view_mut((2 * n, n), (m, n)).copy_from(&b.transpose());
    mm.view_mut((2 * n, 2 * n), (m, m)).copy_from(rh);
    let mut nn = DMatrix::zeros(dim, dim);
    for i in 0..2 * n {
        nn[(i, i)] = 1.0;
    }
    (mm, nn)
}

/// The power of two nearest to `x > 0`, exponent clamped to ±60 per step.
fn pow2_near(x: f64) -> f64 {
    2f64.powi(x.log2().round().clamp(-60.0, 60.0) as i32)
}

/// Diagonal scaling $L\mathcal M R$ by powers of two (exact) with $L_iR_i = 1$ on the first
/// `n2` indices, so that $L\mathcal N R = \mathcal N$ and the eigenvalues are unchanged.
/// Osborne's iteration balances off-diagonal row and column norms on the $x$, $\lambda$
/// indices; the $u$ rows and columns (where $\mathcal N$ vanishes) are brought to the size of
/// the rest.
fn balance(mm: &mut DMatrix<f64>, n2: usize) {
    let dim = mm.nrows();
    let off = |mm: &DMatrix<f64>, i: usize| -> (f64, f64) {
        let c: f64 = (0..dim).filter(|&k| k != i).map(|k| mm[(k, i)].abs()).sum();
        let r: f64 = (0..dim).filter(|&k| k != i).map(|k| mm[(i, k)].abs()).sum();
        (c, r)
    };
    for _ in 0..BALANCE_SWEEPS {
        let mut changed = false;
        for i in 0..n2 {
            let (c, r) = off(mm, i);
            if c == 0.0 || r == 0.0 || !(c.is_finite() && r.is_finite()) {
                continue;
            }
            let f = pow2_near((r / c).sqrt());
            if c * f + r / f < 0.95 * (c + r) {
                mm.column_mut(i).scale_mut(f);
                mm.row_mut(i).scale_mut(1.0 / f);
                changed = true;
            }
        }
        let lead = max_abs(&mm.view((0, 0), (n2, n2)).into_owned());
        let target = if lead > 0.0 {
            lead
        } else {
            max_abs(mm).max(f64::MIN_POSITIVE)
        };
        for k in n2..dim {
            let r = mm.row(k).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            if r > 0.0 && (r > 2.0 * target || r < 0.5 * target) {
                mm.row_mut(k).scale_mut(pow2_near(target / r));
                changed = true;
            }
            let c = mm.column(k).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            if c > 0.0 && (c > 2.0 * target || c < 0.5 * target) {
                mm.column_mut(k).scale_mut(pow2_near(target / c));
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
}

/// Generalized eigenvalues $(\alpha_r, \alpha_i, \beta)$ of $(\mathcal M, \mathcal N)$ by QZ.
fn qz(mm: &DMatrix<f64>, nn: &DMatrix<f64>) -> Result<Vec<(f64, f64, f64)>, KypError> {
    let d = mm.nrows();
    let di = i32::try_from(d).map_err(|_| KypError::Numerical {
        step: "QZ (dggev)",
        reason: format!("pencil dimension {d} too large"),
    })?;
    let (mut a, mut b) = (mm.clone(), nn.clone());
    let (mut ar, mut ai, mut be) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let (mut vl, mut vr) = ([0.0], [0.0]);
    // One call of dggev with the workspace `work` (a query when `lwork` is −1); its `info`.
    let mut dggev = |work: &mut [f64], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: every slice has the length LAPACK expects for n = d, lda = ldb = d, no
        // vectors, and `work` has `lwork` entries (one for the query).
        unsafe {
            lapack::dggev(
                b'N',
                b'N',
                di,
                a.as_mut_slice(),
                di,
                b.as_mut_slice(),
                di,
                &mut ar,
                &mut ai,
                &mut be,
                &mut vl,
                1,
                &mut vr,
                1,
                work,
                lwork,
                &mut info,
            );
        }
        info
    };
    let mut query = [0.0];
    let info = dggev(&mut query, -1);
    if info != 0 {
        return Err(KypError::Numerical {
            step: "QZ (dggev) workspace query",
            reason: format!("info = {info}"),
        });
    }
    let lwork = (query[0] as usize).max(8 * d).max(1);
    let mut work = vec![0.0; lwork];
    let info = dggev(&mut work, i32::try_from(lwork).unwrap_or(i32::MAX));
    if info != 0 {
        let reason = if info < 0 {
            format!("argument {} is invalid", -info)
        } else {
            format!("the QZ iteration failed (info = {info})")
        };
        return Err(KypError::Numerical {
            step: "QZ (dggev)",
            reason,
        });
    }
    Ok((0..d).map(|i| (ar[i], ai[i], be[i])).collect())
}

/// Crossings with their double-root flags; `None` when the pencil is singular.
pub(crate) fn crossings_detailed(
    sys: &StateSpace,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    rh: &DMatrix<f64>,
) -> Result<Option<Vec<Crossing>>, KypError> {
    let n2 = 2 * sys.n_x();
    let (mut mm, nn) = even_pencil(sys.a(), sys.b(), qh, sh, rh);
    if !crate::linalg::all_finite(&mm) {
        return Err(KypError::Numerical {
            step: "even pencil",
            reason: "non-finite entry".into(),
        });
    }
    // A well-conditioned R̂: the same finite eigenvalues from the 2n × 2n Hamiltonian matrix,
    // balanced as the pencil would be (a similarity), at a fraction of the QZ's cost.
    if let Some(mut h) = hamiltonian::hamiltonian(sys.a(), sys.b(), qh, sh, rh) {
        balance(&mut h, n2);
        let norm = max_abs(&h);
        let eig = hamiltonian::eigenvalues(h)?;
        return Ok(Some(crossings_of(
            eig.into_iter().map(|(re, im)| (re, im, 1.0)),
            norm,
        )));
    }
    balance(&mut mm, n2);
    let dim = mm.nrows();
    let norm = max_abs(&mm);
    let eig = qz(&mm, &nn)?;
    let inf_tol = PENCIL_INFINITE_RTOL * dim as f64;
    let mut finite = Vec::with_capacity(dim);
    for &(ar, ai, be) in &eig {
        if be.abs() <= inf_tol {
            if ar.hypot(ai) <= scaled(PENCIL_SINGULAR_RTOL, norm, dim) {
                return Ok(None);
            }
            continue;
        }
        finite.push((ar, ai, be));
    }
    Ok(Some(crossings_of(finite.into_iter(), norm)))
}

/// The imaginary-axis eigenvalues $j\omega$, $\omega \ge 0$, among the finite eigenvalues
/// $(\alpha_r + j\alpha_i)/\beta$ (within [`PENCIL_IMAG_RTOL`] relative and
/// [`PENCIL_IMAG_FLOOR_RTOL`] of `norm`), sorted, with near-double ones marked.
fn crossings_of(eig: impl Iterator<Item = (f64, f64, f64)>, norm: f64) -> Vec<Crossing> {
    let mut out: Vec<Crossing> = Vec::new();
    for (ar, ai, be) in eig {
        let (re, im) = (ar / be, ai / be);
        let mag = re.hypot(im);
        if !mag.is_finite() || im < 0.0 {
            continue;
        }
        if re.abs() <= PENCIL_IMAG_RTOL * mag + PENCIL_IMAG_FLOOR_RTOL * norm {
            out.push(Crossing {
                omega: im,
                near_double: re.abs() > PENCIL_DOUBLE_RTOL * mag,
            });
        }
    }
    out.sort_by(|x, y| x.omega.total_cmp(&y.omega));
    for k in 1..out.len() {
        if out[k].omega - out[k - 1].omega <= NEAR_CROSSING_RTOL * out[k].omega {
            out[k].near_double = true;
            out[k - 1].near_double = true;
        }
    }
    out
}

pub(crate) fn popov_crossings(
    sys: &StateSpace,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    rh: &DMatrix<f64>,
) -> Result<Vec<f64>, KypError> {
    match crossings_detailed(sys, qh, sh, rh)? {
        Some(c) => Ok(c.into_iter().map(|c| c.omega).collect()),
        None => Err(KypError::Numerical {
            step: "even pencil",
            reason:
                "the pencil is singular (det Π(s) ≡ 0): its eigenvalues do not locate the crossings"
                    .into(),
        }),
    }
}

/// Test frequencies from crossings: 0, each crossing, midpoints (geometric when both are
/// positive), probes either side of possible double roots, beyond the last one, and ∞.
pub(crate) fn frequencies_from_crossings(crossings: &[Crossing]) -> Vec<f64> {
    let mut w = vec![0.0, f64::INFINITY];
    for c in crossings {
        w.push(c.omega);
        // At ω = 0 the probes are 0 again (removed by the dedup below).
        if c.near_double {
            w.push(c.omega * (1.0 - NEAR_CROSSING_RTOL));
            w.push(c.omega * (1.0 + NEAR_CROSSING_RTOL));
        }
    }
    for p in crossings.windows(2) {
        let (x, y) = (p[0].omega, p[1].omega);
        w.push(if x > 0.0 && y > 0.0 {
            (x * y).sqrt()
        } else {
            0.5 * (x + y)
        });
    }
    if let (Some(first), Some(last)) = (crossings.first(), crossings.last()) {
        w.push(0.5 * first.omega);
        w.push(if last.omega > 0.0 {
            2.0 * last.omega
        } else {
            1.0
        });
    }
    w.sort_by(f64::total_cmp);
    w.dedup();
    w
}

/// $\lambda_{\min}(\Pi(j\omega))$ for the supply $(Q, S, R)$; `None` at a pole on the axis or
/// where $G(j\omega)$ overflows (no sample, so no witness, from a value not computed).
pub(crate) fn sample(
    ev: &Evaluator,
    q: &DMatrix<f64>,
    s: &DMatrix<f64>,
    r: &DMatrix<f64>,
    supply_scale: f64,
    omega: f64,
) -> Result<Option<Sample>, KypError> {
    let (g, g_terms) = match ev.response_with_size(omega) {
        Ok(g) => g,
        Err(LtiError::PoleOnAxis { .. } | LtiError::Overflow { .. }) => return Ok(None),
        Err(e) => return Err(e.into()),
    };
    let pi = popov::popov_from_g(&g, q, s, r);
    let gnorm = g.iter().fold(0.0_f64, |a, z| a.max(z.norm()));
    let scale = supply_scale.max(f64::MIN_POSITIVE) * (1.0 + gnorm).powi(2);
    let magnitude =
        (max_abs(q) * gnorm * gnorm + 2.0 * max_abs(s) * gnorm + max_abs(r)).max(f64::MIN_POSITIVE);
    // The rounding of G itself is relative to the size of the terms it is summed from
    // (g_terms ≥ |G|; far larger where C(jωI − A)⁻¹B and D cancel), carried into Π through the
    // terms linear in G: a floor under every threshold that proves a sign.
    let n = ev.sys.n_x() as f64;
    let g_rounding = G_ROUNDING_ALLOWANCE
        * (n + 2.0)
        * f64::EPSILON
        * 2.0
        * (max_abs(q) * gnorm + max_abs(s))
        * g_terms;
    let (eigenvalue, direction) = crate::linalg::hermitian_min_eig(&pi);
    Ok(Some(Sample {
        omega,
        eigenvalue,
        direction,
        scale,
        magnitude,
        g_rounding,
    }))
}

/// $\lambda_{\min}(\Pi(j\omega))$ at every test frequency of the supply, and exactness.
pub(crate) fn scan(ev: &Evaluator, supply: &SupplyRate) -> Result<(Vec<Sample>, bool), KypError> {
    scan_until(ev, supply, |_| false)
}

/// [`scan`] in two stages: the frequencies from the crossings first and, unless one of their
/// samples satisfies `enough` (the caller has what it needs, a negative sample), then the
/// safety-net grid.
pub(crate) fn scan_until(
    ev: &Evaluator,
    supply: &SupplyRate,
    enough: impl Fn(&Sample) -> bool,
) -> Result<(Vec<Sample>, bool), KypError> {
    let sys = ev.sys;
    super::check_dims(sys, supply)?;
    let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    let crossings = crossings_detailed(sys, &qh, &sh, &rh)?;
    let exact = crossings.is_some();
    let mut first = frequencies_from_crossings(&crossings.unwrap_or_default());
    first.retain(|x| !x.is_nan());
    let mut out = Vec::with_capacity(first.len() + ev.grid.len());
    let at = |w: f64| sample(ev, supply.q(), supply.s(), supply.r(), supply.scale(), w);
    for &w in &first {
        if let Some(s) = at(w)? {
            out.push(s);
        }
    }
    if out.iter().any(&enough) {
        return Ok((out, exact));
    }
    // The grid has no NaN (finite log-spaced points, 0, the poles' moduli, ∞).
    for &w in &ev.grid {
        if !first.contains(&w) {
            if let Some(s) = at(w)? {
                out.push(s);
            }
        }
    }
    Ok((out, exact))
}

/// Wrappers for the integration tests (`tests/core/kyp_pencil.rs`); not part of the API.
#[doc(hidden)]
pub mod testing;

mod evaluator;
mod hamiltonian;
mod search;
pub(crate) use evaluator::Evaluator;
pub(crate) use search::{exact_frequency_witness, frequency_search};

#[cfg(test)]
#[path = "pencil_tests.rs"]
mod tests;
