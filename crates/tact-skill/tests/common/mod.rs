//! Helpers shared by the integration tests (included with `mod common;`).
#![allow(dead_code)]

use tact_skill::learn::symmetric_eigen;
use tact_skill::{Demonstration, SkillModel};

/// Max |a − b| over two slices of equal length.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Eigenvalues (ascending) and eigenvectors (columns) of a symmetric D×D matrix.
pub fn eig(m: &[f64], dim: usize) -> (Vec<f64>, Vec<f64>) {
    symmetric_eigen(m, dim).unwrap()
}

/// Checks every K_i^P: symmetric, eigenvalues in [κ_min, κ_max] (to 1e-9), both extremes reached (to 1e-9).
pub fn assert_stiffness_invariants(model: &SkillModel) {
    let (dim, k) = (model.dim(), model.states());
    let (lo, hi) = (model.params().kp_min, model.params().kp_max);
    let mut all = Vec::new();
    for i in 0..k {
        let s = model.state_stiffness(i);
        for a in 0..dim {
            for b in 0..dim {
                assert_eq!(s[a * dim + b], s[b * dim + a], "K_{i} not symmetric");
            }
        }
        let (vals, _) = eig(s, dim);
        for &v in &vals {
            assert!(
                v >= lo - 1e-9 && v <= hi + 1e-9,
                "K_{i} eigenvalue {v} outside [{lo}, {hi}]"
            );
            assert!(v > 0.0);
        }
        all.extend(vals);
    }
    let min = all.iter().copied().fold(f64::INFINITY, f64::min);
    let max = all.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert!((max - hi).abs() <= 1e-9, "κ_max not reached: {max}");
    if model.stiffness_range_degenerate() {
        assert!(
            (min - hi).abs() <= 1e-9,
            "degenerate range: every eigenvalue must be κ_max, found {min}"
        );
    } else {
        assert!((min - lo).abs() <= 1e-9, "κ_min not reached: {min}");
    }
}

/// Every number of a model (μ, Σ, K, orientations) as one vector.
pub fn model_numbers(m: &SkillModel) -> Vec<f64> {
    let mut v: Vec<f64> = m.mu().to_vec();
    v.extend_from_slice(m.sigma());
    v.extend_from_slice(m.stiffness());
    if let Some(o) = m.orientations() {
        for q in o {
            v.extend_from_slice(q);
        }
    }
    v
}

/// A demonstration from a reproduced trajectory, with its positions, velocities and accelerations.
pub fn demo_from(traj: &tact_skill::Trajectory, label: &str) -> Demonstration {
    Demonstration::new(label, traj.dim, traj.dt, traj.position.clone())
        .unwrap()
        .with_velocity(traj.velocity.clone())
        .unwrap()
        .with_acceleration(traj.acceleration.clone())
        .unwrap()
}
