//! `tact.Controller` and its two modes, `tact.Superposition` (mode (a)) and `tact.Prioritized` (mode
//! (b)): the Rust controllers, stepped from Python with the GIL released.
use std::sync::{Mutex, MutexGuard, TryLockError};

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use tact_control::{
    ControllerParams, CycleInput, CycleOutcome, HeadPose, HeadSample, Instrumented,
    InstrumentedController, ModeValue, ParamSet, Prioritized, PrioritizedParams, ProtectiveState,
    Superposition, TrackingStatus,
};

use crate::arrays::{self, read_vector, vec_out, write_into};
use crate::robot::{Profile, PyRobot};
use crate::skill::PySkill;

/// What a controller object owns: the Rust controller and the buffers its input is copied into, so
/// that a step allocates nothing.
pub struct Stepper {
    pub ctrl: Box<dyn InstrumentedController + Send>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// The last cycle's time (NaN before the first cycle).
    pub last_time: f64,
}

impl Stepper {
    pub fn new(ctrl: Box<dyn InstrumentedController + Send>, dof: usize) -> Self {
        Self {
            ctrl,
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            last_time: f64::NAN,
        }
    }
}

/// A torque controller: ``step`` once per control cycle (``control_period`` apart, 1 ms by default)
/// with the measured joint state and, when one has arrived, the head sample of the motion capture.
///
/// ``tact.Superposition`` (mode (a)) and ``tact.Prioritized`` (mode (b)) are the two modes;
/// ``tact.TaskSetup.controller`` builds either as a study does. A controller is used from one thread
/// at a time (a second thread stepping it concurrently gets a RuntimeError).
#[pyclass(name = "Controller", module = "tact", subclass, frozen)]
pub struct PyController {
    inner: Mutex<Stepper>,
    dof: usize,
    link_names: Vec<String>,
    /// The parameters it was built with (mode (b)'s own beside the shared ones), for ``params``.
    params: ParamSet,
    /// Whether mode (b)'s parameters are its own (the other modes read only the shared ones).
    mode_b: bool,
}

impl PyController {
    /// `ctrl`, built for `robot` with `params` (and mode (b)'s `prioritized`).
    pub fn from_box(
        ctrl: Box<dyn InstrumentedController + Send>,
        robot: &tact_robot::RobotModel,
        params: ControllerParams,
        prioritized: Option<PrioritizedParams>,
    ) -> Self {
        let dof = robot.dof_count();
        Self {
            inner: Mutex::new(Stepper::new(ctrl, dof)),
            dof,
            link_names: robot.links().iter().map(|l| l.name.clone()).collect(),
            mode_b: prioritized.is_some(),
            params: ParamSet {
                shared: params,
                prioritized: prioritized.unwrap_or_default(),
            },
        }
    }

    /// The controller, or a RuntimeError when another thread is stepping it.
    pub fn lock(&self) -> PyResult<MutexGuard<'_, Stepper>> {
        match self.inner.try_lock() {
            Ok(g) => Ok(g),
            Err(TryLockError::Poisoned(p)) => Ok(p.into_inner()),
            Err(TryLockError::WouldBlock) => Err(PyRuntimeError::new_err(
                "the controller is in use by another thread",
            )),
        }
    }
}

/// A head sample `(stamp, position[3], quaternion_wxyz[4])`.
pub fn parse_head(h: &Bound<'_, PyAny>) -> PyResult<HeadSample> {
    let form = "head must be (stamp, position[3], quaternion_wxyz[4]) or None";
    let len = h.len().map_err(|_| PyTypeError::new_err(form))?;
    if len != 3 {
        return Err(PyValueError::new_err(format!("{form}; got {len} items")));
    }
    let stamp: f64 = h
        .get_item(0)?
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{form}: the stamp is not a number")))?;
    if !stamp.is_finite() {
        return Err(PyValueError::new_err(format!(
            "head stamp = {stamp} is not finite"
        )));
    }
    let p = arrays::fixed::<3>(&h.get_item(1)?, "head position")?;
    let q = arrays::fixed::<4>(&h.get_item(2)?, "head quaternion")?;
    head_sample(stamp, p, q)
}

