/* SPDX-License-Identifier: MIT */
#include "servo/app/move_profile.h"

#include <math.h>

#include "servo/app/wire.h"
#include "servo/fmath.h"

/*
 * Fixed point of the window's sum: q(x) = x 2^30 truncated to an integer, clamped to +-2^50
 * (|x| <= 2^20 mm = 1048 m, a hundred times the soft-limit range +-1e4 mm, where |q| < 2^43.3).
 * The start ramp's values are ramp_p - ramp_v (m-1-j) with |ramp_p| <= 2^50 and
 * |ramp_v| <= 2^39 (512 mm per tick), so |ramp_v (m-1)| < 2^50 for m <= 2048 = 2^11: every value
 * in the window is below 2^51 in magnitude and the sum of at most 2^11 of them below 2^62 < 2^63.
 * The initial sum m ramp_p - ramp_v m(m-1)/2 is within 2^61 + 2^60. No overflow, by these bounds.
 * The window stores q() of each value (int64_t): the integer subtracted when a value leaves the
 * window is the one added when it entered, so the sum never drifts, and a moving tick converts
 * one float (the entering one) instead of two (issue 19: 8 to 9 instructions fewer a moving tick
 * on the M4F, measured, for 8 KiB more RAM than a window of floats).
 */
#define MP_Q_INV 1073741824.0f             /* 2^30 per mm */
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

/* fmath_clamp's result (NaN -> lo), inline: it is on every tick's path. */
static float mp_clamp(float x, float lo, float hi)
{
    if (!(x >= lo)) {
        return lo;
    }
    return (x > hi) ? hi : x;
}

/*
 * The integer conversions without the runtime library (issue 19): a Cortex-M4F converts float to
 * and from 32-bit integers in hardware but not 64-bit ones (libgcc's __aeabi_f2lz goes through
 * soft double, about 250-300 instructions), and has no 64-bit division (__aeabi_ldivmod). These
 * give exactly what the C conversions and the division give (the same bits on every target: the
 * host's traces stay those of the image), with 32-bit conversions and divisions, shifts,
 * additions and multiplications only.
 */
/* (int64_t)v for a finite v with |v| <= 2^50: truncation toward zero. From 2^31 up a float is a
 * whole number (its last mantissa bit weighs 2^8 or more); its magnitude splits exactly into
 * 2^32 H + L: H = trunc(|v| 2^-32) < 2^18 and |v| - 2^32 H, a multiple of |v|'s ulp below 2^32
 * (so at most 24 significant bits: exact), both converted by the hardware. */
static int64_t mp_f2i64(float v)
{
    if (fabsf(v) < 2147483648.0f) {
        return (int64_t)(int32_t)v; /* hardware conversion, truncation */
    }
    const float a = fabsf(v);
    const uint32_t h = (uint32_t)(a * 2.3283064365386962890625e-10f); /* 2^-32, exact */
    const uint32_t l = (uint32_t)(a - ((float)h * 4294967296.0f));
    const uint64_t mag_u = (((uint64_t)h) << 32) | (uint64_t)l;
    const int64_t mag = (int64_t)mag_u;
    return (v < 0.0f) ? -mag : mag;
}

/* Bit length of x (0 for 0). GCC and Clang with a 32-bit int (the host; the Cortex-M4F: one CLZ
 * instruction, issue 19) count the leading zeros of a nonzero x; others (C28x) halve the range. */
static uint32_t mp_bit_length(uint32_t x)
{
#if (defined(__GNUC__) || defined(__clang__)) && defined(__SIZEOF_INT__) && (__SIZEOF_INT__ == 4)
    return (x == 0u) ? 0u : (32u - (uint32_t)__builtin_clz((unsigned int)x));
#else
    uint32_t n = 0u;
    uint32_t y = x;
    if (y >= 0x10000u) {
        n += 16u;
        y >>= 16;
    }
    if (y >= 0x100u) {
        n += 8u;
        y >>= 8;
    }
    if (y >= 0x10u) {
        n += 4u;
        y >>= 4;
    }
    if (y >= 0x4u) {
        n += 2u;
        y >>= 2;
    }
    if (y >= 0x2u) {
        n += 1u;
        y >>= 1;
    }
    return n + y;
#endif
}

