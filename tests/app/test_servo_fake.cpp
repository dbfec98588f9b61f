// SPDX-License-Identifier: MIT
// The drive application against the recording fake HAL: every mode transition and every
// refused one, bad frames, each fault path, the atomic parameter swap, the NVM block at boot.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "app_test_util.h"
#include "fake_drive_test.h"

extern "C" {
#include "fake/hal_fake.h"
#include "servo/app/servo_derive.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "hal/hal_encoder.h"
#include "servo/app/nvm_block.h"
}

using namespace apptest;

namespace {

class ServoFake : public FakeDriveTest {
protected:
    /** Power-up with the axis at counts (a jump after boot would be an encoder fault). */
    void boot_at(int32_t counts)
    {
        hal_fake_reset();
        hal_fake.enc_counts = counts;
        servo_init();
        step(1);
    }

    void boot_again()
    {
        hal_fake.tx_count = 0;
        servo_init();
        step(1);
    }

    void configure_tracking(float amp = 1.0f, float f_hz = 0.25f)
    {
        ASSERT_EQ(reply_reason(set_tracking(amp, f_hz)), SERVO_OK);
    }

    uint16_t state() { return status().state; }
};

/** What a refused command must leave unchanged. */
struct Snapshot {
    uint16_t state, faults;
    servo_params_t params;
    smrc_gains_t gains;
    float ref_mm;
    bool enabled;
};

Snapshot snap()
{
    Snapshot s{};
    const servo_status_t st = status();
    s.state = st.state;
    s.faults = st.faults;
    s.params = *servo_get_params();
    servo_get_active_gains(&s.gains);
    s.ref_mm = st.ref_mm;
    s.enabled = hal_fake.enabled;
    return s;
}

void expect_same(const Snapshot &a, const Snapshot &b)
{
    EXPECT_EQ(a.state, b.state);
    EXPECT_EQ(a.faults, b.faults);
    EXPECT_EQ(0, std::memcmp(&a.params, &b.params, sizeof a.params));
    EXPECT_EQ(0, std::memcmp(&a.gains, &b.gains, sizeof a.gains));
    EXPECT_EQ(a.ref_mm, b.ref_mm);
    EXPECT_EQ(a.enabled, b.enabled);
}

TEST_F(ServoFake, BootsDisabledWithDefaultsWhenNvmIsBlank)
{
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
    EXPECT_EQ(status().faults, 0u);
    EXPECT_FALSE(hal_fake.enabled);
    EXPECT_EQ(hal_fake.rate_hz, 100);
    EXPECT_EQ(hal_fake.filter_match, 1u << 5);
    EXPECT_EQ(hal_fake.filter_mask, 0x7E0u);
    ASSERT_GE(hal_fake.tx_count, 1);
    can_heartbeat_t hb{};
    can_codec_decode_heartbeat(&hal_fake.tx[0], &hb);
    EXPECT_EQ(hal_fake.tx[0].id, 0x020u);
    EXPECT_NE(hb.flags & SERVO_FLAG_DEFAULTS, 0u);
}

TEST_F(ServoFake, EnableHoldsTheMeasuredPosition)
{
    hal_fake.enc_counts = 2000; // 10 mm at 5 um
    step(2);
    enable();
    EXPECT_EQ(state(), SERVO_STATE_HOLD);
    EXPECT_TRUE(hal_fake.enabled);
    EXPECT_FLOAT_EQ(status().ref_mm, 10.0f);
    EXPECT_NEAR(hal_fake.cmd_v, 0.0f, 1e-6f);
}

TEST_F(ServoFake, EveryAllowedTransition)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    configure_tracking();
    enable();                                                          // DISABLED -> HOLD
    EXPECT_EQ(reply_reason(move_to(1.0f)), SERVO_OK);                   // HOLD -> POSITIONING
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_HOLD)), SERVO_OK);      // POSITIONING -> HOLD
    EXPECT_EQ(state(), SERVO_STATE_HOLD);
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);  // HOLD -> TRACKING
    EXPECT_EQ(state(), SERVO_STATE_TRACKING);
    EXPECT_EQ(reply_reason(move_to(0.5f)), SERVO_OK);                   // TRACKING -> POSITIONING
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);  // POSITIONING -> TRACKING
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_HOLD)), SERVO_OK);      // TRACKING -> HOLD
    EXPECT_EQ(state(), SERVO_STATE_HOLD);
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_POSITIONING)), SERVO_OK); // HOLD -> POSITIONING
    EXPECT_EQ(state(), SERVO_STATE_POSITIONING);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_DISABLE)), SERVO_OK);         // POSITIONING -> DISABLED
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
    EXPECT_FALSE(hal_fake.enabled);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_ESTOP)), SERVO_OK);           // DISABLED -> FAULT
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_ESTOP);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);    // FAULT -> DISABLED
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
    EXPECT_EQ(status().faults, 0u);
    enable();
    EXPECT_EQ(reply_reason(simple(CAN_CMD_ESTOP)), SERVO_OK);           // HOLD -> FAULT at once
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_FALSE(hal_fake.enabled);
}

TEST_F(ServoFake, EachRefusedTransitionAnswersItsReasonAndChangesNothing)
{
    struct Case {
        const char *what;
        hal_can_frame_t f;
        int reason;
    };
    // DISABLED
    std::vector<Case> disabled = {
        {"mode in DISABLED", set_mode(SERVO_STATE_HOLD), SERVO_E_STATE},
        {"move in DISABLED", move_to(1.0f), SERVO_E_STATE},
        {"tracking not configured", set_mode(SERVO_STATE_TRACKING), SERVO_E_STATE},
        {"fractional N below 2 ticks", set_tracking(0.1f, 100.0f / 1.5f), SERVO_E_N_RANGE},
        {"N above capacity", set_tracking(1.0f, 0.001f), SERVO_E_N_RANGE},
        {"N = 1 (f = 1/Ts)", set_tracking(0.1f, 100.0f), SERVO_E_N_RANGE},
        {"tracking faster than the axis", set_tracking(100.0f, 0.25f), SERVO_E_RANGE},
        {"negative amplitude", set_tracking(-1.0f, 0.25f), SERVO_E_RANGE},
        {"offset beyond soft limit", set_offset(500.0f), SERVO_E_RANGE},
        {"restore from blank NVM", [] { can_cmd_t c = cmd(CAN_CMD_RESTORE); c.source = 0; return frame(c); }(), SERVO_E_NVM},
    };
    for (const auto &c : disabled) {
        const Snapshot before = snap();
        EXPECT_EQ(reply_reason(c.f), c.reason) << c.what;
        expect_same(before, snap());
    }
    // Enabled (HOLD)
    enable();
    configure_tracking();
    std::vector<Case> enabled = {
        {"move beyond soft limit", move_to(250.0f), SERVO_E_RANGE},
        {"save while enabled", simple(CAN_CMD_SAVE), SERVO_E_STATE},
        {"restore while enabled", [] { can_cmd_t c = cmd(CAN_CMD_RESTORE); c.source = 1; return frame(c); }(), SERVO_E_STATE},
        {"node id while enabled", set_param_i((uint16_t)param_index("node_id"), 2), SERVO_E_STATE},
        {"model while enabled", set_param_f((uint16_t)param_index("b1"), 0.4f), SERVO_E_STATE},
    };
    for (const auto &c : enabled) {
        const Snapshot before = snap();
        EXPECT_EQ(reply_reason(c.f), c.reason) << c.what;
        expect_same(before, snap());
    }
    // TRACKING
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    EXPECT_EQ(reply_reason(set_tracking(1.0f, 0.5f)), SERVO_E_STATE) << "retune while tracking";
    EXPECT_EQ(reply_reason(set_offset(1.0f)), SERVO_E_STATE) << "offset while tracking";
    EXPECT_EQ(state(), SERVO_STATE_TRACKING);
    // FAULT
    ASSERT_EQ(reply_reason(simple(CAN_CMD_ESTOP)), SERVO_OK);
    const Snapshot before = snap();
    EXPECT_EQ(reply_reason(simple(CAN_CMD_ENABLE)), SERVO_E_STATE) << "enable in FAULT";
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_HOLD)), SERVO_E_STATE) << "mode in FAULT";
    expect_same(before, snap());
}

