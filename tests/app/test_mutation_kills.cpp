// SPDX-License-Identifier: MIT
// Tests the mutation campaign (tests/bench/mutation) found missing: each pins a limit or a
// check of the drive exactly, so that the mutant named in its comment fails it. Against the
// recording fake HAL, like test_servo_fake.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "app_test_util.h"
#include "fake_drive_test.h"

extern "C" {
#include "fake/hal_fake.h"
#include "hal/hal_encoder.h"
#include "servo/app/servo_derive.h"
#include "servo/app/servo_link.h"
}

using namespace apptest;

namespace {

class MutationKills : public FakeDriveTest {
protected:
    uint16_t state() { return status().state; }

    /** KEEPALIVE received in one tick's background: the next interrupt sees the feed and
     *  restarts the silence count at 0 (servo_isr_watchdog). */
    void keepalive()
    {
        const hal_can_frame_t f = simple(CAN_CMD_KEEPALIVE);
        ASSERT_TRUE(hal_fake_rx(&f));
        step(1);
    }
};

// Kills isr.enc_jump_ge (> for >=) and der.enc_jump_plus1 (the count of quantisation dropped):
// enc_v_max 2000 mm/s at 100 Hz is 4000 counts per tick, plus one count: 4001 counts is the
// largest credible step, 4002 the smallest fault.
TEST_F(MutationKills, EncoderStepOfExactlyTheLimitIsNoFaultOneMoreIs)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    enable();
    hal_fake.enc_counts += 4001;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_HOLD) << "4001 counts: v_max Ts plus one count";
    EXPECT_EQ(status().faults, 0u);
    hal_fake.enc_counts += 4002;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_ENCODER);
}

// Kills isr.follow_reset: back inside the window for one tick restarts the count, so ten more
// ticks outside (the time is 0.1 s = 10 ticks, the fault on the 11th) are still no fault.
TEST_F(MutationKills, FollowingErrorCountRestartsWhenBackInsideTheWindow)
{
    set_float("host_timeout_s", 0.0f);
    enable();
    for (int round = 0; round < 3; ++round) {
        hal_fake.enc_counts = 1200; // 6 mm off the held 0 mm, window 5 mm
        step(10);
        EXPECT_EQ(state(), SERVO_STATE_HOLD) << round;
        hal_fake.enc_counts = 0; // inside for one tick
        step(1);
    }
    EXPECT_EQ(status().faults, 0u);
    hal_fake.enc_counts = 1200;
    step(11);
    EXPECT_EQ(status().faults, SERVO_FAULT_FOLLOWING) << "11 ticks outside in a row";
}

// Kills isr.watchdog_ge (> for >=): 0.5 s at 100 Hz is 50 ticks; the axis may be silent for
// exactly 50 ticks, the 51st starts the fault reaction.
TEST_F(MutationKills, HostWatchdogAllowsExactlyItsTimeoutInTicks)
{
    enable();
    keepalive();   // the next interrupt: silence 0
    step(1 + 50);  // silence 0, 1, ..., 50
    EXPECT_EQ(state(), SERVO_STATE_HOLD) << "silent for exactly the timeout";
    step(1);       // silence 51
    EXPECT_EQ(state(), SERVO_STATE_STOPPING);
}

// Kills isr.refused_feeds: a mode command the interrupt refuses (TRACKING without a path) does
// not feed the watchdog, however often it comes.
TEST_F(MutationKills, RefusedModeCommandsDoNotFeedTheWatchdog)
{
    enable();
    keepalive();
    for (int i = 0; i < 6; ++i) {
        EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 10), SERVO_E_STATE) << i;
    }
    const uint16_t st = state();
    EXPECT_TRUE(st == SERVO_STATE_STOPPING || st == SERVO_STATE_FAULT)
        << "60 ticks after the last accepted command: " << st;
}

// Kills isr.band_abs: the band monitor judges |s|; a negative s beyond the band for band_m
// samples raises the flag like a positive one.
TEST_F(MutationKills, BandFlagRisesForANegativeSlidingVariableToo)
{
    set_float("host_timeout_s", 0.0f);
    for (const int side : {+1, -1}) {
        SetUp();
        set_float("host_timeout_s", 0.0f);
        enable();
        const uint32_t events = status().band_events;
        hal_fake.enc_counts = 200 * side; // 1 mm off the held 0: |s| ~ 1 mm >> 0.244 mm
        step(8);
        EXPECT_NE(status().flags & SERVO_FLAG_BAND, 0u) << side;
        EXPECT_GT(status().band_events, events) << side;
    }
}

