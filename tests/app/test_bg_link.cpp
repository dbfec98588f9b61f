// SPDX-License-Identifier: MIT
// The background's CAN handling and the cross-context handover (issue 16, defects 4, 5, 8 and 9):
// answers before telemetry and none lost, ESTOP and DISABLE at the next tick whatever waits, in an
// order a host can rely on, and the status and gains seqlocks never handing out a torn copy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "app_test_util.h"
#include "fake_drive_test.h"

extern "C" {
#include "fake/hal_fake.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_fault.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "servo/servo_err.h"
}

using namespace apptest;

namespace {

uint16_t idx(const char *name) { return (uint16_t)param_index(name); }

/** The interrupt, run where the fake's preemption point fires. */
void isr_here()
{
    hal_fake.in_isr += 1;
    servo_isr();
    hal_fake.in_isr -= 1;
}

class BgLink : public FakeDriveTest {
protected:
    /** ticks control ticks, each followed by polls background passes; before each pass the bus
     *  transmits tx_per_poll frames from the controller's transmit queue. */
    void run(int ticks, int polls, int tx_per_poll = 0)
    {
        for (int t = 0; t < ticks; ++t) {
            hal_fake_isr(servo_isr);
            for (int p = 0; p < polls; ++p) {
                if (tx_per_poll > 0) {
                    hal_fake_can_transmit(tx_per_poll);
                }
                servo_poll();
            }
        }
    }

    static std::vector<hal_can_frame_t> since(int32_t mark)
    {
        return std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count);
    }

    static int count(const std::vector<hal_can_frame_t> &v, uint16_t cmd)
    {
        int n = 0;
        for (const auto &f : v) {
            n += ((f.id & CAN_CODEC_CMD_MASK) == cmd) ? 1 : 0;
        }
        return n;
    }

    static void queue(const std::vector<hal_can_frame_t> &frames)
    {
        for (const auto &f : frames) {
            ASSERT_TRUE(hal_fake_rx(&f));
        }
    }

    /** Frames read by one background pass, then one control tick: the status of that tick. */
    static servo_status_t read_then_tick(const std::vector<hal_can_frame_t> &frames)
    {
        queue(frames);
        servo_poll();
        hal_fake_isr(servo_isr);
        return status();
    }

    /** The REPLY to cmd among v (reason -1 when there is none). */
    static can_reply_t reply_to(const std::vector<hal_can_frame_t> &v, uint16_t cmd)
    {
        for (const auto &r : replies(v)) {
            if (r.cmd == cmd) {
                return r;
            }
        }
        can_reply_t none{};
        none.reason = 0xFFFFu;
        return none;
    }
};

struct Stop {
    const char *name;
    uint16_t cmd;
    uint16_t state;  // where it leaves an enabled drive
    uint16_t faults; // and the faults then
};
const Stop kStops[] = {
    {"ESTOP", CAN_CMD_ESTOP, SERVO_STATE_FAULT, SERVO_FAULT_ESTOP},
    {"DISABLE", CAN_CMD_DISABLE, SERVO_STATE_DISABLED, 0u},
};

// ================================================================ defect 4: replies first

TEST_F(BgLink, TelemetryPeriodShorterThanATickSendsOneBurstPerTick)
{
    set_float("telem_period_s", 0.001f); // 0.1 tick at 100 Hz
    for (int k = 0; k < 20; ++k) {
        const int32_t mark = hal_fake.tx_count;
        run(1, 10); // the background runs ten passes per tick
        const auto out = since(mark);
        EXPECT_EQ(count(out, CAN_CMD_TELEM_POS), 1) << "tick " << k;
        EXPECT_EQ(count(out, CAN_CMD_TELEM_METER), 1) << "tick " << k;
    }
}

TEST_F(BgLink, HeartbeatPeriodShorterThanATickSendsOnePerTick)
{
    ASSERT_EQ(reply_reason(set_param_i(idx("ctrl_rate_hz"), 40)), SERVO_OK);
    set_float("hb_period_s", 0.01f); // 0.4 tick at 40 Hz
    run(2, 1);
    for (int k = 0; k < 20; ++k) {
        const int32_t mark = hal_fake.tx_count;
        run(1, 10);
        EXPECT_EQ(count(since(mark), CAN_CMD_HEARTBEAT), 1) << "tick " << k;
    }
}

// The bus stalls with the controller's queue full of telemetry while an ENABLE executes: the
// first slot that frees carries its REPLY (not more telemetry), and it reaches the bus.
TEST_F(BgLink, ReplyOfAnExecutedEnableTakesTheFirstFreeTransmitSlot)
{
    set_float("telem_period_s", 0.001f);
    hal_fake.tx_capacity = 8;
    hal_fake.tx_sent = hal_fake.tx_count; // the queue starts empty
    run(3, 10);
    ASSERT_EQ(hal_fake_tx_waiting(), 8) << "telemetry filled the queue";
    queue({simple(CAN_CMD_ENABLE)});
    run(3, 10);
    ASSERT_EQ(status().state, SERVO_STATE_HOLD) << "ENABLE executed";
    const int32_t first_free = hal_fake.tx_count; // the next frame accepted takes the first free slot
    run(20, 10, 1);
    const can_reply_t r = reply_to(since(first_free), CAN_CMD_ENABLE);
    ASSERT_EQ(r.reason, SERVO_OK) << "the REPLY of the executed ENABLE is sent";
    EXPECT_EQ(r.state, SERVO_STATE_HOLD);
    ASSERT_GT(hal_fake.tx_count, first_free);
    EXPECT_EQ((hal_fake.tx[first_free].id & CAN_CODEC_CMD_MASK), (uint32_t)CAN_CMD_REPLY)
        << "the first free slot goes to the REPLY";
    EXPECT_GT(hal_fake.tx_sent, first_free) << "and the bus transmits it";
}

