//! The evaluation grids shared by the bounds, the activity test and the pseudo-commutation
//! test: the union of the break points of schedules on one horizon, the cells of a certified
//! scan over it (end-point values and derivative bounds), the sampled fast path, and reusable
//! singular-value buffers.

use nalgebra::DMatrix;

use super::schedule::Schedule;
use super::ScheduleError;
use crate::linalg::{singular_values_into, sv_bounds};
use crate::tolerance::BREAKPOINT_RTOL;

/// One cell of a scan: the schedules at both ends (as limits from inside the cell) and
/// derivative bounds on it.
pub(crate) struct Cell {
    pub a: f64,
    pub b: f64,
    pub at_a: Vec<DMatrix<f64>>,
    pub at_b: Vec<DMatrix<f64>>,
    pub lips: Vec<f64>,
    /// Every schedule is constant on the cell.
    pub exact: bool,
}

impl Cell {
    pub(crate) fn half(&self) -> f64 {
        0.5 * (self.b - self.a)
    }
}

/// Visit the cells of schedules sharing one horizon: each interval of the union of their
/// break points cut into `cells_per_piece` cells (one where every schedule is constant).
pub(crate) fn scan(
    schedules: &[&Schedule],
    cells_per_piece: usize,
    mut visit: impl FnMut(&Cell) -> Result<(), ScheduleError>,
) -> Result<(), ScheduleError> {
    if schedules.is_empty() {
        return Ok(());
    }
    if cells_per_piece == 0 {
        return Err(ScheduleError::Parameter {
            name: "cells_per_piece",
            reason: "must be ≥ 1".into(),
        });
    }
    // Fast path: sampled schedules on one grid, streamed without allocating a grid.
    if let Some(first) = sampled_common_grid(schedules) {
        let k = first.len() - 1;
        for idx in 0..k {
            let vals: Vec<DMatrix<f64>> = schedules
                .iter()
                .map(|s| match s {
                    Schedule::Sampled(x) => x.values()[idx].clone(),
                    _ => unreachable!("checked by sampled_common_grid"),
                })
                .collect();
            visit(&Cell {
                a: first[idx],
                b: first[idx + 1],
                at_a: vals.clone(),
                at_b: vals,
                lips: vec![0.0; schedules.len()],
                exact: true,
            })?;
        }
        return Ok(());
    }
    let grid = union_grid(schedules)?;
    for w in grid.windows(2) {
        let constant = schedules.iter().all(|s| s.is_piecewise_constant());
        let m = if constant { 1 } else { cells_per_piece };
        for c in 0..m {
            let a = w[0] + (w[1] - w[0]) * c as f64 / m as f64;
            let b = if c + 1 == m {
                w[1]
            } else {
                w[0] + (w[1] - w[0]) * (c + 1) as f64 / m as f64
            };
            let mid = 0.5 * (a + b);
            let at_a = schedules
                .iter()
                .map(|s| s.eval_in_cell(a, mid))
                .collect::<Result<Vec<_>, _>>()?;
            let at_b = schedules
                .iter()
                .map(|s| s.eval_in_cell(b, mid))
                .collect::<Result<Vec<_>, _>>()?;
            let lips: Vec<f64> = schedules.iter().map(|s| s.derivative_bound(a, b)).collect();
            let exact = lips.iter().all(|&l| l == 0.0);
            visit(&Cell {
                a,
                b,
                at_a,
                at_b,
                lips,
                exact,
            })?;
        }
    }
    Ok(())
}

/// The common grid of sampled schedules (`None` if one is not sampled or the grids differ).
fn sampled_common_grid<'a>(schedules: &[&'a Schedule]) -> Option<&'a [f64]> {
    let mut grid: Option<&'a [f64]> = None;
    for s in schedules {
        match s {
            Schedule::Sampled(x) => match grid {
                None => grid = Some(x.times()),
                Some(g) if g == x.times() => {}
                Some(_) => return None,
            },
            _ => return None,
        }
    }
    grid
}

/// The samples of sampled schedules on one grid (`None` otherwise).
pub(crate) fn sampled_values<'a>(schedules: &[&'a Schedule]) -> Option<Vec<&'a [DMatrix<f64>]>> {
    sampled_common_grid(schedules)?;
    Some(
        schedules
            .iter()
            .map(|s| match s {
                Schedule::Sampled(x) => x.values(),
                _ => unreachable!("checked by sampled_common_grid"),
            })
            .collect(),
    )
}

