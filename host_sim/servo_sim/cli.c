/* SPDX-License-Identifier: MIT */
#include "cli.h"

#include "sim/plant_pmslm.h"
#include "sim/plants.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>

void cli_fail(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "servo_sim %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    exit(CLI_EXIT_USAGE);
}

const char *cli_value(const char *cmd, int argc, char **argv, int *i)
{
    if (*i + 1 >= argc) {
        cli_fail(cmd, "option %s needs a value", argv[*i]);
    }
    *i += 1;
    return argv[*i];
}

double cli_double(const char *cmd, const char *opt, const char *text)
{
    char *end = NULL;
    errno = 0;
    const double x = strtod(text, &end);
    if (end == text || *end != '\0' || errno != 0 || !isfinite(x)) {
        cli_fail(cmd, "%s: '%s' is not a finite number", opt, text);
    }
    return x;
}

int32_t cli_int(const char *cmd, const char *opt, const char *text, int32_t lo, int32_t hi)
{
    char *end = NULL;
    errno = 0;
    const long x = strtol(text, &end, 10);
    if (end == text || *end != '\0' || errno != 0 || x < (long)lo || x > (long)hi) {
        cli_fail(cmd, "%s: '%s' is not an integer in %ld..%ld", opt, text, (long)lo, (long)hi);
    }
    return (int32_t)x;
}

void cli_axis(const char *cmd, const char *assignment)
{
    static pmslm_params_t axis;
    static int have_axis;
    if (!have_axis) {
        pmslm_params_default(&axis);
        have_axis = 1;
    }
    char err[1400];
    if (pmslm_params_set(&axis, assignment, err, sizeof err) != 0) {
        cli_fail(cmd, "--axis: %s", err);
    }
    sim_plant_pmslm_params(&axis);
}

void json_num(FILE *f, double x)
{
    if (isfinite(x)) {
        fprintf(f, "%.9g", x);
    } else {
        fputs("null", f);
    }
}

static void json_key(FILE *f, int *first, const char *key)
{
    fprintf(f, "%s\"%s\": ", *first ? "" : ", ", key);
    *first = 0;
}

void json_kv(FILE *f, int *first, const char *key, double x)
{
    json_key(f, first, key);
    json_num(f, x);
}

void json_ks(FILE *f, int *first, const char *key, const char *s)
{
    json_key(f, first, key);
    fprintf(f, "\"%s\"", s);
}

void json_karr(FILE *f, int *first, const char *key, const double *a, int32_t n)
{
    json_key(f, first, key);
    fputc('[', f);
    for (int32_t i = 0; i < n; ++i) {
        if (i > 0) {
            fputs(", ", f);
        }
        json_num(f, a[i]);
    }
    fputc(']', f);
}
