/* SPDX-License-Identifier: Apache-2.0 */
/* Unit tests of the vehicle + IMU model (tools/sim/sim_model.h): the
 * open-loop instability matches the linearised pendulum, RK4 converges,
 * slope/motor limits, the IMU at rest and the eq. 17 drift. */
#include <math.h>
#include <string.h>

#include "../control/check.h"
#include "sim_model.h"

/* Linearised: theta'' = a theta - b tau -> theta = theta0 cosh(sqrt(a) t). */
static void test_open_loop_pole(void)
{
    sim_params_t p;
    sim_params_default(&p);
    double M = p.body_mass, l = p.body_com_h, r = p.wheel_radius;
    double meff = p.wheel_mass + p.wheel_inertia / (r * r) + M, Ja = p.body_inertia + M * l * l;
    double a = meff * M * p.g * l / (meff * Ja - M * M * l * l);
    sim_vehicle_t v;
    sim_vehicle_init(&v, &p);
    v.s.th = 1e-4;
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    for (int k = 0; k < 250; k++) sim_vehicle_step(&v, &in, 0.002); /* 0.5 s */
    double expect = 1e-4 * cosh(sqrt(a) * 0.5);
    CHECK_MSG(fabs(v.s.th - expect) < 1e-3 * expect, "theta %.6g expect %.6g", v.s.th, expect);
    /* free wheels: the base rolls backwards while the body tips forward */
    CHECK(v.s.xd < 0.0);
    /* it falls and stays on the ground */
    for (int k = 0; k < 2000; k++) sim_vehicle_step(&v, &in, 0.002);
    CHECK(v.fallen && fabs(v.s.th) <= 1.31);
}

static void test_rk4_convergence(void)
{
    sim_params_t p;
    sim_params_default(&p);
    sim_vehicle_t a, b;
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.enabled = 1;
    in.duty[0] = 0.3;
    in.duty[1] = 0.2;
    in.tau_rider = 5.0;
    sim_vehicle_init(&a, &p);
    p.substeps = 40.0;
    sim_vehicle_init(&b, &p);
    a.s.th = b.s.th = 0.05;
    for (int k = 0; k < 100; k++) {
        sim_vehicle_step(&a, &in, 0.002);
        sim_vehicle_step(&b, &in, 0.002);
    }
    CHECK_MSG(fabs(a.s.th - b.s.th) < 1e-7 && fabs(a.s.x - b.s.x) < 1e-7 && fabs(a.s.psi - b.s.psi) < 1e-7,
              "10 vs 40 sub-steps: dth %.3g dx %.3g", a.s.th - b.s.th, a.s.x - b.s.x);
    CHECK(a.s.psid < 0.0); /* left wheel stronger: turns right (clockwise) */
}

/* Wheels in the air at full duty: spin up to the no-load speed, not beyond;
 * the torque falls to zero there (back-EMF). */
static void test_motor_limits(void)
{
    sim_params_t p;
    sim_params_default(&p);
    sim_vehicle_t v;
    sim_vehicle_init(&v, &p);
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.enabled = 1;
    in.lifted = 1;
    in.duty[0] = in.duty[1] = 1.0;
    for (int k = 0; k < 5000; k++) sim_vehicle_step(&v, &in, 0.002);
    CHECK_MSG(v.s.wspin[0] > 0.95 * p.w0 && v.s.wspin[0] <= p.w0 * 1.0001, "wheel %.3f rad/s (w0 %.1f)", v.s.wspin[0],
              p.w0);
    CHECK(v.s.tau[0] < 0.1 * p.tau_max);
    /* disabled: no torque at all */
    in.enabled = 0;
    sim_vehicle_step(&v, &in, 0.002);
    CHECK(v.s.tau[0] == 0.0 && v.s.tau[1] == 0.0);
}

/* On a slope, holding still needs the torque (M + m) g r sin(alpha) with the
 * body leaning uphill so that M g l sin(theta) = that torque. */
static void test_slope_equilibrium(void)
{
    sim_params_t p;
    sim_params_default(&p);
    p.slope = 5.0 * 3.14159265358979 / 180.0;
    double tau = (p.body_mass + p.wheel_mass) * p.g * p.wheel_radius * sin(p.slope);
    double th = asin(tau / (p.body_mass * p.g * p.body_com_h));
    sim_vehicle_t v;
    sim_vehicle_init(&v, &p);
    v.s.th = th;
    v.s.tau[0] = v.s.tau[1] = 0.5 * tau;
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.enabled = 1;
    in.duty[0] = in.duty[1] = 0.5 * tau / p.tau_max;
    for (int k = 0; k < 50; k++) sim_vehicle_step(&v, &in, 0.002);
    CHECK_MSG(fabs(v.s.xd) < 1e-6 && fabs(v.s.th - th) < 1e-6, "xd %.3g dth %.3g", v.s.xd, v.s.th - th);
}

