//! Every setting of the method (spec `method.md`; `docs/health.md` for
//! what goes beyond the paper) and their validation: an error names the
//! setting as the user wrote it.

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::matrix::{Matrix, zeros};
use crate::rbf::{GoalMetric, RbfConfig};

/// Every setting of the method; the defaults are the spec's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AssessorConfig {
    /// Command terms of the observer: r(k) .. r(k - input_lags + 1).
    pub input_lags: usize,
    /// Output terms of the observer: y(k-1) .. y(k - output_lags).
    pub output_lags: usize,
    /// Network targets, residual and threshold are SI x output_scale (mm).
    pub output_scale: f64,
    /// Observer MSE goal (output units squared), spread and neuron limit.
    pub observer_goal: f64,
    pub observer_spread: f64,
    pub observer_neurons: usize,
    /// Threshold network MSE goal, spread and neuron limit.
    pub threshold_goal: f64,
    pub threshold_spread: f64,
    pub threshold_neurons: usize,
    /// The rank rule of both networks (spec section 1, step 6).
    pub rank_tol: f64,
    /// Correction coefficient of Eq. 7, output units.
    pub beta: f64,
    /// Samples per spot M.
    pub window: usize,
    /// AR order p.
    pub order: usize,
    /// Shape a of Eq. 17; `None` calibrates it on the training spots.
    pub shape: Option<f64>,
    /// CV of the median training MD when a is calibrated.
    pub reference_level: f64,
    /// Sample time of the signals, s (stamps the spots).
    pub sample_time: f64,
    /// Memory for the RBF training kernels, MB (speed only: the model is
    /// the same whatever it is).
    pub kernel_cache_mb: usize,
    /// Samples the first spot after a start leaves out for severity and
    /// health (the start-up transient; see [`crate::health`]).
    pub settle_samples: usize,
    /// Health of the median training spot.
    pub health_level: f64,
    /// Probability that a healthy spot is in alarm (an upper bound), at
    /// least [`MIN_FALSE_ALARM_RATE`].
    pub false_alarm_rate: f64,
    /// Confidence, over training runs, that the alarm limit keeps that rate.
    pub alarm_confidence: f64,
    /// Each cycle of a cyclic log is one spot, whatever its length
    /// ([`crate::cycles`]); else spots of `window` samples within each cycle.
    pub whole_cycles: bool,
    /// MSE goal of each extra channel's observer ([`crate::channels`]), in
    /// units of the channel's training variance; 0 trains up to the
    /// observer's neuron limit (or the rank rule).
    pub channel_goal: f64,
    /// In a model of whole cycles whose training cycles are all the same
    /// move, measure each cycle's residuals against the healthy cycle's
    /// average ([`crate::synchronous`]).
    pub synchronous: bool,
}

impl Default for AssessorConfig {
    fn default() -> Self {
        Self {
            input_lags: 2,
            output_lags: 2,
            output_scale: 1000.0,
            observer_goal: 0.08,
            observer_spread: 2.0,
            observer_neurons: 50,
            threshold_goal: 0.001,
            threshold_spread: 2.0,
            threshold_neurons: 30,
            rank_tol: 1e-12,
            beta: 0.2,
            window: 50,
            order: 3,
            shape: None,
            reference_level: 0.9,
            sample_time: 0.1,
            kernel_cache_mb: 1024,
            settle_samples: 3,
            health_level: 0.9,
            false_alarm_rate: 1e-3,
            alarm_confidence: 0.9,
            whole_cycles: false,
            channel_goal: 0.0,
            synchronous: true,
        }
    }
}

pub(crate) fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(AssessError::setting(
            name,
            value,
            "must be positive and finite",
        ))
    }
}

/// Largest `input_lags` or `output_lags`: a NARX model of a servo axis
/// looks back a few samples, and the stream holds this many per lag.
pub const MAX_LAGS: usize = 1000;
/// Largest `sample_time`, s (11.6 days between samples).
pub const MAX_SAMPLE_TIME: f64 = 1e6;
/// Largest `window` (samples per spot) and AR `order`.
pub const MAX_WINDOW: usize = 1 << 20;
/// The smallest `false_alarm_rate`: 1 - 1e-12 still has 4 significant
/// digits in double precision, the normal quantile of the limit with it.
pub const MIN_FALSE_ALARM_RATE: f64 = 1e-12;

fn at_least_one(name: &'static str, value: usize) -> Result<()> {
    if value == 0 {
        Err(AssessError::setting(name, 0, "must be at least 1"))
    } else {
        Ok(())
    }
}

fn not_negative(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(AssessError::setting(
            name,
            value,
            "must be finite and not negative",
        ))
    }
}

