//! Student's t distribution function, from IEEE operations and musl's
//! `log`, `exp` and `lgamma` (the `libm` crate) only.
//!
//! statrs has it, but through `f64::ln` and `f64::exp`, which call the C
//! library: glibc's FMA and non-FMA variants round differently in the last
//! bit, and a forecast's interval is solved on this function (crate
//! `hsa-assess`, `prognosis`), so it must give the same bits on every
//! machine. statrs stays the test's reference.

/// Relative size of the continued fraction's last step at which it stops.
const EPSILON: f64 = 1e-16;
/// Steps of the continued fraction at most (for the degrees of freedom of
/// a forecast it needs a few dozen).
const STEPS: usize = 500;
/// Smallest size a Lentz denominator is given (it must not vanish).
const TINY: f64 = 1e-300;

/// P(T <= t) for T Student-t distributed with `nu` > 0 degrees of freedom:
/// with x = ν / (ν + t²), half the regularized incomplete beta function
/// I_x(ν/2, 1/2) in the tail (Abramowitz and Stegun 26.7.1), from the side
/// that has no cancellation. NaN for NaN input or `nu` not above 0; 0 and 1
/// at -inf and +inf.
pub fn students_t_cdf(t: f64, nu: f64) -> f64 {
    if t.is_nan() || nu.is_nan() || nu <= 0.0 {
        return f64::NAN;
    }
    if t.is_infinite() {
        return if t > 0.0 { 1.0 } else { 0.0 };
    }
    let t2 = t * t;
    // the tail probability P(T > |t|) = I_x(ν/2, 1/2) / 2, x and 1 − x each
    // computed directly
    let (x, one_minus_x) = (nu / (nu + t2), t2 / (nu + t2));
    let tail = 0.5 * regularized_beta(x, one_minus_x, 0.5 * nu, 0.5);
    if t > 0.0 { 1.0 - tail } else { tail }
}

/// I_x(a, b), the regularized incomplete beta function, for a, b > 0 and x
/// in [0, 1] given with 1 − x (so that neither loses digits): the continued
/// fraction of Abramowitz and Stegun 26.5.8 by the modified Lentz method,
/// on the side x < (a + 1) / (a + b + 2) where it converges fast
/// (I_x(a, b) = 1 − I_(1−x)(b, a) on the other).
fn regularized_beta(x: f64, one_minus_x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if one_minus_x <= 0.0 {
        return 1.0;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - regularized_beta(one_minus_x, x, b, a);
    }
    let log_front = a * libm::log(x) + b * libm::log(one_minus_x) + libm::lgamma(a + b)
        - libm::lgamma(a)
        - libm::lgamma(b);
    libm::exp(log_front) * continued_fraction(x, a, b) / a
}

/// The continued fraction 1 / (1 + d1 / (1 + d2 / (1 + ...))) of I_x(a, b)
/// (A&S 26.5.8), d_(2m+1) = −(a+m)(a+b+m)x / ((a+2m)(a+2m+1)) and d_(2m) =
/// m(b−m)x / ((a+2m−1)(a+2m)), by the modified Lentz method.
fn continued_fraction(x: f64, a: f64, b: f64) -> f64 {
    let nonzero = |v: f64| if v.abs() < TINY { TINY } else { v };
    let mut c = 1.0;
    let mut d = 1.0 / nonzero(1.0 - (a + b) * x / (a + 1.0));
    let mut h = d;
    for m in 1..=STEPS {
        let m = m as f64;
        let m2 = 2.0 * m;
        for step in [
            m * (b - m) * x / ((a + m2 - 1.0) * (a + m2)),
            -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0)),
        ] {
            d = 1.0 / nonzero(1.0 + step * d);
            c = nonzero(1.0 + step / c);
            h *= d * c;
        }
        if (d * c - 1.0).abs() < EPSILON {
            break;
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use statrs::distribution::{ContinuousCDF, StudentsT};

    #[test]
    fn the_distribution_function_is_mpmaths_to_1e_13() {
        // mpmath's betainc at 40 digits (0.5 I_x(ν/2, 1/2), the tail)
        let table = [
            (1.5, -0.35, 0.38459036004288605),
            (3.0, 2.2, 0.9424140240117647),
            (5.0, -7.5, 0.0003331266244830902),
            (10.0, 0.05, 0.5194465064762994),
            (17.0, -1.65, 0.058647925691824615),
            (30.0, -1.65, 0.05468796739243559),
            (58.0, 3.1, 0.9985076545657781),
            (100.0, -0.8, 0.21280358028472773),
            (1000.0, 2.0, 0.9771148267533741),
            (4.0, -40.0, 1.1670081613006343e-06),
        ];
        for (nu, t, exact) in table {
            let ours = students_t_cdf(t, nu);
            assert!(
                (ours - exact).abs() <= 1e-13 * exact,
                "nu {nu}, t {t}: {ours} vs {exact}"
            );
        }
    }

    #[test]
    fn the_distribution_function_is_statrs_to_its_accuracy() {
        // statrs's own error reaches 1e-11 (nu 30, t -1.65: 1.3e-12 relative
        // to mpmath's value; ours 2e-14)
        for nu in [
            1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 10.0, 17.0, 30.0, 58.0, 100.0, 1000.0,
        ] {
            let reference = StudentsT::new(0.0, 1.0, nu).unwrap();
            for i in -400..=400 {
                let t = f64::from(i) * 0.05;
                let (ours, theirs) = (students_t_cdf(t, nu), reference.cdf(t));
                // relative to the smaller tail, where the digits are
                let scale = theirs.min(1.0 - theirs);
                assert!(
                    (ours - theirs).abs() <= 1e-10 * scale,
                    "nu {nu}, t {t}: {ours} vs {theirs}"
                );
            }
        }
    }

    #[test]
    fn known_values_and_the_edges() {
        // ν = 1 is the Cauchy distribution: 1/2 + atan(t)/π
        for t in [-30.0, -2.0, -0.3, 0.0, 0.7, 4.0] {
            let cauchy = 0.5 + libm::atan(t) / std::f64::consts::PI;
            assert!((students_t_cdf(t, 1.0) - cauchy).abs() < 1e-15, "t {t}");
        }
        // ν = 2: 1/2 + t / (2 sqrt(2 + t²))
        for t in [-5.0_f64, -1.0, 0.25, 3.0] {
            let two = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            assert!((students_t_cdf(t, 2.0) - two).abs() < 1e-15, "t {t}");
        }
        assert_eq!(students_t_cdf(0.0, 7.0), 0.5);
        assert_eq!(students_t_cdf(f64::INFINITY, 3.0), 1.0);
        assert_eq!(students_t_cdf(f64::NEG_INFINITY, 3.0), 0.0);
        assert!(students_t_cdf(f64::NAN, 3.0).is_nan());
        assert!(students_t_cdf(1.0, 0.0).is_nan());
        for t in [0.1, 1.0, 2.5, 9.0] {
            assert!((students_t_cdf(-t, 6.0) - (1.0 - students_t_cdf(t, 6.0))).abs() < 1e-16);
        }
    }
}
