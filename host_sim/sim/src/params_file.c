/* SPDX-License-Identifier: MIT */
/* The drive's parameter file: see sim/params_file.h. */
#include "sim/params_file.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/app/servo_derive.h"
#include "servo/app/wire.h"
#include "servo/servo_err.h"
#include "servo/smrc_period.h"
#include "sim/identify.h"

#define PF_LINE_MAX 1024

/* The shortest text (6..9 significant digits) that reads back as f; 9 digits always do. */
static void pf_float_text(float f, char *buf, size_t len)
{
    for (int digits = 6; digits <= 9; ++digits) {
        snprintf(buf, len, "%.*g", digits, (double)f);
        if ((float)strtod(buf, NULL) == f) {
            return;
        }
    }
}

double params_file_float_decimal(float f)
{
    char buf[32];
    pf_float_text(f, buf, sizeof buf);
    return strtod(buf, NULL);
}

static int32_t pf_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, name) == 0) {
            return i;
        }
    }
    return -1;
}

/* The value of parameter idx of p as text (the shortest decimal of the float, or an integer). */
static void pf_value_text(const servo_params_t *p, int32_t idx, char *buf, size_t len)
{
    params_value_t v;
    (void)params_get(p, idx, &v);
    if (v.type == PARAMS_FLOAT) {
        pf_float_text(v.f, buf, len);
    } else {
        snprintf(buf, len, "%ld", (long)v.i);
    }
}

int params_file_write(const char *path, const commission_param_t *p, int32_t n, char *err,
                      size_t err_len)
{
    servo_params_t set;
    int32_t index[PARAMS_FILE_MAX];
    params_defaults(&set);
    if (n < 0 || n > PARAMS_FILE_MAX) {
        snprintf(err, err_len, "%s: %ld parameters (at most %d)", path, (long)n, PARAMS_FILE_MAX);
        return -1;
    }
    for (int32_t j = 0; j < n; ++j) {
        const int32_t idx = (p[j].name != NULL) ? pf_index(p[j].name) : -1;
        if (idx < 0) {
            snprintf(err, err_len, "%s: the drive has no parameter '%s'", path,
                     (p[j].name != NULL) ? p[j].name : "(null)");
            return -1;
        }
        const params_desc_t *d = params_desc(idx);
        uint32_t bits;
        if (d->type == PARAMS_INT) {
            if (!(p[j].value == floor(p[j].value)) || fabs(p[j].value) > 2147483647.0) {
                snprintf(err, err_len, "%s: %s = %.9g is not a whole number", path, d->name,
                         p[j].value);
                return -1;
            }
            bits = (uint32_t)(int32_t)p[j].value;
        } else {
            bits = wire_f32_bits((float)p[j].value);
        }
        /* the raw image: the reader, not the writer, checks the range (a file may be refused) */
        if (params_set_bits(&set, idx, bits) != SERVO_OK) {
            servo_params_t raw = set;
            if (d->type == PARAMS_INT) {
                *(int32_t *)(void *)((char *)&raw + d->offset) = (int32_t)bits;
            } else {
                *(float *)(void *)((char *)&raw + d->offset) = (float)p[j].value;
            }
            set = raw;
        }
        index[j] = idx;
    }
    return params_file_write_set(path, &set, index, n, NULL, err, err_len);
}

int params_file_write_set(const char *path, const servo_params_t *p, const int32_t *index,
                          int32_t count, const char *comment, char *err, size_t err_len)
{
    const int32_t n = (index != NULL) ? count : params_count();
    for (int32_t j = 0; j < n; ++j) {
        const int32_t idx = (index != NULL) ? index[j] : j;
        if (params_desc(idx) == NULL) {
            snprintf(err, err_len, "%s: no parameter of index %ld", path, (long)idx);
            return -1;
        }
    }
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot write: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "# servo drive parameters: name = value (servo_sim run --params, drive --params)\n");
    if (comment != NULL && comment[0] != '\0') {
        fprintf(f, "# %s\n", comment);
    }
    for (int32_t j = 0; j < n; ++j) {
        const int32_t idx = (index != NULL) ? index[j] : j;
        char v[64];
        pf_value_text(p, idx, v, sizeof v);
        fprintf(f, "%s = %s\n", params_desc(idx)->name, v);
    }
    if (fclose(f) != 0) {
        snprintf(err, err_len, "%s: write failed: %s", path, strerror(errno));
        return -1;
    }
    return 0;
}

