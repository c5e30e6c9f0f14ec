//! Trajectory planning: rest-to-rest 7th-order polynomial segments for the
//! desired motor speed ω_Md, and the pressure reference Δp_d of eq. 43–45.
//!
//! A segment moves ω_Md from the previous level to `omega_rad_s` between
//! `from_s` and `to_s` along ω(σ) = ω₀ + Δω (35σ⁴ − 84σ⁵ + 70σ⁶ − 20σ⁷),
//! σ = (t − t₀)/T: velocity, acceleration *and jerk* of ω are zero at both
//! ends, so the pressure reference, which needs ω⃛_Md (eq. 45), is continuous.
//!
//! Whatever the controller tracks and the reference governor re-times is a
//! [`SpeedPlan`]: ω_Md with its three derivatives at any time, and a box
//! that holds it over a stretch. [`SpeedTrajectory`] is one; hst-sim's
//! smoothed measured cycle is another.

/// One rest-to-rest move of the speed reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start of the move, s.
    pub from_s: f64,
    /// End of the move, s (> `from_s`).
    pub to_s: f64,
    /// Speed level at the end of the move, rad/s.
    pub omega_rad_s: f64,
}

/// The paper's speed reference, from rest: ω_Md from 0 to 120 rad/s over
/// 0.5–5.5 s, held, then to 40 rad/s over 6.5–9.5 s
/// (`docs/reference-parameters.md`, "The paper's scenario on this vehicle";
/// the segments of the `paper` scenario's `[reference]`).
pub const PAPER_SEGMENTS: [Segment; 2] = [
    Segment {
        from_s: 0.5,
        to_s: 5.5,
        omega_rad_s: 120.0,
    },
    Segment {
        from_s: 6.5,
        to_s: 9.5,
        omega_rad_s: 40.0,
    },
];

/// ω_Md and its first three time derivatives at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpeedReference {
    /// ω_Md, rad/s.
    pub omega_rad_s: f64,
    /// ω̇_Md, rad/s².
    pub omega_dot: f64,
    /// ω̈_Md, rad/s³.
    pub omega_ddot: f64,
    /// ω⃛_Md, rad/s⁴.
    pub omega_dddot: f64,
}

/// A plan of the desired motor speed ω_Md that can be evaluated at any
/// time: what the controller tracks, and what the reference governor
/// ([`crate::governor`]) re-times, evaluating it at plan times σ ≤ t and
/// ahead of σ in any order.
pub trait SpeedPlan {
    /// ω_Md and its first three time derivatives at `t_s`, each the exact
    /// derivative of the one above, ω⃛_Md continuous; finite for a finite
    /// `t_s`.
    fn at(&self, t_s: f64) -> SpeedReference;

    /// A box that holds (ω_Md, ω̇_Md) at every time of [`from_s`, `to_s`]
    /// (`from_s` ≤ `to_s`), at most as costly as a few [`Self::at`]: the
    /// governor's test that a stretch of the plan needs no re-timing.
    /// [`PlanBounds::UNKNOWN`] is always a correct answer (the governor then
    /// looks ahead point by point).
    fn bounds(&self, from_s: f64, to_s: f64) -> PlanBounds;
}

/// Where a plan stays over a stretch of time: ω_Md ∈ [`omega_min_rad_s`,
/// `omega_max_rad_s`] and ω̇_Md ∈ [`omega_dot_min_rad_s2`,
/// `omega_dot_max_rad_s2`].
///
/// [`omega_min_rad_s`]: Self::omega_min_rad_s
/// [`omega_max_rad_s`]: Self::omega_max_rad_s
/// [`omega_dot_min_rad_s2`]: Self::omega_dot_min_rad_s2
/// [`omega_dot_max_rad_s2`]: Self::omega_dot_max_rad_s2
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanBounds {
    /// The lowest ω_Md, rad/s.
    pub omega_min_rad_s: f64,
    /// The highest ω_Md, rad/s.
    pub omega_max_rad_s: f64,
    /// The lowest ω̇_Md, rad/s².
    pub omega_dot_min_rad_s2: f64,
    /// The highest ω̇_Md, rad/s².
    pub omega_dot_max_rad_s2: f64,
}

