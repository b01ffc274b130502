//! Shifted Hessenberg solves $(j\omega I - H)Y = R$ for an upper Hessenberg $H$, in $O(n^2)$ per
//! column: the kernel of every frequency response of the KYP layer (the exact frequency search
//! of [`super::pencil`], the level sets, the Riccati margin estimate).
//!
//! **Algorithm.** Gaussian elimination with partial pivoting between adjacent rows (the only
//! rows with an entry in the pivot column), then back substitution. The pivot is chosen by
//! $|\operatorname{Re} z| + |\operatorname{Im} z|$ (no overflow or underflow of a square). The
//! matrix is held row by row (the elimination and the back substitution run along rows), one
//! allocation per solve; the arithmetic is the textbook one, in the textbook order, so its
//! rounding is that of the error analysis the callers' thresholds assume (backward stable
//! with a growth factor at most $2^{n-1}$, in practice $O(n)$; Wilkinson).

use nalgebra::{Complex, DMatrix};

use crate::linalg::CMatrix;

/// $-H$ row by row, for repeated solves at different $\omega$.
#[derive(Debug, Clone)]
pub(crate) struct ShiftedHessenberg {
    n: usize,
    /// Row-major $-H$ (entries left of the subdiagonal are zero and never read).
    neg_rows: Vec<f64>,
}

/// $|\operatorname{Re} z| + |\operatorname{Im} z|$.
fn l1(z: Complex<f64>) -> f64 {
    z.re.abs() + z.im.abs()
}

impl ShiftedHessenberg {
    /// From an upper Hessenberg `h` (entries below the subdiagonal are ignored).
    pub(crate) fn new(h: &DMatrix<f64>) -> Self {
        let n = h.nrows();
        let mut neg_rows = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                neg_rows[i * n + j] = -h[(i, j)];
            }
        }
        Self { n, neg_rows }
    }

    /// $Y = (j\omega I - H)^{-1}R$ for finite `omega`; `None` on an exactly zero pivot or a
    /// non-finite entry of $Y$ (a pole on the axis in floating point).
    pub(crate) fn solve(&self, omega: f64, rhs: &CMatrix) -> Option<CMatrix> {
        let (n, m) = (self.n, rhs.ncols());
        if n == 0 {
            return Some(rhs.clone());
        }
        let mut k = vec![Complex::new(0.0, 0.0); n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                k[i * n + j] = Complex::new(self.neg_rows[i * n + j], 0.0);
            }
            k[i * n + i].im = omega;
        }
        // Y row by row as well (row swaps and row updates are then contiguous).
        let mut y: Vec<Complex<f64>> = (0..n * m).map(|t| rhs[(t / m, t % m)]).collect();
        for c in 0..n - 1 {
            let (top, bottom) = k.split_at_mut((c + 1) * n);
            let (row, next) = (&mut top[c * n + c..], &mut bottom[c..n]);
            let (yt, yb) = y.split_at_mut((c + 1) * m);
            let (yrow, ynext) = (&mut yt[c * m..], &mut yb[..m]);
            if l1(next[0]) > l1(row[0]) {
                row.swap_with_slice(next);
                yrow.swap_with_slice(ynext);
            }
            if l1(row[0]) == 0.0 {
                return None;
            }
            let l = next[0] / row[0];
            if l1(l) != 0.0 {
                for (x, v) in next.iter_mut().zip(row.iter()) {
                    *x -= l * v;
                }
                for (x, v) in ynext.iter_mut().zip(yrow.iter()) {
                    *x -= l * v;
                }
            }
        }
        for col in 0..m {
            for i in (0..n).rev() {
                let row = &k[i * n..(i + 1) * n];
                let mut acc = y[i * m + col];
                for j in i + 1..n {
                    acc -= row[j] * y[j * m + col];
                }
                if l1(row[i]) == 0.0 {
                    return None;
                }
                y[i * m + col] = acc / row[i];
            }
        }
        if !y.iter().all(|z| z.re.is_finite() && z.im.is_finite()) {
            return None;
        }
        Some(CMatrix::from_fn(n, m, |i, j| y[i * m + j]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The solve agrees with a dense LU solve of the same system (to rounding).
    #[test]
    fn agrees_with_a_dense_solve() {
        let n = 7;
        let a = DMatrix::from_fn(n, n, |i, j| {
            ((3 * i + 5 * j) % 11) as f64 - 5.0 + (i == j) as u8 as f64 * -9.0
        });
        let (_, h) = a.hessenberg().unpack();
        let rhs = CMatrix::from_fn(n, 2, |i, j| Complex::new(i as f64 - 2.0, j as f64 + 0.5));
        for omega in [0.0, 0.3, 7.0, 1e3] {
            let y = ShiftedHessenberg::new(&h)
                .solve(omega, &rhs)
                .expect("regular");
            let mut m: CMatrix = h.map(|v| Complex::new(-v, 0.0));
            for i in 0..n {
                m[(i, i)] += Complex::new(0.0, omega);
            }
            let residual = &m * &y - &rhs;
            let size = m.norm() * y.norm() + rhs.norm();
            assert!(
                residual.norm() <= 1e-14 * size,
                "ω = {omega}: {}",
                residual.norm()
            );
            let reference = m.lu().solve(&rhs).expect("regular");
            assert_relative_eq!((y - reference).norm(), 0.0, epsilon = 1e-12 * size);
        }
    }

    /// A zero or tiny leading entry at $\omega = 0$ needs the row swap: for the companion form
    /// $H = [-\epsilon, 1; -2, -3]$ with $\epsilon \in \{0, 10^{-17}\}$ (not a pole there) the
    /// solve succeeds and agrees with a dense LU solve to rounding, which elimination without
    /// pivoting (a multiplier of $2/\epsilon$) does not.
    #[test]
    fn a_small_leading_pivot_is_swapped() {
        let rhs = CMatrix::from_fn(2, 1, |i, _| Complex::new(1.0 + i as f64, 0.5));
        for eps in [0.0, 1e-17] {
            let h = DMatrix::from_row_slice(2, 2, &[-eps, 1.0, -2.0, -3.0]);
            let y = ShiftedHessenberg::new(&h)
                .solve(0.0, &rhs)
                .expect("not a pole");
            let m: CMatrix = h.map(|v| Complex::new(-v, 0.0));
            let reference = m.lu().solve(&rhs).expect("regular");
            assert!(
                (&y - &reference).norm() <= 1e-15 * reference.norm(),
                "ε = {eps}: {y} vs {reference}"
            );
        }
    }

    /// An eigenvalue of $H$ at $j\omega$ exactly: a zero pivot, reported as `None`.
    #[test]
    fn a_pole_at_the_frequency_is_none() {
        let h = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]); // poles ±2j
        let rhs = CMatrix::from_element(2, 1, Complex::new(1.0, 0.0));
        assert!(ShiftedHessenberg::new(&h).solve(2.0, &rhs).is_none());
        assert!(ShiftedHessenberg::new(&h).solve(1.0, &rhs).is_some());
    }
}
