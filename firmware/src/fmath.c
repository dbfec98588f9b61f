/* SPDX-License-Identifier: MIT */
#include "servo/fmath.h"

#include <stdint.h>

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
    return fmath_sin_half_turn(fmath_wrap_half(turns));
}

float fmath_cos_turns(float turns)
{
    if (!fmath_is_finite(turns)) {
        return 0.0f;
    }
    return fmath_sin_turns(fmath_wrap_half(turns) + 0.25f);
}
