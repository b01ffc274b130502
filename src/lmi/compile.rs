//! Compilation of a [`Problem`] to Clarabel's standard form $\min q^\top x$ s.t.
//! $Ax + s = b$, $s\in\mathcal K$ (equalities, then nonnegativity, then one PSD triangle cone
//! per $E \succeq mI$ with $s = \operatorname{svec}(E(x) - mI)$), and the solve, with a
//! solver panic caught and returned as [`LmiError::Solver`].

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SupportedConeT};

use super::{svec, Constraint, LmiError, LmiSettings, LmiSolution, Problem, SolveStatus};

impl Problem {
    /// Compile to Clarabel's standard form $(q, A, b, \mathcal K)$.
    #[allow(clippy::type_complexity)]
    pub(crate) fn compile(&self) -> (Vec<f64>, CscMatrix<f64>, Vec<f64>, Vec<SupportedConeT<f64>>) {
        let mut q = vec![0.0; self.n_vars];
        for &(v, c) in &self.objective {
            q[v] += c;
        }
        let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
        let mut b = Vec::new();
        let mut cones = Vec::new();
        // Group by cone type: equalities, then nonnegativity, then each PSD block.
        for c in &self.constraints {
            if let Constraint::Eq { expr, .. } = c {
                let (r, cc) = expr.shape();
                let row0 = b.len();
                // s = b - Ax = 0  <=>  A x = b with A = coefficients, b = -constant.
                for j in 0..cc {
                    for i in 0..r {
                        b.push(-expr.constant[(i, j)]);
                    }
                }
                for t in &expr.terms {
                    ai.push(row0 + t.col * r + t.row);
                    aj.push(t.var);
                    av.push(t.coef);
                }
                cones.push(SupportedConeT::ZeroConeT(r * cc));
            }
        }
        for c in &self.constraints {
            if let Constraint::Ge { expr, bound, .. } = c {
                let (r, cc) = expr.shape();
                let row0 = b.len();
                // s = E(x) - bound >= 0:  b = C - bound, A = -coefficients.
                for j in 0..cc {
                    for i in 0..r {
                        b.push(expr.constant[(i, j)] - bound);
                    }
                }
                for t in &expr.terms {
                    ai.push(row0 + t.col * r + t.row);
                    aj.push(t.var);
                    av.push(-t.coef);
                }
                cones.push(SupportedConeT::NonnegativeConeT(r * cc));
            }
        }
        for c in &self.constraints {
            if let Constraint::Psd { expr, margin, .. } = c {
                let n = expr.shape().0;
                let row0 = b.len();
                // s = svec(sym(E(x)) - mI):  b = svec(sym(C) - mI), A = -svec(sym(M_k)).
                let mut c0 = crate::linalg::symmetrize(&expr.constant);
                for i in 0..n {
                    c0[(i, i)] -= margin;
                }
                b.extend(svec::svec(&c0));
                for t in &expr.terms {
                    let (i, j) = if t.row <= t.col {
                        (t.row, t.col)
                    } else {
                        (t.col, t.row)
                    };
                    // The symmetric part gives half of an off-diagonal coefficient to (i, j).
                    let w = if i == j { t.coef } else { 0.5 * t.coef };
                    ai.push(row0 + svec::svec_index(i, j));
                    aj.push(t.var);
                    av.push(-svec::svec_factor(i, j) * w);
                }
                cones.push(SupportedConeT::PSDTriangleConeT(n));
            }
        }
        let m = b.len();
        let a = CscMatrix::new_from_triplets(m, self.n_vars, ai, aj, av);
        (q, a, b, cones)
    }

