// SPDX-License-Identifier: MIT
// smrc_arx: the firmware's y/u form of law (18) equals (18) written out literally, term by
// term, from NOTES.md (in double, on the same measured y, reference r and applied u history),
// on the paper's PMSLM model; the law rejects a periodic disturbance; d_meas measures d.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <vector>

#include "servo/smrc_arx.h"
#include "unit_util.hpp"

namespace
{

constexpr int kN = 400; // 0.25 Hz at Ts = 0.01 s
constexpr double kPi = 3.14159265358979323846;

// Section 5: identified model, c^T = [-0.5, 1], rho = 0.4, and case 2's eps = delta = 0.1.
smrc_arx_config_t paper_config(int32_t period, float dstar)
{
    smrc_arx_config_t cfg{};
    cfg.a1 = -0.8699f;
    cfg.a2 = -0.1301f;
    cfg.b1 = 0.5099f;
    cfg.b2 = 0.1952f;
    cfg.c1 = -0.5f;
    cfg.c2 = 1.0f;
    cfg.gains.law = {0.4f, 0.1f, 0.1f};
    cfg.gains.dstar = dstar;
    cfg.gains.period_n = period;
    return cfg;
}

// The paper's xi (5.1): period-N sine plus a +-0.1 square wave that flips every period.
double paper_xi(int k)
{
    const double sq = 0.7 * ((k % 20 - 9.5 > 0.0) ? 1.0 : -1.0) + 0.3;
    const int flips = k / 20 + k / 400;
    return 2.0 * std::sin(2.0 * k * kPi / kN) + 0.1 * ((flips % 2 == 0) ? 1.0 : -1.0) * sq;
}

double periodic_xi(int k)
{
    return 2.0 * std::sin(2.0 * k * kPi / kN);
}

double sine_ref(int k)
{
    return 20.0 * std::sin(2.0 * kPi * k / kN);
}

// Sine until k = 900, then an offset ramp: nothing repeats after the change.
double changing_ref(int k)
{
    return (k < 900) ? sine_ref(k) : sine_ref(k) + 5.0 + 0.01 * (k - 900);
}

// What the law saw and did, tick by tick, as doubles of the float values.
struct History {
    std::vector<double> y, r, u; // y[k], r[k] (one ahead: r[k+1] is known at k), applied u[k]
    std::vector<double> u_fw;    // firmware's u[k]
    std::vector<double> mag;     // size of the firmware form's terms at k (rounding budget)
    std::vector<int32_t> lag;
    std::vector<double> d_meas; // firmware d_meas after the compute at k (NaN: none)
    std::vector<int32_t> d_meas_lag;
    std::vector<double> s, e; // firmware s[k], e2[k]
};

// Sum of the magnitudes of the terms the firmware form adds at tick k (see smrc_arx.h):
// u[k-L], (c2 b1)^-1 (T(s) - c1 e2) with s from four inputs of size |y|, |r|, and b1^-1 times
// r[k+1], y[k+1-L], a1 (y[k], y[k-L]), a2 (y[k-1], y[k-1-L]), b2 (u[k-1], u[k-1-L]).
double term_size(const smrc_arx_config_t &c, const History &h, size_t k, size_t lag)
{
    const auto ab = [](double v) { return std::fabs(v); };
    const double s_in =
        ab(c.c1) * (ab(h.y[k - 1]) + ab(h.r[k - 1])) + ab(c.c2) * (ab(h.y[k]) + ab(h.r[k]));
    const double ff = ab(h.r[k + 1]) + ab(h.y[k + 1 - lag]) +
                      ab(c.a1) * (ab(h.y[k]) + ab(h.y[k - lag])) +
                      ab(c.a2) * (ab(h.y[k - 1]) + ab(h.y[k - 1 - lag])) +
                      ab(c.b2) * (ab(h.u[k - 1]) + ab(h.u[k - 1 - lag]));
    return ab(h.u[k - lag]) + 2.0 * s_in / ab(c.c2 * c.b1) + ff / ab(c.b1);
}

// Law (18) exactly as NOTES.md writes it, in double, with lag L (N, or 1 for SMC (16) + FF):
// u[k] = u[k-L] + (c^T b)^-1 [ (1-rho) s[k] - eps s[k]/(|s[k]|+delta) - s[k+1-L]
//        - c^T A (e[k] - e[k-L]) - d* ]
//      + (1/b1) [ -b2 (u[k-1] - u[k-L-1]) + a2 (r[k-1] - r[k-L-1]) + a1 (r[k] - r[k-L])
//        + (r[k+1] - r[k-L+1]) ],
// A = [[0, 1], [-a2, -a1]], b = [0, b1], c = [c1, c2], e[k] = [y[k-1]-r[k-1], y[k]-r[k]].
double law18(const smrc_arx_config_t &cfg, const History &h, size_t k, size_t lag, double dstar)
{
    const double a1 = cfg.a1, a2 = cfg.a2, b1 = cfg.b1, b2 = cfg.b2, c1 = cfg.c1, c2 = cfg.c2;
    const double rho = cfg.gains.law.rho, eps = cfg.gains.law.eps, delta = cfg.gains.law.delta;
    const auto e1 = [&](size_t j) { return h.y[j - 1] - h.r[j - 1]; };
    const auto e2 = [&](size_t j) { return h.y[j] - h.r[j]; };
    const auto s = [&](size_t j) { return c1 * e1(j) + c2 * e2(j); };
    // c^T A = [c1 * 0 + c2 * (-a2), c1 * 1 + c2 * (-a1)]; c^T b = c1 * 0 + c2 * b1.
    const double ca1 = -c2 * a2;
    const double ca2 = c1 - c2 * a1;
    const double cb = c2 * b1;
    const double sk = s(k);
    const double reaching = (1.0 - rho) * sk - eps * sk / (std::fabs(sk) + delta);
    const double ca_de = ca1 * (e1(k) - e1(k - lag)) + ca2 * (e2(k) - e2(k - lag));
    const double smrc = (reaching - s(k + 1 - lag) - ca_de - dstar) / cb;
    const double ff =
        (-b2 * (h.u[k - 1] - h.u[k - lag - 1]) + a2 * (h.r[k - 1] - h.r[k - lag - 1]) +
         a1 * (h.r[k] - h.r[k - lag]) + (h.r[k + 1] - h.r[k - lag + 1])) /
        b1;
    return h.u[k - lag] + smrc + ff;
}

// Paper plant y[k+1] = -a1 y[k] - a2 y[k-1] + b1 u[k] + b2 u[k-1] + xi[k] in double, from rest,
// with the float law in the loop: y and r reach it as floats, its u is applied as is unless
// `clamp_at` names a tick whose command is replaced by 0 (a saturated or disabled tick).
History run(const smrc_arx_config_t &cfg, int steps, const std::function<double(int)> &ref,
            const std::function<double(int)> &xi, int clamp_at = -1)
{
    static float storage[SMRC_ARX_HIST_FLOATS(kN)];
    smrc_arx_t st;
    EXPECT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(kN)), SERVO_OK);
    History h;
    double y = 0.0, y_prev = 0.0, u_prev = 0.0;
    for (int k = 0; k < steps; ++k) {
        const float yf = static_cast<float>(y);
        const float rf = static_cast<float>(ref(k));
        const float rn = static_cast<float>(ref(k + 1));
        float u = 0.0f;
        EXPECT_EQ(smrc_arx_compute(&st, yf, rf, rn, &u), SERVO_OK) << "k " << k;
        const float applied = (k == clamp_at) ? 0.0f : u;
        smrc_arx_record(&st, yf, rf, applied);
        h.y.push_back(yf);
        if (k == 0) {
            h.r.push_back(rf);
        }
        h.r.push_back(rn);
        h.u.push_back(applied);
        h.u_fw.push_back(u);
        h.lag.push_back(st.tick.lag);
        h.d_meas.push_back(st.tick.d_meas_lag != 0 ? st.tick.d_meas : std::nan(""));
        h.d_meas_lag.push_back(st.tick.d_meas_lag);
        h.s.push_back(st.tick.s);
        h.e.push_back(st.e);
        const double y_next = -cfg.a1 * y - cfg.a2 * y_prev +
                              cfg.b1 * static_cast<double>(applied) + cfg.b2 * u_prev + xi(k);
        y_prev = y;
        y = y_next;
        u_prev = applied;
    }
    for (size_t k = 0; k < h.y.size(); ++k) {
        const size_t lag = static_cast<size_t>(h.lag[k]);
        h.mag.push_back((k >= lag + 1) ? term_size(cfg, h, k, lag) : 0.0);
    }
    return h;
}

