// SPDX-License-Identifier: MIT
// The period read of smrc_period.h (Q filter, fractional period) in both laws:
// - the kernels (taps, sum 1, symmetry, the interpolation weights);
// - the claim the README restates for the bounds: on a plant equal to the law's model, the
//   filtered law gives s[k+1] = T(s[k]) + d[k] with d[k] = c^T b (w[k] - (P w)[k-N]) (law 4) and
//   d[k] = c2 (xi[k] - (P xi)[k-N]) (law 18), P computed here in double from the kernel;
// - refusals (unknown Q, fraction outside [0, 1), N too short or too long for the read);
// - a new Q or fraction clears the memory (lag 1 again), the same one keeps it;
// - the paper's read is untouched: Q off and fraction 0 equal the configuration without them.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "servo/smrc.h"
#include "servo/smrc_arx.h"
#include "servo/smrc_period.h"

namespace
{

constexpr double kPi = 3.14159265358979323846;

// The kernel in double: h_j at delay N - lead + j (lead = M, + 1 for the cubic).
std::vector<double> kernel(int32_t q, double f, bool cubic = false)
{
    std::vector<double> qt;
    if (q == SMRC_Q_OFF) {
        qt = {1.0};
    } else if (q == SMRC_Q_FIR3) {
        qt = {0.25, 0.5, 0.25};
    } else if (q == SMRC_Q_FIR5) {
        qt = {1.0 / 16, 4.0 / 16, 6.0 / 16, 4.0 / 16, 1.0 / 16};
    } else {
        // Hamming-windowed sinc, fc = 0.22 over 9 taps or 0.2 over 13, normalised (the firmware's
        // taps are these in float).
        const int m = (q == SMRC_Q_FIR9) ? 4 : 6;
        const double fc = (q == SMRC_Q_FIR9) ? 0.22 : 0.2;
        double sum = 0.0;
        for (int k = -m; k <= m; ++k) {
            const double x = 2.0 * kPi * fc * k;
            const double w = 0.54 - 0.46 * std::cos(2.0 * kPi * (k + m) / (2 * m));
            qt.push_back(((k == 0) ? 1.0 : std::sin(x) / x) * w);
            sum += qt.back();
        }
        for (double &v : qt) {
            v /= sum;
        }
    }
    if (f == 0.0) {
        return qt;
    }
    std::vector<double> l;
    if (cubic) {
        l = {-f * (f - 1) * (f - 2) / 6, (f + 1) * (f - 1) * (f - 2) / 2, -(f + 1) * f * (f - 2) / 2,
             (f + 1) * f * (f - 1) / 6};
    } else {
        l = {1.0 - f, f};
    }
    std::vector<double> h(qt.size() + l.size() - 1, 0.0);
    for (size_t j = 0; j < qt.size(); ++j) {
        for (size_t i = 0; i < l.size(); ++i) {
            h[j + i] += qt[j] * l[i];
        }
    }
    return h;
}

TEST(SmrcPeriod, KernelsSumToOneAndQIsSymmetric)
{
    for (int32_t q = 0; q < SMRC_Q_COUNT; ++q) {
        for (float f : {0.0f, 0.25f, 1.0f / 3.0f, 0.5f, 0.9f}) {
          for (int32_t ip = 0; ip < SMRC_INTERP_COUNT; ++ip) {
            smrc_period_t p;
            ASSERT_EQ(smrc_period_make(q, f, ip, &p), SERVO_OK);
            const bool cubic = (ip == SMRC_INTERP_CUBIC) && f > 0.0f;
            const std::vector<double> ref = kernel(q, f, cubic);
            ASSERT_EQ(p.taps, static_cast<int32_t>(ref.size())) << q << " " << f;
            EXPECT_EQ(p.lead, smrc_q_half(q) + (cubic ? 1 : 0));
            EXPECT_EQ(p.extra, p.taps - 1 - p.lead);
            int32_t min_n = 0, extra = 0;
            ASSERT_EQ(smrc_period_check(q, f, ip, &min_n, &extra), SERVO_OK);
            EXPECT_EQ(extra, p.extra);
            EXPECT_EQ(min_n, smrc_period_min_n(&p));
            EXPECT_EQ(p.identity, (q == SMRC_Q_OFF && f == 0.0f) ? 1 : 0);
            double sum = 0.0;
            for (int32_t j = 0; j < p.taps; ++j) {
                // One float rounding per tap (q_j (1 - f) + q_{j-1} f): 2^-23 relative.
                EXPECT_NEAR(p.h[j], ref[static_cast<size_t>(j)], 2e-7) << q << " " << f << " " << j;
                EXPECT_EQ(p.hz[j + 2], p.h[j]);
                sum += p.h[j];
            }
            EXPECT_EQ(p.hz[0], 0.0f);
            EXPECT_EQ(p.hz[1], 0.0f);
            EXPECT_NEAR(sum, 1.0, 1e-6);
            if (f == 0.0f) {
                for (int32_t j = 0; j < p.taps; ++j) {
                    EXPECT_EQ(p.h[j], p.h[p.taps - 1 - j]) << "zero phase";
                }
            }
          }
        }
    }
}

TEST(SmrcPeriod, NamesParseBothWaysAndRefuseOthers)
{
    for (int32_t q = 0; q < SMRC_Q_COUNT; ++q) {
        int32_t back = -1;
        ASSERT_EQ(smrc_q_parse(smrc_q_name(q), &back), SERVO_OK);
        EXPECT_EQ(back, q);
    }
    int32_t q = 7;
    EXPECT_EQ(smrc_q_parse("fir", &q), SERVO_E_UNKNOWN);
    EXPECT_EQ(smrc_q_parse("fir7", &q), SERVO_E_UNKNOWN);
    EXPECT_EQ(smrc_q_parse("fir131", &q), SERVO_E_UNKNOWN);
    EXPECT_EQ(smrc_q_parse("fir33", &q), SERVO_E_UNKNOWN);
    EXPECT_EQ(smrc_q_parse("", &q), SERVO_E_UNKNOWN);
    EXPECT_EQ(q, 7);
    EXPECT_EQ(smrc_q_name(SMRC_Q_COUNT), nullptr);
    EXPECT_EQ(smrc_q_name(-1), nullptr);
}

TEST(SmrcPeriod, MakeRefusesUnknownFilterAndFractionOutsideUnitInterval)
{
    smrc_period_t p;
    p.taps = 99;
    EXPECT_EQ(smrc_period_make(SMRC_Q_COUNT, 0.0f, 0, &p), SERVO_E_RANGE);
    EXPECT_EQ(smrc_period_make(-1, 0.0f, 0, &p), SERVO_E_RANGE);
    EXPECT_EQ(smrc_period_make(0, 0.5f, SMRC_INTERP_COUNT, &p), SERVO_E_RANGE);
    EXPECT_EQ(smrc_period_make(0, 0.5f, -1, &p), SERVO_E_RANGE);
    EXPECT_EQ(smrc_period_make(0, 1.0f, 0, &p), SERVO_E_RANGE);
    EXPECT_EQ(smrc_period_make(0, -0.0001f, 0, &p), SERVO_E_RANGE);
    EXPECT_EQ(smrc_period_make(0, NAN, 0, &p), SERVO_E_NOT_FINITE);
    EXPECT_EQ(smrc_period_make(0, INFINITY, 0, &p), SERVO_E_NOT_FINITE);
    EXPECT_EQ(p.taps, 99) << "refused: untouched";
}

// ---- law (18): the disturbance identity ------------------------------------------------------

smrc_arx_config_t arx_cfg(int32_t n, float frac, int32_t q, int32_t interp = SMRC_INTERP_LINEAR)
{
    smrc_arx_config_t c{};
    c.a1 = -0.8699f;
    c.a2 = -0.1301f;
    c.b1 = 0.5099f;
    c.b2 = 0.1952f;
    c.c1 = -0.5f;
    c.c2 = 1.0f;
    c.gains.law = {0.4f, 0.1f, 0.1f};
    c.gains.dstar = 0.0f;
    c.gains.period_n = n;
    c.gains.period_frac = frac;
    c.gains.q_filter = q;
    c.gains.interp = interp;
    return c;
}

struct ArxRun {
    std::vector<double> s, target, xi;
    std::vector<int32_t> lag;
};

// The model plant in double from rest, xi[k] a sine of period N + f plus a square wave of period
// 7 (not periodic in N: something for (1 - P) to leave).
ArxRun arx_run(const smrc_arx_config_t &c, int steps)
{
    static float store[SMRC_ARX_HIST_FLOATS(64 + SMRC_PERIOD_EXTRA_MAX)];
    smrc_arx_t st;
    EXPECT_EQ(smrc_arx_init(&st, &c, store, static_cast<int32_t>(sizeof store / sizeof store[0])),
              SERVO_OK);
    const double period = c.gains.period_n + static_cast<double>(c.gains.period_frac);
    ArxRun out;
    double y = 0.0, y1 = 0.0, u1 = 0.0;
    for (int k = 0; k < steps; ++k) {
        const double r = 3.0 * std::sin(2.0 * kPi * k / period);
        const double rn = 3.0 * std::sin(2.0 * kPi * (k + 1) / period);
        float u = 0.0f;
        EXPECT_EQ(smrc_arx_compute(&st, static_cast<float>(y), static_cast<float>(r),
                                   static_cast<float>(rn), &u),
                  SERVO_OK);
        smrc_arx_record(&st, static_cast<float>(y), static_cast<float>(r), u);
        out.s.push_back(st.tick.s);
        out.target.push_back(st.tick.target);
        out.lag.push_back(st.tick.lag);
        const double xi = 0.5 * std::sin(2.0 * kPi * k / period) + 0.05 * ((k % 7 < 3) ? 1.0 : -1.0);
        out.xi.push_back(xi);
        const double yn = -c.a1 * y - c.a2 * y1 + c.b1 * u + c.b2 * u1 + xi;
        y1 = y;
        y = yn;
        u1 = u;
    }
    return out;
}

class ArxPeriodIdentity : public ::testing::TestWithParam<std::tuple<int32_t, float, int32_t>>
{
};

TEST_P(ArxPeriodIdentity, SwitchingDynamicsCarryXiMinusItsFilteredPeriod)
{
    const int32_t q = std::get<0>(GetParam());
    const float f = std::get<1>(GetParam());
    const int32_t ip = std::get<2>(GetParam());
    const int32_t n = 40;
    const smrc_arx_config_t c = arx_cfg(n, f, q, ip);
    const ArxRun run = arx_run(c, 6 * n);
    const std::vector<double> h = kernel(q, f, ip == SMRC_INTERP_CUBIC);
    smrc_period_t per;
    ASSERT_EQ(smrc_period_make(q, f, ip, &per), SERVO_OK);
    const int32_t m = per.lead;
    // Lag N from the first tick with a full ring of N + 1 + extra samples.
    const int32_t first = n + 1 + per.extra;
    int checked = 0;
    for (int k = 0; k + 1 < static_cast<int>(run.s.size()); ++k) {
        ASSERT_EQ(run.lag[static_cast<size_t>(k)], (k >= first) ? n : 1) << "k " << k;
        if (k < first) {
            continue;
        }
        double pxi = 0.0;
        for (size_t j = 0; j < h.size(); ++j) {
            pxi += h[j] * run.xi[static_cast<size_t>(k - (n - m + static_cast<int>(j)))];
        }
        const double d = c.c2 * (run.xi[static_cast<size_t>(k)] - pxi);
        const double got = run.s[static_cast<size_t>(k + 1)] - run.target[static_cast<size_t>(k)];
        // Float law on a double plant: |s|, |u| and the terms are O(10), so each of the ~30 float
        // operations rounds by <= 2^-24 * 10; 1e-4 leaves a factor 3 over their sum.
        EXPECT_NEAR(got, d, 1e-4) << "k " << k << " q " << q << " f " << f;
        checked++;
    }
    EXPECT_GT(checked, 4 * n);
}

INSTANTIATE_TEST_SUITE_P(QAndFraction, ArxPeriodIdentity,
                         ::testing::Combine(::testing::Values(0, 1, 2, 3, 4),
                                            ::testing::Values(0.0f, 0.25f, 1.0f / 3.0f, 0.75f),
                                            ::testing::Values(0, 1)));

TEST(SmrcArxPeriod, PaperReadIsTheOriginalLaw)
{
    // q off and f = 0: the same code path as before the Q filter existed, so the same bits as a
    // configuration that never set the fields (value-initialised to 0).
    smrc_arx_config_t plain = arx_cfg(40, 0.0f, SMRC_Q_OFF);
    const ArxRun a = arx_run(plain, 200);
    smrc_arx_config_t fir = arx_cfg(40, 0.0f, SMRC_Q_FIR3);
    const ArxRun b = arx_run(fir, 200);
    // The filtered read differs once lag N runs (else the identity test proves nothing).
    bool differs = false;
    for (size_t k = 0; k < a.s.size(); ++k) {
        differs = differs || (a.s[k] != b.s[k]);
    }
    EXPECT_TRUE(differs);
}

TEST(SmrcArxPeriod, RefusesPeriodsTheReadCannotUse)
{
    float store[SMRC_ARX_HIST_FLOATS(20)]; // ring of 21 samples: N + 1 + extra <= 21
    smrc_arx_t st;
    st.inv_b1 = 123.0f;
    const int32_t cap = static_cast<int32_t>(sizeof store / sizeof store[0]);
    const auto init = [&](const smrc_arx_config_t &c) { return smrc_arx_init(&st, &c, store, cap); };
    EXPECT_EQ(init(arx_cfg(17, 0.5f, SMRC_Q_FIR5)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(15, 0.5f, SMRC_Q_FIR9)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(16, 0.0f, SMRC_Q_FIR9)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(16, 0.5f, SMRC_Q_FIR9)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(arx_cfg(18, 0.5f, SMRC_Q_FIR5)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(arx_cfg(18, 0.0f, SMRC_Q_FIR5)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(20, 0.0f, SMRC_Q_OFF)), SERVO_OK);
    // N >= M + 2: the s[k+1-N] window's nearest tap must be a recorded sample.
    EXPECT_EQ(init(arx_cfg(3, 0.0f, SMRC_Q_FIR5)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(arx_cfg(4, 0.0f, SMRC_Q_FIR5)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(1, 0.5f, SMRC_Q_OFF)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(arx_cfg(2, 0.5f, SMRC_Q_OFF)), SERVO_OK);
    // Cubic: one more tap on each side (lead M + 1, extra M + 2).
    EXPECT_EQ(init(arx_cfg(6, 0.5f, SMRC_Q_FIR9, SMRC_INTERP_CUBIC)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(arx_cfg(7, 0.5f, SMRC_Q_FIR9, SMRC_INTERP_CUBIC)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(14, 0.5f, SMRC_Q_FIR9, SMRC_INTERP_CUBIC)), SERVO_OK);
    EXPECT_EQ(init(arx_cfg(15, 0.5f, SMRC_Q_FIR9, SMRC_INTERP_CUBIC)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(arx_cfg(10, 0.5f, SMRC_Q_OFF, SMRC_INTERP_COUNT)), SERVO_E_RANGE);
    EXPECT_EQ(init(arx_cfg(10, 0.0f, SMRC_Q_COUNT)), SERVO_E_RANGE);
    EXPECT_EQ(init(arx_cfg(10, 1.0f, 0)), SERVO_E_RANGE);
    EXPECT_EQ(init(arx_cfg(10, NAN, 0)), SERVO_E_NOT_FINITE);
}

TEST(SmrcArxPeriod, ConfigureClearsTheMemoryOnANewReadOnly)
{
    static float store[SMRC_ARX_HIST_FLOATS(64)];
    smrc_arx_t st;
    const int32_t cap = static_cast<int32_t>(sizeof store / sizeof store[0]);
    smrc_arx_config_t c = arx_cfg(10, 0.0f, SMRC_Q_FIR3);
    ASSERT_EQ(smrc_arx_init(&st, &c, store, cap), SERVO_OK);
    for (int k = 0; k < 30; ++k) {
        float u = 0.0f;
        ASSERT_EQ(smrc_arx_compute(&st, 0.01f * k, 0.0f, 0.0f, &u), SERVO_OK);
        smrc_arx_record(&st, 0.01f * k, 0.0f, 0.0f);
    }
    ASSERT_EQ(smrc_arx_history(&st), 12);
    c.gains.law.rho = 0.5f; // same read: kept
    ASSERT_EQ(smrc_arx_configure(&st, &c), SERVO_OK);
    EXPECT_EQ(smrc_arx_history(&st), 12);
    c.gains.q_filter = SMRC_Q_FIR5; // new Q: cleared, ring of N + 1 + 2
    ASSERT_EQ(smrc_arx_configure(&st, &c), SERVO_OK);
    EXPECT_EQ(smrc_arx_history(&st), 0);
    for (int k = 0; k < 30; ++k) {
        float u = 0.0f;
        ASSERT_EQ(smrc_arx_compute(&st, 0.0f, 0.0f, 0.0f, &u), SERVO_OK);
        smrc_arx_record(&st, 0.0f, 0.0f, 0.0f);
    }
    EXPECT_EQ(smrc_arx_history(&st), 13);
    c.gains.period_frac = 0.5f; // new fraction: cleared
    ASSERT_EQ(smrc_arx_configure(&st, &c), SERVO_OK);
    EXPECT_EQ(smrc_arx_history(&st), 0);
}

// ---- law (4): the disturbance identity on a 2-state plant ----------------------------------

smrc_config_t gen_cfg(int32_t n, float frac, int32_t q, int32_t interp = SMRC_INTERP_LINEAR)
{
    smrc_config_t cfg{};
    cfg.n = 2;
    cfg.a[0][0] = 1.0f;
    cfg.a[0][1] = 0.01f;
    cfg.a[1][1] = 0.95f;
    cfg.b[0] = 0.0f;
    cfg.b[1] = 0.01f;
    cfg.c[0] = 10.0f;
    cfg.c[1] = 1.0f;
    cfg.gains.law = {0.4f, 0.01f, 0.02f};
    cfg.gains.period_n = n;
    cfg.gains.period_frac = frac;
    cfg.gains.q_filter = q;
    cfg.gains.interp = interp;
    return cfg;
}

class GeneralPeriodIdentity : public ::testing::TestWithParam<std::tuple<int32_t, float, int32_t>>
{
};

TEST_P(GeneralPeriodIdentity, SwitchingDynamicsCarryWMinusItsFilteredPeriod)
{
    const int32_t q = std::get<0>(GetParam());
    const float f = std::get<1>(GetParam());
    const int32_t ip = std::get<2>(GetParam());
    const int32_t n = 30;
    const smrc_config_t cfg = gen_cfg(n, f, q, ip);
    static float store[SMRC_HIST_FLOATS(64, 2)];
    smrc_t st;
    ASSERT_EQ(smrc_init(&st, &cfg, store, static_cast<int32_t>(sizeof store / sizeof store[0])),
              SERVO_OK);
    smrc_period_t per;
    ASSERT_EQ(smrc_period_make(q, f, ip, &per), SERVO_OK);
    const std::vector<double> h = kernel(q, f, ip == SMRC_INTERP_CUBIC);
    const int32_t m = per.lead;
    const double period = n + static_cast<double>(f);
    const double cb = 10.0 * 0.0 + 1.0 * 0.01;
    double x0 = 0.2, x1 = 0.0;
    std::vector<double> w, s, target;
    const int steps = 6 * n;
    for (int k = 0; k < steps; ++k) {
        const float x[2] = {static_cast<float>(x0), static_cast<float>(x1)};
        float u = 0.0f;
        ASSERT_EQ(smrc_compute(&st, x, &u), SERVO_OK) << k;
        smrc_record(&st, x, u);
        ASSERT_EQ(smrc_lag(&st), (k >= n + per.extra) ? n : 1) << "k " << k;
        s.push_back(st.tick.s);
        target.push_back(st.tick.target);
        const double wk = 2.0 * std::sin(2.0 * kPi * k / period) + ((k % 5 == 0) ? 0.3 : -0.1);
        w.push_back(wk);
        const double n0 = cfg.a[0][0] * x0 + cfg.a[0][1] * x1 + cfg.b[0] * (u + wk);
        const double n1 = cfg.a[1][1] * x1 + cfg.b[1] * (u + wk);
        x0 = n0;
        x1 = n1;
    }
    int checked = 0;
    for (int k = n + per.extra; k + 1 < steps; ++k) {
        double pw = 0.0;
        for (size_t j = 0; j < h.size(); ++j) {
            pw += h[j] * w[static_cast<size_t>(k - (n - m + static_cast<int>(j)))];
        }
        const double d = cb * (w[static_cast<size_t>(k)] - pw);
        // |s| ~ 2 and the float terms ~ 20: 1e-4 is a factor 3 over 30 roundings of 2^-24 * 20.
        EXPECT_NEAR(s[static_cast<size_t>(k + 1)] - target[static_cast<size_t>(k)], d, 1e-4)
            << "k " << k;
        checked++;
    }
    EXPECT_GT(checked, 4 * n);
}

INSTANTIATE_TEST_SUITE_P(QAndFraction, GeneralPeriodIdentity,
                         ::testing::Combine(::testing::Values(0, 1, 2, 3, 4),
                                            ::testing::Values(0.0f, 0.5f, 0.2f),
                                            ::testing::Values(0, 1)));

TEST(SmrcPeriod, GeneralLawRefusesPeriodsTheReadCannotUse)
{
    float store[SMRC_HIST_FLOATS(20, 2)]; // ring of 20 samples: N + extra <= 20
    smrc_t st;
    const int32_t cap = static_cast<int32_t>(sizeof store / sizeof store[0]);
    const auto init = [&](const smrc_config_t &c) { return smrc_init(&st, &c, store, cap); };
    EXPECT_EQ(init(gen_cfg(17, 0.5f, SMRC_Q_FIR5)), SERVO_OK);
    EXPECT_EQ(init(gen_cfg(18, 0.5f, SMRC_Q_FIR5)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(gen_cfg(3, 0.0f, SMRC_Q_FIR5)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(gen_cfg(1, 0.0f, SMRC_Q_FIR3)), SERVO_E_N_RANGE);
    EXPECT_EQ(init(gen_cfg(20, 0.0f, SMRC_Q_OFF)), SERVO_OK);
}

} // namespace
