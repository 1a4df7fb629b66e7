//! Training by forward orthogonal least squares (the `train` feature): the
//! O(Q * MN) form of newrb's selection described in the parent module.
//!
//! Every number here is the same on every machine (spec `method.md`,
//! "Reproducibility"): the kernel products come from [`Kernel`] (fixed
//! lanes, tiles and sum order), dot products from [`linalg::dot`], the
//! output layer from [`linalg`]'s QR and Jacobi SVD; the parallel loops
//! only split work whose parts are computed independently, and the one
//! parallel reduction (the best candidate) is a total order.

use std::ops::ControlFlow;

use rayon::prelude::*;

use super::kernel::{Accuracy, Kernel};
use super::{GoalMetric, MAX_TIES, RbfConfig, RbfNetwork, StopReason};
use crate::error::{AssessError, Result};
use crate::linalg::{self, Qr, dot};
use crate::matrix::{Matrix, MatrixRef, zeros};
use crate::simd::Level;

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

/// Bounds [lo, hi] on a score whose p~'p~ is `norm` and p~'t is `pt`, each
/// uncertain by `tolerance` relative to p'p and |p||t| respectively.
fn score_bounds(pt: &[f64], norm: f64, pp: f64, tt: &[f64], tolerance: f64) -> (f64, f64) {
    let dn = tolerance * pp;
    let (mut hi, mut lo) = (0.0, 0.0);
    for (a, t2) in pt.iter().zip(tt) {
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
    (lo, hi)
}

/// Rounding of one of the selection's Q-term sums (a kernel product or a
/// [`dot`]) relative to its magnitude, from its summation depth (the most
/// roundings any one term goes through: [`Kernel::sum_depth`],
/// [`linalg::dot_depth`]): the worst case, depth eps, with a margin. (The
/// statistical sqrt(Q) eps is not enough: on the paper's threshold network
/// it lets a wrong third neuron through.) A sum of Q terms in eight partial
/// sums has depth Q / 8 + 4; until issue 10 the bound used Q itself, up to
/// eight times looser than it need be.
fn dot_tolerance(depth: usize) -> f64 {
    2.0 * f64::EPSILON * (depth + 16) as f64
}

/// The typical rounding of an exact score's p~'p~ and p~'t (relative to
/// p'p and |p||t|): a Q-term dot product rounds by about sqrt(Q) eps, with
/// a factor 4. Two correct implementations (other summation orders, other
/// BLAS kernels) give scores about this far apart, so candidates whose
/// scores lie within it of the pick's are reported as ties
/// ([`RbfNetwork::pick_ties`]). The selection itself uses the worst case
/// ([`dot_tolerance`]): the picks are exact for the computed kernel.
fn tie_tolerance(q: usize) -> f64 {
    4.0 * f64::EPSILON * ((q + 16) as f64).sqrt()
}

/// One pick: the candidate, its exact score, the typical rounding of that
/// score (score minus its lower bound, [`tie_tolerance`]), and the
/// candidates whose scores' upper bounds reach the pick's lower bound.
struct Pick {
    index: usize,
    score: f64,
    tolerance: f64,
    ties: Vec<usize>,
}

/// The orthogonal basis of the chosen columns and the running values.
struct Selection<'a> {
    kernel: &'a Kernel,
    /// Target columns (padded with zeros), one per output.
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
    /// |p||t| (p~'t), after k picks: `(2 + 5k) g + 5k r + k eta`, g the
    /// worst-case rounding of a Q-term sum ([`Self::rounding`]), r the
    /// relative error of the entries each pick's product is computed from
    /// ([`Self::ranking`]), eta the largest measured |w_a'w_b| /
    /// (|w_a||w_b|) of the basis (plus g). Each pick's c = w'p is off by at
    /// most (g + r) |w||p| (the entries' part: sum_i |dK_ij w_i| <=
    /// r sum_i K_ij |w_i| <= r |p||w| by Cauchy-Schwarz, K_ij >= 0), so its
    /// term c^2/w'w by 2 (g + r) p'p (and c w't/w'w by 2 (g + r) |p||t|),
    /// counted as 5 (g + r) with the rest; the exact recompute's
    /// Gram-Schmidt rounds by k g more; and Pythagoras, which the running
    /// values assume, holds up to the cross terms sum c_a c_b w_a'w_b /
    /// (w_a'w_a w_b'w_b) <= k eta p'p (Cauchy-Schwarz). The basis is
    /// orthogonalized twice ("twice is enough"), so eta stays at rounding
    /// level however ill-conditioned the chosen columns are.
    tolerance: f64,
    /// g: the worst-case rounding of the deepest of the selection's sums
    /// ([`dot_tolerance`]).
    rounding: f64,
    /// r: the relative error of the entries of the products after each
    /// pick ([`Accuracy::Ranking`], [`Kernel::ranking_error`]). The first
    /// product, of the targets, and p'p are exact: the rank rule and the
    /// exact scores' bounds use p'p.
    ranking: f64,
    /// The largest orthogonality loss of the basis measured so far, plus g.
    eta: f64,
    /// Whether the running values still lack the last basis vector.
    stale: bool,
    /// Orthogonalized chosen columns w_m (padded) and their w_m'w_m.
    basis: Vec<Vec<f64>>,
    basis_norm: Vec<f64>,
    rank_tol: f64,
}

