/* SPDX-License-Identifier: MIT */
#include "servo/smrc_arx.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "servo/fmath.h"

/* |b1| and |c2 b1| below this are not invertible in float without amplifying noise into u. */
#define SMRC_ARX_GAIN_MIN 1.0e-6f

servo_err_t smrc_arx_validate(const smrc_arx_config_t *cfg, int32_t max_period)
{
    if (cfg == NULL) {
        return SERVO_E_NULL;
    }
    const float coef[6] = {cfg->a1, cfg->a2, cfg->b1, cfg->b2, cfg->c1, cfg->c2};
    for (int i = 0; i < 6; ++i) {
        if (!fmath_is_finite(coef[i])) {
            return SERVO_E_NOT_FINITE;
        }
    }
    const servo_err_t err = smrc_gains_validate(&cfg->gains, max_period);
    if (err != SERVO_OK) {
        return err;
    }
    if (!(fabsf(cfg->b1) > SMRC_ARX_GAIN_MIN) || !(fabsf(cfg->c2 * cfg->b1) > SMRC_ARX_GAIN_MIN)) {
        return SERVO_E_CB_ZERO;
    }
    return SERVO_OK;
}

int32_t smrc_arx_max_period(int32_t storage_floats)
{
    /* Room beyond SERVO_N_MAX is for a filtered period read (smrc_gains_validate keeps N itself
     * within SERVO_N_MAX). */
    const int32_t n = storage_floats / 2 - 1;
    return (n < SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX) ? n : (SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX);
}

/* Samples the ring holds for an accepted cfg: N + 1 for the paper's read, + the extra samples
 * a filtered read needs beyond delay N + 1. */
static int32_t smrc_arx_ring_length(const smrc_arx_config_t *cfg)
{
    int32_t min_n = 1;
    int32_t extra = 0;
    (void)smrc_period_check(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp, &min_n,
                            &extra); /* checked */
    return cfg->gains.period_n + 1 + extra;
}

/* The per-configuration constants of the step; cfg already accepted. The period read's kernel
 * is built only when new_read (init, or a configure that changes the read): a configuration swap
 * from the control interrupt that keeps the read does O(1) work. */
static void smrc_arx_derive(smrc_arx_t *st, const smrc_arx_config_t *cfg, bool new_read)
{
    st->cfg = *cfg;
    st->inv_b1 = 1.0f / cfg->b1;
    st->inv_c2b1 = 1.0f / (cfg->c2 * cfg->b1);
    st->one_minus_rho = 1.0f - cfg->gains.law.rho;
    st->dstar_lag1 = (cfg->gains.period_n == 1) ? cfg->gains.dstar : 0.0f;
    if (new_read) {
        (void)smrc_period_make(cfg->gains.q_filter, cfg->gains.period_frac, cfg->gains.interp,
                               &st->per); /* checked */
    }
    /* fresh saturates at the ring length N + 1 + extra: with N = 1 (extra 0: smrc_period_min_n)
     * the threshold 3 is never met (lag stays 1). */
    const int32_t full = (cfg->gains.period_n > 1) ? smrc_arx_ring_length(cfg) : 3;
    /* One threshold per read, the other never met (fresh <= ring length < INT32_MAX): the paper's
     * read keeps its single comparison on the step. */
    st->fresh_lag_n = (st->per.identity != 0) ? full : INT32_MAX;
    st->fresh_lag_filtered = (st->per.identity != 0) ? INT32_MAX : full;
}

servo_err_t smrc_arx_init(smrc_arx_t *st, const smrc_arx_config_t *cfg, float *storage,
                          int32_t storage_floats)
{
    if (st == NULL || storage == NULL) {
        return SERVO_E_NULL;
    }
    servo_err_t err = smrc_arx_validate(cfg, smrc_arx_max_period(storage_floats));
    if (err != SERVO_OK) {
        return err;
    }
    delay_line_t hist;
    err = delay_line_init(&hist, storage, storage_floats, 2, smrc_arx_ring_length(cfg));
    if (err != SERVO_OK) {
        return err;
    }
    st->hist = hist;
    smrc_arx_derive(st, cfg, true);
    smrc_arx_reset(st);
    return SERVO_OK;
}

servo_err_t smrc_arx_configure(smrc_arx_t *st, const smrc_arx_config_t *cfg)
{
    if (st == NULL) {
        return SERVO_E_NULL;
    }
    const servo_err_t err = smrc_arx_validate(cfg, smrc_arx_max_period(st->hist.capacity));
    if (err != SERVO_OK) {
        return err;
    }
    /* The history keeps its meaning only under the same N and period read (a new Q or fraction
     * re-weighs the period, so it is learned again). */
    const bool period_changed = (smrc_gains_same_period(&cfg->gains, &st->cfg.gains) == 0);
    smrc_arx_derive(st, cfg, period_changed);
    if (period_changed) {
        /* Cannot fail: capacity was checked through max_period. */
        (void)delay_line_init(&st->hist, st->hist.buf, st->hist.capacity, 2,
                              smrc_arx_ring_length(cfg));
        smrc_arx_reset(st);
    }
    return SERVO_OK;
}

