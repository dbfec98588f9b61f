/* SPDX-License-Identifier: MIT */
/**
 * @file dist_meter.h
 * @brief Disturbance meter: d[k] - d* is measured one step late by the law (s[k+1] minus the
 *        reaching law of s[k], valid when the previous command was not clamped). Over each
 *        window of `window` ticks (one period N) it keeps the running min and max and then
 *        reports the measured Delta = (max - min)/2 and the midpoint (max + min)/2. The law
 *        subtracts the d* it uses from its target, so the measurement is d itself and the
 *        midpoint is the d* that centres it. A change of lag restarts the window.
 */
#ifndef SERVO_APP_DIST_METER_H
#define SERVO_APP_DIST_METER_H

#include <math.h>
#include <stdint.h>

#include "servo/fmath.h"

#ifdef __cplusplus
extern "C" {
#endif

/** State and last result of the meter. */
typedef struct {
    int32_t window;     /**< ticks per window, >= 1 */
    int32_t k;          /**< ticks into the present window */
    int32_t n_valid;    /**< valid samples in the present window */
    int32_t lag;        /**< lag being measured (0 = none yet) */
    float lo, hi;       /**< running min and max of the present window (+FLT_MAX, -FLT_MAX
                             before its first valid sample) */
    float delta_mm;     /**< last result: (max - min) / 2 */
    float mid_mm;       /**< last result: (max + min) / 2 */
    int32_t result_lag; /**< lag of the last result */
    int32_t result_valid; /**< valid samples behind the last result */
    uint32_t seq;       /**< increments with every result */
} dist_meter_t;

/** Set the window (< 1 taken as 1) and clear everything. Any context. */
void dist_meter_init(dist_meter_t *dm, int32_t window);

/** Change the window and restart it; the last result and the result count are kept (a reader
 *  that watches seq sees no new result). Any context. */
void dist_meter_set_window(dist_meter_t *dm, int32_t window);

/** Restart the present window (results kept). Any context. */
void dist_meter_restart(dist_meter_t *dm);

/**
 * One tick: d measured with lag `lag` (0: no valid measurement this tick). Returns 1 when a
 * window closed with at least one valid sample and a new result was published. Any context (the
 * drive's background folds the interrupt's samples with it: servo_link.c).
 */
int32_t dist_meter_update(dist_meter_t *dm, float d, int32_t lag);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_DIST_METER_H */
