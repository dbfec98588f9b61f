/* SPDX-License-Identifier: MIT */
/* The PID baseline's tuning rule, margins and exact closed-loop poles: see sim/pid_tune.h. */
#include "sim/pid_tune.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define PT_PI 3.14159265358979323846
/* Frequency grid of the margin analysis, rad/sample. */
#define PT_W_MIN 1e-6
#define PT_GRID 6000
/* Polynomials in x = z^-1, coefficient j of x^j. */
#define PT_DEG_MAX (PID_TUNE_POLES_MAX + 2)

typedef struct {
    double a[PID_TUNE_ORDER_MAX + 1]; /* 1, a1 .. a_na */
    int32_t na;
    double b[PID_TUNE_ORDER_MAX];     /* b1 .. b_nb */
    int32_t nb;
} pt_model_t;

typedef struct {
    double kp, ki, kd, c1, c2;
} pt_ctl_t;

/* The controller as Nc(x) / Dc(x), degrees <= 2. */
typedef struct {
    double n[3], d[3];
    int32_t nn, nd; /* number of coefficients */
} pt_cpoly_t;

void pid_tune_opts_default(pid_tune_opts_t *opts)
{
    opts->pm_min_deg = 45.0;
    opts->gm_min_db = 6.0;
    opts->ms_max = 2.0;
    opts->ti_wc = 5.0;
    opts->use_d = 1;
    opts->d_gain_min = 1.25;
    opts->wc_ts_min = 1e-4;
    opts->wc_ts_max = 2.0;
    opts->grid_per_decade = 48;
}

static int model_take(const double *a, int32_t na, const double *b, int32_t nb, pt_model_t *m,
                      char *err, size_t err_len)
{
    if (a == NULL || b == NULL || na < 1 || na > PID_TUNE_ORDER_MAX || nb < 1 ||
        nb > PID_TUNE_ORDER_MAX) {
        snprintf(err, err_len, "model order ARX(%ld, %ld) outside 1..%d", (long)na, (long)nb,
                 PID_TUNE_ORDER_MAX);
        return -1;
    }
    memset(m, 0, sizeof *m);
    m->a[0] = 1.0;
    m->na = na;
    m->nb = nb;
    int any_b = 0;
    double b1 = 0.0;
    for (int32_t j = 0; j < na; ++j) {
        if (!isfinite(a[j])) {
            snprintf(err, err_len, "a%ld is not finite", (long)(j + 1));
            return -1;
        }
        m->a[j + 1] = a[j];
    }
    for (int32_t j = 0; j < nb; ++j) {
        if (!isfinite(b[j])) {
            snprintf(err, err_len, "b%ld is not finite", (long)(j + 1));
            return -1;
        }
        m->b[j] = b[j];
        any_b |= (b[j] != 0.0);
        b1 += b[j];
    }
    if (!any_b) {
        snprintf(err, err_len, "b is all zero: the input does not reach the output");
        return -1;
    }
    double bs = 0.0;
    for (int32_t j = 0; j < nb; ++j) {
        bs += fabs(b[j]);
    }
    if (fabs(b1) <= 1e-12 * bs) {
        snprintf(err, err_len, "B(1) = 0: the model has no static gain from u (zero at z = 1)");
        return -1;
    }
    return 0;
}

static void ctl_poly(const pt_ctl_t *c, pt_cpoly_t *p)
{
    /* Fi = 1 - x (ki > 0), Fd = 1 + c2 x (kd > 0); Dc = Fi Fd;
     * Nc = kp [Fi Fd + ki Fd + kd c1 (1 - x) Fi]. */
    double fi[2] = {1.0, 0.0}, fd[2] = {1.0, 0.0};
    int32_t ni = 1, nd = 1;
    if (c->ki > 0.0) {
        fi[1] = -1.0;
        ni = 2;
    }
    if (c->kd > 0.0) {
        fd[1] = c->c2;
        nd = 2;
    }
    memset(p, 0, sizeof *p);
    p->nd = ni + nd - 1;
    for (int32_t i = 0; i < ni; ++i) {
        for (int32_t j = 0; j < nd; ++j) {
            p->d[i + j] += fi[i] * fd[j];
        }
    }
    double n[3] = {0.0, 0.0, 0.0};
    for (int32_t j = 0; j < p->nd; ++j) {
        n[j] = p->d[j];
    }
    int32_t nn = p->nd;
    if (c->ki > 0.0) {
        for (int32_t j = 0; j < nd; ++j) {
            n[j] += c->ki * fd[j];
        }
    }
    if (c->kd > 0.0) {
        const double q[2] = {1.0, -1.0};
        for (int32_t i = 0; i < 2; ++i) {
            for (int32_t j = 0; j < ni; ++j) {
                n[i + j] += c->kd * c->c1 * q[i] * fi[j];
            }
        }
        if (ni + 1 > nn) {
            nn = ni + 1;
        }
    }
    for (int32_t j = 0; j < 3; ++j) {
        p->n[j] = c->kp * n[j];
    }
    p->nn = nn;
}

