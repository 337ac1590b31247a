//! Loading a robot URDF into MuJoCo, with what URDF cannot say (the armature) added afterwards.
use std::path::{Path, PathBuf};

use mujoco_rs::prelude::MjModel;
use tact_control::sizing::TaskSizing;

/// Why a robot, a task or a run could not be set up, or a run stopped.
///
/// A variant that wraps another crate's error says which step failed; the wrapped error is its
/// [`std::error::Error::source`] (print the chain, e.g. with anyhow's `{:#}`, to see both).
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// MuJoCo refused the file.
    #[error("{file}: MuJoCo could not load it: {message}")]
    Load { file: PathBuf, message: String },
    /// tact-robot refused the URDF.
    #[error(transparent)]
    Model(#[from] tact_robot::ModelError),
    /// The robot has no link of this name to use as the tool link.
    #[error("{file}: the robot has no link named '{name}' for the tool link")]
    ToolLink { file: PathBuf, name: String },
    /// The synthetic demonstrations of a task could not be generated.
    #[error("generating the synthetic demonstrations of the {task:?} task")]
    Demonstrations {
        task: tact_skill::Task,
        #[source]
        source: tact_skill::SkillError,
    },
    /// The skill could not be learned from the demonstrations.
    #[error("learning the skill from the demonstrations")]
    Learn(#[source] tact_skill::SkillError),
    /// A controller could not be built for the set-up.
    #[error(transparent)]
    Control(#[from] tact_control::ControlError),
    /// The skill is not of 3-D positions.
    #[error("the skill has {found}-D positions; a task on a robot needs 3-D ones")]
    SkillDimension { found: usize },
    /// No IK seed placed the controlled point at the skill's start within 0.1 mm.
    #[error(
        "the start ({:.4}, {:.4}, {:.4}) m is out of the robot's reach (smallest IK error {ik_error:.3} m, \
         expected at most 1e-4 m)",
        target[0], target[1], target[2]
    )]
    OutOfReach { target: [f64; 3], ik_error: f64 },
    /// A control rate outside the accepted range ([`crate::run::RATES`]).
    #[error("a control rate of {hz} Hz is outside {min}..={max} Hz")]
    Rate { hz: f64, min: f64, max: f64 },
    /// A scene built for another robot than the set-up's.
    #[error("the scene was built from {scene}, the set-up's robot is {setup}")]
    SceneRobot { scene: PathBuf, setup: PathBuf },
    /// A scene whose step is not the set-up's control period.
    #[error(
        "the scene steps {scene_step} s, the set-up's control period is {control_period} s: build the scene \
         from the set-up's scene"
    )]
    SceneStep {
        scene_step: f64,
        control_period: f64,
    },
    /// The simulation produced a non-finite state.
    #[error("the simulation diverged at t = {time} s")]
    Diverged { time: f64 },
    /// A per-dof vector of a [`RobotSpec`] does not have the model's dof count.
    #[error(
        "{file}: a per-dof vector has {given} entries, the model has {dofs} degrees of freedom"
    )]
    DofCount {
        file: PathBuf,
        given: usize,
        dofs: usize,
    },
    /// The armature does not match the model's degrees of freedom.
    #[error("{file}: armature has {given} entries, the model has {dofs} degrees of freedom")]
    Armature {
        file: PathBuf,
        given: usize,
        dofs: usize,
    },
}

/// The MuJoCo contact-type bit of every robot geom; scene objects the robot may touch set it in their
/// `conaffinity`.
pub const ROBOT_CONTACT_BIT: i32 = 2;

/// Loads `urdf` with MuJoCo's URDF importer and sets each dof's rotor inertia to `armature`.
pub fn load_robot(urdf: &Path, armature: &[f64]) -> Result<MjModel, SimError> {
    let mut model = MjModel::from_xml(urdf).map_err(|e| SimError::Load {
        file: urdf.to_path_buf(),
        message: e.to_string(),
    })?;
    let nv = model.ffi().nv as usize;
    if armature.len() != nv {
        return Err(SimError::Armature {
            file: urdf.to_path_buf(),
            given: armature.len(),
            dofs: nv,
        });
    }
    model.dof_armature_mut().copy_from_slice(armature);
    // The collision shapes are there for the distance to the user, and they overlap at the joints: with
    // MuJoCo's defaults the arm would push itself apart. Robot geoms carry contact type bit 1 and no
    // affinity, so they never touch each other but still touch scene objects whose affinity has bit 1.
    model.geom_contype_mut().fill(ROBOT_CONTACT_BIT);
    model.geom_conaffinity_mut().fill(0);
    Ok(model)
}

/// The WAM of `models/wam7.urdf` with its armature.
pub fn load_wam() -> Result<MjModel, SimError> {
    load_robot(&tact_robot::wam::urdf_path(), &tact_robot::wam::ARMATURE)
}

