//! Naming the fault (beyond the paper): which part fails, from the way a
//! spot deviates from the healthy model of its own axis and condition
//! (docs/diagnosis.md).
//!
//! - **Deviation.** A spot's health input `x` ([`crate::health`]) measured
//!   against its model's health space: standardised, `z = (x - mean) / sd`,
//!   and whitened by the inverse square root of the correlation, `d =
//!   C^(-1/2) z` ([`Whitening`]). Its length is the distance D of the
//!   health index and the alarm; its coordinates are each feature's share
//!   of it, in units of the healthy spread. Of the whitenings that give
//!   `|d| = D`, this one (ZCA-cor) keeps each coordinate closest to its own
//!   standardised feature (Kessy, Lewin and Strimmer 2018, "Optimal
//!   whitening and decorrelation"), so the coordinates keep the features'
//!   meaning from one model to another.
//! - **Signature.** The size `|d|` grows with the severity of a fault; its
//!   direction `u = d / |d|` names it. A fault's signature is the Gaussian
//!   of its spots' directions: their mean and covariance, the covariance
//!   shrunk towards a multiple of the identity by Ledoit and Wolf's (2004)
//!   estimated intensity (a well-conditioned estimate from few spots, no
//!   setting to tune).
//! - **Naming.** A spot's direction gets each signature's likelihood; the
//!   probabilities are their shares (equal priors), the name the most
//!   probable.
//! - **Unknown.** `Q = (u - m)' S^-1 (u - m)`, the squared distance of a
//!   direction to a signature, is set a limit per signature out of sample,
//!   as the alarm's distance limit is: `Q` of each training spot to the
//!   signature fitted without its fold (its Assessment, when the label has
//!   several; else 10 folds of spots), on the log scale, the
//!   one-sided normal tolerance factor for `unknown_rate` at `confidence`:
//!   `ln Q_lim = mean + k sd`. A spot beyond the limit of every signature is
//!   unknown: a known fault is called unknown with probability at most
//!   about `unknown_rate`.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::health::tolerance_factor;
use crate::matrix::{Matrix, MatrixRef};
use crate::model_file::{in_file, read_text, sealed, unsealed, write_atomically};
use crate::mts::MahalanobisSpace;
use crate::settings::MIN_FALSE_ALARM_RATE;

/// The label of a spot that is not in alarm.
pub const NORMAL: &str = "normal";
/// The label of a spot in alarm far from every signature.
pub const UNKNOWN: &str = "unknown";
/// Identifies a diagnoser file.
pub const FORMAT: &str = "hsa-diagnoser";
/// The diagnoser-file version this build writes; it reads 1 and 2.
/// Version 2 adds the file's `checksum`, as a model file's version 6
/// ([`crate::model_file::VERSION`]).
pub const VERSION: u32 = 2;
/// The fewest spots a signature's component is learnt from.
pub const MIN_SPOTS: usize = 5;
/// The most components of one signature (examples of one label).
pub const MAX_COMPONENTS: usize = 64;
/// Entries of the components' projections computed side by side.
const BLOCK: usize = 8;
/// The folds of the out-of-sample limit of a signature (fewer when it has
/// fewer spots: one spot per fold).
pub const FOLDS: usize = 10;

/// The ZCA-cor whitening of a health space: `d = W (x - mean) / sd`,
/// `W = C^(-1/2)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Whitening {
    mean: Vec<f64>,
    std: Vec<f64>,
    /// W, k x k, symmetric.
    matrix: Matrix,
}

impl Whitening {
    /// The whitening of `space` from the eigen-decomposition of its
    /// correlation (nalgebra's symmetric eigensolver: no CPU dispatch).
    pub fn new(space: &MahalanobisSpace) -> Result<Self> {
        let k = space.n_features();
        let c = nalgebra::DMatrix::from_row_slice(k, k, space.correlation.as_slice());
        let eigen = c.symmetric_eigen();
        if eigen
            .eigenvalues
            .iter()
            .any(|l| !(*l > 0.0 && l.is_finite()))
        {
            return Err(AssessError::Singular(
                "the health space's correlation is not positive definite".into(),
            ));
        }
        let v = &eigen.eigenvectors;
        let mut w = vec![0.0; k * k];
        for a in 0..k {
            for b in a..k {
                let value: f64 = (0..k)
                    .map(|j| v[(a, j)] * v[(b, j)] / eigen.eigenvalues[j].sqrt())
                    .sum();
                w[a * k + b] = value;
                w[b * k + a] = value;
            }
        }
        Ok(Self {
            mean: space.mean.clone(),
            std: space.std.clone(),
            matrix: Matrix::new(k, k, w)?,
        })
    }

    /// The deviation of a health input into `out` (both k long); `z`
    /// is scratch of k.
    pub fn deviation_into(&self, input: &[f64], z: &mut [f64], out: &mut [f64]) {
        for (j, zj) in z.iter_mut().enumerate() {
            *zj = (input[j] - self.mean[j]) / self.std[j];
        }
        for (a, o) in out.iter_mut().enumerate() {
            *o = self
                .matrix
                .row(a)
                .iter()
                .zip(z.iter())
                .map(|(w, z)| w * z)
                .sum();
        }
    }
}

/// What a spot in alarm is named: a signature (its index in
/// [`Diagnoser::labels`]) or unknown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    Known(usize),
    Unknown,
}

/// One component of a fault's signature: the Gaussian of the directions
/// of the spots of one example (an Assessment: a severity, a condition).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// The spots it was learnt from.
    pub spots: usize,
    /// Mean direction m (the mean of unit vectors: its length < 1 says how
    /// much the directions spread).
    pub mean: Vec<f64>,
    /// The shrunk covariance S of the directions, k x k.
    pub covariance: Matrix,
    /// Ledoit and Wolf's shrinkage intensity in [0, 1].
    pub shrinkage: f64,
    /// The median size |d| of its spots.
    pub median_size: f64,
    /// The limit on Q beyond which a spot is not of this component.
    pub limit: f64,
    /// Eigenvalues of S.
    eigenvalues: Vec<f64>,
    /// Its eigenvectors as columns, row-major (entry i * k + j: eigenvector
    /// j's coordinate i), so that `V'u` sums column by column.
    eigenvectors: Vec<f64>,
    /// V'm.
    centre: Vec<f64>,
}

