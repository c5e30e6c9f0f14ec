//! The model-based front end: an extended Kalman filter on the drive's own
//! model that fuses both line pressures, the encoder, the measured tilt
//! angles and the pump speed into Δp̂, ω̂_M and the disturbances q̂_U, τ̂_U,
//! with their covariance.
//!
//! # State and model
//!
//! x = [Δp, ω_M, θ_M, δq, δτ, δτ̇, δk]ᵀ (Pa, rad/s, rad, m³/s, N·m, N·m/s,
//! m³/(s·Pa)). The disturbances are the nominal model's plus a deviation:
//!
//! q_U = q_U,nom(Δp) + δq + δk Δp,   τ_U = τ_U,nom(ω_M) + δτ
//!
//! with q_U,nom of eq. 12 (the leakages) and τ_U,nom of eq. 15 (the friction
//! with its breakaway at rest, and the load): what the model knows is
//! predicted, only the deviation is estimated; δk is a leak that grows with
//! the pressure (a worn or opened cross-port path: `paper-leak`), δq what
//! does not. With the tilt angles α̃_P, α̃_M and the pump speed ω_P as
//! measured inputs (eq. 11 and 15 are linear in the states given those, but
//! for the friction's tanh, the leakage's change of line and δk Δp):
//!
//! Δṗ   = (2/C_H)(Ṽ_P α̃_P ω_P − Ṽ_M α̃_M ω_M) − (q_U,nom(Δp) + δq + δk Δp)/C_H    (11)
//! ω̇_M  = (Ṽ_M α̃_M Δp − d_V ω_M − τ_U,nom(ω_M) − δτ)/J_V                (15)
//! θ̇_M  = ω_M
//! δq̇   = w_q,   δτ̇ = δτ̇ + w_τ,   d(δτ̇)/dt = w_r,   δk̇ = w_k
//!
//! δq and δk are random walks (intensities S_q, m⁶/s³, and S_k), δτ an
//! integrated random walk (S_r on its rate, N²·m²/s³) plus a random walk of
//! its own (S_τ, N²·m²/s): a ramp of the torque (the +10 % mass of the
//! paper study is 0.35 kg·m² × ω̇_M) is followed without lag.
//!
//! # Discretisation
//!
//! At sample k the inputs u_{k−1} = (α̃_P, α̃_M, ω_P) of the last sample and
//! u_k of this one are both measured, so the prediction over the past
//! sample uses both (the tilt angles move during it): the mean by Heun's
//! method (explicit trapezoid, second order),
//!
//! x̃ = x + T f(x, u_{k−1}),   x⁻ = x + (T/2)(f(x, u_{k−1}) + f(x̃, u_k)),
//!
//! and the covariance with F = I + T A, A = ∂f/∂x at (x, ½(u_{k−1} + u_k)):
//!
//! P⁻ = F (P + Q T/2) Fᵀ + Q T/2,   Q = diag(0, 0, 0, S_q, S_τ, S_r, S_k)
//!
//! (the trapezoidal rule for ∫ e^{Aτ} Q e^{Aᵀτ} dτ). F to first order: at
//! 1 kHz the model's fastest rate on the reference vehicle (the friction's
//! breakaway at rest, 34 1/s) times T is 0.034, so the second-order term
//! would change the covariance by a few per cent at the cost of a sparse
//! matrix square each step; the mean, which the law uses, is second order. A is sparse ([`A_ENTRIES`]): F P Fᵀ is computed
//! on its non-zero entries only.
//!
//! # Measurements
//!
//! * Δp from the two line sensors: z_p = p_A − p_B, variance R_p = 2σ_p²
//!   (σ_p the controller's own setting for one sensor, not the simulation's);
//! * the encoder as a quantised angle: z_θ = (N + ½) 2π/n, the centre of the
//!   counted interval, variance R_θ = (2π/n)²/12.
//!
//! They are uncorrelated, so they are applied one after the other as scalar
//! updates: with c = P hᵀ (a column of P), s = c_i + R, ν = z − x⁻_i,
//! x = x⁻ + c ν/s, P = P − c cᵀ/s (symmetric by construction). θ is kept
//! relative to the last count (re-referenced after each update), so that
//! neither the counter's wrap nor a long run costs precision.
//!
//! # Steps of the leakage
//!
//! A leak that opens at once (`paper-leak`: a cross-port valve) would take
//! the random walk of δk a long time to follow. Before the Δp update, a
//! generalised likelihood-ratio test looks at the last [`JUMP_WINDOW`] Δp
//! innovations ν_j (variance S_j) for a step of the flow that began n
//! samples ago: it would make ν_j grow by β per sample since, and the
//! ratio λ_n = a_n²/b_n (a_n = Σ (n + 1 − j) ν_j/S_j, b_n = Σ (n + 1 − j)²/S_j)
//! is the evidence for it, over onsets n ≥ 1: an onset at this very sample
//! (n = 0) rests on one innovation alone, and leaving it out raises the
//! level a single outlier of the noise must reach by √(5/4) (λ_1 of an
//! outlier is 4/5 of its λ_0), while a step that began a sample earlier is
//! seen as soon as before. Where the largest λ_n exceeds the threshold h,
//! the step β̂ = a_n/b_n (Pa per sample, variance 1/b_n) is taken into δk
//! (δq below |Δp̂| = 10 bar, where a coefficient cannot be told), with its
//! uncertainty in P, and the test starts again.
//!
//! # Start from rest
//!
//! The filter starts at the first measured Δp, at rest (ω̂_M = 0 with a
//! standard deviation of one count per second), within the counted
//! interval, with the nominal disturbances (δq = δτ = δτ̇ = 0) known to a
//! third of the supervision's plausible ranges. The speed then does not
//! depend on when the first counts arrive: at a fraction of a count per
//! sample the flow Ṽ_M α̃_M ω_M shows in Δp and the friction's breakaway is
//! in τ_U,nom(ω̂_M).

