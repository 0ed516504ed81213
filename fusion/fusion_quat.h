/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion_quat.h — quaternion algebra, one convention for the whole project.
 *
 * Hamilton product, scalar first q = (w, x, y, z), unit quaternions represent
 * body-to-earth rotations: v_earth = q (x) (0, v_body) (x) q*. Earth frame ENU.
 * Rotation matrix R(q) maps body to earth (v_e = R v_b); the paper's attitude
 * matrix T (eq. 13) is its transpose (earth to body).
 * Euler angles ZYX: R = Rz(yaw) Ry(pitch) Rx(roll) (eq. 1 is its transpose).
 * Angles in radians. Arrays: q[4], v[3], R[9] row-major.
 */
#ifndef UPRIGHT_FUSION_QUAT_H
#define UPRIGHT_FUSION_QUAT_H

/* A maths header: it includes nothing of the filter (fusion.h includes it). */

#ifdef __cplusplus
extern "C" {
#endif

/* ZYX Euler angles [rad]; roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2]. */
typedef struct fusion_euler {
    float roll, pitch, yaw;
} fusion_euler_t;

/* r = a (x) b; r may be a or b (all inputs are read before r is written). */
void fusion_quat_mul(const float a[4], const float b[4], float r[4]);
void fusion_quat_conj(const float q[4], float r[4]);
/* Normalises in place; a zero or non-finite quaternion becomes identity (returns 0). */
int fusion_quat_normalise(float q[4]);
/* v_out = q (x) v (x) q*  (body -> earth for an attitude q) */
void fusion_quat_rotate(const float q[4], const float v[3], float out[3]);
/* o = R v for a row-major 3x3 R (o may be v: v is read first). */
void fusion_mat_vec(const float R[9], const float v[3], float o[3]);
/* R(q), body to earth, row-major; q must be unit. */
void fusion_quat_to_matrix(const float q[4], float R[9]);
/* ZYX Euler angles; finite and continuous away from +-90 deg pitch, and at
 * +-90 deg roll is set to 0 with the whole rotation about z put into yaw. */
void fusion_quat_to_euler(const float q[4], fusion_euler_t *e);
/* The same from R = fusion_quat_to_matrix(q) (the same bits): for a caller
 * that needs R too. */
void fusion_matrix_to_euler(const float R[9], fusion_euler_t *e);
/* Inverse of the above (eq. 6 with the components in the order of eq. 13). */
void fusion_quat_from_euler(const fusion_euler_t *e, float q[4]);
/* Left-multiplies q by the small rotation exp(theta/2) with theta a rotation
 * vector in the earth frame: q <- dq(theta) (x) q, dq to 4th order in
 * |theta| (the series of fusion_quat_rk4_const), then normalises. */
void fusion_quat_apply_earth_rotation(float q[4], const float theta[3]);

/* dq/dt = 1/2 q (x) (0, w). */
void fusion_quat_derivative(const float q[4], const float w[3], float dq[4]);
/* One RK4 step over T seconds (eqs. 7-12 done right): rate w0 at t, the mean
 * (w0 + w1)/2 at t + T/2 for K2 and K3, w1 at t + T for K4 (with q + K3 T).
 * Result is renormalised. */
void fusion_quat_rk4(float q[4], const float w0[3], const float w1[3], float T);

/* The same RK4 step for a rate w constant over the step, evaluated in
 * closed form: for q_dot = 1/2 q (x) w, RK4 gives exactly
 * q <- q (x) (1 - th^2/2 + th^4/24, (1 - th^2/6) w T/2), th = |w| T/2
 * (the 4th-order Taylor polynomial of the exact exp), at about a third of
 * the cost of four derivative evaluations. Renormalised. */
void fusion_quat_rk4_const(float q[4], const float w[3], float T);

#ifdef __cplusplus
}
#endif
#endif
