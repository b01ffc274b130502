//! Issue 8, "Done when": `index` and `verify` on three families of random stable systems
//! (generic, lightly damped with ζ down to 1e-4, poles spread over five decades), judged
//! against references computed here by algorithms independent of the library's level sets:
//!
//! * an **attained** reference: $G(j\omega)$ by a complex LU solve written here, on a dense
//!   logarithmic grid plus golden-section refinement around every pole's damped frequency. Its
//!   $\sigma_{\max}$ is a value the norm attains, so it is a *lower bound* of $\|G\|_\infty$
//!   (and its $\lambda_{\min}(\operatorname{He} G)$ an *upper bound* of the ISP index $\delta^\star$)
//!   that is always safe to test "no false `dissipative`" against;
//! * an **accurate** reference: bisection on the Hamiltonian matrix of the supply, whose
//!   imaginary-axis eigenvalues (nalgebra's real Schur form) are the frequencies where the
//!   Popov function becomes singular. A candidate frequency counts only after $G(j\omega)$ was
//!   evaluated there, so the infeasible end of the bisection is always attained; the feasible
//!   end is as reliable as the Hamiltonian's eigenvalues (and is cross-checked: a library
//!   witness beyond it that the test confirms marks the reference wrong, not the library).
//!
//! `families_soundness_1000` (ignored; run in release) is the 1 000-system evaluation, with the
//! issue's soundness and completeness targets; the proptest runs the hard soundness properties
//! on a few fresh systems in the default suite.

#[path = "common/kyp_evaluation.rs"]
mod kyp_evaluation;
#[path = "common/kyp_reference.rs"]
mod kyp_reference;

use kyp_evaluation::*;
use kyp_reference::*;
use nalgebra::DMatrix;
use qsr_sched::generators;
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind};
use qsr_sched::kyp::{verify, KypSettings, Verdict, Witness};
use qsr_sched::StateSpace;

// ---------------------------------------------------------------------------------------------
// Tests of the references themselves.

/// The attained and accurate references are right on systems with known values:
/// $\|1/(s^2 + 2\zeta s + 1)\|_\infty = 1/(2\zeta\sqrt{1 - \zeta^2})$ for ζ = 1e-4, and the ISP
/// index of $G = 1 - s/(s^2 + 0.2s + 1)$ is $\min_\omega \operatorname{Re} G = 1 - 5 = -4$.
#[test]
fn references_match_closed_forms() {
    let z = 1e-4;
    let sys = StateSpace::new(
        nalgebra::dmatrix![0.0, 1.0; -1.0, -2.0 * z],
        nalgebra::dmatrix![0.0; 1.0],
        nalgebra::dmatrix![1.0, 0.0],
        nalgebra::dmatrix![0.0],
    )
    .unwrap();
    let exact = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
    let r = reference(&sys, Kind::L2);
    assert!(
        r.attained <= exact * (1.0 + 1e-12) && r.attained >= exact * (1.0 - 1e-6),
        "{r:?} vs {exact}"
    );
    let acc = r.accurate.expect("bisection reliable here");
    assert!((acc - exact).abs() <= 1e-10 * exact, "{r:?} vs {exact}");
    // G = 1 − s/(s² + 0.2 s + 1): A = [0 1; −1 −0.2], B = [0; 1], C = [0, −1], D = 1.
    let sys = StateSpace::new(
        nalgebra::dmatrix![0.0, 1.0; -1.0, -0.2],
        nalgebra::dmatrix![0.0; 1.0],
        nalgebra::dmatrix![0.0, -1.0],
        nalgebra::dmatrix![1.0],
    )
    .unwrap();
    let r = reference(&sys, Kind::Isp);
    assert!(
        r.attained >= -4.0 - 1e-12 && r.attained <= -4.0 + 1e-6,
        "{r:?}"
    );
    let acc = r.accurate.expect("bisection reliable here");
    assert!((acc + 4.0).abs() <= 1e-10 * 4.0, "{r:?}");
    assert!(r.feasible.unwrap() < acc);
}

