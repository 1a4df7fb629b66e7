//! Sample-by-sample assessment on an edge device (spec `method.md`,
//! "Streaming"): a [`Stream`] made from a fitted [`Assessor`] takes one
//! (r, y) sample at a time and gives one [`Spot`] every `window` samples.
//!
//! All memory is allocated when the stream is created; `push` allocates
//! nothing. On clean data the results equal [`Assessor::assess`] on the
//! same samples exactly.
//!
//! Bad samples do not stop the stream: non-finite ones, positions that
//! overflow in output units, and samples that would take their spot's span
//! of r or y beyond [`crate::envelope::UNITS_RATIO`] times the training
//! run's (a glitch; the batch refuses a run that spans so much,
//! [`crate::envelope::Envelope::holds`]). The spot that contains them
//! is reported as [`SpotOutcome::Invalid`] with the number of bad samples,
//! and the next spot starts clean: its first sample restarts the observer's
//! lags as at the start of a run (values before it repeat it). A spot
//! where the axis stands still is [`SpotOutcome::Standing`], as in the
//! batch. The stream does not see a whole run, so it does not refuse a
//! run in another unit as the batch does
//! ([`crate::envelope::Envelope::check_units`]): only its spots' spans.

use crate::ar::BurgWorkspace;
use crate::cv;
use crate::diagnosis::{Diagnoser, Fault, Whitening};
use crate::envelope::{EMPTY, span, widen};
use crate::error::{AssessError, Result};
use crate::features::{health_input, spot_feature};
use crate::health::ArFeature;
use crate::method::Assessor;
use crate::sampling::Clock;
use crate::spot::SpotStatus;

/// What a spot gave (its [`SpotStatus`] with the values).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SpotOutcome {
    /// Mahalanobis distance and confidence value (Eq. 17), severity (dB),
    /// health and alarm ([`crate::health`]; health and alarm `None`
    /// without a health calibration; severity NaN, health 0 and in alarm
    /// if the health input has no value, as in the batch: an exactly
    /// predictable window, whose Fisher z is infinite).
    Assessed {
        md: f64,
        cv: f64,
        severity: f64,
        health: Option<f64>,
        alarm: Option<bool>,
        /// The fault named by the stream's diagnoser
        /// ([`Stream::with_diagnoser`]): `None` without one, for a spot not
        /// in alarm (unless the diagnoser names every spot) or one without
        /// a direction.
        fault: Option<Fault>,
    },
    /// The spot held bad samples: not finite, overflowing in output
    /// units, or taking the spot's span beyond
    /// [`crate::envelope::Envelope::holds`] (the batch would refuse the
    /// run); no value. A first sample that far from the rest makes the
    /// rest the bad ones.
    Invalid { bad_samples: usize },
    /// A window with zero energy or an exactly predictable one (Burg's
    /// recursion breaks down): no AR model, no value.
    Degenerate,
    /// The axis stood still over the spot ([`crate::envelope`]): nothing
    /// to assess, no value.
    Standing,
}

impl SpotOutcome {
    /// The status without the values.
    pub fn status(&self) -> SpotStatus {
        match self {
            SpotOutcome::Assessed { .. } => SpotStatus::Assessed,
            SpotOutcome::Invalid { .. } => SpotStatus::Invalid,
            SpotOutcome::Degenerate => SpotStatus::Degenerate,
            SpotOutcome::Standing => SpotStatus::Standing,
        }
    }
}

/// One spot of a stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spot {
    /// Spot index, from 0 at the stream's start.
    pub index: usize,
    /// Time of the spot's first sample, s.
    pub time: f64,
    /// The assessment of the spot.
    pub outcome: SpotOutcome,
}

/// A streaming assessor: bounded memory, fixed at creation.
#[derive(Debug, Clone)]
pub struct Stream {
    model: Assessor,
    /// Last `input_lags` commands and `output_lags + 1` positions, newest
    /// first (index 0 is the current sample).
    r_history: Vec<f64>,
    y_history: Vec<f64>,
    /// Whether the lag history holds samples of the current segment.
    primed: bool,
    /// Whether the current spot is the first after a start (of the stream,
    /// or after an invalid spot): it settles for severity and health.
    fresh: bool,
    regressors: Vec<f64>,
    residual: Vec<f64>,
    threshold: Vec<f64>,
    psi: Vec<f64>,
    feature: Vec<f64>,
    health_input: Vec<f64>,
    burg: BurgWorkspace,
    position: usize,
    bad_samples: usize,
    spot: usize,
    /// [min, max] of the spot's clean r and y, for the envelope.
    r_range: [f64; 2],
    y_range: [f64; 2],
    /// The networks' largest centre coordinates (their input scale).
    largest_centers: [f64; 2],
    diagnosis: Option<Diagnosis>,
}

/// A stream's diagnoser and its buffers.
#[derive(Debug, Clone)]
struct Diagnosis {
    diagnoser: Diagnoser,
    whitening: Whitening,
    z: Vec<f64>,
    deviation: Vec<f64>,
    probabilities: Vec<f64>,
    scratch: Vec<f64>,
}