impl Component {
    fn new(
        label: &str,
        spots: usize,
        mean: Vec<f64>,
        covariance: Matrix,
        shrinkage: f64,
        median_size: f64,
        limit: f64,
    ) -> Result<Self> {
        let k = mean.len();
        let eigen =
            nalgebra::DMatrix::from_row_slice(k, k, covariance.as_slice()).symmetric_eigen();
        if eigen
            .eigenvalues
            .iter()
            .any(|l| !(*l > 0.0 && l.is_finite()))
        {
            return Err(AssessError::Singular(format!(
                "the directions of the spots of {label:?} do not spread: no covariance to learn"
            )));
        }
        let eigenvectors: Vec<f64> = (0..k * k)
            .map(|e| eigen.eigenvectors[(e / k, e % k)])
            .collect();
        let centre = (0..k)
            .map(|j| (0..k).map(|i| eigenvectors[i * k + j] * mean[i]).sum())
            .collect();
        Ok(Self {
            spots,
            mean,
            covariance,
            shrinkage,
            median_size,
            limit,
            eigenvalues: eigen.eigenvalues.iter().copied().collect(),
            eigenvectors,
            centre,
        })
    }

    /// Q, the squared distance of direction `u` of a spot of size `size` to
    /// the component, and ln det of the covariance it is measured in: `S +
    /// I / size^2` (the healthy spread of a deviation is the identity, so
    /// a spot's direction wavers by about 1 / size in every direction).
    pub fn distance(&self, u: &[f64], size: f64, r: &mut [f64]) -> (f64, f64) {
        let k = self.mean.len();
        // r = V'u - V'm, one coordinate i of u at a time: each r_j sums in
        // the order of i (the same bits at every vector width), and the
        // sums over j proceed side by side
        r.copy_from_slice(&self.centre);
        for x in r.iter_mut() {
            *x = -*x;
        }
        for (i, ui) in u.iter().enumerate() {
            let column = &self.eigenvectors[i * k..(i + 1) * k];
            for (x, v) in r.iter_mut().zip(column) {
                *x += v * ui;
            }
        }
        let noise = 1.0 / (size * size);
        let (mut q, mut det) = (0.0, 1.0);
        for (x, lambda) in r.iter().zip(&self.eigenvalues) {
            let variance = lambda + noise;
            q += x * x / variance;
            det *= variance;
        }
        (q, hsa_math::ln(det))
    }

    /// The component of the directions `x` (n x k) of spots of sizes
    /// `sizes`: their mean and Ledoit-Wolf covariance.
    fn learn(label: &str, x: MatrixRef<'_>, sizes: &[f64], limit: f64) -> Result<Self> {
        let (mean, covariance, shrinkage) = ledoit_wolf(x)?;
        let median = crate::cv::median(sizes)?;
        Self::new(label, x.rows(), mean, covariance, shrinkage, median, limit)
    }
}

/// One fault's signature: a mixture, with equal weights, of the Gaussians
/// of its examples' directions (one component per example with at least
/// [`MIN_SPOTS`] spots, the spots of smaller ones pooled into one more).
/// Examples at several severities or conditions make a signature that
/// follows the fault's direction as it changes with them.
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    /// The fault's name.
    pub label: String,
    pub components: Vec<Component>,
}

impl Signature {}

/// Mean and Ledoit-Wolf covariance of the rows of `x` (n x k): the sample
/// covariance `S = X_c' X_c / n` shrunk towards `mu I`, `mu = tr S / k`,
/// by `s = min(b2, d2) / d2`, `d2 = |S - mu I|^2`, `b2 = sum_i |x_i x_i' -
/// S|^2 / n^2` (Frobenius norms; Ledoit and Wolf 2004, Eq. 14 and Lemmas
/// 3.2-3.4; scikit-learn's `ledoit_wolf`).
pub fn ledoit_wolf(x: MatrixRef<'_>) -> Result<(Vec<f64>, Matrix, f64)> {
    let (n, k) = (x.rows(), x.cols());
    let nf = n as f64;
    let mean: Vec<f64> = (0..k)
        .map(|j| (0..n).map(|i| x.get(i, j)).sum::<f64>() / nf)
        .collect();
    let centred: Vec<f64> = (0..n * k)
        .map(|e| x.get(e / k, e % k) - mean[e % k])
        .collect();
    let row = |i: usize| &centred[i * k..(i + 1) * k];
    let mut s = vec![0.0; k * k];
    for a in 0..k {
        for b in 0..k {
            s[a * k + b] = (0..n).map(|i| row(i)[a] * row(i)[b]).sum::<f64>() / nf;
        }
    }
    let mu = (0..k).map(|a| s[a * k + a]).sum::<f64>() / k as f64;
    let d2: f64 = (0..k * k)
        .map(|e| {
            let target = if e / k == e % k { mu } else { 0.0 };
            (s[e] - target).powi(2)
        })
        .sum();
    let b2: f64 = (0..n)
        .map(|i| {
            let r = row(i);
            (0..k * k)
                .map(|e| (r[e / k] * r[e % k] - s[e]).powi(2))
                .sum::<f64>()
        })
        .sum::<f64>()
        / (nf * nf);
    let shrinkage = if d2 > 0.0 { b2.min(d2) / d2 } else { 1.0 };
    let shrunk: Vec<f64> = (0..k * k)
        .map(|e| {
            let target = if e / k == e % k { mu } else { 0.0 };
            shrinkage * target + (1.0 - shrinkage) * s[e]
        })
        .collect();
    Ok((mean, Matrix::new(k, k, shrunk)?, shrinkage))
}

/// The unit direction of a deviation into `u`; false if it has none (not
/// finite, or zero).
pub fn direction_into(deviation: &[f64], u: &mut [f64]) -> bool {
    let size = deviation.iter().map(|v| v * v).sum::<f64>().sqrt();
    if !(size > 0.0 && size.is_finite()) {
        return false;
    }
    for (o, v) in u.iter_mut().zip(deviation) {
        *o = v / size;
    }
    true
}

/// The training data of a diagnoser: one Assessment's deviations, the
/// spots in alarm, and its fault label.
#[derive(Debug, Clone, Copy)]
pub struct Example<'a> {
    pub label: &'a str,
    /// Spots x health features ([`Whitening`]).
    pub deviation: MatrixRef<'a>,
    /// Per spot, whether it is in alarm.
    pub alarm: &'a [bool],
}

