//! Indices by level sets of the Popov function, decided exactly by the even pencil of
//! [`super::pencil`].
//!
//! **Statement.** For a supply family affine in $\theta$, $(Q_0 + \theta Q_1, S_0 + \theta S_1,
//! R_0 + \theta R_1)$, with $\sigma\begin{bmatrix}\hat Q_1 & \hat S_1 \\ \hat S_1^\top & \hat R_1\end{bmatrix} \preceq 0$
//! ($\sigma = +1$ when the index is a maximum, $-1$ when it is a minimum), the set
//! $$\Theta = \{\theta : \Pi_\theta(j\omega) = \Pi_0(j\omega) + \theta\Pi_1(j\omega) \succeq 0\ \ \forall\omega \in \mathbb R \cup \{\infty\}\}$$
//! is a half-line $\{\sigma\theta \le \sigma\theta^\star\}$, and
//! $\sigma\theta^\star = \inf_\omega \bar t(\omega)$ with
//! $\bar t(\omega) = \max\{t : \Pi_0 + t\sigma\Pi_1 \succeq 0 \text{ at } \omega\}$. By the KYP lemma
//! ($(A, B)$ controllable, no imaginary-axis pole) $\theta \in \Theta$ iff the LMI holds with *some*
//! symmetric $P$; positivity of $P$ is checked elsewhere.
//!
//! *Proof outline.* $\sigma\Pi_1(j\omega) \preceq 0$ at every $\omega$ (it is a congruence of the
//! hat block), so $\Theta$ is downward closed in $t = \sigma\theta$, and convex. Membership is
//! decided exactly by [`super::pencil`]: $\hat R_\theta \succeq 0$ and no negative
//! $\lambda_{\min}(\Pi_\theta)$ at $0$, the crossings, between them, beyond them. The search is
//! the level-set iteration of Bruinsma–Steinbuch generalised to the family: keep
//! $\bar t_{ub} = \min \bar t(\omega)$ over evaluated frequencies; test $t = \bar t_{ub} - w/2$
//! ($w$ the wanted width); if $\Pi_t$ is negative somewhere, the pencil's crossings delimit the
//! intervals where it is, and $\bar t$ at their midpoints (necessarily below $t$) is the next
//! $\bar t_{ub}$. For the $\mathcal L_2$ gain ($t = -\gamma^2$) $\bar t(\omega) = -\sigma_{\max}^2(G(j\omega))$
//! and this is exactly the quadratically convergent iteration of Bruinsma and Steinbuch. If
//! a step does not lower $\bar t_{ub}$ (crossings resolved wrongly), plain bisection takes
//! over: the iteration never stops on an unproved side. Three things only save level tests
//! (each an eigenvalue problem of size $2n$): the first $\bar t_{ub}$ is refined by
//! golden-section steps near the least grid samples (on a narrow resonance the peak lies
//! between any grid's samples; started at the peak, the first level test is already the
//! feasible one); the caller may prove that first level's side feasible by other means (a
//! storage, [`level_set_index_with`]), which replaces the test; and the search stops once
//! $\bar t_{ub}$ is within $w$ of the feasible level and of the proved infeasible one, since
//! the index lies between the first two and no level above $\bar t_{ub}$ can be proved
//! feasible.
//!
//! Every infeasible side returned is *proved*: the search takes a level as infeasible when
//! $\lambda_{\min}(\Pi_\theta(j\omega)) < -$[`LEVEL_SET_EIG_RTOL`]$\cdot$scale at the reported
//! $\omega$, and the side returned passes the floating-point witness proof of
//! [`super::witness_proof`] there (a level at most a relative step of one beyond, else an
//! error). "No finite index" is decided from structure, never from a failed search: $A$ with
//! an eigenvalue in the open right half plane while $\hat Q_\theta \preceq 0$ for every
//! $\theta$ ($A^\top P + PA \preceq \hat Q \preceq 0$ has no $P \succ 0$), or an imaginary-axis
//! pole near which $\lambda_{\min}(\Pi_0)$ diverges to $-\infty$ while $\Pi_1$ is constant, or an
//! input $l$ with $D = 0$, $\hat R_\theta e_l \equiv 0$, $CBe_l = 0$ and $C^\top S e_l \ne 0$, for
//! which the KYP LMI forces an indefinite $P$ whatever $\theta$ (likewise a negative
//! $(CBe_l)^\top Se_l$, or a $B^\top C^\top S$ that is not symmetric; the frequency test, which
//! admits indefinite $P$, may pass while no storage $P \succeq 0$ exists), or, with $S$ and $R$
//! fixed, a zero of $G$ in the open right half plane that the supply sees (the same argument on
//! the inverse system when $D$ is invertible, on the zero dynamics when $D = 0$ and $CB$ is).
//!
//! References: N. A. Bruinsma and M. Steinbuch, Systems & Control Letters 14 (1990);
//! S. Boyd, V. Balakrishnan and P. Kabamba, Math. Control Signals Systems 2 (1989);
//! P. Benner, R. Byers, V. Mehrmann and H. Xu, SIAM J. Matrix Anal. Appl. 24 (2002).

