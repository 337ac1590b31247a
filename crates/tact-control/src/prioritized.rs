//! Control mode (b) on the robot: the learned stiffness and the repulsion posed as prioritised QPs over
//! joint torques (SPEC.md section 4), solved by [`tact_qp::QpController`] with Clarabel every cycle.
//!
//! Each cycle fills the QP input from the shared front end: M(q) with the armature and h(q, q̇) from
//! tact-robot; the tool Jacobian (6 rows with an orientation target, else 3) and J̇q̇ at the controlled
//! point; the task acceleration x̂̈ of eq. (1) and, with orientations, ω̇* = K_ω e − D_ω ω; the task
//! weight W_T = K̂(t)/κ_max (the learned precision: the task yields first where the demonstrations
//! varied); the repulsion a_O* = f_O/m_T at x_O with activity r; the optional barrier d ≥ d_min; the
//! posture (rest pose = the first cycle's configuration). The fallback torque is mode (a)'s, which is
//! computed every cycle anyway (saturated and rate-limited by the QP crate when it is used).
use std::sync::Arc;

use nalgebra::{DVector, Matrix3};
use tact_qp::{
    CycleInput as QpInput, Level, LevelStatus, Outcome, QpController, QpSettings, Resolution,
};
use tact_robot::{RobotModel, crba, jacobian, rnea};
use tact_skill::SkillModel;

use crate::error::ControlError;
use crate::interface::{Controller, CycleInput, Telemetry};
use crate::params::ControllerParams;
use crate::superposition::Superposition;

/// Parameters of mode (b) beyond [`ControllerParams`].
#[derive(Debug, Clone, PartialEq)]
pub struct PrioritizedParams {
    /// The QP settings (resolution, weights, tolerances, Clarabel limits). Default: strict, with the
    /// safety level prescribing x_O's acceleration along the repulsion only
    /// ([`tact_qp::SafetyAxes::Normal`]), so that it costs the task one degree of freedom, not three.
    pub qp: QpSettings,
    /// Enforce the distance barrier d ≥ d_min on the closest point. Default false.
    pub barrier: bool,
    /// d_min of the barrier [m]. Default 0.15.
    pub barrier_distance: f64,
    /// Barrier gains k0 [1/s²] and k1 [1/s]. Default 100 and 20.
    pub barrier_gains: (f64, f64),
    /// Orientation gains of the task's angular rows: ω̇* = K_ω e − D_ω ω [1/s², 1/s]. Default 100, 20.
    pub orientation_gains: (f64, f64),
    /// Weight of the angular rows in W_T (the linear rows have K̂(t)/κ_max ∈ [κ_min/κ_max, 1]).
    /// Default 1.
    pub orientation_weight: f64,
    /// Torque-rate limit, as a fraction of each joint's effort limit per cycle. Default 0.05 (the
    /// full range in 20 ms).
    pub rate_limit_fraction: f64,
    /// Posture gains K_post [1/s²] and D_post [1/s]. Default 25 and 10.
    pub posture_gains: (f64, f64),
}

impl Default for PrioritizedParams {
    fn default() -> Self {
        Self {
            qp: QpSettings {
                safety_axes: tact_qp::SafetyAxes::Normal,
                ..QpSettings::default()
            },
            barrier: false,
            barrier_distance: 0.15,
            barrier_gains: (100.0, 20.0),
            orientation_gains: (100.0, 20.0),
            orientation_weight: 1.0,
            rate_limit_fraction: 0.05,
            posture_gains: (25.0, 10.0),
        }
    }
}

/// Mode (b): prioritised QPs over joint torques.
pub struct Prioritized {
    front: Superposition,
    params: PrioritizedParams,
    qp: QpController,
    input: QpInput,
    jacobian: nalgebra::DMatrix<f64>,
    torques: DVector<f64>,
    have_rest: bool,
    fallbacks_on_input: u64,
}

impl std::fmt::Debug for Prioritized {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Prioritized")
            .field("params", &self.params)
            .finish_non_exhaustive()
    }
}

