//! The extended Hamiltonian pencil of [`super`]: balancing, compression, QZ (`dgges`) and
//! reordering (`dtgsen`), and the graph subspace $P = U_2U_1^{-1}$ (steps 1–3 of the algorithm).

use nalgebra::DMatrix;

use super::super::KypError;
use super::Data;
use crate::linalg::symmetrize;
use crate::tolerance::{scaled, RICCATI_AXIS_RTOL};

/// Round to the nearest power of two (exact scaling, no rounding error).
pub(super) fn pow2_round(x: f64) -> f64 {
    2f64.powi(x.log2().round().clamp(-500.0, 500.0) as i32)
}

/// The balancing $D = [T; V]$: $V$ the Jacobi scaling of $\hat R$, $T$ the geometric mean of
/// `dgebal`'s scalings of the $x$ and (inverted) $\lambda$ blocks of $|\mathcal M| + \mathcal E$.
pub(super) fn balancing(data: &Data) -> Result<Vec<f64>, KypError> {
    let (n, m) = (data.a.nrows(), data.b.ncols());
    let v: Vec<f64> = (0..m)
        .map(|i| pow2_round(1.0 / data.rh[(i, i)].sqrt()))
        .collect();
    let mut d = vec![1.0; n];
    d.extend_from_slice(&v);
    let pre = data.scaled(&d);
    let big = n * 2 + m;
    let mut mat = extended_pencil(&pre, 0.0).map(f64::abs);
    for i in 0..2 * n {
        mat[(i, i)] += 1.0;
    }
    let (mut ilo, mut ihi, mut info) = (0, 0, 0);
    let mut sc = vec![0.0; big];
    // SAFETY: `mat` is big×big column-major with leading dimension `big`; `sc` has `big` entries.
    unsafe {
        lapack::dgebal(
            b'S',
            big as i32,
            mat.as_mut_slice(),
            big as i32,
            &mut ilo,
            &mut ihi,
            &mut sc,
            &mut info,
        )
    };
    if info != 0 {
        return Err(KypError::Numerical {
            step: "Riccati balancing (dgebal)",
            reason: format!("info = {info}"),
        });
    }
    for i in 0..n {
        let t = (sc[i] / sc[n + i]).sqrt();
        d[i] = if t.is_finite() && t > 0.0 {
            pow2_round(t)
        } else {
            1.0
        };
    }
    Ok(d)
}

/// The extended $(2n + m)$ matrix $\mathcal M$ for the data tightened by $\eta$.
pub(super) fn extended_pencil(data: &Data, eta: f64) -> DMatrix<f64> {
    let (n, m) = (data.a.nrows(), data.b.ncols());
    let mut h = DMatrix::zeros(2 * n + m, 2 * n + m);
    h.view_mut((0, 0), (n, n)).copy_from(&data.a);
    h.view_mut((0, 2 * n), (n, m)).copy_from(&data.b);
    h.view_mut((n, 0), (n, n)).copy_from(&data.qh);
    h.view_mut((n, n), (n, n)).copy_from(&(-data.a.transpose()));
    h.view_mut((n, 2 * n), (n, m)).copy_from(&data.sh);
    h.view_mut((2 * n, 0), (m, n))
        .copy_from(&data.sh.transpose());
    h.view_mut((2 * n, n), (m, n))
        .copy_from(&(-data.b.transpose()));
    h.view_mut((2 * n, 2 * n), (m, m)).copy_from(&data.rh);
    for i in 0..n {
        h[(n + i, i)] -= eta;
    }
    for i in 0..m {
        h[(2 * n + i, 2 * n + i)] -= eta;
    }
    h
}

/// The compressed $2n\times 2n$ pencil $(\mathcal M_c, \mathcal E_c)$ of the tightened data.
pub(super) fn compressed_pencil(data: &Data, eta: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (data.a.nrows(), data.b.ncols());
    let big = 2 * n + m;
    let mut h = extended_pencil(data, eta);
    let qr = h.columns(2 * n, m).into_owned().qr();
    let mut e = DMatrix::zeros(big, 2 * n);
    for i in 0..2 * n {
        e[(i, i)] = 1.0;
    }
    let mut left = h.columns(0, 2 * n).into_owned();
    qr.q_tr_mul(&mut left);
    qr.q_tr_mul(&mut e);
    h = left.rows(m, 2 * n).into_owned();
    (h, e.rows(m, 2 * n).into_owned())
}

