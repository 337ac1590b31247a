//! The MuJoCo scene: the robot exactly as its URDF describes it (`models/wam7.urdf` for the WAM; parsed by
//! MuJoCo's URDF importer into a model spec, never copied by hand), plus a table, the task object on the
//! tool link, the user's head as a mocap body with its gaze shown, and one torque motor per joint.

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_editing::{MjsBody, MjtLimited};
use tact_robot::{Payload, RobotModel, UrdfSource};
use tact_skill::Task;
use tact_skill::synthetic::IRON_SOLE_OFFSET;

use crate::robot::{ROBOT_CONTACT_BIT, RobotSpec, SimError};

/// Half extents (x, y) of the napkin on the ironing table, centred on the table \[m\].
pub const NAPKIN_HALF_EXTENTS: [f64; 2] = [0.15, 0.15];

/// Half extents of the tray's plate \[m\] (x, y, thickness/2).
const TRAY_HALF_EXTENTS: [f64; 3] = [0.15, 0.1, 0.005];
/// Half extents (x, y) of the iron's sole \[m\].
const IRON_HALF_EXTENTS: [f64; 2] = [0.1, 0.05];

/// The task object carried on the tool.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TaskObject {
    /// No object.
    None,
    /// A tray of 0.3 kg, 30 × 20 cm, under the tool plate.
    Tray,
    /// An iron of 0.6 kg, its sole 4.5 cm below the tool plate ([`IRON_SOLE_OFFSET`]), over a napkin on
    /// the table.
    Iron,
}

impl TaskObject {
    /// The object a task carries: the tray, or the iron.
    pub fn for_task(task: Task) -> Self {
        match task {
            Task::Tray => Self::Tray,
            Task::Ironing => Self::Iron,
        }
    }

    /// The corners of its bottom in the tool link's frame \[m\], as the scene builds its geometry:
    /// the tray's plate (30 × 20 cm, 1 cm thick, centred 1 cm under the tool plate) and the iron's
    /// sole (20 × 10 cm, [`IRON_SOLE_OFFSET`] under it). Mode (b)'s barrier keeps them above a known
    /// table ([`tact_control::PrioritizedParams::object_points_in_tool`]). None for [`TaskObject::None`].
    pub fn bottom_corners_in_tool(self) -> Vec<[f64; 3]> {
        let (half, bottom) = match self {
            Self::None => return Vec::new(),
            Self::Tray => (
                [TRAY_HALF_EXTENTS[0], TRAY_HALF_EXTENTS[1]],
                0.01 + TRAY_HALF_EXTENTS[2],
            ),
            Self::Iron => (
                [IRON_HALF_EXTENTS[0], IRON_HALF_EXTENTS[1]],
                IRON_SOLE_OFFSET,
            ),
        };
        [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
            .iter()
            .map(|(sx, sy)| [sx * half[0], sy * half[1], bottom])
            .collect()
    }

    /// Its mass, centre of mass and principal moments in the tool link's frame, as the scene builds its
    /// body (the one place these numbers live): the tray 0.3 kg, 1 cm under the tool plate; the iron
    /// 0.6 kg, halfway down to its sole. [`TaskObject::None`] carries nothing.
    pub fn payload(self) -> Payload {
        match self {
            Self::None => Payload::none(),
            Self::Tray => {
                Payload::with_principal_inertia(0.3, [0.0, 0.0, 0.01], [0.001, 0.0023, 0.0033])
            }
            Self::Iron => Payload::with_principal_inertia(
                0.6,
                [0.0, 0.0, IRON_SOLE_OFFSET * 0.5],
                [0.0005, 0.0012, 0.0014],
            ),
        }
    }
}

/// The body of `payload` on `parent`: its centre of mass at the body's origin, its principal axes the
/// parent's (every task object's inertia is diagonal in the tool frame). The inertial frame is given
/// explicitly: left to MuJoCo's compiler it lay a further `com` out (measured: the tray's centre of mass
/// 2 cm from the tool plate, not 1 cm), so that the simulated object was not the one described.
fn payload_body<'a>(parent: &'a mut MjsBody, name: &str, payload: &Payload) -> &'a mut MjsBody {
    let i = payload.inertia_about_com;
    parent
        .add_body()
        .with_name(name)
        .with_pos(payload.com.into())
        .with_ipos([0.0; 3])
        .with_iquat([1.0, 0.0, 0.0, 0.0])
        .with_mass(payload.mass)
        .with_inertia([i[(0, 0)], i[(1, 1)], i[(2, 2)]])
        .with_explicitinertial(true)
}

