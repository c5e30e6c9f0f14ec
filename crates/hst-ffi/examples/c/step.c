/*
 * step.c: the hst controller from C, in a closed loop with a crude plant.
 *
 * The controller lives in a static buffer, is configured with the
 * reference-vehicle defaults and runs 50 samples (1 kHz) against the nominal
 * model integrated with Euler steps (no friction), starting from rest with
 * the pressure that holds the rolling resistance. At sample 40 the line-A
 * pressure sensor fails (NaN): the controller rejects it, latches the fault
 * and ramps its commands towards the safe state (pump neutral, motor at full
 * displacement); the commands stay valid and are still applied.
 *
 * Prints one line per sample: k u_p u_m status rejected fault, the commands
 * with %.17g (tests/it/c_example.rs replays the same loop through the Rust
 * API and compares the text). Returns 0. The plant: plant.h.
 *
 * With the argument "kalman" the controller uses the Kalman front end
 * (HST_ESTIMATOR_KALMAN, the kalman_* defaults) and the critically damped
 * torque filter (HST_TORQUE_FILTER_CRITICALLY_DAMPED) instead of the
 * paper's front end and the first-order filter.
 *
 * Build (host):
 *   cargo build -p hst-ffi
 *   cc -std=c99 -I crates/hst-ffi/include crates/hst-ffi/examples/c/step.c \
 *      target/debug/libhst_ffi.a -lm -lpthread -ldl -o step
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "hst.h"
#include "plant.h"

#define SAMPLES 50
#define FAULT_AT 40

/* the controller's memory: no heap */
static uint64_t controller_mem[HST_CONTROLLER_SIZE / 8];

int main(int argc, char **argv) {
    hst_config cfg;
    hst_config_default(&cfg);
    if (argc > 1 && strcmp(argv[1], "kalman") == 0) {
        cfg.estimator = HST_ESTIMATOR_KALMAN;
        cfg.reference_torque_filter = HST_TORQUE_FILTER_CRITICALLY_DAMPED;
    }

    if (hst_controller_size() > sizeof controller_mem) {
        fprintf(stderr, "header and library disagree on the controller size\n");
        return 1;
    }
    hst_controller *ctrl = (hst_controller *)controller_mem;
    int32_t rc = hst_controller_init(ctrl, sizeof controller_mem, &cfg);
    if (rc != HST_OK) {
        char field[64];
        hst_config_check(&cfg, field, sizeof field);
        fprintf(stderr, "hst_controller_init: %s (%s)\n", hst_error_name(rc), field);
        return 1;
    }

    /* the plant: nominal model, Euler steps of one sample */
    const double ts = cfg.sample_time_s;
    plant p = plant_at_rest(&cfg);

    for (int k = 0; k < SAMPLES; ++k) {
        /* measure (a deterministic ±500 Pa ripple on both lines) */
        double ripple = (double)((k * 37) % 11 - 5) * 100.0;
        hst_measurements m = plant_measure(&p, ripple);
        if (k == FAULT_AT) {
            m.p_a_pa = NAN; /* the line-A sensor fails */
        }

        /* the reference: omega = a t^3 and its derivatives */
        double t = k * ts;
        const double a = 2000.0;
        hst_reference r;
        r.omega_rad_s = a * t * t * t;
        r.omega_dot_rad_s2 = 3.0 * a * t * t;
        r.omega_ddot_rad_s3 = 6.0 * a * t;
        r.omega_dddot_rad_s4 = 6.0 * a;

        hst_output out;
        rc = hst_controller_step(ctrl, &m, &r, &out);
        if (rc != HST_OK) {
            fprintf(stderr, "hst_controller_step: %s\n", hst_error_name(rc));
            return 1;
        }
        printf("%d %.17g %.17g %u %u %u\n", k, out.u_p, out.u_m, (unsigned)out.status,
               (unsigned)out.rejected, (unsigned)out.fault);

        /* apply the commands and hold them over the sample */
        plant_step(&p, out.u_p, out.u_m);
    }
    return 0;
}
