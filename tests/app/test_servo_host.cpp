// SPDX-License-Identifier: MIT
// The drive application on the simulated PMSLM (the paper's identified model) through the host
// board: positioning, bumpless switches at full speed, SMRC engagement, the band monitor, the
// disturbance meter on the paper's xi, and the host-loss stop while moving.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "app_test_util.h"

extern "C" {
#include "board_host/host_hal.h"
#include "sim/disturbance.h"
#include "sim/plants.h"
}

using namespace apptest;

namespace {

double paper_xi(int32_t k, void *) { return dist_paper_xi(k, 400); }

struct Tick {
    servo_status_t st;
    float u;
};

class ServoHost : public ::testing::Test {
protected:
    void boot(double mm_per_count = 0.005)
    {
        ASSERT_EQ(sim_plant_open("paper", &plant_), 0);
        host_hal_nvm_erase();
        host_hal_reset(&plant_, 0.0, mm_per_count, 100);
        servo_init();
        run(1);
        if (mm_per_count != 0.005) {
            // A fine scale needs a travel that fits 2^24 counts (params_check): +-80 mm at 10 nm.
            ASSERT_EQ(reason(set_param_f((uint16_t)param_index("pos_min_mm"), -80.0f)), SERVO_OK);
            ASSERT_EQ(reason(set_param_f((uint16_t)param_index("pos_max_mm"), 80.0f)), SERVO_OK);
            ASSERT_EQ(reason(set_param_f((uint16_t)param_index("enc_mm_per_count"), (float)mm_per_count)), SERVO_OK);
        }
    }

    void SetUp() override { boot(); }

    /** Ticks as a host would run them: a KEEPALIVE every 10 ticks unless silent. */
    void run(int n, bool keepalive = true)
    {
        for (int i = 0; i < n; ++i) {
            if (keepalive && (host_hal_ticks() % 10) == 0) {
                const hal_can_frame_t k = simple(CAN_CMD_KEEPALIVE);
                host_hal_can_inject(&k);
            }
            servo_isr();
            trace_.push_back({status(), host_hal_command_v()});
            host_hal_step_plant();
            servo_poll();
            hal_can_frame_t f;
            while (host_hal_can_take(&f)) {
                tx_.push_back(f);
            }
        }
    }

    int reason(const hal_can_frame_t &f)
    {
        const size_t mark = tx_.size();
        host_hal_can_inject(&f);
        run(3);
        const auto r = replies(std::vector<hal_can_frame_t>(tx_.begin() + (long)mark, tx_.end()));
        EXPECT_EQ(r.size(), 1u);
        return r.empty() ? -1 : r[0].reason;
    }

    /** Largest |u[k] - u[k-1]| over trace ticks [from, to). */
    float max_du(size_t from, size_t to) const
    {
        float m = 0.0f;
        for (size_t k = std::max<size_t>(from, 1); k < to && k < trace_.size(); ++k) {
            m = std::max(m, std::fabs(trace_[k].u - trace_[k - 1].u));
        }
        return m;
    }

    float ref_velocity(size_t k) const { return (trace_[k].st.ref_mm - trace_[k - 1].st.ref_mm) / 0.01f; }