/// A robot to simulate: the URDF that tact-robot and MuJoCo both read (a serial chain of revolute or
/// prismatic joints with primitive collision shapes: spheres, boxes, cylinders, capsules), what URDF
/// cannot carry, and the link the controllers drive. [`RobotSpec::wam`] is the default robot,
/// [`RobotSpec::panda`] the second; [`RobotSpec::by_name`] names them and [`RobotSpec::from_urdf`] takes any
/// other.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Rotor inertia reflected to each dof [kg·m²], added on both sides (tact-robot's mass matrix and
    /// MuJoCo's `dof_armature`).
    pub armature: Vec<f64>,
    /// The tool link: where the task wrench acts, whose frame holds the task's tool point
    /// ([`tact_skill::Task::tool_point`]) and which carries the task object in the scene.
    pub tool_link: String,
    /// Viscous damping of each joint in simulation [N·m·s/rad]: a disturbance the controllers do not model.
    pub joint_damping: Vec<f64>,
    /// Dry friction of each joint in simulation [N·m] (MuJoCo's `frictionloss`), unmodelled as well.
    pub joint_friction: Vec<f64>,
    /// Start postures of the inverse kinematics that places a task's start (one entry per dof; the
    /// converged solution farthest from the joint limits wins). When the first joint turns about the
    /// vertical axis of the root frame its entry is replaced by the start's azimuth.
    pub ik_seeds: Vec<Vec<f64>>,
    /// The task gains sized to this robot ([`tact_control::sizing`]): m_T and f_max of the controllers,
    /// and the stiffness range the synthetic tasks are learned with.
    pub sizing: TaskSizing,
    /// The largest torque rate a joint may be commanded [N·m/s]; `None` leaves mode (b) its default
    /// ([`tact_control::PrioritizedParams::rate_limit_fraction`]: 5 % of each effort limit per ms).
    pub torque_rate_limit: Option<f64>,
}

/// The WAM's joint damping in simulation [N·m·s/rad]. Assumed: Barrett publishes no joint friction. Small
/// next to the task torques, and the same for every controller: they are unmodelled disturbances.
pub const WAM_JOINT_DAMPING: [f64; 7] = [0.5, 0.5, 0.3, 0.3, 0.05, 0.05, 0.01];
/// The WAM's dry joint friction in simulation [N·m] (assumed, as [`WAM_JOINT_DAMPING`]).
pub const WAM_JOINT_FRICTION: [f64; 7] = [0.2, 0.2, 0.1, 0.1, 0.02, 0.02, 0.005];

impl RobotSpec {
    /// The WAM of `models/wam7.urdf`: its armature, the tool plate `wam_tool`, the assumed joint damping
    /// and friction, and five elbow-and-wrist IK seeds (J2 = 0.6, J4 = 1.8, J6 = 0.6 rad; J3, J5, J7 from
    /// (0, 0, 0), (0, −1.57, 0), (0, 1, 1.57), (0.7, −1.57, −1.57), (−0.7, −1.57, 1.57); J1 aimed at the start).
    pub fn wam() -> Self {
        let ik_seeds = [
            (0.0, 0.0, 0.0),
            (0.0, -1.57, 0.0),
            (0.0, 1.0, 1.57),
            (0.7, -1.57, -1.57),
            (-0.7, -1.57, 1.57),
        ]
        .iter()
        .map(|&(q3, q5, q7)| vec![0.0, 0.6, q3, 1.8, q5, 0.6, q7])
        .collect();
        Self {
            urdf: tact_robot::wam::urdf_path(),
            armature: tact_robot::wam::ARMATURE.to_vec(),
            tool_link: tact_robot::wam::TOOL_LINK.to_string(),
            joint_damping: WAM_JOINT_DAMPING.to_vec(),
            joint_friction: WAM_JOINT_FRICTION.to_vec(),
            ik_seeds,
            sizing: tact_control::sizing::WAM,
            torque_rate_limit: None,
        }
    }

    /// The Franka Emika Panda of `models/panda.urdf` ([`crate::panda`]): Menagerie's armature and joint
    /// damping, the flange `panda_flange` as tool, its own sizing ([`tact_control::sizing::PANDA`]),
    /// libfranka's torque-rate limit of 1000 N·m/s, and five IK seeds around Franka's ready pose (J2 = 0,
    /// J4 = −1.8, J6 = 1.9 rad, the flange down; J3, J5, J7 from (0, 0, π/4), (0.5, 0, 0), (−0.5, 0, 0),
    /// (0, 0.5, π/4), (0, −0.5, π/4); J1 aimed at the start).
    pub fn panda() -> Self {
        let quarter = std::f64::consts::FRAC_PI_4;
        let ik_seeds = [
            (0.0, 0.0, quarter),
            (0.5, 0.0, 0.0),
            (-0.5, 0.0, 0.0),
            (0.0, 0.5, quarter),
            (0.0, -0.5, quarter),
        ]
        .iter()
        .map(|&(q3, q5, q7)| vec![0.0, 0.0, q3, -1.8, q5, 1.9, q7])
        .collect();
        Self {
            urdf: crate::panda::urdf_path(),
            armature: crate::panda::ARMATURE.to_vec(),
            tool_link: crate::panda::TOOL_LINK.to_string(),
            joint_damping: crate::panda::JOINT_DAMPING.to_vec(),
            joint_friction: crate::panda::JOINT_FRICTION.to_vec(),
            ik_seeds,
            sizing: tact_control::sizing::PANDA,
            torque_rate_limit: Some(crate::panda::TORQUE_RATE_LIMIT),
        }
    }

