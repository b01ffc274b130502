//! The exact dissipation checker.
//!
//! Subsystems are LTI $(A_i, B_i, C_i, D_i)$ with storage $V_i = x_i^\top P_ix_i$; schedules and
//! the input are piecewise constant on one grid $t_0 < \dots < t_K$. On interval $k$ the
//! scheduled system is LTI: $x = (x_1..x_N)$, $A = \operatorname{blkdiag}(A_i)$,
//! $B_k = [B_i\Phi_{u,i,k}]_i$ (stacked), $y = C_kx + D_ku$ with $C_k = [\Phi_{y,i,k}C_i]_i$
//! (side by side) and $D_k = \sum_i\Phi_{y,i,k}D_i\Phi_{u,i,k}$.
//!
//! For a claimed $(Q, S, R)$ and storage $\tilde V = x^\top\tilde Px$,
//! $\tilde P = \operatorname{blkdiag}(w_iP_i)$, the checker builds for every $k$ the symmetric
//! matrix of the quadratic form
//! $$J_k(z) = \int_{t_0}^{t_k}\!\big(y^\top Qy + 2y^\top Su + u^\top Ru\big)dt - \big(\tilde V(x(t_k)) - \tilde V(x(t_0))\big),
//! \qquad z = (x_0, u_0, \dots, u_{k-1}),$$
//! exactly: with $\xi = (x, u_k)$, $\dot\xi = F_k\xi$, $F_k = \begin{bmatrix}A & B_k\\0&0\end{bmatrix}$, the
//! supply on interval $k$ is $\xi_k^\top W_k\xi_k$ with
//! $W_k = \int_0^{h_k}e^{F_k^\top\tau}M_ke^{F_k\tau}d\tau = E_{22}^\top E_{12}$ from Van Loan's
//! $\exp\!\Big(\begin{bmatrix}-F_k^\top & M_k\\ 0 & F_k\end{bmatrix}h_k\Big) = \begin{bmatrix}E_{11}&E_{12}\\0&E_{22}\end{bmatrix}$,
//! $M_k$ the supply matrix in $(x, u)$. The map $z\mapsto x(t_k)$ and the accumulated form
//! are kept incrementally. No ODE is integrated.
//!
//! The claim holds for all inputs of this class and all $x_0$ iff every $J_k\succeq 0$
//! ($x_0$ free is right: with $V\ge0$ nothing restricts the initial state). When some
//! $\lambda_{\min}(J_k) < 0$ beyond tolerance, its eigenvector is a witness $(x_0, u)$, replayed
//! through plain simulation ([`StateSpace::simulate_piecewise_constant`] per subsystem and
//! [`SupplyRate::supply_integral`]) on a refined grid, with Richardson extrapolation of the
//! trapezoid rule, and re-checked.

mod normalize;
pub mod pointwise;
mod replay;
mod van_loan;

pub use replay::{exact_values, monte_carlo, replay, MonteCarloReport, REPLAY_JUMP_FRACTION};

use nalgebra::{DMatrix, DVector};
use replay::split_z;

use crate::linalg::{block_diag, ldexp, norm2, scaled_norm, sym_eig, symmetrize};
use crate::lti::{LtiError, StateSpace};
use crate::scheduling::SampledSchedule;
use crate::supply::{SupplyError, SupplyRate};
use crate::tolerance::{scaled, CHECKER_REPLAY_RTOL, CHECKER_RTOL, CHECKER_SCALE_MIN};

