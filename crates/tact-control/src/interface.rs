//! The interface that every control mode implements, so studies and user code can swap modes.
use tact_risk::{HeadPose, HeadSample, TrackingStatus};

use crate::protective::ProtectiveState;

/// What a controller receives every cycle.
#[derive(Debug, Clone, Copy)]
pub struct CycleInput<'a> {
    /// Controller time \[s\], non-decreasing.
    pub time: f64,
    /// Measured joint positions q (length n) \[rad\].
    pub q: &'a [f64],
    /// Measured joint velocities q̇ (length n) [rad/s].
    pub qd: &'a [f64],
    /// The head sample received since the last cycle, if any (motion capture runs at ~30 Hz).
    pub head: Option<HeadSample>,
}

/// Why a cycle's input was not used as it came (the controller then outputs its safe torque).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputFault {
    /// q or q̇ has the wrong length.
    WrongLength,
    /// q or q̇ holds NaN or ±∞.
    NotFinite,
}

/// What a control cycle did with its input: the one place that says, in both modes, whether the torque
/// is the mode's own, mode (b)'s fallback, or the held torque of an unusable input.
///
/// Each cycle has exactly one outcome, so each event is counted once: an input fault is not also a
/// fallback ([`Telemetry::input_faults`] counts the one, [`Telemetry::fallbacks`] the other).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CycleOutcome {
    /// No cycle since construction or the last [`Controller::reset`].
    #[default]
    NoCycle,
    /// The mode's own torque: mode (a)'s superposition (clamped to the effort limits when
    /// [`crate::ControllerParams::saturate`]), mode (b)'s QP optimum. Mode (a) has no other outcome
    /// besides [`CycleOutcome::InputFault`].
    Solved,
    /// Mode (b) posed its QP but output its safe fallback torque (mode (a)'s torque of the cycle within the
    /// torque and rate limits), for this reason.
    Fallback(tact_qp::FallbackKind),
    /// The cycle's state (q, q̇, time) could not be used: no torque was computed and the last one is held.
    InputFault(InputFault),
}

impl CycleOutcome {
    /// The input fault, if the cycle had one.
    pub fn input_fault(self) -> Option<InputFault> {
        match self {
            Self::InputFault(f) => Some(f),
            _ => None,
        }
    }

    /// Whether mode (b) fell back this cycle.
    pub fn is_fallback(self) -> bool {
        matches!(self, Self::Fallback(_))
    }
}

/// What every mode reports after each cycle. Vectors are in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// The cycle's time \[s\].
    pub time: f64,
    /// Phase time t of the skill \[s\] (runs at (1 − r) of real time).
    pub phase_time: f64,
    /// Risk r ∈ [0, 1].
    pub risk: f64,
    /// Phase rate α = (1 − r)·α_max [1/s].
    pub phase_rate: f64,
    /// The head's tracking status.
    pub tracking: TrackingStatus,
    /// The head pose this cycle used (the latest sample's, held or predicted to the cycle's time, or the
    /// last known while stale; `None` before the first sample): what `tracking` says of it.
    pub believed_head: Option<HeadPose>,
    /// x_O, the robot point closest to the head \[m\] (NaN while no head is known).
    pub closest_point: [f64; 3],
    /// The link x_O lies on (`None` while no head is known).
    pub closest_link: Option<usize>,
    /// d, the distance from the head to the robot's inflated geometry \[m\] (∞ while no head is known).
    pub distance: f64,
    /// f_O, the repulsive force at x_O \[N\].
    pub repulsion: [f64; 3],
    /// The tool position x \[m\].
    pub tool_position: [f64; 3],
    /// x̂̈, the desired tool acceleration of eq. (1) [m/s²].
    pub desired_acceleration: [f64; 3],
    /// The task wrench F_T = [m_T x̂̈; M_T]: force \[N\] and moment [N·m].
    pub task_force: [f64; 3],
    pub task_moment: [f64; 3],
    /// Number of joints whose torque was clamped to its limit this cycle.
    pub saturated_joints: usize,
    /// What this cycle did: the mode's own torque, mode (b)'s fallback, or an input fault.
    pub outcome: CycleOutcome,
    /// Cycles with an input fault ([`CycleOutcome::InputFault`]) since construction or the last
    /// [`Controller::reset`].
    pub input_faults: u64,
    /// Cycles on which mode (b) fell back ([`CycleOutcome::Fallback`]) since construction or the last
    /// [`Controller::reset`]; always 0 in mode (a). Input faults are not counted here.
    pub fallbacks: u64,
    /// Mode (b): the cycle ran out of its time budget ([`tact_qp::QpSettings::budget`]), where, and
    /// which level's optimum it returned (then the outcome is [`CycleOutcome::Solved`]) or that it
    /// fell back ([`CycleOutcome::Fallback`] with [`tact_qp::FallbackKind::Deadline`]). `None` in
    /// mode (a) and in every cycle that finished in time.
    pub deadline: Option<tact_qp::DeadlineEvent>,
    /// Cycles with a [`Telemetry::deadline`] event since construction or the last
    /// [`Controller::reset`] (mode (b); the qp's own [`tact_qp::Telemetry::deadline_events`] splits
    /// them by cause).
    pub deadline_events: u64,
    /// Mode (b) with the barrier: where its protective reaction stands
    /// ([`crate::protective`]); always [`ProtectiveState::Monitoring`] otherwise.
    pub protective: ProtectiveState,
    /// Times the protective reaction fired since construction or the last [`Controller::reset`].
    pub protective_reactions: u64,
}

