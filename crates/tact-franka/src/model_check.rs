//! The robot's served model against the model tact controls with: the kinematic chain joint by joint
//! (the frame of each moving joint in the previous one's, through any fixed joints between, and its
//! axis) and the mass properties of each moving body. Names are not compared (Franka's URDF names its
//! links `link1`, tact's `fr3_link1`); the numbers are, within [`Tolerances`].
use tact_robot::nalgebra::{Isometry3, Matrix3, Vector3};
use tact_robot::{JointKind, LinkInertia, ModelOptions, RobotModel, urdf};

/// How far the served model may be from tact's before the run is refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// A joint frame's position \[m\].
    pub position: f64,
    /// A joint frame's orientation or axis \[rad\].
    pub angle: f64,
    /// A body's mass, relative.
    pub mass: f64,
    /// A body's centre of mass \[m\].
    pub com: f64,
    /// An entry of a body's inertia tensor, relative to its largest entry.
    pub inertia: f64,
}

impl Default for Tolerances {
    /// 0.1 mm, 1e-4 rad, 0.1 % of a mass, 0.1 mm of a centre of mass, 0.1 % of an inertia: wider than the
    /// 6 significant digits the published numbers are rounded to, far narrower than any real difference
    /// between two arms' descriptions (the Panda's and the FR3's links differ by 10 % and more).
    fn default() -> Self {
        Self {
            position: 1e-4,
            angle: 1e-4,
            mass: 1e-3,
            com: 1e-4,
            inertia: 1e-3,
        }
    }
}

/// One moving joint of a chain: its frame in the previous moving joint's frame (the root's for the
/// first), its axis there, and the mass properties of the body it moves (fixed children included).
#[derive(Debug, Clone)]
struct ChainJoint {
    name: String,
    body: String,
    in_previous: Isometry3<f64>,
    axis: Vector3<f64>,
    inertia: LinkInertia,
}

fn chain(model: &RobotModel) -> Vec<ChainJoint> {
    let links = model.links();
    // Each link's frame in the frame of the nearest moving ancestor joint (the root's if none), and
    // which joint that is.
    let mut in_joint = vec![Isometry3::identity(); links.len()];
    let mut owner: Vec<Option<usize>> = vec![None; links.len()];
    let mut joints: Vec<ChainJoint> = Vec::new();
    for (i, link) in links.iter().enumerate() {
        let Some(parent) = link.parent else { continue };
        let to_parent_owner = in_joint[parent] * link.joint_in_parent;
        match link.joint {
            JointKind::Revolute { axis } | JointKind::Prismatic { axis } => {
                joints.push(ChainJoint {
                    name: link.joint_name.clone(),
                    body: link.name.clone(),
                    in_previous: to_parent_owner,
                    axis: axis.into_inner(),
                    inertia: link.inertia,
                });
                owner[i] = Some(joints.len() - 1);
                in_joint[i] = Isometry3::identity();
            }
            JointKind::Fixed => {
                owner[i] = owner[parent];
                in_joint[i] = to_parent_owner;
                if let Some(j) = owner[i] {
                    let lumped = lump(&joints[j].inertia, &link.inertia, &to_parent_owner);
                    joints[j].inertia = lumped;
                }
            }
        }
    }
    joints
}

