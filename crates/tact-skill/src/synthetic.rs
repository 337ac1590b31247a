//! Synthetic demonstrations of the paper's two tasks (docs/method.md §6). **These are synthetic**: no
//! recordings of the paper's demonstrations exist. They are made so that their variability has the structure the
//! paper describes, exactly as follows.
//!
//! # World frame
//! The robot base mounting surface at the origin, z up, x forward, +y the robot's left. The WAM shoulder is at
//! (0, 0, 0.346) m. Every generated point lies within 0.8 m of the shoulder and has x ≥ 0.3 m (a test checks
//! this over many seeds; the perturbation draws are truncated at 3σ, which guarantees it).
//!
//! # Common rules
//! - Sample period dt = 0.01 s; the CSV time column is t = n·dt.
//! - Random numbers: `rand::rngs::StdRng::seed_from_u64(seed)` (rand 0.10), drawn demonstration by
//!   demonstration in the order written below. A "draw N(0, σ²)" is σ·z with z a standard normal redrawn until
//!   |z| ≤ 3 (truncated at 3σ); a "draw U(−1, 1)" is `random_range(-1.0..1.0)`.
//! - β(τ) = 10τ³ − 15τ⁴ + 6τ⁵ is the minimum-jerk blend (τ clamped to [0, 1]); b(τ) = 64τ³(1 − τ)³ is a bump
//!   with b(0) = b(1) = 0, b(½) = 1 and zero first and second derivatives at both ends. Both are smooth, so
//!   the paths have smooth velocities and accelerations; there is no white noise (its numerical derivatives
//!   would swamp the sub-millimetre structure of the ironing task).
//! - Orientation columns (qw, qx, qy, qz) are written for every sample.
//!
//! # Tray (`Task::Tray`, 6 states in the paper)
//! From the robot's left to a table at its right, kept level. The paper's tray is compliant "until the robot
//! approaches the table": the demonstrations disagree across the path from the start and through the whole
//! transport, agree only as they approach the table, and end together on it. Per demonstration m:
//! 1. length T_m = round(300·(1 + 0.05·u)) samples, u = draw U(−1, 1) (2.85 s to 3.15 s);
//! 2. an offset a = (draw N(0, 0.03²), draw N(0, 0.03²)) and a bow c = (draw N(0, 0.02²), draw N(0, 0.02²)),
//!    both across the path, then an end offset e = (draw N(0, 0.001²) for x, y, z), in metres;
//! 3. the movement takes the first 85 % of the samples and the tray then rests: τ_n = min(1, n/(0.85·(T_m − 1))),
//!    n = 0..T_m − 1;
//! 4. the envelope w(τ) = 1 − β((τ − 0.6)/0.3): 1 until τ = 0.6, falling smoothly to 0 at τ = 0.9, when the
//!    tray is 1 % of the way from the table (β(0.9) = 0.991);
//! 5. x_n = p₀ + (p₁ − p₀)·β(τ_n) + (0.10, 0, 0.05)·b(τ_n) + w(τ_n)·Σ_k (a_k + c_k·b(τ_n))·n_k + e·β(τ_n),
//!    with p₀ = (0.45, 0.40, 0.50) (held at the robot's left), p₁ = (0.45, −0.45, 0.35) (on the table at its
//!    right), n₁ = (1, 0, 0) and n₂ = the unit vector along (p₁ − p₀) × n₁ (nearly vertical): the two
//!    directions across the chord, so that the variability is across the path, which the learning turns into
//!    stiffness, not along it, which would be timing; the (0.10, 0, 0.05) bump carries the tray forward and up,
//!    away from the robot's body, in transport;
//! 6. orientation constant (w, x, y, z) = (0, 1, 0, 0): a half turn about the world x axis, so the tool z axis
//!    points straight down and the tray stays level.
//!
//! So the demonstrations differ across the path by 3 cm (standard deviation) at the start and about 3.6 cm in
//! transport, by 1 mm along every axis at the end, where they also rest, and the tightening happens in the last
//! third of the movement, as the tray approaches the table.
//!
//! # Ironing (`Task::Ironing`, 8 states in the paper)
//! Strokes on a table whose top is at z = 0.25 m, centred at (0.6, 0, 0.25); the iron is always in contact.
//! Per demonstration m:
//! 1. five waypoints w_k, k = 0..4: x = 0.5 for even k and 0.7 for odd k (strokes of 20 cm, forward and back),
//!    y = −0.08 + 0.04·k (the strokes drift 4 cm to the robot's left each time), z = 0.25;
//! 2. each waypoint is perturbed by (draw N(0, 0.015²), draw N(0, 0.025²), draw N(0, 0.0003²)) m, drawn in the
//!    order k = 0..4;
//! 3. each stroke j = 0..3 bows sideways by bow_j = draw N(0, 0.02²) m (drawn for j = 0..3);
//! 4. stroke j has L_j = round(100·(1 + 0.05·u_j)) samples, u_j = draw U(−1, 1) for j = 0..3; within stroke j,
//!    sample i = 0..L_j − 1, with τ = i/L_j, is w_j + (w_{j+1} − w_j)·β(τ) + (0, bow_j·b(τ), 0); a final sample
//!    at w₄ closes the demonstration (T_m = 1 + Σ L_j, about 4 s);
//! 5. heading ψ = draw N(0, (2°)²), constant over the demonstration; orientation q = q_z(ψ) ⊗ (0, 1, 0, 0),
//!    q_z(ψ) = (cos ψ/2, 0, 0, sin ψ/2): the sole flat on the table (tool z down), the iron turned by ψ about
//!    the vertical.
//!
//! So in the table plane the demonstrations differ by 1.5 to 2.5 cm, vertically by 0.3 mm.
//!
//! # Fig. 1 (2-D, [`Fig1Demos`], 6 states)
//! The paper's Fig. 1 example in the plane: four demonstrations of a 1 m arch whose start points lie on a
//! 15 cm ring and whose ends agree to 2 mm, for the planar point mass of `tact_figures::planar` (which
//! learns them with the planar point's stiffness range). [`Fig1Demos`] gives every number; its random
//! numbers come from its own seeded SplitMix64, not from `StdRng`.

