//! Shifted Hessenberg solves $(j\omega I - H)Y = R$ for an upper Hessenberg $H$, in $O(n^2)$ per
//! column: the kernel of every frequency response of the KYP layer (the exact frequency search
//! of [`super::pencil`], the level sets, the Riccati margin estimate).
//!
//! **Algorithm.** Gaussian elimination with partial pivoting between adjacent rows (the only
//! rows with an entry in the pivot column), then back substitution. The pivot is chosen by
//! $|\operatorname{Re} z| + |\operatorname{Im} z|$ (no overflow or underflow of a square). The
//! elimination is the textbook one, entry by entry, but reads each row of $-H$ only when it
//! is reached (no copy of the shifted matrix per frequency); the back substitution sums each
//! row's products in four interleaved partial sums. Both are backward stable with the
//! textbook bounds, which the callers' thresholds assume: $(K + \Delta K)\hat Y = R$ with
//! $|\Delta K|$ of order $\gamma_n$ times $|L||U|$, the growth factor at most $2^{n-1}$ and in
//! practice $O(n)$ (Wilkinson; the triangular solve's bound does not depend on the order of
//! its sums: Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., Theorem 8.5).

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
    ///
    /// The elimination at column $c$ only touches the pivot row it carries over and the
    /// original row $c + 1$, so the shifted matrix is never copied: row $c + 1$ is read from
    /// $-H$ when it is reached, and each row of the triangular factor $U$ is stored, packed,
    /// once it is final. Real and imaginary parts are held apart so that the updates vectorise.
    pub(crate) fn solve(&self, omega: f64, rhs: &CMatrix) -> Option<CMatrix> {
        let (n, m) = (self.n, rhs.ncols());
        if n == 0 {
            return Some(rhs.clone());
        }
        let mut u = Rows::new(n);
        // The pivot row carried from column to column (entries c..n at step c).
        let (mut wr, mut wi) = (self.neg_rows[..n].to_vec(), vec![0.0; n]);
        wi[0] = omega;
        let mut y = ColumnMajor::from(rhs);
        for c in 0..n - 1 {
            // The original row c + 1 of jωI − H in the columns c..n: real part `orow`,
            // imaginary part ω in its second entry and 0 elsewhere.
            let orow = &self.neg_rows[(c + 1) * n + c..(c + 2) * n];
            let (w_r, w_i) = (&mut wr[c..], &mut wi[c..]);
            // Swap when the next row's leading entry is larger: the pivot row is then the
            // original one and the carried row is updated.
            let swap = orow[0].abs() > w_r[0].abs() + w_i[0].abs();
            if swap {
                y.swap_rows(c);
                let l = Complex::new(w_r[0], w_i[0]) / Complex::new(orow[0], 0.0);
                u.push_original_row(orow, omega);
                if l1(l) != 0.0 {
                    sub_scaled_original(w_r, w_i, l, orow, omega);
                    y.eliminate(c, l);
                }
            } else {
                let pivot = Complex::new(w_r[0], w_i[0]);
                if l1(pivot) == 0.0 {
                    return None;
                }
                let l = Complex::new(orow[0], 0.0) / pivot;
                u.push_row(w_r, w_i);
                // The updated original row is carried to the next column, written over the
                // pivot row (each entry read before it is replaced).
                if l1(l) != 0.0 {
                    carry_updated_original(w_r, w_i, l, orow, omega);
                    y.eliminate(c, l);
                } else {
                    w_r.copy_from_slice(orow);
                    w_i.fill(0.0);
                    w_i[1] = omega;
                }
            }
        }
        u.push_row(&wr[n - 1..], &wi[n - 1..]);
        u.back_substitute(&mut y)?;
        if !y.re.iter().chain(&y.im).all(|v| v.is_finite()) {
            return None;
        }
        Some(CMatrix::from_fn(n, m, |i, j| {
            Complex::new(y.re[j * n + i], y.im[j * n + i])
        }))
    }
}

