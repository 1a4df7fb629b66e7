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

/// The valve's constants, computed once per parameter set (the integrator
/// evaluates the valve four times a step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valve {
    /// The metering edges.
    pub sizing: ValveSizing,
    /// Supply and tank pressure, Pa.
    supply: f64,
    tank: f64,
    /// 2 / rho: speed = sqrt(|dp| 2 / rho).
    two_over_density: f64,
    /// 2 Dh / (nu lambda_crit): the tanh's argument per unit speed.
    flow_number_factor: f64,
    /// Cq_max Amax.
    full_area_coefficient: f64,
    /// wv^2 and 2 zeta wv of the spool, 1 / i_rated.
    omega_squared: f64,
    damping: f64,
    per_milliamp: f64,
}

impl Valve {
    /// The constants of `p`'s valve.
    pub fn new(p: &PlantParams) -> Result<Self> {
        let sizing = ValveSizing::from_rating(p)?;
        let wv = 2.0 * std::f64::consts::PI * p.valve_natural_frequency;
        Ok(Self {
            sizing,
            supply: p.supply_pressure,
            tank: p.tank_pressure,
            two_over_density: 2.0 / p.density,
            flow_number_factor: 2.0 * sizing.hydraulic_diameter
                / (p.kinematic_viscosity * p.critical_flow_number),
            full_area_coefficient: p.flow_coefficient_max * sizing.max_area,
            omega_squared: wv * wv,
            damping: 2.0 * p.valve_damping * wv,
            per_milliamp: 1.0 / p.rated_current,
        })
    }

    /// Flow through one metering edge with opening `opening` (fraction of
    /// full area, >= 0) and pressure drop `dp` across it, m^3/s, signed like
    /// dp: `q = Cq(lambda) opening Amax sqrt(2|dp|/rho) sign(dp)` with
    /// `Cq = Cq_max tanh(2 lambda / lambda_crit)`, `lambda = Dh speed / nu`.
    /// Linear in dp near 0 (the tanh law), so it has no infinite slope.
    #[inline]
    pub fn edge_flow(&self, opening: f64, dp: f64) -> f64 {
        let speed = (dp.abs() * self.two_over_density).sqrt();
        let cq = hsa_math::tanh(self.flow_number_factor * speed);
        // cq last: the tanh is the long chain, the rest waits beside it
        (cq * (self.full_area_coefficient * opening * speed)).copysign(dp)
    }

    /// Flows into chambers A and B (negative when leaving) for spool
    /// position `xs`: for xs >= 0 the edges P->A and B->T open, for xs < 0
    /// P->B and A->T. Without a branch on the edges: the flow into a chamber
    /// is signed like (the pressure beyond its open edge) - (its pressure),
    /// so only the two far-side pressures swap with the sign of xs.
    #[inline]
    pub fn chamber_flows(&self, xs: f64, pa: f64, pb: f64) -> (f64, f64) {
        let (far_a, far_b) = if xs >= 0.0 {
            (self.supply, self.tank)
        } else {
            (self.tank, self.supply)
        };
        self.edge_flows(xs.abs(), far_a - pa, far_b - pb)
    }

    /// [`Self::edge_flow`] of two edges with the same opening, their tanh
    /// side by side and from the squared speeds
    /// ([`hsa_math::tanh_of_scaled_roots`]).
    #[inline]
    fn edge_flows(&self, opening: f64, dp1: f64, dp2: f64) -> (f64, f64) {
        let squared1 = dp1.abs() * self.two_over_density;
        let squared2 = dp2.abs() * self.two_over_density;
        let (speed1, speed2) = (squared1.sqrt(), squared2.sqrt());
        let (cq1, cq2) = hsa_math::tanh_of_scaled_roots(
            self.flow_number_factor,
            (squared1, speed1),
            (squared2, speed2),
        );
        let open = self.full_area_coefficient * opening;
        (
            (cq1 * (open * speed1)).copysign(dp1),
            (cq2 * (open * speed2)).copysign(dp2),
        )
    }

