//! The Mahalanobis space of the Mahalanobis-Taguchi system (spec `method.md`
//! section 5; the paper's Eqs. 10-14).

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::math::unit_scale;
use crate::matrix::Matrix;
#[cfg(feature = "train")]
use crate::matrix::MatrixRef;

/// Mean, sample standard deviation and inverse correlation of the features
/// of the reference (normal) spots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MahalanobisSpace {
    /// Feature means (Eq. 10).
    pub mean: Vec<f64>,
    /// Feature standard deviations with n - 1 (Eq. 11).
    pub std: Vec<f64>,
    /// Correlation matrix C of the standardized features (Eq. 13), k x k.
    pub correlation: Matrix,
    /// C^-1, k x k.
    pub inverse: Matrix,
}

impl MahalanobisSpace {
    /// Builds the space from `features` (n spots x k features). Each column
    /// is worked on scaled by a power of two that brings its largest value
    /// near 1 (exact), so that the space of features 1e-300 or 1e300 in size
    /// is the space of the same features at size 1, scaled.
    #[cfg(feature = "train")]
    pub fn fit<'a>(features: impl Into<MatrixRef<'a>>) -> Result<Self> {
        let features = features.into();
        let (n, k) = (features.rows(), features.cols());
        if k == 0 {
            return Err(AssessError::Shape {
                what: "Mahalanobis features",
                detail: "no feature columns".into(),
            });
        }
        features.check_finite("Mahalanobis features")?;
        if n < k + 1 {
            return Err(AssessError::TooShort {
                what: "reference spots for the Mahalanobis space (features + 1)",
                needed: k + 1,
                got: n,
            });
        }
        let nf = n as f64;
        let scale: Vec<f64> = (0..k)
            .map(|j| unit_scale((0..n).fold(0.0f64, |m, i| m.max(features.get(i, j).abs()))))
            .collect();
        let x = |i: usize, j: usize| features.get(i, j) * scale[j];
        let mean: Vec<f64> = (0..k)
            .map(|j| (0..n).map(|i| x(i, j)).sum::<f64>() / nf)
            .collect();
        let std: Vec<f64> = (0..k)
            .map(|j| {
                let ss: f64 = (0..n).map(|i| (x(i, j) - mean[j]).powi(2)).sum();
                (ss / (nf - 1.0)).sqrt()
            })
            .collect();
        if let Some(j) = std.iter().position(|s| *s == 0.0) {
            return Err(AssessError::Singular(format!(
                "feature {j} is constant over the {n} reference spots"
            )));
        }
        let z = |i: usize, j: usize| (x(i, j) - mean[j]) / std[j];
        let mut c = vec![0.0; k * k];
        for a in 0..k {
            for b in 0..k {
                c[a * k + b] = (0..n).map(|i| z(i, a) * z(i, b)).sum::<f64>() / (nf - 1.0);
            }
        }
        let inverse = inverse_spd(k, &c)
            .filter(|inv| inv.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                AssessError::Singular(
                    "the correlation matrix is not positive definite (linearly dependent features)"
                        .into(),
                )
            })?;
        let condition = norm_1(k, &c) * norm_1(k, &inverse);
        if condition > MAX_CONDITION {
            return Err(AssessError::Singular(format!(
                "the correlation matrix is numerically singular (condition number {}): \
                 nearly dependent features",
                crate::error::readable(condition)
            )));
        }
        let unscale = |v: &[f64]| {
            v.iter()
                .zip(&scale)
                .map(|(m, s)| m / s)
                .collect::<Vec<f64>>()
        };
        let (mean, std) = (unscale(&mean), unscale(&std));
        if let Some(j) =
            (0..k).find(|&j| !(mean[j].is_finite() && std[j] > 0.0 && std[j].is_finite()))
        {
            return Err(AssessError::OutOfRange {
                what: "feature",
                position: format!("column {j}"),
                value: std[j],
                reason: "its mean or standard deviation is beyond the floating-point range".into(),
            });
        }
        Ok(Self {
            mean,
            std,
            correlation: Matrix::new(k, k, c)?,
            inverse: Matrix::new(k, k, inverse)?,
        })
    }

    /// Checks a space read from a file: k >= 1 features, positive
    /// deviations, finite numbers, a symmetric positive definite
    /// correlation with unit diagonal, and an inverse that inverts it.
    pub fn validate(&self, features: usize) -> Result<()> {
        let bad = |what: String| Err(AssessError::ModelFile(format!("Mahalanobis space: {what}")));
        let k = features;
        if k == 0 {
            return bad("no features".into());
        }
        if self.mean.len() != k || self.std.len() != k {
            return bad(format!(
                "{} means and {} deviations, expected {k}",
                self.mean.len(),
                self.std.len()
            ));
        }
        for m in [&self.correlation, &self.inverse] {
            if m.rows() != k || m.cols() != k {
                return bad(format!(
                    "a {}x{} matrix, expected {k}x{k}",
                    m.rows(),
                    m.cols()
                ));
            }
        }
        let numbers = [
            &self.mean[..],
            &self.std[..],
            self.correlation.as_slice(),
            self.inverse.as_slice(),
        ];
        if numbers
            .iter()
            .any(|part| part.iter().any(|v| !v.is_finite()))
        {
            return bad("non-finite number".into());
        }
        if self.std.iter().any(|s| *s <= 0.0) {
            return bad("a standard deviation is not positive".into());
        }
        let c = self.correlation.as_slice();
        for a in 0..k {
            if (c[a * k + a] - 1.0).abs() > 1e-9 {
                return bad(format!("correlation diagonal entry {a} is not 1"));
            }
            for b in 0..a {
                if (c[a * k + b] - c[b * k + a]).abs() > 1e-9 {
                    return bad("the correlation matrix is not symmetric".into());
                }
            }
        }
        let Some(recomputed) = inverse_spd(k, c) else {
            return bad("the correlation matrix is not positive definite".into());
        };
        let inverse = self.inverse.as_slice();
        let condition = norm_1(k, c) * norm_1(k, inverse);
        if condition > MAX_CONDITION {
            return bad(format!(
                "the correlation matrix is numerically singular (condition number {})",
                crate::error::readable(condition)
            ));
        }
        // C C^-1 = I to 1e-6; or, for a space near the fit's condition
        // limit (whose inverse's own rounding leaves a larger residual,
        // about k eps cond(C), Higham 2002, section 14.1), the inverse the
        // fit makes of C, to 1e-12 of its size (the fit's inverse is that
        // one to the bit: no CPU dispatch in it)
        let inverts = (0..k * k).all(|ab| {
            let (a, b) = (ab / k, ab % k);
            let product: f64 = (0..k).map(|j| c[a * k + j] * inverse[j * k + b]).sum();
            (product - if a == b { 1.0 } else { 0.0 }).abs() <= 1e-6
        });
        let size = inverse.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let tolerance = 1e-12 * size;
        let is_the_fits = inverse
            .iter()
            .zip(&recomputed)
            .all(|(x, y)| (x - y).abs() <= tolerance);
        if !(inverts || is_the_fits) {
            return bad("the inverse does not invert the correlation matrix".into());
        }
        Ok(())
    }

    /// Number of features k.
    pub fn n_features(&self) -> usize {
        self.mean.len()
    }

    fn check(&self, spot: &[f64]) -> Result<()> {
        if spot.len() != self.n_features() {
            return Err(AssessError::Shape {
                what: "Mahalanobis spot",
                detail: format!(
                    "{} features, the space has {}",
                    spot.len(),
                    self.n_features()
                ),
            });
        }
        crate::error::check_finite("Mahalanobis spot", spot, |i| format!("feature {i}"))
    }

    /// The standardized feature `z_a = (x_a - mean_a) / std_a`, computed on
    /// both scaled by a power of two near 1 (exact), so that it does not
    /// overflow on the way for any finite x.
    #[inline]
    fn z(&self, spot: &[f64], a: usize) -> f64 {
        let s = unit_scale(spot[a].abs().max(self.mean[a].abs()));
        (spot[a] * s - self.mean[a] * s) / (self.std[a] * s)
    }

    /// A power of two near 1 / max |z| (exact), for the quadratic form.
    fn z_scale(&self, spot: &[f64]) -> f64 {
        unit_scale((0..self.n_features()).fold(0.0f64, |m, a| m.max(self.z(spot, a).abs())))
    }

    /// The distance of a spot so far from the reference that it exceeds
    /// the floating-point range.
    fn too_far(md: f64) -> AssessError {
        AssessError::OutOfRange {
            what: "Mahalanobis distance",
            position: "this spot".into(),
            value: md,
            reason: "the spot is so far from the reference spots that its distance exceeds \
                     the floating-point range"
                .into(),
        }
    }

    /// Per-feature terms `z_i (C^-1 z)_i / k` of the scaled distance, written
    /// into `out`; they sum to [`Self::distance`]. No allocation.
    pub fn contributions_into(&self, spot: &[f64], out: &mut [f64]) -> Result<()> {
        self.check(spot)?;
        let k = self.n_features();
        let u = self.z_scale(spot);
        for (a, o) in out.iter_mut().enumerate().take(k) {
            let za = self.z(spot, a) * u;
            let cz: f64 = (0..k)
                .map(|b| self.inverse.get(a, b) * (self.z(spot, b) * u))
                .sum();
            *o = za * cz / k as f64 / u / u;
            if !o.is_finite() {
                return Err(Self::too_far(*o));
            }
        }
        Ok(())
    }

    /// Scaled Mahalanobis distance `MD = z' C^-1 z / k` (Eq. 14); no
    /// allocation (the stream calls it once per spot). The quadratic form
    /// is summed on z scaled by a power of two (exact), so that only a
    /// distance that itself exceeds the floating-point range is an error.
    pub fn distance(&self, spot: &[f64]) -> Result<f64> {
        self.check(spot)?;
        let k = self.n_features();
        let u = self.z_scale(spot);
        let mut md = 0.0;
        for a in 0..k {
            let za = self.z(spot, a) * u;
            for b in 0..k {
                md += za * self.inverse.get(a, b) * (self.z(spot, b) * u);
            }
        }
        let md = md / k as f64 / u / u;
        if md.is_finite() {
            Ok(md)
        } else {
            Err(Self::too_far(md))
        }
    }
}

