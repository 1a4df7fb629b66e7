//! The double-rod cylinder (spec "Cylinder", the paper's Tables 2 and 3):
//! chamber volumes, pressure build-up and the internal leakage across the
//! piston.

use crate::params::PlantParams;

/// The cylinder's constants, computed once per parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Annular piston area A, m^2.
    pub area: f64,
    chamber_length: f64,
    dead_volume: f64,
    bulk_modulus: f64,
    /// qL = leakage dp: pi D (c/2)^3 / (12 mu Lc).
    leakage: f64,
}

impl Cylinder {
    /// The constants of `p`'s cylinder.
    pub fn new(p: &PlantParams) -> Self {
        Self {
            area: piston_area(p),
            chamber_length: p.chamber_length,
            dead_volume: p.dead_volume,
            bulk_modulus: p.bulk_modulus,
            leakage: leakage_flow(p, p.clearance, 1.0),
        }
    }

    /// Internal leakage from A to B at pressure difference `dp`, m^3/s.
    #[inline]
    pub fn leakage_flow(&self, dp: f64) -> f64 {
        self.leakage * dp
    }

    /// [`pressure_rates`] with the constants.
    #[inline]
    pub fn pressure_rates(&self, x: f64, v: f64, qa: f64, qb: f64, ql: f64) -> (f64, f64) {
        let va = self.area * (self.chamber_length + x) + self.dead_volume;
        let vb = self.area * (self.chamber_length - x) + self.dead_volume;
        (
            self.bulk_modulus / va * (qa - (self.area * v + ql)),
            self.bulk_modulus / vb * (qb + (self.area * v + ql)),
        )
    }
}

/// Annular piston area A = pi/4 (D^2 - d^2), m^2, equal on both sides.
pub fn piston_area(p: &PlantParams) -> f64 {
    std::f64::consts::FRAC_PI_4 * (p.piston_diameter.powi(2) - p.rod_diameter.powi(2))
}

/// Chamber volumes (VA, VB) at piston position x, m^3:
/// `VA = A (L0 + x) + Vdead`, `VB = A (L0 - x) + Vdead`.
pub fn chamber_volumes(p: &PlantParams, area: f64, x: f64) -> (f64, f64) {
    (
        area * (p.chamber_length + x) + p.dead_volume,
        area * (p.chamber_length - x) + p.dead_volume,
    )
}

/// Internal leakage from A to B through the laminar annular gap, m^3/s:
/// `qL = pi D c^3 (pA - pB) / (12 mu Lc)`, with the gap height c half the
/// clearance on diameter and mu = rho nu.
pub fn leakage_flow(p: &PlantParams, clearance: f64, dp: f64) -> f64 {
    let gap = 0.5 * clearance;
    let dynamic_viscosity = p.density * p.kinematic_viscosity;
    std::f64::consts::PI * p.leakage_diameter * gap.powi(3) * dp
        / (12.0 * dynamic_viscosity * p.contact_length)
}

/// Pressure rates (pA', pB'), Pa/s, for valve flows `qa`, `qb` into the
/// chambers, piston velocity `v` and leakage `ql` from A to B:
/// `pA' = beta/VA (qA - A v - qL)`, `pB' = beta/VB (qB + A v + qL)`.
pub fn pressure_rates(
    p: &PlantParams,
    area: f64,
    x: f64,
    v: f64,
    qa: f64,
    qb: f64,
    ql: f64,
) -> (f64, f64) {
    let (va, vb) = chamber_volumes(p, area, x);
    (
        p.bulk_modulus / va * (qa - area * v - ql),
        p.bulk_modulus / vb * (qb + area * v + ql),
    )
}

/// Hydraulic natural frequency `wh = sqrt(beta A^2 (1/VA + 1/VB) / m)`, rad/s.
pub fn hydraulic_natural_frequency(p: &PlantParams, x: f64) -> f64 {
    let area = piston_area(p);
    let (va, vb) = chamber_volumes(p, area, x);
    (p.bulk_modulus * area * area * (1.0 / va + 1.0 / vb) / p.mass).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annular_area() {
        let a = piston_area(&PlantParams::default());
        assert!((a - 5.655e-3).abs() < 1e-6, "{a}");
    }

    #[test]
    fn leakage_of_one_millimetre_at_ten_bar() {
        let p = PlantParams::default();
        let q = leakage_flow(&p, 1.0e-3, 10e5);
        assert!((q - 1.925e-3).abs() < 1e-6, "{q}");
        // The cube law: the normal clearance (1e-5 mm) leaks 1e-15 of that.
        // (The spec's "below 1e-20" is off by two decades: it is 1.9e-18.)
        let normal = leakage_flow(&p, p.clearance, 10e5);
        assert!((normal / q - 1e-15).abs() < 1e-24, "{normal}");
    }

    #[test]
    fn volumes_swap_with_position() {
        let p = PlantParams::default();
        let a = piston_area(&p);
        let (va, vb) = chamber_volumes(&p, a, 0.1);
        let (va2, vb2) = chamber_volumes(&p, a, -0.1);
        assert!((va - vb2).abs() < 1e-18 && (vb - va2).abs() < 1e-18);
        assert!(va > vb);
    }

    #[test]
    fn extending_piston_compresses_b() {
        let p = PlantParams::default();
        let a = piston_area(&p);
        let (dpa, dpb) = pressure_rates(&p, a, 0.0, 0.01, 0.0, 0.0, 0.0);
        assert!(dpa < 0.0 && dpb > 0.0);
        assert!((dpa + dpb).abs() < 1e-6 * dpb);
    }

    #[test]
    fn natural_frequency_at_centre() {
        let w = hydraulic_natural_frequency(&PlantParams::default(), 0.0);
        // beta A^2 (2/V)/m with V = A*0.15 + 5e-5
        let a = 5.654_866_776e-3_f64;
        let v = a * 0.15 + 5e-5;
        let expected = (17e8 * a * a * 2.0 / v / 10.0).sqrt();
        assert!((w - expected).abs() < 1e-6 * expected, "{w} {expected}");
    }
}
