/* SPDX-License-Identifier: MIT */
#include "servo/fmath.h"

#include <stdint.h>

#define FMATH_TWO_PI 6.28318530717958647692f
/* Above 2^23 a float has no fractional part: the angle is a whole number of turns. */
#define FMATH_NO_FRACTION 8388608.0f

float fmath_clamp(float x, float lo, float hi)
{
    if (!(x >= lo)) {
        return lo; /* also catches NaN */
    }
    if (x > hi) {
        return hi;
    }
    return x;
}

/* Fractional part of turns folded into [-0.5, 0.5]. */
static float fmath_wrap_half(float turns)
{
    if (!(turns < FMATH_NO_FRACTION && turns > -FMATH_NO_FRACTION)) {
        return 0.0f;
    }
    float frac = turns - (float)(int32_t)turns; /* truncation: exact, frac in (-1, 1) */
    if (frac > 0.5f) {
        frac -= 1.0f;
    } else if (frac < -0.5f) {
        frac += 1.0f;
    } else {
        /* already in [-1/2, 1/2] */
    }
    return frac;
}

float fmath_sin_turns(float turns)
{
    if (!fmath_is_finite(turns)) {
        return 0.0f;
    }
    float t = fmath_wrap_half(turns);
    /* sin(pi - x) = sin(x): fold into [-1/4, 1/4] turn, where the series converges fast. */
    if (t > 0.25f) {
        t = 0.5f - t;
    } else if (t < -0.25f) {
        t = -0.5f - t;
    } else {
        /* already in [-1/4, 1/4] */
    }
    const float x = FMATH_TWO_PI * t;
    const float x2 = x * x;
    /* Taylor series to x^13 in Horner form; truncation error below 1e-9 on |x| <= pi/2,
     * so float rounding (about 6e-8) dominates. */
    float q = 1.0f / 6227020800.0f;
    q = q * x2 - 1.0f / 39916800.0f;
    q = q * x2 + 1.0f / 362880.0f;
    q = q * x2 - 1.0f / 5040.0f;
    q = q * x2 + 1.0f / 120.0f;
    q = q * x2 - 1.0f / 6.0f;
    return x + x * x2 * q;
}

float fmath_cos_turns(float turns)
{
    if (!fmath_is_finite(turns)) {
        return 0.0f;
    }
    return fmath_sin_turns(fmath_wrap_half(turns) + 0.25f);
}
