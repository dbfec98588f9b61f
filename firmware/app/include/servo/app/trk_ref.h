/* SPDX-License-Identifier: MIT */
/**
 * @file trk_ref.h
 * @brief Tracking reference r[k] = offset + A sin(2 pi j / N) + c[k], j = k mod N (an integer
 *        phase: no drift, the same bits on every target), entered bumplessly.
 *
 * Entry at (p0, v0) while the axis moves: the sine starts at phase 0 and a blend c[k] (cubic
 * Hermite) starts at p0 - base(0) with slope v0 - base'(0) and fades to 0 with zero slope over
 * blend_ticks. So r and its velocity are continuous at entry; the repetitive law needs no
 * periodic reference (law (18) cancels any r exactly), only the disturbance must repeat.
 */
#ifndef SERVO_APP_TRK_REF_H
#define SERVO_APP_TRK_REF_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** State of the tracking reference. */
typedef struct {
    float offset_mm;
    float amp_mm;
    int32_t period_n;    /**< N >= 2 */
    int32_t phase;       /**< j = k mod N */
    int32_t blend_len;   /**< ticks of the entry blend (>= 1) */
    int32_t blend_k;     /**< ticks since entry, saturating at blend_len */
    float blend_dp_mm;   /**< c[0] */
    float blend_dv_mm;   /**< c[1] - c[0] target: velocity mismatch per tick */
    float out_mm;        /**< present r[k] */
} trk_ref_t;

/** The periodic part offset + A sin(2 pi j / N). Any context. */
float trk_ref_base(const trk_ref_t *t, int32_t phase);

/**
 * Start at phase 0 from the axis state (p0 in mm, v0 in mm per tick); returns r[k] = p0.
 * period_n < 2 is taken as 2, blend_ticks < 1 as 1. Interrupt context.
 */
float trk_ref_start(trk_ref_t *t, float offset_mm, float amp_mm, int32_t period_n, float p0_mm,
                    float v0_mm_per_tick, int32_t blend_ticks);

/** Advance one tick; returns r[k+1]. Interrupt context, O(1). */
float trk_ref_step(trk_ref_t *t);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_TRK_REF_H */
