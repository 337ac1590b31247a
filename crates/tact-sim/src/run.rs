//! The closed loop: the controller at its control rate (1 kHz by default, [`TaskSetup::set_rate`]) on
//! the simulated robot, head poses through the motion capture, and the metrics of a run.
use std::sync::Arc;
use std::time::Instant;

use nalgebra::{Point3, Vector3};
use tact_control::{Controller, CycleInput};
use tact_robot::collision::closest_point;
use tact_robot::{RobotData, RobotModel, ik, kinematics};
use tact_skill::{LearnParams, SkillModel, Task, learn, synthetic};

use crate::metrics::{Metrics, MetricsRecorder};
use crate::mocap::{MocapSettings, MotionCapture};
use crate::robot::SimError;
use crate::scenario::ScenarioPlan;
use crate::scene::{IRON_SOLE_OFFSET, Scene, SceneSpec, TaskObject, build_scene};

/// The control rates a run accepts \[Hz\]. Measured on the undisturbed tasks (seed 1): from 300 Hz up both
/// modes run as at 1 kHz; at 250 Hz and below mode (a)'s torque chatters against the wrist's effort limits
/// in the ironing (839 saturated steps at 250 Hz, none at 300 Hz; at 100 Hz the iron ends 54 mm from its
/// goal, against 3 mm at 1 kHz), while rate-limited mode (b) does not saturate. Below 100 Hz the 30 Hz
/// motion capture would no longer be several cycles apart; above 10 kHz a run costs more than it shows
/// (mode (b) runs at 4 times real time there).
pub const RATES: std::ops::RangeInclusive<f64> = 100.0..=10_000.0;

/// The default control rate \[Hz\]: the WAM's 1 kHz.
pub const DEFAULT_RATE: f64 = 1000.0;

/// A task ready to run: its learned skill, the scene and the start configuration.
#[derive(Debug, Clone)]
pub struct TaskSetup {
    pub task: Task,
    pub skill: Arc<SkillModel>,
    pub robot: Arc<RobotModel>,
    /// The scene. Its `timestep` is the control period: MuJoCo steps once per control cycle, and the
    /// controllers built for this set-up ([`crate::controllers::task_params`]) take it as their
    /// [`tact_control::ControllerParams::control_period`]; set it with [`TaskSetup::set_rate`].
    pub scene: SceneSpec,
    /// The controlled point in the tool frame (the demonstrations' point: the tray's centre, the sole).
    pub tool_point: [f64; 3],
    /// The start configuration: the tool at the demonstrations' mean start, in the first state's
    /// orientation.
    pub q_start: Vec<f64>,
}

/// docs/method.md §1's learning defaults with the stiffness range sized to the WAM
/// ([`tact_control::sizing::WAM`]: [125, 1875] 1/s²) in place of the authors' 2-D [100, 200].
pub fn wam_learn_params(states: usize) -> LearnParams {
    let sizing = tact_control::sizing::WAM;
    LearnParams {
        states,
        kp_min: sizing.stiffness_min,
        kp_max: sizing.stiffness_max,
        ..LearnParams::default()
    }
}

/// Everything needed to learn and place a task.
impl TaskSetup {
    /// Learns `task` from `count` synthetic demonstrations (seeded) with the paper's number of states and
    /// the WAM's stiffness range ([`wam_learn_params`]).
    pub fn synthetic(
        robot: Arc<RobotModel>,
        task: Task,
        count: usize,
        seed: u64,
    ) -> Result<Self, SimError> {
        let demos =
            synthetic::generate(task, count, seed).map_err(|e| SimError::Setup(e.to_string()))?;
        let params = wam_learn_params(task.paper_states());
        let skill = learn(&demos, &params).map_err(|e| SimError::Setup(e.to_string()))?;
        Self::from_skill(robot, task, Arc::new(skill))
    }

