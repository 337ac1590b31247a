//! Named, parameterised scenarios: where the user's head is, where it looks, whether the motion capture
//! sees it, and what pushes the tool. Head placement is defined relative to the undisturbed path of the
//! same task, controller and seed, so a scenario means the same thing for every controller.
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use tact_risk::HeadPose;

/// Where the user looks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gaze {
    /// At the robot's path (attentive).
    Toward,
    /// Directly away from it (inattentive).
    Away,
}

/// Direction of a push at the tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PushDirection {
    /// Along the table plane (world y, across the ironing strokes).
    Parallel,
    /// Vertical, upward (lifting the iron against the task's vertical stiffness; the table cannot help).
    Vertical,
}

/// A scenario. Times are fractions of the movement's nominal duration unless said otherwise.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case")]
pub enum Scenario {
    /// Nobody near: the head is tracked 3 m behind the robot, looking away.
    None,
    /// The head stands beside the undisturbed path at phase fraction `head_at`, `head_offset` metres from
    /// it (horizontally, on the side away from the robot's base, at the path's height), looking `gaze`.
    Intrude {
        head_at: f64,
        head_offset: f64,
        gaze: Gaze,
    },
    /// The head crosses the workspace on a horizontal line that passes `head_offset` from the path's
    /// midpoint, from the robot's left to its right, 1.6 m at `head_speed` m/s, halfway across at the
    /// middle of the movement, looking `gaze` (toward: at the path's midpoint; away: along its walk).
    WalkThrough {
        head_offset: f64,
        gaze: Gaze,
        #[serde(default = "default_head_speed")]
        head_speed: f64,
    },
    /// A constant force of `force` newtons at the tool, in `direction`, from 25 % to 75 % of the movement.
    Push {
        force: f64,
        direction: PushDirection,
    },
    /// The intrusion `early-inattentive`, and the motion capture loses the head from `start` for
    /// `duration` (fractions of the movement).
    TrackingDropout { start: f64, duration: f64 },
}

/// The valid scenario names, for messages.
pub const SCENARIO_NAMES: &[&str] = &[
    "none",
    "intrude",
    "early-attentive",
    "early-inattentive",
    "late-attentive",
    "late-inattentive",
    "walk-through",
    "push",
    "tracking-dropout",
];

/// Phase fractions of the presets: early and late on the path.
pub const EARLY: f64 = 0.25;
pub const LATE: f64 = 0.8;
/// Default distance of the head from the path \[m\].
pub const DEFAULT_OFFSET: f64 = 0.3;
/// Default walking speed of `walk-through` \[m/s\]: 1.6 m over the middle 60 % of the tray's 3 s, as the
/// scenario was first defined (ISO 13855 takes 1.6 m/s for walking).
pub const DEFAULT_HEAD_SPEED: f64 = 0.9;
/// The length of the walk-through's walk \[m\].
pub const WALK_LENGTH: f64 = 1.6;

fn default_head_speed() -> f64 {
    DEFAULT_HEAD_SPEED
}

impl Scenario {
    /// A preset by name (`intrude`, `push` and the others take their defaults).
    pub fn preset(name: &str) -> Option<Self> {
        let intrude = |head_at, gaze| Scenario::Intrude {
            head_at,
            head_offset: DEFAULT_OFFSET,
            gaze,
        };
        Some(match name {
            "none" => Scenario::None,
            "intrude" | "early-inattentive" => intrude(EARLY, Gaze::Away),
            "early-attentive" => intrude(EARLY, Gaze::Toward),
            "late-attentive" => intrude(LATE, Gaze::Toward),
            "late-inattentive" => intrude(LATE, Gaze::Away),
            "walk-through" => Scenario::WalkThrough {
                head_offset: 0.2,
                gaze: Gaze::Away,
                head_speed: DEFAULT_HEAD_SPEED,
            },
            "push" => Scenario::Push {
                force: 10.0,
                direction: PushDirection::Parallel,
            },
            "tracking-dropout" => Scenario::TrackingDropout {
                start: 0.3,
                duration: 0.15,
            },
            _ => return None,
        })
    }

