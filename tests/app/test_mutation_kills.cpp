// SPDX-License-Identifier: MIT
// Tests the mutation campaign (tests/bench/mutation) found missing: each pins a limit or a
// check of the drive exactly, so that the mutant named in its comment fails it. Against the
// recording fake HAL, like test_servo_fake.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "app_test_util.h"
#include "fake_drive_test.h"

extern "C" {
#include "fake/hal_fake.h"
#include "hal/hal_encoder.h"
#include "servo/fmath.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_derive.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "servo/app/wire.h"
}

using namespace apptest;

namespace {

class MutationKills : public FakeDriveTest {
protected:
    uint16_t state() { return status().state; }

    /** KEEPALIVE received in one tick's background: the next interrupt sees the feed and
     *  restarts the silence count at 0 (servo_isr_watchdog). */
    static void queue_frames(const std::vector<hal_can_frame_t> &frames)
    {
        for (const auto &f : frames) {
            ASSERT_TRUE(hal_fake_rx(&f));
        }
    }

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
// its N (deferred while the tracking instance runs) and a TRACK taken right after HOLD must be
// refused: the law's N is not the path's. HOLD during the approach hands the law to the SMC
// instance at the end of the next tick (issue 19), and the TRACK held back behind it is taken
// then, before any swap can apply the new N.
TEST_F(MutationKills, TrackIsRefusedWhileTheLawsNIsNotThePaths)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100
    enable();
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    step(1);
    ASSERT_EQ(state(), SERVO_STATE_TRACKING);
    ASSERT_EQ(status().on_path, 0u) << "the premise: the approach runs";
    ASSERT_EQ(status().law, 1u) << "under the tracking instance";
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
    hal_fake_isr(servo_isr); // HOLD; the TRACK waits for the law's hand-over
    mailbox_msg_t r{};
    ASSERT_TRUE(servo_link_result_take(&r));
    EXPECT_EQ(r.result, SERVO_OK);
    EXPECT_FALSE(servo_link_result_take(&r)) << "held back while the switch is pending";
    hal_fake_isr(servo_isr); // the SMC instance takes over, then the TRACK
    ASSERT_TRUE(servo_link_result_take(&r));
    EXPECT_EQ(r.result, SERVO_E_STATE) << "TRACK with the law at N = 100 on a path of N = 50";
    EXPECT_EQ(state(), SERVO_STATE_HOLD);
}

// Kills mode.enable_trk_reset: at ENABLE both rings start afresh (the plant was not driven by
// the recorded u while disabled), the tracking law's ring as much as the SMC's. (Issue 19: the
// tracking ring records only while TRACKING, so it is filled there first.)
TEST_F(MutationKills, EnableStartsTheTrackingRingAfresh)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100: ring of N + 1
    enable();
    step(5);
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    step(150);
    ASSERT_EQ(status().state, SERVO_STATE_TRACKING);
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

// Kills isr.seed_no_reset (issue 19: only the running law (18) instance records). The tracking
// instance that runs again after POSITIONING starts from the two samples it is seeded with, not
// from its old ring: those samples are of another regime (and its old tick state would measure a
// d against a stale target).
TEST_F(MutationKills, TheTrackingInstanceIsSeededAfreshWhenItRunsAgain)
{
    free_fake_axis();
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100: ring of N + 1
    enable();
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    step(150);
    ASSERT_EQ(status().state, SERVO_STATE_TRACKING);
    ASSERT_EQ(status().trk_history, 101);
    ASSERT_NE(status().flags & SERVO_FLAG_SMRC, 0u) << "the premise: lag N engaged";
    ASSERT_EQ(reply_reason(move_to(0.5f), 2), SERVO_OK);
    step(20);
    ASSERT_EQ(status().state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(status().trk_history, 101) << "not recorded while it does not run, nor cleared";
    const hal_can_frame_t f = set_mode(SERVO_STATE_TRACKING);
    ASSERT_TRUE(hal_fake_rx(&f));
    for (int i = 0; i < 5 && status().state != SERVO_STATE_TRACKING; ++i) {
        step(1);
    }
    ASSERT_EQ(status().state, SERVO_STATE_TRACKING);
    // The command's tick ends in TRACKING with the switch pending; the next tick ends it (the
    // ring seeded), and the first tracking tick is the one after (issue 19).
    EXPECT_EQ(status().trk_history, 101) << "not yet: the switch is pending";
    EXPECT_EQ(status().flags & SERVO_FLAG_SMRC, 0u) << "not the last tracking's lag N: the instance does not run yet";
    step(1);
    EXPECT_EQ(status().trk_history, 2) << "two seeded samples";
    step(1);
    EXPECT_EQ(status().trk_history, 3) << "and the first tracking tick's own";
}

// Kills isr.seed_no_mark. Entering TRACKING at rest exactly on the path's entry point, the path
// runs at once and no approach tick marks the ring: the repetitive law (lag N) engages on the
// (N + 1)-th sample recorded on the path, not on the seeded ones: path tick N + 1 (0-based) is
// the first at lag N, as before the seed (act_track's mark). The command's tick ends in TRACKING
// with the switch pending, the next one ends it with the path set up (j = 0 here), and the path's
// first tick is the one after (issue 19: commands after the control, the switch a tick later), so
// that is j = N + 2.
TEST_F(MutationKills, LagNEngagesOnNPlusOneSamplesOfThePathNotOnTheSeededOnes)
{
    free_fake_axis();
    const float crest = fmath_sin_half_turn(0.25f); // the crest of a 1 mm path: offset + this
    ASSERT_EQ(reply_reason(set_offset(-crest)), SERVO_OK); // crest exactly at 0 mm, the rest
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100
    hal_fake.enc_counts = 0;
    step(2);
    enable();
    step(5);
    ASSERT_EQ(status().ref_mm, 0.0f);
    ASSERT_NE(status().flags & SERVO_FLAG_MOVE_DONE, 0u);
    const hal_can_frame_t f = set_mode(SERVO_STATE_TRACKING);
    ASSERT_TRUE(hal_fake_rx(&f));
    for (int i = 0; i < 5 && status().state != SERVO_STATE_TRACKING; ++i) {
        step(1);
    }
    ASSERT_EQ(status().state, SERVO_STATE_TRACKING);
    ASSERT_EQ(status().on_path, 0u) << "the switch is pending";
    step(1);
    ASSERT_EQ(status().on_path, 1u) << "on the path at once";
    int first_lag_n = -1;
    for (int j = 0; j < 200 && first_lag_n < 0; ++j) {
        if (status().lag == 100) {
            first_lag_n = j;
        } else {
            ASSERT_EQ(status().lag, 1) << j;
            step(1);
        }
    }
    EXPECT_EQ(first_lag_n, 102);
}

// Issue 19: ENABLE switches the amplifier on with a zero command in the tick that takes it; the
// law runs from the next tick (the ENABLE tick carries the enable's work only). With a d1* the
// SMC's first command is not zero, so the two ticks tell the order apart.
TEST_F(MutationKills, EnableTickCommandsZeroAndTheLawRunsFromTheNextTick)
{
    set_float("host_timeout_s", 0.0f);
    set_float("d1star_mm", 0.02f);
    step(2);
    ASSERT_FALSE(hal_fake.enabled);
    const hal_can_frame_t f = simple(CAN_CMD_ENABLE);
    ASSERT_TRUE(hal_fake_rx(&f));
    servo_poll(); // the background hands ENABLE over
    hal_fake_isr(servo_isr);
    ASSERT_EQ(status().state, SERVO_STATE_HOLD) << "taken in this tick";
    EXPECT_TRUE(hal_fake.enabled);
    EXPECT_EQ(hal_fake.cmd_v, 0.0f) << "the ENABLE tick commands zero";
    EXPECT_EQ(status().cmd_v, 0.0f);
    servo_poll();
    hal_fake_isr(servo_isr);
    EXPECT_NE(hal_fake.cmd_v, 0.0f) << "the law's first command, d1* in it";
    EXPECT_EQ(status().cmd_v, hal_fake.cmd_v);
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

// ================================================================ issue 16: the handover

// Kills link.shadow_flag_first: a configuration posted while the interrupt preempts the post at
// any point reaches the interrupt whole: after the pass the active eps is the new one, never the
// one before (a flag raised before the copy lets the interrupt take the stale shadow and lose the
// new one). Each configuration is distinct from the one before.
TEST_F(MutationKills, EveryDistinctConfigurationReachesTheInterruptWhereverThePostIsPreempted)
{
    enable();
    int covered = 0;
    for (int at = 1; at < 40; ++at) {
        const float eps = 0.004f + 0.0001f * (float)at;
        const hal_can_frame_t f = set_param_f((uint16_t)param_index("eps_mm"), eps);
        ASSERT_TRUE(hal_fake_rx(&f));
        servo_poll(); // accepted: the master changes, the post is at the next pass
        const int points = poll_preempted_at(at);
        step(3);
        smrc_gains_t g{};
        ASSERT_TRUE(servo_get_active_gains(&g));
        EXPECT_EQ(g.law.eps, eps) << "preempted at point " << at << " of " << points;
        EXPECT_FALSE(servo_link_config_pending());
        if (at <= points) {
            ++covered;
        }
    }
    EXPECT_GT(covered, 3);
}

// Kills link.shadow_flag_first where the test above cannot: the interrupt only looks at the
// configuration when the hand-over count changed since its last tick, so the stale-shadow window
// opens only when an earlier hand-over is still unseen. A SET_PARAM and a DISABLE in one pass (the
// DISABLE posted at once, no tick after it), then the configuration's post in the next pass with the
// interrupt at every point of it: the new eps must be the active one whatever the point.
TEST_F(MutationKills, AConfigurationPostedBehindAnUnseenDisableReachesTheInterruptWhole)
{
    enable();
    int covered = 0;
    for (int at = 1; at < 40; ++at) {
        const float eps = 0.004f + 0.0001f * (float)at;
        queue_frames({set_param_f((uint16_t)param_index("eps_mm"), eps), simple(CAN_CMD_DISABLE)});
        servo_poll(); // SET_PARAM accepted (the master changes), DISABLE handed over: no tick since
        ASSERT_TRUE(servo_link_disable_pending()) << "the DISABLE waits for the interrupt";
        const int points = poll_preempted_at(at); // the configuration's post, the interrupt at point at
        step(3);
        smrc_gains_t g{};
        ASSERT_TRUE(servo_get_active_gains(&g));
        EXPECT_EQ(g.law.eps, eps) << "preempted at point " << at << " of " << points;
        EXPECT_FALSE(servo_link_config_pending());
        EXPECT_EQ(state(), SERVO_STATE_DISABLED);
        if (at <= points) {
            ++covered;
        }
        enable();
    }
    EXPECT_GT(covered, 3);
}

// Kills mb.head_before_slot and mb.full_check_dropped: distinct MOVE_TO targets, each handed over
// while the interrupt preempts the pass at any point: each is executed once, with its own target
// (a head published before its slot hands the interrupt the slot's previous message).
TEST_F(MutationKills, EveryDistinctCommandIsExecutedOnceWhereverThePostIsPreempted)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    enable();
    int covered = 0;
    for (int at = 1; at < 40; ++at) {
        const float target = 0.01f * (float)at;
        const int32_t mark = hal_fake.tx_count;
        const hal_can_frame_t f = move_to(target);
        ASSERT_TRUE(hal_fake_rx(&f));
        const int points = poll_preempted_at(at);
        step(3);
        const auto r = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
        ASSERT_EQ(r.size(), 1u) << "point " << at;
        EXPECT_EQ(r[0].cmd, CAN_CMD_MOVE_TO) << "point " << at;
        EXPECT_EQ(r[0].reason, SERVO_OK) << "point " << at;
        EXPECT_EQ(g_servo_bg.move_target_mm, target) << "preempted at point " << at << " of " << points;
        if (at <= points) {
            ++covered;
        }
    }
    EXPECT_GT(covered, 3);
}

// Kills bg.in_flight_capacity, bg.in_flight_not_counted, bg.in_flight_not_released and
// isr.commands_one_per_tick: a burst of 14 distinct mode commands, the background polling twice
// per tick and the interrupt arriving at any point of the first pass: every command is answered
// exactly once, in order, and a configuration command after them is answered (nothing left in
// flight). At most MAILBOX_DEPTH - 1 wait for their results: more would overflow the result box.
TEST_F(MutationKills, ABurstOfModeCommandsAtTheInFlightLimitLosesNoAnswer)
{
    const int n = 14;
    int covered = 0;
    for (int at = 1; at < 60; at += 1) {
        hal_fake_reset();
        servo_init();
        step(1);
        set_float("follow_err_max_mm", 1000.0f);
        set_float("stall_travel_mm", 0.0f);
        enable();
        const int32_t mark = hal_fake.tx_count;
        for (int i = 0; i < n; ++i) {
            const hal_can_frame_t f = move_to(0.01f * (float)(i + 1));
            ASSERT_TRUE(hal_fake_rx(&f));
        }
        const hal_can_frame_t cfg = set_param_f((uint16_t)param_index("eps_mm"), 0.0061f);
        ASSERT_TRUE(hal_fake_rx(&cfg));
        const int points = poll_preempted_at(at);
        for (int t = 0; t < 12; ++t) {
            hal_fake_isr(servo_isr); // before the next pass takes the results
            servo_poll();
            servo_poll();
        }
        const auto r = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
        ASSERT_EQ(r.size(), (size_t)(n + 1)) << "preempted at point " << at << " of " << points;
        for (int i = 0; i < n; ++i) {
            EXPECT_EQ(r[i].cmd, CAN_CMD_MOVE_TO) << i;
            EXPECT_EQ(r[i].reason, SERVO_OK) << i;
        }
        EXPECT_EQ(r[n].cmd, CAN_CMD_SET_PARAM);
        EXPECT_EQ(g_servo_bg.in_flight, 0);
        EXPECT_EQ(g_servo_bg.move_target_mm, 0.01f * (float)n);
        if (at <= points) {
            ++covered;
        }
        if (at > points + 1) {
            break;
        }
    }
    EXPECT_GT(covered, 3);
}

// Kills isr.commands_one_per_tick: the commands handed over before a tick are all executed in it.
TEST_F(MutationKills, AllCommandsHandedOverBeforeATickRunInIt)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    enable();
    queue_frames({move_to(1.0f), move_to(2.0f), move_to(3.0f)});
    servo_poll();
    EXPECT_EQ(g_servo_bg.in_flight, 3);
    hal_fake_isr(servo_isr);
    servo_poll();
    EXPECT_EQ(g_servo_bg.in_flight, 0);
    EXPECT_EQ(g_servo_bg.move_target_mm, 3.0f);
}

// ================================================================ issue 16: what feeds the watchdog

// Kills bg.keepalive_not_fed, cfg.accepted_not_fed, cfg.refused_feeds, bg.get_status_feeds,
// bg.get_param_feeds, bg.decode_error_feeds: the background's feed, frame by frame.
TEST_F(MutationKills, TheBackgroundFeedsTheWatchdogForKeepaliveAndAcceptedConfigurationOnly)
{
    enable();
    can_cmd_t gp = cmd(CAN_CMD_GET_PARAM);
    gp.index = 0u;
    hal_can_frame_t short_frame = set_param_f((uint16_t)param_index("eps_mm"), 0.006f);
    short_frame.dlc = 7u;
    struct Case {
        const char *what;
        hal_can_frame_t f;
        uint32_t feeds;
    };
    const Case cases[] = {
        {"KEEPALIVE", simple(CAN_CMD_KEEPALIVE), 1u},
        {"accepted SET_PARAM", set_param_f((uint16_t)param_index("eps_mm"), 0.0062f), 1u},
        {"SET_PARAM out of range", set_param_f((uint16_t)param_index("eps_mm"), -1.0f), 0u},
        {"SET_PARAM of a read-only state", set_param_f((uint16_t)param_index("enc_mm_per_count"), 0.004f), 0u},
        {"GET_STATUS", simple(CAN_CMD_GET_STATUS), 0u},
        {"GET_PARAM", frame(gp), 0u},
        {"SET_PARAM of 7 bytes", short_frame, 0u},
        {"unknown command", simple(0x1Fu), 0u},
    };
    for (const auto &c : cases) {
        const uint32_t f0 = g_servo_link.feed_seq;
        ASSERT_TRUE(hal_fake_rx(&c.f));
        servo_poll();
        step(2);
        EXPECT_EQ(g_servo_link.feed_seq - f0, c.feeds) << c.what;
    }
}

// Kills isr.accepted_not_fed: an accepted mode command restarts the silence count (no KEEPALIVE).
TEST_F(MutationKills, AnAcceptedModeCommandFeedsTheWatchdog)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    enable();
    keepalive();
    step(40);
    ASSERT_EQ(reply_reason(move_to(0.5f), 3), SERVO_OK); // executed at about silence 41
    step(45);                                            // silence about 47 < 50
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
}