TEST_F(ServoFake, EnableOutsideTheSoftLimitsIsRefused)
{
    hal_fake.enc_counts = 250 * 200; // 250 mm > pos_max 200, there since power-up
    boot_again();
    const Snapshot before = snap();
    EXPECT_EQ(reply_reason(simple(CAN_CMD_ENABLE)), SERVO_E_RANGE);
    expect_same(before, snap());
}

TEST_F(ServoFake, BadFramesAreAnsweredWithTheirReasonAndChangeNothing)
{
    enable();
    struct Case {
        const char *what;
        hal_can_frame_t f;
        int reason;
    };
    hal_can_frame_t short_move = move_to(1.0f);
    short_move.dlc = 4;
    hal_can_frame_t unknown{};
    unknown.id = (kNode << 5) | 0x1F;
    unknown.dlc = 8;
    hal_can_frame_t bad_type = set_param_f((uint16_t)param_index("rho"), 0.5f);
    bad_type.data[2] = 1; // claims int for a float parameter
    hal_can_frame_t bad_enum = set_param_f(0, 0.0f);
    bad_enum.data[2] = 7;
    can_cmd_t mode9 = cmd(CAN_CMD_SET_MODE);
    mode9.mode = 9;
    can_cmd_t gains0 = cmd(CAN_CMD_SET_GAINS); // rho = 0: outside (0, 1)
    gains0.eps_mm = 0.01f;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<Case> cases = {
        {"wrong length", short_move, SERVO_E_LENGTH},
        {"unknown command", unknown, SERVO_E_UNKNOWN},
        {"NaN target", move_to(nan), SERVO_E_NOT_FINITE},
        {"Inf amplitude", set_tracking(inf, 0.25f), SERVO_E_NOT_FINITE},
        {"NaN parameter", set_param_f((uint16_t)param_index("eps_mm"), nan), SERVO_E_NOT_FINITE},
        {"parameter out of range", set_param_f((uint16_t)param_index("rho"), 1.5f), SERVO_E_RANGE},
        {"soft limits crossed", set_param_f((uint16_t)param_index("pos_min_mm"), 300.0f), SERVO_E_RANGE},
        {"unknown parameter", set_param_f(999, 1.0f), SERVO_E_UNKNOWN},
        {"type mismatch", bad_type, SERVO_E_TYPE},
        {"unknown type", bad_enum, SERVO_E_TYPE},
        {"mode out of range", frame(mode9), SERVO_E_RANGE},
        {"gains out of range", frame(gains0), SERVO_E_RANGE},
    };
    for (const auto &c : cases) {
        const Snapshot before = snap();
        EXPECT_EQ(reply_reason(c.f), c.reason) << c.what;
        expect_same(before, snap());
    }
}

TEST_F(ServoFake, FramesForOtherNodesAndDriveMessagesAreNotAnswered)
{
    hal_can_frame_t other = simple(CAN_CMD_ENABLE);
    other.id = (2u << 5) | CAN_CMD_ENABLE;
    EXPECT_FALSE(hal_fake_rx(&other)); // the acceptance filter drops it
    hal_can_frame_t echo{};
    echo.id = (kNode << 5) | CAN_CMD_HEARTBEAT; // a heartbeat with our ID (duplicate node)
    echo.dlc = 8;
    EXPECT_TRUE(replies(send(echo)).empty());
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
}

TEST_F(ServoFake, GetParamAnswersWithTheValueAndTheTable)
{
    can_cmd_t c = cmd(CAN_CMD_GET_PARAM);
    c.index = (uint16_t)param_index("rho");
    const auto out = send(frame(c));
    ASSERT_EQ(out.size() >= 1, true);
    bool found = false;
    for (const auto &f : out) {
        if ((f.id & 0x1F) == CAN_CMD_PARAM_VALUE) {
            EXPECT_EQ(f.data[0] | (f.data[1] << 8), c.index);
            EXPECT_EQ(f.data[2], PARAMS_FLOAT);
            uint32_t bits = (uint32_t)f.data[4] | ((uint32_t)f.data[5] << 8) | ((uint32_t)f.data[6] << 16) |
                            ((uint32_t)f.data[7] << 24);
            float v;
            std::memcpy(&v, &bits, 4);
            EXPECT_FLOAT_EQ(v, 0.8f);
            found = true;
        }
    }
    EXPECT_TRUE(found);
}

// ---------------------------------------------------------------- faults

TEST_F(ServoFake, EncoderStatusFaultLatchesUntilCleared)
{
    enable();
    hal_fake.enc_status = HAL_ENCODER_ERROR;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_ENCODER);
    EXPECT_FALSE(hal_fake.enabled);
    EXPECT_EQ(hal_fake.cmd_v, 0.0f);
    hal_fake.enc_status = HAL_ENCODER_OK; // cause gone: still latched
    step(5);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
}

TEST_F(ServoFake, EncoderJumpFasterThanTheAxisIsAFault)
{
    enable();
    // enc_v_max 2000 mm/s at 100 Hz: 20 mm = 4000 counts per tick; 4100 is faster.
    hal_fake.enc_counts += 4000;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_HOLD) << "a step the axis can make is no fault";
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    hal_fake.enc_counts += 4100;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults & SERVO_FAULT_ENCODER, SERVO_FAULT_ENCODER);
}

TEST_F(ServoFake, AmplifierFaultInputDisables)
{
    enable();
    hal_fake.amp_fault = true;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_AMPLIFIER);
    EXPECT_FALSE(hal_fake.enabled);
}

TEST_F(ServoFake, InterruptOverrunIsAFault)
{
    enable();
    hal_fake.overrun = true;
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_OVERRUN);
}

TEST_F(ServoFake, NanInTheLawNeverReachesTheCommand)
{
    enable();
    servo_inject_nan_once();
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_NOT_FINITE);
    EXPECT_EQ(hal_fake.cmd_nonfinite, 0);
    EXPECT_EQ(hal_fake.cmd_v, 0.0f);
    EXPECT_FALSE(hal_fake.enabled);
}

TEST_F(ServoFake, SoftLimitWhileEnabledIsAFault)
{
    set_float("pos_max_mm", 10.0f);
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    hal_fake.enc_counts = 1900; // 9.5 mm
    step(1);
    enable();
    hal_fake.enc_counts = 2100; // 10.5 mm
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_SOFT_LIMIT);
}

