/* SPDX-License-Identifier: MIT */
/**
 * @file smc_bounds.h
 * @brief Bounds of the switching dynamics (3), section 3 of Sun, Fan and Wang (2011):
 *        Delta_U, Delta_L, Delta_0, the absolute convergence layer Delta_AL (5), the monotone
 *        decreasing region Delta_MDR (8), the quasi-sliding-mode band Delta_QSM (11), their
 *        delta = 0 (exponential law) forms, and a tuning helper for eps.
 *
 * Float arithmetic so that the drive can compute its band on line from the active gains.
 * Quadratic roots use the cancellation-free form, so small Delta * delta keeps full precision.
 */
#ifndef SMC_BOUNDS_H
#define SMC_BOUNDS_H

#include <stdbool.h>

#include "servo/reaching_law.h"
#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Which expression a bound came from (the branch of (5), (8) or (11) that applied). */
typedef enum {
    SMC_BOUND_U = 0,     /**< Delta_U */
    SMC_BOUND_L = 1,     /**< Delta_L */
    SMC_BOUND_0 = 2,     /**< Delta_0 */
    SMC_BOUND_DIP = 3,   /**< D_dip = (sqrt((1-rho)delta) - sqrt(eps))^2 + Delta */
    SMC_BOUND_EXP = 4    /**< a delta = 0 (exponential law) formula */
} smc_bound_src_t;

/** The regime of (11) (1..4 in the order the paper lists them; 0 for delta = 0). */
typedef enum {
    SMC_QSM_EXP = 0,        /**< delta = 0: exponential-law form */
    SMC_QSM_R1_U = 1,       /**< 0 <= eps < (1-rho) delta */
    SMC_QSM_R2_MAX = 2,     /**< (1-rho) delta <= eps <= (1-rho)(delta + Delta) */
    SMC_QSM_R3_DIP = 3,     /**< eps > (1-rho)(delta+Delta), s_min <= Delta_L */
    SMC_QSM_R4_L = 4        /**< eps > (1-rho)(delta+Delta), s_min > Delta_L */
} smc_qsm_regime_t;

/** All bounds for one parameter set. U, L, O are meaningful only when has_ulo is true. */
typedef struct {
    bool has_ulo;             /**< false when delta = 0 (the paper's U, L, O do not apply) */
    float u;                  /**< Delta_U */
    float l;                  /**< Delta_L */
    float o;                  /**< Delta_0 */
    float al;                 /**< Delta_AL, eq. (5) */
    float mdr;                /**< Delta_MDR, eq. (8) */
    float qsm;                /**< Delta_QSM, eq. (11) */
    smc_bound_src_t al_src;   /**< which expression gave al */
    smc_bound_src_t mdr_src;  /**< which expression gave mdr */
    smc_bound_src_t qsm_src;  /**< which expression gave qsm */
    smc_qsm_regime_t qsm_regime; /**< regime of (11) */
} smc_bounds_t;

/**
 * Compute every bound for the law's gains and the disturbance bound big_delta = Delta >= 0.
 * Refuses (out untouched) on invalid gains or Delta. Background context (about 4 sqrtf).
 */
servo_err_t smc_bounds_compute(const reaching_law_t *law, float big_delta, smc_bounds_t *out);

/** Result of smc_bounds_tune_eps. */
typedef struct {
    float eps;                   /**< eps giving the smallest Delta_QSM */
    float qsm;                   /**< that Delta_QSM */
    smc_qsm_regime_t regime;     /**< regime of (11) it lands in */
    float eps_al_min;            /**< (1-rho)(delta+Delta): the eps of the smallest Delta_AL */
} smc_tune_t;

/**
 * For given rho, delta > 0 and Delta >= 0 find the eps >= 0 that minimises Delta_QSM.
 * In regime 1 Delta_QSM = Delta_U falls with eps; in regimes 3 and 4 D_dip and Delta_L grow
 * with eps; so the minimum lies in regime 2, where max(D_dip, Delta_U) is smallest at the
 * crossing D_dip = Delta_U (D_dip - Delta_U rises from <= 0 to >= 0 across the regime).
 * The crossing is found by a fixed number of bisection steps: bounded, no recursion.
 * Background context.
 */
servo_err_t smc_bounds_tune_eps(float rho, float delta, float big_delta, smc_tune_t *out);

/** "U", "L", "0", "dip", "exp". Any context. */
const char *smc_bound_src_name(smc_bound_src_t src);

#ifdef __cplusplus
}
#endif

#endif /* SMC_BOUNDS_H */
