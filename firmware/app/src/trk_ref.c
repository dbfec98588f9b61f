/* SPDX-License-Identifier: MIT */
#include "servo/app/trk_ref.h"

#include <math.h>
#include <stddef.h>

#include "servo/fmath.h"

static int32_t trk_ref_clamp_n(int32_t n)
{
    return (n < 2) ? 2 : ((n > TRK_REF_N_MAX) ? TRK_REF_N_MAX : n);
}

/* offset + A sin(2 pi (4 ph + q) / (4 N)) with ph = phase mod N: integer quarter-turn phase, one
 * rounding (the quotient of two exact floats, 4 N <= 2^24), so base(j + N) == base(j) bit for bit. */
static float trk_ref_base_q(float offset_mm, float amp_mm, int32_t n, int32_t q, int32_t phase)
{
    int32_t ph = phase % n;
    if (ph < 0) {
        ph += n;
    }
    const int32_t n4 = 4 * n;
    int32_t qq = 4 * ph + q; /* < 8 N: one wrap */
    if (qq >= n4) {
        qq -= n4;
    }
    return offset_mm + amp_mm * fmath_sin_turns((float)qq / (float)n4);
}

float trk_ref_base(const trk_ref_t *t, int32_t phase)
{
    return trk_ref_base_q(t->offset_mm, t->amp_mm, t->period_sub, t->quarter_q, phase);
}

/* The period in phase units and the units per tick (a whole period: ticks, exactly as before). */
static void trk_ref_units(const trk_path_t *path, int32_t n, int32_t *period_sub, int32_t *step)
{
    const int32_t fq = path->frac_q8;
    if (fq > 0 && fq < TRK_REF_SUB && n <= TRK_REF_N_FRAC_MAX) {
        *period_sub = TRK_REF_SUB * n + fq;
        *step = TRK_REF_SUB;
    } else {
        *period_sub = n;
        *step = 1;
    }
}

servo_err_t trk_ref_path_fits(const trk_path_t *path, float ts_s, float v_max_mm_s,
                              float a_max_mm_s2, float pos_min_mm, float pos_max_mm)
{
    if (path == NULL) {
        return SERVO_E_NULL;
    }
    const float a = path->amp_mm;
    const float off = path->offset_mm;
    if (!fmath_is_finite(a) || !fmath_is_finite(off) || !fmath_is_finite(ts_s) ||
        !fmath_is_finite(v_max_mm_s) || !fmath_is_finite(a_max_mm_s2) ||
        !fmath_is_finite(pos_min_mm) || !fmath_is_finite(pos_max_mm)) {
        return SERVO_E_NOT_FINITE;
    }
    if (path->period_n < 2 || path->period_n > TRK_REF_N_MAX || path->frac_q8 < 0 ||
        path->frac_q8 >= TRK_REF_SUB || (path->frac_q8 > 0 && path->period_n > TRK_REF_N_FRAC_MAX)) {
        return SERVO_E_N_RANGE;
    }
    if (!(a >= 0.0f) || !(ts_s > 0.0f) || !(v_max_mm_s > 0.0f) || !(a_max_mm_s2 > 0.0f)) {
        return SERVO_E_RANGE;
    }
    /* Sampled sine: |r[k+1]-r[k]| <= 2 A sin(pi/N), |second difference| <= 4 A sin^2(pi/N). */
    /* N as a float: exact (N <= 2^24 whole; 256 N + frac <= 2^22 with a fraction). */
    const float n_f = (float)path->period_n + ((float)path->frac_q8 / (float)TRK_REF_SUB);
    const float s = fmath_sin_turns(0.5f / n_f);
    const float dv_mm = 2.0f * a * s;
    const float d2_mm = 2.0f * dv_mm * s;
    if (dv_mm > v_max_mm_s * ts_s || d2_mm > a_max_mm_s2 * ts_s * ts_s) {
        return SERVO_E_RANGE;
    }
    if (!(off - a >= pos_min_mm) || !(off + a <= pos_max_mm)) {
        return SERVO_E_RANGE;
    }
    return SERVO_OK;
}

