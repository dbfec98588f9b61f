/* SPDX-License-Identifier: MIT */
/**
 * @file pid_tune.h
 * @brief The PID baseline tuned for any identified ARX(na, nb) axis by one rule stated here,
 *        with the loop's margins, peak sensitivity and exact closed-loop poles, and the
 *        feed-forward taken from the model's inverse.
 *
 * Model (na, nb in 1..PID_TUNE_ORDER_MAX, y mm, u V, sample time ts):
 *   y[k+1] + a1 y[k] + ... + a_na y[k+1-na] = b1 u[k] + ... + b_nb u[k+1-nb]
 *   G(z) = z^-1 B(z^-1) / A(z^-1),  A = 1 + a1 z^-1 + ...,  B = b1 + b2 z^-1 + ...
 *
 * Controller: exactly what firmware/src/pid.c computes (kr = 1, no saturation), on the
 * measurement y, with x = z^-1:
 *   C(x) = kp [ 1 + ki / (1 - x) + kd c1 (1 - x) / (1 + c2 x) ]
 *   c1 = 2 Ts / (Ts + 2 tau),  c2 = (Ts - 2 tau) / (Ts + 2 tau)     (pid_config_t's c1, c2)
 * i.e. a backward-Euler integrator on the error (I += kp ki e[k]) and the Tustin image of
 * kp Td s / (1 + tau s) on y, Td = kd Ts. The loop is L = C G; the closed-loop characteristic
 * polynomial is A(x) Dc(x) + x B(x) Nc(x) with C = Nc / Dc (the integrator factor (1 - x) is left
 * out when ki = 0 and the filter factor (1 + c2 x) when kd = 0: those states are then not
 * driven, so they are not poles of the loop; this is what lets tau = 0 with kd = 0 be checked).
 *
 * THE RULE (the same for every axis; pid_tune_opts_default gives its constants)
 *   A loop-shaping rule in the spirit of Astrom & Hagglund's MIGO (K. J. Astrom, T. Hagglund,
 *   "Advanced PID Control", ISA 2006, ch. 6-7: maximise performance subject to a bound on the
 *   peak sensitivity Ms), with the controller's shape tied to the crossover by fixed ratios
 *   (the classical lead/PI placement, e.g. Franklin, Powell & Workman, "Digital Control of
 *   Dynamic Systems", ch. 5-7), so that only the crossover frequency wc is searched:
 *   1. At a candidate crossover wc (rad/s):
 *        integral corner  Ti = 5 / wc              (ki = Ts / Ti; PI lag at wc: 11.3 deg)
 *        derivative lead of ratio beta, centred at wc: the P + D part
 *          1 + Td s / (1 + tau s) = (1 + (Td + tau) s) / (1 + tau s) has its zero at
 *          wc / sqrt(beta) and its pole at wc sqrt(beta) (maximum phase asin((beta-1)/(beta+1))
 *          at wc: 36.9, 53.1, 61.9 deg for beta = 4, 9, 16), so
 *          tau = 1 / (sqrt(beta) wc), Td = sqrt(beta) / wc - tau;
 *        the filter is capped below Nyquist: tau >= Ts / 2 (the Tustin pole (2 tau - Ts) /
 *          (2 tau + Ts) stays in [0, 1); the zero is kept where it was, Td = sqrt(beta)/wc - tau,
 *          and the candidate is dropped if Td <= 0);
 *        kp such that |L(e^{j wc Ts})| = 1.
 *   2. The candidate is admissible when the closed loop is stable (all roots of the
 *      characteristic polynomial, found by Aberth-Ehrlich iteration, have |z| < 1), every gain
 *      crossover has phase margin >= 45 deg, the gain margin is >= 6 dB and Ms <= 2.
 *   3. For each lead ratio of the ladder beta = 0 (no D: PI), 4, 9, 16, the largest admissible
 *      wc is found on a logarithmic grid of wc Ts in [1e-4, 2] rad/sample (48 per decade,
 *      searched downwards from the top).
 *   4. D is used only when it pays: start from PI; walk up the ladder and move to a larger beta
 *      only if its crossover is more than 1.25 times that of the current choice (or the current
 *      one has none). The derivative multiplies the encoder noise by about beta at high
 *      frequency, so a few percent of bandwidth does not buy it.
 *   5. No admissible candidate: refused (rc -1 and the reason).
 *   Why not pole placement: with identified models whose zeros may lie outside the unit circle
 *   (a fast current-mode axis fitted through quantisation noise, see the tests) the placed
 *   poles carry no robustness guarantee, while the Ms bound does (Ms <= 2 alone implies
 *   GM >= 6 dB and PM >= 29 deg); the search is cheap and every candidate is verified exactly.
 *
 * Margins (computed on L(e^{jw Ts}), w in (0, pi/Ts], on a dense logarithmic grid with every
 * crossing refined by bisection and the sensitivity peak by golden section):
 *   PM: the smallest, over all gain crossovers |L| = 1, angle between L and -1 (0..180 deg);
 *   GM: the smallest 1/|L| over the crossings of the negative real axis with |L| < 1 (the gain
 *       increase the loop tolerates), +INFINITY if none;
 *   gm_low_db: the smallest |L| over the crossings with |L| > 1 (the gain *reduction* a
 *       conditionally stable loop tolerates, e.g. a double integrator with PI), +INFINITY if none;
 *   Ms: max 1 / |1 + L|.
 *
 * Feed-forward (pid.c: u += kff_v (r[k+1] - r[k]) + kff_a (r[k+1] - 2 r[k] + r[k-1])):
 *   the inverse model u[k] = A(q^-1) / B(q^-1) r[k+1] written in the backward difference
 *   d = 1 - q^-1 (so r[k+1] - r[k] = d r[k+1] and r[k+1] - 2 r[k] + r[k-1] = d^2 r[k+1]) and
 *   expanded, with A(1 - d) = sum alpha_m d^m, B(1 - d) = sum beta_m d^m:
 *     A / B = h0 + h1 d + h2 d^2 + ...,  h0 = alpha0 / beta0,  h1 = (alpha1 - h0 beta1) / beta0,
 *     h2 = (alpha2 - h0 beta2 - h1 beta1) / beta0;
 *   h1 is the velocity and h2 the acceleration term (kff_v = h1, kff_a = h2 for a PI; with D
 *   see the compensation below).
 *   h0 = A(1) / B(1) is a position feed-forward pid.c does not have: 0 for an integrating axis
 *   (A(1) = 0), tiny for an identified one (reported as ff_pos; the integrator takes it).
 *   Velocity mode, ARX(2,2) with 1 + a1 + a2 = 0: alpha = (0, 1 - a2, a2), beta = (b1 + b2, -b2),
 *   so h1 = (1 - a2) / (b1 + b2) and h2 = (a2 + b2 h1) / (b1 + b2): today's kv and ka.
 *   Current mode, A = (1 - q^-1)^2 A'(q^-1): alpha0 = alpha1 = 0, alpha2 = A'(1), so
 *   h1 = 0 and h2 = A'(1) / B(1) (the inverse of the axis' gain from volts to
 *   acceleration, per sample^2); an identified current-mode model with a damping pole p < 1,
 *   A = (1 - q^-1)(1 - p q^-1), has one integrator only and gives h1 = (1 - p) / B(1) > 0.
 *   The d^3 and higher terms (jerk) are dropped: a reference entered with a velocity step
 *   leaves a transient the feedback removes; a bounded-acceleration profile is inverted well.
 *   Derivative on the measurement: pid.c's D path acts on y, not on e, so when y follows r it
 *   outputs -kp D(q) y[k] with D = kd c1 d / (1 + c2 - c2 d) = kd d (1 + (1/2 - tau/Ts) d + ...)
 *   and y[k] = (1 - d) r[k+1]: -kp kd [d - (1/2 + tau/Ts) d^2] r[k+1]. The feed-forward pays it
 *   back, so pid_tune's gains for pid_config_t are
 *     kff_v = h1 + kp kd,   kff_a = h2 - kp kd (1/2 + tau/Ts)
 *   (= h1, h2 for a PI, kd = 0, which is today's case); h1, h2 alone are ff_model_v, ff_model_a.
 */
