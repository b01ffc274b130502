//! Reference trajectory and scalar scheduling signals of the robot example.
//!
//! Trajectory (paper eq. `eqn:trajectory_interpolation`, points of Table I
//! `tab:trajectory_points`): on $[t_k, t_{k+1}]$,
//! $\eta = (t - t_k)/(t_{k+1} - t_k)$, $p_5 = 6\eta^5 - 15\eta^4 + 10\eta^3$,
//! $\theta_d(t) = p_5(\theta_d(t_{k+1}) - \theta_d(t_k)) + \theta_d(t_k)$;
//! $\theta_d$ is held constant before $t_0$ and after the last point.
//!
//! Scheduling signals (eq. `eq:scalar_scheduling_signals`):
//! $s_1 = 1$ on $[0,1)$, $1 - ((t-1)/3)^4$ on $[1, 4]$, $0$ after;
//! $s_2 = 1 - ((t-5)/4)^4$ on $[1, 9]$, $0$ elsewhere;
//! $s_3 = 0$ on $[0,7)$, $1 - ((t-9)/2)^4$ on $[7, 9]$, $1$ after.
//!
//! Derivation outline. $p_5$ is the unique quintic with $p_5(0)=0$, $p_5(1)=1$ and vanishing
//! first and second derivatives at both ends, so $\theta_d \in C^2$ with
//! $\dot\theta_d = p_5'(\eta)\,\Delta\theta/\Delta t$, $p_5' = 30\eta^2(1-\eta)^2$, and
//! $\ddot\theta_d = p_5''(\eta)\,\Delta\theta/\Delta t^2$, $p_5'' = 60\eta(1-\eta)(1-2\eta)$.
//! Each scheduling signal is piecewise $a + b((t-c)/w)^4$; it is continuous but its
//! derivative $4b(t-c)^3/w^4$ jumps at $t = 1, 4$ ($s_1$: at 4 only), $1, 9$ ($s_2$) and $7$
//! ($s_3$). [`SchedulingSignal::pieces`] exposes the pieces exactly so that later code can
//! certify sup bounds; the derivative returned at a breakpoint is the right derivative.

use nalgebra::Vector3;

use super::RobotError;

/// Waypoint times $t_0,\dots,t_4$ of Table I (s).
pub const PAPER_WAYPOINT_TIMES: [f64; 5] = [0.0, 2.0, 3.0, 7.0, 9.0];
/// Waypoints $\theta_d(t_k)$ of Table I (deg).
pub const PAPER_WAYPOINTS_DEG: [[f64; 3]; 5] = [
    [0.0, 160.0, -90.0],
    [0.0, 160.0, -90.0],
    [0.0, 45.0, 45.0],
    [0.0, 45.0, 45.0],
    [0.0, -90.0, 160.0],
];

/// $\theta_d$, $\dot\theta_d$, $\ddot\theta_d$ at one time (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSample {
    /// $\theta_d(t)$ (rad).
    pub theta: Vector3<f64>,
    /// $\dot\theta_d(t)$ (rad/s).
    pub theta_dot: Vector3<f64>,
    /// $\ddot\theta_d(t)$ (rad/s²).
    pub theta_ddot: Vector3<f64>,
}

/// Quintic-blend reference trajectory through waypoints.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    times: Vec<f64>,
    points: Vec<Vector3<f64>>,
}

impl Trajectory {
    /// Trajectory through `points_deg` (degrees) at strictly increasing, finite `times`.
    /// At least one waypoint is required (one waypoint gives a constant reference).
    ///
    /// # Errors
    /// [`RobotError`] for no waypoint, times and waypoints of different lengths, non-finite data,
    /// or times that are not strictly increasing.
    pub fn new(times: &[f64], points_deg: &[[f64; 3]]) -> Result<Self, RobotError> {
        if times.is_empty() {
            return Err(RobotError::InvalidTimeGrid {
                reason: "trajectory needs at least one waypoint",
            });
        }
        if times.len() != points_deg.len() {
            return Err(RobotError::DimensionMismatch {
                what: "trajectory waypoints",
                expected: (times.len(), 3),
                got: (points_deg.len(), 3),
            });
        }
        if !times.iter().all(|t| t.is_finite())
            || !points_deg.iter().flatten().all(|v| v.is_finite())
        {
            return Err(RobotError::NonFinite {
                what: "trajectory waypoints",
            });
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(RobotError::InvalidTimeGrid {
                reason: "waypoint times must be strictly increasing",
            });
        }
        let points = points_deg
            .iter()
            .map(|p| Vector3::new(p[0].to_radians(), p[1].to_radians(), p[2].to_radians()))
            .collect();
        Ok(Self {
            times: times.to_vec(),
            points,
        })
    }