    plant_t plant_{};
    std::vector<Tick> trace_;
    std::vector<hal_can_frame_t> tx_;
};

TEST_F(ServoHost, PositioningFollowsAnSCurveWithinItsLimitsAndSettlesOnTarget)
{
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    const size_t start = trace_.size();
    ASSERT_EQ(reason(move_to(40.0f)), SERVO_OK);
    run(300);
    float v_max = 0.0f, a_max = 0.0f, e_max = 0.0f;
    for (size_t k = start + 2; k < trace_.size(); ++k) {
        v_max = std::max(v_max, std::fabs(ref_velocity(k)));
        a_max = std::max(a_max, std::fabs(ref_velocity(k) - ref_velocity(k - 1)) / 0.01f);
        e_max = std::max(e_max, std::fabs(trace_[k].st.err_mm));
    }
    std::printf("positioning 0 -> 40 mm: v_max %.2f mm/s, a_max %.1f mm/s^2, |e| max %.4f mm, final y %.4f mm\n",
                v_max, a_max, e_max, host_hal_position_mm());
    EXPECT_LE(v_max, 100.0f * 1.001f);
    // The final inner step lands exactly on the target; averaged over the S-curve it adds < 3 %.
    EXPECT_LE(a_max, 200.0f * 1.03f);
    EXPECT_NEAR(host_hal_position_mm(), 40.0, 0.005);
    EXPECT_LT(e_max, 0.05f);
    EXPECT_EQ(trace_.back().st.state, SERVO_STATE_POSITIONING);
    EXPECT_NE(trace_.back().st.flags & SERVO_FLAG_MOVE_DONE, 0u);
}

// The switch at full speed: the command step at the switch is measured against the largest
// tick-to-tick change of the command while cruising before it.
TEST_F(ServoHost, SwitchBetweenPositioningAndTrackingAtFullSpeedIsBumpless)
{
    ASSERT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
    ASSERT_EQ(reason(set_offset(100.0f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    run(400); // a full period of HOLD history: unused, the SMRC waits for a period on the path
    ASSERT_EQ(reason(move_to(190.0f)), SERVO_OK);
    run(100); // accelerated (0.5 s) and cruising at 100 mm/s
    ASSERT_NEAR(ref_velocity(trace_.size() - 1), 100.0f, 0.01f);
    const size_t cruise = trace_.size() - 40;
    const float du_cruise = max_du(cruise, trace_.size());
    const hal_can_frame_t to_trk = set_mode(SERVO_STATE_TRACKING);
    host_hal_can_inject(&to_trk);
    const size_t sw = trace_.size();
    run(20);
    // The switch tick is the first in TRACKING.
    size_t k_sw = sw;
    while (k_sw < trace_.size() && trace_[k_sw].st.state != SERVO_STATE_TRACKING) {
        ++k_sw;
    }
    ASSERT_LT(k_sw, trace_.size());
    const float step_to_trk = max_du(k_sw, k_sw + 3);
    EXPECT_EQ(trace_[k_sw].st.flags & SERVO_FLAG_SMRC, 0u) << "the SMRC waits for a period on the path";
    const float a_sw = (trace_[k_sw].st.ref_mm - 2.0f * trace_[k_sw - 1].st.ref_mm + trace_[k_sw - 2].st.ref_mm) / 1e-4f;
    EXPECT_LE(std::fabs(a_sw), 200.0f * 1.03f) << "the approach starts from the reference's own state";
    run(800);
    // Back to positioning at the tracking reference's fastest point (phase 0 of the sine).
    size_t k = trace_.size() - 1;
    const float v_trk = ref_velocity(k);
    const hal_can_frame_t to_pos = move_to(60.0f);
    host_hal_can_inject(&to_pos);
    const size_t sw2 = trace_.size();
    run(20);
    size_t k_sw2 = sw2;
    while (k_sw2 < trace_.size() && trace_[k_sw2].st.state != SERVO_STATE_POSITIONING) {
        ++k_sw2;
    }
    ASSERT_LT(k_sw2, trace_.size());
    const float du_trk = max_du(k_sw2 - 40, k_sw2);
    const float step_to_pos = max_du(k_sw2, k_sw2 + 3);
    std::printf("switch POSITIONING -> TRACKING at %.1f mm/s: |du| %.4f V (cruise |du| max %.4f V, u %.3f V)\n",
                ref_velocity(k_sw - 1), step_to_trk, du_cruise, trace_[k_sw].u);
    std::printf("switch TRACKING -> POSITIONING at %.1f mm/s: |du| %.4f V (tracking |du| max %.4f V)\n", v_trk,
                step_to_pos, du_trk);
    EXPECT_LT(step_to_trk, 0.05f);
    EXPECT_LT(step_to_pos, 0.05f);
    run(500);
    EXPECT_NEAR(host_hal_position_mm(), 60.0, 0.005);
}

TEST_F(ServoHost, SmrcEngagesAfterOnePeriodAndRejectsTheRepeatingDisturbance)
{
    host_hal_set_disturbance(+[](int32_t k, void *) { return 2.0 * std::sin(2.0 * M_PI * k / 400.0); }, nullptr);
    ASSERT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    const size_t t0 = trace_.size();
    run(400 * 6);
    float e_first = 0.0f, e_last = 0.0f;
    for (size_t k = t0 + 10; k < t0 + 400; ++k) {
        e_first = std::max(e_first, std::fabs(trace_[k].st.err_mm));
    }
    for (size_t k = trace_.size() - 400; k < trace_.size(); ++k) {
        e_last = std::max(e_last, std::fabs(trace_[k].st.err_mm));
        EXPECT_EQ(trace_[k].st.lag, 400);
    }
    std::printf("tracking 20 mm at 0.25 Hz, w = 2 sin: |e| max first period %.4f mm (SMC), sixth %.4f mm (SMRC)\n",
                e_first, e_last);
    EXPECT_LT(e_last, 0.01f) << "within two encoder counts";
    EXPECT_LT(e_last, e_first / 4.0f);
}

// The paper's xi: under lag N its sine part cancels and its alternating part doubles, so
// d - d* spans [-0.2, 0.2]: measured Delta = 0.2, midpoint 0. The measurement error is the
// quantisation of the terms of s[k+1] - target: about 0.011 mm with the 5 um scale (see the
// README), 500 times less (2.2e-5 mm, under the 1e-4 asserted) with a 10 nm scale.
TEST_F(ServoHost, DisturbanceMeterMeasuresThePapersDeltaAndMidpoint)
{
    for (const double res : {1e-5, 0.005}) {
        trace_.clear();
        boot(res);
        host_hal_set_disturbance(paper_xi, nullptr);
        ASSERT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
        ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
        ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
        run(400 * 5);
        const servo_status_t st = trace_.back().st;
        const float tol = (res < 1e-4) ? 1e-4f : 0.012f;
        std::printf("meter, encoder %.0e mm: Delta %.5f mm, midpoint %.5f mm (lag %d, %u results)\n", res,
                    st.meter_delta_mm, st.meter_mid_mm, st.meter_lag, st.meter_seq);
        EXPECT_EQ(st.meter_lag, 400);
        EXPECT_NEAR(st.meter_delta_mm, 0.2f, tol);
        EXPECT_NEAR(st.meter_mid_mm, 0.0f, tol);
        EXPECT_EQ(st.flags & SERVO_FLAG_BAND, 0u) << "Delta = 0.2 as configured: |s| stays in the band";
    }
}

TEST_F(ServoHost, RecentringMovesDstarOntoTheMeasuredMidpoint)
{
    boot(1e-5);
    host_hal_set_disturbance(paper_xi, nullptr);
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("dstar_mm"), 0.05f)), SERVO_OK);
    ASSERT_EQ(reason(set_param_i((uint16_t)param_index("meter_recentre"), 1)), SERVO_OK);
    ASSERT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    run(400 * 6);
    std::printf("re-centred d*: %.5f mm (from 0.05)\n", servo_get_params()->dstar_mm);
    EXPECT_NEAR(servo_get_params()->dstar_mm, 0.0f, 1e-3f);
}

TEST_F(ServoHost, BandFlagRisesWhenTheDisturbanceExceedsTheConfiguredDelta)
{
    host_hal_set_disturbance(paper_xi, nullptr);
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("big_delta_mm"), 0.01f)), SERVO_OK);
    ASSERT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    run(400 * 3);
    const servo_status_t st = trace_.back().st;
    std::printf("band with Delta = 0.01: %.4f mm; band events %u\n", st.band_mm, st.band_events);
    EXPECT_GT(st.band_events, 0u);
}

