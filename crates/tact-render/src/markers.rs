//! What a frame shows besides the scene itself, as plain geometry (no OpenGL): the head the controller
//! believes in, the barrier's d_min, the undisturbed path and the path taken, the repulsion and the push,
//! the learned stiffness as an ellipsoid and the heads-up line. [`crate::FrameRenderer`] draws them.
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::run_dir::{RunLog, Sample};

/// Which marker a geometry belongs to (to draw a frame with some left out).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The head the controller believes in, where it differs from the true one.
    BelievedHead,
    /// d_min around x_O while the barrier is on.
    Barrier,
    /// The undisturbed run's tool path.
    UndisturbedPath,
    /// The tool's path so far.
    PathTaken,
    /// f_O at x_O.
    Repulsion,
    /// The scenario's push at the tool.
    Push,
    /// K̂(t) at the tool.
    Stiffness,
    /// The heads-up line.
    Hud,
}

/// One marker's geometry, in the world frame \[m\].
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Sphere {
        center: [f64; 3],
        radius: f64,
    },
    /// Semi-axes along the columns of `axes`.
    Ellipsoid {
        center: [f64; 3],
        semi_axes: [f64; 3],
        axes: Matrix3<f64>,
    },
    /// A solid arrow from `from` to `to`, `radius` thick.
    Arrow {
        from: [f64; 3],
        to: [f64; 3],
        radius: f64,
    },
    /// A thin capsule (a gaze).
    Capsule {
        from: [f64; 3],
        to: [f64; 3],
        radius: f64,
    },
    /// A line `width` pixels wide.
    Line {
        from: [f64; 3],
        to: [f64; 3],
        width: f64,
    },
    /// Text at a point (ASCII, at most 99 characters).
    Label {
        at: [f64; 3],
        text: String,
    },
}

/// A marker: its role, shape and colour (RGBA in [0, 1]).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    pub role: Role,
    pub shape: Shape,
    pub rgba: [f32; 4],
}

/// The markers' sizes and scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MarkerSettings {
    /// d_min of the barrier plus the collision margin: the radius around x_O that the head's centre must
    /// stay out of \[m\]. Default 0.15 + 0.02 (mode (b)'s defaults).
    pub barrier_radius: f64,
    /// d_min itself, for the margin d − d_min that colours it \[m\]. Default 0.15.
    pub barrier_distance: f64,
    /// Radius of the head sphere \[m\]. Default 0.1 (the scene's).
    pub head_radius: f64,
    /// Arrow length per newton \[m/N\]. Default 0.02.
    pub force_scale: f64,
    /// The longest arrow \[m\]. Default 0.4.
    pub max_arrow: f64,
    /// The ellipsoid's semi-axis along the most compliant direction of the whole run \[m\]: semi-axes are
    /// this × κ_least / κ_i, for the eigenvalues κ_i of K̂(t) and the least κ_least over the run. Default
    /// 0.08.
    pub compliance_axis: f64,
    /// The most segments each path is drawn with. Default 120.
    pub path_segments: usize,
    /// The believed head is drawn when it is this far from the true one \[m\]. Default 0.01.
    pub believed_threshold: f64,
}

impl Default for MarkerSettings {
    fn default() -> Self {
        let margin = tact_control::params::DEFAULT_COLLISION_MARGIN;
        let d_min = tact_control::PrioritizedParams::default().barrier_distance;
        Self {
            barrier_radius: d_min + margin,
            barrier_distance: d_min,
            head_radius: 0.1,
            force_scale: 0.02,
            max_arrow: 0.4,
            compliance_axis: 0.08,
            path_segments: 120,
            believed_threshold: 0.01,
        }
    }
}

/// The least eigenvalue of K̂(t) over a run (NaN when no sample has a finite stiffness).
pub fn least_stiffness(run: &RunLog) -> f64 {
    run.samples
        .iter()
        .filter(|s| s.stiffness.iter().all(|v| v.is_finite()))
        .map(|s| SymmetricEigen::new(s.stiffness_matrix()).eigenvalues.min())
        .fold(f64::NAN, f64::min)
}

/// The heads-up line of a cycle: t, r, α, the phase time, d, the protective state and the head's
/// tracking (ASCII: MuJoCo's font has no Greek letters).
pub fn hud_line(s: &Sample) -> String {
    let protective = match s.protective as i64 {
        1 => "retreat",
        2 => "hold",
        _ => "monitoring",
    };
    let tracking = match s.tracking as i64 {
        1 => "tracked",
        2 => "held",
        3 => "stale",
        _ => "unseen",
    };
    let d = if s.distance.is_finite() {
        format!("{:.3} m", s.distance)
    } else {
        "-".into()
    };
    format!(
        "t {:.2} s  r {:.2}  alpha {:.2}/s  phase {:.2} s  d {d}  {protective}  head {tracking}",
        s.t, s.risk, s.phase_rate, s.phase_time
    )
}

