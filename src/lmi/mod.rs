//! A small modelling layer for linear matrix inequalities, compiled to Clarabel.
//!
//! Every SDP of the crate (KYP certificates, best indices, the robot's synthesis LMI) is written
//! with this layer, so the conic form is produced in exactly one place:
//!
//! * decision variables: scalars, symmetric matrices, full matrices ([`Problem::scalar`],
//!   [`Problem::symmetric`], [`Problem::matrix`]);
//! * affine expressions in them ([`AffExpr`]: sums, products with constants on either side,
//!   transposes, blocks);
//! * constraints $E \succeq m I$ ([`Problem::psd`]), $E \preceq -m I$ ([`Problem::nsd`]) with the
//!   margin $m \ge 0$ always explicit, entrywise equalities ([`Problem::equal`]) and scalar
//!   bounds ([`Problem::scalar_ge`]); a linear objective;
//! * compilation to Clarabel's standard form $\min q^\top x$ s.t. $Ax + s = b$, $s \in \mathcal K$,
//!   with $E \succeq mI$ becoming $s = \operatorname{svec}(E(x) - mI) \in$ `PSDTriangleConeT`
//!   ([`svec`]);
//! * the solution read back as matrices ([`LmiSolution::value`]) with the solver status carried
//!   through ([`SolveStatus`]).
//!
//! Symmetric constraints are checked for symmetry term by term before compilation: an
//! asymmetric $E$ would otherwise be silently replaced by its symmetric part.

mod compile;
mod expr;
pub mod svec;

use std::collections::HashMap;

use clarabel::solver::SolverStatus;
use nalgebra::DMatrix;
use serde::Serialize;

pub use expr::AffExpr;
use expr::Term;

use crate::linalg::{all_finite, asymmetry, max_abs};
use crate::tolerance::{scaled, SYMMETRY_RTOL};

/// Errors of the LMI layer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LmiError {
    /// Two operands do not conform.
    #[error("dimension mismatch in {op}: {left:?} vs {right:?}")]
    Dimension {
        op: &'static str,
        left: (usize, usize),
        right: (usize, usize),
    },
    /// A semidefinite constraint on a non-square expression.
    #[error("constraint '{constraint}' must be square, got {rows}×{cols}")]
    NotSquare {
        constraint: String,
        rows: usize,
        cols: usize,
    },
    /// A semidefinite constraint on a non-symmetric expression.
    #[error("constraint '{constraint}' is not symmetric (asymmetry {asymmetry:e})")]
    NotSymmetric { constraint: String, asymmetry: f64 },
    /// A negative or non-finite margin.
    #[error("constraint '{constraint}': margin must be finite and ≥ 0, got {margin}")]
    Margin { constraint: String, margin: f64 },
    /// NaN or infinity in the data.
    #[error("constraint or objective '{what}' has a non-finite coefficient")]
    NonFinite { what: String },
    /// An expression refers to a variable of another problem.
    #[error("expression in '{what}' refers to a variable that does not belong to this problem")]
    UnknownVariable { what: String },
    /// Invalid settings.
    #[error("LMI settings: {field} {reason}")]
    Settings {
        field: &'static str,
        reason: &'static str,
    },
    /// Clarabel refused the problem.
    #[error("Clarabel rejected the problem: {0}")]
    Solver(String),
}

/// A scalar decision variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scalar(usize);

/// A symmetric $n\times n$ decision variable ($n(n+1)/2$ scalars).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SymVar {
    n: usize,
    offset: usize,
}

/// A full $r\times c$ decision variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MatVar {
    rows: usize,
    cols: usize,
    offset: usize,
}

impl Scalar {
    /// The $1\times1$ expression $x$.
    pub fn expr(&self) -> AffExpr {
        AffExpr {
            constant: DMatrix::zeros(1, 1),
            terms: vec![Term {
                var: self.0,
                row: 0,
                col: 0,
                coef: 1.0,
            }],
        }
    }
    /// The expression $x M$ for a constant matrix $M$.
    pub fn times(&self, m: &DMatrix<f64>) -> AffExpr {
        let mut terms = Vec::new();
        for j in 0..m.ncols() {
            for i in 0..m.nrows() {
                if m[(i, j)] != 0.0 {
                    terms.push(Term {
                        var: self.0,
                        row: i,
                        col: j,
                        coef: m[(i, j)],
                    });
                }
            }
        }
        AffExpr {
            constant: DMatrix::zeros(m.nrows(), m.ncols()),
            terms,
        }
    }
}