impl Stream {
    /// A stream over `model` (cloned into the stream), after checking that
    /// its parts fit together.
    pub fn new(model: &Assessor) -> Result<Self> {
        model.validate()?;
        if !model.channels.is_empty() || model.config.whole_cycles {
            return Err(AssessError::InvalidSetting {
                name: if model.config.whole_cycles {
                    "spot"
                } else {
                    "channels"
                },
                value: if model.config.whole_cycles {
                    "cycle (one spot per cycle)".into()
                } else {
                    "extra channels".into()
                },
                reason: "the stream takes (r, y) samples of a plain run: assess the logs of a \
                         model of cycles or extra channels in batch (assess)",
            });
        }
        let c = &model.config;
        Ok(Self {
            r_history: vec![0.0; c.input_lags.max(1)],
            y_history: vec![0.0; c.output_lags + 1],
            primed: false,
            fresh: true,
            regressors: vec![0.0; c.n_regressors()],
            residual: vec![0.0; c.window],
            threshold: vec![0.0; c.window],
            psi: vec![0.0; c.order],
            feature: vec![0.0; c.order],
            health_input: vec![0.0; c.order + 1],
            burg: BurgWorkspace::new(c.order, c.window),
            position: 0,
            bad_samples: 0,
            spot: 0,
            r_range: EMPTY,
            y_range: EMPTY,
            largest_centers: [
                model.observer.largest_center(),
                model.threshold.largest_center(),
            ],
            model: model.clone(),
            diagnosis: None,
        })
    }

    /// A stream that names the fault of each spot in alarm with
    /// `diagnoser` ([`crate::diagnosis`]), which must have been learnt on
    /// assessments with the model's features. Its buffers are allocated
    /// here: `push` still allocates nothing.
    pub fn with_diagnoser(model: &Assessor, diagnoser: &Diagnoser) -> Result<Self> {
        let mut stream = Self::new(model)?;
        let health = model.health.as_ref().ok_or(AssessError::InvalidSetting {
            name: "diagnoser",
            value: "a model without a health calibration".into(),
            reason: "naming faults needs the health space (a model file of version 2 or later)",
        })?;
        diagnoser.check_features(&model.health_feature_names())?;
        let k = diagnoser.n_features();
        stream.diagnosis = Some(Diagnosis {
            diagnoser: diagnoser.clone(),
            whitening: Whitening::new(&health.space)?,
            z: vec![0.0; k],
            deviation: vec![0.0; k],
            probabilities: vec![f64::NAN; diagnoser.signatures().len()],
            scratch: vec![0.0; diagnoser.scratch_len()],
        });
        Ok(stream)
    }

    /// The diagnoser of the stream, if it has one.
    pub fn diagnoser(&self) -> Option<&Diagnoser> {
        self.diagnosis.as_ref().map(|d| &d.diagnoser)
    }

    /// The label probabilities of the last spot (in the order of
    /// [`Diagnoser::labels`]; NaN if it was not named, whatever its
    /// outcome, as the batch's); empty without a diagnoser.
    pub fn probabilities(&self) -> &[f64] {
        self.diagnosis
            .as_ref()
            .map_or(&[], |d| d.probabilities.as_slice())
    }

    /// The model the stream assesses with.
    pub fn model(&self) -> &Assessor {
        &self.model
    }

    /// A sample with its logger's time stamp `t` (s): `clock` (of the
    /// model's sample time) checks the stamp, the samples a gap leaves out
    /// go in as NaN first (their spots invalid, as a log's filled gaps are
    /// in the batch), then the sample. `on_spot` gets each spot completed,
    /// its `time` counted from the first stamp's. Returns the samples
    /// missing before `t`; a stamp the clock refuses is an error, and
    /// nothing is taken.
    pub fn push_stamped(
        &mut self,
        clock: &mut Clock,
        t: f64,
        r: f64,
        y: f64,
        mut on_spot: impl FnMut(Spot),
    ) -> Result<usize> {
        let missing = clock.tick(t)?;
        let first = clock.first().unwrap_or(0.0);
        let mut emit = |spot: Spot| {
            on_spot(Spot {
                time: spot.time + first,
                ..spot
            })
        };
        for _ in 0..missing {
            if let Some(spot) = self.push(f64::NAN, f64::NAN) {
                emit(spot);
            }
        }
        if let Some(spot) = self.push(r, y) {
            emit(spot);
        }
        Ok(missing)
    }