    /// Places an already learned skill.
    pub fn from_skill(
        robot: Arc<RobotModel>,
        task: Task,
        skill: Arc<SkillModel>,
    ) -> Result<Self, SimError> {
        if skill.dim() != 3 {
            return Err(SimError::Setup(format!(
                "the skill has {}-D positions; the WAM needs 3-D",
                skill.dim()
            )));
        }
        let (object, tool_point) = match task {
            Task::Tray => (TaskObject::Tray, [0.0, 0.0, 0.0]),
            Task::Ironing => (TaskObject::Iron, [0.0, 0.0, IRON_SOLE_OFFSET]),
        };
        let start = skill.mean_start();
        let target = Vector3::new(start[0], start[1], start[2]);
        let orientation = skill
            .state_orientation(0)
            .and_then(tact_control::orientation::quaternion_wxyz);
        let tool = robot.link_count() - 1;
        let mut data = RobotData::new(&robot);
        // IK on the controlled point: aim the tool origin so that the point lands on the start.
        let offset = Vector3::from(tool_point);
        let origin_target = match orientation {
            Some(r) => target - r * offset,
            None => target - offset,
        };
        // A few elbow and wrist seeds; the converged solution farthest from every joint limit wins.
        let yaw = target.y.atan2(target.x);
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut closest_error = f64::INFINITY;
        let seeds = [
            (0.0, 0.0, 0.0),
            (0.0, -1.57, 0.0),
            (0.0, 1.0, 1.57),
            (0.7, -1.57, -1.57),
            (-0.7, -1.57, 1.57),
        ];
        for (q3, q5, q7) in seeds {
            let seed = [yaw, 0.6, q3, 1.8, q5, 0.6, q7];
            let settings = ik::IkSettings::default();
            let s = ik::solve(
                &robot,
                &mut data,
                tool,
                &origin_target,
                orientation.as_ref(),
                &seed,
                &settings,
            );
            closest_error = closest_error.min(s.position_error);
            if !s.converged || s.position_error > 1e-4 {
                continue;
            }
            let margin = robot
                .limits()
                .iter()
                .zip(&s.q)
                .map(|(l, v)| {
                    (v - l.position_lower).min(l.position_upper - v)
                        / (l.position_upper - l.position_lower)
                })
                .fold(f64::INFINITY, f64::min);
            if best.as_ref().is_none_or(|(m, _)| margin > *m) {
                best = Some((margin, s.q));
            }
        }
        let Some((_, q_start)) = best else {
            return Err(SimError::Setup(format!(
                "the start {target:?} is out of the robot's reach (IK error {closest_error:.3} m)"
            )));
        };
        Ok(Self {
            task,
            skill,
            robot,
            scene: SceneSpec::for_object(object),
            tool_point,
            q_start,
        })
    }

    /// Nominal duration of the movement: T̄·dt \[s\], the demonstrations' mean duration.
    pub fn duration(&self) -> f64 {
        self.skill.duration()
    }

    /// The control rate \[Hz\], 1 / the control period.
    pub fn rate(&self) -> f64 {
        1.0 / self.scene.timestep
    }

    /// Sets the control rate \[Hz\]: the one value that sets both MuJoCo's step and the controllers'
    /// control period, 1/`hz`. Refuses a rate outside [`RATES`].
    pub fn set_rate(&mut self, hz: f64) -> Result<(), SimError> {
        if !RATES.contains(&hz) {
            return Err(SimError::Setup(format!(
                "a control rate of {hz} Hz is outside {}..={} Hz",
                RATES.start(),
                RATES.end()
            )));
        }
        self.scene.timestep = 1.0 / hz;
        Ok(())
    }

    /// [`TaskSetup::set_rate`], by value.
    pub fn with_rate(mut self, hz: f64) -> Result<Self, SimError> {
        self.set_rate(hz)?;
        Ok(self)
    }
}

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
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            mocap: MocapSettings::default(),
            seed: 0,
            settle_time: 0.5,
            max_time_factor: 4.0,
            keep_log: true,
        }
    }
}

/// One row of the per-step log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogRow {
    pub t: f64,
    pub phase_time: f64,
    pub risk: f64,
    pub phase_rate: f64,
    pub distance: f64,
    pub tool: [f64; 3],
    pub closest_point: [f64; 3],
    pub head: [f64; 3],
    pub tau: [f64; 7],
    /// The mode's own fields, named in [`RunResult::mode_fields`].
    pub mode: Vec<f64>,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunResult {
    pub metrics: Metrics,
    pub log: Vec<LogRow>,
    pub mode_fields: Vec<&'static str>,
    /// The tool path, one point per step.
    pub tool_path: Vec<Vector3<f64>>,
}

/// Runs `controller` on `setup` under `plan`. `reference_path` is the undisturbed tool path of the same
/// task and controller (for the deviation metric); `None` for the undisturbed run itself.
pub fn run(
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    plan: &ScenarioPlan,
    reference_path: Option<&[Vector3<f64>]>,
    settings: &RunSettings,
) -> Result<RunResult, SimError> {
    let scene = build_scene(&setup.robot, &tact_robot::wam::urdf_path(), &setup.scene)?;
    run_in_scene(&scene, setup, controller, plan, reference_path, settings)
}

