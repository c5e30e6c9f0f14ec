//! Speed estimation from quantised measurements: the motor speed from the
//! encoder count, and the pump (engine) speed and its rate from the engine
//! speed reading. Both run the same second-order tracking loop
//! ([`TrackingLoop`]).
//!
//! # Motor speed from the encoder
//!
//! Differencing the encoder angle over one sample gives quantisation noise of
//! ±2π/(N·T_s) (±1.5 rad/s at 4096 counts/rev and 1 ms: three times the
//! paper's whole speed error bound; paper-notes §3). Instead the tracking
//! loop runs on the angle, driven by the model's acceleration:
//!
//! predict:  θ̂⁻ = θ̂ + T ω̂ + T²/2 a,   ω̂⁻ = ω̂ + T a
//! correct:  r = θ_m − θ̂⁻,  θ̂ = θ̂⁻ + l₁ r,  ω̂ = ω̂⁻ + (l₂/T) r
//!
//! with a = ω̇_M from eq. 15 at the latest measurements and disturbance
//! estimate, and θ_m the centre of the counted quantisation interval. The
//! gains put both poles of the error dynamics at z = e^{−ω_b T}
//! (l₁ = 1 − p², l₂ = (1 − p)²), ω_b the estimator bandwidth: the model
//! feed-forward removes the lag a plain tracking loop of that bandwidth
//! would have during acceleration, the bandwidth sets how much quantisation
//! noise passes. The encoder counter may wrap (it is an i32 register); only
//! differences of counts are used.
//!
//! # Pump speed and its rate from the engine speed
//!
//! f_P1 of eq. 17 needs ω̇_P. The engine speed comes from the engine's
//! control unit, typically over CAN (SAE J1939 EEC1: 0.125 rpm per bit) and
//! with the jitter of a crank-sensor measurement. Differenced over one 1 ms
//! sample, a single 1 rpm step of the reading is ω̇_P = 105 rad/s², which
//! puts (2/C_H) Ṽ_P α̃_P ω̇_P ≈ 9·10⁸ α̃_P Pa/s² into f_P1 on the reference
//! vehicle: half of its η_P. [`PumpSpeedEstimator`] runs the same tracking
//! loop on ω_P, without feed-forward (the controller has no model of the
//! engine): its second state is ω̇_P. Its transfer from the reading to ω̇̂_P
//! is, in continuous time, ω_f² s/(s + ω_f)², a differentiator below the
//! bandwidth ω_f and a low-pass above it:
//!
//! * a step Δω of the reading gives ω̇̂_P = Δω ω_f² t e^{−ω_f t}, at most
//!   Δω ω_f/e (at ω_f = 50 rad/s and 1 rpm: 1.9 rad/s², 50 times less than
//!   differencing; in f_P1 below 1 % of η_P);
//! * white noise of σ per sample passes as σ √(T ω_f³/4) (0.6 rad/s² for
//!   σ = 1 rpm at 1 ms and 50 rad/s, against σ √2/T = 150 rad/s²
//!   differenced);
//! * a ramp is tracked without steady-state error in ω̂_P and ω̇̂_P (two
//!   integrators in the loop), a change of the engine's acceleration within
//!   a few 1/ω_f (the governed engine of hst-sim responds with about 80 ms).
//!
//! The controller uses ω̂_P, not the raw reading, wherever the law and the
//! observer need the pump speed (the supervisor checks the raw reading).

use core::f64::consts::TAU;

/// How the speed is obtained from the encoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedMethod {
    /// The tracking observer with model acceleration (the default).
    TrackingObserver,
    /// Counts differenced over one sample: ω = ΔN 2π/(N T). For comparison only.
    Difference,
}

/// The second-order tracking loop of the module docs on a sampled signal x:
/// the estimate x̂ and its rate v̂, predicted with a known second derivative
/// and corrected by the residual, both error poles at e^{−ω_b T}.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackingLoop {
    l1: f64,
    l2: f64,
    sample_time_s: f64,
    x: f64,
    v: f64,
}

impl TrackingLoop {
    /// A loop sampled every `sample_time_s` with bandwidth `bandwidth_rad_s`,
    /// at x̂ = v̂ = 0.
    pub fn new(sample_time_s: f64, bandwidth_rad_s: f64) -> Self {
        let p = libm::exp(-bandwidth_rad_s * sample_time_s);
        Self {
            l1: 1.0 - p * p,
            l2: (1.0 - p) * (1.0 - p),
            sample_time_s,
            x: 0.0,
            v: 0.0,
        }
    }