TEST_F(ServoHost, HostLostWhileMovingDeceleratesThenDisables)
{
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(move_to(190.0f)), SERVO_OK);
    run(80);
    const size_t silent = trace_.size();
    const double y0 = host_hal_position_mm();
    run(150, false);
    size_t k_stop = silent;
    while (k_stop < trace_.size() && trace_[k_stop].st.state != SERVO_STATE_STOPPING) {
        ++k_stop;
    }
    ASSERT_LT(k_stop, trace_.size());
    float a_max = 0.0f;
    size_t k_fault = k_stop;
    while (k_fault < trace_.size() && trace_[k_fault].st.state == SERVO_STATE_STOPPING) {
        if (k_fault > k_stop + 1) {
            a_max = std::max(a_max, std::fabs(ref_velocity(k_fault) - ref_velocity(k_fault - 1)) / 0.01f);
        }
        ++k_fault;
    }
    ASSERT_LT(k_fault, trace_.size());
    EXPECT_EQ(trace_[k_fault].st.state, SERVO_STATE_FAULT);
    EXPECT_EQ(trace_[k_fault].st.faults, SERVO_FAULT_HOST_LOST);
    EXPECT_FALSE(host_hal_enabled());
    std::printf("host lost at 100 mm/s: stopping after %zu ticks of silence, %zu ticks to rest, decel max %.1f mm/s^2, "
                "travel %.2f mm\n",
                k_stop - silent, k_fault - k_stop, a_max, host_hal_position_mm() - y0);
    EXPECT_LE(a_max, 200.0f * 1.01f);
    EXPECT_NEAR(ref_velocity(k_fault - 1), 0.0f, 1e-3f);
}