// The firmware form adds ~16 float terms of the sizes in term_size, each rounded once (2^-24
// relative), plus the rounding of s (twice its inputs' size, counted in term_size): a first-
// order bound of 16 * 2^-24 * size. With |y|, |r| ~ 20 and b1 ~ 0.5 the size is a few hundred,
// so the tolerance is ~3e-4 absolute, ~1e-6 of the terms; (18) itself is evaluated in double.
double u_tol(const History &h, size_t k)
{
    return 16.0 * unit::kU * h.mag[k];
}

// Compares the firmware's u with (18) for k >= 2 (lag 1; k = 0, 1 use the rest-before-start
// rule) and for k >= N + 1 (lag N); returns the worst error / tolerance ratio.
double expect_matches_law18(const smrc_arx_config_t &cfg, const History &h, double dstar)
{
    const size_t big_n = static_cast<size_t>(cfg.gains.period_n);
    double worst = 0.0;
    for (size_t k = 2; k < h.u.size(); ++k) {
        const size_t lag = (k >= big_n + 1) ? big_n : 1;
        EXPECT_EQ(h.lag[k], static_cast<int32_t>(lag)) << "k " << k;
        // d* enters at lag N only; the start-up SMC of an N > 1 law takes d1* = 0 (smrc.h).
        const double ds = (lag == big_n) ? dstar : 0.0;
        const double want = law18(cfg, h, k, lag, ds);
        const double tol = u_tol(h, k);
        EXPECT_NEAR(h.u_fw[k], want, tol) << "k " << k << " lag " << lag;
        worst = std::max(worst, std::fabs(h.u_fw[k] - want) / tol);
    }
    return worst;
}