use crate::model;
use crate::params::DriveParams;
use core::f64::consts::TAU;

/// The number of states.
pub const STATES: usize = 7;
/// Index of Δp, Pa.
pub const DP: usize = 0;
/// Index of ω_M, rad/s.
pub const OMEGA: usize = 1;
/// Index of θ_M (relative to the last count), rad.
pub const THETA: usize = 2;
/// Index of δq, m³/s.
pub const LEAKAGE: usize = 3;
/// Index of δτ, N·m.
pub const TORQUE: usize = 4;
/// Index of δτ̇, N·m/s.
pub const TORQUE_RATE: usize = 5;
/// Index of δk, the deviation of the leakage coefficient ∂q_U/∂Δp, m³/(s·Pa).
pub const LEAKAGE_COEFFICIENT: usize = 6;

/// Below this |Δp̂| a step of the leakage found by the test is taken as a
/// flow (δq) rather than a coefficient (δk), Pa: 10 bar.
const COEFFICIENT_DP_MIN_PA: f64 = 1e6;

/// The samples the leakage-jump test looks back over (module docs).
pub const JUMP_WINDOW: usize = 8;

type Vector = [f64; STATES];
type Matrix = [[f64; STATES]; STATES];

/// The noise settings of the filter, SI: the controller's own, not the
/// simulation's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanConfig {
    /// σ_p: standard deviation of each line-pressure sensor, Pa.
    pub pressure_noise_std_pa: f64,
    /// √S_q: intensity of the random walk of δq, m³/s per √s.
    pub leakage_walk_m3_s_per_sqrt_s: f64,
    /// √S_τ: intensity of the random walk of δτ, N·m per √s.
    pub torque_walk_nm_per_sqrt_s: f64,
    /// √S_r: intensity of the random walk of δτ̇, N·m/s per √s.
    pub torque_rate_walk_nm_s_per_sqrt_s: f64,
    /// √S_k: intensity of the random walk of δk, m³/(s·Pa) per √s.
    pub leakage_coefficient_walk_m3_s_pa_per_sqrt_s: f64,
    /// h: the likelihood ratio above which the Δp innovations are taken for
    /// a step of the leakage (module docs).
    pub leakage_jump_threshold: f64,
}

impl KalmanConfig {
    /// The defaults of the scenario's `[controller.kalman]` (README), which
    /// are also `hst_config_default`'s `kalman_*`, in SI: σ_p = 10⁴ Pa
    /// (0.1 bar, the pressure sensors' noise of the paper's scenario,
    /// `docs/reference-parameters.md`); √S_q = 0.05 L/min per √s;
    /// √S_τ = 1 N·m per √s; √S_r = 20 N·m/s per √s; √S_k = 10⁻⁴ L/(min·bar)
    /// per √s; h = 25.
    pub const DEFAULT: KalmanConfig = KalmanConfig {
        pressure_noise_std_pa: 1e4,
        leakage_walk_m3_s_per_sqrt_s: 0.05e-3 / 60.0,
        torque_walk_nm_per_sqrt_s: 1.0,
        torque_rate_walk_nm_s_per_sqrt_s: 20.0,
        leakage_coefficient_walk_m3_s_pa_per_sqrt_s: 1e-4 * 1e-3 / 60.0 / 1e5,
        leakage_jump_threshold: 25.0,
    };
}

