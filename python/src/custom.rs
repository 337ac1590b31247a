//! A strategy written in Python, run by a study beside tact's own controllers: the Python object
//! behind tact-study's `StudyController::custom`, as a `tact_control::Controller`.
//!
//! A study's runs step their controllers on worker threads with the GIL released, so each cycle of a
//! Python strategy attaches to the interpreter (takes the GIL), calls the object's `step`, reads its
//! torques and (when it has one) its `telemetry()`, and detaches again. The Rust parts of the study
//! (MuJoCo, the built-in controllers) keep running in parallel; the Python calls of all workers take
//! turns on the GIL. Nothing here holds a Rust lock while it waits for the GIL, and the thread that
//! called `tact.study` has released the GIL for the whole study, so a worker always gets it. Each
//! worker keeps one Python thread state from its first call to its exit ([`KeptThreadState`]), so
//! that a cycle's attach only takes the GIL (0.6 µs per cycle for the whole wrapper, against 10 µs
//! when every attach made and deleted a thread state; `python/bench_step.py`).
//!
//! What the `Controller` contract asks (crates/tact-control/src/interface.rs: a step never fails and
//! never outputs a non-finite torque) is kept whatever the Python side does:
//! * a torque vector of the wrong length, or with a NaN or infinite entry, is not used: the cycle
//!   outputs the fallback torque, gravity compensation g(q) at the cycle's state within the effort
//!   limits (the arm held against gravity, no task or repulsion force: what a study's robot can do
//!   without a controller it trusts), counted as a fallback of the cycle (`InvalidInput` for the
//!   length, `NonFiniteOutput` for the numbers) in the run's `fallbacks`;
//! * an exception (in the object's construction, `step`, `telemetry` or `reset`), or a `step` that
//!   returns something that is not numbers, is a failure: the first one is kept in the study's
//!   [`Failures`], every Python strategy of the study stops calling Python and outputs the fallback
//!   torque until its run ends, no further run is built, and `tact.study` raises it, naming the
//!   controller, the task and the time, with the Python exception as its cause.
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyList, PyString, PyTuple};
use tact_control::{
    Controller, CycleInput, CycleOutcome, Instrumented, InstrumentedController, ModeValue,
    ProtectiveState, Telemetry, TrackingStatus,
};
use tact_qp::FallbackKind;
use tact_robot::{RobotData, RobotModel, rnea};
use tact_sim::run::TaskSetup;
use tact_study::{BoxedController, BuildError, StudyController};

use crate::arrays;
use crate::robot::Profile;
use crate::sim::PyTaskSetup;

/// A Python thread state kept for a worker thread that Python did not start (a study's), from its first
/// Python call to its exit: without one, every attach of such a thread makes a thread state and every
/// detach deletes it again (`PyGILState_Ensure` / `Release`), which costs about as much as a small
/// strategy's whole step. Kept, an attach only takes the GIL. The thread holds no GIL between its
/// calls (the state is saved, `PyEval_SaveThread`), so keeping it blocks nobody.
struct KeptThreadState {
    gil: ffi::PyGILState_STATE,
    saved: *mut ffi::PyThreadState,
}

impl Drop for KeptThreadState {
    /// At the thread's exit: takes the GIL back with the saved state and lets `PyGILState_Release`
    /// delete the state. A worker's thread-local destructors may run just after its scope has
    /// returned and the calling thread holds the GIL again: this then waits for the GIL as any Python
    /// thread does, and the interpreter hands it over at its switch interval, so it never waits on a
    /// GIL that nobody gives up. During the interpreter's shutdown pyo3's `PyEval_RestoreThread`
    /// parks the exiting thread instead of unwinding through Rust.
    fn drop(&mut self) {
        // SAFETY: runs on the thread that made the state (thread-local), which holds no GIL here
        // (every attach of it has been released) and whose state `saved` is.
        unsafe {
            ffi::PyEval_RestoreThread(self.saved);
            ffi::PyGILState_Release(self.gil);
        }
    }
}

thread_local! {
    static KEPT: RefCell<Option<KeptThreadState>> = const { RefCell::new(None) };
}

