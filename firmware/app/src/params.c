/* SPDX-License-Identifier: MIT */
#include "servo/app/params.h"

#include <math.h>

#include "servo/app/wire.h"
#include "servo/fmath.h"
#include "servo/smc_bounds.h"
#include "servo/smrc_arx.h"

#define PF(field, unit, lo, hi, def, flags) \
    {#field, unit, PARAMS_FLOAT, lo, hi, def, offsetof(servo_params_t, field), flags}
#define PI(field, unit, lo, hi, def, flags) \
    {#field, unit, PARAMS_INT, lo, hi, def, offsetof(servo_params_t, field), flags}

/* Defaults: the paper's experimental positioning gains (5.2) and identified model (5). */
static const params_desc_t k_params[] = {
    PI(node_id, "-", 1.0f, 63.0f, 1.0f, PARAMS_DISABLED_ONLY),
    PI(ctrl_rate_hz, "Hz", 0.0f, 40000.0f, 0.0f, PARAMS_DISABLED_ONLY),
    PF(rho, "-", 0.0001f, 0.9999f, 0.8f, 0u),
    PF(eps_mm, "mm", 0.0f, 16.0f, 0.005f, 0u),
    PF(delta_mm, "mm", 0.0f, 16.0f, 0.01f, 0u),
    PF(c1, "-", -0.99f, 0.99f, -0.5f, 0u),
    PF(dstar_mm, "mm", -10.0f, 10.0f, 0.0f, 0u),
    PF(d1star_mm, "mm", -10.0f, 10.0f, 0.0f, 0u),
    PF(big_delta_mm, "mm", 0.0f, 16.0f, 0.2f, 0u),
    PF(big_delta1_mm, "mm", 0.0f, 16.0f, 0.2f, 0u),
    PF(a1, "-", -10.0f, 10.0f, -0.8699f, PARAMS_DISABLED_ONLY),
    PF(a2, "-", -10.0f, 10.0f, -0.1301f, PARAMS_DISABLED_ONLY),
    PF(b1, "mm/V", 0.0001f, 100.0f, 0.5099f, PARAMS_DISABLED_ONLY),
    PF(b2, "mm/V", -100.0f, 100.0f, 0.1952f, PARAMS_DISABLED_ONLY),
    PF(cmd_limit_v, "V", 0.1f, 10.0f, 10.0f, 0u),
    PF(enc_mm_per_count, "mm", 0.000001f, 1.0f, 0.005f, PARAMS_DISABLED_ONLY),
    PF(pos_min_mm, "mm", -10000.0f, 10000.0f, -200.0f, 0u),
    PF(pos_max_mm, "mm", -10000.0f, 10000.0f, 200.0f, 0u),
    PF(move_v_max_mm_s, "mm/s", 0.1f, 10000.0f, 100.0f, 0u),
    PF(move_a_max_mm_s2, "mm/s^2", 0.1f, 1000000.0f, 200.0f, 0u),
    PF(move_jerk_time_s, "s", 0.0f, 0.5f, 0.05f, 0u),
    PF(follow_err_max_mm, "mm", 0.001f, 1000.0f, 5.0f, 0u),
    PF(follow_err_time_s, "s", 0.0f, 10.0f, 0.1f, 0u),
    PF(enc_v_max_mm_s, "mm/s", 1.0f, 100000.0f, 2000.0f, 0u),
    PF(host_timeout_s, "s", 0.0f, 10.0f, 0.5f, 0u),
    PF(hb_period_s, "s", 0.01f, 10.0f, 0.1f, 0u),
    PF(telem_period_s, "s", 0.0f, 10.0f, 0.05f, 0u),
    PI(band_m, "samples", 1.0f, 10000.0f, 5.0f, 0u),
    PI(meter_recentre, "-", 0.0f, 1.0f, 0.0f, 0u),
    PI(q_filter, "-", 0.0f, 4.0f, 0.0f, 0u),
    /* Half a tick at move_v_max at 100 Hz: a freeze at top speed trips in its first tick. */
    PF(stall_travel_mm, "mm", 0.0f, 1000.0f, 0.5f, 0u),
    /* The model's orders and its coefficients past ARX(2,2) (0 beyond the order: params_check),
     * the law's form and the requested sliding pole (servo_derive_check runs the design). */
    PI(model_na, "-", 1.0f, 4.0f, 2.0f, PARAMS_DISABLED_ONLY),
    PI(model_nb, "-", 1.0f, 4.0f, 2.0f, PARAMS_DISABLED_ONLY),
    PF(a3, "-", -10.0f, 10.0f, 0.0f, PARAMS_DISABLED_ONLY),
    PF(a4, "-", -10.0f, 10.0f, 0.0f, PARAMS_DISABLED_ONLY),
    PF(b3, "mm/V", -100.0f, 100.0f, 0.0f, PARAMS_DISABLED_ONLY),
    PF(b4, "mm/V", -100.0f, 100.0f, 0.0f, PARAMS_DISABLED_ONLY),
    PI(law_form, "-", 0.0f, 2.0f, 0.0f, PARAMS_DISABLED_ONLY),
    PF(sliding_pole_hz, "Hz", 0.0f, 20000.0f, 0.0f, PARAMS_DISABLED_ONLY),
};

#define PARAMS_N ((int32_t)(sizeof k_params / sizeof k_params[0]))

int32_t params_count(void)
{
    return PARAMS_N;
}

const params_desc_t *params_desc(int32_t index)
{
    return (index >= 0 && index < PARAMS_N) ? &k_params[index] : NULL;
}

/* The field of row d inside p (the table holds its offset). */
static float *params_fptr(servo_params_t *p, const params_desc_t *d)
{
    return (float *)(void *)((char *)p + d->offset);
}

static int32_t *params_iptr(servo_params_t *p, const params_desc_t *d)
{
    return (int32_t *)(void *)((char *)p + d->offset);
}

static const float *params_cfptr(const servo_params_t *p, const params_desc_t *d)
{
    return (const float *)(const void *)((const char *)p + d->offset);
}

static const int32_t *params_ciptr(const servo_params_t *p, const params_desc_t *d)
{
    return (const int32_t *)(const void *)((const char *)p + d->offset);
}

void params_defaults(servo_params_t *p)
{
    for (int32_t i = 0; i < PARAMS_N; ++i) {
        const params_desc_t *d = &k_params[i];
        if (d->type == PARAMS_FLOAT) {
            *params_fptr(p, d) = d->def;
        } else {
            *params_iptr(p, d) = (int32_t)d->def;
        }
    }
}

servo_err_t params_get(const servo_params_t *p, int32_t index, params_value_t *out)
{
    const params_desc_t *d = params_desc(index);
    if (d == NULL) {
        return SERVO_E_UNKNOWN;
    }
    out->type = d->type;
    out->f = (d->type == PARAMS_FLOAT) ? *params_cfptr(p, d) : 0.0f;
    out->i = (d->type == PARAMS_INT) ? *params_ciptr(p, d) : 0;
    return SERVO_OK;
}

/* Row d's range admits v (ints compared exactly: every bound is an integer below 2^24). */
static servo_err_t params_in_range(const params_desc_t *d, const params_value_t *v)
{
    if (v->type != d->type) {
        return SERVO_E_TYPE;
    }
    if (d->type == PARAMS_FLOAT) {
        if (!fmath_is_finite(v->f)) {
            return SERVO_E_NOT_FINITE;
        }
        return (v->f >= d->min && v->f <= d->max) ? SERVO_OK : SERVO_E_RANGE;
    }
    return (v->i >= (int32_t)d->min && v->i <= (int32_t)d->max) ? SERVO_OK : SERVO_E_RANGE;
}

servo_err_t params_check(const servo_params_t *p)
{
    for (int32_t i = 0; i < PARAMS_N; ++i) {
        params_value_t v;
        (void)params_get(p, i, &v);
        const servo_err_t err = params_in_range(&k_params[i], &v);
        if (err != SERVO_OK) {
            return err;
        }
    }
    if (!(p->pos_min_mm < p->pos_max_mm)) {
        return SERVO_E_RANGE;
    }
    if (!(fabsf(p->pos_min_mm) / p->enc_mm_per_count <= PARAMS_COUNTS_MAX) ||
        !(fabsf(p->pos_max_mm) / p->enc_mm_per_count <= PARAMS_COUNTS_MAX)) {
        return SERVO_E_RANGE;
    }
    /* Below 4 counts a healthy axis' count can lag the reference that far (quantisation). */
    if (!(p->stall_travel_mm == 0.0f || p->stall_travel_mm >= 4.0f * p->enc_mm_per_count)) {
        return SERVO_E_RANGE;
    }
    /* A move at move_v_max must not read as an encoder jump. The interrupt's credible-step check
     * allows enc_v_max_mm_s Ts / enc_mm_per_count + 1 counts per tick (the + 1: a true travel d shows
     * as at most floor(d / res) + 1 counts), and the axis runs ahead of its reference while the law
     * corrects: up to 1.14 x move_v_max in the random sessions of tests/fault/test_envelope.cpp
     * (pmslm; 1.06 on the paper plant), the profile itself by 0.01 %. PARAMS_ENC_V_MARGIN covers it. */
    if (!(p->enc_v_max_mm_s >= PARAMS_ENC_V_MARGIN * p->move_v_max_mm_s)) {
        return SERVO_E_RANGE;
    }
    /* The model's coefficients past its orders must be 0 (a value there would be ignored). */
    const float coef_a[4] = {p->a1, p->a2, p->a3, p->a4};
    const float coef_b[4] = {p->b1, p->b2, p->b3, p->b4};
    for (int32_t i = 0; i < 4; ++i) {
        if ((i >= p->model_na && coef_a[i] != 0.0f) || (i >= p->model_nb && coef_b[i] != 0.0f)) {
            return SERVO_E_RANGE;
        }
    }
    const smrc_arx_config_t law = {
        p->a1, p->a2, p->b1, p->b2, p->c1, 1.0f,
        {{p->rho, p->eps_mm, p->delta_mm}, p->dstar_mm, 1, 0.0f, (int32_t)SMRC_Q_OFF, (int32_t)SMRC_INTERP_LINEAR},
    };
    servo_err_t err = smrc_arx_validate(&law, 1);
    if (err != SERVO_OK) {
        return err;
    }
    smc_bounds_t b;
    err = smc_bounds_compute(&law.gains.law, p->big_delta_mm, &b);
    if (err == SERVO_OK) {
        err = smc_bounds_compute(&law.gains.law, p->big_delta1_mm, &b);
    }
    return err;
}

servo_err_t params_set(servo_params_t *p, int32_t index, const params_value_t *v)
{
    const params_desc_t *d = params_desc(index);
    if (d == NULL) {
        return SERVO_E_UNKNOWN;
    }
    servo_err_t err = params_in_range(d, v);
    if (err != SERVO_OK) {
        return err;
    }
    servo_params_t cand = *p;
    if (d->type == PARAMS_FLOAT) {
        *params_fptr(&cand, d) = v->f;
    } else {
        *params_iptr(&cand, d) = v->i;
    }
    err = params_check(&cand);
    if (err != SERVO_OK) {
        return err;
    }
    *p = cand;
    return SERVO_OK;
}

uint32_t params_get_bits(const servo_params_t *p, int32_t index)
{
    params_value_t v;
    if (params_get(p, index, &v) != SERVO_OK) {
        return 0u;
    }
    return (v.type == PARAMS_FLOAT) ? wire_f32_bits(v.f) : (uint32_t)v.i;
}

servo_err_t params_set_bits(servo_params_t *p, int32_t index, uint32_t bits)
{
    const params_desc_t *d = params_desc(index);
    if (d == NULL) {
        return SERVO_E_UNKNOWN;
    }
    params_value_t v;
    v.type = d->type;
    v.f = (d->type == PARAMS_FLOAT) ? wire_bits_f32(bits) : 0.0f;
    /* Two's complement image of an int32 (every C2000/Cortex-M/x86 target). */
    v.i = (d->type == PARAMS_INT) ? (int32_t)bits : 0;
    const servo_err_t err = params_in_range(d, &v);
    if (err != SERVO_OK) {
        return err;
    }
    if (d->type == PARAMS_FLOAT) {
        *params_fptr(p, d) = v.f;
    } else {
        *params_iptr(p, d) = v.i;
    }
    return SERVO_OK;
}
