//! Synthetic demonstrations of the paper's two tasks (SPEC.md section 5). **These are synthetic**: no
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

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;

use crate::demonstration::Demonstration;
use crate::error::Result;

/// The two tasks of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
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

    /// The paper's number of states for the task (6 and 8).
    pub fn paper_states(self) -> usize {
        match self {
            Task::Tray => 6,
            Task::Ironing => 8,
        }
    }
}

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
}
