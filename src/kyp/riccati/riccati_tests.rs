//! The Riccati route: closed forms, the pencil against the Hamiltonian, the definiteness of $\hat R$.

use super::*;
use approx::relative_eq;
use nalgebra::dmatrix;

fn lag(a: f64) -> StateSpace {
    StateSpace::new(dmatrix![a], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]).expect("valid")
}

/// Definiteness of $\hat R$ does not depend on the inputs' units: $D\hat RD$ with
/// $D = \operatorname{diag}(10^{-6}, 10^6)$ is judged as $\hat R$ is, for a definite and a
/// singular $\hat R$; a diagonal entry that is not positive (or NaN) is never definite.
#[test]
fn r_hat_definiteness_ignores_the_inputs_units() {
    let d = dmatrix![1e-6, 0.0; 0.0, 1e6];
    for (rh, definite) in [
        (dmatrix![1.0, 0.5; 0.5, 1.0], true),
        (dmatrix![1.0, 1.0; 1.0, 1.0], false),
    ] {
        assert_eq!(r_hat_definite(&rh), definite);
        assert_eq!(r_hat_definite(&(&d * &rh * &d)), definite, "{rh}");
    }
    // A diagonal entry that is zero, negative or NaN is not definite, whatever the rest.
    for bad in [0.0, -1.0, f64::NAN] {
        for rh in [
            dmatrix![bad],
            dmatrix![1.0, 0.0; 0.0, bad],
            dmatrix![bad, 0.0; 0.0, 1.0],
        ] {
            assert!(!r_hat_definite(&rh), "{rh}");
        }
    }
    assert!(!r_hat_definite(&dmatrix![-1.0, 0.0; 0.0, -1.0]));
}

/// Scalar L2 gain: $2aP + P^2/\gamma^2 + 1 = 0$, $P = \gamma^2(-a \mp \sqrt{a^2 - \gamma^{-2}})$.
#[test]
fn scalar_closed_form_and_signs() {
    let (a, gamma) = (-1.0, 2.0);
    let sys = lag(a);
    let supply = SupplyRate::l2_gain(1, 1, gamma).expect("valid");
    let d = vec![1.0, 1.0];
    let cands = both(&sys, &supply, &data_of(&sys, &supply), &d);
    assert_eq!(cands.len(), 2);
    let root = (a * a - 1.0 / (gamma * gamma)).sqrt();
    for c in &cands {
        let exact = gamma * gamma * (-a + if c.stabilizing { -root } else { root });
        assert!(
            (c.p[(0, 0)] - exact).abs() < 1e-13 * exact.abs(),
            "{c:?} vs {exact}"
        );
        // F + GP = a + P/γ²: stable for the stabilizing solution.
        let closed = a + c.p[(0, 0)] / (gamma * gamma);
        assert_eq!(closed < 0.0, c.stabilizing, "{c:?}");
        assert!(c.residual < 1e-15, "{c:?}");
    }
}

/// A candidate's diagnostics are those of its $P$: `p_min_eig` is $P$ itself for the scalar
/// lag (both solutions, of either sign), and `lmi_max_eig` is $\lambda_{\max}$ of the KYP matrix
/// of $P$, which for the untightened equation is singular ($M(P)$ has the Schur complement 0):
/// its largest eigenvalue is 0 to rounding and the other its trace $2ap + 1 - \gamma^2$; at
/// $P/2$, off the solution, `lmi_max_eig` is the closed form of the $2 \times 2$ eigenvalue.
#[test]
fn a_candidates_diagnostics_are_those_of_its_storage() {
    let (a, gamma) = (-1.0, 2.0);
    let sys = lag(a);
    let supply = SupplyRate::l2_gain(1, 1, gamma).expect("valid");
    for c in both(&sys, &supply, &data_of(&sys, &supply), &[1.0, 1.0]) {
        approx::assert_abs_diff_eq!(c.p_min_eig(), c.p[(0, 0)], epsilon = 0.0);
        let m = crate::kyp::kyp_matrix(&sys, &supply, &c.p);
        approx::assert_abs_diff_eq!(c.lmi, m.clone(), epsilon = 0.0);
        let scale = m.norm();
        approx::assert_abs_diff_eq!(c.lmi_max_eig(), 0.0, epsilon = 1e-12 * scale);
        approx::assert_abs_diff_eq!(
            crate::linalg::lambda_min(&m),
            2.0 * a * c.p[(0, 0)] + 1.0 - gamma * gamma,
            epsilon = 1e-12 * scale
        );
        // Off the Riccati solution, at P/2: the closed form of a symmetric 2 × 2's λ_max.
        let half = evaluate(&sys, &supply, &[1.0, 1.0], &c.p * 0.5, 0.0, true, 0.0);
        let m = crate::kyp::kyp_matrix(&sys, &supply, &half.p);
        let (x, y, z) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
        let top = (x + z) / 2.0 + (((x - z) / 2.0).powi(2) + y * y).sqrt();
        assert!(top.abs() > 1e-3, "{top}");
        approx::assert_relative_eq!(half.lmi_max_eig(), top, max_relative = 1e-12);
    }
}

