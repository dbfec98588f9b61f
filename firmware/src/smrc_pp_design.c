/* SPDX-License-Identifier: MIT */
/* The design step of smrc_pp (smrc_pp_design.h). Polynomials are in q^-1: p[i] multiplies q^-i. */
#include "servo/smrc_pp_design.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "servo/fmath.h"

#define PP_PI 3.14159265358979f
#define PP_DEG_MAX (2 * SMRC_PP_ORDER_MAX + 1)   /* deg D1 = na + nb <= 8, with room */
#define PP_SYL_MAX (2 * SMRC_PP_ORDER_MAX + 1)   /* unknowns: nb + na + 1 <= 9 */
#define PP_RESID_REL 1.0e-3f                     /* Sylvester solution checked back to this */
#define PP_DK_ITER 800
#define PP_COPRIME_MIN 1.0e-6f                   /* pivot relative to the largest entry: singular */

typedef struct {
    float re, im;
} pp_c_t;

static pp_c_t pp_c(float re, float im)
{
    pp_c_t z = {re, im};
    return z;
}
static pp_c_t pp_mul(pp_c_t a, pp_c_t b)
{
    return pp_c((a.re * b.re) - (a.im * b.im), (a.re * b.im) + (a.im * b.re));
}
static pp_c_t pp_div(pp_c_t a, pp_c_t b)
{
    const float d = (b.re * b.re) + (b.im * b.im);
    return pp_c(((a.re * b.re) + (a.im * b.im)) / d, ((a.im * b.re) - (a.re * b.im)) / d);
}
static float pp_abs(pp_c_t a)
{
    return sqrtf((a.re * a.re) + (a.im * a.im));
}

void smrc_pp_spec_default(smrc_pp_spec_t *spec)
{
    spec->pole_hz = 0.0f; /* auto: from SMRC_PP_POLE_HZ_MIN (the paper's c1 = -0.5 at 100 Hz) up */
    spec->cancel_radius = 0.2f;
    spec->extra_at_pole = 0;
    spec->q_filter = SMRC_PP_Q_AUTO;
}

/* The monic polynomial c (degree deg, c[0] = 1) at z: Horner. */
static pp_c_t pp_horner(const float *c, int32_t deg, pp_c_t z)
{
    pp_c_t v = pp_c(1.0f, 0.0f);
    for (int32_t k = 1; k <= deg; ++k) {
        v = pp_mul(v, z);
        v.re += c[k];
    }
    return v;
}

/* Durand-Kerner's denominator at root i: prod_{j != i} (z_i - z_j), never exactly 0. */
static pp_c_t pp_dk_den(const pp_c_t *z, int32_t deg, int32_t i)
{
    pp_c_t den = pp_c(1.0f, 0.0f);
    for (int32_t j = 0; j < deg; ++j) {
        if (j != i) {
            den = pp_mul(den, pp_c(z[i].re - z[j].re, z[i].im - z[j].im));
        }
    }
    if (pp_abs(den) == 0.0f) {
        den = pp_c(1.0e-12f, 0.0f);
    }
    return den;
}

/* One Durand-Kerner sweep over the deg roots z of the monic c: how far the largest one moved. */
static float pp_dk_sweep(const float *c, int32_t deg, pp_c_t *z)
{
    float moved = 0.0f;
    for (int32_t i = 0; i < deg; ++i) {
        const pp_c_t step = pp_div(pp_horner(c, deg, z[i]), pp_dk_den(z, deg, i));
        z[i].re -= step.re;
        z[i].im -= step.im;
        const float mv = pp_abs(step);
        moved = (mv > moved) ? mv : moved;
    }
    return moved;
}

