use super::*;

#[test]
fn jacobi_matches_svd() {
    let mut seed = 0x9E3779B97F4A7C15u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let (mut w, mut o) = (Vec::new(), Vec::new());
    for (r, c) in [(1, 1), (3, 3), (2, 5), (5, 2), (6, 6), (3, 9)] {
        for _ in 0..200 {
            let m = DMatrix::from_fn(r, c, |_, _| next());
            singular_values_into(&m, &mut w, &mut o);
            let s = singular_values(&m);
            assert_eq!(o.len(), s.len());
            for (a, b) in o.iter().zip(&s) {
                assert!(
                    (a - b).abs() <= 1e-13 * s[0].max(1.0),
                    "{r}x{c}: {o:?} vs {s:?}"
                );
            }
        }
    }
    // Rank-deficient and zero matrices.
    let m = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 0.0]);
    singular_values_into(&m, &mut w, &mut o);
    assert!(o[1] <= 1e-15 && o[2] <= 1e-15 && (o[0] - 70f64.sqrt()).abs() < 1e-13);
    singular_values_into(&DMatrix::zeros(3, 3), &mut w, &mut o);
    assert_eq!(o, vec![0.0; 3]);
}
