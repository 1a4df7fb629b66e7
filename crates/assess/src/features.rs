//! The signals and the features of a run's spots (spec `method.md`
//! sections 2-5, and [`crate::health`]'s inputs): the observer's residual
//! and the adaptive threshold per sample, each channel's residual, and per
//! spot the paper's feature, the channels' features and the health input.
//! The batch method and the stream go through the same per-spot functions.

use std::ops::Range;

use crate::ar::BurgWorkspace;
use crate::channels::{self, Channel};
use crate::cycles::{Layout, Recording};
use crate::envelope::Envelope;
use crate::error::{AssessError, Result};
use crate::health::{self, ArFeature};
use crate::matrix::{Matrix, zeros};
use crate::method::AssessorConfig;
use crate::rbf::RbfNetwork;
use crate::spot::SpotStatus;

/// The threshold network's inputs `[r(k), yhat(k)]` (spec section 3), yhat
/// back in SI.
pub(crate) fn threshold_inputs(r: &[f64], estimate: &[f64], scale: f64) -> Result<Matrix> {
    let mut data = zeros(r.len().saturating_mul(2), "threshold inputs")?;
    for ((row, rk), e) in data.chunks_exact_mut(2).zip(r).zip(estimate) {
        row[0] = *rk;
        row[1] = e / scale;
    }
    Matrix::new(r.len(), 2, data)
}

/// Residual and threshold of a run, in output units (spec sections 2, 3),
/// and each channel's residual; NaN where not computed.
pub(crate) struct Signals {
    pub residual: Vec<f64>,
    pub threshold: Vec<f64>,
    pub channels: Vec<Vec<f64>>,
}

impl Signals {
    /// NaN signals of `n` samples.
    pub fn empty(n: usize, channels: usize) -> Self {
        Self {
            residual: vec![f64::NAN; n],
            threshold: vec![f64::NAN; n],
            channels: vec![vec![f64::NAN; n]; channels],
        }
    }

    /// The signals of one stretch of clean samples, its lags starting at
    /// its first sample (spec section 2: a run starts at rest).
    pub fn compute(
        &mut self,
        config: &AssessorConfig,
        observer: &RbfNetwork,
        threshold_net: &RbfNetwork,
        channels: &[Channel],
        recording: &Recording<'_>,
        stretch: Range<usize>,
    ) -> Result<()> {
        let scale = config.output_scale;
        let (r, y) = (&recording.r[stretch.clone()], &recording.y[stretch.clone()]);
        let estimate = observer.predict(&config.regressors(r, y)?)?.into_vec();
        for ((out, v), e) in self.residual[stretch.clone()]
            .iter_mut()
            .zip(y)
            .zip(&estimate)
        {
            *out = v * scale - e;
        }
        let threshold = threshold_net
            .predict(&threshold_inputs(r, &estimate, scale)?)?
            .into_vec();
        self.threshold[stretch.clone()].copy_from_slice(&threshold);
        for ((channel, values), out) in channels.iter().zip(recording.aux).zip(&mut self.channels) {
            let residual = channel.residual(config, r, y, &values[stretch.clone()])?;
            out[stretch.clone()].copy_from_slice(&residual);
        }
        Ok(())
    }
}

/// The feature of every spot and what became of it.
pub(crate) struct SpotFeatures {
    /// phi(residual window) - phi(threshold window), then each channel's
    /// features; NaN if not assessed.
    pub features: Matrix,
    /// [settled AR features, severity, settled channel features] per
    /// spot ([`health_input`], by the `ar` of [`SpotFeatures::compute`]),
    /// NaN if not assessed.
    pub health_inputs: Matrix,
    pub status: Vec<SpotStatus>,
    pub bad_samples: Vec<usize>,
}