/* Quarter-turn phase of the chosen extreme and the path's shape; shared by both entries. */
static void trk_ref_setup(trk_ref_t *t, move_profile_t *prof, const trk_path_t *path, float p_stop_mm)
{
    const int32_t n = trk_ref_clamp_n(path->period_n);
    int32_t p_sub = n;
    int32_t step = 1;
    trk_ref_units(path, n, &p_sub, &step);
    t->approach = prof;
    t->offset_mm = path->offset_mm;
    t->amp_mm = path->amp_mm;
    t->period_n = n;
    t->period_sub = p_sub;
    t->sub_step = step;
    t->path_ticks = 0;
    const int32_t p4 = 4 * p_sub;
    t->quarter_len = p4;
    t->quarter_step = 4 * step;
    t->turns_den = (float)p4; /* exact: 4 P <= 2^24 */
    /* base(0) of each entry, trk_ref_base_q(offset, A, P, q, 0) without its arithmetic: the turns
     * are P / (4 P) = 0.25 (crest, q = P) and 3 P / (4 P) = 0.75 (trough, q = 3 P), both exact,
     * which fmath_sin_turns reduces to 0.25 and 0.75 - 1 = -0.25: fmath_sin_half_turn of those
     * constants, the same bits (and no sine at run time: the compiler folds them). */
    const float crest = t->offset_mm + (t->amp_mm * fmath_sin_half_turn(0.25f));
    const float trough = t->offset_mm + (t->amp_mm * fmath_sin_half_turn(-0.25f));
    const bool use_trough = fabsf(p_stop_mm - trough) < fabsf(p_stop_mm - crest); /* ties: crest */
    t->quarter_q = use_trough ? 3 * p_sub : p_sub;
    t->quarter_pos = t->quarter_q; /* 4 * 0 + q, in [0, 4 P) */
    t->entry_mm = use_trough ? trough : crest;
}

/* At rest exactly on the entry point: the present output is base(0), the path runs at once. */
static bool trk_ref_start_on_path(trk_ref_t *t, float p0_mm, bool at_rest)
{
    if (!(at_rest && p0_mm == t->entry_mm)) {
        return false;
    }
    t->on_path = true;
    t->path_ticks = 1;
    t->out_mm = t->entry_mm;
    return true;
}

float trk_ref_enter(trk_ref_t *t, move_profile_t *prof, const trk_path_t *path,
                    const move_profile_limits_t *lim, float p0_mm, float v0_mm_s)
{
    /* Where braking from v0 at a_max would stop: the S-curve's inner trapezoid leads the output
     * by v0 Ts (ma_len-1)/2, then needs v0 |v0| / (2 a_max). Enter at the extreme nearer to it. */
    float p_stop = p0_mm;
    if (lim->a_max_mm_s2 > 0.0f) {
        const int32_t m = (lim->ma_len < 1) ? 1
                        : ((lim->ma_len > MOVE_PROFILE_MA_MAX) ? MOVE_PROFILE_MA_MAX : lim->ma_len);
        p_stop += v0_mm_s * (lim->ts_s * 0.5f * (float)(m - 1) + fabsf(v0_mm_s) / (2.0f * lim->a_max_mm_s2));
    }
    trk_ref_setup(t, prof, path, p_stop);
    if (trk_ref_start_on_path(t, p0_mm, v0_mm_s == 0.0f)) {
        return t->out_mm;
    }
    /* The profile lands bit for bit on its target (move_profile.h), so once it is done its
     * output is the entry point itself. */
    t->on_path = false;
    t->out_mm = move_profile_start(prof, lim, p0_mm, v0_mm_s);
    move_profile_set_target(prof, t->entry_mm);
    return t->out_mm;
}

float trk_ref_enter_moving(trk_ref_t *t, move_profile_t *prof, const trk_path_t *path)
{
    const float p0 = prof->out_mm;
    trk_ref_setup(t, prof, path, move_profile_stop_point(prof));
    if (trk_ref_start_on_path(t, p0, move_profile_done(prof))) {
        return t->out_mm;
    }
    t->on_path = false;
    t->out_mm = p0;
    move_profile_set_target(prof, t->entry_mm);
    return t->out_mm;
}

/* TRK_REF_REACH_GRID points on [0, pi] (see trk_ref_stop_reach). */
#define TRK_REF_REACH_GRID 256

