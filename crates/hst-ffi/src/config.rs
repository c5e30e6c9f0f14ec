//! The controller's configuration: `hst_config` with its enumerations
//! (HST_LAW_* and the other int32_t fields), its defaults, its conversion to
//! the core's [`ControllerConfig`], `hst_config_default` and
//! `hst_config_check` (why a configuration is rejected: [`crate::check`]).

use core::ffi::c_char;

use hst_core::controller::{ControllerConfig, Estimator, Law, TorqueFilter};
use hst_core::estimator::SpeedMethod;
use hst_core::kalman::KalmanConfig;
use hst_core::params::DriveParams;
use hst_core::pi::PiConfig;
use hst_core::smc::{SmcConfig, SuperTwisting, Switching};
use hst_core::supervisor::SupervisionConfig;

use crate::check::{check_config, write_default, ConfigIssue};
use crate::status::hst_status::{self, *};

/// hst_config.law: the paper's sliding-mode control with the disturbance
/// observer's estimates in the law and in the pressure reference.
pub const HST_LAW_SMC_OBSERVER: i32 = 0;
/// hst_config.law: the same sliding-mode law with the nominal model's
/// leakage and friction instead of the observer's estimates.
pub const HST_LAW_SMC: i32 = 1;
/// hst_config.law: feed-forward and error dynamics with the observer, no
/// switching term (uses smc_lambda_*).
pub const HST_LAW_INVERSE_DYNAMICS: i32 = 2;
/// hst_config.law: second-order sliding mode (super_twisting_* gains, the
/// boundary layers smc_boundary_layer_* as the scales of s), with the observer.
pub const HST_LAW_SUPER_TWISTING: i32 = 3;
/// hst_config.law: the industrial gain-scheduled PI with flow feed-forward
/// and pressure-feedback damping (pi_* gains).
pub const HST_LAW_PI_SCHEDULED: i32 = 4;

/// hst_config.switching (HST_LAW_SMC_OBSERVER, HST_LAW_SMC): k·sat(s/Φ)
/// with the layers smc_boundary_layer_p_pa_per_s and smc_boundary_layer_m_rad_per_s2.
pub const HST_SWITCHING_BOUNDARY_LAYER: i32 = 0;
/// hst_config.switching (HST_LAW_SMC_OBSERVER, HST_LAW_SMC): k·sgn(s), the
/// paper's eq. 35 (more chattering).
pub const HST_SWITCHING_SIGN: i32 = 1;

/// hst_config.speed_method: second-order angle tracking observer on the
/// encoder with the model's acceleration as feed-forward (the default).
pub const HST_SPEED_TRACKING_OBSERVER: i32 = 0;
/// hst_config.speed_method: encoder counts differenced over one sample (for
/// comparison only: ±2π/(N·T_s) quantisation noise).
pub const HST_SPEED_DIFFERENCE: i32 = 1;

/// hst_config.estimator: the paper's front end (the default): the measured
/// p_A − p_B, ω̂_M from the encoder's tracking loop (speed_method) and q̂_U,
/// τ̂_U from the disturbance observer (observer_s_b1_per_s, observer_s_b2_per_s).
pub const HST_ESTIMATOR_PAPER: i32 = 0;
/// hst_config.estimator: the extended Kalman filter on the drive's model:
/// Δp̂, ω̂_M, q̂_U and τ̂_U from both line pressures, the encoder, the tilt
/// angles and the pump speed (its noise settings: the kalman_* fields).
pub const HST_ESTIMATOR_KALMAN: i32 = 1;

/// hst_config.reference_torque_filter: a first-order low-pass on τ̂_U where
/// it enters Δp_d (the default); its derivatives are neglected in Δṗ_d and
/// Δp̈_d, as in the paper.
pub const HST_TORQUE_FILTER_FIRST_ORDER: i32 = 0;
/// hst_config.smc_pressure_priority: off, as in the paper (the default).
pub const HST_PRESSURE_PRIORITY_OFF: i32 = 0;
/// hst_config.smc_pressure_priority: on (`controller.smc.pressure_priority`
/// of a scenario, its default).
pub const HST_PRESSURE_PRIORITY_ON: i32 = 1;
/// hst_config.reference_torque_filter: the critically damped low-pass
/// 1/(1 + s·T_f)², whose derivatives enter Δṗ_d and Δp̈_d.
pub const HST_TORQUE_FILTER_CRITICALLY_DAMPED: i32 = 1;

