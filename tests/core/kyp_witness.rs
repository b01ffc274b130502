//! Frequency witnesses are proofs (`src/kyp/witness_proof.rs`): the floating-point proof of
//! $v^*\Pi(j\omega)v < 0$ against closed forms, exactly lossless data (where every evaluated
//! negative value is rounding) and an independent complex LU evaluation.

use nalgebra::{dmatrix, Complex, DMatrix};
use proptest::prelude::*;
use qsr_sched::__kyp_pencil_testing::{dot2_with_error, prove_frequency_witness};
use qsr_sched::generators;
use qsr_sched::kyp::{verify, KypSettings, Verdict, Witness};
use qsr_sched::{StateSpace, SupplyRate};

type C = Complex<f64>;

fn ss(a: DMatrix<f64>, b: DMatrix<f64>, c: DMatrix<f64>, d: DMatrix<f64>) -> StateSpace {
    StateSpace::new(a, b, c, d).unwrap()
}

/// $v^*\Pi(j\omega)v$ by a complex LU solve written here, and the size of its terms.
fn phi_reference(sys: &StateSpace, supply: &SupplyRate, omega: f64, v: &[C]) -> (f64, f64) {
    let n = sys.n_x();
    let cm = |m: &DMatrix<f64>| m.map(|x| C::new(x, 0.0));
    let vv = nalgebra::DVector::from_column_slice(v);
    let y = if omega.is_finite() && n > 0 {
        let k = DMatrix::from_fn(n, n, |i, j| {
            C::new(-sys.a()[(i, j)], if i == j { omega } else { 0.0 })
        });
        let x = k.lu().solve(&(cm(sys.b()) * &vv)).unwrap();
        cm(sys.c()) * x + cm(sys.d()) * &vv
    } else {
        cm(sys.d()) * &vv
    };
    let (q, s, r) = (cm(supply.q()), cm(supply.s()), cm(supply.r()));
    let phi = (y.adjoint() * &q * &y)[(0, 0)].re
        + 2.0 * (y.adjoint() * &s * &vv)[(0, 0)].re
        + (vv.adjoint() * &r * &vv)[(0, 0)].re;
    let ya = y.map(|z| z.norm());
    let va = vv.map(|z| z.norm());
    let size = (ya.transpose() * supply.q().abs() * &ya)[(0, 0)]
        + 2.0 * (ya.transpose() * supply.s().abs() * &va)[(0, 0)]
        + (va.transpose() * supply.r().abs() * &va)[(0, 0)];
    (phi, size)
}

fn prove(sys: &StateSpace, supply: &SupplyRate, omega: f64, v: &[C]) -> Option<f64> {
    let re: Vec<f64> = v.iter().map(|z| z.re).collect();
    let im: Vec<f64> = v.iter().map(|z| z.im).collect();
    prove_frequency_witness(sys, supply, omega, &re, &im)
}

/// The resonator $1/(s^2 + 2\zeta s + 1)$, $\zeta = 10^{-4}$: with $\gamma$ a relative $10^{-9}$
/// below $\|G\|_\infty = |G(j\omega_p)|$, $\omega_p = \sqrt{1 - 2\zeta^2}$, the witness at
/// $\omega_p$ is proved and its bound lies above the closed form $\gamma^2 - |G(j\omega_p)|^2$ and
/// within $10^{-12}|G|^2$ of it; a relative $10^{-9}$ above the norm nothing is proved.
#[test]
fn a_resonance_witness_is_proved_to_a_relative_1e_minus_9() {
    let z = 1e-4;
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, -2.0 * z],
        dmatrix![0.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    let wp = (1.0 - 2.0 * z * z).sqrt();
    let g2 = 1.0 / ((1.0 - wp * wp).powi(2) + (2.0 * z * wp).powi(2));
    let one = [C::new(1.0, 0.0)];
    let below = (g2.sqrt() * (1.0 - 1e-9)).powi(2);
    let supply = SupplyRate::l2_gain(1, 1, below.sqrt()).unwrap();
    let bound = prove(&sys, &supply, wp, &one).expect("proved");
    let exact = below - g2;
    assert!(
        bound >= exact && bound - exact <= 1e-12 * g2,
        "{bound} vs {exact}"
    );
    let above = SupplyRate::l2_gain(1, 1, g2.sqrt() * (1.0 + 1e-9)).unwrap();
    for w in [wp, 1.0, 0.999, 1.001, 0.0, f64::INFINITY] {
        assert_eq!(prove(&sys, &above, w, &one), None, "ω = {w}");
    }
}

