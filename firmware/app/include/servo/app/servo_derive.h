/* SPDX-License-Identifier: MIT */
/**
 * @file servo_derive.h
 * @brief Pure derivations of the drive: from the parameters (and the tracking request) to the
 *        run-time configuration the control interrupt uses, and the checks that decide whether a
 *        parameter set or a tracking request fits the control rate. No HAL, no state: any
 *        context, unit tested on their own. The background calls them; the interrupt only ever
 *        sees their result (servo_rt_t) through the configuration handover (servo_link.h).
 */
#ifndef SERVO_APP_SERVO_DERIVE_H
#define SERVO_APP_SERVO_DERIVE_H

#include <stdint.h>

#include "servo/app/excite.h"
#include "servo/app/move_profile.h"
#include "servo/app/params.h"
#include "servo/servo_err.h"
#include "servo/smrc_arx.h"
#include "servo/smrc_pp.h"
#include "servo/smrc_pp_design.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A configured tracking path (not a parameter: not saved). */
typedef struct {
    int32_t ready;    /**< 1: a path is configured and fits the limits */
    float amp_mm;     /**< A */
    float offset_mm;  /**< centre of the path */
    float freq_hz;    /**< f as requested */
    int32_t n;        /**< N = 1/(f Ts): whole part */
    int32_t frac_q8;  /**< fractional part of N in 1/256 tick (0: a whole number of ticks) */
} servo_trk_req_t;

/**
 * The law form the parameters select at a rate (servo_derive_form): law (18) (smrc_arx, the
 * paper's) or smrc_pp (smrc_pp.h) with the design that configures it.
 */
typedef struct {
    int32_t use_pp;           /**< 0: law (18), smrc_arx; 1: smrc_pp */
    smrc_pp_design_t design;  /**< the design step's result; valid when use_pp */
} servo_form_t;

/** Everything the control interrupt needs, derived from the parameters by the background. */
typedef struct {
    smrc_arx_config_t smc;    /**< the SMC (16): N = 1, d* = d1* (used when use_pp = 0) */
    smrc_arx_config_t trk;    /**< the tracking law (18): N of the request (1 without one) */
    int32_t use_pp;           /**< 1: the interrupt runs smc_pp / trk_pp instead of smc / trk */
    smrc_pp_config_t smc_pp;  /**< smrc_pp's SMC: N = 1, d1*, the design's lag-1 surface (all 0
                                   when use_pp = 0) */
    smrc_pp_config_t trk_pp;  /**< smrc_pp's tracking law: N of the request, both surfaces, the
                                   design's Q filter (all 0 when use_pp = 0) */
    int32_t rate_hz;          /**< control rate */
    float ts_s;               /**< 1 / rate_hz */
    float cmd_limit_v;        /**< command clamp */
    float mm_per_count;       /**< encoder resolution */
    int32_t pos_min_counts;   /**< soft limits in counts, inclusive: c is inside when */
    int32_t pos_max_counts;   /**< (float)c * mm_per_count lies in [pos_min_mm, pos_max_mm] */
    int32_t trip_min_counts;  /**< SOFT_LIMIT outside [trip_min, trip_max]: the limits widened */
    int32_t trip_max_counts;  /**< by servo_derive_limit_guard_mm (the reference stays inside) */
    float pos_min_mm, pos_max_mm; /**< soft limits for targets (mm, as commanded) */
    move_profile_limits_t prof;   /**< positioning and tracking-approach limits */
    float follow_max_mm;      /**< following-error window */
    int32_t follow_ticks;     /**< ticks outside it before the fault */
    int32_t enc_jump_counts;  /**< largest credible encoder step per tick */
    int32_t host_timeout_ticks; /**< 0 = watchdog off; else >= 1 */
    float band_smc_mm;        /**< Delta_QSM of the SMC for Delta1 */
    float band_trk_mm;        /**< Delta_QSM of the SMRC for Delta */
    int32_t band_m;           /**< samples above the band before the flag */
    int32_t meter_window;     /**< disturbance-meter window (N when tracking is configured) */
    servo_trk_req_t trk_req;  /**< the tracking path */
    float stall_travel_mm;    /**< reference travel with a standing count that trips STALL (0: off) */
    int32_t brake_ticks;      /**< length of the feedback-loss stop (zero command, amplifier on) */
    excite_cfg_t excite;      /**< the excitation's limits for the next EXCITE: window_mm and
                                   fe_max_mm (EXCITE_CFG, stored by the background, not saved),
                                   sat_ticks_max; amp_v, bit_ticks and bits come with EXCITE */
} servo_rt_t;

/** The control rate the parameters select on a board whose nominal rate is nominal_hz (> 0). */
int32_t servo_derive_rate_hz(const servo_params_t *p, int32_t nominal_hz);

/** seconds / ts_s rounded to the nearest tick, saturating at 2e9. */
int32_t servo_derive_ticks(float seconds, float ts_s);

/** A timeout in ticks: 0 when seconds is 0 (off), else at least one tick. */
int32_t servo_derive_timeout_ticks(float seconds, float ts_s);

/** Delta_QSM (11) of the parameters' reaching law for a disturbance bound big_delta_mm (0 if none). */
float servo_derive_band(const servo_params_t *p, float big_delta_mm);