fn finite(p: &[f64; 3]) -> bool {
    p.iter().all(|v| v.is_finite())
}

fn norm(v: &[f64; 3]) -> f64 {
    Vector3::from(*v).norm()
}

/// Linear blend of two colours.
fn mix(a: [f32; 3], b: [f32; 3], w: f64) -> [f32; 3] {
    let w = w.clamp(0.0, 1.0) as f32;
    [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * w)
}

/// The colour of a barrier margin m = d − d_min: red at m ≤ 0, yellow at 5 cm, green from 10 cm on.
pub fn margin_colour(margin: f64) -> [f32; 3] {
    const RED: [f32; 3] = [0.9, 0.1, 0.1];
    const YELLOW: [f32; 3] = [0.95, 0.85, 0.1];
    const GREEN: [f32; 3] = [0.1, 0.8, 0.2];
    if margin <= 0.05 {
        mix(RED, YELLOW, margin / 0.05)
    } else {
        mix(YELLOW, GREEN, (margin - 0.05) / 0.05)
    }
}

/// A path as at most `segments` line pieces.
fn polyline(
    points: &[[f64; 3]],
    segments: usize,
    width: f64,
    rgba: [f32; 4],
    role: Role,
) -> Vec<Marker> {
    if points.len() < 2 || segments == 0 {
        return Vec::new();
    }
    let step = points.len().div_ceil(segments).max(1);
    let mut picked: Vec<[f64; 3]> = points.iter().step_by(step).copied().collect();
    if picked.last() != points.last() {
        picked.push(*points.last().unwrap_or(&picked[0]));
    }
    picked
        .windows(2)
        .filter(|w| finite(&w[0]) && finite(&w[1]) && w[0] != w[1])
        .map(|w| Marker {
            role,
            shape: Shape::Line {
                from: w[0],
                to: w[1],
                width,
            },
            rgba,
        })
        .collect()
}

/// An arrow for force `f` \[N\] ending at (`ends_at`) or starting from `point`; nothing for no force.
fn force_arrow(
    point: [f64; 3],
    f: [f64; 3],
    ends_at: bool,
    settings: &MarkerSettings,
    role: Role,
    rgba: [f32; 4],
) -> Option<Marker> {
    let n = norm(&f);
    if !(n > 1e-9 && finite(&point) && finite(&f)) {
        return None;
    }
    let len = (n * settings.force_scale).min(settings.max_arrow);
    let dir = Vector3::from(f) / n;
    let p = Vector3::from(point);
    let (from, to) = if ends_at {
        (p - dir * len, p)
    } else {
        (p, p + dir * len)
    };
    Some(Marker {
        role,
        shape: Shape::Arrow {
            from: from.into(),
            to: to.into(),
            radius: 0.012,
        },
        rgba,
    })
}

/// The markers of cycle `index` of `run` (with `sample` as that cycle's state: the cycle itself, or a
/// changed copy). `least_kappa` is [`least_stiffness`] of the run, `barrier` whether it was on.
pub fn markers(
    run: &RunLog,
    index: usize,
    sample: &Sample,
    least_kappa: f64,
    settings: &MarkerSettings,
) -> Vec<Marker> {
    let mut out = Vec::new();
    // The head the controller believes in.
    let believed = sample.believed_head;
    let off = Vector3::from(believed) - Vector3::from(sample.head);
    if finite(&believed) && off.norm() > settings.believed_threshold {
        let rgb = match sample.tracking as i64 {
            2 => [0.95, 0.8, 0.1],
            3 => [0.9, 0.15, 0.1],
            _ => [0.2, 0.75, 0.9],
        };
        out.push(Marker {
            role: Role::BelievedHead,
            shape: Shape::Sphere {
                center: believed,
                radius: settings.head_radius,
            },
            rgba: [rgb[0], rgb[1], rgb[2], 0.35],
        });
        if finite(&sample.believed_gaze) {
            let to = Vector3::from(believed) + 0.35 * Vector3::from(sample.believed_gaze);
            out.push(Marker {
                role: Role::BelievedHead,
                shape: Shape::Capsule {
                    from: believed,
                    to: to.into(),
                    radius: 0.008,
                },
                rgba: [rgb[0], rgb[1], rgb[2], 0.8],
            });
        }
    }
    // d_min around x_O.
    if run.info.barrier && finite(&sample.closest_point) && sample.distance.is_finite() {
        let rgb = margin_colour(sample.distance - settings.barrier_distance);
        out.push(Marker {
            role: Role::Barrier,
            shape: Shape::Sphere {
                center: sample.closest_point,
                radius: settings.barrier_radius,
            },
            rgba: [rgb[0], rgb[1], rgb[2], 0.25],
        });
    }
    // The paths.
    out.extend(polyline(
        &run.reference,
        settings.path_segments,
        3.0,
        [0.35, 0.45, 0.95, 1.0],
        Role::UndisturbedPath,
    ));
    let taken: Vec<[f64; 3]> = run.samples[..=index.min(run.samples.len() - 1)]
        .iter()
        .map(|s| s.tool)
        .collect();
    out.extend(polyline(
        &taken,
        settings.path_segments,
        4.0,
        [0.95, 0.5, 0.1, 1.0],
        Role::PathTaken,
    ));
    // The forces.
    out.extend(force_arrow(
        sample.closest_point,
        sample.repulsion,
        false,
        settings,
        Role::Repulsion,
        [0.9, 0.2, 0.6, 1.0],
    ));
    out.extend(force_arrow(
        sample.tool,
        sample.push,
        true,
        settings,
        Role::Push,
        [0.9, 0.1, 0.1, 1.0],
    ));
    // K̂(t) as its compliance ellipsoid.
    if sample.stiffness.iter().all(|v| v.is_finite()) && least_kappa > 0.0 && finite(&sample.tool) {
        let eig = SymmetricEigen::new(sample.stiffness_matrix());
        if eig.eigenvalues.iter().all(|&k| k > 0.0) {
            let semi =
                [0, 1, 2].map(|i| settings.compliance_axis * least_kappa / eig.eigenvalues[i]);
            out.push(Marker {
                role: Role::Stiffness,
                shape: Shape::Ellipsoid {
                    center: sample.tool,
                    semi_axes: semi,
                    axes: right_handed(eig.eigenvectors),
                },
                rgba: [0.6, 0.2, 0.85, 0.45],
            });
        }
    }
    out
}

