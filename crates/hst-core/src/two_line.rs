//! A plant that is more than the controller's model: the two lines as
//! separate pressures (paper eq. 5–9), the nonlinear displacement laws
//! (eq. 1, 3), the charge circuit with its check valves, cross-over relief
//! valves, a vapour-pressure floor, optionally a pressure-dependent bulk
//! modulus (entrained air), and optionally a governed diesel engine instead
//! of a fixed pump speed ([`crate::engine`]).
//!
//! Line A is the line the pump delivers into for α̃_P > 0. With C_k(p) = V_k/β_k(p):
//!
//! C_A ṗ_A = q_P − q_M − q_IL − q_ELA + q_cA − q_fA − q_rAB + q_rBA − q_x
//! C_B ṗ_B = −q_P + q_M + q_IL − q_ELB + q_cB − q_fB + q_rAB − q_rBA + q_x
//! J_V ω̇_M = Ṽ_M(α̃_M)(p_A − p_B) − d_V ω_M − τ_U(ω_M)
//!
//! * q_P = Ṽ_P(α̃_P) ω_P, q_M = Ṽ_M(α̃_M) ω_M with Ṽ_P(α̃) = Ṽ_P tan(α_P,max α̃)/tan(α_P,max)
//!   (eq. 1) and Ṽ_M(α̃) = Ṽ_M sin(α_M,max α̃)/sin(α_M,max) (eq. 3): the rated
//!   displacement at α̃ = 1, as the control-oriented model's linear laws.
//! * q_IL = k_IL (p_A − p_B), q_ELk = k_ELk p_k (eq. 7–9).
//! * Charge circuit: the charge pump, held at p_c by its own relief valve,
//!   feeds a line through its check valve when the line is below p_c:
//!   q_ck = min(G_cv (p_c − p_k), Q_c) for p_k < p_c, else 0.
//! * Flushing valve (on the motor, as on most closed-circuit motors): the
//!   low-pressure line drains to the case when it is above p_c,
//!   q_fk = G_f (p_k − p_c) for the lower line k while p_k > p_c (its
//!   shuttle moves between the lines over ±1 bar of Δp); with the
//!   check valves it holds the low line at the charge pressure both ways
//!   (G_f = 0: no flushing valve, the low line floats above p_c).
//! * Cross-over relief valves: q_rAB = (Q_r/Δp_o) (p_A − p_B − p_r) for
//!   p_A − p_B > p_r (and the mirror for B): the flow rises over the override
//!   Δp_o from nothing at the setting p_r to the rated flow Q_r — a valve
//!   characteristic, not a clamp.
//! * q_x: an extra cross-port leakage k (p_A − p_B) (a scenario's disturbance).
//! * Vapour floor: a line at or below p_v does not fall further (ṗ_k ≥ 0
//!   there); the simulation also projects the state onto p_k ≥ p_v after
//!   each step.
//! * Bulk modulus: β_k(p) = β_k / (1 + x β_k/(κ p_abs) (p_0/p_abs)^{1/κ}) with
//!   the entrained-air fraction x at p_0 = 1 bar (κ = 1.4); x = 0 gives the
//!   constant β_k.

use crate::model::disturbance_torque;
use crate::params::DriveParams;

/// Atmospheric pressure, Pa (line pressures here are gauge).
pub const ATMOSPHERE_PA: f64 = 1.0e5;
/// Pressure difference over which the flushing valve's shuttle moves from
/// one line to the other, Pa.
pub const SHUTTLE_BAND_PA: f64 = 1e5;
/// Polytropic exponent of the entrained air.
pub const AIR_POLYTROPIC: f64 = 1.4;

