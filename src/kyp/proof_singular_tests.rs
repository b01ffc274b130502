//! The singular case $D = 0$, $R = 0$ ([`super::super::singular_case`]) on colocated passive
//! systems ($C = B^\top$, $S = \tfrac12 I$, so $\hat S = \tfrac12 B$ and $B^\top C^\top S$ is
//! exactly symmetric) whose storages $P = \tfrac12 I + NZN^\top$ ($N$ an orthonormal basis of
//! $\ker B^\top$) satisfy $PB = \hat S$ in real arithmetic but not as rounded floats.

use nalgebra::DMatrix;

use super::super::*;
use crate::generators::instances;

/// $x^\top y$ in twice the working precision (TwoProd by `mul_add`, Knuth's TwoSum): the
/// residual $T = \hat S - \tilde PB$ is of the order of the rounding of $\tilde PB$.
fn dot2(x: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut s, mut c) = (0.0_f64, 0.0_f64);
    for (a, b) in x {
        let p = a * b;
        let e = a.mul_add(b, -p);
        let t = s + p;
        let bb = t - s;
        c += (s - (t - bb)) + (p - bb) + e;
        s = t;
    }
    s + c
}

struct Case {
    sys: StateSpace,
    supply: SupplyRate,
    p: DMatrix<f64>,
    /// Orthonormal basis of $\ker B^\top$.
    null: DMatrix<f64>,
}

fn case(seed: u64) -> Case {
    let (n, m) = (5, 2);
    let mut rng = instances::rng(7100 + seed);
    let b = instances::randn(&mut rng, n, m);
    let svd = b.clone().svd(true, false);
    let mut u = svd.u.expect("U requested");
    // Complete U to an orthonormal basis (QR of [U | random]).
    let full = DMatrix::from_fn(n, n, |i, j| if j < m { u[(i, j)] } else { 0.0 })
        + DMatrix::from_fn(n, n, |_, j| if j < m { 0.0 } else { 1.0 })
            .component_mul(&instances::randn(&mut rng, n, n));
    u = full.qr().q();
    let null = u.columns(m, n - m).into_owned();
    let z = instances::spd(&mut rng, n - m, 0.2);
    let p = DMatrix::identity(n, n) * 0.5 + &null * z * null.transpose();
    let p = crate::linalg::symmetrize(&p);
    let x = instances::spd(&mut rng, n, 0.5);
    let k = instances::randn(&mut rng, n, n);
    let a = p
        .clone()
        .lu()
        .solve(&(-x + &k - k.transpose()))
        .expect("P ≻ 0");
    let sys = StateSpace::new(a, b.clone(), b.transpose(), DMatrix::zeros(m, m)).expect("valid");
    let supply = SupplyRate::passive(m).expect("m > 0");
    Case {
        sys,
        supply,
        p,
        null,
    }
}

/// The least-norm symmetric $\Delta$ with $\Delta B = T$, $T = \hat S - \tilde PB$ in twice the
/// working precision, and the norm bound of the module statement
/// $\|T\|_2(2/\sigma_{\min} + \sigma_{\max}/\sigma_{\min}^2)$.
fn correction(c: &Case) -> (DMatrix<f64>, f64) {
    let b = c.sys.b();
    let (n, m) = (b.nrows(), b.ncols());
    let t = DMatrix::from_fn(n, m, |i, j| {
        let prods = (0..n).map(|k| (-c.p[(i, k)], b[(k, j)]));
        dot2(prods.chain(std::iter::once((0.5, b[(i, j)]))))
    });
    let pinv = (b.transpose() * b).try_inverse().expect("full rank") * b.transpose();
    let tb = &t * &pinv;
    let delta = &tb + tb.transpose() - pinv.transpose() * (b.transpose() * &t) * &pinv;
    let sv = b.singular_values();
    let (smax, smin) = (sv.max(), sv.min());
    let t_norm = t.singular_values().max();
    (delta, t_norm * (2.0 / smin + smax / (smin * smin)))
}

