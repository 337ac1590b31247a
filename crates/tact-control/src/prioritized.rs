//! Control mode (b) on the robot: the learned stiffness and the repulsion posed as prioritised QPs over
//! joint torques (docs/method.md §4), solved by [`tact_qp::QpController`] with Clarabel every cycle.
//!
//! Each cycle fills the QP input from the shared front end ([`crate::TaskSpace`], the same one mode (a)
//! uses, whose torque is computed every cycle anyway and is the fallback torque):
//!
//! * **Dynamics.** M(q) with the armature and h(q, q̇) from tact-robot; M = LᵀDL is factored here once
//!   (tact-robot's factor, in the tree's sparsity) for the targets below.
//! * **Task (level 3), [`TaskTarget::Wrench`], the default.** The target is the tool acceleration the task
//!   wrench of mode (a), F_T = [m_T x̂̈; M_T], produces in free motion:
//!   a_T* = J_T M⁻¹ (J_Tᵀ F_T − D q̇) + J̇_T q̇ (D: the joint damping of [`ControllerParams`], 0 by default),
//!   6-D (linear, angular) when the skill has orientations, else the 3 linear rows. With no user and no
//!   active limit the tool then accelerates exactly as under mode (a) (mode (a) realises
//!   J_T M⁻¹(τ − h) + J̇_T q̇ with τ − h = J_Tᵀ F_T − D q̇); only the arm's null-space motion differs (the
//!   posture's). [`TaskTarget::Acceleration`] asks for x̂̈ itself (and ω̇* = K_ω e − D_ω ω): on the WAM,
//!   whose operational-space inertia Λ reaches 3.3 times m_T in some directions, a stiffer task than
//!   the paper's there, which can saturate the torques.
//!   The task weight ([`TaskMetric::Inertia`], the default) is W_T = S (Λ/m_T) S with Λ = (J_T M⁻¹ J_Tᵀ)⁻¹
//!   and S the square root of W_K = blockdiag(W_lin, w_o I), W_lin the learned precision
//!   mapped onto the stiffness range, K̂(t)/κ_max ([`TaskWeight::Stiffness`], the default; or the precision
//!   itself, (Σ̂(t) + ρI)⁻¹/λ_max, [`TaskWeight::Precision`]): when the task
//!   cannot be met, it yields first where the demonstrations varied, and where the arm is light (a
//!   residual is weighed as the wrench that would be missing). With [`TaskMetric::Plain`] the rad/s² of
//!   the light wrist weigh like m/s² of the whole arm, and when a limit binds the task chases the wrist's
//!   stiff orientation loop at the expense of the tool's position.
//! * **Safety (level 2), [`tact_qp::SafetyAxes::OneSided`], the default.** The closest point x_O
//!   accelerates away from the user, along â = f_O/|f_O|, at least as much as asked:
//!   âᵀ(J_O q̈ + J̇_O q̇) ≥ âᵀa_O*. With [`SafetyReference::Superposition`] (the default) a_O* is the
//!   acceleration x_O gets under mode (a), J_O M⁻¹(J_Tᵀ F_T − D q̇ + J_Oᵀ f_O) + J̇_O q̇: the task's own
//!   motion at x_O plus what f_O produces there, computed like the task target (mode (a) superposes the
//!   two). The level minimises the row's violation and keeps it for the levels below, so the task keeps
//!   every other freedom, and x_O may move away faster. ([`SafetyReference::Repulsion`], the bound
//!   âᵀJ_O M⁻¹J_Oᵀ f_O on x_O's absolute acceleration, makes x_O accelerate away for as long as the level
//!   is active, whatever the task does.) The level is active while r > 0.02
//!   ([`tact_qp::QpSettings::safety_activation`]): a strict level is all or nothing, and at smaller r
//!   (f_O < 0.6 N, under which mode (a) moves the tool by about a millimetre; a user who watches the
//!   robot stays below r ≈ 0.01-0.02 at any distance, the gaze factor at ω = 0 being e^{−π²/2} ≈ 0.007)
//!   the row would still pin x_O's motion whenever a limit makes the task compromise: with the
//!   threshold at 10⁻³ an attentive user 0.3 m away deflected the tray by 66 mm on the WAM, against
//!   1 mm under mode (a). Below the threshold r still slows the clock (front end).
//! * **Task damping.** The strict task level minimises ½‖e‖²_{W_T} + ½ρ‖q̈ − q̈⁰‖²_M, ρ = 1
//!   ([`tact_qp::QpSettings::task_damping`]), with q̈⁰ the closed-form hierarchy without inequalities:
//!   exact (q̈ = q̈⁰) when nothing binds; when the safety row or a limit binds, the task yields as little
//!   as it can without sending the arm far from q̈⁰. ρ = 1 is the weight of the task's stiffest
//!   direction (W_lin's eigenvalues lie in [κ_min/κ_max, 1]): no direction of the task is cheaper to give
//!   up than a departure from q̈⁰, so a binding safety row never makes the task yield along its soft
//!   directions beyond what the superposition of mode (a) does (docs/method.md §4.4 has the measurements). Undamped (ρ = 0) the task met a safety row at the
//!   wrist through the arm's null space at any cost, up to the torque limits (an algorithmic
//!   singularity), and an ironing run with a wrist joint at its limit oscillated. The posture then acts
//!   through q̈⁰ (level 4 has nothing left).
//! * **Barrier (level 1, optional).** h = d − 3σ_p − d_min on the closest point, ḧ + k₁ḣ + k₀h ≥ 0,
//!   with the head predicted to the controller's time and its velocity ẋ_U estimated by tact-risk's
//!   tracker ([`tact_risk::prediction`]: latency compensated, speed bounded), and σ_p the prediction's
//!   standard deviation at its largest until the next sample is due (constant between frames, growing
//!   once a frame is late: `PredictorSettings::sigma_over_frame`).
//! * **Hard limits (level 1).** Effort limits; the torque-rate limit of
//!   [`ControllerParams::torque_rate_limit`] (the robot's own, shared by the joints in proportion to their
//!   efforts, or 50 times each effort per second; a cycle of dt allows the rate times dt); the URDF's joint speed limits on the next step's velocity
//!   and its position limits on the next step's position and as a velocity damper q̇ ≤ 10·(q_max − q)
//!   ([`tact_qp::JointLimitForm::Damper`]): with the next step alone, a joint reached its limit faster
//!   than its rate-limited torque could stop it and overshot it. The step dt is
//!   [`ControllerParams::control_period`]; these constants are the QP's [`tact_qp::QpProblem`], built once
//!   here, and each cycle fills only the QP's [`tact_qp::CycleInput`].
//! * **Posture (level 4).** q̈ = K_post(q_rest − q) − D_post q̇ in the metric M
//!   ([`tact_qp::PostureMetric::Inertia`]: the dynamically consistent null space, as a task wrench
//!   resolves the redundancy), with q_rest the configuration of the first cycle after construction or
//!   [`Controller::reset`].
//! * **Weighted resolution.** One QP after level 1 with weights 100·r (safety, one-sided: ½s²), 1
//!   (task) and 10⁻²·κ_min/κ_max (posture, metric M; the regulariser of the QP, which plays the task
//!   damping's part: 10⁻² of the task's softest direction, whose stiffness weight is κ_min/κ_max; with a
//!   fixed 10⁻² the posture outweighed the soft directions of the WAM's [125, 1875] range and the tool
//!   acceleration in free motion departed from mode (a)'s by up to 0.58 of its size).
//!
//! In the first cycle after construction or a reset there is no previous command: the torque-rate
//! limit is taken around mode (a)'s torque of that cycle. (After an input fault in the first cycles,
//! the held torque, 0 N·m, was a command: the limit is taken around it.)
//!
//! **Cycle budget.** [`tact_qp::QpSettings::budget`] (default half the control period) counts from the
//! start of [`Controller::step`], the front end and the QP's input included. When it runs out, the cycle
//! returns the optimum of the last QP level it finished (within every hard limit; the outcome stays
//! [`CycleOutcome::Solved`]) or, when level 1 did not finish, the fallback torque, and
//! [`Telemetry::deadline`] says where; [`Telemetry::deadline_events`] counts them. Like Clarabel's own
//! time limit the budget is a wall-clock limit and is off while `qp.solver.time_limit` is infinite
//! (tact-sim's setting, so that a simulated run does not depend on the machine's load).
//!
//! The shared [`Telemetry`] says what each cycle did ([`Telemetry::outcome`]): the QP's optimum
//! ([`CycleOutcome::Solved`]), its fallback torque ([`CycleOutcome::Fallback`], counted in
//! [`Telemetry::fallbacks`]; the QP's own [`tact_qp::Telemetry::fallbacks`] splits them by kind, since
//! construction), or an input fault ([`CycleOutcome::InputFault`], counted in [`Telemetry::input_faults`]
//! only: no QP is posed and the last torque is held). [`Controller::visit_mode_fields`] gives the QP's
//! extra log columns (level statuses, iterations, solve times, violations).
//!
//! The WAM's speed limits (0.75 rad/s on J1 and J2, 2.5 rad/s on J7) are below what the synthetic tray
//! task asks (mode (a), which has no limits, reaches 1.4 rad/s on J1): mode (b) carries the tray slower
//! in the middle of the transport and catches up at the end.
use std::sync::Arc;
use std::time::Instant;

