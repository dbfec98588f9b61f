/* SPDX-License-Identifier: MIT */
#include "servo/smrc_pp.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "servo/fmath.h"

/* |b1 + r1| below this is not invertible in float without amplifying noise into u. */
#define SMRC_PP_GAIN_MIN 1.0e-6f

/* Every coefficient finite, and zero past the order it belongs to (a value there would be
 * silently ignored: refused instead). */
static servo_err_t smrc_pp_check_coefs(const float *v, int32_t used, int32_t len)
{
    for (int32_t i = 0; i < len; ++i) {
        if (!fmath_is_finite(v[i])) {
            return SERVO_E_NOT_FINITE;
        }
        if (i >= used && v[i] != 0.0f) {
            return SERVO_E_RANGE;
        }
    }
    return SERVO_OK;
}

/* One lag's surface: S on na_s + 1 terms with s0 = 1, R on nb terms, b1 + r1 invertible. */
static servo_err_t smrc_pp_check_surface(const smrc_pp_surface_t *sf, int32_t s_terms, int32_t nb,
                                         float b1)
{
    servo_err_t err = smrc_pp_check_coefs(sf->s, s_terms, SMRC_PP_HIST);
    if (err == SERVO_OK) {
        err = smrc_pp_check_coefs(sf->r, nb, SMRC_PP_ORDER_MAX);
    }
    if (err != SERVO_OK) {
        return err;
    }
    if (sf->s[0] != 1.0f) {
        return SERVO_E_RANGE;
    }
    const float g = b1 + sf->r[0];
    if (!(fabsf(g) > SMRC_PP_GAIN_MIN) || !fmath_is_finite(1.0f / g)) {
        return SERVO_E_CB_ZERO;
    }
    return SERVO_OK;
}

servo_err_t smrc_pp_validate(const smrc_pp_config_t *cfg, int32_t max_period)
{
    if (cfg == NULL) {
        return SERVO_E_NULL;
    }
    if (cfg->na < 1 || cfg->na > SMRC_PP_ORDER_MAX || cfg->nb < 1 || cfg->nb > SMRC_PP_ORDER_MAX) {
        return SERVO_E_NX_RANGE;
    }
    servo_err_t err = smrc_pp_check_coefs(cfg->a, cfg->na, SMRC_PP_ORDER_MAX);
    if (err == SERVO_OK) {
        err = smrc_pp_check_coefs(cfg->b, cfg->nb, SMRC_PP_ORDER_MAX);
    }
    if (err != SERVO_OK) {
        return err;
    }
    err = smrc_gains_validate(&cfg->gains, max_period);
    if (err != SERVO_OK) {
        return err;
    }
    /* Lag N reads y[k+1-N]: N >= 2 (smrc_period_min_n already asks more of a filtered read). */
    if (cfg->gains.period_n == 1 && cfg->gains.q_filter != (int32_t)SMRC_Q_OFF) {
        return SERVO_E_N_RANGE;
    }
    err = smrc_pp_check_surface(&cfg->lag1, cfg->na + 1, cfg->nb, cfg->b[0]);
    if (err == SERVO_OK && cfg->gains.period_n > 1) {
        err = smrc_pp_check_surface(&cfg->lagn, cfg->na, cfg->nb, cfg->b[0]);
    }
    return err;
}

int32_t smrc_pp_max_period(int32_t storage_floats)
{
    const int32_t n = storage_floats / 2 - 1;
    return (n < SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX) ? n : (SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX);
}

static int32_t smrc_pp_ring_length(const smrc_pp_config_t *cfg)
{
    int32_t min_n = 1;
    int32_t extra = 0;
    (void)smrc_period_check(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp, &min_n,
                            &extra); /* checked */
    return cfg->gains.period_n + 1 + extra;
}

