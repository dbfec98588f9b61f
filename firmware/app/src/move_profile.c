/* SPDX-License-Identifier: MIT */
#include "servo/app/move_profile.h"

#include <math.h>

#include "servo/fmath.h"

float move_profile_start(move_profile_t *mp, const move_profile_limits_t *lim, float p0_mm,
                         float v0_mm_s)
{
    mp->lim = *lim;
    mp->lim.ma_len = (lim->ma_len < 1) ? 1 : ((lim->ma_len > MOVE_PROFILE_MA_MAX) ? MOVE_PROFILE_MA_MAX : lim->ma_len);
    const int32_t m = mp->lim.ma_len;
    const float ts = mp->lim.ts_s;
    /* The mean of a ramp ending at p_raw lags it by v0 Ts (m-1)/2: lead by that much. */
    mp->p_raw_mm = p0_mm + v0_mm_s * ts * 0.5f * (float)(m - 1);
    mp->v_raw_mm_s = v0_mm_s;
    for (int32_t j = 0; j < m; ++j) {
        mp->ring_mm[j] = mp->p_raw_mm - v0_mm_s * ts * (float)(m - 1 - j);
    }
    mp->head = 0;
    /* At rest every entry equals p_raw; moving, only the newest does. */
    mp->run_len = (v0_mm_s == 0.0f) ? m : 1;
    mp->target_mm = p0_mm;
    mp->stopping = true;
    mp->out_mm = p0_mm;
    return p0_mm;
}

void move_profile_set_target(move_profile_t *mp, float target_mm)
{
    mp->target_mm = target_mm;
    mp->stopping = false;
}

void move_profile_stop(move_profile_t *mp)
{
    mp->stopping = true;
}

/* One tick of the inner trapezoid. */
static void move_profile_inner(move_profile_t *mp)
{
    const float ts = mp->lim.ts_s;
    const float a = mp->lim.a_max_mm_s2;
    const float dv_max = a * ts;
    float v_goal = 0.0f;
    const float d = mp->target_mm - mp->p_raw_mm;
    if (!mp->stopping) {
        /* Discrete braking curve: v (v + a Ts) / (2 a) = |d|, so the stop lands without overshoot. */
        const float h = 0.5f * dv_max;
        const float vb = -h + sqrtf(h * h + 2.0f * a * fabsf(d));
        const float vm = (vb < mp->lim.v_max_mm_s) ? vb : mp->lim.v_max_mm_s;
        v_goal = (d >= 0.0f) ? vm : -vm;
    }
    const float v = mp->v_raw_mm_s + fmath_clamp(v_goal - mp->v_raw_mm_s, -dv_max, dv_max);
    if (!mp->stopping && d * v >= 0.0f && fabsf(d) <= fabsf(v) * ts && fabsf(v) <= 1.001f * dv_max) {
        mp->p_raw_mm = mp->target_mm; /* the last step lands exactly */
        mp->v_raw_mm_s = 0.0f;
        return;
    }
    mp->v_raw_mm_s = v;
    mp->p_raw_mm += v * ts;
}

float move_profile_step(move_profile_t *mp)
{
    move_profile_inner(mp);
    const int32_t m = mp->lim.ma_len;
    const int32_t newest = (mp->head == 0) ? (m - 1) : (mp->head - 1);
    if (mp->ring_mm[newest] == mp->p_raw_mm) {
        mp->run_len = (mp->run_len < m) ? (mp->run_len + 1) : m;
    } else {
        mp->run_len = 1;
    }
    mp->ring_mm[mp->head] = mp->p_raw_mm;
    mp->head = (mp->head + 1 >= m) ? 0 : mp->head + 1;
    /* Summed afresh every tick: no running-sum drift, bounded by MOVE_PROFILE_MA_MAX. */
    float sum = 0.0f;
    for (int32_t j = 0; j < m; ++j) {
        sum += mp->ring_mm[j];
    }
    mp->out_mm = sum / (float)m;
    if (mp->run_len >= m && mp->v_raw_mm_s == 0.0f) {
        mp->out_mm = mp->p_raw_mm; /* exact rest: the mean of equal floats can round */
    }
    return mp->out_mm;
}

bool move_profile_done(const move_profile_t *mp)
{
    if (mp->v_raw_mm_s != 0.0f || (!mp->stopping && mp->p_raw_mm != mp->target_mm)) {
        return false;
    }
    return mp->run_len >= mp->lim.ma_len; /* the whole average window holds p_raw */
}
