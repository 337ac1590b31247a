//! The closest point of the robot to a point in space, against parry's own distance query, against
//! closed-form distances to each shape, and against dense sampling of the shapes' surfaces.
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose3, Rot3, Vector as PVec};
use parry3d_f64::query;
use parry3d_f64::shape::Ball;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use tact_robot::collision::{closest_point, closest_point_per_link, update_shape_poses};
use tact_robot::{RobotData, RobotModel, ShapeGeometry, kinematics, wam};

fn random_q(model: &RobotModel, rng: &mut StdRng) -> Vec<f64> {
    model
        .limits()
        .iter()
        .map(|l| rng.random_range(l.position_lower..=l.position_upper))
        .collect()
}

fn random_point(rng: &mut StdRng) -> Point3<f64> {
    Point3::new(
        rng.random_range(-1.2..1.2),
        rng.random_range(-1.2..1.2),
        rng.random_range(-0.2..1.6),
    )
}

fn parry_pose(iso: &Isometry3<f64>) -> Pose3 {
    let t = iso.translation.vector;
    let r = iso.rotation;
    Pose3::from_parts(
        PVec::new(t.x, t.y, t.z),
        Rot3::from_xyzw(r.i, r.j, r.k, r.w),
    )
}

/// Distance from `p` to a shape placed at `shape_in_world` (URDF shape frame), by hand.
fn closed_form_distance(
    geometry: &ShapeGeometry,
    shape_in_world: &Isometry3<f64>,
    p: &Point3<f64>,
) -> f64 {
    let local = shape_in_world.inverse_transform_point(p).coords;
    match *geometry {
        ShapeGeometry::Sphere { radius } => local.norm() - radius,
        ShapeGeometry::Capsule {
            radius,
            half_length,
        } => {
            let z = local.z.clamp(-half_length, half_length);
            (local - Vector3::new(0.0, 0.0, z)).norm() - radius
        }
        ShapeGeometry::Box { half_extents } => {
            let outside = local.abs() - half_extents;
            let o = outside.map(|v| v.max(0.0));
            if o.norm() > 0.0 {
                o.norm()
            } else {
                outside.max()
            }
        }
        ShapeGeometry::Cylinder { .. } => unreachable!("the WAM has no cylinders"),
    }
}

/// Points on the surface of a shape (URDF shape frame), about `step` apart.
fn surface_samples(geometry: &ShapeGeometry, step: f64) -> Vec<Vector3<f64>> {
    let mut out = Vec::new();
    let sphere = |centre: Vector3<f64>, r: f64, out: &mut Vec<Vector3<f64>>| {
        let rings = ((std::f64::consts::PI * r) / step).ceil().max(2.0) as usize;
        for i in 0..=rings {
            let phi = std::f64::consts::PI * i as f64 / rings as f64;
            let around = ((2.0 * std::f64::consts::PI * r * phi.sin()) / step)
                .ceil()
                .max(1.0) as usize;
            for j in 0..around {
                let th = 2.0 * std::f64::consts::PI * j as f64 / around as f64;
                out.push(
                    centre
                        + r * Vector3::new(phi.sin() * th.cos(), phi.sin() * th.sin(), phi.cos()),
                );
            }
        }
    };
    match *geometry {
        ShapeGeometry::Sphere { radius } => sphere(Vector3::zeros(), radius, &mut out),
        ShapeGeometry::Capsule {
            radius,
            half_length,
        } => {
            sphere(Vector3::new(0.0, 0.0, half_length), radius, &mut out);
            sphere(Vector3::new(0.0, 0.0, -half_length), radius, &mut out);
            let along = ((2.0 * half_length) / step).ceil().max(1.0) as usize;
            let around = ((2.0 * std::f64::consts::PI * radius) / step).ceil() as usize;
            for i in 0..=along {
                let z = -half_length + 2.0 * half_length * i as f64 / along as f64;
                for j in 0..around {
                    let th = 2.0 * std::f64::consts::PI * j as f64 / around as f64;
                    out.push(Vector3::new(radius * th.cos(), radius * th.sin(), z));
                }
            }
        }
        ShapeGeometry::Box { half_extents: h } => {
            for axis in 0..3 {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let (nu, nv) = (
                    (2.0 * h[u] / step).ceil() as usize,
                    (2.0 * h[v] / step).ceil() as usize,
                );
                for sign in [-1.0, 1.0] {
                    for i in 0..=nu {
                        for j in 0..=nv {
                            let mut p = Vector3::zeros();
                            p[axis] = sign * h[axis];
                            p[u] = -h[u] + 2.0 * h[u] * i as f64 / nu as f64;
                            p[v] = -h[v] + 2.0 * h[v] * j as f64 / nv as f64;
                            out.push(p);
                        }
                    }
                }
            }
        }
        ShapeGeometry::Cylinder { .. } => unreachable!(),
    }
    out
}

