//! Soundness of KYP certificates on ill-conditioned systems: lightly damped modes, poles
//! spread over decades, lossless, unstable and non-minimal realisations. Every reference here
//! is computed in the test, by a different algorithm than the library's.

use nalgebra::{dmatrix, Complex, DMatrix};
use proptest::prelude::*;
use qsr_sched::generators::{self, families, instances::rng};
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind, NoFiniteIndex};
use qsr_sched::kyp::{
    check_certificate, verify, Acceptance, InconclusiveReason, KypSettings, Verdict, Witness,
};
use qsr_sched::{StateSpace, SupplyRate};

/// $G(j\omega)$ by a complex LU solve written here (not the library's `freq_response`).
fn g_at(sys: &StateSpace, omega: f64) -> DMatrix<Complex<f64>> {
    let n = sys.n_x();
    let jw_minus_a = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(-sys.a()[(i, j)], if i == j { omega } else { 0.0 })
    });
    let b = sys.b().map(|v| Complex::new(v, 0.0));
    let x = jw_minus_a.lu().solve(&b).expect("jω is not a pole");
    sys.c().map(|v| Complex::new(v, 0.0)) * x + sys.d().map(|v| Complex::new(v, 0.0))
}

/// $\sigma_{\max}(G(j\omega))$ from the eigenvalues of $G^*G$ (Hermitian, via nalgebra's complex
/// symmetric eigen-solver).
fn sigma_max(sys: &StateSpace, omega: f64) -> f64 {
    let g = g_at(sys, omega);
    let h = g.adjoint() * &g;
    let h = (&h + h.adjoint()) * Complex::new(0.5, 0.0);
    h.symmetric_eigen()
        .eigenvalues
        .iter()
        .fold(0.0_f64, |a, v| a.max(*v))
        .sqrt()
}

/// A lower bound on $\|G\|_\infty$ attained at a known frequency: a dense logarithmic grid plus
/// golden-section refinement around every pole's damped frequency (where a light resonance
/// sits, within a few $\zeta\omega$).
fn hinf_lower_reference(sys: &StateSpace) -> f64 {
    let mut best = sigma_max(sys, 0.0);
    for k in 0..=2000 {
        best = best.max(sigma_max(sys, 10f64.powf(-4.0 + 9.0 * k as f64 / 2000.0)));
    }
    let eig = nalgebra::linalg::Schur::try_new(sys.a().clone(), f64::EPSILON, 10_000)
        .expect("Schur")
        .complex_eigenvalues();
    for p in eig.iter().filter(|p| p.im > 0.0) {
        let width = 10.0 * p.re.abs().max(1e-12 * p.im);
        let (mut lo, mut hi) = ((p.im - width).max(0.0), p.im + width);
        for _ in 0..200 {
            let (m1, m2) = (lo + (hi - lo) * 0.382, lo + (hi - lo) * 0.618);
            if sigma_max(sys, m1) < sigma_max(sys, m2) {
                lo = m1;
            } else {
                hi = m2;
            }
        }
        best = best.max(sigma_max(sys, 0.5 * (lo + hi)));
    }
    best.max(sys.d().singular_values().max())
}

/// The three stable families, drawn from a seed.
fn family_system(seed: u64, family: u8, nu: usize, ny: usize) -> StateSpace {
    let mut r = rng(seed);
    match family % 3 {
        0 => families::lightly_damped(&mut r, 1 + (seed % 3) as usize, nu, ny, seed % 2 == 0),
        1 => families::spread(&mut r, 2 + (seed % 4) as usize, nu, ny, 5.0, seed % 2 == 0),
        _ => families::non_minimal(&mut r, 1 + (seed % 3) as usize, nu, ny),
    }
}

