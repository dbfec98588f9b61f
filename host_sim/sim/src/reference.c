/* SPDX-License-Identifier: MIT */
#include "sim/reference.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"

/* Strict number parse: the whole field must be a finite number. */
static int ref_num(const char *s, const char **end_out, double *v)
{
    char *end = NULL;
    const double x = strtod(s, &end);
    if (end == s || !isfinite(x)) {
        return -1;
    }
    *v = x;
    *end_out = end;
    return 0;
}

int ref_parse(const char *text, ref_spec_t *spec, char *err, size_t err_len)
{
    ref_spec_t r;
    memset(&r, 0, sizeof r);
    const char *p = NULL;
    double v[3] = {0.0, 0.0, 0.0};
    int want = 0;
    if (strncmp(text, "sine:", 5) == 0) {
        r.kind = REF_SINE;
        p = text + 5;
        want = 2;
    } else if (strncmp(text, "scurve:", 7) == 0) {
        r.kind = REF_SCURVE;
        p = text + 7;
        want = 3;
    } else if (strncmp(text, "const:", 6) == 0) {
        r.kind = REF_CONST;
        p = text + 6;
        want = 1;
    } else {
        snprintf(err, err_len, "--reference: '%s' is not sine:AMP_MM:FREQ_HZ, "
                 "scurve:DIST_MM:T0_S:TMOVE_S or const:POS_MM", text);
        return -1;
    }
    for (int i = 0; i < want; ++i) {
        const char *end = NULL;
        if (ref_num(p, &end, &v[i]) != 0 || (i + 1 < want && *end != ':') ||
            (i + 1 == want && *end != '\0')) {
            snprintf(err, err_len, "--reference: field %d of '%s' is not a finite number", i + 1,
                     text);
            return -1;
        }
        p = end + 1;
    }
    if (r.kind == REF_SINE) {
        r.amp_mm = v[0];
        r.freq_hz = v[1];
        if (!(r.freq_hz > 0.0)) {
            snprintf(err, err_len, "--reference: sine frequency must be > 0 Hz");
            return -1;
        }
    } else if (r.kind == REF_SCURVE) {
        r.dist_mm = v[0];
        r.t0_s = v[1];
        r.tmove_s = v[2];
        if (!(r.tmove_s > 0.0) || r.t0_s < 0.0) {
            snprintf(err, err_len, "--reference: S-curve needs T0_S >= 0 and TMOVE_S > 0");
            return -1;
        }
    } else {
        r.dist_mm = v[0];
    }
    *spec = r;
    return 0;
}

double ref_at(const ref_spec_t *spec, int32_t k, double ts_s)
{
    const double t = (double)k * ts_s;
    switch (spec->kind) {
    case REF_SINE: {
        const int32_t n = ref_period_samples(spec, ts_s);
        /* Integer phase when the period is whole: exactly periodic in k. */
        const double turns =
            (n > 0) ? (double)(k % n) / (double)n : fmod(spec->freq_hz * t, 1.0);
        return spec->amp_mm * (double)fmath_sin_turns((float)turns);
    }
    case REF_SCURVE:
        if (t <= spec->t0_s) {
            return 0.0;
        }
        if (t <= spec->t0_s + spec->tmove_s) {
            const double x = (t - spec->t0_s) / spec->tmove_s; /* 0..1 of the move */
            return 0.5 * spec->dist_mm * (1.0 - (double)fmath_cos_turns((float)(0.5 * x)));
        }
        return spec->dist_mm;
    case REF_CONST:
    default:
        return spec->dist_mm;
    }
}

int32_t ref_period_samples(const ref_spec_t *spec, double ts_s)
{
    if (spec->kind != REF_SINE || !(spec->freq_hz > 0.0) || !(ts_s > 0.0)) {
        return 0;
    }
    const double n = 1.0 / (spec->freq_hz * ts_s);
    const double rn = floor(n + 0.5);
    if (fabs(n - rn) > 1e-9 * rn || rn < 1.0 || rn > 1e9) {
        return 0;
    }
    return (int32_t)rn;
}
