//! Extra measured channels (a motor current; chamber pressures or the
//! spool position on a hydraulic axis), beyond the paper's command and
//! position.
//!
//! Each channel gets what the position gets in the method: an RBF
//! observer (spec `method.md` sections 1-2, trained the same way, by OLS
//! with the observer's spread and neuron limit) of the channel c(k) from
//! the observer's regressors and the position y(k), fitted on the healthy
//! run; its residual `eps_c(k) = (c(k) - mean) / scale - c^(k)`, in units
//! of the channel's training standard deviation; and, per spot, p + 2
//! features beside the paper's, in the same Mahalanobis spaces:
//!
//! - the Burg AR coefficients of the residual window (spec section 4), its
//!   shape, as the paper's features are for the position;
//! - its power, `10 log10(mean(eps_c^2) / P0)` dB, P0 the training
//!   residual's mean square: its size, as the severity is for the position;
//! - its level, `mean(eps_c) / sqrt(P0)`: the power folds a shift of the
//!   channel (more friction: more current on the way out and on the way
//!   back) in with its variance, and Burg without mean removal sees it
//!   only as a slow pole; the mean and variance are what a Gaussian
//!   residual's distribution is made of, with the autocorrelation the AR
//!   coefficients describe.
//!
//! A channel needs no threshold network: its power is measured against the
//! training residual's, and the spaces standardise every feature.

use serde::{Deserialize, Serialize};

use crate::ar::BurgWorkspace;
use crate::error::{AssessError, Result};
use crate::health::ArFeature;
use crate::matrix::{Matrix, zeros};
use crate::method::AssessorConfig;
use crate::rbf::RbfNetwork;

/// 10 / ln 10: dB of a power ratio from its natural log.
const DB_PER_NEPER: f64 = 4.342_944_819_032_518;

/// The fitted observer of one extra channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Channel {
    /// The channel's name (the log's column).
    pub name: String,
    /// c(k), standardised, from the observer's regressors and y(k).
    pub observer: RbfNetwork,
    /// Mean and standard deviation of the channel over the training run.
    pub mean: f64,
    pub scale: f64,
    /// Mean square of the training residual (standardised units), P0.
    pub power: f64,
}

/// Features per spot of a channel: p AR coefficients, power and level.
pub fn features_per_channel(order: usize) -> usize {
    order + 2
}

/// The names of a channel's features, as contributions name them (its AR
/// features as `ar` names them).
pub fn feature_names(name: &str, order: usize, ar: ArFeature) -> Vec<String> {
    (1..=order)
        .map(|i| format!("{name}:{}", ar.name(i)))
        .chain([format!("{name}:power"), format!("{name}:level")])
        .collect()
}

/// The regressors of a channel's observer at sample k: the position
/// observer's (spec section 2), then y(k).
fn regressors(config: &AssessorConfig, r: &[f64], y: &[f64]) -> Result<Vec<f64>> {
    let width = config.n_regressors() + 1;
    let len = r.len().checked_mul(width).ok_or(AssessError::TooLarge {
        what: "channel regressors",
        detail: format!("{} samples x {width} inputs", r.len()),
    })?;
    let mut data = zeros(len, "channel regressors")?;
    for (k, row) in data.chunks_exact_mut(width).enumerate() {
        config.regressors_into(r, y, k, &mut row[..width - 1]);
        row[width - 1] = y[k];
    }
    Ok(data)
}

