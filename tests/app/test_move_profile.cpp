// SPDX-License-Identifier: MIT
// The jerk-limited move profile (move_profile.h) on its own: every move lands, exactly and within
// the time-optimal time plus the averaging window, at every accepted rate and position; the jerk
// time is honoured up to MOVE_PROFILE_MA_MAX ticks; the O(1) running mean is exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

extern "C" {
#include "servo/app/move_profile.h"
}

namespace {

// Time of the time-optimal move (continuous time: |v| <= vm, |acceleration| <= a) from remaining
// distance d = target - p and velocity v to rest at the target.
double t_opt(double d, double v, double vm, double a)
{
    if (d < 0.0) {
        d = -d;
        v = -v;
    }
    if (v < 0.0) { // moving away: brake to rest first, then from rest
        return -v / a + t_opt(d + v * v / (2.0 * a), 0.0, vm, a);
    }
    const double d_stop = v * v / (2.0 * a);
    if (d_stop > d) { // cannot stop in time: brake to rest past the target, then come back
        return v / a + t_opt(d_stop - d, 0.0, vm, a);
    }
    if (v > vm) { // faster than allowed: brake to vm, cruise, brake
        const double d1 = (v * v - vm * vm) / (2.0 * a);
        return (v - vm) / a + (d - d1 - vm * vm / (2.0 * a)) / vm + vm / a;
    }
    const double v_peak = std::sqrt(a * d + v * v / 2.0);
    if (v_peak <= vm) { // triangle
        return (v_peak - v) / a + v_peak / a;
    }
    const double d_acc = (vm * vm - v * v) / (2.0 * a);
    const double d_dec = vm * vm / (2.0 * a);
    return (vm - v) / a + (d - d_acc - d_dec) / vm + vm / a;
}

// Ticks within which move_profile_done() must become true, from the inner trapezoid's present
// state, for a move of time-optimal time t_s:
//   ceil(t_s / ts)   the time-optimal trapezoid, in whole ticks. The discrete trapezoid applies each
//                    new speed for the whole tick, so each of its ramps runs half a tick ahead of
//                    the continuous one: it is never slower;
//   + 1              the landing tick (a last partial step, which the continuous one does not have);
//   + (m - 1)        the average window filling with the target after the landing;
//   + 1              the exact (chord) braking curve lies below the smooth one by less than
//                    a_max Ts: up to one more tick;
//   + t_s / ts 2^-15 the inner position is a pair of floats, exact to 2^-48 of |p| <= 2^14 mm per
//                    tick; against the shortest step in range (0.1 mm/s at 40 kHz, 2^-18.6 mm) the
//                    distance covered, hence the time, is within 2^-15.4 of the plan.
long tick_bound(double t_s, double ts, int32_t m)
{
    const double n = t_s / ts;
    return static_cast<long>(std::ceil(n)) + 1 + (m - 1) + 1 + static_cast<long>(std::ceil(n * std::ldexp(1.0, -15)));
}

// Steps until done or limit ticks; returns the ticks stepped.
long run_until_done(move_profile_t *mp, long limit)
{
    long k = 0;
    while (k < limit && !move_profile_done(mp)) {
        (void)move_profile_step(mp);
        ++k;
    }
    return k;
}

double inner_pos(const move_profile_t &mp)
{
    return static_cast<double>(mp.p_raw_mm) + static_cast<double>(mp.p_lo_mm);
}

double inner_vel(const move_profile_t &mp)
{
    return (static_cast<double>(mp.step_mm) + static_cast<double>(mp.step_lo_mm)) / static_cast<double>(mp.lim.ts_s);
}

// Limits with the jerk time in ticks as the drive derives it.
move_profile_limits_t limits(float rate_hz, float v_max, float a_max, float jerk_s)
{
    const float ts = 1.0f / rate_hz;
    const int32_t m = std::min<int32_t>(move_profile_ma_len_for(jerk_s, ts), MOVE_PROFILE_MA_MAX);
    return move_profile_limits_t{v_max, a_max, m, ts};
}

move_profile_t g_mp; // 8 KiB of ring: static, as the firmware holds it

// Defect 4, as reported: at 20 kHz (100 mm/s, 200 mm/s^2, 0.05 s jerk time) a move from 200 to
// 200.5 mm ended 1.5e-5 mm past the target at -0.073 mm/s and never became done (its steps fell
// below half an ulp of 200 mm); likewise at 10 kHz near 1000 mm (1000 to 1000.25 mm: 1.2e-4 mm
// past at -0.21 mm/s; 140 of 240 such moves of 0.05 .. 2 mm either way from +-1000 and 200 mm).
TEST(MoveProfileLanding, ShortMovesNearTwoHundredAtTwentyKilohertzAndNearAThousandAtTen)
{
    struct Move {
        float rate_hz, p0, target;
    };
    for (const Move mv : {Move{20000.0f, 200.0f, 200.5f}, Move{10000.0f, 1000.0f, 1000.25f},
                          Move{10000.0f, -1000.0f, -1000.05f}}) {
        const move_profile_limits_t lim = limits(mv.rate_hz, 100.0f, 200.0f, 0.05f);
        move_profile_start(&g_mp, &lim, mv.p0, 0.0f);
        move_profile_set_target(&g_mp, mv.target);
        const long bound = tick_bound(t_opt(mv.target - mv.p0, 0.0, 100.0, 200.0), lim.ts_s, lim.ma_len);
        const long k = run_until_done(&g_mp, bound + 1);
        EXPECT_LE(k, bound) << mv.rate_hz << " Hz: p - target " << inner_pos(g_mp) - mv.target
                            << " mm, v " << g_mp.v_raw_mm_s << " mm/s";
        EXPECT_TRUE(move_profile_done(&g_mp));
        EXPECT_EQ(g_mp.out_mm, mv.target);
        EXPECT_EQ(g_mp.lim.ma_len, static_cast<int32_t>(std::lround(0.05 * mv.rate_hz))) << "not capped";
    }
}

// Every move of the parameter ranges finishes with the output equal to the target, within the
// bound: rates 100 Hz .. 40 kHz; start and target near 0, +-200, +-1000 and +-10000 mm, both
// directions; v_max 0.1 .. 10000 mm/s and a_max 0.1 .. 1e6 mm/s^2 including the four corners;
// jerk time 0 (the trapezoid) and 0.05 s. Long distances at low rates, short ones at high rates;
// a move longer than kMaxTicks is left to a lower rate (the rest of the grid covers its limits).
class MoveProfileGrid : public ::testing::TestWithParam<float> {};

TEST_P(MoveProfileGrid, EveryMoveFinishesExactlyWithinTheTimeOptimalBound)
{
    const float rate = GetParam();
    constexpr double kMaxTicks = 2.0e5;
    const std::vector<double> dists = (rate <= 100.0f)    ? std::vector<double>{0.5, 20.0, 2000.0, 20000.0}
                                      : (rate <= 1000.0f) ? std::vector<double>{0.01, 1.0, 200.0}
                                      : (rate <= 10000.0f) ? std::vector<double>{1e-3, 0.5, 10.0}
                                      : (rate <= 20000.0f) ? std::vector<double>{1e-4, 0.5, 2.0}
                                                           : std::vector<double>{1e-5, 0.05, 1.0};
    struct Lim {
        float v, a;
    };
    const Lim lims[] = {{0.1f, 0.1f}, {0.1f, 1.0e6f}, {10000.0f, 0.1f}, {10000.0f, 1.0e6f},
                        {100.0f, 200.0f}, {3.0f, 30000.0f}, {700.0f, 5.0f}};
    const float centres[] = {0.0f, 200.0f, -200.0f, 1000.0f, -1000.0f, 10000.0f, -10000.0f};
    int moves = 0;
    long worst_slack = -1000000000L;
    for (const Lim l : lims) {
        for (const float jerk_s : {0.0f, 0.05f}) {
            const move_profile_limits_t lim = limits(rate, l.v, l.a, jerk_s);
            for (const float c : centres) {
                for (const double d : dists) {
                    for (const int dir : {1, -1}) {
                        // Centred on c, shifted inside the soft-limit range.
                        double lo = c - d / 2.0, hi = c + d / 2.0;
                        const double shift = std::max(0.0, hi - 10000.0) - std::max(0.0, -10000.0 - lo);
                        lo -= shift;
                        hi -= shift;
                        const float p0 = static_cast<float>(dir > 0 ? lo : hi);
                        const float target = static_cast<float>(dir > 0 ? hi : lo);
                        const double t = t_opt(static_cast<double>(target) - p0, 0.0, l.v, l.a);
                        if (t / lim.ts_s > kMaxTicks) {
                            continue;
                        }
                        move_profile_start(&g_mp, &lim, p0, 0.0f);
                        move_profile_set_target(&g_mp, target);
                        const long bound = tick_bound(t, lim.ts_s, lim.ma_len);
                        // Stepped here rather than by run_until_done: the output never passes the
                        // target (the braking curve is exact and the mean never leaves the
                        // window's range), so a soft limit at the target is never exceeded.
                        long k = 0;
                        double past = 0.0;
                        while (k < bound + 1 && !move_profile_done(&g_mp)) {
                            const double out = move_profile_step(&g_mp);
                            past = std::max(past, (dir > 0) ? (out - target) : (target - out));
                            ++k;
                        }
                        ++moves;
                        ASSERT_LE(past, 0.0) << "v_max " << l.v << " a_max " << l.a << " m " << lim.ma_len
                                             << " from " << p0 << " to " << target;
                        worst_slack = std::max(worst_slack, k - (static_cast<long>(std::ceil(t / lim.ts_s)) + lim.ma_len));
                        ASSERT_LE(k, bound) << "v_max " << l.v << " a_max " << l.a << " m " << lim.ma_len << " from "
                                            << p0 << " to " << target << ": p - target "
                                            << inner_pos(g_mp) - target << " mm, v " << g_mp.v_raw_mm_s;
                        ASSERT_EQ(g_mp.out_mm, target) << "from " << p0;
                    }
                }
            }
        }
    }
    EXPECT_GT(moves, 250);
    RecordProperty("moves", moves);
    RecordProperty("worst_ticks_over_time_optimal_plus_window", static_cast<int>(worst_slack));
}

INSTANTIATE_TEST_SUITE_P(Rates, MoveProfileGrid, ::testing::Values(100.0f, 1000.0f, 10000.0f, 20000.0f, 40000.0f),
                         [](const ::testing::TestParamInfo<float> &i) {
                             return std::to_string(static_cast<int>(i.param)) + "Hz";
                         });

// Landing is certain whatever happens during the move: a start moving away from the target
// (or toward it too fast to stop), a new target mid-move (behind, ahead within the braking
// distance, far), a stop and then a new target, a new target just after landing. The bound is
// taken from the inner trapezoid's state when the last target is set.
TEST(MoveProfileLanding, LandsAfterStartsMovingAwayTargetChangesAndStops)
{
    std::mt19937 rng(20240607u);
    auto uni = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    auto log_uni = [&uni](double lo, double hi) { return std::exp(uni(std::log(lo), std::log(hi))); };
    const float rates[] = {100.0f, 1000.0f, 10000.0f, 20000.0f, 40000.0f};
    const float centres[] = {0.0f, 200.0f, -200.0f, 1000.0f, -1000.0f, 9990.0f, -9990.0f};
    constexpr double kMaxTicks = 1.0e5;
    int moves = 0;
    for (int i = 0; moves < 400 && i < 100000; ++i) {
        const float rate = rates[i % 5];
        float v_max = static_cast<float>(log_uni(0.1, 10000.0));
        float a_max = static_cast<float>(log_uni(0.1, 1.0e6));
        if (i % 7 == 0) {
            v_max = (i % 2 == 0) ? 0.1f : 10000.0f;
        }
        if (i % 11 == 0) {
            a_max = (i % 3 == 0) ? 0.1f : 1.0e6f;
        }
        const move_profile_limits_t lim = limits(rate, v_max, a_max, static_cast<float>(uni(0.0, 0.06)));
        const double ts = lim.ts_s;
        const double d_scale = std::min(5.0, std::max(1e-4, v_max * kMaxTicks * ts / 8.0));
        const float c = centres[rng() % 7];
        const float p0 = c + static_cast<float>(uni(-d_scale, d_scale));
        const float target1 = c + static_cast<float>(uni(-d_scale, d_scale));
        const float target2 = c + static_cast<float>(uni(-d_scale, d_scale));
        const float v0 = static_cast<float>(uni(-1.0, 1.0) * v_max); // away from or toward target1
        const int scenario = i % 4; // 0: start moving; 1: retarget mid-move; 2: stop, then retarget;
                                    // 3: retarget just after landing
        move_profile_start(&g_mp, &lim, p0, v0);
        move_profile_set_target(&g_mp, target1);
        const double t1 = t_opt(target1 - inner_pos(g_mp), v0, v_max, a_max);
        if (t1 / ts > kMaxTicks) {
            continue;
        }
        float target = target1;
        if (scenario == 1 || scenario == 2) {
            const long k_change = static_cast<long>(uni(0.0, 1.0) * t1 / ts);
            for (long k = 0; k < k_change; ++k) {
                (void)move_profile_step(&g_mp);
            }
            if (scenario == 2) {
                move_profile_stop(&g_mp);
                const long k_stop = static_cast<long>(uni(0.0, 1.5) * std::fabs(inner_vel(g_mp)) / a_max / ts);
                for (long k = 0; k < k_stop; ++k) {
                    (void)move_profile_step(&g_mp);
                }
            }
            target = target2;
            move_profile_set_target(&g_mp, target);
        } else if (scenario == 3) {
            long k = 0;
            while (k < 2 * kMaxTicks && !(g_mp.v_raw_mm_s == 0.0f && g_mp.p_raw_mm == target1)) {
                (void)move_profile_step(&g_mp);
                ++k;
            }
            ASSERT_EQ(g_mp.p_raw_mm, target1) << "landed first";
            target = target2;
            move_profile_set_target(&g_mp, target);
        }
        const double t = t_opt(target - inner_pos(g_mp), inner_vel(g_mp), v_max, a_max);
        const long bound = tick_bound(t, ts, lim.ma_len);
        const long k = run_until_done(&g_mp, bound + 1);
        ++moves;
        ASSERT_LE(k, bound) << "scenario " << scenario << " rate " << rate << " v_max " << v_max << " a_max "
                            << a_max << " m " << lim.ma_len << " p0 " << p0 << " v0 " << v0 << " target1 "
                            << target1 << " target " << target << ": p - target "
                            << inner_pos(g_mp) - target << ", v " << g_mp.v_raw_mm_s;
        ASSERT_EQ(g_mp.out_mm, target);
    }
    EXPECT_EQ(moves, 400);
}

// The inner trapezoid's steps (exact, from its float-pair position) change by at most a_max Ts^2
// per tick (+0.1 %, plus the float rounding of the step itself) and never exceed v_max Ts
// (+0.01 %), whatever happens: starts while moving, new targets mid-move and right after
// landing, stops.
TEST(MoveProfileLimits, InnerStepsKeepTheLimitsThroughTargetChanges)
{
    std::mt19937 rng(7u);
    auto uni = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    double worst_dv = 0.0, worst_v = 0.0;
    for (int i = 0; i < 200; ++i) {
        const float rate = (i % 2 == 0) ? 100.0f : 1000.0f;
        const float v_max = static_cast<float>(uni(1.0, 200.0));
        const float a_max = static_cast<float>(uni(10.0, 2000.0));
        const move_profile_limits_t lim = limits(rate, v_max, a_max, 0.02f);
        const double ts = lim.ts_s, du = static_cast<double>(a_max) * ts * ts, u_max = static_cast<double>(v_max) * ts;
        const float v0 = static_cast<float>(uni(-1.0, 1.0) * v_max);
        move_profile_start(&g_mp, &lim, static_cast<float>(uni(-5.0, 5.0)), v0);
        double p_prev = inner_pos(g_mp), u_prev = static_cast<double>(v0) * ts;
        bool landed = false;
        for (int k = 0; k < 200000 && !(landed && move_profile_done(&g_mp)); ++k) {
            if (k % 97 == 0 && !landed) {
                if (rng() % 5 == 0) {
                    move_profile_stop(&g_mp);
                } else {
                    move_profile_set_target(&g_mp, static_cast<float>(uni(-5.0, 5.0)));
                }
            }
            if (k > 2000 && !landed) { // a last target; and one more just after it lands
                move_profile_set_target(&g_mp, 1.0f);
                landed = g_mp.p_raw_mm == 1.0f && g_mp.v_raw_mm_s == 0.0f;
                if (landed) {
                    move_profile_set_target(&g_mp, -1.0f);
                }
            }
            (void)move_profile_step(&g_mp);
            const double p = inner_pos(g_mp), u = p - p_prev;
            // The goal step is a float: it is set to within 2^-24 of itself, hence the allowance.
            const double rounding = std::ldexp(std::max(std::fabs(u), std::fabs(u_prev)), -22);
            worst_dv = std::max(worst_dv, (std::fabs(u - u_prev) - rounding) / du);
            worst_v = std::max(worst_v, std::fabs(u) / u_max);
            p_prev = p;
            u_prev = u;
        }
        ASSERT_TRUE(move_profile_done(&g_mp)) << i;
        EXPECT_EQ(g_mp.out_mm, -1.0f);
    }
    EXPECT_LE(worst_dv, 1.001 + 1e-6);
    EXPECT_LE(worst_v, 1.0001 + 1e-6);
    RecordProperty("worst_step_change_over_a_max_ts2", std::to_string(worst_dv));
    RecordProperty("worst_step_over_v_max_ts", std::to_string(worst_v));
}

// Defect 8: the jerk time was capped at 64 ticks (0.05 s at 10 kHz is 500: 7.8 times the jerk).
// With ma_len = 500 at 10 kHz the output's jerk is a_max / (ma_len Ts) = 4000 mm/s^3. One tick's
// third difference is jerk Ts^3 = 4e-9 mm, below a float's resolution at 2 mm (2.4e-7), so the
// jerk is measured by third differences over h = 50 ticks: exact where the jerk is constant over
// 3h = 150 ticks (the ramps last 500), noise 8 x 2.4e-7 / (h Ts)^3 = 15 mm/s^3 (0.4 %). The move
// (-2 to 2 mm at 20 mm/s, 200 mm/s^2) accelerates for 1000 ticks and cruises for 1000, so each
// ramp is a step of a_max alone. Velocity and acceleration are checked over h ticks likewise.
TEST(MoveProfileJerk, JerkIsAMaxOverTheJerkTimeAtFiveHundredTicks)
{
    const float v_max = 20.0f, a_max = 200.0f;
    const move_profile_limits_t lim{v_max, a_max, move_profile_ma_len_for(0.05f, 1.0e-4f), 1.0e-4f};
    ASSERT_EQ(lim.ma_len, 500);
    const double ts = lim.ts_s;
    move_profile_start(&g_mp, &lim, -2.0f, 0.0f);
    EXPECT_EQ(g_mp.lim.ma_len, 500) << "not capped";
    move_profile_set_target(&g_mp, 2.0f);
    std::vector<double> p{-2.0};
    for (int k = 0; k < 20000 && !move_profile_done(&g_mp); ++k) {
        p.push_back(move_profile_step(&g_mp));
    }
    ASSERT_TRUE(move_profile_done(&g_mp));
    EXPECT_EQ(p.back(), 2.0);
    const int h = 50;
    const double ht = h * ts;
    double j_max = 0.0, a_peak = 0.0, v_peak = 0.0;
    for (size_t k = 3 * h; k < p.size(); ++k) {
        const double d3 = p[k] - 3.0 * p[k - h] + 3.0 * p[k - 2 * h] - p[k - 3 * h];
        j_max = std::max(j_max, std::fabs(d3) / (ht * ht * ht));
        const double d2 = p[k] - 2.0 * p[k - h] + p[k - 2 * h];
        a_peak = std::max(a_peak, std::fabs(d2) / (ht * ht));
        v_peak = std::max(v_peak, std::fabs(p[k] - p[k - h]) / ht);
    }
    const double jerk = a_max / (lim.ma_len * ts);
    RecordProperty("jerk_over_a_max_per_jerk_time", std::to_string(j_max / jerk));
    RecordProperty("a_peak_over_a_max", std::to_string(a_peak / a_max));
    RecordProperty("v_peak_over_v_max", std::to_string(v_peak / v_max));
    EXPECT_NEAR(j_max / jerk, 1.0, 0.03) << "jerk " << j_max << " mm/s^3, a_max/(ma_len Ts) = " << jerk;
    EXPECT_NEAR(a_peak / a_max, 1.0, 0.005);
    EXPECT_LE(a_peak, a_max * 1.002);
    EXPECT_LE(v_peak, v_max * 1.0002);
    // Time-optimal trapezoid (0.3 s) plus the window (0.05 s).
    EXPECT_LE(static_cast<long>(p.size()) - 1, tick_bound(t_opt(4.0, 0.0, v_max, a_max), ts, lim.ma_len));
}

// The tick count of a jerk time, for the caller's refusal, and the defensive clamp of start.
TEST(MoveProfileJerk, MaLenForIsTheJerkTimeInTicksAndStartClampsIntoTheRing)
{
    EXPECT_EQ(move_profile_ma_len_for(0.05f, 1.0e-4f), 500);
    EXPECT_EQ(move_profile_ma_len_for(0.05f, 1.0f / 20000.0f), 1000);
    EXPECT_EQ(move_profile_ma_len_for(0.5f, 1.0f / 4000.0f), 2000);
    EXPECT_LE(move_profile_ma_len_for(0.5f, 1.0f / 4000.0f), MOVE_PROFILE_MA_MAX) << "0.5 s fits up to 4 kHz";
    EXPECT_LE(move_profile_ma_len_for(0.051f, 1.0f / 40000.0f), MOVE_PROFILE_MA_MAX) << "51 ms fits at 40 kHz";
    EXPECT_GT(move_profile_ma_len_for(0.5f, 1.0e-4f), MOVE_PROFILE_MA_MAX) << "0.5 s at 10 kHz: refuse";
    EXPECT_EQ(move_profile_ma_len_for(0.0f, 1.0e-4f), 1) << "no jerk limit: the trapezoid";
    EXPECT_EQ(move_profile_ma_len_for(0.4e-4f, 1.0e-4f), 1);
    EXPECT_EQ(move_profile_ma_len_for(0.6e-4f, 1.0e-4f), 1);
    EXPECT_EQ(move_profile_ma_len_for(1.6e-4f, 1.0e-4f), 2);
    EXPECT_GT(move_profile_ma_len_for(-0.01f, 1.0e-4f), MOVE_PROFILE_MA_MAX);
    EXPECT_GT(move_profile_ma_len_for(NAN, 1.0e-4f), MOVE_PROFILE_MA_MAX);
    EXPECT_GT(move_profile_ma_len_for(0.05f, 0.0f), MOVE_PROFILE_MA_MAX);
    EXPECT_GT(move_profile_ma_len_for(INFINITY, 1.0e-4f), MOVE_PROFILE_MA_MAX);

    move_profile_limits_t lim{100.0f, 200.0f, 5000, 1.0e-4f};
    move_profile_start(&g_mp, &lim, 0.0f, 0.0f);
    EXPECT_EQ(g_mp.lim.ma_len, MOVE_PROFILE_MA_MAX);
    lim.ma_len = 0;
    move_profile_start(&g_mp, &lim, 0.0f, 0.0f);
    EXPECT_EQ(g_mp.lim.ma_len, 1);
}

// The running sum is exact: after a million ticks of moves near +-10000 mm and 0 with the longest
// window, the output is the mean of the window's floats to within 2^-30 mm (fixed point) plus one
// float rounding (half an ulp), with no drift. At rest it is the target.
TEST(MoveProfileMean, RunningMeanIsTheWindowsMeanAfterAMillionTicks)
{
    const move_profile_limits_t lim{5000.0f, 20000.0f, MOVE_PROFILE_MA_MAX, 1.0f / 40000.0f};
    const int32_t m = MOVE_PROFILE_MA_MAX;
    move_profile_start(&g_mp, &lim, 9999.0f, 0.0f);
    const float targets[] = {-9999.5f, 9999.75f, 0.125f, -3.0f, 10000.0f, -10000.0f, 1.0e-3f};
    double worst = 0.0;
    int checked = 0;
    for (long k = 0; k < 1000000; ++k) {
        if (k % 150000 == 0) {
            move_profile_set_target(&g_mp, targets[(k / 150000) % 7]);
        }
        const float out = move_profile_step(&g_mp);
        if (k >= m && k % 1009 == 0) {
            double sum = 0.0;
            for (int32_t j = 0; j < m; ++j) {
                sum += std::ldexp(static_cast<double>(g_mp.ring_q[j]), -30); // q(): exact here
            }
            const double mean = sum / m;
            const double ulp = std::ldexp(1.0, std::ilogb(std::max(std::fabs(mean), 1e-30)) - 23);
            worst = std::max(worst, std::fabs(out - mean) / (std::ldexp(1.0, -30) + 0.5 * ulp));
            ++checked;
        }
    }
    EXPECT_LE(worst, 1.0) << "in units of 2^-30 mm + half an ulp";
    EXPECT_GT(checked, 900);
    move_profile_set_target(&g_mp, 1234.5f);
    EXPECT_LE(run_until_done(&g_mp, 200000), 200000);
    EXPECT_EQ(g_mp.out_mm, 1234.5f);
}

// Bumpless start with the longest window: the implicit ramp (start is O(1)) makes the first
// outputs continue p0 at v0, and the acceleration then stays within a_max (measured over h = 20
// ticks: float outputs near 25 mm, 1.5 ulp each, resolve 6 x 2^-19 / (h Ts)^2 = 0.5 mm/s^2).
TEST(MoveProfileMean, StartWhileMovingIsBumplessWithTheLongestWindow)
{
    const float rate = 4000.0f, v0 = 50.0f, a_max = 200.0f;
    const move_profile_limits_t lim = limits(rate, 100.0f, a_max, 0.5f);
    ASSERT_EQ(lim.ma_len, 2000);
    const double ts = lim.ts_s;
    EXPECT_EQ(move_profile_start(&g_mp, &lim, 5.0f, v0), 5.0f);
    move_profile_set_target(&g_mp, -20.0f); // behind: it brakes, reverses and lands
    std::vector<double> p{5.0};
    for (int k = 0; k < 200000 && !move_profile_done(&g_mp); ++k) {
        p.push_back(move_profile_step(&g_mp));
    }
    EXPECT_TRUE(move_profile_done(&g_mp));
    EXPECT_EQ(g_mp.out_mm, -20.0f);
    EXPECT_NEAR((p[1] - p[0]) / ts, v0, 0.01) << "entry velocity kept";
    EXPECT_NEAR((p[2] - p[1]) / ts, v0, 0.01);
    const int h = 20;
    const double ht = h * ts;
    double a_peak = 0.0;
    std::vector<double> before; // the axis before the start, moving at v0
    for (int j = 2 * h; j > 0; --j) {
        before.push_back(5.0 - v0 * ts * j);
    }
    p.insert(p.begin(), before.begin(), before.end());
    for (size_t k = 2 * h; k < p.size(); k += 1) {
        a_peak = std::max(a_peak, std::fabs(p[k] - 2.0 * p[k - h] + p[k - 2 * h]) / (ht * ht));
    }
    EXPECT_LE(a_peak, a_max * 1.002 + 0.5);
    EXPECT_GT(a_peak, a_max * 0.99);
}

// The window read from its head (slot head is the oldest), as values: what the sum and every later
// output depend on, whatever the head.
static bool same_window(const move_profile_t &a, const move_profile_t &b)
{
    const int32_t m = a.lim.ma_len;
    for (int32_t j = 0; j < m; ++j) {
        if (!(a.ring_q[(a.head + j) % m] == b.ring_q[(b.head + j) % m])) {
            return false;
        }
    }
    return true;
}

// The state without the window's rotation (head) and contents (compared by same_window).
static move_profile_t without_window(const move_profile_t &a)
{
    static move_profile_t c;
    std::memcpy(&c, &a, sizeof c);
    std::memset(c.ring_q, 0, sizeof c.ring_q);
    c.head = 0;
    return c;
}

// Issue 19: at rest the step is the output alone (inline, rest set) and a start at rest takes the
// at-rest path while its window fills; either gives the full step's outputs bit for bit and leaves
// its state but for the window's rotation: a copy stepped by move_profile_step_full with rest
// cleared stays equal, byte for byte but head and ring, to the profile stepped by
// move_profile_step, and its window read from the head holds the same values, through starts at
// rest and moving, moves, landings, target changes and stops.
TEST(MoveProfileRest, RestPathLeavesTheFullStepsState)
{
    static move_profile_t fast;
    static move_profile_t full;
    for (const int32_t m : {1, 2, 5, 40}) {
        const move_profile_limits_t lim = {100.0f, 200.0f, m, 0.001f};
        std::memset(&fast, 0, sizeof fast);
        std::memset(&full, 0, sizeof full);
        (void)move_profile_start(&fast, &lim, 3.0f, 0.0f);
        (void)move_profile_start(&full, &lim, 3.0f, 0.0f);
        int rest_ticks = 0;
        for (int k = 0; k < 6000; ++k) {
            if (k == 300) {
                move_profile_set_target(&fast, 4.5f);
                move_profile_set_target(&full, 4.5f);
            } else if (k == 1500) {
                move_profile_set_target(&fast, -0.0f);
                move_profile_set_target(&full, -0.0f);
            } else if (k == 1530) {
                move_profile_stop(&fast);
                move_profile_stop(&full);
            } else if (k == 3000) {
                (void)move_profile_start(&fast, &lim, 0.0f, 0.0f);
                (void)move_profile_start(&full, &lim, 0.0f, 0.0f);
            } else if (k == 3400) {
                (void)move_profile_start(&fast, &lim, 1.0f, 20.0f);
                (void)move_profile_start(&full, &lim, 1.0f, 20.0f);
            } else if (k == 4000) {
                move_profile_set_target(&fast, 1.0f);
                move_profile_set_target(&full, 1.0f);
            }
            rest_ticks += fast.rest ? 1 : 0;
            const float a = move_profile_step(&fast);
            full.rest = false;
            const float b = move_profile_step_full(&full);
            full.rest = fast.rest; // the flag only says which path the next step may take
            ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "m " << m << " tick " << k;
            const move_profile_t fast_s = without_window(fast);
            const move_profile_t full_s = without_window(full);
            ASSERT_EQ(std::memcmp(&fast_s, &full_s, sizeof fast_s), 0) << "m " << m << " tick " << k;
            ASSERT_TRUE(same_window(fast, full)) << "m " << m << " tick " << k;
        }
        EXPECT_GT(rest_ticks, 3000) << "m " << m << ": the rest path ran";
    }
}

// A start from prepared limits (the drive's: prepared by the background) is the start.
TEST(MoveProfileRest, PreparedStartIsTheStart)
{
    static move_profile_t a;
    static move_profile_t b;
    for (const move_profile_limits_t lim : {move_profile_limits_t{100.0f, 200.0f, 50, 0.001f},
                                            move_profile_limits_t{0.0f, 1.0e9f, 0, 2.0f},
                                            move_profile_limits_t{NAN, -1.0f, 5000, 1.0e-7f}}) {
        for (const float v0 : {0.0f, -0.0f, 37.5f, NAN}) {
            std::memset(&a, 0, sizeof a);
            std::memset(&b, 0, sizeof b);
            move_profile_prep_t prep;
            move_profile_prepare(&prep, &lim);
            const float ra = move_profile_start(&a, &lim, -12.25f, v0);
            const float rb = move_profile_start_prepared(&b, &prep, -12.25f, v0);
            ASSERT_EQ(std::memcmp(&ra, &rb, sizeof ra), 0);
            ASSERT_EQ(std::memcmp(&a, &b, sizeof a), 0) << "v0 " << v0;
        }
    }
}

} // namespace