void smrc_arx_reset(smrc_arx_t *st)
{
    delay_line_reset(&st->hist);
    st->fresh = 0;
    st->r_prev = 0.0f;
    st->e = 0.0f;
    smrc_tick_reset(&st->tick);
}

void smrc_arx_mark(smrc_arx_t *st)
{
    st->fresh = 0;
}

void smrc_arx_seed(smrc_arx_t *dst, const smrc_arx_t *src)
{
    /* reset: head and count 0; the records: n samples put from slot 0 on, the older first (dst's
     * length >= 2 >= n: the count is n, no saturation, the head n or, on a ring of 2, 0 again),
     * fresh n, r_prev src's when n > 0, each tick state left as reset leaves it (a record after
     * no compute: target_valid 0, computed 0); the mark: fresh 0. Without the calls (issue 19:
     * the tick that switches instances): the ring by delay_line_seed2. */
    const int32_t n = delay_line_seed2(&dst->hist, &src->hist);
    dst->fresh = 0;
    dst->r_prev = (n > 0) ? src->r_prev : 0.0f;
    dst->e = 0.0f;
    smrc_tick_reset(&dst->tick);
}

/* What one step reads of the history (and the d* of its lag). */
typedef struct {
    int32_t lag;
    float dstar;
    float y1, u1;   /* y[k-1], u[k-1] */
    float yl, ul;   /* y[k-L], u[k-L] */
    float yl1, ul1; /* y[k-1-L], u[k-1-L] */
    float yl_next;  /* y[k+1-L] (y[k] for L = 1) */
    float r1;       /* r[k-1] */
} smrc_arx_past_t;

/*
 * Lag N with the period read P of smrc_period.h, on the full ring (N + 1 + extra samples): every
 * period term of the step, y[k+1-N], y[k-N], y[k-1-N], u[k-N], u[k-1-N], becomes (P v) at the same
 * place, tap j of (P v)[k-N] at delay N - lead + j. The taps + 2 samples from delay N - 1 - lead on are
 * gathered once (oldest last); the three y windows and two u windows are shifts of it.
 */
static void smrc_arx_read_filtered(const smrc_arx_t *st, smrc_arx_past_t *p)
{
    const float *buf = st->hist.buf;
    const int32_t len = st->hist.length;
    const float *hz = st->per.hz;
    /* Delay d sits at slot head - d (mod len); start at d = N - 1 - lead >= 1 (N >= lead + 2).
     * Sample i of the walk (delay N - 1 - lead + i) weighs h_i in y[k+1-N], h_{i-1} in y[k-N] and u[k-N],
     * h_{i-2} in y[k-1-N] and u[k-1-N]: hz[i + 2], hz[i + 1], hz[i] (zero outside the kernel). */
    int32_t idx = st->hist.head - (st->cfg.gains.period_n - 1 - st->per.lead);
    if (idx < 0) {
        idx += len;
    }
    float y_next = 0.0f;
    float y_l = 0.0f;
    float y_l1 = 0.0f;
    float u_l = 0.0f;
    float u_l1 = 0.0f;
    const int32_t walk = st->per.taps + 2;
    for (int32_t i = 0; i < walk; ++i) {
        const int32_t o = 2 * idx;
        const float y = buf[o];
        const float u = buf[o + 1];
        y_next += hz[i + 2] * y;
        y_l += hz[i + 1] * y;
        y_l1 += hz[i] * y;
        u_l += hz[i + 1] * u;
        u_l1 += hz[i] * u;
        idx = (idx > 0) ? (idx - 1) : (len - 1); /* one tick further back */
    }
    p->lag = st->cfg.gains.period_n;
    p->dstar = st->cfg.gains.dstar;
    p->yl_next = y_next;
    p->yl = y_l;
    p->yl1 = y_l1;
    p->ul = u_l;
    p->ul1 = u_l1;
    p->r1 = st->r_prev;
}

/* Lag N with the paper's read when one of the slots of delays 1, N + 1, N, N - 1 wraps (head 0,
 * or head within 2 of the ring's end: three ticks in N + 1): each slot's index reduced on its own. */
static void smrc_arx_read_wrapped(const smrc_arx_t *st, smrc_arx_past_t *p)
{
    const float *buf = st->hist.buf;
    const int32_t len = st->hist.length;
    const int32_t head = st->hist.head;
    const int32_t o1 = 2 * ((head > 0) ? (head - 1) : (len - 1));  /* delay 1 */
    const int32_t il = (head + 1 < len) ? (head + 1) : 0;           /* delay N */
    const int32_t ol = 2 * il;
    const int32_t ol_next = 2 * ((il + 1 < len) ? (il + 1) : 0);    /* delay N - 1 */
    const int32_t ol1 = 2 * head;                                   /* delay N + 1 */
    p->y1 = buf[o1];
    p->u1 = buf[o1 + 1];
    p->yl1 = buf[ol1];
    p->ul1 = buf[ol1 + 1];
    p->yl = buf[ol];
    p->ul = buf[ol + 1];
    p->yl_next = buf[ol_next];
}