/// Keeps a thread state for this thread unless it has one (a Python thread, or an earlier call). To be
/// called only where the thread is not attached (no GIL held), before it attaches.
fn keep_thread_state() {
    let _ = KEPT.try_with(|kept| {
        let Ok(mut kept) = kept.try_borrow_mut() else {
            return;
        };
        if kept.is_some() {
            return;
        }
        // SAFETY: `PyGILState_GetThisThreadState` may be called without the GIL. A thread without a
        // state holds no GIL, so `PyGILState_Ensure` makes one and takes the GIL, which
        // `PyEval_SaveThread` gives up again at once, keeping the state for the next attach.
        unsafe {
            if !ffi::PyGILState_GetThisThreadState().is_null() {
                return;
            }
            let gil = ffi::PyGILState_Ensure();
            let saved = ffi::PyEval_SaveThread();
            *kept = Some(KeptThreadState { gil, saved });
        }
    });
}

/// The first failure of a study's Python strategies.
pub struct Failure {
    /// The controller's label in the study.
    label: String,
    /// Where it failed: "raised in step at t = ... s on the tray task", ...
    context: String,
    error: PyErr,
}

/// What the Python strategies of one study share: whether one has failed, and the first failure.
#[derive(Default)]
pub struct Failures {
    failed: AtomicBool,
    first: Mutex<Option<Failure>>,
}

impl Failures {
    /// Whether a Python strategy of the study has failed.
    pub fn failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    /// Keeps `error` unless an earlier failure is kept already.
    fn record(&self, label: &str, context: String, error: PyErr) {
        let mut first = self.first.lock().unwrap_or_else(|p| p.into_inner());
        if first.is_none() {
            *first = Some(Failure {
                label: label.to_string(),
                context,
                error,
            });
        }
        self.failed.store(true, Ordering::Relaxed);
    }

    /// The first failure as the exception `tact.study` raises: a RuntimeError naming the controller,
    /// with the Python exception as its `__cause__`.
    pub fn take(&self, py: Python<'_>) -> Option<PyErr> {
        let f = self
            .first
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()?;
        let err = PyRuntimeError::new_err(format!(
            "controller '{}' {}: {}",
            f.label, f.context, f.error
        ));
        err.set_cause(py, Some(f.error));
        Some(err)
    }
}

/// The label of a Python strategy: its `name` attribute when that is a string, else its `__name__`.
pub fn label_of(entry: &Bound<'_, PyAny>) -> PyResult<String> {
    let named = |attr: &str| -> Option<String> {
        entry
            .getattr(attr)
            .ok()
            .filter(|v| v.is_instance_of::<PyString>())
            .and_then(|v| v.extract().ok())
    };
    let label = named("name").or_else(|| named("__name__")).ok_or_else(|| {
        PyTypeError::new_err(format!(
            "the Python controller {} has no name: give it a `name` attribute (a string), or use a \
             class or function, whose __name__ names its runs",
            entry.repr().map_or_else(|_| "?".into(), |r| r.to_string())
        ))
    })?;
    if label.trim().is_empty() {
        return Err(PyValueError::new_err(
            "a Python controller's name is empty: it names the controller's runs",
        ));
    }
    if tact_sim::controllers::ControllerKind::parse(label.trim_end_matches("+barrier")).is_some() {
        return Err(PyValueError::new_err(format!(
            "the Python controller's name '{label}' is a built-in controller's: give it another \
             `name` so that its runs are told apart"
        )));
    }
    Ok(label)
}

/// `entry` (a class, or any callable that takes the run's `tact.TaskSetup` and returns an object
/// with `step(t, q, qd, head)`) as a controller of a study on a robot of `profile`.
pub fn study_controller(
    entry: &Bound<'_, PyAny>,
    profile: &Profile,
    failures: &Arc<Failures>,
) -> PyResult<StudyController> {
    if !entry.is_callable() {
        return Err(PyTypeError::new_err(format!(
            "a controller is a name (a string) or a Python class or factory called with the run's \
             tact.TaskSetup, got {}",
            entry.repr()?
        )));
    }
    let label = label_of(entry)?;
    let factory: Arc<Py<PyAny>> = Arc::new(entry.clone().unbind());
    let profile = profile.clone();
    let failures = Arc::clone(failures);
    let name = label.clone();
    Ok(StudyController::custom(
        label,
        move |setup: &TaskSetup| -> Result<BoxedController, BuildError> {
            if failures.failed() {
                return Err("not built: a Python controller of the study failed".into());
            }
            keep_thread_state();
            Python::attach(|py| {
                PyStrategy::build(py, &factory, &name, setup, &profile, &failures)
                    .map(|s| Box::new(s) as BoxedController)
                    .map_err(|e| {
                        let message = e.to_string();
                        failures.record(
                            &name,
                            format!("raised when built for the {} task", setup.task.name()),
                            e,
                        );
                        BuildError::from(message)
                    })
            })
        },
    ))
}

