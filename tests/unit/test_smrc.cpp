// SPDX-License-Identifier: MIT
// smrc (general law (4)): refusals leave everything untouched, history kept or cleared by
// configure as documented, the start-up lag, the applied (clamped) u is what is recorded, and
// a hand-computed first step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "servo/smrc.h"
#include "unit_util.hpp"

namespace
{

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// A double integrator-like 2-state plant: c^T b = 1 * 0.5 + 1 * 1 = 1.5.
smrc_config_t make_cfg(int32_t n_period)
{
    smrc_config_t cfg{};
    cfg.n = 2;
    cfg.a[0][0] = 1.0f;
    cfg.a[0][1] = 1.0f;
    cfg.a[1][1] = 1.0f;
    cfg.b[0] = 0.5f;
    cfg.b[1] = 1.0f;
    cfg.c[0] = 1.0f;
    cfg.c[1] = 1.0f;
    cfg.gains.law = {0.4f, 0.1f, 0.1f};
    cfg.gains.dstar = 0.0f;
    cfg.gains.period_n = n_period;
    return cfg;
}

// Room for N = 4 with n = 2, plus spare.
constexpr int32_t kStore = 32;

struct Fixture {
    std::vector<float> storage = std::vector<float>(kStore, 0.0f);
    smrc_t st = unit::sentinel<smrc_t>();
};

// Record `count` ticks of a made-up trajectory (compute, then record what was asked).
void run_ticks(smrc_t &st, int count, float x0)
{
    for (int k = 0; k < count; ++k) {
        const float x[2] = {x0 + 0.1f * static_cast<float>(k), -0.05f * static_cast<float>(k)};
        float u = 0.0f;
        ASSERT_EQ(smrc_compute(&st, x, &u), SERVO_OK);
        smrc_record(&st, x, u);
    }
}

struct BadCfg {
    const char *what;
    void (*spoil)(smrc_config_t &);
    servo_err_t err;
};

const BadCfg kBadCfgs[] = {
    {"n = 0", [](smrc_config_t &c) { c.n = 0; }, SERVO_E_NX_RANGE},
    {"n > max", [](smrc_config_t &c) { c.n = SMRC_NX_MAX + 1; }, SERVO_E_NX_RANGE},
    {"N = 0", [](smrc_config_t &c) { c.gains.period_n = 0; }, SERVO_E_N_RANGE},
    {"N < 0", [](smrc_config_t &c) { c.gains.period_n = -3; }, SERVO_E_N_RANGE},
    {"N beyond storage", [](smrc_config_t &c) { c.gains.period_n = kStore / 3 + 1; },
     SERVO_E_N_RANGE},
    {"c^T b = 0", [](smrc_config_t &c) { c.c[1] = -0.5f; }, SERVO_E_CB_ZERO},
    // c^T b = 0.5 - 0.49999994 = 6e-8: below 1e-6 of sum|c| max|b|, float cancellation noise.
    {"c^T b float noise", [](smrc_config_t &c) { c.c[1] = std::nextafter(-0.5f, 0.0f); },
     SERVO_E_CB_ZERO},
    {"A NaN", [](smrc_config_t &c) { c.a[1][0] = kNan; }, SERVO_E_NOT_FINITE},
    {"b Inf", [](smrc_config_t &c) { c.b[0] = kInf; }, SERVO_E_NOT_FINITE},
    {"c NaN", [](smrc_config_t &c) { c.c[0] = kNan; }, SERVO_E_NOT_FINITE},
    {"rho NaN", [](smrc_config_t &c) { c.gains.law.rho = kNan; }, SERVO_E_NOT_FINITE},
    {"eps Inf", [](smrc_config_t &c) { c.gains.law.eps = kInf; }, SERVO_E_NOT_FINITE},
    {"delta NaN", [](smrc_config_t &c) { c.gains.law.delta = kNan; }, SERVO_E_NOT_FINITE},
    {"dstar NaN", [](smrc_config_t &c) { c.gains.dstar = kNan; }, SERVO_E_NOT_FINITE},
    {"rho = 0", [](smrc_config_t &c) { c.gains.law.rho = 0.0f; }, SERVO_E_RHO_RANGE},
    {"rho = 1", [](smrc_config_t &c) { c.gains.law.rho = 1.0f; }, SERVO_E_RHO_RANGE},
    {"eps < 0", [](smrc_config_t &c) { c.gains.law.eps = -0.1f; }, SERVO_E_EPS_RANGE},
    {"delta < 0", [](smrc_config_t &c) { c.gains.law.delta = -0.1f; }, SERVO_E_DELTA_RANGE},
};

TEST(Smrc, InitRefusesBadConfigAndLeavesStateAndStorageUntouched)
{
    for (const BadCfg &bad : kBadCfgs) {
        SCOPED_TRACE(bad.what);
        smrc_config_t cfg = make_cfg(4);
        bad.spoil(cfg);
        Fixture f;
        std::fill(f.storage.begin(), f.storage.end(), 3.0f);
        EXPECT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), bad.err);
        EXPECT_TRUE(unit::same_bytes(f.st, unit::sentinel<smrc_t>()));
        EXPECT_EQ(f.storage, std::vector<float>(kStore, 3.0f));
    }
    Fixture f;
    const smrc_config_t cfg = make_cfg(4);
    EXPECT_EQ(smrc_init(nullptr, &cfg, f.storage.data(), kStore), SERVO_E_NULL);
    EXPECT_EQ(smrc_init(&f.st, nullptr, f.storage.data(), kStore), SERVO_E_NULL);
    EXPECT_EQ(smrc_init(&f.st, &cfg, nullptr, kStore), SERVO_E_NULL);
    EXPECT_TRUE(unit::same_bytes(f.st, unit::sentinel<smrc_t>()));
}

