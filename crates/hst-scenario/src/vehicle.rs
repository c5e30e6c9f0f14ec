//! The vehicle's parameters in data-sheet units (the keys of
//! `reference-parameters.md`), their per-key scale factors for the simulated
//! truth, and the one conversion to the core's SI [`DriveParams`].

use hst_core::params::{DataSheet, DriveParams};
use hst_core::two_line::TwoLineParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// The reference vehicle's data sheet: the defaults of the keys it has.
const SHEET: DataSheet = DataSheet::REFERENCE;

/// How a parameter value is checked.
#[derive(Clone, Copy, Debug)]
enum Rule {
    /// finite and > 0
    Positive,
    /// finite and ≥ 0
    NonNegative,
    /// in the open interval (0, 1)
    UnitOpen,
    /// finite (a gauge pressure, checked further by `check`)
    NonNegativeOrGauge,
}

impl Rule {
    fn check(self, v: f64) -> Result<(), &'static str> {
        let ok = match self {
            Rule::Positive => v.is_finite() && v > 0.0,
            Rule::NonNegative => v.is_finite() && v >= 0.0,
            Rule::UnitOpen => v > 0.0 && v < 1.0,
            Rule::NonNegativeOrGauge => v.is_finite(),
        };
        if ok {
            Ok(())
        } else {
            Err(match self {
                Rule::Positive => "must be a finite number greater than 0",
                Rule::NonNegative => "must be a finite number of at least 0",
                Rule::UnitOpen => "must lie strictly between 0 and 1",
                Rule::NonNegativeOrGauge => "must be finite",
            })
        }
    }
}