impl PlanBounds {
    /// No bound at all: every value is possible.
    pub const UNKNOWN: PlanBounds = PlanBounds {
        omega_min_rad_s: f64::NEG_INFINITY,
        omega_max_rad_s: f64::INFINITY,
        omega_dot_min_rad_s2: f64::NEG_INFINITY,
        omega_dot_max_rad_s2: f64::INFINITY,
    };
}

/// The largest rate of the rest-to-rest polynomial, max p′(σ) = 35/16 at σ = ½.
const PEAK_RATE: f64 = 35.0 / 16.0;

/// The normalised rest-to-rest polynomial p(σ) = 35σ⁴ − 84σ⁵ + 70σ⁶ − 20σ⁷ and
/// its first three derivatives with respect to σ, for σ ∈ [0, 1].
#[inline]
pub fn rest_to_rest(sigma: f64) -> [f64; 4] {
    let s = sigma;
    let s2 = s * s;
    let s3 = s2 * s;
    let s4 = s3 * s;
    [
        s4 * (35.0 - 84.0 * s + 70.0 * s2 - 20.0 * s3),
        s3 * (140.0 - 420.0 * s + 420.0 * s2 - 140.0 * s3),
        s2 * (420.0 - 1680.0 * s + 2100.0 * s2 - 840.0 * s3),
        s * (840.0 - 5040.0 * s + 8400.0 * s2 - 4200.0 * s3),
    ]
}

/// A speed reference made of consecutive segments, borrowed from the caller
/// (no allocation). Segments must be ordered and must not overlap; between
/// and after them the level is held.
#[derive(Clone, Copy, Debug)]
pub struct SpeedTrajectory<'a> {
    /// ω_Md before the first segment, rad/s.
    pub initial_omega_rad_s: f64,
    /// The moves, in time order.
    pub segments: &'a [Segment],
}

/// Why a list of segments is not a trajectory. Not `#[non_exhaustive]`: the
/// scenario layer translates each case into its key.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrajectoryError {
    /// Segment `index` does not end after it starts, or a time is not finite.
    EndsBeforeStart {
        /// Index of the segment.
        index: usize,
    },
    /// Segment `index` starts before segment `index − 1` ends.
    Overlaps {
        /// Index of the later segment.
        index: usize,
    },
    /// Segment `index` has a target speed that is not finite.
    NonFiniteSpeed {
        /// Index of the segment.
        index: usize,
    },
}

impl core::fmt::Display for TrajectoryError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::EndsBeforeStart { index } => write!(
                f,
                "segment {index}: from_s and to_s must be finite and to_s after from_s"
            ),
            Self::Overlaps { index } => {
                write!(f, "segment {index} starts before the previous segment ends")
            }
            Self::NonFiniteSpeed { index } => {
                write!(f, "segment {index}: omega_rad_s must be finite")
            }
        }
    }
}

impl core::error::Error for TrajectoryError {}

impl<'a> SpeedTrajectory<'a> {
    /// A trajectory from `initial_omega_rad_s` through `segments`, checked.
    pub fn new(initial_omega_rad_s: f64, segments: &'a [Segment]) -> Result<Self, TrajectoryError> {
        let mut prev_end = f64::NEG_INFINITY;
        for (index, s) in segments.iter().enumerate() {
            if !(s.from_s.is_finite() && s.to_s.is_finite() && s.to_s > s.from_s) {
                return Err(TrajectoryError::EndsBeforeStart { index });
            }
            if s.from_s < prev_end {
                return Err(TrajectoryError::Overlaps { index });
            }
            if !s.omega_rad_s.is_finite() {
                return Err(TrajectoryError::NonFiniteSpeed { index });
            }
            prev_end = s.to_s;
        }
        Ok(Self {
            initial_omega_rad_s,
            segments,
        })
    }

