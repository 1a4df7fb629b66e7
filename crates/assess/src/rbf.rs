//! Radial basis function networks trained by forward orthogonal least
//! squares with MATLAB `newrb` semantics (spec `method.md` section 1; the
//! paper's Eqs. 4-5 with one width for all neurons).
//!
//! `newrb` holds the whole Q x Q candidate matrix and re-orthogonalizes it
//! every step. [`RbfConfig::fit`] selects the same centres in O(Q * MN)
//! memory: per candidate it keeps running values of `p~'t` and `p~'p~`,
//! updated after each pick with one kernel matrix-vector product computed on
//! the fly. Because those running sums lose accuracy by cancellation, every
//! score carries an error bound; each candidate whose score could reach the
//! best one's is recomputed exactly (its column orthogonalized against the
//! stored basis by modified Gram-Schmidt in pick order) and the pick is made
//! among the exact scores.

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::matrix::{Matrix, MatrixRef};

/// What the training goal is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GoalMetric {
    /// Mean squared error over all rows and outputs (current `newrb`).
    Mse,
    /// Sum of squared errors (older `newrb`).
    Sse,
}

/// Why training stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The error fell strictly below the goal (never before the 2nd neuron).
    Goal,
    /// The neuron limit (clipped to the number of rows) was reached.
    NeuronLimit,
    /// No numerically independent candidate was left (the `rank_tol` rule).
    NoIndependentCandidate,
}

/// Training settings of an RBF network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfConfig {
    /// Error goal (see `goal_metric`).
    pub goal: f64,
    /// Spread: a neuron gives 0.5 at this distance from its centre.
    pub spread: f64,
    /// Neuron limit MN; `None` is the number of rows (newrb's default).
    pub max_neurons: Option<usize>,
    /// What the goal is compared with.
    pub goal_metric: GoalMetric,
    /// A candidate whose orthogonalized squared norm is at most
    /// `rank_tol * p'p` is not eligible (spec step 6). `0` gives newrb's
    /// behaviour, whose late picks are then decided by rounding noise and
    /// differ between implementations.
    pub rank_tol: f64,
    /// Memory for the kernel's entries, MB: when the whole kernel (about
    /// 4 Q^2 bytes) fits, its entries are computed once and kept, else
    /// computed again for every pick. The network is the same either way.
    pub kernel_cache_mb: usize,
}

impl Default for RbfConfig {
    fn default() -> Self {
        Self {
            goal: 0.0,
            spread: 1.0,
            max_neurons: None,
            goal_metric: GoalMetric::Mse,
            rank_tol: 1e-12,
            kernel_cache_mb: 1024,
        }
    }
}

/// A trained network `y(x) = sum_k w_k exp(-(b |x - c_k|)^2) + w_0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfNetwork {
    /// Centres, one row per neuron (K x R).
    pub centers: Matrix,
    /// Width b = sqrt(-ln 0.5) / spread.
    pub width: f64,
    /// Output weights (K x S).
    pub weights: Matrix,
    /// Output bias, one per output (S).
    pub bias: Vec<f64>,
    /// Training rows chosen as centres, in pick order.
    pub selected: Vec<usize>,
    /// MSE over the training set after each neuron.
    pub mse_history: Vec<f64>,
    /// Why training stopped.
    pub stop_reason: StopReason,
    /// Error-reduction score of each pick (spec step 2), as computed exactly.
    #[serde(default)]
    pub pick_scores: Vec<f64>,
    /// The typical rounding of each pick's score (the score minus its lower
    /// bound, from a sqrt(Q) eps rounding of p~'p~ and p~'t): a candidate
    /// whose score could reach the pick's within such bounds cannot be told
    /// apart from it in floating point (a near-tie, which another
    /// implementation may split the other way).
    #[serde(default)]
    pub pick_tolerances: Vec<f64>,
    /// Per pick, the candidates (training rows) tied with it within the
    /// bounds, closest first, at most [`MAX_TIES`].
    #[serde(default)]
    pub pick_ties: Vec<Vec<usize>>,
}

/// Candidates recorded per pick in [`RbfNetwork::pick_ties`].
pub const MAX_TIES: usize = 8;

#[cfg(feature = "train")]
pub(crate) mod kernel;
#[cfg(feature = "train")]
mod ols;
#[cfg(feature = "train")]
mod predict;