    /// The scenario's name.
    pub fn name(&self) -> &'static str {
        match self {
            Scenario::None => "none",
            Scenario::Intrude { .. } => "intrude",
            Scenario::WalkThrough { .. } => "walk-through",
            Scenario::Push { .. } => "push",
            Scenario::TrackingDropout { .. } => "tracking-dropout",
        }
    }

    /// Checks the parameters' ranges; the message names the parameter and its range.
    pub fn validate(&self) -> Result<(), String> {
        let fraction = |v: f64, name: &str| {
            if (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("{name} = {v} is outside [0, 1]"))
            }
        };
        let offset = |v: f64| {
            if v.is_finite() && (0.0..=3.0).contains(&v) {
                Ok(())
            } else {
                Err(format!("head-offset = {v} m is outside [0, 3]"))
            }
        };
        match *self {
            Scenario::None => Ok(()),
            Scenario::Intrude {
                head_at,
                head_offset,
                ..
            } => fraction(head_at, "head-at").and(offset(head_offset)),
            Scenario::WalkThrough {
                head_offset,
                head_speed,
                ..
            } => offset(head_offset).and(
                if head_speed.is_finite() && head_speed > 0.0 && head_speed <= 3.0 {
                    Ok(())
                } else {
                    Err(format!("head-speed = {head_speed} m/s is outside (0, 3]"))
                },
            ),
            Scenario::Push { force, .. } => {
                if force.is_finite() && (0.0..=200.0).contains(&force) {
                    Ok(())
                } else {
                    Err(format!("push-force = {force} N is outside [0, 200]"))
                }
            }
            Scenario::TrackingDropout { start, duration } => {
                fraction(start, "dropout-start").and(fraction(duration, "dropout-duration"))
            }
        }
    }
}

/// A scenario made concrete for one task: the head's pose over time, when it is visible, and the push.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioPlan {
    pub scenario: Scenario,
    /// Nominal duration of the movement \[s\].
    pub duration: f64,
    head_from: Vector3<f64>,
    head_to: Vector3<f64>,
    /// Sim times over which the head moves from `head_from` to `head_to` (equal: it stands).
    walk: (f64, f64),
    look_at: Option<Vector3<f64>>,
    look_along: Vector3<f64>,
    /// Sim times during which the motion capture does not see the head.
    pub dropout: Option<(f64, f64)>,
    /// The push force (world) and its sim-time window.
    pub push: Option<(Vector3<f64>, f64, f64)>,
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

/// The point of `path` (tool positions of the undisturbed run, one per `step` seconds) at fraction `f`
/// of its length in time, and the horizontal unit vector beside it, away from the robot's base.
fn beside(path: &[Vector3<f64>], step: f64, f: f64) -> (Vector3<f64>, Vector3<f64>) {
    let k = ((path.len() - 1) as f64 * f).round() as usize;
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
    let side = match tangent.try_normalize(1e-3) {
        Some(t) => {
            let n = Vector3::new(-t.y, t.x, 0.0);
            if n.dot(&outward) >= 0.0 { n } else { -n }
        }
        None => outward,
    };
    (p, side)
}

impl ScenarioPlan {
    /// The undisturbed plan: nobody near, no push.
    pub fn undisturbed(duration: f64) -> Self {
        Self::new(Scenario::None, duration, &[], 0.0)
    }

