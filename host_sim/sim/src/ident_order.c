/* SPDX-License-Identifier: MIT */
/* The model order for the law: see sim/ident_order.h for the rule and the measurements behind it. */
#include "sim/ident_order.h"

#include <math.h>
#include <stdio.h>

#include "servo/smrc_pp_design.h"

const char *ident_design_verdict_name(int32_t verdict)
{
    switch (verdict) {
    case IDENT_DESIGN_CLEAN:
        return "clean";
    case IDENT_DESIGN_NO_ZERO:
        return "no-zero";
    case IDENT_DESIGN_REFUSED:
        return "refused";
    case IDENT_DESIGN_WIDENED:
        return "widened";
    case IDENT_DESIGN_SLOW:
        return "slow";
    default:
        return "not-fit";
    }
}

/* The design step's verdict on one candidate (default spec, sample time ts_s). */
static int32_t order_verdict(const ident_candidate_t *c, double ts_s, int32_t *reason)
{
    *reason = 0;
    if (!c->ok) {
        return IDENT_DESIGN_NOT_FIT;
    }
    if (c->nb < 2) {
        return IDENT_DESIGN_NO_ZERO;
    }
    smrc_pp_model_t pm;
    sim_model_to_pp(&c->model, &pm);
    smrc_pp_spec_t spec;
    smrc_pp_spec_default(&spec);
    smrc_pp_design_t d;
    const servo_err_t e = smrc_pp_design(&pm, (float)ts_s, &spec, &d);
    if (e != SERVO_OK) {
        *reason = (int32_t)e;
        return IDENT_DESIGN_REFUSED;
    }
    if (d.use_arx) {
        return IDENT_DESIGN_CLEAN; /* law (18) on its own ground: |b2/b1| < SMRC_PP_ARX_RADIUS */
    }
    if (d.cancel_radius > spec.cancel_radius) {
        return IDENT_DESIGN_WIDENED;
    }
    if (!(d.h1 <= SMRC_PP_H1_MAX)) {
        return IDENT_DESIGN_SLOW;
    }
    return IDENT_DESIGN_CLEAN;
}

int32_t ident_order_verdict(const ident_candidate_t *c, double ts_s, int32_t *reason)
{
    return order_verdict(c, ts_s, reason);
}

int32_t ident_order_judge(const ident_select_t *sel, double ts_s, ident_order_t *out)
{
    ident_order_t res;
    res.nrmse_choice = sel->chosen;
    res.clean_count = 0;
    double best = INFINITY;
    for (int32_t i = 0; i < sel->count; ++i) {
        res.verdict[i] = order_verdict(&sel->cand[i], ts_s, &res.reason[i]);
        if (res.verdict[i] == IDENT_DESIGN_CLEAN) {
            ++res.clean_count;
            best = fmin(best, sel->cand[i].nrmse);
        }
    }
    int32_t chosen = sel->chosen;
    if (res.clean_count > 0) {
        chosen = -1;
        for (int32_t i = 0; i < sel->count; ++i) {
            const ident_candidate_t *c = &sel->cand[i];
            if (res.verdict[i] != IDENT_DESIGN_CLEAN || !(c->nrmse <= IDENT_ORDER_SPREAD * best)) {
                continue;
            }
            if (chosen < 0) {
                chosen = i;
                continue;
            }
            const ident_candidate_t *b = &sel->cand[chosen];
            const int32_t oc = c->na + c->nb;
            const int32_t ob = b->na + b->nb;
            if (oc < ob || (oc == ob && c->nrmse < b->nrmse)) {
                chosen = i;
            }
        }
    }
    *out = res;
    return chosen;
}

int ident_order_choose(const double *u, const double *y, int32_t n, double ts_s,
                       ident_select_t *sel, ident_order_t *out, char *err, size_t err_len)
{
    if (!(ts_s > 0.0 && isfinite(ts_s))) {
        snprintf(err, err_len, "sample time %g s: must be positive and finite", ts_s);
        return -1;
    }
    if (sel->chosen < 0 || sel->chosen >= sel->count) {
        snprintf(err, err_len, "no order chosen by validation to start from");
        return -1;
    }
    ident_order_t res;
    const int32_t chosen = ident_order_judge(sel, ts_s, &res);
    ident_result_t fit = sel->fit;
    if (chosen != sel->chosen) {
        char why[256];
        const ident_candidate_t *c = &sel->cand[chosen];
        if (ident_arx(u, y, n, c->na, c->nb, &fit, why, sizeof why) != 0) {
            snprintf(err, err_len, "ARX(%ld,%ld) refit on all %ld samples: %s", (long)c->na,
                     (long)c->nb, (long)n, why);
            return -1;
        }
    }
    sel->fit = fit;
    sel->chosen = chosen;
    sel->validation_nrmse = sel->cand[chosen].nrmse;
    *out = res;
    return 0;
}
