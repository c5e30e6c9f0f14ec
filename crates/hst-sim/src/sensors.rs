//! The sensors between the simulated plant and the controller: a pressure
//! sensor per line with seeded Gaussian noise, an incremental encoder on the
//! motor shaft, the pump (engine) speed as an engine control unit reports
//! it (seeded Gaussian noise, then rounded to its resolution: 0.125 rpm on
//! SAE J1939 by default), and the tilt angles measured as they are.

use hst_core::controller::Measurements;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::f64::consts::TAU;

/// rad/s per rpm.
const RPM: f64 = TAU / 60.0;

/// The sensor set of a run. Deterministic: the same seed gives the same noise.
#[derive(Clone, Debug)]
pub struct Sensors {
    rng: ChaCha8Rng,
    noise: Option<Normal<f64>>,
    counts_per_rev: f64,
    /// The pump-speed noise draws from its own stream of the seed, so that a
    /// seed's pressure noise is the same with and without it.
    pump_rng: ChaCha8Rng,
    /// σ of the pump-speed noise, rad/s.
    pump_noise: Option<Normal<f64>>,
    /// Resolution of the pump-speed reading, rad/s (0: none).
    pump_resolution_rad_s: f64,
}

/// A normal distribution of standard deviation `std`, none for 0.
fn normal(std: f64) -> Option<Normal<f64>> {
    if std > 0.0 {
        Normal::new(0.0, std).ok()
    } else {
        None
    }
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
    /// The sensors of a scenario's `[sensors]` (data-sheet units).
    pub fn new(settings: &hst_scenario::Sensors) -> Self {
        let mut pump_rng = ChaCha8Rng::seed_from_u64(settings.seed);
        pump_rng.set_stream(1);
        Self {
            rng: ChaCha8Rng::seed_from_u64(settings.seed),
            noise: normal(settings.pressure_noise_std_bar * 1e5),
            counts_per_rev: f64::from(settings.encoder_counts_per_rev),
            pump_rng,
            pump_noise: normal(settings.pump_speed_noise_std_rpm * RPM),
            pump_resolution_rad_s: settings.pump_speed_resolution_rpm * RPM,
        }
    }

    /// The encoder's counter for a shaft angle: ⌊θ N/2π⌋, as the i32 register
    /// of an ECU holds it (wrapping).
    pub fn encoder_count(&self, theta_m_rad: f64) -> i32 {
        (theta_m_rad / TAU * self.counts_per_rev).floor() as i64 as i32
    }

    /// The pump-speed reading of the true speed, rad/s: plus noise, rounded
    /// to the resolution.
    pub fn pump_speed(&mut self, true_rad_s: f64) -> f64 {
        let noisy = true_rad_s
            + self
                .pump_noise
                .as_ref()
                .map_or(0.0, |n| n.sample(&mut self.pump_rng));
        let q = self.pump_resolution_rad_s;
        if q > 0.0 {
            (noisy / q).round() * q
        } else {
            noisy
        }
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
            pump_speed_rad_s: self.pump_speed(y.pump_speed_rad_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `[sensors]` with pressure noise `std_pa`, a 4096-count encoder, the
    /// ideal pump-speed reading, and `seed`.
    fn settings(std_pa: f64, seed: u64) -> hst_scenario::Sensors {
        hst_scenario::Sensors {
            pressure_noise_std_bar: std_pa * 1e-5,
            encoder_counts_per_rev: 4096,
            pump_speed_resolution_rpm: 0.0,
            pump_speed_noise_std_rpm: 0.0,
            seed,
        }
    }

    /// Line pressures of 120 and 20 bar.
    fn loaded() -> TrueOutputs {
        TrueOutputs {
            p_a_pa: 1.2e7,
            p_b_pa: 2e6,
            ..Default::default()
        }
    }

    #[test]
    fn same_seed_same_noise_other_seed_other_noise() {
        let y = loaded();
        let draw = |seed| {
            let mut s = Sensors::new(&settings(1e4, seed));
            (0..100).map(|_| s.measure(&y).p_a_pa).collect::<Vec<_>>()
        };
        assert_eq!(draw(1), draw(1));
        assert_ne!(draw(1), draw(2));
    }

    #[test]
    fn pressure_noise_has_the_stated_deviation() {
        let y = loaded();
        let mut s = Sensors::new(&settings(1e4, 3));
        let n = 20_000;
        let dev: Vec<f64> = (0..n).map(|_| s.measure(&y).p_b_pa - 2e6).collect();
        let mean = dev.iter().sum::<f64>() / n as f64;
        let std = (dev.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!(mean.abs() < 300.0, "mean {mean}");
        assert!((std / 1e4 - 1.0).abs() < 0.03, "std {std}");
    }

    #[test]
    fn encoder_quantises_and_wraps() {
        let s = Sensors::new(&settings(0.0, 1));
        assert_eq!(s.encoder_count(0.0), 0);
        assert_eq!(s.encoder_count(TAU / 4096.0 * 1.5), 1);
        assert_eq!(s.encoder_count(-1e-9), -1);
        // beyond i32::MAX counts the register wraps
        let big = (i32::MAX as f64 + 10.5) * TAU / 4096.0;
        assert_eq!(s.encoder_count(big), i32::MIN + 9); // MAX + 1 wraps to MIN
    }

    /// The pump speed in 0.125 rpm steps (J1939), rounded to the nearest:
    /// exact at 2000 rpm, and a ramp read as a staircase.
    #[test]
    fn pump_speed_is_read_in_steps_of_its_resolution() {
        let mut s = Sensors::new(&hst_scenario::Sensors::default());
        let w = 2000.0 * RPM;
        assert!((s.pump_speed(w) - w).abs() < 1e-12);
        for k in 0..1000 {
            let truth = w + f64::from(k) * 1e-3 * RPM;
            let rpm = s.pump_speed(truth) / RPM;
            assert!((rpm / 0.125 - (rpm / 0.125).round()).abs() < 1e-6, "{rpm}");
            assert!((rpm - truth / RPM).abs() <= 0.0625 + 1e-9);
        }
    }

    /// The pump-speed noise has its deviation, and draws from a stream of
    /// its own: the pressure noise of a seed is the same with it.
    #[test]
    fn pump_speed_noise_has_its_deviation_and_its_own_stream() {
        let noisy = hst_scenario::Sensors {
            pump_speed_noise_std_rpm: 1.0,
            ..settings(1e4, 5)
        };
        let y = TrueOutputs {
            p_a_pa: 1.2e7,
            p_b_pa: 2e6,
            pump_speed_rad_s: 2000.0 * RPM,
            ..Default::default()
        };
        let (mut with, mut without) = (Sensors::new(&noisy), Sensors::new(&settings(1e4, 5)));
        let n = 20_000;
        let mut sq = 0.0;
        for _ in 0..n {
            let (a, b) = (with.measure(&y), without.measure(&y));
            assert_eq!((a.p_a_pa, a.p_b_pa), (b.p_a_pa, b.p_b_pa));
            assert_eq!(b.pump_speed_rad_s, y.pump_speed_rad_s);
            sq += ((a.pump_speed_rad_s - y.pump_speed_rad_s) / RPM).powi(2);
        }
        let std = (sq / f64::from(n)).sqrt();
        assert!((std - 1.0).abs() < 0.03, "σ = {std} rpm");
    }
}

/// Applies the scenario's sensor faults to what the controller sees.
#[derive(Clone, Debug, Default)]
pub struct FaultInjector {
    faults: Vec<hst_scenario::Fault>,
    /// The readings frozen by a stuck or dropped-out sensor, once active.
    frozen: Vec<Option<Measurements>>,
}

impl FaultInjector {
    /// The faults of a scenario.
    pub fn new(faults: &[hst_scenario::Fault]) -> Self {
        Self {
            faults: faults.to_vec(),
            frozen: vec![None; faults.len()],
        }
    }

    /// The measurement at time `t_s` with the active faults applied.
    pub fn apply(&mut self, t_s: f64, m: Measurements) -> Measurements {
        use hst_scenario::{FaultKind, SensorName};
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
