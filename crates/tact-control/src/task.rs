//! What every mode computes first in a cycle: the tool's state, the head → closest point → risk chain,
//! the phase time, the desired acceleration x̂̈ of eq. (1), the task wrench F_T and the repulsion f_O.
use std::sync::Arc;

use nalgebra::{Point3, UnitQuaternion, Vector3};
use tact_risk::{ClosestPoint as RiskPoint, RiskMonitor};
use tact_robot::collision::closest_point;
use tact_robot::{ClosestPoint, RobotData, RobotModel, jacobian, kinematics};
use tact_skill::SkillModel;

use crate::error::ControlError;
use crate::interface::{CycleInput, CycleOutcome, InputFault, Telemetry};
use crate::orientation::{orientation_moment, quaternion_wxyz};
use crate::params::ControllerParams;

/// The time over which f_O passes from the old closest point to the new one when the closest point
/// changes link or shape \[s\]: the point's Jacobian steps there (a switch from link 7 to link 6 of
/// the Panda stepped mode (a)'s torque by 1855 N·m/s), the ramp makes the torque continuous.
pub const LINK_SWITCH_RAMP: f64 = 0.05;

/// The shared front end of the control modes. Owns the robot workspace and the risk monitor.
#[derive(Debug, Clone)]
pub struct TaskSpace {
    pub(crate) robot: Arc<RobotModel>,
    pub(crate) skill: Arc<SkillModel>,
    pub(crate) params: ControllerParams,
    pub(crate) data: RobotData,
    pub(crate) monitor: RiskMonitor,
    pub(crate) tool: usize,
    /// The closest point of this cycle, when a head is known.
    pub(crate) closest: Option<ClosestPoint>,
    /// The closest point before the last change of link or shape, while f_O is ramped away from it,
    /// and the share of f_O the new point has (0 → 1 over [`LINK_SWITCH_RAMP`]).
    pub(crate) switch_from: Option<ClosestPoint>,
    pub(crate) switch_weight: f64,
    pub(crate) tool_position: Vector3<f64>,
    pub(crate) tool_velocity: Vector3<f64>,
    pub(crate) tool_orientation: UnitQuaternion<f64>,
    pub(crate) tool_angular_velocity: Vector3<f64>,
    /// x̂̈ of eq. (1).
    pub(crate) desired_acceleration: Vector3<f64>,
    /// F_T = [f_T; M_T].
    pub(crate) task_force: Vector3<f64>,
    pub(crate) task_moment: Vector3<f64>,
    /// The demonstrated orientation at this phase, if the skill has orientations.
    pub(crate) target_orientation: Option<UnitQuaternion<f64>>,
    /// f_O.
    pub(crate) repulsion: Vector3<f64>,
    pub(crate) telemetry: Telemetry,
}

impl TaskSpace {
    /// A front end for `skill` (3-D positions) on `robot`.
    pub fn new(
        robot: Arc<RobotModel>,
        skill: Arc<SkillModel>,
        params: ControllerParams,
    ) -> Result<Self, ControlError> {
        if skill.dim() != 3 {
            return Err(ControlError::SkillDimension { found: skill.dim() });
        }
        let tool =
            robot
                .link_index(&params.tool_link)
                .ok_or_else(|| ControlError::UnknownLink {
                    name: params.tool_link.clone(),
                })?;
        if let Some(e) = params.out_of_range() {
            return Err(ControlError::Parameter {
                name: e.path,
                value: e.value,
            });
        }
        // The clock reads the skill: its phase time runs at the skill's training scale (one clock).
        let mut monitor_settings = params.monitor;
        monitor_settings.clock.time_scale = skill.phase_time_scale();
        let monitor = RiskMonitor::new(monitor_settings)?;
        let data = RobotData::new(&robot);
        Ok(Self {
            robot,
            skill,
            params,
            data,
            monitor,
            tool,
            closest: None,
            switch_from: None,
            switch_weight: 1.0,
            tool_position: Vector3::zeros(),
            tool_velocity: Vector3::zeros(),
            tool_orientation: UnitQuaternion::identity(),
            tool_angular_velocity: Vector3::zeros(),
            desired_acceleration: Vector3::zeros(),
            task_force: Vector3::zeros(),
            task_moment: Vector3::zeros(),
            target_orientation: None,
            repulsion: Vector3::zeros(),
            telemetry: Telemetry::default(),
        })
    }

