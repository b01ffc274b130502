//! KYP certificates and best indices: exact answers worked out by hand, and property tests.

use approx::relative_eq;
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;
use qsr_sched::generators;
use qsr_sched::kyp::hinf::hinf_norm;
use qsr_sched::kyp::indices::{
    index, CertifiedSide, IndexAnswer, IndexBracket, IndexKind, NoFiniteIndex,
};
use qsr_sched::kyp::{
    check_certificate, popov_matrix, verify, KypError, KypSettings, Verdict, Witness,
};
use qsr_sched::{StateSpace, SupplyRate};

/// Relative agreement demanded of an index against its closed form.
const INDEX_RTOL: f64 = 1e-6;

pub(crate) fn ss(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> StateSpace {
    StateSpace::new(a, b, c, d).unwrap()
}

/// $G(s) = 1/(s+1)$.
fn first_order_lag() -> StateSpace {
    ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0])
}

/// $m\ddot x + b\dot x + kx = u$, $y = \dot x$: $G(s) = s/(ms^2 + bs + k)$ with m = 2, b = 0.5, k = 3.
fn mass_spring_damper() -> StateSpace {
    let (m, b, k) = (2.0, 0.5, 3.0);
    ss(
        dmatrix![0.0, 1.0; -k / m, -b / m],
        dmatrix![0.0; 1.0 / m],
        dmatrix![0.0, 1.0],
        dmatrix![0.0],
    )
}

/// Lossless oscillator plus feedthrough: $G(s) = d + s/(s^2 + 1)$, d = 0.3.
fn lossless_plus_feedthrough() -> StateSpace {
    ss(
        dmatrix![0.0, 1.0; -1.0, 0.0],
        dmatrix![0.0; 1.0],
        dmatrix![0.0, 1.0],
        dmatrix![0.3],
    )
}

/// Non-square (one input, two outputs): $G(s) = [1/(s+1);\ 2/(s+2)]$.
fn non_square() -> StateSpace {
    ss(
        dmatrix![-1.0, 0.0; 0.0, -2.0],
        dmatrix![1.0; 1.0],
        dmatrix![1.0, 0.0; 0.0, 2.0],
        dmatrix![0.0; 0.0],
    )
}

/// The bracket of an index whose certified side is proved exactly (panics otherwise).
pub(crate) fn certified(sys: &StateSpace, kind: &IndexKind) -> IndexBracket {
    match index(sys, kind, &KypSettings::default()).unwrap() {
        IndexAnswer::Certified(b) => b,
        other => panic!("expected an exactly certified {kind:?} index, got {other:?}"),
    }
}

/// The bracket of an index provable only within η (Popov function singular at some frequency).
fn within(sys: &StateSpace, kind: &IndexKind) -> IndexBracket {
    match index(sys, kind, &KypSettings::default()).unwrap() {
        IndexAnswer::Within(b) => b,
        other => panic!("expected a {kind:?} index provable only within η, got {other:?}"),
    }
}

pub(crate) fn bracket_contains(lower: f64, upper: f64, exact: f64) -> bool {
    let tol = INDEX_RTOL * exact.abs().max(1e-12);
    lower <= exact + tol && upper >= exact - tol && (upper - lower) <= 2.0 * tol + 1e-12
}

/// The first back-off is $5\cdot10^{-10}$ of the *reported* index: for $1/(s+1)$ the certified
/// gain is $\sqrt{1 + 10^{-9}} \approx 1 + 5\cdot10^{-10}$ (the back-off doubled in
/// $\theta = \gamma^2$), and for $(s + 1/4)/(s + 1)$ the certified ISP index is
/// $\delta(1 - 5\cdot10^{-10})$ with $\delta = 1/4$; each within the level set's $10^{-10}$ of
/// that, so each bracket is narrower than issue 8's $10^{-9}$.
#[test]
fn the_first_back_off_is_half_a_nanounit_of_the_reported_index() {
    let gain = certified(&first_order_lag(), &IndexKind::L2Gain);
    let isp = certified(
        &ss(
            dmatrix![-1.0],
            dmatrix![1.0],
            dmatrix![-0.75],
            dmatrix![1.0],
        ),
        &IndexKind::Isp,
    );
    for (b, exact, sign) in [(&gain, 1.0, 1.0), (&isp, 0.25, -1.0)] {
        let offset = sign * (b.value - exact) / exact;
        assert!((4e-10..=6e-10).contains(&offset), "{b:?}: {offset:e}");
        assert!((b.upper - b.lower) / exact <= 1e-9, "{b:?}");
    }
}

