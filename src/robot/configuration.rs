//! The four simulated configurations of Section VI (`sec:simulation`, Table III `tab:RMS_error`):
//! `unscheduled` ($\mathcal G_3$ alone, $\Phi = I$), `scalar` ($\Phi_{u,i} = s_iI_3$,
//! $\Phi_{y,i} = s_iI_2$), `matrix_paper` ($\Phi_{u,i} = V\bar Z_iV^\top$, as printed) and
//! `matrix_published_code` ($\Phi_{u,i} = V^\top\bar Z_iV$, what produced the published
//! "matrix scheduling" row). Serialized as those keys, so the JSON report is keyed by them.

use std::cmp::Ordering;
use std::fmt;

use serde::Serialize;

/// Index (0-based) of the subcontroller the unscheduled configuration runs alone:
/// $\mathcal G_3$, designed about the last linearization point.
pub const UNSCHEDULED_SUBCONTROLLER: usize = 2;

/// A scheduled configuration of the three subcontrollers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ScheduledConfiguration {
    /// $\Phi_{u,i} = s_iI_3$, $\Phi_{y,i} = s_iI_2$.
    Scalar,
    /// Matrix scheduling as printed ($\Phi_{u,i} = V\bar Z_iV^\top$).
    MatrixPaper,
    /// Matrix scheduling as the published code computed it ($\Phi_{u,i} = V^\top\bar Z_iV$).
    MatrixPublishedCode,
}

impl ScheduledConfiguration {
    /// All three.
    pub const ALL: [Self; 3] = [Self::Scalar, Self::MatrixPaper, Self::MatrixPublishedCode];

    /// JSON key.
    pub fn key(self) -> &'static str {
        Configuration::from(self).key()
    }
}

/// One of the four simulated configurations.
///
/// Ordered by [`Configuration::key`], so that maps keyed by it list their entries in the same
/// (alphabetical) order as the string keys they replace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Configuration {
    /// Subcontroller $\mathcal G_3$ alone ([`UNSCHEDULED_SUBCONTROLLER`]), $\Phi = I$.
    Unscheduled,
    /// [`ScheduledConfiguration::Scalar`].
    Scalar,
    /// [`ScheduledConfiguration::MatrixPaper`].
    MatrixPaper,
    /// [`ScheduledConfiguration::MatrixPublishedCode`].
    MatrixPublishedCode,
}

impl Configuration {
    /// All four, in report order.
    pub const ALL: [Self; 4] = [
        Self::Unscheduled,
        Self::Scalar,
        Self::MatrixPaper,
        Self::MatrixPublishedCode,
    ];

    /// JSON key.
    pub fn key(self) -> &'static str {
        match self {
            Self::Unscheduled => "unscheduled",
            Self::Scalar => "scalar",
            Self::MatrixPaper => "matrix_paper",
            Self::MatrixPublishedCode => "matrix_published_code",
        }
    }

    /// The scheduled configuration, `None` for the unscheduled one.
    pub fn scheduled(self) -> Option<ScheduledConfiguration> {
        match self {
            Self::Unscheduled => None,
            Self::Scalar => Some(ScheduledConfiguration::Scalar),
            Self::MatrixPaper => Some(ScheduledConfiguration::MatrixPaper),
            Self::MatrixPublishedCode => Some(ScheduledConfiguration::MatrixPublishedCode),
        }
    }

    /// The row of the published Table III it is compared with (both matrix variants with the
    /// published "matrix scheduling" row).
    pub fn published_row(self) -> PublishedRow {
        match self {
            Self::Unscheduled => PublishedRow::Unscheduled,
            Self::Scalar => PublishedRow::Scalar,
            Self::MatrixPaper | Self::MatrixPublishedCode => PublishedRow::Matrix,
        }
    }
}

impl From<ScheduledConfiguration> for Configuration {
    fn from(c: ScheduledConfiguration) -> Self {
        match c {
            ScheduledConfiguration::Scalar => Self::Scalar,
            ScheduledConfiguration::MatrixPaper => Self::MatrixPaper,
            ScheduledConfiguration::MatrixPublishedCode => Self::MatrixPublishedCode,
        }
    }
}

impl Ord for Configuration {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key().cmp(other.key())
    }
}

impl PartialOrd for Configuration {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl fmt::Display for Configuration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.key())
    }
}

/// A row of Table III as published: unscheduled, scalar and matrix scheduling.
///
/// Ordered by key, as [`Configuration`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PublishedRow {
    /// "no scheduling".
    Unscheduled,
    /// "scalar scheduling".
    Scalar,
    /// "matrix scheduling".
    Matrix,
}

impl PublishedRow {
    /// All three, in the table's order (the row index of
    /// [`crate::robot::pipeline::PUBLISHED_TABLE_III`]).
    pub const ALL: [Self; 3] = [Self::Unscheduled, Self::Scalar, Self::Matrix];

    /// JSON key.
    pub fn key(self) -> &'static str {
        match self {
            Self::Unscheduled => "unscheduled",
            Self::Scalar => "scalar",
            Self::Matrix => "matrix",
        }
    }

    /// Row index in the published table.
    pub fn index(self) -> usize {
        match self {
            Self::Unscheduled => 0,
            Self::Scalar => 1,
            Self::Matrix => 2,
        }
    }
}

impl Ord for PublishedRow {
    fn cmp(&self, other: &Self) -> Ordering {
        self.key().cmp(other.key())
    }
}

impl PartialOrd for PublishedRow {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
