//! The whole method (spec `method.md` sections 2-7; the paper's Fig. 4):
//! an RBF observer gives the residual, a second RBF network the adaptive
//! threshold, Burg AR coefficients of both per spot give the features, the
//! Mahalanobis space of the normal run gives a distance per spot, and
//! Eq. 17 turns it into a confidence value.

#[cfg(feature = "train")]
use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use crate::channels::{self, Channel};
use crate::cv;
use crate::cycles::{Layout, Recording};
use crate::diagnosis::Whitening;
use crate::envelope::Envelope;
use crate::error::{AssessError, Result, check_finite};
#[cfg(feature = "train")]
use crate::features::threshold_inputs;
use crate::features::{Signals, SpotFeatures};
use crate::health::{ArFeature, HealthModel};
use crate::matrix::Matrix;
use crate::mts::MahalanobisSpace;
use crate::rbf::RbfNetwork;
pub use crate::settings::{AssessorConfig, MAX_LAGS, MAX_SAMPLE_TIME, MAX_WINDOW};
use crate::spot::SpotStatus;
use crate::synchronous::SynchronousAverage;

/// The fitted method: plain data, immutable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assessor {
    /// The settings it was fitted with.
    pub config: AssessorConfig,
    /// First network: y(k) from the NARX regressors (Eq. 2).
    pub observer: RbfNetwork,
    /// Second network: |eps0| + beta from [r(k), yhat(k)] (Eq. 7).
    pub threshold: RbfNetwork,
    /// Mahalanobis space of the training spots (Eqs. 10-14).
    pub space: MahalanobisSpace,
    /// Shape a of Eq. 17.
    pub shape: f64,
    /// Severity, health and alarm calibration ([`crate::health`]); `None`
    /// in a version-1 model file, which gives the paper's outputs only.
    pub health: Option<HealthModel>,
    /// The extra channels' observers ([`crate::channels`]), in the order
    /// their features follow the paper's.
    #[serde(default)]
    pub channels: Vec<Channel>,
    /// The ranges of r and y of the training run ([`crate::envelope`]):
    /// a run in another unit is refused, a spot where the axis stands
    /// still is not scored. `None` in a model file of version 1 or 2.
    #[serde(default)]
    pub envelope: Option<Envelope>,
    /// The healthy cycle's average residuals ([`crate::synchronous`]): a
    /// model of whole cycles, all the same move; `None` otherwise.
    #[serde(default)]
    pub synchronous: Option<SynchronousAverage>,
}

/// The result of assessing one run.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// eps(k) = y(k) - yhat(k) in output units (Eq. 6), one per sample;
    /// in a synchronous model, less the healthy cycle's average
    /// ([`crate::synchronous`]): the residual the features are made of.
    pub residual: Vec<f64>,
    /// The adaptive threshold in output units, one per sample.
    pub threshold: Vec<f64>,
    /// Per spot: phi(residual window) - phi(threshold window) (p), then
    /// each channel's features (spots x features).
    pub features: Matrix,
    /// Scaled Mahalanobis distance per spot.
    pub md: Vec<f64>,
    /// Confidence value per spot (Eq. 17).
    pub cv: Vec<f64>,
    /// Time of each spot's first sample from the start of its cycle, s.
    pub spot_time: Vec<f64>,
    /// The cycle of each spot (its index in the run's cycles; 0 for a
    /// plain run).
    pub cycle: Vec<usize>,
    /// Each extra channel's residual ([`crate::channels`]), one per sample.
    pub channel_residuals: Vec<Vec<f64>>,
    /// Per-feature terms of each spot's MD (spots x features, named by
    /// [`Assessor::feature_names`]).
    pub contributions: Matrix,
    /// What each spot gave.
    pub status: Vec<SpotStatus>,
    /// Non-finite samples in each spot.
    pub bad_samples: Vec<usize>,
    /// Severity per spot, dB ([`crate::health::severity`]; NaN if not
    /// assessed). The first spot after a start leaves out its settling
    /// samples.
    pub severity: Vec<f64>,
    /// Health per spot in [0, 1] (NaN if not assessed); `None` without a
    /// health calibration (a version-1 model).
    pub health: Option<Vec<f64>>,
    /// Alarm per spot (false if not assessed); `None` without a calibration.
    pub alarm: Option<Vec<bool>>,
    /// Per spot, the deviation of its health input from the training spots
    /// ([`crate::diagnosis::Whitening`]: its length is the distance D of
    /// the health index), spots x health features; NaN where the spot has
    /// no health, `None` without a calibration.
    pub deviation: Option<Matrix>,
    /// Samples after the last whole spot of each cycle: too few for a
    /// spot, not assessed (their residual and threshold are computed).
    pub tail_samples: usize,
}

/// A fitted assessor and the assessment of its own training run.
#[derive(Debug, Clone)]
pub struct Fitted {
    pub assessor: Assessor,
    pub training: Assessment,
    /// Why the model has no synchronous average though its settings ask
    /// for one (a model of whole cycles with `synchronous`): its training
    /// cycles are not all one move ([`crate::synchronous`]).
    pub not_synchronous: Option<String>,
}

impl AssessorConfig {
    /// Fits the method on a normal run (r, y in SI).
    #[cfg(feature = "train")]
    pub fn fit(&self, r: &[f64], y: &[f64]) -> Result<Fitted> {
        self.fit_with(r, y, &mut |_| ControlFlow::Continue(()))
    }

    /// [`Self::fit`] with a monitor called after every neuron of either
    /// network; a `Break` stops with [`AssessError::Cancelled`].
    #[cfg(feature = "train")]
    pub fn fit_with(
        &self,
        r: &[f64],
        y: &[f64],
        monitor: &mut dyn FnMut(usize) -> ControlFlow<()>,
    ) -> Result<Fitted> {
        self.fit_recording(&Recording::plain(r, y), &[], monitor)
    }

