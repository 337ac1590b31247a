//! Helpers for the test suite and the benchmark (`tact._testing`): the same inputs through the Rust
//! side alone.
use std::time::Instant;

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use tact_control::{CycleInput, HeadSample};

use crate::arrays::{self, vec_out};
use crate::control::{PyController, Stepper, head_sample};

/// A recorded sequence of controller inputs.
pub struct Replay {
    pub times: Vec<f64>,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub heads: Vec<Option<HeadSample>>,
    pub n: usize,
}

fn raw(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let a = arrays::as_array(obj, name)?;
    let shape = a.shape().to_vec();
    Ok((shape, unsafe { a.as_array() }.iter().copied().collect()))
}

#[allow(clippy::too_many_arguments)]
pub fn replay(
    times: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    qd: &Bound<'_, PyAny>,
    head_time: Option<&Bound<'_, PyAny>>,
    head_position: Option<&Bound<'_, PyAny>>,
    head_quaternion: Option<&Bound<'_, PyAny>>,
    n: usize,
) -> PyResult<Replay> {
    let times = arrays::vector(times, "times")?;
    let steps = times.len();
    let (_, _, qv) = arrays::matrix(q, "q", Some(n))?;
    let (_, _, qdv) = arrays::matrix(qd, "qd", Some(n))?;
    if qv.len() != steps * n || qdv.len() != steps * n {
        return Err(PyValueError::new_err(
            "times, q and qd must have as many rows",
        ));
    }
    let mut heads = vec![None; steps];
    if let (Some(ht), Some(hp), Some(hq)) = (head_time, head_position, head_quaternion) {
        let (_, ht) = raw(ht, "head_time")?;
        let (_, _, hp) = arrays::matrix(hp, "head_position", Some(3))?;
        let (_, _, hq) = arrays::matrix(hq, "head_quaternion", Some(4))?;
        if ht.len() != steps || hp.len() != 3 * steps || hq.len() != 4 * steps {
            return Err(PyValueError::new_err(
                "the head arrays must have a row per step",
            ));
        }
        for (k, h) in heads.iter_mut().enumerate() {
            if ht[k].is_finite() {
                let p = [hp[3 * k], hp[3 * k + 1], hp[3 * k + 2]];
                let qq = [hq[4 * k], hq[4 * k + 1], hq[4 * k + 2], hq[4 * k + 3]];
                *h = Some(head_sample(ht[k], p, qq)?);
            }
        }
    }
    Ok(Replay {
        times,
        q: qv,
        qd: qdv,
        heads,
        n,
    })
}

pub fn input<'a>(r: &'a Replay, k: usize) -> CycleInput<'a> {
    CycleInput {
        time: r.times[k],
        q: &r.q[k * r.n..(k + 1) * r.n],
        qd: &r.qd[k * r.n..(k + 1) * r.n],
        head: r.heads[k],
    }
}

/// The Rust cycle alone: resets ``ctrl`` and steps it over the recorded inputs in Rust, timing each
/// cycle; returns the cycle times [ns] (steps,). The controller is left after the last cycle.
#[pyfunction]
#[pyo3(signature = (ctrl, times, q, qd, head_time=None, head_position=None, head_quaternion=None))]
#[allow(clippy::too_many_arguments)]
pub fn bench_cycle<'py>(
    py: Python<'py>,
    ctrl: &Bound<'py, PyController>,
    times: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
    qd: &Bound<'py, PyAny>,
    head_time: Option<&Bound<'py, PyAny>>,
    head_position: Option<&Bound<'py, PyAny>>,
    head_quaternion: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let c = ctrl.get();
    let mut guard = c.lock()?;
    let s: &mut Stepper = &mut guard;
    let n = s.q.len();
    let r = replay(times, q, qd, head_time, head_position, head_quaternion, n)?;
    let ns = py.detach(|| {
        s.ctrl.reset();
        let mut ns = Vec::with_capacity(r.times.len());
        for k in 0..r.times.len() {
            let started = Instant::now();
            s.ctrl.cycle(&input(&r, k));
            ns.push(started.elapsed().as_nanos() as f64);
        }
        ns
    });
    s.last_time = r.times.last().copied().unwrap_or(f64::NAN);
    Ok(vec_out(py, &ns))
}

/// Rust heap allocations made by this thread so far (the extension's counting allocator).
#[pyfunction]
pub fn allocations() -> u64 {
    tact_alloc_count::allocations()
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bench_cycle, m)?)?;
    m.add_function(wrap_pyfunction!(allocations, m)?)?;
    Ok(())
}
