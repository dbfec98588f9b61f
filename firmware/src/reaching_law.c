/* SPDX-License-Identifier: MIT */
#include "servo/reaching_law.h"

#include <math.h>
#include <stddef.h>

#include "servo/fmath.h"

servo_err_t reaching_law_validate(const reaching_law_t *law)
{
    if (law == NULL) {
        return SERVO_E_NULL;
    }
    if (!fmath_is_finite(law->rho) || !fmath_is_finite(law->eps) ||
        !fmath_is_finite(law->delta)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(law->rho > 0.0f && law->rho < 1.0f)) {
        return SERVO_E_RHO_RANGE;
    }
    if (!(law->eps >= 0.0f)) {
        return SERVO_E_EPS_RANGE;
    }
    if (!(law->delta >= 0.0f)) {
        return SERVO_E_DELTA_RANGE;
    }
    return SERVO_OK;
}

float reaching_law_next(const reaching_law_t *law, float s)
{
    const float den = fabsf(s) + law->delta;
    /* den == 0 only for s == 0 with delta == 0, where sgn(0) = 0. s / den first: it lies in
     * [-1, 1] (exactly +-1 for delta = 0), so eps * s can neither underflow for tiny s nor
     * overflow for huge s. */
    const float sw = (den > 0.0f) ? (law->eps * (s / den)) : 0.0f;
    return (1.0f - law->rho) * s - sw;
}