pub fn head_sample(stamp: f64, p: [f64; 3], q: [f64; 4]) -> PyResult<HeadSample> {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if norm.is_nan() || norm <= 1e-9 {
        return Err(PyValueError::new_err(
            "head quaternion has zero norm (expected a unit quaternion w, x, y, z)",
        ));
    }
    let orientation = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    Ok(HeadSample::new(
        stamp,
        HeadPose::new(Vector3::from(p), orientation),
    ))
}

fn tracking_name(s: TrackingStatus) -> &'static str {
    match s {
        TrackingStatus::NeverSeen => "never-seen",
        TrackingStatus::Tracking => "tracking",
        TrackingStatus::Holding => "holding",
        TrackingStatus::Stale => "stale",
    }
}

fn level_status(status: tact_qp::LevelStatus) -> &'static str {
    match status {
        tact_qp::LevelStatus::NotRun => "not-run",
        tact_qp::LevelStatus::Inactive => "inactive",
        tact_qp::LevelStatus::FastPath => "fast-path",
        tact_qp::LevelStatus::Solved => "solved",
        tact_qp::LevelStatus::Failed(_) => "failed",
    }
}

/// The telemetry of `ctrl`'s last cycle as a dict.
pub fn telemetry_dict<'py>(
    py: Python<'py>,
    ctrl: &dyn Instrumented,
    link_names: &[String],
) -> PyResult<Bound<'py, PyDict>> {
    let t = ctrl.telemetry();
    let d = PyDict::new(py);
    d.set_item("mode", ctrl.mode())?;
    d.set_item("time", t.time)?;
    d.set_item("phase_time", t.phase_time)?;
    d.set_item("risk", t.risk)?;
    d.set_item("phase_rate", t.phase_rate)?;
    d.set_item("tracking", tracking_name(t.tracking))?;
    d.set_item("distance", t.distance)?;
    d.set_item("closest_point", vec_out(py, &t.closest_point))?;
    d.set_item("closest_link", t.closest_link)?;
    d.set_item(
        "closest_link_name",
        t.closest_link.and_then(|l| link_names.get(l)),
    )?;
    d.set_item("repulsion", vec_out(py, &t.repulsion))?;
    d.set_item("tool_position", vec_out(py, &t.tool_position))?;
    d.set_item("desired_acceleration", vec_out(py, &t.desired_acceleration))?;
    d.set_item("task_force", vec_out(py, &t.task_force))?;
    d.set_item("task_moment", vec_out(py, &t.task_moment))?;
    d.set_item("saturated_joints", t.saturated_joints)?;
    d.set_item("input_faults", t.input_faults)?;
    d.set_item("fallbacks", t.fallbacks)?;
    d.set_item(
        "protective",
        match t.protective {
            ProtectiveState::Monitoring => "monitoring",
            ProtectiveState::Retreat => "retreat",
            ProtectiveState::Hold => "hold",
            ProtectiveState::Stop => "stop",
        },
    )?;
    d.set_item("protective_reactions", t.protective_reactions)?;
    let (outcome, detail) = match t.outcome {
        CycleOutcome::NoCycle => ("no-cycle", None),
        CycleOutcome::Solved => ("solved", None),
        CycleOutcome::Fallback(kind) => ("fallback", Some(format!("{kind:?}"))),
        CycleOutcome::InputFault(fault) => ("input-fault", Some(format!("{fault:?}"))),
    };
    d.set_item("outcome", outcome)?;
    d.set_item("outcome_detail", detail)?;
    d.set_item("torques", vec_out(py, ctrl.torques()))?;
    let mut failed: Option<PyErr> = None;
    ctrl.visit_mode_fields(&mut |name, value| {
        let r = if d.contains(name).unwrap_or(false) {
            // A shared field (Telemetry's) the mode reports again: the shared one stays.
            Ok(())
        } else {
            match value {
                ModeValue::Level(status) => d.set_item(name, level_status(status)),
                ModeValue::Count(c) => d.set_item(name, c),
                ModeValue::Number(v) => d.set_item(name, v),
                ModeValue::Protective(p) => d.set_item(name, p.code()),
            }
        };
        if let Err(e) = r {
            failed.get_or_insert(e);
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(d),
    }
}

#[pymethods]
impl PyController {
    /// One control cycle at time ``t`` [s] (non-decreasing) from the measured joint positions ``q``
    /// [rad] and velocities ``qd`` [rad/s] (length ``dof``) and ``head``, the motion-capture sample
    /// received since the last cycle, if any: ``(stamp [s, on the controller's clock], position [m]
    /// (3,), quaternion w, x, y, z (4,))``. Returns the joint torques [N·m] as a new float64 array,
    /// or writes them into ``out`` (a float64 array of length ``dof``) and returns it.
    ///
    /// The Rust cycle runs with the GIL released and allocates nothing. A wrong length, a NaN or
    /// infinite number, a malformed head or a time that goes backwards raise ValueError before the
    /// controller is touched.
    #[pyo3(signature = (t, q, qd, head=None, out=None))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        head: Option<&Bound<'py, PyAny>>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut guard = self.lock()?;
        let s = &mut *guard;
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!("t = {t} is not finite")));
        }
        if t < s.last_time {
            return Err(PyValueError::new_err(format!(
                "time went backwards: t = {t} after {} (call reset() to start again)",
                s.last_time
            )));
        }
        read_vector(q, "q", &mut s.q)?;
        read_vector(qd, "qd", &mut s.qd)?;
        let out = match out {
            Some(o) if !o.is_none() => Some(arrays::check_out(o, self.dof)?),
            _ => None,
        };
        let head = match head {
            Some(h) if !h.is_none() => Some(parse_head(h)?),
            _ => None,
        };
        let (ctrl, q, qd) = (&mut s.ctrl, &s.q[..], &s.qd[..]);
        py.detach(|| {
            ctrl.cycle(&CycleInput {
                time: t,
                q,
                qd,
                head,
            });
        });
        s.last_time = t;
        let tau = s.ctrl.torques();
        match out {
            Some(o) => {
                write_into(o, tau);
                Ok(o.clone().into_any())
            }
            None => Ok(vec_out(py, tau).into_any()),
        }
    }

    /// The last cycle's torques [N·m] (zeros before the first cycle).
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vec_out(py, self.lock()?.ctrl.torques()))
    }

    /// What the last cycle measured and decided: ``risk`` r, ``phase_rate`` α [1/s],
    /// ``phase_time`` [s], ``distance`` d [m], ``tracking``, ``closest_point``, ``repulsion`` f_O [N],
    /// ``tool_position``, ``desired_acceleration``, ``task_force``, ``task_moment``,
    /// ``saturated_joints``, ``input_faults``, ``fallbacks``, ``outcome`` ("no-cycle", "solved",
    /// "fallback", "input-fault") with ``outcome_detail``, ``torques`` and the mode's own fields
    /// (mode (b): each level's ``*_status`` and ``*_iterations``, ``solver_calls``,
    /// ``solver_time_us``, ``hard_violation``, ``safety_violation``, ``qp_cycle_us``).
    fn telemetry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let guard = self.lock()?;
        telemetry_dict(py, guard.ctrl.as_ref(), &self.link_names)
    }

    /// Back to the state before the first cycle: the phase clock at 0, no head seen, no previous
    /// torque (mode (b): the rest posture is taken again at the next cycle).
    fn reset(&self) -> PyResult<()> {
        let mut guard = self.lock()?;
        guard.ctrl.reset();
        guard.last_time = f64::NAN;
        Ok(())
    }

    /// The mode's name: ``superposition``, ``qp-strict`` or ``qp-weighted``.
    #[getter]
    fn mode(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.ctrl.mode())
    }

    /// The number of joints it controls.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    /// The parameters it was built with, every default resolved (those of the robot included): the
    /// parameters' serde form (tact-control's ``ControllerParams`` and, for mode (b),
    /// ``PrioritizedParams`` beside it), nested as the structs are (``params["monitor"]["risk"]
    /// ["max_force"]`` is ``max_repulsion``). Given back as keywords (``tact.Superposition(robot, skill,
    /// **ctrl.params)``), it builds the same controller.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let tree = if self.mode_b {
            self.params.to_value()
        } else {
            self.params.shared_value()
        };
        Ok(pythonize::pythonize(py, &tree)?)
    }

    fn __repr__(&self) -> PyResult<String> {
        Ok(format!(
            "tact.Controller(mode='{}', dof={})",
            self.lock()?.ctrl.mode(),
            self.dof
        ))
    }
}

