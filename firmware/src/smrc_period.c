/* SPDX-License-Identifier: MIT */
#include "servo/smrc_period.h"

#include <stddef.h>

#include "servo/fmath.h"

static const char *const k_q_names[SMRC_Q_COUNT] = {"off", "fir3", "fir5", "fir9"};

int32_t smrc_q_half(int32_t q)
{
    int32_t m = -1;
    if (q == (int32_t)SMRC_Q_OFF) {
        m = 0;
    } else if (q == (int32_t)SMRC_Q_FIR3) {
        m = 1;
    } else if (q == (int32_t)SMRC_Q_FIR5) {
        m = 2;
    } else if (q == (int32_t)SMRC_Q_FIR9) {
        m = 4;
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

servo_err_t smrc_period_check(int32_t q, float frac, int32_t *min_n, int32_t *extra)
{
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
    const int32_t fb = (frac > 0.0f) ? 1 : 0;
    *min_n = (m == 0 && fb == 0) ? 1 : (m + 2);
    *extra = m + fb;
    return SERVO_OK;
}

servo_err_t smrc_period_make(int32_t q, float frac, smrc_period_t *out)
{
    if (out == NULL) {
        return SERVO_E_NULL;
    }
    int32_t min_n = 0;
    int32_t extra = 0;
    const servo_err_t err = smrc_period_check(q, frac, &min_n, &extra);
    if (err != SERVO_OK) {
        return err;
    }
    const int32_t m = smrc_q_half(q);
    /* Taps of each Q filter, -M..M (symmetric, sum 1 in float; fir3 and fir5 taps are k / 2^n). */
    static const float k_q_off[1] = {1.0f};
    static const float k_q_fir3[3] = {0.25f, 0.5f, 0.25f};
    static const float k_q_fir5[5] = {0.0625f, 0.25f, 0.375f, 0.25f, 0.0625f};
    /* fir9: h_k = sinc(2 fc k) w_k, fc = 0.22 cycles per sample, w the Hamming window over 9
     * taps, normalised to sum 1; the centre tap is 1 - 2 (sum of one side) in float (the float
     * sum is 1 - 2^-24). Why this one: the README's Q-filter benchmark against fir3 and fir5. */
    static const float k_q_fir9[9] = {-0.00437030103f, -0.0192913413f, 0.0317275524f,
                                      0.271311194f,    0.441245794f,   0.271311194f,
                                      0.0317275524f,   -0.0192913413f, -0.00437030103f};
    const float *qt = k_q_off;
    if (m == 1) {
        qt = k_q_fir3;
    } else if (m == 2) {
        qt = k_q_fir5;
    } else if (m == 4) {
        qt = k_q_fir9;
    } else {
        /* m == 0: off */
    }
    const int32_t nq = (2 * m) + 1;
    smrc_period_t *p = out;
    p->half = m;
    p->identity = (m == 0 && frac == 0.0f) ? 1 : 0;
    if (frac == 0.0f) {
        p->taps = nq;
        p->extra = m;
        for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX; ++j) {
            p->h[j] = (j < nq) ? qt[j] : 0.0f;
        }
    } else {
        /* h = q (*) [1 - f, f]: tap j weighs q_j (1 - f) + q_{j-1} f. */
        const float g = 1.0f - frac;
        p->taps = nq + 1;
        p->extra = m + 1;
        for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX; ++j) {
            const float here = (j < nq) ? qt[j] : 0.0f;
            const float prev = (j >= 1 && j <= nq) ? qt[j - 1] : 0.0f;
            p->h[j] = here * g + prev * frac;
        }
    }
    for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX + 4; ++j) {
        p->hz[j] = (j >= 2 && j < SMRC_PERIOD_TAPS_MAX + 2) ? p->h[j - 2] : 0.0f;
    }
    return SERVO_OK;
}

int32_t smrc_period_min_n(const smrc_period_t *p)
{
    return (p->identity != 0) ? 1 : (p->half + 2);
}
