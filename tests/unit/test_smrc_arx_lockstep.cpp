// SPDX-License-Identifier: MIT
// smrc_arx in lockstep with its reference (smrc_arx_ref.c: the law (18) step as it was before
// the restructured step of issue 9). Random ARX configurations and N = 1..400, random inputs
// including NaN, +-Inf, -0, subnormals and values that overflow, clamped ticks (a different u
// recorded than asked), records without a compute (the other law's ring in the drive), marks,
// resets, reconfigurations with the same and with a new N, refused configurations: after every
// call the return code, u_req (also when refused: untouched), the tick bookkeeping, the history
// count, the counters and the live ring samples are bit-identical to the reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include "servo/smrc_arx.h"
#include "smrc_arx_ref.h"

namespace
{

constexpr int32_t kNMax = 400;
constexpr int32_t kFloats = SMRC_ARX_HIST_FLOATS(kNMax);

uint32_t bits(float v)
{
    uint32_t b = 0;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

float from_bits(uint32_t b)
{
    float v = 0.0f;
    std::memcpy(&v, &b, sizeof v);
    return v;
}

// What the lockstep run saw, so the test can show it covered every branch.
struct Coverage {
    long ticks = 0, computes = 0, refused_inputs = 0, refused_overflow = 0, lag_n = 0;
    long lag1_count0 = 0, lag1_count1 = 0, lag1_count2 = 0, clamped = 0, record_only = 0;
    long marks = 0, resets = 0, reconf_same_n = 0, reconf_new_n = 0, reconf_refused = 0;
    long d_meas = 0, s_zero = 0, configs = 0;
};

class Lockstep
{
  public:
    explicit Lockstep(uint32_t seed) : rng_(seed) {}

    std::mt19937 &rng()
    {
        return rng_;
    }
    double uni(double lo, double hi)
    {
        return std::uniform_real_distribution<double>(lo, hi)(rng_);
    }
    int pick(int lo, int hi)
    {
        return std::uniform_int_distribution<int>(lo, hi)(rng_);
    }
    bool chance(double p)
    {
        return uni(0.0, 1.0) < p;
    }

    float signed_mag(double lo_exp, double hi_exp)
    {
        const double m = std::pow(10.0, uni(lo_exp, hi_exp));
        return static_cast<float>(chance(0.5) ? m : -m);
    }

    int32_t random_n()
    {
        switch (pick(0, 5)) {
        case 0:
            return 1;
        case 1:
            return pick(2, 3);
        case 2:
            return kNMax;
        default:
            return pick(1, kNMax);
        }
    }

    smrc_arx_config_t random_config(int32_t n)
    {
        smrc_arx_config_t c{};
        c.a1 = static_cast<float>(uni(-1.9, 0.5));
        c.a2 = static_cast<float>(uni(-0.9, 0.9));
        c.b1 = signed_mag(-3.0, 1.0);
        c.b2 = chance(0.1) ? 0.0f : static_cast<float>(uni(-1.0, 1.0));
        c.c1 = chance(0.1) ? 0.0f : static_cast<float>(uni(-1.5, 1.5));
        c.c2 = signed_mag(-2.0, 1.0);
        c.gains.law.rho = static_cast<float>(uni(1e-3, 0.999));
        c.gains.law.eps = chance(0.15) ? 0.0f : static_cast<float>(uni(0.0, 0.5));
        c.gains.law.delta = chance(0.25) ? 0.0f : static_cast<float>(uni(0.0, 0.3));
        c.gains.dstar = chance(0.4) ? 0.0f : static_cast<float>(uni(-0.05, 0.05));
        c.gains.period_n = n;
        return c;
    }

    smrc_arx_config_t invalid_config(const smrc_arx_config_t &base)
    {
        smrc_arx_config_t c = base;
        switch (pick(0, 5)) {
        case 0:
            c.b1 = 0.0f;
            break;
        case 1:
            c.c2 = std::numeric_limits<float>::quiet_NaN();
            break;
        case 2:
            c.gains.law.rho = 1.0f;
            break;
        case 3:
            c.gains.period_n = kNMax + 1;
            break;
        case 4:
            c.gains.law.delta = -0.1f;
            break;
        default:
            c.a1 = std::numeric_limits<float>::infinity();
            break;
        }
        return c;
    }

    // A measurement-like value around `centre`, now and then a special one.
    float input(float centre)
    {
        const int k = pick(0, 199);
        switch (k) {
        case 0:
            return std::numeric_limits<float>::quiet_NaN();
        case 1:
            return -std::numeric_limits<float>::quiet_NaN();
        case 2:
            return std::numeric_limits<float>::infinity();
        case 3:
            return -std::numeric_limits<float>::infinity();
        case 4:
            return from_bits(0x7FA00001u); // signalling NaN
        case 5:
            return chance(0.5) ? 3.0e38f : -3.0e38f; // finite, overflows the law
        case 6:
            return chance(0.5) ? 1.0e30f : -1.0e30f;
        case 7:
            return -0.0f;
        case 8:
            return 0.0f;
        case 9:
            return from_bits(0x00000003u); // subnormal
        default:
            return centre + static_cast<float>(uni(-0.05, 0.05));
        }
    }

  private:
    std::mt19937 rng_;
};

// Every observable of the two states bit for bit; `what` names the call that preceded it.
void expect_same(const smrc_arx_t &a, const smrc_arx_ref_t &b, const char *what, long tick)
{
    SCOPED_TRACE(testing::Message() << what << " at tick " << tick);
    ASSERT_EQ(smrc_arx_history(&a), smrc_arx_ref_history(&b));
    ASSERT_EQ(a.fresh, b.fresh);
    ASSERT_EQ(bits(a.r_prev), bits(b.r_prev));
    ASSERT_EQ(bits(a.e), bits(b.e));
    ASSERT_EQ(bits(a.inv_b1), bits(b.inv_b1));
    ASSERT_EQ(bits(a.inv_c2b1), bits(b.inv_c2b1));
    ASSERT_EQ(std::memcmp(&a.cfg, &b.cfg, sizeof a.cfg), 0);
    ASSERT_EQ(bits(a.tick.s), bits(b.tick.s));
    ASSERT_EQ(a.tick.lag, b.tick.lag);
    ASSERT_EQ(bits(a.tick.target), bits(b.tick.target));
    ASSERT_EQ(bits(a.tick.u_req), bits(b.tick.u_req));
    ASSERT_EQ(a.tick.computed, b.tick.computed);
    ASSERT_EQ(a.tick.target_valid, b.tick.target_valid);
    ASSERT_EQ(bits(a.tick.d_meas), bits(b.tick.d_meas));
    ASSERT_EQ(a.tick.d_meas_lag, b.tick.d_meas_lag);
    ASSERT_EQ(a.hist.length, b.hist.length);
    ASSERT_EQ(a.hist.head, b.hist.head);
    ASSERT_EQ(a.hist.count, b.hist.count);
    for (int32_t d = 1; d <= a.hist.count; ++d) {
        int32_t i = a.hist.head - d;
        if (i < 0) {
            i += a.hist.length;
        }
        ASSERT_EQ(bits(a.hist.buf[2 * i]), bits(b.hist.buf[2 * i])) << "y at delay " << d;
        ASSERT_EQ(bits(a.hist.buf[2 * i + 1]), bits(b.hist.buf[2 * i + 1])) << "u at delay " << d;
    }
}

// One configuration's run: `ticks` ticks of random calls on both, compared after each.
void run_lockstep(Lockstep &g, Coverage &cov, long ticks)
{
    static float store_a[kFloats];
    static float store_b[kFloats];
    // Stale garbage in the storage must never be read (the count guards it): make it differ.
    for (int32_t i = 0; i < kFloats; ++i) {
        store_a[i] = std::numeric_limits<float>::quiet_NaN();
        store_b[i] = -1.0e30f;
    }
    smrc_arx_config_t cfg = g.random_config(g.random_n());
    smrc_arx_t a;
    smrc_arx_ref_t b;
    ASSERT_EQ(smrc_arx_init(&a, &cfg, store_a, kFloats), SERVO_OK);
    ASSERT_EQ(smrc_arx_ref_init(&b, &cfg, store_b, kFloats), SERVO_OK);
    ++cov.configs;
    expect_same(a, b, "init", 0);
    if (testing::Test::HasFatalFailure()) {
        return;
    }
    // A reference that moves like a path (sometimes exactly y: s = 0 for the delta = 0 branch).
    const double amp = std::pow(10.0, g.uni(-2.0, 2.0));
    const int32_t period = g.pick(2, 2 * kNMax);
    const bool exact = g.chance(0.2);
    const auto path = [&](long k) {
        return static_cast<float>(amp *
                                  std::sin(6.283185307179586 * static_cast<double>(k) / period));
    };
    const double p_mark = g.uni(0.0, 0.004);
    const double p_reset = g.uni(0.0, 0.002);
    const double p_conf = g.uni(0.0, 0.004);
    const double p_clamp = g.uni(0.0, 0.3);
    const double p_record_only = g.uni(0.0, 0.2);
    for (long k = 1; k <= ticks; ++k) {
        ++cov.ticks;
        const float r_ideal = path(k);
        const float r_next_ideal = path(k + 1);
        const float r = g.input(r_ideal);
        const float r_next = g.input(r_next_ideal);
        const float y = (exact && g.chance(0.7)) ? r : g.input(r_ideal);
        float u_applied = 0.0f;
        if (!g.chance(p_record_only)) {
            const int32_t count = smrc_arx_history(&a);
            const bool lag_n = b.fresh >= b.cfg.gains.period_n + 1;
            float ua = from_bits(0x7F812345u); // sentinel: a refused call must leave it
            float ub = ua;
            const servo_err_t ea = smrc_arx_compute(&a, y, r, r_next, &ua);
            const servo_err_t eb = smrc_arx_ref_compute(&b, y, r, r_next, &ub);
            ASSERT_EQ(ea, eb) << "tick " << k;
            ASSERT_EQ(bits(ua), bits(ub)) << "tick " << k;
            expect_same(a, b, "compute", k);
            if (testing::Test::HasFatalFailure()) {
                return;
            }
            ++cov.computes;
            if (ea != SERVO_OK) {
                const bool finite_in =
                    std::isfinite(y) && std::isfinite(r) && std::isfinite(r_next);
                ++(finite_in ? cov.refused_overflow : cov.refused_inputs);
            } else {
                if (lag_n && b.cfg.gains.period_n > 1) {
                    ++cov.lag_n;
                } else {
                    ++(count == 0   ? cov.lag1_count0
                       : count == 1 ? cov.lag1_count1
                                    : cov.lag1_count2);
                }
                cov.d_meas += (b.tick.d_meas_lag != 0) ? 1 : 0;
                cov.s_zero += (b.tick.s == 0.0f) ? 1 : 0;
                u_applied = ub;
                if (g.chance(p_clamp)) {
                    u_applied = std::fmax(-1.0f, std::fmin(1.0f, ub)) * 0.5f; // clamped differently
                    cov.clamped += (bits(u_applied) != bits(ub)) ? 1 : 0;
                }
            }
        } else {
            ++cov.record_only;
            u_applied = static_cast<float>(g.uni(-1.0, 1.0));
        }
        // What reached the amplifier: finite in the drive, but the record must agree on anything.
        const float y_rec = g.chance(0.999) ? y : std::numeric_limits<float>::infinity();
        smrc_arx_record(&a, y_rec, r, u_applied);
        smrc_arx_ref_record(&b, y_rec, r, u_applied);
        expect_same(a, b, "record", k);
        if (testing::Test::HasFatalFailure()) {
            return;
        }
        if (g.chance(p_mark)) {
            smrc_arx_mark(&a);
            smrc_arx_ref_mark(&b);
            ++cov.marks;
            expect_same(a, b, "mark", k);
        }
        if (g.chance(p_reset)) {
            smrc_arx_reset(&a);
            smrc_arx_ref_reset(&b);
            ++cov.resets;
            expect_same(a, b, "reset", k);
        }
        if (g.chance(p_conf)) {
            const int kind = g.pick(0, 2);
            smrc_arx_config_t next = g.random_config(kind == 0 ? cfg.gains.period_n : g.random_n());
            if (kind == 2) {
                next = g.invalid_config(next);
            }
            const servo_err_t ea = smrc_arx_configure(&a, &next);
            const servo_err_t eb = smrc_arx_ref_configure(&b, &next);
            ASSERT_EQ(ea, eb) << "tick " << k;
            if (ea != SERVO_OK) {
                ++cov.reconf_refused;
            } else if (next.gains.period_n == cfg.gains.period_n) {
                ++cov.reconf_same_n;
                cfg = next;
            } else {
                ++cov.reconf_new_n;
                cfg = next;
            }
            expect_same(a, b, "configure", k);
        }
        if (testing::Test::HasFatalFailure()) {
            return;
        }
    }
}

TEST(SmrcArxLockstep, BitIdenticalToReferenceOverRandomConfigurationsInputsAndEvents)
{
    Lockstep g(20260915u);
    Coverage cov;
    constexpr int kConfigs = 200;
    for (int i = 0; i < kConfigs; ++i) {
        SCOPED_TRACE(testing::Message() << "configuration " << i);
        run_lockstep(g, cov, 3000);
        if (HasFatalFailure()) {
            return;
        }
    }
    std::printf("lockstep: %ld configurations, %ld ticks, %ld computes (lag N %ld; lag 1 with "
                "0/1/2+ samples %ld/%ld/%ld; refused: non-finite input %ld, overflow %ld), "
                "%ld clamped, %ld records without compute, %ld marks, %ld resets, "
                "reconfigured %ld same N / %ld new N / %ld refused, %ld d measured, %ld s = 0\n",
                cov.configs, cov.ticks, cov.computes, cov.lag_n, cov.lag1_count0, cov.lag1_count1,
                cov.lag1_count2, cov.refused_inputs, cov.refused_overflow, cov.clamped,
                cov.record_only, cov.marks, cov.resets, cov.reconf_same_n, cov.reconf_new_n,
                cov.reconf_refused, cov.d_meas, cov.s_zero);
    // The run reached every branch it claims to test.
    EXPECT_GE(cov.configs, kConfigs);
    EXPECT_GT(cov.lag_n, 100000);
    EXPECT_GT(cov.lag1_count0, 100);
    EXPECT_GT(cov.lag1_count1, 100);
    EXPECT_GT(cov.lag1_count2, 10000);
    EXPECT_GT(cov.refused_inputs, 10000);
    EXPECT_GT(cov.refused_overflow, 100);
    EXPECT_GT(cov.clamped, 10000);
    EXPECT_GT(cov.record_only, 10000);
    EXPECT_GT(cov.marks, 100);
    EXPECT_GT(cov.resets, 50);
    EXPECT_GT(cov.reconf_same_n, 50);
    EXPECT_GT(cov.reconf_new_n, 50);
    EXPECT_GT(cov.reconf_refused, 50);
    EXPECT_GT(cov.d_meas, 100000);
    EXPECT_GT(cov.s_zero, 1000);
}

// Each non-finite input alone, in every position and every history state (empty, one sample,
// lag 1, lag N), with finite everything else: refused, nothing changed, as the reference.
TEST(SmrcArxLockstep, EveryNonFiniteInputIsRefusedInEveryHistoryState)
{
    const float specials[] = {std::numeric_limits<float>::quiet_NaN(),
                              -std::numeric_limits<float>::quiet_NaN(), from_bits(0x7FA00001u),
                              std::numeric_limits<float>::infinity(),
                              -std::numeric_limits<float>::infinity()};
    Lockstep g(7u);
    static float store_a[kFloats];
    static float store_b[kFloats];
    for (int32_t n : {1, 2, 3, 17, kNMax}) {
        for (int variant = 0; variant < 40; ++variant) {
            smrc_arx_config_t cfg = g.random_config(n);
            if (variant == 0) {
                cfg.c1 = 0.0f; // s sees y only through c2
                cfg.gains.law.eps = 0.0f;
                cfg.gains.law.delta = 0.0f;
            }
            smrc_arx_t a;
            smrc_arx_ref_t b;
            ASSERT_EQ(smrc_arx_init(&a, &cfg, store_a, kFloats), SERVO_OK);
            ASSERT_EQ(smrc_arx_ref_init(&b, &cfg, store_b, kFloats), SERVO_OK);
            for (int32_t k = 0; k < n + 3; ++k) {
                if (k == 0 || k == 1 || k == 2 || k == n + 2) {
                    for (float sp : specials) {
                        for (int pos = 0; pos < 3; ++pos) {
                            float in[3] = {0.01f, -0.02f, 0.03f};
                            in[pos] = sp;
                            const smrc_arx_t before = a;
                            float ua = 5.0f;
                            float ub = 5.0f;
                            ASSERT_EQ(smrc_arx_compute(&a, in[0], in[1], in[2], &ua),
                                      SERVO_E_NOT_FINITE);
                            ASSERT_EQ(smrc_arx_ref_compute(&b, in[0], in[1], in[2], &ub),
                                      SERVO_E_NOT_FINITE);
                            ASSERT_EQ(bits(ua), bits(5.0f));
                            ASSERT_EQ(bits(ub), bits(5.0f));
                            ASSERT_EQ(std::memcmp(&before, &a, sizeof a), 0);
                        }
                    }
                }
                float ua = 0.0f;
                float ub = 0.0f;
                const float y = static_cast<float>(g.uni(-0.1, 0.1));
                ASSERT_EQ(smrc_arx_compute(&a, y, 0.0f, 0.0f, &ua),
                          smrc_arx_ref_compute(&b, y, 0.0f, 0.0f, &ub));
                ASSERT_EQ(bits(ua), bits(ub));
                smrc_arx_record(&a, y, 0.0f, ua);
                smrc_arx_ref_record(&b, y, 0.0f, ub);
                expect_same(a, b, "record", k);
                ASSERT_FALSE(HasFatalFailure());
            }
            EXPECT_EQ(a.tick.lag, n);
        }
    }
}

// The width-2 push the law records with is delay_line_push on a width-2 ring, wrap included.
TEST(SmrcArxLockstep, WidthTwoPushEqualsGenericPush)
{
    for (int32_t len : {1, 2, 3, 7}) {
        float sa[16] = {};
        float sb[16] = {};
        delay_line_t a;
        delay_line_t b;
        ASSERT_EQ(delay_line_init(&a, sa, 16, 2, len), SERVO_OK);
        ASSERT_EQ(delay_line_init(&b, sb, 16, 2, len), SERVO_OK);
        for (int k = 0; k < 3 * len + 2; ++k) {
            const float sample[2] = {static_cast<float>(k) + 0.25f, -static_cast<float>(k)};
            delay_line_push2(&a, sample[0], sample[1]);
            delay_line_push(&b, sample);
            ASSERT_EQ(a.head, b.head);
            ASSERT_EQ(a.count, b.count);
            ASSERT_EQ(std::memcmp(sa, sb, sizeof sa), 0) << "len " << len << " k " << k;
        }
    }
}

} // namespace
