//! ``tact.study`` and what the sharded and clustered studies share with it (src/cluster.rs): the
//! controllers of a study's list, its seeds and shard, and running it with the GIL released.
use std::path::PathBuf;
use std::sync::Arc;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyList;
use serde_json::Value;
use tact_sim::controllers::ControllerKind;
use tact_sim::mocap::MocapSettings;
use tact_study::{
    NamedScenario, RunRecord, ScenarioOverrides, Shard, Silent, Study, StudyController, StudySpec,
};

use crate::custom::{self, Failures};
use crate::errors;
use crate::robot::Profile;
use crate::sim::{builtin, check_latency, check_rate, json_to_py, parse_controller, robot_spec};
use crate::skill::parse_task;

fn seeds(obj: &Bound<'_, PyAny>) -> PyResult<Vec<u64>> {
    if let Ok(n) = obj.extract::<u64>() {
        if !(1..=1000).contains(&n) {
            return Err(PyValueError::new_err(format!(
                "seeds = {n}: a number of seeds is in [1, 1000] (or give the list of seeds)"
            )));
        }
        return Ok((1..=n).collect());
    }
    let list: Vec<u64> = obj.extract().map_err(|_| {
        PyTypeError::new_err("seeds must be a number of seeds N (1..N) or a list of seeds")
    })?;
    if list.is_empty() {
        return Err(PyValueError::new_err("seeds is empty"));
    }
    Ok(list)
}

pub fn shard(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Shard>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    let text = if let Ok(s) = obj.extract::<String>() {
        s
    } else if let Ok((i, n)) = obj.extract::<(usize, usize)>() {
        format!("{i}/{n}")
    } else {
        return Err(PyTypeError::new_err(
            "shard must be 'i/n' or a tuple (i, n)",
        ));
    };
    Shard::parse(&text).map(Some).map_err(PyValueError::new_err)
}

/// A controller of ``tact.study``'s list: a built-in by name, or a Python strategy.
enum Entry {
    Builtin(ControllerKind, bool),
    Python(Box<StudyController>),
}

/// A study, exactly as ``tact study``: the cross product of ``tasks`` (default both), ``controllers``,
/// ``scenarios`` (``tact.SCENARIOS``, each with its preset values, or scenario files ``PATH.toml``
/// labelled by their stems) and ``seeds`` (N: seeds 1..N; or a list), run in parallel on ``jobs``
/// threads (default the number of cores), each undisturbed reference once per task, controller and
/// seed. ``barrier`` turns the barrier on for every mode (b) controller; ``push_force`` replaces the
/// push scenarios' force; ``randomize`` (N) runs N variations of every scenario per task and seed
/// drawn from the seed, the same for every controller (``walk-through`` and ``intrude`` only, as
/// ``tact study --randomize``); ``shard`` ("i/n" or (i, n)) runs only the jobs i, i + n, ... of the job
/// order, as ``tact study --shard i/n`` (``tact.merge`` merges the shards' folders; ``tact.cluster``
/// runs them on an executor). ``robot``: as ``task_setup``'s. Returns the runs as a list of dicts (the
/// rows of ``runs.json``), in job order; ``out``: also write the study's folder (study.json, runs.csv,
/// runs.json, variations/ for a randomised study and, for a whole study, the summary and plots).
///
/// A controller is a name as ``simulate``'s ("+barrier" variants included), or a strategy of one's
/// own in Python: a class, or any callable, that the study calls with each run's ``tact.TaskSetup``
/// (the task learned for the seed, on the study's robot, at the study's rate) for a fresh object per
/// run, with ``step(t, q, qd, head) -> torques`` and, optionally, ``reset()`` and ``telemetry()``.
/// ``step`` gets what ``tact.Controller.step`` gets (``head`` None or (stamp, position (3,),
/// quaternion w, x, y, z (4,))) and returns ``dof`` torques [N·m]; ``telemetry()`` returns a dict
/// with the keys of ``tact.Controller.telemetry()`` (``phase_time``, ``risk``, ``phase_rate``,
/// ``distance``, ``closest_point``, ``saturated_joints``, ``fallbacks``, ``tracking``, ...): the run
/// takes the completion, the risk integral and the phase rate from it, so a strategy without it
/// never completes (it runs 4 × the nominal duration) and has r = 0. Its runs carry its ``name``
/// attribute, or its ``__name__``, in the records, the tables and the plots, beside the built-ins'.
/// A strategy that wraps a built-in is that built-in, run for run:
///
///     class Mine:
///         name = "mine"
///         def __init__(self, setup):
///             self.inner = tact.Superposition(setup.robot, setup.skill,
///                                             tool_point=setup.tool_point,
///                                             control_period=setup.timestep)
///         def step(self, t, q, qd, head):
///             return self.inner.step(t, q, qd, head)
///         def telemetry(self):
///             return self.inner.telemetry()
///
/// The workers run a Python strategy's ``step`` under the GIL, one at a time across threads, while
/// the Rust part of every run (MuJoCo, the built-in controllers) stays parallel; the calling thread
/// releases the GIL for the study. Another Python thread that computes without blocking meanwhile
/// keeps the GIL for the interpreter's switch interval (``sys.getswitchinterval()``, 5 ms) whenever
/// a worker asks for it, and every cycle of the strategy waits that long. Torques of the wrong length or with NaN or ±inf are not applied:
/// the cycle outputs gravity compensation g(q) within the effort limits (the arm held against
/// gravity, no task force), counted in the run's ``fallbacks``. An exception in the class, ``step``,
/// ``telemetry`` or ``reset`` (or a ``step`` that returns no numbers) ends the study: no further run
/// starts, the runs under way finish on the fallback torque, and ``study`` raises RuntimeError naming
/// the controller, the task and the time, with the exception as its ``__cause__``.
#[pyfunction]
#[pyo3(signature = (*, controllers, scenarios, tasks=None, seeds=None, barrier=false, push_force=None,
                    latency=None, rate=1000.0, randomize=None, jobs=None, shard=None, out=None,
                    robot=None))]
