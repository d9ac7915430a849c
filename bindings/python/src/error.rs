//! The one translation of the Rust errors into Python exceptions: a `dmpkit::Error` by its
//! variant (the cause), never by its message text; `dmpkit_opt::Error` through it.

use dmpkit_core::Error;
use dmpkit_opt as opt;
use pyo3::exceptions::PyValueError;
use pyo3::PyErr;

/// The Python exception of a core error: every cause is a bad value (an argument, a
/// demonstration, a model file or a state that does not fit), so a `ValueError` with the
/// core's message.
pub(crate) fn core_err(e: Error) -> PyErr {
    let msg = e.to_string();
    core_err_as(&e, msg)
}

/// The Python exception of core error `e` (by its variant) with the message `msg`: the
/// core's message with the caller's context (which rollout, what to pass instead).
pub(crate) fn core_err_as(e: &Error, msg: String) -> PyErr {
    match e {
        Error::Parameter { .. }
        | Error::Dimension { .. }
        | Error::Demo { .. }
        | Error::StartEqualsGoal { .. }
        | Error::NotApplicable { .. }
        | Error::Singular
        | Error::ForeignState
        | Error::Overflow { .. }
        | Error::Model(_)
        | Error::Data(_) => PyValueError::new_err(msg),
        // `Error` is non-exhaustive: a cause added to the core is a bad value too until
        // it is given a type here
        _ => PyValueError::new_err(msg),
    }
}

/// The Python exception of a policy-improvement error: an invalid input is a
/// `ValueError`, a core error is [`core_err`]'s.
pub(crate) fn opt_err(e: opt::Error) -> PyErr {
    match e {
        opt::Error::Core(e) => core_err(e),
        opt::Error::Invalid(m) => PyValueError::new_err(m),
    }
}
