/* SPDX-License-Identifier: MIT */
/**
 * @file smrc_arx.h
 * @brief SMRC law (18) for the PMSLM's identified ARX(2,2) model
 *        y[k+1] + a1 y[k] + a2 y[k-1] = b1 u[k] + b2 u[k-1] + xi[k],
 *        with the error state e[k] = [y[k-1] - r[k-1], y[k] - r[k]], s = c1 e1 + c2 e2,
 *        A = [[0, 1], [-a2, -a1]], b = [0, b1], so c^T b = c2 b1.
 *
 * Law (18) is law (4) on the error model plus the feed-forward of the reference. Expanding
 * s[k+1-N] + c^T A e[k-N] and the feed-forward's r[k-N-1], r[k-N], r[k+1-N] terms, the
 * reference history cancels exactly against the error history and only the output remains:
 *
 *   u[k] = u[k-N] + (c2 b1)^-1 [ T(s[k]) - c1 e2[k] ]
 *        + b1^-1 [ r[k+1] - y[k+1-N] + a1 (y[k] - y[k-N]) + a2 (y[k-1] - y[k-1-N])
 *                  - b2 (u[k-1] - u[k-1-N]) ],      T(s) = (1-rho) s - eps s/(|s|+delta) - d*
 *
 * So one period of history is a ring of (y, u applied): 2 floats = 8 bytes per sample, against
 * 4 floats (e1, e2, u, r) for (18) kept literally with the general law. The test suite checks
 * this form against (18) written out term by term.
 *
 * The same code with N = 1 is the SMC (16) on the error model (the paper's positioning law).
 * First period and the rest-before-start rule: as for smrc.h (lag 1 until N + 1 samples exist,
 * counted from the last smrc_arx_mark;
 * before the first sample y[k-1] = y[k-2] = y[k], u = 0, r[k-1] = r[k]).
 *
 * The step (issue 9): compute reads y[k-1], u[k-1] and, at lag N (ring full), y[k+1-N], y[k-N],
 * u[k-N], y[k-1-N], u[k-1-N] straight from the ring head, runs the reaching law inline with
 * 1 - rho and the lag-1 d* taken from the configuration, and checks only u for finiteness: y and
 * r reach u through e2 = y - r and s (c2 != 0 since |c2 b1| > 0), r[k+1] through the
 * feed-forward, each by + - and products with finite gains (0 x Inf is NaN too), and the
 * reaching law maps a non-finite s to NaN (Inf/Inf in s/(|s| + delta), and NaN stays NaN), so a
 * NaN or Inf input always makes u NaN or Inf and is refused with nothing changed, as is a finite
 * input that overflows.
 * Record pushes (y, u) with a width-2 store. Every float operation is the one the term-by-term
 * form performs, in the same order, so the results are bit-identical to it
 * (tests/unit/test_smrc_arx_lockstep.cpp runs both in lockstep).
 */
#ifndef SMRC_ARX_H
#define SMRC_ARX_H

#include <stdint.h>

#include "servo/delay_line.h"
#include "servo/smrc.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Floats of history storage the ARX law needs for period n_period. */
#define SMRC_ARX_HIST_FLOATS(n_period) (2 * ((int32_t)(n_period) + 1))

/** Configuration of the ARX(2,2) error-model law. */
typedef struct {
    float a1, a2, b1, b2; /**< identified model (paper: -0.8699, -0.1301, 0.5099, 0.1952) */
    float c1, c2;         /**< sliding vector on [e[k-1], e[k]] (paper: -0.5, 1) */
    smrc_gains_t gains;   /**< rho, eps, delta, d*, N */
} smrc_arx_config_t;

