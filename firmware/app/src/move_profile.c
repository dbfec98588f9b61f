/* SPDX-License-Identifier: MIT */
#include "servo/app/move_profile.h"

#include <math.h>

#include "servo/fmath.h"

/*
 * Fixed point of the window's sum: q(x) = x 2^30 truncated to an integer, clamped to +-2^50
 * (|x| <= 2^20 mm = 1048 m, a hundred times the soft-limit range +-1e4 mm, where |q| < 2^43.3).
 * The start ramp's values are ramp_p - ramp_v (m-1-j) with |ramp_p| <= 2^50 and
 * |ramp_v| <= 2^39 (512 mm per tick), so |ramp_v (m-1)| < 2^50 for m <= 2048 = 2^11: every value
 * in the window is below 2^51 in magnitude and the sum of at most 2^11 of them below 2^62 < 2^63.
 * The initial sum m ramp_p - ramp_v m(m-1)/2 is within 2^61 + 2^60. No overflow, by these bounds.
 * q() is a pure function of the stored float's bits: the integer subtracted when a value leaves
 * the window is the one added when it entered, so the sum never drifts.
 */
#define MP_Q_INV 1073741824.0f             /* 2^30 per mm */
#define MP_Q_LIM 1125899906842624.0f       /* 2^50 */
#define MP_RAMP_V_LIM 549755813888.0f      /* 2^39 */

/* Braking-curve levels computed exactly (piecewise linear); above, the curve is the smooth one. */
#define MP_EXACT_LEVELS 4194304.0f         /* 2^22: n + 1 and the products stay exact */
/* Tolerances for float rounding: a velocity step may exceed a_max Ts by 0.1 % (onto the braking
 * curve, or the landing step), the landing step v_max by 0.01 %. */
#define MP_DV_TOL 1.001f
#define MP_V_TOL 1.0001f

/* Admissible ranges the limits are clamped into (wider than the drive's parameter ranges). */
#define MP_V_MIN 1.0e-3f
#define MP_V_MAX 1.0e6f
#define MP_A_MIN 1.0e-3f
#define MP_A_MAX 1.0e8f
#define MP_TS_MIN 1.0e-6f
#define MP_TS_MAX 1.0f

/* s + e == a + b exactly (Knuth's TwoSum, round to nearest, no reassociation). */
static void mp_two_sum(float a, float b, float *s, float *e)
{
    const float x = a + b;
    const float bv = x - a;
    *e = (a - (x - bv)) + (b - bv);
    *s = x;
}

static int64_t mp_q(float x_mm)
{
    return (int64_t)fmath_clamp(x_mm * MP_Q_INV, -MP_Q_LIM, MP_Q_LIM);
}

int32_t move_profile_ma_len_for(float jerk_time_s, float ts_s)
{
    if (!(jerk_time_s >= 0.0f) || !(ts_s > 0.0f)) {
        return 2000000000;
    }
    const float t = jerk_time_s / ts_s + 0.5f;
    if (t >= 2.0e9f) {
        return 2000000000;
    }
    return (t < 1.0f) ? 1 : (int32_t)t;
}

float move_profile_start(move_profile_t *mp, const move_profile_limits_t *lim, float p0_mm,
                         float v0_mm_s)
{
    mp->lim.v_max_mm_s = fmath_clamp(lim->v_max_mm_s, MP_V_MIN, MP_V_MAX);
    mp->lim.a_max_mm_s2 = fmath_clamp(lim->a_max_mm_s2, MP_A_MIN, MP_A_MAX);
    mp->lim.ts_s = fmath_clamp(lim->ts_s, MP_TS_MIN, MP_TS_MAX);
    mp->lim.ma_len = (lim->ma_len < 1) ? 1 : ((lim->ma_len > MOVE_PROFILE_MA_MAX) ? MOVE_PROFILE_MA_MAX : lim->ma_len);
    const int32_t m = mp->lim.ma_len;
    const float ts = mp->lim.ts_s;
    const float v0 = fmath_is_finite(v0_mm_s) ? v0_mm_s : 0.0f;
    /* The mean of a ramp ending at p_raw lags it by v0 Ts (m-1)/2: lead by that much. */
    mp_two_sum(p0_mm, v0 * ts * 0.5f * (float)(m - 1), &mp->p_raw_mm, &mp->p_lo_mm);
    mp->v_raw_mm_s = v0;
    mp->v_lo_mm_s = 0.0f;
    /* The window holds the ramp p_raw - v0 Ts (m-1-j), j = 0..m-1, implicitly: a slot not yet
     * written since the start holds ramp_p - ramp_v (m-1-j) (integers, so its exit from the sum
     * is exact), and their sum has a closed form. O(1) whatever m. */
    mp->ramp_p_q = mp_q(mp->p_raw_mm);
    mp->ramp_v_q = (int64_t)fmath_clamp(v0 * ts * MP_Q_INV, -MP_RAMP_V_LIM, MP_RAMP_V_LIM);
    mp->sum_q = (int64_t)m * mp->ramp_p_q - mp->ramp_v_q * (((int64_t)m * (int64_t)(m - 1)) / 2);
    mp->written = 0;
    mp->head = 0;
    /* At rest every entry equals p_raw; moving, only the newest does. */
    mp->run_len = (v0 == 0.0f) ? m : 1;
    mp->out_scale = MOVE_PROFILE_Q_MM / (float)m;
    mp->target_mm = p0_mm;
    mp->stopping = true;
    mp->out_mm = p0_mm;
    return p0_mm;
}

