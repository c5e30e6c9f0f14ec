//! The reference governor: the planned ω_Md re-timed online where it would
//! ask for more pressure than `dp_ref_max_pa` or more flow than the pump has.
//!
//! # Time scaling
//!
//! The re-timed reference is the plan p (a [`SpeedPlan`]: the segments of a
//! [`SpeedTrajectory`](crate::trajectory::SpeedTrajectory), a smoothed
//! measured cycle) at the plan time σ(t), σ̇ = λ ∈ [λ_min, 1]:
//!
//! ω_Md = p(σ),  ω̇_Md = p′λ,  ω̈_Md = p″λ² + p′λ̇,  ω⃛_Md = p‴λ³ + 3p″λλ̇ + p′λ̈
//!
//! (p′, p″, p‴ the plan's derivatives at σ). λ < 1 slows the plan down; the
//! plan's timing never moves backwards (λ ≥ λ_min > 0), and the delay
//! t − σ(t) = ∫(1 − λ) dt only grows. The rest of the plan follows later by
//! the delay accumulated so far.
//!
//! # λ, smooth by construction
//!
//! A command λ_c moves toward a target λ* at most at `rate_down_per_s` down
//! and `rate_up_per_s` up (linear between samples), and λ is λ_c through two
//! first-order lags of time constant τ (`smoothing_s`):
//!
//! τ λ̇₁ = λ_c − λ₁,  τ λ̇ = λ₁ − λ
//!
//! solved in closed form over each sample (the ramp of λ_c is exact), and σ
//! integrated exactly with them. Each lag is an average of its input's past,
//! so λ stays within [λ_min, 1]; with r the larger of the two rates,
//! |λ̇| ≤ r, |λ̈| ≤ 2r/τ and |λ⃛| ≤ 4r/τ² (λ is C², its third derivative
//! bounded: ω⃛_Md is continuous). λ returns to 1 exactly once the command
//! has been 1 long enough for both lags to be within 10⁻¹² of it (they are
//! then set to 1).
//!
//! # The target λ*
//!
//! From the nominal model, as the controller's pressure reference sees it
//! (eq. 43 at u_Md): the plan at σ′ needs Δp_d(λ) = (J_V p′λ + d_V p + τ̂_U)/(u_Md Ṽ_M),
//! and the pump the flow Ṽ_P α_P ω_P = Ṽ_M u_Md p + (q̂_U + C_H Δṗ)/2 ≈
//! Ṽ_M u_Md p + q̂_U/2. The limits are |Δp_d| ≤ (1 − m_p) Δp_d,max and
//! that flow within (1 − m_q) Ṽ_P |ω_P| (`pressure_margin`, `flow_margin`).
//! At each plan time σ′ the largest admissible λ is
//!
//! λ_max(σ′) = (L − sgn(p′) (d_V p + τ̂_U))/(J_V |p′|),  L = (1 − m_p) Δp_d,max u_Md Ṽ_M
//!
//! (1 where λ does not matter: p′ = 0, or no λ ≤ 1 reaches the limit; 0
//! where even λ → 0 needs too much), and 0 where the plan moves to more
//! flow than the limit. λ must be down to λ_max(σ′) when the plan gets
//! there, which takes at least σ′ − σ (λ ≤ 1): with the lags' delay
//! D = 3τ, the command may stay at
//!
//! λ* = max(λ_min, min(1, min over σ′ of [λ_max(σ′) + r_down · max(0, σ′ − σ − D)]))
//!
//! evaluated at [`LOOKAHEAD_POINTS`] + 1 plan times over the horizon
//! σ′ − σ ∈ [0, D + 1/r_down] (beyond it the bracket exceeds 1), unless the
//! plan's box over the horizon ([`SpeedPlan::bounds`]: ω ∈ [ω_lo, ω_hi],
//! ω̇ ∈ [ω̇_lo, ω̇_hi]) already shows λ_max = 1 throughout:
//!
//! J_V ω̇_hi + d_V ω_hi + τ̂_U ≤ L (if ω̇_hi > 0),  J_V |ω̇_lo| − d_V ω_lo − τ̂_U ≤ L (if ω̇_lo < 0),
//! |Ṽ_M u_Md ω + q̂_U/2| ≤ (1 − m_q) Ṽ_P |ω_P| at ω_lo and ω_hi
//!
//! (then λ* = 1 without the look-ahead: the same answer, sooner). With τ̂_U,
//! q̂_U and ω_P as they are now, λ is then at most λ_max when the plan
//! arrives, to within what the lags have not yet settled (≈ 0.25 r_down τ
//! after a ramp): the margins cover it and the estimates' changes.
//!
//! # Inputs
//!
//! At each sample what the ECU has: the time, the previous step's τ̂_U and
//! q̂_U (`StepOutput::disturbance`), τ̂_U through the low-pass of the
//! pressure reference (`reference_torque_filter_s`), and the measured pump
//! speed. An input that is not finite (none yet, the controller's safe
//! state) holds the command where it is.
//!
//! A feasible plan (λ* = 1 throughout) never leaves λ = 1: the references
//! are then [`SpeedPlan::at`] bit for bit.