#[allow(clippy::too_many_arguments)]
pub fn study<'py>(
    py: Python<'py>,
    controllers: &Bound<'py, PyAny>,
    scenarios: Vec<String>,
    tasks: Option<Vec<String>>,
    seeds: Option<&Bound<'py, PyAny>>,
    barrier: bool,
    push_force: Option<f64>,
    latency: Option<f64>,
    rate: f64,
    randomize: Option<usize>,
    jobs: Option<usize>,
    shard: Option<&Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    robot: Option<PathBuf>,
) -> PyResult<Bound<'py, PyList>> {
    let tasks = match tasks {
        Some(t) => t
            .iter()
            .map(|n| parse_task(n))
            .collect::<PyResult<Vec<_>>>()?,
        None => vec![tact_skill::Task::Tray, tact_skill::Task::Ironing],
    };
    let (robot, profile) = robot_spec(robot)?;
    let failures = Arc::new(Failures::default());
    let study_controllers = study_controllers(controllers, &profile, &failures, barrier)?;
    if scenarios.is_empty() || tasks.is_empty() {
        return Err(PyValueError::new_err(
            "a study needs at least one task, one controller and one scenario",
        ));
    }
    if let Some(f) = push_force
        && !(0.0..=200.0).contains(&f)
    {
        return Err(PyValueError::new_err(format!(
            "push_force = {f} N is outside [0, 200]"
        )));
    }
    let latency = latency.unwrap_or(MocapSettings::default().latency);
    check_latency(latency)?;
    check_rate(rate)?;
    check_randomize(randomize)?;
    let threads = threads(jobs)?;
    let seed_list = match seeds {
        Some(s) if !s.is_none() => self::seeds(s)?,
        _ => vec![1],
    };
    let shard = self::shard(shard)?;
    let named = scenarios
        .iter()
        .map(|n| NamedScenario::resolve(n, &ScenarioOverrides::default()))
        .collect::<Result<Vec<_>, _>>()
        .map_err(errors::study)?;
    let labels: Vec<&str> = study_controllers.iter().map(|c| c.label()).collect();
    let made_by = format!("tact.study(controllers={labels:?}, scenarios={scenarios:?}, ...)");
    let spec = StudySpec {
        tasks,
        seeds: seed_list,
        rate,
        latency,
        push_force,
        randomize,
        ..StudySpec::new(robot, study_controllers, named)
    };
    let records = run_study(
        py,
        || Study::new(spec),
        shard,
        threads,
        out.as_deref(),
        &made_by,
        &failures,
    )?;
    records_to_py(py, &records)
}

