/*
 * drive.c: the driving functions and the controller from C, in a closed
 * loop with a crude plant: the operator's pedals and lever in, the valve
 * commands out, as an ECU runs them.
 *
 * Both live in static buffers and are configured with the defaults (the
 * reference vehicle; the driving functions as a scenario's [operator]).
 * Every sample (1 kHz, 6 s) the driving functions turn the operator into
 * the speed reference and the pressure cap (hst_driving_step, fed with the
 * measured pump speed and angle and the previous controller step's
 * estimates), and the controller tracks that reference within that cap
 * (hst_controller_step_capped). The plant (plant.h) is the nominal model
 * integrated with Euler steps (no friction), the engine at 2000 rpm. The
 * operator floors the pedal from 0.2 s (the reference ramps up at the
 * comfort acceleration), inches at half travel from 1.5 s to 2 s (the
 * pressure cap drops from 400 to 225 bar), shuttles to reverse at 2.5 s (the
 * reference brakes through zero and reverses) and puts the lever to neutral
 * at 4.5 s (back to rest).
 *
 * Prints every 20th sample: k omega_ref_rad_s dp_cap_pa driving_status u_p
 * u_m status fault, the numbers with %.17g (tests/it/c_example.rs replays
 * the same loop through the Rust API and compares the text). Returns 0.
 *
 * Build (host):
 *   cargo build -p hst-ffi
 *   cc -std=c99 -I crates/hst-ffi/include crates/hst-ffi/examples/c/drive.c \
 *      target/debug/libhst_ffi.a -lm -lpthread -ldl -o drive
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>

#include "hst.h"
#include "plant.h"

#define SAMPLES 6000
#define PRINT_EVERY 20

/* no heap: the controller's and the driving functions' memory */
static uint64_t controller_mem[HST_CONTROLLER_SIZE / 8];
static uint64_t driving_mem[HST_DRIVING_SIZE / 8];

/* the operator at time t, s */
static hst_operator operator_at(double t) {
    hst_operator op;
    op.pedal = t < 0.2 ? 0.0 : (t < 0.5 ? (t - 0.2) / 0.3 : 1.0);
    op.inching = (t >= 1.5 && t < 2.0) ? 0.5 : 0.0;
    op.direction = t < 2.5 ? HST_DIRECTION_FORWARD
                           : (t < 4.5 ? HST_DIRECTION_REVERSE : HST_DIRECTION_NEUTRAL);
    return op;
}

int main(void) {
    hst_config cfg;
    hst_config_default(&cfg);
    hst_driving_config dcfg;
    hst_driving_config_default(&dcfg);

    if (hst_controller_size() > sizeof controller_mem ||
        hst_driving_size() > sizeof driving_mem) {
        fprintf(stderr, "header and library disagree on a size\n");
        return 1;
    }
    char field[64];
    hst_controller *ctrl = (hst_controller *)controller_mem;
    int32_t rc = hst_controller_init(ctrl, sizeof controller_mem, &cfg);
    if (rc != HST_OK) {
        hst_config_check(&cfg, field, sizeof field);
        fprintf(stderr, "hst_controller_init: %s (%s)\n", hst_error_name(rc), field);
        return 1;
    }
    hst_driving *drv = (hst_driving *)driving_mem;
    rc = hst_driving_init(drv, sizeof driving_mem, &cfg, &dcfg, 0.0);
    if (rc != HST_OK) {
        hst_driving_config_check(&dcfg, field, sizeof field);
        fprintf(stderr, "hst_driving_init: %s (%s)\n", hst_error_name(rc), field);
        return 1;
    }

    /* the plant: nominal model, Euler steps of one sample (plant.h) */
    const double ts = cfg.sample_time_s;
    plant p = plant_at_rest(&cfg);

    /* no estimate before the first controller step */
    hst_output out;
    out.omega_hat_rad_s = NAN;
    out.tau_u_hat_nm = NAN;

    for (int k = 0; k < SAMPLES; ++k) {
        /* measure */
        hst_measurements m = plant_measure(&p, 0.0);

        /* the driving functions, then the controller within their cap */
        hst_operator op = operator_at(k * ts);
        hst_drive_state s;
        s.pump_speed_rad_s = m.pump_speed_rad_s;
        s.alpha_p = m.alpha_p;
        s.omega_rad_s = out.omega_hat_rad_s;
        s.tau_u_hat_nm = out.tau_u_hat_nm;
        hst_driving_output dr;
        rc = hst_driving_step(drv, &op, &s, &dr);
        if (rc != HST_OK) {
            fprintf(stderr, "hst_driving_step: %s\n", hst_error_name(rc));
            return 1;
        }
        rc = hst_controller_step_capped(ctrl, &m, &dr.reference, dr.dp_cap_pa, &out);
        if (rc != HST_OK) {
            fprintf(stderr, "hst_controller_step_capped: %s\n", hst_error_name(rc));
            return 1;
        }
        if (k % PRINT_EVERY == 0) {
            printf("%d %.17g %.17g %u %.17g %.17g %u %u\n", k, dr.reference.omega_rad_s,
                   dr.dp_cap_pa, (unsigned)dr.status, out.u_p, out.u_m, (unsigned)out.status,
                   (unsigned)out.fault);
        }

        /* apply the commands and hold them over the sample */
        plant_step(&p, out.u_p, out.u_m);
    }
    return 0;
}
