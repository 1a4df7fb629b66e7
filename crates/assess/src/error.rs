//! The one error type of the assessment crate.

/// Everything that can go wrong when fitting or applying the method.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssessError {
    /// A setting is out of range. `name` says which.
    #[error("invalid setting `{name}` = {value}: {reason}")]
    InvalidSetting {
        name: &'static str,
        value: String,
        reason: &'static str,
    },
    /// A non-finite number in the input data.
    #[error("non-finite value {value} in {what} at {position}")]
    NonFinite {
        what: &'static str,
        position: String,
        value: f64,
    },
    /// A finite value the method cannot use.
    #[error("{what} = {} at {position} is out of range: {reason}", readable(*.value))]
    OutOfRange {
        what: &'static str,
        position: String,
        value: f64,
        reason: String,
    },
    /// Array shapes that do not fit together.
    #[error("shape mismatch in {what}: {detail}")]
    Shape { what: &'static str, detail: String },
    /// Too little data for the request.
    #[error("{what} is too short: {needed} needed, {got} given")]
    TooShort {
        what: &'static str,
        needed: usize,
        got: usize,
    },
    /// A series or window with zero energy: no AR model can be fitted to it.
    /// `location` is e.g. "series" or "residual window 12".
    #[error("{location} has zero energy (all samples are 0): no AR model can be fitted")]
    ZeroEnergy { location: String },
    /// Burg's recursion met a zero denominator at the given stage.
    /// `location` is e.g. "series" or "residual window 12".
    #[error(
        "Burg recursion broke down at order {order} in the {location}: it is exactly predictable"
    )]
    Degenerate { order: usize, location: String },
    /// The Mahalanobis space cannot be built.
    #[error("singular Mahalanobis space: {0}")]
    Singular(String),
    /// A column of a log that cannot be found (or is there twice).
    #[error("column {name:?}: {detail}")]
    Column { name: String, detail: String },
    /// A fault label that cannot be learnt or used (diagnosis).
    #[error("fault label {label:?}: {detail}")]
    Label { label: String, detail: String },
    /// A model file that cannot be read or does not hold a valid model.
    #[error("invalid model file: {0}")]
    ModelFile(String),
    /// A diagnoser file that cannot be read or does not hold a valid
    /// diagnoser.
    #[error("invalid diagnoser file: {0}")]
    DiagnoserFile(String),
    /// A file that cannot be read or written.
    #[error("cannot access {path}: {reason}")]
    Io { path: String, reason: String },
    /// The progress monitor asked training to stop.
    #[error("cancelled")]
    Cancelled,
    /// A request whose memory or work exceeds what can be provided.
    #[error("{what} is too large: {detail}")]
    TooLarge { what: &'static str, detail: String },
    /// A numerical routine failed (SVD not converged, calibration impossible, ...).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

impl AssessError {
    pub(crate) fn setting(name: &'static str, value: impl Shown, reason: &'static str) -> Self {
        Self::InvalidSetting {
            name,
            value: value.shown(),
            reason,
        }
    }
}

/// A value as an error message shows it.
pub(crate) trait Shown {
    fn shown(&self) -> String;
}

impl Shown for f64 {
    fn shown(&self) -> String {
        readable(*self)
    }
}

impl Shown for usize {
    fn shown(&self) -> String {
        self.to_string()
    }
}

impl Shown for i32 {
    fn shown(&self) -> String {
        self.to_string()
    }
}

pub use hsa_math::readable;

pub type Result<T, E = AssessError> = std::result::Result<T, E>;

/// Error for the first non-finite entry of `values`, if any; `position`
/// renders an index for the message.
pub(crate) fn check_finite(
    what: &'static str,
    values: &[f64],
    position: impl Fn(usize) -> String,
) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(AssessError::NonFinite {
            what,
            position: position(i),
            value: values[i],
        }),
        None => Ok(()),
    }
}
