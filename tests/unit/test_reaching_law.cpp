// SPDX-License-Identifier: MIT
// reaching_law (2) by hand values and its validation; fmath: sine, finite check, clamp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>

#include "servo/fmath.h"
#include "servo/reaching_law.h"

namespace
{

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// A float law value against a hand value: the law is 4 float operations on numbers <= 1, so
// 1e-7 absolute (~2 ulps of 1) is the rounding budget.
constexpr double kLawTol = 1e-7;

TEST(ReachingLaw, NextValueIsEq2)
{
    const reaching_law_t law = {0.4f, 0.1f, 0.1f};
    // (1 - 0.4) 0.5 - 0.1 * 0.5 / 0.6 = 0.3 - 0.0833333 = 0.2166667
    EXPECT_NEAR(reaching_law_next(&law, 0.5f), 0.2166667, kLawTol);
    // odd in s
    EXPECT_NEAR(reaching_law_next(&law, -0.5f), -0.2166667, kLawTol);
    // 0.6 * 0.05 - 0.1 * 0.05 / 0.15 = 0.03 - 0.0333333: inside the boundary layer it overshoots
    EXPECT_NEAR(reaching_law_next(&law, 0.05f), -0.0033333, kLawTol);
    // 0.6 * 2 - 0.1 * 2 / 2.1 = 1.2 - 0.0952381
    EXPECT_NEAR(reaching_law_next(&law, 2.0f), 1.1047619, kLawTol);
    EXPECT_EQ(reaching_law_next(&law, 0.0f), 0.0f);
}

TEST(ReachingLaw, DeltaZeroIsExponentialLawWithSignOfZeroZero)
{
    const reaching_law_t law = {0.25f, 0.05f, 0.0f};
    EXPECT_NEAR(reaching_law_next(&law, 0.4f), 0.75 * 0.4 - 0.05, kLawTol);
    EXPECT_NEAR(reaching_law_next(&law, -0.4f), -0.75 * 0.4 + 0.05, kLawTol);
    const float at_zero = reaching_law_next(&law, 0.0f);
    EXPECT_FALSE(std::isnan(at_zero));
    EXPECT_EQ(at_zero, 0.0f);
    EXPECT_EQ(reaching_law_next(&law, -0.0f), 0.0f);
    // The smallest denormal still switches by the full eps (s/|s| = 1), not by eps * s / |s|
    // with eps * s underflowed to 0.
    EXPECT_NEAR(reaching_law_next(&law, FLT_TRUE_MIN), -0.05, kLawTol);
    EXPECT_NEAR(reaching_law_next(&law, -FLT_MIN / 8.0f), 0.05, kLawTol);
}

// eps * s would overflow to Inf for s near FLT_MAX; the law stays finite, ~(1 - rho) s.
TEST(ReachingLaw, HugeSGivesFiniteValue)
{
    const reaching_law_t law = {0.4f, 10.0f, 0.1f};
    const float s = 1e38f;
    const float next = reaching_law_next(&law, s);
    EXPECT_TRUE(std::isfinite(next));
    EXPECT_NEAR(next / (0.6 * s), 1.0, 1e-6);
}

TEST(ReachingLaw, ValidationRefusesEachBadGainWithItsReason)
{
    struct Row {
        const char *what;
        reaching_law_t law;
        servo_err_t err;
    };
    const Row rows[] = {
        {"ok", {0.4f, 0.1f, 0.1f}, SERVO_OK},
        {"eps = 0, delta = 0 ok", {0.4f, 0.0f, 0.0f}, SERVO_OK},
        {"rho = 0", {0.0f, 0.1f, 0.1f}, SERVO_E_RHO_RANGE},
        {"rho = 1", {1.0f, 0.1f, 0.1f}, SERVO_E_RHO_RANGE},
        {"rho < 0", {-0.5f, 0.1f, 0.1f}, SERVO_E_RHO_RANGE},
        {"eps < 0", {0.4f, -1e-6f, 0.1f}, SERVO_E_EPS_RANGE},
        {"delta < 0", {0.4f, 0.1f, -1e-6f}, SERVO_E_DELTA_RANGE},
        {"rho NaN", {kNan, 0.1f, 0.1f}, SERVO_E_NOT_FINITE},
        {"eps Inf", {0.4f, kInf, 0.1f}, SERVO_E_NOT_FINITE},
        {"delta -Inf", {0.4f, 0.1f, -kInf}, SERVO_E_NOT_FINITE},
    };
    for (const Row &r : rows) {
        EXPECT_EQ(reaching_law_validate(&r.law), r.err) << r.what;
    }
    EXPECT_EQ(reaching_law_validate(nullptr), SERVO_E_NULL);
}

// fmath_sin_turns against sin(2 pi t) in double. Budget: the float 2 pi is off by 2.8e-8
// relative and the product x = 2 pi t by 6e-8 more, so |dx| <= 8.8e-8 * pi/2 = 1.4e-7 (range
// reduction and the fold are exact: Sterbenz); the series adds <= 2 ulps of 1 = 1.2e-7.
// Total 2.6e-7; the test uses 3e-7.
constexpr double kSinTol = 3e-7;

TEST(Fmath, SinTurnsMatchesLibmOverThreeTurnsEachWay)
{
    const double two_pi = 6.283185307179586;
    double worst = 0.0;
    for (int i = -300000; i <= 300000; ++i) {
        const float t = static_cast<float>(i) * 1e-5f;
        const double err = std::fabs(fmath_sin_turns(t) - std::sin(two_pi * t));
        worst = std::max(worst, err);
    }
    EXPECT_LE(worst, kSinTol);
}

// cos = sin(t + 1/4): the float sum t + 0.25 rounds by up to ulp(0.75)/2 = 3e-8 turn, i.e.
// 1.9e-7 in value, on top of the sine's 2.6e-7: 5e-7.
TEST(Fmath, CosTurnsMatchesLibmOverThreeTurnsEachWay)
{
    const double two_pi = 6.283185307179586;
    double worst = 0.0;
    for (int i = -300000; i <= 300000; ++i) {
        const float t = static_cast<float>(i) * 1e-5f;
        worst = std::max(worst, std::fabs(fmath_cos_turns(t) - std::cos(two_pi * t)));
    }
    EXPECT_LE(worst, 5e-7);
}

TEST(Fmath, SinTurnsExactAtQuarterTurnsAndZeroForNonFinite)
{
    EXPECT_EQ(fmath_sin_turns(0.0f), 0.0f);
    EXPECT_NEAR(fmath_sin_turns(0.25f), 1.0, 1.2e-7);
    EXPECT_NEAR(fmath_sin_turns(-0.25f), -1.0, 1.2e-7);
    EXPECT_NEAR(fmath_sin_turns(1000.5f), 0.0, 1e-7); // whole turns drop out exactly
    EXPECT_EQ(fmath_sin_turns(kNan), 0.0f);
    EXPECT_EQ(fmath_sin_turns(kInf), 0.0f);
    EXPECT_EQ(fmath_cos_turns(-kInf), 0.0f);
}

TEST(Fmath, IsFiniteRejectsOnlyNanAndInf)
{
    EXPECT_FALSE(fmath_is_finite(kNan));
    EXPECT_FALSE(fmath_is_finite(-kNan));
    EXPECT_FALSE(fmath_is_finite(kInf));
    EXPECT_FALSE(fmath_is_finite(-kInf));
    EXPECT_TRUE(fmath_is_finite(FLT_MAX));
    EXPECT_TRUE(fmath_is_finite(-FLT_MAX));
    EXPECT_TRUE(fmath_is_finite(FLT_MIN));
    EXPECT_TRUE(fmath_is_finite(FLT_TRUE_MIN));    // denormal
    EXPECT_TRUE(fmath_is_finite(-FLT_MIN / 4.0f)); // denormal
    EXPECT_TRUE(fmath_is_finite(0.0f));
    EXPECT_TRUE(fmath_is_finite(-0.0f));
}

TEST(Fmath, ClampLimitsAndMapsNanToLow)
{
    EXPECT_EQ(fmath_clamp(0.5f, -1.0f, 1.0f), 0.5f);
    EXPECT_EQ(fmath_clamp(2.0f, -1.0f, 1.0f), 1.0f);
    EXPECT_EQ(fmath_clamp(-2.0f, -1.0f, 1.0f), -1.0f);
    EXPECT_EQ(fmath_clamp(kInf, -1.0f, 1.0f), 1.0f);
    EXPECT_EQ(fmath_clamp(-kInf, -1.0f, 1.0f), -1.0f);
    EXPECT_EQ(fmath_clamp(kNan, -1.0f, 1.0f), -1.0f);
    EXPECT_EQ(fmath_clamp(1.0f, -1.0f, 1.0f), 1.0f); // the limits themselves pass
}

TEST(ServoErr, NamesAreStable)
{
    EXPECT_STREQ(servo_err_name(SERVO_OK), "ok");
    EXPECT_STREQ(servo_err_name(SERVO_E_NOT_FINITE), "not_finite");
    EXPECT_STREQ(servo_err_name(SERVO_E_BIG_DELTA_RANGE), "Delta_range");
    EXPECT_STREQ(servo_err_name(SERVO_E_NO_RESULT), "no_result");
    EXPECT_STREQ(servo_err_name(static_cast<servo_err_t>(31)), "?");
}

} // namespace
