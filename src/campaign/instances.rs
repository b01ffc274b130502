//! The random instances of the campaign: the four families of the module table of
//! [`crate::campaign`], each subsystem dissipative by construction with a re-checked storage.

use nalgebra::DMatrix;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::generators::instances::{
    commuting_schedules, dissipative, grid, neg_def, randn, rank_matrix, spd,
};
use crate::kyp::check_certificate;
use crate::linalg::{lambda_max, lambda_min};
use crate::lti::StateSpace;
use crate::scheduling::SampledSchedule;
use crate::supply::SupplyRate;

/// Relative margin range of the constructed subsystem certificates (strictly inside).
const MARGIN_RANGE: (f64, f64) = (0.02, 0.3);

/// Number of subsystems $N$ of a case (inclusive range).
pub(super) const SUBSYSTEMS: (usize, usize) = (2, 6);

/// Largest total state dimension $n_x = \sum_i n_{x,i}$ of a case: subsystem $i$ has
/// $n_{x,i}$ uniform in $1..=\min($[`MAX_SUBSYSTEM_STATES`]$, $`MAX_STATES`$/N)$.
pub(super) const MAX_STATES: usize = 12;

/// Largest state dimension of one subsystem.
pub(super) const MAX_SUBSYSTEM_STATES: usize = 6;

/// Input and output dimensions $n_u$, $n_y$ (inclusive range; equal for the OSP and ISP
/// families).
pub(super) const SIGNALS: (usize, usize) = (1, 4);

/// Intervals of a time-varying case (inclusive range; frozen cases have one).
pub(super) const INTERVALS: (usize, usize) = (2, 4);

/// Probability that an entry of a base-case signal is zero (a switched-off subsystem).
const BASE_CASE_ZERO_PROBABILITY: f64 = 0.25;

/// The family of a case (module table of [`crate::campaign`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum Family {
    General,
    Osp,
    Isp,
    L2,
}

impl Family {
    pub(super) fn name(self) -> &'static str {
        match self {
            Family::General => "general",
            Family::Osp => "osp",
            Family::Isp => "isp",
            Family::L2 => "l2",
        }
    }
}

/// One subsystem of a case: the system, its storage $P_i$, its supply and schedules.
pub(super) struct Part {
    pub(super) sys: StateSpace,
    pub(super) p: DMatrix<f64>,
    pub(super) supply: SupplyRate,
    pub(super) u: SampledSchedule,
    pub(super) y: SampledSchedule,
}

/// One drawn case.
pub(super) struct Case {
    pub(super) family: Family,
    pub(super) base_case: bool,
    /// Per subsystem, the base-case scalar signal (one value per interval).
    pub(super) signals: Option<Vec<Vec<f64>>>,
    /// $\varepsilon_i$, $\delta_i$ or $\gamma_i$ of the special family.
    pub(super) params: Vec<f64>,
    pub(super) parts: Vec<Part>,
}

fn uniform(g: &mut ChaCha8Rng, r: (f64, f64)) -> f64 {
    g.gen_range(r.0..r.1)
}

/// A square subsystem with $PB = \tfrac12C^\top$ and $PA + A^\top P = -2X$, and $D$ as given: the
/// common skeleton of the OSP and ISP constructions.
fn passive_skeleton(
    g: &mut ChaCha8Rng,
    nx: usize,
    n: usize,
) -> (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
) {
    // P diagonal with power-of-two entries: P⁻¹ and every product with P are exact, so
    // PA + AᵀP = −2X and PB = ½Cᵀ hold exactly for the floats (the singular case D = 0, R = 0
    // of OSP needs PB = Ŝ exactly to be provable).
    let p = DMatrix::from_diagonal(&nalgebra::DVector::from_fn(nx, |_, _| {
        2f64.powi(g.gen_range(-2..=2))
    }));
    let pinv = DMatrix::from_diagonal(&p.diagonal().map(|v| 1.0 / v));
    let mut c = randn(g, n, nx);
    // A non-zero C keeps G ≠ 0, so the indices are finite.
    c[(0, 0)] += 1.0;
    let shift = 0.3 + g.gen_range(0.0..1.0);
    let x = spd(g, nx, shift);
    let k = randn(g, nx, nx);
    let k = &k - k.transpose();
    let a = &pinv * (-&x + k);
    let b = &pinv * (c.transpose() * 0.5);
    (p, a, b, c, x)
}

/// OSP by construction: $D = 0$, KYP block $-2X + \varepsilon C^\top C \preceq 0$ for
/// $\varepsilon\le 2/\lambda_{\max}(CX^{-1}C^\top)$, taken with a margin.
fn osp_subsystem(
    g: &mut ChaCha8Rng,
    nx: usize,
    n: usize,
) -> Result<(StateSpace, DMatrix<f64>, SupplyRate, f64), String> {
    let (p, a, b, c, x) = passive_skeleton(g, nx, n);
    let xinv = x.clone().try_inverse().ok_or("X singular")?;
    let m = uniform(g, MARGIN_RANGE);
    let eps = (1.0 - m) * 2.0 / lambda_max(&(&c * xinv * c.transpose()));
    let sys = StateSpace::new(a, b, c, DMatrix::zeros(n, n)).map_err(|e| e.to_string())?;
    let supply = SupplyRate::osp(n, eps).map_err(|e| e.to_string())?;
    Ok((sys, p, supply, eps))
}

