//! The interface that every control mode implements, so studies and user code can swap modes.
use tact_risk::{HeadPose, HeadSample, TrackingStatus};

use crate::protective::{ProtectiveCounters, ProtectiveState};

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
    /// Every transition of the protective reaction (retreats, holds, re-entries, failed retreats,
    /// escalations, resumes) since construction or the last [`Controller::reset`].
    pub protective_counters: ProtectiveCounters,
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
            protective_counters: ProtectiveCounters::default(),
        }
    }
}

/// A torque controller called every cycle ([`crate::ControllerParams::control_period`] apart, 1 ms by
/// default): the whole contract a controller of a user's own meets to run in tact's loops and studies.
/// Implementations never allocate in [`Self::step`] and never output a non-finite torque.
///
/// tact's own controllers also implement [`Instrumented`] (the paper's quantities of each cycle) and
/// say so through [`Self::instrumented`]; a loop that finds none judges the run by what it sees itself.
///
/// ```
/// use tact_control::{Controller, CycleInput};
/// /// Holds every joint against a spring to zero.
/// struct Spring(f64);
/// impl Controller for Spring {
///     fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
///         for (t, (q, qd)) in torques.iter_mut().zip(input.q.iter().zip(input.qd)) {
///             *t = -self.0 * q - qd;
///         }
///     }
///     fn reset(&mut self) {}
/// }
/// let mut c = Spring(2.0);
/// let mut tau = [0.0; 2];
/// c.step(&CycleInput { time: 0.0, q: &[0.5, -1.0], qd: &[0.0, 0.0], head: None }, &mut tau);
/// assert_eq!(tau, [-1.0, 2.0]);
/// assert!(c.instrumented().is_none());
/// ```
pub trait Controller {
    /// One control cycle: writes the joint torques [N·m] for `input` into `torques` (one per joint).
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]);
    /// Back to the state before the first cycle (phase clock at 0, no head seen).
    fn reset(&mut self);
    /// The controller's report of its cycles, if it gives one (tact's controllers do). Default: none.
    fn instrumented(&self) -> Option<&dyn Instrumented> {
        None
    }
}

/// A value a mode reports beyond the shared [`Telemetry`], typed: a log writes [`ModeValue::code`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeValue {
    /// A measured number (a time, a violation).
    Number(f64),
    /// A count (iterations, calls, joints).
    Count(u64),
    /// How a QP level of mode (b) ended.
    Level(tact_qp::LevelStatus),
    /// Where mode (b)'s protective reaction stands.
    Protective(ProtectiveState),
}

impl ModeValue {
    /// The number a log column holds. A level: 0 not run, 1 inactive, 2 fast path, 3 solved, −1 failed;
    /// the protective state: [`ProtectiveState::code`].
    pub fn code(self) -> f64 {
        match self {
            Self::Number(v) => v,
            Self::Count(c) => c as f64,
            Self::Level(s) => match s {
                tact_qp::LevelStatus::NotRun => 0.0,
                tact_qp::LevelStatus::Inactive => 1.0,
                tact_qp::LevelStatus::FastPath => 2.0,
                tact_qp::LevelStatus::Solved => 3.0,
                tact_qp::LevelStatus::Failed(_) => -1.0,
            },
            Self::Protective(p) => p.code(),
        }
    }
}

/// What tact's controllers report of each cycle: the paper's quantities ([`Telemetry`]) and the mode's
/// own fields. Optional for a user's controller ([`Controller::instrumented`]).
pub trait Instrumented {
    /// A short name of the mode, e.g. `superposition`.
    fn mode(&self) -> &'static str;
    /// The torques of the last cycle [N·m].
    fn torques(&self) -> &[f64];
    /// What the last cycle measured and decided.
    fn telemetry(&self) -> &Telemetry;
    /// The mode's own extra log columns, beyond the shared [`Telemetry`] (which holds the cycle's
    /// outcome and the fallback count). Never allocates.
    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue));
}

/// A controller with its report: what tact's own controllers are, and what a study's built-in
/// controllers are boxed as. Their natural cycle leaves the torques in their own buffer
/// ([`Instrumented::torques`]); [`Controller::step`] copies them into the caller's.
pub trait InstrumentedController: Controller + Instrumented {
    /// One control cycle, the torques left in the controller's own buffer and returned.
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64];
}

impl<C: InstrumentedController + ?Sized> InstrumentedController for Box<C> {
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
        (**self).cycle(input)
    }
}

/// A boxed controller is a controller (so that `Observed<Box<dyn InstrumentedController + Send>, O>`,
/// e.g. of what tact-sim's `build_controller` returns, is one).
impl<C: Controller + ?Sized> Controller for Box<C> {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        (**self).step(input, torques)
    }

    fn reset(&mut self) {
        (**self).reset()
    }

    fn instrumented(&self) -> Option<&dyn Instrumented> {
        (**self).instrumented()
    }
}

impl<C: Instrumented + ?Sized> Instrumented for Box<C> {
    fn mode(&self) -> &'static str {
        (**self).mode()
    }

    fn torques(&self) -> &[f64] {
        (**self).torques()
    }

    fn telemetry(&self) -> &Telemetry {
        (**self).telemetry()
    }

    fn visit_mode_fields(&self, visit: &mut dyn FnMut(&'static str, ModeValue)) {
        (**self).visit_mode_fields(visit)
    }
}

/// Copies a controller's own torque buffer into the caller's, as [`Controller::step`] of a controller that
/// computes into its own buffer does. A caller's buffer of another length than the robot's joints gets
/// zeros: no joint is commanded a torque computed for another one.
pub fn copy_torques(own: &[f64], out: &mut [f64]) {
    if own.len() == out.len() {
        out.copy_from_slice(own);
    } else {
        out.fill(0.0);
    }
}
