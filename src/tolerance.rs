//! Named numerical tolerances.
//!
//! Every comparison of floating-point data in the crate goes through one of these constants,
//! scaled by the norm and the dimension of the data it is applied to (see [`scaled`]), so that
//! a decision does not change when the user rescales their model.

/// Relative asymmetry accepted in a matrix that must be symmetric (Q, R, P, LMI blocks) before
/// it is symmetrized: $\|M - M^\top\|_{\max} \le$ `SYMMETRY_RTOL` $\cdot \|M\|_{\max} \cdot n$.
pub const SYMMETRY_RTOL: f64 = 1e-9;

/// Relative size below which an eigenvalue or singular value counts as zero (rank decisions,
/// null spaces of $\hat R$, definiteness of supply blocks).
pub const RANK_RTOL: f64 = 1e-9;

/// Largest $\eta$, relative to the largest entry of $|M(P)|$, for which a storage proved only
/// with $M(P) \preceq \eta I$ is reported as `dissipative_within` (beyond it: *inconclusive*).
/// It decides what is reported, never what is proved: `dissipative` needs $\eta = 0$.
pub const CERTIFICATE_RTOL: f64 = 1e-9;

/// Relative size of $\langle Z, M_0\rangle$ above which a dual (Farkas) point is accepted as a
/// witness of non-dissipativity (and of a negative Popov eigenvalue in the tests' comparison
/// grid scan). A frequency witness is not judged by a threshold: it is proved
/// ([`crate::kyp::verify`]'s witness proof).
pub const WITNESS_RTOL: f64 = 1e-7;

/// Allowance, in units of $(n + 2)\epsilon$ times the size of the terms of $G(j\omega)$
/// ($\max(|CU||X| + |D|)$, $X = (j\omega I - H)^{-1}U^\top B$), for the rounding of $G$ where
/// its terms cancel: the inner products cost $(n + 2)\epsilon$ of that size. Carried into $\Pi$
/// through $2(|Q||G| + |S|)$, it is added to every threshold that proves a sign (witnesses,
/// infeasible levels), so that a cancelling $G$ (a zero near $j\omega$, e.g. $s/(s + a)$ near
/// $\omega = 0$) is never read as a negative eigenvalue. The conditioning of the solve is covered
/// by the relative thresholds ([`WITNESS_RTOL`], [`LEVEL_SET_EIG_RTOL`]); a larger allowance here
/// (10⁴ was tried) widened the $\mathcal L_2$ bracket at n = 100 from 5e-10 to 2.4e-9 relative.
pub const G_ROUNDING_ALLOWANCE: f64 = 16.0;

/// Relative distance to the imaginary axis below which an eigenvalue of a Hamiltonian matrix
/// counts as imaginary, and a pole counts as marginal.
pub const IMAG_AXIS_RTOL: f64 = 1e-8;

/// Relative margin on the spectral abscissa above which a matrix counts as unstable for a
/// "no finite index" answer that no Lyapunov certificate can overturn (wide enough for the
/// eigenvalue perturbation of a Jordan block of size two, $\sqrt{u}\|A\|$).
pub const UNSTABLE_RTOL: f64 = 1e-6;

/// Least $\sigma_{\min}(D)/\sigma_{\max}(D)$ at which $D$ is inverted to form the inverse
/// system $G^{-1}$, whose unstable poles (the zeros of $G$) rule out storages $P \succeq 0$
/// ([`crate::kyp::indices`]'s "no value"); below it the zeros are not computed and no claim is
/// made.
pub const INVERSE_RCOND_MIN: f64 = 1e-8;

/// Relative distance to the imaginary axis below which an eigenvalue $\alpha/\beta$ of the
/// compressed Riccati pencil counts as imaginary: $|\operatorname{Re}\alpha| \le$
/// `RICCATI_AXIS_RTOL`$\cdot\|(\mathcal M_c, \mathcal E_c)\|_{\max}\cdot 2n\cdot|\beta|$ (a few
/// rounding units of the balanced pencil: closer than that, the stable/unstable split is
/// not determined by the data).
pub const RICCATI_AXIS_RTOL: f64 = 1e-13;

/// Fraction of the frequency-grid estimate of the admissible tightening used as the first
/// $\eta$ of [`crate::kyp`]'s Riccati candidates (the grid can miss the minimum, so stay below).
pub const RICCATI_ETA_FRACTION: f64 = 0.5;