/// The network's Gaussian of a squared distance d^2, `exp(-b^2 d^2)`
/// (newrb's `radbas(dist * b)` without the square root), given
/// `neg_b2 = -(b * b)`: [`crate::math::exp_nonpositive`], so the same bits
/// everywhere, and exactly 1 at d = 0 (also when b^2 overflows). Training
/// and prediction both use it.
#[inline(always)]
pub(crate) fn gaussian(squared_distance: f64, neg_b2: f64) -> f64 {
    gaussian_in(crate::math::Scalar, squared_distance, neg_b2)
}

/// [`gaussian`] on the lanes of `squared` with the lanes of `neg_b2` (the
/// vectorised kernels and predictions).
#[inline(always)]
pub(crate) fn gaussian_in<A: crate::math::Lanewise>(a: A, squared: A::F, neg_b2: A::F) -> A::F {
    let g = crate::math::exp_nonpositive_in(a, a.mul(neg_b2, squared));
    a.select_equal(squared, a.splat(0.0), a.splat(1.0), g)
}

/// The scale of a computation on inputs up to `largest` in size: a power
/// of two s with |x s| near 1, and `-(b/s)^2`. Inputs and width scaled so
/// give the same bits as unscaled ones (scaling by a power of two is
/// exact) wherever those do not over- or underflow, and stay finite where
/// they would.
#[inline]
pub(crate) fn input_scale(largest: f64, width: f64) -> (f64, f64) {
    let s = crate::math::unit_scale(largest);
    let b = width / s;
    (s, -(b * b))
}

impl RbfConfig {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if !(self.goal.is_finite() && self.goal >= 0.0) {
            return Err(AssessError::setting(
                "goal",
                self.goal,
                "must be finite and not negative",
            ));
        }
        if !(self.spread.is_finite() && self.spread > 0.0) {
            return Err(AssessError::setting(
                "spread",
                self.spread,
                "must be positive and finite",
            ));
        }
        if !(std::f64::consts::LN_2.sqrt() / self.spread).is_finite() {
            return Err(AssessError::setting(
                "spread",
                self.spread,
                "is too small: the width sqrt(ln 2) / spread overflows",
            ));
        }
        if self.max_neurons == Some(0) {
            return Err(AssessError::setting("max_neurons", 0, "must be at least 1"));
        }
        if !(self.rank_tol.is_finite() && (0.0..1.0).contains(&self.rank_tol)) {
            return Err(AssessError::setting(
                "rank_tol",
                self.rank_tol,
                "must be in [0, 1)",
            ));
        }
        Ok(())
    }
}

impl RbfNetwork {
    /// Checks a network read from a file or built by hand: consistent
    /// shapes, finite numbers, a positive width, picks and histories that
    /// fit the neurons.
    pub fn check(&self, name: &str) -> Result<()> {
        self.validate(name, self.centers.cols(), self.bias.len())
    }

    /// [`Self::check`], and R inputs, S outputs.
    pub fn validate(&self, name: &str, inputs: usize, outputs: usize) -> Result<()> {
        let bad = |what: String| Err(AssessError::ModelFile(format!("{name}: {what}")));
        let k = self.centers.rows();
        if outputs == 0 {
            return bad("no outputs".into());
        }
        if k == 0 {
            return bad("no neurons".into());
        }
        if self.centers.cols() != inputs {
            return bad(format!("{} inputs, expected {inputs}", self.centers.cols()));
        }
        if self.weights.rows() != k || self.weights.cols() != outputs || self.bias.len() != outputs
        {
            return bad(format!(
                "weights {}x{} and {} biases do not fit {k} neurons and {outputs} outputs",
                self.weights.rows(),
                self.weights.cols(),
                self.bias.len()
            ));
        }
        if !(self.width.is_finite() && self.width > 0.0) {
            return bad(format!("width {} must be positive and finite", self.width));
        }
        let numbers = [self.centers.as_slice(), self.weights.as_slice(), &self.bias];
        if numbers
            .iter()
            .any(|part| part.iter().any(|v| !v.is_finite()))
        {
            return bad("non-finite centre, weight or bias".into());
        }
        if self.selected.len() != k || self.mse_history.len() != k {
            return bad(format!(
                "{} picks and {} MSEs for {k} neurons",
                self.selected.len(),
                self.mse_history.len()
            ));
        }
        let diagnostics = [
            self.pick_scores.len(),
            self.pick_tolerances.len(),
            self.pick_ties.len(),
        ];
        if diagnostics.iter().any(|&n| n != 0 && n != k) {
            return bad(format!(
                "pick records {diagnostics:?} do not fit {k} neurons"
            ));
        }
        Ok(())
    }