impl Default for Telemetry {
    fn default() -> Self {
        Self {
            time: 0.0,
            phase_time: 0.0,
            risk: 0.0,
            phase_rate: 0.0,
            tracking: TrackingStatus::NeverSeen,
            believed_head: None,
            closest_point: [f64::NAN; 3],
            closest_link: None,
            distance: f64::INFINITY,
            repulsion: [0.0; 3],
            tool_position: [0.0; 3],
            desired_acceleration: [0.0; 3],
            task_force: [0.0; 3],
            task_moment: [0.0; 3],
            saturated_joints: 0,
            outcome: CycleOutcome::NoCycle,
            input_faults: 0,
            fallbacks: 0,
            deadline: None,
            deadline_events: 0,
            protective: ProtectiveState::Monitoring,
            protective_reactions: 0,
        }
    }
}

/// A torque controller called every cycle ([`crate::ControllerParams::control_period`] apart, 1 ms by
/// default). Implementations never allocate in [`Self::step`] and never output a non-finite torque.
pub trait Controller {
    /// A short name of the mode, e.g. `superposition`.
    fn mode(&self) -> &'static str;
    /// One control cycle: writes the joint torques into the controller's own buffer and returns it.
    fn step(&mut self, input: &CycleInput<'_>) -> &[f64];
    /// The torques of the last cycle [N·m].
    fn torques(&self) -> &[f64];
    /// What the last cycle measured and decided.
    fn telemetry(&self) -> &Telemetry;
    /// The mode's own extra log columns as named numbers (statuses as codes), beyond the shared
    /// [`Telemetry`] (which holds the cycle's outcome and the fallback count). Never allocates.
    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, f64));
    /// Back to the state before the first cycle (phase clock at 0, no head seen).
    fn reset(&mut self);
}

/// A boxed controller is a controller (so that `Observed<Box<dyn Controller + Send>, O>`, e.g. of
/// what tact-sim's `build_controller` returns, is one).
impl<C: Controller + ?Sized> Controller for Box<C> {
    fn mode(&self) -> &'static str {
        (**self).mode()
    }

    fn step(&mut self, input: &CycleInput<'_>) -> &[f64] {
        (**self).step(input)
    }

    fn torques(&self) -> &[f64] {
        (**self).torques()
    }

    fn telemetry(&self) -> &Telemetry {
        (**self).telemetry()
    }

    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, f64)) {
        (**self).visit_mode_fields(visit)
    }

    fn reset(&mut self) {
        (**self).reset()
    }
}