/// The generalised likelihood-ratio test for a step of δq on the last
/// [`JUMP_WINDOW`] Δp innovations (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
struct JumpTest {
    /// ν_{k−j}/S_{k−j}, newest first, 1/Pa.
    weighted: [f64; JUMP_WINDOW],
    /// 1/S_{k−j}, newest first, 1/Pa².
    inverse: [f64; JUMP_WINDOW],
    /// The samples since the start or the last step found (at most the window).
    since: usize,
}

impl JumpTest {
    const NEW: Self = Self {
        weighted: [0.0; JUMP_WINDOW],
        inverse: [0.0; JUMP_WINDOW],
        since: 0,
    };

    /// Takes the innovation ν (Pa) of this sample and its variance S (Pa²);
    /// returns whether the largest ratio λ_n over the onsets since the last
    /// step exceeds `threshold`, and that onset's (β̂, var β̂): the Δp lost
    /// per sample, Pa, and its variance, Pa².
    fn push(&mut self, nu: f64, s: f64, threshold: f64) -> Option<(f64, f64)> {
        self.weighted.rotate_right(1);
        self.inverse.rotate_right(1);
        let inv = 1.0 / s;
        self.weighted[0] = nu * inv;
        self.inverse[0] = inv;
        self.since = (self.since + 1).min(JUMP_WINDOW);
        // Onset n samples ago: the innovation j samples ago sees (n + 1 − j) β,
        // so with the sums over j ≤ n of w_j = ν_j/S_j, j w_j, v_j = 1/S_j,
        // j v_j, j² v_j: a_n = (n+1) Σw − Σjw, b_n = (n+1)² Σv − 2(n+1) Σjv + Σj²v.
        let (mut w0, mut w1, mut v0, mut v1, mut v2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut best: Option<(f64, f64)> = None;
        let mut best_ratio_b = (0.0, 1.0);
        for (j, (w, v)) in self.weighted.iter().zip(&self.inverse).enumerate() {
            if j >= self.since {
                break;
            }
            let jf = j as f64;
            w0 += w;
            w1 += jf * w;
            v0 += v;
            v1 += jf * v;
            v2 += jf * jf * v;
            let m = jf + 1.0;
            let a = m * w0 - w1;
            let b = m * m * v0 - 2.0 * m * v1 + v2;
            // λ_n = a²/b, compared without dividing: a² b* > a*² b; not for
            // an onset at this very sample (j = 0: one innovation, module docs)
            if j > 0 && a * a * best_ratio_b.1 > best_ratio_b.0 * b && a * a > threshold * b {
                best_ratio_b = (a * a, b);
                best = Some((a, b));
            }
        }
        best.map(|(a, b)| (a / b, 1.0 / b))
    }
}

/// What the filter takes at a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KalmanInput {
    /// p_A − p_B as measured, Pa.
    pub dp_pa: f64,
    /// The encoder counter (may wrap).
    pub encoder_count: i32,
    /// Measured α̃_P.
    pub alpha_p: f64,
    /// Measured α̃_M.
    pub alpha_m: f64,
    /// ω_P, rad/s (the controller passes its estimate ω̂_P).
    pub pump_speed_rad_s: f64,
}

/// The inputs of the model over a sample: (α̃_P, α̃_M, ω_P).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Inputs {
    alpha_p: f64,
    alpha_m: f64,
    pump_speed_rad_s: f64,
}

impl From<&KalmanInput> for Inputs {
    fn from(m: &KalmanInput) -> Self {
        Self {
            alpha_p: m.alpha_p,
            alpha_m: m.alpha_m,
            pump_speed_rad_s: m.pump_speed_rad_s,
        }
    }
}

