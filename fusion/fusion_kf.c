/* fusion_kf.c — covariance steps of the 6-state filter (see header). */
#include "fusion_kf.h"

#include "fusion_math.h"

#define P_(i, j) P->p[6 * (i) + (j)]

float fusion_cov_get(const fusion_cov_t *P, int i, int j)
{
    return P_(i, j);
}

void fusion_cov_init(fusion_cov_t *P, const float var_a[3], const float var_b[3])
{
    for (int k = 0; k < 36; k++) P->p[k] = 0.0f;
    for (int k = 0; k < 3; k++) {
        P_(k, k) = var_a[k];
        P_(3 + k, 3 + k) = var_b[k];
    }
}

void fusion_kf_predict(fusion_cov_t *P, const float R[9], float T, const float a[3], float qa,
                       const float qb[3])
{
    float p[36], r[9], RC[9], BR[9];
    FUSION_UNROLL
    for (int k = 0; k < 36; k++) p[k] = P->p[k];
    FUSION_UNROLL
    for (int k = 0; k < 9; k++) r[k] = R[k];
    /* RC = R C, BR = B R' */
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        FUSION_UNROLL
        for (int j = 0; j < 3; j++) {
            RC[3 * i + j] = r[3 * i] * p[21 + j] + r[3 * i + 1] * p[27 + j] + r[3 * i + 2] * p[33 + j];
            BR[3 * i + j] = p[6 * i + 3] * r[3 * j] + p[6 * i + 4] * r[3 * j + 1] + p[6 * i + 5] * r[3 * j + 2];
        }
    }
    /* A' = A - T (B R' + R B') + T^2 R C R' + qa I */
    float T2 = T * T;
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        FUSION_UNROLL
        for (int j = i; j < 3; j++) {
            float rcr = RC[3 * i] * r[3 * j] + RC[3 * i + 1] * r[3 * j + 1] + RC[3 * i + 2] * r[3 * j + 2];
            float v = p[6 * i + j] - T * (BR[3 * i + j] + BR[3 * j + i]) + T2 * rcr;
            if (i == j) v += qa;
            P->p[6 * i + j] = v;
            P->p[6 * j + i] = v;
        }
    }
    /* B' = (B - T R C) D */
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        FUSION_UNROLL
        for (int j = 0; j < 3; j++) {
            float v = (p[6 * i + 3 + j] - T * RC[3 * i + j]) * a[j];
            P->p[6 * i + 3 + j] = v;
            P->p[6 * (3 + j) + i] = v;
        }
    }
    /* C' = D C D + diag(qb) */
    FUSION_UNROLL
    for (int i = 0; i < 3; i++) {
        FUSION_UNROLL
        for (int j = i; j < 3; j++) {
            float v = p[6 * (3 + i) + 3 + j] * (a[i] * a[j]);
            if (i == j) v += qb[i];
            P->p[6 * (3 + i) + 3 + j] = v;
            P->p[6 * (3 + j) + 3 + i] = v;
        }
    }
}

/* The upper triangle is updated and mirrored: P stays exactly symmetric. */
int fusion_kf_update(fusion_cov_t *P, float x[6], int j, float s, float innov, float r_var)
{
    float S = P->p[7 * j] + r_var;
    if (!(S > 0.0f)) return 0;
    float g = 1.0f / fusion_sqrtf(S); /* v = P h' / sqrt(S), K = v / sqrt(S) */
    float e = (innov - s * x[j]) * g;
    float v[6];
    FUSION_UNROLL
    for (int k = 0; k < 6; k++) {
        v[k] = s * P->p[6 * j + k] * g;
        x[k] += v[k] * e;
    }
    /* P <- P - K (P h')' = P - v v' (upper triangle, mirrored) */
    FUSION_UNROLL
    for (int r = 0; r < 6; r++) {
        FUSION_UNROLL
        for (int c = r; c < 6; c++) {
            float n = P->p[6 * r + c] - v[r] * v[c];
            P->p[6 * r + c] = n;
            P->p[6 * c + r] = n;
        }
    }
    return 1;
}

int fusion_kf_update_no_tilt(fusion_cov_t *P, float x[6], int j, float s, float innov, float r_var)
{
    float S = P->p[7 * j] + r_var;
    if (!(S > 0.0f)) return 0;
    float g = 1.0f / fusion_sqrtf(S);
    float e = (innov - s * x[j]) * g;
    float v[6];
    FUSION_UNROLL
    for (int k = 0; k < 6; k++) v[k] = s * P->p[6 * j + k] * g;
    FUSION_UNROLL
    for (int k = 2; k < 6; k++) x[k] += v[k] * e;
    /* Joseph form P' = (I - K h) P (I - K h)' + K r K' with the optimal gain
     * u/S on states 2..5 and 0 on states 0, 1 (u = P h'). Expanded, it is the
     * optimal update P - u u'/S everywhere except the roll/pitch block
     * P[0:2, 0:2], which is left unchanged. */
    FUSION_UNROLL
    for (int r = 0; r < 6; r++) {
        FUSION_UNROLL
        for (int c = (r < 2 ? 2 : r); c < 6; c++) {
            float n = P->p[6 * r + c] - v[r] * v[c];
            P->p[6 * r + c] = n;
            P->p[6 * c + r] = n;
        }
    }
    return 1;
}

/* P <- D P D with D = diag(1, .., f at i, .., 1): keeps P positive
 * semi-definite, unlike clipping one diagonal element. */
static void scale_state(fusion_cov_t *P, int i, float f)
{
    for (int k = 0; k < 6; k++) {
        P_(i, k) *= f;
        P_(k, i) = P_(i, k);
    }
    P_(i, i) *= f;
}

void fusion_cov_limit(fusion_cov_t *P, float a_max, float b_min, float b_max)
{
    FUSION_UNROLL
    for (int k = 0; k < 3; k++) {
        if (P_(k, k) > a_max) scale_state(P, k, fusion_sqrtf(a_max / P_(k, k)));
        if (P_(3 + k, 3 + k) > b_max) scale_state(P, 3 + k, fusion_sqrtf(b_max / P_(3 + k, 3 + k)));
        if (!(P_(k, k) > 1e-12f)) P_(k, k) = 1e-12f;
        if (!(P_(3 + k, 3 + k) > b_min)) P_(3 + k, 3 + k) = b_min;
    }
}
