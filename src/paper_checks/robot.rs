//! Runner checks of the robot example (Section VI, `sec:simulation`): they read the typed
//! [`RobotReport`] of one pipeline run shared by all of them.

use serde_json::json;

use super::outcome::{fail, Context, Outcome};
use super::{PaperChecksError, Status};
use crate::lmi::SolveStatus;
use crate::robot::pipeline::{RmsEntry, RmsRow, RobotReport};
use crate::robot::Configuration;

/// Relative agreement with Table III counted as a reproduction (the synthesis SDP has many
/// solutions and the published numbers came from MOSEK's, so solver-level differences of a
/// few percent are expected; see `robot::synthesis`).
pub const TABLE_III_RTOL: f64 = 0.05;

/// The robot pipeline, run once per process and shared by the robot checks.
///
/// # Errors
/// [`PaperChecksError::Check`] when the pipeline fails (with its error).
pub fn robot_report() -> Result<&'static RobotReport, PaperChecksError> {
    static REPORT: std::sync::OnceLock<Result<RobotReport, String>> = std::sync::OnceLock::new();
    REPORT
        .get_or_init(|| {
            let opts = crate::robot::pipeline::PipelineOptions::default();
            crate::robot::pipeline::run(&opts).map_err(|e| e.to_string())
        })
        .as_ref()
        .map_err(|e| fail("robot pipeline", e))
}

fn found(ok: bool) -> Status {
    if ok {
        Status::Confirmed
    } else {
        Status::Refuted
    }
}

/// `{v:.prec$e}`, or `none` for a value the report does not have.
fn sci(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "none".into(), |v| format!("{v:.prec$e}"))
}

pub(super) fn robot_synthesis_qc(_: &Context) -> Result<Outcome, PaperChecksError> {
    let syn = &robot_report()?.synthesis;
    if syn.is_empty() {
        return Err(fail("robot-synthesis-qc", "no synthesis"));
    }
    let all = syn
        .iter()
        .all(|s| s.qc_negative_definite && s.status == SolveStatus::Solved);
    let eigs: Vec<String> = syn
        .iter()
        .map(|s| json!(s.qc_eigenvalues).to_string())
        .collect();
    Ok(Outcome {
        found: found(all),
        summary: format!("Qc_i eigenvalues {}", eigs.join(", ")),
        data: json!(syn.iter().map(|s| &s.qc_eigenvalues).collect::<Vec<_>>()),
    })
}

pub(super) fn robot_subcontroller_certificates(_: &Context) -> Result<Outcome, PaperChecksError> {
    let syn = &robot_report()?.synthesis;
    if syn.is_empty() {
        return Err(fail("robot-subcontroller-certificates", "no synthesis"));
    }
    // R = 0 and D = 0 make R̂ singular: PB = Ŝ must hold exactly, which the floats of a
    // synthesized controller with three inputs cannot show; a proof within a rounding-level η
    // (M(P) ⪯ ηI) is what floating point can give, and it is reported as such.
    let proved = |v: &str| v == "dissipative" || v == "dissipative_within";
    let ok = syn.iter().all(|s| {
        let c = &s.certificate;
        c.synthesis_p_accepted
            && c.synthesis_eta
                .is_some_and(|e| e <= crate::tolerance::ROBOT_SUBCONTROLLER_ETA)
            && proved(&c.verify_verdict)
    });
    let etas: Vec<String> = syn
        .iter()
        .map(|s| sci(s.certificate.synthesis_eta, 1))
        .collect();
    let verdicts: Vec<&str> = syn
        .iter()
        .map(|s| s.certificate.verify_verdict.as_str())
        .collect();
    Ok(Outcome {
        found: found(ok),
        summary: format!("synthesis P_i proved in floating point for (Qc_i, Sc, 0) within η = {} (η = 0: exact); kyp::verify from scratch: {}", etas.join(", "), verdicts.join(", ")),
        data: json!(syn.iter().map(|s| &s.certificate).collect::<Vec<_>>()),
    })
}

