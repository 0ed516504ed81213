/* SPDX-License-Identifier: Apache-2.0 */
#include <cstring>
// The Kalman filter's block-structured matrix steps against a plain Eigen
// implementation of the same filter (full 6x6 matrices).
#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <random>

#include "check.h"
extern "C" {
#include "fusion_kf.h"
#include "fusion_quat.h"
}

using M6 = Eigen::Matrix<double, 6, 6>;
using V6 = Eigen::Matrix<double, 6, 1>;

static M6 full(const fusion_cov_t &P)
{
    M6 m;
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++) m(i, j) = fusion_cov_get(&P, i, j);
    return m;
}

static void from_full(const M6 &m, fusion_cov_t &P)
{
    for (int i = 0; i < 6; i++)
        for (int j = i; j < 6; j++) fusion_cov_set(&P, i, j, (float)m(i, j));
}

// Storage: the packed upper triangle, each element in exactly one place.
static bool storage_ok()
{
    fusion_cov_t P = {};
    for (int i = 0; i < 6; i++)
        for (int j = i; j < 6; j++) fusion_cov_set(&P, i, j, (float)(10 * i + j));
    for (int i = 0; i < 6; i++)
        for (int j = 0; j < 6; j++)
            if (fusion_cov_get(&P, i, j) != (float)(10 * (i < j ? i : j) + (i < j ? j : i))) return false;
    for (int k = 0; k < 21; k++)
        if (P.p[k] == 0.0f && k != 0) return false; // every slot used once
    return true;
}

static double rel_err(const M6 &a, const M6 &b)
{
    return (a - b).norm() / b.norm();
}

