/* SPDX-License-Identifier: MIT */
/* The fit, validation and design of a commissioning capture: see sim/commission_fit.h. */
#include "sim/commission_fit.h"

#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "servo/app/servo_derive.h"
#include "servo/servo_err.h"
#include "servo/smc_bounds.h"
#include "sim/ident_order.h"

/* Every order starts its free run at this sample of a segment (ident_sim_nrmse's from >= k0 of
 * the largest model), so all candidates are scored on the same samples. */
#define CF_FROM (SIM_ARX_ORDER_MAX - 1)

const char *commission_status_name(int32_t status)
{
    switch (status) {
    case COMMISSION_FIT_OK:
        return "ok";
    case COMMISSION_FIT_E_SHORT:
        return "short";
    case COMMISSION_FIT_E_NO_MOTION:
        return "no-motion";
    case COMMISSION_FIT_E_VALIDATION:
        return "validation";
    case COMMISSION_FIT_E_DIRECTION:
        return "direction";
    case COMMISSION_FIT_E_DESIGN:
        return "design";
    default:
        return "args";
    }
}

/* Everything the fit uses, from the data and the options. */
typedef struct {
    double ts_s, cmd_limit_v, enc_mm_per_count;
    int32_t gain_sign, na_max, nb_max;
    double nrmse_max, rho, delta_mm;
} cf_cfg_t;

void commission_fit_defaults(commission_fit_opts_t *opts)
{
    servo_params_t p;
    params_defaults(&p);
    memset(opts, 0, sizeof *opts);
    opts->na_max = SIM_ARX_ORDER_MAX;
    opts->nb_max = SIM_ARX_ORDER_MAX;
    opts->nrmse_max = COMMISSION_NRMSE_MAX_DEFAULT;
    opts->rho = params_file_float_decimal(p.rho); /* 0.8, not (double)0.8f */
    opts->delta_mm = params_file_float_decimal(p.delta_mm);
}

void commission_fit_free(commission_fit_t *fit)
{
    (void)fit; /* nothing on the heap */
}

static int32_t cf_refuse(commission_fit_t *out, int32_t status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(out->reason, sizeof out->reason, fmt, ap);
    va_end(ap);
    out->status = status;
    out->chosen = -1;
    out->nadmissible = 0;
    return status;
}

/* The rate in whole Hz of ts_s, or 0 when 1 / ts_s is not one (the drive's rate is an integer). */
static int32_t cf_rate_hz(double ts_s)
{
    if (!(ts_s > 0.0) || !isfinite(ts_s)) {
        return 0;
    }
    const double r = 1.0 / ts_s;
    const double whole = floor(r + 0.5);
    return (whole >= 1.0 && whole <= 40000.0 && fabs(r - whole) <= 1e-6 * r) ? (int32_t)whole : 0;
}

/* Velocity gain B(1) / A'(1) per second, A = (1 - q^-1) A' (A'(1) = sum of a'_i, a'_i =
 * a_i + a'_{i-1}). */
static double cf_gain(const sim_model_t *m, double ts_s)
{
    double ap = 1.0, sum_ap = 1.0;
    for (int32_t i = 0; i + 1 < m->na; ++i) {
        ap = m->a[i] + ap;
        sum_ap += ap;
    }
    double b1 = 0.0;
    for (int32_t j = 0; j < m->nb; ++j) {
        b1 += m->b[j];
    }
    return b1 / (sum_ap * ts_s);
}

/* The velocity model of an integrating ARX model: A'(q) dy = B(q) u, A = (1 - q^-1) A'. */
static sim_model_t cf_velocity_model(const sim_model_t *m)
{
    sim_model_t v;
    memset(&v, 0, sizeof v);
    v.na = m->na - 1;
    v.nb = m->nb;
    double ap = 1.0;
    for (int32_t i = 0; i < v.na; ++i) {
        ap = m->a[i] + ap;
        v.a[i] = ap;
    }
    for (int32_t j = 0; j < m->nb; ++j) {
        v.b[j] = m->b[j];
    }
    return v;
}

/* Free run of m over [from, to) (ident_sim_nrmse's, started from the measured data) restarted
 * from the measured data after every sample of weight 0 in w (NULL: none), the error and the
 * variance about the mean summed over the samples of weight > 0 into *se, *sv. Returns the
 * number of samples scored, or -1 when the simulation diverges. */
