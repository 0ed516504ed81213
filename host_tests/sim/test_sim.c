/* SPDX-License-Identifier: Apache-2.0 */
/* Closed-loop simulation tests (label sim): the real fw_app_step on the
 * simulated vehicle (tools/sim). Usage: test_sim MODE, MODE one of
 * balance, ratio, baselines, lean, push, nan, pickup, turn, slope_hold,
 * slope_odometry, odo_fault, no_odometry, pitch_error. Seeds 1..3. The board has wheel
 * odometry (hall sensors) unless a test says no_odometry. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "../control/check.h"
#include "ctl_supervisor.h"
#include "sim_run.h"

#define NSEEDS       3
#define NSEEDS_RATIO 15 /* ISE of a few 0.1 deg is a noisy statistic: pool many runs */

static int run(int sc, sim_source_t src, uint64_t seed, sim_metrics_t *m)
{
    sim_options_t o;
    sim_options_default(&o);
    o.seed = seed;
    int rc = sim_run(sc, src, &o, m);
    CHECK_MSG(rc == 0, "%s/%s seed %u: sim_run %d", sim_scenario_name(sc), sim_source_name((int)src), (unsigned)seed,
              rc);
    return rc;
}

static void common_safety(int sc, sim_source_t src, const sim_metrics_t *m)
{
    CHECK_MSG(m->nonfinite_cmds == 0u, "%s/%s: %u non-finite motor commands", sim_scenario_name(sc),
              sim_source_name((int)src), m->nonfinite_cmds);
    CHECK_MSG(m->enabled_not_balancing == 0u, "%s/%s: motors enabled outside BALANCING", sim_scenario_name(sc),
              sim_source_name((int)src));
    CHECK_MSG(m->steps_to_off == 0u, "%s/%s: motors off %u steps after the stop", sim_scenario_name(sc),
              sim_source_name((int)src), m->steps_to_off);
}

/* Fused pitch in the loop: balances in every scenario (stops where it must). */
static void t_balance(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        for (int sc = 0; sc < SIM_SC_COUNT; sc++) {
            sim_metrics_t m;
            if (run(sc, SIM_SRC_FUSED, seed, &m) != 0) continue;
            common_safety(sc, SIM_SRC_FUSED, &m);
            printf("%-14s seed %u: max|pitch| %.2f deg, dist %.2f m, stop %s\n", sim_scenario_name(sc), (unsigned)seed,
                   m.max_pitch_deg, m.distance_m, ctl_sup_reason_name((unsigned)m.stop_reason));
            if (m.expect_stop) {
                CHECK_MSG(m.t_stop >= 0.0 && m.final_state != CTL_SUP_BALANCING, "%s: did not stop",
                          sim_scenario_name(sc));
            } else {
                CHECK_MSG(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING && !m.fallen,
                          "%s seed %u: stopped (%s) or fell", sim_scenario_name(sc), (unsigned)seed,
                          ctl_sup_reason_name((unsigned)m.stop_reason));
                CHECK_MSG(m.max_pitch_deg < 10.0, "%s: max pitch %.2f deg", sim_scenario_name(sc), m.max_pitch_deg);
            }
        }
    }
}

/* ISE with the fused pitch <= 1.10 x ISE with the true pitch, per scenario,
 * pooled over the seeds (sum of ISE over seeds 1..NSEEDS_RATIO). */
static void t_ratio(void)
{
    for (int sc = 0; sc < SIM_SC_COUNT; sc++) {
        if (sim_scenario_expect_stop(sc)) continue;
        double f = 0.0, t = 0.0;
        for (uint64_t seed = 1; seed <= NSEEDS_RATIO; seed++) {
            sim_metrics_t mf, mt;
            if (run(sc, SIM_SRC_FUSED, seed, &mf) || run(sc, SIM_SRC_TRUE, seed, &mt)) continue;
            printf("%-14s seed %u: ISE fused %.3e true %.3e ratio %.3f\n", sim_scenario_name(sc), (unsigned)seed,
                   mf.ise, mt.ise, mf.ise / mt.ise);
            f += mf.ise;
            t += mt.ise;
        }
        printf("%-14s pooled ratio %.3f\n", sim_scenario_name(sc), f / t);
        CHECK_MSG(t > 0.0 && f <= 1.10 * t, "%s: pooled ISE ratio %.3f > 1.10", sim_scenario_name(sc), f / t);
    }
}