    /// Checks the input, then runs kinematics, risk, phase clock and eq. (1). On a fault nothing but the
    /// telemetry's outcome ([`CycleOutcome::InputFault`]) and fault count changes; otherwise the outcome is
    /// [`CycleOutcome::Solved`] (mode (b) overwrites it with its QP's).
    pub fn update(&mut self, input: &CycleInput<'_>) -> Result<(), InputFault> {
        let n = self.robot.dof_count();
        let fault = if input.q.len() != n || input.qd.len() != n {
            Some(InputFault::WrongLength)
        } else if !input.q.iter().chain(input.qd).all(|v| v.is_finite()) || !input.time.is_finite()
        {
            Some(InputFault::NotFinite)
        } else {
            None
        };
        if let Some(f) = fault {
            self.telemetry.outcome = CycleOutcome::InputFault(f);
            self.telemetry.input_faults += 1;
            return Err(f);
        }
        let robot = &*self.robot;
        kinematics::forward_velocities(robot, &mut self.data, input.q, input.qd);
        let tool_pose = *self.data.link_in_world(self.tool);
        let point = self.tool_point();
        self.tool_position = (tool_pose * point).coords;
        self.tool_orientation = tool_pose.rotation;
        self.tool_velocity = jacobian::point_velocity(&self.data, self.tool, &point);
        self.tool_angular_velocity = kinematics::link_velocity(&self.data, self.tool).0;

        let (data, closest_out, margin) = (
            &mut self.data,
            &mut self.closest,
            self.params.collision_margin,
        );
        let before = closest_out.take();
        let out = self.monitor.update_with(input.time, input.head, |head| {
            match closest_point(robot, data, &Point3::from(*head), margin) {
                Some(c) => {
                    *closest_out = Some(c);
                    // Inside the inflated geometry x_O lies on the bare shape, not at d = 0 from the head:
                    // hand the indicator d = 0 itself, so that r = 1 with the geometry's direction.
                    let x_o = if c.inside {
                        *head
                    } else {
                        c.point_in_world.coords
                    };
                    RiskPoint::new(x_o, c.direction.into_inner())
                }
                None => RiskPoint::new(*head, Vector3::zeros()),
            }
        });
        let (phase_time, risk, step) = (out.phase_time, out.risk, out.step);
        self.ramp_link_switch(before, step);
        self.repulsion = if self.closest.is_some() && risk.force.iter().all(|v| v.is_finite()) {
            risk.force
        } else {
            Vector3::zeros()
        };

        self.desired_acceleration = self.eq1(phase_time);
        self.target_orientation = self
            .skill
            .orientation_at(phase_time)
            .and_then(quaternion_wxyz);
        self.task_force = self.params.virtual_mass * self.desired_acceleration;
        self.task_moment = match self.target_orientation {
            Some(target) => orientation_moment(
                &self.tool_orientation,
                &target,
                &self.tool_angular_velocity,
                self.params.orientation_stiffness,
                self.params.orientation_damping,
            ),
            None => Vector3::zeros(),
        };
        self.fill_telemetry(input.time, phase_time, risk.risk, risk.phase_rate);
        self.telemetry.outcome = CycleOutcome::Solved;
        Ok(())
    }

    /// Starts a ramp when the closest point changed link or shape since `before` (last cycle's), and
    /// advances it by `step` seconds.
    fn ramp_link_switch(&mut self, before: Option<ClosestPoint>, step: f64) {
        match (&self.closest, before) {
            (Some(now), Some(before)) if (now.link, now.shape) != (before.link, before.shape) => {
                // A switch during a ramp starts from the point that weighed more.
                let from = match self.switch_from {
                    Some(older) if self.switch_weight < 0.5 => older,
                    _ => before,
                };
                self.switch_from = Some(from);
                self.switch_weight = 0.0;
            }
            (Some(_), _) => {}
            (None, _) => {
                self.switch_from = None;
                self.switch_weight = 1.0;
            }
        }
        if self.switch_from.is_some() {
            let step = if step.is_finite() { step.max(0.0) } else { 0.0 };
            self.switch_weight = (self.switch_weight + step / LINK_SWITCH_RAMP).min(1.0);
            if self.switch_weight >= 1.0 {
                self.switch_from = None;
            }
        }
    }

    /// While f_O is ramped from an old closest point to the new one: the old point and its share of
    /// f_O (1 − w; the new point has w). `None` when the new point has all of it.
    pub fn link_switch(&self) -> Option<(&ClosestPoint, f64)> {
        self.switch_from
            .as_ref()
            .map(|c| (c, 1.0 - self.switch_weight))
    }