// Kills bg.busy_feeds and bg.aborted_feeds: frames refused busy or aborted never feed.
TEST_F(MutationKills, FramesRefusedBusyOrAbortedDoNotFeedTheWatchdog)
{
    enable();
    const uint32_t f0 = g_servo_link.feed_seq;
    std::vector<hal_can_frame_t> fr = {move_to(1.0f), set_param_f((uint16_t)param_index("eps_mm"), -1.0f),
                                       set_mode(SERVO_STATE_POSITIONING)};
    for (int i = 0; i < 30; ++i) {
        can_cmd_t c = cmd(CAN_CMD_GET_PARAM);
        c.index = (uint16_t)(i % params_count());
        fr.push_back(frame(c));
    }
    fr.push_back(simple(CAN_CMD_DISABLE));
    queue_frames(fr);
    for (int i = 0; i < 4; ++i) {
        servo_poll();
    }
    step(10);
    EXPECT_EQ(g_servo_link.feed_seq - f0, 0u) << "a refused SET_PARAM, an aborted SET_MODE, busy GET_PARAMs";
}

// ================================================================ issue 16: repeated transitions

// Kills isr.settle_ge, isr.settle_while_moving and mode.stop_settle_kept: a quick stop from rest
// at rest stays STOPPING for exactly SERVO_STOP_SETTLE_TICKS + 1 (11) ticks after the tick it
// began at the end of (the watchdog decides after the control, issue 19: settle count 1 on the
// tick after, the 11th ends it), the second one of the boot too.
TEST_F(MutationKills, EveryQuickStopOfABootSettlesForExactlyTenTicks)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.1f); // 10 ticks
    for (int round = 0; round < 2; ++round) {
        ASSERT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
        enable();
        keepalive(); // silence 0 at the next tick
        int ticks = 0;
        while (state() != SERVO_STATE_STOPPING && ticks < 100) {
            step(1);
            ++ticks;
        }
        ASSERT_EQ(state(), SERVO_STATE_STOPPING) << "round " << round;
        int stopping = 0;
        while (state() == SERVO_STATE_STOPPING && stopping < 100) {
            step(1);
            ++stopping;
        }
        EXPECT_EQ(state(), SERVO_STATE_FAULT) << "round " << round;
        EXPECT_EQ(status().faults, SERVO_FAULT_HOST_LOST) << "round " << round;
        EXPECT_EQ(stopping, 11) << "round " << round << ": settle ticks 1 (the tick after it began) to 11 (ends it)";
    }
}

