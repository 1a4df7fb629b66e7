//! The time base of a logged run: its sample time, read from the time
//! stamps, and the gaps in it. The method assumes uniform sampling (spots
//! of `window` samples, spec section 4); a real log has jitter and gaps.
//! [`Sampling::of`] checks the stamps, [`Sampling::fill`] puts a NaN where
//! a sample is missing, so that a gap makes its spots invalid (as a
//! non-finite sample does) and the spots after it keep their times, and
//! [`decimate`] brings a log to a model's slower sample time.

use crate::error::{AssessError, Result, readable};

/// Missing samples between two time stamps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Index of the first sample after the gap, in the stamps as given.
    pub index: usize,
    /// Time stamp of the last sample before the gap, s.
    pub after: f64,
    /// Samples missing in the gap.
    pub missing: usize,
}

/// The sample time of a log and its gaps.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling {
    /// The sample time, s: the span of the stamps over the samples it
    /// holds (gaps filled), the gaps found with the median step.
    pub sample_time: f64,
    /// The gaps, in time order.
    pub gaps: Vec<Gap>,
    /// Samples once the gaps are filled.
    pub filled_len: usize,
    /// The largest deviation of a step from a whole number of sample
    /// times, in sample times (the logger's jitter, reported).
    pub jitter: f64,
}

/// The most samples a filled log may have (a gap of 1e9 samples is a
/// wrong stamp, not a log).
pub const MAX_FILLED: usize = 1 << 30;

impl Sampling {
    /// Reads the sample time of `t` (s, strictly increasing, at least two
    /// stamps) and its gaps: with the median step as the sample time, a step of k sample times
    /// (k >= 2, within `jitter` sample times) misses k - 1 samples. A step
    /// that is not within `jitter` of a whole number of sample times, or
    /// within `jitter` of none (a stamp between two samples), is an error
    /// naming where.
    pub fn of(t: &[f64], jitter: f64) -> Result<Self> {
        check_jitter(jitter)?;
        if t.len() < 2 {
            return Err(AssessError::TooShort {
                what: "time stamps",
                needed: 2,
                got: t.len(),
            });
        }
        if let Some(i) = t.iter().position(|v| !v.is_finite()) {
            return Err(AssessError::NonFinite {
                what: "time stamps",
                position: format!("sample {i}"),
                value: t[i],
            });
        }
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        if let Some(i) = steps.iter().position(|d| *d <= 0.0) {
            let reason = if steps[i] == 0.0 {
                format!("a duplicate time stamp (sample {i} has the same)")
            } else {
                format!("time runs backwards (sample {i} is at {} s)", t[i])
            };
            return Err(AssessError::OutOfRange {
                what: "time stamp",
                position: format!("sample {}", i + 1),
                value: t[i + 1],
                reason,
            });
        }
        let median = crate::cv::median(&steps)?;
        steps.clear();
        let mut gaps = Vec::new();
        let mut filled_len = 1usize;
        let mut largest = 0.0f64;
        for (i, w) in t.windows(2).enumerate() {
            let steps_here = sample_times_in(w[1] - w[0], median, jitter, || {
                format!("sample {} (t = {} s)", i + 1, w[1])
            })?;
            largest = largest.max(off_grid(w[1] - w[0], median));
            filled_len = filled_len.saturating_add(steps_here);
            if filled_len > MAX_FILLED {
                return Err(AssessError::TooLarge {
                    what: "log with its gaps filled",
                    detail: format!(
                        "more than {MAX_FILLED} samples of {median} s (a gap after t = {} s)",
                        w[0]
                    ),
                });
            }
            if steps_here >= 2 {
                gaps.push(Gap {
                    index: i + 1,
                    after: w[0],
                    missing: steps_here - 1,
                });
            }
        }
        // the whole span over the whole count, to 12 significant digits:
        // the stamps' own rounding (0.00999999999999801 for stamps 0.01
        // apart) goes; formatting is exact, so this is the same everywhere
        let span = (t[t.len() - 1] - t[0]) / (filled_len - 1) as f64;
        let sample_time = format!("{span:.11e}").parse::<f64>().unwrap_or(span);
        Ok(Self {
            sample_time,
            gaps,
            filled_len,
            jitter: largest,
        })
    }

    /// `x` (one value per stamp given to [`Self::of`]) with a NaN for every
    /// missing sample.
    pub fn fill(&self, x: &[f64]) -> Result<Vec<f64>> {
        self.fill_with(x, |_, _| f64::NAN)
    }

