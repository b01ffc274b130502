//! Candidate storages from algebraic Riccati equations, in $O(n^3)$, for $\hat R \succ 0$.
//!
//! **Statement.** Let $\hat R \succ 0$, $(A, B)$ be stabilizable and the Hamiltonian
//! $H = \begin{bmatrix} F & G \\ Q_r & -F^\top \end{bmatrix}$,
//! $F = A - B\hat R^{-1}\hat S^\top$, $G = B\hat R^{-1}B^\top$, $Q_r = \hat Q - \hat S\hat R^{-1}\hat S^\top$,
//! have no eigenvalue on the imaginary axis. Then the Riccati equation
//! $F^\top P + PF + PGP - Q_r = 0$ has a unique stabilizing solution $P_-$ ($F + GP_-$ Hurwitz)
//! and, for $(A, B)$ controllable, an anti-stabilizing one $P_+$; every symmetric $P$ with
//! $M(P) \preceq 0$ satisfies $P_- \preceq P \preceq P_+$, so a storage $P \succ 0$ exists iff
//! $P_+ \succ 0$ (Willems 1971). Solving the equation for the *tightened* data
//! $(\hat Q - \eta I, \hat S, \hat R - \eta I)$ gives a $P$ with $M(P) = -\eta I + $ (rounding),
//! a strict certificate candidate.
//!
//! *Proof outline.* By the Schur complement ($\hat R \succ 0$), $M(P) \preceq 0$ iff
//! $\mathcal R(P) = A^\top P + PA - \hat Q + (PB - \hat S)\hat R^{-1}(B^\top P - \hat S^\top) \preceq 0$,
//! and $\mathcal R(P) = F^\top P + PF + PGP - Q_r$. A solution of $\mathcal R(P) = 0$ is a
//! graph subspace $\operatorname{span}[I; P]$ invariant under $H$, with
//! $H[I; P] = [I; P](F + GP)$; taking the $n$-dimensional stable (unstable) invariant
//! subspace $[U_1; U_2]$ gives $P_\mp = U_2U_1^{-1}$ (Laub 1979). With tightened data,
//! $M(P) = M_\eta(P) - \eta I$ and $M_\eta(P) \preceq 0$ because its Schur complement is
//! $\mathcal R_\eta(P) = 0$ and $\hat R - \eta I \succ 0$.
//!
//! **Algorithm** (the route of SLICOT SB02OD and Arnold & Laub 1984, without forming
//! $\hat R^{-1}$). With the extended $(2n + m)$ pencil
//! $$\mathcal M - s\mathcal E = \begin{bmatrix} A & 0 & B \\ \hat Q & -A^\top & \hat S \\ \hat S^\top & -B^\top & \hat R\end{bmatrix} - s\begin{bmatrix} I && \\ & I & \\ && 0\end{bmatrix},$$
//! a vector $[x; Px; u]$ is a generalized eigenvector with eigenvalue $s$ iff
//! $u = \hat R^{-1}(B^\top P - \hat S^\top)x$ and $(F + GP)x = sx$, given $\mathcal R(P) = 0$.
//! 1. *Balancing*: a diagonal state scaling $x = T\tilde x$ (and the Jacobi scaling $V$ of
//!    $\hat R$ on $u$) chosen by LAPACK `dgebal` on $|\mathcal M| + \mathcal E$ and symmetrized
//!    so that it is a change of coordinates of the system, $\tilde P = TPT$; the tightening is
//!    applied in these coordinates, so $M(P) \approx -\eta D^{-2}$ with $D = \operatorname{diag}(T, V)$.
//! 2. *Compression*: $[B; \hat S; \hat R] = Q[R_1; 0]$ (QR); the last $2n$ rows of
//!    $Q^\top(\mathcal M - s\mathcal E)$ restricted to the first $2n$ columns are a regular
//!    $2n\times 2n$ pencil with the finite spectrum of $H$.
//! 3. *QZ* (`dgges`) and *reordering* (`dtgsen`) to put the stable (unstable) eigenvalues
//!    first; $P = U_2U_1^{-1}$ from the first $n$ right Schur vectors, symmetrized.
//! 4. *Tightening*: $\eta$ starts at a fraction of the smallest, over
//!    [`super::popov::frequency_grid`], of the largest $\eta$ with
//!    $\Pi(j\omega) - \eta(I + X^*X) \succeq 0$, $X = (j\omega I - A)^{-1}B$ (the Popov matrix
//!    of the tightened data; $X$ by one Hessenberg reduction and $O(n^2)$ solves); it decreases
//!    by factors of ten while the split or the LMI margin fails, and increases (at most
//!    twice) when only $\lambda_{\min}(P)$, which grows with $\eta$, is too small.
//! 5. *Refinement*: Newton (defect-correction) steps on the tightened equation, each a
//!    Lyapunov equation for the closed loop $A + BK$ solved by Bartels–Stewart (`dgees`,
//!    `dtrsyl`), kept while the relative residual decreases.
//!
//! The margin of step 4 is also evaluated at frequencies the caller knows to matter (the peak
//! of an index: [`RiccatiSearch::start`]'s `hints`), and every candidate goes to the caller's
//! check as soon as it is computed, the search stopping at the first one taken
//! ([`RiccatiSearch::start`], [`RiccatiSearch::rest_until`]): the anti-stabilizing solution of
//! a tightening is solved only when the stabilizing one is rejected.
//! For $\hat R = 0$ ($D = 0$, $R = 0$), where no Riccati equation exists, [`singular`] solves
//! the one of regularised data and corrects towards $PB = \hat S$.
//!
//! Acceptance is not decided here: the caller checks every candidate independently.
//!
//! **References.** J. C. Willems, "Least squares stationary optimal control and the algebraic
//! Riccati equation", IEEE TAC 16(6), 1971. A. J. Laub, "A Schur method for solving algebraic
//! Riccati equations", IEEE TAC 24(6), 1979. W. F. Arnold and A. J. Laub, "Generalized
//! eigenproblem algorithms and software for algebraic Riccati equations", Proc. IEEE 72(12),
//! 1984. SLICOT routine SB02OD (and SB02OY for the compression).