/// Reused buffers for per-sample singular values.
#[derive(Default)]
pub(crate) struct SvScratch {
    work: Vec<f64>,
    pub out: Vec<f64>,
}

impl SvScratch {
    /// Singular values of `m`, decreasing, in `self.out`.
    pub fn svals(&mut self, m: &DMatrix<f64>) -> &[f64] {
        singular_values_into(m, &mut self.work, &mut self.out);
        &self.out
    }
    pub fn smax(&mut self, m: &DMatrix<f64>) -> f64 {
        self.svals(m).first().copied().unwrap_or(0.0)
    }
    pub fn smin(&mut self, m: &DMatrix<f64>) -> f64 {
        self.svals(m).last().copied().unwrap_or(0.0)
    }
    /// $\max_k\sigma_{\max}(\Phi_k)$; the exact SVD runs only where the cheap upper bound of
    /// [`sv_bounds`] exceeds the running maximum (the result equals the unpruned maximum).
    pub fn sup_smax(&mut self, ms: &[DMatrix<f64>]) -> f64 {
        let mut best = 0.0_f64;
        for m in ms {
            if sv_bounds(m).1 > best {
                best = best.max(self.smax(m));
            }
        }
        best
    }
    /// $\min_k\sigma_{\min}(\Phi_k)$, pruned by the lower bound of [`sv_bounds`].
    pub fn inf_smin(&mut self, ms: &[DMatrix<f64>]) -> f64 {
        let mut best = f64::INFINITY;
        for m in ms {
            if sv_bounds(m).2 < best {
                best = best.min(self.smin(m));
            }
        }
        best
    }
}

