//! Demonstrations, learning and the learned skill (tact-skill), as `tact learn`, `tact reproduce` and
//! `tact demos` do them.
use std::path::PathBuf;
use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use tact_skill::{
    Blend, CovarianceNormalisation, Demonstration, LearnParams, RegScale, ReproduceOptions,
    SkillModel, Task, Trajectory, demos_io, synthetic,
};

use crate::arrays::{self, mat_out, tensor_out, vec_out};
use crate::errors;

/// One demonstration: T samples of the tool position x ∈ R^D (D = 2 or 3) at the sample period
/// ``dt``, optionally with recorded velocities, accelerations and orientations (unit quaternions
/// w, x, y, z). Without recorded ones, velocities and accelerations are numpy's ``gradient`` of the
/// positions.
#[pyclass(name = "Demonstration", module = "tact", frozen)]
#[derive(Clone)]
pub struct PyDemonstration {
    pub inner: Demonstration,
}

fn rows(series: &[f64], dim: usize) -> usize {
    series.len() / dim.max(1)
}

#[pymethods]
impl PyDemonstration {
    /// A demonstration from a (T, D) array of positions at period ``dt`` [s].
    #[new]
    #[pyo3(signature = (position, dt, label="", velocity=None, acceleration=None, orientation=None))]
    fn py_new(
        position: &Bound<'_, PyAny>,
        dt: f64,
        label: &str,
        velocity: Option<&Bound<'_, PyAny>>,
        acceleration: Option<&Bound<'_, PyAny>>,
        orientation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (t, dim, pos) = arrays::matrix(position, "position", None)?;
        let mut d = Demonstration::new(label, dim, dt, pos).map_err(errors::skill)?;
        if let Some(v) = velocity {
            let (tv, _, v) = arrays::matrix(v, "velocity", Some(dim))?;
            check_rows("velocity", tv, t)?;
            d = d.with_velocity(v).map_err(errors::skill)?;
        }
        if let Some(a) = acceleration {
            let (ta, _, a) = arrays::matrix(a, "acceleration", Some(dim))?;
            check_rows("acceleration", ta, t)?;
            d = d.with_acceleration(a).map_err(errors::skill)?;
        }
        if let Some(o) = orientation {
            let (to, _, o) = arrays::matrix(o, "orientation", Some(4))?;
            check_rows("orientation", to, t)?;
            let quats = o.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
            d = d.with_orientation(quats).map_err(errors::skill)?;
        }
        Ok(Self { inner: d })
    }

    /// The demonstration's label (the ``demo`` column of a CSV file).
    #[getter]
    fn label(&self) -> String {
        self.inner.label.clone()
    }

    /// The sample period [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    /// D, the dimension of x.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// T, the number of samples.
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples()
    }

    /// The positions, (T, D) [m].
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        series(py, self.inner.position(), self.inner.dim())
    }

    /// The velocities, (T, D): the recorded ones, else the gradient of the positions.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        series(py, &self.inner.velocity(), self.inner.dim())
    }

    /// The accelerations, (T, D): the recorded ones, else the gradient of the velocities.
    #[getter]
    fn acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        series(py, &self.inner.acceleration(), self.inner.dim())
    }

    /// The recorded orientations (T, 4), unit quaternions w, x, y, z, or None.
    #[getter]
    fn orientation<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.inner.orientation().map(|o| quaternions(py, o))
    }

    fn __repr__(&self) -> String {
        format!(
            "tact.Demonstration('{}', samples={}, dim={}, dt={})",
            self.inner.label,
            self.inner.samples(),
            self.inner.dim(),
            self.inner.dt()
        )
    }
}

fn check_rows(name: &str, got: usize, expected: usize) -> PyResult<()> {
    if got != expected {
        return Err(PyValueError::new_err(format!(
            "{name} has {got} rows, the positions have {expected}"
        )));
    }
    Ok(())
}

fn series<'py>(py: Python<'py>, s: &[f64], dim: usize) -> Bound<'py, PyArray2<f64>> {
    mat_out(py, rows(s, dim), dim, s.to_vec())
}

