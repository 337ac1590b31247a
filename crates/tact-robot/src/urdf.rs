//! Reading a [`RobotModel`] from URDF with urdf-rs, and refusing what the model cannot represent.
//!
//! Conventions, as in the URDF specification: a joint's frame is its child link's frame, placed by
//! `<origin>` in the parent link's frame; `rpy` are fixed-axis roll, pitch, yaw (R = Rz·Ry·Rx); the
//! inertia tensor of `<inertial>` is about the centre of mass in the frame that the inertial `<origin>`
//! rotates to. A `continuous` joint is a revolute joint without position limits. A `velocity` or
//! `effort` limit of 0 means "not given" and becomes +∞.
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::collision::{CollisionShape, ShapeGeometry};
use crate::error::{ModelError, ModelErrorKind};
use crate::model::{DofLimits, JointKind, Link, LinkInertia, RobotModel};

/// What to do with `<collision>` meshes, which the distance queries cannot use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MeshCollision {
    /// Refuse the model (the default: dropping geometry silently would under-report distances).
    #[default]
    Error,
    /// Leave mesh collisions out of the collision model.
    Ignore,
}

/// Options applied while the model is built.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOptions {
    /// Rotor inertia reflected to each dof [kg·m²], added to the diagonal of the mass matrix. URDF has no
    /// field for it. `None` means zero.
    pub armature: Option<Vec<f64>>,
    /// Gravity in the root frame [m/s²]. Default (0, 0, −9.81).
    pub gravity: Vector3<f64>,
    /// Treatment of mesh collision geometry.
    pub mesh_collision: MeshCollision,
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            armature: None,
            gravity: Vector3::new(0.0, 0.0, -9.81),
            mesh_collision: MeshCollision::Error,
        }
    }
}

/// Reads a model from a URDF file.
pub fn from_file(path: impl AsRef<Path>, options: &ModelOptions) -> Result<RobotModel, ModelError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| ModelError {
        file: Some(path.to_path_buf()),
        element: "file".into(),
        line: None,
        kind: ModelErrorKind::Io(e.to_string()),
    })?;
    build(&text, Some(path.to_path_buf()), options)
}

/// Reads a model from URDF text.
pub fn from_str(text: &str, options: &ModelOptions) -> Result<RobotModel, ModelError> {
    build(text, None, options)
}

struct Ctx<'a> {
    text: &'a str,
    file: Option<PathBuf>,
}

impl Ctx<'_> {
    fn err(&self, tag: &str, name: &str, kind: ModelErrorKind) -> ModelError {
        ModelError {
            file: self.file.clone(),
            element: if name.is_empty() {
                tag.to_string()
            } else {
                format!("{tag} '{name}'")
            },
            line: find_line(self.text, tag, name),
            kind,
        }
    }
}

/// The 1-based line of `<tag ... name="name"`, if it can be found.
fn find_line(text: &str, tag: &str, name: &str) -> Option<usize> {
    let open = format!("<{tag}");
    let named = [format!("name=\"{name}\""), format!("name='{name}'")];
    let mut in_tag = false;
    for (i, line) in text.lines().enumerate() {
        if line.contains(&open) {
            in_tag = true;
        }
        if in_tag && named.iter().any(|n| line.contains(n.as_str())) {
            return Some(i + 1);
        }
        if line.contains('>') {
            in_tag = false;
        }
    }
    None
}

