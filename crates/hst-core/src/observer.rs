//! The nonlinear reduced-order disturbance observer (paper eq. 37–42).
//!
//! The disturbances τ_S = [q_U, τ_U] are modelled as constants (eq. 37) and
//! estimated as τ̂_S = H y_m + z (eq. 38), y_m = [Δp, ω_M], with
//!
//! ż = −H ẏ_m(y_m, τ̂_S, α)                                        (41)
//!
//! where ẏ_m is the model of eq. 11 and 15 with the estimates in place of the
//! disturbances. The estimation error ε = τ_S − τ̂_S then obeys
//! ε̇ = diag(h₁/C_H, h₂/J_V) ε, so stability needs h₁ = −s_B1 C_H and
//! h₂ = −s_B2 J_V: both errors decay as e^{−s_B t}. (The paper prints
//! −h₁/C_H in eq. 42 and h₁ = +s_B1 C_H, which would make the leakage estimate
//! diverge; paper-notes §3. The test below decides.)
//!
//! Discretised with the controller's sample time by forward Euler on z.

use crate::model;
use crate::params::DriveParams;

/// Estimates of the lumped disturbances.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DisturbanceEstimate {
    /// q̂_U, m³/s.
    pub q_u_m3_s: f64,
    /// τ̂_U, N·m.
    pub tau_u_nm: f64,
}

/// Inputs of one observer update: the measured outputs y_m, the actuator
/// positions τ_M and the pump speed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObserverInput {
    /// Δp, Pa.
    pub dp_pa: f64,
    /// ω_M, rad/s (from the speed estimator).
    pub omega_m_rad_s: f64,
    /// α̃_P.
    pub alpha_p: f64,
    /// α̃_M.
    pub alpha_m: f64,
    /// ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

/// The reduced-order disturbance observer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceObserver {
    h1: f64,
    h2: f64,
    z: [f64; 2],
    sample_time_s: f64,
    started: bool,
}

impl DisturbanceObserver {
    /// An observer with error decay rates `s_b1_per_s` (leakage) and
    /// `s_b2_per_s` (torque) for the nominal model `p`:
    /// h₁ = −s_B1 C_H, h₂ = −s_B2 J_V (eq. 42, sign corrected).
    pub fn new(p: &DriveParams, s_b1_per_s: f64, s_b2_per_s: f64, sample_time_s: f64) -> Self {
        Self {
            h1: -s_b1_per_s * p.capacitance_m3_per_pa,
            h2: -s_b2_per_s * p.inertia_kg_m2,
            z: [0.0; 2],
            sample_time_s,
            started: false,
        }
    }

    /// The observer gains (h₁, h₂) of H = diag(h₁, h₂).
    pub fn gains(&self) -> (f64, f64) {
        (self.h1, self.h2)
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.started = false;
        self.z = [0.0; 2];
    }

    /// τ̂_S = H y_m + z (eq. 38) for the measurement `y`.
    pub fn estimate(&self, y: &ObserverInput) -> DisturbanceEstimate {
        DisturbanceEstimate {
            q_u_m3_s: self.h1 * y.dp_pa + self.z[0],
            tau_u_nm: self.h2 * y.omega_m_rad_s + self.z[1],
        }
    }

    /// One sample: returns τ̂_S at this sample and advances z over the next
    /// sample by eq. 41. On the first call the estimate starts at
    /// `initial()` (called only then).
    pub fn update(
        &mut self,
        p: &DriveParams,
        y: &ObserverInput,
        initial: impl FnOnce() -> DisturbanceEstimate,
    ) -> DisturbanceEstimate {
        if !self.started {
            self.started = true;
            let initial = initial();
            self.z = [
                initial.q_u_m3_s - self.h1 * y.dp_pa,
                initial.tau_u_nm - self.h2 * y.omega_m_rad_s,
            ];
        }
        let est = self.estimate(y);
        let dp_dot = model::dp_rate(
            p,
            y.alpha_p,
            y.alpha_m,
            y.pump_speed_rad_s,
            y.omega_m_rad_s,
            est.q_u_m3_s,
        );
        let omega_dot = model::omega_rate(p, y.alpha_m, y.dp_pa, y.omega_m_rad_s, est.tau_u_nm);
        self.z[0] -= self.sample_time_s * self.h1 * dp_dot;
        self.z[1] -= self.sample_time_s * self.h2 * omega_dot;
        est
    }
}