static double complex horner(const double *c, int32_t n, double complex x)
{
    double complex s = 0.0;
    for (int32_t j = n - 1; j >= 0; --j) {
        s = s * x + c[j];
    }
    return s;
}

/* L(e^{jw}) = x B(x) Nc(x) / (A(x) Dc(x)), x = e^{-jw}, w in rad/sample. */
static double complex loop_at(const pt_model_t *m, const pt_cpoly_t *cp, double w)
{
    const double complex x = cexp(-I * w);
    const double complex num = x * horner(m->b, m->nb, x) * horner(cp->n, cp->nn, x);
    const double complex den = horner(m->a, m->na + 1, x) * horner(cp->d, cp->nd, x);
    return num / den;
}

/* ---- closed-loop poles ---------------------------------------------------------------- */

/* Roots of z^n + p[1] z^(n-1) + ... + p[n] (p[0] = 1) by Aberth-Ehrlich; returns 0 on
 * convergence. */
static int poly_roots(const double *p, int32_t n, double complex *z)
{
    if (n == 0) {
        return 0;
    }
    /* Cauchy bound on the root modulus for the starting circle. */
    double r = 0.0;
    for (int32_t j = 1; j <= n; ++j) {
        const double t = pow(fabs(p[j]), 1.0 / (double)j);
        if (t > r) {
            r = t;
        }
    }
    r = (r > 0.0) ? 2.0 * r : 1.0;
    for (int32_t i = 0; i < n; ++i) {
        z[i] = r * cexp(I * (2.0 * PT_PI * (double)i / (double)n + 0.4));
    }
    int converged = 0;
    for (int32_t it = 0; it < 2000 && !converged; ++it) {
        double max_step = 0.0;
        for (int32_t i = 0; i < n; ++i) {
            double complex f = 1.0, df = 0.0;
            for (int32_t j = 1; j <= n; ++j) {
                df = df * z[i] + f;
                f = f * z[i] + p[j];
            }
            if (f == 0.0) {
                continue;
            }
            const double complex ratio = f / df;
            double complex s = 0.0;
            for (int32_t j = 0; j < n; ++j) {
                if (j != i) {
                    s += 1.0 / (z[i] - z[j]);
                }
            }
            const double complex step = ratio / (1.0 - ratio * s);
            if (!isfinite(creal(step)) || !isfinite(cimag(step))) {
                z[i] += 1e-3 * (1.0 + cabs(z[i])) * cexp(I * (double)(it + i));
                max_step = 1.0;
                continue;
            }
            z[i] -= step;
            const double rel = cabs(step) / (1.0 + cabs(z[i]));
            if (rel > max_step) {
                max_step = rel;
            }
        }
        converged = (max_step < 1e-15);
    }
    /* A last Newton step on each root, and a check of the residual. */
    for (int32_t i = 0; i < n; ++i) {
        double complex f = 1.0, df = 0.0;
        for (int32_t j = 1; j <= n; ++j) {
            df = df * z[i] + f;
            f = f * z[i] + p[j];
        }
        if (df != 0.0 && f != 0.0) {
            const double complex step = f / df;
            if (isfinite(creal(step)) && isfinite(cimag(step)) && cabs(step) < 1e-6) {
                z[i] -= step;
            }
        }
        if (!isfinite(creal(z[i])) || !isfinite(cimag(z[i]))) {
            return -1;
        }
    }
    return converged ? 0 : 1; /* 1: slow (multiple roots), still an estimate to ~sqrt(eps) */
}

