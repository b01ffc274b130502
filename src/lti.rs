//! Continuous-time LTI systems $\dot x = Ax + Bu$, $y = Cx + Du$.
//!
//! * Stability ([`StateSpace::is_hurwitz`]): $A$ is Hurwitz when a Lyapunov certificate is
//!   found: $X \succ 0$ with $A_b^\top X + XA_b = -I + R$, $\|R\| < 1$ (residual and its rounding
//!   bound checked), for $A_b = D^{-1}AD$ balanced by exact powers of two. This is not fooled by
//!   stiffness or Jordan blocks, as a margin relative to $\|A\|$ on the eigenvalues is.
//! * Frequency response $G(j\omega) = C(j\omega I - A)^{-1}B + D$, by one complex LU solve.
//! * Exact zero-order-hold discretization on a step $h$ through the block exponential
//!   $\exp\!\left(\begin{bmatrix} A & B \\ 0 & 0\end{bmatrix} h\right) =
//!   \begin{bmatrix} A_d & B_d \\ 0 & I\end{bmatrix}$ (Van Loan), so that a piecewise-constant
//!   input is simulated without any ODE integration error.

use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::linalg::{all_finite, all_finite_complex, exponent, ldexp, max_abs, unit_pow2, CMatrix};
use crate::tolerance::{LYAPUNOV_PD_RTOL, LYAPUNOV_RESIDUAL_MAX};

/// Errors of the LTI layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LtiError {
    /// A matrix has a NaN or infinite entry.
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
    /// A dimension is zero.
    #[error("{name} must have at least one {what}")]
    Empty {
        name: &'static str,
        what: &'static str,
    },
    /// $j\omega$ is (numerically) an eigenvalue of $A$.
    #[error("G(jω) is undefined at ω = {omega}: jω is an eigenvalue of A")]
    PoleOnAxis { omega: f64 },
    /// $G(j\omega)$ exists but an entry is beyond the range of double precision.
    #[error("G(jω) at ω = {omega} overflows double precision (an entry above 1.8e308)")]
    Overflow { omega: f64 },
    /// Bad simulation input.
    #[error("simulation input {name}: {reason}")]
    Signal { name: &'static str, reason: String },
}

/// A state-space realization $(A, B, C, D)$.
///
/// Deserialization goes through [`StateSpace::new`], so a deserialized system is as valid as a
/// constructed one (a 1×2 `a` is refused with an error naming `A`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StateSpaceFields")]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    /// [`StateSpace::is_hurwitz`] and [`StateSpace::poles`], each computed once (a Lyapunov
    /// solve, a Schur form): the fields are immutable.
    #[serde(skip)]
    memo: Memo,
}

/// The memo of [`StateSpace::is_hurwitz`] and [`StateSpace::poles`]: not part of the value
/// (equal systems compare equal whether or not either has been asked).
#[derive(Debug, Clone, Default)]
struct Memo {
    hurwitz: std::sync::OnceLock<bool>,
    poles: std::sync::OnceLock<Vec<Complex<f64>>>,
}

impl PartialEq for Memo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// The serialized fields of a [`StateSpace`], validated by [`StateSpace::new`] on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StateSpaceFields {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

impl TryFrom<StateSpaceFields> for StateSpace {
    type Error = LtiError;

    fn try_from(f: StateSpaceFields) -> Result<Self, LtiError> {
        StateSpace::new(f.a, f.b, f.c, f.d)
    }
}

/// Sampled trajectory of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// $x(t_k)$, $k = 0..K$.
    pub states: Vec<DVector<f64>>,
    /// $y(t_k)$ with the input held on $[t_k, t_{k+1})$ ($u_K$ repeats $u_{K-1}$).
    pub outputs: Vec<DVector<f64>>,
}