// Kills isr.settle_while_moving: a quick stop from a move keeps STOPPING while the reference
// decelerates, and 10 ticks at rest after it.
TEST_F(MutationKills, AQuickStopFromAMoveSettlesOnlyAfterTheReferenceRests)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.8f); // 80 ticks: the 150 mm move still runs then
    enable();
    ASSERT_EQ(reply_reason(move_to(150.0f)), SERVO_OK);
    int stopping = 0;
    while (state() != SERVO_STATE_STOPPING && stopping < 200) {
        step(1);
        ++stopping;
    }
    ASSERT_EQ(state(), SERVO_STATE_STOPPING);
    int ticks = 0;
    int rest_at = -1;
    while (state() == SERVO_STATE_STOPPING && ticks < 500) {
        step(1);
        ++ticks;
        if (rest_at < 0 && status().ref_rest != 0u) {
            rest_at = ticks;
        }
    }
    ASSERT_GT(rest_at, 2) << "the reference was moving";
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_GE(ticks - rest_at, 9) << "10 settle ticks after the reference came to rest";
}

// Kills bg.hb_move_done_edge: with a long heartbeat period, the heartbeat is sent in the pass that
// sees MOVE_DONE rise, not at the next period.
TEST_F(MutationKills, AHeartbeatIsSentWhenMoveDoneRises)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.0f);
    set_float("hb_period_s", 10.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(0.2f)), SERVO_OK);
    int ticks = 0;
    while ((status().flags & SERVO_FLAG_MOVE_DONE) != 0u && ticks < 10) {
        step(1);
        ++ticks;
    }
    int32_t mark = hal_fake.tx_count;
    while ((status().flags & SERVO_FLAG_MOVE_DONE) == 0u && ticks < 300) {
        mark = hal_fake.tx_count;
        step(1);
        ++ticks;
    }
    ASSERT_NE(status().flags & SERVO_FLAG_MOVE_DONE, 0u);
    bool seen = false;
    for (int32_t i = mark; i < hal_fake.tx_count; ++i) {
        if ((hal_fake.tx[i].id & CAN_CODEC_CMD_MASK) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb{};
            can_codec_decode_heartbeat(&hal_fake.tx[i], &hb);
            seen = seen || (hb.flags & SERVO_FLAG_MOVE_DONE) != 0u;
        }
    }
    EXPECT_TRUE(seen) << "the tick MOVE_DONE rose";
}

