//! Section V (`Discussion`): the special cases of Definition `def:QSR-Dissipativity` through
//! whichever theorem applies, with the simplified formulas computed on their own code path
//! (so that tests can compare them with the general theorems).
//!
//! * Passive ($0, \tfrac12\mathbf{1}, 0$), Theorem 2: $\bar{\mathcal{G}}$ passive.
//! * ISP ($R_i = -\delta_i\mathbf{1}$), Theorem 2: $R = -\delta\mathbf{1}$,
//!   $\delta = \delta_{\min}\inf_t\sum_i\nu_{u,i}^2(t)$ (`eqn:QSR_delta_ISP_not_strictly_active`,
//!   equal to `eqn:QSR_delta_ISP_fully_active` since $\nu_{u,i} = 0$ off $\mathcal{F}_u(t)$).
//! * OSP ($Q_i = -\varepsilon_i\mathbf{1}$), Theorem 2: $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$
//!   (`eqn:QSR_epsilon_OSP`); Theorem 1: $Q = -\varepsilon_{\min}\mathbf{1}$,
//!   $S = \varepsilon_{\min}\sum_i\frac{\bar\sigma_{y,i}^2}{2\varepsilon_i}\mathbf{1}$,
//!   $R = \big(N\sum_i\frac{\bar\sigma_{y,i}^4}{4\varepsilon_i} - \varepsilon_{\min}(\sum_i\frac{\bar\sigma_{y,i}^2}{2\varepsilon_i})^2\big)\mathbf{1}\succeq 0$.
//!   **The paper's "$R = 0$ iff $\bar\sigma_{y,i}^2/\sqrt{\varepsilon_i} = k$" is false**: the
//!   second inequality of its chain, $\sum_i\sqrt{\varepsilon_i}b_i\ge\min_i\sqrt{\varepsilon_i}\sum_ib_i$
//!   with $b_i > 0$, is an equality only when every $\varepsilon_i$ is equal. Correct: $R = 0$ iff all
//!   $\varepsilon_i$ are equal *and* all $\bar\sigma_{y,i}$ are equal (for $N\ge2$). Counterexample:
//!   $\varepsilon = (1, 4)$, $\bar\sigma_y^2 = (1, 2)$ gives $\bar\sigma_{y,i}^2/\sqrt{\varepsilon_i} = 1$ for
//!   both and $R = 1 - 0.5625 = 0.4375$ (see [`osp_theorem1_r`]).
//! * $\mathcal{L}_2$ ($-\mathbf{1}, 0, \gamma_i^2\mathbf{1}$), Theorem 2: $Q = -\mathbf{1}/\bar\sigma_\Psi^2$,
//!   $R = \bar\sigma_u\max_i\gamma_i^2\mathbf{1}$ (`eqn:QSR_finite_L2_pre_scaling`), i.e. gain
//!   $\gamma = \bar\sigma_\Psi\sqrt{\bar\sigma_u}\max_i\gamma_i$ (`eqn:QSR_finite_L2_after_scaling`);
//!   Theorem 1: $R = N\sum_i\gamma_i^2\bar\sigma_{y,i}^2\bar\sigma_{u,i}^2$ (`eqn:QSR_finite_L2_using_theorem_1_general`).
//! * VSP, Theorem 2: $\varepsilon$ as OSP, $\delta$ as ISP.
//! * Conic ($-\mathbf{1}, c_i\mathbf{1}, (r_i^2-c_i^2)\mathbf{1}$), Theorem 1: $c = \sum_ic_i\bar\sigma_{y,i}^2$,
//!   $r^2 = N\sum_i\bar r_i^2$, $\bar r_i$ by `eqn:QSR_conic_r_bar`, and by `eqn:QSR_conic_r_bar_2`
//!   (valid when $\Phi_{u,i} = \Phi_{y,i}^\top$, i.e. $c_i\ne0$; then $\bar\sigma_{u,i} = \bar\sigma_{y,i}$,
//!   $\bar\nu_{u,i} = \bar\nu_{y,i}$).

use nalgebra::DMatrix;

