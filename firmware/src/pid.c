/* SPDX-License-Identifier: MIT */
#include "servo/pid.h"

#include <stddef.h>

#include "servo/fmath.h"

servo_err_t pid_validate(const pid_config_t *cfg)
{
    if (cfg == NULL) {
        return SERVO_E_NULL;
    }
    const float v[10] = {cfg->kp, cfg->ki, cfg->kd, cfg->kr, cfg->c1,
                         cfg->c2, cfg->u_min, cfg->u_max, cfg->kff_v, cfg->kff_a};
    for (int32_t j = 0; j < 10; ++j) {
        if (!fmath_is_finite(v[j])) {
            return SERVO_E_NOT_FINITE;
        }
    }
    if (!(cfg->kp > 0.0f) || cfg->ki < 0.0f || cfg->kd < 0.0f || cfg->kr < 0.0f ||
        !(cfg->c2 > -1.0f && cfg->c2 <= 1.0f) || !(cfg->u_max > cfg->u_min)) {
        return SERVO_E_RANGE;
    }
    return SERVO_OK;
}

servo_err_t pid_configure(pid_state_t *st, const pid_config_t *cfg)
{
    if (st == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = pid_validate(cfg);
    if (err != SERVO_OK) {
        return err;
    }
    st->cfg = *cfg;
    return SERVO_OK;
}

servo_err_t pid_init(pid_state_t *st, const pid_config_t *cfg)
{
    const servo_err_t err = pid_configure(st, cfg);
    if (err == SERVO_OK) {
        pid_reset(st);
    }
    return err;
}

void pid_reset(pid_state_t *st)
{
    st->i = 0.0f;
    st->d2 = 0.0f;
    st->d3 = 0.0f;
    st->i_on = 1.0f;
    st->r_prev = 0.0f;
    st->primed = 0;
}

servo_err_t pid_step(pid_state_t *st, float r, float r_next, float y, float *u)
{
    if (!fmath_is_finite(r) || !fmath_is_finite(r_next) || !fmath_is_finite(y)) {
        return SERVO_E_NOT_FINITE;
    }
    const pid_config_t *c = &st->cfg;
    /* Before the first sample the axis is taken at rest: no derivative kick, r[k-1] = r[k]. */
    const float d2_prev = (st->primed != 0) ? st->d2 : c->kd * c->c1 * y;
    const float r1 = (st->primed != 0) ? st->r_prev : r;
    const float d_in = c->kd * c->c1 * y;
    const float dpath = d_in - d2_prev - st->d3;
    const float integ = st->i + c->kp * c->ki * (r - y) * st->i_on;
    const float ff = c->kff_v * (r_next - r) + c->kff_a * (r_next - 2.0f * r + r1);
    const float v = c->kp * (c->kr * r - y - dpath) + integ + ff;
    if (!fmath_is_finite(v)) {
        return SERVO_E_NOT_FINITE;
    }
    const float out = fmath_clamp(v, c->u_min, c->u_max);
    st->i = integ;
    st->d2 = d_in;
    st->d3 = dpath * c->c2;
    st->i_on = (out == v) ? 1.0f : 0.0f;
    st->r_prev = r;
    st->primed = 1;
    *u = out;
    return SERVO_OK;
}