int main()
{
    CHECK(storage_ok());
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int it = 0; it < 500; it++) {
        // Random positive-definite P with realistic scales.
        M6 L = M6::Zero();
        for (int i = 0; i < 6; i++)
            for (int j = 0; j <= i; j++) L(i, j) = n(rng) * (i < 3 ? 1e-2 : 1e-3);
        M6 P0 = L * L.transpose() + 1e-8 * M6::Identity();
        fusion_cov_t P;
        from_full(P0, P);
        M6 Pf = full(P); // what the float matrix holds

        float q[4] = {(float)n(rng), (float)n(rng), (float)n(rng), (float)n(rng)};
        fusion_quat_normalise(q);
        float R[9];
        fusion_quat_to_matrix(q, R);
        float T = 0.002f, qa = 1e-7f, qb = 2e-9f;

        // Predict: P' = F P F' + Q (the drift error a random walk)
        M6 F = M6::Identity();
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) F(i, 3 + j) = -(double)T * R[3 * i + j];
        M6 Q = M6::Zero();
        for (int i = 0; i < 3; i++) {
            Q(i, i) = qa;
            Q(3 + i, 3 + i) = qb;
        }
        M6 expect = F * Pf * F.transpose() + Q;
        fusion_kf_predict(&P, R, T, qa, qb);
        CHECK(rel_err(full(P), expect) < 1e-5);

        // Scalar update z = s x_j + v against the textbook update.
        Pf = full(P);
        int j = it % 6;
        float s = (it & 1) ? -1.0f : 1.0f, innov = (float)(n(rng) * 0.01), r = (float)(1e-4 * (1 + it % 5));
        float x[6] = {0.001f, -0.002f, 0.0005f, 1e-4f, -2e-4f, 3e-5f};
        V6 xe;
        for (int k = 0; k < 6; k++) xe(k) = x[k];
        Eigen::Matrix<double, 1, 6> H = Eigen::Matrix<double, 1, 6>::Zero();
        H(j) = s;
        double S = (H * Pf * H.transpose())(0, 0) + r;
        V6 K = Pf * H.transpose() / S;
        V6 xexp = xe + K * (innov - (H * xe)(0, 0));
        M6 Pexp = (M6::Identity() - K * H) * Pf;
        fusion_cov_t Pu = P;
        CHECK(fusion_kf_update(&Pu, x, j, s, innov, r, 0u) == 1);
        CHECK(rel_err(full(Pu), Pexp) < 1e-4);
        for (int k = 0; k < 6; k++) CHECK_NEAR(x[k], xexp(k), 1e-6 + 1e-4 * std::fabs(xexp(k)));

        // No-tilt update: gain on states 0 and 1 forced to zero, Joseph form.
        float x2[6] = {0.001f, -0.002f, 0.0005f, 1e-4f, -2e-4f, 3e-5f};
        V6 Km = K;
        Km(0) = Km(1) = 0;
        M6 IKH = M6::Identity() - Km * H;
        M6 Pj = IKH * Pf * IKH.transpose() + Km * r * Km.transpose();
        V6 x2exp = xe + Km * (innov - (H * xe)(0, 0));
        fusion_cov_t Pn = P;
        CHECK(fusion_kf_update(&Pn, x2, j, s, innov, r, FUSION_KF_NO_TILT) == 1);
        CHECK(rel_err(full(Pn), Pj) < 1e-4);
        CHECK(x2[0] == 0.001f && x2[1] == -0.002f); // never tilts
        for (int k = 2; k < 6; k++) CHECK_NEAR(x2[k], x2exp(k), 1e-6 + 1e-4 * std::fabs(x2exp(k)));
        // Result stays symmetric positive definite.
        Eigen::SelfAdjointEigenSolver<M6> es(full(Pn));
        CHECK(es.eigenvalues().minCoeff() > -1e-9);

        // No-drift update (while the tilt converges, or the body turns
        // fast): gain on states 3..5 forced to zero, Joseph form; and both
        // frozen sets at once (the magnetometer in those cases).
        for (unsigned fr : {FUSION_KF_NO_DRIFT, FUSION_KF_NO_TILT | FUSION_KF_NO_DRIFT}) {
            float x3[6] = {0.001f, -0.002f, 0.0005f, 1e-4f, -2e-4f, 3e-5f};
            V6 Kd = K;
            if (fr & FUSION_KF_NO_TILT) Kd(0) = Kd(1) = 0;
            Kd(3) = Kd(4) = Kd(5) = 0;
            M6 IKHd = M6::Identity() - Kd * H;
            M6 Pd = IKHd * Pf * IKHd.transpose() + Kd * r * Kd.transpose();
            V6 x3exp = xe + Kd * (innov - (H * xe)(0, 0));
            fusion_cov_t Pdn = P;
            CHECK(fusion_kf_update(&Pdn, x3, j, s, innov, r, fr) == 1);
            CHECK_MSG(rel_err(full(Pdn), Pd) < 1e-4, "j %d fr %u err %g", j, fr, rel_err(full(Pdn), Pd));
            CHECK(x3[3] == 1e-4f && x3[4] == -2e-4f && x3[5] == 3e-5f); // the drift never moves
            for (int k = 0; k < 3; k++) CHECK_NEAR(x3[k], x3exp(k), 1e-6 + 1e-4 * std::fabs(x3exp(k)));
            Eigen::SelfAdjointEigenSolver<M6> esd(full(Pdn));
            CHECK(esd.eigenvalues().minCoeff() > -1e-9);
        }
    }
    // A non-positive innovation variance is refused, nothing changes.
    fusion_cov_t Z = {};
    float xz[6] = {0};
    CHECK(fusion_kf_update(&Z, xz, 0, 1.0f, 1.0f, 0.0f, 0u) == 0);
    CHECK(xz[0] == 0.0f);
    // Limits scale a row and column: still positive semi-definite.
    M6 L = M6::Random();
    M6 Pbig = L * L.transpose() * 10.0;
    fusion_cov_t Pl;
    from_full(Pbig, Pl);
    fusion_cov_limit(&Pl, 0.5f, 0.1f);
    M6 Plf = full(Pl);
    for (int i = 0; i < 3; i++) CHECK(Plf(i, i) <= 0.5 * (1 + 1e-6));
    for (int i = 3; i < 6; i++) CHECK(Plf(i, i) <= 0.1 * (1 + 1e-6));
    // ... and a zero (or negative) variance is raised to the floor 1e-12.
    fusion_cov_t P0 = {};
    P0.p[0] = -1.0f;
    fusion_cov_limit(&P0, 0.5f, 0.1f);
    for (int i = 0; i < 6; i++) CHECK(fusion_cov_get(&P0, i, i) == 1e-12f);
    Eigen::SelfAdjointEigenSolver<M6> es(Plf);
    CHECK(es.eigenvalues().minCoeff() > -1e-6);
    return check_report("test_kf");
}