use nalgebra::{DMatrix, DVector};
use tact_qp::{
    CycleInput as QpInput, JointLimitForm, Level, Outcome, PostureMetric, QpController, QpProblem,
    QpSettings, Resolution, SafetyAxes,
};
use tact_robot::RobotModel;
use tact_skill::SkillModel;

use crate::error::ControlError;
use crate::interface::{
    Controller, CycleInput, CycleOutcome, Instrumented, InstrumentedController, ModeValue,
    Telemetry, copy_torques,
};
use crate::params::ControllerParams;
use crate::protective::{ProtectiveParams, ProtectiveReaction};
use crate::superposition::Superposition;

mod fill;
mod reaction;

/// Standard deviations of the head prediction that the barrier keeps between the predicted head and
/// d_min: 3σ covers the head's true position along the normal 99.9 % of the time under the filter's
/// model.
pub const BARRIER_SIGMAS: f64 = 3.0;

/// The most further links [`PrioritizedParams::barrier_links`] takes: more than a serial arm has.
pub const MAX_BARRIER_LINKS: usize = 12;

/// The most object points [`PrioritizedParams::object_points_in_tool`] takes.
pub const MAX_OBJECT_POINTS: usize = 4;

/// What the task level asks of the tool.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TaskTarget {
    /// The acceleration mode (a)'s task wrench F_T = [m_T x̂̈; M_T] produces in free motion:
    /// a_T* = J_T M⁻¹(J_Tᵀ F_T − D q̇) + J̇_T q̇ (the default; consistent with mode (a)).
    #[default]
    Wrench,
    /// x̂̈ exactly (and, with orientations, ω̇* = K_ω e − D_ω ω with
    /// [`PrioritizedParams::orientation_gains`]): J_T q̈ + J̇_T q̇ = [x̂̈; ω̇*]. A stiffer task on the WAM
    /// wherever its operational-space inertia exceeds m_T (up to 3.3 times).
    Acceleration,
}

