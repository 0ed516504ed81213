/* SPDX-License-Identifier: Apache-2.0 */
/* fusion_kf.c — covariance steps of the 6-state filter (see header).
 *
 * Storage: the upper triangle, row by row (fusion_kf.h):
 *   row 0: A00 A01 A02 B00 B01 B02     index  0..5
 *   row 1:     A11 A12 B10 B11 B12            6..10
 *   row 2:         A22 B20 B21 B22           11..14
 *   row 3:             C00 C01 C02           15..17
 *   row 4:                 C11 C12           18..19
 *   row 5:                     C22           20
 * One table, k_ix, gives the index of (i, j) for any i, j (both halves). */
#include "fusion_kf.h"

#include <stdint.h>

#include "fusion_math.h"
#include "fusion_quat.h" /* fusion_mat_vec */

static const uint8_t k_ix[36] = {
    0, 1, 2,  3,  4,  5,  /**/ 1, 6, 7,  8,  9,  10, /**/ 2, 7,  11, 12, 13, 14,
    3, 8, 12, 15, 16, 17, /**/ 4, 9, 13, 16, 18, 19, /**/ 5, 10, 14, 17, 19, 20,
};
#define ix(i, j) k_ix[6 * (i) + (j)]

float fusion_cov_get(const fusion_cov_t *P, int i, int j)
{
    return P->p[ix(i, j)];
}

void fusion_cov_set(fusion_cov_t *P, int i, int j, float v)
{
    P->p[ix(i, j)] = v;
}

void fusion_cov_init(fusion_cov_t *P, const float var_a[3], const float var_b[3])
{
    for (int k = 0; k < 21; k++) P->p[k] = 0.0f;
    for (int k = 0; k < 3; k++) {
        P->p[ix(k, k)] = var_a[k];
        P->p[ix(3 + k, 3 + k)] = var_b[k];
    }
}

void fusion_kf_predict(fusion_cov_t *P, const float R[9], float T, float qa, float qb)
{
    float *p = P->p;
    /* the drift block in full (stored: 15 16 17 / 18 19 / 20) */
    const float C[9] = {p[15], p[16], p[17], p[16], p[18], p[19], p[17], p[19], p[20]};
    float RC[9], BR[9];
    /* row by row: RC = R C (row i: C R_i, C symmetric), BR = B R' (R B_i,
     * from the old B) */
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        fusion_mat_vec(C, &R[3 * i], &RC[3 * i]);
        fusion_mat_vec(R, &p[ix(i, 3)], &BR[3 * i]);
        p[ix(3 + i, 3 + i)] += qb; /* C' = C + qb I (the products read the copy C) */
    }
    float T2 = T * T;
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        /* rows i of A (Ai[j] for j >= i: stored from (i, i) on) and of B */
        float *Ai = &p[ix(i, i) - i], *Bi = &p[ix(i, 3)];
        FUSION_UNROLL
        for (int j = 0; j < 3; j++) {
            /* B' = B - T R C */
            Bi[j] = Bi[j] - T * RC[3 * i + j];
            if (j < i) continue;
            /* A' = A - T (B R' + R B') + T^2 R C R' + qa I */
            const float *RCi = &RC[3 * i], *Rj = &R[3 * j];
            float rcr = RCi[0] * Rj[0] + RCi[1] * Rj[1] + RCi[2] * Rj[2]; /* (R C R')_ij */
            float v = Ai[j] - T * (BR[3 * i + j] + BR[3 * j + i]) + T2 * rcr;
            if (i == j) v += qa;
            Ai[j] = v;
        }
    }
}

/* P <- P - v v' on the stored triangle (row by row, as stored), its first
 * `rows` rows (6: all; 3: all but the drift block, stored last). */
static void downdate(fusion_cov_t *restrict P, const float *restrict v, int rows)
{
    float *p = P->p;
    FUSION_UNROLL
    for (int r = 0; r < rows; r++) {
        FUSION_UNROLL
        for (int c = r; c < 6; c++) *p++ -= v[r] * v[c];
    }
}