impl Channel {
    /// Fits the channel's observer on the training cycles (`cycles` as
    /// sample ranges of r, y and `values`; every sample finite).
    #[cfg(feature = "train")]
    pub fn fit(
        config: &AssessorConfig,
        name: &str,
        r: &[f64],
        y: &[f64],
        values: &[f64],
        cycles: &[std::ops::Range<usize>],
        monitor: &mut dyn FnMut(usize) -> std::ops::ControlFlow<()>,
    ) -> Result<Self> {
        crate::error::check_finite("extra channel", values, |i| {
            format!("sample {i} of channel {name:?}")
        })?;
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let scale = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(AssessError::OutOfRange {
                what: "extra channel",
                position: format!("channel {name:?}"),
                value: values[0],
                reason: "the channel is constant over the training run: it says nothing \
                         about the axis (leave it out)"
                    .into(),
            });
        }
        let width = config.n_regressors() + 1;
        let mut x = Vec::new();
        for cycle in cycles {
            x.extend(regressors(config, &r[cycle.clone()], &y[cycle.clone()])?);
        }
        let x = Matrix::new(values.len(), width, x)?;
        let target = Matrix::column(values.iter().map(|v| (v - mean) / scale).collect());
        let observer = config.channel_net().fit_with(&x, &target, monitor)?;
        let estimate = observer.predict(&x)?.into_vec();
        let power = target
            .as_slice()
            .iter()
            .zip(&estimate)
            .map(|(t, e)| (t - e).powi(2))
            .sum::<f64>()
            / n;
        if !(power > 0.0 && power.is_finite()) {
            return Err(AssessError::OutOfRange {
                what: "extra channel",
                position: format!("channel {name:?}"),
                value: power,
                reason: "its observer reproduces it exactly over the training run: \
                         the channel is a function of r and y (leave it out)"
                    .into(),
            });
        }
        Ok(Self {
            name: name.to_owned(),
            observer,
            mean,
            scale,
            power,
        })
    }

    /// The residual `eps_c(k)` of one stretch of clean samples, its lags
    /// starting at the stretch's first sample.
    pub fn residual(
        &self,
        config: &AssessorConfig,
        r: &[f64],
        y: &[f64],
        values: &[f64],
    ) -> Result<Vec<f64>> {
        let width = config.n_regressors() + 1;
        let x = Matrix::new(r.len(), width, regressors(config, r, y)?)?;
        let estimate = self.observer.predict(&x)?;
        Ok(estimate
            .as_slice()
            .iter()
            .zip(values)
            .map(|(e, v)| (v - self.mean) / self.scale - e)
            .collect())
    }

    /// A spot's features `[phi(eps_c), power dB, level]` into `out` (p + 2
    /// values) from the residual window.
    pub fn features_into(
        &self,
        burg: &mut BurgWorkspace,
        residual: &[f64],
        spot: usize,
        ar: ArFeature,
        out: &mut [f64],
    ) -> Result<()> {
        let p = out.len() - 2;
        burg.fit(residual, || {
            format!("channel {:?} residual window {spot}", self.name)
        })?;
        ar.of_fit_into(burg, &mut out[..p]);
        let n = residual.len() as f64;
        let square = residual.iter().map(|e| e * e).sum::<f64>() / n;
        out[p] = DB_PER_NEPER * (hsa_math::ln(square) - hsa_math::ln(self.power));
        out[p + 1] = residual.iter().sum::<f64>() / n / self.power.sqrt();
        if out.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(AssessError::OutOfRange {
                what: "channel features",
                position: format!("channel {:?}, spot {spot}", self.name),
                value: out[p],
                reason: "the residual's power is out of the floating-point range".into(),
            })
        }
    }

    /// Checks a channel read from a model file.
    pub fn validate(&self, config: &AssessorConfig) -> Result<()> {
        self.observer.validate(
            &format!("channel {:?} observer", self.name),
            config.n_regressors() + 1,
            1,
        )?;
        let numbers = [self.mean, self.scale, self.power];
        if self.name.is_empty()
            || numbers.iter().any(|v| !v.is_finite())
            || self.scale <= 0.0
            || self.power <= 0.0
        {
            return Err(AssessError::ModelFile(format!(
                "channel {:?}: an empty name, a non-finite number or a non-positive scale or power",
                self.name
            )));
        }
        Ok(())
    }
}