/// The reference acceleration a_O* of x_O that the safety level prescribes (along â for the
/// one-sided and normal forms).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SafetyReference {
    /// The acceleration x_O gets under mode (a): J_O M⁻¹(J_Tᵀ F_T − D q̇ + J_Oᵀ f_O) + J̇_O q̇ (the default).
    /// One-sided, the closest point moves away at least as much as under mode (a).
    #[default]
    Superposition,
    /// The acceleration f_O alone produces at x_O: J_O M⁻¹ J_Oᵀ f_O. One-sided, x_O must accelerate away
    /// (in absolute terms) at least this much while the level is active.
    Repulsion,
    /// f_O/m_T (the first version of this controller).
    VirtualMass,
}

/// The metric in which the task level measures its residual e = J_T q̈ + J̇_T q̇ − a_T* (it matters only
/// when the task cannot be met: a limit binds, or the safety level takes a freedom).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TaskMetric {
    /// W_T = S (Λ/m_T) S with S = W_K^{1/2} and Λ = (J_T M⁻¹ J_Tᵀ)⁻¹ the operational-space inertia at the
    /// tool (the default): the residual is measured in the kinetic metric, as the missing wrench (Λe)
    /// would be felt, shaped by the learned precision W_K. Directions in which the arm is light (the
    /// wrist's rotations) are cheap to give up, heavy ones dear; with W_K = I this is the metric in
    /// which the arm itself resolves a constraint (Gauss' principle).
    #[default]
    Inertia,
    /// W_T = W_K = blockdiag(W_lin, w_o I): acceleration residuals as they are (m/s² and rad/s² mixed).
    Plain,
}

