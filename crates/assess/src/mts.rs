//! The Mahalanobis space of the Mahalanobis-Taguchi system (spec `method.md`
//! section 5; the paper's Eqs. 10-14).

use serde::{Deserialize, Serialize};

use crate::error::{AssessError, Result};
use crate::matrix::Matrix;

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
    /// Builds the space from `features` (n spots x k features).
    #[cfg(feature = "train")]
    pub fn fit(features: &Matrix) -> Result<Self> {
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
        let mean: Vec<f64> = (0..k)
            .map(|j| (0..n).map(|i| features.get(i, j)).sum::<f64>() / nf)
            .collect();
        let std: Vec<f64> = (0..k)
            .map(|j| {
                let ss: f64 = (0..n).map(|i| (features.get(i, j) - mean[j]).powi(2)).sum();
                (ss / (nf - 1.0)).sqrt()
            })
            .collect();
        if let Some(j) = std.iter().position(|s| *s == 0.0) {
            return Err(AssessError::Singular(format!(
                "feature {j} is constant over the {n} reference spots"
            )));
        }
        let z = |i: usize, j: usize| (features.get(i, j) - mean[j]) / std[j];
        let mut c = vec![0.0; k * k];
        for a in 0..k {
            for b in 0..k {
                c[a * k + b] = (0..n).map(|i| z(i, a) * z(i, b)).sum::<f64>() / (nf - 1.0);
            }
        }
        let inverse = crate::linalg::inverse_spd(k, &c)
            .filter(|inv| inv.iter().all(|v| v.is_finite()))
            .ok_or_else(|| {
                AssessError::Singular(
                    "the correlation matrix is not positive definite (linearly dependent features)"
                        .into(),
                )
            })?;
        Ok(Self {
            mean,
            std,
            correlation: Matrix::new(k, k, c)?,
            inverse: Matrix::new(k, k, inverse)?,
        })
    }

    /// Checks a space read from a file: k features, positive deviations,
    /// finite numbers, and an inverse that is the inverse of the correlation.
    pub fn validate(&self, features: usize) -> Result<()> {
        let bad = |what: String| Err(AssessError::ModelFile(format!("Mahalanobis space: {what}")));
        let k = features;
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
        for a in 0..k {
            for b in 0..k {
                let product: f64 = (0..k)
                    .map(|c| self.correlation.get(a, c) * self.inverse.get(c, b))
                    .sum();
                let identity = if a == b { 1.0 } else { 0.0 };
                if (product - identity).abs() > 1e-6 {
                    return bad("the inverse does not invert the correlation matrix".into());
                }
            }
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

    /// Per-feature terms `z_i (C^-1 z)_i / k` of the scaled distance, written
    /// into `out`; they sum to [`Self::distance`]. No allocation.
    pub fn contributions_into(&self, spot: &[f64], out: &mut [f64]) -> Result<()> {
        self.check(spot)?;
        let k = self.n_features();
        for (a, o) in out.iter_mut().enumerate().take(k) {
            let za = (spot[a] - self.mean[a]) / self.std[a];
            let cz: f64 = (0..k)
                .map(|b| self.inverse.get(a, b) * (spot[b] - self.mean[b]) / self.std[b])
                .sum();
            *o = za * cz / k as f64;
        }
        Ok(())
    }

    /// Scaled Mahalanobis distance `MD = z' C^-1 z / k` (Eq. 14); no
    /// allocation (the stream calls it once per spot).
    pub fn distance(&self, spot: &[f64]) -> Result<f64> {
        self.check(spot)?;
        let k = self.n_features();
        let z = |a: usize| (spot[a] - self.mean[a]) / self.std[a];
        let mut md = 0.0;
        for a in 0..k {
            let za = z(a);
            for b in 0..k {
                md += za * self.inverse.get(a, b) * z(b);
            }
        }
        Ok(md / k as f64)
    }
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
}
