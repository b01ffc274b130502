//! Certify a matrix-scheduled design: the schedule bounds, Lemma 1 per subsystem, Theorems 1
//! and 2, and optionally the exact dissipation checker on their conclusions.
//!
//! **Statement.** Given subsystems $\mathcal G_i$, QSR-dissipative with $(Q_i, S_i, R_i)$ and
//! scheduled by $u_i = \Phi_{u,i}u$, $\bar y_i = \Phi_{y,i}y_i$, $y = \sum_i \bar y_i$
//! (eq. `eq:GS_QSR_io`), [`certify`] reports the supplies $(Q, S, R)$ of the scheduled system
//! given by Theorem `theorem:1` and Theorem `theorem:2` when their hypotheses hold, and the
//! failed hypotheses (typed, with their measured values) otherwise.
//!
//! **Outline.** (1) A supply given as a [`Structure`] is found as the best certified index of
//! the subsystem's system ([`crate::kyp::indices::index`]): only the certified side of the
//! bracket, which passed the rigorous check, is used. (2) The theorems of
//! [`crate::theorems`] are evaluated with certified bounds. (3) With
//! [`CertifySettings::check`], each subsystem is verified by KYP ([`crate::kyp::verify`]:
//! only a `dissipative` verdict is accepted, its storage $P_i$ is kept) and the exact checker
//! ([`crate::checker::check`]) decides the dissipation inequality of each conclusion with the
//! storage $\sum_i w_i x_i^\top P_i x_i$.
//!
//! The library never prints: long work reports through the callback of
//! [`certify_with_progress`].
//!
//! ```
//! use nalgebra::DMatrix;
//! use qsr_sched::certify::{DesignSubsystem, Structure};
//! use qsr_sched::scheduling::SampledSchedule;
//! use qsr_sched::{certify, CertifySettings, Design, StateSpace, SupplyRate};
//!
//! let m = |x: f64| DMatrix::from_element(1, 1, x);
//! let times = vec![0.0, 1.0, 2.0, 3.0];
//! let s = |v: [f64; 3]| SampledSchedule::scalar(times.clone(), &v, 1);
//! let design = Design::new(vec![
//!     DesignSubsystem::new(
//!         StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0))?,
//!         SupplyRate::osp(1, 1.0)?,
//!         s([1.0, 0.5, 0.0])?,
//!         s([1.0, 0.5, 0.0])?,
//!     ),
//!     DesignSubsystem::new(
//!         StateSpace::new(m(-2.0), m(2.0), m(1.0), m(0.0))?,
//!         Structure::Osp, // found: ε just below 1
//!         s([0.0, 0.5, 1.0])?,
//!         s([0.0, 0.5, 1.0])?,
//!     ),
//! ]);
//! let report = certify(&design, &CertifySettings::default())?;
//! assert!(report.theorem2.applies);
//! assert!(report.theorem2.epsilon > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod design;
mod error;
mod report;

pub use design::{CertifySettings, Design, DesignSubsystem, Structure, SupplySpec};
pub use error::CertifyError;
pub use report::{
    rows, Bounds, CertifyReport, CheckWitness, ExactCheck, ExactChecks, FoundSupply, Lemma1Summary,
    Theorem1Summary, Theorem2Summary,
};

use crate::checker::{check, LtiSubsystem, ScheduledLti};
use crate::kyp::indices::{index, IndexAnswer};
use crate::kyp::{verify, Verdict};
use crate::scheduling::{SampledSchedule, Schedule};
use crate::supply::SupplyRate;
use crate::theorems::{
    lemma1, theorem1, theorem2, NuReading, ScheduledSubsystem, Theorem1, Theorem2,
};

/// A theorem whose conclusion the exact check decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Theorem {
    /// Theorem `theorem:1`.
    Theorem1,
    /// Theorem `theorem:2`.
    Theorem2,
}

/// `theorem1`, `theorem2`: the keys of the report's `check`.
impl std::fmt::Display for Theorem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Theorem::Theorem1 => "theorem1",
            Theorem::Theorem2 => "theorem2",
        })
    }
}