mod hamiltonian;
mod margin;
mod newton;
pub(in crate::kyp) mod schur;
mod singular;
mod testing;

pub(crate) use singular::singular_storages;
pub use testing::{riccati_search_hidden, riccati_storages_hidden};

use margin::margin_estimate;
pub(crate) use margin::MarginFrequencies;
use newton::{refine, SimilarClosedLoop};
use schur::{balancing, compressed_pencil, graph_solution, qz};

use nalgebra::DMatrix;

use super::{check_dims, lmi, KypError};
use crate::linalg::{is_positive_definite, lambda_max, lambda_min, max_abs, symmetrize};
use crate::lti::StateSpace;
use crate::supply::SupplyRate;
use crate::tolerance::{
    scaled, RANK_RTOL, RICCATI_DEFINITE_RTOL, RICCATI_ETA_FRACTION, RICCATI_MARGIN_FRACTION,
};

/// Number of tightenings tried, each ten times smaller than the previous one.
const ETA_TRIES: usize = 6;
/// Number of larger tightenings (each ten times larger) tried when $P$ is not definite enough.
const ETA_UP_TRIES: usize = 2;
/// The tightening stays below this fraction of $\lambda_{\min}(\hat R)$ (balanced), so that
/// $\hat R - \eta I \succ 0$.
const ETA_CAP_FRACTION: f64 = 0.9;
/// Newton refinement steps at most (quadratic convergence from the Schur solution).
const NEWTON_STEPS: usize = 3;
/// Logarithmically spaced frequencies of the margin estimate (plus 0, the poles and ∞).
const ETA_GRID_POINTS: usize = 60;

/// A candidate storage $P$ from a Riccati equation (not yet accepted: see [`super::check_certificate`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RiccatiCandidate {
    /// $P = P^\top$.
    pub p: DMatrix<f64>,
    /// The tightening $\eta$ of the data (in balanced coordinates).
    pub eta: f64,
    /// Stabilizing ($P_-$) or anti-stabilizing ($P_+$) solution.
    pub stabilizing: bool,
    /// Relative residual of the tightened Riccati equation: $\|\mathcal R_\eta(P)\|_F$ over the
    /// sum of the Frobenius norms of its terms.
    pub residual: f64,
    /// $\lambda_{\min}$ of the unit-diagonal $P$, $\operatorname{diag}(P)^{-1/2}P\operatorname{diag}(P)^{-1/2}$:
    /// definiteness independent of the units of the states (what a shifted-Cholesky test sees).
    pub p_unit_min_eig: f64,
    /// $M(P)$ for the original data.
    pub lmi: DMatrix<f64>,
    /// The balancing $D = \operatorname{diag}(T, V)$ (length $n + m$).
    pub scaling: Vec<f64>,
    /// $\lambda_{\max}(DM(P)D)$, about $-\eta$.
    pub balanced_lmi_max_eig: f64,
}

