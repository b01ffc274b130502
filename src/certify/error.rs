//! Errors of [`certify`](super::certify).

use crate::checker::CheckerError;
use crate::kyp::indices::NoFiniteIndex;
use crate::kyp::{KypError, Verdict};
use crate::theorems::TheoremError;

use super::{Structure, Theorem};

/// Errors of [`certify`](super::certify). Subsystems are named `subsystems[i]`, as in the
/// command line's input file.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CertifyError {
    /// A setting is out of range.
    #[error("setting {name} must be {accepted}")]
    Settings {
        /// The setting, e.g. `theorems.commute_resolution`.
        name: &'static str,
        /// What would be accepted.
        accepted: &'static str,
    },
    /// The KYP settings are invalid.
    #[error("KYP settings: {0}")]
    Kyp(#[source] KypError),
    /// A supply is to be found from a structure, but the subsystem has no system.
    #[error(
        "subsystems[{subsystem}].supply.structure needs the subsystem's \"system\" to find \
         the supply"
    )]
    NoSystemForStructure {
        /// The subsystem.
        subsystem: usize,
    },
    /// The index search behind a found supply failed.
    #[error("subsystems[{subsystem}].supply: cannot certify a '{structure}' supply: {source}")]
    FindSupply {
        /// The subsystem.
        subsystem: usize,
        /// The structure.
        structure: Structure,
        /// Why.
        #[source]
        source: KypError,
    },
    /// The best index of the structure is provable only within $\eta$: no supply of this
    /// structure is certified.
    #[error(
        "subsystems[{subsystem}].supply: the '{structure}' index of this system is provable \
         only within η = {eta:e} (its Popov function is singular at some frequency, e.g. a \
         zero on the imaginary axis or a lossless mode), so no supply of this structure is \
         certified; give the supply as {{\"Q\",\"S\",\"R\"}} instead"
    )]
    SupplyWithin {
        /// The subsystem.
        subsystem: usize,
        /// The structure.
        structure: Structure,
        /// The $\eta$ of the best storage found.
        eta: f64,
    },
    /// No supply of the structure exists for the system.
    #[error("subsystems[{subsystem}].supply: no '{structure}' supply exists: {reason}")]
    NoSupply {
        /// The subsystem.
        subsystem: usize,
        /// The structure.
        structure: Structure,
        /// Why there is no finite index.
        reason: NoFiniteIndex,
    },
    /// The theorems could not be evaluated (sizes that do not fit, a schedule computation).
    #[error("{0}")]
    Theorem(#[from] TheoremError),
    /// The exact check needs a system for every subsystem.
    #[error("--check needs a \"system\" for every subsystem")]
    CheckNeedsSystems,
    /// The exact check needs piecewise-constant schedules on one grid.
    #[error(
        "--check runs the exact checker, which needs every schedule sampled on \"times\" \
         (piecewise constant)"
    )]
    CheckNeedsSampled,
    /// KYP verification of a subsystem failed.
    #[error("subsystems[{subsystem}]: {source}")]
    Verify {
        /// The subsystem.
        subsystem: usize,
        /// Why.
        #[source]
        source: KypError,
    },
    /// A subsystem is not certified dissipative with its supply, so the theorems' hypotheses
    /// (each $\mathcal G_i$ QSR-dissipative) fail.
    #[error(
        "subsystems[{subsystem}].system is not certified dissipative with its supply ({}): \
         the theorems' hypotheses fail", .verdict.name()
    )]
    NotCertified {
        /// The subsystem.
        subsystem: usize,
        /// The verdict (`dissipative_within`, `not_dissipative` or `inconclusive`).
        verdict: Box<Verdict>,
    },
    /// The scheduled plant of the exact checker could not be built.
    #[error("{0}")]
    Plant(#[source] CheckerError),
    /// The exact checker failed.
    #[error("the exact check of {theorem} failed: {source}")]
    Check {
        /// Which conclusion.
        theorem: Theorem,
        /// Why.
        #[source]
        source: CheckerError,
    },
    /// The exact check computed a non-finite value, so it proves nothing.
    #[error(
        "the exact check of {theorem} computed λ_min(J)/scale = {lambda_min} (not finite), so \
         it proves nothing: the data's scale is beyond what double precision resolves"
    )]
    NonFiniteCheck {
        /// Which conclusion.
        theorem: Theorem,
        /// The value computed.
        lambda_min: f64,
    },
}

impl CertifyError {
    /// Whether the error is due to the design or the settings (bad input), rather than a
    /// solver or numerical failure.
    pub fn is_input(&self) -> bool {
        !matches!(
            self,
            CertifyError::Check { .. } | CertifyError::NonFiniteCheck { .. }
        )
    }
}