/// Parameters of the two-line plant beyond the control-oriented ones, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoLineParams {
    /// The shared parameters (displacements at α̃ = 1, leakage, friction, inertia, ...).
    pub base: DriveParams,
    /// V_A, m³.
    pub volume_a_m3: f64,
    /// V_B, m³.
    pub volume_b_m3: f64,
    /// β_A, Pa.
    pub bulk_modulus_a_pa: f64,
    /// β_B, Pa.
    pub bulk_modulus_b_pa: f64,
    /// Entrained-air volume fraction at 1 bar (0: none).
    pub air_fraction: f64,
    /// α_P,max, rad.
    pub pump_max_angle_rad: f64,
    /// α_M,max, rad.
    pub motor_max_angle_rad: f64,
    /// p_r: setting of the cross-over relief valves, Pa.
    pub relief_pa: f64,
    /// Δp_o: pressure override at the rated relief flow, Pa.
    pub relief_override_pa: f64,
    /// Q_r: rated relief flow, m³/s.
    pub relief_rated_flow_m3_s: f64,
    /// Q_c: largest charge-pump flow, m³/s.
    pub charge_flow_m3_s: f64,
    /// G_cv: conductance of the open check valves, m³/(s·Pa).
    pub check_valve_conductance_m3_per_s_pa: f64,
    /// G_f: conductance of the flushing valve, m³/(s·Pa) (0: none).
    pub flushing_conductance_m3_per_s_pa: f64,
    /// p_v: vapour-pressure floor (gauge), Pa.
    pub vapour_pa: f64,
}

/// State of the two-line plant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwoLineState {
    /// p_A (gauge), Pa.
    pub p_a_pa: f64,
    /// p_B (gauge), Pa.
    pub p_b_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// θ_M, rad.
    pub theta_m_rad: f64,
}

/// Every flow of the two-line plant at one instant, m³/s, with its sign as it
/// enters line A (for the cross-line flows) or the line named.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LineFlows {
    /// q_P: pump flow from B into A.
    pub pump: f64,
    /// q_M: motor flow from A to B.
    pub motor: f64,
    /// q_IL: internal leakage from A to B.
    pub internal: f64,
    /// q_ELA: external leakage out of A.
    pub external_a: f64,
    /// q_ELB: external leakage out of B.
    pub external_b: f64,
    /// q_cA: charge flow into A.
    pub charge_a: f64,
    /// q_cB: charge flow into B.
    pub charge_b: f64,
    /// q_fA: flushing flow out of A.
    pub flushing_a: f64,
    /// q_fB: flushing flow out of B.
    pub flushing_b: f64,
    /// q_rAB − q_rBA: net relief flow from A to B.
    pub relief: f64,
    /// q_x: extra cross-port leakage from A to B.
    pub extra: f64,
}

impl LineFlows {
    /// Net flow into line A.
    pub fn into_a(&self) -> f64 {
        self.pump - self.motor - self.internal - self.external_a + self.charge_a
            - self.flushing_a
            - self.relief
            - self.extra
    }

    /// Net flow into line B.
    pub fn into_b(&self) -> f64 {
        -self.pump + self.motor + self.internal - self.external_b + self.charge_b - self.flushing_b
            + self.relief
            + self.extra
    }
}

impl TwoLineParams {
    /// Ṽ_P(α̃) of eq. 1, m³/rad, scaled to the rated Ṽ_P at α̃ = 1.
    pub fn pump_displacement(&self, alpha_p: f64) -> f64 {
        let a = self.pump_max_angle_rad;
        self.base.pump_displacement_m3_per_rad * libm::tan(a * alpha_p) / libm::tan(a)
    }

    /// Ṽ_M(α̃) of eq. 3, m³/rad, scaled to the rated Ṽ_M at α̃ = 1.
    pub fn motor_displacement(&self, alpha_m: f64) -> f64 {
        let a = self.motor_max_angle_rad;
        self.base.motor_displacement_m3_per_rad * libm::sin(a * alpha_m) / libm::sin(a)
    }

    /// The effective bulk modulus of a line at gauge pressure `p_pa`.
    pub fn bulk_modulus(&self, beta_pa: f64, p_pa: f64) -> f64 {
        if self.air_fraction <= 0.0 {
            return beta_pa;
        }
        let p_abs = libm::fmax(p_pa + ATMOSPHERE_PA, 1.0);
        let air = self.air_fraction * libm::pow(ATMOSPHERE_PA / p_abs, 1.0 / AIR_POLYTROPIC);
        beta_pa / (1.0 + air * beta_pa / (AIR_POLYTROPIC * p_abs))
    }

    /// C_A(p_A), m³/Pa.
    pub fn capacitance_a(&self, p_a_pa: f64) -> f64 {
        self.volume_a_m3 / self.bulk_modulus(self.bulk_modulus_a_pa, p_a_pa)
    }

