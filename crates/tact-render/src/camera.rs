//! The camera: a fixed free camera per task that shows the interaction, named presets and the
//! `--camera` overrides.
use tact_skill::Task;

use crate::error::RenderError;

/// A MuJoCo free camera: it looks at `lookat` from `distance` away, from the direction given by
/// `azimuth` (about z, from +x) and `elevation` (negative: from above) in degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSpec {
    pub lookat: [f64; 3],
    pub distance: f64,
    pub azimuth: f64,
    pub elevation: f64,
}

/// The preset names of [`CameraSpec::preset`].
pub const PRESETS: [&str; 4] = ["task", "front", "side", "top"];

impl CameraSpec {
    /// The task's camera: from the user's side of the table, a little to the robot's right and above,
    /// so that the robot, the table, the tool's path and a head beside it are all in view.
    pub fn for_task(task: Task) -> Self {
        match task {
            // The tray goes from the robot's left to the table at its right: a wider view.
            Task::Tray => Self {
                lookat: [0.45, 0.0, 0.5],
                distance: 2.1,
                azimuth: 150.0,
                elevation: -22.0,
            },
            // The iron stays over the napkin: closer.
            Task::Ironing => Self {
                lookat: [0.55, 0.0, 0.4],
                distance: 1.7,
                azimuth: 145.0,
                elevation: -28.0,
            },
        }
    }

    /// A named view of `task`'s scene: `task` ([`CameraSpec::for_task`]), `front` (from the user's
    /// side, facing the robot), `side` (from the robot's left) or `top` (from above).
    pub fn preset(name: &str, task: Task) -> Result<Self, RenderError> {
        let base = Self::for_task(task);
        Ok(match name {
            "task" => base,
            "front" => Self {
                azimuth: 180.0,
                elevation: -15.0,
                ..base
            },
            "side" => Self {
                azimuth: 270.0,
                elevation: -15.0,
                ..base
            },
            "top" => Self {
                azimuth: 180.0,
                elevation: -89.0,
                distance: base.distance * 1.1,
                ..base
            },
            _ => {
                return Err(RenderError::Usage(format!(
                    "--camera: `{name}` is not a camera (expected one of {})",
                    PRESETS.join(", ")
                )));
            }
        })
    }

    /// As MuJoCo's free camera.
    pub fn mjv_camera(&self) -> mujoco_rs::prelude::MjvCamera {
        use mujoco_rs::prelude::{MjtCamera, MjvCamera};
        MjvCamera {
            type_: MjtCamera::mjCAMERA_FREE as i32,
            lookat: self.lookat,
            distance: self.distance,
            azimuth: self.azimuth,
            elevation: self.elevation,
            ..MjvCamera::default()
        }
    }

    /// The world point 1 m in front of the camera that projects to the image point (u, v), with u
    /// and v in [−1, 1] from the image's centre to its right and top edges, for a vertical field of
    /// view `fovy_deg` and an image `aspect` (width / height).
    pub fn point_in_image(&self, u: f64, v: f64, fovy_deg: f64, aspect: f64) -> [f64; 3] {
        let (pos, forward, up, right) = self.frame();
        let half_h = (0.5 * fovy_deg.to_radians()).tan();
        let half_w = half_h * aspect;
        [0, 1, 2].map(|i| pos[i] + forward[i] + v * half_h * up[i] + u * half_w * right[i])
    }

    /// MuJoCo's camera frame: the camera's position and its forward, up and right unit vectors (as
    /// `mjv_cameraFrame` computes them for a free camera).
    pub fn frame(&self) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.to_radians());
        let (ca, sa, ce, se) = (az.cos(), az.sin(), el.cos(), el.sin());
        let forward = [ce * ca, ce * sa, se];
        let up = [-se * ca, -se * sa, ce];
        let right = [
            forward[1] * up[2] - forward[2] * up[1],
            forward[2] * up[0] - forward[0] * up[2],
            forward[0] * up[1] - forward[1] * up[0],
        ];
        let pos = [0, 1, 2].map(|i| self.lookat[i] - self.distance * forward[i]);
        (pos, forward, up, right)
    }

    /// The pixel (column, row from the top) where the world point `p` appears in an image of
    /// `width` × `height` with the vertical field of view `fovy` (degrees); `None` behind the camera.
    pub fn project(&self, p: [f64; 3], width: usize, height: usize, fovy: f64) -> Option<[f64; 2]> {
        let (pos, forward, up, right) = self.frame();
        let v = [0, 1, 2].map(|i| p[i] - pos[i]);
        let dot = |a: [f64; 3]| a[0] * v[0] + a[1] * v[1] + a[2] * v[2];
        let (x, y, z) = (dot(right), dot(up), dot(forward));
        if z <= 0.0 {
            return None;
        }
        let focal = 0.5 * height as f64 / (0.5 * fovy.to_radians()).tan();
        Some([
            0.5 * width as f64 + focal * x / z,
            0.5 * height as f64 - focal * y / z,
        ])
    }
}
