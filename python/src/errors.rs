//! Rust errors as Python exceptions: the Rust error's message, under the exception a Python user
//! expects (a missing file is `FileNotFoundError`, a bad value `ValueError`, a failed simulation
//! `RuntimeError`).
use std::fmt::Display;
use std::io::ErrorKind;

use pyo3::PyErr;
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use tact_robot::{ModelError, ModelErrorKind};
use tact_skill::SkillError;

pub fn value_error(message: impl Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

fn io_error(kind: ErrorKind, message: String) -> PyErr {
    if kind == ErrorKind::NotFound {
        PyFileNotFoundError::new_err(message)
    } else {
        PyOSError::new_err(message)
    }
}

pub fn model(e: ModelError) -> PyErr {
    let message = e.to_string();
    match &e.kind {
        ModelErrorKind::Io(_) => {
            let missing = e.file.as_ref().is_some_and(|f| !f.exists());
            io_error(
                if missing {
                    ErrorKind::NotFound
                } else {
                    ErrorKind::Other
                },
                message,
            )
        }
        _ => PyValueError::new_err(message),
    }
}

pub fn skill(e: SkillError) -> PyErr {
    match &e {
        SkillError::Io { source, .. } => io_error(source.kind(), e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// tact-sim's refusal of a robot or a set-up: the model's error as [`model`] maps it, any other as
/// ValueError.
#[cfg(feature = "sim")]
pub fn sim(e: tact_sim::SimError) -> PyErr {
    use tact_sim::SimError;
    match e {
        SimError::Model(m) => model(m),
        other => PyValueError::new_err(other.to_string()),
    }
}

/// The exception of the innermost cause, with the whole message (which names the run).
#[cfg(feature = "sim")]
pub fn study(e: tact_study::StudyError) -> PyErr {
    use pyo3::exceptions::PyRuntimeError;
    use tact_sim::SimError;
    use tact_study::StudyError;
    let message = e.to_string();
    let mut inner = &e;
    while let StudyError::Run { source, .. } = inner {
        inner = source;
    }
    match inner {
        StudyError::Io { source, .. } => io_error(source.kind(), message),
        StudyError::Sim(SimError::Diverged { .. })
        | StudyError::Unfinished
        | StudyError::Plot(_)
        | StudyError::Csv { .. }
        | StudyError::Json { .. } => PyRuntimeError::new_err(message),
        StudyError::Robot(ModelError {
            kind: ModelErrorKind::Io(_),
            ..
        }) => PyOSError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}
