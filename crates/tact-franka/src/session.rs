//! One movement on the robot, from a connected [`Link`]: the checks (the served model, the start pose),
//! the joint motion to the start, the torque-controlled run with the scenario's head beside it, and the
//! run as tact-sim's result.
use std::sync::Arc;
use std::time::Instant;

use tact_control::Controller;
use tact_sim::mocap::MocapSettings;
use tact_sim::run::{ReferencePath, RunResult, RunSettings, TaskSetup};
use tact_sim::scenario::ScenarioPlan;

use crate::cycle::{CycleCounts, DOF, PERIOD, TorqueCycle};
use crate::head::{HeadFeed, ScenarioHead, SourceHead};
use crate::link::{Link, LinkError, ModelCheck, check_start};
use crate::slot::{HeadSlot, SharedClock};

/// How a movement is run on the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SessionSettings {
    /// The fastest joint's peak speed on the way to the start pose [rad/s]. Default 0.5.
    pub approach_speed: f64,
    /// The largest joint distance to the start pose moved automatically \[rad\]. Default 1.5.
    pub max_approach: f64,
    /// The simulated motion capture of the scenario's head (its rate, latency and jitter).
    pub mocap: MocapSettings,
    /// Seed of the motion capture's jitter and faults.
    pub seed: u64,
    /// Time run after the movement completes \[s\]. Default 0.5, as `tact simulate`.
    pub settle_time: f64,
    /// The run stops at this multiple of the nominal duration even if it has not completed. Default 4.
    pub max_time_factor: f64,
    /// The protective distance of the metrics \[m\] ([`RunSettings::protective_distance`]).
    pub protective_distance: f64,
    /// Run on an arm that serves no model (the Panda), whose model tact cannot check. Default false:
    /// such an arm is refused ([`LinkError::ModelNotServed`]).
    pub unchecked_model: bool,
}

impl Default for SessionSettings {
    fn default() -> Self {
        let run = RunSettings::default();
        Self {
            approach_speed: 0.5,
            max_approach: 1.5,
            mocap: run.mocap,
            seed: run.seed,
            settle_time: run.settle_time,
            max_time_factor: run.max_time_factor,
            protective_distance: run.protective_distance,
            unchecked_model: false,
        }
    }
}

/// What the checks before any motion found.
#[derive(Debug, Clone, PartialEq)]
pub struct Preflight {
    /// The robot server's protocol version.
    pub server_version: u16,
    /// The served model against tact's.
    pub model: ModelCheck,
    /// The arm's joint positions \[rad\].
    pub q: [f64; DOF],
    /// The largest joint distance to the start pose \[rad\].
    pub start_distance: f64,
}

/// A movement run on the robot.
#[derive(Debug, Clone)]
pub struct RobotRun {
    pub preflight: Preflight,
    /// The joint motion to the start pose's duration \[s\].
    pub approach_s: f64,
    /// The run as tact-sim's result (metrics and log).
    pub result: RunResult,
    /// The callback's counts: cycles, missed cycles, the rate limit's work.
    pub counts: CycleCounts,
    /// Controller time of the run \[s\] and the wall-clock time it took \[s\].
    pub controller_s: f64,
    pub wall_s: f64,
    /// Head samples the source published.
    pub head_samples: u64,
}

/// The checks before any motion: the served model against `setup`'s (an arm that serves none is
/// refused unless [`SessionSettings::unchecked_model`]), and the start pose reachable by the joint
/// motion the link makes ([`check_start`]). Commands nothing.
pub fn preflight(
    link: &Link,
    setup: &TaskSetup,
    settings: &SessionSettings,
) -> Result<Preflight, LinkError> {
    // The robot serves its own model, the bare arm: compared with tact's without the payload.
    let model = link.check_model(&setup.urdf_robot)?;
    if model == ModelCheck::NotServed && !settings.unchecked_model {
        return Err(LinkError::ModelNotServed {
            arm: link.arm().name(),
            model: setup.urdf_robot.name().to_string(),
        });
    }
    let q = link.joint_positions()?;
    let start_distance = check_start(&setup.robot, &q, &setup.q_start, settings.max_approach)?;
    Ok(Preflight {
        server_version: link.server_version(),
        model,
        q,
        start_distance,
    })
}

