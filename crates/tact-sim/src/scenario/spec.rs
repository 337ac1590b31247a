//! The general description of a scenario, as a scenario file writes it (`scenarios/*.toml`): the head's
//! path, its gaze, pushes on the tool and motion-capture faults, its times in the task's phase or in
//! seconds. The presets ([`super::Scenario`]) are particular descriptions ([`super::Scenario::spec`]).
use serde::{Deserialize, Serialize};

/// In which unit the description's times are.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Times {
    /// Fractions of the movement's nominal duration (`0.5`: halfway through the nominal movement); a
    /// placement on the path (`head.stand.at`, `head.walk.at`) is a fraction of the undisturbed path.
    #[default]
    Phase,
    /// Seconds of sim time from the start of the run.
    Seconds,
}

/// Where the head is.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Head {
    /// Nobody near: the head is tracked 3 m behind the robot, looking away from it.
    #[default]
    Absent,
    /// Standing beside the undisturbed path.
    Stand(Stand),
    /// Walking on a straight line past the path.
    Walk(Walk),
    /// Walking toward the path from a start outside it, then past it or stopping.
    Approach(Approach),
    /// Through timed points in the world frame, straight between them, held before the first and after
    /// the last.
    Waypoints(Vec<Waypoint>),
}

/// The head standing `offset` metres beside the undisturbed path's point at `at`, horizontally on the
/// side away from the robot's base, at the path's height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Stand {
    pub at: f64,
    #[serde(default = "default_offset")]
    pub offset: f64,
}

/// The head walking `length` metres at `speed` along `direction` (horizontal), on a line that passes
/// `offset` metres beside the undisturbed path's point at `at` and halfway along it at `at`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Walk {
    #[serde(default = "half")]
    pub at: f64,
    #[serde(default = "default_walk_offset")]
    pub offset: f64,
    #[serde(default = "default_speed")]
    pub speed: f64,
    #[serde(default = "default_length")]
    pub length: f64,
    #[serde(default = "default_direction")]
    pub direction: [f64; 3],
}

/// How an approaching head's line runs, horizontally.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ApproachLine {
    /// Along a fixed direction of the world (its horizontal part).
    World([f64; 3]),
    /// Against the undisturbed path's direction of travel at the point: head-on toward the arm that
    /// comes along the path.
    AgainstPath,
    /// From outside the path toward the robot's base, square to the path (reaching in).
    TowardRobot,
}

/// The head walking at `speed` on a horizontal line `along`, at the path's height, whose point nearest
/// the undisturbed path's point at `at` lies `offset` metres from it (on the side away from the robot's
/// base; along the path for a line toward the robot). The walk starts `start` metres before that
/// nearest point and ends `beyond` metres past it (0: the head stops there; negative: it stops that far
/// short of it), standing before and after.
/// It reaches the nearest point at `at` (as a time) when it can: a walk that would have to start before
/// the run starts at t = 0 from its start point and arrives later, so that the head is `start` metres
/// up the line at t = 0 whatever its speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Approach {
    pub at: f64,
    #[serde(default)]
    pub offset: f64,
    #[serde(default = "default_speed")]
    pub speed: f64,
    pub start: f64,
    #[serde(default)]
    pub beyond: f64,
    pub along: ApproachLine,
}

/// The head at `position` (world frame \[m\]) at time `t`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Waypoint {
    pub t: f64,
    pub position: [f64; 3],
}

/// Where the head looks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GazeSpec {
    /// At the path's point the head is placed by (attentive); a standing or walking head only.
    TowardPath,
    /// Straight away from that point (inattentive); a standing head only.
    AwayFromPath,
    /// Along its walk: a walking head's direction, or the current leg of its waypoints.
    AlongWalk,
    /// At a point of the world \[m\].
    TowardPoint([f64; 3]),
    /// Along a fixed direction of the world.
    Fixed([f64; 3]),
}

/// A constant force of `force` newtons at the tool along `direction` (world frame, normalised) from
/// `from` to `to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Push {
    pub force: f64,
    pub direction: [f64; 3],
    pub from: f64,
    pub to: f64,
}

/// The motion capture loses the head from `start` for `duration`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Dropout {
    pub start: f64,
    pub duration: f64,
}