/// The test's own checks can fail: on the resonator $1/(s^2 + 2\cdot10^{-4}s + 1)$ at
/// $\gamma = 0.999\|G\|_\infty$, the witness check confirms the frequency of the peak and
/// rejects ω = 0 (where $\sigma_{\max} = 1 < \gamma$); the `dissipative_within` check refutes
/// $\eta = 0$ at the peak and accepts a large $\eta$.
#[test]
fn the_test_side_checks_can_fail() {
    let z = 1e-4;
    let sys = StateSpace::new(
        nalgebra::dmatrix![0.0, 1.0; -1.0, -2.0 * z],
        nalgebra::dmatrix![0.0; 1.0],
        nalgebra::dmatrix![1.0, 0.0],
        nalgebra::dmatrix![0.0],
    )
    .unwrap();
    let rf = reference(&sys, Kind::L2);
    let t = 0.999 * rf.accurate.unwrap();
    let witness = |omega: f64| Witness::Frequency {
        omega,
        eigenvalue: -1.0,
        direction_re: vec![1.0],
        direction_im: vec![0.0],
        scale: 1.0,
        value_bound: -1.0,
    };
    assert_eq!(
        witness_confirmed(&sys, Kind::L2, t, &witness(rf.omega)),
        Some(true)
    );
    assert_eq!(
        witness_confirmed(&sys, Kind::L2, t, &witness(0.0)),
        Some(false)
    );
    assert!(!within_consistent(&sys, Kind::L2, t, 0.0, rf.omega));
    assert!(within_consistent(&sys, Kind::L2, t, 1e3, rf.omega));
}

// ---------------------------------------------------------------------------------------------
// The 1 000-system evaluation.

/// Number of systems (1 000; `KYP_FAMILIES_CASES` overrides it for a quick look).
fn cases() -> u64 {
    std::env::var("KYP_FAMILIES_CASES")
        .ok()
        .and_then(|v| v.trim().parse().ok())
        .unwrap_or(1000)
}

/// Issue 8's soundness properties on 1 000 systems (ids 0..1000, a third per family): no
/// `dissipative` verdict for a supply just past an attained reference (it has a witness), no
/// `dissipative_within` certificate whose η the steady state at the reference frequency
/// refutes, no certified index side beyond that reference, no inverted bracket, no frequency
/// witness the test's own $G(j\omega)$ does not confirm, and no error (CLI status 1) or `no_finite_index` on
/// these stable systems; and issue 8's completeness target, `verify` right at the
/// reference·(1 ± 1e-6) in ≥ 99.9 % of the verdicts and refuting 1e-3 past it in ≥ 99.9 % of
/// the systems. Prints the per-family table.
#[test]
#[ignore = "1 000 systems: run in release (cargo test --release --test kyp_families -- --ignored)"]
fn families_soundness_1000() {
    let (l2, isp, _) = run_range(0..cases());
    let (a, b) = (sum(&l2), sum(&isp));
    assert_eq!(
        a.false_dissipative + b.false_dissipative,
        0,
        "false dissipative"
    );
    assert_eq!(
        a.false_certificate + b.false_certificate,
        0,
        "certified side beyond the reference"
    );
    assert_eq!(a.inverted + b.inverted, 0, "inverted brackets");
    assert_eq!(
        a.unconfirmed_witness + b.unconfirmed_witness,
        0,
        "witnesses the test does not confirm"
    );
    assert_eq!(
        a.errors + b.errors + a.verify_errors + b.verify_errors,
        0,
        "errors (CLI status 1) on stable systems"
    );
    assert_eq!(
        a.no_finite + b.no_finite,
        0,
        "no_finite_index on stable systems"
    );
    // Issue 8's completeness target: `verify` right at the reference·(1 ± 1e-6) in ≥ 99.9 % of
    // the verdicts, and `not_dissipative` 1e-3 past it in ≥ 99.9 % of the systems. Measured
    // 2026-12-17: 2 of 3 352 wrong at (1 ± 1e-6) (two lightly damped ISP supplies 1e-6 inside
    // proved only `dissipative_within`), none at 1e-3. Before the witness proof and the
    // refined hints, 53 were wrong (31 past, 22 inside).
    let misses = a.miss_near + b.miss_near + a.miss_past + b.miss_past;
    let verdicts = 2 * (a.systems + b.systems);
    assert!(
        misses as f64 <= 1e-3 * verdicts as f64,
        "verify wrong at (1 ± 1e-6) in {misses} of {verdicts} verdicts (l2: {} past, {} inside; isp: {} past, {} inside)",
        a.miss_past,
        a.miss_near,
        b.miss_past,
        b.miss_near
    );
    let far = a.miss_far + b.miss_far;
    assert!(
        far as f64 <= 1e-3 * (a.systems + b.systems) as f64,
        "verify not `not_dissipative` at 1e-3 past in {far} of {} systems",
        a.systems + b.systems
    );
}

