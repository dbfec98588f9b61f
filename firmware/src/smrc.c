/* SPDX-License-Identifier: MIT */
#include "servo/smrc.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "servo/fmath.h"

/* |c^T b| must exceed this fraction of sum|c_i| * max|b_i|: below it, c^T b is float
 * cancellation noise and 1/(c^T b) would amplify it into the command. */
#define SMRC_CB_REL_MIN 1.0e-6f

servo_err_t smrc_gains_validate(const smrc_gains_t *g, int32_t max_period)
{
    if (g == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = reaching_law_validate(&g->law);
    if (err != SERVO_OK) {
        return err;
    }
    if (!fmath_is_finite(g->dstar)) {
        return SERVO_E_NOT_FINITE;
    }
    int32_t min_n = 1;
    int32_t extra = 0;
    const servo_err_t perr = smrc_period_check(g->q_filter, g->period_frac, g->interp, &min_n, &extra);
    if (perr != SERVO_OK) {
        return perr;
    }
    /* Subtraction form: max_period - extra cannot overflow (extra <= SMRC_PERIOD_EXTRA_MAX). */
    if (g->period_n < min_n || g->period_n > max_period - extra ||
        g->period_n > SERVO_N_MAX) {
        return SERVO_E_N_RANGE;
    }
    return SERVO_OK;
}

int32_t smrc_gains_same_period(const smrc_gains_t *a, const smrc_gains_t *b)
{
    return (a->period_n == b->period_n && a->period_frac == b->period_frac &&
            a->q_filter == b->q_filter && a->interp == b->interp)
               ? 1
               : 0;
}

void smrc_gains_copy_period(smrc_gains_t *dst, const smrc_gains_t *src)
{
    dst->period_n = src->period_n;
    dst->period_frac = src->period_frac;
    dst->q_filter = src->q_filter;
    dst->interp = src->interp;
}

float smrc_gains_target(const smrc_gains_t *g, float s, int32_t lag)
{
    const float dstar = (lag == g->period_n) ? g->dstar : 0.0f;
    return reaching_law_next(&g->law, s) - dstar;
}

/* Validate cfg and, when admissible, derive c^T A and 1/(c^T b) into the out arrays. */
static servo_err_t smrc_derive(const smrc_config_t *cfg, int32_t max_period, float *ca,
                               float *inv_cb)
{
    if (cfg->n < 1 || cfg->n > SMRC_NX_MAX) {
        return SERVO_E_NX_RANGE;
    }
    const servo_err_t err = smrc_gains_validate(&cfg->gains, max_period);
    if (err != SERVO_OK) {
        return err;
    }
    const int32_t n = cfg->n;
    float cb = 0.0f;
    float c_sum = 0.0f;
    float b_max = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        if (!fmath_is_finite(cfg->b[i]) || !fmath_is_finite(cfg->c[i])) {
            return SERVO_E_NOT_FINITE;
        }
        for (int32_t j = 0; j < n; ++j) {
            if (!fmath_is_finite(cfg->a[i][j])) {
                return SERVO_E_NOT_FINITE;
            }
        }
        cb += cfg->c[i] * cfg->b[i];
        c_sum += fabsf(cfg->c[i]);
        b_max = (fabsf(cfg->b[i]) > b_max) ? fabsf(cfg->b[i]) : b_max;
    }
    if (!(fabsf(cb) > SMRC_CB_REL_MIN * c_sum * b_max) || !fmath_is_finite(1.0f / cb)) {
        return SERVO_E_CB_ZERO;
    }
    for (int32_t j = 0; j < n; ++j) {
        float acc = 0.0f;
        for (int32_t i = 0; i < n; ++i) {
            acc += cfg->c[i] * cfg->a[i][j];
        }
        if (!fmath_is_finite(acc)) {
            return SERVO_E_NOT_FINITE;
        }
        ca[j] = acc;
    }
    *inv_cb = 1.0f / cb;
    return SERVO_OK;
}