TEST(SmrcArx, EqualsLiteralLaw18OnPaperPlantWithSineReference)
{
    const smrc_arx_config_t cfg = paper_config(kN, 0.0f);
    const History h = run(cfg, 4 * kN, sine_ref, paper_xi);
    EXPECT_LT(expect_matches_law18(cfg, h, 0.0), 1.0);
}

TEST(SmrcArx, EqualsLiteralLaw18WhenReferenceStopsRepeatingMidRun)
{
    const float dstar = 0.005f; // exercises the d* term too
    const smrc_arx_config_t cfg = paper_config(kN, dstar);
    const History h = run(cfg, 4 * kN, changing_ref, paper_xi);
    EXPECT_LT(expect_matches_law18(cfg, h, dstar), 1.0);
}

TEST(SmrcArx, WithPeriodOneEqualsLiteralSmc16PlusFeedForward)
{
    const float dstar = 0.002f; // at N = 1, lag 1 is lag N: d1* applies
    const smrc_arx_config_t cfg = paper_config(1, dstar);
    const History h = run(cfg, 2 * kN, changing_ref, paper_xi);
    EXPECT_LT(expect_matches_law18(cfg, h, dstar), 1.0);
}

// The identity also holds across a tick whose command was replaced (clamped / disabled):
// the ring stores what was applied, and (18) is written on the applied history.
TEST(SmrcArx, EqualsLiteralLaw18AfterAClampedTick)
{
    const smrc_arx_config_t cfg = paper_config(kN, 0.0f);
    const History h = run(cfg, 3 * kN, sine_ref, paper_xi, kN + 37);
    ASSERT_NE(h.u[kN + 37], h.u_fw[kN + 37]);
    EXPECT_LT(expect_matches_law18(cfg, h, 0.0), 1.0);
}

