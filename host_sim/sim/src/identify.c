/* SPDX-License-Identifier: MIT */
/* ARX(na, nb) least squares by Givens QR, order selection by simulated-output validation,
 * the model's zeros, excitation signals, model and CSV files. */
#include "sim/identify.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"
#include "sim/plant.h"
#include "sim/plants.h"

#define IDENT_LINE_MAX 1024

/* Rotate one row [phi, t] of np regressors into the triangular factor R (np x np, the upper
 * left of r) and the rotated right-hand side qt. */
static void ident_givens_add(double r[IDENT_NP_MAX][IDENT_NP_MAX], double qt[IDENT_NP_MAX],
                             const double phi[IDENT_NP_MAX], double t, int np)
{
    double a[IDENT_NP_MAX + 1];
    memcpy(a, phi, sizeof(double) * (size_t)np);
    a[np] = t;
    for (int j = 0; j < np; ++j) {
        if (a[j] == 0.0) {
            continue;
        }
        const double h = sqrt(r[j][j] * r[j][j] + a[j] * a[j]);
        const double c = r[j][j] / h;
        const double s = a[j] / h;
        r[j][j] = h;
        for (int l = j + 1; l < np; ++l) {
            const double rl = r[j][l];
            r[j][l] = c * rl + s * a[l];
            a[l] = -s * rl + c * a[l];
        }
        const double q = qt[j];
        qt[j] = c * q + s * a[np];
        a[np] = -s * q + c * a[np];
    }
}

/* Regressor row at k: -y[k], ..., -y[k+1-na], u[k], ..., u[k+1-nb]. */
static void ident_row(const double *u, const double *y, int32_t k, int na, int nb,
                      double phi[IDENT_NP_MAX])
{
    for (int i = 0; i < na; ++i) {
        phi[i] = -y[k - i];
    }
    for (int j = 0; j < nb; ++j) {
        phi[na + j] = u[k - j];
    }
}

/* First row index: the oldest sample a row reads is k + 1 - max(na, nb) >= 0. */
static int32_t ident_k0(int32_t na, int32_t nb)
{
    return ((na > nb) ? na : nb) - 1;
}

static int ident_order_ok(int32_t na, int32_t nb)
{
    return na >= 1 && na <= SIM_ARX_ORDER_MAX && nb >= 1 && nb <= SIM_ARX_ORDER_MAX;
}