// Kills bg.hb_faults_edge: a fault bit added in FAULT (the state unchanged) is sent at once.
TEST_F(MutationKills, AHeartbeatIsSentWhenAFaultBitIsAddedInFault)
{
    set_float("hb_period_s", 10.0f);
    ASSERT_EQ(reply_reason(simple(CAN_CMD_ESTOP)), SERVO_OK);
    step(3);
    ASSERT_EQ(state(), SERVO_STATE_FAULT);
    hal_fake.amp_fault = true;
    const int32_t mark = hal_fake.tx_count;
    step(2);
    bool seen = false;
    for (int32_t i = mark; i < hal_fake.tx_count; ++i) {
        if ((hal_fake.tx[i].id & CAN_CODEC_CMD_MASK) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb{};
            can_codec_decode_heartbeat(&hal_fake.tx[i], &hb);
            seen = seen || hb.faults == (SERVO_FAULT_ESTOP | SERVO_FAULT_AMPLIFIER);
        }
    }
    EXPECT_TRUE(seen);
}

// ================================================================ issue 16: range edges

// Kills can.dlc_ge and can.any_length_disable: ESTOP and DISABLE of any length 0..8 are taken,
// 8 bytes too; 9 are not.
TEST(CodecMutationKills, StopFramesOfZeroToEightBytesDecodeAndNineDoNot)
{
    for (uint16_t cmd_id : {(uint16_t)CAN_CMD_ESTOP, (uint16_t)CAN_CMD_DISABLE}) {
        for (uint16_t dlc = 0; dlc <= 9u; ++dlc) {
            hal_can_frame_t f = simple(cmd_id);
            f.dlc = dlc;
            can_cmd_t c{};
            EXPECT_EQ(can_codec_decode(&f, &c), (dlc <= 8u) ? SERVO_OK : SERVO_E_LENGTH) << cmd_id << " dlc " << dlc;
        }
    }
    hal_can_frame_t g = move_to(1.0f);
    can_cmd_t c{};
    EXPECT_EQ(can_codec_decode(&g, &c), SERVO_OK) << "8 bytes";
}

