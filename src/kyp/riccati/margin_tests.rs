//! The margin estimate ([`super::margin_estimate`]) against the definition, evaluated here
//! with dense complex solves in the original coordinates.

use nalgebra::{Complex, DMatrix};

use super::super::{Data, ETA_GRID_POINTS};
use super::MarginFrequencies;

const GRID: MarginFrequencies = MarginFrequencies::GridAndHints;
use super::margin_estimate;
use crate::generators::instances;
use crate::kyp::lmi;
use crate::linalg::CMatrix;
use crate::lti::StateSpace;
use crate::supply::SupplyRate;

fn cx(m: &DMatrix<f64>) -> CMatrix {
    m.map(|v| Complex::new(v, 0.0))
}

/// $\eta(\omega) = \lambda_{\min}(W^{-1/2}\tilde\Pi W^{-1/2})$ with $\tilde X = T^{-1}(j\omega I - A)^{-1}BV$,
/// $W = I + \tilde X^*\tilde X$, $\tilde\Pi = V\Pi(j\omega)V$, $\Pi = G^*QG + G^*S + S^\top G + R$,
/// by a dense LU solve and Hermitian eigen-decompositions.
fn eta_at(sys: &StateSpace, supply: &SupplyRate, d: &[f64], omega: f64) -> f64 {
    let (n, m) = (sys.n_x(), sys.n_u());
    let (t, v) = d.split_at(n);
    let k = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(-sys.a()[(i, j)], if i == j { omega } else { 0.0 })
    });
    let x = k.lu().solve(&cx(sys.b())).expect("ω not a pole");
    let g = cx(sys.c()) * &x + cx(sys.d());
    let (q, s, r) = (cx(supply.q()), cx(supply.s()), cx(supply.r()));
    let gs = g.adjoint() * &s;
    let pi = g.adjoint() * &q * &g + &gs + gs.adjoint() + r;
    let vm = DMatrix::from_fn(m, m, |i, j| {
        Complex::new(if i == j { v[i] } else { 0.0 }, 0.0)
    });
    let pi = &vm * pi * &vm;
    let xt = DMatrix::from_fn(n, m, |i, j| x[(i, j)] * v[j] / t[i]);
    let w = xt.adjoint() * &xt + CMatrix::identity(m, m);
    let we = w.symmetric_eigen();
    let half = DMatrix::from_fn(m, m, |i, j| {
        Complex::new(
            if i == j {
                1.0 / we.eigenvalues[i].sqrt()
            } else {
                0.0
            },
            0.0,
        )
    });
    let wih = &we.eigenvectors * half * we.eigenvectors.adjoint();
    let h = &wih * pi * &wih;
    let h = (&h + h.adjoint()) * Complex::new(0.5, 0.0);
    h.symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

fn data(sys: &StateSpace, supply: &SupplyRate, d: &[f64]) -> Data {
    let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    let orig = Data {
        a: sys.a().clone(),
        b: sys.b().clone(),
        qh,
        sh,
        rh,
    };
    orig.scaled(d)
}

/// Strictly dissipative instances (the L2 gain at twice the $\mathcal H_\infty$ norm, input
/// strict passivity of a built storage) with balancings $d$ over a decade each way.
fn cases() -> Vec<(StateSpace, SupplyRate, Vec<f64>)> {
    let mut out = Vec::new();
    for seed in 0..4u64 {
        let mut rng = instances::rng(5200 + seed);
        let (n, m) = (3 + seed as usize % 2, 1 + seed as usize % 2);
        let q = -instances::spd(&mut rng, m, 0.5);
        let s = instances::randn(&mut rng, m, m);
        let (sys, _, supply) = instances::dissipative(&mut rng, n, &q, &s, 0.3);
        let d: Vec<f64> = (0..n + m)
            .map(|i| [0.25, 1.0, 4.0, 0.125, 2.0][(i + seed as usize) % 5])
            .collect();
        out.push((sys.clone(), supply, d.clone()));
        let g = crate::kyp::hinf::hinf_norm(&sys).expect("stable").upper;
        let l2 = SupplyRate::l2_gain(m, m, 2.0 * g).expect("γ > 0");
        out.push((sys, l2, d));
    }
    out
}