impl Prioritized {
    /// Mode (b) for `skill` on `robot`.
    pub fn new(
        robot: Arc<RobotModel>,
        skill: Arc<SkillModel>,
        params: ControllerParams,
        prioritized: PrioritizedParams,
    ) -> Result<Self, ControlError> {
        let n = robot.dof_count();
        let task_dim = if skill.orientations().is_some() { 6 } else { 3 };
        let qp = QpController::new(n, task_dim, prioritized.qp.clone())
            .map_err(|e| ControlError::Qp(format!("{e:?}")))?;
        let mut input = QpInput::new(n, task_dim);
        for (i, l) in robot.limits().iter().enumerate() {
            input.tau_min[i] = -l.effort;
            input.tau_max[i] = l.effort;
            input.dtau_max[i] = if l.effort.is_finite() {
                prioritized.rate_limit_fraction * l.effort
            } else {
                f64::INFINITY
            };
            input.q_min[i] = l.position_lower;
            input.q_max[i] = l.position_upper;
            input.qdot_max[i] = l.velocity;
        }
        input.barrier.d_min = prioritized.barrier_distance;
        (input.barrier.k0, input.barrier.k1) = prioritized.barrier_gains;
        input.posture.stiffness.fill(prioritized.posture_gains.0);
        input.posture.damping.fill(prioritized.posture_gains.1);
        let front = Superposition::new(robot, skill, params)?;
        Ok(Self {
            front,
            params: prioritized,
            qp,
            input,
            jacobian: nalgebra::DMatrix::zeros(6, n),
            torques: DVector::zeros(n),
            have_rest: false,
            fallbacks_on_input: 0,
        })
    }

    /// The QP controller (its telemetry: statuses, iterations, solve times, fallbacks).
    pub fn qp(&self) -> &QpController {
        &self.qp
    }

    /// The QP input of the last cycle (for recording and replaying cycles).
    pub fn qp_input(&self) -> &QpInput {
        &self.input
    }

    /// The mode (a) controller that computes the front end and the fallback torque.
    pub fn front(&self) -> &Superposition {
        &self.front
    }

    /// Switches between strict and weighted resolution.
    pub fn set_resolution(&mut self, resolution: Resolution) {
        self.qp.set_resolution(resolution);
    }

    /// Fills the QP input from the front end of this cycle.
    fn fill(&mut self, q: &[f64], qd: &[f64]) {
        let input = &mut self.input;
        input.tau_fallback.copy_from_slice(self.front.torques());
        input.q.copy_from_slice(q);
        input.qdot.copy_from_slice(qd);
        if !self.have_rest {
            input.posture.q_rest.copy_from_slice(q);
            self.have_rest = true;
        }
        let task = self.front.task_mut();
        let robot = Arc::clone(&task.robot);
        let (_, _, _, w) = task.tool_state();
        let desired = task.desired_acceleration();
        let target = task.target_orientation();
        let repulsion = task.repulsion();
        let risk = task.telemetry().risk;
        let closest = task.closest().copied();
        let phase_time = task.telemetry().phase_time;
        let virtual_mass = task.params.virtual_mass;
        let tool = task.tool_link();
        let point = task.tool_point();
        let orientation = task.tool_state().2;
        let skill = Arc::clone(&task.skill);

        // Tool: J_T and J̇_T q̇ at the controlled point, from this cycle's kinematics.
        let data = task.data_mut();
        jacobian::jacobian_at_point(&robot, data, tool, &point, &mut self.jacobian);
        let (bias_lin, bias_ang) = jacobian::point_bias_acceleration(data, tool, &point);
        let m = input.task.acc_des.len();
        input.task.jacobian.copy_from(&self.jacobian.rows(0, m));
        input
            .task
            .jdot_qdot
            .fixed_rows_mut::<3>(0)
            .copy_from(&bias_lin);
        input
            .task
            .acc_des
            .fixed_rows_mut::<3>(0)
            .copy_from(&desired);
        if m == 6 {
            input
                .task
                .jdot_qdot
                .fixed_rows_mut::<3>(3)
                .copy_from(&bias_ang);
            let (kw, dw) = self.params.orientation_gains;
            let e = target.map_or(nalgebra::Vector3::zeros(), |t| {
                crate::orientation::orientation_error(&orientation, &t)
            });
            input
                .task
                .acc_des
                .fixed_rows_mut::<3>(3)
                .copy_from(&(kw * e - dw * w));
        }
        // W_T = K̂(t)/κ_max on the linear rows.
        let mut k = [0.0; 9];
        let kmax = skill.params().kp_max;
        let ok = skill.stiffness_at(phase_time, &mut k).is_ok();
        let khat = if ok {
            Matrix3::from_row_slice(&k) / kmax
        } else {
            Matrix3::identity()
        };
        input.task.weight.fill(0.0);
        input
            .task
            .weight
            .fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&khat);
        for i in 3..m {
            input.task.weight[(i, i)] = self.params.orientation_weight;
        }

