/* SPDX-License-Identifier: MIT */
#include "servo/app/trk_ref.h"

#include "servo/fmath.h"

float trk_ref_base(const trk_ref_t *t, int32_t phase)
{
    return t->offset_mm + t->amp_mm * fmath_sin_turns((float)phase / (float)t->period_n);
}

/* c at blend tick k: h00(u) dp + h10(u) L dv with u = k / L (cubic Hermite to (0, 0)). */
static float trk_ref_blend(const trk_ref_t *t)
{
    if (t->blend_k >= t->blend_len) {
        return 0.0f;
    }
    const float len = (float)t->blend_len;
    const float u = (float)t->blend_k / len;
    const float u2 = u * u;
    const float u3 = u2 * u;
    const float h00 = 2.0f * u3 - 3.0f * u2 + 1.0f;
    const float h10 = u3 - 2.0f * u2 + u;
    return h00 * t->blend_dp_mm + h10 * len * t->blend_dv_mm;
}

float trk_ref_start(trk_ref_t *t, float offset_mm, float amp_mm, int32_t period_n, float p0_mm,
                    float v0_mm_per_tick, int32_t blend_ticks)
{
    t->offset_mm = offset_mm;
    t->amp_mm = amp_mm;
    t->period_n = (period_n < 2) ? 2 : period_n;
    t->phase = 0;
    t->blend_len = (blend_ticks < 1) ? 1 : blend_ticks;
    t->blend_k = 0;
    const float b0 = trk_ref_base(t, 0);
    t->blend_dp_mm = p0_mm - b0;
    t->blend_dv_mm = v0_mm_per_tick - (trk_ref_base(t, 1) - b0);
    t->out_mm = p0_mm;
    return p0_mm;
}

float trk_ref_step(trk_ref_t *t)
{
    t->phase = (t->phase + 1 >= t->period_n) ? 0 : t->phase + 1;
    if (t->blend_k < t->blend_len) {
        t->blend_k += 1;
    }
    t->out_mm = trk_ref_base(t, t->phase) + trk_ref_blend(t);
    return t->out_mm;
}
