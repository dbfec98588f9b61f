/* SPDX-License-Identifier: MIT */
/* The identification excitation: see servo/app/excite.h. */
#include "servo/app/excite.h"

#include <math.h>

#include "servo/fmath.h"

/* The PRBS's start state: `servo_sim identify`'s default seed (host_sim/sim/src/identify.c). */
#define EXCITE_LFSR_SEED 7u
/* 20 ms bits by default (the host's ID_BIT_S). */
#define EXCITE_BIT_S 0.02f

/* Any context. */
void excite_cfg_default(excite_cfg_t *cfg, int32_t rate_hz)
{
    const int32_t r = (rate_hz > 0) ? rate_hz : 1;
    const float ticks = (EXCITE_BIT_S * (float)r) + 0.5f;
    int32_t bt = (int32_t)ticks;
    if (bt < 1) {
        bt = 1;
    }
    if (bt > EXCITE_BIT_TICKS_MAX) {
        bt = EXCITE_BIT_TICKS_MAX;
    }
    cfg->amp_v = 1.0f;
    cfg->bit_ticks = bt;
    cfg->bits = 2 * EXCITE_PRBS_PERIOD;
    cfg->window_mm = 5.0f;
    cfg->fe_max_mm = 2.0f;
    cfg->sat_ticks_max = 5;
}

/* Any context, pure: excite_check's verdict (static: excite_start uses it too). */
static servo_err_t excite_cfg_verdict(const excite_cfg_t *cfg)
{
    if (!fmath_is_finite(cfg->amp_v) || !fmath_is_finite(cfg->window_mm) ||
        !fmath_is_finite(cfg->fe_max_mm)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(cfg->amp_v > 0.0f) || !(cfg->window_mm > 0.0f) || !(cfg->fe_max_mm > 0.0f)) {
        return SERVO_E_RANGE;
    }
    if (cfg->bit_ticks < 1 || cfg->bit_ticks > EXCITE_BIT_TICKS_MAX || cfg->bits < 1 ||
        cfg->bits > EXCITE_BITS_MAX || cfg->sat_ticks_max < 0) {
        return SERVO_E_RANGE;
    }
    return SERVO_OK;
}

/* Any context, pure. */
servo_err_t excite_check(const excite_cfg_t *cfg)
{
    return excite_cfg_verdict(cfg);
}

/* Any context. */
int32_t excite_run_ticks(const excite_cfg_t *cfg)
{
    return cfg->bits * cfg->bit_ticks; /* <= 8176 x 100000 < 2^31 (excite_check's bounds) */
}

/* Interrupt: the next PRBS bit (x^9 + x^5 + 1), as the host's ident_excitation_next. */
static float excite_next_bit(excite_t *ex)
{
    const uint32_t bit = ((ex->lfsr >> 8) ^ (ex->lfsr >> 4)) & 1u;
    ex->lfsr = ((ex->lfsr << 1) | bit) & 0x1FFu;
    return ((ex->lfsr & 1u) != 0u) ? ex->cfg.amp_v : -ex->cfg.amp_v;
}

/* Interrupt. */
servo_err_t excite_start(excite_t *ex, const excite_cfg_t *cfg, float start_mm)
{
    if (ex->state == (int32_t)EXCITE_RUNNING) {
        return SERVO_E_STATE;
    }
    const servo_err_t err = excite_cfg_verdict(cfg);
    if (err != SERVO_OK) {
        return err;
    }
    if (!fmath_is_finite(start_mm)) {
        return SERVO_E_NOT_FINITE;
    }
    ex->cfg = *cfg;
    ex->start_mm = start_mm;
    ex->lfsr = EXCITE_LFSR_SEED;
    ex->tick_in_bit = 0;
    ex->bits_done = 0;
    ex->sat_run = 0;
    ex->dither_v = excite_next_bit(ex);
    ex->state = (int32_t)EXCITE_RUNNING;
    return SERVO_OK;
}

/* Interrupt: end the run with why; the dither is 0 from now on. */
static float excite_end(excite_t *ex, excite_end_t why)
{
    ex->state = (int32_t)why;
    ex->dither_v = 0.0f;
    return 0.0f;
}

/* Interrupt. */
float excite_step(excite_t *ex, float pos_mm, float following_mm, int32_t saturated)
{
    if (ex->state != (int32_t)EXCITE_RUNNING) {
        return 0.0f;
    }
    /* NaN compares false: a non-finite position or error ends the run as outside / too large. */
    const float d = pos_mm - ex->start_mm;
    if (!(d >= -ex->cfg.window_mm && d <= ex->cfg.window_mm)) {
        return excite_end(ex, EXCITE_END_WINDOW);
    }
    if (!(fabsf(following_mm) <= ex->cfg.fe_max_mm)) {
        return excite_end(ex, EXCITE_END_FOLLOWING);
    }
    ex->sat_run = (saturated != 0) ? (ex->sat_run + 1) : 0;
    if (ex->sat_run > ex->cfg.sat_ticks_max) {
        return excite_end(ex, EXCITE_END_SATURATION);
    }
    if (ex->bits_done >= ex->cfg.bits) {
        return excite_end(ex, EXCITE_END_DONE);
    }
    const float out = ex->dither_v;
    ex->tick_in_bit += 1;
    if (ex->tick_in_bit >= ex->cfg.bit_ticks) {
        ex->tick_in_bit = 0;
        ex->bits_done += 1;
        ex->dither_v = excite_next_bit(ex);
    }
    return out;
}

/* Interrupt. */
void excite_abort(excite_t *ex)
{
    if (ex->state == (int32_t)EXCITE_RUNNING) {
        (void)excite_end(ex, EXCITE_END_ABORTED);
    }
}

/* Any context. */
const char *excite_end_name(int32_t end)
{
    static const char *const k_names[] = {"idle",       "running",   "done",   "window",
                                          "following",  "saturation", "aborted"};
    if (end < 0 || end > (int32_t)EXCITE_END_ABORTED) {
        return "unknown";
    }
    return k_names[end];
}
