//! The connection to a Franka arm over franka-rs: connecting (FCI v10 for the FR3, v5 for the Panda),
//! checking the model the robot serves against tact's, the joint motion to a start pose, and the torque
//! loop with tact's cycle in its callback. Every failure is a [`LinkError`] that says what was expected.

use franka::{
    ControllerMode, FciVersion, FrankaError, JointPositions, MAX_CUTOFF_FREQUENCY, RealtimeConfig,
    Robot, RobotOptions, Torques, VersionPolicy,
};
use tact_control::Controller;
use tact_robot::RobotModel;

use crate::cycle::{DOF, TorqueCycle};
use crate::model_check::{self, Tolerances};

/// Which Franka arm, and so which protocol version it speaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arm {
    /// Franka Research 3: FCI v10, serves its URDF.
    Fr3,
    /// Franka Emika Robot (Panda): FCI v5, serves no URDF.
    Panda,
}

impl Arm {
    /// The FCI version the arm speaks.
    pub fn fci(self) -> FciVersion {
        match self {
            Arm::Fr3 => FciVersion::V10,
            Arm::Panda => FciVersion::V5,
        }
    }

    /// The protocol version number.
    pub fn version(self) -> u16 {
        match self {
            Arm::Fr3 => 10,
            Arm::Panda => 5,
        }
    }

    /// Whether the arm serves its model (a URDF) for tact to check.
    pub fn serves_model(self) -> bool {
        self == Arm::Fr3
    }

    /// The arm's name, as tact's robots are named.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Fr3 => "fr3",
            Arm::Panda => "panda",
        }
    }
}

/// Why the link refused or ended a run.
#[derive(Debug, thiserror::Error)]
pub enum LinkError {
    /// Nothing answered at the address.
    #[error(
        "no robot answered at {address} (expected a Franka's FCI on TCP port 1337, or ADDR:PORT): {detail}"
    )]
    Unreachable { address: String, detail: String },
    /// Something answered and refused the connection.
    #[error(
        "the connection to {address} was refused (nothing listens on its FCI port, TCP 1337 unless \
         ADDR:PORT; on a real arm, enable FCI in Desk): {detail}"
    )]
    Refused { address: String, detail: String },
    /// The robot speaks another protocol version than the arm named.
    #[error(
        "the robot at {address} speaks FCI version {served}, the {arm} expects version {expected} \
         (--robot fr3 for an FCI v10 arm, --robot panda for FCI v5)"
    )]
    Version {
        address: String,
        arm: &'static str,
        expected: u16,
        served: u16,
    },
    /// The robot's served model is not the one tact controls with.
    #[error(
        "the robot serves another model than tact's {ours} ({} differences beyond the tolerances):\n  {}",
        differences.len(),
        differences.join("\n  ")
    )]
    Model {
        ours: String,
        differences: Vec<String>,
    },
    /// The arm serves no model (the Panda over FCI v5), and the run was not told to go on unchecked.
    #[error(
        "the {arm} (FCI v5) serves no model, so tact cannot check that the arm's kinematics and \
         inertias are those of the model it controls with ({model}); checked are only the protocol \
         version, the start pose within the model's joint ranges and its distance from the arm. Run \
         with --unchecked-model (SessionSettings::unchecked_model) if the arm is a stock {arm} with \
         nothing mounted beyond what the model and --payload hold"
    )]
    ModelNotServed { arm: &'static str, model: String },
    /// The served URDF could not be read.
    #[error("the robot's served URDF could not be read: {0}")]
    ServedUrdf(String),
    /// The arm is too far from the skill's start pose for the joint motion the link makes.
    #[error(
        "the arm is {distance:.3} rad from the skill's start pose at joint {joint} (q = {at:.3}, start \
         {start:.3}); at most {allowed:.3} rad is moved to automatically (--max-approach), move the arm \
         nearer first"
    )]
    StartTooFar {
        joint: usize,
        distance: f64,
        at: f64,
        start: f64,
        allowed: f64,
    },
    /// The start pose lies outside the arm's joint range.
    #[error(
        "the skill's start pose puts joint {joint} at {start:.4} rad, outside the arm's range [{lower:.4}, \
         {upper:.4}]"
    )]
    StartOutOfRange {
        joint: usize,
        start: f64,
        lower: f64,
        upper: f64,
    },
    /// The robot ended a motion (a reflex, a violated limit or communication constraint, a lost
    /// connection): the robot stops the arm itself. `errors` are the robot's names of the reflexes
    /// (libfranka's), `expected` says what each of them expected.
    #[error(
        "the robot ended the {what}: {detail}{}; the arm is stopped (robot mode after: {mode})",
        expected.iter().map(|e| format!("\n  {e}")).collect::<String>()
    )]
    Robot {
        what: &'static str,
        detail: String,
        errors: Vec<&'static str>,
        expected: Vec<String>,
        mode: String,
    },
    /// The robot ended the torque-controlled run after it had started: `error` says why (a
    /// [`LinkError::Robot`]), `run` holds the cycles recorded until then (the commands sent, the
    /// counts, the metrics of the part run).
    #[error(
        "{error}\n  the run ended after {} cycles ({:.3} s of control); the cycles until then are \
         recorded",
        run.counts.cycles,
        run.controller_s
    )]
    Ended {
        error: Box<LinkError>,
        run: Box<crate::session::RobotRun>,
    },
    /// Another franka-rs failure.
    #[error("franka-rs: {0}")]
    Franka(String),
}

