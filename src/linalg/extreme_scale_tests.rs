use super::*;

/// nalgebra's uncapped SVD panicked ("Singular value was NaN") or looped forever on entries
/// near 1e308: the capped, exactly scaled routine must return finite, correct values.
#[test]
fn norm2_and_singular_values_survive_extreme_entries() {
    let big = DMatrix::from_row_slice(2, 2, &[1e308, -1e308, 1e308, 1e308]);
    let s = singular_values(&big);
    assert_eq!(s.len(), 2);
    for v in &s {
        assert!(
            v.is_finite() && (v / (2f64.sqrt() * 1e308) - 1.0).abs() < 1e-12,
            "{s:?}"
        );
    }
    let mixed = DMatrix::from_row_slice(
        3,
        3,
        &[-1e308, 1.0, 0.0, 0.0, 1e-300, 1e308, 2.0, 0.0, -1e307],
    );
    let n = norm2(&mixed);
    assert!(n.is_finite() && n >= 1e308, "{n}");
    let tiny = DMatrix::from_row_slice(1, 2, &[3e-310, 4e-310]);
    assert!((norm2(&tiny) / 5e-310 - 1.0).abs() < 1e-6);
    assert!(norm2(&DMatrix::from_row_slice(1, 1, &[f64::NAN])).is_nan());
    let (vals, _) = sym_eig(&DMatrix::from_row_slice(
        2,
        2,
        &[1e308, 1e308, 1e308, -1e308],
    ));
    assert!(vals.iter().all(|v| v.is_finite()), "{vals:?}");
    assert!(sym_eig(&DMatrix::from_row_slice(1, 1, &[f64::INFINITY])).0[0].is_nan());
}

/// A complex entry is finite only when both parts are: an infinite or NaN real part, or
/// imaginary part, alone makes the matrix non-finite; finite entries (the largest floats
/// included) and no entries at all do not.
#[test]
fn a_complex_entry_is_finite_only_when_both_parts_are() {
    let z = |re: f64, im: f64| Complex::new(re, im);
    assert!(all_finite_complex(&[z(1.0, -2.0), z(f64::MAX, -f64::MAX)]));
    assert!(all_finite_complex(&[] as &[Complex<f64>]));
    for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
        assert!(!all_finite_complex(&[z(1.0, 0.0), z(bad, 0.0)]), "re {bad}");
        assert!(!all_finite_complex(&[z(0.0, bad), z(1.0, 0.0)]), "im {bad}");
    }
}
