//! The user's head pose (x_U, R_U) and gaze direction u = R_U e_1.

use nalgebra::{Rotation3, UnitQuaternion, Vector3};

/// Pose of the user's head in the world frame: position x_U and orientation R_U.
///
/// The head frame's x axis is the gaze: u = R_U e_1 (the paper approximates the gaze direction by the
/// head direction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadPose {
    /// x_U: head position in the world frame, in m.
    pub position: Vector3<f64>,
    /// R_U: head orientation (head frame to world frame).
    pub orientation: UnitQuaternion<f64>,
}

impl HeadPose {
    /// A head pose from position and orientation.
    pub fn new(position: Vector3<f64>, orientation: UnitQuaternion<f64>) -> Self {
        Self {
            position,
            orientation,
        }
    }

    /// A head pose from a position and a rotation matrix (the direction-cosine matrix a motion-capture
    /// system delivers).
    pub fn from_rotation(position: Vector3<f64>, rotation: &Rotation3<f64>) -> Self {
        Self::new(position, UnitQuaternion::from_rotation_matrix(rotation))
    }

    /// A head at `position` whose gaze u points along `gaze` (which need not be normalised), with the
    /// head's roll chosen by the shortest rotation from e_1. A zero or non-finite `gaze` gives the
    /// identity orientation (u = e_1).
    pub fn looking_along(position: Vector3<f64>, gaze: &Vector3<f64>) -> Self {
        let orientation = UnitQuaternion::rotation_between(&Vector3::x(), gaze)
            .or_else(|| {
                // `gaze` is opposite to e_1 (or degenerate): half a turn about z if it is finite and
                // non-zero, identity otherwise.
                let finite = gaze.iter().all(|c| c.is_finite()) && gaze.amax() > 0.0;
                finite.then(|| {
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
                })
            })
            .unwrap_or_else(UnitQuaternion::identity);
        Self::new(position, orientation)
    }

    /// u = R_U e_1: the gaze direction in the world frame (unit for a normalised orientation).
    pub fn gaze(&self) -> Vector3<f64> {
        self.orientation * Vector3::x()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaze_is_first_column_of_rotation() {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let head = HeadPose::from_rotation(Vector3::zeros(), &r);
        let first_column = r.matrix().column(0).into_owned();
        assert!((head.gaze() - first_column).norm() < 1e-14);
    }

    #[test]
    fn looking_along_points_the_gaze() {
        for g in [
            Vector3::new(0.0, 2.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(1.0, 1.0, 1.0),
        ] {
            let head = HeadPose::looking_along(Vector3::zeros(), &g);
            assert!((head.gaze() - g.normalize()).norm() < 1e-12, "{g:?}");
        }
        let degenerate = HeadPose::looking_along(Vector3::zeros(), &Vector3::zeros());
        assert_eq!(degenerate.gaze(), Vector3::x());
    }
}