impl SymVar {
    /// Size $n$.
    pub fn n(&self) -> usize {
        self.n
    }
    /// The $n\times n$ symmetric expression $P$.
    pub fn expr(&self) -> AffExpr {
        let mut terms = Vec::with_capacity(self.n * self.n);
        for j in 0..self.n {
            for i in 0..self.n {
                let (a, b) = if i <= j { (i, j) } else { (j, i) };
                terms.push(Term {
                    var: self.offset + svec::svec_index(a, b),
                    row: i,
                    col: j,
                    coef: 1.0,
                });
            }
        }
        AffExpr {
            constant: DMatrix::zeros(self.n, self.n),
            terms,
        }
    }
}

impl MatVar {
    /// The $r\times c$ expression $F$.
    pub fn expr(&self) -> AffExpr {
        let mut terms = Vec::with_capacity(self.rows * self.cols);
        for j in 0..self.cols {
            for i in 0..self.rows {
                terms.push(Term {
                    var: self.offset + j * self.rows + i,
                    row: i,
                    col: j,
                    coef: 1.0,
                });
            }
        }
        AffExpr {
            constant: DMatrix::zeros(self.rows, self.cols),
            terms,
        }
    }
}

/// Solver settings (a plain struct; see [`LmiSettings::validate`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LmiSettings {
    /// Clarabel's absolute duality-gap tolerance.
    pub tol_gap_abs: f64,
    /// Clarabel's relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Clarabel's feasibility tolerance.
    pub tol_feas: f64,
    /// Iteration limit.
    pub max_iter: u32,
    /// Print Clarabel's log.
    pub verbose: bool,
    /// Clarabel's direct KKT solver: `"qdldl"` (always available) or `"faer"` (supernodal,
    /// much faster for large PSD blocks; needs the crate feature `faer`).
    pub direct_solve_method: &'static str,
}

#[cfg(feature = "faer")]
const DEFAULT_DIRECT_SOLVE_METHOD: &str = "faer";
#[cfg(not(feature = "faer"))]
const DEFAULT_DIRECT_SOLVE_METHOD: &str = "qdldl";

impl Default for LmiSettings {
    fn default() -> Self {
        Self {
            tol_gap_abs: 1e-9,
            tol_gap_rel: 1e-9,
            tol_feas: 1e-9,
            max_iter: 200,
            verbose: false,
            direct_solve_method: DEFAULT_DIRECT_SOLVE_METHOD,
        }
    }
}

impl LmiSettings {
    /// Check that every tolerance is finite and positive and the iteration limit is non-zero.
    ///
    /// # Errors
    /// [`LmiError::Settings`] naming the first setting out of range.
    pub fn validate(&self) -> Result<(), LmiError> {
        for (field, v) in [
            ("tol_gap_abs", self.tol_gap_abs),
            ("tol_gap_rel", self.tol_gap_rel),
            ("tol_feas", self.tol_feas),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(LmiError::Settings {
                    field,
                    reason: "must be finite and > 0",
                });
            }
        }
        if self.max_iter == 0 {
            return Err(LmiError::Settings {
                field: "max_iter",
                reason: "must be ≥ 1",
            });
        }
        match self.direct_solve_method {
            "qdldl" => {}
            "faer" if cfg!(feature = "faer") => {}
            "faer" => {
                return Err(LmiError::Settings {
                    field: "direct_solve_method",
                    reason: "\"faer\" needs the crate feature `faer`",
                })
            }
            _ => {
                return Err(LmiError::Settings {
                    field: "direct_solve_method",
                    reason: "must be \"qdldl\" or \"faer\"",
                })
            }
        }
        Ok(())
    }
}

/// Outcome of a solve, mirroring Clarabel's status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum SolveStatus {
    Solved,
    AlmostSolved,
    PrimalInfeasible,
    AlmostPrimalInfeasible,
    DualInfeasible,
    AlmostDualInfeasible,
    MaxIterations,
    MaxTime,
    NumericalError,
    InsufficientProgress,
    Other,
}

impl SolveStatus {
    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => Self::Solved,
            SolverStatus::AlmostSolved => Self::AlmostSolved,
            SolverStatus::PrimalInfeasible => Self::PrimalInfeasible,
            SolverStatus::AlmostPrimalInfeasible => Self::AlmostPrimalInfeasible,
            SolverStatus::DualInfeasible => Self::DualInfeasible,
            SolverStatus::AlmostDualInfeasible => Self::AlmostDualInfeasible,
            SolverStatus::MaxIterations => Self::MaxIterations,
            SolverStatus::MaxTime => Self::MaxTime,
            SolverStatus::NumericalError => Self::NumericalError,
            SolverStatus::InsufficientProgress => Self::InsufficientProgress,
            _ => Self::Other,
        }
    }
    /// A primal point is available (solved, possibly to reduced accuracy).
    pub fn has_solution(&self) -> bool {
        matches!(self, Self::Solved | Self::AlmostSolved)
    }
    /// The solver claims the constraints cannot be met.
    pub fn is_infeasible(&self) -> bool {
        matches!(self, Self::PrimalInfeasible | Self::AlmostPrimalInfeasible)
    }
}