    /// The robots the project ships, by name: `wam` ([`RobotSpec::wam`]) and `panda`
    /// ([`RobotSpec::panda`]).
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "wam" => Some(Self::wam()),
            "panda" => Some(Self::panda()),
            _ => None,
        }
    }

    /// The names [`RobotSpec::by_name`] knows.
    pub const NAMES: [&'static str; 2] = ["wam", "panda"];

    /// Any robot from its URDF: no armature, no joint damping or friction in simulation, the tool link the
    /// end of the chain (the last link of tact-robot's order, every parent before its children),
    /// [`default_ik_seeds`], the WAM's sizing and mode (b)'s default torque rate. Change the public fields to
    /// say more (size another robot's gains as `tests/sizing.rs` does).
    pub fn from_urdf(urdf: impl Into<PathBuf>) -> Result<Self, SimError> {
        let urdf = urdf.into();
        let model = tact_robot::urdf::from_file(&urdf, &tact_robot::ModelOptions::default())?;
        let n = model.dof_count();
        let tool_link = model
            .links()
            .last()
            .map(|l| l.name.clone())
            .unwrap_or_default();
        Ok(Self {
            urdf,
            armature: vec![0.0; n],
            tool_link,
            joint_damping: vec![0.0; n],
            joint_friction: vec![0.0; n],
            ik_seeds: default_ik_seeds(&model),
            sizing: tact_control::sizing::WAM,
            torque_rate_limit: None,
        })
    }

    /// The tact-robot model of the URDF with the armature. Refuses a per-dof vector (armature, damping,
    /// friction, IK seed) of another length than the dof count, and a tool link the robot lacks.
    pub fn load(&self) -> Result<tact_robot::RobotModel, SimError> {
        let options = tact_robot::ModelOptions {
            armature: Some(self.armature.clone()),
            ..tact_robot::ModelOptions::default()
        };
        let model = tact_robot::urdf::from_file(&self.urdf, &options)?;
        self.check(&model)?;
        Ok(model)
    }

    /// Checks that `model` fits this spec: the per-dof vectors have its dof count and the tool link is one
    /// of its links. Returns the tool link's index. (The scene gives MuJoCo the model's own armature.)
    pub fn check(&self, model: &tact_robot::RobotModel) -> Result<usize, SimError> {
        let dofs = model.dof_count();
        let seeds = self.ik_seeds.iter().map(Vec::len);
        for given in [
            self.armature.len(),
            self.joint_damping.len(),
            self.joint_friction.len(),
        ]
        .into_iter()
        .chain(seeds)
        {
            if given != dofs {
                return Err(SimError::DofCount {
                    file: self.urdf.clone(),
                    given,
                    dofs,
                });
            }
        }
        model
            .link_index(&self.tool_link)
            .ok_or_else(|| SimError::ToolLink {
                file: self.urdf.clone(),
                name: self.tool_link.clone(),
            })
    }
}

/// IK seeds for any robot from its joint limits: the middle of each joint's range (0 where a limit is
/// missing), then four deterministic perturbations of it by 0.3 of each half range (π where a limit is
/// missing), with the signs (+, −, +, …), (−, +, −, …), (+, +, …) and (−, −, …).
pub fn default_ik_seeds(model: &tact_robot::RobotModel) -> Vec<Vec<f64>> {
    let (mid, half): (Vec<f64>, Vec<f64>) = model
        .limits()
        .iter()
        .map(|l| {
            if l.position_lower.is_finite() && l.position_upper.is_finite() {
                (
                    0.5 * (l.position_lower + l.position_upper),
                    0.5 * (l.position_upper - l.position_lower),
                )
            } else {
                (0.0, std::f64::consts::PI)
            }
        })
        .unzip();
    let signs: [fn(usize) -> f64; 4] = [
        |i| if i % 2 == 0 { 1.0 } else { -1.0 },
        |i| if i % 2 == 0 { -1.0 } else { 1.0 },
        |_| 1.0,
        |_| -1.0,
    ];
    std::iter::once(mid.clone())
        .chain(signs.iter().map(|sign| {
            mid.iter()
                .zip(&half)
                .enumerate()
                .map(|(i, (m, h))| m + 0.3 * h * sign(i))
                .collect()
        }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wam_loads_with_the_reference_masses() {
        let m = load_wam().unwrap();
        assert_eq!(m.ffi().nq, 7);
        assert_eq!(m.ffi().nbody, 10, "world, base, 7 links, tool");
        let total: f64 = m.body_mass().iter().sum();
        assert!((total - 19.4588).abs() < 1e-4, "moving mass {total}");
        assert_eq!(m.dof_armature(), &tact_robot::wam::ARMATURE);
    }

    #[test]
    fn wrong_armature_is_refused() {
        let err = load_robot(&tact_robot::wam::urdf_path(), &[0.1; 3]).unwrap_err();
        assert!(err.to_string().contains("armature has 3 entries"), "{err}");
    }
}