    /// Fits the method on the healthy cycles of `recording`, with an
    /// observer per extra channel (`channel_names`, in the order of
    /// `recording.aux`). Each cycle starts at rest (its lags restart); a
    /// plain run is fitted exactly as [`Self::fit`] fits it.
    #[cfg(feature = "train")]
    pub fn fit_recording(
        &self,
        recording: &Recording<'_>,
        channel_names: &[&str],
        monitor: &mut dyn FnMut(usize) -> ControlFlow<()>,
    ) -> Result<Fitted> {
        self.validate()?;
        recording.check()?;
        let (r, y) = (recording.r, recording.y);
        check_signals(r, y, self.output_scale)?;
        if channel_names.len() != recording.aux.len() {
            return Err(AssessError::Shape {
                what: "extra channels",
                detail: format!(
                    "{} names for {} channels",
                    channel_names.len(),
                    recording.aux.len()
                ),
            });
        }
        let layout = Layout::new(recording, self.window, self.whole_cycles);
        if layout.cycles.len() == 1 && !self.whole_cycles && r.len() < self.samples_needed() {
            return Err(AssessError::TooShort {
                what: "training run (samples for order + 1 spots of `window` samples)",
                needed: self.samples_needed(),
                got: r.len(),
            });
        }
        // after the length check: an empty run is too short, not constant
        let envelope = Envelope::of(r, y)?;
        let features =
            self.order + channels::features_per_channel(self.order) * channel_names.len();
        if layout.spots.len() < features + 1 {
            return Err(AssessError::TooShort {
                what: "training run (spots for the Mahalanobis space: features + 1)",
                needed: features + 1,
                got: layout.spots.len(),
            });
        }
        if let Some((spot, c)) = layout
            .spots
            .iter()
            .find(|(spot, _)| spot.len() <= self.order + self.settle_samples)
        {
            let needed = self.order + self.settle_samples + 1;
            if self.whole_cycles {
                return Err(AssessError::Shape {
                    what: "training cycles",
                    detail: format!(
                        "training {} has {} samples, too few for an AR model after settling \
                         (order + settle_samples + 1 = {needed})",
                        recording.cycle_name(*c),
                        spot.len()
                    ),
                });
            }
            return Err(AssessError::TooShort {
                what: "a training spot (samples for an AR model after settling)",
                needed,
                got: spot.len(),
            });
        }
        let scale = self.output_scale;
        let x = self.cycle_regressors(r, y, &layout.cycles)?;
        let target = Matrix::column(y.iter().map(|v| v * scale).collect());
        let observer = self.observer_net().fit_with(&x, &target, monitor)?;
        let estimate = observer.predict(&x)?.into_vec();
        let threshold_inputs = threshold_inputs(r, &estimate, scale)?;
        let threshold_target: Vec<f64> = y
            .iter()
            .zip(&estimate)
            .map(|(v, e)| (v * scale - e).abs() + self.beta)
            .collect();
        let threshold = self.threshold_net().fit_with(
            &threshold_inputs,
            &Matrix::column(threshold_target),
            monitor,
        )?;
        let channels = channel_names
            .iter()
            .zip(recording.aux)
            .map(|(name, values)| Channel::fit(self, name, r, y, values, &layout.cycles, monitor))
            .collect::<Result<Vec<Channel>>>()?;
        let mut signals = Signals::empty(r.len(), channels.len());
        for cycle in &layout.cycles {
            signals.compute(
                self,
                &observer,
                &threshold,
                &channels,
                recording,
                cycle.clone(),
            )?;
        }
        let (synchronous, not_synchronous) = if self.synchronous && self.whole_cycles {
            match SynchronousAverage::fit(recording, &layout, &signals) {
                Ok(average) => (Some(average), None),
                Err(why) => (None, Some(why)),
            }
        } else {
            (None, None)
        };
        if let Some(average) = &synchronous {
            average.subtract_from_training(&layout, &mut signals);
        }
        let bad_samples = vec![0; layout.spots.len()];
        let spots = SpotFeatures::compute(
            self,
            &channels,
            Some(&envelope),
            recording,
            &signals,
            &layout,
            bad_samples,
            true,
            ArFeature::FisherZ,
        )?;
        // the spaces are fitted on the spots where the axis moves
        let (features, health_inputs) = spots.assessed()?;
        if features.rows() < features.cols() + 1 {
            return Err(AssessError::TooShort {
                what: "training run (spots where the axis moves, for the Mahalanobis space: \
                       features + 1)",
                needed: features.cols() + 1,
                got: features.rows(),
            });
        }
        let features = &features;
        let space = MahalanobisSpace::fit(features)?;
        let md = (0..features.rows())
            .map(|i| space.distance(features.row(i)))
            .collect::<Result<Vec<f64>>>()?;
        let shape = match self.shape {
            Some(a) => a,
            None => cv::calibrate_shape(&md, self.reference_level)?,
        };
        // The health space has one feature more than the paper's, and its
        // leave-one-out distances need one spot more than a space: a run
        // of features + 1 or + 2 spots (the fewest the paper's space
        // needs) fits the paper's method without a health calibration, as
        // a version-1 model file gives.
        let health = if health_inputs.rows() > health_inputs.cols() + 1 {
            Some(HealthModel::fit(
                &health_inputs,
                self.order,
                self.health_level,
                self.false_alarm_rate,
                self.alarm_confidence,
            )?)
        } else {
            None
        };
        let assessor = Assessor {
            config: self.clone(),
            observer,
            threshold,
            space,
            shape,
            health,
            channels,
            envelope: Some(envelope),
            synchronous,
        };
        let training = assessor.finish(signals, spots, &layout, true)?;
        Ok(Fitted {
            assessor,
            training,
            not_synchronous,
        })
    }

    /// The observer's regressors of every cycle, each starting at rest.
    #[cfg(feature = "train")]
    fn cycle_regressors(
        &self,
        r: &[f64],
        y: &[f64],
        cycles: &[std::ops::Range<usize>],
    ) -> Result<Matrix> {
        if cycles.len() == 1 {
            return self.regressors(r, y);
        }
        let mut data = Vec::new();
        for cycle in cycles {
            let part = self.regressors(&r[cycle.clone()], &y[cycle.clone()])?;
            data.extend_from_slice(part.as_slice());
        }
        Matrix::new(r.len(), self.n_regressors(), data)
    }
}

