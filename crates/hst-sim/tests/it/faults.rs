//! Sensor faults: each is caught, and the vehicle comes to a controlled stop
//! without a pressure spike beyond the relief setting.

use hst_core::supervisor::sensor;
use hst_sim::trace::TraceRow;
use hst_testkit::common::rows;

fn with_fault(name: &str, fault: &str) -> Vec<TraceRow> {
    rows(name, &["duration_s=12.0", &format!("fault=[{{{fault}}}]")])
}

/// Checks a faulted run; returns the time the fault was latched and its mask.
fn controlled_stop(rows: &[TraceRow], what: &str) -> (f64, u8) {
    let first = rows
        .iter()
        .find(|r| r.fault != 0.0)
        .unwrap_or_else(|| panic!("{what}: never detected"));
    let max_dp = rows.iter().map(|r| r.dp_bar.abs()).fold(0.0, f64::max);
    assert!(max_dp < 450.0, "{what}: |Δp| reached {max_dp} bar");
    let end = rows.last().unwrap();
    assert!(
        end.omega_rad_s.abs() < 2.0,
        "{what}: still at {} rad/s",
        end.omega_rad_s
    );
    assert_eq!(end.u_p, 0.0, "{what}: pump not at neutral");
    // once latched, the fault stays and the pump command only falls
    let after: Vec<&TraceRow> = rows.iter().filter(|r| r.t_s >= first.t_s).collect();
    assert!(after.iter().all(|r| r.fault != 0.0));
    assert!(after
        .windows(2)
        .all(|w| w[1].u_p.abs() <= w[0].u_p.abs() + 1e-12));
    (first.t_s, first.fault as u8)
}

#[test]
fn every_fault_kind_ends_in_a_controlled_stop() {
    let cases = [
        ("sensor-stuck", "pressure-a", "", sensor::PRESSURE_A),
        ("sensor-stuck", "encoder", "", sensor::ENCODER),
        ("sensor-dropout", "pressure-b", "", sensor::PRESSURE_B),
        ("sensor-dropout", "encoder", "", sensor::ENCODER),
        ("sensor-dropout", "pump-speed", "", sensor::PUMP_SPEED),
        (
            "sensor-offset",
            "pressure-a",
            ",offset=30.0",
            sensor::PRESSURE_A,
        ),
        (
            "sensor-offset",
            "pressure-b",
            ",offset=30.0",
            sensor::PRESSURE_B,
        ),
    ];
    for name in ["paper", "paper-two-line"] {
        for (kind, which, extra, expect) in cases {
            for at in [2.0, 5.0, 7.0] {
                let fault = format!("kind=\"{kind}\",sensor=\"{which}\",at_s={at}{extra}");
                let what = format!("{name}: {fault}");
                let rows = with_fault(name, &fault);
                let (t, mask) = controlled_stop(&rows, &what);
                assert!(t >= at && t <= at + 0.06, "{what}: detected at {t}");
                // a wrong but plausible signal may first show in the model check
                assert!(mask & (expect | sensor::MODEL) != 0, "{what}: mask {mask}");
            }
        }
    }
}

#[test]
fn a_stuck_low_line_sensor_is_caught_when_its_line_goes_high() {
    // stuck at the charge pressure while line B is the low line: harmless and
    // invisible until braking makes B the high line (from 7.4 s)
    for name in ["paper", "paper-two-line"] {
        let rows = with_fault(name, "kind=\"sensor-stuck\",sensor=\"pressure-b\",at_s=2.0");
        let (t, _) = controlled_stop(&rows, name);
        assert!((7.3..7.6).contains(&t), "{name}: detected at {t}");
    }
}

#[test]
fn no_fault_is_raised_on_healthy_runs() {
    for name in ["paper", "paper-leak", "nominal", "paper-two-line"] {
        for kind in [
            "smc-observer",
            "smc",
            "inverse-dynamics",
            "super-twisting",
            "pi-scheduled",
        ] {
            let rows = rows(name, &[&format!("controller.kind={kind}")]);
            assert!(
                rows.iter().all(|r| r.fault == 0.0),
                "{name}, {kind}: false alarm"
            );
        }
    }
}
