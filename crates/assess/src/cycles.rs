//! Cyclic logs: a run made of separate cycles (moves, machine cycles), and
//! how its samples are cut into spots.
//!
//! A real log rarely is one uninterrupted run: a test rig or a machine
//! logs each move on its own, time restarting at every move. Gluing the
//! moves end to end would feed the observer a jump at every joint, so a
//! cycle is a *start* in the sense of spec `method.md` section 2: the
//! observer's lags restart at its first sample (values before it repeat
//! it), as at the start of a run.
//!
//! Spots are cut within each cycle: `window` samples each (the paper's
//! rule, [`crate::AssessorConfig::window`]), the samples after a cycle's
//! last whole window left out, or, with
//! [`crate::AssessorConfig::whole_cycles`], each cycle is one spot,
//! whatever its length. A plain run is one cycle: its spots are the
//! paper's, bit for bit.

use std::ops::Range;

use crate::error::{AssessError, Result};

/// The signals of a run to fit or assess, in SI: command, position, the
/// extra channels ([`crate::channels`]) and the cycles' lengths.
#[derive(Debug, Clone, Copy)]
pub struct Recording<'a> {
    /// Command r(k).
    pub r: &'a [f64],
    /// Measured position y(k).
    pub y: &'a [f64],
    /// Extra channels, in the model's order (its channel names), each one
    /// value per sample.
    pub aux: &'a [&'a [f64]],
    /// The cycles' lengths in samples, in order, adding up to the run's
    /// length; empty for a run of one cycle.
    pub cycles: &'a [usize],
    /// What an error calls each cycle (a log's cycle ids: `7`, `'a.csv/3'`),
    /// one per cycle; empty: "cycle i (counting from 0)".
    pub cycle_names: &'a [String],
}

impl<'a> Recording<'a> {
    /// A plain run: one cycle, no extra channel.
    pub fn plain(r: &'a [f64], y: &'a [f64]) -> Self {
        Self {
            r,
            y,
            aux: &[],
            cycles: &[],
            cycle_names: &[],
        }
    }

    /// Cycle `i` as an error names it: by its name, or its index.
    pub fn cycle_name(&self, i: usize) -> String {
        match self.cycle_names.get(i) {
            Some(name) => format!("cycle {name}"),
            None => format!("cycle {i} (counting from 0)"),
        }
    }

    /// Checks the lengths: r, y and every channel alike, cycles of at
    /// least one sample adding up to them.
    pub fn check(&self) -> Result<()> {
        let n = self.r.len();
        if self.y.len() != n {
            return Err(AssessError::Shape {
                what: "signals",
                detail: format!("r has {n} samples, y has {}", self.y.len()),
            });
        }
        if let Some((i, c)) = self.aux.iter().enumerate().find(|(_, c)| c.len() != n) {
            return Err(AssessError::Shape {
                what: "extra channels",
                detail: format!("channel {i} has {} samples, r has {n}", c.len()),
            });
        }
        if let Some(i) = self.cycles.iter().position(|&len| len == 0) {
            return Err(AssessError::Shape {
                what: "cycles",
                detail: format!("cycle {i} has no samples"),
            });
        }
        if !self.cycle_names.is_empty() && self.cycle_names.len() != self.cycles.len().max(1) {
            return Err(AssessError::Shape {
                what: "cycles",
                detail: format!(
                    "{} cycle names for {} cycles",
                    self.cycle_names.len(),
                    self.cycles.len().max(1)
                ),
            });
        }
        let total = self
            .cycles
            .iter()
            .try_fold(0usize, |a, &b| a.checked_add(b));
        if !self.cycles.is_empty() && total != Some(n) {
            return Err(AssessError::Shape {
                what: "cycles",
                detail: format!(
                    "the cycles' lengths add up to {}, the run has {n} samples",
                    total.map_or("more than fits in memory".into(), |t| t.to_string())
                ),
            });
        }
        Ok(())
    }

    /// The cycles as sample ranges, in order.
    pub fn cycle_ranges(&self) -> Vec<Range<usize>> {
        if self.cycles.is_empty() {
            return std::iter::once(0..self.r.len()).collect();
        }
        let mut start = 0;
        self.cycles
            .iter()
            .map(|&len| {
                let range = start..start + len;
                start += len;
                range
            })
            .collect()
    }
}

