//! The closed loop: the controller at its control rate (1 kHz by default, [`TaskSetup::set_rate`]) on
//! the simulated robot, head poses through the motion capture, and the metrics of a run.
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use tact_control::{Controller, CycleInput, CycleOutcome, Telemetry};
use tact_robot::collision::closest_point;
use tact_robot::jacobian::point_velocity;
use tact_robot::{RobotData, kinematics};

use crate::metrics::{HeadApproach, Metrics, MetricsRecorder, RunCounters};
use crate::mocap::{MocapSettings, PlannedHead};
use crate::quality::QualityRecorder;
pub use crate::quality::ReferencePath;
use crate::robot::SimError;
use crate::scenario::ScenarioPlan;
use crate::scene::Scene;
use tact_risk::HeadSource;
// The set-up of a run lives in its own module; these names stay reachable from here.
pub use crate::setup::{DEFAULT_RATE, RATES, TaskSetup, learn_params_for, wam_learn_params};

/// Settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSettings {
    pub mocap: MocapSettings,
    /// Seed of the motion capture's jitter.
    pub seed: u64,
    /// Time simulated after the movement completes \[s\]. Default 0.5.
    pub settle_time: f64,
    /// The run stops at this multiple of the nominal duration even if it has not completed. Default 4.
    pub max_time_factor: f64,
    /// Whether to keep the per-step log. Default true.
    pub keep_log: bool,
    /// The distance from the true head's centre to the bare geometry under which a cycle counts as
    /// inside the protective distance (`cycles_inside_protective_distance`) \[m\]. Default 0.17: mode
    /// (b)'s d_min = 0.15 m on the geometry inflated by the controllers' 0.02 m collision margin.
    pub protective_distance: f64,
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            mocap: MocapSettings::default(),
            seed: 0,
            settle_time: 0.5,
            max_time_factor: 4.0,
            keep_log: true,
            protective_distance: 0.17,
        }
    }
}

/// One row of the per-step log.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LogRow {
    pub t: f64,
    pub phase_time: f64,
    pub risk: f64,
    pub phase_rate: f64,
    pub distance: f64,
    pub tool: [f64; 3],
    pub closest_point: [f64; 3],
    pub head: [f64; 3],
    /// The commanded joint torques, one per dof [N·m].
    pub tau: Vec<f64>,
    /// What the controller's cycle did ([`tact_control::Telemetry::outcome`]).
    pub outcome: CycleOutcome,
    /// The mode's own fields, named in [`RunResult::mode_fields`].
    pub mode: Vec<f64>,
    /// What a rendering of the run needs besides ([`RenderFields`]).
    pub render: RenderFields,
}

/// The state of a cycle that a rendering shows (tact-render): the robot's pose, the head's, the head the
/// controller believed in, the forces and the learned stiffness at the tool.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RenderFields {
    /// The joint positions q, one per dof \[rad\].
    pub q: Vec<f64>,
    /// The true head's orientation R_U (w, x, y, z): its gaze is u = R_U e_1.
    pub head_orientation: [f64; 4],
    /// The head position the controller used ([`tact_control::Telemetry::believed_head`]; NaN before the
    /// first sample) \[m\].
    pub believed_head: [f64; 3],
    /// Its gaze u \[unit vector; NaN before the first sample\].
    pub believed_gaze: [f64; 3],
    /// The tracking status as [`tracking_code`].
    pub tracking: f64,
    /// The protective reaction ([`tact_control::ProtectiveState::code`]: 0 monitoring, 1 retreat, 2 hold, 3 stop).
    pub protective: f64,
    /// f_O, the repulsive force at x_O \[N\].
    pub repulsion: [f64; 3],
    /// The scenario's push on the tool body \[N\].
    pub push: [f64; 3],
    /// K̂(t) = Σ_i h_i(t) K_i^P at the controller's phase time, its entries xx, yy, zz, xy, xz, yz
    /// \[1/s²\] (NaN for a skill not in 3-D).
    pub stiffness: [f64; 6],
}

