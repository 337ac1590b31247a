//! `tact.Robot`: a URDF model and its rigid-body algorithms (tact-robot).
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use nalgebra::{Point3, Vector3};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use tact_robot::{ModelOptions, RobotData, RobotModel, collision, crba, kinematics, rnea, urdf};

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
    data: Mutex<Scratch>,
}

struct Scratch {
    data: RobotData,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
}

impl PyRobot {
    pub fn new(model: Arc<RobotModel>) -> Self {
        let n = model.dof_count();
        let data = RobotData::new(&model);
        Self {
            model,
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

    fn tool(&self) -> usize {
        self.model.link_count() - 1
    }
}

#[pymethods]
impl PyRobot {
    /// Reads a robot from a URDF file.
    ///
    /// ``armature``: rotor inertia reflected to each joint [kg·m²], added to the mass matrix's
    /// diagonal (URDF has no field for it; default none). ``gravity``: in the root frame [m/s²],
    /// default (0, 0, -9.81).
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
        Ok(Self::new(Arc::new(model)))
    }

    /// The 7-DOF Barrett WAM of ``models/wam7.urdf`` with its rotor inertias
    /// (``tact.WAM_ARMATURE``): the robot of every task, simulation and study.
    #[staticmethod]
    fn wam() -> PyResult<Self> {
        Ok(Self::new(Arc::new(
            tact_robot::wam::model().map_err(errors::model)?,
        )))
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

    /// The link names, root first; the last is the tool link.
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