// Kills can.mode_min, can.source_le, can.type_byte_wide, wire.get_mask: the byte edges.
TEST(CodecMutationKills, ByteValuesAtTheirEdges)
{
    can_cmd_t c{};
    for (uint16_t mode = 0; mode <= 4u; ++mode) {
        hal_can_frame_t f = set_mode(1u);
        f.data[0] = mode;
        EXPECT_EQ(can_codec_decode(&f, &c), (mode >= 1u && mode <= 3u) ? SERVO_OK : SERVO_E_RANGE) << mode;
    }
    hal_can_frame_t r = simple(CAN_CMD_RESTORE);
    for (uint16_t src = 0; src <= 2u; ++src) {
        r.data[0] = src;
        EXPECT_EQ(can_codec_decode(&r, &c), (src <= 1u) ? SERVO_OK : SERVO_E_RANGE) << src;
        if (src <= 1u) {
            EXPECT_EQ(c.source, src);
        }
    }
    hal_can_frame_t sp = set_param_f(1u, 1.5f);
    sp.data[3] = 0xFFu; // padding
    EXPECT_EQ(can_codec_decode(&sp, &c), SERVO_OK);
    EXPECT_EQ(c.value.f, 1.5f);
    hal_can_frame_t gp = simple(CAN_CMD_GET_PARAM);
    gp.data[0] = 0xFFu;
    gp.data[1] = 0xFFu;
    EXPECT_EQ(can_codec_decode(&gp, &c), SERVO_OK);
    EXPECT_EQ(c.index, 0xFFFFu);
    hal_can_frame_t sg = simple(CAN_CMD_SET_GAINS);
    for (int i = 0; i < 8; ++i) {
        sg.data[i] = 0xFFu;
    }
    EXPECT_EQ(can_codec_decode(&sg, &c), SERVO_OK);
    EXPECT_EQ(c.rho, 65535.0f * 1.0e-4f); // 1e-4 per unit (can_codec.c)
    EXPECT_EQ(c.eps_mm, 16777215.0f * 1.0e-6f); // 1e-6 mm per unit
    EXPECT_EQ(wire_get_uint(sg.data, 0, 4), 0xFFFFFFFFu);
}

