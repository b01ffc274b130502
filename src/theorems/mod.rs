//! Certificates for the results of Sections IV and V.
//!
//! Every result is a function returning a struct with: the hypotheses, each checked
//! ([`CheckedHypothesis`]), the failing ones listed in `failed` as typed [`Hypothesis`] values
//! (which hypothesis, for which subsystem, with the measured value; then `applies = false` and
//! no conclusion); the conclusion $(Q, S, R)$ as a [`SupplyRate`]; every intermediate quantity;
//! and the storage of the conclusion as weights $w_i$ on the subsystem storages,
//! $\tilde V = \sum_i w_i V_i$.
//!
//! Suprema of singular values enter only through upper bounds and infima through lower bounds
//! (see [`crate::scheduling::bounds`]); every proof below stays valid when $\bar\sigma$'s are
//! replaced by upper bounds and $\bar\nu$'s by lower bounds, so certified (non-exact) bounds
//! give valid, slightly more conservative, conclusions.

pub mod corollary1;
pub mod hypothesis;
pub mod lemma1;
pub mod lemma2;
pub mod lemma3;
pub mod literature;
pub mod special_cases;
pub mod theorem1;
pub mod theorem2;

pub use corollary1::{corollary1, Corollary1, CorollaryCase};
pub use hypothesis::{CheckedHypothesis, Hypothesis};
pub use lemma1::{lemma1, Lemma1};
pub use lemma2::{lemma2, Lemma2};
pub use lemma3::{lemma3, Lemma3, RSign};
pub use special_cases::{special_cases, SpecialCaseKind, SpecialCases};
pub use theorem1::{theorem1, NuReading, Theorem1};
pub use theorem2::{theorem2, Theorem2};

use nalgebra::DMatrix;

use crate::linalg::{lambda_max, max_abs};
use crate::scheduling::pseudo_commute::schedules_pseudo_commute;
use crate::scheduling::{BoundSettings, Schedule, ScheduleError};
use crate::supply::{SupplyError, SupplyRate};
use crate::tolerance::{scaled, MAGNITUDE_MAX, MAGNITUDE_MIN, RANK_RTOL};

/// Errors of the theorem layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TheoremError {
    /// No subsystems were given.
    #[error("subsystems: at least one is needed")]
    Empty,
    /// Subsystem `index` has an input or output schedule, or a supply rate, of the wrong size.
    #[error("subsystem {index}: {what} must be {expected}×{expected}, got {got}×{got}")]
    Dimension {
        index: usize,
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A scheduling computation failed.
    #[error("scheduling: {0}")]
    Schedule(#[from] ScheduleError),
    /// A supply rate could not be built.
    #[error("supply rate: {0}")]
    Supply(#[from] SupplyError),
    /// A parameter is invalid.
    #[error("parameter {name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    /// A magnitude the theorems' formulas multiply is outside the range in which their
    /// products neither under- nor overflow (see [`MAGNITUDE_MIN`]).
    #[error(
        "{quantity}{}: magnitude {value:e} is outside what the theorems compute with full \
         precision (0, or within [{MAGNITUDE_MIN:e}, {MAGNITUDE_MAX:e}]); rescale the data",
        subsystem.map_or(String::new(), |i| format!(" of subsystem {i}"))
    )]
    Range {
        /// The quantity, e.g. `"R_i (largest entry)"` or `"σ̄_y,i"`.
        quantity: &'static str,
        /// The subsystem it belongs to, if one.
        subsystem: Option<usize>,
        /// Its value.
        value: f64,
    },
}

impl TheoremError {
    /// The error with its subsystem index replaced by `index` (for a result computed on one
    /// subsystem of a family, which `dims` sees as subsystem 0).
    pub(crate) fn for_subsystem(self, index: usize) -> Self {
        match self {
            TheoremError::Dimension {
                what,
                expected,
                got,
                ..
            } => TheoremError::Dimension {
                index,
                what,
                expected,
                got,
            },
            TheoremError::Range {
                quantity, value, ..
            } => TheoremError::Range {
                quantity,
                subsystem: Some(index),
                value,
            },
            e => e,
        }
    }
}

/// `value` is 0 or within [[`MAGNITUDE_MIN`], [`MAGNITUDE_MAX`]], else [`TheoremError::Range`].
pub(crate) fn check_magnitude(
    quantity: &'static str,
    subsystem: Option<usize>,
    value: f64,
) -> Result<(), TheoremError> {
    if value == 0.0 || (MAGNITUDE_MIN..=MAGNITUDE_MAX).contains(&value.abs()) {
        Ok(())
    } else {
        Err(TheoremError::Range {
            quantity,
            subsystem,
            value,
        })
    }
}

