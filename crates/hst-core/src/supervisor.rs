//! Plausibility of the measurements and the safe reaction to a fault.
//!
//! Every sample each measurement is checked before the controller uses it:
//!
//! * **range**: not NaN or infinite, line pressures within
//!   [p_min, p_max], tilt angles within their stops ± a tolerance, pump speed
//!   within [0, ω_P,max], encoder steps below what the largest motor speed
//!   gives in one sample;
//! * **low line**: in a closed circuit the low-pressure line is held at the
//!   charge pressure, so min(p_A, p_B) must lie within p_c ± a tolerance (this
//!   catches an offset on the low-side sensor);
//! * **frozen**: the high-pressure line's reading unchanged for
//!   `frozen_time_s` while the pump is stroked (|α̃_P| > 2 %; the low line
//!   sits at the charge pressure, where a perfect sensor may well repeat
//!   itself), an encoder count that has not
//!   changed while the pump delivers flow (|α̃_P| > 5 %: the motor must turn,
//!   unless it is blocked), a tilt angle that has not changed while its
//!   command is more than 5 % away from it. A healthy sensor with any noise
//!   never repeats its reading bit for bit that long. The pump speed is only
//!   range-checked (a governed engine may hold its speed).
//!
//! * **model**: after the observer has run, its estimates q̂_U and τ̂_U must
//!   lie within their plausible ranges: a wrong but in-range signal (a
//!   pressure stuck on the low line that then should rise, an offset on the
//!   high line) makes the model's pressure derivative disagree with the
//!   measured one, and q̂_U runs away within milliseconds. The same bit
//!   latches when anything the step computed is not finite: the commands
//!   are then the safe ramp, never NaN.
//!
//! A rejected measurement latches a fault: from then on the controller no
//! longer uses any measurement and ramps the pump command from its last
//! safe value to neutral within `ramp_to_neutral_s` — no flow, the vehicle
//! stops — while the motor command ramps from its last safe value to full
//! displacement, where a braking torque needs the least pressure. The ramps
//! are smooth (zero slope at both ends) so as not to excite the
//! hydraulic-mechanical resonance. The last safe values are the tilt angles
//! measured 64 samples before the fault: a plausible but wrong measurement
//! may have been used until it was caught. Only [`crate::controller::DriveController::reset`]
//! clears the fault.

use crate::io::Measurements;
use crate::params::DriveParams;

/// Bit of each sensor in the fault masks.
pub mod sensor {
    /// Line pressure A.
    pub const PRESSURE_A: u8 = 1;
    /// Line pressure B.
    pub const PRESSURE_B: u8 = 2;
    /// Motor encoder.
    pub const ENCODER: u8 = 4;
    /// Pump tilt angle.
    pub const PUMP_ANGLE: u8 = 8;
    /// Motor tilt angle.
    pub const MOTOR_ANGLE: u8 = 16;
    /// Pump (engine) speed.
    pub const PUMP_SPEED: u8 = 32;
    /// The measurements contradict the model: the disturbance observer's
    /// estimates left their plausible range (a pressure or speed signal that
    /// is wrong but within its range, e.g. stuck on the low line or offset);
    /// or an intermediate of the step came out non-finite (NaN or ±∞: the
    /// law's commands or states, the estimates, the pressure reference; see
    /// [`crate::controller::DriveController::step`]).
    pub const MODEL: u8 = 64;
}

/// Limits and times of the supervision, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupervisionConfig {
    /// Lowest plausible line pressure (gauge), Pa.
    pub pressure_min_pa: f64,
    /// Highest plausible line pressure, Pa.
    pub pressure_max_pa: f64,
    /// Charge pressure the low line is held at, Pa.
    pub charge_pressure_pa: f64,
    /// Allowed deviation of the low line from the charge pressure, Pa.
    pub low_line_tolerance_pa: f64,
    /// Allowed excursion of a tilt angle beyond its stops (normalised).
    pub angle_tolerance: f64,
    /// Lower stop of the motor angle ε_M.
    pub motor_min_displacement: f64,
    /// Highest plausible pump speed, rad/s.
    pub pump_speed_max_rad_s: f64,
    /// Most encoder counts one sample may advance.
    pub encoder_max_step: u32,
    /// How long a reading may stay bit-identical while it should move, s.
    pub frozen_time_s: f64,
    /// Time in which the pump command ramps to neutral after a fault, s.
    pub ramp_to_neutral_s: f64,
    /// Largest plausible |q̂_U|, m³/s.
    pub leakage_max_m3_s: f64,
    /// Largest plausible |τ̂_U|, N·m.
    pub disturbance_torque_max_nm: f64,
}

