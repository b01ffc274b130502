//! QSR supply rates (paper: Definition `def:QSR-Dissipativity`) and truncated inner products.
//!
//! A causal system $\mathcal{G}: u \mapsto y$ with state $x$ is *QSR-dissipative* with
//! $Q \in \mathbb{S}^{n_y}$, $S \in \mathbb{R}^{n_y\times n_u}$, $R \in \mathbb{S}^{n_u}$ if there
//! is a
//! storage $V \ge 0$ with
//! $$\langle y, Qy\rangle_T + 2\langle y, Su\rangle_T + \langle u, Ru\rangle_T \ge V(x(T)) -
//! V(x(0))
//! \quad \forall u \in \mathcal{L}_{2e},\ T \ge 0,$$
//! where $\langle u, y\rangle_T = \int_0^T u^\top y\,dt$ (Definition "Truncated Inner Product").
//!
//! The special cases of the definition are built by [`SupplyRate::passive`],
//! [`SupplyRate::isp`], [`SupplyRate::osp`], [`SupplyRate::l2_gain`], [`SupplyRate::vsp`],
//! [`SupplyRate::conic_ab`] and [`SupplyRate::conic_cr`]; [`SupplyRate::classify`] recognises
//! them (up to a positive scaling of the triple, which does not change the property).
//!
//! Truncated inner products of sampled signals are computed exactly for the two interpolations
//! of the samples a user can mean ([`Interpolation`]): piecewise constant (sample held on
//! $[t_k, t_{k+1})$, integral $h_k\, a_k^\top b_k$) and piecewise linear (the trapezoid-like
//! rule $\tfrac{h_k}{6}(2a_k^\top b_k + a_k^\top b_{k+1} + a_{k+1}^\top b_k + 2a_{k+1}^\top
//! b_{k+1})$,
//! which is exact for the product of two linear functions).

mod truncated;

pub use truncated::truncated_inner_products;

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::linalg::{all_finite, asymmetry, max_abs, symmetrize};
use crate::tolerance::{scaled, RANK_RTOL, SYMMETRY_RTOL};

/// Errors of the supply-rate layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SupplyError {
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
    /// Q or R is not symmetric.
    #[error("{name} must be symmetric: max |{name} - {name}ᵀ| = {asymmetry:e} exceeds the tolerance {tolerance:e}")]
    NotSymmetric {
        name: &'static str,
        asymmetry: f64,
        tolerance: f64,
    },
    /// A scalar parameter of a special case is out of its range.
    #[error("parameter {name} = {value} is invalid: {reason}")]
    Parameter {
        name: &'static str,
        value: f64,
        reason: &'static str,
    },
    /// Sampled signals are inconsistent.
    #[error("signal {name}: {reason}")]
    Signal { name: &'static str, reason: String },
}

/// The triple $(Q, S, R)$ of a QSR supply rate $w(u, y) = y^\top Q y + 2 y^\top S u + u^\top R u$.
///
/// Deserialization goes through [`SupplyRate::new`], so a deserialized supply is as valid as a
/// constructed one (a 1×2 `q` is refused with an error naming `Q`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SupplyRateFields")]
pub struct SupplyRate {
    q: DMatrix<f64>,
    s: DMatrix<f64>,
    r: DMatrix<f64>,
}

/// The serialized fields of a [`SupplyRate`], validated by [`SupplyRate::new`] on the way in.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SupplyRateFields {
    q: DMatrix<f64>,
    s: DMatrix<f64>,
    r: DMatrix<f64>,
}

impl TryFrom<SupplyRateFields> for SupplyRate {
    type Error = SupplyError;

    fn try_from(f: SupplyRateFields) -> Result<Self, SupplyError> {
        SupplyRate::new(f.q, f.s, f.r)
    }
}

/// A special case of QSR-dissipativity listed in Definition `def:QSR-Dissipativity`, with its
/// parameters read off the (normalised) triple.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub enum SpecialCase {
    /// $Q = 0,\ S = \tfrac12 I,\ R = 0$.
    Passive,
    /// $Q = 0,\ S = \tfrac12 I,\ R = -\delta I$, $\delta > 0$.
    InputStrictlyPassive { delta: f64 },
    /// $Q = -\varepsilon I,\ S = \tfrac12 I,\ R = 0$, $\varepsilon > 0$.
    OutputStrictlyPassive { epsilon: f64 },
    /// $Q = -\varepsilon I,\ S = \tfrac12 I,\ R = -\delta I$.
    VeryStrictlyPassive { epsilon: f64, delta: f64 },
    /// $Q = -I,\ S = 0,\ R = \gamma^2 I$.
    FiniteL2Gain { gamma: f64 },
    /// $Q = -I,\ S = cI,\ R = (r^2 - c^2)I$ with $a = c - r$, $b = c + r$.
    Conic { a: f64, b: f64, c: f64, r: f64 },
}