use crate::config::ControllerConfig;
use crate::math::clamp;
use crate::trajectory::{SpeedPlan, SpeedReference};
use core::fmt;

/// Plan times the look-ahead evaluates beyond the current one.
pub const LOOKAHEAD_POINTS: usize = 16;

/// The lags' delay D that the look-ahead allows for, in time constants τ.
const LAG_DELAY_TAU: f64 = 3.0;

/// Below this the lags' deficits 1 − λ₁, 1 − λ are set to 0 once the
/// command is back at 1.
const SETTLED: f64 = 1e-12;

/// The governor's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernorConfig {
    /// m_p: the fraction of `dp_ref_max_pa` the re-timed reference keeps free.
    pub pressure_margin: f64,
    /// m_q: the fraction of the pump's flow Ṽ_P |ω_P| it keeps free.
    pub flow_margin: f64,
    /// λ_min: the slowest the plan may run (> 0: it never stops).
    pub lambda_min: f64,
    /// r_down: the fastest the command λ_c falls, 1/s.
    pub rate_down_per_s: f64,
    /// r_up: the fastest the command λ_c rises, 1/s.
    pub rate_up_per_s: f64,
    /// τ: the time constant of each of the two lags from λ_c to λ, s.
    pub smoothing_s: f64,
}

impl GovernorConfig {
    /// The defaults of `hst show` (`[reference.governor]`).
    pub const DEFAULT: GovernorConfig = GovernorConfig {
        pressure_margin: 0.05,
        flow_margin: 0.1,
        lambda_min: 0.005,
        rate_down_per_s: 1.0,
        rate_up_per_s: 0.5,
        smoothing_s: 0.1,
    };

    /// Every field within its range ([`GovernorField::range`]).
    pub fn validate(&self) -> Result<(), GovernorError> {
        for field in GovernorField::ALL {
            let value = field.value(self);
            let (min, max) = field.range();
            if !(value >= min && value <= max) {
                return Err(GovernorError { field, value });
            }
        }
        Ok(())
    }
}

impl Default for GovernorConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A field of [`GovernorConfig`]. Not `#[non_exhaustive]`: the scenario
/// layer names each by its key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GovernorField {
    /// `pressure_margin`.
    PressureMargin,
    /// `flow_margin`.
    FlowMargin,
    /// `lambda_min`.
    LambdaMin,
    /// `rate_down_per_s`.
    RateDown,
    /// `rate_up_per_s`.
    RateUp,
    /// `smoothing_s`.
    Smoothing,
}

