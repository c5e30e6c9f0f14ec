//! Motor-speed estimation from a quantised incremental encoder.
//!
//! Differencing the encoder angle over one sample gives quantisation noise of
//! ±2π/(N·T_s) (±1.5 rad/s at 4096 counts/rev and 1 ms: three times the
//! paper's whole speed error bound; paper-notes §3). Instead a second-order
//! tracking observer runs on the angle, driven by the model's acceleration:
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

use core::f64::consts::TAU;

/// How the speed is obtained from the encoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedMethod {
    /// The tracking observer with model acceleration (the default).
    TrackingObserver,
    /// Counts differenced over one sample: ω = ΔN 2π/(N T). For comparison only.
    Difference,
}

/// Second-order angle tracking observer with acceleration feed-forward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedEstimator {
    method: SpeedMethod,
    rad_per_count: f64,
    l1: f64,
    l2: f64,
    sample_time_s: f64,
    last_count: i32,
    /// Accumulated counts since the start (unwrapped).
    counts: i64,
    theta_hat: f64,
    omega_hat: f64,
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
        let p = libm::exp(-bandwidth_rad_s * sample_time_s);
        Self {
            method,
            rad_per_count: TAU / counts_per_rev as f64,
            l1: 1.0 - p * p,
            l2: (1.0 - p) * (1.0 - p),
            sample_time_s,
            last_count: 0,
            counts: 0,
            theta_hat: 0.0,
            omega_hat: 0.0,
            started: false,
            differences: 0,
        }
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.started = false;
        self.differences = 0;
        self.counts = 0;
        self.theta_hat = 0.0;
        self.omega_hat = 0.0;
    }

    /// The current speed estimate ω̂_M, rad/s.
    pub fn omega_rad_s(&self) -> f64 {
        self.omega_hat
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
            self.theta_hat = 0.5 * self.rad_per_count;
            self.omega_hat = 0.0;
            return self.omega_hat;
        }
        self.differences = self.differences.saturating_add(1);
        let delta = count.wrapping_sub(self.last_count);
        self.counts += i64::from(delta);
        self.last_count = count;
        if self.method == SpeedMethod::Difference {
            self.omega_hat = f64::from(delta) * self.rad_per_count / self.sample_time_s;
            return self.omega_hat;
        }
        let theta_m = (self.counts as f64 + 0.5) * self.rad_per_count;
        let t = self.sample_time_s;
        let theta_pred = self.theta_hat + t * self.omega_hat + 0.5 * t * t * accel_rad_s2;
        let omega_pred = self.omega_hat + t * accel_rad_s2;
        let r = theta_m - theta_pred;
        self.theta_hat = theta_pred + self.l1 * r;
        self.omega_hat = omega_pred + self.l2 / t * r;
        self.omega_hat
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
}