/** Running state (static allocation by the owner). */
typedef struct {
    smrc_arx_config_t cfg;  /**< accepted configuration */
    float inv_c2b1;         /**< 1/(c2 b1), once per accepted configuration */
    float inv_b1;           /**< 1/b1, once per accepted configuration */
    float one_minus_rho;    /**< 1 - rho, once per accepted configuration (the same float as
                                 computing it per tick) */
    float dstar_lag1;       /**< d* used with lag 1: d* when N = 1 (the SMC's own d1*), 0 when
                                 N > 1 (the start-up SMC, d1* = 0) */
    int32_t fresh_lag_n;    /**< lag N with the paper's read once fresh reaches this: N + 1
                                 when N > 1; never (INT32_MAX) for N = 1 or a filtered read */
    int32_t fresh_lag_filtered; /**< lag N with the filtered read once fresh reaches this: the
                                 ring length N + 1 + extra; never for the paper's read */
    delay_line_t hist;      /**< per sample: y, u applied */
    int32_t fresh;          /**< samples recorded since the last smrc_arx_mark (saturating at the
                                 ring length, N + 1 with the paper's read; never above hist.count) */
    float r_prev;           /**< r[k-1] of the sample last recorded */
    float e;                /**< e2[k] = y[k] - r[k] of the last compute */
    smrc_tick_t tick;       /**< s, lag, target, u_req of the last compute; the measured d */
    smrc_period_t per;      /**< the period read of gains (identity: the paper's code) */
} smrc_arx_t;

/** SERVO_OK or why cfg is not admissible with room for max_period samples. Any context. */
servo_err_t smrc_arx_validate(const smrc_arx_config_t *cfg, int32_t max_period);

/** Largest N that storage_floats of history can hold. Any context. */
int32_t smrc_arx_max_period(int32_t storage_floats);

/** Validate, derive the inverses, bind storage, clear history. Refused: st untouched. */
servo_err_t smrc_arx_init(smrc_arx_t *st, const smrc_arx_config_t *cfg, float *storage,
                          int32_t storage_floats);

/**
 * Swap in a new configuration at a safe point; the history is kept when N is unchanged and
 * cleared otherwise. Refused: st untouched. Call with the control interrupt blocked or from it.
 */
servo_err_t smrc_arx_configure(smrc_arx_t *st, const smrc_arx_config_t *cfg);

/** Forget the history. O(1). */
void smrc_arx_reset(smrc_arx_t *st);

/**
 * Keep the history but let lag N engage only once N + 1 samples recorded after this call exist
 * (the lag-1 terms still use the older samples, so the command does not jump). For a caller whose
 * older history came from another regime, where d[k] - d[k-N] is not bounded by Delta. O(1);
 * interrupt context.
 */
void smrc_arx_mark(smrc_arx_t *st);

/**
 * Start dst afresh from another instance's history: what smrc_arx_reset(dst), then
 * smrc_arx_record of src's samples of delays 2 and 1 (those src holds) with r = src's r[k-1], then
 * smrc_arx_mark(dst) leave, field for field and slot for slot, without the calls. For two
 * instances of which only the running one records (the drive's SMC and tracking instances): the
 * one that runs next gets all its lag-1 step reads. dst != src. Interrupt context; O(1).
 */
void smrc_arx_seed(smrc_arx_t *dst, const smrc_arx_t *src);

/**
 * u[k] from the measured y[k], the reference r[k] and the next reference r[k+1].
 * Refuses non-finite inputs or result (nothing changes). Interrupt context, O(1) in N.
 */
servo_err_t smrc_arx_compute(smrc_arx_t *st, float y, float r, float r_next, float *u_req);

/**
 * Record y[k], r[k] and the command actually applied this tick. Call every tick, in every
 * mode, after smrc_arx_compute or alone. Interrupt context.
 */
void smrc_arx_record(smrc_arx_t *st, float y, float r, float u_applied);

/** smrc_arx_record, inline (the drive's interrupt records the running instance every tick: no
 *  call).
 *  The same operations: smrc_arx_record is this. Interrupt context.
 *  The push (delay_line_push2) with its count folded into fresh's update: both saturate at the
 *  ring length, and fresh <= count always (a mark zeroes fresh alone, a reset both, a record
 *  raises each one below the length), so a saturated fresh means a full ring: one comparison
 *  once the ring is full and a period has been recorded since the mark. */
static inline void smrc_arx_record_inline(smrc_arx_t *st, float y, float r, float u_applied)
{
    const int32_t len = st->hist.length;
    delay_line_put2(&st->hist, y, u_applied);
    if (st->fresh < len) {
        st->fresh++;
        if (st->hist.count < len) {
            st->hist.count++;
        }
    }
    st->r_prev = r;
    smrc_tick_recorded(&st->tick, u_applied);
}

/** Samples of history held (0..N+1). Interrupt context. */
int32_t smrc_arx_history(const smrc_arx_t *st);

#ifdef __cplusplus
}
#endif

#endif /* SMRC_ARX_H */