void bus_frees_one() { hal_fake_can_transmit(1); }

// The bus runs on its own: a slot that frees at any point of a pass while a REPLY waits goes to
// the REPLY, never to that pass's heartbeat or telemetry.
TEST_F(BgLink, ASlotFreedDuringAPassGoesToTheWaitingReply)
{
    int max_points = 0;
    for (int at = 1; at < 80; ++at) {
        hal_fake_reset();
        servo_init();
        step(1);
        set_float("telem_period_s", 0.001f);
        hal_fake.tx_capacity = 8;
        hal_fake.tx_sent = hal_fake.tx_count;
        run(3, 10);
        ASSERT_EQ(hal_fake_tx_waiting(), 8);
        queue({simple(CAN_CMD_ENABLE)});
        run(1, 1);               // handed over
        hal_fake_isr(servo_isr); // executed: its result waits for the background
        const int32_t full_at = hal_fake.tx_count;
        const int points = poll_with_hook_at(bus_frees_one, at);
        max_points = std::max(max_points, points);
        for (int i = 0; i < 3; ++i) {
            servo_poll(); // the bus transmits nothing more
        }
        if (at > points) {
            break; // no slot freed in that pass
        }
        ASSERT_GT(hal_fake.tx_count, full_at) << "slot freed at point " << at;
        const auto first = replies(std::vector<hal_can_frame_t>(hal_fake.tx + full_at, hal_fake.tx + full_at + 1));
        ASSERT_EQ(first.size(), 1u) << "slot freed at point " << at << " went to another frame";
        EXPECT_EQ(first[0].cmd, CAN_CMD_ENABLE);
        EXPECT_EQ(first[0].reason, SERVO_OK);
    }
    EXPECT_GT(max_points, 3);
}

// 40 GET_PARAMs while the bus transmits nothing: the drive stops reading what it could not answer,
// and once the bus moves every one is answered, in order.
TEST_F(BgLink, AnswersWaitForTheBusAndNoneIsLost)
{
    set_float("telem_period_s", 0.0f);
    hal_fake.tx_capacity = 4;
    hal_fake.tx_sent = hal_fake.tx_count;
    const int32_t mark = hal_fake.tx_count;
    std::vector<hal_can_frame_t> asks;
    for (int i = 0; i < 40; ++i) {
        can_cmd_t c = cmd(CAN_CMD_GET_PARAM);
        c.index = (uint16_t)(i % params_count());
        asks.push_back(frame(c));
    }
    queue(asks);
    run(5, 10);
    EXPECT_GT(hal_fake.rx_count, 0) << "frames that could not be answered stay on the bus";
    run(60, 10, 1);
    std::vector<int> answered;
    for (const auto &f : since(mark)) {
        if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_PARAM_VALUE) {
            answered.push_back(f.data[0] | (f.data[1] << 8));
        }
    }
    ASSERT_EQ(answered.size(), 40u);
    for (int i = 0; i < 40; ++i) {
        EXPECT_EQ(answered[(size_t)i], i % params_count()) << i;
    }
    EXPECT_EQ(hal_fake.rx_count, 0);
}

// ================================================================ defect 5: ESTOP and DISABLE at once

// A SET_PARAM waits for a MOVE_TO in flight; the ESTOP (DISABLE) behind it takes effect at the
// tick after the background read it.
TEST_F(BgLink, EstopAndDisableBehindASetParamWaitingForAMoveTakeEffectAtTheNextTick)
{
    for (const Stop &s : kStops) {
        hal_fake_reset();
        servo_init();
        step(1);
        enable();
        const uint32_t t0 = status().tick;
        const int32_t mark = hal_fake.tx_count;
        const servo_status_t st = read_then_tick({move_to(1.0f), set_param_f(idx("eps_mm"), 0.006f), simple(s.cmd)});
        EXPECT_EQ(st.tick, t0 + 1u) << s.name;
        EXPECT_EQ(st.state, s.state) << s.name;
        EXPECT_EQ(st.faults, s.faults) << s.name;
        EXPECT_FALSE(hal_fake.enabled) << s.name;
        step(3);
        const auto out = since(mark);
        EXPECT_EQ(replies(out).size(), 3u) << s.name << ": every frame answered";
        EXPECT_EQ(reply_to(out, CAN_CMD_MOVE_TO).reason, SERVO_OK) << s.name << ": in flight before it";
        EXPECT_EQ(reply_to(out, s.cmd).reason, SERVO_OK) << s.name;
        EXPECT_EQ(reply_to(out, s.cmd).state, s.state) << s.name << ": the REPLY says the state it left";
        EXPECT_EQ(reply_to(out, CAN_CMD_SET_PARAM).reason, SERVO_OK) << s.name;
    }
}

