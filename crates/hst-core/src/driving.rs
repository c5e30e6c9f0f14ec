//! Driving functions: from the operator's pedals and direction lever to the
//! speed reference the controller tracks and the pressure cap it obeys, at
//! every sample, online (no plan known in advance).
//!
//! 1. **Demand.** The drive pedal p ∈ [0, 1] through the pedal map: no
//!    demand within the dead band b, then ((p − b)/(1 − b))^γ of the speed
//!    at full pedal ω_full (γ > 1: finer at low speed), signed by the
//!    direction lever (forward 1, neutral 0, reverse −1), held to the
//!    speed limit ω_lim, scaled by (1 − i) for the inching pedal i ∈ [0, 1],
//!    and held to what the pump can deliver at the measured engine speed,
//!    ω_M ≤ 0.95 Ṽ_P ω̂_P / (Ṽ_M u_Md) (eq. 12 without leakage).
//! 2. **Pressure cap.** |Δp_d| ≤ Δp_cap = min(inching cap, anti-stall cap):
//!    * inching: Δp_cap = Δp_max − i (Δp_max − Δp_inch) (full inching: Δp_inch);
//!    * anti-stall: the pump's torque Ṽ_P |α̃_P| Δp (eq. 15 of the pump) at
//!      most the engine's full-load torque at its measured speed
//!      τ_max(ω̂_P), scaled by s(ω̂_P) = clamp((ω̂_P − ω_stall)/(ω_on −
//!      ω_stall), 0, 1): Δp_cap = s τ_max / (Ṽ_P max(|α̃_P|, α_min)). At
//!      ω_stall the pump may take no torque, so the engine, whatever else
//!      loads it, does not fall below ω_stall while the drive holds the
//!      load (the governor gives torque there).
//! 3. **Ramp.** The demand through a rate limiter, then four equal lags of
//!    time constant T (exact discretisation, the limiter's output held over
//!    the sample): ω_Md and its first three derivatives from the lags'
//!    states, ω⃛_Md continuous. The rate limit is the comfort acceleration
//!    (or deceleration) but at most what the capped pressure can give with
//!    the previous sample's disturbance estimate τ̂_U:
//!    J_V ω̇ ∈ [−Ṽ_M u_Md Δp_cap − τ̂_U − d_V ω, Ṽ_M u_Md Δp_cap − τ̂_U − d_V ω]
//!    (eq. 15), so that the reference stays feasible and does not run away
//!    from a vehicle held back by a pile or the cap. Where a load leaves no
//!    feasible rate (it slows the vehicle faster than the deceleration), the
//!    ramp is put where the lags' output follows the vehicle, never beyond
//!    zero: the drive keeps pushing at the cap. The lags' impulse
//!    response is positive, so |ω̇_Md| is at most the rate limit, and
//!    |ω⃛_Md|… follow: |ω̈_Md| ≤ 0.448 a/T for a rate limit a (∫|h′| of the
//!    four lags is 9e⁻³/T).
//!
//! A direction change at speed is a demand of the other sign: the ramp
//! brakes at the deceleration (within the cap: the brake pressure stays
//! below `dp_ref_max_pa`, itself below the relief setting), passes through
//! zero with ω̈_Md continuous (no jerk spike) and accelerates the other way.
//! At zero demand the reference is zero speed: the controller holds the
//! vehicle hydrostatically.
//!
//! The settings' rules are in one place, [`DrivingConfig::check`] (each
//! field's [`DrivingField::rule`]) and [`DrivingFunctions::try_new`] (the
//! controller's values it takes); the crates above translate the field to
//! their own names (hst-sim: the `[operator]` key; hst-ffi: the field of
//! `hst_driving_config`) instead of checking the rules again.

use crate::config_check::{Described, Requirement};
use crate::engine::{EngineParams, MAX_CURVE_POINTS};
use crate::math::clamp;
use crate::params::DriveParams;
use crate::trajectory::SpeedReference;
use core::fmt;

