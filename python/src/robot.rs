//! `tact.Robot`: a URDF model and its rigid-body algorithms (tact-robot).
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use nalgebra::{Point3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tact_control::sizing::TaskSizing;
use tact_robot::{
    ModelOptions, RobotData, RobotDescription, RobotModel, collision, crba, kinematics, rnea, urdf,
};
#[cfg(feature = "sim")]
use tact_sim::RobotSpec;

use crate::arrays::{self, mat_out, read_vector, vec_out};

/// A position (3,) and a rotation matrix (3, 3).
type Pose<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);
use crate::errors;

/// A robot model read from URDF: a serial chain of links with its mass properties, limits, armature
/// and collision shapes, with the rigid-body algorithms of tact-robot (RNEA, CRBA, kinematics).
///
/// Every method takes joint vectors of length ``dof`` (float64 numpy arrays, lists or tuples) and
/// returns float64 numpy arrays. The methods are thread-safe (one scratch buffer, locked per call).
#[pyclass(name = "Robot", module = "tact", frozen)]
pub struct PyRobot {
    pub model: Arc<RobotModel>,
    /// What the URDF cannot say and the controllers' defaults read.
    pub profile: Profile,
    data: Mutex<Scratch>,
}

/// What a robot is beyond its URDF, as tact-robot's [`RobotDescription`] says it: the tool link the
/// controllers drive, the task gains sized to it ([`tact_control::sizing`]), mode (b)'s torque-rate
/// limit; and in the simulation build, the joints' damping and friction in simulation (tact-sim's
/// `RobotSpec`; the controllers do not model them). A controller built
/// for the robot takes its defaults from here, so that `tact.Superposition(robot, skill)` is sized to
/// the robot it is given, as a study's controllers are (`tact_sim::controllers::task_params`).
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// `wam`, `panda` or `fr3` for the robots the project ships, `None` for any other URDF.
    pub name: Option<&'static str>,
    pub tool_link: String,
    pub sizing: TaskSizing,
    pub torque_rate_limit: Option<f64>,
    #[cfg(feature = "sim")]
    pub joint_damping: Vec<f64>,
    #[cfg(feature = "sim")]
    pub joint_friction: Vec<f64>,
}

impl Profile {
    /// The profile of `description`, named `name` when it is a shipped robot.
    #[cfg(not(feature = "sim"))]
    pub fn of_description(description: &RobotDescription, name: Option<&'static str>) -> Self {
        Self {
            name,
            tool_link: description.tool_link.clone(),
            sizing: description.sizing,
            torque_rate_limit: description.torque_rate_limit,
        }
    }

    /// The profile of `spec`, named `name` when it is a shipped robot.
    #[cfg(feature = "sim")]
    pub fn of_spec(spec: &RobotSpec, name: Option<&'static str>) -> Self {
        Self {
            name,
            tool_link: spec.tool_link.clone(),
            sizing: spec.sizing,
            torque_rate_limit: spec.torque_rate_limit,
            joint_damping: spec.joint_damping.clone(),
            joint_friction: spec.joint_friction.clone(),
        }
    }

    /// A shipped robot's profile by name.
    fn shipped(name: &'static str) -> Option<Self> {
        #[cfg(feature = "sim")]
        return RobotSpec::by_name(name).map(|s| Self::of_spec(&s, Some(name)));
        #[cfg(not(feature = "sim"))]
        return RobotDescription::by_name(name).map(|d| Self::of_description(&d, Some(name)));
    }

    /// Any URDF's profile, as tact-sim takes any URDF to be (`tact simulate --robot PATH.urdf`): the last
    /// link as tool, its sizing derived at its own postures, mode (b)'s default torque rate, no joint
    /// damping or friction.
    fn of_urdf(path: &std::path::Path) -> PyResult<Self> {
        let description = RobotDescription::from_urdf(path).map_err(errors::model)?;
        #[cfg(feature = "sim")]
        return Ok(Self::of_spec(
            &RobotSpec::from_description(description),
            None,
        ));
        #[cfg(not(feature = "sim"))]
        return Ok(Self::of_description(&description, None));
    }
}

