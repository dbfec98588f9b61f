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
 *
 * Landing. The inner trapezoid integrates its position and velocity as float pairs (value plus
 * rounding error, compensated summation), so a step of v Ts far below a float ulp of the position
 * still moves it (at 40 kHz near 1e4 mm one tick of 1 mm/s is 0.03 ulp), and brakes on the remaining
 * distance target - p, which keeps its full relative precision as it goes to 0. Its braking curve
 * is the exact one of the discrete trapezoid (piecewise linear in the distance between the points
 * where the speed is a whole number of a_max Ts), so on it the speed falls by exactly a_max Ts per
 * tick and the last step, of at most a_max Ts, lands exactly on the target; a remaining distance
 * that one step within the limits covers is landed at once. Every move therefore ends, in about the
 * time-optimal time plus ma_len ticks, with the output equal to the target (bit for bit).
 * Per tick the inner acceleration exceeds a_max by at most 0.1 % (it brakes onto the curve at up
 * to that much, so that float rounding of the curve is absorbed instead of growing into an
 * overshoot), the output's by no more; velocities stay within v_max (+0.01 %). The target is never
 * passed unless the present state cannot stop before it.
 *
 * Averaging. The window's sum is kept exactly, in fixed point (int64_t, 2^-30 mm) of each stored
 * float, updated in O(1) per tick (the value entering is added, the same integer is subtracted
 * when it leaves): no drift. The output is the fixed-point mean rounded once to float: within
 * 2^-30 mm plus half an ulp of the exact mean of the stored floats, and never outside their
 * range (no overshoot by rounding). Start and step are O(1) whatever ma_len.
 *
 * Requires IEEE-754 single precision with round to nearest and no reassociation of float
 * expressions (the compensated sums depend on it, as fmath_sin_turns' bit-exactness does).
 */
#ifndef SERVO_APP_MOVE_PROFILE_H
#define SERVO_APP_MOVE_PROFILE_H

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Longest moving average (ticks): 2048 64-bit integers (16 KiB) per profile. Covers a jerk time of
 * 0.5 s up to 4 kHz and 51 ms at 40 kHz; a longer one must be refused by the caller
 * (move_profile_ma_len_for() > MOVE_PROFILE_MA_MAX), move_profile_start() only clamps.
 */
#define MOVE_PROFILE_MA_MAX 2048

/** Resolution of the window's fixed-point sum (mm): 2^-30. */
#define MOVE_PROFILE_Q_MM 9.31322574615478515625e-10f

/** Limits of a profile. */
typedef struct {
    float v_max_mm_s;   /**< > 0 */
    float a_max_mm_s2;  /**< > 0 */
    int32_t ma_len;     /**< 1..MOVE_PROFILE_MA_MAX; 1 = trapezoid */
    float ts_s;         /**< tick period */
} move_profile_limits_t;

/** What a start derives from the limits alone (move_profile_prepare): prepared once per
 *  configuration by the background, so that a start in the interrupt does not redo it. */
typedef struct {
    move_profile_limits_t lim; /**< the limits clamped into their admissible ranges */
    float dstep_mm;            /**< a_max Ts^2 */
    float step_max_mm;         /**< v_max Ts */
    float land_max_mm;         /**< move_profile_t's land_max_mm */
    int32_t ramp_steps;        /**< ma_len (ma_len - 1) / 2 */
} move_profile_prep_t;

/** State (static allocation by the owner). */
typedef struct {
    move_profile_limits_t lim;
    float p_raw_mm;     /**< inner trapezoid position (the float nearest to p_raw + p_lo) */
    float v_raw_mm_s;   /**< inner trapezoid velocity, step_mm / ts_s; 0 from the landing tick on
                             (whose step step_mm keeps for one tick) */
    float p_lo_mm;      /**< rounding error of p_raw_mm: the position is p_raw_mm + p_lo_mm */
    float step_mm;      /**< inner velocity in mm per tick: step_mm + step_lo_mm */
    float step_lo_mm;   /**< rounding error of step_mm */
    float dstep_mm;     /**< a_max Ts^2: the step's change per tick at a_max */
    float step_max_mm;  /**< v_max Ts: the longest step */
    float land_max_mm;  /**< the longest remaining distance one step lands on: dstep_mm
                             (1 + 0.1 %) if dstep_mm < step_max_mm, else step_max_mm (1 + 0.01 %) */
    float target_mm;    /**< goal when !stopping */
    bool stopping;      /**< true: decelerate to rest wherever that is */
    int64_t sum_q;      /**< exact sum of the window, in units of MOVE_PROFILE_Q_MM */
    int64_t ramp_p_q;   /**< start ramp (slots not yet written): newest value ... */
    int64_t ramp_v_q;   /**< ... and its step per slot, units of MOVE_PROFILE_Q_MM */
    int32_t written;    /**< slots written since start (saturates at ma_len) */
    int32_t head;       /**< next ring slot */
    int32_t run_len;    /**< latest ring entries equal to p_raw_mm (saturates at ma_len) */
    float out_mm;       /**< present output r[k] */
    bool rest;          /**< at the canonical rest since the last step, the profile unchanged since
                             (start, set_target and stop clear it): the next step returns out_mm
                             only (move_profile_step) */
    /* The window last: the scalars before it stay within a load's reach of the struct's start. */
    int64_t ring_q[MOVE_PROFILE_MA_MAX]; /**< q() of the last ma_len inner positions (p_raw_mm,
                                              units of MOVE_PROFILE_Q_MM: move_profile.c); a slot
                                              not yet written since the start stands for the
                                              start ramp (ramp_p_q, ramp_v_q) */
} move_profile_t;

/**
 * Averaging length for a jerk time: jerk_time_s / ts_s rounded to the nearest tick, at least 1
 * (0 or less than half a tick: the plain trapezoid). 2000000000 (never fits) for a negative or
 * NaN jerk time or a tick period that is not > 0. The caller refuses a jerk time whose length
 * exceeds MOVE_PROFILE_MA_MAX. Any context.
 */
int32_t move_profile_ma_len_for(float jerk_time_s, float ts_s);

/**
 * Start at position p0 with velocity v0, stopping (no target yet). Returns r[k] = p0.
 * Limits are clamped into their admissible ranges (ma_len into 1..MOVE_PROFILE_MA_MAX).
 * Interrupt context, O(1) (the pre-filled ramp is implicit). move_profile_prepare then
 * move_profile_start_prepared.
 */
float move_profile_start(move_profile_t *mp, const move_profile_limits_t *lim, float p0_mm,
                         float v0_mm_s);

/** What move_profile_start derives from lim alone, into *out. Any context (the drive's
 *  background prepares it with each configuration: servo_link_config_post), O(1). */
void move_profile_prepare(move_profile_prep_t *out, const move_profile_limits_t *lim);

/** move_profile_start with the limits prepared by move_profile_prepare: the same state, bit for
 *  bit. Interrupt context, O(1). */
float move_profile_start_prepared(move_profile_t *mp, const move_profile_prep_t *prep, float p0_mm,
                                  float v0_mm_s);

/**
 * Head for target_mm from the present state (no restart, no bump). A non-finite target stops
 * instead. Interrupt context.
 */
void move_profile_set_target(move_profile_t *mp, float target_mm);

/** Decelerate to rest at a_max from the present state. Interrupt context. */
void move_profile_stop(move_profile_t *mp);

/** move_profile_step on a profile not at rest (rest false). Interrupt context, O(1). */
float move_profile_step_full(move_profile_t *mp);

/**
 * Advance one tick; returns the new output r[k+1]. At rest (rest: the window full of the output,
 * no step, nothing changed since) the step is the output alone, inline: the full step would write
 * p_raw into a window whose every slot already holds it (equal floats: the same integer in the
 * sum) and advance the head, and a window of one value reads the same from any head. So every
 * output and every field but head and the ring's rotation (and the sign of a zero in a slot) is
 * the full step's, and so are all later outputs (issue 19:
 * MoveProfileRest.RestPathLeavesTheFullStepsState). Interrupt context, O(1).
 */
static inline float move_profile_step(move_profile_t *mp)
{
    if (mp->rest) {
        return mp->out_mm;
    }
    return move_profile_step_full(mp);
}

/**
 * True once the output last returned by move_profile_step() (or start) is at rest: the inner
 * trapezoid at rest (at the target unless stopping) and the whole window holding it, so that
 * output equals it exactly. Interrupt context, O(1) (inline: the interrupt and the mode changes ask).
 */
static inline bool move_profile_done(const move_profile_t *mp)
{
    if (mp->v_raw_mm_s != 0.0f || (!mp->stopping && mp->p_raw_mm != mp->target_mm)) {
        return false;
    }
    return mp->run_len >= mp->lim.ma_len; /* the whole average window holds p_raw */
}

/**
 * Where the output comes to rest if the profile is stopped now (move_profile_stop): at rest, the
 * present output; moving, the inner trapezoid's position plus its braking distance at a_max from
 * its present step u, bounded above by u^2 / (2 a_max Ts^2) (the discrete trapezoid covers
 * (n+1) u - du n (n+1) / 2 <= u^2 / (2 du) from a step u in [n du, (n+1) du]). Every output of the
 * stop lies between the present output and this point, or inside the range of the averaging
 * window's values. Any context (reads only), O(1).
 */
float move_profile_stop_point(const move_profile_t *mp);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_MOVE_PROFILE_H */
