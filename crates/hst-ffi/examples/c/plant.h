/*
 * plant.h: the crude plant of the examples (step.c, drive.c, bench.c): the
 * nominal model of an hst_config integrated with Euler steps of one sample
 * (no friction), starting from rest with the pressure that holds the rolling
 * resistance, the engine at 2000 rpm. tests/it/c_example.rs replays it
 * through the Rust API (its Plant), operation for operation.
 */
#ifndef HST_EXAMPLE_PLANT_H
#define HST_EXAMPLE_PLANT_H

#include <math.h>
#include <stdint.h>

#include "hst.h"

#define TAU_RAD 6.283185307179586

typedef struct {
    const hst_config *cfg; /* the nominal model and the sample time */
    double pump_speed;     /* rad/s */
    double alpha_p, alpha_m, omega, theta, dp;
} plant;

/* at rest, the engine at 2000 rpm */
static plant plant_at_rest(const hst_config *cfg) {
    plant p;
    p.cfg = cfg;
    p.pump_speed = 2000.0 * TAU_RAD / 60.0;
    p.alpha_p = 0.0;
    p.alpha_m = 0.8;
    p.omega = 0.0;
    p.theta = 0.0;
    p.dp = cfg->load_torque_nm / (cfg->motor_displacement_m3_per_rad * p.alpha_m);
    return p;
}

/* what the ECU measures, `ripple` Pa added to line A and taken from line B */
static hst_measurements plant_measure(const plant *p, double ripple) {
    const hst_config *cfg = p->cfg;
    hst_measurements m;
    m.p_a_pa = cfg->charge_pressure_pa + (p->dp > 0.0 ? p->dp : 0.0) + ripple;
    m.p_b_pa = cfg->charge_pressure_pa + (p->dp < 0.0 ? -p->dp : 0.0) - ripple;
    m.encoder_count =
        (int32_t)(int64_t)floor(p->theta / TAU_RAD * (double)cfg->encoder_counts_per_rev);
    m.alpha_p = p->alpha_p;
    m.alpha_m = p->alpha_m;
    m.pump_speed_rad_s = p->pump_speed;
    return m;
}

/* apply the commands u_p, u_m and hold them over the sample */
static void plant_step(plant *p, double u_p, double u_m) {
    const hst_config *cfg = p->cfg;
    const double ts = cfg->sample_time_s;
    double dp_dot = (2.0 * (cfg->pump_displacement_m3_per_rad * p->alpha_p * p->pump_speed -
                            cfg->motor_displacement_m3_per_rad * p->alpha_m * p->omega) -
                     2.0 * cfg->internal_leakage_m3_per_s_pa * p->dp) /
                    cfg->capacitance_m3_per_pa;
    double omega_dot = (cfg->motor_displacement_m3_per_rad * p->dp * p->alpha_m -
                        cfg->damping_nm_s_per_rad * p->omega - cfg->load_torque_nm) /
                       cfg->inertia_kg_m2;
    p->alpha_p += ts / cfg->pump_time_constant_s * (u_p - p->alpha_p);
    p->alpha_m += ts / cfg->motor_time_constant_s * (u_m - p->alpha_m);
    p->theta += ts * p->omega;
    p->omega += ts * omega_dot;
    p->dp += ts * dp_dot;
}

#endif /* HST_EXAMPLE_PLANT_H */
