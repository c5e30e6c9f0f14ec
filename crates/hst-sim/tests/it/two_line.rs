//! The two-line plant: agreement with the control-oriented model where it
//! should agree, the relief valve in a stall, mass balance, the engine.

use hst_core::actuator::ActuatorPath;
use hst_core::integrate::{OdeSystem, Rk4};
use hst_core::two_line::{TwoLineParams, TwoLineState};
use hst_scenario::vehicle::VehicleParams;
use hst_testkit::common::{rows, run_metrics};

/// Both models side by side under the same held inputs: x = [Δp, ω, θ] of
/// the control-oriented model and [p_A, p_B, ω, θ] of the two-line one.
struct Pair<'a> {
    co: &'a hst_core::params::DriveParams,
    tl: &'a TwoLineParams,
    pump: ActuatorPath,
    motor: ActuatorPath,
    t0: f64,
}

impl OdeSystem<7> for Pair<'_> {
    fn rate(&self, t: f64, x: &[f64; 7]) -> [f64; 7] {
        let (ap, am) = (self.pump.at(t - self.t0), self.motor.at(t - self.t0));
        let none = hst_core::model::ExtraDisturbance::default();
        let c = hst_core::model::hydro_mech_rate(
            self.co,
            &none,
            ap,
            am,
            209.44,
            &hst_core::model::HydroMechState {
                dp_pa: x[0],
                omega_m_rad_s: x[1],
                theta_m_rad: x[2],
            },
        );
        let s = TwoLineState {
            p_a_pa: x[3],
            p_b_pa: x[4],
            omega_m_rad_s: x[5],
            theta_m_rad: x[6],
        };
        let q = self.tl.flows(&s, ap, am, 209.44, 0.0);
        let (pa, pb) = self.tl.pressure_rates(&s, &q);
        [
            c.dp_pa,
            c.omega_m_rad_s,
            c.theta_m_rad,
            pa,
            pb,
            self.tl.omega_rate(&s, am, 0.0),
            x[5],
        ]
    }
}

/// Max |ΔΔp| (bar), max |Δω| (rad/s), max ω, min line pressure (bar) over a
/// mild manoeuvre: the lines start at 150 bar, so no check valve opens.
fn mild_manoeuvre(tl: &TwoLineParams) -> (f64, f64, f64, f64) {
    let mut tl = *tl;
    // without external leakage and flushing valve the mean line pressure
    // stays where it starts
    tl.flushing_conductance_m3_per_s_pa = 0.0;
    tl.base.external_leakage_a_m3_per_s_pa = 0.0;
    tl.base.external_leakage_b_m3_per_s_pa = 0.0;
    let tl = &tl;
    let co = tl.base;
    let rk4 = Rk4 { substeps: 4 };
    let load = hst_core::model::disturbance_torque(&co, 0.0);
    let dp0 = load / (co.motor_displacement_m3_per_rad * 0.8);
    let mut x = [
        dp0,
        0.0,
        0.0,
        1.5e7 + dp0 / 2.0,
        1.5e7 - dp0 / 2.0,
        0.0,
        0.0,
    ];
    let (mut ap, mut am) = (0.0, 0.8);
    let (mut dp_err, mut w_err, mut w_max, mut p_min) = (0.0f64, 0.0f64, 0.0f64, f64::INFINITY);
    for k in 0..3000 {
        let t = k as f64 * 1e-3;
        let u_p = (t / 1.5).min(1.0) * 0.25;
        let u_m = if t < 2.0 { 0.8 } else { 0.7 };
        let sys = Pair {
            co: &co,
            tl,
            pump: ActuatorPath::new(ap, u_p, 0.1, co.pump_limits()),
            motor: ActuatorPath::new(am, u_m, 0.1, co.motor_limits()),
            t0: t,
        };
        x = rk4.advance(&sys, t, &x, 1e-3);
        ap = sys.pump.at(1e-3);
        am = sys.motor.at(1e-3);
        dp_err = dp_err.max((x[0] - (x[3] - x[4])).abs() * 1e-5);
        w_err = w_err.max((x[1] - x[5]).abs());
        w_max = w_max.max(x[1]);
        p_min = p_min.min(x[3].min(x[4]) * 1e-5);
    }
    (dp_err, w_err, w_max, p_min)
}