// Kills par.stall_travel_edge, par.stall_off_refused, par.enc_v_margin_dropped and
// par.counts_max_lt: parameter checks at their edges.
TEST(ParamsMutationKills, StallTravelEncoderSpeedAndCountRangeAtTheirEdges)
{
    servo_params_t p;
    params_defaults(&p);
    p.stall_travel_mm = 4.0f * p.enc_mm_per_count;
    EXPECT_EQ(params_check(&p), SERVO_OK) << "exactly 4 counts";
    p.stall_travel_mm = 3.9f * p.enc_mm_per_count;
    EXPECT_EQ(params_check(&p), SERVO_E_RANGE);
    p.stall_travel_mm = 0.0f;
    EXPECT_EQ(params_check(&p), SERVO_OK) << "off";
    params_defaults(&p);
    p.enc_v_max_mm_s = PARAMS_ENC_V_MARGIN * p.move_v_max_mm_s;
    EXPECT_EQ(params_check(&p), SERVO_OK) << "exactly the margin";
    p.enc_v_max_mm_s = 1.2f * p.move_v_max_mm_s;
    EXPECT_EQ(params_check(&p), SERVO_E_RANGE) << "below 1.25 x";
    params_defaults(&p);
    p.enc_mm_per_count = 1.0f / 2048.0f;
    p.pos_max_mm = PARAMS_COUNTS_MAX * p.enc_mm_per_count; // 8192 mm, exact
    EXPECT_EQ(params_check(&p), SERVO_OK) << "exactly PARAMS_COUNTS_MAX counts";
    p.pos_max_mm = (PARAMS_COUNTS_MAX + 2.0f) * p.enc_mm_per_count;
    EXPECT_EQ(params_check(&p), SERVO_E_RANGE);
}

// ================================================================ issue 16: the stall monitor

// Kills isr.stall_ge: a reference that travels exactly stall_travel_mm (0.5 mm, a MOVE_TO 0.5 from
// 0) with the count standing does not trip; 5 um more does (the monitor trips beyond the travel).
TEST_F(MutationKills, StallTripsBeyondItsTravelNotAtIt)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("host_timeout_s", 0.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(0.5f)), SERVO_OK);
    step(200);
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
    EXPECT_EQ(status().ref_mm, 0.5f);
    ASSERT_EQ(reply_reason(move_to(0.51f)), SERVO_OK);
    step(200);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_STALL);
}

// Kills isr.stall_not_rebased: an encoder that follows the reference restarts the travel at each
// change of its count, so a 20 mm move (40 x the travel) ends without a stall.
TEST_F(MutationKills, AFollowingEncoderRestartsTheStallTravel)
{
    set_float("host_timeout_s", 0.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(20.0f)), SERVO_OK);
    for (int i = 0; i < 400; ++i) {
        hal_fake.enc_counts = (int32_t)std::lround(status().ref_mm / 0.005f);
        step(1);
    }
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
    EXPECT_EQ(status().faults, 0u);
    EXPECT_EQ(status().ref_mm, 20.0f);
}

// Kills isr.brake_extra_tick and isr.stall_off_ignored: the stall stop holds zero command for
// exactly brake_ticks ticks (the trip tick included), then FAULT; with stall_travel_mm = 0 the same
// standing count never trips.
TEST_F(MutationKills, StallBrakesForExactlyItsTicksAndIsOffAtZeroTravel)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("host_timeout_s", 0.0f);
    servo_rt_t rt{};
    servo_derive(servo_get_params(), &g_servo_bg.trk, 100, &rt);
    enable();
    const hal_can_frame_t f = move_to(10.0f);
    ASSERT_TRUE(hal_fake_rx(&f));
    int ticks = 0;
    while (state() != SERVO_STATE_FAULT && ticks < 300) {
        step(1);
        ++ticks;
    }
    ASSERT_EQ(status().faults, SERVO_FAULT_STALL);
    // count the ticks from the trip: replay with the state read every tick
    ASSERT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    enable();
    ASSERT_TRUE(hal_fake_rx(&f));
    int braking = 0;
    bool tripped = false;
    for (int i = 0; i < 300 && state() != SERVO_STATE_FAULT; ++i) {
        hal_fake_isr(servo_isr);
        servo_poll();
        const bool stopping = state() == SERVO_STATE_STOPPING;
        tripped = tripped || stopping;
        braking += stopping ? 1 : 0;
        if (tripped) {
            EXPECT_EQ(hal_fake.cmd_v, 0.0f);
        }
    }
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(braking, rt.brake_ticks - 1) << "the trip tick and brake_ticks - 1 more, the last ends it";
    set_float("stall_travel_mm", 0.0f);
    ASSERT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    enable();
    ASSERT_EQ(reply_reason(move_to(10.0f)), SERVO_OK);
    step(300);
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
}