fn quaternions<'py>(py: Python<'py>, q: &[[f64; 4]]) -> Bound<'py, PyArray2<f64>> {
    mat_out(py, q.len(), 4, q.iter().flatten().copied().collect())
}

fn paths(obj: &Bound<'_, PyAny>) -> Option<Vec<PathBuf>> {
    if let Ok(p) = obj.extract::<PathBuf>() {
        return Some(vec![p]);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter().ok()?.collect::<PyResult<_>>().ok()?;
        if items.is_empty() {
            return None;
        }
        return items.iter().map(|i| i.extract::<PathBuf>().ok()).collect();
    }
    None
}

/// Reads demonstrations from one CSV file or several (``demo,t,x,y[,z]``, optional ``vx,..``,
/// ``ax,..``, ``qw,qx,qy,qz``), as ``tact learn --demos`` does; several files must share D.
#[pyfunction]
pub fn read_demos(path: &Bound<'_, PyAny>) -> PyResult<Vec<PyDemonstration>> {
    let files = paths(path).ok_or_else(|| {
        PyTypeError::new_err("read_demos takes a path or a list of paths (str or os.PathLike)")
    })?;
    let demos = demos_io::read_demos_files(&files).map_err(errors::skill)?;
    Ok(demos
        .into_iter()
        .map(|inner| PyDemonstration { inner })
        .collect())
}

/// Writes demonstrations as CSV (the format ``read_demos`` and ``tact learn`` read).
#[pyfunction]
pub fn write_demos(path: PathBuf, demos: Vec<PyRef<'_, PyDemonstration>>) -> PyResult<()> {
    let demos: Vec<Demonstration> = demos.iter().map(|d| d.inner.clone()).collect();
    demos_io::write_demos(&path, &demos).map_err(errors::skill)
}

pub fn parse_task(task: &str) -> PyResult<Task> {
    Task::parse(task).ok_or_else(|| {
        PyValueError::new_err(format!(
            "unknown task '{task}'; the tasks are: tray, ironing"
        ))
    })
}

/// ``count`` synthetic demonstrations of ``task`` ("tray" or "ironing") from ``seed``, as
/// ``tact demos`` writes them (3-D positions and orientations at 100 Hz).
#[pyfunction]
#[pyo3(signature = (task, count=7, seed=1))]
pub fn synthetic_demos(task: &str, count: usize, seed: u64) -> PyResult<Vec<PyDemonstration>> {
    if count == 0 {
        return Err(PyValueError::new_err("count must be at least 1"));
    }
    let demos = synthetic::generate(parse_task(task)?, count, seed).map_err(errors::skill)?;
    Ok(demos
        .into_iter()
        .map(|inner| PyDemonstration { inner })
        .collect())
}

/// The demonstrations of `learn`'s first argument.
fn demonstrations(
    py: Python<'_>,
    demos: &Bound<'_, PyAny>,
    dt: Option<f64>,
) -> PyResult<Vec<Demonstration>> {
    if let Some(files) = paths(demos) {
        return py
            .detach(|| demos_io::read_demos_files(&files))
            .map_err(errors::skill);
    }
    let items: Vec<Bound<'_, PyAny>> = demos
        .try_iter()
        .map_err(|_| {
            PyTypeError::new_err(
                "demos must be a CSV path, a list of paths, a list of tact.Demonstration or a list of \
                 (T, D) arrays",
            )
        })?
        .collect::<PyResult<_>>()?;
    let mut out = Vec::with_capacity(items.len());
    for (k, item) in items.iter().enumerate() {
        if let Ok(d) = item.cast::<PyDemonstration>() {
            out.push(d.get().inner.clone());
            continue;
        }
        let Some(dt) = dt else {
            return Err(PyValueError::new_err(
                "demos given as arrays need their sample period: learn(demos, dt=...)",
            ));
        };
        let (_, dim, pos) = arrays::matrix(item, &format!("demos[{k}]"), None)?;
        out.push(Demonstration::new(format!("{}", k + 1), dim, dt, pos).map_err(errors::skill)?);
    }
    Ok(out)
}