float trk_ref_stop_reach(const trk_path_t *path, float ts_s, float a_max_mm_s2, int32_t ma_len)
{
    if (path == NULL || !fmath_is_finite(path->amp_mm) || !(path->amp_mm >= 0.0f) || !fmath_is_finite(ts_s) ||
        !(ts_s > 0.0f) || !fmath_is_finite(a_max_mm_s2) || !(a_max_mm_s2 > 0.0f) || path->period_n < 2) {
        return -1.0f;
    }
    const int32_t m = (ma_len < 1) ? 1 : ((ma_len > MOVE_PROFILE_MA_MAX) ? MOVE_PROFILE_MA_MAX : ma_len);
    const float amp = path->amp_mm;
    const float n_f = (float)path->period_n + ((float)path->frac_q8 / (float)TRK_REF_SUB);
    const float half_phi = 0.5f / n_f; /* phi / 2 in turns */
    const float sh = fmath_sin_turns(half_phi);
    const float ch = fmath_sin_turns(0.25f - half_phi);
    const float v_peak = 2.0f * amp * sh / ts_s;
    const float alpha = amp * ch;
    const float beta = (amp * sh) + (v_peak * ts_s * 0.5f * (float)(m - 1));
    const float gamma = (v_peak * v_peak) / (2.0f * a_max_mm_s2);
    float g_max = alpha; /* psi = 0 */
    for (int32_t i = 1; i <= TRK_REF_REACH_GRID; ++i) {
        const float turns = 0.5f * (float)i / (float)TRK_REF_REACH_GRID; /* psi in [0, pi] */
        const float sp = fmath_sin_turns(turns);
        const float cp = fmath_sin_turns(0.25f - turns);
        const float g = (alpha * cp) + (beta * sp) + (gamma * sp * sp);
        g_max = (g > g_max) ? g : g_max;
    }
    /* Between grid points g lies below its chord plus |g''|max h^2 / 8, |g''| <= alpha + beta + 2 gamma. */
    const float h = 3.14159265f / (float)TRK_REF_REACH_GRID;
    const float interp = (alpha + beta + 2.0f * gamma) * h * h * 0.125f;
    const float reach = g_max + interp + 1.0e-5f * (amp + beta + gamma);
    return (reach > amp) ? reach : amp;
}

int32_t trk_ref_path_ticks(const trk_ref_t *t)
{
    return t->path_ticks; /* 0 during the approach */
}

int32_t trk_ref_phase(const trk_ref_t *t)
{
    /* quarter_pos = 4 j + q reduced into [0, 4 P), q in [0, 4 P) and j in [0, P): 4 j is the
     * difference reduced into [0, 4 P) (one wrap). */
    int32_t d = t->quarter_pos - t->quarter_q;
    if (d < 0) {
        d += t->quarter_len;
    }
    return d / 4;
}

float trk_ref_step(trk_ref_t *t)
{
    const int32_t ticks = t->path_ticks;
    if (ticks == 0) {
        /* The approach (path_ticks is 0 exactly while on_path is false). */
        if (!move_profile_done(t->approach)) {
            t->out_mm = move_profile_step(t->approach);
            return t->out_mm;
        }
        /* The profile's output rested on the entry point last tick: the path starts at j = 0. */
        t->on_path = true;
        t->quarter_pos = t->quarter_q;
        t->path_ticks = 1;
        t->out_mm = trk_ref_base(t, 0);
        return t->out_mm;
    }
    /* path_ticks + 1, saturating at INT32_MAX: ticks is in [1, INT32_MAX], so ticks + 1 as a
     * uint32_t has its top bit set only at 2^31, and subtracting that bit gives INT32_MAX back. */
    const uint32_t ticks_next = (uint32_t)ticks + 1u;
    const uint32_t ticks_sat = ticks_next - (ticks_next >> 31);
    t->path_ticks = (int32_t)ticks_sat;
    /* One tick on: the phase j advances by sub_step <= P units, so 4 j + q advances by
     * 4 sub_step <= 4 P and one wrap keeps it in [0, 4 P) (j itself: trk_ref_phase). Then
     * trk_ref_base(t, j) without its reduction: the turns qq / (4 P) are in [0, 1), where
     * fmath_sin_turns' reduction is t -> t - 1 above a half (fmath_sin_half_turn does the rest):
     * the same operations on the same floats, so the same bits. Its test turns > 0.5 is taken on
     * the integers, 2 qq > 4 P, the same answer: 2 qq - 4 P is even, so when positive the exact
     * quotient is at least 0.5 + 1/(4 P) >= 0.5 + 2^-24 (4 P <= 2^24), a float, and rounds to no
     * less; otherwise the quotient is at most 0.5, a float too, and rounds to no more. */
    const int32_t n4 = t->quarter_len;
    const int32_t next = t->quarter_pos + t->quarter_step;
    const int32_t qq = (next >= n4) ? (next - n4) : next;
    t->quarter_pos = qq;
    const float turns = (float)qq / t->turns_den;
    const float half_turn = ((2 * qq) > n4) ? (turns - 1.0f) : turns;
    t->out_mm = t->offset_mm + (t->amp_mm * fmath_sin_half_turn(half_turn));
    return t->out_mm;
}