/// Motion-capture faults (docs/method.md §6). The random ones are drawn per frame from the run's seed,
/// and act on the frames captured within `window` (default: the whole run).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct Tracking {
    /// Intervals without any frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub dropouts: Vec<Dropout>,
    /// Probability that a frame is lost, in [0, 1].
    #[serde(default)]
    pub loss: f64,
    /// Delay from capture to delivery \[s\], in [0, 1], replacing the run's (`--latency`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latency: Option<f64>,
    /// Each frame is delivered a further uniform [0, this) later \[s\], in [0, 1]: frames may overtake.
    #[serde(default)]
    pub latency_jitter: f64,
    /// Probability that a frame is held back and delivered after the next one, in [0, 1].
    #[serde(default)]
    pub out_of_order: f64,
    /// Probability that a frame carries the time stamp of the frame before it, in [0, 1].
    #[serde(default)]
    pub duplicates: f64,
    /// Probability that a frame's position is NaN, in [0, 1].
    #[serde(default)]
    pub nan_poses: f64,
    /// Probability that a frame's position is off by `jump-size` in a random horizontal direction (one
    /// frame; the next is right again), in [0, 1].
    #[serde(default)]
    pub jumps: f64,
    /// \[m\], in [0, 10]. Default 1.
    #[serde(default = "default_jump_size")]
    pub jump_size: f64,
    /// `[from, to]`: when the random faults act. Default: the whole run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<[f64; 2]>,
}

impl Default for Tracking {
    fn default() -> Self {
        Self {
            dropouts: Vec::new(),
            loss: 0.0,
            latency: None,
            latency_jitter: 0.0,
            out_of_order: 0.0,
            duplicates: 0.0,
            nan_poses: 0.0,
            jumps: 0.0,
            jump_size: default_jump_size(),
            window: None,
        }
    }
}

impl Tracking {
    /// Whether any random fault (not the dropouts) is on.
    pub fn has_random_faults(&self) -> bool {
        self.loss > 0.0
            || self.latency.is_some()
            || self.latency_jitter > 0.0
            || self.out_of_order > 0.0
            || self.duplicates > 0.0
            || self.nan_poses > 0.0
            || self.jumps > 0.0
    }
}

/// A scenario: the head, its gaze, the pushes and the tracking faults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct ScenarioSpec {
    #[serde(default)]
    pub times: Times,
    #[serde(default)]
    pub head: Head,
    /// Default: away from the path for a standing head, along the walk for a walking one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gaze: Option<GazeSpec>,
    #[serde(default, rename = "push", skip_serializing_if = "Vec::is_empty")]
    pub pushes: Vec<Push>,
    #[serde(default)]
    pub tracking: Tracking,
    /// The load the controllers are told the tool carries, replacing the task's own declaration
    /// ([`crate::run::TaskSetup::payload`]); the simulated object stays the task's. `tact simulate` applies
    /// it (as `--payload` does); a study refuses a scenario with one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub payload: Option<PayloadSpec>,
    /// The controller's parameters beyond its defaults (`[controller]`): a partial tree of the
    /// parameters' one schema ([`tact_control::schema`]), as `tact simulate --params` reads it and
    /// Python's keywords give it. `tact simulate` applies it; a study refuses a scenario with one.
    #[serde(default, skip_serializing_if = "serde_json::Map::is_empty")]
    pub controller: serde_json::Map<String, serde_json::Value>,
}

/// A declared payload as a scenario file writes it (`[payload]`): `mass` \[kg\], `com` in the tool link's
/// frame \[m\] (default the link's origin) and optionally the principal moments `inertia` along the
/// tool link's axes [kg·m²] (default none: a point mass).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub struct PayloadSpec {
    pub mass: f64,
    #[serde(default)]
    pub com: [f64; 3],
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<[f64; 3]>,
}

impl PayloadSpec {
    /// The payload it declares.
    pub fn payload(&self) -> tact_robot::Payload {
        match self.inertia {
            Some(i) => tact_robot::Payload::with_principal_inertia(self.mass, self.com, i),
            None => tact_robot::Payload::point(self.mass, self.com),
        }
    }
}

fn default_offset() -> f64 {
    super::DEFAULT_OFFSET
}
fn default_walk_offset() -> f64 {
    super::DEFAULT_WALK_OFFSET
}
fn half() -> f64 {
    0.5
}
fn default_speed() -> f64 {
    super::DEFAULT_HEAD_SPEED
}
fn default_length() -> f64 {
    super::WALK_LENGTH
}
fn default_direction() -> [f64; 3] {
    [0.0, -1.0, 0.0]
}
fn default_jump_size() -> f64 {
    1.0
}

/// A value out of its range: the key (dotted, as the file spells it: `tracking.loss`, `push[1].force`)
/// and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    pub key: String,
    pub message: String,
}

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

impl std::error::Error for SpecError {}