/// One run's Python strategy as a `tact_control::Controller`.
pub struct PyStrategy {
    label: String,
    task: &'static str,
    step: Py<PyAny>,
    telemetry_fn: Option<Py<PyAny>>,
    reset_fn: Option<Py<PyAny>>,
    /// The object itself, kept alive with its bound methods.
    _object: Py<PyAny>,
    robot: Arc<RobotModel>,
    data: RobotData,
    /// The last cycle's output, `dof` numbers.
    torques: Vec<f64>,
    /// The Python step's torques, read here before they are checked.
    proposed: Vec<f64>,
    telemetry: Telemetry,
    /// The fallbacks of this wrapper since the last reset; the run reads their sum with
    /// `strategy_fallbacks`, the count the strategy's telemetry last reported (a wrapped mode (b)'s).
    own_fallbacks: u64,
    strategy_fallbacks: u64,
    failures: Arc<Failures>,
}

/// What one call of the Python `step` gave.
enum Proposal {
    /// `dof` finite torques, in `proposed`.
    Valid,
    /// Numbers, but not usable: the cycle's fallback.
    Invalid(FallbackKind),
}

/// A method of `object`, if it has a callable one of that name.
fn method(object: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<Py<PyAny>>> {
    if !object.hasattr(name)? {
        return Ok(None);
    }
    let m = object.getattr(name)?;
    Ok(m.is_callable().then(|| m.unbind()))
}

impl PyStrategy {
    /// Calls `factory(setup)` and checks that the object it returns has a `step`.
    pub fn build(
        py: Python<'_>,
        factory: &Py<PyAny>,
        label: &str,
        setup: &TaskSetup,
        profile: &Profile,
        failures: &Arc<Failures>,
    ) -> PyResult<Self> {
        let setup_object = Py::new(
            py,
            PyTaskSetup {
                inner: setup.clone(),
                profile: profile.clone(),
            },
        )?;
        let object = factory.bind(py).call1((setup_object,))?;
        let step = method(&object, "step")?.ok_or_else(|| {
            PyTypeError::new_err(format!(
                "{} has no method step(t, q, qd, head)",
                object
                    .repr()
                    .map_or_else(|_| "it".into(), |r| r.to_string())
            ))
        })?;
        let n = setup.robot.dof_count();
        Ok(Self {
            label: label.to_string(),
            task: setup.task.name(),
            step,
            telemetry_fn: method(&object, "telemetry")?,
            reset_fn: method(&object, "reset")?,
            _object: object.unbind(),
            robot: Arc::clone(&setup.robot),
            data: RobotData::new(&setup.robot),
            torques: vec![0.0; n],
            proposed: vec![0.0; n],
            telemetry: Telemetry::default(),
            own_fallbacks: 0,
            strategy_fallbacks: 0,
            failures: Arc::clone(failures),
        })
    }

    /// The Python side of one cycle: `step`, then `telemetry()`.
    fn call(&mut self, py: Python<'_>, input: &CycleInput<'_>) -> PyResult<Proposal> {
        let head = match &input.head {
            None => py.None().into_bound(py),
            Some(h) => {
                let q = h.orientation;
                PyTuple::new(
                    py,
                    [
                        PyFloat::new(py, h.time).into_any(),
                        PyArray1::from_slice(py, h.position.as_slice()).into_any(),
                        PyArray1::from_slice(py, &[q.w, q.i, q.j, q.k]).into_any(),
                    ],
                )?
                .into_any()
            }
        };
        let args = (
            input.time,
            PyArray1::from_slice(py, input.q),
            PyArray1::from_slice(py, input.qd),
            head,
        );
        let out = self.step.bind(py).call1(args)?;
        let proposal = read_torques(&out, &mut self.proposed)?;
        if let Some(f) = &self.telemetry_fn {
            let t = f.bind(py).call0()?;
            let d = t.cast::<PyDict>().map_err(|_| {
                PyTypeError::new_err(
                    "telemetry() must return a dict (as tact.Controller.telemetry does)",
                )
            })?;
            read_telemetry(d, &mut self.telemetry)?;
            if let Some(v) = count(d, "fallbacks")? {
                self.strategy_fallbacks = v;
            }
        }
        Ok(proposal)
    }

    /// The fallback torque: g(q) at the cycle's state within the effort limits, or (when the state
    /// itself is unusable) the last torque held.
    fn fall_back(&mut self, input: &CycleInput<'_>, kind: FallbackKind) {
        let n = self.robot.dof_count();
        if input.q.len() == n && input.q.iter().all(|v| v.is_finite()) {
            let g = rnea::gravity_torques(&self.robot, &mut self.data, input.q);
            for ((out, g), limit) in self
                .torques
                .iter_mut()
                .zip(g.iter())
                .zip(self.robot.limits())
            {
                *out = g.clamp(-limit.effort, limit.effort);
            }
        }
        self.own_fallbacks += 1;
        self.telemetry.outcome = CycleOutcome::Fallback(kind);
    }
}

impl InstrumentedController for PyStrategy {
    fn cycle(&mut self, input: &CycleInput<'_>) -> &[f64] {
        let proposal = if self.failures.failed() {
            None
        } else {
            keep_thread_state();
            match Python::attach(|py| self.call(py, input)) {
                Ok(p) => Some(p),
                Err(e) => {
                    let context = format!(
                        "raised in step at t = {} s on the {} task",
                        input.time, self.task
                    );
                    self.failures.record(&self.label, context, e);
                    None
                }
            }
        };
        match proposal {
            Some(Proposal::Valid) => {
                self.torques.copy_from_slice(&self.proposed);
                self.telemetry.outcome = CycleOutcome::Solved;
            }
            Some(Proposal::Invalid(kind)) => self.fall_back(input, kind),
            None => self.fall_back(input, FallbackKind::InvalidInput),
        }
        self.telemetry.time = input.time;
        self.telemetry.fallbacks = self.strategy_fallbacks + self.own_fallbacks;
        &self.torques
    }
}

impl Instrumented for PyStrategy {
    fn mode(&self) -> &'static str {
        "python"
    }

    fn torques(&self) -> &[f64] {
        &self.torques
    }

    fn telemetry(&self) -> &Telemetry {
        &self.telemetry
    }

    fn visit_mode_fields(&self, _: &mut dyn FnMut(&'static str, ModeValue)) {}
}

impl Controller for PyStrategy {
    fn step(&mut self, input: &CycleInput<'_>, torques: &mut [f64]) {
        tact_control::interface::copy_torques(self.cycle(input), torques);
    }

    fn instrumented(&self) -> Option<&dyn Instrumented> {
        Some(self)
    }

    fn reset(&mut self) {
        self.torques.iter_mut().for_each(|t| *t = 0.0);
        self.telemetry = Telemetry::default();
        self.own_fallbacks = 0;
        self.strategy_fallbacks = 0;
        if self.failures.failed() {
            return;
        }
        keep_thread_state();
        if let Some(f) = &self.reset_fn
            && let Err(e) = Python::attach(|py| f.bind(py).call0().map(drop))
        {
            let context = format!("raised in reset on the {} task", self.task);
            self.failures.record(&self.label, context, e);
        }
    }
}

/// Reads the torques `out` of a Python step into `into` (`dof` long). A float64 array, a list or a
/// tuple of numbers, or anything `numpy.asarray` makes a 1-D array of, is numbers; another length or
/// a non-finite entry is an [`Proposal::Invalid`] one; what is not numbers is an error.
fn read_torques(out: &Bound<'_, PyAny>, into: &mut [f64]) -> PyResult<Proposal> {
    let n = into.len();
    let not_numbers = || {
        PyTypeError::new_err(format!(
            "step returned {}, expected {n} joint torques (a float64 array, a list or a tuple)",
            out.get_type()
                .name()
                .map_or_else(|_| "?".into(), |s| s.to_string())
        ))
    };
    if out.is_none() || out.is_instance_of::<PyString>() {
        return Err(not_numbers());
    }
    if out.is_instance_of::<PyList>() || out.is_instance_of::<PyTuple>() {
        if out.len()? != n {
            return Ok(Proposal::Invalid(FallbackKind::InvalidInput));
        }
        for (i, o) in into.iter_mut().enumerate() {
            let item = out.get_item(i)?;
            *o = match item.cast::<PyFloat>() {
                Ok(f) => f.value(),
                Err(_) => item.extract::<f64>().map_err(|_| not_numbers())?,
            };
        }
    } else {
        let a = arrays::as_array(out, "step's torques").map_err(|_| not_numbers())?;
        if a.ndim() != 1 || a.len() != n {
            return Ok(Proposal::Invalid(FallbackKind::InvalidInput));
        }
        // SAFETY: the view lives only for this copy, with the GIL held.
        let view = unsafe { a.as_array() };
        for (o, v) in into.iter_mut().zip(view.iter()) {
            *o = *v;
        }
    }
    Ok(if into.iter().all(|v| v.is_finite()) {
        Proposal::Valid
    } else {
        Proposal::Invalid(FallbackKind::NonFiniteOutput)
    })
}

/// A number of the telemetry dict, if the key is there.
fn number(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<f64>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => v
            .extract::<f64>()
            .map(Some)
            .map_err(|_| PyTypeError::new_err(format!("telemetry()['{key}'] must be a number"))),
    }
}

fn count(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<u64>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) => v.extract::<u64>().map(Some).map_err(|_| {
            PyTypeError::new_err(format!(
                "telemetry()['{key}'] must be a non-negative integer"
            ))
        }),
    }
}