/// Errors of the checker.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CheckerError {
    /// No subsystems.
    #[error("subsystems: at least one is needed")]
    Empty,
    /// Counts that must agree do not.
    #[error("{name}: expected {expected}, got {got}")]
    Count {
        name: &'static str,
        expected: usize,
        got: usize,
    },
    /// A dimension mismatch.
    #[error("{name} (subsystem {index}): expected {expected}, got {got}")]
    Dimension {
        name: &'static str,
        index: usize,
        expected: usize,
        got: usize,
    },
    /// Schedules are not on the same grid.
    #[error("schedule {name} of subsystem {index} is not on the common grid")]
    Grid { name: &'static str, index: usize },
    /// A storage matrix is not symmetric or a weight is invalid.
    #[error("{name}: {reason}")]
    Parameter { name: &'static str, reason: String },
    /// The simulation layer failed.
    #[error("simulation: {0}")]
    Lti(#[from] LtiError),
    /// The supply layer failed.
    #[error("supply: {0}")]
    Supply(#[from] SupplyError),
    /// The exact form $J_k$ left the range where floating point decides it: it overflowed, or
    /// it is so small (below [`CHECKER_SCALE_MIN`] of the claim's largest coefficient) that
    /// products of the data that underflowed to zero could hide a negative eigenvalue.
    #[error("horizon {horizon} (t = {time}): {reason}; rescale the data (time, states, inputs or outputs)")]
    Range {
        /// $k$.
        horizon: usize,
        /// $t_k$.
        time: f64,
        /// What left the range.
        reason: &'static str,
    },
}

/// An LTI subsystem with its storage matrix $P_i$ ($V_i = x^\top P_ix$).
#[derive(Debug, Clone, PartialEq)]
pub struct LtiSubsystem {
    /// $(A_i, B_i, C_i, D_i)$.
    pub system: StateSpace,
    /// $P_i$, symmetric $n_{x,i}\times n_{x,i}$.
    pub storage: DMatrix<f64>,
}

/// $N$ LTI subsystems scheduled by piecewise-constant matrices on one grid.
#[derive(Debug, Clone)]
pub struct ScheduledLti {
    subsystems: Vec<LtiSubsystem>,
    phi_u: Vec<SampledSchedule>,
    phi_y: Vec<SampledSchedule>,
    n_u: usize,
    n_y: usize,
}

impl ScheduledLti {
    /// Validate: equal $n_u$, $n_y$; schedules of the right sizes on one grid; $P_i$ symmetric.
    ///
    /// # Errors
    /// [`CheckerError`] for no subsystems, subsystems of mismatched sizes, storages that are not
    /// symmetric, or schedules on different grids or of the wrong shape.
    pub fn new(
        subsystems: Vec<LtiSubsystem>,
        phi_u: Vec<SampledSchedule>,
        phi_y: Vec<SampledSchedule>,
    ) -> Result<Self, CheckerError> {
        let first = subsystems.first().ok_or(CheckerError::Empty)?;
        let (n_u, n_y) = (first.system.n_u(), first.system.n_y());
        for (name, got) in [("phi_u", phi_u.len()), ("phi_y", phi_y.len())] {
            if got != subsystems.len() {
                return Err(CheckerError::Count {
                    name,
                    expected: subsystems.len(),
                    got,
                });
            }
        }
        let grid = phi_u[0].times().to_vec();
        for (i, s) in subsystems.iter().enumerate() {
            for (name, expected, got) in [
                ("n_u", n_u, s.system.n_u()),
                ("n_y", n_y, s.system.n_y()),
                ("Φ_u size", n_u, phi_u[i].n()),
                ("Φ_y size", n_y, phi_y[i].n()),
                ("P rows", s.system.n_x(), s.storage.nrows()),
                ("P cols", s.system.n_x(), s.storage.ncols()),
            ] {
                if expected != got {
                    return Err(CheckerError::Dimension {
                        name,
                        index: i,
                        expected,
                        got,
                    });
                }
            }
            if phi_u[i].times() != grid.as_slice() {
                return Err(CheckerError::Grid {
                    name: "phi_u",
                    index: i,
                });
            }
            if phi_y[i].times() != grid.as_slice() {
                return Err(CheckerError::Grid {
                    name: "phi_y",
                    index: i,
                });
            }
            crate::supply::checked_symmetric("P_i", &s.storage).map_err(|e| {
                CheckerError::Parameter {
                    name: "P_i",
                    reason: e.to_string(),
                }
            })?;
        }
        Ok(Self {
            subsystems,
            phi_u,
            phi_y,
            n_u,
            n_y,
        })
    }

    /// The grid.
    pub fn times(&self) -> &[f64] {
        self.phi_u[0].times()
    }
    /// Number of intervals $K$.
    pub fn intervals(&self) -> usize {
        self.phi_u[0].intervals()
    }
    /// Total state dimension.
    pub fn n_x(&self) -> usize {
        self.subsystems.iter().map(|s| s.system.n_x()).sum()
    }
    /// $n_u$.
    pub fn n_u(&self) -> usize {
        self.n_u
    }
    /// $n_y$.
    pub fn n_y(&self) -> usize {
        self.n_y
    }
    /// The subsystems.
    pub fn subsystems(&self) -> &[LtiSubsystem] {
        &self.subsystems
    }

    fn a(&self) -> DMatrix<f64> {
        let a: Vec<&DMatrix<f64>> = self.subsystems.iter().map(|s| s.system.a()).collect();
        block_diag(&a)
    }

    /// $(B_k, C_k, D_k)$ on interval $k$.
    fn bcd(&self, k: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
        let (n, nu, ny) = (self.n_x(), self.n_u, self.n_y);
        let mut b = DMatrix::zeros(n, nu);
        let mut c = DMatrix::zeros(ny, n);
        let mut d = DMatrix::zeros(ny, nu);
        let mut off = 0;
        for (i, s) in self.subsystems.iter().enumerate() {
            let (pu, py) = (&self.phi_u[i].values()[k], &self.phi_y[i].values()[k]);
            let ni = s.system.n_x();
            b.view_mut((off, 0), (ni, nu))
                .copy_from(&(s.system.b() * pu));
            c.view_mut((0, off), (ny, ni))
                .copy_from(&(py * s.system.c()));
            d += py * s.system.d() * pu;
            off += ni;
        }
        (b, c, d)
    }

    fn p_tilde(&self, weights: &[f64]) -> DMatrix<f64> {
        let ps: Vec<DMatrix<f64>> = self
            .subsystems
            .iter()
            .zip(weights)
            .map(|(s, w)| symmetrize(&s.storage) * *w)
            .collect();
        let refs: Vec<&DMatrix<f64>> = ps.iter().collect();
        block_diag(&refs)
    }

    fn check_claim(&self, supply: &SupplyRate, weights: &[f64]) -> Result<(), CheckerError> {
        if supply.n_u() != self.n_u || supply.n_y() != self.n_y {
            return Err(CheckerError::Parameter {
                name: "supply",
                reason: format!(
                    "is for n_u = {}, n_y = {}; the interconnection has n_u = {}, n_y = {}",
                    supply.n_u(),
                    supply.n_y(),
                    self.n_u,
                    self.n_y
                ),
            });
        }
        if weights.len() != self.subsystems.len() {
            return Err(CheckerError::Count {
                name: "storage weights",
                expected: self.subsystems.len(),
                got: weights.len(),
            });
        }
        if weights.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(CheckerError::Parameter {
                name: "storage weights",
                reason: "must be finite and ≥ 0 (storage must stay nonnegative)".into(),
            });
        }
        Ok(())
    }

    /// Van Loan: $(W_k, e^{F_kh_k})$ for the supply on interval $k$.
    fn interval(
        &self,
        a: &DMatrix<f64>,
        supply: &SupplyRate,
        k: usize,
    ) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, nu) = (self.n_x(), self.n_u);
        let h = self.times()[k + 1] - self.times()[k];
        let (b, c, d) = self.bcd(k);
        let (q, s, r) = (supply.q(), supply.s(), supply.r());
        let m = n + nu;
        // Supply matrix in ξ = (x, u): y = [C D]ξ, w = yᵀQy + 2yᵀS u + uᵀRu.
        let mut cd = DMatrix::zeros(self.n_y, m);
        cd.view_mut((0, 0), (self.n_y, n)).copy_from(&c);
        cd.view_mut((0, n), (self.n_y, nu)).copy_from(&d);
        let mut eu = DMatrix::zeros(nu, m);
        eu.view_mut((0, n), (nu, nu))
            .copy_from(&DMatrix::identity(nu, nu));
        let cross = cd.transpose() * s * &eu;
        let mm = symmetrize(
            &(cd.transpose() * q * &cd + &cross + cross.transpose() + eu.transpose() * r * &eu),
        );
        let mut f = DMatrix::zeros(m, m);
        f.view_mut((0, 0), (n, n)).copy_from(a);
        f.view_mut((0, n), (n, nu)).copy_from(&b);
        van_loan::supply_form(&f, &mm, h)
    }
}