/// A subsystem $\mathcal{G}_i$, QSR-dissipative with `supply` $(Q_i, S_i, R_i)$, scheduled by
/// $u_i = \Phi_{u,i}u$, $\bar y_i = \Phi_{y,i}y_i$ (eq. `eq:GS_QSR_io`).
#[derive(Debug, Clone)]
pub struct ScheduledSubsystem {
    /// $(Q_i, S_i, R_i)$.
    pub supply: SupplyRate,
    /// $\Phi_{u,i}(t)$, $n_u\times n_u$.
    pub phi_u: Schedule,
    /// $\Phi_{y,i}(t)$, $n_y\times n_y$.
    pub phi_y: Schedule,
}

/// Settings shared by the results.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TheoremSettings {
    /// Resolution of certified bounds on non-constant schedules.
    pub bounds: BoundSettings,
    /// Evaluation points per interval for pseudo-commutation of non-matching representations.
    pub commute_resolution: usize,
}

impl Default for TheoremSettings {
    fn default() -> Self {
        Self {
            bounds: BoundSettings::default(),
            commute_resolution: 32,
        }
    }
}

pub(crate) fn dims(subsystems: &[ScheduledSubsystem]) -> Result<(usize, usize), TheoremError> {
    let first = subsystems.first().ok_or(TheoremError::Empty)?;
    let (nu, ny) = (first.supply.n_u(), first.supply.n_y());
    for (i, s) in subsystems.iter().enumerate() {
        for (what, expected, got) in [
            ("S_i columns (n_u)", nu, s.supply.n_u()),
            ("S_i rows (n_y)", ny, s.supply.n_y()),
            ("Φ_u,i", nu, s.phi_u.n()),
            ("Φ_y,i", ny, s.phi_y.n()),
        ] {
            if expected != got {
                return Err(TheoremError::Dimension {
                    index: i,
                    what,
                    expected,
                    got,
                });
            }
        }
        for (quantity, m) in [
            ("Q_i (largest entry)", s.supply.q()),
            ("S_i (largest entry)", s.supply.s()),
            ("R_i (largest entry)", s.supply.r()),
        ] {
            check_magnitude(quantity, Some(i), max_abs(m))?;
        }
    }
    Ok((nu, ny))
}

pub(crate) fn sign_tol(m: &DMatrix<f64>) -> f64 {
    scaled(RANK_RTOL, max_abs(m), m.nrows())
}

pub(crate) fn hyp_q_negative_definite(i: usize, q: &DMatrix<f64>) -> (CheckedHypothesis, f64) {
    let (l, tolerance) = (lambda_max(q), sign_tol(q));
    let h = CheckedHypothesis {
        hypothesis: Hypothesis::QNegativeDefinite {
            subsystem: i,
            lambda_max_q: l,
            tolerance,
        },
        holds: l < -tolerance,
        exact: true,
    };
    (h, l)
}

pub(crate) fn hyp_q_negative_semidefinite(i: usize, q: &DMatrix<f64>) -> (CheckedHypothesis, f64) {
    let (l, tolerance) = (lambda_max(q), sign_tol(q));
    // Soundness: a positive λ_max above rounding is a failure; ε_i = max(0, -λ_max).
    let h = CheckedHypothesis {
        hypothesis: Hypothesis::QNegativeSemidefinite {
            subsystem: i,
            lambda_max_q: l,
            tolerance,
        },
        holds: l <= tolerance,
        exact: true,
    };
    (h, l)
}

pub(crate) fn hyp_pseudo_commute(
    i: usize,
    sub: &ScheduledSubsystem,
    s: &DMatrix<f64>,
    settings: &TheoremSettings,
) -> Result<CheckedHypothesis, TheoremError> {
    let c = schedules_pseudo_commute(&sub.phi_u, &sub.phi_y, s, settings.commute_resolution)?;
    Ok(CheckedHypothesis {
        hypothesis: Hypothesis::PseudoCommute {
            subsystem: i,
            residual: c.worst.residual,
            tolerance: c.worst.tolerance,
            worst_time: c.worst_time,
        },
        holds: c.holds,
        exact: c.exact,
    })
}

pub(crate) fn scalar_supply(
    ny: usize,
    nu: usize,
    q: f64,
    s: DMatrix<f64>,
    r: f64,
) -> Result<SupplyRate, TheoremError> {
    Ok(SupplyRate::new(
        DMatrix::identity(ny, ny) * q,
        s,
        DMatrix::identity(nu, nu) * r,
    )?)
}