/// The sizing as a dict: ``virtual_mass`` m_T [kg], ``max_repulsion`` f_max [N], ``stiffness_min`` and
/// ``stiffness_max`` [κ_min, κ_max] [1/s²].
pub fn sizing_dict<'py>(py: Python<'py>, s: &TaskSizing) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("virtual_mass", s.virtual_mass)?;
    d.set_item("max_repulsion", s.max_repulsion)?;
    d.set_item("stiffness_min", s.stiffness_min)?;
    d.set_item("stiffness_max", s.stiffness_max)?;
    Ok(d)
}

struct Scratch {
    data: RobotData,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl PyRobot {
    pub fn new(model: Arc<RobotModel>, profile: Profile) -> Self {
        let n = model.dof_count();
        let data = RobotData::new(&model);
        Self {
            model,
            profile,
            data: Mutex::new(Scratch {
                data,
                q: vec![0.0; n],
                qd: vec![0.0; n],
                qdd: vec![0.0; n],
            }),
        }
    }

    fn scratch(&self) -> std::sync::MutexGuard<'_, Scratch> {
        self.data.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The tool link's index: the profile's tool link (checked to exist when the robot was made).
    fn tool(&self) -> usize {
        self.model
            .link_index(&self.profile.tool_link)
            .unwrap_or(self.model.link_count() - 1)
    }

    /// A shipped robot by name: its URDF with its armature, and its profile.
    fn shipped(name: &str) -> PyResult<Self> {
        let names = tact_robot::description::NAMES;
        let (Some(description), Some(profile)) = (
            RobotDescription::by_name(name),
            names
                .into_iter()
                .find(|n| *n == name)
                .and_then(Profile::shipped),
        ) else {
            return Err(PyValueError::new_err(format!(
                "robot '{name}': expected one of {}",
                names.map(|n| format!("'{n}'")).join(", ")
            )));
        };
        let model = description.model().map_err(errors::model)?;
        Ok(Self::new(Arc::new(model), profile))
    }
}

#[pymethods]
impl PyRobot {
    /// Reads a robot from a URDF file: only what the file says (the shipped robots with what their
    /// URDF cannot carry are ``Robot.wam()``, ``Robot.panda()``, ``Robot.by_name``).
    ///
    /// ``armature``: rotor inertia reflected to each joint [kg·m²], added to the mass matrix's
    /// diagonal (URDF has no field for it; default none). ``gravity``: in the root frame [m/s²],
    /// default (0, 0, -9.81). Its tool link is its last link and its ``sizing`` derived at its own
    /// postures (``tact_robot::sizing::derive`` over IK seeds spread across the joint ranges), as
    /// ``tact simulate --robot PATH.urdf`` takes any URDF; give a controller ``virtual_mass`` and
    /// ``max_repulsion`` sized to the robot's task poses where they are known.
    #[staticmethod]
    #[pyo3(signature = (path, armature=None, gravity=None))]
    fn from_urdf(
        path: PathBuf,
        armature: Option<&Bound<'_, PyAny>>,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut options = ModelOptions::default();
        if let Some(a) = armature {
            options.armature = Some(arrays::vector(a, "armature")?);
        }
        if let Some(g) = gravity {
            options.gravity = Vector3::from(arrays::fixed::<3>(g, "gravity")?);
        }
        let model = urdf::from_file(&path, &options).map_err(errors::model)?;
        Ok(Self::new(Arc::new(model), Profile::of_urdf(&path)?))
    }

    /// The 7-DOF Barrett WAM of ``models/wam7.urdf`` with its rotor inertias
    /// (``tact.WAM_ARMATURE``), the tool plate ``wam_tool`` and its sizing (``tact.WAM_SIZING``): the
    /// default robot of every task, simulation and study.
    #[staticmethod]
    fn wam() -> PyResult<Self> {
        Self::shipped("wam")
    }

    /// The Franka Emika Panda of ``models/panda.urdf`` with what its URDF cannot carry (as
    /// ``tact_sim::RobotSpec::panda``): MuJoCo Menagerie's armature (0.1 kg·m² per joint) and joint
    /// damping in simulation (1 N·m·s/rad), the flange ``panda_flange`` as tool, its own sizing
    /// (``tact.PANDA_SIZING``) and libfranka's torque-rate limit (1000 N·m/s, which mode (b) keeps).
    #[staticmethod]
    fn panda() -> PyResult<Self> {
        Self::shipped("panda")
    }