#ifndef SIM_PID_TUNE_H
#define SIM_PID_TUNE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Largest na, nb. */
#define PID_TUNE_ORDER_MAX 4
/** Largest degree of the closed-loop characteristic polynomial (max(na, nb) + 2). */
#define PID_TUNE_POLES_MAX (PID_TUNE_ORDER_MAX + 2)

/** The rule's constants; pid_tune_opts_default() sets the rule stated above. */
typedef struct {
    double pm_min_deg;        /**< 45 */
    double gm_min_db;         /**< 6 */
    double ms_max;            /**< 2 */
    double ti_wc;             /**< Ti = ti_wc / wc: 5 */
    int32_t use_d;            /**< 1: the lead ladder 4, 9, 16 may be used; 0: PI only */
    double d_gain_min;        /**< a larger lead ratio must raise wc by this factor: 1.25 */
    double wc_ts_min;         /**< grid of wc Ts (rad/sample): 1e-4 .. */
    double wc_ts_max;         /**< .. 2 */
    int32_t grid_per_decade;  /**< 48 */
} pid_tune_opts_t;

/** Gains in pid_config_t's units and what the loop achieves. */
typedef struct {
    double kp;           /**< V/mm */
    double ki;           /**< per sample (Ts / Ti) */
    double kd;           /**< samples (Td / Ts) */
    double d_tau_s;      /**< derivative filter time constant, s (Ts / 2 when kd = 0: inert) */
    double c1, c2;       /**< pid_config_t's c1, c2 from d_tau_s */
    double kff_v;        /**< V per (mm per sample): for pid_config_t (with the D compensation) */
    double kff_a;        /**< V per (mm per sample^2): for pid_config_t */
    double ff_model_v;   /**< h1: the inverse model's velocity term alone (= kff_v when kd = 0) */
    double ff_model_a;   /**< h2: the inverse model's acceleration term alone */
    double ff_pos;       /**< h0 = A(1)/B(1): position term of the inverse, not applied by pid.c */
    double lead_ratio;   /**< beta of the rule, 0: PI */
    double crossover_hz; /**< the gain crossover (tuned: the design wc; analysed: the highest) */
    double pm_deg;       /**< phase margin (smallest over the gain crossovers) */
    double gm_db;        /**< gain margin (increase), +INFINITY when L never crosses (-1, 0) */
    double gm_low_db;    /**< gain-reduction margin of a conditionally stable loop, or +INFINITY */
    double ms;           /**< peak sensitivity */
    double max_pole;     /**< largest |z| of the closed-loop poles */
    int32_t stable;      /**< 1: all closed-loop poles |z| < 1 */
    int32_t n_poles;     /**< degree of the characteristic polynomial */
    double pole_re[PID_TUNE_POLES_MAX];
    double pole_im[PID_TUNE_POLES_MAX];
} pid_tune_result_t;