impl StateSpace {
    /// Validate and build. $A$ is $n\times n$ with $n \ge 1$, $B$ is $n\times n_u$, $C$ is
    /// $n_y\times n$, $D$ is $n_y\times n_u$, all finite, $n_u, n_y \ge 1$.
    ///
    /// # Errors
    ///
    /// [`LtiError::NonFinite`] for a NaN or infinite entry, [`LtiError::Empty`] for no state,
    /// input or output, and [`LtiError::Shape`] naming `A`, `B`, `C` or `D` when a size does
    /// not fit.
    ///
    /// ```
    /// use nalgebra::DMatrix;
    /// use qsr_sched::StateSpace;
    ///
    /// let m = |x: f64| DMatrix::from_element(1, 1, x);
    /// let lag = StateSpace::new(m(-1.0), m(1.0), m(1.0), m(0.0))?; // 1/(s + 1)
    /// assert_eq!((lag.n_x(), lag.n_u(), lag.n_y()), (1, 1, 1));
    /// // A 1×2 A is refused, naming A.
    /// let bad = StateSpace::new(DMatrix::zeros(1, 2), m(1.0), m(1.0), m(0.0));
    /// assert!(bad.unwrap_err().to_string().starts_with("A must be 1×1"));
    /// # Ok::<(), qsr_sched::lti::LtiError>(())
    /// ```
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, LtiError> {
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if !all_finite(m) {
                return Err(LtiError::NonFinite { name });
            }
        }
        let n = a.nrows();
        if n == 0 {
            return Err(LtiError::Empty {
                name: "A",
                what: "state",
            });
        }
        if a.ncols() != n {
            return Err(LtiError::Shape {
                name: "A",
                expected_rows: n,
                expected_cols: n,
                rows: a.nrows(),
                cols: a.ncols(),
            });
        }
        if b.nrows() != n {
            return Err(LtiError::Shape {
                name: "B",
                expected_rows: n,
                expected_cols: b.ncols(),
                rows: b.nrows(),
                cols: b.ncols(),
            });
        }
        if b.ncols() == 0 {
            return Err(LtiError::Empty {
                name: "B",
                what: "input (column)",
            });
        }
        if c.ncols() != n {
            return Err(LtiError::Shape {
                name: "C",
                expected_rows: c.nrows(),
                expected_cols: n,
                rows: c.nrows(),
                cols: c.ncols(),
            });
        }
        if c.nrows() == 0 {
            return Err(LtiError::Empty {
                name: "C",
                what: "output (row)",
            });
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return Err(LtiError::Shape {
                name: "D",
                expected_rows: c.nrows(),
                expected_cols: b.ncols(),
                rows: d.nrows(),
                cols: d.ncols(),
            });
        }
        Ok(Self {
            a,
            b,
            c,
            d,
            memo: Memo::default(),
        })
    }

    /// $A$.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }
    /// $B$.
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }
    /// $C$.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }
    /// $D$.
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// State dimension $n_x$.
    pub fn n_x(&self) -> usize {
        self.a.nrows()
    }
    /// Input dimension $n_u$.
    pub fn n_u(&self) -> usize {
        self.b.ncols()
    }
    /// Output dimension $n_y$.
    pub fn n_y(&self) -> usize {
        self.c.nrows()
    }

    /// Largest absolute entry over $A, B, C, D$.
    pub fn scale(&self) -> f64 {
        max_abs(&self.a)
            .max(max_abs(&self.b))
            .max(max_abs(&self.c))
            .max(max_abs(&self.d))
    }

    /// Eigenvalues of $A$. If the (iteration-capped) Schur decomposition does not converge, the
    /// poles are reported as NaN, so that $A$ counts as not Hurwitz rather than hanging.
    pub fn poles(&self) -> Vec<Complex<f64>> {
        self.memo
            .poles
            .get_or_init(|| {
                crate::linalg::eigenvalues(&self.a)
                    .unwrap_or_else(|| vec![Complex::new(f64::NAN, f64::NAN); self.n_x()])
            })
            .clone()
    }

    /// Largest real part of the eigenvalues of $A$ (the spectral abscissa).
    pub fn spectral_abscissa(&self) -> f64 {
        let poles = self.poles();
        if poles.iter().any(|z| !z.re.is_finite()) {
            return f64::NAN;
        }
        poles.iter().fold(f64::NEG_INFINITY, |m, z| m.max(z.re))
    }

    /// $A$ Hurwitz (every eigenvalue in the open left half-plane), decided by a certificate.
    ///
    /// The rule: $A$ is balanced by a diagonal similarity of exact powers of two,
    /// $A_b = D^{-1}AD$ (same eigenvalues, no rounding; see `balance`); when the computed poles
    /// (those of [`poles`](Self::poles)) do not already show an eigenvalue in the closed right
    /// half-plane beyond the backward error $8n\epsilon\|A_b\|_F$, the Lyapunov equation
    /// $A_b^\top X + XA_b = -I$ is solved (Bartels–Stewart on the real Schur form, the complex
    /// one as a fallback) and `true` is returned only when $X \succ 0$ with a margin
    /// ([`LYAPUNOV_PD_RTOL`] on $\lambda_{\min}$ of $X$ scaled to a unit diagonal) and
    /// $\|A_b^\top X + XA_b + I\|_F$ plus its rounding bound is below [`LYAPUNOV_RESIDUAL_MAX`] $< 1$: then $A_b^\top X + XA_b \prec 0$ with $X \succ 0$, which
    /// proves $A$ Hurwitz. So "not Hurwitz" means no certificate exists in double precision: a
    /// pole on or right of the axis, or one within rounding of it.
    pub fn is_hurwitz(&self) -> bool {
        *self.memo.hurwitz.get_or_init(|| self.hurwitz_uncached())
    }

    fn hurwitz_uncached(&self) -> bool {
        if !crate::linalg::all_finite(&self.a) {
            return false;
        }
        let ab = balance(&self.a);
        // The memoised poles (LAPACK balances A itself, and the frequency grid needs them
        // anyway); NaN poles (no convergence) leave the decision to the certificate.
        let n = ab.nrows() as f64;
        let backward = 8.0 * n * f64::EPSILON * ab.norm();
        if self.poles().iter().any(|z| z.re > backward) {
            return false;
        }
        // Aᵀ has the spectrum of A: a certificate for either proves A Hurwitz (the transpose
        // makes a lower-triangular A upper-triangular, see `solve_lyapunov`).
        lyapunov_certificate(&ab) || lyapunov_certificate(&ab.transpose())
    }

    /// $G(j\omega) = C(j\omega I - A)^{-1}B + D$. `omega = ∞` gives $D$.
    ///
    /// The solve runs on data scaled by exact powers of two into $[1, 2)$ ($j\omega I - A$ by
    /// $\max(|\omega|, \|A\|_{\max})$, $B$ and $C$ by their largest entries) and the scalings
    /// are undone on $G$ alone, so no intermediate overflows where $G$ is representable.
    ///
    /// # Errors
    /// [`LtiError::PoleOnAxis`] when the scaled $j\omega I - A$ is singular in floating point,
    /// [`LtiError::Overflow`] when an entry of $G(j\omega)$ is not representable, and
    /// [`LtiError::Signal`] for a NaN `omega`.
    pub fn freq_response(&self, omega: f64) -> Result<CMatrix, LtiError> {
        if omega.is_infinite() {
            return Ok(crate::linalg::to_complex(&self.d));
        }
        if omega.is_nan() {
            return Err(LtiError::Signal {
                name: "omega",
                reason: "is NaN".into(),
            });
        }
        let sigma = unit_pow2(max_abs(&self.a).max(omega.abs()));
        let (beta, gamma) = (unit_pow2(max_abs(&self.b)), unit_pow2(max_abs(&self.c)));
        let mut m: CMatrix = self.a.map(|v| Complex::new(-v * sigma, 0.0));
        for i in 0..self.n_x() {
            m[(i, i)] += Complex::new(0.0, omega * sigma);
        }
        let rhs = crate::linalg::to_complex(&(&self.b * beta));
        let y = m.lu().solve(&rhs).ok_or(LtiError::PoleOnAxis { omega })?;
        if !all_finite_complex(&y) {
            return Err(LtiError::PoleOnAxis { omega });
        }
        // (σ(jωI − A))·y = βB gives x = (σ/β)·y, and Cx = (σ/(βγ))·(γC)y.
        let e = [sigma, beta, gamma].map(|p| exponent(p).unwrap_or(0));
        let e = e[0] - e[1] - e[2];
        let cy = crate::linalg::to_complex(&(&self.c * gamma)) * y;
        let g = CMatrix::from_fn(self.n_y(), self.n_u(), |i, j| {
            let z = cy[(i, j)];
            Complex::new(ldexp(z.re, e), ldexp(z.im, e)) + self.d[(i, j)]
        });
        representable(g, omega)
    }

    /// Exact zero-order-hold discretization $(A_d, B_d)$ on step $h > 0$.
    pub fn zoh(&self, h: f64) -> Result<(DMatrix<f64>, DMatrix<f64>), LtiError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(LtiError::Signal {
                name: "h",
                reason: format!("step must be finite and > 0, got {h}"),
            });
        }
        let (n, m) = (self.n_x(), self.n_u());
        let mut blk = DMatrix::zeros(n + m, n + m);
        blk.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        blk.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
        let e = blk.exp();
        Ok((
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, m)).into_owned(),
        ))
    }

    /// Simulate with the input held constant on each interval $[t_k, t_{k+1})$ of `times`
    /// (`inputs[k]` is $u$ on interval $k$; there are `times.len() - 1` of them), exactly.
    pub fn simulate_piecewise_constant(
        &self,
        times: &[f64],
        inputs: &[DVector<f64>],
        x0: &DVector<f64>,
    ) -> Result<Trajectory, LtiError> {
        if times.len() < 2 {
            return Err(LtiError::Signal {
                name: "times",
                reason: "needs at least two instants".into(),
            });
        }
        if times
            .windows(2)
            .any(|w| !(w[1] > w[0]) || !w[1].is_finite())
            || !times[0].is_finite()
        {
            return Err(LtiError::Signal {
                name: "times",
                reason: "must be finite and strictly increasing".into(),
            });
        }
        if inputs.len() != times.len() - 1 {
            return Err(LtiError::Signal {
                name: "inputs",
                reason: format!(
                    "needs one input per interval ({}), got {}",
                    times.len() - 1,
                    inputs.len()
                ),
            });
        }
        if x0.len() != self.n_x() || !x0.iter().all(|v| v.is_finite()) {
            return Err(LtiError::Signal {
                name: "x0",
                reason: format!("must be a finite vector of length n_x = {}", self.n_x()),
            });
        }
        if let Some(k) = inputs
            .iter()
            .position(|u| u.len() != self.n_u() || !u.iter().all(|v| v.is_finite()))
        {
            return Err(LtiError::Signal {
                name: "inputs",
                reason: format!(
                    "input {k} must be a finite vector of length n_u = {}",
                    self.n_u()
                ),
            });
        }
        let mut states = Vec::with_capacity(times.len());
        let mut outputs = Vec::with_capacity(times.len());
        let mut x = x0.clone();
        let mut cache: Option<(f64, DMatrix<f64>, DMatrix<f64>)> = None;
        for k in 0..times.len() - 1 {
            let h = times[k + 1] - times[k];
            // Uniform grids reuse one exponential.
            let reuse = matches!(&cache, Some((hc, _, _)) if (hc - h).abs() <= 1e-14 * h.abs());
            if !reuse {
                let (ad, bd) = self.zoh(h)?;
                cache = Some((h, ad, bd));
            }
            let (_, ad, bd) = cache.as_ref().expect("set above");
            states.push(x.clone());
            outputs.push(&self.c * &x + &self.d * &inputs[k]);
            x = ad * &x + bd * &inputs[k];
        }
        let last = inputs.last().expect("at least one interval");
        outputs.push(&self.c * &x + &self.d * last);
        states.push(x);
        Ok(Trajectory { states, outputs })
    }
}