impl RenderFields {
    /// The column names of [`RenderFields::values`] for `dofs` joints.
    pub fn columns(dofs: usize) -> impl Iterator<Item = String> {
        (1..=dofs).map(|i| format!("q{i}")).chain(
            [
                "head_qw",
                "head_qx",
                "head_qy",
                "head_qz",
                "believed_x",
                "believed_y",
                "believed_z",
                "believed_gaze_x",
                "believed_gaze_y",
                "believed_gaze_z",
                "tracking",
                "protective",
                "fo_x",
                "fo_y",
                "fo_z",
                "push_x",
                "push_y",
                "push_z",
                "k_xx",
                "k_yy",
                "k_zz",
                "k_xy",
                "k_xz",
                "k_yz",
            ]
            .into_iter()
            .map(String::from),
        )
    }

    /// The numbers in the order of [`RenderFields::columns`].
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.q
            .iter()
            .copied()
            .chain(self.head_orientation)
            .chain(self.believed_head)
            .chain(self.believed_gaze)
            .chain([self.tracking, self.protective])
            .chain(self.repulsion)
            .chain(self.push)
            .chain(self.stiffness)
    }
}

/// A tracking status as a number for logs: 0 never seen, 1 tracking, 2 holding, 3 stale.
pub fn tracking_code(status: tact_control::TrackingStatus) -> f64 {
    use tact_control::TrackingStatus as S;
    match status {
        S::NeverSeen => 0.0,
        S::Tracking => 1.0,
        S::Holding => 2.0,
        S::Stale => 3.0,
    }
}

impl LogRow {
    /// The row's numbers in the order of [`RunResult::log_columns`]; the outcome as
    /// [`outcome_code`].
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        [
            self.t,
            self.phase_time,
            self.risk,
            self.phase_rate,
            self.distance,
        ]
        .into_iter()
        .chain(self.tool)
        .chain(self.closest_point)
        .chain(self.head)
        .chain(self.tau.iter().copied())
        .chain([outcome_code(self.outcome)])
        .chain(self.mode.iter().copied())
        .chain(self.render.values())
    }
}

/// A cycle's outcome as a number for logs: 0 the mode's own torque, 1 mode (b)'s fallback, −1 an input
/// fault, NaN before the first cycle.
pub fn outcome_code(outcome: CycleOutcome) -> f64 {
    match outcome {
        CycleOutcome::Solved => 0.0,
        CycleOutcome::Fallback(_) => 1.0,
        CycleOutcome::InputFault(_) => -1.0,
        CycleOutcome::NoCycle => f64::NAN,
    }
}

/// Where a run's wall-clock time went \[s\], section by section of the loop (each cycle timed at its
/// boundaries: a few clock reads per cycle, well under a microsecond).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunProfile {
    /// Cycles run.
    pub steps: usize,
    /// MuJoCo: building the run's data and stepping it.
    pub mujoco_s: f64,
    /// The controller's cycles ([`Controller::step`]).
    pub controller_s: f64,
    /// The true head's closest point on the bare geometry, with the kinematics it needs (the metrics'
    /// own query; the controller's on the believed head is in `controller_s`).
    pub closest_point_s: f64,
    /// The metrics and task-quality recorders, the tool path.
    pub metrics_s: f64,
    /// The per-step log (`keep_log`).
    pub log_s: f64,
    /// The whole run, set-up and the rest of the loop included.
    pub total_s: f64,
}

impl RunProfile {
    /// The sum of two profiles.
    pub fn add(&mut self, other: &RunProfile) {
        self.steps += other.steps;
        self.mujoco_s += other.mujoco_s;
        self.controller_s += other.controller_s;
        self.closest_point_s += other.closest_point_s;
        self.metrics_s += other.metrics_s;
        self.log_s += other.log_s;
        self.total_s += other.total_s;
    }

    /// What no section holds: the loop's own bookkeeping, the motion capture, the scenario.
    pub fn other_s(&self) -> f64 {
        (self.total_s
            - self.mujoco_s
            - self.controller_s
            - self.closest_point_s
            - self.metrics_s
            - self.log_s)
            .max(0.0)
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Where its wall-clock time went.
    pub profile: RunProfile,
    pub metrics: Metrics,
    pub log: Vec<LogRow>,
    pub mode_fields: Vec<&'static str>,
    /// The tool path, one point per step.
    pub tool_path: Vec<Vector3<f64>>,
    /// The controller's phase time at each point of `tool_path` \[s\].
    pub phase_times: Vec<f64>,
}

impl RunResult {
    /// This run as the reference of others: its tool path with the phase time of each point.
    pub fn as_reference(&self) -> ReferencePath<'_> {
        ReferencePath::new(&self.tool_path, &self.phase_times)
    }