/// The controllers' defaults on a robot: its tool link, m_T and f_max of its sizing and its torque-rate
/// limit (`ControllerParams::with_sizing`), as a study sizes its controllers
/// (`tact_sim::controllers::task_params`, which adds the task's controlled point and the scene's period).
pub fn default_params(profile: &Profile) -> ControllerParams {
    ControllerParams::with_sizing(
        &profile.tool_link,
        &profile.sizing,
        profile.torque_rate_limit,
    )
}

/// The controller's refusal with its causes (the risk monitor's own message says which setting).
fn control_error(e: tact_control::ControlError) -> PyErr {
    let mut message = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        message.push_str(": ");
        message.push_str(&s.to_string());
        source = s.source();
    }
    PyValueError::new_err(message)
}

/// Control mode (a), the paper's force superposition: τ = h(q, q̇) + J_Tᵀ F_T + J_Oᵀ F_O through
/// recursive Newton-Euler with external wrenches (docs/method.md §3), for ``skill`` (3-D) on
/// ``robot``.
///
/// The defaults come from ``robot`` (``robot.sizing``, ``robot.tool_link``), as a study sizes its
/// controllers: on ``tact.Robot.panda()`` m_T = 5.3 kg, on the WAM 1.6 kg (``ctrl.params`` shows
/// every value in use). Keyword options (``tact_control::ControllerParams``; defaults in brackets):
/// ``virtual_mass`` m_T [the robot's sizing], ``damping`` κ^V [None: the skill's],
/// ``orientation_stiffness`` [10 N·m/rad], ``orientation_damping`` [1 N·m·s/rad], ``joint_damping``
/// [0], ``collision_margin`` [0.02 m], ``blend`` ["per-state" or "mixed"], ``saturate`` [True: clamp
/// to the effort limits], ``tool_link`` [the robot's: "wam_tool", "panda_flange", or a URDF's last
/// link], ``tool_point`` [(0, 0, 0), the controlled point in the tool frame], ``control_period``
/// [0.001 s].
///
/// The risk monitor's (``tact_risk::MonitorSettings``): ``never_seen`` ["maximal-risk" or "no-user"],
/// ``tracking_timeout`` [0.1 s without a head sample, then the head is stale: r = 1, α = 0],
/// ``prediction`` [True: the head extrapolated to the cycle's time; False or None: the last sample
/// held; or a dict of ``acceleration_noise`` (4 m²/s³), ``measurement_noise`` (0.002 m),
/// ``initial_speed`` (1 m/s), ``horizon`` (0.1 s), ``max_speed`` (2.5 m/s), ``jump_gate`` (0.3 m),
/// ``sigma_over_frame`` (True: σ_p constant between frames, at its value when the next is due)],
/// ``sigma_distance`` σ_d [0.25 m], ``sigma_gaze`` σ_ω [1 rad], ``max_repulsion`` f_max [the robot's
/// sizing, 30 N], ``max_phase_rate`` α_max [2 1/s], ``contact_distance`` [1e-6 m],
/// ``max_phase_time`` [1e9 s]. These are the parameters' one schema (tact-control's
/// ``schema``, docs/simulation.md "Controller parameters"): the flat names map to the fields of
/// ``params``, and any top-level field of it is a keyword too (``monitor={"risk": {"sigma_gaze":
/// 0.8}}``, or a TOML file's tree, ``**tomllib.load(f)``). A value out of range raises ValueError
/// naming the keyword, the field's path and its range.
///
/// ``never_seen`` decides what the controller assumes before its first head sample. The default,
/// "maximal-risk", is the fail-safe reading (a user may be anywhere): r = 1 and α = 0, so a
/// controller that is never given a head (``ctrl.step(t, q, qd)`` alone) holds the skill's start
/// and never moves along it. "no-user" takes the workspace as empty until a head is seen (r = 0,
/// α = α_max): for runs without a motion capture.
#[pyclass(name = "Superposition", module = "tact", extends = PyController, frozen)]
pub struct PySuperposition;

