//! The sections that act on the simulated plant only: `[truth]` (the scale
//! factors of the truth), `[engine]` (what drives the pump) and
//! `[[disturbance]]` (events), with their own rules.

use crate::error::Check;
use crate::vehicle::{VehicleParams, VehicleScale};
use crate::ScenarioError;
use serde::{Deserialize, Serialize};

/// The `[truth]` section: how the simulated truth deviates from the nominal
/// parameters (named apart from the trait `Truth` of the simulation, the plants).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TruthSettings {
    /// Truth = nominal × these factors, per key.
    pub scale: VehicleScale,
}

impl TruthSettings {
    /// Every factor finite and > 0, and the truth they give from `plant`
    /// (`[plant]`, checked before) within the rules of `[plant]`.
    pub(super) fn validate(&self, plant: &VehicleParams, at: &Check) -> Result<(), ScenarioError> {
        self.scale
            .check()
            .map_err(|(k, v, why)| at.invalid(&format!("truth.scale.{k}"), &v, why))?;
        plant.scaled(&self.scale).check().map_err(|(k, v, why)| {
            at.invalid(
                &format!("truth.scale.{k}"),
                &v,
                &format!("gives a truth value that {why}"),
            )
        })
    }
}

/// An event acting on the simulated plant only (never on the controller's
/// nominal model): from `at_s` on, or, for a pile, from where the vehicle
/// meets it. Several events of a kind add up.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Disturbance {
    /// An extra cross-port flow k·Δp from the high- to the low-pressure line
    /// (a relief valve that does not close).
    ExtraLeakage {
        /// Start, s.
        at_s: f64,
        /// k, m³/(s·Pa).
        coefficient_m3_per_s_pa: f64,
    },
    /// An extra load torque at the motor shaft.
    LoadTorqueStep {
        /// Start, s.
        at_s: f64,
        /// Torque, N·m (positive opposes forward motion).
        torque_nm: f64,
    },
    /// The motor shaft is blocked from `at_s` on (the vehicle against a wall):
    /// ω_M is set to 0 at the first sample instant from then and held.
    ShaftLocked {
        /// Start, s.
        at_s: f64,
    },
    /// A pile of material that the bucket of a wheel loader pushes into: a
    /// tractive resistance by the penetration d = x − `at_m` of the vehicle
    /// at x = θ_M r_w/(i_g i_a) (the truth's wheel radius and ratios; θ_M = 0
    /// at the start, forward = positive θ_M), moving at v = ω_M r_w/(i_g i_a):
    ///
    /// F = F(d) σ(v), F(d) = 0 for d ≤ 0, min(k d, F_max) for d > 0,
    /// σ(v) = clamp(v/v_c, 0, 1),
    ///
    /// at the motor shaft τ = F r_w/(i_g i_a), opposing forward motion. The
    /// pile is dissipative: it resists the bucket moving into it, with the
    /// force its penetration has built, and never pushes back: backing out
    /// (v ≤ 0) it takes no force, and the work done on it is not returned.
    /// σ regularises the resistance at rest (a Coulomb-like force that
    /// would be set-valued at v = 0): a drive pushing with a thrust F_T
    /// below F(d) creeps on into the pile at v = v_c F_T/F(d) ≤ v_c, as
    /// material that gives way. Continuous in d and v (kinks at d = 0, at
    /// k d = F_max and at v = 0, v_c): what the integrators see is no step.
    /// (`pile_force_n` and `pile_engagement` of the simulated truth).
    Pile {
        /// Where the bucket meets the pile: the vehicle's travel from its
        /// position at t = 0, m (≥ 0).
        at_m: f64,
        /// k: resistance per metre of penetration, N/m (> 0; a 6 t loader's
        /// pile of gravel: 30–60 kN at 0.5–1 m, k ≈ 60 000).
        stiffness_n_per_m: f64,
        /// F_max: the most the pile resists, N (> 0; absent: no limit), e.g.
        /// where the material gives way or flows around the bucket.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_force_n: Option<f64>,
        /// v_c: the speed into the pile at which the resistance is whole,
        /// m/s (> 0; default 0.05). Smaller is closer to a dry-friction
        /// pile and stiffer for the integrator: its time constant at the
        /// motor shaft is J v_c/(F (r_w/(i_g i_a))²), 10 ms for the
        /// reference vehicle at 40 kN.
        #[serde(default = "default_pile_creep_speed")]
        creep_speed_m_s: f64,
    },
    /// A grade from `at_s` on: the weight's component along the road,
    /// F = m g sin(atan(G/100)) for a grade of G percent (15 %: 8.53°,
    /// F = 0.148 m g), at the motor shaft τ = F r_w/(i_g i_a) with the
    /// truth's mass, wheel radius and ratios. Positive G climbs when the
    /// vehicle goes forward (the load opposes forward motion); the
    /// vehicle at rest on it is held by the drive alone (there is no
    /// service brake in the model).
    Grade {
        /// Start, s.
        at_s: f64,
        /// G, % (rise per 100 of run; within ±100, 45°).
        grade_percent: f64,
    },
    /// The working hydraulics (the bucket and boom pump, driven by the same
    /// diesel): a torque load on the engine at the pump shaft from `at_s`
    /// until `until_s` (absent: to the end), added to the drive pump's
    /// torque: J_E ω̇_P = τ_E(ω_P) − τ_P − τ_H. Needs `engine.model =
    /// "governed"` (a constant pump speed takes no torque).
    Hydraulics {
        /// Start, s.
        at_s: f64,
        /// End, s (> `at_s`; absent: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        until_s: Option<f64>,
        /// τ_H, N·m at the pump shaft (≥ 0).
        torque_nm: f64,
    },
}

