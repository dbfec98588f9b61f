/* SPDX-License-Identifier: MIT */
/* The reference of the lockstep test (see smrc_arx_ref.h): firmware/src/smrc_arx.c as it was
 * before the restructured step, with delay_line.c, reaching_law_next, smrc_gains_target and the
 * smrc_tick_ helpers it called copied in. Do not "improve" this file: it is the specification. */
#include "smrc_arx_ref.h"

#include <math.h>
#include <stddef.h>

#include "servo/fmath.h"

#define SMRC_ARX_REF_GAIN_MIN 1.0e-6f

/* ---- delay_line.c / delay_line.h of that time ---- */

static servo_err_t ref_ring_init(smrc_arx_ref_ring_t *dl, float *storage, int32_t capacity_floats,
                                 int32_t width, int32_t length)
{
    if (dl == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    if (width < 1 || length < 1 || capacity_floats < 1) {
        return SERVO_E_RANGE;
    }
    if (length > capacity_floats / width) {
        return SERVO_E_CAPACITY;
    }
    dl->buf = storage;
    dl->capacity = capacity_floats;
    dl->width = width;
    dl->length = length;
    dl->head = 0;
    dl->count = 0;
    return SERVO_OK;
}

static void ref_ring_reset(smrc_arx_ref_ring_t *dl)
{
    dl->head = 0;
    dl->count = 0;
}

static void ref_ring_push(smrc_arx_ref_ring_t *dl, const float *sample)
{
    float *dst = &dl->buf[dl->head * dl->width];
    for (int32_t i = 0; i < dl->width; ++i) {
        dst[i] = sample[i];
    }
    dl->head = (dl->head + 1 < dl->length) ? (dl->head + 1) : 0;
    if (dl->count < dl->length) {
        dl->count++;
    }
}

static int32_t ref_ring_count(const smrc_arx_ref_ring_t *dl)
{
    return dl->count;
}

static const float *ref_ring_at(const smrc_arx_ref_ring_t *dl, int32_t delay)
{
    if (delay < 1 || delay > dl->count) {
        return NULL;
    }
    int32_t idx = dl->head - delay;
    if (idx < 0) {
        idx += dl->length;
    }
    return &dl->buf[idx * dl->width];
}

/* ---- reaching_law_next, smrc_gains_target, smrc_tick_* of that time ---- */

static float ref_reaching_law_next(const reaching_law_t *law, float s)
{
    const float den = fabsf(s) + law->delta;
    const float sw = (den > 0.0f) ? (law->eps * (s / den)) : 0.0f;
    return (1.0f - law->rho) * s - sw;
}

static float ref_gains_target(const smrc_gains_t *g, float s, int32_t lag)
{
    const float dstar = (lag == g->period_n) ? g->dstar : 0.0f;
    return ref_reaching_law_next(&g->law, s) - dstar;
}

static void ref_tick_reset(smrc_tick_t *t)
{
    t->s = 0.0f;
    t->lag = 1;
    t->target = 0.0f;
    t->u_req = 0.0f;
    t->computed = 0;
    t->target_valid = 0;
    t->d_meas = 0.0f;
    t->d_meas_lag = 0;
}

static void ref_tick_computed(smrc_tick_t *t, float s, int32_t lag, float target, float u_req)
{
    if (t->target_valid != 0) {
        t->d_meas = s - t->target;
        t->d_meas_lag = t->lag;
    } else {
        t->d_meas_lag = 0;
    }
    t->s = s;
    t->lag = lag;
    t->target = target;
    t->u_req = u_req;
    t->computed = 1;
}

static void ref_tick_recorded(smrc_tick_t *t, float u_applied)
{
    t->target_valid = (t->computed != 0 && u_applied == t->u_req) ? 1 : 0;
    t->computed = 0;
}

/* ---- smrc_arx.c of that time ---- */

servo_err_t smrc_arx_ref_validate(const smrc_arx_config_t *cfg, int32_t max_period)
{
    if (cfg == NULL) {
        return SERVO_E_NULL;
    }
    const float coef[6] = {cfg->a1, cfg->a2, cfg->b1, cfg->b2, cfg->c1, cfg->c2};
    for (int i = 0; i < 6; ++i) {
        if (!fmath_is_finite(coef[i])) {
            return SERVO_E_NOT_FINITE;
        }
    }
    const servo_err_t err = smrc_gains_validate(&cfg->gains, max_period);
    if (err != SERVO_OK) {
        return err;
    }
    if (!(fabsf(cfg->b1) > SMRC_ARX_REF_GAIN_MIN) ||
        !(fabsf(cfg->c2 * cfg->b1) > SMRC_ARX_REF_GAIN_MIN)) {
        return SERVO_E_CB_ZERO;
    }
    return SERVO_OK;
}

int32_t smrc_arx_ref_max_period(int32_t storage_floats)
{
    const int32_t n = storage_floats / 2 - 1;
    return (n < SERVO_N_MAX) ? n : SERVO_N_MAX;
}

servo_err_t smrc_arx_ref_init(smrc_arx_ref_t *st, const smrc_arx_config_t *cfg, float *storage,
                              int32_t storage_floats)
{
    if (st == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    servo_err_t err = smrc_arx_ref_validate(cfg, smrc_arx_ref_max_period(storage_floats));
    if (err != SERVO_OK) {
        return err;
    }
    smrc_arx_ref_ring_t hist;
    err = ref_ring_init(&hist, storage, storage_floats, 2, cfg->gains.period_n + 1);
    if (err != SERVO_OK) {
        return err;
    }
    st->hist = hist;
    st->cfg = *cfg;
    st->inv_b1 = 1.0f / cfg->b1;
    st->inv_c2b1 = 1.0f / (cfg->c2 * cfg->b1);
    smrc_arx_ref_reset(st);
    return SERVO_OK;
}

servo_err_t smrc_arx_ref_configure(smrc_arx_ref_t *st, const smrc_arx_config_t *cfg)
{
    if (st == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = smrc_arx_ref_validate(cfg, smrc_arx_ref_max_period(st->hist.capacity));
    if (err != SERVO_OK) {
        return err;
    }
    const int period_changed = (cfg->gains.period_n != st->cfg.gains.period_n);
    st->cfg = *cfg;
    st->inv_b1 = 1.0f / cfg->b1;
    st->inv_c2b1 = 1.0f / (cfg->c2 * cfg->b1);
    if (period_changed) {
        (void)ref_ring_init(&st->hist, st->hist.buf, st->hist.capacity, 2, cfg->gains.period_n + 1);
        smrc_arx_ref_reset(st);
    }
    return SERVO_OK;
}

void smrc_arx_ref_reset(smrc_arx_ref_t *st)
{
    ref_ring_reset(&st->hist);
    st->fresh = 0;
    st->r_prev = 0.0f;
    st->e = 0.0f;
    ref_tick_reset(&st->tick);
}

void smrc_arx_ref_mark(smrc_arx_ref_t *st)
{
    st->fresh = 0;
}

static void ref_past(const smrc_arx_ref_t *st, int32_t delay, float y_now, float *y, float *u)
{
    const int32_t count = ref_ring_count(&st->hist);
    const int32_t d = (delay <= count) ? delay : count;
    const float *p = (d >= 1) ? ref_ring_at(&st->hist, d) : NULL;
    *y = (p != NULL) ? p[0] : y_now;
    *u = (p != NULL && d == delay) ? p[1] : 0.0f;
}

servo_err_t smrc_arx_ref_compute(smrc_arx_ref_t *st, float y, float r, float r_next, float *u_req)
{
    if (!fmath_is_finite(y) || !fmath_is_finite(r) || !fmath_is_finite(r_next)) {
        return SERVO_E_NOT_FINITE;
    }
    const smrc_arx_config_t *c = &st->cfg;
    const int32_t count = ref_ring_count(&st->hist);
    const int32_t big_n = c->gains.period_n;
    const int32_t lag = (st->fresh >= big_n + 1) ? big_n : 1;

    float y1, u1, yl, ul, yl1, ul1, yl_next, u_unused;
    ref_past(st, 1, y, &y1, &u1);
    ref_past(st, lag, y, &yl, &ul);
    ref_past(st, lag + 1, y, &yl1, &ul1);
    if (lag > 1) {
        ref_past(st, lag - 1, y, &yl_next, &u_unused);
    } else {
        yl_next = y;
    }
    const float r1 = (count >= 1) ? st->r_prev : r;
    const float e1 = y1 - r1;
    const float e2 = y - r;
    const float s = c->c1 * e1 + c->c2 * e2;
    const float target = ref_gains_target(&c->gains, s, lag);
    const float ff = r_next - yl_next + c->a1 * (y - yl) + c->a2 * (y1 - yl1) - c->b2 * (u1 - ul1);
    const float u = ul + st->inv_c2b1 * (target - c->c1 * e2) + st->inv_b1 * ff;
    if (!fmath_is_finite(u)) {
        return SERVO_E_NOT_FINITE;
    }
    ref_tick_computed(&st->tick, s, lag, target, u);
    st->e = e2;
    *u_req = u;
    return SERVO_OK;
}

void smrc_arx_ref_record(smrc_arx_ref_t *st, float y, float r, float u_applied)
{
    const float sample[2] = {y, u_applied};
    ref_ring_push(&st->hist, sample);
    st->fresh = (st->fresh < st->hist.length) ? (st->fresh + 1) : st->hist.length;
    st->r_prev = r;
    ref_tick_recorded(&st->tick, u_applied);
}

int32_t smrc_arx_ref_history(const smrc_arx_ref_t *st)
{
    return ref_ring_count(&st->hist);
}