/* Characteristic polynomial A Dc + x B Nc and its roots into out. Returns 0 or -1. */
static int closed_loop_poles(const pt_model_t *m, const pt_cpoly_t *cp, pid_tune_result_t *out)
{
    double p[PT_DEG_MAX + 1];
    memset(p, 0, sizeof p);
    for (int32_t i = 0; i <= m->na; ++i) {
        for (int32_t j = 0; j < cp->nd; ++j) {
            p[i + j] += m->a[i] * cp->d[j];
        }
    }
    for (int32_t i = 0; i < m->nb; ++i) {
        for (int32_t j = 0; j < cp->nn; ++j) {
            p[1 + i + j] += m->b[i] * cp->n[j];
        }
    }
    int32_t n = PT_DEG_MAX;
    while (n > 0 && p[n] == 0.0) {
        --n; /* trailing zeros of the x-polynomial: roots at z = 0 */
    }
    int32_t deg = m->na + cp->nd - 1;
    if (m->nb + cp->nn - 1 > deg) {
        deg = m->nb + cp->nn - 1;
    }
    if (deg > PID_TUNE_POLES_MAX) {
        deg = PID_TUNE_POLES_MAX;
    }
    double complex z[PT_DEG_MAX];
    if (n > PID_TUNE_POLES_MAX || poly_roots(p, n, z) < 0) {
        return -1;
    }
    out->n_poles = deg;
    double mx = 0.0;
    for (int32_t i = 0; i < PID_TUNE_POLES_MAX; ++i) {
        out->pole_re[i] = 0.0;
        out->pole_im[i] = 0.0;
    }
    for (int32_t i = 0; i < n; ++i) {
        out->pole_re[i] = creal(z[i]);
        out->pole_im[i] = cimag(z[i]);
        if (cabs(z[i]) > mx) {
            mx = cabs(z[i]);
        }
    }
    out->max_pole = mx;
    out->stable = (mx < 1.0 - 1e-12) ? 1 : 0;
    return 0;
}

/* ---- margins -------------------------------------------------------------------------- */

typedef struct {
    double pm_deg, gm, gm_low, ms, wc_top; /* gm, gm_low as ratios; wc_top rad/sample */
} pt_margins_t;

static double grid_w(int32_t i)
{
    return PT_W_MIN * pow(PT_PI / PT_W_MIN, (double)i / (double)(PT_GRID - 1));
}

static void margins(const pt_model_t *m, const pt_cpoly_t *cp, pt_margins_t *g)
{
    g->pm_deg = 180.0;
    g->gm = INFINITY;
    g->gm_low = INFINITY;
    g->ms = 0.0;
    g->wc_top = 0.0;
    double w0 = grid_w(0);
    double complex l0 = loop_at(m, cp, w0);
    int32_t i_ms = 0;
    for (int32_t i = 1; i < PT_GRID; ++i) {
        const double w1 = (i == PT_GRID - 1) ? PT_PI : grid_w(i);
        const double complex l1 = loop_at(m, cp, w1);
        if (!isfinite(creal(l1)) || !isfinite(cimag(l1))) {
            w0 = w1;
            continue;
        }
        const double s1 = 1.0 / cabs(1.0 + l1);
        if (s1 > g->ms) {
            g->ms = s1;
            i_ms = i;
        }
        /* gain crossover */
        const double f0 = cabs(l0) - 1.0, f1 = cabs(l1) - 1.0;
        if ((f0 > 0.0) != (f1 > 0.0)) {
            double lo = w0, hi = w1, flo = f0;
            for (int32_t it = 0; it < 60; ++it) {
                const double mid = 0.5 * (lo + hi);
                const double fm = cabs(loop_at(m, cp, mid)) - 1.0;
                if ((fm > 0.0) == (flo > 0.0)) {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
            }
            const double wc = 0.5 * (lo + hi);
            const double pm = 180.0 - fabs(carg(loop_at(m, cp, wc))) * 180.0 / PT_PI;
            if (pm < g->pm_deg) {
                g->pm_deg = pm;
            }
            if (wc > g->wc_top) {
                g->wc_top = wc;
            }
        }
        /* crossing of the negative real axis */
        const double g0 = cimag(l0), g1 = cimag(l1);
        if (((g0 > 0.0) != (g1 > 0.0)) && (creal(l0) < 0.0 || creal(l1) < 0.0)) {
            double lo = w0, hi = w1, glo = g0;
            for (int32_t it = 0; it < 60; ++it) {
                const double mid = 0.5 * (lo + hi);
                const double gm = cimag(loop_at(m, cp, mid));
                if ((gm > 0.0) == (glo > 0.0)) {
                    lo = mid;
                    glo = gm;
                } else {
                    hi = mid;
                }
            }
            const double complex lx = loop_at(m, cp, 0.5 * (lo + hi));
            if (creal(lx) < 0.0) {
                const double mag = cabs(lx);
                if (mag < 1.0 && 1.0 / mag < g->gm) {
                    g->gm = 1.0 / mag;
                }
                if (mag >= 1.0 && mag < g->gm_low) {
                    g->gm_low = mag;
                }
            }
        }
        if (i == PT_GRID - 1 && creal(l1) < 0.0) {
            /* at Nyquist L is real: a crossing if it is negative */
            const double mag = cabs(l1);
            if (mag < 1.0 && 1.0 / mag < g->gm) {
                g->gm = 1.0 / mag;
            }
            if (mag >= 1.0 && mag < g->gm_low) {
                g->gm_low = mag;
            }
        }
        w0 = w1;
        l0 = l1;
    }
    /* the sensitivity peak: golden section around the grid maximum */
    if (i_ms > 0) {
        double lo = grid_w(i_ms - 1), hi = (i_ms + 1 < PT_GRID) ? grid_w(i_ms + 1) : PT_PI;
        if (hi > PT_PI) {
            hi = PT_PI;
        }
        const double gr = 0.5 * (sqrt(5.0) - 1.0);
        for (int32_t it = 0; it < 80; ++it) {
            const double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo);
            const double s1 = 1.0 / cabs(1.0 + loop_at(m, cp, x1));
            const double s2 = 1.0 / cabs(1.0 + loop_at(m, cp, x2));
            if (s1 > g->ms) {
                g->ms = s1;
            }
            if (s2 > g->ms) {
                g->ms = s2;
            }
            if (s1 > s2) {
                hi = x2;
            } else {
                lo = x1;
            }
        }
    }
}

