//! The control-oriented model of the drive train (paper eq. 5–16).
//!
//! The actuator states α̃_P, α̃_M are integrated in closed form per sample by
//! [`crate::actuator`]; this module gives the remaining states' right-hand
//! sides — the pressure difference Δp (eq. 11) and the motor speed ω_M
//! (eq. 15) — together with the disturbances q_U (eq. 12) and τ_U (eq. 15).

use crate::params::DriveParams;

/// Line pressures (p_A, p_B) of a closed circuit whose low-pressure line is
/// held at the charge pressure p_c: for Δp ≥ 0 line A is the high-pressure
/// line, p_A = p_c + Δp and p_B = p_c; for Δp < 0 the roles swap.
#[inline]
pub fn line_pressures(dp_pa: f64, charge_pressure_pa: f64) -> (f64, f64) {
    if dp_pa >= 0.0 {
        (charge_pressure_pa + dp_pa, charge_pressure_pa)
    } else {
        (charge_pressure_pa, charge_pressure_pa - dp_pa)
    }
}

/// Lumped leakage flow q_U = 2 k_IL Δp + k_ELA p_A − k_ELB p_B (eq. 12), m³/s.
#[inline]
pub fn leakage_flow(p: &DriveParams, dp_pa: f64) -> f64 {
    let (pa, pb) = line_pressures(dp_pa, p.charge_pressure_pa);
    2.0 * p.internal_leakage_m3_per_s_pa * dp_pa + p.external_leakage_a_m3_per_s_pa * pa
        - p.external_leakage_b_m3_per_s_pa * pb
}

/// ∂q_U/∂Δp of eq. 12, m³/(s·Pa): 2 k_IL + k_ELA while line A is the high
/// line (Δp ≥ 0, p_B held at p_c), 2 k_IL + k_ELB while it is B.
#[inline]
pub fn leakage_flow_slope(p: &DriveParams, dp_pa: f64) -> f64 {
    let external = if dp_pa >= 0.0 {
        p.external_leakage_a_m3_per_s_pa
    } else {
        p.external_leakage_b_m3_per_s_pa
    };
    2.0 * p.internal_leakage_m3_per_s_pa + external
}

/// Lumped disturbance torque at the motor shaft (eq. 15), N·m:
/// τ_U = τ_Mf tanh(ω_M/ε) + τ_gf tanh(ω_M/(i_g ε)) + τ_L/(i_a i_g).
#[inline]
pub fn disturbance_torque(p: &DriveParams, omega_m_rad_s: f64) -> f64 {
    // the slope is not used: the compiler drops its arithmetic
    disturbance_torque_and_slope(p, omega_m_rad_s).0
}

/// τ_U of eq. 15 and its slope ∂τ_U/∂ω_M, (N·m, N·m·s/rad):
/// ∂τ_U/∂ω_M = (τ_Mf/ε)(1 − tanh²(ω_M/ε)) + (τ_gf/(i_g ε))(1 − tanh²(ω_M/(i_g ε))),
/// the friction's breakaway (largest at rest: τ_Mf/ε + τ_gf/(i_g ε)).
#[inline]
pub fn disturbance_torque_and_slope(p: &DriveParams, omega_m_rad_s: f64) -> (f64, f64) {
    let eps = p.friction_smoothing_rad_s;
    let motor = smooth_sign(omega_m_rad_s / eps);
    let gearbox = smooth_sign(omega_m_rad_s / (p.gearbox_ratio * eps));
    (
        p.motor_friction_nm * motor + p.gearbox_friction_nm * gearbox + p.load_torque_nm,
        p.motor_friction_nm / eps * (1.0 - motor * motor)
            + p.gearbox_friction_nm / (p.gearbox_ratio * eps) * (1.0 - gearbox * gearbox),
    )
}

/// tanh(x), exactly ±1 in f64 for |x| > 19.1 (1 − tanh(19.1) < 2⁻⁵⁴): the
/// friction of a turning shaft costs no transcendental function.
#[inline]
fn smooth_sign(x: f64) -> f64 {
    if x > 19.1 {
        1.0
    } else if x < -19.1 {
        -1.0
    } else {
        libm::tanh(x)
    }
}

/// Δṗ of eq. 11 for a given lumped leakage q_U, Pa/s:
/// Δṗ = (2/C_H)(Ṽ_P α̃_P ω_P − Ṽ_M α̃_M ω_M) − q_U/C_H.
#[inline]
pub fn dp_rate(
    p: &DriveParams,
    alpha_p: f64,
    alpha_m: f64,
    pump_speed_rad_s: f64,
    omega_m_rad_s: f64,
    q_u_m3_s: f64,
) -> f64 {
    (2.0 * (p.pump_displacement_m3_per_rad * alpha_p * pump_speed_rad_s
        - p.motor_displacement_m3_per_rad * alpha_m * omega_m_rad_s)
        - q_u_m3_s)
        / p.capacitance_m3_per_pa
}