    /// C_B(p_B), m³/Pa.
    pub fn capacitance_b(&self, p_b_pa: f64) -> f64 {
        self.volume_b_m3 / self.bulk_modulus(self.bulk_modulus_b_pa, p_b_pa)
    }

    fn charge(&self, p_pa: f64) -> f64 {
        let deficit = self.base.charge_pressure_pa - p_pa;
        if deficit > 0.0 {
            libm::fmin(
                self.check_valve_conductance_m3_per_s_pa * deficit,
                self.charge_flow_m3_s,
            )
        } else {
            0.0
        }
    }

    fn relief(&self, dp_pa: f64) -> f64 {
        let k = self.relief_rated_flow_m3_s / self.relief_override_pa;
        if dp_pa > self.relief_pa {
            k * (dp_pa - self.relief_pa)
        } else if dp_pa < -self.relief_pa {
            k * (dp_pa + self.relief_pa)
        } else {
            0.0
        }
    }

    /// Every flow at state `x`, tilt angles α̃_P, α̃_M, pump speed ω_P and an
    /// extra cross-port leakage coefficient.
    pub fn flows(
        &self,
        x: &TwoLineState,
        alpha_p: f64,
        alpha_m: f64,
        pump_speed_rad_s: f64,
        extra_leakage_m3_per_s_pa: f64,
    ) -> LineFlows {
        let p = &self.base;
        let dp = x.p_a_pa - x.p_b_pa;
        // the shuttle of the flushing valve connects the low line; it moves
        // over a band of SHUTTLE_BAND_PA around Δp = 0 (smoothly, so that no
        // flow jumps when the lines cross)
        let flush = |p_line: f64| {
            self.flushing_conductance_m3_per_s_pa * libm::fmax(p_line - p.charge_pressure_pa, 0.0)
        };
        let to_a = 0.5 * (1.0 - libm::tanh(dp / SHUTTLE_BAND_PA));
        let (flushing_a, flushing_b) = (to_a * flush(x.p_a_pa), (1.0 - to_a) * flush(x.p_b_pa));
        LineFlows {
            flushing_a,
            flushing_b,
            pump: self.pump_displacement(alpha_p) * pump_speed_rad_s,
            motor: self.motor_displacement(alpha_m) * x.omega_m_rad_s,
            internal: p.internal_leakage_m3_per_s_pa * dp,
            external_a: p.external_leakage_a_m3_per_s_pa * x.p_a_pa,
            external_b: p.external_leakage_b_m3_per_s_pa * x.p_b_pa,
            charge_a: self.charge(x.p_a_pa),
            charge_b: self.charge(x.p_b_pa),
            relief: self.relief(dp),
            extra: extra_leakage_m3_per_s_pa * dp,
        }
    }

    /// (ṗ_A, ṗ_B) from the flows, with the vapour floor.
    pub fn pressure_rates(&self, x: &TwoLineState, q: &LineFlows) -> (f64, f64) {
        let floor = |p: f64, rate: f64| {
            if p <= self.vapour_pa && rate < 0.0 {
                0.0
            } else {
                rate
            }
        };
        (
            floor(x.p_a_pa, q.into_a() / self.capacitance_a(x.p_a_pa)),
            floor(x.p_b_pa, q.into_b() / self.capacitance_b(x.p_b_pa)),
        )
    }

    /// ω̇_M (eq. 15 with the nonlinear motor displacement), rad/s².
    pub fn omega_rate(&self, x: &TwoLineState, alpha_m: f64, extra_torque_nm: f64) -> f64 {
        let p = &self.base;
        (self.motor_displacement(alpha_m) * (x.p_a_pa - x.p_b_pa)
            - p.damping_nm_s_per_rad * x.omega_m_rad_s
            - disturbance_torque(p, x.omega_m_rad_s)
            - extra_torque_nm)
            / p.inertia_kg_m2
    }