TEST_F(ServoFake, FollowingErrorAboveTheWindowForItsTimeIsAFault)
{
    enable();
    hal_fake.enc_counts = 1200; // 6 mm off the held 0 mm, window 5 mm, time 0.1 s = 10 ticks
    step(10);
    EXPECT_EQ(state(), SERVO_STATE_HOLD) << "not yet: 10 ticks outside";
    step(1);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_FOLLOWING);
}

TEST_F(ServoFake, HostSilenceStopsThenDisablesAndStatusRequestsDoNotKeepItAlive)
{
    enable();
    // 0.5 s timeout = 50 ticks. Status requests every 10 ticks must not feed the watchdog.
    for (int i = 0; i < 4; ++i) {
        send(simple(CAN_CMD_GET_STATUS), 10);
    }
    EXPECT_EQ(state(), SERVO_STATE_HOLD) << "43 ticks after the last command";
    // The timeout trips 10 ticks on (silence 51 > 50); the quick stop runs from the tick after
    // (the watchdog decides after the tick's control, issue 19) and, at rest, ends on its 11th
    // settle tick: 10 + 11 ticks.
    step(21);

    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_HOST_LOST);
    EXPECT_FALSE(hal_fake.enabled);
}

TEST_F(ServoFake, KeepaliveFramesKeepTheAxisEnabled)
{
    enable();
    for (int i = 0; i < 20; ++i) {
        const auto out = send(simple(CAN_CMD_KEEPALIVE), 10);
        EXPECT_TRUE(replies(out).empty()) << "keepalive is not answered";
    }
    EXPECT_EQ(state(), SERVO_STATE_HOLD);
}

TEST_F(ServoFake, HeartbeatCarriesTheFaultBits)
{
    enable();
    hal_fake.amp_fault = true;
    const auto out = send(simple(CAN_CMD_GET_STATUS), 1);
    bool seen = false;
    for (const auto &f : out) {
        if ((f.id & 0x1F) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb{};
            can_codec_decode_heartbeat(&f, &hb);
            if (hb.state == SERVO_STATE_FAULT) {
                EXPECT_EQ(hb.faults, SERVO_FAULT_AMPLIFIER);
                seen = true;
            }
        }
    }
    EXPECT_TRUE(seen);
}

// ---------------------------------------------------------------- parameters and NVM

// The interrupt may arrive at any point of the background's handling of SET_GAINS: at every
// such point, the gains it runs with are entirely the old set or entirely the new one.
TEST_F(ServoFake, GainSwapIsAtomicWithRespectToTheInterrupt)
{
    static int torn;
    static int old_seen, new_seen;
    torn = old_seen = new_seen = 0;
    auto check = [] {
        servo_isr();
        smrc_gains_t g;
        servo_get_active_gains(&g);
        const bool is_old = g.law.rho == 0.8f && g.law.eps == 0.005f && g.law.delta == 0.01f;
        const bool is_new = std::fabs(g.law.rho - 0.5f) < 1e-6f && std::fabs(g.law.eps - 0.02f) < 1e-7f &&
                            std::fabs(g.law.delta - 0.03f) < 1e-7f;
        torn += (!is_old && !is_new) ? 1 : 0;
        old_seen += is_old ? 1 : 0;
        new_seen += is_new ? 1 : 0;
    };
    can_cmd_t c = cmd(CAN_CMD_SET_GAINS);
    c.rho = 0.5f;
    c.eps_mm = 0.02f;
    c.delta_mm = 0.03f;
    // The interrupt at the n-th preemption point of two background passes, n = 1, 2, ...
    static void (*s_check)(void) = nullptr;
    s_check = +check;
    int max_points = 0;
    for (int at = 1; at < 60; ++at) {
        hal_fake_reset();
        servo_init();
        step(1);
        const hal_can_frame_t f = frame(c);
        ASSERT_TRUE(hal_fake_rx(&f));
        hal_fake.preempt_hook = [] {
            hal_fake.in_isr += 1;
            s_check();
            hal_fake.in_isr -= 1;
        };
        hal_fake.preempt_at = at;
        hal_fake.preempt_points = 0;
        servo_poll();
        servo_poll();
        max_points = hal_fake.preempt_points;
        hal_fake.preempt_hook = nullptr;
        step(2);
        smrc_gains_t g;
        servo_get_active_gains(&g);
        EXPECT_NEAR(g.law.rho, 0.5f, 1e-6f) << "the new set is in use afterwards (at " << at << ")";
        if (at > max_points) {
            break;
        }
    }
    EXPECT_GT(max_points, 3);
    EXPECT_EQ(torn, 0);
    EXPECT_GT(old_seen, 0);
    EXPECT_GT(new_seen, 0);
}

TEST_F(ServoFake, SavedParametersSurviveAReboot)
{
    set_float("eps_mm", 0.02f);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_SAVE)), SERVO_OK);
    boot_again();
    EXPECT_FLOAT_EQ(servo_get_params()->eps_mm, 0.02f);
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
    can_heartbeat_t hb{};
    can_codec_decode_heartbeat(&hal_fake.tx[0], &hb);
    EXPECT_EQ(hb.flags & SERVO_FLAG_DEFAULTS, 0u);
}

TEST_F(ServoFake, CorruptParameterBlockAtBootLoadsDefaultsAndLatchesAFault)
{
    set_float("eps_mm", 0.02f);
    ASSERT_EQ(reply_reason(simple(CAN_CMD_SAVE)), SERVO_OK);
    hal_fake.nvm[10] ^= 0x0100u; // one bit of one value
    boot_again();
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_PARAM_CRC);
    EXPECT_FLOAT_EQ(servo_get_params()->eps_mm, 0.005f) << "defaults loaded";
    can_heartbeat_t hb{};
    can_codec_decode_heartbeat(&hal_fake.tx[0], &hb);
    EXPECT_EQ(hb.faults, SERVO_FAULT_PARAM_CRC);
    EXPECT_NE(hb.flags & SERVO_FLAG_DEFAULTS, 0u);
    // Restoring the corrupt block is refused with the reason and changes nothing.
    can_cmd_t r = cmd(CAN_CMD_RESTORE);
    r.source = 0;
    const Snapshot before = snap();
    EXPECT_EQ(reply_reason(frame(r)), SERVO_E_CRC);
    expect_same(before, snap());
    EXPECT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
}

TEST_F(ServoFake, BlockOfAnotherLayoutVersionIsRefused)
{
    ASSERT_EQ(reply_reason(simple(CAN_CMD_SAVE)), SERVO_OK);
    hal_fake.nvm[1] = NVM_BLOCK_VERSION + 1;
    servo_params_t p;
    servo_err_t why = SERVO_OK;
    EXPECT_EQ(nvm_block_load(&p, &why), NVM_BLOCK_BAD);
    EXPECT_EQ(why, SERVO_E_VERSION);
    boot_again();
    EXPECT_EQ(status().faults, SERVO_FAULT_PARAM_CRC);
}

