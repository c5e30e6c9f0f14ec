//! A test rig that is not hst: eq. 11–16 written out here from the paper
//! (in data-sheet units, converted here), integrated by its own RK4 at 20
//! steps per log sample, logged at its own sampling (any interval, with
//! jitter) with its own sensors: 0.1 bar of Gaussian noise per line, a
//! quantising 4096-count encoder, noisy angle sensors; the valves get the
//! commands as logged (6 decimals). Its logs are what `hst replay` and
//! `hst fit` are tested on (`the_rig_and_the_plant_agree_exactly_at_the_truth`
//! in `measured.rs`: without noise, hst's plant follows it to 10⁻⁹ bar).

use std::f64::consts::TAU;
use std::fmt::Write as _;

/// The rig's machine, data-sheet units (the keys of `[plant]`).
#[derive(Clone, Debug)]
pub struct Machine {
    pub pump_cc: f64,
    pub motor_cc: f64,
    pub pump_rpm: f64,
    pub line_volume_l: f64,
    pub bulk_modulus_bar: f64,
    pub charge_bar: f64,
    pub internal_leakage: f64,
    pub external_leakage_a: f64,
    pub external_leakage_b: f64,
    pub pump_time_constant_s: f64,
    pub motor_time_constant_s: f64,
    pub motor_min: f64,
    pub motor_inertia: f64,
    pub gearbox_inertia: f64,
    pub axle_inertia: f64,
    pub mass_kg: f64,
    pub wheel_radius_m: f64,
    pub gearbox_ratio: f64,
    pub axle_ratio: f64,
    pub shaft_damping: f64,
    pub motor_friction_nm: f64,
    pub gearbox_friction_nm: f64,
    pub friction_smoothing: f64,
    pub rolling_resistance: f64,
}

impl Machine {
    /// The reference vehicle (`docs/reference-parameters.md`).
    pub fn reference() -> Self {
        Self {
            pump_cc: 56.0,
            motor_cc: 80.0,
            pump_rpm: 2000.0,
            line_volume_l: 2.0,
            bulk_modulus_bar: 10000.0,
            charge_bar: 20.0,
            internal_leakage: 1.5e-12,
            external_leakage_a: 5e-13,
            external_leakage_b: 5e-13,
            pump_time_constant_s: 0.1,
            motor_time_constant_s: 0.1,
            motor_min: 0.25,
            motor_inertia: 0.008,
            gearbox_inertia: 0.5,
            axle_inertia: 1.0,
            mass_kg: 6000.0,
            wheel_radius_m: 0.6,
            gearbox_ratio: 2.5,
            axle_ratio: 10.0,
            shaft_damping: 5.0,
            motor_friction_nm: 10.0,
            gearbox_friction_nm: 5.0,
            friction_smoothing: 0.1,
            rolling_resistance: 0.03,
        }
    }
}

/// How the rig logs.
#[derive(Clone, Debug)]
pub struct Logging {
    pub duration_s: f64,
    /// Mean interval between rows, s.
    pub interval_s: f64,
    /// Each interval is interval_s (1 ± jitter·U(−1, 1)).
    pub jitter: f64,
    pub pressure_noise_bar: f64,
    pub angle_noise: f64,
    pub counts_per_rev: f64,
    /// `encoder_count` instead of `omega_m_rad_s`.
    pub encoder: bool,
    /// `dp_bar` instead of `p_a_bar`, `p_b_bar`.
    pub dp_only: bool,
    /// Log the commands `u_p`, `u_m`.
    pub commands: bool,
    /// Log the angles `alpha_p`, `alpha_m`.
    pub angles: bool,
    /// The engine's speed swings by this much (0.3 Hz sine), rpm; logged as
    /// `pump_speed_rpm` when not 0.
    pub pump_speed_swing_rpm: f64,
    pub seed: u64,
}

impl Default for Logging {
    fn default() -> Self {
        Self {
            duration_s: 12.0,
            interval_s: 1e-3,
            jitter: 0.0,
            pressure_noise_bar: 0.1,
            angle_noise: 0.002,
            counts_per_rev: 4096.0,
            encoder: true,
            dp_only: false,
            commands: true,
            angles: true,
            pump_speed_swing_rpm: 0.0,
            seed: 1,
        }
    }
}

