//! A diagonal state scaling for the KYP SDP: the same system in coordinates where the solver
//! sees comparable numbers.
//!
//! **Statement.** With $x = D\tilde x$, $D = \operatorname{diag}(d_i)$, $d_i > 0$, the system
//! $(\tilde A, \tilde B, \tilde C, D_u) = (D^{-1}AD,\ D^{-1}B,\ CD,\ D_u)$ has the same input and
//! output, and $\tilde P$ is a storage for it with a supply $(Q, S, R)$ iff
//! $P = D^{-1}\tilde PD^{-1}$ is one for the original system.
//!
//! *Proof outline.* $\tilde x^\top\tilde P\tilde x = x^\top D^{-1}\tilde PD^{-1}x$, and
//! $M(P) = \operatorname{diag}(D^{-1}, I)\,\tilde M(\tilde P)\,\operatorname{diag}(D^{-1}, I)$, a
//! congruence, so definiteness is kept.
//!
//! The $d_i$ are powers of two, so the change of coordinates is exact in floating point (no
//! rounding, absent overflow and subnormals); a storage found in the scaled coordinates is
//! mapped back and then checked rigorously in the user's coordinates, so the scaling only
//! changes what the solver sees, never what is proved. The sweeps equalise, state by state, the
//! off-diagonal sums of row $i$ of $[\tilde A\ \tilde B]$ and of column $i$ of
//! $[\tilde A; \tilde C]$ (Osborne's balancing on the system matrix, as SLICOT's `TB01ID` does):
//! a fast pole realised with $B = t$, $C = 1$ becomes $B \approx C \approx \sqrt t$.

use nalgebra::DMatrix;

use crate::lti::StateSpace;

/// Largest number of balancing sweeps (Osborne's iteration converges in a few).
const SWEEPS: usize = 40;

/// Largest $|\log_2 d_i|$: keeps every scaled entry and $D^{-1}\tilde PD^{-1}$ far from
/// overflow.
const MAX_EXPONENT: i32 = 300;

/// The system in balanced coordinates and the scaling $d$ (powers of two).
pub(crate) struct ScaledSystem {
    pub sys: StateSpace,
    pub d: Vec<f64>,
}

impl ScaledSystem {
    /// The storage of the original system, $P = D^{-1}\tilde PD^{-1}$.
    pub fn storage(&self, p_scaled: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(p_scaled.nrows(), p_scaled.ncols(), |i, j| {
            p_scaled[(i, j)] / self.d[i] / self.d[j]
        })
    }
}

/// Balance the states of `sys` (see the module doc). Returns `None` when no state is
/// rescaled, or when the scaled realisation is rejected (not finite).
pub(crate) fn balance_states(sys: &StateSpace) -> Option<ScaledSystem> {
    let exponents = balancing_exponents(sys);
    if exponents.iter().all(|&e| e == 0) {
        return None;
    }
    let d: Vec<f64> = exponents.iter().map(|&e| 2f64.powi(e)).collect();
    let (a, b, c) = (sys.a(), sys.b(), sys.c());
    let n = a.nrows();
    let a_s = DMatrix::from_fn(n, n, |i, k| a[(i, k)] * d[k] / d[i]);
    let b_s = DMatrix::from_fn(n, b.ncols(), |i, j| b[(i, j)] / d[i]);
    let c_s = DMatrix::from_fn(c.nrows(), n, |j, i| c[(j, i)] * d[i]);
    let scaled = StateSpace::new(a_s, b_s, c_s, sys.d().clone()).ok()?;
    Some(ScaledSystem { sys: scaled, d })
}