    /// Makes `scenario` concrete for a movement of nominal `duration` seconds whose undisturbed tool path
    /// is `reference_path`, one point per `step` seconds (the control period of the run that made it).
    pub fn new(
        scenario: Scenario,
        duration: f64,
        reference_path: &[Vector3<f64>],
        step: f64,
    ) -> Self {
        let far = Vector3::new(-3.0, 0.0, 1.6);
        let mut plan = ScenarioPlan {
            scenario,
            duration,
            head_from: far,
            head_to: far,
            walk: (0.0, 0.0),
            look_at: None,
            look_along: Vector3::new(-1.0, 0.0, 0.0),
            dropout: None,
            push: None,
        };
        let path_ok = reference_path.len() > 1;
        match scenario {
            Scenario::None => {}
            Scenario::Intrude {
                head_at,
                head_offset,
                gaze,
            } if path_ok => {
                let (p, side) = beside(reference_path, step, head_at);
                plan.head_from = p + head_offset * side;
                plan.head_to = plan.head_from;
                plan.set_gaze(gaze, p, side);
            }
            Scenario::WalkThrough {
                head_offset,
                gaze,
                head_speed,
            } if path_ok => {
                let (p, side) = beside(reference_path, step, 0.5);
                let centre = p + head_offset * side;
                let across = Vector3::new(0.0, -1.0, 0.0);
                plan.head_from = centre - 0.5 * WALK_LENGTH * across;
                plan.head_to = centre + 0.5 * WALK_LENGTH * across;
                let half = 0.5 * WALK_LENGTH / head_speed.max(1e-3);
                plan.walk = (0.5 * duration - half, 0.5 * duration + half);
                plan.set_gaze(gaze, p, across);
            }
            Scenario::Push { force, direction } => {
                let dir = match direction {
                    PushDirection::Parallel => Vector3::y(),
                    PushDirection::Vertical => Vector3::z(),
                };
                plan.push = Some((force * dir, 0.25 * duration, 0.75 * duration));
            }
            Scenario::TrackingDropout { start, duration: d } if path_ok => {
                plan = ScenarioPlan::new(
                    Scenario::preset("early-inattentive").unwrap_or(Scenario::None),
                    duration,
                    reference_path,
                    step,
                );
                plan.scenario = scenario;
                plan.dropout = Some((start * duration, (start + d) * duration));
            }
            _ => {}
        }
        plan
    }

    fn set_gaze(&mut self, gaze: Gaze, target: Vector3<f64>, along: Vector3<f64>) {
        match gaze {
            Gaze::Toward => self.look_at = Some(target),
            Gaze::Away => {
                self.look_at = None;
                self.look_along = along;
            }
        }
    }

