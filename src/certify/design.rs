//! The input of [`certify`](super::certify): a scheduled design and the settings of the run.

use crate::checker::CheckerSettings;
use crate::kyp::indices::IndexKind;
use crate::kyp::KypSettings;
use crate::lti::StateSpace;
use crate::scheduling::Schedule;
use crate::supply::SupplyRate;
use crate::theorems::TheoremSettings;

use super::CertifyError;

/// A matrix-scheduled design: subsystems $\mathcal G_i$ with their supplies and schedules
/// $u_i = \Phi_{u,i}u$, $\bar y_i = \Phi_{y,i}y_i$, $y = \sum_i\bar y_i$ (eq. `eq:GS_QSR_io`).
///
/// The horizon and the times are those of the schedules: sampled schedules
/// ([`crate::scheduling::SampledSchedule`]) carry their grid $t_0 < \dots < t_K$, polynomial
/// ones their break points.
#[derive(Debug, Clone)]
pub struct Design {
    /// The scheduled subsystems, at least one.
    pub subsystems: Vec<DesignSubsystem>,
}

impl Design {
    /// A design from its subsystems.
    pub fn new(subsystems: Vec<DesignSubsystem>) -> Self {
        Self { subsystems }
    }
}

/// One scheduled subsystem of a [`Design`].
#[derive(Debug, Clone)]
pub struct DesignSubsystem {
    /// The LTI model, needed to find a supply from a [`Structure`] and by the exact check.
    pub system: Option<StateSpace>,
    /// The supply $(Q_i, S_i, R_i)$, given or to be found.
    pub supply: SupplySpec,
    /// $\Phi_{u,i}(t)$, $n_u\times n_u$.
    pub phi_u: Schedule,
    /// $\Phi_{y,i}(t)$, $n_y\times n_y$.
    pub phi_y: Schedule,
}

impl DesignSubsystem {
    /// A subsystem with an LTI model; `supply` is a [`SupplyRate`] or a [`Structure`].
    pub fn new(
        system: StateSpace,
        supply: impl Into<SupplySpec>,
        phi_u: impl Into<Schedule>,
        phi_y: impl Into<Schedule>,
    ) -> Self {
        Self {
            system: Some(system),
            supply: supply.into(),
            phi_u: phi_u.into(),
            phi_y: phi_y.into(),
        }
    }

    /// A subsystem known only by its supply (no exact check is possible then).
    pub fn from_supply(
        supply: SupplyRate,
        phi_u: impl Into<Schedule>,
        phi_y: impl Into<Schedule>,
    ) -> Self {
        Self {
            system: None,
            supply: SupplySpec::Given(supply),
            phi_u: phi_u.into(),
            phi_y: phi_y.into(),
        }
    }
}

/// How the supply of a subsystem is given.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SupplySpec {
    /// A triple $(Q_i, S_i, R_i)$, taken as proved by the user.
    Given(SupplyRate),
    /// A structure whose best certified index is found from the subsystem's system
    /// ([`crate::kyp::indices::index`]).
    Find(Structure),
}

impl From<SupplyRate> for SupplySpec {
    fn from(s: SupplyRate) -> Self {
        SupplySpec::Given(s)
    }
}

impl From<Structure> for SupplySpec {
    fn from(s: Structure) -> Self {
        SupplySpec::Find(s)
    }
}

/// A supply structure whose best index `certify` finds and certifies.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Structure {
    /// Output strictly passive with the largest certified $\varepsilon$.
    Osp,
    /// Input strictly passive with the largest certified $\delta$.
    Isp,
    /// Finite $\mathcal L_2$ gain with the smallest certified $\gamma$.
    L2Gain,
    /// Conic about `center` with the smallest certified radius.
    Conic {
        /// The centre $c$.
        center: f64,
    },
}

impl Structure {
    /// The name used in reports: `osp`, `isp`, `l2`, `conic`.
    pub fn name(&self) -> &'static str {
        self.index_kind().name()
    }

    pub(crate) fn index_kind(&self) -> IndexKind {
        match *self {
            Structure::Osp => IndexKind::Osp,
            Structure::Isp => IndexKind::Isp,
            Structure::L2Gain => IndexKind::L2Gain,
            Structure::Conic { center } => IndexKind::Conic { center },
        }
    }
}

impl std::fmt::Display for Structure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Structure {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

/// Settings of [`certify`](super::certify); the default runs no exact check.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CertifySettings {
    /// Verify every subsystem by KYP and run the exact dissipation checker on the conclusions
    /// of Theorems 1 and 2 (needs every `system` and sampled schedules).
    pub check: bool,
    /// Bounds and pseudo-commutation settings of the theorems.
    pub theorems: TheoremSettings,
    /// Settings of `verify` and of the index search for found supplies.
    pub kyp: KypSettings,
    /// Settings of the exact checker.
    pub checker: CheckerSettings,
}

impl CertifySettings {
    /// The same settings with the exact check on or off.
    pub fn with_check(mut self, check: bool) -> Self {
        self.check = check;
        self
    }

    /// Check every setting.
    ///
    /// # Errors
    ///
    /// [`CertifyError::Settings`] naming the setting that is out of range, or
    /// [`CertifyError::Kyp`] for invalid KYP settings.
    pub fn validate(&self) -> Result<(), CertifyError> {
        self.kyp.validate().map_err(CertifyError::Kyp)?;
        let bad = |name: &'static str, accepted: &'static str| {
            Err(CertifyError::Settings { name, accepted })
        };
        if self.theorems.commute_resolution == 0 {
            return bad("theorems.commute_resolution", "at least 1");
        }
        if self.theorems.bounds.cells_per_piece == 0 {
            return bad("theorems.bounds.cells_per_piece", "at least 1");
        }
        if self.checker.replay_substeps == 0 {
            return bad("checker.replay_substeps", "at least 1");
        }
        if !(self.checker.replay_rtol.is_finite() && self.checker.replay_rtol > 0.0) {
            return bad("checker.replay_rtol", "finite and positive");
        }
        Ok(())
    }
}
