//! The one error type of the plant crate.

/// Everything that can go wrong when configuring or running the plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A parameter or setting is out of its valid range. `name` says which.
    #[error("invalid parameter `{name}` = {}: {reason}", readable(*.value))]
    InvalidParameter {
        name: String,
        value: f64,
        reason: &'static str,
    },
    /// A scenario name that is not one of [`crate::Scenario::NAMES`].
    #[error("unknown scenario `{0}`: expected one of normal, amplifier, sensor, leakage")]
    UnknownScenario(String),
    /// A command signal that cannot be used (empty, non-finite sample, ...).
    #[error("invalid command: {0}")]
    InvalidCommand(String),
    /// The integration produced a non-finite state.
    #[error(
        "the integration went non-finite ({state}) at t = {time} s; \
         try a smaller step than dt = {dt} s{suspect}"
    )]
    NonFinite {
        time: f64,
        dt: f64,
        state: &'static str,
        /// The parameters far from the paper's, as a hint ("" if none).
        suspect: String,
    },
    /// The integration left the physical range (a state far beyond what
    /// the parameters allow): the step is too large for the dynamics.
    #[error(
        "the integration diverged ({state} = {value:e}, far outside the physical range) \
         at t = {time} s; try a smaller step than dt = {dt} s{suspect}"
    )]
    Diverged {
        time: f64,
        dt: f64,
        state: &'static str,
        value: f64,
        /// The parameters far from the paper's, as a hint ("" if none).
        suspect: String,
    },
    /// The progress monitor asked the run to stop.
    #[error("simulation cancelled at t = {time} s")]
    Cancelled { time: f64 },
}

pub use hsa_math::readable;

impl PlantError {
    pub(crate) fn invalid(name: impl Into<String>, value: f64, reason: &'static str) -> Self {
        Self::InvalidParameter {
            name: name.into(),
            value,
            reason,
        }
    }
}

pub type Result<T, E = PlantError> = std::result::Result<T, E>;
