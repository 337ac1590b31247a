//! A task placed on a robot (docs/method.md §6.4): the skill learned, the start configuration found by
//! inverse kinematics from the demonstrations' mean start, the scene, and the control rate.
use std::sync::Arc;

use nalgebra::Vector3;
use tact_control::sizing::TaskSizing;
use tact_robot::{Payload, RobotData, RobotModel, ik};
use tact_skill::{LearnParams, SkillModel, Task, learn, synthetic};

use crate::quality::TaskCriteria;
use crate::robot::{RobotSpec, SimError};
use crate::scene::{Scene, SceneSpec, TaskObject, build_scene};

/// The control rates a run accepts \[Hz\]. Measured on the undisturbed tasks (seed 1): from 300 Hz up both
/// modes run as at 1 kHz; at 250 Hz and below mode (a)'s torque chatters against the wrist's effort limits
/// in the ironing (839 saturated steps at 250 Hz, none at 300 Hz; at 100 Hz the iron ends 54 mm from its
/// goal, against 3 mm at 1 kHz), while rate-limited mode (b) does not saturate. Below 100 Hz the 30 Hz
/// motion capture would no longer be several cycles apart; above 10 kHz a run costs more than it shows
/// (mode (b) runs at 4 times real time there).
pub const RATES: std::ops::RangeInclusive<f64> = 100.0..=10_000.0;

/// The default control rate \[Hz\]: the WAM's 1 kHz.
pub const DEFAULT_RATE: f64 = 1000.0;

/// A task ready to run: its learned skill, the robot, the scene and the start configuration.
#[derive(Debug, Clone)]
pub struct TaskSetup {
    pub task: Task,
    pub skill: Arc<SkillModel>,
    /// The controllers' model of the robot: its URDF with [`TaskSetup::payload`] on the tool link
    /// ([`RobotModel::with_payload`]). The metrics and the closest-point queries of a run read it too
    /// (a payload changes no collision shape).
    pub robot: Arc<RobotModel>,
    /// The robot as its URDF describes it, without the payload ([`TaskSetup::set_payload`] builds
    /// `robot` from it).
    pub urdf_robot: Arc<RobotModel>,
    /// The load the controllers are told the tool carries, in the tool link's frame: by default the
    /// task's object as the scene builds it ([`TaskObject::payload`]: the tray's 0.3 kg, the iron's
    /// 0.6 kg); [`TaskSetup::set_payload`] declares another (`tact simulate --payload`), which leaves
    /// the simulated object as it is.
    pub payload: Payload,
    /// The tool link's index in `robot`: the link the controllers drive
    /// ([`tact_control::ControllerParams::tool_link`]) and whose tool point the metrics follow.
    pub tool_link: usize,
    /// The robot's URDF and the scene around it. Its `timestep` is the control period: MuJoCo steps once
    /// per control cycle, and the controllers built for this set-up ([`crate::controllers::task_params`])
    /// take it as their [`tact_control::ControllerParams::control_period`]; set it with
    /// [`TaskSetup::set_rate`].
    pub scene: SceneSpec,
    /// The controlled point in the tool frame, the task's own ([`Task::tool_point`]: the tray's centre,
    /// the iron's sole).
    pub tool_point: [f64; 3],
    /// The start configuration: the tool point at the demonstrations' mean start, in the first state's
    /// orientation.
    pub q_start: Vec<f64>,
    /// The robot's task sizing ([`RobotSpec::sizing`]): the controllers' m_T and f_max.
    pub sizing: TaskSizing,
    /// The robot's torque-rate limit [N·m/s] ([`RobotSpec::torque_rate_limit`]), which mode (b) keeps.
    pub torque_rate_limit: Option<f64>,
    /// What a run of this task must achieve to succeed ([`TaskCriteria::for_task`] in this scene).
    pub criteria: TaskCriteria,
    /// The motion capture's latency the controllers are configured for \[s\]: their head tracking's
    /// timeout and prediction horizon cover it ([`crate::controllers::task_params`],
    /// [`tact_risk::TrackerSettings::covering_latency`]). Default 0.02, tact-sim's motion capture's
    /// ([`crate::mocap::MocapSettings`]); set it to the latency a run simulates.
    pub latency: f64,
}

/// docs/method.md §1's learning defaults with the stiffness range sized to the WAM
/// ([`tact_control::sizing::WAM`]: [125, 1875] 1/s²) in place of the authors' 2-D [100, 200].
pub fn wam_learn_params(states: usize) -> LearnParams {
    learn_params_for(&tact_control::sizing::WAM, states)
}

/// docs/method.md §1's learning defaults with the stiffness range of `sizing` (a robot's
/// [`RobotSpec::sizing`]). κ^V stays the specification's 20/s; [`TaskSizing::damping`] is the
/// derivation from the range that docs/method.md §5.4 measures against it.
pub fn learn_params_for(sizing: &TaskSizing, states: usize) -> LearnParams {
    LearnParams {
        states,
        kp_min: sizing.stiffness_min,
        kp_max: sizing.stiffness_max,
        ..LearnParams::default()
    }
}

