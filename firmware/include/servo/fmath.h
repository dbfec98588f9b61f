/* SPDX-License-Identifier: MIT */
/**
 * @file fmath.h
 * @brief The project's own float helpers: finite checks, clamp, and a sine that gives the same
 *        bits on every IEEE-754 target (libm's sinf differs between newlib, glibc and TI's RTS).
 */
#ifndef FMATH_H
#define FMATH_H

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Largest finite float (FLT_MAX without <float.h>, which the core may not include). */
#define FMATH_FLT_MAX 3.40282347e+38f

/** True when x is neither NaN nor +-Inf. Any context; inline: every input passes it. */
static inline bool fmath_is_finite(float x)
{
    /* NaN fails the first comparison, +-Inf the second; no libm, no type punning. */
    return (x == x) && (x <= FMATH_FLT_MAX) && (x >= -FMATH_FLT_MAX);
}

/** x limited to [lo, hi]; NaN maps to lo so that NaN never passes a clamp. Any context. */
float fmath_clamp(float x, float lo, float hi);

/**
 * sin(2 pi turns) for any finite turns, max error about 2e-7 over [-1, 1] turns.
 * Range reduction is exact for |turns| < 2^23; a non-finite argument returns 0. Any context.
 */
float fmath_sin_turns(float turns);

/** 2 pi as a float (fmath_sin_half_turn's scale). */
#define FMATH_TWO_PI 6.28318530717958647692f

/**
 * sin(2 pi t) for t in [-1/2, 1/2]: fmath_sin_turns after its range reduction (which calls it),
 * so for such t both give the same bits. Inline for a caller that knows its argument is in range
 * (the tracking reference, every tick). Any context.
 */
static inline float fmath_sin_half_turn(float t_half)
{
    float t = t_half;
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

/** cos(2 pi turns), same accuracy and determinism as fmath_sin_turns. Any context. */
float fmath_cos_turns(float turns);

#ifdef __cplusplus
}
#endif

#endif /* FMATH_H */
