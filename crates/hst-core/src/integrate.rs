//! Integrators for the sampled-data loop: classic RK4 with a fixed number of
//! substeps per controller sample, and Dormand–Prince 5(4) with step-size
//! control. Both integrate over exactly one sample interval and restart at
//! every sample instant, where the held input jumps: no step ever straddles a
//! sample instant. The caller owns the loop and the clock.

/// A system ẋ = f(t, x) of N first-order ODEs.
pub trait OdeSystem<const N: usize> {
    /// The right-hand side f(t, x).
    fn rate(&self, t: f64, x: &[f64; N]) -> [f64; N];
}

#[inline]
fn axpy<const N: usize>(x: &[f64; N], a: f64, k: &[f64; N]) -> [f64; N] {
    let mut out = *x;
    for i in 0..N {
        out[i] += a * k[i];
    }
    out
}

/// Classic 4th-order Runge–Kutta with `substeps` equal steps per interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk4 {
    /// Number of equal steps per call of [`Rk4::advance`] (at least 1).
    pub substeps: u32,
}

impl Rk4 {
    /// Integrates from (t0, x0) over `h`; returns x(t0 + h). Uses
    /// 4·`substeps` evaluations of the right-hand side.
    pub fn advance<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        x0: &[f64; N],
        h: f64,
    ) -> [f64; N] {
        self.advance_from(sys, t0, x0, &sys.rate(t0, x0), h)
    }

    /// As [`Rk4::advance`], with the rate at (t0, x0) already known (the
    /// caller evaluated it for another purpose): 4·`substeps` − 1 evaluations.
    pub fn advance_from<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        x0: &[f64; N],
        rate0: &[f64; N],
        h: f64,
    ) -> [f64; N] {
        let n = if self.substeps == 0 { 1 } else { self.substeps };
        let dt = h / n as f64;
        let mut x = *x0;
        for j in 0..n {
            let t = t0 + j as f64 * dt;
            let k1 = if j == 0 { *rate0 } else { sys.rate(t, &x) };
            let k2 = sys.rate(t + 0.5 * dt, &axpy(&x, 0.5 * dt, &k1));
            let k3 = sys.rate(t + 0.5 * dt, &axpy(&x, 0.5 * dt, &k2));
            let k4 = sys.rate(t + dt, &axpy(&x, dt, &k3));
            for i in 0..N {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        x
    }
}

/// Why an adaptive integration gave up.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum IntegrateError {
    /// The step size fell below the smallest admissible one at time `t_s`.
    StepSizeTooSmall {
        /// Time reached.
        t_s: f64,
    },
    /// The state or its rate became NaN or infinite at time `t_s`.
    NonFinite {
        /// Time reached.
        t_s: f64,
    },
    /// More than the allowed number of steps in one interval, at time `t_s`.
    TooManySteps {
        /// Time reached.
        t_s: f64,
    },
}

impl core::fmt::Display for IntegrateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::StepSizeTooSmall { t_s } => write!(f, "step size too small at {t_s:.6} s"),
            Self::NonFinite { t_s } => write!(f, "met a non-finite state at {t_s:.6} s"),
            Self::TooManySteps { t_s } => write!(f, "took too many steps at {t_s:.6} s"),
        }
    }
}

impl core::error::Error for IntegrateError {}

/// Counters of one adaptive interval.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Accepted steps.
    pub accepted: u32,
    /// Rejected steps.
    pub rejected: u32,
    /// Right-hand-side evaluations.
    pub evaluations: u32,
}

/// Dormand–Prince 5(4) with an embedded error estimate and step-size control
/// (Hairer, Nørsett, Wanner: Solving ODEs I, §II.4 and II.5).
///
/// The error of a step is measured per component against
/// `abs_tol[i] + rel_tol·max(|x_i|, |x_new,i|)` in the RMS norm; a step is
/// accepted when that norm is ≤ 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dopri5<const N: usize> {
    /// Relative tolerance.
    pub rel_tol: f64,
    /// Absolute tolerance per component, in the component's unit.
    pub abs_tol: [f64; N],
    /// Largest number of steps (accepted or rejected) in one interval.
    pub max_steps: u32,
    /// The step size the last interval ended with; the next interval starts
    /// from it (0: choose one).
    pub h_guess: f64,
}