/// ISP of $G = 1 - s/(s^2 + 0.2s + 1)$: $G(j) = -4$ exactly, so $\delta = -4 + 4\cdot10^{-9}$ is
/// refuted at $\omega = 1$ (for $v$ real or complex) and $\delta = -4 - 4\cdot10^{-9}$ is not.
#[test]
fn an_isp_witness_is_proved_at_its_closed_form() {
    let sys = ss(
        dmatrix![0.0, 1.0; -1.0, -0.2],
        dmatrix![0.0; 1.0],
        dmatrix![0.0, -1.0],
        dmatrix![1.0],
    );
    let isp = |delta: f64| SupplyRate::new(dmatrix![0.0], dmatrix![0.5], dmatrix![-delta]).unwrap();
    let v = [C::new(0.6, -0.8)];
    let delta = -4.0 + 4e-9;
    let bound = prove(&sys, &isp(delta), 1.0, &v).expect("proved");
    // φ = Re(v̄Gv) − δ|v|² = −(4 + δ)|v|² (4 + δ is exact in floating point).
    let exact = -(4.0 + delta) * (v[0].norm_sqr());
    assert!(
        bound >= exact - 1e-15 * 4.0 && bound - exact <= 1e-13 * 4.0,
        "{bound} vs {exact}"
    );
    assert_eq!(prove(&sys, &isp(-4.0 - 4e-9), 1.0, &v), None);
}

/// The all-pass $G = (1 - s)/(1 + s)$ has $|G(j\omega)| = 1$ exactly, so with $\gamma = 1$ the
/// form is 0 at every frequency: no witness is ever proved, however the rounding falls.
#[test]
fn an_all_pass_at_its_norm_is_never_refuted() {
    let sys = ss(dmatrix![-1.0], dmatrix![2.0], dmatrix![1.0], dmatrix![-1.0]);
    let supply = SupplyRate::l2_gain(1, 1, 1.0).unwrap();
    for k in 0..400 {
        let w = 10f64.powf(-4.0 + 8.0 * k as f64 / 399.0);
        let v = [C::new(0.3 + k as f64 * 1e-3, 1.0 / (k as f64 + 1.0))];
        assert_eq!(prove(&sys, &supply, w, &v), None, "ω = {w}");
    }
}

/// Exactly lossless data: $A = W - W^\top$ skew-symmetric in floating point, $C = B^\top$,
/// $D = E - E^\top$, so $G(j\omega) + G(j\omega)^* = 0$ and the passivity form $\operatorname{Re}
/// v^*G(j\omega)v$ vanishes at every $\omega$ and $v$. No witness is proved at any frequency,
/// including right beside the poles (where $j\omega I - A$ is nearly singular).
#[test]
fn exactly_lossless_data_is_never_refuted() {
    let mut rng = generators::instances::rng(7);
    for trial in 0..20 {
        let (n, m) = (2 + trial % 5, 1 + trial % 3);
        let w = generators::instances::randn(&mut rng, n, n);
        let e = generators::instances::randn(&mut rng, m, m);
        let b = generators::instances::randn(&mut rng, n, m);
        let sys = ss(
            &w - w.transpose(),
            b.clone(),
            b.transpose(),
            &e - e.transpose(),
        );
        let supply = SupplyRate::passive(m).unwrap();
        let poles: Vec<f64> = sys.poles().iter().map(|p| p.im.abs()).collect();
        let mut freqs = vec![0.0, 0.5, 3.0, f64::INFINITY];
        for p in &poles {
            freqs.extend([p * (1.0 + 1e-9), p * (1.0 - 1e-12), p * 1.01]);
        }
        for (k, &om) in freqs.iter().enumerate() {
            let v: Vec<C> = (0..m)
                .map(|i| C::new(1.0 / (1 + i + k) as f64, (i as f64 - 0.5) * 0.7))
                .collect();
            assert_eq!(
                prove(&sys, &supply, om, &v),
                None,
                "trial {trial}, ω = {om}"
            );
        }
    }
}

/// Dot2 is exact where plain summation loses everything: $(1 + 2^{-30})(1 - 2^{-30}) - 1 =
/// -2^{-60}$ exactly, which plain summation rounds to 0; Dot2's result lies within its proved
/// bound of $-2^{-60}$, and that bound is below $10^{-29}$.
#[test]
fn dot2_is_accurate_where_plain_summation_cancels() {
    let e = 2f64.powi(-30);
    let (x, y) = ([1.0 + e, -1.0], [1.0 - e, 1.0]);
    let exact = -2f64.powi(-60);
    let (s, err) = dot2_with_error(&x, &y);
    assert!((s - exact).abs() <= err && err < 1e-29, "{s} ± {err}");
    let plain: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
    assert!(
        plain.abs() < 1e-30,
        "plain summation is not accurate here: {plain}"
    );
}