int32_t smrc_pp_roots(const float *p, int32_t deg, float *re, float *im)
{
    if (deg < 1 || deg > 8 || !(p[0] != 0.0f)) {
        return -1;
    }
    float c[9];
    for (int32_t i = 0; i <= deg; ++i) {
        c[i] = p[i] / p[0];
    }
    pp_c_t z[8];
    float scale = 1.0f; /* start on a circle of the roots' size (Cauchy's bound) */
    for (int32_t i = 1; i <= deg; ++i) {
        scale = (fabsf(c[i]) + 1.0f > scale) ? (fabsf(c[i]) + 1.0f) : scale;
    }
    const pp_c_t seed = pp_c(0.4f, 0.9f);
    pp_c_t w = pp_c(1.0f, 0.0f);
    for (int32_t i = 0; i < deg; ++i) {
        w = pp_mul(w, seed);
        z[i] = pp_c(w.re * scale * 0.5f, w.im * scale * 0.5f);
    }
    for (int32_t it = 0; it < PP_DK_ITER; ++it) {
        if (pp_dk_sweep(c, deg, z) < 1.0e-7f * scale) {
            for (int32_t i = 0; i < deg; ++i) {
                re[i] = z[i].re;
                im[i] = (fabsf(z[i].im) < 1.0e-6f) ? 0.0f : z[i].im;
            }
            return deg;
        }
    }
    return -1;
}

/* exp(-x) for 0 <= x <= pi (the core has no expf): Taylor to the 5th power at x / 64 (remainder
 * below 3e-11), then squared six times (float rounding grows to about 64 ulp: 4e-6 relative). */
static float pp_exp_neg(float x)
{
    const float y = -x / 64.0f;
    float e = 1.0f + y * (1.0f + y * (0.5f + y * ((1.0f / 6.0f) + y * ((1.0f / 24.0f) + y * (1.0f / 120.0f)))));
    for (int32_t i = 0; i < 6; ++i) {
        e = e * e;
    }
    return e;
}

/* out = a * b (degrees da, db). */
static void pp_conv(const float *a, int32_t da, const float *b, int32_t db, float *out)
{
    for (int32_t i = 0; i <= da + db; ++i) {
        out[i] = 0.0f;
    }
    for (int32_t i = 0; i <= da; ++i) {
        for (int32_t j = 0; j <= db; ++j) {
            out[i + j] += a[i] * b[j];
        }
    }
}

/* P(e^{-jw}) for p of degree deg. */
static pp_c_t pp_eval(const float *p, int32_t deg, float w)
{
    pp_c_t acc = pp_c(0.0f, 0.0f);
    for (int32_t i = 0; i <= deg; ++i) {
        const float turns = -w * (float)i / (2.0f * PP_PI);
        acc.re += p[i] * fmath_cos_turns(turns);
        acc.im += p[i] * fmath_sin_turns(turns);
    }
    return acc;
}

/* One Diophantine equation ap R + B S = d: ap of degree dap, B of degree nb - 1 (nb
 * coefficients), d of degree dap + nb - 1. */
typedef struct {
    const float *ap;
    int32_t dap;
    const float *b;
    int32_t nb;
    const float *d;
} pp_dio_t;

/* The Sylvester system of q (size nb + dap, right-hand side in column n): its largest entry. */
static float pp_syl_build(const pp_dio_t *q, float m[PP_SYL_MAX][PP_SYL_MAX + 1])
{
    const int32_t n = q->nb + q->dap;
    float norm = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        for (int32_t j = 0; j < n; ++j) {
            float v = 0.0f;
            if (j < q->nb) {
                const int32_t k = i - j;
                v = (k >= 0 && k <= q->dap) ? q->ap[k] : 0.0f;
            } else {
                const int32_t k = i - (j - q->nb);
                v = (k >= 0 && k < q->nb) ? q->b[k] : 0.0f;
            }
            m[i][j] = v;
            norm = (fabsf(v) > norm) ? fabsf(v) : norm;
        }
        m[i][n] = q->d[i];
    }
    return norm;
}

/* Rows col and piv of the n x (n + 1) system swapped. */
static void pp_syl_swap(float m[PP_SYL_MAX][PP_SYL_MAX + 1], int32_t n, int32_t col, int32_t piv)
{
    for (int32_t j = 0; j <= n; ++j) {
        const float t = m[col][j];
        m[col][j] = m[piv][j];
        m[piv][j] = t;
    }
}

/* Gaussian elimination with partial pivoting to upper triangular form; SERVO_E_UNCONTROLLABLE
 * when a pivot vanishes against norm. */
