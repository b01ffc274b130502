//! The certificate offered to the level set ([`super::frequency_side`]) against the plain
//! route: level set, then [`super::certify_near`].

use super::*;
use crate::generators::{families, instances};
use crate::kyp::indices::{conic_radius_squared, index, sqrt_outward, IndexAnswer};

/// The level set of the family alone (no certificate offered), at the width the index asks.
fn plain_level_set(sys: &StateSpace, f: &Family) -> Result<LevelSet, KypError> {
    let fam = &f.fam;
    crate::kyp::levelset::level_set_index(
        sys,
        &fam.q0,
        &fam.q1,
        &fam.s0,
        &fam.s1,
        &fam.r0,
        &fam.r1,
        f.maximize,
        LEVEL_SET_RTOL,
    )
}

/// Offering the first level's certificate to the level set changes no bit of the answer. On
/// lightly damped systems whose first bound is at the peak, the certified $\mathcal L_2$ gain
/// is exactly $\sqrt{\theta}$ (rounded up) for $\theta$ the plain level set's feasible side backed off by
/// $10^{-9}$ (what [`certify_near`] certifies after the level test), and the frequency side and
/// its frequency are the plain level set's. The offer was made at that $\theta$: proved by its
/// first Riccati tightening (the level set then returns $\theta$ itself as its feasible side)
/// or left to certification, which starts at the same $\theta$. The certificate passes the rigorous
/// check at $\theta$.
#[test]
fn the_offered_certificate_is_the_one_after_the_level_test() {
    let mut taken = [0, 0];
    for seed in 0..4u64 {
        let mut rng = instances::rng(7100 + seed);
        let sys = families::lightly_damped(&mut rng, 4 + 2 * (seed as usize % 2), 1, 1, seed < 2);
        let f = super::super::family(&sys, &IndexKind::L2Gain).expect("square");
        let plain = plain_level_set(&sys, &f).expect("a bracket");
        let LevelSet::Bracket {
            feasible,
            infeasible,
            omega,
        } = plain
        else {
            panic!("{plain:?}")
        };
        let answer = index(&sys, &IndexKind::L2Gain, &KypSettings::default()).expect("index");
        let IndexAnswer::Certified(b) = answer else {
            panic!("seed {seed}: {answer:?}")
        };
        let th = backed_off(&sys, &f, feasible, BACKOFF_STEPS[0], true);
        let bits = |x: f64| x.to_bits();
        assert_eq!(
            (bits(b.value), bits(b.lower), bits(b.omega)),
            (
                bits(sqrt_outward(th, true)),
                bits(sqrt_outward(infeasible, false)),
                bits(omega)
            ),
            "seed {seed}: {b:?} against θ = {th:e}, [{feasible:e}, {infeasible:e}] at {omega:e}"
        );
        // The offer was made at that θ; when its first tightening proved it, the level test
        // was saved (the level set's feasible side is the certified θ), otherwise
        // certification resumed it.
        let side = frequency_side(&sys, &IndexKind::L2Gain, &f, &KypSettings::default());
        let Ok(FrequencySide::Bracket {
            theta_start,
            offered: Some(o),
            ..
        }) = side
        else {
            panic!("seed {seed}: no offer")
        };
        assert_eq!(bits(o.theta), bits(th), "seed {seed}");
        let proved = o.attempt.out.certificate.is_some();
        let start = if proved { th } else { feasible };
        assert_eq!(
            bits(theta_start),
            bits(start),
            "seed {seed}, proved: {proved}"
        );
        taken[usize::from(proved)] += 1;
        let supply = supply_at(&f.fam, th).expect("a supply");
        let check =
            crate::kyp::check_certificate(&sys, &supply, &b.certificate.p).expect("dimensions");
        assert!(check.accepted, "seed {seed}: {check:?}");
    }
    // Both ways are exercised: an offer proved by its first tightening, and one resumed.
    assert!(taken[0] > 0 && taken[1] > 0, "{taken:?}");
}

