//! Scheduling matrices over a horizon $[t_0, t_K]$.
//!
//! Three representations:
//! * [`SampledSchedule`]: piecewise constant, $\Phi(t) = \Phi_k$ on $[t_k, t_{k+1})$ with
//!   $K$ matrices for $K + 1$ grid times: exactly the form the exact checker
//!   ([`crate::checker`]) uses, and the one on which every bound is exact.
//! * [`PolySchedule`]: piecewise polynomial, $\Phi(t) = \sum_j C_{k,j}(t - t_k)^j$ on
//!   $[t_k, t_{k+1}]$ (the robot example's signals are quartic pieces). Derivative bounds
//!   $\|\Phi'(t)\|_2 \le \sum_j j\|C_{k,j}\|_2 (t - t_k)^{j-1}$ make sup/inf bounds certified.
//! * a closure with a user-supplied Lipschitz constant $L \ge \sup_t \|\Phi'(t)\|_2$
//!   (in the spectral norm), via [`Schedule::closure`].
//!
//! Scalar scheduling $s(t)\mathbf{1}$ (the paper's *base case*) is built by
//! [`SampledSchedule::scalar`] and [`PolySchedule::scalar`].

use std::fmt;
use std::sync::Arc;

use nalgebra::DMatrix;

use serde::Deserialize;

use super::{check_finite, check_grid, ScheduleError};
use crate::linalg::norm2;

/// The serialized fields of a [`SampledSchedule`], validated on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SampledFields {
    times: Vec<f64>,
    values: Vec<DMatrix<f64>>,
}

impl TryFrom<SampledFields> for SampledSchedule {
    type Error = ScheduleError;

    fn try_from(f: SampledFields) -> Result<Self, ScheduleError> {
        SampledSchedule::new(f.times, f.values)
    }
}

/// The serialized fields of a [`PolySchedule`], validated on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PolyFields {
    breaks: Vec<f64>,
    pieces: Vec<Vec<DMatrix<f64>>>,
}

impl TryFrom<PolyFields> for PolySchedule {
    type Error = ScheduleError;

    fn try_from(f: PolyFields) -> Result<Self, ScheduleError> {
        PolySchedule::new(f.breaks, f.pieces)
    }
}

/// Piecewise-constant samples: $\Phi(t) = \Phi_k$ on $[t_k, t_{k+1})$, $k = 0..K-1$.
///
/// Deserialization (`{"times", "values"}`) goes through [`SampledSchedule::new`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "SampledFields")]
pub struct SampledSchedule {
    times: Vec<f64>,
    values: Vec<DMatrix<f64>>,
}

impl SampledSchedule {
    /// `times` $t_0 < \dots < t_K$ and `values` $\Phi_0..\Phi_{K-1}$, all $n\times n$, $n \ge 1$.
    pub fn new(times: Vec<f64>, values: Vec<DMatrix<f64>>) -> Result<Self, ScheduleError> {
        check_grid("times", &times)?;
        if values.len() != times.len() - 1 {
            return Err(ScheduleError::Count {
                name: "values (one matrix per interval)",
                expected: times.len() - 1,
                got: values.len(),
            });
        }
        let n = values[0].nrows();
        if n == 0 {
            return Err(ScheduleError::Parameter {
                name: "values",
                reason: "matrices must be at least 1×1".into(),
            });
        }
        for v in &values {
            if v.nrows() != n || v.ncols() != n {
                return Err(ScheduleError::Shape {
                    name: "values[k]",
                    expected_rows: n,
                    expected_cols: n,
                    rows: v.nrows(),
                    cols: v.ncols(),
                });
            }
            check_finite("values[k]", v)?;
        }
        Ok(Self { times, values })
    }

    /// Scalar scheduling $s_k \mathbf{1}_n$ on each interval.
    pub fn scalar(times: Vec<f64>, s: &[f64], n: usize) -> Result<Self, ScheduleError> {
        if n == 0 {
            return Err(ScheduleError::Parameter {
                name: "n",
                reason: "must be ≥ 1".into(),
            });
        }
        if !s.iter().all(|v| v.is_finite()) {
            return Err(ScheduleError::NonFinite { name: "s" });
        }
        Self::new(
            times,
            s.iter().map(|&v| DMatrix::identity(n, n) * v).collect(),
        )
    }