int ident_arx_segments(const ident_segment_t *seg, int32_t nseg, int32_t na, int32_t nb,
                       ident_result_t *out, char *err, size_t err_len)
{
    if (!ident_order_ok(na, nb)) {
        snprintf(err, err_len, "ARX(%ld,%ld): na and nb must be in 1..%d", (long)na, (long)nb,
                 SIM_ARX_ORDER_MAX);
        return -1;
    }
    if (seg == NULL || nseg < 1) {
        snprintf(err, err_len, "no data segment");
        return -1;
    }
    const int np = (int)(na + nb);
    const int32_t k0 = ident_k0(na, nb);
    /* Rows (n - 1 - k0 per segment) must exceed the parameters (a residual variance), and 8
     * samples at least. */
    int32_t samples = 0;
    int32_t rows = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        samples += (seg[s].n > 0) ? seg[s].n : 0;
        if (seg[s].w == NULL) {
            rows += (seg[s].n - 1 - k0 > 0) ? seg[s].n - 1 - k0 : 0;
        } else {
            for (int32_t k = k0 + 1; k < seg[s].n; ++k) {
                rows += (seg[s].w[k] > 0.0) ? 1 : 0;
            }
        }
    }
    if (nseg == 1) {
        int32_t need = k0 + np + 2;
        need = (need > 8) ? need : 8;
        if (samples < need) {
            if (need == 8) {
                snprintf(err, err_len, "%ld samples: need at least 8", (long)samples);
            } else {
                snprintf(err, err_len, "%ld samples: need at least %ld for ARX(%ld,%ld)",
                         (long)samples, (long)need, (long)na, (long)nb);
            }
            return -1;
        }
    }
    if (samples < 8 || rows < np + 1) {
        snprintf(err, err_len, "%ld segments of %ld samples give %ld rows: ARX(%ld,%ld) needs "
                               "%d and 8 samples at least", (long)nseg, (long)samples, (long)rows,
                 (long)na, (long)nb, np + 1);
        return -1;
    }
    for (int32_t s = 0; s < nseg; ++s) {
        for (int32_t k = 0; k < seg[s].n; ++k) {
            if (!isfinite(seg[s].u[k]) || !isfinite(seg[s].y[k])) {
                if (nseg == 1) {
                    snprintf(err, err_len, "sample %ld is not finite", (long)k);
                } else {
                    snprintf(err, err_len, "segment %ld sample %ld is not finite", (long)s,
                             (long)k);
                }
                return -1;
            }
        }
    }
    double r[IDENT_NP_MAX][IDENT_NP_MAX];
    double qt[IDENT_NP_MAX];
    memset(r, 0, sizeof r);
    memset(qt, 0, sizeof qt);
    /* Rows never span two segments: each one's first row reads only its own samples. */
    for (int32_t s = 0; s < nseg; ++s) {
        const double *u = seg[s].u;
        const double *y = seg[s].y;
        const double *w = seg[s].w;
        for (int32_t k = k0; k + 1 < seg[s].n; ++k) {
            double phi[IDENT_NP_MAX];
            ident_row(u, y, k, (int)na, (int)nb, phi);
            if (w == NULL) {
                ident_givens_add(r, qt, phi, y[k + 1], np);
            } else if (w[k + 1] > 0.0) {
                const double sw = sqrt(w[k + 1]);
                for (int j = 0; j < np; ++j) {
                    phi[j] *= sw;
                }
                ident_givens_add(r, qt, phi, sw * y[k + 1], np);
            }
        }
    }
    double rmax = 0.0;
    for (int j = 0; j < np; ++j) {
        rmax = (fabs(r[j][j]) > rmax) ? fabs(r[j][j]) : rmax;
    }
    double th[IDENT_NP_MAX];
    for (int j = np - 1; j >= 0; --j) {
        if (!(fabs(r[j][j]) > 1e-12 * rmax)) {
            snprintf(err, err_len, "the data do not excite the model (regressor %d is dependent "
                                   "on the others): use a richer excitation", j + 1);
            return -1;
        }
        double acc = qt[j];
        for (int l = j + 1; l < np; ++l) {
            acc -= r[j][l] * th[l];
        }
        th[j] = acc / r[j][j];
    }
    /* Fit quality on the increment, where an integrating plant's R^2 is not trivially 1. */
    double se = 0.0, sd = 0.0, sd2 = 0.0;
    for (int32_t s = 0; s < nseg; ++s) {
        const double *u = seg[s].u;
        const double *y = seg[s].y;
        for (int32_t k = k0; k + 1 < seg[s].n; ++k) {
            if (seg[s].w != NULL && !(seg[s].w[k + 1] > 0.0)) {
                continue;
            }
            double phi[IDENT_NP_MAX];
            ident_row(u, y, k, (int)na, (int)nb, phi);
            double pred = th[0] * phi[0];
            for (int j = 1; j < np; ++j) {
                pred += th[j] * phi[j];
            }
            const double e = y[k + 1] - pred;
            const double d = y[k + 1] - y[k];
            se += e * e;
            sd += d;
            sd2 += d * d;
        }
    }
    const double mean_d = sd / (double)rows;
    const double var_d = sd2 / (double)rows - mean_d * mean_d;
    ident_result_t res;
    memset(&res, 0, sizeof res);
    res.model.na = na;
    res.model.nb = nb;
    for (int i = 0; i < na; ++i) {
        res.model.a[i] = th[i];
    }
    for (int j = 0; j < nb; ++j) {
        res.model.b[j] = th[na + j];
    }
    res.rows = rows;
    res.residual_rms_mm = sqrt(se / (double)rows);
    res.r2_increment = (var_d > 0.0) ? 1.0 - (se / (double)rows) / var_d : NAN;
    res.nrmse_increment = (var_d > 0.0) ? res.residual_rms_mm / sqrt(var_d) : NAN;
    /* cov(theta) = sigma^2 (R^T R)^-1 = sigma^2 R^-1 R^-T: row norms of R^-1. */
    const double sigma = sqrt(se / (double)(rows > np ? rows - np : 1));
    for (int j = 0; j < np; ++j) {
        double col[IDENT_NP_MAX];
        for (int l = np - 1; l >= 0; --l) {
            double acc = (l == j) ? 1.0 : 0.0;
            for (int m = l + 1; m < np; ++m) {
                acc -= r[l][m] * col[m];
            }
            col[l] = acc / r[l][l];
        }
        /* col = R^-1 e_j; accumulate the squared row norms of R^-1 from its columns. */
        for (int l = 0; l < np; ++l) {
            res.std_err[l] = ((j == 0) ? 0.0 : res.std_err[l]) + col[l] * col[l];
        }
    }
    for (int l = 0; l < np; ++l) {
        res.std_err[l] = sigma * sqrt(res.std_err[l]);
    }
    *out = res;
    return 0;
}

int ident_arx(const double *u, const double *y, int32_t n, int32_t na, int32_t nb,
              ident_result_t *out, char *err, size_t err_len)
{
    const ident_segment_t one = {u, y, n, NULL};
    return ident_arx_segments(&one, 1, na, nb, out, err, err_len);
}

int ident_arx22(const double *u, const double *y, int32_t n, ident_result_t *out, char *err,
                size_t err_len)
{
    return ident_arx(u, y, n, 2, 2, out, err, err_len);
}