#[test]
fn first_order_lag_indices() {
    let sys = first_order_lag();
    // He G(jω) = |G(jω)|² = 1/(1+ω²): OSP ε = 1 exactly (the ratio is 1 at every ω).
    let osp = certified(&sys, &IndexKind::Osp);
    assert!(bracket_contains(osp.lower, osp.upper, 1.0), "{osp:?}");
    assert_eq!(osp.certified_side, CertifiedSide::Lower);
    // min_ω He G(jω) = 0 (as ω → ∞): ISP δ = 0.
    let isp = certified(&sys, &IndexKind::Isp);
    assert!(
        isp.lower <= 1e-6 && isp.upper >= -1e-9 && isp.upper <= 1e-6,
        "{isp:?}"
    );
    // ‖G‖∞ = |G(0)| = 1.
    let l2 = certified(&sys, &IndexKind::L2Gain);
    assert!(bracket_contains(l2.lower, l2.upper, 1.0), "{l2:?}");
    // G(jω) lies on the circle of centre ½ and radius ½: conic radius about c = ½ is ½.
    let conic = certified(&sys, &IndexKind::Conic { center: 0.5 });
    assert!(bracket_contains(conic.lower, conic.upper, 0.5), "{conic:?}");
}

/// The conic radius does not depend on how far the centre is from the origin: $9.5 + 1/(s+1)$
/// lies on the circle of centre 10 and radius ½, and its bracket about $c = 10$ holds ½ as
/// tightly as that of $1/(s+1)$ about ½ (the family's parameter is $r^2$, whatever $c$).
#[test]
fn the_conic_radius_about_a_far_centre_is_as_tight() {
    let lag = first_order_lag();
    let shifted = ss(
        lag.a().clone(),
        lag.b().clone(),
        lag.c().clone(),
        dmatrix![9.5],
    );
    let conic = certified(&shifted, &IndexKind::Conic { center: 10.0 });
    assert!(bracket_contains(conic.lower, conic.upper, 0.5), "{conic:?}");
}

#[test]
fn mass_spring_damper_indices() {
    let sys = mass_spring_damper();
    // He G / |G|² = b at every ω: OSP ε = b = 0.5. G(0) = 0, so Π_ε(0) = 0 for every ε: the
    // KYP matrix is singular for every storage and floating point can prove it only within η.
    let osp = within(&sys, &IndexKind::Osp);
    assert!(
        bracket_contains(osp.lower, osp.upper, 0.5) && osp.certificate.eta > 0.0,
        "{osp:?}"
    );
    // |G(jω)| peaks at ω = √(k/m) with value 1/b = 2.
    let l2 = certified(&sys, &IndexKind::L2Gain);
    assert!(bracket_contains(l2.lower, l2.upper, 2.0), "{l2:?}");
    let h = hinf_norm(&sys).unwrap();
    assert!(
        relative_eq!(h.lower, 2.0, epsilon = 1e-12, max_relative = 1e-8),
        "{h:?}"
    );
    assert!(
        relative_eq!(
            h.omega_peak,
            (1.5f64).sqrt(),
            epsilon = 1e-12,
            max_relative = 1e-4
        ),
        "{h:?}"
    );
}

#[test]
fn lossless_system_isp_index_is_the_feedthrough() {
    let s = KypSettings::default();
    let sys = lossless_plus_feedthrough();
    // He G(jω) = d for every ω (the oscillator is lossless): ISP δ = d = 0.3, provable only
    // within η (Π_δ ≡ 0 at δ = d, and every storage has M(P) singular in the lossless mode).
    let isp = within(&sys, &IndexKind::Isp);
    assert!(bracket_contains(isp.lower, isp.upper, 0.3), "{isp:?}");
    // Every back-off is provable only within η; the one reported is the smallest (1e-9 of δ*,
    // tried first), not one of the larger steps tried after it.
    assert!((isp.value - 0.3).abs() <= 2e-9 * 0.3, "{isp:?}");
    // It is passive, but no storage makes M(P) ⪯ 0 provable in floating point in the
    // oscillator's lossless directions: the honest answer is `dissipative_within` a tiny η.
    match verify(&sys, &SupplyRate::passive(1).unwrap(), &s).unwrap() {
        Verdict::DissipativeWithin(c) => assert!(
            c.p_lower_bound > 0.0 && c.eta > 0.0 && c.eta <= 1e-8 && c.lmi_upper_bound <= c.eta,
            "{c:?}"
        ),
        other => panic!("lossless + d > 0 is passive, provable only within η: {other:?}"),
    }
    // A pole on the imaginary axis: the L2 gain is infinite (an answer, not an error).
    assert!(matches!(
        index(&sys, &IndexKind::L2Gain, &s),
        Ok(IndexAnswer::NoFiniteIndex(
            NoFiniteIndex::ImaginaryAxisPoles { .. }
        ))
    ));
}