/// `tact learn`'s options as `tact_skill::LearnParams` (src/cli/skill.rs).
#[allow(clippy::too_many_arguments)]
fn learn_params(
    states: usize,
    kp: f64,
    kv: f64,
    range: &str,
    kp_min: Option<f64>,
    kp_max: Option<f64>,
    alpha: f64,
    cov_norm: &str,
    reg: Option<f64>,
    reg_rel: Option<f64>,
) -> PyResult<LearnParams> {
    let range = match range {
        "authors" => {
            let d = LearnParams::default();
            (d.kp_min, d.kp_max)
        }
        "wam" | "panda" => {
            let s = if range == "wam" {
                tact_control::sizing::WAM
            } else {
                tact_control::sizing::PANDA
            };
            (s.stiffness_min, s.stiffness_max)
        }
        other => {
            let p = tact_control::sizing::PANDA;
            return Err(PyValueError::new_err(format!(
                "range = '{other}': expected 'authors' ([100, 200]), 'wam' ([125, 1875]) or 'panda' \
                 ([{:.1}, {:.1}])",
                p.stiffness_min, p.stiffness_max
            )));
        }
    };
    let cov_norm = match cov_norm {
        "n-1" => CovarianceNormalisation::NMinusOne,
        "n" => CovarianceNormalisation::N,
        other => {
            return Err(PyValueError::new_err(format!(
                "cov_norm = '{other}': expected 'n-1' or 'n'"
            )));
        }
    };
    if reg.is_some() && reg_rel.is_some() {
        return Err(PyValueError::new_err(
            "reg (absolute) and reg_rel (relative) exclude each other",
        ));
    }
    Ok(LearnParams {
        states,
        kp,
        kv,
        kp_min: kp_min.unwrap_or(range.0),
        kp_max: kp_max.unwrap_or(range.1),
        alpha,
        cov_norm,
        reg: reg
            .or(reg_rel)
            .unwrap_or(tact_skill::params::DEFAULT_RELATIVE_REG),
        reg_scale: if reg.is_some() {
            RegScale::Absolute
        } else {
            RegScale::Relative
        },
    })
}

/// Learns a skill from demonstrations, exactly as ``tact learn`` does (docs/method.md §1): K
/// attractors, their residual covariances and the stiffness of each state.
///
/// ``demos``: a CSV path or a list of paths (as ``tact learn --demos``), a list of
/// ``tact.Demonstration``, or a list of (T, D) position arrays sampled every ``dt`` seconds.
/// The keywords are ``tact learn``'s options: ``kp`` and ``kv`` (κ^P, κ^V of the regression target),
/// ``range`` ("authors": [100, 200]; "wam": [125, 1875] and "panda": [37.7, 566], the robots'
/// sizings, ``Robot.sizing``, which the simulations learn with),
/// ``kp_min``/``kp_max`` (override either end), ``alpha`` (the training clock), ``cov_norm``
/// ("n-1" or "n"), ``reg`` (ρ absolute, the authors' form) or ``reg_rel`` (ρ relative to the data's
/// scale; default 3e-5 relative).
#[pyfunction]
#[pyo3(signature = (demos, states=6, *, dt=None, kp=150.0, kv=20.0, range="authors", kp_min=None,
                    kp_max=None, alpha=2.0, cov_norm="n-1", reg=None, reg_rel=None))]
#[allow(clippy::too_many_arguments)]
pub fn learn(
    py: Python<'_>,
    demos: &Bound<'_, PyAny>,
    states: usize,
    dt: Option<f64>,
    kp: f64,
    kv: f64,
    range: &str,
    kp_min: Option<f64>,
    kp_max: Option<f64>,
    alpha: f64,
    cov_norm: &str,
    reg: Option<f64>,
    reg_rel: Option<f64>,
) -> PyResult<PySkill> {
    let params = learn_params(
        states, kp, kv, range, kp_min, kp_max, alpha, cov_norm, reg, reg_rel,
    )?;
    let demos = demonstrations(py, demos, dt)?;
    let model = py
        .detach(|| tact_skill::learn(&demos, &params))
        .map_err(errors::skill)?;
    Ok(PySkill {
        inner: Arc::new(model),
    })
}

