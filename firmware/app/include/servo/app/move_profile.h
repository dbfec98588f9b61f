/* SPDX-License-Identifier: MIT */
/**
 * @file move_profile.h
 * @brief Jerk-limited (S-curve) point-to-point profile computed on line, one tick ahead.
 *
 * An inner time-optimal trapezoid (velocity and acceleration limits, discrete braking curve,
 * any initial velocity) is smoothed by a moving average over ma_len ticks: the average of a
 * trapezoid is an S-curve whose acceleration ramps over ma_len ticks (jerk = a_max/(ma_len Ts))
 * and whose velocity and acceleration stay within the trapezoid's limits. The average is
 * pre-filled as a ramp, so the output starts exactly at (p0, v0): bumpless entry while moving.
 */
#ifndef SERVO_APP_MOVE_PROFILE_H
#define SERVO_APP_MOVE_PROFILE_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Longest moving average (ticks). */
#define MOVE_PROFILE_MA_MAX 64

/** Limits of a profile. */
typedef struct {
    float v_max_mm_s;   /**< > 0 */
    float a_max_mm_s2;  /**< > 0 */
    int32_t ma_len;     /**< 1..MOVE_PROFILE_MA_MAX; 1 = trapezoid */
    float ts_s;         /**< tick period */
} move_profile_limits_t;

/** State (static allocation by the owner). */
typedef struct {
    move_profile_limits_t lim;
    float p_raw_mm;     /**< inner trapezoid position */
    float v_raw_mm_s;   /**< inner trapezoid velocity */
    float target_mm;    /**< goal when !stopping */
    bool stopping;      /**< true: decelerate to rest wherever that is */
    float ring_mm[MOVE_PROFILE_MA_MAX]; /**< last ma_len inner positions */
    int32_t head;       /**< next ring slot */
    int32_t run_len;    /**< latest ring entries equal to p_raw_mm (saturates at ma_len) */
    float out_mm;       /**< present output r[k] */
} move_profile_t;

/**
 * Start at position p0 with velocity v0, stopping (no target yet). Returns r[k] = p0.
 * Limits are clamped into their admissible ranges. Interrupt context, bounded by ma_len.
 */
float move_profile_start(move_profile_t *mp, const move_profile_limits_t *lim, float p0_mm,
                         float v0_mm_s);

/** Head for target_mm from the present state (no restart, no bump). Interrupt context. */
void move_profile_set_target(move_profile_t *mp, float target_mm);

/** Decelerate to rest at a_max from the present state. Interrupt context. */
void move_profile_stop(move_profile_t *mp);

/** Advance one tick; returns the new output r[k+1]. Interrupt context, bounded by ma_len. */
float move_profile_step(move_profile_t *mp);

/** True once the output is at rest (at the target unless stopping). Interrupt context, O(1). */
bool move_profile_done(const move_profile_t *mp);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_MOVE_PROFILE_H */