/** The rule's constants (above). */
void pid_tune_opts_default(pid_tune_opts_t *opts);

/**
 * Tune by the rule (opts NULL: the default rule). Returns 0 and fills *out, or -1 with the reason
 * in err and *out untouched: na or nb outside 1..PID_TUNE_ORDER_MAX, ts_s not > 0, a non-finite
 * coefficient, b all zero or B(1) = 0 (no feed-forward, no DC path), or no crossover on the grid
 * meets the constraints.
 */
int pid_tune(const double *a, int32_t na, const double *b, int32_t nb, double ts_s,
             const pid_tune_opts_t *opts, pid_tune_result_t *out, char *err, size_t err_len);

/**
 * The same analysis for given gains (e.g. today's fixed kp 1.3, ki 0.02, kd 0): margins, Ms,
 * poles and the feed-forward, without any constraint. Returns 0, or -1 with the reason in err
 * (bad model or gains: kp <= 0, ki or kd < 0, d_tau_s < 0, kd > 0 with d_tau_s = 0) and *out
 * untouched. An unstable loop is not an error: out->stable = 0.
 */
int pid_tune_analyse(const double *a, int32_t na, const double *b, int32_t nb, double ts_s,
                     double kp, double ki, double kd, double d_tau_s, pid_tune_result_t *out,
                     char *err, size_t err_len);

/**
 * The feed-forward of the inverse model alone (h1, h2, h0 above: the kff_v, kff_a of a loop
 * without D). Returns 0, or -1 when B(1) = 0 or the model is not admissible.
 */
int pid_tune_feed_forward(const double *a, int32_t na, const double *b, int32_t nb,
                          double *kff_v, double *kff_a, double *ff_pos);

#ifdef __cplusplus
}
#endif

#endif /* SIM_PID_TUNE_H */
