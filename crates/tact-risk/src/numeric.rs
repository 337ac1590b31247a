//! Small numerical helpers shared by the modules (not public).

use nalgebra::{UnitQuaternion, Vector3};

/// Whether every component is finite.
pub(crate) fn is_finite_vector(v: &Vector3<f64>) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// Whether every quaternion coefficient is finite.
pub(crate) fn is_finite_quaternion(q: &UnitQuaternion<f64>) -> bool {
    q.coords.iter().all(|c| c.is_finite())
}

/// Unit vector and norm of `v`, or `None` when `v` is zero or not finite.
///
/// The vector is scaled by its largest component before the norm is taken, so that neither tiny
/// (subnormal) nor huge components underflow or overflow in the squares: the unit vector is always
/// finite and of norm 1 to rounding. The returned norm can be `+inf` only when `|v|` exceeds
/// `f64::MAX`.
pub(crate) fn unit_and_norm(v: &Vector3<f64>) -> Option<(Vector3<f64>, f64)> {
    if !is_finite_vector(v) {
        return None;
    }
    let scale = v.amax();
    if scale <= 0.0 {
        return None;
    }
    let scaled = v / scale;
    let norm = scaled.norm(); // in [1, sqrt(3)]
    Some((scaled / norm, scale * norm))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_and_norm_handles_extreme_magnitudes() {
        let (u, n) = unit_and_norm(&Vector3::new(3.0, 4.0, 0.0)).unwrap();
        assert!((n - 5.0).abs() < 1e-15);
        assert!((u - Vector3::new(0.6, 0.8, 0.0)).norm() < 1e-15);

        let tiny = Vector3::new(1e-310, 0.0, 0.0);
        let (u, n) = unit_and_norm(&tiny).unwrap();
        assert_eq!(u, Vector3::x());
        assert!((n - 1e-310).abs() < 1e-320);

        let huge = Vector3::new(1e300, -1e300, 0.0);
        let (u, n) = unit_and_norm(&huge).unwrap();
        assert!((u.norm() - 1.0).abs() < 1e-15);
        assert!((n / 1e300 - 2f64.sqrt()).abs() < 1e-15);

        assert!(unit_and_norm(&Vector3::zeros()).is_none());
        assert!(unit_and_norm(&Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
        assert!(unit_and_norm(&Vector3::new(f64::INFINITY, 0.0, 1.0)).is_none());
    }
}
