/* fw_params.c — the parameter table and fw_param_set/get. See fw_params.h. */
#include "fw_params.h"
#include "fw_app.h"

#include <string.h>

#define F(id, name, unit, lo, hi, member, live) \
    {id, name, unit, lo, hi, (uint16_t)offsetof(fw_config_t, member), FW_PARAM_F32, live}
#define U(id, name, unit, lo, hi, member, live) \
    {id, name, unit, lo, hi, (uint16_t)offsetof(fw_config_t, member), FW_PARAM_U32, live}

static const fw_param_info_t k_params[] = {
    F(1, "sys.rate_hz", "Hz", 50.0f, 2000.0f, rate_hz, 0),
    F(2, "sys.odo_rate_max", "rad/s", 1.0f, 200.0f, odo_rate_max, 1),
    U(3, "sys.odo_stale_steps", "steps", 1.0f, 1000.0f, odo_stale_steps, 1),
    F(100, "ctl.kp", "N*m/rad", 0.0f, 1e4f, ctl.kp, 1),
    F(101, "ctl.kd", "N*m*s/rad", 0.0f, 2e3f, ctl.kd, 1),
    F(102, "ctl.kff", "N*m/rad", 0.0f, 1e4f, ctl.kff, 1),
    F(103, "ctl.speed_kp", "rad/(m/s)", 0.0f, 1.0f, ctl.speed_kp, 1),
    F(104, "ctl.speed_ki", "rad/m", 0.0f, 1.0f, ctl.speed_ki, 1),
    F(105, "ctl.trim_max", "rad", 0.0f, 0.35f, ctl.trim_max, 1),
    F(106, "ctl.lean_max", "rad", 0.0f, 0.35f, ctl.lean_max, 1),
    F(107, "ctl.yaw_kp", "N*m/(rad/s)", 0.0f, 500.0f, ctl.yaw_kp, 1),
    F(108, "ctl.yaw_rate_max", "rad/s", 0.0f, 6.0f, ctl.yaw_rate_max, 1),
    F(109, "ctl.torque_per_duty", "N*m", 0.01f, 1e4f, ctl.torque_per_duty, 0),
    F(110, "ctl.duty_max", "", 0.05f, 1.0f, ctl.duty_max, 1),
    F(111, "ctl.slew_per_s", "1/s", 0.01f, 1e6f, ctl.slew_per_s, 1),
    F(112, "ctl.wheel_radius", "m", 0.02f, 1.0f, ctl.wheel_radius, 0),
    F(113, "ctl.mass_eff", "kg", 0.1f, 1e4f, ctl.mass_eff, 0),
    F(114, "ctl.body_ml", "kg*m", 0.01f, 1e4f, ctl.body_ml, 0),
    F(115, "ctl.speed_leak_s", "s", 0.01f, 1e4f, ctl.speed_leak_s, 1),
    F(116, "ctl.speed_max", "m/s", 0.1f, 100.0f, ctl.speed_max, 1),
    F(117, "ctl.body_j", "kg*m^2", 0.01f, 1e4f, ctl.body_j, 0),
    U(118, "ctl.speed_model", "", 0.0f, 3.0f, ctl.speed_model, 0),
    F(119, "ctl.blend_s", "s", 0.1f, 100.0f, ctl.blend_s, 1),
    F(120, "ctl.yaw_ki", "N*m/rad", 0.0f, 2000.0f, ctl.yaw_ki, 1),
    F(121, "ctl.slope_gain", "1/s^2", 0.0f, 100.0f, ctl.slope_gain, 1),
    F(122, "ctl.slope_deadband", "m/s", 0.0f, 10.0f, ctl.slope_deadband, 1),
    F(123, "ctl.wheel_speed_ki", "rad/m", 0.0f, 1.0f, ctl.wheel_speed_ki, 1),
    F(124, "ctl.wheel_blend_s", "s", 0.02f, 10.0f, ctl.wheel_blend_s, 1),
    F(200, "sup.tilt_pitch_limit", "rad", 0.05f, 1.2f, sup.tilt_pitch_limit, 1),
    F(201, "sup.tilt_roll_limit", "rad", 0.05f, 1.2f, sup.tilt_roll_limit, 1),
    F(202, "sup.tilt_time_s", "s", 0.0f, 2.0f, sup.tilt_time_s, 1),
    F(203, "sup.arm_pitch_max", "rad", 0.0f, 0.5f, sup.arm_pitch_max, 1),
    F(204, "sup.arm_rate_max", "rad/s", 0.0f, 2.0f, sup.arm_rate_max, 1),
    F(205, "sup.arm_time_s", "s", 0.0f, 5.0f, sup.arm_time_s, 1),
    F(206, "sup.stale_time_s", "s", 0.001f, 1.0f, sup.stale_time_s, 1),
    F(207, "sup.fusion_time_s", "s", 0.0f, 1.0f, sup.fusion_time_s, 1),
    U(208, "sup.deadline_miss_max", "ticks", 1.0f, 1000.0f, sup.deadline_miss_max, 1),
    F(209, "sup.supply_min_v", "V", 0.0f, 1000.0f, sup.supply_min_v, 1),
    F(210, "sup.supply_max_v", "V", 0.0f, 1000.0f, sup.supply_max_v, 1),
    F(211, "sup.supply_time_s", "s", 0.0f, 2.0f, sup.supply_time_s, 1),
    F(212, "sup.sat_time_s", "s", 0.01f, 10.0f, sup.sat_time_s, 1),
    F(213, "sup.lift_acc_th", "m/s^2", 0.5f, 20.0f, sup.lift_acc_th, 1),
    F(214, "sup.lift_time_s", "s", 0.01f, 2.0f, sup.lift_time_s, 1),
    F(215, "sup.lift_lp_s", "s", 0.0f, 1.0f, sup.lift_lp_s, 1),
};