    /// Number of inputs R.
    pub fn n_inputs(&self) -> usize {
        self.centers.cols()
    }

    /// Number of outputs S.
    pub fn n_outputs(&self) -> usize {
        self.bias.len()
    }

    /// Number of neurons K.
    pub fn n_neurons(&self) -> usize {
        self.centers.rows()
    }

    /// The network at one input vector, written into `out` (S values).
    /// Allocation-free, for streaming; `x` and `out` must have R and S
    /// entries (extra entries are ignored, missing ones read as absent).
    pub fn predict_into(&self, x: &[f64], out: &mut [f64]) {
        self.predict_scaled_into(x, self.largest_center(), out)
    }

    /// The largest |centre coordinate| (for `input_scale`).
    pub fn largest_center(&self) -> f64 {
        self.centers
            .as_slice()
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()))
    }

    /// [`Self::predict_into`] with the centres' largest coordinate given.
    pub(crate) fn predict_scaled_into(&self, x: &[f64], largest_center: f64, out: &mut [f64]) {
        for (o, b) in out.iter_mut().zip(&self.bias) {
            *o = *b;
        }
        let largest = x.iter().fold(largest_center, |m, v| m.max(v.abs()));
        let (s, neg_b2) = input_scale(largest, self.width);
        for k in 0..self.n_neurons() {
            let squared: f64 = self
                .centers
                .row(k)
                .iter()
                .zip(x)
                .map(|(c, v)| (v * s - c * s) * (v * s - c * s))
                .sum();
            let g = gaussian(squared, neg_b2);
            for (o, w) in out.iter_mut().zip(self.weights.row(k)) {
                *o += w * g;
            }
        }
    }

    /// The network on every row of `x` (Q x R), giving Q x S.
    pub fn predict<'a>(&self, x: impl Into<MatrixRef<'a>>) -> Result<Matrix> {
        let x = x.into();
        if x.cols() != self.n_inputs() {
            return Err(AssessError::Shape {
                what: "RBF prediction",
                detail: format!(
                    "the network has {} inputs, the data {} columns",
                    self.n_inputs(),
                    x.cols()
                ),
            });
        }
        x.check_finite("RBF inputs")?;
        let s = self.n_outputs();
        let len = x.rows().checked_mul(s).ok_or(AssessError::TooLarge {
            what: "RBF prediction",
            detail: format!("{} rows x {s} outputs", x.rows()),
        })?;
        let mut out = crate::matrix::zeros(len, "RBF prediction")?;
        let chunk = s.max(1);
        #[cfg(feature = "train")]
        self.predict_rows(x, &mut out);
        #[cfg(not(feature = "train"))]
        {
            let largest = self.largest_center();
            for (i, o) in out.chunks_mut(chunk).enumerate() {
                self.predict_scaled_into(x.row(i), largest, o);
            }
        }
        crate::error::check_finite("RBF prediction (the weights overflow it)", &out, |i| {
            format!("row {}", i / chunk)
        })?;
        Matrix::new(x.rows(), s, out)
    }
}

#[cfg(all(test, feature = "train"))]
mod tests {
    use super::*;
    use crate::linalg::dot;

    fn line(q: usize) -> (Matrix, Matrix) {
        let x: Vec<f64> = (0..q).map(|i| i as f64 / (q - 1) as f64).collect();
        let t: Vec<f64> = x.iter().map(|v| (6.0 * v).sin()).collect();
        (Matrix::column(x), Matrix::column(t))
    }

