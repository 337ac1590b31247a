//! Numbers in and out: float64 numpy arrays (read in place, whatever their strides), lists and tuples
//! of numbers, or anything `numpy.asarray` takes; arrays out.
use numpy::ndarray::{Array2, Array3};
use numpy::npyffi::{_PyArray_GET_ITEM_DATA, NPY_ARRAY_WRITEABLE};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyList, PyTuple};

fn shape_error(name: &str, expected: &str, got: String) -> PyErr {
    PyValueError::new_err(format!("{name} must be {expected}, got {got}"))
}

fn not_finite(name: &str, index: usize, value: f64) -> PyErr {
    PyValueError::new_err(format!("{name}[{index}] = {value} is not finite"))
}

/// `obj` as a float64 numpy array of any shape: itself when it is one, else `numpy.asarray(obj,
/// dtype=float64)` (which raises for what is not numbers).
pub fn as_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(a.clone());
    }
    if obj.is_none() {
        return Err(PyTypeError::new_err(format!(
            "{name} must be an array of numbers, got None"
        )));
    }
    let np = obj.py().import("numpy")?;
    let converted = np
        .getattr("asarray")?
        .call1((obj, np.getattr("float64")?))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "{name} must be an array of numbers: {}",
                e.value(obj.py())
            ))
        })?;
    Ok(converted.cast_into::<PyArrayDyn<f64>>()?)
}

/// Copies the n = `out.len()` numbers of `obj` into `out`, refusing another length and a non-finite
/// number. A float64 array (any strides), a list or a tuple of floats is read without allocating.
pub fn read_vector(obj: &Bound<'_, PyAny>, name: &str, out: &mut [f64]) -> PyResult<()> {
    let n = out.len();
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() != n {
            return Err(shape_error(
                name,
                &format!("{n} numbers"),
                format!("{} (shape ({},))", a.len(), a.len()),
            ));
        }
        // SAFETY: the view lives only for this copy, with the GIL held; no Rust reference to the array
        // exists elsewhere.
        let view = unsafe { a.as_array() };
        for (o, v) in out.iter_mut().zip(view.iter()) {
            *o = *v;
        }
    } else if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let len = obj.len()?;
        if len != n {
            return Err(shape_error(name, &format!("{n} numbers"), format!("{len}")));
        }
        for (i, o) in out.iter_mut().enumerate() {
            let item = obj.get_item(i)?;
            *o = match item.cast::<PyFloat>() {
                Ok(f) => f.value(),
                Err(_) => item
                    .extract::<f64>()
                    .map_err(|_| PyTypeError::new_err(format!("{name}[{i}] is not a number")))?,
            };
        }
    } else {
        let a = as_array(obj, name)?;
        if a.ndim() != 1 || a.len() != n {
            return Err(shape_error(
                name,
                &format!("{n} numbers"),
                format!("shape {:?}", a.shape()),
            ));
        }
        let view = unsafe { a.as_array() };
        for (o, v) in out.iter_mut().zip(view.iter()) {
            *o = *v;
        }
    }
    if let Some((i, v)) = out.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(not_finite(name, i, *v));
    }
    Ok(())
}

/// A vector of numbers of any length (finite).
pub fn vector(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = as_array(obj, name)?;
    if a.ndim() != 1 {
        return Err(shape_error(
            name,
            "a 1-D array",
            format!("shape {:?}", a.shape()),
        ));
    }
    let v: Vec<f64> = unsafe { a.as_array() }.iter().copied().collect();
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(not_finite(name, i, *x));
    }
    Ok(v)
}

/// A fixed-length vector.
pub fn fixed<const N: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<[f64; N]> {
    let mut out = [0.0; N];
    read_vector(obj, name, &mut out)?;
    Ok(out)
}

/// A (rows, `cols`) matrix, row-major, all finite; `cols` = None takes any column count (≥ 1).
pub fn matrix(
    obj: &Bound<'_, PyAny>,
    name: &str,
    cols: Option<usize>,
) -> PyResult<(usize, usize, Vec<f64>)> {
    let a = as_array(obj, name)?;
    let shape = a.shape().to_vec();
    let ok = shape.len() == 2 && cols.is_none_or(|c| shape[1] == c) && shape[1] > 0;
    if !ok {
        let expected = match cols {
            Some(c) => format!("a 2-D array of shape (N, {c})"),
            None => "a 2-D array".to_string(),
        };
        return Err(shape_error(name, &expected, format!("shape {shape:?}")));
    }
    let v: Vec<f64> = unsafe { a.as_array() }.iter().copied().collect();
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{name}[{}, {}] = {x} is not finite",
            i / shape[1],
            i % shape[1]
        )));
    }
    Ok((shape[0], shape[1], v))
}

/// `out` as a writeable 1-D float64 array of length `n`, for [`write_into`].
pub fn check_out<'a, 'py>(
    out: &'a Bound<'py, PyAny>,
    n: usize,
) -> PyResult<&'a Bound<'py, PyArray1<f64>>> {
    let a = out.cast::<PyArray1<f64>>().map_err(|_| {
        PyTypeError::new_err("out must be a 1-D numpy array of float64 (numpy.empty(n))")
    })?;
    if a.len() != n {
        return Err(shape_error(
            "out",
            &format!("{n} numbers"),
            format!("{}", a.len()),
        ));
    }
    // SAFETY: reads the flags of a live array object, with the GIL held.
    let writeable =
        unsafe { (*_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags } & NPY_ARRAY_WRITEABLE;
    if writeable == 0 {
        return Err(PyValueError::new_err("out is read-only"));
    }
    Ok(a)
}

/// Writes `values` into `out`, checked by [`check_out`] for their length.
pub fn write_into(out: &Bound<'_, PyArray1<f64>>, values: &[f64]) {
    // SAFETY: the GIL is held and no other Rust view of `out` exists.
    let mut view = unsafe { out.as_array_mut() };
    for (o, v) in view.iter_mut().zip(values) {
        *o = *v;
    }
}

pub fn vec_out<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

pub fn mat_out<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    row_major: Vec<f64>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_vec((rows, cols), row_major)
        .expect("rows × cols numbers")
        .into_pyarray(py)
}

pub fn tensor_out<'py>(
    py: Python<'py>,
    shape: (usize, usize, usize),
    row_major: Vec<f64>,
) -> Bound<'py, numpy::PyArray3<f64>> {
    Array3::from_shape_vec(shape, row_major)
        .expect("a × b × c numbers")
        .into_pyarray(py)
}
