/* SPDX-License-Identifier: MIT */
/**
 * @file band_monitor.h
 * @brief Watches |s| against the quasi-sliding-mode band Delta_QSM of the active gains:
 *        the flag rises when |s| > band for m consecutive samples (the disturbance is larger
 *        than the Delta the band was computed for) and falls at the first sample inside.
 */
#ifndef SERVO_APP_BAND_MONITOR_H
#define SERVO_APP_BAND_MONITOR_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** State of the monitor. */
typedef struct {
    int32_t m;        /**< consecutive samples before the flag, >= 1 */
    int32_t over;     /**< consecutive samples above the band so far */
    bool flag;        /**< |s| has been above the band for m samples */
    uint32_t events;  /**< rising edges of flag since reset */
} band_monitor_t;

/** Set m (< 1 taken as 1) and clear. Any context. */
void band_monitor_init(band_monitor_t *bm, int32_t m);

/** Clear the count and the flag (when the law or the band changes). Interrupt context. */
void band_monitor_reset(band_monitor_t *bm);

/** One sample: |s| and the band; returns the flag. Interrupt context. */
bool band_monitor_update(band_monitor_t *bm, float abs_s, float band);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_BAND_MONITOR_H */
