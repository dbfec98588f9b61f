// SPDX-License-Identifier: MIT
// The drive's pure parts on their own: the derivations from the parameters (servo_derive.h) and
// the mode state machine's transition table (servo_isr.h), every state against every event.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

extern "C" {
#include "servo/app/move_profile.h"
#include "servo/app/params.h"
#include "servo/app/servo_derive.h"
#include "servo/app/servo_isr.h"
#include "servo/servo_config.h"
}

namespace {

servo_params_t defaults()
{
    servo_params_t p{};
    params_defaults(&p);
    return p;
}

TEST(ServoDerive, TimeoutIsOffOnlyAtZeroAndOtherwiseAtLeastOneTick)
{
    EXPECT_EQ(servo_derive_timeout_ticks(0.0f, 0.01f), 0);
    EXPECT_EQ(servo_derive_timeout_ticks(0.004f, 0.01f), 1) << "0.4 ticks";
    EXPECT_EQ(servo_derive_timeout_ticks(0.5f, 0.01f), 50);
    EXPECT_EQ(servo_derive_timeout_ticks(10.0f, 1.0f / 40000.0f), 400000);
}

TEST(ServoDerive, TicksRoundToNearestAndSaturate)
{
    EXPECT_EQ(servo_derive_ticks(0.014f, 0.01f), 1);
    EXPECT_EQ(servo_derive_ticks(0.016f, 0.01f), 2);
    EXPECT_EQ(servo_derive_ticks(1.0e9f, 1.0e-3f), 2000000000);
}

// The inclusive soft limits in counts are exactly the counts whose float mm lies inside, for
// resolutions that are not exact in binary (0.003 mm) and limits anywhere in the accepted range.
TEST(ServoDerive, LimitCountsAreExactlyTheCountsInsideTheLimits)
{
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> res_d(1.0e-5f, 0.01f), frac(0.0f, 1.0f);
    for (int i = 0; i < 2000; ++i) {
        servo_params_t p = defaults();
        p.enc_mm_per_count = (i == 0) ? 0.003f : res_d(rng);
        const float span = 0.9f * PARAMS_COUNTS_MAX * p.enc_mm_per_count;
        p.pos_min_mm = -span * frac(rng);
        p.pos_max_mm = span * frac(rng) + 1.0f;
        if (params_check(&p) != SERVO_OK) {
            continue;
        }
        int32_t lo = 0, hi = 0;
        servo_derive_limit_counts(&p, &lo, &hi);
        const float r = p.enc_mm_per_count;
        EXPECT_GE((float)lo * r, p.pos_min_mm) << i;
        EXPECT_LT((float)(lo - 1) * r, p.pos_min_mm) << i;
        EXPECT_LE((float)hi * r, p.pos_max_mm) << i;
        EXPECT_GT((float)(hi + 1) * r, p.pos_max_mm) << i;
    }
    servo_params_t p = defaults(); // 5 um, +-200 mm
    int32_t lo = 0, hi = 0;
    servo_derive_limit_counts(&p, &lo, &hi);
    EXPECT_EQ(lo, -40000);
    EXPECT_EQ(hi, 40000);
}

TEST(ServoDerive, TravelBeyondTwoToTheTwentyFourCountsIsRefused)
{
    servo_params_t p = defaults();
    p.enc_mm_per_count = 1.0e-6f;
    p.pos_min_mm = -16.0f;
    p.pos_max_mm = 16.0f;
    EXPECT_EQ(params_check(&p), SERVO_OK);
    p.pos_max_mm = 17.0f; // 1.7e7 counts > 2^24
    EXPECT_EQ(params_check(&p), SERVO_E_RANGE);
}

// The S-curve window must fit the profile's ring at the rate: MOVE_PROFILE_MA_MAX ticks at most.
TEST(ServoDerive, JerkWindowMustFitTheProfileAtTheRate)
{
    servo_params_t p = defaults();
    EXPECT_EQ(servo_derive_check(&p, 100), SERVO_OK);
    const int32_t rate = 10000;
    p.move_jerk_time_s = (float)MOVE_PROFILE_MA_MAX / (float)rate;
    EXPECT_EQ(servo_derive_check(&p, rate), SERVO_OK) << "exactly the capacity";
    p.move_jerk_time_s = (float)(MOVE_PROFILE_MA_MAX + 1) / (float)rate;
    EXPECT_EQ(servo_derive_check(&p, rate), SERVO_E_RANGE);
}

// A path is accepted when N is an integer and its sampled velocity 2 A sin(pi/N)/Ts and range fit.
TEST(ServoDerive, TrackingRequestNeedsAnIntegerPeriodAndAPathWithinTheLimits)
{
    const servo_params_t p = defaults(); // 100 mm/s, 200 mm/s^2, +-200 mm
    servo_trk_req_t q{};
    EXPECT_EQ(servo_derive_tracking(&p, 100, 1.0f, 0.25f, 0.0f, &q), SERVO_OK);
    EXPECT_EQ(q.n, 400);
    EXPECT_EQ(q.ready, 1);
    EXPECT_EQ(q.frac_q8, 0);
    // 0.3 Hz: N = 333.33 to 1/256 tick, 333 + 85/256 (the nearest: 85.33).
    EXPECT_EQ(servo_derive_tracking(&p, 100, 1.0f, 0.3f, 0.0f, &q), SERVO_OK);
    EXPECT_EQ(q.n, 333);
    EXPECT_EQ(q.frac_q8, 85);
    // 1/(f Ts) = 1.5: a fractional period needs N >= 2 (the law's read of s[k+1-N]).
    EXPECT_EQ(servo_derive_tracking(&p, 100, 0.1f, 100.0f / 1.5f, 0.0f, &q), SERVO_E_N_RANGE);
    // fir9 reads N - 1 - 4 ticks back: N = 5 is too short, 6 fits (A small enough for the limits).
    servo_params_t pq = p;
    pq.q_filter = SMRC_Q_FIR9;
    EXPECT_EQ(servo_derive_tracking(&pq, 100, 0.01f, 20.0f, 0.0f, &q), SERVO_E_N_RANGE);
    EXPECT_EQ(servo_derive_tracking(&pq, 100, 0.01f, 100.0f / 6.0f, 0.0f, &q), SERVO_OK);
    EXPECT_EQ(q.n, 6);
    EXPECT_EQ(servo_derive_tracking(&p, 100, 1.0f, 100.0f, 0.0f, &q), SERVO_E_N_RANGE);
    EXPECT_EQ(servo_derive_tracking(&p, 100, 1.0f, 100.0f / (float)(SERVO_N_MAX + 1), 0.0f, &q), SERVO_E_N_RANGE);
    EXPECT_EQ(servo_derive_tracking(&p, 100, -1.0f, 0.25f, 0.0f, &q), SERVO_E_RANGE);
    EXPECT_EQ(servo_derive_tracking(&p, 100, NAN, 0.25f, 0.0f, &q), SERVO_E_NOT_FINITE);
    EXPECT_EQ(servo_derive_tracking(&p, 100, 1.0f, 0.25f, 199.5f, &q), SERVO_E_RANGE) << "crest beyond pos_max";
    // Velocity: at N = 400 (0.25 Hz) the sampled path moves 2 A sin(pi/400) per tick; v_max is
    // reached at A = 63.7 mm, where the acceleration is 157 mm/s^2 (inside 200).
    const double a_v = 100.0 * 0.01 / (2.0 * std::sin(M_PI / 400.0));
    EXPECT_EQ(servo_derive_tracking(&p, 100, (float)(a_v * 0.999), 0.25f, 0.0f, &q), SERVO_OK);
    EXPECT_EQ(servo_derive_tracking(&p, 100, (float)(a_v * 1.001), 0.25f, 0.0f, &q), SERVO_E_RANGE);
    // Acceleration: at N = 100 (1 Hz), 4 A sin^2(pi/100) / Ts^2 reaches 200 mm/s^2 at A = 5.07 mm.
    const double a_a = 200.0 * 1e-4 / (4.0 * std::pow(std::sin(M_PI / 100.0), 2));
    EXPECT_EQ(servo_derive_tracking(&p, 100, (float)(a_a * 0.999), 1.0f, 0.0f, &q), SERVO_OK);
    EXPECT_EQ(servo_derive_tracking(&p, 100, (float)(a_a * 1.001), 1.0f, 0.0f, &q), SERVO_E_RANGE);
}

TEST(ServoDerive, RunTimeConfigurationFollowsTheParameters)
{
    servo_params_t p = defaults();
    p.host_timeout_s = 0.004f;
    servo_trk_req_t none{};
    servo_rt_t rt{};
    servo_derive(&p, &none, 100, &rt);
    EXPECT_EQ(rt.host_timeout_ticks, 1);
    EXPECT_EQ(rt.trk.gains.period_n, 1);
    EXPECT_EQ(rt.meter_window, 100) << "one second without a path";
    EXPECT_EQ(rt.enc_jump_counts, 4001) << "2000 mm/s * 0.01 s / 5 um + 1";
    servo_trk_req_t q{};
    ASSERT_EQ(servo_derive_tracking(&p, 100, 1.0f, 0.5f, 0.0f, &q), SERVO_OK);
    servo_derive(&p, &q, 100, &rt);
    EXPECT_EQ(rt.trk.gains.period_n, 200);
    EXPECT_EQ(rt.meter_window, 200);
    EXPECT_EQ(rt.trk.gains.dstar, p.dstar_mm);
    EXPECT_EQ(rt.smc.gains.dstar, p.d1star_mm);
    EXPECT_EQ(rt.prof.ma_len, 5) << "0.05 s at 100 Hz";
}

// The transition table, written out from the README's state diagram (an independent copy of
// the specification, not of the code): next state, or -1 where the event is refused.
TEST(ServoMode, TransitionTableIsTheSpecifiedOne)
{
    enum : int { D = SERVO_STATE_DISABLED, H = SERVO_STATE_HOLD, P = SERVO_STATE_POSITIONING,
                 T = SERVO_STATE_TRACKING, S = SERVO_STATE_STOPPING, F = SERVO_STATE_FAULT, X = -1 };
    // ENABLE DISABLE CLEAR HOLD POSITION TRACK MOVE FAULT HOST_LOST STOPPED STALL
    // (STALL: the stall monitor's feedback-loss stop, from every state that drives the axis)
    const int spec[6][SERVO_EV_COUNT] = {
        /* D */ {H, D, D, X, X, X, X, F, D, D, D},
        /* H */ {H, D, H, H, P, T, P, F, S, H, S},
        /* P */ {P, D, P, H, P, T, P, F, S, P, S},
        /* T */ {T, D, T, H, P, T, P, F, S, T, S},
        /* S */ {X, F, X, X, X, X, X, F, S, F, S},
        /* F */ {X, F, D, X, X, X, X, F, F, F, F},
    };
    for (int st = 0; st < 6; ++st) {
        for (int ev = 0; ev < SERVO_EV_COUNT; ++ev) {
            const int want = (spec[st][ev] == X) ? st : spec[st][ev];
            EXPECT_EQ((int)servo_mode_next((servo_state_t)st, (servo_event_t)ev), want) << "state " << st << " event " << ev;
        }
    }
}

} // namespace