static int32_t cf_free_run(const sim_model_t *m, const double *u, const double *y,
                           const double *w, int32_t from, int32_t to, double *se, double *sv)
{
    const int32_t na = m->na;
    double hist[SIM_ARX_ORDER_MAX];
    for (int32_t i = 0; i < na; ++i) {
        hist[i] = y[from - i];
    }
    double mean = 0.0;
    int32_t cnt = 0;
    for (int32_t k = from; k < to; ++k) {
        if (w == NULL || w[k] > 0.0) {
            mean += y[k];
            cnt++;
        }
    }
    mean = (cnt > 0) ? mean / (double)cnt : 0.0;
    *se = 0.0;
    *sv = 0.0;
    for (int32_t k = from; k < to; ++k) {
        if (w == NULL || w[k] > 0.0) {
            const double e = y[k] - hist[0];
            *se += e * e;
            *sv += (y[k] - mean) * (y[k] - mean);
        }
        if (k + 1 == to) {
            break;
        }
        double next = 0.0;
        for (int32_t i = 0; i < na; ++i) {
            next -= m->a[i] * hist[i];
        }
        for (int32_t j = 0; j < m->nb; ++j) {
            next += m->b[j] * u[k - j];
        }
        if (!isfinite(next) || fabs(next) > 1e150) {
            return -1;
        }
        for (int32_t i = na - 1; i > 0; --i) {
            hist[i] = hist[i - 1];
        }
        hist[0] = next;
        if (w != NULL && !(w[k + 1] > 0.0)) {
            /* a row no linear model explains: start again from what was measured */
            for (int32_t i = 0; i < na; ++i) {
                hist[i] = y[k + 1 - i];
            }
        }
    }
    return cnt;
}

/* Validation NRMSE of m on [from, to) of one segment: cf_free_run's, NAN when fewer than 2
 * samples are scored or they have no variance, +INFINITY when the simulation diverges. */
static double cf_nrmse(const sim_model_t *m, const ident_segment_t *sg, int32_t from, int32_t to)
{
    if (from < ((m->na > m->nb) ? m->na : m->nb) - 1 || to - from < 2) {
        return NAN;
    }
    double se, sv;
    const int32_t cnt = cf_free_run(m, sg->u, sg->y, sg->w, from, to, &se, &sv);
    if (cnt < 0) {
        return INFINITY;
    }
    return (cnt >= 2 && sv > 0.0) ? sqrt(se / sv) : NAN;
}

/* Free-run NRMSE pooled over segments: sqrt(sum e^2 / sum (y - mean)^2), each segment's sums
 * about its own mean (cf_free_run). */
static double cf_pooled_nrmse(const sim_model_t *m, const ident_segment_t *seg, int32_t nseg)
{
    double se = 0.0, sv = 0.0;
    for (int32_t s = 0; s < nseg; ++s) {
        if (seg[s].n - CF_FROM < 2) {
            continue;
        }
        double e, v;
        const int32_t cnt = cf_free_run(m, seg[s].u, seg[s].y, seg[s].w, CF_FROM, seg[s].n, &e, &v);
        if (cnt < 0) {
            return INFINITY;
        }
        if (cnt >= 2 && v > 0.0) { /* else y constant over this segment: nothing to explain */
            se += e;
            sv += v;
        }
    }
    return (sv > 0.0) ? sqrt(se / sv) : NAN;
}

/* One-step residual statistics of m over every segment's rows of weight > 0. */
static void cf_residual(const sim_model_t *m, const ident_segment_t *seg, int32_t nseg,
                        commission_candidate_t *c)
{
    const int32_t k0 = ((m->na > m->nb) ? m->na : m->nb) - 1;
    double s2 = 0.0, wmin = INFINITY, wmax = -INFINITY, d1 = 0.0;
    int32_t rows = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        const double *u = seg[s].u;
        const double *y = seg[s].y;
        double prev = NAN;
        for (int32_t k = k0; k + 1 < seg[s].n; ++k) {
            double pred = 0.0;
            for (int32_t i = 0; i < m->na; ++i) {
                pred -= m->a[i] * y[k - i];
            }
            for (int32_t j = 0; j < m->nb; ++j) {
                pred += m->b[j] * u[k - j];
            }
            const double w = y[k + 1] - pred;
            if (seg[s].w != NULL && !(seg[s].w[k + 1] > 0.0)) {
                prev = NAN; /* a row left out: no lag-1 difference across it */
                continue;
            }
            s2 += w * w;
            wmin = fmin(wmin, w);
            wmax = fmax(wmax, w);
            if (!isnan(prev)) {
                d1 = fmax(d1, fabs(w - prev)); /* lag 1 inside the segment only */
            }
            prev = w;
            ++rows;
        }
    }
    c->resid_rms_mm = (rows > 0) ? sqrt(s2 / (double)rows) : NAN;
    c->big_delta1_mm = d1;
    c->big_delta_mm = (rows > 0) ? wmax - wmin : NAN;
    c->eps_mm = NAN;
    c->qsm_mm = NAN;
    c->qsm1_mm = NAN;
}

