//! The one error type of the core; the binding turns it into Python exceptions in one place.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// A per-robot input column holds a value the model cannot take.
    #[error("{field}[{robot}] = {value}: {reason}")]
    InvalidValue {
        field: &'static str,
        robot: usize,
        value: f64,
        reason: String,
    },
    /// A run-wide setting (dt, t_end, supervisor, ...) is out of range.
    #[error("{name} = {value}: {reason}")]
    InvalidSetting {
        name: &'static str,
        value: String,
        reason: String,
    },
    /// A column the core does not know (a misspelt name, an id column passed on): refused, never
    /// ignored.
    #[error("unknown column '{name}'; the columns are {known}")]
    UnknownColumn { name: String, known: String },
    /// The batch was cancelled (Ctrl-C) before it finished.
    #[error("the run was interrupted")]
    Interrupted,
}
