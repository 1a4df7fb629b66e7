//! Autoregressive models by Burg's method with MATLAB `arburg` semantics,
//! and order selection by AIC (spec `method.md` section 4; the paper's
//! Eqs. 8, 9 and 15).

use crate::error::{AssessError, Result, check_finite};

/// An AR(p) model `x_t = sum_i phi_i x_{t-i} + a_t` (Eq. 8).
#[derive(Debug, Clone, PartialEq)]
pub struct ArModel {
    /// phi_1 .. phi_p. MATLAB's polynomial is `[1, -phi_1, ..., -phi_p]`.
    pub coefficients: Vec<f64>,
    /// Variance of the driving noise, arburg's E_p.
    pub noise_variance: f64,
    /// Reflection coefficients k_1 .. k_p (arburg's third output).
    pub reflection: Vec<f64>,
}

/// Reusable buffers for Burg's recursion on series of up to `capacity`
/// samples: fitting through a workspace allocates nothing.
#[derive(Debug, Clone)]
pub struct BurgWorkspace {
    order: usize,
    forward: Vec<f64>,
    backward: Vec<f64>,
    polynomial: Vec<f64>,
    previous: Vec<f64>,
    reflection: Vec<f64>,
    /// E_n of the series scaled by 2^-e; `unscaled` = 2^e, `log_scale` = ln 2^2e.
    energies: Vec<f64>,
    unscaled: f64,
    log_scale: f64,
}

impl BurgWorkspace {
    /// Buffers for order `order` on series of up to `capacity` samples.
    pub fn new(order: usize, capacity: usize) -> Self {
        Self {
            order,
            forward: vec![0.0; capacity],
            backward: vec![0.0; capacity],
            polynomial: vec![0.0; order + 1],
            previous: vec![0.0; order + 1],
            reflection: vec![0.0; order],
            energies: vec![0.0; order + 1],
            unscaled: 1.0,
            log_scale: 0.0,
        }
    }

    /// Runs Burg's recursion on `x` up to the workspace's order. `location`
    /// names the series in errors. Afterwards [`Self::coefficients`],
    /// [`Self::reflection`] and [`Self::noise_variance`] hold the result.
    pub fn fit(&mut self, x: &[f64], location: impl Fn() -> String) -> Result<()> {
        let p = self.order;
        let n = x.len();
        if p == 0 {
            return Err(AssessError::setting("order", 0, "must be at least 1"));
        }
        if n <= p {
            return Err(AssessError::TooShort {
                what: "series for Burg's method",
                needed: p + 1,
                got: n,
            });
        }
        if n > self.forward.len() {
            return Err(AssessError::Shape {
                what: "Burg workspace",
                detail: format!("series of {n} samples, capacity {}", self.forward.len()),
            });
        }
        check_finite("series for Burg's method", x, |i| format!("sample {i}"))?;
        // Burg's coefficients do not change when the series is scaled:
        // work on x * 2^-e, with 2^e near the largest |x|, so that no sum of
        // squares overflows or underflows (scaling by a power of two is
        // exact, so ordinary series give the same bits as unscaled).
        let largest = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if largest == 0.0 {
            return Err(AssessError::ZeroEnergy {
                location: location(),
            });
        }
        let exponent = crate::math::binary_exponent(largest);
        let scale = crate::math::power_of_two(-exponent);
        let (ef, eb) = (&mut self.forward[..n], &mut self.backward[..n]);
        for ((f, b), v) in ef.iter_mut().zip(eb.iter_mut()).zip(x) {
            *f = v * scale;
            *b = *f;
        }
        let energy: f64 = ef.iter().map(|v| v * v).sum();
        let a = &mut self.polynomial;
        a.fill(0.0);
        a[0] = 1.0;
        self.energies[0] = energy / n as f64;
        self.log_scale = 2.0 * f64::from(exponent) * std::f64::consts::LN_2;
        // At stage m the live errors are ef[m..n] (forward) and eb[0..n-m]
        // (backward), each n - m long.
        for m in 1..=p {
            let len = n - m;
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..len {
                let (f, b) = (ef[i + m], eb[i]);
                num += b * f;
                den += f * f + b * b;
            }
            if den == 0.0 {
                return Err(AssessError::Degenerate {
                    order: m,
                    location: location(),
                });
            }
            let k = -2.0 * num / den;
            for i in (0..len).rev() {
                let (f, b) = (ef[i + m], eb[i]);
                ef[i + m] = f + k * b;
                eb[i] = b + k * f;
            }
            // Levinson update: a = [a; 0] + k [0; flip(a)]
            self.previous[..=m].copy_from_slice(&a[..=m]);
            for (i, ai) in a.iter_mut().enumerate().take(m + 1).skip(1) {
                *ai += k * self.previous[m - i];
            }
            self.reflection[m - 1] = k;
            self.energies[m] = (1.0 - k * k) * self.energies[m - 1];
        }
        self.unscaled = crate::math::power_of_two(exponent);
        Ok(())
    }

