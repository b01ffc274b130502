//! Best QSR indices as certified brackets.
//!
//! Each index is the extreme value of a parameter $\theta$ for which the system is dissipative
//! with a supply affine in $\theta$, $(Q_0 + \theta Q_1, S_0 + \theta S_1, R_0 + \theta R_1)$:
//!
//! | index | $\theta$ | supply | sense |
//! |---|---|---|---|
//! | OSP $\varepsilon$ | $\varepsilon$ | $(-\varepsilon I, \tfrac12 I, 0)$ | max |
//! | ISP $\delta$ | $\delta$ | $(0, \tfrac12 I, -\delta I)$ | max |
//! | $\mathcal L_2$ gain $\gamma$ | $\gamma^2$ | $(-I, 0, \gamma^2 I)$ | min |
//! | conic radius $r$ about $c$ | $r^2$ | $(-I, cI, (r^2 - c^2)I)$ | min |
//! | smallest $R = \rho I$ for $(Q, S)$ | $\rho$ | $(Q, S, \rho I)$ | min |
//! | most negative $Q = -\varepsilon I$ for $(S, R)$ | $\varepsilon$ | $(-\varepsilon I, S, R)$ | max |
//!
//! **Other side.** Dissipativity implies $\Pi_0(\omega) + \theta\Pi_1(\omega) \succeq 0$ at every
//! frequency; the extreme $\theta$ of that frequency test is found by level sets
//! ([`super::levelset`], decided exactly by the even pencil), and the infeasible end is backed
//! by an evaluated negative Popov eigenvalue. **Certified side.** The feasible end is backed off
//! by a small relative step and the backed-off supply goes through the primal side of
//! [`super::verify`] (Riccati storages, then the SDP), whose storage must pass the rigorous
//! check. When the pencil fails, a grid bound refined by golden-section search and the index
//! SDP's optimum take the level set's place.

use nalgebra::DMatrix;
use serde::Serialize;

use super::lmi::SupplyFamily;
use super::{popov, Certificate, KypError, KypSettings};
use crate::linalg::{hermitian_embedding, sym_eig};
use crate::lti::{LtiError, StateSpace};
use crate::supply::SupplyRate;

/// Which index.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum IndexKind {
    /// Output-feedback passivity $\varepsilon$.
    Osp,
    /// Input-feedforward passivity $\delta$.
    Isp,
    /// Finite $\mathcal L_2$ gain $\gamma$.
    L2Gain,
    /// Conic radius $r$ about a given centre $c$.
    Conic { center: f64 },
    /// Smallest $\rho$ with $(Q, S, \rho I)$.
    MinR { q: DMatrix<f64>, s: DMatrix<f64> },
    /// Largest $\varepsilon$ with $(-\varepsilon I, S, R)$.
    MaxQ { s: DMatrix<f64>, r: DMatrix<f64> },
}

impl IndexKind {
    /// Short name used in reports.
    pub fn name(&self) -> &'static str {
        match self {
            IndexKind::Osp => "osp",
            IndexKind::Isp => "isp",
            IndexKind::L2Gain => "l2",
            IndexKind::Conic { .. } => "conic",
            IndexKind::MinR { .. } => "min_r",
            IndexKind::MaxQ { .. } => "max_q",
        }
    }
}

/// Which side of the bracket carries the certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CertifiedSide {
    Lower,
    Upper,
}

/// A certified bracket $[\text{lower}, \text{upper}]$ of an index.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IndexBracket {
    pub kind: &'static str,
    pub lower: f64,
    pub upper: f64,
    /// The certified value (the side named by `certified_side`).
    pub value: f64,
    /// The supply the certificate proves: the family at the certified $\theta$, exactly as it
    /// was checked (for $\gamma$ and $r$ the sides are $\sqrt\theta$ rounded outward, so the
    /// supply rebuilt from `value` may differ from this one in the last bit).
    pub supply: SupplyRate,
    pub certified_side: CertifiedSide,
    /// The certificate of `value`.
    pub certificate: Certificate,
    /// Frequency where the frequency-domain side is attained (∞ as `null`).
    pub omega: f64,
}

/// Golden-section iterations used to refine the frequency bound around the best grid point.
const FREQUENCY_REFINEMENT_ITERS: usize = 40;

/// Eigenvalues of $\Pi_1$ below this fraction of its norm are treated as its null space (where
/// it constrains nothing); any direction kept still yields a valid bound, so this only affects
/// tightness, never correctness.
const PENCIL_RANGE_RTOL: f64 = 1e-9;