// xi = 2 sin(2 pi k/N) repeats exactly: from the second period on d[k] = 0 and s follows the
// reaching law to 0 (slope (1-rho) - eps/delta = -0.4 at 0); on the surface e[k] = 0.5 e[k-1].
// Float noise: y ~ 20 is quantised to 2^-24 * 32 ~ 2e-6, far below 1e-3.
TEST(SmrcArx, PeriodicDisturbanceDrivesSlidingVariableAndErrorBelow1e3)
{
    const smrc_arx_config_t cfg = paper_config(kN, 0.0f);
    const History h = run(cfg, 6 * kN, sine_ref, periodic_xi);
    double first_period = 0.0;
    for (size_t k = 0; k < static_cast<size_t>(kN); ++k) {
        first_period = std::max(first_period, std::fabs(h.s[k]));
    }
    EXPECT_GT(first_period, 1e-2); // the start-up SMC does see d1 = xi[k] - xi[k-1] ~ 0.03
    for (size_t k = 3 * kN; k < h.s.size(); ++k) {
        ASSERT_LT(std::fabs(h.s[k]), 1e-3) << "k " << k;
        ASSERT_LT(std::fabs(h.e[k]), 1e-3) << "k " << k;
    }
}

// d_meas at tick k is s[k] - target[k-1] = d[k-1] = c^T b (w[k-1] - w[k-1-N]) with w = xi/b1:
// c2 (xi[k-1] - xi[k-1-N]). With the paper's xi the alternating square wave gives |d| up to
// 0.2, the "doubling" NOTES.md describes. Tolerance: s[k] and target[k-1] each carry the
// rounding of s's inputs (4 * 2^-24 * their size), and u[k-1]'s rounding error (u_tol) moves
// s[k] by c2 b1 times it.
TEST(SmrcArx, MeasuredDisturbanceIsC2TimesXiChangeOverOnePeriod)
{
    const smrc_arx_config_t cfg = paper_config(kN, 0.0f);
    const History h = run(cfg, 4 * kN, sine_ref, paper_xi);
    int checked = 0;
    double d_max = 0.0;
    for (size_t k = kN + 2; k < h.y.size(); ++k) {
        ASSERT_EQ(h.d_meas_lag[k], kN) << "k " << k;
        const double want =
            cfg.c2 * (paper_xi(static_cast<int>(k) - 1) - paper_xi(static_cast<int>(k) - 1 - kN));
        const double s_size = std::fabs(cfg.c1) * (std::fabs(h.y[k - 1]) + std::fabs(h.r[k - 1])) +
                              std::fabs(cfg.c2) * (std::fabs(h.y[k]) + std::fabs(h.r[k]));
        const double tol = 8.0 * unit::kU * s_size + std::fabs(cfg.c2 * cfg.b1) * u_tol(h, k - 1);
        ASSERT_NEAR(h.d_meas[k], want, tol) << "k " << k;
        d_max = std::max(d_max, std::fabs(want));
        ++checked;
    }
    EXPECT_EQ(checked, 3 * kN - 2);
    EXPECT_NEAR(d_max, 0.2, 1e-9); // 2 x the square wave's 0.1 amplitude
}

// A tick whose applied u differs from the law's gives no d measurement on the next compute.
TEST(SmrcArx, NoDisturbanceMeasurementAfterAClampedTick)
{
    const smrc_arx_config_t cfg = paper_config(kN, 0.0f);
    const int clamp_at = kN + 10;
    const History h = run(cfg, kN + 20, sine_ref, paper_xi, clamp_at);
    EXPECT_EQ(h.d_meas_lag[clamp_at], kN);
    EXPECT_EQ(h.d_meas_lag[clamp_at + 1], 0);
    EXPECT_EQ(h.d_meas_lag[clamp_at + 2], kN);
}