static void smrc_apply(smrc_t *st, const smrc_config_t *cfg, const float *ca, float inv_cb)
{
    st->n = cfg->n;
    st->gains = cfg->gains;
    for (int32_t i = 0; i < SMRC_NX_MAX; ++i) {
        st->c[i] = (i < cfg->n) ? cfg->c[i] : 0.0f;
        st->ca[i] = (i < cfg->n) ? ca[i] : 0.0f;
    }
    st->inv_cb = inv_cb;
}

servo_err_t smrc_init(smrc_t *st, const smrc_config_t *cfg, float *storage,
                      int32_t storage_floats)
{
    if (st == NULL || cfg == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    if (cfg->n < 1 || cfg->n > SMRC_NX_MAX) {
        return SERVO_E_NX_RANGE;
    }
    float ca[SMRC_NX_MAX];
    float inv_cb = 0.0f;
    servo_err_t err = smrc_derive(cfg, storage_floats / (cfg->n + 1), ca, &inv_cb);
    if (err != SERVO_OK) {
        return err;
    }
    smrc_period_t per;
    (void)smrc_period_make(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp,
                           &per); /* checked */
    delay_line_t hist;
    err = delay_line_init(&hist, storage, storage_floats, cfg->n + 1,
                          cfg->gains.period_n + per.extra);
    if (err != SERVO_OK) {
        return err;
    }
    st->hist = hist;
    smrc_apply(st, cfg, ca, inv_cb);
    st->per = per;
    smrc_reset(st);
    return SERVO_OK;
}

servo_err_t smrc_configure(smrc_t *st, const smrc_config_t *cfg)
{
    if (st == NULL || cfg == NULL) {
        return SERVO_E_NULL;
    }
    if (cfg->n < 1 || cfg->n > SMRC_NX_MAX) {
        return SERVO_E_NX_RANGE;
    }
    float ca[SMRC_NX_MAX];
    float inv_cb = 0.0f;
    const servo_err_t err = smrc_derive(cfg, st->hist.capacity / (cfg->n + 1), ca, &inv_cb);
    if (err != SERVO_OK) {
        return err;
    }
    /* The history is the plant's own past only while its meaning is unchanged: same n, N and
     * read (a new Q or fraction re-weighs the period, so it is learned again). */
    const bool shape_changed =
        (cfg->n != st->n) || (smrc_gains_same_period(&cfg->gains, &st->gains) == 0);
    if (shape_changed) {
        /* The kernel only for a new read (checked by smrc_derive); cannot fail: capacity was
         * checked by smrc_derive through max_period. */
        (void)smrc_period_make(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp,
                               &st->per);
        (void)delay_line_init(&st->hist, st->hist.buf, st->hist.capacity, cfg->n + 1,
                              cfg->gains.period_n + st->per.extra);
    }
    smrc_apply(st, cfg, ca, inv_cb);
    if (shape_changed) {
        smrc_reset(st);
    }
    return SERVO_OK;
}

void smrc_reset(smrc_t *st)
{
    delay_line_reset(&st->hist);
    smrc_tick_reset(&st->tick);
}

static float smrc_dot(const float *a, const float *b, int32_t n)
{
    float acc = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        acc += a[i] * b[i];
    }
    return acc;
}

/*
 * Lag N with the period read P of smrc_period.h (the ring is full: N + extra samples):
 *   u[k] = (P u)[k-N] + (c^T b)^-1 [ T(s[k]) - c^T (P x)[k+1-N] - c^T A (x[k] - (P x)[k-N]) ],
 * tap j of (P v)[k-N] at delay N - lead + j, and of (P v)[k+1-N] one tick nearer.
 */