mod certify;
mod family;
mod rounding;

use certify::{certify_near, frequency_side, FrequencySide};
use family::{family, Family};
use rounding::{conic_radius_squared, sqrt_outward};

fn supply_at(fam: &SupplyFamily, theta: f64) -> Result<SupplyRate, KypError> {
    Ok(SupplyRate::new(
        &fam.q0 + &fam.q1 * theta,
        &fam.s0 + &fam.s1 * theta,
        &fam.r0 + &fam.r1 * theta,
    )?)
}

/// Frequency-domain bound on $\theta$ at one frequency (`None`: no constraint there, as at a
/// pole on the axis or where $G(j\omega)$ overflows).
fn bound_at(sys: &StateSpace, f: &Family, omega: f64) -> Result<Option<f64>, KypError> {
    let g = match sys.freq_response(omega) {
        Ok(g) => g,
        Err(LtiError::PoleOnAxis { .. } | LtiError::Overflow { .. }) => return Ok(None),
        Err(e) => return Err(e.into()),
    };
    let pi0 = hermitian_embedding(&popov::popov_from_g(&g, &f.fam.q0, &f.fam.s0, &f.fam.r0));
    let pi1 = hermitian_embedding(&popov::popov_from_g(&g, &f.fam.q1, &f.fam.s1, &f.fam.r1));
    // maximize: θ ≤ v*Π0v / v*(−Π1)v ; minimize: θ ≥ −v*Π0v / v*Π1v.
    let h2 = if f.maximize { -&pi1 } else { pi1.clone() };
    // Restrict to the range of H2 = UΛUᵀ: for v = U_r Λ^{-1/2} w with |w| = 1, v*H2v = 1 exactly,
    // so the Rayleigh quotient is λ_min(Λ^{-1/2} U_rᵀ Π0 U_r Λ^{-1/2}) and is a valid bound.
    let (vals, vecs) = sym_eig(&h2);
    let s2 = vals.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let keep: Vec<usize> = (0..vals.len())
        .filter(|&i| vals[i] > PENCIL_RANGE_RTOL * s2)
        .collect();
    if keep.is_empty() {
        return Ok(None);
    }
    let mut basis = DMatrix::zeros(h2.nrows(), keep.len());
    for (k, &i) in keep.iter().enumerate() {
        basis.set_column(k, &(vecs.column(i) / vals[i].sqrt()));
    }
    let reduced = basis.transpose() * &pi0 * &basis;
    let ratio = crate::linalg::lambda_min(&reduced);
    Ok(Some(if f.maximize { ratio } else { -ratio }))
}

/// Best frequency bound: min over ω (maximize) or max over ω (minimize), with refinement.
fn frequency_bound(sys: &StateSpace, f: &Family, points: usize) -> Result<(f64, f64), KypError> {
    let better = |a: f64, b: f64| if f.maximize { a < b } else { a > b };
    let mut best = if f.maximize {
        f64::INFINITY
    } else {
        f64::NEG_INFINITY
    };
    let mut best_w = f64::INFINITY;
    let grid = popov::frequency_grid(sys, points.max(120));
    let mut best_k = None;
    for (k, &w) in grid.iter().enumerate() {
        if let Some(b) = bound_at(sys, f, w)? {
            if better(b, best) {
                best = b;
                best_w = w;
                best_k = Some(k);
            }
        }
    }
    // Golden-section refinement on log ω between the neighbours of the best finite grid point
    // (the grid ends at ∞, so a finite best point has a right neighbour).
    if let Some(k) = best_k {
        if best_w.is_finite() && best_w > 0.0 && k > 0 && grid[k + 1].is_finite() {
            let lo0 = if grid[k - 1] > 0.0 {
                grid[k - 1]
            } else {
                best_w * 0.5
            };
            let eval = |w: f64| -> Result<f64, KypError> {
                let b = bound_at(sys, f, w)?;
                // Minimized: the bound itself for a maximum, its negative for a minimum.
                Ok(b.map_or(f64::INFINITY, |b| if f.maximize { b } else { -b }))
            };
            let (w, v) = super::golden::minimize_log_frequency(
                eval,
                lo0,
                grid[k + 1],
                FREQUENCY_REFINEMENT_ITERS,
            )?;
            let v = if f.maximize { v } else { -v };
            if v.is_finite() && better(v, best) {
                best = v;
                best_w = w;
            }
        }
    }
    Ok((best, best_w))
}

