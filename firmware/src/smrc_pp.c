/* SPDX-License-Identifier: MIT */
#include "servo/smrc_pp.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "servo/fmath.h"
#include "servo/servo_config.h"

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

/* The sums' term counts: max(na, nb) (at least 2) of d y and d u, and of e the surface's
 * s_1 .. s_te (te_used: na at lag 1, na - 1 at lag N), at least terms - 1. */
static void smrc_pp_lag_terms(smrc_pp_lag_t *l, const smrc_pp_config_t *cfg, int32_t te_used)
{
    int32_t terms = (cfg->na > cfg->nb) ? cfg->na : cfg->nb;
    terms = (terms > 2) ? terms : 2;
    /* te = terms - 1 when te_used allows it, else terms: kernel 2 (terms - 2) + (te - terms + 1). */
    l->kernel = (2 * (terms - 2)) + ((te_used < terms) ? 0 : 1);
}

static void smrc_pp_derive(smrc_pp_t *st, const smrc_pp_config_t *cfg, bool new_read)
{
    st->cfg = *cfg;
    smrc_pp_lag_derive(&st->l1, &cfg->lag1, cfg->a, cfg->b);
    smrc_pp_lag_terms(&st->l1, cfg, cfg->na);
    st->l1.lag = 1;
    st->l1.dstar = (cfg->gains.period_n == 1) ? cfg->gains.dstar : 0.0f;
    if (cfg->gains.period_n > 1) {
        smrc_pp_lag_derive(&st->ln, &cfg->lagn, cfg->a, cfg->b);
        smrc_pp_lag_terms(&st->ln, cfg, cfg->na - 1);
        st->ln.lag = cfg->gains.period_n;
        st->ln.dstar = cfg->gains.dstar;
    } else {
        st->ln = st->l1;
    }
    st->one_minus_rho = 1.0f - cfg->gains.law.rho;
    if (new_read) {
        (void)smrc_period_make(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp,
                               &st->per); /* checked */
    }
    /* Lag N after a full ring recorded since the mark and SMRC_PP_HIST more ticks, so every
     * d_N value the step reads was taken against that period. */
    st->fresh_lag_n = (cfg->gains.period_n > 1) ? (smrc_pp_ring_length(cfg) + SMRC_PP_HIST) : INT32_MAX;
    st->fresh_sat = smrc_pp_ring_length(cfg) + SMRC_PP_HIST;
    /* d_N recorded from a full ring since the mark on (smrc_pp_record); never for N = 1 */
    st->fresh_dn = (cfg->gains.period_n > 1) ? smrc_pp_ring_length(cfg) : INT32_MAX;
    st->pk_ok = 0; /* the read may have changed */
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
    /* past: written whole by the first record (nothing reads it before: compute_first) */
    st->y_last = 0.0f;
    st->u_last = 0.0f;
    st->py_k_n = 0.0f;
    st->pu_k_n = 0.0f;
    st->pk_ok = 0;
    smrc_tick_reset(&st->tick);
}

void smrc_pp_mark(smrc_pp_t *st)
{
    st->fresh = 0;
    st->pk_ok = 0;
}

void smrc_pp_seed(smrc_pp_t *dst, const smrc_pp_t *src)
{
    (void)delay_line_seed2(&dst->hist, &src->hist); /* as smrc_arx_seed's ring */
    /* The short history's lag-1 fields of the ages a step reads (0 .. SMRC_PP_ORDER_MAX - 1:
     * smrc_pp_sums), into both copies of dst from its slot 0 on (sh 0; src's window from its sh
     * is contiguous). The oldest slot (age SMRC_PP_ORDER_MAX) is not read before the next record
     * overwrites it. */
    const int32_t copy = SMRC_PP_HIST * SMRC_PP_PAST_STRIDE;
    const int32_t read = SMRC_PP_ORDER_MAX * SMRC_PP_PAST_STRIDE;
    const float *ps = &src->past[src->sh];
    for (int32_t i = 0; i < read; i += SMRC_PP_PAST_STRIDE) {
        const float *pt = &ps[i];
        const float e = pt[SMRC_PP_PAST_E]; /* each read once: dst's stores could alias */
        const float d1y = pt[SMRC_PP_PAST_D1Y];
        const float d1u = pt[SMRC_PP_PAST_D1U];
        float *pd = &dst->past[i];
        float *pd2 = &pd[copy];
        pd[SMRC_PP_PAST_E] = e;
        pd[SMRC_PP_PAST_D1Y] = d1y;
        pd[SMRC_PP_PAST_D1U] = d1u;
        pd2[SMRC_PP_PAST_E] = e;
        pd2[SMRC_PP_PAST_D1Y] = d1y;
        pd2[SMRC_PP_PAST_D1U] = d1u;
    }
    dst->sh = 0;
    dst->y_last = src->y_last;
    dst->u_last = src->u_last;
    dst->py_k_n = 0.0f;
    dst->pu_k_n = 0.0f;
    dst->pk_ok = 0;
    dst->fresh = 0;
    smrc_tick_reset(&dst->tick);
}

