//! The Hurwitz test's balancing ([`super::balance`]).

use super::*;

/// The Hurwitz test's balancing is a similarity by powers of two: the diagonal is kept and
/// every product $b_{ij}b_{ji}$ equals $a_{ij}a_{ji}$ exactly (so the spectrum is $A$'s), on
/// matrices whose entries span up to 42 decades, where the balancing does rescale.
#[test]
fn balancing_is_an_exact_diagonal_similarity() {
    let mut g = crate::generators::instances::rng(41);
    for n in [2, 3, 5, 8] {
        // Diagonal −1, the entry (i, j) of size 10^(3(j − i)).
        let a = DMatrix::from_fn(n, n, |i, j| {
            let sign = if (i + 2 * j) % 3 == 0 { -1.0 } else { 1.0 };
            let size = rand::Rng::gen_range(&mut g, 0.5..1.5);
            if i == j {
                -size
            } else {
                sign * size * 10f64.powi(3 * (j as i32 - i as i32))
            }
        });
        let b = balance(&a);
        assert_ne!(a, b, "n = {n}: the balancing should rescale this matrix");
        for i in 0..n {
            assert_eq!(b[(i, i)], a[(i, i)]);
            for j in 0..n {
                assert_eq!(
                    b[(i, j)] * b[(j, i)],
                    a[(i, j)] * a[(j, i)],
                    "n = {n}, ({i}, {j})"
                );
            }
        }
    }
}

/// Osborne's balancing undoes a diagonal similarity: for $A = D^{-1}A_0D$ with $A_0$ a full
/// random matrix (entries of size 1) and $D$ spanning $2^{\pm 50}$, the balanced matrix has
/// every off-diagonal row sum within a factor 4 of its column sum and no entry above
/// $2^{6}\max|A_0|$ (the iteration moves each scale by any power of two per step, not one
/// factor of two: forty sweeps of those could not undo $2^{50}$).
#[test]
fn balancing_reaches_osbornes_balance() {
    let mut g = crate::generators::instances::rng(43);
    for n in [3, 5, 8] {
        let a0 = crate::generators::instances::randn(&mut g, n, n);
        let e: Vec<i32> = (0..n)
            .map(|i| if i % 2 == 0 { 50 } else { -50 } * (i as i32 % 3))
            .collect();
        let a = DMatrix::from_fn(n, n, |i, j| a0[(i, j)] * 2f64.powi(e[j] - e[i]));
        let b = balance(&a);
        let top = crate::linalg::max_abs(&a0);
        assert!(crate::linalg::max_abs(&b) <= 64.0 * top, "n = {n}: {b}");
        for i in 0..n {
            let c: f64 = (0..n).filter(|&k| k != i).map(|k| b[(k, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&k| k != i).map(|k| b[(i, k)].abs()).sum();
            assert!(r <= 4.0 * c && c <= 4.0 * r, "n = {n}, row {i}: {r} vs {c}");
        }
    }
}