/// A real generalized Schur form $(S, T)$ with right Schur vectors $Z$ and the eigenvalues.
pub(super) struct Qz {
    s: DMatrix<f64>,
    t: DMatrix<f64>,
    z: DMatrix<f64>,
    alphar: Vec<f64>,
    alphai: Vec<f64>,
    beta: Vec<f64>,
}

pub(super) fn lapack_err(step: &'static str, info: i32) -> KypError {
    KypError::Numerical {
        step,
        reason: format!("LAPACK info = {info}"),
    }
}

/// QZ of the pencil by `dgges` (no ordering; right Schur vectors only).
pub(super) fn qz(mut s: DMatrix<f64>, mut t: DMatrix<f64>) -> Result<Qz, KypError> {
    let k = s.nrows();
    let ki = k as i32;
    let (mut ar, mut ai, mut be) = (vec![0.0; k], vec![0.0; k], vec![0.0; k]);
    let mut z = DMatrix::zeros(k, k);
    let mut vsl = [0.0; 1];
    let mut sdim = 0;
    let mut bwork = vec![0; k];
    // One call of dgges with the workspace `work` (a query when `lwork` is −1); its `info`.
    let mut dgges = |work: &mut [f64], lwork: i32| -> i32 {
        let mut info = 0;
        // SAFETY: all arrays have the sizes LAPACK documents for N = k, LDA = LDB = LDVSR = k,
        // LDVSL = 1 (JOBVSL = 'N'), and `work` has `lwork` entries (one for the query);
        // SORT = 'N' so the null selection function is never called.
        unsafe {
            lapack::dgges(
                b'N',
                b'V',
                b'N',
                None,
                ki,
                s.as_mut_slice(),
                ki,
                t.as_mut_slice(),
                ki,
                &mut sdim,
                &mut ar,
                &mut ai,
                &mut be,
                &mut vsl,
                1,
                z.as_mut_slice(),
                ki,
                work,
                lwork,
                &mut bwork,
                &mut info,
            );
        }
        info
    };
    crate::linalg::with_workspace(&mut dgges, 8 * k + 16, "dgges")
        .map_err(|f| lapack_err("Riccati QZ (dgges)", f.info))?;
    Ok(Qz {
        s,
        t,
        z,
        alphar: ar,
        alphai: ai,
        beta: be,
    })
}

impl Qz {
    /// An eigenvalue within [`RICCATI_AXIS_RTOL`] (relative to the pencil's norm) of the
    /// imaginary axis, or infinite.
    pub(super) fn has_axis_eigenvalue(&self, scale: f64) -> bool {
        let tol = scaled(RICCATI_AXIS_RTOL, scale, self.beta.len());
        (0..self.beta.len())
            .any(|j| self.beta[j] == 0.0 || self.alphar[j].abs() <= tol * self.beta[j].abs())
    }

    /// The first `n` right Schur vectors after moving the stable (or unstable) eigenvalues to
    /// the top by `dtgsen`; `None` when the reordering fails or the split is not `n`/`n`.
    pub(super) fn ordered_basis(&self, stable: bool) -> Result<Option<DMatrix<f64>>, KypError> {
        let k = self.beta.len();
        let ki = k as i32;
        let select: Vec<i32> = (0..k)
            .map(|j| i32::from((self.alphar[j] * self.beta[j] < 0.0) == stable))
            .collect();
        let (mut s, mut t, mut z) = (self.s.clone(), self.t.clone(), self.z.clone());
        let (mut ar, mut ai, mut be) =
            (self.alphar.clone(), self.alphai.clone(), self.beta.clone());
        let (mut q, mut pl, mut pr, mut dif) = ([0.0; 1], [0.0; 1], [0.0; 1], [0.0; 2]);
        let mut work = vec![0.0; 4 * k + 16];
        let mut iwork = vec![0; k + 6];
        let (lwork, liwork) = (work.len() as i32, iwork.len() as i32);
        let (mut msel, mut info) = (0, 0);
        // SAFETY: IJOB = 0, WANTQ = 0 (LDQ = 1), WANTZ = 1 (LDZ = k); WORK has 4k + 16 entries
        // and IWORK k + 6, above the documented minima for IJOB = 0.
        unsafe {
            lapack::dtgsen(
                &[0],
                &[0],
                &[1],
                &select,
                ki,
                s.as_mut_slice(),
                ki,
                t.as_mut_slice(),
                ki,
                &mut ar,
                &mut ai,
                &mut be,
                &mut q,
                1,
                z.as_mut_slice(),
                ki,
                &mut msel,
                &mut pl,
                &mut pr,
                &mut dif,
                &mut work,
                lwork,
                &mut iwork,
                liwork,
                &mut info,
            );
        }
        match info {
            0 if 2 * msel as usize == k => Ok(Some(z.columns(0, k / 2).into_owned())),
            0 | 1 => Ok(None),
            _ => Err(lapack_err("Riccati reordering (dtgsen)", info)),
        }
    }
}

