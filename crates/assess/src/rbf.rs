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

use std::ops::ControlFlow;

use faer::Mat;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::matrix::Matrix;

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
}

impl Default for RbfConfig {
    fn default() -> Self {
        Self {
            goal: 0.0,
            spread: 1.0,
            max_neurons: None,
            goal_metric: GoalMetric::Mse,
            rank_tol: 1e-12,
        }
    }
}

/// A trained network `y(x) = sum_k w_k exp(-(b |x - c_k|)^2) + w_0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

/// Gaussian of the distance as newrb computes it: `radbas(dist * b)`.
#[inline]
fn gaussian(squared_distance: f64, width: f64) -> f64 {
    let n = squared_distance.sqrt() * width;
    (-(n * n)).exp()
}

/// Inputs stored column by column, for the kernel loops.
struct Inputs {
    columns: Vec<Vec<f64>>,
    rows: usize,
    width: f64,
}

impl Inputs {
    fn new(x: &Matrix, width: f64) -> Self {
        let columns = (0..x.cols())
            .map(|c| (0..x.rows()).map(|i| x.get(i, c)).collect())
            .collect();
        Self {
            columns,
            rows: x.rows(),
            width,
        }
    }

    /// Candidate column p_j: the Gaussian of every row's distance to row j.
    fn kernel_column(&self, j: usize, out: &mut [f64]) {
        out.fill(0.0);
        for col in &self.columns {
            let centre = col[j];
            for (o, &v) in out.iter_mut().zip(col) {
                let d = v - centre;
                *o += d * d;
            }
        }
        for o in out.iter_mut() {
            *o = gaussian(*o, self.width);
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Target columns, one Vec per output.
fn target_columns(t: &Matrix) -> Vec<Vec<f64>> {
    (0..t.cols())
        .map(|s| (0..t.rows()).map(|i| t.get(i, s)).collect())
        .collect()
}

/// newrb's findLargeColumn score of one candidate: sum over outputs of the
/// squared error-reduction ratio `e_s = (p~'t_s)^2 / (t_s't_s p~'p~)`, NaN
/// counted as 0.
fn score(pt: &[f64], norm: f64, tt: &[f64]) -> f64 {
    pt.iter()
        .zip(tt)
        .map(|(a, t2)| {
            let e = a * a / (t2 * norm);
            if e.is_nan() { 0.0 } else { e * e }
        })
        .sum()
}

/// The orthogonal basis of the chosen columns and the running values.
struct Selection<'a> {
    inputs: &'a Inputs,
    targets: Vec<Vec<f64>>,
    /// t_s't_s per output.
    tt: Vec<f64>,
    /// p_j'p_j of every candidate.
    pp: Vec<f64>,
    /// Running p~_j'p~_j.
    norm: Vec<f64>,
    /// Running p~_j't_s, candidate-major (Q x S).
    pt: Vec<f64>,
    used: Vec<bool>,
    /// Bound on the error of the running values relative to p'p (norm) or
    /// |p||t| (p~'t). Each basis vector w_m is orthogonal to the earlier ones
    /// only to about eps Q |p_m| / |w_m| (modified Gram-Schmidt loses
    /// orthogonality in proportion to the cancellation), and its update of
    /// the running values inherits that relative error; the bound sums it
    /// over the basis (spec: the running values lose about eps p'p / p~'p~).
    tolerance: f64,
    /// Orthogonalized chosen columns w_m and their w_m'w_m.
    basis: Vec<Vec<f64>>,
    basis_norm: Vec<f64>,
    rank_tol: f64,
}

/// Rounding of one Q-term dot product relative to its magnitude: the worst
/// case, Q eps, with a margin. (The statistical sqrt(Q) eps is not enough:
/// on the paper's threshold network it lets a wrong third neuron through.)
fn dot_tolerance(q: usize) -> f64 {
    2.0 * f64::EPSILON * (q + 16) as f64
}

impl<'a> Selection<'a> {
    fn new(inputs: &'a Inputs, t: &Matrix, rank_tol: f64) -> Self {
        let q = inputs.rows;
        let targets = target_columns(t);
        let s = targets.len();
        let tt: Vec<f64> = targets.iter().map(|c| dot(c, c)).collect();
        let mut pp = vec![0.0; q];
        let mut pt = vec![0.0; q * s];
        pp.par_iter_mut()
            .zip(pt.par_chunks_mut(s))
            .enumerate()
            .for_each_init(
                || vec![0.0; q],
                |column, (j, (pp_j, pt_j))| {
                    inputs.kernel_column(j, column);
                    *pp_j = dot(column, column);
                    for (a, target) in pt_j.iter_mut().zip(&targets) {
                        *a = dot(column, target);
                    }
                },
            );
        Self {
            inputs,
            targets,
            tt,
            norm: pp.clone(),
            pp,
            pt,
            used: vec![false; q],
            tolerance: 2.0 * dot_tolerance(q),
            basis: Vec::new(),
            basis_norm: Vec::new(),
            rank_tol,
        }
    }

    fn outputs(&self) -> usize {
        self.tt.len()
    }

    /// p~_j by modified Gram-Schmidt against the basis in pick order.
    fn orthogonalized(&self, j: usize, column: &mut [f64]) {
        self.inputs.kernel_column(j, column);
        for (w, ww) in self.basis.iter().zip(&self.basis_norm) {
            let coefficient = dot(w, column) / ww;
            for (c, wi) in column.iter_mut().zip(w) {
                *c -= coefficient * wi;
            }
        }
    }

    /// Exact score of candidate j, `None` if not eligible.
    fn exact_score(&self, j: usize, column: &mut [f64]) -> Option<f64> {
        self.orthogonalized(j, column);
        let norm = dot(column, column);
        if self.rank_tol > 0.0 && norm <= self.rank_tol * self.pp[j] {
            return None;
        }
        let pt: Vec<f64> = self.targets.iter().map(|t| dot(column, t)).collect();
        Some(score(&pt, norm, &self.tt))
    }

    /// Picks the next centre: bounds on every running score, exact scores
    /// for the shortlist that could be best. `None`: no eligible candidate.
    fn pick(&self) -> Option<usize> {
        let s = self.outputs();
        let tolerance = self.tolerance;
        // (candidate, upper bound) of the possibly eligible, and the best
        // lower bound among the certainly eligible
        let bounds: Vec<(usize, f64, f64, bool)> = (0..self.used.len())
            .into_par_iter()
            .filter(|&j| !self.used[j])
            .filter_map(|j| {
                let pp = self.pp[j];
                let dn = tolerance * pp;
                let norm = self.norm[j];
                let threshold = self.rank_tol * pp;
                if self.rank_tol > 0.0 && norm + dn <= threshold {
                    return None;
                }
                let certain = norm - dn > threshold;
                let pt = &self.pt[j * s..(j + 1) * s];
                let (mut hi, mut lo) = (0.0, 0.0);
                for (a, t2) in pt.iter().zip(&self.tt) {
                    if *t2 == 0.0 {
                        continue;
                    }
                    let da = tolerance * (pp * t2).sqrt();
                    let e_hi = if norm - dn > 0.0 {
                        (a.abs() + da).powi(2) / (t2 * (norm - dn))
                    } else {
                        f64::INFINITY
                    };
                    let e_lo = (a.abs() - da).max(0.0).powi(2) / (t2 * (norm + dn));
                    hi += e_hi * e_hi;
                    lo += e_lo * e_lo;
                }
                Some((j, hi, lo, certain))
            })
            .collect();
        let best_lower = bounds
            .iter()
            .filter(|b| b.3)
            .map(|b| b.2)
            .fold(0.0, f64::max);
        let q = self.inputs.rows;
        bounds
            .par_iter()
            .filter(|b| b.1 >= best_lower)
            .map_init(
                || vec![0.0; q],
                |column, b| self.exact_score(b.0, column).map(|e| (b.0, e)),
            )
            .flatten()
            .reduce_with(|a, b| {
                // highest score, ties to the lowest index
                if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                    b
                } else {
                    a
                }
            })
            .map(|(j, _)| j)
    }

    /// Adds candidate j to the basis and updates the running values with
    /// c_j = w'p_j for every remaining candidate.
    fn add(&mut self, j: usize) {
        let q = self.inputs.rows;
        let mut w = vec![0.0; q];
        self.orthogonalized(j, &mut w);
        let ww = dot(&w, &w);
        let wt: Vec<f64> = self.targets.iter().map(|t| dot(&w, t)).collect();
        self.used[j] = true;
        let s = self.outputs();
        let inputs = self.inputs;
        let used = &self.used;
        self.norm
            .par_iter_mut()
            .zip(self.pt.par_chunks_mut(s))
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .for_each_init(
                || vec![0.0; q],
                |column, (i, (norm, pt))| {
                    inputs.kernel_column(i, column);
                    let c = dot(&w, column);
                    *norm -= c * c / ww;
                    for (a, wt_s) in pt.iter_mut().zip(&wt) {
                        *a -= c * wt_s / ww;
                    }
                },
            );
        self.tolerance += 4.0 * dot_tolerance(q) * (self.pp[j] / ww).sqrt();
        self.basis.push(w);
        self.basis_norm.push(ww);
    }
}

/// Output layer by rank-revealing least squares on `[Phi, 1]` (newrb's
/// solvelin2): thin SVD, singular values below eps * max(Q, K+1) * s_max
/// dropped (numpy's lstsq default). Returns (weights K x S, bias S, SSE).
fn solve_output_layer(phi: &[Vec<f64>], targets: &[Vec<f64>]) -> Result<(Matrix, Vec<f64>, f64)> {
    let q = targets[0].len();
    let k = phi.len();
    let design = Mat::from_fn(q, k + 1, |i, c| if c < k { phi[c][i] } else { 1.0 });
    let svd = design
        .thin_svd()
        .map_err(|e| AssessError::Numerical(format!("SVD of the RBF design failed: {e:?}")))?;
    let (u, v, sv) = (svd.U(), svd.V(), svd.S().column_vector());
    let n = k + 1;
    let rank_max = sv.nrows(); // min(Q, K + 1)
    let s_max = (0..rank_max).map(|i| sv[i]).fold(0.0, f64::max);
    let cutoff = f64::EPSILON * q.max(n) as f64 * s_max;
    let mut solution = vec![vec![0.0; n]; targets.len()];
    for (target, x) in targets.iter().zip(solution.iter_mut()) {
        for r in 0..rank_max {
            if sv[r] <= cutoff {
                continue;
            }
            let coefficient = (0..q).map(|i| u[(i, r)] * target[i]).sum::<f64>() / sv[r];
            for (c, xc) in x.iter_mut().enumerate() {
                *xc += v[(c, r)] * coefficient;
            }
        }
    }
    let mut sse = 0.0;
    for (target, x) in targets.iter().zip(&solution) {
        for (i, ti) in target.iter().enumerate() {
            let fit = x[k] + (0..k).map(|c| x[c] * phi[c][i]).sum::<f64>();
            sse += (ti - fit).powi(2);
        }
    }
    let s = targets.len();
    let weights = Matrix::new(
        k,
        s,
        (0..k)
            .flat_map(|c| solution.iter().map(move |x| x[c]))
            .collect(),
    )?;
    let bias = solution.iter().map(|x| x[k]).collect();
    Ok((weights, bias, sse))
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

    /// Trains a network on inputs `x` (Q x R) and targets `t` (Q x S).
    pub fn fit(&self, x: &Matrix, t: &Matrix) -> Result<RbfNetwork> {
        self.fit_with(x, t, &mut |_| ControlFlow::Continue(()))
    }

    /// [`Self::fit`], calling `monitor` with the neuron count after every
    /// pick; a `Break` stops training with [`AssessError::Cancelled`].
    pub fn fit_with(
        &self,
        x: &Matrix,
        t: &Matrix,
        monitor: &mut dyn FnMut(usize) -> ControlFlow<()>,
    ) -> Result<RbfNetwork> {
        self.validate()?;
        if x.rows() != t.rows() {
            return Err(AssessError::Shape {
                what: "RBF training data",
                detail: format!("{} input rows but {} target rows", x.rows(), t.rows()),
            });
        }
        if x.rows() == 0 || x.cols() == 0 || t.cols() == 0 {
            return Err(AssessError::TooShort {
                what: "RBF training data",
                needed: 1,
                got: 0,
            });
        }
        x.check_finite("RBF inputs")?;
        t.check_finite("RBF targets")?;
        let q = x.rows();
        let width = (-(0.5f64.ln())).sqrt() / self.spread;
        let limit = self.max_neurons.unwrap_or(q).min(q);
        let inputs = Inputs::new(x, width);
        let mut selection = Selection::new(&inputs, t, self.rank_tol);
        let mut phi: Vec<Vec<f64>> = Vec::new();
        let mut mse_history = Vec::new();
        let mut selected = Vec::new();
        let (mut weights, mut bias) = (Matrix::column(vec![]), vec![]);
        let entries = (q * t.cols()) as f64;
        let stop_reason = loop {
            let Some(j) = selection.pick() else {
                break StopReason::NoIndependentCandidate;
            };
            selection.add(j);
            selected.push(j);
            let mut column = vec![0.0; q];
            inputs.kernel_column(j, &mut column);
            phi.push(column);
            let (w, b, sse) = solve_output_layer(&phi, &selection.targets)?;
            (weights, bias) = (w, b);
            let mse = sse / entries;
            mse_history.push(mse);
            if monitor(phi.len()).is_break() {
                return Err(AssessError::Cancelled);
            }
            let performance = match self.goal_metric {
                GoalMetric::Mse => mse,
                GoalMetric::Sse => sse,
            };
            if phi.len() >= 2 && performance < self.goal {
                break StopReason::Goal;
            }
            if phi.len() >= limit {
                break StopReason::NeuronLimit;
            }
        };
        let centers = Matrix::new(
            selected.len(),
            x.cols(),
            selected.iter().flat_map(|&j| x.row(j).to_vec()).collect(),
        )?;
        Ok(RbfNetwork {
            centers,
            width,
            weights,
            bias,
            selected,
            mse_history,
            stop_reason,
        })
    }
}

impl RbfNetwork {
    /// Checks a network read from a file: R inputs, S outputs, consistent
    /// shapes, finite numbers, a positive width.
    pub fn validate(&self, name: &str, inputs: usize, outputs: usize) -> Result<()> {
        let bad = |what: String| Err(AssessError::ModelFile(format!("{name}: {what}")));
        let k = self.centers.rows();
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
    /// Allocation-free, for streaming; `x` and `out` must have R and S entries.
    pub fn predict_into(&self, x: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.bias);
        for k in 0..self.n_neurons() {
            let squared: f64 = self
                .centers
                .row(k)
                .iter()
                .zip(x)
                .map(|(c, v)| (v - c) * (v - c))
                .sum();
            let g = gaussian(squared, self.width);
            for (o, w) in out.iter_mut().zip(self.weights.row(k)) {
                *o += w * g;
            }
        }
    }

    /// The network on every row of `x` (Q x R), giving Q x S.
    pub fn predict(&self, x: &Matrix) -> Result<Matrix> {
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
        let mut out = vec![0.0; x.rows() * s];
        out.par_chunks_mut(s.max(1))
            .enumerate()
            .for_each(|(i, o)| self.predict_into(x.row(i), o));
        Matrix::new(x.rows(), s, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(q: usize) -> (Matrix, Matrix) {
        let x: Vec<f64> = (0..q).map(|i| i as f64 / (q - 1) as f64).collect();
        let t: Vec<f64> = x.iter().map(|v| (6.0 * v).sin()).collect();
        (Matrix::column(x), Matrix::column(t))
    }

    #[test]
    fn width_gives_half_at_spread() {
        let b = (-(0.5f64.ln())).sqrt() / 2.0;
        assert!((gaussian(4.0, b) - 0.5).abs() < 1e-15);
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
                .map(|i| gaussian((x.get(i, 0) - x.get(j, 0)).powi(2), b))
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
