//! A scenario description made concrete for one task: the head's true pose over sim time, when the
//! motion capture sees it and how it fails, and the pushes on the tool.
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use tact_risk::HeadPose;

use super::spec::{ApproachLine, GazeSpec, Head, ScenarioSpec, Times};
use super::{Scenario, WALK_LENGTH};
use crate::mocap::MocapFaults;

/// How the head moves.
#[derive(Debug, Clone, PartialEq)]
enum HeadPath {
    /// From `from` to `to` over the sim times `walk` (equal times: it stands at `from`).
    Line {
        from: Vector3<f64>,
        to: Vector3<f64>,
        walk: (f64, f64),
    },
    /// Through (sim time, position), straight between them.
    Waypoints(Vec<(f64, Vector3<f64>)>),
}

/// Where the head looks.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Look {
    At(Vector3<f64>),
    Along(Vector3<f64>),
    /// Along the current leg of the waypoints.
    AlongLeg,
}

/// A scenario made concrete for one task: the head's pose over time, when it is visible, and the push.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioPlan {
    pub spec: ScenarioSpec,
    /// Nominal duration of the movement \[s\].
    pub duration: f64,
    head: HeadPath,
    look: Look,
    /// Sim times during which the motion capture does not see the head.
    pub dropouts: Vec<(f64, f64)>,
    /// The pushes' forces (world) and their sim-time windows.
    pub pushes: Vec<(Vector3<f64>, f64, f64)>,
    /// The motion capture's random faults, in sim time.
    pub faults: MocapFaults,
}

/// The orientation whose x axis (the gaze u = R_U e_1) points along `dir`, z as close to up as it can.
fn looking(dir: &Vector3<f64>) -> UnitQuaternion<f64> {
    let x = dir.try_normalize(1e-12).unwrap_or_else(Vector3::x);
    let up = if x.z.abs() > 0.99 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    let y = up.cross(&x).normalize();
    let z = x.cross(&y);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]))
}

/// Half the window over which the path's direction is taken at a point \[s\] (20 samples at 1 kHz).
const TANGENT_HALF_WINDOW: f64 = 0.02;

/// The index of `path` (one point per `step` seconds) at `at`: a fraction of its length in time, or a
/// sim time.
fn path_index(len: usize, step: f64, at: f64, times: Times) -> usize {
    let k = match times {
        Times::Phase => ((len - 1) as f64 * at).round(),
        Times::Seconds if step > 0.0 => (at / step).round(),
        Times::Seconds => 0.0,
    };
    // `as` saturates (NaN to 0): a value out of range lands on an end of the path.
    (k as usize).min(len - 1)
}

/// The point `k` of `path` (tool positions of the undisturbed run, one per `step` seconds), and the
/// horizontal unit vector beside it, away from the robot's base.
fn beside(path: &[Vector3<f64>], step: f64, k: usize) -> (Vector3<f64>, Vector3<f64>) {
    let (p, side, _) = beside_along(path, step, k);
    (p, side)
}

/// [`beside`], and the path's horizontal direction of travel there (square to the side, on the left of
/// it, where the path is at rest).
fn beside_along(
    path: &[Vector3<f64>],
    step: f64,
    k: usize,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let p = path[k];
    // The window is a time, so that a placement means the same at every control rate.
    let half = if step > 0.0 && step.is_finite() {
        ((TANGENT_HALF_WINDOW / step).round() as usize).max(1)
    } else {
        1
    };
    let a = path[k.saturating_sub(half)];
    let b = path[(k + half).min(path.len() - 1)];
    let tangent = Vector3::new(b.x - a.x, b.y - a.y, 0.0);
    let outward = Vector3::new(p.x, p.y, 0.0)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::x);
    // At rest (under 1 mm of travel over the window) the path has no direction: outward.
    match tangent.try_normalize(1e-3) {
        Some(t) => {
            let n = Vector3::new(-t.y, t.x, 0.0);
            (p, if n.dot(&outward) >= 0.0 { n } else { -n }, t)
        }
        None => (p, outward, Vector3::new(-outward.y, outward.x, 0.0)),
    }
}

