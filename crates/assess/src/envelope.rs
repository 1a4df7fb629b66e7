//! The envelope of the training run: the ranges of r and y the model was
//! fitted on. The method's features have no units (AR coefficients of a
//! residual against its threshold), so nothing inside the method notices a
//! log in the wrong unit or an axis that does not move; the envelope does:
//!
//! - a run whose command (or position) spans orders of magnitude more or
//!   less than the training run's is refused, naming the units, before it
//!   is scored ([`Envelope::check_units`]): an SI log read as millimetres
//!   is not a healthy axis;
//! - a spot where the command stands still and the position with it is
//!   [`crate::SpotStatus::Standing`] ([`Envelope::standing`]): without
//!   excitation the observer's residual is measurement noise, and its
//!   features say nothing about the axis (spec `method.md` section 2: the
//!   method watches how the axis follows its command).

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};

/// A run's command spanning more than this many times the training run's
/// (or less than its inverse) is in another unit.
pub const UNITS_RATIO: f64 = 100.0;

/// A spot whose command spans at most this fraction of the training
/// command's span stands still...
pub const STANDING_COMMAND: f64 = 1e-3;

/// ... if its position spans at most this fraction of the training
/// position's span (a position that moves while the command stands is
/// assessed: a drift is a fault to see).
pub const STANDING_POSITION: f64 = 0.05;

/// The smallest and largest command and position of the training run, SI.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// [min, max] of r, m.
    pub r: [f64; 2],
    /// [min, max] of y, m.
    pub y: [f64; 2],
}

/// The range of no sample.
pub(crate) const EMPTY: [f64; 2] = [f64::INFINITY, f64::NEG_INFINITY];

/// Widens `range` to hold `value`.
pub(crate) fn widen(range: &mut [f64; 2], value: f64) {
    range[0] = range[0].min(value);
    range[1] = range[1].max(value);
}

/// [min, max] of the finite values of `x` ([`EMPTY`] if none).
fn range(x: &[f64]) -> [f64; 2] {
    let mut out = EMPTY;
    for v in x.iter().filter(|v| v.is_finite()) {
        widen(&mut out, *v);
    }
    out
}

/// Whether a span `given` is more than [`UNITS_RATIO`] times a `trained`
/// one (never, for a training run that did not move).
fn too_wide(trained: f64, given: f64) -> bool {
    trained > 0.0 && given / trained > UNITS_RATIO
}

/// max - min, 0 for an empty range.
pub(crate) fn span([lo, hi]: [f64; 2]) -> f64 {
    if hi >= lo { hi - lo } else { 0.0 }
}

impl Envelope {
    /// The envelope of a training run; an error if its command never
    /// moves (no spot could be assessed against it).
    pub fn of(r: &[f64], y: &[f64]) -> Result<Self> {
        let envelope = Self {
            r: range(r),
            y: range(y),
        };
        if span(envelope.r) <= 0.0 {
            return Err(AssessError::OutOfRange {
                what: "command r",
                position: "the training run".into(),
                value: envelope.r[0],
                reason: "it never changes: the method learns how the axis follows a moving \
                         command; fit on a run where the axis moves"
                    .into(),
            });
        }
        Ok(envelope)
    }

    /// Refuses a run whose command spans more than [`UNITS_RATIO`] times
    /// the training command's span or less than its inverse, or whose
    /// position spans more than [`UNITS_RATIO`] times the training
    /// position's. A command that never moves passes (its spots are
    /// standing).
    pub fn check_units(&self, r: &[f64], y: &[f64]) -> Result<()> {
        for (what, trained, given, low) in [
            (
                "the span of the command r",
                span(self.r),
                span(range(r)),
                true,
            ),
            (
                "the span of the position y",
                span(self.y),
                span(range(y)),
                false,
            ),
        ] {
            if trained <= 0.0 || given <= 0.0 {
                continue;
            }
            let ratio = given / trained;
            if too_wide(trained, given) || (low && ratio < 1.0 / UNITS_RATIO) {
                return Err(AssessError::OutOfRange {
                    what,
                    position: "the run".into(),
                    value: given,
                    reason: format!(
                        "{ratio:.3e} times the {trained:.4e} m of the run the model was fitted \
                         on: are r and y in the unit the model was fitted in? (hsa.read_log \
                         units=, hsa fit/assess --units) A glitch of one sample so far out \
                         makes the run's span too; the stream (hsa.Stream) counts it as a bad \
                         sample of its spot"
                    ),
                });
            }
        }
        Ok(())
    }

