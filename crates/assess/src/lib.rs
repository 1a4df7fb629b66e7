//! Performance assessment of a hydraulic servo axis (the paper's section 3,
//! spec `method.md`): RBF networks trained by orthogonal least squares
//! ([`rbf`]), Burg AR models ([`ar`]), the Mahalanobis space ([`mts`]) and
//! the confidence value ([`cv`]), and the whole method ([`method`]).

pub mod ar;
pub mod cv;
pub mod error;
pub mod matrix;
pub mod method;
pub mod mts;
pub mod rbf;

pub use error::{AssessError, Result};
pub use matrix::Matrix;
pub use method::{Assessment, Assessor, AssessorConfig, Fitted};
pub use rbf::{GoalMetric, RbfConfig, RbfNetwork, StopReason};