fn build(
    text: &str,
    file: Option<PathBuf>,
    options: &ModelOptions,
) -> Result<RobotModel, ModelError> {
    let ctx = Ctx { text, file };
    let robot = urdf_rs::read_from_string(text)
        .map_err(|e| ctx.err("robot", "", ModelErrorKind::Parse(e.to_string())))?;
    let order = topological_order(&ctx, &robot)?;
    let mut links = Vec::with_capacity(order.len());
    let mut index_of: HashMap<&str, usize> = HashMap::new();
    let mut dof_link = Vec::new();
    let mut limits = Vec::new();
    let mut shapes = Vec::new();
    for (link_idx, (urdf_link, joint)) in order.iter().enumerate() {
        index_of.insert(urdf_link.name.as_str(), link_idx);
        let inertia = link_inertia(&ctx, urdf_link)?;
        collision_shapes(
            &ctx,
            urdf_link,
            link_idx,
            options.mesh_collision,
            &mut shapes,
        )?;
        let Some(joint) = joint else {
            links.push(Link {
                name: urdf_link.name.clone(),
                parent: None,
                joint_name: String::new(),
                joint_in_parent: Isometry3::identity(),
                joint: JointKind::Fixed,
                dof: None,
                inertia,
            });
            continue;
        };
        let (kind, limit) = joint_kind(&ctx, joint)?;
        let dof = limit.map(|l| {
            dof_link.push(link_idx);
            limits.push(l);
            limits.len() - 1
        });
        links.push(Link {
            name: urdf_link.name.clone(),
            parent: Some(index_of[joint.parent.link.as_str()]),
            joint_name: joint.name.clone(),
            joint_in_parent: pose(&ctx, "joint", &joint.name, &joint.origin, "origin")?,
            joint: kind,
            dof,
            inertia,
        });
    }
    let armature = match &options.armature {
        None => vec![0.0; dof_link.len()],
        Some(a) if a.len() == dof_link.len() && a.iter().all(|v| v.is_finite() && *v >= 0.0) => {
            a.clone()
        }
        Some(a) => {
            return Err(ctx.err(
                "robot",
                &robot.name,
                ModelErrorKind::BadOption {
                    detail: format!(
                        "armature has {} entries, expected {} finite non-negative values",
                        a.len(),
                        dof_link.len()
                    ),
                },
            ));
        }
    };
    if !options.gravity.iter().all(|g| g.is_finite()) {
        return Err(ctx.err(
            "robot",
            &robot.name,
            ModelErrorKind::NotFinite {
                field: "gravity".into(),
            },
        ));
    }
    Ok(RobotModel {
        name: robot.name.clone(),
        links,
        dof_link,
        limits,
        armature,
        gravity: options.gravity,
        shapes,
    })
}

type Ordered<'a> = Vec<(&'a urdf_rs::Link, Option<&'a urdf_rs::Joint>)>;

/// Links from the root outwards, each with the joint that carries it.
fn topological_order<'a>(ctx: &Ctx, robot: &'a urdf_rs::Robot) -> Result<Ordered<'a>, ModelError> {
    let by_name: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        for link in [&j.parent.link, &j.child.link] {
            if !by_name.contains_key(link.as_str()) {
                return Err(ctx.err(
                    "joint",
                    &j.name,
                    ModelErrorKind::MissingLink { link: link.clone() },
                ));
            }
        }
        if let Some(other) = parent_joint.insert(j.child.link.as_str(), j) {
            return Err(ctx.err(
                "joint",
                &j.name,
                ModelErrorKind::KinematicLoop {
                    detail: format!(
                        "link '{}' is the child of both joint '{}' and joint '{}'",
                        j.child.link, other.name, j.name
                    ),
                },
            ));
        }
    }
    let roots: Vec<&urdf_rs::Link> = robot
        .links
        .iter()
        .filter(|l| !parent_joint.contains_key(l.name.as_str()))
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        [] if !robot.links.is_empty() => {
            let j = &robot.joints[0];
            return Err(ctx.err(
                "joint",
                &j.name,
                ModelErrorKind::KinematicLoop {
                    detail: "every link has a parent, so the joints form a cycle".into(),
                },
            ));
        }
        [] => {
            return Err(ctx.err(
                "robot",
                &robot.name,
                ModelErrorKind::Root {
                    detail: "the robot has no link".into(),
                },
            ));
        }
        many => {
            let names: Vec<&str> = many.iter().map(|l| l.name.as_str()).collect();
            return Err(ctx.err(
                "link",
                &many[1].name,
                ModelErrorKind::Root {
                    detail: format!(
                        "more than one root link ({}): a model has exactly one",
                        names.join(", ")
                    ),
                },
            ));
        }
    };
    let mut order: Ordered = vec![(root, None)];
    let mut next = 0;
    while next < order.len() {
        let name = order[next].0.name.as_str();
        for j in robot.joints.iter().filter(|j| j.parent.link == name) {
            order.push((by_name[j.child.link.as_str()], Some(j)));
        }
        next += 1;
    }
    if order.len() != robot.links.len() {
        let lost = robot
            .links
            .iter()
            .find(|l| !order.iter().any(|(o, _)| o.name == l.name));
        let name = lost.map(|l| l.name.as_str()).unwrap_or("");
        return Err(ctx.err(
            "link",
            name,
            ModelErrorKind::KinematicLoop {
                detail: "this link is on a cycle of joints, unreachable from the root".into(),
            },
        ));
    }
    Ok(order)
}