use nalgebra::DMatrix;

use super::pencil::{sample, scan_until, Evaluator, Sample};
use super::{lmi, popov, KypError};
use crate::linalg::{hermitian_embedding, lambda_max, max_abs, sym_eig};
use crate::lti::{LtiError, StateSpace};
use crate::supply::SupplyRate;
use crate::tolerance::{
    scaled, LEVEL_SET_EIG_RTOL, LEVEL_SET_FEASIBLE_G_FRACTION, LEVEL_SET_FEASIBLE_RTOL, RANK_RTOL,
};

/// Iteration cap of the level-set search.
const MAX_ITERATIONS: usize = 200;

/// Iterations of the quadratic step before plain bisection is preferred.
const QUADRATIC_ITERATIONS: usize = 40;

/// Least grid samples of $\bar t$ refined by [`refine_bound`].
const PEAK_CANDIDATES: usize = 3;

/// Golden-section steps of [`refine_bound`]: a log-frequency interval of a decade shrinks to
/// $2\cdot10^{-10}$, a millionth of the width of a $\zeta = 10^{-4}$ resonance.
const PEAK_REFINEMENT_ITERS: usize = 48;

/// The "data scale" of the width: this fraction of the largest $|\bar t(\omega)|$ on the grid
/// (it only matters when the index is near zero).
const THETA_FLOOR: f64 = 1e-3;

/// Eigenvalues of $-\sigma\Pi_1$ below this fraction of its norm count as its null space.
const RANGE_RTOL: f64 = 1e-9;

/// The answer of [`level_set_index`] (values of $\theta$).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum LevelSet {
    /// The index lies between `feasible` (no negative Popov eigenvalue at any exact test
    /// frequency, or proved dissipative by the caller of [`level_set_index_with`]) and `infeasible` ($\Pi_\theta(j\omega)$ has an evaluated negative eigenvalue
    /// at `omega`, $\infty$ meaning $\hat R_\theta$).
    Bracket {
        feasible: f64,
        infeasible: f64,
        omega: f64,
    },
    /// No finite index: no $\theta$ is dissipative with a storage $P \succeq 0$ (the paper's
    /// $V \ge 0$), for the reason given.
    Unbounded { reason: String },
    /// No $\theta$ fails the frequency test, as far as the search went: the index is $+\infty$
    /// for a maximum, $-\infty$ for a minimum.
    Empty { reason: String },
}

/// The family in the variable $t = \sigma\theta$ (the θ-part multiplied by σ).
struct Family<'a> {
    sys: &'a StateSpace,
    ev: Evaluator<'a>,
    q0: DMatrix<f64>,
    s0: DMatrix<f64>,
    r0: DMatrix<f64>,
    q1: DMatrix<f64>,
    s1: DMatrix<f64>,
    r1: DMatrix<f64>,
    sigma: f64,
}