/* (P y), (P u) of one read (returned in registers: no stack slot in the interrupt). */
typedef struct {
    float y;
    float u;
} smrc_pp_pair_t;

/*
 * The period read of both components from delay0 back: (P y), (P u) = sum_j h_j v[k - (delay0 +
 * j)], j = 0 .. taps - 1, newest first (the ring is full). The walk runs in at most two stretches
 * of consecutive slots (the ring wraps once at most), so no per-sample wrap test. Interrupt
 * context, O(taps).
 */
static inline smrc_pp_pair_t smrc_pp_read2(const smrc_pp_t *st, int32_t delay0)
{
    const float *buf = st->hist.buf;
    const float *h = st->per.h;
    int32_t idx = st->hist.head - delay0;
    if (idx < 0) {
        idx += st->hist.length;
    }
    float y = 0.0f;
    float u = 0.0f;
    int32_t i = 0;
    const int32_t taps = st->per.taps;
    while (i < taps) {
        const int32_t left = taps - i;
        const int32_t run = (idx + 1 < left) ? (idx + 1) : left; /* slots idx .. 0 at most */
        int32_t o = 2 * idx;
        const int32_t end = i + run;
        for (; i < end; ++i) {
            const float hi = h[i];
            y += hi * buf[o];
            u += hi * buf[o + 1];
            o -= 2;
        }
        idx = st->hist.length - 1; /* wrapped */
    }
    const smrc_pp_pair_t p = {y, u};
    return p;
}

/* The period reads at delay N, (P y)[k-N] and (P u)[k-N] (record, when compute did not run:
 * smrc_pp_record_read). */
static inline smrc_pp_pair_t smrc_pp_reads_n(const smrc_pp_t *st)
{
    const int32_t n = st->cfg.gains.period_n;
    if (st->per.identity != 0) {
        int32_t idx = st->hist.head - n;
        if (idx < 0) {
            idx += st->hist.length;
        }
        const int32_t o = 2 * idx;
        const smrc_pp_pair_t p = {st->hist.buf[o], st->hist.buf[o + 1]};
        return p;
    }
    return smrc_pp_read2(st, n - st->per.lead);
}

/* What the step reads of the long ring (and the previous tick) at its lag. */
typedef struct {
    float base; /* (P y)[k+1-L] */
    float py;   /* (P y)[k-L] */
    float pu;   /* (P u)[k-L] */
} smrc_pp_now_t;

/*
 * Lag N through the kernel, one walk: the taps + 1 samples from delay N - 1 - lead back; sample i
 * (delay N - 1 - lead + i) weighs h_i in (P y)[k+1-N], (P u)[k+1-N] and h_{i-1} in (P y)[k-N],
 * (P u)[k-N] (hz[i + 2], hz[i + 1]: zero outside the kernel). The walk runs in at most two
 * stretches of consecutive slots (the ring wraps once at most), so no per-sample wrap test.
 */
static void smrc_pp_now_walk4(smrc_pp_t *st, smrc_pp_now_t *now)
{
    const float *buf = st->hist.buf;
    const float *hz = st->per.hz;
    int32_t idx = st->hist.head - (st->cfg.gains.period_n - 1 - st->per.lead);
    if (idx < 0) {
        idx += st->hist.length;
    }
    float base = 0.0f;
    float bu = 0.0f;
    float py = 0.0f;
    float pu = 0.0f;
    float h_prev = 0.0f; /* hz[i + 1] */
    int32_t i = 0;
    const int32_t walk = st->per.taps + 1;
    while (i < walk) {
        const int32_t left = walk - i;
        const int32_t run = (idx + 1 < left) ? (idx + 1) : left; /* slots idx .. 0 at most */
        int32_t o = 2 * idx;
        const int32_t end = i + run;
        for (; i < end; ++i) {
            const float h_next = hz[i + 2];
            base += h_next * buf[o];
            bu += h_next * buf[o + 1];
            py += h_prev * buf[o];
            pu += h_prev * buf[o + 1];
            h_prev = h_next;
            o -= 2;
        }
        idx = st->hist.length - 1; /* wrapped */
    }
    now->base = base;
    now->py = py;
    now->pu = pu;
    st->pk_y = base;
    st->pk_u = bu;
}

