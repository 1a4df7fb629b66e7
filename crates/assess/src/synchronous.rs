//! Synchronous averaging of a model of whole cycles (beyond the paper).
//!
//! When every cycle is the same move (a test rig's trapezoid, a machine's
//! working cycle), the observer's residual repeats from cycle to cycle:
//! what the observer does not model of that move (a friction the RBF
//! network smooths over, a resonance, the current's ripple at the screw's
//! turning frequency) comes back at the same sample of every cycle. That
//! repeating part is the healthy axis's, and it hides a fault's change in
//! the spread of the features. The field's answer for cyclic machines is
//! the time-synchronous average (Braun 1975, *The extraction of periodic
//! waveforms by time domain averaging*; McFadden 1987): the average, sample
//! by sample from the cycle's start, of the healthy cycles' residuals.
//!
//! A model of whole cycles whose training cycles are all the same move (the
//! same length, the same command to [`SynchronousAverage::tolerance`])
//! keeps that average of the position residual and of each channel's
//! residual, and measures every cycle against it: sample k of a cycle's
//! residual becomes `eps(k) - avg(k)`, and every feature of the spot (the
//! paper's AR coefficients, the severity, each channel's features) is
//! computed on that synchronous residual. The threshold is the paper's.
//! A training cycle is measured against the average of the *other*
//! training cycles, `eps_i - (n avg - eps_i) / (n - 1)`, so that its
//! features are out of sample as a new cycle's are (against the average of
//! all n, its deviation would be smaller by the factor (n - 1) / n).
//!
//! A cycle that is not the training move (another length, another
//! command) cannot be measured against the average: its spot is
//! degenerate, or an error when assessing strictly. Setting
//! `synchronous = false` fits the model without the average.

use serde::{Deserialize, Serialize};

use crate::cycles::{Layout, Recording};
use crate::error::{AssessError, Result};
use crate::features::Signals;

/// How close two cycles' commands must be, sample by sample, to be the
/// same move: this share of the training command's range (a logged set
/// point repeats to its rounding; a different move differs by far more).
pub const COMMAND_TOLERANCE: f64 = 1e-6;

/// The healthy cycle's average residuals.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynchronousAverage {
    /// The training cycles' command r(k) (their average), SI.
    pub command: Vec<f64>,
    /// The largest difference from `command` at any sample for a cycle to
    /// be the same move ([`COMMAND_TOLERANCE`] of its range), SI.
    pub tolerance: f64,
    /// The training cycles averaged.
    pub cycles: usize,
    /// The average position residual per sample of the cycle, output units.
    pub residual: Vec<f64>,
    /// Each extra channel's average residual, in the model's order.
    pub channels: Vec<Vec<f64>>,
}

impl SynchronousAverage {
    /// The average of the training cycles' residuals in `signals`, if
    /// there are at least two cycles and all are the same move; otherwise
    /// why not, in the user's terms (the model then goes without).
    #[cfg(feature = "train")]
    pub(crate) fn fit(
        recording: &Recording<'_>,
        layout: &Layout,
        signals: &Signals,
    ) -> std::result::Result<Self, String> {
        let cycles = &layout.cycles;
        if cycles.len() < 2 {
            return Err("the training run has one cycle".into());
        }
        let length = cycles[0].len();
        if let Some(i) = cycles.iter().position(|c| c.len() != length) {
            return Err(format!(
                "training {} has {} samples, {} {length}",
                recording.cycle_name(i),
                cycles[i].len(),
                recording.cycle_name(0)
            ));
        }
        let n = cycles.len() as f64;
        let average = |values: &[f64]| -> Vec<f64> {
            let mut sum = vec![0.0; length];
            for cycle in cycles {
                for (s, v) in sum.iter_mut().zip(&values[cycle.clone()]) {
                    *s += v;
                }
            }
            sum.iter().map(|s| s / n).collect()
        };
        let command = average(recording.r);
        let range = range(&command);
        let tolerance = COMMAND_TOLERANCE * (range.1 - range.0);
        if let Some(i) = cycles
            .iter()
            .position(|c| deviation(&recording.r[c.clone()], &command) > tolerance)
        {
            return Err(format!(
                "the command of training {} differs from the training cycles' average command \
                 by {} of its range",
                recording.cycle_name(i),
                share(deviation(&recording.r[cycles[i].clone()], &command), range)
            ));
        }
        Ok(Self {
            tolerance,
            cycles: cycles.len(),
            residual: average(&signals.residual),
            channels: signals.channels.iter().map(|c| average(c)).collect(),
            command,
        })
    }

