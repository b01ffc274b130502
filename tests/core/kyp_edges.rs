//! KYP at the edges of its contract: settings refused by name, a column of $R$ that is only
//! partly zero, brackets where the Popov function is singular at every frequency, and a
//! positive definite KYP matrix on a system above the exact evaluation's size.

use super::kyp::{bracket_contains, certified, ss};
use nalgebra::{dmatrix, DMatrix};
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind};
use qsr_sched::kyp::KypSettings;

/// `KypSettings::validate` refuses a frequency grid of fewer than two points, naming the
/// field, and accepts two (the smallest grid with both ends).
#[test]
fn settings_need_at_least_two_frequency_points() {
    for (points, ok) in [(0, false), (1, false), (2, true), (3, true)] {
        let s = KypSettings {
            frequency_points: points,
            ..KypSettings::default()
        };
        match s.validate() {
            Ok(()) => assert!(ok, "{points} points accepted"),
            Err(e) => {
                assert!(!ok, "{points} points refused: {e}");
                assert!(e.to_string().contains("frequency_points"), "{e}");
            }
        }
    }
}

/// A column of $R$ with a zero entry but a non-zero one is not a zero column: for
/// $\operatorname{diag}(1/(s+1), 1/(s+1)^2)$ and $(-\varepsilon I, \tfrac12 I, \operatorname{diag}(0, 1))$
/// the singular-input rule does not apply to input 1 ($R e_1 \ne 0$) nor to input 0
/// ($CBe_0 = 1$). The channels decouple: $\operatorname{Re}(1/G_0) = 1$ and
/// $(\operatorname{Re} G_1 + 1)/|G_1|^2 = 1 - \omega^2 + (1 + \omega^2)^2 \ge 2$, so the largest
/// $\varepsilon$ is 1.
#[test]
fn a_partly_zero_column_of_r_is_not_a_singular_input() {
    let sys = ss(
        dmatrix![-1.0, 0.0, 0.0; 0.0, 0.0, 1.0; 0.0, -1.0, -2.0],
        dmatrix![1.0, 0.0; 0.0, 0.0; 0.0, 1.0],
        dmatrix![1.0, 0.0, 0.0; 0.0, 1.0, 0.0],
        DMatrix::zeros(2, 2),
    );
    let kind = IndexKind::MaxQ {
        s: DMatrix::identity(2, 2) * 0.5,
        r: dmatrix![0.0, 0.0; 0.0, 1.0],
    };
    let b = certified(&sys, &kind);
    assert!(bracket_contains(b.lower, b.upper, 1.0), "{b:?}");
}

/// A bracket is never inverted, `within` or exact: the certified side starts at or inside the
/// proved frequency side. An integrator with a second state that the input drives but the output
/// does not see, $G(s) = 1/s$ ($A = \operatorname{diag}(0, -1)$, $B = (1, 1)$, $C = (1, 0)$):
/// $\operatorname{Re}G(j\omega) = 0$ and $\operatorname{Re}(1/G(j\omega)) = 0$ at every
/// $\omega$, so both indices are $0$ and $\Pi$ is singular everywhere at them. The level set's
/// feasible side lay past the frequency side there (ISP was reported "about $1.2\cdot10^{-11}$"
/// against a proved $\delta \le 2.3\cdot10^{-13}$); each side now lies on its own side of $0$.
#[test]
fn a_bracket_is_never_inverted_where_pi_is_singular_everywhere() {
    let sys = ss(
        dmatrix![0.0, 0.0; 0.0, -1.0],
        dmatrix![1.0; 1.0],
        dmatrix![1.0, 0.0],
        dmatrix![0.0],
    );
    for kind in [IndexKind::Osp, IndexKind::Isp] {
        let b = match index(&sys, &kind, &KypSettings::default()).unwrap() {
            IndexAnswer::Certified(b) | IndexAnswer::Within(b) => b,
            other => panic!("{kind:?}: {other:?}"),
        };
        assert!(
            b.lower <= 0.0 && 0.0 <= b.upper && b.lower <= b.value && b.value <= b.upper,
            "{kind:?}: {b:?}"
        );
        assert!(b.upper - b.lower <= 1e-9, "{kind:?}: {b:?}");
    }
}