/// A computed response $G(j\omega)$ itself when every entry is finite, else
/// [`LtiError::Overflow`]: the solve behind it was finite, so a non-finite entry is an overflow
/// of the product (shared by [`StateSpace::freq_response`] and the Hessenberg evaluator).
pub(crate) fn representable(g: CMatrix, omega: f64) -> Result<CMatrix, LtiError> {
    if all_finite_complex(&g) {
        Ok(g)
    } else {
        Err(LtiError::Overflow { omega })
    }
}

/// Diagonal similarity $D^{-1}AD$ with $D$ of exact powers of two (Parlett–Reinsch sweeps on the
/// off-diagonal row and column sums, each floored at $\max_i |a_{ii}|$ so that a zero column,
/// as in a Jordan block, lets its row shrink to the diagonal's scale).
fn balance(a: &DMatrix<f64>) -> DMatrix<f64> {
    const SWEEPS: usize = 40;
    let n = a.nrows();
    let mut m = a.clone();
    let floor = (0..n)
        .map(|i| a[(i, i)].abs())
        .fold(0.0_f64, f64::max)
        .max(f64::MIN_POSITIVE);
    for _ in 0..SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&k| k != i).map(|k| m[(k, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&k| k != i).map(|k| m[(i, k)].abs()).sum();
            let (c, r) = (c.max(floor), r.max(floor));
            // f = 2^e with f² ≈ r / c: column i times f, row i divided by f.
            // (An overflowing r / c saturates the cast and is clamped below; NaN casts to 0.)
            let e = ((r / c).log2() / 2.0).round() as i32;
            if e.abs() < 1 {
                continue;
            }
            let f = 2f64.powi(e.clamp(-60, 60));
            for k in 0..n {
                if k != i {
                    m[(k, i)] *= f;
                    m[(i, k)] /= f;
                }
            }
            changed = true;
        }
        if !changed {
            break;
        }
    }
    if crate::linalg::all_finite(&m) {
        m
    } else {
        a.clone()
    }
}

