/* SPDX-License-Identifier: Apache-2.0 */
/*
 * calib_mat3.h — 3x3 matrices (row-major double[9]), vectors and unit
 * quaternions (w, x, y, z; Hamilton, body-to-earth) for the calibration
 * tool and the synthetic generator. Plain double, host only.
 */
#ifndef UPRIGHT_CALIB_MAT3_H
#define UPRIGHT_CALIB_MAT3_H

void m3_identity(double m[9]);
void m3_mul(const double a[9], const double b[9], double out[9]);   /* out = a b */
void m3_mulv(const double a[9], const double v[3], double out[3]);  /* out = a v */
void m3_tmulv(const double a[9], const double v[3], double out[3]); /* out = a' v */
void m3_transpose(const double a[9], double out[9]);
double m3_det(const double a[9]);
int m3_inv(const double a[9], double out[9]); /* 0, -1 when singular */
/* Symmetric a = V diag(e) V' (Jacobi); columns of V are the eigenvectors. */
void m3_sym_eig(const double a[9], double e[3], double V[9]);
/* Symmetric positive definite a: a^(1/2) (symmetric). -1 when not positive definite. */
int m3_sym_sqrt(const double a[9], double out[9]);

void q_to_m3(const double q[4], double R[9]);                          /* v_earth = R v_body */
void q_from_euler(double roll, double pitch, double yaw, double q[4]); /* ZYX, rad */
void q_mul(const double a[4], const double b[4], double out[4]);
void q_exp(const double axis[3], double angle, double q[4]); /* rotation by angle about the unit axis */
void q_normalize(double q[4]);

#endif