    /// ω_Md and its derivatives at time `t_s`.
    pub fn at(&self, t_s: f64) -> SpeedReference {
        let mut level = self.initial_omega_rad_s;
        for s in self.segments {
            if t_s < s.from_s {
                break;
            }
            let delta = s.omega_rad_s - level;
            if t_s < s.to_s {
                let span = s.to_s - s.from_s;
                let p = rest_to_rest((t_s - s.from_s) / span);
                return SpeedReference {
                    omega_rad_s: level + delta * p[0],
                    omega_dot: delta * p[1] / span,
                    omega_ddot: delta * p[2] / (span * span),
                    omega_dddot: delta * p[3] / (span * span * span),
                };
            }
            level = s.omega_rad_s;
        }
        SpeedReference {
            omega_rad_s: level,
            ..SpeedReference::default()
        }
    }
}

impl SpeedPlan for SpeedTrajectory<'_> {
    /// [`SpeedTrajectory::at`].
    fn at(&self, t_s: f64) -> SpeedReference {
        SpeedTrajectory::at(self, t_s)
    }

    /// The hull of the segments that overlap [`from_s`, `to_s`], each moving
    /// between its two levels at a rate of at most its peak 35/16 |Δω|/T
    /// (of the sign of its move); the level held there if none does.
    fn bounds(&self, from_s: f64, to_s: f64) -> PlanBounds {
        let mut level = self.initial_omega_rad_s;
        let mut hull: Option<PlanBounds> = None;
        for s in self.segments {
            if s.from_s >= to_s {
                break;
            }
            let start = level;
            level = s.omega_rad_s;
            if s.to_s <= from_s {
                continue;
            }
            let rate = PEAK_RATE * (level - start) / (s.to_s - s.from_s);
            let (lo, hi) = (start.min(level), start.max(level));
            let (slow, fast) = (rate.min(0.0), rate.max(0.0));
            hull = Some(match hull {
                None => PlanBounds {
                    omega_min_rad_s: lo,
                    omega_max_rad_s: hi,
                    omega_dot_min_rad_s2: slow,
                    omega_dot_max_rad_s2: fast,
                },
                Some(b) => PlanBounds {
                    omega_min_rad_s: b.omega_min_rad_s.min(lo),
                    omega_max_rad_s: b.omega_max_rad_s.max(hi),
                    omega_dot_min_rad_s2: b.omega_dot_min_rad_s2.min(slow),
                    omega_dot_max_rad_s2: b.omega_dot_max_rad_s2.max(fast),
                },
            });
        }
        hull.unwrap_or(PlanBounds {
            omega_min_rad_s: level,
            omega_max_rad_s: level,
            omega_dot_min_rad_s2: 0.0,
            omega_dot_max_rad_s2: 0.0,
        })
    }
}

/// Δp_d and its first two time derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PressureReference {
    /// Δp_d, Pa.
    pub dp_pa: f64,
    /// Δṗ_d, Pa/s.
    pub dp_dot: f64,
    /// Δp̈_d, Pa/s².
    pub dp_ddot: f64,
}

/// τ̂_U as it enters the pressure reference, with its first two time
/// derivatives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TorqueReference {
    /// τ_U, N·m.
    pub tau_nm: f64,
    /// τ̇_U, N·m/s.
    pub tau_dot: f64,
    /// τ̈_U, N·m/s².
    pub tau_ddot: f64,
}

impl TorqueReference {
    /// A torque whose derivatives are neglected, as in the paper's eq. 44–45.
    /// (They are −0.0, IEEE 754's additive identity: x + (−0.0) is x for
    /// every x, also −0.0, so Δp_d's derivatives are bit for bit those
    /// without the terms.)
    pub fn constant(tau_nm: f64) -> Self {
        Self {
            tau_nm,
            tau_dot: -0.0,
            tau_ddot: -0.0,
        }
    }
}

/// The pressure reference of eq. 43–45 with the motor at the desired input
/// u_Md and τ̂_U's derivatives neglected, as in the paper:
/// [`pressure_reference_of_torque`] with [`TorqueReference::constant`].
pub fn pressure_reference(
    inertia_kg_m2: f64,
    damping_nm_s_per_rad: f64,
    motor_displacement_m3_per_rad: f64,
    u_md: f64,
    tau_u_hat_nm: f64,
    r: &SpeedReference,
    dp_max_pa: f64,
) -> PressureReference {
    pressure_reference_of_torque(
        inertia_kg_m2,
        damping_nm_s_per_rad,
        motor_displacement_m3_per_rad,
        u_md,
        &TorqueReference::constant(tau_u_hat_nm),
        r,
        dp_max_pa,
    )
}