#[pymethods]
impl PySuperposition {
    #[new]
    #[pyo3(signature = (robot, skill, **options))]
    fn py_new(
        robot: &Bound<'_, PyRobot>,
        skill: &Bound<'_, PySkill>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let robot = robot.get();
        let model = std::sync::Arc::clone(&robot.model);
        let base = ParamSet::new(default_params(&robot.profile));
        let params = crate::params::overlay(&base, options, Vec::new(), false)?.shared;
        let ctrl = Superposition::new(
            std::sync::Arc::clone(&model),
            std::sync::Arc::clone(&skill.get().inner),
            params.clone(),
        )
        .map_err(control_error)?;
        Ok(
            PyClassInitializer::from(PyController::from_box(Box::new(ctrl), &model, params, None))
                .add_subclass(Self),
        )
    }
}

/// Control mode (b): the task, the repulsion and the limits as prioritised quadratic programs over
/// joint torques, solved by Clarabel every cycle (docs/method.md §4), for ``skill`` on ``robot``.
///
/// ``resolution``: "strict" (lexicographic levels, the default) or "weighted" (one QP after the hard
/// level). ``barrier``: enforce the distance barrier d ≥ d_min on the closest point (default False).
///
/// Keyword options: those of ``tact.Superposition`` (the robot's sizing and the risk monitor's,
/// ``never_seen`` included), and (``tact_control::PrioritizedParams``) ``barrier_distance``
/// [0.15 m], ``barrier_gains`` [(100, 20)], ``barrier_head_velocity`` [True], ``barrier_links`` [3],
/// ``object_points_in_tool`` [none; points in the tool link's frame kept above ``protective.table``],
/// ``posture_gains`` [(25, 10)],
/// ``orientation_gains`` [(100, 20)], ``orientation_weight`` [1], ``task_target`` ["wrench" or
/// "acceleration"], ``safety_reference`` ["superposition", "repulsion" or "virtual-mass"],
/// ``task_metric`` ["inertia" or "plain"], ``task_weight`` ["stiffness" or "precision"],
/// ``solver_time_limit`` [250e-6 s per solve, tact-qp's real-time default; ``tact.simulate`` runs
/// with ``float("inf")`` so that a run does not depend on the machine's load], and the tables ``qp``
/// (tact-qp's ``QpSettings``) and ``protective`` (the protective reaction's ``ProtectiveParams``).
#[pyclass(name = "Prioritized", module = "tact", extends = PyController, frozen)]
pub struct PyPrioritized;