// ---------------------------------------------------------------------------------------------
// The hard soundness properties on a few fresh systems (default suite).

/// The kinds that apply to `sys` (ISP only for square systems).
fn kinds(sys: &StateSpace) -> Vec<Kind> {
    if sys.n_u() == sys.n_y() {
        vec![Kind::L2, Kind::Isp]
    } else {
        vec![Kind::L2]
    }
}

/// The attained reference alone (no bisection): the scan of [`attained_max`] in level units.
fn attained(sys: &StateSpace, kind: Kind) -> (f64, f64) {
    let (w, s) = attained_max(sys, &|w| score(sys, kind, w));
    (w, if kind == Kind::L2 { s } else { -s })
}

proptest::proptest! {
    #![proptest_config(generators::proptest_config(16, "proptest-regressions/kyp_families.txt"))]

    /// No false `dissipative`: if $\sigma_{\max}(G(j\omega_0)) = \gamma_0$ at a known $\omega_0$,
    /// the supply $\gamma = \gamma_0(1 - 10^{-6})$ has the witness $\omega_0$ ($\gamma^2 I - G^*G
    /// \not\succeq 0$ there), so no storage exists and `verify` must not answer `dissipative`;
    /// likewise for ISP at $\delta = \lambda_{\min}(\operatorname{He} G(j\omega_0)) + 10^{-6}|\cdot|$.
    #[test]
    fn no_dissipative_verdict_past_an_attained_value(id in 0u64..1_000_000) {
        let (fam, sys) = system(id);
        for kind in kinds(&sys) {
            let (w, t0) = attained(&sys, kind);
            let t = match kind { Kind::L2 => t0 * (1.0 - 1e-6), Kind::Isp => t0 + 1e-6 * t0.abs().max(1e-3 * sys.scale()) };
            let v = verify(&sys, &supply(&sys, kind, t), &KypSettings::default()).map_err(|e| proptest::test_runner::TestCaseError::fail(format!("{e}")))?;
            proptest::prop_assert!(!matches!(v, Verdict::Dissipative(_)), "system {id} ({}), {kind:?}: attained {t0:e} at ω = {w:e}, `dissipative` at {t:e}", FAMILIES[fam]);
        }
    }

    /// A certified index side is a proof: the certified $\gamma$ is at least every attained
    /// $\sigma_{\max}(G(j\omega))$, the certified $\delta$ at most every attained
    /// $\lambda_{\min}(\operatorname{He} G(j\omega))$ (relative slack $10^{-10}$ for the test's own
    /// rounding), and no returned bracket has lower > upper.
    #[test]
    fn certified_index_sides_never_beyond_an_attained_value(id in 0u64..1_000_000) {
        let (fam, sys) = system(id);
        for kind in kinds(&sys) {
            let (w, t0) = attained(&sys, kind);
            let ik = if kind == Kind::L2 { IndexKind::L2Gain } else { IndexKind::Isp };
            let ans = index(&sys, &ik, &KypSettings::default());
            if let Ok(ans) = &ans {
                if let Some(b) = ans.bracket() {
                    proptest::prop_assert!(b.lower <= b.upper, "system {id} ({}), {kind:?}: inverted {b:?}", FAMILIES[fam]);
                }
                if let IndexAnswer::Certified(b) = ans {
                    match kind {
                        Kind::L2 => proptest::prop_assert!(b.upper >= t0 * (1.0 - 1e-10), "system {id}: certified γ = {:e} below σ_max = {t0:e} at ω = {w:e}", b.upper),
                        Kind::Isp => proptest::prop_assert!(b.lower <= t0 + 1e-10 * t0.abs().max(1e-3 * sys.scale()), "system {id}: certified δ = {:e} above λ_min(He G) = {t0:e} at ω = {w:e}", b.lower),
                    }
                }
            }
        }
    }

    /// `dissipative_within` is true for the perturbed supply: when `verify` answers it with
    /// $\eta$ for $\gamma$ 1e-6 or 1e-3 below an attained $\sigma_{\max}(G(j\omega_0))$ (a violated
    /// supply), $M(P) \preceq \eta I$ along the steady state $x = (j\omega_0 I - A)^{-1}Bu$ gives
    /// $\Pi(\omega_0) + \eta(I + H^*H) \succeq 0$, which the test checks (likewise ISP).
    #[test]
    fn dissipative_within_holds_at_the_violated_frequency(id in 0u64..1_000_000) {
        let (fam, sys) = system(id);
        for kind in kinds(&sys) {
            let (w, t0) = attained(&sys, kind);
            for rel in [1e-6, 1e-3] {
                let t = match kind { Kind::L2 => t0 * (1.0 - rel), Kind::Isp => t0 + rel * t0.abs().max(1e-3 * sys.scale()) };
                if let Ok(Verdict::DissipativeWithin(c)) = verify(&sys, &supply(&sys, kind, t), &KypSettings::default()) {
                    proptest::prop_assert!(within_consistent(&sys, kind, t, c.eta, w), "system {id} ({}), {kind:?} at {t:e}: η = {:e} refuted at ω = {w:e}", FAMILIES[fam], c.eta);
                }
            }
        }
    }

    /// Every frequency witness is real: when `verify` answers `not_dissipative` with
    /// $(\omega, v)$ for $\gamma$ (resp. $\delta$) 1e-3 past the attained value, the test's own
    /// $G(j\omega)$ confirms $\sigma_{\max}(G(j\omega)) > \gamma$ (resp.
    /// $\lambda_{\min}(\operatorname{He} G(j\omega)) < \delta$).
    #[test]
    fn frequency_witnesses_are_confirmed_by_the_test(id in 0u64..1_000_000) {
        let (fam, sys) = system(id);
        for kind in kinds(&sys) {
            let (_, t0) = attained(&sys, kind);
            let t = match kind { Kind::L2 => t0 * (1.0 - 1e-3), Kind::Isp => t0 + 1e-3 * t0.abs().max(1e-3 * sys.scale()) };
            if let Ok(Verdict::NotDissipative(w)) = verify(&sys, &supply(&sys, kind, t), &KypSettings::default()) {
                proptest::prop_assert!(witness_confirmed(&sys, kind, t, &w) != Some(false), "system {id} ({}), {kind:?} at {t:e}: {w:?}", FAMILIES[fam]);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Regressions: the cases of the 1 000-run (system ids of `system`), deterministic.

/// Verdict of `verify` for system `id` at the accurate reference moved by `rel` (negative:
/// towards infeasible, i.e. γ(1 + rel) for L2 and δ − rel·|δ| for ISP), with the reference.
fn verdict_at(id: u64, kind: Kind, rel: f64) -> (Verdict, Reference, f64) {
    let (_, sys) = system(id);
    let rf = reference(&sys, kind);
    let v = rf.accurate.expect("accurate reference");
    let t = match kind {
        Kind::L2 => v * (1.0 + rel),
        Kind::Isp => v - rel * v.abs().max(1e-3 * sys.scale()),
    };
    (
        verify(&sys, &supply(&sys, kind, t), &KypSettings::default()).unwrap(),
        rf,
        t,
    )
}

/// The cases where the 1 000-run found `verify` incomplete (ids 1, 4, 5, 9, 18, 31) keep the
/// hard properties: the test's own $G(j\omega)$ shows the supply violated at the reference's
/// frequency (so a witness exists), `verify` never answers `dissipative` there, the certified
/// index side is not beyond the attained value, and the bracket contains the accurate reference.
#[test]
fn regression_incomplete_cases_stay_sound() {
    for id in [1u64, 4, 5, 9, 18, 31] {
        let (_, sys) = system(id);
        for kind in kinds(&sys) {
            let rf = reference(&sys, kind);
            let o = evaluate(&sys, kind, &rf);
            assert!(
                !o.false_dissipative
                    && !o.false_certificate
                    && !o.inverted
                    && !o.unconfirmed_witness
                    && o.error.is_none()
                    && !o.excludes_reference,
                "system {id}, {kind:?}: {}",
                o.detail
            );
            // The witness exists: 1e-6 past the attained value, the supply is violated at rf.omega.
            let t = match kind {
                Kind::L2 => rf.attained * (1.0 - 1e-6),
                Kind::Isp => rf.attained + 1e-6 * rf.attained.abs().max(1e-3 * sys.scale()),
            };
            let s = score(&sys, kind, rf.omega);
            assert!(
                if kind == Kind::L2 { s > t } else { -s < t },
                "system {id}, {kind:?}: no witness at ω = {}",
                rf.omega
            );
        }
    }
}

/// System 1 (lightly damped, n = 6, 1 input, 2 outputs, D = 0, ‖G‖∞ = 5500.378099416 at
/// ω = 0.15793): at γ = ‖G‖∞(1 − 1e-3) the supply is violated at that ω by
/// γ² − σ² ≈ −6e4, and `verify` answered, before the witness threshold was made relative to the terms of Π, `dissipative_within` with η = 2.2e-4 (issue 8: should be
/// `not_dissipative`). The library's witness threshold there is
/// 1e-7·‖(Q, S, R)‖·(1 + ‖G(jω)‖_max)²·n_u ≈ 4.6e7, so the Popov eigenvalue −6.0e4 at the
/// peak is not accepted as a witness.
#[test]
fn regression_lightly_damped_l2_refuted_1e3_below_the_gain() {
    let (v, rf, t) = verdict_at(1, Kind::L2, -1e-3);
    assert!(
        matches!(v, Verdict::NotDissipative(_)),
        "γ = {t:e}, reference {rf:?}: {}",
        v.name()
    );
}

/// System 5 (spread, n = 12, SISO, D = 0, ‖G‖∞ = 148.750525421 at ω = 0.010179): at
/// γ = ‖G‖∞(1 − 1e-3) `verify` is `inconclusive` (should be `not_dissipative`): λ_min Π = −44.2 at the
/// peak against the library's witness threshold 49.5.
#[test]
fn regression_spread_l2_refuted_1e3_below_the_gain() {
    let (v, rf, t) = verdict_at(5, Kind::L2, -1e-3);
    assert!(
        matches!(v, Verdict::NotDissipative(_)),
        "γ = {t:e}, reference {rf:?}: {}",
        v.name()
    );
}

/// System 18 (generic, n = 10, 3 inputs, 1 output, D = 0, ‖G‖∞ = 5.854358797728 attained at
/// ω = 0): at γ = ‖G‖∞(1 − 1e-6) `verify` is `inconclusive` (issue 8: `not_dissipative`; the
/// witness is Π(0): λ_min Π(0) = −6.9e-5 against the library's witness threshold 4.1e-4).
#[test]
fn regression_generic_l2_refuted_1e6_below_the_gain() {
    let (v, rf, t) = verdict_at(18, Kind::L2, -1e-6);
    assert!(
        matches!(v, Verdict::NotDissipative(_)),
        "γ = {t:e}, reference {rf:?}: {}",
        v.name()
    );
}

/// System 9 (generic, n = 2, SISO, D ≠ 0, ISP index δ* = −2.3261033359417 attained at ω = 0):
/// at δ = δ* + 1e-6|δ*| `verify` is `inconclusive` (issue 8: `not_dissipative`): λ_min Π(0) = −2.33e-6 against
/// the library's witness threshold 2.57e-6.
#[test]
fn regression_generic_isp_refuted_1e6_past_the_index() {
    let (v, rf, t) = verdict_at(9, Kind::Isp, -1e-6);
    assert!(
        matches!(v, Verdict::NotDissipative(_)),
        "δ = {t:e}, reference {rf:?}: {}",
        v.name()
    );
}

/// Lightly damped systems where `verify`, 1e-6 inside the ISP index (dissipative with a strict
/// margin), answered only `dissipative_within` (issue 8: `dissipative`):
/// - system 4 (n = 8, 2×2, D ≠ 0, δ* = −27833.91675449 at ω = 0.14633, η was 7.4e-9 with
///   max|M(P)| = 2.8e4), fixed by session 6's margin hints;
/// - systems 31 (δ* = −140.50829409 at ω = 0.168943, beside a pole at 0.16911 with
///   ζ = 2.4e-4) and 349 (δ* = −1798.4495768 at ω = 0.115734, pole 0.11566, ζ = 8.2e-4): the
///   least margin lies on a resonance between every sample, found once each lightly damped
///   pole's bracket is searched.
#[test]
fn regression_lightly_damped_isp_proved_1e6_inside_the_index() {
    for id in [4, 31, 349] {
        let (v, rf, t) = verdict_at(id, Kind::Isp, 1e-6);
        assert!(
            matches!(v, Verdict::Dissipative(_)),
            "system {id}, δ = {t:e}, reference {rf:?}: {}",
            v.name()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// OSP on the families.

/// Relative agreement of a certified OSP side with the attained frequency bound where the two
/// must meet (a minimum-phase $G$ with $D$ invertible).
const OSP_RTOL: f64 = 1e-6;

/// The OSP frequency bound at ω, computed here: the largest ε with
/// $\operatorname{He}G - \varepsilon G^*G \succeq 0$, $\lambda_{\min}(L^{-1}\operatorname{He}G\,L^{-*})$
/// for $G^*G = LL^*$ (ω = ∞: $G = D$); `+∞` where $G^*G$ is not definite (no bound from ω).
fn osp_bound_at(sys: &StateSpace, omega: f64) -> f64 {
    let g = if omega.is_infinite() {
        Some(sys.d().map(|v| C::new(v, 0.0)))
    } else {
        g_at(sys, omega)
    };
    let Some(g) = g else { return f64::INFINITY };
    let he = (&g + g.adjoint()) * C::new(0.5, 0.0);
    let Some(chol) = (g.adjoint() * &g).cholesky() else {
        return f64::INFINITY;
    };
    let l = chol.l();
    let left = l.solve_lower_triangular(&he).unwrap();
    let both = l.solve_lower_triangular(&left.adjoint()).unwrap();
    let sym = (&both + both.adjoint()) * C::new(0.5, 0.0);
    sym.symmetric_eigen()
        .eigenvalues
        .iter()
        .fold(f64::INFINITY, |a, v| a.min(*v))
}

/// Largest real part of the eigenvalues of `m` (nalgebra's Schur form, not the library's LAPACK).
fn abscissa(m: DMatrix<f64>) -> f64 {
    schur_eigenvalues(m)
        .unwrap()
        .iter()
        .fold(f64::NEG_INFINITY, |a, z| a.max(z.re))
}

/// The zeros' abscissa, computed here: of $A - BD^{-1}C$ for an invertible $D$, of
/// $A - B(CB)^{-1}CA$ (its nonzero eigenvalues) for $D = 0$ and an invertible $CB$.
fn zero_abscissa(sys: &StateSpace) -> Option<f64> {
    let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
    let invertible = |m: &DMatrix<f64>| {
        let sv = m.singular_values();
        (sv.min() > 1e-6 * sv.max())
            .then(|| m.clone().try_inverse())
            .flatten()
    };
    if d.amax() != 0.0 {
        return invertible(d).map(|di| abscissa(a - b * di * c));
    }
    invertible(&(c * b)).map(|cbi| abscissa(a - b * cbi * (c * a)))
}

/// OSP on the first 400 systems of the families (the square ones): `index` never fails; a
/// bracket's certified side is never above the frequency bound attained here (the index is at
/// most that), and its certificate passes the check again; a "no value" from a right-half-plane zero has one by
/// the zeros computed here; and every minimum-phase system with $D$ invertible (where
/// $G^{-1}$ is stable, so its ISP storages, which are $G$'s OSP storages, are all
/// $P \succeq 0$ and the index is the frequency bound) is certified to [`OSP_RTOL`] of it.
#[test]
fn osp_on_the_families_never_fails_and_meets_its_references() {
    let s = KypSettings::default();
    let (mut certified, mut meets) = (0, 0);
    for id in 0..400 {
        let (_, sys) = system(id);
        if sys.n_u() != sys.n_y() {
            continue;
        }
        let answer =
            index(&sys, &IndexKind::Osp, &s).unwrap_or_else(|e| panic!("system {id}: {e}"));
        let (_, neg) = attained_max(&sys, &|w| -osp_bound_at(&sys, w));
        let sampled = -neg;
        let zeros = zero_abscissa(&sys);
        let min_phase = sys.d().amax() != 0.0 && zeros.is_some_and(|z| z < 0.0);
        match &answer {
            IndexAnswer::Certified(b) | IndexAnswer::Within(b) => {
                let tol = OSP_RTOL * sampled.abs().max(1.0);
                assert!(
                    b.lower <= b.upper && b.lower <= sampled + tol,
                    "system {id}: {b:?} vs {sampled}"
                );
                if let IndexAnswer::Certified(b) = &answer {
                    let supply = osp_supply(sys.n_u(), b.lower);
                    let chk =
                        qsr_sched::kyp::check_certificate(&sys, &supply, &b.certificate.p).unwrap();
                    assert!(chk.accepted, "system {id}: {chk:?}");
                    certified += 1;
                    if min_phase && b.lower >= sampled - tol {
                        meets += 1;
                    }
                }
            }
            IndexAnswer::NoFiniteIndex(no) => {
                let reason = no.to_string();
                if reason.contains("zero dynamics") {
                    assert!(zeros.is_some_and(|z| z > 0.0), "system {id}: {reason}");
                }
                assert!(!min_phase, "system {id}: {reason}");
            }
            other => panic!("system {id}: {other:?}"),
        }
    }
    let min_phase_count = (0..400)
        .map(system)
        .filter(|(_, sys)| sys.n_u() == sys.n_y() && sys.d().amax() != 0.0)
        .filter(|(_, sys)| zero_abscissa(sys).is_some_and(|z| z < 0.0))
        .count();
    assert!(min_phase_count > 0 && meets == min_phase_count, "{meets} of {min_phase_count} minimum-phase systems certified at the frequency bound ({certified} certified)");
}

/// The OSP supply $(-\varepsilon I, \tfrac12 I, 0)$.
fn osp_supply(n: usize, epsilon: f64) -> qsr_sched::SupplyRate {
    let eye = DMatrix::<f64>::identity(n, n);
    qsr_sched::SupplyRate::new(&eye * -epsilon, &eye * 0.5, DMatrix::zeros(n, n)).unwrap()
}

/// How wide the certified brackets are (issue 8 asks each relative width ≤ 1e-9): on the first
/// 300 systems, the share of certified L2 and ISP brackets within 1e-9 of the larger side in
/// absolute value (γ for the gain) is at least 95 % each, and every bracket is ordered. Prints
/// the counts and medians for L2, OSP and ISP (OSP is reported, not asserted: its brackets below an
/// indefinite frequency optimum are wider). Ignored; the README's figures come from
/// `cargo test --release --test kyp_families -- --ignored --exact bracket_widths_300 --nocapture`.
#[test]
#[ignore]
fn bracket_widths_300() {
    for kind in [IndexKind::L2Gain, IndexKind::Osp, IndexKind::Isp] {
        let mut widths = Vec::new();
        for id in 0..300 {
            let (_, sys) = system(id);
            if matches!(kind, IndexKind::Isp) && sys.n_u() != sys.n_y() {
                continue;
            }
            if let Ok(IndexAnswer::Certified(b)) = index(&sys, &kind, &KypSettings::default()) {
                assert!(b.lower <= b.upper, "system {id}: {b:?}");
                let size = b.lower.abs().max(b.upper.abs()).max(f64::MIN_POSITIVE);
                widths.push((b.upper - b.lower) / size);
            }
        }
        widths.sort_by(f64::total_cmp);
        let within = widths.iter().filter(|&&w| w <= 1e-9).count();
        let median = widths.get(widths.len() / 2).copied().unwrap_or(f64::NAN);
        println!(
            "{}: {within} of {} certified brackets within 1e-9, median {median:.2e}",
            kind.name(),
            widths.len()
        );
        if !matches!(kind, IndexKind::Osp) {
            assert!(20 * within >= 19 * widths.len(), "{}", kind.name());
        }
    }
}