// Kills mode.enable_enc_skipped: ENABLE and CLEAR_FAULTS taken in the tick the encoder fails.
// The interrupt senses first (fault), then CLEAR_FAULTS -> DISABLED, then ENABLE must be refused
// (no valid position to hold), never switching the amplifier on.
TEST_F(MutationKills, EnableInTheTickTheEncoderFailsIsRefused)
{
    hal_fake.enc_status = HAL_ENCODER_ERROR;
    step(1);
    ASSERT_EQ(state(), SERVO_STATE_FAULT);
    const bool was_on = hal_fake.enabled;
    mailbox_msg_t m{};
    m.op = CAN_CMD_CLEAR_FAULTS;
    ASSERT_TRUE(servo_link_cmd_post(&m));
    m.op = CAN_CMD_ENABLE;
    ASSERT_TRUE(servo_link_cmd_post(&m));
    hal_fake_isr(servo_isr); // both in one tick, the encoder still failing
    mailbox_msg_t r{};
    ASSERT_TRUE(servo_link_result_take(&r));
    EXPECT_EQ(r.op, CAN_CMD_CLEAR_FAULTS);
    EXPECT_EQ(r.result, SERVO_OK);
    ASSERT_TRUE(servo_link_result_take(&r));
    EXPECT_EQ(r.op, CAN_CMD_ENABLE);
    EXPECT_EQ(r.result, SERVO_E_RANGE) << "no valid encoder reading to hold";
    EXPECT_FALSE(hal_fake.enabled);
    EXPECT_EQ(hal_fake.enabled, was_on) << "the amplifier was never switched on";
    EXPECT_NE(state(), SERVO_STATE_HOLD);
}

// Kills mode.track_n_skipped. The background never changes the path while tracking; if a new
// configuration with another N nevertheless reaches the interrupt while TRACKING, the law keeps
// its N (deferred) and a TRACK right after HOLD in the same tick must be refused: the law's N is
// not the path's.
TEST_F(MutationKills, TrackIsRefusedWhileTheLawsNIsNotThePaths)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100
    enable();
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    step(5);
    ASSERT_EQ(state(), SERVO_STATE_TRACKING);
    servo_rt_t rt = g_servo_link.shadow; // the configuration the interrupt runs
    ASSERT_EQ(rt.trk_req.n, 100);
    rt.trk_req.n = 50;
    rt.trk.gains.period_n = 50;
    rt.meter_window = 50;
    ASSERT_TRUE(servo_link_config_post(&rt));
    hal_fake_isr(servo_isr); // swapped in; the tracking law's N is deferred
    ASSERT_EQ(status().trk_n, 100);
    mailbox_msg_t m{};
    m.op = CAN_CMD_SET_MODE;
    m.arg = SERVO_STATE_HOLD;
    ASSERT_TRUE(servo_link_cmd_post(&m));
    m.arg = SERVO_STATE_TRACKING;
    ASSERT_TRUE(servo_link_cmd_post(&m));
    // The swap of the next tick applies N = 50 only once the state is no longer TRACKING, after
    // the commands of this tick: run just the commands' tick.
    hal_fake_isr(servo_isr);
    mailbox_msg_t r{};
    ASSERT_TRUE(servo_link_result_take(&r));
    EXPECT_EQ(r.result, SERVO_OK);
    ASSERT_TRUE(servo_link_result_take(&r));
    EXPECT_EQ(r.result, SERVO_E_STATE) << "TRACK with the law at N = 100 on a path of N = 50";
    EXPECT_EQ(state(), SERVO_STATE_HOLD);
}

