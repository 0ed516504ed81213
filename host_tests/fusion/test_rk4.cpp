/* SPDX-License-Identifier: Apache-2.0 */
// RK4 propagation (eqs. 7-12 done right): the error against the exact
// solution falls as h^4 when the step h halves, for a constant rate and for
// a rate that varies linearly in time about a moving axis (non-commuting).
#include <Eigen/Geometry>

#include "check.h"
extern "C" {
#include "fusion_quat.h"
}

using Qd = Eigen::Quaterniond;
using V3 = Eigen::Vector3d;

static V3 omega_lin(double t)
{
    return V3(2.0 + 1.5 * t, -1.0 + 2.5 * t, 0.5 - 3.0 * t);
}

static Qd deriv(const Qd &q, const V3 &w)
{
    Qd p = q * Qd(0, w.x(), w.y(), w.z());
    return Qd(0.5 * p.w(), 0.5 * p.x(), 0.5 * p.y(), 0.5 * p.z());
}

static Qd axpy(const Qd &q, const Qd &k, double h)
{
    return Qd(q.w() + h * k.w(), q.x() + h * k.x(), q.y() + h * k.y(), q.z() + h * k.z());
}

// Reference: double-precision RK4 with exact rates and a tiny step.
static Qd reference(double T, int n)
{
    Qd q(1, 0, 0, 0);
    double h = T / n;
    for (int i = 0; i < n; i++) {
        double t = i * h;
        Qd k1 = deriv(q, omega_lin(t)), k2 = deriv(axpy(q, k1, h / 2), omega_lin(t + h / 2));
        Qd k3 = deriv(axpy(q, k2, h / 2), omega_lin(t + h / 2)), k4 = deriv(axpy(q, k3, h), omega_lin(t + h));
        q = Qd(q.w() + h / 6 * (k1.w() + 2 * k2.w() + 2 * k3.w() + k4.w()),
               q.x() + h / 6 * (k1.x() + 2 * k2.x() + 2 * k3.x() + k4.x()),
               q.y() + h / 6 * (k1.y() + 2 * k2.y() + 2 * k3.y() + k4.y()),
               q.z() + h / 6 * (k1.z() + 2 * k2.z() + 2 * k3.z() + k4.z()));
        q.normalize();
    }
    return q;
}

static double angle(const float q[4], const Qd &r)
{
    double d = std::fabs(Qd(q[0], q[1], q[2], q[3]).normalized().dot(r));
    return 2.0 * std::acos(std::fmin(1.0, d));
}

int main()
{
    const double T = 1.0;
    // Constant rate: exact solution exp(w T / 2).
    V3 w(3.0, -2.0, 1.0);
    Qd exact(Eigen::AngleAxisd(w.norm() * T, w.normalized()));
    double prev = 0;
    std::printf("constant rate |w| = %.2f rad/s:\n", w.norm());
    for (int n : {4, 8, 16, 32}) {
        float q[4] = {1, 0, 0, 0}, wf[3] = {(float)w.x(), (float)w.y(), (float)w.z()};
        for (int i = 0; i < n; i++) fusion_quat_rk4(q, wf, wf, (float)(T / n));
        double e = angle(q, exact);
        std::printf("  h = %.4f s  error = %.3e rad%s", T / n, e, prev > 0 ? "" : "\n");
        if (prev > 0) {
            std::printf("  ratio = %.2f (order %.2f)\n", prev / e, std::log2(prev / e));
            CHECK(std::log2(prev / e) > 3.6 && std::log2(prev / e) < 4.6);
        }
        prev = e;
    }
    // The closed form for a rate constant over the step is the same RK4.
    prev = 0;
    for (int n : {4, 8, 16, 32}) {
        float q[4] = {1, 0, 0, 0}, qr[4] = {1, 0, 0, 0}, wf[3] = {(float)w.x(), (float)w.y(), (float)w.z()};
        for (int i = 0; i < n; i++) {
            fusion_quat_rk4_const(q, wf, (float)(T / n));
            fusion_quat_rk4(qr, wf, wf, (float)(T / n));
        }
        for (int i = 0; i < 4; i++) CHECK_NEAR(q[i], qr[i], 2e-6);
        double e = angle(q, exact);
        // order checked while the error is well above single-precision rounding
        if (prev > 0 && e > 1e-6) CHECK(std::log2(prev / e) > 3.6 && std::log2(prev / e) < 4.6);
        prev = e;
    }
    // Linearly varying rate about a moving axis: samples at the step ends, the
    // mean of the two samples is then exactly the midpoint rate.
    Qd ref = reference(T, 20000);
    prev = 0;
    std::printf("time-varying rate w(t) = a + b t:\n");
    for (int n : {4, 8, 16, 32}) {
        float q[4] = {1, 0, 0, 0};
        double h = T / n;
        for (int i = 0; i < n; i++) {
            V3 a = omega_lin(i * h), b = omega_lin((i + 1) * h);
            float w0[3] = {(float)a.x(), (float)a.y(), (float)a.z()},
                  w1[3] = {(float)b.x(), (float)b.y(), (float)b.z()};
            fusion_quat_rk4(q, w0, w1, (float)h);
        }
        double e = angle(q, ref);
        std::printf("  h = %.4f s  error = %.3e rad%s", h, e, prev > 0 ? "" : "\n");
        if (prev > 0) {
            std::printf("  ratio = %.2f (order %.2f)\n", prev / e, std::log2(prev / e));
            CHECK(std::log2(prev / e) > 3.5 && std::log2(prev / e) < 4.7);
        }
        prev = e;
    }
    // A first-order (Euler) step would be far worse at the coarsest step:
    // guard against an RK4 that silently degenerated.
    CHECK(prev < 1e-4);
    return check_report("test_rk4");
}