// Butcher tableau of Dormand–Prince 5(4).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error coefficients: 5th-order weights minus the embedded 4th-order ones.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

impl<const N: usize> Dopri5<N> {
    /// An integrator with the given tolerances.
    pub fn new(rel_tol: f64, abs_tol: [f64; N]) -> Self {
        Self {
            rel_tol,
            abs_tol,
            max_steps: 100_000,
            h_guess: 0.0,
        }
    }

    /// Integrates from (t0, x0) over exactly `h` (the last step is shortened
    /// to land on t0 + h); returns x(t0 + h) and the step counters.
    pub fn advance<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &[f64; N],
        h: f64,
    ) -> Result<([f64; N], StepStats), IntegrateError> {
        let mut stats = StepStats::default();
        let t_end = t0 + h;
        let mut t = t0;
        let mut x = *x0;
        // The input jumps at the sample instant: the first stage is recomputed.
        let mut k1 = sys.rate(t, &x);
        stats.evaluations += 1;
        let mut dt = if self.h_guess > 0.0 { self.h_guess } else { h };
        let h_min = 1e-14 * libm::fmax(libm::fabs(t_end), 1.0);
        while t < t_end {
            if stats.accepted + stats.rejected >= self.max_steps {
                return Err(IntegrateError::TooManySteps { t_s: t });
            }
            let last = t + dt >= t_end;
            let step = if last { t_end - t } else { dt };
            let k2 = sys.rate(t + C2 * step, &axpy(&x, step * A21, &k1));
            let mut y = x;
            for i in 0..N {
                y[i] = x[i] + step * (A31 * k1[i] + A32 * k2[i]);
            }
            let k3 = sys.rate(t + C3 * step, &y);
            for i in 0..N {
                y[i] = x[i] + step * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            let k4 = sys.rate(t + C4 * step, &y);
            for i in 0..N {
                y[i] = x[i] + step * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            let k5 = sys.rate(t + C5 * step, &y);
            for i in 0..N {
                y[i] = x[i]
                    + step * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let k6 = sys.rate(t + step, &y);
            let mut x_new = x;
            for i in 0..N {
                x_new[i] =
                    x[i] + step * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
            }
            let k7 = sys.rate(t + step, &x_new);
            stats.evaluations += 6;
            let mut err_sq = 0.0;
            let mut finite = true;
            for i in 0..N {
                let e = step
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sc = self.abs_tol[i]
                    + self.rel_tol * libm::fmax(libm::fabs(x[i]), libm::fabs(x_new[i]));
                let r = e / sc;
                err_sq += r * r;
                finite &= x_new[i].is_finite() && k7[i].is_finite();
            }
            if !finite {
                return Err(IntegrateError::NonFinite { t_s: t });
            }
            let err = libm::sqrt(err_sq / N as f64);
            // Step-size factor with safety 0.9, limited to [0.2, 5].
            let factor = if err == 0.0 {
                5.0
            } else {
                crate::math::clamp(0.9 * libm::pow(err, -0.2), 0.2, 5.0)
            };
            if err <= 1.0 {
                stats.accepted += 1;
                t = if last { t_end } else { t + step };
                x = x_new;
                k1 = k7; // first same as last
                dt = if last && factor >= 1.0 {
                    // a shortened last step says little about the next one
                    libm::fmax(dt, step * factor)
                } else {
                    step * factor
                };
            } else {
                stats.rejected += 1;
                dt = step * factor;
                if dt < h_min {
                    return Err(IntegrateError::StepSizeTooSmall { t_s: t });
                }
            }
        }
        self.h_guess = dt;
        Ok((x, stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator ẍ = −ω² x with x(0) = 1, ẋ(0) = 0: x = cos ωt.
    struct Oscillator {
        omega: f64,
    }

    impl OdeSystem<2> for Oscillator {
        fn rate(&self, _t: f64, x: &[f64; 2]) -> [f64; 2] {
            [x[1], -self.omega * self.omega * x[0]]
        }
    }

    impl Oscillator {
        fn exact(&self, t: f64) -> [f64; 2] {
            [
                libm::cos(self.omega * t),
                -self.omega * libm::sin(self.omega * t),
            ]
        }
    }

    /// A non-autonomous problem ẋ = −x + sin t, x(0) = 0:
    /// x = (sin t − cos t + e^{−t})/2.
    struct Forced;

    impl OdeSystem<1> for Forced {
        fn rate(&self, t: f64, x: &[f64; 1]) -> [f64; 1] {
            [-x[0] + libm::sin(t)]
        }
    }

    fn forced_exact(t: f64) -> f64 {
        0.5 * (libm::sin(t) - libm::cos(t) + libm::exp(-t))
    }

    fn rk4_error(substeps: u32) -> f64 {
        let sys = Oscillator { omega: 2.0 };
        let rk = Rk4 { substeps };
        // 100 "samples" of 0.05 s: a restart at each, as in the loop
        let mut x = [1.0, 0.0];
        for k in 0..100 {
            x = rk.advance(&sys, k as f64 * 0.05, &x, 0.05);
        }
        let e = sys.exact(5.0);
        libm::fabs(x[0] - e[0]).max(libm::fabs(x[1] - e[1]))
    }

    #[test]
    fn rk4_global_error_falls_as_h_to_the_fourth() {
        let mut prev = rk4_error(1);
        for substeps in [2, 4, 8] {
            let err = rk4_error(substeps);
            let order = libm::log2(prev / err);
            assert!((3.8..4.2).contains(&order), "observed order {order}");
            prev = err;
        }
    }

    #[test]
    fn rk4_is_exact_at_fourth_order_on_a_non_autonomous_problem() {
        let rk = Rk4 { substeps: 4 };
        let mut x = [0.0];
        for k in 0..200 {
            x = rk.advance(&Forced, k as f64 * 0.01, &x, 0.01);
        }
        assert!(libm::fabs(x[0] - forced_exact(2.0)) < 1e-11);
    }

    #[test]
    fn dopri5_meets_its_tolerance() {
        let sys = Oscillator { omega: 2.0 };
        for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
            let mut dp = Dopri5::new(tol, [tol; 2]);
            let mut x = [1.0, 0.0];
            for k in 0..100 {
                let (xn, stats) = dp.advance(&sys, k as f64 * 0.05, &x, 0.05).unwrap();
                assert!(stats.accepted >= 1);
                x = xn;
            }
            let e = sys.exact(5.0);
            let err = libm::fabs(x[0] - e[0]).max(libm::fabs(x[1] - e[1]) / 2.0);
            // global error over 100 restarts stays within a small multiple of the local tolerance
            assert!(err < 50.0 * tol, "tol {tol}: error {err}");
        }
    }

    #[test]
    fn dopri5_takes_larger_steps_for_looser_tolerances() {
        let sys = Oscillator { omega: 2.0 };
        let evals = |tol: f64| {
            let mut dp = Dopri5::new(tol, [tol; 2]);
            let (_, s) = dp.advance(&sys, 0.0, &[1.0, 0.0], 5.0).unwrap();
            s.evaluations
        };
        assert!(evals(1e-4) < evals(1e-10));
    }

    #[test]
    fn dopri5_reports_non_finite_state() {
        struct Blowup;
        impl OdeSystem<1> for Blowup {
            fn rate(&self, _t: f64, x: &[f64; 1]) -> [f64; 1] {
                [x[0] * x[0]]
            }
        }
        let mut dp = Dopri5::new(1e-6, [1e-6]);
        dp.max_steps = 10_000;
        // x = 1/(1 − t) blows up at t = 1
        let r = dp.advance(&Blowup, 0.0, &[1.0], 2.0);
        assert!(r.is_err(), "{r:?}");
    }
}