TEST_F(ServoFake, ControlRateIsAParameterAppliedWhileDisabled)
{
    ASSERT_EQ(reply_reason(set_param_i((uint16_t)param_index("ctrl_rate_hz"), 1000)), SERVO_OK);
    EXPECT_EQ(hal_fake.rate_hz, 1000);
    // N = 1/(f Ts): 0.25 Hz at 1 kHz is 4000 samples.
    EXPECT_EQ(reply_reason(set_tracking(1.0f, 0.25f)), SERVO_OK);
    step(2);
    EXPECT_EQ(status().trk_n, 4000);
}

TEST_F(ServoFake, NodeIdChangeMovesTheFilterAfterTheReply)
{
    const auto out = send(set_param_i((uint16_t)param_index("node_id"), 3));
    const auto r = replies(out);
    ASSERT_EQ(r.size(), 1u);
    EXPECT_EQ(r[0].reason, SERVO_OK);
    bool reply_from_old = false;
    for (const auto &f : out) {
        reply_from_old |= (f.id == ((1u << 5) | CAN_CMD_REPLY));
    }
    EXPECT_TRUE(reply_from_old);
    EXPECT_EQ(hal_fake.filter_match, 3u << 5);
}

// ================================================================ drive correctness (issue 7)
// Each test below reproduces one defect a review found; the number is the review's.

namespace {

/** Ticks with a per-tick status trace (and optional KEEPALIVE so the watchdog stays fed). */
struct Trace {
    std::vector<servo_status_t> st;
    void tick(bool keepalive = false)
    {
        if (keepalive) {
            const hal_can_frame_t k = simple(CAN_CMD_KEEPALIVE);
            hal_fake_rx(&k);
        }
        hal_fake_isr(servo_isr);
        st.push_back(status());
        servo_poll();
    }
};

/** Largest |v| and |a| of the reference over a trace (finite differences at ts). */
void ref_peaks(const std::vector<servo_status_t> &t, double ts, double *v_max, double *a_max, double *r_lo,
               double *r_hi)
{
    *v_max = *a_max = 0.0;
    *r_lo = 1e30;
    *r_hi = -1e30;
    for (size_t k = 0; k < t.size(); ++k) {
        *r_lo = std::min(*r_lo, (double)t[k].ref_mm);
        *r_hi = std::max(*r_hi, (double)t[k].ref_mm);
        if (k >= 1) {
            *v_max = std::max(*v_max, std::fabs((double)t[k].ref_mm - t[k - 1].ref_mm) / ts);
        }
        if (k >= 2) {
            const double a = ((double)t[k].ref_mm - 2.0 * t[k - 1].ref_mm + t[k - 2].ref_mm) / (ts * ts);
            *a_max = std::max(*a_max, std::fabs(a));
        }
    }
}

} // namespace

// 1. Entering TRACKING respects move_v_max_mm_s, move_a_max_mm_s2 and the soft limits, from
// rest and while moving, over a grid of starts, amplitudes and frequencies (100 Hz, defaults
// 100 mm/s, 200 mm/s^2). The S-curve brakes at up to 1.001 a_max (move_profile.h) and the second
// difference of float positions rounds: 0.5 %; velocities are within float rounding (1.001).
TEST_F(ServoFake, EnteringTrackingNeverExceedsTheMoveLimitsNorTheSoftLimits)
{
    struct Path {
        float amp, f;
    };
    const Path paths[] = {{5.0f, 1.0f}, {1.0f, 2.0f}, {20.0f, 0.25f}, {0.1f, 5.0f}};
    const float starts_mm[] = {-190.0f, 0.0f, 3.0f, 150.0f, 190.0f};
    const float moving_to[] = {0.0f, -150.0f, 150.0f}; // 0: from rest; else entered at cruise
    double worst_v = 0.0, worst_a = 0.0;
    for (const Path &p : paths) {
        for (const float x0 : starts_mm) {
            for (const float mv : moving_to) {
                boot_at((int32_t)std::lround(x0 / 0.005f));
                set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
                set_float("host_timeout_s", 0.0f);
                ASSERT_EQ(reply_reason(set_tracking(p.amp, p.f)), SERVO_OK) << p.amp << " mm at " << p.f;
                enable();
                Trace t;
                if (mv != 0.0f && std::fabs(mv - x0) > 50.0f) {
                    ASSERT_EQ(reply_reason(move_to(mv), 2), SERVO_OK);
                    for (int i = 0; i < 60; ++i) { // 0.5 s of acceleration: cruising at 100 mm/s
                        t.tick();
                    }
                }
                const hal_can_frame_t trk = set_mode(SERVO_STATE_TRACKING);
                ASSERT_TRUE(hal_fake_rx(&trk));
                const int n = (int)std::lround(100.0f / p.f);
                for (int i = 0; i < 600 + 3 * n; ++i) {
                    t.tick();
                }
                ASSERT_EQ(t.st.back().state, SERVO_STATE_TRACKING) << x0 << " " << mv << " " << p.amp;
                double v, a, lo, hi;
                ref_peaks(t.st, 0.01, &v, &a, &lo, &hi);
                worst_v = std::max(worst_v, v);
                worst_a = std::max(worst_a, a);
                EXPECT_LE(v, 100.0 * 1.001) << "from " << x0 << " moving to " << mv << ", A " << p.amp << " f " << p.f;
                EXPECT_LE(a, 200.0 * 1.005) << "from " << x0 << " moving to " << mv << ", A " << p.amp << " f " << p.f;
                EXPECT_GE(lo, -200.0);
                EXPECT_LE(hi, 200.0);
            }
        }
    }
    std::printf("tracking entry over the grid: |v| max %.2f mm/s, |a| max %.1f mm/s^2\n", worst_v, worst_a);
}

namespace {

std::vector<servo_status_t> g_hook_trace;

void hook_isr_and_record()
{
    hal_fake.in_isr += 1;
    servo_isr();
    g_hook_trace.push_back(apptest::status());
    hal_fake.in_isr -= 1;
}

/**
 * Queue frames, then run two background passes with the interrupt arriving at preemption point
 * `at` (0 = never), then `ticks` more ticks. Returns the per-tick statuses (hook tick included)
 * and the REPLY reasons.
 */
std::vector<servo_status_t> run_preempted(const std::vector<hal_can_frame_t> &frames, int at, int ticks,
                                          std::vector<can_reply_t> *rep, int *points)
{
    g_hook_trace.clear();
    const int32_t mark = hal_fake.tx_count;
    for (const auto &f : frames) {
        EXPECT_TRUE(hal_fake_rx(&f));
    }
    hal_fake.preempt_hook = hook_isr_and_record;
    hal_fake.preempt_at = at;
    hal_fake.preempt_points = 0;
    servo_poll();
    servo_poll();
    *points = hal_fake.preempt_points;
    hal_fake.preempt_hook = nullptr;
    for (int i = 0; i < ticks; ++i) {
        hal_fake_isr(servo_isr);
        g_hook_trace.push_back(apptest::status());
        servo_poll();
    }
    *rep = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
    return g_hook_trace;
}

/** While TRACKING and short of a full ring, the tracking ring gains exactly one sample a tick;
 *  in HOLD and POSITIONING it runs no law and records nothing (issue 19: only the running
 *  instance records; the tracking one is seeded when its role starts), so it keeps its count.
 *  The tick that takes TRACK ends with the switch pending and the next one seeds the ring (issue
 *  19): the count is compared from the second tick in TRACKING on. */
void expect_history_never_cleared_under_the_law(const std::vector<servo_status_t> &t, int at)
{
    for (size_t k = 1; k < t.size(); ++k) {
        const bool same = t[k].state == t[k - 1].state;
        const bool settled = k >= 2 && t[k - 2].state == t[k].state;
        if (same && settled && t[k].state == SERVO_STATE_TRACKING && t[k - 1].trk_history < t[k - 1].trk_n + 1) {
            EXPECT_EQ(t[k].trk_history, t[k - 1].trk_history + 1) << "tick " << k << ", interrupt at point " << at;
        }
        if (same && (t[k].state == SERVO_STATE_HOLD || t[k].state == SERVO_STATE_POSITIONING)) {
            EXPECT_EQ(t[k].trk_history, t[k - 1].trk_history) << "tick " << k << ", interrupt at point " << at;
        }
    }
}

} // namespace

