//! Adaptive Dormand–Prince 5(4) integrator with the step control of scipy's
//! `solve_ivp(method="RK45")`, which produced the paper's Table III.
//!
//! One step from $(t, y)$ with size $h$: stages $k_s = f(t + c_sh,\ y + h\sum_{j<s}a_{sj}k_j)$,
//! $y_{\rm new} = y + h\sum_s b_sk_s$ (5th order, local extrapolation), $k_7 = f(t+h, y_{\rm new})$
//! (FSAL), error estimate $h\sum_s e_sk_s$ with $e = \hat b - b$. The step is accepted iff
//! $\|{\rm err}/{\rm sc}\|_{\rm RMS} < 1$, ${\rm sc} = {\rm atol} + {\rm rtol}\max(|y|, |y_{\rm new}|)$;
//! the next size is $h\cdot\min(10,\ 0.9\,\|\cdot\|^{-1/5})$ (capped at 1 right after a
//! rejection), a rejected step shrinks by $\max(0.2,\ 0.9\,\|\cdot\|^{-1/5})$. Outputs are
//! taken from the free 4th-order continuous extension $y(t_{\rm old} + \theta h) = y_{\rm old} +
//! h\sum_s k_s\sum_{p=1}^4 P_{sp}\theta^p$.
//!
//! Derivation outline. The tableau is Dormand & Prince (1980); the dense-output matrix $P$
//! is Shampine's (1986) interpolant, which satisfies all eight order-4 conditions as
//! polynomial identities in $\theta$ and reproduces $y_{\rm new}$ at $\theta = 1$ (checked in
//! the tests in exact rational form). The first step follows Hairer–Nørsett–Wanner
//! (Solving ODEs I, §II.4): $h_0 = 0.01\,d_0/d_1$ from the scaled norms of $y_0$ and $f_0$,
//! one explicit Euler probe for the second derivative $d_2$, then
//! $h_1 = (0.01/\max(d_1,d_2))^{1/5}$ and $h = \min(100h_0, h_1)$, clipped to the interval.
//! A step is declared collapsed when $h < 10\,|\mathrm{nextafter}(t, +\infty) - t|$.

// Negated comparisons such as `!(x > 0.0)` are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use super::RobotError;

/// Dormand–Prince 5(4) coefficients and Shampine's dense-output matrix.
pub mod tableau {
    /// Number of stages including the FSAL stage.
    pub const N_STAGES: usize = 7;
    /// Nodes $c_s$ (the 7th stage is the FSAL evaluation at $t + h$).
    pub const C: [f64; 6] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0];
    /// Runge–Kutta matrix rows $a_{s,\cdot}$ (strictly lower triangular).
    pub const A: [[f64; 5]; 6] = [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0],
        [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0],
        [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0],
        [
            19372.0 / 6561.0,
            -25360.0 / 2187.0,
            64448.0 / 6561.0,
            -212.0 / 729.0,
            0.0,
        ],
        [
            9017.0 / 3168.0,
            -355.0 / 33.0,
            46732.0 / 5247.0,
            49.0 / 176.0,
            -5103.0 / 18656.0,
        ],
    ];
    /// 5th-order weights $b_s$.
    pub const B: [f64; 6] = [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ];
    /// Error weights $\hat b_s - b_s$ over all 7 stages.
    pub const E: [f64; 7] = [
        -71.0 / 57600.0,
        0.0,
        71.0 / 16695.0,
        -71.0 / 1920.0,
        17253.0 / 339200.0,
        -22.0 / 525.0,
        1.0 / 40.0,
    ];
    /// Dense output: $b_s(\theta) = \sum_{p=1}^{4} P_{s,p-1}\,\theta^p$.
    pub const P: [[f64; 4]; 7] = [
        [
            1.0,
            -8048581381.0 / 2820520608.0,
            8663915743.0 / 2820520608.0,
            -12715105075.0 / 11282082432.0,
        ],
        [0.0, 0.0, 0.0, 0.0],
        [
            0.0,
            131558114200.0 / 32700410799.0,
            -68118460800.0 / 10900136933.0,
            87487479700.0 / 32700410799.0,
        ],
        [
            0.0,
            -1754552775.0 / 470086768.0,
            14199869525.0 / 1410260304.0,
            -10690763975.0 / 1880347072.0,
        ],
        [
            0.0,
            127303824393.0 / 49829197408.0,
            -318862633887.0 / 49829197408.0,
            701980252875.0 / 199316789632.0,
        ],
        [
            0.0,
            -282668133.0 / 205662961.0,
            2019193451.0 / 616988883.0,
            -1453857185.0 / 822651844.0,
        ],
        [
            0.0,
            40617522.0 / 29380423.0,
            -110615467.0 / 29380423.0,
            69997945.0 / 29380423.0,
        ],
    ];
}