/// Fixed-seed xorshift with Box–Muller.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * a.ln()).sqrt() * (TAU * b).cos()
    }
}

/// The commands: slow ramps between random levels with small steps on top
/// (so that the servos' lags show), both valves; what an engineer drives a
/// rig with to identify it. Piecewise constant between rows.
struct Excitation {
    rng: Rng,
    up: (f64, f64),
    um: (f64, f64),
    next_change_s: f64,
    step: (f64, f64),
    next_step_s: f64,
}

impl Excitation {
    fn new(seed: u64) -> Self {
        Self {
            rng: Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1),
            up: (0.0, 0.0),
            um: (1.0, 1.0),
            next_change_s: 0.3,
            step: (0.0, 0.0),
            next_step_s: 0.5,
        }
    }

    /// (u_P, u_M) at t, called with increasing t.
    fn at(&mut self, t: f64, dt: f64) -> (f64, f64) {
        if t >= self.next_change_s {
            self.up.1 = -0.2 + 0.7 * self.rng.uniform();
            self.um.1 = 0.5 + 0.5 * self.rng.uniform();
            self.next_change_s = t + 1.0 + 1.5 * self.rng.uniform();
        }
        if t >= self.next_step_s {
            self.step = (
                0.03 * (self.rng.uniform() - 0.5),
                0.06 * (self.rng.uniform() - 0.5),
            );
            self.next_step_s = t + 0.3 + 0.4 * self.rng.uniform();
        }
        let ramp = |v: &mut (f64, f64), rate: f64| {
            let d = (v.1 - v.0).clamp(-rate * dt, rate * dt);
            v.0 += d;
            v.0
        };
        let up = ramp(&mut self.up, 0.08);
        let um = ramp(&mut self.um, 0.1);
        (up + self.step.0, (um + self.step.1).clamp(0.3, 1.0))
    }
}

/// The state: Δp, ω_M, θ_M.
type State = [f64; 3];

struct Si {
    vp: f64,
    vm: f64,
    c: f64,
    pc: f64,
    k_il: f64,
    k_ea: f64,
    k_eb: f64,
    j: f64,
    d: f64,
    fm: f64,
    fg: f64,
    ig: f64,
    eps: f64,
    load: f64,
}

impl Si {
    fn of(m: &Machine) -> Self {
        let (ig, ia, r) = (m.gearbox_ratio, m.axle_ratio, m.wheel_radius_m);
        Self {
            vp: m.pump_cc * 1e-6 / TAU,
            vm: m.motor_cc * 1e-6 / TAU,
            c: m.line_volume_l * 1e-3 / (m.bulk_modulus_bar * 1e5),
            pc: m.charge_bar * 1e5,
            k_il: m.internal_leakage,
            k_ea: m.external_leakage_a,
            k_eb: m.external_leakage_b,
            j: m.motor_inertia
                + m.gearbox_inertia / (ig * ig)
                + (m.axle_inertia + m.mass_kg * r * r) / (ia * ia * ig * ig),
            d: m.shaft_damping / (ig * ig),
            fm: m.motor_friction_nm,
            fg: m.gearbox_friction_nm,
            ig,
            eps: m.friction_smoothing,
            load: m.rolling_resistance * m.mass_kg * 9.81 * r / (ia * ig),
        }
    }

    /// eq. 11, 12, 15 with the angles and the pump speed given.
    fn rate(&self, x: &State, ap: f64, am: f64, wp: f64) -> State {
        let (dp, w) = (x[0], x[1]);
        let pa = self.pc + dp.max(0.0);
        let pb = self.pc + (-dp).max(0.0);
        let q_u = 2.0 * self.k_il * dp + self.k_ea * pa - self.k_eb * pb;
        let tau_u = self.fm * (w / self.eps).tanh()
            + self.fg * (w / (self.ig * self.eps)).tanh()
            + self.load;
        [
            (2.0 * (self.vp * ap * wp - self.vm * am * w) - q_u) / self.c,
            (self.vm * dp * am - self.d * w - tau_u) / self.j,
            w,
        ]
    }
}

/// The servo (eq. 13–14) from `a0` under the held `u` after τ: the
/// exponential approach, stopped at the stops.
fn servo(a0: f64, u: f64, t: f64, tau: f64, lo: f64, hi: f64) -> f64 {
    (u + (a0 - u) * (-tau / t).exp()).clamp(lo, hi)
}