    /// The Franka Research 3 of ``models/fr3.urdf`` with what its URDF cannot carry (as
    /// ``tact_sim::RobotSpec::fr3``): MuJoCo Menagerie's armature, the flange ``fr3_flange`` as tool,
    /// its own sizing (``tact.FR3_SIZING``) and Franka's torque-rate limit (1000 N·m/s, which mode (b)
    /// keeps).
    #[staticmethod]
    fn fr3() -> PyResult<Self> {
        Self::shipped("fr3")
    }

    /// A robot the project ships, by the name ``tact simulate --robot`` takes: "wam", "panda" or
    /// "fr3".
    #[staticmethod]
    fn by_name(name: &str) -> PyResult<Self> {
        Self::shipped(name)
    }

    /// The number of degrees of freedom n.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof_count()
    }

    /// The robot's URDF name.
    #[getter]
    fn name(&self) -> String {
        self.model.name().to_string()
    }

    /// The shipped robot's name ("wam", "panda", "fr3"), None for a robot read with ``from_urdf``.
    #[getter]
    fn robot(&self) -> Option<&'static str> {
        self.profile.name
    }

    /// The tool link: where the controllers' task force acts by default, and the link of
    /// ``tool_position`` and ``link_pose`` (a URDF read with ``from_urdf``: its last link).
    #[getter]
    fn tool_link(&self) -> String {
        self.profile.tool_link.clone()
    }

    /// The task gains sized to this robot (``tact_control::sizing``), the controllers' defaults: a
    /// dict of ``virtual_mass`` m_T [kg], ``max_repulsion`` f_max [N], ``stiffness_min`` and
    /// ``stiffness_max`` [1/s²] (the range its tasks are learned with). A URDF read with
    /// ``from_urdf`` has the one derived at its own postures (as ``tact simulate --robot PATH.urdf``):
    /// override it with the controllers' ``virtual_mass`` and ``max_repulsion``.
    #[getter]
    fn sizing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        sizing_dict(py, &self.profile.sizing)
    }

    /// The largest torque rate a joint may be commanded [N·m/s] (the Panda's 1000), which mode (b)
    /// keeps by default; None where mode (b)'s own default applies (each joint 50 times its effort
    /// per second).
    #[getter]
    fn torque_rate_limit(&self) -> Option<f64> {
        self.profile.torque_rate_limit
    }

    /// Viscous damping of each joint in simulation [N·m·s/rad] (MuJoCo's, the scene's): a disturbance
    /// the controllers do not model (their ``joint_damping`` stays 0). Simulation build only.
    #[cfg(feature = "sim")]
    #[getter]
    fn joint_damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.profile.joint_damping)
    }

    /// Dry friction of each joint in simulation [N·m], unmodelled by the controllers as well.
    /// Simulation build only.
    #[cfg(feature = "sim")]
    #[getter]
    fn joint_friction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.profile.joint_friction)
    }

    /// The link names, root first (for a URDF read with ``from_urdf`` the last is the tool link).
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.links().iter().map(|l| l.name.clone()).collect()
    }

    /// The names of the n moving joints, in the order of q.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        (0..self.model.dof_count())
            .map(|i| self.model.link(self.model.dof_link(i)).joint_name.clone())
            .collect()
    }

    /// The armature of each joint [kg·m²].
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.model.armature())
    }

    /// The joint limits: a dict of arrays ``lower``, ``upper`` [rad], ``velocity`` [rad/s] and
    /// ``effort`` [N·m] (absent limits are ±inf).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.model.limits();
        let d = PyDict::new(py);
        let col = |f: fn(&tact_robot::DofLimits) -> f64| l.iter().map(f).collect::<Vec<_>>();
        d.set_item("lower", vec_out(py, &col(|x| x.position_lower)))?;
        d.set_item("upper", vec_out(py, &col(|x| x.position_upper)))?;
        d.set_item("velocity", vec_out(py, &col(|x| x.velocity)))?;
        d.set_item("effort", vec_out(py, &col(|x| x.effort)))?;
        Ok(d)
    }

    /// Inverse dynamics by recursive Newton-Euler: τ = M(q)q̈ + h(q, q̇), armature included.
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        read_vector(qd, "qd", &mut s.qd)?;
        read_vector(qdd, "qdd", &mut s.qdd)?;
        s.data.clear_external_wrenches();
        let tau = rnea::rnea(&self.model, &mut s.data, &s.q, &s.qd, &s.qdd);
        Ok(vec_out(py, tau.as_slice()))
    }

    /// h(q, q̇): the Coriolis, centrifugal and gravity torques (τ at q̈ = 0).
    fn bias_forces<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        read_vector(qd, "qd", &mut s.qd)?;
        let h = rnea::bias_forces(&self.model, &mut s.data, &s.q, &s.qd);
        Ok(vec_out(py, h.as_slice()))
    }

    /// The joint-space mass matrix M(q) by the composite rigid-body algorithm, armature included
    /// (n × n).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        let m = crba::mass_matrix(&self.model, &mut s.data, &s.q);
        let n = m.nrows();
        let row_major = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| m[(r, c)])
            .collect();
        Ok(mat_out(py, n, n, row_major))
    }

    /// g(q): the torques that hold the robot still against gravity.
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        let g = rnea::gravity_torques(&self.model, &mut s.data, &s.q);
        Ok(vec_out(py, g.as_slice()))
    }

    /// The world position [m] of ``point`` (in the tool link's frame, default its origin) at q.
    #[pyo3(signature = (q, point=None))]
    fn tool_position<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = match point {
            Some(p) => arrays::fixed::<3>(p, "point")?,
            None => [0.0; 3],
        };
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        kinematics::forward_kinematics(&self.model, &mut s.data, &s.q);
        let x = s.data.point_in_world(self.tool(), &Point3::from(p));
        Ok(vec_out(py, x.coords.as_slice()))
    }

    /// The pose of a link at q: (position [m] (3,), rotation matrix (3, 3)), the link given by name or
    /// index (default the tool link).
    #[pyo3(signature = (q, link=None))]
    fn link_pose<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        link: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Pose<'py>> {
        let index = self.link_index(link)?;
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        kinematics::forward_kinematics(&self.model, &mut s.data, &s.q);
        let pose = s.data.link_in_world(index);
        let r = pose.rotation.to_rotation_matrix();
        let rot = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| r[(i, j)])
            .collect();
        Ok((
            vec_out(py, pose.translation.vector.as_slice()),
            mat_out(py, 3, 3, rot),
        ))
    }

    /// The robot point closest to ``point`` (world frame) at q, over the collision shapes inflated by
    /// ``margin`` [m]: a dict with ``distance`` [m] (0 inside), ``link`` (index), ``link_name``,
    /// ``point`` (world) and ``direction`` (unit, from ``point`` toward the robot), ``inside``; or None
    /// when the robot has no collision shape.
    #[pyo3(signature = (q, point, margin=0.0))]
    fn closest_point<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        point: &Bound<'py, PyAny>,
        margin: f64,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "margin = {margin} must be finite and non-negative"
            )));
        }
        let p = arrays::fixed::<3>(point, "point")?;
        let mut guard = self.scratch();
        let s = &mut *guard;
        read_vector(q, "q", &mut s.q)?;
        kinematics::forward_kinematics(&self.model, &mut s.data, &s.q);
        let Some(c) = collision::closest_point(&self.model, &mut s.data, &Point3::from(p), margin)
        else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("distance", c.distance)?;
        d.set_item("link", c.link)?;
        d.set_item("link_name", &self.model.link(c.link).name)?;
        d.set_item("point", vec_out(py, c.point_in_world.coords.as_slice()))?;
        d.set_item("direction", vec_out(py, c.direction.as_slice()))?;
        d.set_item("inside", c.inside)?;
        Ok(Some(d))
    }

    fn __repr__(&self) -> String {
        format!(
            "tact.Robot('{}', dof={}, links={})",
            self.model.name(),
            self.model.dof_count(),
            self.model.link_count()
        )
    }
}

impl PyRobot {
    fn link_index(&self, link: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        let Some(link) = link else {
            return Ok(self.tool());
        };
        if let Ok(name) = link.extract::<String>() {
            return self.model.link_index(&name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "the robot has no link named '{name}'; its links: {}",
                    self.link_names().join(", ")
                ))
            });
        }
        let i: usize = link
            .extract()
            .map_err(|_| PyValueError::new_err("link must be a link name or index"))?;
        if i >= self.model.link_count() {
            return Err(PyValueError::new_err(format!(
                "link index {i} is out of range: the robot has {} links",
                self.model.link_count()
            )));
        }
        Ok(i)
    }
}