/// Finite signals whose positions stay finite in output units.
fn check_signals(r: &[f64], y: &[f64], scale: f64) -> Result<()> {
    check_finite("command r", r, |i| format!("sample {i}"))?;
    check_finite("position y", y, |i| format!("sample {i}"))?;
    match y.iter().position(|v| !(v * scale).is_finite()) {
        Some(i) => Err(AssessError::OutOfRange {
            what: "position y",
            position: format!("sample {i}"),
            value: y[i],
            reason: format!("times output_scale = {scale} it overflows (is y in metres?)"),
        }),
        None => Ok(()),
    }
}

impl Assessor {
    /// Assesses a run (r, y in SI), as the stream does: a spot holding
    /// non-finite samples is [`SpotStatus::Invalid`] and the next spot
    /// starts clean, its lags restarting at its first sample; a window
    /// where Burg's recursion breaks down is [`SpotStatus::Degenerate`].
    /// Such spots have NaN features, MD and CV (and NaN residual and
    /// threshold over invalid spots). A trailing partial spot is not
    /// assessed. A run whose command or position spans more than
    /// [`crate::envelope::UNITS_RATIO`] times the training run's (another
    /// unit, or a glitch that far out: the stream counts such a sample as a
    /// bad sample of its spot), or whose positions overflow in output
    /// units, is an error ([`AssessError::OutOfRange`]).
    pub fn assess(&self, r: &[f64], y: &[f64]) -> Result<Assessment> {
        self.assess_recording(&Recording::plain(r, y), false)
    }

    /// [`Self::assess`], but a non-finite sample or a degenerate window is
    /// an error naming where it is.
    pub fn assess_strict(&self, r: &[f64], y: &[f64]) -> Result<Assessment> {
        self.assess_recording(&Recording::plain(r, y), true)
    }

