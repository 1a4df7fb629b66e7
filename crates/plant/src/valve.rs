//! The four-edge servo valve (spec "Servo valve", the paper's Table 1):
//! second-order spool dynamics and turbulent-laminar orifice flow.

use crate::error::{PlantError, Result};
use crate::params::PlantParams;

/// Metering-edge geometry fixed by the valve rating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveSizing {
    /// Edge area at full opening Amax, m^2.
    pub max_area: f64,
    /// Hydraulic diameter Dh = sqrt(4 Amax / pi), m.
    pub hydraulic_diameter: f64,
}

impl ValveSizing {
    /// Solves the rating for Amax by fixed-point iteration: at full opening
    /// and the rated pressure drop one edge passes exactly the rated flow.
    pub fn from_rating(p: &PlantParams) -> Result<Self> {
        let speed = (2.0 * p.rated_pressure_drop / p.density).sqrt();
        let mut cq = p.flow_coefficient_max;
        for _ in 0..100 {
            let max_area = p.rated_flow / (cq * speed);
            let hydraulic_diameter = (4.0 * max_area / std::f64::consts::PI).sqrt();
            let next = flow_coefficient(p, hydraulic_diameter, speed);
            if (next - cq).abs() <= 1e-15 * cq {
                return Ok(Self {
                    max_area: p.rated_flow / (next * speed),
                    hydraulic_diameter,
                });
            }
            cq = next;
        }
        Err(PlantError::invalid(
            "rated_flow",
            p.rated_flow,
            "the valve sizing did not converge (check the flow coefficient and viscosity)",
        ))
    }
}

/// Cq(lambda) = Cq_max tanh(2 lambda / lambda_crit), lambda = Dh * speed / nu,
/// where `speed` = sqrt(2|dp|/rho).
fn flow_coefficient(p: &PlantParams, hydraulic_diameter: f64, speed: f64) -> f64 {
    let flow_number = hydraulic_diameter * speed / p.kinematic_viscosity;
    p.flow_coefficient_max * libm::tanh(2.0 * flow_number / p.critical_flow_number)
}

/// Flow through one metering edge with opening `opening` (fraction of full
/// area, >= 0) and pressure drop `dp` across it, m^3/s, signed like dp:
/// `q = Cq(lambda) * opening * Amax * sqrt(2|dp|/rho) * sign(dp)`.
/// Linear in dp near 0 (the tanh law), so it has no infinite slope.
pub fn edge_flow(p: &PlantParams, sizing: &ValveSizing, opening: f64, dp: f64) -> f64 {
    let speed = (2.0 * dp.abs() / p.density).sqrt();
    let cq = flow_coefficient(p, sizing.hydraulic_diameter, speed);
    (cq * opening * sizing.max_area * speed).copysign(dp)
}

/// Flows into chambers A and B (negative when leaving) for spool position
/// `xs`: for xs >= 0 the edges P->A and B->T open, for xs < 0 P->B and A->T.
pub fn chamber_flows(
    p: &PlantParams,
    sizing: &ValveSizing,
    xs: f64,
    pa: f64,
    pb: f64,
) -> (f64, f64) {
    let (ps, pt) = (p.supply_pressure, p.tank_pressure);
    if xs >= 0.0 {
        (
            edge_flow(p, sizing, xs, ps - pa),
            -edge_flow(p, sizing, xs, pb - pt),
        )
    } else {
        let opening = -xs;
        (
            -edge_flow(p, sizing, opening, pa - pt),
            edge_flow(p, sizing, opening, ps - pb),
        )
    }
}

/// Spool acceleration: `xs'' = wv^2 (i/i_rated - xs) - 2 zeta wv xs'`.
pub fn spool_acceleration(p: &PlantParams, current_ma: f64, xs: f64, vs: f64) -> f64 {
    let wv = 2.0 * std::f64::consts::PI * p.valve_natural_frequency;
    wv * wv * (current_ma / p.rated_current - xs) - 2.0 * p.valve_damping * wv * vs
}

/// The spool end stop |xs| <= 1: clamp and zero an outward velocity.
pub fn limit_spool(xs: &mut f64, vs: &mut f64) {
    if *xs > 1.0 {
        *xs = 1.0;
        *vs = vs.min(0.0);
    } else if *xs < -1.0 {
        *xs = -1.0;
        *vs = vs.max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sized() -> (PlantParams, ValveSizing) {
        let p = PlantParams::default();
        let s = ValveSizing::from_rating(&p).unwrap();
        (p, s)
    }

    #[test]
    fn rating_gives_75_l_per_min_at_100_bar() {
        let (p, s) = sized();
        let q = edge_flow(&p, &s, 1.0, 100e5);
        assert!((q * 60_000.0 - 75.0).abs() < 1e-9, "{}", q * 60_000.0);
        assert!((s.max_area - 1.164e-5).abs() < 1e-8, "{}", s.max_area);
        assert!((s.hydraulic_diameter - 3.85e-3).abs() < 1e-5);
    }

    #[test]
    fn flow_is_odd_and_linear_near_zero() {
        let (p, s) = sized();
        let q1 = edge_flow(&p, &s, 0.5, 1.0);
        let q2 = edge_flow(&p, &s, 0.5, 2.0);
        assert_eq!(edge_flow(&p, &s, 0.5, -1.0), -q1);
        // tanh(z) = z (1 - z^2/3 + ...): linear to 1e-4 at 1-2 Pa.
        assert!((q2 / q1 - 2.0).abs() < 1e-4, "{}", q2 / q1);
        assert_eq!(edge_flow(&p, &s, 0.5, 0.0), 0.0);
    }

    #[test]
    fn positive_spool_fills_a_and_drains_b() {
        let (p, s) = sized();
        let (qa, qb) = chamber_flows(&p, &s, 0.3, 50e5, 50e5);
        assert!(qa > 0.0 && qb < 0.0);
        assert!((qa + qb).abs() < 1e-18, "symmetric at mid pressure");
        let (qa, qb) = chamber_flows(&p, &s, -0.3, 50e5, 50e5);
        assert!(qa < 0.0 && qb > 0.0);
    }

    #[test]
    fn spool_settles_on_current_over_rated() {
        let p = PlantParams::default();
        assert_eq!(spool_acceleration(&p, 0.4, 0.4, 0.0), 0.0);
        assert!(spool_acceleration(&p, 0.5, 0.4, 0.0) > 0.0);
    }

    #[test]
    fn spool_stop_clamps_outward_velocity_only() {
        let (mut xs, mut vs) = (1.2, 3.0);
        limit_spool(&mut xs, &mut vs);
        assert_eq!((xs, vs), (1.0, 0.0));
        let (mut xs, mut vs) = (-1.1, -2.0);
        limit_spool(&mut xs, &mut vs);
        assert_eq!((xs, vs), (-1.0, 0.0));
        let (mut xs, mut vs) = (1.1, -2.0);
        limit_spool(&mut xs, &mut vs);
        assert_eq!((xs, vs), (1.0, -2.0));
    }
}