impl GovernorField {
    /// Every field, in the order of [`GovernorConfig`].
    pub const ALL: [GovernorField; 6] = [
        Self::PressureMargin,
        Self::FlowMargin,
        Self::LambdaMin,
        Self::RateDown,
        Self::RateUp,
        Self::Smoothing,
    ];

    /// The field's name in [`GovernorConfig`].
    pub fn name(self) -> &'static str {
        match self {
            Self::PressureMargin => "pressure_margin",
            Self::FlowMargin => "flow_margin",
            Self::LambdaMin => "lambda_min",
            Self::RateDown => "rate_down_per_s",
            Self::RateUp => "rate_up_per_s",
            Self::Smoothing => "smoothing_s",
        }
    }

    /// Its range [min, max] (SI): margins up to half of the limit; λ_min up
    /// to 1 (1: never re-timed); λ from 0 to 1 in 10 ms … 100 s; lags of
    /// 1 ms … 10 s.
    pub fn range(self) -> (f64, f64) {
        match self {
            Self::PressureMargin | Self::FlowMargin => (0.0, 0.5),
            Self::LambdaMin => (0.001, 1.0),
            Self::RateDown | Self::RateUp => (0.01, 100.0),
            Self::Smoothing => (0.001, 10.0),
        }
    }

    /// The unit of its range, with a leading space (none for a fraction).
    pub fn unit(self) -> &'static str {
        match self {
            Self::RateDown | Self::RateUp => " 1/s",
            Self::Smoothing => " s",
            Self::PressureMargin | Self::FlowMargin | Self::LambdaMin => "",
        }
    }

    fn value(self, c: &GovernorConfig) -> f64 {
        match self {
            Self::PressureMargin => c.pressure_margin,
            Self::FlowMargin => c.flow_margin,
            Self::LambdaMin => c.lambda_min,
            Self::RateDown => c.rate_down_per_s,
            Self::RateUp => c.rate_up_per_s,
            Self::Smoothing => c.smoothing_s,
        }
    }
}

/// A [`GovernorConfig`] field outside its range (or not finite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernorError {
    /// The field.
    pub field: GovernorField,
    /// Its value.
    pub value: f64,
}

impl fmt::Display for GovernorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (min, max) = self.field.range();
        write!(
            f,
            "`{}` = {}: must lie within [{min}, {max}]{}",
            self.field.name(),
            self.value,
            self.field.unit()
        )
    }
}

impl core::error::Error for GovernorError {}

/// What the governor takes at a sample: what the ECU has then.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GovernorInput {
    /// τ̂_U of the previous step, N·m.
    pub tau_u_hat_nm: f64,
    /// q̂_U of the previous step, m³/s.
    pub q_u_hat_m3_s: f64,
    /// The measured pump speed ω_P, rad/s.
    pub pump_speed_rad_s: f64,
}

/// The time scaling at a sample: λ = σ̇ and its derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeScale {
    /// λ ∈ [λ_min, 1].
    pub lambda: f64,
    /// λ̇, 1/s.
    pub lambda_dot_per_s: f64,
    /// λ̈, 1/s².
    pub lambda_ddot_per_s2: f64,
}

/// The governor's answer at a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Retimed {
    /// The re-timed ω_Md with its three derivatives: what the controller tracks.
    pub reference: SpeedReference,
    /// The delay t − σ of the re-timed plan, s (≥ 0, never decreasing).
    pub delay_s: f64,
    /// λ and its derivatives.
    pub scale: TimeScale,
}