/// `body`'s mass properties with `child`'s (given in its own frame, placed at `child_in_body`) added.
fn lump(body: &LinkInertia, child: &LinkInertia, child_in_body: &Isometry3<f64>) -> LinkInertia {
    if child.mass == 0.0 {
        return *body;
    }
    let m = body.mass + child.mass;
    let child_com = child_in_body * tact_robot::nalgebra::Point3::from(child.com);
    let com = (body.com * body.mass + child_com.coords * child.mass) / m;
    let shift = |mass: f64, c: &Vector3<f64>| {
        let d = c - com;
        (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
    };
    let r = child_in_body.rotation.to_rotation_matrix();
    let child_rotated = r.matrix() * child.inertia_about_com * r.matrix().transpose();
    LinkInertia {
        mass: m,
        com,
        inertia_about_com: body.inertia_about_com
            + shift(body.mass, &body.com)
            + child_rotated
            + shift(child.mass, &child_com.coords),
    }
}

/// Reads the robot's served URDF (its mesh collisions left out: only the chain and the masses are
/// compared).
pub fn served_model(urdf_text: &str) -> Result<RobotModel, tact_robot::ModelError> {
    urdf::from_str(
        urdf_text,
        &ModelOptions {
            mesh_collision: tact_robot::MeshCollision::Ignore,
            ..ModelOptions::default()
        },
    )
}

/// Every difference between the served model and tact's beyond `tol`, each named (joint or body, the
/// quantity, both values); empty when they agree.
pub fn differences(served: &RobotModel, ours: &RobotModel, tol: &Tolerances) -> Vec<String> {
    let (a, b) = (chain(served), chain(ours));
    let mut out = Vec::new();
    if a.len() != b.len() {
        out.push(format!(
            "the robot serves {} moving joints, tact's model ({}) has {}",
            a.len(),
            ours.name(),
            b.len()
        ));
        return out;
    }
    for (k, (s, o)) in a.iter().zip(&b).enumerate() {
        let joint = format!("joint {} ({} / tact's {})", k + 1, s.name, o.name);
        let dp = (s.in_previous.translation.vector - o.in_previous.translation.vector).norm();
        if dp > tol.position {
            out.push(format!(
                "{joint}: its origin in the previous joint's frame is {:?} m on the robot, {:?} m in tact's \
                 model ({:.2} mm apart, at most {:.2} mm accepted)",
                s.in_previous.translation.vector.as_slice(),
                o.in_previous.translation.vector.as_slice(),
                dp * 1e3,
                tol.position * 1e3
            ));
        }
        let da = s.in_previous.rotation.angle_to(&o.in_previous.rotation);
        if da > tol.angle {
            out.push(format!(
                "{joint}: its frame is turned {da:.2e} rad from tact's model's (at most {:.0e} accepted)",
                tol.angle
            ));
        }
        let axis_angle = s.axis.angle(&o.axis);
        if axis_angle > tol.angle {
            out.push(format!(
                "{joint}: its axis is {:?} on the robot, {:?} in tact's model",
                s.axis.as_slice(),
                o.axis.as_slice()
            ));
        }
        let body = format!(
            "the body moved by joint {} ({} / tact's {})",
            k + 1,
            s.body,
            o.body
        );
        let (si, oi) = (&s.inertia, &o.inertia);
        if (si.mass - oi.mass).abs() > tol.mass * oi.mass.abs().max(1e-9) {
            out.push(format!(
                "{body}: its mass is {} kg on the robot, {} kg in tact's model",
                si.mass, oi.mass
            ));
        }
        let dc = (si.com - oi.com).norm();
        if dc > tol.com {
            out.push(format!(
                "{body}: its centre of mass is {:?} m on the robot, {:?} m in tact's model ({:.2} mm apart)",
                si.com.as_slice(),
                oi.com.as_slice(),
                dc * 1e3
            ));
        }
        let scale = oi.inertia_about_com.amax().max(1e-12);
        let di = (si.inertia_about_com - oi.inertia_about_com).amax();
        if di > tol.inertia * scale {
            out.push(format!(
                "{body}: its inertia tensor differs by {di:.3e} kg·m² in an entry ({:.2} % of its largest, \
                 at most {:.2} % accepted)",
                100.0 * di / scale,
                100.0 * tol.inertia
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use tact_robot::RobotDescription;

    #[test]
    fn a_model_agrees_with_itself_and_the_fr3_differs_from_the_panda() {
        let fr3 = RobotDescription::fr3().model().unwrap();
        let panda = RobotDescription::panda().model().unwrap();
        assert!(differences(&fr3, &fr3, &Tolerances::default()).is_empty());
        let d = differences(&panda, &fr3, &Tolerances::default());
        // The same joint frames; every one of the seven bodies differs in mass.
        assert!(d.iter().all(|m| !m.contains("origin")), "{d:#?}");
        assert_eq!(
            d.iter().filter(|m| m.contains("its mass")).count(),
            7,
            "{d:#?}"
        );
    }

    #[test]
    fn a_fixed_child_is_lumped_into_its_body() {
        let body = LinkInertia {
            mass: 1.0,
            com: Vector3::zeros(),
            inertia_about_com: Matrix3::identity() * 0.01,
        };
        let child = LinkInertia {
            mass: 1.0,
            com: Vector3::zeros(),
            inertia_about_com: Matrix3::zeros(),
        };
        let at = Isometry3::translation(0.2, 0.0, 0.0);
        let l = lump(&body, &child, &at);
        assert_eq!(l.mass, 2.0);
        assert!((l.com - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-15);
        // Two point-ish masses 0.1 m either side of the centre: 2·1·0.1² about y and z.
        assert!((l.inertia_about_com[(1, 1)] - (0.01 + 0.02)).abs() < 1e-15);
        assert!((l.inertia_about_com[(0, 0)] - 0.01).abs() < 1e-15);
    }
}