    #[test]
    fn width_gives_half_at_spread() {
        let b = (-(0.5f64.ln())).sqrt() / 2.0;
        assert!((gaussian(4.0, -(b * b)) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn interpolates_with_all_neurons() {
        let (x, t) = line(12);
        let cfg = RbfConfig {
            spread: 0.2,
            rank_tol: 0.0,
            ..Default::default()
        };
        let net = cfg.fit(&x, &t).unwrap();
        assert_eq!(net.n_neurons(), 12);
        assert!(*net.mse_history.last().unwrap() < 1e-20);
        let mut sorted = net.selected.clone();
        sorted.sort();
        assert_eq!(sorted, (0..12).collect::<Vec<_>>());
        let y = net.predict(&x).unwrap();
        for i in 0..12 {
            assert!((y.get(i, 0) - t.get(i, 0)).abs() < 1e-8);
        }
    }

    #[test]
    fn first_pick_maximises_the_error_reduction_ratio() {
        let (x, t) = line(15);
        let cfg = RbfConfig {
            spread: 0.3,
            max_neurons: Some(1),
            ..Default::default()
        };
        let net = cfg.fit(&x, &t).unwrap();
        let b = net.width;
        let err = |j: usize| {
            let p: Vec<f64> = (0..15)
                .map(|i| gaussian((x.get(i, 0) - x.get(j, 0)).powi(2), -(b * b)))
                .collect();
            dot(&p, t.as_slice()).powi(2) / dot(&p, &p)
        };
        let best = (0..15).max_by(|&a, &c| err(a).total_cmp(&err(c))).unwrap();
        assert_eq!(net.selected, vec![best]);
        assert_eq!(net.stop_reason, StopReason::NeuronLimit);
    }

    #[test]
    fn goal_is_never_tested_after_the_first_neuron() {
        let (x, t) = line(10);
        let cfg = RbfConfig {
            goal: 1e9,
            ..Default::default()
        };
        let net = cfg.fit(&x, &t).unwrap();
        assert_eq!(net.n_neurons(), 2);
        assert_eq!(net.stop_reason, StopReason::Goal);
    }

    #[test]
    fn duplicated_rows_are_never_both_chosen() {
        let (x, t) = line(8);
        let mut xs = x.as_slice().to_vec();
        xs.extend_from_slice(x.as_slice());
        let mut ts = t.as_slice().to_vec();
        ts.extend_from_slice(t.as_slice());
        let cfg = RbfConfig {
            spread: 0.2,
            ..Default::default()
        };
        let net = cfg.fit(&Matrix::column(xs), &Matrix::column(ts)).unwrap();
        let mut rows: Vec<usize> = net.selected.iter().map(|j| j % 8).collect();
        rows.sort();
        rows.dedup();
        assert_eq!(rows.len(), net.n_neurons());
        assert_eq!(net.stop_reason, StopReason::NoIndependentCandidate);
    }

    #[test]
    fn every_vector_level_gives_the_same_network() {
        use crate::simd::Level;
        let q = 700;
        let x: Vec<f64> = (0..q * 3)
            .map(|i| ((i as f64) * 0.618_033_988_75).fract() * 2.0 - 1.0)
            .collect();
        let t: Vec<f64> = (0..q)
            .map(|i| (3.0 * x[3 * i]).sin() + x[3 * i + 1])
            .collect();
        let (x, t) = (Matrix::new(q, 3, x).unwrap(), Matrix::column(t));
        let cfg = RbfConfig {
            spread: 0.8,
            max_neurons: Some(25),
            ..Default::default()
        };
        let nets: Vec<RbfNetwork> = Level::available()
            .into_iter()
            .map(|level| {
                cfg.fit_at(x.view(), t.view(), level, &mut |_| {
                    std::ops::ControlFlow::Continue(())
                })
                .unwrap()
            })
            .collect();
        assert!(nets[0].n_neurons() > 10, "{}", nets[0].n_neurons());
        for net in &nets[1..] {
            assert!(net == &nets[0], "a vector level changed the network");
        }
    }

    #[test]
    fn bad_settings_and_data_are_errors() {
        let (x, t) = line(5);
        for cfg in [
            RbfConfig {
                spread: 0.0,
                ..Default::default()
            },
            RbfConfig {
                goal: -1.0,
                ..Default::default()
            },
            RbfConfig {
                max_neurons: Some(0),
                ..Default::default()
            },
            RbfConfig {
                rank_tol: -1.0,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                cfg.fit(&x, &t),
                Err(AssessError::InvalidSetting { .. })
            ));
        }
        let mut bad = x.as_slice().to_vec();
        bad[3] = f64::NAN;
        let err = RbfConfig::default()
            .fit(&Matrix::column(bad), &t)
            .unwrap_err();
        assert!(err.to_string().contains("row 3"), "{err}");
        let short = Matrix::column(vec![0.0; 4]);
        assert!(matches!(
            RbfConfig::default().fit(&x, &short),
            Err(AssessError::Shape { .. })
        ));
    }
}
