//! The campaign: how far are the paper's bounds from the truth, on random instances?
//!
//! Each case draws a small scheduled system ($N\in\{2,3\}$ subsystems, $n_{x,i}\in\{1,2,3\}$,
//! $n_u, n_y\in\{1,2\}$) from one of four **families**, every subsystem dissipative by
//! construction with a known storage $V_i = x^\top P_ix$ that is re-checked by
//! [`crate::kyp::check_certificate`] (Cholesky and an eigenvalue computation, no solver):
//!
//! | family | $(Q_i, S_i, R_i)$ | schedules |
//! |---|---|---|
//! | `general` | $Q_i\prec0$, a common $S$ of random rank, $R_i$ the smallest the storage allows plus a margin | pseudo-commuting with $S$, from random free blocks of eq. `eqn:scheduling_matrices_for_general_case` ([`crate::scheduling::construct`]) |
//! | `osp` | $(-\varepsilon_iI, \tfrac12I, 0)$ | $\Phi_{u,i} = \Phi_{y,i}^\top$ random, or the base case $s_i(t)I$ |
//! | `isp` | $(0, \tfrac12I, -\delta_iI)$ | as `osp` |
//! | `l2` | $(-I, 0, \gamma_i^2I)$ | free matrices, or the base case $s_i(t)I$ |
//!
//! Schedules are piecewise constant on a random grid; a case is **frozen** ($K = 1$ interval:
//! constant schedules) or **time-varying** ($K\in\{2,3,4\}$).
//!
//! **Frozen cases: the truth is computable.** With constant schedules $\bar{\mathcal G}$ is LTI,
//! $A = \operatorname{blkdiag}(A_i)$, $B = [B_i\Phi_{u,i}]_i$ (stacked),
//! $C = [\Phi_{y,i}C_i]_i$ (side by side), $D = \sum_i\Phi_{y,i}D_i\Phi_{u,i}$, and the best
//! index of that LTI system is a certified bracket from [`crate::kyp::indices::index`]. We
//! report $\text{certified}/\text{best}$ for
//! * $\varepsilon$ of Theorem 2 against `MaxQ` with Theorem 2's $S$ and $R$ (a certified
//!   $\varepsilon$ can only be smaller: expected ratio $\le 1$);
//! * $\delta$ of Lemma 3 (Theorem 2's $R = \delta I$) against `MinR` with Theorem 2's $Q$ and $S$
//!   (a certified $\delta$ can only be larger). $\delta$ may be negative, so the reported number
//!   is the *conservatism factor* $\delta/\delta^\star$ when both are positive and
//!   $\delta^\star/\delta$ when both are negative, expected $\ge1$ either way; a positive
//!   certified $\delta$ against a non-positive best is counted as a *sign gap*, not a ratio;
//! * the $\mathcal L_2$ gain implied by Theorem 1's and by Theorem 2's supply (see
//!   [`implied_gain`]) against `L2Gain` (expected $\ge 1$);
//! * for the special families, the Section V formulas: `eqn:QSR_epsilon_OSP` against `Osp`,
//!   `eqn:QSR_delta_ISP_not_strictly_active` and, in the base case, `eqn:ryans_delta_ISP`
//!   against `Isp`, and in the base case the [Forbes–Damaren] gain
//!   ([`crate::theorems::literature::forbes_damaren_gamma`]) against `L2Gain`.
//!
//! A certified value beyond the *other* side of the bracket (the frequency-domain or
//! Hamiltonian bound, which no dissipative supply can beat) is a **finding**: the bound claims
//! more than is true. It is reported with the case index, never hidden. A ratio slightly past 1
//! but inside the bracket only means the index's certified side was backed off; it is counted
//! separately.
//!
//! **Time-varying cases: a bound from the exact checker.** There is no LTI truth; instead the
//! exact checker ([`crate::checker::check`], every piecewise-constant input on the grid and
//! every $x_0$) is bisected on the quantity with the theorem's own storage, e.g. the largest
//! $\varepsilon$ for which $(-\varepsilon I, S, R)$ with $\tilde V = \sum_iV_i$ shows no
//! violation. That value is itself a lower bound on the best $\varepsilon$ over that input class
//! (the checker proves it), so $\varepsilon_{\rm thm}/\varepsilon_{\rm chk}$ *under*-states the
//! conservatism; its use is that it measures how much of the slack is in the theorem's
//! inequalities rather than in the storage. The theorem's own value must pass the checker;
//! if it does not, that is a finding. Bisection runs on the time-varying cases whose index is
//! a multiple of [`CHECKER_EVERY`] (stated in the output), the knob that keeps the campaign in
//! its time budget.
//!
//! **Head to head.** On the same instances, which of two bounds that the paper compares in
//! words is tighter: Theorem 1 vs Theorem 2 by their implied $\mathcal L_2$ gain (every case
//! where both apply), `eqn:ryans_delta_ISP` vs `eqn:QSR_delta_ISP_base_case` (ISP base case,
//! larger is tighter), and `eqn:QSR_finite_L2_scalar_scheduling_gamma` vs [Forbes–Damaren]
//! ($\mathcal L_2$ base case, smaller is tighter); ties within [`TIE_RTOL`].
//!
//! **Determinism.** Case $i$ draws from ChaCha8 seeded with `seed` on stream $i$: no generator
//! is shared between threads, results are collected and sorted by index before aggregation,
//! so the report (wall time aside) does not depend on the number of threads.

