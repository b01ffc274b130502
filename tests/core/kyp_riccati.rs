//! Riccati storage candidates (`kyp::riccati`): on hard strictly dissipative instances the best
//! candidate satisfies the KYP LMI with the expected margin, recomputed here from the public
//! `kyp_matrix` with nalgebra's own eigensolver.
//!
//! Case count: `PROPTEST_CASES` (default [`DEFAULT_CASES`]). The large chains are `#[ignore]`d:
//! `cargo test --release --test core -- --ignored --nocapture kyp_riccati::`.

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use qsr_sched::generators::{self, instances};
use qsr_sched::kyp::hinf::hinf_norm;
use qsr_sched::kyp::indices::{index, IndexKind};
use qsr_sched::kyp::{check_certificate, kyp_matrix, verify, KypSettings, Verdict};
use qsr_sched::{
    riccati_storages_hidden as riccati_storages, RiccatiCandidate, StateSpace, SupplyRate,
};
use rand::Rng;

const DEFAULT_CASES: u32 = 16;

/// Relative residual of the tightened Riccati equation at which its effect on the margin is
/// not measured (rounding level of the terms).
const RESIDUAL_RTOL: f64 = 1e-9;

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

fn cfg() -> proptest::test_runner::Config {
    generators::proptest_config(cases(), "proptest-regressions/kyp_riccati.txt")
}

/// Eigenvalues of the unit-diagonal congruence $\Delta^{-1/2}M\Delta^{-1/2}$,
/// $\Delta = |\operatorname{diag} M|$ (same inertia as $M$ by Sylvester's law, and resolved
/// where $M$'s entries span many decades); `None` with a zero on the diagonal.
fn unit_eig_sorted(m: &DMatrix<f64>) -> Option<Vec<f64>> {
    let d: Vec<f64> = (0..m.nrows()).map(|i| m[(i, i)].abs().sqrt()).collect();
    if d.iter().any(|v| !(*v > 0.0)) {
        return None;
    }
    Some(eig_sorted(&DMatrix::from_fn(
        m.nrows(),
        m.ncols(),
        |i, j| m[(i, j)] / (d[i] * d[j]),
    )))
}

fn eig_sorted(m: &DMatrix<f64>) -> Vec<f64> {
    let mut v: Vec<f64> = ((m + m.transpose()) * 0.5)
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .copied()
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The best candidate, with every claim re-checked: $P \succ 0$ (Cholesky and eigenvalues),
/// $\lambda_{\max}(M(P)) < 0$, $\lambda_{\max}(DM(P)D) \approx -\eta$, and a residual at rounding
/// level or costing at most 2 % of the margin.
fn best_checked(sys: &StateSpace, supply: &SupplyRate) -> Result<RiccatiCandidate, TestCaseError> {
    let cands =
        riccati_storages(sys, supply).map_err(|e| TestCaseError::fail(format!("error: {e}")))?;
    if std::env::var("RICCATI_DEBUG").is_ok() {
        for c in &cands {
            eprintln!(
                "stab {} eta {:e} res {:e} pmin {:e} lmax {:e} bal {:e} ‖P‖ {:e} d {:?}",
                c.stabilizing,
                c.eta,
                c.residual,
                c.p_min_eig(),
                c.lmi_max_eig(),
                c.balanced_lmi_max_eig,
                c.p.norm(),
                c.scaling
            );
        }
    }
    let best = cands
        .first()
        .ok_or_else(|| TestCaseError::fail("no candidate"))?
        .clone();
    let n = sys.n_x();
    prop_assert_eq!(best.p.shape(), (n, n));
    prop_assert!(best.p == best.p.transpose(), "P not symmetric");
    prop_assert!(best.p.clone().cholesky().is_some(), "P not PD: {:?}", best);
    // Inertia from the unit-diagonal congruences: plain eigenvalues cannot resolve a P whose
    // entries span ten decades (badly scaled coordinates).
    let pe = unit_eig_sorted(&best.p).unwrap_or_default();
    prop_assert!(
        pe.first().is_some_and(|v| *v > 0.0),
        "λ_min(unit P) = {:?}",
        pe.first()
    );
    let m = kyp_matrix(sys, supply, &best.p);
    let me = unit_eig_sorted(&m).unwrap_or_default();
    prop_assert!(
        me.last().is_some_and(|v| *v < 0.0),
        "λ_max(unit M(P)) = {:?}, η = {:e}",
        me.last(),
        best.eta
    );
    let d = DVector::from_vec(best.scaling.clone());
    let dm = DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * d[i] * d[j]);
    let top = *eig_sorted(&dm).last().unwrap_or(&f64::NAN);
    prop_assert!(
        (top + best.eta).abs() <= 0.5 * best.eta,
        "λ_max(DMD) = {:e} vs −η = {:e}",
        top,
        -best.eta
    );
    // Newton's refinement stops once the residual keeps all but 1 % of the margin η
    // (`RICCATI_NEWTON_MARGIN_FRACTION`): above rounding level, the residual must cost at most
    // that (twice, for the rounding of λ_max), as the exact solution has λ_max(DMD) = −η.
    prop_assert!(
        best.residual <= RESIDUAL_RTOL || (top + best.eta).abs() <= 0.02 * best.eta,
        "residual {:e}, λ_max(DMD) = {:e} vs −η = {:e}",
        best.residual,
        top,
        -best.eta
    );
    prop_assert!(best.works(), "not working: {:?}", best);
    Ok(best)
}

