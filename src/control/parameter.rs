//! ParameterError: a task or constraint parameter out of range, with the checks that raise it.

/// Validation errors of task and constraint parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterError {
    /// A gain must be finite and ≥ 0.
    #[error("{task}: gain λ = {value} must be a finite number ≥ 0 [1/s]")]
    Gain {
        /// Which task.
        task: &'static str,
        /// The value given.
        value: f64,
    },
    /// Weights must be finite and ≥ 0, one per row.
    #[error("{task}: weight {index} = {value} must be a finite number ≥ 0")]
    Weight {
        /// Which task.
        task: &'static str,
        /// Which entry.
        index: usize,
        /// The value given.
        value: f64,
    },
    /// A vector of the wrong length.
    #[error("{task}: {what} has {got} entries, expected {expected}")]
    Size {
        /// Which task.
        task: &'static str,
        /// Which vector.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length needed.
        expected: usize,
    },
    /// Any other out-of-range value.
    #[error("{task}: {message}")]
    Invalid {
        /// Which task or constraint.
        task: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// Checks a gain λ ≥ 0.
pub fn check_gain(task: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParameterError::Gain { task, value })
    }
}

/// Checks weights ≥ 0 of the expected length.
pub fn check_weights(task: &'static str, w: &[f64], expected: usize) -> Result<(), ParameterError> {
    if w.len() != expected {
        return Err(ParameterError::Size {
            task,
            what: "weights",
            got: w.len(),
            expected,
        });
    }
    match w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        Some(index) => Err(ParameterError::Weight {
            task,
            index,
            value: w[index],
        }),
        None => Ok(()),
    }
}
