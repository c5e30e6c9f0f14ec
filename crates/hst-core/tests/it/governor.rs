//! The reference governor: a feasible plan passes bit for bit, an
//! infeasible one is re-timed within the limits, λ is C² within its own
//! limits, the re-timed reference's derivatives are those of its value, and
//! every input is taken without a panic.

use crate::common::config;
use hst_core::controller::ControllerConfig;
use hst_core::governor::{
    GovernorConfig, GovernorField, GovernorInput, ReferenceGovernor, Retimed,
};
use hst_core::smc::SmcConfig;
use hst_core::trajectory::{pressure_reference, Segment, SpeedTrajectory, PAPER_SEGMENTS};

const TS: f64 = 1e-3;

/// The paper's controller on the reference vehicle, the vehicle's inertia
/// scaled by `mass_factor`.
fn controller(mass_factor: f64) -> ControllerConfig {
    let mut c = config(SmcConfig::PAPER.switching);
    c.nominal.inertia_kg_m2 *= mass_factor;
    c
}

/// The estimates of a vehicle in motion (load and friction), the reference
/// pump speed.
fn input(tau_u_hat_nm: f64) -> GovernorInput {
    GovernorInput {
        tau_u_hat_nm,
        q_u_hat_m3_s: 5e-5,
        pump_speed_rad_s: 209.44,
    }
}

/// Every sample of `duration_s` through a governor with the defaults.
fn run(
    c: &ControllerConfig,
    plan: &[Segment],
    input: GovernorInput,
    duration_s: f64,
) -> Vec<Retimed> {
    let mut g = ReferenceGovernor::new(c, GovernorConfig::DEFAULT).unwrap();
    let plan = SpeedTrajectory::new(0.0, plan).unwrap();
    (0..=(duration_s / TS).round() as u64)
        .map(|k| g.step(&plan, k as f64 * TS, &input))
        .collect()
}

/// Δp_d of eq. 43 without its limit, Pa.
fn needed_dp_pa(c: &ControllerConfig, tau_u_hat_nm: f64, r: &Retimed) -> f64 {
    let p = &c.nominal;
    pressure_reference(
        p.inertia_kg_m2,
        p.damping_nm_s_per_rad,
        p.motor_displacement_m3_per_rad,
        c.u_md,
        tau_u_hat_nm,
        &r.reference,
        f64::INFINITY,
    )
    .dp_pa
}

#[test]
fn a_feasible_plan_is_the_plan_bit_for_bit() {
    let c = controller(1.0);
    let plan = SpeedTrajectory::new(0.0, &PAPER_SEGMENTS).unwrap();
    let out = run(&c, &PAPER_SEGMENTS, input(100.0), 10.0);
    // the plan needs 300 bar at most here: the governor never acts
    let peak = out
        .iter()
        .map(|r| needed_dp_pa(&c, 100.0, r))
        .fold(0.0, f64::max);
    assert!(peak > 2.5e7 && peak < 3.5e7, "{peak}");
    for (k, r) in out.iter().enumerate() {
        let t = k as f64 * TS;
        assert_eq!(r.reference, plan.at(t), "t = {t}");
        assert_eq!(r.delay_s.to_bits(), 0, "t = {t}");
        assert_eq!(r.scale.lambda, 1.0);
        assert_eq!(
            (r.scale.lambda_dot_per_s, r.scale.lambda_ddot_per_s2),
            (0.0, 0.0)
        );
    }
}

#[test]
fn twice_the_mass_is_re_timed_within_the_pressure_limit_and_back_to_one() {
    let c = controller(2.0);
    let tau = 130.0;
    let plan = SpeedTrajectory::new(0.0, &PAPER_SEGMENTS).unwrap();
    let out = run(&c, &PAPER_SEGMENTS, input(tau), 12.0);
    // as planned, the acceleration needs far more than dp_max = 400 bar
    let planned = (0..=10_000)
        .map(|k| {
            let r = plan.at(k as f64 * TS);
            needed_dp_pa(
                &c,
                tau,
                &Retimed {
                    reference: r,
                    ..out[0]
                },
            )
        })
        .fold(0.0, f64::max);
    assert!(planned > 4.6e7, "{planned}");
    // re-timed, it stays below (1 − m_p) dp_max, to what the lags leave
    let limit = (1.0 - GovernorConfig::DEFAULT.pressure_margin) * c.dp_ref_max_pa;
    let worst = out
        .iter()
        .map(|r| needed_dp_pa(&c, tau, r))
        .fold(0.0, f64::max);
    assert!(
        worst < limit + 0.5e5 && worst > limit - 5e5,
        "{worst} against {limit}"
    );
    // the re-timed reference is the plan, later by the delay
    for (k, r) in out.iter().enumerate() {
        let t = k as f64 * TS;
        assert_eq!(r.reference.omega_rad_s, plan.at(t - r.delay_s).omega_rad_s);
    }
    let delay = out.last().unwrap().delay_s;
    assert!(delay > 0.5 && delay < 3.0, "{delay}");
    // feasible again: λ back to exactly 1, the delay constant
    let back = out.iter().position(|r| r.delay_s == delay).unwrap();
    assert!(back as f64 * TS < 10.0, "{}", back as f64 * TS);
    for r in &out[back + 1..] {
        assert_eq!(r.scale.lambda, 1.0);
        assert_eq!(r.delay_s, delay);
    }
}