TEST_F(ServoHost, CommandIsClampedAndTheHistoryDoesNotWindUp)
{
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("cmd_limit_v"), 0.5f)), SERVO_OK);
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("follow_err_max_mm"), 100.0f)), SERVO_OK);
    ASSERT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    run(400 * 2); // 20 mm at 0.25 Hz needs about 0.5 V: saturated part of each period
    float u_max = 0.0f;
    for (const auto &t : trace_) {
        u_max = std::max(u_max, std::fabs(t.u));
    }
    EXPECT_LE(u_max, 0.5f);
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("cmd_limit_v"), 10.0f)), SERVO_OK);
    const size_t released = trace_.size();
    run(400 * 3);
    // The first period after the release reads the rings' clamped history: had they recorded
    // the unclamped request, u[k-N] would carry the wound-up demand into it (mm of error).
    float e_first = 0.0f;
    for (size_t k = released; k < released + 400; ++k) {
        e_first = std::max(e_first, std::fabs(trace_[k].st.err_mm));
    }
    std::printf("after saturation at 0.5 V: |e| max in the first period after release %.4f mm\n", e_first);
    EXPECT_LT(e_first, 0.1f);
    float e_last = 0.0f;
    for (size_t k = trace_.size() - 400; k < trace_.size(); ++k) {
        e_last = std::max(e_last, std::fabs(trace_[k].st.err_mm));
    }
    std::printf("after saturation at 0.5 V: |e| max in the last period %.4f mm\n", e_last);
    EXPECT_LT(e_last, 0.01f);
}

