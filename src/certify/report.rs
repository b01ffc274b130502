//! The output of [`certify`](super::certify): typed, and serializable to the JSON contract of
//! `qsr-sched certify --json` (matrices as arrays of rows, failed hypotheses as their names).

use nalgebra::DMatrix;
use serde::ser::{SerializeMap, Serializer};
use serde::Serialize;

use super::Structure;
use crate::checker::CheckReport;
use crate::kyp::indices::{CertifiedSide, IndexBracket};
use crate::supply::SupplyRate;
use crate::theorems::{Hypothesis, Lemma1, Theorem1, Theorem2};

/// Everything `certify` found for a design.
#[derive(Debug, Clone, Serialize)]
pub struct CertifyReport {
    /// The certified bounds $\bar\sigma$, $\bar\nu$ of the schedules.
    pub bounds: Bounds,
    /// Lemma 1 for each subsystem.
    pub lemma1: Vec<Lemma1Summary>,
    /// Theorem 1 (Case 1: every $Q_i \prec 0$).
    pub theorem1: Theorem1Summary,
    /// Theorem 2 (Case 2: every $Q_i \preceq 0$, common $S$).
    pub theorem2: Theorem2Summary,
    /// The exact dissipation checker on the conclusions (with `CertifySettings::check`).
    pub check: ExactChecks,
    /// The supplies found from a [`Structure`], in subsystem order.
    pub found_supplies: Vec<FoundSupply>,
}

/// The schedule bounds (certified upper bounds on $\bar\sigma$, lower bounds on $\bar\nu$).
#[derive(Debug, Clone, Serialize)]
pub struct Bounds {
    /// $\bar\sigma_{y,i}$ per subsystem.
    pub sigma_bar_y: Vec<f64>,
    /// $\bar\sigma_{u,i}$ per subsystem.
    pub sigma_bar_u: Vec<f64>,
    /// $\bar\nu_{u,i}$ per subsystem.
    pub nu_bar_u: Vec<f64>,
    /// $\bar\sigma_\Psi$ (Lemma 2).
    pub sigma_bar_psi: f64,
    /// $\bar\sigma_u$ of Lemma 3 (over $\mathcal R_{>0}$).
    pub sigma_bar_u_sum: f64,
    /// $\bar\nu_u$ of Lemma 3 (over $\mathcal R_{<0}$).
    pub nu_bar_u_sum: f64,
    /// Every per-subsystem bound is exact (not only certified).
    pub exact: bool,
}

/// Lemma 1 for one subsystem.
#[derive(Debug, Clone, Serialize)]
pub struct Lemma1Summary {
    /// All hypotheses hold.
    pub applies: bool,
    /// The failing hypotheses.
    #[serde(serialize_with = "names")]
    pub failed: Vec<Hypothesis>,
    /// $\varepsilon_i$.
    pub epsilon: f64,
    /// $\delta_i$.
    pub delta: f64,
    /// $[\bar\sigma_{y,i}^2]$, when it applies.
    pub storage_weights: Option<Vec<f64>>,
    /// $(\bar Q_i, \bar S_i, \bar R_i)$, when it applies.
    #[serde(serialize_with = "supply_object")]
    pub conclusion: Option<SupplyRate>,
}

/// Theorem 1.
#[derive(Debug, Clone, Serialize)]
pub struct Theorem1Summary {
    /// All hypotheses hold.
    pub applies: bool,
    /// The failing hypotheses.
    #[serde(serialize_with = "names")]
    pub failed: Vec<Hypothesis>,
    /// $(Q, S, R)$ when it applies (serialized as the fields `Q`, `S`, `R`).
    #[serde(flatten, serialize_with = "supply_fields")]
    pub conclusion: Option<SupplyRate>,
    /// $w_i = N\bar\sigma_{y,i}^2$, when it applies.
    pub storage_weights: Option<Vec<f64>>,
    /// $\varepsilon_{\min}$.
    pub epsilon_min: f64,
    /// $\bar\delta$.
    pub delta_bar: f64,
    /// $\hat\delta$.
    pub delta_hat: f64,
    /// $\nu_{\bar S}$ (the sound reading).
    pub nu_s_bar: f64,
}

/// Theorem 2.
#[derive(Debug, Clone, Serialize)]
pub struct Theorem2Summary {
    /// All hypotheses hold.
    pub applies: bool,
    /// The failing hypotheses.
    #[serde(serialize_with = "names")]
    pub failed: Vec<Hypothesis>,
    /// $(-\varepsilon\mathbf 1, S, \delta\mathbf 1)$ when it applies (fields `Q`, `S`, `R`).
    #[serde(flatten, serialize_with = "supply_fields")]
    pub conclusion: Option<SupplyRate>,
    /// $w_i = 1$, when it applies.
    pub storage_weights: Option<Vec<f64>>,
    /// $\varepsilon = \varepsilon_{\min}/\bar\sigma_\Psi^2$ (Lemma 2).
    pub epsilon: f64,
    /// $\delta$ (Lemma 3).
    pub delta: f64,
}