/// The directions (n x k, row-major) and sizes of one example's spots.
type Directions = (Vec<f64>, Vec<f64>);

/// The settings of a diagnoser.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiagnoserConfig {
    /// The probability that a spot of a known fault is named unknown.
    pub unknown_rate: f64,
    /// The confidence of the unknown limit over the training spots.
    pub confidence: f64,
    /// Learn from (and name) every assessed spot, not only those in alarm.
    pub all_spots: bool,
}

impl Default for DiagnoserConfig {
    fn default() -> Self {
        Self {
            unknown_rate: 0.01,
            confidence: 0.9,
            all_spots: false,
        }
    }
}

/// Fault signatures learnt from labelled Assessments.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnoser {
    pub config: DiagnoserConfig,
    /// The names of the Assessments' health features but the severity
    /// (their models' `health_feature_names`): a spot is named only
    /// through a model with the same ones.
    pub feature_names: Vec<String>,
    /// One per label, in the labels' order.
    signatures: Vec<Signature>,
    bank: Bank,
}

/// Every component's numbers side by side, so that naming a spot runs
/// through them all at once: with C components and k deviations, entry
/// `j * C + c` of a row is component c's eigen-direction j.
#[derive(Debug, Clone, PartialEq)]
struct Bank {
    components: usize,
    /// k rows of k C: row i holds coordinate i of every eigenvector.
    vectors: Vec<f64>,
    /// V'm of every component.
    centre: Vec<f64>,
    eigenvalues: Vec<f64>,
    limit: Vec<f64>,
    /// The first component of each signature, and one past the last.
    starts: Vec<usize>,
}

impl Bank {
    fn new(k: usize, signatures: &[Signature]) -> Self {
        let all: Vec<&Component> = signatures.iter().flat_map(|s| &s.components).collect();
        let c_count = all.len();
        let width = k * c_count;
        let mut vectors = vec![0.0; k * width];
        let (mut centre, mut eigenvalues) = (vec![0.0; width], vec![0.0; width]);
        for (c, component) in all.iter().enumerate() {
            for j in 0..k {
                centre[j * c_count + c] = component.centre[j];
                eigenvalues[j * c_count + c] = component.eigenvalues[j];
                for i in 0..k {
                    vectors[i * width + j * c_count + c] = component.eigenvectors[i * k + j];
                }
            }
        }
        let mut starts = vec![0];
        for s in signatures {
            starts.push(starts[starts.len() - 1] + s.components.len());
        }
        Self {
            components: c_count,
            vectors,
            centre,
            eigenvalues,
            limit: all.iter().map(|c| c.limit).collect(),
            starts,
        }
    }
}

/// Splits a positive normal number into a mantissa in [1, 2) and its
/// exponent, added to `exponent` (exact).
fn renormalise(x: &mut f64, exponent: &mut f64) {
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64 - 1023;
    *x = f64::from_bits((bits & !(0x7ff << 52)) | (1023 << 52));
    *exponent += e as f64;
}