// A mode command held because a configuration is on its way (dirty): the ESTOP (DISABLE) behind it
// takes effect at the next tick; the held mode command, sent before it, is refused (aborted).
TEST_F(BgLink, EstopAndDisableBehindAModeCommandHeldByAConfigurationTakeEffectAtTheNextTick)
{
    for (const Stop &s : kStops) {
        hal_fake_reset();
        servo_init();
        step(1);
        enable();
        const uint32_t t0 = status().tick;
        const int32_t mark = hal_fake.tx_count;
        const servo_status_t st =
            read_then_tick({set_param_f(idx("eps_mm"), 0.006f), set_mode(SERVO_STATE_POSITIONING), simple(s.cmd)});
        EXPECT_EQ(st.tick, t0 + 1u) << s.name;
        EXPECT_EQ(st.state, s.state) << s.name;
        EXPECT_EQ(st.faults, s.faults) << s.name;
        step(3);
        const auto out = since(mark);
        EXPECT_EQ(replies(out).size(), 3u) << s.name;
        EXPECT_EQ(reply_to(out, CAN_CMD_SET_MODE).reason, SERVO_E_ABORTED) << s.name;
        EXPECT_EQ(reply_to(out, s.cmd).reason, SERVO_OK) << s.name;
        EXPECT_EQ(status().state, s.state) << s.name << ": nothing undid it";
    }
}

// meter_recentre = 1 re-sets dirty at each meter result, holding mode commands; an ESTOP (DISABLE)
// behind one still takes effect at the next tick.
TEST_F(BgLink, EstopAndDisableWithMeterRecentringTakeEffectAtTheNextTick)
{
    for (const Stop &s : kStops) {
        hal_fake_reset();
        servo_init();
        step(1);
        set_float("host_timeout_s", 0.0f);
        ASSERT_EQ(reply_reason(set_param_i(idx("meter_recentre"), 1)), SERVO_OK);
        enable();
        int k = 0;
        while (g_servo_bg.dirty == 0 && k++ < 300) {
            step(1);
        }
        ASSERT_NE(g_servo_bg.dirty, 0) << s.name << ": a meter result re-centred d*";
        const uint32_t t0 = status().tick;
        const servo_status_t st = read_then_tick({set_mode(SERVO_STATE_POSITIONING), simple(s.cmd)});
        EXPECT_EQ(st.tick, t0 + 1u) << s.name;
        EXPECT_EQ(st.state, s.state) << s.name;
        EXPECT_EQ(st.faults, s.faults) << s.name;
    }
}

// ---------------------------------------------------------------- the orders a host relies on

enum class Start { Disabled, Fault, Hold };

/** Boot into start, queue frames, one background pass with the interrupt at its preemption point
 *  `at` (0: none), then ten ticks; `polls` background passes between two ticks (the background
 *  runs faster than the interrupt). The end status; *points: the points of the first pass. */
servo_status_t session(Start start, const std::vector<hal_can_frame_t> &frames, int at, int polls, int *points,
                       std::vector<can_reply_t> *rep)
{
    hal_fake_reset();
    servo_init();
    hal_fake_isr(servo_isr);
    servo_poll();
    auto send1 = [](const hal_can_frame_t &f) {
        hal_fake_rx(&f);
        for (int i = 0; i < 3; ++i) {
            hal_fake_isr(servo_isr);
            servo_poll();
        }
    };
    send1(set_param_f(idx("host_timeout_s"), 0.0f));
    if (start == Start::Fault) {
        send1(simple(CAN_CMD_ESTOP));
    } else if (start == Start::Hold) {
        send1(simple(CAN_CMD_ENABLE));
    } else {
        // DISABLED since boot
    }
    const int32_t mark = hal_fake.tx_count;
    for (const auto &f : frames) {
        EXPECT_TRUE(hal_fake_rx(&f));
    }
    hal_fake.preempt_hook = isr_here;
    hal_fake.preempt_at = at;
    hal_fake.preempt_points = 0;
    servo_poll();
    *points = hal_fake.preempt_points;
    hal_fake.preempt_hook = nullptr;
    for (int p = 1; p < polls; ++p) {
        servo_poll();
    }
    for (int i = 0; i < 10; ++i) {
        hal_fake_isr(servo_isr);
        for (int p = 0; p < polls; ++p) {
            servo_poll();
        }
    }
    *rep = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
    return status();
}

struct Order {
    const char *what;
    Start start;
    std::vector<hal_can_frame_t> frames;
    uint16_t end_state;
    uint16_t end_faults;
};

