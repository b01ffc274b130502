//! "No finite index" decided from structure ([`qsr_sched::kyp::indices::NoFiniteIndex`]): each
//! rule is a necessary condition for a storage $P \succeq 0$ (the paper's $V \ge 0$), so every
//! test pairs a system the rule fires on, checked against a closed form or an independent route,
//! with a control where it must not fire.

use approx::relative_eq;
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;
use qsr_sched::generators;
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind, NoFiniteIndex};
use qsr_sched::kyp::{kyp_matrix, popov_matrix, verify, KypSettings, Verdict};
use qsr_sched::SupplyRate;

use super::kyp::{bracket_contains, certified, ss};

/// An unstable mode the supply does not see is no proof of "no finite index" (the paper's
/// storages are $V \ge 0$): for $A = \operatorname{diag}(1, -1)$, $B = (0, 1)^\top$,
/// $C = (0, 1)$ ($G = 1/(s+1)$ beside a hidden unstable mode) $P = \operatorname{diag}(0, p)$
/// serves, so neither the $\mathcal L_2$ gain nor ISP is answered `unstable` (nor certified:
/// no $P \succ 0$ exists). With $C = (1, 1)$ the mode is seen and both are `unstable`, and so
/// is the least $R$ for $(Q, S) = (-1, 0)$, but not for $Q = 1$.
#[test]
fn a_hidden_unstable_mode_is_no_proof_of_no_index() {
    let with_c = |c: DMatrix<f64>| {
        ss(
            dmatrix![1.0, 0.0; 0.0, -1.0],
            dmatrix![0.0; 1.0],
            c,
            dmatrix![0.0],
        )
    };
    let (hidden, seen) = (with_c(dmatrix![0.0, 1.0]), with_c(dmatrix![1.0, 1.0]));
    for kind in [IndexKind::L2Gain, IndexKind::Isp] {
        let answer = index(&hidden, &kind, &KypSettings::default());
        assert!(
            !matches!(
                answer,
                Ok(IndexAnswer::NoFiniteIndex(NoFiniteIndex::Unstable { .. })
                    | IndexAnswer::Certified(_))
            ),
            "{kind:?}: {answer:?}"
        );
        let answer = index(&seen, &kind, &KypSettings::default());
        assert!(
            matches!(
                answer,
                Ok(IndexAnswer::NoFiniteIndex(NoFiniteIndex::Unstable { .. }))
            ),
            "{kind:?}: {answer:?}"
        );
    }
    // The least R of a user's (Q, S): the rule needs Q ⪯ 0. With Q = -1 the seen mode leaves
    // no finite R; with Q = 1, V = 0 serves every R ≥ 0, so the rule must not fire.
    let min_r = |q: f64| IndexKind::MinR {
        q: dmatrix![q],
        s: dmatrix![0.0],
    };
    let answer = index(&seen, &min_r(-1.0), &KypSettings::default());
    assert!(
        matches!(
            answer,
            Ok(IndexAnswer::NoFiniteIndex(NoFiniteIndex::Unstable { .. }))
        ),
        "{answer:?}"
    );
    let answer = index(&seen, &min_r(1.0), &KypSettings::default());
    assert!(
        !matches!(
            answer,
            Ok(IndexAnswer::NoFiniteIndex(NoFiniteIndex::Unstable { .. }))
        ),
        "{answer:?}"
    );
}

/// The OSP supply $(-\varepsilon I, \tfrac12 I, 0)$ at any $\varepsilon$.
fn osp_supply(n: usize, epsilon: f64) -> SupplyRate {
    let eye = DMatrix::<f64>::identity(n, n);
    SupplyRate::new(&eye * -epsilon, &eye * 0.5, DMatrix::zeros(n, n)).unwrap()
}

