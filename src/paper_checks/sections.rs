//! Extra report sections: results that are not one claim each (the campaign summary).

use std::path::Path;

use super::report::RunReport;
use super::PaperChecksError;

/// Add the sections whose inputs exist, and the robot's Table III with its figures (written to
/// `DIR/figures/`).
///
/// # Errors
/// [`PaperChecksError`] when a section's computation or its figure fails.
pub fn add(rep: &mut RunReport, dir: &Path) -> Result<(), PaperChecksError> {
    add_with_figures(rep, dir, &dir.join("figures"))
}

/// [`add`] with the figures written to `figures` instead of `DIR/figures/` (a staging directory
/// that replaces it as one set afterwards); the report still links `figures/…` relative to
/// `dir`, and the campaign summary is read from `dir`.
pub fn add_with_figures(
    rep: &mut RunReport,
    dir: &Path,
    figures: &Path,
) -> Result<(), PaperChecksError> {
    let figures = figures.to_path_buf();
    let opts = crate::robot::pipeline::PipelineOptions {
        figures_dir: Some(figures.clone()),
        ..Default::default()
    };
    let robot = crate::robot::pipeline::run(&opts).map_err(|e| PaperChecksError::Check {
        check: "robot pipeline (Table III)".into(),
        reason: e.to_string(),
    })?;
    let v = serde_json::to_value(&robot).map_err(|e| PaperChecksError::Output {
        path: dir.display().to_string(),
        reason: e.to_string(),
    })?;
    let mut body = String::from("Recomputed by the `robot` pipeline (`qsr-sched robot --json`): RMS over the 15 000 samples of the 1 ms grid, degrees and degrees per second. The published table has one matrix-scheduling row; it is set beside both matrix variants.\n\n| configuration | e2 | e3 | ė2 | ė3 | published e2 | e3 | ė2 | ė3 | worst relative difference |\n|---|---|---|---|---|---|---|---|---|---|\n");
    for row in v["table_iii"].as_array().into_iter().flatten() {
        let f = |x: &serde_json::Value, k: &str| {
            x[k].as_f64()
                .map(|v| format!("{v:.4}"))
                .unwrap_or_else(|| "—".into())
        };
        let (r, p, d) = (
            &row["recomputed"],
            &row["published"],
            &row["relative_difference"],
        );
        let worst = ["e2", "e3", "edot2", "edot3"]
            .iter()
            .filter_map(|k| d[*k].as_f64())
            .fold(None, |a: Option<f64>, x| {
                Some(a.map_or(x.abs(), |a| a.max(x.abs())))
            });
        body.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            row["configuration"].as_str().unwrap_or("?"),
            f(r, "e2"),
            f(r, "e3"),
            f(r, "edot2"),
            f(r, "edot3"),
            f(p, "e2"),
            f(p, "e3"),
            f(p, "edot2"),
            f(p, "edot3"),
            worst
                .map(|w| format!("{:.1}%", 100.0 * w))
                .unwrap_or_else(|| "—".into()),
        ));
    }
    body.push_str("\nFigures (SVG): [scheduling signals](figures/signals.svg), [joint angles and rates](figures/trajectory_comparison.svg), [errors](figures/error_comparison.svg), [torques](figures/torques_comparison.svg).\n");
    rep.sections.push((
        "Section VI: Table III recomputed".into(),
        body,
        v["table_iii"].clone(),
    ));

    // The campaign takes minutes; its committed output is summarised, with the command that made it.
    let campaign = dir.join("campaign.json");
    if let Ok(text) = std::fs::read_to_string(&campaign) {
        let v: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| PaperChecksError::Parse {
                path: campaign.display().to_string(),
                reason: e.to_string(),
            })?;
        let body = format!(
            "From `{}` (made by `qsr-sched campaign --cases {} --seed {} --json > {}`):\n\n```json\n{}\n```\n",
            campaign.display(),
            v["cases"],
            v["seed"],
            campaign.display(),
            serde_json::to_string_pretty(&v).unwrap_or_default()
        );
        rep.sections
            .push(("Campaign: how conservative is each bound?".into(), body, v));
    }
    Ok(())
}