        // Safety and barrier at x_O.
        match closest {
            Some(c) => {
                jacobian::jacobian_at_point(
                    &robot,
                    data,
                    c.link,
                    &c.point_in_link,
                    &mut self.jacobian,
                );
                input.safety.jacobian.copy_from(&self.jacobian.rows(0, 3));
                let (a, _) = jacobian::point_bias_acceleration(data, c.link, &c.point_in_link);
                input.safety.jdot_qdot.copy_from_slice(a.as_slice());
                input
                    .safety
                    .acc_des
                    .copy_from_slice((repulsion / virtual_mass).as_slice());
                input.safety.activity = risk;
                input.barrier.enabled = self.params.barrier;
                input.barrier.distance = c.distance;
                input.barrier.normal.copy_from_slice(c.direction.as_slice());
            }
            None => {
                input.safety.activity = 0.0;
                input.barrier.enabled = false;
            }
        }

        // Dynamics (the calls recompute this cycle's kinematics at the same q).
        input.mass.copy_from(crba::mass_matrix(&robot, data, q));
        input.bias.copy_from(rnea::bias_forces(&robot, data, q, qd));
    }
}

impl Controller for Prioritized {
    fn mode(&self) -> &'static str {
        match self.qp.settings().resolution {
            Resolution::Strict => "qp-strict",
            Resolution::Weighted => "qp-weighted",
        }
    }

    fn step(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.front.step(input);
        if self.front.telemetry().input_fault.is_some() {
            // Without a valid state there is no QP to pose: mode (a) holds its last (safe) torque.
            self.fallbacks_on_input += 1;
            self.torques.copy_from_slice(self.front.torques());
            return self.torques.as_slice();
        }
        self.fill(input.q, input.qd);
        let tau = self.qp.solve(&self.input);
        self.torques.copy_from(tau);
        self.input.tau_prev.copy_from(&self.torques);
        self.torques.as_slice()
    }

    fn torques(&self) -> &[f64] {
        self.torques.as_slice()
    }

    fn telemetry(&self) -> &Telemetry {
        self.front.telemetry()
    }

    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        let t = self.qp.telemetry();
        let code = |s: LevelStatus| match s {
            LevelStatus::NotRun => 0.0,
            LevelStatus::Inactive => 1.0,
            LevelStatus::FastPath => 2.0,
            LevelStatus::Solved => 3.0,
            LevelStatus::Failed(_) => -1.0,
        };
        visit(
            "outcome",
            if matches!(t.outcome, Outcome::Fallback(_)) {
                1.0
            } else {
                0.0
            },
        );
        visit(
            "fallbacks",
            (t.fallbacks.total() + self.fallbacks_on_input) as f64,
        );
        for (name, level) in [
            ("hard", Level::Hard),
            ("safety", Level::Safety),
            ("task", Level::Task),
            ("posture", Level::Posture),
        ] {
            let l = t.level(level);
            let (status, iterations) = match name {
                "hard" => ("hard_status", "hard_iterations"),
                "safety" => ("safety_status", "safety_iterations"),
                "task" => ("task_status", "task_iterations"),
                _ => ("posture_status", "posture_iterations"),
            };
            visit(status, code(l.status));
            visit(iterations, l.iterations as f64);
        }
        visit("weighted_status", code(t.weighted.status));
        visit("solver_calls", t.solver_calls as f64);
        visit("solver_time_us", t.solver_time * 1e6);
        visit("hard_violation", t.hard_violation);
    }

    fn reset(&mut self) {
        self.front.reset();
        self.torques.fill(0.0);
        self.input.tau_prev.fill(0.0);
        self.have_rest = false;
    }
}