use super::theorem1::{theorem1, NuReading, Theorem1};
use super::theorem2::{theorem2, Theorem2};
use super::{dims, ScheduledSubsystem, TheoremError, TheoremSettings};
use crate::linalg::max_abs;
use crate::scheduling::{nu_bar, nu_bar_sum, sigma_bar, sigma_bar_psi, sigma_bar_sum, Schedule};
use crate::supply::SupplyRate;
use crate::tolerance::{scaled, RANK_RTOL};

/// The special case shared by every subsystem, with its parameters per subsystem.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SpecialCaseKind {
    /// All passive.
    Passive,
    /// All ISP with $\delta_i$.
    Isp { deltas: Vec<f64> },
    /// All OSP with $\varepsilon_i$.
    Osp { epsilons: Vec<f64> },
    /// All VSP.
    Vsp {
        epsilons: Vec<f64>,
        deltas: Vec<f64>,
    },
    /// All finite $\mathcal{L}_2$ gain $\gamma_i$.
    L2 { gammas: Vec<f64> },
    /// All conic with centre $c_i$ and radius $r_i$.
    Conic { centres: Vec<f64>, radii: Vec<f64> },
    /// Not all of one special case (in the exact, unscaled form of the definition).
    None,
}

/// Section V for the given subsystems.
#[derive(Debug, Clone)]
pub struct SpecialCases {
    /// The shared case.
    pub kind: SpecialCaseKind,
    /// Theorem 2 on the data (when the case is one where the paper uses it).
    pub theorem2: Option<Theorem2>,
    /// Theorem 1 on the data (OSP, $\mathcal{L}_2$, conic).
    pub theorem1: Option<Theorem1>,
    /// The simplified formula of Theorem 2's conclusion.
    pub simplified_theorem2: Option<SupplyRate>,
    /// The simplified formula of Theorem 1's conclusion.
    pub simplified_theorem1: Option<SupplyRate>,
    /// Conic: $\bar r_i$ by `eqn:QSR_conic_r_bar`.
    pub conic_r_bar: Vec<f64>,
    /// Conic: $\bar r_i$ by `eqn:QSR_conic_r_bar_2` (it applies to every cone the
    /// classification finds: their radius is positive).
    pub conic_r_bar_2: Vec<f64>,
    /// $\mathcal{L}_2$ via Theorem 2: the gain $\gamma = \bar\sigma_\Psi\sqrt{\bar\sigma_u}\max_i\gamma_i$.
    pub l2_gain_theorem2: Option<f64>,
}

fn scalar_of(m: &DMatrix<f64>, tol: f64) -> Option<f64> {
    if m.nrows() != m.ncols() {
        return if max_abs(m) <= tol { Some(0.0) } else { None };
    }
    let c = m[(0, 0)];
    (max_abs(&(m - DMatrix::identity(m.nrows(), m.nrows()) * c)) <= tol).then_some(c)
}

fn classify(s: &SupplyRate) -> Vec<SpecialCaseKind> {
    let tol = scaled(RANK_RTOL, s.scale().max(1.0), s.n_u().max(s.n_y()));
    let (q, sv, r) = (
        scalar_of(s.q(), tol),
        scalar_of(s.s(), tol),
        scalar_of(s.r(), tol),
    );
    let near = |a: f64, b: f64| (a - b).abs() <= tol;
    let mut out = Vec::new();
    if let (Some(q), Some(sv), Some(r)) = (q, sv, r) {
        let square = s.n_u() == s.n_y();
        if square && near(sv, 0.5) {
            match (near(q, 0.0), near(r, 0.0)) {
                (true, true) => out.push(SpecialCaseKind::Passive),
                (true, false) if r < 0.0 => out.push(SpecialCaseKind::Isp { deltas: vec![-r] }),
                (false, true) if q < 0.0 => out.push(SpecialCaseKind::Osp { epsilons: vec![-q] }),
                (false, false) if q < 0.0 && r < 0.0 => out.push(SpecialCaseKind::Vsp {
                    epsilons: vec![-q],
                    deltas: vec![-r],
                }),
                _ => {}
            }
        }
        if near(q, -1.0) && near(sv, 0.0) && r > 0.0 {
            out.push(SpecialCaseKind::L2 {
                gammas: vec![r.sqrt()],
            });
        }
        if square && near(q, -1.0) && r + sv * sv > tol {
            out.push(SpecialCaseKind::Conic {
                centres: vec![sv],
                radii: vec![(r + sv * sv).sqrt()],
            });
        }
    }
    out
}