static char *pf_trim(char *s)
{
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r')) {
        s[--n] = '\0';
    }
    return s;
}

/* The firmware's refusal of set p: params_check, then (rate given) servo_derive_check. */
static servo_err_t pf_check(const servo_params_t *p, int32_t nominal_rate_hz, int *design)
{
    servo_err_t e = params_check(p);
    *design = 0;
    if (e == SERVO_OK && nominal_rate_hz > 0) {
        e = servo_derive_check(p, servo_derive_rate_hz(p, nominal_rate_hz));
        *design = 1;
    }
    return e;
}

/* The entry of pf whose value, back at its default, makes the set pass (the last such); -1. */
static int32_t pf_culprit(const params_file_t *pf, int32_t nominal_rate_hz)
{
    servo_params_t def;
    params_defaults(&def);
    for (int32_t j = pf->count - 1; j >= 0; --j) {
        servo_params_t cand = pf->set;
        (void)params_set_bits(&cand, pf->index[j], params_get_bits(&def, pf->index[j]));
        int design;
        if (pf_check(&cand, nominal_rate_hz, &design) == SERVO_OK) {
            return j;
        }
    }
    return -1;
}

int params_file_read(const char *path, int32_t nominal_rate_hz, params_file_t *out, char *err,
                     size_t err_len)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    params_file_t pf;
    memset(&pf, 0, sizeof pf);
    params_defaults(&pf.set);
    snprintf(pf.path, sizeof pf.path, "%s", path);
    char line[PF_LINE_MAX];
    long lineno = 0;
    int rc = 0;
    for (;;) {
        const int g = ident_read_line(f, line, sizeof line);
        if (g == -1) {
            break;
        }
        ++lineno;
        if (g == -2) {
            snprintf(err, err_len, "%s:%ld: line too long (at most %d characters)", path, lineno,
                     PF_LINE_MAX - 2);
            rc = -1;
            break;
        }
        char *hash = strchr(line, '#');
        if (hash != NULL) {
            *hash = '\0';
        }
        char *text = pf_trim(line);
        if (*text == '\0') {
            continue;
        }
        char *eq = strchr(text, '=');
        if (eq == NULL) {
            snprintf(err, err_len, "%s:%ld: missing '=' (want name = value)", path, lineno);
            rc = -1;
            break;
        }
        *eq = '\0';
        const char *name = pf_trim(text);
        const char *value = pf_trim(eq + 1);
        if (*name == '\0') {
            snprintf(err, err_len, "%s:%ld: missing parameter name before '='", path, lineno);
            rc = -1;
            break;
        }
        const int32_t idx = pf_index(name);
        if (idx < 0) {
            snprintf(err, err_len, "%s:%ld: unknown parameter '%s'", path, lineno, name);
            rc = -1;
            break;
        }
        int32_t dup = -1;
        for (int32_t j = 0; j < pf.count; ++j) {
            dup = (pf.index[j] == idx) ? j : dup;
        }
        if (dup >= 0) {
            snprintf(err, err_len, "%s:%ld: duplicate '%s' (first set on line %ld)", path, lineno,
                     name, (long)pf.line[dup]);
            rc = -1;
            break;
        }
        const params_desc_t *d = params_desc(idx);
        char *end = NULL;
        errno = 0;
        uint32_t bits = 0u;
        if (d->type == PARAMS_INT) {
            const long v = strtol(value, &end, 10);
            if (*value == '\0' || end == value || *end != '\0') {
                snprintf(err, err_len, "%s:%ld: value of '%s' is not an integer: '%s'", path,
                         lineno, name, value);
                rc = -1;
                break;
            }
            if (errno != 0 || v < (long)d->min || v > (long)d->max) {
                snprintf(err, err_len, "%s:%ld: %s = %s refused by the drive (%s): its range is "
                                       "%g..%g", path, lineno, name, value,
                         servo_err_name(SERVO_E_RANGE), (double)d->min, (double)d->max);
                rc = -1;
                break;
            }
            bits = (uint32_t)(int32_t)v;
        } else {
            const double v = strtod(value, &end);
            if (*value == '\0' || end == value || *end != '\0' || !isfinite(v)) {
                snprintf(err, err_len, "%s:%ld: value of '%s' is not a number: '%s'", path, lineno,
                         name, value);
                rc = -1;
                break;
            }
            bits = wire_f32_bits((float)v);
        }
        const servo_err_t e = params_set_bits(&pf.set, idx, bits);
        if (e != SERVO_OK) {
            snprintf(err, err_len, "%s:%ld: %s = %s refused by the drive (%s): its range is %g..%g",
                     path, lineno, name, value, servo_err_name(e), (double)d->min, (double)d->max);
            rc = -1;
            break;
        }
        if (pf.count >= PARAMS_FILE_MAX) {
            snprintf(err, err_len, "%s:%ld: more than %d parameters", path, lineno,
                     PARAMS_FILE_MAX);
            rc = -1;
            break;
        }
        pf.index[pf.count] = idx;
        pf.line[pf.count] = (int32_t)lineno;
        pf.count++;
    }
    fclose(f);
    if (rc != 0) {
        return -1;
    }
    int design = 0;
    const servo_err_t e = pf_check(&pf.set, nominal_rate_hz, &design);
    if (e != SERVO_OK) {
        const int32_t j = pf_culprit(&pf, nominal_rate_hz);
        const char *what = design ? "the drive's design step" : "the drive's parameter check";
        if (j >= 0) {
            char v[64];
            pf_value_text(&pf.set, pf.index[j], v, sizeof v);
            snprintf(err, err_len, "%s:%ld: %s = %s refused by %s with the rest of the file: %s",
                     path, (long)pf.line[j], params_desc(pf.index[j])->name, v, what,
                     servo_err_name(e));
        } else {
            snprintf(err, err_len, "%s:%ld: the parameter set is refused by %s: %s", path,
                     (pf.count > 0) ? (long)pf.line[pf.count - 1] : lineno, what,
                     servo_err_name(e));
        }
        return -1;
    }
    *out = pf;
    return 0;
}