/// The robot and the scene around it. Positions in the world frame (the robot's root link: for the WAM
/// its mounting surface, z up).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneSpec {
    /// The robot's URDF (the text its tact-robot model was read from).
    pub urdf: UrdfSource,
    /// The link that carries the task object and receives the scenario's pushes.
    pub tool_link: String,
    /// Table top centre and half extents (x, y) \[m\]; the top is at `table_centre.z`.
    pub table_centre: [f64; 3],
    pub table_half_extents: [f64; 2],
    /// The object on the tool.
    pub object: TaskObject,
    /// Radius of the head sphere \[m\].
    pub head_radius: f64,
    /// Viscous damping of each joint, one entry per dof [N·m·s/rad] (replaces the URDF's
    /// `<dynamics damping>`).
    pub joint_damping: Vec<f64>,
    /// Dry friction of each joint, one entry per dof [N·m] (MuJoCo `frictionloss`).
    pub joint_friction: Vec<f64>,
    /// Simulation time step \[s\], the control period: the closed loop runs one control cycle per step
    /// (set it through [`crate::run::TaskSetup::set_rate`]). Default 0.001 (1 kHz).
    pub timestep: f64,
}

impl SceneSpec {
    /// The scene of `object` on `robot` (its URDF, tool link, joint damping and friction): the ironing
    /// table in front of the robot with its top at 0.25 m, which the tray task uses as its destination
    /// table too.
    pub fn for_object(robot: &RobotSpec, object: TaskObject) -> Self {
        Self {
            urdf: robot.urdf.clone(),
            tool_link: robot.tool_link.clone(),
            table_centre: [0.6, 0.0, 0.25],
            table_half_extents: [0.3, 0.6],
            object,
            head_radius: 0.1,
            joint_damping: robot.joint_damping.clone(),
            joint_friction: robot.joint_friction.clone(),
            timestep: 0.001,
        }
    }
}

/// A compiled scene and the indices the simulation needs.
#[derive(Debug)]
pub struct Scene {
    pub model: MjModel,
    /// The URDF the robot came from.
    pub urdf: UrdfSource,
    /// MuJoCo body of each robot link, in tact-robot's link order.
    pub link_bodies: Vec<usize>,
    /// The mocap index of the head.
    pub head_mocap: usize,
    /// The head body.
    pub head_body: usize,
    /// The tool body.
    pub tool_body: usize,
}

fn load_err(urdf: &UrdfSource, e: impl std::fmt::Display) -> SimError {
    SimError::Load {
        file: urdf.file().to_path_buf(),
        message: e.to_string(),
    }
}