/// What the task level's weight W_K is made of: how much each direction of the tool's residual costs, by
/// phase.
///
/// Measured: on the claims (`tests/claims.rs`, strict, seed 1) both weights pass every claim (the early
/// user looking away deflects the tray 121 mm against 28 mm late with the precision, 83 against 21 mm with
/// the stiffness). Off the claims' set-ups the precision misbehaves where the safety row binds late in the
/// movement: with a head 0.2 m beside the tray's path at 0.75 of the movement (seed 5) the task gave up its
/// soft directions (10⁻³ of the stiffest) wholesale and the tray went 226 mm off its path and ended 30 mm
/// from its goal, against 32 mm and 9 mm with the stiffness weight. Under the weighted resolution, where the
/// task shares one QP with the posture regulariser, the precision's soft directions also yield to the
/// posture in free motion: the tool acceleration departed from mode (a)'s by up to 2.7 times its size over
/// random tray states (`tests/prioritized.rs`; under 0.5 with the stiffness weight), and a user walking into
/// the arm came to 14.7 cm of it against a barrier at 15 cm. The stiffness is therefore the default.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum TaskWeight {
    /// The rescaled stiffness W_K = K̂(t)/κ_max, eigenvalues in [κ_min/κ_max, 1] (the default): the learned
    /// precision mapped affinely onto the stiffness range by eq. (4), so the contrast is κ_max/κ_min (15 on
    /// the WAM's sizing).
    #[default]
    Stiffness,
    /// The learned precision itself, as docs/method.md §4 level 3 words it: W_K = (Σ̂(t) + ρI)⁻¹/λ_max with
    /// ρ the regularisation the skill was learned with (in data units) and λ_max the largest eigenvalue of
    /// any (Σ_i^x + ρI)⁻¹, so W_K ∈ (0, 1] keeps the whole contrast that the demonstrations show (three orders
    /// of magnitude on the synthetic tasks).
    Precision,
}