/// The solver's answer. The point `x` is *not* trusted by the rest of the crate: every
/// certificate built from it is re-checked independently.
#[derive(Debug, Clone, PartialEq)]
pub struct LmiSolution {
    /// Status reported by Clarabel.
    pub status: SolveStatus,
    /// Primal point (all variables, in creation order).
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
    /// Interior-point iterations.
    pub iterations: u32,
}

impl LmiSolution {
    /// Value of an expression at the solution.
    pub fn value(&self, e: &AffExpr) -> DMatrix<f64> {
        e.eval(&self.x)
    }
    /// Value of a scalar variable.
    pub fn scalar(&self, s: Scalar) -> f64 {
        self.x[s.0]
    }
    /// Value of a symmetric variable.
    pub fn sym(&self, p: &SymVar) -> DMatrix<f64> {
        self.value(&p.expr())
    }
    /// Value of a full matrix variable.
    pub fn mat(&self, f: &MatVar) -> DMatrix<f64> {
        self.value(&f.expr())
    }
}

#[derive(Debug, Clone)]
enum Constraint {
    Psd {
        name: String,
        expr: AffExpr,
        margin: f64,
    },
    Eq {
        name: String,
        expr: AffExpr,
    },
    Ge {
        name: String,
        expr: AffExpr,
        bound: f64,
    },
}

/// An SDP under construction.
#[derive(Debug, Clone, Default)]
pub struct Problem {
    n_vars: usize,
    constraints: Vec<Constraint>,
    objective: Vec<(usize, f64)>,
    objective_constant: f64,
}

impl Problem {
    /// An empty problem.
    pub fn new() -> Self {
        Self::default()
    }
    /// Number of scalar decision variables.
    pub fn n_vars(&self) -> usize {
        self.n_vars
    }
    /// Names of the constraints, in the order they were added (for logs and error reports).
    pub fn constraint_names(&self) -> Vec<&str> {
        self.constraints
            .iter()
            .map(|c| match c {
                Constraint::Psd { name, .. }
                | Constraint::Eq { name, .. }
                | Constraint::Ge { name, .. } => name.as_str(),
            })
            .collect()
    }

    /// A new scalar variable.
    pub fn scalar(&mut self) -> Scalar {
        self.n_vars += 1;
        Scalar(self.n_vars - 1)
    }
    /// A new symmetric $n\times n$ variable.
    pub fn symmetric(&mut self, n: usize) -> SymVar {
        let v = SymVar {
            n,
            offset: self.n_vars,
        };
        self.n_vars += svec::triangular_number(n);
        v
    }
    /// A new full $r\times c$ variable.
    pub fn matrix(&mut self, rows: usize, cols: usize) -> MatVar {
        let v = MatVar {
            rows,
            cols,
            offset: self.n_vars,
        };
        self.n_vars += rows * cols;
        v
    }

    fn check_expr(&self, what: &str, e: &AffExpr) -> Result<(), LmiError> {
        if !all_finite(&e.constant) || e.terms.iter().any(|t| !t.coef.is_finite()) {
            return Err(LmiError::NonFinite {
                what: what.to_string(),
            });
        }
        if e.max_var().is_some_and(|v| v >= self.n_vars) {
            return Err(LmiError::UnknownVariable {
                what: what.to_string(),
            });
        }
        Ok(())
    }