    /// The same matrix on every interval.
    pub fn constant(times: Vec<f64>, m: DMatrix<f64>) -> Result<Self, ScheduleError> {
        let k = times.len().saturating_sub(1);
        Self::new(times, vec![m; k])
    }

    /// Grid $t_0..t_K$.
    pub fn times(&self) -> &[f64] {
        &self.times
    }
    /// $\Phi_0..\Phi_{K-1}$.
    pub fn values(&self) -> &[DMatrix<f64>] {
        &self.values
    }
    /// Matrix size $n$.
    pub fn n(&self) -> usize {
        self.values[0].nrows()
    }
    /// Number of intervals $K$.
    pub fn intervals(&self) -> usize {
        self.values.len()
    }
}

/// Piecewise polynomial: on piece $k$, $\Phi(t) = \sum_{j} C_{k,j} (t - t_k)^j$, $t\in[t_k, t_{k+1}]$.
///
/// Deserialization (`{"breaks", "pieces"}`) goes through [`PolySchedule::new`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "PolyFields")]
pub struct PolySchedule {
    breaks: Vec<f64>,
    pieces: Vec<Vec<DMatrix<f64>>>,
    /// $\|C_{k,j}\|_2$, cached for derivative bounds.
    norms: Vec<Vec<f64>>,
}

impl PolySchedule {
    /// `breaks` $t_0 < \dots < t_K$; `pieces[k]` the coefficients $C_{k,0}, C_{k,1}, \dots$
    /// (at least one, all $n\times n$) in powers of $(t - t_k)$.
    pub fn new(breaks: Vec<f64>, pieces: Vec<Vec<DMatrix<f64>>>) -> Result<Self, ScheduleError> {
        check_grid("breaks", &breaks)?;
        if pieces.len() != breaks.len() - 1 {
            return Err(ScheduleError::Count {
                name: "pieces (one per interval)",
                expected: breaks.len() - 1,
                got: pieces.len(),
            });
        }
        let n = pieces
            .first()
            .and_then(|p| p.first())
            .map(|m| m.nrows())
            .unwrap_or(0);
        if n == 0 {
            return Err(ScheduleError::Parameter {
                name: "pieces",
                reason: "every piece needs at least one coefficient, at least 1×1".into(),
            });
        }
        for p in &pieces {
            if p.is_empty() {
                return Err(ScheduleError::Parameter {
                    name: "pieces",
                    reason: "every piece needs at least one coefficient".into(),
                });
            }
            for c in p {
                if c.nrows() != n || c.ncols() != n {
                    return Err(ScheduleError::Shape {
                        name: "pieces[k][j]",
                        expected_rows: n,
                        expected_cols: n,
                        rows: c.nrows(),
                        cols: c.ncols(),
                    });
                }
                check_finite("pieces[k][j]", c)?;
            }
        }
        let norms = pieces
            .iter()
            .map(|p| p.iter().map(norm2).collect())
            .collect();
        Ok(Self {
            breaks,
            pieces,
            norms,
        })
    }

    /// Scalar polynomial scheduling $s(t)\mathbf{1}_n$; `coeffs[k]` are the coefficients of piece $k$
    /// in powers of $(t - t_k)$.
    pub fn scalar(breaks: Vec<f64>, coeffs: &[Vec<f64>], n: usize) -> Result<Self, ScheduleError> {
        if n == 0 {
            return Err(ScheduleError::Parameter {
                name: "n",
                reason: "must be ≥ 1".into(),
            });
        }
        let pieces = coeffs
            .iter()
            .map(|c| c.iter().map(|&v| DMatrix::identity(n, n) * v).collect())
            .collect();
        Self::new(breaks, pieces)
    }

    /// Break points $t_0..t_K$.
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }
    /// Coefficients of every piece.
    pub fn pieces(&self) -> &[Vec<DMatrix<f64>>] {
        &self.pieces
    }
    /// Matrix size.
    pub fn n(&self) -> usize {
        self.pieces[0][0].nrows()
    }

    pub(crate) fn piece_index(&self, t: f64) -> usize {
        locate(&self.breaks, t)
    }

    /// Evaluate piece `k`'s polynomial at `t` (Horner).
    pub(crate) fn eval_piece(&self, k: usize, t: f64) -> DMatrix<f64> {
        let tau = t - self.breaks[k];
        let p = &self.pieces[k];
        let mut acc = p[p.len() - 1].clone();
        for c in p.iter().rev().skip(1) {
            acc = acc * tau + c;
        }
        acc
    }

    /// $\sup_{t\in[a,b]}\|\Phi'(t)\|_2$ bounded above on a sub-interval of piece `k`.
    pub(crate) fn derivative_bound(&self, k: usize, b: f64) -> f64 {
        // The bound is increasing in $\tau = t - t_k \ge 0$, so its value at the right end holds.
        let tau = (b - self.breaks[k]).max(0.0);
        self.norms[k]
            .iter()
            .enumerate()
            .skip(1)
            .map(|(j, &c)| j as f64 * c * tau.powi(j as i32 - 1))
            .sum()
    }

    /// $\Phi(t)$ (right-continuous at break points; the last piece is closed).
    pub fn eval(&self, t: f64) -> DMatrix<f64> {
        self.eval_piece(self.piece_index(t), t)
    }
}