    /// The trajectory of Table I.
    pub fn paper() -> Self {
        Self {
            times: PAPER_WAYPOINT_TIMES.to_vec(),
            points: PAPER_WAYPOINTS_DEG
                .iter()
                .map(|p| Vector3::new(p[0].to_radians(), p[1].to_radians(), p[2].to_radians()))
                .collect(),
        }
    }

    /// Waypoint times (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Waypoints (rad).
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }

    /// $\theta_d$, $\dot\theta_d$, $\ddot\theta_d$ at time `t` (constant outside the waypoint span;
    /// a NaN `t` gives NaN entries).
    pub fn sample(&self, t: f64) -> ReferenceSample {
        let n = self.times.len();
        let hold = |p: Vector3<f64>| ReferenceSample {
            theta: p,
            theta_dot: Vector3::zeros(),
            theta_ddot: Vector3::zeros(),
        };
        if t.is_nan() {
            return hold(Vector3::repeat(f64::NAN));
        }
        if n == 1 || t <= self.times[0] {
            return hold(self.points[0]);
        }
        if t >= self.times[n - 1] {
            return hold(self.points[n - 1]);
        }
        // Segment k with t_k <= t < t_{k+1}; partition_point gives the first index with t_i > t.
        let k = self.times.partition_point(|&ti| ti <= t) - 1;
        let dt = self.times[k + 1] - self.times[k];
        let eta = (t - self.times[k]) / dt;
        let delta = self.points[k + 1] - self.points[k];
        let p = eta * eta * eta * (10.0 + eta * (-15.0 + 6.0 * eta));
        let dp = 30.0 * eta * eta * (1.0 - eta) * (1.0 - eta);
        let ddp = 60.0 * eta * (1.0 - eta) * (1.0 - 2.0 * eta);
        ReferenceSample {
            theta: self.points[k] + delta * p,
            theta_dot: delta * (dp / dt),
            theta_ddot: delta * (ddp / (dt * dt)),
        }
    }

    /// $\theta_d(t)$ (rad).
    pub fn theta_d(&self, t: f64) -> Vector3<f64> {
        self.sample(t).theta
    }

    /// $\dot\theta_d(t)$ (rad/s).
    pub fn theta_d_dot(&self, t: f64) -> Vector3<f64> {
        self.sample(t).theta_dot
    }
}

/// One of the three scalar scheduling signals $s_1, s_2, s_3$ of eq. `eq:scalar_scheduling_signals`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SchedulingSignal {
    /// $s_1$: active at the start (linearization point $\bar q_1$).
    S1,
    /// $s_2$: active in the middle ($\bar q_2$).
    S2,
    /// $s_3$: active at the end ($\bar q_3$).
    S3,
}

/// A piece $s(t) = a + b\,((t - c)/w)^4$ on the closed interval `[start, end]`
/// (`end` may be `f64::INFINITY`; constant pieces have `b = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuarticPiece {
    /// Left end of the piece.
    pub start: f64,
    /// Right end of the piece.
    pub end: f64,
    /// Constant term $a$.
    pub offset: f64,
    /// Coefficient $b$ of the quartic.
    pub gain: f64,
    /// Centre $c$.
    pub center: f64,
    /// Width $w > 0$.
    pub width: f64,
}

impl QuarticPiece {
    const fn constant(start: f64, end: f64, value: f64) -> Self {
        Self {
            start,
            end,
            offset: value,
            gain: 0.0,
            center: 0.0,
            width: 1.0,
        }
    }

    /// $a + b((t-c)/w)^4$.
    pub fn value(&self, t: f64) -> f64 {
        let x = (t - self.center) / self.width;
        self.offset + self.gain * x * x * x * x
    }