TEST(SmrcArx, RefusesBadConfigAndNonFiniteInputsWithoutChangingState)
{
    static float storage[SMRC_ARX_HIST_FLOATS(8)];
    smrc_arx_config_t cfg = paper_config(8, 0.0f);
    smrc_arx_t st = unit::sentinel<smrc_arx_t>();
    cfg.b1 = 0.0f;
    EXPECT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(8)), SERVO_E_CB_ZERO);
    cfg = paper_config(8, 0.0f);
    cfg.c2 = 0.0f;
    EXPECT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(8)), SERVO_E_CB_ZERO);
    cfg = paper_config(9, 0.0f); // N + 1 samples are needed: 9 does not fit
    EXPECT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(8)), SERVO_E_N_RANGE);
    cfg = paper_config(8, 0.0f);
    cfg.a2 = std::nanf("");
    EXPECT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(8)), SERVO_E_NOT_FINITE);
    EXPECT_TRUE(unit::same_bytes(st, unit::sentinel<smrc_arx_t>()));

    cfg = paper_config(8, 0.0f);
    ASSERT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(8)), SERVO_OK);
    float u = 0.0f;
    ASSERT_EQ(smrc_arx_compute(&st, 1.0f, 0.5f, 0.6f, &u), SERVO_OK);
    smrc_arx_record(&st, 1.0f, 0.5f, u);
    const smrc_arx_t before = st;
    float out = 42.0f;
    EXPECT_EQ(smrc_arx_compute(&st, std::nanf(""), 0.5f, 0.6f, &out), SERVO_E_NOT_FINITE);
    EXPECT_EQ(smrc_arx_compute(&st, 1.0f, INFINITY, 0.6f, &out), SERVO_E_NOT_FINITE);
    EXPECT_EQ(smrc_arx_compute(&st, 1.0f, 0.5f, -INFINITY, &out), SERVO_E_NOT_FINITE);
    EXPECT_EQ(out, 42.0f);
    cfg.gains.law.rho = 2.0f;
    EXPECT_EQ(smrc_arx_configure(&st, &cfg), SERVO_E_RHO_RANGE);
    EXPECT_TRUE(unit::same_bytes(st, before));
}

TEST(SmrcArx, ConfigureKeepsHistoryForSamePeriodAndClearsItForNewPeriod)
{
    static float storage[SMRC_ARX_HIST_FLOATS(8)];
    smrc_arx_config_t cfg = paper_config(8, 0.0f);
    smrc_arx_t st;
    ASSERT_EQ(smrc_arx_init(&st, &cfg, storage, SMRC_ARX_HIST_FLOATS(8)), SERVO_OK);
    for (int k = 0; k < 5; ++k) {
        smrc_arx_record(&st, 0.1f * static_cast<float>(k), 0.0f, 0.0f);
    }
    cfg.gains.law.eps = 0.02f;
    ASSERT_EQ(smrc_arx_configure(&st, &cfg), SERVO_OK);
    EXPECT_EQ(smrc_arx_history(&st), 5);
    cfg.gains.period_n = 4;
    ASSERT_EQ(smrc_arx_configure(&st, &cfg), SERVO_OK);
    EXPECT_EQ(smrc_arx_history(&st), 0);
}