#[test]
fn agrees_with_parry_and_with_closed_forms() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let mut rng = StdRng::seed_from_u64(7);
    let ball = Ball::new(0.0);
    let (mut worst_parry, mut worst_closed, mut worst_surface, mut outside) =
        (0.0f64, 0.0f64, 0.0f64, 0);
    for _ in 0..200 {
        let q = random_q(&model, &mut rng);
        kinematics::forward_kinematics(&model, &mut data, &q);
        update_shape_poses(&model, &mut data);
        for _ in 0..50 {
            let head = random_point(&mut rng);
            let c = closest_point(&model, &mut data, &head, 0.0).unwrap();
            let head_pose = Pose3::from_parts(PVec::new(head.x, head.y, head.z), Rot3::IDENTITY);
            let mut parry_min = f64::INFINITY;
            let mut closed_min = f64::INFINITY;
            for (k, shape) in model.collision_shapes().iter().enumerate() {
                let (s, _) = shape.parry_shape();
                let d = query::distance(&parry_pose(data.shape_in_world(k)), s, &head_pose, &ball)
                    .unwrap()
                    .distance;
                parry_min = parry_min.min(d);
                let urdf_frame = data.link_in_world(shape.link) * shape.shape_in_link;
                closed_min =
                    closed_min.min(closed_form_distance(&shape.geometry, &urdf_frame, &head));
            }
            if closed_min > 0.0 {
                outside += 1;
                assert!(!c.inside);
                worst_parry = worst_parry.max((c.distance - parry_min).abs());
                worst_closed = worst_closed.max((c.distance - closed_min).abs());
                // x_O lies on its shape's surface, at distance d from the head.
                let shape = &model.collision_shapes()[c.shape];
                let frame = data.link_in_world(shape.link) * shape.shape_in_link;
                worst_surface = worst_surface
                    .max(closed_form_distance(&shape.geometry, &frame, &c.point_in_world).abs());
                assert!(((c.point_in_world - head).norm() - c.distance).abs() < 1e-12);
                assert!(
                    (c.direction.into_inner() - (c.point_in_world - head).normalize()).norm()
                        < 1e-9
                );
                let back = data.point_in_world(c.link, &c.point_in_link);
                assert!((back - c.point_in_world).norm() < 1e-12);
            } else {
                assert!(
                    c.inside && c.distance == 0.0,
                    "inside: {closed_min} but {c:?}"
                );
                assert!(c.direction.iter().all(|v| v.is_finite()));
            }
        }
    }
    println!(
        "{outside} outside queries: |d - parry| ≤ {worst_parry:.2e}, |d - closed form| ≤ {worst_closed:.2e}, x_O off surface ≤ {worst_surface:.2e}"
    );
    assert!(outside > 5000, "{outside}");
    assert!(worst_parry <= 1e-9, "parry disagrees by {worst_parry:e}");
    assert!(
        worst_closed <= 1e-9,
        "closed form disagrees by {worst_closed:e}"
    );
    assert!(
        worst_surface <= 1e-9,
        "x_O is {worst_surface:e} m off its shape"
    );
}

#[test]
fn no_sampled_surface_point_is_nearer_than_reported() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let mut rng = StdRng::seed_from_u64(11);
    let step = 0.004;
    let samples: Vec<_> = model
        .collision_shapes()
        .iter()
        .map(|s| surface_samples(&s.geometry, step))
        .collect();
    let mut worst_gap = 0.0f64;
    for _ in 0..20 {
        let q = random_q(&model, &mut rng);
        kinematics::forward_kinematics(&model, &mut data, &q);
        for _ in 0..10 {
            let head = random_point(&mut rng);
            let c = closest_point(&model, &mut data, &head, 0.0).unwrap();
            if c.inside {
                continue;
            }
            let mut sampled = f64::INFINITY;
            for (shape, points) in model.collision_shapes().iter().zip(&samples) {
                let frame = data.link_in_world(shape.link) * shape.shape_in_link;
                for p in points {
                    sampled = sampled.min((frame * Point3::from(*p) - head).norm());
                }
            }
            assert!(
                sampled >= c.distance - 1e-9,
                "a sample at {sampled} is nearer than {}",
                c.distance
            );
            worst_gap = worst_gap.max(sampled - c.distance);
        }
    }
    // The nearest sample is within the sampling resolution of the reported distance.
    assert!(
        worst_gap <= step,
        "sampled minimum exceeds the distance by {worst_gap}"
    );
}

