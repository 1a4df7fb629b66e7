//! The plant's parameters: one flat, typed structure in SI units (currents in
//! mA), with the paper's values as defaults (spec `plant.md`, Tables 1-7).

use serde::{Deserialize, Serialize};

use crate::error::{PlantError, Result};

/// Every physical and control parameter of the servo axis.
///
/// Units are SI unless a field says otherwise. The defaults are the paper's
/// values (Tables 1-7) and the spec's choices where the paper is silent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantParams {
    // --- supply and fluid (Table 1; spec "Servo valve") ---
    /// Supply pressure ps, Pa (spec: 100 bar).
    pub supply_pressure: f64,
    /// Tank pressure pt, Pa.
    pub tank_pressure: f64,
    /// Fluid density rho, kg/m^3 (Table 1: 850).
    pub density: f64,
    /// Kinematic viscosity nu, m^2/s (Table 1: 60 cSt).
    pub kinematic_viscosity: f64,
    /// Effective bulk modulus beta, Pa (spec: 17 000 bar).
    pub bulk_modulus: f64,

    // --- servo valve (Table 1) ---
    /// Flow of one metering edge at full opening and the rated pressure drop, m^3/s (75 L/min).
    pub rated_flow: f64,
    /// Pressure drop at which `rated_flow` is specified, Pa (100 bar).
    pub rated_pressure_drop: f64,
    /// Maximum flow coefficient Cq_max of the laminar-turbulent law (0.7).
    pub flow_coefficient_max: f64,
    /// Critical flow number lambda_crit (laminar -> turbulent), dimensionless (1000).
    pub critical_flow_number: f64,
    /// Spool natural frequency, Hz (500).
    pub valve_natural_frequency: f64,
    /// Spool damping ratio zeta (0.8).
    pub valve_damping: f64,
    /// Rated current: the current that opens the spool fully, mA (1).
    pub rated_current: f64,

    // --- cylinder (Tables 2 and 3) ---
    /// Piston diameter, m (90 mm).
    pub piston_diameter: f64,
    /// Rod diameter, m (30 mm, on both sides: double-rod cylinder).
    pub rod_diameter: f64,
    /// Chamber length at zero displacement L0, m (150 mm).
    pub chamber_length: f64,
    /// Dead volume per chamber (hoses), m^3 (5e-5).
    pub dead_volume: f64,
    /// External piston diameter of the leakage gap D, m (90 mm).
    pub leakage_diameter: f64,
    /// Length of contact of the leakage gap Lc, m (30 mm).
    pub contact_length: f64,
    /// Clearance ON DIAMETER, m (1e-5 mm normal; the gap height is half of it).
    pub clearance: f64,

    // --- load (Table 4) ---
    /// Moving mass m, kg (10).
    pub mass: f64,
    /// Viscous friction coefficient b, N/(m/s) (5000).
    pub viscous_friction: f64,
    /// Coulomb friction force, N (1000).
    pub coulomb_friction: f64,
    /// Stiction (break-away) force, N (1000).
    pub stiction: f64,
    /// Karnopp stick velocity band v_stick, m/s (1e-4).
    pub stick_velocity: f64,
    /// Time constant that brings a stuck piston to rest, s (1 ms).
    pub stick_time_constant: f64,
    /// End stops at +-stroke_limit, m (0.15).
    pub stroke_limit: f64,

    // --- controller and sensors (Tables 5-7) ---
    /// Position amplifier gain Ka, mA/m (50 normal, 30 faulty).
    pub amplifier_gain: f64,
    /// Force feedback gain Kf, mA/N (0: the paper gives no value).
    pub force_feedback_gain: f64,
    /// Displacement sensor gain Ks, 1 (Table 5; 0.75 faulty).
    pub sensor_gain: f64,
    /// Displacement sensor offset, m (y = Ks*x + offset).
    pub sensor_offset: f64,
    /// Force sensor gain Kfs, 1 (Table 6).
    pub force_sensor_gain: f64,
}

