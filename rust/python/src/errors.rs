//! The one place where core errors become Python exceptions (classes defined in passwmr.errors).
//! An InvalidInputError carries what failed as attributes, so that callers read `.column`,
//! `.row`, `.value` and `.reason` instead of parsing the message.

use passwmr_core::Error;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyNone, PyString};

pub fn to_pyerr(py: Python<'_>, error: Error) -> PyErr {
    let message = error.to_string();
    let invalid = |column: &str, row: Option<usize>, value: Bound<'_, PyAny>, reason: &str| {
        let made = py
            .import("passwmr.errors")
            .and_then(|m| m.getattr("InvalidInputError"))
            .and_then(|cls| cls.call1((message.as_str(),)))
            .and_then(|e| {
                e.setattr("column", column)?;
                match row {
                    Some(row) => e.setattr("row", row)?,
                    None => e.setattr("row", PyNone::get(py))?,
                }
                e.setattr("value", value)?;
                e.setattr("reason", reason)?;
                Ok(e)
            });
        match made {
            Ok(instance) => PyErr::from_value(instance),
            Err(import_failed) => import_failed,
        }
    };
    match &error {
        Error::Interrupted => PyKeyboardInterrupt::new_err(message),
        Error::InvalidValue {
            field,
            robot,
            value,
            reason,
        } => invalid(
            field,
            Some(*robot),
            PyFloat::new(py, *value).into_any(),
            reason,
        ),
        Error::InvalidSetting {
            name,
            value,
            reason,
        } => invalid(name, None, PyString::new(py, value).into_any(), reason),
        Error::UnknownColumn { name, known } => invalid(
            name,
            None,
            PyNone::get(py).to_owned().into_any(),
            &format!("unknown column; the columns are {known}"),
        ),
    }
}

/// A refusal of the binding itself (a missing column or key, arrays of unequal lengths), as
/// the same exception.
pub fn refused(py: Python<'_>, name: &'static str, value: String, reason: &str) -> PyErr {
    to_pyerr(
        py,
        Error::InvalidSetting {
            name,
            value,
            reason: reason.into(),
        },
    )
}