    /// Restarts at x̂ = `x`, v̂ = 0.
    pub fn start(&mut self, x: f64) {
        self.x = x;
        self.v = 0.0;
    }

    /// One sample: predict with the second derivative `accel` over the past
    /// sample, correct with the measurement `x_m`; returns v̂.
    pub fn update(&mut self, x_m: f64, accel: f64) -> f64 {
        let t = self.sample_time_s;
        let x_pred = self.x + t * self.v + 0.5 * t * t * accel;
        let v_pred = self.v + t * accel;
        let r = x_m - x_pred;
        self.x = x_pred + self.l1 * r;
        self.v = v_pred + self.l2 / t * r;
        self.v
    }

    /// The estimate x̂.
    pub fn value(&self) -> f64 {
        self.x
    }

    /// The estimated rate v̂.
    pub fn rate(&self) -> f64 {
        self.v
    }
}

/// Second-order angle tracking observer with acceleration feed-forward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedEstimator {
    method: SpeedMethod,
    rad_per_count: f64,
    tracking: TrackingLoop,
    last_count: i32,
    /// Accumulated counts since the start (unwrapped).
    counts: i64,
    /// ΔN 2π/(N T) of the last sample (the `Difference` method).
    difference_rad_s: f64,
    started: bool,
    differences: u64,
}

impl SpeedEstimator {
    /// An estimator for an encoder with `counts_per_rev` counts per motor
    /// revolution, sampled every `sample_time_s`, with bandwidth
    /// `bandwidth_rad_s` (both error poles at e^{−ω_b T}).
    pub fn new(counts_per_rev: u32, sample_time_s: f64, bandwidth_rad_s: f64) -> Self {
        Self::with_method(
            SpeedMethod::TrackingObserver,
            counts_per_rev,
            sample_time_s,
            bandwidth_rad_s,
        )
    }

    /// An estimator with the given method (`bandwidth_rad_s` is used by the
    /// tracking observer only).
    pub fn with_method(
        method: SpeedMethod,
        counts_per_rev: u32,
        sample_time_s: f64,
        bandwidth_rad_s: f64,
    ) -> Self {
        Self {
            method,
            rad_per_count: TAU / counts_per_rev as f64,
            tracking: TrackingLoop::new(sample_time_s, bandwidth_rad_s),
            last_count: 0,
            counts: 0,
            difference_rad_s: 0.0,
            started: false,
            differences: 0,
        }
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.started = false;
        self.differences = 0;
        self.counts = 0;
        self.difference_rad_s = 0.0;
        self.tracking.start(0.0);
    }

    /// The current speed estimate ω̂_M, rad/s.
    pub fn omega_rad_s(&self) -> f64 {
        match self.method {
            SpeedMethod::TrackingObserver => self.tracking.rate(),
            SpeedMethod::Difference => self.difference_rad_s,
        }
    }

    /// Whether the estimate has seen at least one encoder difference.
    pub fn has_difference(&self) -> bool {
        self.started && self.differences > 0
    }

    /// Takes the encoder count of this sample and the model acceleration
    /// `accel_rad_s2` over the past sample; returns ω̂_M. The first call
    /// initialises the estimator at rest, at the counted angle.
    pub fn update(&mut self, count: i32, accel_rad_s2: f64) -> f64 {
        if !self.started {
            self.started = true;
            self.last_count = count;
            self.counts = 0;
            self.difference_rad_s = 0.0;
            self.tracking.start(0.5 * self.rad_per_count);
            return 0.0;
        }
        self.differences = self.differences.saturating_add(1);
        let delta = count.wrapping_sub(self.last_count);
        self.counts += i64::from(delta);
        self.last_count = count;
        if self.method == SpeedMethod::Difference {
            self.difference_rad_s = f64::from(delta) * self.rad_per_count / self.sample_time_s();
            return self.difference_rad_s;
        }
        let theta_m = (self.counts as f64 + 0.5) * self.rad_per_count;
        self.tracking.update(theta_m, accel_rad_s2)
    }

    fn sample_time_s(&self) -> f64 {
        self.tracking.sample_time_s
    }
}

/// ω̂_P and ω̇̂_P from the sampled pump (engine) speed: the tracking loop
/// without feed-forward (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PumpSpeedEstimator {
    tracking: TrackingLoop,
    started: bool,
}