/// A Riccati candidate counts as working when the balanced KYP matrix satisfies
/// $\lambda_{\max}(DM(P)D) \le -$`RICCATI_MARGIN_FRACTION`$\cdot\eta$: the residual has not
/// eaten more than this share of the tightening.
pub const RICCATI_MARGIN_FRACTION: f64 = 0.5;

/// A Riccati candidate $P$ counts as definite when the unit-diagonal
/// $\operatorname{diag}(P)^{-1/2}P\operatorname{diag}(P)^{-1/2}$ has $\lambda_{\min} >$
/// `RICCATI_DEFINITE_RTOL`$\cdot n$: a few hundred rounding units, above the rounding of $P$
/// itself and the relative shift $\approx (n + 1)u$ of a rigorous shifted-Cholesky test, and
/// independent of the units of the states. (Looser than [`CERTIFICATE_RTOL`], which also flags
/// near-boundary storages: a lightly damped chain of 400 states has
/// $\lambda_{\min}(P)/\|P\| \approx 10^{-10}$ for every strict storage.)
pub const RICCATI_DEFINITE_RTOL: f64 = 1e-13;

/// Relative Riccati residual (over the sum of the norms of the equation's terms) at which the
/// Newton refinement of a Riccati candidate stops: rounding level.
pub const RICCATI_NEWTON_RTOL: f64 = 1e-15;

/// The Newton refinement of a Riccati candidate also stops once the residual $E$ of the
/// tightened equation satisfies $\|E\|_F \le$ `RICCATI_NEWTON_MARGIN_FRACTION`$\cdot\eta$:
/// since $M(P) + \eta I = L\operatorname{diag}(E, -(\hat R - \eta I))L^\top$ with
/// $L = \begin{bmatrix} I & -K^\top \\ 0 & I\end{bmatrix}$ ($K$ the gain) and
/// $L\operatorname{diag}(E, 0)L^\top = \operatorname{diag}(E, 0)$, $M(P) + \eta I \preceq
/// \operatorname{diag}(E, 0)$: the LMI then keeps all but this share of its margin $\eta$, and
/// further steps cannot change whether the candidate is accepted.
pub const RICCATI_NEWTON_MARGIN_FRACTION: f64 = 1e-2;

/// Scale a base tolerance by the data's norm and dimension.
///
/// A zero norm gives a zero tolerance only when the data are exactly zero, which is what the
/// callers want (a zero matrix is exactly symmetric, exactly singular, …).
#[inline]
pub fn scaled(base: f64, norm: f64, dim: usize) -> f64 {
    base * norm.abs() * (dim.max(1) as f64)
}

/// Relative residual accepted in the pseudo-commutation condition
/// $\|\Phi_y^\top S - S\Phi_u\|_F \le$ `PSEUDO_COMMUTE_RTOL`$\cdot(\|\Phi_y\|_2 + \|\Phi_u\|_2)\|S\|_2\cdot n$.
pub const PSEUDO_COMMUTE_RTOL: f64 = 1e-9;

/// Relative size below which a singular value of a scheduling matrix counts as zero (the rank
/// in $\mathcal{F}_j(t)$, active / strongly active), relative to $\max(\|\Phi\|_2, 1)$: an
/// absolute floor of one keeps a tiny but nonzero schedule (e.g. $10^{-14}\mathbf{1}$) from
/// counting as full rank.
pub const SCHEDULE_RANK_RTOL: f64 = 1e-10;

/// The magnitudes of data the theorems accept: the largest entry of each $Q_i$, $S_i$, $R_i$,
/// and each certified $\bar\sigma$ of the schedules they use ($\bar\sigma_{y,i}$,
/// $\bar\sigma_{u,i}$, $\bar\sigma_\Psi$, $\bar\sigma_u^{1/2}$), must be 0 or within
/// [`MAGNITUDE_MIN`, `MAGNITUDE_MAX`] $= [2^{-100}, 2^{100}] \approx [7.9\cdot10^{-31},
/// 1.3\cdot10^{30}]$. The formulas multiply up to about ten of them (Theorem 1's
/// $\bar\sigma_{y,i}^4\sigma_{S_i}^2/\varepsilon_i$, $\varepsilon_{\min}\nu_{\bar S}^2$), which then
/// stay within $2^{\pm1000}$: no product underflows, where an underflowed upper bound would be
/// a false conclusion (with entries of $10^{-80}$, $\bar\sigma_{y,i}^4 = 10^{-320}$ keeps three
/// digits). An overflow shows as a non-finite conclusion, refused as well.
pub const MAGNITUDE_MIN: f64 = 7.888_609_052_210_118e-31;
/// See [`MAGNITUDE_MIN`] ($2^{100}$).
pub const MAGNITUDE_MAX: f64 = 1.267_650_600_228_229_4e30;

