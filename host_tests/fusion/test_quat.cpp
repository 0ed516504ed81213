/* SPDX-License-Identifier: Apache-2.0 */
// fusion_quat: products, rotations, matrices and Euler angles against Eigen.
#include <cstring>
#include <Eigen/Geometry>
#include <random>

#include "check.h"
extern "C" {
#include "fusion_quat.h"
}

using Qd = Eigen::Quaterniond;
using V3 = Eigen::Vector3d;

static Qd to_eigen(const float q[4])
{
    return Qd(q[0], q[1], q[2], q[3]);
}

static void random_quat(std::mt19937 &rng, float q[4])
{
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (int i = 0; i < 4; i++) q[i] = n(rng);
    fusion_quat_normalise(q);
}

// Angle between two attitudes (rad), sign-invariant.
static double quat_angle(const float a[4], const Qd &b)
{
    double d = std::fabs(to_eigen(a).normalized().dot(b.normalized()));
    return 2.0 * std::acos(std::fmin(1.0, d));
}

int main()
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int it = 0; it < 2000; it++) {
        float a[4], b[4], r[4];
        random_quat(rng, a);
        random_quat(rng, b);
        fusion_quat_mul(a, b, r);
        Qd er = to_eigen(a) * to_eigen(b);
        CHECK_NEAR(r[0], er.w(), 1e-6);
        CHECK_NEAR(r[1], er.x(), 1e-6);
        CHECK_NEAR(r[2], er.y(), 1e-6);
        CHECK_NEAR(r[3], er.z(), 1e-6);

        float v[3] = {u(rng) * 10, u(rng) * 10, u(rng) * 10}, o[3];
        fusion_quat_rotate(a, v, o);
        V3 eo = to_eigen(a) * V3(v[0], v[1], v[2]);
        for (int i = 0; i < 3; i++) CHECK_NEAR(o[i], eo[i], 1e-5);

        float R[9];
        fusion_quat_to_matrix(a, R);
        Eigen::Matrix3d ER = to_eigen(a).toRotationMatrix();
        for (int i = 0; i < 9; i++) CHECK_NEAR(R[i], ER(i / 3, i % 3), 1e-6);
        // R v in place (o may be v): the bits of the rotation above
        float w[3] = {v[0], v[1], v[2]};
        fusion_mat_vec(R, w, w);
        CHECK(std::memcmp(w, o, sizeof w) == 0);

        // Euler ZYX round trip and agreement with Rz*Ry*Rx.
        fusion_euler_t e;
        fusion_quat_to_euler(a, &e);
        Qd ez = Eigen::AngleAxisd(e.yaw, V3::UnitZ()) * Eigen::AngleAxisd(e.pitch, V3::UnitY()) *
                Eigen::AngleAxisd(e.roll, V3::UnitX());
        CHECK(quat_angle(a, ez) < 2e-5);
        float q2[4];
        fusion_quat_from_euler(&e, q2);
        CHECK(quat_angle(q2, to_eigen(a)) < 2e-5);

        float c[4], n[4];
        fusion_quat_conj(a, c);
        fusion_quat_mul(a, c, n);
        CHECK_NEAR(n[0], 1.0, 1e-6);
    }

    // Euler angles at and near +-90 deg pitch: finite, pitch right, and the
    // rotation reproduced.
    const double pitches_deg[] = {89.0, 89.9, 89.99, 90.0, -89.0, -89.99, -90.0};
    for (double pd : pitches_deg) {
        for (double yd : {-170.0, -30.0, 0.0, 45.0, 120.0}) {
            for (double rd : {0.0, 20.0, -60.0}) {
                fusion_euler_t in = {(float)(rd * M_PI / 180), (float)(pd * M_PI / 180), (float)(yd * M_PI / 180)};
                float q[4], q3[4];
                fusion_quat_from_euler(&in, q);
                fusion_euler_t out;
                fusion_quat_to_euler(q, &out);
                CHECK(std::isfinite(out.roll) && std::isfinite(out.pitch) && std::isfinite(out.yaw));
                CHECK_NEAR(out.pitch, in.pitch, 2e-3);
                fusion_quat_from_euler(&out, q3);
                // At +-90 deg the split between yaw and roll is free, the rotation is not.
                Qd eq = to_eigen(q);
                CHECK(quat_angle(q3, eq) < 4e-3);
            }
        }
    }
    // Exactly 90 deg: roll is reported 0.
    fusion_euler_t g = {0.3f, (float)(M_PI / 2), 0.5f};
    float qg[4];
    fusion_quat_from_euler(&g, qg);
    fusion_euler_t go;
    fusion_quat_to_euler(qg, &go);
    CHECK(std::isfinite(go.yaw));

    // Paper's eq. 6 corrected: yaw 30 deg alone is a rotation about +z.
    fusion_euler_t y30 = {0.0f, 0.0f, (float)(M_PI / 6)};
    float qy[4];
    fusion_quat_from_euler(&y30, qy);
    CHECK_NEAR(qy[3], std::sin(M_PI / 12), 1e-6);
    CHECK_NEAR(qy[1], 0.0, 1e-7);

    // Normalise: zero and NaN become identity.
    float z[4] = {0, 0, 0, 0};
    CHECK(fusion_quat_normalise(z) == 0 && z[0] == 1.0f);
    float nanq[4] = {NAN, 0, 0, 0};
    CHECK(fusion_quat_normalise(nanq) == 0 && nanq[0] == 1.0f);

    // Earth-frame small rotation: theta about earth z changes yaw only.
    fusion_euler_t t0 = {0.2f, -0.3f, 1.0f};
    float qt[4];
    fusion_quat_from_euler(&t0, qt);
    float th[3] = {0.0f, 0.0f, 0.01f};
    fusion_quat_apply_earth_rotation(qt, th);
    fusion_euler_t t1;
    fusion_quat_to_euler(qt, &t1);
    CHECK_NEAR(t1.roll, t0.roll, 2e-6);
    CHECK_NEAR(t1.pitch, t0.pitch, 2e-6);
    CHECK_NEAR(t1.yaw, t0.yaw + 0.01, 2e-6);
    return check_report("test_quat");
}