/// A step of [`certify_with_progress`], reported before it starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Progress {
    /// Finding the supply of `subsystem` from its structure (an index search).
    FindingSupply {
        /// The subsystem.
        subsystem: usize,
    },
    /// Evaluating Lemma 1 and Theorems 1 and 2.
    Theorems,
    /// Verifying `subsystem` by KYP (for the exact check).
    Verifying {
        /// The subsystem.
        subsystem: usize,
    },
    /// Running the exact checker on the conclusion of `theorem`.
    Checking {
        /// The theorem.
        theorem: Theorem,
    },
}

/// Certify `design`: the bounds, Lemma 1, Theorems 1 and 2, and with `settings.check` the
/// exact checker on the conclusions. The same as [`certify_with_progress`] without progress.
///
/// # Errors
///
/// A [`CertifyError`] naming the subsystem (`subsystems[i]`) for a supply that cannot be
/// found, sizes that do not fit, or, with `check`, a subsystem without a system, a schedule
/// that is not sampled, or a subsystem not certified dissipative. That a theorem does not
/// apply is not an error: its `failed` list says which hypotheses fail.
pub fn certify(design: &Design, settings: &CertifySettings) -> Result<CertifyReport, CertifyError> {
    certify_with_progress(design, settings, &mut |_| {})
}

/// [`certify`], calling `progress` before each long step.
///
/// # Errors
///
/// As [`certify`].
///
/// ```
/// use nalgebra::DMatrix;
/// use qsr_sched::certify::{certify_with_progress, DesignSubsystem, Progress};
/// use qsr_sched::scheduling::SampledSchedule;
/// use qsr_sched::{CertifySettings, Design, SupplyRate};
///
/// let one = SampledSchedule::constant(vec![0.0, 1.0], DMatrix::identity(1, 1))?;
/// let sub = DesignSubsystem::from_supply(SupplyRate::osp(1, 1.0)?, one.clone(), one);
/// let mut steps = Vec::new();
/// let design = Design::new(vec![sub]);
/// let report = certify_with_progress(&design, &CertifySettings::default(), &mut |p| steps.push(p))?;
/// assert_eq!(steps, [Progress::Theorems]);
/// assert!(report.theorem1.applies);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn certify_with_progress(
    design: &Design,
    settings: &CertifySettings,
    progress: &mut dyn FnMut(Progress),
) -> Result<CertifyReport, CertifyError> {
    settings.validate()?;
    let mut found = Vec::new();
    let mut subs = Vec::with_capacity(design.subsystems.len());
    for (i, d) in design.subsystems.iter().enumerate() {
        let supply = match &d.supply {
            SupplySpec::Given(s) => s.clone(),
            SupplySpec::Find(structure) => {
                progress(Progress::FindingSupply { subsystem: i });
                let (s, f) = find_supply(i, d, *structure, settings)?;
                found.push(f);
                s
            }
        };
        subs.push(ScheduledSubsystem {
            supply,
            phi_u: d.phi_u.clone(),
            phi_y: d.phi_y.clone(),
        });
    }
    progress(Progress::Theorems);
    let st = &settings.theorems;
    let l1 = subs
        .iter()
        .enumerate()
        .map(|(i, s)| lemma1(s, i, st))
        .collect::<Result<Vec<_>, _>>()?;
    let t1 = theorem1(&subs, NuReading::InducedLowerBound, st)?;
    let t2 = theorem2(&subs, st)?;
    let check = if settings.check {
        exact_checks(design, &subs, &t1, &t2, settings, progress)?
    } else {
        ExactChecks::default()
    };
    Ok(CertifyReport {
        bounds: Bounds {
            sigma_bar_y: l1.iter().map(|l| l.sigma_bar_y.value).collect(),
            sigma_bar_u: l1.iter().map(|l| l.sigma_bar_u.value).collect(),
            nu_bar_u: l1.iter().map(|l| l.nu_bar_u.value).collect(),
            sigma_bar_psi: t2.lemma2.sigma_bar_psi.value,
            sigma_bar_u_sum: t2.lemma3.sigma_bar_u.value,
            nu_bar_u_sum: t2.lemma3.nu_bar_u.value,
            exact: l1
                .iter()
                .all(|l| l.sigma_bar_y.exact && l.sigma_bar_u.exact && l.nu_bar_u.exact),
        },
        lemma1: l1.iter().map(Lemma1Summary::new).collect(),
        theorem1: Theorem1Summary::new(&t1),
        theorem2: Theorem2Summary::new(&t2),
        check,
        found_supplies: found,
    })
}