static servo_err_t pp_syl_eliminate(float m[PP_SYL_MAX][PP_SYL_MAX + 1], int32_t n, float norm)
{
    for (int32_t col = 0; col < n; ++col) {
        int32_t piv = col;
        for (int32_t i = col + 1; i < n; ++i) {
            if (fabsf(m[i][col]) > fabsf(m[piv][col])) {
                piv = i;
            }
        }
        if (!(fabsf(m[piv][col]) > PP_COPRIME_MIN * norm)) {
            return SERVO_E_UNCONTROLLABLE;
        }
        if (piv != col) {
            pp_syl_swap(m, n, col, piv);
        }
        for (int32_t i = col + 1; i < n; ++i) {
            const float f = m[i][col] / m[col][col];
            for (int32_t j = col; j <= n; ++j) {
                m[i][j] -= f * m[col][j];
            }
        }
    }
    return SERVO_OK;
}

/* Back substitution of the triangular system: x[0 .. n - 1], 0 beyond. */
static void pp_syl_back(float m[PP_SYL_MAX][PP_SYL_MAX + 1], int32_t n, float *x)
{
    for (int32_t i = 0; i < PP_SYL_MAX; ++i) {
        x[i] = 0.0f;
    }
    for (int32_t i = n - 1; i >= 0; --i) {
        float acc = m[i][n];
        for (int32_t j = i + 1; j < n; ++j) {
            acc -= m[i][j] * x[j];
        }
        x[i] = acc / m[i][i];
    }
}

/* Check back: ap R + B S against d, to PP_RESID_REL of its largest coefficient. */
static servo_err_t pp_dio_check(const pp_dio_t *q, const float *r, const float *s)
{
    const int32_t n = q->nb + q->dap;
    float lhs[PP_DEG_MAX + 1];
    float t[PP_DEG_MAX + 1];
    pp_conv(q->ap, q->dap, r, q->nb - 1, lhs);
    pp_conv(q->b, q->nb - 1, s, q->dap - 1, t);
    float err = 0.0f;
    float dn = 0.0f;
    for (int32_t i = 0; i < n; ++i) {
        const float v = lhs[i] + ((i <= q->nb - 1 + q->dap - 1) ? t[i] : 0.0f);
        err = (fabsf(v - q->d[i]) > err) ? fabsf(v - q->d[i]) : err;
        dn = (fabsf(q->d[i]) > dn) ? fabsf(q->d[i]) : dn;
    }
    return (err <= PP_RESID_REL * dn) ? SERVO_OK : SERVO_E_UNCONTROLLABLE;
}

/*
 * Solve ap R + B S = d for R (nb coefficients) and S (dap coefficients): the Sylvester system of
 * size nb + dap. Gaussian elimination with partial pivoting; SERVO_E_UNCONTROLLABLE when a pivot
 * vanishes (ap and B share a root).
 */
static servo_err_t pp_diophantine(const pp_dio_t *q, float *r_out, float *s_out)
{
    const int32_t n = q->nb + q->dap;
    float m[PP_SYL_MAX][PP_SYL_MAX + 1];
    const float norm = pp_syl_build(q, m);
    const servo_err_t err = pp_syl_eliminate(m, n, norm);
    if (err != SERVO_OK) {
        return err;
    }
    float x[PP_SYL_MAX];
    pp_syl_back(m, n, x);
    for (int32_t j = 0; j < q->nb; ++j) {
        r_out[j] = x[j];
    }
    for (int32_t j = 0; j < q->dap; ++j) {
        s_out[j] = x[q->nb + j];
    }
    const servo_err_t check = pp_dio_check(q, r_out, s_out);
    for (int32_t i = 0; i < n; ++i) {
        if (!fmath_is_finite(x[i])) {
            return SERVO_E_NOT_FINITE;
        }
    }
    return check;
}

/* Monic D of degree deg: the cancelled zeros' factor times (1 - zp q^-1), the rest at 0 or zp. */
static void pp_target(const float *bplus, int32_t dbp, float zp, int32_t extra_at_pole, int32_t deg,
                      float *d)
{
    float cur[PP_DEG_MAX + 1];
    int32_t dc = dbp;
    for (int32_t i = 0; i <= dbp; ++i) {
        cur[i] = bplus[i];
    }
    const float f[2] = {1.0f, -zp};
    const int32_t n_pole = (extra_at_pole != 0) ? (deg - dbp) : 1;
    for (int32_t k = 0; k < n_pole && dc < deg; ++k) {
        float nxt[PP_DEG_MAX + 1];
        pp_conv(cur, dc, f, 1, nxt);
        dc += 1;
        for (int32_t i = 0; i <= dc; ++i) {
            cur[i] = nxt[i];
        }
    }
    for (int32_t i = 0; i <= deg; ++i) {
        d[i] = (i <= dc) ? cur[i] : 0.0f;
    }
}