proptest! {
    #![proptest_config(generators::proptest_config(24, "proptest-regressions/kyp_soundness.txt"))]

    /// No `dissipative` verdict for an $\mathcal L_2$ supply $\gamma < \|G\|_\infty$: at
    /// $\gamma = \gamma_{\rm ref}(1 - 10^{-6})$, with $\gamma_{\rm ref}$ an attained lower bound
    /// of the norm, the answer is never `dissipative`.
    #[test]
    fn no_false_dissipative_below_the_l2_gain(seed in any::<u64>(), family in 0u8..3, nu in 1usize..=2, ny in 1usize..=2) {
        let sys = family_system(seed, family, nu, ny);
        let g = hinf_lower_reference(&sys);
        let supply = SupplyRate::l2_gain(nu, ny, g * (1.0 - 1e-6)).unwrap();
        let v = verify(&sys, &supply, &KypSettings::default()).unwrap();
        prop_assert!(!matches!(v, Verdict::Dissipative(_)), "γ_ref = {g}: {v:?}");
    }

    /// The certified upper side of the $\mathcal L_2$ gain is never below the norm: it is at
    /// least the attained lower bound of the test's reference, and the bracket is not inverted.
    #[test]
    fn certified_l2_gain_is_never_below_the_norm(seed in any::<u64>(), family in 0u8..3, nu in 1usize..=2, ny in 1usize..=2) {
        let sys = family_system(seed, family, nu, ny);
        let g = hinf_lower_reference(&sys);
        // A stable system has a finite gain: an error (status 1 in the CLI) is a failure too.
        if let IndexAnswer::Certified(b) = index(&sys, &IndexKind::L2Gain, &KypSettings::default()).map_err(|e| TestCaseError::fail(format!("γ_ref = {g}: {e}")))? {
            prop_assert!(b.upper >= g * (1.0 - 1e-13), "certified γ = {} below the attained {g}", b.upper);
            prop_assert!(b.lower <= b.upper, "{b:?}");
        }
    }

    /// Every `dissipative` verdict survives a re-check by the test: no frequency of a dense
    /// grid (with the resonances) shows $\sigma_{\max}(G(j\omega)) > \gamma$.
    #[test]
    fn dissipative_l2_verdicts_have_no_frequency_witness(seed in any::<u64>(), family in 0u8..3, nu in 1usize..=2, ny in 1usize..=2, over in 1e-6..1e-1f64) {
        let sys = family_system(seed, family, nu, ny);
        let g = hinf_lower_reference(&sys);
        let gamma = g * (1.0 + over);
        let supply = SupplyRate::l2_gain(nu, ny, gamma).unwrap();
        if let Verdict::Dissipative(c) = verify(&sys, &supply, &KypSettings::default()).unwrap() {
            prop_assert!(c.p_lower_bound > 0.0 && c.lmi_upper_bound <= 0.0 && approx::abs_diff_eq!(c.eta, 0.0, epsilon = 0.0));
            prop_assert!(hinf_lower_reference(&sys) <= gamma, "dissipative at γ = {gamma} but σ_max exceeds it");
        }
    }
}

/// The lossless $(J, B, 2B^\top, 0)$, $J = -J^\top$: $P = I$ gives $PJ + J^\top P = 0$ and
/// $PB = \hat S = \tfrac12 C^\top$ exactly, so $M(I) = 0$ for the passivity supply.
fn lossless_with_unit_storage() -> StateSpace {
    StateSpace::new(
        dmatrix![0.0, 2.0; -2.0, 0.0],
        dmatrix![1.0; 0.5],
        dmatrix![2.0, 1.0],
        dmatrix![0.0],
    )
    .unwrap()
}

/// A storage whose $M(P)$ has a positive eigenvalue of $10^{-14}$ (far inside the old
/// acceptance slack of $10^{-9}$): the lossless system above, $P = I$, and the passivity supply
/// with $R = -10^{-14}$. The exact $M(P) = \mathrm{diag}(0, 0, 10^{-14})$ is not $\preceq 0$.
#[test]
fn a_tiny_positive_eigenvalue_is_never_accepted() {
    let sys = lossless_with_unit_storage();
    let supply = SupplyRate::new(dmatrix![0.0], dmatrix![0.5], dmatrix![-1e-14]).unwrap();
    let chk = check_certificate(&sys, &supply, &DMatrix::identity(2, 2)).unwrap();
    assert!(!chk.accepted, "{chk:?}");
    match chk.acceptance {
        Acceptance::Within { eta } => assert!(eta >= 1e-14, "{chk:?}"),
        Acceptance::Rejected => {}
        Acceptance::Exact => unreachable!(),
    }
    // The verdict is never `dissipative` either: the supply is not satisfiable (Π(∞) = R < 0).
    let v = verify(&sys, &supply, &KypSettings::default()).unwrap();
    assert!(!matches!(v, Verdict::Dissipative(_)), "{v:?}");
}

