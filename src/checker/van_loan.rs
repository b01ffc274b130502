//! The supply of one interval as a quadratic form: $W(h) = \int_0^h e^{F^\top\tau}Me^{F\tau}d\tau$
//! and $e^{Fh}$ for $\dot\xi = F\xi$ (Van Loan, "Computing integrals involving the matrix
//! exponential", IEEE TAC 23(3), 1978), with the step halved until $\|F\|h$ is small and the
//! integral doubled back (the identity $W(2t) = W(t) + e^{F^\top t}W(t)e^{Ft}$).

use nalgebra::DMatrix;

use crate::linalg::symmetrize;

/// Norm of $F h_0$ (Frobenius, an upper bound of the 2-norm) up to which Van Loan's block
/// exponential is used directly; longer steps are reached by doubling ([`supply_form`]).
const VAN_LOAN_MAX_NORM: f64 = 0.5;

/// $W(h) = \int_0^h e^{F^\top\tau}Me^{F\tau}d\tau$ and $e^{Fh}$.
///
/// Van Loan's $\exp\big(\big[\begin{smallmatrix}-F^\top & M\\ 0 & F\end{smallmatrix}\big]h_0\big)$
/// on $h_0 = h/2^s$ with $\|F\|h_0 \le$ [`VAN_LOAN_MAX_NORM`], then $s$ doublings
/// $W(2t) = W(t) + e^{F^\top t}W(t)e^{Ft}$, $e^{2Ft} = (e^{Ft})^2$. *Why:* on the whole step
/// the block $e^{-F^\top h}$ grows like $e^{\|F\|h}$ for a stable, stiff $F$ and $W$ comes out
/// of a cancellation against it (relative errors of order $e^{\|F\|h}\varepsilon$); the doubling
/// only multiplies by $e^{Ft}$, which a stable $F$ keeps bounded.
pub(crate) fn supply_form(
    f: &DMatrix<f64>,
    mm: &DMatrix<f64>,
    h: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = f.nrows();
    let norm = f.norm() * h.abs();
    let s = if norm > VAN_LOAN_MAX_NORM {
        (norm / VAN_LOAN_MAX_NORM).log2().ceil().min(1000.0) as i32
    } else {
        0
    };
    let h0 = h / 2f64.powi(s);
    let mut big = DMatrix::zeros(2 * m, 2 * m);
    big.view_mut((0, 0), (m, m))
        .copy_from(&(-f.transpose() * h0));
    big.view_mut((0, m), (m, m)).copy_from(&(mm * h0));
    big.view_mut((m, m), (m, m)).copy_from(&(f * h0));
    let e = big.exp();
    let e12 = e.view((0, m), (m, m)).into_owned();
    let mut ef = e.view((m, m), (m, m)).into_owned();
    let mut w = symmetrize(&(ef.transpose() * e12));
    for _ in 0..s {
        w = symmetrize(&(&w + ef.transpose() * &w * &ef));
        ef = &ef * &ef;
    }
    (w, ef)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A long step of a stiff, non-normal $F$ ($\|F\|h \approx 5\cdot10^5$): $W(h)$ equals
    /// $X - e^{F^\top h}Xe^{Fh}$ with $F^\top X + XF = -M$ (a Lyapunov solve, independent of the
    /// exponential), to $10^{-10}$ relative; here $e^{Fh}$ underflows, so $W(h) = X$.
    #[test]
    fn a_stiff_long_step_meets_the_lyapunov_solution() {
        let f = DMatrix::from_row_slice(2, 2, &[-100.0, 500.0, 0.0, -2.0]);
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 2.0]);
        let (w, ef) = supply_form(&f, &m, 1000.0);
        let x = crate::linalg::lyapunov(&f, &(-&m)).unwrap().unwrap();
        approx::assert_abs_diff_eq!(ef.amax(), 0.0, epsilon = 0.0);
        approx::assert_relative_eq!(w, x, max_relative = 1e-10);
    }

    /// $W(h)$ and $e^{Fh}$ against their closed forms for a diagonal
    /// $F = -\operatorname{diag}(f_i)$: $W_{ij} = M_{ij}(1 - e^{-(f_i + f_j)h})/(f_i + f_j)$ and
    /// $e^{-f_ih}$, to $10^{-12}$ relative, for a short step (no doubling), a moderate one and a
    /// stiff, long one ($\|F\|h = 10^5$: the step must be halved until $\|F\|h_0 \le 1/2$, or
    /// the block exponential's $e^{\|F\|h_0}$ growth swamps $W$).
    #[test]
    fn the_supply_form_meets_its_closed_form() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.5, 2.0]);
        for (f, h) in [([1.0, 2.0], 0.1), ([3.0, 0.5], 2.0), ([100.0, 1.0], 1000.0)] {
            let fm = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![-f[0], -f[1]]));
            let (w, ef) = supply_form(&fm, &m, h);
            for i in 0..2 {
                for j in 0..2 {
                    let s = f[i] + f[j];
                    let exact = m[(i, j)] * (1.0 - (-s * h).exp()) / s;
                    approx::assert_relative_eq!(w[(i, j)], exact, max_relative = 1e-12);
                }
                approx::assert_relative_eq!(ef[(i, i)], (-f[i] * h).exp(), max_relative = 1e-12);
            }
        }
    }
}
