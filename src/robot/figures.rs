//! SVG figures of Section VI: `fig:signals` (the scheduling signals of
//! `eq:scalar_scheduling_signals`), `fig:trajectory_comparison` (joint angles and rates of joints
//! 2 and 3 against $\theta_d$, $\dot\theta_d$), `fig:error_comparison` ($e_2, e_3, \dot e_2, \dot e_3$)
//! and `fig:torques_comparison` ($\tau_2, \tau_3$), for every configuration that completed.
//!
//! Curves are drawn every [`FIGURE_STRIDE`] output samples (10 ms): the signals are smooth on
//! that scale and the files stay small; the tables use every sample.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::closed_loop::{ClosedLoopResult, SimulationConfig};
use super::trajectory::scheduling_signals;
use super::RobotError;

/// Every how many output samples a point is drawn.
pub const FIGURE_STRIDE: usize = 10;
/// Figure size in pixels.
const SIZE: (u32, u32) = (1000, 700);

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

fn fig_err(name: &str, e: impl std::fmt::Display) -> RobotError {
    RobotError::Pipeline {
        step: format!("figure {name}"),
        reason: e.to_string(),
    }
}

/// One panel: named series of (t, value).
struct Panel {
    title: String,
    y_label: String,
    series: Vec<(String, RGBColor, Vec<(f64, f64)>)>,
}

