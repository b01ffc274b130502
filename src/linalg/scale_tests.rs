//! The singular-value primitives of the scheduling bounds are positively homogeneous under
//! exact powers of two over the whole exponent range: the scaling they apply internally makes
//! $f(2^kM) = 2^kf(M)$ hold in floating point, not only in exact arithmetic.

use nalgebra::DMatrix;
use proptest::prelude::*;

use super::{ldexp, max_col_norm, singular_values_into, smax_lower, sv_bounds};

/// A matrix with entries $0$ or of magnitude in $[10^{-3}, 1]$, by construction (so that
/// $2^kM$ has no subnormal entry for $|k| \le 950$).
fn matrix(rows: usize, cols: usize) -> impl Strategy<Value = DMatrix<f64>> {
    proptest::collection::vec(
        prop_oneof![1 => Just(0.0), 6 => 1e-3..1.0f64, 6 => -1.0..-1e-3f64],
        rows * cols,
    )
    .prop_map(move |v| DMatrix::from_vec(rows, cols, v))
}

fn same(scaled: f64, base: f64, k: i32) -> bool {
    approx::relative_eq!(scaled, ldexp(base, k), max_relative = 4.0 * f64::EPSILON)
}

proptest! {
    #![proptest_config(crate::generators::proptest_config(256, "proptest-regressions/linalg.txt"))]

    /// $\sigma_i(2^kM) = 2^k\sigma_i(M)$ for the one-sided Jacobi singular values, and the same for
    /// each of `sv_bounds`' three bounds, `smax_lower` and the largest column norm, for
    /// $|k| \le 950$. (Unscaled, the Jacobi dot products overflow for entries above about
    /// $10^{77}$ and every rotation is skipped, so $\sigma_{\max}$ of $[1\ 1; 1\ 1]$ came out
    /// $\sqrt2$ instead of 2; they underflow below $10^{-154}$.)
    #[test]
    fn singular_value_primitives_are_homogeneous_in_powers_of_two(
        (m, k) in (1usize..=6, 1usize..=6).prop_flat_map(|(r, c)| (matrix(r, c), -950i32..=950)),
    ) {
        let big = m.map(|v| ldexp(v, k));
        let (mut w, mut base, mut scaled) = (Vec::new(), Vec::new(), Vec::new());
        singular_values_into(&m, &mut w, &mut base);
        singular_values_into(&big, &mut w, &mut scaled);
        for (s, b) in scaled.iter().zip(&base) {
            prop_assert!(same(*s, *b, k) || (*b <= 1e-14 * base[0] && *s <= ldexp(1e-14 * base[0], k)),
                "k = {k}: {scaled:?} vs {base:?}");
        }
        let (b3, s3) = (sv_bounds(&m), sv_bounds(&big));
        for (s, b) in [(s3.0, b3.0), (s3.1, b3.1), (s3.2, b3.2)] {
            prop_assert!(same(s, b, k), "k = {k}: {s3:?} vs {b3:?}");
        }
        prop_assert!(same(smax_lower(&big), smax_lower(&m), k));
        prop_assert!(same(max_col_norm(&big), max_col_norm(&m), k));
    }
}

/// The example of the doc above: $10^{80}[1\ 1; 1\ 1]$ has $\sigma = (2\cdot10^{80}, 0)$, and
/// $10^{-170}[1\ 1; 1\ 1]$ has $\sigma_{\max} = 2\cdot10^{-170}$ (not $\sqrt2$ times either, the
/// column norms).
#[test]
fn jacobi_rotates_at_extreme_scales() {
    let (mut w, mut out) = (Vec::new(), Vec::new());
    for c in [1e80, 1e-170] {
        singular_values_into(&DMatrix::from_element(2, 2, c), &mut w, &mut out);
        assert!(
            approx::relative_eq!(out[0], 2.0 * c, max_relative = 1e-15),
            "{out:?}"
        );
        assert!(out[1] <= 1e-15 * c, "{out:?}");
    }
}