/// Parameters of mode (b) beyond [`ControllerParams`].
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
#[derive(Debug, Clone, PartialEq)]
pub struct PrioritizedParams {
    /// The QP settings (resolution, weights, tolerances, Clarabel limits, joint-limit form). Default:
    /// strict, the one-sided safety level ([`SafetyAxes::OneSided`]) active above r = 0.02, the joint
    /// position limits also as a velocity damper of gain 10/s ([`JointLimitForm::Damper`]), the posture
    /// in the metric M ([`PostureMetric::Inertia`]), task damping ρ = 1, weighted posture weight
    /// 10⁻² (applied times the skill's κ_min/κ_max, see the module docs), a kept level-1 violation relaxed by 10⁻³ of itself per level
    /// ([`tact_qp::Tolerances::violation_margin`]); otherwise tact-qp's defaults (see the module docs).
    pub qp: QpSettings,
    /// The task level's target. Default [`TaskTarget::Wrench`].
    pub task_target: TaskTarget,
    /// The safety level's reference acceleration. Default [`SafetyReference::Superposition`].
    pub safety_reference: SafetyReference,
    /// Enforce the distance barrier d ≥ d_min on the closest point. Default false.
    pub barrier: bool,
    /// d_min of the barrier \[m\] (on the distance to the robot's geometry inflated by the collision
    /// margin, the d of the risk indicator). Default 0.15.
    pub barrier_distance: f64,
    /// Barrier gains k0 [1/s²] and k1 [1/s]. Default 100 and 20.
    pub barrier_gains: (f64, f64),
    /// Use the head's estimated velocity in the barrier's ḣ. Default true.
    pub barrier_head_velocity: bool,
    /// Further links that get a barrier row of their own (at most [`MAX_BARRIER_LINKS`]): the
    /// links nearest the head after x_O's, each at its own closest point. x_O's row alone leaves the
    /// other links free in a cycle, and where the closest point alternates between two links (the
    /// elbow and the wrist) their distance slides down between switches. Default 3; 0 is x_O's row
    /// alone.
    pub barrier_links: usize,
    /// Points of the carried object in the tool link's frame \[m\] (its bottom's corners) that get a
    /// barrier row against the known table ([`ProtectiveParams::table`]; at most
    /// [`MAX_OBJECT_POINTS`]): h = the point's height above the top, n = up, d_min = 0, imposed
    /// while the point lies over the top within [`ProtectiveParams::table_clearance`] and a head's
    /// barrier row asks to move away (−k₁ḣ − k₀h > 0). The QP's model has no contact: without
    /// these rows it counts a push of x_O into the table, which the table takes, as the barrier met.
    /// Default none (tact-sim gives its task object's).
    pub object_points_in_tool: Vec<[f64; 3]>,
    /// Orientation gains of the angular rows under [`TaskTarget::Acceleration`]: ω̇* = K_ω e − D_ω ω
    /// [1/s², 1/s]. Default 100, 20. (Under [`TaskTarget::Wrench`] the orientation PD of mode (a),
    /// [`ControllerParams::orientation_stiffness`] and `orientation_damping`, acts through M_T.)
    pub orientation_gains: (f64, f64),
    /// The metric of the task residual. Default [`TaskMetric::Inertia`].
    pub task_metric: TaskMetric,
    /// What the linear rows of W_K are made of. Default [`TaskWeight::Stiffness`].
    pub task_weight: TaskWeight,
    /// Weight w_o of the angular rows in W_K = blockdiag(W_lin, w_o I) (the linear rows W_lin as
    /// [`TaskWeight`] says, eigenvalues in (0, 1]). Default 1.
    pub orientation_weight: f64,
    /// Posture gains K_post [1/s²] and D_post [1/s]. Default 25 and 10.
    pub posture_gains: (f64, f64),
    /// The protective reaction when the barrier cannot be met ([`crate::protective`]; it acts only
    /// with [`Self::barrier`]). Default [`ProtectiveParams::default`], enabled.
    pub protective: ProtectiveParams,
}

impl Default for PrioritizedParams {
    fn default() -> Self {
        Self {
            qp: QpSettings {
                safety_axes: SafetyAxes::OneSided,
                joint_limits: JointLimitForm::Damper {
                    gain: 10.0,
                    speed_gain: None,
                },
                posture_metric: PostureMetric::Inertia,
                task_damping: 1.0,
                safety_activation: 0.02,
                tolerances: tact_qp::Tolerances {
                    violation_margin: 1e-3,
                    ..tact_qp::Tolerances::default()
                },
                weights: tact_qp::Weights {
                    posture: 1e-2,
                    ..tact_qp::Weights::default()
                },
                ..QpSettings::default()
            },
            task_target: TaskTarget::default(),
            safety_reference: SafetyReference::default(),
            barrier: false,
            barrier_distance: 0.15,
            barrier_gains: (100.0, 20.0),
            barrier_head_velocity: true,
            barrier_links: 3,
            object_points_in_tool: Vec::new(),
            orientation_gains: (100.0, 20.0),
            task_metric: TaskMetric::default(),
            task_weight: TaskWeight::default(),
            orientation_weight: 1.0,
            posture_gains: (25.0, 10.0),
            protective: ProtectiveParams::default(),
        }
    }
}