// Kills der.guard_uncapped, der.trip_max_sign, der.trip_min_round: the soft-limit trip points lie
// outside the limits by the guard, which is never more than the following-error window, and each is
// the last count inside the guarded limit (counts beyond it trip).
TEST(DeriveMutationKills, TripPointsAreTheLastCountsInsideTheGuardedLimits)
{
    for (float follow : {5.0f, 0.012f}) {
        servo_params_t p;
        params_defaults(&p);
        p.follow_err_max_mm = follow;
        p.pos_min_mm = -12.3456f; // off the count grid
        p.pos_max_mm = 45.6789f;
        ASSERT_EQ(params_check(&p), SERVO_OK);
        servo_trk_req_t trk{};
        servo_rt_t rt{};
        servo_derive(&p, &trk, 100, &rt);
        const float guard = servo_derive_limit_guard_mm(&p, nullptr); // law (18) at the defaults
        EXPECT_GT(guard, 0.0f);
        EXPECT_LE(guard, follow) << "never more than the following-error window";
        const float res = p.enc_mm_per_count;
        const float lo = p.pos_min_mm - guard;
        const float hi = p.pos_max_mm + guard;
        EXPECT_GE((float)rt.trip_min_counts * res, lo) << follow;
        EXPECT_LT((float)(rt.trip_min_counts - 1) * res, lo) << follow;
        EXPECT_LE((float)rt.trip_max_counts * res, hi) << follow;
        EXPECT_GT((float)(rt.trip_max_counts + 1) * res, hi) << follow;
        EXPECT_GE(rt.trip_max_counts, rt.pos_max_counts);
        EXPECT_LE(rt.trip_min_counts, rt.pos_min_counts);
        if (follow < 1.0f) {
            EXPECT_EQ(guard, follow) << "the band's guard is larger than 0.012 mm at the defaults";
        }
    }
}

// ================================================================ issue 16: narrowing the limits

// Kills cfg.keep_one_side: one limit narrowed while the axis moves is refused (the other limit
// unchanged is no widening).
TEST_F(MutationKills, NarrowingEitherLimitWhileMovingIsRefused)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(150.0f)), SERVO_OK);
    step(10);
    ASSERT_EQ(status().ref_rest, 0u);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 180.0f)), SERVO_E_STATE);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_min_mm"), -180.0f)), SERVO_E_STATE);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 250.0f)), SERVO_OK) << "widening";
}

// Kills cfg.keep_stopping: during a quick stop the limits are not narrowed, even with the
// reference at rest in its settle ticks.
TEST_F(MutationKills, NarrowingDuringAQuickStopIsRefusedEvenAtRest)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.1f);
    enable();
    int ticks = 0;
    while (state() != SERVO_STATE_STOPPING && ticks < 100) {
        step(1);
        ++ticks;
    }
    ASSERT_EQ(state(), SERVO_STATE_STOPPING);
    ASSERT_EQ(status().ref_rest, 1u);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 150.0f), 2), SERVO_E_STATE);
}

// Kills cfg.keep_ref_unchecked and cfg.keep_target_upper: at rest, narrowed limits must hold the
// axis, the reference and, in POSITIONING, the last MOVE_TO target (here the encoder stands at 0
// while the reference rests at 50 mm).
TEST_F(MutationKills, NarrowedLimitsMustHoldTheReferenceAndTheLastTarget)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(50.0f)), SERVO_OK);
    step(300);
    ASSERT_EQ(status().ref_rest, 1u);
    ASSERT_EQ(status().ref_mm, 50.0f);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 40.0f)), SERVO_E_STATE)
        << "the reference at 50 mm lies outside";
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 60.0f)), SERVO_OK);
    // the axis re-enabled at 0 and positioning at rest there: the last target (50) still counts
    ASSERT_EQ(reply_reason(simple(CAN_CMD_DISABLE)), SERVO_OK);
    enable();
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_POSITIONING)), SERVO_OK);
    step(5);
    ASSERT_EQ(state(), SERVO_STATE_POSITIONING);
    ASSERT_EQ(status().ref_rest, 1u);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 40.0f)), SERVO_E_STATE)
        << "the last MOVE_TO target at 50 mm lies outside";
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 55.0f)), SERVO_OK);
}

// Kills cfg.keep_ref_unchecked: at rest with the axis reading two counts below its reference, a
// new pos_max between the two is refused (state): the reference would rest outside the limits.
TEST_F(MutationKills, NarrowingBetweenThePositionAndTheReferenceIsRefused)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.0f);
    hal_fake.enc_counts = 2000; // 10 mm
    step(2);
    enable();
    ASSERT_EQ(status().ref_rest, 1u);
    ASSERT_EQ(status().ref_mm, 10.0f);
    hal_fake.enc_counts = 1998; // 9.990 mm: 10 um below the reference, well inside the guard
    step(2);
    ASSERT_EQ(status().faults, 0u);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 9.995f)), SERVO_E_STATE)
        << "the position (9.990) is inside, the reference (10.000) is not";
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 10.0f)), SERVO_OK);
}

