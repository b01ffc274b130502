//! Indices in the user's units: a change of units of the states, inputs or outputs (exact
//! powers of two here) moves an index by the same power, and its certified bracket stays as
//! tight. The back-off from the optimum used to be floored at $10^{-3}$ of the data's largest
//! entry, which is not in the index's units: an L2 gain of $5\cdot10^{-7}$ was certified only at
//! $2.4\times$ its value, and an ISP index of $4.7\cdot10^{-10}$ only below $-5\cdot10^{-4}$.

use nalgebra::DMatrix;
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexBracket, IndexKind};
use qsr_sched::kyp::KypSettings;
use qsr_sched::StateSpace;

fn p2(k: i32) -> f64 {
    2f64.powi(k)
}

fn certified(sys: &StateSpace, kind: &IndexKind) -> IndexBracket {
    match index(sys, kind, &KypSettings::default()) {
        Ok(IndexAnswer::Certified(b)) => b,
        other => panic!("{kind:?}: {other:?}"),
    }
}

/// Both sides within `rtol` of the exact index `truth` (and on the right sides of it).
fn assert_tight(b: &IndexBracket, truth: f64, rtol: f64, what: &str) {
    assert!(
        b.lower <= truth && truth <= b.upper,
        "{what}: [{:e}, {:e}] misses {truth:e}",
        b.lower,
        b.upper
    );
    assert!(
        b.upper - b.lower <= rtol * truth.abs(),
        "{what}: [{:e}, {:e}] is wider than {rtol:e} of {truth:e}",
        b.lower,
        b.upper
    );
}

/// $1/(s^2 + 2\zeta s + 1)$ with $\zeta = 10^{-3}$ in the coordinates $x = 2^{k_x}\tilde x$,
/// $u = 2^{k_u}\tilde u$, $y = 2^{k_y}\tilde y$: its L2 gain $1/(2\zeta\sqrt{1 - \zeta^2})$ becomes
/// $2^{k_u - k_y}$ times that, and the bracket contains it within $10^{-8}$ relative for
/// $|k| \le 100$ in each (with the floor, $k_y = 30$ gave $2.4\times$ the gain, $k_y = 60$
/// $2\cdot10^{9}\times$).
#[test]
fn the_l2_bracket_is_as_tight_in_any_units() {
    let z = 1e-3_f64;
    let gain = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -2.0 * z]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let units = [
        (0, 0, 0),
        (0, 30, 0),
        (0, 60, 0),
        (0, -60, 0),
        (0, 0, -60),
        (60, 0, 0),
        (-60, 0, 0),
        (100, 100, -50),
    ];
    for (kx, ky, ku) in units {
        let sys = StateSpace::new(
            a.clone(),
            &b * (p2(ku) / p2(kx)),
            &c * (p2(kx) / p2(ky)),
            DMatrix::zeros(1, 1),
        )
        .unwrap();
        let truth = gain * p2(ku - ky);
        let br = certified(&sys, &IndexKind::L2Gain);
        assert_tight(
            &br,
            truth,
            1e-8,
            &format!("L2, (kx, ky, ku) = ({kx}, {ky}, {ku})"),
        );
    }
}

/// $G = 2^{-k}(1/(s + 1) + 1/2)$: ISP index $\delta = 2^{-k}/2$ (at $\omega = \infty$) and, for
/// $2^{-k}/(s + 1)$, OSP index $\varepsilon = 2^{k}$; both brackets within $10^{-8}$ relative
/// for $|k| \le 60$ (with the floor, ISP at $k = 60$ was certified at $-10^{6}$ times its
/// value, and OSP at $k = -30$ at $-6\cdot10^{5}$ times).
#[test]
fn isp_and_osp_brackets_are_as_tight_in_any_output_units() {
    let m = |x: f64| DMatrix::from_element(1, 1, x);
    for k in [0, 30, -30, 60, -60] {
        let c = p2(-k);
        let isp = StateSpace::new(m(-1.0), m(1.0), m(c), m(0.5 * c)).unwrap();
        assert_tight(
            &certified(&isp, &IndexKind::Isp),
            0.5 * c,
            1e-8,
            &format!("ISP, k = {k}"),
        );
        let osp = StateSpace::new(m(-1.0), m(1.0), m(c), m(0.0)).unwrap();
        assert_tight(
            &certified(&osp, &IndexKind::Osp),
            1.0 / c,
            1e-8,
            &format!("OSP, k = {k}"),
        );
    }
}