impl Family<'_> {
    fn supply(&self, t: f64) -> Result<SupplyRate, KypError> {
        Ok(SupplyRate::new(
            &self.q0 + &self.q1 * t,
            &self.s0 + &self.s1 * t,
            &self.r0 + &self.r1 * t,
        )?)
    }

    fn sample(&self, t: f64, omega: f64) -> Result<Option<Sample>, KypError> {
        let s = self.supply(t)?;
        sample(&self.ev, s.q(), s.s(), s.r(), s.scale(), omega)
    }

    /// Below this, an evaluated eigenvalue proves the level infeasible.
    fn threshold(&self, s: &Sample) -> f64 {
        scaled(LEVEL_SET_EIG_RTOL, s.magnitude, self.sys.n_u()) + s.g_rounding
    }

    /// Above this at every test frequency, the level counts as feasible.
    fn feasible_threshold(&self, s: &Sample) -> f64 {
        scaled(LEVEL_SET_FEASIBLE_RTOL, s.magnitude, self.sys.n_u())
            + LEVEL_SET_FEASIBLE_G_FRACTION * s.g_rounding
    }

    /// $\bar t(\omega)$: the largest $t$ with $\Pi_0 + t\Pi_1 \succeq 0$ on the range of $-\Pi_1$
    /// (`None` at a pole, where $G$ overflows, or where $\Pi_1$ vanishes).
    fn level_at(&self, omega: f64) -> Result<Option<f64>, KypError> {
        let g = match self.ev.response(omega) {
            Ok(g) => g,
            Err(LtiError::PoleOnAxis { .. } | LtiError::Overflow { .. }) => return Ok(None),
            Err(e) => return Err(e.into()),
        };
        let pi0 = hermitian_embedding(&popov::popov_from_g(&g, &self.q0, &self.s0, &self.r0));
        let h = -hermitian_embedding(&popov::popov_from_g(&g, &self.q1, &self.s1, &self.r1));
        let (vals, vecs) = sym_eig(&h);
        let top = vals.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let keep: Vec<usize> = (0..vals.len())
            .filter(|&i| vals[i] > RANGE_RTOL * top)
            .collect();
        if keep.is_empty() {
            return Ok(None);
        }
        let mut basis = DMatrix::zeros(h.nrows(), keep.len());
        for (k, &i) in keep.iter().enumerate() {
            basis.set_column(k, &(vecs.column(i) / vals[i].sqrt()));
        }
        let level = crate::linalg::lambda_min(&(basis.transpose() * &pi0 * &basis));
        Ok(level.is_finite().then_some(level))
    }
}

/// The frequency test at one level: the most negative sample beyond the proof threshold
/// (relative to its magnitude), every frequency below the feasibility threshold, and
/// exactness. Between the two thresholds a level is neither feasible nor proved infeasible.
struct LevelScan {
    worst: Option<Sample>,
    negative: Vec<f64>,
    exact: bool,
}

fn scan_level(f: &Family, t: f64) -> Result<LevelScan, KypError> {
    // A negative sample at the crossings' frequencies already decides the step (the next
    // level comes from the crossing intervals); the safety-net grid is for levels that pass.
    let (samples, exact) = scan_until(&f.ev, &f.supply(t)?, |s| {
        s.eigenvalue < -f.feasible_threshold(s)
    })?;
    let mut worst: Option<Sample> = None;
    let mut negative = Vec::new();
    for s in samples {
        if s.eigenvalue < -f.feasible_threshold(&s) {
            negative.push(s.omega);
        }
        let more_negative = worst.as_ref().map_or(true, |w| {
            s.eigenvalue / s.magnitude < w.eigenvalue / w.magnitude
        });
        if s.eigenvalue < -f.threshold(&s) && more_negative {
            worst = Some(s);
        }
    }
    Ok(LevelScan {
        worst,
        negative,
        exact,
    })
}

/// An infeasible level just above $\bar t$ at `omega`, proved by evaluation (`None` if the
/// eigenvalue stays above the threshold up to a relative step of one).
fn prove_infeasible(
    f: &Family,
    level: f64,
    omega: f64,
    t_scale: f64,
) -> Result<Option<f64>, KypError> {
    for t in outward_levels(level, t_scale) {
        if let Some(s) = f.sample(t, omega)? {
            if s.eigenvalue < -f.threshold(&s) {
                return Ok(Some(t));
            }
        }
    }
    Ok(None)
}