/// The spots of a run: each a range of samples within one cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The cycles, as sample ranges.
    pub cycles: Vec<Range<usize>>,
    /// The spots, in order: samples, and the index of their cycle.
    pub spots: Vec<(Range<usize>, usize)>,
    /// Samples in no spot (after each cycle's last whole window).
    pub tail_samples: usize,
}

impl Layout {
    /// Spots of `window` samples within each cycle, or each cycle one spot.
    pub fn new(recording: &Recording<'_>, window: usize, whole_cycles: bool) -> Self {
        let cycles = recording.cycle_ranges();
        let mut spots = Vec::new();
        let mut tail_samples = 0;
        for (c, cycle) in cycles.iter().enumerate() {
            if whole_cycles {
                spots.push((cycle.clone(), c));
                continue;
            }
            let whole = cycle.len() / window;
            spots.extend((0..whole).map(|i| {
                let start = cycle.start + i * window;
                (start..start + window, c)
            }));
            tail_samples += cycle.len() - whole * window;
        }
        Self {
            cycles,
            spots,
            tail_samples,
        }
    }

    /// Whether spot i is the first of its cycle.
    pub fn starts_cycle(&self, i: usize) -> bool {
        i == 0 || self.spots[i - 1].1 != self.spots[i].1
    }

    /// The longest spot, samples.
    pub fn longest_spot(&self) -> usize {
        self.spots.iter().map(|(s, _)| s.len()).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plain_run_is_one_cycle_of_the_papers_spots() {
        let r = [0.0; 130];
        let layout = Layout::new(&Recording::plain(&r, &r), 50, false);
        assert_eq!(layout.cycles, vec![0..130]);
        assert_eq!(layout.spots, vec![(0..50, 0), (50..100, 0)]);
        assert_eq!(layout.tail_samples, 30);
    }

    #[test]
    fn spots_stay_within_their_cycle() {
        let r = [0.0; 130];
        let cycles = [60, 70];
        let recording = Recording {
            cycles: &cycles,
            ..Recording::plain(&r, &r)
        };
        recording.check().unwrap();
        let layout = Layout::new(&recording, 50, false);
        assert_eq!(layout.spots, vec![(0..50, 0), (60..110, 1)]);
        assert_eq!(layout.tail_samples, 30);
        assert!(layout.starts_cycle(1));
        let whole = Layout::new(&recording, 50, true);
        assert_eq!(whole.spots, vec![(0..60, 0), (60..130, 1)]);
        assert_eq!((whole.tail_samples, whole.longest_spot()), (0, 70));
    }

    #[test]
    fn lengths_that_do_not_fit_are_errors() {
        let r = [0.0; 10];
        let bad = |cycles: &[usize]| {
            Recording {
                cycles,
                ..Recording::plain(&r, &r)
            }
            .check()
            .unwrap_err()
            .to_string()
        };
        assert!(bad(&[4, 5]).contains("add up to 9"), "{}", bad(&[4, 5]));
        assert!(bad(&[10, 0]).contains("cycle 1 has no samples"));
        let short = [0.0; 9];
        let aux: [&[f64]; 1] = [&short];
        let err = Recording {
            aux: &aux,
            ..Recording::plain(&r, &r)
        }
        .check()
        .unwrap_err();
        assert!(err.to_string().contains("channel 0 has 9"), "{err}");
        let names = ["'a'".to_string()];
        let err = Recording {
            cycles: &[4, 6],
            cycle_names: &names,
            ..Recording::plain(&r, &r)
        }
        .check()
        .unwrap_err();
        assert!(
            err.to_string().contains("1 cycle names for 2 cycles"),
            "{err}"
        );
    }

    #[test]
    fn an_error_names_a_cycle_by_its_name_or_its_index() {
        let r = [0.0; 10];
        let names = ["7".to_string(), "'b.csv/3'".to_string()];
        let named = Recording {
            cycles: &[4, 6],
            cycle_names: &names,
            ..Recording::plain(&r, &r)
        };
        named.check().unwrap();
        assert_eq!(named.cycle_name(1), "cycle 'b.csv/3'");
        let unnamed = Recording {
            cycles: &[4, 6],
            ..Recording::plain(&r, &r)
        };
        assert_eq!(unnamed.cycle_name(1), "cycle 1 (counting from 0)");
    }
}