/// The extended Kalman filter of the module docs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveKalman {
    sample_time_s: f64,
    rad_per_count: f64,
    /// R_p = 2σ_p², Pa².
    r_dp: f64,
    /// R_θ = (2π/n)²/12, rad².
    r_theta: f64,
    /// Q = diag(0, 0, 0, S_q, S_τ, S_r).
    q: Vector,
    /// The prior covariance of a start (module docs).
    p0: Vector,
    x: Vector,
    cov: Matrix,
    last_count: i32,
    last_inputs: Inputs,
    /// τ_U,nom and ∂τ_U,nom/∂ω_M at ω̂_M (N·m, N·m·s/rad): what the law
    /// and the next prediction take from the friction model.
    friction: (f64, f64),
    jump: JumpTest,
    jump_threshold: f64,
    started: bool,
    updated: bool,
}

/// f(x, u): the model of the module docs, with τ_U,nom(ω_M) given.
fn rate(p: &DriveParams, x: &Vector, u: &Inputs, tau_nom: f64) -> Vector {
    let q_u = model::leakage_flow(p, x[DP]) + x[LEAKAGE] + x[LEAKAGE_COEFFICIENT] * x[DP];
    [
        model::dp_rate(p, u.alpha_p, u.alpha_m, u.pump_speed_rad_s, x[OMEGA], q_u),
        model::omega_rate(p, u.alpha_m, x[DP], x[OMEGA], tau_nom + x[TORQUE]),
        x[OMEGA],
        0.0,
        x[TORQUE_RATE],
        0.0,
        0.0,
    ]
}

/// The values of A = ∂f/∂x at `x` with the motor angle `alpha_m` and the
/// slope ∂τ_U,nom/∂ω_M there, at [`A_ENTRIES`].
fn jacobian(
    p: &DriveParams,
    x: &Vector,
    alpha_m: f64,
    friction_slope: f64,
) -> [f64; A_ENTRIES.len()] {
    let (per_ch, per_j) = (1.0 / p.capacitance_m3_per_pa, 1.0 / p.inertia_kg_m2);
    let vm = p.motor_displacement_m3_per_rad;
    [
        -(model::leakage_flow_slope(p, x[DP]) + x[LEAKAGE_COEFFICIENT]) * per_ch,
        -2.0 * vm * alpha_m * per_ch,
        -per_ch,
        -x[DP] * per_ch,
        vm * alpha_m * per_j,
        -(p.damping_nm_s_per_rad + friction_slope) * per_j,
        -per_j,
        1.0,
        1.0,
    ]
}

/// m + diag(d), in place.
fn add_diagonal(m: &mut Matrix, d: &Vector) {
    for (i, (row, di)) in m.iter_mut().zip(d).enumerate() {
        if let Some(v) = row.get_mut(i) {
            *v += di;
        }
    }
}

/// diag(d).
fn diagonal(d: &Vector) -> Matrix {
    let mut m = [[0.0; STATES]; STATES];
    add_diagonal(&mut m, d);
    m
}

/// The entries (row, column) of A = ∂f/∂x that the model makes non-zero, in
/// the order [`jacobian`] gives their values.
const A_ENTRIES: [(usize, usize); 9] = [
    (DP, DP),
    (DP, OMEGA),
    (DP, LEAKAGE),
    (DP, LEAKAGE_COEFFICIENT),
    (OMEGA, DP),
    (OMEGA, OMEGA),
    (OMEGA, TORQUE),
    (THETA, OMEGA),
    (TORQUE, TORQUE_RATE),
];

/// P ← F P Fᵀ with F = I + G, G = T A given by its values `g` at
/// [`A_ENTRIES`]: first M = P + G P, then M + M Gᵀ row by row; made exactly
/// symmetric (each pair the mean of both). Every index is checked (`get`),
/// none can panic.
fn propagate(cov: &mut Matrix, g: &[f64; A_ENTRIES.len()]) {
    let p = *cov;
    for (&(i, k), gik) in A_ENTRIES.iter().zip(g) {
        if let (Some(row), Some(pk)) = (cov.get_mut(i), p.get(k)) {
            for (mij, pkj) in row.iter_mut().zip(pk) {
                *mij += gik * pkj;
            }
        }
    }
    for row in cov.iter_mut() {
        let m = *row;
        for (&(j, k), gjk) in A_ENTRIES.iter().zip(g) {
            if let (Some(rj), Some(mk)) = (row.get_mut(j), m.get(k)) {
                *rj += mk * gjk;
            }
        }
    }
    let c = *cov;
    for (i, row) in cov.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            if let Some(t) = c.get(j).and_then(|r| r.get(i)) {
                *v = 0.5 * (*v + t);
            }
        }
    }
}

