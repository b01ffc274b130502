//! The campaign loop: each case on its own ChaCha8 stream, in parallel, a panic below a case
//! turned into a case error.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::aggregate::aggregate;
use super::evaluate::{evaluate, CaseOutcome};
use super::instances::draw_case;
use super::{CampaignError, CampaignReport, Progress, CHECKER_EVERY, MAX_CASES};

thread_local! {
    /// Set while a campaign case runs on this thread: the panic hook stays quiet there.
    static IN_CASE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// One case, with any panic from below (the SDP solver can panic on a numerically hard
/// problem) turned into a case error: a campaign never panics.
fn run_case(seed: u64, index: usize) -> CaseOutcome {
    IN_CASE.with(|c| c.set(true));
    let t0 = Instant::now();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_case_inner(seed, index)));
    IN_CASE.with(|c| c.set(false));
    let seconds = t0.elapsed().as_secs_f64();
    let mut out = r.unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_else(|| "unknown".into());
        CaseOutcome {
            index,
            error: Some(format!(
                "case {index}: panic below the campaign (solver): {msg}"
            )),
            panicked: true,
            ..Default::default()
        }
    });
    out.seconds = seconds;
    out
}

/// Draw case `index` from its own stream of `seed` and evaluate it.
fn run_case_inner(seed: u64, index: usize) -> CaseOutcome {
    let mut out = CaseOutcome {
        index,
        ..Default::default()
    };
    let mut g = ChaCha8Rng::seed_from_u64(seed);
    g.set_stream(index as u64);
    let frozen = g.gen_bool(0.5);
    out.frozen = frozen;
    let case = match draw_case(&mut g, frozen) {
        Ok(c) => c,
        Err(e) => {
            out.error = Some(format!("case {index}: generation: {e}"));
            return out;
        }
    };
    out.family = Some(case.family);
    out.base_case = case.base_case;
    out.checker = !frozen && index % CHECKER_EVERY == 0;
    if let Err(e) = evaluate(&case, &mut out) {
        out.error = Some(format!("case {index}: {e}"));
    }
    out
}

/// Whether the current thread is inside a campaign case: a panic there is caught and
/// reported as a case error, so a binary's panic hook may keep it off stderr.
pub fn inside_case() -> bool {
    IN_CASE.with(|c| c.get())
}

/// Run a campaign of `cases` random instances from `seed` on `threads` threads (the global
/// rayon pool when `None`), reporting progress to `progress` when given. The library neither
/// prints nor touches process-wide state: a panic inside a case is caught ([`inside_case`]).
///
/// # Errors
/// No cases, too many cases ([`MAX_CASES`]), zero threads, or a thread pool that cannot be built.
pub fn run_campaign(
    cases: usize,
    seed: u64,
    threads: Option<usize>,
    progress: Option<Progress<'_>>,
) -> Result<CampaignReport, CampaignError> {
    if cases == 0 {
        return Err(CampaignError::NoCases(cases));
    }
    if cases > MAX_CASES {
        return Err(CampaignError::TooManyCases {
            cases,
            max: MAX_CASES,
        });
    }
    if threads == Some(0) {
        return Err(CampaignError::NoThreads);
    }
    let start = Instant::now();
    let (mut outcomes, used) = run_all(cases, seed, threads, progress)?;
    outcomes.sort_by_key(|o| o.index);
    let mut report = aggregate(cases, seed, outcomes);
    report.threads = used;
    report.wall_time_s = start.elapsed().as_secs_f64();
    Ok(report)
}

/// Every case, in parallel on `threads` threads (the global pool when `None`); the outcomes in
/// completion order and the number of threads used.
fn run_all(
    cases: usize,
    seed: u64,
    threads: Option<usize>,
    progress: Option<Progress<'_>>,
) -> Result<(Vec<CaseOutcome>, usize), CampaignError> {
    let done = std::sync::atomic::AtomicUsize::new(0);
    let work = || -> (Vec<CaseOutcome>, usize) {
        let v = (0..cases)
            .into_par_iter()
            .map(|i| {
                let o = run_case(seed, i);
                let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                if let Some(report) = progress {
                    report(k, cases);
                }
                o
            })
            .collect();
        (v, rayon::current_num_threads())
    };
    Ok(match threads {
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| CampaignError::ThreadPool(e.to_string()))?
            .install(work),
        None => work(),
    })
}