static void smrc_pp_lag_derive(smrc_pp_lag_t *l, const smrc_pp_surface_t *sf, const float *a,
                               const float *b)
{
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX; ++i) {
        l->se[i] = sf->s[i + 1];
        l->sr[i] = sf->r[i];
    }
    l->ka0 = -a[0];
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX - 1; ++i) {
        l->ke[i] = sf->s[i + 2];
        l->ka[i] = -a[i + 1];
        l->kd[i] = sf->r[i + 1] + b[i + 1];
    }
    l->inv_g = 1.0f / (b[0] + sf->r[0]);
}

static void smrc_pp_derive(smrc_pp_t *st, const smrc_pp_config_t *cfg, bool new_read)
{
    st->cfg = *cfg;
    smrc_pp_lag_derive(&st->l1, &cfg->lag1, cfg->a, cfg->b);
    if (cfg->gains.period_n > 1) {
        smrc_pp_lag_derive(&st->ln, &cfg->lagn, cfg->a, cfg->b);
    } else {
        st->ln = st->l1;
    }
    st->one_minus_rho = 1.0f - cfg->gains.law.rho;
    st->dstar_lag1 = (cfg->gains.period_n == 1) ? cfg->gains.dstar : 0.0f;
    if (new_read) {
        (void)smrc_period_make(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp,
                               &st->per); /* checked */
    }
    /* Lag N after a full ring recorded since the mark and SMRC_PP_HIST more ticks, so every
     * d_N value the step reads was taken against that period. */
    st->fresh_lag_n = (cfg->gains.period_n > 1) ? (smrc_pp_ring_length(cfg) + SMRC_PP_HIST) : INT32_MAX;
}

