//! What a controller needs to know about a robot beyond its URDF: the rotor inertias URDF cannot carry,
//! the link the task drives, the postures inverse kinematics starts from, the task gains sized to the
//! robot ([`crate::sizing`]) and the robot's own torque-rate limit.
//!
//! [`RobotDescription::wam`] and [`RobotDescription::panda`] are the robots tact ships (their URDFs are
//! embedded in the library, so a moved or installed binary needs no source tree);
//! [`RobotDescription::from_urdf`] describes any other serial robot from its file, sizing its gains at its
//! own postures. Every per-robot default of tact comes from here: nothing else defaults to one robot.
//!
//! ```
//! use tact_robot::RobotDescription;
//! let panda = RobotDescription::by_name("panda").unwrap();
//! let model = panda.model().unwrap();
//! assert_eq!(model.dof_count(), 7);
//! assert_eq!(panda.tool_link, "panda_flange");
//! assert_eq!(panda.torque_rate_limit, Some(1000.0));
//! assert!((panda.sizing.virtual_mass - 5.3).abs() < 1e-12);
//! ```
use std::borrow::Cow;
use std::path::{Path, PathBuf};

use nalgebra::Point3;

use crate::error::{ModelError, ModelErrorKind};
use crate::model::RobotModel;
use crate::sizing::{self, TaskSizing};
use crate::urdf::{self, ModelOptions};
use crate::{RobotData, fr3, panda, wam};

/// Where a robot's URDF text comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum UrdfSource {
    /// Embedded in the library: the file it was written as (for messages) and its text.
    Embedded {
        file: &'static str,
        text: &'static str,
    },
    /// A file read when the model is loaded.
    File(PathBuf),
}

impl UrdfSource {
    /// The file, for messages: the embedded file's name in the source tree, or the path.
    pub fn file(&self) -> &Path {
        match self {
            Self::Embedded { file, .. } => Path::new(file),
            Self::File(path) => path,
        }
    }

    /// The URDF text (read from the file for [`UrdfSource::File`]).
    pub fn text(&self) -> Result<Cow<'static, str>, ModelError> {
        match self {
            Self::Embedded { text, .. } => Ok(Cow::Borrowed(text)),
            Self::File(path) => {
                std::fs::read_to_string(path)
                    .map(Cow::Owned)
                    .map_err(|e| ModelError {
                        file: Some(path.clone()),
                        element: "file".into(),
                        line: None,
                        kind: ModelErrorKind::Io(e.to_string()),
                    })
            }
        }
    }
}

/// A robot as tact's controllers and simulation take it. Change the public fields to say more.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    /// A short name: `wam`, `panda`, or the URDF's robot name.
    pub name: String,
    /// The URDF.
    pub urdf: UrdfSource,
    /// Rotor inertia reflected to each dof [kg·m²], added to the mass matrix's diagonal.
    pub armature: Vec<f64>,
    /// The tool link: where the task wrench acts, whose frame holds the task's controlled point.
    pub tool_link: String,
    /// Start postures of the inverse kinematics that places a task's start (one entry per dof; the
    /// converged solution farthest from the joint limits wins). When the first joint turns about the
    /// vertical axis of the root frame its entry is replaced by the start's azimuth.
    pub ik_seeds: Vec<Vec<f64>>,
    /// The task gains sized to this robot: m_T and f_max of the controllers, and the stiffness range a
    /// task is learned with ([`crate::sizing`]).
    pub sizing: TaskSizing,
    /// The largest torque rate a joint may be commanded [N·m/s], the robot's own limit; `None` where
    /// the maker publishes none (then mode (b) keeps each joint within 50 times its effort limit per
    /// second).
    pub torque_rate_limit: Option<f64>,
    /// A posture to show and start from when a task gives none (the maker's home or ready pose).
    pub home: Vec<f64>,
}

/// The names [`RobotDescription::by_name`] knows.
pub const NAMES: [&str; 3] = ["wam", "panda", "fr3"];