#[test]
fn two_line_agrees_with_the_control_oriented_model_under_mild_inputs() {
    let v = VehicleParams::default();
    // tiny angle ranges make tan and sin linear: then eq. 11 is the exact
    // reduction of eq. 5-6 while both lines float (no valve open)
    let linear = VehicleParams {
        pump_max_angle_deg: 0.01,
        motor_max_angle_deg: 0.01,
        ..v.clone()
    };
    let (dp_err, w_err, w_max, p_min) = mild_manoeuvre(&linear.to_two_line_params());
    assert!(w_max > 40.0, "the test must move the vehicle ({w_max})");
    assert!(p_min > 25.0, "no check valve may open ({p_min} bar)");
    assert!(
        dp_err < 1e-3 && w_err < 1e-4,
        "Δp {dp_err} bar, ω {w_err} rad/s"
    );
    // with the real 18°/20° laws the displacement differs by a few per cent at part stroke
    let (dp_err, w_err, w_max, _) = mild_manoeuvre(&v.to_two_line_params());
    assert!(
        w_err < 0.05 * w_max,
        "ω differs by {w_err} rad/s of {w_max}"
    );
    // … which the lightly damped 5 rad/s mode turns into a Δp difference of
    // a few per cent of the ~150 bar swing
    assert!(dp_err < 15.0, "Δp differs by {dp_err} bar");
}

#[test]
fn a_stalled_motor_drives_the_pressure_to_the_relief_setting() {
    let r = rows("relief", &[]);
    let v = VehicleParams {
        model: hst_scenario::vehicle::PlantModel::TwoLine,
        ..VehicleParams::default()
    };
    let p = v.to_two_line_params();
    let last = r.last().unwrap();
    assert_eq!(last.omega_rad_s, 0.0, "the shaft is blocked");
    // Δp settles within the override band above the setting …
    assert!(
        last.dp_bar > 450.0 && last.dp_bar < 470.0,
        "{}",
        last.dp_bar
    );
    let prev = &r[r.len() - 100];
    assert!((last.dp_bar - prev.dp_bar).abs() < 0.01, "settled");
    // … and the pump's flow leaves through the relief valve (less the leakage)
    let x = TwoLineState {
        p_a_pa: last.p_a_bar * 1e5,
        p_b_pa: last.p_b_bar * 1e5,
        ..Default::default()
    };
    let q = p.flows(&x, last.alpha_p, last.alpha_m, last.omega_p_rad_s, 0.0);
    let leak = q.internal + q.external_a + q.flushing_a;
    assert!(
        (q.relief - (q.pump - leak)).abs() < 1e-3 * q.pump,
        "relief {} vs pump {} − leakage {}",
        q.relief,
        q.pump,
        leak
    );
    assert!(q.relief > 0.9 * q.pump);
}

/// The two-line plant augmented with the volumes that entered each line.
struct Augmented<'a> {
    p: &'a TwoLineParams,
    pump: ActuatorPath,
    motor: ActuatorPath,
    t0: f64,
    pump_speed: f64,
    locked: bool,
}

impl OdeSystem<8> for Augmented<'_> {
    fn rate(&self, t: f64, x: &[f64; 8]) -> [f64; 8] {
        let s = TwoLineState {
            p_a_pa: x[0],
            p_b_pa: x[1],
            omega_m_rad_s: x[2],
            theta_m_rad: x[3],
        };
        let (ap, am) = (self.pump.at(t - self.t0), self.motor.at(t - self.t0));
        let q = self.p.flows(&s, ap, am, self.pump_speed, 0.0);
        let (pa, pb) = self.p.pressure_rates(&s, &q);
        let omega_dot = if self.locked {
            0.0
        } else {
            self.p.omega_rate(&s, am, 0.0)
        };
        [
            pa,
            pb,
            omega_dot,
            x[2],
            q.into_a(),
            q.into_b(),
            q.relief.abs(),
            q.charge_a + q.charge_b,
        ]
    }
}