    /// $E \succeq m I$ with an explicit margin $m \ge 0$.
    ///
    /// # Errors
    /// [`LmiError`] for an expression that is not square, not symmetric, of another problem, or a
    /// negative or non-finite margin.
    pub fn psd(&mut self, name: &str, expr: AffExpr, margin: f64) -> Result<(), LmiError> {
        self.check_expr(name, &expr)?;
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(LmiError::Margin {
                constraint: name.to_string(),
                margin,
            });
        }
        let (r, c) = expr.shape();
        if r != c {
            return Err(LmiError::NotSquare {
                constraint: name.to_string(),
                rows: r,
                cols: c,
            });
        }
        check_symmetric(name, &expr)?;
        self.constraints.push(Constraint::Psd {
            name: name.to_string(),
            expr,
            margin,
        });
        Ok(())
    }

    /// $E \preceq -m I$ with an explicit margin $m \ge 0$.
    ///
    /// # Errors
    /// As [`Problem::psd`].
    pub fn nsd(&mut self, name: &str, expr: AffExpr, margin: f64) -> Result<(), LmiError> {
        self.psd(name, expr.scale(-1.0), margin)
    }

    /// $E = 0$ entrywise.
    ///
    /// # Errors
    /// [`LmiError`] for an expression of another problem or with non-finite entries.
    pub fn equal(&mut self, name: &str, expr: AffExpr) -> Result<(), LmiError> {
        self.check_expr(name, &expr)?;
        self.constraints.push(Constraint::Eq {
            name: name.to_string(),
            expr,
        });
        Ok(())
    }

    /// $E_{ij} \ge$ `bound` entrywise (any shape; a scalar bound for a $1\times1$ expression).
    ///
    /// # Errors
    /// [`LmiError`] for an expression of another problem, or a non-finite bound.
    pub fn scalar_ge(&mut self, name: &str, expr: AffExpr, bound: f64) -> Result<(), LmiError> {
        self.check_expr(name, &expr)?;
        if !bound.is_finite() {
            return Err(LmiError::NonFinite {
                what: name.to_string(),
            });
        }
        self.constraints.push(Constraint::Ge {
            name: name.to_string(),
            expr,
            bound,
        });
        Ok(())
    }

    /// Minimise the $1\times1$ expression `e`.
    ///
    /// # Errors
    /// [`LmiError`] for an expression that is not $1\times1$ or of another problem.
    pub fn minimize(&mut self, e: &AffExpr) -> Result<(), LmiError> {
        self.check_expr("objective", e)?;
        if e.shape() != (1, 1) {
            return Err(LmiError::Dimension {
                op: "objective",
                left: e.shape(),
                right: (1, 1),
            });
        }
        self.objective = e.terms.iter().map(|t| (t.var, t.coef)).collect();
        self.objective_constant = e.constant[(0, 0)];
        Ok(())
    }

    /// Maximise the $1\times1$ expression `e`.
    ///
    /// # Errors
    /// As [`Problem::minimize`].
    pub fn maximize(&mut self, e: &AffExpr) -> Result<(), LmiError> {
        self.minimize(&e.scale(-1.0))
    }
}

fn check_symmetric(name: &str, e: &AffExpr) -> Result<(), LmiError> {
    let n = e.shape().0;
    let mut asym = asymmetry(&e.constant);
    let mut scale = max_abs(&e.constant);
    let mut coef: HashMap<(usize, usize, usize), f64> = HashMap::new();
    for t in &e.terms {
        *coef.entry((t.var, t.row, t.col)).or_insert(0.0) += t.coef;
    }
    for (&(v, i, j), &c) in &coef {
        scale = scale.max(c.abs());
        let mirror = coef.get(&(v, j, i)).copied().unwrap_or(0.0);
        asym = asym.max((c - mirror).abs());
    }
    if asym > scaled(SYMMETRY_RTOL, scale, n) {
        return Err(LmiError::NotSymmetric {
            constraint: name.to_string(),
            asymmetry: asym,
        });
    }
    Ok(())
}

#[cfg(test)]
mod status_tests {
    use super::*;

    /// Every Clarabel status is read as the variant of the same meaning (an "almost" status is
    /// never promoted or dropped: `has_solution` and `is_infeasible` depend on the variant).
    #[test]
    fn clarabel_statuses_map_by_name() {
        let pairs = [
            (SolverStatus::Solved, SolveStatus::Solved),
            (SolverStatus::AlmostSolved, SolveStatus::AlmostSolved),
            (
                SolverStatus::PrimalInfeasible,
                SolveStatus::PrimalInfeasible,
            ),
            (
                SolverStatus::AlmostPrimalInfeasible,
                SolveStatus::AlmostPrimalInfeasible,
            ),
            (SolverStatus::DualInfeasible, SolveStatus::DualInfeasible),
            (
                SolverStatus::AlmostDualInfeasible,
                SolveStatus::AlmostDualInfeasible,
            ),
            (SolverStatus::MaxIterations, SolveStatus::MaxIterations),
            (SolverStatus::MaxTime, SolveStatus::MaxTime),
            (SolverStatus::NumericalError, SolveStatus::NumericalError),
            (
                SolverStatus::InsufficientProgress,
                SolveStatus::InsufficientProgress,
            ),
            (SolverStatus::Unsolved, SolveStatus::Other),
        ];
        for (clarabel, ours) in pairs {
            assert_eq!(SolveStatus::from_clarabel(clarabel), ours, "{clarabel:?}");
        }
    }
}