/// OSP of a strictly proper system with a zero column of $CB$ has no value, whatever its sign
/// (and likewise with a negative diagonal entry of $CB$, or a $CB$ that is not symmetric):
/// $D = 0$ and $R = 0$ force $PB = C^\top S$ in every storage, so $(Be_l)^\top P(Be_l) =
/// \tfrac12(CBe_l)_l = 0$ and $P \succeq 0$ would give $PBe_l = 0 \ne \tfrac12 C^\top e_l$.
/// Independently of that rule, `verify` certifies none of the OSP supplies tried, and for
/// $-1/(s+1)^2$ at $\varepsilon = -2$ it proves the supply not dissipative although the
/// frequency test passes there:
/// $\operatorname{Re} G + 2|G|^2 = 1/(1 + \omega^2) > 0$ (only an indefinite $P$ satisfies the
/// KYP LMI). A zero output ($C = 0$: $C^\top S = 0$) keeps its unlimited index.
#[test]
fn osp_with_a_zero_column_of_cb_has_no_value() {
    let s = KypSettings::default();
    let companion = |sign: f64| {
        ss(
            dmatrix![0.0, 1.0; -1.0, -2.0],
            dmatrix![0.0; 1.0],
            dmatrix![sign, 0.0],
            dmatrix![0.0],
        )
    };
    let mimo = ss(
        dmatrix![0.0, 1.0, 0.0; -1.0, -2.0, 0.0; 0.0, 0.0, -1.0],
        dmatrix![0.0, 0.0; 1.0, 0.0; 0.0, 1.0],
        dmatrix![1.0, 0.0, 0.0; 0.0, 0.0, 1.0],
        DMatrix::zeros(2, 2),
    );
    let oscillator = ss(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    // Two more necessary conditions of PB = CᵀS: (CBe_l)ᵀSe_l = (Be_l)ᵀP(Be_l) ≥ 0 fails for
    // −1/(s+1), and BᵀCᵀS = BᵀPB symmetric fails for a MIMO CB that is not symmetric.
    let negative_lag = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![-1.0], dmatrix![0.0]);
    let skew_cb = ss(
        -DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        dmatrix![1.0, 1.0; 0.0, 1.0],
        DMatrix::zeros(2, 2),
    );
    for sys in [
        companion(1.0),
        companion(-1.0),
        mimo,
        oscillator,
        negative_lag,
        skew_cb,
    ] {
        let answer = index(&sys, &IndexKind::Osp, &s).unwrap();
        assert!(
            matches!(
                answer,
                IndexAnswer::NoFiniteIndex(NoFiniteIndex::NoValue { .. })
            ),
            "{sys:?}: {answer:?}"
        );
        for epsilon in [-1e3, -2.0, 0.0, 1.0] {
            let v = verify(&sys, &osp_supply(sys.n_u(), epsilon), &s).unwrap();
            assert!(
                v.certificate().is_none() && v.certificate_within().is_none(),
                "ε = {epsilon}: {v:?}"
            );
        }
    }
    let negative = companion(-1.0);
    let v = verify(&negative, &osp_supply(1, -2.0), &s).unwrap();
    assert!(matches!(v, Verdict::NotDissipative(_)), "{v:?}");
    assert_eq!(v.name(), "not_dissipative");
    for k in 0..=40 {
        let omega = 10f64.powf(-4.0 + 0.2 * k as f64);
        let pi = popov_matrix(&negative, &osp_supply(1, -2.0), omega).unwrap();
        let exact = 1.0 / (1.0 + omega * omega);
        assert!(
            relative_eq!(pi[(0, 0)].re, exact, max_relative = 1e-9),
            "ω = {omega}"
        );
    }
    // Where R is not zero on that input the rule does not apply and the indices are finite:
    // ISP min Re G = min (1 − ω²)/(1 + ω²)² = −1/8 (ω² = 3); the largest ε with
    // (−ε, ½, 1/10): min (1 − x) + (1 + x)²/10 over x = ω² ≥ 0 is −1/2 (x = 4).
    let lag2 = companion(1.0);
    let isp = certified(&lag2, &IndexKind::Isp);
    assert!(bracket_contains(isp.lower, isp.upper, -0.125), "{isp:?}");
    let kind = IndexKind::MaxQ {
        s: dmatrix![0.5],
        r: dmatrix![0.1],
    };
    let max_q = certified(&lag2, &kind);
    assert!(
        bracket_contains(max_q.lower, max_q.upper, -0.5),
        "{max_q:?}"
    );
    let zero_output = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![0.0], dmatrix![0.0]);
    let answer = index(&zero_output, &IndexKind::Osp, &s).unwrap();
    assert!(
        matches!(
            answer,
            IndexAnswer::NoFiniteIndex(NoFiniteIndex::Unlimited { .. })
        ),
        "{answer:?}"
    );
}