/// Safety factor of the step-size update.
pub const SAFETY: f64 = 0.9;
/// Smallest step-size reduction factor.
pub const MIN_FACTOR: f64 = 0.2;
/// Largest step-size growth factor.
pub const MAX_FACTOR: f64 = 10.0;
/// Order of the embedded error estimator (4).
pub const ERROR_ESTIMATOR_ORDER: f64 = 4.0;
/// $-1/(\text{estimator order} + 1)$.
pub const ERROR_EXPONENT: f64 = -1.0 / (ERROR_ESTIMATOR_ORDER + 1.0);
/// `rtol` below this is raised to it (as scipy does, with a warning there).
pub const RTOL_FLOOR: f64 = 100.0 * f64::EPSILON;
/// Collapse threshold in units of the floating-point spacing at `t`.
pub const MIN_STEP_SPACINGS: f64 = 10.0;
/// Initial-step heuristic: scaled norms below this count as "tiny".
pub const INITIAL_STEP_TINY_NORM: f64 = 1e-5;
/// Initial-step heuristic: fallback $h_0$ for tiny norms.
pub const INITIAL_STEP_FALLBACK: f64 = 1e-6;
/// Initial-step heuristic: $h_0 = $ this $\times d_0/d_1$, and target $\max(d_1, d_2)h^5 = $ this.
pub const INITIAL_STEP_FRACTION: f64 = 0.01;
/// Initial-step heuristic: both derivative norms below this count as zero.
pub const INITIAL_STEP_ZERO_NORM: f64 = 1e-15;
/// Initial-step heuristic: $h_1 = \max(10^{-6}, 10^{-3}h_0)$ when both derivative norms vanish.
pub const INITIAL_STEP_ZERO_FACTOR: f64 = 1e-3;
/// Initial-step heuristic: $h \le 100\,h_0$.
pub const INITIAL_STEP_GROWTH_CAP: f64 = 100.0;
/// Default step budget (a guard against endless tiny steps; scipy has none).
pub const DEFAULT_MAX_STEPS: usize = 50_000_000;

/// Options of [`solve_ivp_rk45`]; the defaults are scipy's (`rtol = 1e-3`, `atol = 1e-6`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk45Options {
    /// Relative tolerance (raised to [`RTOL_FLOOR`] if smaller).
    pub rtol: f64,
    /// Absolute tolerance (≥ 0).
    pub atol: f64,
    /// Largest allowed step (`f64::INFINITY` for none).
    pub max_step: f64,
    /// First step; `None` selects it by the Hairer–Nørsett–Wanner heuristic.
    pub first_step: Option<f64>,
    /// Step budget.
    pub max_steps: usize,
}

impl Default for Rk45Options {
    fn default() -> Self {
        Self {
            rtol: 1e-3,
            atol: 1e-6,
            max_step: f64::INFINITY,
            first_step: None,
            max_steps: DEFAULT_MAX_STEPS,
        }
    }
}

impl Rk45Options {
    /// Options with the given tolerances and scipy's other defaults.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }
}

/// Work counters of one integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IntegrationStats {
    /// Right-hand-side evaluations.
    pub nfev: usize,
    /// Accepted steps.
    pub n_accepted: usize,
    /// Rejected step attempts.
    pub n_rejected: usize,
}

/// Solution sampled on the requested output times.
#[derive(Debug, Clone, PartialEq)]
pub struct OdeSolution {
    /// Output times (a copy of `t_eval`).
    pub t: Vec<f64>,
    /// State at each output time.
    pub y: Vec<Vec<f64>>,
    /// Accepted step end times, starting with `t0` (for diagnostics).
    pub step_times: Vec<f64>,
    /// Work counters.
    pub stats: IntegrationStats,
}

