/* SPDX-License-Identifier: Apache-2.0 */
/* sim_model.c — vehicle dynamics and IMU model. See sim_model.h. */
#include "sim_model.h"

#include <math.h>
#include <string.h>

#define NX         12    /* x xd th thd psi psid tauL tauR wL wR z zd */
#define FALL_ANGLE 1.309 /* 75 deg: the body lies on the ground */

void sim_params_default(sim_params_t *p)
{
    p->g = 9.80665;
    /* 70 kg rider (COM 1.05 m above the axle) + 15 kg frame (0.3 m). */
    p->body_mass = 85.0;
    p->body_com_h = 0.918;
    p->body_inertia = 24.3;
    p->wheel_mass = 6.0;
    p->wheel_inertia = 0.173;
    p->wheel_radius = 0.24;
    p->track = 0.60;
    p->yaw_inertia = 10.0;
    p->yaw_damping = 15.0;
    p->tau_max = 60.0;
    p->w0 = 45.0; /* 10.8 m/s no-load */
    p->tau_stall = 400.0;
    p->tau_lag_s = 0.002;
    p->push_h = 1.0;
    p->slope = 0.0;
    p->substeps = 10.0; /* 5 kHz at 500 Hz ticks */
}

void sim_imu_params_default(sim_imu_params_t *p)
{
    memset(p, 0, sizeof *p);
    p->h_imu = 0.15;
    /* ICM-20948-like: gyro 0.015 dps/rtHz, accel 230 ug/rtHz, ~250 Hz bandwidth. */
    p->gyr_noise = 0.015 * 0.017453292519943295 * sqrt(250.0);
    p->acc_noise = 230e-6 * 9.80665 * sqrt(250.0);
    p->mag_noise = 0.4;
    for (int i = 0; i < 3; i++) {
        p->drift_tau[i] = 40.0;
    }
    /* eq. 17: a warm-up drift C1 (1 - e^-t/T) on top of a constant C2. */
    p->drift_c1[0] = 0.004;
    p->drift_c2[0] = 0.003;
    p->drift_c1[1] = -0.006;
    p->drift_c2[1] = 0.005;
    p->drift_c1[2] = 0.003;
    p->drift_c2[2] = -0.004;
    /* Full scale as the fusion's default over-range limits: +-2000 dps, +-16 g. */
    p->gyr_fs = 2000.0 * 0.017453292519943295;
    p->gyr_lsb = p->gyr_fs / 32768.0;
    p->acc_fs = 16.0 * 9.80665;
    p->acc_lsb = p->acc_fs / 32768.0;
    p->mag_fs = 4912.0;
    p->mag_lsb = 0.15;
    p->mag_earth[0] = 0.0; /* ENU, mid-latitude Europe */
    p->mag_earth[1] = 20.0;
    p->mag_earth[2] = -44.0;
    p->mag_per_nm = 0.05;
    p->mag_div = 5;
}

void sim_vehicle_init(sim_vehicle_t *v, const sim_params_t *p)
{
    memset(v, 0, sizeof *v);
    v->p = *p;
}

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* Torque the driver can produce for a demand at relative wheel speed w. */
static double motor_limit(const sim_params_t *p, double demand, double w)
{
    if (demand > 0.0) {
        double lim = p->tau_stall * (1.0 - w / p->w0);
        return demand < lim ? demand : (lim > 0.0 ? lim : 0.0);
    }
    double lim = -p->tau_stall * (1.0 + w / p->w0);
    return demand > lim ? demand : (lim < 0.0 ? lim : 0.0);
}

/* Motor torques: first-order current loop towards the demand limited by
 * back-EMF at the wheel's speed relative to the frame (dy[6], dy[7]). */
static void motor_torques(const sim_params_t *p, const sim_inputs_t *in, const double *y, double *dy)
{
    double r = p->wheel_radius;
    double wrel[2];
    if (in->lifted) {
        wrel[0] = y[8];
        wrel[1] = y[9];
    } else {
        double wy = y[5] * p->track * 0.5 / r;
        wrel[0] = y[1] / r - wy - y[3];
        wrel[1] = y[1] / r + wy - y[3];
    }
    for (int i = 0; i < 2; i++) {
        double demand = in->enabled ? clampd(in->duty[i], -1.0, 1.0) * p->tau_max : 0.0;
        double target = motor_limit(p, demand, wrel[i]);
        dy[6 + i] = in->enabled ? (target - y[6 + i]) / p->tau_lag_s : 0.0;
    }
}