/// The grid bound made a proved frequency side: the first of $\theta_0$ = `freq` and the levels
/// beyond it, $\theta_0 \pm 4^k\cdot 4\epsilon s$ up to a relative step of one ($s$ as in
/// [`certify`]'s back-off; the level set's [`crate::kyp::levelset::outward_levels`] in the
/// variable $\pm\theta$), whose Popov matrix at `omega` has a direction that the
/// floating-point witness proof ([`super::witness_proof`]) proves negative; `None` if none is.
/// An evaluated eigenvalue is not a proof: at an index attained at every frequency (the OSP
/// index 1 of $\operatorname{diag}(1/(s + 1), 0)$) the grid bound rounds to either side of it.
/// An infinite bound claims nothing and is returned as it is; a NaN is never a side.
fn proved_frequency_side(
    sys: &StateSpace,
    f: &Family,
    freq: f64,
    omega: f64,
) -> Result<Option<f64>, KypError> {
    if freq.is_nan() {
        return Ok(None);
    }
    if freq.is_infinite() {
        return Ok(Some(freq));
    }
    // Outward is up for a maximum, down for a minimum: t = ±θ grows outward (negation is exact).
    let sign = if f.maximize { 1.0 } else { -1.0 };
    let beyond =
        crate::kyp::levelset::outward_levels(sign * freq, certify::data_scale(sys, f) * 1e-3);
    for level in std::iter::once(freq).chain(beyond.map(|t| sign * t)) {
        let supply = supply_at(&f.fam, level)?;
        let pi = popov::popov_matrix(sys, &supply, omega)?;
        let (_, direction) = crate::linalg::hermitian_min_eig(&pi);
        if super::witness_proof::prove_direction(sys, &supply, omega, &direction).is_some() {
            return Ok(Some(level));
        }
    }
    Ok(None)
}

/// Why an index has no finite value.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum NoFiniteIndex {
    /// $A$ has an eigenvalue with $\operatorname{Re}\lambda > 0$ that the supply sees while every
    /// supply of the family has $Q \preceq 0$: the $(1,1)$ block $A^\top P + PA \preceq \hat Q
    /// \preceq 0$ of the KYP LMI forces $Px = 0$ on an unstable eigenvector $x$ (from
    /// $2\operatorname{Re}\lambda\, x^*Px \le 0$), which $\hat Qx \ne 0$ or $\hat S^\top x \ne 0$
    /// contradicts: no storage $P \succeq 0$.
    Unstable { spectral_abscissa: f64 },
    /// $A$ has eigenvalues on the imaginary axis (within
    /// [`crate::tolerance::IMAG_AXIS_RTOL`]): the $\mathcal L_2$ gain and conic radius are
    /// infinite when such a mode is controllable and observable; not computed.
    ImaginaryAxisPoles { spectral_abscissa: f64 },
    /// No value of the family admits a storage $x^\top Px$ with $P \succeq 0$ (decided from
    /// structure by [`super::levelset`]): the frequency test fails for every value (ISP of
    /// $1/(s^2+1)$, whose $\operatorname{Re} G(j\omega)$ is unbounded below near the pole), or the
    /// KYP LMI forces an indefinite $P$ (OSP of $\pm1/(s+1)^2$: $D = 0$, $R = 0$ and $CB = 0$;
    /// OSP of a system with a zero in the open right half plane, such as $(s - 1)/(s + 1)$).
    NoValue { reason: String },
    /// No value of the family fails the frequency test: the index is $+\infty$ for a maximum
    /// ($-\infty$ for a minimum), e.g. OSP of $G \equiv 0$.
    Unlimited { reason: String },
}

impl std::fmt::Display for NoFiniteIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Unstable { spectral_abscissa } => write!(f, "A has an eigenvalue with positive real part (spectral abscissa {spectral_abscissa:e}) that the supply sees, and every supply of the family has Q ⪯ 0: no storage P ⪰ 0 exists, so no finite index"),
            Self::ImaginaryAxisPoles { spectral_abscissa } => write!(f, "A has eigenvalues on the imaginary axis (spectral abscissa {spectral_abscissa:e}): the index is infinite when such a mode is controllable and observable; not computed"),
            Self::NoValue { reason } => write!(f, "no value of the family is dissipative: {reason}"),
            Self::Unlimited { reason } => write!(f, "no value of the family fails the frequency test (the index is unlimited): {reason}"),
        }
    }
}

