//! Simulation of the closed-loop electro-hydraulic position servo of the
//! paper's section 2 (spec `plant.md`): a four-edge servo valve, a
//! double-rod cylinder with internal leakage, a mass with Karnopp friction
//! and end stops, a proportional position controller, integrated by
//! fixed-step RK4, with scheduled fault injection (section 4.1, Table 12).
//!
//! ```
//! use hsa_plant::{Scenario, Simulation};
//! let mut sim = Simulation::scenario(Scenario::Leakage);
//! sim.config.duration = 1.0;
//! let run = sim.run().unwrap();
//! assert_eq!(run.y.len(), 10);
//! ```

pub mod command;
pub mod cylinder;
pub mod error;
pub mod integrator;
pub mod load;
pub mod params;
pub mod scenario;
pub mod simulation;
pub mod valve;

pub use command::{Command, Interpolation};
pub use error::{PlantError, Result};
pub use params::{ParameterChange, PlantParams};
pub use scenario::{Fault, Scenario};
pub use simulation::{Plant, Progress, Run, Simulation, SimulationConfig, State, run_many};