/// The real-time policy: franka-rs's `FRANKA_REALTIME` convention (`ignore` for a simulator or a
/// machine without a real-time kernel; anything else, or unset, enforces it as on a real arm).
pub fn realtime_from_env() -> RealtimeConfig {
    match std::env::var("FRANKA_REALTIME").as_deref() {
        Ok("ignore") => RealtimeConfig::Ignore,
        _ => RealtimeConfig::Enforce,
    }
}

/// What the model check found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelCheck {
    /// The served URDF agrees with tact's model within [`Tolerances::default`].
    Agrees { served_bytes: usize },
    /// The arm serves no model (FCI v5): nothing to check.
    NotServed,
}

/// A connected arm.
#[derive(Debug)]
pub struct Link {
    robot: Robot,
    arm: Arm,
    address: String,
}

fn connect_error(address: &str, arm: Arm, e: FrankaError) -> LinkError {
    match e {
        FrankaError::IncompatibleVersion { server_version, .. } => LinkError::Version {
            address: address.into(),
            arm: arm.name(),
            expected: arm.version(),
            served: server_version,
        },
        FrankaError::Network(detail) if detail.contains("refused") => LinkError::Refused {
            address: address.into(),
            detail,
        },
        FrankaError::Network(detail) => LinkError::Unreachable {
            address: address.into(),
            detail,
        },
        other => LinkError::Franka(other.to_string()),
    }
}

impl Link {
    /// Connects to the `arm` at `address` (host, or host:port), speaking exactly its protocol version.
    pub fn connect(address: &str, arm: Arm, realtime: RealtimeConfig) -> Result<Self, LinkError> {
        let options = RobotOptions::new(realtime).with_version(VersionPolicy::Exact(arm.fci()));
        let robot =
            Robot::with_options(address, options).map_err(|e| connect_error(address, arm, e))?;
        Ok(Self {
            robot,
            arm,
            address: address.into(),
        })
    }

    /// The arm.
    pub fn arm(&self) -> Arm {
        self.arm
    }

    /// The address connected to.
    pub fn address(&self) -> &str {
        &self.address
    }

    /// The robot server's version.
    pub fn server_version(&self) -> u16 {
        self.robot.server_version()
    }

    /// The URDF the robot serves (FCI v10), `None` on FCI v5.
    pub fn served_urdf(&self) -> Result<Option<String>, LinkError> {
        match self.robot.fci_version() {
            FciVersion::V5 => Ok(None),
            FciVersion::V10 => self
                .robot
                .robot_model()
                .map(Some)
                .map_err(|e| LinkError::Franka(e.to_string())),
        }
    }