// N above SERVO_N_MAX is refused even when the storage could hold it.
TEST(Smrc, InitRefusesPeriodAboveCompileTimeMaximum)
{
    static float big[3 * (SERVO_N_MAX + 1)];
    smrc_config_t cfg = make_cfg(SERVO_N_MAX + 1);
    smrc_t st = unit::sentinel<smrc_t>();
    EXPECT_EQ(smrc_init(&st, &cfg, big, 3 * (SERVO_N_MAX + 1)), SERVO_E_N_RANGE);
    EXPECT_TRUE(unit::same_bytes(st, unit::sentinel<smrc_t>()));
    cfg.gains.period_n = SERVO_N_MAX;
    EXPECT_EQ(smrc_init(&st, &cfg, big, 3 * (SERVO_N_MAX + 1)), SERVO_OK);
}

TEST(Smrc, ConfigureRefusesBadConfigAndLeavesStateAndHistoryUntouched)
{
    Fixture f;
    const smrc_config_t good = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &good, f.storage.data(), kStore), SERVO_OK);
    run_ticks(f.st, 6, 0.3f);
    const smrc_t before = f.st;
    const std::vector<float> hist_before = f.storage;
    for (const BadCfg &bad : kBadCfgs) {
        SCOPED_TRACE(bad.what);
        smrc_config_t cfg = good;
        bad.spoil(cfg);
        EXPECT_EQ(smrc_configure(&f.st, &cfg), bad.err);
        EXPECT_TRUE(unit::same_bytes(f.st, before));
        EXPECT_EQ(f.storage, hist_before);
    }
    EXPECT_EQ(smrc_configure(&f.st, nullptr), SERVO_E_NULL);
    EXPECT_TRUE(unit::same_bytes(f.st, before));
}

TEST(Smrc, ConfigureKeepsHistoryWhenShapeUnchanged)
{
    Fixture f;
    smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    run_ticks(f.st, 3, 0.3f);
    const float *latest = delay_line_at(&f.st.hist, 1);
    ASSERT_NE(latest, nullptr);
    const std::vector<float> last(latest, latest + 3);

    cfg.gains.law = {0.7f, 0.02f, 0.05f}; // new gains, same n and N
    cfg.c[0] = 2.0f;
    ASSERT_EQ(smrc_configure(&f.st, &cfg), SERVO_OK);
    EXPECT_EQ(delay_line_count(&f.st.hist), 3);
    const float *after = delay_line_at(&f.st.hist, 1);
    ASSERT_NE(after, nullptr);
    EXPECT_EQ(std::vector<float>(after, after + 3), last);
    EXPECT_EQ(f.st.gains.law.rho, 0.7f);
    EXPECT_EQ(f.st.c[0], 2.0f);
}

TEST(Smrc, ConfigureClearsHistoryWhenPeriodChanges)
{
    Fixture f;
    smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    run_ticks(f.st, 5, 0.3f);
    cfg.gains.period_n = 3;
    ASSERT_EQ(smrc_configure(&f.st, &cfg), SERVO_OK);
    EXPECT_EQ(delay_line_count(&f.st.hist), 0);
    EXPECT_EQ(f.st.hist.length, 3);
    EXPECT_EQ(smrc_lag(&f.st), 1);
}

TEST(Smrc, ConfigureClearsHistoryWhenStateCountChanges)
{
    Fixture f;
    smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    run_ticks(f.st, 5, 0.3f);
    cfg.n = 1; // 1 state: c^T b = c0 b0 = 0.5
    ASSERT_EQ(smrc_configure(&f.st, &cfg), SERVO_OK);
    EXPECT_EQ(delay_line_count(&f.st.hist), 0);
    EXPECT_EQ(f.st.hist.width, 2);
}

TEST(Smrc, LagIsOneUntilNSamplesRecordedThenN)
{
    Fixture f;
    const smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    const float x[2] = {0.2f, -0.1f};
    for (int k = 0; k < 10; ++k) {
        float u = 0.0f;
        ASSERT_EQ(smrc_compute(&f.st, x, &u), SERVO_OK);
        EXPECT_EQ(smrc_lag(&f.st), (k < 4) ? 1 : 4) << "tick " << k;
        smrc_record(&f.st, x, u);
    }
}

