/* SPDX-License-Identifier: MIT */
/**
 * @file smrc_pp_design.h
 * @brief The design step: identified ARX(na, nb) model + Ts + requested sliding dynamics ->
 *        the surfaces of smrc_pp.h (or the verdict that law (18) is stable and runs as it is),
 *        the Q filter the period memory needs, and the bounds restated for the surface.
 *
 * Sliding dynamics requested (smrc_pp_spec_t): one dominant real pole at
 * z_p = exp(-2 pi pole_hz Ts) (the paper's c1 = -0.5 at 100 Hz is pole_hz = 11.03 Hz), the zeros of
 * B inside |z| < cancel_radius and the positive real ones below SMRC_PP_CANCEL_POS_MAX (well damped:
 * cancelling them is what (18) does), and
 * every other pole at z = 0 (deadbeat) or at z_p (extra_at_pole). Zeros outside the radius are kept:
 * they stay zeros of the loop. The characteristic polynomials placed (D monic, q^-1 powers):
 *   lag 1 (SMC, first period):  A (1 - q^-1) R1 + B S1 = D1,  deg D1 = na + nb
 *   lag N (period memory):      A R_N + B S_N = D_N,          deg D_N = na + nb - 1
 * solved as Sylvester systems (unique when A (1 - q^-1) and B share no root: else refused,
 * SERVO_E_UNCONTROLLABLE), then scaled so S(0) = 1 (s in mm; refused if S(0) = 0).
 * The closed loop of the lag-N law is D_N - A R_N Q q^-N (Q: the zero-phase filter on the period
 * memory), stable when the learning operator H = A R_N / D_N satisfies max_w |Q H| < 1 (small gain,
 * sufficient): with a zero outside the unit circle max |H| >= 1 (maximum modulus), so the Q filter
 * is part of the design. spec q_filter = SMRC_PP_Q_AUTO takes the first of off, fir9, fir13, fir3,
 * fir5 (ordered by their gain at 0.1/Ts: the mildest first) with max |Q H| <= SMRC_PP_LEARN_MAX;
 * none: SERVO_E_UNSTABLE. A given q_filter is checked and refused the same way.
 *
 * Bounds restated (the s-bounds (5)(8)(11) of smc_bounds.h hold unchanged: s[k+1] = T(s[k]) + d,
 * d the y prediction error in mm): from s = S e + q^-1 R d_L u and the model,
 *   lag 1: e = (B s + R d_1 w) / D1          -> |e| <= e_s1 |s|max + e_d1 Delta1
 *   lag N: e = (B s + R d_N w) / (D_N (1 - H Q q^-N))
 *                                            -> |e| <= (e_sn |s|max + e_dn Delta) / (1 - h1)
 * with e_s1 = ||B/D1||_1, e_d1 = ||R1/D1||_1, e_sn = ||B/D_N||_1, e_dn = ||R_N/D_N||_1 and
 * h1 = ||Q H||_1 (l1 norms of impulse responses; the lag-N bound only when h1 < 1). For (18)
 * (R = 0, S = 1 + c1 q^-1) both reduce to |e| <= |s|max / (1 - |c1|), today's guard.
 * Any context (pure, float, bounded: no allocation); it runs in the background on the target.
 */
#ifndef SMRC_PP_DESIGN_H
#define SMRC_PP_DESIGN_H

#include <stdint.h>

#include "servo/servo_err.h"
#include "servo/smrc_period.h"
#include "servo/smrc_pp.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Positive real zeros below this are cancelled whatever cancel_radius (a slow, non-oscillating
 *  mode of u; the ARX fit puts such zeros where a fraction of a tick of latency is). */
#define SMRC_PP_CANCEL_POS_MAX 0.9f
/** When no design at the spec's cancel radius has a stable period memory, the radius widens by
 *  this step up to SMRC_PP_RADIUS_MAX (a well-damped zero is cancelled rather than the law
 *  refused); at most SMRC_PP_RADIUS_TRIES designs. The radius used is in the result. */
#define SMRC_PP_RADIUS_STEP 0.1f
#define SMRC_PP_RADIUS_MAX 0.9f
#define SMRC_PP_RADIUS_TRIES 10
/** Law (18) runs (use_arx) on an ARX(2,2) model whose zero -b2/b1 lies inside this radius: the
 *  paper's operating point (0.383) and its neighbours, where (18) is measured best. */
#define SMRC_PP_ARX_RADIUS 0.5f
/** Let the design choose the Q filter. */
#define SMRC_PP_Q_AUTO (-1)
/** Largest max_w |Q H| the design accepts: a 10 % margin below the small-gain limit 1. */
#define SMRC_PP_LEARN_MAX 0.9f
/** Points of the frequency grid on [0, pi] for the learning operator. */
#define SMRC_PP_GRID 256
/** Impulse-response length for the l1 norms (samples): the slowest pole the search places is
 *  11 Hz at 10 kHz, z = 0.9931, whose tail after 2048 samples is below 1e-6 of its start. */
#define SMRC_PP_IMPULSE_LEN 2048

/** Auto pole search: start (Hz: -ln(0.5) / (2 pi 0.01 s), the paper's c1 = -0.5 at 100 Hz), step
 *  factor, and the l1 learning gain it must reach. */