    /// Compares the robot's served model with `ours` and refuses, naming each difference, when they
    /// differ beyond [`Tolerances::default`].
    pub fn check_model(&self, ours: &RobotModel) -> Result<ModelCheck, LinkError> {
        let Some(text) = self.served_urdf()? else {
            return Ok(ModelCheck::NotServed);
        };
        check_served(&text, ours)?;
        Ok(ModelCheck::Agrees {
            served_bytes: text.len(),
        })
    }

    /// The measured joint positions.
    pub fn joint_positions(&self) -> Result<[f64; DOF], LinkError> {
        self.robot
            .read_once()
            .map(|s| s.q)
            .map_err(|e| LinkError::Franka(e.to_string()))
    }

    /// The measured joint velocities [rad/s] and the robot's mode.
    pub fn joint_velocities(&self) -> Result<([f64; DOF], String), LinkError> {
        self.robot
            .read_once()
            .map(|s| (s.dq, format!("{:?}", s.robot_mode)))
            .map_err(|e| LinkError::Franka(e.to_string()))
    }

    fn robot_error(&self, what: &'static str, e: FrankaError) -> LinkError {
        let mode = match self.robot.read_once() {
            Ok(s) => format!("{:?}", s.robot_mode),
            Err(e) => format!("unknown: {e}"),
        };
        let errors = match &e {
            FrankaError::Control(c) => c.last_motion_errors.names(),
            _ => Vec::new(),
        };
        LinkError::Robot {
            what,
            detail: e.to_string(),
            expected: errors.iter().map(|name| expectation(name)).collect(),
            errors,
            mode,
        }
    }

    /// Moves the arm to `goal` with a joint position motion (the robot's joint impedance tracking a
    /// smooth profile: zero velocity and acceleration at both ends, at most `speed` rad/s at any joint).
    /// Returns the motion's duration \[s\].
    pub fn move_to(&self, goal: &[f64; DOF], speed: f64) -> Result<f64, LinkError> {
        let start = self
            .robot
            .read_once()
            .map_err(|e| LinkError::Franka(e.to_string()))?
            .q_d;
        let profile = JointMotion::new(start, *goal, speed);
        let mut time = 0.0;
        self.robot
            .control_joint_positions(
                |_, period| {
                    time += period.as_secs_f64();
                    let mut out = JointPositions::new(profile.at(time));
                    out.motion_finished = time >= profile.duration;
                    out
                },
                ControllerMode::JointImpedance,
                false,
                MAX_CUTOFF_FREQUENCY,
            )
            .map_err(|e| self.robot_error("joint motion to the start pose", e))?;
        Ok(profile.duration)
    }

    /// Runs `cycle` in the robot's torque loop until `done` says so (asked after every cycle with the
    /// cycle's state) or the robot ends the motion. franka-rs's own rate limiter and filter are off: the
    /// cycle keeps the rate limit itself, before the robot's check.
    pub fn run_torque<C: Controller>(
        &self,
        cycle: &mut TorqueCycle<C>,
        mut done: impl FnMut(&TorqueCycle<C>) -> bool,
    ) -> Result<(), LinkError> {
        self.robot
            .control_torques(
                |state, period| {
                    let command = cycle.step(period.as_secs_f64(), &state.q, &state.dq);
                    let mut out = Torques::new(command);
                    out.motion_finished = done(cycle);
                    out
                },
                false,
                MAX_CUTOFF_FREQUENCY,
            )
            .map_err(|e| self.robot_error("torque-controlled run", e))
    }

    /// Stops any motion (best effort, for a run abandoned between motions).
    pub fn stop(&self) {
        let _ = self.robot.stop();
    }
}