/// Relative agreement demanded of the congruence identity (a few products of O(1) matrices).
const CONGRUENCE_RTOL: f64 = 1e-12;

/// A random matrix with entries in $(-1, 1)$.
fn uniform(rng: &mut impl rand::Rng, r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| rng.gen_range(-1.0..1.0))
}

proptest! {
    #![proptest_config(generators::proptest_config(64, "proptest-regressions/kyp_no_value.txt"))]

    /// The storages of $G$ for $(Q, S, R)$ are those of its inverse for $(R, S^\top, Q)$: with
    /// $D$ invertible, $u = D^{-1}(y - Cx)$, i.e. $T = \begin{bmatrix} I & 0 \\ -D^{-1}C & D^{-1}\end{bmatrix}$,
    /// $T^\top M_G(P)\,T = M_{G^{-1}}(P)$ for $G^{-1} = (A - BD^{-1}C, BD^{-1}, -D^{-1}C, D^{-1})$,
    /// every symmetric $P$ and every supply (the congruence behind the zero-dynamics rule).
    #[test]
    fn the_kyp_matrix_of_the_inverse_system_is_a_congruence(
        seed in any::<u64>(), n in 1usize..=6, m in 1usize..=3,
    ) {
        let mut rng = generators::instances::rng(seed);
        let (a, b, c) = (uniform(&mut rng, n, n), uniform(&mut rng, n, m), uniform(&mut rng, m, n));
        // Invertible by construction: σ_min(D) ≥ 1 + ‖X‖_F − ‖X‖₂ ≥ 1.
        let x = uniform(&mut rng, m, m);
        let d = DMatrix::identity(m, m) * (1.0 + x.norm()) + &x;
        let sym = |rng: &mut _, k| { let h = uniform(rng, k, k); &h + h.transpose() };
        let (q, s, r, p) = (sym(&mut rng, m), uniform(&mut rng, m, m), sym(&mut rng, m), sym(&mut rng, n));
        let g = ss(a.clone(), b.clone(), c.clone(), d.clone());
        let d_inv = d.clone().try_inverse().unwrap();
        let inverse = ss(&a - &b * &d_inv * &c, &b * &d_inv, -(&d_inv * &c), d_inv.clone());
        let mut t = DMatrix::<f64>::identity(n + m, n + m);
        t.view_mut((n, 0), (m, n)).copy_from(&(-(&d_inv * &c)));
        t.view_mut((n, n), (m, m)).copy_from(&d_inv);
        let lhs = t.transpose() * kyp_matrix(&g, &SupplyRate::new(q.clone(), s.clone(), r.clone()).unwrap(), &p) * &t;
        let rhs = kyp_matrix(&inverse, &SupplyRate::new(r, s.transpose(), q).unwrap(), &p);
        let scale = lhs.amax().max(rhs.amax()).max(1.0);
        prop_assert!(relative_eq!(lhs, rhs, epsilon = CONGRUENCE_RTOL * scale * (n + m) as f64), "{lhs} vs {rhs}");
    }
}

