// SPDX-License-Identifier: MIT
// The fault-injection campaign's harness: the real firmware (servo_init / servo_isr / servo_poll,
// the SERVO_APP_FAULT_INJECTION build) on the host board against a simulated plant, in simulated
// time, driven over CAN as a host would; every tick recorded. Deterministic: no wall clock, no
// random numbers (the plants' noise is off by default).
#ifndef FAULT_HARNESS_H
#define FAULT_HARNESS_H

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "../app/app_test_util.h"

extern "C" {
#include "board_host/host_hal.h"
#include "fault_isr_access.h"
#include "servo/app/servo_fault.h"
#include "sim/plants.h"
}

namespace fault {

using namespace apptest;

// ---- The numbers every bound below is derived from (the defaults of k_params, params.c) ----
constexpr float kTs = 0.01f;         // s: the host board's nominal 100 Hz (ctrl_rate_hz = 0)
constexpr float kClampV = 10.0f;     // cmd_limit_v
constexpr float kVmax = 100.0f;      // move_v_max_mm_s
constexpr float kAmax = 200.0f;      // move_a_max_mm_s2
constexpr float kB1 = 0.5099f;       // b1, mm/V: the law's model (the paper's identification)
constexpr float kB2 = 0.1952f;       // b2, mm/V
constexpr float kDelta = 0.2f;       // big_delta_mm: the disturbance bound |d[k]| <= Delta the law is designed for
constexpr float kFollowMaxMm = 5.0f; // follow_err_max_mm
constexpr float kMmPerCount = 0.005f;

// Static gain of each plant in mm of travel per volt per tick at constant velocity:
//  paper: the ARX model itself; with a1 + a2 = -1 the increment dy[k] = y[k] - y[k-1] obeys
//         dy[k+1] = a2 dy[k] + (b1 + b2) u, so at constant u dy = (b1 + b2) u / (1 - a2)
//         = 0.7051 u / 1.1301 = 0.6239 mm/V per tick;
//  pmslm: velocity mode, 62.4 mm/s per V (pmslm_params_default) x Ts = 0.624 mm/V per tick.
// Both are 0.624 to 3 digits; the smaller is used so that the command bound is the larger.
constexpr float kGainMmPerVTick = 0.6239f;

constexpr float kA2 = -0.1301f;      // a2 of the law's model

// The largest ordinary tick-to-tick command step of the law while it follows a reference within
// the move limits with the disturbance inside its design bound. Law (18) with N = 1 (c2 = 1):
//   u[k] - u[k-1] = ( X[k] - b2 (u[k-1] - u[k-2]) ) / b1,
//   X[k] = T(s[k]) - c1 e2[k] + r[k+1] - y[k] + a1 dy[k] + a2 dy[k-1].
// In the band |s| <= Delta_QSM <= Delta: |T(s)| <= Delta, and |e2| <= |s| / (1 - |c1|) = 2 Delta so
// |c1 e2| <= Delta; the rest of X is the model's one-step prediction of the reference's change,
// which at the profile's acceleration limit is a_max Ts^2 (1 - a2), plus the disturbance the law
// cancels, |d| <= Delta. So |X| <= a_max Ts^2 (1 - a2) + 3 Delta, and the recursion in the step
// (|b2 / b1| = 0.383 < 1) multiplies by at most 1 / (1 - b2 / b1):
//   |du| <= (a_max Ts^2 (1 - a2) + 3 Delta) / (b1 - b2) = (0.0226 + 0.6) / 0.3147 = 1.979 V.
constexpr float kStepOrdV = (kAmax * kTs * kTs * (1.0f - kA2) + 3.0f * kDelta) / (kB1 - kB2);

// The largest command while following a move within the limits: the feed-forward that holds
// v_max (v_max Ts / gain = 1.603 V) plus at most one more ordinary step's worth of correction
// (kStepOrdV): 3.582 V. A reaction that switches the amplifier off steps the command from at most
// this to 0, so it is also the bound of the largest step of such a scenario.
constexpr float kUmoveV = kVmax * kTs / kGainMmPerVTick + kStepOrdV;

// A bumpless switch keeps the reference's position and velocity; only its acceleration may change,
// by at most 2 a_max in one tick (from +a_max to -a_max): X above then differs from the ordinary by
// 2 a_max Ts^2 (1 - a2), adding at most 2 a_max Ts^2 (1 - a2) / (b1 - b2) = 0.1436 V to the step.
constexpr float kSwitchExtraV = 2.0f * kAmax * kTs * kTs * (1.0f - kA2) / (kB1 - kB2);

struct Tick {
    servo_status_t st;
    float u;       // command at the HAL after the interrupt
    bool en;       // amplifier enable output
    double pos_mm; // true plant position after the step
};

inline const char *state_name(uint16_t s)
{
    static const char *const k[] = {"DISABLED", "HOLD", "POSITIONING", "TRACKING", "STOPPING", "FAULT"};
    return (s < 6u) ? k[s] : "?";
}

class Drive {
public:
    explicit Drive(std::string plant) : plant_name_(std::move(plant)) {}