/// Everything needed to learn and place a task.
impl TaskSetup {
    /// Learns `task` on the WAM (`robot` is [`tact_robot::wam::model`]; [`TaskSetup::synthetic_for`] takes
    /// any robot) from `count` synthetic demonstrations (seeded) with the paper's number of states and the
    /// WAM's stiffness range ([`wam_learn_params`]).
    pub fn synthetic(
        robot: Arc<RobotModel>,
        task: Task,
        count: usize,
        seed: u64,
    ) -> Result<Self, SimError> {
        Self::place(
            &RobotSpec::wam(),
            robot,
            task,
            learn_synthetic(task, count, seed, &tact_control::sizing::WAM)?,
        )
    }

    /// Places an already learned skill on the WAM (`robot` is [`tact_robot::wam::model`];
    /// [`TaskSetup::from_skill_for`] takes any robot).
    pub fn from_skill(
        robot: Arc<RobotModel>,
        task: Task,
        skill: Arc<SkillModel>,
    ) -> Result<Self, SimError> {
        Self::place(&RobotSpec::wam(), robot, task, skill)
    }

    /// [`TaskSetup::synthetic`] on any robot: loads `robot` ([`RobotSpec::load`]) and learns `task` from
    /// `count` synthetic demonstrations (seeded) with the robot's stiffness range ([`learn_params_for`] of
    /// [`RobotSpec::sizing`]). The synthetic tasks lie where the WAM reaches (from 0.3 to 0.9 m in front of
    /// its base, 0.25 to 0.8 m up), and the Panda too, with its base at the same origin: the robot must
    /// reach the demonstrations' start.
    pub fn synthetic_for(
        robot: &RobotSpec,
        task: Task,
        count: usize,
        seed: u64,
    ) -> Result<Self, SimError> {
        let model = Arc::new(robot.load()?);
        let skill = learn_synthetic(task, count, seed, &robot.sizing)?;
        Self::place(robot, model, task, skill)
    }

    /// [`TaskSetup::from_skill`] on any robot: loads `robot` ([`RobotSpec::load`]) and places `skill`.
    pub fn from_skill_for(
        robot: &RobotSpec,
        task: Task,
        skill: Arc<SkillModel>,
    ) -> Result<Self, SimError> {
        let model = Arc::new(robot.load()?);
        Self::place(robot, model, task, skill)
    }

    /// Places `skill` on `model` (the tact-robot model of `spec`): the controlled point is the task's,
    /// the start configuration comes from the IK of that point onto the skill's mean start, from each of
    /// the spec's seeds.
    fn place(
        spec: &RobotSpec,
        robot: Arc<RobotModel>,
        task: Task,
        skill: Arc<SkillModel>,
    ) -> Result<Self, SimError> {
        let tool = spec.check(&robot)?;
        if skill.dim() != 3 {
            return Err(SimError::SkillDimension { found: skill.dim() });
        }
        let tool_point = task.tool_point();
        let start = skill.mean_start();
        let target = Vector3::new(start[0], start[1], start[2]);
        let orientation = skill
            .state_orientation(0)
            .and_then(tact_control::orientation::quaternion_wxyz);
        let mut data = RobotData::new(&robot);
        // IK on the controlled point: aim the tool origin so that the point lands on the start.
        let offset = Vector3::from(tool_point);
        let origin_target = match orientation {
            Some(r) => target - r * offset,
            None => target - offset,
        };
        // The spec's seeds, the first joint aimed at the start when it turns about the vertical; the
        // converged solution farthest from every joint limit wins.
        let azimuth = first_joint_azimuth(&robot, &target);
        let mut best: Option<(f64, Vec<f64>)> = None;
        let mut closest_error = f64::INFINITY;
        for seed in &spec.ik_seeds {
            let mut seed = seed.clone();
            if let (Some(a), Some(first)) = (azimuth, seed.first_mut()) {
                *first = a;
            }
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
            return Err(SimError::OutOfReach {
                target: target.into(),
                ik_error: closest_error,
            });
        };
        let scene = SceneSpec::for_object(spec, TaskObject::for_task(task));
        let payload = scene.object.payload();
        Ok(Self {
            task,
            skill,
            robot: Arc::new(robot.with_payload(tool, &payload)?),
            urdf_robot: robot,
            payload,
            tool_link: tool,
            criteria: TaskCriteria::for_task(task, &scene),
            scene,
            tool_point,
            q_start,
            sizing: spec.sizing,
            torque_rate_limit: spec.torque_rate_limit,
            latency: crate::mocap::MocapSettings::default().latency,
        })
    }

