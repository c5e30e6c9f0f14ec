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
//!
//! [`jacobians`] gives the exact Jacobians of this right-hand side ([`rate`],
//! with the actuators of eq. 13–14) at a [`TwoLinePoint`]: the two-line
//! counterpart of [`crate::model::jacobians`].

use crate::model::{
    actuator_rate, disturbance_torque, disturbance_torque_and_slope, held, ExtraDisturbance,
};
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

    /// (ṗ_A, ṗ_B, ω̇_M) at state `x` under the tilt angles, the pump speed
    /// and the disturbances `extra` (its cross-port leakage as q_x, its load
    /// torque, a locked shaft: ω̇_M = 0): the flows ([`Self::flows`]) through
    /// the vapour floor ([`Self::pressure_rates`]) and [`Self::omega_rate`].
    /// The simulated truth integrates exactly this.
    pub fn hydro_mech_rate(
        &self,
        x: &TwoLineState,
        alpha_p: f64,
        alpha_m: f64,
        pump_speed_rad_s: f64,
        extra: &ExtraDisturbance,
    ) -> (f64, f64, f64) {
        let q = self.flows(
            x,
            alpha_p,
            alpha_m,
            pump_speed_rad_s,
            extra.cross_leakage_m3_per_s_pa,
        );
        let (pa_dot, pb_dot) = self.pressure_rates(x, &q);
        let omega_dot = if extra.shaft_locked {
            0.0
        } else {
            self.omega_rate(x, alpha_m, extra.load_torque_nm)
        };
        (pa_dot, pb_dot, omega_dot)
    }

    /// dṼ_P/dα̃_P of eq. 1, m³/rad: Ṽ_P α_P,max (1 + tan²(α_P,max α̃_P))/tan(α_P,max).
    pub fn pump_displacement_slope(&self, alpha_p: f64) -> f64 {
        let a = self.pump_max_angle_rad;
        let t = libm::tan(a * alpha_p);
        self.base.pump_displacement_m3_per_rad * a * (1.0 + t * t) / libm::tan(a)
    }

    /// dṼ_M/dα̃_M of eq. 3, m³/rad: Ṽ_M α_M,max cos(α_M,max α̃_M)/sin(α_M,max).
    pub fn motor_displacement_slope(&self, alpha_m: f64) -> f64 {
        let a = self.motor_max_angle_rad;
        self.base.motor_displacement_m3_per_rad * a * libm::cos(a * alpha_m) / libm::sin(a)
    }

    /// A line's capacitance C(p) = V/β(p) and its slope dC/dp, (m³/Pa,
    /// m³/Pa²), for the volume `volume_m3` and the oil's `beta_pa`. With
    /// entrained air C(p) = V/β + V x (p_0/p_abs)^{1/κ}/(κ p_abs), so
    /// dC/dp = −(1 + 1/κ) (C − V/β)/p_abs; without air, or where p_abs is
    /// held at its floor of 1 Pa, the slope is 0.
    pub fn capacitance_and_slope(&self, volume_m3: f64, beta_pa: f64, p_pa: f64) -> (f64, f64) {
        let c = volume_m3 / self.bulk_modulus(beta_pa, p_pa);
        let p_abs = p_pa + ATMOSPHERE_PA;
        if self.air_fraction <= 0.0 || p_abs <= 1.0 {
            return (c, 0.0);
        }
        let air = self.air_fraction * libm::pow(ATMOSPHERE_PA / p_abs, 1.0 / AIR_POLYTROPIC);
        let air_part = volume_m3 * air / (AIR_POLYTROPIC * p_abs);
        (c, -(1.0 + 1.0 / AIR_POLYTROPIC) * air_part / p_abs)
    }

    /// dq_ck/dp_k of the charge check valve, m³/(s·Pa): −G_cv while it is
    /// open and the charge pump not at its limit, else 0 (at p_k = p_c the
    /// side below, open; at G_cv (p_c − p_k) = Q_c the limited side).
    fn charge_slope(&self, p_pa: f64) -> f64 {
        let deficit = self.base.charge_pressure_pa - p_pa;
        let g = self.check_valve_conductance_m3_per_s_pa;
        if deficit >= 0.0 && g * deficit < self.charge_flow_m3_s {
            -g
        } else {
            0.0
        }
    }

    /// d(q_rAB − q_rBA)/dΔp of the relief valves, m³/(s·Pa): Q_r/Δp_o
    /// beyond the setting, 0 within it (closed at |Δp| = p_r).
    fn relief_slope(&self, dp_pa: f64) -> f64 {
        if dp_pa.abs() > self.relief_pa {
            self.relief_rated_flow_m3_s / self.relief_override_pa
        } else {
            0.0
        }
    }
}