/// The longest time a description may name: the run stops at 4 nominal durations (phase), or a minute.
const MAX_PHASE: f64 = 4.0;
const MAX_SECONDS: f64 = 60.0;

struct Check {
    times: Times,
}

impl Check {
    fn err(key: String, message: String) -> Result<(), SpecError> {
        Err(SpecError { key, message })
    }

    fn range(&self, key: String, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), SpecError> {
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Self::err(key, format!("{v}{unit} is outside [{lo}, {hi}]"))
        }
    }

    fn time(&self, key: String, v: f64) -> Result<(), SpecError> {
        match self.times {
            Times::Phase => self.range(key, v, 0.0, MAX_PHASE, " (phase)"),
            Times::Seconds => self.range(key, v, 0.0, MAX_SECONDS, " s"),
        }
    }

    /// A placement on the undisturbed path: a fraction of it, or a time within it.
    fn placement(&self, key: String, v: f64) -> Result<(), SpecError> {
        match self.times {
            Times::Phase => self.range(key, v, 0.0, 1.0, " (phase)"),
            Times::Seconds => self.range(key, v, 0.0, MAX_SECONDS, " s"),
        }
    }

    fn vector(&self, key: String, v: &[f64; 3], bound: f64) -> Result<(), SpecError> {
        if v.iter().all(|c| c.is_finite() && c.abs() <= bound) {
            Ok(())
        } else {
            Self::err(
                key,
                format!("{v:?} has a coordinate that is not a number within ±{bound}"),
            )
        }
    }

    fn direction(&self, key: String, v: &[f64; 3]) -> Result<(), SpecError> {
        self.vector(key.clone(), v, 1e3)?;
        if v.iter().map(|c| c * c).sum::<f64>().sqrt() < 1e-9 {
            return Self::err(key, format!("{v:?} is not a direction (zero length)"));
        }
        Ok(())
    }

    fn probability(&self, key: &str, v: f64) -> Result<(), SpecError> {
        self.range(format!("tracking.{key}"), v, 0.0, 1.0, "")
    }
}