use std::f64::consts::PI;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

use crate::demonstration::Demonstration;
use crate::error::Result;

/// The two tasks of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Task {
    /// Carrying a tray from the robot's left to a table at its right, level.
    Tray,
    /// Ironing a napkin: strokes on a table.
    Ironing,
}

impl Task {
    /// "tray" or "ironing".
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "tray" => Some(Task::Tray),
            "ironing" => Some(Task::Ironing),
            _ => None,
        }
    }

    /// "tray" or "ironing": the name [`Task::parse`] reads.
    pub fn name(self) -> &'static str {
        match self {
            Task::Tray => "tray",
            Task::Ironing => "ironing",
        }
    }

    /// The paper's number of states for the task (6 and 8).
    pub fn paper_states(self) -> usize {
        match self {
            Task::Tray => 6,
            Task::Ironing => 8,
        }
    }

    /// The task's controlled point in the tool link's frame \[m\]: the point whose positions the
    /// demonstrations record and the controllers drive along the skill (the tool point of
    /// `tact_control::ControllerParams::tool_point`). The tray's centre sits on the tool plate, at the
    /// tool frame's origin; the iron's sole is [`IRON_SOLE_OFFSET`] along the tool frame's z.
    pub fn tool_point(self) -> [f64; 3] {
        match self {
            Task::Tray => [0.0, 0.0, 0.0],
            Task::Ironing => [0.0, 0.0, IRON_SOLE_OFFSET],
        }
    }
}

/// Distance from the tool plate to the iron's sole, along the tool frame's z \[m\] (the ironing's
/// [`Task::tool_point`]; the simulated iron is this tall).
pub const IRON_SOLE_OFFSET: f64 = 0.045;

/// The sample period of the synthetic demonstrations.
pub const DT: f64 = 0.01;
/// The WAM shoulder in the world frame.
pub const SHOULDER: [f64; 3] = [0.0, 0.0, 0.346];
/// The paper's number of demonstrations.
pub const DEFAULT_COUNT: usize = 7;

/// The minimum-jerk blend β(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ clamped to [0, 1].
pub fn min_jerk(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 - 15.0 * t + 6.0 * t * t)
}

/// The bump b(τ) = 64τ³(1 − τ)³, zero outside [0, 1].
pub fn bump(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    64.0 * (t * (1.0 - t)).powi(3)
}

fn normal(rng: &mut StdRng, sigma: f64) -> f64 {
    loop {
        let z: f64 = rng.sample(StandardNormal);
        if z.abs() <= 3.0 {
            return sigma * z;
        }
    }
}

fn uniform(rng: &mut StdRng) -> f64 {
    rng.random_range(-1.0..1.0)
}