impl RiccatiCandidate {
    /// $\lambda_{\min}(P)$ as computed (a diagnostic: computed on demand, since the search
    /// decides by unit-invariant quantities only).
    pub fn p_min_eig(&self) -> f64 {
        lambda_min(&self.p)
    }

    /// $\lambda_{\max}(M(P))$ for the original data, as computed (a diagnostic, on demand).
    pub fn lmi_max_eig(&self) -> f64 {
        lambda_max(&self.lmi)
    }

    /// $P \succ 0$ (Cholesky, and $\lambda_{\min}$ of the unit-diagonal $P$ above
    /// [`RICCATI_DEFINITE_RTOL`]$\cdot n$), and the balanced LMI holds with at least
    /// [`RICCATI_MARGIN_FRACTION`] of the tightening (so $M(P) \prec 0$: $DM(P)D$ is a
    /// congruence of it). Only quantities independent of the units of the states and inputs:
    /// plain eigenvalues of a $P$ or $M(P)$ whose entries span many decades have the wrong sign
    /// by rounding. A search criterion, not acceptance.
    pub fn works(&self) -> bool {
        let n = self.p.nrows();
        is_positive_definite(&self.p)
            && self.p_unit_min_eig > scaled(RICCATI_DEFINITE_RTOL, 1.0, n)
            && self.margin_holds()
    }

    /// $\lambda_{\max}(DM(P)D) \le -$[`RICCATI_MARGIN_FRACTION`]$\cdot\eta$: the balanced LMI
    /// keeps that part of the tightening.
    fn margin_holds(&self) -> bool {
        self.balanced_lmi_max_eig <= -RICCATI_MARGIN_FRACTION * self.eta
    }

    /// The margin holds and the unit-diagonal $P$ has $\lambda_{\min} > 0$, definite or not
    /// (unit-invariant, as in [`works`](Self::works)): when a candidate at the first tightening
    /// meets it without working, [`RiccatiSearch::rest_until`] tries larger tightenings.
    fn meets_margin(&self) -> bool {
        self.p_unit_min_eig > 0.0 && self.margin_holds()
    }
}

/// Candidate storages from the stabilizing and anti-stabilizing solutions of the tightened
/// Riccati equation, for every tightening tried, best first ([`RiccatiSearch`]).
///
/// Returns `[]` when $\hat R$ is not positive definite (unit-diagonal scaling, [`RANK_RTOL`]),
/// when the frequency scan finds no positive margin, or when the pencil has eigenvalues on the
/// imaginary axis (or no clean stable/unstable split) at every tightening tried: the supply
/// is then not strictly satisfiable by this route and the caller falls back to the SDP.
pub(crate) fn riccati_storages(
    sys: &StateSpace,
    supply: &SupplyRate,
) -> Result<Vec<RiccatiCandidate>, KypError> {
    let Some(search) = RiccatiSearch::start(sys, supply, &[], |_| false)? else {
        return Ok(Vec::new());
    };
    let mut out = search.first().to_vec();
    out.extend(search.rest()?);
    sort_best_first(&mut out);
    Ok(out)
}

/// The tightening search in two stages, so that [`super::verify`] can look for a frequency
/// witness between them: [`first`](Self::first) holds the candidates at the first tightening
/// (one QZ), [`rest`](Self::rest) computes the other tightenings only when no candidate of the
/// first one works.
pub(crate) struct RiccatiSearch<'a> {
    sys: &'a StateSpace,
    /// A copy (small: $p \times p$, $p \times m$, $m \times m$), so that a search can outlive the
    /// caller's supply and be resumed ([`crate::kyp::primal::riccati_first_attempt`]).
    supply: SupplyRate,
    bal: Data,
    d: Vec<f64>,
    eta0: f64,
    cap: f64,
    first: Vec<RiccatiCandidate>,
    /// A candidate of the first tightening was taken by the caller's check.
    accepted: bool,
}

impl<'a> RiccatiSearch<'a> {
    /// Balancing, the margin estimate (on the grid and at the frequencies `hints`, see
    /// [`margin_estimate`]) and the candidates at the first tightening, each handed to `accept`
    /// (the caller's rigorous check) as soon as it is computed: the anti-stabilizing one is
    /// computed only when the stabilizing one is neither taken nor [`works`](RiccatiCandidate::works).
    /// `None` when this route does not apply ($\hat R$ not definite, no positive margin).
    pub(crate) fn start(
        sys: &'a StateSpace,
        supply: &SupplyRate,
        hints: &[f64],
        accept: impl FnMut(&RiccatiCandidate) -> bool,
    ) -> Result<Option<Self>, KypError> {
        Self::start_with(sys, supply, hints, MarginFrequencies::GridAndHints, accept)
    }

