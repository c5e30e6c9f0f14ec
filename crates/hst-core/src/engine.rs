//! A governed diesel engine driving the pump, instead of a fixed pump speed.
//!
//! J_E ω̇_P = τ_E(ω_P) − τ_P,  τ_P = Ṽ_P(α̃_P)(p_A − p_B) the pump's torque
//! (plus whatever else the engine drives at the pump shaft: the simulation
//! adds the working hydraulics' torque, `ExtraDisturbance::engine_load_torque_nm`).
//!
//! The all-speed governor with droop asks for no torque at high idle ω_hi
//! and for the full-load torque at ω_hi (1 − δ), linearly in between; the
//! engine delivers that, at most its full-load torque τ_max(ω_P) (a
//! piecewise-linear curve over speed, held flat beyond its ends):
//!
//! τ_E = clamp(τ_max(ω_P) (ω_hi − ω_P)/(δ ω_hi), −τ_d, τ_max(ω_P))
//!
//! So the engine speed drops along the droop line as the transmission asks
//! for torque, and collapses below it when it asks for more than the
//! full-load curve gives. Above high idle the fuel is cut and the engine's
//! drag τ_d (friction and pumping losses) brakes it: a hydrostatic drive
//! that brakes the vehicle drives the pump as a motor, and what the drag
//! cannot take speeds the engine up. Below its stall speed the engine has
//! stalled: only the drag acts.

/// Largest number of points of the full-load curve.
pub const MAX_CURVE_POINTS: usize = 16;

/// Parameters of the governed engine, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineParams {
    /// J_E: inertia of engine and pump at the pump shaft, kg·m².
    pub inertia_kg_m2: f64,
    /// ω_hi: high-idle speed, rad/s.
    pub high_idle_rad_s: f64,
    /// δ: governor droop (0.08 = 8 %).
    pub droop: f64,
    /// τ_d: drag torque of the engine without fuel, N·m.
    pub drag_torque_nm: f64,
    /// ω_stall: below it the engine has stalled: no fuel is burnt, it
    /// gives only −τ_d (and does not turn backwards: the simulation holds
    /// ω_P ≥ 0), rad/s. Turned above it by the pump (as a motor) it fires
    /// again.
    pub stall_speed_rad_s: f64,
    /// Full-load curve points (ω rad/s, τ N·m), ascending in speed; the first
    /// `curve_len` are used.
    pub full_load: [(f64, f64); MAX_CURVE_POINTS],
    /// Number of used points.
    pub curve_len: usize,
}

impl EngineParams {
    /// τ_max(ω): the full-load torque, N·m.
    pub fn full_load_torque(&self, omega: f64) -> f64 {
        let pts = &self.full_load[..self.curve_len.min(MAX_CURVE_POINTS)];
        match pts {
            [] => 0.0,
            [first, ..] if omega <= first.0 => first.1,
            [.., last] if omega >= last.0 => last.1,
            _ => {
                let mut out = pts[0].1;
                for w in pts.windows(2) {
                    if omega >= w[0].0 && omega <= w[1].0 {
                        out = w[0].1 + (w[1].1 - w[0].1) * (omega - w[0].0) / (w[1].0 - w[0].0);
                        break;
                    }
                }
                out
            }
        }
    }

    /// τ_E(ω): the governed engine torque, N·m; −τ_d below the stall speed.
    pub fn torque(&self, omega: f64) -> f64 {
        if omega < self.stall_speed_rad_s {
            return -self.drag_torque_nm;
        }
        let full = self.full_load_torque(omega);
        let demand = full * (self.high_idle_rad_s - omega) / (self.droop * self.high_idle_rad_s);
        crate::math::clamp(demand, -self.drag_torque_nm, full)
    }

    /// ω̇_P under a pump torque, rad/s².
    pub fn speed_rate(&self, omega: f64, pump_torque_nm: f64) -> f64 {
        (self.torque(omega) - pump_torque_nm) / self.inertia_kg_m2
    }

    /// The steady speed at a pump torque (bisection on the droop line), rad/s.
    pub fn steady_speed(&self, pump_torque_nm: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, self.high_idle_rad_s);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if self.torque(mid) > pump_torque_nm {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn engine() -> EngineParams {
        let rpm = |n: f64| n * core::f64::consts::TAU / 60.0;
        let mut full_load = [(0.0, 0.0); MAX_CURVE_POINTS];
        full_load[..4].copy_from_slice(&[
            (rpm(1000.0), 300.0),
            (rpm(1400.0), 420.0),
            (rpm(1800.0), 400.0),
            (rpm(2200.0), 330.0),
        ]);
        EngineParams {
            inertia_kg_m2: 1.5,
            high_idle_rad_s: rpm(2100.0),
            droop: 0.1,
            drag_torque_nm: 40.0,
            stall_speed_rad_s: 500.0 * core::f64::consts::TAU / 60.0,
            full_load,
            curve_len: 4,
        }
    }

    #[test]
    fn governor_droops_from_high_idle_to_full_load() {
        let e = engine();
        let hi = e.high_idle_rad_s;
        assert_eq!(e.torque(hi), 0.0);
        assert!(e.torque(hi * 1.002) < 0.0, "engine braking above high idle");
        assert_eq!(e.torque(hi * 1.5), -40.0);
        let at_full = hi * 0.9;
        assert!((e.torque(at_full) - e.full_load_torque(at_full)).abs() < 1e-9);
        assert!(e.torque(hi * 0.95) > 0.4 * e.full_load_torque(hi * 0.95));
        // below the droop line the full-load curve limits
        assert_eq!(e.torque(hi * 0.7), e.full_load_torque(hi * 0.7));
    }

    #[test]
    fn speed_drops_with_load_along_the_droop_line() {
        let e = engine();
        let light = e.steady_speed(50.0);
        let heavy = e.steady_speed(300.0);
        assert!(
            light > heavy && heavy > 0.9 * e.high_idle_rad_s,
            "{light} {heavy}"
        );
        assert!((e.torque(heavy) - 300.0).abs() < 1e-6);
    }

    #[test]
    fn a_stalled_engine_gives_only_its_drag() {
        let e = engine();
        let w = e.stall_speed_rad_s;
        assert_eq!(e.torque(0.999 * w), -e.drag_torque_nm);
        assert_eq!(e.torque(0.0), -e.drag_torque_nm);
        assert!(e.torque(1.001 * w) > 0.0);
    }
}
