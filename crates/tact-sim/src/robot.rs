//! Loading a robot URDF into MuJoCo, with what URDF cannot say (the armature) added afterwards.
use std::path::PathBuf;

use mujoco_rs::prelude::{MjModel, MjSpec};
use tact_robot::{RobotDescription, UrdfSource};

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

fn load_error(urdf: &UrdfSource, e: impl std::fmt::Display) -> SimError {
    SimError::Load {
        file: urdf.file().to_path_buf(),
        message: e.to_string(),
    }
}

/// MuJoCo's model editor on `urdf`: an embedded text from memory, a file from its path (so that a
/// URDF's relative paths resolve beside it).
pub(crate) fn urdf_spec(urdf: &UrdfSource) -> Result<MjSpec, SimError> {
    match urdf {
        UrdfSource::Embedded { text, .. } => MjSpec::from_xml_string(text),
        UrdfSource::File(path) => MjSpec::from_xml(path),
    }
    .map_err(|e| load_error(urdf, e))
}

/// Loads `urdf` with MuJoCo's URDF importer and sets each dof's rotor inertia to `armature`.
pub fn load_robot(urdf: &UrdfSource, armature: &[f64]) -> Result<MjModel, SimError> {
    let mut model = match urdf {
        UrdfSource::Embedded { text, .. } => MjModel::from_xml_string(text),
        UrdfSource::File(path) => MjModel::from_xml(path),
    }
    .map_err(|e| load_error(urdf, e))?;
    let nv = model.ffi().nv as usize;
    if armature.len() != nv {
        return Err(SimError::Armature {
            file: urdf.file().to_path_buf(),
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
    let wam = RobotDescription::wam();
    load_robot(&wam.urdf, &wam.armature)
}

/// A robot to simulate: its description ([`RobotDescription`]: the URDF that tact-robot and MuJoCo both
/// read, a serial chain of revolute or prismatic joints with primitive collision shapes; what URDF cannot
/// carry; the link the controllers drive; its sizing and rate limit), and what only the simulation has:
/// the joints' unmodelled damping and friction. [`RobotSpec::wam`] is the default robot,
/// [`RobotSpec::panda`] the second; [`RobotSpec::by_name`] names them and [`RobotSpec::from_urdf`] takes any
/// other. The description's fields read through it (`spec.tool_link`).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// What the controllers know of the robot.
    pub description: RobotDescription,
    /// Viscous damping of each joint in simulation [N·m·s/rad]: a disturbance the controllers do not model.
    pub joint_damping: Vec<f64>,
    /// Dry friction of each joint in simulation [N·m] (MuJoCo's `frictionloss`), unmodelled as well.
    pub joint_friction: Vec<f64>,
}

impl std::ops::Deref for RobotSpec {
    type Target = RobotDescription;
    fn deref(&self) -> &RobotDescription {
        &self.description
    }
}

impl std::ops::DerefMut for RobotSpec {
    fn deref_mut(&mut self) -> &mut RobotDescription {
        &mut self.description
    }
}

/// The WAM's joint damping in simulation [N·m·s/rad]. Assumed: Barrett publishes no joint friction. Small
/// next to the task torques, and the same for every controller: they are unmodelled disturbances.
pub const WAM_JOINT_DAMPING: [f64; 7] = [0.5, 0.5, 0.3, 0.3, 0.05, 0.05, 0.01];
/// The WAM's dry joint friction in simulation [N·m] (assumed, as [`WAM_JOINT_DAMPING`]).
pub const WAM_JOINT_FRICTION: [f64; 7] = [0.2, 0.2, 0.1, 0.1, 0.02, 0.02, 0.005];

impl RobotSpec {
    /// The WAM ([`RobotDescription::wam`]) with the assumed joint damping and friction.
    pub fn wam() -> Self {
        Self {
            description: RobotDescription::wam(),
            joint_damping: WAM_JOINT_DAMPING.to_vec(),
            joint_friction: WAM_JOINT_FRICTION.to_vec(),
        }
    }

    /// The Franka Emika Panda ([`RobotDescription::panda`]) with Menagerie's joint damping
    /// ([`crate::panda`]).
    pub fn panda() -> Self {
        Self {
            description: RobotDescription::panda(),
            joint_damping: crate::panda::JOINT_DAMPING.to_vec(),
            joint_friction: crate::panda::JOINT_FRICTION.to_vec(),
        }
    }

    /// The Franka Research 3 ([`RobotDescription::fr3`]) with no joint damping or friction in
    /// simulation: the model `models/fr3.xml` gives franka-sim, so that `tact simulate --robot fr3` and
    /// `tact run` on franka-sim simulate the same arm.
    pub fn fr3() -> Self {
        Self::from_description(RobotDescription::fr3())
    }

    /// The robots the project ships, by name: `wam` ([`RobotSpec::wam`]), `panda`
    /// ([`RobotSpec::panda`]) and `fr3` ([`RobotSpec::fr3`]).
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "wam" => Some(Self::wam()),
            "panda" => Some(Self::panda()),
            "fr3" => Some(Self::fr3()),
            _ => None,
        }
    }

    /// The shipped robot whose URDF is `text` ([`RobotSpec::NAMES`]), wherever its file lies.
    pub fn by_urdf_text(text: &str) -> Option<Self> {
        Self::NAMES
            .iter()
            .filter_map(|name| Self::by_name(name))
            .find(|spec| spec.urdf.text().is_ok_and(|t| t == text))
    }

    /// The names [`RobotSpec::by_name`] knows.
    pub const NAMES: [&'static str; 3] = tact_robot::description::NAMES;

    /// Any robot from its URDF ([`RobotDescription::from_urdf`]: no armature, the end of the chain as
    /// tool, its gains sized at its own postures), with no joint damping or friction in simulation.
    /// Change the public fields to say more.
    pub fn from_urdf(urdf: impl Into<PathBuf>) -> Result<Self, SimError> {
        let description = RobotDescription::from_urdf(urdf)?;
        let n = description.armature.len();
        Ok(Self {
            description,
            joint_damping: vec![0.0; n],
            joint_friction: vec![0.0; n],
        })
    }

    /// A description simulated without joint damping or friction.
    pub fn from_description(description: RobotDescription) -> Self {
        let n = description.armature.len();
        Self {
            description,
            joint_damping: vec![0.0; n],
            joint_friction: vec![0.0; n],
        }
    }

    /// The tact-robot model of the URDF with the armature. Refuses a per-dof vector (armature, damping,
    /// friction, IK seed) of another length than the dof count, and a tool link the robot lacks.
    pub fn load(&self) -> Result<tact_robot::RobotModel, SimError> {
        let model = self.description.model()?;
        self.check(&model)?;
        Ok(model)
    }

    /// Checks that `model` fits this spec: the per-dof vectors have its dof count and the tool link is one
    /// of its links. Returns the tool link's index. (The scene gives MuJoCo the model's own armature.)
    pub fn check(&self, model: &tact_robot::RobotModel) -> Result<usize, SimError> {
        let dofs = model.dof_count();
        for given in [self.joint_damping.len(), self.joint_friction.len()] {
            if given != dofs {
                return Err(SimError::DofCount {
                    file: self.urdf.file().to_path_buf(),
                    given,
                    dofs,
                });
            }
        }
        Ok(self.description.check(model)?)
    }
}

/// IK seeds for any robot from its joint limits ([`tact_robot::description::default_ik_seeds`]).
pub use tact_robot::description::default_ik_seeds;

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
        let err = load_robot(&RobotDescription::wam().urdf, &[0.1; 3]).unwrap_err();
        assert!(err.to_string().contains("armature has 3 entries"), "{err}");
    }
}