/// $G^\star(\omega) = \operatorname{Re}G/|G|^2$ at $\omega$, the frequency test of OSP for a SISO
/// $G$, in closed form for $G(s) = 1 + 1/(s^2 + 0.2s + 1)$.
fn osp_ratio_resonant(omega: f64) -> f64 {
    let g = nalgebra::Complex::new(1.0, 0.0)
        + nalgebra::Complex::new(1.0, 0.0)
            / nalgebra::Complex::new(1.0 - omega * omega, 0.2 * omega);
    g.re / g.norm_sqr()
}

/// OSP of a non-minimum-phase system with $D$ invertible has no value. For the all-pass
/// $G(s) = (s - 1)/(s + 1)$ ($A = -1$, $B = 1$, $C = -2$, $D = 1$) the KYP matrix at a scalar
/// $p$ has $\det M(p) = 2p\varepsilon - p^2 - 1$ and $M_{22} = \varepsilon - 1$, so
/// $M(p) \preceq 0$ needs $\varepsilon \ge (p^2 + 1)/(2p) \ge 1$ for $p > 0$ (and then
/// $M_{11} = 4\varepsilon - 2p > 0$ at $p = 1 = \varepsilon$), and $p = 0$ gives $\det = -1$:
/// no $p \ge 0$ for any $\varepsilon$, although the frequency test $\operatorname{Re}G -
/// \varepsilon|G|^2 = \operatorname{Re}G - \varepsilon \ge 0$ passes every $\varepsilon \le -1$
/// ($p = -1$ at $\varepsilon = -1$). A MIMO system with a zero at $s = 1$ likewise; for both
/// `verify` (the independent route) certifies none of the OSP supplies tried. Controls: a
/// minimum-phase $G$ keeps its certified index, the frequency bound (a test-side closed form,
/// since $G^{-1}$ is then stable and its ISP storages are $P \succeq 0$), and a zero that is
/// also a hidden unstable pole ($Cv = 0$ on its eigenvector) is no proof.
#[test]
fn osp_of_a_non_minimum_phase_system_has_no_value() {
    let s = KypSettings::default();
    let all_pass = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![-2.0], dmatrix![1.0]);
    let mimo = ss(
        dmatrix![-1.0, 0.0; 0.0, -2.0],
        DMatrix::identity(2, 2),
        dmatrix![-2.0, 0.0; 0.5, 1.0],
        DMatrix::identity(2, 2),
    );
    for epsilon in [-1e3, -10.0, -2.0, -1.0, 0.0, 1.0, 10.0] {
        for k in 0..=400 {
            let p = 0.05 * k as f64;
            let det = 2.0 * p * epsilon - p * p - 1.0;
            let m = kyp_matrix(&all_pass, &osp_supply(1, epsilon), &dmatrix![p]);
            assert!(relative_eq!(
                m.determinant(),
                det,
                epsilon = 1e-9 * det.abs().max(1.0)
            ));
            let (m11, m22) = (m[(0, 0)], m[(1, 1)]);
            assert!(
                det < 0.0 || m11 > 0.0 || m22 > 0.0,
                "ε = {epsilon}, p = {p}"
            );
        }
    }
    let pi = popov_matrix(&all_pass, &osp_supply(1, -2.0), 0.7).unwrap();
    assert!(
        pi[(0, 0)].re >= 1.0,
        "the frequency test passes at ε = −2: {pi}"
    );
    // ISP of the all-pass is finite (Q = 0 and A stable: every KYP solution is P ⪰ 0):
    // min Re G = min (ω² − 1)/(ω² + 1) = −1 at ω = 0. The rule needs R and S fixed.
    let isp = certified(&all_pass, &IndexKind::Isp);
    assert!(bracket_contains(isp.lower, isp.upper, -1.0), "{isp:?}");
    // With R = 0.1 ≻ 0 the inverse's Q̂ is not ⪯ 0 and the rule makes no claim: P = 0 is a
    // storage of (−εI, ½, 0.1) for every ε ≤ −5/2 (det M(0) = −0.4ε − 1 ≥ 0, M₁₁ = 4ε ≤ 0).
    let weighted = IndexKind::MaxQ {
        s: dmatrix![0.5],
        r: dmatrix![0.1],
    };
    let zero = kyp_matrix(
        &all_pass,
        &SupplyRate::new(dmatrix![2.5], dmatrix![0.5], dmatrix![0.1]).unwrap(),
        &dmatrix![0.0],
    );
    assert!(
        zero.clone().symmetric_eigen().eigenvalues.max() <= 1e-12,
        "{zero}"
    );
    let answer = index(&all_pass, &weighted, &s);
    assert!(
        !matches!(answer, Ok(IndexAnswer::NoFiniteIndex(_))),
        "{answer:?}"
    );
    for sys in [all_pass, mimo] {
        let answer = index(&sys, &IndexKind::Osp, &s).unwrap();
        assert!(
            matches!(&answer, IndexAnswer::NoFiniteIndex(NoFiniteIndex::NoValue { reason }) if reason.contains("zero dynamics A − BD⁻¹C have an eigenvalue with real part 1e0")),
            "{sys:?}: {answer:?}"
        );
        for epsilon in [-1e3, -2.0, -1.0, 0.0] {
            let v = verify(&sys, &osp_supply(sys.n_u(), epsilon), &s).unwrap();
            assert!(
                v.certificate().is_none() && v.certificate_within().is_none(),
                "ε = {epsilon}: {v:?}"
            );
        }
    }
    let resonant = ss(
        dmatrix![0.0, 1.0; -1.0, -0.2],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![1.0],
    );
    let reference = (0..=200_000)
        .map(|k| osp_ratio_resonant(1.2 + 2e-6 * k as f64))
        .fold(f64::INFINITY, f64::min);
    let b = certified(&resonant, &IndexKind::Osp);
    assert!(
        bracket_contains(b.lower, b.upper, reference),
        "{b:?} vs {reference}"
    );
    assert_hidden_unstable_mode_is_no_proof(1.0);
}

