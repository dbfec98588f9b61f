// SPDX-License-Identifier: MIT
// The fault-injection campaign (issue 11): each scenario injects one fault into the real firmware
// running on the host board, and asserts the required end state (drive state, fault bits), that
// the amplifier is off or the command bounded, and the largest command step, each bound derived in
// fault_harness.h or beside it. Every scenario prints one FAULT-RESULT line (the README table).
#include "fault_harness.h"

#include <cstdlib>
#include <cstring>
#include <limits>

extern "C" {
#include "servo/app/nvm_block.h"
}

using namespace fault;

namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

class FaultP : public ::testing::TestWithParam<const char *> {
protected:
    void SetUp() override { d.boot(); }
    Drive d{GetParam()};
};

class FaultPaper : public ::testing::Test {
protected:
    void SetUp() override { d.boot(); }
    Drive d{"paper"};
};

std::string fmt(const char *f, double a)
{
    char b[96];
    std::snprintf(b, sizeof b, f, a);
    return b;
}

/** Largest |true position - y0| from trace index `from` on: the travel the drive did not see. */
double max_travel(const Drive &d, size_t from, double y0)
{
    double travel = 0.0;
    for (size_t k = from; k < d.now(); ++k) {
        travel = std::max(travel, std::fabs(d.trace_[k].pos_mm - y0));
    }
    return travel;
}

