/* SPDX-License-Identifier: MIT */
/**
 * @file smrc.h
 * @brief Discrete sliding-mode repetitive control (SMRC), law (4) of Sun, Fan and Wang (2011),
 *        for an n-state plant x[k+1] = A x[k] + b (u[k] + w[k]), s = c^T x:
 *
 *   u[k] = u[k-N] + (c^T b)^-1 [ (1-rho) s[k] - eps s[k]/(|s[k]|+delta) - s[k+1-N]
 *                                - c^T A (x[k] - x[k-N]) - d* ]
 *
 * N = 1 is the sliding-mode controller (16): the same code, not a copy.
 *
 * History: the ring records x[k] and the *applied* u[k] of every tick (smrc_record), so the law
 * is valid whatever produced the history, and saturation cannot wind the memory up.
 * s[k+1-N] is derived from the recorded x with the active c (n + 1 floats per sample instead
 * of n + 2, and still exact after c is changed on line, where a stored s would be stale).
 *
 * First period: until N samples of history exist the law runs with lag 1 (SMC (16), d1* = 0);
 * before the first recorded sample the axis is taken to have been at rest (x[k-1] = x[k],
 * u[k-1] = 0). The active lag is reported by smrc_lag().
 */
#ifndef SMRC_H
#define SMRC_H

#include <stdint.h>

#include "servo/delay_line.h"
#include "servo/reaching_law.h"
#include "servo/servo_config.h"
#include "servo/servo_err.h"
#include "servo/smrc_period.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Floats of history storage the general law needs for period n_period and n states. */
#define SMRC_HIST_FLOATS(n_period, nx) ((int32_t)(n_period) * ((int32_t)(nx) + 1))

/** Gains shared by every form of the law: the reaching law, d*, the period N and how the
 *  period is read back (smrc_period.h). Zero period_frac and q_filter are the paper's law. */
typedef struct {
    reaching_law_t law; /**< rho, eps, delta of (2) */
    float dstar;        /**< d*, midpoint of d[k] for lag N (0 for a symmetric disturbance) */
    int32_t period_n;   /**< N in samples (whole part); 1 = SMC (16) */
    float period_frac;  /**< fractional part f of the period N + f, [0, 1); 0 = whole period */
    int32_t q_filter;   /**< smrc_q_t on the period memory; SMRC_Q_OFF = the paper's law */
    int32_t interp;     /**< smrc_interp_t of a fractional period (unused when period_frac = 0) */
} smrc_gains_t;

/**
 * SERVO_OK or why the gains are not admissible: law invalid, d* or the fraction not finite, an
 * unknown Q filter or interpolation, or a fraction outside [0, 1) (SERVO_E_RANGE), or N outside
 * smrc_period_min_n..SERVO_N_MAX, or N plus the samples the period read needs beyond N
 * (smrc_period_t extra) more than max_period, the longest N the storage holds with the paper's
 * read (SERVO_E_N_RANGE). Any context.
 */
servo_err_t smrc_gains_validate(const smrc_gains_t *g, int32_t max_period);

/**
 * 1 when a and b read the period back the same way: same N, fraction, Q filter and interpolation
 * (the history recorded under one is the plant's own past under the other). Any context, O(1).
 */
int32_t smrc_gains_same_period(const smrc_gains_t *a, const smrc_gains_t *b);

/** Copy the period and its read (N, fraction, Q filter, interpolation) from src into dst. */
void smrc_gains_copy_period(smrc_gains_t *dst, const smrc_gains_t *src);

/**
 * The desired s[k+1] of the ideal switching dynamics (3) without its disturbance:
 * reaching law of s minus d* (d* is used only when lag == N; lag 1 of a law with N > 1 is the
 * start-up SMC, whose step-to-step disturbance is taken as centred, d1* = 0).
 * Interrupt context.
 */
float smrc_gains_target(const smrc_gains_t *g, float s, int32_t lag);

/**
 * Per-tick bookkeeping shared by every form of the law: what the last compute produced, and the
 * disturbance it lets the next tick measure. The ideal switching dynamics (3) say
 * s[k+1] = target[k] + d[k] (target = reaching law - d*), so s[k+1] - target[k] is d[k] itself,
 * exact when tick k applied the command the law asked for (not clamped, not overridden).
 */
typedef struct {
    float s;                 /**< s[k] of the last compute */
    int32_t lag;             /**< lag of the last compute (1 or N) */
    float target;            /**< desired s[k+1] of the last compute */
    float u_req;             /**< command the last compute asked for */
    int32_t computed;        /**< 1 between a compute and its record */
    int32_t target_valid;    /**< 1 when the last recorded tick applied exactly u_req */
    float d_meas;            /**< measured d of the previous tick: s[k] - target[k-1] */
    int32_t d_meas_lag;      /**< lag that d_meas belongs to; 0 = no measurement */
} smrc_tick_t;