#[test]
fn lambda_is_c2_within_its_limits_and_the_delay_its_integral() {
    let c = controller(2.0);
    let g = GovernorConfig::DEFAULT;
    let out = run(&c, &PAPER_SEGMENTS, input(130.0), 12.0);
    let r = g.rate_down_per_s.max(g.rate_up_per_s);
    let tau = g.smoothing_s;
    let mut lowest: f64 = 1.0;
    for w in out.windows(3) {
        let [a, b, n] = [w[0].scale, w[1].scale, w[2].scale];
        lowest = lowest.min(b.lambda);
        assert!(b.lambda >= g.lambda_min && b.lambda <= 1.0, "{b:?}");
        assert!(b.lambda_dot_per_s.abs() <= r * (1.0 + 1e-9), "{b:?}");
        assert!(
            b.lambda_ddot_per_s2.abs() <= 2.0 * r / tau * (1.0 + 1e-9),
            "{b:?}"
        );
        // the jerk of λ is bounded: λ̈ continuous
        let jerk = (n.lambda_ddot_per_s2 - b.lambda_ddot_per_s2) / TS;
        assert!(jerk.abs() <= 4.0 * r / (tau * tau) * (1.0 + 1e-6), "{jerk}");
        // λ̇ and λ̈ are the derivatives of λ and λ̇
        let d = |x: f64, y: f64| (y - x) / (2.0 * TS);
        assert!(
            (d(a.lambda, n.lambda) - b.lambda_dot_per_s).abs() < 1e-3,
            "{b:?}"
        );
        assert!(
            (d(a.lambda_dot_per_s, n.lambda_dot_per_s) - b.lambda_ddot_per_s2).abs() < 0.05,
            "{b:?}"
        );
        // the delay grows by ∫(1 − λ) dt, never backwards
        let grown = w[2].delay_s - w[1].delay_s;
        assert!(grown >= 0.0);
        assert!((grown / TS - (1.0 - 0.5 * (b.lambda + n.lambda))).abs() < 1e-4);
    }
    assert!(lowest < 0.8, "{lowest}");
}

#[test]
fn the_re_timed_derivatives_are_those_of_its_value() {
    let c = controller(2.0);
    let out = run(&c, &PAPER_SEGMENTS, input(130.0), 12.0);
    let mut checked = 0;
    for w in out.windows(2) {
        let (a, b) = (w[0].reference, w[1].reference);
        // each value grows by the trapezoid of its derivative, to the
        // trapezoid's error (T²/8 of a jump of the next derivative: λ⃛ is
        // bounded, not continuous; a chain-rule term left out of ω⃛ shows
        // as 17 rad/s⁴ here)
        let moved = |x: f64, y: f64, dx: f64, dy: f64| ((y - x) - 0.5 * TS * (dx + dy)).abs() / TS;
        let e = [
            moved(a.omega_rad_s, b.omega_rad_s, a.omega_dot, b.omega_dot),
            moved(a.omega_dot, b.omega_dot, a.omega_ddot, b.omega_ddot),
            moved(a.omega_ddot, b.omega_ddot, a.omega_dddot, b.omega_dddot),
        ];
        assert!(e[0] < 1e-4 && e[1] < 2e-3 && e[2] < 0.5, "{e:?} at {b:?}");
        if w[1].scale.lambda < 1.0 && b.omega_dot != 0.0 {
            checked += 1;
        }
    }
    assert!(checked > 2000, "{checked} re-timed samples");
}