/* eps of the smallest Delta_QSM of the tracking law, and both bands at it. */
static void cf_bounds(const cf_cfg_t *cfg, commission_candidate_t *c)
{
    smc_tune_t t;
    if (smc_bounds_tune_eps((float)cfg->rho, (float)cfg->delta_mm, (float)c->big_delta_mm, &t) !=
        SERVO_OK) {
        return;
    }
    c->eps_mm = (double)t.eps;
    c->qsm_mm = (double)t.qsm;
    const reaching_law_t law = {(float)cfg->rho, t.eps, (float)cfg->delta_mm};
    smc_bounds_t b;
    if (smc_bounds_compute(&law, (float)c->big_delta1_mm, &b) == SERVO_OK) {
        c->qsm1_mm = (double)b.qsm;
    }
}

static int32_t cf_param_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, name) == 0) {
            return i;
        }
    }
    return -1;
}

/* The drive's parameter set of fitted candidate c into c->params / c->set (c->nparams = 0 when
 * refused: the reason in err, the drive's servo_err_t in *code). */
static int cf_params(commission_candidate_t *c, const cf_cfg_t *cfg, char *err, size_t err_len,
                     servo_err_t *code)
{
    *code = SERVO_E_RANGE;
    c->nparams = 0;
    const int32_t rate = cf_rate_hz(cfg->ts_s);
    if (rate == 0) {
        snprintf(err, err_len, "ts_s = %g s is not a whole number of Hz in 1..40000 (the drive's "
                               "ctrl_rate_hz)", cfg->ts_s);
        return -1;
    }
    const sim_model_t *m = &c->model;
    servo_params_t p;
    params_defaults(&p);
    float *const a[4] = {&p.a1, &p.a2, &p.a3, &p.a4};
    float *const b[4] = {&p.b1, &p.b2, &p.b3, &p.b4};
    p.model_na = m->na;
    p.model_nb = m->nb;
    for (int32_t i = 0; i < 4; ++i) {
        *a[i] = (i < m->na) ? (float)m->a[i] : 0.0f;
        *b[i] = (i < m->nb) ? (float)m->b[i] : 0.0f;
    }
    p.law_form = 0;
    p.sliding_pole_hz = 0.0f;
    p.q_filter = 0;
    p.rho = (float)cfg->rho;
    p.delta_mm = (float)cfg->delta_mm;
    p.eps_mm = (float)c->eps_mm;
    p.big_delta_mm = (float)c->big_delta_mm;
    p.big_delta1_mm = (float)c->big_delta1_mm;
    p.cmd_limit_v = (float)cfg->cmd_limit_v;
    p.enc_mm_per_count = (float)cfg->enc_mm_per_count;
    p.ctrl_rate_hz = rate;
    servo_err_t e = params_check(&p);
    *code = e;
    if (e != SERVO_OK) {
        snprintf(err, err_len, "the drive's parameter check refuses ARX(%ld,%ld)'s set: %s",
                 (long)m->na, (long)m->nb, servo_err_name(e));
        return -1;
    }
    e = servo_derive_check(&p, rate);
    *code = e;
    if (e != SERVO_OK) {
        snprintf(err, err_len, "the drive's design refuses ARX(%ld,%ld) at %ld Hz: %s",
                 (long)m->na, (long)m->nb, (long)rate, servo_err_name(e));
        return -1;
    }
    /* The order a host sends them in: the orders first (a coefficient past the old order would
     * be refused), then the model, the law, the bounds, the drive. */
    static const char *const names[] = {
        "model_na", "model_nb", "a1", "a2", "a3", "a4", "b1", "b2", "b3", "b4",
        "law_form", "sliding_pole_hz", "q_filter", "rho", "delta_mm", "eps_mm",
        "big_delta_mm", "big_delta1_mm", "cmd_limit_v", "enc_mm_per_count", "ctrl_rate_hz"};
    int32_t n = 0;
    for (size_t i = 0; i < sizeof names / sizeof names[0]; ++i) {
        const int32_t idx = cf_param_index(names[i]);
        params_value_t v;
        if (idx < 0 || params_get(&p, idx, &v) != SERVO_OK || n >= COMMISSION_PARAMS_MAX) {
            snprintf(err, err_len, "the firmware has no parameter '%s'", names[i]);
            return -1;
        }
        c->params[n].name = params_desc(idx)->name;
        c->params[n].value = (v.type == PARAMS_FLOAT) ? (double)v.f : (double)v.i;
        n++;
    }
    c->nparams = n;
    c->set = p;
    *code = SERVO_OK;
    return 0;
}

/* Preference key of an admissible candidate: tier 0 clean within IDENT_ORDER_SPREAD of the best
 * clean NRMSE (then na + nb, NRMSE), tier 1 other clean (NRMSE), tier 2 widened / slow (NRMSE). */