/// The levels $t + 4^k\cdot 4\epsilon s$, $k = 0, 1, \dots$, up to a relative step of one
/// ($s = \max(|t|, t_{\text{scale}})$): where an infeasible level is looked for beyond $t$.
pub(crate) fn outward_levels(level: f64, t_scale: f64) -> impl Iterator<Item = f64> {
    let size = level.abs().max(t_scale).max(f64::MIN_POSITIVE);
    std::iter::successors(Some(4.0 * f64::EPSILON * size), |s| Some(s * 4.0))
        .take_while(move |&step| step <= size)
        .map(move |step| level + step)
}

/// State of the search in the variable $t$.
struct Search {
    ub: f64,
    feasible: Option<f64>,
    infeasible: Option<(f64, f64)>,
    /// Lowest level found neither feasible nor proved infeasible (between the thresholds).
    undecided: Option<f64>,
    t_scale: f64,
    quadratic: bool,
    down_step: f64,
    up_step: f64,
}

impl Search {
    fn set_infeasible(&mut self, t: f64, omega: f64) {
        if self.infeasible.map_or(true, |(x, _)| t < x) {
            self.infeasible = Some((t, omega));
        }
    }

    /// The lowest level known not to be feasible.
    fn not_feasible(&self) -> Option<f64> {
        match (self.infeasible, self.undecided) {
            (Some((x, _)), Some(u)) => Some(x.min(u)),
            (Some((x, _)), None) => Some(x),
            (None, u) => u,
        }
    }

    /// The bracket `(feasible, infeasible, ω)` once the search can stop at the width `target`:
    /// the feasible level within `target` of the lowest level known not to be feasible, or
    /// the bound $\bar t_{ub}$ within `target` of the feasible level with the infeasible one
    /// within `target` above it (levels above $\bar t_{ub}$ cannot be proved feasible, and the
    /// index lies in $[\text{feasible}, \bar t_{ub}]$: further tests could only repeat the proof
    /// of the infeasible side).
    fn settled(&self, target: f64) -> Option<(f64, f64, f64)> {
        let (Some(fe), Some((ti, w)), Some(nf)) =
            (self.feasible, self.infeasible, self.not_feasible())
        else {
            return None;
        };
        let settled = self.ub - fe <= target && ti - self.ub <= target;
        (nf - fe <= target || settled).then_some((fe, ti, w))
    }

    fn next_level(&mut self, target: f64) -> f64 {
        let inf = self.not_feasible().unwrap_or(self.ub);
        if let (Some(f), None) = (self.feasible, self.infeasible) {
            // Nothing proved infeasible yet: climb from the feasible side.
            self.up_step = if self.up_step == 0.0 {
                target
            } else {
                4.0 * self.up_step
            };
            return f.max(self.ub) + self.up_step;
        }
        match (self.feasible, self.quadratic) {
            (Some(f), true) => (self.ub - 0.5 * target).max(0.5 * (f + inf)),
            (Some(f), false) => 0.5 * (f + inf),
            (None, true) => self.ub - 0.5 * target,
            (None, false) => {
                self.down_step *= 4.0;
                inf - self.down_step
            }
        }
    }
}

/// One level test at `t`; updates the search.
fn step(f: &Family, st: &mut Search, t: f64) -> Result<(), KypError> {
    let ls = scan_level(f, t)?;
    if ls.negative.is_empty() {
        if !ls.exact {
            return Err(KypError::Numerical {
                step: "level set",
                reason: format!(
                    "the pencil is singular at θ = {:e}: feasibility is not proved",
                    f.sigma * t
                ),
            });
        }
        st.feasible = Some(st.feasible.map_or(t, |x| x.max(t)));
        return Ok(());
    }
    match &ls.worst {
        Some(worst) => st.set_infeasible(t, worst.omega),
        None => st.undecided = Some(st.undecided.map_or(t, |u| u.min(t))),
    }
    let mut best: Option<(f64, f64)> = None;
    for w in ls.negative {
        if let Some(l) = f.level_at(w)? {
            if best.map_or(true, |(b, _)| l < b) {
                best = Some((l, w));
            }
        }
    }
    match best {
        Some((l, w)) if l < t && l < st.ub => {
            st.ub = l;
            if let Some(ti) = prove_infeasible(f, l, w, st.t_scale)? {
                st.set_infeasible(ti, w);
            }
        }
        _ => st.quadratic = false,
    }
    Ok(())
}