/*
 * Lag N's filtered read. With the last step's reads one tick ahead (pk_ok: the last tick stepped
 * at lag N and recorded), (P y)[k-N] and (P u)[k-N] are them, and the walk is the taps samples
 * from delay N - 1 - lead back, weighing h_i, for (P y)[k+1-N] and (P u)[k+1-N] alone: bit for
 * bit what smrc_pp_now_walk4 gives (its (P y)[k-N] at this tick sums the same products in the
 * same order as its (P y)[k+1-N] did at the last; its first product, 0 times the newest sample,
 * is +0, and both sums start from +0). Either way this tick's (P y)[k+1-N], (P u)[k+1-N] are
 * kept for the next, and pk_ok is cleared until the record re-arms it: a refused step leaves
 * only that (the next step walks the whole kernel, to the same result).
 */
static void smrc_pp_now_filtered(smrc_pp_t *st, smrc_pp_now_t *now)
{
    if (st->pk_ok == 0) {
        smrc_pp_now_walk4(st, now);
        return;
    }
    st->pk_ok = 0;
    const smrc_pp_pair_t next = smrc_pp_read2(st, st->cfg.gains.period_n - 1 - st->per.lead);
    now->base = next.y;
    now->py = st->pk_y;
    now->pu = st->pk_u;
    st->pk_y = next.y;
    st->pk_u = next.u;
}

/* Lag N, the paper's read: y and u at delay N and y at delay N - 1 (the ring is full). */
static inline void smrc_pp_now_n(smrc_pp_t *st, smrc_pp_now_t *now)
{
    if (st->per.identity == 0) {
        smrc_pp_now_filtered(st, now);
        return;
    }
    const int32_t len = st->hist.length;
    int32_t idx = st->hist.head - st->cfg.gains.period_n;
    if (idx < 0) {
        idx += len;
    }
    const int32_t next = (idx + 1 < len) ? (idx + 1) : 0;
    const int32_t o = 2 * idx;
    const int32_t o_next = 2 * next;
    now->py = st->hist.buf[o];
    now->pu = st->hist.buf[o + 1];
    now->base = st->hist.buf[o_next];
}

/* The inputs of the step's sums: the short history at age 1 (k-1) and the tick's own e, d y. */
typedef struct {
    const float *h; /* e at age 1, SMRC_PP_PAST_STRIDE floats per tick */
    const float *d; /* d y at age 1 of the lag, d u next to it */
    float e;        /* e[k] */
    float dy;       /* d_L y[k] */
} smrc_pp_in_t;

/*
 * The step's two sums over the short history,
 *   out[0] = s_L[k] = e[k] + sum_i s_{i+1} e[k-1-i] + r_{i+1} d u[k-1-i]
 *   out[1] = k_rest - ((P y)[k+1-L] - r[k+1])
 * over tu terms of d y, d u and te of e (te = tu or tu - 1, 2 <= tu <= SMRC_PP_ORDER_MAX):
 * compile-time values after inlining; every coefficient past them is 0 (smrc_pp_lag_t), so the
 * terms skipped are exact zeros.
 */
static inline void smrc_pp_sums(const smrc_pp_lag_t *l, const smrc_pp_in_t *in, int32_t tu,
                                int32_t te, float *out)
{
    const int32_t p1 = SMRC_PP_PAST_STRIDE;
    const int32_t p2 = 2 * SMRC_PP_PAST_STRIDE;
    const int32_t p3 = 3 * SMRC_PP_PAST_STRIDE;
    const float *h = in->h;
    const float *d = in->d;
    float s = (in->e + (l->se[0] * h[0])) + ((l->sr[0] * d[1]) + (l->sr[1] * d[p1 + 1]));
    float k = ((l->ka0 * in->dy) + (l->se[0] * in->e)) + ((l->ka[0] * d[0]) + (l->kd[0] * d[1]));
    if (te > 1) {
        s += l->se[1] * h[p1];
        k += l->ke[0] * h[0];
    }
    if (tu > 2) {
        s += l->sr[2] * d[p2 + 1];
        k += (l->ka[1] * d[p1]) + (l->kd[1] * d[p1 + 1]);
    }
    if (te > 2) {
        s += l->se[2] * h[p2];
        k += l->ke[1] * h[p1];
    }
    if (tu > 3) {
        s += l->sr[3] * d[p3 + 1];
        k += (l->ka[2] * d[p2]) + (l->kd[2] * d[p2 + 1]);
    }
    if (te > 3) {
        s += l->se[3] * h[p3];
        k += l->ke[2] * h[p2];
    }
    out[0] = s;
    out[1] = k;
}