impl SupervisionConfig {
    /// The supervision of the reference vehicle (`docs/reference-parameters.md`)
    /// at the paper's sample time of 1 ms with its 4096-count encoder: the
    /// defaults of the scenario's `[controller.supervision]` (README), which
    /// are also `hst_config_default`'s `supervision_*`. SI: line pressures
    /// within [−1, 600] bar; the low line at the reference's charge pressure
    /// (20 bar) ± 10 bar; the tilt angles at most 5 % beyond their stops (ε_M
    /// of the reference); the pump speed below 3500 rpm; encoder steps of at
    /// most ⌈400 rad/s · 1 ms · 4096/2π⌉ = 261 counts a sample; a reading
    /// frozen for at most 50 ms; the ramp to neutral within 3 s; |q̂_U| up to
    /// 30 L/min and |τ̂_U| up to 600 N·m.
    pub const REFERENCE: SupervisionConfig = SupervisionConfig {
        pressure_min_pa: -1e5,
        pressure_max_pa: 6e7,
        charge_pressure_pa: DriveParams::REFERENCE.charge_pressure_pa,
        low_line_tolerance_pa: 1e6,
        angle_tolerance: 0.05,
        motor_min_displacement: DriveParams::REFERENCE.motor_min_displacement,
        pump_speed_max_rad_s: 3500.0 * core::f64::consts::TAU / 60.0,
        encoder_max_step: 261,
        frozen_time_s: 0.05,
        ramp_to_neutral_s: 3.0,
        leakage_max_m3_s: 30.0 * 1e-3 / 60.0,
        disturbance_torque_max_nm: 600.0,
    };
}

/// The supervision's state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Supervisor {
    cfg: SupervisionConfig,
    sample_time_s: f64,
    last: Option<Measurements>,
    /// Time each sensor's reading has been unchanged while it should move.
    frozen_s: [f64; 4],
}