/// A counterexample: initial state and input with $J_k < 0$.
#[derive(Debug, Clone, PartialEq)]
pub struct Witness {
    /// Horizon index $k$ (the violation is at $t_k$).
    pub horizon: usize,
    /// $x_{i}(t_0)$ per subsystem.
    pub x0: Vec<DVector<f64>>,
    /// $u_0..u_{k-1}$.
    pub inputs: Vec<DVector<f64>>,
    /// $J_k(z)$ from the exact form ($= \lambda_{\min}$ for the unit eigenvector).
    pub exact_value: f64,
    /// $J_k$ re-computed by plain simulation.
    pub replay_value: f64,
    /// The replay is negative and agrees with the exact value.
    pub confirmed: bool,
}

/// Result of [`check`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// $\lambda_{\min}(J_k)/\mathrm{scale}(J_k)$ for $k = 1..K$.
    pub relative_min_eigenvalues: Vec<f64>,
    /// The smallest of them.
    pub min_relative: f64,
    /// Its $k$.
    pub worst_horizon: usize,
    /// Accepted slack: `CHECKER_RTOL`$\cdot\dim z$ at the worst $k$.
    pub tolerance: f64,
    /// Every $J_k \succeq 0$ within tolerance.
    pub holds: bool,
    /// A witness when it does not hold.
    pub witness: Option<Witness>,
}