impl DiagnoserConfig {
    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if !(self.unknown_rate >= MIN_FALSE_ALARM_RATE && self.unknown_rate < 0.5) {
            return Err(AssessError::setting(
                "unknown_rate",
                self.unknown_rate,
                "must lie in [1e-12, 0.5): one rarer than once in 1e12 spots is beyond \
                 double precision for the normal quantile of its limit",
            ));
        }
        if !(self.confidence >= 0.5 && self.confidence < 1.0) {
            return Err(AssessError::setting(
                "confidence",
                self.confidence,
                "must lie in [0.5, 1)",
            ));
        }
        Ok(())
    }

    /// Learns a signature per label from `examples`: the directions of the
    /// spots in alarm (every spot with a deviation if `all_spots`), their
    /// models' health features `health_feature_names`
    /// ([`crate::Assessor::health_feature_names`]).
    pub fn fit(
        &self,
        health_feature_names: Vec<String>,
        examples: &[Example<'_>],
    ) -> Result<Diagnoser> {
        self.validate()?;
        let feature_names = without_severity(&health_feature_names);
        let k = feature_names.len() + 1;
        // per label, per example: the directions and sizes of its spots
        let mut spots: BTreeMap<&str, Vec<Directions>> = BTreeMap::new();
        for (e, example) in examples.iter().enumerate() {
            check_label(example.label)?;
            if example.deviation.cols() != k || example.alarm.len() != example.deviation.rows() {
                return Err(AssessError::Shape {
                    what: "diagnosis examples",
                    detail: format!(
                        "example {e} has {} spots x {} deviations and {} alarms; its model's \
                         {} features need {k} deviations per spot",
                        example.deviation.rows(),
                        example.deviation.cols(),
                        example.alarm.len(),
                        feature_names.len()
                    ),
                });
            }
            let mut u = vec![0.0; k];
            let (mut directions, mut sizes) = (Vec::new(), Vec::new());
            for i in 0..example.deviation.rows() {
                let d = example.deviation.row(i);
                if (self.all_spots || example.alarm[i]) && direction_into(d, &mut u) {
                    directions.extend_from_slice(&u);
                    sizes.push(d.iter().map(|v| v * v).sum::<f64>().sqrt());
                }
            }
            spots
                .entry(example.label)
                .or_default()
                .push((directions, sizes));
        }
        if spots.is_empty() {
            return Err(AssessError::TooShort {
                what: "labelled assessments for a diagnoser",
                needed: 1,
                got: 0,
            });
        }
        let signatures = spots
            .into_iter()
            .map(|(label, examples)| self.signature(label, k, examples))
            .collect::<Result<Vec<_>>>()?;
        Ok(Diagnoser::new(*self, feature_names, signatures))
    }

    /// The signature of one label from its examples' (directions, sizes).
    fn signature(&self, label: &str, k: usize, examples: Vec<Directions>) -> Result<Signature> {
        let total: usize = examples.iter().map(|(_, s)| s.len()).sum();
        let (mut parts, mut pooled) = (Vec::new(), (Vec::new(), Vec::new()));
        for (directions, sizes) in examples {
            if sizes.len() >= MIN_SPOTS {
                parts.push((directions, sizes));
            } else {
                pooled.0.extend(directions);
                pooled.1.extend(sizes);
            }
        }
        if pooled.1.len() >= MIN_SPOTS {
            parts.push(pooled);
        }
        if parts.is_empty() {
            return Err(AssessError::Label {
                label: label.to_string(),
                detail: format!(
                    "{total} spots {} to learn its signature from, {MIN_SPOTS} needed",
                    if self.all_spots {
                        "assessed"
                    } else {
                        "in alarm"
                    }
                ),
            });
        }
        if parts.len() > MAX_COMPONENTS {
            return Err(AssessError::Label {
                label: label.to_string(),
                detail: format!(
                    "{} examples, at most {MAX_COMPONENTS}: give the label fewer, longer \
                     assessments",
                    parts.len()
                ),
            });
        }
        let components = parts
            .iter()
            .map(|(directions, sizes)| {
                let x = MatrixRef::new(sizes.len(), k, directions)?;
                let limit = self.limit(label, x, sizes)?;
                Component::learn(label, x, sizes, limit)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Signature {
            label: label.to_string(),
            components,
        })
    }

    /// The out-of-sample limit on Q of a component learnt from the
    /// directions `x`: Q of each spot to the component of the other folds
    /// (spot i in fold i mod 10), `ln Q_lim = mean + k sd` of ln Q.
    fn limit(&self, label: &str, x: MatrixRef<'_>, sizes: &[f64]) -> Result<f64> {
        let (n, k) = (x.rows(), x.cols());
        let folds = FOLDS.min(n);
        let mut log_q = Vec::with_capacity(n);
        let mut r = vec![0.0; k];
        for fold in 0..folds {
            let others = |i: &usize| i % folds != fold;
            let rest: Vec<f64> = (0..n)
                .filter(others)
                .flat_map(|i| x.row(i).iter().copied())
                .collect();
            let rest_sizes: Vec<f64> = (0..n).filter(others).map(|i| sizes[i]).collect();
            let component = Component::learn(
                label,
                MatrixRef::new(rest_sizes.len(), k, &rest)?,
                &rest_sizes,
                1.0,
            )?;
            for i in (fold..n).step_by(folds) {
                let (q, _) = component.distance(x.row(i), sizes[i], &mut r);
                log_q.push(hsa_math::ln(q.max(f64::MIN_POSITIVE)));
            }
        }
        let m = log_q.iter().sum::<f64>() / n as f64;
        let sd = (log_q.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
        let factor = tolerance_factor(n, self.unknown_rate, self.confidence)?;
        Ok(hsa_math::exp(m + factor * sd))
    }
}

/// A fault label may not be empty, "normal" or "unknown".
fn check_label(label: &str) -> Result<()> {
    if label.trim().is_empty() {
        return Err(AssessError::Label {
            label: label.to_string(),
            detail: "a fault label must not be empty or blank".into(),
        });
    }
    if label == NORMAL || label == UNKNOWN {
        return Err(AssessError::Label {
            label: label.to_string(),
            detail: format!(
                "a fault label must be a name other than {NORMAL:?} and {UNKNOWN:?} (those are \
                 what a spot not in alarm and a spot far from every signature are named)"
            ),
        });
    }
    Ok(())
}

/// A model's health features but the severity: what a diagnoser keeps
/// (a diagnoser file of version 1 kept the paper's features, which are
/// those of a model file of version 4 or older).
fn without_severity(health_feature_names: &[String]) -> Vec<String> {
    health_feature_names
        .iter()
        .filter(|name| *name != "severity")
        .cloned()
        .collect()
}

impl Diagnoser {
    fn new(
        config: DiagnoserConfig,
        feature_names: Vec<String>,
        signatures: Vec<Signature>,
    ) -> Self {
        let bank = Bank::new(feature_names.len() + 1, &signatures);
        Self {
            config,
            feature_names,
            signatures,
            bank,
        }
    }

    /// The signatures, one per label in the labels' order.
    pub fn signatures(&self) -> &[Signature] {
        &self.signatures
    }

    /// The scratch [`Self::name_into`] needs: k + C (k + 3) numbers for
    /// k deviations and C components.
    pub fn scratch_len(&self) -> usize {
        let k = self.n_features();
        k + self.bank.components * (k + 3)
    }

    /// The fault labels, in the order of [`Self::signatures`] and of the
    /// probabilities.
    pub fn labels(&self) -> Vec<&str> {
        self.signatures.iter().map(|s| s.label.as_str()).collect()
    }

    /// The label of a fault (as [`Fault::Known`] indexes them).
    pub fn label(&self, fault: Fault) -> &str {
        match fault {
            Fault::Known(i) => &self.signatures[i].label,
            Fault::Unknown => UNKNOWN,
        }
    }

    /// The number of deviations per spot (health features).
    pub fn n_features(&self) -> usize {
        self.feature_names.len() + 1
    }

    /// Checks that spots of a model with these health features
    /// ([`crate::Assessor::health_feature_names`]) can be named: a
    /// signature is a direction among them.
    pub fn check_features(&self, health_feature_names: &[String]) -> Result<()> {
        let names = without_severity(health_feature_names);
        if names != self.feature_names {
            return Err(AssessError::Shape {
                what: "diagnosis",
                detail: format!(
                    "the diagnoser was learnt through a model with the features [{}] beside the \
                     severity, the assessment's has [{}]; learn the signatures through this \
                     model (hsa signatures)",
                    self.feature_names.join(", "),
                    names.join(", ")
                ),
            });
        }
        Ok(())
    }

    /// Names one spot from its deviation ([`Self::n_features`] numbers):
    /// the probabilities of the labels into `probabilities` (one per label;
    /// NaN if the spot has no direction), and its fault, None if it has no
    /// direction. `scratch` holds [`Self::scratch_len`] numbers. Allocates
    /// nothing; other lengths are an [`AssessError::Shape`].
    pub fn name_into(
        &self,
        deviation: &[f64],
        probabilities: &mut [f64],
        scratch: &mut [f64],
    ) -> Result<Option<Fault>> {
        let k = self.n_features();
        let lengths = [
            ("deviation", deviation.len(), k),
            ("probabilities", probabilities.len(), self.signatures.len()),
            ("scratch", scratch.len(), self.scratch_len()),
        ];
        if let Some((what, given, needed)) = lengths.into_iter().find(|(_, g, n)| g != n) {
            return Err(AssessError::Shape {
                what: "Diagnoser::name_into",
                detail: format!("{what} has {given} numbers, the diagnoser's {needed}"),
            });
        }
        Ok(self.name_checked(deviation, probabilities, scratch))
    }

    /// [`Self::name_into`] on buffers of the right lengths.
    fn name_checked(
        &self,
        deviation: &[f64],
        probabilities: &mut [f64],
        scratch: &mut [f64],
    ) -> Option<Fault> {
        let (k, bank) = (self.n_features(), &self.bank);
        let c_count = bank.components;
        let (u, rest) = scratch.split_at_mut(k);
        let (r, rest) = rest.split_at_mut(k * c_count);
        let (q, rest) = rest.split_at_mut(c_count);
        let (det, rest) = rest.split_at_mut(c_count);
        let exponent = &mut rest[..c_count];
        if !direction_into(deviation, u) {
            probabilities.fill(f64::NAN);
            return None;
        }
        let size = deviation.iter().map(|v| v * v).sum::<f64>().sqrt();
        let noise = 1.0 / (size * size);
        // r = V'u - V'm for every component, BLOCK entries at a time held
        // in registers, each entry summing over the coordinates of u in
        // their order (the same bits at every vector width)
        let width = k * c_count;
        let whole = width / BLOCK * BLOCK;
        for start in (0..whole).step_by(BLOCK) {
            let mut acc = [0.0; BLOCK];
            for (a, m) in acc.iter_mut().zip(&bank.centre[start..start + BLOCK]) {
                *a = -m;
            }
            for (i, ui) in u.iter().enumerate() {
                let row: &[f64; BLOCK] = bank.vectors[i * width + start..i * width + start + BLOCK]
                    .try_into()
                    .unwrap_or(&[0.0; BLOCK]);
                for l in 0..BLOCK {
                    acc[l] += row[l] * ui;
                }
            }
            r[start..start + BLOCK].copy_from_slice(&acc);
        }
        for (e, x) in r.iter_mut().enumerate().take(width).skip(whole) {
            *x = -bank.centre[e];
            for (i, ui) in u.iter().enumerate() {
                *x += bank.vectors[i * width + e] * ui;
            }
        }
        // Q and det(S + I / size^2) of every component, over j in order
        q.fill(0.0);
        det.fill(1.0);
        exponent.fill(0.0);
        for (j, (rj, lj)) in r
            .chunks_exact(c_count)
            .zip(bank.eigenvalues.chunks_exact(c_count))
            .enumerate()
        {
            for (((x, l), qc), dc) in rj.iter().zip(lj).zip(q.iter_mut()).zip(det.iter_mut()) {
                let variance = l + noise;
                *qc += x * x / variance;
                *dc *= variance;
            }
            if j % 16 == 15 {
                for (dc, ec) in det.iter_mut().zip(exponent.iter_mut()) {
                    renormalise(dc, ec);
                }
            }
        }
        let mut known = false;
        for c in 0..c_count {
            known |= q[c] <= bank.limit[c];
            // the component's log-likelihood, into q
            q[c] = -0.5 * (q[c] + hsa_math::ln(det[c]) + exponent[c] * std::f64::consts::LN_2);
        }
        let mut best = (0, f64::NEG_INFINITY);
        for (i, p) in probabilities.iter_mut().enumerate() {
            let terms = &q[bank.starts[i]..bank.starts[i + 1]];
            let top = terms.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
            *p = if terms.len() == 1 {
                top
            } else {
                // terms below top - 50 change the sum by less than its rounding
                let sum: f64 = terms
                    .iter()
                    .filter(|t| **t > top - 50.0)
                    .map(|t| hsa_math::exp(t - top))
                    .sum();
                top + hsa_math::ln(sum / terms.len() as f64)
            };
            if *p > best.1 {
                best = (i, *p);
            }
        }
        let mut total = 0.0;
        for p in probabilities.iter_mut() {
            *p = if *p > best.1 - 745.0 {
                hsa_math::exp(*p - best.1)
            } else {
                0.0
            };
            total += *p;
        }
        for p in probabilities.iter_mut() {
            *p /= total;
        }
        Some(if known {
            Fault::Known(best.0)
        } else {
            Fault::Unknown
        })
    }

    /// Names the spots of an Assessment (its deviations and alarms): per
    /// spot its fault (None: not in alarm, or no deviation) and the
    /// probabilities (spots x labels, NaN where the spot is not named).
    /// With `all_spots` every spot with a deviation is named.
    pub fn name(
        &self,
        deviation: MatrixRef<'_>,
        alarm: &[bool],
        all_spots: bool,
    ) -> Result<(Vec<Option<Fault>>, Matrix)> {
        let (n, k, labels) = (deviation.rows(), self.n_features(), self.signatures.len());
        if deviation.cols() != k || alarm.len() != n {
            return Err(AssessError::Shape {
                what: "diagnosis",
                detail: format!(
                    "{n} spots x {} deviations and {} alarms; the diagnoser needs {k} \
                     deviations per spot",
                    deviation.cols(),
                    alarm.len()
                ),
            });
        }
        let mut faults = vec![None; n];
        let mut probabilities = vec![f64::NAN; n * labels];
        let mut scratch = vec![0.0; self.scratch_len()];
        for i in 0..n {
            if all_spots || alarm[i] {
                faults[i] = self.name_into(
                    deviation.row(i),
                    &mut probabilities[i * labels..(i + 1) * labels],
                    &mut scratch,
                )?;
            }
        }
        Ok((faults, Matrix::new(n, labels, probabilities)?))
    }
}

impl Diagnoser {
    /// The fault of a run: the one its named spots are named most often
    /// ("unknown" counts as one; a tie goes to the first in label order,
    /// unknown last); None if no spot is named.
    pub fn verdict(&self, faults: &[Option<Fault>]) -> Option<Fault> {
        let labels = self.signatures.len();
        let mut counts = vec![0usize; labels + 1];
        for fault in faults.iter().flatten() {
            counts[match fault {
                Fault::Known(i) => *i,
                Fault::Unknown => labels,
            }] += 1;
        }
        let (best, count) =
            counts.iter().enumerate().fold(
                (0, 0),
                |best, (i, &c)| if c > best.1 { (i, c) } else { best },
            );
        (count > 0).then_some(if best == labels {
            Fault::Unknown
        } else {
            Fault::Known(best)
        })
    }

    /// [`Self::name`] as one label per spot: the fault's, "unknown",
    /// "normal" for a spot not named that has a deviation, and "" for a
    /// spot without one (not assessed); with the probabilities and the
    /// run's [`Self::verdict`].
    pub fn name_labels(
        &self,
        deviation: MatrixRef<'_>,
        alarm: &[bool],
        all_spots: bool,
    ) -> Result<(Vec<&str>, Matrix, Option<&str>)> {
        let (faults, probabilities) = self.name(deviation, alarm, all_spots)?;
        let labels = faults
            .iter()
            .enumerate()
            .map(|(i, fault)| match fault {
                Some(f) => self.label(*f),
                None if deviation.row(i).iter().all(|v| v.is_finite()) => NORMAL,
                None => "",
            })
            .collect();
        let verdict = self.verdict(&faults).map(|f| self.label(f));
        Ok((labels, probabilities, verdict))
    }
}

/// A component as written.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ComponentFile {
    spots: usize,
    mean: Vec<f64>,
    covariance: Matrix,
    shrinkage: f64,
    median_size: f64,
    limit: f64,
}

/// A signature as written.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SignatureFile {
    label: String,
    components: Vec<ComponentFile>,
}