void expect_order(const Order &o)
{
    for (const int polls : {1, 3}) {
        int covered = 0;
        for (int at = 0; at < 400; ++at) {
            int points = 0;
            std::vector<can_reply_t> rep;
            const servo_status_t st = session(o.start, o.frames, at, polls, &points, &rep);
            const std::string where = std::string(o.what) + ", " + std::to_string(polls) +
                                      " passes a tick, interrupt at point " + std::to_string(at);
            EXPECT_EQ(st.state, o.end_state) << where;
            EXPECT_EQ(st.faults, o.end_faults) << where;
            EXPECT_EQ(hal_fake.enabled, servo_mode_enabled((servo_state_t)o.end_state)) << where;
            EXPECT_EQ(rep.size(), o.frames.size()) << where << ": every frame answered";
            for (const auto &r : rep) {
                if (r.cmd == CAN_CMD_ESTOP || r.cmd == CAN_CMD_DISABLE) {
                    EXPECT_FALSE(servo_mode_enabled((servo_state_t)r.state)) << where << ": the REPLY to " << r.cmd
                                                                            << " says the state it left";
                }
            }
            covered = at;
            if (at > points) {
                break;
            }
        }
        EXPECT_GT(covered, 3) << o.what << ": preemption points exercised";
    }
}

const hal_can_frame_t kDirty = set_param_f(idx("eps_mm"), 0.006f); // holds the mode commands behind it

TEST_F(BgLink, ClearFaultsEnableEstopInThatOrderEndInFault)
{
    expect_order({"CLEAR_FAULTS, ENABLE, ESTOP",
                  Start::Fault,
                  {simple(CAN_CMD_CLEAR_FAULTS), simple(CAN_CMD_ENABLE), simple(CAN_CMD_ESTOP)},
                  SERVO_STATE_FAULT,
                  SERVO_FAULT_ESTOP});
    expect_order({"SET_PARAM, CLEAR_FAULTS, ENABLE, ESTOP",
                  Start::Fault,
                  {kDirty, simple(CAN_CMD_CLEAR_FAULTS), simple(CAN_CMD_ENABLE), simple(CAN_CMD_ESTOP)},
                  SERVO_STATE_FAULT,
                  SERVO_FAULT_ESTOP});
}

TEST_F(BgLink, EnableThenDisableEndsDisabled)
{
    expect_order({"ENABLE, DISABLE", Start::Disabled, {simple(CAN_CMD_ENABLE), simple(CAN_CMD_DISABLE)},
                  SERVO_STATE_DISABLED, 0u});
    expect_order({"SET_PARAM, ENABLE, DISABLE", Start::Disabled,
                  {kDirty, simple(CAN_CMD_ENABLE), simple(CAN_CMD_DISABLE)}, SERVO_STATE_DISABLED, 0u});
    expect_order({"MOVE_TO, SET_PARAM, SET_MODE 1, DISABLE", Start::Hold,
                  {move_to(1.0f), kDirty, set_mode(SERVO_STATE_HOLD), simple(CAN_CMD_DISABLE)},
                  SERVO_STATE_DISABLED, 0u});
}

TEST_F(BgLink, DisableThenEnableEndsEnabled)
{
    expect_order({"DISABLE, ENABLE", Start::Hold, {simple(CAN_CMD_DISABLE), simple(CAN_CMD_ENABLE)},
                  SERVO_STATE_HOLD, 0u});
    expect_order({"SET_PARAM, DISABLE, ENABLE", Start::Hold,
                  {kDirty, simple(CAN_CMD_DISABLE), simple(CAN_CMD_ENABLE)}, SERVO_STATE_HOLD, 0u});
    expect_order({"ESTOP, CLEAR_FAULTS, ENABLE", Start::Hold,
                  {simple(CAN_CMD_ESTOP), simple(CAN_CMD_CLEAR_FAULTS), simple(CAN_CMD_ENABLE)},
                  SERVO_STATE_HOLD, 0u});
}

// What the abort refuses: exactly the mode commands still waiting in the drive when the stop came;
// configuration commands before it are still decided, commands after it run after it.
TEST_F(BgLink, AStopRefusesOnlyTheModeCommandsWaitingBeforeIt)
{
    enable();
    const int32_t mark = hal_fake.tx_count;
    queue({kDirty, move_to(5.0f), set_param_f(idx("delta_mm"), 0.02f), simple(CAN_CMD_DISABLE),
           simple(CAN_CMD_ENABLE), move_to(2.0f)});
    step(8);
    const auto r = replies(since(mark));
    ASSERT_EQ(r.size(), 6u);
    int aborted = 0;
    for (const auto &x : r) {
        if (x.reason == SERVO_E_ABORTED) {
            EXPECT_EQ(x.cmd, CAN_CMD_MOVE_TO);
            ++aborted;
        } else {
            EXPECT_EQ(x.reason, SERVO_OK) << "cmd " << x.cmd;
        }
    }
    EXPECT_EQ(aborted, 1) << "the MOVE_TO 5 before the DISABLE";
    EXPECT_EQ(status().state, SERVO_STATE_POSITIONING) << "ENABLE and MOVE_TO 2 after it ran";
    EXPECT_FLOAT_EQ(servo_get_params()->delta_mm, 0.02f);
}

