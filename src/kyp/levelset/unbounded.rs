//! "No finite index" from structure (the module documentation of [`super`]):
//! $A$ with an eigenvalue in the open right half plane while $\hat Q_\theta \preceq 0$ for every
//! $\theta$, an imaginary-axis pole near which $\lambda_{\min}(\Pi_0)$ diverges while the
//! $\theta$-part of $\Pi$ is constant, or an input that every storage must route through $P$
//! in a way no $P \succeq 0$ allows.
//!
//! **Singular inputs.** Let $D = 0$ and let an input $l$ have $R_0e_l = R_1e_l = 0$ and
//! $S_1e_l = 0$ (so $\hat R_\theta e_l = 0$ and $\hat S_\theta e_l = C^\top S_0e_l$ for every
//! $\theta$), $CBe_l = 0$ and $C^\top S_0e_l \ne 0$. Then no $\theta$ admits a storage
//! $V(x) = x^\top Px$ with $P \succeq 0$ (the paper's $V \ge 0$).
//!
//! *Proof.* $M(P) \preceq 0$ has the zero diagonal entry $-\hat R_{ll}$, so its column $l$
//! vanishes: $PBe_l = \hat S_\theta e_l = C^\top S_0e_l$. Then
//! $(Be_l)^\top P(Be_l) = (CBe_l)^\top S_0e_l = 0$, so $P \succeq 0$ gives $PBe_l = 0$, which
//! contradicts $C^\top S_0e_l \ne 0$. Two more necessary conditions follow from the same
//! equality and are tested exactly too: $(CBe_l)^\top S_0e_l = (Be_l)^\top P(Be_l) \ge 0$ (OSP
//! of $-1/(s+1)$: $CB = -1$), and, when every input is singular, $B^\top C^\top S_0 = B^\top PB$
//! symmetric (for any symmetric $P$: a MIMO $CB$ that is not symmetric admits no storage).
//! E.g. OSP of $\pm1/(s+1)^2$ ($CB = 0$): for $-1/(s+1)^2$ the frequency test alone passes
//! every $\varepsilon \le -1$, yet only an indefinite $P$ satisfies the KYP LMI there. Every zero test is exact for the floats as given
//! ([`crate::kyp::exact`]), so the claim needs no tolerance.

use nalgebra::{Complex, DMatrix};

use super::{lmi, sample, Family, KypError};
use crate::linalg::{lambda_max, max_abs};
use crate::tolerance::{scaled, IMAG_AXIS_RTOL, RANK_RTOL};

/// Relative distances to an imaginary-axis pole at which divergence of $\Pi_0$ is tested.
const POLE_PROBES: [f64; 2] = [1e-4, 1e-7];

/// Growth of $|\lambda_{\min}(\Pi_0)|$ between the two probes accepted as divergence
/// (a bounded function does not grow by this factor over three decades).
const DIVERGENCE_GROWTH: f64 = 100.0;

/// Whether the supply sees an unstable mode of $A$: for $V$ an orthonormal basis of the
/// invariant subspace of the eigenvalues with $\operatorname{Re}\lambda >$ `threshold`,
/// $\hat QV \ne 0$ or $\hat S^\top V \ne 0$ (beyond [`RANK_RTOL`] of their norms).
///
/// Only then does $\hat Q \preceq 0$ rule out every storage $P \succeq 0$: on an unstable
/// eigenvector $x$, $2\operatorname{Re}\lambda\,x^*Px = x^*(A^\top P + PA)x \le x^*\hat Qx \le 0$
/// forces $Px = 0$, and then $[x; 0]$ is in the kernel of $-M(P) \succeq 0$, so
/// $M(P)[x; 0] = -[\hat Qx; \hat S^\top x] = 0$ (by induction along Jordan chains, on all of the
/// subspace). A mode the supply does not see costs a storage nothing (e.g. $P = 0$ on it).
/// `false` when the subspace cannot be computed (no claim is made then).
pub(crate) fn supply_sees_unstable_modes(
    sys: &crate::lti::StateSpace,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
    threshold: f64,
) -> bool {
    let Ok(Some(v)) = crate::linalg::invariant_subspace_right_of(sys.a(), threshold) else {
        return false;
    };
    let seen = |m: &DMatrix<f64>| (m * &v).norm() > scaled(RANK_RTOL, m.norm(), m.nrows());
    v.ncols() > 0 && (seen(qh) || seen(&sh.transpose()))
}

/// Structural reasons for "no finite index" (module documentation).
pub(super) fn structural_unbounded(f: &Family) -> Result<Option<String>, KypError> {
    if let Some(reason) = stability_unbounded(f)? {
        return Ok(Some(reason));
    }
    Ok(singular_input(f))
}