int ident_arx_integrating_segments(const ident_segment_t *seg, int32_t nseg, int32_t na,
                                   int32_t nb, ident_result_t *out, char *err, size_t err_len)
{
    if (na < 2 || na > SIM_ARX_ORDER_MAX || nb < 1 || nb > SIM_ARX_ORDER_MAX) {
        snprintf(err, err_len, "integrating ARX(%ld,%ld): na must be in 2..%d, nb in 1..%d",
                 (long)na, (long)nb, SIM_ARX_ORDER_MAX, SIM_ARX_ORDER_MAX);
        return -1;
    }
    if (seg == NULL || nseg < 1 || nseg > IDENT_SEGMENTS_MAX) {
        snprintf(err, err_len, "%ld segments: need 1..%d", (long)nseg, IDENT_SEGMENTS_MAX);
        return -1;
    }
    int32_t total = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        if (seg[s].n < 2) {
            snprintf(err, err_len, "%ld samples: too few for increments", (long)seg[s].n);
            return -1;
        }
        total += seg[s].n;
    }
    double *dy = malloc((size_t)total * sizeof *dy);
    if (dy == NULL) {
        snprintf(err, err_len, "out of memory for %ld samples", (long)total);
        return -1;
    }
    /* dy[k] = y[k] - y[k-1] for k >= 1 within each segment; each segment's fit runs on its
     * samples 1..n-1 (u aligned with them): no increment spans a gap. */
    ident_segment_t inc[IDENT_SEGMENTS_MAX];
    int32_t at = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        for (int32_t k = 1; k < seg[s].n; ++k) {
            dy[at + k] = seg[s].y[k] - seg[s].y[k - 1];
        }
        inc[s].u = seg[s].u + 1;
        inc[s].y = dy + at + 1;
        inc[s].n = seg[s].n - 1;
        inc[s].w = (seg[s].w != NULL) ? seg[s].w + 1 : NULL;
        at += seg[s].n;
    }
    ident_result_t f;
    const int rc = ident_arx_segments(inc, nseg, na - 1, nb, &f, err, err_len);
    free(dy);
    if (rc != 0) {
        return -1;
    }
    /* A = (1 - q^-1) A': a_i = a'_i - a'_{i-1}, a'_0 = 1, a'_na = 0. */
    double ap[SIM_ARX_ORDER_MAX + 1] = {1.0};
    for (int32_t i = 1; i < na; ++i) {
        ap[i] = f.model.a[i - 1];
    }
    ident_result_t res = f;
    res.model.na = na;
    /* std_err in the usual layout: a'1..a'_{na-1} in the a slots and 0 for the integrator (not
     * estimated), b1..b_nb from slot na on. */
    for (int32_t i = 0; i < IDENT_NP_MAX; ++i) {
        res.std_err[i] = 0.0;
    }
    for (int32_t i = 0; i < na - 1; ++i) {
        res.std_err[i] = f.std_err[i];
    }
    for (int32_t j = 0; j < nb && na + j < IDENT_NP_MAX; ++j) {
        res.std_err[na + j] = f.std_err[na - 1 + j];
    }
    for (int32_t i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
        res.model.a[i] = (i < na) ? (((i + 1 < na) ? ap[i + 1] : 0.0) - ap[i]) : 0.0;
    }
    *out = res;
    return 0;
}

int32_t ident_rows_within(const sim_model_t *m, const ident_segment_t *seg, int32_t nseg,
                          double limit_mm, double *keep)
{
    const int32_t k0 = ident_k0(m->na, m->nb);
    int32_t kept = 0, at = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        const double *u = seg[s].u;
        const double *y = seg[s].y;
        for (int32_t k = 0; k < seg[s].n; ++k) {
            const double w = (seg[s].w != NULL) ? seg[s].w[k] : 1.0;
            keep[at + k] = w;
            if (k <= k0) {
                continue; /* no row's target */
            }
            double pred = 0.0;
            for (int32_t i = 0; i < m->na; ++i) {
                pred -= m->a[i] * y[k - 1 - i];
            }
            for (int32_t j = 0; j < m->nb; ++j) {
                pred += m->b[j] * u[k - 1 - j];
            }
            if (!(fabs(y[k] - pred) <= limit_mm)) {
                keep[at + k] = 0.0;
            }
            kept += (keep[at + k] > 0.0) ? 1 : 0;
        }
        at += seg[s].n;
    }
    return kept;
}

static int ident_cmp_double(const void *pa, const void *pb)
{
    const double a = *(const double *)pa;
    const double b = *(const double *)pb;
    return (a > b) - (a < b);
}

/* 1.4826 x the median |one-step residual| of m over the rows of weight > 0 in seg (the rows the
 * caller's own weights allow), or NAN when there is none. */
static double ident_mad_sigma(const sim_model_t *m, const ident_segment_t *seg, int32_t nseg,
                              double *scratch)
{
    const int32_t k0 = ident_k0(m->na, m->nb);
    int32_t n = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        const double *u = seg[s].u;
        const double *y = seg[s].y;
        for (int32_t k = k0 + 1; k < seg[s].n; ++k) {
            if (seg[s].w != NULL && !(seg[s].w[k] > 0.0)) {
                continue;
            }
            double pred = 0.0;
            for (int32_t i = 0; i < m->na; ++i) {
                pred -= m->a[i] * y[k - 1 - i];
            }
            for (int32_t j = 0; j < m->nb; ++j) {
                pred += m->b[j] * u[k - 1 - j];
            }
            scratch[n++] = fabs(y[k] - pred);
        }
    }
    if (n == 0) {
        return NAN;
    }
    qsort(scratch, (size_t)n, sizeof *scratch, ident_cmp_double);
    const double med = (n % 2 != 0) ? scratch[n / 2] : 0.5 * (scratch[n / 2 - 1] + scratch[n / 2]);
    return 1.4826 * med;
}