/// ISP by construction: $D + D^\top \succ 0$, KYP block $\delta I - \tfrac12(D + D^\top)\preceq0$.
fn isp_subsystem(
    g: &mut ChaCha8Rng,
    nx: usize,
    n: usize,
) -> Result<(StateSpace, DMatrix<f64>, SupplyRate, f64), String> {
    let (p, a, b, c, _) = passive_skeleton(g, nx, n);
    let l = randn(g, n, n);
    let sk = randn(g, n, n);
    let alpha = g.gen_range(0.1..1.0);
    let d =
        &l * l.transpose() * 0.5 + DMatrix::identity(n, n) * alpha + (&sk - sk.transpose()) * 0.5;
    let m = uniform(g, MARGIN_RANGE);
    let delta = (1.0 - m) * lambda_min(&((&d + d.transpose()) * 0.5));
    let sys = StateSpace::new(a, b, c, d).map_err(|e| e.to_string())?;
    let supply = SupplyRate::isp(n, delta).map_err(|e| e.to_string())?;
    Ok((sys, p, supply, delta))
}

/// Base-case signals: one scalar per subsystem and interval, some switched off, never all zero
/// at once (so the schedules are active).
fn base_signals(g: &mut ChaCha8Rng, n: usize, k: usize) -> Vec<Vec<f64>> {
    let mut s: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..k)
                .map(|_| {
                    if g.gen_bool(BASE_CASE_ZERO_PROBABILITY) {
                        0.0
                    } else {
                        let v = g.gen_range(0.2..1.5);
                        if g.gen_bool(0.5) {
                            v
                        } else {
                            -v
                        }
                    }
                })
                .collect()
        })
        .collect();
    for t in 0..k {
        if s.iter().all(|x| x[t] == 0.0) {
            let i = g.gen_range(0..n);
            s[i][t] = g.gen_range(0.2..1.5);
        }
    }
    s
}

pub(super) fn draw_case(g: &mut ChaCha8Rng, frozen: bool) -> Result<Case, String> {
    let family = match g.gen_range(0..4) {
        0 => Family::General,
        1 => Family::Osp,
        2 => Family::Isp,
        _ => Family::L2,
    };
    let n = g.gen_range(SUBSYSTEMS.0..=SUBSYSTEMS.1);
    let k = if frozen {
        1
    } else {
        g.gen_range(INTERVALS.0..=INTERVALS.1)
    };
    let t = grid(g, k);
    let signals = SIGNALS.0..=SIGNALS.1;
    let (nu, ny) = match family {
        Family::General | Family::L2 => (g.gen_range(signals.clone()), g.gen_range(signals)),
        _ => {
            let m = g.gen_range(signals);
            (m, m)
        }
    };
    let nx_max = (MAX_STATES / n).clamp(1, MAX_SUBSYSTEM_STATES);
    let base_case = family != Family::General && g.gen_bool(0.5);
    let signals = base_case.then(|| base_signals(g, n, k));
    let mut parts = Vec::with_capacity(n);
    let mut params = Vec::with_capacity(n);
    let s_common = match family {
        Family::General => {
            let rank = g.gen_range(0..=nu.min(ny));
            rank_matrix(g, ny, nu, rank)
        }
        Family::Osp | Family::Isp => DMatrix::identity(nu, nu) * 0.5,
        Family::L2 => DMatrix::zeros(ny, nu),
    };
    for i in 0..n {
        let nx = g.gen_range(1..=nx_max);
        let (sys, p, supply) = draw_subsystem(g, family, nx, (nu, ny), &s_common, &mut params)?;
        let cert = check_certificate(&sys, &supply, &p).map_err(|e| e.to_string())?;
        if !cert.accepted {
            return Err(format!(
                "constructed subsystem {i} ({}) failed its certificate check: λ_max(M(P)) = {:e}",
                family.name(),
                cert.lmi_max_eig
            ));
        }
        let (u, y) = match &signals {
            Some(s) => (
                SampledSchedule::scalar(t.clone(), &s[i], nu).map_err(|e| e.to_string())?,
                SampledSchedule::scalar(t.clone(), &s[i], ny).map_err(|e| e.to_string())?,
            ),
            None => commuting_schedules(g, &s_common, &t),
        };
        parts.push(Part {
            sys,
            p,
            supply,
            u,
            y,
        });
    }
    Ok(Case {
        family,
        base_case,
        signals,
        params,
        parts,
    })
}

/// One subsystem of `family`, dissipative by construction with the storage returned; the
/// special families push their parameter ($\varepsilon_i$, $\delta_i$, $\gamma_i$) to `params`.
fn draw_subsystem(
    g: &mut ChaCha8Rng,
    family: Family,
    nx: usize,
    (nu, ny): (usize, usize),
    s_common: &DMatrix<f64>,
    params: &mut Vec<f64>,
) -> Result<(StateSpace, DMatrix<f64>, SupplyRate), String> {
    Ok(match family {
        Family::General => {
            let q = neg_def(g, ny);
            let m = uniform(g, MARGIN_RANGE);
            dissipative(g, nx, &q, s_common, m)
        }
        Family::Osp => {
            let (s, p, sup, e) = osp_subsystem(g, nx, nu)?;
            params.push(e);
            (s, p, sup)
        }
        Family::Isp => {
            let (s, p, sup, d) = isp_subsystem(g, nx, nu)?;
            params.push(d);
            (s, p, sup)
        }
        Family::L2 => {
            let m = uniform(g, MARGIN_RANGE);
            let (s, p, sup) = dissipative(g, nx, &-DMatrix::<f64>::identity(ny, ny), s_common, m);
            // Raising R to γ²I with γ² = λ_max(R) keeps the same storage valid.
            let g2 = lambda_max(sup.r()).max(m);
            params.push(g2.sqrt());
            (
                s,
                p,
                SupplyRate::l2_gain(nu, ny, g2.sqrt()).map_err(|e| e.to_string())?,
            )
        }
    })
}
