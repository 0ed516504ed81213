/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_mat3.c — small 3x3 / quaternion helpers (calib_mat3.h).
 */
#include "calib_mat3.h"

#include <math.h>
#include <string.h>

void m3_identity(double m[9])
{
    memset(m, 0, 9 * sizeof *m);
    m[0] = m[4] = m[8] = 1.0;
}

void m3_mul(const double a[9], const double b[9], double out[9])
{
    double t[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
        }
    }
    memcpy(out, t, sizeof t);
}

void m3_mulv(const double a[9], const double v[3], double out[3])
{
    double t[3];
    for (int i = 0; i < 3; i++) {
        t[i] = a[3 * i] * v[0] + a[3 * i + 1] * v[1] + a[3 * i + 2] * v[2];
    }
    memcpy(out, t, sizeof t);
}

void m3_tmulv(const double a[9], const double v[3], double out[3])
{
    double t[3];
    for (int i = 0; i < 3; i++) {
        t[i] = a[i] * v[0] + a[3 + i] * v[1] + a[6 + i] * v[2];
    }
    memcpy(out, t, sizeof t);
}

void m3_transpose(const double a[9], double out[9])
{
    double t[9];
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            t[3 * j + i] = a[3 * i + j];
        }
    }
    memcpy(out, t, sizeof t);
}

double m3_det(const double m[9])
{
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
}

int m3_inv(const double m[9], double out[9])
{
    double d = m3_det(m);
    if (!(fabs(d) > 1e-300) || !isfinite(d)) {
        return -1;
    }
    double t[9] = {
        (m[4] * m[8] - m[5] * m[7]) / d, (m[2] * m[7] - m[1] * m[8]) / d, (m[1] * m[5] - m[2] * m[4]) / d,
        (m[5] * m[6] - m[3] * m[8]) / d, (m[0] * m[8] - m[2] * m[6]) / d, (m[2] * m[3] - m[0] * m[5]) / d,
        (m[3] * m[7] - m[4] * m[6]) / d, (m[1] * m[6] - m[0] * m[7]) / d, (m[0] * m[4] - m[1] * m[3]) / d,
    };
    memcpy(out, t, sizeof t);
    return 0;
}

void m3_sym_eig(const double a[9], double e[3], double V[9])
{
    double A[9];
    memcpy(A, a, sizeof A);
    m3_identity(V);
    for (int sweep = 0; sweep < 50; sweep++) {
        double off = A[1] * A[1] + A[2] * A[2] + A[5] * A[5];
        double diag = A[0] * A[0] + A[4] * A[4] + A[8] * A[8];
        if (off <= 1e-30 * diag) {
            break;
        }
        for (int p = 0; p < 2; p++) {
            for (int q = p + 1; q < 3; q++) {
                double apq = A[3 * p + q];
                if (apq == 0.0) {
                    continue;
                }
                double th = (A[3 * q + q] - A[3 * p + p]) / (2.0 * apq);
                double t = (th >= 0.0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < 3; k++) { /* A = J' A J */
                    double akp = A[3 * k + p], akq = A[3 * k + q];
                    A[3 * k + p] = c * akp - s * akq;
                    A[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; k++) {
                    double apk = A[3 * p + k], aqk = A[3 * q + k];
                    A[3 * p + k] = c * apk - s * aqk;
                    A[3 * q + k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; k++) {
                    double vkp = V[3 * k + p], vkq = V[3 * k + q];
                    V[3 * k + p] = c * vkp - s * vkq;
                    V[3 * k + q] = s * vkp + c * vkq;
                }
            }
        }
    }
    e[0] = A[0];
    e[1] = A[4];
    e[2] = A[8];
}

int m3_sym_sqrt(const double a[9], double out[9])
{
    double e[3], V[9];
    m3_sym_eig(a, e, V);
    if (!(e[0] > 0.0 && e[1] > 0.0 && e[2] > 0.0)) {
        return -1;
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            double s = 0.0;
            for (int k = 0; k < 3; k++) {
                s += V[3 * i + k] * sqrt(e[k]) * V[3 * j + k];
            }
            out[3 * i + j] = s;
        }
    }
    return 0;
}

void q_to_m3(const double q[4], double R[9])
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    R[0] = 1 - 2 * (y * y + z * z);
    R[1] = 2 * (x * y - w * z);
    R[2] = 2 * (x * z + w * y);
    R[3] = 2 * (x * y + w * z);
    R[4] = 1 - 2 * (x * x + z * z);
    R[5] = 2 * (y * z - w * x);
    R[6] = 2 * (x * z - w * y);
    R[7] = 2 * (y * z + w * x);
    R[8] = 1 - 2 * (x * x + y * y);
}

void q_mul(const double a[4], const double b[4], double o[4])
{
    double t[4] = {
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    };
    memcpy(o, t, sizeof t);
}

void q_exp(const double axis[3], double angle, double q[4])
{
    double s = sin(0.5 * angle);
    q[0] = cos(0.5 * angle);
    q[1] = axis[0] * s;
    q[2] = axis[1] * s;
    q[3] = axis[2] * s;
}

void q_from_euler(double roll, double pitch, double yaw, double q[4])
{
    static const double ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
    double qz[4], qy[4], qx[4];
    q_exp(ez, yaw, qz);
    q_exp(ey, pitch, qy);
    q_exp(ex, roll, qx);
    q_mul(qz, qy, q);
    q_mul(q, qx, q);
}

void q_normalize(double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int i = 0; i < 4; i++) {
        q[i] /= n;
    }
}