    /// Assesses many runs (r, y pairs), in parallel with the `train`
    /// feature: each result is [`Self::assess`]'s (or
    /// [`Self::assess_strict`]'s) on that run, in the order of `runs`.
    ///
    /// Every thread of the pool is woken at once (`rayon::broadcast`) and
    /// takes the next run in order when it is free: an assessment takes a
    /// fraction of a millisecond, so the wake-ups count (`par_bridge` wakes
    /// the second thread only once the first runs), and a thread that wakes
    /// late simply takes fewer runs (issue 10, 8 runs of 600 s on 2 cores,
    /// 18 blocks of 50 calls each way in turn: the typical call 2.04 ms
    /// against 2.74 ms, the medians of the blocks' medians; the fastest the
    /// same, 1.65 ms). One run, or a pool of one thread, is assessed on the
    /// calling thread.
    pub fn assess_many(&self, runs: &[(&[f64], &[f64])], strict: bool) -> Vec<Result<Assessment>> {
        #[cfg(feature = "train")]
        if runs.len() > 1 && rayon::current_num_threads() > 1 {
            use std::sync::atomic::{AtomicUsize, Ordering};
            let next = AtomicUsize::new(0);
            let mut results: Vec<(usize, Result<Assessment>)> = rayon::broadcast(|_| {
                let mut done = Vec::new();
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some((r, y)) = runs.get(i) else {
                        break done;
                    };
                    done.push((i, self.assess_recording(&Recording::plain(r, y), strict)));
                }
            })
            .into_iter()
            .flatten()
            .collect();
            results.sort_unstable_by_key(|(i, _)| *i);
            return results.into_iter().map(|(_, result)| result).collect();
        }
        runs.iter()
            .map(|(r, y)| self.assess_recording(&Recording::plain(r, y), strict))
            .collect()
    }

    /// Assesses a recording: its cycles (each starting at rest, as a run
    /// does) and the model's extra channels, in the model's order. A plain
    /// recording is [`Self::assess`] (or, `strict`, [`Self::assess_strict`]).
    /// A spot too short for an AR model after settling (a short cycle) is
    /// [`SpotStatus::Degenerate`], or an error if `strict`; in a model with
    /// a synchronous average, a cycle that is not the training move is
    /// [`SpotStatus::Unmatched`] (its residuals stay the observer's), or an
    /// error if `strict`.
    pub fn assess_recording(&self, recording: &Recording<'_>, strict: bool) -> Result<Assessment> {
        recording.check()?;
        let (r, y) = (recording.r, recording.y);
        if recording.aux.len() != self.channels.len() {
            return Err(AssessError::Shape {
                what: "extra channels",
                detail: format!(
                    "the model has {} ({}), the run {}",
                    self.channels.len(),
                    self.channel_names().join(", "),
                    recording.aux.len()
                ),
            });
        }
        if let Some(envelope) = &self.envelope {
            envelope.check_units(r, y)?;
        }
        let config = &self.config;
        let scale = config.output_scale;
        if strict {
            check_signals(r, y, scale)?;
            for (channel, values) in self.channels.iter().zip(recording.aux) {
                check_finite("extra channel", values, |i| {
                    format!("sample {i} of channel {:?}", channel.name)
                })?;
            }
        }
        let layout = Layout::new(recording, config.window, config.whole_cycles);
        if layout.spots.is_empty() {
            return Err(AssessError::TooShort {
                what: "run (samples for one spot)",
                needed: config.window,
                got: r.len(),
            });
        }
        let bad = |k: usize| {
            !(r[k].is_finite()
                && (y[k] * scale).is_finite()
                && recording.aux.iter().all(|c| c[k].is_finite()))
        };
        let bad_samples: Vec<usize> = layout
            .spots
            .iter()
            .map(|(spot, _)| spot.clone().filter(|&k| bad(k)).count())
            .collect();
        // Per cycle, stretches of consecutive valid spots; the cycle's last
        // one runs on into its trailing partial window up to its first bad
        // sample.
        let mut signals = Signals::empty(r.len(), self.channels.len());
        let spots = layout.spots.len();
        let mut i = 0;
        while i < spots {
            if bad_samples[i] > 0 {
                i += 1;
                continue;
            }
            let (start, cycle) = (i, layout.spots[i].1);
            while i < spots && bad_samples[i] == 0 && layout.spots[i].1 == cycle {
                i += 1;
            }
            let mut end = layout.spots[i - 1].0.end;
            if i == spots || layout.spots[i].1 != cycle {
                while end < layout.cycles[cycle].end && !bad(end) {
                    end += 1;
                }
            }
            let stretch = layout.spots[start].0.start..end;
            signals.compute(
                config,
                &self.observer,
                &self.threshold,
                &self.channels,
                recording,
                stretch,
            )?;
        }
        let same_move = match &self.synchronous {
            Some(average) => {
                let same = average.subtract(recording, &layout, &mut signals);
                if let Some(c) = same.iter().position(|s| !s).filter(|_| strict) {
                    return Err(
                        average.mismatch(&recording.cycle_name(c), &r[layout.cycles[c].clone()])
                    );
                }
                same
            }
            None => vec![true; layout.cycles.len()],
        };
        let mut spots = SpotFeatures::compute(
            config,
            &self.channels,
            self.envelope.as_ref(),
            recording,
            &signals,
            &layout,
            bad_samples,
            strict,
            self.health_ar_feature(),
        )?;
        // a cycle that is not the training move has no synchronous residual
        // (`finish` gives a spot not assessed no value)
        for (i, (_, cycle)) in layout.spots.iter().enumerate() {
            if !same_move[*cycle] && spots.status[i] == SpotStatus::Assessed {
                spots.status[i] = SpotStatus::Unmatched;
            }
        }
        self.finish(signals, spots, &layout, strict)
    }

    /// The names of the features of `Assessment::features` and
    /// `contributions`: `phi1 .. phip` (the paper's), then each channel's
    /// ([`channels::feature_names`]).
    pub fn feature_names(&self) -> Vec<String> {
        self.names(ArFeature::Coefficients)
    }

    /// The names of the health features (the columns of
    /// `Assessment::deviation`): the AR features (`z1 .. zp`, Fisher's z of
    /// the reflection coefficients; `phi1 .. phip` for a model of file
    /// version 4 or older), `severity`, then each channel's.
    pub fn health_feature_names(&self) -> Vec<String> {
        let mut names = self.names(self.health_ar_feature());
        names.insert(self.config.order, "severity".into());
        names
    }

    /// How the AR models enter the health inputs ([`ArFeature`]).
    pub(crate) fn health_ar_feature(&self) -> ArFeature {
        self.health
            .as_ref()
            .map_or(ArFeature::FisherZ, |h| h.ar_feature)
    }

    fn names(&self, ar: ArFeature) -> Vec<String> {
        let p = self.config.order;
        (1..=p)
            .map(|i| ar.name(i))
            .chain(
                self.channels
                    .iter()
                    .flat_map(|c| channels::feature_names(&c.name, p, ar)),
            )
            .collect()
    }

    /// The extra channels' names, in order.
    pub fn channel_names(&self) -> Vec<&str> {
        self.channels.iter().map(|c| c.name.as_str()).collect()
    }

    /// MD and CV of every spot with a feature (spec sections 5, 6).
    /// A spot whose distance exceeds the floating-point range is
    /// degenerate (or an error if `strict`), as in the stream.
    fn finish(
        &self,
        signals: Signals,
        mut spots: SpotFeatures,
        layout: &Layout,
        strict: bool,
    ) -> Result<Assessment> {
        let config = &self.config;
        let p = config.order;
        let width = spots.features.cols();
        let n = spots.status.len();
        let mut contributions = vec![f64::NAN; n * width];
        let mut md = vec![f64::NAN; n];
        let mut cv = vec![f64::NAN; n];
        for i in 0..n {
            if spots.status[i] != SpotStatus::Assessed {
                continue;
            }
            let feature = spots.features.row(i);
            let terms = &mut contributions[i * width..(i + 1) * width];
            match self
                .space
                .distance(feature)
                .and_then(|d| self.space.contributions_into(feature, terms).map(|()| d))
            {
                Ok(d) => {
                    md[i] = d;
                    cv[i] = cv::confidence_value(d, self.shape);
                }
                Err(err) if strict => return Err(err),
                Err(_) => {
                    terms.fill(f64::NAN);
                    spots.status[i] = SpotStatus::Degenerate;
                }
            }
        }
        let mut severity = vec![f64::NAN; n];
        let mut health = vec![f64::NAN; n];
        let mut alarm = vec![false; n];
        let k = spots.health_inputs.cols();
        let whitening = self
            .health
            .as_ref()
            .map(|h| Whitening::new(&h.space))
            .transpose()?;
        let mut deviation = vec![f64::NAN; if whitening.is_some() { n * k } else { 0 }];
        let mut z = vec![0.0; k];
        for i in 0..n {
            let input = spots.health_inputs.row(i);
            if spots.status[i] != SpotStatus::Assessed {
                continue;
            }
            if input.iter().any(|v| !v.is_finite()) {
                // no place in the health space (an exactly predictable
                // window: Fisher's z infinite; a power beyond the floating
                // range): no healthy spot is so, so beyond the healthy range
                if self.health.is_some() {
                    (health[i], alarm[i]) = (0.0, true);
                }
                continue;
            }
            severity[i] = input[p];
            if let (Some(model), Some(whitening)) = (&self.health, &whitening) {
                let distance = model.distance(input)?;
                health[i] = model.health_at(distance);
                alarm[i] = model.alarm(input[p], distance);
                whitening.deviation_into(input, &mut z, &mut deviation[i * k..(i + 1) * k]);
            }
        }
        let (health, alarm, deviation) = match self.health {
            Some(_) => (
                Some(health),
                Some(alarm),
                Some(Matrix::new(n, k, deviation)?),
            ),
            None => (None, None, None),
        };
        let features = {
            let mut data = spots.features.into_vec();
            for (i, status) in spots.status.iter().enumerate() {
                if *status != SpotStatus::Assessed {
                    data[i * width..(i + 1) * width].fill(f64::NAN);
                }
            }
            Matrix::new(n, width, data)?
        };
        let spot_time = layout
            .spots
            .iter()
            .map(|(spot, c)| (spot.start - layout.cycles[*c].start) as f64 * config.sample_time)
            .collect();
        Ok(Assessment {
            tail_samples: layout.tail_samples,
            residual: signals.residual,
            threshold: signals.threshold,
            channel_residuals: signals.channels,
            features,
            md,
            cv,
            spot_time,
            cycle: layout.spots.iter().map(|(_, c)| *c).collect(),
            contributions: Matrix::new(n, width, contributions)?,
            status: spots.status,
            bad_samples: spots.bad_samples,
            severity,
            health,
            alarm,
            deviation,
        })
    }

    /// Checks that the parts fit together and every number is usable.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: String| Err(AssessError::ModelFile(what));
        self.config.validate()?;
        self.observer
            .validate("observer", self.config.n_regressors(), 1)?;
        self.threshold.validate("threshold network", 2, 1)?;
        for channel in &self.channels {
            channel.validate(&self.config)?;
        }
        let features = self.config.order
            + channels::features_per_channel(self.config.order) * self.channels.len();
        self.space.validate(features)?;
        if let Some(health) = &self.health {
            health.validate(features + 1)?;
        }
        if let Some(envelope) = &self.envelope {
            envelope.validate()?;
        }
        if let Some(average) = &self.synchronous {
            if !self.config.whole_cycles {
                return bad("synchronous: an average of cycles in a model of windows".into());
            }
            average.validate(self.channels.len())?;
        }
        if !self.shape.is_finite() {
            return bad(format!("shape {} is not finite", self.shape));
        }
        Ok(())
    }
}