    /// The stamps `t` given to [`Self::of`] with the missing ones put in,
    /// one sample time apart after the stamp before the gap.
    pub fn fill_times(&self, t: &[f64]) -> Result<Vec<f64>> {
        self.fill_with(t, |gap, j| gap.after + (j + 1) as f64 * self.sample_time)
    }

    fn fill_with(&self, x: &[f64], missing: impl Fn(&Gap, usize) -> f64) -> Result<Vec<f64>> {
        let given = self.filled_len - self.gaps.iter().map(|g| g.missing).sum::<usize>();
        if x.len() != given {
            return Err(AssessError::Shape {
                what: "signal to fill",
                detail: format!("{} values for {given} time stamps", x.len()),
            });
        }
        let mut out = Vec::with_capacity(self.filled_len);
        let mut from = 0;
        for gap in &self.gaps {
            out.extend_from_slice(&x[from..gap.index]);
            out.extend((0..gap.missing).map(|j| missing(gap, j)));
            from = gap.index;
        }
        out.extend_from_slice(&x[from..]);
        Ok(out)
    }
}

/// How far a stamp may be off its grid, in sample times, by default (the
/// `stream` example's, as `hsa.read_log`'s): an ordinary logger's jitter
/// of a few percent of the sample time is accepted (and reported).
pub const DEFAULT_JITTER: f64 = 0.05;

/// A logger's jitter above this many sample times is reported (by
/// `hsa fit/assess` and the `stream` example), though accepted up to the
/// tolerance.
pub const REPORTED_JITTER: f64 = 0.01;

/// What a step of stamps `ratio` sample times of a model's apart suggests:
/// stamps in milliseconds read as seconds (`ratio` near 1000), or the
/// other way round (near 1/1000); `None` for any other rate.
pub fn rate_hint(ratio: f64) -> Option<&'static str> {
    let near = |target: f64| (ratio / target - 1.0).abs() < 0.05;
    if near(1000.0) {
        Some("the stamps look like milliseconds: read them with time_units='ms' (--time-units ms)")
    } else if near(1e-3) {
        Some(
            "the stamps look like seconds read as milliseconds: read them with time_units='s' (--time-units s)",
        )
    } else {
        None
    }
}

/// How far `step` is from a whole number (at least 1) of `sample_time`s,
/// in sample times.
fn off_grid(step: f64, sample_time: f64) -> f64 {
    let ratio = step / sample_time;
    (ratio - ratio.round().max(1.0)).abs()
}

fn check_jitter(jitter: f64) -> Result<()> {
    if jitter.is_finite() && (0.0..0.5).contains(&jitter) {
        Ok(())
    } else {
        Err(AssessError::setting(
            "jitter",
            jitter,
            "must be in [0, 0.5) sample times",
        ))
    }
}

/// Rounding of decimal time stamps, in sample times: a step of
/// 0.1 s between stamps 0.3 and 0.4 is 1 - 2e-15 sample times of the
/// median step.
const STAMP_ROUNDING: f64 = 1e-9;

/// Sample times in a step of `step` s (1: the next sample; k: k - 1
/// missing; at most [`MAX_FILLED`]) when it is within `jitter` of a whole
/// number of them, else the error naming the stamp at `position`.
fn sample_times_in(
    step: f64,
    sample_time: f64,
    jitter: f64,
    position: impl FnOnce() -> String,
) -> Result<usize> {
    let ratio = step / sample_time;
    let k = ratio.round();
    // stamps written in decimal are off the grid by rounding: jitter 0 is
    // the exact grid to that rounding, not to no error at all
    if !(k >= 1.0 && (ratio - k).abs() <= jitter + STAMP_ROUNDING) {
        return Err(AssessError::OutOfRange {
            what: "time step",
            position: position(),
            value: step,
            reason: format!(
                "{ratio:.3} sample times of {sample_time} s, not a whole number \
                 within the jitter of {jitter}: the log is not uniformly sampled"
            ),
        });
    }
    Ok(if k >= MAX_FILLED as f64 {
        MAX_FILLED
    } else {
        k as usize
    })
}