/// OSP of a strictly proper system of relative degree one with a zero in the right half plane
/// has no value. For $G(s) = (s - 1)/(s + 1)^2$ in companion form ($C = (-1, 1)$, $CB = 1$),
/// $D = 0$ and $R = 0$ force $PB = \tfrac12C^\top$, i.e. $P = \begin{bmatrix} p & -\frac12 \\
/// -\frac12 & \frac12\end{bmatrix}$, and then $M(P)$ has the state block
/// $\begin{bmatrix} 1 + \varepsilon & p + \frac12 - \varepsilon \\ \cdot & \varepsilon - 3\end{bmatrix}$;
/// $P \succeq 0$ needs $p \ge \frac12$, so $(p + \frac12 - \varepsilon)^2 \ge (1 - \varepsilon)^2
/// > (1 + \varepsilon)(\varepsilon - 3)$ for $\varepsilon \le -1$ and the block is not
/// $\preceq 0$ for any $\varepsilon$ (with $p = \varepsilon - \frac12 < 0$ it is, for every
/// $\varepsilon \le -1$: the frequency test passes there). `verify` certifies none of the
/// supplies tried. Controls: the minimum-phase $(s + 2)/(s + 1)^2$ keeps its certified index
/// 0 ($\operatorname{Re}G/|G|^2 = 2/(\omega^2 + 4)$), and $1/(s + 1)$ beside a hidden unstable
/// mode (an unstable zero-dynamics mode with $CAv = 0$) is no proof.
#[test]
fn osp_of_a_relative_degree_one_system_with_an_unstable_zero_has_no_value() {
    let s = KypSettings::default();
    let companion = |c: DMatrix<f64>| {
        ss(
            dmatrix![0.0, 1.0; -1.0, -2.0],
            dmatrix![0.0; 1.0],
            c,
            dmatrix![0.0],
        )
    };
    let unstable_zero = companion(dmatrix![-1.0, 1.0]);
    for epsilon in [-1e3, -10.0, -2.0, -1.0, 0.0, 1.0] {
        for k in 0..=200 {
            let p = 0.5 + 0.1 * k as f64;
            let m = kyp_matrix(
                &unstable_zero,
                &osp_supply(1, epsilon),
                &dmatrix![p, -0.5; -0.5, 0.5],
            );
            let expected = dmatrix![
                1.0 + epsilon, p + 0.5 - epsilon, 0.0;
                p + 0.5 - epsilon, epsilon - 3.0, 0.0;
                0.0, 0.0, 0.0
            ];
            assert!(relative_eq!(
                m,
                expected,
                epsilon = 1e-12 * (1.0 + epsilon.abs() + p)
            ));
            let det = (1.0 + epsilon) * (epsilon - 3.0) - (p + 0.5 - epsilon).powi(2);
            assert!(1.0 + epsilon > 0.0 || det < 0.0, "ε = {epsilon}, p = {p}");
        }
    }
    let answer = index(&unstable_zero, &IndexKind::Osp, &s).unwrap();
    assert!(
        matches!(&answer, IndexAnswer::NoFiniteIndex(NoFiniteIndex::NoValue { reason }) if reason.contains("CA have an eigenvalue with real part 1e0")),
        "{answer:?}"
    );
    // An indefinite storage exists (p = ε − ½): only V ≥ 0 rules the supply out.
    let indefinite = dmatrix![-2.5, -0.5; -0.5, 0.5];
    let m = kyp_matrix(&unstable_zero, &osp_supply(1, -2.0), &indefinite);
    assert!(
        m.clone().symmetric_eigen().eigenvalues.max() <= 1e-12,
        "{m}"
    );
    // ISP (R not fixed) is finite: Q = 0 and A stable make every KYP solution P ⪰ 0.
    assert!(matches!(
        index(&unstable_zero, &IndexKind::Isp, &s).unwrap(),
        IndexAnswer::Certified(_)
    ));
    for epsilon in [-1e3, -2.0, -1.0, 0.0] {
        let v = verify(&unstable_zero, &osp_supply(1, epsilon), &s).unwrap();
        assert!(
            v.certificate().is_none() && v.certificate_within().is_none(),
            "ε = {epsilon}: {v:?}"
        );
    }
    let b = certified(&companion(dmatrix![2.0, 1.0]), &IndexKind::Osp);
    assert!(
        b.lower <= 0.0 && 0.0 <= b.upper && b.upper - b.lower < 1e-6,
        "{b:?}"
    );
    assert_hidden_unstable_mode_is_no_proof(0.0);
}

