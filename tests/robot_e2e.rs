//! End-to-end checks of the robot example (paper Section VI): synthesis certificates, Q_c signs,
//! pseudo-commutation of the two matrix variants, Theorem 2 per configuration, stability,
//! Table III against the published values, dissipation along the runs, figures, CLI JSON.
//!
//! The pipeline runs once (shared by the tests through a `OnceLock`) plus once through the CLI.

use std::process::Command;
use std::sync::OnceLock;

use qsr_sched::lmi::LmiSettings;
use qsr_sched::robot::linearization::paper_designs;
use qsr_sched::robot::pipeline::{
    run, PipelineOptions, RobotReport, DISSIPATION_RTOL, PUBLISHED_TABLE_III,
};
use qsr_sched::robot::synthesis::{synthesize_all, QcBound, QC_BOUND};
use qsr_sched::robot::Configuration;

/// Agreement with Table III required for the rows the paper's method reproduces.
const TABLE_III_RTOL: f64 = 0.05;
/// Pseudo-commutation residual that counts as exact zero (all matrices have entries 0, ±1/2, ±1).
const EXACT_ZERO: f64 = 1e-12;

struct Shared {
    report: RobotReport,
    figures: std::path::PathBuf,
}

fn shared() -> &'static Shared {
    static S: OnceLock<Shared> = OnceLock::new();
    S.get_or_init(|| {
        let figures =
            std::env::temp_dir().join(format!("qsr-sched-robot-e2e-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&figures);
        let report = run(&PipelineOptions {
            figures_dir: Some(figures.clone()),
            ..PipelineOptions::default()
        })
        .expect("pipeline");
        Shared { report, figures }
    })
}

#[test]
fn synthesis_certificates_pass_the_independent_check() {
    let r = &shared().report;
    assert_eq!(r.synthesis.len(), 3);
    for s in &r.synthesis {
        let c = &s.certificate;
        assert!(c.synthesis_p_accepted, "G_{}: {c:?}", s.index + 1);
        // Proved: M(P) ⪯ ηI with η = 0 (exact) or a rounding-level η (D = 0, R = 0 with three
        // inputs: PB = Ŝ cannot hold exactly for the floats as given).
        let eta = c.synthesis_eta.expect("accepted");
        assert!(
            c.lmi_upper_bound.is_some_and(|b| b <= eta)
                && eta <= 1e-9 * c.lmi_max_eig.abs().max(1.0) * 1e3,
            "{c:?}"
        );
        // P ⪰ 1e-6 I up to the solver's feasibility tolerance.
        assert!(s.p_min_eig >= 1e-6 * (1.0 - 1e-3), "{}", s.p_min_eig);
        assert!(
            s.synthesis_lmi_max_eig <= 1e-8,
            "{}",
            s.synthesis_lmi_max_eig
        );
        // verify decides from scratch; it must never contradict the certificate.
        assert_ne!(c.verify_verdict, "not_dissipative", "G_{}", s.index + 1);
    }
}

#[test]
fn qc_sign_is_reported_and_negative_definite_for_clarabels_point() {
    let r = &shared().report;
    for s in &r.synthesis {
        assert_eq!(s.qc_bound, QcBound::Published);
        assert_eq!(s.qc_eigenvalues.len(), 2);
        let max = s.qc_eigenvalues[1];
        assert!(s.qc_eigenvalues[0] <= max);
        assert_eq!(s.qc_negative_definite, max < 0.0);
        // The published bound allows up to +1e-6; Clarabel's point is well inside Q_c ≺ 0.
        assert!(max <= QC_BOUND * (1.0 + 1e-6));
        assert!(
            s.qc_negative_definite,
            "G_{}: eig(Q_c) = {:?}",
            s.index + 1,
            s.qc_eigenvalues
        );
    }
}

#[test]
fn paper_qc_bound_is_enforced() {
    let designs = paper_designs().unwrap();
    let synth = synthesize_all(&designs, QcBound::Paper, &LmiSettings::default()).unwrap();
    for s in &synth {
        assert!(
            s.qc_eigenvalues[1] <= -QC_BOUND * (1.0 - 1e-3),
            "{:?}",
            s.qc_eigenvalues
        );
        assert!(s.qc_negative_definite);
    }
}

#[test]
fn paper_variant_pseudo_commutes_and_published_code_does_not() {
    let r = &shared().report;
    let paper = &r.pseudo_commutation_residual[&Configuration::MatrixPaper];
    assert!(paper.exact_holds && paper.grid_holds, "{paper:?}");
    assert!(
        paper.exact_max_residual <= EXACT_ZERO && paper.grid_max_residual <= EXACT_ZERO,
        "{paper:?}"
    );
    let code = &r.pseudo_commutation_residual[&Configuration::MatrixPublishedCode];
    assert!(!code.exact_holds && !code.grid_holds, "{code:?}");
    assert!(code.exact_max_residual > 0.1, "{code:?}");
    for p in [paper, code] {
        assert_eq!(
            p.robot_schedules_agree,
            Some(true),
            "the general construction and robot::schedules disagree"
        );
        assert!(p.max_difference_from_robot_schedules <= EXACT_ZERO, "{p:?}");
    }
    assert!(r.pseudo_commutation_residual[&Configuration::Scalar].exact_holds);
}

#[test]
fn theorem2_applies_for_scalar_and_paper_and_fails_on_pseudo_commutation_for_published_code() {
    let r = &shared().report;
    for k in [Configuration::Scalar, Configuration::MatrixPaper] {
        let t = &r.theorem2[&k];
        assert!(t.applies, "{k}: {:?}", t.failed);
        assert!(t.epsilon > 0.0 && t.epsilon_min > 0.0 && t.sigma_bar_psi > 0.0);
        assert!(
            approx::abs_diff_eq!(t.delta, 0.0, epsilon = 0.0),
            "R_c = 0 for every subcontroller gives δ = 0, not {}",
            t.delta
        );
        assert!(t
            .hypotheses
            .iter()
            .filter(|h| h.name.contains("pseudo-commute"))
            .all(|h| h.exact));
    }
    let t = &r.theorem2[&Configuration::MatrixPublishedCode];
    assert!(!t.applies);
    assert!(
        !t.failed.is_empty() && t.failed.iter().all(|f| f.contains("pseudo-commute")),
        "{:?}",
        t.failed
    );
    // ε = ε_min / σ̄_Ψ²: scalar σ̄_Ψ² ≤ sup (s1² + s2² + s3²) bound is certified from above.
    let s = &r.theorem2[&Configuration::Scalar];
    assert!((s.epsilon - s.epsilon_min / s.sigma_bar_psi.powi(2)).abs() <= 1e-15);
}

#[test]
fn stability_matrix_is_negative_definite_for_the_certified_configurations() {
    let r = &shared().report;
    for k in [
        Configuration::Unscheduled,
        Configuration::Scalar,
        Configuration::MatrixPaper,
    ] {
        let st = r.stability.iter().find(|s| s.configuration == k).unwrap();
        assert!(st.certified && st.negative_definite, "{st:?}");
        assert_eq!(st.eigenvalues.len(), 5);
        // diag(−D, −εI): the damping eigenvalues appear unchanged.
        for d in [-5.0, -2.5, -2.5] {
            assert!(
                st.eigenvalues.iter().any(|e| (e - d).abs() < 1e-12),
                "{st:?}"
            );
        }
    }
    let code = r
        .stability
        .iter()
        .find(|s| s.configuration == Configuration::MatrixPublishedCode)
        .unwrap();
    assert!(!code.certified);
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn unscheduled_and_scalar_rms_within_five_percent_of_table_iii() {
    let r = &shared().report;
    for (k, i) in [
        (Configuration::Unscheduled, 0),
        (Configuration::Scalar, 1),
        (Configuration::MatrixPublishedCode, 2),
    ] {
        let row = r.rms[&k]
            .row()
            .unwrap_or_else(|| panic!("{k} diverged: {:?}", r.rms[&k]))
            .to_array();
        for j in 0..4 {
            assert!(
                rel(row[j], PUBLISHED_TABLE_III[i][j]) <= TABLE_III_RTOL,
                "{k} column {j}: {} vs {}",
                row[j],
                PUBLISHED_TABLE_III[i][j]
            );
        }
    }
    // The equations as printed (matrix_paper) do not give the published matrix row: e3 and ė3
    // are far off (this is why the facts file keeps both variants).
    let paper = r.rms[&Configuration::MatrixPaper]
        .row()
        .expect("matrix_paper completes")
        .to_array();
    assert!(
        rel(paper[1], PUBLISHED_TABLE_III[2][1]) > 0.2
            && rel(paper[3], PUBLISHED_TABLE_III[2][3]) > 0.2,
        "{paper:?}"
    );
    // Scheduling helps: every scheduled row beats the unscheduled one in e2.
    let un = r.rms[&Configuration::Unscheduled].row().unwrap().e2;
    for k in [
        Configuration::Scalar,
        Configuration::MatrixPaper,
        Configuration::MatrixPublishedCode,
    ] {
        assert!(r.rms[&k].row().unwrap().e2 < un);
    }
    for row in &r.table_iii {
        let t = row.torque_integrals.expect("all runs complete");
        assert!(t.iter().all(|v| v.is_finite() && *v > 0.0));
    }
}

#[test]
fn dissipation_margins_hold_along_the_certified_runs() {
    let r = &shared().report;
    for k in [
        Configuration::Unscheduled,
        Configuration::Scalar,
        Configuration::MatrixPaper,
    ] {
        let m = &r.dissipation_margin[&k];
        assert!(m.certified, "{m:?}");
        let rel = m.relative_margin.expect("run completed");
        assert!(rel >= -DISSIPATION_RTOL, "{k}: {m:?}");
        assert_eq!(m.holds, Some(true));
        // Q_c ≺ 0 leaves real slack by the end of the run.
        assert!(m.final_relative_margin.unwrap() > 1e-3, "{k}: {m:?}");
    }
    assert!(!r.dissipation_margin[&Configuration::MatrixPublishedCode].certified);
}

#[test]
fn figures_are_written_as_svg() {
    let s = shared();
    assert_eq!(s.report.figures.len(), 4);
    for name in [
        "signals.svg",
        "trajectory_comparison.svg",
        "error_comparison.svg",
        "torques_comparison.svg",
    ] {
        let p = s.figures.join(name);
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        assert!(text.len() > 1000, "{name} is too small");
        assert!(
            text.trim_start().starts_with("<svg") || text.trim_start().starts_with("<?xml"),
            "{name}: {}",
            &text[..60.min(text.len())]
        );
        assert!(text.contains("</svg>"));
    }
}

#[test]
fn robot_json_has_every_field() {
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(["robot", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "unscheduled",
        "scalar",
        "matrix_paper",
        "matrix_published_code",
    ] {
        let row = &v["rms"][k];
        assert!(
            ["e2", "e3", "edot2", "edot3"]
                .iter()
                .all(|f| row[f].is_f64())
                || row["error"].is_string(),
            "{k}: {row}"
        );
        assert!(v["dissipation_margin"][k].is_object(), "{k}");
    }
    for k in ["matrix_paper", "matrix_published_code"] {
        assert!(v["pseudo_commutation_residual"][k]["exact_max_residual"].is_f64());
    }
    for k in ["scalar", "matrix_paper", "matrix_published_code"] {
        let t = &v["theorem2"][k];
        assert!(
            t["applies"].is_boolean()
                && t["epsilon"].is_f64()
                && t["s"].is_array()
                && t["r"].is_array(),
            "{t}"
        );
    }
    assert!(v["published"]["matrix"]["e2"].as_f64() == Some(PUBLISHED_TABLE_III[2][0]));
    assert_eq!(v["synthesis"].as_array().map(Vec::len), Some(3));
    assert!(
        v["synthesis"][0]["qc_eigenvalues"].is_array()
            && v["synthesis"][0]["p_min_eig"].is_f64()
            && v["synthesis"][0]["certificate"]["lmi_upper_bound"].is_f64()
    );
    assert!(v["stability"].as_array().is_some_and(|a| a.len() == 4));
    assert!(v["seconds"].as_f64().is_some_and(|s| s > 0.0));
    // Bad input: --out pointing at a file.
    let file =
        std::env::temp_dir().join(format!("qsr-sched-robot-e2e-file-{}", std::process::id()));
    std::fs::write(&file, "x").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_qsr-sched"))
        .args(["robot", "--out"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let _ = std::fs::remove_file(&file);
}
