//! `qsr-sched robot [--out DIR] [--json]`: the whole Section VI example
//! ([`crate::robot::pipeline::run`]): synthesis, certificates, Theorem 2, stability, the four
//! simulations, Table III beside the published values, dissipation margins along the runs, and
//! (with `--out`) the SVG figures.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::CliError;
use crate::atomic::OutputSet;
use crate::robot::pipeline::{self, PipelineOptions, RmsEntry, RobotReport};
use crate::robot::RobotError;

fn robot_error(e: RobotError) -> CliError {
    match e {
        RobotError::InvalidParameter { .. }
        | RobotError::DimensionMismatch { .. }
        | RobotError::InvalidTimeGrid { .. } => CliError::Input(e.to_string()),
        _ => CliError::Internal(e.to_string()),
    }
}

/// Run the pipeline; `out` is the figure directory.
pub(crate) fn run(out: Option<PathBuf>, as_json: bool) -> Result<String, CliError> {
    if let Some(dir) = &out {
        // Before the 1 s of work: an unusable --out is bad input (exit 2), as for paper-checks.
        super::output::check_out_dir(dir, "--out")?;
    }
    // The figures are staged beside `--out` and replace its previous set in one step.
    let set = match &out {
        Some(dir) => Some(OutputSet::begin(dir).map_err(|source| CliError::Io {
            what: format!("--out {}", dir.display()),
            source,
        })?),
        None => None,
    };
    let options = PipelineOptions {
        figures_dir: set.as_ref().map(|s| s.path().to_path_buf()),
        ..PipelineOptions::default()
    };
    let mut report = pipeline::run(&options).map_err(robot_error)?;
    if let (Some(set), Some(dir)) = (set, &out) {
        // The figures were written into the staging directory: report where they are now.
        for f in &mut report.figures {
            *f = set
                .final_path(std::path::Path::new(f))
                .display()
                .to_string();
        }
        set.commit().map_err(|source| CliError::Io {
            what: format!("--out {}", dir.display()),
            source,
        })?;
    }
    if as_json {
        return serde_json::to_string(&report)
            .map_err(|e| CliError::Internal(format!("JSON: {e}")));
    }
    let mut s = String::new();
    synthesis_and_theorem2(&mut s, &options, &report);
    stability(&mut s, &report);
    table_and_margins(&mut s, &report);
    for f in &report.figures {
        let _ = writeln!(s, "figure: {f}");
    }
    let _ = writeln!(s, "wall time: {:.3} s", report.seconds);
    Ok(s)
}

/// The synthesis results and Theorem 2 per configuration.
fn synthesis_and_theorem2(s: &mut String, options: &PipelineOptions, report: &RobotReport) {
    let _ = writeln!(
        s,
        "Synthesis (eqn:SDP_with_R_eq_0, Q_c bound {:?}):",
        options.qc_bound
    );
    for e in &report.synthesis {
        let _ = writeln!(
            s,
            "  G_{}: eig(Q_c) = [{:.6e}, {:.6e}] ({}), λ_min(P) = {:.3e}, KYP check {} (λ_max(M(P)) = {:.2e}), verify: {}",
            e.index + 1,
            e.qc_eigenvalues[0],
            e.qc_eigenvalues[1],
            if e.qc_negative_definite { "Q_c ≺ 0" } else { "Q_c NOT ≺ 0" },
            e.p_min_eig,
            if e.certificate.synthesis_p_accepted { "passed" } else { "FAILED" },
            e.certificate.lmi_max_eig,
            e.certificate.verify_verdict
        );
    }
    let _ = writeln!(s, "Theorem 2:");
    for (k, t) in &report.theorem2 {
        let _ = writeln!(
            s,
            "  {k}: {} ε = {:.6e}, δ = {:.3e}{}",
            if t.applies {
                "applies,"
            } else {
                "does NOT apply;"
            },
            t.epsilon,
            t.delta,
            if t.failed.is_empty() {
                String::new()
            } else {
                format!(" (failed: {})", t.failed.join("; "))
            }
        );
    }
}

/// The stability condition per configuration.
fn stability(s: &mut String, report: &RobotReport) {
    let _ = writeln!(s, "Stability (ρ = 1):");
    for st in &report.stability {
        let _ = writeln!(
            s,
            "  {}: λ_max = {:.6e} → {}{}",
            st.configuration,
            st.eigenvalues.last().copied().unwrap_or(f64::NAN),
            if st.negative_definite {
                "negative definite"
            } else {
                "NOT negative definite"
            },
            if st.certified {
                ""
            } else {
                " (triple not certified)"
            }
        );
    }
}

/// Table III beside the published values, and the dissipation margins along the runs.
fn table_and_margins(s: &mut String, report: &RobotReport) {
    let _ = writeln!(
        s,
        "Table III (deg, deg/s): e2 e3 edot2 edot3 | published | relative difference"
    );
    for row in &report.table_iii {
        match (&row.recomputed, &row.published, &row.relative_difference) {
            (Some(r), Some(p), Some(d)) => {
                let _ = writeln!(
                    s,
                    "  {:<22} {:.4} {:.4} {:.4} {:.4} | {:.4} {:.4} {:.4} {:.4} | {:+.2}% {:+.2}% {:+.2}% {:+.2}%",
                    row.configuration, r.e2, r.e3, r.edot2, r.edot3, p.e2, p.e3, p.edot2, p.edot3, 100.0 * d.e2, 100.0 * d.e3, 100.0 * d.edot2, 100.0 * d.edot3
                );
            }
            _ => {
                let err = match report.rms.get(&row.configuration) {
                    Some(RmsEntry::Failed { error }) => error.clone(),
                    _ => "no result".into(),
                };
                let _ = writeln!(s, "  {:<22} DIVERGED: {err}", row.configuration);
            }
        }
    }
    let _ = writeln!(s, "Dissipation along the runs (min_t W − ΔV, relative):");
    for (k, m) in &report.dissipation_margin {
        match m.relative_margin {
            Some(r) => {
                let _ = writeln!(
                    s,
                    "  {k}: {r:.3e}{}",
                    if m.certified {
                        ""
                    } else {
                        " (not certified: formula only)"
                    }
                );
            }
            None => {
                let _ = writeln!(s, "  {k}: no run ({})", m.error.clone().unwrap_or_default());
            }
        }
    }
}