impl Disturbance {
    /// When the event starts, s (`None` for a pile: it acts by position).
    pub fn at_s(&self) -> Option<f64> {
        match self {
            Disturbance::ExtraLeakage { at_s, .. }
            | Disturbance::LoadTorqueStep { at_s, .. }
            | Disturbance::ShaftLocked { at_s }
            | Disturbance::Hydraulics { at_s, .. }
            | Disturbance::Grade { at_s, .. } => Some(*at_s),
            Disturbance::Pile { .. } => None,
        }
    }

    /// `[[disturbance]]` entry `index` under the scenario's engine `engine`:
    /// a start at or after 0, a leakage coefficient ≥ 0, a finite torque; a
    /// pile at ≥ 0 m with a stiffness, a limit and a creep speed > 0; a
    /// grade within ±100 %; the working
    /// hydraulics' torque ≥ 0, an end after its start, and a governed engine.
    pub(super) fn validate(
        &self,
        index: usize,
        engine: EngineModel,
        at: &Check,
    ) -> Result<(), ScenarioError> {
        let key = format!("disturbance[{index}]");
        if let Some(at_s) = self.at_s() {
            at.non_negative(&format!("{key}.at_s"), at_s)?;
        }
        match self {
            Disturbance::ExtraLeakage {
                coefficient_m3_per_s_pa,
                ..
            } => at.non_negative(
                &format!("{key}.coefficient_m3_per_s_pa"),
                *coefficient_m3_per_s_pa,
            ),
            Disturbance::LoadTorqueStep { torque_nm, .. } => {
                at.finite(&format!("{key}.torque_nm"), *torque_nm)
            }
            Disturbance::ShaftLocked { .. } => Ok(()),
            Disturbance::Pile {
                at_m,
                stiffness_n_per_m,
                max_force_n,
                creep_speed_m_s,
            } => {
                at.non_negative(&format!("{key}.at_m"), *at_m)?;
                at.positive(&format!("{key}.stiffness_n_per_m"), *stiffness_n_per_m)?;
                at.positive(&format!("{key}.creep_speed_m_s"), *creep_speed_m_s)?;
                match max_force_n {
                    Some(f) => at.positive(&format!("{key}.max_force_n"), *f),
                    None => Ok(()),
                }
            }
            Disturbance::Grade { grade_percent, .. } => {
                if !(grade_percent.is_finite() && grade_percent.abs() <= 100.0) {
                    return Err(at.invalid(
                        &format!("{key}.grade_percent"),
                        grade_percent,
                        "must lie within [-100, 100] (45°)",
                    ));
                }
                Ok(())
            }
            Disturbance::Hydraulics {
                at_s,
                until_s,
                torque_nm,
            } => {
                at.non_negative(&format!("{key}.torque_nm"), *torque_nm)?;
                if let Some(until) = *until_s {
                    if !(until.is_finite() && until > *at_s) {
                        return Err(at.invalid(
                            &format!("{key}.until_s"),
                            &until,
                            "must be finite and after at_s",
                        ));
                    }
                }
                if engine != EngineModel::Governed {
                    return Err(at.invalid(
                        &format!("{key}.kind"),
                        &"\"hydraulics\"",
                        "needs engine.model = \"governed\": with a constant pump speed \
                         nothing takes the working hydraulics' torque",
                    ));
                }
                Ok(())
            }
        }
    }
}