#[cfg(all(test, feature = "train"))]
mod tests {
    use super::*;

    /// A synthetic "axis": y follows r through a first-order lag, plus a
    /// deterministic wobble standing in for noise.
    fn run(n: usize, gain: f64) -> (Vec<f64>, Vec<f64>) {
        let r: Vec<f64> = (0..n).map(|k| 0.1 * (k as f64 * 0.0159).sin()).collect();
        let mut y = vec![0.0; n];
        for k in 1..n {
            y[k] = y[k - 1] + gain * (r[k - 1] - y[k - 1]);
        }
        let y = y
            .iter()
            .enumerate()
            .map(|(k, v)| v + 2e-4 * ((k as f64 * 1.7).sin() + (k as f64 * 0.31).cos()))
            .collect();
        (r, y)
    }

    #[test]
    fn training_spots_calibrate_to_the_reference_level() {
        let (r, y) = run(3000, 0.3);
        let fitted = AssessorConfig::default().fit(&r, &y).unwrap();
        let train = &fitted.training;
        assert_eq!(train.cv.len(), 60);
        let n = train.md.len() as f64;
        let mean = train.md.iter().sum::<f64>() / n;
        assert!((mean - (n - 1.0) / n).abs() < 1e-9, "{mean}");
        let median = cv::median(&train.md).unwrap();
        let level = cv::confidence_value(median, fitted.assessor.shape);
        assert!((level - 0.9).abs() < 1e-9);
        assert_eq!(train.spot_time[1], 5.0);
    }

    /// `model`'s file as JSON without its checksum: a file edited by hand
    /// (or one of a version before the checksum, once its version is set).
    fn hand_edited(model: &Assessor) -> serde_json::Value {
        let mut document: serde_json::Value =
            serde_json::from_str(&model.to_json().unwrap()).unwrap();
        document
            .as_object_mut()
            .unwrap()
            .shift_remove("checksum")
            .unwrap();
        document
    }

    #[test]
    fn model_file_round_trips_exactly() {
        let (r, y) = run(2000, 0.3);
        let fitted = AssessorConfig::default().fit(&r, &y).unwrap();
        let text = fitted.assessor.to_json().unwrap();
        let back = Assessor::from_json(&text).unwrap();
        assert_eq!(back, fitted.assessor);
        let (r2, y2) = run(1000, 0.2);
        assert_eq!(
            back.assess(&r2, &y2).unwrap(),
            fitted.assessor.assess(&r2, &y2).unwrap()
        );
        let wrong = text.replace("\"version\": 6", "\"version\": 7");
        assert!(
            Assessor::from_json(&wrong)
                .unwrap_err()
                .to_string()
                .contains("version 7")
        );
        // a digit changed on disk is found by the checksum; edited on
        // purpose (the checksum deleted), the file is read as it is
        let digit = text.find("\n  \"shape\": ").unwrap() + 12; // the top level's: a number
        let mut damaged = text.clone().into_bytes();
        damaged[digit] = if damaged[digit] == b'1' { b'2' } else { b'1' };
        let err = Assessor::from_json(std::str::from_utf8(&damaged).unwrap()).unwrap_err();
        assert!(err.to_string().contains("damaged"), "{err}");
        let mut edited = hand_edited(&fitted.assessor);
        edited["shape"] = 2.5.into();
        assert_eq!(Assessor::from_json(&edited.to_string()).unwrap().shape, 2.5);
        assert!(Assessor::from_json(&text[..text.len() / 2]).is_err());
        // version 2 needs the health calibration
        let mut document = hand_edited(&fitted.assessor);
        let file = document.as_object_mut().unwrap();
        file.remove("health");
        file["version"] = 2.into();
        let err = Assessor::from_json(&document.to_string()).unwrap_err();
        assert!(err.to_string().contains("version 2 needs"), "{err}");
    }

    #[test]
    fn a_model_too_short_for_the_health_calibration_keeps_its_channel_in_its_file() {
        // 10 spots of 200 samples: the paper's space with the channel's
        // features (3 + 5) fits, the health calibration (one feature more,
        // leave-one-out) does not
        let (r, y) = run(2000, 0.3);
        let config = AssessorConfig {
            window: 200,
            ..AssessorConfig::default()
        };
        let model = fit_with_current(&config, &r, &y).assessor;
        assert!(model.health.is_none() && !model.channels.is_empty());
        assert_eq!(model.file_version(), crate::model_file::VERSION);
        let back = Assessor::from_json(&model.to_json().unwrap()).unwrap();
        assert_eq!(back, model);
        // the same without the channel (5 spots) keeps its envelope
        let plain = AssessorConfig {
            window: 400,
            ..config
        }
        .fit(&r, &y)
        .unwrap()
        .assessor;
        assert!(plain.health.is_none() && plain.envelope.is_some());
        let back = Assessor::from_json(&plain.to_json().unwrap()).unwrap();
        assert_eq!(back, plain);
    }

