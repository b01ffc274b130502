//! Bracket sides in the index's own units, rounded outward. The families of $\gamma$ and $r$
//! are in $\theta = \gamma^2$ and $r^2$, and a side is proved at $\theta$: the reported
//! $\gamma$ must be $\ge \sqrt\theta$ for an upper side and $\le$ it for a lower side, not
//! $\mathrm{fl}(\sqrt\theta)$, which is half an ulp either way. The conic family also rounds
//! $\theta$ into its supply, so its side is computed from the supply's entry.

use crate::kyp::proof::U;

/// $\sqrt{\max(v, 0)}$ rounded outward: the smallest double $\ge$ it (`up`) or the largest
/// $\le$ it. `sqrt` is correctly rounded, so $s = \mathrm{fl}(\sqrt v)$ is within half an ulp
/// and one step corrects it; the sign of $s^2 - v$ is exact from one fused multiply-add, except
/// below [`SQRT_EXACT_SIGN_MIN`], where $s^2 - v$ may underflow and the step is always taken.
/// A NaN stays NaN (it is refused downstream, never reported as a side).
pub(super) fn sqrt_outward(v: f64, up: bool) -> f64 {
    if v.is_nan() {
        return v;
    }
    let v = v.max(0.0);
    let s = v.sqrt();
    if v == 0.0 || s.is_infinite() {
        return s;
    }
    let e = s.mul_add(s, -v);
    let tiny = v < SQRT_EXACT_SIGN_MIN;
    // s > 0 is finite: its bit pattern ± 1 is the next double up or down (down stays ≥ 0).
    if up && (e < 0.0 || tiny) {
        f64::from_bits(s.to_bits() + 1)
    } else if !up && (e > 0.0 || tiny) {
        f64::from_bits(s.to_bits() - 1)
    } else {
        s
    }
}

/// A bound on the squared conic radius $r^2 = R + c^2$ that a conic supply
/// $(-I, cI, R\,I)$ proves (an upper bound, `up`) or refutes (a lower bound): the family puts
/// $\theta$ into $R = \mathrm{fl}(\theta - \mathrm{fl}(c^2))$ with a rounding, while the other
/// families put it into their supply exactly. $t = \mathrm{fl}(R + \mathrm{fl}(c^2))$ is within
/// $\gamma_2(|R| + c^2)$ of $R + c^2$, and $t \pm e$ with $e = 4u(|R| + \mathrm{fl}(c^2))$
/// (as computed) covers that and the rounding of $t \pm e$ itself, at most $u|t \pm e| \le
/// u(1 + 5u)(|R| + c^2)$: $e \ge 3.99u(|R| + c^2) > (\gamma_2 + u(1 + 5u))(|R| + c^2)$.
/// The lower bound is at least 0; a NaN stays NaN.
pub(super) fn conic_radius_squared(r: f64, center: f64, up: bool) -> f64 {
    let c2 = center * center;
    let t = r + c2;
    let err = 4.0 * U * (r.abs() + c2);
    if up {
        t + err
    } else if t.is_nan() {
        // `max` would turn a NaN into the claim r² ≥ 0.
        t
    } else {
        (t - err).max(0.0)
    }
}