static servo_err_t smrc_compute_filtered(smrc_t *st, const float *x, float s, float *u_req)
{
    const int32_t n = st->n;
    const smrc_period_t *p = &st->per;
    const float *hz = p->hz;
    /* Walk the taps + 1 samples from delay N - lead - 1 (>= 1: N >= lead + 2) on: sample i weighs
     * h_i = hz[i + 2] in s[k+1-N] and h_{i-1} = hz[i + 1] in x[k-N] and u[k-N]; one ring read and
     * one c^T x per sample. Every delay is within 1..length: the ring is full. */
    const int32_t d_near = st->gains.period_n - p->lead - 1;
    float px[SMRC_NX_MAX];
    float pu = 0.0f;
    float s_next_old = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        px[i] = 0.0f;
    }
    for (int32_t i = 0; i <= p->taps; ++i) {
        const float *v = delay_line_at(&st->hist, d_near + i);
        const float w = hz[i + 1];
        s_next_old += hz[i + 2] * smrc_dot(st->c, v, n);
        for (int32_t q = 0; q < n; ++q) {
            px[q] += w * v[q];
        }
        pu += w * v[n];
    }
    float ca_dx = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        ca_dx += st->ca[i] * (x[i] - px[i]);
    }
    const int32_t lag = st->gains.period_n;
    const float target = smrc_gains_target(&st->gains, s, lag);
    const float u = pu + st->inv_cb * (target - s_next_old - ca_dx);
    if (!fmath_is_finite(u)) {
        return SERVO_E_NOT_FINITE;
    }
    smrc_tick_computed(&st->tick, s, lag, target, u);
    *u_req = u;
    return SERVO_OK;
}

servo_err_t smrc_compute(smrc_t *st, const float *x, float *u_req)
{
    const int32_t n = st->n;
    for (int32_t i = 0; i < n; ++i) {
        if (!fmath_is_finite(x[i])) {
            return SERVO_E_NOT_FINITE;
        }
    }
    const float s = smrc_dot(st->c, x, n);
    const int32_t count = delay_line_count(&st->hist);
    const int32_t big_n = st->gains.period_n;
    if (st->per.identity == 0 && count >= st->hist.length) {
        return smrc_compute_filtered(st, x, s, u_req);
    }
    /* A filtered read runs only on the full ring (above); until then the start-up SMC. */
    const int32_t lag = (st->per.identity != 0 && count >= big_n) ? big_n : 1;

    /* x[k-L], u[k-L] and s[k+1-L]; before any history the axis was at rest. */
    const float *old = delay_line_at(&st->hist, lag);
    const float *x_old = (old != NULL) ? old : x;
    const float u_old = (old != NULL) ? old[n] : 0.0f;
    const float *next = (lag > 1) ? delay_line_at(&st->hist, lag - 1) : x;
    const float s_next_old = smrc_dot(st->c, next, n);

    float ca_dx = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        ca_dx += st->ca[i] * (x[i] - x_old[i]);
    }
    const float target = smrc_gains_target(&st->gains, s, lag);
    const float u = u_old + st->inv_cb * (target - s_next_old - ca_dx);
    if (!fmath_is_finite(u)) {
        return SERVO_E_NOT_FINITE;
    }
    smrc_tick_computed(&st->tick, s, lag, target, u);
    *u_req = u;
    return SERVO_OK;
}

void smrc_record(smrc_t *st, const float *x, float u_applied)
{
    float sample[SMRC_NX_MAX + 1];
    const int32_t n = st->n;
    for (int32_t i = 0; i < n; ++i) {
        sample[i] = x[i];
    }
    sample[n] = u_applied;
    delay_line_push(&st->hist, sample);
    smrc_tick_recorded(&st->tick, u_applied);
}

int32_t smrc_lag(const smrc_t *st)
{
    return st->tick.lag;
}

servo_err_t smrc_step(smrc_t *st, const float *x, float u_min, float u_max, float *u_applied)
{
    float u = 0.0f;
    const servo_err_t err = smrc_compute(st, x, &u);
    if (err != SERVO_OK) {
        return err;
    }
    const float ua = fmath_clamp(u, u_min, u_max);
    smrc_record(st, x, ua);
    *u_applied = ua;
    return SERVO_OK;
}