/* l1 norm of the impulse response of num / den (den[0] != 0), optionally through the FIR h. */
static float pp_l1(const float *num, int32_t dnum, const float *den, int32_t dden, const float *h,
                   int32_t taps)
{
    float yh[PP_DEG_MAX + 1];
    float win[SMRC_PERIOD_TAPS_MAX];
    for (int32_t i = 0; i <= PP_DEG_MAX; ++i) {
        yh[i] = 0.0f;
    }
    for (int32_t i = 0; i < SMRC_PERIOD_TAPS_MAX; ++i) {
        win[i] = 0.0f;
    }
    float sum = 0.0f;
    const int32_t nt = (h != NULL) ? taps : 1;
    for (int32_t n = 0; n < SMRC_PP_IMPULSE_LEN + nt; ++n) {
        float acc = (n <= dnum) ? num[n] : 0.0f;
        for (int32_t i = 1; i <= dden; ++i) {
            acc -= den[i] * yh[i - 1];
        }
        const float y = acc / den[0];
        for (int32_t i = PP_DEG_MAX; i > 0; --i) {
            yh[i] = yh[i - 1];
        }
        yh[0] = y;
        if (h == NULL) {
            sum += fabsf(y);
        } else {
            for (int32_t i = nt - 1; i > 0; --i) {
                win[i] = win[i - 1];
            }
            win[0] = y;
            float q = 0.0f;
            for (int32_t j = 0; j < nt; ++j) {
                q += h[j] * win[j];
            }
            sum += fabsf(q);
        }
    }
    return sum;
}

static servo_err_t pp_check_inputs(const smrc_pp_model_t *m, float ts_s, const smrc_pp_spec_t *spec)
{
    if (m->na < 1 || m->na > SMRC_PP_ORDER_MAX || m->nb < 1 || m->nb > SMRC_PP_ORDER_MAX) {
        return SERVO_E_NX_RANGE;
    }
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX; ++i) {
        if (!fmath_is_finite(m->a[i]) || !fmath_is_finite(m->b[i])) {
            return SERVO_E_NOT_FINITE;
        }
    }
    if (!fmath_is_finite(ts_s) || !fmath_is_finite(spec->pole_hz) ||
        !fmath_is_finite(spec->cancel_radius)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(ts_s > 0.0f) || !(spec->pole_hz >= 0.0f) || !(spec->pole_hz * ts_s < 0.5f) ||
        !(spec->cancel_radius >= 0.0f) || !(spec->cancel_radius < 1.0f) ||
        (spec->q_filter != SMRC_PP_Q_AUTO && smrc_q_half(spec->q_filter) < 0)) {
        return SERVO_E_RANGE;
    }
    if (!(fabsf(m->b[0]) > 1.0e-6f)) {
        return SERVO_E_CB_ZERO;
    }
    return SERVO_OK;
}

/* Surface of one lag from the Diophantine solution, scaled so S(0) = 1. */
static servo_err_t pp_surface(const float *r, int32_t nb, const float *s, int32_t ns,
                              smrc_pp_surface_t *out, float *scale)
{
    if (!(fabsf(s[0]) > 1.0e-6f)) {
        return SERVO_E_CB_ZERO;
    }
    const float k = 1.0f / s[0];
    for (int32_t i = 0; i < SMRC_PP_HIST; ++i) {
        out->s[i] = (i < ns) ? (s[i] * k) : 0.0f;
    }
    out->s[0] = 1.0f;
    for (int32_t j = 0; j < SMRC_PP_ORDER_MAX; ++j) {
        out->r[j] = (j < nb) ? (r[j] * k) : 0.0f;
    }
    *scale = k;
    return SERVO_OK;
}