/* ---- feed-forward --------------------------------------------------------------------- */

static double binom(int32_t n, int32_t k)
{
    double r = 1.0;
    for (int32_t j = 1; j <= k; ++j) {
        r = r * (double)(n - k + j) / (double)j;
    }
    return r;
}

static void ff_of(const pt_model_t *m, double *kv, double *ka, double *h0_out)
{
    double al[3] = {0.0, 0.0, 0.0}, be[3] = {0.0, 0.0, 0.0};
    const double sgn[3] = {1.0, -1.0, 1.0};
    for (int32_t mm = 0; mm < 3; ++mm) {
        for (int32_t i = mm; i <= m->na; ++i) {
            al[mm] += m->a[i] * binom(i, mm) * sgn[mm];
        }
        for (int32_t i = mm; i < m->nb; ++i) {
            be[mm] += m->b[i] * binom(i, mm) * sgn[mm];
        }
    }
    /* A(1) at roundoff level is an exact pole at 1 written in decimals: take it as 0. */
    double asum = 0.0;
    for (int32_t i = 0; i <= m->na; ++i) {
        asum += fabs(m->a[i]);
    }
    if (fabs(al[0]) <= 16.0 * 2.2204460492503131e-16 * asum) {
        al[0] = 0.0;
    }
    const double h0 = al[0] / be[0];
    const double h1 = (al[1] - h0 * be[1]) / be[0];
    const double h2 = (al[2] - h0 * be[2] - h1 * be[1]) / be[0];
    *kv = h1;
    *ka = h2;
    *h0_out = h0;
}

int pid_tune_feed_forward(const double *a, int32_t na, const double *b, int32_t nb,
                          double *kff_v, double *kff_a, double *ff_pos)
{
    pt_model_t m;
    char e[8];
    if (model_take(a, na, b, nb, &m, e, sizeof e) != 0 || kff_v == NULL || kff_a == NULL ||
        ff_pos == NULL) {
        return -1;
    }
    ff_of(&m, kff_v, kff_a, ff_pos);
    return 0;
}

/* The feed-forward for pid_config_t: the inverse plus what the derivative on the measurement
 * takes away when y follows r (pid_tune.h). */
static void ff_fill(const pt_model_t *m, pid_tune_result_t *r, double ts)
{
    ff_of(m, &r->ff_model_v, &r->ff_model_a, &r->ff_pos);
    r->kff_v = r->ff_model_v;
    r->kff_a = r->ff_model_a;
    if (r->kd > 0.0) {
        r->kff_v += r->kp * r->kd;
        r->kff_a -= r->kp * r->kd * (0.5 + r->d_tau_s / ts);
    }
}

/* ---- analysis and the rule ------------------------------------------------------------ */