/// How close to the index the certified side gets beside a boundary where the best storage is
/// $P = 0$: the Riccati route's smallest tightening bounds it (measured: $5.4\cdot10^{-5}$).
const STORAGE_SIDE_RTOL: f64 = 1e-4;

/// Where the frequency optimum admits only indefinite storages, the certified side is the best
/// value with a storage $P \succ 0$, searched below it. For the all-pass $(s - 1)/(s + 1)$ and
/// the supply $(-\varepsilon, \tfrac12, \tfrac1{10})$ the frequency test gives
/// $\varepsilon \le \min\operatorname{Re}G + \tfrac1{10} = -\tfrac9{10}$, but at a scalar
/// $p \ge 0$, $\det M(p) = (2p - 4\varepsilon)(\tfrac{11}{10} - \varepsilon) - (p - 2\varepsilon + 1)^2$
/// is $-\tfrac25\varepsilon - 1$ at $p = 0$ and decreases in $p$ for $\varepsilon < -\tfrac1{10}$,
/// so storages $p \ge 0$ exist exactly for $\varepsilon \le -\tfrac52$ (and $p > 0$ for
/// $\varepsilon < -\tfrac52$): the index is $-\tfrac52$, bracketed by the certified side just
/// below it and the frequency side $-\tfrac9{10}$. `verify` agrees either side of $-\tfrac52$.
#[test]
fn the_certified_side_is_searched_below_an_indefinite_frequency_optimum() {
    let s = KypSettings::default();
    let all_pass = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![-2.0], dmatrix![1.0]);
    let kind = IndexKind::MaxQ {
        s: dmatrix![0.5],
        r: dmatrix![0.1],
    };
    let b = certified(&all_pass, &kind);
    assert!(
        b.lower <= -2.5
            && b.lower >= -2.5 * (1.0 + STORAGE_SIDE_RTOL)
            && b.value.to_bits() == b.lower.to_bits(),
        "{b:?}"
    );
    assert!(relative_eq!(b.upper, -0.9, max_relative = 1e-6), "{b:?}");
    let supply =
        |epsilon: f64| SupplyRate::new(dmatrix![-epsilon], dmatrix![0.5], dmatrix![0.1]).unwrap();
    let above = verify(&all_pass, &supply(-2.5 + 1e-3), &s).unwrap();
    assert!(above.certificate().is_none(), "{above:?}");
    let below = verify(&all_pass, &supply(-2.5 - 1e-3), &s).unwrap();
    assert!(below.certificate().is_some(), "{below:?}");
}