/// Settings of the checker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckerSettings {
    /// Simulation sub-steps per interval in replays (Richardson uses this and twice it).
    pub replay_substeps: usize,
    /// Relative agreement required between replay and exact value.
    pub replay_rtol: f64,
}

impl Default for CheckerSettings {
    fn default() -> Self {
        Self {
            replay_substeps: 16,
            replay_rtol: CHECKER_REPLAY_RTOL,
        }
    }
}

impl CheckerSettings {
    /// At least one replay sub-step, and a finite positive replay tolerance.
    ///
    /// # Errors
    /// [`CheckerError::Parameter`] naming the field.
    pub fn validate(&self) -> Result<(), CheckerError> {
        if self.replay_substeps == 0 {
            return Err(CheckerError::Parameter {
                name: "replay_substeps",
                reason: "must be at least 1, got 0".into(),
            });
        }
        if !(self.replay_rtol.is_finite() && self.replay_rtol > 0.0) {
            return Err(CheckerError::Parameter {
                name: "replay_rtol",
                reason: format!("must be finite and positive, got {}", self.replay_rtol),
            });
        }
        Ok(())
    }
}

/// Exact check of the claim $(Q, S, R)$ with storage $\sum_iw_iV_i$.
///
/// The claim is first divided by a power of two near its largest coefficient (exact; it changes
/// no verdict and no ratio, as every $J_k$ is linear in the claim), so that data of any
/// magnitude meet the same floating-point range; a form that still overflows, or vanishes
/// below [`CHECKER_SCALE_MIN`] of the claim, is refused ([`CheckerError::Range`]) rather than
/// decided.
///
/// # Errors
/// [`CheckerError`] when the settings are invalid ([`CheckerSettings::validate`]), the claim does
/// not match the plant (shapes, weights), a form leaves the floating-point range or the witness
/// replay fails.
pub fn check(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    settings: &CheckerSettings,
) -> Result<CheckReport, CheckerError> {
    settings.validate()?;
    plant.check_claim(supply, weights)?;
    let claim = normalize::normalized(plant, supply, weights)?;
    let ones = vec![1.0; weights.len()];
    let (rel, worst) = forms(&claim.plant, &claim.supply, &ones, claim.zero)?;
    let min_relative = worst.relative;
    let holds = min_relative >= -worst.tolerance;
    let witness = if holds {
        None
    } else {
        let mut w = find_witness(&claim.plant, &claim.supply, &ones, settings, &worst)?;
        // Back to the user's units (exact: a power of two).
        w.exact_value = ldexp(w.exact_value, claim.exponent);
        w.replay_value = ldexp(w.replay_value, claim.exponent);
        Some(w)
    };
    Ok(CheckReport {
        relative_min_eigenvalues: rel,
        min_relative,
        worst_horizon: worst.horizon,
        tolerance: worst.tolerance,
        holds,
        witness,
    })
}

/// The horizon with the smallest $\lambda_{\min}(J_k)/\mathrm{scale}(J_k)$ (the first on a tie).
struct Worst {
    relative: f64,
    horizon: usize,
    tolerance: f64,
    form: DMatrix<f64>,
    scale: f64,
}