/// Whether $\tilde P + \Delta \succ 0$ and $(\tilde P + \Delta)A + A^\top(\tilde P + \Delta) \prec 0$
/// by eigenvalues with a margin `rel` of their scale (an independent decision).
fn feasible(c: &Case, p: &DMatrix<f64>, rel: f64) -> Option<bool> {
    let a = c.sys.a();
    let m11 = p * a + a.transpose() * p;
    let (lp, lm) = (
        crate::linalg::lambda_min(p),
        crate::linalg::lambda_max(&m11),
    );
    let (sp, sm) = (crate::linalg::max_abs(p), crate::linalg::max_abs(&m11));
    if lp > rel * sp && lm < -rel * sm {
        Some(true)
    } else if lp < -rel * sp || lm > rel * sm {
        Some(false)
    } else {
        None
    }
}

/// On $\tilde P \approx P$ with $PB = \hat S$: the singular case proves it, with a correction
/// bound $\|\Delta\|_2 \le \delta$ for the least-norm $\Delta$, $\delta$ within the stated
/// bound (rounding of $T$ included: at most $10^{3}$ times $\|T\|_2$-bound $+ \gamma|C||S|$),
/// and $0 < \ell \le \lambda_{\min}(\tilde P + \Delta)$.
#[test]
fn singular_case_proves_storages_with_exact_ps_hat() {
    for seed in 0..4 {
        let c = case(seed);
        let eval = kyp_with_error(&c.sys, &c.supply, &c.p);
        let proof = singular_case(&c.sys, &c.supply, &c.p, &eval).expect("proved");
        let (delta, bound) = correction(&c);
        let dn = delta.singular_values().max();
        assert!(
            dn <= proof.correction,
            "seed {seed}: ‖Δ‖ = {dn:e} > {:e}",
            proof.correction
        );
        assert!(
            bound <= proof.correction,
            "seed {seed}: {bound:e} > {:e}",
            proof.correction
        );
        let b = c.sys.b();
        let sv = b.singular_values();
        let scale = c.p.norm() * b.norm() * (2.0 / sv.min() + sv.max() / sv.min().powi(2));
        assert!(
            proof.correction <= 1e3 * f64::EPSILON * scale,
            "seed {seed}: correction {:e} vs data scale {scale:e}",
            proof.correction
        );
        // The stated bound: ‖T‖₂ ≤ ‖fl(T)‖_F + 2γ_{n+n_y+6}‖|C|ᵀ|S| + |P||B|‖_F, times
        // 2/σ_min + σ_max/σ_min² (σ_max ≤ ‖B‖_F in the proof).
        let (n, ny) = (c.sys.n_x(), c.sys.n_y());
        let fl_t = b * 0.5 - &c.p * b;
        let mag = c.sys.c().abs().transpose() * c.supply.s().abs() + c.p.abs() * b.abs();
        let amp = 2.0 / sv.min() + sv.max() / sv.min().powi(2);
        let lo = 2.0 * gamma(n + ny + 6) * mag.norm() * amp;
        // σ_max(B) is bounded by ‖B‖_F in the proof.
        let amp_f = 2.0 / sv.min() + b.norm() / sv.min().powi(2);
        let hi = (fl_t.norm() + 2.0 * gamma(n + ny + 6) * mag.norm()) * amp_f;
        assert!(
            lo * (1.0 - 1e-9) <= proof.correction && proof.correction <= hi * (1.0 + 1e-9),
            "seed {seed}: correction {:e} outside the stated [{lo:e}, {hi:e}]",
            proof.correction
        );
        // And exactly the module's rounding analysis, every inflation factor included:
        // ‖T‖ and ‖B‖_F rounded up by 1 + 2(nm + 2)u, σ_min(B) down by 1 − 4u, the quotient
        // up by 1 + 8u (the same operations in the same order: equal to the last bit, and a
        // factor changed by a few units of u is seen).
        let m = c.sys.n_u();
        let up = 1.0 + 2.0 * (n as f64 * m as f64 + 2.0) * U;
        let t_norm = (fl_t.norm() + 2.0 * gamma(n + ny + 6) * mag.norm()) * up;
        let btb = crate::linalg::symmetrize(&(b.transpose() * b));
        let btb_err = row_sum_norm(&(b.abs().transpose() * b.abs() * (2.0 * gamma(n + 2))));
        let smin = lambda_min_lower_bound(&btb, btb_err).unwrap().sqrt() * (1.0 - 4.0 * U);
        let smax = b.norm() * up;
        let stated = t_norm * (2.0 / smin + smax / (smin * smin)) * (1.0 + 8.0 * U);
        assert!(
            approx::relative_eq!(
                proof.correction,
                stated,
                epsilon = 0.0,
                max_relative = 4.0 * U
            ),
            "seed {seed}: correction {:e} vs the stated {stated:e}",
            proof.correction
        );
        let lam = crate::linalg::lambda_min(&(&c.p + &delta));
        assert!(
            proof.p_lower > 0.0 && proof.p_lower <= lam,
            "seed {seed}: {}",
            proof.p_lower
        );
        assert!(
            proof.p_lower >= 0.5 * lam,
            "seed {seed}: {} ≪ {lam}",
            proof.p_lower
        );
    }
}