/// The pressure reference of eq. 43–45 with the motor at the desired input
/// u_Md, and the derivatives of the torque it balances:
///
/// Δp_d  = (J_V ω̇_Md + d_V ω_Md + τ_U)/(u_Md Ṽ_M)          (43)
/// Δṗ_d  = (J_V ω̈_Md + d_V ω̇_Md + τ̇_U)/(u_Md Ṽ_M)          (44)
/// Δp̈_d  = (J_V ω⃛_Md + d_V ω̈_Md + τ̈_U)/(u_Md Ṽ_M)          (45, as it is meant)
///
/// The paper neglects τ̇_U and τ̈_U ([`TorqueReference::constant`]); eq. 45
/// as printed repeats ω̈ where the third derivative is meant. `dp_max_pa`
/// limits |Δp_d| to what the circuit can hold (below the relief setting);
/// while the limit is active the derivatives are zero.
pub fn pressure_reference_of_torque(
    inertia_kg_m2: f64,
    damping_nm_s_per_rad: f64,
    motor_displacement_m3_per_rad: f64,
    u_md: f64,
    torque: &TorqueReference,
    r: &SpeedReference,
    dp_max_pa: f64,
) -> PressureReference {
    let k = 1.0 / (u_md * motor_displacement_m3_per_rad);
    let dp =
        k * (inertia_kg_m2 * r.omega_dot + damping_nm_s_per_rad * r.omega_rad_s + torque.tau_nm);
    if libm::fabs(dp) > dp_max_pa {
        return PressureReference {
            dp_pa: crate::math::clamp(dp, -dp_max_pa, dp_max_pa),
            dp_dot: 0.0,
            dp_ddot: 0.0,
        };
    }
    PressureReference {
        dp_pa: dp,
        dp_dot: k
            * (inertia_kg_m2 * r.omega_ddot + damping_nm_s_per_rad * r.omega_dot + torque.tau_dot),
        dp_ddot: k
            * (inertia_kg_m2 * r.omega_dddot
                + damping_nm_s_per_rad * r.omega_ddot
                + torque.tau_ddot),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn polynomial_is_rest_to_rest_up_to_jerk() {
        let p0 = rest_to_rest(0.0);
        let p1 = rest_to_rest(1.0);
        assert_eq!(p0, [0.0; 4]);
        assert_relative_eq!(p1[0], 1.0, epsilon = 1e-12);
        for d in &p1[1..] {
            assert_relative_eq!(*d, 0.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        // the paper's first move alone
        let traj = SpeedTrajectory::new(0.0, &PAPER_SEGMENTS[..1]).unwrap();
        let h = 1e-5;
        for t in [0.7, 1.9, 3.0, 4.2, 5.3] {
            let r = traj.at(t);
            let (a, b) = (traj.at(t - h), traj.at(t + h));
            assert_relative_eq!(
                r.omega_dot,
                (b.omega_rad_s - a.omega_rad_s) / (2.0 * h),
                max_relative = 1e-6
            );
            assert_relative_eq!(
                r.omega_ddot,
                (b.omega_dot - a.omega_dot) / (2.0 * h),
                max_relative = 1e-5,
                epsilon = 1e-6
            );
            assert_relative_eq!(
                r.omega_dddot,
                (b.omega_ddot - a.omega_ddot) / (2.0 * h),
                max_relative = 1e-5,
                epsilon = 1e-6
            );
        }
    }

    #[test]
    fn segments_chain_and_hold() {
        let traj = SpeedTrajectory::new(0.0, &PAPER_SEGMENTS).unwrap();
        assert_eq!(traj.at(0.2).omega_rad_s, 0.0);
        assert_relative_eq!(traj.at(3.0).omega_rad_s, 60.0, epsilon = 1e-9);
        assert_eq!(traj.at(6.0).omega_rad_s, 120.0);
        assert_eq!(traj.at(6.0).omega_dot, 0.0);
        assert_relative_eq!(traj.at(8.0).omega_rad_s, 80.0, epsilon = 1e-9);
        assert_eq!(traj.at(10.0).omega_rad_s, 40.0);
        // peak acceleration of the 7th-order move: 35/16 Δω/T
        assert_relative_eq!(
            traj.at(3.0).omega_dot,
            35.0 / 16.0 * 120.0 / 5.0,
            epsilon = 1e-9
        );
    }

    #[test]
    fn the_bounds_hold_the_plan_over_any_stretch() {
        let traj = SpeedTrajectory::new(10.0, &PAPER_SEGMENTS).unwrap();
        let stretches = [
            (0.0, 0.4),
            (0.0, 2.0),
            (3.0, 7.0),
            (5.6, 6.4),
            (9.0, 12.0),
            (10.0, 11.0),
        ];
        for (from, to) in stretches {
            let b = SpeedPlan::bounds(&traj, from, to);
            for i in 0..=2000 {
                let r = traj.at(from + (to - from) * f64::from(i) / 2000.0);
                assert!(
                    r.omega_rad_s >= b.omega_min_rad_s
                        && r.omega_rad_s <= b.omega_max_rad_s
                        && r.omega_dot >= b.omega_dot_min_rad_s2 - 1e-12
                        && r.omega_dot <= b.omega_dot_max_rad_s2 + 1e-12,
                    "[{from}, {to}]: {r:?} outside {b:?}"
                );
            }
        }
        // a hold is a point at rest; a move has the peak rate of its segment
        let rest = SpeedPlan::bounds(&traj, 5.6, 6.4);
        assert_eq!((rest.omega_min_rad_s, rest.omega_max_rad_s), (120.0, 120.0));
        assert_eq!(
            (rest.omega_dot_min_rad_s2, rest.omega_dot_max_rad_s2),
            (0.0, 0.0)
        );
        let both = SpeedPlan::bounds(&traj, 3.0, 7.0);
        assert_eq!((both.omega_min_rad_s, both.omega_max_rad_s), (10.0, 120.0));
        assert_relative_eq!(both.omega_dot_max_rad_s2, 35.0 / 16.0 * 110.0 / 5.0);
        assert_relative_eq!(both.omega_dot_min_rad_s2, -35.0 / 16.0 * 80.0 / 3.0);
    }

    #[test]
    fn bad_segments_are_rejected() {
        let segment = |from_s, to_s, omega_rad_s| Segment {
            from_s,
            to_s,
            omega_rad_s,
        };
        let backwards = [segment(2.0, 1.0, 1.0)];
        assert_eq!(
            SpeedTrajectory::new(0.0, &backwards).unwrap_err(),
            TrajectoryError::EndsBeforeStart { index: 0 }
        );
        let overlap = [segment(0.0, 2.0, 1.0), segment(1.0, 3.0, 2.0)];
        assert_eq!(
            SpeedTrajectory::new(0.0, &overlap).unwrap_err(),
            TrajectoryError::Overlaps { index: 1 }
        );
    }

    #[test]
    fn pressure_reference_is_the_torque_balance_at_u_md() {
        let r = SpeedReference {
            omega_rad_s: 100.0,
            omega_dot: 10.0,
            omega_ddot: 2.0,
            omega_dddot: 1.0,
        };
        let (j, d, v, u) = (3.5, 0.8, 1.2732e-5, 0.8);
        let p = pressure_reference(j, d, v, u, 50.0, &r, 4e7);
        assert_relative_eq!(
            p.dp_pa * u * v,
            j * 10.0 + d * 100.0 + 50.0,
            max_relative = 1e-12
        );
        assert_relative_eq!(p.dp_dot * u * v, j * 2.0 + d * 10.0, max_relative = 1e-12);
        assert_relative_eq!(p.dp_ddot * u * v, j * 1.0 + d * 2.0, max_relative = 1e-12);
        let limited = pressure_reference(j, d, v, u, 50.0, &r, 1e7);
        assert_eq!(limited.dp_pa, 1e7);
        assert_eq!(limited.dp_dot, 0.0);
    }
}