/* Lifted by a hand: the body on a stiff spring/damper towards the carrying
 * tilt, the wheels spinning freely, the lift acceleration on z. */
static void deriv_lifted(const sim_params_t *p, const sim_inputs_t *in, const double *y, double tl, double tr,
                         double *dy)
{
    double M = p->body_mass, l = p->body_com_h;
    double Ja = p->body_inertia + M * l * l;
    double th = y[2];
    dy[0] = y[1];
    dy[1] = -10.0 * y[1];
    dy[2] = y[3];
    dy[3] = (3000.0 * (in->hand_pitch - th) - 300.0 * y[3] - (tl + tr) + M * p->g * l * sin(th)) / Ja;
    double jw = 0.5 * p->wheel_inertia;
    dy[8] = (tl - 0.05 * y[8]) / jw;
    dy[9] = (tr - 0.05 * y[9]) / jw;
    dy[10] = y[11];
    dy[11] = in->lift_acc;
}

static void deriv(const sim_vehicle_t *v, const sim_inputs_t *in, const double *y, double *dy)
{
    const sim_params_t *p = &v->p;
    double M = p->body_mass, l = p->body_com_h, r = p->wheel_radius, a = p->slope;
    double meff = p->wheel_mass + p->wheel_inertia / (r * r) + M;
    double Ja = p->body_inertia + M * l * l;
    memset(dy, 0, NX * sizeof(double));
    motor_torques(p, in, y, dy);
    double tl = in->enabled ? y[6] : 0.0, tr = in->enabled ? y[7] : 0.0;
    double tsum = tl + tr;

    if (in->held) {
        return; /* held upright by the rider stepping on: nothing moves */
    }
    if (in->lifted) {
        deriv_lifted(p, in, y, tl, tr, dy);
        return;
    }
    if (fabs(y[2]) >= FALL_ANGLE) {
        dy[0] = y[1];
        dy[1] = -3.0 * y[1];
        return;
    }
    double th = y[2], thd = y[3];
    double c = cos(th + a), sn = sin(th + a);
    double F = in->f_push;
    double b1 = M * l * sn * thd * thd - (M + p->wheel_mass) * p->g * sin(a) + tsum / r + F * cos(a);
    double b2 = M * (p->g + in->z_acc) * l * sin(th) - tsum + in->tau_rider + F * p->push_h * cos(th);
    double a11 = meff, a12 = M * l * c, a22 = Ja;
    double det = a11 * a22 - a12 * a12;
    dy[0] = y[1];
    dy[1] = (a22 * b1 - a12 * b2) / det;
    dy[2] = thd;
    dy[3] = (a11 * b2 - a12 * b1) / det;
    dy[4] = y[5];
    dy[5] = ((tr - tl) * p->track / (2.0 * r) - p->yaw_damping * y[5]) / p->yaw_inertia;
}

static void pack(const sim_state_t *s, double *y)
{
    double t[NX] = {s->x,      s->xd,     s->th,       s->thd,      s->psi, s->psid,
                    s->tau[0], s->tau[1], s->wspin[0], s->wspin[1], s->z,   s->zd};
    memcpy(y, t, sizeof t);
}

static void unpack(const double *y, sim_state_t *s)
{
    s->x = y[0];
    s->xd = y[1];
    s->th = y[2];
    s->thd = y[3];
    s->psi = y[4];
    s->psid = y[5];
    s->tau[0] = y[6];
    s->tau[1] = y[7];
    s->wspin[0] = y[8];
    s->wspin[1] = y[9];
    s->z = y[10];
    s->zd = y[11];
}