    /** Power-on: plant at rest at y0, host board reset (the NVM survives unless erase). */
    void boot(bool erase_nvm = true, void (*before_init)() = nullptr)
    {
        ASSERT_EQ(sim_plant_open(plant_name_.c_str(), &plant_), 0);
        if (erase_nvm) {
            host_hal_nvm_erase();
        }
        host_hal_reset(&plant_, 0.0, kMmPerCount, 100);
        if (before_init != nullptr) {
            before_init();
        }
        trace_.clear();
        tx_.clear();
        nonfinite_ = false;
        servo_init();
        run(1);
    }

    /** n ticks as a host runs them: a KEEPALIVE every 10 ticks unless silent; pre runs before
     *  each interrupt (injections that belong to a tick). */
    template <typename Pre>
    void run(int n, bool keepalive, Pre pre)
    {
        for (int i = 0; i < n; ++i) {
            if (keepalive && (host_hal_ticks() % 10) == 0) {
                const hal_can_frame_t k = simple(CAN_CMD_KEEPALIVE);
                host_hal_can_inject(&k);
            }
            pre();
            servo_isr();
            Tick t{status(), host_hal_command_v(), host_hal_enabled(), 0.0};
            nonfinite_ = nonfinite_ || !std::isfinite(t.u);
            host_hal_step_plant();
            t.pos_mm = host_hal_position_mm();
            trace_.push_back(t);
            servo_poll();
            hal_can_frame_t f;
            while (host_hal_can_take(&f)) {
                tx_.push_back(f);
            }
        }
    }
    void run(int n, bool keepalive = true)
    {
        run(n, keepalive, [] {});
    }

    /** Send one command, run 3 ticks, return its REPLY's reason (-1: none). */
    int send(const hal_can_frame_t &f)
    {
        const size_t mark = tx_.size();
        host_hal_can_inject(&f);
        run(3);
        const auto r = replies(std::vector<hal_can_frame_t>(tx_.begin() + (long)mark, tx_.end()));
        return r.empty() ? -1 : r[0].reason;
    }