/// Validate the family and fold σ into its θ-part.
#[allow(clippy::too_many_arguments)]
fn family<'a>(
    sys: &'a StateSpace,
    q0: &DMatrix<f64>,
    q1: &DMatrix<f64>,
    s0: &DMatrix<f64>,
    s1: &DMatrix<f64>,
    r0: &DMatrix<f64>,
    r1: &DMatrix<f64>,
    maximize: bool,
) -> Result<Family<'a>, KypError> {
    let base = SupplyRate::new(q0.clone(), s0.clone(), r0.clone())?;
    let part = SupplyRate::new(q1.clone(), s1.clone(), r1.clone())?;
    super::check_dims(sys, &base)?;
    super::check_dims(sys, &part)?;
    let sigma = if maximize { 1.0 } else { -1.0 };
    let (qh, sh, rh) = lmi::hats(sys, q1, s1, r1);
    let block = crate::linalg::block2(&qh, &sh, &sh.transpose(), &rh) * sigma;
    if lambda_max(&block) > scaled(RANK_RTOL, max_abs(&block), block.nrows()) {
        return Err(KypError::Parameter { name: "family", reason: format!("the θ-part must satisfy σ[Q̂₁ Ŝ₁; Ŝ₁ᵀ R̂₁] ⪯ 0 (σ = {sigma}) so that the feasible θ form a half-line") });
    }
    Ok(Family {
        sys,
        ev: Evaluator::new(sys),
        q0: q0.clone(),
        s0: s0.clone(),
        r0: r0.clone(),
        q1: q1 * sigma,
        s1: s1 * sigma,
        r1: r1 * sigma,
        sigma,
    })
}

/// Initial $\bar t_{ub}$ over the grid (with 0 and ∞), refined near its least samples
/// ([`refine_bound`]; adjacent ones, often the two sides of one resonance peak, in one
/// interval), and the size of $t$ in the data.
fn initial_bound(f: &Family) -> Result<Option<(f64, f64, f64)>, KypError> {
    let mut samples = Vec::new();
    let mut t_scale = 0.0_f64;
    for (i, &w) in f.ev.grid.iter().enumerate() {
        if let Some(l) = f.level_at(w)? {
            t_scale = t_scale.max(l.abs());
            samples.push((l, i));
        }
    }
    samples.sort_by(|x, y| x.0.total_cmp(&y.0));
    let Some(&(l, i)) = samples.first() else {
        return Ok(None);
    };
    let mut best = (l, f.ev.grid[i]);
    let mut least: Vec<usize> = samples.iter().take(PEAK_CANDIDATES).map(|s| s.1).collect();
    least.sort_unstable();
    for run in least.chunk_by(|a, b| b - a == 1) {
        if let Some((l, w)) = refine_bound(f, run[0], run[run.len() - 1])? {
            if l < best.0 {
                best = (l, w);
            }
        }
    }
    Ok(Some((best.0, best.1, t_scale.max(f64::MIN_POSITIVE))))
}

/// The least $\bar t$ found by golden-section steps on $\log\omega$ between the grid neighbours
/// of the samples `first..=last` (`None` at $0$ or $\infty$). Every value is an evaluated
/// $\bar t(\omega)$, so still at least the index: only the number of level tests depends on it
/// (a bound already at the peak leaves one, the feasible one), and on a lightly damped
/// resonance the peak lies between any grid's samples.
fn refine_bound(f: &Family, first: usize, last: usize) -> Result<Option<(f64, f64)>, KypError> {
    let grid = &f.ev.grid;
    let (Some(&lo), Some(&hi)) = (grid.get(first.wrapping_sub(1)), grid.get(last + 1)) else {
        return Ok(None);
    };
    if !(lo > 0.0 && hi.is_finite() && lo < hi) {
        return Ok(None);
    }
    let (w, v) = super::golden::minimize_log_frequency(
        |w| Ok::<_, KypError>(f.level_at(w)?.unwrap_or(f64::INFINITY)),
        lo,
        hi,
        PEAK_REFINEMENT_ITERS,
    )?;
    Ok(v.is_finite().then_some((v, w)))
}