/// The direction lever.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    /// Forward (1).
    Forward,
    /// Neutral (0): no drive demand.
    Neutral,
    /// Reverse (−1).
    Reverse,
}

impl Direction {
    /// The lever from a number: above 0.5 forward, below −0.5 reverse,
    /// else (and for a value that is not a number) neutral.
    pub fn from_value(v: f64) -> Self {
        if v > 0.5 {
            Direction::Forward
        } else if v < -0.5 {
            Direction::Reverse
        } else {
            Direction::Neutral
        }
    }

    /// The lever from a whole-number code, as an ECU signal carries it
    /// (the C interface, the FMUs, Python): 1 forward, −1 reverse, any
    /// other value neutral, so that a corrupted signal never drives.
    pub fn from_code(code: i32) -> Self {
        match code {
            1 => Direction::Forward,
            -1 => Direction::Reverse,
            _ => Direction::Neutral,
        }
    }

    /// 1, 0 or −1.
    pub fn sign(self) -> f64 {
        match self {
            Direction::Forward => 1.0,
            Direction::Neutral => 0.0,
            Direction::Reverse => -1.0,
        }
    }
}

/// What the operator gives at a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorInput {
    /// Drive pedal, 0…1 (held to it).
    pub pedal: f64,
    /// Direction lever.
    pub direction: Direction,
    /// Inching pedal, 0…1 (held to it).
    pub inching: f64,
}

/// The settings of the driving functions, SI (motor-side speeds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrivingConfig {
    /// ω_full: motor speed at full pedal, rad/s (> 0).
    pub full_pedal_rad_s: f64,
    /// b: pedal travel without demand, 0 ≤ b < 1.
    pub pedal_dead_band: f64,
    /// γ: progression of the pedal map (≥ 1; 1 is linear).
    pub pedal_exponent: f64,
    /// ω_lim: the speed limit as motor speed, rad/s (> 0).
    pub speed_limit_rad_s: f64,
    /// Comfort acceleration of the ramp, rad/s² (> 0).
    pub accel_rad_s2: f64,
    /// Deceleration of the ramp (pedal released, shuttle), rad/s² (> 0).
    pub decel_rad_s2: f64,
    /// T: time constant of each of the four smoothing lags, s (> 0).
    pub smoothing_s: f64,
    /// Δp_inch: the pressure cap at full inching, Pa (≥ 0).
    pub inching_dp_pa: f64,
    /// ω_stall: engine speed at which the pump may take no torque, rad/s.
    pub stall_speed_rad_s: f64,
    /// ω_on: engine speed from which the pump may take the full-load
    /// torque, rad/s (> ω_stall).
    pub anti_stall_onset_rad_s: f64,
    /// The engine's full-load curve τ_max(ω) (ω rad/s, τ N·m), ascending in
    /// speed; the first `curve_len` points; none (0): no anti-stall.
    pub full_load: [(f64, f64); MAX_CURVE_POINTS],
    /// Points of `full_load` used.
    pub curve_len: usize,
}

/// A field of [`DrivingConfig`]. Not `#[non_exhaustive]`: the crates above
/// name each by their own key, matching exhaustively.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrivingField {
    /// `full_pedal_rad_s`.
    FullPedal,
    /// `pedal_dead_band`.
    PedalDeadBand,
    /// `pedal_exponent`.
    PedalExponent,
    /// `speed_limit_rad_s`.
    SpeedLimit,
    /// `accel_rad_s2`.
    Accel,
    /// `decel_rad_s2`.
    Decel,
    /// `smoothing_s`.
    Smoothing,
    /// `inching_dp_pa`.
    InchingDp,
    /// `stall_speed_rad_s`.
    StallSpeed,
    /// `anti_stall_onset_rad_s`.
    AntiStallOnset,
    /// `curve_len`.
    CurveLen,
    /// `full_load`: its first `curve_len` points.
    FullLoad,
}