pub(super) fn robot_theorem2(_: &Context) -> Result<Outcome, PaperChecksError> {
    let r = robot_report()?;
    let t = |c: Configuration| {
        r.theorem2
            .get(&c)
            .ok_or_else(|| fail("robot-theorem2", format!("no Theorem 2 report for {c}")))
    };
    let (scalar, paper) = (t(Configuration::Scalar)?, t(Configuration::MatrixPaper)?);
    let ok = [scalar, paper]
        .iter()
        .all(|t| t.applies && t.epsilon > 0.0 && t.delta == 0.0);
    Ok(Outcome {
        found: found(ok),
        summary: format!("Theorem 2 applies: scalar ε = {:.4e}, matrix (paper) ε = {:.4e}, δ = 0 (R = 0), S = Sc", scalar.epsilon, paper.epsilon),
        data: json!({"scalar": scalar.epsilon, "matrix_paper": paper.epsilon}),
    })
}

pub(super) fn robot_published_code_not_certified(_: &Context) -> Result<Outcome, PaperChecksError> {
    let r = robot_report()?;
    let name = "robot-published-code-not-certified";
    let c = Configuration::MatrixPublishedCode;
    let pc = r
        .pseudo_commutation_residual
        .get(&c)
        .ok_or_else(|| fail(name, format!("no pseudo-commutation report for {c}")))?;
    let t = r
        .theorem2
        .get(&c)
        .ok_or_else(|| fail(name, format!("no Theorem 2 report for {c}")))?;
    let refuted = !pc.exact_holds && !t.applies;
    Ok(Outcome {
        found: if refuted { Status::Refuted } else { Status::Confirmed },
        summary: format!("published code's Φ_u = VᵀZ̄V: pseudo-commutation residual {:.3} (exact, over all t), Theorem 2 fails: {}", pc.exact_max_residual, json!(t.failed)),
        data: json!({"residual": pc.exact_max_residual, "failed": t.failed}),
    })
}

pub(super) fn robot_stability(_: &Context) -> Result<Outcome, PaperChecksError> {
    let st = &robot_report()?.stability;
    if st.is_empty() {
        return Err(fail("robot-stability", "no stability"));
    }
    let ok = st
        .iter()
        .filter(|s| s.certified)
        .all(|s| s.negative_definite)
        && st
            .iter()
            .any(|s| s.configuration == Configuration::MatrixPaper && s.certified);
    let each: Vec<String> = st
        .iter()
        .map(|s| {
            let max = s.eigenvalues.iter().copied().reduce(f64::max);
            format!("{}: λ_max = {}", s.configuration, sci(max, 3))
        })
        .collect();
    Ok(Outcome {
        found: found(ok),
        summary: format!("ρ = 1: the stability matrix is diag(−D, −εI) ≺ 0 for every certified configuration ({})", each.join(", ")),
        data: json!(st),
    })
}

/// One row of Table III recomputed against the published row it is compared with.
fn table_row(c: Configuration) -> Result<Outcome, PaperChecksError> {
    let r = robot_report()?;
    let rec = match r.rms.get(&c) {
        Some(RmsEntry::Ok(row)) => row,
        other => {
            return Ok(Outcome {
                found: Status::NotReproduced,
                summary: format!("{c}: the simulation failed: {}", json!(other)),
                data: json!(other),
            })
        }
    };
    let pubd = r
        .published
        .get(&c.published_row())
        .ok_or_else(|| fail("robot-table-iii", format!("no published row for {c}")))?;
    let mut worst: f64 = 0.0;
    let mut parts = Vec::new();
    let names = ["e2", "e3", "edot2", "edot3"];
    for ((k, a), b) in names.iter().zip(rec.to_array()).zip(pubd.to_array()) {
        let rel = (a - b) / b;
        worst = worst.max(rel.abs());
        parts.push(format!("{k} {a:.4} vs {b:.4} ({:+.2}%)", 100.0 * rel));
    }
    Ok(Outcome {
        found: if worst <= TABLE_III_RTOL {
            Status::Reproduced
        } else {
            Status::NotReproduced
        },
        summary: format!(
            "{c}: {} — worst {:.2}% (tolerance {:.0}%)",
            parts.join(", "),
            100.0 * worst,
            100.0 * TABLE_III_RTOL
        ),
        data: json!({"recomputed": rec, "published": pubd, "worst_relative": worst}),
    })
}