/// Above the size of the exact evaluation ($n + n_u = 42 > 40$: the a-priori and compensated
/// route), a storage whose KYP matrix is positive definite is refused, and the proved bound on
/// $\lambda_{\max}(M(P))$ is at least its true value: $A = I_{41}$, $B = 0$, $C = 0$, $R = -1$,
/// $P = I$ give $M(P) = \operatorname{diag}(2I_{41}, 1)$, $\lambda_{\max} = 2$.
#[test]
fn a_positive_definite_kyp_matrix_is_refused_on_a_large_system() {
    let n = 41;
    let sys = ss(
        DMatrix::identity(n, n),
        DMatrix::zeros(n, 1),
        DMatrix::zeros(1, n),
        DMatrix::zeros(1, 1),
    );
    let supply = qsr_sched::SupplyRate::new(dmatrix![0.0], dmatrix![0.0], dmatrix![-1.0]).unwrap();
    let check = qsr_sched::kyp::check_certificate(&sys, &supply, &DMatrix::identity(n, n)).unwrap();
    assert!(!check.accepted, "{check:?}");
    let bound = check.lmi_upper_bound.expect("a bound on a well-scaled M");
    assert!(bound >= 2.0 * (1.0 - 1e-12), "{check:?}");
}

/// The margin SDP caps its margin at the data scale ($t \le$ `data_scale`), so a supply whose
/// margin is unbounded still has an optimum: for $\dot x = -x$, $y = x$ with the input
/// decoupled ($B = 0$, $D = 0$) and $(Q, S, R) = (-100, 0, 0)$, $\hat R = 0$, the equality
/// $(PB - \hat S)W = 0$ is void and the margin $\min(p,\, 2p - 100)$ of $p$ grows without
/// bound. With the Riccati route off, the SDP alone proves the supply exactly ($p \ge 50$).
/// Without the cap the solver reports the problem unbounded and returns its ray, a $p$ of
/// order 1 whose KYP matrix is positive: no certificate.
#[test]
fn the_sdp_proves_a_supply_whose_margin_is_unbounded() {
    let sys = ss(dmatrix![-1.0], dmatrix![0.0], dmatrix![1.0], dmatrix![0.0]);
    let supply =
        qsr_sched::SupplyRate::new(dmatrix![-100.0], dmatrix![0.0], dmatrix![0.0]).unwrap();
    let settings = KypSettings {
        riccati: false,
        ..KypSettings::default()
    };
    let v = qsr_sched::kyp::verify(&sys, &supply, &settings).unwrap();
    let qsr_sched::kyp::Verdict::Dissipative(c) = &v else {
        panic!("{v:?}")
    };
    assert!(c.p[(0, 0)] >= 50.0 && c.p[(0, 0)].is_finite(), "{c:?}");
}

/// A storage must be proved positive definite, not merely semidefinite: for $1/(s + 1)$ and
/// the supply $(0, 0, 1)$, $P = 0$ gives $M(0) = \operatorname{diag}(0, -1) \preceq 0$ (and
/// $w = u^2 \ge 0$, so the system is dissipative), but the proved lower bound on
/// $\lambda_{\min}(P) = 0$ is not positive (it subtracts an underflow allowance): the check
/// refuses it, and accepts $P = 1$ (where $M(1) = [-2, 1; 1, -1] \prec 0$).
#[test]
fn a_zero_storage_is_refused_even_where_the_kyp_matrix_is_semidefinite() {
    let sys = ss(dmatrix![-1.0], dmatrix![1.0], dmatrix![1.0], dmatrix![0.0]);
    let supply = qsr_sched::SupplyRate::new(dmatrix![0.0], dmatrix![0.0], dmatrix![1.0]).unwrap();
    let zero = qsr_sched::kyp::check_certificate(&sys, &supply, &dmatrix![0.0]).unwrap();
    assert!(!zero.accepted, "{zero:?}");
    let one = qsr_sched::kyp::check_certificate(&sys, &supply, &dmatrix![1.0]).unwrap();
    assert!(one.accepted, "{one:?}");
}
