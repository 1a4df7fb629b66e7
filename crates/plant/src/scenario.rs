//! Fault schedules and the paper's four tests (Table 12).

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::PlantError;
use crate::params::ParameterChange;

/// A parameter change injected at `time`. It applies at the first
/// integration step whose start time is >= `time`; a sample recorded at
/// exactly that time still shows the old parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    /// Injection time, s.
    pub time: f64,
    /// What changes.
    pub change: ParameterChange,
}

/// The four tests of the paper's Table 12.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scenario {
    /// Test 1: no fault.
    Normal,
    /// Test 2: amplifier gain 50 -> 30 at 200 s (Table 7).
    Amplifier,
    /// Test 3: sensor gain 1 -> 0.75 at 200 s (Table 8).
    Sensor,
    /// Test 4: leakage clearance 1.0, 1.1, 1.2 mm at 150, 300, 450 s (Tables 9-11).
    Leakage,
}

impl Scenario {
    /// All scenarios in the paper's order.
    pub const ALL: [Scenario; 4] = [
        Scenario::Normal,
        Scenario::Amplifier,
        Scenario::Sensor,
        Scenario::Leakage,
    ];
    /// Their names, as accepted by [`FromStr`].
    pub const NAMES: [&'static str; 4] = ["normal", "amplifier", "sensor", "leakage"];

    /// The scenario's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The fault schedule of this test.
    pub fn faults(self) -> Vec<Fault> {
        let at = |time: f64, change: ParameterChange| Fault { time, change };
        match self {
            Scenario::Normal => vec![],
            Scenario::Amplifier => vec![at(
                200.0,
                ParameterChange {
                    amplifier_gain: Some(30.0),
                    ..Default::default()
                },
            )],
            Scenario::Sensor => vec![at(
                200.0,
                ParameterChange {
                    sensor_gain: Some(0.75),
                    ..Default::default()
                },
            )],
            Scenario::Leakage => [(150.0, 1.0e-3), (300.0, 1.1e-3), (450.0, 1.2e-3)]
                .into_iter()
                .map(|(time, clearance)| {
                    at(
                        time,
                        ParameterChange {
                            clearance: Some(clearance),
                            ..Default::default()
                        },
                    )
                })
                .collect(),
        }
    }
}

impl FromStr for Scenario {
    type Err = PlantError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::NAMES
            .iter()
            .position(|name| name.eq_ignore_ascii_case(s))
            .map(|i| Self::ALL[i])
            .ok_or_else(|| PlantError::UnknownScenario(s.to_owned()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in Scenario::ALL {
            assert_eq!(s.name().parse::<Scenario>().unwrap(), s);
        }
        assert!(matches!(
            "leak".parse::<Scenario>(),
            Err(PlantError::UnknownScenario(_))
        ));
    }

    #[test]
    fn table_12_schedules() {
        assert!(Scenario::Normal.faults().is_empty());
        let leak = Scenario::Leakage.faults();
        let times: Vec<f64> = leak.iter().map(|f| f.time).collect();
        assert_eq!(times, vec![150.0, 300.0, 450.0]);
        assert_eq!(leak[2].change.clearance, Some(1.2e-3));
        assert_eq!(Scenario::Sensor.faults()[0].change.sensor_gain, Some(0.75));
        assert_eq!(
            Scenario::Amplifier.faults()[0].change.amplifier_gain,
            Some(30.0)
        );
    }
}