int ident_arx_integrating_trimmed(const ident_segment_t *seg, int32_t nseg, int32_t na,
                                  int32_t nb, double cut, const double *start, double *keep,
                                  double *sigma_mm, ident_result_t *out, char *err,
                                  size_t err_len)
{
    if (!(cut >= 1.0)) {
        snprintf(err, err_len, "trimmed fit: cut %g below 1 (it would leave out the typical row)",
                 cut);
        return -1;
    }
    if (seg == NULL || nseg < 1 || nseg > IDENT_SEGMENTS_MAX) {
        snprintf(err, err_len, "%ld segments: need 1..%d", (long)nseg, IDENT_SEGMENTS_MAX);
        return -1;
    }
    int32_t total = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        total += (seg[s].n > 0) ? seg[s].n : 0;
    }
    /* w: the kept rows (the weights of the next fit), prev: those of the last one, scratch: the
     * residuals for the median. */
    double *buf = malloc((size_t)total * 3u * sizeof *buf);
    if (buf == NULL) {
        snprintf(err, err_len, "out of memory for %ld samples", (long)total);
        return -1;
    }
    double *w = buf;
    double *prev = buf + total;
    double *scratch = buf + 2 * total;
    ident_segment_t ws[IDENT_SEGMENTS_MAX];
    int32_t at = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        ws[s] = seg[s];
        ws[s].w = w + at;
        for (int32_t k = 0; k < seg[s].n; ++k) {
            const double base = (seg[s].w != NULL) ? seg[s].w[k] : 1.0;
            prev[at + k] = (start != NULL && !(start[at + k] > 0.0)) ? 0.0 : base;
        }
        at += seg[s].n;
    }
    /* The first fit: on every row (the segments' own weights), or on the start's rows. */
    ident_result_t f;
    memcpy(w, prev, (size_t)total * sizeof *w);
    if (ident_arx_integrating_segments((start != NULL) ? ws : seg, nseg, na, nb, &f, err,
                                       err_len) != 0) {
        free(buf);
        return -1;
    }
    double sigma = ident_mad_sigma(&f.model, seg, nseg, scratch);
    for (int32_t it = 0; it < IDENT_TRIM_ITER_MAX && isfinite(sigma); ++it) {
        (void)ident_rows_within(&f.model, seg, nseg, cut * sigma, w);
        if (memcmp(w, prev, (size_t)total * sizeof *w) == 0) {
            break; /* the same rows: f is their fit */
        }
        ident_result_t g;
        if (ident_arx_integrating_segments(ws, nseg, na, nb, &g, err, err_len) != 0) {
            break; /* too few rows left to refit: keep the last fit and its rows */
        }
        f = g;
        memcpy(prev, w, (size_t)total * sizeof *w);
        sigma = ident_mad_sigma(&f.model, seg, nseg, scratch);
    }
    if (keep != NULL) {
        memcpy(keep, prev, (size_t)total * sizeof *keep);
    }
    if (sigma_mm != NULL) {
        *sigma_mm = sigma;
    }
    free(buf);
    *out = f;
    return 0;
}

int ident_arx_integrating(const double *u, const double *y, int32_t n, int32_t na, int32_t nb,
                          ident_result_t *out, char *err, size_t err_len)
{
    const ident_segment_t one = {u, y, n, NULL};
    return ident_arx_integrating_segments(&one, 1, na, nb, out, err, err_len);
}

double ident_sim_nrmse(const sim_model_t *m, const double *u, const double *y, int32_t from,
                       int32_t to)
{
    if (m == NULL || !ident_order_ok(m->na, m->nb) || from < ident_k0(m->na, m->nb) ||
        to - from < 2) {
        return NAN;
    }
    const int32_t na = m->na;
    const int32_t nb = m->nb;
    /* hist[i]: the simulated y[k - i] (the measured one for k - i <= from). The model runs on
     * the absolute y it was fitted on: an ARX model has no constant term, so running it on
     * y - y[from] would change it by A(1) y[from] unless sum a = -1 exactly. The error is taken
     * as (y - y[from]) - (sim - y[from]), which is y - sim: the start point adds nothing. */
    double hist[SIM_ARX_ORDER_MAX];
    for (int32_t i = 0; i < na; ++i) {
        hist[i] = y[from - i];
    }
    double mean = 0.0;
    for (int32_t k = from; k < to; ++k) {
        mean += y[k];
    }
    mean /= (double)(to - from);
    double se = 0.0, sv = 0.0;
    for (int32_t k = from; k < to; ++k) {
        const double e = y[k] - hist[0]; /* 0 at k = from */
        se += e * e;
        sv += (y[k] - mean) * (y[k] - mean);
        if (k + 1 == to) {
            break;
        }
        double next = 0.0;
        for (int32_t i = 0; i < na; ++i) {
            next -= m->a[i] * hist[i];
        }
        for (int32_t j = 0; j < nb; ++j) {
            next += m->b[j] * u[k - j];
        }
        if (!isfinite(next) || fabs(next) > 1e150) {
            return INFINITY;
        }
        for (int32_t i = na - 1; i > 0; --i) {
            hist[i] = hist[i - 1];
        }
        hist[0] = next;
    }
    if (!(sv > 0.0)) {
        return NAN;
    }
    return sqrt(se / sv);
}