impl DrivingField {
    /// Every field, in the order of [`DrivingConfig`] (and of the check).
    pub const ALL: [DrivingField; 12] = [
        Self::FullPedal,
        Self::PedalDeadBand,
        Self::PedalExponent,
        Self::SpeedLimit,
        Self::Accel,
        Self::Decel,
        Self::Smoothing,
        Self::InchingDp,
        Self::StallSpeed,
        Self::AntiStallOnset,
        Self::CurveLen,
        Self::FullLoad,
    ];

    /// The field's name in [`DrivingConfig`], e.g. `smoothing_s`.
    pub fn name(self) -> &'static str {
        match self {
            Self::FullPedal => "full_pedal_rad_s",
            Self::PedalDeadBand => "pedal_dead_band",
            Self::PedalExponent => "pedal_exponent",
            Self::SpeedLimit => "speed_limit_rad_s",
            Self::Accel => "accel_rad_s2",
            Self::Decel => "decel_rad_s2",
            Self::Smoothing => "smoothing_s",
            Self::InchingDp => "inching_dp_pa",
            Self::StallSpeed => "stall_speed_rad_s",
            Self::AntiStallOnset => "anti_stall_onset_rad_s",
            Self::CurveLen => "curve_len",
            Self::FullLoad => "full_load",
        }
    }

    /// The rule the field must meet ([`DrivingConfig::check`]).
    pub fn rule(self) -> DrivingRule {
        match self {
            Self::FullPedal
            | Self::SpeedLimit
            | Self::Accel
            | Self::Decel
            | Self::Smoothing
            | Self::StallSpeed => DrivingRule::Positive,
            Self::PedalDeadBand => DrivingRule::Within("[0, 1)"),
            Self::PedalExponent => DrivingRule::Within("[1, 5]"),
            Self::InchingDp => DrivingRule::NonNegative,
            Self::AntiStallOnset => DrivingRule::Above(Self::StallSpeed),
            Self::CurveLen => DrivingRule::AtMostCurvePoints,
            Self::FullLoad => DrivingRule::AscendingCurve,
        }
    }
}

/// What a setting of the driving functions must be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrivingRule {
    /// Finite and > 0 (worded as the controller's [`Requirement::Positive`]).
    Positive,
    /// Finite and ≥ 0 ([`Requirement::NonNegative`]).
    NonNegative,
    /// Within the interval, as written (e.g. `[0, 1)`).
    Within(&'static str),
    /// Finite and above the named field.
    Above(DrivingField),
    /// At most [`MAX_CURVE_POINTS`].
    AtMostCurvePoints,
    /// Finite points, the speeds strictly ascending, the torques ≥ 0.
    AscendingCurve,
}

impl fmt::Display for DrivingRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.describe(DrivingField::name).fmt(f)
    }
}

impl DrivingRule {
    /// The rule in words, naming the other field it involves (if any) by
    /// `name`: a crate above passes its own names for the fields.
    pub fn describe<N: Fn(DrivingField) -> &'static str>(self, name: N) -> Described<Self, N> {
        Described { rule: self, name }
    }
}

impl<N: Fn(DrivingField) -> &'static str> fmt::Display for Described<DrivingRule, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.rule {
            DrivingRule::Positive => Requirement::Positive.fmt(f),
            DrivingRule::NonNegative => Requirement::NonNegative.fmt(f),
            DrivingRule::Within(interval) => write!(f, "must lie within {interval}"),
            DrivingRule::Above(other) => write!(f, "must be above {}", (self.name)(other)),
            DrivingRule::AtMostCurvePoints => write!(f, "must be at most {MAX_CURVE_POINTS}"),
            DrivingRule::AscendingCurve => f.write_str(
                "must be finite points of strictly ascending speed and a torque of at least 0",
            ),
        }
    }
}

/// Why a [`DrivingConfig`] is refused: the first field that breaks its rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DrivingConfigIssue {
    /// The field; what it must be is [`DrivingField::rule`].
    pub field: DrivingField,
}