/// $\lambda_{\min}(J_k)/\mathrm{scale}(J_k)$ for $k = 1..K$ and the worst horizon, for a
/// normalized claim (its unit `weights`; `zero` when it is zero, and then every $J_k = 0$
/// exactly).
fn forms(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    zero: bool,
) -> Result<(Vec<f64>, Worst), CheckerError> {
    let (n, nu, kk) = (plant.n_x(), plant.n_u(), plant.intervals());
    let a = plant.a();
    let pt = plant.p_tilde(weights);
    let pnorm = norm2(&pt);
    // X: z ↦ x(t_k); acc: accumulated supply form.
    let mut x = DMatrix::identity(n, n);
    let mut acc = DMatrix::zeros(n, n);
    let mut rel = Vec::with_capacity(kk);
    let mut worst: Option<Worst> = None;
    for k in 0..kk {
        let (w, e22) = plant.interval(&a, supply, k);
        let d = x.ncols();
        let dn = d + nu;
        let mut l = DMatrix::zeros(n + nu, dn);
        l.view_mut((0, 0), (n, d)).copy_from(&x);
        l.view_mut((n, d), (nu, nu))
            .copy_from(&DMatrix::identity(nu, nu));
        let mut acc2 = DMatrix::zeros(dn, dn);
        acc2.view_mut((0, 0), (d, d)).copy_from(&acc);
        acc2 += l.transpose() * &w * &l;
        acc = symmetrize(&acc2);
        x = e22.view((0, 0), (n, n + nu)).into_owned() * &l;
        let vend = x.transpose() * &pt * &x;
        let mut j = &acc - &vend;
        {
            let mut v0 = j.view_mut((0, 0), (n, n));
            v0 += &pt;
        }
        let j = symmetrize(&j);
        // Frobenius norms scaled against overflow of the squares (an entry of 1e160 would
        // otherwise make the scale infinite and every ratio zero).
        let fro = |m: &DMatrix<f64>| scaled_norm(m.as_slice());
        let scale = fro(&acc) + fro(&vend) + pnorm;
        // Eigenvalues only (the same symmetric QR iteration without accumulating vectors, so
        // λ_min is the value `sym_eig` returns); the eigenvector is computed once, for the worst
        // horizon, from a copy of its matrix.
        let lmin_k = crate::linalg::lambda_min(&j);
        let range = |reason| CheckerError::Range {
            horizon: k + 1,
            time: plant.times()[k + 1],
            reason,
        };
        // A non-finite entry of J_k makes λ_min NaN (`lambda_min`).
        if !(lmin_k.is_finite() && scale.is_finite()) {
            return Err(range(
                "the exact form or its norm is not finite (the state or the supply overflowed)",
            ));
        }
        let scale = if zero {
            f64::MIN_POSITIVE
        } else if scale < CHECKER_SCALE_MIN {
            return Err(range(
                "the exact form is below 2^-600 of the claim's largest coefficient (products of the data that underflowed could hide a negative eigenvalue)",
            ));
        } else {
            scale
        };
        let r = lmin_k / scale;
        rel.push(r);
        if worst.as_ref().map_or(true, |w| r < w.relative) {
            worst = Some(Worst {
                relative: r,
                horizon: k + 1,
                tolerance: scaled(CHECKER_RTOL, 1.0, dn),
                form: j,
                scale,
            });
        }
    }
    let worst = worst.ok_or(CheckerError::Count {
        name: "intervals",
        expected: 1,
        got: 0,
    })?;
    Ok((rel, worst))
}

/// The witness of a failed check: the eigenvector of $\lambda_{\min}(J_k)$ at the worst
/// horizon $k$, replayed by simulation and confirmed when the replay agrees.
fn find_witness(
    plant: &ScheduledLti,
    supply: &SupplyRate,
    weights: &[f64],
    settings: &CheckerSettings,
    worst: &Worst,
) -> Result<Witness, CheckerError> {
    let (worst_horizon, scale) = (worst.horizon, worst.scale);
    let (vals, vecs) = sym_eig(&worst.form);
    let (vec, lmin) = (vecs.column(0).into_owned(), vals[0]);
    let (x0, inputs) = split_z(plant, &vec, worst_horizon);
    let replay = replay(
        plant,
        supply,
        weights,
        &x0,
        &inputs,
        settings.replay_substeps,
    )?;
    let replay_value = replay[worst_horizon - 1];
    let confirmed = replay_value < 0.0
        && (replay_value - lmin).abs() <= settings.replay_rtol * scale.max(lmin.abs());
    Ok(Witness {
        horizon: worst_horizon,
        x0,
        inputs,
        exact_value: lmin,
        replay_value,
        confirmed,
    })
}