#[pymethods]
impl PyPrioritized {
    #[new]
    #[pyo3(signature = (robot, skill, resolution=None, barrier=None, **options))]
    fn py_new(
        robot: &Bound<'_, PyRobot>,
        skill: &Bound<'_, PySkill>,
        resolution: Option<&str>,
        barrier: Option<bool>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let robot = robot.get();
        let model = std::sync::Arc::clone(&robot.model);
        let mut named = Vec::new();
        if let Some(r) = resolution {
            named.push(("resolution", Value::from(r)));
        }
        if let Some(b) = barrier {
            named.push(("barrier", Value::from(b)));
        }
        let base = ParamSet::new(default_params(&robot.profile));
        let ParamSet {
            shared: params,
            prioritized: p,
        } = crate::params::overlay(&base, options, named, true)?;
        let ctrl = Prioritized::new(
            std::sync::Arc::clone(&model),
            std::sync::Arc::clone(&skill.get().inner),
            params.clone(),
            p.clone(),
        )
        .map_err(control_error)?;
        Ok(PyClassInitializer::from(PyController::from_box(
            Box::new(ctrl),
            &model,
            params,
            Some(p),
        ))
        .add_subclass(Self))
    }
}

/// The defaults of the shared options (those of the risk monitor included) on ``robot``, or without
/// one the WAM's (the default robot's sizing, tool link and rate limit).
#[pyfunction]
#[pyo3(signature = (robot=None))]
pub fn controller_defaults<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyRobot>>,
) -> PyResult<Bound<'py, PyAny>> {
    let params = match robot {
        Some(r) => default_params(&r.get().profile),
        None => ControllerParams::for_robot(&tact_robot::RobotDescription::wam()),
    };
    Ok(pythonize::pythonize(
        py,
        &ParamSet::new(params).shared_value(),
    )?)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_class::<PySuperposition>()?;
    m.add_class::<PyPrioritized>()?;
    m.add_function(wrap_pyfunction!(controller_defaults, m)?)?;
    Ok(())
}