    /** Enable, configure 20 mm at 0.25 Hz (N = 400) around offset, enter TRACKING and run until
     *  the SMRC is engaged plus `extra` ticks. */
    void track(float offset_mm = 0.0f, int extra = 50)
    {
        if (offset_mm != 0.0f) {
            ASSERT_EQ(send(set_offset(offset_mm)), SERVO_OK);
        }
        ASSERT_EQ(send(set_tracking(20.0f, 0.25f)), SERVO_OK);
        ASSERT_EQ(send(simple(CAN_CMD_ENABLE)), SERVO_OK);
        ASSERT_EQ(send(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
        for (int i = 0; i < 3000 && (last().flags & SERVO_FLAG_SMRC) == 0u; ++i) {
            run(1);
        }
        ASSERT_NE(last().flags & SERVO_FLAG_SMRC, 0u) << "the SMRC engages after a period on the path";
        run(extra);
    }

    /** Enable, MOVE_TO target and run until cruising at v_max (0.5 s of acceleration plus the
     *  jerk window, 0.05 s: 60 ticks; 80 run). */
    void cruise(float target_mm = 190.0f)
    {
        ASSERT_EQ(send(simple(CAN_CMD_ENABLE)), SERVO_OK);
        ASSERT_EQ(send(move_to(target_mm)), SERVO_OK);
        run(80);
        // The profile holds v_max exactly while cruising (0.01 mm/s: float rounding of dr / Ts).
        ASSERT_NEAR(ref_velocity(trace_.size() - 1), kVmax, 0.01f) << "cruising";
    }

    const servo_status_t &last() const { return trace_.back().st; }
    size_t now() const { return trace_.size(); }

    float ref_velocity(size_t k) const { return (trace_[k].st.ref_mm - trace_[k - 1].st.ref_mm) / kTs; }

    float max_abs_u(size_t from = 0) const
    {
        float m = 0.0f;
        for (size_t k = from; k < trace_.size(); ++k) {
            m = std::max(m, std::fabs(trace_[k].u));
        }
        return m;
    }

    /** Largest |u[k] - u[k-1]| over [from, to). */
    float max_step(size_t from = 1, size_t to = (size_t)-1) const
    {
        float m = 0.0f;
        for (size_t k = std::max<size_t>(from, 1); k < to && k < trace_.size(); ++k) {
            m = std::max(m, std::fabs(trace_[k].u - trace_[k - 1].u));
        }
        return m;
    }

    /** First trace index >= from where pred holds, or -1. */
    template <typename P>
    long first(size_t from, P pred) const
    {
        for (size_t k = from; k < trace_.size(); ++k) {
            if (pred(trace_[k])) {
                return (long)k;
            }
        }
        return -1;
    }

    /** Ticks from `from` (the first tick that saw the injection, 0 = that tick) to the first tick
     *  in FAULT or STOPPING; -1 when the drive never reacted. */
    long react(size_t from) const
    {
        const long k = first(from, [](const Tick &t) {
            return t.st.state == SERVO_STATE_FAULT || t.st.state == SERVO_STATE_STOPPING;
        });
        return (k < 0) ? -1 : k - (long)from;
    }

    /** Heartbeat flags of the last HEARTBEAT the drive sent. */
    uint16_t last_hb_flags() const
    {
        for (auto it = tx_.rbegin(); it != tx_.rend(); ++it) {
            if ((it->id & CAN_CODEC_CMD_MASK) == CAN_CMD_HEARTBEAT) {
                can_heartbeat_t hb{};
                can_codec_decode_heartbeat(&*it, &hb);
                return hb.flags;
            }
        }
        return 0u;
    }

    /** The measured-outcome line the README table is filled from. */
    void result(const char *scenario, long react_ticks, const std::string &extra = "", size_t from = 0) const
    {
        const servo_status_t &s = last();
        std::printf("FAULT-RESULT %s %s state=%s faults=0x%03x enabled=%d max_u_V=%.4f max_step_V=%.4f "
                    "react_ticks=%ld%s%s\n",
                    scenario, plant_name_.c_str(), state_name(s.state), (unsigned)s.faults, host_hal_enabled() ? 1 : 0,
                    max_abs_u(from), max_step(from + 1), react_ticks, extra.empty() ? "" : " ", extra.c_str());
        std::fflush(stdout);
    }

    /** Common end-state checks of a scenario whose reaction disables the amplifier. */
    void expect_disabled_in_fault(uint16_t faults) const
    {
        EXPECT_EQ(last().state, SERVO_STATE_FAULT);
        EXPECT_EQ(last().faults, faults);
        EXPECT_FALSE(host_hal_enabled()) << "amplifier off";
        EXPECT_EQ(host_hal_command_v(), 0.0f) << "zero command";
    }

    std::string plant_name_;
    plant_t plant_{};
    std::vector<Tick> trace_;
    std::vector<hal_can_frame_t> tx_;
    bool nonfinite_ = false;
};

} // namespace fault

#endif