/// Moving $\tilde P$ along $NN^\top$ (which keeps $PB = \hat S$) to $\varepsilon^\star$, where
/// the block inequalities stop holding (found here by bisection on eigenvalues): accepted at
/// $0.999\varepsilon^\star$, refused at $1.001\varepsilon^\star$.
#[test]
fn singular_case_refuses_past_the_feasibility_boundary() {
    for seed in 0..3 {
        let c = case(seed);
        let nn = &c.null * c.null.transpose();
        let at = |eps: f64| crate::linalg::symmetrize(&(&c.p + &nn * eps));
        // P̃ + εNNᵀ is feasible for ε = 0 and infeasible for ε ≪ 0 (P̃ + εNNᵀ indefinite).
        let (mut lo, mut hi) = (-1e3, 0.0);
        assert_eq!(feasible(&c, &at(lo), 0.0), Some(false));
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if feasible(&c, &at(mid), 0.0) == Some(true) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let star = 0.5 * (lo + hi);
        for (factor, want) in [(0.999, true), (1.001, false)] {
            let p = at(star * factor);
            assert_eq!(feasible(&c, &p, 1e-9), Some(want), "seed {seed}: reference");
            let eval = kyp_with_error(&c.sys, &c.supply, &p);
            let got = singular_case(&c.sys, &c.supply, &p, &eval).is_some();
            assert_eq!(
                got,
                want,
                "seed {seed}: ε = {factor}·ε* = {:e}",
                star * factor
            );
        }
    }
}

/// The case needs $D = 0$, $R = 0$ and an exactly symmetric $B^\top C^\top S$: a non-zero
/// $D$, a non-zero $R$ or a $C$ one ulp off colocation is never handled by it.
#[test]
fn singular_case_needs_its_hypotheses() {
    let c = case(0);
    let (a, b, cc) = (c.sys.a().clone(), c.sys.b().clone(), c.sys.c().clone());
    let m = b.ncols();
    let d = DMatrix::identity(m, m) * 1e-3;
    let with_d = StateSpace::new(a.clone(), b.clone(), cc.clone(), d).expect("valid");
    let isp = SupplyRate::isp(m, 1e-3).expect("valid");
    let mut c_off = cc.clone();
    c_off[(0, 1)] = f64::from_bits(c_off[(0, 1)].to_bits() + 1);
    let off = StateSpace::new(a, b, c_off, DMatrix::zeros(m, m)).expect("valid");
    for (sys, supply) in [(&with_d, &c.supply), (&c.sys, &isp), (&off, &c.supply)] {
        let eval = kyp_with_error(sys, supply, &c.p);
        assert!(singular_case(sys, supply, &c.p, &eval).is_none());
    }
}