impl<'a> Selection<'a> {
    fn new(
        kernel: &'a Kernel,
        targets: Vec<Vec<f64>>,
        rank_tol: f64,
        beat: &mut dyn FnMut() -> ControlFlow<()>,
    ) -> Result<Self> {
        let q = kernel.rows();
        let tt: Vec<f64> = targets.iter().map(|c| dot(c, c)).collect();
        let vectors: Vec<&[f64]> = targets.iter().map(Vec::as_slice).collect();
        let (products, mut pp) = kernel.products(&vectors, true, Accuracy::Exact, beat)?;
        pp.truncate(q);
        let s = targets.len();
        let mut pt = zeros(q * s, "running p~'t")?;
        for (j, pt_j) in pt.chunks_mut(s).enumerate() {
            for (a, product) in pt_j.iter_mut().zip(&products) {
                *a = product[j];
            }
        }
        let depth = kernel
            .sum_depth()
            .max(linalg::dot_depth(kernel.padded_rows()));
        let rounding = dot_tolerance(depth);
        Ok(Self {
            kernel,
            targets,
            tt,
            norm: pp.clone(),
            pp,
            pt,
            used: vec![false; q],
            tolerance: 2.0 * rounding,
            rounding,
            ranking: kernel.ranking_error(),
            eta: 0.0,
            stale: false,
            basis: Vec::new(),
            basis_norm: Vec::new(),
            rank_tol,
        })
    }

    fn outputs(&self) -> usize {
        self.tt.len()
    }

    /// p_j, padded with zeros.
    fn candidate(&self, j: usize, column: &mut [f64]) {
        self.kernel.column(j, column);
        let q = self.kernel.rows();
        column[q..].fill(0.0);
    }

    /// One modified Gram-Schmidt pass of `column` against the basis.
    fn project_out(&self, column: &mut [f64]) {
        for (w, ww) in self.basis.iter().zip(&self.basis_norm) {
            let coefficient = dot(w, column) / ww;
            for (c, wi) in column.iter_mut().zip(w) {
                *c -= coefficient * wi;
            }
        }
    }

    /// p~_j't_s and p~_j'p~_j of the column in `column`.
    fn projections(&self, column: &[f64]) -> (Vec<f64>, f64) {
        let pt = self.targets.iter().map(|t| dot(column, t)).collect();
        (pt, dot(column, column))
    }

    /// The exact score of candidate j, p~_j by modified Gram-Schmidt in
    /// pick order, twice ("twice is enough"), with its rounding bounds
    /// (lower, upper) for the ties: the typical rounding
    /// ([`tie_tolerance`]) plus the change the second pass made (what one
    /// pass, as newrb does, gets wrong). `None` if not eligible.
    fn exact_score(&self, j: usize, column: &mut [f64]) -> Option<(f64, f64, f64)> {
        self.candidate(j, column);
        self.project_out(column);
        let (pt1, norm1) = self.projections(column);
        self.project_out(column);
        let (pt, norm) = self.projections(column);
        if self.rank_tol > 0.0 && norm <= self.rank_tol * self.pp[j] {
            return None;
        }
        let e = score(&pt, norm, &self.tt);
        let one_pass = (score(&pt1, norm1, &self.tt) - e).abs();
        let rounding = tie_tolerance(self.kernel.rows());
        let (lo, hi) = score_bounds(&pt, norm, self.pp[j], &self.tt, rounding);
        Some((e, lo - one_pass, hi + one_pass))
    }

