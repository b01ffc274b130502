//! The simulations of the pipeline and what is measured along them: the four closed-loop runs
//! (in parallel when asked), the dissipation inequality along a run, the frozen final-point
//! linearization, and the figures.

use std::time::Instant;

use nalgebra::DMatrix;

use super::PipelineOptions;
use crate::robot::certificates::LinearSchedule;
use crate::robot::closed_loop::{
    simulate, ClosedLoopResult, ScheduledSubcontroller, SimulationConfig,
};
use crate::robot::configuration::Configuration;
use crate::robot::linearization::to_dmatrix;
use crate::robot::manipulator::b_hat;
use crate::robot::synthesis::SynthesizedSubcontroller;
use crate::robot::trajectory::scheduling_signals;
use crate::robot::RobotError;
use crate::supply::{Interpolation, SupplyRate};

/// Scheduled subcontrollers for the simulation from unit-signal matrices.
pub(super) fn scheduled(
    synth: &[SynthesizedSubcontroller],
    lin: &[LinearSchedule],
) -> Result<Vec<ScheduledSubcontroller<'static>>, RobotError> {
    synth
        .iter()
        .zip(lin)
        .map(|(s, l)| {
            let (lu, ly) = (l.clone(), l.clone());
            Ok(ScheduledSubcontroller {
                controller: s.subcontroller()?,
                phi_u: Box::new(move |t| to_dmatrix(&lu.phi_u(scheduling_signals(t)))),
                phi_y: Box::new(move |t| to_dmatrix(&ly.phi_y(scheduling_signals(t)))),
            })
        })
        .collect()
}

/// A simulated run with what its dissipation check needs.
pub(super) struct Run {
    pub(super) name: Configuration,
    pub(super) result: Result<ClosedLoopResult, RobotError>,
    pub(super) seconds: f64,
}

/// One simulation, timed; its error names the configuration.
fn simulate_named(
    name: Configuration,
    config: &SimulationConfig,
    controllers: &[ScheduledSubcontroller<'_>],
) -> Run {
    let t = Instant::now();
    let result = simulate(config, controllers).map_err(|e| RobotError::Pipeline {
        step: format!("closed-loop simulation of configuration `{name}`"),
        reason: e.to_string(),
    });
    Run {
        name,
        result,
        seconds: t.elapsed().as_secs_f64(),
    }
}

/// $\int|f|$ by the trapezoidal rule on the samples `t`.
pub(super) fn trapezoid_abs(t: &[f64], f: impl Fn(usize) -> f64) -> f64 {
    (0..t.len().saturating_sub(1))
        .map(|k| 0.5 * (t[k + 1] - t[k]) * (f(k).abs() + f(k + 1).abs()))
        .sum()
}

/// The dissipation margin of a run for the supply `supply` and storages `p` (one per
/// subcontroller state in the run).
/// Returns (worst margin, its time, scale, final margin).
///
/// # Errors
/// [`RobotError::Pipeline`] when the supply integral cannot be computed or the number of storages
/// does not match the subcontrollers.
pub fn dissipation_margin(
    result: &ClosedLoopResult,
    supply: &SupplyRate,
    p: &[&DMatrix<f64>],
) -> Result<(f64, f64, f64, f64), RobotError> {
    let step = "dissipation margin";
    let v: Vec<Vec<f64>> = result
        .theta_d_dot
        .iter()
        .zip(&result.q_dot)
        .map(|(a, b)| (a - b).as_slice().to_vec())
        .collect();
    let y: Vec<Vec<f64>> = result.u_bar.iter().map(|u| u.as_slice().to_vec()).collect();
    let w = supply
        .supply_integral(&result.t, &v, &y, Interpolation::PiecewiseLinear)
        .map_err(|e| RobotError::Pipeline {
            step: step.into(),
            reason: e.to_string(),
        })?;
    if p.len() != result.controller_states.len() {
        return Err(RobotError::Pipeline {
            step: step.into(),
            reason: format!(
                "{} storages for {} subcontrollers",
                p.len(),
                result.controller_states.len()
            ),
        });
    }
    let storage = |k: usize| -> f64 {
        p.iter()
            .zip(&result.controller_states)
            .map(|(pi, xs)| {
                let x = DMatrix::from_column_slice(6, 1, xs[k].as_slice());
                (x.transpose() * *pi * &x)[(0, 0)]
            })
            .sum()
    };
    let v0 = storage(0);
    let (mut worst, mut worst_t, mut vmax, mut wmax, mut last) =
        (f64::INFINITY, 0.0, 0.0_f64, 0.0_f64, 0.0);
    for k in 0..result.t.len() {
        let vk = storage(k);
        let m = w[k] - (vk - v0);
        last = m;
        vmax = vmax.max(vk);
        wmax = wmax.max(w[k].abs());
        if m < worst {
            worst = m;
            worst_t = result.t[k];
        }
    }
    Ok((worst, worst_t, vmax + wmax + f64::MIN_POSITIVE, last))
}

/// Spectral abscissa of the loop linearized about the final point with the schedules at
/// $t = $ `t_final` (`lin` = `None`: one unscheduled subcontroller).
pub(super) fn final_point_abscissa(
    config: &SimulationConfig,
    synth: &[&SynthesizedSubcontroller],
    lin: Option<&[LinearSchedule]>,
) -> f64 {
    let t = config.t_final;
    let q = config.trajectory.theta_d(t);
    let params = config.plant.params();
    let m_inv = match params.mass_matrix(&q).try_inverse() {
        Some(m) => to_dmatrix(&m),
        None => return f64::NAN,
    };
    let kp = to_dmatrix(&config.plant.kp());
    let d = to_dmatrix(&params.damping_matrix());
    let bh = to_dmatrix(&b_hat());
    let s = scheduling_signals(t);
    let n = 6 + 6 * synth.len();
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 3), (3, 3))
        .copy_from(&DMatrix::identity(3, 3));
    a.view_mut((3, 0), (3, 3)).copy_from(&(-&m_inv * &kp));
    a.view_mut((3, 3), (3, 3)).copy_from(&(-&m_inv * &d));
    for (i, sc) in synth.iter().enumerate() {
        let (pu, py) = match lin {
            Some(l) => (to_dmatrix(&l[i].phi_u(s)), to_dmatrix(&l[i].phi_y(s))),
            None => (DMatrix::identity(3, 3), DMatrix::identity(2, 2)),
        };
        let o = 6 + 6 * i;
        a.view_mut((3, o), (3, 6))
            .copy_from(&(&m_inv * &bh * &py * &sc.k));
        a.view_mut((o, o), (6, 6)).copy_from(&sc.a_c);
        a.view_mut((o, 3), (6, 3)).copy_from(&(-&sc.b_c * &pu));
    }
    crate::linalg::eigenvalues(&a)
        .map(|e| e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
        .unwrap_or(f64::NAN)
}