void sim_vehicle_step(sim_vehicle_t *v, const sim_inputs_t *in, double dt)
{
    int n = (int)(v->p.substeps < 5.0 ? 5.0 : v->p.substeps);
    double h = dt / n;
    double y[NX], k1[NX], k2[NX], k3[NX], k4[NX], t[NX];
    pack(&v->s, y);
    if (!in->enabled) {
        y[6] = y[7] = 0.0; /* drive removed in hardware */
    }
    for (int s = 0; s < n; s++) {
        deriv(v, in, y, k1);
        for (int i = 0; i < NX; i++) t[i] = y[i] + 0.5 * h * k1[i];
        deriv(v, in, t, k2);
        for (int i = 0; i < NX; i++) t[i] = y[i] + 0.5 * h * k2[i];
        deriv(v, in, t, k3);
        for (int i = 0; i < NX; i++) t[i] = y[i] + h * k3[i];
        deriv(v, in, t, k4);
        for (int i = 0; i < NX; i++) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (!in->lifted && fabs(y[2]) >= FALL_ANGLE) {
            y[2] = y[2] > 0.0 ? FALL_ANGLE : -FALL_ANGLE;
            y[3] = 0.0;
            v->fallen = 1;
        }
        if (y[10] < 0.0) {
            y[10] = 0.0;
            y[11] = 0.0;
        }
    }
    unpack(y, &v->s);
    v->t += dt;
    deriv(v, in, y, k1);
    v->xdd = k1[1];
    v->thdd = k1[3];
}

/* ---- noise ---- */

double sim_rand_uniform(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return ((double)((x * 0x2545F4914F6CDD1DULL) >> 11) + 0.5) / 9007199254740992.0;
}