pub(super) fn robot_table_unscheduled(_: &Context) -> Result<Outcome, PaperChecksError> {
    table_row(Configuration::Unscheduled)
}
pub(super) fn robot_table_scalar(_: &Context) -> Result<Outcome, PaperChecksError> {
    table_row(Configuration::Scalar)
}
pub(super) fn robot_table_matrix_paper(_: &Context) -> Result<Outcome, PaperChecksError> {
    table_row(Configuration::MatrixPaper)
}
pub(super) fn robot_table_matrix_published_code(_: &Context) -> Result<Outcome, PaperChecksError> {
    table_row(Configuration::MatrixPublishedCode)
}

/// "The matrix GS controller realizes lower RMS angle error and RMS angle rate error" than the
/// scalar one — for the schedules as printed (the certified ones).
pub(super) fn robot_matrix_beats_scalar(_: &Context) -> Result<Outcome, PaperChecksError> {
    let r = robot_report()?;
    let row = |c: Configuration| r.rms.get(&c).and_then(RmsEntry::row);
    let s = row(Configuration::Scalar);
    // A failed run is lower in nothing.
    let lower = |a: Option<&RmsRow>| match (a, s) {
        (Some(a), Some(s)) => a
            .to_array()
            .iter()
            .zip(s.to_array())
            .map(|(x, y)| *x < y)
            .collect::<Vec<_>>(),
        _ => vec![false; 4],
    };
    let lp = lower(row(Configuration::MatrixPaper));
    let lc = lower(row(Configuration::MatrixPublishedCode));
    Ok(Outcome {
        found: found(lp.iter().all(|b| *b)),
        summary: format!("printed (certified) matrix schedules lower than scalar in (e2, e3, ė2, ė3) = {lp:?}; published-code (not pseudo-commuting) schedules: {lc:?}"),
        data: json!({"matrix_paper_lower": lp, "published_code_lower": lc}),
    })
}

pub(super) fn robot_dissipation_margins(_: &Context) -> Result<Outcome, PaperChecksError> {
    let dm = &robot_report()?.dissipation_margin;
    if dm.is_empty() {
        return Err(fail("robot-dissipation-margins", "no margins"));
    }
    let ok = dm
        .values()
        .filter(|m| m.certified)
        .all(|m| m.holds == Some(true));
    let each: Vec<String> = dm
        .iter()
        .map(|(k, m)| {
            let note = if m.certified { "" } else { " (not certified)" };
            format!("{k} {}{note}", sci(m.relative_margin, 1))
        })
        .collect();
    Ok(Outcome {
        found: found(ok),
        summary: format!(
            "min over the run of (∫ supply − ΔV)/scale: {}",
            each.join(", ")
        ),
        data: json!(dm),
    })
}

/// "q̄_1 = θ_d(t_0), q̄_2 = θ_d(t_2), q̄_3 = θ_d(t_3)": with Table I, θ_d(t_3) = θ_d(t_2).
pub(super) fn robot_linearization_points(_: &Context) -> Result<Outcome, PaperChecksError> {
    let tr = crate::robot::trajectory::Trajectory::paper();
    let (a, b, c) = (tr.theta_d(3.0), tr.theta_d(7.0), tr.theta_d(9.0));
    let same = (a - b).norm() < crate::tolerance::PAPER_CHECK_TIE_RTOL;
    Ok(Outcome {
        found: if same { Status::Refuted } else { Status::Confirmed },
        summary: format!("θ_d(t_2) = {:.1}°, θ_d(t_3) = {:.1}°: equal, so q̄_3 = θ_d(t_3) would repeat q̄_2; the published results use θ_d(t_4) = {:.1}°", a.map(f64::to_degrees).transpose(), b.map(f64::to_degrees).transpose(), c.map(f64::to_degrees).transpose()),
        data: json!({"theta_d_t2_deg": a.iter().map(|v| v.to_degrees()).collect::<Vec<_>>(), "theta_d_t4_deg": c.iter().map(|v| v.to_degrees()).collect::<Vec<_>>()}),
    })
}
