/* SPDX-License-Identifier: MIT */
/*
 * servoctl's arguments: numbers, each verb's arguments (the parse column of the verb table in
 * commands.c), the options before the command, and scripts, one command per line. Nothing here
 * touches the bus: every argument and script line is checked before anything is sent.
 */
#define _POSIX_C_SOURCE 200809L /* strtok_r with -std=c11 */

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "servoctl_internal.h"

/* ---- numbers ---- */

/* A whole finite decimal number, nothing else on the string. */
bool servoctl_parse_double(const char *s, double *out)
{
    if (s == NULL || *s == '\0') {
        return false;
    }
    char *end = NULL;
    errno = 0;
    const double x = strtod(s, &end);
    if (end == s || *end != '\0' || errno == ERANGE || !isfinite(x)) {
        return false;
    }
    *out = x;
    return true;
}

/* As servoctl_parse_double, also finite as a float (the wire carries f32). */
static bool servoctl_parse_float(const char *s, float *out)
{
    double x;
    if (!servoctl_parse_double(s, &x) || fabs(x) > (double)FLT_MAX) {
        return false;
    }
    *out = (float)x;
    return true;
}

static bool servoctl_parse_int32(const char *s, int32_t *out)
{
    if (s == NULL || *s == '\0') {
        return false;
    }
    char *end = NULL;
    errno = 0;
    const long x = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno == ERANGE || x < INT32_MIN || x > INT32_MAX) {
        return false;
    }
    *out = (int32_t)x;
    return true;
}

/* Shortest decimal that reads back as the same float (so `get` then `set` is exact). */
void servoctl_format_float(float v, char *buf, size_t len)
{
    for (int prec = 6; prec <= 9; ++prec) {
        snprintf(buf, len, "%.*g", prec, (double)v);
        if (strtof(buf, NULL) == v) {
            return;
        }
    }
}

static int32_t servoctl_param_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, name) == 0) {
            return i;
        }
    }
    return -1;
}

/* ---- messages ---- */

void servoctl_where(FILE *err, int32_t line)
{
    if (line > 0) {
        fprintf(err, "servoctl: line %d: ", (int)line);
    } else {
        fprintf(err, "servoctl: ");
    }
}

/* ---- each verb's arguments ---- */

/* Seconds of log and wait: finite, 0 .. a day (log: more than 0). */
static bool servoctl_parse_seconds(const char *s, bool allow_zero, double *out)
{
    double x;
    if (!servoctl_parse_double(s, &x) || x < 0.0 || x > SERVOCTL_SECONDS_MAX || (!allow_zero && x == 0.0)) {
        return false;
    }
    *out = x;
    return true;
}

bool servoctl_args_move(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)argc;
    (void)err;
    if (!servoctl_parse_float(argv[0], &c->f[0])) {
        *bad = argv[0];
    }
    return true;
}

bool servoctl_args_track(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)err;
    for (int32_t i = 0; i < argc && *bad == NULL; ++i) {
        if (!servoctl_parse_float(argv[i], &c->f[i])) {
            *bad = argv[i];
        }
    }
    c->has_offset = argc == 3;
    return true;
}

bool servoctl_args_gains(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)argc;
    (void)err;
    /* Outside what SET_GAINS carries the codec would saturate silently: refuse here instead. */
    const double max[3] = {SERVOCTL_RHO_MAX, SERVOCTL_GAIN_MAX, SERVOCTL_GAIN_MAX};
    for (int32_t i = 0; i < 3 && *bad == NULL; ++i) {
        if (!servoctl_parse_float(argv[i], &c->f[i]) || c->f[i] < 0.0f || (double)c->f[i] > max[i]) {
            *bad = argv[i];
        }
    }
    return true;
}

/* get and set: NAME, one of the drive's parameters. */
bool servoctl_args_get(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)argc;
    (void)bad;
    c->index = servoctl_param_index(argv[0]);
    if (c->index < 0) {
        servoctl_where(err, c->line);
        fprintf(err, "no parameter '%s' (servoctl %s --help lists them)\n", argv[0], c->verb->name);
        return false;
    }
    return true;
}