/// `m` with its third column flipped if needed, so that it is a rotation.
fn right_handed(mut m: Matrix3<f64>) -> Matrix3<f64> {
    if m.determinant() < 0.0 {
        m.set_column(2, &(-m.column(2)));
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margin_colour_runs_red_yellow_green() {
        let near = |a: [f32; 3], b: [f32; 3]| (0..3).all(|i| (a[i] - b[i]).abs() < 1e-6);
        assert!(near(margin_colour(-0.1), [0.9, 0.1, 0.1]));
        assert!(near(margin_colour(0.05), [0.95, 0.85, 0.1]));
        assert!(near(margin_colour(0.5), [0.1, 0.8, 0.2]));
        // Halfway between yellow and green at 7.5 cm.
        assert!(near(margin_colour(0.075), [0.525, 0.825, 0.15]));
    }

    #[test]
    fn ellipsoid_axes_are_the_compliances() {
        // K = R diag(100, 400, 800) Rᵀ with R a rotation about z by 30°: the semi-axes are
        // 0.08 × 100/κ_i along R's columns.
        let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians());
        let k = r.matrix()
            * Matrix3::from_diagonal(&Vector3::new(100.0, 400.0, 800.0))
            * r.matrix().transpose();
        let sample = Sample {
            stiffness: [
                k[(0, 0)],
                k[(1, 1)],
                k[(2, 2)],
                k[(0, 1)],
                k[(0, 2)],
                k[(1, 2)],
            ],
            tool: [0.5, 0.0, 0.5],
            distance: f64::INFINITY,
            closest_point: [f64::NAN; 3],
            believed_head: [f64::NAN; 3],
            ..Sample::default()
        };
        let run = RunLog {
            info: crate::run_dir::RunInfo {
                task: tact_skill::Task::Tray,
                robot: "wam".into(),
                controller: "superposition".into(),
                barrier: false,
                scenario: "none".into(),
                seed: 1,
                completion_time_s: None,
            },
            samples: vec![sample.clone()],
            reference: Vec::new(),
        };
        assert!((least_stiffness(&run) - 100.0).abs() < 1e-9);
        let m = markers(&run, 0, &sample, 100.0, &MarkerSettings::default());
        let Some(Shape::Ellipsoid {
            semi_axes, axes, ..
        }) = m
            .iter()
            .find(|m| m.role == Role::Stiffness)
            .map(|m| m.shape.clone())
        else {
            panic!("no ellipsoid in {m:?}");
        };
        for i in 0..3 {
            let kappa = (axes.column(i).transpose() * k * axes.column(i))[0];
            assert!(
                (semi_axes[i] - 0.08 * 100.0 / kappa).abs() < 1e-9,
                "{semi_axes:?} {kappa}"
            );
        }
        assert!((axes.determinant() - 1.0).abs() < 1e-9);
        assert!(
            !m.iter()
                .any(|m| m.role == Role::BelievedHead || m.role == Role::Barrier)
        );
    }
}
