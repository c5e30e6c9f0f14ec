/*
 * bench.c: host time of one hst_controller_step.
 *
 * Records 10 s at 1 kHz of a closed loop with the crude plant of step.c
 * (plant.h: nominal model, Euler steps) following the paper's first move
 * (0 -> 120 rad/s between 0.5 s and 5.5 s, 7th-order rest-to-rest), then
 * replays the recorded measurements and references through a reset
 * controller PASSES times (argument 1, default 20) and prints the mean
 * time per step. The measurements are plausible, so every step runs the
 * full law (no fault: the line says "faults 0"). A second line gives the
 * bytes of controller state (hst_controller_size) and those provided.
 * With "kalman" as argument 2 the controller uses the Kalman front end and
 * the critically damped torque filter (as step.c does).
 *
 * Build (host, optimised library):
 *   cargo build -p hst-ffi --release
 *   cc -std=c99 -O2 -I crates/hst-ffi/include crates/hst-ffi/examples/c/bench.c \
 *      target/release/libhst_ffi.a -lm -lpthread -ldl -o bench && ./bench
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hst.h"
#include "plant.h"

#define SAMPLES 10000

static uint64_t controller_mem[HST_CONTROLLER_SIZE / 8];
static hst_measurements measurements[SAMPLES];
static hst_reference references[SAMPLES];

/* omega_Md from 0 to 120 rad/s between 0.5 s and 5.5 s, with 3 derivatives */
static hst_reference reference_at(double t) {
    const double t0 = 0.5, t1 = 5.5, d_omega = 120.0;
    const double T = t1 - t0;
    hst_reference r = {0.0, 0.0, 0.0, 0.0};
    if (t <= t0) {
        return r;
    }
    if (t >= t1) {
        r.omega_rad_s = d_omega;
        return r;
    }
    double s = (t - t0) / T, s2 = s * s, s3 = s2 * s, s4 = s3 * s;
    r.omega_rad_s = d_omega * s4 * (35.0 - 84.0 * s + 70.0 * s2 - 20.0 * s3);
    r.omega_dot_rad_s2 = d_omega / T * s3 * (140.0 - 420.0 * s + 420.0 * s2 - 140.0 * s3);
    r.omega_ddot_rad_s3 =
        d_omega / (T * T) * s2 * (420.0 - 1680.0 * s + 2100.0 * s2 - 840.0 * s3);
    r.omega_dddot_rad_s4 =
        d_omega / (T * T * T) * s * (840.0 - 5040.0 * s + 8400.0 * s2 - 4200.0 * s3);
    return r;
}

static double seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv) {
    int passes = argc > 1 ? atoi(argv[1]) : 20;
    if (passes < 1) {
        passes = 1;
    }
    hst_config cfg;
    hst_config_default(&cfg);
    const int kalman = argc > 2 && strcmp(argv[2], "kalman") == 0;
    if (kalman) {
        cfg.estimator = HST_ESTIMATOR_KALMAN;
        cfg.reference_torque_filter = HST_TORQUE_FILTER_CRITICALLY_DAMPED;
    }
    hst_controller *ctrl = (hst_controller *)controller_mem;
    int32_t rc = hst_controller_init(ctrl, sizeof controller_mem, &cfg);
    if (rc != HST_OK) {
        fprintf(stderr, "hst_controller_init: %s\n", hst_error_name(rc));
        return 1;
    }

    /* record a closed loop */
    const double ts = cfg.sample_time_s;
    plant p = plant_at_rest(&cfg);
    long faults = 0;
    hst_output out;
    for (int k = 0; k < SAMPLES; ++k) {
        double ripple = (double)((k * 37) % 11 - 5) * 100.0;
        measurements[k] = plant_measure(&p, ripple);
        references[k] = reference_at(k * ts);
        if (hst_controller_step(ctrl, &measurements[k], &references[k], &out) != HST_OK) {
            return 1;
        }
        faults += out.fault != 0;
        plant_step(&p, out.u_p, out.u_m);
    }

    /* replay */
    double sink = 0.0;
    double start = seconds();
    for (int pass = 0; pass < passes; ++pass) {
        hst_controller_reset(ctrl);
        for (int k = 0; k < SAMPLES; ++k) {
            hst_controller_step(ctrl, &measurements[k], &references[k], &out);
            sink += out.u_p;
        }
    }
    double elapsed = seconds() - start;
    printf("%s: %d samples x %d passes: %.1f ns per hst_controller_step, faults %ld, "
           "omega at 10 s %.2f rad/s (checksum %.6g)\n",
           kalman ? "kalman" : "paper", SAMPLES, passes,
           elapsed / ((double)SAMPLES * passes) * 1e9, faults, p.omega, sink);
    printf("controller state: %zu bytes (hst_controller_size), %d provided (HST_CONTROLLER_SIZE)\n",
           hst_controller_size(), HST_CONTROLLER_SIZE);
    return 0;
}