fn merge(kinds: Vec<Vec<SpecialCaseKind>>) -> SpecialCaseKind {
    use SpecialCaseKind as K;
    let templates = [
        K::Passive,
        K::Isp { deltas: vec![] },
        K::Osp { epsilons: vec![] },
        K::Vsp {
            epsilons: vec![],
            deltas: vec![],
        },
        K::L2 { gammas: vec![] },
        K::Conic {
            centres: vec![],
            radii: vec![],
        },
    ];
    'outer: for t in templates {
        let mut acc = t.clone();
        for ks in &kinds {
            let Some(k) = ks
                .iter()
                .find(|k| std::mem::discriminant(*k) == std::mem::discriminant(&t))
            else {
                continue 'outer;
            };
            match (&mut acc, k) {
                (K::Passive, K::Passive) => {}
                (K::Isp { deltas }, K::Isp { deltas: d }) => deltas.extend(d),
                (K::Osp { epsilons }, K::Osp { epsilons: e }) => epsilons.extend(e),
                (
                    K::Vsp { epsilons, deltas },
                    K::Vsp {
                        epsilons: e,
                        deltas: d,
                    },
                ) => {
                    epsilons.extend(e);
                    deltas.extend(d);
                }
                (K::L2 { gammas }, K::L2 { gammas: g }) => gammas.extend(g),
                (
                    K::Conic { centres, radii },
                    K::Conic {
                        centres: c,
                        radii: r,
                    },
                ) => {
                    centres.extend(c);
                    radii.extend(r);
                }
                _ => continue 'outer,
            }
        }
        return acc;
    }
    K::None
}

/// Theorem 1's $R$ for OSP subsystems: $N\sum\frac{\bar\sigma_{y,i}^4}{4\varepsilon_i} - \varepsilon_{\min}(\sum\frac{\bar\sigma_{y,i}^2}{2\varepsilon_i})^2$
/// from $\varepsilon_i$ and $\bar\sigma_{y,i}^2$.
pub fn osp_theorem1_r(epsilons: &[f64], sigma_bar_y_sq: &[f64]) -> f64 {
    let n = epsilons.len() as f64;
    let emin = epsilons.iter().copied().fold(f64::INFINITY, f64::min);
    let a: f64 = epsilons
        .iter()
        .zip(sigma_bar_y_sq)
        .map(|(e, s)| s * s / (4.0 * e))
        .sum();
    let b: f64 = epsilons
        .iter()
        .zip(sigma_bar_y_sq)
        .map(|(e, s)| s / (2.0 * e))
        .sum();
    n * a - emin * b * b
}

/// $\bar r_i$ by `eqn:QSR_conic_r_bar`.
pub fn conic_r_bar(c: f64, r: f64, sigma_y: f64, sigma_u: f64, nu_u: f64) -> f64 {
    let g = if r > c.abs() { sigma_u } else { nu_u };
    sigma_y
        * (g * g * (r * r - c * c) + sigma_y * sigma_y * c * c)
            .max(0.0)
            .sqrt()
}

/// $\bar r_i$ by `eqn:QSR_conic_r_bar_2` ($\bar\sigma_i$, $\bar\nu_i$ shared by $\Phi_{u,i}$, $\Phi_{y,i}$
/// when $c\ne0$; for $c = 0$ the first case uses $\bar\sigma_{y,i}\bar\sigma_{u,i}$).
pub fn conic_r_bar_2(c: f64, r: f64, sigma_y: f64, sigma_u: f64, nu: f64) -> f64 {
    if r > c.abs() && c == 0.0 {
        sigma_y * sigma_u * r
    } else if r > c.abs() {
        sigma_y * sigma_y * r
    } else {
        sigma_y
            * (nu * nu * r * r + (sigma_y * sigma_y - nu * nu) * c * c)
                .max(0.0)
                .sqrt()
    }
}

/// The data every special case reads: sizes, schedules and their bounds.
struct Data<'a> {
    subsystems: &'a [ScheduledSubsystem],
    settings: &'a TheoremSettings,
    nu: usize,
    ny: usize,
    us: Vec<&'a Schedule>,
    ys: Vec<&'a Schedule>,
    /// $\bar\sigma_{y,i}$.
    sy: Vec<f64>,
    /// $\bar\sigma_{u,i}$.
    su: Vec<f64>,
}

