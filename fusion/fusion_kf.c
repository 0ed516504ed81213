/* fusion_kf.c — block-structured covariance steps of the 6-state filter. */
#include "fusion_kf.h"

#include "fusion_math.h"

/* Index of (i, j) in a packed symmetric 3x3 block. */
static int sidx(int i, int j)
{
    static const unsigned char map[9] = {0, 1, 2, 1, 3, 4, 2, 4, 5};
    return map[3 * i + j];
}

float fusion_cov_get(const fusion_cov_t *P, int i, int j)
{
    if (i < 3 && j < 3) return P->A[sidx(i, j)];
    if (i < 3) return P->B[3 * i + (j - 3)];
    if (j < 3) return P->B[3 * j + (i - 3)];
    return P->C[sidx(i - 3, j - 3)];
}

void fusion_cov_init(fusion_cov_t *P, const float var_a[3], const float var_b[3])
{
    for (int k = 0; k < 6; k++) P->A[k] = P->C[k] = 0.0f;
    for (int k = 0; k < 9; k++) P->B[k] = 0.0f;
    P->A[0] = var_a[0];
    P->A[3] = var_a[1];
    P->A[5] = var_a[2];
    P->C[0] = var_b[0];
    P->C[3] = var_b[1];
    P->C[5] = var_b[2];
}

void fusion_kf_predict(fusion_cov_t *P, const float R[9], float T, const float a[3], float qa,
                       const float qb[3])
{
    float G[9], M[9], N[9];
    for (int k = 0; k < 9; k++) G[k] = -T * R[k];
    /* M = G C, N = B G' */
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            M[3 * i + j] = G[3 * i] * P->C[sidx(0, j)] + G[3 * i + 1] * P->C[sidx(1, j)]
                           + G[3 * i + 2] * P->C[sidx(2, j)];
            N[3 * i + j] = P->B[3 * i] * G[3 * j] + P->B[3 * i + 1] * G[3 * j + 1]
                           + P->B[3 * i + 2] * G[3 * j + 2];
        }
    }
    /* A' = A + N + N' + M G' + qa I  (upper triangle) */
    static const unsigned char ii[6] = {0, 0, 0, 1, 1, 2}, jj[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++) {
        int i = ii[k], j = jj[k];
        float mg = M[3 * i] * G[3 * j] + M[3 * i + 1] * G[3 * j + 1] + M[3 * i + 2] * G[3 * j + 2];
        P->A[k] += N[3 * i + j] + N[3 * j + i] + mg;
    }
    P->A[0] += qa;
    P->A[3] += qa;
    P->A[5] += qa;
    /* B' = (B + M) D */
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) P->B[3 * i + j] = (P->B[3 * i + j] + M[3 * i + j]) * a[j];
    }
    /* C' = D C D + diag(qb) */
    for (int k = 0; k < 6; k++) P->C[k] *= a[ii[k]] * a[jj[k]];
    P->C[0] += qb[0];
    P->C[3] += qb[1];
    P->C[5] += qb[2];
}

/* u = s * column j of P */
static void column(const fusion_cov_t *P, int j, float s, float u[6])
{
    if (j < 3) {
        for (int k = 0; k < 3; k++) u[k] = s * P->A[sidx(k, j)];
        for (int k = 0; k < 3; k++) u[3 + k] = s * P->B[3 * j + k];
    } else {
        for (int k = 0; k < 3; k++) u[k] = s * P->B[3 * k + (j - 3)];
        for (int k = 0; k < 3; k++) u[3 + k] = s * P->C[sidx(k, j - 3)];
    }
}

/* P_kl += S K_k K_l - K_k u_l - u_k K_l  (Joseph form for a scalar measurement). */
static void joseph(fusion_cov_t *P, const float K[6], const float u[6], float S)
{
    static const unsigned char ii[6] = {0, 0, 0, 1, 1, 2}, jj[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++) {
        int i = ii[k], j = jj[k];
        P->A[k] += S * K[i] * K[j] - K[i] * u[j] - u[i] * K[j];
        P->C[k] += S * K[3 + i] * K[3 + j] - K[3 + i] * u[3 + j] - u[3 + i] * K[3 + j];
    }
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            P->B[3 * i + j] += S * K[i] * K[3 + j] - K[i] * u[3 + j] - u[i] * K[3 + j];
        }
    }
}

int fusion_kf_update(fusion_cov_t *P, float x[6], int j, float s, float innov, float r_var)
{
    float u[6];
    column(P, j, s, u);
    float S = s * u[j] + r_var; /* s^2 P_jj + r */
    if (!(S > 0.0f)) return 0;
    float e = innov - s * x[j];
    float inv = 1.0f / S;
    float K[6];
    for (int k = 0; k < 6; k++) {
        K[k] = u[k] * inv;
        x[k] += K[k] * e;
    }
    /* Optimal gain: P <- P - K u' (symmetric) */
    static const unsigned char ii[6] = {0, 0, 0, 1, 1, 2}, jj[6] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; k++) {
        P->A[k] -= K[ii[k]] * u[jj[k]];
        P->C[k] -= K[3 + ii[k]] * u[3 + jj[k]];
    }
    for (int a = 0; a < 3; a++) {
        for (int b = 0; b < 3; b++) P->B[3 * a + b] -= K[a] * u[3 + b];
    }
    return 1;
}

int fusion_kf_update_no_tilt(fusion_cov_t *P, float x[6], int j, float s, float innov, float r_var)
{
    float u[6];
    column(P, j, s, u);
    float S = s * u[j] + r_var;
    if (!(S > 0.0f)) return 0;
    float e = innov - s * x[j];
    float inv = 1.0f / S;
    float K[6];
    for (int k = 0; k < 6; k++) K[k] = u[k] * inv;
    K[0] = K[1] = 0.0f;
    for (int k = 0; k < 6; k++) x[k] += K[k] * e;
    joseph(P, K, u, S);
    return 1;
}

/* Scales row and column i of P by f (P <- D P D, D = diag(..f..)): keeps P
 * positive semi-definite, unlike clipping one diagonal element. */
static void scale_state(fusion_cov_t *P, int i, float f)
{
    for (int k = 0; k < 3; k++) {
        if (i < 3) {
            P->A[sidx(i, k)] *= (k == i) ? f * f : f;
            P->B[3 * i + k] *= f;
        } else {
            P->C[sidx(i - 3, k)] *= (k == i - 3) ? f * f : f;
            P->B[3 * k + (i - 3)] *= f;
        }
    }
}

void fusion_cov_limit(fusion_cov_t *P, float a_max, float b_min, float b_max)
{
    static const unsigned char d[3] = {0, 3, 5};
    for (int k = 0; k < 3; k++) {
        if (P->A[d[k]] > a_max) scale_state(P, k, fusion_sqrtf(a_max / P->A[d[k]]));
        if (P->C[d[k]] > b_max) scale_state(P, 3 + k, fusion_sqrtf(b_max / P->C[d[k]]));
        if (!(P->A[d[k]] > 1e-12f)) P->A[d[k]] = 1e-12f;
        if (!(P->C[d[k]] > b_min)) P->C[d[k]] = b_min;
    }
}
