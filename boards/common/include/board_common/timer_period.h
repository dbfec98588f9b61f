/* SPDX-License-Identifier: MIT */
/**
 * @file timer_period.h
 * @brief The control rate a port's hal_timer_start accepts (1 Hz .. rate_max_hz) and the
 *        prescaler and period that make it from the timer's clock. Background context
 *        (hal_timer_start, before the timer runs); pure. C28x-safe (32-bit unsigned arithmetic
 *        only). Not part of the HAL: firmware/ never sees this header.
 */
#ifndef BOARD_COMMON_TIMER_PERIOD_H
#define BOARD_COMMON_TIMER_PERIOD_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The control rate every port allows at most (hal_timer.h's 1..40000 Hz). */
#define TIMER_PERIOD_RATE_MAX_HZ INT32_C(40000)

/** What one timer can hold. */
typedef struct {
    uint32_t clock_hz;      /**< the clock the counter (or its prescaler) counts */
    uint32_t prescale_max;  /**< the largest division by the prescaler: 65536 for a 16-bit PSC,
                                 1 for a port that runs the counter on the clock itself */
    uint32_t reload_max;    /**< the largest reload value (period - 1): 0xFFFF, 0xFFFFFFFF */
} timer_period_limits_t;

/** A period in functional values: the register values are each minus one (PSC, ARR / PRD). */
typedef struct {
    uint32_t prescale;       /**< clock division by the prescaler, 1..prescale_max */
    uint32_t period_counts;  /**< prescaled counts per period, 1..reload_max + 1 */
} timer_period_t;

/** rate_hz limited to 1..rate_max_hz (what hal_timer_start runs at). Any context (pure). */
int32_t timer_period_clamp_rate_hz(int32_t rate_hz, int32_t rate_max_hz);

/**
 * The period for rate_hz (clamped to 1..TIMER_PERIOD_RATE_MAX_HZ): clocks = clock_hz / rate
 * (rounded down) timer clocks per period, divided as prescale x period_counts. The smallest
 * prescale that divides clocks exactly (so 1, 100, 1000, 10000 Hz are exact), else the smallest
 * that fits the reload, rounding the period down. A bounded search (prescale_max steps at most).
 * Background context (pure).
 */
timer_period_t timer_period_choose(const timer_period_limits_t *lim, int32_t rate_hz);

#ifdef __cplusplus
}
#endif

#endif /* BOARD_COMMON_TIMER_PERIOD_H */