/* What the design at one pole carries from step to step. */
typedef struct {
    const smrc_pp_model_t *m;
    const smrc_pp_spec_t *spec;
    float apoly[SMRC_PP_ORDER_MAX + 1]; /* A */
    float bplus[SMRC_PP_ORDER_MAX];     /* the cancelled zeros' factor of B, degree dbp */
    int32_t dbp;
    float d1s[PP_DEG_MAX + 1];          /* D1 and D_N scaled as the surfaces (k D_monic) */
    float dns[PP_DEG_MAX + 1];
    float arn[PP_DEG_MAX + 1];          /* A R_N */
} pp_work_t;

/* The work of model m and spec: A, and every polynomial still 0. */
static void pp_work_init(pp_work_t *w, const smrc_pp_model_t *m, const smrc_pp_spec_t *spec)
{
    w->m = m;
    w->spec = spec;
    w->apoly[0] = 1.0f;
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX; ++i) {
        w->apoly[i + 1] = (i < m->na) ? m->a[i] : 0.0f;
        w->bplus[i] = 0.0f;
    }
    w->dbp = 0;
    for (int32_t i = 0; i <= PP_DEG_MAX; ++i) {
        w->d1s[i] = 0.0f;
        w->dns[i] = 0.0f;
        w->arn[i] = 0.0f;
    }
}

/* bplus times the factor f of degree df (1 or 2). */
static void pp_bplus_times(pp_work_t *w, const float *f, int32_t df)
{
    float nxt[SMRC_PP_ORDER_MAX + 2];
    pp_conv(w->bplus, w->dbp, f, df, nxt);
    w->dbp += df;
    for (int32_t j = 0; j <= w->dbp; ++j) {
        w->bplus[j] = nxt[j];
    }
}

/* Whether the zero z (modulus mod) is cancelled: inside the cancel radius, or a positive real
 * zero below SMRC_PP_CANCEL_POS_MAX (a slow, non-oscillating mode of u when cancelled, taken
 * whatever the radius). */
static bool pp_cancels(const smrc_pp_spec_t *spec, float re, float im, float mod)
{
    const bool pos_real = (im == 0.0f && re > 0.0f && re < SMRC_PP_CANCEL_POS_MAX);
    return (mod < spec->cancel_radius) || pos_real;
}

/* Zeros of B (as a polynomial in z: b1 z^(nb-1) + .. + b_nb) into d, and the cancelled factor
 * bplus: a real zero z as 1 - z q^-1, a conjugate pair once as 1 - 2 Re z q^-1 + |z|^2 q^-2. */
static servo_err_t pp_cancelled(pp_work_t *w, smrc_pp_design_t *d)
{
    const int32_t nb = w->m->nb;
    d->n_zeros = nb - 1;
    d->n_cancelled = 0;
    w->bplus[0] = 1.0f;
    for (int32_t j = 1; j < SMRC_PP_ORDER_MAX; ++j) {
        w->bplus[j] = 0.0f;
    }
    w->dbp = 0;
    float zr[SMRC_PP_ORDER_MAX];
    float zi[SMRC_PP_ORDER_MAX];
    if (nb > 1 && smrc_pp_roots(w->m->b, nb - 1, zr, zi) != nb - 1) {
        return SERVO_E_NO_RESULT;
    }
    for (int32_t i = 0; i < nb - 1; ++i) {
        d->zero_re[i] = zr[i];
        d->zero_im[i] = zi[i];
        const float mod = sqrtf((zr[i] * zr[i]) + (zi[i] * zi[i]));
        const bool pos_real = (zi[i] == 0.0f && zr[i] > 0.0f && zr[i] < SMRC_PP_CANCEL_POS_MAX);
        if (mod >= w->spec->cancel_radius && !pos_real) {
            continue;
        }
        if (zi[i] == 0.0f) {
            const float f[2] = {1.0f, -zr[i]};
            pp_bplus_times(w, f, 1);
            d->n_cancelled += 1;
        } else if (zi[i] > 0.0f) {
            const float f[3] = {1.0f, -2.0f * zr[i], mod * mod};
            pp_bplus_times(w, f, 2);
            d->n_cancelled += 2;
        } else {
            /* the conjugate of a pair taken above */
        }
    }
    for (int32_t i = nb - 1; i < SMRC_PP_ORDER_MAX - 1; ++i) {
        d->zero_re[i] = 0.0f;
        d->zero_im[i] = 0.0f;
    }
    return SERVO_OK;
}

