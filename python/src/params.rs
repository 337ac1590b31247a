//! The controllers' keyword options: Python's front end of the parameters' one schema
//! (`tact_control::schema`). The keywords are the schema's top-level fields (``virtual_mass``,
//! ``monitor``, ``qp``, ``protective``, ...) and its flat aliases (``max_repulsion``, ``sigma_gaze``,
//! ``solver_time_limit``, ...); their values are laid over the robot's defaults and checked by the Rust
//! structs, and ``params`` is the struct serialised, which given back as keywords builds the same
//! controller.
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};
use serde_json::{Map, Value};
use tact_control::ParamSet;
use tact_control::schema::{ALIASES, resolve_alias};

/// A Python value as its JSON form: a numpy array or scalar as its list or number, a non-finite
/// float as "inf", "-inf" or "nan" (tact-qp's form of a number JSON has not).
pub fn to_json(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(i) = v.extract::<i64>() {
        return Ok(Value::from(i));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(match serde_json::Number::from_f64(x) {
            Some(n) => Value::Number(n),
            None if x.is_nan() => Value::from("nan"),
            None if x > 0.0 => Value::from("inf"),
            None => Value::from("-inf"),
        });
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, x) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("a parameter table's keys must be strings"))?;
            m.insert(key, to_json(&x)?);
        }
        return Ok(Value::Object(m));
    }
    if v.hasattr("tolist")? {
        return to_json(&v.call_method0("tolist")?);
    }
    if let Ok(items) = v.try_iter() {
        return items
            .map(|x| to_json(&x?))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    Err(PyTypeError::new_err(format!(
        "{} is not a parameter value (a number, True/False, a string, a list or a dict)",
        v.get_type().name()?
    )))
}

/// The keyword options `options` (with `named`, the constructor's own keywords given, as (keyword,
/// value)) laid over `base`. `mode_b`: mode (b)'s fields are options too. An unknown keyword is a
/// TypeError naming the options; a value of the wrong type a TypeError, and one out of range or an
/// unknown variant a ValueError, naming the keyword, the field's path and what was expected.
pub fn overlay(
    base: &ParamSet,
    options: Option<&Bound<'_, PyDict>>,
    named: Vec<(&str, Value)>,
    mode_b: bool,
) -> PyResult<ParamSet> {
    let fields = match base.to_value() {
        Value::Object(m) => m,
        _ => Map::new(),
    };
    let mut over = Map::new();
    for (k, v) in options.into_iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        let top = resolve_alias(&key).split('.').next().unwrap_or("");
        if !fields.contains_key(top) || (!mode_b && ParamSet::is_mode_b(&key)) {
            return Err(PyTypeError::new_err(format!(
                "unexpected keyword argument '{key}'; the options are: {}",
                option_names(base, mode_b).join(", ")
            )));
        }
        let value = to_json(&v).map_err(|e| PyTypeError::new_err(format!("{key}: {e}")))?;
        over.insert(key, value);
    }
    for (k, v) in named {
        over.insert(k.to_string(), v);
    }
    base.overlay(&Value::Object(over.clone())).map_err(|e| {
        // The keyword the refused field came from: its alias, or the field's top-level table.
        let keyword = ALIASES
            .iter()
            .find(|(alias, path)| over.contains_key(*alias) && within(&e.path, path))
            .map(|(alias, _)| alias.to_string())
            .unwrap_or_else(|| e.path.split(['.', '[']).next().unwrap_or("").to_string());
        let message = if keyword == e.path {
            e.to_string()
        } else {
            format!("{keyword} ({}): {}", e.path, e.message)
        };
        if e.message.starts_with("invalid type") || e.message.starts_with("unknown field") {
            PyTypeError::new_err(message)
        } else {
            PyValueError::new_err(message)
        }
    })
}

/// Whether `path` is `field` or inside it.
fn within(path: &str, field: &str) -> bool {
    path.strip_prefix(field)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with(['.', '[']))
}

/// The keyword options: the fields, then the aliases.
fn option_names(base: &ParamSet, mode_b: bool) -> Vec<String> {
    let tree = if mode_b {
        base.to_value()
    } else {
        base.shared_value()
    };
    let mut names: Vec<String> = tree
        .as_object()
        .map(|m| m.keys().cloned().collect())
        .unwrap_or_default();
    names.extend(
        ALIASES
            .iter()
            .filter(|(a, _)| mode_b || !ParamSet::is_mode_b(a))
            .map(|(a, _)| a.to_string()),
    );
    names
}