    /// Picks the next centre: bounds on every running score, exact scores
    /// for the shortlist that could be best. `None`: no eligible candidate.
    fn pick(&self) -> Option<Pick> {
        let s = self.outputs();
        let tolerance = self.tolerance;
        // (candidate, upper bound, lower bound, certainly eligible)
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
                let (lo, hi) = score_bounds(pt, norm, pp, &self.tt, tolerance);
                Some((j, hi, lo, certain))
            })
            .collect();
        let best_lower = bounds
            .iter()
            .filter(|b| b.3)
            .map(|b| b.2)
            .fold(0.0, f64::max);
        let padded = self.kernel.padded_rows();
        // exact (candidate, score, lower, upper) of the shortlist
        let exact: Vec<(usize, f64, f64, f64)> = bounds
            .par_iter()
            .filter(|b| b.1 >= best_lower)
            .map_init(
                || vec![0.0; padded],
                |column, b| {
                    self.exact_score(b.0, column)
                        .map(|(e, lo, hi)| (b.0, e, lo, hi))
                },
            )
            .flatten()
            .collect();
        // highest score, ties to the lowest index (a total order)
        let best = exact.iter().copied().reduce(|a, b| {
            if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                b
            } else {
                a
            }
        })?;
        let mut ties: Vec<(usize, f64)> = exact
            .iter()
            .filter(|c| c.0 != best.0 && c.3 >= best.2)
            .map(|c| (c.0, c.1))
            .collect();
        ties.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        ties.truncate(MAX_TIES);
        Some(Pick {
            index: best.0,
            score: best.1,
            tolerance: best.1 - best.2,
            ties: ties.into_iter().map(|t| t.0).collect(),
        })
    }

    /// Adds candidate j to the basis, orthogonalized twice; the running
    /// values follow in [`Self::refresh`].
    fn add(&mut self, j: usize) -> Result<()> {
        let g = self.rounding;
        let mut w = zeros(self.kernel.padded_rows(), "basis vector")?;
        self.candidate(j, &mut w);
        self.project_out(&mut w);
        self.project_out(&mut w);
        let ww = dot(&w, &w);
        for (b, bb) in self.basis.iter().zip(&self.basis_norm) {
            let loss = dot(&w, b).abs() / (ww * bb).sqrt();
            self.eta = self.eta.max(loss + g);
        }
        self.used[j] = true;
        self.basis.push(w);
        self.basis_norm.push(ww);
        self.stale = true;
        let k = self.basis.len() as f64;
        self.tolerance = (2.0 + 5.0 * k) * g + 5.0 * k * self.ranking + k * self.eta;
        Ok(())
    }

    /// Brings the running values up to the last basis vector w: subtracts
    /// c^2 / w'w and c w't / w'w with c = K w. Done when the next pick needs
    /// it, so that the last pick of a fit costs no kernel product.
    fn refresh(&mut self, beat: &mut dyn FnMut() -> ControlFlow<()>) -> Result<()> {
        if !self.stale {
            return Ok(());
        }
        let (Some(w), Some(&ww)) = (self.basis.last(), self.basis_norm.last()) else {
            return Ok(());
        };
        let wt: Vec<f64> = self.targets.iter().map(|t| dot(w, t)).collect();
        let (products, _) = self.kernel.products(&[w], false, Accuracy::Ranking, beat)?;
        let c = &products[0];
        let s = self.outputs();
        let used = &self.used;
        self.norm
            .par_iter_mut()
            .zip(self.pt.par_chunks_mut(s))
            .enumerate()
            .filter(|(i, _)| !used[*i])
            .for_each(|(i, (norm, pt))| {
                let ci = c[i];
                *norm -= ci * ci / ww;
                for (a, wt_s) in pt.iter_mut().zip(&wt) {
                    *a -= ci * wt_s / ww;
                }
            });
        self.stale = false;
        Ok(())
    }
}

/// Targets are at most this large (and, unless all 0, at least its inverse),
/// so that their squares and the MSE are numbers.
const TARGET_RANGE: f64 = 1e150;

/// Exact power-of-two scale that brings the largest |t| of a target column
/// into [2^-400, 2^400] (1 when it is there already, or all zero): sums of
/// squares cannot overflow or underflow, and the picks and the fit are
/// unchanged since scaling by a power of two is exact.
fn target_scale(column: &[f64]) -> f64 {
    let largest = column.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let limit = 2f64.powi(400);
    if largest == 0.0 || (largest > 1.0 / limit && largest < limit) {
        return 1.0;
    }
    crate::math::unit_scale(largest)
}