/* The float nearest to a (ties to even), as (float)a, for a < 2^63, times 2^-30 (exact: a power
 * of two, no underflow). From 2^32 up a is shifted right by s, the bit length of its upper word
 * (1..31), with the bits shifted out ORed into bit 0 (sticky): 32 significant bits, so that the
 * hardware's rounding of that 32-bit value to 24 bits is the rounding of the whole; times 2^s and
 * 2^-30, both exact. */
static float mp_u64_to_mm(uint64_t a)
{
    const uint32_t hi = (uint32_t)(a >> 32);
    const uint32_t lo = (uint32_t)a;
    float f;
    if (hi == 0u) {
        f = (float)lo * MOVE_PROFILE_Q_MM;
    } else {
        const uint32_t s = mp_bit_length(hi);
        const uint32_t sticky = ((lo << (32u - s)) != 0u) ? 1u : 0u;
        const uint32_t y = (hi << (32u - s)) | (lo >> s) | sticky;
        const uint32_t scale = 1u << s;
        f = ((float)y * (float)scale) * MOVE_PROFILE_Q_MM;
    }
    return f;
}

/* a / d truncated (the C division), for 1 <= d <= 65535: schoolbook long division, 32 then 16
 * then 16 bits, each step a 32-bit division (the remainder < d < 2^16 and the next 16 bits fit in
 * 32). */
static uint64_t mp_div_trunc(uint64_t a, uint32_t d)
{
    const uint32_t hi = (uint32_t)(a >> 32);
    const uint32_t lo = (uint32_t)a;
    const uint32_t q1 = hi / d;
    uint32_t r = hi - (q1 * d);
    uint32_t x = (r << 16) | (lo >> 16);
    const uint32_t q2 = x / d;
    r = x - (q2 * d);
    x = (r << 16) | (lo & 0xFFFFu);
    const uint32_t q3 = x / d;
    return (((uint64_t)q1) << 32) | (((uint64_t)q2) << 16) | (uint64_t)q3;
}

/* The window's mean as a float: (float)(sum_q / d) * MOVE_PROFILE_Q_MM, the quotient truncated
 * toward zero (the C division), for 1 <= d <= 65535 and |sum_q| < 2^63, with the sign taken off
 * once: that quotient is |sum_q| / d truncated, with the sign of sum_q, and the rounding to
 * nearest of a negative value is the negated rounding of its magnitude. The sign goes back on as
 * 0.0f - f, which is -f for f != 0 and +0 for f = +0: a zero quotient gives +0, as (float)0 does,
 * where -f would give -0. */
static float mp_mean_mm(int64_t sum_q, uint32_t d)
{
    const bool neg = sum_q < 0;
    const uint64_t a = neg ? (0u - (uint64_t)sum_q) : (uint64_t)sum_q;
    const float f = mp_u64_to_mm(mp_div_trunc(a, d));
    return neg ? (0.0f - f) : f;
}

/*
 * q(x) = (int64_t) clamp(x 2^30, -2^50, 2^50) (NaN -> -2^50) from the float's fields: x 2^30 is
 * exact (a power of two; an overflow to Inf clamps as the product would), so the truncation of
 * mant 2^(e - 150 + 30) is the mantissa shifted by e - 120 (right: truncation toward zero of the
 * magnitude; left: at most 26 places from |x| < 2^20, a multiplication by 2^(e - 120)). From |x| >= 2^20 (biased exponent 147 up)
 * the clamp gives +-2^50 (exactly 2^20 is 2^50 anyway). The same integer as
 * mp_f2i64(mp_clamp(x_mm * 2^30, -2^50, 2^50)) for every float, with 32-bit shifts
 * and a 32 x 32 -> 64-bit multiplication only (two of them per moving tick: issue 19).
 */
