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

/// What a drive train's data sheets give that eq. 2, 4, 10 and 15 lump
/// into [`DriveParams`], in the units of the data sheets (the keys of a
/// scenario's `[plant]`): the one place the core holds such units, so that
/// the reference vehicle is written once ([`DataSheet::REFERENCE`]) and
/// lumped by one function, for the scenarios, the C interface's defaults
/// and the ECU check alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataSheet {
    /// V_gP: pump displacement, cm³/rev.
    pub pump_displacement_cc: f64,
    /// V_gM: motor displacement, cm³/rev.
    pub motor_displacement_cc: f64,
    /// V_A = V_B: volume of one line, L.
    pub line_volume_l: f64,
    /// β: effective bulk modulus of the oil with hoses, bar.
    pub bulk_modulus_bar: f64,
    /// p_c: charge pressure, bar.
    pub charge_pressure_bar: f64,
    /// k_IL: internal leakage coefficient, m³/(s·Pa).
    pub internal_leakage_m3_per_s_pa: f64,
    /// k_ELA: external leakage coefficient of line A, m³/(s·Pa).
    pub external_leakage_a_m3_per_s_pa: f64,
    /// k_ELB: external leakage coefficient of line B, m³/(s·Pa).
    pub external_leakage_b_m3_per_s_pa: f64,
    /// T_uP: time constant of the pump's swashplate servo, s.
    pub pump_time_constant_s: f64,
    /// T_uM: time constant of the motor's bent-axis servo, s.
    pub motor_time_constant_s: f64,
    /// ε_M: lower stop of the normalised motor angle.
    pub motor_min_displacement: f64,
    /// J_M: motor inertia, kg·m².
    pub motor_inertia_kg_m2: f64,
    /// J_g: gearbox inertia, kg·m².
    pub gearbox_inertia_kg_m2: f64,
    /// J_a: axle inertia, kg·m².
    pub axle_inertia_kg_m2: f64,
    /// m_v: vehicle mass, kg.
    pub vehicle_mass_kg: f64,
    /// r_w: wheel radius, m.
    pub wheel_radius_m: f64,
    /// i_g: gearbox ratio.
    pub gearbox_ratio: f64,
    /// i_a: axle ratio.
    pub axle_ratio: f64,
    /// d_g: viscous damping at the drive shaft, N·m·s/rad.
    pub shaft_damping_nm_s_per_rad: f64,
    /// τ_Mf: Coulomb friction of the motor, N·m.
    pub motor_friction_nm: f64,
    /// τ_gf: Coulomb friction of the gearbox at the motor shaft, N·m.
    pub gearbox_friction_nm: f64,
    /// ε: smoothing speed of the friction's tanh, rad/s.
    pub friction_smoothing_rad_s: f64,
    /// f_r: rolling resistance; load at the wheel τ_L = f_r m_v g r_w.
    pub rolling_resistance: f64,
}

impl DataSheet {
    /// The reference vehicle of `docs/reference-parameters.md`: Rexroth
    /// A4VG 56 pump and A6VM 80 motor (their data sheets), 2 L lines at
    /// β = 10 000 bar, 20 bar charge pressure, 100 ms servos, ε_M = 0.25,
    /// a 6 t vehicle on 0.6 m wheels behind i_g = 2.5 and i_a = 10, the
    /// leakage, friction and rolling-resistance values of that document.
    pub const REFERENCE: DataSheet = DataSheet {
        pump_displacement_cc: 56.0,
        motor_displacement_cc: 80.0,
        line_volume_l: 2.0,
        bulk_modulus_bar: 10000.0,
        charge_pressure_bar: 20.0,
        internal_leakage_m3_per_s_pa: 1.5e-12,
        external_leakage_a_m3_per_s_pa: 5e-13,
        external_leakage_b_m3_per_s_pa: 5e-13,
        pump_time_constant_s: 0.1,
        motor_time_constant_s: 0.1,
        motor_min_displacement: 0.25,
        motor_inertia_kg_m2: 0.008,
        gearbox_inertia_kg_m2: 0.5,
        axle_inertia_kg_m2: 1.0,
        vehicle_mass_kg: 6000.0,
        wheel_radius_m: 0.6,
        gearbox_ratio: 2.5,
        axle_ratio: 10.0,
        shaft_damping_nm_s_per_rad: 5.0,
        motor_friction_nm: 10.0,
        gearbox_friction_nm: 5.0,
        friction_smoothing_rad_s: 0.1,
        rolling_resistance: 0.03,
    };

    /// g of the rolling resistance's load τ_L = f_r m_v g r_w, m/s² (as
    /// data sheets round it).
    pub const GRAVITY_M_S2: f64 = 9.81;

    /// The lumped SI parameters: Ṽ = V_g/2π (eq. 2, 4), C_H = V/β
    /// (eq. 10), J_V = J_M + J_g/i_g² + (J_a + m_v r_w²)/(i_a² i_g²),
    /// d_V = d_g/i_g² and τ_L = f_r m_v g r_w/(i_a i_g) at the motor shaft
    /// (eq. 15).
    pub const fn to_drive_params(&self) -> DriveParams {
        let tau = core::f64::consts::TAU;
        let ig = self.gearbox_ratio;
        let ia = self.axle_ratio;
        let r = self.wheel_radius_m;
        DriveParams {
            pump_displacement_m3_per_rad: self.pump_displacement_cc * 1e-6 / tau,
            motor_displacement_m3_per_rad: self.motor_displacement_cc * 1e-6 / tau,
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
            load_torque_nm: self.rolling_resistance * self.vehicle_mass_kg * Self::GRAVITY_M_S2 * r
                / (ia * ig),
        }
    }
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
    /// The reference vehicle of `docs/reference-parameters.md` (Rexroth
    /// A4VG 56 pump, A6VM 80 motor, 6 t vehicle) as lumped SI values:
    /// [`DataSheet::REFERENCE`] lumped by [`DataSheet::to_drive_params`],
    /// the one conversion the scenarios' `[plant]` goes through too.
    pub const REFERENCE: DriveParams = DataSheet::REFERENCE.to_drive_params();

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