    /// The head's true pose at sim time `t`.
    pub fn head_pose(&self, t: f64) -> HeadPose {
        let (a, b) = self.walk;
        let s = if b > a {
            ((t - a) / (b - a)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let position = self.head_from + s * (self.head_to - self.head_from);
        let gaze = match self.look_at {
            Some(target) => target - position,
            None => self.look_along,
        };
        HeadPose::new(position, looking(&gaze))
    }

    /// Whether the motion capture sees the head at sim time `t`.
    pub fn visible(&self, t: f64) -> bool {
        self.dropout.is_none_or(|(a, b)| t < a || t >= b)
    }

    /// The push on the tool at sim time `t` (world frame) \[N\].
    pub fn push_at(&self, t: f64) -> Vector3<f64> {
        match self.push {
            Some((f, a, b)) if t >= a && t < b => f,
            _ => Vector3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> Vec<Vector3<f64>> {
        (0..=100)
            .map(|k| Vector3::new(0.5, 0.4 - 0.008 * k as f64, 0.5))
            .collect()
    }

    #[test]
    fn intrusion_stands_beside_the_path_and_looks_as_asked() {
        let plan = ScenarioPlan::new(
            Scenario::preset("early-attentive").unwrap(),
            3.0,
            &line(),
            0.03,
        );
        let head = plan.head_pose(1.0);
        let p = line()[25];
        assert!(((head.position - p).norm() - DEFAULT_OFFSET).abs() < 1e-12);
        assert!(head.position.x > p.x, "beside the path, away from the base");
        let u = head.gaze();
        assert!(
            (u - (p - head.position).normalize()).norm() < 1e-12,
            "attentive: looks at the path"
        );
        let away = ScenarioPlan::new(
            Scenario::preset("early-inattentive").unwrap(),
            3.0,
            &line(),
            0.03,
        );
        let u_away = away.head_pose(1.0).gaze();
        assert!(
            (u_away + (p - head.position).normalize()).norm() < 1e-12,
            "inattentive: looks straight away"
        );
    }

    #[test]
    fn presets_and_ranges() {
        for name in SCENARIO_NAMES {
            assert!(Scenario::preset(name).unwrap().validate().is_ok(), "{name}");
        }
        assert!(Scenario::preset("nope").is_none());
        let bad = Scenario::Intrude {
            head_at: 1.5,
            head_offset: 0.3,
            gaze: Gaze::Away,
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .contains("head-at = 1.5 is outside [0, 1]")
        );
        let plan = ScenarioPlan::new(
            Scenario::preset("tracking-dropout").unwrap(),
            2.0,
            &line(),
            0.02,
        );
        assert!(plan.visible(0.5) && !plan.visible(0.7) && plan.visible(0.95));
        let push = ScenarioPlan::new(
            Scenario::Push {
                force: 10.0,
                direction: PushDirection::Vertical,
            },
            2.0,
            &line(),
            0.02,
        );
        assert_eq!(push.push_at(1.0), Vector3::new(0.0, 0.0, 10.0));
        assert_eq!(push.push_at(1.6), Vector3::zeros());
    }

    /// The same slow path sampled at 1 kHz and at 250 Hz places the head at the same point: the
    /// direction is taken over ±20 ms, not ±20 samples. At 20 mm/s the path moves 0.8 mm in ±20 ms,
    /// under the 1 mm at which it counts as at rest (the head goes outward), but 3.2 mm in ±20 samples
    /// at 250 Hz (the head would go beside the diagonal, 45° from outward: 0.23 m away).
    #[test]
    fn placement_does_not_depend_on_the_path_sample_rate() {
        let path = |hz: f64| -> Vec<Vector3<f64>> {
            let n = (2.0 * hz) as usize;
            let along = Vector3::new(1.0, 1.0, 0.0).normalize();
            (0..=n)
                .map(|k| Vector3::new(0.5, 0.0, 0.6) + 0.02 * (k as f64 / hz) * along)
                .collect()
        };
        let scenario = Scenario::preset("late-inattentive").unwrap();
        let fast = ScenarioPlan::new(scenario, 2.0, &path(1000.0), 1e-3);
        let slow = ScenarioPlan::new(scenario, 2.0, &path(250.0), 4e-3);
        let (hf, hs) = (fast.head_pose(1.0).position, slow.head_pose(1.0).position);
        assert!(
            (hf - hs).norm() < 1e-9,
            "heads {} m apart",
            (hf - hs).norm()
        );
        let p = path(1000.0)[1600];
        let outward = Vector3::new(p.x, p.y, 0.0).normalize();
        assert!(
            (hf - p - DEFAULT_OFFSET * outward).norm() < 1e-9,
            "outward of the path"
        );
    }

    /// The walk-through's head moves at its speed, halfway across at the movement's middle.
    #[test]
    fn the_walk_through_head_walks_at_its_speed() {
        for speed in [0.3, 0.9, 1.6] {
            let scenario = Scenario::WalkThrough {
                head_offset: 0.2,
                gaze: Gaze::Away,
                head_speed: speed,
            };
            let plan = ScenarioPlan::new(scenario, 3.0, &line(), 0.03);
            let (a, b) = (plan.head_pose(1.45), plan.head_pose(1.55));
            assert!(
                ((b.position - a.position).norm() - 0.1 * speed).abs() < 1e-12,
                "{speed}"
            );
            let centre = plan.head_pose(1.5).position;
            let (from, to) = (plan.head_pose(0.0).position, plan.head_pose(3.0).position);
            assert!(((from + to) / 2.0 - centre).norm() < 1e-12);
        }
        let fast = Scenario::WalkThrough {
            head_offset: 0.2,
            gaze: Gaze::Away,
            head_speed: 3.5,
        };
        assert!(
            fast.validate()
                .unwrap_err()
                .contains("head-speed = 3.5 m/s is outside (0, 3]")
        );
    }
}