/// $\mathrm{nextafter}(t, +\infty) - t$, without relying on `f64::next_up` (MSRV 1.80).
fn spacing_up(t: f64) -> f64 {
    if !t.is_finite() {
        return f64::INFINITY;
    }
    let next = if t == 0.0 {
        f64::from_bits(1)
    } else if t > 0.0 {
        f64::from_bits(t.to_bits() + 1)
    } else {
        f64::from_bits(t.to_bits() - 1)
    };
    (next - t).abs()
}

/// RMS norm $\sqrt{\tfrac1n\sum x_i^2}$.
fn rms_norm(x: impl Iterator<Item = f64>, n: usize) -> f64 {
    if n == 0 {
        return 0.0;
    }
    (x.map(|v| v * v).sum::<f64>() / n as f64).sqrt()
}

/// Integrates $\dot y = f(t, y)$ forward from `t_span.0` to `t_span.1` and samples the dense
/// output at `t_eval` (sorted non-decreasing, inside `t_span`).
///
/// `f(t, y, dydt)` writes the derivative into `dydt`; an `Err` it returns aborts the
/// integration and is passed through.
///
/// # Errors
/// An invalid time grid or option, a non-finite initial state or derivative, a step size that
/// collapses, the step budget exhausted, or the error of `f`.
pub fn solve_ivp_rk45<F>(
    mut f: F,
    t_span: (f64, f64),
    y0: &[f64],
    t_eval: &[f64],
    options: &Rk45Options,
) -> Result<OdeSolution, RobotError>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), RobotError>,
{
    validate(t_span, y0, t_eval, options)?;
    let (t0, t_bound) = t_span;
    let rtol = options.rtol.max(RTOL_FLOOR);
    let atol = options.atol;
    let n = y0.len();
    let mut stats = IntegrationStats::default();

    let mut t = t0;
    let mut y = y0.to_vec();
    let mut fy = vec![0.0; n];
    f(t, &y, &mut fy)?;
    stats.nfev += 1;
    if fy.iter().any(|v| !v.is_finite()) {
        return Err(RobotError::NonFiniteDerivative { t });
    }

    let mut out_y: Vec<Vec<f64>> = Vec::with_capacity(t_eval.len());
    let mut step_times = vec![t0];
    let mut eval_i = 0usize;

    // Degenerate interval or empty state: every output is y0.
    if n == 0 || t_bound == t0 {
        out_y.extend(t_eval.iter().map(|_| y.clone()));
        return Ok(OdeSolution {
            t: t_eval.to_vec(),
            y: out_y,
            step_times,
            stats,
        });
    }

    let tol = (rtol, atol);
    let mut h_abs = match options.first_step {
        Some(h) => h,
        None => initial_step(&mut f, t, &y, &fy, tol, t_bound - t0, options, &mut stats)?,
    };
    let mut st = Stages::new(n);
    while t < t_bound {
        if stats.n_accepted >= options.max_steps {
            return Err(RobotError::TooManySteps {
                t,
                max_steps: options.max_steps,
            });
        }
        let (h, t_new) = st.step(
            &mut f,
            (t, t_bound),
            &y,
            &fy,
            &mut h_abs,
            tol,
            options,
            &mut stats,
        )?;
        let t_old = t;
        t = t_new;
        stats.n_accepted += 1;
        step_times.push(t);

        // Outputs in (t_old, t] (and t0 itself on the first step): dense output on this step.
        let eval_end = eval_i + t_eval[eval_i..].partition_point(|&te| te <= t);
        if eval_end > eval_i {
            st.dense_output(&y, t_old, h, &t_eval[eval_i..eval_end], &mut out_y);
            eval_i = eval_end;
        }

        y.copy_from_slice(&st.y_new);
        fy.copy_from_slice(&st.k[6]);
    }

    Ok(OdeSolution {
        t: t_eval.to_vec(),
        y: out_y,
        step_times,
        stats,
    })
}