/// Below this $v$ the residual $s^2 - v$ of [`sqrt_outward`] can fall under the smallest
/// subnormal ($s^2 - v$ is a multiple of $2^{2e_s - 104}$, $e_s$ the exponent of $s$), so its
/// sign is not trusted: $2^{-960}$.
const SQRT_EXACT_SIGN_MIN: f64 = 1.0261342003245941e-289;

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::cmp::Ordering;

    /// $(m, e)$ with $x = m\,2^e$ and $2^{52} \le m < 2^{53}$, for a positive finite $x$.
    fn normalized(x: f64) -> (u128, i32) {
        let bits = x.to_bits();
        let (frac, field) = (bits & ((1 << 52) - 1), (bits >> 52) as i32);
        let (mut m, mut e) = if field == 0 {
            (frac, -1074)
        } else {
            (frac | 1 << 52, field - 1075)
        };
        while m < 1 << 52 {
            m <<= 1;
            e -= 1;
        }
        (u128::from(m), e)
    }

    /// The order of $s^2$ and $v$, in integer arithmetic (exact, independent of any `fma`).
    fn square_cmp(s: f64, v: f64) -> Ordering {
        match (s > 0.0, v > 0.0) {
            (false, false) => return Ordering::Equal,
            (false, true) => return Ordering::Less,
            (true, false) => return Ordering::Greater,
            _ => {}
        }
        let ((ms, es), (mv, ev)) = (normalized(s), normalized(v));
        // s² = a 2^ea with 2^104 ≤ a < 2^106; v = b 2^eb with 2^52 ≤ b < 2^53.
        let (a, ea, eb) = (ms * ms, 2 * es, ev);
        if 104 + ea >= 53 + eb {
            Ordering::Greater
        } else if 106 + ea <= 52 + eb {
            Ordering::Less
        } else {
            // eb − ea is 52 or 53 here, so b·2^(eb−ea) < 2^106 fits.
            a.cmp(&(mv << (eb - ea)))
        }
    }

    fn step(x: f64, up: bool) -> f64 {
        f64::from_bits(if up { x.to_bits() + 1 } else { x.to_bits() - 1 })
    }

    /// `sqrt_outward(v, true)` is the smallest double whose square is $\ge v$, and
    /// `sqrt_outward(v, false)` the largest whose square is $\le v$, for every non-negative
    /// finite double (normal, subnormal, perfect squares); below `SQRT_EXACT_SIGN_MIN` each
    /// may be one step further out, never in. The order of squares is decided in integers.
    fn check_outward(v: f64) {
        let (up, down) = (sqrt_outward(v, true), sqrt_outward(v, false));
        assert_ne!(square_cmp(up, v), Ordering::Less, "v = {v:e}: up {up:e}");
        assert_ne!(
            square_cmp(down, v),
            Ordering::Greater,
            "v = {v:e}: down {down:e}"
        );
        let slack = usize::from(v < SQRT_EXACT_SIGN_MIN);
        let (mut u, mut d) = (up, down);
        for _ in 0..slack {
            u = if u > 0.0 { step(u, false) } else { u };
            d = step(d, true);
        }
        if u > 0.0 {
            assert_eq!(
                square_cmp(step(u, false), v),
                Ordering::Less,
                "v = {v:e}: up {up:e}"
            );
        }
        assert_eq!(
            square_cmp(step(d, true), v),
            Ordering::Greater,
            "v = {v:e}: down {down:e}"
        );
    }

    #[test]
    fn sqrt_outward_on_special_values() {
        for v in [
            0.0,
            4.0,
            9.0,
            2.0,
            0.5,
            f64::MIN_POSITIVE,
            f64::from_bits(1),
            f64::MAX,
            SQRT_EXACT_SIGN_MIN,
            1e-300,
            1.0 + f64::EPSILON,
        ] {
            check_outward(v);
        }
        assert!(sqrt_outward(f64::NAN, true).is_nan());
        assert_eq!(sqrt_outward(-1.0, true).to_bits(), 0.0f64.to_bits());
        assert_eq!(sqrt_outward(f64::INFINITY, false), f64::INFINITY);
        for up in [true, false] {
            assert!(
                conic_radius_squared(f64::NAN, 0.5, up).is_nan(),
                "up = {up}"
            );
            assert!(
                conic_radius_squared(1.0, f64::NAN, up).is_nan(),
                "up = {up}"
            );
        }
        // The named threshold is 2^-960.
        assert_eq!(SQRT_EXACT_SIGN_MIN.to_bits(), 2f64.powi(-960).to_bits());
    }

    /// The worst case of `conic_radius_squared`'s error bound, where both roundings go the same
    /// way by almost half an ulp: $c = j\,2^{-20}$ with $j^2 = 2^{61} + 249 \pmod{512}$ (so
    /// $\mathrm{fl}(c^2)$ drops 249 of the 512 units of $2^{-40}$ in its ulp) and $R = 255$ units
    /// (dropped by the sum): $R + c^2$ exceeds $\mathrm{fl}(R + \mathrm{fl}(c^2))$ by 504 units,
    /// about $2u(|R| + c^2)$. The upper bound still contains it.
    #[test]
    fn conic_radius_squared_covers_two_roundings_the_same_way() {
        let j: i64 = 1_518_500_299;
        let exact = i128::from(j) * i128::from(j) + 255; // (R + c²)·2^40
        let (r, c) = (255.0 * 2f64.powi(-40), j as f64 * 2f64.powi(-20));
        let fl = r + c * c;
        assert_eq!(exact - (fl * 2f64.powi(40)) as i128, 504, "the premise");
        let up = conic_radius_squared(r, c, true);
        assert!((up * 2f64.powi(40)).floor() as i128 >= exact, "{up:e}");
    }

    proptest! {
        #![proptest_config(crate::generators::proptest_config(512, "proptest-regressions/kyp_rounding.txt"))]

        /// The outward square roots of any non-negative finite double (drawn by its bit
        /// pattern) are the nearest doubles on their sides, as in [`check_outward`].
        #[test]
        fn sqrt_outward_is_the_nearest_double_on_its_side(bits in 0u64..0x7FF0_0000_0000_0000) {
            check_outward(f64::from_bits(bits));
        }

        /// `conic_radius_squared` bounds $R + c^2$ from its side, for $R$ and $c$ dyadic
        /// (multiples of $2^{-40}$ and $2^{-20}$, so that $R + c^2$ is an exact multiple of
        /// $2^{-40}$ computed in integers) of any sign and of magnitudes where
        /// $\mathrm{fl}(c^2)$ and the sum are rounded; and within $8u(|R| + c^2)$ of it (both bounds).
        #[test]
        fn conic_radius_squared_bounds_r_plus_c_squared(
            k in -(1i64 << 62)..(1i64 << 62),
            j in 0i64..(1i64 << 31),
        ) {
            let scale = 2f64.powi(-40);
            let (r, c) = (k as f64 * scale, j as f64 * 2f64.powi(-20));
            // r is exact (a multiple of 2^(−40) with |k| < 2^62 rounds to 53 bits: take it back).
            let kr = (r / scale) as i128;
            let exact = kr + i128::from(j) * i128::from(j); // (R + c²)·2^40
            // A bound x compared with R + c² = exact·2^(−40) in integers (x/scale is exact).
            let (up, down) = (conic_radius_squared(r, c, true), conic_radius_squared(r, c, false));
            prop_assert!((up / scale).floor() as i128 >= exact, "{up:e} vs {exact}");
            prop_assert!(down >= 0.0);
            prop_assert!(exact <= 0 || (down / scale).ceil() as i128 <= exact, "{down:e} vs {exact}");
            let tol = 8.0 * crate::kyp::proof::U * (r.abs() + c * c);
            prop_assert!(up - down <= 2.0 * tol + 4.0 * f64::EPSILON * (up.abs() + 1e-300));
        }
    }
}
