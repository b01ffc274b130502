//! "No finite index" from structure (the module documentation of [`super`]):
//! $A$ with an eigenvalue in the open right half plane while $\hat Q_\theta \preceq 0$ for every
//! $\theta$, an imaginary-axis pole near which $\lambda_{\min}(\Pi_0)$ diverges while the
//! $\theta$-part of $\Pi$ is constant, an input that every storage must route through $P$
//! in a way no $P \succeq 0$ allows, or a zero of $G$ in the open right half plane that the
//! supply sees (through the inverse system, or the zero dynamics of relative degree one).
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
//!
//! **Inverse system.** Let $S$ and $R$ not depend on $\theta$ and $D$ be invertible. The change
//! of variables $u = D^{-1}(y - Cx)$ is the congruence
//! $T = \begin{bmatrix} I & 0 \\ -D^{-1}C & D^{-1}\end{bmatrix}$ of the KYP matrix:
//! $T^\top M_G(P)T = M_{G^{-1}}(P)$ for the inverse system
//! $G^{-1} = (A - BD^{-1}C,\ BD^{-1},\ -D^{-1}C,\ D^{-1})$ (input $y$, output $u$) with the
//! supply $(R, S^\top, Q_\theta)$. So the storages of $G$ are exactly those of $G^{-1}$, whose
//! $\hat Q = (D^{-1}C)^\top R(D^{-1}C)$ and $\hat S$ do not depend on $\theta$. When that
//! $\hat Q \preceq 0$ and the poles of $G^{-1}$ (the zeros of $G$) include one in the open right
//! half plane that this supply sees, the argument of [`supply_sees_unstable_modes`] applied to
//! $G^{-1}$ leaves no storage $P \succeq 0$ for any $\theta$. E.g. OSP ($R = 0$) of the all-pass
//! $(s - 1)/(s + 1)$: the frequency test passes every $\varepsilon \le -1$, with $P = -1$.
//!
//! **Relative degree one.** Let $D = 0$, $\hat R_\theta \equiv 0$ on every input (so every
//! storage has $PB = C^\top S_0$) and $CB$ invertible, and let $V$ span an invariant subspace of
//! $A_0 = A - B(CB)^{-1}CA$ for eigenvalues $\Lambda$ in the open right half plane (zeros of
//! $G$; $CA_0 = 0$ puts $V$ in $\ker C$, so $\hat Q_\theta V = 0$). *Proof* that
//! $C^\top S_0(CB)^{-1}CAV \ne 0$ rules out every $P \succeq 0$: with $U = -(CB)^{-1}CAV$,
//! $AV = V\Lambda - BU$ and $V^*PBU = V^*C^\top S_0U = 0$, so the state block of $M(P) \preceq 0$
//! gives $X\Lambda + \Lambda^*X \preceq 0$ for $X = V^*PV \succeq 0$, hence $X = 0$ ($-\Lambda$ is
//! Hurwitz) and $PV = 0$; then the block is zero on $V$, so it annihilates $V$:
//! $PAV - \hat QV = -PBU = -C^\top S_0U = 0$, a contradiction.

use nalgebra::{Complex, DMatrix};

use super::{lmi, sample, Family, KypError};
use crate::linalg::{lambda_max, max_abs};
use crate::tolerance::{scaled, IMAG_AXIS_RTOL, INVERSE_RCOND_MIN, RANK_RTOL, UNSTABLE_RTOL};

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

/// $\hat Q \preceq 0$ (to [`RANK_RTOL`] of its scale), an eigenvalue of $A$ right of the axis
/// by more than [`IMAG_AXIS_RTOL`]$\cdot\|A\|$, and the supply sees its invariant subspace
/// ([`supply_sees_unstable_modes`]): then no storage $P \succeq 0$ exists, unless $A$ is proved
/// Hurwitz after all (the caller's check, only needed when this holds).
fn unstable_modes_seen_under_nsd_q(
    sys: &crate::lti::StateSpace,
    qh: &DMatrix<f64>,
    sh: &DMatrix<f64>,
) -> bool {
    let q_nsd = lambda_max(qh) <= scaled(RANK_RTOL, max_abs(qh), qh.nrows());
    let right = scaled(IMAG_AXIS_RTOL, max_abs(sys.a()), 1);
    q_nsd && sys.spectral_abscissa() > right && supply_sees_unstable_modes(sys, qh, sh, right)
}