/// The QZ of the compressed pencil has an eigenvalue on the imaginary axis exactly when γ is
/// below the L2 gain: for $1/(s+1)$ (gain 1), $\gamma^2 - |G(j\omega)|^2 = 0$ at
/// $\omega = \sqrt{3}$ for $\gamma = 1/2$, and never for $\gamma = 2$.
#[test]
fn axis_eigenvalue_iff_gamma_below_the_gain() {
    let sys = lag(-1.0);
    for (gamma, axis) in [(0.5, true), (2.0, false)] {
        let supply = SupplyRate::l2_gain(1, 1, gamma).expect("valid");
        let (hc, ec) = compressed_pencil(&data_of(&sys, &supply), 0.0);
        let scale = max_abs(&hc).max(max_abs(&ec));
        let qz = qz(hc, ec).expect("QZ converges");
        assert_eq!(qz.has_axis_eigenvalue(scale), axis, "γ = {gamma}");
    }
}

/// Both solutions of the untightened equation.
fn both(sys: &StateSpace, supply: &SupplyRate, data: &Data, d: &[f64]) -> Vec<RiccatiCandidate> {
    let (hc, ec) = compressed_pencil(data, 0.0);
    let qz = qz(hc, ec).expect("QZ converges");
    [true, false]
        .into_iter()
        .map(|stab| {
            let basis = qz
                .ordered_basis(stab)
                .expect("no LAPACK error")
                .expect("n/n split");
            let p = graph_solution(&basis).expect("U₁ invertible");
            let (p, res) = refine(data, 0.0, p, None).expect("no LAPACK error");
            evaluate(sys, supply, d, p, 0.0, stab, res)
        })
        .collect()
}

fn data_of(sys: &StateSpace, supply: &SupplyRate) -> Data {
    let (qh, sh, rh) = lmi::hats(sys, supply.q(), supply.s(), supply.r());
    Data {
        a: sys.a().clone(),
        b: sys.b().clone(),
        qh,
        sh,
        rh,
    }
}

/// The 3-state, 2-input system of the two route comparisons below.
fn three_state_example() -> StateSpace {
    let a = dmatrix![-1.0, 2.0, 0.0; -2.0, -0.5, 1.0; 0.3, 0.0, -3.0];
    let b = dmatrix![1.0, 0.0; 0.5, 1.0; 0.0, 2.0];
    let c = dmatrix![1.0, 0.0, 1.0; 0.0, 1.0, -1.0];
    let dd = dmatrix![0.2, 0.0; 0.1, 0.3];
    StateSpace::new(a, b, c, dd).expect("valid")
}

/// A 3-state, 2-input example: $F + GP_\mp$ is Hurwitz / anti-Hurwitz, with the Hamiltonian
/// formed explicitly (the sign conventions of the pencil against those of $H$).
#[test]
fn pencil_matches_hamiltonian_route() {
    let sys = three_state_example();
    let (a, b) = (sys.a().clone(), sys.b().clone());
    let supply = SupplyRate::l2_gain(2, 2, 10.0).expect("valid");
    let data = data_of(&sys, &supply);
    let cands = both(&sys, &supply, &data, &[1.0; 5]);
    assert_eq!(cands.len(), 2);
    let rinv = data.rh.clone().try_inverse().expect("R̂ ≻ 0");
    let f = &a - &b * &rinv * data.sh.transpose();
    let g = &b * &rinv * b.transpose();
    let qr = &data.qh - &data.sh * &rinv * data.sh.transpose();
    for cand in &cands {
        let p = &cand.p;
        let res = f.transpose() * p + p * &f + p * &g * p - &qr;
        assert!(max_abs(&res) < 1e-12 * (1.0 + max_abs(p)), "{res}");
        let eig = crate::linalg::eigenvalues(&(&f + &g * p)).expect("converges");
        assert!(
            eig.iter().all(|z| (z.re < 0.0) == cand.stabilizing),
            "{eig:?}"
        );
    }
}