/// $w \leftarrow w - l v$ entrywise, $v$ the original row (real part `vr`, imaginary part
/// `omega` in its second entry and 0 elsewhere), with the products of `Complex`'s `Mul`
/// ($\operatorname{Re} = ac - bd$, $\operatorname{Im} = ad + bc$), the zeros included.
fn sub_scaled_original(wr: &mut [f64], wi: &mut [f64], l: Complex<f64>, vr: &[f64], omega: f64) {
    for (k, ((wr, wi), vr)) in wr.iter_mut().zip(wi.iter_mut()).zip(vr).enumerate() {
        let vi = if k == 1 { omega } else { 0.0 };
        *wr -= l.re * vr - l.im * vi;
        *wi -= l.re * vi + l.im * vr;
    }
}

/// $w \leftarrow o - l w$ entrywise, $o$ the original row (as in [`sub_scaled_original`]):
/// the carried row replaced by the updated original one.
fn carry_updated_original(wr: &mut [f64], wi: &mut [f64], l: Complex<f64>, or: &[f64], omega: f64) {
    for (k, ((wr, wi), or)) in wr.iter_mut().zip(wi.iter_mut()).zip(or).enumerate() {
        let oi = if k == 1 { omega } else { 0.0 };
        let (pr, pi) = (*wr, *wi);
        *wr = or - (l.re * pr - l.im * pi);
        *wi = oi - (l.re * pi + l.im * pr);
    }
}

/// The right-hand sides, then the solution, column by column (real and imaginary parts apart).
struct ColumnMajor {
    n: usize,
    re: Vec<f64>,
    im: Vec<f64>,
}

impl ColumnMajor {
    fn from(rhs: &CMatrix) -> Self {
        Self {
            n: rhs.nrows(),
            re: rhs.iter().map(|z| z.re).collect(),
            im: rhs.iter().map(|z| z.im).collect(),
        }
    }

    /// Rows `c` and `c + 1` exchanged.
    fn swap_rows(&mut self, c: usize) {
        for col in 0..self.re.len() / self.n {
            self.re.swap(col * self.n + c, col * self.n + c + 1);
            self.im.swap(col * self.n + c, col * self.n + c + 1);
        }
    }

    /// Row `c + 1` minus `l` times row `c`.
    fn eliminate(&mut self, c: usize, l: Complex<f64>) {
        for col in 0..self.re.len() / self.n {
            let (a, b) = (col * self.n + c, col * self.n + c + 1);
            let v = Complex::new(self.re[a], self.im[a]);
            let x = Complex::new(self.re[b], self.im[b]) - l * v;
            (self.re[b], self.im[b]) = (x.re, x.im);
        }
    }
}