/// The checks of [`solve_ivp_rk45`]'s arguments.
fn validate(
    t_span: (f64, f64),
    y0: &[f64],
    t_eval: &[f64],
    options: &Rk45Options,
) -> Result<(), RobotError> {
    let (t0, t_bound) = t_span;
    if !(t0.is_finite() && t_bound.is_finite()) {
        return Err(RobotError::InvalidTimeGrid {
            reason: "t_span must be finite",
        });
    }
    if t_bound < t0 {
        return Err(RobotError::InvalidTimeGrid {
            reason: "only forward integration (t_span.1 >= t_span.0) is supported",
        });
    }
    if t_eval
        .iter()
        .any(|t| !(t.is_finite() && *t >= t0 && *t <= t_bound))
    {
        return Err(RobotError::InvalidTimeGrid {
            reason: "t_eval must lie inside t_span",
        });
    }
    if t_eval.windows(2).any(|w| w[1] < w[0]) {
        return Err(RobotError::InvalidTimeGrid {
            reason: "t_eval must be sorted",
        });
    }
    if !(options.rtol.is_finite() && options.rtol >= 0.0) {
        return Err(RobotError::InvalidParameter {
            name: "rtol",
            value: options.rtol,
            reason: "must be finite and >= 0",
        });
    }
    if !(options.atol.is_finite() && options.atol >= 0.0) {
        return Err(RobotError::InvalidParameter {
            name: "atol",
            value: options.atol,
            reason: "must be finite and >= 0",
        });
    }
    if !(options.max_step > 0.0) {
        return Err(RobotError::InvalidParameter {
            name: "max_step",
            value: options.max_step,
            reason: "must be positive",
        });
    }
    if let Some(h) = options.first_step {
        if !(h.is_finite() && h > 0.0 && h <= t_bound - t0) {
            return Err(RobotError::InvalidParameter {
                name: "first_step",
                value: h,
                reason: "must be positive and not exceed the interval length",
            });
        }
    }
    if y0.iter().any(|v| !v.is_finite()) {
        return Err(RobotError::NonFinite {
            what: "initial state y0",
        });
    }
    Ok(())
}

/// The Hairer–Nørsett–Wanner initial step (scipy's `select_initial_step`).
#[allow(clippy::too_many_arguments)]
fn initial_step<F>(
    f: &mut F,
    t: f64,
    y: &[f64],
    fy: &[f64],
    (rtol, atol): (f64, f64),
    interval: f64,
    options: &Rk45Options,
    stats: &mut IntegrationStats,
) -> Result<f64, RobotError>
where
    F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), RobotError>,
{
    let n = y.len();
    let scale: Vec<f64> = y.iter().map(|v| atol + v.abs() * rtol).collect();
    let d0 = rms_norm(y.iter().zip(&scale).map(|(v, s)| v / s), n);
    let d1 = rms_norm(fy.iter().zip(&scale).map(|(v, s)| v / s), n);
    let h0 = if d0 < INITIAL_STEP_TINY_NORM || d1 < INITIAL_STEP_TINY_NORM {
        INITIAL_STEP_FALLBACK
    } else {
        INITIAL_STEP_FRACTION * d0 / d1
    }
    .min(interval);
    let y1: Vec<f64> = y.iter().zip(fy).map(|(v, d)| v + h0 * d).collect();
    let mut f1 = vec![0.0; n];
    f(t + h0, &y1, &mut f1)?;
    stats.nfev += 1;
    let d2 = rms_norm(
        f1.iter().zip(fy).zip(&scale).map(|((a, b), s)| (a - b) / s),
        n,
    ) / h0;
    let h1 = if d1 <= INITIAL_STEP_ZERO_NORM && d2 <= INITIAL_STEP_ZERO_NORM {
        INITIAL_STEP_FALLBACK.max(h0 * INITIAL_STEP_ZERO_FACTOR)
    } else {
        (INITIAL_STEP_FRACTION / d1.max(d2)).powf(1.0 / (ERROR_ESTIMATOR_ORDER + 1.0))
    };
    Ok((INITIAL_STEP_GROWTH_CAP * h0)
        .min(h1)
        .min(interval)
        .min(options.max_step))
}

/// The stage derivatives $K_s$ of the current step and the work buffers, reused over steps.
struct Stages {
    k: Vec<Vec<f64>>,
    y_stage: Vec<f64>,
    y_new: Vec<f64>,
    q_dense: Vec<[f64; 4]>,
}

impl Stages {
    fn new(n: usize) -> Self {
        Self {
            k: vec![vec![0.0; n]; tableau::N_STAGES],
            y_stage: vec![0.0; n],
            y_new: vec![0.0; n],
            q_dense: vec![[0.0f64; 4]; n],
        }
    }