    /// The names of a log row's columns ([`LogRow::values`]): `t, phase_time, r, alpha, d`, the tool
    /// point, x_O and the head (`_x, _y, _z` each), `tau1` to `tau<n>`, `outcome`, the mode's fields, then
    /// the rendering's ([`RenderFields::columns`]).
    pub fn log_columns(&self) -> Vec<String> {
        let n = self.log.first().map_or(0, |r| r.tau.len());
        ["t", "phase_time", "r", "alpha", "d"]
            .into_iter()
            .map(String::from)
            .chain(
                ["tool", "xo", "head"]
                    .into_iter()
                    .flat_map(|p| ["x", "y", "z"].map(|a| format!("{p}_{a}"))),
            )
            .chain((1..=n).map(|i| format!("tau{i}")))
            .chain(std::iter::once("outcome".to_string()))
            .chain(self.mode_fields.iter().map(|f| f.to_string()))
            .chain(RenderFields::columns(n))
            .collect()
    }
}

/// The rendering's fields of a cycle (tact-sim's loop, and a loop on a robot that records like it).
pub fn render_fields(
    setup: &TaskSetup,
    q: &[f64],
    head: &tact_risk::HeadPose,
    telemetry: &tact_control::Telemetry,
    push: &Vector3<f64>,
) -> RenderFields {
    let hq = head.orientation;
    let believed = telemetry.believed_head;
    let mut k = [f64::NAN; 9];
    let stiffness = match setup.skill.stiffness_at(telemetry.phase_time, &mut k) {
        Ok(()) => [k[0], k[4], k[8], k[1], k[2], k[5]],
        Err(_) => [f64::NAN; 6],
    };
    RenderFields {
        q: q.to_vec(),
        head_orientation: [hq.w, hq.i, hq.j, hq.k],
        believed_head: believed.map_or([f64::NAN; 3], |p| p.position.into()),
        believed_gaze: believed.map_or([f64::NAN; 3], |p| p.gaze().into()),
        tracking: tracking_code(telemetry.tracking),
        protective: telemetry.protective.code(),
        repulsion: telemetry.repulsion,
        push: [push.x, push.y, push.z],
        stiffness,
    }
}

/// Runs `controller` on `setup` under `plan`. `reference` is the undisturbed run of the same task and
/// controller ([`RunResult::as_reference`]: for the deviation and task-quality metrics); empty
/// ([`ReferencePath::default`]) for the undisturbed run itself.
pub fn run(
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    plan: &ScenarioPlan,
    reference: ReferencePath<'_>,
    settings: &RunSettings,
) -> Result<RunResult, SimError> {
    let scene = setup.build_scene()?;
    run_in_scene(&scene, setup, controller, plan, reference, settings)
}

/// What a run records of a cycle of a controller that reports nothing ([`Controller::instrumented`] is
/// `None`): its phase is taken as real time (the loop cannot see a phase clock it is not told about), the
/// risk and the phase rate as unknown (NaN), the tool where the simulation has it, no head known.
fn unreported(time: f64, tool: &Vector3<f64>) -> Telemetry {
    Telemetry {
        time,
        phase_time: time,
        risk: f64::NAN,
        phase_rate: f64::NAN,
        tool_position: (*tool).into(),
        outcome: tact_control::CycleOutcome::Solved,
        ..Telemetry::default()
    }
}

/// [`run`] in a scene already built (a study reuses one scene per task) from `setup.scene`: a scene of
/// another robot, or whose step is not the set-up's control period, is refused.
pub fn run_in_scene(
    scene: &Scene,
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    plan: &ScenarioPlan,
    reference: ReferencePath<'_>,
    settings: &RunSettings,
) -> Result<RunResult, SimError> {
    run_in_scene_with(
        scene,
        setup,
        controller,
        plan,
        reference,
        settings,
        HeadInput::Planned,
    )
}

