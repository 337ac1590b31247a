//! The MuJoCo closed loop and the studies from Python (tact-sim through tact-study, as `tact
//! simulate` and `tact study` run them), the task set-ups and the scenario plans.
use std::path::PathBuf;
use std::sync::Arc;

use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
use tact_sim::RobotSpec;
use tact_sim::controllers::{ControllerKind, ControllerOptions};
use tact_sim::mocap::MocapSettings;
use tact_sim::run::{DEFAULT_RATE, RATES, RunSettings, TaskSetup};
use tact_sim::scenario::ScenarioPlan;
use tact_sim::scene::TaskObject;
use tact_study::report::{RunDescription, RunReport, write_log};
use tact_study::{Disturbance, ScenarioOverrides, StudyController, run_paired, scenarios};

use crate::arrays::{self, mat_out, vec_out};
use crate::control::PyController;
use crate::errors;
use crate::robot::{Profile, PyRobot};
use crate::skill::{PySkill, parse_task};
pub use crate::study::{records_to_py, run_study, shard, study_controllers, threads};

/// A JSON value as the Python object `json.loads` would make of it.
pub fn json_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, v)?)
}

// The signatures below write tact-sim's default rate and tact-skill's default number of
// demonstrations as literals, so that Python's help shows them.
const _: () = assert!(DEFAULT_RATE == 1000.0 && tact_skill::synthetic::DEFAULT_COUNT == 7);

/// The robot of a simulation (as `tact simulate --robot`): the WAM by default, a shipped robot by name
/// ("wam", "panda") or by its URDF's path (`models/panda.urdf` is the Panda with its armature, tool
/// link and sizing, not a bare URDF), or any serial robot's URDF with primitive collision shapes
/// (`RobotSpec::from_urdf`: no armature, the last link as tool, the WAM's sizing). With it, the
/// profile of the robot for the objects made from it (`TaskSetup.robot`).
pub fn robot_spec(urdf: Option<PathBuf>) -> PyResult<(RobotSpec, Profile)> {
    let Some(path) = urdf else {
        return Ok((
            RobotSpec::wam(),
            Profile::of_spec(&RobotSpec::wam(), Some("wam")),
        ));
    };
    // A shipped robot by its name, or by its URDF's text wherever the file is.
    let shipped = path.to_str().and_then(RobotSpec::by_name).or_else(|| {
        std::fs::read_to_string(&path)
            .ok()
            .and_then(|text| RobotSpec::by_urdf_text(&text))
    });
    if let Some(spec) = shipped {
        let name = RobotSpec::NAMES.into_iter().find(|n| *n == spec.name);
        let profile = Profile::of_spec(&spec, name);
        return Ok((spec, profile));
    }
    let spec = RobotSpec::from_urdf(path).map_err(errors::sim)?;
    let profile = Profile::of_spec(&spec, None);
    Ok((spec, profile))
}

pub(crate) fn check_rate(rate: f64) -> PyResult<()> {
    if !RATES.contains(&rate) {
        return Err(PyValueError::new_err(format!(
            "rate = {rate} Hz is outside [{}, {}] (the default is {DEFAULT_RATE})",
            RATES.start(),
            RATES.end()
        )));
    }
    Ok(())
}

pub(crate) fn check_latency(latency: f64) -> PyResult<()> {
    if !(0.0..=1.0).contains(&latency) {
        return Err(PyValueError::new_err(format!(
            "latency = {latency} s is outside [0, 1] (the default is {})",
            MocapSettings::default().latency
        )));
    }
    Ok(())
}

/// A controller name of `tact simulate --controller` or `tact study --controllers`, the latter's
/// `+barrier` variants included: the mode and whether it has the barrier.
pub(crate) fn parse_controller(name: &str) -> PyResult<(ControllerKind, bool)> {
    let (base, own) = match name.strip_suffix("+barrier") {
        Some(b) => (b, true),
        None => (name, false),
    };
    match ControllerKind::parse(base) {
        Some(kind) if own && !kind.is_qp() => Err(PyValueError::new_err(
            "the barrier applies to the mode (b) controllers only: qp-strict, qp-weighted",
        )),
        Some(kind) => Ok((kind, own)),
        None => Err(PyValueError::new_err(format!(
            "unknown controller '{name}'; the controllers are: superposition, qp-strict, qp-weighted, \
             qp-strict+barrier, qp-weighted+barrier, and the baselines impedance, distance-only, ssm, \
             task-only"
        ))),
    }
}