// 2. The history clear of ENABLE is the interrupt's own (at DISABLED -> HOLD): whichever
// preemption point the interrupt arrives at, no ring is cleared under a running law, and a
// command queued behind CLEAR_FAULTS sees the state CLEAR_FAULTS leaves.
TEST_F(ServoFake, NoInterleavingClearsARingUnderTheRunningLaw)
{
    struct Seq {
        const char *what;
        std::vector<hal_can_frame_t> frames;
        bool from_fault;
        uint16_t end_state;
    };
    const std::vector<Seq> seqs = {
        {"ENABLE, ENABLE", {simple(CAN_CMD_ENABLE), simple(CAN_CMD_ENABLE)}, false, SERVO_STATE_HOLD},
        {"ENABLE, SET_MODE 3, ENABLE",
         {simple(CAN_CMD_ENABLE), set_mode(SERVO_STATE_TRACKING), simple(CAN_CMD_ENABLE)},
         false,
         SERVO_STATE_TRACKING},
        {"CLEAR_FAULTS, ENABLE", {simple(CAN_CMD_CLEAR_FAULTS), simple(CAN_CMD_ENABLE)}, true, SERVO_STATE_HOLD},
    };
    for (const Seq &q : seqs) {
        int covered = 0;
        for (int at = 0; at < 200; ++at) {
            hal_fake_reset();
            servo_init();
            step(1);
            set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
            configure_tracking(1.0f, 1.0f); // N = 100
            if (q.from_fault) {
                ASSERT_EQ(reply_reason(simple(CAN_CMD_ESTOP)), SERVO_OK);
            }
            hal_fake.enc_counts = 40; // the axis 0.2 mm off the origin
            step(1);
            std::vector<can_reply_t> rep;
            int points = 0;
            const auto t = run_preempted(q.frames, at, 30, &rep, &points);
            ASSERT_EQ(rep.size(), q.frames.size()) << q.what << " at " << at;
            for (size_t i = 0; i < rep.size(); ++i) {
                EXPECT_EQ(rep[i].reason, SERVO_OK) << q.what << ": frame " << i << ", interrupt at point " << at;
            }
            EXPECT_EQ(t.back().state, q.end_state) << q.what << " at " << at;
            expect_history_never_cleared_under_the_law(t, at);
            covered = at;
            if (at > points) {
                break;
            }
        }
        EXPECT_GT(covered, 3) << q.what << ": preemption points exercised";
    }
}

// 3. A fault reaction (host lost -> STOPPING) ends in FAULT whatever the host sends: DISABLE
// only ends it sooner; ENABLE needs CLEAR_FAULTS; a later fault reports its own bit only.
TEST_F(ServoFake, DisableDuringTheFaultReactionEndsInFault)
{
    enable();
    int i = 0;
    while (state() != SERVO_STATE_STOPPING && i++ < 200) {
        step(1);
    }
    ASSERT_EQ(state(), SERVO_STATE_STOPPING);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_DISABLE), 2), SERVO_OK);
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_HOST_LOST);
    EXPECT_FALSE(hal_fake.enabled);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_ENABLE)), SERVO_E_STATE);
    EXPECT_EQ(reply_reason(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    EXPECT_EQ(status().faults, 0u);
    enable();
    hal_fake.amp_fault = true;
    step(1);
    EXPECT_EQ(status().faults, SERVO_FAULT_AMPLIFIER) << "no stale host-lost bit";
}

// 4. (with 8) A move finishes at 20 kHz near 200 mm with a 0.05 s jerk time (1000 ticks of
// averaging). Time-optimal: 0.5 mm at 200 mm/s^2 takes 2 sqrt(0.5/200) = 0.1 s; the averaging adds
// 0.05 s: 0.15 s = 3000 ticks; 2x margin.
TEST_F(ServoFake, AMoveFinishesAtTwentyKilohertz)
{
    boot_at(40000); // 200 mm
    set_float("pos_max_mm", 1000.0f);
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    ASSERT_EQ(reply_reason(set_param_i((uint16_t)param_index("ctrl_rate_hz"), 20000)), SERVO_OK);
    ASSERT_EQ(status().pos_mm, 200.0f);
    enable();
    ASSERT_EQ(reply_reason(move_to(200.5f), 2), SERVO_OK);
    int k = 0;
    while ((status().flags & SERVO_FLAG_MOVE_DONE) == 0u && k < 6000) {
        step(1);
        ++k;
    }
    EXPECT_LT(k, 6000) << "MOVE_DONE";
    EXPECT_EQ(status().ref_mm, 200.5f);
    EXPECT_GT(k, 2900) << "the jerk time is honoured (0.05 s of averaging, not 64 ticks)";
}

// 5. Positions exact to one count: a travel whose counts pass 2^24 (float exactness) is refused.
TEST_F(ServoFake, EncoderResolutionAndTravelThatDoNotFitAreRefused)
{
    const uint16_t res = (uint16_t)param_index("enc_mm_per_count");
    // 1 nm/count with +-200 mm: 2e8 counts.
    EXPECT_EQ(reply_reason(set_param_f(res, 1.0e-6f)), SERVO_E_RANGE);
    set_float("pos_min_mm", -16.0f);
    set_float("pos_max_mm", 16.0f);
    EXPECT_EQ(reply_reason(set_param_f(res, 1.0e-6f)), SERVO_OK);
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("pos_max_mm"), 17.0f)), SERVO_E_RANGE);
    // The last count inside the travel is read to within one count.
    set_float("enc_v_max_mm_s", 100000.0f); // a jump of 16 mm in one tick is no encoder fault
    hal_fake.enc_counts = 15999999;
    step(2);
    EXPECT_NEAR((double)status().pos_mm, 15.999999, 1.0e-6);
    enable();
    // SOFT_LIMIT latches beyond pos_max + the guard (servo_derive_limit_guard_mm, 0.488 mm here):
    // 488 000 counts of 1 nm past 16 mm; past the counts a float holds exactly (2^24 = 16.78 mm)
    // the guarded limit is clamped to 2^24 counts.
    hal_fake.enc_counts = 16487000; // 1 um inside (a float near 16.5 mm resolves 2 nm)
    step(1);
    EXPECT_EQ(status().faults, 0u) << "inside the guard";
    hal_fake.enc_counts = 16777217;
    step(1);
    EXPECT_EQ(status().faults, SERVO_FAULT_SOFT_LIMIT);
}

