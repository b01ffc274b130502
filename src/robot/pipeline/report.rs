//! The report of the robot pipeline: Table III recomputed beside the published values, the
//! synthesis and certificate results, the dissipation margins along the runs, and the integrator
//! work, keyed by [`Configuration`] (serialized as the configuration keys).

use std::collections::BTreeMap;

use serde::Serialize;

use crate::lmi::SolveStatus;
use crate::robot::certificates::{
    CommutationReport, StabilityReport, SubcontrollerCertificate, Theorem2Report,
};
use crate::robot::configuration::{Configuration, PublishedRow};
use crate::robot::synthesis::QcBound;

/// Table III as published (deg, deg/s): rows unscheduled, scalar, matrix; columns
/// $e_2, e_3, \dot e_2, \dot e_3$.
pub const PUBLISHED_TABLE_III: [[f64; 4]; 3] = [
    [1.8239, 1.7892, 2.1111, 2.1191],
    [1.5226, 1.4358, 1.6073, 1.5442],
    [1.1304, 1.2015, 1.3669, 1.1356],
];

/// Synthesis results of one subcontroller, for the report.
#[derive(Debug, Clone, Serialize)]
pub struct SynthesisEntry {
    /// 0-based index.
    pub index: usize,
    /// Bound used on $Q_{c,i}$.
    pub qc_bound: QcBound,
    /// Eigenvalues of $Q_{c,i}$.
    pub qc_eigenvalues: Vec<f64>,
    /// $Q_{c,i} \prec 0$.
    pub qc_negative_definite: bool,
    /// $\lambda_{\min}(P_i)$.
    pub p_min_eig: f64,
    /// $\lambda_{\max}(P_i)$.
    pub p_max_eig: f64,
    /// $\lambda_{\max}$ of the synthesis LMI at the solution.
    pub synthesis_lmi_max_eig: f64,
    /// Solver status.
    pub status: SolveStatus,
    /// Iterations.
    pub iterations: u32,
    /// Certificate checks.
    pub certificate: SubcontrollerCertificate,
}

/// Table III entries of one run (deg, deg/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RmsRow {
    /// RMS $e_2$.
    pub e2: f64,
    /// RMS $e_3$.
    pub e3: f64,
    /// RMS $\dot e_2$.
    pub edot2: f64,
    /// RMS $\dot e_3$.
    pub edot3: f64,
}

impl RmsRow {
    pub(super) fn from_array(a: [f64; 4]) -> Self {
        Self {
            e2: a[0],
            e3: a[1],
            edot2: a[2],
            edot3: a[3],
        }
    }
    /// As $(e_2, e_3, \dot e_2, \dot e_3)$.
    pub fn to_array(&self) -> [f64; 4] {
        [self.e2, self.e3, self.edot2, self.edot3]
    }
}

/// RMS of a run, or the error that stopped it.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum RmsEntry {
    /// The run completed.
    Ok(RmsRow),
    /// It failed.
    Failed {
        /// The error (names the configuration and time).
        error: String,
    },
}

impl RmsEntry {
    /// The row, when the run completed.
    pub fn row(&self) -> Option<&RmsRow> {
        match self {
            RmsEntry::Ok(r) => Some(r),
            RmsEntry::Failed { .. } => None,
        }
    }
}

/// Recomputed vs. published Table III for one configuration.
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    /// The configuration.
    pub configuration: Configuration,
    /// Recomputed (absent when the run failed).
    pub recomputed: Option<RmsRow>,
    /// The published row it is compared with (`matrix_paper` and `matrix_published_code` are
    /// both compared with the published "matrix scheduling" row).
    pub published: Option<RmsRow>,
    /// (recomputed − published) / published, per column.
    pub relative_difference: Option<RmsRow>,
    /// $\int_0^{15}|\tau_2|\,dt$, $\int_0^{15}|\tau_3|\,dt$ (N·m·s, trapezoidal on the samples).
    pub torque_integrals: Option<[f64; 2]>,
}

/// The dissipation inequality along one run.
#[derive(Debug, Clone, Serialize)]
pub struct MarginEntry {
    /// The configuration.
    pub configuration: Configuration,
    /// The supply used is certified (Theorem 2 applies / the subcontroller certificate passed).
    pub certified: bool,
    /// $\min_t[W(t) - (\tilde V(t) - \tilde V(0))]$.
    pub worst_margin: Option<f64>,
    /// Time of the worst margin (s).
    pub worst_time: Option<f64>,
    /// Normalizer $\max\tilde V + \max|W|$.
    pub scale: Option<f64>,
    /// `worst_margin / scale`.
    pub relative_margin: Option<f64>,
    /// `relative_margin >= -DISSIPATION_RTOL`.
    pub holds: Option<bool>,
    /// The margin at the final time, relative to `scale` (the slack accumulated over the run).
    pub final_relative_margin: Option<f64>,
    /// Why there is no margin (failed run).
    pub error: Option<String>,
}

/// The closed loop frozen after $t = 9$, linearized about the final point.
#[derive(Debug, Clone, Serialize)]
pub struct FinalPointLinearization {
    /// The configuration.
    pub configuration: Configuration,
    /// Largest real part of the eigenvalues.
    pub spectral_abscissa: f64,
}

/// Integrator work of one run.
#[derive(Debug, Clone, Serialize)]
pub struct RunStats {
    /// The configuration.
    pub configuration: Configuration,
    /// RHS evaluations.
    pub nfev: usize,
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Wall time of the simulation (s).
    pub seconds: f64,
}

/// Everything [`run`](super::run) computed.
#[derive(Debug, Clone, Serialize)]
pub struct RobotReport {
    /// Per-configuration RMS (deg, deg/s) or the error.
    pub rms: BTreeMap<Configuration, RmsEntry>,
    /// Table III recomputed beside the published values.
    pub table_iii: Vec<TableRow>,
    /// Pseudo-commutation residuals of the two matrix variants (and of scalar scheduling).
    pub pseudo_commutation_residual: BTreeMap<Configuration, CommutationReport>,
    /// Theorem 2 per scheduled configuration.
    pub theorem2: BTreeMap<Configuration, Theorem2Report>,
    /// Stability condition per configuration (unscheduled: the subcontroller's own triple).
    pub stability: Vec<StabilityReport>,
    /// Dissipation inequality along each run.
    pub dissipation_margin: BTreeMap<Configuration, MarginEntry>,
    /// Table III as published (rows `unscheduled`, `scalar`, `matrix`).
    pub published: BTreeMap<PublishedRow, RmsRow>,
    /// Per-subcontroller synthesis results.
    pub synthesis: Vec<SynthesisEntry>,
    /// Frozen-time linearization about the final point.
    pub final_point_linearization: Vec<FinalPointLinearization>,
    /// Integrator work.
    pub runs: Vec<RunStats>,
    /// Figures written.
    pub figures: Vec<String>,
    /// Wall time of the whole pipeline (s).
    pub seconds: f64,
}

/// Table III as published, by row.
pub(super) fn published_rows() -> BTreeMap<PublishedRow, RmsRow> {
    PublishedRow::ALL
        .iter()
        .map(|&r| (r, RmsRow::from_array(PUBLISHED_TABLE_III[r.index()])))
        .collect()
}

/// The published row a configuration is compared with.
pub(super) fn published_for(config: Configuration) -> RmsRow {
    RmsRow::from_array(PUBLISHED_TABLE_III[config.published_row().index()])
}