static void test_imu(void)
{
    sim_params_t p;
    sim_params_default(&p);
    sim_imu_params_t ip;
    sim_imu_params_default(&ip);
    /* eq. 17 */
    CHECK(fabs(sim_imu_drift(&ip, 1, 0.0) - ip.drift_c2[1]) < 1e-12);
    CHECK(fabs(sim_imu_drift(&ip, 1, 1e6) - (ip.drift_c1[1] + ip.drift_c2[1])) < 1e-12);
    double t = ip.drift_tau[1];
    CHECK(fabs(sim_imu_drift(&ip, 1, t) - (ip.drift_c1[1] * (1.0 - exp(-1.0)) + ip.drift_c2[1])) < 1e-12);
    /* at rest, tilted 10 deg: accelerometer mean (-g sin, 0, g cos), gyro mean = drift */
    sim_vehicle_t v;
    sim_vehicle_init(&v, &p);
    v.s.th = 10.0 * 3.14159265358979 / 180.0;
    sim_imu_t m;
    sim_imu_init(&m, &ip, 7);
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.held = 1;
    double acc[3] = {0, 0, 0}, gyr[3] = {0, 0, 0};
    int n = 20000, mags = 0;
    for (int k = 0; k < n; k++) {
        hal_imu_sample_t s;
        sim_imu_sample(&m, &v, &in, (uint32_t)k * 2000u, &s);
        for (int i = 0; i < 3; i++) {
            acc[i] += s.acc[i];
            gyr[i] += s.gyr[i];
        }
        mags += (s.flags & HAL_IMU_MAG_VALID) != 0u;
        CHECK((s.flags & (HAL_IMU_GYR_OVERRANGE | HAL_IMU_ACC_OVERRANGE)) == 0u);
    }
    double g = p.g, th = v.s.th;
    CHECK_MSG(fabs(acc[0] / n + g * sin(th)) < 2e-3 && fabs(acc[1] / n) < 2e-3 && fabs(acc[2] / n - g * cos(th)) < 2e-3,
              "acc mean %.4f %.4f %.4f", acc[0] / n, acc[1] / n, acc[2] / n);
    for (int i = 0; i < 3; i++) {
        CHECK_MSG(fabs(gyr[i] / n - sim_imu_drift(&ip, i, 0.0)) < 1e-4, "gyr[%d] mean %.5f", i, gyr[i] / n);
    }
    CHECK(mags == n / ip.mag_div);
    /* saturation and quantisation */
    v.s.thd = 100.0; /* beyond +-2000 dps */
    hal_imu_sample_t s;
    sim_imu_sample(&m, &v, &in, 0u, &s);
    CHECK(s.flags & HAL_IMU_GYR_OVERRANGE);
    CHECK(fabs((double)s.gyr[1] - ip.gyr_fs) < ip.gyr_lsb);
    double q = (double)s.acc[0] / ip.acc_lsb;
    CHECK(fabs(q - floor(q + 0.5)) < 1e-3);
    /* same seed, same samples */
    sim_imu_t m1, m2;
    sim_imu_init(&m1, &ip, 3);
    sim_imu_init(&m2, &ip, 3);
    hal_imu_sample_t s1, s2;
    v.s.thd = 0.0;
    sim_imu_sample(&m1, &v, &in, 0u, &s1);
    sim_imu_sample(&m2, &v, &in, 0u, &s2);
    CHECK(memcmp(s1.gyr, s2.gyr, sizeof s1.gyr) == 0 && memcmp(s1.acc, s2.acc, sizeof s1.acc) == 0);
}

/* The accelerometer sees the vehicle's own acceleration and the lever arm:
 * accelerating forward at a with the body upright gives f_x = a + h theta''. */
static void test_imu_acceleration(void)
{
    sim_params_t p;
    sim_params_default(&p);
    sim_imu_params_t ip;
    sim_imu_params_default(&ip);
    ip.gyr_noise = ip.acc_noise = ip.mag_noise = 0.0;
    for (int i = 0; i < 3; i++) ip.drift_c1[i] = ip.drift_c2[i] = 0.0;
    sim_vehicle_t v;
    sim_vehicle_init(&v, &p);
    sim_inputs_t in;
    memset(&in, 0, sizeof in);
    in.enabled = 1;
    in.duty[0] = in.duty[1] = 0.5;
    v.s.tau[0] = v.s.tau[1] = 0.5 * p.tau_max;
    sim_vehicle_step(&v, &in, 1e-5);
    sim_imu_t m;
    sim_imu_init(&m, &ip, 1);
    hal_imu_sample_t s;
    sim_imu_sample(&m, &v, &in, 0u, &s);
    double th = v.s.th, c = cos(th), sn = sin(th);
    double ax = v.xdd + ip.h_imu * (v.thdd * c - v.s.thd * v.s.thd * sn);
    double az = ip.h_imu * (-v.thdd * sn - v.s.thd * v.s.thd * c) + p.g;
    double fx = c * ax - sn * az;
    CHECK(v.xdd > 1.0 && v.thdd < 0.0); /* forward torque: base accelerates, body tips back */
    CHECK_MSG(fabs((double)s.acc[0] - fx) < 2.0 * ip.acc_lsb, "acc x %.4f expect %.4f", (double)s.acc[0], fx);
}

int main(void)
{
    test_open_loop_pole();
    test_rk4_convergence();
    test_motor_limits();
    test_slope_equilibrium();
    test_imu();
    test_imu_acceleration();
    CHECK_DONE();
}