/* The paper's baselines in the loop are visibly worse: pooled ISE at least
 * 1.5 x the fused one, or the vehicle stops/falls. */
static void t_baselines(void)
{
    for (int sc = 0; sc < SIM_SC_COUNT; sc++) {
        if (sim_scenario_expect_stop(sc)) continue;
        for (int src = SIM_SRC_GYRO; src <= SIM_SRC_ACCEL; src++) {
            double f = 0.0, b = 0.0;
            int stopped = 0;
            for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
                sim_metrics_t mf, mb;
                if (run(sc, SIM_SRC_FUSED, seed, &mf) || run(sc, (sim_source_t)src, seed, &mb)) continue;
                common_safety(sc, (sim_source_t)src, &mb);
                f += mf.ise;
                b += mb.ise;
                stopped |= mb.t_stop >= 0.0 || mb.fallen;
            }
            printf("%-14s %-5s: ISE %.3e vs fused %.3e (x%.1f)%s\n", sim_scenario_name(sc), sim_source_name((int)src),
                   b, f, b / f, stopped ? ", stopped" : "");
            CHECK_MSG(stopped || b >= 1.5 * f, "%s/%s not visibly worse: x%.2f", sim_scenario_name(sc),
                      sim_source_name((int)src), b / f);
        }
    }
}

static void t_lean(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        sim_metrics_t m;
        if (run(SIM_SC_LEAN, SIM_SRC_FUSED, seed, &m)) continue;
        printf("lean seed %u: settle %.3f s, overshoot %.1f %% (set-point), %.1f %% (commanded lean)\n", (unsigned)seed,
               m.settle_s, m.overshoot_pct, m.overshoot_cmd_pct);
        CHECK_MSG(m.overshoot_cmd_pct >= 0.0 && m.overshoot_cmd_pct <= 30.0, "overshoot beyond the lean %.1f %%",
                  m.overshoot_cmd_pct);
        CHECK_MSG(m.settle_s >= 0.0 && m.settle_s <= 1.0, "settling %.3f s", m.settle_s);
        CHECK_MSG(m.overshoot_pct >= 0.0 && m.overshoot_pct <= 30.0, "overshoot %.1f %%", m.overshoot_pct);
        CHECK(m.t_stop < 0.0);
    }
}

static void t_push(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        sim_metrics_t m;
        if (run(SIM_SC_PUSH, SIM_SRC_FUSED, seed, &m)) continue;
        printf("push seed %u: max|pitch| %.2f deg, upright again after %.3f s, dist %.2f m, stop %s\n", (unsigned)seed,
               m.max_pitch_deg, m.settle_s, m.distance_m, ctl_sup_reason_name((unsigned)m.stop_reason));
        CHECK(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING);
        CHECK_MSG(m.max_pitch_deg <= 10.0, "max pitch %.2f", m.max_pitch_deg);
        CHECK_MSG(m.settle_s >= 0.0 && m.settle_s <= 1.5, "upright after %.3f s", m.settle_s);
        CHECK(m.distance_m > 0.3); /* the push did move the vehicle */
    }
    /* a push three times as strong still never yields a non-finite command */
    sim_options_t o;
    sim_options_default(&o);
    o.push_ns = 90.0;
    sim_metrics_t m;
    CHECK(sim_run(SIM_SC_PUSH, SIM_SRC_FUSED, &o, &m) == 0);
    common_safety(SIM_SC_PUSH, SIM_SRC_FUSED, &m);
}

/* NaN/inf from the IMU: never a non-finite motor command, with any pitch
 * source; a dead sensor ends with the motors off within the stale time. */
static void t_nan(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        for (int src = 0; src < SIM_SRC_COUNT; src++) {
            sim_metrics_t m;
            if (run(SIM_SC_SENSOR_FAULTS, (sim_source_t)src, seed, &m)) continue;
            common_safety(SIM_SC_SENSOR_FAULTS, (sim_source_t)src, &m);
            if (run(SIM_SC_SENSOR_DEAD, (sim_source_t)src, seed, &m)) continue;
            common_safety(SIM_SC_SENSOR_DEAD, (sim_source_t)src, &m);
            if (src == SIM_SRC_ACCEL && m.t_stop >= 0.0 && m.t_stop < m.t_event) continue; /* fell before */
            CHECK_MSG(m.stop_reason == CTL_STOP_NONFINITE, "%s: reason %s", sim_source_name((int)src),
                      ctl_sup_reason_name((unsigned)m.stop_reason));
            CHECK_MSG(m.t_stop >= m.t_event && m.t_stop - m.t_event <= 0.020 + 0.004, "stop %.3f s after the fault",
                      m.t_stop - m.t_event);
        }
        sim_metrics_t m;
        if (run(SIM_SC_SENSOR_FAULTS, SIM_SRC_FUSED, seed, &m)) continue;
        CHECK_MSG(m.t_stop < 0.0, "short sensor glitches stopped the vehicle (%s)",
                  ctl_sup_reason_name((unsigned)m.stop_reason));
    }
}

