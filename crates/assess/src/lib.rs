//! Performance assessment of a hydraulic servo axis (the paper's section 3,
//! spec `method.md`): RBF networks trained by orthogonal least squares
//! ([`rbf`]), Burg AR models ([`ar`]), the Mahalanobis space ([`mts`]) and
//! the confidence value ([`cv`]), the whole method ([`method`]) and its
//! sample-by-sample form ([`stream`]); beyond the paper, severity, health
//! and alarms ([`health`]), the synchronous average of a cyclic axis
//! ([`synchronous`]), the name of the fault ([`diagnosis`]), the time base of logged data ([`sampling`]) and
//! the forecast of when a degrading axis reaches a limit ([`prognosis`]).
//!
//! The default feature `train` brings the training code (pulp for the
//! vector kernels, rayon). Without it the crate loads model files,
//! assesses and streams.
//!
//! A fit gives the same model, bit for bit, on every machine, at every
//! vector level ([`simd`]) and thread count: see [`math`], [`linalg`] and
//! the RBF kernel's notes. The dense decompositions are nalgebra's (no
//! run-time CPU dispatch); the features `nalgebra` and `faer` give the
//! crate's matrices as those libraries' views (`interop`).

pub mod ar;
pub mod channels;
pub mod cv;
pub mod cycles;
pub mod diagnosis;
pub mod envelope;
pub mod error;
mod features;
pub mod health;
#[cfg(any(feature = "nalgebra", feature = "faer"))]
pub mod interop;
#[cfg(feature = "train")]
pub mod linalg;
/// Elementary functions with the same bits everywhere ([`hsa_math`]).
pub use hsa_math as math;
pub mod matrix;
pub mod method;
pub mod model_file;
pub mod mts;
pub mod prognosis;
pub mod rbf;
pub mod samples;
pub mod sampling;
pub mod settings;
#[cfg(feature = "train")]
pub mod simd;
pub mod spot;
pub mod stream;
pub mod synchronous;
#[cfg(test)]
mod test_data;

pub use cycles::Recording;
pub use diagnosis::{Diagnoser, DiagnoserConfig};
pub use error::{AssessError, Result};
pub use matrix::{Matrix, MatrixRef};
pub use method::{Assessment, Assessor, AssessorConfig, Fitted};
pub use rbf::{GoalMetric, RbfConfig, RbfNetwork, StopReason};
pub use spot::SpotStatus;
pub use stream::{Spot, SpotOutcome, Stream};