mod aggregate;
mod evaluate;
mod instances;
mod report;
mod run;
mod samples;

pub use run::{inside_case, run_campaign};

use std::collections::BTreeMap;

/// Errors of [`run_campaign`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// `cases` must be at least 1.
    #[error("cases must be at least 1, got {0}")]
    NoCases(usize),
    /// `threads` must be at least 1 when given.
    #[error("threads must be at least 1 when given, got 0")]
    NoThreads,
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    ThreadPool(String),
    /// More cases than [`MAX_CASES`] (their outcomes are held in memory).
    #[error("cases must be at most {max}, got {cases}")]
    TooManyCases { cases: usize, max: usize },
}

/// Largest number of cases of one campaign: every outcome is held in memory (about 150 bytes
/// each) and 10 000 cases take about 90 s on two cores.
pub const MAX_CASES: usize = 100_000;

/// Run the bisection with the exact checker on the time-varying cases whose index is a multiple
/// of `CHECKER_EVERY` (the checker bisection is the most expensive part of a case: with 1, all
/// of them, 200 cases cost 5.3 s of CPU on the shared machine against 2.8 s with 4).
pub const CHECKER_EVERY: usize = 4;

/// How many of the slowest cases a report names ([`CampaignReport::slowest_cases`]).
pub const SLOWEST_KEPT: usize = 5;

pub use crate::tolerance::{
    CAMPAIGN_BACKOFF_RTOL as BACKOFF_RTOL, CAMPAIGN_DEGENERATE_ATOL as DEGENERATE_ATOL,
    CAMPAIGN_TIE_RTOL as TIE_RTOL, CAMPAIGN_VIOLATION_ATOL as VIOLATION_ATOL,
    CAMPAIGN_VIOLATION_RTOL as VIOLATION_RTOL,
};

/// Halvings of the checker bisection (relative resolution $2^{-30}$ of the bracket).
pub const BISECTION_STEPS: usize = 30;

/// Doublings allowed when looking for a failing end of the bisection bracket; a quantity that
/// still passes after this many is reported as unbounded for the storage used.
pub const BISECTION_EXPANSIONS: usize = 40;

/// Which side of 1 a ratio must lie on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// certified/best $\le 1$ (a quantity to maximise: $\varepsilon$, ISP $\delta$).
    AtMostOne,
    /// certified/best $\ge 1$ (a quantity to minimise: $\gamma$, $R$).
    AtLeastOne,
}

impl Side {
    fn name(self) -> &'static str {
        match self {
            Side::AtMostOne => "<=1",
            Side::AtLeastOne => ">=1",
        }
    }
}

/// The distribution of one ratio over the campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct MetricSummary {
    /// `frozen/<family>/<quantity>` or `time_varying/<family>/<quantity>`.
    pub name: String,
    /// What is divided by what.
    pub description: &'static str,
    /// The side of 1 a correct certified bound lies on.
    pub side: Side,
    /// Ratios collected.
    pub count: usize,
    /// Ratios past 1 on the wrong side by more than [`BACKOFF_RTOL`] (each is also listed, or is
    /// a finding when it is past the bracket).
    pub wrong_side: usize,
    /// Cases with a best value too close to 0 for a ratio.
    pub degenerate: usize,
    /// $\delta$ only: certified $\delta > 0 \ge$ best.
    pub sign_gap: usize,
    /// Cases where the truth could not be computed (solver failure), with no ratio.
    pub failures: usize,
    /// Quantiles at [`QUANTILES`] (empty when `count == 0`).
    pub quantiles: Vec<f64>,
    /// Mean ratio (NaN when `count == 0`).
    pub mean: f64,
}

