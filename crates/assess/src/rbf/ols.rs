//! Training by forward orthogonal least squares (the `train` feature): the
//! O(Q * MN) form of newrb's selection described in the parent module.

use std::ops::ControlFlow;

use faer::Mat;
use rayon::prelude::*;

use super::{GoalMetric, RbfConfig, RbfNetwork, StopReason, gaussian};
use crate::error::{AssessError, Result};
use crate::matrix::Matrix;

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

pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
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