/// The answer of [`index`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "answer", rename_all = "snake_case")]
#[non_exhaustive]
pub enum IndexAnswer {
    /// The certified side is proved for the supply exactly as given (`certificate.eta == 0`).
    Certified(IndexBracket),
    /// No exact certificate was found near the optimum — typically because none exists in
    /// floating point (the Popov function is singular at some frequency for every supply of the
    /// family: a zero on the imaginary axis, a lossless mode), sometimes because the storages
    /// found are too ill-conditioned: the certified side carries only a `dissipative_within`
    /// certificate (`certificate.eta > 0`) and is **not** a proved bound on the index.
    Within(IndexBracket),
    /// No finite index.
    NoFiniteIndex(NoFiniteIndex),
}

impl IndexAnswer {
    /// The bracket, when its certified side is proved exactly.
    pub fn certified(&self) -> Option<&IndexBracket> {
        match self {
            IndexAnswer::Certified(b) => Some(b),
            _ => None,
        }
    }
    /// The bracket, exact or within η.
    pub fn bracket(&self) -> Option<&IndexBracket> {
        match self {
            IndexAnswer::Certified(b) | IndexAnswer::Within(b) => Some(b),
            IndexAnswer::NoFiniteIndex(_) => None,
        }
    }
}

/// Whether every supply of the family has $Q(\theta) \preceq 0$ over the values the index
/// ranges over (then an unstable $A$ admits no storage).
fn family_has_nonpositive_q(kind: &IndexKind) -> bool {
    match kind {
        IndexKind::Isp | IndexKind::L2Gain | IndexKind::Conic { .. } => true,
        IndexKind::MinR { q, .. } => crate::linalg::lambda_max(q) <= 0.0,
        IndexKind::Osp | IndexKind::MaxQ { .. } => false,
    }
}

/// Compute an index of `sys` as a bracket whose certified side passed the rigorous check.
///
/// # Errors
///
/// [`KypError::Dimension`] or [`KypError::Parameter`] for a kind that does not fit the system
/// (e.g. OSP of a non-square system), [`KypError::Parameter`] or [`KypError::Lmi`] for bad
/// settings, or [`KypError::Numerical`] / [`KypError::Lmi`] for a solver failure. "No finite
/// index" is an answer ([`IndexAnswer::NoFiniteIndex`]).
///
/// ```
/// use nalgebra::DMatrix;
/// use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind};
/// use qsr_sched::kyp::KypSettings;
/// use qsr_sched::StateSpace;
///
/// let m = |x: f64| DMatrix::from_element(1, 1, x);
/// let lag = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0))?; // 1/(s + 1): gain 1
/// let IndexAnswer::Certified(b) = index(&lag, &IndexKind::L2Gain, &KypSettings::default())? else {
///     panic!("the L2 gain of a stable lag is certified")
/// };
/// assert!(b.lower <= 1.0 && 1.0 <= b.upper && (b.value - 1.0).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn index(
    sys: &StateSpace,
    kind: &IndexKind,
    settings: &KypSettings,
) -> Result<IndexAnswer, KypError> {
    settings.validate()?;
    let f = family(sys, kind)?;
    // Unless a computed pole is clearly right of the axis, the search goes first: a certified
    // side is a proof whatever A's stability (so an uncontrollable and unobservable mode on the
    // axis, as in a non-minimal realisation, does not hide a finite gain), and the Hurwitz
    // certificate (a Lyapunov solve) is needed only to explain a search that certifies nothing.
    if !(sys.spectral_abscissa().is_nan() || clearly_unstable(sys)) {
        let found = certified_bracket(sys, kind, &f, settings);
        if let Ok(IndexAnswer::Certified(_)) = found {
            return found;
        }
        return Ok(match stability_exit(sys, kind, &f) {
            Some(no) => IndexAnswer::NoFiniteIndex(no),
            None => found?,
        });
    }
    if let Some(no) = stability_exit(sys, kind, &f) {
        return Ok(IndexAnswer::NoFiniteIndex(no));
    }
    certified_bracket(sys, kind, &f, settings)
}