/// The rig's log of `machine` as CSV text, and the true (Δp bar, ω rad/s)
/// at each row.
pub fn log(machine: &Machine, logging: &Logging) -> (String, Vec<(f64, f64)>) {
    let si = Si::of(machine);
    let mut rng = Rng(logging.seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1);
    let mut exc = Excitation::new(logging.seed);
    let mut csv = String::from("t_s");
    for (on, cols) in [
        (logging.commands, "u_p,u_m"),
        (logging.angles, "alpha_p,alpha_m"),
        (!logging.dp_only, "p_a_bar,p_b_bar"),
        (logging.dp_only, "dp_bar"),
        (logging.encoder, "encoder_count"),
        (!logging.encoder, "omega_m_rad_s"),
        (logging.pump_speed_swing_rpm != 0.0, "pump_speed_rpm"),
    ] {
        if on {
            csv.push(',');
            csv.push_str(cols);
        }
    }
    csv.push('\n');
    let mut truth = Vec::new();
    let (mut x, mut ap, mut am): (State, f64, f64) = ([0.0; 3], 0.0, 1.0);
    let mut t = 0.0;
    while t <= logging.duration_s {
        let dt = logging.interval_s * (1.0 + logging.jitter * (2.0 * rng.uniform() - 1.0));
        // the commands as the ECU sends them, in the log's 6 decimals: the
        // valves get what the log says (a log rounded after the fact would
        // be an input error of up to 5e-7, which shifts Δp by ~1e-3 bar,
        // and the fitted values by up to a third of their standard errors)
        let (up, um) = exc.at(t, dt);
        let (up, um) = ((up * 1e6).round() / 1e6, (um * 1e6).round() / 1e6);
        // the row at t: the sensors, then the commands the ECU gives at t
        let pa = si.pc + x[0].max(0.0);
        let pb = si.pc + (-x[0]).max(0.0);
        let noise = logging.pressure_noise_bar;
        let (ma, mb) = (
            pa * 1e-5 + noise * rng.gauss(),
            pb * 1e-5 + noise * rng.gauss(),
        );
        let mut row = format!("{t:.9}");
        if logging.commands {
            write!(row, ",{up:.6},{um:.6}").unwrap();
        }
        if logging.angles {
            let n = logging.angle_noise;
            write!(
                row,
                ",{:.6},{:.6}",
                ap + n * rng.gauss(),
                am + n * rng.gauss()
            )
            .unwrap();
        }
        if logging.dp_only {
            write!(row, ",{:.4}", ma - mb).unwrap();
        } else {
            write!(row, ",{ma:.4},{mb:.4}").unwrap();
        }
        if logging.encoder {
            write!(row, ",{}", (x[2] / TAU * logging.counts_per_rev).floor()).unwrap();
        } else {
            write!(row, ",{:.6}", x[1]).unwrap();
        }
        let swing = logging.pump_speed_swing_rpm;
        let wp_rpm = |t: f64| machine.pump_rpm + swing * (TAU * 0.3 * t).sin();
        if swing != 0.0 {
            write!(row, ",{:.4}", wp_rpm(t)).unwrap();
        }
        csv.push_str(&row);
        csv.push('\n');
        truth.push((x[0] * 1e-5, x[1]));
        // to the next row: RK4, 20 steps, the servos exact under the held commands
        let m = machine;
        let h = dt / 20.0;
        let angles = |tau: f64| {
            (
                servo(ap, up, m.pump_time_constant_s, tau, -1.0, 1.0),
                servo(am, um, m.motor_time_constant_s, tau, m.motor_min, 1.0),
            )
        };
        for k in 0..20 {
            let tau = k as f64 * h;
            let f = |tau: f64, x: &State| {
                let (a, b) = angles(tau);
                si.rate(x, a, b, wp_rpm(t + tau) * TAU / 60.0)
            };
            let add =
                |x: &State, k: &State, s: f64| [x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2]];
            let k1 = f(tau, &x);
            let k2 = f(tau + h / 2.0, &add(&x, &k1, h / 2.0));
            let k3 = f(tau + h / 2.0, &add(&x, &k2, h / 2.0));
            let k4 = f(tau + h, &add(&x, &k3, h));
            for i in 0..3 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        (ap, am) = angles(dt);
        t += dt;
    }
    (csv, truth)
}