/// Smallest nonzero $\sup_k\|\Phi_{i,k}\|$ (estimated) for which the certified sums of squares
/// $\bar\sigma_u$, $\bar\nu_u$ of [`crate::scheduling::bounds`] are returned ($2^{-450}$): their
/// squares are then at least $2^{-900}$, so the terms that underflow (below $2^{-1022}$) are
/// below rounding. Below it the sum could underflow to a value too small for an upper bound.
pub const SQUARES_MIN: f64 = 3.439_552_567_074_349_4e-136;

/// Relative slack of the exact dissipation checker: $J_k \succeq 0$ is accepted when
/// $\lambda_{\min}(J_k) \ge -$`CHECKER_RTOL`$\cdot\mathrm{scale}(J_k)\cdot\dim$.
pub const CHECKER_RTOL: f64 = 1e-9;

/// Smallest $\mathrm{scale}(J_k)$ the exact checker decides, relative to the claim's largest
/// coefficient ($2^{-600}$; the checker divides the claim by a power of two near it first, so
/// this is an absolute floor on the normalized form). A product of the data that underflows
/// loses at most about $2^{-1022}$ per entry, far below the accepted slack
/// [`CHECKER_RTOL`]$\cdot\mathrm{scale}\approx2^{-630}$; below the floor (an output matrix of
/// $10^{-200}$ with a storage of zero, say) the lost terms could be the whole form and hide a
/// negative eigenvalue, so the form is refused.
pub const CHECKER_SCALE_MIN: f64 = 2.409_919_865_102_884e-181;

/// Relative slack of the pointwise (per-sample) matrix inequalities of Lemmas 2 and 3.
pub const POINTWISE_RTOL: f64 = 1e-10;

/// Largest $\eta$ (absolute: the robot subcontrollers' data are of order one) accepted by the
/// paper check of the subcontrollers as a rounding-level `dissipative_within` proof of their
/// QSR property (exact proofs are impossible there: $D = 0$, $R = 0$, three inputs).
pub const ROBOT_SUBCONTROLLER_ETA: f64 = 1e-9;
/// Distance to the imaginary axis, relative to $|s|$, below which a finite eigenvalue $s$ of the
/// even Popov pencil of [`crate::kyp`]'s exact frequency search counts as a crossing
/// $s = j\omega$. Generous on purpose: an extra test frequency costs one evaluation of
/// $\Pi(j\omega)$, a missed crossing can lose a witness (a touching double root splits by
/// about $\sqrt{\epsilon}$ relative under rounding).
pub const PENCIL_IMAG_RTOL: f64 = 1e-6;

/// Above this condition number of $\hat R$ (of $\hat R_\eta$ for a Riccati solve; estimated
/// there by the squared ratio of the extreme diagonal entries of its Cholesky factor, a lower
/// bound), the Hamiltonian matrix is not formed and the even pencil is used instead: forming
/// $\hat R^{-1}$ would amplify the rounding of the data by more than the Newton refinement (or,
/// for the crossings of the exact frequency search, the generous [`PENCIL_IMAG_RTOL`]) absorbs.
pub const HAMILTONIAN_MAX_COND: f64 = 1e6;

/// Absolute floor of the same test, relative to the norm of the (balanced) pencil: eigenvalues
/// with $|\operatorname{Re} s| \le$ `PENCIL_IMAG_FLOOR_RTOL`$\cdot\|\mathcal M\|$ count as crossings
/// however small $|s|$ is (QZ perturbs every eigenvalue by about $\epsilon\|\mathcal M\|\kappa$).
pub const PENCIL_IMAG_FLOOR_RTOL: f64 = 1e-10;

/// $|\beta|$ (the $\mathcal N$-part of a QZ eigenvalue $\alpha/\beta$), relative to
/// $\|\mathcal N\| = 1$ and times the pencil dimension, below which the eigenvalue is infinite.
pub const PENCIL_INFINITE_RTOL: f64 = 1e-13;

/// $|\alpha| \le$ `PENCIL_SINGULAR_RTOL`$\cdot\|\mathcal M\|\cdot\dim$ together with an infinite
/// $\beta$ marks the pencil as singular ($\det\Pi \equiv 0$): its eigenvalues then prove nothing.
pub const PENCIL_SINGULAR_RTOL: f64 = 1e-11;