/// How far (a factor either way) a parameter may be from the paper's
/// before a diverging run names it.
pub const FAR_FROM_DEFAULT: f64 = 1e3;

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            supply_pressure: 100e5,
            tank_pressure: 0.0,
            density: 850.0,
            kinematic_viscosity: 60e-6,
            bulk_modulus: 17_000e5,
            rated_flow: 75.0 / 60_000.0,
            rated_pressure_drop: 100e5,
            flow_coefficient_max: 0.7,
            critical_flow_number: 1000.0,
            valve_natural_frequency: 500.0,
            valve_damping: 0.8,
            rated_current: 1.0,
            piston_diameter: 0.09,
            rod_diameter: 0.03,
            chamber_length: 0.15,
            dead_volume: 5e-5,
            leakage_diameter: 0.09,
            contact_length: 0.03,
            clearance: 1e-8,
            mass: 10.0,
            viscous_friction: 5000.0,
            coulomb_friction: 1000.0,
            stiction: 1000.0,
            stick_velocity: 1e-4,
            stick_time_constant: 1e-3,
            stroke_limit: 0.15,
            amplifier_gain: 50.0,
            force_feedback_gain: 0.0,
            sensor_gain: 1.0,
            sensor_offset: 0.0,
            force_sensor_gain: 1.0,
        }
    }
}

/// What a parameter must satisfy besides being finite.
#[derive(Clone, Copy)]
enum Bound {
    Any,
    NonNegative,
    Positive,
}

impl PlantParams {
    /// Every field with its name and bound, in declaration order.
    fn fields(&self) -> [(&'static str, f64, Bound); 31] {
        use Bound::*;
        [
            ("supply_pressure", self.supply_pressure, Positive),
            ("tank_pressure", self.tank_pressure, NonNegative),
            ("density", self.density, Positive),
            ("kinematic_viscosity", self.kinematic_viscosity, Positive),
            ("bulk_modulus", self.bulk_modulus, Positive),
            ("rated_flow", self.rated_flow, Positive),
            ("rated_pressure_drop", self.rated_pressure_drop, Positive),
            ("flow_coefficient_max", self.flow_coefficient_max, Positive),
            ("critical_flow_number", self.critical_flow_number, Positive),
            (
                "valve_natural_frequency",
                self.valve_natural_frequency,
                Positive,
            ),
            ("valve_damping", self.valve_damping, NonNegative),
            ("rated_current", self.rated_current, Positive),
            ("piston_diameter", self.piston_diameter, Positive),
            ("rod_diameter", self.rod_diameter, NonNegative),
            ("chamber_length", self.chamber_length, Positive),
            ("dead_volume", self.dead_volume, Positive),
            ("leakage_diameter", self.leakage_diameter, Positive),
            ("contact_length", self.contact_length, Positive),
            ("clearance", self.clearance, NonNegative),
            ("mass", self.mass, Positive),
            ("viscous_friction", self.viscous_friction, NonNegative),
            ("coulomb_friction", self.coulomb_friction, NonNegative),
            ("stiction", self.stiction, NonNegative),
            ("stick_velocity", self.stick_velocity, Positive),
            ("stick_time_constant", self.stick_time_constant, Positive),
            ("stroke_limit", self.stroke_limit, Positive),
            ("amplifier_gain", self.amplifier_gain, Any),
            ("force_feedback_gain", self.force_feedback_gain, Any),
            ("sensor_gain", self.sensor_gain, Any),
            ("sensor_offset", self.sensor_offset, Any),
            ("force_sensor_gain", self.force_sensor_gain, Any),
        ]
    }

    /// The parameters more than [`FAR_FROM_DEFAULT`] times larger or
    /// smaller than the paper's (a hint when a run diverges), as
    /// "name = value (ratio x the paper's)" joined, or `None`.
    pub fn far_from_default(&self) -> Option<String> {
        let paper = Self::default();
        let far: Vec<String> = self
            .fields()
            .iter()
            .zip(paper.fields())
            .filter_map(|((name, value, _), (_, usual, _))| {
                let ratio = value / usual;
                (usual != 0.0
                    && ratio.is_finite()
                    && !(1.0 / FAR_FROM_DEFAULT..=FAR_FROM_DEFAULT).contains(&ratio.abs()))
                .then(|| format!("{name} = {value:e} ({ratio:.1e} times the paper's)"))
            })
            .collect();
        (!far.is_empty()).then(|| far.join(", "))
    }

    /// Checks every field: finite, in range, and the geometry consistent.
    pub fn validate(&self) -> Result<()> {
        for (name, value, bound) in self.fields() {
            if !value.is_finite() {
                return Err(PlantError::invalid(name, value, "must be finite"));
            }
            match bound {
                Bound::Positive if value <= 0.0 => {
                    return Err(PlantError::invalid(name, value, "must be positive"));
                }
                Bound::NonNegative if value < 0.0 => {
                    return Err(PlantError::invalid(name, value, "must not be negative"));
                }
                _ => {}
            }
        }
        if self.rod_diameter >= self.piston_diameter {
            return Err(PlantError::invalid(
                "rod_diameter",
                self.rod_diameter,
                "must be smaller than piston_diameter",
            ));
        }
        if self.stroke_limit > self.chamber_length {
            return Err(PlantError::invalid(
                "stroke_limit",
                self.stroke_limit,
                "must not exceed chamber_length (a chamber would have negative length)",
            ));
        }
        if self.tank_pressure >= self.supply_pressure {
            return Err(PlantError::invalid(
                "tank_pressure",
                self.tank_pressure,
                "must be below supply_pressure",
            ));
        }
        Ok(())
    }
}

/// A change of parameters injected at a given time: the fault model of the
/// paper's section 4.1. Fields left `None` keep their value.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParameterChange {
    /// Amplifier gain Ka, mA/m (Table 7).
    pub amplifier_gain: Option<f64>,
    /// Force feedback gain Kf, mA/N.
    pub force_feedback_gain: Option<f64>,
    /// Sensor gain Ks (Table 8).
    pub sensor_gain: Option<f64>,
    /// Sensor offset, m.
    pub sensor_offset: Option<f64>,
    /// Leakage clearance on diameter, m (Tables 9-11).
    pub clearance: Option<f64>,
    /// Supply pressure, Pa.
    pub supply_pressure: Option<f64>,
    /// Valve rated flow, m^3/s (the valve is re-sized).
    pub rated_flow: Option<f64>,
    /// Viscous friction coefficient, N/(m/s).
    pub viscous_friction: Option<f64>,
    /// Coulomb friction force, N.
    pub coulomb_friction: Option<f64>,
    /// Stiction force, N.
    pub stiction: Option<f64>,
    /// Bulk modulus, Pa.
    pub bulk_modulus: Option<f64>,
}