int ident_arx_select(const double *u, const double *y, int32_t n, int32_t na_max, int32_t nb_max,
                     double fit_fraction, ident_select_t *out, char *err, size_t err_len)
{
    if (!ident_order_ok(na_max, nb_max)) {
        snprintf(err, err_len, "largest order ARX(%ld,%ld): na and nb must be in 1..%d",
                 (long)na_max, (long)nb_max, SIM_ARX_ORDER_MAX);
        return -1;
    }
    if (!(fit_fraction > 0.0 && fit_fraction < 1.0)) {
        snprintf(err, err_len, "fit fraction %g is outside (0, 1)", fit_fraction);
        return -1;
    }
    const int32_t n_fit = (int32_t)floor(fit_fraction * (double)n);
    if (n_fit < 8 || n - n_fit < 8) {
        snprintf(err, err_len, "%ld samples split %ld + %ld: need at least 8 to fit and 8 to "
                               "validate", (long)n, (long)n_fit, (long)(n - n_fit));
        return -1;
    }
    ident_select_t res;
    memset(&res, 0, sizeof res);
    res.fit_samples = n_fit;
    res.chosen = -1;
    double best = INFINITY;
    char why[256];
    for (int32_t na = 1; na <= na_max; ++na) {
        for (int32_t nb = 1; nb <= nb_max; ++nb) {
            ident_candidate_t *c = &res.cand[res.count++];
            c->na = na;
            c->nb = nb;
            c->ok = 0;
            c->nrmse = NAN;
            ident_result_t f;
            if (ident_arx(u, y, n_fit, na, nb, &f, why, sizeof why) != 0) {
                continue;
            }
            c->model = f.model;
            c->nrmse = ident_sim_nrmse(&f.model, u, y, n_fit, n);
            c->ok = !isnan(c->nrmse);
            if (c->ok && c->nrmse < best) {
                best = c->nrmse;
            }
        }
    }
    if (!(best < INFINITY)) {
        snprintf(err, err_len, "no order up to ARX(%ld,%ld) could be fitted on %ld samples and "
                               "validated on %ld (last reason: %s)", (long)na_max, (long)nb_max,
                 (long)n_fit, (long)(n - n_fit), why);
        return -1;
    }
    /* Parsimony: the lowest na + nb within 2 % of the best; then the smaller NRMSE, then na. */
    for (int32_t i = 0; i < res.count; ++i) {
        const ident_candidate_t *c = &res.cand[i];
        if (!c->ok || !(c->nrmse <= best * (1.0 + IDENT_PARSIMONY_REL))) {
            continue;
        }
        if (res.chosen < 0) {
            res.chosen = i;
            continue;
        }
        const ident_candidate_t *b = &res.cand[res.chosen];
        const int32_t oc = c->na + c->nb;
        const int32_t ob = b->na + b->nb;
        if (oc < ob || (oc == ob && c->nrmse < b->nrmse)) {
            res.chosen = i; /* na-major order: an exact tie keeps the smaller na */
        }
    }
    const ident_candidate_t *ch = &res.cand[res.chosen];
    res.validation_nrmse = ch->nrmse;
    if (ident_arx(u, y, n, ch->na, ch->nb, &res.fit, why, sizeof why) != 0) {
        snprintf(err, err_len, "ARX(%ld,%ld) refit on all %ld samples: %s", (long)ch->na,
                 (long)ch->nb, (long)n, why);
        return -1;
    }
    *out = res;
    return 0;
}

/* p(x) for the monic cubic x^3 + c2 x^2 + c1 x + c0. */
static double ident_cubic(double c2, double c1, double c0, double x)
{
    return ((x + c2) * x + c1) * x + c0;
}

/* Roots of q2 x^2 + q1 x + q0 (q2 != 0) into re, im; returns 2. */
static int ident_quadratic(double q2, double q1, double q0, double *re, double *im)
{
    const double disc = q1 * q1 - 4.0 * q2 * q0;
    if (disc >= 0.0) {
        /* q = -(q1 + sign(q1) sqrt(disc)) / 2: roots q / q2 and q0 / q, no cancellation. */
        const double q = -0.5 * (q1 + ((q1 >= 0.0) ? sqrt(disc) : -sqrt(disc)));
        if (q == 0.0) { /* q1 = 0 and disc = 0: q0 = 0, a double root at 0 */
            re[0] = re[1] = 0.0;
        } else {
            re[0] = q / q2;
            re[1] = q0 / q;
        }
        im[0] = im[1] = 0.0;
    } else {
        re[0] = re[1] = -q1 / (2.0 * q2);
        im[0] = sqrt(-disc) / (2.0 * fabs(q2));
        im[1] = -im[0];
    }
    return 2;
}

