//! The parameters of a controller: the per-robot values from the robot's description, the rest with
//! documented defaults.
use tact_risk::MonitorSettings;
use tact_robot::RobotDescription;
use tact_robot::sizing::TaskSizing;
use tact_skill::Blend;

/// The safety margin around the robot's collision shapes \[m\], [`ControllerParams::collision_margin`]'s
/// default.
pub const DEFAULT_COLLISION_MARGIN: f64 = 0.02;

/// The control period of a 1 kHz loop \[s\], [`ControllerParams::control_period`]'s default.
pub const DEFAULT_CONTROL_PERIOD: f64 = 1e-3;

/// Parameters shared by every control mode. [`ControllerParams::for_robot`] takes every per-robot value
/// from the robot's description (there is no robot-independent default: a virtual mass, a tool link and a
/// repulsion that fit one arm do not fit another); the other fields have the documented defaults.
///
/// ```
/// use tact_control::ControllerParams;
/// use tact_robot::RobotDescription;
/// let params = ControllerParams::for_robot(&RobotDescription::panda());
/// assert_eq!(params.tool_link, "panda_flange");
/// assert_eq!(params.virtual_mass, 5.3);
/// assert_eq!(params.torque_rate_limit, Some(1000.0));
/// ```
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerParams {
    /// m_T, the virtual mass of the task force f_T = m_T x̂̈ \[kg\]: the robot's sizing
    /// ([`crate::sizing`], the mean eigenvalue of its operational-space inertia at the controlled point
    /// over the tasks' poses; 1.6 kg on the WAM, 5.3 kg on the Panda).
    pub virtual_mass: f64,
    /// κ^V of eq. (1) [1/s]. `None` (the default) keeps the value the skill was learned with.
    pub damping: Option<f64>,
    /// Stiffness of the orientation PD, M_T = K_o·e − D_o·ω, toward the demonstrated orientation
    /// [N·m/rad]. Default 10.
    pub orientation_stiffness: f64,
    /// Damping of the orientation PD [N·m·s/rad]. Default 1.
    pub orientation_damping: f64,
    /// Viscous joint damping added to the torques, −D·q̇ [N·m·s/rad]. Not in the paper: default 0.
    pub joint_damping: f64,
    /// Safety margin added around the robot's collision shapes before x_O and d are computed \[m\].
    /// Default 0.02.
    pub collision_margin: f64,
    /// Form of eq. (1). Default: the per-state form of the paper.
    pub blend: Blend,
    /// Whether torques are clamped to the URDF effort limits (and counted). Default true.
    pub saturate: bool,
    /// Risk indicator (σ_d, σ_ω, f_max, α_max), head tracking (timeout) and phase clock settings; f_max
    /// ([`tact_risk::RiskParams::max_force`]) is the robot's sizing.
    pub monitor: MonitorSettings,
    /// Name of the tool link, where F_T acts: the description's (`wam_tool`, `panda_flange`).
    pub tool_link: String,
    /// The controlled point x in the tool link's frame \[m\], where F_T acts: the point the demonstrations
    /// recorded (e.g. an iron's sole). Default the link's origin.
    pub tool_point: [f64; 3],
    /// The control period \[s\], the time between two calls of [`crate::Controller::step`] (finite, > 0).
    /// Default [`DEFAULT_CONTROL_PERIOD`] (1 kHz). Mode (b) poses its QP over this step: the next-step
    /// joint limits and the torque-rate limit per cycle are taken over it. Mode (a)'s torque is
    /// instantaneous and reads no period. In both modes the phase clock and the head's tracking advance
    /// by the cycles' time stamps, which should be this period apart.
    pub control_period: f64,
    /// The robot's own torque-rate limit [N·m/s] (the description's: 1000 on the Franka), or `None` where
    /// it has none. Mode (b) keeps every commanded torque within it: joint i may change by
    /// rate·τ_max,i/τ_max of the strongest joint per second, so the strongest joint gets the whole limit
    /// and the weaker ones the same share of their effort. Without a limit each joint may change by 50
    /// times its effort limit per second (from 0 to the limit in 20 ms). Mode (a) (and the baselines
    /// built on it) clamps its torque to the same per-joint rates when a limit is given, and has no
    /// rate limit without one (the paper's torque, as on the WAM).
    pub torque_rate_limit: Option<f64>,
}

/// With no robot-given limit, a joint's torque may change by this many times its effort limit per second.
pub const DEFAULT_RATE_PER_EFFORT: f64 = 50.0;

/// The torque-rate limit of each joint [N·m/s] for the efforts `efforts` under `torque_rate_limit`
/// ([`ControllerParams::torque_rate_limit`]). A joint without a finite effort gets no limit (∞).
pub fn joint_rate_limits(efforts: &[f64], torque_rate_limit: Option<f64>) -> Vec<f64> {
    let strongest = efforts
        .iter()
        .copied()
        .filter(|e| e.is_finite() && *e > 0.0)
        .fold(0.0f64, f64::max);
    efforts
        .iter()
        .map(|&effort| {
            if !effort.is_finite() {
                return f64::INFINITY;
            }
            match torque_rate_limit {
                Some(rate) if strongest > 0.0 => rate * effort / strongest,
                _ => DEFAULT_RATE_PER_EFFORT * effort,
            }
        })
        .collect()
}

impl ControllerParams {
    /// The parameters of a controller for `robot`: its tool link, m_T and f_max from its sizing, its
    /// torque-rate limit, and the documented defaults for the rest.
    pub fn for_robot(robot: &RobotDescription) -> Self {
        Self::with_sizing(&robot.tool_link, &robot.sizing, robot.torque_rate_limit)
    }

    /// The parameters of a controller driving `tool_link` with the gains `sizing` (m_T and f_max) and
    /// the torque-rate limit `torque_rate_limit` [N·m/s], the documented defaults for the rest: for a robot
    /// without a [`RobotDescription`].
    pub fn with_sizing(
        tool_link: &str,
        sizing: &TaskSizing,
        torque_rate_limit: Option<f64>,
    ) -> Self {
        let mut monitor = MonitorSettings::default();
        monitor.risk.max_force = sizing.max_repulsion;
        Self {
            virtual_mass: sizing.virtual_mass,
            damping: None,
            orientation_stiffness: 10.0,
            orientation_damping: 1.0,
            joint_damping: 0.0,
            collision_margin: DEFAULT_COLLISION_MARGIN,
            blend: Blend::PerState,
            saturate: true,
            monitor,
            tool_link: tool_link.to_string(),
            tool_point: [0.0; 3],
            control_period: DEFAULT_CONTROL_PERIOD,
            torque_rate_limit,
        }
    }
}