/// An operating point of the two-line plant (the actuators, the line
/// pressures and the motor speed, the pump speed and the valve commands), SI.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwoLinePoint {
    /// α̃_P.
    pub alpha_p: f64,
    /// α̃_M.
    pub alpha_m: f64,
    /// p_A (gauge), Pa.
    pub p_a_pa: f64,
    /// p_B (gauge), Pa.
    pub p_b_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// ω_P, rad/s (held: a parameter of the linearisation).
    pub pump_speed_rad_s: f64,
    /// u_P: with α̃_P at a stop, whether the actuator is held there.
    pub u_p: f64,
    /// u_M: likewise for α̃_M.
    pub u_m: f64,
}

impl TwoLinePoint {
    /// The plant's integrated state at the point (θ_M = 0: nothing depends on it).
    pub fn line_state(&self) -> TwoLineState {
        TwoLineState {
            p_a_pa: self.p_a_pa,
            p_b_pa: self.p_b_pa,
            omega_m_rad_s: self.omega_m_rad_s,
            theta_m_rad: 0.0,
        }
    }
}

/// The number of states of [`TwoLineJacobians`]: [α̃_P, α̃_M, p_A, p_B, ω_M].
pub const LINEAR_STATES: usize = 5;

/// The Jacobians of the two-line plant at an operating point: ẋ = f(x, u)
/// ([`rate`]) with the state x = [α̃_P, α̃_M, p_A (Pa), p_B (Pa), ω_M (rad/s)]
/// and the input u = [u_P, u_M]; `a` = ∂f/∂x, `b` = ∂f/∂u. θ_M, which no
/// rate depends on, is left out, and the pump speed ω_P is held, as in
/// [`crate::model::Jacobians`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TwoLineJacobians {
    /// ∂f/∂x, rows and columns in the order of the state.
    pub a: [[f64; LINEAR_STATES]; LINEAR_STATES],
    /// ∂f/∂u, rows in the order of the state, columns [u_P, u_M].
    pub b: [[f64; 2]; LINEAR_STATES],
}

/// f(x, u) of [`TwoLineJacobians`] at `x`: the actuators T α̇ + α = u of
/// eq. 13–14 as their limited integrators (0 for one held at its stop),
/// then [`TwoLineParams::hydro_mech_rate`] — the same right-hand side the
/// simulated truth integrates. Units: 1/s, 1/s, Pa/s, Pa/s, rad/s².
pub fn rate(p: &TwoLineParams, x: &TwoLinePoint, extra: &ExtraDisturbance) -> [f64; LINEAR_STATES] {
    let b = &p.base;
    let (pa_dot, pb_dot, omega_dot) = p.hydro_mech_rate(
        &x.line_state(),
        x.alpha_p,
        x.alpha_m,
        x.pump_speed_rad_s,
        extra,
    );
    [
        actuator_rate(x.alpha_p, x.u_p, -1.0, b.pump_time_constant_s),
        actuator_rate(
            x.alpha_m,
            x.u_m,
            b.motor_min_displacement,
            b.motor_time_constant_s,
        ),
        pa_dot,
        pb_dot,
        omega_dot,
    ]
}