/// Builds the scene for `robot` (the tact-robot model of `spec.urdf`) and compiles it. MuJoCo gets the
/// model's armature.
pub fn build_scene(robot: &RobotModel, spec: &SceneSpec) -> Result<Scene, SimError> {
    let urdf = &spec.urdf;
    let n = robot.dof_count();
    for given in [spec.joint_damping.len(), spec.joint_friction.len()] {
        if given != n {
            return Err(SimError::DofCount {
                file: spec.urdf.file().to_path_buf(),
                given,
                dofs: n,
            });
        }
    }
    let mut s = crate::robot::urdf_spec(urdf)?;
    s.option_mut().timestep = spec.timestep;
    let world = s.world_body_mut();
    let [cx, cy, top] = spec.table_centre;
    let table = world
        .add_body()
        .with_name("table")
        .with_pos([cx, cy, top - 0.02]);
    table
        .add_geom()
        .with_name("table_top")
        .with_type(MjtGeomBase::mjGEOM_BOX)
        .with_size([spec.table_half_extents[0], spec.table_half_extents[1], 0.02])
        .with_rgba([0.55, 0.4, 0.3, 1.0])
        // MuJoCo takes the larger of two geoms' friction coefficients: with the table at its default of 1,
        // the iron's 0.1 (a sole gliding over a napkin) was ignored, and the table dragged the iron with up to
        // its whole weight.
        .with_friction([0.1, 0.005, 0.0001])
        .with_contype(1)
        .with_conaffinity(ROBOT_CONTACT_BIT | 1);
    if spec.object == TaskObject::Iron {
        table
            .add_geom()
            .with_name("napkin")
            .with_type(MjtGeomBase::mjGEOM_BOX)
            .with_pos([0.0, 0.0, 0.0205])
            .with_size([NAPKIN_HALF_EXTENTS[0], NAPKIN_HALF_EXTENTS[1], 0.0005])
            .with_rgba([0.9, 0.9, 1.0, 1.0])
            .with_contype(0)
            .with_conaffinity(0);
    }
    let head = world
        .add_body()
        .with_name("head")
        .with_pos([2.0, 0.0, 1.6])
        .with_mocap(true);
    head.add_geom()
        .with_name("head_sphere")
        .with_type(MjtGeomBase::mjGEOM_SPHERE)
        .with_size([spec.head_radius, 0.0, 0.0])
        .with_rgba([0.9, 0.75, 0.6, 0.6])
        .with_contype(0)
        .with_conaffinity(0);
    // The gaze u = R_U e_1, drawn as a thin capsule along the head's x axis.
    head.add_geom()
        .with_name("head_gaze")
        .with_type(MjtGeomBase::mjGEOM_CAPSULE)
        .with_fromto([0.0, 0.0, 0.0, 0.35, 0.0, 0.0])
        .with_size([0.008, 0.0, 0.0])
        .with_rgba([0.1, 0.1, 0.1, 1.0])
        .with_contype(0)
        .with_conaffinity(0);
    let tool_name = spec.tool_link.as_str();
    if robot.link_index(tool_name).is_none() {
        return Err(SimError::ToolLink {
            file: spec.urdf.file().to_path_buf(),
            name: tool_name.to_string(),
        });
    }
    let tool = s
        .world_body_mut()
        .child_mut(tool_name)
        .ok_or_else(|| load_err(urdf, format!("no body {tool_name}")))?;
    match spec.object {
        TaskObject::None => {}
        TaskObject::Tray => {
            let tray = payload_body(tool, "tray", &TaskObject::Tray.payload());
            tray.add_geom()
                .with_name("tray_plate")
                .with_type(MjtGeomBase::mjGEOM_BOX)
                .with_size(TRAY_HALF_EXTENTS)
                .with_rgba([0.8, 0.8, 0.85, 1.0])
                .with_contype(ROBOT_CONTACT_BIT)
                .with_conaffinity(0);
        }
        TaskObject::Iron => {
            let iron = payload_body(tool, "iron", &TaskObject::Iron.payload());
            iron.add_geom()
                .with_name("iron_sole")
                .with_type(MjtGeomBase::mjGEOM_BOX)
                .with_size([
                    IRON_HALF_EXTENTS[0],
                    IRON_HALF_EXTENTS[1],
                    IRON_SOLE_OFFSET * 0.5,
                ])
                .with_rgba([0.3, 0.3, 0.7, 1.0])
                .with_friction([0.1, 0.005, 0.0001])
                .with_contype(ROBOT_CONTACT_BIT)
                .with_conaffinity(0);
        }
    }
    for (i, link) in robot.links().iter().filter(|l| l.dof.is_some()).enumerate() {
        let effort = robot.limits()[i].effort;
        let actuator = s
            .add_actuator()
            .with_trntype(MjtTrn::mjTRN_JOINT)
            .with_ctrlrange([-effort, effort]);
        actuator.set_target(&link.joint_name);
        actuator.set_ctrllimited(MjtLimited::mjLIMITED_TRUE);
        actuator.set_to_motor();
    }
    let model = s.compile().map_err(|e| load_err(urdf, e))?;
    finish(robot, urdf, model, spec)
}

fn finish(
    robot: &RobotModel,
    urdf: &UrdfSource,
    mut model: MjModel,
    spec: &SceneSpec,
) -> Result<Scene, SimError> {
    let body = |name: &str| {
        model
            .name_to_id(MjtObjBase::mjOBJ_BODY, name)
            .ok_or_else(|| load_err(urdf, format!("no body {name}")))
    };
    let link_bodies = robot
        .links()
        .iter()
        .map(|l| body(&l.name))
        .collect::<Result<Vec<_>, _>>()?;
    let head_body = body("head")?;
    let tool_body = body(&spec.tool_link)?;
    let head_mocap = model.body_mocapid()[head_body] as usize;
    model.dof_armature_mut().copy_from_slice(robot.armature());
    model.dof_damping_mut().copy_from_slice(&spec.joint_damping);
    model
        .dof_frictionloss_mut()
        .copy_from_slice(&spec.joint_friction);
    // Robot geoms never touch each other (their shapes overlap at the joints, they are there for the
    // distance to the user) but touch the table.
    let geom_body: Vec<i32> = model.geom_bodyid().to_vec();
    for (g, b) in geom_body.iter().enumerate() {
        if link_bodies.contains(&(*b as usize)) {
            model.geom_contype_mut()[g] = ROBOT_CONTACT_BIT;
            model.geom_conaffinity_mut()[g] = 0;
        }
    }
    Ok(Scene {
        model,
        urdf: urdf.clone(),
        link_bodies,
        head_mocap,
        head_body,
        tool_body,
    })
}
