//! A load a link carries (a tray, an iron, a gripped part): its mass, centre of mass and inertia in the
//! link's frame. The model stays immutable: [`RobotModel::with_payload`] builds a new model whose link
//! carries the load, its rigid-body inertia the sum of the link's and the load's (the load is rigidly
//! fixed to the link, so the two are one rigid body to every algorithm).
//!
//! ```
//! use tact_robot::{Payload, RobotData, rnea, wam};
//! let bare = wam::model().unwrap();
//! let tool = bare.link_index(wam::TOOL_LINK).unwrap();
//! let loaded = bare.with_payload(tool, &Payload::point(0.3, [0.0, 0.0, 0.01])).unwrap();
//! assert!((loaded.moving_mass() - bare.moving_mass() - 0.3).abs() < 1e-12);
//! let g_bare = rnea::gravity_torques(&bare, &mut RobotData::new(&bare), &wam::HOME).clone();
//! let g_loaded = rnea::gravity_torques(&loaded, &mut RobotData::new(&loaded), &wam::HOME).clone();
//! assert!((g_loaded - g_bare).amax() > 0.1);
//! ```
use nalgebra::{Matrix3, Vector3};

use crate::error::{ModelError, ModelErrorKind};
use crate::model::{LinkInertia, RobotModel};

/// A load rigidly fixed to a link, in that link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Payload {
    /// Mass m \[kg\] (≥ 0; 0: no load).
    pub mass: f64,
    /// Centre of mass c in the link's frame \[m\].
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, axes parallel to the link's frame [kg·m²] (zero: a point
    /// mass).
    pub inertia_about_com: Matrix3<f64>,
}

/// The largest payload mass [`Payload::validate`] accepts \[kg\]: more than any arm tact drives lifts.
pub const MAX_PAYLOAD_MASS: f64 = 100.0;

/// The farthest centre of mass from the link's origin [`Payload::validate`] accepts \[m\].
pub const MAX_PAYLOAD_OFFSET: f64 = 2.0;

impl Default for Payload {
    fn default() -> Self {
        Self::none()
    }
}

impl Payload {
    /// No load.
    pub fn none() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_about_com: Matrix3::zeros(),
        }
    }

    /// A point mass of `mass` kg at `com` (link frame, m).
    pub fn point(mass: f64, com: [f64; 3]) -> Self {
        Self {
            mass,
            com: Vector3::from(com),
            inertia_about_com: Matrix3::zeros(),
        }
    }

    /// A body of `mass` kg at `com` with the principal moments `inertia` [kg·m²] along the link's axes.
    pub fn with_principal_inertia(mass: f64, com: [f64; 3], inertia: [f64; 3]) -> Self {
        Self {
            mass,
            com: Vector3::from(com),
            inertia_about_com: Matrix3::from_diagonal(&Vector3::from(inertia)),
        }
    }

    /// Whether it carries nothing (zero mass and inertia).
    pub fn is_none(&self) -> bool {
        self.mass == 0.0 && self.inertia_about_com == Matrix3::zeros()
    }

    /// Checks it: a finite mass in [0, [`MAX_PAYLOAD_MASS`]] kg, a finite centre of mass within
    /// [`MAX_PAYLOAD_OFFSET`] m of the link's origin, and a finite, symmetric, positive semi-definite
    /// inertia that satisfies the triangle inequalities of a rigid body (each principal moment at most the
    /// sum of the other two). The error says which and why.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.mass.is_finite() && (0.0..=MAX_PAYLOAD_MASS).contains(&self.mass)) {
            return Err(format!(
                "payload mass {} kg: expected a finite mass in [0, {MAX_PAYLOAD_MASS}] kg",
                self.mass
            ));
        }
        if !(self.com.iter().all(|c| c.is_finite()) && self.com.norm() <= MAX_PAYLOAD_OFFSET) {
            return Err(format!(
                "payload centre of mass ({}, {}, {}) m: expected finite coordinates within \
                 {MAX_PAYLOAD_OFFSET} m of the link's origin",
                self.com.x, self.com.y, self.com.z
            ));
        }
        let i = &self.inertia_about_com;
        let scale = i.amax().max(1e-12);
        if !i.iter().all(|v| v.is_finite()) || (i - i.transpose()).amax() > 1e-12 * scale {
            return Err("payload inertia: expected a finite symmetric matrix".into());
        }
        let moments = i.symmetric_eigenvalues();
        let tolerance = 1e-12 * scale;
        let (a, b, c) = (moments[0], moments[1], moments[2]);
        if moments.iter().any(|&m| m < -tolerance)
            || a > b + c + tolerance
            || b > a + c + tolerance
            || c > a + b + tolerance
        {
            return Err(format!(
                "payload inertia with principal moments ({a:.3e}, {b:.3e}, {c:.3e}) kg·m²: expected \
                 non-negative moments, each at most the sum of the other two (a rigid body)"
            ));
        }
        Ok(())
    }

    /// The rigid body of `link` and this load together: masses add, the centre of mass is their
    /// mass-weighted mean, and the inertia about it is each body's inertia moved there by the parallel-axis
    /// theorem, I = Σ_k I_k + m_k (|d_k|² 𝟙 − d_k d_kᵀ), d_k = c_k − c.
    pub fn combined_with(&self, link: &LinkInertia) -> LinkInertia {
        let mass = link.mass + self.mass;
        if mass <= 0.0 {
            return LinkInertia {
                mass: 0.0,
                com: link.com,
                inertia_about_com: link.inertia_about_com + self.inertia_about_com,
            };
        }
        let com = (link.mass * link.com + self.mass * self.com) / mass;
        let shifted = |m: f64, c: &Vector3<f64>| {
            let d = c - com;
            m * (Matrix3::identity() * d.norm_squared() - d * d.transpose())
        };
        LinkInertia {
            mass,
            com,
            inertia_about_com: link.inertia_about_com
                + shifted(link.mass, &link.com)
                + self.inertia_about_com
                + shifted(self.mass, &self.com),
        }
    }
}