impl ScenarioSpec {
    /// Checks every value's range and that the gaze fits the head; the error names the key.
    pub fn validate(&self) -> Result<(), SpecError> {
        let c = Check { times: self.times };
        match &self.head {
            Head::Absent => {}
            Head::Stand(s) => {
                c.placement("head.stand.at".into(), s.at)?;
                c.range("head.stand.offset".into(), s.offset, 0.0, 3.0, " m")?;
            }
            Head::Walk(w) => {
                c.placement("head.walk.at".into(), w.at)?;
                c.range("head.walk.offset".into(), w.offset, 0.0, 3.0, " m")?;
                if !(w.speed.is_finite() && w.speed > 0.0 && w.speed <= 3.0) {
                    return Check::err(
                        "head.walk.speed".into(),
                        format!("{} m/s is outside (0, 3]", w.speed),
                    );
                }
                c.range("head.walk.length".into(), w.length, 0.0, 10.0, " m")?;
                c.direction("head.walk.direction".into(), &w.direction)?;
                if w.direction[0].hypot(w.direction[1]) < 1e-9 {
                    return Check::err(
                        "head.walk.direction".into(),
                        format!("{:?} is vertical; a walk is horizontal", w.direction),
                    );
                }
            }
            Head::Approach(a) => {
                c.placement("head.approach.at".into(), a.at)?;
                c.range("head.approach.offset".into(), a.offset, -3.0, 3.0, " m")?;
                if !(a.speed.is_finite() && a.speed > 0.0 && a.speed <= 3.0) {
                    return Check::err(
                        "head.approach.speed".into(),
                        format!("{} m/s is outside (0, 3]", a.speed),
                    );
                }
                c.range("head.approach.start".into(), a.start, 0.0, 10.0, " m")?;
                c.range("head.approach.beyond".into(), a.beyond, -10.0, 10.0, " m")?;
                if a.start + a.beyond < 0.0 {
                    return Check::err(
                        "head.approach.beyond".into(),
                        format!(
                            "{} m stops before the walk's start ({} m before the nearest point)",
                            a.beyond, a.start
                        ),
                    );
                }
                if let ApproachLine::World(d) = a.along {
                    c.direction("head.approach.along".into(), &d)?;
                    if d[0].hypot(d[1]) < 1e-9 {
                        return Check::err(
                            "head.approach.along".into(),
                            format!("{d:?} is vertical; an approach is horizontal"),
                        );
                    }
                }
            }
            Head::Waypoints(points) => {
                if points.is_empty() {
                    return Check::err("head.waypoints".into(), "no waypoint given".into());
                }
                let mut last = f64::NEG_INFINITY;
                for (i, p) in points.iter().enumerate() {
                    c.time(format!("head.waypoints[{i}].t"), p.t)?;
                    if p.t <= last {
                        return Check::err(
                            format!("head.waypoints[{i}].t"),
                            format!("{} is not after the waypoint before it ({last})", p.t),
                        );
                    }
                    last = p.t;
                    c.vector(format!("head.waypoints[{i}].position"), &p.position, 10.0)?;
                }
            }
        }
        if let Some(g) = &self.gaze {
            let fits = match g {
                GazeSpec::TowardPath => matches!(
                    self.head,
                    Head::Stand(_) | Head::Walk(_) | Head::Approach(_)
                ),
                GazeSpec::AwayFromPath => matches!(self.head, Head::Stand(_)),
                GazeSpec::AlongWalk => matches!(
                    self.head,
                    Head::Walk(_) | Head::Waypoints(_) | Head::Approach(_)
                ),
                GazeSpec::TowardPoint(p) => {
                    c.vector("gaze.toward-point".into(), p, 10.0)?;
                    true
                }
                GazeSpec::Fixed(d) => {
                    c.direction("gaze.fixed".into(), d)?;
                    true
                }
            };
            if !fits {
                return Check::err(
                    "gaze".into(),
                    format!(
                        "`{}` does not apply to a head that is {}",
                        gaze_name(g),
                        head_name(&self.head)
                    ),
                );
            }
        }
        for (i, p) in self.pushes.iter().enumerate() {
            c.range(format!("push[{i}].force"), p.force, 0.0, 200.0, " N")?;
            c.direction(format!("push[{i}].direction"), &p.direction)?;
            c.time(format!("push[{i}].from"), p.from)?;
            c.time(format!("push[{i}].to"), p.to)?;
            if p.to < p.from {
                return Check::err(
                    format!("push[{i}].to"),
                    format!("{} is before `from` ({})", p.to, p.from),
                );
            }
        }
        let t = &self.tracking;
        for (i, d) in t.dropouts.iter().enumerate() {
            c.time(format!("tracking.dropouts[{i}].start"), d.start)?;
            c.time(format!("tracking.dropouts[{i}].duration"), d.duration)?;
        }
        c.probability("loss", t.loss)?;
        if let Some(l) = t.latency {
            c.range("tracking.latency".into(), l, 0.0, 1.0, " s")?;
        }
        c.range(
            "tracking.latency-jitter".into(),
            t.latency_jitter,
            0.0,
            1.0,
            " s",
        )?;
        c.probability("out-of-order", t.out_of_order)?;
        c.probability("duplicates", t.duplicates)?;
        c.probability("nan-poses", t.nan_poses)?;
        c.probability("jumps", t.jumps)?;
        c.range("tracking.jump-size".into(), t.jump_size, 0.0, 10.0, " m")?;
        if let Some(p) = &self.payload {
            p.payload().validate().map_err(|message| SpecError {
                key: "payload".into(),
                message,
            })?;
        }
        if let Some([from, to]) = t.window {
            c.time("tracking.window".into(), from)?;
            c.time("tracking.window".into(), to)?;
            if to < from {
                return Check::err(
                    "tracking.window".into(),
                    format!("[{from}, {to}] ends before it starts"),
                );
            }
        }
        Ok(())
    }

    /// What kind of scenario it is, for messages: the head's kind, and whether it pushes or has faults.
    pub fn kind(&self) -> String {
        let mut parts = vec![head_name(&self.head)];
        if !self.pushes.is_empty() {
            parts.push("pushed");
        }
        if !self.tracking.dropouts.is_empty() || self.tracking.has_random_faults() {
            parts.push("tracking faults");
        }
        parts.join(", ")
    }
}

fn head_name(h: &Head) -> &'static str {
    match h {
        Head::Absent => "absent",
        Head::Stand(_) => "standing",
        Head::Walk(_) => "walking",
        Head::Approach(_) => "approaching",
        Head::Waypoints(_) => "on waypoints",
    }
}

fn gaze_name(g: &GazeSpec) -> &'static str {
    match g {
        GazeSpec::TowardPath => "toward-path",
        GazeSpec::AwayFromPath => "away-from-path",
        GazeSpec::AlongWalk => "along-walk",
        GazeSpec::TowardPoint(_) => "toward-point",
        GazeSpec::Fixed(_) => "fixed",
    }
}
