// Scratch timing probe (not committed).
use std::hint::black_box;
use std::time::Instant;
use tact_robot::{RobotData, crba, factor, kinematics, rnea, wam};

const Q: [f64; 7] = [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2];
const QD: [f64; 7] = [0.2, -0.3, 0.5, 0.4, -1.0, 1.2, 0.8];
const QDD: [f64; 7] = [1.0, -0.5, 0.3, 0.8, -2.0, 1.5, 0.5];

fn time(name: &str, mut f: impl FnMut() -> f64) {
    if let Ok(n) = std::env::var("PROBE_LOOP") {
        let n: usize = n.parse().unwrap();
        let mut acc = 0.0;
        for _ in 0..n {
            acc += f();
        }
        println!("{name} {acc:.1e}");
        return;
    }
    let iters = 1000;
    let mut best = f64::INFINITY;
    let mut acc = 0.0;
    for _ in 0..300 {
        let t = Instant::now();
        for _ in 0..iters {
            acc += f();
        }
        best = best.min(t.elapsed().as_secs_f64() / iters as f64);
    }
    println!("{name:40} {:8.1} ns  ({acc:.1e})", best * 1e9);
}

mod trig {
const INV_PIO2: f64 = 6.366_197_723_675_813_824_33e-1;
/// The first 33 bits of π/2, so that n·PIO2_1 is exact for |n| < 2²⁰.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
/// π/2 − PIO2_1.
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// 1.5·2⁵²: adding it rounds any |v| < 2⁵¹ to an integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;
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
fn sin_cos(x: f64) -> (f64, f64) {
    // `!(a < b)` also sends NaN to the standard library.
    if !(x.abs() < REDUCTION_LIMIT) {
        return x.sin_cos();
    }
    // Round to nearest by adding and removing 1.5·2⁵² (`f64::round` is a library call without SSE4.1).
    let n = (x * INV_PIO2 + ROUNDER) - ROUNDER;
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


pub fn sc(x: f64) -> (f64, f64) { sin_cos(x) }
}
fn main() {
    let which: Vec<String> = std::env::args().skip(1).collect();
    let on = |s: &str| which.is_empty() || which.iter().any(|w| s == w.as_str());
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    if on("fk") {
        time("fk", || {
            kinematics::forward_kinematics(&model, &mut data, black_box(&Q));
            data.link_in_world(8).translation.vector.x
        });
    }
    if on("fv") {
        time("forward_velocities", || {
            kinematics::forward_velocities(&model, &mut data, black_box(&Q), black_box(&QD));
            data.link_in_world(8).translation.vector.x
        });
    }
    if on("rs") {
        time("rs: rnea from state", || rnea::rnea(&model, &mut data, black_box(&Q), black_box(&QD), black_box(&QDD))[0]);
    }
    if on("pre") {
        rnea::rnea(&model, &mut data, &Q, &QD, &QDD);
        time("pre: rnea positions precomputed", || rnea::rnea_at_current_kinematics(&model, &mut data, black_box(&QD), black_box(&QDD))[0]);
    }
    if on("cpre") {
        kinematics::forward_kinematics(&model, &mut data, &Q);
        crba::mass_matrix_at_current_kinematics(&model, &mut data);
        time("cpre: crba positions precomputed", || crba::mass_matrix_at_current_kinematics(&model, &mut data)[(0, 0)]);
    }
    if on("rnea") {
        time("rnea from state", || rnea::rnea(&model, &mut data, black_box(&Q), black_box(&QD), black_box(&QDD))[0]);
        rnea::rnea(&model, &mut data, &Q, &QD, &QDD);
        time("rnea positions precomputed", || rnea::rnea_at_current_kinematics(&model, &mut data, black_box(&QD), black_box(&QDD))[0]);
    }
    if on("crba") {
        time("crba from state", || crba::mass_matrix(&model, &mut data, black_box(&Q))[(0, 0)]);
        kinematics::forward_kinematics(&model, &mut data, &Q);
        crba::mass_matrix_at_current_kinematics(&model, &mut data);
        time("crba positions precomputed", || crba::mass_matrix_at_current_kinematics(&model, &mut data)[(0, 0)]);
        time("crba+factor positions precomputed", || {
            crba::mass_matrix_at_current_kinematics(&model, &mut data);
            factor::factor_mass_matrix(&model, &mut data) as u8 as f64
        });
        time("factor", || factor::factor_mass_matrix(&model, &mut data) as u8 as f64);
    }
    if on("sc") {
        let xs: Vec<f64> = (0..7).map(|i| i as f64 * 0.3 - 1.0).collect();
        time("std sin_cos x7", || xs.iter().map(|&x| { let (s, c) = black_box(x).sin_cos(); s + c }).sum());
        time("fdlibm sin_cos x7", || xs.iter().map(|&x| { let (s, c) = trig::sc(black_box(x)); s + c }).sum());
    }
}