static int cf_before(const commission_fit_t *f, const int32_t *tier, int32_t i, int32_t j)
{
    if (tier[i] != tier[j]) {
        return tier[i] < tier[j];
    }
    const commission_candidate_t *a = &f->cand[i];
    const commission_candidate_t *b = &f->cand[j];
    if (tier[i] == 0 && a->na + a->nb != b->na + b->nb) {
        return a->na + a->nb < b->na + b->nb;
    }
    if (a->val_nrmse != b->val_nrmse) {
        return a->val_nrmse < b->val_nrmse;
    }
    return i < j;
}

/* The rows a linear model explains: the trimmed fit (ident_arx_integrating_trimmed) of every
 * candidate order, each started from every row and from the best rows found so far (the
 * iteration finds the nearest fixed point: from every row, a richer order can settle on rows
 * that a limited step and its sequel fit together), the one of the smallest robust scale
 * winning. keep[] receives its rows (weights), *sigma_mm its scale, *m its model; tmp[] is
 * scratch of the same size. Returns 0, or -1 when no order could be fitted. */
static int cf_linear_rows(const ident_segment_t *seg, int32_t nseg, const cf_cfg_t *cfg,
                          double *keep, double *tmp, double *sigma_mm, sim_model_t *m)
{
    double best = INFINITY;
    int32_t total = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        total += seg[s].n;
    }
    for (int32_t na = 2; na <= cfg->na_max; ++na) {
        for (int32_t nb = 1; nb <= cfg->nb_max; ++nb) {
            for (int from_best = 0; from_best < 2; ++from_best) {
                if (from_best && !isfinite(best)) {
                    continue;
                }
                ident_result_t r;
                double sig = NAN;
                char why[256];
                if (ident_arx_integrating_trimmed(seg, nseg, na, nb, IDENT_TRIM_CUT_DEFAULT,
                                                  from_best ? keep : NULL, tmp, &sig, &r, why,
                                                  sizeof why) == 0 &&
                    sig < best) {
                    best = sig;
                    memcpy(keep, tmp, (size_t)total * sizeof *keep);
                    *m = r.model;
                }
            }
        }
    }
    *sigma_mm = best;
    return isfinite(best) ? 0 : -1;
}