impl PumpSpeedEstimator {
    /// An estimator sampled every `sample_time_s` with bandwidth
    /// `bandwidth_rad_s` (ω_f: both error poles at e^{−ω_f T}).
    pub fn new(sample_time_s: f64, bandwidth_rad_s: f64) -> Self {
        Self {
            tracking: TrackingLoop::new(sample_time_s, bandwidth_rad_s),
            started: false,
        }
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.started = false;
        self.tracking.start(0.0);
    }

    /// Takes the pump speed reading of this sample, rad/s; returns
    /// (ω̂_P in rad/s, ω̇̂_P in rad/s²). The first call starts at the
    /// reading, at a constant speed.
    pub fn update(&mut self, pump_speed_rad_s: f64) -> (f64, f64) {
        if self.started {
            self.tracking.update(pump_speed_rad_s, 0.0);
        } else {
            self.started = true;
            self.tracking.start(pump_speed_rad_s);
        }
        (self.tracking.value(), self.tracking.rate())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count_of(theta: f64, n: u32) -> i32 {
        libm::floor(theta / TAU * n as f64) as i64 as i32
    }

    /// Speed error RMS of the estimator and of plain differencing on a
    /// quantised ramp-and-hold speed profile, with exact acceleration feed-forward.
    fn errors(bandwidth: f64) -> (f64, f64) {
        let (n, t) = (4096u32, 1e-3);
        let mut est = SpeedEstimator::new(n, t, bandwidth);
        let (mut theta, mut omega) = (0.0, 0.0);
        let (mut sq_est, mut sq_diff, mut samples) = (0.0, 0.0, 0);
        let mut prev_count = count_of(theta, n);
        est.update(prev_count, 0.0);
        for k in 1..3000 {
            let accel = if k < 1500 { 40.0 } else { 0.0 };
            theta += omega * t + 0.5 * accel * t * t;
            omega += accel * t;
            let c = count_of(theta, n);
            let w = est.update(c, accel);
            let diff = (c - prev_count) as f64 * TAU / n as f64 / t;
            prev_count = c;
            if k > 200 {
                sq_est += (w - omega) * (w - omega);
                sq_diff += (diff - omega) * (diff - omega);
                samples += 1;
            }
        }
        (
            libm::sqrt(sq_est / samples as f64),
            libm::sqrt(sq_diff / samples as f64),
        )
    }

    /// paper-notes §3: differencing over one 1 ms sample at 4096 counts/rev
    /// resolves the speed in steps of 2π/(N T) = 1.53 rad/s.
    #[test]
    fn differencing_quantum_is_two_pi_over_n_t() {
        let mut est = SpeedEstimator::with_method(SpeedMethod::Difference, 4096, 1e-3, 60.0);
        est.update(0, 0.0);
        let quantum = TAU / (4096.0 * 1e-3);
        assert!(libm::fabs(quantum - 1.534) < 1e-3);
        // 30 rad/s is 19.56 counts per sample: the estimate jumps between 19 and 20 quanta
        let (mut theta, mut seen) = (0.0, [false; 2]);
        for _ in 0..100 {
            theta += 30.0 * 1e-3;
            let w = est.update(count_of(theta, 4096), 0.0);
            let q = w / quantum;
            assert!(
                libm::fabs(q - libm::round(q)) < 1e-9,
                "not a multiple of the quantum: {w}"
            );
            seen[(libm::round(q) as i64 - 19) as usize] = true;
        }
        assert_eq!(seen, [true, true]);
    }

    #[test]
    fn estimator_beats_differencing_by_an_order_of_magnitude() {
        let (est, diff) = errors(60.0);
        assert!(diff > 0.3, "differencing noise {diff}");
        assert!(est < diff / 10.0, "estimator {est} vs differencing {diff}");
    }

    #[test]
    fn lower_bandwidth_passes_less_quantisation_noise() {
        assert!(errors(30.0).0 < errors(200.0).0);
    }

    #[test]
    fn counter_wrap_is_harmless() {
        let mut est = SpeedEstimator::new(4096, 1e-3, 60.0);
        let start = i32::MAX - 10;
        est.update(start, 0.0);
        let mut c = start;
        for _ in 0..2000 {
            c = c.wrapping_add(20); // 20 counts per ms: 30.68 rad/s
            est.update(c, 0.0);
        }
        let expect = 20.0 * TAU / 4096.0 / 1e-3;
        assert!(libm::fabs(est.omega_rad_s() - expect) < 1e-6);
    }

    /// The engine speed as a J1939 CAN signal gives it: 0.125 rpm steps
    /// (rounded), with Gaussian noise of `noise_rpm` (a seeded xorshift and
    /// Box–Muller), in rad/s.
    struct EngineSpeedReading {
        state: u64,
        noise_rpm: f64,
    }

    const RPM: f64 = TAU / 60.0;

    impl EngineSpeedReading {
        fn uniform(&mut self) -> f64 {
            self.state ^= self.state << 13;
            self.state ^= self.state >> 7;
            self.state ^= self.state << 17;
            ((self.state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn read(&mut self, true_rad_s: f64) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            let gauss = libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(TAU * u2);
            let rpm = true_rad_s / RPM + self.noise_rpm * gauss;
            libm::round(rpm / 0.125) * 0.125 * RPM
        }
    }

    /// The pump's share of f_P1 (eq. 17), (2/C_H) Ṽ_P α̃_P ω̇_P at full
    /// stroke on the reference vehicle, as a fraction of the paper's
    /// η_P = 2·10⁹ Pa/s² (20 000 bar/s²).
    fn f_p1_over_eta_p(pump_accel_rad_s2: f64) -> f64 {
        let p = crate::params::DriveParams::REFERENCE;
        let f_p1 =
            2.0 / p.capacitance_m3_per_pa * p.pump_displacement_m3_per_rad * pump_accel_rad_s2;
        libm::fabs(f_p1) / 2e9
    }

    /// A single 1 rpm step of the reading: differenced it puts half of η_P
    /// into f_P1 for one sample; through the estimator less than 1 %.
    #[test]
    fn a_one_rpm_step_of_the_engine_speed_stays_below_one_percent_of_eta_p() {
        let (ts, w0) = (1e-3, 2000.0 * RPM);
        let mut est = PumpSpeedEstimator::new(ts, 50.0);
        let (mut worst, mut worst_diff, mut prev) = (0.0f64, 0.0f64, w0);
        for k in 0..2000 {
            let w = if k < 500 { w0 } else { w0 + RPM };
            let (_, accel) = est.update(w);
            worst = worst.max(f_p1_over_eta_p(accel));
            worst_diff = worst_diff.max(f_p1_over_eta_p((w - prev) / ts));
            prev = w;
        }
        assert!(worst_diff > 0.4, "differencing: {worst_diff}");
        assert!(worst < 0.01, "estimator: {worst} of η_P");
        // and the speed itself settles on the new reading
        let (w, accel) = est.update(w0 + RPM);
        assert!(libm::fabs(w - (w0 + RPM)) < 1e-9 && libm::fabs(accel) < 1e-6);
    }

    /// A real engine-speed ramp (1000 → 2000 rpm in 1 s, 105 rad/s²) read
    /// through 0.125 rpm steps with 1 rpm of noise: ω̇̂_P within 3 % of the
    /// ramp once the loop has settled (0.15 s), and at constant speed the
    /// noise in f_P1 stays below 1 % of η_P (differencing: far above 20 %).
    #[test]
    fn an_engine_speed_ramp_is_tracked_through_quantisation_and_noise() {
        let ts = 1e-3;
        let mut reading = EngineSpeedReading {
            state: 0x9e37_79b9_7f4a_7c15,
            noise_rpm: 1.0,
        };
        let mut est = PumpSpeedEstimator::new(ts, 50.0);
        let slope = 1000.0 * RPM; // per second
        let (mut worst_ramp, mut worst_still, mut worst_diff) = (0.0f64, 0.0f64, 0.0f64);
        let mut prev = reading.read(1000.0 * RPM);
        for k in 0..3000 {
            let t = k as f64 * ts;
            let truth = 1000.0 * RPM + slope * crate::math::clamp(t - 0.5, 0.0, 1.0);
            let w = reading.read(truth);
            let (w_hat, accel) = est.update(w);
            if (0.65..1.5).contains(&t) {
                worst_ramp = worst_ramp.max(libm::fabs(accel / slope - 1.0));
                assert!(libm::fabs(w_hat - truth) < 2.0 * RPM, "ω̂_P lags at {t} s");
            }
            if t > 1.7 {
                worst_still = worst_still.max(f_p1_over_eta_p(accel));
                worst_diff = worst_diff.max(f_p1_over_eta_p((w - prev) / ts));
            }
            prev = w;
        }
        assert!(worst_ramp < 0.03, "ramp: {worst_ramp}");
        assert!(worst_still < 0.01, "noise in f_P1: {worst_still} of η_P");
        assert!(worst_diff > 0.2, "differencing: {worst_diff}");
    }
}
