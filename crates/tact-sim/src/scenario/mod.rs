//! Scenarios: where the user's head is, where it looks, whether and how the motion capture sees it, and
//! what pushes the tool. Head placement is defined relative to the undisturbed path of the same task,
//! controller and seed, so a scenario means the same thing for every controller.
//!
//! | module | concept |
//! | --- | --- |
//! | [`spec`] | [`ScenarioSpec`], the general description a scenario file writes |
//! | [`file`](mod@file) | scenario files (TOML): reading them, errors naming the file, line and key |
//! | [`plan`] | [`ScenarioPlan`], a description made concrete on a task's undisturbed path |
//! | here | the named presets ([`Scenario`]), each a particular description |
pub mod file;
pub mod plan;
pub mod spec;

pub use file::{ScenarioFile, ScenarioFileError, read_params};
pub use plan::ScenarioPlan;
pub use spec::{
    Approach, ApproachLine, Dropout, GazeSpec, Head, PayloadSpec, Push, ScenarioSpec, SpecError,
    Stand, Times, Tracking, Walk, Waypoint,
};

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
/// Default distance of the walk-through's line from the path's midpoint \[m\].
pub const DEFAULT_WALK_OFFSET: f64 = 0.2;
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
                head_offset: DEFAULT_WALK_OFFSET,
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

    /// The scenario as a general description: what [`ScenarioPlan::new`] makes concrete and what its
    /// shipped file (`scenarios/<name>.toml`) reads as.
    pub fn spec(&self) -> ScenarioSpec {
        let toward = |g: Gaze, away: GazeSpec| match g {
            Gaze::Toward => GazeSpec::TowardPath,
            Gaze::Away => away,
        };
        match *self {
            Scenario::None => ScenarioSpec::default(),
            Scenario::Intrude {
                head_at,
                head_offset,
                gaze,
            } => ScenarioSpec {
                head: Head::Stand(Stand {
                    at: head_at,
                    offset: head_offset,
                }),
                gaze: Some(toward(gaze, GazeSpec::AwayFromPath)),
                ..ScenarioSpec::default()
            },
            Scenario::WalkThrough {
                head_offset,
                gaze,
                head_speed,
            } => ScenarioSpec {
                head: Head::Walk(Walk {
                    at: 0.5,
                    offset: head_offset,
                    speed: head_speed,
                    length: WALK_LENGTH,
                    direction: [0.0, -1.0, 0.0],
                }),
                gaze: Some(toward(gaze, GazeSpec::AlongWalk)),
                ..ScenarioSpec::default()
            },
            Scenario::Push { force, direction } => ScenarioSpec {
                pushes: vec![Push {
                    force,
                    direction: match direction {
                        PushDirection::Parallel => [0.0, 1.0, 0.0],
                        PushDirection::Vertical => [0.0, 0.0, 1.0],
                    },
                    from: 0.25,
                    to: 0.75,
                }],
                ..ScenarioSpec::default()
            },
            Scenario::TrackingDropout { start, duration } => {
                let mut spec = Scenario::preset("early-inattentive")
                    .unwrap_or(Scenario::None)
                    .spec();
                spec.tracking.dropouts = vec![Dropout { start, duration }];
                spec
            }
        }
    }

    /// The preset a description is, if it is one (the inverse of [`Self::spec`]).
    pub fn from_spec(spec: &ScenarioSpec) -> Option<Self> {
        let candidate = match (&spec.head, spec.gaze, spec.pushes.as_slice()) {
            (Head::Absent, _, []) => Scenario::None,
            (Head::Absent, _, [p]) => Scenario::Push {
                force: p.force,
                direction: if p.direction == [0.0, 0.0, 1.0] {
                    PushDirection::Vertical
                } else {
                    PushDirection::Parallel
                },
            },
            (Head::Stand(s), Some(g), []) => {
                let gaze = if g == GazeSpec::TowardPath {
                    Gaze::Toward
                } else {
                    Gaze::Away
                };
                match spec.tracking.dropouts.as_slice() {
                    [d] => Scenario::TrackingDropout {
                        start: d.start,
                        duration: d.duration,
                    },
                    _ => Scenario::Intrude {
                        head_at: s.at,
                        head_offset: s.offset,
                        gaze,
                    },
                }
            }
            (Head::Walk(w), Some(g), []) => Scenario::WalkThrough {
                head_offset: w.offset,
                gaze: if g == GazeSpec::TowardPath {
                    Gaze::Toward
                } else {
                    Gaze::Away
                },
                head_speed: w.speed,
            },
            _ => return None,
        };
        (candidate.spec() == *spec).then_some(candidate)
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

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