    /// `config` fitted on (r, y) with a "current" channel: the velocity
    /// and a wobble of its own.
    fn fit_with_current(config: &AssessorConfig, r: &[f64], y: &[f64]) -> Fitted {
        let current: Vec<f64> = (0..r.len())
            .map(|k| 50.0 * (y[k] - y[k.saturating_sub(1)]) + 0.01 * (k as f64 * 0.7).sin())
            .collect();
        let aux: [&[f64]; 1] = [&current];
        let recording = Recording {
            aux: &aux,
            ..Recording::plain(r, y)
        };
        config
            .fit_recording(&recording, &["current"], &mut |_| ControlFlow::Continue(()))
            .unwrap()
    }

    #[test]
    fn a_version_1_model_file_gives_the_papers_outputs() {
        let (r, y) = run(2000, 0.3);
        let fitted = AssessorConfig::default().fit(&r, &y).unwrap();
        // a version-1 file as the previous release wrote it
        let mut document: serde_json::Value = hand_edited(&fitted.assessor);
        let file = document.as_object_mut().unwrap();
        let health = file.remove("health").unwrap();
        assert!(file.remove("envelope").is_some());
        file["version"] = 1.into();
        let config = file["config"].as_object_mut().unwrap();
        for key in [
            "kernel_cache_mb",
            "settle_samples",
            "health_level",
            "false_alarm_rate",
            "alarm_confidence",
        ] {
            assert!(config.remove(key).is_some(), "{key}");
        }
        let old = Assessor::from_json(&document.to_string()).unwrap();
        assert!(old.health.is_none());
        // written back as version 1
        assert!(old.to_json().unwrap().contains("\"version\": 1"));
        let (r2, y2) = run(1000, 0.2);
        let (new, old) = (
            fitted.assessor.assess(&r2, &y2).unwrap(),
            old.assess(&r2, &y2).unwrap(),
        );
        assert_eq!((&old.md, &old.cv), (&new.md, &new.cv));
        assert_eq!(old.severity, new.severity);
        assert!(old.health.is_none() && old.alarm.is_none());
        assert!(new.health.is_some() && new.alarm.is_some());
        // a version-1 file has no health calibration
        document
            .as_object_mut()
            .unwrap()
            .insert("health".into(), health);
        let err = Assessor::from_json(&document.to_string()).unwrap_err();
        assert!(err.to_string().contains("health"), "{err}");
    }

    #[test]
    fn a_version_2_model_file_alarms_on_the_upper_severity_limit_alone() {
        let (r, y) = run(2000, 0.3);
        let fitted = AssessorConfig::default().fit(&r, &y).unwrap();
        let mut document: serde_json::Value = hand_edited(&fitted.assessor);
        let file = document.as_object_mut().unwrap();
        file["version"] = 2.into();
        file["health"]
            .as_object_mut()
            .unwrap()
            .remove("ar_feature")
            .unwrap();
        assert!(file.remove("envelope").is_some());
        let config = file["config"].as_object_mut().unwrap();
        config.remove("whole_cycles").unwrap();
        config.remove("channel_goal").unwrap();
        // a version-2 file with the new limits is refused
        assert!(Assessor::from_json(&document.to_string()).is_err());
        let health = document["health"].as_object_mut().unwrap();
        health.remove("distance_limit").unwrap();
        health.remove("severity_low_limit").unwrap();
        let old = Assessor::from_json(&document.to_string()).unwrap();
        assert_eq!(old.file_version(), 2);
        assert!(old.to_json().unwrap().contains("\"version\": 2"));
        // a run far from the training one: the old rule is severity > limit
        let (r2, y2) = run(1000, 0.05);
        let (new, old_result) = (
            fitted.assessor.assess(&r2, &y2).unwrap(),
            old.assess(&r2, &y2).unwrap(),
        );
        assert_eq!(old_result.md, new.md);
        let limit = old.health.as_ref().unwrap().alarm_limit;
        let expected: Vec<bool> = old_result.severity.iter().map(|s| *s > limit).collect();
        assert_eq!(old_result.alarm.unwrap(), expected);
    }

    #[test]
    fn the_health_inputs_are_fisher_z_and_a_version_4_file_keeps_the_coefficients() {
        let (r, y) = run(2000, 0.3);
        let model = AssessorConfig::default().fit(&r, &y).unwrap().assessor;
        let health = model.health.as_ref().unwrap();
        assert_eq!(health.ar_feature, ArFeature::FisherZ);
        assert_eq!(model.health_feature_names(), ["z1", "z2", "z3", "severity"]);
        let (r2, y2) = run(1000, 0.2);
        let a = model.assess(&r2, &y2).unwrap();
        let (w, p) = (model.config.window, model.config.order);
        // spot 2 (nothing settles): atanh k(eps) - atanh k(tau), severity
        let window = 2 * w..3 * w;
        let ke = crate::ar::reflection(&a.residual[window.clone()], p).unwrap();
        let kt = crate::ar::reflection(&a.threshold[window], p).unwrap();
        let mut input: Vec<f64> = ke
            .iter()
            .zip(&kt)
            .map(|(e, t)| e.atanh() - t.atanh())
            .collect();
        input.push(a.severity[2]);
        let expected = health.health(&input).unwrap();
        assert!((a.health.as_ref().unwrap()[2] - expected).abs() < 1e-9);
        // the same file as version 4: the health inputs are the paper's
        // features and the severity, the paper's outputs unchanged
        let mut document: serde_json::Value = hand_edited(&model);
        document["version"] = 4.into();
        let err = Assessor::from_json(&document.to_string()).unwrap_err();
        assert!(
            err.to_string()
                .contains("version-4 file has no \"ar_feature\""),
            "{err}"
        );
        document["health"]
            .as_object_mut()
            .unwrap()
            .remove("ar_feature");
        let old = Assessor::from_json(&document.to_string()).unwrap();
        assert_eq!(old.file_version(), 4);
        assert!(old.to_json().unwrap().contains("\"version\": 4"));
        assert_eq!(
            old.health_feature_names(),
            ["phi1", "phi2", "phi3", "severity"]
        );
        let b = old.assess(&r2, &y2).unwrap();
        assert_eq!((&b.md, &b.cv, &b.severity), (&a.md, &a.cv, &a.severity));
        let mut input: Vec<f64> = b.features.row(2).to_vec();
        input.push(b.severity[2]);
        assert_eq!(
            b.health.as_ref().unwrap()[2],
            health.health(&input).unwrap()
        );
        // and version 5 without it is refused
        document["version"] = 5.into();
        let err = Assessor::from_json(&document.to_string()).unwrap_err();
        assert!(err.to_string().contains("version 5 needs"), "{err}");
    }