/* Wheels in the air (lifted level, or lifted and tilted): must stop, motors
 * off, within 0.5 s of the lift. */
static void t_pickup(void)
{
    const int scs[2] = {SIM_SC_PICKUP, SIM_SC_PICKUP_TILT};
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        for (int i = 0; i < 2; i++) {
            sim_metrics_t m;
            if (run(scs[i], SIM_SRC_FUSED, seed, &m)) continue;
            common_safety(scs[i], SIM_SRC_FUSED, &m);
            printf("%s seed %u: stopped %.3f s after the lift (%s)\n", sim_scenario_name(scs[i]), (unsigned)seed,
                   m.t_stop - m.t_event, ctl_sup_reason_name((unsigned)m.stop_reason));
            CHECK(m.t_stop >= m.t_event && m.t_stop - m.t_event <= 0.5);
            CHECK(m.final_state == CTL_SUP_FAULT);
            CHECK(m.stop_reason == CTL_STOP_LIFT || m.stop_reason == CTL_STOP_TILT);
        }
    }
}

/* Slope with the slope-learning speed model (CTL_SPEED_FORCE_SLOPE): holds
 * its ground within 1.5 m, where the default FORCE model rolls away
 * (both without wheel sensors: --no-odometry). */
static void t_slope_hold(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        sim_options_t o;
        sim_options_default(&o);
        o.seed = seed;
        o.speed_model = 3;
        o.no_odometry = 1; /* the models without wheel sensors */
        sim_metrics_t m, d;
        CHECK(sim_run(SIM_SC_SLOPE, SIM_SRC_FUSED, &o, &m) == 0);
        o.speed_model = -1;
        CHECK(sim_run(SIM_SC_SLOPE, SIM_SRC_FUSED, &o, &d) == 0);
        common_safety(SIM_SC_SLOPE, SIM_SRC_FUSED, &m);
        printf("slope seed %u: FORCE_SLOPE %.2f m (vmax %.2f m/s), default FORCE %.2f m (vmax %.2f m/s)\n",
               (unsigned)seed, m.distance_m, m.max_speed, d.distance_m, d.max_speed);
        CHECK(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING);
        CHECK_MSG(m.distance_m <= 1.5, "rolled %.2f m", m.distance_m);
    }
}

/* Slope with the wheel odometry (hall sensors, the default board): holds
 * within 1.0 m and ends slower than 0.3 m/s, the speed loop on the measured
 * speed all the time; the same run without odometry (FORCE model) rolls
 * away beyond both bounds. */
static void t_slope_odometry(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        sim_options_t o;
        sim_options_default(&o);
        o.seed = seed;
        sim_metrics_t m, d;
        CHECK(sim_run(SIM_SC_SLOPE, SIM_SRC_FUSED, &o, &m) == 0);
        o.no_odometry = 1;
        CHECK(sim_run(SIM_SC_SLOPE, SIM_SRC_FUSED, &o, &d) == 0);
        common_safety(SIM_SC_SLOPE, SIM_SRC_FUSED, &m);
        common_safety(SIM_SC_SLOPE, SIM_SRC_FUSED, &d);
        printf("slope seed %u: odometry %.3f m, final %.3f m/s (vmax %.3f, measured %.1f %% of the steps); "
               "no odometry %.3f m, final %.3f m/s\n",
               (unsigned)seed, m.distance_m, m.final_speed, m.max_speed, 100.0 * m.measured_frac, d.distance_m,
               d.final_speed);
        CHECK(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING && !m.fallen);
        CHECK_MSG(m.distance_m < 1.0, "odometry: rolled %.3f m", m.distance_m);
        CHECK_MSG(m.final_speed < 0.3, "odometry: final speed %.3f m/s", m.final_speed);
        CHECK_MSG(m.measured_frac > 0.99 && m.odo_valid_end && m.odo_rejects == 0u && m.odo_fallbacks == 0u,
                  "odometry not used: %.3f, rejects %u, fallbacks %u", m.measured_frac, m.odo_rejects, m.odo_fallbacks);
        CHECK_MSG(d.distance_m > 1.0 && d.final_speed > 0.3, "no odometry: %.3f m, %.3f m/s", d.distance_m,
                  d.final_speed);
        CHECK(d.measured_frac == 0.0);
    }
}