static void dcl_filter(double ts, double tau, double *c1, double *c2)
{
    *c1 = 2.0 * ts / (ts + 2.0 * tau);
    *c2 = (ts - 2.0 * tau) / (ts + 2.0 * tau);
}

/* Poles and margins of (m, c) into r (gains fields left to the caller). Returns 0 or -1. */
static int evaluate(const pt_model_t *m, const pt_ctl_t *c, pid_tune_result_t *r,
                    pt_margins_t *g)
{
    pt_cpoly_t cp;
    ctl_poly(c, &cp);
    if (closed_loop_poles(m, &cp, r) != 0) {
        return -1;
    }
    margins(m, &cp, g);
    r->pm_deg = g->pm_deg;
    r->gm_db = isfinite(g->gm) ? 20.0 * log10(g->gm) : INFINITY;
    r->gm_low_db = isfinite(g->gm_low) ? 20.0 * log10(g->gm_low) : INFINITY;
    r->ms = g->ms;
    return 0;
}

int pid_tune_analyse(const double *a, int32_t na, const double *b, int32_t nb, double ts_s,
                     double kp, double ki, double kd, double d_tau_s, pid_tune_result_t *out,
                     char *err, size_t err_len)
{
    pt_model_t m;
    if (model_take(a, na, b, nb, &m, err, err_len) != 0) {
        return -1;
    }
    if (!(ts_s > 0.0) || !isfinite(ts_s)) {
        snprintf(err, err_len, "sample time %g s is not > 0", ts_s);
        return -1;
    }
    if (!(kp > 0.0) || !(ki >= 0.0) || !(kd >= 0.0) || !(d_tau_s >= 0.0) || !isfinite(kp) ||
        !isfinite(ki) || !isfinite(kd) || !isfinite(d_tau_s) || (kd > 0.0 && d_tau_s == 0.0)) {
        snprintf(err, err_len,
                 "gains not admissible: kp %g (> 0), ki %g, kd %g (>= 0), tau %g s (> 0 with D)",
                 kp, ki, kd, d_tau_s);
        return -1;
    }
    pid_tune_result_t r;
    memset(&r, 0, sizeof r);
    pt_ctl_t c = {kp, ki, kd, 0.0, 0.0};
    dcl_filter(ts_s, d_tau_s, &c.c1, &c.c2);
    pt_margins_t g;
    if (evaluate(&m, &c, &r, &g) != 0) {
        snprintf(err, err_len, "root finder failed on the characteristic polynomial");
        return -1;
    }
    r.kp = kp;
    r.ki = ki;
    r.kd = kd;
    r.d_tau_s = d_tau_s;
    r.c1 = c.c1;
    r.c2 = c.c2;
    r.lead_ratio = 0.0;
    r.crossover_hz = g.wc_top / (2.0 * PT_PI * ts_s);
    ff_fill(&m, &r, ts_s);
    *out = r;
    return 0;
}

/* The rule's candidate at wc (rad/sample) with lead ratio beta (0: PI). 0 when it exists. */
static int candidate(const pt_model_t *m, double wc, double beta, const pid_tune_opts_t *o,
                     pt_ctl_t *c, double *tau_ts)
{
    c->ki = wc / o->ti_wc;
    c->kd = 0.0;
    *tau_ts = 0.5;
    if (beta > 0.0) {
        const double sb = sqrt(beta);
        double t = 1.0 / (sb * wc);
        if (t < 0.5) {
            t = 0.5;
        }
        const double td = sb / wc - t;
        if (!(td > 0.0)) {
            return -1;
        }
        c->kd = td;
        *tau_ts = t;
    }
    c->c1 = 2.0 / (1.0 + 2.0 * *tau_ts);
    c->c2 = (1.0 - 2.0 * *tau_ts) / (1.0 + 2.0 * *tau_ts);
    c->kp = 1.0;
    pt_cpoly_t cp;
    ctl_poly(c, &cp);
    const double mag = cabs(loop_at(m, &cp, wc));
    if (!(mag > 0.0) || !isfinite(mag)) {
        return -1;
    }
    c->kp = 1.0 / mag;
    return 0;
}

static int admissible(const pid_tune_result_t *r, const pid_tune_opts_t *o)
{
    return r->stable && r->pm_deg >= o->pm_min_deg && r->gm_db >= o->gm_min_db &&
           r->ms <= o->ms_max;
}