int ident_model_zeros(const sim_model_t *m, double re[], double im[])
{
    if (m == NULL || !ident_order_ok(m->na, m->nb)) {
        return -1;
    }
    /* B(z) = b[0] z^{nb-1} + ... + b[nb-1]; drop leading zeros (zeros at infinity). */
    int32_t lead = 0;
    while (lead < m->nb && m->b[lead] == 0.0) {
        lead++;
    }
    const int32_t deg = m->nb - 1 - lead;
    if (deg <= 0) {
        return 0;
    }
    const double *c = &m->b[lead];
    if (deg == 1) {
        re[0] = -c[1] / c[0];
        im[0] = 0.0;
        return 1;
    }
    if (deg == 2) {
        return ident_quadratic(c[0], c[1], c[2], re, im);
    }
    /* deg 3: monic x^3 + c2 x^2 + c1 x + c0; its real root lies in [-R, R], R the Cauchy bound,
     * with p(-R) < 0 < p(R). Bisect to the last bit, polish with Newton, deflate. */
    const double c2 = c[1] / c[0], c1 = c[2] / c[0], c0 = c[3] / c[0];
    double bound = fabs(c2);
    bound = (fabs(c1) > bound) ? fabs(c1) : bound;
    bound = (fabs(c0) > bound) ? fabs(c0) : bound;
    double lo = -(1.0 + bound), hi = 1.0 + bound;
    for (int it = 0; it < 2200; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) {
            break;
        }
        if (ident_cubic(c2, c1, c0, mid) < 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    double x = 0.5 * (lo + hi);
    for (int it = 0; it < 3; ++it) {
        const double d = (3.0 * x + 2.0 * c2) * x + c1;
        if (d == 0.0) {
            break;
        }
        const double xn = x - ident_cubic(c2, c1, c0, x) / d;
        if (!(fabs(ident_cubic(c2, c1, c0, xn)) < fabs(ident_cubic(c2, c1, c0, x)))) {
            break;
        }
        x = xn;
    }
    re[0] = x;
    im[0] = 0.0;
    /* x^3 + c2 x^2 + c1 x + c0 = (x - r)(x^2 + q1 x + q0). */
    const double q1 = c2 + x;
    const double q0 = c1 + x * q1;
    return 1 + ident_quadratic(1.0, q1, q0, re + 1, im + 1);
}

void ident_excitation_init(ident_excitation_t *x, ident_excite_t kind, double amp_v, int32_t hold,
                           uint32_t seed, int32_t n, double ts_s)
{
    memset(x, 0, sizeof *x);
    x->kind = kind;
    x->amp_v = amp_v;
    x->hold = (hold > 0) ? hold : 1;
    x->lfsr = (seed & 0x1FFU) != 0U ? (seed & 0x1FFU) : 1U;
    x->left = 0;
    x->f0_hz = 0.2;
    x->f1_hz = 20.0;
    x->n = (n > 1) ? n : 2;
    x->ts_s = ts_s;
}

double ident_excitation_next(ident_excitation_t *x, int32_t k)
{
    if (x->kind == IDENT_CHIRP) {
        /* Phase of a linear sweep, in turns, evaluated with the project's sine. */
        const double t = (double)k * x->ts_s;
        const double dur = (double)x->n * x->ts_s;
        const double turns = x->f0_hz * t + 0.5 * (x->f1_hz - x->f0_hz) / dur * t * t;
        return x->amp_v * (double)fmath_sin_turns((float)(turns - floor(turns)));
    }
    if (x->left <= 0) {
        /* x^9 + x^5 + 1: period 511 bits. */
        const uint32_t bit = ((x->lfsr >> 8) ^ (x->lfsr >> 4)) & 1U;
        x->lfsr = ((x->lfsr << 1) | bit) & 0x1FFU;
        x->left = x->hold;
    }
    x->left -= 1;
    return ((x->lfsr & 1U) != 0U) ? x->amp_v : -x->amp_v;
}

int ident_log_plant(const char *plant_name, const ident_excitation_t *excitation, int32_t n,
                    double noise_sd, uint32_t seed, double *u, double *y)
{
    plant_t plant;
    if (sim_plant_open(plant_name, &plant) != 0) {
        return -1;
    }
    ident_excitation_t x = *excitation;
    uint64_t rng = (uint64_t)seed * 2654435761ULL + 0x9E3779B97F4A7C15ULL;
    /* Open loop: the velocity-mode axis integrates the command, so a zero-mean PRBS keeps
     * the travel a random walk of a few mm. */
    for (int32_t k = 0; k < n; ++k) {
        y[k] = plant.ops->measure_mm(plant.self);
        u[k] = ident_excitation_next(&x, k);
        double w = 0.0;
        if (noise_sd > 0.0) {
            /* Irwin-Hall: 12 uniforms from a 64-bit LCG, unit variance. */
            double acc = 0.0;
            for (int i = 0; i < 12; ++i) {
                rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
                acc += (double)(rng >> 11) * (1.0 / 9007199254740992.0);
            }
            w = noise_sd * (acc - 6.0);
        }
        plant.ops->step(plant.self, u[k], w);
    }
    return 0;
}

/* Strict number: the whole (trimmed) text must be one finite number. */
static int ident_number(const char *text, double *v)
{
    while (*text == ' ' || *text == '\t') {
        text++;
    }
    char *end = NULL;
    errno = 0;
    const double x = strtod(text, &end);
    if (end == text || errno != 0 || !isfinite(x)) {
        return -1;
    }
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n') {
        end++;
    }
    if (*end != '\0') {
        return -1;
    }
    *v = x;
    return 0;
}

int ident_read_line(FILE *f, char *buf, size_t len)
{
    /* fgets writes a NUL at buf[len - 1] only when the line fills the buffer (strlen cannot tell:
     * the line may hold a NUL byte, and its rest would then read as another line). */
    buf[len - 1] = 'x';
    if (fgets(buf, (int)len, f) == NULL) {
        return -1;
    }
    if (buf[len - 1] == '\0' && buf[len - 2] != '\n') {
        const int c = fgetc(f);
        if (c != EOF) {
            return -2;
        }
    }
    buf[strcspn(buf, "\r\n")] = '\0';
    return 0;
}

static int ident_blank(const char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    return *s == '\0' || *s == '#';
}

/* Keys of the model file: na, nb, a1..a4, b1..b4, ts_s. */
enum { IK_NA = 0, IK_NB = 1, IK_A1 = 2, IK_B1 = IK_A1 + SIM_ARX_ORDER_MAX,
       IK_TS = IK_B1 + SIM_ARX_ORDER_MAX, IK_COUNT };

static void ident_key_name(int idx, char *buf, size_t len)
{
    if (idx == IK_NA) {
        snprintf(buf, len, "na");
    } else if (idx == IK_NB) {
        snprintf(buf, len, "nb");
    } else if (idx < IK_B1) {
        snprintf(buf, len, "a%d", idx - IK_A1 + 1);
    } else if (idx < IK_TS) {
        snprintf(buf, len, "b%d", idx - IK_B1 + 1);
    } else {
        snprintf(buf, len, "ts_s");
    }
}