/// `randomize` (a number of variations, as `tact study --randomize`) checked.
pub fn check_randomize(randomize: Option<usize>) -> PyResult<()> {
    match randomize {
        Some(n) if !(1..=100_000).contains(&n) => Err(PyValueError::new_err(format!(
            "randomize = {n}: the number of variations per scenario, task and seed is in [1, 100000]"
        ))),
        _ => Ok(()),
    }
}

/// The worker threads of `jobs` (default: the number of cores).
pub fn threads(jobs: Option<usize>) -> PyResult<usize> {
    match jobs {
        Some(0) => Err(PyValueError::new_err("jobs must be at least 1")),
        Some(j) => Ok(j),
        None => Ok(tact_study::parallel::default_threads()),
    }
}

/// Records as the Python list of dicts (the rows of `runs.json`).
pub fn records_to_py<'py>(py: Python<'py>, records: &[RunRecord]) -> PyResult<Bound<'py, PyList>> {
    let items = records
        .iter()
        .map(|r| json_to_py(py, &serde_json::to_value(r).unwrap_or(Value::Null)))
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

/// Runs the study that `make` lays out (its jobs of `shard`) on `threads` workers with the GIL
/// released, as `tact study` runs it, and writes its folder into `out` (with the summary and plots for
/// a whole study). A Python strategy's failure is the error (and nothing is written: runs that ended
/// on the fallback torque are not the strategy's).
pub fn run_study(
    py: Python<'_>,
    make: impl FnOnce() -> tact_study::Result<Study> + Send,
    shard: Option<Shard>,
    threads: usize,
    out: Option<&std::path::Path>,
    made_by: &str,
    failures: &Failures,
) -> PyResult<Vec<RunRecord>> {
    let records = py.detach(|| -> tact_study::Result<Vec<RunRecord>> {
        let study = make()?;
        let records = study.run(shard, threads, &Silent)?;
        if failures.failed() {
            return Ok(Vec::new());
        }
        if let Some(dir) = out {
            let whole = shard.is_none_or(|s| s.count == 1);
            tact_study::folder::write_study(dir, &records, &study.info(shard), whole, made_by)?;
        }
        Ok(records)
    });
    // A Python strategy's failure is the study's error, whether or not a later run was refused for it
    // (the last run may be the one that failed).
    if let Some(e) = failures.take(py) {
        return Err(e);
    }
    records.map_err(errors::study)
}

/// The controllers of a study's list: built-ins by name (`barrier`: the barrier on for every mode (b)
/// one), Python strategies by their class or factory.
pub fn study_controllers(
    controllers: &Bound<'_, PyAny>,
    profile: &Profile,
    failures: &Arc<Failures>,
    barrier: bool,
) -> PyResult<Vec<StudyController>> {
    if controllers.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(
            "controllers must be a list of names and Python controllers, e.g. ['superposition']",
        ));
    }
    let entries = controllers
        .try_iter()
        .map_err(|_| PyTypeError::new_err("controllers must be a list"))?
        .map(|item| {
            let item = item?;
            if let Ok(name) = item.extract::<String>() {
                let (kind, own) = parse_controller(&name)?;
                Ok(Entry::Builtin(kind, own))
            } else {
                custom::study_controller(&item, profile, failures)
                    .map(|c| Entry::Python(Box::new(c)))
            }
        })
        .collect::<PyResult<Vec<_>>>()?;
    if entries.is_empty() {
        return Err(PyValueError::new_err(
            "a study needs at least one task, one controller and one scenario",
        ));
    }
    if barrier
        && entries
            .iter()
            .all(|e| !matches!(e, Entry::Builtin(k, _) if k.is_qp()))
    {
        return Err(PyValueError::new_err(
            "barrier applies to the mode (b) controllers only: qp-strict, qp-weighted",
        ));
    }
    Ok(entries
        .into_iter()
        .map(|e| match e {
            Entry::Builtin(kind, own) => builtin(kind, own || barrier),
            Entry::Python(c) => *c,
        })
        .collect())
}
