// SPDX-License-Identifier: MIT
// Tests of the core the mutation campaign (tests/bench/mutation) found missing: each fails on
// the mutant named in its comment and passes on the code as written.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

extern "C" {
#include "servo/pid.h"
#include "servo/smrc_arx.h"
}

namespace {

pid_config_t pi_only(float kp, float ki, float u_lim)
{
    pid_config_t c{};
    c.kp = kp;
    c.ki = ki;
    c.kd = 0.0f;
    c.kr = 1.0f;
    c.c1 = 1.0f;
    c.c2 = 0.0f;
    c.u_min = -u_lim;
    c.u_max = u_lim;
    c.kff_v = 0.0f;
    c.kff_a = 0.0f;
    return c;
}

// Kills pid.integ_sign: with a constant positive error (r > y) the integral, and so the output,
// grows by Kp Ki e every sample: u[k] = Kp e + k Kp Ki e, exactly (small integers in float).
TEST(PidMutationKills, IntegralAccumulatesTheErrorWithItsSign)
{
    pid_state_t st;
    const pid_config_t c = pi_only(2.0f, 0.25f, 100.0f);
    ASSERT_EQ(pid_init(&st, &c), SERVO_OK);
    for (int k = 1; k <= 8; ++k) {
        float u = 0.0f;
        ASSERT_EQ(pid_step(&st, 1.0f, 1.0f, 0.0f, &u), SERVO_OK);
        EXPECT_EQ(u, 2.0f + 0.5f * (float)k) << k; // Kp e + k Kp Ki e, e = 1
    }
    // The other sign: the integral walks back down.
    float u = 0.0f;
    ASSERT_EQ(pid_step(&st, 0.0f, 0.0f, 1.0f, &u), SERVO_OK);
    EXPECT_EQ(u, -2.0f + 0.5f * 8.0f - 0.5f);
}

// Kills pid.antiwindup: while the output is clamped the integral is frozen (DCL's i14), so once
// the error reverses the output leaves the clamp at once instead of unwinding a large integral.
TEST(PidMutationKills, IntegralIsFrozenWhileTheOutputIsClamped)
{
    pid_state_t st;
    const pid_config_t c = pi_only(1.0f, 0.5f, 1.0f);
    ASSERT_EQ(pid_init(&st, &c), SERVO_OK);
    float u = 0.0f;
    for (int k = 0; k < 50; ++k) { // e = 10: 10 + 5 k >> 1, clamped from the first sample
        ASSERT_EQ(pid_step(&st, 10.0f, 10.0f, 0.0f, &u), SERVO_OK);
        EXPECT_EQ(u, 1.0f) << k;
    }
    // The first sample integrates (i_on starts at 1): i = 5; every later one is frozen.
    EXPECT_EQ(st.i, 5.0f);
    // Error reversed to -10: u = -10 + 5 + 1 * (-5) = -10 -> clamped at -1 at once.
    ASSERT_EQ(pid_step(&st, 0.0f, 0.0f, 10.0f, &u), SERVO_OK);
    EXPECT_EQ(u, -1.0f) << "a wound-up integral (250 after 50 samples) would hold +1";
}

smrc_arx_config_t paper_arx()
{
    smrc_arx_config_t c{};
    c.a1 = -0.8699f;
    c.a2 = -0.1301f;
    c.b1 = 0.5099f;
    c.b2 = 0.1952f;
    c.c1 = -0.5f;
    c.c2 = 1.0f;
    c.gains.law.rho = 0.8f;
    c.gains.law.eps = 0.005f;
    c.gains.law.delta = 0.01f;
    c.gains.dstar = 0.0f;
    c.gains.period_n = 10;
    return c;
}

// Kills arx.b1_check_skipped: |b1| and |c2 b1| must exceed 1e-6 (below, 1/b1 and 1/(c2 b1)
// amplify float noise into the command), each on its own.
TEST(SmrcArxMutationKills, TinyB1OrC2B1IsRefused)
{
    smrc_arx_config_t c = paper_arx();
    ASSERT_EQ(smrc_arx_validate(&c, 100), SERVO_OK);
    c.b1 = 5.0e-7f; // c2 b1 = 5e-7 too
    EXPECT_EQ(smrc_arx_validate(&c, 100), SERVO_E_CB_ZERO);
    c = paper_arx();
    c.b1 = 5.0e-7f;
    c.c2 = 1.0e4f; // c2 b1 = 5e-3 is fine, b1 alone is not
    EXPECT_EQ(smrc_arx_validate(&c, 100), SERVO_E_CB_ZERO);
    c = paper_arx();
    c.c2 = 1.0e-6f; // c2 b1 = 5e-7: refused although b1 is fine
    EXPECT_EQ(smrc_arx_validate(&c, 100), SERVO_E_CB_ZERO);
    c.c2 = 1.0e-5f; // c2 b1 = 5.1e-6: accepted
    EXPECT_EQ(smrc_arx_validate(&c, 100), SERVO_OK);
}

} // namespace