/// The search below an indefinite frequency optimum, on a proof that holds exactly for
/// $\theta \le -5/2$ (as for MaxQ of $(s - 1)/(s + 1)$, see `kyp_no_value`), from
/// $\theta^\star = -0.9$ backed off by $\beta|\theta^\star|$: the back-offs $10^{-2} \dots 1$
/// fail (the last at $\theta = -1.8$), $\beta = 3$ proves $\theta = -3.6$ (six proofs tried),
/// and bisection between $-1.8$ and $-3.6$ stops once the two are within
/// $\tau(|\theta_{\rm good}| + |\theta_{\rm failed}|) \approx 5\tau$, $\tau$ = `LEVEL_SET_RTOL`:
/// after $\lceil\log_2(1.8/(5\tau))\rceil = 32$ halvings. The answer is proved ($\le -5/2$) and
/// within $5\tau$ of it. Nothing proves when the proof never holds.
#[test]
fn the_storage_side_search_bisects_to_the_last_proved_value() {
    let at = |beta: f64| -0.9 - beta * 0.9;
    let mut calls = 0;
    let found = storage_side_search(at, |th| {
        calls += 1;
        Ok((th <= -2.5).then_some(th))
    })
    .expect("no error");
    let (good, proof) = found.expect("θ = -3.6 proves");
    assert_eq!(good.to_bits(), proof.to_bits());
    assert!(
        (-2.5 - 5.0 * LEVEL_SET_RTOL..=-2.5).contains(&good),
        "{good:e}"
    );
    let halvings = (1.8 / (5.0 * LEVEL_SET_RTOL)).log2().ceil() as usize;
    assert_eq!((halvings, calls), (32, 6 + 32));
    let none = storage_side_search(at, |_| Ok(None::<f64>)).expect("no error");
    assert!(none.is_none());
}

/// The index SDP of the fallback ([`sdp_optimum`], taken when the pencil fails) is the index to
/// the solver's accuracy, its cap at the frequency bound relaxed by `CAP_SLACK` inactive on
/// either side: $1/(s + a)$ has $\gamma^2 = 1/a^2$ (minimized) and OSP index $\varepsilon = a$
/// (maximized), $(s + b)/(s + a)$ with $b < a$ the ISP index $\delta = b/a$, and that system
/// less 3 the negative $\delta = b/a - 3$ (where the cap's sign matters).
#[test]
fn the_index_sdp_is_the_index_under_a_loose_cap() {
    let ss = |a: f64, c: f64, d: f64| {
        StateSpace::new(
            nalgebra::dmatrix![-a],
            nalgebra::dmatrix![1.0],
            nalgebra::dmatrix![c],
            nalgebra::dmatrix![d],
        )
        .expect("valid")
    };
    let settings = KypSettings::default();
    for a in [0.5, 3.0] {
        let lag = ss(a, 1.0, 0.0);
        let (b, sum) = (0.25 * a, ss(a, 0.25 * a - a, 1.0));
        let shifted = ss(a, b - a, -2.0);
        for (sys, kind, want) in [
            (&lag, IndexKind::L2Gain, 1.0 / (a * a)),
            (&lag, IndexKind::Osp, a),
            (&sum, IndexKind::Isp, b / a),
            (&shifted, IndexKind::Isp, b / a - 3.0),
        ] {
            let f = super::super::family(sys, &kind).expect("square");
            let got = sdp_optimum(sys, &kind, &f, want, &settings).expect("solved");
            assert!(
                approx::relative_eq!(got, want, epsilon = 0.0, max_relative = 1e-6),
                "{} of a = {a}: {got} vs {want}",
                kind.name()
            );
        }
    }
}

/// The index SDP does not depend on the realisation: $G = t/(s + t)$, $t = 10^6$, realised
/// with $B = t^2$, $C = 1/t$ has $\gamma^2 = 1$ and OSP index $\varepsilon = 1$ ($\operatorname{Re}
/// G = |G|^2$), found to the solver's accuracy because the SDP is solved in balanced
/// coordinates ($B = C = \sqrt t$).
#[test]
fn the_index_sdp_balances_a_fast_pole() {
    let t = 1e6;
    let sys = StateSpace::new(
        nalgebra::dmatrix![-t],
        nalgebra::dmatrix![t * t],
        nalgebra::dmatrix![1.0 / t],
        nalgebra::dmatrix![0.0],
    )
    .expect("valid");
    let settings = KypSettings::default();
    for kind in [IndexKind::L2Gain, IndexKind::Osp] {
        let f = super::super::family(&sys, &kind).expect("square");
        let got = sdp_optimum(&sys, &kind, &f, 1.0, &settings).expect("solved");
        assert!(
            approx::relative_eq!(got, 1.0, epsilon = 0.0, max_relative = 1e-6),
            "{}: {got}",
            kind.name()
        );
    }
}