    #[test]
    fn too_little_data_says_how_much_is_needed() {
        let (r, y) = run(150, 0.3);
        let err = AssessorConfig::default()
            .fit(&r, &y)
            .unwrap_err()
            .to_string();
        assert!(err.contains("200 needed"), "{err}");
    }

    #[test]
    fn many_assessments_are_each_the_single_one() {
        let (r, y) = run(2000, 0.3);
        let model = AssessorConfig::default().fit(&r, &y).unwrap().assessor;
        let (r2, y2) = run(1000, 0.2);
        let many = model.assess_many(&[(&r2, &y2), (&r, &y)], false);
        assert_eq!(many[0].as_ref().unwrap(), &model.assess(&r2, &y2).unwrap());
        assert_eq!(many[1].as_ref().unwrap(), &model.assess(&r, &y).unwrap());
        // more runs than threads, the later ones shorter (they finish
        // first): the results still come in the order of the list
        let runs: Vec<(Vec<f64>, Vec<f64>)> = [1800, 1200, 1600, 400, 900, 300]
            .iter()
            .enumerate()
            .map(|(i, &n)| run(n, 0.1 + 0.05 * i as f64))
            .collect();
        let pairs: Vec<(&[f64], &[f64])> = runs.iter().map(|(r, y)| (&r[..], &y[..])).collect();
        let many = model.assess_many(&pairs, false);
        assert_eq!(many.len(), pairs.len());
        for (result, (r, y)) in many.iter().zip(&pairs) {
            assert_eq!(result.as_ref().unwrap(), &model.assess(r, y).unwrap());
        }
        // called from inside the pool, on every thread at once (each call
        // waits for all threads, which are running the other calls)
        use rayon::prelude::*;
        let nested: Vec<_> = (0..4 * rayon::current_num_threads())
            .into_par_iter()
            .map(|_| model.assess_many(&pairs, false))
            .collect();
        for many in nested {
            for (result, (r, y)) in many.iter().zip(&pairs) {
                assert_eq!(result.as_ref().unwrap(), &model.assess(r, y).unwrap());
            }
        }
    }

    #[test]
    fn a_cyclic_recording_is_its_cycles_assessed_as_runs() {
        let model = AssessorConfig::default()
            .fit(&run(2000, 0.3).0, &run(2000, 0.3).1)
            .unwrap()
            .assessor;
        let (a, b) = (run(600, 0.25), run(450, 0.2));
        let r = [a.0.clone(), b.0.clone()].concat();
        let y = [a.1.clone(), b.1.clone()].concat();
        let cycles = [600, 450];
        let recording = Recording {
            cycles: &cycles,
            ..Recording::plain(&r, &y)
        };
        let both = model.assess_recording(&recording, false).unwrap();
        let (first, second) = (
            model.assess(&a.0, &a.1).unwrap(),
            model.assess(&b.0, &b.1).unwrap(),
        );
        assert_eq!(both.cycle, [vec![0; 12], vec![1; 9]].concat());
        assert_eq!(both.md, [first.md.clone(), second.md.clone()].concat());
        assert_eq!(both.severity, [first.severity, second.severity].concat());
        assert_eq!(both.spot_time, [first.spot_time, second.spot_time].concat());
        assert_eq!(both.tail_samples, 0);
    }

    #[test]
    fn an_extra_channel_joins_both_spaces() {
        let (r, y) = run(3000, 0.3);
        let fitted = fit_with_current(&AssessorConfig::default(), &r, &y);
        let model = fitted.assessor;
        assert_eq!(model.feature_names().len(), 3 + 5);
        assert_eq!(model.feature_names()[7], "current:level");
        assert_eq!(model.space.n_features(), 8);
        assert_eq!(fitted.training.features.cols(), 8);
        // the in-sample mean MD of the wider space is still (n - 1) / n
        let n = fitted.training.md.len() as f64;
        let mean = fitted.training.md.iter().sum::<f64>() / n;
        assert!((mean - (n - 1.0) / n).abs() < 1e-9, "{mean}");
        // the model file keeps the channel
        let back = Assessor::from_json(&model.to_json().unwrap()).unwrap();
        assert_eq!(back, model);
        assert_eq!(back.file_version(), crate::model_file::VERSION);
        // without the channel, an assessment is an error naming it
        let err = model.assess(&r, &y).unwrap_err().to_string();
        assert!(err.contains("current"), "{err}");
        assert!(model.stream().is_err());
    }