// 7. A non-zero host timeout shorter than a tick is one tick, not "off".
TEST_F(ServoFake, WatchdogTimeoutShorterThanATickIsOneTick)
{
    set_float("host_timeout_s", 0.004f); // 0.4 ticks at 100 Hz
    enable();
    step(5);
    EXPECT_EQ(state(), SERVO_STATE_STOPPING) << "silent for more than one tick";
    step(20); // at rest: the stop ends after its settling ticks
    EXPECT_EQ(state(), SERVO_STATE_FAULT);
    EXPECT_EQ(status().faults, SERVO_FAULT_HOST_LOST);
}

// 8. A jerk time longer than the profile's averaging window can hold at the rate is refused,
// whether the jerk time or the rate changes.
TEST_F(ServoFake, JerkTimeThatDoesNotFitTheRateIsRefused)
{
    const uint16_t rate = (uint16_t)param_index("ctrl_rate_hz");
    const uint16_t jerk = (uint16_t)param_index("move_jerk_time_s");
    set_float("move_jerk_time_s", 0.5f); // 50 ticks at 100 Hz
    const Snapshot before = snap();
    EXPECT_EQ(reply_reason(set_param_i(rate, 10000)), SERVO_E_RANGE) << "0.5 s is 5000 ticks at 10 kHz";
    expect_same(before, snap());
    set_float("move_jerk_time_s", 0.1f);
    EXPECT_EQ(reply_reason(set_param_i(rate, 10000)), SERVO_OK) << "1000 ticks";
    EXPECT_EQ(reply_reason(set_param_f(jerk, 0.5f)), SERVO_E_RANGE);
    EXPECT_FLOAT_EQ(servo_get_params()->move_jerk_time_s, 0.1f);
}

// 9. The control timer starts last (an interrupt at once sees a complete configuration), and a
// rate change stops the timer first instead of reprogramming it live.
TEST_F(ServoFake, TimerStartsLastAndIsNeverReprogrammedWhileRunning)
{
    hal_fake_reset();
    hal_fake.on_timer_start = [] {
        hal_fake_isr(servo_isr);
        hal_fake.enc_counts += 1; // a one-count move between the first two interrupts
        hal_fake_isr(servo_isr);
    };
    servo_init();
    hal_fake.on_timer_start = nullptr;
    step(1);
    EXPECT_EQ(status().faults, 0u) << "no encoder fault at boot";
    EXPECT_EQ(hal_fake.timer_starts, 1);
    EXPECT_EQ(reply_reason(set_param_i((uint16_t)param_index("ctrl_rate_hz"), 1000)), SERVO_OK);
    EXPECT_EQ(hal_fake.rate_hz, 1000);
    EXPECT_EQ(hal_fake.rate_changes_running, 0) << "stopped before the new rate";
    EXPECT_TRUE(hal_fake.timer_running);
    EXPECT_EQ(hal_fake.isr_while_stopped, 0);
}

// 10. The stored tracking request is re-checked when the limits change: one that no longer fits
// is dropped (not tracking) or the change is refused (tracking).
TEST_F(ServoFake, TrackingRequestIsRecheckedWhenTheLimitsChange)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    configure_tracking(1.0f, 0.25f); // 1.57 mm/s, 2.47 mm/s^2
    step(1);
    EXPECT_NE(status().flags & SERVO_FLAG_TRK_READY, 0u);
    set_float("move_a_max_mm_s2", 2.0f);
    step(1);
    EXPECT_EQ(status().flags & SERVO_FLAG_TRK_READY, 0u) << "dropped: the path needs 2.47 mm/s^2";
    enable();
    EXPECT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING)), SERVO_E_STATE);
    set_float("move_a_max_mm_s2", 200.0f);
    configure_tracking(1.0f, 0.25f);
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    const servo_params_t before = *servo_get_params();
    EXPECT_EQ(reply_reason(set_param_f((uint16_t)param_index("move_v_max_mm_s"), 1.0f)), SERVO_E_STATE);
    EXPECT_EQ(0, std::memcmp(&before, servo_get_params(), sizeof before));
    EXPECT_EQ(state(), SERVO_STATE_TRACKING);
    EXPECT_NE(status().flags & SERVO_FLAG_TRK_READY, 0u);
}

// 11. ESTOP and DISABLE do not depend on padding: any length is accepted.
TEST_F(ServoFake, EstopAndDisableAcceptShortFrames)
{
    enable();
    hal_can_frame_t dis = simple(CAN_CMD_DISABLE);
    dis.dlc = 0;
    EXPECT_EQ(reply_reason(dis), SERVO_OK);
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
    hal_can_frame_t stop = simple(CAN_CMD_ESTOP);
    stop.dlc = 1;
    EXPECT_EQ(reply_reason(stop), SERVO_OK);
    EXPECT_EQ(status().faults, SERVO_FAULT_ESTOP);
    hal_can_frame_t en = simple(CAN_CMD_ENABLE);
    en.dlc = 0;
    EXPECT_EQ(reply_reason(en), SERVO_E_LENGTH) << "other commands keep their length check";
}

// 12. The repetitive law engages only with a full period of history on the path: never from
// HOLD history (d[k] - d[k-N] across modes is not bounded by Delta).
TEST_F(ServoFake, RepetitiveLawEngagesOnlyAfterAPeriodOnThePath)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    configure_tracking(1.0f, 1.0f); // N = 100
    enable();
    step(300); // three periods of HOLD history
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    Trace t;
    for (int i = 0; i < 400; ++i) {
        t.tick();
    }
    size_t first_smrc = t.st.size();
    for (size_t k = 0; k < t.st.size(); ++k) {
        if ((t.st[k].flags & SERVO_FLAG_SMRC) != 0u) {
            first_smrc = k;
            break;
        }
    }
    EXPECT_GE(first_smrc, 101u) << "not before N + 1 ticks on the path";
    EXPECT_LT(first_smrc, t.st.size()) << "but engaged eventually";
    // Until then the band monitor judges |s| against the SMC's band (lag 1), never the SMRC's
    // band on history from another mode.
    for (size_t k = 0; k < first_smrc && k < t.st.size(); ++k) {
        EXPECT_EQ(t.st[k].lag, 1) << k;
    }
}

// 13. The meter's results survive a window change (no fake Delta = 0 result), and each result
// says which law produced it.
TEST_F(ServoFake, MeterResultsSurviveAWindowChangeAndNameTheirLaw)
{
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
    set_float("host_timeout_s", 0.0f);
    enable();
    step(250); // HOLD: windows of 100 ticks (one second)
    const servo_status_t before = status();
    ASSERT_GE(before.meter_seq, 1u);
    EXPECT_EQ(before.meter_law, 0u);
    configure_tracking(1.0f, 0.5f); // the window becomes N = 200
    EXPECT_GE(status().meter_seq, before.meter_seq) << "no reset of the result count";
    EXPECT_EQ(status().meter_delta_mm, before.meter_delta_mm);
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    EXPECT_EQ(status().meter_law, 0u) << "the last result is still the SMC's";
}