static inline int64_t mp_q(float x_mm)
{
    const uint32_t u = wire_f32_bits(x_mm); /* the one reinterpretation of bits (wire.c) */
    const uint32_t e = (u >> 23) & 0xFFu;
    const bool neg = (u & 0x80000000u) != 0u;
    /* e - 120 wraps below 120: one comparison selects 120 <= e < 147, the moving tick's case. */
    const uint32_t sh = e - 120u;
    uint64_t mag;
    if (sh < 27u) {
        /* 0..26: mant 2^sh < 2^50, one 32 x 32 -> 64 multiply */
        const uint32_t mant = (u & 0x7FFFFFu) | 0x800000u;
        const uint32_t one = 1u;
        const uint32_t scale = one << sh;
        mag = (uint64_t)mant * (uint64_t)scale;
    } else if (e == 0u) {
        return 0; /* zero or subnormal: |x| 2^30 < 1 */
    } else if (e >= 147u) {
        if (e == 255u && (u & 0x7FFFFFu) != 0u) {
            return -(int64_t)1125899906842624; /* NaN: the clamp's lower bound, -2^50 */
        }
        mag = (uint64_t)1125899906842624u; /* 2^50 */
    } else {
        const uint32_t mant = (u & 0x7FFFFFu) | 0x800000u;
        const uint32_t rsh = 120u - e; /* 1..119 */
        const uint32_t part = (rsh >= 24u) ? 0u : (mant >> rsh);
        mag = (uint64_t)part;
    }
    return neg ? -(int64_t)mag : (int64_t)mag;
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

void move_profile_prepare(move_profile_prep_t *out, const move_profile_limits_t *lim)
{
    out->lim.v_max_mm_s = mp_clamp(lim->v_max_mm_s, MP_V_MIN, MP_V_MAX);
    out->lim.a_max_mm_s2 = mp_clamp(lim->a_max_mm_s2, MP_A_MIN, MP_A_MAX);
    out->lim.ts_s = mp_clamp(lim->ts_s, MP_TS_MIN, MP_TS_MAX);
    out->lim.ma_len = (lim->ma_len < 1) ? 1 : ((lim->ma_len > MOVE_PROFILE_MA_MAX) ? MOVE_PROFILE_MA_MAX : lim->ma_len);
    const int32_t m = out->lim.ma_len;
    const float ts = out->lim.ts_s;
    out->dstep_mm = out->lim.a_max_mm_s2 * ts * ts;
    out->step_max_mm = out->lim.v_max_mm_s * ts;
    /* The landing bound, once per configuration instead of on every moving tick: the products
     * the tick computed, of the same floats, so the same bits. */
    out->land_max_mm =
        (out->dstep_mm < out->step_max_mm) ? (out->dstep_mm * MP_DV_TOL) : (out->step_max_mm * MP_V_TOL);
    /* m (m-1) / 2 < 2^21: in 32 bits, exactly (no 64-bit division). */
    out->ramp_steps = (m * (m - 1)) / 2;
}

float move_profile_start(move_profile_t *mp, const move_profile_limits_t *lim, float p0_mm,
                         float v0_mm_s)
{
    move_profile_prep_t prep;
    move_profile_prepare(&prep, lim);
    return move_profile_start_prepared(mp, &prep, p0_mm, v0_mm_s);
}

float move_profile_start_prepared(move_profile_t *mp, const move_profile_prep_t *prep, float p0_mm,
                                  float v0_mm_s)
{
    mp->lim = prep->lim;
    const int32_t m = mp->lim.ma_len;
    const float ts = mp->lim.ts_s;
    /* fmath_is_finite(v0), one comparison (NaN fails) */
    const float v0 = (fabsf(v0_mm_s) <= FMATH_FLT_MAX) ? v0_mm_s : 0.0f;
    /* The mean of a ramp ending at p_raw lags it by v0 Ts (m-1)/2: lead by that much. */
    mp->dstep_mm = prep->dstep_mm;
    mp->step_max_mm = prep->step_max_mm;
    mp->land_max_mm = prep->land_max_mm;
    mp->step_mm = v0 * ts;
    mp->step_lo_mm = 0.0f;
    mp->v_raw_mm_s = v0;
    mp_two_sum(p0_mm, mp->step_mm * 0.5f * (float)(m - 1), &mp->p_raw_mm, &mp->p_lo_mm);
    /* The window holds the ramp p_raw - v0 Ts (m-1-j), j = 0..m-1, implicitly: a slot not yet
     * written since the start holds ramp_p - ramp_v (m-1-j) (integers, so its exit from the sum
     * is exact), and their sum has a closed form. O(1) whatever m. */
    mp->ramp_p_q = mp_q(mp->p_raw_mm);
    /* At rest (step +-0) the clamp and the conversion give 0. */
    mp->ramp_v_q = (mp->step_mm == 0.0f) ? 0 : mp_f2i64(mp_clamp(mp->step_mm * MP_Q_INV, -MP_RAMP_V_LIM, MP_RAMP_V_LIM));
    mp->sum_q = (int64_t)m * mp->ramp_p_q - mp->ramp_v_q * (int64_t)prep->ramp_steps;
    mp->written = 0;
    mp->head = 0;
    /* At rest every entry equals p_raw; moving, only the newest does. */
    mp->run_len = (v0 == 0.0f) ? m : 1;
    mp->target_mm = p0_mm;
    mp->stopping = true;
    mp->out_mm = p0_mm;
    mp->rest = false;
    return p0_mm;
}

void move_profile_set_target(move_profile_t *mp, float target_mm)
{
    mp->rest = false;
    if (!(fabsf(target_mm) <= FMATH_FLT_MAX)) { /* fmath_is_finite, one comparison (NaN fails) */
        mp->stopping = true;
        return;
    }
    mp->target_mm = target_mm;
    mp->stopping = false;
}

void move_profile_stop(move_profile_t *mp)
{
    mp->stopping = true;
    mp->rest = false;
}

/*
 * Longest step (mm per tick) from which the discrete trapezoid, its step shrinking by du per tick,
 * stops within dist. From a step u in [n du, (n+1) du] it covers (n+1) u - du n (n+1)/2 before rest:
 * linear in u, equal to du n(n+1)/2 at u = n du. n is the whole part of the smooth curve's step
 * -h + sqrt(h^2 + 2 du dist), h = du/2, which passes through those points (computed without
 * cancellation); between them the exact curve is the chord, so that from a step on it the next is
 * exactly du shorter and the last one, at most du, lands on the target.
 */
static float mp_brake_step(float dist, float du)
{
    const float h = 0.5f * du;
    const float two_ud = 2.0f * du * dist;
    /* h^2 + 2 du dist has its sign bit clear (du > 0; dist = |d|: +0 up, +Inf, or a NaN with a
     * clear sign bit), so fabsf returns its bits unchanged; it shows the compiler that sqrtf has
     * no domain error to report: one VSQRT, without the errno test and library call. */
    float ub = two_ud / (h + sqrtf(fabsf(h * h + two_ud)));
    const float r = ub / du;
    if (r < MP_EXACT_LEVELS) {
        const float n = (float)(int32_t)r;
        ub = dist / (n + 1.0f) + h * n;
    }
    return ub;
}

/* One tick of the inner trapezoid, in mm per tick (no product with Ts to round). */
static void move_profile_inner(move_profile_t *mp)
{
    const float du = mp->dstep_mm;
    const float u_max = mp->step_max_mm;
    const float u = mp->step_mm;
    float u_goal = 0.0f;
    if (!mp->stopping) {
        /* Remaining distance: target - p_raw is exact near the target (Sterbenz), and so d
         * keeps its relative precision down to 0. */
        const float d = (mp->target_mm - mp->p_raw_mm) - mp->p_lo_mm;
        /* Land when one step within the limits covers d: at most u_max, a change of at most du
         * from the present step, and at most du from the rest that follows (land_max_mm: the
         * smaller of the first and the last, with their tolerances, prepared). */
        if (fabsf(d) <= mp->land_max_mm && fabsf(d - u) <= du * MP_DV_TOL) {
            mp->p_raw_mm = mp->target_mm; /* the last step lands exactly */
            mp->p_lo_mm = 0.0f;
            /* At rest (v_raw 0) from now on; the step taken is kept so that a new target at
             * once still changes the step by at most du from it. The tick after, d = 0 lands
             * again, with a step of 0. */
            mp->step_mm = d;
            mp->step_lo_mm = 0.0f;
            mp->v_raw_mm_s = 0.0f;
            return;
        }
        const float ub = mp_brake_step(fabsf(d), du);
        const float um = (ub < u_max) ? ub : u_max;
        u_goal = (d >= 0.0f) ? um : -um;
    }
    const float dstep = (u_goal - mp->step_mm) - mp->step_lo_mm;
    if (fabsf(dstep) <= du * MP_DV_TOL) {
        mp->step_mm = u_goal; /* on the goal (the braking curve, v_max, or rest) exactly */
        mp->step_lo_mm = 0.0f;
    } else {
        /* Braking towards the target above the braking curve: at du (1 + 0.1 %), so that float
         * rounding of the curve (relative 2^-24 of the step) is absorbed instead of growing. */
        const bool braking = !mp->stopping && (dstep * u < 0.0f) && (u_goal * u > 0.0f);
        const float change = braking ? (du * MP_DV_TOL) : du;
        mp_two_sum(mp->step_mm, mp->step_lo_mm + ((dstep > 0.0f) ? change : -change), &mp->step_mm,
                   &mp->step_lo_mm);
    }
    if (mp->step_mm != 0.0f || mp->step_lo_mm != 0.0f) {
        float e;
        mp_two_sum(mp->p_raw_mm, mp->step_mm, &mp->p_raw_mm, &e);
        mp_two_sum(mp->p_raw_mm, mp->p_lo_mm + (e + mp->step_lo_mm), &mp->p_raw_mm, &mp->p_lo_mm);
    }
    mp->v_raw_mm_s = mp->step_mm / mp->lim.ts_s;
}

/*
 * At rest (the window full of p_raw, no step, landed or stopping): what the full step below does
 * then, without its arithmetic. The inner trapezoid lands again on d = +-0 (not stopping: p_raw =
 * target, p_lo = +0, step = d) or keeps its zero step (stopping: step and step_lo +0, p_lo as it
 * was), v_raw = +0; the slot leaving holds a float equal to p (the last ma_len entries all compared
 * equal to it), so the sum does not change; run_len stays ma_len; the output is p. Bit for bit the
 * state the full step leaves. Also while the window is not yet all written since a start at rest
 * (ramp_v_q 0; run_len >= ma_len then means p_raw has not moved since that start, so every slot
 * not yet written holds ramp_p_q = q(p_raw)): the slot leaving is the ramp's ramp_p_q, the one
 * entering q(p_raw), the same integer; written counts the slot as the full step does. Returns
 * false when not at rest. On true the state is the canonical rest (p_lo, step, step_lo, v_raw +0;
 * p_raw = target unless stopping), and the window full: so until the profile is changed (start,
 * set_target, stop) the next ticks change nothing but what this path's ring write would rotate (the
 * head; every slot holds p_raw): rest says so, and move_profile_step returns the output alone.
 */
static bool mp_step_at_rest(move_profile_t *mp)
{
    const int32_t m = mp->lim.ma_len;
    /* Cheapest refusals first: moving (run_len), a new target (the first tick of a move). */
    if (mp->run_len < m || (!mp->stopping && mp->p_raw_mm != mp->target_mm) || (mp->written < m && mp->ramp_v_q != 0) ||
        mp->v_raw_mm_s != 0.0f || mp->step_mm != 0.0f || mp->step_lo_mm != 0.0f || mp->p_lo_mm != 0.0f) {
        return false;
    }
    if (!mp->stopping) {
        const float d = (mp->target_mm - mp->p_raw_mm) - mp->p_lo_mm;
        mp->p_raw_mm = mp->target_mm;
        mp->p_lo_mm = 0.0f;
        mp->step_mm = d;
    } else {
        mp->step_mm = 0.0f;
    }
    mp->step_lo_mm = 0.0f;
    mp->v_raw_mm_s = 0.0f;
    const float p = mp->p_raw_mm;
    /* The full step would store q(p) where the same integer leaves: written, the slot holds q()
     * of a float equal to p already; not yet written, the ramp's value ramp_p_q = q(p_raw) stands
     * for it, and the slot takes it. */
    if (mp->written < m) {
        mp->ring_q[mp->head] = mp->ramp_p_q;
    }
    mp->head = (mp->head + 1 >= m) ? 0 : mp->head + 1;
    mp->written = (mp->written < m) ? (mp->written + 1) : m;
    mp->run_len = m;
    mp->out_mm = p;
    mp->rest = mp->written >= m; /* from now on the output alone (while written < m: this path) */
    return true;
}

float move_profile_step_full(move_profile_t *mp)
{
    if (mp_step_at_rest(mp)) {
        return mp->out_mm;
    }
    const float p_before = mp->p_raw_mm;
    move_profile_inner(mp);
    const int32_t m = mp->lim.ma_len;
    const float p = mp->p_raw_mm;
    int64_t leaving;
    if (mp->written >= m) {
        leaving = mp->ring_q[mp->head]; /* the integer added when it entered */
    } else {
        /* Not written since the start (then head == written): the implicit ramp's value. */
        leaving = mp->ramp_p_q - mp->ramp_v_q * (int64_t)(m - 1 - mp->head);
        mp->written += 1;
    }
    const int64_t entering = mp_q(p);
    mp->sum_q += entering - leaving;
    mp->ring_q[mp->head] = entering;
    mp->head = (mp->head + 1 >= m) ? 0 : mp->head + 1;
    if (p == p_before) {
        mp->run_len = (mp->run_len < m) ? (mp->run_len + 1) : m;
    } else {
        mp->run_len = 1;
    }
    /* The mean truncated to the fixed point, then one rounding to float (times 2^-30, exact):
     * monotonic, so the output never leaves the range of the window's values (a float x with
     * |x| >= 2^-7 mm is a whole number of 2^-30 mm, and so q(x) = x 2^30 exactly): no overshoot
     * of the target or of a soft limit by rounding. */
    mp->out_mm = mp_mean_mm(mp->sum_q, (uint32_t)m); /* (float)(sum_q / m) * MOVE_PROFILE_Q_MM */
    if (mp->run_len >= m && mp->v_raw_mm_s == 0.0f) {
        mp->out_mm = p; /* exact rest: the fixed-point mean of equal floats can round */
    }
    return mp->out_mm;
}

float move_profile_stop_point(const move_profile_t *mp)
{
    if (move_profile_done(mp)) {
        return mp->out_mm;
    }
    const float u = mp->step_mm + mp->step_lo_mm;
    const float brake = (u * u) / (2.0f * mp->dstep_mm);
    const float p = mp->p_raw_mm + mp->p_lo_mm;
    return (u >= 0.0f) ? (p + brake) : (p - brake);
}
