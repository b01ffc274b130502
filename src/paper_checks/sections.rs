//! Extra report sections: results that are not one claim each (the campaign summary).

use std::path::Path;

use super::report::RunReport;
use super::PaperChecksError;

/// Add the sections whose inputs exist.
pub fn add(rep: &mut RunReport, dir: &Path) -> Result<(), PaperChecksError> {
    // The campaign takes minutes; its committed output is summarised, with the command that made it.
    let campaign = dir.join("campaign.json");
    if let Ok(text) = std::fs::read_to_string(&campaign) {
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| PaperChecksError::Parse { path: campaign.display().to_string(), reason: e.to_string() })?;
        let body = format!(
            "From `{}` (made by `qsr-sched campaign --cases {} --seed {} --json > {}`):\n\n```json\n{}\n```\n",
            campaign.display(),
            v["cases"],
            v["seed"],
            campaign.display(),
            serde_json::to_string_pretty(&v).unwrap_or_default()
        );
        rep.sections.push(("Campaign: how conservative is each bound?".into(), body, v));
    }
    Ok(())
}