/// A learned skill: attractors μ_i (K, D), residual covariances Σ_i (K, D, D), stiffness matrices
/// K_i^P (K, D, D), optional orientations (K, 4), the time basis and the parameters it was learned
/// with. ``save`` and ``load`` read and write the JSON of ``tact learn``, bit for bit.
#[pyclass(name = "Skill", module = "tact", frozen)]
#[derive(Clone)]
pub struct PySkill {
    pub inner: Arc<SkillModel>,
}

fn parse_blend(blend: &str) -> PyResult<Blend> {
    match blend {
        "per-state" => Ok(Blend::PerState),
        "mixed" => Ok(Blend::Mixed),
        other => Err(PyValueError::new_err(format!(
            "blend = '{other}': expected 'per-state' (the paper's eq. (1)) or 'mixed' (the authors' code)"
        ))),
    }
}

fn trajectory_dict<'py>(
    py: Python<'py>,
    runs: &[Trajectory],
    stacked: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let first = &runs[0];
    let steps = first.steps();
    let dim = first.dim;
    d.set_item("t", vec_out(py, &first.time))?;
    d.set_item("phase", vec_out(py, &first.phase))?;
    let field = |f: fn(&Trajectory) -> &Vec<f64>| -> PyResult<Bound<'py, PyAny>> {
        if stacked {
            let all: Vec<f64> = runs.iter().flat_map(|r| f(r).iter().copied()).collect();
            Ok(tensor_out(py, (runs.len(), steps, dim), all).into_any())
        } else {
            Ok(mat_out(py, steps, dim, f(first).clone()).into_any())
        }
    };
    d.set_item("x", field(|r| &r.position)?)?;
    d.set_item("v", field(|r| &r.velocity)?)?;
    d.set_item("a", field(|r| &r.acceleration)?)?;
    Ok(d)
}