/// The file as written and read.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct DiagnoserFile {
    format: String,
    version: u32,
    config: DiagnoserConfig,
    feature_names: Vec<String>,
    signatures: Vec<SignatureFile>,
}

#[derive(Deserialize)]
struct Header {
    format: Option<String>,
    version: Option<u32>,
}

impl Diagnoser {
    /// The versioned JSON diagnoser file.
    pub fn to_json(&self) -> Result<String> {
        let component = |c: &Component| ComponentFile {
            spots: c.spots,
            mean: c.mean.clone(),
            covariance: c.covariance.clone(),
            shrinkage: c.shrinkage,
            median_size: c.median_size,
            limit: c.limit,
        };
        let file = DiagnoserFile {
            format: FORMAT.into(),
            version: VERSION,
            config: self.config,
            feature_names: self.feature_names.clone(),
            signatures: self
                .signatures
                .iter()
                .map(|s| SignatureFile {
                    label: s.label.clone(),
                    components: s.components.iter().map(component).collect(),
                })
                .collect(),
        };
        let document =
            serde_json::to_value(&file).map_err(|e| AssessError::ModelFile(e.to_string()))?;
        sealed(document, true)
    }

    /// Reads a diagnoser file from disk.
    pub fn load(path: &Path) -> Result<Self> {
        let text = read_text(path)?;
        Self::from_json(&text).map_err(|e| in_file(path, e))
    }