/// The proof's lower bound on $\lambda_{\min}(\tilde P + \Delta)$ pays the whole correction: for
/// a correction of norm up to $\delta$ (a millionth and a thousandth of $\lambda_{\min}(\tilde P)$,
/// both proved) it is at most $\lambda_{\min}(\tilde P) - \delta$ (Weyl), and with $\delta$
/// beyond $\lambda_{\min}(\tilde P)$ nothing is proved.
#[test]
fn the_correction_is_paid_in_full_by_the_lower_bound() {
    let c = case(0);
    let eval = kyp_with_error(&c.sys, &c.supply, &c.p);
    let lmin = crate::linalg::lambda_min(&c.p);
    for frac in [1e-6, 1e-3] {
        let delta = frac * lmin;
        let pr = reduced_block_proof(&c.sys, &c.p, &eval, delta).expect("a small correction");
        assert!(
            pr.p_lower <= lmin - delta,
            "{} > {} − {delta}",
            pr.p_lower,
            lmin
        );
        assert!(pr.correction.to_bits() == delta.to_bits());
    }
    assert!(reduced_block_proof(&c.sys, &c.p, &eval, 1.5 * lmin).is_none());
}

/// $A = -I_2$, $B = C^\top = (1, 1)$, $D = 0$.
fn two_states_colocated() -> StateSpace {
    StateSpace::new(
        -DMatrix::identity(2, 2),
        DMatrix::from_element(2, 1, 1.0),
        DMatrix::from_element(1, 2, 1.0),
        DMatrix::zeros(1, 1),
    )
    .unwrap()
}

/// The $(1,1)$ block pays $2\delta\|A\|_F$ for a correction of norm $\delta$: with $A = -I_2$,
/// $\tilde P = 4I$ ($M_{11} = -8I$, formed exactly) the proof holds up to
/// $\delta^\star = 8/(2\sqrt2)$ and not beyond (where $\tilde P + \Delta \succ 0$ still would).
#[test]
fn the_correction_costs_the_state_block_twice_its_norm_times_a() {
    let sys = two_states_colocated();
    let supply = SupplyRate::passive(1).unwrap();
    let p = DMatrix::identity(2, 2) * 4.0;
    let eval = kyp_with_error(&sys, &supply, &p);
    let star = 8.0 / (2.0 * 2f64.sqrt());
    assert!(reduced_block_proof(&sys, &p, &eval, 0.999 * star).is_some());
    assert!(reduced_block_proof(&sys, &p, &eval, 1.001 * star).is_none());
}

/// A lower bound of exactly 0 on $\lambda_{\min}(\tilde P + \Delta)$ proves nothing: with the
/// correction $\delta$ chosen so that the bound on $\lambda_{\min}(\tilde P)$ minus
/// $\delta(1 + 2u)$ is exactly 0 (while the state block still holds with room), the proof is
/// refused, and half that correction is proved with $p_{\text{lower}} > 0$. ($A = -I_2$,
/// $B = C^\top = (1, 1)$, $\tilde P = \operatorname{diag}(4, 10^{-3})$, supply
/// $(10, \tfrac12, 0)$: $-M_{11} = 2\tilde P + 10\,C^\top C$ has $\lambda_{\min} > 3$.)
#[test]
fn a_lower_bound_of_exactly_zero_is_no_proof() {
    let sys = two_states_colocated();
    let supply = SupplyRate::new(
        DMatrix::from_element(1, 1, 10.0),
        DMatrix::from_element(1, 1, 0.5),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let p = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![4.0, 1e-3]));
    let eval = kyp_with_error(&sys, &supply, &p);
    let b = lambda_min_lower_bound_entrywise(&p, &DMatrix::zeros(2, 2)).expect("bound");
    assert!(b > 0.9e-3 && b <= 1e-3, "{b:e}");
    // The δ nearest b/(1 + 2u) whose product with 1 + 2u rounds to b itself.
    let start = b / (1.0 + 2.0 * U);
    let delta = (-4i64..=4)
        .map(|k| f64::from_bits((start.to_bits() as i64 + k) as u64))
        .find(|d| b - d * (1.0 + 2.0 * U) == 0.0)
        .expect("a δ with an exactly zero bound");
    assert!(reduced_block_proof(&sys, &p, &eval, delta).is_none());
    let proof = reduced_block_proof(&sys, &p, &eval, delta / 2.0).expect("proved");
    assert!(proof.p_lower > 0.0);
}