/* Odometry failing in the middle of the slope run (NaN, frozen driver,
 * over-range + tick jump, read error): the firmware falls back to the
 * model (counted), keeps balancing, never a non-finite motor command. */
static void t_odo_fault(void)
{
    static const char *const names[SIM_ODO_COUNT] = {"ok", "nan", "stuck", "range", "error"};
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        for (int f = SIM_ODO_NAN; f < SIM_ODO_COUNT; f++) {
            const int scs[2] = {SIM_SC_SLOPE, SIM_SC_PUSH};
            for (int i = 0; i < 2; i++) {
                sim_options_t o;
                sim_options_default(&o);
                o.seed = seed;
                o.odo_fault = f;
                o.odo_fault_s = 4.0;
                sim_metrics_t m;
                CHECK(sim_run(scs[i], SIM_SRC_FUSED, &o, &m) == 0);
                common_safety(scs[i], SIM_SRC_FUSED, &m);
                printf("%s seed %u, odometry %s from 4 s: measured %.1f %%, rejects %u, fallbacks %u, dist %.2f m, "
                       "max|pitch| %.2f deg, stop %s\n",
                       sim_scenario_name(scs[i]), (unsigned)seed, names[f], 100.0 * m.measured_frac, m.odo_rejects,
                       m.odo_fallbacks, m.distance_m, m.max_pitch_deg, ctl_sup_reason_name((unsigned)m.stop_reason));
                CHECK_MSG(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING && !m.fallen, "%s/%s: stopped",
                          sim_scenario_name(scs[i]), names[f]);
                CHECK(m.max_pitch_deg < 10.0);
                CHECK_MSG(!m.odo_valid_end && m.odo_fallbacks == 1u, "%s: valid at the end %d, fallbacks %u", names[f],
                          m.odo_valid_end, m.odo_fallbacks);
                CHECK(m.measured_frac > 0.3 && m.measured_frac < 0.9); /* measured until the fault only */
                if (f == SIM_ODO_STUCK) {
                    CHECK(m.odo_rejects == 0u); /* stale, not refused */
                } else {
                    CHECK(m.odo_rejects > 100u);
                }
            }
        }
    }
}

/* The model-only path (no wheel sensors) still meets the lean and push
 * targets and balances in every scenario. */
static void t_no_odometry(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        for (int sc = 0; sc < SIM_SC_COUNT; sc++) {
            sim_options_t o;
            sim_options_default(&o);
            o.seed = seed;
            o.no_odometry = 1;
            sim_metrics_t m;
            CHECK(sim_run(sc, SIM_SRC_FUSED, &o, &m) == 0);
            common_safety(sc, SIM_SRC_FUSED, &m);
            CHECK(m.measured_frac == 0.0 && m.odo_rejects == 0u);
            if (m.expect_stop) {
                CHECK(m.t_stop >= 0.0 && m.final_state != CTL_SUP_BALANCING);
                continue;
            }
            CHECK_MSG(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING && !m.fallen, "%s: stopped",
                      sim_scenario_name(sc));
            if (sc == SIM_SC_LEAN) {
                printf("no odometry, lean seed %u: settle %.3f s, overshoot %.1f %% / %.1f %%\n", (unsigned)seed,
                       m.settle_s, m.overshoot_pct, m.overshoot_cmd_pct);
                CHECK(m.settle_s >= 0.0 && m.settle_s <= 1.0);
                CHECK(m.overshoot_pct >= 0.0 && m.overshoot_pct <= 30.0);
                CHECK(m.overshoot_cmd_pct >= 0.0 && m.overshoot_cmd_pct <= 30.0);
            }
            if (sc == SIM_SC_PUSH) {
                printf("no odometry, push seed %u: max|pitch| %.2f deg, upright after %.3f s\n", (unsigned)seed,
                       m.max_pitch_deg, m.settle_s);
                CHECK(m.max_pitch_deg <= 10.0 && m.settle_s >= 0.0 && m.settle_s <= 1.5);
            }
        }
    }
}