/// [`run`] in a scene already built (a study reuses one scene per task) from `setup.scene`: a scene
/// whose step is not the set-up's control period is refused.
pub fn run_in_scene(
    scene: &Scene,
    setup: &TaskSetup,
    controller: &mut dyn Controller,
    plan: &ScenarioPlan,
    reference_path: Option<&[Vector3<f64>]>,
    settings: &RunSettings,
) -> Result<RunResult, SimError> {
    let robot = &*setup.robot;
    let n = robot.dof_count();
    let dt = setup.scene.timestep;
    let scene_step = scene.model.ffi().opt.timestep;
    if scene_step != dt {
        return Err(SimError::Setup(format!(
            "the scene steps {scene_step} s, the set-up's control period is {dt} s: build the scene from \
             the set-up's scene"
        )));
    }
    let mut data = scene.model.make_data();
    data.qpos_mut()[..n].copy_from_slice(&setup.q_start);
    data.forward();
    controller.reset();
    let fallbacks_before = fallback_count(controller);
    let mut mocap = MotionCapture::new(settings.mocap, settings.seed);
    let mut kin = RobotData::new(robot);
    let duration = setup.duration();
    let phase_duration = setup.skill.phase_duration();
    let max_steps =
        ((settings.max_time_factor * duration + settings.settle_time) / dt).ceil() as usize;
    let mut recorder = MetricsRecorder::new(robot, max_steps, reference_path.map(<[_]>::to_vec));
    let mut mode_fields = Vec::new();
    controller.visit_mode_fields(&mut |name, _| mode_fields.push(name));
    let mut log = Vec::with_capacity(if settings.keep_log { max_steps } else { 0 });
    let mut tool_path = Vec::with_capacity(max_steps);
    let mut completed_at: Option<f64> = None;
    let tool_point = Point3::from(setup.tool_point);
    let mut q = vec![0.0; n];
    let mut qd = vec![0.0; n];
    for _ in 0..max_steps {
        let t = data.time();
        let head = plan.head_pose(t);
        data.mocap_pos_mut()[scene.head_mocap] = head.position.into();
        let hq = head.orientation;
        data.mocap_quat_mut()[scene.head_mocap] = [hq.w, hq.i, hq.j, hq.k];
        // The motion capture was running before the controller started: its first frame is there at t = 0.
        let sample = if t == 0.0 && plan.visible(0.0) {
            Some(tact_risk::HeadSample::new(-settings.mocap.latency, head))
        } else {
            mocap.poll(t, &head, plan.visible(t))
        };
        q.copy_from_slice(&data.qpos()[..n]);
        qd.copy_from_slice(&data.qvel()[..n]);

        let started = Instant::now();
        controller.step(&CycleInput {
            time: t,
            q: &q,
            qd: &qd,
            head: sample,
        });
        let cycle_us = started.elapsed().as_secs_f64() * 1e6;
        let tau = controller.torques();
        data.ctrl_mut()[..n].copy_from_slice(tau);
        let push = plan.push_at(t);
        let xfrc = &mut data.xfrc_applied_mut()[scene.tool_body];
        *xfrc = [push.x, push.y, push.z, 0.0, 0.0, 0.0];

        kinematics::forward_kinematics(robot, &mut kin, &q);
        let tool = kin
            .point_in_world(robot.link_count() - 1, &tool_point)
            .coords;
        let true_distance = closest_point(robot, &mut kin, &Point3::from(head.position), 0.0)
            .map_or(f64::INFINITY, |c| c.distance);
        let telemetry = *controller.telemetry();
        recorder.record(t, dt, &tool, tau, true_distance, &telemetry, cycle_us);
        recorder.record_joints(&q);
        tool_path.push(tool);
        if settings.keep_log {
            let mut mode = Vec::with_capacity(mode_fields.len());
            controller.visit_mode_fields(&mut |_, v| mode.push(v));
            let mut tau7 = [0.0; 7];
            tau7[..n.min(7)].copy_from_slice(&tau[..n.min(7)]);
            log.push(LogRow {
                t,
                phase_time: telemetry.phase_time,
                risk: telemetry.risk,
                phase_rate: telemetry.phase_rate,
                distance: telemetry.distance,
                tool: tool.into(),
                closest_point: telemetry.closest_point,
                head: head.position.into(),
                tau: tau7,
                mode,
            });
        }
        data.step();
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
    metrics.fallbacks = fallback_count(controller).saturating_sub(fallbacks_before);
    Ok(RunResult {
        metrics,
        log,
        mode_fields,
        tool_path,
    })
}

/// The mode's fallback count, if it reports one (mode (b)); 0 for mode (a).
fn fallback_count(controller: &dyn Controller) -> u64 {
    let mut total = 0.0;
    controller.visit_mode_fields(&mut |name, v| {
        if name == "fallbacks" {
            total = v;
        }
    });
    total as u64
}