    /// Measures each training cycle of `signals` against the average of
    /// the other training cycles (the module's notes).
    #[cfg(feature = "train")]
    pub(crate) fn subtract_from_training(&self, layout: &Layout, signals: &mut Signals) {
        let n = self.cycles as f64;
        self.each_residual(signals, |values, average| {
            for cycle in &layout.cycles {
                for (v, a) in values[cycle.clone()].iter_mut().zip(average) {
                    *v -= (n * a - *v) / (n - 1.0);
                }
            }
        });
    }

    /// Measures every cycle of `signals` that is the training move against
    /// the average; per cycle, whether it was (a cycle that is not keeps
    /// its residuals, and its spot is not assessed).
    pub(crate) fn subtract(
        &self,
        recording: &Recording<'_>,
        layout: &Layout,
        signals: &mut Signals,
    ) -> Vec<bool> {
        layout
            .cycles
            .iter()
            .map(|cycle| {
                let same = self.is_same_move(&recording.r[cycle.clone()]);
                if same {
                    self.each_residual(signals, |values, average| {
                        for (v, a) in values[cycle.clone()].iter_mut().zip(average) {
                            *v -= a;
                        }
                    });
                }
                same
            })
            .collect()
    }

    /// `apply(residual, its average)` to the position's residual and to
    /// each channel's.
    fn each_residual(&self, signals: &mut Signals, mut apply: impl FnMut(&mut [f64], &[f64])) {
        apply(&mut signals.residual, &self.residual);
        for (values, average) in signals.channels.iter_mut().zip(&self.channels) {
            apply(values, average);
        }
    }

    /// Whether a cycle's command `r` is the training move: its length, and
    /// every sample within `tolerance` (a non-finite sample is not).
    pub fn is_same_move(&self, r: &[f64]) -> bool {
        r.len() == self.command.len() && deviation(r, &self.command) <= self.tolerance
    }

    /// Why `cycle` (as [`Recording::cycle_name`] calls it; command `r`)
    /// is not the training move, for an error.
    pub fn mismatch(&self, cycle: &str, r: &[f64]) -> AssessError {
        let what = if r.len() != self.command.len() {
            format!(
                "it has {} samples, the training move {}",
                r.len(),
                self.command.len()
            )
        } else {
            format!(
                "its command differs from the training move's by {} of the move's range \
                 (more than {COMMAND_TOLERANCE:e})",
                share(deviation(r, &self.command), range(&self.command))
            )
        };
        AssessError::Shape {
            what: "cycle",
            detail: format!(
                "{cycle} is not the training move: {what}. This model \
                 measures each cycle against the training cycles' average, so a cycle cut short \
                 or another move cannot be assessed; fit with synchronous=False (hsa fit \
                 --no-synchronous) for cycles of different moves"
            ),
        }
    }

    /// Checks an average read from a model file against the model's
    /// channels: an error names the part that is wrong.
    pub fn validate(&self, channels: usize) -> Result<()> {
        let bad = |what: String| Err(AssessError::ModelFile(format!("synchronous: {what}")));
        let length = self.command.len();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if length == 0 || !finite(&self.command) {
            return bad("`command` must be a non-empty list of finite numbers".into());
        }
        if self.cycles < 2 {
            return bad(format!("`cycles` is {}, at least 2", self.cycles));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return bad(format!(
                "`tolerance` {} is not finite and >= 0",
                self.tolerance
            ));
        }
        if self.residual.len() != length || !finite(&self.residual) {
            return bad(format!(
                "`residual` has {} values, `command` {length}: one finite value per sample",
                self.residual.len()
            ));
        }
        if self.channels.len() != channels {
            return bad(format!(
                "`channels` has {} averages for the model's {channels} channels",
                self.channels.len()
            ));
        }
        if let Some(c) = self
            .channels
            .iter()
            .position(|c| c.len() != length || !finite(c))
        {
            return bad(format!(
                "`channels[{c}]` has {} values, `command` {length}: one finite value per sample",
                self.channels[c].len()
            ));
        }
        Ok(())
    }
}