    /// Spool acceleration: `xs'' = wv^2 (i/i_rated - xs) - 2 zeta wv xs'`.
    #[inline]
    pub fn spool_acceleration(&self, current_ma: f64, xs: f64, vs: f64) -> f64 {
        self.omega_squared * (current_ma * self.per_milliamp - xs) - self.damping * vs
    }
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
    p.flow_coefficient_max * hsa_math::tanh(2.0 * flow_number / p.critical_flow_number)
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

    fn sized() -> (Valve, ValveSizing) {
        let v = Valve::new(&PlantParams::default()).unwrap();
        (v, v.sizing)
    }

    #[test]
    fn rating_gives_75_l_per_min_at_100_bar() {
        let (v, s) = sized();
        let q = v.edge_flow(1.0, 100e5);
        assert!((q * 60_000.0 - 75.0).abs() < 1e-9, "{}", q * 60_000.0);
        assert!((s.max_area - 1.164e-5).abs() < 1e-8, "{}", s.max_area);
        assert!((s.hydraulic_diameter - 3.85e-3).abs() < 1e-5);
    }

    #[test]
    fn flow_is_odd_and_linear_near_zero() {
        let (v, _) = sized();
        let q1 = v.edge_flow(0.5, 1.0);
        let q2 = v.edge_flow(0.5, 2.0);
        assert_eq!(v.edge_flow(0.5, -1.0), -q1);
        // tanh(z) = z (1 - z^2/3 + ...): linear to 1e-4 at 1-2 Pa.
        assert!((q2 / q1 - 2.0).abs() < 1e-4, "{}", q2 / q1);
        assert_eq!(v.edge_flow(0.5, 0.0), 0.0);
    }

    #[test]
    fn positive_spool_fills_a_and_drains_b() {
        let (v, _) = sized();
        let (qa, qb) = v.chamber_flows(0.3, 50e5, 50e5);
        assert!(qa > 0.0 && qb < 0.0);
        assert!((qa + qb).abs() < 1e-18, "symmetric at mid pressure");
        let (qa, qb) = v.chamber_flows(-0.3, 50e5, 50e5);
        assert!(qa < 0.0 && qb > 0.0);
    }

    #[test]
    fn chamber_flows_are_the_open_edges_flows() {
        // Into A through P->A and out of B through B->T for xs >= 0; into B
        // through P->B and out of A through A->T for xs < 0: the same bits
        // as edge_flow of each open edge with its drop, signed into the
        // chamber.
        let (v, _) = sized();
        let (ps, pt) = (v.supply, v.tank);
        for xs in [-1.0, -0.37, -1e-9, 0.0, 2e-7, 0.5, 1.0] {
            for pa in [0.0, 1.0, 3e5, 49e5, 50e5, 99.9e5, 100e5, 120e5] {
                for pb in [0.0, 7.0, 25e5, 50e5, 80e5, 100e5, 130e5] {
                    let want = if xs >= 0.0 {
                        (v.edge_flow(xs, ps - pa), -v.edge_flow(xs, pb - pt))
                    } else {
                        (-v.edge_flow(-xs, pa - pt), v.edge_flow(-xs, ps - pb))
                    };
                    let got = v.chamber_flows(xs, pa, pb);
                    // == also holds for the +-0 flows of an edge at no drop
                    assert!(got.0 == want.0 && got.1 == want.1, "{xs} {pa} {pb}");
                    assert_eq!(
                        (got.0.abs().to_bits(), got.1.abs().to_bits()),
                        (want.0.abs().to_bits(), want.1.abs().to_bits())
                    );
                }
            }
        }
    }

    #[test]
    fn spool_settles_on_current_over_rated() {
        let (v, _) = sized();
        assert_eq!(v.spool_acceleration(0.4, 0.4, 0.0), 0.0);
        assert!(v.spool_acceleration(0.5, 0.4, 0.0) > 0.0);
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
