//! The registry of the paper's claims (`paper-checks/claims.toml`) and the runner behind
//! `qsr-sched paper-checks`.
//!
//! Every claim has an id, where it is in the paper (section and LaTeX label), the statement in
//! one line, how it is checked, and a status: *confirmed*, *refuted* (with the counterexample),
//! *reproduced* within a stated tolerance, *not_reproduced* (with the figures), or
//! *not_checkable* (with the reason). A check is either a test of the suite
//! (`test:tests/FILE.rs::NAME`, run by `cargo test`), or a runner check (`runner:NAME`) that
//! `paper-checks` executes on fresh instances. The runner fails (non-zero exit) when a claim
//! recorded as confirmed or reproduced does not come out that way.

pub mod checks;
mod outcome;
pub mod report;
pub mod robot;
pub mod sections;

use std::collections::HashSet;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// Errors of the registry and the runner.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PaperChecksError {
    #[error("cannot read {path}: {reason}")]
    Io { path: String, reason: String },
    #[error("registry {path}: {reason}")]
    Parse { path: String, reason: String },
    #[error("registry entry '{id}': {reason}")]
    Entry { id: String, reason: String },
    #[error("cannot write the report to {path}: {reason}")]
    Output { path: String, reason: String },
    #[error("check '{check}' failed to run: {reason}")]
    Check { check: String, reason: String },
}

/// Status of a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    Confirmed,
    Refuted,
    Reproduced,
    NotReproduced,
    NotCheckable,
}

impl Status {
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Confirmed => "confirmed",
            Status::Refuted => "refuted",
            Status::Reproduced => "reproduced",
            Status::NotReproduced => "not reproduced",
            Status::NotCheckable => "not checkable",
        }
    }
}

/// One claim of the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    pub id: String,
    pub section: String,
    pub label: String,
    pub statement: String,
    /// `test:tests/FILE.rs::NAME`, `runner:NAME`, or `none` (with status not_checkable).
    pub check: String,
    pub status: Status,
    /// Counterexample, tolerance, figures or reason, as the status requires.
    pub evidence: String,
}

/// How a claim is checked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CheckRef {
    Test { file: String, name: String },
    Runner(String),
    None,
}

impl Claim {
    /// # Errors
    /// [`PaperChecksError::Entry`] for a check reference that is neither `test:FILE::NAME` nor
    /// `runner:NAME`.
    pub fn check_ref(&self) -> Result<CheckRef, PaperChecksError> {
        let bad = |r: &str| PaperChecksError::Entry {
            id: self.id.clone(),
            reason: r.to_string(),
        };
        if let Some(rest) = self.check.strip_prefix("test:") {
            let (file, name) = rest
                .split_once("::")
                .ok_or_else(|| bad("a test check must read test:tests/FILE.rs::NAME"))?;
            if !file.starts_with("tests/") || !file.ends_with(".rs") || name.is_empty() {
                return Err(bad("a test check must read test:tests/FILE.rs::NAME"));
            }
            Ok(CheckRef::Test {
                file: file.to_string(),
                name: name.to_string(),
            })
        } else if let Some(name) = self.check.strip_prefix("runner:") {
            if name.is_empty() {
                return Err(bad("empty runner check name"));
            }
            Ok(CheckRef::Runner(name.to_string()))
        } else if self.check == "none" {
            if self.status != Status::NotCheckable {
                return Err(bad(
                    "check = \"none\" is only allowed with status not_checkable",
                ));
            }
            Ok(CheckRef::None)
        } else {
            Err(bad("check must start with test: or runner:, or be none"))
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RegistryFile {
    claim: Vec<Claim>,
}

/// Largest registry file [`Registry::load`] reads (16 MiB; the paper's has about 30 KiB).
pub const MAX_REGISTRY_BYTES: u64 = 16 * 1024 * 1024;

/// The parsed registry.
#[derive(Debug, Clone)]
pub struct Registry {
    pub claims: Vec<Claim>,
}

impl Registry {
    /// Read and validate `claims.toml`: unique ids, non-empty fields, well-formed checks,
    /// runner checks that exist, and evidence for every status that needs it.
    ///
    /// # Errors
    /// [`PaperChecksError::Io`] when the file cannot be read, and as [`Registry::parse`].
    pub fn load(path: &Path) -> Result<Self, PaperChecksError> {
        let io = |reason: String| PaperChecksError::Io {
            path: path.display().to_string(),
            reason,
        };
        // Only a regular file of bounded size: a FIFO or device would block or never end.
        let meta = std::fs::metadata(path).map_err(|e| io(e.to_string()))?;
        if !meta.is_file() {
            return Err(io(
                "not a regular file (a directory, FIFO, socket or device)".into(),
            ));
        }
        if meta.len() > MAX_REGISTRY_BYTES {
            return Err(io(format!(
                "{} bytes, more than the limit of {MAX_REGISTRY_BYTES}",
                meta.len()
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| io(e.to_string()))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// # Errors
    /// [`PaperChecksError::Parse`] for invalid TOML, [`PaperChecksError::Entry`] for an invalid
    /// entry (duplicate id, missing field, unknown runner check).
    pub fn parse(text: &str, origin: &str) -> Result<Self, PaperChecksError> {
        let file: RegistryFile = toml::from_str(text).map_err(|e| PaperChecksError::Parse {
            path: origin.to_string(),
            reason: e.to_string(),
        })?;
        let mut seen = HashSet::new();
        for c in &file.claim {
            let bad = |r: &str| PaperChecksError::Entry {
                id: c.id.clone(),
                reason: r.to_string(),
            };
            if c.id.trim().is_empty() {
                return Err(PaperChecksError::Entry {
                    id: "(empty)".into(),
                    reason: "empty id".into(),
                });
            }
            if !seen.insert(c.id.clone()) {
                return Err(bad("duplicate id"));
            }
            for (field, v) in [
                ("section", &c.section),
                ("label", &c.label),
                ("statement", &c.statement),
            ] {
                if v.trim().is_empty() {
                    return Err(bad(&format!("empty {field}")));
                }
            }
            if c.status != Status::Confirmed && c.evidence.trim().is_empty() {
                return Err(bad(
                    "this status needs evidence (counterexample, tolerance, figures or reason)",
                ));
            }
            if let CheckRef::Runner(name) = c.check_ref()? {
                if !checks::exists(&name) {
                    return Err(bad(&format!("unknown runner check '{name}'")));
                }
            }
        }
        Ok(Self { claims: file.claim })
    }

    /// Test checks whose test function is missing from the named file (relative to `root`).
    pub fn missing_tests(&self, root: &Path) -> Vec<(String, String)> {
        let mut missing = Vec::new();
        for c in &self.claims {
            if let Ok(CheckRef::Test { file, name }) = c.check_ref() {
                let text = std::fs::read_to_string(root.join(&file)).unwrap_or_default();
                if !text.contains(&format!("fn {name}(")) {
                    missing.push((c.id.clone(), format!("{file}::{name}")));
                }
            }
        }
        missing
    }
}