/// The reference governor ([module docs](self)).
#[derive(Clone, Debug)]
pub struct ReferenceGovernor {
    cfg: GovernorConfig,
    inertia_kg_m2: f64,
    damping_nm_s_per_rad: f64,
    /// L = (1 − m_p) Δp_d,max u_Md Ṽ_M, the torque the pressure limit leaves, N·m.
    torque_limit_nm: f64,
    /// Ṽ_M u_Md, m³/rad.
    motor_flow_m3_per_rad: f64,
    /// (1 − m_q) Ṽ_P, m³/rad.
    pump_flow_m3_per_rad: f64,
    sample_time_s: f64,
    /// The weight T_s/(T_f + T_s) of the low-pass on τ̂_U (1: none).
    torque_filter_weight: f64,
    /// e^{−T_s/τ}, 1 − e^{−T_s/τ} and 1 − (1 + T_s/τ) e^{−T_s/τ}.
    decay: f64,
    decay_complement: f64,
    decay_ramp: f64,
    /// Deficits 1 − λ_c, 1 − λ₁, 1 − λ (they filter as λ does).
    command_deficit: f64,
    lag1_deficit: f64,
    lag2_deficit: f64,
    delay_s: f64,
    /// τ̂_U through the pressure reference's low-pass, N·m (NaN before the first).
    tau_filtered_nm: f64,
    /// Whether a sample has been taken (the lags then integrate from it).
    started: bool,
}

impl ReferenceGovernor {
    /// A governor for the controller configured by `controller` (its nominal
    /// model, u_Md, `dp_ref_max_pa`, sample time and torque filter, as
    /// [`crate::controller::DriveController::new`] accepted them), with
    /// checked settings.
    pub fn new(controller: &ControllerConfig, cfg: GovernorConfig) -> Result<Self, GovernorError> {
        cfg.validate()?;
        let p = &controller.nominal;
        let ts = controller.sample_time_s;
        let h = ts / cfg.smoothing_s;
        let decay = libm::exp(-h);
        let decay_complement = -libm::expm1(-h);
        Ok(Self {
            cfg,
            inertia_kg_m2: p.inertia_kg_m2,
            damping_nm_s_per_rad: p.damping_nm_s_per_rad,
            torque_limit_nm: (1.0 - cfg.pressure_margin)
                * controller.dp_ref_max_pa
                * controller.u_md
                * p.motor_displacement_m3_per_rad,
            motor_flow_m3_per_rad: controller.u_md * p.motor_displacement_m3_per_rad,
            pump_flow_m3_per_rad: (1.0 - cfg.flow_margin) * p.pump_displacement_m3_per_rad,
            sample_time_s: ts,
            torque_filter_weight: ts / (controller.reference_torque_filter_s + ts),
            decay,
            decay_complement,
            decay_ramp: decay_complement - h * decay,
            command_deficit: 0.0,
            lag1_deficit: 0.0,
            lag2_deficit: 0.0,
            delay_s: 0.0,
            tau_filtered_nm: f64::NAN,
            started: false,
        })
    }

    /// The settings.
    pub fn config(&self) -> &GovernorConfig {
        &self.cfg
    }

    /// Back to the state before the first sample (λ = 1, no delay).
    pub fn reset(&mut self) {
        self.command_deficit = 0.0;
        self.lag1_deficit = 0.0;
        self.lag2_deficit = 0.0;
        self.delay_s = 0.0;
        self.tau_filtered_nm = f64::NAN;
        self.started = false;
    }