/// Whether the Lyapunov equation $A^\top X + XA = -I$ has a solution $X \succ 0$ shown in
/// floating point (see [`StateSpace::is_hurwitz`]).
fn lyapunov_certificate(a: &DMatrix<f64>) -> bool {
    // LAPACK's real Schur form first; nalgebra's complex one (substitution without `dtrsyl`'s
    // floor on t_ii + t_jj) when that solution does not make a certificate.
    solve_lyapunov(a).is_some_and(|x| lyapunov_certifies(a, x))
        || solve_lyapunov_complex(a).is_some_and(|x| lyapunov_certifies(a, x))
}

/// Whether $X$ (symmetrized) is positive definite and $A^\top X + XA + I$ below
/// [`LYAPUNOV_RESIDUAL_MAX`] with its rounding bound.
fn lyapunov_certifies(a: &DMatrix<f64>, x: DMatrix<f64>) -> bool {
    let n = a.nrows();
    let x = crate::linalg::symmetrize(&x);
    if !crate::linalg::all_finite(&x) {
        return false;
    }
    // X ≻ 0 iff its unit-diagonal scaling X̃ = D X D (D = diag(X)^(-1/2)) is, and λ_min(X̃) is
    // computed to about n·ε (‖X̃‖ ≤ n) however stiff A, hence however ill-conditioned X, is.
    let d: Vec<f64> = (0..n).map(|i| x[(i, i)]).collect();
    if d.iter().any(|v| !(*v > 0.0)) {
        return false;
    }
    let x_unit = DMatrix::from_fn(n, n, |i, j| x[(i, j)] / (d[i].sqrt() * d[j].sqrt()));
    if !(crate::linalg::lambda_min(&x_unit) > LYAPUNOV_PD_RTOL * n as f64) {
        return false;
    }
    let r = a.transpose() * &x + &x * a + DMatrix::identity(n, n);
    // Componentwise rounding bound of the products and sums: γ (|Aᵀ||X| + |X||A| + I).
    let gamma = lyapunov_rounding(n);
    let (aa, xa) = (a.abs(), x.abs());
    let bound = (aa.transpose() * &xa + &xa * &aa + DMatrix::identity(n, n)) * gamma;
    let total = r.norm() + bound.norm();
    total.is_finite() && total < LYAPUNOV_RESIDUAL_MAX
}