fn vector(v: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

impl ScenarioPlan {
    /// The undisturbed plan: nobody near, no push.
    pub fn undisturbed(duration: f64) -> Self {
        Self::from_spec(&ScenarioSpec::default(), duration, &[], 0.0)
    }

    /// Makes the preset `scenario` concrete ([`Self::from_spec`] of [`Scenario::spec`]).
    pub fn new(
        scenario: Scenario,
        duration: f64,
        reference_path: &[Vector3<f64>],
        step: f64,
    ) -> Self {
        Self::from_spec(&scenario.spec(), duration, reference_path, step)
    }

    /// Makes `spec` concrete for a movement of nominal `duration` seconds whose undisturbed tool path is
    /// `reference_path`, one point per `step` seconds (the control period of the run that made it). A
    /// head placed by the path is left 3 m behind the robot when there is no path (the undisturbed run
    /// itself). Values out of range ([`ScenarioSpec::validate`]) do not panic; they are clamped.
    pub fn from_spec(
        spec: &ScenarioSpec,
        duration: f64,
        reference_path: &[Vector3<f64>],
        step: f64,
    ) -> Self {
        let far = Vector3::new(-3.0, 0.0, 1.6);
        let time = |t: f64| match spec.times {
            Times::Phase => t * duration,
            Times::Seconds => t,
        };
        let mut head = HeadPath::Line {
            from: far,
            to: far,
            walk: (0.0, 0.0),
        };
        let mut look = Look::Along(Vector3::new(-1.0, 0.0, 0.0));
        let path_ok = reference_path.len() > 1;
        let at_path = |at| {
            let k = path_index(reference_path.len(), step, at, spec.times);
            beside(reference_path, step, k)
        };
        match &spec.head {
            Head::Absent => {}
            Head::Stand(s) if path_ok => {
                let (p, side) = at_path(s.at);
                let position = p + s.offset * side;
                head = HeadPath::Line {
                    from: position,
                    to: position,
                    walk: (0.0, 0.0),
                };
                look = match spec.gaze {
                    Some(GazeSpec::TowardPath) => Look::At(p),
                    _ => Look::Along(side),
                };
            }
            Head::Walk(w) if path_ok => {
                let (p, side) = at_path(w.at);
                let centre = p + w.offset * side;
                let across = Vector3::new(w.direction[0], w.direction[1], 0.0)
                    .try_normalize(1e-9)
                    .unwrap_or_else(|| Vector3::new(0.0, -1.0, 0.0));
                let length = if w.length.is_finite() {
                    w.length
                } else {
                    WALK_LENGTH
                };
                let half = 0.5 * length / w.speed.max(1e-3);
                let middle = time(w.at);
                head = HeadPath::Line {
                    from: centre - 0.5 * length * across,
                    to: centre + 0.5 * length * across,
                    walk: (middle - half, middle + half),
                };
                look = match spec.gaze {
                    Some(GazeSpec::TowardPath) => Look::At(p),
                    _ => Look::Along(across),
                };
            }
            Head::Approach(a) if path_ok => {
                let k = path_index(reference_path.len(), step, a.at, spec.times);
                let (p, side, travel) = beside_along(reference_path, step, k);
                let horizontal = |v: Vector3<f64>| Vector3::new(v.x, v.y, 0.0).try_normalize(1e-9);
                let along = match a.along {
                    ApproachLine::World(d) => horizontal(vector(&d)),
                    ApproachLine::AgainstPath => Some(-travel),
                    ApproachLine::TowardRobot => Some(-side),
                }
                .unwrap_or_else(|| Vector3::new(0.0, -1.0, 0.0));
                // The offset square to the line: toward the side away from the base, or along the
                // path's travel for a line that runs toward the base.
                let square = Vector3::new(-along.y, along.x, 0.0);
                let toward = if square.dot(&side).abs() > 1e-9 {
                    side
                } else {
                    travel
                };
                let square = if square.dot(&toward) >= 0.0 {
                    square
                } else {
                    -square
                };
                let nearest = p + a.offset * square;
                let speed = a.speed.max(1e-3);
                let begin = (time(a.at) - a.start / speed).max(0.0);
                head = HeadPath::Line {
                    from: nearest - a.start * along,
                    to: nearest + a.beyond * along,
                    walk: (begin, begin + (a.start + a.beyond) / speed),
                };
                look = match spec.gaze {
                    Some(GazeSpec::TowardPath) => Look::At(p),
                    _ => Look::Along(along),
                };
            }
            Head::Waypoints(points) if !points.is_empty() => {
                head = HeadPath::Waypoints(
                    points
                        .iter()
                        .map(|w| (time(w.t), vector(&w.position)))
                        .collect(),
                );
                look = Look::AlongLeg;
            }
            _ => {}
        }
        match spec.gaze {
            Some(GazeSpec::TowardPoint(p)) => look = Look::At(vector(&p)),
            Some(GazeSpec::Fixed(d)) => look = Look::Along(vector(&d)),
            _ => {}
        }
        let t = &spec.tracking;
        let window = t
            .window
            .map_or((f64::NEG_INFINITY, f64::INFINITY), |[a, b]| {
                (time(a), time(b))
            });
        ScenarioPlan {
            spec: spec.clone(),
            duration,
            head,
            look,
            dropouts: t
                .dropouts
                .iter()
                .map(|d| match spec.times {
                    // As the preset always computed it, so that its numbers stay the same.
                    Times::Phase => (d.start * duration, (d.start + d.duration) * duration),
                    Times::Seconds => (d.start, d.start + d.duration),
                })
                .collect(),
            pushes: spec
                .pushes
                .iter()
                .map(|p| {
                    let dir = vector(&p.direction)
                        .try_normalize(1e-12)
                        .unwrap_or_else(Vector3::zeros);
                    (p.force * dir, time(p.from), time(p.to))
                })
                .collect(),
            faults: MocapFaults {
                loss: t.loss,
                latency: t.latency,
                latency_jitter: t.latency_jitter,
                out_of_order: t.out_of_order,
                duplicates: t.duplicates,
                nan_poses: t.nan_poses,
                jumps: t.jumps,
                jump_size: t.jump_size,
                window,
            },
        }
    }

    /// The head's true position at sim time `t`, and the direction it moves in there (zero at rest).
    fn position(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        match &self.head {
            HeadPath::Line { from, to, walk } => {
                let (a, b) = *walk;
                let s = if b > a {
                    ((t - a) / (b - a)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (from + s * (to - from), to - from)
            }
            HeadPath::Waypoints(points) => {
                let Some(&(t0, p0)) = points.first() else {
                    return (Vector3::zeros(), Vector3::zeros());
                };
                if points.len() == 1 || t <= t0 {
                    let next = points.get(1).map_or(p0, |w| w.1);
                    return (p0, next - p0);
                }
                let leg = points
                    .windows(2)
                    .find(|w| t < w[1].0)
                    .unwrap_or(&points[points.len() - 2..]);
                let ((ta, pa), (tb, pb)) = (leg[0], leg[1]);
                let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
                (pa + s * (pb - pa), pb - pa)
            }
        }
    }

    /// The head's true pose at sim time `t`.
    pub fn head_pose(&self, t: f64) -> HeadPose {
        let (position, moving) = self.position(t);
        let gaze = match self.look {
            Look::At(target) => target - position,
            Look::Along(dir) => dir,
            Look::AlongLeg => moving,
        };
        HeadPose::new(position, looking(&gaze))
    }

    /// Whether the motion capture sees the head at sim time `t`.
    pub fn visible(&self, t: f64) -> bool {
        self.dropouts.iter().all(|&(a, b)| t < a || t >= b)
    }

    /// The push on the tool at sim time `t` (world frame) \[N\]: the sum of those acting then.
    pub fn push_at(&self, t: f64) -> Vector3<f64> {
        self.pushes
            .iter()
            .filter(|&&(_, a, b)| t >= a && t < b)
            .map(|&(f, _, _)| f)
            .reduce(|a, b| a + b)
            .unwrap_or_else(Vector3::zeros)
    }

    /// The sim time during which the motion capture loses the head by dropouts \[s\].
    pub fn dropout_time(&self) -> f64 {
        self.dropouts.iter().map(|(a, b)| (b - a).max(0.0)).sum()
    }
}