int ident_model_load_ts(const char *path, sim_model_t *model, double *ts_out, char *err,
                        size_t err_len)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    double v[IK_COUNT];
    int seen[IK_COUNT];
    long at[IK_COUNT]; /* line of each key */
    for (int i = 0; i < IK_COUNT; ++i) {
        v[i] = 0.0;
        seen[i] = 0;
        at[i] = 0;
    }
    char line[IDENT_LINE_MAX];
    long lineno = 0;
    int rc = 0;
    int g;
    while (rc == 0 && (g = ident_read_line(f, line, sizeof line)) != -1) {
        lineno++;
        if (g == -2) {
            snprintf(err, err_len, "%s:%ld: line longer than %d characters", path, lineno,
                     IDENT_LINE_MAX - 2);
            rc = -1;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        if (ident_blank(line)) {
            continue;
        }
        char *eq = strchr(line, '=');
        if (eq == NULL) {
            snprintf(err, err_len, "%s:%ld: expected 'key = value', got '%s'", path, lineno, line);
            rc = -1;
            break;
        }
        *eq = '\0';
        char *key = line;
        while (*key == ' ' || *key == '\t') {
            key++;
        }
        size_t kl = strlen(key);
        while (kl > 0 && (key[kl - 1] == ' ' || key[kl - 1] == '\t')) {
            key[--kl] = '\0';
        }
        int idx = -1;
        for (int i = 0; i < IK_COUNT; ++i) {
            char name[8];
            ident_key_name(i, name, sizeof name);
            if (strcmp(key, name) == 0) {
                idx = i;
            }
        }
        if (idx < 0) {
            snprintf(err, err_len, "%s:%ld: unknown key '%s' (want na, nb, a1..a%d, b1..b%d, "
                                   "ts_s)", path, lineno, key, SIM_ARX_ORDER_MAX,
                     SIM_ARX_ORDER_MAX);
            rc = -1;
        } else if (seen[idx]) {
            snprintf(err, err_len, "%s:%ld: key '%s' given twice", path, lineno, key);
            rc = -1;
        } else if (ident_number(eq + 1, &v[idx]) != 0) {
            snprintf(err, err_len, "%s:%ld: value of '%s' is not a finite number: '%s'", path,
                     lineno, key, eq + 1);
            rc = -1;
        } else if ((idx == IK_NA || idx == IK_NB) &&
                   !(v[idx] >= 1.0 && v[idx] <= (double)SIM_ARX_ORDER_MAX &&
                     v[idx] == floor(v[idx]))) {
            snprintf(err, err_len, "%s:%ld: %s = %g: the order must be an integer in 1..%d",
                     path, lineno, key, v[idx], SIM_ARX_ORDER_MAX);
            rc = -1;
        } else if (idx == IK_TS && !(v[idx] > 0.0)) {
            snprintf(err, err_len, "%s:%ld: ts_s = %g: the sampling period must be > 0", path,
                     lineno, v[idx]);
            rc = -1;
        } else {
            seen[idx] = 1;
            at[idx] = lineno;
        }
    }
    fclose(f);
    if (rc != 0) {
        return -1;
    }
    const int32_t na = seen[IK_NA] ? (int32_t)v[IK_NA] : 2;
    const int32_t nb = seen[IK_NB] ? (int32_t)v[IK_NB] : 2;
    /* A coefficient past the order is an error at its line (na may come after it). */
    for (int i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
        const int ka = IK_A1 + i, kb = IK_B1 + i;
        if (i >= na && seen[ka]) {
            snprintf(err, err_len, "%s:%ld: a%d is beyond the order: the file is ARX(%ld,%ld)%s",
                     path, at[ka], i + 1, (long)na, (long)nb,
                     seen[IK_NA] ? "" : " (no na: 2)");
            return -1;
        }
        if (i >= nb && seen[kb]) {
            snprintf(err, err_len, "%s:%ld: b%d is beyond the order: the file is ARX(%ld,%ld)%s",
                     path, at[kb], i + 1, (long)na, (long)nb,
                     seen[IK_NB] ? "" : " (no nb: 2)");
            return -1;
        }
    }
    for (int i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
        if (i < na && !seen[IK_A1 + i]) {
            snprintf(err, err_len, "%s: missing a%d (the file is ARX(%ld,%ld))", path, i + 1,
                     (long)na, (long)nb);
            return -1;
        }
    }
    for (int i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
        if (i < nb && !seen[IK_B1 + i]) {
            snprintf(err, err_len, "%s: missing b%d (the file is ARX(%ld,%ld))", path, i + 1,
                     (long)na, (long)nb);
            return -1;
        }
    }
    if (!(fabs(v[IK_B1]) > 1e-6)) {
        snprintf(err, err_len, "%s: b1 = %g: the law divides by b1", path, v[IK_B1]);
        return -1;
    }
    sim_model_t m;
    memset(&m, 0, sizeof m);
    m.na = na;
    m.nb = nb;
    for (int i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
        m.a[i] = (i < na) ? v[IK_A1 + i] : 0.0;
        m.b[i] = (i < nb) ? v[IK_B1 + i] : 0.0;
    }
    *model = m;
    if (ts_out != NULL) {
        *ts_out = seen[IK_TS] ? v[IK_TS] : 0.0;
    }
    return 0;
}

int ident_model_load(const char *path, sim_model_t *model, char *err, size_t err_len)
{
    sim_model_t m;
    double ts = 0.0;
    if (ident_model_load_ts(path, &m, &ts, err, err_len) != 0) {
        return -1;
    }
    if (ts != 0.0 && fabs(ts - PLANT_PAPER_TS_S) > 1e-9) {
        snprintf(err, err_len, "%s: ts_s = %g, but the simulation runs at %g s", path, ts,
                 PLANT_PAPER_TS_S);
        return -1;
    }
    *model = m;
    return 0;
}