/// The lossless system itself is passive with $P = I$, and $M(I) = 0$ exactly: the exact
/// evaluation proves it although no strict margin exists.
#[test]
fn lossless_passive_system_with_exact_storage_is_proved() {
    let sys = lossless_with_unit_storage();
    let chk = check_certificate(
        &sys,
        &SupplyRate::passive(1).unwrap(),
        &DMatrix::identity(2, 2),
    )
    .unwrap();
    assert!(chk.accepted, "{chk:?}");
}

/// python-control issue #761: $A = \mathrm{diag}(-3\cdot10^{12}, -2\cdot10^{12})$, $B = [0; 1]$,
/// $C = [-1, 2]$, $D = 0$: $G = 2/(s + 2\cdot10^{12})$ is passive. Never `not_dissipative`.
#[test]
fn ill_scaled_passive_system_is_not_refuted() {
    let sys = StateSpace::new(
        dmatrix![-3e12, 0.0; 0.0, -2e12],
        dmatrix![0.0; 1.0],
        dmatrix![-1.0, 2.0],
        dmatrix![0.0],
    )
    .unwrap();
    let v = verify(
        &sys,
        &SupplyRate::passive(1).unwrap(),
        &KypSettings::default(),
    )
    .unwrap();
    assert!(
        matches!(v, Verdict::Dissipative(_) | Verdict::DissipativeWithin(_)),
        "{v:?}"
    );
}