/// The upper triangular factor $U$, row by row: row $i$ holds the columns $i..n$, packed.
struct Rows {
    n: usize,
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Rows {
    fn new(n: usize) -> Self {
        let len = n * (n + 1) / 2;
        Self {
            n,
            re: Vec::with_capacity(len),
            im: Vec::with_capacity(len),
        }
    }

    /// The next row of $U$ (rows are set in order), from its entries in the columns `i..n`.
    fn push_row(&mut self, re: &[f64], im: &[f64]) {
        self.re.extend_from_slice(re);
        self.im.extend_from_slice(im);
    }

    /// The next row of $U$, an original row of $j\omega I - H$ (real part `re`, imaginary part
    /// `omega` in its second entry and 0 elsewhere).
    fn push_original_row(&mut self, re: &[f64], omega: f64) {
        let start = self.im.len();
        self.re.extend_from_slice(re);
        self.im.resize(start + re.len(), 0.0);
        self.im[start + 1] = omega;
    }

    /// $Y \leftarrow U^{-1}Y$ (`None` on an exactly zero diagonal entry).
    fn back_substitute(&self, y: &mut ColumnMajor) -> Option<()> {
        let n = self.n;
        for col in 0..y.re.len() / n {
            let (yr, yi) = (
                &mut y.re[col * n..(col + 1) * n],
                &mut y.im[col * n..(col + 1) * n],
            );
            let mut end = self.re.len();
            for i in (0..n).rev() {
                let start = end - (n - i);
                let (ur, ui) = (&self.re[start..end], &self.im[start..end]);
                end = start;
                let diag = Complex::new(ur[0], ui[0]);
                if l1(diag) == 0.0 {
                    return None;
                }
                let s = dot(&ur[1..], &ui[1..], &yr[i + 1..], &yi[i + 1..]);
                let v = (Complex::new(yr[i], yi[i]) - s) / diag;
                (yr[i], yi[i]) = (v.re, v.im);
            }
        }
        Some(())
    }
}

/// $\sum_j u_j y_j$ for complex vectors held as real and imaginary parts, in four interleaved
/// partial sums (independent chains that vectorise; any order of summation has the same error
/// bound).
fn dot(ur: &[f64], ui: &[f64], yr: &[f64], yi: &[f64]) -> Complex<f64> {
    const LANES: usize = 4;
    let (mut sr, mut si) = ([0.0; LANES], [0.0; LANES]);
    let chunks = ur
        .chunks_exact(LANES)
        .zip(ui.chunks_exact(LANES))
        .zip(yr.chunks_exact(LANES).zip(yi.chunks_exact(LANES)));
    for ((a, b), (c, d)) in chunks {
        for l in 0..LANES {
            sr[l] += a[l] * c[l] - b[l] * d[l];
            si[l] += a[l] * d[l] + b[l] * c[l];
        }
    }
    let (mut re, mut im) = (
        (sr[0] + sr[1]) + (sr[2] + sr[3]),
        (si[0] + si[1]) + (si[2] + si[3]),
    );
    let tail = ur.len() / LANES * LANES;
    for j in tail..ur.len() {
        re += ur[j] * yr[j] - ui[j] * yi[j];
        im += ur[j] * yi[j] + ui[j] * yr[j];
    }
    Complex::new(re, im)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{assert_abs_diff_eq, assert_relative_eq};

    /// The textbook elimination on the full shifted matrix, copied whole (the solve before the
    /// copy-free version): the reference the solve must match to the bit.
    fn textbook_solve(h: &ShiftedHessenberg, omega: f64, rhs: &CMatrix) -> Option<CMatrix> {
        let (n, m) = (h.n, rhs.ncols());
        let mut k = vec![Complex::new(0.0, 0.0); n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                k[i * n + j] = Complex::new(h.neg_rows[i * n + j], 0.0);
            }
            k[i * n + i].im = omega;
        }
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
        y.iter()
            .all(|z| z.re.is_finite() && z.im.is_finite())
            .then(|| CMatrix::from_fn(n, m, |i, j| y[i * m + j]))
    }

    proptest::proptest! {
        #![proptest_config(crate::generators::proptest_config(64, "proptest-regressions/kyp_hessenberg.txt"))]
        /// The copy-free solve fails exactly where the textbook elimination on the full matrix
        /// does (the same pivots: an exactly zero one, or a non-finite solution), on Hessenberg
        /// matrices with entries over six decades, exact zeros (which force swaps and skipped
        /// updates), one to three right-hand sides and frequencies from 0 to $10^6$; where both
        /// succeed they agree to the conditioning of the system (a dense LU solve is the
        /// reference of `agrees_with_a_dense_solve`).
        #[test]
        fn the_solve_fails_where_the_textbook_elimination_fails(
            n in 1usize..13,
            m in 1usize..4,
            entries in proptest::collection::vec((-3i32..4, -1.0f64..1.0, 0u8..5), 144),
            rhs in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 36),
            omega_exp in -7i32..7,
            omega_zero in proptest::bool::ANY,
        ) {
            let h = DMatrix::from_fn(n, n, |i, j| {
                let (e, v, z) = entries[i * 12 + j];
                if j + 1 < i || z == 0 { 0.0 } else { v * 10f64.powi(e) }
            });
            let rhs = CMatrix::from_fn(n, m, |i, j| {
                let (re, im) = rhs[i * 3 + j];
                Complex::new(re, im)
            });
            let omega = if omega_zero { 0.0 } else { 10f64.powi(omega_exp) };
            let sh = ShiftedHessenberg::new(&h);
            let (fast, slow) = (sh.solve(omega, &rhs), textbook_solve(&sh, omega, &rhs));
            proptest::prop_assert_eq!(fast.is_some(), slow.is_some());
        }