pub(crate) fn builtin(kind: ControllerKind, barrier: bool) -> StudyController {
    StudyController::builtin(
        kind,
        ControllerOptions {
            barrier,
            ..ControllerOptions::default()
        },
    )
}

/// A built-in controller of `kind` for `setup` as [`builtin`] builds it for a study, with its report.
fn build_builtin(
    kind: ControllerKind,
    barrier: bool,
    setup: &TaskSetup,
) -> PyResult<Box<dyn tact_control::InstrumentedController + Send>> {
    let options = ControllerOptions {
        barrier: barrier && kind.is_qp(),
        ..ControllerOptions::default()
    };
    tact_sim::controllers::build_controller(kind, setup, &options).map_err(errors::sim)
}

/// The scenario overrides given as keywords (`tact simulate`'s scenario flags: tact-study's
/// `ScenarioOverrides` through serde; None keeps the preset's value). An unknown keyword is a TypeError
/// naming them, a value of the wrong type or an unknown variant a ValueError naming the keyword.
fn overrides(keywords: Option<&Bound<'_, PyDict>>) -> PyResult<ScenarioOverrides> {
    let mut table = serde_json::Map::new();
    for (k, v) in keywords.into_iter().flat_map(|d| d.iter()) {
        if !v.is_none() {
            table.insert(k.extract()?, crate::params::to_json(&v)?);
        }
    }
    serde_path_to_error::deserialize(Value::Object(table)).map_err(|e| {
        let (path, message) = (e.path().to_string(), e.inner().to_string());
        if message.starts_with("unknown field") {
            PyTypeError::new_err(format!("unexpected keyword argument: {message}"))
        } else {
            PyValueError::new_err(format!("{path}: {message}"))
        }
    })
}

/// A task learned and placed on a robot (the WAM by default), as every simulation and study sets it
/// up: the skill, the start configuration, the controlled point, the scene and the control rate.
#[pyclass(name = "TaskSetup", module = "tact", frozen)]
pub struct PyTaskSetup {
    pub inner: TaskSetup,
    /// The robot's profile, for `robot` (whose controllers then take the set-up's sizing).
    pub profile: Profile,
}

/// Learns ``task`` ("tray" or "ironing") from ``demonstrations`` synthetic demonstrations of ``seed``
/// with the robot's stiffness range (or reads the skill file ``model``), places it on the robot
/// (inverse kinematics of the demonstrations' mean start) and sets the control rate ``rate`` [Hz],
/// exactly as ``tact simulate`` and ``tact study`` do. ``robot``: "wam" (the default), "panda", a
/// shipped robot's URDF path (``models/panda.urdf`` is the Panda with its armature, tool link and
/// sizing), or any serial robot's URDF with primitive collision shapes.
#[pyfunction]
#[pyo3(signature = (task="tray", seed=1, *, demonstrations=7, model=None, rate=1000.0, robot=None))]
pub fn task_setup(
    py: Python<'_>,
    task: &str,
    seed: u64,
    demonstrations: usize,
    model: Option<PathBuf>,
    rate: f64,
    robot: Option<PathBuf>,
) -> PyResult<PyTaskSetup> {
    let task = parse_task(task)?;
    check_rate(rate)?;
    if demonstrations == 0 {
        return Err(PyValueError::new_err("demonstrations must be at least 1"));
    }
    let (robot, profile) = robot_spec(robot)?;
    let setup = py
        .detach(|| {
            tact_study::study::task_setup(
                &robot,
                task,
                seed,
                demonstrations,
                model.as_deref(),
                rate,
            )
        })
        .map_err(errors::study)?;
    Ok(PyTaskSetup {
        inner: setup,
        profile,
    })
}