/// A non-minimal realisation of $1/(s + 1)$ with a decoupled integrator or a decoupled
/// oscillator (poles on the axis, neither controllable nor observable) has the finite
/// $\mathcal L_2$ gain 1, certified by a storage $P \succ 0$ (the decoupled modes cost nothing
/// in $A^\top P + PA$): not "no finite index". A controllable and observable integrator or
/// oscillator has none.
#[test]
fn a_decoupled_mode_on_the_axis_does_not_hide_a_finite_gain() {
    let lag_with = |a0: DMatrix<f64>| {
        let k = a0.nrows();
        let mut a = DMatrix::zeros(k + 1, k + 1);
        a.view_mut((0, 0), (k, k)).copy_from(&a0);
        a[(k, k)] = -1.0;
        let mut b = DMatrix::zeros(k + 1, 1);
        b[(k, 0)] = 1.0;
        ss(a, b.clone(), b.transpose(), dmatrix![0.0])
    };
    for a0 in [dmatrix![0.0], dmatrix![0.0, 1.0; -1.0, 0.0]] {
        let sys = lag_with(a0.clone());
        let b = match index(&sys, &IndexKind::L2Gain, &KypSettings::default()).unwrap() {
            IndexAnswer::Certified(b) => b,
            other => panic!("{a0}: expected a certified gain, got {other:?}"),
        };
        assert!(b.lower <= 1.0 + 1e-12 && b.upper >= 1.0 - 1e-12, "{b:?}");
        assert!(b.upper - b.lower <= 1e-6, "{b:?}");
        let k = a0.nrows();
        let coupled = ss(
            a0,
            DMatrix::from_element(k, 1, 1.0),
            DMatrix::from_element(1, k, 1.0),
            dmatrix![0.0],
        );
        assert!(
            matches!(
                index(&coupled, &IndexKind::L2Gain, &KypSettings::default()),
                Ok(IndexAnswer::NoFiniteIndex(
                    NoFiniteIndex::ImaginaryAxisPoles { .. }
                ))
            ),
            "{coupled:?}"
        );
    }
}

#[test]
fn non_square_l2_gain() {
    let s = KypSettings::default();
    let sys = non_square();
    // |G(jω)|² = 1/(1+ω²) + 4/(4+ω²) is largest at ω = 0: ‖G‖∞ = √2.
    let l2 = certified(&sys, &IndexKind::L2Gain);
    assert!(bracket_contains(l2.lower, l2.upper, 2f64.sqrt()), "{l2:?}");
    // OSP needs a square system.
    assert!(matches!(
        index(&sys, &IndexKind::Osp, &s),
        Err(KypError::Parameter { .. })
    ));
}

#[test]
fn strictly_proper_passive_system_is_certified_not_inconclusive() {
    // D = 0 and R = 0: R̂ = 0, so PB = ½Cᵀ is forced. 1/(s+1) is comfortably OSP.
    let sys = first_order_lag();
    let v = verify(
        &sys,
        &SupplyRate::passive(1).unwrap(),
        &KypSettings::default(),
    )
    .unwrap();
    let c = v.certificate().expect("passive, proved exactly");
    // The proof goes through P + Δ with PB = ½Cᵀ exact and a tiny Δ.
    assert!(
        approx::abs_diff_eq!(c.eta, 0.0, epsilon = 0.0)
            && c.p_lower_bound > 0.0
            && c.correction <= 1e-9,
        "{c:?}"
    );
}

#[test]
fn not_passive_system_gets_a_checkable_frequency_witness() {
    // G(s) = (1 − s)/(s + 1)²... realised with a right-half-plane zero: not passive.
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, -2.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, -1.0],
        dmatrix![0.0],
    );
    let supply = SupplyRate::passive(1).unwrap();
    match verify(&sys, &supply, &KypSettings::default()).unwrap() {
        Verdict::NotDissipative(Witness::Frequency {
            omega, eigenvalue, ..
        }) => {
            // Re-check the witness from the frequency alone.
            let pi = popov_matrix(&sys, &supply, omega).unwrap();
            assert!(pi[(0, 0)].re < 0.0 && eigenvalue < 0.0);
        }
        other => panic!("expected a frequency witness, got {other:?}"),
    }
}