/// ω̇_M of eq. 15 for a given lumped disturbance torque τ_U, rad/s²:
/// J_V ω̇_M = Ṽ_M Δp α̃_M − d_V ω_M − τ_U.
#[inline]
pub fn omega_rate(
    p: &DriveParams,
    alpha_m: f64,
    dp_pa: f64,
    omega_m_rad_s: f64,
    tau_u_nm: f64,
) -> f64 {
    (p.motor_displacement_m3_per_rad * dp_pa * alpha_m
        - p.damping_nm_s_per_rad * omega_m_rad_s
        - tau_u_nm)
        / p.inertia_kg_m2
}

/// Disturbances acting on the simulated plant beyond its parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ExtraDisturbance {
    /// Extra cross-port flow k·Δp from the high- to the low-pressure line
    /// (e.g. a relief valve that does not close), m³/(s·Pa). Like the internal
    /// leakage it enters q_U twice: q_U += 2 k Δp.
    pub cross_leakage_m3_per_s_pa: f64,
    /// Extra load torque at the motor shaft, N·m (adds to τ_U).
    pub load_torque_nm: f64,
    /// The motor shaft is blocked: ω̇_M = 0 (the simulation also holds ω_M = 0).
    pub shaft_locked: bool,
    /// Extra torque load on the engine at the pump shaft beyond the drive
    /// pump's own (the working hydraulics' pump on the same diesel), N·m:
    /// J_E ω̇_P = τ_E(ω_P) − τ_P − this ([`crate::engine`]). No term of the
    /// drive train's model: only a governed engine feels it.
    pub engine_load_torque_nm: f64,
}

/// State of the hydraulic-mechanical part that is integrated numerically.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HydroMechState {
    /// Δp = p_A − p_B, Pa.
    pub dp_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// Motor shaft angle θ_M (for the encoder), rad.
    pub theta_m_rad: f64,
}

impl HydroMechState {
    /// As an array for the integrators: [Δp, ω_M, θ_M].
    pub fn to_array(self) -> [f64; 3] {
        [self.dp_pa, self.omega_m_rad_s, self.theta_m_rad]
    }

    /// From the integrators' array [Δp, ω_M, θ_M].
    pub fn from_array(x: [f64; 3]) -> Self {
        Self {
            dp_pa: x[0],
            omega_m_rad_s: x[1],
            theta_m_rad: x[2],
        }
    }
}

/// The right-hand sides of the hydraulic-mechanical states (eq. 11, 15 and
/// θ̇_M = ω_M) for given tilt angles and pump speed: the rows 3–4 of eq. 16.
///
/// The tilt angles passed in are already within their stops (the limited
/// integrators of eq. 13–14 keep them there), so sat(·) of eq. 16 is the
/// identity here.
#[inline]
pub fn hydro_mech_rate(
    p: &DriveParams,
    extra: &ExtraDisturbance,
    alpha_p: f64,
    alpha_m: f64,
    pump_speed_rad_s: f64,
    x: &HydroMechState,
) -> HydroMechState {
    let q_u = leakage_flow(p, x.dp_pa) + 2.0 * extra.cross_leakage_m3_per_s_pa * x.dp_pa;
    let tau_u = disturbance_torque(p, x.omega_m_rad_s) + extra.load_torque_nm;
    HydroMechState {
        dp_pa: dp_rate(p, alpha_p, alpha_m, pump_speed_rad_s, x.omega_m_rad_s, q_u),
        omega_m_rad_s: if extra.shaft_locked {
            0.0
        } else {
            omega_rate(p, alpha_m, x.dp_pa, x.omega_m_rad_s, tau_u)
        },
        theta_m_rad: x.omega_m_rad_s,
    }
}

/// An operating point of eq. 16 (the actuators and the hydraulic-mechanical
/// states, the pump speed and the valve commands), SI.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OperatingPoint {
    /// α̃_P.
    pub alpha_p: f64,
    /// α̃_M.
    pub alpha_m: f64,
    /// Δp, Pa.
    pub dp_pa: f64,
    /// ω_M, rad/s.
    pub omega_m_rad_s: f64,
    /// ω_P, rad/s (held: a parameter of the linearisation).
    pub pump_speed_rad_s: f64,
    /// u_P: with α̃_P at a stop, whether the actuator is held there.
    pub u_p: f64,
    /// u_M: likewise for α̃_M.
    pub u_m: f64,
}