    /// `n` cycles of one move of `len` samples (a half sine out and back),
    /// y through a first-order lag of `gain` from rest, plus a wobble that
    /// repeats at the same sample of every cycle and one that does not.
    fn moves(n: usize, len: usize, gain: f64) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
        let (mut r, mut y) = (Vec::new(), Vec::new());
        for c in 0..n {
            let rc: Vec<f64> = (0..len)
                .map(|k| 0.1 * (std::f64::consts::PI * k as f64 / len as f64).sin())
                .collect();
            let mut yc = vec![0.0; len];
            for k in 1..len {
                yc[k] = yc[k - 1] + gain * (rc[k - 1] - yc[k - 1]);
            }
            for (k, v) in yc.iter_mut().enumerate() {
                let global = (c * len + k) as f64;
                *v += 3e-4 * (k as f64 * 0.9).sin() + 1e-4 * (global * 1.7).sin();
            }
            r.extend(rc);
            y.extend(yc);
        }
        (r, y, vec![len; n])
    }

    /// A model of whole cycles fitted on `training`, with or without the
    /// synchronous average.
    fn fit_moves(training: &Recording<'_>, synchronous: bool) -> Fitted {
        AssessorConfig {
            whole_cycles: true,
            synchronous,
            ..AssessorConfig::default()
        }
        .fit_recording(training, &[], &mut |_| ControlFlow::Continue(()))
        .unwrap()
    }

    #[test]
    fn cycles_of_one_move_are_measured_against_their_synchronous_average() {
        let (r, y, cycles) = moves(25, 200, 0.3);
        let training = Recording {
            cycles: &cycles,
            ..Recording::plain(&r, &y)
        };
        let (with, without) = (fit_moves(&training, true), fit_moves(&training, false));
        let average = with.assessor.synchronous.as_ref().unwrap();
        assert!(without.assessor.synchronous.is_none());
        assert_eq!((average.cycles, average.residual.len()), (25, 200));
        // the networks are the same: only the residual the features see differs
        assert_eq!(with.assessor.observer, without.assessor.observer);
        // a training cycle against the average of the other 24
        let raw = &without.training.residual;
        let others: f64 = (1..25).map(|c| raw[c * 200 + 7]).sum::<f64>() / 24.0;
        assert!((with.training.residual[7] - (raw[7] - others)).abs() < 1e-12);
        // a new run: its residual less the average of all 25, sample by sample
        let (r2, y2, _) = moves(3, 200, 0.25);
        let new = Recording {
            cycles: &cycles[..3],
            ..Recording::plain(&r2, &y2)
        };
        let a = with.assessor.assess_recording(&new, true).unwrap();
        let b = without.assessor.assess_recording(&new, true).unwrap();
        for k in 0..600 {
            assert_eq!(a.residual[k], b.residual[k] - average.residual[k % 200]);
        }
        assert_eq!(a.threshold, b.threshold);
        // on the healthy axis, the synchronous residual loses the repeating
        // wobble (what is left: the wobble that does not repeat, and what
        // the observer makes of it)
        let (r3, y3, _) = moves(3, 200, 0.3);
        let healthy = Recording {
            cycles: &cycles[..3],
            ..Recording::plain(&r3, &y3)
        };
        let power = |m: &Assessor| {
            let e = m.assess_recording(&healthy, true).unwrap().residual;
            e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64
        };
        let (p_with, p_without) = (power(&with.assessor), power(&without.assessor));
        assert!(p_with < 0.5 * p_without, "{p_with} {p_without}");
        // a cycle of another move is not assessed (strictly, an error naming it)
        let mut other = r2.clone();
        other[250] += 1e-3;
        let moved = Recording { r: &other, ..new };
        let c = with.assessor.assess_recording(&moved, false).unwrap();
        assert_eq!(
            c.status,
            [
                SpotStatus::Assessed,
                SpotStatus::Unmatched,
                SpotStatus::Assessed
            ]
        );
        assert!(c.md[1].is_nan() && c.health.as_ref().unwrap()[1].is_nan());
        assert_eq!((c.md[0], c.md[2]), (a.md[0], a.md[2]));
        let err = with.assessor.assess_recording(&moved, true).unwrap_err();
        assert!(err.to_string().contains("cycle 1"), "{err}");
        let short = [200, 199, 200];
        let err = with
            .assessor
            .assess_recording(
                &Recording {
                    cycles: &short,
                    cycle_names: &[],
                    r: &r2[..599],
                    y: &y2[..599],
                    ..new
                },
                true,
            )
            .unwrap_err();
        assert!(
            err.to_string()
                .contains("cycle 1 (counting from 0) is not the training move: it has 199 samples"),
            "{err}"
        );
    }

    #[test]
    fn a_synchronous_model_is_of_the_latest_version_and_an_older_file_has_no_average() {
        let (r, y, cycles) = moves(25, 200, 0.3);
        let training = Recording {
            cycles: &cycles,
            ..Recording::plain(&r, &y)
        };
        let model = fit_moves(&training, true).assessor;
        assert_eq!(model.file_version(), crate::model_file::VERSION);
        let text = model.to_json().unwrap();
        assert_eq!(Assessor::from_json(&text).unwrap(), model);
        let mut document = hand_edited(&model);
        let file = document.as_object_mut().unwrap();
        // an average in a model fitted without one is refused
        file["config"]["synchronous"] = false.into();
        let err = Assessor::from_json(&serde_json::to_string(&file).unwrap()).unwrap_err();
        assert!(err.to_string().contains("`synchronous` false"), "{err}");
        // a version-3 model of whole cycles was fitted without the average
        let average = file.remove("synchronous").unwrap();
        file["version"] = 3.into();
        file["health"]
            .as_object_mut()
            .unwrap()
            .remove("ar_feature")
            .unwrap();
        file["config"]
            .as_object_mut()
            .unwrap()
            .remove("synchronous");
        let old = Assessor::from_json(&serde_json::to_string(&file).unwrap()).unwrap();
        assert!(!old.config.synchronous && old.synchronous.is_none());
        file.insert("synchronous".into(), average);
        let err = Assessor::from_json(&serde_json::to_string(&file).unwrap()).unwrap_err();
        assert!(err.to_string().contains("no synchronous average"), "{err}");
        // a version-3 model of windows reads with the setting's default
        let (r, y) = run(2000, 0.3);
        let plain = AssessorConfig::default().fit(&r, &y).unwrap().assessor;
        let mut document: serde_json::Value = hand_edited(&plain);
        document["version"] = 3.into();
        document["config"]
            .as_object_mut()
            .unwrap()
            .remove("synchronous");
        document["health"]
            .as_object_mut()
            .unwrap()
            .remove("ar_feature")
            .unwrap();
        let mut expected = plain.clone();
        expected.health.as_mut().unwrap().ar_feature = ArFeature::Coefficients;
        assert_eq!(
            Assessor::from_json(&document.to_string()).unwrap(),
            expected
        );
        let off = AssessorConfig {
            synchronous: false,
            ..AssessorConfig::default()
        }
        .fit(&r, &y)
        .unwrap()
        .assessor;
        assert_eq!(Assessor::from_json(&off.to_json().unwrap()).unwrap(), off);
    }

    #[test]
    fn regressors_repeat_the_first_sample() {
        let cfg = AssessorConfig::default();
        let (r, y) = ([1.0, 2.0, 3.0], [10.0, 20.0, 30.0]);
        let mut row = [0.0; 4];
        cfg.regressors_into(&r, &y, 0, &mut row);
        assert_eq!(row, [1.0, 1.0, 10.0, 10.0]);
        cfg.regressors_into(&r, &y, 2, &mut row);
        assert_eq!(row, [3.0, 2.0, 20.0, 10.0]);
    }
}
