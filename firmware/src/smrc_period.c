/* SPDX-License-Identifier: MIT */
#include "servo/smrc_period.h"

#include <stddef.h>

#include "servo/fmath.h"

/* Taps of each Q filter, -M..M (symmetric, sum exactly 1 in float: every tap is k / 2^n). */
static const float k_q_off[1] = {1.0f};
static const float k_q_fir3[3] = {0.25f, 0.5f, 0.25f};
static const float k_q_fir5[5] = {0.0625f, 0.25f, 0.375f, 0.25f, 0.0625f};

static const char *const k_q_names[SMRC_Q_COUNT] = {"off", "fir3", "fir5"};

int32_t smrc_q_half(int32_t q)
{
    int32_t m = -1;
    if (q == (int32_t)SMRC_Q_OFF) {
        m = 0;
    } else if (q == (int32_t)SMRC_Q_FIR3) {
        m = 1;
    } else if (q == (int32_t)SMRC_Q_FIR5) {
        m = 2;
    } else {
        /* unknown: -1 */
    }
    return m;
}

const char *smrc_q_name(int32_t q)
{
    return (q >= 0 && q < (int32_t)SMRC_Q_COUNT) ? k_q_names[q] : NULL;
}

/* Byte-wise equality of two NUL-terminated strings (no <string.h> in the core). */
static int32_t smrc_q_same(const char *a, const char *b)
{
    size_t i = 0u;
    while (a[i] != '\0' && a[i] == b[i]) {
        i++;
    }
    return (a[i] == b[i]) ? 1 : 0;
}

servo_err_t smrc_q_parse(const char *name, int32_t *q)
{
    if (name == NULL || q == NULL) {
        return SERVO_E_NULL;
    }
    for (int32_t i = 0; i < (int32_t)SMRC_Q_COUNT; ++i) {
        if (smrc_q_same(name, k_q_names[i]) != 0) {
            *q = i;
            return SERVO_OK;
        }
    }
    return SERVO_E_UNKNOWN;
}

servo_err_t smrc_period_make(int32_t q, float frac, smrc_period_t *out)
{
    if (out == NULL) {
        return SERVO_E_NULL;
    }
    const int32_t m = smrc_q_half(q);
    if (m < 0) {
        return SERVO_E_RANGE;
    }
    if (!fmath_is_finite(frac)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(frac >= 0.0f) || !(frac < 1.0f)) {
        return SERVO_E_RANGE;
    }
    const float *qt = (m == 0) ? k_q_off : ((m == 1) ? k_q_fir3 : k_q_fir5);
    const int32_t nq = 2 * m + 1;
    smrc_period_t p;
    p.half = m;
    p.identity = (m == 0 && frac == 0.0f) ? 1 : 0;
    if (frac == 0.0f) {
        p.taps = nq;
        p.extra = m;
        for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX; ++j) {
            p.h[j] = (j < nq) ? qt[j] : 0.0f;
        }
    } else {
        /* h = q (*) [1 - f, f]: tap j weighs q_j (1 - f) + q_{j-1} f. */
        const float g = 1.0f - frac;
        p.taps = nq + 1;
        p.extra = m + 1;
        for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX; ++j) {
            const float here = (j < nq) ? qt[j] : 0.0f;
            const float prev = (j >= 1 && j <= nq) ? qt[j - 1] : 0.0f;
            p.h[j] = here * g + prev * frac;
        }
    }
    for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX + 4; ++j) {
        p.hz[j] = (j >= 2 && j < SMRC_PERIOD_TAPS_MAX + 2) ? p.h[j - 2] : 0.0f;
    }
    *out = p;
    return SERVO_OK;
}

int32_t smrc_period_min_n(const smrc_period_t *p)
{
    return (p->identity != 0) ? 1 : (p->half + 2);
}