    /// Declares the load the tool carries to the controllers (the simulated object stays the task's):
    /// `robot` becomes `urdf_robot` with `payload` on the tool link. Refuses a payload
    /// [`Payload::validate`] refuses.
    pub fn set_payload(&mut self, payload: Payload) -> Result<(), SimError> {
        self.robot = Arc::new(self.urdf_robot.with_payload(self.tool_link, &payload)?);
        self.payload = payload;
        Ok(())
    }

    /// [`TaskSetup::set_payload`], by value.
    pub fn with_payload(mut self, payload: Payload) -> Result<Self, SimError> {
        self.set_payload(payload)?;
        Ok(self)
    }

    /// [`TaskSetup::latency`], by value.
    pub fn with_latency(mut self, latency: f64) -> Self {
        self.latency = latency;
        self
    }

    /// The tool link's URDF name (for [`tact_control::ControllerParams::tool_link`]).
    pub fn tool_link_name(&self) -> &str {
        &self.robot.link(self.tool_link).name
    }

    /// The scene of this set-up, built and compiled ([`build_scene`] from [`TaskSetup::scene`]).
    pub fn build_scene(&self) -> Result<Scene, SimError> {
        build_scene(&self.robot, &self.scene)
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
            return Err(SimError::Rate {
                hz,
                min: *RATES.start(),
                max: *RATES.end(),
            });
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

/// `count` synthetic demonstrations of `task` (seeded), learned with the paper's number of states and
/// the stiffness range of `sizing`.
fn learn_synthetic(
    task: Task,
    count: usize,
    seed: u64,
    sizing: &TaskSizing,
) -> Result<Arc<SkillModel>, SimError> {
    let demos = synthetic::generate(task, count, seed)
        .map_err(|source| SimError::Demonstrations { task, source })?;
    let params = learn_params_for(sizing, task.paper_states());
    let skill = learn(&demos, &params).map_err(SimError::Learn)?;
    Ok(Arc::new(skill))
}

/// The azimuth of `target` about the first joint, when that joint is a revolute joint on the root whose
/// axis is the root frame's vertical (±z): the angle that turns the arm towards the target (the WAM's J1).
fn first_joint_azimuth(robot: &RobotModel, target: &Vector3<f64>) -> Option<f64> {
    if robot.dof_count() == 0 {
        return None;
    }
    let link = robot.link(robot.dof_link(0));
    let tact_robot::JointKind::Revolute { axis } = link.joint else {
        return None;
    };
    if link.parent != Some(0) {
        return None;
    }
    let vertical = link.joint_in_parent.rotation * axis.into_inner();
    let yaw = target.y.atan2(target.x);
    if (vertical - Vector3::z()).norm() < 1e-12 {
        Some(yaw)
    } else if (vertical + Vector3::z()).norm() < 1e-12 {
        Some(-yaw)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The WAM's IK seeds are the ones it always had, [J1 aimed at the start, 0.6, q3, 1.8, q5, 0.6, q7],
    /// bit for bit: its start configurations do not move.
    #[test]
    fn the_wam_keeps_its_ik_seeds() {
        let robot = tact_robot::wam::model().unwrap();
        let spec = RobotSpec::wam();
        let target = Vector3::<f64>::new(0.45, -0.3, 0.6);
        let yaw = target.y.atan2(target.x);
        assert_eq!(first_joint_azimuth(&robot, &target), Some(yaw));
        let former: Vec<Vec<f64>> = [
            (0.0, 0.0, 0.0),
            (0.0, -1.57, 0.0),
            (0.0, 1.0, 1.57),
            (0.7, -1.57, -1.57),
            (-0.7, -1.57, 1.57),
        ]
        .iter()
        .map(|&(q3, q5, q7)| vec![yaw, 0.6, q3, 1.8, q5, 0.6, q7])
        .collect();
        let aimed: Vec<Vec<f64>> = spec
            .ik_seeds
            .iter()
            .map(|s| {
                let mut s = s.clone();
                s[0] = yaw;
                s
            })
            .collect();
        assert_eq!(aimed, former);
        assert_eq!(spec.check(&robot).unwrap(), robot.link_count() - 1);
    }

    #[test]
    fn rates_out_of_range_are_refused_by_type() {
        let mut setup = TaskSetup::synthetic(
            Arc::new(tact_robot::wam::model().unwrap()),
            Task::Tray,
            3,
            1,
        )
        .unwrap();
        let err = setup.set_rate(50.0).unwrap_err();
        assert!(
            matches!(err, SimError::Rate { hz, min, max } if hz == 50.0 && min == 100.0 && max == 10_000.0),
            "{err:?}"
        );
        assert_eq!(
            err.to_string(),
            "a control rate of 50 Hz is outside 100..=10000 Hz"
        );
        assert_eq!(setup.tool_link_name(), tact_robot::wam::TOOL_LINK);
        assert_eq!(setup.tool_point, [0.0; 3]);
    }
}