    /// [`start`](Self::start) with the first margin estimate at the frequencies `at`.
    pub(crate) fn start_with(
        sys: &'a StateSpace,
        supply: &SupplyRate,
        hints: &[f64],
        at: MarginFrequencies,
        mut accept: impl FnMut(&RiccatiCandidate) -> bool,
    ) -> Result<Option<Self>, KypError> {
        check_dims(sys, supply)?;
        let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
        let orig = Data {
            a: sys.a().clone(),
            b: sys.b().clone(),
            qh,
            sh,
            rh,
        };
        if !r_hat_definite(&orig.rh) {
            return Ok(None);
        }
        let d = balancing(&orig)?;
        let bal = orig.scaled(&d);
        let mu = margin_estimate(sys, supply, &bal, &d, hints, at)?;
        if mu.is_nan() || mu <= 0.0 {
            return Ok(None);
        }
        let cap = ETA_CAP_FRACTION * lambda_min(&bal.rh);
        let eta0 = (RICCATI_ETA_FRACTION * mu).min(cap);
        let (mut first, accepted) = solve_tightened(sys, supply, &bal, &d, eta0, &mut accept)?;
        sort_best_first(&mut first);
        Ok(Some(RiccatiSearch {
            sys,
            supply: supply.clone(),
            bal,
            d,
            eta0,
            cap,
            first,
            accepted,
        }))
    }

    /// The candidates at the first tightening, best first.
    pub(crate) fn first(&self) -> &[RiccatiCandidate] {
        &self.first
    }

    /// The candidates at the other tightenings, in the order computed (`[]` when one at the
    /// first works): see [`rest_until`](Self::rest_until).
    pub(crate) fn rest(&self) -> Result<Vec<RiccatiCandidate>, KypError> {
        self.rest_until(&[], |_| false)
    }

    /// The other tightenings, each candidate handed to `accept` as soon as it is computed; the
    /// search stops at the first one `accept` takes (the caller's rigorous check), and returns
    /// the candidates in the order computed. When the candidates at the first tightening satisfy
    /// the LMI margin but $P$ is not definite enough: larger tightenings (up to the cap;
    /// $\lambda_{\min}(P)$ grows with $\eta$); otherwise smaller ones, starting from a fraction of
    /// the margin re-estimated at the frequencies `hints` when that is below the first one
    /// (the grid estimate overshoots on a narrow resonance, and each tenfold step costs a QZ).
    pub(crate) fn rest_until(
        &self,
        hints: &[f64],
        mut accept: impl FnMut(&RiccatiCandidate) -> bool,
    ) -> Result<Vec<RiccatiCandidate>, KypError> {
        let mut out = Vec::new();
        if self.accepted || self.first.iter().any(RiccatiCandidate::works) {
            return Ok(out);
        }
        let up = self.first.iter().any(RiccatiCandidate::meets_margin);
        for eta in tightening_schedule(self.rest_start(up, hints)?, up, self.cap) {
            let (cands, taken) =
                solve_tightened(self.sys, &self.supply, &self.bal, &self.d, eta, &mut accept)?;
            let works = cands.iter().any(RiccatiCandidate::works);
            let clean = cands.iter().any(RiccatiCandidate::meets_margin);
            out.extend(cands);
            if search_stops(taken, works, up, clean) {
                break;
            }
        }
        Ok(out)
    }

    /// Where [`rest_until`](Self::rest_until) starts: at $\eta_0$ going up or without hints;
    /// going down, at [`hinted_start`] of [`RICCATI_ETA_FRACTION`] of the margin re-estimated
    /// at the `hints`.
    fn rest_start(&self, up: bool, hints: &[f64]) -> Result<f64, KypError> {
        if up || hints.is_empty() {
            return Ok(self.eta0);
        }
        let mu = margin_estimate(
            self.sys,
            &self.supply,
            &self.bal,
            &self.d,
            hints,
            MarginFrequencies::GridAndHints,
        )?;
        Ok(hinted_start(self.eta0, RICCATI_ETA_FRACTION * mu))
    }
}

