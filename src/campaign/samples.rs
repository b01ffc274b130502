//! The other side of each ratio: the truth of a frozen case (a certified index bracket of the
//! frozen LTI system), the exact checker's bisection on a time-varying case, and the ratio
//! samples with the findings they raise (module doc of [`crate::campaign`]).

use nalgebra::DMatrix;

use super::instances::{Family, Part};
use super::{Finding, Side, BISECTION_EXPANSIONS, BISECTION_STEPS, DEGENERATE_ATOL};
use super::{VIOLATION_ATOL, VIOLATION_RTOL};
use crate::checker::{LtiSubsystem, ScheduledLti};
use crate::kyp::indices::{index, IndexAnswer, IndexBracket, IndexKind};
use crate::kyp::KypSettings;
use crate::linalg::block_diag;
use crate::lti::StateSpace;

/// The truth of a frozen case: a certified index bracket, or why there is none.
pub(super) type BracketResult = Result<IndexBracket, String>;

/// One ratio of a case, or why there is none.
#[derive(Debug, Clone)]
pub(super) enum Sample {
    Ratio(f64),
    Degenerate,
    SignGap,
    Failure(String),
}

/// The LTI system of frozen (constant) schedules.
pub(super) fn frozen_system(parts: &[Part]) -> Result<StateSpace, String> {
    let nu = parts[0].sys.n_u();
    let ny = parts[0].sys.n_y();
    let a: Vec<&DMatrix<f64>> = parts.iter().map(|p| p.sys.a()).collect();
    let a = block_diag(&a);
    let n = a.nrows();
    let mut b = DMatrix::zeros(n, nu);
    let mut c = DMatrix::zeros(ny, n);
    let mut d = DMatrix::zeros(ny, nu);
    let mut off = 0;
    for p in parts {
        let (pu, py) = (&p.u.values()[0], &p.y.values()[0]);
        let ni = p.sys.n_x();
        b.view_mut((off, 0), (ni, nu)).copy_from(&(p.sys.b() * pu));
        c.view_mut((0, off), (ny, ni)).copy_from(&(py * p.sys.c()));
        d += py * p.sys.d() * pu;
        off += ni;
    }
    StateSpace::new(a, b, c, d).map_err(|e| e.to_string())
}

/// Ratio sample of a quantity to maximise (certified ≤ truth) against a bracket.
pub(super) fn max_sample(
    case: usize,
    name: &str,
    certified: f64,
    br: &BracketResult,
    findings: &mut Vec<Finding>,
) -> Sample {
    match br {
        Err(e) => Sample::Failure(e.clone()),
        Ok(b) => {
            if certified > b.upper * (1.0 + VIOLATION_RTOL) + VIOLATION_ATOL {
                findings.push(Finding {
                    case,
                    metric: name.to_string(),
                    certified,
                    detail: format!(
                        "truth in [{:e}, {:e}] (certified side {:e})",
                        b.lower, b.upper, b.value
                    ),
                });
            }
            if b.value.abs() <= DEGENERATE_ATOL {
                Sample::Degenerate
            } else {
                Sample::Ratio(certified / b.value)
            }
        }
    }
}

/// Ratio sample of a quantity to minimise (certified ≥ truth); signed values give the
/// conservatism factor of the module doc.
pub(super) fn min_sample(
    case: usize,
    name: &str,
    certified: f64,
    br: &BracketResult,
    findings: &mut Vec<Finding>,
) -> Sample {
    match br {
        Err(e) => Sample::Failure(e.clone()),
        Ok(b) => {
            if certified < b.lower - VIOLATION_RTOL * b.lower.abs() - VIOLATION_ATOL {
                findings.push(Finding {
                    case,
                    metric: name.to_string(),
                    certified,
                    detail: format!(
                        "truth in [{:e}, {:e}] (certified side {:e})",
                        b.lower, b.upper, b.value
                    ),
                });
            }
            signed_min_ratio(certified, b.value)
        }
    }
}

pub(super) fn signed_min_ratio(certified: f64, best: f64) -> Sample {
    if best.abs() <= DEGENERATE_ATOL {
        Sample::Degenerate
    } else if best > 0.0 {
        Sample::Ratio(certified / best)
    } else if certified < 0.0 {
        Sample::Ratio(best / certified)
    } else {
        Sample::SignGap
    }
}