/// Structural reasons for "no finite index" (module documentation).
pub(super) fn structural_unbounded(f: &Family) -> Result<Option<String>, KypError> {
    if let Some(reason) = stability_unbounded(f)? {
        return Ok(Some(reason));
    }
    // The exact tests first: they need no tolerance.
    if let Some(reason) = singular_input(f) {
        return Ok(Some(reason));
    }
    Ok(zero_dynamics_unbounded(f).or_else(|| relative_degree_one_zero_dynamics(f)))
}

/// The inverse of a square matrix with $\sigma_{\min} >$ [`INVERSE_RCOND_MIN`]$\cdot\sigma_{\max}$.
fn well_conditioned_inverse(m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    if m.nrows() != m.ncols() || m.nrows() == 0 {
        return None;
    }
    let sv = m.singular_values();
    let well_conditioned = sv.min() > INVERSE_RCOND_MIN * sv.max();
    if !well_conditioned {
        return None;
    }
    m.clone().try_inverse()
}

/// The inverse system $G^{-1} = (A - BD^{-1}C,\ BD^{-1},\ -D^{-1}C,\ D^{-1})$, when $D$ is
/// square and $\sigma_{\min}(D) >$ [`INVERSE_RCOND_MIN`]$\cdot\sigma_{\max}(D)$.
fn inverse_system(sys: &crate::lti::StateSpace) -> Option<crate::lti::StateSpace> {
    let d_inv = well_conditioned_inverse(sys.d())?;
    let b_di = sys.b() * &d_inv;
    let a_z = sys.a() - &b_di * sys.c();
    let c_i = -(&d_inv * sys.c());
    crate::lti::StateSpace::new(a_z, b_di, c_i, d_inv).ok()
}

/// Unstable zero dynamics that the supply sees (module documentation of [`super`],
/// *inverse system*): $S$ and $R$ fixed, $D$ invertible, and the inverse system with the supply
/// $(R, S^\top, Q_\theta)$ meets [`unstable_modes_seen_under_nsd_q`] (its $\hat Q$ and $\hat S$
/// do not depend on $\theta$, which enters its $R$ only).
fn zero_dynamics_unbounded(f: &Family) -> Option<String> {
    if max_abs(&f.s1) != 0.0 || max_abs(&f.r1) != 0.0 {
        return None;
    }
    let inv = inverse_system(f.sys)?;
    let (qh, sh, _) = lmi::hats(&inv, &f.r0, &f.s0.transpose(), &f.q0);
    if !unstable_modes_seen_under_nsd_q(&inv, &qh, &sh) || inv.is_hurwitz() {
        return None;
    }
    let abscissa = inv.spectral_abscissa();
    Some(format!("D is invertible and the zero dynamics A − BD⁻¹C have an eigenvalue with real part {abscissa:e} > 0 that the supply sees: the storages of G for (Q, S, R) are those of its inverse G⁻¹ = (A − BD⁻¹C, BD⁻¹, −D⁻¹C, D⁻¹) for (R, Sᵀ, Q) (a congruence of the KYP LMI), whose Q̂ = (D⁻¹C)ᵀR(D⁻¹C) ⪯ 0 for every θ, so no storage P ⪰ 0 exists"))
}