/// Three numbers (NaN allowed: a closest point while no head is known), if the key is there.
fn point(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<[f64; 3]>> {
    let Some(v) = d.get_item(key)? else {
        return Ok(None);
    };
    let bad = || PyTypeError::new_err(format!("telemetry()['{key}'] must be 3 numbers"));
    let a = arrays::as_array(&v, key).map_err(|_| bad())?;
    if a.ndim() != 1 || a.len() != 3 {
        return Err(bad());
    }
    // SAFETY: a copy of three numbers with the GIL held.
    let view = unsafe { a.as_array() };
    Ok(Some([view[0], view[1], view[2]]))
}

fn name_of<T: Copy>(
    d: &Bound<'_, PyDict>,
    key: &str,
    options: &[(&str, T)],
) -> PyResult<Option<T>> {
    let Some(v) = d.get_item(key)? else {
        return Ok(None);
    };
    let s: String = v
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("telemetry()['{key}'] must be a string")))?;
    options
        .iter()
        .find(|(n, _)| *n == s)
        .map(|(_, t)| Some(*t))
        .ok_or_else(|| {
            PyValueError::new_err(format!(
                "telemetry()['{key}'] = '{s}': expected one of {}",
                options
                    .iter()
                    .map(|(n, _)| format!("'{n}'"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })
}

/// The keys of a strategy's telemetry dict that a run reads, as `tact.Controller.telemetry()` names
/// them; a missing key keeps its last value (its default before the first cycle).
/// (`fallbacks` is read apart: the wrapper adds its own.)
fn read_telemetry(d: &Bound<'_, PyDict>, into: &mut Telemetry) -> PyResult<()> {
    if let Some(v) = number(d, "phase_time")? {
        into.phase_time = v;
    }
    if let Some(v) = number(d, "risk")? {
        into.risk = v;
    }
    if let Some(v) = number(d, "phase_rate")? {
        into.phase_rate = v;
    }
    if let Some(v) = number(d, "distance")? {
        into.distance = v;
    }
    if let Some(v) = point(d, "closest_point")? {
        into.closest_point = v;
    }
    if let Some(v) = point(d, "repulsion")? {
        into.repulsion = v;
    }
    if let Some(v) = point(d, "tool_position")? {
        into.tool_position = v;
    }
    if let Some(v) = count(d, "saturated_joints")? {
        into.saturated_joints = v as usize;
    }
    if let Some(v) = count(d, "input_faults")? {
        into.input_faults = v;
    }
    if let Some(v) = count(d, "protective_reactions")? {
        into.protective_reactions = v;
    }
    if let Some(v) = name_of(
        d,
        "tracking",
        &[
            ("never-seen", TrackingStatus::NeverSeen),
            ("tracking", TrackingStatus::Tracking),
            ("holding", TrackingStatus::Holding),
            ("stale", TrackingStatus::Stale),
        ],
    )? {
        into.tracking = v;
    }
    if let Some(v) = name_of(
        d,
        "protective",
        &[
            ("monitoring", ProtectiveState::Monitoring),
            ("retreat", ProtectiveState::Retreat),
            ("hold", ProtectiveState::Hold),
            ("stop", ProtectiveState::Stop),
        ],
    )? {
        into.protective = v;
    }
    Ok(())
}

/// `strategy` (a Python controller as ``tact.study`` takes it) built for ``setup`` and stepped by the
/// study's wrapper over recorded inputs on a thread of its own, the GIL released by the caller as a
/// study releases it: the torques (steps, n) the run would apply, each cycle's time in the wrapper
/// [ns] (the Python call, its arguments, the torques' and telemetry's reading), the fallback count
/// and each cycle's outcome ("solved" or "fallback"). A failure raises as ``tact.study`` raises it.
/// ``head_time`` (NaN: no sample), ``head_position`` and ``head_quaternion`` give the head samples,
/// as ``bench_cycle`` takes them.
#[pyfunction]
#[pyo3(signature = (setup, strategy, times, q, qd, head_time=None, head_position=None, head_quaternion=None))]
#[allow(clippy::too_many_arguments)]
pub fn step_strategy<'py>(
    py: Python<'py>,
    setup: &Bound<'py, PyTaskSetup>,
    strategy: &Bound<'py, PyAny>,
    times: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    head_time: Option<&Bound<'py, PyAny>>,
    head_position: Option<&Bound<'py, PyAny>>,
    head_quaternion: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = setup.get();
    let n = s.inner.robot.dof_count();
    let times = arrays::vector(times, "times")?;
    let (_, _, q) = arrays::matrix(q, "q", Some(n))?;
    let (_, _, qd) = arrays::matrix(qd, "qd", Some(n))?;
    if q.len() != times.len() * n || qd.len() != times.len() * n {
        return Err(PyValueError::new_err(
            "times, q and qd must have as many rows",
        ));
    }
    let mut heads = vec![None; times.len()];
    if let (Some(ht), Some(hp), Some(hq)) = (head_time, head_position, head_quaternion) {
        let ht: Vec<f64> = {
            let a = arrays::as_array(ht, "head_time")?;
            // SAFETY: a copy with the GIL held.
            unsafe { a.as_array() }.iter().copied().collect()
        };
        let (_, _, hp) = arrays::matrix(hp, "head_position", Some(3))?;
        let (_, _, hq) = arrays::matrix(hq, "head_quaternion", Some(4))?;
        if ht.len() != times.len() || hp.len() != 3 * ht.len() || hq.len() != 4 * ht.len() {
            return Err(PyValueError::new_err(
                "the head arrays must have a row per step",
            ));
        }
        for (k, h) in heads.iter_mut().enumerate() {
            if ht[k].is_finite() {
                let p = [hp[3 * k], hp[3 * k + 1], hp[3 * k + 2]];
                let qq = [hq[4 * k], hq[4 * k + 1], hq[4 * k + 2], hq[4 * k + 3]];
                *h = Some(crate::control::head_sample(ht[k], p, qq)?);
            }
        }
    }
    let failures = Arc::new(Failures::default());
    let label = label_of(strategy)?;
    let factory = strategy.clone().unbind();
    let mut controller = PyStrategy::build(py, &factory, &label, &s.inner, &s.profile, &failures)?;
    let (torques, ns, outcomes) = py.detach(|| {
        std::thread::scope(|scope| {
            scope
                .spawn(|| {
                    controller.reset();
                    let mut torques = Vec::with_capacity(q.len());
                    let mut ns = Vec::with_capacity(times.len());
                    let mut outcomes = Vec::with_capacity(times.len());
                    for (k, &t) in times.iter().enumerate() {
                        let input = CycleInput {
                            time: t,
                            q: &q[k * n..(k + 1) * n],
                            qd: &qd[k * n..(k + 1) * n],
                            head: heads[k],
                        };
                        let started = std::time::Instant::now();
                        controller.cycle(&input);
                        ns.push(started.elapsed().as_nanos() as f64);
                        torques.extend_from_slice(controller.torques());
                        outcomes.push(controller.telemetry().outcome.is_fallback());
                    }
                    (torques, ns, outcomes)
                })
                .join()
                .unwrap_or_default()
        })
    });
    if let Some(e) = failures.take(py) {
        return Err(e);
    }
    let d = PyDict::new(py);
    let steps = ns.len();
    d.set_item("torques", arrays::mat_out(py, steps, n, torques))?;
    d.set_item("ns", arrays::vec_out(py, &ns))?;
    d.set_item("fallbacks", controller.telemetry().fallbacks)?;
    d.set_item(
        "outcomes",
        outcomes
            .iter()
            .map(|f| if *f { "fallback" } else { "solved" })
            .collect::<Vec<_>>(),
    )?;
    Ok(d)
}

pub fn register_testing(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(step_strategy, m)?)
}