/// The Hamiltonian route ([`hamiltonian`]) and the pencil route give the same stabilizing
/// and anti-stabilizing solutions (before refinement) on a 3-state, 2-input example.
#[test]
fn hamiltonian_route_matches_pencil_route() {
    let sys = three_state_example();
    let supply = SupplyRate::l2_gain(2, 2, 10.0).expect("valid");
    let data = data_of(&sys, &supply);
    let eta = 0.5;
    let h = hamiltonian::hamiltonian(&data, eta).expect("R̂ − ηI well conditioned");
    let schur = hamiltonian::schur(h).expect("dgees converges");
    let (hc, ec) = compressed_pencil(&data, eta);
    let qz = qz(hc, ec).expect("QZ converges");
    for stab in [true, false] {
        let ph = graph_solution(&schur.ordered_basis(stab).expect("ok").expect("split").basis)
            .expect("U₁ invertible");
        let pq = graph_solution(&qz.ordered_basis(stab).expect("ok").expect("split"))
            .expect("U₁ invertible");
        let tol = 1e-10 * max_abs(&pq);
        assert!(
            max_abs(&(&ph - &pq)) < tol,
            "stabilizing = {stab}: {ph} vs {pq}"
        );
    }
}

/// The balancing undoes a diagonal change of state coordinates: for the 3-state example in the
/// coordinates $x = T\tilde x$, $T = \operatorname{diag}(2^{-12}, 2^{9}, 2^{20})$, the balancing
/// $t'$ of the scaled data and $t$ of the original satisfy $t'_iT_i \approx t_i$ (to within
/// $2^{\pm2}$: `dgebal` picks powers of two by a norm criterion), and the input part, set by
/// $\hat R$ alone, is unchanged. Every balancing is a power of two.
#[test]
fn the_balancing_undoes_a_state_scaling() {
    let sys = three_state_example();
    let supply = SupplyRate::l2_gain(2, 2, 10.0).expect("valid");
    let data = data_of(&sys, &supply);
    let t = [2f64.powi(-12), 2f64.powi(9), 2f64.powi(20), 1.0, 1.0];
    let d = balancing(&data).expect("dgebal");
    let ds = balancing(&data.scaled(&t)).expect("dgebal");
    assert_eq!((d.len(), ds.len()), (5, 5));
    for i in 0..5 {
        let ratio = ds[i] * t[i] / d[i];
        assert!((0.25..=4.0).contains(&ratio), "{i}: {d:?} vs {ds:?}");
        assert!(relative_eq!(ds[i], 2f64.powi(ds[i].log2().round() as i32)));
    }
}