/* One lag's surface: D of degree deg_d (monic, scaled by the surface's k into ds, zero beyond),
 * the Diophantine equation ap R + B S = D, the surface from its solution. */
static servo_err_t pp_lag_surface(const pp_work_t *w, const float *ap, int32_t dap, float zp,
                                  float *ds, smrc_pp_surface_t *sf)
{
    const int32_t deg_d = dap + w->m->nb - 1;
    float dm[PP_DEG_MAX + 1];
    pp_target(w->bplus, w->dbp, zp, w->spec->extra_at_pole, deg_d, dm);
    float r[SMRC_PP_ORDER_MAX];
    float sv[SMRC_PP_ORDER_MAX + 1];
    const pp_dio_t q = {ap, dap, w->m->b, w->m->nb, dm};
    servo_err_t err = pp_diophantine(&q, r, sv);
    if (err != SERVO_OK) {
        return err;
    }
    float k = 1.0f;
    err = pp_surface(r, w->m->nb, sv, dap, sf, &k);
    if (err != SERVO_OK) {
        return err;
    }
    for (int32_t i = 0; i <= PP_DEG_MAX; ++i) {
        ds[i] = (i <= deg_d) ? (dm[i] * k) : 0.0f;
    }
    return SERVO_OK;
}

/* Both lags' surfaces at the pole zp, and the placed poles' largest modulus (by construction:
 * the cancelled zeros, zp, the rest 0 or zp). */
static servo_err_t pp_place(pp_work_t *w, float zp, smrc_pp_design_t *d)
{
    const int32_t na = w->m->na;
    d->z_pole = zp;
    /* Lag 1: A (1 - q^-1) R1 + B S1 = D1. */
    float a1p[SMRC_PP_ORDER_MAX + 2];
    const float delta[2] = {1.0f, -1.0f};
    pp_conv(w->apoly, na, delta, 1, a1p);
    servo_err_t err = pp_lag_surface(w, a1p, na + 1, zp, w->d1s, &d->lag1);
    if (err != SERVO_OK) {
        return err;
    }
    /* Lag N: A R_N + B S_N = D_N. */
    err = pp_lag_surface(w, w->apoly, na, zp, w->dns, &d->lagn);
    if (err != SERVO_OK) {
        return err;
    }
    float maxr = zp;
    for (int32_t i = 0; i < w->m->nb - 1; ++i) {
        const float mod = sqrtf((d->zero_re[i] * d->zero_re[i]) + (d->zero_im[i] * d->zero_im[i]));
        maxr = (pp_cancels(w->spec, d->zero_re[i], d->zero_im[i], mod) && mod > maxr) ? mod : maxr;
    }
    d->max_root_1 = maxr;
    d->max_root_n = maxr;
    return SERVO_OK;
}

/* max |Q H| on the grid of [0, pi] for Q filter q, H = A R_N / D_N. */
static float pp_learn_at(const pp_work_t *w, int32_t q)
{
    const int32_t deg = w->m->na + w->m->nb - 1;
    smrc_period_t per;
    (void)smrc_period_make(q, 0.0f, (int32_t)SMRC_INTERP_CUBIC, &per);
    float worst = 0.0f;
    for (int32_t g = 0; g <= SMRC_PP_GRID; ++g) {
        const float wf = PP_PI * (float)g / (float)SMRC_PP_GRID;
        const pp_c_t h = pp_div(pp_eval(w->arn, deg, wf), pp_eval(w->dns, deg, wf));
        pp_c_t qv = pp_c(0.0f, 0.0f);
        for (int32_t j = 0; j < per.taps; ++j) {
            const int32_t off = per.lead - j;
            const float turns = wf * (float)off / (2.0f * PP_PI);
            qv.re += per.h[j] * fmath_cos_turns(turns);
            qv.im += per.h[j] * fmath_sin_turns(turns);
        }
        const float v = pp_abs(pp_mul(h, qv));
        worst = (v > worst) ? v : worst;
    }
    return worst;
}

/* The Q filter: the spec's, or the first of off, fir9, fir13, fir3, fir5 (auto) whose period
 * memory contracts (learn_q <= SMRC_PP_LEARN_MAX); -1 when none. */