impl AssessorConfig {
    /// Checks every setting; an error names the setting as the user wrote it.
    pub fn validate(&self) -> Result<()> {
        if self.input_lags == 0 {
            return Err(AssessError::setting(
                "input_lags",
                0,
                "must be at least 1 (r(k))",
            ));
        }
        for (name, lags) in [
            ("input_lags", self.input_lags),
            ("output_lags", self.output_lags),
        ] {
            if lags > MAX_LAGS {
                return Err(AssessError::setting(name, lags, "must be at most 1000"));
            }
        }
        positive("output_scale", self.output_scale)?;
        positive("sample_time", self.sample_time)?;
        if self.sample_time > MAX_SAMPLE_TIME {
            return Err(AssessError::setting(
                "sample_time",
                self.sample_time,
                "must be at most 1e6 s",
            ));
        }
        at_least_one("order", self.order)?;
        if self.window > MAX_WINDOW {
            return Err(AssessError::setting(
                "window",
                self.window,
                "must be at most 1048576 samples",
            ));
        }
        if self.window <= self.order {
            return Err(AssessError::setting(
                "window",
                self.window,
                "must exceed `order`, the AR order (lower `order`, or make the spots longer)",
            ));
        }
        not_negative("beta", self.beta)?;
        if let Some(a) = self.shape
            && !a.is_finite()
        {
            return Err(AssessError::setting("shape", a, "must be finite"));
        }
        if !(self.reference_level > 0.0 && self.reference_level < 1.0) {
            return Err(AssessError::setting(
                "reference_level",
                self.reference_level,
                "must be in (0, 1)",
            ));
        }
        if self.settle_samples + self.order >= self.window {
            return Err(AssessError::setting(
                "settle_samples",
                self.settle_samples,
                "must leave more than `order` samples of the first window",
            ));
        }
        if !(self.health_level > 0.0 && self.health_level < 1.0) {
            return Err(AssessError::setting(
                "health_level",
                self.health_level,
                "must be in (0, 1)",
            ));
        }
        // Natrella's factor takes z_c², which is the same for c and 1 − c:
        // below ½ it gave the limits of 1 − c
        if !(0.5..1.0).contains(&self.alarm_confidence) {
            return Err(AssessError::setting(
                "alarm_confidence",
                self.alarm_confidence,
                "must be in [0.5, 1): a tolerance bound holds with at least even odds",
            ));
        }
        if !(self.false_alarm_rate >= MIN_FALSE_ALARM_RATE && self.false_alarm_rate < 0.5) {
            return Err(AssessError::setting(
                "false_alarm_rate",
                self.false_alarm_rate,
                "must be in [1e-12, 0.5): an alarm on half the healthy spots or more tells \
                 nothing, and one rarer than once in 1e12 healthy spots is beyond double \
                 precision for the normal quantile of its limit (and beyond what any \
                 training run can show)",
            ));
        }
        not_negative("observer_goal", self.observer_goal)?;
        not_negative("channel_goal", self.channel_goal)?;
        not_negative("threshold_goal", self.threshold_goal)?;
        positive("observer_spread", self.observer_spread)?;
        positive("threshold_spread", self.threshold_spread)?;
        at_least_one("observer_neurons", self.observer_neurons)?;
        at_least_one("threshold_neurons", self.threshold_neurons)?;
        self.observer_net().validate()?;
        self.threshold_net().validate()
    }

    pub(crate) fn observer_net(&self) -> RbfConfig {
        RbfConfig {
            goal: self.observer_goal,
            spread: self.observer_spread,
            max_neurons: Some(self.observer_neurons),
            goal_metric: GoalMetric::Mse,
            rank_tol: self.rank_tol,
            kernel_cache_mb: self.kernel_cache_mb,
        }
    }

    #[cfg(feature = "train")]
    pub(crate) fn channel_net(&self) -> RbfConfig {
        RbfConfig {
            goal: self.channel_goal,
            ..self.observer_net()
        }
    }

    pub(crate) fn threshold_net(&self) -> RbfConfig {
        RbfConfig {
            goal: self.threshold_goal,
            spread: self.threshold_spread,
            max_neurons: Some(self.threshold_neurons),
            goal_metric: GoalMetric::Mse,
            rank_tol: self.rank_tol,
            kernel_cache_mb: self.kernel_cache_mb,
        }
    }

    /// Number of observer inputs.
    pub fn n_regressors(&self) -> usize {
        self.input_lags + self.output_lags
    }

    /// Time of spot i's first sample, s.
    pub fn spot_time(&self, spot: usize) -> f64 {
        (spot * self.window) as f64 * self.sample_time
    }

    /// Samples needed to fit: features + 1 spots (the settings' limits
    /// keep the product far from overflow).
    pub fn samples_needed(&self) -> usize {
        self.order.saturating_add(1).saturating_mul(self.window)
    }

    /// The observer's regressors at sample k (spec section 2): r(k) ..
    /// r(k - input_lags + 1), y(k-1) .. y(k - output_lags); values before
    /// the first sample repeat the first sample.
    pub fn regressors_into(&self, r: &[f64], y: &[f64], k: usize, out: &mut [f64]) {
        let (u, v) = out.split_at_mut(self.input_lags);
        for (lag, o) in u.iter_mut().enumerate() {
            *o = r[k.saturating_sub(lag)];
        }
        for (lag, o) in v.iter_mut().enumerate() {
            *o = y[k.saturating_sub(lag + 1)];
        }
    }

    pub(crate) fn regressors(&self, r: &[f64], y: &[f64]) -> Result<Matrix> {
        let width = self.n_regressors();
        let len = r.len().checked_mul(width).ok_or(AssessError::TooLarge {
            what: "observer regressors",
            detail: format!("{} samples x {width} lags", r.len()),
        })?;
        let mut data = zeros(len, "observer regressors")?;
        for (k, row) in data.chunks_mut(width.max(1)).enumerate() {
            self.regressors_into(r, y, k, row);
        }
        Matrix::new(r.len(), width, data)
    }
}
