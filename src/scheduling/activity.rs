//! Active and strongly active schedules (Definition "Active Scheduling Matrices") and the sets
//! $\mathcal{F}_j(t) = \{i : \operatorname{rank}\Phi_{j,i}(t) = n_j\}$ (eq. `eqn:Fj(t)`).
//!
//! Ranks are decided by [`SCHEDULE_RANK_RTOL`]: a singular value counts as zero when it is at
//! most `SCHEDULE_RANK_RTOL`$\cdot\max(\|\Phi\|_2, 1)\cdot n$.
//!
//! On sampled schedules the decision is exact (the schedule takes finitely many values). On
//! polynomial or closure schedules it is made on an evaluation grid: `exact = false`. Strong
//! activity on such schedules is certified separately by the lower bound of
//! [`super::bounds::nu_bar_sum`] being positive.

use nalgebra::DMatrix;

use super::bounds::BoundSettings;
use super::grid::{sampled_values, scan, SvScratch};
use super::schedule::Schedule;
use super::ScheduleError;
use crate::linalg::{norm2, singular_values, sv_bounds};
use crate::tolerance::{scaled, SCHEDULE_RANK_RTOL};

/// Numerical rank of a scheduling matrix (see the module doc for the tolerance).
pub fn numerical_rank(m: &DMatrix<f64>) -> usize {
    let tol = scaled(
        SCHEDULE_RANK_RTOL,
        norm2(m).max(1.0),
        m.nrows().max(m.ncols()),
    );
    singular_values(m).iter().filter(|&&v| v > tol).count()
}

/// [`numerical_rank`] with one allocation-free Jacobi SVD (σ_max is the first singular value).
fn numerical_rank_with(m: &DMatrix<f64>, sc: &mut SvScratch) -> usize {
    // Decided by cheap bounds when they suffice: zero, or σ_min above the largest tolerance.
    let (_, hi, lo_min) = sv_bounds(m);
    if hi == 0.0 {
        return 0;
    }
    // Scheduling matrices are square (`SampledSchedule::new` checks it), so σ_min bounds
    // the rank.
    debug_assert_eq!(m.nrows(), m.ncols());
    if lo_min > scaled(SCHEDULE_RANK_RTOL, hi.max(1.0), m.nrows()) {
        return m.nrows();
    }
    let sv = sc.svals(m);
    let tol = scaled(
        SCHEDULE_RANK_RTOL,
        sv.first().copied().unwrap_or(0.0).max(1.0),
        m.nrows().max(m.ncols()),
    );
    sv.iter().filter(|&&v| v > tol).count()
}

/// $\mathcal{F}_j(t)$: indices of the full-rank matrices among `phis` (all $n\times n$).
pub fn full_rank_set(phis: &[&DMatrix<f64>]) -> Vec<usize> {
    phis.iter()
        .enumerate()
        .filter(|(_, m)| m.nrows() == m.ncols() && numerical_rank(m) == m.nrows())
        .map(|(i, _)| i)
        .collect()
}

/// Activity of a family of schedules $\Phi_{j,1..N}$.
#[derive(Debug, Clone, PartialEq)]
pub struct Activity {
    /// $\forall t\ \exists i: \Phi_{j,i}(t) \ne 0$.
    pub active: bool,
    /// $\forall t: \mathcal{F}_j(t) \ne \varnothing$.
    pub strongly_active: bool,
    /// A time at which every matrix is zero, if any.
    pub inactive_at: Option<f64>,
    /// A time at which no matrix is full rank, if any.
    pub not_strongly_active_at: Option<f64>,
    /// Decided for all $t$ (every schedule sampled) rather than on an evaluation grid.
    pub exact: bool,
}

impl Activity {
    /// Record what was seen at time `t`; the first violating time of each property is kept.
    fn record(&mut self, t: f64, any_nonzero: bool, any_full: bool) {
        if !any_nonzero && self.inactive_at.is_none() {
            self.active = false;
            self.inactive_at = Some(t);
        }
        if !any_full && self.not_strongly_active_at.is_none() {
            self.strongly_active = false;
            self.not_strongly_active_at = Some(t);
        }
    }
}

/// Decide active / strongly active for schedules on one horizon.
pub fn activity(
    schedules: &[&Schedule],
    settings: &BoundSettings,
) -> Result<Activity, ScheduleError> {
    if schedules.is_empty() {
        return Err(ScheduleError::Parameter {
            name: "schedules",
            reason: "needs at least one schedule".into(),
        });
    }
    let mut out = Activity {
        active: true,
        strongly_active: true,
        inactive_at: None,
        not_strongly_active_at: None,
        exact: true,
    };
    if let (Some(vals), Schedule::Sampled(first)) = (sampled_values(schedules), schedules[0]) {
        // Sampled on one grid: one rank per matrix per interval (both ends of a cell carry the
        // same sample; the old scan reported the left end first, so does this).
        let mut sc = SvScratch::default();
        for k in 0..vals[0].len() {
            if out.inactive_at.is_some() && out.not_strongly_active_at.is_some() {
                break;
            }
            let (mut any_nonzero, mut any_full) = (false, false);
            for v in &vals {
                let m = &v[k];
                let r = numerical_rank_with(m, &mut sc);
                any_nonzero |= r > 0;
                any_full |= r == m.nrows();
                if any_nonzero && any_full {
                    break;
                }
            }
            let t = first.times()[k];
            out.record(t, any_nonzero, any_full);
        }
        return Ok(out);
    }
    scan(schedules, settings.cells_per_piece, |cell| {
        out.exact &= cell.exact;
        for (t, vals) in [(cell.a, &cell.at_a), (cell.b, &cell.at_b)] {
            let any_nonzero = vals.iter().any(|m| numerical_rank(m) > 0);
            let any_full = vals.iter().any(|m| numerical_rank(m) == m.nrows());
            out.record(t, any_nonzero, any_full);
        }
        Ok(())
    })?;
    Ok(out)
}