#[test]
fn margin_inflates_the_geometry_and_inside_is_defined() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    kinematics::forward_kinematics(&model, &mut data, &wam::HOME);
    let head = Point3::new(0.8, 0.3, 0.9);
    let bare = closest_point(&model, &mut data, &head, 0.0).unwrap();
    let inflated = closest_point(&model, &mut data, &head, 0.05).unwrap();
    assert!((bare.distance - inflated.distance - 0.05).abs() < 1e-12);
    assert!(
        (inflated.point_in_world - bare.point_in_world + 0.05 * bare.direction.into_inner()).norm()
            < 1e-12
    );
    // A head at the centre of the wrist sphere.
    let wrist = model.link_index("wam_link5").unwrap();
    let centre = data.point_in_world(wrist, &Point3::new(0.0, 0.0, 0.2845));
    let c = closest_point(&model, &mut data, &centre, 0.0).unwrap();
    assert!(c.inside && c.distance == 0.0);
    assert!(c.direction.iter().all(|v| v.is_finite()));
    assert!(closest_point(&model, &mut data, &Point3::new(f64::NAN, 0.0, 0.0), 0.0).is_none());
}

/// Per link: each link's point is the nearest of its own shapes to the head (parry's distance per
/// shape), the nearest link's is `closest_point`'s, bit for bit, and a link without shapes has none.
#[test]
fn per_link_points_are_each_links_nearest_and_their_minimum_is_the_closest_point() {
    let model = wam::model().unwrap();
    let mut data = RobotData::new(&model);
    let mut rng = StdRng::seed_from_u64(8);
    let ball = Ball::new(0.0);
    let links = model.links().len();
    let mut per_link = vec![None; links];
    let (mut worst, mut compared) = (0.0f64, 0usize);
    for _ in 0..100 {
        let q = random_q(&model, &mut rng);
        kinematics::forward_kinematics(&model, &mut data, &q);
        for _ in 0..50 {
            let head = random_point(&mut rng);
            let margin = rng.random_range(0.0..0.03);
            assert!(closest_point_per_link(
                &model,
                &mut data,
                &head,
                margin,
                &mut per_link
            ));
            let nearest = closest_point(&model, &mut data, &head, margin).unwrap();
            let head_pose = Pose3::from_parts(PVec::new(head.x, head.y, head.z), Rot3::IDENTITY);
            let mut by_link = vec![f64::INFINITY; links];
            for (k, shape) in model.collision_shapes().iter().enumerate() {
                let (s, _) = shape.parry_shape();
                let d = query::distance(&parry_pose(data.shape_in_world(k)), s, &head_pose, &ball)
                    .unwrap()
                    .distance;
                by_link[shape.link] = by_link[shape.link].min(d);
            }
            for (link, c) in per_link.iter().enumerate() {
                match c {
                    None => assert!(by_link[link].is_infinite(), "link {link} has shapes"),
                    Some(c) => {
                        assert_eq!(c.link, link);
                        if by_link[link] > margin {
                            compared += 1;
                            worst = worst.max((c.distance - (by_link[link] - margin)).abs());
                        } else {
                            assert!(c.inside && c.distance == 0.0);
                        }
                    }
                }
            }
            let min = per_link
                .iter()
                .flatten()
                .min_by(|a, b| a.distance.total_cmp(&b.distance))
                .unwrap();
            assert_eq!(per_link[nearest.link], Some(nearest));
            assert_eq!(min.distance, nearest.distance);
        }
    }
    println!("{compared} link points outside: |d - parry per link| ≤ {worst:.2e}");
    assert!(compared > 20000, "{compared}");
    assert!(worst <= 1e-9, "{worst:e}");
    let far = Point3::new(f64::NAN, 0.0, 0.0);
    assert!(!closest_point_per_link(
        &model,
        &mut data,
        &far,
        0.0,
        &mut per_link
    ));
    assert!(per_link.iter().all(|c| c.is_none()));
}