/* Shared part of the two updates: v = s P[:, j] / sqrt(S) and the
 * normalised innovation; 0 when S <= 0. */
static int gain(const fusion_cov_t *P, const float x[6], int j, float s, float innov, float r_var, float v[6], float *e)
{
    const float *p = P->p;
    const uint8_t *col = &ix(j, 0);
    float S = p[col[j]] + r_var;
    if (!(S > 0.0f)) return 0;
    float g = 1.0f / fusion_sqrtf(S); /* v = P h' / sqrt(S), K = v / sqrt(S) */
    *e = (innov - s * x[j]) * g;
    float sg = s * g; /* s = +-1: p * (s g) has the bits of (s p) g */
    FUSION_UNROLL
    for (int k = 0; k < 6; k++) v[k] = p[col[k]] * sg;
    return 1;
}

/* The scalar update with some states frozen: the gain on the frozen states
 * is forced to 0 and P is updated in the Joseph form
 * P' = (I - K h) P (I - K h)' + K r K' for that gain (optimal u/S on the free
 * states, u = P h'). Expanded, with F the frozen and U the free states, it
 * is P_UU - u_U u_U'/S, P_UF - u_U u_F'/S (both optimal) and P_FF unchanged:
 * the optimal update P - u u'/S everywhere except the frozen block, which is
 * left as it was. NO_TILT freezes the roll/pitch block P[0:2, 0:2],
 * NO_DRIFT the drift block P[3:6, 3:6], both together also the block
 * between them, P[0:2, 3:6]: then only state 2's row and column change. */
int fusion_kf_update(fusion_cov_t *P, float x[6], int j, float s, float innov, float r_var, unsigned frozen)
{
    float v[6], e;
    if (!gain(P, x, j, s, innov, r_var, v, &e)) return 0;
    if (!(frozen & FUSION_KF_NO_TILT)) {
        x[0] += v[0] * e;
        x[1] += v[1] * e;
    }
    x[2] += v[2] * e;
    if (!(frozen & FUSION_KF_NO_DRIFT)) {
        FUSION_UNROLL
        for (int k = 3; k < 6; k++) x[k] += v[k] * e;
    }
    float *p = P->p;
    if ((frozen & (FUSION_KF_NO_TILT | FUSION_KF_NO_DRIFT)) == (FUSION_KF_NO_TILT | FUSION_KF_NO_DRIFT)) {
        /* both: state 2 alone is free, so only its row and column change */
        const uint8_t *col = &ix(2, 0);
        FUSION_UNROLL
        for (int k = 0; k < 6; k++) p[col[k]] -= v[2] * v[k];
        return 1;
    }
    float a00 = p[0], a01 = p[1], a11 = p[6];
    /* P <- P - K (P h')' = P - v v', but for the drift block when it is frozen */
    downdate(P, v, (frozen & FUSION_KF_NO_DRIFT) ? 3 : 6);
    if (frozen & FUSION_KF_NO_TILT) {
        p[0] = a00;
        p[1] = a01;
        p[6] = a11;
    }
    return 1;
}

/* Bounds the diagonal; an upper bound scales row and column i:
 * P <- D P D with D = diag(1, .., f at i, .., 1), which keeps P positive
 * semi-definite, unlike clipping one diagonal element. */
void fusion_cov_limit(fusion_cov_t *P, float a_max, float b_max)
{
    float *p = P->p;
    for (int j = 0; j < 6; j++) {
        float *d = &p[ix(j, j)];
        float hi = j < 3 ? a_max : b_max;
        if (*d > hi) {
            float f = fusion_sqrtf(hi / *d);
            for (int k = 0; k < 6; k++) p[ix(j, k)] *= f;
            *d *= f;
        }
        if (!(*d > 1e-12f)) *d = 1e-12f;
    }
}