/// What the robot expected when it raised the reflex `name` (libfranka's error name), in a line
/// that names it.
pub fn expectation(name: &str) -> String {
    let expected = match name {
        "communication_constraints_violation" => {
            "a command answering each state within its 1 ms cycle (the robot stops after 20 cycles \
             lost in a row: the control computer was late, or the network lost them)"
        }
        "controller_torque_discontinuity" => {
            "commanded torques changing by at most 1000 N·m/s (the torque-rate limit)"
        }
        "tau_J_range_violation" => "commanded joint torques within the joints' torque ranges",
        "joint_velocity_violation" => {
            "joint velocities within the arm's limits (on the FR3 they depend on the joint positions)"
        }
        "cartesian_velocity_violation" => "the end effector slower than its Cartesian limit",
        "joint_position_limits_violation" => "joint positions within the joints' ranges",
        "cartesian_position_limits_violation" => "the end effector within its workspace",
        "self_collision_avoidance_violation" => "the arm's links clear of each other",
        "joint_reflex" | "cartesian_reflex" => {
            "external torques and forces below the collision thresholds (the arm touched something)"
        }
        "power_limit_violation" => "the arm's power within its limit",
        "instability_detected" => "a stable closed loop (the arm oscillated)",
        _ => "what Franka's documentation of the error states",
    };
    format!("{name}: the robot expected {expected}")
}

/// `text` (a robot's served URDF) against `ours`: refused, naming each difference, beyond the default
/// tolerances.
pub fn check_served(text: &str, ours: &RobotModel) -> Result<(), LinkError> {
    let served =
        model_check::served_model(text).map_err(|e| LinkError::ServedUrdf(e.to_string()))?;
    let differences = model_check::differences(&served, ours, &Tolerances::default());
    if differences.is_empty() {
        Ok(())
    } else {
        Err(LinkError::Model {
            ours: ours.name().to_string(),
            differences,
        })
    }
}

/// Checks that the joint motion from `at` to `start` is one the link makes: `start` within the
/// model's joint ranges, and no joint farther than `allowed` \[rad\].
pub fn check_start(
    model: &RobotModel,
    at: &[f64; DOF],
    start: &[f64],
    allowed: f64,
) -> Result<f64, LinkError> {
    for (i, (s, l)) in start.iter().zip(model.limits()).enumerate() {
        if *s < l.position_lower || *s > l.position_upper {
            return Err(LinkError::StartOutOfRange {
                joint: i + 1,
                start: *s,
                lower: l.position_lower,
                upper: l.position_upper,
            });
        }
    }
    let (joint, distance) = at
        .iter()
        .zip(start)
        .map(|(a, s)| (a - s).abs())
        .enumerate()
        .fold(
            (0, 0.0f64),
            |best, (i, d)| if d > best.1 { (i, d) } else { best },
        );
    if distance > allowed {
        return Err(LinkError::StartTooFar {
            joint: joint + 1,
            distance,
            at: at[joint],
            start: start[joint],
            allowed,
        });
    }
    Ok(distance)
}

/// A joint motion between two poses: each joint follows s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ of the way over the
/// same duration, zero velocity and acceleration at both ends; the duration makes the fastest joint's
/// peak speed (15/8 of its mean) `speed`, at least 0.5 s.
#[derive(Debug, Clone, Copy)]
pub struct JointMotion {
    from: [f64; DOF],
    to: [f64; DOF],
    /// \[s\]
    pub duration: f64,
}

impl JointMotion {
    /// The motion from `from` to `to`, its fastest joint at most `speed` rad/s.
    pub fn new(from: [f64; DOF], to: [f64; DOF], speed: f64) -> Self {
        let longest = from
            .iter()
            .zip(&to)
            .map(|(a, b)| (b - a).abs())
            .fold(0.0, f64::max);
        let duration = (15.0 / 8.0 * longest / speed.max(1e-3)).max(0.5);
        Self { from, to, duration }
    }

    /// The joint positions at `time` \[s\] from the start.
    pub fn at(&self, time: f64) -> [f64; DOF] {
        let tau = (time / self.duration).clamp(0.0, 1.0);
        let s = tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        std::array::from_fn(|i| self.from[i] + s * (self.to[i] - self.from[i]))
    }
}