/// Time stamps checked one at a time against a known sample time (a
/// model's), for a stream of samples: [`Clock::tick`] gives the samples
/// missing before each stamp, so that the caller can push a NaN for each
/// (a gap makes its spots invalid, as [`Sampling::fill`] does for a log).
#[derive(Debug, Clone, PartialEq)]
pub struct Clock {
    sample_time: f64,
    tolerance: f64,
    last: Option<f64>,
    first: Option<f64>,
    jitter: f64,
    /// Sample times from the first stamp to the last, gaps included.
    count: usize,
}

impl Clock {
    /// A clock for stamps `sample_time` s apart, within `jitter` sample
    /// times (in [0, 0.5)).
    pub fn new(sample_time: f64, jitter: f64) -> Result<Self> {
        crate::settings::positive("sample_time", sample_time)?;
        check_jitter(jitter)?;
        Ok(Self {
            sample_time,
            tolerance: jitter,
            last: None,
            first: None,
            jitter: 0.0,
            count: 0,
        })
    }

    /// The first stamp, once one was given.
    pub fn first(&self) -> Option<f64> {
        self.first
    }

    /// The largest deviation of a step from the grid so far, in sample
    /// times (the logger's jitter).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Samples missing between the previous stamp and `t` (0 for the next
    /// sample, and for the first stamp). A stamp that is not finite, not
    /// after the previous one, not a whole number of sample times after it
    /// (within the jitter) or more than [`MAX_FILLED`] of them is an error,
    /// and the clock stays at the previous stamp. So is a stamp that puts
    /// the stamps so far at another rate than the sample time, as a log of
    /// them would be refused (`hsa.logs.same_rate`: the span over the
    /// sample times in it within `max(1e-6, 2 jitter / count)` of the
    /// sample time, the jitter the largest seen): each step within the
    /// jitter, a logger at 0.104 s for a model's 0.1 s drifts off the grid.
    pub fn tick(&mut self, t: f64) -> Result<usize> {
        if !t.is_finite() {
            return Err(AssessError::NonFinite {
                what: "time stamp",
                position: self.position(),
                value: t,
            });
        }
        let Some(last) = self.last else {
            self.last = Some(t);
            self.first = Some(t);
            return Ok(0);
        };
        if t <= last {
            return Err(AssessError::OutOfRange {
                what: "time stamp",
                position: self.position(),
                value: t,
                reason: if t == last {
                    "a duplicate time stamp".to_string()
                } else {
                    "time runs backwards".to_string()
                },
            });
        }
        let steps = sample_times_in(t - last, self.sample_time, self.tolerance, || {
            self.position()
        })
        .map_err(|err| self.with_hint(err, t - last))?;
        if self.first == Some(last) && steps > 1 {
            // a log does not start with a gap: its stamps are at another rate
            let ratio = (t - last) / self.sample_time;
            return Err(self.with_hint(
                AssessError::OutOfRange {
                    what: "time step",
                    position: self.position(),
                    value: t - last,
                    reason: format!(
                        "the first two stamps are {} sample times of {} s apart: the log is \
                         sampled at another rate than the model's",
                        readable(ratio),
                        self.sample_time
                    ),
                },
                t - last,
            ));
        }
        if steps >= MAX_FILLED {
            return Err(AssessError::TooLarge {
                what: "gap",
                detail: format!(
                    "{MAX_FILLED} or more samples of {} s missing before {}",
                    self.sample_time,
                    self.position()
                ),
            });
        }
        let jitter = self.jitter.max(off_grid(t - last, self.sample_time));
        let count = self.count + steps;
        let first = self.first.unwrap_or(last);
        let measured = (t - first) / count as f64;
        let tolerance = (2.0 * jitter / count as f64).max(1e-6);
        if (measured - self.sample_time).abs() > tolerance * measured.max(self.sample_time) {
            return Err(self.with_hint(
                AssessError::OutOfRange {
                    what: "time stamp",
                    position: self.position(),
                    value: t,
                    reason: format!(
                        "the stamps so far are {count} sample times over {} s, {} s each: \
                         the log is sampled at another rate than the model's {} s",
                        readable(t - first),
                        readable(measured),
                        self.sample_time
                    ),
                },
                measured,
            ));
        }
        self.jitter = jitter;
        self.count = count;
        self.last = Some(t);
        Ok(steps - 1)
    }

    /// `err` about a step of `step` s, with what the step's rate suggests.
    fn with_hint(&self, err: AssessError, step: f64) -> AssessError {
        match (err, rate_hint(step / self.sample_time)) {
            (
                AssessError::OutOfRange {
                    what,
                    position,
                    value,
                    reason,
                },
                Some(hint),
            ) => AssessError::OutOfRange {
                what,
                position,
                value,
                reason: format!("{reason}; {hint}"),
            },
            (err, _) => err,
        }
    }