/// The Jacobians of eq. 16 at an operating point: ẋ = f(x, u) with the
/// state x = [α̃_P, α̃_M, Δp, ω_M] and the input u = [u_P, u_M]
/// (the actuators T α̇ + α = u of eq. 13–14, Δṗ of eq. 11 with q_U of
/// eq. 12, ω̇_M of eq. 15 with τ_U); `a` = ∂f/∂x, `b` = ∂f/∂u.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Jacobians {
    /// ∂f/∂x, rows and columns in the order of the state.
    pub a: [[f64; 4]; 4],
    /// ∂f/∂u, rows in the order of the state, columns [u_P, u_M].
    pub b: [[f64; 2]; 4],
}

/// Whether an actuator at `alpha` under `u` stays at a stop of
/// [min, max] (the limited integrator of eq. 13–14 holds it there).
pub(crate) fn held(alpha: f64, u: f64, min: f64, max: f64) -> bool {
    (alpha >= max && u >= max) || (alpha <= min && u <= min)
}

/// α̇ of an actuator (eq. 13–14, T α̇ + α = u) at `alpha` under `u` as its
/// limited integrator: 0 while it is held at a stop of [min, 1].
pub(crate) fn actuator_rate(alpha: f64, u: f64, min: f64, time_constant_s: f64) -> f64 {
    if held(alpha, u, min, 1.0) {
        0.0
    } else {
        (u - alpha) / time_constant_s
    }
}

/// f(x, u) of eq. 16 ([`Jacobians`]) at `x`: the actuators of eq. 13–14 as
/// their limited integrators (0 for one held at its stop), Δṗ of eq. 11
/// and ω̇_M of eq. 15 ([`hydro_mech_rate`], no extra disturbance). Units:
/// 1/s, 1/s, Pa/s, rad/s².
pub fn rate(p: &DriveParams, x: &OperatingPoint) -> [f64; 4] {
    let s = HydroMechState {
        dp_pa: x.dp_pa,
        omega_m_rad_s: x.omega_m_rad_s,
        theta_m_rad: 0.0,
    };
    let r = hydro_mech_rate(
        p,
        &ExtraDisturbance::default(),
        x.alpha_p,
        x.alpha_m,
        x.pump_speed_rad_s,
        &s,
    );
    [
        actuator_rate(x.alpha_p, x.u_p, -1.0, p.pump_time_constant_s),
        actuator_rate(
            x.alpha_m,
            x.u_m,
            p.motor_min_displacement,
            p.motor_time_constant_s,
        ),
        r.dp_pa,
        r.omega_m_rad_s,
    ]
}