/// How sampled signals are read between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// $u(t) = u_k$ on $[t_k, t_{k+1})$ (zero-order hold).
    PiecewiseConstant,
    /// $u$ linear between samples.
    PiecewiseLinear,
}

fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), SupplyError> {
    if all_finite(m) {
        Ok(())
    } else {
        Err(SupplyError::NonFinite { name })
    }
}

/// Check symmetry within [`SYMMETRY_RTOL`] (scaled) and return the symmetrized matrix.
pub(crate) fn checked_symmetric(
    name: &'static str,
    m: &DMatrix<f64>,
) -> Result<DMatrix<f64>, SupplyError> {
    if m.nrows() != m.ncols() {
        return Err(SupplyError::Shape {
            name,
            expected_rows: m.nrows(),
            expected_cols: m.nrows(),
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    let asym = asymmetry(m);
    let tol = scaled(SYMMETRY_RTOL, max_abs(m), m.nrows());
    if asym > tol {
        return Err(SupplyError::NotSymmetric {
            name,
            asymmetry: asym,
            tolerance: tol,
        });
    }
    Ok(symmetrize(m))
}

fn positive(name: &'static str, value: f64) -> Result<f64, SupplyError> {
    if !value.is_finite() {
        return Err(SupplyError::Parameter {
            name,
            value,
            reason: "must be finite",
        });
    }
    if value <= 0.0 {
        return Err(SupplyError::Parameter {
            name,
            value,
            reason: "must be > 0",
        });
    }
    Ok(value)
}

fn dimension(n: usize) -> Result<usize, SupplyError> {
    if n == 0 {
        return Err(SupplyError::Parameter {
            name: "n",
            value: 0.0,
            reason: "dimension must be ≥ 1",
        });
    }
    Ok(n)
}

impl SupplyRate {
    /// Build a supply rate from $Q$ ($n_y\times n_y$), $S$ ($n_y\times n_u$) and $R$ ($n_u\times
    /// n_u$),
    /// validating finiteness, shapes and the symmetry of $Q$ and $R$ (then symmetrized).
    ///
    /// # Errors
    ///
    /// [`SupplyError::NonFinite`] for a NaN or infinite entry, [`SupplyError::Shape`] naming
    /// `Q`, `S` or `R` when the sizes do not fit ($S$ must be at least 1×1), and
    /// [`SupplyError::NotSymmetric`] when $Q$ or $R$ is not symmetric within the tolerance.
    ///
    /// ```
    /// use nalgebra::DMatrix;
    /// use qsr_sched::SupplyRate;
    ///
    /// let m = |x: f64| DMatrix::from_element(1, 1, x);
    /// let osp = SupplyRate::new(m(-1.0), m(0.5), m(0.0))?;
    /// assert_eq!(osp, SupplyRate::osp(1, 1.0)?);
    /// // A 1×2 Q for one output is refused, naming Q.
    /// let bad = SupplyRate::new(DMatrix::zeros(1, 2), m(0.5), m(0.0));
    /// assert!(bad.unwrap_err().to_string().starts_with("Q must be 1×1"));
    /// # Ok::<(), qsr_sched::supply::SupplyError>(())
    /// ```
    pub fn new(q: DMatrix<f64>, s: DMatrix<f64>, r: DMatrix<f64>) -> Result<Self, SupplyError> {
        check_finite("Q", &q)?;
        check_finite("S", &s)?;
        check_finite("R", &r)?;
        let (ny, nu) = (s.nrows(), s.ncols());
        if ny == 0 || nu == 0 {
            return Err(SupplyError::Shape {
                name: "S",
                expected_rows: ny.max(1),
                expected_cols: nu.max(1),
                rows: ny,
                cols: nu,
            });
        }
        if q.nrows() != ny || q.ncols() != ny {
            return Err(SupplyError::Shape {
                name: "Q",
                expected_rows: ny,
                expected_cols: ny,
                rows: q.nrows(),
                cols: q.ncols(),
            });
        }
        if r.nrows() != nu || r.ncols() != nu {
            return Err(SupplyError::Shape {
                name: "R",
                expected_rows: nu,
                expected_cols: nu,
                rows: r.nrows(),
                cols: r.ncols(),
            });
        }
        let q = checked_symmetric("Q", &q)?;
        let r = checked_symmetric("R", &r)?;
        Ok(Self { q, s, r })
    }

    /// Passive: $Q = 0$, $S = \tfrac12 I_n$, $R = 0$.
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for $n = 0$.
    pub fn passive(n: usize) -> Result<Self, SupplyError> {
        let n = dimension(n)?;
        Self::new(
            DMatrix::zeros(n, n),
            DMatrix::identity(n, n) * 0.5,
            DMatrix::zeros(n, n),
        )
    }

    /// Input strictly passive: $Q = 0$, $S = \tfrac12 I$, $R = -\delta I$, $\delta > 0$.
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for $n = 0$ or a `delta` that is not
    /// finite and positive.
    pub fn isp(n: usize, delta: f64) -> Result<Self, SupplyError> {
        let n = dimension(n)?;
        let delta = positive("delta", delta)?;
        Self::new(
            DMatrix::zeros(n, n),
            DMatrix::identity(n, n) * 0.5,
            DMatrix::identity(n, n) * -delta,
        )
    }

    /// Output strictly passive: $Q = -\varepsilon I$, $S = \tfrac12 I$, $R = 0$, $\varepsilon > 0$.
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for $n = 0$ or an `epsilon` that is not
    /// finite and positive.
    pub fn osp(n: usize, epsilon: f64) -> Result<Self, SupplyError> {
        let n = dimension(n)?;
        let epsilon = positive("epsilon", epsilon)?;
        Self::new(
            DMatrix::identity(n, n) * -epsilon,
            DMatrix::identity(n, n) * 0.5,
            DMatrix::zeros(n, n),
        )
    }

    /// Very strictly passive: $Q = -\varepsilon I$, $S = \tfrac12 I$, $R = -\delta I$.
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for $n = 0$ or an `epsilon` or `delta`
    /// that is not finite and positive.
    pub fn vsp(n: usize, epsilon: f64, delta: f64) -> Result<Self, SupplyError> {
        let n = dimension(n)?;
        let epsilon = positive("epsilon", epsilon)?;
        let delta = positive("delta", delta)?;
        Self::new(
            DMatrix::identity(n, n) * -epsilon,
            DMatrix::identity(n, n) * 0.5,
            DMatrix::identity(n, n) * -delta,
        )
    }

    /// Finite $\mathcal{L}_2$ gain $\gamma$: $Q = -I_{n_y}$, $S = 0$, $R = \gamma^2 I_{n_u}$
    /// (non-square allowed).
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for a zero dimension or a `gamma` that is
    /// not finite and positive.
    pub fn l2_gain(n_u: usize, n_y: usize, gamma: f64) -> Result<Self, SupplyError> {
        let (nu, ny) = (dimension(n_u)?, dimension(n_y)?);
        let gamma = positive("gamma", gamma)?;
        Self::new(
            -DMatrix::identity(ny, ny),
            DMatrix::zeros(ny, nu),
            DMatrix::identity(nu, nu) * (gamma * gamma),
        )
    }

    /// Conic with lower and upper bounds $a < b$: $Q = -I$, $S = \tfrac{a+b}{2} I$, $R = -ab\, I$.
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for $n = 0$, a non-finite `a` or `b`, or
    /// $b \le a$.
    pub fn conic_ab(n: usize, a: f64, b: f64) -> Result<Self, SupplyError> {
        let n = dimension(n)?;
        if !a.is_finite() {
            return Err(SupplyError::Parameter {
                name: "a",
                value: a,
                reason: "must be finite",
            });
        }
        if !b.is_finite() {
            return Err(SupplyError::Parameter {
                name: "b",
                value: b,
                reason: "must be finite",
            });
        }
        if b <= a {
            return Err(SupplyError::Parameter {
                name: "b",
                value: b,
                reason: "the upper conic bound b must exceed a (radius (b - a)/2 > 0)",
            });
        }
        Self::new(
            -DMatrix::identity(n, n),
            DMatrix::identity(n, n) * (0.5 * (a + b)),
            DMatrix::identity(n, n) * (-a * b),
        )
    }

    /// Conic with centre $c$ and radius $r > 0$: $Q = -I$, $S = cI$, $R = (r^2 - c^2) I$.
    ///
    /// # Errors
    ///
    /// [`SupplyError::Parameter`] (naming the parameter) for $n = 0$, a non-finite `c`, or an `r`
    /// that is not finite and positive.
    pub fn conic_cr(n: usize, c: f64, r: f64) -> Result<Self, SupplyError> {
        let n = dimension(n)?;
        if !c.is_finite() {
            return Err(SupplyError::Parameter {
                name: "c",
                value: c,
                reason: "must be finite",
            });
        }
        let r = positive("r", r)?;
        Self::new(
            -DMatrix::identity(n, n),
            DMatrix::identity(n, n) * c,
            DMatrix::identity(n, n) * (r * r - c * c),
        )
    }

    /// $Q$.
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }
    /// $S$.
    pub fn s(&self) -> &DMatrix<f64> {
        &self.s
    }
    /// $R$.
    pub fn r(&self) -> &DMatrix<f64> {
        &self.r
    }
    /// Output dimension $n_y$.
    pub fn n_y(&self) -> usize {
        self.s.nrows()
    }
    /// Input dimension $n_u$.
    pub fn n_u(&self) -> usize {
        self.s.ncols()
    }

    /// Largest absolute entry of the triple: the scale that tolerances on it are relative to.
    pub fn scale(&self) -> f64 {
        max_abs(&self.q).max(max_abs(&self.s)).max(max_abs(&self.r))
    }

    /// The supply $w(u, y) = y^\top Q y + 2 y^\top S u + u^\top R u$ at one instant.
    pub fn evaluate(&self, u: &[f64], y: &[f64]) -> Result<f64, SupplyError> {
        if u.len() != self.n_u() {
            return Err(SupplyError::Signal {
                name: "u",
                reason: format!("has length {}, expected n_u = {}", u.len(), self.n_u()),
            });
        }
        if y.len() != self.n_y() {
            return Err(SupplyError::Signal {
                name: "y",
                reason: format!("has length {}, expected n_y = {}", y.len(), self.n_y()),
            });
        }
        if !u.iter().chain(y).all(|v| v.is_finite()) {
            return Err(SupplyError::Signal {
                name: "u/y",
                reason: "non-finite sample".into(),
            });
        }
        let u = DVector::from_column_slice(u);
        let y = DVector::from_column_slice(y);
        Ok(y.dot(&(&self.q * &y)) + 2.0 * y.dot(&(&self.s * &u)) + u.dot(&(&self.r * &u)))
    }

    /// Which special cases of Definition `def:QSR-Dissipativity` this triple is, up to a positive
    /// scaling. Decided with the relative tolerance [`RANK_RTOL`].
    pub fn classify(&self) -> Vec<SpecialCase> {
        let mut out = Vec::new();
        let (ny, nu) = (self.n_y(), self.n_u());
        let tol = scaled(RANK_RTOL, self.scale().max(f64::MIN_POSITIVE), ny.max(nu));
        // Called on Q, R and (when n_y = n_u) S: square and non-empty, as `new` validated.
        let is_scalar_identity = |m: &DMatrix<f64>| -> Option<f64> {
            let c = m[(0, 0)];
            let dev = max_abs(&(m - DMatrix::identity(m.nrows(), m.nrows()) * c));
            (dev <= tol).then_some(c)
        };
        let q = is_scalar_identity(&self.q);
        let r = is_scalar_identity(&self.r);
        let s_zero = max_abs(&self.s) <= tol;
        let s = if ny == nu {
            is_scalar_identity(&self.s)
        } else {
            None
        };
        let near = |a: f64, b: f64| (a - b).abs() <= tol;
        // Passivity family: S = sI with s > 0, normalised to S = I/2. A normalised quantity is
        // compared with the tolerance normalised the same way (`tol * k`), so that the answer
        // is the same for every positive scaling of the triple.
        if let (Some(qv), Some(sv), Some(rv)) = (q, s, r) {
            if sv > tol {
                let k = 0.5 / sv;
                let tol_k = tol * k;
                let (eps, del) = (-qv * k, -rv * k);
                let (qz, rz) = (near(qv, 0.0), near(rv, 0.0));
                if qz && rz {
                    out.push(SpecialCase::Passive);
                }
                if qz && del > tol_k {
                    out.push(SpecialCase::InputStrictlyPassive { delta: del });
                }
                if rz && eps > tol_k {
                    out.push(SpecialCase::OutputStrictlyPassive { epsilon: eps });
                }
                if eps > tol_k && del > tol_k {
                    out.push(SpecialCase::VeryStrictlyPassive {
                        epsilon: eps,
                        delta: del,
                    });
                }
            }
        }
        // Q = -qI with q > 0, normalised to Q = -I.
        if let (Some(qv), Some(rv)) = (q, r) {
            if qv < -tol {
                let k = -1.0 / qv;
                let tol_k = tol * k;
                if s_zero && rv * k > tol_k {
                    out.push(SpecialCase::FiniteL2Gain {
                        gamma: (rv * k).sqrt(),
                    });
                }
                let c = if s_zero {
                    Some(0.0)
                } else {
                    s.map(|sv| sv * k)
                };
                if let Some(c) = c {
                    let r2 = rv * k + c * c;
                    if r2 > tol_k {
                        let rad = r2.sqrt();
                        out.push(SpecialCase::Conic {
                            a: c - rad,
                            b: c + rad,
                            c,
                            r: rad,
                        });
                    }
                }
            }
        }
        out
    }
}
