//! The campaign report as JSON (the shape of `paper-checks/campaign.json`) and as a table.

use serde_json::{json, Value};

use super::instances::{INTERVALS, MAX_STATES, MAX_SUBSYSTEM_STATES, SIGNALS, SUBSYSTEMS};
use super::{CampaignReport, MetricSummary, CHECKER_EVERY, QUANTILES};

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

impl CampaignReport {
    /// One JSON object: everything but the thread count (so that it does not depend on it).
    pub fn to_json(&self) -> Value {
        json!({
            "cases": self.cases,
            "seed": self.seed,
            "wall_time_s": self.wall_time_s,
            "slowest_cases": self.slowest_cases.iter().map(|c| json!({"case": c.case, "seconds": c.seconds})).collect::<Vec<_>>(),
            "instance_sizes": {
                "N": [SUBSYSTEMS.0, SUBSYSTEMS.1],
                "n_x_per_subsystem": [1, format!("min({MAX_SUBSYSTEM_STATES}, {MAX_STATES}/N)")],
                "n_x_total_max": MAX_STATES,
                "n_u": [SIGNALS.0, SIGNALS.1], "n_y": [SIGNALS.0, SIGNALS.1],
                "intervals_frozen": 1, "intervals_time_varying": [INTERVALS.0, INTERVALS.1],
            },
            "checks": {
                "frozen": "KYP index SDPs of the frozen LTI system (certified brackets)",
                "time_varying": format!("exact-checker bisection on time-varying cases with index divisible by {CHECKER_EVERY} ({} cases)", self.checker_cases),
                "head_to_head": "every case where both bounds apply",
            },
            "frozen_cases": self.frozen_cases,
            "time_varying_cases": self.time_varying_cases,
            "checker_cases": self.checker_cases,
            "base_cases": self.base_cases,
            "base_cases_evaluated": self.base_cases_evaluated,
            "theorem1_theorem2_candidates": self.theorem1_theorem2_candidates,
            "families": self.families,
            "quantile_levels": QUANTILES,
            "metrics": self.metrics.iter().map(|m| (m.name.clone(), json!({
                "description": m.description, "expected_side": m.side.name(), "count": m.count, "wrong_side": m.wrong_side,
                "degenerate": m.degenerate, "sign_gap": m.sign_gap, "failures": m.failures,
                "quantiles": m.quantiles.iter().map(|&q| num(q)).collect::<Vec<_>>(), "mean": num(m.mean),
            }))).collect::<serde_json::Map<String, Value>>(),
            "head_to_head": self.head_to_head.iter().map(|h| (h.name.to_string(), json!({
                "first": h.first, "second": h.second, "comparable": h.comparable,
                "first_tighter": h.first_tighter, "second_tighter": h.second_tighter, "ties": h.ties,
            }))).collect::<serde_json::Map<String, Value>>(),
            "findings": self.findings.iter().map(|f| json!({"case": f.case, "metric": f.metric, "certified": num(f.certified), "detail": f.detail})).collect::<Vec<_>>(),
            "corollary1": {"cases": self.corollary1_cases, "inconsistent": self.corollary1_inconsistent},
            "case_errors": self.case_errors,
            "case_error_messages": self.case_error_messages,
            "solver_panics": self.solver_panics,
            "failure_messages": self.failure_messages,
        })
    }

    /// A human-readable table.
    pub fn table(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "campaign: {} cases, seed {}, {} threads, {:.1} s wall time\n  {} frozen (KYP truth), {} time-varying ({} with checker bisection, index divisible by {}), {} base-case; families {:?}\n\n",
            self.cases, self.seed, self.threads, self.wall_time_s, self.frozen_cases, self.time_varying_cases, self.checker_cases, CHECKER_EVERY, self.base_cases, self.families
        ));
        s.push_str(&format!(
            "{:<46} {:>4} {:>6} {:>5} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}  {}\n",
            "ratio certified/best",
            "side",
            "n",
            "wrong",
            "min",
            "q05",
            "q25",
            "median",
            "q75",
            "q95",
            "max",
            "mean",
            "degenerate/sign-gap/failed"
        ));
        for m in &self.metrics {
            s.push_str(&metric_row(m));
        }
        s.push_str("\nhead to head (tighter bound):\n");
        for h in &self.head_to_head {
            s.push_str(&format!(
                "  {:<34} {} cases: {} {} / {} {} / ties {}\n",
                h.name, h.comparable, h.first, h.first_tighter, h.second, h.second_tighter, h.ties
            ));
        }
        s.push_str(&format!(
            "\nCorollary 1 cases: {:?}; inconsistent with δ: {}\n",
            self.corollary1_cases, self.corollary1_inconsistent
        ));
        s.push_str(&format!("findings (a certified bound better than the truth, or a claim the checker rejects): {}\n", self.findings.len()));
        for f in self.findings.iter().take(20) {
            s.push_str(&format!(
                "  case {} {}: certified {:e}; {}\n",
                f.case, f.metric, f.certified, f.detail
            ));
        }
        let slowest: Vec<String> = self
            .slowest_cases
            .iter()
            .map(|c| format!("case {} {:.2} s", c.case, c.seconds))
            .collect();
        s.push_str(&format!("slowest cases: {}\n", slowest.join(", ")));
        s.push_str(&format!(
            "case errors: {} ({} caught panics below the campaign)\n",
            self.case_errors, self.solver_panics
        ));
        for m in &self.case_error_messages {
            s.push_str(&format!("  {m}\n"));
        }
        if !self.failure_messages.is_empty() {
            s.push_str("first failures to compute a truth:\n");
            for m in &self.failure_messages {
                s.push_str(&format!("  {m}\n"));
            }
        }
        s
    }
}

/// One row of the ratio table.
fn metric_row(m: &MetricSummary) -> String {
    let q = |i: usize| {
        m.quantiles
            .get(i)
            .map(|v| format!("{v:9.4}"))
            .unwrap_or_else(|| format!("{:>9}", "-"))
    };
    format!(
        "{:<46} {:>4} {:>6} {:>5} {} {} {} {} {} {} {} {:9.4}  {}/{}/{}\n",
        m.name,
        m.side.name(),
        m.count,
        m.wrong_side,
        q(0),
        q(1),
        q(2),
        q(3),
        q(4),
        q(5),
        q(6),
        m.mean,
        m.degenerate,
        m.sign_gap,
        m.failures
    )
}
