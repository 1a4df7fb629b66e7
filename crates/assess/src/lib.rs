//! Performance assessment of a hydraulic servo axis (the paper's section 3).
//!
//! The modules `rbf`, `ar`, `mts`, `cv`, `method` and `stream` arrive with the
//! issues that build them; see `../shared/spec/method.md`.