// A frame beyond the drive's waiting room is refused busy (never dropped), and an ESTOP read after
// them still acts at the next tick.
TEST_F(BgLink, FramesBeyondTheWaitingRoomAreRefusedBusyAndAnEstopStillActsAtTheNextTick)
{
    enable();
    const int32_t mark = hal_fake.tx_count;
    std::vector<hal_can_frame_t> fr = {move_to(1.0f), kDirty};
    const int n_ask = 30;
    for (int i = 0; i < n_ask; ++i) {
        can_cmd_t c = cmd(CAN_CMD_GET_PARAM);
        c.index = (uint16_t)(i % params_count());
        fr.push_back(frame(c));
    }
    fr.push_back(simple(CAN_CMD_ESTOP));
    queue(fr);
    const uint32_t t0 = status().tick;
    for (int i = 0; i < 4; ++i) {
        servo_poll(); // the background runs faster than the interrupt
    }
    hal_fake_isr(servo_isr);
    EXPECT_EQ(status().tick, t0 + 1u);
    EXPECT_EQ(status().state, SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_ESTOP);
    step(5);
    const auto out = since(mark);
    int busy = 0;
    for (const auto &x : replies(out)) {
        busy += (x.cmd == CAN_CMD_GET_PARAM && x.reason == SERVO_E_BUSY) ? 1 : 0;
    }
    const int waited = SERVO_BG_RXQ - 1; // the SET_PARAM and the GET_PARAMs the queue could hold
    EXPECT_EQ(busy, n_ask - waited);
    EXPECT_EQ(count(out, CAN_CMD_PARAM_VALUE), waited);
    EXPECT_EQ(replies(out).size(), (size_t)(3 + busy)) << "MOVE_TO, SET_PARAM, ESTOP and the refusals";
}

// ESTOP and DISABLE are events the transition table never refuses, in any state: answering them
// OK before the interrupt has run them is honest.
TEST_F(BgLink, DisableAndEstopAreTakenInEveryState)
{
    static servo_isr_t z;
    for (int s = SERVO_STATE_DISABLED; s <= SERVO_STATE_FAULT; ++s) {
        std::memset(&z, 0, sizeof z);
        z.state = (servo_state_t)s;
        EXPECT_EQ(servo_mode_event(&z, SERVO_EV_DISABLE, 0u, 0.0f), SERVO_OK) << "state " << s;
        EXPECT_FALSE(servo_mode_enabled(z.state)) << "state " << s;
        std::memset(&z, 0, sizeof z);
        z.state = (servo_state_t)s;
        EXPECT_EQ(servo_mode_event(&z, SERVO_EV_FAULT, SERVO_FAULT_ESTOP, 0.0f), SERVO_OK) << "state " << s;
        EXPECT_EQ(z.state, SERVO_STATE_FAULT) << "state " << s;
        EXPECT_NE(z.faults & SERVO_FAULT_ESTOP, 0u) << "state " << s;
    }
}

// ---------------------------------------------------------------- what feeds the watchdog

TEST_F(BgLink, KeepaliveFeedsTheWatchdogAsSoonAsItIsReadEvenBehindAWaitingFrame)
{
    enable();
    queue({move_to(1.0f), kDirty, simple(CAN_CMD_KEEPALIVE)});
    const uint32_t f0 = g_servo_link.feed_seq;
    servo_poll(); // MOVE_TO handed over, SET_PARAM waits for its answer
    EXPECT_EQ(g_servo_link.feed_seq - f0, 1u);
}

TEST_F(BgLink, EstopAndAbortedCommandsDoNotFeedTheWatchdog)
{
    enable();
    const uint32_t f0 = g_servo_link.feed_seq;
    queue({kDirty, set_mode(SERVO_STATE_POSITIONING), simple(CAN_CMD_ESTOP)});
    step(5);
    EXPECT_EQ(g_servo_link.feed_seq - f0, 1u) << "the accepted SET_PARAM only";
}

#ifndef BG_LINK_PREFIX
// The refusal of a command a later ESTOP or DISABLE superseded: a protocol value (append only).
TEST_F(BgLink, AbortedIsReasonTwentyTwoNamedAborted)
{
    EXPECT_EQ((int)SERVO_E_ABORTED, 22);
    EXPECT_STREQ(servo_err_name(SERVO_E_ABORTED), "aborted");
}
#endif

// ================================================================ defect 8: the status seqlock

TEST_F(BgLink, StatusReadWhileTheInterruptWritesReturnsTheLastConsistentCopy)
{
    enable();
    step(2);
    const servo_status_t good = status();
    g_servo_link.snap_seq = g_servo_link.snap_seq + 1u; // the interrupt is writing (odd)
    g_servo_link.snap.state = 77u;
    g_servo_link.snap.tick = good.tick + 1000u;
    g_servo_link.snap.pos_mm = std::numeric_limits<float>::quiet_NaN();
    servo_status_t s{};
#ifndef BG_LINK_PREFIX
    EXPECT_FALSE(servo_link_status_read(&s)) << "no consistent copy";
#else
    servo_link_status_read(&s);
#endif
    EXPECT_EQ(s.tick, good.tick);
    EXPECT_EQ(s.state, good.state);
    EXPECT_EQ(s.pos_mm, good.pos_mm);
    g_servo_link.snap_seq = g_servo_link.snap_seq + 1u; // the write ends
#ifndef BG_LINK_PREFIX
    EXPECT_TRUE(servo_link_status_read(&s));
#else
    servo_link_status_read(&s);
#endif
    EXPECT_EQ(s.tick, good.tick + 1000u) << "a consistent copy again";
}