#define N_PARAMS (sizeof k_params / sizeof k_params[0])

size_t fw_param_count(void) { return N_PARAMS; }

const fw_param_info_t *fw_param_at(size_t i) { return i < N_PARAMS ? &k_params[i] : NULL; }

const fw_param_info_t *fw_param_find(uint16_t id)
{
    for (size_t i = 0; i < N_PARAMS; i++) {
        if (k_params[i].id == id) {
            return &k_params[i];
        }
    }
    return NULL;
}

static float read_value(const fw_config_t *c, const fw_param_info_t *p)
{
    const unsigned char *base = (const unsigned char *)c + p->offset;
    if (p->type == FW_PARAM_U32) {
        uint32_t u;
        memcpy(&u, base, sizeof u);
        return (float)u;
    }
    float f;
    memcpy(&f, base, sizeof f);
    return f;
}

static void write_value(fw_config_t *c, const fw_param_info_t *p, float v)
{
    unsigned char *base = (unsigned char *)c + p->offset;
    if (p->type == FW_PARAM_U32) {
        uint32_t u = (uint32_t)(v + 0.5f);
        memcpy(base, &u, sizeof u);
    } else {
        memcpy(base, &v, sizeof v);
    }
}

hal_status_t fw_param_set(fw_app_t *app, uint16_t id, float value)
{
    const fw_param_info_t *p = fw_param_find(id);
    if (!app || !p) {
        return HAL_E_PARAM;
    }
    if (!ctl_finite(value) || value < p->min || value > p->max) {
        return HAL_E_RANGE;
    }
    uint32_t st = app->sup.state;
    int running = st == CTL_SUP_ARMING || st == CTL_SUP_BALANCING;
    if (!p->live && running) {
        return HAL_E_AGAIN;
    }
    fw_config_t c = app->cfg;
    write_value(&c, p, value);
    app->odo_tick_lim = 0u; /* the odometry tick limit depends on the rate and odo_rate_max */
    if (id == 1u) {
        /* Rate (only when not running): everything that depends on the
         * period starts again; small temporaries (this may run on a CAN
         * handler's stack). */
        float dt = 1.0f / value;
        ctl_balance_t ctl;
        ctl_supervisor_t sup;
        c.fusion.rate_hz = value;
        if (ctl_balance_init(&ctl, &c.ctl, dt) != CTL_OK || ctl_sup_init(&sup, &c.sup, dt) != 0) {
            return HAL_E_RANGE;
        }
        if (fusion_init(&app->fusion, &c.fusion) != FUSION_OK) {
            (void)fusion_init(&app->fusion, &app->cfg.fusion); /* back to the old, valid settings */
            return HAL_E_RANGE;
        }
        sup.state = st; /* keep DISARMED / STOPPED / FAULT and the reason */
        sup.reason = app->sup.reason;
        app->cfg = c;
        app->dt = dt;
        app->ctl = ctl;
        app->sup = sup;
        return HAL_OK;
    }
    if (p->offset >= offsetof(fw_config_t, ctl) &&
        p->offset < offsetof(fw_config_t, ctl) + sizeof(ctl_balance_settings_t)) {
        if (ctl_balance_set(&app->ctl, &c.ctl) != CTL_OK) {
            return HAL_E_RANGE;
        }
    } else if (p->offset >= offsetof(fw_config_t, sup) &&
               p->offset < offsetof(fw_config_t, sup) + sizeof(ctl_sup_settings_t)) {
        if (ctl_sup_set(&app->sup, &c.sup) != 0) {
            return HAL_E_RANGE;
        }
    }
    app->cfg = c;
    return HAL_OK;
}

hal_status_t fw_param_get(const fw_app_t *app, uint16_t id, float *value)
{
    const fw_param_info_t *p = fw_param_find(id);
    if (!app || !p || !value) {
        return HAL_E_PARAM;
    }
    *value = read_value(&app->cfg, p);
    return HAL_OK;
}