/// The exact Jacobians of the two-line plant ([`TwoLineJacobians`], of
/// [`rate`]) at `x` under the disturbances `extra`, from the analytic
/// slopes of every flow:
///
/// * ∂ṗ_k/∂z = (∂Q_k/∂z)/C_k, and ∂ṗ_k/∂p_k = (∂Q_k/∂p_k − ṗ_k dC_k/dp_k)/C_k
///   with Q_k the net flow into line k (the balances of the module
///   documentation) and C_k(p_k) with its slope
///   ([`TwoLineParams::capacitance_and_slope`]);
/// * q_P, q_M through dṼ_P/dα̃_P, dṼ_M/dα̃_M (eq. 1, 3); the leakage
///   (eq. 7–9), the extra cross-port leakage, the check valves, the
///   flushing valve with its shuttle (tanh over [`SHUTTLE_BAND_PA`]) and
///   the relief valves;
/// * ω̇_M (eq. 15 with Ṽ_M(α̃_M)) with ∂τ_U/∂ω_M of
///   [`disturbance_torque_and_slope`].
///
/// Where the right-hand side has a kink, the slope is one-sided, from the
/// side named here (the tests difference it from that side) —
///
/// * an actuator held at its stop (at it, the command at or beyond it): no
///   dynamics, its row is zero (the outer side, as eq. 16's);
/// * a relief valve exactly at its setting |Δp| = p_r: closed (slope 0, the
///   side within the setting);
/// * a line exactly at p_c (where the control-oriented model's low line
///   sits): the side below, where the two-line plant's low line sits — its
///   check valve open (slope −G_cv), the flushing valve closed; the charge
///   pump exactly at its limit G_cv (p_c − p_k) = Q_c: limited (slope 0);
/// * a line at or below the vapour floor p_v whose rate would be negative:
///   held, its row is zero (the floored side); with a rate ≥ 0 the free one;
/// * a locked shaft (`extra.shaft_locked`): the row of ω_M is zero.
pub fn jacobians(
    p: &TwoLineParams,
    x: &TwoLinePoint,
    extra: &ExtraDisturbance,
) -> TwoLineJacobians {
    const AP: usize = 0;
    const AM: usize = 1;
    const PA: usize = 2;
    const PB: usize = 3;
    const W: usize = 4;
    let base = &p.base;
    let mut a = [[0.0; LINEAR_STATES]; LINEAR_STATES];
    let mut b = [[0.0; 2]; LINEAR_STATES];
    if !held(x.alpha_p, x.u_p, -1.0, 1.0) {
        a[AP][AP] = -1.0 / base.pump_time_constant_s;
        b[AP][0] = 1.0 / base.pump_time_constant_s;
    }
    if !held(x.alpha_m, x.u_m, base.motor_min_displacement, 1.0) {
        a[AM][AM] = -1.0 / base.motor_time_constant_s;
        b[AM][1] = 1.0 / base.motor_time_constant_s;
    }

    let s = x.line_state();
    let dp = x.p_a_pa - x.p_b_pa;
    let pc = base.charge_pressure_pa;
    let q = p.flows(
        &s,
        x.alpha_p,
        x.alpha_m,
        x.pump_speed_rad_s,
        extra.cross_leakage_m3_per_s_pa,
    );
    let vm = p.motor_displacement(x.alpha_m);
    let dq_pump = p.pump_displacement_slope(x.alpha_p) * x.pump_speed_rad_s;
    let dq_motor = p.motor_displacement_slope(x.alpha_m) * x.omega_m_rad_s;
    // the lines' couplings through Δp: internal and extra leakage, relief
    let k_cross =
        base.internal_leakage_m3_per_s_pa + extra.cross_leakage_m3_per_s_pa + p.relief_slope(dp);
    // the flushing valve: q_fA = w(Δp) G_f max(p_A − p_c, 0), q_fB = (1 − w) G_f max(p_B − p_c, 0)
    // with the shuttle's w = (1 − tanh(Δp/band))/2
    let g_f = p.flushing_conductance_m3_per_s_pa;
    let shuttle = libm::tanh(dp / SHUTTLE_BAND_PA);
    let to_a = 0.5 * (1.0 - shuttle);
    let dto_a = -0.5 * (1.0 - shuttle * shuttle) / SHUTTLE_BAND_PA;
    let open = |p_line: f64| if p_line > pc { g_f } else { 0.0 };
    let (drain_a, drain_b) = (
        g_f * libm::fmax(x.p_a_pa - pc, 0.0),
        g_f * libm::fmax(x.p_b_pa - pc, 0.0),
    );
    let dfa_dpa = dto_a * drain_a + to_a * open(x.p_a_pa);
    let dfa_dpb = -dto_a * drain_a;
    let dfb_dpa = -dto_a * drain_b;
    let dfb_dpb = dto_a * drain_b + (1.0 - to_a) * open(x.p_b_pa);
    // ∂Q_A/∂x and ∂Q_B/∂x (α̃_P, α̃_M, p_A, p_B, ω_M)
    let dqa = [
        dq_pump,
        -dq_motor,
        -k_cross - base.external_leakage_a_m3_per_s_pa + p.charge_slope(x.p_a_pa) - dfa_dpa,
        k_cross - dfa_dpb,
        -vm,
    ];
    let dqb = [
        -dq_pump,
        dq_motor,
        k_cross - dfb_dpa,
        -k_cross - base.external_leakage_b_m3_per_s_pa + p.charge_slope(x.p_b_pa) - dfb_dpb,
        vm,
    ];
    for (row, dq, net, p_line, volume, beta) in [
        (
            PA,
            dqa,
            q.into_a(),
            x.p_a_pa,
            p.volume_a_m3,
            p.bulk_modulus_a_pa,
        ),
        (
            PB,
            dqb,
            q.into_b(),
            x.p_b_pa,
            p.volume_b_m3,
            p.bulk_modulus_b_pa,
        ),
    ] {
        let (c, dc) = p.capacitance_and_slope(volume, beta, p_line);
        let rate = net / c;
        if p_line <= p.vapour_pa && rate < 0.0 {
            continue; // held at the vapour floor
        }
        for (k, d) in dq.iter().enumerate() {
            a[row][k] = d / c;
        }
        a[row][row] = (dq[row] - rate * dc) / c;
    }

    if !extra.shaft_locked {
        let j = base.inertia_kg_m2;
        let (_, tau_slope) = disturbance_torque_and_slope(base, x.omega_m_rad_s);
        a[W][AM] = p.motor_displacement_slope(x.alpha_m) * dp / j;
        a[W][PA] = vm / j;
        a[W][PB] = -vm / j;
        a[W][W] = -(base.damping_nm_s_per_rad + tau_slope) / j;
    }
    TwoLineJacobians { a, b }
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

    /// How a column of the Jacobian is differenced: centrally where the
    /// right-hand side is smooth, one-sided (the side [`jacobians`]
    /// documents) at a kink.
    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Side {
        Central,
        Forward,
        Backward,
    }
    use Side::{Backward, Central, Forward};

    /// The point as the state vector [α̃_P, α̃_M, p_A, p_B, ω_M] and back.
    fn with_state(x: &TwoLinePoint, v: [f64; 5]) -> TwoLinePoint {
        TwoLinePoint {
            alpha_p: v[0],
            alpha_m: v[1],
            p_a_pa: v[2],
            p_b_pa: v[3],
            omega_m_rad_s: v[4],
            ..*x
        }
    }

    fn state_of(x: &TwoLinePoint) -> [f64; 5] {
        [x.alpha_p, x.alpha_m, x.p_a_pa, x.p_b_pa, x.omega_m_rad_s]
    }

    /// Checks A and B of [`jacobians`] against differences of [`rate`] at
    /// `x`, each column of A differenced as `sides` says (B centrally), in
    /// units scaled to order one (α̃: 1, p: 10⁷ Pa, ω: 10 rad/s).
    fn check(p: &TwoLineParams, x: &TwoLinePoint, extra: &ExtraDisturbance, sides: [Side; 5]) {
        let scale = [1.0, 1.0, 1.0e7, 1.0e7, 10.0];
        let jac = jacobians(p, x, extra);
        let v = state_of(x);
        for k in 0..5 {
            let h = 1e-6 * scale[k];
            let (mut vp, mut vm) = (v, v);
            let mut span = 2.0 * h;
            match sides[k] {
                Central => {
                    vp[k] += h;
                    vm[k] -= h;
                }
                Forward => {
                    vp[k] += h;
                    span = h;
                }
                Backward => {
                    vm[k] -= h;
                    span = h;
                }
            }
            let fp = rate(p, &with_state(x, vp), extra);
            let fm = rate(p, &with_state(x, vm), extra);
            for i in 0..5 {
                let fd = (fp[i] - fm[i]) / span * scale[k] / scale[i];
                let exact = jac.a[i][k] * scale[k] / scale[i];
                let tol = 1e-5 * (exact.abs() + fd.abs()) + 1e-6;
                assert!(
                    (fd - exact).abs() <= tol,
                    "A[{i}][{k}] at {x:?}: exact {exact}, difference {fd} (scaled)"
                );
            }
        }
        for k in 0..2 {
            let h = 1e-6;
            let shifted = |d: f64| {
                let mut y = *x;
                if k == 0 {
                    y.u_p += d;
                } else {
                    y.u_m += d;
                }
                rate(p, &y, extra)
            };
            let (fp, fm) = (shifted(h), shifted(-h));
            for i in 0..5 {
                let fd = (fp[i] - fm[i]) / (2.0 * h) / scale[i];
                let exact = jac.b[i][k] / scale[i];
                assert!(
                    (fd - exact).abs() <= 1e-5 * (exact.abs() + fd.abs()) + 1e-6,
                    "B[{i}][{k}] at {x:?}: exact {exact}, difference {fd} (scaled)"
                );
            }
        }
    }

    /// The test plant with entrained air (the capacitance's slope) and
    /// every valve.
    fn airy() -> TwoLineParams {
        TwoLineParams {
            air_fraction: 0.01,
            ..params()
        }
    }

    fn point(alpha_p: f64, alpha_m: f64, p_a: f64, p_b: f64, omega: f64) -> TwoLinePoint {
        TwoLinePoint {
            alpha_p,
            alpha_m,
            p_a_pa: p_a,
            p_b_pa: p_b,
            omega_m_rad_s: omega,
            pump_speed_rad_s: 200.0,
            u_p: 0.5,
            u_m: 0.6,
        }
    }

    const ALL_CENTRAL: [Side; 5] = [Central; 5];

    #[test]
    fn the_jacobians_are_the_differences_of_the_rate_where_it_is_smooth() {
        let p = airy();
        let pc = p.base.charge_pressure_pa;
        let leak = ExtraDisturbance {
            cross_leakage_m3_per_s_pa: 2e-12,
            load_torque_nm: 30.0,
            shaft_locked: false,
            engine_load_torque_nm: 0.0,
        };
        for (x, extra) in [
            // driving: A high, B a little below p_c (its check valve open)
            (point(0.4, 0.7, 2.5e7, pc - 1e5, 40.0), leak),
            // both lines near p_c within the shuttle's band (both flushing
            // terms and the shuttle's slope), the shaft near rest (the
            // friction's steep slope)
            (point(0.05, 0.9, pc + 2e4, pc + 5e4, 0.02), leak),
            // reversing: B high, A far below p_c (the charge pump at its limit)
            (
                point(-0.6, 0.5, pc - 1e6, 3e7, -25.0),
                ExtraDisturbance::default(),
            ),
        ] {
            check(&p, &x, &extra, ALL_CENTRAL);
        }
    }

    #[test]
    fn the_jacobians_hold_with_a_relief_valve_open() {
        let p = airy();
        let pc = p.base.charge_pressure_pa;
        // A → B over its setting (the low line drained by the flushing valve)
        let x = point(0.8, 0.4, pc + 3e4 + p.relief_pa + 5e5, pc + 3e4, 30.0);
        check(&p, &x, &ExtraDisturbance::default(), ALL_CENTRAL);
        assert!(p.flows(&x.line_state(), 0.8, 0.4, 200.0, 0.0).relief > 0.0);
        let j = jacobians(&p, &x, &ExtraDisturbance::default());
        let closed = jacobians(
            &p,
            &point(0.8, 0.4, pc + 2e7, pc + 3e4, 30.0),
            &Default::default(),
        );
        // the valve's conductance dominates ∂ṗ_A/∂p_A
        assert!(
            j.a[2][2] < 10.0 * closed.a[2][2],
            "{} vs {}",
            j.a[2][2],
            closed.a[2][2]
        );
        // B → A
        let x = point(-0.8, 0.4, pc - 1e4, pc + p.relief_pa + 1e6, -30.0);
        check(&p, &x, &ExtraDisturbance::default(), ALL_CENTRAL);
    }

    #[test]
    fn at_the_relief_setting_the_valve_is_taken_closed() {
        let p = params();
        let pc = p.base.charge_pressure_pa;
        let x = point(0.8, 0.4, pc - 1e4 + p.relief_pa, pc - 1e4, 30.0);
        // Δp falls below the setting with p_A falling or p_B rising
        check(
            &p,
            &x,
            &ExtraDisturbance::default(),
            [Central, Central, Backward, Forward, Central],
        );
    }

    #[test]
    fn at_the_charge_pressure_the_side_below_is_taken() {
        let p = airy();
        let pc = p.base.charge_pressure_pa;
        // the low line exactly at p_c, as the control-oriented model splits Δp
        let x = point(0.4, 0.7, pc + 2e7, pc, 40.0);
        check(
            &p,
            &x,
            &ExtraDisturbance::default(),
            [Central, Central, Central, Backward, Central],
        );
        let j = jacobians(&p, &x, &ExtraDisturbance::default());
        let below = jacobians(
            &p,
            &TwoLinePoint {
                p_b_pa: pc - 1e3,
                ..x
            },
            &Default::default(),
        );
        assert!((j.a[3][3] - below.a[3][3]).abs() < 1e-3 * below.a[3][3].abs());
    }

    #[test]
    fn an_actuator_held_at_its_stop_has_a_zero_row() {
        let p = airy();
        let pc = p.base.charge_pressure_pa;
        let x = TwoLinePoint {
            u_p: 1.3,
            u_m: 0.1,
            ..point(1.0, p.base.motor_min_displacement, 3e7, pc - 2e4, 60.0)
        };
        let j = jacobians(&p, &x, &ExtraDisturbance::default());
        assert_eq!((j.a[0], j.b[0]), ([0.0; 5], [0.0; 2]));
        assert_eq!((j.a[1], j.b[1]), ([0.0; 5], [0.0; 2]));
        // the stops' own columns differenced on their outer sides
        check(
            &p,
            &x,
            &ExtraDisturbance::default(),
            [Forward, Backward, Central, Central, Central],
        );
        // the command turned back: the actuator moves again
        let free = jacobians(&p, &TwoLinePoint { u_p: 0.9, ..x }, &Default::default());
        assert!(free.a[0][0] < 0.0 && free.b[0][0] > 0.0);
        check(
            &p,
            &TwoLinePoint { u_p: 0.9, ..x },
            &ExtraDisturbance::default(),
            [Backward, Backward, Central, Central, Central],
        );
    }

    #[test]
    fn a_line_held_at_the_vapour_floor_and_a_locked_shaft_have_zero_rows() {
        let p = params();
        // the motor draws line A down to p_v with the pump at neutral
        let x = TwoLinePoint {
            u_p: 0.0,
            ..point(0.0, 1.0, p.vapour_pa, 1e7, 100.0)
        };
        assert!(rate(&p, &TwoLinePoint { p_a_pa: 1e5, ..x }, &Default::default())[2] < 0.0);
        let j = jacobians(&p, &x, &ExtraDisturbance::default());
        assert_eq!(j.a[2], [0.0; 5]);
        assert!(j.a[3][3] < 0.0);
        check(
            &p,
            &x,
            &ExtraDisturbance::default(),
            [Central, Central, Backward, Central, Central],
        );
        let locked = ExtraDisturbance {
            shaft_locked: true,
            ..Default::default()
        };
        let y = point(0.4, 0.7, 2e7, 1.95e6, 0.0);
        let j = jacobians(&p, &y, &locked);
        assert_eq!(j.a[4], [0.0; 5]);
        check(&p, &y, &locked, ALL_CENTRAL);
    }

    #[test]
    fn rate_is_what_the_flows_give() {
        // the rate differenced above is the plant's: its flows through the
        // vapour floor and the motor's torque balance
        let p = airy();
        let x = point(0.4, 0.7, 2.5e7, 1.9e6, 40.0);
        let q = p.flows(&x.line_state(), 0.4, 0.7, 200.0, 0.0);
        let (pa, pb) = p.pressure_rates(&x.line_state(), &q);
        let f = rate(&p, &x, &ExtraDisturbance::default());
        assert_eq!([f[2], f[3]], [pa, pb]);
        assert_eq!(f[4], p.omega_rate(&x.line_state(), 0.7, 0.0));
        assert_eq!(f[0], (0.5 - 0.4) / p.base.pump_time_constant_s);
    }
}
