//! Parameters of the control-oriented model, SI units.
//!
//! One struct serves both roles the paper separates: the controller's nominal
//! model and the simulated truth. They are two *values* of this type; a
//! scenario states how the truth deviates from the nominal one.

/// Parameters of the control-oriented drive-train model (eq. 1–16), SI.
///
/// Lumped quantities are the paper's: Ṽ_P, Ṽ_M (eq. 2, 4), C_H (eq. 10),
/// J_V and d_V (eq. 15).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveParams {
    /// Ṽ_P: pump displacement at normalised angle 1, per radian (eq. 2), m³/rad.
    pub pump_displacement_m3_per_rad: f64,
    /// Ṽ_M: motor displacement at normalised angle 1, per radian (eq. 4), m³/rad.
    pub motor_displacement_m3_per_rad: f64,
    /// C_H = V/β: hydraulic capacitance of one line (eq. 10), m³/Pa.
    pub capacitance_m3_per_pa: f64,
    /// k_IL: internal (cross-port) leakage coefficient (eq. 7), m³/(s·Pa).
    pub internal_leakage_m3_per_s_pa: f64,
    /// k_ELA: external leakage of line A (eq. 8), m³/(s·Pa).
    pub external_leakage_a_m3_per_s_pa: f64,
    /// k_ELB: external leakage of line B (eq. 9), m³/(s·Pa).
    pub external_leakage_b_m3_per_s_pa: f64,
    /// p_c: charge pressure that holds the low-pressure line, Pa.
    pub charge_pressure_pa: f64,
    /// T_uP: time constant of the pump's swashplate servo (eq. 13), s.
    pub pump_time_constant_s: f64,
    /// T_uM: time constant of the motor's bent-axis servo (eq. 13), s.
    pub motor_time_constant_s: f64,
    /// ε_M: lower stop of the normalised motor angle, α̃_M ∈ [ε_M, 1] (eq. 14).
    pub motor_min_displacement: f64,
    /// J_V: inertia of vehicle and drive train referred to the motor shaft (eq. 15), kg·m².
    pub inertia_kg_m2: f64,
    /// d_V = d_g/i_g²: viscous damping at the motor shaft (eq. 15), N·m·s/rad.
    pub damping_nm_s_per_rad: f64,
    /// τ_Mf: Coulomb friction of the motor (eq. 15), N·m.
    pub motor_friction_nm: f64,
    /// τ_gf: Coulomb friction of the gearbox referred to the motor shaft (eq. 15), N·m.
    pub gearbox_friction_nm: f64,
    /// i_g: gearbox ratio; the gearbox friction switches with ω_M/i_g (eq. 15).
    pub gearbox_ratio: f64,
    /// ε: smoothing speed of the friction's tanh (eq. 15), rad/s.
    pub friction_smoothing_rad_s: f64,
    /// τ_L/(i_a i_g): load torque at the motor shaft (eq. 15), N·m.
    pub load_torque_nm: f64,
}

/// Tilt-angle limits of eq. 14: α̃_P ∈ [−1, 1], α̃_M ∈ [ε_M, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleLimits {
    /// Lower stop.
    pub min: f64,
    /// Upper stop.
    pub max: f64,
}

impl DriveParams {
    /// The reference vehicle of `reference-parameters.md` (Rexroth A4VG 56
    /// pump, A6VM 80 motor, 6 t vehicle) as lumped SI values: for tests,
    /// examples and as a starting point on an ECU. (The simulation derives
    /// the same values from the data-sheet keys of its scenarios; a test
    /// there checks that they agree.)
    pub const REFERENCE: DriveParams = DriveParams {
        pump_displacement_m3_per_rad: 56e-6 / core::f64::consts::TAU,
        motor_displacement_m3_per_rad: 80e-6 / core::f64::consts::TAU,
        capacitance_m3_per_pa: 2e-3 / 1e9,
        internal_leakage_m3_per_s_pa: 1.5e-12,
        external_leakage_a_m3_per_s_pa: 5e-13,
        external_leakage_b_m3_per_s_pa: 5e-13,
        charge_pressure_pa: 2e6,
        pump_time_constant_s: 0.1,
        motor_time_constant_s: 0.1,
        motor_min_displacement: 0.25,
        // J_M + J_g/i_g² + (J_a + m r²)/(i_a² i_g²)
        inertia_kg_m2: 0.008 + 0.5 / 6.25 + (1.0 + 6000.0 * 0.36) / 625.0,
        damping_nm_s_per_rad: 5.0 / 6.25,
        motor_friction_nm: 10.0,
        gearbox_friction_nm: 5.0,
        gearbox_ratio: 2.5,
        friction_smoothing_rad_s: 0.1,
        // f_r m g r_w / (i_a i_g)
        load_torque_nm: 0.03 * 6000.0 * 9.81 * 0.6 / 25.0,
    };

    /// Limits of the normalised pump angle α̃_P.
    pub fn pump_limits(&self) -> AngleLimits {
        AngleLimits {
            min: -1.0,
            max: 1.0,
        }
    }

    /// Limits of the normalised motor angle α̃_M.
    pub fn motor_limits(&self) -> AngleLimits {
        AngleLimits {
            min: self.motor_min_displacement,
            max: 1.0,
        }
    }
}