#define SMRC_PP_POLE_HZ_MIN 11.0318f
#define SMRC_PP_POLE_STEP 1.1f
#define SMRC_PP_H1_MAX 0.8f
/** Bound on the search: 11 Hz x 1.1^80 is beyond every Nyquist the drive accepts (40 kHz). */
#define SMRC_PP_POLE_STEPS_MAX 80

/** The requested sliding dynamics. */
typedef struct {
    float pole_hz;        /**< dominant sliding pole, Hz (below Nyquist); 0 = auto: the slowest
                               from SMRC_PP_POLE_HZ_MIN up with ||Q H||_1 <= SMRC_PP_H1_MAX, or
                               when none reaches it, the slowest admissible one */
    float cancel_radius;  /**< zeros of B with |z| below this are cancelled, [0, 1) */
    int32_t extra_at_pole;/**< 0: the other poles at z = 0; 1: at z_p */
    int32_t q_filter;     /**< smrc_q_t, or SMRC_PP_Q_AUTO */
} smrc_pp_spec_t;

/** Defaults: pole auto, cancel radius 0.2 (measured, axes_bench: cancelling the default axis's
 *  -0.33 zero of its ARX(2,4) model costs 8.3 / 3.11 um against 6.8 / 2.12 um kept; a negative
 *  real zero cancelled is an alternating mode of u), deadbeat rest, Q auto. */
void smrc_pp_spec_default(smrc_pp_spec_t *spec);

/** The model the design takes (the smrc_pp.h convention). */
typedef struct {
    int32_t na, nb;
    float a[SMRC_PP_ORDER_MAX];
    float b[SMRC_PP_ORDER_MAX];
} smrc_pp_model_t;

/** What the design produced. */
typedef struct {
    int32_t use_arx;          /**< 1: na = nb = 2 and |b2/b1| < SMRC_PP_ARX_RADIUS: law (18) */
    smrc_pp_surface_t lag1;   /**< surfaces for smrc_pp (also filled when use_arx) */
    smrc_pp_surface_t lagn;
    float pole_hz;            /**< the dominant pole, Hz (the one chosen when auto) */
    float cancel_radius;      /**< the cancel radius the design took (>= the spec's) */
    float z_pole;             /**< the dominant pole in z */
    int32_t n_zeros;          /**< nb - 1 */
    float zero_re[SMRC_PP_ORDER_MAX - 1];
    float zero_im[SMRC_PP_ORDER_MAX - 1];
    int32_t n_cancelled;      /**< zeros inside cancel_radius */
    float max_root_1;         /**< largest |root| of A (1 - q^-1) R1 + B S1 recomputed from the
                                   solution (verification: the placed poles) */
    float max_root_n;         /**< the same for A R_N + B S_N */
    float learn_q[SMRC_Q_COUNT]; /**< max_w |Q H| for every Q filter */
    int32_t q_filter;         /**< the Q filter chosen or checked */
    float learn;              /**< max_w |Q H| of q_filter */
    float h1;                 /**< ||Q H||_1 of q_filter */
    float e_s1, e_d1;         /**< lag-1 bound gains */
    float e_sn, e_dn;         /**< lag-N bound gains (before the 1/(1 - h1)) */
} smrc_pp_design_t;

/**
 * Design for model m at sample time ts_s with spec. SERVO_OK and *out, or the reason (*out
 * untouched): SERVO_E_NOT_FINITE / SERVO_E_NX_RANGE / SERVO_E_RANGE (bad model or spec),
 * SERVO_E_CB_ZERO (b1 = 0 or S(0) = 0), SERVO_E_UNCONTROLLABLE (A (1 - q^-1) and B share a
 * root), SERVO_E_UNSTABLE (no admissible Q filter, or the given one, keeps max |Q H| <=
 * SMRC_PP_LEARN_MAX, or the placed poles did not come back inside the unit circle).
 */
servo_err_t smrc_pp_design(const smrc_pp_model_t *m, float ts_s, const smrc_pp_spec_t *spec,
                           smrc_pp_design_t *out);

/**
 * The law's configuration from model m, design d and gains g (N, its read, the reaching law):
 * the model, both surfaces, g; the Q filter of g replaced by the design's when N > 1 (the design
 * chose or checked it). Any context.
 */
void smrc_pp_config_make(const smrc_pp_model_t *m, const smrc_pp_design_t *d, const smrc_gains_t *g,
                         smrc_pp_config_t *out);

/** Bound on |e| at lag 1 for s-band s_band and step disturbance bound delta1 (mm). */
float smrc_pp_e_bound_lag1(const smrc_pp_design_t *d, float s_band, float delta1);

/** Bound on |e| at lag N (mm); -1 when h1 >= 1 (no bound from this argument). */
float smrc_pp_e_bound_lagn(const smrc_pp_design_t *d, float s_band, float delta);

/**
 * Roots of the real polynomial p[0] z^deg + p[1] z^(deg-1) + .. + p[deg] (p[0] != 0, deg <= 8),
 * Durand-Kerner iterations in float. Returns the number of roots (deg) or -1 when not converged.
 */
int32_t smrc_pp_roots(const float *p, int32_t deg, float *re, float *im);

#ifdef __cplusplus
}
#endif

#endif /* SMRC_PP_DESIGN_H */