impl ParameterChange {
    /// Applies the change to `params` (validation is the caller's).
    pub fn apply_to(&self, params: &mut PlantParams) {
        let set = |field: &mut f64, value: Option<f64>| {
            if let Some(v) = value {
                *field = v;
            }
        };
        set(&mut params.amplifier_gain, self.amplifier_gain);
        set(&mut params.force_feedback_gain, self.force_feedback_gain);
        set(&mut params.sensor_gain, self.sensor_gain);
        set(&mut params.sensor_offset, self.sensor_offset);
        set(&mut params.clearance, self.clearance);
        set(&mut params.supply_pressure, self.supply_pressure);
        set(&mut params.rated_flow, self.rated_flow);
        set(&mut params.viscous_friction, self.viscous_friction);
        set(&mut params.coulomb_friction, self.coulomb_friction);
        set(&mut params.stiction, self.stiction);
        set(&mut params.bulk_modulus, self.bulk_modulus);
    }

    /// True if the change sets nothing.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PlantParams::default().validate().unwrap();
    }

    #[test]
    fn non_positive_mass_is_named() {
        let p = PlantParams {
            mass: 0.0,
            ..Default::default()
        };
        let err = p.validate().unwrap_err().to_string();
        assert!(err.contains("mass") && err.contains("positive"), "{err}");
    }

    #[test]
    fn nan_is_rejected() {
        let p = PlantParams {
            bulk_modulus: f64::NAN,
            ..Default::default()
        };
        assert!(
            p.validate()
                .unwrap_err()
                .to_string()
                .contains("bulk_modulus")
        );
    }

    #[test]
    fn rod_wider_than_piston_is_rejected() {
        let p = PlantParams {
            rod_diameter: 0.1,
            ..Default::default()
        };
        assert!(p.validate().is_err());
    }

    #[test]
    fn change_sets_only_its_fields() {
        let mut p = PlantParams::default();
        ParameterChange {
            clearance: Some(1e-3),
            ..Default::default()
        }
        .apply_to(&mut p);
        assert_eq!(p.clearance, 1e-3);
        assert_eq!(p.amplifier_gain, 50.0);
    }

    #[test]
    fn unknown_field_is_rejected_by_serde() {
        let r: Result<PlantParams, _> = serde_json::from_str(r#"{"mas": 3.0}"#);
        assert!(r.unwrap_err().to_string().contains("mas"));
    }
}
