/* SPDX-License-Identifier: MIT */
/**
 * @file ident_order.h
 * @brief The model order for the law: validation NRMSE first, then what the design step makes of
 *        each candidate (issue 17). Host only (double); runs after ident_arx_select.
 *
 * Why a second stage. The validation NRMSE of ident_arx_select cannot tell the orders of a real
 * axis apart: on the pmslm axes (`servo_sim identify --seed 1..5`, velocity mode, 100 Hz) the
 * ratio of one order's NRMSE to the best one moves between 1.0 and about 3 from one excitation
 * seed to the next, and the order it picks changes with the seed ((3,1), (4,3), (3,2), (4,1),
 * (3,2) on the default axis). Among such candidates the one that matters is the one the law can
 * be designed on without leaning on what the data cannot show:
 *   - physical: nb >= 2. A position axis sampled through a hold (velocity or current amplifier,
 *     any latency) has relative degree >= 2 in continuous time, hence at least one sampling zero;
 *     an ARX(na, 1) model has none (measured: every nb = 1 fit of the mass, latency and current
 *     axes diverges under the law, axes_bench's order sweep in docs/control-law.md);
 *   - clean design: smrc_pp_design with the default spec accepts it at the default cancel radius
 *     (no widening: a cancelled zero near |z| = 0.8 is a lightly damped mode of u the fit placed,
 *     measured 63-215 um on the x2 axis) and, unless law (18) runs on it, with a learning gain
 *     ||Q H||_1 <= SMRC_PP_H1_MAX (the lag-N bound exists; above it the 1 kHz axis's (1,2) model
 *     gave 15.5 um spikes).
 * Rule: among the physical, clean candidates, the lowest na + nb whose NRMSE is within
 * IDENT_ORDER_SPREAD (3, the seed-to-seed spread above) of the smallest NRMSE among them; a tie
 * in na + nb goes to the smaller NRMSE. When no candidate is physical and clean, the NRMSE choice
 * stands (out->clean_count = 0 says so, and the design step decides on the drive).
 */
#ifndef SIM_IDENT_ORDER_H
#define SIM_IDENT_ORDER_H

#include <stddef.h>
#include <stdint.h>

#include "sim/identify.h"

#ifdef __cplusplus
extern "C" {
#endif

/** NRMSE factor within which the candidates count as equally validated (see above). */
#define IDENT_ORDER_SPREAD 3.0

/** What the design step made of a candidate. */
typedef enum {
    IDENT_DESIGN_CLEAN = 0,   /**< physical, accepted at the default radius, bound exists */
    IDENT_DESIGN_NO_ZERO = 1, /**< nb = 1: no sampling zero (not a sampled position axis) */
    IDENT_DESIGN_REFUSED = 2, /**< smrc_pp_design refused it (reason in ident_order_t) */
    IDENT_DESIGN_WIDENED = 3, /**< accepted only with a wider cancel radius */
    IDENT_DESIGN_SLOW = 4,    /**< accepted with ||Q H||_1 > SMRC_PP_H1_MAX (no lag-N bound) */
    IDENT_DESIGN_NOT_FIT = 5  /**< the fit or its validation failed (ok = 0) */
} ident_design_verdict_t;

/** Result of ident_order_choose, per candidate of the ident_select_t it ran on. */
typedef struct {
    int32_t verdict[SIM_ARX_ORDER_MAX * SIM_ARX_ORDER_MAX]; /**< ident_design_verdict_t */
    int32_t reason[SIM_ARX_ORDER_MAX * SIM_ARX_ORDER_MAX];  /**< servo_err_t when REFUSED, else 0 */
    int32_t nrmse_choice;  /**< the index ident_arx_select chose by NRMSE alone */
    int32_t clean_count;   /**< candidates that were physical and clean */
} ident_order_t;

/** Short name of a verdict ("clean", "no-zero", "refused", "widened", "slow", "not-fit"). */
const char *ident_design_verdict_name(int32_t verdict);

/**
 * The design step's verdict (ident_design_verdict_t) on one candidate at sample time ts_s (the
 * default spec; *reason: the servo_err_t when REFUSED, else 0). Candidates with ok = 0 are
 * NOT_FIT.
 */
int32_t ident_order_verdict(const ident_candidate_t *c, double ts_s, int32_t *reason);

/**
 * The rule above without the refit: every candidate's verdict into *out, and the index it chooses
 * (sel->chosen when no candidate is physical and clean). ident_order_choose is this plus the
 * refit; a caller with its own fit (closed-loop data: ident_arx_integrating) uses it directly.
 */
int32_t ident_order_judge(const ident_select_t *sel, double ts_s, ident_order_t *out);

/**
 * Re-choose the order of sel (from ident_arx_select on the same u, y, n) by the rule above, the
 * design run at sample time ts_s on each candidate's fit-segment model; the chosen order is refit
 * on all n samples into sel->fit, sel->chosen and sel->validation_nrmse follow. Returns 0, or -1
 * with the reason in err and *sel, *out untouched (ts_s not positive and finite, sel without a
 * choice, the refit failing).
 */
int ident_order_choose(const double *u, const double *y, int32_t n, double ts_s,
                       ident_select_t *sel, ident_order_t *out, char *err, size_t err_len);

#ifdef __cplusplus
}
#endif

#endif /* SIM_IDENT_ORDER_H */
