//! Performance assessment of a hydraulic servo axis (the paper's section 3,
//! spec `method.md`): RBF networks trained by orthogonal least squares
//! ([`rbf`]), Burg AR models ([`ar`]), the Mahalanobis space ([`mts`]) and
//! the confidence value ([`cv`]), the whole method ([`method`]) and its
//! sample-by-sample form ([`stream`]).
//!
//! The default feature `train` brings the training code (faer, nalgebra,
//! rayon). Without it the crate loads model files, assesses and streams.

pub mod ar;
pub mod cv;
pub mod error;
pub mod matrix;
pub mod method;
pub mod mts;
pub mod rbf;
pub mod stream;

pub use error::{AssessError, Result};
pub use matrix::Matrix;
pub use method::{Assessment, Assessor, AssessorConfig, Fitted};
pub use rbf::{GoalMetric, RbfConfig, RbfNetwork, StopReason};
pub use stream::{Spot, SpotOutcome, Stream};