/// $P = U_2U_1^{-1}$, symmetrized; `None` when $U_1$ is singular or the result not finite.
pub(super) fn graph_solution(basis: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = basis.ncols();
    let u1t = basis.rows(0, n).transpose();
    let u2t = basis.rows(n, n).transpose();
    let pt = u1t.lu().solve(&u2t)?;
    crate::linalg::all_finite(&pt).then(|| symmetrize(&pt))
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// $\operatorname{diag}(v)$.
    pub(in crate::kyp::riccati) fn diag(v: [f64; 4]) -> DMatrix<f64> {
        DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&v))
    }

    /// The split test shared by the QZ and the Schur route: `uneven` (of
    /// $\operatorname{diag}(-1, -2, -3, 4)$, three stable eigenvalues of four) gives no basis
    /// either way; `even` (of $\operatorname{diag}(-1, 3, -2, 4)$) gives a stable basis spanning
    /// the first and third coordinates.
    pub(in crate::kyp::riccati) fn assert_only_an_even_split_gives_a_basis(
        uneven: impl Fn(bool) -> Option<DMatrix<f64>>,
        even: impl Fn(bool) -> Option<DMatrix<f64>>,
    ) {
        assert!(uneven(true).is_none());
        assert!(uneven(false).is_none());
        let basis = even(true).expect("a 2/2 split");
        assert_eq!(basis.shape(), (4, 2));
        for (i, want) in [(0, 1.0), (1, 0.0), (2, 1.0), (3, 0.0)] {
            let row = basis.row(i).norm();
            assert!((row - want).abs() < 1e-12, "row {i}: {row}");
        }
    }

    /// The axis test is on the eigenvalue $\alpha/\beta$, not on $\alpha$: for the pencil
    /// $(\operatorname{diag}(-x, x, -2, 2), cI)$ the eigenvalues are $\pm x/c, \pm 2/c$, on the axis
    /// at scale 1 iff $x/c \le 4\cdot10^{-13}$ ([`RICCATI_AXIS_RTOL`]$\cdot 4$), for $c = 10^{-3}$
    /// and $10^3$ alike.
    #[test]
    fn the_qz_axis_test_reads_the_eigenvalue_not_alpha() {
        for c in [1e-3, 1e3] {
            for (lambda, axis) in [(1e-13, true), (1e-12, false)] {
                let x = lambda * c;
                let qz = qz(diag([-x, x, -2.0, 2.0]), DMatrix::identity(4, 4) * c).unwrap();
                assert_eq!(qz.has_axis_eigenvalue(1.0), axis, "c = {c}, λ = {lambda:e}");
            }
        }
    }

    /// A reordering that does not split the spectrum $n/n$ gives no basis: the pencil
    /// $(\operatorname{diag}(-1, -2, -3, 4), I)$ has three stable eigenvalues of four. With two
    /// of each the stable basis spans the coordinates of the stable eigenvalues.
    #[test]
    fn an_uneven_split_gives_no_basis() {
        let uneven = qz(diag([-1.0, -2.0, -3.0, 4.0]), DMatrix::identity(4, 4)).unwrap();
        let even = qz(diag([-1.0, 3.0, -2.0, 4.0]), DMatrix::identity(4, 4)).unwrap();
        assert_only_an_even_split_gives_a_basis(
            |s| uneven.ordered_basis(s).unwrap(),
            |s| even.ordered_basis(s).unwrap(),
        );
    }
}
