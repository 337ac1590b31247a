//! The parameters of a controller, with their defaults.
use tact_risk::MonitorSettings;
use tact_skill::Blend;

/// Parameters shared by every control mode. `Default` gives the documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerParams {
    /// m_T, the virtual mass of the task force f_T = m_T x̂̈ \[kg\]. Default 1.6 kg, the mean eigenvalue of
    /// the WAM's operational-space inertia at the controlled point over the tasks' poses
    /// ([`crate::sizing`]).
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
    /// Risk indicator (σ_d, σ_ω, f_max, α_max), head tracking (timeout) and phase clock settings.
    pub monitor: MonitorSettings,
    /// Name of the tool link, where F_T acts. Default `wam_tool`.
    pub tool_link: String,
    /// The controlled point x in the tool link's frame \[m\], where F_T acts: the point the demonstrations
    /// recorded (e.g. an iron's sole). Default the link's origin.
    pub tool_point: [f64; 3],
    /// The control period \[s\], the time between two calls of [`crate::Controller::step`] (finite, > 0).
    /// Default 0.001 (1 kHz). Mode (b) poses its QP over this step: the next-step joint limits and the
    /// torque-rate limit per cycle ([`crate::PrioritizedParams::rate_limit_fraction`], a rate per
    /// millisecond) are taken over it. Mode (a)'s torque is instantaneous and reads no period. In both
    /// modes the phase clock and the head's tracking advance by the cycles' time stamps, which should be
    /// this period apart.
    pub control_period: f64,
}

impl Default for ControllerParams {
    fn default() -> Self {
        Self {
            virtual_mass: crate::sizing::WAM.virtual_mass,
            damping: None,
            orientation_stiffness: 10.0,
            orientation_damping: 1.0,
            joint_damping: 0.0,
            collision_margin: 0.02,
            blend: Blend::PerState,
            saturate: true,
            monitor: MonitorSettings::default(),
            tool_link: tact_robot::wam::TOOL_LINK.to_string(),
            tool_point: [0.0; 3],
            control_period: 1e-3,
        }
    }
}
