//! The controllers a study can compare, built by name for a task.
use std::sync::Arc;

use tact_control::{
    Baseline, BaselineController, ControlError, ControllerParams, InstrumentedController,
    ParamError, ParamSet, Prioritized, PrioritizedParams, Superposition, TableTop,
};
use tact_qp::Resolution;
use tact_risk::SeparationParams;

use crate::robot::SimError;
use crate::run::TaskSetup;
use crate::scene::TaskObject;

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
    /// Baseline: mode (a) with one constant stiffness ([`ControllerOptions::stiffness`]).
    Impedance,
    /// Baseline: mode (a) with a risk from the distance alone (no gaze).
    DistanceOnly,
    /// Baseline: speed and separation monitoring after ISO/TS 15066 ([`ControllerOptions::separation`]).
    Ssm,
    /// Baseline: the task alone, no safety.
    TaskOnly,
}

/// Every controller's command-line name, tact's modes first, then the baselines.
pub const CONTROLLER_KINDS: &[ControllerKind] = &[
    ControllerKind::Superposition,
    ControllerKind::QpStrict,
    ControllerKind::QpWeighted,
    ControllerKind::Impedance,
    ControllerKind::DistanceOnly,
    ControllerKind::Ssm,
    ControllerKind::TaskOnly,
];

impl ControllerKind {
    /// From its command-line name.
    pub fn parse(name: &str) -> Option<Self> {
        CONTROLLER_KINDS.iter().copied().find(|k| k.name() == name)
    }
    /// Its command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Superposition => "superposition",
            Self::QpStrict => "qp-strict",
            Self::QpWeighted => "qp-weighted",
            Self::Impedance => "impedance",
            Self::DistanceOnly => "distance-only",
            Self::Ssm => "ssm",
            Self::TaskOnly => "task-only",
        }
    }

    /// Whether it is mode (b), to which the barrier applies.
    pub fn is_qp(self) -> bool {
        matches!(self, Self::QpStrict | Self::QpWeighted)
    }
}

/// Options of the controllers beyond their defaults.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerOptions {
    /// Mode (b): enforce the distance barrier d ≥ d_min.
    pub barrier: bool,
    /// Mode (b): Clarabel's time limit per solve \[s\]; `None` (the default in simulation) for none.
    pub solver_time_limit: Option<f64>,
    /// `impedance`: its constant stiffness κ \[s⁻²\]; `None` (the default) for the mean of the learned
    /// range.
    pub stiffness: Option<f64>,
    /// `ssm`: the constants of speed and separation monitoring (v_max `None`: from the skill).
    pub separation: SeparationParams,
    /// Every controller with a risk: σ_ω of the risk indicator \[rad\]; `None`: the default
    /// ([`tact_risk::RiskParams`]).
    pub sigma_gaze: Option<f64>,
    /// Mode (b): the solver of every level's QP ([`tact_qp::QpSettings::level_solver`]): the exact
    /// active-set method after its checkpoints (the default) or Clarabel on every level.
    pub solver: tact_qp::LevelSolverKind,
    /// Mode (b): the risk above which the safety level acts; `None`: the default
    /// ([`tact_qp::QpSettings::safety_activation`] as [`PrioritizedParams`] sets it).
    pub safety_activation: Option<f64>,
}

/// A partial tree of the parameters' schema ([`tact_control::schema`]: a scenario file's `[controller]`,
/// `tact simulate --params` and `--param`), laid over the parameters the options give
/// ([`build_controller_with`]).
pub type ParamTable = serde_json::Map<String, serde_json::Value>;

/// What a study records of a controller: its kind and the options that apply to it, with the baselines'
/// constants spelled out (docs/method.md §3.4).
pub fn describe(kind: ControllerKind, options: &ControllerOptions) -> serde_json::Value {
    use serde_json::json;
    let mut v = json!({ "kind": kind.name() });
    if kind.is_qp() {
        v["barrier"] = json!(options.barrier);
        v["solver_time_limit_s"] = json!(options.solver_time_limit);
        if options.solver == tact_qp::LevelSolverKind::Clarabel {
            v["solver"] = json!("clarabel");
        }
        if let Some(a) = options.safety_activation {
            v["safety_activation"] = json!(a);
        }
    }
    if let Some(s) = options.sigma_gaze {
        v["sigma_gaze"] = json!(s);
    }
    match kind {
        ControllerKind::Impedance => {
            v["stiffness"] = match options.stiffness {
                Some(k) => json!(k),
                None => json!("mean of the learned range, (kp_min + kp_max)/2"),
            };
        }
        ControllerKind::Ssm => {
            let p = &options.separation;
            v["separation"] = json!({
                "human_speed": match p.human_speed {
                    tact_risk::HumanSpeed::Measured => json!("measured"),
                    tact_risk::HumanSpeed::Constant(s) => json!(s),
                },
                "reaction_time_s": p.reaction_time,
                "stopping_time_s": p.stopping_time,
                "intrusion_distance_m": p.intrusion_distance,
                "human_uncertainty_m": p.human_uncertainty,
                "robot_uncertainty_m": p.robot_uncertainty,
                "max_robot_speed_m_per_s": match p.max_robot_speed {
                    Some(s) => json!(s),
                    None => json!("the skill's reference top speed"),
                },
            });
        }
        _ => {}
    }
    v
}

