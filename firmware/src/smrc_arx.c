/* SPDX-License-Identifier: MIT */
#include "servo/smrc_arx.h"

#include <math.h>
#include <stddef.h>

#include "servo/fmath.h"

/* |b1| and |c2 b1| below this are not invertible in float without amplifying noise into u. */
#define SMRC_ARX_GAIN_MIN 1.0e-6f

servo_err_t smrc_arx_validate(const smrc_arx_config_t *cfg, int32_t max_period)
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
    if (!(fabsf(cfg->b1) > SMRC_ARX_GAIN_MIN) || !(fabsf(cfg->c2 * cfg->b1) > SMRC_ARX_GAIN_MIN)) {
        return SERVO_E_CB_ZERO;
    }
    return SERVO_OK;
}

int32_t smrc_arx_max_period(int32_t storage_floats)
{
    const int32_t n = storage_floats / 2 - 1;
    return (n < SERVO_N_MAX) ? n : SERVO_N_MAX;
}

servo_err_t smrc_arx_init(smrc_arx_t *st, const smrc_arx_config_t *cfg, float *storage,
                          int32_t storage_floats)
{
    if (st == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    servo_err_t err = smrc_arx_validate(cfg, smrc_arx_max_period(storage_floats));
    if (err != SERVO_OK) {
        return err;
    }
    delay_line_t hist;
    err = delay_line_init(&hist, storage, storage_floats, 2, cfg->gains.period_n + 1);
    if (err != SERVO_OK) {
        return err;
    }
    st->hist = hist;
    st->cfg = *cfg;
    st->inv_b1 = 1.0f / cfg->b1;
    st->inv_c2b1 = 1.0f / (cfg->c2 * cfg->b1);
    smrc_arx_reset(st);
    return SERVO_OK;
}

servo_err_t smrc_arx_configure(smrc_arx_t *st, const smrc_arx_config_t *cfg)
{
    if (st == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = smrc_arx_validate(cfg, smrc_arx_max_period(st->hist.capacity));
    if (err != SERVO_OK) {
        return err;
    }
    const int period_changed = (cfg->gains.period_n != st->cfg.gains.period_n);
    st->cfg = *cfg;
    st->inv_b1 = 1.0f / cfg->b1;
    st->inv_c2b1 = 1.0f / (cfg->c2 * cfg->b1);
    if (period_changed) {
        /* Cannot fail: capacity was checked through max_period. */
        (void)delay_line_init(&st->hist, st->hist.buf, st->hist.capacity, 2,
                              cfg->gains.period_n + 1);
        smrc_arx_reset(st);
    }
    return SERVO_OK;
}

void smrc_arx_reset(smrc_arx_t *st)
{
    delay_line_reset(&st->hist);
    st->fresh = 0;
    st->r_prev = 0.0f;
    st->e = 0.0f;
    smrc_tick_reset(&st->tick);
}

void smrc_arx_mark(smrc_arx_t *st)
{
    st->fresh = 0;
}

/* y and u recorded `delay` ticks ago; before the first sample: at rest at y_now, u = 0. */
static void smrc_arx_past(const smrc_arx_t *st, int32_t delay, float y_now, float *y, float *u)
{
    const int32_t count = delay_line_count(&st->hist);
    const int32_t d = (delay <= count) ? delay : count;
    const float *p = (d >= 1) ? delay_line_at(&st->hist, d) : NULL;
    *y = (p != NULL) ? p[0] : y_now;
    *u = (p != NULL && d == delay) ? p[1] : 0.0f;
}

servo_err_t smrc_arx_compute(smrc_arx_t *st, float y, float r, float r_next, float *u_req)
{
    if (!fmath_is_finite(y) || !fmath_is_finite(r) || !fmath_is_finite(r_next)) {
        return SERVO_E_NOT_FINITE;
    }
    const smrc_arx_config_t *c = &st->cfg;
    const int32_t count = delay_line_count(&st->hist);
    const int32_t big_n = c->gains.period_n;
    const int32_t lag = (st->fresh >= big_n + 1) ? big_n : 1; /* fresh <= count */

    float y1, u1, yl, ul, yl1, ul1, yl_next, u_unused;
    smrc_arx_past(st, 1, y, &y1, &u1);           /* y[k-1], u[k-1] */
    smrc_arx_past(st, lag, y, &yl, &ul);         /* y[k-L], u[k-L] */
    smrc_arx_past(st, lag + 1, y, &yl1, &ul1);   /* y[k-1-L], u[k-1-L] */
    if (lag > 1) {
        smrc_arx_past(st, lag - 1, y, &yl_next, &u_unused); /* y[k+1-L] */
    } else {
        yl_next = y;
    }
    const float r1 = (count >= 1) ? st->r_prev : r;
    const float e1 = y1 - r1;
    const float e2 = y - r;
    const float s = c->c1 * e1 + c->c2 * e2;
    const float target = smrc_gains_target(&c->gains, s, lag);
    const float ff = r_next - yl_next + c->a1 * (y - yl) + c->a2 * (y1 - yl1) - c->b2 * (u1 - ul1);
    const float u = ul + st->inv_c2b1 * (target - c->c1 * e2) + st->inv_b1 * ff;
    if (!fmath_is_finite(u)) {
        return SERVO_E_NOT_FINITE;
    }
    smrc_tick_computed(&st->tick, s, lag, target, u);
    st->e = e2;
    *u_req = u;
    return SERVO_OK;
}

void smrc_arx_record(smrc_arx_t *st, float y, float r, float u_applied)
{
    const float sample[2] = {y, u_applied};
    delay_line_push(&st->hist, sample);
    st->fresh = (st->fresh < st->hist.length) ? (st->fresh + 1) : st->hist.length;
    st->r_prev = r;
    smrc_tick_recorded(&st->tick, u_applied);
}

int32_t smrc_arx_history(const smrc_arx_t *st)
{
    return delay_line_count(&st->hist);
}
