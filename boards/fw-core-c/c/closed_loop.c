/* A drive firmware written in C using fw-core through its C ABI: a single elastic joint
 * (spong1's model, numbers generated from the Rust side into spong1.h) tracked with FF7 + PD
 * at 10 kHz against a Spong plant integrated here in C. Prints key = value lines. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "fw_core.h"
#include "spong1.h"

static void fill(struct fwc_config *c) {
    memset(c, 0, sizeof *c);
    const double g[3] = SPONG1_GRAVITY, xyz[3] = SPONG1_ORIGIN_XYZ, rpy[3] = SPONG1_ORIGIN_RPY,
                 axis[3] = SPONG1_AXIS, com[3] = SPONG1_LINK_COM;
    c->joints = 1;
    c->feedforward = FWC_FF7;
    memcpy(c->gravity_m_per_s2, g, sizeof g);
    c->gear_ratio[0] = SPONG1_GEAR_RATIO;
    c->spring[0].kind = FWC_SPRING_LINEAR;
    c->spring[0].p[0] = SPONG1_STIFFNESS_LINK;
    memcpy(c->joint[0].origin_xyz_m, xyz, sizeof xyz);
    memcpy(c->joint[0].origin_rpy_rad, rpy, sizeof rpy);
    memcpy(c->joint[0].axis, axis, sizeof axis);
    c->joint[0].link_mass_kg = SPONG1_LINK_MASS;
    memcpy(c->joint[0].link_com_m, com, sizeof com);
    c->joint[0].rotor_mass_kg = SPONG1_ROTOR_MASS;
    c->position_gain_nm_per_rad[0] = 0.4;
    c->velocity[0].kind = FWC_VELOCITY_STATIC;
    c->velocity[0].gain_nm_s_per_rad = 0.006;
    c->sample_period_s = 1e-4;
    c->torque_limit_nm[0] = 0.5;
    c->link_angle_limit_rad[0] = 3.5;
    c->link_velocity_limit_rad_per_s[0] = 20.0;
    c->motor_angle_limit_rad[0] = 400.0;
    c->motor_velocity_limit_rad_per_s[0] = 2000.0;
}

/* Supervision through the ABI (docs/faults.md): a link monitor refused for FF7, the reference
 * watchdog (the host stops sending after tick 100, the C side counts the age), clear_fault
 * refused while stale, a motor-encoder jump, and the slew limit from rest. */
static void supervision(void) {
    static struct fwc_controller sup;
    struct fwc_config cfg;
    struct fwc_error err;
    fill(&cfg);
    cfg.max_link_step_rad[0] = 0.01;
    int code = (int)fwc_init(&sup, &cfg, &err);
    printf("link_monitor_ff7_code = %d\nlink_monitor_ff7_field = %d\n", code, (int)err.field);
    fill(&cfg);
    cfg.watchdog = FWC_WATCHDOG_REFERENCE;
    cfg.max_reference_age_ticks = 5;
    cfg.max_motor_step_rad[0] = 0.5;
    cfg.torque_rate_limit_nm_per_s[0] = 100.0; /* 0.01 N·m per 1e-4 s tick */
    if (fwc_init(&sup, &cfg, &err) != FWC_OK) {
        printf("supervised init failed: %d field %d\n", (int)err.code, (int)err.field);
        return;
    }
    struct fwc_measurement m = {0};
    struct fwc_reference r = {0};
    struct fwc_output o;
    struct fwc_age age = {0, 0};
    m.motor_angle_rad[0] = 1.0f; /* far from θ_md: a large demand */
    fwc_step_with_age(&sup, &m, &r, &age, &o);
    printf("first_rate_limited = %d\nfirst_limited_torque_nm = %.9g\n", (int)o.rate_limited, o.torque_nm[0]);
    int stale_tick = -1;
    for (int tick = 1; tick < 200 && stale_tick < 0; ++tick) {
        age.reference_ticks = tick < 100 ? 0 : (uint32_t)(tick - 99); /* last frame at tick 99 */
        fwc_step_with_age(&sup, &m, &r, &age, &o);
        if (o.fault_code) stale_tick = tick;
    }
    printf("stale_tick = %d\nstale_code = %d\nstale_torque_nm = %.9g\n", stale_tick, (int)o.fault_code, o.torque_nm[0]);
    printf("clear_while_stale = %d\n", (int)fwc_clear_fault(&sup, &m, &r, &age));
    age.reference_ticks = 0;
    printf("clear_when_fresh = %d\n", (int)fwc_clear_fault(&sup, &m, &r, &age));
    m.motor_velocity_rad_per_s[0] = 10.0f;
    m.motor_angle_rad[0] += 0.6f;
    fwc_step_with_age(&sup, &m, &r, &age, &o);
    printf("jump_code = %d\njump_joint = %d\njump_torque_nm = %.9g\n", (int)o.fault_code, (int)o.fault_joint,
           o.torque_nm[0]);
}

