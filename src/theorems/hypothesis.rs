//! The hypotheses of Section IV's results, typed: which hypothesis, for which subsystem, and the
//! measured quantity that decided it.
//!
//! A result lists every hypothesis it checked as a [`CheckedHypothesis`] (the hypothesis, its
//! verdict, and whether it was decided for all $t$) and the failing ones as a list of
//! [`Hypothesis`]; its conclusion exists exactly when that list is empty.

use std::fmt;

use serde::Serialize;

/// A hypothesis of Lemma 1, Lemma 2, Theorem 1 or Theorem 2, with the numbers behind its
/// verdict.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "hypothesis", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Hypothesis {
    /// $Q_i \prec 0$ (Lemma 1, Theorem 1): holds when $\lambda_{\max}(Q_i) < -$`tolerance`.
    QNegativeDefinite {
        /// The subsystem $i$.
        subsystem: usize,
        /// $\lambda_{\max}(Q_i)$.
        lambda_max_q: f64,
        /// The rounding tolerance on the sign, scaled by $Q_i$.
        tolerance: f64,
    },
    /// $Q_i \preceq 0$ (Lemma 2, Theorem 2): holds when $\lambda_{\max}(Q_i) \le$ `tolerance`.
    QNegativeSemidefinite {
        /// The subsystem $i$.
        subsystem: usize,
        /// $\lambda_{\max}(Q_i)$.
        lambda_max_q: f64,
        /// The rounding tolerance on the sign, scaled by $Q_i$.
        tolerance: f64,
    },
    /// $\Phi_{y,i}^\top S_i = S_i\Phi_{u,i}$ for all $t$ (`def:pseudo_commutativity`).
    PseudoCommute {
        /// The subsystem $i$.
        subsystem: usize,
        /// The worst residual $\|\Phi_{y,i}^\top S_i - S_i\Phi_{u,i}\|$ found.
        residual: f64,
        /// Its tolerance there.
        tolerance: f64,
        /// Where the worst residual is attained.
        worst_time: f64,
    },
    /// $\bar\sigma_{y,i} > 0$ (Lemma 1 divides by it).
    OutputScheduleNonzero {
        /// The subsystem $i$.
        subsystem: usize,
        /// The certified $\bar\sigma_{y,i}$.
        sigma_bar_y: f64,
    },
    /// The output schedules are active (some $\Phi_{y,i}(t) \ne 0$ at every $t$), or
    /// $\varepsilon_{\min} = 0$ (Lemma 2).
    OutputSchedulesActive {
        /// A time at which every $\Phi_{y,i}$ vanishes, if one was found.
        inactive_at: Option<f64>,
        /// $\varepsilon_{\min}$.
        epsilon_min: f64,
    },
    /// A common $S_i = S$ (Theorem 2): holds when $\max_i\max|S_i - S_0| \le$ `tolerance`.
    CommonS {
        /// $\max_i \max|S_i - S_0|$.
        max_deviation: f64,
        /// The rounding tolerance, scaled by $\|S_0\|_2$.
        tolerance: f64,
    },
}

impl Hypothesis {
    /// The short name, e.g. `"Q_i negative definite"`.
    pub fn name(&self) -> &'static str {
        match self {
            Hypothesis::QNegativeDefinite { .. } => "Q_i negative definite",
            Hypothesis::QNegativeSemidefinite { .. } => "Q_i negative semidefinite",
            Hypothesis::PseudoCommute { .. } => "schedules pseudo-commute with S_i",
            Hypothesis::OutputScheduleNonzero { .. } => "output schedule not identically zero",
            Hypothesis::OutputSchedulesActive { .. } => "output schedules active",
            Hypothesis::CommonS { .. } => "common S_i = S",
        }
    }

    /// The subsystem it concerns, when it concerns one.
    pub fn subsystem(&self) -> Option<usize> {
        match self {
            Hypothesis::QNegativeDefinite { subsystem, .. }
            | Hypothesis::QNegativeSemidefinite { subsystem, .. }
            | Hypothesis::PseudoCommute { subsystem, .. }
            | Hypothesis::OutputScheduleNonzero { subsystem, .. } => Some(*subsystem),
            Hypothesis::OutputSchedulesActive { .. } | Hypothesis::CommonS { .. } => None,
        }
    }

    /// The numbers behind the verdict, in words.
    pub fn detail(&self) -> String {
        match self {
            Hypothesis::QNegativeDefinite {
                subsystem,
                lambda_max_q,
                ..
            }
            | Hypothesis::QNegativeSemidefinite {
                subsystem,
                lambda_max_q,
                ..
            } => format!("λ_max(Q_{subsystem}) = {lambda_max_q:e}"),
            Hypothesis::PseudoCommute {
                residual,
                tolerance,
                worst_time,
                ..
            } => {
                format!("worst residual {residual:e} (tolerance {tolerance:e}) at t = {worst_time}")
            }
            Hypothesis::OutputScheduleNonzero { sigma_bar_y, .. } => {
                format!("σ̄_y = {sigma_bar_y:e}")
            }
            Hypothesis::OutputSchedulesActive {
                inactive_at,
                epsilon_min,
            } => match inactive_at {
                Some(t) => format!("every Φ_y,i is zero at t = {t} (ε_min = {epsilon_min:e})"),
                None => "active".into(),
            },
            Hypothesis::CommonS {
                max_deviation,
                tolerance,
            } => format!("max |S_i - S_0| = {max_deviation:e} (tolerance {tolerance:e})"),
        }
    }
}

/// `"<name> (subsystem i)"`, or the name alone for a hypothesis on all subsystems.
impl fmt::Display for Hypothesis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.subsystem() {
            Some(i) => write!(f, "{} (subsystem {i})", self.name()),
            None => f.write_str(self.name()),
        }
    }
}

/// One hypothesis of a result, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckedHypothesis {
    /// Which hypothesis, with its measured values.
    pub hypothesis: Hypothesis,
    /// Verdict.
    pub holds: bool,
    /// Decided for all $t$ (not only on an evaluation grid).
    pub exact: bool,
}

/// The failing hypotheses of `checked`, in order.
pub(crate) fn failed(checked: &[CheckedHypothesis]) -> Vec<Hypothesis> {
    checked
        .iter()
        .filter(|h| !h.holds)
        .map(|h| h.hypothesis.clone())
        .collect()
}