    /// $4b(t-c)^3/w^4$.
    pub fn derivative(&self, t: f64) -> f64 {
        let x = (t - self.center) / self.width;
        4.0 * self.gain * x * x * x / self.width
    }

    /// $12b(t-c)^2/w^5$.
    pub fn second_derivative(&self, t: f64) -> f64 {
        let x = (t - self.center) / self.width;
        12.0 * self.gain * x * x / (self.width * self.width)
    }
}

impl SchedulingSignal {
    /// All three, in order.
    pub const ALL: [SchedulingSignal; 3] = [Self::S1, Self::S2, Self::S3];

    /// Index 0, 1, 2.
    pub fn index(self) -> usize {
        match self {
            Self::S1 => 0,
            Self::S2 => 1,
            Self::S3 => 2,
        }
    }

    /// The pieces covering $[0, \infty)$, in increasing order; consecutive pieces share their
    /// endpoints and agree there (the signals are continuous).
    pub fn pieces(self) -> Vec<QuarticPiece> {
        self.pieces_array().to_vec()
    }

    fn pieces_array(self) -> [QuarticPiece; 3] {
        let quartic = |start, end, center, width| QuarticPiece {
            start,
            end,
            offset: 1.0,
            gain: -1.0,
            center,
            width,
        };
        match self {
            Self::S1 => [
                QuarticPiece::constant(0.0, 1.0, 1.0),
                quartic(1.0, 4.0, 1.0, 3.0),
                QuarticPiece::constant(4.0, f64::INFINITY, 0.0),
            ],
            Self::S2 => [
                QuarticPiece::constant(0.0, 1.0, 0.0),
                quartic(1.0, 9.0, 5.0, 4.0),
                QuarticPiece::constant(9.0, f64::INFINITY, 0.0),
            ],
            Self::S3 => [
                QuarticPiece::constant(0.0, 7.0, 0.0),
                quartic(7.0, 9.0, 9.0, 2.0),
                QuarticPiece::constant(9.0, f64::INFINITY, 1.0),
            ],
        }
    }

    /// The piece used at time `t`: the one with `start <= t < end` (the last piece for large
    /// `t`, the first for `t < 0`, where the paper does not define the signals and we extend
    /// them by their value at 0).
    fn piece_at(self, t: f64) -> QuarticPiece {
        // Fixed-size copy of `pieces()`: this runs in every right-hand-side evaluation of the
        // scheduled closed loop, where a heap allocation per call dominated the cost.
        let pieces = self.pieces_array();
        let t = t.max(0.0);
        // Right-continuous choice at breakpoints; values agree there anyway.
        *pieces
            .iter()
            .find(|p| t < p.end)
            .unwrap_or(&pieces[pieces.len() - 1])
    }

    /// $s_i(t)$.
    pub fn value(self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        let t = t.max(0.0);
        self.piece_at(t).value(t)
    }

    /// $\dot s_i(t)$ (right derivative at breakpoints; zero for $t < 0$).
    pub fn derivative(self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t < 0.0 {
            return 0.0;
        }
        self.piece_at(t).derivative(t)
    }

    /// $\sup_{t\ge0}|s_i(t)|$ (exact: all three reach 1).
    pub fn sup_abs(self) -> f64 {
        1.0
    }

    /// $\sup_{t\ge0}|\dot s_i(t)|$, exact: $4/3$, $1$, $2$ (attained at the ends of the quartic
    /// pieces, where $|(t-c)/w| = 1$ gives $|\dot s| = 4/w$).
    pub fn sup_abs_derivative(self) -> f64 {
        match self {
            Self::S1 => 4.0 / 3.0,
            Self::S2 => 1.0,
            Self::S3 => 2.0,
        }
    }
}

/// $[s_1(t), s_2(t), s_3(t)]$.
pub fn scheduling_signals(t: f64) -> [f64; 3] {
    SchedulingSignal::ALL.map(|s| s.value(t))
}

/// $[\dot s_1(t), \dot s_2(t), \dot s_3(t)]$ (right derivatives at breakpoints).
pub fn scheduling_signal_rates(t: f64) -> [f64; 3] {
    SchedulingSignal::ALL.map(|s| s.derivative(t))
}