#[test]
fn imaginary_axis_zero_is_handled_by_the_lmi() {
    // G(s) = s/(s+1): a zero at s = 0. He G(jω) = ω²/(1+ω²) vanishes at ω = 0 and
    // |G|² = He G, so it is OSP with ε = 1 although G(0) = 0 — provable only within η, since
    // Π_ε(0) = 0 makes M(P) singular for every storage.
    let sys = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![-1.0], dmatrix![1.0]);
    let osp = within(&sys, &IndexKind::Osp);
    assert!(bracket_contains(osp.lower, osp.upper, 1.0), "{osp:?}");
}

#[test]
fn zero_at_infinity_relative_degree_two_is_not_passive() {
    // G(s) = 1/(s+1)²: relative degree 2, phase below −90° at high frequency: not passive.
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, -2.0],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    let v = verify(
        &sys,
        &SupplyRate::passive(1).unwrap(),
        &KypSettings::default(),
    )
    .unwrap();
    assert!(matches!(v, Verdict::NotDissipative(_)), "{v:?}");
}

proptest! {
    #![proptest_config(generators::proptest_config(24, "proptest-regressions/kyp.txt"))]

    /// Every certificate passes the independent check, and no negative Popov eigenvalue shows
    /// on a frequency grid for a certified system.
    #[test]
    fn certificates_pass_the_independent_check(
        inst in (1usize..=5, 1usize..=3, 1usize..=3).prop_flat_map(|(n, nu, ny)| generators::dissipative_instance(n, nu, ny)),
    ) {
        let chk = check_certificate(&inst.system, &inst.supply, &inst.certificate.p).unwrap();
        prop_assert!(chk.accepted, "{chk:?}");
        for k in 0..50 {
            let w = 10f64.powf(-3.0 + 6.0 * k as f64 / 49.0);
            let pi = popov_matrix(&inst.system, &inst.supply, w).unwrap();
            let emb = qsr_sched::kyp::popov::hermitian_min_eigenvalue(&pi);
            prop_assert!(emb >= -1e-9 * inst.supply.scale() * (1.0 + w.recip()).min(1e3), "ω = {w}: λ_min Π = {emb}");
        }
    }

    /// An OSP system with index ε has L2 gain ≤ 1/ε.
    #[test]
    fn osp_index_bounds_the_l2_gain(sys in (1usize..=4, 1usize..=3).prop_flat_map(|(n, m)| generators::passive_system(n, m, true))) {
        let s = KypSettings::default();
        let osp = index(&sys, &IndexKind::Osp, &s).unwrap().bracket().cloned().expect("finite OSP index");
        let l2 = index(&sys, &IndexKind::L2Gain, &s).unwrap().certified().cloned().expect("certified L2 gain");
        prop_assert!(osp.lower > 0.0);
        prop_assert!(l2.lower <= 1.0 / osp.lower * (1.0 + 1e-7), "γ = {} > 1/ε = {}", l2.lower, 1.0 / osp.lower);
    }

    /// The certified L2 gain (the storage proved at the backed-off level) agrees to 1e-6 relative
    /// with `hinf_norm` (the level set alone, no storage); the independent references are in
    /// `tests/core/kyp_soundness.rs` and `tests/kyp_families.rs`.
    #[test]
    fn lmi_and_hamiltonian_l2_gains_agree(sys in (1usize..=5, 1usize..=3, 1usize..=3).prop_flat_map(|(n, nu, ny)| generators::stable_system(n, nu, ny))) {
        let l2 = certified(&sys, &IndexKind::L2Gain);
        let h = hinf_norm(&sys).unwrap();
        prop_assert!(relative_eq!(l2.upper, h.lower, epsilon = 1e-12, max_relative = 1e-6), "LMI {} vs Hamiltonian {}", l2.upper, h.lower);
    }
}