/// Configuration of a controller, SI units (the unit ends each name; no unit:
/// dimensionless). hst_config_default fills the reference
/// vehicle (Rexroth A4VG 56 pump, A6VM 80 motor, 6 t vehicle) with the
/// smc-observer gains of the `paper` scenario as scenario format 1 meant it
/// (the paper's front end, the first-order torque filter, no pressure
/// priority, λ_P 30, λ_M 20). Integer fields named `law`, `switching`,
/// `speed_method`, `estimator` and `reference_torque_filter` take the
/// HST_LAW_*, HST_SWITCHING_*, HST_SPEED_*, HST_ESTIMATOR_* and
/// HST_TORQUE_FILTER_* values.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct hst_config {
    // --- the nominal model the controller is designed on -------------------
    /// Ṽ_P: pump displacement at normalised angle 1, per radian, m³/rad.
    /// Range: [1e-8, 0.1] m³/rad.
    pub pump_displacement_m3_per_rad: f64,
    /// Ṽ_M: motor displacement at normalised angle 1, per radian, m³/rad.
    /// Range: [1e-8, 0.1] m³/rad.
    pub motor_displacement_m3_per_rad: f64,
    /// C_H = V/β: hydraulic capacitance of one line, m³/Pa.
    /// Range: [1e-15, 1e-6] m³/Pa.
    pub capacitance_m3_per_pa: f64,
    /// k_IL: internal (cross-port) leakage coefficient, m³/(s·Pa).
    /// Range: [0, 1e-9] m³/(s·Pa).
    pub internal_leakage_m3_per_s_pa: f64,
    /// k_ELA: external leakage of line A, m³/(s·Pa).
    /// Range: [0, 1e-9] m³/(s·Pa).
    pub external_leakage_a_m3_per_s_pa: f64,
    /// k_ELB: external leakage of line B, m³/(s·Pa).
    /// Range: [0, 1e-9] m³/(s·Pa).
    pub external_leakage_b_m3_per_s_pa: f64,
    /// p_c: charge pressure that holds the low-pressure line (gauge), Pa.
    /// Also the supervision's low-line reference.
    /// Range: [0, 1e7] Pa.
    pub charge_pressure_pa: f64,
    /// T̂_uP: time constant of the pump's swashplate servo, s.
    /// Range: [1e-4, 10] s.
    pub pump_time_constant_s: f64,
    /// T̂_uM: time constant of the motor's bent-axis servo, s.
    /// Range: [1e-4, 10] s.
    pub motor_time_constant_s: f64,
    /// ε_M: lower stop of the normalised motor angle. Also the
    /// supervision's lower motor-angle limit.
    /// Range: [0.001, 0.999].
    pub motor_min_displacement: f64,
    /// J_V: inertia of vehicle and drive train at the motor shaft, kg·m².
    /// Range: [1e-5, 1e6] kg·m².
    pub inertia_kg_m2: f64,
    /// d_V: viscous damping at the motor shaft, N·m·s/rad.
    /// Range: [0, 1e6] N·m·s/rad.
    pub damping_nm_s_per_rad: f64,
    /// τ_Mf: Coulomb friction of the motor, N·m.
    /// Range: [0, 1e7] N·m.
    pub motor_friction_nm: f64,
    /// τ_gf: Coulomb friction of the gearbox at the motor shaft, N·m.
    /// Range: [0, 1e7] N·m.
    pub gearbox_friction_nm: f64,
    /// i_g: gearbox ratio (the gearbox friction switches with ω_M/i_g).
    /// Range: [0.01, 1000].
    pub gearbox_ratio: f64,
    /// ε: smoothing speed of the friction's tanh, rad/s.
    /// Range: [1e-6, 1000] rad/s.
    pub friction_smoothing_rad_s: f64,
    /// τ_L/(i_a i_g): load torque at the motor shaft, N·m.
    /// Range: [-1e7, 1e7] N·m.
    pub load_torque_nm: f64,

    // --- sampling and law ---------------------------------------------------
    /// T_s: the controller's sample time, s. hst_controller_step must be
    /// called once every sample_time_s, at a fixed rate.
    /// Range: [1e-5, 0.1] s.
    pub sample_time_s: f64,
    /// The control law: an HST_LAW_* value.
    pub law: i32,
    /// The switching term of HST_LAW_SMC_OBSERVER and HST_LAW_SMC: an
    /// HST_SWITCHING_* value (ignored by the other laws).
    pub switching: i32,

    // --- sliding-mode gains (every law but HST_LAW_PI_SCHEDULED) ------------
    /// λ_P of the pressure loop, 1/s.
    /// Range: [0.001, 1e5] 1/s.
    pub smc_lambda_p_per_s: f64,
    /// λ_M of the speed loop, 1/s.
    /// Range: [0.001, 1e5] 1/s.
    pub smc_lambda_m_per_s: f64,
    /// η_P: reaching rate of s_P, Pa/s².
    /// Range: [0, 1e18] Pa/s².
    pub smc_eta_p_pa_per_s2: f64,
    /// η_M: reaching rate of s_M, rad/s³.
    /// Range: [0, 1e14] rad/s³.
    pub smc_eta_m_rad_per_s3: f64,
    /// ρ_min: smallest admitted ratio of true to nominal actuator time constant.
    /// Range: [0.01, 1].
    pub smc_time_constant_ratio_min: f64,
    /// ρ_max: largest admitted ratio of true to nominal actuator time constant.
    /// Range: [1, 100].
    pub smc_time_constant_ratio_max: f64,
    /// Φ_P: boundary layer of s_P (and the scale of s_P for super-twisting), Pa/s.
    /// Range: [0.001, 1e13] Pa/s.
    pub smc_boundary_layer_p_pa_per_s: f64,
    /// Φ_M: boundary layer of s_M (and the scale of s_M for super-twisting), rad/s².
    /// Range: [1e-6, 1e9] rad/s².
    pub smc_boundary_layer_m_rad_per_s2: f64,
    /// Δp_min of the damped inverse of the motor gain (g_M → 0 at Δp = 0), Pa.
    /// Range: [1, 1e7] Pa.
    pub smc_motor_gain_dp_min_pa: f64,
    /// Pressure first (HST_PRESSURE_PRIORITY_*): while the pump is at its
    /// stop, the motor's command moves only as far as the pump can supply
    /// the flow it changes. HST_PRESSURE_PRIORITY_OFF (the default) as in
    /// the paper.
    pub smc_pressure_priority: i32,

    // --- super-twisting gains (HST_LAW_SUPER_TWISTING) ------------------------
    /// a_P, Pa/s².
    /// Range: [0, 1e18] Pa/s².
    pub super_twisting_alpha_p_pa_per_s2: f64,
    /// b_P, Pa/s³.
    /// Range: [0, 1e23] Pa/s³.
    pub super_twisting_beta_p_pa_per_s3: f64,
    /// a_M, rad/s³.
    /// Range: [0, 1e14] rad/s³.
    pub super_twisting_alpha_m_rad_per_s3: f64,
    /// b_M, rad/s⁴.
    /// Range: [0, 1e19] rad/s⁴.
    pub super_twisting_beta_m_rad_per_s4: f64,

    // --- scheduled PI gains (HST_LAW_PI_SCHEDULED) ----------------------------
    /// K_p at standstill (flow-equivalent rad/s per rad/s of speed error).
    /// Range: [0, 1e4].
    pub pi_kp_low: f64,
    /// K_p at and above the corner speed.
    /// Range: [0, 1e4].
    pub pi_kp_high: f64,
    /// K_i at standstill, 1/s.
    /// Range: [0, 1e4] 1/s.
    pub pi_ki_low_per_s: f64,
    /// K_i at and above the corner speed, 1/s.
    /// Range: [0, 1e4] 1/s.
    pub pi_ki_high_per_s: f64,
    /// Corner speed as a fraction of the speed at full pump stroke and full
    /// motor displacement.
    /// Range: [0.01, 10].
    pub pi_corner_fraction: f64,
    /// K_d: pump command per Pa of high-passed pressure, 1/Pa.
    /// Range: [0, 0.001] 1/Pa.
    pub pi_pressure_damping_per_pa: f64,
    /// T_d: time constant of the pressure high-pass, s.
    /// Range: [1e-4, 1000] s.
    pub pi_damping_filter_s: f64,

    // --- front end: observer, speed estimator, pressure reference -----------
    /// Which front end estimates Δp, ω_M, q_U and τ_U: an HST_ESTIMATOR_*
    /// value. HST_ESTIMATOR_KALMAN uses the kalman_* fields instead of
    /// observer_s_b*_per_s and the speed estimator's settings.
    pub estimator: i32,
    /// How τ̂_U is smoothed where it enters Δp_d (time constant
    /// reference_torque_filter_s): an HST_TORQUE_FILTER_* value.
    pub reference_torque_filter: i32,
    /// s_B1: decay rate of the leakage estimation error, 1/s (s_B1·T_s < 1).
    /// Range: [0.001, 1e5] 1/s.
    pub observer_s_b1_per_s: f64,
    /// s_B2: decay rate of the torque estimation error, 1/s (s_B2·T_s < 1).
    /// Range: [0.001, 1e5] 1/s.
    pub observer_s_b2_per_s: f64,
    /// Encoder resolution, counts per motor revolution.
    /// Range: [1, 1e8].
    pub encoder_counts_per_rev: u32,
    /// How the speed is obtained from the encoder: an HST_SPEED_* value.
    pub speed_method: i32,
    /// ω_b: bandwidth of the speed estimator, rad/s.
    /// Range: [0.01, 1e5] rad/s.
    pub speed_estimator_bandwidth_rad_s: f64,
    /// ω_f: bandwidth of the pump-speed estimator, rad/s: ω̂_P and ω̇̂_P
    /// (for the law's f_P1) from pump_speed_rad_s by a second-order tracking
    /// loop, so that steps and noise of an engine-speed signal (e.g. J1939,
    /// 0.125 rpm) are not differentiated.
    /// Range: [0.01, 1e5] rad/s.
    pub pump_speed_estimator_bandwidth_rad_s: f64,
    /// u_Md: the desired motor input of the pressure reference, in
    /// [motor_min_displacement, 1].
    /// Range: [0.001, 1].
    pub u_md: f64,
    /// Largest |Δp_d|, Pa (below the relief setting).
    /// Range: [1e4, 1e8] Pa.
    pub dp_ref_max_pa: f64,
    /// Time constant of the low-pass on τ̂_U where it enters Δp_d, s (0: none).
    /// Range: [0, 100] s.
    pub reference_torque_filter_s: f64,

    // --- Kalman filter (HST_ESTIMATOR_KALMAN; checked only then) -------------
    /// σ_p: standard deviation of each line-pressure sensor as the filter
    /// assumes it, Pa.
    /// Range: [1, 1e7] Pa.
    pub kalman_pressure_noise_std_pa: f64,
    /// √S_q: intensity of the random walk of the leakage flow's deviation
    /// from the nominal model, m³/s per √s.
    /// Range: [0, 10] m³/s/√s.
    pub kalman_leakage_walk_m3_s_per_sqrt_s: f64,
    /// √S_k: intensity of the random walk of the leakage coefficient's
    /// deviation (a leak that grows with Δp), m³/(s·Pa) per √s.
    /// Range: [0, 1e-9] m³/(s·Pa)/√s.
    pub kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s: f64,
    /// √S_τ: intensity of the random walk of the torque's deviation, N·m per √s.
    /// Range: [0, 1e8] N·m/√s.
    pub kalman_torque_walk_nm_per_sqrt_s: f64,
    /// √S_r: intensity of the random walk of the torque deviation's rate,
    /// N·m/s per √s.
    /// Range: [0, 1e10] N·m/s/√s.
    pub kalman_torque_rate_walk_nm_s_per_sqrt_s: f64,
    /// h: the likelihood ratio of the Δp innovations above which the filter
    /// takes them for a step of the leakage (1e12: never).
    /// Range: [1, 1e12].
    pub kalman_leakage_jump_threshold: f64,

    // --- supervision: plausibility limits and the safe reaction -------------
    /// Lowest plausible line pressure (gauge), Pa.
    /// Range: [-1e6, 1e8] Pa.
    pub supervision_pressure_min_pa: f64,
    /// Highest plausible line pressure, Pa, above supervision_pressure_min_pa.
    /// Range: [-1e6, 1e8] Pa.
    pub supervision_pressure_max_pa: f64,
    /// Allowed deviation of the low line from charge_pressure_pa, Pa.
    /// Range: [1, 1e8] Pa.
    pub supervision_low_line_tolerance_pa: f64,
    /// Allowed excursion of a tilt angle beyond its stops (normalised).
    /// Range: [0, 1].
    pub supervision_angle_tolerance: f64,
    /// Highest plausible pump speed, rad/s.
    /// Range: [1, 1e4] rad/s.
    pub supervision_pump_speed_max_rad_s: f64,
    /// Most encoder counts one sample may advance.
    /// Range: [1, 1e9].
    pub supervision_encoder_max_step_counts: u32,
    /// How long a reading may stay bit-identical while it should move, s.
    /// Range: [1e-4, 1e6] s.
    pub supervision_frozen_time_s: f64,
    /// Time in which the commands ramp to the safe state after a fault, s.
    /// Range: [0, 1000] s.
    pub supervision_ramp_to_neutral_s: f64,
    /// Largest plausible |q̂_U|, m³/s.
    /// Range: [1e-9, 10] m³/s.
    pub supervision_leakage_max_m3_s: f64,
    /// Largest plausible |τ̂_U|, N·m.
    /// Range: [0.001, 1e8] N·m.
    pub supervision_disturbance_torque_max_nm: f64,
}