impl Supervisor {
    /// A supervisor for the given sample time.
    pub fn new(cfg: SupervisionConfig, sample_time_s: f64) -> Self {
        Self {
            cfg,
            sample_time_s,
            last: None,
            frozen_s: [0.0; 4],
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SupervisionConfig {
        &self.cfg
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.last = None;
        self.frozen_s = [0.0; 4];
    }

    /// Checks the observer's estimates (after [`Supervisor::check`] passed):
    /// returns [`sensor::MODEL`] if they are implausible.
    pub fn check_estimates(&self, q_u_hat_m3_s: f64, tau_u_hat_nm: f64) -> u8 {
        let ok = q_u_hat_m3_s.is_finite()
            && tau_u_hat_nm.is_finite()
            && crate::math::abs(q_u_hat_m3_s) <= self.cfg.leakage_max_m3_s
            && crate::math::abs(tau_u_hat_nm) <= self.cfg.disturbance_torque_max_nm;
        if ok {
            0
        } else {
            sensor::MODEL
        }
    }

    /// Checks one sample; `commands` are the (u_P, u_M) held over the last
    /// sample. Returns the mask of rejected sensors ([`sensor`]).
    pub fn check(&mut self, m: &Measurements, commands: (f64, f64)) -> u8 {
        let c = &self.cfg;
        let mut bad = 0;
        let in_range = |p: f64| p.is_finite() && p >= c.pressure_min_pa && p <= c.pressure_max_pa;
        if !in_range(m.p_a_pa) {
            bad |= sensor::PRESSURE_A;
        }
        if !in_range(m.p_b_pa) {
            bad |= sensor::PRESSURE_B;
        }
        if bad & (sensor::PRESSURE_A | sensor::PRESSURE_B) == 0 {
            let (low, which) = if m.p_a_pa < m.p_b_pa {
                (m.p_a_pa, sensor::PRESSURE_A)
            } else {
                (m.p_b_pa, sensor::PRESSURE_B)
            };
            if crate::math::abs(low - c.charge_pressure_pa) > c.low_line_tolerance_pa {
                bad |= which;
            }
        }
        let tol = c.angle_tolerance;
        if !(m.alpha_p.is_finite() && m.alpha_p >= -1.0 - tol && m.alpha_p <= 1.0 + tol) {
            bad |= sensor::PUMP_ANGLE;
        }
        if !(m.alpha_m.is_finite()
            && m.alpha_m >= c.motor_min_displacement - tol
            && m.alpha_m <= 1.0 + tol)
        {
            bad |= sensor::MOTOR_ANGLE;
        }
        if !(m.pump_speed_rad_s.is_finite()
            && m.pump_speed_rad_s >= 0.0
            && m.pump_speed_rad_s <= c.pump_speed_max_rad_s)
        {
            bad |= sensor::PUMP_SPEED;
        }
        if let Some(last) = self.last {
            if m.encoder_count
                .wrapping_sub(last.encoder_count)
                .unsigned_abs()
                > c.encoder_max_step
            {
                bad |= sensor::ENCODER;
            }
            let ts = self.sample_time_s;
            let stroked = crate::math::abs(m.alpha_p) > 0.02;
            let delivering = crate::math::abs(m.alpha_p) > 0.05;
            let high_a = m.p_a_pa > m.p_b_pa + c.low_line_tolerance_pa;
            let high_b = m.p_b_pa > m.p_a_pa + c.low_line_tolerance_pa;
            let checks = [
                (
                    m.p_a_pa == last.p_a_pa && stroked && high_a,
                    sensor::PRESSURE_A,
                ),
                (
                    m.p_b_pa == last.p_b_pa && stroked && high_b,
                    sensor::PRESSURE_B,
                ),
                (
                    m.encoder_count == last.encoder_count && delivering,
                    sensor::ENCODER,
                ),
                (
                    (m.alpha_p == last.alpha_p && crate::math::abs(commands.0 - m.alpha_p) > 0.05)
                        || (m.alpha_m == last.alpha_m
                            && crate::math::abs(commands.1 - m.alpha_m) > 0.05),
                    sensor::PUMP_ANGLE | sensor::MOTOR_ANGLE,
                ),
            ];
            for (k, (unchanged, bit)) in checks.into_iter().enumerate() {
                self.frozen_s[k] = if unchanged {
                    self.frozen_s[k] + ts
                } else {
                    0.0
                };
                if self.frozen_s[k] > c.frozen_time_s {
                    bad |= if k == 3 {
                        // name the angle that froze
                        if m.alpha_p == last.alpha_p {
                            sensor::PUMP_ANGLE
                        } else {
                            sensor::MOTOR_ANGLE
                        }
                    } else {
                        bit
                    };
                }
            }
        }
        self.last = Some(*m);
        bad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> SupervisionConfig {
        SupervisionConfig {
            pump_speed_max_rad_s: 400.0,
            encoder_max_step: 300,
            frozen_time_s: 0.2,
            ramp_to_neutral_s: 2.5,
            ..SupervisionConfig::REFERENCE
        }
    }

    fn healthy(k: u32) -> Measurements {
        let wiggle = (k % 7) as f64 * 1e3;
        Measurements {
            p_a_pa: 1.5e7 + wiggle,
            p_b_pa: 2e6 - wiggle,
            encoder_count: (k * 20) as i32,
            alpha_p: 0.5 + wiggle * 1e-9,
            alpha_m: 0.8 - wiggle * 1e-9,
            pump_speed_rad_s: 209.44,
        }
    }

    #[test]
    fn healthy_measurements_pass() {
        let mut s = Supervisor::new(cfg(), 1e-3);
        for k in 0..2000 {
            assert_eq!(s.check(&healthy(k), (0.5, 0.8)), 0, "sample {k}");
        }
    }

    #[test]
    fn nan_and_out_of_range_are_rejected_at_once() {
        let mut s = Supervisor::new(cfg(), 1e-3);
        s.check(&healthy(0), (0.5, 0.8));
        // the sensors rejected at sample k with healthy readings but one
        let mut rejected = |k, fault: fn(&mut Measurements)| {
            let mut m = healthy(k);
            fault(&mut m);
            s.check(&m, (0.5, 0.8))
        };
        assert_eq!(rejected(1, |m| m.p_a_pa = f64::NAN), sensor::PRESSURE_A);
        assert_eq!(rejected(2, |m| m.alpha_m = 1.2), sensor::MOTOR_ANGLE);
        assert_eq!(
            rejected(3, |m| m.pump_speed_rad_s = -1.0),
            sensor::PUMP_SPEED
        );
        assert_eq!(rejected(4, |m| m.encoder_count = 100_000), sensor::ENCODER);
    }

    #[test]
    fn an_offset_on_the_low_line_is_rejected() {
        let mut s = Supervisor::new(cfg(), 1e-3);
        let m = Measurements {
            p_b_pa: 2e6 + 3e6,
            ..healthy(0)
        };
        assert_eq!(s.check(&m, (0.5, 0.8)), sensor::PRESSURE_B);
    }

    #[test]
    fn a_frozen_reading_is_rejected_after_the_frozen_time() {
        let mut s = Supervisor::new(cfg(), 1e-3);
        let stuck = healthy(0).p_a_pa;
        let mut first = None;
        for k in 0..400 {
            let m = Measurements {
                p_a_pa: stuck,
                ..healthy(k)
            };
            if s.check(&m, (0.5, 0.8)) != 0 && first.is_none() {
                first = Some(k);
            }
        }
        let k = first.expect("never rejected");
        assert!((199..=202).contains(&k), "rejected after {k} samples");
    }

    #[test]
    fn a_constant_low_line_is_no_fault() {
        let mut s = Supervisor::new(cfg(), 1e-3);
        for k in 0..1000 {
            let m = Measurements {
                p_b_pa: 2e6,
                ..healthy(k)
            };
            assert_eq!(s.check(&m, (0.5, 0.8)), 0);
        }
    }

    #[test]
    fn an_encoder_that_stops_while_the_pump_delivers_is_rejected() {
        let mut s = Supervisor::new(cfg(), 1e-3);
        let mut rejected = 0;
        for k in 0..400 {
            let m = Measurements {
                encoder_count: 7,
                ..healthy(k)
            };
            rejected |= s.check(&m, (0.5, 0.8));
        }
        assert_eq!(rejected, sensor::ENCODER);
        // at pump neutral a standing motor is plausible
        let mut s = Supervisor::new(cfg(), 1e-3);
        for k in 0..400 {
            let m = Measurements {
                encoder_count: 7,
                alpha_p: 0.0,
                ..healthy(k)
            };
            assert_eq!(s.check(&m, (0.0, 0.8)), 0);
        }
    }
}