/// Mode (b): prioritised QPs over joint torques.
pub struct Prioritized {
    front: Superposition,
    params: PrioritizedParams,
    qp: QpController,
    input: QpInput,
    n: usize,
    /// 6×n Jacobian scratch (the closest point's).
    jacobian: DMatrix<f64>,
    /// The tool's 6×n Jacobian at the controlled point.
    tool_jacobian: DMatrix<f64>,
    /// L⁻¹ J_Tᵀ (n×6).
    y: DMatrix<f64>,
    /// M⁻¹(J_Tᵀ F_T − D q̇) and M⁻¹ J_Oᵀ f_O.
    qdd_task: DVector<f64>,
    qdd_repulsion: DVector<f64>,
    torques: DVector<f64>,
    /// M⁻¹(τ − h): the joint accelerations the applied torque produces (the barrier's check).
    qdd_applied: DVector<f64>,
    /// Each link's closest point to the head this cycle (the further barrier rows' candidates), and
    /// which of them already have a row.
    link_points: Vec<Option<tact_robot::ClosestPoint>>,
    link_taken: Vec<bool>,
    protective: ProtectiveReaction,
    have_rest: bool,
    /// Whether a torque was output since construction or the last reset (the held one of an input
    /// fault included): then the torque-rate limit is taken around it.
    commanded: bool,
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
        if let Some(e) = params.out_of_range().or_else(|| prioritized.out_of_range()) {
            return Err(ControlError::Parameter {
                name: e.path,
                value: e.value,
            });
        }
        // The weighted posture is the QP's regulariser: relative to the task's softest direction, whose
        // weight is κ_min/κ_max of the stiffest, so that it stays a regulariser whatever the learned range.
        let mut qp_settings = prioritized.qp.clone();
        let (kmin, kmax) = (skill.params().kp_min, skill.params().kp_max);
        if kmax > 0.0 && kmin > 0.0 {
            qp_settings.weights.posture *= kmin / kmax;
        }
        let mut problem = QpProblem::new(n, task_dim).with_barrier_points(
            prioritized.barrier_links + prioritized.object_points_in_tool.len(),
        );
        problem.dt = params.control_period;
        let efforts: Vec<f64> = robot.limits().iter().map(|l| l.effort).collect();
        let rates = crate::params::joint_rate_limits(&efforts, params.torque_rate_limit);
        for (i, l) in robot.limits().iter().enumerate() {
            problem.tau_min[i] = -l.effort;
            problem.tau_max[i] = l.effort;
            problem.tau_rate_max[i] = rates[i];
            problem.q_min[i] = l.position_lower;
            problem.q_max[i] = l.position_upper;
            problem.qdot_max[i] = l.velocity;
        }
        problem.barrier.d_min = prioritized.barrier_distance;
        (problem.barrier.k0, problem.barrier.k1) = prioritized.barrier_gains;
        problem.posture.stiffness.fill(prioritized.posture_gains.0);
        problem.posture.damping.fill(prioritized.posture_gains.1);
        let qp = QpController::new(problem, qp_settings)?;
        let input = QpInput::for_problem(qp.problem());
        let links = robot.links().len();
        let front = Superposition::new(robot, skill, params)?.without_rate_limit();
        let protective = ProtectiveReaction::new(prioritized.protective);
        Ok(Self {
            front,
            params: prioritized,
            qp,
            input,
            n,
            jacobian: DMatrix::zeros(6, n),
            tool_jacobian: DMatrix::zeros(6, n),
            y: DMatrix::zeros(n, 6),
            qdd_task: DVector::zeros(n),
            qdd_repulsion: DVector::zeros(n),
            torques: DVector::zeros(n),
            qdd_applied: DVector::zeros(n),
            link_points: vec![None; links],
            link_taken: vec![false; links],
            protective,
            have_rest: false,
            commanded: false,
        })
    }

    /// The QP controller (its telemetry: statuses, iterations, solve times, fallbacks).
    pub fn qp(&self) -> &QpController {
        &self.qp
    }

    /// The QP controller, mutable (e.g. to inject faults in tests, or to switch fast paths off).
    pub fn qp_mut(&mut self) -> &mut QpController {
        &mut self.qp
    }

    /// The QP input of the last cycle (for recording and replaying cycles; the constants are
    /// `qp().problem()`).
    pub fn qp_input(&self) -> &QpInput {
        &self.input
    }

    /// The mode (a) controller that computes the front end and the fallback torque.
    pub fn front(&self) -> &Superposition {
        &self.front
    }

    /// The parameters.
    pub fn params(&self) -> &PrioritizedParams {
        &self.params
    }

    /// Switches between strict and weighted resolution.
    pub fn set_resolution(&mut self, resolution: Resolution) {
        self.qp.set_resolution(resolution);
    }

    /// Writes the number of joints at their effort limit into the common telemetry (mode (a)'s front
    /// end counted its own torque's saturation).
    fn count_saturation(&mut self) {
        let mut saturated = 0;
        for i in 0..self.n {
            let problem = self.qp.problem();
            let (lo, hi) = (problem.tau_min[i], problem.tau_max[i]);
            let t = self.torques[i];
            let tol = 1e-9 * (1.0 + hi.abs().max(lo.abs()).min(1e6));
            if t >= hi - tol || t <= lo + tol {
                saturated += 1;
            }
        }
        self.front.task_mut().telemetry_mut().saturated_joints = saturated;
    }
}

