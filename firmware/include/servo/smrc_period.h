/* SPDX-License-Identifier: MIT */
/**
 * @file smrc_period.h
 * @brief How the repetitive laws read one period back: the paper's v[k-N], or a Q-filtered and
 *        (for a period that is not a whole number of ticks) interpolated read of the stored period.
 *
 * The paper's laws (4) and (18) read every period term at exactly N ticks back: u[k-N],
 * x[k-N] (or y[k-N], y[k-1-N], u[k-1-N]) and s[k+1-N]. This module replaces that read, for every
 * period term alike, by one linear operator P on the stored history:
 *
 *   (P v)[k - N] = sum_j h_j v[k - (N - lead + j)],   j = 0 .. taps - 1,
 *
 * with the kernel h = q (*) l: q the zero-phase FIR of Tomizuka's robust repetitive control
 * (symmetric, sum 1, taps -M..M: the look-ahead v[k-N+M] is in the ring because it holds the whole
 * period), l the interpolation for a period of N + f ticks (0 <= f < 1; l = [1] when f = 0): linear,
 * [1 - f, f] between the samples N and N + 1 ticks back, or cubic Lagrange through N - 1 .. N + 2
 * (flatter: its gain at the harmonics stays nearer 1, which matters when a Q filter already
 * attenuates them; the README measures both).
 *
 * Because P is applied to every period term of the law, the same derivation as the paper's gives
 * the ideal switching dynamics (3) with a new disturbance term:
 *   law (4):  s[k+1] = T(s[k]) + c^T b (w[k] - (P w)[k-N])
 *   law (18): s[k+1] = T(s[k]) + c2 (xi[k] - (P xi)[k-N])
 * so the bounds (AL, QSM, MDR) hold with Delta now bounding |d[k] - d*| for this d[k]. For a periodic
 * disturbance of period N + f the difference is (1 - Q) acting on it: small at the low harmonics,
 * up to the whole harmonic where Q's gain falls to zero (Nyquist for fir3). For measurement noise
 * (which enters xi through y) the period memory no longer adds every period's noise at full weight:
 * Q's gain below 1 at the high harmonics is the forgetting.
 *
 * P = identity (no Q filter, f = 0) is the paper's read and the laws keep their original code for
 * it, so every figure of the paper's reproduction is unchanged to the bit.
 * Any context: pure functions, O(taps).
 */
#ifndef SMRC_PERIOD_H
#define SMRC_PERIOD_H

#include <stdint.h>

#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Q filters on the period memory. Values are part of the drive's parameter table: append only. */
typedef enum {
    SMRC_Q_OFF = 0,   /**< q = 1: the paper's law */
    SMRC_Q_FIR3 = 1,  /**< q = (z^-1 + 2 + z)/4: gain cos^2(pi f Ts), zero at Nyquist */
    SMRC_Q_FIR5 = 2,  /**< q = (z^-2 + 4 z^-1 + 6 + 4 z + z^2)/16: fir3 twice, gain cos^4(pi f Ts) */
    SMRC_Q_FIR9 = 3,  /**< 9 taps, Hamming-windowed sinc with cutoff 0.22 / Ts: flat to 0.1 / Ts
                           (gain > 0.95), below 0.02 from 0.35 / Ts to Nyquist */
    SMRC_Q_FIR13 = 4, /**< 13 taps, Hamming-windowed sinc with cutoff 0.2 / Ts: gain 0.95 at
                           0.1 / Ts, below 0.05 from 0.3 / Ts on */
    SMRC_Q_COUNT
} smrc_q_t;

/** Interpolation of a fractional period. Values are part of the laws' gains: append only. */
typedef enum {
    SMRC_INTERP_LINEAR = 0, /**< [1 - f, f] at delays N, N + 1 */
    SMRC_INTERP_CUBIC = 1,  /**< Lagrange through delays N - 1 .. N + 2 */
    SMRC_INTERP_COUNT
} smrc_interp_t;

/** Half-width M of the widest Q filter. */
#define SMRC_Q_HALF_MAX 6
/** Most taps of a kernel: 2 M + 1 of Q, three more for the cubic interpolation. */
#define SMRC_PERIOD_TAPS_MAX (2 * SMRC_Q_HALF_MAX + 4)
/** Most samples a law needs beyond N: M on the far side, two more for the cubic interpolation. */
#define SMRC_PERIOD_EXTRA_MAX (SMRC_Q_HALF_MAX + 2)

/** The period read of one configuration. */
typedef struct {
    int32_t identity; /**< 1: h = [1] at delay N (the paper's read; the laws' original code) */
    int32_t lead;     /**< the kernel starts at delay N - lead: M, + 1 for the cubic */
    int32_t taps;     /**< kernel length: 2 M + 1, + 1 (linear) or + 3 (cubic) when f > 0 */
    int32_t extra;    /**< samples needed beyond delay N: taps - 1 - lead */
    float h[SMRC_PERIOD_TAPS_MAX]; /**< h_j at delay N - lead + j (0 beyond taps) */
    float hz[SMRC_PERIOD_TAPS_MAX + 4]; /**< h with two zeros in front: hz[j + 2] = h_j, so shifted
                                             windows need no bounds test */
} smrc_period_t;

/** Half-width M of Q filter q, or -1 when q is not a smrc_q_t. */
int32_t smrc_q_half(int32_t q);

/** Name of Q filter q ("off", "fir3", "fir5"), or NULL when unknown. */
const char *smrc_q_name(int32_t q);

/** Parse a Q filter name; SERVO_E_UNKNOWN (q untouched) when it is not one. */
servo_err_t smrc_q_parse(const char *name, int32_t *q);

/**
 * Whether Q filter q and period fraction frac make a read, and its shape without the kernel (for
 * validation on a shallow stack): SERVO_OK with *min_n (smrc_period_min_n) and *extra, or the
 * reason smrc_period_make gives (outputs untouched).
 */
servo_err_t smrc_period_check(int32_t q, float frac, int32_t interp, int32_t *min_n,
                              int32_t *extra);

/**
 * The kernel for Q filter q, period fraction frac and interpolation interp (smrc_interp_t; unused
 * when frac = 0): SERVO_OK, or SERVO_E_RANGE (q or interp unknown), SERVO_E_NOT_FINITE /
 * SERVO_E_RANGE (frac not in [0, 1)); out untouched when refused.
 */
servo_err_t smrc_period_make(int32_t q, float frac, int32_t interp, smrc_period_t *out);

/**
 * The smallest whole period N the kernel can be read with: the nearest tap of the s[k+1-N] term,
 * N - 1 - lead ticks back, must be a recorded sample (>= 1). 1 for the identity read.
 */
int32_t smrc_period_min_n(const smrc_period_t *p);

#ifdef __cplusplus
}
#endif

#endif /* SMRC_PERIOD_H */