/// Lightly damped modal system: `k` modes with $\omega \in [10^{-2.5}, 10^{2.5}]$ (five decades) and
/// $\zeta \in [10^{-4}, 10^{-1}]$, random $B$, $C$, $D$.
fn lightly_damped(seed: u64, k: usize, nu: usize, ny: usize) -> StateSpace {
    let mut rng = instances::rng(seed);
    let n = 2 * k;
    let mut a = DMatrix::zeros(n, n);
    for i in 0..k {
        let w = 10f64.powf(rng.gen_range(-2.5..2.5));
        let z = 10f64.powf(rng.gen_range(-4.0..-1.0));
        let (re, im) = (-z * w, w * (1.0 - z * z).sqrt());
        a[(2 * i, 2 * i)] = re;
        a[(2 * i + 1, 2 * i + 1)] = re;
        a[(2 * i, 2 * i + 1)] = im;
        a[(2 * i + 1, 2 * i)] = -im;
    }
    let b = instances::randn(&mut rng, n, nu);
    let c = instances::randn(&mut rng, ny, n);
    let d = instances::randn(&mut rng, ny, nu) * 0.5;
    StateSpace::new(a, b, c, d).expect("consistent shapes")
}

/// Chain of `masses` unit masses with unit springs (the first tied to the wall), stiffness-
/// proportional damping $C = \beta K$ ($\zeta = \beta\omega/2$ from about $10^{-4}$ to $10^{-1}$),
/// force on the last mass, its velocity measured, feedthrough `d`: passive plus $d$.
fn chain(masses: usize, d: f64) -> StateSpace {
    let n = 2 * masses;
    let mut k = DMatrix::zeros(masses, masses);
    for i in 0..masses {
        k[(i, i)] = if i + 1 < masses { 2.0 } else { 1.0 };
        if i + 1 < masses {
            k[(i, i + 1)] = -1.0;
            k[(i + 1, i)] = -1.0;
        }
    }
    let beta = 0.1;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, masses), (masses, masses))
        .copy_from(&DMatrix::identity(masses, masses));
    a.view_mut((masses, 0), (masses, masses)).copy_from(&(-&k));
    a.view_mut((masses, masses), (masses, masses))
        .copy_from(&(-&k * beta));
    let mut b = DMatrix::zeros(n, 1);
    b[(n - 1, 0)] = 1.0;
    StateSpace::new(a, b.clone(), b.transpose(), DMatrix::from_element(1, 1, d))
        .expect("consistent shapes")
}