impl RobotDescription {
    /// The 7-DOF Barrett WAM of `models/wam7.urdf`: its armature, the tool plate `wam_tool`, the
    /// [`sizing::WAM`] gains, no published torque-rate limit, libbarrett's home pose, and five
    /// elbow-and-wrist IK seeds (J2 = 0.6, J4 = 1.8, J6 = 0.6 rad; J3, J5, J7 from (0, 0, 0),
    /// (0, −1.57, 0), (0, 1, 1.57), (0.7, −1.57, −1.57), (−0.7, −1.57, 1.57); J1 aimed at the start).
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
            name: "wam".into(),
            urdf: UrdfSource::Embedded {
                file: "models/wam7.urdf",
                text: wam::URDF,
            },
            armature: wam::ARMATURE.to_vec(),
            tool_link: wam::TOOL_LINK.into(),
            ik_seeds,
            sizing: sizing::WAM,
            torque_rate_limit: None,
            home: wam::HOME.to_vec(),
        }
    }

    /// The Franka Emika Panda of `models/panda.urdf` ([`crate::panda`]): Menagerie's armature, the
    /// flange `panda_flange` as tool, the [`sizing::PANDA`] gains, libfranka's torque-rate limit of
    /// 1000 N·m/s, Franka's ready pose, and five IK seeds around it (J2 = 0, J4 = −1.8, J6 = 1.9 rad, the
    /// flange down; J3, J5, J7 from (0, 0, π/4), (0.5, 0, 0), (−0.5, 0, 0), (0, 0.5, π/4), (0, −0.5, π/4);
    /// J1 aimed at the start).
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
            name: "panda".into(),
            urdf: UrdfSource::Embedded {
                file: "models/panda.urdf",
                text: panda::URDF,
            },
            armature: panda::ARMATURE.to_vec(),
            tool_link: panda::TOOL_LINK.into(),
            ik_seeds,
            sizing: sizing::PANDA,
            torque_rate_limit: Some(panda::TORQUE_RATE_LIMIT),
            home: panda::READY.to_vec(),
        }
    }

    /// The Franka Research 3 of `models/fr3.urdf` ([`crate::fr3`]): Menagerie's armature, the flange
    /// `fr3_flange` as tool, the [`sizing::FR3`] gains, Franka's torque-rate limit of 1000 N·m/s, the
    /// ready pose, and the Panda's IK seeds (its joint frames are the Panda's, and the seeds lie within
    /// the FR3's narrower ranges).
    pub fn fr3() -> Self {
        let panda = Self::panda();
        Self {
            name: "fr3".into(),
            urdf: UrdfSource::Embedded {
                file: "models/fr3.urdf",
                text: fr3::URDF,
            },
            armature: fr3::ARMATURE.to_vec(),
            tool_link: fr3::TOOL_LINK.into(),
            ik_seeds: panda.ik_seeds,
            sizing: sizing::FR3,
            torque_rate_limit: Some(fr3::TORQUE_RATE_LIMIT),
            home: fr3::READY.to_vec(),
        }
    }

    /// The robots tact ships, by name ([`NAMES`]).
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "wam" => Some(Self::wam()),
            "panda" => Some(Self::panda()),
            "fr3" => Some(Self::fr3()),
            _ => None,
        }
    }

    /// Any serial robot from its URDF file: no armature, the tool link the end of the chain (the last
    /// link of tact-robot's order, every parent before its children), [`default_ik_seeds`], no
    /// torque-rate limit, the middle of the joint ranges as home, and its gains sized by
    /// [`sizing::derive`] at the tool link's origin over the IK seeds (postures spread over the joint
    /// ranges, as a task's would be). Refuses a file that is not a model, or a robot whose gains cannot
    /// be sized (singular at every seed, or too weak to hold itself).
    pub fn from_urdf(path: impl Into<PathBuf>) -> Result<Self, ModelError> {
        let path = path.into();
        let model = urdf::from_file(&path, &ModelOptions::default())?;
        let n = model.dof_count();
        let tool = model.link_count().saturating_sub(1);
        let tool_link = model
            .links()
            .last()
            .map(|l| l.name.clone())
            .unwrap_or_default();
        let ik_seeds = default_ik_seeds(&model);
        let mut data = RobotData::new(&model);
        let sizing = sizing::derive(&model, &mut data, tool, &Point3::origin(), &ik_seeds)
            .ok_or_else(|| ModelError {
                file: Some(path.clone()),
                element: format!("link '{tool_link}'"),
                line: None,
                kind: ModelErrorKind::BadOption {
                    detail: "the task gains cannot be sized at the end of the chain (its operational \
                             inertia is singular at every posture tried, or gravity alone exceeds a \
                             joint's effort): give the description a sizing"
                        .into(),
                },
            })?;
        Ok(Self {
            name: model.name().to_string(),
            home: ik_seeds[0].clone(),
            urdf: UrdfSource::File(path),
            armature: vec![0.0; n],
            tool_link,
            ik_seeds,
            sizing,
            torque_rate_limit: None,
        })
    }

    /// The model options of this robot: its armature and standard gravity.
    pub fn options(&self) -> ModelOptions {
        ModelOptions {
            armature: Some(self.armature.clone()),
            ..ModelOptions::default()
        }
    }

    /// The tact-robot model of the URDF with the armature. Refuses a per-dof vector (armature, IK seed,
    /// home) of another length than the dof count, and a tool link the robot lacks.
    pub fn model(&self) -> Result<RobotModel, ModelError> {
        let text = self.urdf.text()?;
        let model = urdf::from_str(&text, &self.options()).map_err(|mut e| {
            e.file = Some(self.urdf.file().to_path_buf());
            e
        })?;
        self.check(&model)?;
        Ok(model)
    }

    /// Checks that `model` fits this description: the per-dof vectors have its dof count and the tool
    /// link is one of its links. Returns the tool link's index.
    pub fn check(&self, model: &RobotModel) -> Result<usize, ModelError> {
        let dofs = model.dof_count();
        let file = Some(self.urdf.file().to_path_buf());
        let fields = [("armature", self.armature.len()), ("home", self.home.len())]
            .into_iter()
            .chain(self.ik_seeds.iter().map(|s| ("ik_seeds", s.len())));
        for (field, given) in fields {
            if given != dofs {
                return Err(ModelError {
                    file,
                    element: format!("description '{}'", self.name),
                    line: None,
                    kind: ModelErrorKind::BadOption {
                        detail: format!(
                            "{field} has {given} entries, the model has {dofs} degrees of freedom"
                        ),
                    },
                });
            }
        }
        if let Some(rate) = self.torque_rate_limit
            && !(rate.is_finite() && rate > 0.0)
        {
            return Err(ModelError {
                file,
                element: format!("description '{}'", self.name),
                line: None,
                kind: ModelErrorKind::BadOption {
                    detail: format!(
                        "torque_rate_limit is {rate}; expected a finite rate > 0 N·m/s, or none"
                    ),
                },
            });
        }
        model.link_index(&self.tool_link).ok_or_else(|| ModelError {
            file,
            element: format!("link '{}'", self.tool_link),
            line: None,
            kind: ModelErrorKind::UnknownName {
                name: self.tool_link.clone(),
            },
        })
    }
}