int main(void) {
    static struct fwc_controller ctl; /* storage owned by the C side */
    struct fwc_config cfg;
    struct fwc_error err;

    fill(&cfg);
    cfg.gear_ratio[0] = -1.0;
    int code = (int)fwc_init(&ctl, &cfg, &err);
    printf("bad_gear_ratio_code = %d\nbad_gear_ratio_field = %d\n", code, (int)err.field);
    fill(&cfg);
    cfg.joints = 9;
    printf("bad_joints_code = %d\n", (int)fwc_init(&ctl, &cfg, &err));
    fill(&cfg);
    cfg.torque_limit_nm[0] = 1e39; /* beyond f32 */
    code = (int)fwc_init(&ctl, &cfg, &err);
    printf("huge_torque_limit_code = %d\nhuge_torque_limit_field = %d\n", code, (int)err.field);
    fill(&cfg);
    if (fwc_init(&ctl, &cfg, &err) != FWC_OK) {
        printf("init failed: %d\n", (int)err.code);
        return 1;
    }

    /* Spong plant: I θ̈_l + b_l θ̇_l + g(θ_l) + N k (N θ_l − θ_m) = 0, J θ̈_m − k (…) = u. */
    const double n = SPONG1_GEAR_RATIO, k = SPONG1_STIFFNESS_LINK / (n * n);
    const double inertia = 0.002 + SPONG1_LINK_MASS * 0.3 * 0.3 + 0.018, j_rotor = 3.5e-5;
    const double mgl = SPONG1_LINK_MASS * 9.81 * 0.3, b_l = 0.05, b_m = 1e-5;
    double ql = 0.0, vl = 0.0, qm = mgl / (n * k), vm = 0.0; /* at rest, spring holding gravity */
    double max_err = 0.0, err_now = 0.0, first_torque = NAN;
    const double h = 1e-5;
    for (int tick = 0; tick < 20000; ++tick) {
        double t = tick * 1e-4;
        /* Reference: smooth move to 0.8 rad in 1 s (septic), then hold. */
        double s = t < 1.0 ? t : 1.0, s4 = s * s * s * s;
        double pos = 0.8 * s4 * (35.0 + s * (-84.0 + s * (70.0 - 20.0 * s)));
        double vel = t < 1.0 ? 0.8 * s * s * s * (140.0 + s * (-420.0 + s * (420.0 - 140.0 * s))) : 0.0;
        struct fwc_measurement m = {0};
        struct fwc_reference r = {0};
        struct fwc_output o;
        m.link_angle_rad[0] = (float)ql;
        m.link_velocity_rad_per_s[0] = (float)vl;
        m.motor_angle_rad[0] = (float)qm;
        m.motor_velocity_rad_per_s[0] = (float)vm;
        r.link_angle_rad[0] = (float)pos;
        r.link_velocity_rad_per_s[0] = (float)vel;
        fwc_step(&ctl, &m, &r, &o);
        if (o.fault_code) {
            printf("fault %d\n", (int)o.fault_code);
            return 1;
        }
        if (tick == 0) first_torque = o.torque_nm[0];
        err_now = ql - pos;
        if (fabs(err_now) > max_err) max_err = fabs(err_now);
        for (int i = 0; i < 10; ++i) { /* semi-implicit Euler substeps, u held */
            double spring = k * (n * ql - qm);
            double al = (-b_l * vl - mgl * cos(ql) - n * spring) / inertia;
            double am = (o.torque_nm[0] + spring - b_m * vm) / j_rotor;
            vl += h * al;
            vm += h * am;
            ql += h * vl;
            qm += h * vm;
        }
    }
    printf("first_torque_nm = %.9g\nmax_error_rad = %.9g\nfinal_error_rad = %.9g\n", first_torque, max_err, err_now);
    supervision();
    return 0;
}