/// $\|G\|_\infty$ by [`hinf_norm`], or, where its Hamiltonian iteration gives up (it does on
/// some of these spread, lightly damped systems), the largest $\sigma_{\max}(G(j\omega))$ over
/// a dense sweep of every resonance ($\omega_d(1 + t\zeta)$, $|t| \le 5$, steps of $0.01\zeta\omega_d$)
/// and a global logarithmic grid: within a fraction of a percent of the peak.
fn gain(sys: &StateSpace) -> f64 {
    gain_bracket(sys).1
}

/// A lower and an upper side of $\|G\|_\infty$ (equal for the sweep: a lower bound within a
/// fraction of a percent).
fn gain_bracket(sys: &StateSpace) -> (f64, f64) {
    if let Ok(g) = hinf_norm(sys) {
        return (g.lower, g.upper);
    }
    let smax = |w: f64| -> f64 {
        let g = sys.freq_response(w).expect("no pole on the axis");
        let h = g.adjoint() * &g;
        let (re, im) = (h.map(|z| z.re), h.map(|z| z.im));
        let emb = DMatrix::from_fn(2 * h.nrows(), 2 * h.nrows(), |i, j| {
            let (r, c) = (i % h.nrows(), j % h.nrows());
            match (i < h.nrows(), j < h.nrows()) {
                (true, true) | (false, false) => re[(r, c)],
                (true, false) => -im[(r, c)],
                (false, true) => im[(r, c)],
            }
        });
        eig_sorted(&emb)
            .last()
            .copied()
            .unwrap_or(0.0)
            .max(0.0)
            .sqrt()
    };
    let mut best = smax(0.0).max(smax(f64::INFINITY));
    for k in 0..=2000 {
        best = best.max(smax(10f64.powf(-4.0 + 8.0 * k as f64 / 2000.0)));
    }
    let n = sys.n_x();
    for i in (0..n).step_by(2) {
        let (re, im) = (sys.a()[(i, i)], sys.a()[(i, i + 1)].abs());
        let zeta = -re / (re * re + im * im).sqrt();
        for t in -500..=500 {
            best = best.max(smax(im * (1.0 + zeta * t as f64 / 100.0)));
        }
    }
    (best, best)
}

fn settings() -> KypSettings {
    KypSettings::default()
}