/// The Hamilton product a ⊗ b of quaternions (w, x, y, z).
pub fn quat_mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The tool pointing down: a half turn about the world x axis.
pub const TOOL_DOWN: [f64; 4] = [0.0, 1.0, 0.0, 0.0];

/// `count` demonstrations of `task` from `seed` (see the module docs for exactly how).
pub fn generate(task: Task, count: usize, seed: u64) -> Result<Vec<Demonstration>> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..count)
        .map(|m| match task {
            Task::Tray => tray(&mut rng, m),
            Task::Ironing => ironing(&mut rng, m),
        })
        .collect()
}

fn tray(rng: &mut StdRng, m: usize) -> Result<Demonstration> {
    let samples = (300.0 * (1.0 + 0.05 * uniform(rng))).round() as usize;
    let offset = [normal(rng, 0.03), normal(rng, 0.03)];
    let bow = [normal(rng, 0.02), normal(rng, 0.02)];
    let e: Vec<f64> = (0..3).map(|_| normal(rng, 0.001)).collect();
    let p0 = [0.45, 0.40, 0.50];
    let p1 = [0.45, -0.45, 0.35];
    let arc = [0.10, 0.0, 0.05];
    // The two directions across the chord: x, and chord × x.
    let chord = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
    let up: [f64; 3] = [0.0, chord[2], -chord[1]];
    let norm = (up[1] * up[1] + up[2] * up[2]).sqrt();
    let across = [[1.0, 0.0, 0.0], [0.0, up[1] / norm, up[2] / norm]];
    let moving = 0.85 * (samples - 1) as f64;
    let mut pos = Vec::with_capacity(samples * 3);
    for n in 0..samples {
        let tau = (n as f64 / moving).min(1.0);
        let (be, bu) = (min_jerk(tau), bump(tau));
        let envelope = 1.0 - min_jerk((tau - 0.6) / 0.3);
        for d in 0..3 {
            let spread: f64 = (0..2)
                .map(|k| (offset[k] + bow[k] * bu) * across[k][d])
                .sum();
            pos.push(p0[d] + (p1[d] - p0[d]) * be + arc[d] * bu + envelope * spread + e[d] * be);
        }
    }
    Demonstration::new(format!("{}", m + 1), 3, DT, pos)?.with_orientation(vec![TOOL_DOWN; samples])
}

fn ironing(rng: &mut StdRng, m: usize) -> Result<Demonstration> {
    let mut way = [[0.0f64; 3]; 5];
    for (k, w) in way.iter_mut().enumerate() {
        let nominal = [
            if k % 2 == 0 { 0.5 } else { 0.7 },
            -0.08 + 0.04 * k as f64,
            0.25,
        ];
        let dev = [normal(rng, 0.015), normal(rng, 0.025), normal(rng, 0.0003)];
        for d in 0..3 {
            w[d] = nominal[d] + dev[d];
        }
    }
    let bows: Vec<f64> = (0..4).map(|_| normal(rng, 0.02)).collect();
    let lens: Vec<usize> = (0..4)
        .map(|_| (100.0 * (1.0 + 0.05 * uniform(rng))).round() as usize)
        .collect();
    let psi = normal(rng, 2f64.to_radians());
    let q = quat_mul([(psi / 2.0).cos(), 0.0, 0.0, (psi / 2.0).sin()], TOOL_DOWN);
    let mut pos = Vec::new();
    for (j, &len) in lens.iter().enumerate() {
        for i in 0..len {
            let tau = i as f64 / len as f64;
            let b = min_jerk(tau);
            for d in 0..3 {
                let bow = if d == 1 { bows[j] * bump(tau) } else { 0.0 };
                pos.push(way[j][d] + (way[j + 1][d] - way[j][d]) * b + bow);
            }
        }
    }
    pos.extend_from_slice(&way[4]);
    let samples = pos.len() / 3;
    Demonstration::new(format!("{}", m + 1), 3, DT, pos)?.with_orientation(vec![q; samples])
}

// ---------------------------------------------------------------------------------------------------------
// Fig. 1 demonstrations (2-D)
// ---------------------------------------------------------------------------------------------------------

