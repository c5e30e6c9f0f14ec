//! The vehicle's parameters in data-sheet units (the keys of
//! `reference-parameters.md`), their per-key scale factors for the simulated
//! truth, and the one conversion to the core's SI [`DriveParams`].

use hst_core::params::DriveParams;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Standard gravity for the rolling-resistance load, m/s².
pub const GRAVITY_M_S2: f64 = 9.81;

/// How a parameter value is checked.
#[derive(Clone, Copy, Debug)]
enum Rule {
    /// finite and > 0
    Positive,
    /// finite and ≥ 0
    NonNegative,
    /// in the open interval (0, 1)
    UnitOpen,
}

impl Rule {
    fn check(self, v: f64) -> Result<(), &'static str> {
        let ok = match self {
            Rule::Positive => v.is_finite() && v > 0.0,
            Rule::NonNegative => v.is_finite() && v >= 0.0,
            Rule::UnitOpen => v > 0.0 && v < 1.0,
        };
        if ok {
            Ok(())
        } else {
            Err(match self {
                Rule::Positive => "must be a finite number greater than 0",
                Rule::NonNegative => "must be a finite number of at least 0",
                Rule::UnitOpen => "must lie strictly between 0 and 1",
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
            $( $(#[doc = $doc])* pub $key: f64, )*
        }

        impl Default for VehicleParams {
            fn default() -> Self {
                Self { $( $key: $default, )* }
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
            pub fn scaled(&self, s: &VehicleScale) -> Self {
                Self { $( $key: self.$key * s.$key, )* }
            }

            /// Checks every value; on failure returns the key and the reason.
            pub fn check(&self) -> Result<(), (&'static str, f64, &'static str)> {
                $( Rule::$rule.check(self.$key).map_err(|why| (stringify!($key), self.$key, why))?; )*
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
    pump_displacement_cc: 56.0, Positive;
    /// V_gM: motor displacement, cm³/rev (Rexroth A6VM 80).
    motor_displacement_cc: 80.0, Positive;
    /// n_P: pump (engine) speed, rpm.
    pump_speed_rpm: 2000.0, Positive;
    /// V_A = V_B: volume of one line, L.
    line_volume_l: 2.0, Positive;
    /// β: effective bulk modulus of the oil with hoses, bar.
    bulk_modulus_bar: 10000.0, Positive;
    /// p_c: charge pressure, bar.
    charge_pressure_bar: 20.0, NonNegative;
    /// p_max: setting of the high-pressure relief valves, bar.
    relief_pressure_bar: 450.0, Positive;
    /// k_IL: internal leakage coefficient, m³/(s·Pa).
    internal_leakage_m3_per_s_pa: 1.5e-12, NonNegative;
    /// k_ELA: external leakage coefficient of line A, m³/(s·Pa).
    external_leakage_a_m3_per_s_pa: 5e-13, NonNegative;
    /// k_ELB: external leakage coefficient of line B, m³/(s·Pa).
    external_leakage_b_m3_per_s_pa: 5e-13, NonNegative;
    /// T_uP: time constant of the pump's swashplate servo, s.
    pump_time_constant_s: 0.1, Positive;
    /// T_uM: time constant of the motor's bent-axis servo, s.
    motor_time_constant_s: 0.1, Positive;
    /// ε_M: lower stop of the normalised motor angle.
    motor_min_displacement: 0.25, UnitOpen;
    /// α_P,max: largest swashplate angle, degrees.
    pump_max_angle_deg: 18.0, Positive;
    /// α_M,max: largest bent-axis angle, degrees.
    motor_max_angle_deg: 20.0, Positive;
    /// J_M: motor inertia, kg·m².
    motor_inertia_kg_m2: 0.008, NonNegative;
    /// J_g: gearbox inertia, kg·m².
    gearbox_inertia_kg_m2: 0.5, NonNegative;
    /// J_a: axle inertia, kg·m².
    axle_inertia_kg_m2: 1.0, NonNegative;
    /// m_v: vehicle mass, kg.
    vehicle_mass_kg: 6000.0, Positive;
    /// r_w: wheel radius, m.
    wheel_radius_m: 0.6, Positive;
    /// i_g: gearbox ratio.
    gearbox_ratio: 2.5, Positive;
    /// i_a: axle ratio.
    axle_ratio: 10.0, Positive;
    /// d_g: viscous damping at the drive shaft, N·m·s/rad.
    shaft_damping_nm_s_per_rad: 5.0, NonNegative;
    /// τ_Mf: Coulomb friction of the motor, N·m.
    motor_friction_nm: 10.0, NonNegative;
    /// τ_gf: Coulomb friction of the gearbox at the motor shaft, N·m.
    gearbox_friction_nm: 5.0, NonNegative;
    /// ε: smoothing speed of the friction's tanh, rad/s.
    friction_smoothing_rad_s: 0.1, Positive;
    /// f_r: rolling resistance; load at the wheel τ_L = f_r m_v g r_w.
    rolling_resistance: 0.03, NonNegative;
}

impl VehicleParams {
    /// ω_P, rad/s.
    pub fn pump_speed_rad_s(&self) -> f64 {
        self.pump_speed_rpm * TAU / 60.0
    }

    /// The relief setting, Pa.
    pub fn relief_pressure_pa(&self) -> f64 {
        self.relief_pressure_bar * 1e5
    }

    /// The lumped SI parameters of the control-oriented model (eq. 2, 4, 10, 15).
    pub fn to_drive_params(&self) -> DriveParams {
        let ig = self.gearbox_ratio;
        let ia = self.axle_ratio;
        let r = self.wheel_radius_m;
        DriveParams {
            pump_displacement_m3_per_rad: self.pump_displacement_cc * 1e-6 / TAU,
            motor_displacement_m3_per_rad: self.motor_displacement_cc * 1e-6 / TAU,
            capacitance_m3_per_pa: self.line_volume_l * 1e-3 / (self.bulk_modulus_bar * 1e5),
            internal_leakage_m3_per_s_pa: self.internal_leakage_m3_per_s_pa,
            external_leakage_a_m3_per_s_pa: self.external_leakage_a_m3_per_s_pa,
            external_leakage_b_m3_per_s_pa: self.external_leakage_b_m3_per_s_pa,
            charge_pressure_pa: self.charge_pressure_bar * 1e5,
            pump_time_constant_s: self.pump_time_constant_s,
            motor_time_constant_s: self.motor_time_constant_s,
            motor_min_displacement: self.motor_min_displacement,
            inertia_kg_m2: self.motor_inertia_kg_m2
                + self.gearbox_inertia_kg_m2 / (ig * ig)
                + (self.axle_inertia_kg_m2 + self.vehicle_mass_kg * r * r) / (ia * ia * ig * ig),
            damping_nm_s_per_rad: self.shaft_damping_nm_s_per_rad / (ig * ig),
            motor_friction_nm: self.motor_friction_nm,
            gearbox_friction_nm: self.gearbox_friction_nm,
            gearbox_ratio: ig,
            friction_smoothing_rad_s: self.friction_smoothing_rad_s,
            load_torque_nm: self.rolling_resistance * self.vehicle_mass_kg * GRAVITY_M_S2 * r
                / (ia * ig),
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