/** Clear the bookkeeping (lag 1, nothing measured). Any context. */
static inline void smrc_tick_reset(smrc_tick_t *t)
{
    t->s = 0.0f;
    t->lag = 1;
    t->target = 0.0f;
    t->u_req = 0.0f;
    t->computed = 0;
    t->target_valid = 0;
    t->d_meas = 0.0f;
    t->d_meas_lag = 0;
}

/** A compute produced s[k], its lag, its target and u_req: measure d[k-1] if the previous
 *  tick allows it, then keep this tick's values. Interrupt context (inline: every tick). */
static inline void smrc_tick_computed(smrc_tick_t *t, float s, int32_t lag, float target,
                                      float u_req)
{
    if (t->target_valid != 0) {
        t->d_meas = s - t->target;
        t->d_meas_lag = t->lag;
    } else {
        t->d_meas_lag = 0;
    }
    t->s = s;
    t->lag = lag;
    t->target = target;
    t->u_req = u_req;
    t->computed = 1;
}

/** The tick applied u_applied: the next s measures d only if that is what was asked.
 *  A tick without a compute writes target_valid alone (computed is 0 already).
 *  Interrupt context (inline: every tick). */
static inline void smrc_tick_recorded(smrc_tick_t *t, float u_applied)
{
    if (t->computed != 0) {
        t->computed = 0;
        t->target_valid = (u_applied == t->u_req) ? 1 : 0;
    } else {
        t->target_valid = 0; /* computed stays 0 */
    }
}

/** Configuration of the general law. */
typedef struct {
    int32_t n;                              /**< states, 1..SMRC_NX_MAX */
    float a[SMRC_NX_MAX][SMRC_NX_MAX];      /**< A, row-major, n x n used */
    float b[SMRC_NX_MAX];                   /**< b */
    float c[SMRC_NX_MAX];                   /**< sliding vector c */
    smrc_gains_t gains;                     /**< rho, eps, delta, d*, N */
} smrc_config_t;

/** Running state of the general law (static allocation by the owner). */
typedef struct {
    int32_t n;
    smrc_gains_t gains;
    float c[SMRC_NX_MAX];
    float ca[SMRC_NX_MAX];   /**< c^T A, computed once per accepted configuration */
    float inv_cb;            /**< 1 / (c^T b), computed once per accepted configuration */
    smrc_period_t per;       /**< the period read of gains (identity: the paper's code) */
    delay_line_t hist;       /**< per sample: x[0..n-1], u applied */
    smrc_tick_t tick;        /**< what the last compute produced, and the measured d */
} smrc_t;

/**
 * Validate cfg, compute c^T A and 1/(c^T b), bind the history storage (floats available:
 * storage_floats, at least SMRC_HIST_FLOATS(N, n)) and clear it. Refused (st untouched) with
 * the reason on any invalid value. Background context.
 */
servo_err_t smrc_init(smrc_t *st, const smrc_config_t *cfg, float *storage,
                      int32_t storage_floats);

/**
 * Swap in new gains and plant data at a safe point (between ticks). The history is kept when
 * n and N are unchanged (it is the plant's own past), cleared otherwise. Refused (st
 * untouched) on invalid cfg. Call with the control interrupt blocked or from it.
 */
servo_err_t smrc_configure(smrc_t *st, const smrc_config_t *cfg);

/** Forget the history; the next compute starts as at power-up. Bounded by N (n + 1). */
void smrc_reset(smrc_t *st);

/**
 * Compute u[k] for the state x[k] (n floats). Refuses a non-finite x or result
 * (SERVO_E_NOT_FINITE, *u_req untouched, nothing recorded). Interrupt context, O(n^0) in N.
 */
servo_err_t smrc_compute(smrc_t *st, const float *x, float *u_req);

/**
 * Record x[k] and the command actually applied (after clamping, 0 while disabled) in the
 * history. Call once per tick after smrc_compute, or alone while the law is not in control.
 * Interrupt context.
 */
void smrc_record(smrc_t *st, const float *x, float u_applied);

/** Lag used by the last compute: N once a period of history exists, 1 before. */
int32_t smrc_lag(const smrc_t *st);

/** Convenience for simulations: compute, clamp to [u_min, u_max], record; returns applied u
 *  in *u_applied. Interrupt context. */
servo_err_t smrc_step(smrc_t *st, const float *x, float u_min, float u_max, float *u_applied);

#ifdef __cplusplus
}
#endif

#endif /* SMRC_H */