/* NAME VALUE, VALUE of the parameter's type. */
bool servoctl_args_set(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    if (!servoctl_args_get(c, argc, argv, bad, err)) {
        return false;
    }
    c->value.type = params_desc(c->index)->type;
    const bool ok = (c->value.type == PARAMS_INT) ? servoctl_parse_int32(argv[1], &c->value.i)
                                                  : servoctl_parse_float(argv[1], &c->value.f);
    if (!ok) {
        servoctl_where(err, c->line);
        fprintf(err, "%s is %s: bad value '%s'\n", argv[0],
                (c->value.type == PARAMS_INT) ? "an integer" : "a number", argv[1]);
        return false;
    }
    return true;
}

bool servoctl_args_restore(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)err;
    if (argc == 1) {
        if (strcmp(argv[0], "defaults") == 0) {
            c->source = 1u;
        } else if (strcmp(argv[0], "nvm") != 0) {
            *bad = argv[0];
        }
    }
    return true;
}

bool servoctl_args_log(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)argc;
    (void)err;
    if (!servoctl_parse_seconds(argv[0], false, &c->seconds)) {
        *bad = argv[0];
    } else if (strlen(argv[1]) >= sizeof c->file) {
        *bad = argv[1];
    } else {
        strcpy(c->file, argv[1]);
    }
    return true;
}

bool servoctl_args_script(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)argc;
    (void)err;
    if (strlen(argv[0]) >= sizeof c->file) {
        *bad = argv[0];
    } else {
        strcpy(c->file, argv[0]);
    }
    return true;
}

bool servoctl_args_wait(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)argc;
    (void)err;
    if (!servoctl_parse_seconds(argv[0], true, &c->seconds)) {
        *bad = argv[0];
    }
    return true;
}

/* ---- one command, a script ---- */

/* The arguments of one verb into c; false (message on err) on a bad one. */
bool servoctl_parse_args(const servoctl_verb_t *v, int32_t argc, char *const argv[], int32_t line,
                         servoctl_cmd_t *c, FILE *err)
{
    memset(c, 0, sizeof *c);
    c->verb = v;
    c->line = line;
    if (argc < v->min_args || argc > v->max_args) {
        servoctl_where(err, line);
        fprintf(err, "%s takes %s%s\n", v->name, (v->args[0] != '\0') ? v->args : "no arguments",
                (line > 0) ? "" : " (servoctl --help)");
        return false;
    }
    const char *bad = NULL;
    if (v->parse != NULL && !v->parse(c, argc, argv, &bad, err)) {
        return false;
    }
    if (bad != NULL) {
        servoctl_where(err, line);
        fprintf(err, "%s: bad argument '%s' (%s %s)\n", v->name, bad, v->name, v->args);
        return false;
    }
    return true;
}

bool servoctl_plan_push(servoctl_plan_t *p, const servoctl_cmd_t *c)
{
    if (p->count == p->cap) {
        const int32_t cap = (p->cap == 0) ? 16 : p->cap * 2;
        servoctl_cmd_t *grown = realloc(p->cmds, (size_t)cap * sizeof *grown);
        if (grown == NULL) {
            return false;
        }
        p->cmds = grown;
        p->cap = cap;
    }
    p->cmds[p->count++] = *c;
    return true;
}

