//! Classic fourth-order Runge-Kutta at a fixed step.

/// One RK4 step of `y' = f(t, y)` from `y` at `t` over `h`.
#[inline(always)]
pub fn rk4_step<const N: usize>(
    f: impl Fn(f64, &[f64; N]) -> [f64; N],
    t: f64,
    y: &[f64; N],
    h: f64,
) -> [f64; N] {
    let shifted =
        |k: &[f64; N], scale: f64| -> [f64; N] { std::array::from_fn(|i| y[i] + scale * k[i]) };
    let k1 = f(t, y);
    let k2 = f(t + 0.5 * h, &shifted(&k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &shifted(&k2, 0.5 * h));
    let k4 = f(t + h, &shifted(&k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exponential decay: the one-step error is h^5/120 to leading order.
    #[test]
    fn exponential_is_fourth_order() {
        let err = |h: f64| {
            let mut y = [1.0];
            let n = (1.0 / h).round() as usize;
            for k in 0..n {
                y = rk4_step(|_, y| [-y[0]], k as f64 * h, &y, h);
            }
            (y[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "{ratio}");
    }

    #[test]
    fn time_dependent_rhs_is_integrated_exactly_for_cubics() {
        // y' = 3 t^2 has y = t^3: RK4 is exact for cubic quadratures.
        let y = rk4_step(|t, _| [3.0 * t * t], 1.0, &[1.0], 0.5);
        assert!((y[0] - 1.5f64.powi(3)).abs() < 1e-14);
    }
}
