//! The controllers a study can compare, built by name for a task.
use std::sync::Arc;

use tact_control::{Controller, ControllerParams, Prioritized, PrioritizedParams, Superposition};
use tact_qp::Resolution;

use crate::robot::SimError;
use crate::run::TaskSetup;

/// The control modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Mode (a): the paper's force superposition through inverse dynamics.
    Superposition,
    /// Mode (b), strict (lexicographic) priorities.
    QpStrict,
    /// Mode (b), weighted priorities.
    QpWeighted,
}

impl ControllerKind {
    /// From its command-line name.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "superposition" => Some(Self::Superposition),
            "qp-strict" => Some(Self::QpStrict),
            "qp-weighted" => Some(Self::QpWeighted),
            _ => None,
        }
    }
    /// Its command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Superposition => "superposition",
            Self::QpStrict => "qp-strict",
            Self::QpWeighted => "qp-weighted",
        }
    }
}

/// Options of the controllers beyond their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerOptions {
    /// Mode (b): enforce the distance barrier d ≥ d_min.
    pub barrier: bool,
    /// Mode (b): Clarabel's time limit per solve \[s\]; `None` (the default in simulation) for none.
    pub solver_time_limit: Option<f64>,
}

/// The shared parameters for a task: the set-up's tool link, the task's controlled point (the tray, the
/// iron's sole), the control period the scene's step ([`TaskSetup::set_rate`]), and m_T and f_max of the
/// robot's sizing ([`TaskSetup::sizing`]).
pub fn task_params(setup: &TaskSetup) -> ControllerParams {
    let mut params = ControllerParams {
        tool_link: setup.tool_link_name().to_string(),
        tool_point: setup.tool_point,
        control_period: setup.scene.timestep,
        virtual_mass: setup.sizing.virtual_mass,
        ..ControllerParams::default()
    };
    params.monitor.risk.max_force = setup.sizing.max_repulsion;
    params
}

/// Mode (b)'s torque-rate limit for a robot whose joints may change their torque by at most `rate`
/// [N·m/s]: mode (b) takes the limit as one fraction of each joint's effort per millisecond, so the
/// fraction is the one that keeps the strongest joint within `rate` (the weaker ones stay further
/// within it). `None` for a rate that is not finite and positive, or a robot without a finite effort.
pub fn rate_limit_fraction(robot: &tact_robot::RobotModel, rate: f64) -> Option<f64> {
    if !(rate.is_finite() && rate > 0.0) {
        return None;
    }
    let strongest = robot
        .limits()
        .iter()
        .map(|l| l.effort)
        .filter(|e| e.is_finite() && *e > 0.0)
        .fold(0.0f64, f64::max);
    (strongest > 0.0).then(|| rate * 1e-3 / strongest)
}

/// Builds a controller of `kind` for `setup`.
pub fn build_controller(
    kind: ControllerKind,
    setup: &TaskSetup,
    options: &ControllerOptions,
) -> Result<Box<dyn Controller + Send>, SimError> {
    let params = task_params(setup);
    let robot = Arc::clone(&setup.robot);
    let skill = Arc::clone(&setup.skill);
    match kind {
        ControllerKind::Superposition => Ok(Box::new(Superposition::new(robot, skill, params)?)),
        ControllerKind::QpStrict | ControllerKind::QpWeighted => {
            let mut p = PrioritizedParams {
                barrier: options.barrier,
                ..PrioritizedParams::default()
            };
            if let Some(fraction) = setup
                .torque_rate_limit
                .and_then(|rate| rate_limit_fraction(&setup.robot, rate))
            {
                p.rate_limit_fraction = fraction;
            }
            p.qp.resolution = if kind == ControllerKind::QpStrict {
                Resolution::Strict
            } else {
                Resolution::Weighted
            };
            // In simulation only the iteration limit stops a solve: a wall-clock limit would make a run's
            // result depend on how loaded the machine is. The real-time default stays in tact-qp.
            p.qp.solver.time_limit = options.solver_time_limit.unwrap_or(f64::INFINITY);
            Ok(Box::new(Prioritized::new(robot, skill, params, p)?))
        }
    }
}