/// An unstable $A$ with $\hat Q_\theta \preceq 0$, or a divergent imaginary-axis pole.
fn stability_unbounded(f: &Family) -> Result<Option<String>, KypError> {
    let sys = f.sys;
    let (qh0, sh0, _) = lmi::hats(sys, &f.q0, &f.s0, &f.r0);
    let (qh1, sh1, _) = lmi::hats(sys, &f.q1, &f.s1, &f.r1);
    let q_fixed = max_abs(&qh1) == 0.0;
    let q_nsd = lambda_max(&qh0) <= scaled(RANK_RTOL, max_abs(&qh0), qh0.nrows());
    let abscissa = sys.spectral_abscissa();
    let a_scale = max_abs(sys.a()).max(f64::MIN_POSITIVE);
    let right = scaled(IMAG_AXIS_RTOL, max_abs(sys.a()), 1);
    // Ŝ_θ is constant only when its θ-part vanishes; otherwise only Q̂ may be relied on.
    let sh_fixed = if max_abs(&sh1) == 0.0 {
        sh0
    } else {
        DMatrix::zeros(sh0.nrows(), sh0.ncols())
    };
    let unstable = q_fixed
        && q_nsd
        && abscissa > right
        && supply_sees_unstable_modes(sys, &qh0, &sh_fixed, right);
    let on_axis =
        |p: &Complex<f64>| p.re.abs() <= scaled(IMAG_AXIS_RTOL, a_scale, 1) && p.im >= 0.0;
    let axis_poles: Vec<Complex<f64>> = if q_fixed && max_abs(&sh1) == 0.0 {
        sys.poles().into_iter().filter(on_axis).collect()
    } else {
        Vec::new()
    };
    // The robust Hurwitz test (a Lyapunov certificate) overrides eigenvalue estimates: a stiff
    // stable pole such as −1e-8 beside −1e8 is neither unstable nor on the axis. Only needed
    // when the estimates would make a claim.
    if (!unstable && axis_poles.is_empty()) || sys.is_hurwitz() {
        return Ok(None);
    }
    if unstable {
        return Ok(Some(format!("A has an eigenvalue with real part {abscissa:e} > 0 that the supply sees (Q̂V ≠ 0 or ŜᵀV ≠ 0 on its invariant subspace V) while Q̂ = CᵀQC ⪯ 0 for every θ: AᵀP + PA ⪯ Q̂ ⪯ 0 has no solution P ⪰ 0")));
    }
    for p in axis_poles {
        for side in [1.0, -1.0] {
            let at = |eta: f64| {
                if p.im > 0.0 {
                    p.im * (1.0 + side * eta)
                } else {
                    eta * a_scale
                }
            };
            let mut lams = Vec::new();
            for eta in POLE_PROBES {
                if let Some(s) = sample(&f.ev, &f.q0, &f.s0, &f.r0, 1.0, at(eta))? {
                    lams.push(s.eigenvalue);
                }
            }
            if let [l1, l2] = lams[..] {
                if l1 < 0.0 && l2 < 0.0 && l2 <= DIVERGENCE_GROWTH * l1 {
                    return Ok(Some(format!("λ_min(Π₀(jω)) diverges to −∞ at the imaginary-axis pole ω = {:e} ({l1:e} at ω = {:e}, {l2:e} at ω = {:e}) while the θ-part of Π is constant: Π_θ is indefinite for every θ", p.im, at(POLE_PROBES[0]), at(POLE_PROBES[1]))));
                }
            }
        }
    }
    Ok(None)
}

/// Singular inputs (module documentation): the first violated necessary condition.
fn singular_input(f: &Family) -> Option<String> {
    use crate::kyp::exact::{btcts_diagonal_signs, btcts_is_symmetric, product_zero_columns};
    let sys = f.sys;
    if max_abs(sys.d()) != 0.0 {
        return None;
    }
    let column_zero = |m: &DMatrix<f64>, l: usize| m.column(l).iter().all(|v| *v == 0.0);
    let singular: Vec<usize> = (0..sys.n_u())
        .filter(|&l| column_zero(&f.r0, l) && column_zero(&f.r1, l) && column_zero(&f.s1, l))
        .collect();
    if singular.is_empty() {
        return None;
    }
    let (b, c) = (sys.b(), sys.c());
    if singular.len() == sys.n_u() && btcts_is_symmetric(b, c, &f.s0) == Some(false) {
        return Some("D = 0 and R̂ = 0 for every θ, and BᵀCᵀS is not symmetric (exactly): the KYP LMI forces PB = CᵀS, so BᵀPB = BᵀCᵀS would have to be symmetric; no storage exists".into());
    }
    let cb_zero = product_zero_columns(c, b)?;
    let cts_zero = product_zero_columns(&c.transpose(), &f.s0)?;
    let signs = btcts_diagonal_signs(b, c, &f.s0)?;
    for l in singular {
        if cb_zero[l] && !cts_zero[l] {
            return Some(format!("D = 0 and input {l} has R e_{l} = 0 and CB e_{l} = 0 while Cᵀ S e_{l} ≠ 0 (exactly, for every θ): the KYP LMI forces P B e_{l} = Cᵀ S e_{l} and (B e_{l})ᵀ P (B e_{l}) = 0, which no storage P ⪰ 0 allows"));
        }
        if signs[l] == std::cmp::Ordering::Less {
            return Some(format!("D = 0 and input {l} has R e_{l} = 0 (for every θ) while (CB e_{l})ᵀ S e_{l} < 0 (exactly): the KYP LMI forces P B e_{l} = Cᵀ S e_{l}, so (B e_{l})ᵀ P (B e_{l}) < 0, which no storage P ⪰ 0 allows"));
        }
    }
    None
}