/*
 * The history the step reads, straight from the ring (2 floats per sample, slot i at buf[2 i]):
 * lag N (N >= 2) runs only with the ring full (fresh == N + 1 implies count == N + 1), so the
 * samples of delays N + 1, N, N - 1 sit at head, head + 1, head + 2 (mod N + 1) and delay 1 at
 * head - 1. Those four slots are consecutive, head - 1 to head + 2, unless one of them wraps:
 * one range test, 1 <= head <= N - 2, picks the straight read (seven floats at fixed offsets
 * from one address), and the other ticks read each slot through its wrap.
 * Lag 1 with fewer than two samples applies the rest-before-start rule: a missing y is the
 * latest one known (y[k] itself when the ring is empty), a missing u is 0.
 */
static inline void smrc_arx_read(const smrc_arx_t *st, float y, float r, smrc_arx_past_t *p)
{
    const float *buf = st->hist.buf;
    const int32_t len = st->hist.length;
    const int32_t head = st->hist.head;
    if (st->fresh >= st->fresh_lag_n) {
        /* Lag N >= 2: the ring is full (len = N + 1 >= 3). (uint32_t)head - 1 wraps to the top of
         * the range for head 0, so the one comparison is 1 <= head <= len - 3. */
        const uint32_t slot1 = (uint32_t)head - 1u; /* slot of delay 1 when head > 0 */
        const uint32_t straight = (uint32_t)len - 3u;
        if (slot1 < straight) {
            const uint32_t o1 = 2u * slot1;
            const float *w = &buf[o1]; /* delay 1, then N + 1, N, N - 1 */
            p->y1 = w[0];
            p->u1 = w[1];
            p->yl1 = w[2];
            p->ul1 = w[3];
            p->yl = w[4];
            p->ul = w[5];
            p->yl_next = w[6];
        } else {
            smrc_arx_read_wrapped(st, p);
        }
        p->lag = len - 1;
        p->dstar = st->cfg.gains.dstar;
        p->r1 = st->r_prev;
    } else {
        const int32_t o1 = 2 * ((head > 0) ? (head - 1) : (len - 1)); /* delay 1 */
        if (st->fresh >= st->fresh_lag_filtered) {
            /* Lag N through the Q filter / interpolation (the ring is full). */
            smrc_arx_read_filtered(st, p);
            p->y1 = buf[o1];
            p->u1 = buf[o1 + 1];
        } else {
            /* Lag 1: the start-up SMC, or the SMC (16) itself when N = 1. */
            const int32_t count = st->hist.count;
            p->lag = 1;
            p->dstar = st->dstar_lag1;
            if (count >= 1) {
                p->y1 = buf[o1];
                p->u1 = buf[o1 + 1];
                p->r1 = st->r_prev;
            } else {
                p->y1 = y;
                p->u1 = 0.0f;
                p->r1 = r;
            }
            if (count >= 2) {
                const int32_t o2 = (o1 > 0) ? (o1 - 2) : (2 * len - 2); /* delay 2 */
                p->yl1 = buf[o2];
                p->ul1 = buf[o2 + 1];
            } else {
                p->yl1 = p->y1;
                p->ul1 = 0.0f;
            }
            p->yl = p->y1;
            p->ul = p->u1;
            p->yl_next = y;
        }
    }
}

servo_err_t smrc_arx_compute(smrc_arx_t *st, float y, float r, float r_next, float *u_req)
{
    const smrc_arx_config_t *c = &st->cfg;
    smrc_arx_past_t h;
    smrc_arx_read(st, y, r, &h);
    const float e1 = h.y1 - h.r1;
    const float e2 = y - r;
    const float s = c->c1 * e1 + c->c2 * e2;
    /* Law (2) inline, the operations of reaching_law_next; then - d* (smrc_gains_target). */
    const float den = fabsf(s) + c->gains.law.delta;
    const float sw = (den > 0.0f) ? (c->gains.law.eps * (s / den)) : 0.0f;
    const float target = (st->one_minus_rho * s - sw) - h.dstar;
    const float ff =
        r_next - h.yl_next + c->a1 * (y - h.yl) + c->a2 * (h.y1 - h.yl1) - c->b2 * (h.u1 - h.ul1);
    const float u = h.ul + st->inv_c2b1 * (target - c->c1 * e2) + st->inv_b1 * ff;
    /* The one finiteness check: a NaN or Inf in y, r or r_next cannot give a finite u (see the
     * header), nor can a history or gains that overflow. Refused: nothing has been written. */
    if (!(fabsf(u) <= FMATH_FLT_MAX)) { /* fmath_is_finite(u), one comparison (NaN fails) */
        return SERVO_E_NOT_FINITE;
    }
    smrc_tick_computed(&st->tick, s, h.lag, target, u);
    st->e = e2;
    *u_req = u;
    return SERVO_OK;
}

void smrc_arx_record(smrc_arx_t *st, float y, float r, float u_applied)
{
    smrc_arx_record_inline(st, y, r, u_applied);
}

int32_t smrc_arx_history(const smrc_arx_t *st)
{
    return delay_line_count(&st->hist);
}
