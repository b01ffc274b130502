//! Closed loop of the gain-scheduled controller with the prewrapped manipulator
//! (paper Fig. `fig:GS_feedback_control_system`, eqs. `eq:robot_dynamics_prewrap`,
//! `eq:GS_QSR_io`, Table III `tab:RMS_error`).
//!
//! State $(q, \dot q, x_1, \dots, x_N)$ with
//! $M(q)\ddot q = f_{\rm non} - D\dot q + \hat B\bar u - K_p e$, $e = q - \theta_d$;
//! $\dot x_i = (\hat A_i - B_{c,i}C_i)x_i + B_{c,i}v_i$, $v_i = \Phi_{u,i}(t)(\dot\theta_d - \dot q)$;
//! $\bar u = \sum_i \Phi_{y,i}(t)K_ix_i$.
//!
//! Derivation outline. The subcontrollers are the LQG-like observers of Section VI-C driven
//! by the measured rate error (negative feedback of $y = \dot q$ about the reference rate);
//! scheduling multiplies each one's input by $\Phi_{u,i}$ and its output by $\Phi_{y,i}$
//! (eq. `eq:GS_QSR_io`). The loop is integrated with [`solve_ivp_rk45`] on the paper's
//! output grid; all recorded signals are recomputed from the state at the output times,
//! and Table III's entries are RMS values over the samples, in degrees.

use nalgebra::{DMatrix, Matrix2x6, Matrix3, Matrix6, Matrix6x3, Vector2, Vector3, Vector6};

use super::integrator::{solve_ivp_rk45, IntegrationStats, OdeSolution, Rk45Options};
use super::linearization::LqrDesign;
use super::manipulator::{ManipulatorParams, PrewrappedPlant};
use super::trajectory::{SchedulingSignal, Trajectory};
use super::RobotError;

/// Final time of the paper's simulation (s).
pub const PAPER_T_FINAL: f64 = 15.0;
/// Output sample period (s).
pub const PAPER_SAMPLE_PERIOD: f64 = 1e-3;
/// Number of output samples ($t = 0, 0.001, \dots, 14.999$).
pub const PAPER_N_SAMPLES: usize = 15_000;
/// Integrator tolerance of the paper (`rtol = atol`).
pub const PAPER_TOLERANCE: f64 = 1e-5;

/// One linear subcontroller $(\hat A_i - B_{c,i}C_i,\ B_{c,i},\ K_i)$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subcontroller {
    a_c: Matrix6<f64>,
    b_c: Matrix6x3<f64>,
    k: Matrix2x6<f64>,
}

fn fixed<const R: usize, const C: usize>(
    m: &DMatrix<f64>,
    what: &'static str,
) -> Result<nalgebra::SMatrix<f64, R, C>, RobotError> {
    if m.shape() != (R, C) {
        return Err(RobotError::DimensionMismatch {
            what,
            expected: (R, C),
            got: m.shape(),
        });
    }
    if !m.iter().all(|v| v.is_finite()) {
        return Err(RobotError::NonFinite { what });
    }
    Ok(nalgebra::SMatrix::<f64, R, C>::from_column_slice(
        m.as_slice(),
    ))
}

impl Subcontroller {
    /// From its matrices: `a_c` $= \hat A_i - B_{c,i}C_i$ (6×6), `b_c` $= B_{c,i}$ (6×3),
    /// `k` $= K_i$ (2×6).
    ///
    /// # Errors
    /// [`RobotError::DimensionMismatch`] or [`RobotError::NonFinite`] for matrices of the wrong
    /// shape or with non-finite entries.
    pub fn new(
        a_c: &DMatrix<f64>,
        b_c: &DMatrix<f64>,
        k: &DMatrix<f64>,
    ) -> Result<Self, RobotError> {
        Ok(Self {
            a_c: fixed::<6, 6>(a_c, "subcontroller A_c = Ahat - Bc C")?,
            b_c: fixed::<6, 3>(b_c, "subcontroller Bc")?,
            k: fixed::<2, 6>(k, "subcontroller K")?,
        })
    }

    /// From an LQR design and a synthesized $B_{c,i}$ (6×3): $A_c = \hat A_i - B_{c,i}C_i$.
    ///
    /// # Errors
    /// As [`Subcontroller::new`].
    pub fn from_design(design: &LqrDesign, b_c: &DMatrix<f64>) -> Result<Self, RobotError> {
        let b_c = fixed::<6, 3>(b_c, "subcontroller Bc")?;
        Ok(Self {
            a_c: design.a_hat() - b_c * design.model.c,
            b_c,
            k: design.k,
        })
    }

    /// $\hat A_i - B_{c,i}C_i$.
    pub fn a_c(&self) -> Matrix6<f64> {
        self.a_c
    }

