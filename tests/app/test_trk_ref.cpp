// SPDX-License-Identifier: MIT
// The tracking reference on its own: the approach to the path keeps the move limits and the soft
// limits over a grid of rates, start states and paths; the path is exact and N-periodic. The
// suite is named after the module, so that ctest -R trk selects it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <vector>

extern "C" {
#include "servo/app/trk_ref.h"
}

namespace {

// The profile that runs the approach (the drive's positioning profile; 8 KiB: static).
move_profile_t g_approach;

// The drive's defaults (params.c): move_v_max, move_a_max, move_jerk_time, soft limits.
constexpr float kVMax = 100.0f;
constexpr float kAMax = 200.0f;
constexpr float kJerkTime = 0.05f;
constexpr float kPosMin = -200.0f;
constexpr float kPosMax = 200.0f;
// The S-curve brakes at up to 1.001 a_max when above its braking curve (move_profile.h); the
// path's junction and float rounding of the second difference add a little: 0.5 % in all.
constexpr double kAccelTol = 1.005;

move_profile_limits_t limits(float rate_hz)
{
    const float ts = 1.0f / rate_hz;
    // As the drive derives it: ma_len = the jerk time in ticks (at most MOVE_PROFILE_MA_MAX).
    const int32_t m = std::min<int32_t>(static_cast<int32_t>(std::lround(kJerkTime * rate_hz)), MOVE_PROFILE_MA_MAX);
    return {kVMax, kAMax, m, ts};
}

int32_t period_ticks(float f_hz, float ts)
{
    return static_cast<int32_t>(std::lround(1.0 / (static_cast<double>(f_hz) * ts)));
}

uint32_t bits(float x)
{
    uint32_t u;
    std::memcpy(&u, &x, sizeof u);
    return u;
}

double ulp(double scale)
{
    const float s = static_cast<float>(std::fabs(scale));
    return static_cast<double>(std::nextafter(s, 3.0e38f) - s);
}

// Float rounding, in ulps of the largest magnitude involved ("scale": |r|, |offset| + A, widened
// by the S-curve's lead of its inner position). A sample's rounding is counted as kSampleUlp: the
// S-curve's output is a float mean of its window (one rounding or a few), the path's
// offset + A sin carries the sine's 2e-7 and two roundings. A first difference carries 2 such
// errors, a second 4. Moreover an inner position integrated in float may round by up to half an
// ulp per tick, coherently while v Ts changes slowly, so a second difference over a stride of s
// ticks is allowed s ulp more (a profile with compensated sums needs none of it). Over this grid
// kSampleUlp = 0.5 suffices with the compensated, fixed-point-mean profile and 2 did with the
// earlier float-summing one; 4 leaves room for changes inside it.
//
// Divided by Ts^2 the one-tick terms are small at 100 Hz (16 ulp(200 mm) = 2.4 mm/s^2) but
// swamp a_max at 1 kHz and 10 kHz (240 and 24 000 mm/s^2): a float reference carries no
// acceleration at that scale. So the acceleration is also measured over strides of 10 ms and
// 50 ms, (r[k+s] - 2 r[k] + r[k-s]) / (s Ts)^2: a triangular mean of the one-tick second
// differences, hence within a_max whenever they are, where the rounding shrinks as 1/s (at 10 kHz
// over 50 ms: 3 mm/s^2).
constexpr double kSampleUlp = 4.0;

// A run: the caller's reference history (cruising at v0 before entry: a consistent state of a
// profile moving at v0), the entry tick, the approach, then two periods on the path.
struct Trace {
    std::vector<float> r;     // r[0], r[1]: history; r[2]: trk_ref_enter's output
    size_t k_on = 0;          // index of the first path sample
    int32_t approach_ticks = 0;
    bool ended = false;
    // Peaks (mm/s, mm/s^2) and the largest excess over limit + rounding allowance (mm; <= 0 within).
    double v_peak = 0.0, v_excess = -1e30;
    double a_peak[3] = {0.0, 0.0, 0.0}, a_excess[3] = {-1e30, -1e30, -1e30}; // strides: 1 tick, 10 ms, 50 ms
    size_t stride[3] = {1, 1, 1};
    float r_min = 0.0f, r_max = 0.0f;
    bool path_exact = true, path_periodic = true, phase_ok = true, lands_exact = false;
};

Trace run_entry(float rate_hz, const trk_path_t &path, float p0, float v0, int32_t periods = 2)
{
    const move_profile_limits_t lim = limits(rate_hz);
    const float ts = lim.ts_s;
    Trace out;
    const double windows_s[3] = {0.0, 0.010, 0.050};
    for (int w = 0; w < 3; ++w) {
        out.stride[w] = static_cast<size_t>(std::max(1L, std::lround(windows_s[w] / ts)));
    }
    trk_ref_t t;
    out.r.push_back(p0 - 2.0f * v0 * ts);
    out.r.push_back(p0 - v0 * ts);
    out.r.push_back(trk_ref_enter(&t, &g_approach, &path, &lim, p0, v0));
    // Upper bound on the approach, from the limits: stop from v0 (|v0|/a), then a trapezoid over
    // at most |entry - p0| + the braking distance v0^2/(2a) + the averaging lead |v0| Ts (m-1)/2
    // (D/v + v/a bounds both the trapezoid and the triangle), then the ma_len-tick average settles,
    // plus the tick at rest on the entry point. Slack: 2 % and 10 ticks for the discrete profile
    // (its braking curve and landing take up to 0.4 % longer than the continuous one at 10 kHz).
    const double a = kAMax, v = kVMax, m = lim.ma_len;
    const double dist = std::fabs(static_cast<double>(path.offset_mm) - p0) + std::fabs(path.amp_mm) +
                        static_cast<double>(v0) * v0 / (2.0 * a) + std::fabs(v0) * ts * (m - 1.0) / 2.0;
    const double t_bound = std::fabs(v0) / a + dist / v + v / a;
    const int32_t tick_bound = static_cast<int32_t>(std::ceil(1.02 * t_bound / ts)) + lim.ma_len + 10;
    while (!trk_ref_on_path(&t) && out.approach_ticks <= tick_bound) {
        out.r.push_back(trk_ref_step(&t));
        out.approach_ticks += 1;
    }
    out.ended = trk_ref_on_path(&t);
    if (!out.ended) {
        return out;
    }
    out.k_on = out.r.size() - 1;
    const int32_t n = path.period_n;
    for (int32_t i = 0;; ++i) {
        const float r = out.r.back();
        const int32_t j = trk_ref_phase(&t);
        out.phase_ok = out.phase_ok && j == i % n && trk_ref_path_ticks(&t) == i + 1;
        out.path_exact = out.path_exact && bits(r) == bits(trk_ref_base(&t, j)) &&
                         bits(r) == bits(trk_ref_base(&t, i));
        if (i >= n) {
            out.path_periodic = out.path_periodic && bits(r) == bits(out.r[out.r.size() - 1 - static_cast<size_t>(n)]);
        }
        if (i + 1 >= periods * n) {
            break;
        }
        out.r.push_back(trk_ref_step(&t));
    }
    // Peaks over everything from the history through two periods.
    const std::vector<float> &r = out.r;
    // The approach lands exactly on the entry point and rests there one tick before the path.
    const float entry = trk_ref_base(&t, 0);
    out.lands_exact = out.approach_ticks == 0 || (bits(r[out.k_on - 1]) == bits(entry) && bits(r[out.k_on]) == bits(entry));
    // The inner position leads the output by up to v_max Ts (m-1)/2: widen the scale by that.
    const double scale0 = std::fabs(static_cast<double>(path.offset_mm)) + std::fabs(path.amp_mm);
    const double lead = v * ts * m;
    const auto scale_at = [&](size_t k) { return std::max(scale0, std::fabs(static_cast<double>(r[k])) + lead); };
    out.r_min = *std::min_element(r.begin() + 2, r.end());
    out.r_max = *std::max_element(r.begin() + 2, r.end());
    for (size_t k = 0; k + 1 < r.size(); ++k) {
        const double dv = std::fabs(static_cast<double>(r[k + 1]) - r[k]);
        const double u = ulp(std::max(scale_at(k), scale_at(k + 1)));
        out.v_peak = std::max(out.v_peak, dv / ts);
        out.v_excess = std::max(out.v_excess, dv - (v * ts + 2.0 * kSampleUlp * u));
    }
    for (int w = 0; w < 3; ++w) {
        const size_t s = out.stride[w];
        const double st = static_cast<double>(s) * ts;
        for (size_t k = s; k + s < r.size(); ++k) {
            const double d2 = std::fabs(static_cast<double>(r[k + s]) - 2.0 * r[k] + r[k - s]);
            const double u = ulp(std::max({scale_at(k - s), scale_at(k), scale_at(k + s)}));
            out.a_peak[w] = std::max(out.a_peak[w], d2 / (st * st));
            out.a_excess[w] = std::max(out.a_excess[w],
                                       d2 - (kAccelTol * a * st * st + (4.0 * kSampleUlp + static_cast<double>(s)) * u));
        }
    }
    return out;
}

void expect_within_limits(const Trace &x, const char *what)
{
    ASSERT_TRUE(x.ended) << what << ": the approach ended within its tick bound";
    EXPECT_LE(x.v_excess, 0.0) << what << ": velocity peak " << x.v_peak << " mm/s";
    for (int w = 0; w < 3; ++w) {
        EXPECT_LE(x.a_excess[w], 0.0) << what << ": acceleration peak " << x.a_peak[w] << " mm/s^2 over "
                                      << x.stride[w] << " ticks";
    }
    EXPECT_GE(x.r_min, kPosMin) << what << ": lowest r " << std::setprecision(9) << x.r_min;
    EXPECT_LE(x.r_max, kPosMax) << what << ": highest r " << std::setprecision(9) << x.r_max;
    EXPECT_TRUE(x.lands_exact) << what << ": the approach ends at rest exactly on base(0)";
    EXPECT_TRUE(x.path_exact) << what << ": on the path r == base(j) bit for bit";
    EXPECT_TRUE(x.path_periodic) << what << ": r[k+N] == r[k] bit for bit";
    EXPECT_TRUE(x.phase_ok) << what << ": phase and path ticks count the path samples";
}

// The review: at 100 Hz from 150 mm at rest onto paths around 0. The Hermite blend over N ticks
// gave 249 mm/s and 833 mm/s^2 (A = 5 mm, 1 Hz) and 459 mm/s and 3428 mm/s^2 (A = 1 mm, 2 Hz).
TEST(trk_ref, ReviewCasesFrom150mmStayWithinTheMoveLimits)
{
    const float rate = 100.0f, ts = 1.0f / rate;
    const trk_path_t p1 = {0.0f, 5.0f, period_ticks(1.0f, ts)};
    const trk_path_t p2 = {0.0f, 1.0f, period_ticks(2.0f, ts)};
    ASSERT_EQ(trk_ref_path_fits(&p1, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    ASSERT_EQ(trk_ref_path_fits(&p2, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    const Trace c1 = run_entry(rate, p1, 150.0f, 0.0f);
    const Trace c2 = run_entry(rate, p2, 150.0f, 0.0f);
    std::printf("from 150 mm, A = 5 mm at 1 Hz: %.2f mm/s, %.2f mm/s^2, on the path after %d ticks\n", c1.v_peak,
                c1.a_peak[0], c1.approach_ticks);
    std::printf("from 150 mm, A = 1 mm at 2 Hz: %.2f mm/s, %.2f mm/s^2, on the path after %d ticks\n", c2.v_peak,
                c2.a_peak[0], c2.approach_ticks);
    expect_within_limits(c1, "A = 5 mm, 1 Hz");
    expect_within_limits(c2, "A = 1 mm, 2 Hz");
    // Plainly, per tick (at 100 Hz float rounding is below 0.01 mm/s and 2 mm/s^2 here).
    EXPECT_LE(c1.v_peak, kVMax * 1.0001);
    EXPECT_LE(c1.a_peak[0], kAMax * kAccelTol);
    EXPECT_LE(c2.v_peak, kVMax * 1.0001);
    EXPECT_LE(c2.a_peak[0], kAMax * kAccelTol);
    EXPECT_GT(c1.v_peak, kVMax * 0.99) << "the approach does use the full speed";
}

// Rates x start positions x start velocities x amplitudes x frequencies (accepted paths only,
// around 0 and near the upper soft limit; start states that could not stop within the soft
// limits are no state of a profile that keeps them, so they are left out).
TEST(trk_ref, ApproachKeepsTheMoveAndSoftLimitsOverAGrid)
{
    const float rates[] = {100.0f, 1000.0f, 10000.0f};
    const float offsets[] = {0.0f, 180.0f};
    const float p0s[] = {-190.0f, -50.0f, 0.0f, 3.0f, 150.0f, 190.0f};
    const float v0s[] = {-100.0f, -30.0f, 0.0f, 30.0f, 100.0f};
    const float amps[] = {0.1f, 1.0f, 5.0f, 20.0f};
    const float freqs[] = {0.25f, 1.0f, 2.0f, 5.0f};
    int cases = 0;
    for (const float rate : rates) {
        const move_profile_limits_t lim = limits(rate);
        const float ts = lim.ts_s;
        Trace worst;
        for (const float off : offsets) {
            for (const float amp : amps) {
                for (const float f : freqs) {
                    const trk_path_t path = {off, amp, period_ticks(f, ts)};
                    if (trk_ref_path_fits(&path, ts, kVMax, kAMax, kPosMin, kPosMax) != SERVO_OK) {
                        continue;
                    }
                    for (const float p0 : p0s) {
                        for (const float v0 : v0s) {
                            const double lead = ts * (lim.ma_len - 1) / 2.0 + std::fabs(v0) / (2.0 * kAMax) + ts;
                            const double stop = p0 + static_cast<double>(v0) * lead;
                            if (stop < kPosMin || stop > kPosMax) {
                                continue;
                            }
                            char what[160];
                            std::snprintf(what, sizeof what, "%g Hz, path %g +- %g mm at %g Hz, from %g mm at %g mm/s",
                                          static_cast<double>(rate), static_cast<double>(off),
                                          static_cast<double>(amp), static_cast<double>(f),
                                          static_cast<double>(p0), static_cast<double>(v0));
                            const Trace x = run_entry(rate, path, p0, v0);
                            expect_within_limits(x, what);
                            ++cases;
                            worst.v_peak = std::max(worst.v_peak, x.v_peak);
                            for (int w = 0; w < 3; ++w) {
                                worst.a_peak[w] = std::max(worst.a_peak[w], x.a_peak[w]);
                                worst.stride[w] = x.stride[w];
                            }
                            worst.approach_ticks = std::max(worst.approach_ticks, x.approach_ticks);
                        }
                    }
                }
            }
        }
        std::printf("%5.0f Hz: peaks %.3f mm/s; %.1f, %.2f, %.2f mm/s^2 over %zu, %zu, %zu ticks; longest "
                    "approach %d ticks\n",
                    static_cast<double>(rate), worst.v_peak, worst.a_peak[0], worst.a_peak[1], worst.a_peak[2],
                    worst.stride[0], worst.stride[1], worst.stride[2], worst.approach_ticks);
    }
    EXPECT_GT(cases, 1000);
}

// The path is entered at rest at an extreme, so the entry itself adds nothing: from rest exactly
// there the path starts at once.
TEST(trk_ref, AtRestOnTheEntryPointThePathStartsAtOnce)
{
    const trk_path_t path = {10.0f, 5.0f, 100};
    const move_profile_limits_t lim = limits(100.0f);
    trk_ref_t t;
    // From above the offset: the crest.
    trk_ref_enter(&t, &g_approach, &path, &lim, 20.0f, 0.0f);
    const float crest = trk_ref_base(&t, 0);
    EXPECT_NEAR(crest, 15.0f, 1e-5f);
    EXPECT_EQ(trk_ref_enter(&t, &g_approach, &path, &lim, crest, 0.0f), crest);
    EXPECT_TRUE(trk_ref_on_path(&t));
    EXPECT_EQ(trk_ref_path_ticks(&t), 1);
    EXPECT_EQ(trk_ref_phase(&t), 0);
    EXPECT_EQ(bits(trk_ref_step(&t)), bits(trk_ref_base(&t, 1)));
    EXPECT_NEAR(trk_ref_base(&t, 1), 10.0f + 5.0f * std::cos(2.0 * M_PI / 100.0), 1e-5);
    EXPECT_EQ(trk_ref_path_ticks(&t), 2);
    // Moving through the crest is not at rest: approach first.
    trk_ref_enter(&t, &g_approach, &path, &lim, crest, 1.0f);
    EXPECT_FALSE(trk_ref_on_path(&t));
    EXPECT_EQ(trk_ref_path_ticks(&t), 0);
}

TEST(trk_ref, EntersAtTheExtremeNearerToWhereTheAxisWouldStop)
{
    const trk_path_t path = {0.0f, 5.0f, 100};
    const move_profile_limits_t lim = limits(100.0f);
    trk_ref_t t;
    trk_ref_enter(&t, &g_approach, &path, &lim, 3.0f, 0.0f);
    EXPECT_NEAR(trk_ref_base(&t, 0), 5.0f, 1e-5f) << "above the offset: crest";
    trk_ref_enter(&t, &g_approach, &path, &lim, -0.5f, 0.0f);
    EXPECT_NEAR(trk_ref_base(&t, 0), -5.0f, 1e-5f) << "below: trough";
    EXPECT_NEAR(trk_ref_base(&t, 50), 5.0f, 1e-5f);
    trk_ref_enter(&t, &g_approach, &path, &lim, 0.0f, 0.0f);
    EXPECT_NEAR(trk_ref_base(&t, 0), 5.0f, 1e-5f) << "tie: crest";
    // Below the offset but moving up at 100 mm/s: braking stops it near +25 mm, nearer the crest.
    trk_ref_enter(&t, &g_approach, &path, &lim, -1.0f, 100.0f);
    EXPECT_NEAR(trk_ref_base(&t, 0), 5.0f, 1e-5f);
    // The approach lands exactly on the entry point and rests there one tick before the path.
    float prev = 0.0f, r = 0.0f;
    for (int k = 0; k < 1000 && !trk_ref_on_path(&t); ++k) {
        prev = r;
        r = trk_ref_step(&t);
    }
    ASSERT_TRUE(trk_ref_on_path(&t));
    EXPECT_EQ(bits(prev), bits(trk_ref_base(&t, 0)));
    EXPECT_EQ(bits(r), bits(trk_ref_base(&t, 0)));
}

TEST(trk_ref, EntryWhileMovingIsBumpless)
{
    const float ts = 0.001f;
    const trk_path_t path = {0.0f, 1.0f, 1000};
    const move_profile_limits_t lim = limits(1000.0f);
    trk_ref_t t;
    EXPECT_EQ(trk_ref_enter(&t, &g_approach, &path, &lim, 35.0f, 60.0f), 35.0f);
    const float r1 = trk_ref_step(&t);
    EXPECT_NEAR((r1 - 35.0f) / ts, 60.0f, 0.5f) << "keeps the reference velocity";
    const float r2 = trk_ref_step(&t);
    EXPECT_NEAR((r2 - 2.0f * r1 + 35.0f) / (ts * ts), 0.0f, kAMax * 1.03f);
}

TEST(trk_ref, BaseIsExactlyPeriodicInThePhase)
{
    for (const int32_t n : {2, 3, 7, 100, 400, 4001, 40000}) {
        const trk_path_t path = {-3.5f, 2.0f, n};
        const move_profile_limits_t lim = limits(1000.0f);
        trk_ref_t t;
        for (const float p0 : {10.0f, -10.0f}) {
            trk_ref_enter(&t, &g_approach, &path, &lim, p0, 0.0f);
            const double sigma = (p0 > 0.0f) ? 1.0 : -1.0;
            for (int32_t j = 0; j < n; j += (n > 500) ? 37 : 1) {
                const float b = trk_ref_base(&t, j);
                EXPECT_EQ(bits(b), bits(trk_ref_base(&t, j + n))) << n << " " << j;
                EXPECT_EQ(bits(b), bits(trk_ref_base(&t, j - n))) << n << " " << j;
                EXPECT_EQ(bits(b), bits(trk_ref_base(&t, j + 5 * n))) << n << " " << j;
                EXPECT_NEAR(b, -3.5 + sigma * 2.0 * std::cos(2.0 * M_PI * j / n), 2e-6) << n << " " << j;
            }
        }
    }
}

// Issue 19: trk_ref_step advances the sine's argument by a recurrence (4 j + q kept reduced) and
// calls the folded sine inline; every output on the path has the bits of trk_ref_base(phase), the
// reduced form, for whole and fractional periods, at both entries, over several periods.
TEST(trk_ref, StepOnThePathHasTheBitsOfBase)
{
    const move_profile_limits_t lim = limits(1000.0f);
    for (const trk_path_t path : {trk_path_t{-3.5f, 2.0f, 2, 0}, trk_path_t{-3.5f, 2.0f, 7, 0},
                                  trk_path_t{1.25f, 3.0f, 100, 0}, trk_path_t{0.0f, 5.0f, 4001, 0},
                                  trk_path_t{5.0f, 20.0f, 333, 85}, trk_path_t{5.0f, 1.0f, 9, 255},
                                  trk_path_t{-7.0f, 0.5f, 2, 1}}) {
        for (const float p0 : {50.0f, -50.0f}) {
            trk_ref_t t;
            float r = trk_ref_enter(&t, &g_approach, &path, &lim, p0, 0.0f);
            for (int i = 0; i < 200000 && !trk_ref_on_path(&t); ++i) {
                r = trk_ref_step(&t);
            }
            ASSERT_TRUE(trk_ref_on_path(&t)) << path.period_n;
            const int32_t ticks = 3 * path.period_n + 7;
            for (int32_t k = 0; k < ticks; ++k) {
                ASSERT_EQ(bits(r), bits(trk_ref_base(&t, trk_ref_phase(&t))))
                    << "N " << path.period_n << " + " << path.frac_q8 << "/256, tick " << k;
                // the sine's argument 4 j + q stays reduced into [0, 4 P) (trk_ref.h), the wrap
                // at 4 P exactly included (the crest's q = P reaches it at j = 3 P / 4)
                ASSERT_GE(t.quarter_pos, 0) << "tick " << k;
                ASSERT_LT(t.quarter_pos, t.quarter_len) << "N " << path.period_n << ", tick " << k;
                r = trk_ref_step(&t);
            }
        }
    }
}

// trk_ref_step takes fmath_sin_turns' test turns > 0.5 on the integers (2 qq > 4 P, qq the
// reduced 4 j + q): the same answer, since 2 qq - 4 P is even. Its tightest cases are the longest
// periods (4 P up to 2^24), where a quotient just above a half is closest to it: qq = 2 P + 1
// (N = 16383 + 255/256, an odd P: exact 0.5 + 1/(4 P), within one float step of 0.5),
// qq = 2 P + 2 (N = 2^22 - 2) and qq = 2 P exactly (N = 2^22: not above a half). Every output
// over the first half period has the bits of trk_ref_base, and each case is met.
TEST(trk_ref, StepTakesTheHalfTurnTestOnTheIntegers)
{
    const move_profile_limits_t lim = limits(100.0f);
    struct Case {
        trk_path_t path;
        int32_t above; // the qq - 2 P this path must pass through
    };
    for (const Case c : {Case{trk_path_t{0.0f, 1.0f, TRK_REF_N_FRAC_MAX, 255}, 1},
                         Case{trk_path_t{0.0f, 1.0f, TRK_REF_N_MAX - 2, 0}, 2},
                         Case{trk_path_t{0.0f, 1.0f, TRK_REF_N_MAX, 0}, 0}}) {
        trk_ref_t t;
        float r = trk_ref_enter(&t, &g_approach, &c.path, &lim, 50.0f, 0.0f); // crest: q = P
        for (int i = 0; i < 200000 && !trk_ref_on_path(&t); ++i) {
            r = trk_ref_step(&t);
        }
        ASSERT_TRUE(trk_ref_on_path(&t)) << c.path.period_n;
        ASSERT_EQ(t.quarter_q, t.period_sub);
        const int32_t half = 2 * t.period_sub;
        bool met = false;
        // From q = P to past 2 P: P / (4 sub_step) ticks, and a few more.
        const int32_t ticks = t.period_sub / (4 * t.sub_step) + 4;
        for (int32_t k = 0; k < ticks; ++k) {
            ASSERT_EQ(bits(r), bits(trk_ref_base(&t, trk_ref_phase(&t))))
                << "N " << c.path.period_n << " + " << c.path.frac_q8 << "/256, tick " << k;
            met = met || (t.quarter_pos - half == c.above);
            r = trk_ref_step(&t);
        }
        EXPECT_TRUE(met) << "N " << c.path.period_n << ": qq = 2 P + " << c.above << " not met";
    }
}

TEST(trk_ref, PathTicksSaturate)
{
    const trk_path_t path = {0.0f, 1.0f, 10};
    const move_profile_limits_t lim = limits(100.0f);
    trk_ref_t t;
    trk_ref_enter(&t, &g_approach, &path, &lim, 2.0f, 0.0f);
    for (int k = 0; k < 100 && !trk_ref_on_path(&t); ++k) {
        trk_ref_step(&t);
    }
    ASSERT_TRUE(trk_ref_on_path(&t));
    t.path_ticks = INT32_MAX - 1;
    trk_ref_step(&t);
    EXPECT_EQ(trk_ref_path_ticks(&t), INT32_MAX);
    trk_ref_step(&t);
    EXPECT_EQ(trk_ref_path_ticks(&t), INT32_MAX);
}

TEST(trk_ref, PathFitsChecksTheSampledPathAndRefusesWithAReason)
{
    const float ts = 0.01f;
    trk_path_t p = {0.0f, 5.0f, 100};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    EXPECT_EQ(trk_ref_path_fits(nullptr, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_NULL);
    // The sampled sine's bounds, 2 A sin(pi/N)/Ts and 4 A sin^2(pi/N)/Ts^2, not A w and A w^2:
    // N = 4 at 100 Hz (25 Hz): A = 0.081 mm gives 2 A / sqrt(2) / Ts = 11.5 mm/s and
    // 4 A / 2 / Ts^2 = 1620 mm/s^2 (A w^2 would be 2000).
    p = {0.0f, 0.081f, 4};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, 1700.0f, kPosMin, kPosMax), SERVO_OK);
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, 1600.0f, kPosMin, kPosMax), SERVO_E_RANGE);
    p = {0.0f, 1.0f, 2}; // alternating +-1 mm: 200 mm/s, 40000 mm/s^2
    EXPECT_EQ(trk_ref_path_fits(&p, ts, 199.0f, 1e6f, kPosMin, kPosMax), SERVO_E_RANGE);
    EXPECT_EQ(trk_ref_path_fits(&p, ts, 201.0f, 1e6f, kPosMin, kPosMax), SERVO_OK);
    p = {0.0f, 1.0f, 1};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_N_RANGE);
    p = {0.0f, 1.0f, TRK_REF_N_MAX + 1};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_N_RANGE);
    p = {0.0f, -1.0f, 100};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_RANGE);
    p = {0.0f, NAN, 100};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_NOT_FINITE);
    p = {0.0f, 1.0f, 100};
    EXPECT_EQ(trk_ref_path_fits(&p, INFINITY, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_NOT_FINITE);
    EXPECT_EQ(trk_ref_path_fits(&p, 0.0f, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_RANGE);
    // Range: offset +- A within the soft limits, the edges included.
    p = {195.0f, 5.0f, 400};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    p = {195.5f, 5.0f, 400};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_RANGE);
    p = {-195.5f, 5.0f, 400};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_RANGE);
}