/// Run every configuration's simulation, on one thread each when `parallel`; a panicking
/// thread is reported as that configuration's error.
pub(super) fn simulate_all(
    sets: &[(Configuration, Vec<ScheduledSubcontroller<'static>>)],
    sim: &SimulationConfig,
    parallel: bool,
) -> Vec<Run> {
    if !parallel {
        return sets
            .iter()
            .map(|(name, c)| simulate_named(*name, sim, c))
            .collect();
    }
    std::thread::scope(|scope| {
        let handles: Vec<_> = sets
            .iter()
            .map(|(name, c)| scope.spawn(move || simulate_named(*name, sim, c)))
            .collect();
        handles
            .into_iter()
            .zip(sets)
            .map(|(h, (name, _))| {
                h.join().unwrap_or_else(|_| Run {
                    name: *name,
                    result: Err(RobotError::Pipeline {
                        step: format!("simulation thread of `{name}`"),
                        reason: "panicked".into(),
                    }),
                    seconds: 0.0,
                })
            })
            .collect()
    })
}

/// The SVG figures when `options.figures_dir` is set (feature `figures`).
#[cfg(feature = "figures")]
pub(super) fn write_figures(
    options: &PipelineOptions,
    runs: &[Run],
    sim: &SimulationConfig,
) -> Result<Vec<String>, RobotError> {
    let Some(dir) = &options.figures_dir else {
        return Ok(Vec::new());
    };
    let ok: Vec<(&str, &ClosedLoopResult)> = runs
        .iter()
        .filter_map(|r| r.result.as_ref().ok().map(|res| (r.name.key(), res)))
        .collect();
    Ok(crate::robot::figures::write_all(dir, &ok, sim)?
        .into_iter()
        .map(|p| p.display().to_string())
        .collect())
}

/// Without the feature `figures` no figure can be drawn: asking for them is an error.
#[cfg(not(feature = "figures"))]
pub(super) fn write_figures(
    options: &PipelineOptions,
    _: &[Run],
    _: &SimulationConfig,
) -> Result<Vec<String>, RobotError> {
    match &options.figures_dir {
        Some(dir) => Err(RobotError::Pipeline {
            step: format!("figures in {}", dir.display()),
            reason: "built without the feature `figures`".into(),
        }),
        None => Ok(Vec::new()),
    }
}