/// An unstable $A$ with $\hat Q_\theta \preceq 0$, or a divergent imaginary-axis pole.
fn stability_unbounded(f: &Family) -> Result<Option<String>, KypError> {
    let sys = f.sys;
    let (qh0, sh0, _) = lmi::hats(sys, &f.q0, &f.s0, &f.r0);
    let (qh1, sh1, _) = lmi::hats(sys, &f.q1, &f.s1, &f.r1);
    let q_fixed = max_abs(&qh1) == 0.0;
    let abscissa = sys.spectral_abscissa();
    let a_scale = max_abs(sys.a()).max(f64::MIN_POSITIVE);
    // A pole at 0 is probed at η‖A‖, or at η when A = 0 (no time scale to take: at
    // η·MIN_POSITIVE, G would overflow and no probe be taken).
    let zero_pole_scale = if max_abs(sys.a()) > 0.0 { a_scale } else { 1.0 };
    // Ŝ_θ is constant only when its θ-part vanishes; otherwise only Q̂ may be relied on.
    let sh_fixed = if max_abs(&sh1) == 0.0 {
        sh0
    } else {
        DMatrix::zeros(sh0.nrows(), sh0.ncols())
    };
    let unstable = q_fixed && unstable_modes_seen_under_nsd_q(sys, &qh0, &sh_fixed);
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
                    eta * zero_pole_scale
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

/// Unstable zero dynamics of a strictly proper system of relative degree one that the supply
/// sees (module documentation of [`super`], *relative degree one*): $D = 0$, $\hat R_\theta
/// \equiv 0$ on every input, $CB$ invertible, and $A_0 = A - B(CB)^{-1}CA$ with an eigenvalue
/// right of the axis by more than [`UNSTABLE_RTOL`]$\cdot\|A_0\|$ whose invariant subspace $V$
/// has $C^\top S_0(CB)^{-1}CAV \ne 0$ (beyond [`RANK_RTOL`]).
fn relative_degree_one_zero_dynamics(f: &Family) -> Option<String> {
    let sys = f.sys;
    let all_singular = max_abs(&f.r0) == 0.0 && max_abs(&f.r1) == 0.0 && max_abs(&f.s1) == 0.0;
    if max_abs(sys.d()) != 0.0 || !all_singular {
        return None;
    }
    let (a, b, c) = (sys.a(), sys.b(), sys.c());
    let cb_inv = well_conditioned_inverse(&(c * b))?;
    let gain = &cb_inv * (c * a);
    let a0 = a - b * &gain;
    let right = UNSTABLE_RTOL * max_abs(&a0).max(max_abs(a)).max(f64::MIN_POSITIVE);
    let v = crate::linalg::invariant_subspace_right_of(&a0, right).ok()??;
    let m = c.transpose() * &f.s0 * &gain;
    let seen = (&m * &v).norm() > scaled(RANK_RTOL, m.norm(), m.nrows());
    if !seen {
        return None;
    }
    let abscissa = a0
        .complex_eigenvalues()
        .iter()
        .fold(f64::NEG_INFINITY, |m, z| m.max(z.re));
    Some(format!("D = 0 and R̂ = 0 for every θ with CB invertible, and the zero dynamics A₀ = A − B(CB)⁻¹CA have an eigenvalue with real part {abscissa:e} > 0 that the supply sees: on its invariant subspace V (CV = 0) the KYP LMI forces PV = 0 for P ⪰ 0 and then CᵀS(CB)⁻¹CAV = 0, which fails; no storage P ⪰ 0 exists"))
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::StateSpace;
    use nalgebra::dmatrix;

    /// The inverse system inverts the transfer function, $G(j\omega)G^{-1}(j\omega) = I$, and
    /// exists only for a square $D$ with $\sigma_{\min}(D) > 10^{-8}\sigma_{\max}(D)$: for
    /// $D = \operatorname{diag}(10^4, 10^{-3})$ (ratio $10^{-7}$), not for
    /// $\operatorname{diag}(10^4, 10^{-5})$ (ratio $10^{-9}$), a singular $D$ or a tall one.
    #[test]
    fn the_inverse_system_inverts_g() {
        let a = dmatrix![-1.0, 2.0; 0.0, -3.0];
        let b = dmatrix![1.0, 0.0; 0.5, 1.0];
        let c = dmatrix![1.0, -1.0; 0.0, 2.0];
        let sys = |d| StateSpace::new(a.clone(), b.clone(), c.clone(), d).unwrap();
        let g = sys(dmatrix![2.0, 0.3; -0.1, 1.0]);
        let inv = inverse_system(&g).unwrap();
        for omega in [0.0, 0.3, 1.0, 7.0] {
            let prod = g.freq_response(omega).unwrap() * inv.freq_response(omega).unwrap();
            let eye = nalgebra::DMatrix::<nalgebra::Complex<f64>>::identity(2, 2);
            assert!((prod - eye).norm() < 1e-12, "ω = {omega}");
        }
        assert!(inverse_system(&sys(dmatrix![1e4, 0.0; 0.0, 1e-3])).is_some());
        assert!(inverse_system(&sys(dmatrix![1e4, 0.0; 0.0, 1e-5])).is_none());
        assert!(inverse_system(&sys(dmatrix![1.0, 2.0; 2.0, 4.0])).is_none());
        let tall = StateSpace::new(
            a.clone(),
            b.columns(0, 1).into(),
            c.clone(),
            dmatrix![1.0; 0.0],
        );
        assert!(inverse_system(&tall.unwrap()).is_none());
    }

    /// The SISO family $(q_1\theta, \tfrac12, r_1\theta)$, maximised: ISP for
    /// $(q_1, r_1) = (0, -1)$, OSP for $(-1, 0)$.
    fn half_s_family(sys: &StateSpace, q1: f64, r1: f64) -> Family<'_> {
        let z = dmatrix![0.0];
        let (q1, s0, r1) = (dmatrix![q1], dmatrix![0.5], dmatrix![r1]);
        super::super::family(sys, &z, &q1, &s0, &z, &z, &r1, true).unwrap()
    }

    /// The stability exit of the ISP family $(0, \tfrac12, -\delta)$ (Q̂ fixed and ⪯ 0, Ŝ
    /// fixed): "no value" for $1/(s - 1)$ (an unstable pole that $\hat S = \tfrac12 C^\top$
    /// sees) and for $1/s^2$ ($\operatorname{Re}G(j\omega) = -1/\omega^2 \to -\infty$ at the
    /// double pole on the axis, no unstable mode), none for the stable $1/(s + 1)$.
    #[test]
    fn the_stability_exit_sees_unstable_and_axis_poles() {
        let isp = |a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>| {
            let sys = StateSpace::new(a, b, c, dmatrix![0.0]).unwrap();
            stability_unbounded(&half_s_family(&sys, 0.0, -1.0)).unwrap()
        };
        let lag = |pole: f64| isp(dmatrix![pole], dmatrix![1.0], dmatrix![1.0]);
        let unstable = lag(1.0).expect("1/(s - 1) has no value");
        assert!(unstable.contains("real part"), "{unstable}");
        let double = isp(
            dmatrix![0.0, 1.0; 0.0, 0.0],
            dmatrix![0.0; 1.0],
            dmatrix![1.0, 0.0],
        );
        let axis = double.expect("1/s² has no value");
        assert!(axis.contains("diverges"), "{axis}");
        assert!(lag(-1.0).is_none());
    }

    /// The relative-degree-one rule claims nothing when the supply does not see the unstable
    /// zero dynamics, even at the threshold's boundary $\|C^\top S(CB)^{-1}CAV\| = 0$: $G = 1/s$
    /// realised with a decoupled mode at $+1$ ($A = \operatorname{diag}(1, 0)$, $B = e_2$,
    /// $C = e_2^\top$, so $CA = 0$ and $A_0 = A$) is passive with the storage
    /// $P = \operatorname{diag}(0, \tfrac12) \succeq 0$ ($PB = \tfrac12 C^\top$, $A^\top P + PA = 0$),
    /// so OSP at $\varepsilon = 0$ has a value. With $C = (1, 1)$, $B = (1, 1)^\top$
    /// ($CB = 2$, $A_0$ keeps the eigenvalue $1$ with $CA \ne 0$ on it) the rule fires.
    #[test]
    fn the_relative_degree_one_rule_needs_the_supply_to_see_the_mode() {
        let osp = |b: DMatrix<f64>, c: DMatrix<f64>| {
            let a = dmatrix![1.0, 0.0; 0.0, 0.0];
            let sys = StateSpace::new(a, b, c, dmatrix![0.0]).unwrap();
            relative_degree_one_zero_dynamics(&half_s_family(&sys, -1.0, 0.0))
        };
        assert_eq!(osp(dmatrix![0.0; 1.0], dmatrix![0.0, 1.0]), None);
        let seen = osp(dmatrix![1.0; 1.0], dmatrix![1.0, 1.0]);
        assert!(seen.is_some_and(|r| r.contains("zero dynamics")));
    }

    /// [`supply_sees_unstable_modes`] at its threshold's boundary: a supply exactly zero on the
    /// unstable invariant subspace does not see it, also where $\hat Q = 0$ makes the threshold
    /// 0; one non-zero there does. $1/(s + 1)$ with a decoupled mode at $+1$:
    /// $A = \operatorname{diag}(1, -1)$, $B = e_2$, $C = e_2^\top$, $V = e_1$.
    #[test]
    fn a_supply_zero_on_the_unstable_modes_does_not_see_them() {
        let sys = StateSpace::new(
            dmatrix![1.0, 0.0; 0.0, -1.0],
            dmatrix![0.0; 1.0],
            dmatrix![0.0, 1.0],
            dmatrix![0.0],
        )
        .unwrap();
        let zero = DMatrix::zeros(2, 2);
        assert!(!supply_sees_unstable_modes(
            &sys,
            &zero,
            &dmatrix![0.0; 0.5],
            0.0
        ));
        assert!(supply_sees_unstable_modes(
            &sys,
            &zero,
            &dmatrix![0.5; 0.5],
            0.0
        ));
        let q = dmatrix![-1.0, 0.0; 0.0, 0.0];
        assert!(supply_sees_unstable_modes(
            &sys,
            &q,
            &dmatrix![0.0; 0.5],
            0.0
        ));
    }
}
