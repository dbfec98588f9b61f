/* SPDX-License-Identifier: MIT */
#include "sim/disturbance.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "servo/fmath.h"

double dist_paper_xi(int32_t k, int32_t period_n)
{
    /* The project's sine (not libm) so host and target traces agree bit for bit. */
    const int32_t n = (period_n > 0) ? period_n : 400;
    const float turns = (float)(k % n) / (float)n;
    const double periodic = 2.0 * (double)fmath_sin_turns(turns);
    const int32_t flips = k / 20 + k / 400;
    const double sign = (flips % 2 == 0) ? 1.0 : -1.0;
    const double m = (double)(k % 20) - 9.5;
    const double sgn = (m > 0.0) ? 1.0 : -1.0; /* m is never 0 */
    return periodic + 0.1 * sign * (0.7 * sgn + 0.3);
}

double dist_paper_xi_repeat(int32_t k, int32_t period_n)
{
    const int32_t n = (period_n > 0) ? period_n : 400;
    const float turns = (float)(k % n) / (float)n;
    const double periodic = 2.0 * (double)fmath_sin_turns(turns);
    const double sign = ((k / 20) % 2 == 0) ? 1.0 : -1.0;
    const double sgn = ((double)(k % 20) - 9.5 > 0.0) ? 1.0 : -1.0;
    return periodic + 0.1 * sign * (0.7 * sgn + 0.3);
}

static int dist_load_csv(const char *path, disturbance_t *d, char *err, size_t err_len)
{
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    size_t cap = 1024;
    size_t n = 0;
    double *v = malloc(cap * sizeof *v);
    char line[512];
    long lineno = 0;
    int rc = 0;
    /* fgets writes a NUL at the buffer's end only when the line fills it (not strlen: the line
     * may hold a NUL byte). */
    while (v != NULL && (line[sizeof line - 1] = 'x', fgets(line, sizeof line, f)) != NULL) {
        lineno++;
        if (line[sizeof line - 1] == '\0' && line[sizeof line - 2] != '\n') {
            const int c = fgetc(f);
            if (c != EOF) { /* longer than the buffer: its rest would read as another value */
                snprintf(err, err_len, "%s:%ld: line longer than %d characters", path, lineno, (int)sizeof line - 2);
                rc = -1;
                break;
            }
        }
        char *p = line;
        while (*p == ' ' || *p == '\t') {
            p++;
        }
        if (*p == '\n' || *p == '\r' || *p == '\0' || *p == '#') {
            continue; /* blank lines and comments are allowed */
        }
        char *end = NULL;
        errno = 0;
        const double x = strtod(p, &end);
        while (end != NULL && (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n')) {
            end++;
        }
        if (end == p || errno != 0 || (end != NULL && *end != '\0') || !isfinite(x)) {
            line[strcspn(line, "\r\n")] = '\0';
            snprintf(err, err_len, "%s:%ld: not a finite number: '%s'", path, lineno, line);
            rc = -1;
            break;
        }
        if (n == cap) {
            cap *= 2;
            double *nv = realloc(v, cap * sizeof *nv);
            if (nv == NULL) {
                break;
            }
            v = nv;
        }
        v[n++] = x;
    }
    fclose(f);
    if (v == NULL) {
        snprintf(err, err_len, "%s: out of memory", path);
        return -1;
    }
    if (rc == 0 && n == 0) {
        snprintf(err, err_len, "%s:%ld: no values in file", path, lineno);
        rc = -1;
    }
    if (rc != 0) {
        free(v);
        return -1;
    }
    d->kind = DIST_CSV;
    d->values = v;
    d->count = n;
    return 0;
}

int dist_parse(const char *spec, int32_t period_n, disturbance_t *d, char *err, size_t err_len)
{
    disturbance_t out = {DIST_NONE, period_n, NULL, 0};
    if (strcmp(spec, "none") == 0) {
        *d = out;
        return 0;
    }
    if (strcmp(spec, "paper") == 0) {
        out.kind = DIST_PAPER;
        *d = out;
        return 0;
    }
    if (strcmp(spec, "paper-repeat") == 0) {
        out.kind = DIST_PAPER_REPEAT;
        *d = out;
        return 0;
    }
    if (strncmp(spec, "csv:", 4) == 0) {
        if (dist_load_csv(spec + 4, &out, err, err_len) != 0) {
            return -1;
        }
        out.period_n = period_n;
        *d = out;
        return 0;
    }
    snprintf(err, err_len, "--disturbance: '%s' is not none, paper, paper-repeat or csv:FILE",
             spec);
    return -1;
}

double dist_at(const disturbance_t *d, int32_t k)
{
    switch (d->kind) {
    case DIST_PAPER:
        return dist_paper_xi(k, d->period_n);
    case DIST_PAPER_REPEAT:
        return dist_paper_xi_repeat(k, d->period_n);
    case DIST_CSV:
        return d->values[(size_t)k % d->count];
    case DIST_NONE:
    default:
        return 0.0;
    }
}

void dist_free(disturbance_t *d)
{
    free(d->values);
    d->values = NULL;
    d->count = 0;
}