fn default_pile_creep_speed() -> f64 {
    0.05
}

/// `constant` (the pump turns at `plant.pump_speed_rpm`) or `governed`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EngineModel {
    /// Fixed pump speed.
    Constant,
    /// A diesel engine with a droop governor and a full-load curve (`hst_core::engine`).
    Governed,
}

/// The engine driving the pump.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Engine {
    /// `constant` or `governed`.
    pub model: EngineModel,
    /// Inertia of engine, flywheel and pump at the pump shaft, kg·m².
    pub inertia_kg_m2: f64,
    /// Governor high-idle speed, rpm.
    pub high_idle_rpm: f64,
    /// Governor droop: full-load torque is asked for at high idle × (1 − droop).
    pub droop: f64,
    /// Drag torque of the engine without fuel (above high idle), N·m.
    pub drag_torque_nm: f64,
    /// Full-load torque curve `[[rpm, N·m], ...]`, ascending in speed.
    pub full_load_torque: Vec<[f64; 2]>,
    /// Below this speed the engine has stalled: no torque but its drag, rpm.
    pub stall_rpm: f64,
}

impl Default for Engine {
    /// A 75 kW class diesel: 420 N·m at 1400 rpm, 375 N·m at 1900 rpm.
    fn default() -> Self {
        Self {
            model: EngineModel::Constant,
            inertia_kg_m2: 1.5,
            high_idle_rpm: 2100.0,
            droop: 0.1,
            drag_torque_nm: 40.0,
            full_load_torque: vec![
                [1000.0, 300.0],
                [1400.0, 420.0],
                [1800.0, 400.0],
                [2200.0, 330.0],
            ],
            stall_rpm: 500.0,
        }
    }
}

impl Engine {
    /// Inertia, high idle > 0, drag ≥ 0, droop in (0, 1), and 1 to
    /// [`hst_core::engine::MAX_CURVE_POINTS`] full-load points of speed > 0
    /// and torque ≥ 0, in ascending speed.
    pub(super) fn validate(&self, at: &Check) -> Result<(), ScenarioError> {
        at.positive("engine.inertia_kg_m2", self.inertia_kg_m2)?;
        at.positive("engine.high_idle_rpm", self.high_idle_rpm)?;
        at.non_negative("engine.drag_torque_nm", self.drag_torque_nm)?;
        if !(self.stall_rpm >= 0.0 && self.stall_rpm < self.high_idle_rpm) {
            return Err(at.invalid(
                "engine.stall_rpm",
                &self.stall_rpm,
                "must lie within [0, high_idle_rpm)",
            ));
        }
        if !(self.droop > 0.0 && self.droop < 1.0) {
            return Err(at.invalid(
                "engine.droop",
                &self.droop,
                "must lie strictly between 0 and 1",
            ));
        }
        let curve = &self.full_load_torque;
        if curve.is_empty() || curve.len() > hst_core::engine::MAX_CURVE_POINTS {
            return Err(at.invalid(
                "engine.full_load_torque",
                &curve.len(),
                &format!(
                    "needs 1 to {} [rpm, N*m] points",
                    hst_core::engine::MAX_CURVE_POINTS
                ),
            ));
        }
        for (i, p) in curve.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0] > 0.0 && p[1] >= 0.0) {
                return Err(at.invalid(
                    &format!("engine.full_load_torque[{i}]"),
                    &format!("{p:?}"),
                    "needs a speed > 0 and a torque >= 0",
                ));
            }
            if i > 0 && p[0] <= curve[i - 1][0] {
                return Err(at.invalid(
                    &format!("engine.full_load_torque[{i}]"),
                    &p[0],
                    "speeds must increase",
                ));
            }
        }
        Ok(())
    }
}