impl RbfConfig {
    /// Trains a network on inputs `x` (Q x R) and targets `t` (Q x S).
    pub fn fit<'a>(
        &self,
        x: impl Into<MatrixRef<'a>>,
        t: impl Into<MatrixRef<'a>>,
    ) -> Result<RbfNetwork> {
        self.fit_with(x, t, &mut |_| ControlFlow::Continue(()))
    }

    /// [`Self::fit`], calling `monitor` with the neuron count after every
    /// pick and in between (at least every few milliseconds of work); a
    /// `Break` stops training with [`AssessError::Cancelled`].
    pub fn fit_with<'a>(
        &self,
        x: impl Into<MatrixRef<'a>>,
        t: impl Into<MatrixRef<'a>>,
        monitor: &mut dyn FnMut(usize) -> ControlFlow<()>,
    ) -> Result<RbfNetwork> {
        self.fit_at(x.into(), t.into(), Level::active(), monitor)
    }

    /// [`Self::fit_with`] with the kernels compiled for `level`.
    pub(crate) fn fit_at(
        &self,
        x: MatrixRef<'_>,
        t: MatrixRef<'_>,
        level: Level,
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
                what: "RBF training data (rows, input columns and target columns)",
                needed: 1,
                got: 0,
            });
        }
        x.check_finite("RBF inputs")?;
        t.check_finite("RBF targets")?;
        let q = x.rows();
        // b = sqrt(-ln 0.5) / spread
        let width = std::f64::consts::LN_2.sqrt() / self.spread;
        let limit = self.max_neurons.unwrap_or(q).min(q);
        let cache = self.kernel_cache_mb.saturating_mul(1 << 20);
        let kernel = Kernel::new(x, width, level, cache, &mut || monitor(0))?;
        let padded = kernel.padded_rows();
        let mut scales = Vec::with_capacity(t.cols());
        let mut targets = Vec::with_capacity(t.cols());
        for s in 0..t.cols() {
            let mut column = zeros(padded, "RBF targets")?;
            for (i, c) in column.iter_mut().take(q).enumerate() {
                *c = t.get(i, s);
            }
            let largest = column.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if largest > TARGET_RANGE || (largest > 0.0 && largest < 1.0 / TARGET_RANGE) {
                return Err(AssessError::OutOfRange {
                    what: "RBF targets",
                    position: format!("column {s}"),
                    value: largest,
                    reason: "their squares (the MSE) are beyond the floating-point range; \
                             rescale them"
                        .into(),
                });
            }
            let scale = target_scale(&column);
            for c in column.iter_mut() {
                *c *= scale;
            }
            scales.push(scale);
            targets.push(column);
        }
        let mut selection = Selection::new(&kernel, targets, self.rank_tol, &mut || monitor(0))?;
        let real_targets: Vec<Vec<f64>> =
            selection.targets.iter().map(|c| c[..q].to_vec()).collect();
        let mut qr = Qr::new(q, real_targets.clone());
        qr.push(&vec![1.0; q]);
        let mut phi: Vec<Vec<f64>> = Vec::new();
        let mut history = History::default();
        let (mut weights, mut bias) = (Matrix::column(vec![]), vec![]);
        let entries = (q * t.cols()) as f64;
        let mut picks = 0;
        let stop_reason = loop {
            selection.refresh(&mut || monitor(picks))?;
            let Some(pick) = selection.pick() else {
                break StopReason::NoIndependentCandidate;
            };
            let j = pick.index;
            selection.add(j)?;
            let mut column = zeros(padded, "RBF design column")?;
            kernel.column(j, &mut column);
            column.truncate(q);
            qr.push(&column);
            phi.push(column);
            picks = phi.len();
            let (w, b, sse) = output_layer(&qr, &phi, &real_targets, &scales)?;
            (weights, bias) = (w, b);
            let mse = sse / entries;
            history.push(j, mse, pick);
            if monitor(picks).is_break() {
                return Err(AssessError::Cancelled);
            }
            let performance = match self.goal_metric {
                GoalMetric::Mse => mse,
                GoalMetric::Sse => sse,
            };
            if picks >= 2 && performance < self.goal {
                break StopReason::Goal;
            }
            if picks >= limit {
                break StopReason::NeuronLimit;
            }
        };
        let centers = Matrix::new(
            history.selected.len(),
            x.cols(),
            history
                .selected
                .iter()
                .flat_map(|&j| x.row(j).to_vec())
                .collect(),
        )?;
        Ok(RbfNetwork {
            centers,
            width,
            weights,
            bias,
            selected: history.selected,
            mse_history: history.mse,
            stop_reason,
            pick_scores: history.scores,
            pick_tolerances: history.tolerances,
            pick_ties: history.ties,
        })
    }
}