static int32_t pp_choose_q(const smrc_pp_spec_t *spec, const smrc_pp_design_t *d)
{
    static const int32_t k_order[SMRC_Q_COUNT] = {SMRC_Q_OFF, SMRC_Q_FIR9, SMRC_Q_FIR13,
                                                  SMRC_Q_FIR3, SMRC_Q_FIR5};
    int32_t chosen = -1;
    if (spec->q_filter == SMRC_PP_Q_AUTO) {
        for (int32_t i = 0; i < (int32_t)SMRC_Q_COUNT && chosen < 0; ++i) {
            if (d->learn_q[k_order[i]] <= SMRC_PP_LEARN_MAX) {
                chosen = k_order[i];
            }
        }
    } else if (d->learn_q[spec->q_filter] <= SMRC_PP_LEARN_MAX) {
        chosen = spec->q_filter;
    } else {
        /* the given filter does not make the period memory contract */
    }
    return chosen;
}

/* The bound gains of an admissible design with Q filter chosen. */
static void pp_bounds(const pp_work_t *w, int32_t chosen, smrc_pp_design_t *d)
{
    const int32_t na = w->m->na;
    const int32_t nb = w->m->nb;
    float bpoly[SMRC_PP_ORDER_MAX];
    for (int32_t j = 0; j < SMRC_PP_ORDER_MAX; ++j) {
        bpoly[j] = w->m->b[j];
    }
    d->e_s1 = pp_l1(bpoly, nb - 1, w->d1s, na + nb, NULL, 0);
    d->e_d1 = pp_l1(d->lag1.r, nb - 1, w->d1s, na + nb, NULL, 0);
    d->e_sn = pp_l1(bpoly, nb - 1, w->dns, na + nb - 1, NULL, 0);
    d->e_dn = pp_l1(d->lagn.r, nb - 1, w->dns, na + nb - 1, NULL, 0);
    d->q_filter = chosen;
    d->learn = d->learn_q[chosen];
    smrc_period_t per;
    (void)smrc_period_make(chosen, 0.0f, (int32_t)SMRC_INTERP_CUBIC, &per);
    d->h1 = pp_l1(w->arn, na + nb - 1, w->dns, na + nb - 1, per.h, per.taps);
}

/* The design at one pole (spec->pole_hz > 0, inputs checked). */
static servo_err_t pp_design_at(const smrc_pp_model_t *m, float ts_s, const smrc_pp_spec_t *spec,
                                smrc_pp_design_t *out)
{
    smrc_pp_design_t d;
    pp_work_t w;
    pp_work_init(&w, m, spec);
    servo_err_t err = pp_cancelled(&w, &d);
    if (err != SERVO_OK) {
        return err;
    }
    err = pp_place(&w, pp_exp_neg(2.0f * PP_PI * spec->pole_hz * ts_s), &d);
    if (err != SERVO_OK) {
        return err;
    }
    /* Learning operator H = A R_N / D_N through each Q filter. */
    pp_conv(w.apoly, m->na, d.lagn.r, m->nb - 1, w.arn);
    for (int32_t q = 0; q < (int32_t)SMRC_Q_COUNT; ++q) {
        d.learn_q[q] = pp_learn_at(&w, q);
    }
    const int32_t chosen = pp_choose_q(spec, &d);
    if (chosen < 0) {
        return SERVO_E_UNSTABLE;
    }
    /* The bound gains only for an admissible design (the pole search rejects most candidates
     * at the frequency test above, which is the cheaper one). */
    pp_bounds(&w, chosen, &d);
    /* (18) where it is the paper's law on a well-damped zero: ARX(2,2), |b2 / b1| below
     * SMRC_PP_ARX_RADIUS (its own cancellation), whatever radius smrc_pp cancels at. */
    d.use_arx = (m->na == 2 && m->nb == 2 && fabsf(m->b[1]) < SMRC_PP_ARX_RADIUS * fabsf(m->b[0])) ? 1 : 0;
    d.pole_hz = spec->pole_hz;
    d.cancel_radius = spec->cancel_radius;
    *out = d;
    return SERVO_OK;
}