/// The largest magnitude of a length \[m\], mass \[kg\] or inertia \[kg·m²\] in a model: no robot comes
/// near it, and the dynamics (products of up to three of these over the links) cannot overflow below it,
/// while a finite 1e308 does at once.
pub const LARGEST: f64 = 1e9;

fn bounded(ctx: &Ctx, tag: &str, name: &str, v: f64, field: &str) -> Result<(), ModelError> {
    if v.abs() > LARGEST {
        return Err(ctx.err(
            tag,
            name,
            ModelErrorKind::TooLarge {
                field: field.into(),
                value: v,
            },
        ));
    }
    Ok(())
}

fn finite3(
    ctx: &Ctx,
    tag: &str,
    name: &str,
    v: &[f64; 3],
    field: &str,
) -> Result<Vector3<f64>, ModelError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::new(v[0], v[1], v[2]))
    } else {
        Err(ctx.err(
            tag,
            name,
            ModelErrorKind::NotFinite {
                field: field.into(),
            },
        ))
    }
}

fn pose(
    ctx: &Ctx,
    tag: &str,
    name: &str,
    p: &urdf_rs::Pose,
    field: &str,
) -> Result<Isometry3<f64>, ModelError> {
    let xyz = finite3(ctx, tag, name, &p.xyz.0, &format!("{field} xyz"))?;
    for v in xyz.iter() {
        bounded(ctx, tag, name, *v, &format!("{field} xyz"))?;
    }
    let rpy = finite3(ctx, tag, name, &p.rpy.0, &format!("{field} rpy"))?;
    Ok(Isometry3::from_parts(
        Translation3::from(xyz),
        UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
    ))
}

fn joint_kind(ctx: &Ctx, j: &urdf_rs::Joint) -> Result<(JointKind, Option<DofLimits>), ModelError> {
    use urdf_rs::JointType as T;
    let axis = || -> Result<Unit<Vector3<f64>>, ModelError> {
        let a = finite3(ctx, "joint", &j.name, &j.axis.xyz.0, "axis xyz")?;
        Unit::try_new(a, 1e-12).ok_or_else(|| ctx.err("joint", &j.name, ModelErrorKind::BadAxis))
    };
    let kind = match j.joint_type {
        T::Revolute | T::Continuous => JointKind::Revolute { axis: axis()? },
        T::Prismatic => JointKind::Prismatic { axis: axis()? },
        T::Fixed => return Ok((JointKind::Fixed, None)),
        ref other => {
            let joint_type = format!("{other:?}").to_lowercase();
            return Err(ctx.err(
                "joint",
                &j.name,
                ModelErrorKind::UnsupportedJoint { joint_type },
            ));
        }
    };
    let l = &j.limit;
    let unbounded = j.joint_type == T::Continuous;
    let (lower, upper) = if unbounded {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        (l.lower, l.upper)
    };
    for (v, field) in [(l.velocity, "limit velocity"), (l.effort, "limit effort")] {
        if v.is_nan() || v < 0.0 {
            let detail = format!("{field} is {v}, expected a non-negative number");
            return Err(ctx.err("joint", &j.name, ModelErrorKind::BadLimit { detail }));
        }
    }
    if lower.is_nan() || upper.is_nan() || lower > upper {
        let detail =
            format!("limit lower {lower} and upper {upper}: expected numbers with lower <= upper");
        return Err(ctx.err("joint", &j.name, ModelErrorKind::BadLimit { detail }));
    }
    let or_inf = |v: f64| if v == 0.0 { f64::INFINITY } else { v };
    let limits = DofLimits {
        position_lower: lower,
        position_upper: upper,
        velocity: or_inf(l.velocity),
        effort: or_inf(l.effort),
    };
    Ok((kind, Some(limits)))
}