void seq_moves()
{
    g_servo_link.snap_seq = g_servo_link.snap_seq + 2u; // a whole write between two reads
    g_servo_link.snap.tick += 1u;
    hal_fake.preempt_at = hal_fake.preempt_points + 1; // and again at the next point
}

TEST_F(BgLink, StatusReadWhoseSequenceMovesOnEveryTryReturnsTheLastConsistentCopy)
{
    step(2);
    const servo_status_t good = status();
    hal_fake.preempt_hook = seq_moves;
    hal_fake.preempt_at = 1;
    hal_fake.preempt_points = 0;
    servo_status_t s{};
    servo_link_status_read(&s);
    hal_fake.preempt_hook = nullptr;
    EXPECT_GE(hal_fake.preempt_points, 4) << "every try was overtaken";
    EXPECT_EQ(s.tick, good.tick) << "not the copy of a moving status";
}

// A configuration command is checked against the interrupt's state: while no consistent copy can
// be read it waits (a torn copy saying DISABLED must not let a disabled-only parameter in).
TEST_F(BgLink, ConfigurationIsNotDecidedOnATornStatus)
{
    enable();
    const int32_t mark = hal_fake.tx_count;
    g_servo_link.snap_seq = g_servo_link.snap_seq + 1u;
    g_servo_link.snap.state = SERVO_STATE_DISABLED; // half written
    queue({set_param_f(idx("b1"), 0.4f)});
    servo_poll();
    servo_poll();
    EXPECT_TRUE(replies(since(mark)).empty()) << "not decided yet";
    g_servo_link.snap.state = SERVO_STATE_HOLD;
    g_servo_link.snap_seq = g_servo_link.snap_seq + 1u; // the write completes
    step(2);
    EXPECT_EQ(reply_to(since(mark), CAN_CMD_SET_PARAM).reason, SERVO_E_STATE) << "enabled: refused";
    EXPECT_FLOAT_EQ(servo_get_params()->b1, 0.5099f);
}

// ================================================================ issue 19: the status without a write per tick
// The interrupt writes no status; a read computes it from the interrupt's state after its last
// tick (servo_isr_status_copy), so it is never older than that tick, whatever the tick rate.

#ifndef BG_LINK_PREFIX
TEST_F(BgLink, StatusIsTheLastTicksAfterEveryTick)
{
    enable();
    const uint32_t t0 = status().tick;
    for (uint32_t i = 1; i <= 25; ++i) {
        hal_fake_isr(servo_isr); // no background pass in between: nothing but the read computes it
        const servo_status_t s = status();
        EXPECT_EQ(s.tick, t0 + i);
        EXPECT_EQ(s.tick, servo_isr_tick());
        EXPECT_EQ(s.state, (uint16_t)SERVO_STATE_HOLD);
        EXPECT_EQ(s.ref_rest, 1u) << "HOLD at rest: exact at every read";
    }
}

TEST_F(BgLink, StateChangeAndFaultAreSeenByTheFirstReadAfterTheirTick)
{
    enable();
    ASSERT_EQ(status().state, (uint16_t)SERVO_STATE_HOLD);
    servo_link_estop(); // taken by the next tick
    hal_fake_isr(servo_isr);
    const servo_status_t s = status();
    EXPECT_NE(s.faults & SERVO_FAULT_ESTOP, 0u);
    EXPECT_NE(s.state, (uint16_t)SERVO_STATE_HOLD);
}

TEST_F(BgLink, StatusReadOverlappedByATickIsTheNewerTicksWhole)
{
    enable();
    step(3);
    const servo_status_t before = status();
    hal_fake_isr(servo_isr); // a tick the read has to compute
    hal_fake.preempt_hook = isr_here; // and one more in the middle of the computation
    hal_fake.preempt_at = 1;
    hal_fake.preempt_points = 0;
    servo_status_t s{};
    EXPECT_TRUE(servo_link_status_read(&s));
    hal_fake.preempt_hook = nullptr;
    EXPECT_EQ(s.tick, before.tick + 2u) << "the copy the tick overlapped was retried";
    EXPECT_EQ(s.tick, servo_isr_tick());
    EXPECT_EQ(s.state, before.state);
}
#endif

// ================================================================ defect 9: the active gains

bool is_set(const smrc_gains_t &g, float rho, float eps, float delta)
{
    return std::fabs(g.law.rho - rho) < 1e-6f && std::fabs(g.law.eps - eps) < 1e-7f &&
           std::fabs(g.law.delta - delta) < 1e-7f;
}