/// The extreme $\theta$ of a supply family (module documentation) as a bracket of width at
/// most `rtol`$\cdot\max(|\theta|, \text{data scale})$ where rounding allows, or the reason
/// why there is no finite index. The data scale is [`THETA_FLOOR`] times the largest
/// $|\bar t(\omega)|$ on the grid. When rounding does not allow the width (the Popov
/// eigenvalues near the index sit between [`LEVEL_SET_FEASIBLE_RTOL`] and
/// [`LEVEL_SET_EIG_RTOL`]), the narrowest proved bracket found is returned after
/// `MAX_ITERATIONS` level tests; both of its sides still mean what [`LevelSet::Bracket`] says.
#[allow(clippy::too_many_arguments)]
pub(crate) fn level_set_index(
    sys: &StateSpace,
    q0: &DMatrix<f64>,
    q1: &DMatrix<f64>,
    s0: &DMatrix<f64>,
    s1: &DMatrix<f64>,
    r0: &DMatrix<f64>,
    r1: &DMatrix<f64>,
    maximize: bool,
    rtol: f64,
) -> Result<LevelSet, KypError> {
    let mut no_proof = |_: f64, _: f64| Ok(None);
    level_set_index_with(sys, q0, q1, s0, s1, r0, r1, maximize, rtol, &mut no_proof)
}

/// [`level_set_index`], offering the caller a proof of the feasible side before the first
/// level test. Once the first bound $\bar t_{ub}$ is in and the level just above it is proved
/// infeasible, `prove_feasible(θ, ω)` is called once with $\theta = \sigma(\bar t_{ub} - w/2)$
/// (the level the first test would take, $w$ the wanted width) and the frequency of
/// $\bar t_{ub}$. It returns a $\theta'$ it has proved dissipative, on the feasible side of
/// $\theta$ (for an index, a Riccati storage accepted by the rigorous check), or `None`. A
/// $\theta'$ is the bracket's feasible side, with no level test: a storage $P \succ 0$ gives
/// $\Pi_{\theta'}(j\omega) \succeq 0$ at every $\omega$, more than the level test shows. The
/// level test it saves is, at $n = 100$, an eigenvalue problem of size $200$.
#[allow(clippy::too_many_arguments)]
pub(crate) fn level_set_index_with(
    sys: &StateSpace,
    q0: &DMatrix<f64>,
    q1: &DMatrix<f64>,
    s0: &DMatrix<f64>,
    s1: &DMatrix<f64>,
    r0: &DMatrix<f64>,
    r1: &DMatrix<f64>,
    maximize: bool,
    rtol: f64,
    prove_feasible: &mut dyn FnMut(f64, f64) -> Result<Option<f64>, KypError>,
) -> Result<LevelSet, KypError> {
    if !(rtol.is_finite() && rtol > 0.0) {
        return Err(KypError::Parameter {
            name: "rtol",
            reason: format!("must be positive and finite, got {rtol}"),
        });
    }
    let f = family(sys, q0, q1, s0, s1, r0, r1, maximize)?;
    if let Some(reason) = structural_unbounded(&f)? {
        return Ok(LevelSet::Unbounded { reason });
    }
    let Some((ub, w_ub, t_scale)) = initial_bound(&f)? else {
        return no_theta_dependence(&f);
    };
    let mut st = Search {
        ub,
        feasible: None,
        infeasible: None,
        t_scale,
        quadratic: true,
        undecided: None,
        down_step: 0.5 * t_scale,
        up_step: 0.0,
    };
    if let Some(ti) = prove_infeasible(&f, ub, w_ub, t_scale)? {
        st.set_infeasible(ti, w_ub);
        let target = stopping_width(rtol, ub, t_scale);
        if ti - ub <= target {
            if let Some(theta) = prove_feasible(f.sigma * (ub - 0.5 * target), w_ub)? {
                if f.sigma * theta <= ub {
                    return bracket(&f, f.sigma * theta, ti, w_ub, t_scale);
                }
            }
        }
    }
    for k in 0..MAX_ITERATIONS {
        let target = stopping_width(rtol, st.ub, t_scale);
        if let Some((fe, ti, w)) = st.settled(target) {
            return bracket(&f, fe, ti, w, t_scale);
        }
        if k == QUADRATIC_ITERATIONS && st.feasible.is_some() {
            st.quadratic = false;
        }
        let t = st.next_level(target);
        if !t.is_finite() {
            return Err(KypError::Numerical {
                step: "level set",
                reason: format!("the search left the finite range (σθ = {t:e})"),
            });
        }
        step(&f, &mut st, t)?;
    }
    match (st.feasible, st.infeasible) {
        (Some(fe), Some((ti, w))) => bracket(&f, fe, ti, w, t_scale),
        (None, Some((ti, _))) => Err(KypError::Numerical {
            step: "level set",
            reason: format!(
                "no feasible θ found down to σθ = {ti:e} in {MAX_ITERATIONS} level tests"
            ),
        }),
        _ => Err(KypError::Numerical {
            step: "level set",
            reason: "no level could be proved infeasible".into(),
        }),
    }
}