/// The downward search's start from the first tightening `eta0` and the `hinted` one: one
/// tenfold step above `hinted` (the loop divides first) when $0 < 10\,$`hinted`$ < $`eta0`,
/// else `eta0` (a hinted value that is not positive, or not below, is no better start).
fn hinted_start(eta0: f64, hinted: f64) -> f64 {
    if hinted > 0.0 && 10.0 * hinted < eta0 {
        10.0 * hinted
    } else {
        eta0
    }
}

/// Whether [`RiccatiSearch::rest_until`] stops after a tightening: a candidate was `taken`
/// (accepted by the caller) or `works`, or, going `up`, no candidate is `clean` (meets the
/// margin) any more, so larger tightenings only lose it further.
fn search_stops(taken: bool, works: bool, up: bool, clean: bool) -> bool {
    taken || works || (up && !clean)
}

/// The tightenings [`RiccatiSearch::rest_until`] tries after $\eta_0$, in order: up to
/// [`ETA_UP_TRIES`] tenfold larger ones when `up`, else up to [`ETA_TRIES`]$- 1$ tenfold smaller
/// ones; the schedule ends before the first that reaches `cap`.
fn tightening_schedule(eta0: f64, up: bool, cap: f64) -> Vec<f64> {
    let tries = if up { ETA_UP_TRIES } else { ETA_TRIES - 1 };
    std::iter::successors(Some(eta0), |e| Some(if up { e * 10.0 } else { e / 10.0 }))
        .skip(1)
        .take(tries)
        .take_while(|e| *e < cap)
        .collect()
}

/// Best first: the working candidates ([`RiccatiCandidate::works`]) by increasing $\|P\|_F$,
/// then the others by decreasing $\lambda_{\min}$ of the unit-diagonal $P$.
fn sort_best_first(cands: &mut [RiccatiCandidate]) {
    let rank = |c: &RiccatiCandidate| c.p_unit_min_eig;
    cands.sort_by(|x, y| {
        y.works().cmp(&x.works()).then_with(|| {
            if x.works() {
                x.p.norm().total_cmp(&y.p.norm())
            } else {
                rank(y).total_cmp(&rank(x))
            }
        })
    });
}

/// $\hat R \succ 0$ relative to its own scale, in a way that does not depend on the units of the
/// inputs: a positive diagonal, and $\lambda_{\min}(V\hat RV) >$ [`RANK_RTOL`]$\cdot m$ for the
/// Jacobi scaling $V = \operatorname{diag}(\hat R_{ii}^{-1/2})$ (unit diagonal).
fn r_hat_definite(rh: &DMatrix<f64>) -> bool {
    let m = rh.nrows();
    let diag: Vec<f64> = (0..m).map(|i| rh[(i, i)]).collect();
    // `> 0` is false for a NaN too.
    if !diag.iter().all(|v| *v > 0.0) {
        return false;
    }
    let unit = DMatrix::from_fn(m, m, |i, j| rh[(i, j)] / (diag[i] * diag[j]).sqrt());
    let r_min = lambda_min(&unit);
    !r_min.is_nan() && r_min > scaled(RANK_RTOL, 1.0, m)
}

/// An invariant subspace of the Hamiltonian matrix (or pencil) for the stable or the
/// anti-stable eigenvalues: its orthonormal basis $[U_1; U_2]$ and, from the Hamiltonian
/// matrix's ordered Schur form, $T_{11}$ with $H[U_1; U_2] = [U_1; U_2]T_{11}$ (for the first
/// Newton step, [`SimilarClosedLoop`]).
pub(super) struct Subspace {
    basis: DMatrix<f64>,
    t11: Option<DMatrix<f64>>,
}

/// State-space and supply data in the form the KYP matrix uses.
#[derive(Debug, Clone)]
struct Data {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    qh: DMatrix<f64>,
    sh: DMatrix<f64>,
    rh: DMatrix<f64>,
}

impl Data {
    /// The data in the coordinates $x = T\tilde x$, $u = V\tilde u$, $D = [T; V]$ (diagonals).
    fn scaled(&self, d: &[f64]) -> Data {
        let n = self.a.nrows();
        let (t, v) = d.split_at(n);
        Data {
            a: DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * t[j] / t[i]),
            b: DMatrix::from_fn(n, v.len(), |i, j| self.b[(i, j)] * v[j] / t[i]),
            qh: DMatrix::from_fn(n, n, |i, j| self.qh[(i, j)] * t[i] * t[j]),
            sh: DMatrix::from_fn(n, v.len(), |i, j| self.sh[(i, j)] * t[i] * v[j]),
            rh: DMatrix::from_fn(v.len(), v.len(), |i, j| self.rh[(i, j)] * v[i] * v[j]),
        }
    }
}