impl Default for hst_config {
    /// The reference vehicle with the smc-observer gains: the `paper`
    /// scenario's plant and controller as format 1 meant them
    /// (`hst_scenario::defaults_of_format(1)`): hst-core's
    /// [`ControllerConfig::PAPER`], with the super-twisting, PI and Kalman
    /// defaults ([`SuperTwisting::DEFAULT`], [`PiConfig::DEFAULT`],
    /// [`KalmanConfig::DEFAULT`]) for the laws and the front end it does
    /// not select. A test holds it equal to the scenario's configuration.
    fn default() -> Self {
        let c = ControllerConfig::PAPER;
        let p = c.nominal;
        let smc = SmcConfig::PAPER;
        let (phi_p, phi_m) = match smc.switching {
            Switching::BoundaryLayer { phi_p, phi_m } => (phi_p, phi_m),
            _ => (SuperTwisting::DEFAULT.phi_p, SuperTwisting::DEFAULT.phi_m),
        };
        let st = SuperTwisting::DEFAULT;
        let pi = PiConfig::DEFAULT;
        let k = KalmanConfig::DEFAULT;
        let sv = c.supervision;
        Self {
            pump_displacement_m3_per_rad: p.pump_displacement_m3_per_rad,
            motor_displacement_m3_per_rad: p.motor_displacement_m3_per_rad,
            capacitance_m3_per_pa: p.capacitance_m3_per_pa,
            internal_leakage_m3_per_s_pa: p.internal_leakage_m3_per_s_pa,
            external_leakage_a_m3_per_s_pa: p.external_leakage_a_m3_per_s_pa,
            external_leakage_b_m3_per_s_pa: p.external_leakage_b_m3_per_s_pa,
            charge_pressure_pa: p.charge_pressure_pa,
            pump_time_constant_s: p.pump_time_constant_s,
            motor_time_constant_s: p.motor_time_constant_s,
            motor_min_displacement: p.motor_min_displacement,
            inertia_kg_m2: p.inertia_kg_m2,
            damping_nm_s_per_rad: p.damping_nm_s_per_rad,
            motor_friction_nm: p.motor_friction_nm,
            gearbox_friction_nm: p.gearbox_friction_nm,
            gearbox_ratio: p.gearbox_ratio,
            friction_smoothing_rad_s: p.friction_smoothing_rad_s,
            load_torque_nm: p.load_torque_nm,
            sample_time_s: c.sample_time_s,
            law: HST_LAW_SMC_OBSERVER,
            switching: HST_SWITCHING_BOUNDARY_LAYER,
            smc_lambda_p_per_s: smc.lambda_p_per_s,
            smc_lambda_m_per_s: smc.lambda_m_per_s,
            smc_eta_p_pa_per_s2: smc.eta_p,
            smc_eta_m_rad_per_s3: smc.eta_m,
            smc_time_constant_ratio_min: smc.time_constant_ratio_min,
            smc_time_constant_ratio_max: smc.time_constant_ratio_max,
            smc_boundary_layer_p_pa_per_s: phi_p,
            smc_boundary_layer_m_rad_per_s2: phi_m,
            smc_motor_gain_dp_min_pa: smc.motor_gain_dp_min_pa,
            smc_pressure_priority: if smc.pressure_priority {
                HST_PRESSURE_PRIORITY_ON
            } else {
                HST_PRESSURE_PRIORITY_OFF
            },
            super_twisting_alpha_p_pa_per_s2: st.alpha_p,
            super_twisting_beta_p_pa_per_s3: st.beta_p,
            super_twisting_alpha_m_rad_per_s3: st.alpha_m,
            super_twisting_beta_m_rad_per_s4: st.beta_m,
            pi_kp_low: pi.kp_low,
            pi_kp_high: pi.kp_high,
            pi_ki_low_per_s: pi.ki_low_per_s,
            pi_ki_high_per_s: pi.ki_high_per_s,
            pi_corner_fraction: pi.corner_fraction,
            pi_pressure_damping_per_pa: pi.pressure_damping_per_pa,
            pi_damping_filter_s: pi.damping_filter_s,
            observer_s_b1_per_s: c.observer_s_b1_per_s,
            observer_s_b2_per_s: c.observer_s_b2_per_s,
            encoder_counts_per_rev: c.encoder_counts_per_rev,
            estimator: HST_ESTIMATOR_PAPER,
            reference_torque_filter: HST_TORQUE_FILTER_FIRST_ORDER,
            speed_method: HST_SPEED_TRACKING_OBSERVER,
            speed_estimator_bandwidth_rad_s: c.speed_estimator_bandwidth_rad_s,
            pump_speed_estimator_bandwidth_rad_s: c.pump_speed_estimator_bandwidth_rad_s,
            u_md: c.u_md,
            dp_ref_max_pa: c.dp_ref_max_pa,
            reference_torque_filter_s: c.reference_torque_filter_s,
            kalman_pressure_noise_std_pa: k.pressure_noise_std_pa,
            kalman_leakage_walk_m3_s_per_sqrt_s: k.leakage_walk_m3_s_per_sqrt_s,
            kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s: k
                .leakage_coefficient_walk_m3_s_pa_per_sqrt_s,
            kalman_torque_walk_nm_per_sqrt_s: k.torque_walk_nm_per_sqrt_s,
            kalman_torque_rate_walk_nm_s_per_sqrt_s: k.torque_rate_walk_nm_s_per_sqrt_s,
            kalman_leakage_jump_threshold: k.leakage_jump_threshold,
            supervision_pressure_min_pa: sv.pressure_min_pa,
            supervision_pressure_max_pa: sv.pressure_max_pa,
            supervision_low_line_tolerance_pa: sv.low_line_tolerance_pa,
            supervision_angle_tolerance: sv.angle_tolerance,
            supervision_pump_speed_max_rad_s: sv.pump_speed_max_rad_s,
            supervision_encoder_max_step_counts: sv.encoder_max_step,
            supervision_frozen_time_s: sv.frozen_time_s,
            supervision_ramp_to_neutral_s: sv.ramp_to_neutral_s,
            supervision_leakage_max_m3_s: sv.leakage_max_m3_s,
            supervision_disturbance_torque_max_nm: sv.disturbance_torque_max_nm,
        }
    }
}

