//! The position command r(t), m.

use serde::{Deserialize, Serialize};

use crate::error::{PlantError, Result};

/// How a sampled command is read between its samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interpolation {
    /// Zero-order hold: the last sample at or before t.
    Hold,
    /// Straight line between neighbouring samples.
    Linear,
}

/// A position command, m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Command {
    /// `amplitude * sin(angular_frequency * t)`; the paper's Eq. 18 is
    /// [`Command::paper`].
    Sine {
        /// Amplitude, m.
        amplitude: f64,
        /// Angular frequency, rad/s.
        angular_frequency: f64,
    },
    /// Samples `values[k]` at `start_time + k * interval`, read with
    /// `interpolation`; before the first and after the last sample the end
    /// values hold.
    Sampled {
        /// The command samples, m.
        values: Vec<f64>,
        /// Time of the first sample, s.
        start_time: f64,
        /// Spacing of the samples, s.
        interval: f64,
        /// Reading between samples.
        interpolation: Interpolation,
    },
}

impl Default for Command {
    fn default() -> Self {
        Self::paper()
    }
}

impl Command {
    /// The amplitude of the paper's command (Eq. 18), m.
    pub const PAPER_AMPLITUDE: f64 = 0.1;
    /// The angular frequency of the paper's command (Eq. 18), rad/s.
    pub const PAPER_ANGULAR_FREQUENCY: f64 = 1.0 / (2.0 * std::f64::consts::PI);

    /// The paper's command, Eq. 18: `r(t) = 0.1 sin(t / (2 pi))` m.
    pub fn paper() -> Self {
        Self::Sine {
            amplitude: Self::PAPER_AMPLITUDE,
            angular_frequency: Self::PAPER_ANGULAR_FREQUENCY,
        }
    }

    /// A sampled command, validated.
    pub fn sampled(
        values: Vec<f64>,
        start_time: f64,
        interval: f64,
        interpolation: Interpolation,
    ) -> Result<Self> {
        let command = Self::Sampled {
            values,
            start_time,
            interval,
            interpolation,
        };
        command.validate()?;
        Ok(command)
    }

    /// Checks that the command gives a finite value at every time.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Sine {
                amplitude,
                angular_frequency,
            } => {
                if !amplitude.is_finite() || !angular_frequency.is_finite() {
                    return Err(PlantError::InvalidCommand(
                        "sine amplitude and frequency must be finite".into(),
                    ));
                }
            }
            Self::Sampled {
                values,
                start_time,
                interval,
                ..
            } => {
                if values.is_empty() {
                    return Err(PlantError::InvalidCommand("no samples".into()));
                }
                if let Some(k) = values.iter().position(|v| !v.is_finite()) {
                    return Err(PlantError::InvalidCommand(format!(
                        "sample {k} is {}",
                        values[k]
                    )));
                }
                if !(start_time.is_finite() && *interval > 0.0 && interval.is_finite()) {
                    return Err(PlantError::InvalidCommand(
                        "start time must be finite and the interval positive".into(),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The command at time t, m (NaN for a sampled command of no samples,
    /// which [`Self::validate`] refuses).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Self::Sine {
                amplitude,
                angular_frequency,
            } => amplitude * hsa_math::sin(angular_frequency * t),
            Self::Sampled {
                values,
                start_time,
                interval,
                interpolation,
            } => {
                let Some(last) = values.len().checked_sub(1) else {
                    return f64::NAN;
                };
                let position = (t - start_time) / interval;
                if position <= 0.0 {
                    return values[0];
                }
                if position >= last as f64 {
                    return values[last];
                }
                let k = position.floor() as usize;
                match interpolation {
                    Interpolation::Hold => values[k],
                    Interpolation::Linear => {
                        let frac = position - k as f64;
                        let (a, b) = (values[k], values[k + 1]);
                        let step = b - a;
                        if step.is_finite() {
                            a + frac * step
                        } else {
                            // neighbours of opposite sign near the float limit
                            (1.0 - frac) * a + frac * b
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_command_has_a_period_of_four_pi_squared() {
        let c = Command::paper();
        let period = 4.0 * std::f64::consts::PI.powi(2);
        assert!(c.at(0.0).abs() < 1e-15);
        assert!((c.at(period / 4.0) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn sampled_hold_and_linear() {
        let v = vec![0.0, 1.0, 3.0];
        let hold = Command::sampled(v.clone(), 0.0, 0.5, Interpolation::Hold).unwrap();
        let lin = Command::sampled(v, 0.0, 0.5, Interpolation::Linear).unwrap();
        assert_eq!(hold.at(0.75), 1.0);
        assert_eq!(lin.at(0.75), 2.0);
        assert_eq!(lin.at(-1.0), 0.0);
        assert_eq!(lin.at(10.0), 3.0);
        assert_eq!(hold.at(1.0), 3.0);
    }

    #[test]
    fn bad_samples_are_rejected() {
        assert!(Command::sampled(vec![], 0.0, 0.1, Interpolation::Hold).is_err());
        let err = Command::sampled(vec![0.0, f64::NAN], 0.0, 0.1, Interpolation::Hold)
            .unwrap_err()
            .to_string();
        assert!(err.contains("sample 1"), "{err}");
        assert!(Command::sampled(vec![0.0], 0.0, 0.0, Interpolation::Hold).is_err());
        // built by hand, not through `sampled`: no command, no panic
        let empty = Command::Sampled {
            values: vec![],
            start_time: 0.0,
            interval: 0.1,
            interpolation: Interpolation::Hold,
        };
        assert!(empty.validate().is_err());
        assert!(empty.at(1.0).is_nan() && empty.at(-1.0).is_nan());
    }
}