#[pymethods]
impl PyTaskSetup {
    /// "tray" or "ironing".
    #[getter]
    fn task(&self) -> &'static str {
        self.inner.task.name()
    }

    /// The learned skill.
    #[getter]
    fn skill(&self) -> PySkill {
        PySkill {
            inner: Arc::clone(&self.inner.skill),
        }
    }

    /// The robot, with its armature, tool link and sizing: a controller built for it with
    /// ``tact.Superposition(setup.robot, setup.skill, tool_point=setup.tool_point,
    /// control_period=setup.timestep)`` is the study's own (``controller``).
    #[getter]
    fn robot(&self) -> PyRobot {
        PyRobot::new(Arc::clone(&self.inner.robot), self.profile.clone())
    }

    /// The start configuration [rad]: the controlled point at the demonstrations' mean start.
    #[getter]
    fn q_start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.inner.q_start)
    }

    /// The controlled point in the tool frame [m] (the tray's centre, the iron's sole).
    #[getter]
    fn tool_point<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, &self.inner.tool_point)
    }

    /// The carried object's bottom corners in the tool link's frame [m] (a list of [x, y, z]; empty
    /// without an object), as the study's mode (b) keeps them above the scene's table: give them to
    /// ``tact.Prioritized`` as ``object_points_in_tool``, with the table as ``protective={"table":
    /// ...}``.
    #[getter]
    fn object_points_in_tool(&self) -> Vec<[f64; 3]> {
        self.inner.scene.object.bottom_corners_in_tool()
    }

    /// The nominal duration of the movement [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The phase time at which the movement is complete [s].
    #[getter]
    fn phase_duration(&self) -> f64 {
        self.inner.skill.phase_duration()
    }

    /// The control rate [Hz] and its period, MuJoCo's step [s].
    #[getter]
    fn rate(&self) -> f64 {
        self.inner.rate()
    }

    #[getter]
    fn timestep(&self) -> f64 {
        self.inner.scene.timestep
    }

    /// The goal: the last attractor μ_K [m].
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let s = &self.inner.skill;
        vec_out(py, s.attractor(s.states() - 1))
    }

    /// The scene of tact-sim (crates/tact-sim/src/scene.rs): ``table_centre`` (top centre [m]),
    /// ``table_half_extents``, ``object`` ("tray", "iron" or "none"), ``head_radius``,
    /// ``joint_damping`` [N·m·s/rad], ``joint_friction`` [N·m] and ``timestep`` [s].
    #[getter]
    fn scene<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner.scene;
        let d = PyDict::new(py);
        d.set_item("table_centre", vec_out(py, &s.table_centre))?;
        d.set_item("table_half_extents", vec_out(py, &s.table_half_extents))?;
        d.set_item(
            "object",
            match s.object {
                TaskObject::None => "none",
                TaskObject::Tray => "tray",
                TaskObject::Iron => "iron",
            },
        )?;
        d.set_item("head_radius", s.head_radius)?;
        d.set_item("joint_damping", vec_out(py, &s.joint_damping))?;
        d.set_item("joint_friction", vec_out(py, &s.joint_friction))?;
        d.set_item("timestep", s.timestep)?;
        d.set_item("iron_sole_offset", tact_skill::synthetic::IRON_SOLE_OFFSET)?;
        d.set_item("urdf", s.urdf.file().display().to_string())?;
        d.set_item("urdf_xml", s.urdf.text().map_err(errors::model)?.as_ref())?;
        d.set_item("tool_link", &s.tool_link)?;
        Ok(d)
    }

    /// A fresh controller for this task as a study builds it (the task's controlled point and control
    /// period; mode (b) without a wall-clock limit on its solves): ``name`` is "superposition",
    /// "qp-strict", "qp-weighted", a "+barrier" variant of mode (b), or a baseline: "impedance",
    /// "distance-only", "ssm", "task-only".
    #[pyo3(signature = (name="superposition", barrier=false))]
    fn controller(&self, py: Python<'_>, name: &str, barrier: bool) -> PyResult<Py<PyController>> {
        let (kind, own) = parse_controller(name)?;
        if barrier && !kind.is_qp() {
            return Err(PyValueError::new_err(
                "the barrier applies to the mode (b) controllers only: qp-strict, qp-weighted",
            ));
        }
        let ctrl = build_builtin(kind, own || barrier, &self.inner)?;
        Py::new(
            py,
            PyController::from_box(
                ctrl,
                &self.inner.robot,
                tact_sim::controllers::task_params(&self.inner),
                None,
            ),
        )
    }

    /// The scenario ``scenario`` (a preset of ``tact.SCENARIOS``, its values overridden by the keywords
    /// as ``tact simulate``'s flags do) made concrete on ``reference_path``, the (N, 3) tool path of the
    /// undisturbed run of this task, one point per control period: where the head is and looks, when
    /// the motion capture sees it, and the push.
    #[pyo3(signature = (scenario, reference_path, **overrides))]
    fn plan(
        &self,
        scenario: &str,
        reference_path: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyScenarioPlan> {
        let o = self::overrides(overrides)?;
        let resolved = scenarios::resolve(scenario, &o).map_err(errors::study)?;
        let (_, _, flat) = arrays::matrix(reference_path, "reference_path", Some(3))?;
        let path: Vec<Vector3<f64>> = flat
            .chunks(3)
            .map(|c| Vector3::new(c[0], c[1], c[2]))
            .collect();
        let plan =
            tact_study::paired::plan_on_path(&self.inner, &path, &Disturbance::from(resolved));
        Ok(PyScenarioPlan {
            inner: plan,
            label: scenario.to_string(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "tact.TaskSetup('{}', states={}, duration={} s, rate={} Hz)",
            self.inner.task.name(),
            self.inner.skill.states(),
            self.inner.duration(),
            self.inner.rate()
        )
    }
}

/// A scenario made concrete for one task (``TaskSetup.plan``): the head's true pose over sim time,
/// when the motion capture sees it, and the push on the tool.
#[pyclass(name = "ScenarioPlan", module = "tact", frozen)]
pub struct PyScenarioPlan {
    inner: ScenarioPlan,
    label: String,
}

#[pymethods]
impl PyScenarioPlan {
    /// The head's true pose at sim time ``t`` [s]: (position [m] (3,), quaternion w, x, y, z (4,)).
    fn head_pose<'py>(
        &self,
        py: Python<'py>,
        t: f64,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let h = self.inner.head_pose(t);
        let q = h.orientation;
        (
            vec_out(py, h.position.as_slice()),
            vec_out(py, &[q.w, q.i, q.j, q.k]),
        )
    }

    /// Whether the motion capture sees the head at sim time ``t``.
    fn visible(&self, t: f64) -> bool {
        self.inner.visible(t)
    }

    /// The push on the tool at sim time ``t`` (world frame) [N].
    fn push<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.push_at(t).as_slice())
    }

    /// The scenario's name as given, and its kind's parameters.
    #[getter]
    fn scenario(&self) -> String {
        self.label.clone()
    }

    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(
            py,
            &tact_sim::scenario::Scenario::from_spec(&self.inner.spec).map_or_else(
                || scenarios::spec_parameters(&self.inner.spec),
                |s| scenarios::parameters(&s),
            ),
        )
    }

    /// The nominal duration of the movement [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }
}

