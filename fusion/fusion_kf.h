/* SPDX-License-Identifier: Apache-2.0 */
/*
 * fusion_kf.h — the Kalman filter's matrix steps on a 6-state error vector
 * x = (dtheta_e[3], db[3]): attitude error as a rotation vector in the earth
 * frame (rad) and gyro drift error in the body frame (rad/s).
 *
 * P is the 6x6 covariance, symmetric by construction: only its upper
 * triangle is stored (21 floats, packed row by row). Blocks: A = P[0:3,0:3] attitude,
 * B = P[0:3,3:6] attitude-drift, C = P[3:6,3:6] drift. The state transition
 * over one period T is
 *     F = [ I  -T R ]      R = body-to-earth rotation
 *         [ 0   I   ]
 * (the drift error is a random walk: the drift model's factors of eq. 18
 * move the drift's mean, fusion.c, not its error), so
 * P' = F P F' + diag(qa, qa, qa, qb, qb, qb); the code works on the blocks
 * and never multiplies the identity or the zero block.
 * Measurements are scalar and pick one state with a sign: z = s x_j + v, so
 * H P H' = P_jj and P H' = s P[:, j] need no multiplication at all.
 */
#ifndef UPRIGHT_FUSION_KF_H
#define UPRIGHT_FUSION_KF_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fusion_cov {
    float p[21]; /* upper triangle of the symmetric 6x6, row by row: (0,0..5), (1,1..5), .. (5,5) */
} fusion_cov_t;

/* Element (i, j) = (j, i), 0 <= i, j < 6. */
float fusion_cov_get(const fusion_cov_t *P, int i, int j);
/* Sets (i, j) and so (j, i). */
void fusion_cov_set(fusion_cov_t *P, int i, int j, float v);
/* Diagonal initialisation: var_a for the attitude (per axis), var_b for drift. */
void fusion_cov_init(fusion_cov_t *P, const float var_a[3], const float var_b[3]);

/* Time update P <- F P F' + Q (see header comment). */
void fusion_kf_predict(fusion_cov_t *P, const float R[9], float T, float qa, float qb);

/* Scalar measurement z = s x_j + v, var(v) = r_var, s = +1 or -1, innovation
 * `innov` measured minus predicted at x = 0; x accumulates the updates of
 * one step (sequential processing). Updates x (6) and P. Returns 0 when
 * skipped because the innovation variance was not positive.
 * The gain on the states in `frozen` is forced to zero (Joseph form: the
 * block of P among the frozen states is left unchanged, the rest is the
 * optimal update; 0: the plain update). NO_TILT: states 0, 1 (the update
 * never tilts); NO_DRIFT: states 3..5 (the update never moves the drift
 * estimate); tested against the Joseph form in full (test_kf). */
#define FUSION_KF_NO_TILT  1u
#define FUSION_KF_NO_DRIFT 2u
int fusion_kf_update(fusion_cov_t *P, float x[6], int j, float s, float innov, float r_var, unsigned frozen);

/* Bounds the diagonal: attitude variances <= a_max, drift variances <=
 * b_max, every variance >= 1e-12; an upper bound scales the whole row and column (P stays
 * positive semi-definite). Keeps P sane in single precision over hours:
 * heading in 6D is unobservable. */
void fusion_cov_limit(fusion_cov_t *P, float a_max, float b_max);

#ifdef __cplusplus
}
#endif
#endif