impl SpotFeatures {
    /// Spots with bad samples are invalid; a spot where the axis stands
    /// still (by the model's `envelope`, if it has one) is standing; a
    /// window where Burg breaks down, or too short for an AR model after
    /// settling, is degenerate, or an error if `strict`. The health inputs'
    /// AR part is `ar`'s.
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        config: &AssessorConfig,
        channels: &[Channel],
        envelope: Option<&Envelope>,
        recording: &Recording<'_>,
        signals: &Signals,
        layout: &Layout,
        bad_samples: Vec<usize>,
        strict: bool,
        ar: ArFeature,
    ) -> Result<Self> {
        let p = config.order;
        let per_channel = channels::features_per_channel(p);
        let width = p + per_channel * channels.len();
        let n = bad_samples.len();
        let mut burg = BurgWorkspace::new(p, layout.longest_spot());
        let mut psi = vec![0.0; p];
        let mut features = vec![f64::NAN; n * width];
        let mut health_inputs = vec![f64::NAN; n * (width + 1)];
        let mut status = vec![SpotStatus::Invalid; n];
        for (i, (feature, input)) in features
            .chunks_mut(width)
            .zip(health_inputs.chunks_mut(width + 1))
            .enumerate()
        {
            if bad_samples[i] > 0 {
                continue;
            }
            let window = layout.spots[i].0.clone();
            if envelope.is_some_and(|e| {
                e.standing_spot(&recording.r[window.clone()], &recording.y[window.clone()])
            }) {
                status[i] = SpotStatus::Standing;
                continue;
            }
            // the first spot of a cycle, or after an invalid one, settles
            let first = layout.starts_cycle(i) || bad_samples[i - 1] > 0;
            let settle = if first { config.settle_samples } else { 0 };
            let computed = if window.len() <= p + settle {
                Err(AssessError::TooShort {
                    what: "spot (samples for an AR model after settling: order + settle_samples + 1)",
                    needed: p + settle + 1,
                    got: window.len(),
                })
            } else {
                spot_features(
                    &mut burg,
                    channels,
                    signals,
                    window.clone(),
                    i,
                    &mut psi,
                    feature,
                )
            };
            match computed {
                Ok(()) => status[i] = SpotStatus::Assessed,
                Err(err) if strict => return Err(err),
                Err(_) => {
                    feature.fill(f64::NAN);
                    status[i] = SpotStatus::Degenerate;
                    continue;
                }
            }
            let settled = window.start + settle..window.end;
            let (paper, rest) = input.split_at_mut(p + 1);
            let mut done = health_input(
                &mut burg,
                &signals.residual[window.clone()],
                &signals.threshold[window.clone()],
                i,
                settle,
                ar,
                &mut psi,
                &feature[..p],
                paper,
            );
            if done.is_ok() {
                done = if settle > 0 || ar != ArFeature::Coefficients {
                    channel_features(&mut burg, channels, signals, settled, i, ar, rest)
                } else {
                    rest.copy_from_slice(&feature[p..]);
                    Ok(())
                };
            }
            match done {
                Ok(()) => {}
                Err(err) if strict => return Err(err),
                Err(_) => input.fill(f64::NAN),
            }
        }
        Ok(Self {
            features: Matrix::new(n, width, features)?,
            health_inputs: Matrix::new(n, width + 1, health_inputs)?,
            status,
            bad_samples,
        })
    }

    /// The features and health inputs of the assessed spots alone (what
    /// the fit's spaces are made of).
    #[cfg(feature = "train")]
    pub fn assessed(&self) -> Result<(Matrix, Matrix)> {
        let keep = |m: &Matrix| {
            let rows: Vec<usize> = (0..m.rows())
                .filter(|&i| self.status[i] == SpotStatus::Assessed)
                .collect();
            let data = rows
                .iter()
                .flat_map(|&i| m.row(i).iter().copied())
                .collect();
            Matrix::new(rows.len(), m.cols(), data)
        };
        Ok((keep(&self.features)?, keep(&self.health_inputs)?))
    }
}

