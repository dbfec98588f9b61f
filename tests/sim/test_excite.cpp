// SPDX-License-Identifier: MIT
// The identification excitation (servo/app/excite.h): the PRBS is the host identify's, every end
// condition, refusals, and closed-loop identification through it on the pmslm axis.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

extern "C" {
#include "servo/app/excite.h"
#include "sim/ident_order.h"
#include "sim/identify.h"
#include "sim/plants.h"
}

namespace {

excite_cfg_t cfg_at(int32_t rate_hz)
{
    excite_cfg_t c;
    excite_cfg_default(&c, rate_hz);
    return c;
}

} // namespace

TEST(Excite, DefaultsAreTheHostIdentifysExperiment)
{
    for (int32_t rate : {100, 1000, 10000, 40000}) {
        const excite_cfg_t c = cfg_at(rate);
        EXPECT_EQ(SERVO_OK, excite_check(&c)) << rate;
        EXPECT_EQ((int32_t)std::lround(0.02 * rate), c.bit_ticks) << rate; // 20 ms bits
        EXPECT_EQ(2 * EXCITE_PRBS_PERIOD, c.bits);
        EXPECT_EQ(5.0f, c.window_mm); // the default +-5 mm
        EXPECT_EQ(c.bits * c.bit_ticks, excite_run_ticks(&c));
    }
    EXPECT_EQ(1, cfg_at(10).bit_ticks); // 20 ms at 10 Hz rounds to 0: one tick at least
}

// Bit for bit the sequence of `servo_sim identify` (seed 7, hold = bit_ticks), so a capture of the
// drive's run and a simulated identification see one excitation.
TEST(Excite, ThePrbsIsTheHostsSequence)
{
    excite_cfg_t c = cfg_at(100);
    c.bits = EXCITE_PRBS_PERIOD + 10;
    c.bit_ticks = 3;
    excite_t ex{};
    ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, 0.0f));
    ident_excitation_t host;
    const int32_t n = excite_run_ticks(&c);
    ident_excitation_init(&host, IDENT_PRBS, c.amp_v, c.bit_ticks, 7u, n, 0.01);
    int32_t plus = 0;
    for (int32_t k = 0; k < n; ++k) {
        const float d = excite_step(&ex, 0.0f, 0.0f, 0);
        ASSERT_EQ((float)ident_excitation_next(&host, k), d) << k;
        if (k < EXCITE_PRBS_PERIOD * c.bit_ticks && d > 0.0f) {
            ++plus;
        }
    }
    // a maximum-length sequence of 9 bits has 256 ones and 255 zeros per period
    EXPECT_EQ(256 * c.bit_ticks, plus);
    EXPECT_EQ(EXCITE_RUNNING, ex.state);
    EXPECT_EQ(0.0f, excite_step(&ex, 0.0f, 0.0f, 0)); // the tick after the last bit
    EXPECT_EQ(EXCITE_END_DONE, ex.state);
    EXPECT_EQ(0.0f, excite_step(&ex, 0.0f, 0.0f, 0));
}

TEST(Excite, EndsOnLeavingTheWindowEitherSideAndOnNonFinitePosition)
{
    const excite_cfg_t c = cfg_at(100);
    for (float pos : {12.0f + 5.001f, 12.0f - 5.001f, NAN, INFINITY}) {
        excite_t ex{};
        ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, 12.0f));
        EXPECT_NE(0.0f, excite_step(&ex, 12.0f + 5.0f, 0.0f, 0)); // on the edge: inside
        EXPECT_NE(0.0f, excite_step(&ex, 12.0f - 5.0f, 0.0f, 0));
        EXPECT_EQ(0.0f, excite_step(&ex, pos, 0.0f, 0));
        EXPECT_EQ(EXCITE_END_WINDOW, ex.state) << pos;
        EXPECT_EQ(0.0f, ex.dither_v);
    }
}