// A swap may arrive at any point of the background's read: the read gives the old set or the new
// one, whole; the read is a protocol the interrupt can arrive in (the fake has points inside it).
TEST_F(BgLink, ActiveGainsReadThatASwapOvertakesIsOneWholeSet)
{
    can_cmd_t c = cmd(CAN_CMD_SET_GAINS);
    c.rho = 0.5f;
    c.eps_mm = 0.02f;
    c.delta_mm = 0.03f;
    int max_points = 0;
    for (int at = 1; at < 40; ++at) {
        hal_fake_reset();
        servo_init();
        step(1);
        queue({frame(c)});
        servo_poll(); // taken: dirty
        servo_poll(); // handed over: the next interrupt swaps it in
        ASSERT_TRUE(servo_link_config_pending());
        hal_fake.preempt_hook = isr_here;
        hal_fake.preempt_at = at;
        hal_fake.preempt_points = 0;
        smrc_gains_t g{};
        servo_get_active_gains(&g);
        const int points = hal_fake.preempt_points;
        hal_fake.preempt_hook = nullptr;
        max_points = std::max(max_points, points);
        const bool old_set = is_set(g, 0.8f, 0.005f, 0.01f);
        const bool new_set = is_set(g, 0.5f, 0.02f, 0.03f);
        EXPECT_TRUE(old_set || new_set) << "torn at point " << at;
        if (at <= points) {
            EXPECT_TRUE(new_set) << "the swap came during the read (point " << at << ")";
        }
        if (at > points) {
            break;
        }
    }
    EXPECT_GT(max_points, 0) << "the read passes points where the interrupt can arrive";
}

#ifndef BG_LINK_PREFIX
// While the interrupt writes the published gains, the read reports failure and writes nothing.
TEST_F(BgLink, ActiveGainsReadDuringAPublicationWritesNothing)
{
    smrc_gains_t before{};
    ASSERT_TRUE(servo_get_active_gains(&before));
    g_servo_link.gains_seq = g_servo_link.gains_seq + 1u; // odd: being written
    g_servo_link.gains.law.rho = 0.123f;
    smrc_gains_t g = before;
    g.law.eps = 7.0f; // a marker the read must leave alone
    EXPECT_FALSE(servo_get_active_gains(&g));
    EXPECT_EQ(g.law.eps, 7.0f);
    EXPECT_EQ(g.law.rho, before.law.rho);
    g_servo_link.gains_seq = g_servo_link.gains_seq + 1u;
    EXPECT_TRUE(servo_get_active_gains(&g));
    EXPECT_EQ(g.law.rho, 0.123f);
}

// The gains are published at a swap only: a tick without one writes nothing (costs nothing).
TEST_F(BgLink, GainsArePublishedAtASwapOnly)
{
    step(3);
    const uint32_t s0 = g_servo_link.gains_seq;
    step(100);
    EXPECT_EQ(g_servo_link.gains_seq, s0) << "no swap, no write";
    can_cmd_t c = cmd(CAN_CMD_SET_GAINS);
    c.rho = 0.5f;
    c.eps_mm = 0.02f;
    c.delta_mm = 0.03f;
    ASSERT_EQ(reply_reason(frame(c)), SERVO_OK);
    step(3);
    EXPECT_EQ(g_servo_link.gains_seq, s0 + 2u) << "one swap, one write";
    smrc_gains_t g{};
    ASSERT_TRUE(servo_get_active_gains(&g));
    EXPECT_TRUE(is_set(g, 0.5f, 0.02f, 0.03f));
}

// Issue 19: the meter's bookkeeping is the background's. The interrupt appends a sample per
// control tick to a ring of SERVO_LINK_METER_DEPTH; the background folds them before it computes
// a status. A background that folds late but within the ring gets the same results, bit for bit,
// as one that folds every tick.
TEST_F(BgLink, MeterFoldedLateWithinTheRingGivesTheSameResults)
{
    const int every = (int)SERVO_LINK_METER_DEPTH - 6; // ticks between two folds, within the ring
    std::vector<servo_status_t> at[2];
    for (int late = 0; late < 2; ++late) {
        hal_fake_reset();
        servo_init();
        step(1);
        free_fake_axis();
        hal_fake.enc_counts = 40;
        step(1);
        enable();
        const uint32_t lost0 = servo_link_meter_lost();
        for (int k = 1; k <= 6 * every; ++k) {
            hal_fake.enc_counts = 40 + ((k * 7) % 13) - 6; // an axis that moves a little
            hal_fake_isr(servo_isr);
            if (late == 0 || k % every == 0) {
                servo_poll();
            }
            if (k % every == 0) {
                at[late].push_back(status());
            }
        }
        EXPECT_EQ(servo_link_meter_lost(), lost0) << "late " << late;
    }
    ASSERT_EQ(at[0].size(), at[1].size());
    ASSERT_GE(at[0].back().meter_seq, 3u) << "windows of 100 ticks closed";
    for (size_t i = 0; i < at[0].size(); ++i) {
        EXPECT_EQ(at[0][i].tick, at[1][i].tick);
        EXPECT_EQ(at[0][i].meter_seq, at[1][i].meter_seq) << i;
        EXPECT_EQ(std::memcmp(&at[0][i].meter_delta_mm, &at[1][i].meter_delta_mm, sizeof(float)), 0) << i;
        EXPECT_EQ(std::memcmp(&at[0][i].meter_mid_mm, &at[1][i].meter_mid_mm, sizeof(float)), 0) << i;
        EXPECT_EQ(at[0][i].meter_lag, at[1][i].meter_lag) << i;
        EXPECT_EQ(at[0][i].flags & SERVO_FLAG_METER, at[1][i].flags & SERVO_FLAG_METER) << i;
    }
}