#[test]
fn a_plan_beyond_the_pumps_flow_stops_short_of_it() {
    let c = controller(1.0);
    let fast = [Segment {
        from_s: 0.5,
        to_s: 5.5,
        omega_rad_s: 200.0,
    }];
    let i = input(80.0);
    let out = run(&c, &fast, i, 10.0);
    let p = &c.nominal;
    let flow = |w: f64| c.u_md * p.motor_displacement_m3_per_rad * w + 0.5 * i.q_u_hat_m3_s;
    let limit = (1.0 - GovernorConfig::DEFAULT.flow_margin)
        * p.pump_displacement_m3_per_rad
        * i.pump_speed_rad_s;
    // the pump can give no more than 181 rad/s at u_Md, 163 with the margin
    let reach = |q: f64| (q - 0.5 * i.q_u_hat_m3_s) / (c.u_md * p.motor_displacement_m3_per_rad);
    let (most, within) = (reach(limit / 0.9), reach(limit));
    assert!(
        most < 182.0 && within > 162.0 && within < 164.0,
        "{most} {within}"
    );
    // the reference stops at the margin, then creeps on at λ_min: by less
    // than λ_min times the plan's peak rate (35/16 · 200/5 rad/s²) over the run
    let top = out
        .iter()
        .map(|r| r.reference.omega_rad_s)
        .fold(0.0, f64::max);
    let creep = 0.005 * 87.5 * 10.0;
    assert!(top > within - 2.0 && top < within + creep, "{top} rad/s");
    assert!(flow(top) < 0.95 * limit / 0.9, "{top} rad/s");
    let stopped = out.iter().position(|r| r.scale.lambda < 0.01).unwrap();
    assert!(
        out[stopped].reference.omega_rad_s <= within,
        "{:?}",
        out[stopped]
    );
    // and the pressure the plan needs is not what limits it
    assert!(out.iter().all(|r| needed_dp_pa(&c, 80.0, r) < 3.8e7));
}

#[test]
fn inputs_that_are_not_finite_hold_the_command() {
    let c = controller(2.0);
    let plan = SpeedTrajectory::new(0.0, &PAPER_SEGMENTS).unwrap();
    let mut g = ReferenceGovernor::new(&c, GovernorConfig::DEFAULT).unwrap();
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for k in 0..12_000u32 {
        let t = f64::from(k) * TS;
        let i = match k {
            // no estimate yet, then the re-timing under way, then the safe state
            0..=99 | 3000..=3999 => GovernorInput {
                tau_u_hat_nm: bad[k as usize % 3],
                q_u_hat_m3_s: bad[(k as usize + 1) % 3],
                pump_speed_rad_s: bad[(k as usize + 2) % 3],
            },
            _ => input(130.0),
        };
        let r = g.step(&plan, t, &i);
        let s = r.scale;
        assert!(s.lambda >= 0.005 && s.lambda <= 1.0, "{t}: {s:?}");
        let values = [
            r.reference.omega_rad_s,
            r.reference.omega_dot,
            r.reference.omega_ddot,
            r.reference.omega_dddot,
            r.delay_s,
            s.lambda_dot_per_s,
            s.lambda_ddot_per_s2,
        ];
        assert!(values.iter().all(|v| v.is_finite()), "{t}: {r:?}");
        if (3001..4000).contains(&k) {
            // the lags approach the command held at 3 s
            assert!(s.lambda_ddot_per_s2.abs() < 20.0);
        }
    }
    g.reset();
    assert_eq!(g.step(&plan, 0.0, &input(130.0)).reference, plan.at(0.0));
}

#[test]
fn every_setting_has_a_range_and_is_named_when_outside_it() {
    assert_eq!(GovernorConfig::DEFAULT.validate(), Ok(()));
    for field in GovernorField::ALL {
        let (min, max) = field.range();
        for bad in [min - 1e-3, max * 2.0, f64::NAN, f64::INFINITY] {
            let mut cfg = GovernorConfig::DEFAULT;
            let slot = match field {
                GovernorField::PressureMargin => &mut cfg.pressure_margin,
                GovernorField::FlowMargin => &mut cfg.flow_margin,
                GovernorField::LambdaMin => &mut cfg.lambda_min,
                GovernorField::RateDown => &mut cfg.rate_down_per_s,
                GovernorField::RateUp => &mut cfg.rate_up_per_s,
                GovernorField::Smoothing => &mut cfg.smoothing_s,
            };
            *slot = bad;
            let e = cfg.validate().unwrap_err();
            assert_eq!(e.field, field);
            assert!(ReferenceGovernor::new(&controller(1.0), cfg).is_err());
        }
    }
    let mut cfg = GovernorConfig::DEFAULT;
    cfg.smoothing_s = 0.0;
    assert_eq!(
        cfg.validate().unwrap_err().to_string(),
        "`smoothing_s` = 0: must lie within [0.001, 10] s"
    );
}