static int32_t cf_run(const commission_data_t *data, const commission_fit_opts_t *opts,
                      commission_fit_t *out)
{
    memset(out, 0, sizeof *out);
    out->chosen = -1;
    if (data == NULL || opts == NULL) {
        return cf_refuse(out, COMMISSION_FIT_E_ARGS, "no data or no options");
    }
    servo_params_t defaults;
    params_defaults(&defaults);
    cf_cfg_t cfgv;
    cfgv.ts_s = data->ts_s;
    cfgv.cmd_limit_v = (data->cmd_limit_v > 0.0) ? data->cmd_limit_v : (double)defaults.cmd_limit_v;
    cfgv.enc_mm_per_count =
        (data->enc_mm_per_count > 0.0) ? data->enc_mm_per_count : (double)defaults.enc_mm_per_count;
    cfgv.gain_sign = data->gain_sign;
    cfgv.na_max = opts->na_max;
    cfgv.nb_max = opts->nb_max;
    cfgv.nrmse_max = opts->nrmse_max;
    cfgv.rho = opts->rho;
    cfgv.delta_mm = opts->delta_mm;
    const cf_cfg_t *cfg = &cfgv;
    const commission_segment_t *seg = data->seg;
    const int32_t nseg = data->nseg;
    out->ts_s = cfg->ts_s;
    out->nrmse_max = cfg->nrmse_max;
    out->rho = cfg->rho;
    out->delta_mm = cfg->delta_mm;
    out->segments = nseg;
    if (!(cfg->ts_s > 0.0) || !isfinite(cfg->ts_s) || cfg->na_max < 2 ||
        cfg->na_max > SIM_ARX_ORDER_MAX || cfg->nb_max < 1 || cfg->nb_max > SIM_ARX_ORDER_MAX ||
        (cfg->gain_sign != 1 && cfg->gain_sign != -1) || !(cfg->nrmse_max > 0.0) ||
        !(cfg->rho > 0.0 && cfg->rho < 1.0) || !(cfg->delta_mm > 0.0)) {
        return cf_refuse(out, COMMISSION_FIT_E_ARGS,
                         "bad configuration: need ts_s > 0, na_max in 2..%d, nb_max in 1..%d, "
                         "gain_sign +-1, nrmse_max > 0, 0 < rho < 1, delta > 0",
                         SIM_ARX_ORDER_MAX, SIM_ARX_ORDER_MAX);
    }
    if (nseg < 1 || nseg > COMMISSION_SEGMENTS_MAX) {
        return cf_refuse(out, COMMISSION_FIT_E_ARGS, "%ld segments: need 1..%d", (long)nseg,
                         COMMISSION_SEGMENTS_MAX);
    }
    ident_segment_t all[COMMISSION_SEGMENTS_MAX];
    double ymin = INFINITY, ymax = -INFINITY;
    int32_t changed = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        if (seg[s].n < 2 || seg[s].u_v == NULL || seg[s].y_mm == NULL) {
            return cf_refuse(out, COMMISSION_FIT_E_ARGS, "segment %ld: %ld samples (need 2 at least)",
                             (long)s, (long)seg[s].n);
        }
        for (int32_t k = 0; k < seg[s].n; ++k) {
            if (!isfinite(seg[s].u_v[k]) || !isfinite(seg[s].y_mm[k])) {
                return cf_refuse(out, COMMISSION_FIT_E_ARGS, "segment %ld sample %ld is not finite",
                                 (long)s, (long)k);
            }
            ymin = fmin(ymin, seg[s].y_mm[k]);
            ymax = fmax(ymax, seg[s].y_mm[k]);
            changed |= (seg[s].u_v[k] != seg[0].u_v[0]);
        }
        all[s].u = seg[s].u_v;
        all[s].y = seg[s].y_mm;
        all[s].n = seg[s].n;
        all[s].w = NULL;
        out->samples += seg[s].n;
    }
    /* Held out: the last segment, or the last quarter of a single one. */
    const int32_t nfit_seg = (nseg > 1) ? nseg - 1 : 1;
    ident_segment_t fitseg[COMMISSION_SEGMENTS_MAX];
    memcpy(fitseg, all, sizeof(ident_segment_t) * (size_t)nfit_seg);
    if (nseg == 1) {
        fitseg[0].n = (int32_t)floor(0.75 * (double)seg[0].n);
    }
    out->val_samples = (nseg > 1) ? seg[nseg - 1].n : seg[0].n - fitseg[0].n;
    out->fit_samples = out->samples - out->val_samples;
    out->range_counts = (ymax - ymin) / cfg->enc_mm_per_count;
    if (out->samples < COMMISSION_SAMPLES_MIN || out->val_samples < COMMISSION_VALIDATE_MIN) {
        return cf_refuse(out, COMMISSION_FIT_E_SHORT,
                         "capture too short: %ld samples, %ld of them held out for validation "
                         "(need %d and %d)", (long)out->samples, (long)out->val_samples,
                         COMMISSION_SAMPLES_MIN, COMMISSION_VALIDATE_MIN);
    }
    if (!(out->range_counts >= COMMISSION_MOVE_COUNTS_MIN) || !changed) {
        return cf_refuse(out, COMMISSION_FIT_E_NO_MOTION,
                         "the axis did not move: amplifier off or encoder frozen (position range "
                         "%.3g counts, command %s)", out->range_counts,
                         changed ? "changed" : "constant");
    }
    const int32_t rate = cf_rate_hz(cfg->ts_s);
    /* The increments dy[k] = y[k] - y[k-1] of each segment, aligned with u[k] (the velocity
     * model's data; none spans a gap). */
    double *dy = malloc((size_t)out->samples * sizeof *dy);
    if (dy == NULL) {
        return cf_refuse(out, COMMISSION_FIT_E_ARGS, "out of memory for %ld samples",
                         (long)out->samples);
    }
    ident_segment_t inc[COMMISSION_SEGMENTS_MAX];
    int32_t at = 0;
    for (int32_t s = 0; s < nseg; ++s) {
        for (int32_t k = 1; k < seg[s].n; ++k) {
            dy[at + k] = seg[s].y_mm[k] - seg[s].y_mm[k - 1];
        }
        inc[s].u = seg[s].u_v + 1;
        inc[s].y = dy + at + 1;
        inc[s].n = seg[s].n - 1;
        inc[s].w = NULL;
        at += seg[s].n;
    }
    ident_segment_t incfit[COMMISSION_SEGMENTS_MAX];
    memcpy(incfit, inc, sizeof(ident_segment_t) * (size_t)nfit_seg);
    if (nseg == 1) {
        incfit[0].n = fitseg[0].n - 1;
    }
    /* The rows a linear model explains (the file comment, "Rows"): cf_linear_rows on the fitted
     * data, the held-out rows classified by its model's residual at the same limit (they never
     * enter a fit); the same on all the data for the refit and the bounds. Every candidate is
     * then fitted, validated and bounded on those rows; without them (no order could be
     * trimmed) on every row, as least squares does. */
    double *keep = malloc((size_t)out->samples * 3u * sizeof *keep);
    if (keep == NULL) {
        free(dy);
        return cf_refuse(out, COMMISSION_FIT_E_ARGS, "out of memory for %ld samples",
                         (long)out->samples);
    }
    double *keep_fit = keep;
    double *keep_all = keep + out->samples;
    double *scratch = keep + 2 * out->samples;
    out->trim_sigma_mm = NAN;
    out->linear_samples = out->samples;
    {
        sim_model_t lin;
        double sig = NAN;
        if (cf_linear_rows(fitseg, nfit_seg, cfg, keep_fit, scratch, &sig, &lin) == 0) {
            (void)ident_rows_within(&lin, all, nseg, IDENT_TRIM_CUT_DEFAULT * sig, keep_all);
            const int32_t held_from = out->fit_samples; /* the held-out samples come last */
            memcpy(keep_fit + held_from, keep_all + held_from,
                   (size_t)(out->samples - held_from) * sizeof *keep);
            if (cf_linear_rows(all, nseg, cfg, keep_all, scratch, &out->trim_sigma_mm, &lin) == 0) {
                int32_t off = 0, kept = 0;
                for (int32_t s = 0; s < nseg; ++s) {
                    if (s < nfit_seg) {
                        fitseg[s].w = keep_fit + off;
                        incfit[s].w = keep_fit + off + 1;
                    }
                    inc[s].w = keep_fit + off + 1;
                    all[s].w = keep_all + off;
                    off += seg[s].n;
                }
                for (int32_t k = 0; k < out->samples; ++k) {
                    kept += (keep_all[k] > 0.0) ? 1 : 0;
                }
                out->linear_samples = kept;
            } else {
                out->trim_sigma_mm = NAN;
            }
        }
    }
    /* Every candidate: fit without the held-out data, validate on it, refit on all of it. */
    ident_select_t sel;
    memset(&sel, 0, sizeof sel);
    sel.chosen = -1;
    double best = INFINITY;
    for (int32_t na = 2; na <= cfg->na_max; ++na) {
        for (int32_t nb = 1; nb <= cfg->nb_max; ++nb) {
            commission_candidate_t *c = &out->cand[out->count];
            c->na = na;
            c->nb = nb;
            c->fit_nrmse = NAN;
            c->val_nrmse = NAN;
            c->gain_mm_per_v_s = NAN;
            c->eps_mm = c->qsm_mm = c->qsm1_mm = NAN;
            c->verdict = IDENT_DESIGN_NOT_FIT;
            char why[256];
            ident_result_t fh, fa;
            if (ident_arx_integrating_segments(fitseg, nfit_seg, na, nb, &fh, why, sizeof why) == 0 &&
                ident_arx_integrating_segments(all, nseg, na, nb, &fa, why, sizeof why) == 0) {
                /* Validated on the velocity (see the header: the position's free run integrates
                 * the unmodelled friction of a held axis whatever the order). */
                const sim_model_t vm = cf_velocity_model(&fh.model);
                const ident_segment_t *hv = &inc[nseg - 1];
                c->val_nrmse = (nseg > 1) ? cf_nrmse(&vm, hv, CF_FROM, hv->n)
                                          : cf_nrmse(&vm, &inc[0], incfit[0].n, inc[0].n);
                c->fit_nrmse = cf_pooled_nrmse(&vm, incfit, nfit_seg);
                c->model = fa.model;
                c->ok = !isnan(c->val_nrmse);
                c->gain_mm_per_v_s = cf_gain(&fa.model, cfg->ts_s);
                cf_residual(&fa.model, all, nseg, c);
                cf_bounds(cfg, c);
            }
            ident_candidate_t *ic = &sel.cand[sel.count];
            ic->na = na;
            ic->nb = nb;
            ic->ok = c->ok;
            ic->nrmse = c->val_nrmse;
            ic->model = c->model;
            if (c->ok && c->val_nrmse < best) {
                best = c->val_nrmse;
                sel.chosen = sel.count;
            }
            sel.count++;
            out->count++;
        }
    }
    free(dy);
    free(keep);
    /* The design step's verdict on each (the model that goes to the drive), then the drive's own
     * checks of the parameter set. */
    ident_order_t ord;
    (void)ident_order_judge(&sel, cfg->ts_s, &ord);
    for (int32_t i = 0; i < out->count; ++i) {
        commission_candidate_t *c = &out->cand[i];
        c->verdict = ord.verdict[i];
        c->reason = ord.reason[i];
        if (c->ok && rate > 0) {
            char why[256];
            servo_err_t code;
            c->drive_ok = (cf_params(c, cfg, why, sizeof why, &code) == 0);
            if (!c->drive_ok && c->reason == 0) {
                c->reason = (int32_t)code; /* params_check's or servo_derive_check's */
            }
        }
    }
    if (!(best <= cfg->nrmse_max)) {
        return cf_refuse(out, COMMISSION_FIT_E_VALIDATION,
                         "model fails validation (NRMSE %.3g on held-out data; at most %.3g "
                         "accepted)", best, cfg->nrmse_max);
    }
    int32_t right_sign = 0;
    double wrong_gain = NAN;
    for (int32_t i = 0; i < out->count; ++i) {
        const commission_candidate_t *c = &out->cand[i];
        if (c->ok && c->val_nrmse <= cfg->nrmse_max) {
            if (c->gain_mm_per_v_s * (double)cfg->gain_sign > 0.0) {
                right_sign++;
            } else if (isnan(wrong_gain)) {
                wrong_gain = c->gain_mm_per_v_s;
            }
        }
    }
    if (right_sign == 0) {
        return cf_refuse(out, COMMISSION_FIT_E_DIRECTION,
                         "encoder or motor direction reversed: a positive command moves the "
                         "count %s (static gain %.4g mm/s per V), the drive expects %s",
                         (wrong_gain > 0.0) ? "up" : "down", wrong_gain,
                         (cfg->gain_sign > 0) ? "up" : "down");
    }
    ident_select_t clean = sel;
    int32_t tier[COMMISSION_CANDIDATES_MAX];
    double best_clean = INFINITY;
    int32_t first_valid = -1;
    for (int32_t i = 0; i < out->count; ++i) {
        commission_candidate_t *c = &out->cand[i];
        const int validated = c->ok && c->val_nrmse <= cfg->nrmse_max &&
                              c->gain_mm_per_v_s * (double)cfg->gain_sign > 0.0;
        if (validated && (first_valid < 0 || c->val_nrmse < out->cand[first_valid].val_nrmse)) {
            first_valid = i;
        }
        const int accepted = c->verdict == IDENT_DESIGN_CLEAN ||
                             c->verdict == IDENT_DESIGN_WIDENED || c->verdict == IDENT_DESIGN_SLOW;
        c->admissible = validated && accepted && c->drive_ok;
        clean.cand[i].ok = c->admissible && c->verdict == IDENT_DESIGN_CLEAN;
        if (clean.cand[i].ok) {
            best_clean = fmin(best_clean, c->val_nrmse);
        }
    }
    for (int32_t i = 0; i < out->count; ++i) {
        const commission_candidate_t *c = &out->cand[i];
        tier[i] = (c->verdict != IDENT_DESIGN_CLEAN)                    ? 2
                  : (c->val_nrmse <= IDENT_ORDER_SPREAD * best_clean) ? 0
                                                                        : 1;
        if (c->admissible) {
            /* insertion into the preference list */
            int32_t pos = out->nadmissible++;
            while (pos > 0 && cf_before(out, tier, i, out->order[pos - 1])) {
                out->order[pos] = out->order[pos - 1];
                --pos;
            }
            out->order[pos] = i;
        }
    }
    if (out->nadmissible == 0) {
        const commission_candidate_t *c = &out->cand[first_valid];
        char what[256];
        if (c->verdict == IDENT_DESIGN_NO_ZERO) {
            snprintf(what, sizeof what, "no sampling zero (nb = 1)");
        } else if (c->verdict == IDENT_DESIGN_REFUSED) {
            snprintf(what, sizeof what, "the design step refuses it: %s",
                     servo_err_name((servo_err_t)c->reason));
        } else {
            commission_candidate_t tmp = *c;
            char why[256];
            servo_err_t code;
            if (cf_params(&tmp, cfg, why, sizeof why, &code) != 0) {
                snprintf(what, sizeof what, "%s", why);
            } else {
                snprintf(what, sizeof what, "design verdict %s",
                         ident_design_verdict_name(c->verdict));
            }
        }
        return cf_refuse(out, COMMISSION_FIT_E_DESIGN,
                         "no candidate the design accepts: the best validated, ARX(%ld,%ld) "
                         "(NRMSE %.3g): %s", (long)c->na, (long)c->nb, c->val_nrmse, what);
    }
    /* ident_order's rule on the clean admissible ones; it is the list's first by construction. */
    clean.chosen = -1;
    ident_order_t ord2;
    const int32_t pick = ident_order_judge(&clean, cfg->ts_s, &ord2);
    if (pick >= 0 && out->order[0] != pick) {
        for (int32_t k = 0; k < out->nadmissible; ++k) {
            if (out->order[k] == pick) {
                memmove(&out->order[1], &out->order[0], sizeof(int32_t) * (size_t)k);
                out->order[0] = pick;
                break;
            }
        }
    }
    out->chosen = out->order[0];
    for (int32_t k = 0; k < out->nadmissible; ++k) {
        out->admissible[k] = out->cand[out->order[k]];
    }
    out->status = COMMISSION_FIT_OK;
    out->reason[0] = '\0';
    return COMMISSION_FIT_OK;
}

