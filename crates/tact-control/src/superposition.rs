//! Control mode (a), exactly as the paper: joint torques from recursive Newton-Euler with external
//! wrenches, τ = h(q, q̇) + J_T(q)ᵀ F_T + J_O(q)ᵀ F_O (docs/method.md §3).
//!
//! F_T = [m_T x̂̈; M_T] acts at the tool frame's origin; F_O = [f_O; 0] acts at x_O on its link, and is
//! moved to the link's centre of gravity with its moment (x_O − c) × f_O, so that this RNEA form and
//! the Jacobian form agree. RNEA takes wrenches that the environment applies to the links (τ = ... − Jᵀw),
//! so the wanted forces enter with a minus sign. q̈ = 0 in the RNEA call: h is Coriolis, centrifugal
//! and gravity (the paper's F_G).
use std::sync::Arc;

use nalgebra::DVector;
use tact_robot::{RobotModel, rnea};
use tact_skill::SkillModel;

use crate::error::ControlError;
use crate::interface::{
    Controller, CycleInput, Instrumented, InstrumentedController, ModeValue, Telemetry,
    copy_torques,
};
use crate::params::ControllerParams;
use crate::task::TaskSpace;

/// Mode (a): force superposition through inverse dynamics.
///
/// ```
/// use std::sync::Arc;
/// use tact_control::{Controller, ControllerParams, CycleInput, RobotDescription, Superposition};
/// let panda = RobotDescription::panda();
/// let robot = Arc::new(panda.model().unwrap());
/// let demos = tact_skill::synthetic::generate(tact_skill::Task::Tray, 3, 1).unwrap();
/// let params = tact_skill::LearnParams { states: 6, ..Default::default() };
/// let skill = Arc::new(tact_skill::learn(&demos, &params).unwrap());
/// let mut controller = Superposition::new(robot, skill, ControllerParams::for_robot(&panda)).unwrap();
/// let q = tact_robot::panda::READY;
/// let mut tau = [0.0; 7];
/// controller.step(&CycleInput { time: 0.0, q: &q, qd: &[0.0; 7], head: None }, &mut tau);
/// assert!(tau.iter().all(|t| t.is_finite()));
/// ```
#[derive(Debug, Clone)]
pub struct Superposition {
    task: TaskSpace,
    zeros: DVector<f64>,
    /// τ before saturation.
    raw: DVector<f64>,
    torques: DVector<f64>,
    /// The torque-rate limit of each joint per cycle [N·m] (the rate times the control period), when
    /// the robot has one ([`ControllerParams::torque_rate_limit`]) and the limiter is on.
    rate_step: Option<DVector<f64>>,
    /// Whether a torque was output since construction or the last reset: the limit is taken around it.
    commanded: bool,
}

impl Superposition {
    /// Mode (a) for `skill` on `robot`.
    pub fn new(
        robot: Arc<RobotModel>,
        skill: Arc<SkillModel>,
        params: ControllerParams,
    ) -> Result<Self, ControlError> {
        let n = robot.dof_count();
        let rate_step = params.torque_rate_limit.map(|rate| {
            let efforts: Vec<f64> = robot.limits().iter().map(|l| l.effort).collect();
            let rates = crate::params::joint_rate_limits(&efforts, Some(rate));
            DVector::from_iterator(n, rates.iter().map(|r| r * params.control_period))
        });
        Ok(Self {
            task: TaskSpace::new(robot, skill, params)?,
            zeros: DVector::zeros(n),
            raw: DVector::zeros(n),
            torques: DVector::zeros(n),
            rate_step,
            commanded: false,
        })
    }

    /// Without the torque-rate limiter (mode (b)'s front end: its QP limits the rate of what it
    /// commands, and its fallback is limited around that).
    pub(crate) fn without_rate_limit(mut self) -> Self {
        self.rate_step = None;
        self
    }

    /// The shared front end (tool state, risk, x̂̈, F_T, f_O of the last cycle).
    pub fn task(&self) -> &TaskSpace {
        &self.task
    }

    /// The shared front end, mutable (mode (b) runs its own dynamics calls in its workspace).
    pub fn task_mut(&mut self) -> &mut TaskSpace {
        &mut self.task
    }

    /// The torques of the last cycle before saturation [N·m].
    pub fn unsaturated_torques(&self) -> &[f64] {
        self.raw.as_slice()
    }