/// The exact Jacobians of eq. 16 ([`Jacobians`]) at `x` for the model `p`,
/// with the analytic slopes of q_U ([`leakage_flow_slope`]: one-sided at
/// Δp = 0, line A taken as the high line) and τ_U
/// ([`disturbance_torque_and_slope`]). An actuator held at its stop
/// contributes no dynamics (its row is zero); time constants are > 0.
pub fn jacobians(p: &DriveParams, x: &OperatingPoint) -> Jacobians {
    let mut a = [[0.0; 4]; 4];
    let mut b = [[0.0; 2]; 4];
    if !held(x.alpha_p, x.u_p, -1.0, 1.0) {
        a[0][0] = -1.0 / p.pump_time_constant_s;
        b[0][0] = 1.0 / p.pump_time_constant_s;
    }
    if !held(x.alpha_m, x.u_m, p.motor_min_displacement, 1.0) {
        a[1][1] = -1.0 / p.motor_time_constant_s;
        b[1][1] = 1.0 / p.motor_time_constant_s;
    }
    let c = p.capacitance_m3_per_pa;
    let (vp, vm) = (
        p.pump_displacement_m3_per_rad,
        p.motor_displacement_m3_per_rad,
    );
    a[2][0] = 2.0 * vp * x.pump_speed_rad_s / c;
    a[2][1] = -2.0 * vm * x.omega_m_rad_s / c;
    a[2][2] = -leakage_flow_slope(p, x.dp_pa) / c;
    a[2][3] = -2.0 * vm * x.alpha_m / c;
    let j = p.inertia_kg_m2;
    let (_, tau_slope) = disturbance_torque_and_slope(p, x.omega_m_rad_s);
    a[3][1] = vm * x.dp_pa / j;
    a[3][2] = vm * x.alpha_m / j;
    a[3][3] = -(p.damping_nm_s_per_rad + tau_slope) / j;
    Jacobians { a, b }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_sign_is_tanh_to_the_last_bit() {
        for k in -4000..=4000 {
            let x = k as f64 * 0.01;
            assert_eq!(smooth_sign(x), libm::tanh(x), "x = {x}");
        }
    }

    /// f of eq. 16 as [`jacobians`] differentiates it, from the model's
    /// own functions.
    fn f(p: &DriveParams, x: &[f64; 4], u: &[f64; 2], pump_speed: f64) -> [f64; 4] {
        let s = HydroMechState {
            dp_pa: x[2],
            omega_m_rad_s: x[3],
            theta_m_rad: 0.0,
        };
        let r = hydro_mech_rate(p, &ExtraDisturbance::default(), x[0], x[1], pump_speed, &s);
        [
            (u[0] - x[0]) / p.pump_time_constant_s,
            (u[1] - x[1]) / p.motor_time_constant_s,
            r.dp_pa,
            r.omega_m_rad_s,
        ]
    }

    /// The operating point of state `x` and input `u` in the order of [`f`].
    fn point(x: &[f64; 4], u: &[f64; 2], pump_speed: f64) -> OperatingPoint {
        OperatingPoint {
            alpha_p: x[0],
            alpha_m: x[1],
            dp_pa: x[2],
            omega_m_rad_s: x[3],
            pump_speed_rad_s: pump_speed,
            u_p: u[0],
            u_m: u[1],
        }
    }

    #[test]
    fn the_jacobians_are_the_central_differences_of_the_model() {
        let p = DriveParams::REFERENCE;
        // turning and at rest (the friction's steep slope), Δp of both signs
        for (dp, w) in [(8.0e6, 40.0), (-3.0e6, 0.02), (1.5e7, -5.0)] {
            let x = [0.4, 0.7, dp, w];
            let u = [0.5, 0.6];
            let jac = jacobians(&p, &point(&x, &u, 200.0));
            let scale = [1.0, 1.0, 1.0e7, 10.0];
            for k in 0..4 {
                let h = 1e-6 * scale[k];
                let (mut xp, mut xm) = (x, x);
                xp[k] += h;
                xm[k] -= h;
                let (fp, fm) = (f(&p, &xp, &u, 200.0), f(&p, &xm, &u, 200.0));
                for i in 0..4 {
                    let fd = (fp[i] - fm[i]) / (2.0 * h);
                    let exact = jac.a[i][k];
                    let tol = 1e-6 * (exact.abs() + fd.abs()) + 1e-9;
                    assert!(
                        (fd - exact).abs() <= tol,
                        "A[{i}][{k}] at {x:?}: {exact} vs {fd}"
                    );
                }
            }
            for k in 0..2 {
                let (mut up, mut um) = (u, u);
                up[k] += 1e-6;
                um[k] -= 1e-6;
                let (fp, fm) = (f(&p, &x, &up, 200.0), f(&p, &x, &um, 200.0));
                for i in 0..4 {
                    let fd = (fp[i] - fm[i]) / 2e-6;
                    assert!(
                        (fd - jac.b[i][k]).abs() <= 1e-6 * fd.abs() + 1e-9,
                        "B[{i}][{k}]"
                    );
                }
            }
        }
    }

    #[test]
    fn rate_is_the_f_the_jacobians_differentiate() {
        let p = DriveParams::REFERENCE;
        let (x, u) = ([0.4, 0.7, 8.0e6, 40.0], [0.5, 0.6]);
        let op = point(&x, &u, 200.0);
        assert_eq!(rate(&p, &op), f(&p, &x, &u, 200.0));
        // held at its stop: no motion
        let held = OperatingPoint {
            alpha_p: 1.0,
            u_p: 1.2,
            ..op
        };
        assert_eq!(rate(&p, &held)[0], 0.0);
    }

    #[test]
    fn an_actuator_held_at_its_stop_has_no_dynamics() {
        let p = DriveParams::REFERENCE;
        let op = OperatingPoint {
            alpha_p: 1.0,
            alpha_m: 1.0,
            dp_pa: 1.0e7,
            omega_m_rad_s: 50.0,
            pump_speed_rad_s: 200.0,
            u_p: 1.0,
            u_m: 0.5,
        };
        let jac = jacobians(&p, &op);
        assert_eq!((jac.a[0][0], jac.b[0][0]), (0.0, 0.0));
        assert!(jac.a[1][1] < 0.0 && jac.b[1][1] > 0.0);
    }
}
