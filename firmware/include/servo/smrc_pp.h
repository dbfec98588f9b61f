/* SPDX-License-Identifier: MIT */
/**
 * @file smrc_pp.h
 * @brief SMRC on an identified ARX(na, nb) model with a polynomial sliding surface that keeps
 *        the plant's zeros (no cancellation): the law for axes where (18) diverges.
 *
 * Model (na, nb <= SMRC_PP_ORDER_MAX):
 *   A(q^-1) y[k+1] = B(q^-1) u[k] + w,  A = 1 + a1 q^-1 + .. + a_na q^-na,
 *                                       B = b1 + b2 q^-1 + .. + b_nb q^-(nb-1).
 * With the lag L (1 or the period N) and the period difference d_L v[k] = v[k] - (P v)[k-L]
 * (P: the period read of smrc_period.h; identity for L = 1), the model in differences is
 *   A d_L y[k+1] = B d_L u[k] + d_L w     (a constant (L = 1) or periodic (L = N) w cancels).
 * The sliding variable of lag L is
 *   s_L[k] = S_L(q^-1) e[k] + q^-1 R_L(q^-1) d_L u[k],   e = y - r,  S_L = 1 + s_1 q^-1 + ..
 * (S_L on e[k] .. e[k-na], R_L on d_L u[k-1] .. d_L u[k-nb]), and the law asks
 *   s_L[k+1] = T(s_L[k]) - d*        (T: reaching law (2), as in (16)/(18))
 * with y[k+1] predicted through the difference model: y[k+1] = (P y)[k+1-L] + d_L y[k+1], so the
 * prediction error is d_L w[k] (the step-to-step or period-to-period disturbance, as in (18)).
 * On s = 0 the closed loop is  A R_L (1 - q^-L) + B S_L = 0 (P = identity): R_L, S_L come from
 * the design step (smrc_pp_design.h), which places these poles without dividing by B, so a
 * sampled zero outside the unit circle stays a zero of the loop instead of a pole of u.
 *
 * Law (18) is the special case R = 0, S = c2 + c1 q^-1 (its D = B S cancels the zero); the test
 * suite checks this form against smrc_arx for that case. The paper's operating point keeps
 * smrc_arx itself (bit-identical reproduction); this law runs where the design step finds (18)
 * unstable.
 *
 * s is in mm (S's leading coefficient is 1), so d[k] = s[k+1] - T(s[k]) + d* is the y prediction
 * error d_L w in mm, the same quantity Delta bounds for (18): the bounds (5)(8)(11) hold for s
 * unchanged; the design step restates what they mean for e.
 *
 * Storage: a ring of (y, u applied) per sample (2 floats), N + 1 + extra samples, plus short
 * rings of the last SMRC_PP_HIST values of e, d_1 y, d_1 u, d_N y, d_N u. Record pushes them
 * every tick (after compute or alone), so lag N engages with the differences of a full period.
 * First period and rest-before-start: as smrc_arx (lag 1 until the ring holds a period recorded
 * since the last smrc_pp_mark, and SMRC_PP_HIST more ticks so the d_N history is of that period;
 * before the first sample the axis was at rest: e[k-i] = e[k], differences 0).
 */
#ifndef SMRC_PP_H
#define SMRC_PP_H

#include <stdint.h>

#include "servo/delay_line.h"
#include "servo/smrc.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Largest na and nb. */
#define SMRC_PP_ORDER_MAX 4
/** Length of the short rings: S has up to na + 1 terms, R nb. */
#define SMRC_PP_HIST (SMRC_PP_ORDER_MAX + 1)


/** One lag's sliding surface. */
typedef struct {
    float s[SMRC_PP_HIST];      /**< S on e[k], e[k-1], .., e[k-na]; s[0] = 1 */
    float r[SMRC_PP_ORDER_MAX]; /**< R on d u[k-1], .., d u[k-nb] */
} smrc_pp_surface_t;

