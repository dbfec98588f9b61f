// SPDX-License-Identifier: MIT
// The fixture of the fake-HAL drive tests: the firmware booted on the recording fake HAL
// (tests/app/fake/hal_fake.h), ticked as the board would (interrupt, then background), and
// driven with CAN frames whose REPLY reasons the tests read.
#ifndef TESTS_APP_FAKE_DRIVE_TEST_H
#define TESTS_APP_FAKE_DRIVE_TEST_H

#include <gtest/gtest.h>

#include <vector>

#include "app_test_util.h"

extern "C" {
#include "fake/hal_fake.h"
}

namespace apptest {

/** The drive's interrupt, run where the fake's preemption point fires. */
inline void servo_isr_at_point()
{
    hal_fake.in_isr += 1;
    servo_isr();
    hal_fake.in_isr -= 1;
}

/** One background pass with hook run at its at-th preemption point; the points it passed. */
inline int poll_with_hook_at(void (*hook)(void), int at)
{
    hal_fake.preempt_hook = hook;
    hal_fake.preempt_at = at;
    hal_fake.preempt_points = 0;
    servo_poll();
    const int points = hal_fake.preempt_points;
    hal_fake.preempt_hook = nullptr;
    hal_fake.preempt_at = 0;
    return points;
}

/** One background pass with the interrupt at its at-th preemption point; the points it passed. */
inline int poll_preempted_at(int at)
{
    return poll_with_hook_at(servo_isr_at_point, at);
}

class FakeDriveTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        hal_fake_reset();
        servo_init();
        step(1);
    }

    /** n control ticks: the interrupt through the fake, then one background pass. */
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

    /** The fake axis does not follow the reference (its encoder moves only when a test moves it):
     *  no following-error, stall or host-watchdog trip gets in the way of what a test watches. */
    void free_fake_axis()
    {
        set_float("follow_err_max_mm", 1000.0f);
        set_float("stall_travel_mm", 0.0f);
        set_float("host_timeout_s", 0.0f);
    }
};

} // namespace apptest

#endif // TESTS_APP_FAKE_DRIVE_TEST_H