/// The bracket of an index whose certified side is proved exactly; anything else is recorded
/// as an uncertified evaluation.
pub(super) fn idx(
    sys: &StateSpace,
    kind: IndexKind,
    settings: &KypSettings,
) -> Result<IndexBracket, String> {
    match index(sys, &kind, settings).map_err(|e| e.to_string())? {
        IndexAnswer::Certified(b) => Ok(b),
        IndexAnswer::Within(b) => Err(format!(
            "the {} index is provable only within η = {:e} (not certified)",
            kind.name(),
            b.certificate.eta
        )),
        IndexAnswer::NoFiniteIndex(r) => Err(r.to_string()),
    }
}

/// Bisection with the exact checker: the extreme θ for which `passes(θ)` holds, starting from
/// `start` (which must pass) and moving up (`maximize`) or down. `Ok(None)`: `start` fails.
/// `Ok(Some(±∞))`: no failing end found within [`BISECTION_EXPANSIONS`] doublings.
pub(super) fn bisect(
    start: f64,
    maximize: bool,
    passes: impl Fn(f64) -> Result<bool, String>,
) -> Result<Option<f64>, String> {
    if !passes(start)? {
        return Ok(None);
    }
    let dir = if maximize { 1.0 } else { -1.0 };
    let unit = start.abs().max(1.0);
    let mut good = start;
    let mut bad = None;
    let mut step = unit;
    for _ in 0..BISECTION_EXPANSIONS {
        let trial = start + dir * step;
        if passes(trial)? {
            good = trial;
            step *= 2.0;
        } else {
            bad = Some(trial);
            break;
        }
    }
    let Some(mut bad) = bad else {
        return Ok(Some(dir * f64::INFINITY));
    };
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (good + bad);
        if passes(mid)? {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Ok(Some(good))
}

pub(super) fn checker_plant(parts: &[Part]) -> Result<ScheduledLti, String> {
    ScheduledLti::new(
        parts
            .iter()
            .map(|p| LtiSubsystem {
                system: p.sys.clone(),
                storage: p.p.clone(),
            })
            .collect(),
        parts.iter().map(|p| p.u.clone()).collect(),
        parts.iter().map(|p| p.y.clone()).collect(),
    )
    .map_err(|e| e.to_string())
}

/// One ratio sample: metric name, description, expected side, sample.
pub(super) type Labelled = (String, &'static str, Side, Sample);

/// Names the metrics of one case (`<phase>/<family>/<quantity>`) and collects their samples.
pub(super) struct Samples {
    case: usize,
    prefix: String,
    pub(super) samples: Vec<Labelled>,
}

impl Samples {
    pub(super) fn new(case: usize, frozen: bool, family: Family) -> Self {
        let phase = if frozen { "frozen" } else { "time_varying" };
        Samples {
            case,
            prefix: format!("{phase}/{}", family.name()),
            samples: Vec::new(),
        }
    }

    fn key(&self, q: &str) -> String {
        format!("{}/{q}", self.prefix)
    }

    fn push(&mut self, q: &str, desc: &'static str, side: Side, s: Sample) {
        self.samples.push((self.key(q), desc, side, s));
    }

    /// A quantity to maximise against a truth bracket.
    pub(super) fn max(
        &mut self,
        q: &str,
        desc: &'static str,
        v: f64,
        br: &BracketResult,
        f: &mut Vec<Finding>,
    ) {
        let s = max_sample(self.case, &self.key(q), v, br, f);
        self.push(q, desc, Side::AtMostOne, s);
    }

    /// A quantity to minimise against a truth bracket.
    pub(super) fn min(
        &mut self,
        q: &str,
        desc: &'static str,
        v: f64,
        br: &BracketResult,
        f: &mut Vec<Finding>,
    ) {
        let s = min_sample(self.case, &self.key(q), v, br, f);
        self.push(q, desc, Side::AtLeastOne, s);
    }

    /// A theorem's value against the exact checker's bisection on the same quantity.
    pub(super) fn checked(
        &mut self,
        q: &str,
        desc: &'static str,
        side: Side,
        certified: f64,
        res: Result<Option<f64>, String>,
        findings: &mut Vec<Finding>,
    ) {
        let s = match res {
            Err(e) => Sample::Failure(e.clone()),
            Ok(None) => {
                findings.push(Finding {
                    case: self.case,
                    metric: self.key(q),
                    certified,
                    detail: "the exact checker rejects the theorem's own claim with its storage"
                        .into(),
                });
                Sample::Failure("the checker rejects the theorem's claim".into())
            }
            Ok(Some(b)) if !b.is_finite() => Sample::Degenerate,
            Ok(Some(b)) => match side {
                Side::AtMostOne if b.abs() <= DEGENERATE_ATOL => Sample::Degenerate,
                Side::AtMostOne => Sample::Ratio(certified / b),
                Side::AtLeastOne => signed_min_ratio(certified, b),
            },
        };
        self.push(q, desc, side, s);
    }
}