/// The issue of the enum field `field`: a value it does not name.
fn unknown_enum(field: &'static str) -> ConfigIssue {
    ConfigIssue {
        code: HST_ERR_CONFIG_UNKNOWN_ENUM,
        field,
    }
}

/// The value the enum field `field` names by its `code` among `choices`
/// (`(code, value)`), else its issue ([`unknown_enum`]).
fn decode<T, const N: usize>(
    code: i32,
    choices: [(i32, T); N],
    field: &'static str,
) -> Result<T, ConfigIssue> {
    choices
        .into_iter()
        .find(|&(c, _)| c == code)
        .map(|(_, value)| value)
        .ok_or(unknown_enum(field))
}

impl hst_config {
    /// The core's configuration (not yet validated: see
    /// [`ControllerConfig::validate`]). Fails only on an unknown enum value.
    pub fn to_controller_config(&self) -> Result<ControllerConfig, ConfigIssue> {
        let c = self;
        let phi_p = c.smc_boundary_layer_p_pa_per_s;
        let phi_m = c.smc_boundary_layer_m_rad_per_s2;
        let pressure_priority = decode(
            c.smc_pressure_priority,
            [
                (HST_PRESSURE_PRIORITY_OFF, false),
                (HST_PRESSURE_PRIORITY_ON, true),
            ],
            "smc_pressure_priority",
        )?;
        let smc = |switching: Switching, disturbance_compensation: bool| {
            Law::SlidingMode(SmcConfig {
                lambda_p_per_s: c.smc_lambda_p_per_s,
                lambda_m_per_s: c.smc_lambda_m_per_s,
                eta_p: c.smc_eta_p_pa_per_s2,
                eta_m: c.smc_eta_m_rad_per_s3,
                time_constant_ratio_min: c.smc_time_constant_ratio_min,
                time_constant_ratio_max: c.smc_time_constant_ratio_max,
                switching,
                motor_gain_dp_min_pa: c.smc_motor_gain_dp_min_pa,
                disturbance_compensation,
                pressure_priority,
            })
        };
        // read only by the laws that switch so
        let configured = || {
            let boundary_layer = Switching::BoundaryLayer { phi_p, phi_m };
            let choices = [
                (HST_SWITCHING_BOUNDARY_LAYER, boundary_layer),
                (HST_SWITCHING_SIGN, Switching::Sign),
            ];
            decode(c.switching, choices, "switching")
        };
        let law = match c.law {
            HST_LAW_SMC_OBSERVER => smc(configured()?, true),
            HST_LAW_SMC => smc(configured()?, false),
            HST_LAW_INVERSE_DYNAMICS => smc(Switching::Off, true),
            HST_LAW_SUPER_TWISTING => smc(
                Switching::SuperTwisting(SuperTwisting {
                    phi_p,
                    phi_m,
                    alpha_p: c.super_twisting_alpha_p_pa_per_s2,
                    beta_p: c.super_twisting_beta_p_pa_per_s3,
                    alpha_m: c.super_twisting_alpha_m_rad_per_s3,
                    beta_m: c.super_twisting_beta_m_rad_per_s4,
                }),
                true,
            ),
            HST_LAW_PI_SCHEDULED => Law::PiScheduled(PiConfig {
                kp_low: c.pi_kp_low,
                kp_high: c.pi_kp_high,
                ki_low_per_s: c.pi_ki_low_per_s,
                ki_high_per_s: c.pi_ki_high_per_s,
                corner_fraction: c.pi_corner_fraction,
                pressure_damping_per_pa: c.pi_pressure_damping_per_pa,
                damping_filter_s: c.pi_damping_filter_s,
            }),
            _ => return Err(unknown_enum("law")),
        };
        let speed_method = decode(
            c.speed_method,
            [
                (HST_SPEED_TRACKING_OBSERVER, SpeedMethod::TrackingObserver),
                (HST_SPEED_DIFFERENCE, SpeedMethod::Difference),
            ],
            "speed_method",
        )?;
        let estimator = match c.estimator {
            HST_ESTIMATOR_PAPER => Estimator::Paper,
            HST_ESTIMATOR_KALMAN => Estimator::Kalman(KalmanConfig {
                pressure_noise_std_pa: c.kalman_pressure_noise_std_pa,
                leakage_walk_m3_s_per_sqrt_s: c.kalman_leakage_walk_m3_s_per_sqrt_s,
                torque_walk_nm_per_sqrt_s: c.kalman_torque_walk_nm_per_sqrt_s,
                torque_rate_walk_nm_s_per_sqrt_s: c.kalman_torque_rate_walk_nm_s_per_sqrt_s,
                leakage_coefficient_walk_m3_s_pa_per_sqrt_s: c
                    .kalman_leakage_coefficient_walk_m3_s_pa_per_sqrt_s,
                leakage_jump_threshold: c.kalman_leakage_jump_threshold,
            }),
            _ => return Err(unknown_enum("estimator")),
        };
        let filters = [
            (HST_TORQUE_FILTER_FIRST_ORDER, TorqueFilter::FirstOrder),
            (
                HST_TORQUE_FILTER_CRITICALLY_DAMPED,
                TorqueFilter::CriticallyDamped,
            ),
        ];
        let reference_torque_filter = decode(
            c.reference_torque_filter,
            filters,
            "reference_torque_filter",
        )?;
        Ok(ControllerConfig {
            nominal: DriveParams {
                pump_displacement_m3_per_rad: c.pump_displacement_m3_per_rad,
                motor_displacement_m3_per_rad: c.motor_displacement_m3_per_rad,
                capacitance_m3_per_pa: c.capacitance_m3_per_pa,
                internal_leakage_m3_per_s_pa: c.internal_leakage_m3_per_s_pa,
                external_leakage_a_m3_per_s_pa: c.external_leakage_a_m3_per_s_pa,
                external_leakage_b_m3_per_s_pa: c.external_leakage_b_m3_per_s_pa,
                charge_pressure_pa: c.charge_pressure_pa,
                pump_time_constant_s: c.pump_time_constant_s,
                motor_time_constant_s: c.motor_time_constant_s,
                motor_min_displacement: c.motor_min_displacement,
                inertia_kg_m2: c.inertia_kg_m2,
                damping_nm_s_per_rad: c.damping_nm_s_per_rad,
                motor_friction_nm: c.motor_friction_nm,
                gearbox_friction_nm: c.gearbox_friction_nm,
                gearbox_ratio: c.gearbox_ratio,
                friction_smoothing_rad_s: c.friction_smoothing_rad_s,
                load_torque_nm: c.load_torque_nm,
            },
            sample_time_s: c.sample_time_s,
            law,
            estimator,
            observer_s_b1_per_s: c.observer_s_b1_per_s,
            observer_s_b2_per_s: c.observer_s_b2_per_s,
            encoder_counts_per_rev: c.encoder_counts_per_rev,
            speed_method,
            speed_estimator_bandwidth_rad_s: c.speed_estimator_bandwidth_rad_s,
            pump_speed_estimator_bandwidth_rad_s: c.pump_speed_estimator_bandwidth_rad_s,
            u_md: c.u_md,
            dp_ref_max_pa: c.dp_ref_max_pa,
            reference_torque_filter_s: c.reference_torque_filter_s,
            reference_torque_filter,
            supervision: SupervisionConfig {
                pressure_min_pa: c.supervision_pressure_min_pa,
                pressure_max_pa: c.supervision_pressure_max_pa,
                charge_pressure_pa: c.charge_pressure_pa,
                low_line_tolerance_pa: c.supervision_low_line_tolerance_pa,
                angle_tolerance: c.supervision_angle_tolerance,
                motor_min_displacement: c.motor_min_displacement,
                pump_speed_max_rad_s: c.supervision_pump_speed_max_rad_s,
                encoder_max_step: c.supervision_encoder_max_step_counts,
                frozen_time_s: c.supervision_frozen_time_s,
                ramp_to_neutral_s: c.supervision_ramp_to_neutral_s,
                leakage_max_m3_s: c.supervision_leakage_max_m3_s,
                disturbance_torque_max_nm: c.supervision_disturbance_torque_max_nm,
            },
        })
    }