    /// The pump's hydraulic torque on its shaft, N·m.
    pub fn pump_torque(&self, x: &TwoLineState, alpha_p: f64) -> f64 {
        self.pump_displacement(alpha_p) * (x.p_a_pa - x.p_b_pa)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> TwoLineParams {
        TwoLineParams {
            base: DriveParams::REFERENCE,
            volume_a_m3: 2e-3,
            volume_b_m3: 2e-3,
            bulk_modulus_a_pa: 1e9,
            bulk_modulus_b_pa: 1e9,
            air_fraction: 0.0,
            pump_max_angle_rad: 18f64.to_radians(),
            motor_max_angle_rad: 20f64.to_radians(),
            relief_pa: 4.5e7,
            relief_override_pa: 2e6,
            relief_rated_flow_m3_s: 2e-3,
            charge_flow_m3_s: 5e-4,
            check_valve_conductance_m3_per_s_pa: 1e-9,
            flushing_conductance_m3_per_s_pa: 1e-9,
            vapour_pa: -0.9e5,
        }
    }

    #[test]
    fn displacement_laws_are_rated_at_one_and_odd() {
        let p = params();
        let (vp, vm) = (
            p.base.pump_displacement_m3_per_rad,
            p.base.motor_displacement_m3_per_rad,
        );
        assert!((p.pump_displacement(1.0) - vp).abs() < 1e-18);
        assert!((p.motor_displacement(1.0) - vm).abs() < 1e-18);
        assert!((p.pump_displacement(-0.5) + p.pump_displacement(0.5)).abs() < 1e-20);
        // tan is convex: below the linear law at half stroke
        let half = p.pump_displacement(0.5) / vp;
        assert!(half < 0.5 && half > 0.48, "{half}");
    }

    #[test]
    fn relief_valve_has_an_override_not_a_clamp() {
        let p = params();
        let x = |dp: f64| TwoLineState {
            p_a_pa: 2e6 + dp,
            p_b_pa: 2e6,
            ..Default::default()
        };
        assert_eq!(p.flows(&x(4.4e7), 0.0, 1.0, 0.0, 0.0).relief, 0.0);
        let full = p.flows(&x(4.5e7 + 2e6), 0.0, 1.0, 0.0, 0.0).relief;
        assert!((full - 2e-3).abs() < 1e-12, "rated flow at the override");
        let mirror = p.flows(
            &TwoLineState {
                p_a_pa: 2e6,
                p_b_pa: 2e6 + 4.6e7,
                ..Default::default()
            },
            0.0,
            1.0,
            0.0,
            0.0,
        );
        assert!((mirror.relief + 1e-3).abs() < 1e-12, "B to A");
    }

    #[test]
    fn check_valves_feed_the_line_below_charge_pressure() {
        let p = params();
        let x = TwoLineState {
            p_a_pa: 1.5e6,
            p_b_pa: 3e7,
            ..Default::default()
        };
        let q = p.flows(&x, 0.0, 1.0, 0.0, 0.0);
        assert!(
            (q.charge_a - 5e-4).abs() < 1e-15,
            "limited by the charge pump"
        );
        assert_eq!(q.charge_b, 0.0);
        let near = p.flows(&TwoLineState { p_a_pa: 1.9e6, ..x }, 0.0, 1.0, 0.0, 0.0);
        assert!((near.charge_a - 1e-4).abs() < 1e-15);
    }

    #[test]
    fn entrained_air_softens_the_oil_at_low_pressure_only() {
        let mut p = params();
        p.air_fraction = 0.01;
        let low = p.bulk_modulus(1e9, 2e6);
        let high = p.bulk_modulus(1e9, 3e7);
        assert!(low < 0.8e9, "{low}"); // 1 % air at 1 bar: β/β_eff = 1.39 at 21 bar abs
        assert!(high > 0.95e9 && high < 1e9, "{high}");
        p.air_fraction = 0.0;
        assert_eq!(p.bulk_modulus(1e9, 2e6), 1e9);
    }

    #[test]
    fn vapour_floor_stops_a_falling_pressure() {
        let p = params();
        let x = TwoLineState {
            p_a_pa: -0.9e5,
            p_b_pa: 1e7,
            omega_m_rad_s: 100.0,
            ..Default::default()
        };
        let q = p.flows(&x, 0.0, 1.0, 0.0, 0.0);
        assert!(q.into_a() < 0.0);
        assert_eq!(p.pressure_rates(&x, &q).0, 0.0);
    }
}
