//! The orientation term M_T of the task wrench: a PD toward the demonstrated orientation.
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The rotation vector e (world frame) that turns `current` into `target`: target = exp(e)·current.
pub fn orientation_error(
    current: &UnitQuaternion<f64>,
    target: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    let mut delta = target * current.inverse();
    // The short way round.
    if delta.w < 0.0 {
        delta = UnitQuaternion::new_unchecked(-delta.into_inner());
    }
    delta.scaled_axis()
}

/// M_T = K_o·e − D_o·ω, with ω the tool's angular velocity (world).
pub fn orientation_moment(
    current: &UnitQuaternion<f64>,
    target: &UnitQuaternion<f64>,
    angular_velocity: &Vector3<f64>,
    stiffness: f64,
    damping: f64,
) -> Vector3<f64> {
    stiffness * orientation_error(current, target) - damping * angular_velocity
}

/// A unit quaternion from the skill's `[w, x, y, z]`, or `None` if it is not finite and non-zero.
pub fn quaternion_wxyz(q: [f64; 4]) -> Option<UnitQuaternion<f64>> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    let norm = raw.norm();
    (norm.is_finite() && norm > 1e-9).then(|| UnitQuaternion::new_normalize(raw))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_is_the_rotation_vector_between_the_two() {
        let current = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let e = Vector3::new(0.05, -0.3, 0.2);
        let target = UnitQuaternion::from_scaled_axis(e) * current;
        assert!((orientation_error(&current, &target) - e).norm() < 1e-12);
        let m = orientation_moment(&current, &target, &Vector3::new(1.0, 0.0, 0.0), 10.0, 2.0);
        assert!((m - (10.0 * e - Vector3::new(2.0, 0.0, 0.0))).norm() < 1e-12);
        // A target given with the opposite sign is the same orientation.
        let flipped = UnitQuaternion::new_unchecked(-target.into_inner());
        assert!((orientation_error(&current, &flipped) - e).norm() < 1e-12);
        assert!(quaternion_wxyz([0.0; 4]).is_none());
        assert!(quaternion_wxyz([f64::NAN, 0.0, 0.0, 1.0]).is_none());
    }
}