void move_profile_set_target(move_profile_t *mp, float target_mm)
{
    if (!fmath_is_finite(target_mm)) {
        mp->stopping = true;
        return;
    }
    mp->target_mm = target_mm;
    mp->stopping = false;
}

void move_profile_stop(move_profile_t *mp)
{
    mp->stopping = true;
}

/*
 * Highest speed from which the discrete trapezoid (speed falling by dv = a Ts per tick, each tick
 * moving speed * Ts) stops within dist. From speed s in [n dv, (n+1) dv] it covers
 * Ts ((n+1) s - dv n (n+1)/2) before rest: linear in s, equal to dv Ts n(n+1)/2 at s = n dv.
 * n is the whole part of the smooth curve's speed -h + sqrt(h^2 + 2 a dist), h = dv/2, which
 * passes through those points (computed without cancellation); between them the exact curve is
 * the chord, so that from a speed on it the next is exactly dv less and the last step lands.
 */
static float mp_brake_speed(float dist, float a, float dv, float ts)
{
    const float h = 0.5f * dv;
    const float two_ad = 2.0f * a * dist;
    float vb = two_ad / (h + sqrtf(h * h + two_ad));
    const float r = vb / dv;
    if (r < MP_EXACT_LEVELS) {
        const float n = (float)(int32_t)r;
        vb = dist / ((n + 1.0f) * ts) + h * n;
    }
    return vb;
}

/* One tick of the inner trapezoid. */
static void move_profile_inner(move_profile_t *mp)
{
    const float ts = mp->lim.ts_s;
    const float a = mp->lim.a_max_mm_s2;
    const float v_max = mp->lim.v_max_mm_s;
    const float dv = a * ts;
    const float v = mp->v_raw_mm_s;
    float v_goal = 0.0f;
    if (!mp->stopping) {
        /* Remaining distance: target - p_raw is exact near the target (Sterbenz), and so d
         * keeps its relative precision down to 0. */
        const float d = (mp->target_mm - mp->p_raw_mm) - mp->p_lo_mm;
        /* Land when one step within the limits covers d: its speed s = d/Ts is within v_max, a
         * speed change of at most dv from v, and at most dv from the rest that follows. */
        const float s = d / ts;
        const float s_max = (dv < v_max) ? (dv * MP_DV_TOL) : (v_max * MP_V_TOL);
        if (fabsf(s) <= s_max && fabsf(s - v) <= dv * MP_DV_TOL) {
            mp->p_raw_mm = mp->target_mm; /* the last step lands exactly */
            mp->p_lo_mm = 0.0f;
            mp->v_raw_mm_s = 0.0f;
            mp->v_lo_mm_s = 0.0f;
            return;
        }
        const float vb = mp_brake_speed(fabsf(d), a, dv, ts);
        const float vm = (vb < v_max) ? vb : v_max;
        v_goal = (d >= 0.0f) ? vm : -vm;
    }
    const float dvel = (v_goal - mp->v_raw_mm_s) - mp->v_lo_mm_s;
    if (fabsf(dvel) <= dv * MP_DV_TOL) {
        mp->v_raw_mm_s = v_goal; /* on the goal (the braking curve, v_max, or rest) exactly */
        mp->v_lo_mm_s = 0.0f;
    } else {
        /* Braking towards the target above the braking curve: at dv (1 + 0.1 %), so that float
         * rounding of the curve (relative 2^-24 of the speed) is absorbed instead of growing. */
        const bool braking = !mp->stopping && (dvel * v < 0.0f) && (v_goal * v > 0.0f);
        const float step_v = braking ? (dv * MP_DV_TOL) : dv;
        mp_two_sum(mp->v_raw_mm_s, mp->v_lo_mm_s + ((dvel > 0.0f) ? step_v : -step_v),
                   &mp->v_raw_mm_s, &mp->v_lo_mm_s);
    }
    if (mp->v_raw_mm_s != 0.0f || mp->v_lo_mm_s != 0.0f) {
        const float step = mp->v_raw_mm_s * ts + (mp->v_lo_mm_s * ts + mp->p_lo_mm);
        mp_two_sum(mp->p_raw_mm, step, &mp->p_raw_mm, &mp->p_lo_mm);
    }
}

float move_profile_step(move_profile_t *mp)
{
    const float p_before = mp->p_raw_mm;
    move_profile_inner(mp);
    const int32_t m = mp->lim.ma_len;
    const float p = mp->p_raw_mm;
    int64_t leaving;
    if (mp->written < m) {
        /* Not written since the start (then head == written): the implicit ramp's value. */
        leaving = mp->ramp_p_q - mp->ramp_v_q * (int64_t)(m - 1 - mp->head);
        mp->written += 1;
    } else {
        leaving = mp_q(mp->ring_mm[mp->head]);
    }
    mp->sum_q += mp_q(p) - leaving;
    mp->ring_mm[mp->head] = p;
    mp->head = (mp->head + 1 >= m) ? 0 : mp->head + 1;
    if (p == p_before) {
        mp->run_len = (mp->run_len < m) ? (mp->run_len + 1) : m;
    } else {
        mp->run_len = 1;
    }
    mp->out_mm = (float)mp->sum_q * mp->out_scale;
    if (mp->run_len >= m && mp->v_raw_mm_s == 0.0f) {
        mp->out_mm = p; /* exact rest: the fixed-point mean of equal floats can round */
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