/// The shared parameters for a task: the robot's ([`ControllerParams::for_robot`]: its tool link, m_T and
/// f_max of its sizing ([`TaskSetup::sizing`]), its torque-rate limit), the task's controlled point (the
/// tray, the iron's sole), the control period the scene's step ([`TaskSetup::set_rate`]), and head
/// tracking that covers the set-up's motion-capture latency ([`TaskSetup::latency`]).
pub fn task_params(setup: &TaskSetup) -> ControllerParams {
    let mut params = ControllerParams::with_sizing(
        setup.tool_link_name(),
        &setup.sizing,
        setup.torque_rate_limit,
    );
    params.tool_point = setup.tool_point;
    params.control_period = setup.scene.timestep;
    params.monitor.tracker = params.monitor.tracker.covering_latency(setup.latency);
    params
}

/// The table of `setup`'s scene, as the protective reaction is told about it.
pub fn scene_table(setup: &TaskSetup) -> TableTop {
    TableTop {
        centre: setup.scene.table_centre,
        half_extents: setup.scene.table_half_extents,
    }
}

/// Builds a controller of `kind` for `setup`.
pub fn build_controller(
    kind: ControllerKind,
    setup: &TaskSetup,
    options: &ControllerOptions,
) -> Result<Box<dyn InstrumentedController + Send>, SimError> {
    build_controller_with(kind, setup, options, &ParamTable::new())
}

/// Builds a controller of `kind` for `setup` with the tree `params` laid over its parameters
/// ([`controller_params`]).
pub fn build_controller_with(
    kind: ControllerKind,
    setup: &TaskSetup,
    options: &ControllerOptions,
    params: &ParamTable,
) -> Result<Box<dyn InstrumentedController + Send>, SimError> {
    let (params, p) = controller_params(kind, setup, options, params)?;
    let robot = Arc::clone(&setup.robot);
    let skill = Arc::clone(&setup.skill);
    match kind {
        ControllerKind::Superposition => Ok(Box::new(Superposition::new(robot, skill, params)?)),
        ControllerKind::Impedance
        | ControllerKind::DistanceOnly
        | ControllerKind::Ssm
        | ControllerKind::TaskOnly => {
            let baseline = match kind {
                ControllerKind::Impedance => Baseline::Impedance {
                    stiffness: options.stiffness,
                },
                ControllerKind::DistanceOnly => Baseline::DistanceOnly,
                ControllerKind::Ssm => Baseline::SpeedSeparation(options.separation),
                _ => Baseline::TaskOnly,
            };
            Ok(Box::new(BaselineController::new(
                baseline, robot, skill, params,
            )?))
        }
        ControllerKind::QpStrict | ControllerKind::QpWeighted => {
            Ok(Box::new(Prioritized::new(robot, skill, params, p)?))
        }
    }
}

/// The parameters [`build_controller_with`] builds a controller of `kind` for `setup` with: the task's
/// ([`task_params`]), mode (b)'s defaults with the scene's table, the options, then the tree `tree`
/// laid over them and checked ([`ParamSet::overlay`]). Mode (b)'s fields apply to mode (b) only (any
/// other controller refuses them); the resolution and the barrier are the controller's name's.
pub fn controller_params(
    kind: ControllerKind,
    setup: &TaskSetup,
    options: &ControllerOptions,
    tree: &ParamTable,
) -> Result<(ControllerParams, PrioritizedParams), SimError> {
    let mut params = task_params(setup);
    if let Some(s) = options.sigma_gaze {
        params.monitor.risk.sigma_gaze = s;
    }
    let mut p = PrioritizedParams {
        barrier: options.barrier,
        ..PrioritizedParams::default()
    };
    // The protective reaction knows the scene's table: its retreat and hold do not press into it;
    // and the barrier keeps the carried object's corners above it.
    p.protective.table = Some(scene_table(setup));
    p.object_points_in_tool = TaskObject::for_task(setup.task).bottom_corners_in_tool();
    if let Some(a) = options.safety_activation {
        p.qp.safety_activation = a;
    }
    p.qp.level_solver = options.solver;
    p.qp.resolution = if kind == ControllerKind::QpWeighted {
        Resolution::Weighted
    } else {
        Resolution::Strict
    };
    // In simulation only the iteration limit stops a solve: a wall-clock limit would make a run's
    // result depend on how loaded the machine is. The real-time default stays in tact-qp.
    p.qp.solver.time_limit = options.solver_time_limit.unwrap_or(f64::INFINITY);
    if tree.is_empty() {
        return Ok((params, p));
    }
    let table = tact_control::schema::nested(tree);
    let refused = |path: &str, message: String| {
        Err(ControlError::Params(ParamError {
            path: path.to_string(),
            message,
        })
        .into())
    };
    if !kind.is_qp()
        && let Some(key) = table.keys().find(|k| ParamSet::is_mode_b(k))
    {
        return refused(
            key,
            format!(
                "a parameter of mode (b) (qp-strict, qp-weighted), not of {}",
                kind.name()
            ),
        );
    }
    // The controller's name says these (a run's label and records name them).
    let resolution = table.get("qp").and_then(|q| q.get("resolution"));
    for (path, given) in [
        ("barrier", table.get("barrier")),
        ("qp.resolution", resolution),
    ] {
        if given.is_some() {
            return refused(
                path,
                "set by the controller's name (qp-strict, qp-weighted, a +barrier variant) and \
                 --barrier"
                    .to_string(),
            );
        }
    }
    let set = ParamSet {
        shared: params,
        prioritized: p,
    }
    .overlay(&serde_json::Value::Object(table))
    .map_err(ControlError::Params)?;
    Ok((set.shared, set.prioritized))
}