    /// The core's configuration, validated.
    pub fn to_valid_controller_config(&self) -> Result<ControllerConfig, ConfigIssue> {
        let cfg = self.to_controller_config()?;
        cfg.validate()?;
        Ok(cfg)
    }
}

/// Fills `*out` with the reference vehicle and the smc-observer gains of the
/// `paper` scenario as scenario format 1 meant it (converted to SI): the
/// paper's front end (HST_ESTIMATOR_PAPER), the first-order torque filter,
/// no pressure priority and the gains of then (λ_P 30, λ_M 20; the defaults
/// of `hst run` are tuned for the Kalman front end), and
/// kalman_* settings for a caller that selects HST_ESTIMATOR_KALMAN (σ_p 0.1 bar, leakage walk 0.05 L/min/√s,
/// coefficient walk 0.0001 L/min/bar/√s, torque walks 1 N·m/√s and
/// 20 N·m/s/√s, jump threshold 25). Does nothing if `out` is null.
///
/// # Safety
///
/// `out` is null or points to writable memory of an hst_config (any alignment).
#[no_mangle]
pub unsafe extern "C" fn hst_config_default(out: *mut hst_config) {
    // SAFETY: the caller's contract, passed on.
    unsafe { write_default(out) }
}

/// Checks a configuration without making a controller: HST_OK, or the
/// HST_ERR_CONFIG_* code of the first bad field (HST_ERR_NULL if `cfg` is
/// null). If `field` is not null, the name of that hst_config field is
/// copied into it (e.g. "sample_time_s", "inertia_kg_m2",
/// "smc_lambda_p_per_s", "observer_s_b1_per_s"; NUL-terminated, at most
/// `field_size` bytes with the NUL; "" on success).
///
/// # Safety
///
/// `cfg` is null or points to a readable hst_config (any alignment); `field`
/// is null or points to `field_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn hst_config_check(
    cfg: *const hst_config,
    field: *mut c_char,
    field_size: usize,
) -> hst_status {
    // SAFETY: the caller's contract, passed on.
    unsafe { check_config(cfg, field, field_size, |c| c.to_valid_controller_config()) }
}