/// A crossing is treated as a possible double (touching) root when it lies farther than
/// `PENCIL_DOUBLE_RTOL`$\cdot|s|$ from the axis or within [`NEAR_CROSSING_RTOL`] of another
/// crossing; $\Pi$ is then also evaluated at $\omega(1 \pm$ [`NEAR_CROSSING_RTOL`]$)$.
pub const PENCIL_DOUBLE_RTOL: f64 = 1e-10;

/// Relative offset of the probes either side of a possibly double crossing.
pub const NEAR_CROSSING_RTOL: f64 = 1e-6;

/// Level sets: a Popov eigenvalue below $-$`LEVEL_SET_EIG_RTOL`$\cdot\mu\cdot m$, with
/// $\mu = \|Q\|g^2 + 2\|S\|g + \|R\|$, $g = \|G(j\omega)\|_{\max}$ (the size of the terms summed
/// into $\Pi$), proves the level infeasible; above it everywhere tested, the level counts as
/// feasible. A few hundred units of roundoff: forming $G(j\omega)$ costs about
/// $\epsilon\,\mathrm{cond}(j\omega I - A)$ relative, so this covers resonances with damping
/// down to about $10^{-4}$ while leaving brackets as narrow as $10^{-9}$ relative.
pub const LEVEL_SET_EIG_RTOL: f64 = 1e-11;

/// Level sets: a level counts as feasible only if every evaluated Popov eigenvalue is above
/// $-$`LEVEL_SET_FEASIBLE_RTOL`$\cdot\mu\cdot m$ (the $\mu$ of [`LEVEL_SET_EIG_RTOL`]), a few
/// tens of units of roundoff. Eigenvalues between the two thresholds decide nothing: the
/// search moves on, so the feasible side is never short of the truth by more than rounding.
pub const LEVEL_SET_FEASIBLE_RTOL: f64 = 1e-14;

/// Level sets: the fraction of the rounding floor of $G$ ([`G_ROUNDING_ALLOWANCE`]) within which
/// a Popov eigenvalue still counts as nonnegative for feasibility (plain rounding of the inner
/// products of $G$, without the conditioning allowance). Below 1, so that the feasibility
/// threshold stays below the proof threshold; feasibility proves nothing by itself (the certified
/// side is a storage), it only lets the search climb past rounding noise, e.g. at a cancelling
/// zero.
pub const LEVEL_SET_FEASIBLE_G_FRACTION: f64 = 0.5;
/// Largest accepted $\|R\|_F$ (plus its rounding bound) of the Lyapunov residual
/// $R = A^\top X + XA + I$ in the Hurwitz certificate of [`crate::lti::StateSpace::is_hurwitz`]:
/// below 1, $A^\top X + XA = -I + R \prec 0$, which with $X \succ 0$ proves $A$ Hurwitz; one half
/// leaves room for what the rounding bound misses.
pub const LYAPUNOV_RESIDUAL_MAX: f64 = 0.5;

/// Size (times the dimension) that $\lambda_{\min}$ of the Lyapunov certificate $X$, scaled to a
/// unit diagonal, must exceed for $X \succ 0$ to count as shown.
pub const LYAPUNOV_PD_RTOL: f64 = 1e-12;

// ---------------------------------------------------------------------------------------------
// Gathered from the modules that used them as literals (issue 9): same values, now named.

/// Two break points (or horizon ends) of schedules coincide when they differ by at most
/// `BREAKPOINT_RTOL`$\cdot(1 + |t|)$: relative to the time, with an absolute floor of the same
/// size near $t = 0$.
pub const BREAKPOINT_RTOL: f64 = 1e-12;

/// Relative inflation of the Gershgorin upper bound on $\sigma_{\max}(\Psi)$ before it may prune
/// an exact eigenvalue computation in [`crate::scheduling::sigma_bar_psi`]: the bound, times
/// $1 + $`GERSHGORIN_PRUNE_RTOL`, must not exceed the running maximum (covers its own rounding,
/// so pruning never lowers the result).
pub const GERSHGORIN_PRUNE_RTOL: f64 = 1e-10;

/// Robot example: relative tolerance on the dissipation margin along a simulated run, which is
/// divided by $\max_t\tilde V(t) + \max_t|W(t)|$ (quadrature of 1 ms piecewise-linear samples and
/// the integrator's `rtol = 1e-5`).
pub const ROBOT_DISSIPATION_RTOL: f64 = 1e-6;

/// Campaign: relative slack past the *uncertified* side of a bracket before a certified value
/// counts as a finding (relative to the bracket end; the frequency-domain side is a valid bound
/// in exact arithmetic, evaluated to rounding, and the level-set side to its relative width of
/// $10^{-10}$).
pub const CAMPAIGN_VIOLATION_RTOL: f64 = 1e-6;