// Kills mode.enable_trk_reset: at ENABLE both rings start afresh (the plant was not driven by
// the recorded u while disabled), the tracking law's ring as much as the SMC's.
TEST_F(MutationKills, EnableStartsTheTrackingRingAfresh)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100: ring of N + 1
    enable();
    step(150);
    ASSERT_EQ(status().trk_history, 101);
    ASSERT_EQ(reply_reason(simple(CAN_CMD_DISABLE)), SERVO_OK);
    hal_fake.enc_counts = 400; // moved by hand while disabled
    step(5);
    const servo_status_t before = status();
    ASSERT_EQ(before.state, SERVO_STATE_DISABLED);
    const hal_can_frame_t en = simple(CAN_CMD_ENABLE);
    ASSERT_TRUE(hal_fake_rx(&en));
    int ticks = 0;
    while (status().state != SERVO_STATE_HOLD && ticks < 5) {
        step(1);
        ++ticks;
    }
    ASSERT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_LE(status().trk_history, 1) << "only the tick of the ENABLE itself";
}

// Kills par.pos_order_le: the soft limits must be strictly ordered; equal limits leave no
// position inside (and the counts of the two limits would cross).
TEST(ParamsMutationKills, EqualSoftLimitsAreRefused)
{
    servo_params_t p;
    params_defaults(&p);
    const servo_params_t before = p;
    params_value_t v{};
    v.type = PARAMS_FLOAT;
    v.f = p.pos_max_mm;
    EXPECT_EQ(params_set(&p, param_index("pos_min_mm"), &v), SERVO_E_RANGE);
    EXPECT_EQ(0, std::memcmp(&p, &before, sizeof p)) << "refused: unchanged";
    v.f = std::nextafter(p.pos_max_mm, 0.0f);
    EXPECT_EQ(params_set(&p, param_index("pos_min_mm"), &v), SERVO_OK);
    v.f = p.pos_min_mm;
    EXPECT_EQ(params_set(&p, param_index("pos_max_mm"), &v), SERVO_E_RANGE);
}

// A period below 1.5 samples is out of range (N_range), whatever its fraction. Written for the
// mutant der.n_min (nf < 0.5 for nf < 1.5); with fractional periods every nf in [0.5, 1.5)
// rounds to N = 1, which the law check or the path check refuses with the same N_range, so that
// mutant is equivalent: the test stays as the specification of the reason.
TEST(DeriveMutationKills, PeriodBelowOneAndAHalfSamplesIsOutOfRange)
{
    servo_params_t p;
    params_defaults(&p);
    servo_trk_req_t out{};
    EXPECT_EQ(servo_derive_tracking(&p, 100, 0.001f, 100.0f / 1.3f, 0.0f, &out), SERVO_E_N_RANGE);
    EXPECT_EQ(servo_derive_tracking(&p, 100, 0.001f, 100.0f / 0.8f, 0.0f, &out), SERVO_E_N_RANGE);
    EXPECT_EQ(out.ready, 0);
}

// Kills der.dstar_swapped: the tracking law takes d* (dstar_mm), the SMC its own d1* (d1star_mm).
TEST(DeriveMutationKills, EachLawTakesItsOwnDstar)
{
    servo_params_t p;
    params_defaults(&p);
    p.dstar_mm = 0.01f;
    p.d1star_mm = -0.02f;
    servo_trk_req_t trk{};
    ASSERT_EQ(servo_derive_tracking(&p, 100, 1.0f, 1.0f, 0.0f, &trk), SERVO_OK);
    servo_rt_t rt{};
    servo_derive(&p, &trk, 100, &rt);
    EXPECT_EQ(rt.trk.gains.dstar, 0.01f);
    EXPECT_EQ(rt.smc.gains.dstar, -0.02f);
}

// Kills can.eps_width: SET_GAINS carries eps (and delta) in 3 bytes of 1e-6 mm; an eps above
// 65535 units (0.0655 mm) reaches the running law whole.
TEST_F(MutationKills, SetGainsCarriesEpsAndDeltaInThreeBytes)
{
    can_cmd_t c = cmd(CAN_CMD_SET_GAINS);
    c.rho = 0.8f;
    c.eps_mm = 0.1f;    // 100000 units: 0x0186A0
    c.delta_mm = 0.15f; // 150000 units: 0x0249F0
    ASSERT_EQ(reply_reason(frame(c)), SERVO_OK);
    step(2);
    smrc_gains_t g{};
    servo_get_active_gains(&g);
    EXPECT_NEAR(g.law.eps, 0.1f, 1e-6f);
    EXPECT_NEAR(g.law.delta, 0.15f, 1e-6f);
    EXPECT_NEAR(servo_get_params()->eps_mm, 0.1f, 1e-6f);
}

} // namespace