/// Sample period of the Fig. 1 demonstrations, in s.
pub const FIG1_DT: f64 = 0.01;
/// Samples per Fig. 1 demonstration (3 s).
pub const FIG1_SAMPLES: usize = 300;
/// The paper's Fig. 1 shows four demonstrations.
pub const FIG1_DEMOS: usize = 4;
/// States of the Fig. 1 model: six, so that the centres lie at phase fractions 0, 0.2, ..., 1.
pub const FIG1_STATES: usize = 6;
/// Nominal start p₀, in m.
pub const FIG1_START: [f64; 2] = [0.0, 0.0];
/// Nominal end p₁, in m.
pub const FIG1_END: [f64; 2] = [1.0, 0.0];
/// Height of the arch a, in m (the path bulges by a·b(τ) along +y).
pub const FIG1_ARCH: [f64; 2] = [0.0, 0.3];
/// Radius of the ring of start offsets, in m (see [`Fig1Demos`]).
pub const FIG1_START_RADIUS: f64 = 0.15;
/// Relative standard deviation of each start offset's radius.
pub const FIG1_RADIUS_JITTER: f64 = 0.2;
/// Standard deviation of each coordinate of a demonstration's end offset, in m.
pub const FIG1_END_SPREAD: f64 = 0.002;

/// The nominal Fig. 1 path at τ ∈ [0, 1]: p(τ) = p₀ + (p₁ − p₀) β(τ) + a b(τ) ([`min_jerk`], [`bump`]).
pub fn fig1_nominal(tau: f64) -> [f64; 2] {
    let (be, bu) = (min_jerk(tau), bump(tau));
    [
        FIG1_START[0] + (FIG1_END[0] - FIG1_START[0]) * be + FIG1_ARCH[0] * bu,
        FIG1_START[1] + (FIG1_END[1] - FIG1_START[1]) * be + FIG1_ARCH[1] * bu,
    ]
}

/// How to make a Fig.-1-like demonstration set (the paper's Fig. 1, top left). **The demonstrations are
/// synthetic.** Exactly:
///
/// - each has [`FIG1_SAMPLES`] = 300 samples at [`FIG1_DT`] = 0.01 s (3 s), τ_n = n/299, n = 0..299;
/// - the nominal path is an arch from p₀ = (0, 0) to p₁ = (1, 0) m rising 0.3 m:
///   p(τ) = p₀ + (p₁ − p₀) β(τ) + (0, 0.3) b(τ), with the minimum-jerk blend β(τ) = 10τ³ − 15τ⁴ + 6τ⁵ and
///   the bump b(τ) = 64τ³(1 − τ)³ (smooth, at rest at both ends; the tray uses the same two);
/// - demonstration m (m = 0..M − 1) is x_n = p(τ_n) + s_m (1 − β(τ_n)) + e_m β(τ_n): a start offset s_m that
///   fades out along the movement and an end offset e_m that fades in;
/// - the start offsets lie on a ring around p₀, evenly spaced in angle, so that for M ≥ 3 their spread is
///   the same in every direction (a random draw of four points is often narrow across the path by
///   chance): s_m = R (1 + j z_m) (cos θ_m, sin θ_m), θ_m = 2π (u + m/M), with R = `start_radius`,
///   j = `radius_jitter`, u a uniform in [0, 1) drawn once and z_m a normal; the end offsets e_m have each
///   coordinate `end_spread`·z;
/// - random numbers: SplitMix64 seeded with `seed` (state += 0x9E3779B97F4A7C15, then the standard
///   mix); a uniform is the top 53 bits of a draw times 2⁻⁵³; a normal is Box–Muller
///   √(−2 ln(1 − u₁)) cos(2π u₂) from two fresh uniforms, redrawn until |z| ≤ 3 (truncated at 3σ). The
///   draws are, in order: u, then for each demonstration z_m, e_x, e_y.
///
/// With the defaults (R = 0.15 m, j = 0.2, 2 mm) the widest pair of demonstrations starts 35 cm apart (seed
/// 1), and is 33 cm apart at τ = 0.2, 17 cm at τ = 0.5, 2.2 cm at τ = 0.8 and 5 mm at the end:
/// loose early, tight late. Learned with [`FIG1_STATES`] = 6 states and the planar point's stiffness range
/// (`tact_figures::planar`: `fig1_sizing`, `Fig1Learn::learn`), the stiffness across the path is 201 at
/// phase fraction 0.2 and 916 at 0.8 (of [κ_min, κ_max] = [200, 3000]). A smaller ring gives less
/// contrast: eq. (3)'s residuals also hold the path's own motion within each state's time window (about
/// ±12 cm mid-path: 0.6 m/s over the window's 0.2 s standard deviation), which enters λ_min of eq. (4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fig1Demos {
    /// M, the number of demonstrations. Default [`FIG1_DEMOS`] = 4, as in the paper's Fig. 1.
    pub count: usize,
    /// The seed. Default 1.
    pub seed: u64,
    /// R, in m. Default [`FIG1_START_RADIUS`] = 0.15 m.
    pub start_radius: f64,
    /// j. Default [`FIG1_RADIUS_JITTER`] = 0.2.
    pub radius_jitter: f64,
    /// Standard deviation of each end offset coordinate, in m. Default [`FIG1_END_SPREAD`] = 2 mm.
    pub end_spread: f64,
}