impl Data<'_> {
    fn eye_u(&self) -> DMatrix<f64> {
        DMatrix::identity(self.nu, self.nu)
    }
    fn eye_y(&self) -> DMatrix<f64> {
        DMatrix::identity(self.ny, self.ny)
    }
    fn theorem1(&self) -> Result<Theorem1, TheoremError> {
        theorem1(self.subsystems, NuReading::InducedLowerBound, self.settings)
    }
    fn theorem2(&self) -> Result<Theorem2, TheoremError> {
        theorem2(self.subsystems, self.settings)
    }
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// Section V for `subsystems`: the shared special case, the general theorems the paper applies
/// to it, and the simplified formulas of their conclusions.
///
/// # Errors
///
/// [`TheoremError::Empty`] without subsystems, [`TheoremError::Dimension`] for sizes that do
/// not fit, and the errors of the bounds and of the theorems evaluated.
///
/// ```
/// use qsr_sched::scheduling::SampledSchedule;
/// use qsr_sched::theorems::{special_cases, ScheduledSubsystem, SpecialCaseKind, TheoremSettings};
/// use qsr_sched::SupplyRate;
///
/// let s = SampledSchedule::scalar(vec![0.0, 1.0], &[1.0], 1)?;
/// let sub = |supply| ScheduledSubsystem { supply, phi_u: s.clone().into(), phi_y: s.clone().into() };
/// let subs = [sub(SupplyRate::osp(1, 1.0)?), sub(SupplyRate::osp(1, 2.0)?)];
/// let sc = special_cases(&subs, &TheoremSettings::default())?;
/// assert_eq!(sc.kind, SpecialCaseKind::Osp { epsilons: vec![1.0, 2.0] });
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn special_cases(
    subsystems: &[ScheduledSubsystem],
    settings: &TheoremSettings,
) -> Result<SpecialCases, TheoremError> {
    let (nu, ny) = dims(subsystems)?;
    let kind = merge(subsystems.iter().map(|s| classify(&s.supply)).collect());
    let us: Vec<&Schedule> = subsystems.iter().map(|s| &s.phi_u).collect();
    let ys: Vec<&Schedule> = subsystems.iter().map(|s| &s.phi_y).collect();
    let b = &settings.bounds;
    let sup = |v: &[&Schedule]| -> Result<Vec<f64>, TheoremError> {
        Ok(v.iter()
            .map(|s| sigma_bar(s, b).map(|x| x.value))
            .collect::<Result<_, _>>()?)
    };
    // Every simplified formula below runs after Theorem 1 or 2, which refuse magnitudes
    // outside the theorems' range (`TheoremError::Range`) before these are used.
    let (sy, su) = (sup(&ys)?, sup(&us)?);
    let d = Data {
        subsystems,
        settings,
        nu,
        ny,
        us,
        ys,
        sy,
        su,
    };
    let mut out = SpecialCases {
        kind: kind.clone(),
        theorem2: None,
        theorem1: None,
        simplified_theorem2: None,
        simplified_theorem1: None,
        conic_r_bar: vec![],
        conic_r_bar_2: vec![],
        l2_gain_theorem2: None,
    };
    match &kind {
        SpecialCaseKind::Passive => {
            out.theorem2 = Some(d.theorem2()?);
            out.simplified_theorem2 = Some(SupplyRate::passive(nu)?);
        }
        SpecialCaseKind::Isp { deltas } => {
            out.theorem2 = Some(d.theorem2()?);
            let delta = min(deltas) * nu_bar_sum(&d.us, b)?.value;
            out.simplified_theorem2 = Some(SupplyRate::new(
                DMatrix::zeros(ny, ny),
                d.eye_u() * 0.5,
                -d.eye_u() * delta,
            )?);
        }
        SpecialCaseKind::Osp { epsilons } => osp_vsp(&d, epsilons, None, &mut out)?,
        SpecialCaseKind::Vsp { epsilons, deltas } => osp_vsp(&d, epsilons, Some(deltas), &mut out)?,
        SpecialCaseKind::L2 { gammas } => l2(&d, gammas, &mut out)?,
        SpecialCaseKind::Conic { centres, radii } => conic(&d, centres, radii, &mut out)?,
        SpecialCaseKind::None => {}
    }
    Ok(out)
}