/* Every line of a script into p: false (line number on err) at the first bad one, nothing sent. */
bool servoctl_parse_script(FILE *f, const char *name, servoctl_plan_t *p, FILE *err)
{
    char buf[SERVOCTL_LINE_MAX];
    int32_t line = 0;
    while (fgets(buf, sizeof buf, f) != NULL) {
        line += 1;
        const size_t n = strlen(buf);
        if (n == sizeof buf - 1 && buf[n - 1] != '\n' && !feof(f)) {
            servoctl_where(err, line);
            fprintf(err, "%s: line longer than %d characters\n", name, SERVOCTL_LINE_MAX - 2);
            return false;
        }
        char *hash = strchr(buf, '#');
        if (hash != NULL) {
            *hash = '\0'; /* a comment runs to the end of the line */
        }
        char *argv[SERVOCTL_ARGS_MAX + 1];
        int32_t argc = 0;
        char *save = NULL;
        for (char *tok = strtok_r(buf, " \t\r\n", &save); tok != NULL; tok = strtok_r(NULL, " \t\r\n", &save)) {
            if (argc == SERVOCTL_ARGS_MAX + 1) {
                break;
            }
            argv[argc++] = tok;
        }
        if (argc == 0) {
            continue;
        }
        const servoctl_verb_t *v = servoctl_find_verb(argv[0], true);
        if (v == NULL || v->exec == NULL) { /* exec NULL: script */
            servoctl_where(err, line);
            fprintf(err, "%s: %s '%s'\n", name, (v == NULL) ? "unknown command" : "no nested scripts:", argv[0]);
            return false;
        }
        servoctl_cmd_t c;
        if (!servoctl_parse_args(v, argc - 1, argv + 1, line, &c, err)) {
            return false;
        }
        if (!servoctl_plan_push(p, &c)) {
            servoctl_where(err, line);
            fprintf(err, "out of memory\n");
            return false;
        }
    }
    if (ferror(f)) {
        fprintf(err, "servoctl: %s: read error\n", name);
        return false;
    }
    return true;
}

/* ---- the options ---- */

/* The value of option argv[*i] given as "--opt VALUE" or "--opt=VALUE"; NULL when missing. */
static const char *servoctl_opt_value(int argc, char *const argv[], int *i, const char *opt)
{
    const size_t n = strlen(opt);
    if (strncmp(argv[*i], opt, n) != 0) {
        return NULL;
    }
    if (argv[*i][n] == '=') {
        return argv[*i] + n + 1;
    }
    if (argv[*i][n] == '\0' && *i + 1 < argc) {
        *i += 1;
        return argv[*i];
    }
    return NULL;
}

static bool servoctl_is_opt(const char *arg, const char *opt)
{
    const size_t n = strlen(opt);
    return strncmp(arg, opt, n) == 0 && (arg[n] == '\0' || arg[n] == '=');
}

int servoctl_usage_error(FILE *err, const char *what, const char *arg)
{
    fprintf(err, "servoctl: %s%s%s (servoctl --help)\n", what, (arg != NULL) ? " " : "", (arg != NULL) ? arg : "");
    return SERVOCTL_EXIT_USAGE;
}

/* The options before the command into o: the command's index in argv, or -1 with *rc the exit
 * status (0 after --help, 2 after a message on err). */
int servoctl_parse_options(int argc, char *const argv[], servoctl_options_t *o, const servoctl_env_t *env, int *rc)
{
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; ++i) {
        const char *a = argv[i];
        const char *val;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            servoctl_usage(env->out);
            *rc = SERVOCTL_EXIT_OK;
            return -1;
        } else if (servoctl_is_opt(a, "--iface")) {
            val = servoctl_opt_value(argc, argv, &i, "--iface");
            if (val == NULL || val[0] == '\0' || strlen(val) >= 16) {
                *rc = servoctl_usage_error(env->err, "--iface needs an interface name (< 16 characters)", NULL);
                return -1;
            }
            o->iface = val;
        } else if (servoctl_is_opt(a, "--node")) {
            val = servoctl_opt_value(argc, argv, &i, "--node");
            if (!servoctl_parse_int32(val, &o->node) || o->node < 1 || o->node > 63) {
                *rc = servoctl_usage_error(env->err, "--node needs an integer 1..63, not", (val != NULL) ? val : "nothing");
                return -1;
            }
        } else if (servoctl_is_opt(a, "--timeout")) {
            val = servoctl_opt_value(argc, argv, &i, "--timeout");
            if (!servoctl_parse_double(val, &o->timeout_s) || !(o->timeout_s > 0.0) || o->timeout_s > SERVOCTL_TIMEOUT_MAX_S) {
                *rc = servoctl_usage_error(env->err, "--timeout needs seconds in (0, 3600], not",
                                           (val != NULL) ? val : "nothing");
                return -1;
            }
        } else {
            *rc = servoctl_usage_error(env->err, "unknown option", a);
            return -1;
        }
    }
    if (i >= argc) {
        servoctl_usage(env->err);
        *rc = SERVOCTL_EXIT_USAGE;
        return -1;
    }
    return i;
}
