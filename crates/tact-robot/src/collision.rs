//! The collision geometry as parry3d-f64 shapes placed by forward kinematics, and the point of the
//! robot closest to a point in space (the user's head).
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Cylinder};

use crate::data::RobotData;
use crate::model::RobotModel;

/// The geometry of one collision shape, in the shape's own frame (URDF conventions: cylinders and
/// capsules along z, centred on the origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeGeometry {
    /// A ball of this radius \[m\].
    Sphere { radius: f64 },
    /// A segment from −half_length to +half_length along z, swept by a ball of `radius` \[m\].
    Capsule { radius: f64, half_length: f64 },
    /// A cylinder along z \[m\].
    Cylinder { radius: f64, half_length: f64 },
    /// A box with these half extents \[m\].
    Box { half_extents: Vector3<f64> },
}

#[derive(Debug, Clone)]
enum ParryShape {
    Ball(Ball),
    Capsule(Capsule),
    Cylinder(Cylinder),
    Cuboid(Cuboid),
}

/// One collision shape attached to a link.
#[derive(Debug, Clone)]
pub struct CollisionShape {
    /// The URDF `<collision name>` (or `link[k]`).
    pub name: String,
    /// The link it is attached to.
    pub link: usize,
    /// Its pose in the link's frame.
    pub shape_in_link: Isometry3<f64>,
    /// Its geometry.
    pub geometry: ShapeGeometry,
    /// The parry shape, in a frame that parry's conventions require (parry cylinders run along y).
    parry: ParryShape,
    parry_in_shape: Isometry3<f64>,
}

fn pvec(v: &Vector3<f64>) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

fn nvec(v: PVec) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

impl CollisionShape {
    /// A shape of `geometry` placed at `shape_in_link` on link `link`.
    pub fn new(
        name: String,
        link: usize,
        shape_in_link: Isometry3<f64>,
        geometry: ShapeGeometry,
    ) -> Self {
        let mut parry_in_shape = Isometry3::identity();
        let parry = match geometry {
            ShapeGeometry::Sphere { radius } => ParryShape::Ball(Ball::new(radius)),
            ShapeGeometry::Capsule {
                radius,
                half_length,
            } => ParryShape::Capsule(Capsule::new_z(half_length, radius)),
            ShapeGeometry::Cylinder {
                radius,
                half_length,
            } => {
                parry_in_shape = Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_axis_angle(
                        &Vector3::x_axis(),
                        std::f64::consts::FRAC_PI_2,
                    ),
                );
                ParryShape::Cylinder(Cylinder::new(half_length, radius))
            }
            ShapeGeometry::Box { half_extents } => {
                ParryShape::Cuboid(Cuboid::new(pvec(&half_extents)))
            }
        };
        Self {
            name,
            link,
            shape_in_link,
            geometry,
            parry,
            parry_in_shape,
        }
    }

    /// The parry shape and its pose in the link frame, for callers that run their own parry queries.
    pub fn parry_shape(&self) -> (&dyn parry3d_f64::shape::Shape, Isometry3<f64>) {
        let shape: &dyn parry3d_f64::shape::Shape = match &self.parry {
            ParryShape::Ball(s) => s,
            ParryShape::Capsule(s) => s,
            ParryShape::Cylinder(s) => s,
            ParryShape::Cuboid(s) => s,
        };
        (shape, self.shape_in_link * self.parry_in_shape)
    }

    /// Projects `point` (in the shape's parry frame) on the shape's boundary: (boundary point, inside).
    fn project(&self, point: &Point3<f64>) -> (Point3<f64>, bool) {
        let p = pvec(&point.coords);
        let proj = match &self.parry {
            ParryShape::Ball(s) => s.project_local_point(p, false),
            ParryShape::Capsule(s) => s.project_local_point(p, false),
            ParryShape::Cylinder(s) => s.project_local_point(p, false),
            ParryShape::Cuboid(s) => s.project_local_point(p, false),
        };
        (Point3::from(nvec(proj.point)), proj.is_inside)
    }

    /// The shape's innermost point nearest to `point` (parry frame): the centre of a ball, box or
    /// cylinder, the nearest point of a capsule's segment. Gives the push-out direction when `point`
    /// is inside.
    fn core(&self, point: &Point3<f64>) -> Point3<f64> {
        match &self.parry {
            ParryShape::Capsule(c) => {
                let (a, b) = (nvec(c.segment.a), nvec(c.segment.b));
                let ab = b - a;
                let len2 = ab.norm_squared();
                let s = if len2 > 0.0 {
                    ((point.coords - a).dot(&ab) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                Point3::from(a + ab * s)
            }
            _ => Point3::origin(),
        }
    }
}

/// The point of the robot closest to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    /// The link it lies on.
    pub link: usize,
    /// The collision shape it lies on.
    pub shape: usize,
    /// x_O in the world frame: on the surface of the shape inflated by the margin, or on the shape's own
    /// surface when the query point is inside.
    pub point_in_world: Point3<f64>,
    /// The same point in the link's frame (for its Jacobian).
    pub point_in_link: Point3<f64>,
    /// d: the distance from the query point to the inflated geometry, 0 when inside it \[m\].
    pub distance: f64,
    /// A unit vector from the query point toward the robot: (x_O − x_U)/|x_O − x_U| outside; when the
    /// point is inside, from the query point toward the shape's core, so it still points into the robot.
    pub direction: Unit<Vector3<f64>>,
    /// Whether the query point is inside the inflated geometry.
    pub inside: bool,
}

