// SPDX-License-Identifier: MIT
// The drive application against the recording fake HAL: every mode transition and every
// refused one, bad frames, each fault path, the atomic parameter swap, the NVM block at boot.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "app_test_util.h"

extern "C" {
#include "fake/hal_fake.h"
#include "hal/hal_encoder.h"
#include "servo/app/nvm_block.h"
}

using namespace apptest;

namespace {

class ServoFake : public ::testing::Test {
protected:
    void SetUp() override
    {
        hal_fake_reset();
        servo_init();
        step(1);
    }

    void boot_again()
    {
        hal_fake.tx_count = 0;
        servo_init();
        step(1);
    }

    void step(int n)
    {
        for (int i = 0; i < n; ++i) {
            hal_fake_isr(servo_isr);
            servo_poll();
        }
    }

    /** Send one frame, run ticks, return the frames the drive sent meanwhile. */
    std::vector<hal_can_frame_t> send(const hal_can_frame_t &f, int ticks = 3)
    {
        const int32_t mark = hal_fake.tx_count;
        EXPECT_TRUE(hal_fake_rx(&f));
        step(ticks);
        return std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count);
    }

    /** The reason in the single REPLY to f. */
    int reply_reason(const hal_can_frame_t &f, int ticks = 3)
    {
        const auto r = replies(send(f, ticks));
        EXPECT_EQ(r.size(), 1u);
        return r.empty() ? -1 : r[0].reason;
    }

    void set_float(const char *name, float v)
    {
        ASSERT_EQ(reply_reason(set_param_f((uint16_t)param_index(name), v)), SERVO_OK) << name;
    }

    void enable() { ASSERT_EQ(reply_reason(simple(CAN_CMD_ENABLE)), SERVO_OK); }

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
        {"N not integer", set_tracking(1.0f, 0.3f), SERVO_E_NOT_INTEGER_N},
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
    step(20); // at rest, the stop ends at once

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

} // namespace