// Untested before: the soft limits are inclusive on both sides (MOVE_TO, ENABLE, at rest).
// The soft limits confine the reference, inclusive on both sides; the measured position may leave
// them by the guard, the SMC's error bound Delta_QSM(Delta1) / (1 - |c1|) (servo_bounds for rho 0.8,
// eps 0.005, delta 0.01, Delta 0.2: QSM 0.244 mm; c1 = -0.5: 0.488 mm = 97.6 counts), before
// SOFT_LIMIT latches: a healthy axis resting on a limit may read a count beyond it.
TEST_F(ServoFake, SoftLimitsAreInclusiveOnBothSides)
{
    const float guard = servo_derive_limit_guard_mm(servo_get_params(), nullptr);
    EXPECT_NEAR(guard, 0.244f / 0.5f, 0.001f);
    const int32_t guard_counts = (int32_t)(guard / 0.005f); // 97: 200.485 mm is inside, 200.490 beyond
    for (const int side : {+1, -1}) {
        boot_at(40001 * side); // one count beyond
        set_float("follow_err_max_mm", 1000.0f);
        set_float("stall_travel_mm", 0.0f); // the fake encoder does not follow the reference
        set_float("host_timeout_s", 0.0f);
        const float lim = 200.0f * (float)side;
        EXPECT_EQ(reply_reason(simple(CAN_CMD_ENABLE)), SERVO_E_RANGE) << "the reference would start outside";
        hal_fake.enc_counts = 40000 * side; // on the limit
        step(2);
        enable();
        EXPECT_EQ(reply_reason(move_to(lim)), SERVO_OK) << "the limit itself";
        EXPECT_EQ(reply_reason(move_to(std::nextafter(lim, lim * 2.0f))), SERVO_E_RANGE) << "just beyond";
        step(20);
        EXPECT_EQ(state(), SERVO_STATE_POSITIONING) << "resting on the limit is no fault";
        hal_fake.enc_counts = (40000 + guard_counts) * side;
        step(1);
        EXPECT_EQ(status().faults, 0u) << side << ": inside the guard";
        hal_fake.enc_counts = (40000 + guard_counts + 1) * side;
        step(1);
        EXPECT_EQ(status().faults, SERVO_FAULT_SOFT_LIMIT) << side;
    }
}

// Untested before: the firmware's own node check behind the acceptance filter.
TEST_F(ServoFake, FramesForAnotherNodePastTheFilterAreIgnored)
{
    hal_can_frame_t other = simple(CAN_CMD_ENABLE);
    other.id = (2u << 5) | CAN_CMD_ENABLE;
    const int32_t mark = hal_fake.tx_count;
    ASSERT_TRUE(hal_fake_rx_unfiltered(&other));
    step(3);
    EXPECT_TRUE(replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count)).empty());
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
    EXPECT_FALSE(hal_fake.enabled);
}

} // namespace

// The recorder runs in the drive's interrupt (issue 18): armed from the background through
// servo_isr_recorder, it keeps one record per tick in every state, and the records are what the
// interrupt saw (the encoder's counts, the state in the status word). A fault trigger keeps the
// records before the fault.
TEST_F(ServoFake, RecorderInTheInterruptCapturesTicksAndAFaultsLastRecords)
{
    recorder_t *r = servo_isr_recorder();
    ASSERT_NE(r, nullptr);
    recorder_config_t c{};
    c.trigger = RECORDER_TRIG_NOW;
    c.decimation = 1;
    c.length = 20;
    c.pre = 0;
    ASSERT_EQ(SERVO_OK, recorder_arm(r, &c));
    hal_fake.enc_counts = 1234;
    step(1); // the tick that takes the arm
    enable();
    step(30);
    ASSERT_EQ(RECORDER_DONE, recorder_state(r));
    recorder_header_t h{};
    ASSERT_EQ(SERVO_OK, recorder_header(r, &h));
    EXPECT_EQ(20, h.records);
    std::vector<uint32_t> w((size_t)h.words);
    ASSERT_EQ(SERVO_OK, recorder_read_words(r, 0, w.data(), h.words));
    int hold = 0;
    for (int i = 0; i < h.records; ++i) {
        const uint32_t *rec = &w[(size_t)i * RECORDER_RECORD_WORDS];
        EXPECT_EQ(1234u, rec[RECORDER_CH_POS_COUNTS]) << i;
        const uint32_t st = rec[RECORDER_CH_STATUS] & 0xFFu;
        EXPECT_TRUE(st == SERVO_STATE_DISABLED || st == SERVO_STATE_HOLD) << i;
        hold += (st == SERVO_STATE_HOLD) ? 1 : 0;
    }
    EXPECT_GT(hold, 0);          // the enable is in the capture
    EXPECT_EQ(SERVO_STATE_HOLD, (int)(w[(size_t)(h.records - 1) * RECORDER_RECORD_WORDS +
                                       RECORDER_CH_STATUS] & 0xFFu));

    // a fault's last records: armed on FAULT with 2 before and 2 after (a fixture's axis that
    // never moves would trip the stall monitor some ticks later: the encoder error comes first)
    recorder_config_t f{};
    f.trigger = RECORDER_TRIG_FAULT;
    f.decimation = 1;
    f.length = 4;
    f.pre = 2;
    ASSERT_EQ(SERVO_OK, recorder_arm(r, &f));
    step(3);
    EXPECT_EQ(RECORDER_ARMED, recorder_state(r));
    hal_fake.enc_status = (int32_t)HAL_ENCODER_ERROR; // the drive faults
    step(10);
    ASSERT_EQ(RECORDER_DONE, recorder_state(r));
    ASSERT_EQ(SERVO_OK, recorder_header(r, &h));
    EXPECT_EQ(4, h.records);
    EXPECT_EQ(2, h.trigger_index);
    w.assign((size_t)h.words, 0u);
    ASSERT_EQ(SERVO_OK, recorder_read_words(r, 0, w.data(), h.words));
    for (int i = 0; i < h.trigger_index; ++i) {
        EXPECT_EQ(0u, w[(size_t)i * RECORDER_RECORD_WORDS + RECORDER_CH_STATUS] >> 16) << i;
    }
    EXPECT_NE(0u, w[(size_t)h.trigger_index * RECORDER_RECORD_WORDS + RECORDER_CH_STATUS] >> 16);
}

// ================================================================ issue 19: switches in two ticks

namespace {

/** The reference, the law and the state after each of n ticks (interrupt, then background). */
struct TickRow {
    float ref;
    uint16_t law, state, on_path, rest;
};

std::vector<TickRow> run_rows(int n)
{
    std::vector<TickRow> v;
    for (int i = 0; i < n; ++i) {
        hal_fake_isr(servo_isr);
        servo_poll();
        const servo_status_t s = apptest::status();
        v.push_back({s.ref_mm, s.law, s.state, s.on_path, s.ref_rest});
    }
    return v;
}

} // namespace