int pid_tune(const double *a, int32_t na, const double *b, int32_t nb, double ts_s,
             const pid_tune_opts_t *opts, pid_tune_result_t *out, char *err, size_t err_len)
{
    pt_model_t m;
    if (model_take(a, na, b, nb, &m, err, err_len) != 0) {
        return -1;
    }
    if (!(ts_s > 0.0) || !isfinite(ts_s)) {
        snprintf(err, err_len, "sample time %g s is not > 0", ts_s);
        return -1;
    }
    pid_tune_opts_t o;
    if (opts != NULL) {
        o = *opts;
    } else {
        pid_tune_opts_default(&o);
    }
    if (!(o.wc_ts_min > 0.0) || !(o.wc_ts_max > o.wc_ts_min) || o.grid_per_decade < 1 ||
        !(o.ti_wc > 0.0) || !(o.ms_max > 1.0) || !(o.d_gain_min >= 1.0)) {
        snprintf(err, err_len, "tuning options not admissible");
        return -1;
    }
    const double ladder[4] = {0.0, 4.0, 9.0, 16.0};
    const int32_t n_lad = o.use_d ? 4 : 1;
    const int32_t n_grid =
        (int32_t)ceil(log10(o.wc_ts_max / o.wc_ts_min) * (double)o.grid_per_decade) + 1;
    pid_tune_result_t best;
    memset(&best, 0, sizeof best);
    double best_wc = 0.0;
    int have = 0;
    /* for the refusal: the most robust stable candidate seen */
    double seen_ms = INFINITY, seen_pm = 0.0, seen_gm = 0.0, seen_wc = 0.0;
    int32_t n_stable = 0;
    for (int32_t l = 0; l < n_lad; ++l) {
        for (int32_t i = n_grid - 1; i >= 0; --i) {
            const double wc = o.wc_ts_min * pow(10.0, (double)i / (double)o.grid_per_decade);
            if (wc > o.wc_ts_max * (1.0 + 1e-12)) {
                continue;
            }
            pt_ctl_t c;
            double tau_ts;
            if (candidate(&m, wc, ladder[l], &o, &c, &tau_ts) != 0) {
                continue;
            }
            pid_tune_result_t r;
            memset(&r, 0, sizeof r);
            pt_margins_t g;
            if (evaluate(&m, &c, &r, &g) != 0) {
                continue;
            }
            if (r.stable) {
                ++n_stable;
                if (r.ms < seen_ms) {
                    seen_ms = r.ms;
                    seen_pm = r.pm_deg;
                    seen_gm = r.gm_db;
                    seen_wc = wc;
                }
            }
            if (!admissible(&r, &o)) {
                continue;
            }
            /* the largest admissible wc of this lead ratio; step 4 of the rule decides */
            if (!have || wc > o.d_gain_min * best_wc) {
                r.kp = c.kp;
                r.ki = c.ki;
                r.kd = c.kd;
                r.d_tau_s = tau_ts * ts_s;
                r.c1 = c.c1;
                r.c2 = c.c2;
                r.lead_ratio = ladder[l];
                r.crossover_hz = wc / (2.0 * PT_PI * ts_s);
                best = r;
                best_wc = wc;
                have = 1;
            }
            break;
        }
    }
    if (!have) {
        if (n_stable > 0) {
            snprintf(err, err_len,
                     "no crossover in %.3g..%.3g Hz meets PM >= %g deg, GM >= %g dB, Ms <= %g "
                     "(PI or PID of lead ratio 4, 9, 16); the most robust stable candidate, "
                     "%.3g Hz, has Ms %.3g, PM %.1f deg, GM %.1f dB",
                     o.wc_ts_min / (2.0 * PT_PI * ts_s), o.wc_ts_max / (2.0 * PT_PI * ts_s),
                     o.pm_min_deg, o.gm_min_db, o.ms_max, seen_wc / (2.0 * PT_PI * ts_s),
                     seen_ms, seen_pm, seen_gm);
        } else {
            snprintf(err, err_len,
                     "no crossover in %.3g..%.3g Hz gives a stable closed loop with the rule's "
                     "PI or PID (lead ratio 4, 9, 16): the constraints PM >= %g deg, GM >= %g dB, "
                     "Ms <= %g cannot be met",
                     o.wc_ts_min / (2.0 * PT_PI * ts_s), o.wc_ts_max / (2.0 * PT_PI * ts_s),
                     o.pm_min_deg, o.gm_min_db, o.ms_max);
        }
        return -1;
    }
    ff_fill(&m, &best, ts_s);
    *out = best;
    return 0;
}