impl fmt::Display for DrivingConfigIssue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}` {}", self.field.name(), self.field.rule())
    }
}

impl core::error::Error for DrivingConfigIssue {}

impl DrivingConfig {
    /// Checks every field against its [`DrivingField::rule`], in the order
    /// of [`DrivingField::ALL`]; the issue names the first bad one. Points
    /// of `full_load` beyond `curve_len` are not used and not checked.
    pub fn check(&self) -> Result<(), DrivingConfigIssue> {
        use DrivingField as F;
        let rule = |ok: bool, field| {
            if ok {
                Ok(())
            } else {
                Err(DrivingConfigIssue { field })
            }
        };
        let positive = |x: f64| x.is_finite() && x > 0.0;
        rule(positive(self.full_pedal_rad_s), F::FullPedal)?;
        rule((0.0..1.0).contains(&self.pedal_dead_band), F::PedalDeadBand)?;
        rule((1.0..=5.0).contains(&self.pedal_exponent), F::PedalExponent)?;
        rule(positive(self.speed_limit_rad_s), F::SpeedLimit)?;
        rule(positive(self.accel_rad_s2), F::Accel)?;
        rule(positive(self.decel_rad_s2), F::Decel)?;
        rule(positive(self.smoothing_s), F::Smoothing)?;
        rule(
            self.inching_dp_pa.is_finite() && self.inching_dp_pa >= 0.0,
            F::InchingDp,
        )?;
        rule(positive(self.stall_speed_rad_s), F::StallSpeed)?;
        rule(
            self.anti_stall_onset_rad_s.is_finite()
                && self.anti_stall_onset_rad_s > self.stall_speed_rad_s,
            F::AntiStallOnset,
        )?;
        let Some(curve) = self.full_load.get(..self.curve_len) else {
            return rule(false, F::CurveLen);
        };
        let finite = curve
            .iter()
            .all(|&(w, t)| w.is_finite() && t.is_finite() && t >= 0.0);
        // pairs by zip, not windows' indexing: no panic path for the C API's link check
        let ascending = curve
            .iter()
            .zip(curve.iter().skip(1))
            .all(|(a, b)| a.0 < b.0);
        rule(finite && ascending, F::FullLoad)
    }
}

/// Why [`DrivingFunctions::try_new`] refuses its arguments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrivingError {
    /// A field of the configuration.
    Config(DrivingConfigIssue),
    /// `sample_time_s` is not finite and > 0.
    SampleTime,
    /// `dp_max_pa` is not finite and > 0.
    DpMax,
    /// `u_md` is not within (0, 1].
    UMd,
    /// `omega0_rad_s` is not finite.
    InitialSpeed,
}

impl From<DrivingConfigIssue> for DrivingError {
    fn from(issue: DrivingConfigIssue) -> Self {
        Self::Config(issue)
    }
}

impl fmt::Display for DrivingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config(issue) => issue.fmt(f),
            Self::SampleTime => write!(f, "`sample_time_s` {}", Requirement::Positive),
            Self::DpMax => write!(f, "`dp_max_pa` {}", Requirement::Positive),
            Self::UMd => f.write_str("`u_md` must lie within (0, 1]"),
            Self::InitialSpeed => write!(f, "`omega0_rad_s` {}", Requirement::Finite),
        }
    }
}

impl core::error::Error for DrivingError {}

/// Why the reference or the cap is what it is at a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DrivingStatus {
    /// The demand was held to the speed limit.
    pub speed_limited: bool,
    /// The demand was held to the pump's flow at the engine speed.
    pub flow_limited: bool,
    /// The anti-stall cap is below the inching cap and `dp_ref_max_pa`.
    pub anti_stall: bool,
    /// The ramp's rate was held to what the cap allows.
    pub ramp_limited: bool,
}

/// The driving functions' answer at a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrivingOutput {
    /// What the controller tracks.
    pub reference: SpeedReference,
    /// |Δp_d| at most this, Pa ([`crate::controller::DriveController::step_capped`]).
    pub dp_cap_pa: f64,
    /// The demand before the ramp, rad/s.
    pub demand_rad_s: f64,
    /// Flags.
    pub status: DrivingStatus,
}

/// What the driving functions read of the drive at a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveState {
    /// The measured engine (pump) speed ω̂_P, rad/s.
    pub pump_speed_rad_s: f64,
    /// The measured pump angle α̃_P.
    pub alpha_p: f64,
    /// The estimated motor speed ω̂_M, rad/s (the previous step's).
    pub omega_rad_s: f64,
    /// τ̂_U of the previous step, N·m (NaN before the first: 0 is taken).
    pub tau_u_hat_nm: f64,
}

/// The smallest |α̃_P| the anti-stall cap divides by.
const ALPHA_MIN: f64 = 0.02;

/// The driving functions with their states ([module docs](self)).
#[derive(Clone, Debug)]
pub struct DrivingFunctions {
    cfg: DrivingConfig,
    nominal: DriveParams,
    /// u_Md of the pressure reference.
    u_md: f64,
    /// The controller's own cap `dp_ref_max_pa`.
    dp_max_pa: f64,
    sample_time_s: f64,
    /// The rate limiter's output.
    ramp_rad_s: f64,
    /// The four lags' states, rad/s.
    lags: [f64; 4],
    /// e^{−a}, a = T_s/T, and the lags' discrete transition: Φ_ij = e a^{i−j}/(i−j)!.
    phi: [[f64; 4]; 4],
    /// The input's share of stage i over a sample: 1 − e Σ_{m≤i} a^m/m!.
    gamma: [f64; 4],
}

impl DrivingFunctions {
    /// [`DrivingFunctions::new`] after checking its arguments: the
    /// configuration ([`DrivingConfig::check`]), then `sample_time_s` and
    /// `dp_max_pa` finite and > 0, `u_md` within (0, 1] and `omega0_rad_s`
    /// finite.
    pub fn try_new(
        cfg: DrivingConfig,
        nominal: DriveParams,
        u_md: f64,
        dp_max_pa: f64,
        sample_time_s: f64,
        omega0_rad_s: f64,
    ) -> Result<Self, DrivingError> {
        cfg.check()?;
        let positive = |x: f64| x.is_finite() && x > 0.0;
        if !positive(sample_time_s) {
            return Err(DrivingError::SampleTime);
        }
        if !positive(dp_max_pa) {
            return Err(DrivingError::DpMax);
        }
        if !(u_md > 0.0 && u_md <= 1.0) {
            return Err(DrivingError::UMd);
        }
        if !omega0_rad_s.is_finite() {
            return Err(DrivingError::InitialSpeed);
        }
        Ok(Self::new(
            cfg,
            nominal,
            u_md,
            dp_max_pa,
            sample_time_s,
            omega0_rad_s,
        ))
    }

    /// The driving functions for a controller of `nominal` parameters,
    /// `u_md`, `dp_max_pa` (Pa) and sample time `sample_time_s` (s),
    /// starting at rest at `omega0_rad_s` (rad/s). Unchecked: the caller has
    /// checked the arguments (the scenario does; [`DrivingFunctions::try_new`]
    /// checks them).
    pub fn new(
        cfg: DrivingConfig,
        nominal: DriveParams,
        u_md: f64,
        dp_max_pa: f64,
        sample_time_s: f64,
        omega0_rad_s: f64,
    ) -> Self {
        let a = sample_time_s / cfg.smoothing_s;
        let e = libm::exp(-a);
        let mut phi = [[0.0; 4]; 4];
        let mut gamma = [0.0; 4];
        let mut term = 1.0; // a^m / m!
        let mut sum = 0.0;
        for (m, g) in gamma.iter_mut().enumerate() {
            if m > 0 {
                term *= a / m as f64;
            }
            sum += term;
            *g = 1.0 - e * sum;
        }
        for (i, row) in phi.iter_mut().enumerate() {
            let mut t = 1.0;
            for k in 0..=i {
                if k > 0 {
                    t *= a / k as f64;
                }
                row[i - k] = e * t;
            }
        }
        Self {
            cfg,
            nominal,
            u_md,
            dp_max_pa,
            sample_time_s,
            ramp_rad_s: omega0_rad_s,
            lags: [omega0_rad_s; 4],
            phi,
            gamma,
        }
    }

    /// Back to rest at `omega0_rad_s` (rad/s, finite).
    pub fn reset(&mut self, omega0_rad_s: f64) {
        self.ramp_rad_s = omega0_rad_s;
        self.lags = [omega0_rad_s; 4];
    }

    /// The pedal map with the direction: the signed demand before the
    /// speed limit and inching, rad/s.
    pub fn pedal_demand(&self, op: &OperatorInput) -> f64 {
        let c = &self.cfg;
        let p = clamp(finite_or(op.pedal, 0.0), 0.0, 1.0);
        let x = ((p - c.pedal_dead_band) / (1.0 - c.pedal_dead_band)).max(0.0);
        op.direction.sign() * libm::pow(x, c.pedal_exponent) * c.full_pedal_rad_s
    }

    /// The anti-stall cap at the measured engine speed and pump angle, Pa
    /// (∞ without a full-load curve).
    pub fn anti_stall_cap_pa(&self, pump_speed_rad_s: f64, alpha_p: f64) -> f64 {
        let c = &self.cfg;
        if c.curve_len == 0 {
            return f64::INFINITY;
        }
        let curve = EngineParams {
            inertia_kg_m2: 1.0,
            high_idle_rad_s: 1.0,
            droop: 1.0,
            drag_torque_nm: 0.0,
            stall_speed_rad_s: 0.0,
            full_load: c.full_load,
            curve_len: c.curve_len,
        };
        let w = finite_or(pump_speed_rad_s, 0.0);
        let share = clamp(
            (w - c.stall_speed_rad_s) / (c.anti_stall_onset_rad_s - c.stall_speed_rad_s),
            0.0,
            1.0,
        );
        let alpha = finite_or(alpha_p, 1.0).abs().max(ALPHA_MIN);
        share * curve.full_load_torque(w).max(0.0)
            / (self.nominal.pump_displacement_m3_per_rad * alpha)
    }

    /// One sample: the operator and the drive in, the reference and the
    /// cap out. Total: non-finite inputs are taken as no demand, a stopped
    /// engine, no estimate.
    pub fn step(&mut self, op: &OperatorInput, drive: &DriveState) -> DrivingOutput {
        let c = self.cfg;
        let p = self.nominal;
        let mut status = DrivingStatus::default();
        let wp = finite_or(drive.pump_speed_rad_s, 0.0).max(0.0);

        // 1. demand
        let mut demand = self.pedal_demand(op);
        if demand.abs() > c.speed_limit_rad_s {
            demand = demand.signum() * c.speed_limit_rad_s;
            status.speed_limited = true;
        }
        let inching = clamp(finite_or(op.inching, 0.0), 0.0, 1.0);
        demand *= 1.0 - inching;
        let flow_max = 0.95 * p.pump_displacement_m3_per_rad * wp
            / (p.motor_displacement_m3_per_rad * self.u_md);
        if demand.abs() > flow_max {
            demand = demand.signum() * flow_max;
            status.flow_limited = true;
        }

        // 2. cap
        let inching_cap = self.dp_max_pa - inching * (self.dp_max_pa - c.inching_dp_pa);
        let stall_cap = self.anti_stall_cap_pa(wp, drive.alpha_p);
        status.anti_stall = stall_cap < inching_cap;
        let cap = inching_cap.min(stall_cap).max(0.0);

        // 3. ramp: the comfort rates within what the cap can give (eq. 15)
        let omega = finite_or(drive.omega_rad_s, self.lags[3]);
        let tau = finite_or(drive.tau_u_hat_nm, 0.0) + p.damping_nm_s_per_rad * omega;
        let drive_max = p.motor_displacement_m3_per_rad * self.u_md * cap;
        let (a_lo, a_hi) = (
            (-drive_max - tau) / p.inertia_kg_m2,
            (drive_max - tau) / p.inertia_kg_m2,
        );
        let towards = demand - self.ramp_rad_s;
        // comfort: away from zero at `accel`, towards zero at `decel`
        let away_up = self.ramp_rad_s >= 0.0;
        let (comfort_up, comfort_down) = if away_up {
            (c.accel_rad_s2, c.decel_rad_s2)
        } else {
            (c.decel_rad_s2, c.accel_rad_s2)
        };
        // within what the capped pressure can give
        let (lo, hi) = (a_lo.max(-comfort_down), a_hi.min(comfort_up));
        if lo <= hi {
            status.ramp_limited =
                (towards > 0.0 && hi < comfort_up) || (towards < 0.0 && lo > -comfort_down);
            self.ramp_rad_s += clamp(towards / self.sample_time_s, lo, hi) * self.sample_time_s;
            // Slowing down (the demand nearer zero, or beyond it): where a load
            // (a pile) slows the vehicle faster than the ramp, the ramp follows
            // the vehicle, so that the drive never pushes on to keep up with
            // a deceleration the operator asked for.
            if self.ramp_rad_s > 0.0 && demand < self.ramp_rad_s && omega < self.ramp_rad_s {
                self.ramp_rad_s = omega.max(demand);
                status.ramp_limited = true;
            } else if self.ramp_rad_s < 0.0 && demand > self.ramp_rad_s && omega > self.ramp_rad_s {
                self.ramp_rad_s = omega.min(demand);
                status.ramp_limited = true;
            }
        } else {
            // A load beyond what the cap can hold (a pile): the vehicle
            // slows at a = a_hi (a_lo backwards) whatever the drive does.
            // The ramp is put where the lags' output follows the vehicle,
            // ω̂ + 4 T a (their lag behind a ramp of slope a), never beyond
            // zero nor back up: the drive keeps pushing at the cap, it does
            // not reverse.
            status.ramp_limited = true;
            let a = if a_hi < -comfort_down { a_hi } else { a_lo };
            let follow = omega + 4.0 * c.smoothing_s * a;
            self.ramp_rad_s = clamp(follow, self.ramp_rad_s.min(0.0), self.ramp_rad_s.max(0.0));
        }

        // the lags over the sample, the ramp held
        let x = self.lags;
        let mut next = [0.0; 4];
        for (i, n) in next.iter_mut().enumerate() {
            let mut v = self.gamma[i] * self.ramp_rad_s;
            for (j, xj) in x.iter().enumerate().take(i + 1) {
                v += self.phi[i][j] * xj;
            }
            *n = v;
        }
        self.lags = next;
        DrivingOutput {
            reference: self.reference(),
            dp_cap_pa: cap,
            demand_rad_s: demand,
            status,
        }
    }

    /// ω_Md and its derivatives from the lags' states: the chain ẋ_0 = (r − x_0)/T, ẋ_k = (x_{k−1} − x_k)/T, ω_Md = x_3.
    pub fn reference(&self) -> SpeedReference {
        let t = self.cfg.smoothing_s;
        let x = self.lags;
        // ẋ_1, ẋ_2, ẋ_3, then ẍ_2, ẍ_3
        let d1 = [(x[0] - x[1]) / t, (x[1] - x[2]) / t, (x[2] - x[3]) / t];
        let d2 = [(d1[0] - d1[1]) / t, (d1[1] - d1[2]) / t];
        SpeedReference {
            omega_rad_s: x[3],
            omega_dot: d1[2],
            omega_ddot: d2[1],
            omega_dddot: (d2[0] - d2[1]) / t,
        }
    }
}

fn finite_or(x: f64, or: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        or
    }
}