/// The balancing is the stated formula: $V$ the powers of two nearest $\hat r_{ii}^{-1/2}$, and
/// $T_i$ the power of two nearest $\sqrt{s_i/s_{n+i}}$ for `dgebal`'s scalings $s$ of the
/// $(2n + m)$-matrix $|\mathcal M| + \mathcal E$ of the $V$-scaled data, here recomputed with
/// `dgebal` on that matrix, for $n = 3, m = 2$, for a 5-state, 1-input system and for a
/// 3-state system with a weakly coupled state, slow or at unit speed.
#[test]
fn the_balancing_is_the_stated_formula() {
    let five = {
        let mut g = crate::generators::instances::rng(5);
        let a = crate::generators::instances::randn(&mut g, 5, 5) - DMatrix::identity(5, 5) * 4.0;
        let b = crate::generators::instances::randn(&mut g, 5, 1);
        let c = crate::generators::instances::randn(&mut g, 1, 5);
        StateSpace::new(a, b, c, dmatrix![0.5]).expect("valid")
    };
    // A weakly coupled slow state (its row and column far below 1, and unequal): the
    // identity in $\mathcal E$ keeps its scaling near 1, where `dgebal` on $|\mathcal M|$
    // alone would balance its tiny entries against each other.
    let weak = StateSpace::new(
        dmatrix![-1.0, 0.5, 1e-2; -0.3, -2.0, 1e-2; 1e-8, 1e-8, -1e-3],
        dmatrix![1.0; 1.0; 0.0],
        dmatrix![1.0, 1.0, 0.0],
        dmatrix![0.0],
    )
    .expect("valid");
    // The same at unit speed: $|\mathcal M|$'s diagonal entry 1 meets $\mathcal E$'s 1, so
    // $|\mathcal M| - \mathcal E$ would leave a zero there, and `dgebal`, which counts the
    // diagonal in its norms, would see another matrix.
    let weak_unit = StateSpace::new(
        dmatrix![-1.0, 0.5, 1e-2; -0.3, -2.0, 1e-2; 1e-8, 1e-8, -1.0],
        dmatrix![1.0; 1.0; 0.0],
        dmatrix![1.0, 1.0, 0.0],
        dmatrix![0.0],
    )
    .expect("valid");
    for (sys, m) in [
        (three_state_example(), 2),
        (five, 1),
        (weak, 1),
        (weak_unit, 1),
    ] {
        let supply = SupplyRate::l2_gain(m, m, 10.0).expect("valid");
        let data = data_of(&sys, &supply);
        let n = sys.n_x();
        let d = balancing(&data).expect("dgebal");
        let mut want: Vec<f64> = vec![1.0; n];
        want.extend((0..m).map(|i| schur::pow2_round(1.0 / data.rh[(i, i)].sqrt())));
        let mut mat = schur::extended_pencil(&data.scaled(&want), 0.0).map(f64::abs);
        for i in 0..2 * n {
            mat[(i, i)] += 1.0;
        }
        let big = (2 * n + m) as i32;
        let (mut ilo, mut ihi, mut info, mut sc) = (0, 0, 0, vec![0.0; 2 * n + m]);
        // SAFETY: `mat` is big × big column-major, `sc` has big entries.
        unsafe {
            lapack::dgebal(
                b'S',
                big,
                mat.as_mut_slice(),
                big,
                &mut ilo,
                &mut ihi,
                &mut sc,
                &mut info,
            )
        };
        assert_eq!(info, 0);
        for i in 0..n {
            want[i] = schur::pow2_round((sc[i] / sc[n + i]).sqrt());
        }
        assert_eq!(d, want, "n = {n}");
    }
}

/// A candidate whose $P$ has a zero (or negative) diagonal entry has no unit-diagonal form:
/// its `p_unit_min_eig` is $-\infty$, not a NaN from $0/0$, and it does not work.
#[test]
fn a_zero_diagonal_entry_gives_no_unit_diagonal_eigenvalue() {
    let sys = three_state_example();
    let supply = SupplyRate::l2_gain(2, 2, 10.0).expect("valid");
    for p in [
        dmatrix![1.0, 0.0, 0.0; 0.0, 0.0, 0.0; 0.0, 0.0, 1.0],
        dmatrix![1.0, 0.0, 0.0; 0.0, -1.0, 0.0; 0.0, 0.0, 1.0],
    ] {
        let c = evaluate(&sys, &supply, &[1.0; 5], p, 0.1, true, 0.0);
        assert_eq!(c.p_unit_min_eig, f64::NEG_INFINITY);
        assert!(!c.works());
    }
    let c = evaluate(
        &sys,
        &supply,
        &[1.0; 5],
        DMatrix::identity(3, 3),
        0.1,
        true,
        0.0,
    );
    assert!(relative_eq!(c.p_unit_min_eig, 1.0, max_relative = 1e-12));
}