// Anti-windup in POSITIONING: a move under a 0.3 V clamp (slower than the profile) still ends on
// the target, because the SMC's ring holds the applied command, not the request.
TEST_F(ServoHost, MoveUnderAClampEndsOnTheTarget)
{
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("cmd_limit_v"), 0.3f)), SERVO_OK);
    ASSERT_EQ(reason(set_param_f((uint16_t)param_index("follow_err_max_mm"), 100.0f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(move_to(60.0f)), SERVO_OK);
    run(2000);
    float u_max = 0.0f;
    for (const auto &t : trace_) {
        u_max = std::max(u_max, std::fabs(t.u));
    }
    std::printf("move to 60 mm under a 0.3 V clamp: final %.4f mm, |u| max %.3f V\n", host_hal_position_mm(), u_max);
    EXPECT_LE(u_max, 0.3f);
    EXPECT_NEAR(host_hal_position_mm(), 60.0, 0.005) << "within one count";
}

// Issue 12: 0.3 Hz at 100 Hz is N = 333.33 ticks; the drive takes N = 333 + 85/256 (1/256 tick)
// and runs both the path and the law's interpolated period read on it. A disturbance of exactly
// that period is learned like a whole-period one: lag N engages after N + 2 samples on the path
// (N + 1 + the interpolation's extra sample) and the last period's error is within two counts.
TEST_F(ServoHost, FractionalPeriodTrackingLearnsADisturbanceOfThatPeriod)
{
    static const double kN = 333.0 + 85.0 / 256.0;
    host_hal_set_disturbance(+[](int32_t k, void *) { return 2.0 * std::sin(2.0 * M_PI * k / kN); }, nullptr);
    ASSERT_EQ(reason(set_tracking(20.0f, 0.3f)), SERVO_OK);
    ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
    const size_t t0 = trace_.size();
    run(334 * 7);
    // On the path, r = offset + sigma A cos(2 pi j / N): the path's extremes are +-20 mm and its
    // sampled peak velocity 2 A sin(pi/N)/Ts = 37.70 mm/s (within a float ulp of the sine).
    size_t on_path = t0;
    while (on_path < trace_.size() && trace_[on_path].st.ref_mm != 20.0f) {
        ++on_path; // the approach from 0 ends on the crest (ties go to the crest)
    }
    ASSERT_LT(on_path, trace_.size());
    float r_max = -1e9f, r_min = 1e9f, v_max = 0.0f;
    for (size_t k = on_path + 1; k < trace_.size(); ++k) {
        r_max = std::max(r_max, trace_[k].st.ref_mm);
        r_min = std::min(r_min, trace_[k].st.ref_mm);
        v_max = std::max(v_max, std::fabs(ref_velocity(k)));
    }
    EXPECT_NEAR(r_max, 20.0f, 1e-4f);
    EXPECT_NEAR(r_min, -20.0f, 1e-3f); // the trough falls between ticks: A (1 - cos(pi/(2 N)))
    EXPECT_NEAR(v_max, 2.0 * 20.0 * std::sin(M_PI / kN) / 0.01, 0.01);
    float e_first = 0.0f, e_last = 0.0f;
    for (size_t k = t0 + 10; k < t0 + 333; ++k) {
        e_first = std::max(e_first, std::fabs(trace_[k].st.err_mm));
    }
    for (size_t k = trace_.size() - 334; k < trace_.size(); ++k) {
        e_last = std::max(e_last, std::fabs(trace_[k].st.err_mm));
        EXPECT_EQ(trace_[k].st.lag, 333);
    }
    std::printf("tracking 20 mm at 0.3 Hz (N = 333 + 85/256), w = 2 sin of that period: |e| max first period "
                "%.4f mm (SMC), seventh %.4f mm (SMRC, interpolated)\n", e_first, e_last);
    EXPECT_LT(e_last, 0.01f) << "within two encoder counts";
    EXPECT_LT(e_last, e_first / 4.0f);
}

// q_filter over CAN: accepted in HOLD (it clears the period memory), refused while TRACKING with
// nothing changed, and the filtered law still learns: lag N engages M = 4 ticks later than with
// the paper's read (its ring is N + 1 + M samples) and the last period's error on the paper plant's
// 2 sin stays within two counts.
TEST_F(ServoHost, QFilterIsARunTimeParameterRefusedWhileTracking)
{
    const uint16_t q = (uint16_t)param_index("q_filter");
    struct Outcome {
        size_t engage; // ticks from SET_MODE 3 to the first lag-N tick
        float e_last;  // |e| max over the sixth period
    };
    const auto track = [&](int32_t qf) {
        trace_.clear();
        boot();
        host_hal_set_disturbance(+[](int32_t k, void *) { return 2.0 * std::sin(2.0 * M_PI * k / 400.0); },
                                 nullptr);
        EXPECT_EQ(reason(set_tracking(20.0f, 0.25f)), SERVO_OK);
        EXPECT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
        EXPECT_EQ(reason(set_param_i(q, 5)), SERVO_E_RANGE) << "0..4";
        EXPECT_EQ(reason(set_param_i(q, qf)), SERVO_OK);
        const hal_can_frame_t go = set_mode(SERVO_STATE_TRACKING);
        host_hal_can_inject(&go);
        const size_t t0 = trace_.size();
        run(3);
        // A change is refused; the value already set is no change (accepted, nothing happens).
        EXPECT_EQ(reason(set_param_i(q, (qf == SMRC_Q_OFF) ? SMRC_Q_FIR3 : SMRC_Q_OFF)), SERVO_E_STATE);
        EXPECT_EQ(reason(set_param_i(q, qf)), SERVO_OK);
        run(400 * 6);
        Outcome o{0, 0.0f};
        for (size_t k = t0; k < trace_.size() && o.engage == 0; ++k) {
            o.engage = (trace_[k].st.lag == 400) ? k - t0 : 0;
        }
        for (size_t k = trace_.size() - 400; k < trace_.size(); ++k) {
            o.e_last = std::max(o.e_last, std::fabs(trace_[k].st.err_mm));
        }
        EXPECT_EQ(trace_.back().st.state, SERVO_STATE_TRACKING);
        return o;
    };
    const Outcome off = track(SMRC_Q_OFF);
    const Outcome fir9 = track(SMRC_Q_FIR9);
    std::printf("q_filter off: lag N %zu ticks after SET_MODE 3, |e| max sixth period %.4f mm; fir9: %zu, %.4f mm\n",
                off.engage, off.e_last, fir9.engage, fir9.e_last);
    EXPECT_GT(off.engage, 400u);
    EXPECT_EQ(fir9.engage, off.engage + 4u) << "ring of N + 1 + M samples on the path";
    EXPECT_LT(fir9.e_last, 0.01f) << "within two encoder counts";
    EXPECT_LT(off.e_last, 0.01f);
    // Back in POSITIONING the parameter may change again.
    ASSERT_EQ(reason(move_to(0.0f)), SERVO_OK);
    run(2);
    ASSERT_EQ(trace_.back().st.state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(reason(set_param_i(q, SMRC_Q_OFF)), SERVO_OK);
}

} // namespace