#[pymethods]
impl PySkill {
    /// Reads a skill written by ``Skill.save`` or ``tact learn`` (every shape and number checked).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(SkillModel::load(&path).map_err(errors::skill)?),
        })
    }

    /// Parses a skill from the JSON text of ``to_json``.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self {
            inner: Arc::new(SkillModel::from_json(text, "<string>").map_err(errors::skill)?),
        })
    }

    /// Writes the skill as JSON, the file ``tact learn --out`` writes.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.inner.save(&path).map_err(errors::skill)
    }

    /// The skill as JSON text (``save`` writes it and a newline).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// D, the dimension of x.
    #[getter]
    fn dim(&self) -> usize {
        self.inner.dim()
    }

    /// K, the number of states.
    #[getter]
    fn states(&self) -> usize {
        self.inner.states()
    }

    /// The demonstrations' sample period [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }

    /// The demonstrations' mean duration [s]: the nominal duration of the movement.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration()
    }

    /// The phase time at which the movement is complete [s].
    #[getter]
    fn phase_duration(&self) -> f64 {
        self.inner.phase_duration()
    }

    /// The number of demonstrations and of samples it was learned from.
    #[getter]
    fn demos(&self) -> usize {
        self.inner.demos()
    }

    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples()
    }

    /// The demonstrations' mean start point (D,).
    #[getter]
    fn mean_start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vec_out(py, self.inner.mean_start())
    }

    /// The attractors μ_i, (K, D).
    #[getter]
    fn attractors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        mat_out(
            py,
            self.inner.states(),
            self.inner.dim(),
            self.inner.mu().to_vec(),
        )
    }

    /// The residual covariances Σ_i, (K, D, D).
    #[getter]
    fn covariances<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let (k, d) = (self.inner.states(), self.inner.dim());
        tensor_out(py, (k, d, d), self.inner.sigma().to_vec())
    }

    /// The stiffness matrices K_i^P, (K, D, D) [1/s²].
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let (k, d) = (self.inner.states(), self.inner.dim());
        tensor_out(py, (k, d, d), self.inner.stiffness().to_vec())
    }

    /// The demonstrated orientation of each state (K, 4), w, x, y, z, or None.
    #[getter]
    fn orientations<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.inner.orientations().map(|o| quaternions(py, o))
    }

    /// The parameters it was learned with, as in the JSON's ``params``.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = self.inner.params();
        let d = PyDict::new(py);
        d.set_item("states", p.states)?;
        d.set_item("kp", p.kp)?;
        d.set_item("kv", p.kv)?;
        d.set_item("kp_min", p.kp_min)?;
        d.set_item("kp_max", p.kp_max)?;
        d.set_item("alpha", p.alpha)?;
        d.set_item("cov_norm", p.cov_norm.as_str())?;
        d.set_item("reg", p.reg)?;
        d.set_item("reg_scale", p.reg_scale.as_str())?;
        Ok(d)
    }

    /// Σ̂(t) = Σ_i h_i(t) Σ_i at phase time ``t`` [s], (D, D).
    fn covariance_at<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let d = self.inner.dim();
        let mut out = vec![0.0; d * d];
        self.inner
            .covariance_at(t, &mut out)
            .map_err(errors::value_error)?;
        Ok(mat_out(py, d, d, out))
    }

    /// K̂(t) = Σ_i h_i(t) K_i^P at phase time ``t`` [s], (D, D).
    fn stiffness_at<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let d = self.inner.dim();
        let mut out = vec![0.0; d * d];
        self.inner
            .stiffness_at(t, &mut out)
            .map_err(errors::value_error)?;
        Ok(mat_out(py, d, d, out))
    }

    /// Σ_i h_i(t) μ_i at phase time ``t`` [s], (D,).
    fn attractor_at<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut out = vec![0.0; self.inner.dim()];
        self.inner
            .attractor_at(t, &mut out)
            .map_err(errors::value_error)?;
        Ok(vec_out(py, &out))
    }

    /// A kinematic reproduction with eq. (1), as ``tact reproduce``: a dict of arrays ``t`` (clock
    /// time), ``phase`` (phase time), ``x``, ``v``, ``a``, each (steps, D); with ``stochastic`` = N > 0,
    /// N reproductions with attractors drawn from N(μ_i, Σ_i) (``seed``), ``x``, ``v``, ``a`` then
    /// (N, steps, D). Defaults: the demonstrations' mean length, their sample period, their mean start
    /// (at rest), the paper's per-state form of eq. (1) (``blend="mixed"``: the authors' code).
    #[pyo3(signature = (steps=None, *, dt=None, start=None, blend="per-state", stochastic=0, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn reproduce<'py>(
        &self,
        py: Python<'py>,
        steps: Option<usize>,
        dt: Option<f64>,
        start: Option<&Bound<'py, PyAny>>,
        blend: &str,
        stochastic: usize,
        seed: u64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if steps == Some(0) {
            return Err(PyValueError::new_err("steps must be at least 1"));
        }
        let start = match start {
            Some(s) => {
                let v = arrays::vector(s, "start")?;
                if v.len() != self.inner.dim() {
                    return Err(PyValueError::new_err(format!(
                        "start has {} numbers, the skill has dimension {}",
                        v.len(),
                        self.inner.dim()
                    )));
                }
                Some(v)
            }
            None => None,
        };
        let opts = ReproduceOptions {
            steps,
            dt,
            start,
            blend: parse_blend(blend)?,
        };
        let model = Arc::clone(&self.inner);
        let runs = py
            .detach(|| {
                if stochastic == 0 {
                    model.reproduce(&opts).map(|r| vec![r])
                } else {
                    model.reproduce_stochastic(&opts, stochastic, seed)
                }
            })
            .map_err(errors::skill)?;
        trajectory_dict(py, &runs, stochastic > 0)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PySkill>()
            .is_ok_and(|o| *o.get().inner == *self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "tact.Skill(states={}, dim={}, duration={} s, stiffness range [{}, {}])",
            self.inner.states(),
            self.inner.dim(),
            self.inner.duration(),
            self.inner.params().kp_min,
            self.inner.params().kp_max
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDemonstration>()?;
    m.add_class::<PySkill>()?;
    m.add_function(wrap_pyfunction!(read_demos, m)?)?;
    m.add_function(wrap_pyfunction!(write_demos, m)?)?;
    m.add_function(wrap_pyfunction!(synthetic_demos, m)?)?;
    m.add_function(wrap_pyfunction!(learn, m)?)?;
    Ok(())
}