/// A singular pencil takes the fallback (grid bound and index SDP) up to the SDP's size limit
/// and no further. For $G = \operatorname{diag}(1/(s + 1), 0)$ the second channel leaves the
/// pencil singular for every θ (a column $(0, 0, e_2)$ in its kernel), and the level set fails
/// for OSP and ISP (the premise, checked). The indices are those of the first channel with the
/// second's $0$: $\varepsilon = 1$ and $\delta = \min(\inf_\omega \operatorname{Re} G_{11}, 0) =
/// 0$; each bracket contains its index, is narrower than $10^{-6}$, and its certificate passes
/// the rigorous check; the upper side, the grid bound proved by a witness, is within $10^{-13}$
/// of the index. With the limit at $n_x = 1$ the fallback runs; below it the pencil's error is
/// the answer.
#[test]
fn a_singular_pencil_takes_the_fallback_within_the_sdp_limit() {
    let sys = StateSpace::new(
        nalgebra::dmatrix![-1.0],
        nalgebra::dmatrix![1.0, 0.0],
        nalgebra::dmatrix![1.0; 0.0],
        nalgebra::DMatrix::zeros(2, 2),
    )
    .expect("valid");
    let at_limit = KypSettings {
        sdp_max_states: 1,
        ..KypSettings::default()
    };
    let below = KypSettings {
        sdp_max_states: 0,
        ..KypSettings::default()
    };
    for (kind, want) in [(IndexKind::Osp, 1.0), (IndexKind::Isp, 0.0)] {
        let f = super::super::family(&sys, &kind).expect("square");
        let level_set = plain_level_set(&sys, &f);
        assert!(level_set.is_err(), "the premise: {level_set:?}");
        let answer = index(&sys, &kind, &at_limit).expect("the fallback answers");
        let IndexAnswer::Certified(b) = answer else {
            panic!("{}: {answer:?}", kind.name())
        };
        assert!(
            b.lower <= want && want <= b.upper && b.upper - b.lower <= 1e-6,
            "{}: {b:?}",
            kind.name()
        );
        // The grid bound is proved a few rounding steps out (relative to the index, or to a
        // thousandth of the data at an index of 0).
        assert!(b.upper - want <= 1e-13, "{}: {b:?}", kind.name());
        let supply = supply_at(&f.fam, b.value).expect("a supply");
        assert_eq!(supply, b.supply, "{}: θ is the index itself", kind.name());
        let check =
            crate::kyp::check_certificate(&sys, &supply, &b.certificate.p).expect("dimensions");
        assert!(check.accepted, "{}: {check:?}", kind.name());
        assert!(index(&sys, &kind, &below).is_err(), "{}", kind.name());
    }
}

/// A bracket in $\gamma$ or $r$ claims no more than its θ proves: for the $\mathcal L_2$ gain
/// and the conic radius about $c = 0.3$ of lightly damped and spread systems, the certified
/// (upper) side squared is at least the certified supply's $\theta$ ($R = \gamma^2 I$, or
/// $R = (r^2 - c^2)I$ with $r^2$ bounded from above), the lower side squared is at most the
/// proved frequency side's θ, `value` is the upper side, and `supply` is the supply the
/// certificate passes the rigorous check for.
#[test]
fn square_root_sides_claim_no_more_than_their_theta() {
    let settings = KypSettings::default();
    let c = 0.3;
    for seed in 0..6u64 {
        let mut rng = instances::rng(7300 + seed);
        let sys = if seed % 2 == 0 {
            families::lightly_damped(&mut rng, 4, 1, 1, seed < 3)
        } else {
            families::spread(&mut rng, 3, 1, 1, 3.0, true)
        };
        for kind in [IndexKind::L2Gain, IndexKind::Conic { center: c }] {
            let f = super::super::family(&sys, &kind).expect("square");
            let Ok(FrequencySide::Bracket { freq, .. }) =
                frequency_side(&sys, &kind, &f, &settings)
            else {
                panic!("seed {seed}: no bracket")
            };
            let answer = index(&sys, &kind, &settings).expect("index");
            let IndexAnswer::Certified(b) = answer else {
                panic!("seed {seed}: {answer:?}")
            };
            let name = kind.name();
            assert_eq!(b.value.to_bits(), b.upper.to_bits(), "seed {seed} {name}");
            let r = b.supply.r()[(0, 0)];
            let (theta_cert, theta_freq) = match kind {
                IndexKind::Conic { .. } => {
                    let rf = supply_at(&f.fam, freq).expect("a supply").r()[(0, 0)];
                    (
                        conic_radius_squared(r, c, true),
                        conic_radius_squared(rf, c, false),
                    )
                }
                _ => (r, freq),
            };
            assert!(
                b.upper.mul_add(b.upper, -theta_cert) >= 0.0,
                "seed {seed} {name}: {b:?}"
            );
            assert!(
                b.lower.mul_add(b.lower, -theta_freq) <= 0.0,
                "seed {seed} {name}: {b:?}"
            );
            let check =
                crate::kyp::check_certificate(&sys, &b.supply, &b.certificate.p).expect("dims");
            assert!(check.accepted, "seed {seed} {name}: {check:?}");
        }
    }
}
