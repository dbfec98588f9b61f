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

/** cos(2 pi turns), same accuracy and determinism as fmath_sin_turns. Any context. */
float fmath_cos_turns(float turns);

#ifdef __cplusplus
}
#endif

#endif /* FMATH_H */