/// The exponents $e_i$, $d_i = 2^{e_i}$, of Osborne's sweeps on the system matrix.
fn balancing_exponents(sys: &StateSpace) -> Vec<i32> {
    let (a, b, c) = (sys.a(), sys.b(), sys.c());
    let n = a.nrows();
    let mut e = vec![0i32; n];
    let d = |e: &[i32], i: usize| 2f64.powi(e[i]);
    for _ in 0..SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let di = d(&e, i);
            let off = (0..n).filter(|&k| k != i);
            let col = off
                .clone()
                .map(|k| (a[(k, i)] * di / d(&e, k)).abs())
                .sum::<f64>()
                + c.column(i).iter().map(|v| (v * di).abs()).sum::<f64>();
            let row = off.map(|k| (a[(i, k)] * d(&e, k) / di).abs()).sum::<f64>()
                + b.row(i).iter().map(|v| (v / di).abs()).sum::<f64>();
            // A state without a row or a column has nothing to balance against.
            if !(row.is_finite() && col.is_finite() && row > 0.0 && col > 0.0) {
                continue;
            }
            // Column i times f, row i divided by f, with f² ≈ row / col (in logarithms: the
            // ratio itself can overflow).
            let step = ((row.log2() - col.log2()) / 2.0).round() as i32;
            let next = (e[i] + step).clamp(-MAX_EXPONENT, MAX_EXPONENT);
            if next != e[i] {
                e[i] = next;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::{balance_states, MAX_EXPONENT};
    use crate::lti::StateSpace;
    use nalgebra::dmatrix;

    /// A fast pole realised with $B = 2^{30}$, $C = 1$ is balanced to $B = C = 2^{15}$, with
    /// $A$, $D$ unchanged, and a scaled storage maps back by $P = \tilde P/d^2$.
    #[test]
    fn a_fast_pole_is_balanced_exactly() {
        let t = 2f64.powi(30);
        let sys = StateSpace::new(dmatrix![-t], dmatrix![t], dmatrix![1.0], dmatrix![0.5]);
        let scaled = balance_states(&sys.unwrap()).expect("rescaled");
        let s = &scaled.sys;
        assert!(approx::abs_diff_eq!(
            scaled.d[0],
            2f64.powi(15),
            epsilon = 0.0
        ));
        assert!(approx::abs_diff_eq!(
            s.b()[(0, 0)],
            2f64.powi(15),
            epsilon = 0.0
        ));
        assert!(approx::abs_diff_eq!(
            s.c()[(0, 0)],
            2f64.powi(15),
            epsilon = 0.0
        ));
        assert!(approx::abs_diff_eq!(s.a()[(0, 0)], -t, epsilon = 0.0));
        assert!(approx::abs_diff_eq!(s.d()[(0, 0)], 0.5, epsilon = 0.0));
        let p = scaled.storage(&dmatrix![3.0]);
        assert!(approx::abs_diff_eq!(p[(0, 0)], 3.0 / t, epsilon = 0.0));
    }

    /// Only the state that needs it is rescaled: with $A = \operatorname{diag}(-1, -2)$,
    /// $B = (1, 2^{20})$, $C = (1, 1)$, $d = (1, 2^{10})$.
    #[test]
    fn one_unbalanced_state_is_rescaled_alone() {
        let sys = StateSpace::new(
            dmatrix![-1.0, 0.0; 0.0, -2.0],
            dmatrix![1.0; 2f64.powi(20)],
            dmatrix![1.0, 1.0],
            dmatrix![0.0],
        );
        let scaled = balance_states(&sys.unwrap()).expect("rescaled");
        assert!(approx::abs_diff_eq!(scaled.d[0], 1.0, epsilon = 0.0));
        assert!(approx::abs_diff_eq!(
            scaled.d[1],
            2f64.powi(10),
            epsilon = 0.0
        ));
    }

    /// Two states coupled through $A$: after balancing, each state's off-diagonal row and
    /// column sums of the system matrix agree within the factor 2 a power-of-two step leaves;
    /// a balanced system is left alone (`None`).
    #[test]
    fn balancing_equalises_rows_and_columns() {
        let sys = StateSpace::new(
            dmatrix![-1.0, 1e6; 0.0, -2.0],
            dmatrix![1.0; 1e-3],
            dmatrix![1.0, 1e4],
            dmatrix![0.0],
        )
        .unwrap();
        let scaled = balance_states(&sys).expect("rescaled");
        let (a, b, c) = (scaled.sys.a(), scaled.sys.b(), scaled.sys.c());
        for i in 0..2 {
            let k = 1 - i;
            let col = a[(k, i)].abs() + c[(0, i)].abs();
            let row = a[(i, k)].abs() + b[(i, 0)].abs();
            assert!(
                row <= 4.0 * col && col <= 4.0 * row,
                "state {i}: {row} vs {col}"
            );
        }
        let balanced = StateSpace::new(
            dmatrix![-1.0, 1.0; 1.0, -2.0],
            dmatrix![1.0; 1.0],
            dmatrix![1.0, 1.0],
            dmatrix![0.0],
        );
        assert!(balance_states(&balanced.unwrap()).is_none());
    }

    /// A ratio beyond the range of `f64` ($B = 10^{300}$, $C = 10^{-300}$) is balanced in
    /// logarithms, and the exponent stops at [`MAX_EXPONENT`].
    #[test]
    fn the_exponent_is_clamped() {
        let sys = StateSpace::new(
            dmatrix![-1.0],
            dmatrix![1e300],
            dmatrix![1e-300],
            dmatrix![0.0],
        );
        let scaled = balance_states(&sys.unwrap()).expect("rescaled");
        let top = 2f64.powi(MAX_EXPONENT);
        assert!(
            approx::abs_diff_eq!(scaled.d[0], top, epsilon = 0.0),
            "{}",
            scaled.d[0]
        );
    }
}