/// The stabilizing candidate at one tightening and, unless it works or is taken by `accept`,
/// the anti-stabilizing one (`[]` without a clean split); whether one was taken.
fn solve_tightened(
    sys: &StateSpace,
    supply: &SupplyRate,
    bal: &Data,
    d: &[f64],
    eta: f64,
    accept: &mut dyn FnMut(&RiccatiCandidate) -> bool,
) -> Result<(Vec<RiccatiCandidate>, bool), KypError> {
    // The Hamiltonian matrix when R̂ − ηI is well conditioned (about half the cost of the QZ);
    // the pencil when it is not, or when the matrix gives no clean split.
    if let Some(h) = hamiltonian::hamiltonian(bal, eta) {
        let scale = max_abs(&h).max(f64::MIN_POSITIVE);
        let schur = hamiltonian::schur(h)?;
        if !schur.has_axis_eigenvalue(scale) {
            let out = candidates(sys, supply, bal, d, eta, accept, |stab| {
                schur.ordered_basis(stab)
            })?;
            if !out.0.is_empty() {
                return Ok(out);
            }
        }
    }
    let (hc, ec) = compressed_pencil(bal, eta);
    let scale = max_abs(&hc).max(max_abs(&ec)).max(f64::MIN_POSITIVE);
    let qz = qz(hc, ec)?;
    if qz.has_axis_eigenvalue(scale) {
        return Ok((Vec::new(), false));
    }
    candidates(sys, supply, bal, d, eta, accept, |stab| {
        Ok(qz
            .ordered_basis(stab)?
            .map(|basis| Subspace { basis, t11: None }))
    })
}

/// The stabilizing candidate from the invariant subspaces `basis(stable)` and, unless it works
/// or `accept` takes it, the anti-stabilizing one, each refined by Newton steps and handed to
/// `accept` as soon as it is computed; whether one was taken.
fn candidates(
    sys: &StateSpace,
    supply: &SupplyRate,
    bal: &Data,
    d: &[f64],
    eta: f64,
    accept: &mut dyn FnMut(&RiccatiCandidate) -> bool,
    basis: impl Fn(bool) -> Result<Option<Subspace>, KypError>,
) -> Result<(Vec<RiccatiCandidate>, bool), KypError> {
    let mut out = Vec::new();
    for stabilizing in [true, false] {
        let Some(sub) = basis(stabilizing)? else {
            continue;
        };
        let Some(pt) = graph_solution(&sub.basis) else {
            continue;
        };
        let similar = sub
            .t11
            .and_then(|t11| SimilarClosedLoop::new(&sub.basis, t11));
        let (pt, residual) = refine(bal, eta, pt, similar)?;
        let cand = evaluate(sys, supply, d, pt, eta, stabilizing, residual);
        let taken = accept(&cand);
        let done = cand.works();
        out.push(cand);
        if taken {
            return Ok((out, true));
        }
        // P₊ ⪰ P₋ and is usually far worse conditioned: only wanted when P₋ fails.
        if done {
            break;
        }
    }
    Ok((out, false))
}

/// Back to the original coordinates ($P = T^{-1}\tilde PT^{-1}$) and the diagnostics.
fn evaluate(
    sys: &StateSpace,
    supply: &SupplyRate,
    d: &[f64],
    pt: DMatrix<f64>,
    eta: f64,
    stabilizing: bool,
    residual: f64,
) -> RiccatiCandidate {
    let n = pt.nrows();
    let p = DMatrix::from_fn(n, n, |i, j| pt[(i, j)] / (d[i] * d[j]));
    let p = symmetrize(&p);
    let m = super::kyp_matrix(sys, supply, &p);
    let dm = DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * d[i] * d[j]);
    let unit = DMatrix::from_fn(n, n, |i, j| {
        p[(i, j)] / (p[(i, i)] * p[(j, j)]).abs().sqrt()
    });
    let p_unit_min_eig = if (0..n).all(|i| p[(i, i)] > 0.0) {
        lambda_min(&unit)
    } else {
        f64::NEG_INFINITY
    };
    RiccatiCandidate {
        p_unit_min_eig,
        balanced_lmi_max_eig: lambda_max(&dm),
        lmi: m,
        p,
        eta,
        stabilizing,
        residual,
        scaling: d.to_vec(),
    }
}

#[cfg(test)]
#[path = "riccati_tests.rs"]
mod tests;
