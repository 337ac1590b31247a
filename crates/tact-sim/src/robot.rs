//! Loading a robot URDF into MuJoCo, with what URDF cannot say (the armature) added afterwards.
use std::path::{Path, PathBuf};

use mujoco_rs::prelude::MjModel;

/// Why a MuJoCo model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// MuJoCo refused the file.
    #[error("{file}: MuJoCo could not load it: {message}")]
    Load { file: PathBuf, message: String },
    /// A task could not be set up (learning failed, or its start is out of reach).
    #[error("task set-up: {0}")]
    Setup(String),
    /// The simulation produced a non-finite state.
    #[error("the simulation diverged at t = {time} s")]
    Diverged { time: f64 },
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