/// IK seeds for any robot from its joint limits: the middle of each joint's range (0 where a limit is
/// missing), then four deterministic perturbations of it by 0.3 of each half range (π where a limit is
/// missing), with the signs (+, −, +, …), (−, +, −, …), (+, +, …) and (−, −, …).
pub fn default_ik_seeds(model: &RobotModel) -> Vec<Vec<f64>> {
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
    fn shipped_robots_load_from_the_embedded_text() {
        for name in NAMES {
            let d = RobotDescription::by_name(name).unwrap();
            let m = d.model().unwrap();
            assert_eq!(m.dof_count(), 7, "{name}");
            assert_eq!(m.armature(), d.armature.as_slice(), "{name}");
            d.check(&m).unwrap();
        }
        assert!(RobotDescription::by_name("ur5").is_none());
    }

    #[test]
    fn a_vector_of_the_wrong_length_is_named() {
        let mut d = RobotDescription::panda();
        d.armature = vec![0.1; 3];
        let e = d.model().unwrap_err().to_string();
        assert!(
            e.contains("models/panda.urdf") && e.contains("armature has 3 entries"),
            "{e}"
        );
        let mut d = RobotDescription::wam();
        d.tool_link = "flange".into();
        let e = d.model().unwrap_err().to_string();
        assert!(e.contains("flange"), "{e}");
    }

    #[test]
    fn a_urdf_file_is_sized_at_its_own_postures() {
        // The Panda's URDF as any robot: no armature, so lighter than the described Panda.
        let dir = std::env::temp_dir().join(format!("tact-desc-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("arm.urdf");
        std::fs::write(&file, panda::URDF).unwrap();
        let d = RobotDescription::from_urdf(&file).unwrap();
        assert_eq!(d.tool_link, "panda_flange");
        assert_eq!(d.armature, vec![0.0; 7]);
        let s = d.sizing;
        assert!(
            s.virtual_mass > 0.0 && s.virtual_mass < sizing::PANDA.virtual_mass,
            "{s:?}"
        );
        assert!(s.max_repulsion > 0.0 && s.max_repulsion <= 30.0, "{s:?}");
        assert!((s.stiffness_max / s.stiffness_min - 15.0).abs() < 1e-9);
        let e = RobotDescription::from_urdf(dir.join("missing.urdf")).unwrap_err();
        assert!(e.to_string().contains("missing.urdf"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
