//! The one place where core errors become Python exceptions (classes defined in passwmr.errors).

use passwmr_core::Error;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

pub fn to_pyerr(py: Python<'_>, error: Error) -> PyErr {
    let message = error.to_string();
    match error {
        Error::Interrupted => PyKeyboardInterrupt::new_err(message),
        Error::InvalidValue { .. } | Error::InvalidSetting { .. } => {
            match py
                .import("passwmr.errors")
                .and_then(|m| m.getattr("InvalidInputError"))
                .and_then(|cls| cls.call1((message,)))
            {
                Ok(instance) => PyErr::from_value(instance),
                Err(import_failed) => import_failed,
            }
        }
    }
}