proptest! {
    #![proptest_config(cfg())]

    /// Random strictly dissipative instances (SDP-verified by the generator): the Riccati
    /// candidate works and passes the existing independent check too.
    #[test]
    fn random_dissipative_instances(inst in (1usize..=4, 1usize..=3, 1usize..=3).prop_flat_map(|(n, nu, ny)| generators::dissipative_instance(n, nu, ny))) {
        let best = best_checked(&inst.system, &inst.supply)?;
        let chk = check_certificate(&inst.system, &inst.supply, &best.p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(chk.accepted, "{chk:?}");
    }

    /// A system QSR-dissipative by construction with margin 0.1 (`generators::instances::dissipative`)
    /// has a working Riccati candidate storage that the rigorous check proves.
    #[test]
    fn constructed_dissipative_instances(seed in any::<u64>(), nx in 1usize..=8, nu in 1usize..=3, ny in 1usize..=3) {
        let mut rng = instances::rng(seed);
        let q = -instances::spd(&mut rng, ny, 0.2);
        let s = instances::randn(&mut rng, ny, nu);
        let (sys, _p, supply) = instances::dissipative(&mut rng, nx, &q, &s, 0.1);
        best_checked(&sys, &supply)?;
    }

    /// The same instances in badly scaled coordinates $x = S\tilde x$, $S$ diagonal over ten
    /// decades, and inputs scaled over four (an ill-conditioned $\hat R$): balancing and the
    /// pencil (no $\hat R^{-1}$) keep the candidate working (judged by unit-diagonal
    /// congruences, which plain eigenvalues of a $P$ spanning twenty decades are not), the
    /// rigorous check accepts it, and `verify` proves the supply.
    #[test]
    fn badly_scaled_coordinates(seed in any::<u64>(), nx in 2usize..=6, nu in 1usize..=3) {
        let mut rng = instances::rng(seed);
        let q = -instances::spd(&mut rng, 2, 0.2);
        let s = instances::randn(&mut rng, 2, nu);
        let (sys, _p, supply) = instances::dissipative(&mut rng, nx, &q, &s, 0.1);
        let sx: Vec<f64> = (0..nx).map(|_| 10f64.powf(rng.gen_range(-5.0..5.0))).collect();
        let su: Vec<f64> = (0..nu).map(|_| 10f64.powf(rng.gen_range(-2.0..2.0))).collect();
        let a = DMatrix::from_fn(nx, nx, |i, j| sys.a()[(i, j)] * sx[j] / sx[i]);
        let b = DMatrix::from_fn(nx, nu, |i, j| sys.b()[(i, j)] * su[j] / sx[i]);
        let c = DMatrix::from_fn(2, nx, |i, j| sys.c()[(i, j)] * sx[j]);
        let d = DMatrix::from_fn(2, nu, |i, j| sys.d()[(i, j)] * su[j]);
        let r = DMatrix::from_fn(nu, nu, |i, j| supply.r()[(i, j)] * su[i] * su[j]);
        let ssu = DMatrix::from_fn(2, nu, |i, j| supply.s()[(i, j)] * su[j]);
        let scaled_sys = StateSpace::new(a, b, c, d).expect("consistent shapes");
        let scaled_supply = SupplyRate::new(supply.q().clone(), ssu, r).expect("valid");
        let best = best_checked(&scaled_sys, &scaled_supply)?;
        let chk = check_certificate(&scaled_sys, &scaled_supply, &best.p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(chk.accepted, "{chk:?}");
        let verdict = verify(&scaled_sys, &scaled_supply, &settings()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(matches!(verdict, Verdict::Dissipative(_)), "{verdict:?}");
    }

    /// Lightly damped modes over five decades, $\mathcal L_2$ gain at $1.01\|G\|_\infty$: the
    /// candidate works and passes the existing independent check. The SDP route (`verify`)
    /// must not contradict it; it may be inconclusive on these (it is, e.g., for
    /// seed = 17579817895246851379, k = 1, nu = 2, ny = 1), which is what the Riccati route is for.
    #[test]
    fn lightly_damped_l2_gain(seed in any::<u64>(), k in 1usize..=4, nu in 1usize..=2, ny in 1usize..=2) {
        let sys = lightly_damped(seed, k, nu, ny);
        let supply = SupplyRate::l2_gain(nu, ny, 1.01 * gain(&sys)).expect("γ > 0");
        let best = best_checked(&sys, &supply)?;
        let chk = check_certificate(&sys, &supply, &best.p).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(chk.accepted, "{chk:?}");
        let verdict = verify(&sys, &supply, &settings()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(!matches!(verdict, Verdict::NotDissipative(_)), "SDP route: {verdict:?}");
    }

    /// A passive system is dissipative for ISP and OSP supplies at half its certified index and
    /// for a 5% wider cone, and the Riccati candidate proves it.
    #[test]
    fn passivity_and_conic_supplies(sys in generators::passive_system(3, 2, false)) {
        let s = settings();
        let value = |kind: IndexKind| -> Result<f64, TestCaseError> {
            let a = index(&sys, &kind, &s).map_err(|e| TestCaseError::fail(e.to_string()))?;
            a.bracket().map(|b| b.value).ok_or_else(|| TestCaseError::fail(format!("{kind:?}: {a:?}")))
        };
        let isp_value = value(IndexKind::Isp)?;
        if isp_value > 1e-6 {
            best_checked(&sys, &SupplyRate::isp(2, 0.5 * isp_value).expect("δ > 0"))?;
        }
        let osp_value = value(IndexKind::Osp)?;
        let dmin = sys.d().clone().symmetric_eigen().eigenvalues.min();
        if osp_value > 1e-6 && dmin > 1e-3 {
            best_checked(&sys, &SupplyRate::osp(2, 0.5 * osp_value).expect("ε > 0"))?;
        }
        let conic_value = value(IndexKind::Conic { center: 0.5 })?;
        best_checked(&sys, &SupplyRate::conic_cr(2, 0.5, 1.05 * conic_value).expect("r > 0"))?;
    }
}

/// $\hat R$ singular (passive, strictly proper): no candidate, not an error.
#[test]
fn singular_r_hat_gives_no_candidate() {
    let sys = StateSpace::new(
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
    )
    .expect("valid");
    let supply = SupplyRate::passive(1).expect("valid");
    assert!(riccati_storages(&sys, &supply)
        .expect("no error")
        .is_empty());
}

/// Not dissipative ($\gamma$ below the gain): no candidate.
#[test]
fn gain_below_norm_gives_no_candidate() {
    let sys = StateSpace::new(
        DMatrix::from_element(1, 1, -1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
    )
    .expect("valid");
    let supply = SupplyRate::l2_gain(1, 1, 0.9).expect("valid");
    let cands = riccati_storages(&sys, &supply).expect("no error");
    assert!(cands.is_empty(), "{cands:?}");
}

proptest! {
    #![proptest_config(cfg())]

    /// Just below the gain of a lightly damped system ($\gamma = 0.999\|G\|_\infty$): never a
    /// working candidate (the supply is violated near a resonance).
    #[test]
    fn just_below_the_gain_never_works(seed in any::<u64>(), k in 1usize..=3) {
        let sys = lightly_damped(seed, k, 1, 1);
        let supply = SupplyRate::l2_gain(1, 1, 0.999 * gain_bracket(&sys).0).expect("γ > 0");
        let cands = riccati_storages(&sys, &supply).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(cands.iter().all(|c| !c.works()), "{:?}", cands);
    }
}

fn timed_chain(masses: usize, l2: bool) {
    let sys = chain(masses, 0.5);
    let supply = if l2 {
        let g = hinf_norm(&sys).expect("stable");
        SupplyRate::l2_gain(1, 1, 1.01 * g.upper).expect("γ > 0")
    } else {
        SupplyRate::isp(1, 0.25).expect("δ > 0")
    };
    let t0 = std::time::Instant::now();
    let best = best_checked(&sys, &supply).unwrap_or_else(|e| panic!("n = {}: {e}", 2 * masses));
    let dt = t0.elapsed();
    // Informational: whether the rigorous check proves the candidate.
    let accepted = check_certificate(&sys, &supply, &best.p)
        .expect("valid input")
        .accepted;
    println!(
        "chain n = {} ({}): {:.2?}, η = {:e}, residual {:e}, λ_min(P) = {:e}, ‖P‖_F = {:e}, check_certificate accepts: {}",
        2 * masses,
        if l2 {
            "L2 at 1.01‖G‖∞"
        } else {
            "ISP δ = 0.25"
        },
        dt,
        best.eta,
        best.residual,
        best.p_min_eig(),
        best.p.norm(),
        accepted
    );
}

#[test]
#[ignore = "release timing: cargo test --release --test core -- --ignored --nocapture kyp_riccati::"]
fn chain_n100_timed() {
    timed_chain(50, false);
    timed_chain(50, true);
}

#[test]
#[ignore = "release timing: cargo test --release --test core -- --ignored --nocapture kyp_riccati::"]
fn chain_n400_timed() {
    timed_chain(200, false);
}

/// The direction of the tightening search: unless a candidate of the first tightening
/// [`RiccatiCandidate::works`], tenfold steps follow it (a tightening without a clean split
/// yields no candidate, so consecutive ones differ by a power of ten) — upwards when a first
/// candidate has $\lambda_{\min}(P) > 0$ and meets the balanced LMI margin
/// ([`RICCATI_MARGIN_FRACTION`] of $\eta$: only definiteness is missing, which grows with
/// $\eta$), downwards otherwise, on lightly damped, spread and non-minimal systems at L2
/// supplies just above the gain.
#[test]
fn tightenings_step_tenfold_in_the_direction_of_the_first_ones() {
    use qsr_sched::generators::families;
    use qsr_sched::riccati_search_hidden;
    use qsr_sched::tolerance::RICCATI_MARGIN_FRACTION;
    let lmi_ok = |c: &RiccatiCandidate| {
        c.p_min_eig() > 0.0 && c.balanced_lmi_max_eig <= -RICCATI_MARGIN_FRACTION * c.eta
    };
    let (mut ups, mut downs) = (0, 0);
    for seed in 0..96u64 {
        let mut g = instances::rng(7100 + seed);
        let k = seed as usize;
        let sys = match seed % 3 {
            0 => families::lightly_damped(&mut g, 2 + k % 4, 1, 1, seed % 2 == 0),
            1 => families::spread(&mut g, 3 + k % 5, 1, 1, 5.0, true),
            _ => families::non_minimal(&mut g, 2 + k % 4, 1, 1),
        };
        let Ok(h) = hinf_norm(&sys) else { continue };
        let gamma = h.upper * (1.0 + 10f64.powf(-g.gen_range(1.0..6.0)));
        let supply = SupplyRate::l2_gain(1, 1, gamma).unwrap();
        let Some((first, rest)) = riccati_search_hidden(&sys, &supply, &[]).unwrap() else {
            continue;
        };
        if first.iter().any(RiccatiCandidate::works) {
            assert!(
                rest.is_empty(),
                "seed {seed}: searched on after a working candidate"
            );
            continue;
        }
        // No first candidate at all (no clean split at η₀): downwards, from the first found.
        let up = first.iter().any(&lmi_ok);
        let mut etas: Vec<f64> = first.iter().take(1).map(|c| c.eta).collect();
        for c in &rest {
            if etas.last() != Some(&c.eta) {
                etas.push(c.eta);
            }
        }
        for w in etas.windows(2) {
            let steps = (w[1] / w[0]).log10();
            let want = if up {
                steps.round() >= 1.0
            } else {
                steps.round() <= -1.0
            };
            assert!(
                (steps - steps.round()).abs() < 1e-9 && want,
                "seed {seed}: tightenings {etas:?}, up = {up}"
            );
        }
        if etas.len() > 1 {
            if up {
                ups += 1;
            } else {
                downs += 1;
            }
        }
    }
    // The upward branch (P not definite enough while the LMI margin holds) was not reached on
    // 600 such instances: the first candidate either works or fails the margin. The downward
    // one is rare and turns on rounding-level margins (one instance of these 96, seed 87, since
    // the level set's peak refinement changed the computed gains in their last bits; seed
    // < 48 before): hence the generous range.
    assert!(downs > 0, "directions seen: {ups} up, {downs} down");
}

/// [`RiccatiCandidate::works`] demands the balanced LMI margin *below* $-$
/// [`RICCATI_MARGIN_FRACTION`]$\cdot\eta$ (on top of a definite $P$ and a negative computed
/// $\lambda_{\max}(M(P))$): a candidate at $0$ or at $-\eta/4$ does not work, one at $-\eta$ does.
#[test]
fn a_working_candidate_meets_the_balanced_margin() {
    use qsr_sched::tolerance::RICCATI_MARGIN_FRACTION;
    let eta = 1e-6;
    let cand = |balanced: f64| RiccatiCandidate {
        p: DMatrix::identity(2, 2),
        eta,
        stabilizing: true,
        residual: 1e-16,
        p_unit_min_eig: 1.0,
        lmi: -DMatrix::identity(3, 3),
        scaling: vec![1.0; 3],
        balanced_lmi_max_eig: balanced,
    };
    const { assert!(RICCATI_MARGIN_FRACTION > 0.25 && RICCATI_MARGIN_FRACTION < 1.0) };
    assert!(!cand(0.0).works());
    assert!(!cand(-0.25 * eta).works());
    assert!(cand(-eta).works());
}

/// The Riccati route certifies without the SDP whatever the units of the input: the lightly
/// damped $G_k(s) = k\,(1/(s^2 + 0.2s + 1) + 1/2)$ ($B$ and $D$ scaled by $k$, so
/// $\|G_k\|_\infty = k\|G_1\|_\infty$ and $\hat R = \gamma^2 - D^\top D$ scales by $k^2$) is
/// `dissipative` for the $\mathcal L_2$ supply at $\gamma = 1.01\,k\,g_1$, $k = 10^{-12} \dots
/// 10^{12}$, where $g_1$ is the peak of $|G_1(j\omega)|$ on a dense grid (test side, below the
/// norm by far less than 1 %).
#[test]
fn the_riccati_route_certifies_in_any_input_units() {
    let settings = KypSettings {
        sdp_max_states: 0,
        ..KypSettings::default()
    };
    let g1 = (0..=200_000)
        .map(|i| 10f64.powf(-2.0 + 4.0 * f64::from(i) / 200_000.0))
        .map(|w| {
            let g = nalgebra::Complex::new(1.0 - w * w, 0.2 * w).inv();
            (g + 0.5).norm()
        })
        .fold(0.0_f64, f64::max);
    for k in [1e-12, 1e-8, 1e-4, 1.0, 1e4, 1e8, 1e12] {
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.2]),
            DMatrix::from_row_slice(2, 1, &[0.0, k]),
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DMatrix::from_element(1, 1, 0.5 * k),
        )
        .unwrap();
        let supply = SupplyRate::l2_gain(1, 1, 1.01 * k * g1).unwrap();
        let v = verify(&sys, &supply, &settings).unwrap();
        assert!(matches!(v, Verdict::Dissipative(_)), "k = {k:e}: {v:?}");
    }
}

/// The singular route ($D = 0$, $R = 0$: regularised Riccati storages corrected to
/// $PB = \hat S$) certifies without the SDP whatever the units of the input: the passive lag
/// $1/(s + 1)$, realised with $B = k$ and $C = 1/k$ (the same $G$) for $k = 10^{-3}, 1, 10^3$,
/// is `dissipative` with `sdp_max_states = 0`; so is $\sum_i r_i t/(s + p_i t)$ (poles 1, 10,
/// 100, residues 1, 2, 1/2) on time scales $t = 10^{-6} \dots 10^6$.
#[test]
fn the_singular_route_certifies_in_any_input_units() {
    let settings = KypSettings {
        sdp_max_states: 0,
        ..KypSettings::default()
    };
    let passive = SupplyRate::passive(1).unwrap();
    for k in [1e-6, 1e-3, 1.0, 1e3, 1e6] {
        let lag = StateSpace::new(
            DMatrix::from_element(1, 1, -1.0),
            DMatrix::from_element(1, 1, k),
            DMatrix::from_element(1, 1, 1.0 / k),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let v = verify(&lag, &passive, &settings).unwrap();
        assert!(matches!(v, Verdict::Dissipative(_)), "k = {k}: {v:?}");
    }
    // And on any time scale: Σ rᵢ t/(s + pᵢ t) for poles 1, 10, 100 with time scaled by t.
    for t in [1e-6, 1e-3, 1.0, 1e3, 1e6] {
        let sys = StateSpace::new(
            DMatrix::from_diagonal(&DVector::from_vec(vec![-t, -10.0 * t, -100.0 * t])),
            DMatrix::from_column_slice(3, 1, &[t, 2.0 * t, 0.5 * t]),
            DMatrix::from_row_slice(1, 3, &[1.0, 1.0, 1.0]),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let v = verify(&sys, &passive, &settings).unwrap();
        assert!(matches!(v, Verdict::Dissipative(_)), "t = {t:e}: {v:?}");
    }
}