/// The relative rounding of forming $A^\top X + XA + I$ entrywise, $(n + 3)\varepsilon$ with
/// $\varepsilon = 2u$: twice the $\gamma_{n+3} \approx (n + 3)u$ of $n$-term dot products, two
/// sums and the identity.
fn lyapunov_rounding(n: usize) -> f64 {
    (n as f64 + 3.0) * f64::EPSILON
}

/// $X$ with $A^\top X + XA = -I$ by Bartels–Stewart on the real Schur form
/// ([`crate::linalg::lyapunov`]; an upper-triangular $A$ is used as its own Schur form, which
/// keeps the solution of a stiff triangular system exact to rounding); `None` when LAPACK fails
/// or reports (nearly) common eigenvalues of $A$ and $-A$. The caller judges the result.
fn solve_lyapunov(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    crate::linalg::lyapunov(a, &-DMatrix::identity(n, n))
        .ok()
        .flatten()
}

/// The fallback of [`solve_lyapunov`]: $X$ with $A^\top X + XA = -I$ by Bartels–Stewart on the
/// complex Schur form
/// $A = QTQ^*$: $T^*Y + YT = -I$ ($Y = Q^*XQ$) by substitution; `None` when the Schur
/// decomposition does not converge or $\bar t_{ii} + t_{jj}$ vanishes (eigenvalues $\lambda_i,
/// \lambda_j$ with $\bar\lambda_i + \lambda_j = 0$: no unique solution).
fn solve_lyapunov_complex(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    // An upper-triangular A comes back as its own Schur form (Q = I: nalgebra's Householder
    // steps skip zero columns and every subdiagonal deflates at once), so the solution of a
    // stiff triangular system is exact to rounding
    // (`a_stiff_triangular_lyapunov_solve_is_exact_entrywise`).
    let (q, t) = nalgebra::linalg::Schur::try_new(
        crate::linalg::to_complex(a),
        f64::EPSILON,
        crate::linalg::SCHUR_MAX_ITER,
    )?
    .unpack();
    let mut y: DMatrix<Complex<f64>> = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            let mut rhs = if i == j {
                Complex::new(-1.0, 0.0)
            } else {
                Complex::new(0.0, 0.0)
            };
            for k in 0..i {
                rhs -= t[(k, i)].conj() * y[(k, j)];
            }
            for k in 0..j {
                rhs -= y[(i, k)] * t[(k, j)];
            }
            let d = t[(i, i)].conj() + t[(j, j)];
            // Only an exact zero stops the solve: a tiny divisor gives a huge X, which the
            // residual and definiteness checks of the caller then judge.
            if d.norm() == 0.0 || !d.norm().is_finite() {
                return None;
            }
            y[(i, j)] = rhs / d;
        }
    }
    let x = &q * y * q.adjoint();
    Some(x.map(|z| z.re))
}

#[cfg(test)]
#[path = "lti_balance_tests.rs"]
mod balance_tests;
