/* SPDX-License-Identifier: MIT */
#include "servo/smrc_period.h"

#include <stdbool.h>
#include <stddef.h>

#include "servo/fmath.h"

static const char *const k_q_names[SMRC_Q_COUNT] = {"off", "fir3", "fir5", "fir9", "fir13"};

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
    } else if (q == (int32_t)SMRC_Q_FIR13) {
        m = 6;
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

servo_err_t smrc_period_check(int32_t q, float frac, int32_t interp, int32_t *min_n,
                              int32_t *extra)
{
    const int32_t m = smrc_q_half(q);
    if (m < 0 || interp < 0 || interp >= (int32_t)SMRC_INTERP_COUNT) {
        return SERVO_E_RANGE;
    }
    if (!fmath_is_finite(frac)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(frac >= 0.0f) || !(frac < 1.0f)) {
        return SERVO_E_RANGE;
    }
    const bool cubic = (frac > 0.0f) && (interp == (int32_t)SMRC_INTERP_CUBIC);
    const int32_t lead = cubic ? (m + 1) : m;
    int32_t far = m;
    if (frac > 0.0f) {
        far = cubic ? (m + 2) : (m + 1);
    }
    *min_n = (m == 0 && !(frac > 0.0f)) ? 1 : (lead + 2);
    *extra = far;
    return SERVO_OK;
}

/* The taps -M..M of the Q filter with half-width m (0, 1, 2, 4 or 6; smrc_q_half made it). */
static const float *smrc_period_q_taps(int32_t m)
{
    /* Symmetric, sum 1 in float; fir3 and fir5 taps are k / 2^n. */
    static const float k_q_off[1] = {1.0f};
    static const float k_q_fir3[3] = {0.25f, 0.5f, 0.25f};
    static const float k_q_fir5[5] = {0.0625f, 0.25f, 0.375f, 0.25f, 0.0625f};
    /* fir9: h_k = sinc(2 fc k) w_k, fc = 0.22 cycles per sample, w the Hamming window over 9
     * taps, normalised to sum 1; the centre tap is 1 - 2 (sum of one side) in float (the float
     * sum is 1 - 2^-24). Why this one: the README's Q-filter benchmark against fir3 and fir5. */
    static const float k_q_fir9[9] = {-0.00437030103f, -0.0192913413f, 0.0317275524f,
                                      0.271311194f,    0.441245794f,   0.271311194f,
                                      0.0317275524f,   -0.0192913413f, -0.00437030103f};
    /* fir13: the same design with fc = 0.2 over 13 taps (the taps at +-5 are sinc's zeros). */
    static const float k_q_fir13[13] = {0.00401230529f, 0.0f,           -0.0233215243f, -0.0334765054f,
                                        0.0716025233f,  0.282377511f,   0.39761138f,    0.282377511f,
                                        0.0716025233f,  -0.0334765054f, -0.0233215243f, 0.0f,
                                        0.00401230529f};
    const float *qt = k_q_off;
    if (m == 1) {
        qt = k_q_fir3;
    } else if (m == 2) {
        qt = k_q_fir5;
    } else if (m == 4) {
        qt = k_q_fir9;
    } else if (m == 6) {
        qt = k_q_fir13;
    } else {
        /* m == 0: off */
    }
    return qt;
}

/* The interpolation kernel l (4 floats) for fraction frac: [1] for a whole period, [1 - f, f] at
 * delays N, N + 1 (linear), or the cubic Lagrange weights of the points N - 1 .. N + 2 at f.
 * Returns its length; *lead is 1 when it starts one tick before N. */
static int32_t smrc_period_interp(float frac, int32_t interp, float *l, int32_t *lead)
{
    int32_t nl = 1;
    l[0] = 1.0f;
    l[1] = 0.0f;
    l[2] = 0.0f;
    l[3] = 0.0f;
    *lead = 0;
    if (frac > 0.0f && interp == (int32_t)SMRC_INTERP_CUBIC) {
        const float fp1 = frac + 1.0f;
        const float fm1 = frac - 1.0f;
        const float fm2 = frac - 2.0f;
        l[0] = -(frac * fm1 * fm2) / 6.0f;
        l[1] = (fp1 * fm1 * fm2) / 2.0f;
        l[2] = -(fp1 * frac * fm2) / 2.0f;
        l[3] = (fp1 * frac * fm1) / 6.0f;
        nl = 4;
        *lead = 1;
    } else if (frac > 0.0f) {
        l[0] = 1.0f - frac;
        l[1] = frac;
        nl = 2;
    } else {
        /* whole period: l = [1] */
    }
    return nl;
}

servo_err_t smrc_period_make(int32_t q, float frac, int32_t interp, smrc_period_t *out)
{
    if (out == NULL) {
        return SERVO_E_NULL;
    }
    int32_t min_n = 0;
    int32_t extra = 0;
    const servo_err_t err = smrc_period_check(q, frac, interp, &min_n, &extra);
    if (err != SERVO_OK) {
        return err;
    }
    const int32_t m = smrc_q_half(q);
    const float *qt = smrc_period_q_taps(m);
    const int32_t nq = (2 * m) + 1;
    float l[4];
    int32_t l_lead = 0;
    const int32_t nl = smrc_period_interp(frac, interp, l, &l_lead);
    smrc_period_t *p = out;
    p->lead = m + l_lead;
    p->identity = (m == 0 && nl == 1) ? 1 : 0;
    p->taps = nq + nl - 1;
    p->extra = extra;
    /* h = q (*) l: tap j weighs sum over i of q_i l_{j-i}. */
    for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX; ++j) {
        float acc = 0.0f;
        for (int32_t i = 0; i < nq; ++i) {
            const int32_t li = j - i;
            if (li >= 0 && li < nl) {
                acc += qt[i] * l[li];
            }
        }
        p->h[j] = acc;
    }
    for (int32_t j = 0; j < SMRC_PERIOD_TAPS_MAX + 4; ++j) {
        p->hz[j] = (j >= 2 && j < SMRC_PERIOD_TAPS_MAX + 2) ? p->h[j - 2] : 0.0f;
    }
    return SERVO_OK;
}

int32_t smrc_period_min_n(const smrc_period_t *p)
{
    return (p->identity != 0) ? 1 : (p->lead + 2);
}