/// The best certified supply of `structure` for subsystem `i`'s system.
fn find_supply(
    i: usize,
    d: &DesignSubsystem,
    structure: Structure,
    settings: &CertifySettings,
) -> Result<(SupplyRate, FoundSupply), CertifyError> {
    let sys = d
        .system
        .as_ref()
        .ok_or(CertifyError::NoSystemForStructure { subsystem: i })?;
    let answer = index(sys, &structure.index_kind(), &settings.kyp).map_err(|source| {
        CertifyError::FindSupply {
            subsystem: i,
            structure,
            source,
        }
    })?;
    let b = match answer {
        IndexAnswer::Certified(b) => b,
        IndexAnswer::Within(b) => {
            return Err(CertifyError::SupplyWithin {
                subsystem: i,
                structure,
                eta: b.certificate.eta,
            })
        }
        IndexAnswer::NoFiniteIndex(reason) => {
            return Err(CertifyError::NoSupply {
                subsystem: i,
                structure,
                reason,
            })
        }
    };
    // The supply the certificate proves, as it was checked: one rebuilt from `value` (γ = √θ
    // rounded up) could differ from it in the last bit.
    let supply = b.supply.clone();
    Ok((supply, FoundSupply::new(i, structure, &b)))
}

/// The sampled form of every schedule, if all are sampled: what the exact checker needs.
fn sampled(design: &Design) -> Option<(Vec<SampledSchedule>, Vec<SampledSchedule>)> {
    let one = |s: &Schedule| match s {
        Schedule::Sampled(x) => Some(x.clone()),
        _ => None,
    };
    let pu: Option<Vec<_>> = design.subsystems.iter().map(|d| one(&d.phi_u)).collect();
    let py: Option<Vec<_>> = design.subsystems.iter().map(|d| one(&d.phi_y)).collect();
    Some((pu?, py?))
}

/// KYP storages for every subsystem, then the exact checker on each conclusion.
fn exact_checks(
    design: &Design,
    subs: &[ScheduledSubsystem],
    t1: &Theorem1,
    t2: &Theorem2,
    settings: &CertifySettings,
    progress: &mut dyn FnMut(Progress),
) -> Result<ExactChecks, CertifyError> {
    let systems = design
        .subsystems
        .iter()
        .map(|d| d.system.as_ref())
        .collect::<Option<Vec<_>>>()
        .ok_or(CertifyError::CheckNeedsSystems)?;
    let (pu, py) = sampled(design).ok_or(CertifyError::CheckNeedsSampled)?;
    let mut lti = Vec::with_capacity(systems.len());
    for (i, (sys, sub)) in systems.iter().zip(subs).enumerate() {
        progress(Progress::Verifying { subsystem: i });
        let verdict =
            verify(sys, &sub.supply, &settings.kyp).map_err(|source| CertifyError::Verify {
                subsystem: i,
                source,
            })?;
        match verdict {
            Verdict::Dissipative(c) => lti.push(LtiSubsystem {
                system: (*sys).clone(),
                storage: c.p,
            }),
            other => {
                return Err(CertifyError::NotCertified {
                    subsystem: i,
                    verdict: Box::new(other),
                })
            }
        }
    }
    let plant = ScheduledLti::new(lti, pu, py).map_err(CertifyError::Plant)?;
    let mut out = ExactChecks::default();
    for (theorem, concl, w, slot) in [
        (
            Theorem::Theorem1,
            &t1.conclusion,
            &t1.storage_weights,
            &mut out.theorem1,
        ),
        (
            Theorem::Theorem2,
            &t2.conclusion,
            &t2.storage_weights,
            &mut out.theorem2,
        ),
    ] {
        let (Some(c), Some(w)) = (concl, w) else {
            continue;
        };
        progress(Progress::Checking { theorem });
        let rep = check(&plant, c, w, &settings.checker)
            .map_err(|source| CertifyError::Check { theorem, source })?;
        if !rep.min_relative.is_finite() || !rep.tolerance.is_finite() {
            return Err(CertifyError::NonFiniteCheck {
                theorem,
                lambda_min: rep.min_relative,
            });
        }
        *slot = Some(ExactCheck::new(&rep));
    }
    Ok(out)
}