/* The design at the spec's cancel radius (the pole given or searched). */
static servo_err_t pp_design_radius(const smrc_pp_model_t *m, float ts_s, const smrc_pp_spec_t *spec,
                                    smrc_pp_design_t *out)
{
    if (spec->pole_hz > 0.0f) {
        return pp_design_at(m, ts_s, spec, out);
    }
    /* Auto: the slowest pole from SMRC_PP_POLE_HZ_MIN up (a factor SMRC_PP_POLE_STEP per step,
     * below 0.45 / Ts) whose period memory contracts with margin, ||Q H||_1 <= SMRC_PP_H1_MAX;
     * a model whose zeros are all cancelled has H = 0 and keeps the first pole. */
    smrc_pp_spec_t sp = *spec;
    servo_err_t last = SERVO_E_UNSTABLE;
    float f = SMRC_PP_POLE_HZ_MIN;
    smrc_pp_design_t best;
    int32_t have_best = 0;
    for (int32_t step = 0; step < SMRC_PP_POLE_STEPS_MAX && (f * ts_s) < 0.45f; ++step) {
        sp.pole_hz = f;
        f *= SMRC_PP_POLE_STEP;
        smrc_pp_design_t d;
        last = pp_design_at(m, ts_s, &sp, &d);
        if (last == SERVO_OK && d.h1 <= SMRC_PP_H1_MAX) {
            *out = d;
            return SERVO_OK;
        }
        if (last == SERVO_OK && have_best == 0) {
            best = d; /* the slowest stable one (max |Q H| <= SMRC_PP_LEARN_MAX), short of the
                       * l1 margin */
            have_best = 1;
        }
        if (last != SERVO_OK && last != SERVO_E_UNSTABLE) {
            return last; /* a property of the model, not of the pole */
        }
    }
    if (have_best != 0) {
        /* No pole reaches the l1 margin: the slowest one still proven stable by the small-gain
         * test (its lag-N e-bound may be unavailable: h1 >= 1). Measured (axes_bench): the
         * fastest admissible pole amplifies noise until the loop is lost. */
        *out = best;
        return SERVO_OK;
    }
    return SERVO_E_UNSTABLE;
}

void smrc_pp_config_make(const smrc_pp_model_t *m, const smrc_pp_design_t *d, const smrc_gains_t *g,
                         smrc_pp_config_t *out)
{
    out->na = m->na;
    out->nb = m->nb;
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX; ++i) {
        out->a[i] = m->a[i];
        out->b[i] = m->b[i];
    }
    out->lag1 = d->lag1;
    out->lagn = d->lagn;
    out->gains = *g;
    if (g->period_n > 1) {
        out->gains.q_filter = d->q_filter;
    }
}

float smrc_pp_e_bound_lag1(const smrc_pp_design_t *d, float s_band, float delta1)
{
    return (d->e_s1 * s_band) + (d->e_d1 * delta1);
}

float smrc_pp_e_bound_lagn(const smrc_pp_design_t *d, float s_band, float delta)
{
    if (!(d->h1 < 1.0f)) {
        return -1.0f;
    }
    return ((d->e_sn * s_band) + (d->e_dn * delta)) / (1.0f - d->h1);
}

servo_err_t smrc_pp_design(const smrc_pp_model_t *m, float ts_s, const smrc_pp_spec_t *spec,
                           smrc_pp_design_t *out)
{
    if (m == NULL || spec == NULL || out == NULL) {
        return SERVO_E_NULL;
    }
    servo_err_t err = pp_check_inputs(m, ts_s, spec);
    if (err != SERVO_OK) {
        return err;
    }
    /* Zeros inside the unit circle are cancelled only as far out as a stable period memory
     * needs: the spec's radius first, then SMRC_PP_RADIUS_STEP wider up to SMRC_PP_RADIUS_MAX. */
    smrc_pp_spec_t sp = *spec;
    for (int32_t i = 0; i < SMRC_PP_RADIUS_TRIES; ++i) {
        err = pp_design_radius(m, ts_s, &sp, out);
        if (err != SERVO_E_UNSTABLE) {
            return err;
        }
        const float next = sp.cancel_radius + SMRC_PP_RADIUS_STEP;
        if (next > SMRC_PP_RADIUS_MAX + 1.0e-6f) {
            break;
        }
        sp.cancel_radius = next;
    }
    return err;
}