    /// $B_{c,i}$.
    pub fn b_c(&self) -> Matrix6x3<f64> {
        self.b_c
    }

    /// $K_i$.
    pub fn k(&self) -> Matrix2x6<f64> {
        self.k
    }
}

/// A time-varying scheduling matrix $t \mapsto \Phi(t)$.
pub type ScheduleFn<'a> = Box<dyn Fn(f64) -> DMatrix<f64> + Send + Sync + 'a>;

/// A subcontroller with its input schedule $\Phi_{u,i}$ (3×3) and output schedule $\Phi_{y,i}$ (2×2).
pub struct ScheduledSubcontroller<'a> {
    /// The subcontroller.
    pub controller: Subcontroller,
    /// $\Phi_{u,i}(t)$, must return 3×3.
    pub phi_u: ScheduleFn<'a>,
    /// $\Phi_{y,i}(t)$, must return 2×2.
    pub phi_y: ScheduleFn<'a>,
}

impl<'a> ScheduledSubcontroller<'a> {
    /// Unscheduled: $\Phi_u = I_3$, $\Phi_y = I_2$ (the paper's baseline with $\mathcal G_3$).
    pub fn unscheduled(controller: Subcontroller) -> Self {
        Self {
            controller,
            phi_u: Box::new(|_| DMatrix::identity(3, 3)),
            phi_y: Box::new(|_| DMatrix::identity(2, 2)),
        }
    }

    /// Scalar scheduling: $\Phi_u = s_i(t)I_3$, $\Phi_y = s_i(t)I_2$.
    pub fn scalar(controller: Subcontroller, signal: SchedulingSignal) -> Self {
        Self {
            controller,
            phi_u: Box::new(move |t| DMatrix::identity(3, 3) * signal.value(t)),
            phi_y: Box::new(move |t| DMatrix::identity(2, 2) * signal.value(t)),
        }
    }
}

/// Everything the simulation needs besides the controllers.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationConfig {
    /// The simulated plant (the paper uses the true parameters).
    pub plant: PrewrappedPlant,
    /// Reference $\theta_d$.
    pub trajectory: Trajectory,
    /// Final time (s).
    pub t_final: f64,
    /// Output sample period (s); samples at $k\,\Delta t$.
    pub sample_period: f64,
    /// Number of output samples; $(n-1)\Delta t \le t_{\rm final}$ is required.
    pub n_samples: usize,
    /// Integrator options.
    pub options: Rk45Options,
}

impl SimulationConfig {
    /// The paper's set-up: true plant, Table I trajectory, $[0, 15]$ s, 1 ms output,
    /// `rtol = atol = 1e-5`.
    pub fn paper() -> Self {
        Self {
            plant: PrewrappedPlant::paper(ManipulatorParams::true_params()),
            trajectory: Trajectory::paper(),
            t_final: PAPER_T_FINAL,
            sample_period: PAPER_SAMPLE_PERIOD,
            n_samples: PAPER_N_SAMPLES,
            options: Rk45Options::with_tolerances(PAPER_TOLERANCE, PAPER_TOLERANCE),
        }
    }

    /// Output times $t_k = k\,\Delta t$.
    pub fn sample_times(&self) -> Vec<f64> {
        (0..self.n_samples)
            .map(|k| k as f64 * self.sample_period)
            .collect()
    }
}

/// RMS tracking errors over the samples, in degrees and degrees per second.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RmsErrors {
    /// RMS of $e_k = q_k - \theta_{d,k}$ (deg), joints 1..3.
    pub e: [f64; 3],
    /// RMS of $\dot e_k$ (deg/s), joints 1..3.
    pub e_dot: [f64; 3],
}

impl RmsErrors {
    /// Table III's row: $(e_2, e_3, \dot e_2, \dot e_3)$.
    pub fn table_row(&self) -> [f64; 4] {
        [self.e[1], self.e[2], self.e_dot[1], self.e_dot[2]]
    }
}

/// Time series of one closed-loop simulation (one entry per output sample).
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoopResult {
    /// Output times (s).
    pub t: Vec<f64>,
    /// Joint angles $q$ (rad).
    pub q: Vec<Vector3<f64>>,
    /// Joint rates $\dot q$ (rad/s).
    pub q_dot: Vec<Vector3<f64>>,
    /// Reference $\theta_d$ (rad).
    pub theta_d: Vec<Vector3<f64>>,
    /// Reference rate $\dot\theta_d$ (rad/s).
    pub theta_d_dot: Vec<Vector3<f64>>,
    /// Joint torques $\tau = K_p(\theta_d - q) + \hat B\bar u$.
    pub tau: Vec<Vector3<f64>>,
    /// Controller output $\bar u = \sum_i \Phi_{y,i}K_ix_i$.
    pub u_bar: Vec<Vector2<f64>>,
    /// Subcontroller inputs $v_i = \Phi_{u,i}(\dot\theta_d - \dot q)$: `[i][sample]`.
    pub controller_inputs: Vec<Vec<Vector3<f64>>>,
    /// Scheduled subcontroller outputs $\Phi_{y,i}K_ix_i$: `[i][sample]`.
    pub controller_outputs: Vec<Vec<Vector2<f64>>>,
    /// Subcontroller states $x_i$: `[i][sample]`.
    pub controller_states: Vec<Vec<Vector6<f64>>>,
    /// RMS tracking errors (Table III).
    pub rms: RmsErrors,
    /// Integrator work.
    pub stats: IntegrationStats,
}