impl Prioritized {
    /// One cycle into the controller's own buffer, which [`Instrumented::torques`] then holds.
    fn compute(&mut self, input: &CycleInput<'_>) {
        // The cycle's budget counts from here: the front end and the QP's input are part of it.
        let start = Instant::now();
        let held = self.protective.holds_clock();
        self.front.task_mut().monitor_mut().set_clock_held(held);
        self.front.compute(input);
        if self.front.telemetry().outcome.input_fault().is_some() {
            // Without a valid state there is no QP to pose: the last torque is held (it met the torque
            // limits, and holding it meets the rate limit). The front end counted the input fault; it is
            // not a fallback. A held torque is a command: the next one is rate-limited around it.
            self.commanded = true;
            return;
        }
        self.fill(input.q, input.qd);
        self.apply_protective();
        let tau = self.qp.solve_from(&self.input, start);
        self.torques.copy_from(tau);
        self.input.tau_prev.copy_from(&self.torques);
        self.commanded = true;
        self.count_saturation();
        self.react();
        let qp_telemetry = self.qp.telemetry();
        let outcome = match qp_telemetry.outcome {
            Outcome::Fallback(kind) => CycleOutcome::Fallback(kind),
            // A deadline's answer is a QP level's optimum within every hard limit: the mode's own
            // torque, with the event in `Telemetry::deadline`. (`NoCycle` cannot follow a solve.)
            Outcome::Optimal | Outcome::Deadline(_) | Outcome::NoCycle => CycleOutcome::Solved,
        };
        let deadline = qp_telemetry.deadline;
        let telemetry = self.front.task_mut().telemetry_mut();
        telemetry.outcome = outcome;
        telemetry.deadline = deadline;
        if deadline.is_some() {
            telemetry.deadline_events += 1;
        }
        if outcome.is_fallback() {
            telemetry.fallbacks += 1;
        }
    }
}

impl InstrumentedController for Prioritized {
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
        self.compute(input);
        self.torques.as_slice()
    }
}

impl Instrumented for Prioritized {
    fn mode(&self) -> &'static str {
        match self.qp.settings().resolution {
            Resolution::Strict => "qp-strict",
            Resolution::Weighted => "qp-weighted",
        }
    }

    fn torques(&self) -> &[f64] {
        self.torques.as_slice()
    }

    fn telemetry(&self) -> &Telemetry {
        self.front.telemetry()
    }

    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue)) {
        let t = self.qp.telemetry();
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
            visit(status, ModeValue::Level(l.status));
            visit(iterations, ModeValue::Count(l.iterations as u64));
        }
        visit("weighted_status", ModeValue::Level(t.weighted.status));
        visit("solver_calls", ModeValue::Count(t.solver_calls as u64));
        visit("solver_time_us", ModeValue::Number(t.solver_time * 1e6));
        visit("hard_violation", ModeValue::Number(t.hard_violation));
        visit("safety_violation", ModeValue::Number(t.safety_violation));
        visit("qp_cycle_us", ModeValue::Number(t.cycle_time * 1e6));
        visit(
            "protective_state",
            ModeValue::Protective(self.protective.state()),
        );
    }
}

impl Controller for Prioritized {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        self.compute(input);
        copy_torques(self.torques.as_slice(), torques);
    }

    fn instrumented(&self) -> Option<&dyn Instrumented> {
        Some(self)
    }

    fn reset(&mut self) {
        self.front.reset();
        self.qp.reset();
        self.torques.fill(0.0);
        self.input.tau_prev.fill(0.0);
        self.protective.reset();
        self.have_rest = false;
        self.commanded = false;
    }
}