/* The reaching law and the command from s and k_rest; SERVO_OK and the tick written, or
 * SERVO_E_NOT_FINITE with nothing written. */
static inline servo_err_t smrc_pp_finish(smrc_pp_t *st, const smrc_pp_lag_t *l, const float *sk,
                                         float u_old, float *u_req)
{
    const reaching_law_t *law = &st->cfg.gains.law;
    const float s = sk[0];
    const float den = fabsf(s) + law->delta;
    const float sw = (den > 0.0f) ? (law->eps * (s / den)) : 0.0f;
    const float target = (st->one_minus_rho * s - sw) - l->dstar;
    const float u = u_old + l->inv_g * (target - sk[1]);
    if (!(fabsf(u) <= FMATH_FLT_MAX)) { /* NaN or Inf anywhere reaches u (s, e, base) */
        return SERVO_E_NOT_FINITE;
    }
    smrc_tick_computed(&st->tick, s, l->lag, target, u);
    *u_req = u;
    return SERVO_OK;
}

/* The sums at the lag's term counts (each call inlined with its constants). */
static inline void smrc_pp_sums_at(const smrc_pp_t *st, const smrc_pp_lag_t *l, int32_t d_off,
                                   const float *now_e_dy, float *sk)
{
    const float *h = &st->past[st->sh];
    const smrc_pp_in_t in = {h, &h[d_off], now_e_dy[0], now_e_dy[1]};
    switch (l->kernel) {
    case 0:
        smrc_pp_sums(l, &in, 2, 1, sk);
        break;
    case 1:
        smrc_pp_sums(l, &in, 2, 2, sk);
        break;
    case 2:
        smrc_pp_sums(l, &in, 3, 2, sk);
        break;
    case 3:
        smrc_pp_sums(l, &in, 3, 3, sk);
        break;
    case 4:
        smrc_pp_sums(l, &in, 4, 3, sk);
        break;
    default:
        smrc_pp_sums(l, &in, 4, 4, sk);
        break;
    }
}

/* Nothing recorded: at rest before the first sample (e[k-i] = e[k], differences 0), lag 1. */
static servo_err_t smrc_pp_compute_first(smrc_pp_t *st, float e, float y, float r_next,
                                         float *u_req)
{
    const smrc_pp_lag_t *l = &st->l1;
    float sk[2] = {e, (y - r_next) + (l->se[0] * e)};
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX; ++i) {
        sk[0] += l->se[i] * e;
    }
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX - 1; ++i) {
        sk[1] += l->ke[i] * e;
    }
    return smrc_pp_finish(st, l, sk, 0.0f, u_req);
}

/*
 * The step: the reads of its lag, the two sums (smrc_pp_sums), the reaching law
 * (smrc_pp_finish). Lag N's reads are kept for the record of the tick (valid while tick.computed
 * says this compute ran at lag N: record clears it).
 */
servo_err_t smrc_pp_compute(smrc_pp_t *st, float y, float r, float r_next, float *u_req)
{
    const float e = y - r;
    smrc_pp_now_t now;
    const smrc_pp_lag_t *l = &st->ln;
    int32_t d_off = SMRC_PP_PAST_DNY;
    const int32_t lag_n = (st->fresh >= st->fresh_lag_n) ? 1 : 0;
    if (lag_n != 0) {
        smrc_pp_now_n(st, &now);
    } else if (st->hist.count >= 1) {
        l = &st->l1;
        d_off = SMRC_PP_PAST_D1Y;
        now.base = y;
        now.py = st->y_last;
        now.pu = st->u_last;
    } else {
        return smrc_pp_compute_first(st, e, y, r_next, u_req);
    }
    const float e_dy[2] = {e, y - now.py};
    float sk[2];
    smrc_pp_sums_at(st, l, d_off, e_dy, sk);
    sk[1] += now.base - r_next;
    const servo_err_t err = smrc_pp_finish(st, l, sk, now.pu, u_req);
    if (err == SERVO_OK) {
        st->py_k_n = now.py;
        st->pu_k_n = now.pu;
    }
    return err;
}