/** Configuration. */
typedef struct {
    int32_t na, nb;               /**< model orders, 1..SMRC_PP_ORDER_MAX */
    float a[SMRC_PP_ORDER_MAX];   /**< a1..a_na (0 beyond na) */
    float b[SMRC_PP_ORDER_MAX];   /**< b1..b_nb (0 beyond nb), mm/V */
    smrc_pp_surface_t lag1;       /**< surface of the lag-1 law (SMC, first period) */
    smrc_pp_surface_t lagn;       /**< surface of the lag-N law (unused for N = 1) */
    smrc_gains_t gains;           /**< rho, eps, delta, d*, N and its read */
} smrc_pp_config_t;

/** What one lag needs per tick (derived once per configuration; S(0) = 1). With the model
 *  folded in, s[k+1] with d u[k] = 0 is
 *    k_rest = (P y)[k+1-L] - r[k+1] + ka0 d y[k] + s1 e[k]
 *             + sum_i ke_i e[k-1-i] + ka_i d y[k-1-i] + kd_i d u[k-1-i]       (i = 0 .. 2)
 *  ka0 = -a1, ka_i = -a_{i+2}, ke_i = s_{i+2}, kd_i = r_{i+2} + b_{i+2}. The sums stop where
 *  the coefficients past them are all 0 (kernel). */
typedef struct {
    float se[SMRC_PP_ORDER_MAX];  /**< s_1 .. s_4 of S (on e[k-1] .. e[k-4]) */
    float sr[SMRC_PP_ORDER_MAX];  /**< r_1 .. r_4 of R (on d u[k-1] .. d u[k-4]) */
    float ka0;
    float ke[SMRC_PP_ORDER_MAX - 1];
    float ka[SMRC_PP_ORDER_MAX - 1];
    float kd[SMRC_PP_ORDER_MAX - 1];
    float inv_g;                  /**< 1 / (b1 + r1): d u[k]'s weight in s[k+1] */
    float dstar;                  /**< d* of this lag (lag 1: d* only when N = 1, as smrc_arx) */
    int32_t lag;                  /**< 1 or N */
    int32_t kernel;               /**< the sums' term counts: 2 (tu - 2) + (te - tu + 1), tu =
                                       max(na, nb, 2) terms of d y, d u, te = tu - 1 or tu of e */
} smrc_pp_lag_t;

/** One recorded tick of the short history, SMRC_PP_PAST_STRIDE floats: e[k] = y[k] - r[k], the
 *  lag-1 differences y[k] - y[k-1], u[k] - u[k-1], the lag-N differences y[k] - (P y)[k-N],
 *  u[k] - (P u)[k-N] (0 until the ring is full), at these offsets. */
#define SMRC_PP_PAST_E 0
#define SMRC_PP_PAST_D1Y 1
#define SMRC_PP_PAST_D1U 2
#define SMRC_PP_PAST_DNY 3
#define SMRC_PP_PAST_DNU 4
/** Floats between consecutive ticks of one field of the short history. */
#define SMRC_PP_PAST_STRIDE 5

/** Running state (static allocation by the owner). */
typedef struct {
    smrc_pp_config_t cfg;   /**< accepted configuration */
    smrc_pp_lag_t l1, ln;   /**< per-lag constants */
    float one_minus_rho;
    smrc_period_t per;      /**< the period read of gains */
    delay_line_t hist;      /**< per sample: y, u applied */
    int32_t fresh;          /**< samples recorded since the last mark (saturating) */
    int32_t fresh_lag_n;    /**< lag N once fresh reaches this; INT32_MAX for N = 1 */
    int32_t fresh_sat;      /**< where fresh saturates: the ring length + SMRC_PP_HIST */
    int32_t fresh_dn;       /**< d_N taken once fresh reaches this: the ring length (INT32_MAX
                                 for N = 1) */
    /* Short rings, stored twice so the last SMRC_PP_HIST ticks are contiguous: the tick of age i
     * (0 = the latest recorded tick, k-1 at compute time) at past[sh + i * SMRC_PP_PAST_STRIDE];
     * sh is a multiple of SMRC_PP_PAST_STRIDE below SMRC_PP_HIST * SMRC_PP_PAST_STRIDE; a push
     * writes two ticks. */
    int32_t sh;
    float past[2 * SMRC_PP_HIST * SMRC_PP_PAST_STRIDE];
    float y_last;           /**< y[k-1] (valid once a sample is recorded) */
    float u_last;           /**< u[k-1] applied */
    /* Period reads of the last compute (reused by its record): valid when tick.computed and
     * tick.lag > 1 (a compute at lag N since the last record). */
    float py_k_n;           /**< (P y)[k-N] */
    float pu_k_n;           /**< (P u)[k-N] */
    /* A filtered lag-N step's reads one tick ahead (issue 19): (P y)[k+1-N] and (P u)[k+1-N] of
     * the last step are the next step's (P y)[k-N] and (P u)[k-N], bit for bit (the same samples
     * and weights, summed in the same order); pk_ok nonzero: the last tick stepped at lag N and
     * was recorded (the record sets it; the step that uses it, a record without a lag-N step,
     * reset, configure, seed and mark clear it). */
    float pk_y;
    float pk_u;
    int32_t pk_ok;
    smrc_tick_t tick;       /**< s, lag, target, u_req of the last compute; the measured d */
} smrc_pp_t;