int params_file_send_order(const params_file_t *pf, int32_t nominal_rate_hz, int32_t *order,
                           char *err, size_t err_len)
{
    servo_params_t cur;
    params_defaults(&cur);
    int32_t done[PARAMS_FILE_MAX] = {0};
    int32_t sent = 0;
    /* Greedy: the first pending parameter (file order) the drive takes now, until none is left;
     * at most count passes of count tries (each pass sends one at least, or stops). */
    for (int32_t pass = 0; pass < pf->count && sent < pf->count; ++pass) {
        int32_t progress = 0;
        for (int32_t j = 0; j < pf->count; ++j) {
            if (done[j]) {
                continue;
            }
            params_value_t v;
            (void)params_get(&pf->set, pf->index[j], &v);
            servo_params_t cand = cur;
            if (params_set(&cand, pf->index[j], &v) != SERVO_OK) {
                continue;
            }
            if (nominal_rate_hz > 0 &&
                servo_derive_check(&cand, servo_derive_rate_hz(&cand, nominal_rate_hz)) != SERVO_OK) {
                continue;
            }
            cur = cand;
            done[j] = 1;
            order[sent++] = pf->index[j];
            progress = 1;
        }
        if (!progress) {
            break;
        }
    }
    if (sent < pf->count) {
        for (int32_t j = 0; j < pf->count; ++j) {
            if (!done[j]) {
                params_value_t v;
                (void)params_get(&pf->set, pf->index[j], &v);
                servo_params_t cand = cur;
                servo_err_t e = params_set(&cand, pf->index[j], &v);
                if (e == SERVO_OK && nominal_rate_hz > 0) {
                    e = servo_derive_check(&cand, servo_derive_rate_hz(&cand, nominal_rate_hz));
                }
                snprintf(err, err_len, "%s:%ld: no order of SET_PARAM frames takes the drive from "
                                       "its defaults to this set: '%s' stays refused (%s)",
                         pf->path, (long)pf->line[j], params_desc(pf->index[j])->name,
                         servo_err_name(e));
                return -1;
            }
        }
    }
    return 0;
}

