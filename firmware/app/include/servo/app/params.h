/* SPDX-License-Identifier: MIT */
/**
 * @file params.h
 * @brief Every tunable of the drive in one table (index, name, type, unit, range, default),
 *        with get/set by index. A set is checked against the range and then against the
 *        whole set (the law must stay admissible, pos_min < pos_max): refused, nothing changes.
 *        The index is part of the CAN protocol and of the NVM block: append, never renumber.
 */
#ifndef SERVO_APP_PARAMS_H
#define SERVO_APP_PARAMS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The tunables. Units in the names; s, eps, delta, Delta are in mm (s = c^T e, e in mm). */
typedef struct {
    int32_t node_id;             /**< CAN node ID 1..63 */
    int32_t ctrl_rate_hz;        /**< control rate; 0 = the board's nominal rate */
    float rho;                   /**< reaching law rho, (0, 1) */
    float eps_mm;                /**< reaching law eps */
    float delta_mm;              /**< reaching law delta */
    float c1;                    /**< sliding vector [c1, 1] on [e[k-1], e[k]] */
    float dstar_mm;              /**< d* of the SMRC (lag N) */
    float d1star_mm;             /**< d1* of the SMC (lag 1) */
    float big_delta_mm;          /**< Delta: bound of |d - d*| assumed for the SMRC band */
    float big_delta1_mm;         /**< Delta1: bound of |d1 - d1*| assumed for the SMC band */
    float a1, a2, b1, b2;        /**< identified ARX(2,2) model */
    float cmd_limit_v;           /**< command clamp +-cmd_limit_v */
    float enc_mm_per_count;      /**< encoder resolution */
    float pos_min_mm;            /**< soft limit, low */
    float pos_max_mm;            /**< soft limit, high */
    float move_v_max_mm_s;       /**< profile and tracking velocity limit */
    float move_a_max_mm_s2;      /**< profile and tracking acceleration limit */
    float move_jerk_time_s;      /**< S-curve: acceleration ramps over this time */
    float follow_err_max_mm;     /**< following-error window */
    float follow_err_time_s;     /**< time outside the window before the fault */
    float enc_v_max_mm_s;        /**< fastest the axis can move: faster encoder jumps are faults */
    float host_timeout_s;        /**< host heartbeat timeout while enabled; 0 = off */
    float hb_period_s;           /**< drive heartbeat period */
    float telem_period_s;        /**< telemetry period; 0 = off */
    int32_t band_m;              /**< samples above the band before the band flag */
    int32_t meter_recentre;      /**< 1: re-centre d* on the measured midpoint each period */
    int32_t q_filter;            /**< smrc_q_t on the tracking law's period memory: 0 off (the
                                      paper's law), 1 fir3, 2 fir5, 3 fir9, 4 fir13; not while
                                      TRACKING */
    float stall_travel_mm;       /**< stall monitor: reference travel with a standing encoder count
                                      that trips STALL (0 = off; else >= 4 counts) */
    int32_t model_na;            /**< ARX model order of A, 1..4 (2: the paper's ARX(2,2)) */
    int32_t model_nb;            /**< ARX model order of B, 1..4 */
    float a3, a4;                /**< A past a2 (0 beyond model_na; so are a2, b2 past theirs) */
    float b3, b4;                /**< B past b2, mm/V (0 beyond model_nb) */
    int32_t law_form;            /**< 0 auto: law (18) where the design finds it right (ARX(2,2),
                                      its zero cancelled), smrc_pp elsewhere; 1 law (18) always
                                      (ARX(2,2) with |b2/b1| < 1 only); 2 smrc_pp always */
    float sliding_pole_hz;       /**< smrc_pp's dominant sliding pole, Hz; 0 = the design's auto
                                      rule; below half the control rate */
} servo_params_t;

/**
 * Largest |soft limit| in encoder counts (2^24): a count converts to float mm within one count
 * only below it, and every position inside the limits stays far from the int32 counter's wrap.
 * params_check refuses a resolution and soft limits whose travel does not fit.
 */
#define PARAMS_COUNTS_MAX 16777216.0f

/** enc_v_max_mm_s must be at least this many times move_v_max_mm_s (params_check). */
#define PARAMS_ENC_V_MARGIN 1.25f

/** Value type of a parameter. */
typedef enum { PARAMS_FLOAT = 0, PARAMS_INT = 1 } params_type_t;

/** Flags of a parameter. */
#define PARAMS_DISABLED_ONLY 1u /**< may change only while the amplifier is disabled */

/** One row of the table. */
typedef struct {
    const char *name;
    const char *unit;
    params_type_t type;
    float min, max, def;   /**< range and default (ints are exact in float up to 2^24) */
    size_t offset;         /**< offsetof the field in servo_params_t */
    uint16_t flags;        /**< PARAMS_* */
} params_desc_t;

/** A typed value. */
typedef struct {
    params_type_t type;
    float f;     /**< when type == PARAMS_FLOAT */
    int32_t i;   /**< when type == PARAMS_INT */
} params_value_t;

/** Number of parameters. Any context. */
int32_t params_count(void);

/** Row `index`, or NULL when out of range. Any context. */
const params_desc_t *params_desc(int32_t index);

/** Fill p with every default. Any context. */
void params_defaults(servo_params_t *p);

/** Value of parameter index: SERVO_OK or SERVO_E_UNKNOWN. Any context. */
servo_err_t params_get(const servo_params_t *p, int32_t index, params_value_t *out);

/**
 * Set parameter index: refused with SERVO_E_UNKNOWN (index), SERVO_E_TYPE (type differs from
 * the table), SERVO_E_NOT_FINITE, SERVO_E_RANGE (outside min..max) or the reason check() gives
 * for the resulting set; p is unchanged when refused. Background context.
 */
servo_err_t params_set(servo_params_t *p, int32_t index, const params_value_t *v);

/** Whole-set check: ranges, pos_min < pos_max, |limits| / enc_mm_per_count <= PARAMS_COUNTS_MAX,
 *  model coefficients past model_na / model_nb zero (SERVO_E_RANGE), and an admissible law (the
 *  design step, which depends on the rate, is servo_derive_check's). Background context. */
servo_err_t params_check(const servo_params_t *p);

/** The 32-bit image of parameter index (float bits or int32) for NVM. Any context. */
uint32_t params_get_bits(const servo_params_t *p, int32_t index);

/**
 * Set one field from its 32-bit image with the single-value checks only (type, finite, range);
 * a block of values is set this way and then checked whole with params_check. Background context.
 */
servo_err_t params_set_bits(servo_params_t *p, int32_t index, uint32_t bits);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_PARAMS_H */