/* The record with this tick's d_N y and d_N u given (smrc_pp_record says which). */
static inline void smrc_pp_record_with(smrc_pp_t *st, float y, float r, float u_applied, float dny,
                                       float dnu)
{
    const float e = y - r;
    float y1 = st->y_last;
    float u1 = st->u_last;
    if (st->hist.count < 1) {
        y1 = y; /* at rest before the first sample: e[k-i] = e[k], every difference 0 */
        u1 = 0.0f;
        for (int32_t i = 0; i < 2 * SMRC_PP_HIST * SMRC_PP_PAST_STRIDE; i += SMRC_PP_PAST_STRIDE) {
            float *q = &st->past[i];
            q[SMRC_PP_PAST_E] = e;
            q[SMRC_PP_PAST_D1Y] = 0.0f;
            q[SMRC_PP_PAST_D1U] = 0.0f;
            q[SMRC_PP_PAST_DNY] = 0.0f;
            q[SMRC_PP_PAST_DNU] = 0.0f;
        }
    }
    const int32_t h = (st->sh > 0) ? (st->sh - SMRC_PP_PAST_STRIDE)
                                   : ((SMRC_PP_HIST - 1) * SMRC_PP_PAST_STRIDE);
    st->sh = h;
    float *p = &st->past[h];
    const int32_t copy = SMRC_PP_HIST * SMRC_PP_PAST_STRIDE; /* the second copy of the tick */
    float *p2 = &p[copy];
    p[SMRC_PP_PAST_E] = e;
    p[SMRC_PP_PAST_D1Y] = y - y1;
    p[SMRC_PP_PAST_D1U] = u_applied - u1;
    p[SMRC_PP_PAST_DNY] = dny;
    p[SMRC_PP_PAST_DNU] = dnu;
    p2[SMRC_PP_PAST_E] = e;
    p2[SMRC_PP_PAST_D1Y] = y - y1;
    p2[SMRC_PP_PAST_D1U] = u_applied - u1;
    p2[SMRC_PP_PAST_DNY] = dny;
    p2[SMRC_PP_PAST_DNU] = dnu;
    st->y_last = y;
    st->u_last = u_applied;
    delay_line_push2(&st->hist, y, u_applied);
    st->fresh = (st->fresh < st->fresh_sat) ? (st->fresh + 1) : st->fresh_sat;
    smrc_tick_recorded(&st->tick, u_applied);
}

/* A record that reads the period for d_N itself: the ticks with a full ring since the mark but no
 * lag-N step (the SMRC_PP_HIST ticks before lag N engages, and a refused or skipped step after).
 * Out of line, reached by a tail call: the usual record neither holds this walk's registers nor
 * saves any for a call (on the G474 the record is inlined into the interrupt: its frame stays
 * small). */
static SERVO_NOINLINE void smrc_pp_record_read(smrc_pp_t *st, float y, float r, float u_applied)
{
    const smrc_pp_pair_t pn = smrc_pp_reads_n(st);
    st->pk_ok = 0; /* a tick without a lag-N step: the next walks whole */
    smrc_pp_record_with(st, y, r, u_applied, y - pn.y, u_applied - pn.u);
}

/*
 * d_N y[k], d_N u[k] of the tick being recorded: 0 unless a lag-N step can read them, i.e. they
 * are recorded with a full ring since the mark (fresh >= the ring's length; lag N engages at
 * length + SMRC_PP_HIST, so every d_N it reads was taken then; the ring is full then too; N = 1
 * never reads them); from the compute's reads when it ran at lag N (which needs the same), else
 * read (smrc_pp_record_read).
 */
void smrc_pp_record(smrc_pp_t *st, float y, float r, float u_applied)
{
    float dny = 0.0f;
    float dnu = 0.0f;
    if (st->tick.lag > 1 && st->tick.computed != 0) {
        dny = y - st->py_k_n; /* this tick stepped at lag N: its reads, and the next step's ahead */
        dnu = u_applied - st->pu_k_n;
        st->pk_ok = st->tick.lag; /* nonzero (> 1); read by the filtered read only */
    } else if (st->fresh >= st->fresh_dn) { /* one test: INT32_MAX for N = 1 */
        smrc_pp_record_read(st, y, r, u_applied);
        return;
    } else {
        /* d_N 0. pk_ok is 0 here already: set only at lag N (fresh >= the ring's length +
         * SMRC_PP_HIST), and whatever lowers fresh (mark, reset, seed) clears it */
    }
    smrc_pp_record_with(st, y, r, u_applied, dny, dnu);
}

int32_t smrc_pp_history(const smrc_pp_t *st)
{
    return delay_line_count(&st->hist);
}