proptest! {
    #![proptest_config(generators::proptest_config(32, "proptest-regressions/kyp_witness.txt"))]

    /// Soundness and tightness against an independent evaluation: for random stable systems,
    /// supplies, frequencies and directions, a proved bound is $\ge v^*\Pi(j\omega)v$ as computed
    /// by a complex LU solve (up to $10^{-12}$ of the size of its terms, that solve's own
    /// rounding), and a form below $-10^{-9}$ of that size is always proved.
    #[test]
    fn proved_bounds_are_upper_bounds_and_tight(
        sys in generators::stable_system(4, 2, 2),
        q in generators::matrix(2, 2), s in generators::matrix(2, 2), r in generators::matrix(2, 2),
        lw in -2.0..2.0f64, v in generators::matrix(2, 2),
    ) {
        let supply = SupplyRate::new(&q + q.transpose(), s, &r + r.transpose()).unwrap();
        let omega = 10f64.powf(lw);
        let dir = [C::new(v[(0, 0)], v[(0, 1)]), C::new(v[(1, 0)], v[(1, 1)])];
        let (phi, size) = phi_reference(&sys, &supply, omega, &dir);
        match prove(&sys, &supply, omega, &dir) {
            Some(bound) => {
                prop_assert!(bound < 0.0);
                prop_assert!(phi <= bound + 1e-12 * size, "φ = {phi:e} above the proved bound {bound:e}");
                prop_assert!(bound - phi <= 1e-10 * size, "bound {bound:e} far above φ = {phi:e}");
            }
            None => prop_assert!(phi >= -1e-9 * size, "φ = {phi:e} (size {size:e}) not proved"),
        }
    }
}

/// `verify`'s witnesses carry their proof: on generated systems with supplies refuted by a
/// margin, every frequency witness's `value_bound` is negative, at least the form evaluated
/// here, and proved again by the wrapper.
#[test]
fn verify_witnesses_carry_a_proved_bound() {
    let mut rng = generators::instances::rng(11);
    let mut seen = 0;
    for _ in 0..30 {
        let sys = generators::families::lightly_damped(&mut rng, 2, 1, 1, true);
        let supply = SupplyRate::passive(1).unwrap();
        if let Verdict::NotDissipative(Witness::Frequency {
            omega,
            direction_re,
            direction_im,
            value_bound,
            ..
        }) = verify(&sys, &supply, &KypSettings::default()).unwrap()
        {
            seen += 1;
            let dir: Vec<C> = direction_re
                .iter()
                .zip(&direction_im)
                .map(|(a, b)| C::new(*a, *b))
                .collect();
            let (phi, size) = phi_reference(&sys, &supply, omega, &dir);
            assert!(
                value_bound < 0.0 && phi <= value_bound + 1e-12 * size,
                "{phi} vs {value_bound}"
            );
            assert_eq!(
                prove_frequency_witness(&sys, &supply, omega, &direction_re, &direction_im),
                Some(value_bound)
            );
        }
    }
    assert!(seen >= 10, "only {seen} of 30 refuted");
}

/// The proof at sizes and conditioning users bring: 60-state lightly damped (ζ down to 1e-4)
/// and five-decade spread systems, at every pole's damped frequency, half-way between
/// consecutive ones and at 0, with the L2 supply at half the largest evaluated gain. Every
/// proved bound is ≥ the form evaluated by an independent complex LU solve up to 1e-9 of its
/// size — that solve's own error at a resonance: at ω = 0.1381 of the first system the LU
/// form was 1.9e-4 above the value computed with 60 digits (mpmath, from the exact floats),
/// while the proved bound was 1.6e-5 above it — and every form below −1e-8 of its size is
/// proved.
#[test]
fn proofs_hold_on_large_ill_conditioned_systems() {
    let mut rng = generators::instances::rng(61);
    let systems = [
        generators::families::lightly_damped(&mut rng, 30, 1, 1, true),
        generators::families::spread(&mut rng, 60, 1, 1, 5.0, true),
    ];
    for (k, sys) in systems.iter().enumerate() {
        let mut freqs: Vec<f64> = sys.poles().iter().map(|p| p.im.abs()).collect();
        freqs.sort_by(f64::total_cmp);
        let mids: Vec<f64> = freqs.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        freqs.extend(mids);
        freqs.push(0.0);
        let one = [C::new(1.0, 0.0)];
        let gain = freqs
            .iter()
            .map(|&w| {
                phi_reference(sys, &SupplyRate::l2_gain(1, 1, 1e-300).unwrap(), w, &one)
                    .1
                    .sqrt()
            })
            .fold(0.0_f64, f64::max);
        let supply = SupplyRate::l2_gain(1, 1, 0.5 * gain).unwrap();
        let (mut proved, mut negative) = (0, 0);
        for &w in &freqs {
            let (phi, size) = phi_reference(sys, &supply, w, &one);
            let bound = prove(sys, &supply, w, &one);
            if let Some(b) = bound {
                proved += 1;
                assert!(
                    phi <= b + 1e-9 * size,
                    "system {k}, ω = {w:e}: φ = {phi:e} above {b:e}"
                );
            }
            if phi < -1e-8 * size {
                negative += 1;
                assert!(
                    bound.is_some(),
                    "system {k}, ω = {w:e}: φ = {phi:e} (size {size:e}) not proved"
                );
            }
        }
        assert!(
            proved > 0 && proved == negative,
            "system {k}: {proved} proved, {negative} negative"
        );
    }
}
