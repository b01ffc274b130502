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
            if f != 1.0 && c * f + r / f < 0.95 * (c + r) {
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
            if r > 0.0 && pow2_near(target / r) != 1.0 && (r > 2.0 * target || r < 0.5 * target) {
                mm.row_mut(k).scale_mut(pow2_near(target / r));
                changed = true;
            }
            let c = mm.column(k).iter().fold(0.0_f64, |a, v| a.max(v.abs()));
            if c > 0.0 && pow2_near(target / c) != 1.0 && (c > 2.0 * target || c < 0.5 * target) {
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

/// $\lambda_{\min}(\Pi(j\omega))$ for the supply $(Q, S, R)$; `None` at a pole on the axis.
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
        Err(LtiError::PoleOnAxis { .. }) => return Ok(None),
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
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    fn sorted_eigs(mm: &DMatrix<f64>, nn: &DMatrix<f64>) -> Vec<(f64, f64)> {
        let mut e: Vec<(f64, f64)> = qz(mm, nn)
            .expect("QZ")
            .into_iter()
            .filter(|&(_, _, b)| b.abs() > 1e-12)
            .map(|(ar, ai, b)| (ar / b, ai / b))
            .collect();
        e.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        e
    }

    /// `crossings_of` keeps exactly the eigenvalues $(\alpha_r + j\alpha_i)/\beta$ within the
    /// stated distance of the closed upper imaginary half-axis, as $\omega = \alpha_i/\beta$, sorted;
    /// it marks as near-double those off the axis by more than [`PENCIL_DOUBLE_RTOL`] and those
    /// closer than [`NEAR_CROSSING_RTOL`] to a neighbour.
    #[test]
    fn crossings_are_the_eigenvalues_on_the_upper_imaginary_axis() {
        let norm = 10.0;
        let eig = [
            (0.0, 6.0, 3.0),         // 2j (β ≠ 1)
            (3.0 + 1e-12, 5.0, 1.0), // 3 + 5j: off the axis, though α_r is near an integer
            (4.0, 4.0, 2.0),         // 2 + 2j
            (0.0, -7.0, 1.0),        // −7j: lower half-axis
            (1e-8, 9.0, 1.0),        // within 1e-6 relative, beyond 1e-10: near-double
            (0.0, 4.0 + 4e-6, 1.0),  // 4 + 4e-6 beside 4: near each other
            (0.0, 4.0, 1.0),
            (0.0, 30.0, 1.0),   // 30j, alone
            (5e-10, 1e-3, 1.0), // within the floor 1e-10·norm of 1e-3j: near-double
            (0.0, 0.0, 1.0),    // exactly 0: on the axis
            (1e-4, 1e4, 1e4),   // 1e-8 + j (β ≫ 1): near-double
        ];
        let c = crossings_of(eig.into_iter(), norm);
        let got: Vec<(f64, bool)> = c.iter().map(|c| (c.omega, c.near_double)).collect();
        let want = vec![
            (0.0, false),
            (1e-3, true),
            (1.0, true),
            (2.0, false),
            (4.0, true),
            (4.0 + 4e-6, true),
            (9.0, true),
            (30.0, false),
        ];
        assert_eq!(got, want);
        // Neighbours exactly NEAR_CROSSING_RTOL·ω apart count as near. Built exactly: a gap d
        // on the grid 2⁻⁵³, ω₂ ≈ d/RTOL with fl(RTOL·ω₂) = d, and ω₁ = ω₂ − d (exact on it).
        let ulp = f64::EPSILON / 2.0;
        let pair = (0..64)
            .flat_map(|j| {
                let d = ((NEAR_CROSSING_RTOL / ulp).round() + j as f64) * ulp;
                (-32..32).map(move |k| {
                    let w2 = d / NEAR_CROSSING_RTOL + k as f64 * f64::EPSILON;
                    (w2 - d, w2)
                })
            })
            .find(|&(w1, w2)| w2 - w1 == NEAR_CROSSING_RTOL * w2)
            .expect("an exact pair");
        let c = crossings_of([(0.0, pair.0, 1.0), (0.0, pair.1, 1.0)].into_iter(), norm);
        assert!(c.iter().all(|c| c.near_double), "{pair:?}: {c:?}");
    }

    #[test]
    fn balancing_keeps_the_eigenvalues() {
        let a = dmatrix![-1.0, 1e4; 0.0, -2.0];
        let b = dmatrix![1e-3; 1.0];
        let c = dmatrix![1.0, 1e-2];
        let sys = StateSpace::new(a, b, c, dmatrix![0.5]).expect("system");
        let (qh, sh, rh) = lmi::hats(&sys, &dmatrix![-1.0], &dmatrix![0.0], &dmatrix![2.0]);
        let (mm, nn) = even_pencil(sys.a(), sys.b(), &qh, &sh, &rh);
        let mut bal = mm.clone();
        balance(&mut bal, 4);
        let (e1, e2) = (sorted_eigs(&mm, &nn), sorted_eigs(&bal, &nn));
        assert_eq!(e1.len(), e2.len());
        for (x, y) in e1.iter().zip(&e2) {
            let size = x.0.hypot(x.1).max(1.0);
            assert!(
                (x.0 - y.0).abs() + (x.1 - y.1).abs() <= 1e-8 * size,
                "{e1:?} vs {e2:?}"
            );
        }
        // The balanced matrix is better scaled.
        assert!(max_abs(&bal) <= max_abs(&mm));
    }

    /// The balancing reaches its fixed point on ill-scaled pencils: a state similarity by
    /// $2^{\pm 30}$ and inputs of size $2^{30}$, as is, with every entry of the data scaled by
    /// $2^{-40}$ (slow poles: entries far below 1), and with $R = 2^{60}I$ (a $u$ block far
    /// above the rest, which only the $u$ scaling can bring down). After it, on the $x$,
    /// $\lambda$ indices every off-diagonal row sum is within a factor 4 of its column sum (a
    /// larger ratio would still be improved by more than 5 %), the $u$ rows and columns are
    /// within a factor 2 of the size of the leading block, and the scaling is a similarity
    /// there ($L_iR_i = 1$, so $L\mathcal NR = \mathcal N$): every $m_{ij}m_{ji}$ of the leading
    /// block is unchanged.
    #[test]
    fn balancing_reaches_its_fixed_point() {
        let tiny = 2f64.powi(-60);
        for (scale, r_size, b_size) in [
            (1.0, 1.0, 1.0),
            (2f64.powi(-40), 1.0, 1.0),
            (1.0, 2f64.powi(60), 1.0),
            (1.0, tiny, tiny),
        ] {
            let mut g = crate::generators::instances::rng(47);
            let (n, m) = (4, 2);
            let t: Vec<f64> = (0..n)
                .map(|i| 2f64.powi(30 * (i as i32 % 3) - 30))
                .collect();
            let a0 =
                crate::generators::instances::randn(&mut g, n, n) - DMatrix::identity(n, n) * 3.0;
            let a = DMatrix::from_fn(n, n, |i, j| a0[(i, j)] * t[j] / t[i] * scale);
            let b = DMatrix::from_fn(n, m, |i, j| {
                (1.0 + (i + j) as f64) / t[i] * 2f64.powi(30) * scale * b_size
            });
            let c = DMatrix::from_fn(1, n, |_, j| t[j] * scale);
            let sys = StateSpace::new(a, b, c, DMatrix::zeros(1, m)).expect("system");
            let q = dmatrix![-1.0];
            let r = DMatrix::identity(m, m) * r_size;
            let (qh, sh, rh) = lmi::hats(&sys, &q, &DMatrix::zeros(1, m), &r);
            let (mm, _) = even_pencil(sys.a(), sys.b(), &qh, &sh, &rh);
            let mut bal = mm.clone();
            let n2 = 2 * n;
            balance(&mut bal, n2);
            let dim = n2 + m;
            for i in 0..n2 {
                let col: f64 = (0..dim)
                    .filter(|&k| k != i)
                    .map(|k| bal[(k, i)].abs())
                    .sum();
                let row: f64 = (0..dim)
                    .filter(|&k| k != i)
                    .map(|k| bal[(i, k)].abs())
                    .sum();
                assert!(
                    row <= 4.0 * col && col <= 4.0 * row,
                    "{scale:e}, {r_size:e}: index {i}: row {row:e}, column {col:e}"
                );
                for j in 0..n2 {
                    assert_eq!(bal[(i, j)] * bal[(j, i)], mm[(i, j)] * mm[(j, i)]);
                }
            }
            let lead = max_abs(&bal.view((0, 0), (n2, n2)).into_owned());
            for k in n2..dim {
                let r = bal.row(k).iter().fold(0.0_f64, |x, v| x.max(v.abs()));
                let c = bal.column(k).iter().fold(0.0_f64, |x, v| x.max(v.abs()));
                assert!(
                    r <= 2.0 * lead && r >= 0.5 * lead,
                    "{scale:e}, {r_size:e}: u row {k}: {r:e} vs {lead:e}"
                );
                assert!(
                    c <= 2.0 * lead && c >= 0.5 * lead,
                    "{scale:e}, {r_size:e}: u column {k}: {c:e} vs {lead:e}"
                );
            }
        }
    }

    /// With a vanishing leading block (no $x$, $\lambda$ entries to measure against) the $u$
    /// rows and columns are measured against the largest entry: when the $x$, $\lambda$ row and
    /// column sums are already equal and each $u$ row and column holds an entry of that size,
    /// nothing is scaled.
    #[test]
    fn balancing_without_a_leading_block_measures_against_the_largest_entry() {
        let mm = dmatrix![0.0, 0.0, 2.0; 0.0, 0.0, 3.0; 2.0, 3.0, 4.0];
        let mut bal = mm.clone();
        balance(&mut bal, 2);
        assert_eq!(bal, mm);
    }

    /// The $u$ rows and columns are scaled, separately, by the power of two nearest to
    /// $t/r$ exactly when their largest entry $r$ is outside $[t/2, 2t]$, $t$ the size of the
    /// leading block: inside it they are left as they are, however far from $t$ (pencils
    /// whose $x$, $\lambda$ sums are already balanced, at $t = 4$ and $t = 1/4$), and outside
    /// it one step brings them to $t$.
    #[test]
    fn u_rows_and_columns_move_only_from_outside_a_factor_two() {
        let pencil = |t: f64, row: [f64; 2], col: [f64; 2]| dmatrix![0.0, t, col[0]; t, 0.0, col[1]; row[0], row[1], 0.0];
        for (t, row, col) in [
            (4.0, [7.0, 1.0], [2.4, 1.0]),
            (4.0, [2.4, 1.0], [7.0, 1.0]),
            (0.25, [0.14, 0.1], [0.45, 0.1]),
            (0.25, [0.45, 0.1], [0.14, 0.1]),
        ] {
            let mm = pencil(t, row, col);
            let mut bal = mm.clone();
            balance(&mut bal, 2);
            assert_eq!(bal, mm, "t = {t}, row {row:?}, column {col:?}");
        }
        let mut bal = pencil(1.0, [16.0, 1.0], [16.0, 1.0]);
        balance(&mut bal, 2);
        assert_eq!(bal, pencil(1.0, [1.0, 1.0 / 16.0], [1.0, 1.0 / 16.0]));
    }

    /// A sample's sizes are the formulas stated on [`Sample`] and in [`sample`]:
    /// `magnitude` $= \|Q\|g^2 + 2\|S\|g + \|R\|$, `scale` $= s(1 + g)^2$ ($s$ the supply's
    /// scale), `g_rounding` $= 16(n + 2)\cdot 2\epsilon(\|Q\|g + \|S\|)\,g_{\rm terms}$, with
    /// $g = \|G(j\omega)\|_{\max}$, $g_{\rm terms}$ the size of the terms $G$ is summed from,
    /// and max-entry norms; the eigenvalue is $\lambda_{\min}(\Pi(j\omega))$ with its unit
    /// eigenvector.
    #[test]
    fn sample_sizes_are_the_stated_formulas() {
        let sys = StateSpace::new(
            dmatrix![-1.0, 2.0, 0.0; 0.0, -3.0, 1.0; 0.5, 0.0, -2.0],
            dmatrix![1.0, 0.0; 0.3, 2.0; 0.0, 1.5],
            dmatrix![1.0, 0.5, 0.0; 0.0, 2.0, 1.0],
            dmatrix![0.1, 0.0; 0.2, 0.3],
        )
        .expect("system");
        let (q, s, r) = (
            dmatrix![-3.0, 0.5; 0.5, -1.0],
            dmatrix![0.7, -0.2; 0.1, 0.4],
            dmatrix![2.0, 0.3; 0.3, 1.0],
        );
        let ev = Evaluator::new(&sys);
        let (omega, supply_scale) = (0.8, 5.0);
        let got = sample(&ev, &q, &s, &r, supply_scale, omega)
            .expect("no failure")
            .expect("not a pole");
        let (g, g_terms) = ev.response_with_size(omega).expect("not a pole");
        let gn = g.iter().fold(0.0_f64, |a, z| a.max(z.norm()));
        assert!(
            gn > 1.2 && g_terms > gn,
            "a fixture with g ≠ 1: {gn}, {g_terms}"
        );
        let (mq, ms, mr) = (3.0, 0.7, 2.0);
        let eq = |x: f64, y: f64| {
            approx::relative_eq!(x, y, epsilon = 0.0, max_relative = 8.0 * f64::EPSILON)
        };
        assert!(
            eq(got.magnitude, mq * gn * gn + 2.0 * ms * gn + mr),
            "{got:?}"
        );
        assert!(eq(got.scale, supply_scale * (1.0 + gn).powi(2)), "{got:?}");
        let rounding = crate::tolerance::G_ROUNDING_ALLOWANCE
            * 5.0
            * 2.0
            * f64::EPSILON
            * (mq * gn + ms)
            * g_terms;
        assert!(
            eq(got.g_rounding, rounding),
            "{} vs {rounding}",
            got.g_rounding
        );
        let pi = popov::popov_from_g(&g, &q, &s, &r);
        let lam = crate::linalg::hermitian_min_eig(&pi).0;
        assert!(
            eq(got.eigenvalue, lam) && got.omega.to_bits() == omega.to_bits(),
            "{got:?}"
        );
    }

    #[test]
    fn test_frequencies_from_crossings() {
        let c = [
            Crossing {
                omega: 1.0,
                near_double: false,
            },
            Crossing {
                omega: 4.0,
                near_double: true,
            },
        ];
        let w = frequencies_from_crossings(&c);
        for x in [
            0.0,
            0.5,
            1.0,
            2.0,
            4.0 * (1.0 - NEAR_CROSSING_RTOL),
            4.0,
            4.0 * (1.0 + NEAR_CROSSING_RTOL),
            8.0,
            f64::INFINITY,
        ] {
            assert!(w.contains(&x), "{x} missing from {w:?}");
        }
        assert!(w.windows(2).all(|p| p[0] < p[1]));
        assert_eq!(frequencies_from_crossings(&[]), vec![0.0, f64::INFINITY]);
        // Between consecutive crossings, one of them at ω = 0, the sign of Π is tested at a
        // frequency strictly inside: the arithmetic midpoint when the geometric one is 0.
        let at = |omega: f64| Crossing {
            omega,
            near_double: false,
        };
        let c = [at(0.0), at(3.0), at(12.0)];
        let w = frequencies_from_crossings(&c);
        for p in c.windows(2) {
            let (lo, hi) = (p[0].omega, p[1].omega);
            assert!(w.iter().any(|&x| lo < x && x < hi), "({lo}, {hi}): {w:?}");
        }
        assert!(w.contains(&1.5) && w.contains(&6.0), "{w:?}");
        // A lone crossing at ω = 0 still leaves a test frequency beyond it.
        let w = frequencies_from_crossings(&[at(0.0)]);
        assert_eq!(w, vec![0.0, 1.0, f64::INFINITY]);
    }

    #[test]
    fn first_order_lag_l2_crossing() {
        // |1/(jω + 1)|² = γ² at ω = √(1/γ² − 1).
        let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0])
            .expect("system");
        let gamma: f64 = 0.5;
        let (qh, sh, rh) = lmi::hats(
            &sys,
            &dmatrix![-1.0],
            &dmatrix![0.0],
            &dmatrix![gamma * gamma],
        );
        let c = popov_crossings(&sys, &qh, &sh, &rh).expect("crossings");
        assert_eq!(c.len(), 1, "{c:?}");
        assert!((c[0] - 3f64.sqrt()).abs() < 1e-12, "{c:?}");
    }
}