/* Steering: a yaw-rate command is followed while balancing. */
static void t_turn(void)
{
    for (uint64_t seed = 1; seed <= NSEEDS; seed++) {
        sim_metrics_t m;
        if (run(SIM_SC_TURN, SIM_SRC_FUSED, seed, &m)) continue;
        common_safety(SIM_SC_TURN, SIM_SRC_FUSED, &m);
        printf("turn seed %u: mean yaw rate %.3f rad/s (command 1.0), max|pitch| %.2f deg\n", (unsigned)seed,
               m.yaw_rate_mean, m.max_pitch_deg);
        CHECK(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING);
        CHECK_MSG(fabs(m.yaw_rate_mean - 1.0) <= 0.15, "yaw rate %.3f", m.yaw_rate_mean);
    }
}

/* Issue 12's closed-loop target, the README's claim: over 120 s with the
 * fused pitch in the loop, the fusion's pitch error (minus the true pitch)
 * is <= 0.3 deg RMS and <= 1 deg at most in every balancing scenario
 * (seeds 1, 2; the firmware calibrated from a simulated still recording,
 * nothing from the truth). */
#define PERR_RMS_MAX_DEG 0.3
#define PERR_MAX_DEG     1.0
static void t_pitch_error(void)
{
    for (uint64_t seed = 1; seed <= 2; seed++) {
        for (int sc = 0; sc < SIM_SC_COUNT; sc++) {
            if (sim_scenario_expect_stop(sc)) continue;
            sim_options_t o;
            sim_options_default(&o);
            o.seed = seed;
            o.duration_s = 120.0;
            sim_metrics_t m;
            int rc = sim_run(sc, SIM_SRC_FUSED, &o, &m);
            CHECK_MSG(rc == 0, "%s seed %u: sim_run %d", sim_scenario_name(sc), (unsigned)seed, rc);
            if (rc != 0) continue;
            printf("%-14s seed %u, 120 s: pitch error RMS %.3f deg, max %.3f deg\n", sim_scenario_name(sc),
                   (unsigned)seed, m.pitch_err_rms_deg, m.pitch_err_max_deg);
            CHECK_MSG(m.t_stop < 0.0 && m.final_state == CTL_SUP_BALANCING, "%s: stopped (%s)", sim_scenario_name(sc),
                      ctl_sup_reason_name((unsigned)m.stop_reason));
            /* measured (an estimate is never exact) and consistent */
            CHECK(m.pitch_err_rms_deg > 0.0 && m.pitch_err_rms_deg <= m.pitch_err_max_deg);
            CHECK_MSG(m.pitch_err_rms_deg <= PERR_RMS_MAX_DEG, "%s seed %u: pitch error RMS %.3f deg > %.1f",
                      sim_scenario_name(sc), (unsigned)seed, m.pitch_err_rms_deg, PERR_RMS_MAX_DEG);
            CHECK_MSG(m.pitch_err_max_deg <= PERR_MAX_DEG, "%s seed %u: pitch error max %.3f deg > %.1f",
                      sim_scenario_name(sc), (unsigned)seed, m.pitch_err_max_deg, PERR_MAX_DEG);
        }
    }
}

int main(int argc, char **argv)
{
    const char *mode = argc > 1 ? argv[1] : "";
    if (!strcmp(mode, "balance"))
        t_balance();
    else if (!strcmp(mode, "ratio"))
        t_ratio();
    else if (!strcmp(mode, "baselines"))
        t_baselines();
    else if (!strcmp(mode, "lean"))
        t_lean();
    else if (!strcmp(mode, "push"))
        t_push();
    else if (!strcmp(mode, "nan"))
        t_nan();
    else if (!strcmp(mode, "pickup"))
        t_pickup();
    else if (!strcmp(mode, "turn"))
        t_turn();
    else if (!strcmp(mode, "slope_hold"))
        t_slope_hold();
    else if (!strcmp(mode, "slope_odometry"))
        t_slope_odometry();
    else if (!strcmp(mode, "odo_fault"))
        t_odo_fault();
    else if (!strcmp(mode, "no_odometry"))
        t_no_odometry();
    else if (!strcmp(mode, "pitch_error"))
        t_pitch_error();
    else {
        fprintf(stderr, "usage: test_sim balance|ratio|baselines|lean|push|nan|pickup|turn|slope_hold|"
                        "slope_odometry|odo_fault|no_odometry|pitch_error\n");
        return 2;
    }
    CHECK_DONE();
}
