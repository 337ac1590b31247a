//! sin and cos of all the joints' half angles in one pass, for forward kinematics.
//!
//! The C library's `sin`/`cos` are fast on average, but a call per joint spills the caller's
//! registers and their time depends on the argument (about 60 ns for the WAM's seven joints at the
//! median, 2–3× that at the 99th percentile, on the development machine). This is fdlibm's
//! algorithm without branches, over a slice, which the compiler vectorises: the reduction
//! x = n·π/2 + y in two parts (the "medium" case of fdlibm's `__ieee754_rem_pio2`), fdlibm's kernels
//! `__kernel_sin` and `__kernel_cos` on |y| ≤ π/4 (each within one ulp), and the quadrant n mod 4
//! applied by swapping and sign bits. Arguments beyond ±2¹⁹·π/2, and non-finite ones, are left to
//! the standard library.

/// 2/π.
const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
/// The first 33 bits of π/2, so that n·PIO2_1 is exact for |n| < 2²⁰.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
/// π/2 − PIO2_1.
const PIO2_1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
/// 1.5·2⁵²: adding it rounds |v| < 2⁵¹ to the nearest integer n, held in the low mantissa bits.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Below this |x| the two-part reduction is accurate (fdlibm uses it up to 2¹⁹·π/2).
const REDUCTION_LIMIT: f64 = 823_549.6;

// fdlibm's kernel coefficients, as the bit patterns its sources give them.
const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549);
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6);
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5);
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D);
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB);
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C);

const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C);
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177);
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590);
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD);
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4);
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4);

/// sin(x/2) and cos(x/2) of every x in `x`, into `sin` and `cos` (all of the same length).
pub(crate) fn half_angles(x: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    for ((&x, so), co) in x.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
        let x = 0.5 * x;
        let t = x * INV_PIO2 + ROUNDER;
        let quadrant = t.to_bits();
        let n = t - ROUNDER;
        // y0 + y1 = x − n·π/2: n·PIO2_1 is exact, y1 keeps what y0 rounds off.
        let r = x - n * PIO2_1;
        let w = n * PIO2_1T;
        let y0 = r - w;
        let y1 = (r - y0) - w;
        let z = y0 * y0;
        // __kernel_sin(y0, y1, 1).
        let v = z * y0;
        let rs = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        let s = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * S1);
        // __kernel_cos(y0, y1).
        let zz = z * z;
        let rc = z * (C1 + z * (C2 + z * C3)) + zz * zz * (C4 + z * (C5 + z * C6));
        let hz = 0.5 * z;
        let one_minus_hz = 1.0 - hz;
        let c = one_minus_hz + (((1.0 - one_minus_hz) - hz) + (z * rc - y0 * y1));
        // n mod 4 = 0: (s, c), 1: (c, −s), 2: (−s, −c), 3: (−c, s).
        let swap = (quadrant & 1).wrapping_neg();
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let sin_bits = (sb & !swap) | (cb & swap);
        let cos_bits = (cb & !swap) | (sb & swap);
        *so = f64::from_bits(sin_bits ^ ((quadrant & 2) << 62));
        *co = f64::from_bits(cos_bits ^ ((quadrant.wrapping_add(1) & 2) << 62));
    }
    for ((&x, so), co) in x.iter().zip(sin.iter_mut()).zip(cos.iter_mut()) {
        if (0.5 * x).abs() >= REDUCTION_LIMIT || x.is_nan() {
            (*so, *co) = (0.5 * x).sin_cos();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::half_angles;

    fn one(x: f64) -> (f64, f64) {
        let (mut s, mut c) = ([0.0], [0.0]);
        half_angles(&[x], &mut s, &mut c);
        (s[0], c[0])
    }

    #[test]
    fn agrees_with_the_standard_library_to_an_ulp_or_two() {
        let mut worst_abs: f64 = 0.0;
        let mut worst_ulps: f64 = 0.0;
        let mut x = -80.0;
        while x < 80.0 {
            let (s, c) = one(x);
            let (s0, c0) = (0.5 * x).sin_cos();
            worst_abs = worst_abs.max((s - s0).abs()).max((c - c0).abs());
            for (a, b) in [(s, s0), (c, c0)] {
                // Relative error away from the zeros, where the result's ulp is not tiny.
                if b.abs() > 1e-3 {
                    worst_ulps = worst_ulps.max((a - b).abs() / (b.abs() * f64::EPSILON));
                }
            }
            x += 0.000_731;
        }
        assert!(worst_abs <= 2.3e-16, "largest |Δ| {worst_abs:e}");
        assert!(worst_ulps <= 2.0, "largest error {worst_ulps} ulp");
    }

    #[test]
    fn the_slice_form_matches_element_by_element() {
        let x: Vec<f64> = (0..23).map(|i| f64::from(i) * 0.77 - 9.0).collect();
        let (mut s, mut c) = (vec![0.0; 23], vec![0.0; 23]);
        half_angles(&x, &mut s, &mut c);
        for (i, &v) in x.iter().enumerate() {
            assert_eq!((s[i], c[i]), one(v));
        }
    }

    #[test]
    fn exact_at_zero_and_multiples_of_pi() {
        assert_eq!(one(0.0), (0.0, 1.0));
        let (s, c) = one(-0.0);
        assert!(s == 0.0 && c == 1.0);
        assert_eq!(one(1e-300), (5e-301, 1.0));
        for k in -12..=12 {
            let x = f64::from(k) * std::f64::consts::PI;
            let (s, c) = one(x);
            let (s0, c0) = (0.5 * x).sin_cos();
            assert!((s - s0).abs() < 1e-16 && (c - c0).abs() < 1e-16, "{x}");
        }
    }

    #[test]
    fn large_and_non_finite_arguments_go_to_the_standard_library() {
        for x in [2e6, -3e7, 1e300] {
            assert_eq!(one(x), (0.5 * x).sin_cos());
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = one(x);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