/// OSP (`deltas = None`) and VSP: Theorem 2's simplified conclusion, and for OSP Theorem 1's.
fn osp_vsp(
    d: &Data,
    epsilons: &[f64],
    deltas: Option<&[f64]>,
    out: &mut SpecialCases,
) -> Result<(), TheoremError> {
    let b = &d.settings.bounds;
    out.theorem2 = Some(d.theorem2()?);
    let eps = min(epsilons) / sigma_bar_psi(&d.ys, b)?.value.powi(2);
    let delta = match deltas {
        Some(deltas) => min(deltas) * nu_bar_sum(&d.us, b)?.value,
        None => 0.0,
    };
    out.simplified_theorem2 = Some(SupplyRate::new(
        -d.eye_y() * eps,
        d.eye_u() * 0.5,
        -d.eye_u() * delta,
    )?);
    if deltas.is_none() {
        out.theorem1 = Some(d.theorem1()?);
        let sy2: Vec<f64> = d.sy.iter().map(|v| v * v).collect();
        let emin = min(epsilons);
        let sc: f64 = epsilons.iter().zip(&sy2).map(|(e, s)| s / (2.0 * e)).sum();
        out.simplified_theorem1 = Some(SupplyRate::new(
            -d.eye_y() * emin,
            d.eye_u() * (emin * sc),
            d.eye_u() * osp_theorem1_r(epsilons, &sy2),
        )?);
    }
    Ok(())
}

/// Finite $\mathcal L_2$ gains: both theorems, their simplified conclusions, Theorem 2's gain.
fn l2(d: &Data, gammas: &[f64], out: &mut SpecialCases) -> Result<(), TheoremError> {
    let b = &d.settings.bounds;
    let n = d.subsystems.len() as f64;
    out.theorem2 = Some(d.theorem2()?);
    let psi = sigma_bar_psi(&d.ys, b)?.value;
    let sbu = sigma_bar_sum(&d.us, b)?.value;
    let g2 = max(&gammas.iter().map(|g| g * g).collect::<Vec<_>>());
    out.simplified_theorem2 = Some(SupplyRate::new(
        -d.eye_y() / (psi * psi),
        DMatrix::zeros(d.ny, d.nu),
        d.eye_u() * (sbu * g2),
    )?);
    out.l2_gain_theorem2 = Some(psi * sbu.sqrt() * g2.sqrt());
    out.theorem1 = Some(d.theorem1()?);
    let (sy, su) = (&d.sy, &d.su);
    let r: f64 = n * gammas
        .iter()
        .enumerate()
        .map(|(i, g)| g * g * sy[i] * sy[i] * su[i] * su[i])
        .sum::<f64>();
    out.simplified_theorem1 = Some(SupplyRate::new(
        -d.eye_y(),
        DMatrix::zeros(d.ny, d.nu),
        d.eye_u() * r,
    )?);
    Ok(())
}

/// Conic: Theorem 1, $\bar r_i$ by both formulas, and the simplified conclusion.
fn conic(
    d: &Data,
    centres: &[f64],
    radii: &[f64],
    out: &mut SpecialCases,
) -> Result<(), TheoremError> {
    let b = &d.settings.bounds;
    let n = d.subsystems.len() as f64;
    let (sy, su) = (&d.sy, &d.su);
    out.theorem1 = Some(d.theorem1()?);
    let c: f64 = centres.iter().zip(sy).map(|(c, s)| c * s * s).sum();
    for i in 0..d.subsystems.len() {
        let nuu = nu_bar(d.us[i], b)?.value;
        out.conic_r_bar
            .push(conic_r_bar(centres[i], radii[i], sy[i], su[i], nuu));
        out.conic_r_bar_2
            .push(conic_r_bar_2(centres[i], radii[i], sy[i], su[i], nuu));
    }
    let r2 = n * out.conic_r_bar.iter().map(|v| v * v).sum::<f64>();
    out.simplified_theorem1 = Some(SupplyRate::new(
        -d.eye_y(),
        d.eye_u() * c,
        d.eye_u() * (r2 - c * c),
    )?);
    Ok(())
}