/// Where a run's head samples come from.
pub enum HeadInput<'a> {
    /// The scenario plan's head through the simulated motion capture ([`PlannedHead`]).
    Planned,
    /// A live source (e.g. [`tact_risk::UdpHeadSource`], its epoch set to the run's start): the loop
    /// is paced to the wall clock (one control period per period of real time), and the scene's head
    /// (drawn, and measured against for the metrics) is the latest finite sample received, the
    /// scenario's until the first. The scenario's pushes still apply.
    Live(&'a mut dyn HeadSource),
}

/// [`run_in_scene`] with the head samples from `head`.
pub fn run_in_scene_with(
    scene: &Scene,
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    plan: &ScenarioPlan,
    reference: ReferencePath<'_>,
    settings: &RunSettings,
    mut head_input: HeadInput<'_>,
) -> Result<RunResult, SimError> {
    let robot = &*setup.robot;
    let n = robot.dof_count();
    let dt = setup.scene.timestep;
    let scene_step = scene.model.ffi().opt.timestep;
    if scene.urdf != setup.scene.urdf {
        return Err(SimError::SceneRobot {
            scene: scene.urdf.file().to_path_buf(),
            setup: setup.scene.urdf.file().to_path_buf(),
        });
    }
    if scene_step != dt {
        return Err(SimError::SceneStep {
            scene_step,
            control_period: dt,
        });
    }
    let run_started = Instant::now();
    let mut profile = RunProfile::default();
    let mut data = scene.model.make_data();
    data.qpos_mut()[..n].copy_from_slice(&setup.q_start);
    data.forward();
    profile.mujoco_s += run_started.elapsed().as_secs_f64();
    controller.reset();
    let counters_before = RunCounters::of_controller(controller);
    let mut planned = PlannedHead::new(plan, settings.mocap, settings.seed);
    let mut live_head: Option<tact_risk::HeadPose> = None;
    let wall_start = Instant::now();
    let mut kin = RobotData::new(robot);
    let duration = setup.duration();
    let phase_duration = setup.skill.phase_duration();
    let max_steps =
        ((settings.max_time_factor * duration + settings.settle_time) / dt).ceil() as usize;
    let mut recorder = MetricsRecorder::new(
        robot,
        max_steps,
        (!reference.is_empty()).then(|| reference.points.to_vec()),
    )
    .with_protective_distance(settings.protective_distance)
    .with_head_radius(setup.scene.head_radius);
    let mut quality = QualityRecorder::new(setup.criteria, &setup.skill, reference);
    let mut mode_fields = Vec::new();
    if let Some(i) = controller.instrumented() {
        i.visit_mode_fields(&mut |name, _| mode_fields.push(name));
    }
    let mut log = Vec::with_capacity(if settings.keep_log { max_steps } else { 0 });
    let mut tool_path = Vec::with_capacity(max_steps);
    let mut phase_times = Vec::with_capacity(max_steps);
    let mut completed_at: Option<f64> = None;
    let tool_point = Point3::from(setup.tool_point);
    let mut q = vec![0.0; n];
    let mut qd = vec![0.0; n];
    let mut tau = vec![0.0; n];
    for _ in 0..max_steps {
        let t = data.time();
        let (head, sample) = match &mut head_input {
            HeadInput::Planned => (plan.head_pose(t), planned.poll(t)),
            HeadInput::Live(source) => {
                let due = wall_start + std::time::Duration::from_secs_f64(t);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
                let sample = source.poll(t);
                if let Some(s) = sample
                    && s.position
                        .iter()
                        .chain(s.orientation.coords.iter())
                        .all(|v| v.is_finite())
                {
                    live_head = Some(s.pose());
                }
                (live_head.unwrap_or_else(|| plan.head_pose(t)), sample)
            }
        };
        data.mocap_pos_mut()[scene.head_mocap] = head.position.into();
        let hq = head.orientation;
        data.mocap_quat_mut()[scene.head_mocap] = [hq.w, hq.i, hq.j, hq.k];
        q.copy_from_slice(&data.qpos()[..n]);
        qd.copy_from_slice(&data.qvel()[..n]);

        let started = Instant::now();
        let input = CycleInput {
            time: t,
            q: &q,
            qd: &qd,
            head: sample,
        };
        controller.step(&input, &mut tau);
        let stepped = Instant::now();
        let cycle_us = (stepped - started).as_secs_f64() * 1e6;
        profile.controller_s += cycle_us * 1e-6;
        // A torque that is not finite is not applied (the contract promises none; a user's controller may
        // break it): the joint gets no torque this cycle.
        for (c, t) in data.ctrl_mut()[..n].iter_mut().zip(&tau) {
            *c = if t.is_finite() { *t } else { 0.0 };
        }
        let push = plan.push_at(t);
        let xfrc = &mut data.xfrc_applied_mut()[scene.tool_body];
        *xfrc = [push.x, push.y, push.z, 0.0, 0.0, 0.0];

        let queried = Instant::now();
        kinematics::forward_velocities(robot, &mut kin, &q, &qd);
        let tool = kin.point_in_world(setup.tool_link, &tool_point).coords;
        // The true head against the bare geometry, and how fast the robot's nearest material point
        // moves toward it (the closest point's direction points from the head into the robot).
        let approach = closest_point(robot, &mut kin, &Point3::from(head.position), 0.0).map_or(
            HeadApproach::FAR,
            |c| HeadApproach {
                distance: c.distance,
                speed_toward: -point_velocity(&kin, c.link, &c.point_in_link).dot(&c.direction),
            },
        );
        let recorded = Instant::now();
        profile.closest_point_s += (recorded - queried).as_secs_f64();
        let telemetry = match controller.instrumented() {
            Some(i) => *i.telemetry(),
            None => unreported(t, &tool),
        };
        recorder.record(t, dt, &tool, &tau, approach, &telemetry, cycle_us);
        recorder.record_joints(&q);
        quality.record(
            &setup.skill,
            dt,
            telemetry.phase_time,
            &tool,
            &kin.link_in_world(setup.tool_link)
                .rotation
                .to_rotation_matrix(),
            completed_at.is_none(),
        );
        tool_path.push(tool);
        phase_times.push(telemetry.phase_time);
        let logged = Instant::now();
        profile.metrics_s += (logged - recorded).as_secs_f64();
        if settings.keep_log {
            let mut mode = Vec::with_capacity(mode_fields.len());
            if let Some(i) = controller.instrumented() {
                i.visit_mode_fields(&mut |_, v| mode.push(v.code()));
            }
            let render = render_fields(setup, &q, &head, &telemetry, &push);
            log.push(LogRow {
                t,
                phase_time: telemetry.phase_time,
                risk: telemetry.risk,
                phase_rate: telemetry.phase_rate,
                distance: telemetry.distance,
                tool: tool.into(),
                closest_point: telemetry.closest_point,
                head: head.position.into(),
                tau: tau.to_vec(),
                outcome: telemetry.outcome,
                mode,
                render,
            });
        }
        let simulated = Instant::now();
        profile.log_s += (simulated - logged).as_secs_f64();
        data.step();
        profile.mujoco_s += simulated.elapsed().as_secs_f64();
        profile.steps += 1;
        if !data.qpos()[..n]
            .iter()
            .chain(&data.qvel()[..n])
            .all(|v| v.is_finite())
        {
            return Err(SimError::Diverged { time: t });
        }
        if completed_at.is_none() && telemetry.phase_time >= phase_duration {
            completed_at = Some(t);
        }
        if completed_at.is_some_and(|c| t >= c + settings.settle_time) {
            break;
        }
    }
    let last = setup.skill.attractor(setup.skill.states() - 1);
    let goal = Vector3::new(last[0], last[1], last[2]);
    let mut metrics = recorder.finish(completed_at, &goal);
    metrics.quality = quality.finish(completed_at.is_some(), metrics.final_error_m);
    metrics.set_counters(&counters_before, &RunCounters::of_controller(controller));
    profile.total_s = run_started.elapsed().as_secs_f64();
    Ok(RunResult {
        profile,
        metrics,
        log,
        mode_fields,
        tool_path,
        phase_times,
    })
}