/// Evaluates the schedules at `t` with shape and finiteness checks.
fn schedules_at(
    c: &ScheduledSubcontroller<'_>,
    t: f64,
) -> Result<(Matrix3<f64>, nalgebra::Matrix2<f64>), RobotError> {
    let pu = fixed::<3, 3>(&(c.phi_u)(t), "input schedule Phi_u(t)")?;
    let py = fixed::<2, 2>(&(c.phi_y)(t), "output schedule Phi_y(t)")?;
    Ok((pu, py))
}

/// Signals of the loop at one time, derived from the state.
struct LoopSignals {
    theta_d: Vector3<f64>,
    theta_d_dot: Vector3<f64>,
    u_bar: Vector2<f64>,
    inputs: Vec<Vector3<f64>>,
    outputs: Vec<Vector2<f64>>,
}

fn loop_signals(
    controllers: &[ScheduledSubcontroller<'_>],
    trajectory: &Trajectory,
    t: f64,
    y: &[f64],
) -> Result<LoopSignals, RobotError> {
    let reference = trajectory.sample(t);
    let q_dot = Vector3::from_column_slice(&y[3..6]);
    let rate_error = reference.theta_dot - q_dot;
    let mut u_bar = Vector2::zeros();
    let mut inputs = Vec::with_capacity(controllers.len());
    let mut outputs = Vec::with_capacity(controllers.len());
    for (i, c) in controllers.iter().enumerate() {
        let x = Vector6::from_column_slice(&y[6 + 6 * i..12 + 6 * i]);
        let (pu, py) = schedules_at(c, t)?;
        let out = py * (c.controller.k * x);
        inputs.push(pu * rate_error);
        outputs.push(out);
        u_bar += out;
    }
    Ok(LoopSignals {
        theta_d: reference.theta,
        theta_d_dot: reference.theta_dot,
        u_bar,
        inputs,
        outputs,
    })
}

/// Simulates the closed loop from $q(0) = \theta_d(0)$, $\dot q(0) = 0$, $x_i(0) = 0$.
///
/// # Errors
/// [`RobotError`] for an invalid horizon or sample period, schedules of the wrong shape, or a run
/// that fails (with its time).
pub fn simulate(
    config: &SimulationConfig,
    controllers: &[ScheduledSubcontroller<'_>],
) -> Result<ClosedLoopResult, RobotError> {
    let t_eval = output_times(config)?;
    let n_states = 6 + 6 * controllers.len();
    let mut y0 = vec![0.0; n_states];
    let theta0 = config.trajectory.theta_d(0.0);
    y0[..3].copy_from_slice(theta0.as_slice());

    let plant = config.plant;
    let rhs_inner = |t: f64, y: &[f64], dydt: &mut [f64]| -> Result<(), RobotError> {
        let q = Vector3::from_column_slice(&y[0..3]);
        let q_dot = Vector3::from_column_slice(&y[3..6]);
        let s = loop_signals(controllers, &config.trajectory, t, y)?;
        let q_ddot = plant.acceleration(&q, &q_dot, &s.theta_d, &s.u_bar)?;
        dydt[0..3].copy_from_slice(q_dot.as_slice());
        dydt[3..6].copy_from_slice(q_ddot.as_slice());
        for (i, c) in controllers.iter().enumerate() {
            let x = Vector6::from_column_slice(&y[6 + 6 * i..12 + 6 * i]);
            let x_dot = c.controller.a_c * x + c.controller.b_c * s.inputs[i];
            dydt[6 + 6 * i..12 + 6 * i].copy_from_slice(x_dot.as_slice());
        }
        Ok(())
    };
    // Attach the time to failures inside the loop. A *trial stage* of a step that is too large
    // (the step grows once the loop settles, and the fast observer poles make the explicit
    // stages explode) can leave the physical range: |q| ~ 1e17 rad, where rounding makes the
    // mass matrix indefinite, or an overflow. scipy's right-hand side returns garbage numbers
    // there and the step is rejected through its non-finite error norm; returning NaN does
    // the same here (the integrator rejects NaN error norms, as scipy does). A loop that
    // really diverges still ends in an error with its time: the step size collapses
    // (`StepSizeTooSmall`), or an output sample fails in the recomputation below.
    let rhs = |t: f64, y: &[f64], dydt: &mut [f64]| -> Result<(), RobotError> {
        match rhs_inner(t, y, dydt) {
            Ok(()) => Ok(()),
            Err(
                RobotError::MassMatrixNotPositiveDefinite { .. }
                | RobotError::NonFinite {
                    what: "manipulator acceleration right-hand side",
                },
            ) => {
                dydt.fill(f64::NAN);
                Ok(())
            }
            Err(e) => Err(RobotError::Simulation {
                t,
                source: Box::new(e),
            }),
        }
    };
    let sol = solve_ivp_rk45(rhs, (0.0, config.t_final), &y0, &t_eval, &config.options)?;

    record(config, controllers, t_eval, sol)
}

/// The output times of `config`, after checking its horizon and sample period.
fn output_times(config: &SimulationConfig) -> Result<Vec<f64>, RobotError> {
    if !(config.t_final.is_finite() && config.t_final > 0.0) {
        return Err(RobotError::InvalidParameter {
            name: "t_final",
            value: config.t_final,
            reason: "must be finite and positive",
        });
    }
    if !(config.sample_period.is_finite() && config.sample_period > 0.0) {
        return Err(RobotError::InvalidParameter {
            name: "sample_period",
            value: config.sample_period,
            reason: "must be finite and positive",
        });
    }
    let t_eval = config.sample_times();
    if t_eval.last().is_some_and(|&t| t > config.t_final) {
        return Err(RobotError::InvalidTimeGrid {
            reason: "(n_samples - 1) * sample_period exceeds t_final",
        });
    }
    Ok(t_eval)
}

/// The loop's signals recomputed at the output times of the solution, and the RMS errors.
fn record(
    config: &SimulationConfig,
    controllers: &[ScheduledSubcontroller<'_>],
    t_eval: Vec<f64>,
    sol: OdeSolution,
) -> Result<ClosedLoopResult, RobotError> {
    let plant = config.plant;
    let n = t_eval.len();
    let nc = controllers.len();
    let mut result = ClosedLoopResult {
        t: t_eval.clone(),
        q: Vec::with_capacity(n),
        q_dot: Vec::with_capacity(n),
        theta_d: Vec::with_capacity(n),
        theta_d_dot: Vec::with_capacity(n),
        tau: Vec::with_capacity(n),
        u_bar: Vec::with_capacity(n),
        controller_inputs: vec![Vec::with_capacity(n); nc],
        controller_outputs: vec![Vec::with_capacity(n); nc],
        controller_states: vec![Vec::with_capacity(n); nc],
        rms: RmsErrors {
            e: [0.0; 3],
            e_dot: [0.0; 3],
        },
        stats: sol.stats,
    };
    let mut sum_e = [0.0; 3];
    let mut sum_e_dot = [0.0; 3];
    for (&t, y) in t_eval.iter().zip(&sol.y) {
        let q = Vector3::from_column_slice(&y[0..3]);
        let q_dot = Vector3::from_column_slice(&y[3..6]);
        let s = loop_signals(controllers, &config.trajectory, t, y).map_err(|e| {
            RobotError::Simulation {
                t,
                source: Box::new(e),
            }
        })?;
        if !y.iter().all(|v| v.is_finite()) {
            return Err(RobotError::Simulation {
                t,
                source: Box::new(RobotError::NonFinite {
                    what: "closed-loop state at an output time",
                }),
            });
        }
        let e = (q - s.theta_d).map(f64::to_degrees);
        let e_dot = (q_dot - s.theta_d_dot).map(f64::to_degrees);
        for j in 0..3 {
            sum_e[j] += e[j] * e[j];
            sum_e_dot[j] += e_dot[j] * e_dot[j];
        }
        result.tau.push(plant.torque(&q, &s.theta_d, &s.u_bar));
        result.q.push(q);
        result.q_dot.push(q_dot);
        result.theta_d.push(s.theta_d);
        result.theta_d_dot.push(s.theta_d_dot);
        result.u_bar.push(s.u_bar);
        for i in 0..nc {
            result.controller_inputs[i].push(s.inputs[i]);
            result.controller_outputs[i].push(s.outputs[i]);
            result.controller_states[i].push(Vector6::from_column_slice(&y[6 + 6 * i..12 + 6 * i]));
        }
    }
    if n > 0 {
        let nf = n as f64;
        result.rms = RmsErrors {
            e: sum_e.map(|s| (s / nf).sqrt()),
            e_dot: sum_e_dot.map(|s| (s / nf).sqrt()),
        };
    }
    Ok(result)
}