TEST(Excite, EndsOnFollowingErrorAndOnSaturationLongerThanAllowed)
{
    excite_cfg_t c = cfg_at(100);
    excite_t ex{};
    ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, 0.0f));
    EXPECT_NE(0.0f, excite_step(&ex, 0.0f, -2.0f, 0));
    EXPECT_EQ(0.0f, excite_step(&ex, 0.0f, 2.01f, 0));
    EXPECT_EQ(EXCITE_END_FOLLOWING, ex.state);

    c.sat_ticks_max = 3;
    ex = excite_t{};
    ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, 0.0f));
    for (int i = 0; i < 3; ++i) {
        EXPECT_NE(0.0f, excite_step(&ex, 0.0f, 0.0f, 1)) << i;
    }
    EXPECT_NE(0.0f, excite_step(&ex, 0.0f, 0.0f, 0)); // a free tick restarts the count
    for (int i = 0; i < 3; ++i) {
        EXPECT_NE(0.0f, excite_step(&ex, 0.0f, 0.0f, 1)) << i;
    }
    EXPECT_EQ(0.0f, excite_step(&ex, 0.0f, 0.0f, 1)); // the 4th in a row
    EXPECT_EQ(EXCITE_END_SATURATION, ex.state);
}

TEST(Excite, AbortEndsARunOnlyAndARunRestartsAfterAnyEnd)
{
    const excite_cfg_t c = cfg_at(1000);
    excite_t ex{};
    excite_abort(&ex);
    EXPECT_EQ(EXCITE_IDLE, ex.state);
    EXPECT_EQ(0.0f, excite_step(&ex, 0.0f, 0.0f, 0)); // idle: no dither
    ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, 1.0f));
    const excite_t running = ex;
    EXPECT_EQ(SERVO_E_STATE, excite_start(&ex, &c, 3.0f)); // one run at a time
    EXPECT_EQ(0, std::memcmp(&running, &ex, sizeof ex));
    excite_abort(&ex);
    EXPECT_EQ(EXCITE_END_ABORTED, ex.state);
    excite_abort(&ex);
    EXPECT_EQ(EXCITE_END_ABORTED, ex.state);
    ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, 3.0f));
    EXPECT_EQ(3.0f, ex.start_mm);
    EXPECT_EQ(0, ex.bits_done);
}

TEST(Excite, RefusesBadConfigurationsAndChangesNothing)
{
    const excite_cfg_t good = cfg_at(100);
    struct Bad {
        void (*edit)(excite_cfg_t *);
        servo_err_t why;
    };
    const Bad bad[] = {
        {[](excite_cfg_t *c) { c->amp_v = 0.0f; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->amp_v = -1.0f; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->amp_v = NAN; }, SERVO_E_NOT_FINITE},
        {[](excite_cfg_t *c) { c->window_mm = 0.0f; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->window_mm = INFINITY; }, SERVO_E_NOT_FINITE},
        {[](excite_cfg_t *c) { c->fe_max_mm = -0.1f; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->bit_ticks = 0; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->bit_ticks = EXCITE_BIT_TICKS_MAX + 1; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->bits = 0; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->bits = EXCITE_BITS_MAX + 1; }, SERVO_E_RANGE},
        {[](excite_cfg_t *c) { c->sat_ticks_max = -1; }, SERVO_E_RANGE},
    };
    for (const Bad &b : bad) {
        excite_cfg_t c = good;
        b.edit(&c);
        EXPECT_EQ(b.why, excite_check(&c));
        excite_t ex{};
        ex.start_mm = 42.0f;
        const excite_t before = ex;
        EXPECT_EQ(b.why, excite_start(&ex, &c, 0.0f));
        EXPECT_EQ(0, std::memcmp(&before, &ex, sizeof ex));
    }
    excite_t ex{};
    EXPECT_EQ(SERVO_E_NOT_FINITE, excite_start(&ex, &good, NAN));
    EXPECT_EQ(EXCITE_IDLE, ex.state);
    // the largest run's tick count fits int32_t
    excite_cfg_t big = good;
    big.bits = EXCITE_BITS_MAX;
    big.bit_ticks = EXCITE_BIT_TICKS_MAX;
    EXPECT_EQ(SERVO_OK, excite_check(&big));
    EXPECT_EQ((int64_t)EXCITE_BITS_MAX * EXCITE_BIT_TICKS_MAX, (int64_t)excite_run_ticks(&big));
}

TEST(Excite, EndNames)
{
    EXPECT_STREQ("idle", excite_end_name(EXCITE_IDLE));
    EXPECT_STREQ("running", excite_end_name(EXCITE_RUNNING));
    EXPECT_STREQ("done", excite_end_name(EXCITE_END_DONE));
    EXPECT_STREQ("window", excite_end_name(EXCITE_END_WINDOW));
    EXPECT_STREQ("following", excite_end_name(EXCITE_END_FOLLOWING));
    EXPECT_STREQ("saturation", excite_end_name(EXCITE_END_SATURATION));
    EXPECT_STREQ("aborted", excite_end_name(EXCITE_END_ABORTED));
    EXPECT_STREQ("unknown", excite_end_name(99));
}