/// Campaign: absolute companion of [`CAMPAIGN_VIOLATION_RTOL`] for values near zero.
pub const CAMPAIGN_VIOLATION_ATOL: f64 = 1e-9;

/// Campaign: a best value below this magnitude makes a ratio meaningless (counted as
/// degenerate); absolute, the campaign's instances are of unit scale by construction.
pub const CAMPAIGN_DEGENERATE_ATOL: f64 = 1e-9;

/// Campaign: two head-to-head values within this distance, relative to the larger magnitude,
/// are a tie.
pub const CAMPAIGN_TIE_RTOL: f64 = 1e-9;

/// Campaign: slack on a ratio's side of 1 (the ratio is already relative) accepted as the
/// index's own back-off (its certified side is backed off by at most 1e-3 relative,
/// [`crate::kyp::indices`]).
pub const CAMPAIGN_BACKOFF_RTOL: f64 = 1e-3;

/// Robot example: relative defect $\|\Phi_y^\top S - S\Phi_u\|_F / (\|S\|_F(\|\Phi_y\|_F +
/// \|\Phi_u\|_F))$ below which a pair of `robot::schedules` counts as pseudo-commuting (the
/// exact constructions give rounding-level zero).
pub const ROBOT_PSEUDO_COMMUTATION_RTOL: f64 = 1e-12;

/// Robot LQR: required relative CARE residual (`robot::lqr::care_relative_residual`, already
/// relative to the data) for success.
pub const LQR_CARE_RESIDUAL_RTOL: f64 = 1e-10;

/// Robot LQR: relative asymmetry $\|M - M^\top\|_F/\|M\|_F$ tolerated in the inputs $Q$, $R$
/// and in the solution.
pub const LQR_SYMMETRY_RTOL: f64 = 1e-10;

/// Robot LQR: negative-eigenvalue tolerance for positive semidefiniteness,
/// $\lambda_{\min} \ge -$`LQR_PSD_RTOL`$\cdot\|X\|_2$.
pub const LQR_PSD_RTOL: f64 = 1e-10;

/// Robot LQR: a pivot ratio $\sigma_{\min}/\sigma_{\max}$ below this marks a linear system
/// singular to working precision.
pub const LQR_SINGULAR_PIVOT_RATIO: f64 = 1e3 * f64::EPSILON;

/// Checker: default relative agreement between the simulated replay of a witness and its
/// exact value, relative to $\max(\mathrm{scale}(J_k), |\lambda_{\min}|)$.
pub const CHECKER_REPLAY_RTOL: f64 = 1e-5;

/// Paper checks: smallest accepted Popov eigenvalue, relative to the supply's scale, on the
/// random dissipative instances (`kyp-certificates-random`).
pub const PAPER_CHECK_POPOV_RTOL: f64 = 1e-9;

/// Paper checks: smallest accepted Monte Carlo $J/\mathrm{scale}$ (already relative) of a
/// theorem's conclusion (`*-exact-random`); simulation error sets the size.
pub const PAPER_CHECK_MONTE_CARLO_RTOL: f64 = 1e-7;

/// Paper checks: $R$ of the OSP Theorem 1 route counts as zero below this (absolute; the data of
/// `osp-theorem1-r-zero-iff` are of unit scale).
pub const PAPER_CHECK_OSP_R_ATOL: f64 = 1e-9;

/// Paper checks: smallest accepted relative value (already divided by its scale) of a quantity
/// that is non-negative in exact arithmetic (`osp-theorem1-r-nonnegative`).
pub const PAPER_CHECK_NONNEGATIVE_RTOL: f64 = 1e-14;

/// Paper checks: the certified $\bar\nu_u$ on $[0, T]$ counts as having reached 0 below this
/// (absolute; its true value $e^{-2T}$ is far below it for the largest $T$ used).
pub const PAPER_CHECK_VANISHING_ATOL: f64 = 1e-30;

/// Paper checks: two closed-form bounds within this distance, relative to the larger, are a
/// tie (`isp-ryan-vs-base-case`, `l2-gamma-vs-forbes-damaren`); also the relative gap accepted
/// in `l2-forbes-damaren-vs-theorem1` and the distance at which two linearization points
/// (angles in rad, of unit scale) coincide.
pub const PAPER_CHECK_TIE_RTOL: f64 = 1e-12;

/// Paper checks: floor of a denominator, so that a relative gap of two zeros is 0, not NaN.
pub const PAPER_CHECK_DENOMINATOR_FLOOR: f64 = 1e-300;