/// Places every collision shape in the world from the last kinematics call.
pub fn update_shape_poses(model: &RobotModel, data: &mut RobotData) {
    for (k, s) in model.shapes.iter().enumerate() {
        data.shape_in_world[k] = data.link_in_world[s.link] * s.shape_in_link * s.parry_in_shape;
    }
}

/// The point of the robot's collision geometry, inflated by `margin` \[m\], closest to `query` (world).
///
/// Needs a kinematics call; it places the shapes itself. `None` only for a model without collision
/// shapes or a non-finite query.
pub fn closest_point(
    model: &RobotModel,
    data: &mut RobotData,
    query: &Point3<f64>,
    margin: f64,
) -> Option<ClosestPoint> {
    if !query.coords.iter().all(|v| v.is_finite()) {
        return None;
    }
    update_shape_poses(model, data);
    let mut best: Option<(f64, usize, Point3<f64>, bool)> = None;
    for k in 0..model.shapes.len() {
        let (signed, boundary, inside) = signed_gap(model, data, k, query);
        if best.is_none_or(|(b, ..)| signed < b) {
            best = Some((signed, k, boundary, inside));
        }
    }
    let (signed, k, boundary, inside_raw) = best?;
    Some(shape_point(
        model, data, k, query, margin, signed, boundary, inside_raw,
    ))
}

/// Per link, the point of that link's collision geometry, inflated by `margin` \[m\], closest to
/// `query` (world): `out[link]` (`None` for a link without shapes; `out` is cleared first, and
/// links beyond its length are skipped). The nearest of them is [`closest_point`]'s. Needs a
/// kinematics call; it places the shapes itself. Allocation-free. False for a non-finite query
/// (then every entry is `None`).
pub fn closest_point_per_link(
    model: &RobotModel,
    data: &mut RobotData,
    query: &Point3<f64>,
    margin: f64,
    out: &mut [Option<ClosestPoint>],
) -> bool {
    out.iter_mut().for_each(|c| *c = None);
    if !query.coords.iter().all(|v| v.is_finite()) {
        return false;
    }
    update_shape_poses(model, data);
    for k in 0..model.shapes.len() {
        let link = model.shapes[k].link;
        let Some(slot) = out.get(link) else {
            continue;
        };
        let (signed, boundary, inside) = signed_gap(model, data, k, query);
        // The ordering closest_point uses: the smallest signed gap, the first shape on a tie.
        let nearer = match slot {
            None => true,
            Some(c) => signed < signed_gap(model, data, c.shape, query).0,
        };
        if nearer {
            out[link] = Some(shape_point(
                model, data, k, query, margin, signed, boundary, inside,
            ));
        }
    }
    true
}

/// Shape `k`'s boundary point nearest `query` (in its parry frame), the signed gap (negative
/// inside) and whether `query` is inside the bare shape. The shapes must be placed.
fn signed_gap(
    model: &RobotModel,
    data: &RobotData,
    k: usize,
    query: &Point3<f64>,
) -> (f64, Point3<f64>, bool) {
    let local = data.shape_in_world[k].inverse_transform_point(query);
    let (boundary, inside) = model.shapes[k].project(&local);
    let gap = (local - boundary).norm();
    (if inside { -gap } else { gap }, boundary, inside)
}

/// The closest point on shape `k` inflated by `margin`, from its signed gap and boundary point.
#[allow(clippy::too_many_arguments)]
fn shape_point(
    model: &RobotModel,
    data: &RobotData,
    k: usize,
    query: &Point3<f64>,
    margin: f64,
    signed: f64,
    boundary: Point3<f64>,
    inside_raw: bool,
) -> ClosestPoint {
    let shape = &model.shapes[k];
    let pose = data.shape_in_world[k];
    let margin = margin.max(0.0);
    let inside = inside_raw || signed <= margin;
    let boundary_world = pose * boundary;
    let (point_world, direction) = if inside {
        let core = pose * shape.core(&pose.inverse_transform_point(query));
        let dir = Unit::try_new(core - query, 1e-12)
            .or_else(|| {
                Unit::try_new(
                    Point3::from(data.link_in_world[shape.link].translation.vector) - query,
                    1e-12,
                )
            })
            .unwrap_or_else(Vector3::z_axis);
        (boundary_world, dir)
    } else {
        // Outside: the surface normal runs from the boundary point to the query point.
        let outward = Unit::new_normalize(query - boundary_world);
        (boundary_world + outward.into_inner() * margin, -outward)
    };
    let point_in_link = data.link_in_world[shape.link].inverse_transform_point(&point_world);
    ClosestPoint {
        link: shape.link,
        shape: k,
        point_in_world: point_world,
        point_in_link,
        distance: if inside { 0.0 } else { signed - margin },
        direction,
        inside,
    }
}