    /// phi_i = -a_i of the last fit.
    pub fn coefficients(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        self.polynomial[1..].iter().map(|a| -a)
    }

    /// Reflection coefficients of the last fit.
    pub fn reflection(&self) -> &[f64] {
        &self.reflection
    }

    /// ln E_n, the log noise variance after stage n (0 ..= order) of the
    /// last fit (-inf where E_n is 0): finite however large or small the
    /// series was.
    pub fn log_energy(&self, n: usize) -> f64 {
        crate::math::ln(self.energies[n]) + self.log_scale
    }

    /// Noise variance E_p of the last fit (may overflow to inf or underflow
    /// to 0 for series near the ends of the floating-point range).
    pub fn noise_variance(&self) -> f64 {
        // E 2^2e as (E 2^e) 2^e: 2^2e itself may not be a number
        self.energies[self.order] * self.unscaled * self.unscaled
    }
}

/// A workspace for `order` (the setting `name`) on `x`, after checking the
/// order against the length (before anything is allocated).
fn workspace(x: &[f64], order: usize, name: &'static str) -> Result<BurgWorkspace> {
    if order == 0 {
        return Err(AssessError::setting(name, 0, "must be at least 1"));
    }
    if x.len() <= order {
        return Err(AssessError::TooShort {
            what: "series for Burg's method (more samples than the order)",
            needed: order.saturating_add(1),
            got: x.len(),
        });
    }
    Ok(BurgWorkspace::new(order, x.len()))
}

/// Burg's method, MATLAB `arburg(x, order)`: no mean removal. A noise
/// variance beyond the floating-point range (a series near 1e+-150 in
/// size) is an error; the coefficients are scale-invariant and exist.
pub fn burg(x: &[f64], order: usize) -> Result<ArModel> {
    let mut ws = workspace(x, order, "order")?;
    ws.fit(x, || "series".to_owned())?;
    let noise_variance = ws.noise_variance();
    if !ws.log_energy(order).is_finite() {
        // E_p of the normalised series is 0: exactly predictable
        return Err(AssessError::Degenerate {
            order,
            location: "series".into(),
        });
    }
    if !(noise_variance.is_finite() && noise_variance > 0.0) {
        return Err(AssessError::OutOfRange {
            what: "noise variance",
            position: "the series".into(),
            value: noise_variance,
            reason: format!(
                "it is beyond the floating-point range (ln E_p = {:.4}); the coefficients \
                 do not depend on the series' size: rescale it",
                ws.log_energy(order)
            ),
        });
    }
    Ok(ArModel {
        coefficients: ws.coefficients().collect(),
        noise_variance,
        reflection: ws.reflection().to_vec(),
    })
}

/// The reflection coefficients of Burg's recursion (arburg's third output),
/// for a series of any size.
pub fn reflection(x: &[f64], order: usize) -> Result<Vec<f64>> {
    let mut ws = workspace(x, order, "order")?;
    ws.fit(x, || "series".to_owned())?;
    Ok(ws.reflection().to_vec())
}

/// Burg's method on `x - mean(x)`.
pub fn burg_demeaned(x: &[f64], order: usize) -> Result<ArModel> {
    check_finite("series for Burg's method", x, |i| format!("sample {i}"))?;
    workspace(x, order, "order")?;
    // the mean of x 2^-e (exact scaling), so that no sum overflows
    let largest = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = crate::math::unit_scale(largest);
    let mean = x.iter().map(|v| v * scale).sum::<f64>() / x.len() as f64 / scale;
    let centred: Vec<f64> = x.iter().map(|v| v - mean).collect();
    burg(&centred, order)
}

