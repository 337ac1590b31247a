//! sin and cos of one angle in one call, for the joint rotations of forward kinematics.
//!
//! `f64::sin_cos` calls the C library twice (about 10–20 ns per joint on the development machine);
//! this is fdlibm's algorithm inlined: reduction by π/2 in two parts (Cody–Waite, the "medium" case of
//! fdlibm's `__ieee754_rem_pio2`) and fdlibm's kernels `__kernel_sin` and `__kernel_cos` on
//! [−π/4, π/4], which are within one ulp. Angles beyond ±2¹⁹·π/2 and non-finite ones go to the
//! standard library.

/// 2/π.
const INV_PIO2: f64 = 6.366_197_723_675_813_824_33e-1;
/// The first 33 bits of π/2, so that n·PIO2_1 is exact for |n| < 2²⁰.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
/// π/2 − PIO2_1.
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// Below this |x| the two-part reduction is accurate (fdlibm uses it up to 2¹⁹·π/2).
const REDUCTION_LIMIT: f64 = 823_549.6;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// sin(x + y) for |x| ≤ π/4, |y| ≤ ulp(x)/2 (fdlibm `__kernel_sin` with iy = 1).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let z = x * x;
    let v = z * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x - ((z * (0.5 * y - v * r) - y) - v * S1)
}

/// cos(x + y) for |x| ≤ π/4 (fdlibm `__kernel_cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// (sin x, cos x).
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    // `!(a < b)` also sends NaN to the standard library.
    if !(x.abs() < REDUCTION_LIMIT) {
        return x.sin_cos();
    }
    let n = (x * INV_PIO2).round();
    // n·PIO2_1 is exact; r − w is x − n·π/2 to about 2⁻⁸⁵·|n|.
    let r = x - n * PIO2_1;
    let w = n * PIO2_1T;
    let y0 = r - w;
    let y1 = (r - y0) - w;
    let s = kernel_sin(y0, y1);
    let c = kernel_cos(y0, y1);
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;

    /// Distance in units in the last place.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / (scale * f64::EPSILON)
    }

    #[test]
    fn agrees_with_the_standard_library_to_a_few_ulps() {
        let mut worst_abs: f64 = 0.0;
        let mut worst_ulps: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst_abs = worst_abs.max((s - s0).abs()).max((c - c0).abs());
            // Relative error only away from the zeros, where the result's ulp is not tiny.
            if s0.abs() > 1e-3 {
                worst_ulps = worst_ulps.max(ulps(s, s0));
            }
            if c0.abs() > 1e-3 {
                worst_ulps = worst_ulps.max(ulps(c, c0));
            }
            x += 0.000_731;
        }
        assert!(worst_abs <= 2.3e-16, "largest |Δ| {worst_abs:e}");
        assert!(worst_ulps <= 2.0, "largest error {worst_ulps} ulp");
    }

    #[test]
    fn exact_at_zero_and_sensible_elsewhere() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(-0.0);
        assert!(s == 0.0 && c == 1.0);
        let tiny = 1e-300;
        assert_eq!(sin_cos(tiny), (tiny, 1.0));
        for x in [1e6, -3e7, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
        for k in -8..=8 {
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s0).abs() < 1e-16 && (c - c0).abs() < 1e-16, "{x}");
        }
    }
}