    /// x̂̈ = Σ_i h_i(t)[K_i^P(μ_i^x − x) − κ^V ẋ]. Since Σ_i h_i = 1, another κ^V only shifts the
    /// damping term: x̂̈(κ') = x̂̈(κ) + (κ − κ')ẋ.
    fn eq1(&self, phase_time: f64) -> Vector3<f64> {
        let mut out = [0.0; 3];
        let (x, xd) = (self.tool_position, self.tool_velocity);
        let evaluated = self.skill.desired_acceleration_with(
            self.params.blend,
            phase_time,
            x.as_slice(),
            xd.as_slice(),
            &mut out,
        );
        if evaluated.is_err() {
            return Vector3::zeros();
        }
        let mut a = Vector3::from(out);
        if let Some(kv) = self.params.damping {
            a += (self.skill.kv() - kv) * xd;
        }
        if a.iter().all(|v| v.is_finite()) {
            a
        } else {
            Vector3::zeros()
        }
    }

    fn fill_telemetry(&mut self, time: f64, phase_time: f64, risk: f64, phase_rate: f64) {
        let t = &mut self.telemetry;
        t.time = time;
        t.phase_time = phase_time;
        t.risk = risk;
        t.phase_rate = phase_rate;
        t.tracking = self.monitor.output().head.status;
        t.believed_head = self.monitor.output().head.pose;
        match &self.closest {
            Some(c) => {
                t.closest_point = c.point_in_world.coords.into();
                t.closest_link = Some(c.link);
                t.distance = c.distance;
            }
            None => {
                t.closest_point = [f64::NAN; 3];
                t.closest_link = None;
                t.distance = f64::INFINITY;
            }
        }
        t.repulsion = self.repulsion.into();
        t.tool_position = self.tool_position.into();
        t.desired_acceleration = self.desired_acceleration.into();
        t.task_force = self.task_force.into();
        t.task_moment = self.task_moment.into();
    }

    /// Back to the state before the first cycle.
    pub fn reset(&mut self) {
        self.monitor.reset();
        self.closest = None;
        self.switch_from = None;
        self.switch_weight = 1.0;
        self.telemetry = Telemetry::default();
    }

    /// The robot model.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }
    /// The learned skill.
    pub fn skill(&self) -> &SkillModel {
        &self.skill
    }
    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }
    /// The robot workspace, with the kinematics of this cycle.
    pub fn data(&self) -> &RobotData {
        &self.data
    }
    /// The robot workspace, mutable (for a mode's own dynamics calls).
    pub fn data_mut(&mut self) -> &mut RobotData {
        &mut self.data
    }
    /// The tool link's index.
    pub fn tool_link(&self) -> usize {
        self.tool
    }
    /// The controlled point x in the tool link's frame.
    pub fn tool_point(&self) -> Point3<f64> {
        Point3::from(self.params.tool_point)
    }
    /// The closest point of this cycle, when a head is known.
    pub fn closest(&self) -> Option<&ClosestPoint> {
        self.closest.as_ref()
    }
    /// The tool's position, velocity, orientation and angular velocity (world).
    pub fn tool_state(
        &self,
    ) -> (
        Vector3<f64>,
        Vector3<f64>,
        UnitQuaternion<f64>,
        Vector3<f64>,
    ) {
        (
            self.tool_position,
            self.tool_velocity,
            self.tool_orientation,
            self.tool_angular_velocity,
        )
    }
    /// x̂̈ of eq. (1) this cycle.
    pub fn desired_acceleration(&self) -> Vector3<f64> {
        self.desired_acceleration
    }
    /// F_T = (f_T, M_T) this cycle.
    pub fn task_wrench(&self) -> (Vector3<f64>, Vector3<f64>) {
        (self.task_force, self.task_moment)
    }
    /// The demonstrated orientation at this phase, if any.
    pub fn target_orientation(&self) -> Option<UnitQuaternion<f64>> {
        self.target_orientation
    }
    /// f_O this cycle (zero when no head is known).
    pub fn repulsion(&self) -> Vector3<f64> {
        self.repulsion
    }
    /// The risk monitor (tracking, indicator, clock).
    pub fn monitor(&self) -> &RiskMonitor {
        &self.monitor
    }

    /// The risk monitor, mutable (e.g. to hold its phase clock).
    pub fn monitor_mut(&mut self) -> &mut RiskMonitor {
        &mut self.monitor
    }

    /// The common telemetry of this cycle.
    pub fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }
    /// The common telemetry, mutable (for the saturation count of a mode).
    pub fn telemetry_mut(&mut self) -> &mut Telemetry {
        &mut self.telemetry
    }
}