/// Sorted union of the break points of schedules that share one horizon.
pub(crate) fn union_grid(schedules: &[&Schedule]) -> Result<Vec<f64>, ScheduleError> {
    let (t0, t1) = schedules[0].horizon();
    let mut g: Vec<f64> = Vec::new();
    for s in schedules {
        let (a, b) = s.horizon();
        let differ = |x: f64, y: f64| (x - y).abs() > BREAKPOINT_RTOL * (1.0 + y.abs());
        if differ(a, t0) || differ(b, t1) {
            return Err(ScheduleError::Incompatible {
                reason: format!("horizons [{t0}, {t1}] and [{a}, {b}] differ"),
            });
        }
        g.extend(s.breakpoints());
    }
    g.sort_by(f64::total_cmp);
    g.dedup_by(|a, b| (*a - *b).abs() <= BREAKPOINT_RTOL * (1.0 + b.abs()));
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scheduling::{PolySchedule, SampledSchedule};
    use approx::relative_eq;

    /// Every cell visited, with its end values.
    fn cells(schedules: &[&Schedule], per_piece: usize) -> Vec<(f64, f64, f64, f64)> {
        let mut out = Vec::new();
        scan(schedules, per_piece, |c| {
            out.push((c.a, c.b, c.at_a[0][(0, 0)], c.at_b[0][(0, 0)]));
            Ok(())
        })
        .unwrap();
        out
    }

    /// The cells `scan` visits tile the horizon in order, $a_0 = t_0$, $b_i = a_{i+1}$,
    /// $b_{\rm last} = t_K$, each of positive length, with the first schedule's values at both
    /// ends: on one sampled grid (the fast path, one cell per sample interval) and on a
    /// polynomial schedule beside a sampled one (the union of break points, each interval cut
    /// into `per_piece` cells).
    #[test]
    fn the_cells_tile_the_horizon_with_their_end_values() {
        let times = vec![0.0, 0.5, 2.0, 3.0];
        let sampled =
            |s: &[f64]| Schedule::Sampled(SampledSchedule::scalar(times.clone(), s, 1).unwrap());
        let (s1, s2) = (sampled(&[1.0, -2.0, 4.0]), sampled(&[0.0, 1.0, 1.0]));
        // s(t) = 1 + t/2 on [0, 3] in one piece.
        let poly = Schedule::Polynomial(
            PolySchedule::scalar(vec![0.0, 3.0], &[vec![1.0, 0.5]], 1).unwrap(),
        );
        let fast = cells(&[&s1, &s2], 5);
        let mixed = cells(&[&poly, &s1], 4);
        assert_eq!((fast.len(), mixed.len()), (3, 12));
        for (cs, first, last) in [(&fast, 0.0, 3.0), (&mixed, 0.0, 3.0)] {
            assert!(relative_eq!(cs[0].0, first) && relative_eq!(cs[cs.len() - 1].1, last));
            assert!(cs.iter().all(|c| c.0 < c.1), "{cs:?}");
            assert!(
                cs.windows(2).all(|p| relative_eq!(p[0].1, p[1].0)),
                "{cs:?}"
            );
        }
        for (c, want) in fast.iter().zip([1.0, -2.0, 4.0]) {
            assert!(relative_eq!(c.2, want) && relative_eq!(c.3, want), "{c:?}");
        }
        for c in &mixed {
            assert!(
                relative_eq!(c.2, 1.0 + 0.5 * c.0) && relative_eq!(c.3, 1.0 + 0.5 * c.1),
                "{c:?}"
            );
        }
    }

    /// The union of break points merges points within `BREAKPOINT_RTOL`$\cdot(1 + |t|)$, an
    /// absolute floor near $t = 0$ and relative far from it: on $[-1, 1]$ the breaks $0$ and
    /// $5\cdot10^{-13}$ are one point, $0.5$ and $0.5 + 10^{-11}$ two; on $[0, 2\cdot10^{6}]$ the
    /// breaks $10^6$ and $10^6 + 10^{-7}$ are one.
    #[test]
    fn the_union_of_break_points_merges_within_the_stated_tolerance() {
        let sched = |times: Vec<f64>| {
            let k = times.len() - 1;
            Schedule::Sampled(SampledSchedule::scalar(times, &vec![1.0; k], 1).unwrap())
        };
        let (a, b) = (
            sched(vec![-1.0, 0.0, 0.5, 1.0]),
            sched(vec![-1.0, 5e-13, 0.5 + 1e-11, 1.0]),
        );
        let g = union_grid(&[&a, &b]).unwrap();
        assert_eq!(g.len(), 5, "{g:?}");
        let (c, d) = (
            sched(vec![0.0, 1e6, 2e6]),
            sched(vec![0.0, 1e6 + 1e-7, 2e6]),
        );
        assert_eq!(union_grid(&[&c, &d]).unwrap().len(), 3);
        // Horizons are one when their ends differ by at most the tolerance, the bound included:
        // a start at exactly 10⁻¹² (= BREAKPOINT_RTOL·(1 + 0)) is the start 0, one at 2·10⁻¹² is not.
        let e = sched(vec![BREAKPOINT_RTOL, 0.5, 1.0]);
        assert!(union_grid(&[&a, &sched(vec![-1.0, 1.0])]).is_ok());
        let f = sched(vec![0.0, 0.5, 1.0]);
        assert!(union_grid(&[&f, &e]).is_ok());
        let g = sched(vec![2.0 * BREAKPOINT_RTOL, 0.5, 1.0]);
        assert!(matches!(
            union_grid(&[&f, &g]),
            Err(ScheduleError::Incompatible { .. })
        ));
    }

    /// Sampled schedules share the fast path only on one grid: on two grids, with $\Phi_1 = 1$
    /// on $[0, 1), [1, 2)$ and $\Phi_2 = 0.5, 0.5, 3$ on $[0, 0.5), [0.5, 1.5), [1.5, 2)$, the
    /// samples are not paired by index (which would give $\sup\sum\sigma^2 = 1.25$): the
    /// supremum is $1 + 9 = 10$.
    #[test]
    fn only_one_grid_is_a_common_grid() {
        let s1 = Schedule::Sampled(
            SampledSchedule::scalar(vec![0.0, 1.0, 2.0], &[1.0, 1.0], 1).unwrap(),
        );
        let s2 = Schedule::Sampled(
            SampledSchedule::scalar(vec![0.0, 0.5, 1.5, 2.0], &[0.5, 0.5, 3.0], 1).unwrap(),
        );
        assert!(sampled_common_grid(&[&s1, &s2]).is_none());
        assert!(sampled_common_grid(&[&s2, &s2]).is_some());
        let b = crate::scheduling::sigma_bar_sum(&[&s1, &s2], &Default::default()).unwrap();
        assert!(relative_eq!(b.value, 10.0, max_relative = 1e-12), "{b:?}");
    }
}