impl DriveKalman {
    /// A filter for the nominal model `p` sampled every `sample_time_s`, an
    /// encoder of `counts_per_rev`, the noise settings `cfg`, and the
    /// plausible ranges of the disturbances (|q_U| ≤ `leakage_max_m3_s`,
    /// |τ_U| ≤ `torque_max_nm`: a third of each is the prior's standard
    /// deviation at a start).
    pub fn new(
        cfg: &KalmanConfig,
        counts_per_rev: u32,
        sample_time_s: f64,
        leakage_max_m3_s: f64,
        torque_max_nm: f64,
    ) -> Self {
        let rad_per_count = TAU / f64::from(counts_per_rev);
        let r_dp = 2.0 * cfg.pressure_noise_std_pa * cfg.pressure_noise_std_pa;
        let r_theta = rad_per_count * rad_per_count / 12.0;
        let sq = |x: f64| x * x;
        // at rest: one count per second
        let omega0 = rad_per_count;
        Self {
            sample_time_s,
            rad_per_count,
            r_dp,
            r_theta,
            q: [
                0.0,
                0.0,
                0.0,
                sq(cfg.leakage_walk_m3_s_per_sqrt_s),
                sq(cfg.torque_walk_nm_per_sqrt_s),
                sq(cfg.torque_rate_walk_nm_s_per_sqrt_s),
                sq(cfg.leakage_coefficient_walk_m3_s_pa_per_sqrt_s),
            ],
            p0: [
                r_dp,
                sq(omega0),
                r_theta,
                sq(leakage_max_m3_s / 3.0),
                sq(torque_max_nm / 3.0),
                0.0,
                0.0,
            ],
            x: [0.0; STATES],
            cov: [[0.0; STATES]; STATES],
            last_count: 0,
            last_inputs: Inputs::default(),
            friction: (0.0, 0.0),
            jump: JumpTest::NEW,
            jump_threshold: cfg.leakage_jump_threshold,
            started: false,
            updated: false,
        }
    }

    /// Back to the state before the first sample.
    pub fn reset(&mut self) {
        self.started = false;
        self.updated = false;
        self.jump = JumpTest::NEW;
        self.x = [0.0; STATES];
        self.cov = [[0.0; STATES]; STATES];
    }

    /// Whether the filter has had an update after its start.
    pub fn has_updated(&self) -> bool {
        self.updated
    }

    /// The state estimate x̂ (θ relative to the last count).
    pub fn state(&self) -> &[f64; STATES] {
        &self.x
    }

    /// Whether the state and the covariance are finite (NaN and ±∞ are not).
    pub fn is_finite(&self) -> bool {
        // v · 0 is 0 for a finite v and NaN otherwise
        let mut zero = 0.0;
        for v in &self.x {
            zero += v * 0.0;
        }
        for row in &self.cov {
            for v in row {
                zero += v * 0.0;
            }
        }
        zero == 0.0
    }

    /// The covariance P of the estimate.
    pub fn covariance(&self) -> &[[f64; STATES]; STATES] {
        &self.cov
    }

    /// q̂_U = q_U,nom(Δp̂) + δq̂ + δk̂ Δp̂, m³/s.
    pub fn leakage_m3_s(&self, p: &DriveParams) -> f64 {
        model::leakage_flow(p, self.x[DP])
            + self.x[LEAKAGE]
            + self.x[LEAKAGE_COEFFICIENT] * self.x[DP]
    }

    /// ∂q̂_U/∂Δp at Δp̂: the nominal slope plus δk̂, m³/(s·Pa).
    pub fn leakage_slope_m3_s_pa(&self, p: &DriveParams) -> f64 {
        model::leakage_flow_slope(p, self.x[DP]) + self.x[LEAKAGE_COEFFICIENT]
    }

    /// τ_U,nom(ω̂_M) and its slope ∂τ_U,nom/∂ω_M there (eq. 15; N·m,
    /// N·m·s/rad).
    pub fn nominal_torque_and_slope(&self) -> (f64, f64) {
        self.friction
    }

    /// τ̂_U = τ_U,nom(ω̂_M) + δτ̂, N·m.
    pub fn torque_nm(&self) -> f64 {
        self.friction.0 + self.x[TORQUE]
    }