double sim_rand_normal(uint64_t *s)
{
    double u1 = sim_rand_uniform(s), u2 = sim_rand_uniform(s);
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

/* ---- IMU ---- */

double sim_imu_drift(const sim_imu_params_t *p, int axis, double t)
{
    return p->drift_c1[axis] * (1.0 - exp(-t / p->drift_tau[axis])) + p->drift_c2[axis];
}

void sim_imu_init(sim_imu_t *m, const sim_imu_params_t *p, uint64_t seed)
{
    memset(m, 0, sizeof *m);
    m->p = *p;
    m->rng = seed * 0x9E3779B97F4A7C15ULL + 0x1234567ULL;
    if (m->rng == 0) m->rng = 1;
}

static float quant(double v, double lsb, double fs, uint32_t *flags, uint32_t flag)
{
    if (v >= fs) {
        v = fs;
        *flags |= flag;
    }
    if (v <= -fs) {
        v = -fs;
        *flags |= flag;
    }
    return (float)(floor(v / lsb + 0.5) * lsb);
}

void sim_imu_sample(sim_imu_t *m, const sim_vehicle_t *v, const sim_inputs_t *in, uint32_t t_us, hal_imu_sample_t *out)
{
    const sim_imu_params_t *ip = &m->p;
    const sim_params_t *p = &v->p;
    const sim_state_t *s = &v->s;
    double th = s->th, c = cos(th), sn = sin(th), h = ip->h_imu;
    double xdd = in->held ? 0.0 : v->xdd, thdd = in->held ? 0.0 : v->thdd;
    double thd = s->thd;
    /* IMU-point acceleration in the heading frame (forward, left, up). */
    double zacc = in->lifted ? in->lift_acc : in->z_acc;
    double ax = xdd * cos(p->slope) + h * (thdd * c - thd * thd * sn);
    double az = xdd * sin(p->slope) + zacc + h * (-thdd * sn - thd * thd * c);
    double ay = (s->xd + h * thd * c) * s->psid;
    double fx = ax, fy = ay, fz = az + p->g;
    const double f[3] = {c * fx - sn * fz, fy, sn * fx + c * fz};
    double w[3] = {-sn * s->psid, thd, c * s->psid};
    if (in->lifted) {
        w[1] = thd;
    }
    out->t_us = t_us;
    out->flags = 0;
    double t = v->t;
    for (int i = 0; i < 3; i++) {
        double g = w[i] + sim_imu_drift(ip, i, t) + ip->gyr_noise * sim_rand_normal(&m->rng);
        double a = f[i] + ip->acc_noise * sim_rand_normal(&m->rng);
        out->gyr[i] = quant(g, ip->gyr_lsb, ip->gyr_fs, &out->flags, HAL_IMU_GYR_OVERRANGE);
        out->acc[i] = quant(a, ip->acc_lsb, ip->acc_fs, &out->flags, HAL_IMU_ACC_OVERRANGE);
    }
    /* Magnetometer: earth field into the body frame + motor-current field. */
    if (ip->mag_div > 0 && m->n % (uint32_t)ip->mag_div == 0u) {
        double cp = cos(s->psi), sp = sin(s->psi);
        const double *e = ip->mag_earth;
        double hx = cp * e[0] + sp * e[1], hy = -sp * e[0] + cp * e[1], hz = e[2];
        double mb[3] = {c * hx - sn * hz, hy, sn * hx + c * hz};
        double ts = in->enabled ? s->tau[0] + s->tau[1] : 0.0;
        double td = in->enabled ? s->tau[1] - s->tau[0] : 0.0;
        mb[0] += ip->mag_per_nm * 0.3 * ts;
        mb[1] += ip->mag_per_nm * 0.2 * td;
        mb[2] += ip->mag_per_nm * 0.5 * ts;
        for (int i = 0; i < 3; i++) {
            double mm = mb[i] + ip->mag_noise * sim_rand_normal(&m->rng);
            out->mag[i] = quant(mm, ip->mag_lsb, ip->mag_fs, &out->flags, HAL_IMU_MAG_OVERRANGE);
            m->last_mag[i] = (double)out->mag[i];
        }
        out->flags |= HAL_IMU_MAG_VALID;
    } else {
        for (int i = 0; i < 3; i++) {
            out->mag[i] = (float)m->last_mag[i];
        }
    }
    m->n++;
}

/* ---- hall sensors ---- */

void sim_hall_wrel(const sim_vehicle_t *v, int lifted, double w[2])
{
    const sim_state_t *s = &v->s;
    if (lifted) {
        w[0] = s->wspin[0];
        w[1] = s->wspin[1];
        return;
    }
    double r = v->p.wheel_radius, wy = s->psid * v->p.track * 0.5 / r;
    w[0] = s->xd / r - wy - s->thd;
    w[1] = s->xd / r + wy - s->thd;
}

void sim_hall_init(sim_hall_t *h, const sim_vehicle_t *v, uint32_t cpr, double noise, uint64_t seed)
{
    memset(h, 0, sizeof *h);
    h->cpr = cpr > 0u ? cpr : 1u;
    h->noise = noise;
    h->rng = seed * 0xD1B54A32D192ED03ULL + 0x55AAu;
    if (h->rng == 0) h->rng = 1;
    sim_hall_wrel(v, 0, h->w_prev);
    for (int i = 0; i < 2; i++) {
        h->angle[i] = 0.5 * 6.283185307179586 / h->cpr; /* start between two edges */
        h->t_edge[i] = -1.0;
        h->dir[i] = 1;
    }
}

void sim_hall_update(sim_hall_t *h, const sim_vehicle_t *v, int lifted, double t, double dt)
{
    double w[2], step = 6.283185307179586 / h->cpr;
    sim_hall_wrel(v, lifted, w);
    for (int i = 0; i < 2; i++) {
        double a0 = h->angle[i], a1 = a0 + 0.5 * (h->w_prev[i] + w[i]) * dt;
        long c1 = (long)floor(a1 / step);
        while (h->count[i] != c1) {
            int d = c1 > h->count[i] ? 1 : -1;
            /* the edge crossed: angle (count + 1) step going up, count step going down */
            double ae = (double)(d > 0 ? h->count[i] + 1 : h->count[i]) * step;
            double te = t - dt + (a1 != a0 ? (ae - a0) / (a1 - a0) : 1.0) * dt;
            h->count[i] += d;
            h->period[i] = (h->t_edge[i] >= 0.0 && d == h->dir[i]) ? te - h->t_edge[i] : 0.0;
            h->t_edge[i] = te;
            h->dir[i] = d;
        }
        h->angle[i] = a1;
        h->w_prev[i] = w[i];
    }
}

void sim_hall_sample(sim_hall_t *h, double t, uint32_t t_us, hal_odometry_sample_t *out)
{
    double step = 6.283185307179586 / h->cpr;
    out->t_us = t_us;
    for (int i = 0; i < 2; i++) {
        double sp = 0.0;
        double since = t - h->t_edge[i];
        if (h->t_edge[i] >= 0.0 && h->period[i] > 0.0 && since < 0.25) {
            double p = h->period[i] > since ? h->period[i] : since;
            sp = h->dir[i] * step / p * (1.0 + h->noise * sim_rand_normal(&h->rng));
        }
        out->wheel_speed[i] = (float)sp;
        out->ticks[i] = (uint32_t)h->count[i]; /* wraps modulo 2^32 like a hardware counter */
    }
}
