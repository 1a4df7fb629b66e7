//! The moving mass with viscous friction, Karnopp stick-slip friction and
//! end stops (spec "Load", the paper's Table 4).

use crate::params::PlantParams;

/// Karnopp friction mode, decided once at the start of each integration step
/// and held through its four stages (switching inside a step would destroy
/// the order of the method).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FrictionMode {
    /// |v| < v_stick and the driving force is within stiction: v' = -v/tau.
    Stuck,
    /// Sliding against Coulomb friction in the given direction (+1 or -1).
    Slipping { direction: f64 },
}

/// Hydraulic force minus viscous friction, `Fh = (pA - pB) A - b v`, N.
pub fn driving_force(p: &PlantParams, area: f64, v: f64, pa: f64, pb: f64) -> f64 {
    (pa - pb) * area - p.viscous_friction * v
}

impl FrictionMode {
    /// Karnopp's rule at velocity `v` and driving force `fh`.
    pub fn decide(p: &PlantParams, v: f64, fh: f64) -> Self {
        if v.abs() < p.stick_velocity {
            if fh.abs() <= p.stiction {
                Self::Stuck
            } else {
                Self::Slipping {
                    direction: fh.signum(),
                }
            }
        } else {
            Self::Slipping {
                direction: v.signum(),
            }
        }
    }

    /// Piston acceleration in this mode, m/s^2.
    pub fn acceleration(self, p: &PlantParams, v: f64, fh: f64) -> f64 {
        match self {
            Self::Stuck => -v / p.stick_time_constant,
            Self::Slipping { direction } => (fh - p.coulomb_friction * direction) / p.mass,
        }
    }
}

/// The end stops at +-stroke_limit: clamp x and zero an outward velocity.
pub fn limit_stroke(p: &PlantParams, x: &mut f64, v: &mut f64) {
    if *x > p.stroke_limit {
        *x = p.stroke_limit;
        *v = v.min(0.0);
    } else if *x < -p.stroke_limit {
        *x = -p.stroke_limit;
        *v = v.max(0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rest_below_stiction_sticks() {
        let p = PlantParams::default();
        assert_eq!(FrictionMode::decide(&p, 0.0, 999.0), FrictionMode::Stuck);
        assert_eq!(FrictionMode::decide(&p, 5e-5, -1000.0), FrictionMode::Stuck);
    }

    #[test]
    fn breaks_away_in_the_force_direction() {
        let p = PlantParams::default();
        assert_eq!(
            FrictionMode::decide(&p, 0.0, -1500.0),
            FrictionMode::Slipping { direction: -1.0 }
        );
    }

    #[test]
    fn sliding_follows_velocity_not_force() {
        let p = PlantParams::default();
        let mode = FrictionMode::decide(&p, 0.01, -5000.0);
        assert_eq!(mode, FrictionMode::Slipping { direction: 1.0 });
        assert_eq!(
            mode.acceleration(&p, 0.01, 2000.0),
            (2000.0 - 1000.0) / 10.0
        );
    }

    #[test]
    fn stuck_decays_velocity() {
        let p = PlantParams::default();
        assert_eq!(
            FrictionMode::Stuck.acceleration(&p, 5e-5, 1e9),
            -5e-5 / 1e-3
        );
    }

    #[test]
    fn end_stop_holds() {
        let p = PlantParams::default();
        let (mut x, mut v) = (0.2, 0.5);
        limit_stroke(&p, &mut x, &mut v);
        assert_eq!((x, v), (0.15, 0.0));
        let (mut x, mut v) = (-0.16, 0.5);
        limit_stroke(&p, &mut x, &mut v);
        assert_eq!((x, v), (-0.15, 0.5));
    }
}