// ---------------------------------------------------------------------------------------------
// Encoder stuck mid-move: the counter stops while the axis cruises at v_max. Nothing in the
// encoder's status shows it. The stall monitor (servo_isr.c) sees the reference move by more than
// stall_travel_mm (0.5 mm) while the count stands: at v_max Ts = 1 mm per tick that is the first
// frozen tick (reaction 0 ticks). The law's command is not applied; zero command with the
// amplifier on for brake_ticks (0.05 s / Ts = 5 ticks, the trip's tick included: a velocity-mode
// amplifier brakes on its own loop), then FAULT STALL with the amplifier off. The bound on the axis' unseen travel:
// <= 5 mm on both plants (it was 87.5 / 151.7 mm under the following monitor alone, which latched
// 15 ticks later with the law at the clamp).
TEST_P(FaultP, EncoderStuck)
{
    ASSERT_NO_FATAL_FAILURE(d.cruise());
    const size_t at = d.now();
    const double y_stuck = d.trace_.back().pos_mm;
    host_hal_set_encoder_hold(true);
    d.run(60);
    const long r = d.react(at);
    const double travel = max_travel(d, at, y_stuck);
    const long k_fault = d.first(at, [](const Tick &t) { return t.st.state == SERVO_STATE_FAULT; });
    d.result("encoder_stuck", r, fmt("travel_after_stuck_mm=%.2f", travel) + fmt(" fault_after_ticks=%.0f",
                                                                               (double)(k_fault - (long)at)));
    EXPECT_EQ(r, 0) << "the first frozen tick";
    EXPECT_EQ(k_fault - (long)at, 4) << "FAULT in the 5th tick of the zero-command stop";
    // pmslm: 1.2 mm in the frozen tick and the stop, then up to 4 mm (half the 8 mm cogging period)
    // as the unpowered forcer snaps to a cogging detent (6.5 N against 2.6 N breakaway friction).
    EXPECT_LE(travel, 5.0) << "the issue's bound";
    d.expect_disabled_in_fault(SERVO_FAULT_STALL);
    // The stop commands zero from the first frozen tick: the largest step is the cruise command to 0.
    EXPECT_LE(d.max_abs_u(at), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    EXPECT_LE(d.max_step(1, at), kStepOrdV) << "before the freeze: ordinary";
    for (long k = (long)at; k < k_fault; ++k) {
        EXPECT_TRUE(d.trace_[(size_t)k].en) << "amplifier on during the stop";
        EXPECT_EQ(d.trace_[(size_t)k].u, 0.0f) << "zero command during the stop";
    }
    EXPECT_FALSE(d.nonfinite_);
}

// The same freeze with the stall monitor off (stall_travel_mm = 0): the following monitor is the
// reaction, as before the stall monitor: |e| grows by v_max Ts = 1 mm per tick, so it passes
// follow_err_max (5 mm) after ceil(5 / 1) = 5 ticks (+1 for the error already there, < 1 mm) and the
// fault latches follow_ticks (0.1 s / Ts = 10) ticks later, at the latest 5 + 1 + 10 + 1 = 17 ticks.
TEST_P(FaultP, EncoderStuckWithoutTheStallMonitor)
{
    ASSERT_EQ(d.send(set_param_f((uint16_t)param_index("stall_travel_mm"), 0.0f)), SERVO_OK);
    ASSERT_NO_FATAL_FAILURE(d.cruise());
    const size_t at = d.now();
    const double y_stuck = d.trace_.back().pos_mm;
    host_hal_set_encoder_hold(true);
    d.run(60);
    const long r = d.react(at);
    const long bound = (long)std::ceil(kFollowMaxMm / (kVmax * kTs)) + 1 + fault_follow_ticks() + 1;
    const double travel = max_travel(d, at, y_stuck);
    d.result("encoder_stuck_no_stall_monitor", r, fmt("travel_after_stuck_mm=%.2f", travel));
    EXPECT_GE(r, 0);
    EXPECT_LE(r, bound);
    // What the runaway costs in travel, unseen by the drive: at most `bound` ticks at the clamp,
    // each moving the axis at most (b1 + b2) cmd_limit_v / (1 + a2) = 7.051 / 0.8699 = 8.106 mm (the
    // ARX increment's largest value: dy[k+1] = a2 dy[k] + (b1 + b2) u with |a2| = 0.1301 < 1; the
    // velocity-mode axis' 6.24 mm at 10 V is below it), then the unpowered coast: on the paper plant
    // the increments decay by |a2| per tick, 8.106 x 0.1301 / 0.8699 = 1.22 mm; on the pmslm the
    // viscous friction alone (10 N s/m) stops 2 kg from 0.81 m/s within m v / b = 162 mm.
    const double per_tick = 8.106, coast = (d.plant_name_ == "paper") ? 1.22 : 162.0;
    EXPECT_LE(travel, (double)bound * per_tick + coast);
    d.expect_disabled_in_fault(SERVO_FAULT_FOLLOWING);
    EXPECT_LE(d.max_abs_u(), kClampV);
    EXPECT_LE(d.max_step(), 2.0f * kClampV);
    EXPECT_LE(d.max_step(1, at), kStepOrdV);
    EXPECT_FALSE(d.nonfinite_);
}

// Encoder jumping mid-move: the count leaps by more than the axis can move in a tick
// (enc_jump_counts = enc_v_max Ts / res + 1 = 2000 * 0.01 / 0.005 + 1 = 4001). The jump is added
// in the direction of motion, so the measured step is the jump plus the tick's own travel: the
// jump alone exceeds the limit. Reaction in the tick that reads it (0 ticks): ENCODER, amplifier off.
// Below the limit a leap is a credible motion (the following monitor judges it): a jump of
// limit - 2 v_max Ts / res (= the limit less twice the tick's travel) backwards must not latch
// ENCODER by itself.
TEST_P(FaultP, EncoderJump)
{
    ASSERT_NO_FATAL_FAILURE(d.cruise());
    const int32_t lim = fault_enc_jump_counts();
    EXPECT_EQ(lim, 4001);
    const size_t at = d.now();
    bool once = true;
    d.run(10, true, [&] {
        if (once) {
            host_hal_add_encoder_offset(lim + 1);
            once = false;
        }
    });
    const long r = d.react(at);
    d.result("encoder_jump", r, fmt("jump_counts=%.0f", (double)(lim + 1)));
    EXPECT_EQ(r, 0);
    d.expect_disabled_in_fault(SERVO_FAULT_ENCODER);
    EXPECT_LE(d.max_abs_u(), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
    if (d.plant_name_ != "paper") {
        return;
    }
    // The limit itself, holding at rest on the paper plant (the count does not change by itself
    // there: no disturbance, no noise): a jump of exactly enc_jump_counts is a credible step (no
    // ENCODER bit; what the law does with the 20 mm it now sees is the following monitor's), one
    // count more is a fault in the tick that reads it.
    for (const int32_t jump : {lim, -lim, lim + 1, -(lim + 1)}) {
        SCOPED_TRACE(jump);
        ASSERT_NO_FATAL_FAILURE(d.boot());
        ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
        d.run(20);
        const size_t k0 = d.now();
        bool first = true;
        d.run(1, true, [&] {
            if (first) {
                host_hal_add_encoder_offset(jump);
                first = false;
            }
        });
        const bool over = jump > lim || jump < -lim;
        EXPECT_EQ((d.trace_[k0].st.faults & SERVO_FAULT_ENCODER) != 0u, over);
    }
}

// Encoder dropping out mid-move: the interface reports an error (signal lost). ENCODER in the
// same tick, amplifier off; the fault stays latched when the signal returns, ENABLE is refused in
// FAULT, CLEAR_FAULTS leads to DISABLED and a new ENABLE holds where the axis is.
TEST_P(FaultP, EncoderDropout)
{
    ASSERT_NO_FATAL_FAILURE(d.cruise());
    const size_t at = d.now();
    host_hal_set_encoder_error(true);
    d.run(20);
    const long r = d.react(at);
    d.result("encoder_dropout", r);
    EXPECT_EQ(r, 0);
    d.expect_disabled_in_fault(SERVO_FAULT_ENCODER);
    EXPECT_LE(d.max_abs_u(), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    host_hal_set_encoder_error(false);
    d.run(100); // the unpowered axis coasts to rest
    EXPECT_EQ(d.last().state, SERVO_STATE_FAULT) << "latched";
    EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_E_STATE);
    EXPECT_EQ(d.send(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
    EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    d.run(50);
    EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_FALSE(d.nonfinite_);
}

// Encoder count wrap. Inside the soft limits the count is far from the wrap (params keep the
// limits' counts below 2^24), so the wrap can only be met outside them. (a) A 32-bit counter
// walked across 0x7FFFFFFF -> -2^31 one count per tick while disabled: each step is +1 (the
// unsigned difference), so no ENCODER fault, the state stays DISABLED, and ENABLE is refused
// (range: outside the limits) on both sides; the amplifier is never on. (b) While holding, the
// counter preset to -2^31 (the signed step of the unsigned difference is exactly -2^31, the one
// value whose negation overflows int32) and to 2^31 - 1: ENCODER in the same tick, amplifier off
// (run under UBSan in the san variant).
TEST_F(FaultPaper, EncoderWrap)
{
    ASSERT_NO_FATAL_FAILURE(d.boot(true, [] { host_hal_encoder_preset(std::numeric_limits<int32_t>::max() - 5); }));
    EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_E_RANGE) << "below the wrap, outside the limits";
    const size_t walk = d.now();
    d.run(10, true, [] { host_hal_add_encoder_offset(1); });
    EXPECT_GT(d.trace_[walk].st.pos_mm, 1.0e7f);
    EXPECT_LT(d.last().pos_mm, -1.0e7f) << "the count wrapped";
    EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_E_RANGE) << "beyond the wrap, outside the limits";
    EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
    EXPECT_EQ(d.last().faults, 0u) << "a +1 step across the wrap is no jump";
    bool ever_on = false;
    for (const auto &t : d.trace_) {
        ever_on = ever_on || t.en || t.u != 0.0f;
    }
    EXPECT_FALSE(ever_on);
    d.result("encoder_wrap", -1, "phase=walk_across_wrap_disabled");

    long worst = 0;
    float step = 0.0f, umax = 0.0f;
    for (const int32_t preset : {std::numeric_limits<int32_t>::min(), std::numeric_limits<int32_t>::max()}) {
        SCOPED_TRACE(preset);
        ASSERT_NO_FATAL_FAILURE(d.boot());
        ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
        d.run(20);
        const size_t at = d.now();
        bool once = true;
        d.run(5, true, [&] {
            if (once) {
                host_hal_encoder_preset(preset);
                once = false;
            }
        });
        const long r = d.react(at);
        worst = std::max(worst, r);
        step = std::max(step, d.max_step());
        umax = std::max(umax, d.max_abs_u());
        EXPECT_EQ(r, 0);
        d.expect_disabled_in_fault(SERVO_FAULT_ENCODER);
        EXPECT_LE(d.max_abs_u(), kUmoveV);
        EXPECT_LE(d.max_step(), kUmoveV);
    }
    std::printf("FAULT-RESULT encoder_wrap paper state=%s faults=0x%03x enabled=%d max_u_V=%.4f max_step_V=%.4f "
                "react_ticks=%ld phase=preset_to_int32_extremes_holding\n",
                state_name(d.last().state), (unsigned)d.last().faults, host_hal_enabled() ? 1 : 0, umax, step, worst);
}

// ---------------------------------------------------------------------------------------------
// Amplifier fault input mid-track (SMRC engaged): AMPLIFIER in the same tick, amplifier off.
// CLEAR_FAULTS while the input is still active is taken (FAULT -> DISABLED) but the next tick's
// sense latches it again; once the input is released, CLEAR_FAULTS leaves the drive DISABLED.
TEST_P(FaultP, AmpFaultMidTrack)
{
    ASSERT_NO_FATAL_FAILURE(d.track());
    const size_t at = d.now();
    host_hal_set_amp_fault(true);
    d.run(10);
    const long r = d.react(at);
    d.result("amp_fault_mid_track", r);
    EXPECT_EQ(r, 0);
    d.expect_disabled_in_fault(SERVO_FAULT_AMPLIFIER);
    EXPECT_LE(d.max_abs_u(), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    EXPECT_EQ(d.send(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    d.run(2);
    EXPECT_EQ(d.last().state, SERVO_STATE_FAULT) << "the input is still active";
    EXPECT_FALSE(host_hal_enabled());
    host_hal_set_amp_fault(false);
    EXPECT_EQ(d.send(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    d.run(10);
    EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_FALSE(d.nonfinite_);
}

// Amplifier saturated for ten periods of tracking, as the firmware sees it: cmd_limit_v lowered
// to 0.3 V while tracking 20 mm at 0.25 Hz, whose peak velocity 2 pi 0.25 * 20 = 31.4 mm/s needs
// 31.4 Ts / gain = 0.50 V: the command is clamped for part of every period. Both rings record the
// applied (clamped) command, so the repetitive memory cannot wind up: after the release the error
// is back within two encoder counts (0.01 mm) in the third period, and the first period's error
// stays below 0.1 mm (the README's measured 0.0065 mm after two periods is the order expected).
// follow_err_max is raised to 100 mm for the run: the lag under the clamp is the test's point,
// not a following fault. Required: |u| <= 0.3 V throughout the saturation, no fault, TRACKING.
TEST_P(FaultP, AmpSaturatedClamp)
{
    ASSERT_EQ(d.send(set_param_f((uint16_t)param_index("follow_err_max_mm"), 100.0f)), SERVO_OK);
    ASSERT_NO_FATAL_FAILURE(d.track());
    ASSERT_EQ(d.send(set_param_f((uint16_t)param_index("cmd_limit_v"), 0.3f)), SERVO_OK);
    const size_t sat = d.now();
    d.run(400 * 10);
    const float u_sat = d.max_abs_u(sat);
    int clamped = 0;
    for (size_t k = sat; k < d.now(); ++k) {
        clamped += (std::fabs(d.trace_[k].u) == 0.3f) ? 1 : 0;
    }
    float e_sat = 0.0f; // the lag in the last saturated period
    for (size_t k = d.now() - 400; k < d.now(); ++k) {
        e_sat = std::max(e_sat, std::fabs(d.trace_[k].st.err_mm));
    }
    ASSERT_EQ(d.send(set_param_f((uint16_t)param_index("cmd_limit_v"), 10.0f)), SERVO_OK);
    const size_t rel = d.now();
    d.run(400 * 3);
    float e1 = 0.0f, e3 = 0.0f;
    for (size_t k = rel; k < rel + 400; ++k) {
        e1 = std::max(e1, std::fabs(d.trace_[k].st.err_mm));
    }
    for (size_t k = d.now() - 400; k < d.now(); ++k) {
        e3 = std::max(e3, std::fabs(d.trace_[k].st.err_mm));
    }
    char x[160];
    std::snprintf(x, sizeof x,
                  "clamped_ticks=%d max_u_sat_V=%.4f e_last_sat_period_mm=%.4f e_first_period_after_mm=%.4f "
                  "e_third_mm=%.4f",
                  clamped, u_sat, e_sat, e1, e3);
    d.result("amp_saturated_clamp", -1, x, sat);
    // The path needs more than 0.3 V where |v| > 0.3 V x 0.624 mm/V / Ts = 18.7 mm/s, i.e. where
    // |cos| > 18.7 / 31.4 = 0.60: 59 % of each period (236 ticks); at least 20 per period asked.
    EXPECT_GT(clamped, 10 * 20) << "saturated in every period";
    EXPECT_LE(u_sat, 0.3f);
    EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(d.last().faults, 0u);
    // No wind-up: released, the law only has the lag the clamp left to make up, so the error of the
    // first period after the release is at most that of the last saturated period (a wound-up
    // memory, u[k-N] of the unclamped request, would overshoot: 166 mm in the README's test of it),
    // and by the third period it is within two encoder counts (0.01 mm), the SMRC's floor.
    EXPECT_LE(e1, e_sat);
    EXPECT_LT(e3, 0.01f);
    // At the release the law may use the full clamp again: the step is bounded by an ordinary
    // step plus what the clamp held back, |u_req - 0.3 V| <= kUmoveV - 0.3 V; in all <= kUmoveV.
    EXPECT_LE(d.max_step(sat + 1), kUmoveV);
    EXPECT_LE(d.max_abs_u(sat), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// Amplifier saturated, the firmware unaware: the amplifier's own output limited to 0.4 V (the
// firmware's clamp stays at 10 V, the plant gets at most 0.4 V; the path needs 0.50 V at its
// fastest) for ten periods of tracking. The firmware records what it commanded, not what the
// amplifier delivered (it cannot see it), so the path's deficit is to it a disturbance repeating
// every period: the repetitive memory grows period by period in the saturated stretches. Required:
// the command finite and within the clamp (|u| <= cmd_limit_v) throughout; during the saturation
// either TRACKING or FOLLOWING with the amplifier off; at the end (three periods after the
// release) either tracking within two counts (0.01 mm) or FAULT with FOLLOWING and the amplifier
// off, the error when the fault latched bounded by the monitor: follow_err_max plus
// follow_ticks + 1 ticks at the most the axis travels per tick at the clamp (gain x cmd_limit_v =
// 6.24 mm): 5 + 11 x 6.24 = 73.6 mm. A step is at most the clamp's range, 2 cmd_limit_v.
TEST_P(FaultP, AmpSaturatedOutput)
{
    ASSERT_NO_FATAL_FAILURE(d.track());
    const double lim = std::getenv("FAULT_OUT_LIM") ? std::atof(std::getenv("FAULT_OUT_LIM")) : 0.4;
    host_hal_set_output_limit(lim);
    const size_t sat = d.now();
    d.run(400 * 10);
    const float u_sat = d.max_abs_u(sat);
    const uint16_t st_sat = d.last().state;
    float e_sat = 0.0f;
    for (size_t k = sat; k < d.now(); ++k) {
        e_sat = std::max(e_sat, std::fabs(d.trace_[k].st.err_mm));
    }
    host_hal_set_output_limit(0.0);
    const size_t rel = d.now();
    d.run(400 * 3);
    float e3 = 0.0f;
    for (size_t k = d.now() - 400; k < d.now(); ++k) {
        e3 = std::max(e3, std::fabs(d.trace_[k].st.err_mm));
    }
    const long k_fault = d.first(sat, [](const Tick &t) { return t.st.state == SERVO_STATE_FAULT; });
    const float e_fault = (k_fault > 0) ? std::fabs(d.trace_[(size_t)k_fault - 1].st.err_mm) : 0.0f;
    const long r = d.react(sat);
    char x[200];
    std::snprintf(x, sizeof x,
                  "out_limit_V=%.2f state_after_10_periods=%s max_u_during_sat_V=%.4f max_e_during_sat_mm=%.3f "
                  "fault_ticks_after_release=%ld e_at_fault_mm=%.3f",
                  lim, state_name(st_sat), u_sat, e_sat, (k_fault < 0) ? -1L : k_fault - (long)rel, e_fault);
    d.result("amp_saturated_output", r, x, sat);
    EXPECT_LE(d.max_abs_u(), kClampV);
    EXPECT_LE(d.max_step(), 2.0f * kClampV);
    EXPECT_FALSE(d.nonfinite_);
    EXPECT_TRUE(st_sat == SERVO_STATE_TRACKING || st_sat == SERVO_STATE_FAULT) << state_name(st_sat);
    if (d.last().state == SERVO_STATE_FAULT) {
        d.expect_disabled_in_fault(SERVO_FAULT_FOLLOWING);
        EXPECT_LE(e_fault, kFollowMaxMm + (float)(fault_follow_ticks() + 1) * kGainMmPerVTick * kClampV);
    } else {
        EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
        EXPECT_LT(e3, 0.01f);
    }
}

// ---------------------------------------------------------------------------------------------
// Host heartbeat lost mid-move: the KEEPALIVEs stop while cruising at v_max. The last feed reaches
// the interrupt one tick after its frame (the background takes it after that tick's interrupt), so
// the quick stop starts host_timeout_ticks (0.5 s / Ts = 50) + 1 ticks after the silence, at the
// latest +2. Deceleration within a_max (x 1.01: the profile's last inner step), the reference at
// rest at the end; FAULT with HOST_LOST once at rest for 10 ticks: v_max / a_max = 50 ticks of
// braking + the jerk window (5) + 11 of settling, 66 ticks, + 2 of rounding.
TEST_P(FaultP, HostLostMidMove)
{
    ASSERT_NO_FATAL_FAILURE(d.cruise());
    while ((host_hal_ticks() % 10) != 1) {
        d.run(1);
    }
    const size_t at = d.now();
    d.run(200, false);
    const long r = d.react(at);
    const long k_stop = (long)at + r;
    const long k_fault = d.first(at, [](const Tick &t) { return t.st.state == SERVO_STATE_FAULT; });
    float a_max = 0.0f;
    for (long k = k_stop + 2; k >= 2 && k < k_fault; ++k) {
        a_max = std::max(a_max, std::fabs(d.ref_velocity((size_t)k) - d.ref_velocity((size_t)k - 1)) / kTs);
    }
    char x[128];
    std::snprintf(x, sizeof x, "ticks_to_rest_and_fault=%ld decel_max_mm_s2=%.1f", k_fault - k_stop, a_max);
    d.result("host_lost_mid_move", r, x);
    EXPECT_GE(r, fault_host_timeout_ticks() + 1);
    EXPECT_LE(r, fault_host_timeout_ticks() + 2);
    ASSERT_GT(k_fault, k_stop);
    EXPECT_LE(k_fault - k_stop, (long)(kVmax / kAmax / kTs) + 5 + 11 + 2);
    EXPECT_LE(a_max, kAmax * 1.01f);
    EXPECT_NEAR(d.ref_velocity((size_t)k_fault - 1), 0.0f, 1e-3f) << "at rest (to float rounding of r / Ts)";
    d.expect_disabled_in_fault(SERVO_FAULT_HOST_LOST);
    EXPECT_LE(d.max_abs_u(), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// ---------------------------------------------------------------------------------------------
// NaN injected into each history ring (a memory fault: one float of the ring overwritten between
// two ticks). The law reads y[k-1], u[k-1] (delay 1) and, at lag N, y at delays N-1, N, N+1 and u at
// N, N+1 (smrc_arx.h); a NaN it reads makes u NaN, which the law refuses: NOT_FINITE, amplifier
// off, nothing non-finite at the DAC. So a NaN at delay d is caught exactly when it reaches the
// first delay read: t ticks later with d + t in that set. Rings: the SMC's (N = 1, read while
// positioning) and the tracking law's (N = 400, read while tracking with the SMRC engaged).
struct NanCase {
    int ring;
    int field; // 0 = y, 1 = u
    int32_t delay;
};

long nan_expected_react(const NanCase &c, int32_t n)
{
    if (c.ring == FAULT_RING_SMC || c.delay == 1) {
        return 0; // N = 1 reads delays 1 and 2: every sample it holds
    }
    const int32_t first_read = (c.field == 0) ? n - 1 : n;
    return (c.delay <= first_read) ? first_read - c.delay : 0;
}

TEST_P(FaultP, NanInEachHistoryRing)
{
    const NanCase cases[] = {
        {FAULT_RING_SMC, 0, 1}, {FAULT_RING_SMC, 1, 1}, {FAULT_RING_SMC, 0, 2}, {FAULT_RING_SMC, 1, 2},
        {FAULT_RING_TRK, 0, 1}, {FAULT_RING_TRK, 1, 1}, {FAULT_RING_TRK, 0, 401}, {FAULT_RING_TRK, 1, 401},
        {FAULT_RING_TRK, 0, 200}, {FAULT_RING_TRK, 1, 200},
    };
    for (const NanCase &c : cases) {
        SCOPED_TRACE(testing::Message() << (c.ring == FAULT_RING_SMC ? "smc" : "trk") << (c.field ? " u" : " y")
                                        << " delay " << c.delay);
        ASSERT_NO_FATAL_FAILURE(d.boot());
        if (c.ring == FAULT_RING_SMC) {
            ASSERT_NO_FATAL_FAILURE(d.cruise());
        } else {
            ASSERT_NO_FATAL_FAILURE(d.track());
            ASSERT_EQ(d.last().lag, 400);
        }
        float *slot = fault_ring_slot(c.ring, c.delay);
        ASSERT_NE(slot, nullptr);
        slot[c.field] = kNaN;
        const size_t at = d.now();
        d.run(450);
        const long r = d.react(at);
        const long want = nan_expected_react(c, d.last().trk_n);
        char x[96];
        std::snprintf(x, sizeof x, "ring=%s field=%s delay=%d expected_react=%ld", c.ring ? "trk" : "smc",
                      c.field ? "u" : "y", (int)c.delay, want);
        d.result("nan_ring", r, x);
        EXPECT_EQ(r, want);
        d.expect_disabled_in_fault(SERVO_FAULT_NOT_FINITE);
        EXPECT_EQ(host_hal_nonfinite_commands(), 0) << "NaN never reaches the DAC";
        EXPECT_FALSE(d.nonfinite_);
        EXPECT_LE(d.max_abs_u(), kUmoveV);
        EXPECT_LE(d.max_step(), kUmoveV);
    }
    // A NaN in the ring of the law that is not running: the tracking law's, while positioning
    // after a first tracking (the ring keeps that tracking's N + 1 samples: only the running
    // instance records, issue 19, and the tracking one is seeded afresh from the SMC's ring when
    // it runs next, so none of them is read again: delays 1 and 2, which a lag-1 step would read,
    // and 200, 201), and the SMC's while tracking (seeded from the tracking ring before a switch to
    // HOLD reads it). Never read: no fault, nothing non-finite at the DAC, and the drive tracks
    // (then holds) on.
    for (const int ring : {FAULT_RING_TRK, FAULT_RING_SMC}) {
        SCOPED_TRACE(ring == FAULT_RING_TRK ? "trk ring while positioning" : "smc ring while tracking");
        ASSERT_NO_FATAL_FAILURE(d.boot());
        if (ring == FAULT_RING_TRK) {
            ASSERT_NO_FATAL_FAILURE(d.track());
            ASSERT_EQ(d.send(move_to(150.0f)), SERVO_OK);
            d.run(150);
            ASSERT_EQ(d.last().state, SERVO_STATE_POSITIONING);
            ASSERT_EQ(d.last().trk_history, d.last().trk_n + 1) << "the first tracking's samples, kept";
            for (const int delay : {1, 2, 200}) {
                ASSERT_NE(fault_ring_slot(ring, delay + 1), nullptr);
                fault_ring_slot(ring, delay)[0] = kNaN;
                fault_ring_slot(ring, delay + 1)[1] = kNaN;
            }
            ASSERT_EQ(d.send(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
            d.run(2000);
            EXPECT_NE(d.last().flags & SERVO_FLAG_SMRC, 0u);
            EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
        } else {
            ASSERT_NO_FATAL_FAILURE(d.track());
            ASSERT_NE(fault_ring_slot(ring, 2), nullptr);
            fault_ring_slot(ring, 1)[0] = kNaN;
            fault_ring_slot(ring, 2)[1] = kNaN;
            d.run(5);
            ASSERT_EQ(d.send(set_mode(SERVO_STATE_HOLD)), SERVO_OK);
            d.run(300);
            EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
        }
        d.result("nan_ring", -1, ring == FAULT_RING_TRK ? "ring=trk_unread_while_positioning" : "ring=smc_unread_while_tracking");
        EXPECT_EQ(d.last().faults, 0u);
        EXPECT_EQ(host_hal_nonfinite_commands(), 0);
        EXPECT_FALSE(d.nonfinite_);
        EXPECT_LE(d.max_abs_u(), kUmoveV);
    }
}

// Control-interrupt overrun mid-track: OVERRUN in the same tick, amplifier off.
TEST_P(FaultP, Overrun)
{
    ASSERT_NO_FATAL_FAILURE(d.track());
    const size_t at = d.now();
    host_hal_set_overrun();
    d.run(10);
    const long r = d.react(at);
    d.result("overrun", r);
    EXPECT_EQ(r, 0);
    d.expect_disabled_in_fault(SERVO_FAULT_OVERRUN);
    EXPECT_LE(d.max_abs_u(), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// ---------------------------------------------------------------------------------------------
// A parameter write while enabled (tracking, SMRC engaged). Disabled-only parameters (b1, the
// control rate, the encoder resolution), a bad value of an allowed one (rho = 2), SAVE and
// RESTORE (defaults) are refused
// and change nothing: the command sequence equals, bit for bit, that of the same run without the
// writes (the simulation is deterministic). An allowed write (rho 0.8 -> 0.6, taken at the
// interrupt's safe point) keeps TRACKING without a fault, and the step it causes is an ordinary
// one (the gains change T(s) only, within the band: kStepOrdV). Then cmd_limit_v lowered to 1 V
// while tracking: |u| <= 1 V from the tick after its swap.
TEST_P(FaultP, ParamWriteWhileEnabled)
{
    const int kTicks = 300;
    ASSERT_NO_FATAL_FAILURE(d.track());
    d.run(kTicks);
    std::vector<float> ref;
    for (const auto &t : d.trace_) {
        ref.push_back(t.u);
    }
    ASSERT_NO_FATAL_FAILURE(d.boot());
    ASSERT_NO_FATAL_FAILURE(d.track());
    const size_t at = d.now();
    const servo_params_t before = *servo_get_params();
    const int r_b1 = d.send(set_param_f((uint16_t)param_index("b1"), 0.6f));
    const int r_rate = d.send(set_param_i((uint16_t)param_index("ctrl_rate_hz"), 1000));
    const int r_enc = d.send(set_param_f((uint16_t)param_index("enc_mm_per_count"), 0.001f));
    const int r_rho = d.send(set_param_f((uint16_t)param_index("rho"), 2.0f));
    const int r_save = d.send(simple(CAN_CMD_SAVE));
    can_cmd_t restore = cmd(CAN_CMD_RESTORE);
    restore.source = 1u;
    const int r_restore = d.send(frame(restore));
    d.run(kTicks - 18);
    ASSERT_EQ(d.trace_.size(), ref.size());
    size_t differ = 0;
    for (size_t k = 0; k < ref.size(); ++k) {
        differ += (std::memcmp(&ref[k], &d.trace_[k].u, sizeof(float)) != 0) ? 1u : 0u;
    }
    EXPECT_EQ(r_b1, SERVO_E_STATE);
    EXPECT_EQ(r_rate, SERVO_E_STATE);
    EXPECT_EQ(r_enc, SERVO_E_STATE);
    EXPECT_TRUE(r_rho == SERVO_E_RANGE || r_rho == SERVO_E_RHO_RANGE) << r_rho;
    EXPECT_EQ(r_save, SERVO_E_STATE) << "SAVE refused while enabled";
    EXPECT_EQ(r_restore, SERVO_E_STATE) << "RESTORE refused while enabled";
    EXPECT_EQ(differ, 0u) << "a refused write changes nothing";
    EXPECT_EQ(std::memcmp(&before, servo_get_params(), sizeof before), 0) << "nor the background's parameters";
    EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);

    const size_t w = d.now();
    EXPECT_EQ(d.send(set_param_f((uint16_t)param_index("rho"), 0.6f)), SERVO_OK);
    d.run(400);
    smrc_gains_t g{};
    servo_get_active_gains(&g);
    EXPECT_FLOAT_EQ(g.law.rho, 0.6f) << "taken at the safe point";
    EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(d.last().faults, 0u);
    const float step_rho = d.max_step(w);
    EXPECT_LE(step_rho, kStepOrdV);

    EXPECT_EQ(d.send(set_param_f((uint16_t)param_index("cmd_limit_v"), 1.0f)), SERVO_OK);
    const size_t c = d.now();
    d.run(400);
    EXPECT_LE(d.max_abs_u(c), 1.0f);
    char x[128];
    std::snprintf(x, sizeof x, "refused_differing_ticks=%zu step_after_rho_V=%.4f", differ, step_rho);
    d.result("param_write_enabled", -1, x, at);
    EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
    EXPECT_LE(d.max_step(at), kStepOrdV);
    EXPECT_LE(d.max_abs_u(at), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// A parameter write while enabled that narrows the soft limits past the axis or its running move:
// pos_max_mm set to 100 mm (a) holding at 150 mm, (b) positioning at v_max towards 190 mm, and
// (c), the control case, 195 mm on the way to 190 mm (refused while moving since issue 16: the point
// where a moving reference comes to rest is the interrupt's) and at rest on 190 mm (taken). The firmware's own
// rule for the tracking path ("the running path must keep fitting": such a change is refused,
// state, while tracking) and "a bad value is refused and nothing changes" require (a) and (b) to
// be refused with state and to change nothing: the drive holds, or finishes its move to 190 mm,
// without a fault. (c) at rest is accepted and the move ends on its target.
// Found by this campaign (issue 11): the firmware accepted (a) and (b) and then latched
// SOFT_LIMIT, disabling the amplifier: at once in (a), and in (b) when the move reached the new
// limit at full speed, leaving the axis to coast unpowered past it. Fixed: servo_cfg_take refuses
// (state), while enabled, limits that exclude the position, the reference or the target of the
// running move.
TEST_P(FaultP, SoftLimitsNarrowedWhileEnabled)
{
    const uint16_t pmax = (uint16_t)param_index("pos_max_mm");
    // (c) the control case first: while the reference moves, narrowing is refused even when the
    // target fits (its stopping point is the interrupt's, servo_cfg.c); at rest on the target the
    // same limit is taken. The move ends on its target (within a count).
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(190.0f)), SERVO_OK);
    d.run(60);
    EXPECT_EQ(d.send(set_param_f(pmax, 195.0f)), SERVO_E_STATE) << "moving";
    d.run(300);
    EXPECT_EQ(d.send(set_param_f(pmax, 195.0f)), SERVO_OK) << "at rest, inside";
    EXPECT_EQ(d.last().state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_NEAR(d.trace_.back().pos_mm, 190.0, kMmPerCount);

    // (a) holding at 150 mm.
    ASSERT_NO_FATAL_FAILURE(d.boot());
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(150.0f)), SERVO_OK);
    d.run(300);
    ASSERT_EQ(d.send(set_mode(SERVO_STATE_HOLD)), SERVO_OK);
    d.run(10);
    ASSERT_EQ(d.last().state, SERVO_STATE_HOLD);
    const size_t at_a = d.now();
    const int r_a = d.send(set_param_f(pmax, 100.0f));
    d.run(20);
    const uint16_t st_a = d.last().state, f_a = d.last().faults;
    const long react_a = d.react(at_a);
    const float step_a = d.max_step(at_a);
    // (b) positioning at v_max towards 190 mm.
    ASSERT_NO_FATAL_FAILURE(d.boot());
    ASSERT_NO_FATAL_FAILURE(d.cruise(190.0f));
    const size_t at_b = d.now();
    const int r_b = d.send(set_param_f(pmax, 100.0f));
    d.run(300);
    const uint16_t st_b = d.last().state, f_b = d.last().faults;
    const long react_b = d.react(at_b);
    const long k_b = d.first(at_b, [](const Tick &t) { return t.st.state == SERVO_STATE_FAULT; });
    const float v_b = (k_b > 1) ? d.ref_velocity((size_t)k_b - 1) : 0.0f;
    char x[220];
    std::snprintf(x, sizeof x,
                  "holding: reply=%d state=%s faults=0x%03x react_ticks=%ld step_V=%.4f; moving: reply=%d state=%s "
                  "faults=0x%03x react_ticks=%ld ref_v_at_fault_mm_s=%.1f final_pos_mm=%.2f",
                  r_a, state_name(st_a), (unsigned)f_a, react_a, step_a, r_b, state_name(st_b), (unsigned)f_b, react_b,
                  v_b, d.trace_.back().pos_mm);
    d.result("soft_limits_narrowed_enabled", react_b, x, at_b);
    EXPECT_EQ(r_a, SERVO_E_STATE) << "holding at 150 mm";
    EXPECT_EQ(st_a, SERVO_STATE_HOLD);
    EXPECT_EQ(f_a, 0u);
    EXPECT_EQ(r_b, SERVO_E_STATE) << "moving to 190 mm";
    EXPECT_EQ(st_b, SERVO_STATE_POSITIONING);
    EXPECT_EQ(f_b, 0u);
    EXPECT_NEAR(d.trace_.back().pos_mm, 190.0, kMmPerCount) << "the move ends on its target";
    EXPECT_LE(d.max_step(at_b), kStepOrdV) << "nothing but ordinary steps";
    EXPECT_FALSE(d.nonfinite_);
}

// A parameter write while enabled that makes the encoder's plausibility limit slower than the
// moves: enc_v_max_mm_s := 50 mm/s while cruising at move_v_max = 100 mm/s (allowed while enabled).
// Every tick the axis then moves 100 Ts / res = 200 counts against a jump limit of
// 50 Ts / res + 1 = 101: an ENCODER fault on a healthy encoder, the amplifier off at full speed.
// Required (the set is checked whole, a bad one refused and nothing changed): refused (range),
// the move ends on its target without a fault; equally, move_v_max_mm_s above enc_v_max_mm_s
// (3000 > 2000) refused while disabled. Since issue 16 a limit of exactly move_v_max is refused too
// (the axis runs up to 14 % ahead of its reference while the law corrects: PARAMS_ENC_V_MARGIN =
// 1.25 x move_v_max is the least admissible, the control case, written while disabled: accepted).
// Found by this campaign (issue 11): both writes were accepted, and the first tripped ENCODER in
// the next tick at 100 mm/s. Fixed: params_check refuses enc_v_max_mm_s < move_v_max_mm_s.
TEST_P(FaultP, EncoderLimitBelowMoveSpeed)
{
    const uint16_t enc_v = (uint16_t)param_index("enc_v_max_mm_s");
    const uint16_t mv_v = (uint16_t)param_index("move_v_max_mm_s");
    const int r_eq = d.send(set_param_f(enc_v, kVmax));
    const int r_margin = d.send(set_param_f(enc_v, PARAMS_ENC_V_MARGIN * kVmax));
    const int r_back = d.send(set_param_f(enc_v, 2000.0f));
    const int r_mv = d.send(set_param_f(mv_v, 3000.0f));
    ASSERT_NO_FATAL_FAILURE(d.boot());
    ASSERT_NO_FATAL_FAILURE(d.cruise(190.0f));
    const size_t at = d.now();
    const int r_enc = d.send(set_param_f(enc_v, 50.0f));
    d.run(200);
    const long r = d.react(at);
    char x[160];
    std::snprintf(x, sizeof x, "enc_v_max_50_while_cruising_reply=%d move_v_max_3000_reply=%d enc_v_max_eq_reply=%d",
                  r_enc, r_mv, r_eq);
    d.result("enc_vmax_below_move", r, x, at);
    EXPECT_EQ(r_eq, SERVO_E_RANGE) << "enc_v_max = move_v_max leaves no room for the axis' overshoot";
    EXPECT_EQ(r_margin, SERVO_OK) << "1.25 x move_v_max";
    EXPECT_EQ(r_back, SERVO_OK);
    EXPECT_EQ(r_mv, SERVO_E_RANGE) << "move_v_max 3000 > enc_v_max 2000";
    EXPECT_EQ(r_enc, SERVO_E_RANGE) << "enc_v_max 50 < move_v_max 100";
    EXPECT_EQ(d.last().state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_NEAR(d.trace_.back().pos_mm, 190.0, kMmPerCount) << "the move ends on its target";
    EXPECT_LE(d.max_step(at), kStepOrdV);
    EXPECT_FALSE(d.nonfinite_);
}

// A mode switch at full speed: POSITIONING cruising at v_max -> TRACKING (the approach starts from
// the reference's own position and velocity), TRACKING at the path's fastest point -> HOLD (a
// stop from the reference's velocity), and POSITIONING at v_max -> HOLD. Each switch's step is at
// most the largest ordinary step of the 40 ticks before it plus kSwitchExtraV (the acceleration
// may change by 2 a_max in one tick, nothing else), and the reference's acceleration stays
// within a_max (x 1.03: the profile's final inner step, as test_servo_host). Last, DISABLE at
// v_max: DISABLED with the amplifier off in the tick that takes it.
TEST_P(FaultP, ModeSwitchAtFullSpeed)
{
    ASSERT_EQ(d.send(set_tracking(20.0f, 0.25f)), SERVO_OK);
    ASSERT_EQ(d.send(set_offset(100.0f)), SERVO_OK);
    ASSERT_NO_FATAL_FAILURE(d.cruise(190.0f));
    float worst_excess = -1e9f, worst_step = 0.0f, worst_a = 0.0f;
    auto check_switch = [&](const hal_can_frame_t &f, uint16_t to, const char *what) {
        const size_t before = d.now();
        const float du_before = d.max_step(before - 40, before);
        host_hal_can_inject(&f);
        d.run(200);
        const long k = d.first(before, [&](const Tick &t) { return t.st.state == to; });
        ASSERT_GE(k, 0) << what;
        const float step = d.max_step((size_t)k, (size_t)k + 3);
        float a = 0.0f;
        for (size_t j = (size_t)k; j < (size_t)k + 100; ++j) {
            a = std::max(a, std::fabs(d.ref_velocity(j) - d.ref_velocity(j - 1)) / kTs);
        }
        std::printf("switch %s: step %.4f V (ordinary before %.4f V), reference |a| max %.1f mm/s^2\n", what, step,
                    du_before, a);
        EXPECT_LE(step, du_before + kSwitchExtraV) << what;
        EXPECT_LE(a, kAmax * 1.03f) << what;
        worst_excess = std::max(worst_excess, step - du_before);
        worst_step = std::max(worst_step, step);
        worst_a = std::max(worst_a, a);
    };
    const size_t start = d.now();
    check_switch(set_mode(SERVO_STATE_TRACKING), SERVO_STATE_TRACKING, "POSITIONING->TRACKING at 100 mm/s");
    d.run(800);
    // The path's fastest point: r = offset + A cos(2 pi j / N) moves fastest at j = N/4 mod N/2.
    while (std::fabs(d.ref_velocity(d.now() - 1)) < 31.0f) {
        d.run(1);
    }
    check_switch(set_mode(SERVO_STATE_HOLD), SERVO_STATE_HOLD, "TRACKING->HOLD at 31.4 mm/s");
    ASSERT_EQ(d.send(move_to(-150.0f)), SERVO_OK);
    d.run(200);
    ASSERT_NEAR(std::fabs(d.ref_velocity(d.now() - 1)), kVmax, 0.01f);
    check_switch(set_mode(SERVO_STATE_HOLD), SERVO_STATE_HOLD, "POSITIONING->HOLD at 100 mm/s");
    d.run(300);
    EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
    EXPECT_EQ(d.last().faults, 0u);
    // DISABLE at full speed: the amplifier off in the tick that takes it, zero command (a step
    // from at most kUmoveV to 0).
    ASSERT_EQ(d.send(move_to(150.0f)), SERVO_OK);
    d.run(150);
    ASSERT_NEAR(std::fabs(d.ref_velocity(d.now() - 1)), kVmax, 0.01f);
    const size_t dis = d.now();
    const hal_can_frame_t off = simple(CAN_CMD_DISABLE);
    host_hal_can_inject(&off);
    d.run(20);
    const long k_off = d.first(dis, [](const Tick &t) { return t.st.state == SERVO_STATE_DISABLED; });
    ASSERT_GE(k_off, 0);
    EXPECT_FALSE(d.trace_[(size_t)k_off].en) << "off in the tick that took DISABLE";
    EXPECT_EQ(d.trace_[(size_t)k_off].u, 0.0f);
    char x[128];
    std::snprintf(x, sizeof x, "switch_step_max_V=%.4f excess_over_ordinary_V=%.4f ref_a_max_mm_s2=%.1f", worst_step,
                  worst_excess, worst_a);
    d.result("mode_switch_full_speed", -1, x, start);
    EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_FALSE(host_hal_enabled());
    EXPECT_LE(d.max_abs_u(start), kUmoveV);
    EXPECT_LE(d.max_step(start, dis), kStepOrdV) << "every switch but DISABLE: an ordinary step";
    EXPECT_LE(d.max_step(start), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// A soft-limit crossing: holding 1 mm inside pos_max (199 mm), an external push the clamp cannot
// hold (paper: w = 8 mm per tick > cmd_limit_v (b1 + b2) = 7.05 mm; pmslm: 250 N, above the
// amplifier's peak force 8 A x 25 N/A = 200 N) carries the axis past 200 mm. SOFT_LIMIT, amplifier
// off, within 2 ticks (on paper the push moves the axis 8 / 1.13 = 7 mm in the first tick; on the
// pmslm the net force is at least 50 N on 2 kg, 1 mm in sqrt(2 * 1e-3 / 25) = 8.9 ms < one tick,
// read at the next tick's latch). The push ends when the drive has reacted (a collision that is
// over), so the unpowered axis coasts without an encoder jump. After CLEAR_FAULTS, ENABLE outside
// the limits is refused (range).
double g_push = 0.0;
double push(int32_t, void *) { return g_push; }

TEST_P(FaultP, SoftLimitCrossing)
{
    g_push = 0.0;
    host_hal_set_disturbance(push, nullptr);
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(199.0f)), SERVO_OK);
    d.run(400);
    ASSERT_NE(d.last().flags & SERVO_FLAG_MOVE_DONE, 0u);
    const size_t at = d.now();
    g_push = (d.plant_name_ == "paper") ? 8.0 : 250.0;
    d.run(30, true, [] {
        if (apptest::status().state == SERVO_STATE_FAULT) {
            g_push = 0.0;
        }
    });
    const long r = d.react(at);
    d.result("soft_limit", r, fmt("pos_at_end_mm=%.2f", d.trace_.back().pos_mm));
    EXPECT_GE(r, 0);
    EXPECT_LE(r, 2);
    d.expect_disabled_in_fault(SERVO_FAULT_SOFT_LIMIT);
    EXPECT_LE(d.max_abs_u(), kClampV);
    // The push saturates the law at the clamp before the limit is met: a step is then at most the
    // clamp's range, 2 cmd_limit_v, and the disabling step at most cmd_limit_v.
    EXPECT_LE(d.max_step(), 2.0f * kClampV);
    EXPECT_LE(d.max_step(1, at), kStepOrdV) << "before the push: ordinary";
    g_push = 0.0;
    d.run(200);
    EXPECT_EQ(d.send(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
    EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_E_RANGE) << "outside the limits";
    EXPECT_FALSE(host_hal_enabled());
    host_hal_set_disturbance(nullptr, nullptr);
    EXPECT_FALSE(d.nonfinite_);
}

// ---------------------------------------------------------------------------------------------
// A bus flood while tracking: every tick 200 frames of other nodes (the acceptance filter drops
// them) and 8 GET_STATUS of our own node (a read: answered by a heartbeat, does not feed the
// watchdog; half of the 16 frames a servo_poll takes), with the host's KEEPALIVE every 10 ticks.
// The interrupt never sees the background's load: the command sequence is bit-identical to the
// same run without the flood, no fault, still TRACKING. Then a flood of our own node beyond the
// background's 16 frames per poll (40 GET_STATUS per tick, each tick's ahead of the host's
// KEEPALIVE): the receive queue fills, the host's KEEPALIVEs are lost with the rest, and the drive
// takes the host-lost stop (STOPPING -> FAULT HOST_LOST): the safe end of a bus it cannot be
// commanded on.
TEST_P(FaultP, BusFlood)
{
    const int kTicks = 400;
    ASSERT_NO_FATAL_FAILURE(d.track());
    d.run(kTicks);
    std::vector<float> ref;
    for (const auto &t : d.trace_) {
        ref.push_back(t.u);
    }
    ASSERT_NO_FATAL_FAILURE(d.boot());
    ASSERT_NO_FATAL_FAILURE(d.track());
    const size_t at = d.now();
    d.run(kTicks, true, [] {
        for (uint32_t i = 0; i < 200; ++i) {
            hal_can_frame_t f = frame(cmd(CAN_CMD_SET_MODE), (uint16_t)(2 + i % 60));
            host_hal_can_inject(&f);
        }
        for (int i = 0; i < 8; ++i) {
            const hal_can_frame_t f = simple(CAN_CMD_GET_STATUS);
            host_hal_can_inject(&f);
        }
    });
    ASSERT_EQ(d.trace_.size(), ref.size());
    size_t differ = 0;
    for (size_t k = 0; k < ref.size(); ++k) {
        differ += (std::memcmp(&ref[k], &d.trace_[k].u, sizeof(float)) != 0) ? 1u : 0u;
    }
    const int32_t rejected = host_hal_can_rejected();
    EXPECT_EQ(differ, 0u) << "the flood does not reach the interrupt";
    EXPECT_EQ(rejected, 200 * kTicks) << "every other node's frame dropped by the filter, none of ours";
    EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(d.last().faults, 0u);
    char x[128];
    std::snprintf(x, sizeof x, "phase=flood_other_nodes differing_ticks=%zu filtered=%d", differ, (int)rejected);
    d.result("bus_flood", -1, x, at);

    const size_t own = d.now();
    // The flood's frames are on the bus before the host's KEEPALIVE each time (the worst order).
    d.run(300, false, [] {
        for (int i = 0; i < 40; ++i) {
            const hal_can_frame_t f = simple(CAN_CMD_GET_STATUS);
            host_hal_can_inject(&f);
        }
        if ((host_hal_ticks() % 10) == 0) {
            const hal_can_frame_t k = simple(CAN_CMD_KEEPALIVE);
            host_hal_can_inject(&k);
        }
    });
    const long r = d.react(own);
    // The receive queue (1024 frames) fills at 40 - 16 = 24 frames per tick: within 43 ticks; from
    // then on the flood takes the 16 slots a poll frees before the KEEPALIVE comes. The last
    // KEEPALIVE that got in is served at most 1024 / 16 = 64 ticks after it was queued; the stop
    // starts host_timeout_ticks + 2 = 52 ticks after that at the latest, and ends in FAULT within
    // 68 more (the host-lost scenario's bound): FAULT by 43 + 64 + 52 + 68 = 227 ticks.
    const long k_fault = d.first(own, [](const Tick &t) { return t.st.state == SERVO_STATE_FAULT; });
    EXPECT_LE(k_fault - (long)own, 43 + 64 + fault_host_timeout_ticks() + 2 + 68);
    std::snprintf(x, sizeof x, "phase=flood_own_node ticks_to_fault=%ld rejected=%d", k_fault - (long)own,
                  (int)(host_hal_can_rejected() - rejected));
    d.result("bus_flood", r, x, at);
    EXPECT_GE(r, 0);
    EXPECT_GE(k_fault, 0);
    d.expect_disabled_in_fault(SERVO_FAULT_HOST_LOST);
    EXPECT_LE(d.max_abs_u(at), kUmoveV);
    EXPECT_LE(d.max_step(at), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// Bus-off while tracking: the controller leaves the bus, so nothing arrives (no KEEPALIVE) for
// 1.5 s. The heartbeat's BUS_OFF flag latches; the host watchdog starts the quick stop
// host_timeout_ticks + 1 (+1) ticks after the last feed, and the stop ends in FAULT HOST_LOST
// (the path's velocity is at most 31.4 mm/s: fewer than the 68 ticks of the host-lost scenario).
// The flag stays latched after the bus comes back (since boot).
TEST_P(FaultP, BusOff)
{
    ASSERT_NO_FATAL_FAILURE(d.track());
    while ((host_hal_ticks() % 10) != 1) {
        d.run(1);
    }
    const size_t at = d.now();
    host_hal_set_bus_off(true);
    d.run(150, false);
    const long r = d.react(at);
    const long k_fault = d.first(at, [](const Tick &t) { return t.st.state == SERVO_STATE_FAULT; });
    const uint16_t flags_off = d.last_hb_flags();
    host_hal_set_bus_off(false);
    d.run(30);
    char x[128];
    std::snprintf(x, sizeof x, "ticks_to_fault=%ld hb_flags=0x%02x", k_fault - (long)at, (unsigned)flags_off);
    d.result("bus_off", r, x);
    EXPECT_NE(flags_off & SERVO_FLAG_BUS_OFF, 0u);
    EXPECT_NE(d.last_hb_flags() & SERVO_FLAG_BUS_OFF, 0u) << "latched since boot";
    EXPECT_GE(r, fault_host_timeout_ticks() + 1);
    EXPECT_LE(r, fault_host_timeout_ticks() + 2);
    ASSERT_GE(k_fault, 0);
    EXPECT_LE(k_fault - (long)at - r, (long)(kVmax / kAmax / kTs) + 5 + 11 + 2);
    d.expect_disabled_in_fault(SERVO_FAULT_HOST_LOST);
    EXPECT_LE(d.max_abs_u(), kUmoveV);
    EXPECT_LE(d.max_step(), kUmoveV);
    EXPECT_FALSE(d.nonfinite_);
}

// ---------------------------------------------------------------------------------------------
// Power loss during SAVE at every word. Block A saved (rho 0.7), then B (rho 0.6) saved with the
// power cut after k of its n words (k = 0..n; the write erases its range first, as flash does),
// the drive rebooted on the same NVM. Required: for k < n the SAVE is not acknowledged and the
// drive boots on A whole; k = n boots on B; never a mixture, never defaults, never a PARAM_CRC
// fault (a valid older bank exists), state DISABLED, amplifier off. Twice: B into bank 1 with A in
// bank 0, and (after A, B both saved) C into bank 0, the older, with B in bank 1 to survive.
// The NVM does not depend on the plant: paper only.
TEST_F(FaultPaper, PowerLossDuringSaveAtEveryWord)
{
    const int32_t n = 4 + 2 * params_count() + 2; // nvm_block.h: header 4, 2 words per value, CRC 2
    const int32_t rho_i = param_index("rho");
    int wrong = 0, cuts = 0;
    float umax = 0.0f, step = 0.0f;
    for (int round = 0; round < 2; ++round) {
        for (int32_t k = 0; k <= n; ++k) {
            SCOPED_TRACE(testing::Message() << "round " << round << " cut after " << k << " of " << n);
            host_hal_nvm_power_restore();
            ASSERT_NO_FATAL_FAILURE(d.boot(true));
            ASSERT_EQ(d.send(set_param_f((uint16_t)rho_i, 0.7f)), SERVO_OK);
            ASSERT_EQ(d.send(simple(CAN_CMD_SAVE)), SERVO_OK);
            float survivor = 0.7f;
            if (round == 1) {
                ASSERT_EQ(d.send(set_param_f((uint16_t)rho_i, 0.6f)), SERVO_OK);
                ASSERT_EQ(d.send(simple(CAN_CMD_SAVE)), SERVO_OK);
                survivor = 0.6f;
            }
            const float next = (round == 0) ? 0.6f : 0.5f;
            ASSERT_EQ(d.send(set_param_f((uint16_t)rho_i, next)), SERVO_OK);
            host_hal_nvm_cut_after(k);
            const int reply = d.send(simple(CAN_CMD_SAVE));
            // Reboot: power back, the same NVM.
            host_hal_nvm_power_restore();
            ASSERT_NO_FATAL_FAILURE(d.boot(false));
            const float want = (k < n) ? survivor : next;
            const float got = servo_get_params()->rho;
            cuts += 1;
            wrong += (got != want) ? 1 : 0;
            EXPECT_EQ(reply, (k < n) ? SERVO_E_NVM : SERVO_OK);
            EXPECT_EQ(got, want);
            EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
            EXPECT_EQ(d.last().faults, 0u);
            EXPECT_EQ(d.last_hb_flags() & SERVO_FLAG_DEFAULTS, 0u) << "not the defaults";
            EXPECT_FALSE(host_hal_enabled());
            // Disabled throughout (the interrupt writes 0 V while disabled): no step at all.
            EXPECT_EQ(d.max_abs_u(), 0.0f);
            EXPECT_EQ(d.max_step(), 0.0f);
            umax = std::max(umax, d.max_abs_u());
            step = std::max(step, d.max_step());
        }
    }
    std::printf("FAULT-RESULT power_loss_save paper state=%s faults=0x%03x enabled=%d max_u_V=%.4f "
                "max_step_V=%.4f react_ticks=-1 cuts=%d wrong_block=%d words=%d\n",
                state_name(d.last().state), (unsigned)d.last().faults, host_hal_enabled() ? 1 : 0, umax, step, cuts,
                wrong, (int)n);
    // After the cut the drive works: enable and hold.
    EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    d.run(20);
    EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
}

// Power-on with a corrupt parameter block. (a) One bank only, one bit flipped in each word in turn
// (header, values, CRC): defaults loaded, PARAM_CRC latched, FAULT at boot with the amplifier never
// on; ENABLE refused (state); CLEAR_FAULTS -> DISABLED; ENABLE -> HOLD on the defaults.
// (b) A value out of range under a correct CRC (rho = 2, the block re-sealed): the same.
// (c) Both banks written, the newer corrupt: the older loads, no fault.
// (d) The first SAVE of a drive cut half-way: the only bank is partly erased: PARAM_CRC, defaults.
TEST_F(FaultPaper, PowerOnWithCorruptParameterBlock)
{
    const int32_t n = 4 + 2 * params_count() + 2;
    const int32_t rho_i = param_index("rho");
    auto save = [&](float rho) {
        ASSERT_EQ(d.send(set_param_f((uint16_t)rho_i, rho)), SERVO_OK);
        ASSERT_EQ(d.send(simple(CAN_CMD_SAVE)), SERVO_OK);
    };
    servo_params_t defaults{};
    params_defaults(&defaults);
    int boots = 0, bad = 0;
    auto expect_boot_fault = [&](const char *what) {
        boots += 1;
        const bool ok = d.last().state == SERVO_STATE_FAULT && d.last().faults == SERVO_FAULT_PARAM_CRC &&
                        servo_get_params()->rho == defaults.rho && !host_hal_enabled();
        bad += ok ? 0 : 1;
        EXPECT_EQ(d.last().state, SERVO_STATE_FAULT) << what;
        EXPECT_EQ(d.last().faults, SERVO_FAULT_PARAM_CRC) << what;
        EXPECT_EQ(servo_get_params()->rho, defaults.rho) << what << ": defaults";
        EXPECT_NE(d.last_hb_flags() & SERVO_FLAG_DEFAULTS, 0u) << what;
        for (const auto &t : d.trace_) {
            EXPECT_FALSE(t.en) << what << ": amplifier never on";
        }
        // Never enabled, so the interrupt wrote 0 V every tick: no command, no step.
        EXPECT_EQ(d.max_abs_u(), 0.0f) << what;
        EXPECT_EQ(d.max_step(), 0.0f) << what;
    };
    // (a)
    for (int32_t w = 0; w < n; ++w) {
        SCOPED_TRACE(testing::Message() << "bit flip in word " << w);
        host_hal_nvm_power_restore();
        ASSERT_NO_FATAL_FAILURE(d.boot(true));
        save(0.7f);
        host_hal_nvm_corrupt(w, (uint16_t)(1u << (w % 16)));
        ASSERT_NO_FATAL_FAILURE(d.boot(false));
        expect_boot_fault("bit flip");
        if (w == 0) {
            EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_E_STATE);
            EXPECT_EQ(d.send(simple(CAN_CMD_CLEAR_FAULTS)), SERVO_OK);
            EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
            EXPECT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
            d.run(20);
            EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
        }
    }
    // (b) rho = 2.0 written with a correct CRC.
    {
        ASSERT_NO_FATAL_FAILURE(d.boot(true));
        save(0.7f);
        std::vector<uint16_t> words((size_t)n);
        for (int32_t i = 0; i < n; ++i) {
            words[(size_t)i] = host_hal_nvm_word(i);
        }
        uint32_t bits;
        const float two = 2.0f;
        std::memcpy(&bits, &two, sizeof bits);
        const int32_t at = 4 + 2 * rho_i;
        host_hal_nvm_corrupt(at, (uint16_t)(words[(size_t)at] ^ (bits & 0xFFFFu)));
        host_hal_nvm_corrupt(at + 1, (uint16_t)(words[(size_t)at + 1] ^ (bits >> 16)));
        words[(size_t)at] = (uint16_t)(bits & 0xFFFFu);
        words[(size_t)at + 1] = (uint16_t)(bits >> 16);
        const uint32_t crc = nvm_block_crc32(words.data(), n - 2);
        host_hal_nvm_corrupt(n - 2, (uint16_t)(words[(size_t)n - 2] ^ (crc & 0xFFFFu)));
        host_hal_nvm_corrupt(n - 1, (uint16_t)(words[(size_t)n - 1] ^ (crc >> 16)));
        ASSERT_NO_FATAL_FAILURE(d.boot(false));
        expect_boot_fault("rho = 2 under a valid CRC");
    }
    // (c) both banks, the newer (bank 1) corrupt.
    {
        ASSERT_NO_FATAL_FAILURE(d.boot(true));
        save(0.7f);
        save(0.6f);
        host_hal_nvm_corrupt(NVM_BLOCK_BANK1_OFFSET + 10, 0x0100u);
        ASSERT_NO_FATAL_FAILURE(d.boot(false));
        EXPECT_EQ(d.last().state, SERVO_STATE_DISABLED);
        EXPECT_EQ(d.last().faults, 0u);
        EXPECT_EQ(servo_get_params()->rho, 0.7f) << "the older bank";
    }
    // (d) the first SAVE cut half-way.
    {
        host_hal_nvm_power_restore();
        ASSERT_NO_FATAL_FAILURE(d.boot(true));
        ASSERT_EQ(d.send(set_param_f((uint16_t)rho_i, 0.7f)), SERVO_OK);
        host_hal_nvm_cut_after(n / 2);
        EXPECT_EQ(d.send(simple(CAN_CMD_SAVE)), SERVO_E_NVM);
        host_hal_nvm_power_restore();
        ASSERT_NO_FATAL_FAILURE(d.boot(false));
        expect_boot_fault("first SAVE cut");
    }
    std::printf("FAULT-RESULT boot_corrupt_params paper state=%s faults=0x%03x enabled=%d max_u_V=%.4f "
                "max_step_V=%.4f react_ticks=0 corrupt_boots=%d wrong=%d\n",
                state_name(d.last().state), (unsigned)d.last().faults, host_hal_enabled() ? 1 : 0, d.max_abs_u(),
                d.max_step(), boots, bad);
}

INSTANTIATE_TEST_SUITE_P(Plants, FaultP, ::testing::Values("paper", "pmslm"),
                         [](const ::testing::TestParamInfo<const char *> &i) { return std::string(i.param); });

} // namespace
