//! The displacement actuators: first-order lags with limited integrators
//! (eq. 13–14), solved in closed form over a sample.
//!
//! Between two sample instants the valve voltage u is held (zero-order hold),
//! so T α̇ + α = u has the exact solution α(τ) = u + (α₀ − u) e^{−τ/T}. The
//! limited integrator stops the state *at* its stop: when u lies beyond a stop
//! the state reaches it at τ* = T ln((u − α₀)/(u − α_stop)) and stays there
//! until u turns back. The state never overshoots and is never clipped
//! afterwards, and the integrators of the remaining states see the exact α(τ).

use crate::params::AngleLimits;

/// The decay e^{−τ/T} of a first-order lag after τ (as [`ActuatorPath::at`] computes it).
#[inline]
pub fn decay(tau_s: f64, time_constant_s: f64) -> f64 {
    libm::exp(-tau_s / time_constant_s)
}

/// The path α(τ), 0 ≤ τ ≤ h, of one actuator over one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatorPath {
    alpha0: f64,
    target: f64,
    time_constant_s: f64,
    /// The stop the state moves to, if u lies beyond it.
    stop: Option<f64>,
    /// Time at which the stop is reached (∞ if never, 0 if already there).
    hit_s: f64,
}

impl ActuatorPath {
    /// The path from α₀ (within `limits`) under the held command `u`.
    ///
    /// A non-positive time constant is an ideal actuator: α follows u at once
    /// (limited to the stops).
    pub fn new(alpha0: f64, u: f64, time_constant_s: f64, limits: AngleLimits) -> Self {
        let alpha0 = crate::math::clamp(alpha0, limits.min, limits.max);
        let stop = if u > limits.max {
            Some(limits.max)
        } else if u < limits.min {
            Some(limits.min)
        } else {
            None
        };
        let hit_s = match stop {
            None => f64::INFINITY,
            Some(s) if alpha0 == s => 0.0,
            Some(s) => {
                // u beyond s, α₀ on the other side of s: the ratio is > 1.
                time_constant_s * libm::log((u - alpha0) / (u - s))
            }
        };
        Self {
            alpha0,
            target: u,
            time_constant_s,
            stop,
            hit_s,
        }
    }

    /// α(τ), τ the time since the sample instant.
    #[inline]
    pub fn at(&self, tau_s: f64) -> f64 {
        if tau_s == 0.0 {
            return self.alpha0;
        }
        if let Some(s) = self.stop {
            if tau_s >= self.hit_s || self.time_constant_s <= 0.0 {
                return s;
            }
        } else if self.time_constant_s <= 0.0 {
            return self.target;
        }
        self.target + (self.alpha0 - self.target) * decay(tau_s, self.time_constant_s)
    }

    /// α(τ) with the decay e^{−τ/T} supplied by the caller (who knows it for
    /// the integrator's fixed stage times: the same value, without an `exp`).
    #[inline]
    pub fn at_decayed(&self, tau_s: f64, decay: f64) -> f64 {
        if let Some(s) = self.stop {
            if tau_s >= self.hit_s || self.time_constant_s <= 0.0 {
                return s;
            }
        } else if self.time_constant_s <= 0.0 {
            return self.target;
        }
        self.target + (self.alpha0 - self.target) * decay
    }

    /// Time after the sample instant at which the state reaches its stop, if it does.
    pub fn stop_reached_at_s(&self) -> Option<f64> {
        self.stop.map(|_| self.hit_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const PUMP: AngleLimits = AngleLimits {
        min: -1.0,
        max: 1.0,
    };

    #[test]
    fn free_motion_is_the_first_order_lag() {
        let path = ActuatorPath::new(0.2, 0.6, 0.1, PUMP);
        assert_relative_eq!(path.at(0.0), 0.2);
        assert_relative_eq!(path.at(0.1), 0.6 - 0.4 * libm::exp(-1.0), epsilon = 1e-15);
        assert!(path.stop_reached_at_s().is_none());
    }

    #[test]
    fn state_stops_at_the_stop_and_does_not_overshoot() {
        let path = ActuatorPath::new(0.9, 2.0, 0.05, PUMP);
        let hit = path.stop_reached_at_s().unwrap();
        // (2 − 0.9)/(2 − 1) = 1.1 → τ* = 0.05 ln 1.1
        assert_relative_eq!(hit, 0.05 * libm::log(1.1), epsilon = 1e-15);
        for k in 0..=1000 {
            let a = path.at(k as f64 * 1e-4);
            assert!(a <= 1.0, "overshoot {a}");
        }
        assert_eq!(path.at(hit + 1e-9), 1.0);
        // approaches the stop continuously
        assert!((path.at(hit - 1e-9) - 1.0).abs() < 1e-7);
    }

    #[test]
    fn state_at_its_stop_leaves_it_when_the_command_turns_back() {
        let at_stop = ActuatorPath::new(1.0, 1.5, 0.05, PUMP);
        assert_eq!(at_stop.at(0.01), 1.0);
        let back = ActuatorPath::new(1.0, 0.5, 0.05, PUMP);
        assert!(back.at(0.01) < 1.0);
    }

    #[test]
    fn a_supplied_decay_gives_the_same_path() {
        for (a0, u) in [(0.2, 0.6), (0.9, 2.0), (0.5, -3.0)] {
            let path = ActuatorPath::new(a0, u, 0.05, PUMP);
            for tau in [0.0005, 0.001, 0.01, 0.2] {
                assert_eq!(path.at_decayed(tau, decay(tau, 0.05)), path.at(tau));
            }
        }
    }

    #[test]
    fn motor_lower_stop_is_epsilon() {
        let motor = AngleLimits {
            min: 0.25,
            max: 1.0,
        };
        let path = ActuatorPath::new(0.3, 0.0, 0.1, motor);
        assert_eq!(path.at(1.0), 0.25);
        assert!(path.at(0.001) > 0.25);
    }
}