/** SERVO_OK or why cfg is not admissible with room for max_period samples. Any context. */
servo_err_t smrc_pp_validate(const smrc_pp_config_t *cfg, int32_t max_period);

/** Largest N that storage_floats of history can hold (N itself capped at SERVO_N_MAX). */
int32_t smrc_pp_max_period(int32_t storage_floats);

/** Validate, derive, bind storage, clear history. Refused: st untouched. Background context. */
servo_err_t smrc_pp_init(smrc_pp_t *st, const smrc_pp_config_t *cfg, float *storage,
                         int32_t storage_floats);

/**
 * Swap in a new configuration at a safe point; the history is kept when the model orders, N and
 * the period read are unchanged, cleared otherwise. Refused: st untouched. Interrupt blocked or
 * from it; O(1) unless the read changes (then the kernel is rebuilt).
 */
servo_err_t smrc_pp_configure(smrc_pp_t *st, const smrc_pp_config_t *cfg);

/** Forget the history: O(1) (the short history is written whole by the first record after it,
 *  and nothing reads it before). */
void smrc_pp_reset(smrc_pp_t *st);

/** Keep the history but engage lag N only after a period recorded from now (smrc_arx_mark). */
void smrc_pp_mark(smrc_pp_t *st);

/**
 * Start dst afresh from another instance's history, for two instances of which only the running
 * one records (the drive's SMC and tracking instances, issue 19; smrc_arx_seed for law (18)):
 * dst's ring holds src's samples of delays 2 and 1 (those src holds) from slot 0 on, its short
 * history src's e, d_1 y and d_1 u of the last SMRC_PP_ORDER_MAX ticks (all a step reads; the
 * oldest of the SMRC_PP_HIST slots is overwritten before it is read) and src's last y and u, so
 * its lag-1 step reads what it would have had it recorded every tick; then it is marked (fresh 0:
 * lag N only after a full ring and SMRC_PP_HIST more ticks recorded from now, which rewrite every
 * d_N value it reads, so src's are not copied) and its tick state reset (a record after no
 * compute leaves it so). dst != src, both configured. Interrupt context; O(SMRC_PP_ORDER_MAX).
 */
void smrc_pp_seed(smrc_pp_t *dst, const smrc_pp_t *src);

/**
 * u[k] from the measured y[k], r[k] and r[k+1]. Refuses a non-finite input or result
 * (SERVO_E_NOT_FINITE, nothing changes). Interrupt context, O(na + nb + taps).
 */
servo_err_t smrc_pp_compute(smrc_pp_t *st, float y, float r, float r_next, float *u_req);

/** Record y[k], r[k] and the command applied this tick (every tick the instance runs, or every
 *  tick of every mode; smrc_pp_seed for an instance that did not). d_N y and d_N u are taken only
 *  on a tick a lag-N step can read them at (a full ring recorded since the mark), 0 otherwise.
 *  Interrupt context. */
void smrc_pp_record(smrc_pp_t *st, float y, float r, float u_applied);

/** Samples of history held. Interrupt context. */
int32_t smrc_pp_history(const smrc_pp_t *st);

#ifdef __cplusplus
}
#endif

#endif /* SMRC_PP_H */