    /// Solve with Clarabel. A status other than solved is returned as data, not as an error:
    /// the caller decides what an infeasible or failed solve means.
    ///
    /// # Errors
    /// [`LmiError`] for invalid settings, a problem without variables, or a solver that fails to
    /// start or panics; an unsolved status is data, not an error.
    pub fn solve(&self, settings: &LmiSettings) -> Result<LmiSolution, LmiError> {
        settings.validate()?;
        if self.n_vars == 0 {
            return Err(LmiError::Dimension {
                op: "solve (no variables)",
                left: (0, 0),
                right: (0, 0),
            });
        }
        let (q, a, b, cones) = self.compile();
        let p = CscMatrix::zeros((self.n_vars, self.n_vars));
        let s = clarabel_settings(settings);
        // Clarabel 0.11.1 can panic inside its chordal decomposition (`augment_compact`, an index
        // out of bounds, seen on data near 1e161). After any panic the problem is solved once
        // more without the decomposition, which changes how the solver splits the cones, not the
        // problem; a second panic is the error.
        match run_clarabel(&p, &q, &a, &b, &cones, s.clone(), self.objective_constant) {
            Err(panic) if s.chordal_decomposition_enable => {
                let plain = DefaultSettings {
                    chordal_decomposition_enable: false,
                    ..s
                };
                run_clarabel(&p, &q, &a, &b, &cones, plain, self.objective_constant).map_err(
                    |again| {
                        panic_error(&format!("{panic}; without chordal decomposition: {again}"))
                    },
                )?
            }
            other => other.map_err(|panic| panic_error(&panic))?,
        }
    }
}

/// The solver's failure message for a panic caught inside Clarabel.
fn panic_error(msg: &str) -> LmiError {
    LmiError::Solver(format!("Clarabel failed: {msg}"))
}

/// One Clarabel solve. Clarabel can panic on a numerical failure inside LAPACK (e.g. "Eigval
/// error"); that is a solver failure, returned as the panic's message (`Err`), not a crash of
/// the caller. (The library installs no panic hook: a binary may keep such caught panics off
/// stderr, see `cli::quiet_caught_panics`.)
fn run_clarabel(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    s: DefaultSettings<f64>,
    objective_constant: f64,
) -> Result<Result<LmiSolution, LmiError>, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(
        || -> Result<LmiSolution, LmiError> {
            let mut solver = DefaultSolver::new(p, q, a, b, cones, s)
                .map_err(|e| LmiError::Solver(format!("{e:?}")))?;
            solver.solve();
            let sol = &solver.solution;
            Ok(LmiSolution {
                status: SolveStatus::from_clarabel(sol.status),
                x: sol.x.clone(),
                objective: sol.obj_val + objective_constant,
                iterations: sol.iterations,
            })
        },
    ))
    .map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into())
    })
}

/// Clarabel's settings from ours: every field of [`LmiSettings`] reaches the solver, the rest are
/// Clarabel's defaults.
fn clarabel_settings(settings: &LmiSettings) -> DefaultSettings<f64> {
    DefaultSettings::<f64> {
        verbose: settings.verbose,
        tol_gap_abs: settings.tol_gap_abs,
        tol_gap_rel: settings.tol_gap_rel,
        tol_feas: settings.tol_feas,
        max_iter: settings.max_iter,
        direct_solve_method: settings.direct_solve_method.to_string(),
        ..DefaultSettings::<f64>::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each of our settings reaches Clarabel, each set away from Clarabel's default (the
    /// library never prints: `verbose` is false unless asked for).
    #[test]
    fn every_setting_reaches_the_solver() {
        let ours = LmiSettings {
            verbose: true,
            tol_gap_abs: 1e-3,
            tol_gap_rel: 1e-4,
            tol_feas: 1e-5,
            max_iter: 7,
            ..LmiSettings::default()
        };
        let d = DefaultSettings::<f64>::default();
        let s = clarabel_settings(&ours);
        assert!(s.verbose && !clarabel_settings(&LmiSettings::default()).verbose);
        assert_ne!(d.max_iter, 7);
        assert_eq!(s.max_iter, 7);
        for (got, want, default) in [
            (s.tol_gap_abs, 1e-3, d.tol_gap_abs),
            (s.tol_gap_rel, 1e-4, d.tol_gap_rel),
            (s.tol_feas, 1e-5, d.tol_feas),
        ] {
            assert!(
                approx::abs_diff_eq!(got, want, epsilon = 0.0),
                "{got} vs {want}"
            );
            assert!(!approx::abs_diff_eq!(default, want, epsilon = 0.0));
        }
        assert_eq!(s.direct_solve_method, ours.direct_solve_method.to_string());
        assert_ne!(d.direct_solve_method, s.direct_solve_method);
    }
}