// Kills mode.position_checks_ref: SET_MODE 2 resumes the last target only while it lies inside
// the present limits (narrowed at rest in HOLD after the move was stopped).
TEST_F(MutationKills, ResumingATargetOutsideNarrowedLimitsIsRefused)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(150.0f)), SERVO_OK);
    step(20);
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_HOLD)), SERVO_OK);
    step(100);
    ASSERT_EQ(status().ref_rest, 1u);
    ASSERT_LT(status().ref_mm, 90.0f);
    ASSERT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 100.0f)), SERVO_OK);
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_POSITIONING)), SERVO_E_RANGE);
    ASSERT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 150.0f)), SERVO_OK);
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_POSITIONING)), SERVO_OK) << "the target on the limit";
}

// Kills mode.limits_never_at_rest and mode.limits_while_moving: motion limits changed while enabled
// apply from the next command at rest, never to a running profile (no velocity jump).
TEST_F(MutationKills, NewMotionLimitsApplyFromRestNotToARunningMove)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    set_float("host_timeout_s", 0.0f);
    enable();
    set_float("move_v_max_mm_s", 20.0f); // enabled, at rest
    ASSERT_EQ(reply_reason(move_to(5.0f)), SERVO_OK);
    float prev = status().ref_mm;
    float vmax = 0.0f;
    for (int i = 0; i < 100; ++i) {
        step(1);
        vmax = std::max(vmax, std::fabs(status().ref_mm - prev) / 0.01f);
        prev = status().ref_mm;
    }
    EXPECT_LE(vmax, 20.0f * 1.001f) << "the new limit from rest";
    EXPECT_GT(vmax, 15.0f);
    // moving at 20 mm/s: new limits and a new target while it runs
    ASSERT_EQ(reply_reason(move_to(-5.0f)), SERVO_OK);
    step(40);
    set_float("move_v_max_mm_s", 80.0f);
    prev = status().ref_mm;
    float v_prev = 0.0f;
    float dv_max = 0.0f;
    const hal_can_frame_t f = move_to(-8.0f);
    ASSERT_TRUE(hal_fake_rx(&f));
    for (int i = 0; i < 60; ++i) {
        step(1);
        const float v = (status().ref_mm - prev) / 0.01f;
        if (i > 0) {
            dv_max = std::max(dv_max, std::fabs(v - v_prev));
        }
        v_prev = v;
        prev = status().ref_mm;
    }
    const float a_max = servo_get_params()->move_a_max_mm_s2;
    EXPECT_LE(dv_max, a_max * 0.01f * 1.01f) << "no velocity jump: the running profile continues";
}

// Issue 19: the interrupt derives the stall threshold when it takes a configuration, not every
// tick; a stall_travel_mm written while enabled acts from the swap on. Off (0), a reference
// 20 mm away with a standing count trips nothing; switched on during the move (0.5 mm), the
// first tick after the swap sees the travel since the count last changed and stops on STALL.
TEST_F(MutationKills, StallTravelWrittenWhileEnabledActsFromTheSwap)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("host_timeout_s", 0.0f);
    set_float("stall_travel_mm", 0.0f); // off
    enable();
    ASSERT_EQ(reply_reason(move_to(20.0f)), SERVO_OK);
    step(50);
    ASSERT_EQ(state(), SERVO_STATE_POSITIONING) << "off: the standing count trips nothing";
    ASSERT_GT(std::fabs(status().ref_mm), 0.5f) << "the reference has moved";
    set_float("stall_travel_mm", 0.5f); // swapped in while moving
    step(200);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults & SERVO_FAULT_STALL, SERVO_FAULT_STALL);
}

// ... and switched off while enabled (from the default 0.5 mm), a move with a standing count
// no longer trips it.
TEST_F(MutationKills, StallTravelSwitchedOffWhileEnabledTripsNothing)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("host_timeout_s", 0.0f);
    enable();
    set_float("stall_travel_mm", 0.0f); // swapped in while holding
    ASSERT_EQ(reply_reason(move_to(20.0f)), SERVO_OK);
    step(300);
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
    EXPECT_EQ(status().faults, 0u);
    EXPECT_GT(std::fabs(status().ref_mm), 5.0f);
}

// Issue 19: the band (band_smc_mm / band_trk_mm of the configuration, by the law and its lag) is
// chosen again after each swap, not every tick: a Delta written while holding shows in the band
// of the next status, the one of the configuration in use.
TEST_F(MutationKills, BandFollowsADeltaWrittenWhileEnabled)
{
    set_float("host_timeout_s", 0.0f);
    enable();
    step(3);
    const float b0 = status().band_mm;
    EXPECT_EQ(b0, g_servo_link.shadow.band_smc_mm) << "HOLD: the SMC's band";
    set_float("big_delta1_mm", 0.4f); // from 0.2
    step(2);
    EXPECT_EQ(status().band_mm, g_servo_link.shadow.band_smc_mm);
    EXPECT_GT(status().band_mm, b0);
}

} // namespace