    /// Whether samples spanning `r` and `y` (ranges, SI) stay within
    /// [`UNITS_RATIO`] times the training spans. The stream, which cannot
    /// refuse a run, counts a sample that would take its spot beyond a bad
    /// sample (a glitch of the bus, or another unit): the run holding that
    /// spot spans at least as much, and [`Self::check_units`] would refuse
    /// it.
    pub fn holds(&self, r: [f64; 2], y: [f64; 2]) -> bool {
        !too_wide(span(self.r), span(r)) && !too_wide(span(self.y), span(y))
    }

    /// Whether a spot whose command spans `r_span` and position `y_span`
    /// (m) stands still: [`STANDING_COMMAND`] and [`STANDING_POSITION`] of
    /// the training spans.
    pub fn standing(&self, r_span: f64, y_span: f64) -> bool {
        r_span <= STANDING_COMMAND * span(self.r) && y_span <= STANDING_POSITION * span(self.y)
    }

    /// [`Self::standing`] of the samples of a spot.
    pub fn standing_spot(&self, r: &[f64], y: &[f64]) -> bool {
        self.standing(span(range(r)), span(range(y)))
    }

    /// Checks that the ranges are finite and ordered.
    pub fn validate(&self) -> Result<()> {
        for (what, [lo, hi]) in [("r", self.r), ("y", self.y)] {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(AssessError::ModelFile(format!(
                    "envelope: the range of {what} [{lo}, {hi}] is not a finite interval"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_compares_spans_as_check_units_does() {
        let e = Envelope {
            r: [-0.1, 0.1],
            y: [2.0, 2.0], // a position that never moved: no limit, as in check_units
        };
        assert!(e.holds([-0.1, 0.1], [2.0, 2.0]));
        assert!(e.holds([30.0, 50.0], [-1e9, 1e9])); // 100 spans, anywhere
        assert!(!e.holds([30.0, 50.1], [2.0, 2.0]));
        assert!(e.check_units(&[0.0, 20.0], &[-1e9, 1e9]).is_ok());
        assert!(e.check_units(&[0.0, 20.1], &[2.0]).is_err());
        assert!(e.holds(EMPTY, EMPTY));
    }

    #[test]
    fn another_unit_is_refused_and_a_still_spot_stands() {
        let r: Vec<f64> = (0..100).map(|k| 0.1 * (k as f64 * 0.1).sin()).collect();
        let e = Envelope::of(&r, &r).unwrap();
        assert!(e.check_units(&r, &r).is_ok());
        let mm: Vec<f64> = r.iter().map(|v| v * 1e3).collect();
        let err = e.check_units(&mm, &mm).unwrap_err().to_string();
        assert!(
            err.contains("--units") && err.contains("command r"),
            "{err}"
        );
        let tiny: Vec<f64> = r.iter().map(|v| v * 1e-3).collect();
        assert!(e.check_units(&tiny, &tiny).is_err());
        // a still command passes the check; its spots stand
        let still = vec![0.02; 100];
        assert!(e.check_units(&still, &still).is_ok());
        assert!(e.standing_spot(&still, &still));
        let noisy: Vec<f64> = (0..100).map(|k| 0.02 + 1e-4 * (k % 3) as f64).collect();
        assert!(e.standing_spot(&still, &noisy));
        // the position drifting while the command stands is assessed
        let drift: Vec<f64> = (0..100).map(|k| 0.02 + 2e-4 * k as f64).collect();
        assert!(!e.standing_spot(&still, &drift));
        assert!(!e.standing_spot(&r[..20], &r[..20]));
        assert!(Envelope::of(&still, &r).is_err());
    }
}
