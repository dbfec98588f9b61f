/* SPDX-License-Identifier: MIT */
/*
 * The control timer's prescaler and period for a rate (timer_period.h). Background context:
 * hal_timer_start calls it before the timer runs. Pure; 32-bit unsigned arithmetic.
 */
#include "board_common/timer_period.h"

int32_t timer_period_clamp_rate_hz(int32_t rate_hz, int32_t rate_max_hz)
{
    int32_t rate = rate_hz;
    if (rate < 1) {
        rate = 1;
    }
    if (rate > rate_max_hz) {
        rate = rate_max_hz;
    }
    return rate;
}

timer_period_t timer_period_choose(const timer_period_limits_t *lim, int32_t rate_hz)
{
    const int32_t rate = timer_period_clamp_rate_hz(rate_hz, TIMER_PERIOD_RATE_MAX_HZ);
    uint32_t clocks = lim->clock_hz / (uint32_t)rate;
    if (clocks == 0u) {
        clocks = 1u; /* a clock slower than the rate: the fastest period there is */
    }
    /* the smallest division that fits the reload: ceil(clocks / (reload_max + 1)) */
    uint32_t div = 1u;
    if (lim->reload_max < UINT32_C(0xFFFFFFFF)) {
        div = (clocks - 1u) / (lim->reload_max + 1u) + 1u;
    }
    const uint32_t div_min = div;
    while (div <= lim->prescale_max && (clocks % div) != 0u) {
        ++div;
    }
    if (div > lim->prescale_max) {
        div = (div_min > lim->prescale_max) ? lim->prescale_max : div_min;
    }
    timer_period_t t;
    t.prescale = div;
    t.period_counts = clocks / div;
    return t;
}