impl Default for Fig1Demos {
    fn default() -> Self {
        Self {
            count: FIG1_DEMOS,
            seed: 1,
            start_radius: FIG1_START_RADIUS,
            radius_jitter: FIG1_RADIUS_JITTER,
            end_spread: FIG1_END_SPREAD,
        }
    }
}

impl Fig1Demos {
    /// The default set with `count` demonstrations from `seed`.
    pub fn new(count: usize, seed: u64) -> Self {
        Self {
            count,
            seed,
            ..Self::default()
        }
    }

    /// The demonstrations (2-D, at [`FIG1_DT`], labelled "1" to "M").
    pub fn generate(&self) -> Result<Vec<Demonstration>> {
        let mut rng = SplitMix64(self.seed);
        let phase = rng.uniform();
        (0..self.count)
            .map(|m| {
                let angle = 2.0 * PI * (phase + m as f64 / self.count as f64);
                let radius =
                    self.start_radius * (1.0 + self.radius_jitter * rng.truncated_normal());
                let s = [angle.cos() * radius, angle.sin() * radius];
                let e = [
                    rng.truncated_normal() * self.end_spread,
                    rng.truncated_normal() * self.end_spread,
                ];
                let mut pos = Vec::with_capacity(2 * FIG1_SAMPLES);
                for n in 0..FIG1_SAMPLES {
                    let tau = n as f64 / (FIG1_SAMPLES - 1) as f64;
                    let be = min_jerk(tau);
                    let p = fig1_nominal(tau);
                    for d in 0..2 {
                        pos.push(p[d] + s[d] * (1.0 - be) + e[d] * be);
                    }
                }
                Demonstration::new(format!("{}", m + 1), 2, FIG1_DT, pos)
            })
            .collect()
    }
}

/// [`Fig1Demos::new`]`(count, seed)`[`.generate()`](Fig1Demos::generate).
pub fn fig1_demonstrations(count: usize, seed: u64) -> Result<Vec<Demonstration>> {
    Fig1Demos::new(count, seed).generate()
}

/// SplitMix64 (Steele, Lea and Flood 2014): the Fig. 1 set's own seeded generator, kept so that the set
/// stays what it has always been, bit for bit (the tray and ironing use `StdRng`).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal truncated at ±3 (redrawn).
    fn truncated_normal(&mut self) -> f64 {
        loop {
            let (u1, u2) = (self.uniform(), self.uniform());
            let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (2.0 * PI * u2).cos();
            if z.abs() <= 3.0 {
                return z;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blends() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-15);
        assert_eq!(bump(0.5), 1.0);
        assert_eq!(bump(0.0), 0.0);
        assert_eq!(bump(1.0), 0.0);
    }

    #[test]
    fn quaternion_product_of_a_yaw_and_tool_down_is_unit() {
        let psi: f64 = 0.3;
        let q = quat_mul([(psi / 2.0).cos(), 0.0, 0.0, (psi / 2.0).sin()], TOOL_DOWN);
        assert!((q.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(quat_mul([1.0, 0.0, 0.0, 0.0], TOOL_DOWN), TOOL_DOWN);
    }

    #[test]
    fn splitmix_matches_reference_values() {
        // First outputs of SplitMix64 seeded with 0 (the reference implementation's test vector).
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn truncated_normals_have_unit_spread() {
        let mut r = SplitMix64(7);
        let z: Vec<f64> = (0..20_000).map(|_| r.truncated_normal()).collect();
        let mean = z.iter().sum::<f64>() / z.len() as f64;
        let var = z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / z.len() as f64;
        assert!(mean.abs() < 0.03, "{mean}");
        // Truncation at 3σ lowers the variance to 0.9733.
        assert!((var - 0.9733).abs() < 0.03, "{var}");
        assert!(z.iter().all(|v| v.abs() <= 3.0));
    }
}