/// What the network records of each pick.
#[derive(Default)]
struct History {
    selected: Vec<usize>,
    mse: Vec<f64>,
    scores: Vec<f64>,
    tolerances: Vec<f64>,
    ties: Vec<Vec<usize>>,
}

impl History {
    fn push(&mut self, j: usize, mse: f64, pick: Pick) {
        self.selected.push(j);
        self.mse.push(mse);
        self.scores.push(pick.score);
        self.tolerances.push(pick.tolerance);
        self.ties.push(pick.ties);
    }
}

/// Output layer on `[1, Phi]` by rank-revealing least squares (newrb's
/// solvelin2; [`linalg::min_norm_solve`]), in the targets' original scale.
/// Returns (weights K x S, bias S, SSE over all rows and outputs).
fn output_layer(
    qr: &Qr,
    phi: &[Vec<f64>],
    targets: &[Vec<f64>],
    scales: &[f64],
) -> Result<(Matrix, Vec<f64>, f64)> {
    let solutions = linalg::min_norm_solve(qr)?;
    let k = phi.len();
    let mut sse = 0.0;
    for ((target, x), scale) in targets.iter().zip(&solutions).zip(scales) {
        let mut sse_s = 0.0;
        for (i, ti) in target.iter().enumerate() {
            let mut fit = x[0];
            for (c, column) in phi.iter().enumerate() {
                fit += x[c + 1] * column[i];
            }
            sse_s += (ti - fit).powi(2);
        }
        sse += sse_s / (scale * scale);
    }
    let s = targets.len();
    let weights = Matrix::new(
        k,
        s,
        (0..k)
            .flat_map(|c| {
                solutions
                    .iter()
                    .zip(scales)
                    .map(move |(x, scale)| x[c + 1] / scale)
            })
            .collect(),
    )?;
    let bias = solutions
        .iter()
        .zip(scales)
        .map(|(x, scale)| x[0] / scale)
        .collect();
    Ok((weights, bias, sse))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::Level;

    fn go() -> ControlFlow<()> {
        ControlFlow::Continue(())
    }

    /// Q points in [-1, 1]^4 (a fixed LCG), the first `near` of them
    /// repeated at a distance of `offset`, and a smooth target.
    fn problem(q: usize, near: usize, offset: f64) -> (Matrix, Vec<f64>) {
        let mut unit = crate::test_data::uniform(7);
        let mut uniform = || unit() * 2.0 - 1.0;
        let mut x: Vec<f64> = (0..(q - near) * 4).map(|_| uniform()).collect();
        for i in 0..near * 4 {
            x.push(x[i] + offset * uniform());
        }
        let t = (0..q)
            .map(|i| (2.0 * x[4 * i]).sin() * x[4 * i + 1].cos() + x[4 * i + 2] * x[4 * i + 3])
            .collect();
        (Matrix::new(q, 4, x).unwrap(), t)
    }

    /// Q points evenly on [-1, 1] and an even target: each candidate's
    /// mirror image has the same score, up to rounding.
    fn mirrored(q: usize) -> (Matrix, Vec<f64>) {
        let x: Vec<f64> = (0..q)
            .map(|i| -1.0 + 2.0 * i as f64 / (q - 1) as f64)
            .collect();
        let t = x.iter().map(|v| (3.0 * v).cos() + v * v).collect();
        (Matrix::column(x), t)
    }

    fn selection<'a>(kernel: &'a Kernel, t: &[f64], rank_tol: f64) -> Selection<'a> {
        let mut target = vec![0.0; kernel.padded_rows()];
        target[..t.len()].copy_from_slice(t);
        Selection::new(kernel, vec![target], rank_tol, &mut go).unwrap()
    }

    /// The picks as the fit makes them: running values, the shortlist
    /// their bounds leave, exact scores for it.
    fn shortlisted(kernel: &Kernel, t: &[f64], rank_tol: f64, picks: usize) -> Vec<usize> {
        let mut s = selection(kernel, t, rank_tol);
        let mut chosen = vec![];
        for _ in 0..picks {
            s.refresh(&mut go).unwrap();
            let Some(pick) = s.pick() else { break };
            s.add(pick.index).unwrap();
            chosen.push(pick.index);
        }
        chosen
    }

    /// The picks with every eligible candidate scored exactly at every step.
    fn exhaustive(kernel: &Kernel, t: &[f64], rank_tol: f64, picks: usize) -> Vec<usize> {
        let mut s = selection(kernel, t, rank_tol);
        let mut column = vec![0.0; kernel.padded_rows()];
        let mut chosen = vec![];
        for _ in 0..picks {
            let best = (0..kernel.rows())
                .filter(|&j| !s.used[j])
                .filter_map(|j| s.exact_score(j, &mut column).map(|(e, ..)| (j, e)))
                .reduce(|a, b| {
                    if b.1 > a.1 || (b.1 == a.1 && b.0 < a.0) {
                        b
                    } else {
                        a
                    }
                });
            let Some((j, _)) = best else { break };
            s.add(j).unwrap();
            chosen.push(j);
        }
        chosen
    }

    /// The bound the shortlist rests on: after every pick, each running
    /// p~'p~ and p~'t is within the tolerance (relative to p'p and |p||t|)
    /// of the one Gram-Schmidt gives, from exact products (a cached
    /// kernel) and from ranking ones (computed).
    #[test]
    fn running_values_stay_within_their_tolerance() {
        for (name, (x, t), spread) in [
            ("smooth", problem(1200, 0, 0.0), 2.0),
            ("near rows at 1e-4", problem(900, 300, 1e-4), 1.0),
        ] {
            let width = std::f64::consts::LN_2.sqrt() / spread;
            for cache in [0, usize::MAX] {
                let kernel = Kernel::new(x.view(), width, Level::active(), cache, &mut go).unwrap();
                let mut s = selection(&kernel, &t, 1e-12);
                let mut column = vec![0.0; kernel.padded_rows()];
                let mut worst = 0.0f64;
                for _ in 0..30 {
                    s.refresh(&mut go).unwrap();
                    for j in (0..kernel.rows()).step_by(7).filter(|&j| !s.used[j]) {
                        s.candidate(j, &mut column);
                        s.project_out(&mut column);
                        s.project_out(&mut column);
                        let (pt, norm) = s.projections(&column);
                        let pp = s.pp[j];
                        let scale = (pp * s.tt[0]).sqrt();
                        let off =
                            ((s.norm[j] - norm).abs() / pp).max((s.pt[j] - pt[0]).abs() / scale);
                        worst = worst.max(off / s.tolerance);
                    }
                    let pick = s.pick().unwrap();
                    s.add(pick.index).unwrap();
                }
                assert!(
                    worst <= 1.0,
                    "{name}, cache {cache}: {worst} of the tolerance"
                );
            }
        }
    }

    /// The running values' bounds ([`dot_tolerance`] of the sums' depth)
    /// never leave out the best exact score: the shortlist gives the
    /// picks of scoring every candidate exactly, on smooth kernels whose
    /// late picks have p~'p~ far below p'p, on near-duplicate rows, and on
    /// mirrored problems, whose candidates tie in pairs up to rounding (no
    /// bound at all picks differently there).
    #[test]
    fn the_shortlist_keeps_the_best_candidate() {
        let cases = [
            ("smooth", problem(1200, 0, 0.0), 2.0, 1e-12, 45),
            (
                "smooth, newrb's rank rule",
                problem(1200, 0, 0.0),
                4.0,
                0.0,
                30,
            ),
            ("near rows at 1e-4", problem(900, 300, 1e-4), 1.0, 1e-12, 40),
            ("near rows at 1e-7", problem(900, 300, 1e-7), 3.0, 0.0, 30),
            ("mirrored", mirrored(401), 0.3, 1e-12, 40),
            ("mirrored, newrb's rank rule", mirrored(400), 1.0, 0.0, 30),
        ];
        for (name, (x, t), spread, rank_tol, picks) in cases {
            let width = std::f64::consts::LN_2.sqrt() / spread;
            let kernel = Kernel::new(x.view(), width, Level::active(), 0, &mut go).unwrap();
            let want = exhaustive(&kernel, &t, rank_tol, picks);
            assert!(want.len() >= 20, "{name}: {} picks", want.len());
            assert_eq!(shortlisted(&kernel, &t, rank_tol, picks), want, "{name}");
        }
    }
}
