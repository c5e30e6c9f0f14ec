//! The sensors between the simulated plant and the controller: a pressure
//! sensor per line with seeded Gaussian noise, an incremental encoder on the
//! motor shaft, and the tilt angles and the pump speed measured as they are.

use hst_core::controller::Measurements;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::TAU;

/// The sensor set of a run. Deterministic: the same seed gives the same noise.
#[derive(Clone, Debug)]
pub struct Sensors {
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    counts_per_rev: f64,
}

/// The true quantities the sensors look at.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrueOutputs {
    /// p_A, Pa.
    pub p_a_pa: f64,
    /// p_B, Pa.
    pub p_b_pa: f64,
    /// Motor shaft angle, rad.
    pub theta_m_rad: f64,
    /// α̃_P.
    pub alpha_p: f64,
    /// α̃_M.
    pub alpha_m: f64,
    /// ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

impl Sensors {
    /// Pressure noise σ (Pa) per line sensor, encoder resolution, seed.
    pub fn new(pressure_noise_std_pa: f64, encoder_counts_per_rev: u32, seed: u64) -> Self {
        Self {
            rng: ChaCha8Rng::seed_from_u64(seed),
            noise: if pressure_noise_std_pa > 0.0 {
                Normal::new(0.0, pressure_noise_std_pa).ok()
            } else {
                None
            },
            counts_per_rev: f64::from(encoder_counts_per_rev),
        }
    }

    /// The encoder's counter for a shaft angle: ⌊θ N/2π⌋, as the i32 register
    /// of an ECU holds it (wrapping).
    pub fn encoder_count(&self, theta_m_rad: f64) -> i32 {
        (theta_m_rad / TAU * self.counts_per_rev).floor() as i64 as i32
    }

    /// One sample of every sensor.
    pub fn measure(&mut self, y: &TrueOutputs) -> Measurements {
        let (pa, pb) = (y.p_a_pa, y.p_b_pa);
        let (na, nb) = match &self.noise {
            Some(n) => (n.sample(&mut self.rng), n.sample(&mut self.rng)),
            None => (0.0, 0.0),
        };
        Measurements {
            p_a_pa: pa + na,
            p_b_pa: pb + nb,
            encoder_count: self.encoder_count(y.theta_m_rad),
            alpha_p: y.alpha_p,
            alpha_m: y.alpha_m,
            pump_speed_rad_s: y.pump_speed_rad_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_noise_other_seed_other_noise() {
        let y = TrueOutputs {
            p_a_pa: 1.2e7,
            p_b_pa: 2e6,
            ..Default::default()
        };
        let draw = |seed| {
            let mut s = Sensors::new(1e4, 4096, seed);
            (0..100).map(|_| s.measure(&y).p_a_pa).collect::<Vec<_>>()
        };
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
    }

    #[test]
    fn pressure_noise_has_the_stated_deviation() {
        let y = TrueOutputs {
            p_a_pa: 1.2e7,
            p_b_pa: 2e6,
            ..Default::default()
        };
        let mut s = Sensors::new(1e4, 4096, 3);
        let n = 20_000;
        let dev: Vec<f64> = (0..n).map(|_| s.measure(&y).p_b_pa - 2e6).collect();
        let mean = dev.iter().sum::<f64>() / n as f64;
        let std = (dev.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!(mean.abs() < 300.0, "mean {mean}");
        assert!((std / 1e4 - 1.0).abs() < 0.03, "std {std}");
    }

    #[test]
    fn encoder_quantises_and_wraps() {
        let s = Sensors::new(0.0, 4096, 1);
        assert_eq!(s.encoder_count(0.0), 0);
        assert_eq!(s.encoder_count(TAU / 4096.0 * 1.5), 1);
        assert_eq!(s.encoder_count(-1e-9), -1);
        // beyond i32::MAX counts the register wraps
        let big = (i32::MAX as f64 + 10.5) * TAU / 4096.0;
        assert_eq!(s.encoder_count(big), i32::MIN + 9); // MAX + 1 wraps to MIN
    }
}

/// Applies the scenario's sensor faults to what the controller sees.
#[derive(Clone, Debug, Default)]
pub struct FaultInjector {
    faults: Vec<crate::scenario::Fault>,
    /// The readings frozen by a stuck or dropped-out sensor, once active.
    frozen: Vec<Option<Measurements>>,
}

impl FaultInjector {
    /// The faults of a scenario.
    pub fn new(faults: &[crate::scenario::Fault]) -> Self {
        Self {
            faults: faults.to_vec(),
            frozen: vec![None; faults.len()],
        }
    }

    /// The measurement at time `t_s` with the active faults applied.
    pub fn apply(&mut self, t_s: f64, m: Measurements) -> Measurements {
        use crate::scenario::{FaultKind, SensorName};
        let mut out = m;
        for (f, frozen) in self.faults.iter().zip(self.frozen.iter_mut()) {
            if t_s < f.at_s {
                continue;
            }
            let held = *frozen.get_or_insert(m);
            match (f.kind, f.sensor) {
                (FaultKind::SensorStuck, s)
                | (FaultKind::SensorDropout, s @ SensorName::Encoder) => match s {
                    SensorName::PressureA => out.p_a_pa = held.p_a_pa,
                    SensorName::PressureB => out.p_b_pa = held.p_b_pa,
                    SensorName::Encoder => out.encoder_count = held.encoder_count,
                    SensorName::PumpAngle => out.alpha_p = held.alpha_p,
                    SensorName::MotorAngle => out.alpha_m = held.alpha_m,
                    SensorName::PumpSpeed => out.pump_speed_rad_s = held.pump_speed_rad_s,
                },
                (FaultKind::SensorDropout, s) => match s {
                    SensorName::PressureA => out.p_a_pa = f64::NAN,
                    SensorName::PressureB => out.p_b_pa = f64::NAN,
                    SensorName::PumpAngle => out.alpha_p = f64::NAN,
                    SensorName::MotorAngle => out.alpha_m = f64::NAN,
                    SensorName::PumpSpeed => out.pump_speed_rad_s = f64::NAN,
                    SensorName::Encoder => {}
                },
                (FaultKind::SensorOffset, s) => match s {
                    SensorName::PressureA => out.p_a_pa += f.offset * 1e5,
                    SensorName::PressureB => out.p_b_pa += f.offset * 1e5,
                    SensorName::Encoder => {
                        out.encoder_count = out.encoder_count.wrapping_add(f.offset as i32)
                    }
                    SensorName::PumpAngle => out.alpha_p += f.offset,
                    SensorName::MotorAngle => out.alpha_m += f.offset,
                    SensorName::PumpSpeed => out.pump_speed_rad_s += f.offset * TAU / 60.0,
                },
            }
        }
        out
    }
}