/// What a `simulate` run gives back, made while the GIL is released.
struct Simulated {
    report: Value,
    log: Option<LogData>,
}

struct LogData {
    columns: Vec<(&'static str, Vec<f64>)>,
    vectors: Vec<(&'static str, Vec<f64>)>,
    tau: Vec<f64>,
    dofs: usize,
    tool_path: Vec<f64>,
    reference_path: Vec<f64>,
    mode_fields: Vec<&'static str>,
    mode: Vec<f64>,
}

fn flat_path(path: &[Vector3<f64>]) -> Vec<f64> {
    path.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
}

/// One closed-loop run in MuJoCo, exactly as ``tact simulate``: the undisturbed run of the same task,
/// controller and seed first (the scenario places the head beside its path and the deviation is
/// measured from it), then the scenario. Returns the metrics as ``metrics.json`` holds them (a dict:
/// the task, controller, scenario, its parameters, seed, rate, ``completion_time_s``,
/// ``min_head_distance_m``, ``max_deviation_m``, ``final_error_m``, ``min_phase_rate``,
/// ``risk_integral_s``, ``peak_torque_nm``, ``fallbacks``, ``cycle_us``, ...).
///
/// ``controller``: "superposition", "qp-strict", "qp-weighted" (``barrier=True`` or a "+barrier"
/// name for mode (b) with the barrier). ``scenario``: a name of ``tact.SCENARIOS``; the keywords
/// ``head_at``, ``head_offset``, ``gaze``, ``push_force``, ``push_dir``, ``dropout_start``,
/// ``dropout_duration`` override its values (one that does not apply to it is a ValueError).
/// ``model``: a skill file instead of learning from 7 synthetic demonstrations of ``seed``.
/// ``out``: also write ``metrics.json`` and ``log.csv`` there. ``log=True``: add ``"log"``, a dict of
/// the per-step arrays (``t``, ``phase_time``, ``risk``, ``phase_rate``, ``distance``, ``tool``,
/// ``closest_point``, ``head``, ``tau`` and the mode's fields) with ``tool_path`` and
/// ``reference_path`` (N, 3).
#[pyfunction]
#[pyo3(signature = (task="tray", controller="superposition", scenario="none", seed=1, *, barrier=false,
                    model=None, latency=None, rate=1000.0, out=None, log=false, robot=None,
                    **overrides))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    task: &str,
    controller: &str,
    scenario: &str,
    seed: u64,
    barrier: bool,
    model: Option<PathBuf>,
    latency: Option<f64>,
    rate: f64,
    out: Option<PathBuf>,
    log: bool,
    robot: Option<PathBuf>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let task = parse_task(task)?;
    let (kind, own) = parse_controller(controller)?;
    if barrier && !kind.is_qp() {
        return Err(PyValueError::new_err(
            "barrier applies to the mode (b) controllers only: qp-strict, qp-weighted",
        ));
    }
    let barrier = barrier || own;
    let o = self::overrides(overrides)?;
    let resolved = scenarios::resolve(scenario, &o).map_err(errors::study)?;
    let latency = latency.unwrap_or(MocapSettings::default().latency);
    check_latency(latency)?;
    check_rate(rate)?;
    let (robot, _) = robot_spec(robot)?;
    let label = scenario.to_string();
    let result = py.detach(|| -> tact_study::Result<Simulated> {
        let setup = tact_study::study::task_setup(
            &robot,
            task,
            seed,
            tact_skill::synthetic::DEFAULT_COUNT,
            model.as_deref(),
            rate,
        )?;
        let scene = setup.build_scene()?;
        let settings = RunSettings {
            mocap: MocapSettings {
                latency,
                ..MocapSettings::default()
            },
            seed,
            keep_log: log || out.is_some(),
            ..RunSettings::default()
        };
        let study_controller = builtin(kind, barrier);
        let mut c = study_controller.build(&setup)?;
        let pair = run_paired(
            &scene,
            &setup,
            c.as_mut(),
            &Disturbance::from(resolved),
            &settings,
        )?;
        let run = pair.run();
        let report = RunReport::new(
            &RunDescription {
                robot: robot.urdf.file(),
                dofs: setup.robot.dof_count(),
                task: task.name(),
                controller: kind.name(),
                barrier,
                scenario_label: &label,
                scenario: resolved,
                file: None,
                seed,
                model: model.as_deref(),
                latency_s: latency,
                rate_hz: rate,
                nominal_duration_s: setup.duration(),
            },
            run,
        );
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).map_err(|source| tact_study::StudyError::Io {
                path: dir.clone(),
                source,
            })?;
            report.write(&dir.join("metrics.json"))?;
            write_log(&dir.join("log.csv"), &run.run)?;
        }
        let value = serde_json::to_value(&report).unwrap_or(Value::Null);
        let log = log.then(|| {
            let rows = &run.run.log;
            let n = setup.robot.dof_count();
            let col = |f: fn(&tact_sim::run::LogRow) -> f64| rows.iter().map(f).collect::<Vec<_>>();
            let vec3 = |f: fn(&tact_sim::run::LogRow) -> [f64; 3]| {
                rows.iter().flat_map(f).collect::<Vec<_>>()
            };
            LogData {
                columns: vec![
                    ("t", col(|r| r.t)),
                    ("phase_time", col(|r| r.phase_time)),
                    ("risk", col(|r| r.risk)),
                    ("phase_rate", col(|r| r.phase_rate)),
                    ("distance", col(|r| r.distance)),
                ],
                vectors: vec![
                    ("tool", vec3(|r| r.tool)),
                    ("closest_point", vec3(|r| r.closest_point)),
                    ("head", vec3(|r| r.head)),
                ],
                tau: rows.iter().flat_map(|r| r.tau.iter().copied()).collect(),
                dofs: n,
                tool_path: flat_path(&run.run.tool_path),
                reference_path: flat_path(pair.reference.path()),
                mode_fields: run.run.mode_fields.clone(),
                mode: rows.iter().flat_map(|r| r.mode.iter().copied()).collect(),
            }
        });
        Ok(Simulated { report: value, log })
    });
    let result = result.map_err(errors::study)?;
    let d = json_to_py(py, &result.report)?.cast_into::<PyDict>()?;
    if let Some(l) = result.log {
        let ld = PyDict::new(py);
        let steps = l.columns.first().map_or(0, |c| c.1.len());
        for (name, v) in &l.columns {
            ld.set_item(*name, vec_out(py, v))?;
        }
        for (name, v) in l.vectors {
            ld.set_item(name, mat_out(py, steps, 3, v))?;
        }
        ld.set_item("tau", mat_out(py, steps, l.dofs, l.tau))?;
        let k = l.mode_fields.len();
        for (j, name) in l.mode_fields.iter().enumerate() {
            let v: Vec<f64> = (0..steps).map(|i| l.mode[i * k + j]).collect();
            ld.set_item(*name, vec_out(py, &v))?;
        }
        let path = |p: Vec<f64>| mat_out(py, p.len() / 3, 3, p);
        ld.set_item("tool_path", path(l.tool_path))?;
        ld.set_item("reference_path", path(l.reference_path))?;
        d.set_item("log", ld)?;
    }
    Ok(d)
}