/// $\mu = \min(\lambda_{\min}(\tilde R), \min_{\omega \in \text{grid}} \eta(\omega))$ (the definition on
/// the frequency grid, relative accuracy $10^{-9}$); it is positive on strictly dissipative
/// data, and no denser grid with golden-section refinement finds an $\eta$ below $\mu$ by more
/// than a twentieth of it (the grid resolves the minimum).
#[test]
fn margin_estimate_is_the_grid_minimum_of_the_definition() {
    for (sys, supply, d) in cases() {
        let dat = data(&sys, &supply, &d);
        let mu = margin_estimate(&sys, &supply, &dat, &d, &[], GRID).expect("no solver failure");
        let mut want = crate::linalg::lambda_min(&dat.rh);
        for w in crate::kyp::popov::frequency_grid(&sys, ETA_GRID_POINTS) {
            if w.is_finite() {
                want = want.min(eta_at(&sys, &supply, &d, w));
            }
        }
        assert!(
            (mu - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{mu:e} vs {want:e}"
        );
        assert!(mu > 0.0, "strictly dissipative, margin {mu:e}");
        let dense = dense_minimum(&sys, &supply, &d);
        assert!(
            dense >= mu - 0.05 * mu,
            "dense minimum {dense:e} below {mu:e}"
        );
    }
}

/// $\min_\omega \eta(\omega)$ on 2000 log-spaced points with golden-section refinement.
fn dense_minimum(sys: &StateSpace, supply: &SupplyRate, d: &[f64]) -> f64 {
    let f = |lw: f64| eta_at(sys, supply, d, 10f64.powf(lw));
    let pts: Vec<f64> = (0..2000).map(|k| -4.0 + 8.0 * k as f64 / 1999.0).collect();
    let (k, _) = pts
        .iter()
        .enumerate()
        .fold((0, f64::INFINITY), |(bk, bv), (k, &x)| {
            let v = f(x);
            if v < bv {
                (k, v)
            } else {
                (bk, bv)
            }
        });
    let (mut lo, mut hi) = (pts[k.saturating_sub(1)], pts[(k + 1).min(1999)]);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (x1, x2) = (hi - phi * (hi - lo), lo + phi * (hi - lo));
        if f(x1) < f(x2) {
            hi = x2
        } else {
            lo = x1
        }
    }
    f(0.5 * (lo + hi)).min(f(pts[k]))
}

/// With extra frequencies (the hints of an index's peak), the estimate is the minimum of the
/// grid estimate and the definition $\eta(\omega)$ at those frequencies (negative or infinite
/// hints are ignored): a hint can only lower it, and only to its own value.
#[test]
fn extra_frequencies_enter_the_minimum_exactly() {
    for (sys, supply, d) in cases() {
        let dat = data(&sys, &supply, &d);
        let grid_mu =
            margin_estimate(&sys, &supply, &dat, &d, &[], GRID).expect("no solver failure");
        let extra = [0.37, 1.9, 12.0];
        let mut want = grid_mu;
        for &w in &extra {
            want = want.min(eta_at(&sys, &supply, &d, w));
        }
        let ignored = [-1.0, f64::INFINITY, f64::NAN];
        let all: Vec<f64> = extra.iter().chain(&ignored).copied().collect();
        let mu = margin_estimate(&sys, &supply, &dat, &d, &all, GRID).expect("no solver failure");
        assert!(
            (mu - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{mu:e} vs {want:e} (grid {grid_mu:e})"
        );
    }
}

/// Without the grid ([`MarginFrequencies::HintsOnly`]) the estimate is
/// $\min(\lambda_{\min}(\tilde R), \min_{\omega \in \text{hints}} \eta(\omega))$, the definition at the
/// hints alone (so at least the estimate with the grid).
#[test]
fn hints_only_is_the_minimum_at_the_hints_and_infinity() {
    for (sys, supply, d) in cases() {
        let dat = data(&sys, &supply, &d);
        let extra = [0.37, 1.9, 12.0];
        let mut want = crate::linalg::lambda_min(&dat.rh);
        for &w in &extra {
            want = want.min(eta_at(&sys, &supply, &d, w));
        }
        let mu = margin_estimate(
            &sys,
            &supply,
            &dat,
            &d,
            &extra,
            MarginFrequencies::HintsOnly,
        )
        .expect("no solver failure");
        assert!(
            (mu - want).abs() <= 1e-9 * want.abs().max(1.0),
            "{mu:e} vs {want:e}"
        );
        let inf_only = margin_estimate(&sys, &supply, &dat, &d, &[], MarginFrequencies::HintsOnly)
            .expect("no solver failure");
        assert_eq!(
            inf_only.to_bits(),
            crate::linalg::lambda_min(&dat.rh).to_bits()
        );
    }
}

/// A Popov matrix that overflows is a numerical failure, not a margin: for $G = 4/(s + 1)$ and
/// the finite $Q = -10^{308}$, $R = 1$, $\Pi(j\omega) = -10^{308}|G|^2 + 1$ overflows to
/// $-\infty$ wherever $|G|^2 > 1.8$ (the grid's low frequencies), and the estimate reports it
/// instead of taking $-\infty$ (or a NaN) for the margin.
#[test]
fn an_overflowing_popov_matrix_is_an_error() {
    let sys = StateSpace::new(
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 4.0),
        DMatrix::from_element(1, 1, 0.0),
    )
    .unwrap();
    let supply = SupplyRate::new(
        DMatrix::from_element(1, 1, -1e308),
        DMatrix::zeros(1, 1),
        DMatrix::from_element(1, 1, 1.0),
    )
    .unwrap();
    let d = [1.0, 1.0];
    let dat = data(&sys, &supply, &d);
    let e = margin_estimate(&sys, &supply, &dat, &d, &[], GRID).unwrap_err();
    assert!(e.to_string().contains("no finite Popov eigenvalue"), "{e}");
}
