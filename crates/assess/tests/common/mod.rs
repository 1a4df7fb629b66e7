//! What the integration tests share: the simulator's runs, the model of a
//! healthy run, and a diagnoser of two faults through it.
#![allow(dead_code)] // each test file uses its own part

use std::sync::OnceLock;

use hsa_assess::diagnosis::{DiagnoserConfig, Example};
use hsa_assess::{Assessment, Assessor, AssessorConfig, Diagnoser};
use hsa_plant::{Run, Scenario, Simulation};

/// A run of `scenario` with 0.2 mm of measurement noise, seeded.
pub fn simulate(scenario: Scenario, seed: u64) -> Run {
    let mut sim = Simulation::scenario(scenario);
    sim.config.noise_std = 2e-4;
    sim.config.seed = Some(seed);
    sim.run().unwrap()
}

/// The model of the healthy run of seed 1, default settings.
pub fn model() -> &'static Assessor {
    static MODEL: OnceLock<Assessor> = OnceLock::new();
    MODEL.get_or_init(|| {
        let train = simulate(Scenario::Normal, 1);
        AssessorConfig::default()
            .fit(&train.r, &train.y)
            .unwrap()
            .assessor
    })
}

/// A diagnoser of the amplifier and leakage faults (seed 21) through
/// [`model`].
pub fn diagnoser() -> &'static Diagnoser {
    static DIAGNOSER: OnceLock<Diagnoser> = OnceLock::new();
    DIAGNOSER.get_or_init(|| {
        let runs: Vec<(Scenario, Assessment)> = [Scenario::Amplifier, Scenario::Leakage]
            .into_iter()
            .map(|s| {
                let run = simulate(s, 21);
                (s, model().assess(&run.r, &run.y).unwrap())
            })
            .collect();
        let examples: Vec<Example<'_>> = runs
            .iter()
            .map(|(s, a)| Example {
                label: s.name(),
                deviation: a.deviation.as_ref().unwrap().view(),
                alarm: a.alarm.as_ref().unwrap(),
            })
            .collect();
        DiagnoserConfig::default()
            .fit(model().health_feature_names(), &examples)
            .unwrap()
    })
}

/// A model or diagnoser file's JSON without its checksum: a file edited by
/// hand (it is read without the checksum's check, its numbers validated).
pub fn unsealed(text: &str) -> serde_json::Value {
    let mut document: serde_json::Value = serde_json::from_str(text).unwrap();
    document
        .as_object_mut()
        .unwrap()
        .shift_remove("checksum")
        .unwrap();
    document
}