/// The quantile levels reported.
pub const QUANTILES: [f64; 7] = [0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 1.0];

/// Head-to-head counts of two bounds on the same cases.
#[derive(Debug, Clone, PartialEq)]
pub struct HeadToHead {
    pub name: &'static str,
    pub first: &'static str,
    pub second: &'static str,
    /// Cases where both bounds were computed.
    pub comparable: usize,
    pub first_tighter: usize,
    pub second_tighter: usize,
    pub ties: usize,
}

/// A certified value on the wrong side of the truth, or a theorem claim the checker rejects.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub case: usize,
    pub metric: String,
    pub certified: f64,
    /// The bracket of the truth (frozen) or the checker's verdict (time-varying).
    pub detail: String,
}

/// How long one case took (wall time on its worker thread).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaseTime {
    pub case: usize,
    pub seconds: f64,
}

/// The result of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignReport {
    pub cases: usize,
    pub seed: u64,
    /// Threads used (not part of the JSON, which must not depend on it).
    pub threads: usize,
    pub wall_time_s: f64,
    /// The slowest cases, slowest first (at most [`SLOWEST_KEPT`]): where a campaign spends its
    /// time. Timing, like the wall time: it varies from run to run.
    pub slowest_cases: Vec<CaseTime>,
    pub frozen_cases: usize,
    pub time_varying_cases: usize,
    /// Time-varying cases on which the checker bisection ran.
    pub checker_cases: usize,
    /// Cases per family.
    pub families: BTreeMap<&'static str, usize>,
    /// Base-case (scalar schedule) cases.
    pub base_cases: usize,
    /// Base-case cases per family that were evaluated without a case error (the cases on which
    /// the literature head-to-heads are comparable).
    pub base_cases_evaluated: BTreeMap<&'static str, usize>,
    /// Cases of the families where Theorems 1 and 2 can both apply (Q_i ≺ 0 and a common S:
    /// `general`, `osp`, `l2`) evaluated without a case error.
    pub theorem1_theorem2_candidates: usize,
    pub metrics: Vec<MetricSummary>,
    pub head_to_head: Vec<HeadToHead>,
    pub findings: Vec<Finding>,
    /// Corollary 1's case over all cases, and how many were inconsistent with the computed $\delta$.
    pub corollary1_cases: BTreeMap<&'static str, usize>,
    pub corollary1_inconsistent: usize,
    /// Cases that could not be generated or evaluated at all (with the first messages).
    pub case_errors: usize,
    pub case_error_messages: Vec<String>,
    /// Of the case errors, those that were a panic below the campaign (caught).
    pub solver_panics: usize,
    /// The first messages of metric failures (the truth could not be computed).
    pub failure_messages: Vec<String>,
}

/// The $\mathcal L_2$ gain implied by a supply $(-aI, S, bI)$, $a > 0$: with
/// $\sigma = \|S\|_2$, $w \le -a|y|^2 + 2\sigma|y||u| + b|u|^2 \le k(\gamma^2|u|^2 - |y|^2)$ for some
/// $k\in(0,a)$ iff $(a-k)(k\gamma^2 - b)\ge\sigma^2$; maximising over $k$ gives
/// $a\gamma^2 - 2\sigma\gamma - b\ge0$, i.e. $\gamma = (\sigma + \sqrt{\sigma^2 + ab})/a$ (for
/// $\sigma = 0$, $\sqrt{b/a}$; for OSP $(-\varepsilon, \tfrac12, 0)$, $1/\varepsilon$ as the
/// paper says). `None` when $a \le 0$.
pub fn implied_gain(a: f64, sigma: f64, b: f64) -> Option<f64> {
    if !(a > 0.0) {
        return None;
    }
    Some((sigma + (sigma * sigma + a * b).max(0.0).sqrt()) / a)
}
/// Progress observer of [`run_campaign`]: called with (cases done, cases in all) as cases
/// finish, from the worker threads.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);
