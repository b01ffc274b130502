//! `qsr-sched paper-checks`: run the registry, write `REPORT.md` and `report.json`.

use std::path::PathBuf;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::limits::MAX_PAPER_CASES;
use super::output::check_out_dir;
use super::CliError;
use crate::atomic::OutputSet;
use crate::paper_checks::checks::Context;
use crate::paper_checks::{report, Registry};

/// The registry compiled into the binary, used when `--registry` is not given.
const BUILTIN_REGISTRY: &str = include_str!("../../paper-checks/claims.toml");

pub(crate) fn run(
    out: Option<PathBuf>,
    registry: Option<PathBuf>,
    cases: usize,
    seed: u64,
    as_json: bool,
) -> Result<String, CliError> {
    if cases == 0 {
        return Err(CliError::Input("--cases must be ≥ 1".into()));
    }
    if cases > MAX_PAPER_CASES {
        return Err(CliError::Input(format!(
            "--cases {cases} is more than the limit of {MAX_PAPER_CASES}"
        )));
    }
    let reg = load_registry(registry.as_deref())?;
    let dir = out.unwrap_or_else(|| PathBuf::from("paper-checks"));
    // Fail on an unwritable directory (or figures directory) before spending the run.
    check_out_dir(&dir, "--out")?;
    check_out_dir(&dir.join("figures"), "--out")?;

    let pb = ProgressBar::new(reg.claims.len() as u64);
    if as_json {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    pb.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {msg}")
            .map_err(|e| CliError::Internal(e.to_string()))?,
    );
    let ctx = Context { seed, cases };
    let mut rep = report::run(&reg, &ctx, |id| {
        pb.set_message(id.to_string());
        pb.inc(1);
    })
    .map_err(|e| CliError::Internal(e.to_string()))?;
    pb.finish_and_clear();
    // The report and its figures are staged beside `--out` and replace the previous set in one
    // step (`OutputSet`): a kill never leaves a report beside figures of another run.
    let io = |source| CliError::Io {
        what: format!("--out {}", dir.display()),
        source,
    };
    let set = OutputSet::begin(&dir).map_err(io)?;
    crate::paper_checks::sections::add_with_figures(&mut rep, &dir, &set.path().join("figures"))
        .map_err(|e| CliError::Internal(e.to_string()))?;
    report::write(&rep, set.path()).map_err(|e| CliError::Internal(e.to_string()))?;
    set.commit().map_err(io)?;
    let summary = summary(&rep, &dir, as_json)?;
    if !rep.disagreements.is_empty() {
        return Err(CliError::Internal(format!(
            "{summary}{} claim(s) did not come out as the registry records",
            rep.disagreements.len()
        )));
    }
    Ok(summary)
}

/// The registry given with `--registry` (a regular file) or the built-in one; from a checkout,
/// every test a claim names must exist (the registry test checks the same).
fn load_registry(registry: Option<&std::path::Path>) -> Result<Registry, CliError> {
    let reg = match registry {
        Some(p) => {
            let text = super::input::read_regular_file(p).map_err(|e| match e {
                CliError::Input(m) => CliError::Input(format!("--registry: {m}")),
                other => other,
            })?;
            Registry::parse(&text, &p.display().to_string())
                .map_err(|e| CliError::Input(e.to_string()))?
        }
        None => Registry::parse(BUILTIN_REGISTRY, "paper-checks/claims.toml (built in)")
            .map_err(|e| CliError::Input(e.to_string()))?,
    };
    // From a checkout, every test a claim names must exist (the registry test checks the same).
    if std::path::Path::new("tests").is_dir() && std::path::Path::new("Cargo.toml").is_file() {
        let missing = reg.missing_tests(std::path::Path::new("."));
        if !missing.is_empty() {
            let list = missing
                .iter()
                .map(|(id, t)| format!("{id} → {t}"))
                .collect::<Vec<_>>()
                .join(", ");
            return Err(CliError::Input(format!(
                "registry entries name tests that do not exist: {list}"
            )));
        }
    }
    Ok(reg)
}

/// The closing summary: JSON (counts, disagreements, time, report path) or text.
fn summary(
    rep: &report::RunReport,
    dir: &std::path::Path,
    as_json: bool,
) -> Result<String, CliError> {
    Ok(if as_json {
        serde_json::to_string(&serde_json::json!({"counts": rep.counts, "disagreements": rep.disagreements, "seconds": rep.seconds, "report": dir.join("REPORT.md")})).map_err(|e| CliError::Internal(e.to_string()))?
    } else {
        let mut s = format!("{} claims: ", rep.claims.len());
        s.push_str(
            &rep.counts
                .iter()
                .filter(|(_, n)| *n > 0)
                .map(|(k, n)| format!("{n} {k}"))
                .collect::<Vec<_>>()
                .join(", "),
        );
        s.push_str(&format!(
            "\nreport: {} and {} ({:.1} s)\n",
            dir.join("REPORT.md").display(),
            dir.join("report.json").display(),
            rep.seconds
        ));
        for d in &rep.disagreements {
            s.push_str(&format!("DISAGREES: {d}\n"));
        }
        s
    })
}