fn start_pose(setup: &TaskSetup) -> Result<[f64; DOF], LinkError> {
    setup.q_start.as_slice().try_into().map_err(|_| {
        LinkError::Franka(format!(
            "the set-up has {} joints, a Franka {DOF}",
            setup.q_start.len()
        ))
    })
}

/// Runs `controller` (built for `setup`) on the robot with the head of `feed` (`plan`'s, or a live
/// source's): [`preflight`], the joint motion to the start pose, then the torque loop until the
/// movement completed and `settle_time` passed (or the time limit). `reference` is the undisturbed
/// simulated run of the same task and controller, for the deviation and the task quality.
///
/// A failure before the torque loop started (a check, the joint motion) is returned as it is; one
/// that ends the torque loop (a reflex, a lost connection) as [`LinkError::Ended`], with the cycles
/// recorded until then.
pub fn run<C: Controller>(
    link: &Link,
    setup: &TaskSetup,
    controller: C,
    plan: &ScenarioPlan,
    feed: HeadFeed,
    reference: ReferencePath<'_>,
    settings: &SessionSettings,
) -> Result<RobotRun, LinkError> {
    let preflight = preflight(link, setup, settings)?;
    let start = start_pose(setup)?;
    let approach_s = link.move_to(&start, settings.approach_speed)?;
    let duration = setup.duration();
    let limit = settings.max_time_factor * duration + settings.settle_time;
    let capacity = (limit / PERIOD).ceil() as usize + 2;
    let slot = Arc::new(HeadSlot::new());
    let clock = Arc::new(SharedClock::new());
    // The robot compensates the gravity of its own model, the bare arm: the payload's weight stays in
    // the command (tact's model carries the payload, the robot's does not).
    let robot = Arc::clone(&setup.urdf_robot);
    let rate = setup.torque_rate_limit.unwrap_or(1000.0);
    let mut cycle = TorqueCycle::new(controller, robot, Arc::clone(&slot), rate, capacity)
        .with_clock(Arc::clone(&clock));
    let live = matches!(feed, HeadFeed::Live(_));
    let head = match feed {
        HeadFeed::Scenario => Feeder::Scenario(ScenarioHead::start(
            plan.clone(),
            settings.mocap,
            settings.seed,
            clock,
            slot,
        )),
        HeadFeed::Live(source) => Feeder::Live(SourceHead::start(source, clock, slot)),
    };
    let phase_duration = setup.skill.phase_duration();
    let mut completed_at: Option<f64> = None;
    let settle = settings.settle_time;
    let started = Instant::now();
    let outcome = link.run_torque(&mut cycle, |c| {
        let t = c.time();
        if completed_at.is_none()
            && c.controller()
                .instrumented()
                .is_some_and(|i| i.telemetry().phase_time >= phase_duration)
        {
            completed_at = Some(t);
        }
        completed_at.is_some_and(|at| t >= at + settle) || t >= limit
    });
    let wall_s = started.elapsed().as_secs_f64();
    let head_samples = match head {
        Feeder::Scenario(h) => h.stop(),
        Feeder::Live(h) => h.stop(),
    };
    let controller_s = cycle.time();
    let counters_at_start = cycle.counters_at_start();
    let (samples, counts, controller) = cycle.finish();
    let mut mode_fields = Vec::new();
    if let Some(i) = controller.instrumented() {
        i.visit_mode_fields(&mut |name, _| mode_fields.push(name));
    }
    let run_settings = RunSettings {
        mocap: settings.mocap,
        seed: settings.seed,
        settle_time: settings.settle_time,
        max_time_factor: settings.max_time_factor,
        keep_log: true,
        protective_distance: settings.protective_distance,
    };
    let result = crate::record::run_result(
        setup,
        &samples,
        &counters_at_start,
        mode_fields,
        (!live).then_some(plan),
        reference,
        &run_settings,
    );
    let run = RobotRun {
        preflight,
        approach_s,
        result,
        counts,
        controller_s,
        wall_s,
        head_samples,
    };
    match outcome {
        Ok(()) => Ok(run),
        // The run had started: what was recorded until the robot ended it is kept with the error.
        Err(error) => Err(LinkError::Ended {
            error: Box::new(error),
            run: Box::new(run),
        }),
    }
}

/// The running head feed of a session.
enum Feeder {
    Scenario(ScenarioHead),
    Live(SourceHead),
}