/// Helpers for the test suite: a study's own controllers over recorded inputs (the control ones are
/// src/testing.rs).
pub mod testing {
    use super::*;
    use crate::testing::{input, replay};

    /// The torques (steps, n) of `controller` (a name as ``simulate``'s), built for ``setup`` as a
    /// study builds it, stepped in Rust over the recorded inputs (head_time NaN: no sample).
    #[pyfunction]
    #[pyo3(signature = (setup, controller, times, q, qd, head_time=None, head_position=None, head_quaternion=None))]
    #[allow(clippy::too_many_arguments)]
    pub fn reference_torques<'py>(
        py: Python<'py>,
        setup: &Bound<'py, PyTaskSetup>,
        controller: &str,
        times: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        head_time: Option<&Bound<'py, PyAny>>,
        head_position: Option<&Bound<'py, PyAny>>,
        head_quaternion: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let setup = &setup.get().inner;
        let n = setup.robot.dof_count();
        let r = replay(times, q, qd, head_time, head_position, head_quaternion, n)?;
        let (kind, barrier) = parse_controller(controller)?;
        let mut c = super::build_builtin(kind, barrier, setup)?;
        let mut out = Vec::with_capacity(r.times.len() * n);
        for k in 0..r.times.len() {
            out.extend_from_slice(c.cycle(&input(&r, k)));
        }
        Ok(mat_out(py, r.times.len(), n, out))
    }

    pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
        m.add_function(wrap_pyfunction!(reference_torques, m)?)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTaskSetup>()?;
    m.add_class::<PyScenarioPlan>()?;
    m.add_function(wrap_pyfunction!(task_setup, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(crate::study::study, m)?)?;
    Ok(())
}