/// Index $k$ with $t \in [t_k, t_{k+1})$, clamped to the grid (the last interval is closed).
pub(crate) fn locate(grid: &[f64], t: f64) -> usize {
    let k = grid.partition_point(|&g| g <= t);
    k.saturating_sub(1).min(grid.len() - 2)
}

type Closure = Arc<dyn Fn(f64) -> DMatrix<f64> + Send + Sync>;

/// A scheduling matrix over time.
#[derive(Clone)]
#[non_exhaustive]
pub enum Schedule {
    /// Piecewise-constant samples.
    Sampled(SampledSchedule),
    /// Piecewise polynomial.
    Polynomial(PolySchedule),
    /// A Lipschitz closure on $[t_0, t_1]$ with $\|\Phi(t) - \Phi(s)\|_2 \le L|t - s|$, built
    /// by [`Schedule::closure`] (its fields are private, so $t_0 < t_1$ and $L \ge 0$ hold).
    Closure(LipschitzSchedule),
}

/// A closure schedule with its validated horizon and Lipschitz constant; only
/// [`Schedule::closure`] builds one.
#[derive(Clone)]
pub struct LipschitzSchedule {
    /// Matrix size.
    n: usize,
    /// Horizon start.
    t0: f64,
    /// Horizon end ($t_1 > t_0$).
    t1: f64,
    /// Lipschitz constant in the spectral norm ($\ge 0$).
    lipschitz: f64,
    /// $t \mapsto \Phi(t)$.
    f: Closure,
}

impl LipschitzSchedule {
    /// Matrix size $n$.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The horizon $(t_0, t_1)$.
    pub fn horizon(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }

    /// The Lipschitz constant $L$ in the spectral norm.
    pub fn lipschitz(&self) -> f64 {
        self.lipschitz
    }
}

impl fmt::Debug for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Schedule::Sampled(s) => f.debug_tuple("Sampled").field(s).finish(),
            Schedule::Polynomial(p) => f.debug_tuple("Polynomial").field(p).finish(),
            Schedule::Closure(c) => f
                .debug_struct("Closure")
                .field("n", &c.n)
                .field("t0", &c.t0)
                .field("t1", &c.t1)
                .field("lipschitz", &c.lipschitz)
                .finish_non_exhaustive(),
        }
    }
}

impl From<SampledSchedule> for Schedule {
    fn from(s: SampledSchedule) -> Self {
        Schedule::Sampled(s)
    }
}
impl From<PolySchedule> for Schedule {
    fn from(p: PolySchedule) -> Self {
        Schedule::Polynomial(p)
    }
}

impl Schedule {
    /// A closure schedule on $[t_0, t_1]$; `lipschitz` must bound $\|\Phi'\|_2$ (it is what makes
    /// sup/inf bounds over the closure certified). The closure must return $n\times n$ finite
    /// matrices; this is checked whenever it is evaluated.
    ///
    /// # Errors
    ///
    /// [`ScheduleError::Grid`] naming `[t0, t1]` unless $t_0 < t_1$ (both finite), and
    /// [`ScheduleError::Parameter`] naming `n` for $n = 0$ or `lipschitz` for a negative or
    /// non-finite constant.
    ///
    /// ```
    /// use nalgebra::DMatrix;
    /// use qsr_sched::scheduling::Schedule;
    ///
    /// let ramp = |t: f64| DMatrix::from_element(1, 1, t);
    /// assert!(Schedule::closure(1, 0.0, 1.0, 1.0, ramp).is_ok());
    /// let err = Schedule::closure(1, 0.0, 1.0, -1.0, ramp).unwrap_err();
    /// assert!(err.to_string().contains("lipschitz"));
    /// ```
    pub fn closure(
        n: usize,
        t0: f64,
        t1: f64,
        lipschitz: f64,
        f: impl Fn(f64) -> DMatrix<f64> + Send + Sync + 'static,
    ) -> Result<Self, ScheduleError> {
        check_grid("[t0, t1]", &[t0, t1])?;
        if n == 0 {
            return Err(ScheduleError::Parameter {
                name: "n",
                reason: "must be ≥ 1".into(),
            });
        }
        if !(lipschitz.is_finite() && lipschitz >= 0.0) {
            return Err(ScheduleError::Parameter {
                name: "lipschitz",
                reason: format!("must be finite and ≥ 0, got {lipschitz}"),
            });
        }
        Ok(Schedule::Closure(LipschitzSchedule {
            n,
            t0,
            t1,
            lipschitz,
            f: Arc::new(f),
        }))
    }