/// The lowest and the highest of `values`.
fn range(values: &[f64]) -> (f64, f64) {
    values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        })
}

/// A difference as a share of `range` (low, high), for messages.
fn share(difference: f64, range: (f64, f64)) -> String {
    let width = range.1 - range.0;
    if width > 0.0 && difference.is_finite() {
        format!("{:.3}", difference / width)
    } else {
        format!("{difference:e} (SI)")
    }
}

/// The largest difference between `r` and `command`, sample by sample
/// (infinite if a sample is not finite).
fn deviation(r: &[f64], command: &[f64]) -> f64 {
    r.iter().zip(command).fold(0.0_f64, |m, (a, b)| {
        let d = (a - b).abs();
        if d.is_nan() { f64::INFINITY } else { m.max(d) }
    })
}

#[cfg(all(test, feature = "train"))]
mod tests {
    use super::*;

    fn signals(residual: Vec<f64>) -> Signals {
        let n = residual.len();
        Signals {
            residual,
            threshold: vec![1.0; n],
            channels: vec![],
        }
    }

    #[test]
    fn a_training_cycle_is_measured_against_the_others() {
        let r = [0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 1.0, 2.0];
        let cycles = [3, 3, 3];
        let recording = Recording {
            cycles: &cycles,
            ..Recording::plain(&r, &r)
        };
        let layout = Layout::new(&recording, 50, true);
        let mut s = signals(vec![1.0, 2.0, 3.0, 3.0, 2.0, 1.0, 2.0, 2.0, 8.0]);
        let average = SynchronousAverage::fit(&recording, &layout, &s).unwrap();
        assert_eq!(average.residual, vec![2.0, 2.0, 4.0]);
        assert_eq!(average.tolerance, 2e-6);
        average.subtract_from_training(&layout, &mut s);
        // cycle 0 against the mean of cycles 1 and 2: [2.5, 2, 4.5]
        assert_eq!(&s.residual[..3], &[-1.5, 0.0, -1.5]);
        assert_eq!(&s.residual[6..], &[0.0, 0.0, 6.0]);
        // a new cycle against the average of all three
        let mut new = signals(vec![2.0, 2.0, 2.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0]);
        let r2 = [0.0, 1.0, 2.0, 0.0, 1.0, 2.5, 0.0, 1.0, 2.0];
        let recording = Recording {
            cycles: &cycles,
            ..Recording::plain(&r2, &r2)
        };
        let matched = average.subtract(&recording, &layout, &mut new);
        assert_eq!(matched, vec![true, false, true]);
        assert_eq!(&new.residual[..6], &[0.0, 0.0, -2.0, 9.0, 9.0, 9.0]);
    }

    #[test]
    fn cycles_of_different_moves_have_no_average() {
        let r = [0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 0.5];
        let s = signals(vec![0.0; 7]);
        let average = |cycles: &[usize]| {
            let recording = Recording {
                cycles,
                ..Recording::plain(&r[..cycles.iter().sum::<usize>()], &r)
            };
            SynchronousAverage::fit(&recording, &Layout::new(&recording, 50, true), &s)
        };
        assert!(average(&[3, 3]).is_ok());
        let err = average(&[3, 4]).unwrap_err();
        assert!(
            err.contains("cycle 1 (counting from 0) has 4 samples"),
            "{err}"
        );
        assert!(average(&[3]).unwrap_err().contains("one cycle"));
        let other = [0.0, 1.0, 2.0, 0.0, 1.0, 2.1];
        let recording = Recording {
            cycles: &[3, 3],
            ..Recording::plain(&other, &other)
        };
        let err = SynchronousAverage::fit(&recording, &Layout::new(&recording, 50, true), &s)
            .unwrap_err();
        assert!(
            err.contains("cycle 0 (counting from 0) differs from the training cycles' average command by 0.024"),
            "{err}"
        );
    }
}