servo_err_t smrc_pp_init(smrc_pp_t *st, const smrc_pp_config_t *cfg, float *storage,
                         int32_t storage_floats)
{
    if (st == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    servo_err_t err = smrc_pp_validate(cfg, smrc_pp_max_period(storage_floats));
    if (err != SERVO_OK) {
        return err;
    }
    delay_line_t hist;
    err = delay_line_init(&hist, storage, storage_floats, 2, smrc_pp_ring_length(cfg));
    if (err != SERVO_OK) {
        return err;
    }
    st->hist = hist;
    smrc_pp_derive(st, cfg, true);
    smrc_pp_reset(st);
    return SERVO_OK;
}

servo_err_t smrc_pp_configure(smrc_pp_t *st, const smrc_pp_config_t *cfg)
{
    if (st == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = smrc_pp_validate(cfg, smrc_pp_max_period(st->hist.capacity));
    if (err != SERVO_OK) {
        return err;
    }
    /* The short rings hold differences of this model's orders and this period's read. */
    const bool changed = (smrc_gains_same_period(&cfg->gains, &st->cfg.gains) == 0) ||
                         cfg->na != st->cfg.na || cfg->nb != st->cfg.nb;
    const bool new_read = (smrc_gains_same_period(&cfg->gains, &st->cfg.gains) == 0);
    smrc_pp_derive(st, cfg, new_read);
    if (changed) {
        /* Cannot fail: capacity was checked through max_period. */
        (void)delay_line_init(&st->hist, st->hist.buf, st->hist.capacity, 2,
                              smrc_pp_ring_length(cfg));
        smrc_pp_reset(st);
    }
    return SERVO_OK;
}

void smrc_pp_reset(smrc_pp_t *st)
{
    delay_line_reset(&st->hist);
    st->fresh = 0;
    st->sh = 0;
    for (int32_t i = 0; i < 2 * SMRC_PP_HIST; ++i) {
        st->past[i].e = 0.0f;
        st->past[i].d1y = 0.0f;
        st->past[i].d1u = 0.0f;
        st->past[i].dny = 0.0f;
        st->past[i].dnu = 0.0f;
    }
    st->y_last = 0.0f;
    st->u_last = 0.0f;
    st->reads_valid = 0;
    st->py_k_n = 0.0f;
    st->pu_k_n = 0.0f;
    smrc_tick_reset(&st->tick);
}

void smrc_pp_mark(smrc_pp_t *st)
{
    st->fresh = 0;
}

/* The (y, u) sample `delay` ticks back (1 .. length; the caller knows the ring holds it). */
static inline const float *smrc_pp_slot(const delay_line_t *h, int32_t delay)
{
    int32_t idx = h->head - delay;
    if (idx < 0) {
        idx += h->length;
    }
    const int32_t offset = 2 * idx;
    return &h->buf[offset];
}

/* (P v)[delay0 ..]: sum_j h_j v[k - (delay0 + j)] of component comp (0: y, 1: u); the ring is
 * full. */
static float smrc_pp_read_filtered(const smrc_pp_t *st, int32_t delay0, int32_t comp)
{
    const float *buf = st->hist.buf;
    const int32_t len = st->hist.length;
    int32_t idx = st->hist.head - delay0;
    if (idx < 0) {
        idx += len;
    }
    float acc = 0.0f;
    for (int32_t j = 0; j < st->per.taps; ++j) {
        acc += st->per.h[j] * buf[(2 * idx) + comp];
        idx = (idx > 0) ? (idx - 1) : (len - 1); /* one tick further back */
    }
    return acc;
}

/* The period reads at delay N (y and u) and, when base != NULL, (P y)[k+1-N]. */
static inline void smrc_pp_reads_n(const smrc_pp_t *st, float *py, float *pu, float *base)
{
    const int32_t n = st->cfg.gains.period_n;
    if (st->per.identity != 0) {
        const float *v = smrc_pp_slot(&st->hist, n);
        *py = v[0];
        *pu = v[1];
        if (base != NULL) {
            *base = smrc_pp_slot(&st->hist, n - 1)[0];
        }
    } else {
        const int32_t d0 = n - st->per.lead;
        *py = smrc_pp_read_filtered(st, d0, 0);
        *pu = smrc_pp_read_filtered(st, d0, 1);
        if (base != NULL) {
            *base = smrc_pp_read_filtered(st, d0 - 1, 0);
        }
    }
}

/*
 * The step. Every sum runs over SMRC_PP_ORDER_MAX (+ 1) terms: the coefficients past the model's
 * orders are 0 (smrc_pp_validate) and the short rings hold finite values, so the padded terms add
 * exact zeros, and the loops have constant trip counts (unrolled, no per-order branches).
 */
servo_err_t smrc_pp_compute(smrc_pp_t *st, float y, float r, float r_next, float *u_req)
{
    const smrc_pp_config_t *c = &st->cfg;
    const float e = y - r;
    const bool lag_n = (st->fresh >= st->fresh_lag_n);
    const smrc_pp_lag_t *l = lag_n ? &st->ln : &st->l1;
    /* The short history, one field each, SMRC_PP_PAST_STRIDE floats from one tick to the one
     * before (age i at [i * stride]). */
    const smrc_pp_past_t *ph = &st->past[st->sh];
    const float *dyh = lag_n ? &ph->dny : &ph->d1y;
    const float *duh = lag_n ? &ph->dnu : &ph->d1u;
    const float *eh = &ph->e;
    int32_t es = SMRC_PP_PAST_STRIDE;
    float e_rest[SMRC_PP_HIST];
    float base = y;     /* (P y)[k+1-L] */
    float u_old = 0.0f; /* (P u)[k-L] */
    float dy0 = 0.0f;   /* d_L y[k] */
    float py = 0.0f;
    float pu = 0.0f;
    if (lag_n) {
        smrc_pp_reads_n(st, &py, &pu, &base);
        u_old = pu;
        dy0 = y - py;
    } else if (st->hist.count >= 1) {
        u_old = st->u_last;
        dy0 = y - st->y_last;
    } else {
        /* Nothing recorded: at rest before the first sample (e[k-i] = e[k], differences 0). */
        for (int32_t i = 0; i < SMRC_PP_HIST; ++i) {
            e_rest[i] = e;
        }
        eh = e_rest;
        es = 1;
    }
    /* s_L[k] = S e[k] + R d u[k-1..k-4] (S(0) = 1), written out: constant trip counts */
    const int32_t ds = SMRC_PP_PAST_STRIDE;
    const int32_t ds2 = 2 * ds;
    const int32_t ds3 = 3 * ds;
    const int32_t es2 = 2 * es;
    const int32_t es3 = 3 * es;
    const float e0 = eh[0];
    const float e1 = eh[es];
    const float e2 = eh[es2];
    const float e3 = eh[es3];
    const float u0 = duh[0];
    const float u1 = duh[ds];
    const float u2 = duh[ds2];
    const float s = ((e + (l->se[0] * e0)) + ((l->se[1] * e1) + (l->se[2] * e2))) +
                    (((l->se[3] * e3) + (l->sr[0] * u0)) +
                     ((l->sr[1] * u1) + ((l->sr[2] * u2) + (l->sr[3] * duh[ds3]))));
    /* s[k+1] with d u[k] = 0, the model's d y[k+1] folded into the coefficients (smrc_pp_lag_t) */
    const float k_rest = (((base - r_next) + (l->ka0 * dy0)) + (l->se[0] * e)) +
                         (((l->ke[0] * e0) + (l->ke[1] * e1)) + ((l->ke[2] * e2) +
                          (l->ka[0] * dyh[0]))) +
                         (((l->ka[1] * dyh[ds]) + (l->ka[2] * dyh[ds2])) +
                          ((l->kd[0] * u0) + ((l->kd[1] * u1) + (l->kd[2] * u2))));
    const float dstar = lag_n ? c->gains.dstar : st->dstar_lag1;
    const float den = fabsf(s) + c->gains.law.delta;
    const float sw = (den > 0.0f) ? (c->gains.law.eps * (s / den)) : 0.0f;
    const float target = (st->one_minus_rho * s - sw) - dstar;
    const float u = u_old + l->inv_g * (target - k_rest);
    if (!(fabsf(u) <= FMATH_FLT_MAX)) { /* NaN or Inf anywhere reaches u (s, e, base) */
        return SERVO_E_NOT_FINITE;
    }
    st->reads_valid = lag_n ? 1 : 0;
    st->py_k_n = py;
    st->pu_k_n = pu;
    smrc_tick_computed(&st->tick, s, lag_n ? c->gains.period_n : 1, target, u);
    *u_req = u;
    return SERVO_OK;
}


void smrc_pp_record(smrc_pp_t *st, float y, float r, float u_applied)
{
    const float e = y - r;
    const int32_t count = st->hist.count;
    float y1 = st->y_last;
    float u1 = st->u_last;
    if (count < 1) {
        y1 = y; /* at rest before the first sample */
        u1 = 0.0f;
        for (int32_t i = 0; i < 2 * SMRC_PP_HIST; ++i) {
            st->past[i].e = e;
        }
    }
    float dny = 0.0f;
    float dnu = 0.0f;
    if (st->cfg.gains.period_n > 1 && count >= st->hist.length) {
        float py = st->py_k_n;
        float pu = st->pu_k_n;
        if (st->reads_valid == 0) {
            smrc_pp_reads_n(st, &py, &pu, NULL);
        }
        dny = y - py;
        dnu = u_applied - pu;
    }
    const int32_t h = (st->sh > 0) ? (st->sh - 1) : (SMRC_PP_HIST - 1);
    st->sh = h;
    const smrc_pp_past_t p = {e, y - y1, u_applied - u1, dny, dnu};
    st->past[h] = p;
    st->past[h + SMRC_PP_HIST] = p;
    st->y_last = y;
    st->u_last = u_applied;
    delay_line_push2(&st->hist, y, u_applied);
    const int32_t sat = st->hist.length + SMRC_PP_HIST;
    st->fresh = (st->fresh < sat) ? (st->fresh + 1) : sat;
    st->reads_valid = 0;
    smrc_tick_recorded(&st->tick, u_applied);
}

int32_t smrc_pp_history(const smrc_pp_t *st)
{
    return delay_line_count(&st->hist);
}