/// "No finite index" from the stability of $A$ (decided by [`StateSpace::is_hurwitz`]'s
/// certificate): an eigenvalue right of the axis that the supply sees while every
/// $Q(\theta) \preceq 0$ ([`super::levelset::supply_sees_unstable_modes`]; an unstable mode it
/// does not see makes no claim), or, for the $\mathcal L_2$ gain and the conic radius, any
/// other $A$ that is not proved Hurwitz.
fn stability_exit(sys: &StateSpace, kind: &IndexKind, f: &Family) -> Option<NoFiniteIndex> {
    if sys.is_hurwitz() {
        return None;
    }
    let abscissa = sys.spectral_abscissa();
    if family_has_nonpositive_q(kind) && clearly_unstable(sys) {
        // These families have Q and S fixed (θ enters R only).
        let (qh, sh, _) = super::lmi::hats(sys, &f.fam.q0, &f.fam.s0, &f.fam.r0);
        let threshold = unstable_threshold(sys);
        return super::levelset::supply_sees_unstable_modes(sys, &qh, &sh, threshold).then_some(
            NoFiniteIndex::Unstable {
                spectral_abscissa: abscissa,
            },
        );
    }
    let needs_stability = matches!(kind, IndexKind::L2Gain | IndexKind::Conic { .. });
    needs_stability.then_some(NoFiniteIndex::ImaginaryAxisPoles {
        spectral_abscissa: abscissa,
    })
}

/// [`crate::tolerance::UNSTABLE_RTOL`] relative to $\|A\|$: how far right of the axis a pole counts as unstable.
fn unstable_threshold(sys: &StateSpace) -> f64 {
    crate::tolerance::UNSTABLE_RTOL * crate::linalg::max_abs(sys.a()).max(f64::MIN_POSITIVE)
}

/// A computed pole right of the axis by more than [`unstable_threshold`].
fn clearly_unstable(sys: &StateSpace) -> bool {
    sys.spectral_abscissa() > unstable_threshold(sys)
}

/// The level set's bracket and the certificate of its certified side, as an answer.
fn certified_bracket(
    sys: &StateSpace,
    kind: &IndexKind,
    f: &Family,
    settings: &KypSettings,
) -> Result<IndexAnswer, KypError> {
    let (freq, th, cert, omega) = match frequency_side(sys, kind, f, settings)? {
        FrequencySide::Bracket {
            freq,
            theta_start,
            omega,
            offered,
        } => {
            // The level set's feasible side is decided on evaluated eigenvalues with a
            // tolerance, so where Π is singular on a band it can lie past the proved frequency
            // side: certification starts no further out, so that neither an exact nor a
            // `within` side is reported beyond it.
            let start = if f.maximize {
                theta_start.min(freq)
            } else {
                theta_start.max(freq)
            };
            let (th, cert) = certify_near(sys, kind, f, start, omega, settings, offered)?;
            (freq, th, cert, omega)
        }
        FrequencySide::NoFiniteIndex(answer) => return Ok(IndexAnswer::NoFiniteIndex(answer)),
    };
    // Report in the index's own units (γ and r are square roots of θ), each side rounded
    // outward so that it claims no more than the supply at θ proves.
    let to_index = |v: f64, up: bool| -> Result<f64, KypError> {
        Ok(match kind {
            IndexKind::L2Gain => sqrt_outward(v, up),
            // Both conic sides are finite: θ < 0 has a witness at every frequency
            // ($\Pi = \theta I - (G - c)^*(G - c)$), and the certified side passed the check.
            IndexKind::Conic { center } => {
                let r = supply_at(&f.fam, v)?.r()[(0, 0)];
                sqrt_outward(conic_radius_squared(r, *center, up), up)
            }
            _ => v,
        })
    };
    let (lower, upper, side) = if f.maximize {
        (
            to_index(th, false)?,
            to_index(freq, true)?,
            CertifiedSide::Lower,
        )
    } else {
        (
            to_index(freq, false)?,
            to_index(th, true)?,
            CertifiedSide::Upper,
        )
    };
    let exact = cert.eta == 0.0;
    ordered_sides(lower, upper)?;
    let b = IndexBracket {
        kind: kind.name(),
        lower,
        upper,
        value: if f.maximize { lower } else { upper },
        supply: supply_at(&f.fam, th)?,
        certified_side: side,
        certificate: cert,
        omega,
    };
    Ok(if exact {
        IndexAnswer::Certified(b)
    } else {
        IndexAnswer::Within(b)
    })
}

/// A bracket's sides in order, `lower` ≤ `upper` (an infinite side is allowed). The frequency
/// side is a proof and the certified side starts inside it (an exact side is a proof too), so
/// an inverted bracket can only be a defect, and a NaN side is no claim: both are refused
/// rather than reported.
fn ordered_sides(lower: f64, upper: f64) -> Result<(), KypError> {
    if lower <= upper {
        return Ok(());
    }
    Err(KypError::Numerical {
        step: "index bracket",
        reason: format!(
            "the certified side contradicts the frequency side ([{lower:e}, {upper:e}])"
        ),
    })
}

#[cfg(test)]
#[path = "frequency_tests.rs"]
mod frequency_tests;