fn range(panel: &Panel) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, _, pts) in &panel.series {
        for &(_, y) in pts {
            if y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let pad = 0.05 * (hi - lo).max(1e-9);
    (lo - pad, hi + pad)
}

/// Render one figure to an SVG string (in memory: the file is written atomically afterwards).
fn draw(
    name: &str,
    t_max: f64,
    panels: &[Panel],
    layout: (usize, usize),
) -> Result<String, RobotError> {
    let mut svg = String::new();
    draw_into(&mut svg, name, t_max, panels, layout)?;
    Ok(svg)
}

fn draw_into(
    svg: &mut String,
    name: &str,
    t_max: f64,
    panels: &[Panel],
    layout: (usize, usize),
) -> Result<(), RobotError> {
    let root = SVGBackend::with_string(svg, SIZE).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fig_err(name, e))?;
    let areas = root.split_evenly(layout);
    for (area, panel) in areas.iter().zip(panels) {
        let (lo, hi) = range(panel);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..t_max, lo..hi)
            .map_err(|e| fig_err(name, e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(panel.y_label.as_str())
            .draw()
            .map_err(|e| fig_err(name, e))?;
        for (label, color, pts) in &panel.series {
            let c = *color;
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(1)))
                .map_err(|e| fig_err(name, e))?
                .label(label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .draw()
            .map_err(|e| fig_err(name, e))?;
    }
    root.present().map_err(|e| fig_err(name, e))?;
    Ok(())
}

fn series(
    runs: &[(&str, &ClosedLoopResult)],
    f: impl Fn(&ClosedLoopResult, usize) -> f64,
) -> Vec<(String, RGBColor, Vec<(f64, f64)>)> {
    runs.iter()
        .enumerate()
        .map(|(i, (name, r))| {
            let pts = (0..r.t.len())
                .step_by(FIGURE_STRIDE)
                .map(|k| (r.t[k], f(r, k)))
                .collect();
            (name.to_string(), COLORS[i % COLORS.len()], pts)
        })
        .collect()
}

/// Write the four figures into `dir` (created if needed); returns their paths.
///
/// All four are rendered in memory first, then written as one set through
/// [`crate::atomic::write_set_atomic`] (unique temporary names, fsync, rename): a failure or a kill
/// never leaves a truncated figure, and a failed run replaces none of them.
///
/// # Errors
/// [`RobotError`] when the directory cannot be created, a figure cannot be drawn, or the set cannot
/// be written.
pub fn write_all(
    dir: &Path,
    runs: &[(&str, &ClosedLoopResult)],
    config: &SimulationConfig,
) -> Result<Vec<PathBuf>, RobotError> {
    std::fs::create_dir_all(dir).map_err(|e| fig_err(&dir.display().to_string(), e))?;
    let t_max = config.t_final;
    let mut out: Vec<(&str, String)> = Vec::new();

    out.push(("signals.svg", signals_figure(t_max)?));
    out.push((
        "trajectory_comparison.svg",
        draw(
            "trajectory_comparison",
            t_max,
            &trajectory_panels(runs),
            (2, 2),
        )?,
    ));
    out.push((
        "error_comparison.svg",
        draw("error_comparison", t_max, &error_panels(runs), (2, 2))?,
    ));
    // fig:torques_comparison
    let panels: Vec<Panel> = [1usize, 2]
        .iter()
        .map(|&j| Panel {
            title: format!("Joint torque τ_{}", j + 1),
            y_label: "N·m".into(),
            series: series(runs, |r, k| r.tau[k][j]),
        })
        .collect();
    out.push((
        "torques_comparison.svg",
        draw("torques_comparison", t_max, &panels, (2, 1))?,
    ));
    let files: Vec<(&str, &[u8])> = out.iter().map(|(n, svg)| (*n, svg.as_bytes())).collect();
    crate::atomic::write_set_atomic(dir, &files).map_err(|e| fig_err(&dir.display().to_string(), e))
}

/// fig:signals: the scheduling signals on a 10 ms grid.
fn signals_figure(t_max: f64) -> Result<String, RobotError> {
    let n = (t_max / 0.01).round() as usize;
    let sig: Vec<(String, RGBColor, Vec<(f64, f64)>)> = (0..3)
        .map(|i| {
            let pts = (0..=n).map(|k| {
                let t = t_max * k as f64 / n as f64;
                (t, scheduling_signals(t)[i])
            });
            (format!("s_{}", i + 1), COLORS[i], pts.collect())
        })
        .collect();
    draw(
        "signals",
        t_max,
        &[Panel {
            title: "Scheduling signals (fig:signals)".into(),
            y_label: "s_i(t)".into(),
            series: sig,
        }],
        (1, 1),
    )
}

/// fig:trajectory_comparison: joint angles and rates of every run beside the reference.
fn trajectory_panels(runs: &[(&str, &ClosedLoopResult)]) -> Vec<Panel> {
    let reference = |f: &dyn Fn(&ClosedLoopResult, usize) -> f64| -> Option<(String, RGBColor, Vec<(f64, f64)>)> {
        runs.first().map(|(_, r)| ("reference".to_string(), BLACK, (0..r.t.len()).step_by(FIGURE_STRIDE).map(|k| (r.t[k], f(r, k))).collect()))
    };
    let with_ref = |mut s: Vec<(String, RGBColor, Vec<(f64, f64)>)>,
                    r: Option<(String, RGBColor, Vec<(f64, f64)>)>| {
        if let Some(r) = r {
            s.insert(0, r);
        }
        s
    };

    let mut panels = Vec::new();
    for j in [1usize, 2] {
        panels.push(Panel {
            title: format!("Joint angle θ_{}", j + 1),
            y_label: "deg".into(),
            series: with_ref(
                series(runs, |r, k| r.q[k][j].to_degrees()),
                reference(&|r, k| r.theta_d[k][j].to_degrees()),
            ),
        });
    }
    for j in [1usize, 2] {
        panels.push(Panel {
            title: format!("Joint rate dθ_{}/dt", j + 1),
            y_label: "deg/s".into(),
            series: with_ref(
                series(runs, |r, k| r.q_dot[k][j].to_degrees()),
                reference(&|r, k| r.theta_d_dot[k][j].to_degrees()),
            ),
        });
    }
    panels
}

/// fig:error_comparison: angle and rate errors of every run.
fn error_panels(runs: &[(&str, &ClosedLoopResult)]) -> Vec<Panel> {
    let mut panels = Vec::new();
    for j in [1usize, 2] {
        panels.push(Panel {
            title: format!("Angle error e_{}", j + 1),
            y_label: "deg".into(),
            series: series(runs, |r, k| (r.q[k][j] - r.theta_d[k][j]).to_degrees()),
        });
    }
    for j in [1usize, 2] {
        panels.push(Panel {
            title: format!("Rate error de_{}/dt", j + 1),
            y_label: "deg/s".into(),
            series: series(runs, |r, k| {
                (r.q_dot[k][j] - r.theta_d_dot[k][j]).to_degrees()
            }),
        });
    }
    panels
}