    /// One accepted step from $(t, y)$: trial steps with scipy's step-size control until the
    /// error norm is below 1. Returns $(h, t + h)$ with `y_new` and `k` of the accepted step,
    /// and leaves the proposed next step in `h_abs`.
    #[allow(clippy::too_many_arguments)]
    fn step<F>(
        &mut self,
        f: &mut F,
        (t, t_bound): (f64, f64),
        y: &[f64],
        fy: &[f64],
        h_abs: &mut f64,
        tol: (f64, f64),
        options: &Rk45Options,
        stats: &mut IntegrationStats,
    ) -> Result<(f64, f64), RobotError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), RobotError>,
    {
        let min_step = MIN_STEP_SPACINGS * spacing_up(t);
        if *h_abs > options.max_step {
            *h_abs = options.max_step;
        } else if *h_abs < min_step {
            *h_abs = min_step;
        }
        let mut step_rejected = false;
        loop {
            if *h_abs < min_step {
                return Err(RobotError::StepSizeTooSmall { t, h: *h_abs });
            }
            let mut t_new = t + *h_abs;
            if t_new > t_bound {
                t_new = t_bound;
            }
            let h = t_new - t;
            *h_abs = h.abs();
            let error_norm = self.attempt(f, t, h, y, fy, tol)?;
            stats.nfev += 6;
            if error_norm < 1.0 {
                let mut factor = if error_norm == 0.0 {
                    MAX_FACTOR
                } else {
                    MAX_FACTOR.min(SAFETY * error_norm.powf(ERROR_EXPONENT))
                };
                if step_rejected {
                    factor = factor.min(1.0);
                }
                *h_abs *= factor;
                return Ok((h, t_new));
            }
            // Rejected (also when error_norm is NaN: f64::max returns MIN_FACTOR, as in scipy).
            *h_abs *= MIN_FACTOR.max(SAFETY * error_norm.powf(ERROR_EXPONENT));
            step_rejected = true;
            stats.n_rejected += 1;
        }
    }

    /// A trial step of size `h`: the stages, `y_new`, and the RMS norm of the scaled error
    /// estimate.
    fn attempt<F>(
        &mut self,
        f: &mut F,
        t: f64,
        h: f64,
        y: &[f64],
        fy: &[f64],
        (rtol, atol): (f64, f64),
    ) -> Result<f64, RobotError>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), RobotError>,
    {
        use tableau::{A, B, C, E, N_STAGES};
        let n = y.len();
        let (k, y_stage, y_new) = (&mut self.k, &mut self.y_stage, &mut self.y_new);
        // Stages; K[0] is the FSAL derivative at (t, y).
        k[0].copy_from_slice(fy);
        for s in 1..6 {
            for j in 0..n {
                let mut acc = 0.0;
                for (r, a) in A[s].iter().take(s).enumerate() {
                    acc += k[r][j] * a;
                }
                y_stage[j] = y[j] + acc * h;
            }
            let (_, rest) = k.split_at_mut(s);
            f(t + C[s] * h, y_stage, &mut rest[0])?;
        }
        for j in 0..n {
            let mut acc = 0.0;
            for (r, b) in B.iter().enumerate() {
                acc += k[r][j] * b;
            }
            y_new[j] = y[j] + h * acc;
        }
        {
            let (_, rest) = k.split_at_mut(6);
            f(t + h, y_new, &mut rest[0])?;
        }
        Ok(rms_norm(
            (0..n).map(|j| {
                let err: f64 = (0..N_STAGES).map(|s| k[s][j] * E[s]).sum::<f64>() * h;
                err / (atol + y[j].abs().max(y_new[j].abs()) * rtol)
            }),
            n,
        ))
    }

    /// The dense output of the accepted step $[t_{\rm old}, t_{\rm old} + h]$ from `y` at the
    /// times `t_eval`, appended to `out_y`.
    fn dense_output(
        &mut self,
        y: &[f64],
        t_old: f64,
        h: f64,
        t_eval: &[f64],
        out_y: &mut Vec<Vec<f64>>,
    ) {
        use tableau::{N_STAGES, P};
        let n = y.len();
        for (j, qj) in self.q_dense.iter_mut().enumerate() {
            for (p, qjp) in qj.iter_mut().enumerate() {
                *qjp = (0..N_STAGES).map(|s| self.k[s][j] * P[s][p]).sum();
            }
        }
        for &te in t_eval {
            let x = (te - t_old) / h;
            let powers = [x, x * x, x * x * x, x * x * x * x];
            out_y.push(
                (0..n)
                    .map(|j| y[j] + h * (0..4).map(|p| self.q_dense[j][p] * powers[p]).sum::<f64>())
                    .collect(),
            );
        }
    }
}