    fn position(&self) -> String {
        match self.last {
            Some(last) => format!("the stamp after t = {last} s"),
            None => "the first stamp".to_string(),
        }
    }
}

/// Taps of the anti-aliasing filter per unit of the decimation factor.
const TAPS_PER_FACTOR: usize = 8;

/// `x` low-pass filtered below the new Nyquist frequency and then every
/// `factor`-th sample kept (starting with the first): a windowed-sinc FIR
/// (Hamming window, 2 * 8 * factor + 1 taps, cut-off at 0.8 of the new
/// Nyquist frequency, unit gain at DC), applied centred so that the output
/// is not delayed, the ends padded with their edge values. A NaN (a gap)
/// makes NaN every output whose filter reaches it.
pub fn decimate(x: &[f64], factor: usize) -> Result<Vec<f64>> {
    if factor == 0 {
        return Err(AssessError::setting("factor", factor, "must be >= 1"));
    }
    if factor == 1 {
        return Ok(x.to_vec());
    }
    let half = TAPS_PER_FACTOR
        .checked_mul(factor)
        .filter(|h| *h <= 1 << 20)
        .ok_or_else(|| AssessError::setting("factor", factor, "must be <= 131072"))?;
    let cutoff = 0.8 / factor as f64; // cycles per input sample x 2 (Nyquist = 1)
    let pi = std::f64::consts::PI;
    let mut taps: Vec<f64> = (0..=2 * half)
        .map(|i| {
            let m = i as f64 - half as f64;
            let sinc = if m == 0.0 {
                cutoff
            } else {
                (pi * cutoff * m).sin() / (pi * m)
            };
            let window = 0.54 - 0.46 * (2.0 * pi * i as f64 / (2 * half) as f64).cos();
            sinc * window
        })
        .collect();
    let gain: f64 = taps.iter().sum();
    taps.iter_mut().for_each(|t| *t /= gain);
    let n = x.len();
    let last = n.saturating_sub(1);
    let out = (0..n)
        .step_by(factor)
        .map(|centre| {
            taps.iter()
                .enumerate()
                .map(|(i, tap)| {
                    let j = (centre + i).saturating_sub(half).min(last);
                    tap * x[j]
                })
                .sum()
        })
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_stamps_have_no_gaps() {
        let t: Vec<f64> = (0..100).map(|k| 5.0 + k as f64 * 0.01).collect();
        let s = Sampling::of(&t, 0.01).unwrap();
        assert!((s.sample_time - 0.01).abs() < 1e-15);
        assert!(s.gaps.is_empty());
        assert_eq!(s.filled_len, 100);
    }

    #[test]
    fn a_gap_is_found_and_filled_with_nans() {
        // samples 10..13 missing
        let t: Vec<f64> = (0..20)
            .filter(|k| !(10..13).contains(k))
            .map(|k| k as f64 * 0.1)
            .collect();
        let x: Vec<f64> = (0..20)
            .filter(|k| !(10..13).contains(k))
            .map(|k| k as f64)
            .collect();
        let s = Sampling::of(&t, 0.01).unwrap();
        assert_eq!(s.gaps.len(), 1);
        assert_eq!(s.gaps[0].index, 10);
        assert_eq!(s.gaps[0].missing, 3);
        assert!((s.gaps[0].after - 0.9).abs() < 1e-12);
        let filled = s.fill(&x).unwrap();
        assert_eq!(filled.len(), 20);
        for (k, v) in filled.iter().enumerate() {
            if (10..13).contains(&k) {
                assert!(v.is_nan());
            } else {
                assert_eq!(*v, k as f64);
            }
        }
        assert!(s.fill(&x[1..]).is_err());
        let times = s.fill_times(&t).unwrap();
        for (k, v) in times.iter().enumerate() {
            assert!((v - k as f64 * 0.1).abs() < 1e-12, "{k}: {v}");
        }
    }

    #[test]
    fn a_clock_counts_the_missing_samples_and_refuses_stamps_off_its_grid() {
        let mut clock = Clock::new(0.1, DEFAULT_JITTER).unwrap();
        assert_eq!(clock.tick(7.0).unwrap(), 0);
        assert_eq!(clock.tick(7.1).unwrap(), 0);
        assert_eq!(clock.tick(7.1 + 0.1005).unwrap(), 0); // jitter 0.005 sample times
        assert_eq!(clock.tick(7.5).unwrap(), 2); // 7.3, 7.4 missing
        // off the grid: an error, and the clock stays at 7.5
        for (t, says) in [
            (7.55, "not a whole number"),
            (7.5, "duplicate"),
            (7.4, "backwards"),
            (f64::NAN, "non-finite"),
            (7.5 + 0.1 * (1u64 << 31) as f64, "too large"),
        ] {
            let err = clock.tick(t).unwrap_err().to_string();
            assert!(
                err.contains(says) && err.contains("after t = 7.5 s"),
                "{t}: {err}"
            );
        }
        assert_eq!(clock.tick(7.6).unwrap(), 0);
        // each step within the jitter, the rate another: 0.104 s drifts
        // off a 0.1 s grid (it ran on for ever); the batch refuses such a
        // log (hsa.logs.same_rate)
        let mut clock = Clock::new(0.1, DEFAULT_JITTER).unwrap();
        let ticks: Vec<_> = (0..20).map(|k| clock.tick(k as f64 * 0.104)).collect();
        let refused = ticks.iter().position(|t| t.is_err()).unwrap();
        assert!(refused <= 3, "{refused}");
        let err = ticks[refused].as_ref().unwrap_err().to_string();
        assert!(err.contains("another rate"), "{err}");
        // a clock within the rounding of the stamps (1e-9 s) runs on
        let mut clock = Clock::new(0.1, DEFAULT_JITTER).unwrap();
        for k in 0..100_000 {
            let t = k as f64 * 0.1 + 1e-9 * ((k * 7919) % 3) as f64;
            assert_eq!(clock.tick(t).unwrap(), 0, "{k}");
        }
        assert!(Clock::new(0.0, 0.01).is_err());
        assert!(Clock::new(0.1, 0.5).is_err());
    }

    #[test]
    fn bad_stamps_are_errors() {
        assert!(Sampling::of(&[0.0], 0.01).is_err());
        assert!(Sampling::of(&[0.0, f64::NAN, 0.2], 0.01).is_err());
        let duplicate = Sampling::of(&[0.0, 0.1, 0.1, 0.2], 0.01).unwrap_err();
        assert!(duplicate.to_string().contains("duplicate"), "{duplicate}");
        assert!(Sampling::of(&[0.0, 0.1, 0.05, 0.2], 0.01).is_err());
        // a stamp half-way between samples
        let t = [0.0, 0.1, 0.2, 0.35, 0.45, 0.55];
        assert!(Sampling::of(&t, 0.01).is_err());
        // jitter within the tolerance is fine
        let t = [0.0, 0.1005, 0.2, 0.2996, 0.4];
        assert!(Sampling::of(&t, 0.01).unwrap().gaps.is_empty());
        assert!(Sampling::of(&[0.0, 0.1, 0.2, 1e12], 0.01).is_err());
        assert!(Sampling::of(&[0.0, 0.1], f64::NAN).is_err());
    }

    #[test]
    fn decimation_keeps_slow_signals_and_removes_fast_ones() {
        let n = 4000;
        let slow: Vec<f64> = (0..n)
            .map(|k| (2.0 * std::f64::consts::PI * 0.002 * k as f64).sin() + 0.5)
            .collect();
        let fast: Vec<f64> = (0..n)
            .map(|k| (std::f64::consts::PI * 0.9 * k as f64).sin())
            .collect();
        let d = decimate(&slow, 10).unwrap();
        assert_eq!(d.len(), 400);
        // away from the ends, the slow sine passes unchanged to 1e-3
        for (i, v) in d.iter().enumerate().skip(20).take(360) {
            assert!(
                (v - slow[10 * i]).abs() < 1e-3,
                "{i}: {v} vs {}",
                slow[10 * i]
            );
        }
        // a tone at 0.9 of the old Nyquist frequency would alias: removed
        let f = decimate(&fast, 10).unwrap();
        assert!(f.iter().skip(20).take(360).all(|v| v.abs() < 1e-2));
        assert_eq!(decimate(&slow, 1).unwrap(), slow);
        assert!(decimate(&slow, 0).is_err());
        let mut gap = slow.clone();
        gap[2000] = f64::NAN;
        let g = decimate(&gap, 10).unwrap();
        assert!(g[200].is_nan() && g[190].is_finite());
    }
}
