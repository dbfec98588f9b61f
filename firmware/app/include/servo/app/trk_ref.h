/* SPDX-License-Identifier: MIT */
/**
 * @file trk_ref.h
 * @brief Tracking reference: an S-curve approach within the move limits, then the periodic path
 *        r[k] = offset + sigma A cos(2 pi j / N), j = 0, 1, 2, ... (an integer phase: no drift,
 *        exactly N-periodic, the same bits on every target).
 *
 * Entering TRACKING (trk_ref_enter):
 *  1. Entry point. The path is entered at one of its extremes, where its velocity is zero: the
 *     crest offset + A (sigma = +1) or the trough offset - A (sigma = -1), whichever is nearer to
 *     the point where the axis reference would come to rest braking at a_max from (p0, v0) (at
 *     rest that is p0 itself; ties: crest). Choosing by the stopping point rather than by p0 avoids
 *     a needless reversal when entering while moving towards the far extreme.
 *  2. Approach. A move_profile (jerk-limited S-curve with the caller's limits) starts at the
 *     reference state (p0, v0), so entry while moving is bumpless, and heads for the entry point.
 *     Its velocity and acceleration stay within v_max and a_max (up to the profile's own small
 *     overshoot, see move_profile.h), whatever the distance, and it lands exactly at rest.
 *  3. Path. On the tick after the profile is done (its output at rest on the entry point) the path
 *     starts with j = 0, r = base(0) = the entry point again (one tick at rest: the approach's last
 *     deceleration and the path's first acceleration never fall in the same second difference), then
 *     base(1), base(2), ... Starting at rest exactly on the entry point, the path starts at once.
 *
 * Limits. On the path, the largest discrete velocity |r[k+1]-r[k]|/Ts is 2 A sin(pi/N)/Ts and the
 * largest |r[k+1]-2r[k]+r[k-1]|/Ts^2 is 4 A sin^2(pi/N)/Ts^2 (both at most A w, A w^2); the one
 * junction second difference is half the path's value at the extreme. trk_ref_path_fits checks
 * those and the range offset +- A before a path is accepted. That range is not where the axis
 * comes to rest when the path is left: a quick stop (or HOLD, or a MOVE_TO) from a path sample
 * starts a fresh S-curve at (r, v), whose inner trapezoid leads r by v Ts (ma_len-1)/2 and then
 * brakes over at most v^2/(2 a_max); trk_ref_stop_reach bounds the farthest such point over the
 * whole path, and the drive accepts a path only when offset +- that reach lies inside the soft
 * limits (servo_derive_tracking).
 *
 * Approach. trk_ref_enter starts the caller's profile afresh at (p0, v0); trk_ref_enter_moving
 * continues the caller's running profile (no restart: its stopping point, its averaging window and
 * its limits are kept), so the approach never reaches farther than where that profile would have
 * stopped or the entry point. The drive uses the latter: a fresh start from a moving output can
 * overshoot the running profile's own stopping point (the output lags the inner trapezoid).
 *
 * Repetitive law: trk_ref_path_ticks counts the path samples output so far, the present one
 * included; r[k] and r[k-N] both lie on the path once it exceeds N.
 *
 * Contexts: trk_ref_enter and trk_ref_step run in the control interrupt, O(1) apart from the
 * move_profile calls (bounded by MOVE_PROFILE_MA_MAX); the rest any context.
 */
#ifndef SERVO_APP_TRK_REF_H
#define SERVO_APP_TRK_REF_H

#include <stdbool.h>
#include <stdint.h>

#include "servo/app/move_profile.h"
#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest period: 4 N must be an exact float (2^24) for the integer phase in quarter turns. */
#define TRK_REF_N_MAX 4194304

/** Sub-ticks per tick of a fractional period (N = period_n + frac_q8 / 256). */
#define TRK_REF_SUB 256
/** Largest whole N of a fractional period: 4 * 256 * N must be an exact float (2^24). */
#define TRK_REF_N_FRAC_MAX 16383

/** A periodic path: offset + A cos(2 pi j / N) about the entry extreme. */
typedef struct {
    float offset_mm;  /**< centre of the path */
    float amp_mm;     /**< A >= 0 */
    int32_t period_n; /**< N: ticks per period (whole part), 2..TRK_REF_N_MAX */
    int32_t frac_q8;  /**< fractional part of N in 1/256 tick, 0..255 (0: a whole period; else
                           period_n <= TRK_REF_N_FRAC_MAX) */
} trk_path_t;

/** State of the tracking reference (static allocation by the owner). */
typedef struct {
    float offset_mm;
    float amp_mm;
    int32_t period_n;    /**< N >= 2 (whole part) */
    int32_t period_sub;  /**< the period in phase units: N for a whole period, 256 N + frac_q8 */
    int32_t sub_step;    /**< phase units per tick: 1 for a whole period, 256 */
    int32_t quarter_q;   /**< base(j) = offset + A sin(2 pi (4 j + q) / (4 P)), P = period_sub,
                              j the phase in units: q = P crest entry, 3 P trough entry */
    int32_t quarter_pos; /**< 4 j + q reduced into [0, 4 P), j in [0, P) the phase of the present
                              output in phase units (trk_ref_phase): the sine's argument is this
                              / (4 P) */
    int32_t quarter_step; /**< 4 sub_step: what quarter_pos advances by per tick */
    int32_t quarter_len; /**< 4 P, where quarter_pos wraps */
    float turns_den;     /**< 4 P as a float (exact: 4 P <= 2^24) */
    int32_t path_ticks;  /**< path samples output, present one included (saturating); 0 exactly
                              during the approach */
    bool on_path;        /**< the phase of the reference: false during the S-curve towards the
                              entry point, true on the periodic path (path_ticks > 0) */
    float entry_mm;      /**< base(0): target of the approach */
    move_profile_t *approach; /**< the caller's profile that runs the approach */
    float out_mm;        /**< present r[k] */
} trk_ref_t;