/// AIC(n) = N ln sigma^2(n) + 2n for n = 1 ..= max_order (Eq. 9), with
/// sigma^2(n) Burg's noise variance of order n.
pub fn aic(x: &[f64], max_order: usize) -> Result<Vec<f64>> {
    let mut ws = workspace(x, max_order, "max_order")?;
    ws.fit(x, || "series".to_owned())?;
    let n = x.len() as f64;
    (1..=max_order)
        .map(|order| {
            let log_e = ws.log_energy(order);
            if log_e.is_finite() {
                Ok(n * log_e + 2.0 * order as f64)
            } else {
                Err(AssessError::Degenerate {
                    order,
                    location: "series".into(),
                })
            }
        })
        .collect()
}

/// The order of the global minimum of [`aic`] (the lowest on ties).
pub fn aic_order(x: &[f64], max_order: usize) -> Result<usize> {
    let values = aic(x, max_order)?;
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v < values[best] {
            best = i;
        }
    }
    Ok(best + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AR(2) x_t = 1.2 x_{t-1} - 0.5 x_{t-2} + a_t with a fixed pseudo-noise.
    fn ar2(n: usize) -> Vec<f64> {
        let mut uniform = crate::test_data::uniform(12345);
        let mut noise = || uniform() - 0.5;
        let mut x = vec![0.0; n];
        for t in 2..n {
            x[t] = 1.2 * x[t - 1] - 0.5 * x[t - 2] + noise();
        }
        x
    }

    #[test]
    fn recovers_an_ar2_process() {
        let m = burg(&ar2(20_000), 2).unwrap();
        assert!(
            (m.coefficients[0] - 1.2).abs() < 0.02,
            "{:?}",
            m.coefficients
        );
        assert!((m.coefficients[1] + 0.5).abs() < 0.02);
        assert!((m.noise_variance - 1.0 / 12.0).abs() < 0.005);
        assert!((m.reflection[1] - 0.5).abs() < 0.02, "k2 = -phi22");
    }

    #[test]
    fn order_one_has_the_closed_form() {
        // k1 = -2 sum x_t x_{t-1} / sum (x_t^2 + x_{t-1}^2)
        let x = [1.0, 2.0, 0.5, -1.0, 0.25];
        let num: f64 = x.windows(2).map(|w| w[0] * w[1]).sum();
        let den: f64 = x.windows(2).map(|w| w[0] * w[0] + w[1] * w[1]).sum();
        let m = burg(&x, 1).unwrap();
        assert!((m.reflection[0] + 2.0 * num / den).abs() < 1e-15);
        assert!((m.coefficients[0] - 2.0 * num / den).abs() < 1e-15);
        let e0 = x.iter().map(|v| v * v).sum::<f64>() / 5.0;
        assert!((m.noise_variance - e0 * (1.0 - m.reflection[0].powi(2))).abs() < 1e-15);
    }

    #[test]
    fn aic_finds_order_two() {
        assert_eq!(aic_order(&ar2(5000), 8).unwrap(), 2);
    }

    #[test]
    fn bad_series_are_errors() {
        assert!(matches!(
            burg(&[1.0, 2.0, 3.0], 3),
            Err(AssessError::TooShort { .. })
        ));
        assert!(matches!(
            burg(&[0.0; 10], 3),
            Err(AssessError::ZeroEnergy { .. })
        ));
        let err = burg(&[1.0, f64::NAN, 3.0, 4.0, 5.0], 2).unwrap_err();
        assert!(err.to_string().contains("sample 1"), "{err}");
        assert!(burg(&[1.0, 2.0], 0).is_err());
    }

    #[test]
    fn workspace_is_reusable() {
        let x = ar2(200);
        let mut ws = BurgWorkspace::new(3, 100);
        ws.fit(&x[..50], String::new).unwrap();
        ws.fit(&x[50..100], String::new).unwrap();
        let direct = burg(&x[50..100], 3).unwrap();
        assert_eq!(ws.coefficients().collect::<Vec<_>>(), direct.coefficients);
    }
}
