//! Errors of the DMP module.

use std::path::PathBuf;

/// Everything that can go wrong when learning, running, preprocessing or loading a DMP.
///
/// Bad input never panics: every public function validates what it is given and returns
/// one of these variants with a message that names the offending quantity.
#[derive(Debug, thiserror::Error)]
pub enum DmpError {
    /// The demonstration (or signal) has no samples at all.
    #[error("empty demonstration: no samples")]
    EmptyDemonstration,
    /// The demonstration has one sample: no duration, no velocity.
    #[error("demonstration has a single sample: at least two are needed")]
    SingleSample,
    /// A NaN or an infinity was found in an input.
    #[error("non-finite value (NaN or inf) in {what} at index {index}")]
    NonFinite {
        /// Which input (e.g. "positions", "times").
        what: &'static str,
        /// Sample index.
        index: usize,
    },
    /// Time stamps must strictly increase.
    #[error("time is not strictly increasing at index {index}: t[{prev_index}] = {prev} s, t[{index}] = {t} s")]
    NonMonotonicTime {
        /// Index of the offending sample.
        index: usize,
        /// Index of the previous sample.
        prev_index: usize,
        /// Previous time stamp.
        prev: f64,
        /// Offending time stamp.
        t: f64,
    },
    /// Two inputs that must agree in length / shape do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which quantity.
        what: String,
        /// Expected size.
        expected: usize,
        /// Actual size.
        got: usize,
    },
    /// The time constant must be positive and finite.
    #[error("non-positive or non-finite tau: {0} s (tau is the duration of the movement)")]
    NonPositiveTau(f64),
    /// A time step must be positive and finite.
    #[error("non-positive or non-finite time step dt: {0} s")]
    NonPositiveDt(f64),
    /// Regression needs at least as many samples as basis functions.
    #[error(
        "too few samples ({samples}) for {num_basis} basis functions: need at least {num_basis}"
    )]
    TooFewSamples {
        /// Number of samples given.
        samples: usize,
        /// Number of basis functions requested.
        num_basis: usize,
    },
    /// A parameter is outside its valid range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A signal is too short for the operation (e.g. filtfilt padding).
    #[error("signal too short for {what}: {len} samples, need more than {needed}")]
    TooShort {
        /// Operation.
        what: &'static str,
        /// Samples given.
        len: usize,
        /// Minimum required (exclusive).
        needed: usize,
    },
    /// The automatic segment finder could not find a segment.
    #[error("no segment found: {0}")]
    SegmentNotFound(String),
    /// A linear solve failed (singular system even with regularisation).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// A DMP file has a value that cannot be right.
    #[error("invalid DMP file: {0}")]
    InvalidFile(String),
    /// Reading or writing a file failed.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// File path.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// YAML (de)serialisation failed.
    #[error("YAML error: {0}")]
    Yaml(#[from] serde_yaml::Error),
}

/// Result alias of the DMP module.
pub type Result<T> = std::result::Result<T, DmpError>;

pub(crate) fn check_tau(tau: f64) -> Result<()> {
    if tau.is_finite() && tau > 0.0 {
        Ok(())
    } else {
        Err(DmpError::NonPositiveTau(tau))
    }
}

pub(crate) fn check_dt(dt: f64) -> Result<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(DmpError::NonPositiveDt(dt))
    }
}

pub(crate) fn check_finite_scalars(what: &'static str, v: &[f64]) -> Result<()> {
    match v.iter().position(|a| !a.is_finite()) {
        Some(index) => Err(DmpError::NonFinite { what, index }),
        None => Ok(()),
    }
}

pub(crate) fn check_finite_vectors(what: &'static str, v: &[nalgebra::Vector3<f64>]) -> Result<()> {
    match v.iter().position(|a| !a.iter().all(|c| c.is_finite())) {
        Some(index) => Err(DmpError::NonFinite { what, index }),
        None => Ok(()),
    }
}

pub(crate) fn check_finite_quats(
    what: &'static str,
    v: &[nalgebra::UnitQuaternion<f64>],
) -> Result<()> {
    match v
        .iter()
        .position(|q| !q.coords.iter().all(|c| c.is_finite()))
    {
        Some(index) => Err(DmpError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// Times must be finite and strictly increasing, with at least two samples.
pub(crate) fn check_times(t: &[f64]) -> Result<()> {
    match t.len() {
        0 => return Err(DmpError::EmptyDemonstration),
        1 => return Err(DmpError::SingleSample),
        _ => {}
    }
    check_finite_scalars("times", t)?;
    for k in 1..t.len() {
        if t[k] <= t[k - 1] {
            return Err(DmpError::NonMonotonicTime {
                index: k,
                prev_index: k - 1,
                prev: t[k - 1],
                t: t[k],
            });
        }
    }
    Ok(())
}

pub(crate) fn check_len(what: &str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(DmpError::DimensionMismatch {
            what: what.to_string(),
            expected,
            got,
        })
    }
}