fn link_inertia(ctx: &Ctx, link: &urdf_rs::Link) -> Result<LinkInertia, ModelError> {
    let inertial = &link.inertial;
    let i = &inertial.inertia;
    let mass = inertial.mass.value;
    let values = [mass, i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    let fields = [
        "mass",
        "inertia ixx",
        "inertia ixy",
        "inertia ixz",
        "inertia iyy",
        "inertia iyz",
        "inertia izz",
    ];
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(ctx.err(
            "link",
            &link.name,
            ModelErrorKind::NotFinite {
                field: format!("inertial {}", fields[k]),
            },
        ));
    }
    for (v, f) in values.iter().zip(fields) {
        bounded(ctx, "link", &link.name, *v, &format!("inertial {f}"))?;
    }
    if mass < 0.0 {
        let detail = format!("inertial mass is {mass}, expected a non-negative mass");
        return Err(ctx.err("link", &link.name, ModelErrorKind::BadInertia { detail }));
    }
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let massless = mass == 0.0 && tensor.iter().all(|v| *v == 0.0);
    if massless {
        return Ok(LinkInertia::zero());
    }
    let eigen = tensor.symmetric_eigenvalues();
    // An entry near f64::MAX is finite, but its eigenvalues or rotated tensor overflow (NaN or ∞).
    if mass == 0.0 || eigen.iter().any(|e| !(*e > 0.0 && e.is_finite())) {
        let detail = format!(
            "inertia tensor with eigenvalues ({:.3e}, {:.3e}, {:.3e}) and mass {mass}: expected a positive mass and a positive definite tensor",
            eigen[0], eigen[1], eigen[2]
        );
        return Err(ctx.err("link", &link.name, ModelErrorKind::BadInertia { detail }));
    }
    let frame = pose(ctx, "link", &link.name, &inertial.origin, "inertial origin")?;
    let r: Rotation3<f64> = frame.rotation.to_rotation_matrix();
    let in_link = r.matrix() * tensor * r.matrix().transpose();
    if !in_link.iter().all(|v| v.is_finite()) {
        let detail = "inertia tensor overflows when rotated into the link frame".to_string();
        return Err(ctx.err("link", &link.name, ModelErrorKind::BadInertia { detail }));
    }
    Ok(LinkInertia {
        mass,
        com: frame.translation.vector,
        inertia_about_com: (in_link + in_link.transpose()) * 0.5,
    })
}

fn collision_shapes(
    ctx: &Ctx,
    link: &urdf_rs::Link,
    link_idx: usize,
    meshes: MeshCollision,
    out: &mut Vec<CollisionShape>,
) -> Result<(), ModelError> {
    for (k, c) in link.collision.iter().enumerate() {
        let name = c
            .name
            .clone()
            .unwrap_or_else(|| format!("{}[{k}]", link.name));
        let positive = |v: f64, what: &str| -> Result<f64, ModelError> {
            if v.is_finite() && v > 0.0 && v <= LARGEST {
                Ok(v)
            } else {
                let detail = format!("collision {what} is {v}, expected a positive number");
                Err(ctx.err(
                    "link",
                    &link.name,
                    ModelErrorKind::UnsupportedGeometry { detail },
                ))
            }
        };
        let geometry = match &c.geometry {
            urdf_rs::Geometry::Sphere { radius } => ShapeGeometry::Sphere {
                radius: positive(*radius, "sphere radius")?,
            },
            urdf_rs::Geometry::Capsule { radius, length } => ShapeGeometry::Capsule {
                radius: positive(*radius, "capsule radius")?,
                half_length: 0.5 * length.max(0.0),
            },
            urdf_rs::Geometry::Cylinder { radius, length } => ShapeGeometry::Cylinder {
                radius: positive(*radius, "cylinder radius")?,
                half_length: 0.5 * positive(*length, "cylinder length")?,
            },
            urdf_rs::Geometry::Box { size } => ShapeGeometry::Box {
                half_extents: Vector3::new(
                    0.5 * positive(size.0[0], "box size x")?,
                    0.5 * positive(size.0[1], "box size y")?,
                    0.5 * positive(size.0[2], "box size z")?,
                ),
            },
            urdf_rs::Geometry::Mesh { filename, .. } => match meshes {
                MeshCollision::Ignore => continue,
                MeshCollision::Error => {
                    let detail = format!(
                        "collision mesh '{filename}' cannot be used for distance queries; expected box, sphere, cylinder or capsule (or load with MeshCollision::Ignore)"
                    );
                    return Err(ctx.err(
                        "link",
                        &link.name,
                        ModelErrorKind::UnsupportedGeometry { detail },
                    ));
                }
            },
        };
        let shape_in_link = pose(ctx, "link", &link.name, &c.origin, "collision origin")?;
        out.push(CollisionShape::new(name, link_idx, shape_in_link, geometry));
    }
    Ok(())
}
