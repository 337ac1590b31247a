//! The payload on a link, estimated from the joint torques that hold the arm still: the torques
//! measured (or commanded) at rest, less the bare arm's g(q), are the load's gravity torques, and those
//! are linear in θ = (m, m·c) (mass and first moment in the link's frame):
//!
//! τ_load(q) = m · J_v(q)ᵀ u − J_ω(q)ᵀ \[u\]× R(q) (m·c),  u = −gravity,
//!
//! with J_v the linear Jacobian of the link's origin, J_ω its angular Jacobian and R its orientation in
//! the world. Each posture adds n rows Y(q) θ = r to a least-squares problem whose normal equations are
//! kept (4 × 4), so a sample costs one forward-kinematics pass, one Jacobian and no allocation. The mass
//! is seen from any posture whose link origin moves under gravity; the centre of mass needs the link in
//! several orientations: [`PayloadEstimator::estimate`] says so (`None`) until the samples determine
//! all four parameters.
use nalgebra::{DMatrix, Matrix3, Matrix4, Point3, Vector3, Vector4};

use crate::data::RobotData;
use crate::jacobian::jacobian_at_point;
use crate::model::RobotModel;
use crate::payload::Payload;
use crate::rnea::gravity_torques;

/// The smallest eigenvalue of the normal equations, relative to the largest, that still determines
/// θ: below it a direction of θ (typically m·c along gravity in one orientation) is not seen.
pub const MIN_CONDITIONING: f64 = 1e-8;

/// A refused sample: it is not added.
#[derive(Debug, Clone, PartialEq)]
pub enum SampleError {
    /// `what` has `got` values, the model has `expected` joints.
    Length {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// `what` holds a NaN or an infinity.
    NotFinite { what: &'static str },
}

impl std::fmt::Display for SampleError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Length {
                what,
                got,
                expected,
            } => write!(
                f,
                "{what}: {got} values, expected one per joint ({expected})"
            ),
            Self::NotFinite { what } => write!(f, "{what}: not every value is finite"),
        }
    }
}

impl std::error::Error for SampleError {}

/// Least squares of a link's payload from holding torques, sample by sample (see the module docs).
#[derive(Debug, Clone)]
pub struct PayloadEstimator {
    link: usize,
    normal: Matrix4<f64>,
    rhs: Vector4<f64>,
    samples: usize,
    data: RobotData,
    jacobian: DMatrix<f64>,
    regressor: DMatrix<f64>,
}

impl PayloadEstimator {
    /// An estimator of the load on link `link` of `model` (the bare arm, whose g(q) is subtracted).
    /// `None` for the root or a link the model does not have.
    pub fn new(model: &RobotModel, link: usize) -> Option<Self> {
        if link == 0 || link >= model.link_count() {
            return None;
        }
        let n = model.dof_count();
        Some(Self {
            link,
            normal: Matrix4::zeros(),
            rhs: Vector4::zeros(),
            samples: 0,
            data: RobotData::new(model),
            jacobian: DMatrix::zeros(6, n),
            regressor: DMatrix::zeros(n, 4),
        })
    }

    /// Adds the posture `q` held by `holding_torques` (at rest: what the joints apply against gravity,
    /// the bare arm's and the load's). A sample of the wrong length or with a non-finite value is
    /// refused and the estimate unchanged.
    pub fn add(
        &mut self,
        model: &RobotModel,
        q: &[f64],
        holding_torques: &[f64],
    ) -> Result<(), SampleError> {
        let n = model.dof_count();
        for (what, v) in [("q", q), ("holding torques", holding_torques)] {
            if v.len() != n {
                return Err(SampleError::Length {
                    what,
                    got: v.len(),
                    expected: n,
                });
            }
            if !v.iter().all(|x| x.is_finite()) {
                return Err(SampleError::NotFinite { what });
            }
        }
        gravity_torques(model, &mut self.data, q);
        jacobian_at_point(
            model,
            &self.data,
            self.link,
            &Point3::origin(),
            &mut self.jacobian,
        );
        let up = -model.gravity();
        let rotation: Matrix3<f64> = *self
            .data
            .link_in_world(self.link)
            .rotation
            .to_rotation_matrix()
            .matrix();
        // Column 0: J_vᵀ u; columns 1-3: −J_ωᵀ (u × R e_a), the moment of m·c's axis a.
        let moment_axes: [Vector3<f64>; 3] = [0, 1, 2].map(|a| -up.cross(&rotation.column(a)));
        for j in 0..n {
            self.regressor[(j, 0)] = (0..3).map(|k| self.jacobian[(k, j)] * up[k]).sum();
            for (a, axis) in moment_axes.iter().enumerate() {
                self.regressor[(j, 1 + a)] =
                    (0..3).map(|k| self.jacobian[(3 + k, j)] * axis[k]).sum();
            }
        }
        let bare = self.data.gravity_torques();
        for r in 0..4 {
            for c in 0..4 {
                self.normal[(r, c)] += (0..n)
                    .map(|j| self.regressor[(j, r)] * self.regressor[(j, c)])
                    .sum::<f64>();
            }
            self.rhs[r] += (0..n)
                .map(|j| self.regressor[(j, r)] * (holding_torques[j] - bare[j]))
                .sum::<f64>();
        }
        self.samples += 1;
        Ok(())
    }