/// Shrunk by proptest (H∞ iteration): the peak sits at ω = ∞ (σ_max(D) = ‖G‖∞), where the
/// Hamiltonian is ill-conditioned just above the norm.
#[test]
fn hinf_peak_at_infinity_regression() {
    let a = DMatrix::from_vec(
        3,
        3,
        vec![
            -0.49272703720303107,
            -1.3965965895665735,
            0.2278477620273588,
            1.3965965895665735,
            -1.4551092356142168,
            -0.6991378963496011,
            -0.2278477620273588,
            -0.6991378963496011,
            -1.5233563110659538,
        ],
    );
    let b = DMatrix::from_vec(
        3,
        2,
        vec![0.0, 0.6342658561926363, 0.7975000418079778, 0.0, 0.0, 0.0],
    );
    let c = DMatrix::from_vec(
        3,
        3,
        vec![0.0, 0.0, 0.0, 0.9932515484492065, 0.0, 0.0, 0.0, 0.0, 0.0],
    );
    let d = DMatrix::from_vec(3, 2, vec![-0.5117390041368215, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let sys = ss(a, b, c, d);
    let h = hinf_norm(&sys).unwrap();
    assert!(
        h.lower >= 0.5117390041368215 * (1.0 - 1e-12) && h.upper <= h.lower * (1.0 + 1e-6),
        "{h:?}"
    );
    let l2 = certified(&sys, &IndexKind::L2Gain);
    assert!(
        relative_eq!(l2.upper, h.lower, epsilon = 1e-12, max_relative = 1e-6),
        "{l2:?} vs {h:?}"
    );
}

/// Shrunk by proptest (OSP index): G = BᵀB/(s + 0.1) is rank deficient, so Π₁ = −G*G is
/// singular at every ω. With P = ½ forced by PB = ½Cᵀ, M₁₁ = −0.1 + ε|B|² gives ε = 0.1/|B|².
#[test]
fn osp_index_of_rank_deficient_system_regression() {
    let bv = [1.5, -0.5190745713659063];
    let sys = ss(
        dmatrix![-0.1],
        DMatrix::from_row_slice(1, 2, &bv),
        DMatrix::from_column_slice(2, 1, &bv),
        DMatrix::zeros(2, 2),
    );
    let exact = 0.1 / (bv[0] * bv[0] + bv[1] * bv[1]);
    // D = 0, R = 0 with two inputs: BᵀCᵀS = BᵀB/2 is exactly symmetric, so the exact proof of
    // the singular case applies.
    let osp = certified(&sys, &IndexKind::Osp);
    assert!(
        bracket_contains(osp.lower, osp.upper, exact),
        "{osp:?} vs {exact}"
    );
}

/// `verify` never refutes a passive system by rounding: G(s) = s/(s + a) = 1 − a/(s + a) has
/// Re G(jω) = ω²/(a² + ω²) ≥ 0, and near ω = 0 the computed Re G is rounding of the cancelling
/// terms (it was answered `not_dissipative` at a = 10⁻³ with a witness at ω = 0).
#[test]
fn a_cancelling_zero_at_the_origin_is_not_refuted() {
    for a in [1e-3, 1.0, 1e3] {
        let sys = ss(dmatrix![-a], dmatrix![1.0], dmatrix![-a], dmatrix![1.0]);
        let v = verify(
            &sys,
            &SupplyRate::passive(1).unwrap(),
            &KypSettings::default(),
        )
        .unwrap();
        assert!(!matches!(v, Verdict::NotDissipative(_)), "a = {a}: {v:?}");
    }
}

proptest! {
    #![proptest_config(generators::proptest_config(24, "proptest-regressions/kyp.txt"))]

    /// OSP of a strictly proper MIMO system (D = 0, so R̂ = 0) that admits a storage with
    /// PB = Ŝ exactly is certified exactly, at a value at least the constructive bound
    /// λ_min(M + Mᵀ)/λ_max(CᵀC) of that storage: A = −P⁻¹M with M + Mᵀ ≻ 0, B = [I; 0],
    /// C = 2BᵀP, so PA + AᵀP = −(M + Mᵀ) and PB = Cᵀ/2 hold (the latter exactly in floating
    /// point: both sides are the first columns of P).
    #[test]
    fn osp_of_strictly_proper_mimo_systems_is_certified_exactly(
        seed in any::<u64>(), n in 2usize..=10, m_req in 1usize..=4,
    ) {
        let m = m_req.min(n);
        let mut g = generators::instances::rng(seed);
        let p = generators::instances::spd(&mut g, n, 0.5);
        let p = (&p + p.transpose()) * 0.5;
        let w = generators::instances::randn(&mut g, n, n);
        let mm = DMatrix::<f64>::identity(n, n) * 0.5 + (&w - w.transpose()) * 0.5 + &w * w.transpose() * 0.1;
        let a = -p.clone().lu().solve(&mm).unwrap();
        let b = DMatrix::from_fn(n, m, |i, j| if i == j { 1.0 } else { 0.0 });
        let c = b.transpose() * &p * 2.0;
        let sys = ss(a, b, c.clone(), DMatrix::zeros(m, m));
        let sym = &mm + mm.transpose();
        let bound = sym.symmetric_eigenvalues().min() / (c.transpose() * &c).symmetric_eigenvalues().max();
        let b = certified(&sys, &IndexKind::Osp);
        prop_assert!(b.lower <= b.upper, "{b:?}");
        // The constructive P proves OSP at the bound only up to the rounding of forming A.
        prop_assert!(b.value >= bound * (1.0 - 1e-6), "certified {} below the constructive bound {bound}", b.value);
    }
}

/// A strict certificate's proved bound on $\lambda_{\max}(M(P))$ is strictly negative and
/// above the computed $\lambda_{\max}$ (it is an upper bound): the exact evaluation of a small
/// system sets only exactly zero rows aside, so a nonzero-everywhere $M(P)$ keeps its margin.
#[test]
fn a_strict_certificate_keeps_its_negative_bound() {
    for (sys, supply) in [
        (first_order_lag(), SupplyRate::l2_gain(1, 1, 2.0).unwrap()),
        (
            mass_spring_damper(),
            SupplyRate::l2_gain(1, 1, 2.0 * hinf_norm(&mass_spring_damper()).unwrap().upper)
                .unwrap(),
        ),
    ] {
        let Verdict::Dissipative(c) = verify(&sys, &supply, &KypSettings::default()).unwrap()
        else {
            panic!("strictly dissipative supply not certified");
        };
        assert!(
            c.lmi_upper_bound < 0.0,
            "bound {} of a strict certificate",
            c.lmi_upper_bound
        );
        assert!(
            c.lmi_upper_bound >= c.lmi_max_eig,
            "bound {} below λ_max {}",
            c.lmi_upper_bound,
            c.lmi_max_eig
        );
    }
}

/// The diagnostics of [`check_certificate`] are the eigenvalues as computed: `p_min_eig` is
/// $\lambda_{\min}(P)$ and `lmi_max_eig` is $\lambda_{\max}(M(P))$ (nalgebra's symmetric eigensolver
/// in the test, to $10^{-12}$ of the matrix's size), for an indefinite $M(P)$ on a small system
/// (exact evaluation) and on one with $n + m > 40$ (the a-priori bound and the compensated
/// evaluation), where the proofs reuse the eigenvalues they place their shifts from.
#[test]
fn the_check_reports_the_computed_eigenvalues() {
    for (n, m) in [(3, 1), (38, 4)] {
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                -1.0 - i as f64
            } else {
                0.3 * (((3 * i + 7 * j) % 5) as f64 - 2.0) / n as f64
            }
        });
        let b = DMatrix::from_fn(n, m, |i, j| ((i + 2 * j) % 3) as f64 - 1.0);
        let c = DMatrix::from_fn(m, n, |i, j| ((2 * i + j) % 4) as f64 - 1.5);
        let sys = ss(a, b, c, DMatrix::zeros(m, m));
        let supply = SupplyRate::l2_gain(m, m, 0.1).unwrap();
        let p = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                2.0 + (i % 3) as f64
            } else {
                0.1 / (1.0 + (i as f64 - j as f64).abs())
            }
        });
        let check = check_certificate(&sys, &supply, &p).unwrap();
        let lmi = qsr_sched::kyp::kyp_matrix(&sys, &supply, &p);
        let (p_eigs, m_eigs) = (
            p.clone().symmetric_eigen().eigenvalues,
            lmi.clone().symmetric_eigen().eigenvalues,
        );
        let (p_min, m_max) = (p_eigs.min(), m_eigs.max());
        assert!(
            m_eigs.min() < 0.0 && m_max > 0.0,
            "M(P) indefinite: {m_max:e}"
        );
        approx::assert_abs_diff_eq!(check.p_min_eig, p_min, epsilon = 1e-12 * p.norm());
        approx::assert_abs_diff_eq!(check.lmi_max_eig, m_max, epsilon = 1e-12 * lmi.norm());
    }
}