macro_rules! vehicle_params {
    ($( $(#[doc = $doc:literal])* $key:ident : $default:expr, $rule:ident; )*) => {
        /// The drive train's parameters, in the units of data sheets. Defaults:
        /// the reference vehicle (`reference-parameters.md`).
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct VehicleParams {
            /// Which model simulates the truth: `control-oriented` (eq. 16, the
            /// controller's model) or `two-line` (`hst_core::two_line`).
            pub model: PlantModel,
            $( $(#[doc = $doc])* pub $key: f64, )*
            /// V_A of the two-line model, L (absent: `line_volume_l`).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub line_volume_a_l: Option<f64>,
            /// V_B of the two-line model, L (absent: `line_volume_l`).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub line_volume_b_l: Option<f64>,
            /// β_A of the two-line model, bar (absent: `bulk_modulus_bar`).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub bulk_modulus_a_bar: Option<f64>,
            /// β_B of the two-line model, bar (absent: `bulk_modulus_bar`).
            #[serde(skip_serializing_if = "Option::is_none")]
            pub bulk_modulus_b_bar: Option<f64>,
        }

        impl Default for VehicleParams {
            fn default() -> Self {
                Self {
                    model: PlantModel::ControlOriented,
                    $( $key: $default, )*
                    line_volume_a_l: None,
                    line_volume_b_l: None,
                    bulk_modulus_a_bar: None,
                    bulk_modulus_b_bar: None,
                }
            }
        }

        /// Factors by which the simulated truth deviates from the nominal
        /// parameters, one per key of [`VehicleParams`]; 1 = no deviation.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct VehicleScale {
            $( $(#[doc = $doc])* pub $key: f64, )*
        }

        impl Default for VehicleScale {
            fn default() -> Self {
                Self { $( $key: 1.0, )* }
            }
        }

        impl VehicleParams {
            /// These parameters, each multiplied by its factor in `s`.
            /// The per-line volumes and moduli scale with their shared key.
            pub fn scaled(&self, s: &VehicleScale) -> Self {
                Self {
                    model: self.model,
                    $( $key: self.$key * s.$key, )*
                    line_volume_a_l: self.line_volume_a_l.map(|v| v * s.line_volume_l),
                    line_volume_b_l: self.line_volume_b_l.map(|v| v * s.line_volume_l),
                    bulk_modulus_a_bar: self.bulk_modulus_a_bar.map(|v| v * s.bulk_modulus_bar),
                    bulk_modulus_b_bar: self.bulk_modulus_b_bar.map(|v| v * s.bulk_modulus_bar),
                }
            }

            /// Checks every value; on failure returns the key and the reason.
            pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
                $( Rule::$rule.check(self.$key).map_err(|why| (stringify!($key), self.$key, why))?; )*
                for (key, v) in [
                    ("line_volume_a_l", self.line_volume_a_l),
                    ("line_volume_b_l", self.line_volume_b_l),
                    ("bulk_modulus_a_bar", self.bulk_modulus_a_bar),
                    ("bulk_modulus_b_bar", self.bulk_modulus_b_bar),
                ] {
                    if let Some(v) = v {
                        Rule::Positive.check(v).map_err(|why| (key, v, why))?;
                    }
                }
                if self.pump_max_angle_deg >= 80.0 {
                    return Err(("pump_max_angle_deg", self.pump_max_angle_deg, "must be below 80 degrees (tan law)"));
                }
                if self.motor_max_angle_deg > 90.0 {
                    return Err(("motor_max_angle_deg", self.motor_max_angle_deg, "must be at most 90 degrees (sin law)"));
                }
                if self.vapour_pressure_bar >= self.charge_pressure_bar {
                    return Err(("vapour_pressure_bar", self.vapour_pressure_bar, "must be below charge_pressure_bar"));
                }
                if !(self.vapour_pressure_bar.is_finite() && self.vapour_pressure_bar >= -1.0) {
                    return Err(("vapour_pressure_bar", self.vapour_pressure_bar, "is gauge pressure: at least -1 bar"));
                }
                Ok(())
            }
        }

        impl VehicleScale {
            /// Checks every factor (finite, > 0); on failure returns the key.
            pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
                $( Rule::Positive.check(self.$key).map_err(|why| (stringify!($key), self.$key, why))?; )*
                Ok(())
            }
        }
    };
}

vehicle_params! {
    /// V_gP: pump displacement, cm³/rev (Rexroth A4VG 56).
    pump_displacement_cc: SHEET.pump_displacement_cc, Positive;
    /// V_gM: motor displacement, cm³/rev (Rexroth A6VM 80).
    motor_displacement_cc: SHEET.motor_displacement_cc, Positive;
    /// n_P: pump (engine) speed, rpm.
    pump_speed_rpm: 2000.0, Positive;
    /// V_A = V_B: volume of one line, L.
    line_volume_l: SHEET.line_volume_l, Positive;
    /// β: effective bulk modulus of the oil with hoses, bar.
    bulk_modulus_bar: SHEET.bulk_modulus_bar, Positive;
    /// p_c: charge pressure, bar.
    charge_pressure_bar: SHEET.charge_pressure_bar, NonNegative;
    /// p_max: setting of the high-pressure relief valves, bar.
    relief_pressure_bar: 450.0, Positive;
    /// k_IL: internal leakage coefficient, m³/(s·Pa).
    internal_leakage_m3_per_s_pa: SHEET.internal_leakage_m3_per_s_pa, NonNegative;
    /// k_ELA: external leakage coefficient of line A, m³/(s·Pa).
    external_leakage_a_m3_per_s_pa: SHEET.external_leakage_a_m3_per_s_pa, NonNegative;
    /// k_ELB: external leakage coefficient of line B, m³/(s·Pa).
    external_leakage_b_m3_per_s_pa: SHEET.external_leakage_b_m3_per_s_pa, NonNegative;
    /// T_uP: time constant of the pump's swashplate servo, s.
    pump_time_constant_s: SHEET.pump_time_constant_s, Positive;
    /// T_uM: time constant of the motor's bent-axis servo, s.
    motor_time_constant_s: SHEET.motor_time_constant_s, Positive;
    /// ε_M: lower stop of the normalised motor angle.
    motor_min_displacement: SHEET.motor_min_displacement, UnitOpen;
    /// α_P,max: largest swashplate angle, degrees.
    pump_max_angle_deg: 18.0, Positive;
    /// α_M,max: largest bent-axis angle, degrees.
    motor_max_angle_deg: 20.0, Positive;
    /// J_M: motor inertia, kg·m².
    motor_inertia_kg_m2: SHEET.motor_inertia_kg_m2, NonNegative;
    /// J_g: gearbox inertia, kg·m².
    gearbox_inertia_kg_m2: SHEET.gearbox_inertia_kg_m2, NonNegative;
    /// J_a: axle inertia, kg·m².
    axle_inertia_kg_m2: SHEET.axle_inertia_kg_m2, NonNegative;
    /// m_v: vehicle mass, kg.
    vehicle_mass_kg: SHEET.vehicle_mass_kg, Positive;
    /// r_w: wheel radius, m.
    wheel_radius_m: SHEET.wheel_radius_m, Positive;
    /// i_g: gearbox ratio.
    gearbox_ratio: SHEET.gearbox_ratio, Positive;
    /// i_a: axle ratio.
    axle_ratio: SHEET.axle_ratio, Positive;
    /// d_g: viscous damping at the drive shaft, N·m·s/rad.
    shaft_damping_nm_s_per_rad: SHEET.shaft_damping_nm_s_per_rad, NonNegative;
    /// τ_Mf: Coulomb friction of the motor, N·m.
    motor_friction_nm: SHEET.motor_friction_nm, NonNegative;
    /// τ_gf: Coulomb friction of the gearbox at the motor shaft, N·m.
    gearbox_friction_nm: SHEET.gearbox_friction_nm, NonNegative;
    /// ε: smoothing speed of the friction's tanh, rad/s.
    friction_smoothing_rad_s: SHEET.friction_smoothing_rad_s, Positive;
    /// f_r: rolling resistance; load at the wheel τ_L = f_r m_v g r_w.
    rolling_resistance: SHEET.rolling_resistance, NonNegative;
    /// Two-line model: pressure override of the relief valves at their rated flow, bar.
    relief_override_bar: 20.0, Positive;
    /// Two-line model: rated flow of a relief valve, L/min.
    relief_rated_flow_l_min: 120.0, Positive;
    /// Two-line model: largest flow of the charge pump, L/min.
    charge_pump_flow_l_min: 30.0, Positive;
    /// Two-line model: conductance of an open check valve, L/min per bar.
    check_valve_conductance_l_min_per_bar: 6.0, Positive;
    /// Two-line model: conductance of the flushing valve on the low line, L/min per bar (0: none).
    flushing_valve_conductance_l_min_per_bar: 6.0, NonNegative;
    /// Two-line model: vapour-pressure floor, bar (gauge; −0.9 bar is 0.1 bar absolute).
    vapour_pressure_bar: -0.9, NonNegativeOrGauge;
    /// Two-line model: entrained-air volume fraction at 1 bar (0: constant bulk modulus).
    entrained_air_fraction: 0.0, NonNegative;
}

/// The model of the simulated truth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantModel {
    /// The controller's model, eq. 16 (with p_A, p_B split around p_c).
    ControlOriented,
    /// Two line pressures, nonlinear displacements, charge circuit, relief valves.
    TwoLine,
}

impl VehicleParams {
    /// Vehicle speed per motor speed, (km/h)/(rad/s): v = ω_M r / (i_G i_A).
    pub fn km_h_per_motor_rad_s(&self) -> f64 {
        3.6 * self.wheel_radius_m / (self.gearbox_ratio * self.axle_ratio)
    }

    /// ω_P, rad/s.
    pub fn pump_speed_rad_s(&self) -> f64 {
        self.pump_speed_rpm * TAU / 60.0
    }

    /// The relief setting, Pa.
    pub fn relief_pressure_pa(&self) -> f64 {
        self.relief_pressure_bar * 1e5
    }

    /// r_w/(i_g i_a), m/rad: the vehicle's travel per radian of the motor
    /// shaft (x = θ_M r_w/(i_g i_a)), and the lever of a force F at the
    /// wheels at the motor shaft (τ = F r_w/(i_g i_a); the rolling resistance's
    /// τ_L is one). 0.024 m/rad for the reference vehicle.
    pub fn travel_m_per_rad(&self) -> f64 {
        self.wheel_radius_m / (self.gearbox_ratio * self.axle_ratio)
    }

    /// The keys of the data sheet the control-oriented model lumps.
    pub fn data_sheet(&self) -> DataSheet {
        DataSheet {
            pump_displacement_cc: self.pump_displacement_cc,
            motor_displacement_cc: self.motor_displacement_cc,
            line_volume_l: self.line_volume_l,
            bulk_modulus_bar: self.bulk_modulus_bar,
            charge_pressure_bar: self.charge_pressure_bar,
            internal_leakage_m3_per_s_pa: self.internal_leakage_m3_per_s_pa,
            external_leakage_a_m3_per_s_pa: self.external_leakage_a_m3_per_s_pa,
            external_leakage_b_m3_per_s_pa: self.external_leakage_b_m3_per_s_pa,
            pump_time_constant_s: self.pump_time_constant_s,
            motor_time_constant_s: self.motor_time_constant_s,
            motor_min_displacement: self.motor_min_displacement,
            motor_inertia_kg_m2: self.motor_inertia_kg_m2,
            gearbox_inertia_kg_m2: self.gearbox_inertia_kg_m2,
            axle_inertia_kg_m2: self.axle_inertia_kg_m2,
            vehicle_mass_kg: self.vehicle_mass_kg,
            wheel_radius_m: self.wheel_radius_m,
            gearbox_ratio: self.gearbox_ratio,
            axle_ratio: self.axle_ratio,
            shaft_damping_nm_s_per_rad: self.shaft_damping_nm_s_per_rad,
            motor_friction_nm: self.motor_friction_nm,
            gearbox_friction_nm: self.gearbox_friction_nm,
            friction_smoothing_rad_s: self.friction_smoothing_rad_s,
            rolling_resistance: self.rolling_resistance,
        }
    }

    /// The lumped SI parameters of the control-oriented model (eq. 2, 4,
    /// 10, 15: [`DataSheet::to_drive_params`]).
    pub fn to_drive_params(&self) -> DriveParams {
        self.data_sheet().to_drive_params()
    }
}

impl VehicleParams {
    /// The two-line model's parameters (eq. 1–9 and the circuit), SI.
    pub fn to_two_line_params(&self) -> TwoLineParams {
        let l_min = 1e-3 / 60.0;
        TwoLineParams {
            base: self.to_drive_params(),
            volume_a_m3: self.line_volume_a_l.unwrap_or(self.line_volume_l) * 1e-3,
            volume_b_m3: self.line_volume_b_l.unwrap_or(self.line_volume_l) * 1e-3,
            bulk_modulus_a_pa: self.bulk_modulus_a_bar.unwrap_or(self.bulk_modulus_bar) * 1e5,
            bulk_modulus_b_pa: self.bulk_modulus_b_bar.unwrap_or(self.bulk_modulus_bar) * 1e5,
            air_fraction: self.entrained_air_fraction,
            pump_max_angle_rad: self.pump_max_angle_deg.to_radians(),
            motor_max_angle_rad: self.motor_max_angle_deg.to_radians(),
            relief_pa: self.relief_pressure_bar * 1e5,
            relief_override_pa: self.relief_override_bar * 1e5,
            relief_rated_flow_m3_s: self.relief_rated_flow_l_min * l_min,
            charge_flow_m3_s: self.charge_pump_flow_l_min * l_min,
            check_valve_conductance_m3_per_s_pa: self.check_valve_conductance_l_min_per_bar * l_min
                / 1e5,
            flushing_conductance_m3_per_s_pa: self.flushing_valve_conductance_l_min_per_bar * l_min
                / 1e5,
            vapour_pa: self.vapour_pressure_bar * 1e5,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The derived values of reference-parameters.md.
    #[test]
    fn reference_vehicle_has_the_documented_derived_values() {
        let v = VehicleParams::default();
        let p = v.to_drive_params();
        assert_relative_eq!(
            p.pump_displacement_m3_per_rad,
            8.9127e-6,
            max_relative = 1e-4
        );
        assert_relative_eq!(
            p.motor_displacement_m3_per_rad,
            1.2732e-5,
            max_relative = 1e-4
        );
        assert_relative_eq!(p.capacitance_m3_per_pa, 2.0e-12, max_relative = 1e-12);
        assert_relative_eq!(p.inertia_kg_m2, 3.5456, max_relative = 1e-4);
        assert_relative_eq!(p.damping_nm_s_per_rad, 0.8, max_relative = 1e-12);
        assert_relative_eq!(p.load_torque_nm, 42.379, max_relative = 1e-4);
        let flow = p.pump_displacement_m3_per_rad * v.pump_speed_rad_s();
        assert_relative_eq!(flow, 1.8667e-3, max_relative = 1e-4);
        // motor speed at α_P = 1, α_M = 0.8 (no leakage)
        assert_relative_eq!(
            flow / (0.8 * p.motor_displacement_m3_per_rad),
            183.3,
            max_relative = 1e-3
        );
        let vm = 0.8 * p.motor_displacement_m3_per_rad;
        let wn = (2.0 * vm * vm / (p.capacitance_m3_per_pa * p.inertia_kg_m2)).sqrt();
        assert_relative_eq!(wn, 5.41, max_relative = 1e-3);
    }

    #[test]
    fn the_core_reference_vehicle_is_the_default_scenario_vehicle() {
        let p = VehicleParams::default().to_drive_params();
        let r = DriveParams::REFERENCE;
        assert_relative_eq!(
            p.pump_displacement_m3_per_rad,
            r.pump_displacement_m3_per_rad,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            p.motor_displacement_m3_per_rad,
            r.motor_displacement_m3_per_rad,
            max_relative = 1e-15
        );
        assert_relative_eq!(
            p.capacitance_m3_per_pa,
            r.capacitance_m3_per_pa,
            max_relative = 1e-15
        );
        assert_relative_eq!(p.inertia_kg_m2, r.inertia_kg_m2, max_relative = 1e-15);
        assert_relative_eq!(
            p.damping_nm_s_per_rad,
            r.damping_nm_s_per_rad,
            max_relative = 1e-15
        );
        assert_relative_eq!(p.load_torque_nm, r.load_torque_nm, max_relative = 1e-15);
        assert_eq!(
            (
                p.internal_leakage_m3_per_s_pa,
                p.charge_pressure_pa,
                p.motor_min_displacement,
                p.gearbox_ratio
            ),
            (
                r.internal_leakage_m3_per_s_pa,
                r.charge_pressure_pa,
                r.motor_min_displacement,
                r.gearbox_ratio
            )
        );
    }

    #[test]
    fn scale_multiplies_per_key() {
        let v = VehicleParams::default();
        let s = VehicleScale {
            vehicle_mass_kg: 1.1,
            ..VehicleScale::default()
        };
        let t = v.scaled(&s);
        assert_relative_eq!(t.vehicle_mass_kg, 6600.0);
        assert_eq!(t.pump_time_constant_s, v.pump_time_constant_s);
    }

    #[test]
    fn check_names_the_bad_key() {
        let v = VehicleParams {
            vehicle_mass_kg: -1.0,
            ..VehicleParams::default()
        };
        assert_eq!(v.check().unwrap_err().0, "vehicle_mass_kg");
        let e = VehicleParams {
            motor_min_displacement: 1.2,
            ..VehicleParams::default()
        };
        assert_eq!(e.check().unwrap_err().0, "motor_min_displacement");
    }
}