// The clamp of smrc_step is what lands in the ring, so the repetitive memory cannot wind up.
TEST(Smrc, AppliedClampedCommandIsWhatIsRecorded)
{
    Fixture f;
    const smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    const float x[2] = {5.0f, 1.0f}; // asks for a large negative u
    float applied = 0.0f;
    ASSERT_EQ(smrc_step(&f.st, x, -0.25f, 0.25f, &applied), SERVO_OK);
    ASSERT_LT(f.st.tick.u_req, -0.25f); // the law did ask for more than the limit
    EXPECT_EQ(applied, -0.25f);
    const float *rec = delay_line_at(&f.st.hist, 1);
    ASSERT_NE(rec, nullptr);
    EXPECT_EQ(rec[0], 5.0f);
    EXPECT_EQ(rec[1], 1.0f);
    EXPECT_EQ(rec[2], -0.25f);
    EXPECT_EQ(f.st.tick.target_valid, 0); // s[k+1] will not measure d: u differed from the law's
}

TEST(Smrc, UnclampedStepRecordsTheRequestedCommand)
{
    Fixture f;
    const smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    const float x[2] = {0.01f, 0.0f};
    float applied = 0.0f;
    ASSERT_EQ(smrc_step(&f.st, x, -10.0f, 10.0f, &applied), SERVO_OK);
    EXPECT_EQ(applied, f.st.tick.u_req);
    EXPECT_EQ(delay_line_at(&f.st.hist, 1)[2], applied);
    EXPECT_EQ(f.st.tick.target_valid, 1);
}

TEST(Smrc, ComputeRefusesNonFiniteStateWithoutChangingAnything)
{
    Fixture f;
    const smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    run_ticks(f.st, 2, 0.3f);
    const smrc_t before = f.st;
    const std::vector<float> hist_before = f.storage;
    for (float bad : {kNan, kInf, -kInf}) {
        const float x[2] = {0.1f, bad};
        float u = 123.0f;
        EXPECT_EQ(smrc_compute(&f.st, x, &u), SERVO_E_NOT_FINITE);
        EXPECT_EQ(u, 123.0f);
        float applied = 321.0f;
        EXPECT_EQ(smrc_step(&f.st, x, -1.0f, 1.0f, &applied), SERVO_E_NOT_FINITE);
        EXPECT_EQ(applied, 321.0f);
        EXPECT_TRUE(unit::same_bytes(f.st, before));
        EXPECT_EQ(f.storage, hist_before);
    }
}

// n = 1, x[k+1] = x + 2 u, c = 1, rho = 0.5, eps = 0: s must halve each tick. Hand values:
// tick 0 (at rest before: x[-1] = x[0], u[-1] = 0): u = 0.5 (0.5 * 1 - 1 - 0) = -0.25;
// tick 1: u = -0.25 + 0.5 (0.25 - 0.5 - 1 * (0.5 - 1)) = -0.125.
TEST(Smrc, FirstTicksMatchHandComputedSmc)
{
    smrc_config_t cfg{};
    cfg.n = 1;
    cfg.a[0][0] = 1.0f;
    cfg.b[0] = 2.0f;
    cfg.c[0] = 1.0f;
    cfg.gains.law = {0.5f, 0.0f, 0.0f};
    cfg.gains.period_n = 1;
    float storage[2];
    smrc_t st;
    ASSERT_EQ(smrc_init(&st, &cfg, storage, 2), SERVO_OK);
    float x = 1.0f;
    const float want[4] = {-0.25f, -0.125f, -0.0625f, -0.03125f};
    for (int k = 0; k < 4; ++k) {
        float u = 0.0f;
        ASSERT_EQ(smrc_step(&st, &x, -10.0f, 10.0f, &u), SERVO_OK);
        EXPECT_EQ(u, want[k]) << "tick " << k; // every value is a power of two: exact
        x = x + 2.0f * u;
        EXPECT_EQ(x, std::ldexp(1.0f, -(k + 1)));
    }
}

// d* is applied only once the law runs with lag N; the start-up SMC takes d1* = 0.
TEST(Smrc, TargetSubtractsDstarOnlyAtLagN)
{
    smrc_gains_t g{};
    g.law = {0.5f, 0.0f, 0.0f};
    g.dstar = 0.125f;
    g.period_n = 8;
    EXPECT_EQ(smrc_gains_target(&g, 1.0f, 8), 0.5f - 0.125f);
    EXPECT_EQ(smrc_gains_target(&g, 1.0f, 1), 0.5f);
    g.period_n = 1;
    EXPECT_EQ(smrc_gains_target(&g, 1.0f, 1), 0.5f - 0.125f);
}

TEST(Smrc, ResetForgetsHistory)
{
    Fixture f;
    const smrc_config_t cfg = make_cfg(4);
    ASSERT_EQ(smrc_init(&f.st, &cfg, f.storage.data(), kStore), SERVO_OK);
    run_ticks(f.st, 6, 0.3f);
    ASSERT_EQ(smrc_lag(&f.st), 4);
    smrc_reset(&f.st);
    EXPECT_EQ(delay_line_count(&f.st.hist), 0);
    EXPECT_EQ(smrc_lag(&f.st), 1);
    EXPECT_EQ(f.st.tick.d_meas_lag, 0);
}

} // namespace