    /// Matrix size $n$.
    pub fn n(&self) -> usize {
        match self {
            Schedule::Sampled(s) => s.n(),
            Schedule::Polynomial(p) => p.n(),
            Schedule::Closure(c) => c.n,
        }
    }

    /// $(t_0, t_K)$.
    pub fn horizon(&self) -> (f64, f64) {
        let g = self.breakpoints();
        (g[0], g[g.len() - 1])
    }

    /// Times at which the representation may be discontinuous (grid or break points).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Schedule::Sampled(s) => s.times.clone(),
            Schedule::Polynomial(p) => p.breaks.clone(),
            Schedule::Closure(c) => vec![c.t0, c.t1],
        }
    }

    /// Piecewise constant (then every bound over it is exact).
    pub fn is_piecewise_constant(&self) -> bool {
        matches!(self, Schedule::Sampled(_))
    }

    /// $\Phi(t)$ (right-continuous at break points).
    pub fn eval(&self, t: f64) -> Result<DMatrix<f64>, ScheduleError> {
        self.eval_in_cell(t, t)
    }

    /// $\Phi$ at `t` as the continuous extension of the piece that contains `inside`
    /// (so a cell's end points are evaluated as limits from within the cell).
    pub(crate) fn eval_in_cell(&self, t: f64, inside: f64) -> Result<DMatrix<f64>, ScheduleError> {
        match self {
            Schedule::Sampled(s) => Ok(s.values[locate(&s.times, inside)].clone()),
            Schedule::Polynomial(p) => Ok(p.eval_piece(p.piece_index(inside), t)),
            Schedule::Closure(c) => {
                let (n, m) = (&c.n, (c.f)(t));
                if m.nrows() != *n || m.ncols() != *n {
                    return Err(ScheduleError::Shape {
                        name: "closure value",
                        expected_rows: *n,
                        expected_cols: *n,
                        rows: m.nrows(),
                        cols: m.ncols(),
                    });
                }
                check_finite("closure value", &m)?;
                Ok(m)
            }
        }
    }

    /// Upper bound on $\|\Phi'(t)\|_2$ on a cell $[a, b]$ inside one piece (0 when constant there).
    pub(crate) fn derivative_bound(&self, a: f64, b: f64) -> f64 {
        match self {
            Schedule::Sampled(_) => 0.0,
            Schedule::Polynomial(p) => p.derivative_bound(p.piece_index(0.5 * (a + b)), b),
            Schedule::Closure(c) => c.lipschitz,
        }
    }

    /// Piecewise-constant version on `grid`: $\Phi_k = \Phi(\tfrac12(t_k + t_{k+1}))$ (a
    /// discretization, *not* the same system; for the checker).
    pub fn sample_midpoints(&self, grid: &[f64]) -> Result<SampledSchedule, ScheduleError> {
        check_grid("grid", grid)?;
        let (t0, t1) = self.horizon();
        if grid[0] < t0 || grid[grid.len() - 1] > t1 {
            return Err(ScheduleError::Incompatible {
                reason: format!(
                    "grid [{}, {}] leaves the horizon [{t0}, {t1}]",
                    grid[0],
                    grid[grid.len() - 1]
                ),
            });
        }
        let vals = grid
            .windows(2)
            .map(|w| self.eval(0.5 * (w[0] + w[1])))
            .collect::<Result<Vec<_>, _>>()?;
        SampledSchedule::new(grid.to_vec(), vals)
    }
}