/// The search's margin is the stated formula: `meets_margin` iff $\lambda_{\min}$ of the
/// unit-diagonal $P$ is positive and $\lambda_{\max}(DM(P)D) \le -$`RICCATI_MARGIN_FRACTION`$\cdot\eta$
/// (exactly at the bound included), whatever the other fields; `works` asks the same margin,
/// and a unit-diagonal $\lambda_{\min}$ strictly above `RICCATI_DEFINITE_RTOL`$\cdot n$.
#[test]
fn the_search_margin_is_the_stated_formula() {
    let sys = lag(-1.0);
    let supply = SupplyRate::l2_gain(1, 1, 2.0).expect("valid");
    let base = both(&sys, &supply, &data_of(&sys, &supply), &[1.0, 1.0])
        .into_iter()
        .find(|c| c.stabilizing)
        .expect("the stabilizing solution");
    let eta = 1e-3;
    let bound = -RICCATI_MARGIN_FRACTION * eta;
    let with = |unit: f64, lmax: f64| RiccatiCandidate {
        eta,
        p_unit_min_eig: unit,
        balanced_lmi_max_eig: lmax,
        ..base.clone()
    };
    assert!(with(0.5, bound).meets_margin());
    assert!(with(1e-300, 2.0 * bound).meets_margin());
    assert!(!with(0.5, bound * (1.0 - 1e-12)).meets_margin());
    assert!(!with(0.0, bound).meets_margin());
    assert!(!with(-0.5, 2.0 * bound).meets_margin());
    // `works` on P = 1 (definite) is decided by the same margin.
    let definite = RiccatiCandidate {
        p: DMatrix::identity(1, 1),
        ..with(1.0, bound)
    };
    assert!(definite.works());
    assert!(!RiccatiCandidate {
        balanced_lmi_max_eig: bound * (1.0 - 1e-12),
        ..definite.clone()
    }
    .works());
    // … and needs the unit-diagonal λ_min strictly above RICCATI_DEFINITE_RTOL·n.
    let floor = crate::tolerance::scaled(crate::tolerance::RICCATI_DEFINITE_RTOL, 1.0, 1);
    assert!(!RiccatiCandidate {
        p_unit_min_eig: floor,
        ..definite.clone()
    }
    .works());
    assert!(RiccatiCandidate {
        p_unit_min_eig: floor * (1.0 + 1e-12),
        ..definite
    }
    .works());
}

/// The tightenings tried after $\eta_0$ are the stated schedule: [`ETA_UP_TRIES`] tenfold
/// larger ones, or [`ETA_TRIES`]$- 1$ tenfold smaller ones, ending before the first that
/// reaches the cap (a value equal to the cap is not tried).
#[test]
fn the_tightenings_tried_are_the_stated_schedule() {
    let eta0 = 1e-3;
    let up1 = eta0 * 10.0;
    let up2 = up1 * 10.0;
    assert_eq!(ETA_UP_TRIES, 2);
    assert_eq!(tightening_schedule(eta0, true, 1.0), vec![up1, up2]);
    assert_eq!(tightening_schedule(eta0, true, up2), vec![up1]);
    assert_eq!(tightening_schedule(eta0, true, up1), Vec::<f64>::new());
    let mut down = vec![eta0 / 10.0];
    while down.len() < ETA_TRIES - 1 {
        down.push(down[down.len() - 1] / 10.0);
    }
    assert_eq!(tightening_schedule(eta0, false, 1.0), down);
    assert_eq!(
        tightening_schedule(eta0, false, eta0 / 10.0),
        Vec::<f64>::new()
    );
}

