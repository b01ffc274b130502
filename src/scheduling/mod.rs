//! Scheduling matrices (paper: Section III, `sec:gain_scheduling_architecture`).
//!
//! * [`schedule`]: $\Phi(t)$ over a horizon $[t_0, t_K]$ as piecewise-constant samples,
//!   piecewise polynomials, or closures with a Lipschitz constant.
//! * [`pseudo_commute`]: Definition `def:pseudo_commutativity`, $\Phi_y^\top S = S\Phi_u$.
//! * [`construction`]: Lemma `lemma:AS_eq_SB` / eq. `eqn:scheduling_matrices_for_general_case`.
//! * [`mod@activity`]: active / strongly active schedules and the sets $\mathcal{F}_j(t)$ (`eqn:Fj(t)`).
//! * [`bounds`]: the suprema and infima of singular values the theorems use, certified.
//! * `grid` (internal): the union of break points and the certified cell scan they share.

pub mod activity;
pub mod bounds;
pub mod construction;
mod grid;
pub mod pseudo_commute;
pub mod schedule;

pub use activity::{activity, full_rank_set, numerical_rank, Activity};
pub use bounds::{
    nu_bar, nu_bar_sum, sigma_bar, sigma_bar_psi, sigma_bar_sum, Bound, BoundSettings,
};
pub use construction::{
    construct, free_entry_count, recover, solution_space_dimension, svd_factors, FreeBlocks,
    RankCase, SvdFactors,
};
pub use pseudo_commute::{pseudo_commutes, PseudoCommutation};
pub use schedule::{PolySchedule, SampledSchedule, Schedule};

/// Errors of the scheduling layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScheduleError {
    /// A matrix or scalar has a NaN or infinite entry.
    #[error("{name} has a non-finite entry (NaN or infinity)")]
    NonFinite { name: &'static str },
    /// A matrix has the wrong shape.
    #[error("{name} must be {expected_rows}×{expected_cols}, got {rows}×{cols}")]
    Shape {
        name: &'static str,
        expected_rows: usize,
        expected_cols: usize,
        rows: usize,
        cols: usize,
    },
    /// A time grid is not finite and strictly increasing, or too short.
    #[error("time grid {name}: {reason}")]
    Grid { name: &'static str, reason: String },
    /// Counts that must agree do not.
    #[error("{name}: expected {expected}, got {got}")]
    Count {
        name: &'static str,
        expected: usize,
        got: usize,
    },
    /// Schedules that are combined live on different horizons or dimensions.
    #[error("schedules are incompatible: {reason}")]
    Incompatible { reason: String },
    /// A parameter is out of range.
    #[error("parameter {name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    /// A certified sum of squares cannot be computed to full precision in doubles: the
    /// schedules' size is below [`SQUARES_MIN`](crate::tolerance::SQUARES_MIN) (their squares
    /// could underflow, and an underflowed supremum is too small to be an upper bound), or the
    /// sum overflowed.
    #[error(
        "{quantity}: the schedules' size {size:e} gives a sum of squares {value:e} outside the \
         range computed with full precision (sizes 0 or at least {min:e}, a finite sum); \
         rescale the schedules",
        min = crate::tolerance::SQUARES_MIN
    )]
    Range {
        quantity: &'static str,
        size: f64,
        value: f64,
    },
    /// A pair that must pseudo-commute does not.
    #[error(
        "the pair does not pseudo-commute with S: residual {residual:e} > tolerance {tolerance:e}"
    )]
    NotPseudoCommuting { residual: f64, tolerance: f64 },
}

pub(crate) fn check_finite(
    name: &'static str,
    m: &nalgebra::DMatrix<f64>,
) -> Result<(), ScheduleError> {
    if crate::linalg::all_finite(m) {
        Ok(())
    } else {
        Err(ScheduleError::NonFinite { name })
    }
}

pub(crate) fn check_grid(name: &'static str, t: &[f64]) -> Result<(), ScheduleError> {
    if t.len() < 2 {
        return Err(ScheduleError::Grid {
            name,
            reason: format!("needs at least two instants, got {}", t.len()),
        });
    }
    if !t.iter().all(|v| v.is_finite()) {
        return Err(ScheduleError::Grid {
            name,
            reason: "has a non-finite entry".into(),
        });
    }
    if let Some(k) = t.windows(2).position(|w| w[1] <= w[0]) {
        return Err(ScheduleError::Grid {
            name,
            reason: format!(
                "must be strictly increasing (t[{}] = {} ≥ t[{}] = {})",
                k,
                t[k],
                k + 1,
                t[k + 1]
            ),
        });
    }
    Ok(())
}