/// ∫ C(p) dp from p0 to p1 (Simpson), m³.
fn stored_volume(c: impl Fn(f64) -> f64, p0: f64, p1: f64) -> f64 {
    let n = 2000;
    let h = (p1 - p0) / n as f64;
    let mut sum = c(p0) + c(p1);
    for i in 1..n {
        sum += c(p0 + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

#[test]
fn oil_volume_into_each_line_matches_its_pressure_change() {
    for air in [0.0, 0.005] {
        let v = VehicleParams {
            entrained_air_fraction: air,
            ..VehicleParams::default()
        };
        let p = v.to_two_line_params();
        let rk4 = Rk4 { substeps: 8 };
        // stroke the pump against a blocked motor until the relief valve
        // opens, then reverse it: line A drops to the charge pressure, B rises
        // to the relief setting, and the charge circuit feeds line A
        let mut x = [2.0e6, 2.0e6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let (mut ap, mut am) = (0.0, 1.0);
        let h = 1e-3;
        for k in 0..6000 {
            let t = k as f64 * h;
            let u_p = if t < 3.0 { 0.2 } else { -0.2 };
            let sys = Augmented {
                p: &p,
                pump: ActuatorPath::new(ap, u_p, 0.05, p.base.pump_limits()),
                motor: ActuatorPath::new(am, 1.0, 0.05, p.base.motor_limits()),
                t0: t,
                pump_speed: 209.44,
                locked: true,
            };
            x = rk4.advance(&sys, t, &x, h);
            ap = sys.pump.at(h);
            am = sys.motor.at(h);
            assert!(
                x[0] > p.vapour_pa && x[1] > p.vapour_pa,
                "the check needs no cavitation"
            );
        }
        assert!(
            x[6] > 1e-4,
            "the relief valve must have opened ({} m³)",
            x[6]
        );
        assert!(
            x[7] > 1e-5,
            "the charge circuit must have fed a line ({} m³)",
            x[7]
        );
        let stored_a = stored_volume(|pa| p.capacitance_a(pa), 2.0e6, x[0]);
        let stored_b = stored_volume(|pb| p.capacitance_b(pb), 2.0e6, x[1]);
        assert!(
            (stored_a - x[4]).abs() < 1e-6 * x[6],
            "A: stored {stored_a} vs entered {}",
            x[4]
        );
        assert!(
            (stored_b - x[5]).abs() < 1e-6 * x[6],
            "B: stored {stored_b} vs entered {}",
            x[5]
        );
    }
}

#[test]
fn governed_engine_speed_drops_under_load_and_the_loop_keeps_its_bounds() {
    let (r, m) = run_metrics("paper-two-line", &[]);
    let w: Vec<f64> = r.iter().map(|r| r.omega_p_rad_s).collect();
    let (lo, hi) = (
        w.iter().cloned().fold(f64::INFINITY, f64::min),
        w.iter().cloned().fold(0.0, f64::max),
    );
    assert!(
        hi - lo > 5.0,
        "the engine speed must move ({lo} … {hi} rad/s)"
    );
    // the most pressure is asked for near 3.2 s: the engine is slowest there
    let slowest = r
        .iter()
        .min_by(|a, b| a.omega_p_rad_s.total_cmp(&b.omega_p_rad_s))
        .unwrap();
    assert!((2.0..4.5).contains(&slowest.t_s), "{}", slowest.t_s);
    assert!(
        m.omega_err_max_rad_s < 0.5 && m.dp_err_max_bar < 2.0,
        "{m:?}"
    );
}