    /// The samples added since the last [`PayloadEstimator::reset`].
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The least-squares payload (a point mass: no inertia about its centre), or `None` while the
    /// samples do not determine (m, m·c) (see [`MIN_CONDITIONING`]) or the mass found is not positive.
    pub fn estimate(&self) -> Option<Payload> {
        let eigen = self.normal.symmetric_eigen();
        let (min, max) = eigen
            .eigenvalues
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        if !(max > 0.0 && min > MIN_CONDITIONING * max) {
            return None;
        }
        let theta = self.normal.cholesky()?.solve(&self.rhs);
        let mass = theta[0];
        if !(mass > 0.0 && mass.is_finite()) {
            return None;
        }
        Some(Payload {
            mass,
            com: Vector3::new(theta[1], theta[2], theta[3]) / mass,
            inertia_about_com: Matrix3::zeros(),
        })
    }

    /// Forgets every sample.
    pub fn reset(&mut self) {
        self.normal.fill(0.0);
        self.rhs.fill(0.0);
        self.samples = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wam;

    /// Uniform draws in [0, 1) from a fixed seed (a deterministic LCG: no test dependency on rand).
    fn uniform(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn postures(model: &RobotModel, count: usize) -> Vec<Vec<f64>> {
        // A fixed, well-spread set inside the limits.
        let mut next = uniform(0x2545_f491_4f6c_dd1d);
        let limits = model.limits();
        (0..count)
            .map(|_| {
                limits
                    .iter()
                    .map(|l| {
                        let (lo, hi) = (l.position_lower.max(-3.0), l.position_upper.min(3.0));
                        lo + (hi - lo) * (0.1 + 0.8 * next())
                    })
                    .collect()
            })
            .collect()
    }

    /// Torques from the model with the load attached (whose g(q) equals MuJoCo's with the object
    /// attached, tests/payload.rs): the estimate recovers the load it was made with.
    #[test]
    fn recovers_the_payload_the_holding_torques_were_made_with() {
        let bare = wam::model().unwrap();
        let link = bare.link_count() - 1;
        let truth = Payload {
            mass: 0.3,
            com: Vector3::new(0.02, -0.01, 0.06),
            inertia_about_com: Matrix3::zeros(),
        };
        let loaded = bare.with_payload(link, &truth).unwrap();
        let mut data = RobotData::new(&loaded);
        let mut estimator = PayloadEstimator::new(&bare, link).unwrap();
        assert_eq!(estimator.estimate(), None, "no sample yet");
        for q in postures(&bare, 40) {
            let tau = gravity_torques(&loaded, &mut data, &q).clone();
            estimator.add(&bare, &q, tau.as_slice()).unwrap();
        }
        let p = estimator
            .estimate()
            .expect("40 postures determine the load");
        assert!((p.mass - truth.mass).abs() < 1e-10, "{p:?}");
        assert!((p.com - truth.com).norm() < 1e-9, "{p:?}");
    }

    /// With torque noise like a joint sensor's (±0.05 N·m uniform), 200 postures give the mass within 2 %
    /// and the centre of mass within 1 cm.
    #[test]
    fn noisy_torques_give_the_mass_within_two_percent() {
        let bare = wam::model().unwrap();
        let link = bare.link_count() - 1;
        let truth = Payload {
            mass: 0.6,
            com: Vector3::new(0.0, 0.0, 0.08),
            inertia_about_com: Matrix3::zeros(),
        };
        let loaded = bare.with_payload(link, &truth).unwrap();
        let mut data = RobotData::new(&loaded);
        let mut estimator = PayloadEstimator::new(&bare, link).unwrap();
        let mut noise = uniform(7);
        for q in postures(&bare, 200) {
            let mut tau = gravity_torques(&loaded, &mut data, &q).clone();
            for t in tau.iter_mut() {
                *t += 0.1 * (noise() - 0.5);
            }
            estimator.add(&bare, &q, tau.as_slice()).unwrap();
        }
        let p = estimator.estimate().unwrap();
        println!(
            "noisy: mass {:.4} kg (true {}), centre of mass off by {:.2e} m",
            p.mass,
            truth.mass,
            (p.com - truth.com).norm()
        );
        assert!((p.mass - truth.mass).abs() < 0.02 * truth.mass, "{p:?}");
        assert!((p.com - truth.com).norm() < 0.01, "{p:?}");
    }

    /// One posture sees the mass but not the centre of mass along gravity: no estimate, rather than a
    /// guess; bad samples are refused and change nothing.
    #[test]
    fn one_posture_or_bad_samples_give_no_estimate() {
        let bare = wam::model().unwrap();
        let link = bare.link_count() - 1;
        let q = postures(&bare, 1).remove(0);
        let mut data = RobotData::new(&bare);
        let tau = gravity_torques(&bare, &mut data, &q).clone();
        let mut estimator = PayloadEstimator::new(&bare, link).unwrap();
        estimator.add(&bare, &q, tau.as_slice()).unwrap();
        assert_eq!(estimator.estimate(), None);
        let before = estimator.clone().normal;
        assert!(matches!(
            estimator.add(&bare, &q[..3], tau.as_slice()),
            Err(SampleError::Length { what: "q", .. })
        ));
        let mut nan = tau.clone();
        nan[2] = f64::NAN;
        assert!(matches!(
            estimator.add(&bare, &q, nan.as_slice()),
            Err(SampleError::NotFinite { .. })
        ));
        assert_eq!(estimator.normal, before);
        assert_eq!(estimator.samples(), 1);
        assert!(PayloadEstimator::new(&bare, 0).is_none());
        assert!(PayloadEstimator::new(&bare, bare.link_count()).is_none());
    }
}