impl RobotModel {
    /// This model with `payload` rigidly fixed to link `link` (its frame): a new model, this one
    /// unchanged. Refuses a link the model does not have, the root (it does not move), and a payload
    /// [`Payload::validate`] refuses.
    pub fn with_payload(&self, link: usize, payload: &Payload) -> Result<RobotModel, ModelError> {
        let error = |detail: String| ModelError {
            file: None,
            element: format!("payload of link {link} of '{}'", self.name),
            line: None,
            kind: ModelErrorKind::BadOption { detail },
        };
        if link == 0 || link >= self.links.len() {
            return Err(error(format!(
                "the link index {link} is not a moving link (1..{} for this model)",
                self.links.len()
            )));
        }
        payload.validate().map_err(error)?;
        let mut model = self.clone();
        let inertia = &mut model.links[link].inertia;
        *inertia = payload.combined_with(inertia);
        Ok(model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{RobotData, crba, rnea, wam};

    /// A point mass on the tool adds m·J_cᵀJ_c to the mass matrix and −m·J_cᵀg to the gravity torques
    /// (J_c the linear Jacobian of the point): the closed form of a point mass.
    #[test]
    fn a_point_mass_adds_its_closed_form() {
        let bare = wam::model().unwrap();
        let tool = bare.link_index(wam::TOOL_LINK).unwrap();
        let (m, c) = (0.7, [0.02, -0.03, 0.05]);
        let loaded = bare.with_payload(tool, &Payload::point(m, c)).unwrap();
        let q = [0.3, 0.8, -0.5, 1.57, 0.4, -0.7, 0.2];
        let mut db = RobotData::new(&bare);
        let mut dl = RobotData::new(&loaded);
        let mb = crba::mass_matrix(&bare, &mut db, &q).clone();
        let ml = crba::mass_matrix(&loaded, &mut dl, &q).clone();
        let gb = rnea::gravity_torques(&bare, &mut db, &q).clone();
        let gl = rnea::gravity_torques(&loaded, &mut dl, &q).clone();
        crate::kinematics::forward_kinematics(&bare, &mut db, &q);
        let mut jac = nalgebra::DMatrix::zeros(6, 7);
        crate::jacobian::jacobian_at_point(&bare, &db, tool, &nalgebra::Point3::from(c), &mut jac);
        let jc = jac.rows(0, 3).into_owned();
        let expected_m = &mb + m * jc.transpose() * &jc;
        let expected_g = &gb - m * jc.transpose() * bare.gravity();
        assert!((ml - expected_m).amax() < 1e-12);
        assert!((gl - expected_g).amax() < 1e-12);
    }

    #[test]
    fn combining_keeps_the_total_and_nothing_changes_without_a_load() {
        let link = LinkInertia {
            mass: 2.0,
            com: Vector3::new(0.1, 0.0, 0.0),
            inertia_about_com: Matrix3::from_diagonal(&Vector3::new(0.01, 0.02, 0.02)),
        };
        assert_eq!(Payload::none().combined_with(&link), link);
        // Two equal point masses 0.2 m apart: the centre in the middle, 2·m·0.1² about y and z.
        let point = LinkInertia {
            mass: 1.0,
            com: Vector3::new(-0.1, 0.0, 0.0),
            inertia_about_com: Matrix3::zeros(),
        };
        let both = Payload::point(1.0, [0.1, 0.0, 0.0]).combined_with(&point);
        assert_eq!(both.mass, 2.0);
        assert!(both.com.norm() < 1e-15);
        let expected = Matrix3::from_diagonal(&Vector3::new(0.0, 0.02, 0.02));
        assert!((both.inertia_about_com - expected).amax() < 1e-15);
    }

    #[test]
    fn a_bad_payload_is_refused_naming_what() {
        let bare = wam::model().unwrap();
        let tool = bare.link_index(wam::TOOL_LINK).unwrap();
        let e = bare
            .with_payload(tool, &Payload::point(-1.0, [0.0; 3]))
            .unwrap_err();
        assert!(e.to_string().contains("payload mass -1 kg"), "{e}");
        let e = bare
            .with_payload(tool, &Payload::point(1.0, [f64::NAN, 0.0, 0.0]))
            .unwrap_err();
        assert!(e.to_string().contains("centre of mass"), "{e}");
        let e = bare
            .with_payload(
                tool,
                &Payload::with_principal_inertia(1.0, [0.0; 3], [1.0, 0.1, 0.1]),
            )
            .unwrap_err();
        assert!(e.to_string().contains("each at most the sum"), "{e}");
        let e = bare
            .with_payload(0, &Payload::point(1.0, [0.0; 3]))
            .unwrap_err();
        assert!(e.to_string().contains("not a moving link"), "{e}");
        assert!(bare.with_payload(99, &Payload::none()).is_err());
    }
}