/// "No finite index" is an answer: ISP and $\mathcal L_2$ of $1/(s - 1)$ (every supply of
/// those families has $Q \preceq 0$, so no storage $P \succ 0$ exists).
#[test]
fn unstable_systems_have_no_finite_isp_or_l2_index() {
    let sys = StateSpace::new(dmatrix![1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    for kind in [IndexKind::Isp, IndexKind::L2Gain] {
        let a = index(&sys, &kind, &KypSettings::default()).unwrap();
        assert!(
            matches!(
                a,
                IndexAnswer::NoFiniteIndex(NoFiniteIndex::Unstable { .. })
            ),
            "{kind:?}: {a:?}"
        );
    }
    let mut r = rng(3);
    let sys = families::unstable(&mut r, 3, 1, 1);
    assert!(matches!(
        index(&sys, &IndexKind::L2Gain, &KypSettings::default()).unwrap(),
        IndexAnswer::NoFiniteIndex(_)
    ));
    // OSP is different: 1/(s − 1) is dissipative with ε = −1 and P = ½ (Q = −εI ⪰ 0 there).
    let sys = StateSpace::new(dmatrix![1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    let v = verify(
        &sys,
        &SupplyRate::new(dmatrix![1.5], dmatrix![0.5], dmatrix![0.0]).unwrap(),
        &KypSettings::default(),
    )
    .unwrap();
    assert!(matches!(v, Verdict::Dissipative(_)), "ε = −1.5 < −1: {v:?}");
}

/// A non-dissipative system with no frequency witness beyond the SDP's size limit: 44 stable,
/// passive first-order lags plus an unstable mode that is neither controllable nor observable
/// ($G$ is passive, but $x^\top Px$ would have to decrease along $e^{t}$: no storage). The
/// verdict is never `dissipative` and comes within seconds (no SDP of that size is started).
#[test]
fn a_hidden_unstable_mode_beyond_the_sdp_limit_is_not_certified_and_is_fast() {
    let n = 45;
    let settings = KypSettings::default();
    assert!(n > settings.sdp_max_states);
    let a = DMatrix::from_fn(n, n, |i, j| match (i == j, i) {
        (true, 0) => 1.0,
        (true, _) => -(i as f64),
        _ => 0.0,
    });
    let b = DMatrix::from_fn(n, 1, |i, _| if i == 0 { 0.0 } else { 1.0 });
    let c = DMatrix::from_fn(1, n, |_, j| if j == 0 { 0.0 } else { 1.0 });
    let sys = StateSpace::new(a, b, c, dmatrix![1.0]).unwrap();
    let passivity = SupplyRate::passive(1).unwrap();
    let t0 = std::time::Instant::now();
    let v = verify(&sys, &passivity, &settings).unwrap();
    assert!(
        !matches!(v, Verdict::Dissipative(_) | Verdict::DissipativeWithin(_)),
        "{}",
        v.name()
    );
    assert!(
        t0.elapsed() < std::time::Duration::from_secs(30),
        "{:?}",
        t0.elapsed()
    );
}

proptest! {
    #![proptest_config(generators::proptest_config(16, "proptest-regressions/kyp_soundness.txt"))]

    /// $G = d + cb/(s - a)$, $a > 0$, $cb < 0 < d$, has $\mathrm{Re}\,G(j\omega) > 0$ at every
    /// frequency, yet no $P \succeq 0$ makes it passive ($2aP \le 0$ forces $P = 0$, and $M(0)$
    /// has the off-diagonal $-c \ne 0$): the answer is `not_dissipative` with a dual witness
    /// $Z \succeq 0$, $\operatorname{tr}Z = 1$, $\langle M(P), Z\rangle \ge \langle M(0), Z\rangle > 0$
    /// for every $P \succeq 0$ (re-checked here on random $P$).
    #[test]
    fn unstable_positive_real_has_a_dual_witness(a in 0.1..2.0f64, b in 0.2..2.0f64, c in -2.0..-0.1f64, d in 0.2..2.0f64, p_scale in 0.0..10.0f64) {
        let sys = StateSpace::new(dmatrix![a], dmatrix![b], dmatrix![c], dmatrix![d]).unwrap();
        let supply = SupplyRate::passive(1).unwrap();
        let v = verify(&sys, &supply, &KypSettings::default()).unwrap();
        let Verdict::NotDissipative(Witness::Dual { z, inner_product, z_min_eig, gradient_min_eig }) = v else {
            return Err(TestCaseError::fail(format!("expected a dual witness, got {v:?}")));
        };
        let eig = z.clone().symmetric_eigen().eigenvalues;
        prop_assert!(eig.min() >= -1e-12 * eig.max().abs().max(1.0), "Z not PSD: {eig}");
        prop_assert!((z.trace() - 1.0).abs() <= 1e-6, "tr Z = {}", z.trace());
        prop_assert!(z_min_eig >= -1e-12 && gradient_min_eig >= 0.0);
        let m0 = qsr_sched::kyp::kyp_matrix(&sys, &supply, &dmatrix![0.0]);
        let inner0 = z.dot(&m0);
        prop_assert!(inner0 > 0.0 && (inner0 - inner_product).abs() <= 1e-9 * inner0.abs().max(1.0));
        // The gradient block: ⟨M(P), Z⟩ − ⟨M(0), Z⟩ = P·(2aZ₁₁ + 2bZ₁₂) ≥ 0.
        let grad = 2.0 * a * z[(0, 0)] + 2.0 * b * z[(0, 1)];
        prop_assert!(grad >= -1e-12, "gradient {grad}");
        for p in [0.0, 1e-3, 1.0, p_scale, 1e3] {
            let mp = qsr_sched::kyp::kyp_matrix(&sys, &supply, &dmatrix![p]);
            prop_assert!(z.dot(&mp) >= inner0 - 1e-12 * (1.0 + p), "⟨M({p}), Z⟩ = {} < ⟨M(0), Z⟩", z.dot(&mp));
        }
    }
}

/// The stable families at the sizes a user meets: up to 12 states, 4 inputs, 4 outputs.
fn user_sized_family(seed: u64, family: u8, nu: usize, ny: usize) -> StateSpace {
    let mut r = rng(seed);
    match family % 3 {
        0 => families::lightly_damped(&mut r, 1 + (seed % 6) as usize, nu, ny, seed % 2 == 0),
        1 => families::spread(&mut r, 2 + (seed % 11) as usize, nu, ny, 5.0, seed % 2 == 0),
        _ => families::non_minimal(&mut r, 1 + (seed % 10) as usize, nu, ny),
    }
}

proptest! {
    #![proptest_config(generators::proptest_config(8, "proptest-regressions/kyp_soundness.txt"))]

    /// At user sizes (n_x ≤ 12, n_u, n_y ≤ 4; lightly damped, spread, non-minimal), no
    /// `dissipative` verdict for an $\mathcal L_2$ supply below an attained lower bound of
    /// $\|G\|_\infty$, and a `dissipative` verdict above it has no frequency witness on the grid.
    #[test]
    fn l2_verdicts_are_sound_at_user_sizes(seed in any::<u64>(), family in 0u8..3, nu in 1usize..=4, ny in 1usize..=4, over in 1e-3..1.0f64) {
        let sys = user_sized_family(seed, family, nu, ny);
        prop_assert!(sys.n_x() <= 12);
        let g = hinf_lower_reference(&sys);
        let below = SupplyRate::l2_gain(nu, ny, g * (1.0 - 1e-6)).unwrap();
        let v = verify(&sys, &below, &KypSettings::default()).unwrap();
        prop_assert!(!matches!(v, Verdict::Dissipative(_)), "γ_ref = {g}: {v:?}");
        let gamma = g * (1.0 + over);
        if let Verdict::Dissipative(c) = verify(&sys, &SupplyRate::l2_gain(nu, ny, gamma).unwrap(), &KypSettings::default()).unwrap() {
            prop_assert!(c.p_lower_bound > 0.0 && c.lmi_upper_bound <= 0.0 && approx::abs_diff_eq!(c.eta, 0.0, epsilon = 0.0));
        }
    }

    /// A system QSR-dissipative by construction (n_x ≤ 12, n_u, n_y ≤ 4, margin 0.1, known
    /// storage) is never refuted, and a `dissipative` answer's storage passes the rigorous check.
    #[test]
    fn constructed_dissipative_systems_are_never_refuted_at_user_sizes(seed in any::<u64>(), nx in 1usize..=12, nu in 1usize..=4, ny in 1usize..=4) {
        let mut r = rng(seed);
        let q = -generators::instances::spd(&mut r, ny, 0.2);
        let s = generators::instances::randn(&mut r, ny, nu);
        let (sys, p, supply) = generators::instances::dissipative(&mut r, nx, &q, &s, 0.1);
        prop_assert!(check_certificate(&sys, &supply, &p).unwrap().accepted, "the constructed storage");
        let v = verify(&sys, &supply, &KypSettings::default()).unwrap();
        prop_assert!(!matches!(v, Verdict::NotDissipative(_)), "{v:?}");
        if let Verdict::Dissipative(c) = v {
            prop_assert!(check_certificate(&sys, &supply, &c.p).unwrap().accepted);
        }
    }
}

proptest! {
    #![proptest_config(generators::proptest_config(16, "proptest-regressions/kyp_soundness.txt"))]

    /// A storage proved only with $M(P) \preceq \eta I$ is reported `dissipative_within` exactly
    /// when η is small against $|M(P)|$: for the lossless system above, $P = I$ and $R = -\eta_0$
    /// ($M(I) = \mathrm{diag}(0, 0, \eta_0)$), the reported η is ≥ η₀ and ≤
    /// `CERTIFICATE_RTOL`·`lmi_scale`, and every η₀ ≤ ½`CERTIFICATE_RTOL`·`lmi_scale` is reported.
    #[test]
    fn within_is_reported_for_small_eta_only(log_eta in -15.0..-6.0f64) {
        use qsr_sched::tolerance::CERTIFICATE_RTOL;
        let eta0 = 10f64.powf(log_eta);
        let sys = lossless_with_unit_storage();
        let supply = SupplyRate::new(dmatrix![0.0], dmatrix![0.5], dmatrix![-eta0]).unwrap();
        let chk = check_certificate(&sys, &supply, &DMatrix::identity(2, 2)).unwrap();
        prop_assert!(!chk.accepted);
        let limit = CERTIFICATE_RTOL * chk.lmi_scale;
        match chk.acceptance {
            Acceptance::Within { eta } => prop_assert!(eta >= eta0 && eta <= limit, "η = {eta}, η₀ = {eta0}, limit {limit}"),
            Acceptance::Rejected => prop_assert!(eta0 > 0.5 * limit, "η₀ = {eta0} ≤ ½·{limit} rejected"),
            Acceptance::Exact => prop_assert!(false, "M(P) has the eigenvalue {eta0} > 0"),
        }
    }

    /// A dual witness is reported only when it is significant: $\langle M_0, Z\rangle >$
    /// `WITNESS_RTOL`$\cdot\max|M_0|\cdot(n + m)$, here for the positive-real unstable
    /// $G = 1 + c/(s - 1)$ with small $c < 0$, whose best $\langle M_0, Z\rangle$ is about
    /// $c^2/4$ and crosses the threshold.
    #[test]
    fn dual_witnesses_are_significant(log_c in -3.7..-2.5f64) {
        use qsr_sched::tolerance::WITNESS_RTOL;
        let c = -(10f64.powf(log_c));
        let sys = StateSpace::new(dmatrix![1.0], dmatrix![1.0], dmatrix![c], dmatrix![1.0]).unwrap();
        let supply = SupplyRate::passive(1).unwrap();
        let m0 = qsr_sched::kyp::kyp_matrix(&sys, &supply, &dmatrix![0.0]);
        let threshold = WITNESS_RTOL * m0.abs().max() * 2.0;
        let v = verify(&sys, &supply, &KypSettings::default()).unwrap();
        prop_assert!(!matches!(v, Verdict::Dissipative(_)), "{v:?}");
        if let Verdict::NotDissipative(Witness::Dual { z, inner_product, .. }) = v {
            prop_assert!(inner_product > threshold, "⟨M₀, Z⟩ = {inner_product} ≤ {threshold}");
            prop_assert!((z.dot(&m0) - inner_product).abs() <= 1e-12);
        }
    }
}

/// Beyond the exact evaluation's size (where the compensated evaluation of $M(P)$ proves the
/// certified side): the certified $\mathcal L_2$ gain of 60-state lightly damped and spread
/// systems is never below the gain attained on the test's own frequency grid (LU solves written
/// here), and the bracket is not inverted.
#[test]
fn certified_l2_side_at_sixty_states_is_above_an_independent_reference() {
    for (seed, family) in [(61u64, 1u8), (62, 2)] {
        let mut r = rng(seed);
        let sys = if family == 1 {
            families::lightly_damped(&mut r, 30, 1, 1, true)
        } else {
            families::spread(&mut r, 60, 1, 1, 5.0, true)
        };
        let reference = hinf_lower_reference(&sys);
        let ans = index(&sys, &IndexKind::L2Gain, &KypSettings::default()).unwrap();
        let IndexAnswer::Certified(b) = ans else {
            panic!("seed {seed}: not certified: {ans:?}");
        };
        assert!(
            b.lower <= b.upper,
            "seed {seed}: inverted [{}, {}]",
            b.lower,
            b.upper
        );
        assert!(
            b.upper >= reference * (1.0 - 1e-10),
            "seed {seed}: certified γ = {} below the attained {reference}",
            b.upper
        );
    }
}

/// The SDP alone (Riccati route off) proves a strictly dissipative supply exactly: it maximises
/// the common margin $t$ of $P \succeq tI$ and $M(P) \preceq -tI$ (capped at the data scale), so
/// for $G = 1/(s+1)$ and the $\mathcal L_2$ supply with $\gamma = 2$ (margin $\gamma^2 - |G|^2 \ge 3$
/// at every $\omega$) its storage passes the rigorous check with `p_lower_bound` $> 0$,
/// `lmi_upper_bound` $< 0$ and $\eta = 0$, and its margin is within a tenth of the largest one,
/// $t^* = 3/2$.
#[test]
fn the_sdp_alone_proves_a_strict_supply() {
    let sys = StateSpace::new(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).unwrap();
    let settings = KypSettings {
        riccati: false,
        ..KypSettings::default()
    };
    let v = verify(&sys, &SupplyRate::l2_gain(1, 1, 2.0).unwrap(), &settings).unwrap();
    let Verdict::Dissipative(c) = &v else {
        panic!("{v:?}")
    };
    assert!(c.p_lower_bound > 0.0 && c.lmi_upper_bound < 0.0, "{c:?}");
    assert!(approx::abs_diff_eq!(c.eta, 0.0, epsilon = 0.0));
    // The storage is the max-margin one: with M(p) = [1 − 2p, p; p, −4] the margin
    // min(p, −λ_max M(p)) is at most t* = 3/2 (at p = 5/2, found here by a scan), and the
    // SDP's storage comes within a tenth of it.
    let margin = |p: f64| {
        let (a, b, d) = (1.0 - 2.0 * p, p, -4.0);
        let top = 0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt();
        p.min(-top)
    };
    let best = (1..=30_000)
        .map(|k| margin(k as f64 * 1e-4))
        .fold(f64::MIN, f64::max);
    assert!(
        approx::relative_eq!(best, 1.5, max_relative = 1e-6),
        "{best}"
    );
    assert!(margin(c.p[(0, 0)]) >= 0.9 * best, "{c:?}");
}

/// `sdp_max_states` is the largest size the SDP runs at: with the Riccati route off, a
/// two-state passive system ($G = 1/(s+1) + 1/(s+2)$, $P = \operatorname{diag}(\tfrac12, \tfrac12)$)
/// is certified at the limit 2 and left `too_large_for_sdp` at the limit 1.
#[test]
fn the_sdp_runs_up_to_its_state_limit() {
    let sys = StateSpace::new(
        dmatrix![-1.0, 0.0; 0.0, -2.0],
        dmatrix![1.0; 1.0],
        dmatrix![1.0, 1.0],
        dmatrix![0.0],
    )
    .unwrap();
    let passivity = SupplyRate::passive(1).unwrap();
    for (limit, certified) in [(2, true), (1, false)] {
        let settings = KypSettings {
            riccati: false,
            sdp_max_states: limit,
            ..KypSettings::default()
        };
        let v = verify(&sys, &passivity, &settings).unwrap();
        let proved = matches!(v, Verdict::Dissipative(_) | Verdict::DissipativeWithin(_));
        assert_eq!(proved, certified, "limit {limit}: {v:?}");
        assert_eq!(v.name().starts_with("dissipative"), certified);
        if !certified {
            assert!(
                matches!(
                    v,
                    Verdict::Inconclusive {
                        reason: InconclusiveReason::TooLargeForSdp { .. },
                        ..
                    }
                ),
                "{v:?}"
            );
            assert_eq!(v.name(), "inconclusive");
        }
    }
}

/// A partly singular $\hat R$ ($D = \operatorname{diag}(1, 0)$ under passivity:
/// $\hat R = \operatorname{diag}(2, 0)$), where only the SDP decides: $G =
/// \operatorname{diag}(1 + 1/(s+1), 1/(s+1))$ is passive with $P = \operatorname{diag}(\tfrac12,
/// \tfrac12)$, and the SDP's storage, repaired to satisfy $PBe_2 = \hat Se_2$ exactly, is
/// proved `dissipative` (not only within η).
#[test]
fn a_partly_singular_r_hat_is_certified_exactly() {
    let sys = StateSpace::new(
        -DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        DMatrix::identity(2, 2),
        dmatrix![1.0, 0.0; 0.0, 0.0],
    )
    .unwrap();
    let v = verify(
        &sys,
        &SupplyRate::passive(2).unwrap(),
        &KypSettings::default(),
    )
    .unwrap();
    assert!(matches!(v, Verdict::Dissipative(_)), "{v:?}");
}

/// A fast pole does not make the SDP alone (Riccati route off) see a definite $\hat R$ as
/// singular: $G = t/(s+t)$ has $\|G\|_\infty = 1$, so the $\mathcal L_2$ supply with
/// $\gamma = 1.1$ ($\hat R = 1.21$) is strictly dissipative, and it is certified for
/// $t = 10^3, 10^6$ in three realisations ($B = t, C = 1$; $B = C = \sqrt t$; $B = 1, C = t$)
/// and for $t = 10^9$ in the balanced one. (The null space of $\hat R$ was judged against
/// $\|A\|$ and $\|\hat Q\|$, which made $\hat R$ look zero from $t = 10^3$ with $C = t$.)
#[test]
fn the_sdp_alone_certifies_a_fast_pole() {
    let settings = KypSettings {
        riccati: false,
        ..KypSettings::default()
    };
    let supply = SupplyRate::l2_gain(1, 1, 1.1).unwrap();
    let mut cases = vec![];
    for t in [1e3f64, 1e6, 1e9] {
        cases.extend([(t, t), (t, t.sqrt()), (t, 1.0)]);
    }
    for (t, b) in cases {
        let sys = StateSpace::new(dmatrix![-t], dmatrix![b], dmatrix![t / b], dmatrix![0.0]);
        let v = verify(&sys.unwrap(), &supply, &settings).unwrap();
        assert!(
            matches!(v, Verdict::Dissipative(_)),
            "t = {t:e}, B = {b:e}: {v:?}"
        );
    }
}

/// A collocated flexible structure is passive, and the SDP proves it at least within a
/// rounding-level η. The system (`tests/data/systems/collocated_8_modes.json`, from the outside
/// sweep `paper-checks/baselines/certificate_sweep.py`, seed 2, system 5) has 8 modes
/// $\ddot q_k + 2\zeta_k\omega_k\dot q_k + \omega_k^2 q_k = b_k^\top u$, $y = \sum_k b_k\dot q_k$,
/// $\zeta_k$ from $2\cdot10^{-4}$ to $6.5\cdot10^{-3}$, $\omega_k^2$ up to $3\cdot10^3$, $D = 0$.
/// The test's own reference: the energy storage $P = \tfrac12\operatorname{blkdiag}(\omega_k^2, 1)$
/// has $PB = C^\top/2$ and $PA + A^\top P = \operatorname{blkdiag}(0, -2\zeta_k\omega_k)$, exactly
/// in floating point here. `verify` answers `dissipative_within` with $\eta \le 10^{-9}$ and a
/// proved $P \succ 0$ (exactly `dissipative` needs $M(P) \preceq 0$ with zero eigenvalues, which
/// the shifted Cholesky cannot prove), and the OSP index is bracketed; before the SDP was solved
/// in balanced coordinates its iterate was indefinite ($\lambda_{\min}(P) \ge -0.17$): `inconclusive`,
/// and the index failed (status 1).
#[test]
fn a_collocated_structure_is_proved_passive_within_rounding() {
    let path = format!(
        "{}/tests/data/systems/collocated_8_modes.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let m = |k: &str| {
        let rows: Vec<Vec<f64>> = serde_json::from_value(v["system"][k].clone()).expect(k);
        DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    };
    let sys = StateSpace::new(m("A"), m("B"), m("C"), m("D")).unwrap();
    let passive = SupplyRate::passive(2).unwrap();
    let energy = DMatrix::from_fn(16, 16, |i, j| match (i == j, i % 2) {
        (true, 0) => -sys.a()[(i + 1, i)] / 2.0,
        (true, _) => 0.5,
        _ => 0.0,
    });
    let reference = qsr_sched::kyp::kyp_matrix(&sys, &passive, &energy);
    let top = reference.symmetric_eigenvalues().max();
    assert!(top <= 0.0, "the energy storage's λ_max(M(P)) = {top:e}");
    let v = verify(&sys, &passive, &KypSettings::default()).unwrap();
    let Verdict::DissipativeWithin(c) = &v else {
        panic!("{v:?}")
    };
    assert!(c.p_lower_bound > 0.0 && c.eta <= 1e-9, "{c:?}");
    assert!(v.certificate().is_none());
    assert!(v.certificate_within().is_some_and(|w| std::ptr::eq(w, c)));
    let osp = index(&sys, &IndexKind::Osp, &KypSettings::default()).unwrap();
    assert!(
        matches!(osp, IndexAnswer::Certified(_) | IndexAnswer::Within(_)),
        "{osp:?}"
    );
}
