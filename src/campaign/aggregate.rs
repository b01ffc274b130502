//! Aggregation of the case outcomes into a [`CampaignReport`]: counts, ratio quantiles,
//! head-to-head tallies and the first messages.

use std::collections::BTreeMap;

use super::evaluate::{CaseOutcome, H2h};
use super::instances::Family;
use super::samples::Sample;
use super::{
    CampaignReport, CaseTime, Finding, HeadToHead, MetricSummary, Side, BACKOFF_RTOL, QUANTILES,
    SLOWEST_KEPT,
};

/// The head-to-heads, by the index a case records: (name, first bound, second bound).
const HEAD_TO_HEAD: [(&str, &str, &str); 3] = [
    ("theorem1_vs_theorem2_gamma", "theorem1", "theorem2"),
    (
        "ryan_vs_base_case_isp_delta",
        "eqn:ryans_delta_ISP",
        "eqn:QSR_delta_ISP_base_case",
    ),
    (
        "theorem2_vs_forbes_damaren_gamma",
        "eqn:QSR_finite_L2_scalar_scheduling_gamma",
        "Forbes_Damaren",
    ),
];

/// How many case-error and failure messages are kept.
const MESSAGES_KEPT: usize = 10;

/// The samples of one metric over the campaign.
struct Collected {
    description: &'static str,
    side: Side,
    ratios: Vec<f64>,
    degenerate: usize,
    sign_gap: usize,
    failures: usize,
}

/// The running totals over the outcomes, in case order.
#[derive(Default)]
struct Tally {
    families: BTreeMap<&'static str, usize>,
    collected: BTreeMap<String, Collected>,
    h2h: Vec<HeadToHead>,
    findings: Vec<Finding>,
    corollary1_cases: BTreeMap<&'static str, usize>,
    corollary1_inconsistent: usize,
    case_errors: usize,
    msgs: Vec<String>,
    solver_panics: usize,
    failure_messages: Vec<String>,
    base_eval: BTreeMap<&'static str, usize>,
    t12: usize,
    frozen: usize,
    checker: usize,
    base: usize,
    times: Vec<CaseTime>,
}

/// The report of `outcomes` (sorted by case index); threads and wall time are the caller's.
pub(super) fn aggregate(cases: usize, seed: u64, outcomes: Vec<CaseOutcome>) -> CampaignReport {
    let mut t = Tally {
        h2h: HEAD_TO_HEAD
            .iter()
            .map(|(n, a, b)| HeadToHead {
                name: n,
                first: a,
                second: b,
                comparable: 0,
                first_tighter: 0,
                second_tighter: 0,
                ties: 0,
            })
            .collect(),
        ..Tally::default()
    };
    for o in outcomes {
        t.add(o);
    }
    // Slowest first; ties (equal times) in case order, so the order is a function of the times.
    t.times
        .sort_by(|a, b| b.seconds.total_cmp(&a.seconds).then(a.case.cmp(&b.case)));
    t.times.truncate(SLOWEST_KEPT);
    CampaignReport {
        cases,
        seed,
        threads: 0,
        wall_time_s: 0.0,
        slowest_cases: t.times,
        frozen_cases: t.frozen,
        time_varying_cases: cases - t.frozen,
        checker_cases: t.checker,
        families: t.families,
        base_cases: t.base,
        base_cases_evaluated: t.base_eval,
        theorem1_theorem2_candidates: t.t12,
        metrics: t.collected.into_iter().map(summary).collect(),
        head_to_head: t.h2h,
        findings: t.findings,
        corollary1_cases: t.corollary1_cases,
        corollary1_inconsistent: t.corollary1_inconsistent,
        case_errors: t.case_errors,
        case_error_messages: t.msgs,
        solver_panics: t.solver_panics,
        failure_messages: t.failure_messages,
    }
}

impl Tally {
    fn add(&mut self, o: CaseOutcome) {
        self.frozen += o.frozen as usize;
        self.checker += o.checker as usize;
        self.base += o.base_case as usize;
        self.times.push(CaseTime {
            case: o.index,
            seconds: o.seconds,
        });
        if let Some(f) = o.family {
            *self.families.entry(f.name()).or_insert(0) += 1;
            if o.error.is_none() {
                if o.base_case {
                    *self.base_eval.entry(f.name()).or_insert(0) += 1;
                }
                self.t12 += (f != Family::Isp) as usize;
            }
        }
        if let Some((c, ok)) = o.corollary {
            *self.corollary1_cases.entry(c).or_insert(0) += 1;
            self.corollary1_inconsistent += (!ok) as usize;
        }
        self.solver_panics += o.panicked as usize;
        if let Some(e) = o.error {
            self.case_errors += 1;
            if self.msgs.len() < MESSAGES_KEPT {
                self.msgs.push(e);
            }
        }
        for (name, desc, side, s) in o.samples {
            self.add_sample(o.index, name, desc, side, s);
        }
        for (k, v) in o.h2h {
            let h = &mut self.h2h[k];
            h.comparable += 1;
            match v {
                H2h::First => h.first_tighter += 1,
                H2h::Second => h.second_tighter += 1,
                H2h::Tie => h.ties += 1,
            }
        }
        self.findings.extend(o.findings);
    }

    fn add_sample(&mut self, case: usize, name: String, desc: &'static str, side: Side, s: Sample) {
        let name_for_msg = name.clone();
        let e = self.collected.entry(name).or_insert(Collected {
            description: desc,
            side,
            ratios: Vec::new(),
            degenerate: 0,
            sign_gap: 0,
            failures: 0,
        });
        match s {
            Sample::Ratio(r) => e.ratios.push(r),
            Sample::Degenerate => e.degenerate += 1,
            Sample::SignGap => e.sign_gap += 1,
            Sample::Failure(m) => {
                e.failures += 1;
                if self.failure_messages.len() < MESSAGES_KEPT {
                    self.failure_messages
                        .push(format!("case {case}: {name_for_msg}: {m}"));
                }
            }
        }
    }
}

/// The distribution of one metric's ratios.
fn summary((name, c): (String, Collected)) -> MetricSummary {
    let mut v = c.ratios;
    let mean = if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    };
    let wrong = v.iter().filter(|&&r| wrong_side(c.side, r)).count();
    v.sort_by(|a, b| a.total_cmp(b));
    let quantiles = if v.is_empty() {
        vec![]
    } else {
        QUANTILES.iter().map(|&q| quantile(&v, q)).collect()
    };
    MetricSummary {
        name,
        description: c.description,
        side: c.side,
        count: v.len(),
        wrong_side: wrong,
        degenerate: c.degenerate,
        sign_gap: c.sign_gap,
        failures: c.failures,
        quantiles,
        mean,
    }
}

/// Linear interpolation between the order statistics of `sorted` (non-empty).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    let frac = pos - lo as f64;
    sorted[lo] + (sorted[hi] - sorted[lo]) * frac
}

/// Whether ratio `r` is past 1 on the wrong side by more than the index's back-off.
fn wrong_side(side: Side, r: f64) -> bool {
    match side {
        Side::AtMostOne => r > 1.0 + BACKOFF_RTOL,
        Side::AtLeastOne => r < 1.0 - BACKOFF_RTOL,
    }
}