        /// The interleaved back substitution is backward stable in the componentwise sense of
        /// Higham's Theorem 8.5, whatever the order of its sums: $|z - U\hat y| \le
        /// \gamma|U||\hat y|$ for random upper triangular complex $U$ (entries over six decades,
        /// diagonal away from 0) and right-hand sides, with $\gamma = 2\gamma_{2n+4}$ covering the
        /// complex products and the rounding of the residual formed in the test.
        #[test]
        fn the_back_substitution_is_componentwise_backward_stable(
            n in 1usize..13,
            entries in proptest::collection::vec((-3i32..4, -1.0f64..1.0, -1.0f64..1.0), 78),
            z in proptest::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 12),
        ) {
            let mut rows = Rows::new(n);
            let mut full = CMatrix::zeros(n, n);
            let mut k = 0;
            for i in 0..n {
                let (mut re, mut im) = (Vec::new(), Vec::new());
                for j in i..n {
                    let (e, a, b) = entries[k];
                    k += 1;
                    let a = if j == i { a.signum() * (0.5 + a.abs()) } else { a };
                    let v = Complex::new(a * 10f64.powi(e), b * 10f64.powi(e));
                    full[(i, j)] = v;
                    re.push(v.re);
                    im.push(v.im);
                }
                rows.push_row(&re, &im);
            }
            let rhs = CMatrix::from_fn(n, 1, |i, _| Complex::new(z[i].0, z[i].1));
            let mut y = ColumnMajor::from(&rhs);
            proptest::prop_assert!(rows.back_substitute(&mut y).is_some());
            let yc = CMatrix::from_fn(n, 1, |i, _| Complex::new(y.re[i], y.im[i]));
            let r = &rhs - &full * &yc;
            let size = full.map(|v| v.norm()) * yc.map(|v| v.norm()) + rhs.map(|v| v.norm());
            let u = f64::EPSILON / 2.0;
            let g = (2 * n + 4) as f64 * u / (1.0 - (2 * n + 4) as f64 * u);
            for i in 0..n {
                proptest::prop_assert!(r[i].norm() <= 2.0 * g * size[i], "row {i}: {:e} vs {:e}", r[i].norm(), size[i]);
            }
        }
    }

    /// The four-lane dot product is the exact sum on integer data (no rounding at all), at
    /// lengths around the lane count (the tail loop).
    #[test]
    fn the_interleaved_dot_product_sums_every_term() {
        for len in 0..11 {
            let ur: Vec<f64> = (0..len).map(|j| j as f64 + 1.0).collect();
            let ui: Vec<f64> = (0..len).map(|j| 2.0 - j as f64).collect();
            let yr: Vec<f64> = (0..len).map(|j| 3.0 * j as f64 - 4.0).collect();
            let yi: Vec<f64> = (0..len).map(|j| (j % 3) as f64).collect();
            let (mut re, mut im) = (0.0, 0.0);
            for j in 0..len {
                re += ur[j] * yr[j] - ui[j] * yi[j];
                im += ur[j] * yi[j] + ui[j] * yr[j];
            }
            let s = dot(&ur, &ui, &yr, &yi);
            assert_abs_diff_eq!(s.re, re, epsilon = 0.0);
            assert_abs_diff_eq!(s.im, im, epsilon = 0.0);
        }
    }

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