/// The search stops at the first candidate `accept` takes: `accept` is never called again once
/// it has returned true, and that candidate is the last returned; with nothing taken, the first
/// candidate that works is the last returned. Here `accept` takes the
/// first candidate that does not work, on lightly damped resonances at L2 supplies just above
/// their gain, the search restarted from tightenings too large for the margin (the first
/// ones set aside, $\eta_0$ raised towards the cap), where such candidates occur.
#[test]
fn the_search_stops_at_the_first_candidate_taken() {
    let (mut searched, mut worked) = (0, 0);
    for (zeta, above) in [
        (1e-3, 1e-6),
        (1e-2, 1e-6),
        (1e-3, 1e-3),
        (1e-2, 1e-2),
        (0.1, 1e-3),
    ] {
        let sys = StateSpace::new(
            dmatrix![0.0, 1.0; -1.0, -2.0 * zeta],
            dmatrix![0.0; 1.0],
            dmatrix![1.0, 0.0],
            dmatrix![0.0],
        )
        .expect("valid");
        let peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        let supply = SupplyRate::l2_gain(1, 1, peak * (1.0 + above)).expect("valid");
        for raise in [1e1, 1e2, 1e3, 1e4] {
            let mut search = RiccatiSearch::start(&sys, &supply, &[], |_| false)
                .expect("runs")
                .expect("the route applies");
            search.first.clear();
            search.eta0 = (search.eta0 * raise).min(0.99 * search.cap);
            let (mut taken, mut after) = (None, 0);
            let out = search
                .rest_until(&[], |c| {
                    if taken.is_some() {
                        after += 1;
                    }
                    let take = !c.works();
                    if take && taken.is_none() {
                        taken = Some(c.clone());
                    }
                    take
                })
                .expect("runs");
            if let Some(c) = taken {
                searched += 1;
                assert_eq!(after, 0, "ζ = {zeta}");
                assert_eq!(out.last(), Some(&c), "ζ = {zeta}");
            }
            // Nothing taken: a working candidate ends the search.
            let all = search.rest_until(&[], |_| false).expect("runs");
            if let Some(k) = all.iter().position(RiccatiCandidate::works) {
                worked += 1;
                assert_eq!(k + 1, all.len(), "ζ = {zeta}, raised {raise}");
            }
        }
    }
    assert!(
        searched > 0 && worked > 0,
        "{searched} taken, {worked} working"
    );
}

/// The route does not apply without a positive margin: for $1/(s + 1)$, whose gain is 1, the
/// L2 supply at $\gamma = 1/2$ (a margin below 0) starts no search, and at $\gamma = 2$ it does.
#[test]
fn no_search_starts_without_a_positive_margin() {
    let sys = lag(-1.0);
    for (gamma, applies) in [(0.5, false), (2.0, true)] {
        let supply = SupplyRate::l2_gain(1, 1, gamma).expect("valid");
        let search = RiccatiSearch::start(&sys, &supply, &[], |_| false).expect("runs");
        assert_eq!(search.is_some(), applies, "γ = {gamma}");
    }
}

/// Every tightening stays below the cap $0.9\,\lambda_{\min}(\hat R)$ of the balanced data (so
/// that $\hat R - \eta I \succ 0$), the first included: for a two-input system whose balanced
/// $\hat R$ has off-diagonal entries (and a least eigenvalue away from 1, where `*` and `/`
/// agree), the cap is that fraction of its least eigenvalue, and $\eta_0$ is at most the cap.
#[test]
fn the_tightening_cap_is_a_fraction_of_the_least_eigenvalue_of_r_hat() {
    let sys = StateSpace::new(
        dmatrix![-1.0, 0.0; 0.0, -2.0],
        dmatrix![1.0, 0.5; 0.0, 1.0],
        dmatrix![1.0, 0.0; 0.0, 1.0],
        dmatrix![0.3, 0.0; 0.2, 0.1],
    )
    .expect("valid");
    let supply = SupplyRate::l2_gain(2, 2, 5.0).expect("valid");
    let search = RiccatiSearch::start(&sys, &supply, &[], |_| false)
        .expect("runs")
        .expect("the route applies");
    let least = crate::linalg::lambda_min(&search.bal.rh);
    assert!(
        least > 0.0 && (least - 1.0).abs() > 0.1,
        "λ_min(R̂) = {least}"
    );
    assert!(relative_eq!(
        search.cap,
        ETA_CAP_FRACTION * least,
        max_relative = 1e-15
    ));
    assert!(search.eta0 > 0.0 && search.eta0 <= search.cap);
}