// Leaving the tracking path takes the two ticks after the one that takes the command: the path
// runs on, the first of them hands the law to the SMC instance, the second starts the profile from
// the path's last two samples (servo_isr_switch); so the reference is the path's up to the
// profile's start point, and the profile's first step changes the path's last step by no more than
// a_max Ts^2 (bumpless, the move profile's bound, with its 0.1 % rounding tolerance).
TEST_F(ServoFake, LeavingThePathRunsItTwoTicksMoreThenTheProfileStartsFromIt)
{
    std::vector<TickRow> rows[2];
    for (int with = 0; with < 2; ++with) {
        hal_fake_reset();
        servo_init();
        step(1);
        free_fake_axis();
        ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK); // N = 100 at 100 Hz
        enable();
        ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
        step(300);
        ASSERT_EQ(status().on_path, 1u);
        if (with != 0) {
            const hal_can_frame_t f = move_to(0.0f);
            ASSERT_TRUE(hal_fake_rx(&f));
            servo_poll(); // posted: the next tick takes it, after its control
        }
        rows[with] = run_rows(6);
    }
    const auto &a = rows[1], &b = rows[0];
    EXPECT_EQ(a[0].state, SERVO_STATE_POSITIONING) << "the command's tick";
    EXPECT_EQ(a[0].law, 1u) << "its control ran on the path";
    EXPECT_EQ(a[1].law, 0u) << "the SMC instance from the next tick's end on";
    for (int i = 0; i <= 3; ++i) {
        EXPECT_EQ(a[i].ref, b[i].ref) << "r[k] of tick " << i << " is still the path's";
        EXPECT_EQ(a[i].on_path, 0u) << i;
        EXPECT_EQ(a[i].rest, 0u) << i;
    }
    EXPECT_NE(a[4].ref, b[4].ref) << "the profile's first step";
    const float ts = 0.01f;
    const float a_max = servo_get_params()->move_a_max_mm_s2;
    const float d2 = (a[4].ref - a[3].ref) - (a[3].ref - a[2].ref);
    EXPECT_LE(std::fabs(d2), a_max * ts * ts * 1.001f) << "bumpless: the step changes by at most a_max Ts^2";
}

// A configuration handed over while a switch is pending waits for it: the switch completes with
// the configuration the command was checked with, and the next tick takes the new one.
TEST_F(ServoFake, AConfigurationWaitsWhileASwitchIsPending)
{
    free_fake_axis();
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK);
    enable();
    const hal_can_frame_t f = set_mode(SERVO_STATE_TRACKING);
    ASSERT_TRUE(hal_fake_rx(&f));
    servo_poll();
    hal_fake_isr(servo_isr); // takes TRACK: the approach is set up at the end of the next tick
    ASSERT_EQ(status().state, SERVO_STATE_TRACKING);
    ASSERT_EQ(status().on_path, 0u);
    servo_rt_t rt = g_servo_link.shadow;
    rt.cmd_limit_v = 0.5f * rt.cmd_limit_v;
    ASSERT_TRUE(servo_link_config_post(&rt));
    hal_fake_isr(servo_isr); // the switch completes; the configuration waits
    EXPECT_TRUE(servo_link_config_pending()) << "not taken while the switch was pending";
    hal_fake_isr(servo_isr);
    EXPECT_FALSE(servo_link_config_pending()) << "taken by the next tick";
}

// While a switch is pending the status shows neither a reference at rest nor one on the path: the
// reference is still the other source's. On a path of amplitude 0 (at rest on its offset) HOLD
// leaves the path with the reference standing still (an at-rest profile would say rest), and a
// TRACK after it finds the path's old state (on the path) until its switch sets it up again.
TEST_F(ServoFake, APendingSwitchShowsNeitherRestNorOnPath)
{
    free_fake_axis();
    ASSERT_EQ(reply_reason(set_tracking(0.0f, 1.0f)), SERVO_OK); // the path rests at the offset, 0 mm
    hal_fake.enc_counts = 0;
    step(2);
    enable();
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    step(5);
    ASSERT_EQ(status().on_path, 1u) << "at rest on the entry point: on the path at once";
    hal_can_frame_t f = set_mode(SERVO_STATE_HOLD);
    ASSERT_TRUE(hal_fake_rx(&f));
    servo_poll();
    auto rows = run_rows(4);
    ASSERT_EQ(rows[0].state, SERVO_STATE_HOLD);
    EXPECT_EQ(rows[0].rest, 0u) << "the leave pending (stage 1)";
    EXPECT_EQ(rows[1].rest, 0u) << "the leave pending (stage 2)";
    EXPECT_EQ(rows[2].rest, 1u) << "the profile started from the resting path";
    EXPECT_EQ(rows[0].ref, 0.0f);
    EXPECT_EQ(rows[3].ref, 0.0f);
    f = set_mode(SERVO_STATE_TRACKING);
    ASSERT_TRUE(hal_fake_rx(&f));
    servo_poll();
    rows = run_rows(2);
    ASSERT_EQ(rows[0].state, SERVO_STATE_TRACKING);
    EXPECT_EQ(rows[0].on_path, 0u) << "the enter pending";
    EXPECT_EQ(rows[1].on_path, 1u) << "set up: on the path at once again";
}

// Two mode commands in one burst, the first leaving a switch pending: the second waits for it
// (no command sees a switch pending) and then acts on what it left. TRACK then HOLD: the approach
// is set up at the end of the next tick, HOLD is taken after it (a leave of the approach: the
// source at once, the law's role a tick later) and the reference comes to rest; TRACK then
// DISABLE: DISABLE is taken at once (the stop requests are not held back) and the switch is
// dropped; the next ENABLE starts afresh in HOLD under the SMC instance, and TRACK works again.
TEST_F(ServoFake, ACommandBehindAPendingSwitchWaitsForIt)
{
    free_fake_axis();
    ASSERT_EQ(reply_reason(set_tracking(1.0f, 1.0f)), SERVO_OK);
    enable();
    hal_can_frame_t f = set_mode(SERVO_STATE_TRACKING);
    ASSERT_TRUE(hal_fake_rx(&f));
    f = set_mode(SERVO_STATE_HOLD);
    ASSERT_TRUE(hal_fake_rx(&f));
    servo_poll(); // both handed over
    auto rows = run_rows(3);
    EXPECT_EQ(rows[0].state, SERVO_STATE_TRACKING) << "TRACK taken, HOLD held back";
    EXPECT_EQ(rows[1].state, SERVO_STATE_HOLD) << "HOLD taken after the approach was set up";
    EXPECT_EQ(rows[1].law, 1u) << "the approach's law until the role switches";
    EXPECT_EQ(rows[2].law, 0u);
    step(200);
    EXPECT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_EQ(status().ref_rest, 1u) << "the stopped approach came to rest";
    EXPECT_EQ(status().faults, 0u);

    f = set_mode(SERVO_STATE_TRACKING);
    ASSERT_TRUE(hal_fake_rx(&f));
    f = simple(CAN_CMD_DISABLE);
    ASSERT_TRUE(hal_fake_rx(&f));
    servo_poll();
    rows = run_rows(2);
    EXPECT_EQ(rows[0].state, SERVO_STATE_DISABLED) << "DISABLE in the same tick as TRACK";
    EXPECT_FALSE(hal_fake.enabled);
    EXPECT_EQ(rows[1].state, SERVO_STATE_DISABLED) << "the pending switch dropped, nothing moved";
    enable();
    EXPECT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_EQ(status().law, 0u);
    EXPECT_EQ(status().on_path, 0u);
    ASSERT_EQ(reply_reason(set_mode(SERVO_STATE_TRACKING), 2), SERVO_OK);
    step(300);
    EXPECT_EQ(status().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(status().on_path, 1u) << "TRACK works after the dropped one";
    EXPECT_EQ(status().law, 1u);
}