    /// One sample: the prediction over the past sample with its inputs and
    /// this sample's, then the updates with Δp and the encoder (module
    /// docs). The first call starts the filter (module docs).
    pub fn update(&mut self, p: &DriveParams, m: &KalmanInput) {
        let inputs = Inputs::from(m);
        if !self.started {
            self.started = true;
            self.x = [m.dp_pa, 0.0, 0.5 * self.rad_per_count, 0.0, 0.0, 0.0, 0.0];
            self.cov = diagonal(&self.p0);
            // δk known to the nominal coefficient itself (100 %)
            let k = model::leakage_flow_slope(p, m.dp_pa);
            self.cov[LEAKAGE_COEFFICIENT][LEAKAGE_COEFFICIENT] = k * k;
            self.last_count = m.encoder_count;
            self.last_inputs = inputs;
            self.friction = model::disturbance_torque_and_slope(p, 0.0);
            return;
        }
        self.updated = true;
        self.predict(p, &inputs);
        self.leakage_jump(p, m.dp_pa);
        self.measure::<DP>(m.dp_pa, self.r_dp);
        let counts = f64::from(m.encoder_count.wrapping_sub(self.last_count));
        self.measure::<THETA>((counts + 0.5) * self.rad_per_count, self.r_theta);
        // re-reference θ to this count
        self.x[THETA] -= counts * self.rad_per_count;
        self.last_count = m.encoder_count;
        self.last_inputs = inputs;
        self.friction = model::disturbance_torque_and_slope(p, self.x[OMEGA]);
    }

    fn predict(&mut self, p: &DriveParams, u: &Inputs) {
        let t = self.sample_time_s;
        let u0 = self.last_inputs;
        let x = self.x;
        let (tau0, slope0) = self.friction;
        let f0 = rate(p, &x, &u0, tau0);
        let mut x1 = x;
        for (a, f) in x1.iter_mut().zip(&f0) {
            *a += t * f;
        }
        let f1 = rate(p, &x1, u, model::disturbance_torque(p, x1[OMEGA]));
        for ((a, f0), f1) in self.x.iter_mut().zip(&f0).zip(&f1) {
            *a += 0.5 * t * (f0 + f1);
        }
        // G = F − I = T A
        let mut g = jacobian(p, &x, 0.5 * (u0.alpha_m + u.alpha_m), slope0);
        for a in g.iter_mut() {
            *a *= t;
        }
        // P⁻ = F (P + Q T/2) Fᵀ + Q T/2
        let mut half_q = self.q;
        for q in half_q.iter_mut() {
            *q *= 0.5 * t;
        }
        add_diagonal(&mut self.cov, &half_q);
        propagate(&mut self.cov, &g);
        add_diagonal(&mut self.cov, &half_q);
    }

    /// The test for a step of the leakage on the prior's Δp innovation
    /// (module docs): on a step, δq̂ takes it and P its uncertainty.
    fn leakage_jump(&mut self, p: &DriveParams, dp_pa: f64) {
        let nu = dp_pa - self.x[DP];
        let s = self.cov[DP][DP] + self.r_dp;
        if let Some((beta, var)) = self.jump.push(nu, s, self.jump_threshold) {
            let per_sample = p.capacitance_m3_per_pa / self.sample_time_s;
            let dp = self.x[DP];
            if libm::fabs(dp) >= COEFFICIENT_DP_MIN_PA {
                // a leak: the flow lost grows with Δp
                let per_pa = per_sample / dp;
                self.x[LEAKAGE_COEFFICIENT] -= beta * per_pa;
                self.cov[LEAKAGE_COEFFICIENT][LEAKAGE_COEFFICIENT] += var * per_pa * per_pa;
            } else {
                self.x[LEAKAGE] -= beta * per_sample;
                self.cov[LEAKAGE][LEAKAGE] += var * per_sample * per_sample;
            }
            self.cov[DP][DP] += nu * nu;
            self.jump = JumpTest::NEW;
        }
    }

    /// The scalar update with a measurement `z` of state `I`, variance `r`.
    fn measure<const I: usize>(&mut self, z: f64, r: f64) {
        let mut c = [0.0; STATES];
        for (cj, row) in c.iter_mut().zip(&self.cov) {
            *cj = row[I];
        }
        let inv = 1.0 / (c[I] + r);
        let nu = z - self.x[I];
        for (x, cj) in self.x.iter_mut().zip(&c) {
            *x += cj * inv * nu;
        }
        for (row, cj) in self.cov.iter_mut().zip(&c) {
            let k = cj * inv;
            for (v, cl) in row.iter_mut().zip(&c) {
                *v -= k * cl;
            }
        }
    }
}
