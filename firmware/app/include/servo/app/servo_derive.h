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

#include "servo/app/move_profile.h"
#include "servo/app/params.h"
#include "servo/servo_err.h"
#include "servo/smrc_arx.h"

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

/** Everything the control interrupt needs, derived from the parameters by the background. */
typedef struct {
    smrc_arx_config_t smc;    /**< the SMC (16): N = 1, d* = d1* */
    smrc_arx_config_t trk;    /**< the tracking law (18): N of the request (1 without one) */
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
 * reference never leaves them, and a healthy axis follows it within the SMC's error bound
 * Delta_QSM(Delta1) / (1 - |c1|) (|s| <= Delta_QSM in the band, s = e[k] + c1 e[k-1]); 0.488 mm
 * at the defaults. At most follow_err_max_mm (beyond it the following monitor judges).
 */
float servo_derive_limit_guard_mm(const servo_params_t *p);

/** Inclusive soft limits in counts (see servo_rt_t); p must pass params_check. */
void servo_derive_limit_counts(const servo_params_t *p, int32_t *min_counts, int32_t *max_counts);

/**
 * What params_check cannot see because it depends on the rate: the S-curve's averaging window
 * (move_jerk_time_s at rate_hz) must fit MOVE_PROFILE_MA_MAX. SERVO_OK or SERVO_E_RANGE.
 */
servo_err_t servo_derive_check(const servo_params_t *p, int32_t rate_hz);

/**
 * Accept a tracking path A sin at f_hz about offset_mm at rate_hz: N = 1/(f Ts) in 2..SERVO_N_MAX;
 * within 20 ppm of a whole number it is one (the paper's law), otherwise it is rounded to 1/256
 * tick (frac_q8; the path and the law's interpolated period read both use that N, so they stay in
 * step; the law interpolates cubically). The tracking law with p's q_filter must accept N
 * (smrc_arx_validate: N >= M + 2, M + 3 with a fraction), and the
 * sampled path must keep move_v_max_mm_s, move_a_max_mm_s2 and the soft limits
 * (trk_ref_path_fits). *out filled only on SERVO_OK; otherwise SERVO_E_RANGE, SERVO_E_NOT_FINITE
 * or SERVO_E_N_RANGE.
 */
servo_err_t servo_derive_tracking(const servo_params_t *p, int32_t rate_hz, float amp_mm, float f_hz,
                                  float offset_mm, servo_trk_req_t *out);

/** The run-time configuration for parameters p (passing params_check), path trk, at rate_hz. */
void servo_derive(const servo_params_t *p, const servo_trk_req_t *trk, int32_t rate_hz, servo_rt_t *rt);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_DERIVE_H */