    /// One sample at `t_s` (the samples `sample_time_s` apart): the plan
    /// re-timed. Total: the answer is finite for a finite plan and time,
    /// whatever the input.
    pub fn step<P: SpeedPlan + ?Sized>(
        &mut self,
        plan: &P,
        t_s: f64,
        input: &GovernorInput,
    ) -> Retimed {
        let known = input.tau_u_hat_nm.is_finite()
            && input.q_u_hat_m3_s.is_finite()
            && input.pump_speed_rad_s.is_finite();
        if known {
            // the first estimate starts the filter (NaN until then)
            self.tau_filtered_nm = if self.tau_filtered_nm.is_finite() {
                self.tau_filtered_nm
                    + self.torque_filter_weight * (input.tau_u_hat_nm - self.tau_filtered_nm)
            } else {
                input.tau_u_hat_nm
            };
        }
        if self.started {
            let target = if known {
                self.target(plan, t_s - self.delay_s, input)
            } else {
                1.0 - self.command_deficit
            };
            let ts = self.sample_time_s;
            let from = self.command_deficit;
            let to = clamp(
                1.0 - target,
                from - self.cfg.rate_up_per_s * ts,
                from + self.cfg.rate_down_per_s * ts,
            );
            self.command_deficit = clamp(to, 0.0, 1.0 - self.cfg.lambda_min);
            self.advance(from);
        }
        self.started = true;
        let scale = self.scale();
        let sigma = t_s - self.delay_s;
        let p = plan.at(sigma);
        let reference = if scale.lambda == 1.0
            && scale.lambda_dot_per_s == 0.0
            && scale.lambda_ddot_per_s2 == 0.0
        {
            p
        } else {
            let (l, ld, ldd) = (
                scale.lambda,
                scale.lambda_dot_per_s,
                scale.lambda_ddot_per_s2,
            );
            SpeedReference {
                omega_rad_s: p.omega_rad_s,
                omega_dot: p.omega_dot * l,
                omega_ddot: p.omega_ddot * l * l + p.omega_dot * ld,
                omega_dddot: p.omega_dddot * l * l * l
                    + 3.0 * p.omega_ddot * l * ld
                    + p.omega_dot * ldd,
            }
        };
        Retimed {
            reference,
            delay_s: self.delay_s,
            scale,
        }
    }

    /// λ and its derivatives from the lags' state:
    /// λ̇ = (λ₁ − λ)/τ, λ̈ = ((λ_c − λ₁)/τ − λ̇)/τ.
    fn scale(&self) -> TimeScale {
        let tau = self.cfg.smoothing_s;
        let lambda_dot = (self.lag2_deficit - self.lag1_deficit) / tau;
        let lag1_dot = (self.lag1_deficit - self.command_deficit) / tau;
        TimeScale {
            lambda: 1.0 - self.lag2_deficit,
            lambda_dot_per_s: lambda_dot,
            lambda_ddot_per_s2: (lag1_dot - lambda_dot) / tau,
        }
    }

    /// The lags over one sample, their input ramping from the deficit `from`
    /// to the new command's (x(u) = x₀ + s u, E = e^{−T_s/τ}):
    ///
    /// x₁(T) = x₀ + sT − sτ + c₁E,  c₁ = x₁(0) − x₀ + sτ
    /// x₂(T) = x₀ − 2sτ + sT + c₁(T/τ)E + c₂E,  c₂ = x₂(0) − x₀ + 2sτ
    /// ∫₀ᵀ x₂ = (x₀ − 2sτ)T + sT²/2 + c₁τ(1 − (1 + T/τ)E) + c₂τ(1 − E)
    ///
    /// the last being what the delay grows by. Rounding is kept from
    /// leaving [0, 1 − λ_min].
    fn advance(&mut self, from: f64) {
        let (ts, tau) = (self.sample_time_s, self.cfg.smoothing_s);
        let s = (self.command_deficit - from) / ts;
        let c1 = self.lag1_deficit - from + s * tau;
        let c2 = self.lag2_deficit - from + 2.0 * s * tau;
        let most = 1.0 - self.cfg.lambda_min;
        let grown = (from - 2.0 * s * tau) * ts
            + 0.5 * s * ts * ts
            + c1 * tau * self.decay_ramp
            + c2 * tau * self.decay_complement;
        self.delay_s += clamp(grown, 0.0, most * ts);
        self.lag1_deficit = clamp(from + s * (ts - tau) + c1 * self.decay, 0.0, most);
        self.lag2_deficit = clamp(
            from + s * (ts - 2.0 * tau) + (c1 * ts / tau + c2) * self.decay,
            0.0,
            most,
        );
        if self.command_deficit == 0.0
            && self.lag1_deficit <= SETTLED
            && self.lag2_deficit <= SETTLED
        {
            self.lag1_deficit = 0.0;
            self.lag2_deficit = 0.0;
        }
    }