// A background that leaves more than the ring unfolded loses those samples: it says so
// (servo_link_meter_lost), restarts the window, keeps the last result, and measures again.
TEST_F(BgLink, MeterSamplesOverwrittenBeforeTheFoldAreCountedLostAndTheMeterStartsOver)
{
    free_fake_axis();
    enable();
    step(250);
    const servo_status_t before = status();
    ASSERT_GE(before.meter_seq, 2u);
    const uint32_t lost0 = servo_link_meter_lost();
    for (int k = 0; k < (int)SERVO_LINK_METER_DEPTH + 1; ++k) {
        hal_fake_isr(servo_isr); // no background pass: one sample more than the ring holds
    }
    servo_poll();
    EXPECT_EQ(servo_link_meter_lost(), lost0 + 1u);
    const servo_status_t after = status();
    EXPECT_EQ(after.meter_seq, before.meter_seq) << "no result from a window with lost samples";
    EXPECT_EQ(std::memcmp(&after.meter_delta_mm, &before.meter_delta_mm, sizeof(float)), 0) << "the last result kept";
    step(250);
    EXPECT_GE(status().meter_seq, before.meter_seq + 2u) << "measuring again";
    EXPECT_EQ(servo_link_meter_lost(), lost0 + 1u);
}

// The interrupt can overwrite the ring under the fold (a background preempted for a whole ring of
// ticks at any point of its pass): the fold never uses a sample that may have been overwritten.
// Twenty samples wait, a window closes at the 15th; the preempting ticks move the axis, so their
// samples differ. Wherever they land, a result the pass publishes is the one the twenty samples
// give (as a pass without preemption publishes it), never one from overwritten slots; a loss is
// counted once; and the meter measures on.
TEST_F(BgLink, MeterFoldPreemptedForAWholeRingAtAnyPointNeverUsesAnOverwrittenSample)
{
    const auto setup = [this](uint32_t *seq0) {
        hal_fake_reset();
        servo_init();
        step(1);
        free_fake_axis();
        enable();
        const uint32_t s0 = status().meter_seq;
        for (int k = 0; k < 300 && status().meter_seq == s0; ++k) {
            hal_fake.enc_counts = (k % 5) - 2;
            step(1); // to the tick a window closes in
        }
        for (int k = 0; k < 100 - 15; ++k) {
            hal_fake.enc_counts = (k % 7) - 3;
            step(1);
        }
        *seq0 = status().meter_seq; // (a status read folds)
        for (int k = 0; k < 20; ++k) {
            hal_fake.enc_counts = (k % 3) - 1;
            hal_fake_isr(servo_isr); // 20 samples for the next fold; the window closes at the 15th
        }
    };
    uint32_t seq0 = 0;
    setup(&seq0);
    servo_poll();
    const servo_status_t ref = status();
    ASSERT_EQ(ref.meter_seq, seq0 + 1u) << "the reference pass publishes the closing window";
    int lost_at = 0;
    int points = 0;
    for (int at = 1; at < 400; ++at) {
        setup(&seq0);
        const uint32_t lost0 = servo_link_meter_lost();
        points = poll_with_hook_at(
            [] {
                for (uint32_t k = 0; k < SERVO_LINK_METER_DEPTH + 4u; ++k) {
                    hal_fake.enc_counts = ((k % 2) != 0u) ? 8 : -8; // other (larger) samples than the twenty
                    servo_isr_at_point();
                }
            },
            at);
        hal_fake.enc_counts = 0;
        const servo_status_t st = status();
        const uint32_t lost = servo_link_meter_lost() - lost0;
        EXPECT_LE(lost, 1u) << "at " << at;
        lost_at += (lost != 0u) ? 1 : 0;
        if (st.meter_seq != seq0) {
            EXPECT_EQ(st.meter_seq, seq0 + 1u) << "at " << at;
            EXPECT_EQ(std::memcmp(&st.meter_delta_mm, &ref.meter_delta_mm, sizeof(float)), 0) << "at " << at;
            EXPECT_EQ(std::memcmp(&st.meter_mid_mm, &ref.meter_mid_mm, sizeof(float)), 0) << "at " << at;
        }
        step(250);
        EXPECT_GT(status().meter_seq, seq0) << "measuring on, at " << at << ", state " << status().state
                                            << ", faults " << status().faults;
        if (at > points) {
            break;
        }
    }
    EXPECT_GT(points, 40) << "the pass's preemption points, the fold's included, were exercised";
    EXPECT_GT(lost_at, 0) << "some point lands inside the fold or before it";
}
#endif

} // namespace