    /// h + J_Tᵀ F_T + J_Oᵀ F_O by RNEA, from the kinematics of the current cycle, into `self.raw`.
    fn superpose(&mut self, qd: &[f64]) {
        let (force, moment) = self.task.task_wrench();
        let repulsion = self.task.repulsion();
        let closest = self.task.closest().copied();
        let tool = self.task.tool_link();
        let point = self.task.tool_point();
        let robot = Arc::clone(&self.task.robot);
        // f_O at x_O, or, ramping after a change of link, shared with the old point (`TaskSpace`).
        let old = self.task.link_switch().map(|(p, share)| (*p, share));
        let data = self.task.data_mut();
        data.clear_external_wrenches();
        let tool_point = data.point_in_world(tool, &point);
        data.add_wrench_at_point(&robot, tool, &-force, &-moment, &tool_point);
        if let Some(c) = closest {
            let share = old.map_or(0.0, |(_, s)| s);
            data.add_force_at_point(
                &robot,
                c.link,
                &(-repulsion * (1.0 - share)),
                &c.point_in_world,
            );
            if let Some((p, share)) = old {
                let at = data.point_in_world(p.link, &p.point_in_link);
                data.add_force_at_point(&robot, p.link, &(-repulsion * share), &at);
            }
        }
        // The kinematics and velocity pass of `TaskSpace::update` at this (q, q̇) are reused.
        let tau = rnea::rnea_with_kinematics(&robot, data, self.zeros.as_slice());
        self.raw.copy_from(tau);
        let damping = self.task.params.joint_damping;
        if damping > 0.0 {
            for (t, v) in self.raw.iter_mut().zip(qd) {
                *t -= damping * v;
            }
        }
    }

    /// Clamps to the effort limits (when asked), replaces anything non-finite by the safe torque, and,
    /// with the robot's torque-rate limit, keeps every joint within its rate of the last command
    /// (`crate::params::joint_rate_limits`, as mode (b) shares the limit; not in the first cycle after
    /// construction or a reset, which has no last command).
    fn finish(&mut self) {
        let robot = &self.task.robot;
        let mut saturated = 0;
        let clamp = self.task.params.saturate;
        let rate_step = self.rate_step.as_ref().filter(|_| self.commanded);
        for (i, (out, raw)) in self.torques.iter_mut().zip(self.raw.iter()).enumerate() {
            let limit = robot.limits()[i].effort;
            let v = if raw.is_finite() { *raw } else { 0.0 };
            let v = if clamp && v.abs() > limit {
                saturated += 1;
                v.clamp(-limit, limit)
            } else {
                v
            };
            // `out` holds the last command (within the effort limits): v clamped toward it stays
            // within them.
            *out = match rate_step {
                Some(step) => v.clamp(*out - step[i], *out + step[i]),
                None => v,
            };
        }
        self.commanded = true;
        self.task.telemetry_mut().saturated_joints = saturated;
    }

    /// The safe torque for a cycle whose input cannot be used: the last torque, unchanged (it was finite
    /// and within the limits), since without a valid state there is nothing better to compute.
    fn hold_last(&mut self) {
        self.commanded = true;
        self.task.telemetry_mut().saturated_joints = 0;
    }
}

impl Superposition {
    /// One cycle into the controller's own buffer, which [`Instrumented::torques`] then holds.
    pub(crate) fn compute(&mut self, input: &CycleInput<'_>) {
        match self.task.update(input) {
            Ok(()) => {
                self.superpose(input.qd);
                self.finish();
            }
            Err(_) => self.hold_last(),
        }
    }
}

impl Controller for Superposition {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.compute(input);
        copy_torques(self.torques.as_slice(), torques);
    }

    fn reset(&mut self) {
        self.task.reset();
        self.torques.fill(0.0);
        self.raw.fill(0.0);
        self.commanded = false;
    }

    fn instrumented(&self) -> Option<&dyn Instrumented> {
        Some(self)
    }
}

impl InstrumentedController for Superposition {
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.compute(input);
        self.torques.as_slice()
    }
}

impl Instrumented for Superposition {
    fn mode(&self) -> &'static str {
        "superposition"
    }

    fn torques(&self) -> &[f64] {
        self.torques.as_slice()
    }

    fn telemetry(&self) -> &Telemetry {
        self.task.telemetry()
    }

    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue)) {
        visit(
            "saturated_joints",
            ModeValue::Count(self.task.telemetry().saturated_joints as u64),
        );
    }
}