// Issue 12: a period of N + frac/256 ticks. The phase runs in 1/256 tick, so the path is
// offset + A cos(2 pi j / N) with the fractional N itself (not rounded to whole ticks), and after
// any number of periods it is the same function of j (no drift: the phase is an exact integer).
TEST(trk_ref, FractionalPeriodFollowsTheCosineOfTheFractionalN)
{
    const int32_t frac = 85; // 0.3 Hz at 100 Hz: N = 333 + 85/256
    const double n = 333.0 + frac / 256.0;
    const trk_path_t path = {5.0f, 20.0f, 333, frac};
    ASSERT_EQ(trk_ref_path_fits(&path, 0.01f, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    trk_ref_t t;
    const move_profile_limits_t lim = limits(100.0f);
    float r = trk_ref_enter(&t, &g_approach, &path, &lim, 25.0f, 0.0f); // next to the crest, at rest
    for (int i = 0; i < 1000 && !trk_ref_on_path(&t); ++i) {
        r = trk_ref_step(&t);
    }
    ASSERT_TRUE(trk_ref_on_path(&t));
    double worst = 0.0;
    const int32_t p_sub = 256 * 333 + frac;
    for (int32_t j = 0; j < 20 * 334; ++j) {
        const double want = 5.0 + 20.0 * std::cos(2.0 * M_PI * std::fmod(j, n) / n);
        worst = std::max(worst, std::fabs(static_cast<double>(r) - want));
        ASSERT_EQ(trk_ref_phase(&t), static_cast<int32_t>((256LL * j) % p_sub)) << j;
        r = trk_ref_step(&t);
    }
    // fmath_sin_turns' error (about 1e-7) times A = 20 plus float rounding of the quotient and of
    // offset + A sin: below 1e-5 mm over twenty periods.
    EXPECT_LT(worst, 1e-5) << "worst " << worst;
}

TEST(trk_ref, FractionalPathFitsRefusesABadFraction)
{
    const float ts = 0.01f;
    trk_path_t p = {0.0f, 1.0f, 100, 255};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    p = {0.0f, 1.0f, 100, 256};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_N_RANGE);
    p = {0.0f, 1.0f, 100, -1};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_N_RANGE);
    p = {0.0f, 1.0f, TRK_REF_N_FRAC_MAX, 1};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_OK);
    p = {0.0f, 1.0f, TRK_REF_N_FRAC_MAX + 1, 1};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, kVMax, kAMax, kPosMin, kPosMax), SERVO_E_N_RANGE);
    // The velocity check uses the fractional N: N = 2.5 with A = 1 mm: 2 sin(pi/2.5)/Ts = 190.2 mm/s.
    p = {0.0f, 1.0f, 2, 128};
    EXPECT_EQ(trk_ref_path_fits(&p, ts, 191.0f, 1e6f, kPosMin, kPosMax), SERVO_OK);
    EXPECT_EQ(trk_ref_path_fits(&p, ts, 190.0f, 1e6f, kPosMin, kPosMax), SERVO_E_RANGE);
}

} // namespace