    /// Writes the diagnoser file atomically, as a model file is written.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_atomically(path, self.to_json()?.as_bytes())
    }

    /// Reads and validates a diagnoser file.
    pub fn from_json(text: &str) -> Result<Self> {
        let bad = AssessError::DiagnoserFile;
        // a part's own error, without a second "invalid model file"
        let detail = |e: AssessError| match e {
            AssessError::ModelFile(d) | AssessError::DiagnoserFile(d) => d,
            other => other.to_string(),
        };
        let header: Header = serde_json::from_str(text)
            .map_err(|e| bad(format!("not a JSON diagnoser file: {e}")))?;
        match header.format.as_deref() {
            Some(FORMAT) => {}
            Some(other) => {
                return Err(bad(format!("format is {other:?}, expected {FORMAT:?}")));
            }
            None => return Err(bad(format!("no \"format\" field (expected {FORMAT:?})"))),
        }
        let version = match header.version {
            Some(v @ 1..=VERSION) => v,
            other => {
                return Err(bad(format!(
                    "version {} is not supported (this build reads versions 1 to {VERSION})",
                    other.map_or("none".to_string(), |v| v.to_string())
                )));
            }
        };
        let mut document: serde_json::Value = serde_json::from_str(text)
            .map_err(|e| bad(format!("not a JSON diagnoser file: {e}")))?;
        unsealed(&mut document, version >= 2).map_err(|e| bad(detail(e)))?;
        let file: DiagnoserFile = serde_path_to_error::deserialize(document)
            .map_err(|e| bad(format!("`{}`: {}", e.path(), e.inner())))?;
        file.config.validate().map_err(|e| bad(detail(e)))?;
        let k = file.feature_names.len() + 1;
        if file.signatures.is_empty() {
            return Err(bad("no signatures".into()));
        }
        let mut signatures = Vec::with_capacity(file.signatures.len());
        for s in file.signatures {
            check_label(&s.label).map_err(|e| bad(detail(e)))?;
            if s.components.is_empty() || s.components.len() > MAX_COMPONENTS {
                return Err(bad(format!(
                    "signature {:?} has {} components (1 to {MAX_COMPONENTS})",
                    s.label,
                    s.components.len()
                )));
            }
            let mut components = Vec::with_capacity(s.components.len());
            for c in s.components {
                let numbers_ok = c.mean.iter().all(|v| v.is_finite())
                    && (0.0..=1.0).contains(&c.shrinkage)
                    && c.limit > 0.0
                    && c.limit.is_finite()
                    && c.median_size.is_finite();
                if c.mean.len() != k || c.covariance.rows() != k || c.covariance.cols() != k {
                    return Err(bad(format!(
                        "signature {:?} is not of {k} deviations",
                        s.label
                    )));
                }
                let symmetric = (0..k)
                    .all(|a| (0..k).all(|b| c.covariance.get(a, b) == c.covariance.get(b, a)));
                if !symmetric {
                    return Err(bad(format!(
                        "signature {:?} has a covariance that is not symmetric",
                        s.label
                    )));
                }
                if !numbers_ok {
                    return Err(bad(format!(
                        "signature {:?} has a non-finite or out-of-range number",
                        s.label
                    )));
                }
                components.push(
                    Component::new(
                        &s.label,
                        c.spots,
                        c.mean,
                        c.covariance,
                        c.shrinkage,
                        c.median_size,
                        c.limit,
                    )
                    .map_err(|e| bad(detail(e)))?,
                );
            }
            signatures.push(Signature {
                label: s.label,
                components,
            });
        }
        let mut labels: Vec<&str> = signatures.iter().map(|s| s.label.as_str()).collect();
        labels.sort_unstable();
        if labels.windows(2).any(|w| w[0] == w[1]) {
            return Err(bad("a label is there twice".into()));
        }
        Ok(Self::new(file.config, file.feature_names, signatures))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed pseudo-random sequence in [-0.5, 0.5).
    fn noise(i: usize) -> f64 {
        ((i.wrapping_mul(2_654_435_761) % 1_000_003) as f64 / 1_000_003.0) - 0.5
    }

    /// `n` deviations of size `size` along direction `axis` (k = 4): the
    /// healthy noise (unit variance in every direction) and a spread of
    /// the fault's own of a tenth of its size.
    fn spots(axis: usize, n: usize, size: f64, seed: usize) -> Vec<f64> {
        (0..n)
            .flat_map(|i| {
                (0..4).map(move |j| {
                    let base = if j == axis { size } else { 0.0 };
                    let healthy = 12f64.sqrt() * noise(seed + 8 * i + j);
                    base + healthy + 0.1 * size * noise(seed + 8 * i + 4 + j)
                })
            })
            .collect()
    }

    /// A diagnoser of labels "a" and "b" from `a` and `b`, each all in alarm.
    fn two_faults(a: &[f64], b: &[f64]) -> Diagnoser {
        let alarm = vec![true; a.len() / 4];
        let examples = [
            Example {
                label: "a",
                deviation: MatrixRef::new(a.len() / 4, 4, a).unwrap(),
                alarm: &alarm,
            },
            Example {
                label: "b",
                deviation: MatrixRef::new(b.len() / 4, 4, b).unwrap(),
                alarm: &alarm,
            },
        ];
        DiagnoserConfig::default().fit(names(), &examples).unwrap()
    }

    fn names() -> Vec<String> {
        vec!["phi1".into(), "phi2".into(), "phi3".into()]
    }

    #[test]
    #[cfg(feature = "train")]
    fn whitening_keeps_the_distance_and_is_symmetric() {
        let data: Vec<f64> = (0..40 * 3)
            .map(|i| noise(i) + if i % 3 == 1 { 0.7 * noise(i - 1) } else { 0.0 })
            .collect();
        let x = Matrix::new(40, 3, data).unwrap();
        let space = MahalanobisSpace::fit(&x).unwrap();
        let w = Whitening::new(&space).unwrap();
        let (mut z, mut d) = ([0.0; 3], [0.0; 3]);
        for i in 0..40 {
            w.deviation_into(x.row(i), &mut z, &mut d);
            let d2: f64 = d.iter().map(|v| v * v).sum();
            let md = 3.0 * space.distance(x.row(i)).unwrap();
            assert!((d2 - md).abs() < 1e-9 * md.max(1.0), "{d2} vs {md}");
        }
        for a in 0..3 {
            for b in 0..3 {
                assert_eq!(w.matrix.get(a, b), w.matrix.get(b, a));
            }
        }
    }

    #[test]
    fn ledoit_wolf_shrinks_more_with_fewer_spots() {
        let many = spots(0, 400, 1.0, 1);
        let few = spots(0, 8, 1.0, 1);
        let (_, _, s_many) = ledoit_wolf(MatrixRef::new(400, 4, &many).unwrap()).unwrap();
        let (_, c, s_few) = ledoit_wolf(MatrixRef::new(8, 4, &few).unwrap()).unwrap();
        assert!(s_few > s_many, "{s_few} vs {s_many}");
        assert!((0.0..=1.0).contains(&s_few));
        // the shrunk covariance keeps the trace of the sample covariance
        let trace: f64 = (0..4).map(|a| c.get(a, a)).sum();
        assert!(trace > 0.0);
    }

    #[test]
    fn a_fault_is_named_by_its_direction_not_its_size() {
        let d = two_faults(&spots(0, 60, 5.0, 1), &spots(2, 60, 5.0, 2));
        assert_eq!(d.labels(), ["a", "b"]);
        // ten times as large, other noise: the same names
        let big = spots(2, 30, 50.0, 99);
        let (faults, p) = d
            .name(MatrixRef::new(30, 4, &big).unwrap(), &[true; 30], false)
            .unwrap();
        assert!(
            faults.iter().all(|f| *f == Some(Fault::Known(1))),
            "{faults:?}"
        );
        assert!(
            (0..30).all(|i| p.get(i, 1) > 0.99 && (p.get(i, 0) + p.get(i, 1) - 1.0).abs() < 1e-12)
        );
        // a direction of neither: unknown
        let other = spots(3, 30, 5.0, 7);
        let (faults, _) = d
            .name(MatrixRef::new(30, 4, &other).unwrap(), &[true; 30], false)
            .unwrap();
        assert!(
            faults.iter().all(|f| *f == Some(Fault::Unknown)),
            "{faults:?}"
        );
        // not in alarm: not named
        let (faults, p) = d
            .name(MatrixRef::new(30, 4, &big).unwrap(), &[false; 30], false)
            .unwrap();
        assert!(faults.iter().all(Option::is_none) && p.get(0, 0).is_nan());
    }

    #[test]
    fn a_label_learnt_from_two_examples_follows_both_directions() {
        // "a" points along axis 0 in one example and axis 1 in another:
        // one component each; "b" along axis 2; 3-spot examples pool
        let (a0, a1, b) = (
            spots(0, 40, 6.0, 1),
            spots(1, 40, 6.0, 2),
            spots(2, 40, 6.0, 3),
        );
        let (small1, small2) = (spots(2, 3, 6.0, 11), spots(2, 3, 6.0, 12));
        let alarm = [true; 40];
        let example = |label, d: &'static [f64]| Example {
            label,
            deviation: MatrixRef::new(d.len() / 4, 4, d).unwrap(),
            alarm: &alarm[..d.len() / 4],
        };
        let leak = |v: Vec<f64>| -> &'static [f64] { Vec::leak(v) };
        let examples = [
            example("a", leak(a0)),
            example("a", leak(a1)),
            example("b", leak(b)),
            example("b", leak(small1)),
            example("b", leak(small2)),
        ];
        let d = DiagnoserConfig::default().fit(names(), &examples).unwrap();
        assert_eq!(d.signatures[0].components.len(), 2);
        // b: one component of 40 and the two small examples pooled into one of 6
        let b_spots: Vec<usize> = d.signatures[1].components.iter().map(|c| c.spots).collect();
        assert_eq!(b_spots, [40, 6]);
        for (axis, want) in [(0, 0), (1, 0), (2, 1)] {
            let test = spots(axis, 20, 8.0, 50 + axis);
            let (faults, _) = d
                .name(MatrixRef::new(20, 4, &test).unwrap(), &[true; 20], false)
                .unwrap();
            let right = faults
                .iter()
                .filter(|f| **f == Some(Fault::Known(want)))
                .count();
            assert!(right >= 19, "axis {axis}: {faults:?}");
        }
        // the run's fault: the one most spots are named
        let verdict = d.verdict(&[
            Some(Fault::Known(1)),
            None,
            Some(Fault::Unknown),
            Some(Fault::Known(1)),
        ]);
        assert_eq!(verdict, Some(Fault::Known(1)));
        assert_eq!(d.verdict(&[None, None]), None);
    }

    #[test]
    fn the_file_round_trips_and_bad_ones_are_refused() {
        let d = two_faults(&spots(0, 20, 3.0, 1), &spots(1, 20, 3.0, 5));
        let text = d.to_json().unwrap();
        assert_eq!(Diagnoser::from_json(&text).unwrap(), d);
        // changed since written: the checksum finds it
        let twice = text.replace("\"label\": \"b\"", "\"label\": \"a\"");
        let err = Diagnoser::from_json(&twice).unwrap_err().to_string();
        assert!(err.contains("damaged"), "{err}");
        // edited on purpose (no checksum): validated as it is
        let mut document: serde_json::Value = serde_json::from_str(&text).unwrap();
        document
            .as_object_mut()
            .unwrap()
            .remove("checksum")
            .unwrap();
        let unsealed = document.to_string();
        assert_eq!(Diagnoser::from_json(&unsealed).unwrap(), d);
        let twice = unsealed.replace("\"label\":\"b\"", "\"label\":\"a\"");
        assert!(
            Diagnoser::from_json(&twice)
                .unwrap_err()
                .to_string()
                .contains("twice")
        );
        document["signatures"][0]["components"][0]["covariance"]["data"][1] = 0.5.into();
        let asymmetric = Diagnoser::from_json(&document.to_string()).unwrap_err();
        assert!(asymmetric.to_string().contains("symmetric"), "{asymmetric}");
        // a version-1 file (before the checksum) reads; with one it is refused
        let mut document: serde_json::Value = serde_json::from_str(&unsealed).unwrap();
        document["version"] = 1.into();
        assert!(Diagnoser::from_json(&document.to_string()).is_ok());
        document["checksum"] = "crc32:00000000".into();
        assert!(Diagnoser::from_json(&document.to_string()).is_err());
        let newer = text.replace("\"version\": 2", "\"version\": 3");
        assert!(
            Diagnoser::from_json(&newer)
                .unwrap_err()
                .to_string()
                .contains("version")
        );
        let model = text.replace("hsa-diagnoser", "hsa-assessor");
        assert!(
            Diagnoser::from_json(&model)
                .unwrap_err()
                .to_string()
                .contains("format")
        );
    }

    #[test]
    fn bad_training_is_refused_with_the_label() {
        let a = spots(0, 20, 3.0, 1);
        let mut alarm = vec![false; 20];
        alarm[..4].fill(true);
        let example = |label| Example {
            label,
            deviation: MatrixRef::new(20, 4, &a).unwrap(),
            alarm: &alarm,
        };
        let err = DiagnoserConfig::default()
            .fit(names(), &[example("wear")])
            .unwrap_err();
        assert!(
            err.to_string().contains("wear") && err.to_string().contains("4 spots"),
            "{err}"
        );
        let all = DiagnoserConfig {
            all_spots: true,
            ..Default::default()
        };
        assert!(all.fit(names(), &[example("wear")]).is_ok());
        for reserved in ["normal", "unknown", " "] {
            assert!(all.fit(names(), &[example(reserved)]).is_err());
        }
        assert!(all.fit(vec!["phi1".into()], &[example("wear")]).is_err());
        // a rate whose 1 - rate rounds away (1e-17) names the setting, not
        // the spots (it said "training spots for the alarm limit is too short")
        for unknown_rate in [0.0, 1e-17, 5e-324, 0.5] {
            let rate = DiagnoserConfig {
                unknown_rate,
                ..Default::default()
            };
            let err = rate.fit(names(), &[example("wear")]).unwrap_err();
            assert!(
                matches!(
                    err,
                    AssessError::InvalidSetting {
                        name: "unknown_rate",
                        ..
                    }
                ),
                "{unknown_rate}: {err}"
            );
        }
        // learnt through a model's health features (the severity aside), a
        // diagnoser names only through a model with the same ones: a
        // version-4 model's AR coefficients are not a version-5 model's z
        let health: Vec<String> = ["z1", "z2", "z3", "severity"].map(String::from).to_vec();
        let d = all.fit(health.clone(), &[example("wear")]).unwrap();
        assert_eq!(d.feature_names, ["z1", "z2", "z3"]);
        assert_eq!(d.n_features(), 4);
        // buffers of other lengths are errors (one more probability than
        // labels panicked, one fewer was filled in part)
        let (mut p, mut scratch) = (vec![0.0; 1], vec![0.0; d.scratch_len()]);
        assert!(d.name_into(&[0.5; 4], &mut p, &mut scratch).is_ok());
        for (labels, deviations, extra) in [(2, 4, 0), (0, 4, 0), (1, 3, 0), (1, 4, 1)] {
            let mut p = vec![0.0; labels];
            let mut scratch = vec![0.0; d.scratch_len() + extra];
            let err = d.name_into(&vec![0.5; deviations], &mut p, &mut scratch);
            assert!(
                matches!(err, Err(AssessError::Shape { .. })),
                "{labels} {deviations} {extra}"
            );
        }
        assert!(d.check_features(&health).is_ok());
        let old: Vec<String> = ["phi1", "phi2", "phi3", "severity"]
            .map(String::from)
            .to_vec();
        let err = d.check_features(&old).unwrap_err().to_string();
        assert!(
            err.contains("[z1, z2, z3]") && err.contains("[phi1, phi2, phi3]"),
            "{err}"
        );
        assert!(
            err.contains("learn the signatures through this model"),
            "{err}"
        );
    }
}