/// The exact checks run, by theorem.
#[derive(Debug, Clone, Default, Serialize)]
pub struct ExactChecks {
    /// Theorem 1's conclusion, checked (when it applies and the check ran).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theorem1: Option<ExactCheck>,
    /// Theorem 2's conclusion, checked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub theorem2: Option<ExactCheck>,
}

/// The exact dissipation checker on one conclusion.
#[derive(Debug, Clone, Serialize)]
pub struct ExactCheck {
    /// $\min_k\lambda_{\min}(J_k)/\mathrm{scale}(J_k)$.
    pub lambda_min: f64,
    /// Every $J_k \succeq 0$ within tolerance.
    pub holds: bool,
    /// The $k$ of the minimum.
    pub worst_horizon: usize,
    /// The accepted slack at the worst $k$.
    pub tolerance: f64,
    /// A replayed counterexample when it does not hold.
    pub witness: Option<CheckWitness>,
}

/// A counterexample of the exact check.
#[derive(Debug, Clone, Serialize)]
pub struct CheckWitness {
    /// The horizon $k$ of the violation.
    pub horizon: usize,
    /// $J_k(z)$ from the exact form.
    pub exact_value: f64,
    /// $J_k$ by plain simulation.
    pub replay_value: f64,
    /// The replay is negative and agrees with the exact value.
    pub confirmed: bool,
}

/// A supply found from a [`Structure`].
#[derive(Debug, Clone, Serialize)]
pub struct FoundSupply {
    /// The subsystem.
    pub subsystem: usize,
    /// The structure.
    pub structure: Structure,
    /// The certified index.
    pub value: f64,
    /// The bracket's lower end.
    pub lower: f64,
    /// The bracket's upper end.
    pub upper: f64,
    /// Which end is certified.
    pub certified_side: CertifiedSide,
    /// The supply the certificate proves, exactly as checked: the one the theorems use.
    pub supply: SupplyRate,
}

impl FoundSupply {
    pub(crate) fn new(subsystem: usize, structure: Structure, b: &IndexBracket) -> Self {
        Self {
            subsystem,
            structure,
            value: b.value,
            lower: b.lower,
            upper: b.upper,
            certified_side: b.certified_side,
            supply: b.supply.clone(),
        }
    }
}

impl Lemma1Summary {
    pub(crate) fn new(l: &Lemma1) -> Self {
        Self {
            applies: l.applies,
            failed: l.failed.clone(),
            epsilon: l.epsilon,
            delta: l.delta,
            storage_weights: l.storage_weights.clone(),
            conclusion: l.conclusion.clone(),
        }
    }
}

impl Theorem1Summary {
    pub(crate) fn new(t: &Theorem1) -> Self {
        Self {
            applies: t.applies,
            failed: t.failed.clone(),
            conclusion: t.conclusion.clone(),
            storage_weights: t.storage_weights.clone(),
            epsilon_min: t.epsilon_min,
            delta_bar: t.delta_bar,
            delta_hat: t.delta_hat,
            nu_s_bar: t.nu_s_bar,
        }
    }
}

impl Theorem2Summary {
    pub(crate) fn new(t: &Theorem2) -> Self {
        Self {
            applies: t.applies,
            failed: t.failed.clone(),
            conclusion: t.conclusion.clone(),
            storage_weights: t.storage_weights.clone(),
            epsilon: t.lemma2.epsilon,
            delta: t.lemma3.delta,
        }
    }
}

impl ExactCheck {
    pub(crate) fn new(r: &CheckReport) -> Self {
        Self {
            lambda_min: r.min_relative,
            holds: r.holds,
            worst_horizon: r.worst_horizon,
            tolerance: r.tolerance,
            witness: r.witness.as_ref().map(|w| CheckWitness {
                horizon: w.horizon,
                exact_value: w.exact_value,
                replay_value: w.replay_value,
                confirmed: w.confirmed,
            }),
        }
    }
}

/// A matrix as an array of rows.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn names<S: Serializer>(h: &[Hypothesis], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(h.iter().map(ToString::to_string))
}

fn supply_object<S: Serializer>(c: &Option<SupplyRate>, s: S) -> Result<S::Ok, S::Error> {
    match c {
        Some(_) => supply_fields(c, s),
        None => s.serialize_none(),
    }
}

/// `Q`, `S`, `R` as arrays of rows (`null` each without a conclusion).
fn supply_fields<S: Serializer>(c: &Option<SupplyRate>, s: S) -> Result<S::Ok, S::Error> {
    let mut m = s.serialize_map(Some(3))?;
    m.serialize_entry("Q", &c.as_ref().map(|c| rows(c.q())))?;
    m.serialize_entry("S", &c.as_ref().map(|c| rows(c.s())))?;
    m.serialize_entry("R", &c.as_ref().map(|c| rows(c.r())))?;
    m.end()
}