/**
 * Whether a path may be run with these limits (pure; background, before accepting a path).
 * SERVO_OK when 2 <= N <= TRK_REF_N_MAX (TRK_REF_N_FRAC_MAX with a fraction, frac_q8 in
 * 0..255), A >= 0, the path's discrete velocity 2 A sin(pi/N)/Ts
 * <= v_max, its discrete acceleration 4 A sin^2(pi/N)/Ts^2 <= a_max and offset - A >= pos_min,
 * offset + A <= pos_max. Otherwise SERVO_E_NULL (path NULL), SERVO_E_NOT_FINITE (a NaN or Inf),
 * SERVO_E_N_RANGE (N) or SERVO_E_RANGE (A < 0, ts, v_max or a_max <= 0, a limit exceeded).
 * The approach needs no check of its own when entered with trk_ref_enter_moving from a profile
 * whose stopping point lies inside the limits (see the file comment).
 * Any context, O(1).
 */
servo_err_t trk_ref_path_fits(const trk_path_t *path, float ts_s, float v_max_mm_s,
                              float a_max_mm_s2, float pos_min_mm, float pos_max_mm);

/**
 * Half-width G of the band offset +- G that holds the path and every point where the output comes
 * to rest when a fresh S-curve (limits a_max, ma_len, ts_s) is started at a path sample and
 * stopped or sent to a target inside the band: the maximum over the path of
 * |r - offset| + |v| Ts (ma_len-1)/2 + v^2/(2 a_max), v the sample's discrete velocity. On the
 * path r - offset = A cos(psi - phi/2) and v = V sin psi (phi = 2 pi / N, V = 2 A sin(phi/2)/Ts),
 * so the quantity is g(psi) = alpha cos psi + beta sin psi + gamma sin^2 psi with alpha =
 * A cos(phi/2), beta = A sin(phi/2) + V Ts (ma_len-1)/2, gamma = V^2/(2 a_max); G is its maximum
 * on a 256-point grid of [0, pi] plus the interpolation bound (alpha + beta + 2 gamma) h^2/8 and a
 * relative 1e-5 for float rounding: never below the true maximum. >= A. Negative on bad input
 * (non-finite, A < 0, ts_s or a_max <= 0, N < 2). Background context (256 sines), O(1).
 */
float trk_ref_stop_reach(const trk_path_t *path, float ts_s, float a_max_mm_s2, int32_t ma_len);

/**
 * Enter the path from the axis reference state with a fresh approach: prof (the caller's, it
 * runs the approach) is started at p0 (the present reference, mm) with velocity v0 (mm/s) and the
 * move limits lim. Returns r[k] = p0; trk_ref_step gives r[k+1], ... The path should have passed
 * trk_ref_path_fits with these limits; p0 and v0 must be finite. N is clamped into
 * 2..TRK_REF_N_MAX. Interrupt context; bounded (move_profile_start: ma_len).
 */
float trk_ref_enter(trk_ref_t *t, move_profile_t *prof, const trk_path_t *path,
                    const move_profile_limits_t *lim, float p0_mm, float v0_mm_s);

/**
 * Enter the path by continuing prof, the caller's running profile whose last output is the present
 * reference r[k] (returned): no restart, no bump; the entry extreme is the one nearer to
 * move_profile_stop_point(prof), and prof is sent there with its own limits. At rest exactly on
 * that extreme the path starts at once. Interrupt context, O(1).
 */
float trk_ref_enter_moving(trk_ref_t *t, move_profile_t *prof, const trk_path_t *path);

/**
 * Advance one tick; returns r[k+1]. During the approach the S-curve's output; from the tick after
 * it lands, base(0), base(1), ... with the phase wrapping at N. Interrupt context; O(1) plus one
 * move_profile_step (bounded by ma_len) during the approach.
 */
float trk_ref_step(trk_ref_t *t);

/** True from the first tick the periodic part runs (the present output is base(phase)). Any
 *  context, O(1) (inline: the interrupt asks every tick). */
static inline bool trk_ref_on_path(const trk_ref_t *t)
{
    return t->on_path;
}

/** Path samples output so far, the present one included (0 during the approach), saturating at
 *  INT32_MAX. r[k] and r[k-N] are both on the path once this exceeds N. Any context, O(1). */
int32_t trk_ref_path_ticks(const trk_ref_t *t);

/** Phase j in [0, P) of the present output in phase units (ticks for a whole period, 1/256 tick
 *  for a fractional one; meaningful on the path). Any context, O(1). */
int32_t trk_ref_phase(const trk_ref_t *t);

/**
 * The periodic part at any integer phase in phase units (reduced mod P first, so base(j + P) has
 * the same bits as base(j)): offset + A sin(2 pi (4 j + q) / (4 P)), i.e. offset + sigma A
 * cos(2 pi j / P) after trk_ref_enter. Any context, O(1).
 */
float trk_ref_base(const trk_ref_t *t, int32_t phase);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_TRK_REF_H */