/// The width at which the search stops: `rtol` relative to the bound $\bar t_{ub}$, floored at
/// [`THETA_FLOOR`] of the data scale $t_{\text{scale}}$ so that an index at $0$ is bracketed to a
/// width relative to the data, not driven into the subnormals.
fn stopping_width(rtol: f64, ub: f64, t_scale: f64) -> f64 {
    rtol * ub.abs().max(THETA_FLOOR * t_scale)
}

/// The bracket, its infeasible side proved by the floating-point witness proof of
/// [`super::witness_proof`] at `omega` (at `infeasible`, or at most a relative step of one
/// beyond it, as in [`prove_infeasible`]); an error when no level there can be proved.
fn bracket(
    f: &Family,
    feasible: f64,
    infeasible: f64,
    omega: f64,
    t_scale: f64,
) -> Result<LevelSet, KypError> {
    for level in std::iter::once(infeasible).chain(outward_levels(infeasible, t_scale)) {
        if let Some(s) = f.sample(level, omega)? {
            let supply = f.supply(level)?;
            if super::witness_proof::prove_direction(f.sys, &supply, omega, &s.direction).is_some()
            {
                return Ok(LevelSet::Bracket {
                    feasible: f.sigma * feasible,
                    infeasible: f.sigma * level,
                    omega,
                });
            }
        }
    }
    Err(KypError::Numerical {
        step: "level set",
        reason: format!(
            "the infeasible side σθ = {infeasible:e} at ω = {omega:e} could not be proved in floating point"
        ),
    })
}

/// $\Pi_1$ vanishes at every grid frequency: the answer does not depend on θ there.
fn no_theta_dependence(f: &Family) -> Result<LevelSet, KypError> {
    let ls = scan_level(f, 0.0)?;
    Ok(match ls.worst {
        Some(w) => LevelSet::Unbounded { reason: format!("the θ-part of Π vanishes on the frequency grid and Π₀ has the eigenvalue {:e} at ω = {:e}", w.eigenvalue, w.omega) },
        None => LevelSet::Empty { reason: "the θ-part of Π vanishes on the frequency grid and Π₀ ⪰ 0 at every exact test frequency".into() },
    })
}

/// Wrappers for the integration tests (`tests/core/kyp_pencil.rs`); not part of the API.
#[doc(hidden)]
pub mod testing;

mod unbounded;
use unbounded::structural_unbounded;
pub(crate) use unbounded::supply_sees_unstable_modes;

#[cfg(test)]
#[path = "levelset_tests.rs"]
mod levelset_tests;