/* The line of the file that sets parameter name (0: the file does not). */
static long pf_line_of(const params_file_t *pf, const char *name)
{
    const int32_t idx = pf_index(name);
    for (int32_t j = 0; j < pf->count; ++j) {
        if (pf->index[j] == idx) {
            return (long)pf->line[j];
        }
    }
    return 0;
}

int params_file_run_cfg(const params_file_t *pf, double plant_ts_s, sim_run_cfg_t *cfg,
                        char *err, size_t err_len)
{
    const servo_params_t *p = &pf->set;
    const int32_t plant_hz = (int32_t)lround(1.0 / plant_ts_s);
    const int32_t rate = servo_derive_rate_hz(p, plant_hz);
    if (rate != plant_hz) {
        snprintf(err, err_len, "%s:%ld: ctrl_rate_hz = %ld: the simulated plant steps at %ld Hz",
                 pf->path, pf_line_of(pf, "ctrl_rate_hz"), (long)p->ctrl_rate_hz, (long)plant_hz);
        return -1;
    }
    sim_run_cfg_t c = *cfg;
    /* The model as the drive takes it (servo_derive_model: a zero last coefficient past order 2
     * lowers the order). */
    const float a[4] = {p->a1, p->a2, p->a3, p->a4};
    const float b[4] = {p->b1, p->b2, p->b3, p->b4};
    int32_t na = p->model_na;
    int32_t nb = p->model_nb;
    while (na > 2 && a[na - 1] == 0.0f) {
        na -= 1;
    }
    while (nb > 2 && b[nb - 1] == 0.0f) {
        nb -= 1;
    }
    memset(&c.model, 0, sizeof c.model);
    c.model.na = na;
    c.model.nb = nb;
    for (int32_t i = 0; i < SIM_ARX_ORDER_MAX; ++i) {
        c.model.a[i] = (i < na) ? params_file_float_decimal(a[i]) : 0.0;
        c.model.b[i] = (i < nb) ? params_file_float_decimal(b[i]) : 0.0;
    }
    c.model_ts_s = 1.0 / (double)rate;
    c.form = (p->law_form == 1) ? SIM_FORM_18 : ((p->law_form == 2) ? SIM_FORM_PP : SIM_FORM_AUTO);
    c.pole_hz = params_file_float_decimal(p->sliding_pole_hz);
    c.cancel_radius = -1.0; /* the drive always designs at the default radius */
    c.q_filter = p->q_filter;
    c.rho = params_file_float_decimal(p->rho);
    c.eps = params_file_float_decimal(p->eps_mm);
    c.delta = params_file_float_decimal(p->delta_mm);
    c.c1 = params_file_float_decimal(p->c1);
    c.c2 = 1.0;
    c.u_max = params_file_float_decimal(p->cmd_limit_v);
    if (c.law == SIM_LAW_SMRC) {
        c.dstar = params_file_float_decimal(p->dstar_mm);
        c.big_delta = params_file_float_decimal(p->big_delta_mm);
    } else {
        c.dstar = params_file_float_decimal(p->d1star_mm);
        c.big_delta = params_file_float_decimal(p->big_delta1_mm);
    }
    *cfg = c;
    return 0;
}