// What the excitation is for: on the pmslm axis (velocity mode, 100 Hz), a P loop holding the
// start point (0.5 V/mm: a 5 Hz loop on the 62.4 mm/s per V amplifier; a held bit of 1 V settles
// at 1 / 0.5 = 2 mm) plus the dither stays in its +-5 mm window for the whole run, and the model
// fitted on the closed-loop (u, y) with the integrator imposed predicts an open-loop run of the
// axis about as well as a fit of that open-loop run itself. Without the integrator the same data
// give a leaky pole that drifts away (ident_arx_integrating's note: NRMSE 1.30).
TEST(Excite, ClosedLoopRunStaysInTheWindowAndIdentifiesTheAxis)
{
    plant_t plant;
    ASSERT_EQ(0, sim_plant_open("pmslm", &plant));
    const double kp_v_per_mm = 0.5;
    const excite_cfg_t c = cfg_at(100);
    excite_t ex{};
    const float y0 = (float)plant.ops->measure_mm(plant.self);
    ASSERT_EQ(SERVO_OK, excite_start(&ex, &c, y0));
    const int32_t n = excite_run_ticks(&c);
    std::vector<double> u((size_t)n), y((size_t)n);
    double travel = 0.0;
    for (int32_t k = 0; k < n; ++k) {
        const double yk = plant.ops->measure_mm(plant.self);
        const float d = excite_step(&ex, (float)yk, (float)(yk - y0), 0);
        y[(size_t)k] = yk;
        u[(size_t)k] = -kp_v_per_mm * (yk - y0) + d;
        travel = std::fmax(travel, std::fabs(yk - y0));
        plant.ops->step(plant.self, u[(size_t)k], 0.0);
    }
    EXPECT_EQ(EXCITE_RUNNING, ex.state); // the last bit's last tick; the next tick ends it
    EXPECT_EQ(0.0f, excite_step(&ex, y0, 0.0f, 0));
    EXPECT_EQ(EXCITE_END_DONE, ex.state);
    // a bit of amp_v held settles at amp_v / kp: the P loop's static excursion, inside the window
    EXPECT_LE(travel, c.amp_v / kp_v_per_mm + 0.01); // 0.01 mm: two counts of overshoot
    EXPECT_LT(travel, c.window_mm);

    // an open-loop run of the same axis (identify's experiment, another seed) to validate on
    const int32_t m = 3000;
    std::vector<double> uo((size_t)m), yo((size_t)m);
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 3u, m, 0.01);
    ASSERT_EQ(0, ident_log_plant("pmslm", &x, m, 0.0, 3u, uo.data(), yo.data()));
    char err[256];
    for (int32_t na : {2, 3}) {
        ident_result_t closed{}, open{}, free_fit{};
        ASSERT_EQ(0, ident_arx_integrating(u.data(), y.data(), n, na, 3, &closed, err, sizeof err))
            << err;
        ASSERT_EQ(0, ident_arx(uo.data(), yo.data(), m, na, 3, &open, err, sizeof err)) << err;
        ASSERT_EQ(0, ident_arx(u.data(), y.data(), n, na, 3, &free_fit, err, sizeof err)) << err;
        const double e_closed = ident_sim_nrmse(&closed.model, uo.data(), yo.data(), 4, m);
        const double e_open = ident_sim_nrmse(&open.model, uo.data(), yo.data(), 4, m);
        const double e_free = ident_sim_nrmse(&free_fit.model, uo.data(), yo.data(), 4, m);
        std::printf("ARX(%ld,3) on the open-loop run: closed-loop integrating fit %.4f, open-loop "
                    "fit %.4f, closed-loop unconstrained fit %.4f (excursion %.3f mm)\n",
                    (long)na, e_closed, e_open, e_free, travel);
        // IDENT_ORDER_SPREAD: the factor within which fits of one axis validate alike (seeds)
        EXPECT_LE(e_closed, IDENT_ORDER_SPREAD * e_open) << na;
        EXPECT_GT(e_free, 10.0 * e_closed) << na; // the integrator is what makes it work
    }
}