/// Best first is the stated order: the working candidates by increasing $\|P\|_F$, then the
/// others by decreasing $\lambda_{\min}$ of the unit-diagonal $P$.
#[test]
fn candidates_are_sorted_best_first() {
    let eta = 1e-3;
    let cand = |p: f64, unit: f64, lmax: f64| RiccatiCandidate {
        p: DMatrix::identity(1, 1) * p,
        eta,
        stabilizing: true,
        residual: 0.0,
        p_unit_min_eig: unit,
        lmi: -DMatrix::identity(2, 2),
        scaling: vec![1.0; 2],
        balanced_lmi_max_eig: lmax,
    };
    let (working, failing) = (-eta, 0.0);
    let mut all = vec![
        cand(1.0, 0.1, failing),
        cand(2.0, 1.0, working),
        cand(1.0, 0.5, failing),
        cand(1.0, 1.0, working),
    ];
    assert!(all[1].works() && all[3].works() && !all[0].works() && !all[2].works());
    sort_best_first(&mut all);
    let order: Vec<(f64, f64)> = all
        .iter()
        .map(|c| (c.p[(0, 0)], c.p_unit_min_eig))
        .collect();
    assert_eq!(order, vec![(1.0, 1.0), (2.0, 1.0), (1.0, 0.5), (1.0, 0.1)]);
}

/// The search stops after a tightening exactly when a candidate was taken or works, or when,
/// going up, none meets the margin any more (all sixteen cases).
#[test]
fn the_search_stops_on_a_taken_or_working_candidate_or_a_lost_margin() {
    for bits in 0..16u8 {
        let [taken, works, up, clean] = [0, 1, 2, 3].map(|k| bits & (1 << k) != 0);
        let want = taken || works || (up && !clean);
        assert_eq!(
            search_stops(taken, works, up, clean),
            want,
            "taken {taken}, works {works}, up {up}, clean {clean}"
        );
    }
}

/// The downward start is one tenfold step above a hinted tightening that is positive and more
/// than tenfold below $\eta_0 = 1$, and $\eta_0$ otherwise: a hinted value of 0, a negative or
/// NaN one, one at $\eta_0/10$ exactly and one above it.
#[test]
fn the_downward_search_starts_above_a_smaller_positive_hint() {
    let same = |a: f64, b: f64| relative_eq!(a, b, epsilon = 0.0, max_relative = 1e-15);
    assert!(same(hinted_start(1.0, 0.01), 0.1));
    assert!(same(hinted_start(1.0, 0.0625), 0.625));
    for hinted in [0.0, -0.01, f64::NAN, 0.1, 0.5, 2.0] {
        assert!(same(hinted_start(1.0, hinted), 1.0), "hinted {hinted}");
    }
}

/// Where the rest of the search starts: at $\eta_0$ going up (whatever the hints) and without
/// hints; going down with the peak of a narrow resonance as the hint ($\zeta = 10^{-3}$, L2
/// supply $10^{-9}$ above the gain: the grid, which has the damped frequency $\omega_0\sqrt{1 - \zeta^2}$ but not the peak, overshoots), below $\eta_0$, at the hinted
/// start of half the margin re-estimated there.
#[test]
fn the_search_restarts_from_the_margin_at_the_hints_only_going_down() {
    let (zeta, w0) = (1e-3, 3.0);
    let sys = StateSpace::new(
        dmatrix![0.0, 1.0; -w0 * w0, -2.0 * zeta * w0],
        dmatrix![0.0; 1.0],
        dmatrix![w0 * w0, 0.0],
        dmatrix![0.0],
    )
    .expect("valid");
    let peak = w0 * (1.0 - 2.0 * zeta * zeta).sqrt();
    let gain = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    let supply = SupplyRate::l2_gain(1, 1, gain * (1.0 + 1e-9)).expect("valid");
    let search = RiccatiSearch::start(&sys, &supply, &[], |_| false)
        .expect("runs")
        .expect("the route applies");
    let hints = [peak];
    let same = |a: f64, b: f64| relative_eq!(a, b, epsilon = 0.0, max_relative = 1e-15);
    assert!(same(search.rest_start(true, &hints).unwrap(), search.eta0));
    assert!(same(search.rest_start(false, &[]).unwrap(), search.eta0));
    let mu = margin_estimate(
        &sys,
        &search.supply,
        &search.bal,
        &search.d,
        &hints,
        MarginFrequencies::GridAndHints,
    )
    .unwrap();
    let down = search.rest_start(false, &hints).unwrap();
    assert!(down < search.eta0, "{down} vs η₀ = {}", search.eta0);
    assert!(same(
        down,
        hinted_start(search.eta0, RICCATI_ETA_FRACTION * mu)
    ));
}
