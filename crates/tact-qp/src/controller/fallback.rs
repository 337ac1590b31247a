//! The safe torque, returned whenever a cycle cannot produce its optimum (a non-finite or
//! invalid input, a Clarabel failure or timeout, a non-finite solution).
//!
//! It must be computable from any input, including one whose buffers have the wrong size or
//! hold NaN, since it is what the robot gets when everything else has failed.

use nalgebra::DVector;

use crate::input::CycleInput;
use crate::problem::QpProblem;

/// The safe torque: the caller's fallback torque (else τ_prev, else h, else 0, the first that
/// is finite per joint), saturated to the torque box and then, where the rate box meets the
/// torque box, rate-limited around τ_prev. NaN bounds are ignored (the problem was checked at
/// construction; this does not rely on it). Works on any input, including buffers of the wrong
/// size.
pub(super) fn safe_torque(
    problem: &QpProblem,
    input: &CycleInput,
    n: usize,
    out: &mut DVector<f64>,
) {
    let get = |v: &DVector<f64>, i: usize| v.get(i).copied().unwrap_or(f64::NAN);
    for i in 0..n {
        let base = [
            get(&input.tau_fallback, i),
            get(&input.tau_prev, i),
            get(&input.bias, i),
            0.0,
        ]
        .into_iter()
        .find(|v| v.is_finite())
        .unwrap_or(0.0);
        let mut tmin = get(&problem.tau_min, i);
        let mut tmax = get(&problem.tau_max, i);
        if tmin.is_nan() || tmin == f64::INFINITY {
            tmin = f64::NEG_INFINITY;
        }
        if tmax.is_nan() || tmax == f64::NEG_INFINITY {
            tmax = f64::INFINITY;
        }
        if tmin > tmax {
            tmin = f64::NEG_INFINITY;
            tmax = f64::INFINITY;
        }
        let mut t = base.max(tmin).min(tmax);
        let tp = get(&input.tau_prev, i);
        let d = problem.dtau_max(i);
        if tp.is_finite() && d >= 0.0 {
            let lo = tmin.max(tp - d);
            let hi = tmax.min(tp + d);
            if lo <= hi {
                t = t.max(lo).min(hi);
            }
        }
        out[i] = if t.is_finite() { t } else { 0.0 };
    }
}