    /// Takes one sample (r, y in SI); every `window` samples returns the
    /// spot they make up.
    pub fn push(&mut self, r: f64, y: f64) -> Option<Spot> {
        // as in the batch: a position that overflows in output units is bad
        // too; and a sample the batch would refuse its run for (envelope)
        let (mut r_range, mut y_range) = (self.r_range, self.y_range);
        widen(&mut r_range, r);
        widen(&mut y_range, y);
        if r.is_finite()
            && (y * self.model.config.output_scale).is_finite()
            && self
                .model
                .envelope
                .is_none_or(|e| e.holds(r_range, y_range))
        {
            if self.bad_samples == 0 {
                self.step(r, y);
                (self.r_range, self.y_range) = (r_range, y_range);
            }
        } else {
            self.bad_samples += 1;
        }
        self.position += 1;
        if self.position < self.model.config.window {
            return None;
        }
        if let Some(d) = &mut self.diagnosis {
            d.probabilities.fill(f64::NAN); // until this spot is named
        }
        let outcome = if self.bad_samples > 0 {
            self.primed = false; // the next spot starts clean
            SpotOutcome::Invalid {
                bad_samples: self.bad_samples,
            }
        } else if self
            .model
            .envelope
            .is_some_and(|e| e.standing(span(self.r_range), span(self.y_range)))
        {
            SpotOutcome::Standing
        } else {
            match self.features() {
                Ok(()) => match self.model.space.distance(&self.feature) {
                    Ok(md) => self.assessed(md),
                    Err(_) => SpotOutcome::Degenerate,
                },
                Err(_) => SpotOutcome::Degenerate,
            }
        };
        self.fresh = matches!(outcome, SpotOutcome::Invalid { .. });
        let c = &self.model.config;
        let spot = Spot {
            index: self.spot,
            time: c.spot_time(self.spot),
            outcome,
        };
        self.spot += 1;
        self.position = 0;
        self.bad_samples = 0;
        self.r_range = EMPTY;
        self.y_range = EMPTY;
        Some(spot)
    }

    /// Residual and threshold of one clean sample (spec sections 2 and 3).
    fn step(&mut self, r: f64, y: f64) {
        if !self.primed {
            self.r_history.fill(r);
            self.y_history.fill(y);
            self.primed = true;
        } else {
            self.r_history.rotate_right(1);
            self.y_history.rotate_right(1);
            self.r_history[0] = r;
            self.y_history[0] = y;
        }
        let c = &self.model.config;
        let (u, v) = self.regressors.split_at_mut(c.input_lags);
        u.copy_from_slice(&self.r_history[..c.input_lags]);
        v.copy_from_slice(&self.y_history[1..]);
        let scale = c.output_scale;
        let mut estimate = [0.0];
        self.model.observer.predict_scaled_into(
            &self.regressors,
            self.largest_centers[0],
            &mut estimate,
        );
        let mut threshold = [0.0];
        self.model.threshold.predict_scaled_into(
            &[r, estimate[0] / scale],
            self.largest_centers[1],
            &mut threshold,
        );
        self.residual[self.position] = y * scale - estimate[0];
        self.threshold[self.position] = threshold[0];
    }

    /// The outcome of a spot of distance `md`: its CV, and its severity,
    /// health and alarm from the health input (the same as the batch's).
    fn assessed(&mut self, md: f64) -> SpotOutcome {
        let settle = if self.fresh {
            self.model.config.settle_samples
        } else {
            0
        };
        let severity = match health_input(
            &mut self.burg,
            &self.residual,
            &self.threshold,
            self.spot,
            settle,
            self.model.health_ar_feature(),
            &mut self.psi,
            &self.feature,
            &mut self.health_input,
        ) {
            Ok(()) => Some(self.health_input[self.model.config.order]),
            Err(_) => None,
        };
        let (health, alarm) = match (&self.model.health, severity) {
            (None, _) => (None, None),
            (Some(model), Some(s)) => match model.distance(&self.health_input) {
                Ok(d) => (Some(model.health_at(d)), Some(model.alarm(s, d))),
                Err(_) => (Some(f64::NAN), Some(model.alarm(s, 0.0))),
            },
            // no place in the health space: beyond the healthy range, as in the batch
            (Some(_), None) => (Some(0.0), Some(true)),
        };
        let fault = match &mut self.diagnosis {
            Some(d) => {
                let named = alarm == Some(true) || d.diagnoser.config.all_spots;
                if named && severity.is_some() && health.is_some_and(f64::is_finite) {
                    d.whitening
                        .deviation_into(&self.health_input, &mut d.z, &mut d.deviation);
                    d.diagnoser
                        .name_into(&d.deviation, &mut d.probabilities, &mut d.scratch)
                        .unwrap_or(None) // sized by with_diagnoser: never an error
                } else {
                    None
                }
            }
            None => None,
        };
        SpotOutcome::Assessed {
            md,
            cv: cv::confidence_value(md, self.model.shape),
            severity: severity.unwrap_or(f64::NAN),
            health,
            alarm,
            fault,
        }
    }

    /// phi(residual window) - phi(threshold window) into `feature`.
    fn features(&mut self) -> Result<()> {
        spot_feature(
            &mut self.burg,
            &self.residual,
            &self.threshold,
            self.spot,
            ArFeature::Coefficients,
            &mut self.psi,
            &mut self.feature,
        )
    }
}

impl Assessor {
    /// A streaming assessor over this model.
    pub fn stream(&self) -> Result<Stream> {
        Stream::new(self)
    }
}