int commission_fit(const commission_data_t *data, const commission_fit_opts_t *opts,
                   commission_fit_t *out, char *why, size_t why_len)
{
    const int32_t rc = cf_run(data, opts, out);
    if (why != NULL && why_len > 0) {
        snprintf(why, why_len, "%s", out->reason);
    }
    return (int)rc;
}

/* ---- JSON ------------------------------------------------------------------------------- */

static void cf_num(FILE *f, double x)
{
    if (isfinite(x)) {
        fprintf(f, "%.9g", x);
    } else {
        fputs("null", f);
    }
}

static void cf_key(FILE *f, int *first, const char *key)
{
    fprintf(f, "%s\"%s\": ", *first ? "" : ", ", key);
    *first = 0;
}

static void cf_kv(FILE *f, int *first, const char *key, double x)
{
    cf_key(f, first, key);
    cf_num(f, x);
}

static void cf_ks(FILE *f, int *first, const char *key, const char *s)
{
    cf_key(f, first, key);
    fputc('"', f);
    for (; *s != '\0'; ++s) {
        if (*s == '"' || *s == '\\') {
            fputc('\\', f);
        }
        fputc(*s, f);
    }
    fputc('"', f);
}

static void cf_karr(FILE *f, int *first, const char *key, const double *a, int32_t n)
{
    cf_key(f, first, key);
    fputc('[', f);
    for (int32_t i = 0; i < n; ++i) {
        fputs((i > 0) ? ", " : "", f);
        cf_num(f, a[i]);
    }
    fputc(']', f);
}