/// Spot `index`'s features over `window`: the paper's (p), then each
/// channel's.
fn spot_features(
    burg: &mut BurgWorkspace,
    channels: &[Channel],
    signals: &Signals,
    window: Range<usize>,
    index: usize,
    psi: &mut [f64],
    out: &mut [f64],
) -> Result<()> {
    let p = psi.len();
    let (paper, rest) = out.split_at_mut(p);
    spot_feature(
        burg,
        &signals.residual[window.clone()],
        &signals.threshold[window.clone()],
        index,
        ArFeature::Coefficients,
        psi,
        paper,
    )?;
    channel_features(
        burg,
        channels,
        signals,
        window,
        index,
        ArFeature::Coefficients,
        rest,
    )
}

/// Each channel's features over `window` into `out`, one block per channel,
/// its AR model as `ar` gives it.
fn channel_features(
    burg: &mut BurgWorkspace,
    channels: &[Channel],
    signals: &Signals,
    window: Range<usize>,
    index: usize,
    ar: ArFeature,
    out: &mut [f64],
) -> Result<()> {
    if channels.is_empty() {
        return Ok(());
    }
    let per_channel = out.len() / channels.len();
    for ((channel, residual), block) in channels
        .iter()
        .zip(&signals.channels)
        .zip(out.chunks_exact_mut(per_channel))
    {
        channel.features_into(burg, &residual[window.clone()], index, ar, block)?;
    }
    Ok(())
}

/// A spot's health input `[AR features, severity]` into `out` (p + 1
/// values) on the window less its first `settle` samples (the first spot
/// after a start): with `ar` the coefficients, the paper's `feature` as it
/// is when nothing settles; else (Fisher's z, or a settled window) through
/// [`spot_feature`]. No allocation but on error; batch and stream go
/// through here.
#[allow(clippy::too_many_arguments)]
pub(crate) fn health_input(
    burg: &mut BurgWorkspace,
    residual: &[f64],
    threshold: &[f64],
    index: usize,
    settle: usize,
    ar: ArFeature,
    psi: &mut [f64],
    feature: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let p = feature.len();
    let (residual, threshold) = (&residual[settle..], &threshold[settle..]);
    match ar {
        ArFeature::Coefficients if settle == 0 => out[..p].copy_from_slice(feature),
        _ => spot_feature(burg, residual, threshold, index, ar, psi, &mut out[..p])?,
    }
    out[p] = health::severity(residual, threshold);
    if out[p].is_finite() {
        Ok(())
    } else {
        Err(AssessError::OutOfRange {
            what: "severity",
            position: format!("spot {index}"),
            value: out[p],
            reason: "the threshold or the residual has no power".into(),
        })
    }
}

/// Spot `index`'s AR feature, `phi(residual window) - phi(threshold
/// window)` (the paper's, spec section 5) or `atanh k(residual window) -
/// atanh k(threshold window)` (the health input's, [`ArFeature::FisherZ`]),
/// into `feature`, with `scratch` for the threshold's. No allocation but on
/// error; the batch method and the stream both go through here. An exactly
/// predictable window (|k| = 1) is an error for Fisher's z, as Burg's
/// breakdown is.
#[allow(clippy::too_many_arguments)]
pub(crate) fn spot_feature(
    burg: &mut BurgWorkspace,
    residual: &[f64],
    threshold: &[f64],
    index: usize,
    ar: ArFeature,
    scratch: &mut [f64],
    feature: &mut [f64],
) -> Result<()> {
    burg.fit(threshold, || format!("threshold window {index}"))?;
    ar.of_fit_into(burg, scratch);
    burg.fit(residual, || format!("residual window {index}"))?;
    ar.of_fit_into(burg, feature);
    for (f, s) in feature.iter_mut().zip(scratch.iter()) {
        *f -= s;
    }
    match feature.iter().position(|f| !f.is_finite()) {
        None => Ok(()),
        Some(m) => Err(AssessError::OutOfRange {
            what: "AR feature",
            position: format!("spot {index}, {}", ar.name(m + 1)),
            value: feature[m],
            reason: "a reflection coefficient of +-1: the window is exactly predictable".into(),
        }),
    }
}