/// Largest condition number of a correlation matrix: beyond it the
/// distances lose most of their digits to rounding.
const MAX_CONDITION: f64 = 1e12;

/// The 1-norm (largest column sum of |entries|) of a k x k matrix.
fn norm_1(k: usize, m: &[f64]) -> f64 {
    (0..k)
        .map(|col| (0..k).map(|row| m[row * k + col].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The inverse of a symmetric positive definite k x k matrix (row-major)
/// by nalgebra's Cholesky factorisation (no run-time CPU dispatch: the same
/// bits on every machine), made exactly symmetric; `None` if it is not
/// positive definite.
pub fn inverse_spd(k: usize, c: &[f64]) -> Option<Vec<f64>> {
    if c.len() != k * k || c.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let inverse = nalgebra::DMatrix::from_row_slice(k, k, c)
        .cholesky()?
        .inverse();
    // symmetric by construction up to rounding: make it exactly so
    let mut out = vec![0.0; k * k];
    for a in 0..k {
        for b in 0..k {
            out[a * k + b] = 0.5 * (inverse[(a, b)] + inverse[(b, a)]);
        }
    }
    Some(out)
}

#[cfg(all(test, feature = "train"))]
mod tests {
    use super::*;

    fn spots() -> Matrix {
        let data: Vec<f64> = (0..40)
            .flat_map(|i| {
                let t = i as f64;
                [
                    t.sin(),
                    (1.3 * t).cos() + 0.2 * t.sin(),
                    0.01 * (0.7 * t).sin(),
                ]
            })
            .collect();
        Matrix::new(40, 3, data).unwrap()
    }

    #[test]
    fn mean_reference_distance_is_n_minus_1_over_n() {
        let f = spots();
        let ms = MahalanobisSpace::fit(&f).unwrap();
        let mean: f64 = (0..40).map(|i| ms.distance(f.row(i)).unwrap()).sum::<f64>() / 40.0;
        assert!((mean - 39.0 / 40.0).abs() < 1e-12, "{mean}");
    }

    #[test]
    fn contributions_sum_to_the_distance() {
        let ms = MahalanobisSpace::fit(&spots()).unwrap();
        let spot = [0.3, -2.0, 0.05];
        let mut terms = [0.0; 3];
        ms.contributions_into(&spot, &mut terms).unwrap();
        let md = ms.distance(&spot).unwrap();
        assert!((terms.iter().sum::<f64>() - md).abs() < 1e-12 * md);
        assert!(ms.distance(&ms.mean).unwrap().abs() < 1e-30);
    }

    #[test]
    fn spd_inverse() {
        let c = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let inv = inverse_spd(3, &c).unwrap();
        for a in 0..3 {
            for b in 0..3 {
                let p: f64 = (0..3).map(|m| c[a * 3 + m] * inv[m * 3 + b]).sum();
                assert!((p - if a == b { 1.0 } else { 0.0 }).abs() < 1e-14);
            }
        }
        assert!(inverse_spd(2, &[1.0, 2.0, 2.0, 1.0]).is_none());
    }

    #[test]
    fn the_space_is_scale_invariant() {
        let f = spots();
        let ms = MahalanobisSpace::fit(&f).unwrap();
        let spot = [0.3, -2.0, 0.05];
        let want = ms.distance(&spot).unwrap();
        for scale in [1e-300, 1e-150, 1e150, 1e300] {
            let scaled =
                Matrix::new(40, 3, f.as_slice().iter().map(|v| v * scale).collect()).unwrap();
            let got = MahalanobisSpace::fit(&scaled)
                .unwrap()
                .distance(&spot.map(|v| v * scale))
                .unwrap();
            assert!((got - want).abs() <= 1e-9 * want, "{scale}: {got} {want}");
        }
        // far, but finite in the end; farther than floating point: an error
        assert!(ms.distance(&[1e150, 0.0, 0.0]).unwrap().is_finite());
        assert!(ms.distance(&[1e300, -1e300, 1e300]).is_err());
    }

    #[test]
    fn degenerate_spaces_are_errors() {
        let constant = Matrix::new(5, 2, vec![1.0, 0.0, 2.0, 0.0, 3.0, 0.0, 4.0, 0.0, 5.0, 0.0]);
        let err = MahalanobisSpace::fit(&constant.unwrap()).unwrap_err();
        assert!(err.to_string().contains("feature 1 is constant"), "{err}");
        let few = Matrix::new(3, 3, vec![1.0, 2.0, 3.0, 2.0, 1.0, 0.0, 0.5, 0.5, 0.7]).unwrap();
        assert!(matches!(
            MahalanobisSpace::fit(&few),
            Err(AssessError::TooShort { .. })
        ));
        let collinear: Vec<f64> = (0..10).flat_map(|i| [i as f64, 2.0 * i as f64]).collect();
        let err = MahalanobisSpace::fit(&Matrix::new(10, 2, collinear).unwrap()).unwrap_err();
        assert!(matches!(err, AssessError::Singular(_)), "{err}");
    }

    /// A space a fit accepts, near its condition limit, is one a model file
    /// may hold: its inverse's rounding is not taken for a corrupt file
    /// (12 spots of 8 features, two of them nearly the same: a short
    /// training run with an extra channel), while a changed inverse is.
    #[test]
    fn an_ill_conditioned_space_that_fits_validates() {
        let (n, k) = (12, 8);
        let mut x: Vec<f64> = (0..n * k)
            .map(|i| ((i * i) as f64 * 0.731 + i as f64 * 1.37).sin())
            .collect();
        for i in 0..n {
            x[i * k + 7] = x[i * k] + 1e-5 * ((i as f64) * 2.9).cos();
        }
        let ms = MahalanobisSpace::fit(&Matrix::new(n, k, x).unwrap()).unwrap();
        let condition = norm_1(k, ms.correlation.as_slice()) * norm_1(k, ms.inverse.as_slice());
        assert!(
            condition > 1e9 && condition < MAX_CONDITION,
            "{condition:e}"
        );
        let worst = (0..k * k)
            .map(|ab| {
                let (a, b) = (ab / k, ab % k);
                let p: f64 = (0..k)
                    .map(|c| ms.correlation.get(a, c) * ms.inverse.get(c, b))
                    .sum();
                (p - if a == b { 1.0 } else { 0.0 }).abs()
            })
            .fold(0.0, f64::max);
        assert!(worst > 1e-6, "{worst:e}: a residual the old check refused");
        ms.validate(k).unwrap();
        // an inverse changed by 0.1 % in every entry, or 1 % in one pair, is not
        for (entries, factor) in [(vec![1, k], 1.01), ((0..k * k).collect(), 1.001)] {
            let mut changed = ms.clone();
            let mut inverse = changed.inverse.as_slice().to_vec();
            for i in entries {
                inverse[i] *= factor;
            }
            changed.inverse = Matrix::new(k, k, inverse).unwrap();
            assert!(changed.validate(k).is_err(), "{factor}");
        }
    }
}