void commission_fit_json(FILE *f, const commission_fit_t *fit)
{
    int first = 1;
    fputc('{', f);
    cf_ks(f, &first, "status", commission_status_name(fit->status));
    cf_ks(f, &first, "reason", fit->reason);
    cf_kv(f, &first, "segments", (double)fit->segments);
    cf_kv(f, &first, "samples", (double)fit->samples);
    cf_kv(f, &first, "fit_samples", (double)fit->fit_samples);
    cf_kv(f, &first, "validation_samples", (double)fit->val_samples);
    cf_kv(f, &first, "range_counts", fit->range_counts);
    cf_kv(f, &first, "linear_samples", (double)fit->linear_samples);
    cf_kv(f, &first, "trim_sigma_mm", fit->trim_sigma_mm);
    cf_kv(f, &first, "ts_s", fit->ts_s);
    cf_kv(f, &first, "nrmse_max", fit->nrmse_max);
    cf_kv(f, &first, "rho", fit->rho);
    cf_kv(f, &first, "delta_mm", fit->delta_mm);
    cf_key(f, &first, "candidates");
    fputc('[', f);
    for (int32_t i = 0; i < fit->count; ++i) {
        const commission_candidate_t *c = &fit->cand[i];
        int cf = 1;
        fputs((i > 0) ? ", {" : "{", f);
        cf_kv(f, &cf, "na", (double)c->na);
        cf_kv(f, &cf, "nb", (double)c->nb);
        cf_kv(f, &cf, "fit_nrmse", c->fit_nrmse);
        cf_kv(f, &cf, "validation_nrmse", c->val_nrmse);
        cf_kv(f, &cf, "gain_mm_s_per_v", c->gain_mm_per_v_s);
        cf_ks(f, &cf, "design", ident_design_verdict_name(c->verdict));
        if (c->reason != 0) {
            cf_kv(f, &cf, "reason_code", (double)c->reason);
        }
        cf_kv(f, &cf, "drive_ok", (double)c->drive_ok);
        cf_kv(f, &cf, "admissible", (double)c->admissible);
        cf_kv(f, &cf, "residual_rms_mm", c->resid_rms_mm);
        cf_kv(f, &cf, "Delta1_mm", c->big_delta1_mm);
        cf_kv(f, &cf, "Delta_mm", c->big_delta_mm);
        cf_kv(f, &cf, "eps_mm", c->eps_mm);
        cf_kv(f, &cf, "QSM_mm", c->qsm_mm);
        cf_kv(f, &cf, "QSM1_mm", c->qsm1_mm);
        fputc('}', f);
    }
    fputc(']', f);
    cf_key(f, &first, "chosen");
    if (fit->chosen >= 0) {
        const commission_candidate_t *c = &fit->cand[fit->chosen];
        fprintf(f, "[%ld, %ld]", (long)c->na, (long)c->nb);
    } else {
        fputs("null", f);
    }
    cf_key(f, &first, "admissible");
    fputc('[', f);
    for (int32_t k = 0; k < fit->nadmissible; ++k) {
        const commission_candidate_t *c = &fit->admissible[k];
        fprintf(f, "%s[%ld, %ld]", (k > 0) ? ", " : "", (long)c->na, (long)c->nb);
    }
    fputc(']', f);
    if (fit->chosen >= 0) {
        const commission_candidate_t *c = &fit->cand[fit->chosen];
        cf_karr(f, &first, "a", c->model.a, c->model.na);
        cf_karr(f, &first, "b", c->model.b, c->model.nb);
        cf_key(f, &first, "params");
        if (c->nparams > 0) {
            fputc('{', f);
            int pf = 1;
            for (int32_t j = 0; j < c->nparams; ++j) {
                cf_kv(f, &pf, c->params[j].name, c->params[j].value);
            }
            fputc('}', f);
        } else {
            fputs("null", f);
        }
    }
    fputc('}', f);
}