// Issue 19: smrc_arx_seed is smrc_arx_reset, smrc_arx_record of the source's samples of delays 2
// and 1 (those it holds) with its r[k-1], and smrc_arx_mark: the same state field for field and
// the same ring slots, for sources holding 0, 1, 2 and many samples, into rings of both lengths
// the drive uses (the SMC's, 2 samples, and a tracking ring), over a stale destination.
TEST(SmrcArxSeed, IsTheResetTheTwoRecordsAndTheMark)
{
    for (const int32_t dst_n : {1, 7}) {
        for (const int32_t src_n : {1, 7}) {
            for (const int held : {0, 1, 2, 5, 30}) {
                static float src_store[SMRC_ARX_HIST_FLOATS(8)];
                static float a_store[SMRC_ARX_HIST_FLOATS(8)];
                static float b_store[SMRC_ARX_HIST_FLOATS(8)];
                smrc_arx_t src{};
                smrc_arx_t a{};
                smrc_arx_t b{};
                smrc_arx_config_t cs = paper_config(src_n, 0.0f);
                smrc_arx_config_t cd = paper_config(dst_n, 0.0f);
                ASSERT_EQ(smrc_arx_init(&src, &cs, src_store, SMRC_ARX_HIST_FLOATS(8)), SERVO_OK);
                ASSERT_EQ(smrc_arx_init(&a, &cd, a_store, SMRC_ARX_HIST_FLOATS(8)), SERVO_OK);
                ASSERT_EQ(smrc_arx_init(&b, &cd, b_store, SMRC_ARX_HIST_FLOATS(8)), SERVO_OK);
                for (int k = 0; k < held; ++k) {
                    const float y = 0.01f * (float)(k * k % 17) - 0.05f;
                    smrc_arx_record(&src, y, 0.002f * (float)k, 0.3f - 0.07f * (float)k);
                }
                for (int k = 0; k < 11; ++k) { // stale history and tick state in both destinations
                    float u = 0.0f;
                    (void)smrc_arx_compute(&a, 0.1f * (float)k, 0.0f, 0.0f, &u);
                    smrc_arx_record(&a, 0.1f * (float)k, 0.0f, u);
                    (void)smrc_arx_compute(&b, 0.1f * (float)k, 0.0f, 0.0f, &u);
                    smrc_arx_record(&b, 0.1f * (float)k, 0.0f, u);
                }
                float u = 0.0f;
                (void)smrc_arx_compute(&a, 1.0f, 0.5f, 0.5f, &u); // computed, not recorded
                (void)smrc_arx_compute(&b, 1.0f, 0.5f, 0.5f, &u);
                smrc_arx_reset(&a);
                for (int32_t d = std::min(held, 2); d >= 1; --d) {
                    const float *x = delay_line_at(&src.hist, d);
                    ASSERT_NE(x, nullptr);
                    smrc_arx_record(&a, x[0], src.r_prev, x[1]);
                }
                smrc_arx_mark(&a);
                smrc_arx_seed(&b, &src);
                SCOPED_TRACE(testing::Message() << "dst N " << dst_n << ", src N " << src_n << ", held " << held);
                EXPECT_EQ(a.hist.head, b.hist.head);
                EXPECT_EQ(a.hist.count, b.hist.count);
                EXPECT_EQ(a.fresh, b.fresh);
                EXPECT_EQ(std::memcmp(&a.r_prev, &b.r_prev, sizeof(float)), 0);
                EXPECT_EQ(std::memcmp(&a.e, &b.e, sizeof(float)), 0);
                EXPECT_EQ(std::memcmp(&a.tick, &b.tick, sizeof a.tick), 0);
                for (int32_t d = 1; d <= a.hist.count; ++d) {
                    EXPECT_EQ(std::memcmp(delay_line_at(&a.hist, d), delay_line_at(&b.hist, d), 2 * sizeof(float)), 0) << d;
                }
                // and the next step is the same
                float ua = 0.0f;
                float ub = 0.0f;
                ASSERT_EQ(smrc_arx_compute(&a, 0.2f, 0.1f, 0.12f, &ua), SERVO_OK);
                ASSERT_EQ(smrc_arx_compute(&b, 0.2f, 0.1f, 0.12f, &ub), SERVO_OK);
                EXPECT_EQ(std::memcmp(&ua, &ub, sizeof ua), 0);
            }
        }
    }
}

} // namespace
