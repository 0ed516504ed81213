/* SPDX-License-Identifier: Apache-2.0 */
/* fusion_quat.c — quaternion algebra (see header for conventions). */
#include "fusion_quat.h"

#include "fusion_math.h"

void fusion_quat_mul(const float a[4], const float b[4], float r[4])
{
    float w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    float x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    float y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    float z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    r[0] = w;
    r[1] = x;
    r[2] = y;
    r[3] = z;
}

void fusion_quat_conj(const float q[4], float r[4])
{
    r[0] = q[0];
    r[1] = -q[1];
    r[2] = -q[2];
    r[3] = -q[3];
}

int fusion_quat_normalise(float q[4])
{
    float n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    if (!(n2 > 1e-30f) || !fusion_isfinitef(n2)) {
        q[0] = 1.0f;
        q[1] = q[2] = q[3] = 0.0f;
        return 0;
    }
    float k = 1.0f / fusion_sqrtf(n2);
    FUSION_UNROLL
    for (int i = 0; i < 4; i++) q[i] *= k;
    return 1;
}

void fusion_quat_to_matrix(const float q[4], float R[9])
{
    /* with doubled factors: x * (2 y) is 2 x y exactly, so the elements
     * have the bits of 1 - 2 (yy + zz), 2 (xy - wz), ... */
    float w = q[0], x = q[1], y = q[2], z = q[3];
    float x2 = x + x, y2 = y + y, z2 = z + z;
    float xx = x * x2, yy = y * y2, zz = z * z2;
    float xy = x * y2, xz = x * z2, yz = y * z2, wx = w * x2, wy = w * y2, wz = w * z2;
    R[0] = 1.0f - (yy + zz);
    R[1] = xy - wz;
    R[2] = xz + wy;
    R[3] = xy + wz;
    R[4] = 1.0f - (xx + zz);
    R[5] = yz - wx;
    R[6] = xz - wy;
    R[7] = yz + wx;
    R[8] = 1.0f - (xx + yy);
}

void fusion_mat_vec(const float R[9], const float v[3], float o[3])
{
    const float x = v[0], y = v[1], z = v[2];
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) o[i] = R[3 * i] * x + R[3 * i + 1] * y + R[3 * i + 2] * z;
}

void fusion_quat_rotate(const float q[4], const float v[3], float out[3])
{
    float R[9];
    fusion_quat_to_matrix(q, R);
    fusion_mat_vec(R, v, out);
}

void fusion_quat_to_euler(const float q[4], fusion_euler_t *e)
{
    float R[9];
    fusion_quat_to_matrix(q, R);
    fusion_matrix_to_euler(R, e);
}

void fusion_matrix_to_euler(const float R[9], fusion_euler_t *e)
{
    float c = fusion_sqrtf(R[7] * R[7] + R[8] * R[8]); /* |cos(pitch)| */
    e->pitch = fusion_atan2f(-R[6], c);
    if (c > 1e-5f) {
        e->roll = fusion_atan2f(R[7], R[8]);
        e->yaw = fusion_atan2f(R[3], R[0]);
    } else {
        /* Gimbal lock: only yaw - roll (pitch +90) or yaw + roll (-90) is
         * defined; report it all as yaw (from R12, R22). */
        e->roll = 0.0f;
        e->yaw = fusion_atan2f(-R[1], R[4]);
    }
}

void fusion_quat_from_euler(const fusion_euler_t *e, float q[4])
{
    float cy = fusion_cosf(0.5f * e->yaw), sy = fusion_sinf(0.5f * e->yaw);
    float cp = fusion_cosf(0.5f * e->pitch), sp = fusion_sinf(0.5f * e->pitch);
    float cr = fusion_cosf(0.5f * e->roll), sr = fusion_sinf(0.5f * e->roll);
    q[0] = cy * cp * cr + sy * sp * sr;
    q[1] = cy * cp * sr - sy * sp * cr;
    q[2] = cy * sp * cr + sy * cp * sr;
    q[3] = sy * cp * cr - cy * sp * sr;
}

/* dq = 1/2 q (x) (0, w) */
void fusion_quat_derivative(const float q[4], const float w[3], float dq[4])
{
    float h[4] = {0.0f, 0.5f * w[0], 0.5f * w[1], 0.5f * w[2]};
    fusion_quat_mul(q, h, dq);
}

void fusion_quat_rk4(float q[4], const float w0[3], const float w1[3], float T)
{
    float wm[3] = {0.5f * (w0[0] + w1[0]), 0.5f * (w0[1] + w1[1]), 0.5f * (w0[2] + w1[2])};
    float k1[4], k2[4], k3[4], k4[4], t[4];
    float h = 0.5f * T;
    fusion_quat_derivative(q, w0, k1);
    FUSION_UNROLL
    for (int i = 0; i < 4; i++) t[i] = q[i] + k1[i] * h;
    fusion_quat_derivative(t, wm, k2);
    FUSION_UNROLL
    for (int i = 0; i < 4; i++) t[i] = q[i] + k2[i] * h;
    fusion_quat_derivative(t, wm, k3);
    FUSION_UNROLL
    for (int i = 0; i < 4; i++) t[i] = q[i] + k3[i] * T;
    fusion_quat_derivative(t, w1, k4);
    float s = T / 6.0f;
    FUSION_UNROLL
    for (int i = 0; i < 4; i++) q[i] += s * (k1[i] + 2.0f * (k2[i] + k3[i]) + k4[i]);
    (void)fusion_quat_normalise(q); /* a degenerate q becomes identity (fusion_quat.h) */
}

/* q <- dq (x) q (left) or q (x) dq with dq = exp(v) for the half-angle
 * rotation vector v = k u, to 4th order: (1 - t2/2 + t2^2/24, (1 - t2/6) v),
 * t2 = |v|^2; renormalised. */
static void rotate_small(float q[4], const float u[3], float k, int left)
{
    const float v[3] = {u[0] * k, u[1] * k, u[2] * k};
    float t2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    float c = 1.0f - t2 * (1.0f / 6.0f);
    float dq[4] = {1.0f - 0.5f * t2 + t2 * t2 * (1.0f / 24.0f), c * v[0], c * v[1], c * v[2]};
    fusion_quat_mul(left ? dq : q, left ? q : dq, q);
    (void)fusion_quat_normalise(q); /* a product of unit quaternions: never degenerate */
}

void fusion_quat_rk4_const(float q[4], const float w[3], float T)
{
    rotate_small(q, w, 0.5f * T, 0);
}

void fusion_quat_apply_earth_rotation(float q[4], const float theta[3])
{
    rotate_small(q, theta, 0.5f, 1);
}
