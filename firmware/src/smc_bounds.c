/* SPDX-License-Identifier: MIT */
#include "servo/smc_bounds.h"

#include <math.h>
#include <stddef.h>

#include "servo/fmath.h"

/* 2^-40 of the bracket: far below float resolution, so the loop never ends early by chance. */
#define SMC_TUNE_BISECT_STEPS 40

/* Positive root z of a z^2 + b z - q = 0 (a > 0, q >= 0), written without cancellation. */
static float smc_pos_root(float a, float b, float q)
{
    const float disc = sqrtf(b * b + 4.0f * a * q);
    if (b > 0.0f) {
        return (2.0f * q) / (b + disc);
    }
    return (disc - b) / (2.0f * a);
}

static float smc_delta_u(float rho, float eps, float delta, float dd)
{
    return smc_pos_root(rho, rho * delta + eps - dd, dd * delta);
}

static float smc_delta_l(float rho, float eps, float delta, float dd)
{
    return smc_pos_root(2.0f - rho, (2.0f - rho) * delta - eps - dd, dd * delta);
}

static float smc_delta_0(float rho, float eps, float delta, float dd)
{
    return smc_pos_root(1.0f - rho, (1.0f - rho) * delta - eps - dd, dd * delta);
}

static float smc_d_dip(float rho, float eps, float delta, float dd)
{
    const float r = sqrtf((1.0f - rho) * delta) - sqrtf(eps);
    return r * r + dd;
}

static float smc_maxf(float a, float b)
{
    return (a > b) ? a : b;
}

servo_err_t smc_bounds_compute(const reaching_law_t *law, float big_delta, smc_bounds_t *out)
{
    if (law == NULL || out == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = reaching_law_validate(law);
    if (err != SERVO_OK) {
        return err;
    }
    if (!fmath_is_finite(big_delta)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(big_delta >= 0.0f)) {
        return SERVO_E_BIG_DELTA_RANGE;
    }
    const float rho = law->rho;
    const float eps = law->eps;
    const float delta = law->delta;
    const float dd = big_delta;
    smc_bounds_t b;

    if (delta == 0.0f) {
        /* Exponential law: the closed forms the paper gives for delta = 0. */
        const float lin = (dd - eps) / rho;
        b.has_ulo = false;
        b.u = 0.0f;
        b.l = 0.0f;
        b.o = 0.0f;
        b.al = smc_maxf(lin, (dd + eps) / (2.0f - rho));
        b.mdr = smc_maxf(lin, (dd + eps) / (1.0f - rho));
        b.qsm = smc_maxf(lin, eps + dd);
        b.al_src = SMC_BOUND_EXP;
        b.mdr_src = SMC_BOUND_EXP;
        b.qsm_src = SMC_BOUND_EXP;
        b.qsm_regime = SMC_QSM_EXP;
        *out = b;
        return SERVO_OK;
    }

    b.has_ulo = true;
    b.u = smc_delta_u(rho, eps, delta, dd);
    b.l = smc_delta_l(rho, eps, delta, dd);
    b.o = smc_delta_0(rho, eps, delta, dd);

    const float eps_al = (1.0f - rho) * (delta + dd);
    /* (5) */
    if (eps < eps_al) {
        b.al = b.u;
        b.al_src = SMC_BOUND_U;
    } else {
        b.al = b.l;
        b.al_src = SMC_BOUND_L;
    }
    /* (8) */
    if (eps < 0.5f * (1.0f - 2.0f * rho) * (2.0f * dd + delta)) {
        b.mdr = b.u;
        b.mdr_src = SMC_BOUND_U;
    } else {
        b.mdr = b.o;
        b.mdr_src = SMC_BOUND_0;
    }
    /* (11) */
    const float dip = smc_d_dip(rho, eps, delta, dd);
    if (eps < (1.0f - rho) * delta) {
        b.qsm = b.u;
        b.qsm_src = SMC_BOUND_U;
        b.qsm_regime = SMC_QSM_R1_U;
    } else if (eps <= eps_al) {
        b.qsm_regime = SMC_QSM_R2_MAX;
        if (dip >= b.u) {
            b.qsm = dip;
            b.qsm_src = SMC_BOUND_DIP;
        } else {
            b.qsm = b.u;
            b.qsm_src = SMC_BOUND_U;
        }
    } else {
        const float s_min = sqrtf(eps * delta / (1.0f - rho)) - delta;
        if (s_min <= b.l) {
            b.qsm = dip;
            b.qsm_src = SMC_BOUND_DIP;
            b.qsm_regime = SMC_QSM_R3_DIP;
        } else {
            b.qsm = b.l;
            b.qsm_src = SMC_BOUND_L;
            b.qsm_regime = SMC_QSM_R4_L;
        }
    }
    *out = b;
    return SERVO_OK;
}

servo_err_t smc_bounds_tune_eps(float rho, float delta, float big_delta, smc_tune_t *out)
{
    if (out == NULL) {
        return SERVO_E_NULL;
    }
    const reaching_law_t probe = {rho, 0.0f, delta};
    const servo_err_t err = reaching_law_validate(&probe);
    if (err != SERVO_OK) {
        return err;
    }
    if (!fmath_is_finite(big_delta)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(big_delta >= 0.0f)) {
        return SERVO_E_BIG_DELTA_RANGE;
    }
    if (!(delta > 0.0f)) {
        /* Exponential law: Delta_QSM = max((Delta - eps)/rho, eps + Delta); the first falls and
         * the second rises with eps, so the minimum is where they meet. */
        out->eps = big_delta * (1.0f - rho) / (1.0f + rho);
        out->qsm = 2.0f * big_delta / (1.0f + rho);
        out->regime = SMC_QSM_EXP;
        out->eps_al_min = (1.0f - rho) * big_delta;
        return SERVO_OK;
    }
    float lo = (1.0f - rho) * delta;
    float hi = (1.0f - rho) * (delta + big_delta);
    /* Invariant: D_dip - Delta_U <= 0 at lo, >= 0 at hi. */
    for (int i = 0; i < SMC_TUNE_BISECT_STEPS; ++i) {
        const float mid = 0.5f * (lo + hi);
        if (smc_d_dip(rho, mid, delta, big_delta) < smc_delta_u(rho, mid, delta, big_delta)) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    const reaching_law_t best = {rho, 0.5f * (lo + hi), delta};
    smc_bounds_t b;
    (void)smc_bounds_compute(&best, big_delta, &b);
    out->eps = best.eps;
    out->qsm = b.qsm;
    out->regime = b.qsm_regime;
    out->eps_al_min = (1.0f - rho) * (delta + big_delta);
    return SERVO_OK;
}

const char *smc_bound_src_name(smc_bound_src_t src)
{
    switch (src) {
    case SMC_BOUND_U:
        return "U";
    case SMC_BOUND_L:
        return "L";
    case SMC_BOUND_0:
        return "0";
    case SMC_BOUND_DIP:
        return "dip";
    case SMC_BOUND_EXP:
        return "exp";
    default:
        return "?";
    }
}
