//! What a runner check returns ([`Outcome`]), the options it runs with ([`Context`]), and the
//! error of a check that fails to run.

use serde_json::Value;

use super::{PaperChecksError, Status};

/// What a runner check found.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub found: Status,
    pub summary: String,
    pub data: Value,
}

/// Options of a run.
#[derive(Debug, Clone, Copy)]
pub struct Context {
    pub seed: u64,
    /// Random instances per randomized check.
    pub cases: usize,
}

/// The error of check `check` that could not run.
pub(super) fn fail(check: &str, e: impl std::fmt::Display) -> PaperChecksError {
    PaperChecksError::Check {
        check: check.to_string(),
        reason: e.to_string(),
    }
}