/// $1/(s + 1)$ plus `d` beside a hidden unstable mode ($A = \operatorname{diag}(-1, 1)$,
/// $B = (1, 1)^\top$, $C = (1, 0)$): its zero dynamics have the unstable mode too, but with
/// $Cv = 0$ (and $CAv = 0$) the supply does not see it, so OSP is neither `no_finite_index` nor
/// certified (no $P \succ 0$ exists).
fn assert_hidden_unstable_mode_is_no_proof(d: f64) {
    let sys = ss(
        dmatrix![-1.0, 0.0; 0.0, 1.0],
        dmatrix![1.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![d],
    );
    let answer = index(&sys, &IndexKind::Osp, &KypSettings::default());
    assert!(
        !matches!(
            answer,
            Ok(IndexAnswer::NoFiniteIndex(_)) | Ok(IndexAnswer::Certified(_))
        ),
        "D = {d}: {answer:?}"
    );
}

/// Only poles on the axis are probed for a divergence: $G = 1/s + 1/(s^2 + 2\zeta s + 1)$ with
/// $\zeta = 3\cdot10^{-8}$ (three times the axis tolerance: a stable pole) has the finite ISP
/// index $\min_\omega \operatorname{Re} G_m(j\omega) \approx -1/(4\zeta)$, since
/// $\operatorname{Re}(1/j\omega) = 0$; its resonance looks divergent at the probe distances
/// ($\operatorname{Re} G_m \approx -1/(2\delta)$ for $\zeta \ll \delta$), so taking it for an
/// axis pole would answer "no finite index". The index is a bracket, containing the least
/// value of $\operatorname{Re} G_m$ found by a dense scan in the test.
#[test]
fn a_light_stable_resonance_beside_an_integrator_is_not_an_axis_pole() {
    let zeta = 3e-8;
    let sys = ss(
        dmatrix![0.0, 0.0, 0.0; 0.0, 0.0, 1.0; 0.0, -1.0, -2.0 * zeta],
        dmatrix![1.0; 0.0; 1.0],
        dmatrix![1.0, 1.0, 0.0],
        dmatrix![0.0],
    );
    let re_gm = |w: f64| {
        let x = 1.0 - w * w;
        x / (x * x + 4.0 * zeta * zeta * w * w)
    };
    let least = (-4000..=4000)
        .map(|k| re_gm(1.0 + k as f64 * 1e-11))
        .fold(f64::INFINITY, f64::min);
    let answer = index(&sys, &IndexKind::Isp, &KypSettings::default()).unwrap();
    let (IndexAnswer::Certified(b) | IndexAnswer::Within(b)) = &answer else {
        panic!("{answer:?}")
    };
    assert!(
        b.lower <= least * (1.0 - 1e-9) + 1e-9 && b.lower >= least * 1.01,
        "{b:?} vs {least:e}"
    );
}

/// An imaginary-axis pole with a *bounded* Popov function is no proof of "no finite index":
/// $G = 1/s + 1/(s + 1) + d$ has $\operatorname{He} G(j\omega) = 2d + 2/(1 + \omega^2)$ at every
/// $\omega \ne 0$ ($1/s$ is lossless), so its ISP index is $\delta = d$ (approached as
/// $\omega \to \infty$), bracketed, for $d = -500$ (where $\lambda_{\min}(\Pi_0) \approx -998$
/// near the pole, negative but not growing) and $d = -0.5$. The control: $1/(s^2 + 1)$, whose
/// $\operatorname{Re} G$ is unbounded below near $\omega = 1$, has no value; so has
/// $G = CB/s$ with $A = 0$ and $CB = \begin{bmatrix} 0 & 1 \\ -1 & 0 \end{bmatrix}$, whose
/// $\operatorname{He} G(j\omega) = CB/(j\omega) + (CB)^\top/(-j\omega)$ has the eigenvalues
/// $\pm 2/\omega$ (with $A = 0$ there is no time scale to probe the pole at: it was probed at
/// $10^{-4}\cdot$`f64::MIN_POSITIVE`, where $G$ overflows, and the index then failed in the SDP).
#[test]
fn a_bounded_popov_function_at_an_axis_pole_has_a_finite_index() {
    for d in [-500.0, -0.5] {
        let sys = ss(
            dmatrix![0.0, 0.0; 0.0, -1.0],
            dmatrix![1.0; 1.0],
            dmatrix![1.0, 1.0],
            dmatrix![d],
        );
        // The integrator's lossless state leaves M(P) singular: a bracket proved within η.
        let answer = index(&sys, &IndexKind::Isp, &KypSettings::default()).unwrap();
        let (IndexAnswer::Certified(b) | IndexAnswer::Within(b)) = &answer else {
            panic!("d = {d}: {answer:?}")
        };
        assert!(bracket_contains(b.lower, b.upper, d), "d = {d}: {b:?}");
    }
    let resonator = ss(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    let skew = ss(
        DMatrix::zeros(2, 2),
        DMatrix::identity(2, 2),
        dmatrix![0.0, 1.0; -1.0, 0.0],
        DMatrix::zeros(2, 2),
    );
    for sys in [resonator, skew] {
        let answer = index(&sys, &IndexKind::Isp, &KypSettings::default());
        assert!(
            matches!(
                answer,
                Ok(IndexAnswer::NoFiniteIndex(NoFiniteIndex::NoValue { .. }))
            ),
            "{answer:?}"
        );
    }
}

/// The divergence rule at an imaginary-axis pole applies only when the θ-part of Π is
/// constant: for OSP, $\hat Q_\varepsilon = -\varepsilon C^\top C$ varies with ε, and for
/// $G = (s+1)/(s^2+1)$ the pole at $\omega = 1$ makes $\Pi_0 = \operatorname{Re}G(j\omega) =
/// 1/(1-\omega^2)$ diverge to $-\infty$ from above, yet the index is finite: $\operatorname{Re}
/// G - \varepsilon|G|^2 \ge 0 \iff \operatorname{Re}(1/G(j\omega)) = (1-\omega^2)/(1+\omega^2) \ge
/// \varepsilon$, whose infimum over ω is $-1$. The bracket must contain $-1$.
#[test]
fn an_axis_pole_with_an_epsilon_dependent_q_has_a_finite_osp_index() {
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 1.0],
        dmatrix![0.0],
    );
    let answer = index(&sys, &IndexKind::Osp, &KypSettings::default()).unwrap();
    let (IndexAnswer::Certified(b) | IndexAnswer::Within(b)) = &answer else {
        panic!("{answer:?}")
    };
    assert!(bracket_contains(b.lower, b.upper, -1.0), "{b:?}");
}