/**
 * How far the measured position may leave the soft limits before SOFT_LIMIT latches: the
 * reference never leaves them, and a healthy axis follows it within the SMC's error bound.
 * Law (18) (form NULL or form->use_pp 0): Delta_QSM(Delta1) / (1 - |c1|) (|s| <= Delta_QSM in
 * the band, s = e[k] + c1 e[k-1]); 0.488 mm at the defaults. smrc_pp: the design's lag-1 bound
 * smrc_pp_e_bound_lag1(design, Delta_QSM(Delta1), Delta1) (smrc_pp_design.h: e = (B s + R d_1 w)
 * / D1). At most follow_err_max_mm (beyond it the following monitor judges).
 */
float servo_derive_limit_guard_mm(const servo_params_t *p, const servo_form_t *form);

/** Inclusive soft limits in counts (see servo_rt_t); p must pass params_check. */
void servo_derive_limit_counts(const servo_params_t *p, int32_t *min_counts, int32_t *max_counts);

/**
 * The law form of p at rate_hz (p passing params_check). The model's orders are model_na and
 * model_nb, lowered past 2 while their last coefficient is 0 (model_na = 3 with a3 = 0 is ARX(2,
 * nb): an order is raised one SET_PARAM at a time, model_na then a3). sliding_pole_hz must be
 * below rate_hz / 2 (SERVO_E_RANGE). law_form 1: law (18), refused unless the model is ARX(2,2)
 * (SERVO_E_RANGE) and the zero -b2/b1 inside the unit circle (SERVO_E_UNSTABLE: (18) cancels it,
 * so u would diverge); no design runs. Otherwise the design step (smrc_pp_design) runs on the
 * model (model_na, model_nb, a1..a4, b1..b4) at Ts = 1 / rate_hz with the spec
 * smrc_pp_spec_default, pole_hz = sliding_pole_hz, and the Q filter: q_filter 0 lets the design
 * choose (SMRC_PP_Q_AUTO), another one is checked. law_form 2: smrc_pp, the design's refusal is
 * the answer (SERVO_E_UNSTABLE, SERVO_E_UNCONTROLLABLE, SERVO_E_CB_ZERO, ...). law_form 0: law
 * (18) where the design's verdict is use_arx (ARX(2,2) with |b2/b1| < SMRC_PP_ARX_RADIUS, the
 * design's documented rule), decided from the rule without running the design (its verdict
 * there holds for every pole and Q filter), so (18) runs exactly as before at every rate; smrc_pp
 * elsewhere (a refused design refuses the set). *out filled on SERVO_OK (design only when
 * use_pp). Background context: the design is bounded (no allocation; a few ms on the target,
 * more with the auto pole's search).
 */
servo_err_t servo_derive_form(const servo_params_t *p, int32_t rate_hz, servo_form_t *out);

/** How many times servo_derive_form has run the design step since boot (background). The step
 *  runs only when its input (model, rate, spec) differs from the last one's: checking and then
 *  deriving one parameter set, or writing a parameter the design does not read, costs nothing. */
uint32_t servo_derive_design_runs(void);

/**
 * What params_check cannot see because it depends on the rate: the S-curve's averaging window
 * (move_jerk_time_s at rate_hz) must fit MOVE_PROFILE_MA_MAX (SERVO_E_RANGE), and the law form
 * must be admissible (servo_derive_form: its reason). Background context: it runs the design
 * step (bounded, a few ms on the target) when the candidate's model, rate or spec differs from
 * the last design's (servo_derive_design_runs: the one memo, the last input and result);
 * servo_derive_tracking and servo_derive on the same parameters reuse it.
 */
servo_err_t servo_derive_check(const servo_params_t *p, int32_t rate_hz);

/**
 * Accept a tracking path A sin at f_hz about offset_mm at rate_hz: N = 1/(f Ts) in 2..SERVO_N_MAX;
 * within 20 ppm of a whole number it is one (the paper's law), otherwise it is rounded to 1/256
 * tick (frac_q8; the path and the law's interpolated period read both use that N, so they stay in
 * step; the law interpolates cubically). The tracking law of p's form (servo_derive_form; its
 * refusal is returned) with its Q filter (p's for law (18), the design's for smrc_pp) must accept
 * N (smrc_arx_validate / smrc_pp_validate: N >= M + 2, M + 3 with a fraction), and the
 * sampled path must keep move_v_max_mm_s, move_a_max_mm_s2 and the soft limits
 * (trk_ref_path_fits). *out filled only on SERVO_OK; otherwise SERVO_E_RANGE, SERVO_E_NOT_FINITE
 * or SERVO_E_N_RANGE.
 */
servo_err_t servo_derive_tracking(const servo_params_t *p, int32_t rate_hz, float amp_mm, float f_hz,
                                  float offset_mm, servo_trk_req_t *out);

/** The run-time configuration for parameters p (passing params_check and servo_derive_check at
 *  rate_hz), path trk, at rate_hz. Background context (runs the design step unless law_form 1). */
void servo_derive(const servo_params_t *p, const servo_trk_req_t *trk, int32_t rate_hz, servo_rt_t *rt);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_DERIVE_H */