    /// λ* at plan time `sigma` ([module docs](self)).
    fn target<P: SpeedPlan + ?Sized>(&self, plan: &P, sigma: f64, input: &GovernorInput) -> f64 {
        let c = &self.cfg;
        let lag = LAG_DELAY_TAU * c.smoothing_s;
        // the plan runs no faster than the fastest of command and lags
        let pace = 1.0
            - self
                .command_deficit
                .min(self.lag1_deficit)
                .min(self.lag2_deficit);
        let horizon = pace * (lag + 1.0 / c.rate_down_per_s);
        let step = horizon / LOOKAHEAD_POINTS as f64;
        let flow_limit = self.pump_flow_m3_per_rad * libm::fabs(input.pump_speed_rad_s);
        if self.clear(plan, sigma, sigma + horizon, input, flow_limit) {
            return 1.0;
        }
        let mut target: f64 = 1.0;
        for i in 0..=LOOKAHEAD_POINTS {
            let ahead = i as f64 * step;
            let bound = self.lambda_max(&plan.at(sigma + ahead), input, flow_limit)
                + c.rate_down_per_s * (ahead / pace - lag).max(0.0);
            target = target.min(bound);
        }
        clamp(target, c.lambda_min, 1.0)
    }

    /// Whether λ_max = 1 at every plan time in [`from`, `to`], by the
    /// plan's box there ([module docs](self)): the largest acceleration
    /// with the largest steady torque in its direction, and the flow at both
    /// ends of the speed range, within the limits. (Sufficient only; the
    /// look-ahead decides where it fails. A box that is not finite fails.)
    fn clear<P: SpeedPlan + ?Sized>(
        &self,
        plan: &P,
        from: f64,
        to: f64,
        input: &GovernorInput,
        flow_limit: f64,
    ) -> bool {
        let b = plan.bounds(from, to);
        if b.omega_dot_min_rad_s2 == 0.0 && b.omega_dot_max_rad_s2 == 0.0 {
            return true;
        }
        let (j, d, limit) = (
            self.inertia_kg_m2,
            self.damping_nm_s_per_rad,
            self.torque_limit_nm,
        );
        let speeding_up = b.omega_dot_max_rad_s2 <= 0.0
            || j * b.omega_dot_max_rad_s2 + (d * b.omega_max_rad_s + self.tau_filtered_nm) <= limit;
        let slowing_down = b.omega_dot_min_rad_s2 >= 0.0
            || j * -b.omega_dot_min_rad_s2 - (d * b.omega_min_rad_s + self.tau_filtered_nm)
                <= limit;
        let flow = |w: f64| libm::fabs(self.motor_flow_m3_per_rad * w + 0.5 * input.q_u_hat_m3_s);
        speeding_up
            && slowing_down
            && flow(b.omega_min_rad_s) <= flow_limit
            && flow(b.omega_max_rad_s) <= flow_limit
    }

    /// λ_max at a point of the plan: the pressure limit, then the flow's.
    fn lambda_max(&self, p: &SpeedReference, input: &GovernorInput, flow_limit: f64) -> f64 {
        let flow = self.motor_flow_m3_per_rad * p.omega_rad_s + 0.5 * input.q_u_hat_m3_s;
        if libm::fabs(flow) > flow_limit && p.omega_dot * flow > 0.0 {
            return 0.0;
        }
        let steady = self.damping_nm_s_per_rad * p.omega_rad_s + self.tau_filtered_nm;
        let accelerating = self.inertia_kg_m2 * libm::fabs(p.omega_dot);
        let room = self.torque_limit_nm - if p.omega_dot > 0.0 { steady } else { -steady };
        if accelerating == 0.0 || accelerating <= room {
            1.0
        } else if room <= 0.0 {
            0.0
        } else {
            room / accelerating
        }
    }
}