int ident_model_save(const char *path, const ident_result_t *fit, double ts_s,
                     const char *source, char *err, size_t err_len)
{
    const sim_model_t *m = &fit->model;
    if (!ident_order_ok(m->na, m->nb)) {
        snprintf(err, err_len, "%s: ARX(%ld,%ld) is not a model order 1..%d", path, (long)m->na,
                 (long)m->nb, SIM_ARX_ORDER_MAX);
        return -1;
    }
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot write: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "# ARX(%ld,%ld): y[k+1] + a1 y[k] + ... + a%ld y[k+1-%ld] = b1 u[k] + ... + "
               "b%ld u[k+1-%ld]  (y mm, u V)\n",
            (long)m->na, (long)m->nb, (long)m->na, (long)m->na, (long)m->nb, (long)m->nb);
    fprintf(f, "# identified by servo_sim identify from %s: %ld rows, residual RMS %.3g mm, "
               "R^2 of the increment %.6f\n",
            source, (long)fit->rows, fit->residual_rms_mm, fit->r2_increment);
    fprintf(f, "na = %ld\nnb = %ld\n", (long)m->na, (long)m->nb);
    for (int32_t i = 0; i < m->na; ++i) {
        fprintf(f, "a%ld = %.9g\n", (long)(i + 1), m->a[i]);
    }
    for (int32_t j = 0; j < m->nb; ++j) {
        fprintf(f, "b%ld = %.9g\n", (long)(j + 1), m->b[j]);
    }
    if (ts_s > 0.0) {
        fprintf(f, "ts_s = %.9g\n", ts_s);
    }
    if (fclose(f) != 0) {
        snprintf(err, err_len, "%s: write failed", path);
        return -1;
    }
    return 0;
}

/* Split line at commas in place; returns the field count (at most max). */
static int ident_split(char *line, char **fields, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        fields[n++] = p;
        char *c = strchr(p, ',');
        if (c == NULL) {
            break;
        }
        *c = '\0';
        p = c + 1;
    }
    return n;
}

static char *ident_trim(char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) {
        s[--n] = '\0';
    }
    return s;
}

#define IDENT_FIELDS_MAX 64

int ident_csv_load(const char *path, double **u_out, double **y_out, int32_t *n_out, char *err,
                   size_t err_len)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    char line[IDENT_LINE_MAX];
    char *fields[IDENT_FIELDS_MAX];
    long lineno = 0;
    int ncols = 0, iu = -1, iy = -1;
    int rc = 0;
    size_t cap = 4096, n = 0;
    double *u = malloc(cap * sizeof *u);
    double *y = malloc(cap * sizeof *y);
    int g;
    if (u == NULL || y == NULL) {
        snprintf(err, err_len, "%s: out of memory", path);
        rc = -1;
    }
    while (rc == 0 && (g = ident_read_line(f, line, sizeof line)) != -1) {
        lineno++;
        if (g == -2) {
            snprintf(err, err_len, "%s:%ld: line longer than %d characters", path, lineno,
                     IDENT_LINE_MAX - 2);
            rc = -1;
            break;
        }
        if (ident_blank(line)) {
            continue;
        }
        const int nf = ident_split(line, fields, IDENT_FIELDS_MAX);
        if (ncols == 0) {
            for (int i = 0; i < nf; ++i) {
                const char *name = ident_trim(fields[i]);
                if (strcmp(name, "u") == 0 || strcmp(name, "u_v") == 0) {
                    iu = i;
                } else if (strcmp(name, "y") == 0 || strcmp(name, "y_mm") == 0) {
                    iy = i;
                }
            }
            if (iu < 0 || iy < 0) {
                snprintf(err, err_len, "%s:%ld: header needs columns 'u' and 'y' (or 'y_mm')",
                         path, lineno);
                rc = -1;
            }
            ncols = nf;
            continue;
        }
        if (nf != ncols) {
            snprintf(err, err_len, "%s:%ld: %d fields, the header has %d", path, lineno, nf,
                     ncols);
            rc = -1;
            break;
        }
        double uv, yv;
        if (ident_number(fields[iu], &uv) != 0) {
            snprintf(err, err_len, "%s:%ld: u is not a finite number: '%s'", path, lineno,
                     fields[iu]);
            rc = -1;
            break;
        }
        if (ident_number(fields[iy], &yv) != 0) {
            snprintf(err, err_len, "%s:%ld: y is not a finite number: '%s'", path, lineno,
                     fields[iy]);
            rc = -1;
            break;
        }
        if (n == cap) {
            cap *= 2;
            double *nu = realloc(u, cap * sizeof *nu);
            if (nu != NULL) {
                u = nu;
            }
            double *ny = realloc(y, cap * sizeof *ny);
            if (ny != NULL) {
                y = ny;
            }
            if (nu == NULL || ny == NULL || n >= (size_t)INT32_MAX - 1) {
                snprintf(err, err_len, "%s:%ld: out of memory", path, lineno);
                rc = -1;
                break;
            }
        }
        u[n] = uv;
        y[n] = yv;
        n++;
    }
    fclose(f);
    if (rc == 0 && ncols == 0) {
        snprintf(err, err_len, "%s:%ld: no header line", path, lineno);
        rc = -1;
    }
    if (rc == 0 && n < 8) {
        snprintf(err, err_len, "%s:%ld: %zu data lines: need at least 8", path, lineno, n);
        rc = -1;
    }
    if (rc != 0) {
        free(u);
        free(y);
        return -1;
    }
    *u_out = u;
    *y_out = y;
    *n_out = (int32_t)n;
    return 0;
}
