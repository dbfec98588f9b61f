/* SPDX-License-Identifier: MIT */
/*
 * servoctl's core: the command line, the script parser and each command as the frames it sends
 * and the answer it waits for. Frames are built and read only by the firmware's codec
 * (can_codec.h); parameter names and types come from the firmware's own table (params.h).
 */
#define _POSIX_C_SOURCE 200809L /* strtok_r with -std=c11 */

#include "servoctl.h"

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"
#include "servo/app/servo_fault.h"
#include "servo/servo_err.h"

#define SERVOCTL_LINE_MAX 1024
#define SERVOCTL_ARGS_MAX 8
#define SERVOCTL_FILE_MAX 512
#define SERVOCTL_SECONDS_MAX 86400.0 /* a day: longer is a typo, not a plan */
#define SERVOCTL_TIMEOUT_MAX_S 3600.0
#define SERVOCTL_LIVE_PERIOD_US 100000 /* the live log line: ten refreshes a second */
#define SERVOCTL_GAIN_MAX (16777215.0 * 1e-6) /* u24 x 1e-6 mm: the largest eps/delta SET_GAINS carries */
#define SERVOCTL_RHO_MAX (65535.0 * 1e-4)     /* u16 x 1e-4: the largest rho SET_GAINS carries */
#define SERVOCTL_DRAIN_MAX 4096 /* frames read before a GET_STATUS: more than a socket's receive queue holds */

typedef enum {
    SERVOCTL_ENABLE,
    SERVOCTL_DISABLE,
    SERVOCTL_HOLD,
    SERVOCTL_MOVE,
    SERVOCTL_TRACK,
    SERVOCTL_GAINS,
    SERVOCTL_GET,
    SERVOCTL_SET,
    SERVOCTL_SAVE,
    SERVOCTL_RESTORE,
    SERVOCTL_STATUS,
    SERVOCTL_CLEAR,
    SERVOCTL_ESTOP,
    SERVOCTL_LOG,
    SERVOCTL_SCRIPT,
    SERVOCTL_WAIT
} servoctl_kind_t;

/* One verb of the command line (and of scripts). */
typedef struct {
    const char *name;
    servoctl_kind_t kind;
    int32_t min_args, max_args;
    const char *args;
    const char *help;
} servoctl_verb_t;

static const servoctl_verb_t k_verbs[] = {
    {"enable", SERVOCTL_ENABLE, 0, 0, "", "ENABLE: DISABLED -> HOLD at the measured position"},
    {"disable", SERVOCTL_DISABLE, 0, 0, "", "DISABLE: amplifier off (any state)"},
    {"hold", SERVOCTL_HOLD, 0, 0, "", "SET_MODE 1: stop smoothly and hold (enabled states)"},
    {"move", SERVOCTL_MOVE, 1, 1, "MM", "MOVE_TO MM: position from any enabled state (not from DISABLED)"},
    {"track", SERVOCTL_TRACK, 2, 3, "AMP_MM FREQ_HZ [OFFSET_MM]",
     "[SET_TRACKING_OFFSET,] SET_TRACKING, SET_MODE 3 (holds first when already tracking)"},
    {"gains", SERVOCTL_GAINS, 3, 3, "RHO EPS_MM DELTA_MM", "SET_GAINS: the reaching law, one atomic swap"},
    {"get", SERVOCTL_GET, 1, 1, "NAME", "GET_PARAM: prints NAME=VALUE"},
    {"set", SERVOCTL_SET, 2, 2, "NAME VALUE", "SET_PARAM (type from the drive's parameter table)"},
    {"save", SERVOCTL_SAVE, 0, 0, "", "SAVE the parameters to NVM (disabled only)"},
    {"restore", SERVOCTL_RESTORE, 0, 1, "[defaults]", "RESTORE from NVM, or the defaults (disabled only)"},
    {"status", SERVOCTL_STATUS, 0, 0, "", "GET_STATUS: state, faults, flags, position and error"},
    {"clear", SERVOCTL_CLEAR, 0, 0, "", "CLEAR_FAULTS: FAULT -> DISABLED"},
    {"estop", SERVOCTL_ESTOP, 0, 0, "", "ESTOP: disable at once, latch the estop fault"},
    {"log", SERVOCTL_LOG, 2, 2, "SECONDS FILE|-", "heartbeats and telemetry to CSV, KEEPALIVE every 0.1 s"},
    {"script", SERVOCTL_SCRIPT, 1, 1, "FILE|-", "one command per line, wait SECONDS, # comments; KEEPALIVE every 0.1 s"},
};
#define SERVOCTL_VERBS ((int32_t)(sizeof k_verbs / sizeof k_verbs[0]))

static const servoctl_verb_t k_wait_verb = {"wait", SERVOCTL_WAIT, 1, 1, "SECONDS",
                                            "(scripts only) wait, KEEPALIVE still sent"};

/* One parsed command, ready to execute (every number already checked). */
typedef struct {
    servoctl_kind_t kind;
    int32_t line;          /* script line, 0 on the command line */
    float f[3];            /* move: target; track: amp, freq, offset; gains: rho, eps, delta */
    bool has_offset;
    int32_t index;         /* get, set */
    params_value_t value;  /* set */
    uint16_t source;       /* restore: 0 NVM, 1 defaults */
    double seconds;        /* log, wait */
    char file[SERVOCTL_FILE_MAX]; /* log */
} servoctl_cmd_t;

/* A list of commands (one for the command line, one per line for a script). */
typedef struct {
    servoctl_cmd_t *cmds;
    int32_t count, cap;
    bool is_script;
} servoctl_plan_t;

/* One connection's state while executing. */
typedef struct {
    const servoctl_io_t *io;
    const servoctl_env_t *env;
    const char *iface;
    uint16_t node;
    int64_t timeout_us;
    bool keepalive;            /* feed the watchdog while waiting (script, log) */
    int64_t next_keepalive_us;
    int32_t line;              /* script line being executed, for messages */
} servoctl_session_t;

/* ---- names ---- */

const char *servoctl_state_name(uint16_t state)
{
    switch (state) {
    case SERVO_STATE_DISABLED: return "DISABLED";
    case SERVO_STATE_HOLD: return "HOLD";
    case SERVO_STATE_POSITIONING: return "POSITIONING";
    case SERVO_STATE_TRACKING: return "TRACKING";
    case SERVO_STATE_STOPPING: return "STOPPING";
    case SERVO_STATE_FAULT: return "FAULT";
    default: return "?";
    }
}

const char *servoctl_flag_name(uint16_t bit)
{
    switch (bit) {
    case SERVO_FLAG_BAND: return "band";
    case SERVO_FLAG_SMRC: return "smrc";
    case SERVO_FLAG_MOVE_DONE: return "move_done";
    case SERVO_FLAG_DEFAULTS: return "defaults";
    case SERVO_FLAG_BUS_OFF: return "bus_off";
    case SERVO_FLAG_TRK_READY: return "trk_ready";
    case SERVO_FLAG_WATCHDOG: return "watchdog";
    case SERVO_FLAG_METER: return "meter";
    default: return "?";
    }
}

static const char *servoctl_cmd_name(uint16_t cmd)
{
    const can_codec_msg_t *m = can_codec_find(cmd);
    return (m != NULL) ? m->name : "?";
}

/* ---- usage ---- */

void servoctl_usage(FILE *f)
{
    fprintf(f, "usage: servoctl [--iface IFACE] [--node N] [--timeout S] COMMAND [ARGS]\n"
               "  --iface IFACE  SocketCAN interface (default " SERVOCTL_DEFAULT_IFACE
               "; vcan0 for the simulated drive)\n"
               "  --node N       drive node ID 1..63 (default 1)\n"
               "  --timeout S    seconds to wait for each answer (default 1)\n"
               "commands:\n");
    for (int32_t i = 0; i < SERVOCTL_VERBS; ++i) {
        char head[64];
        snprintf(head, sizeof head, "%s %s", k_verbs[i].name, k_verbs[i].args);
        fprintf(f, "  %-34s %s\n", head, k_verbs[i].help);
    }
    fprintf(f, "  COMMAND --help                     that command's usage\n"
               "exit status: 0 done, 1 refused by the drive (reason printed), 2 usage (nothing sent),\n"
               "             3 no answer before the timeout, or no such interface\n");
}

static void servoctl_verb_usage(FILE *f, const servoctl_verb_t *v)
{
    fprintf(f, "usage: servoctl [--iface IFACE] [--node N] [--timeout S] %s %s\n  %s\n", v->name, v->args,
            v->help);
    if (v->kind == SERVOCTL_GET || v->kind == SERVOCTL_SET) {
        fprintf(f, "parameters (the drive's table):\n");
        for (int32_t i = 0; i < params_count(); ++i) {
            const params_desc_t *d = params_desc(i);
            fprintf(f, "  %-18s %s  %-7s %g .. %g (default %g)%s\n", d->name,
                    (d->type == PARAMS_INT) ? "i32" : "f32", d->unit, (double)d->min, (double)d->max,
                    (double)d->def, ((d->flags & PARAMS_DISABLED_ONLY) != 0u) ? ", disabled only" : "");
        }
    }
}

/* ---- numbers ---- */

/* A whole finite decimal number, nothing else on the string. */
static bool servoctl_parse_double(const char *s, double *out)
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
static void servoctl_format_float(float v, char *buf, size_t len)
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

/* ---- parsing ---- */

static void servoctl_where(FILE *err, int32_t line)
{
    if (line > 0) {
        fprintf(err, "servoctl: line %d: ", (int)line);
    } else {
        fprintf(err, "servoctl: ");
    }
}

static const servoctl_verb_t *servoctl_find_verb(const char *name, bool in_script)
{
    for (int32_t i = 0; i < SERVOCTL_VERBS; ++i) {
        if (strcmp(k_verbs[i].name, name) == 0) {
            return &k_verbs[i];
        }
    }
    return (in_script && strcmp(name, k_wait_verb.name) == 0) ? &k_wait_verb : NULL;
}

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

/* The arguments of one verb into c; false (message on err) on a bad one. */
static bool servoctl_parse_args(const servoctl_verb_t *v, int32_t argc, char *const argv[], int32_t line,
                                servoctl_cmd_t *c, FILE *err)
{
    memset(c, 0, sizeof *c);
    c->kind = v->kind;
    c->line = line;
    if (argc < v->min_args || argc > v->max_args) {
        servoctl_where(err, line);
        fprintf(err, "%s takes %s%s\n", v->name, (v->args[0] != '\0') ? v->args : "no arguments",
                (line > 0) ? "" : " (servoctl --help)");
        return false;
    }
    const char *bad = NULL;
    switch (v->kind) {
    case SERVOCTL_MOVE:
        if (!servoctl_parse_float(argv[0], &c->f[0])) {
            bad = argv[0];
        }
        break;
    case SERVOCTL_TRACK:
        for (int32_t i = 0; i < argc && bad == NULL; ++i) {
            if (!servoctl_parse_float(argv[i], &c->f[i])) {
                bad = argv[i];
            }
        }
        c->has_offset = argc == 3;
        break;
    case SERVOCTL_GAINS: {
        /* Outside what SET_GAINS carries the codec would saturate silently: refuse here instead. */
        const double max[3] = {SERVOCTL_RHO_MAX, SERVOCTL_GAIN_MAX, SERVOCTL_GAIN_MAX};
        for (int32_t i = 0; i < 3 && bad == NULL; ++i) {
            if (!servoctl_parse_float(argv[i], &c->f[i]) || c->f[i] < 0.0f || (double)c->f[i] > max[i]) {
                bad = argv[i];
            }
        }
        break;
    }
    case SERVOCTL_GET:
    case SERVOCTL_SET: {
        c->index = servoctl_param_index(argv[0]);
        if (c->index < 0) {
            servoctl_where(err, line);
            fprintf(err, "no parameter '%s' (servoctl %s --help lists them)\n", argv[0], v->name);
            return false;
        }
        if (v->kind == SERVOCTL_SET) {
            c->value.type = params_desc(c->index)->type;
            const bool ok = (c->value.type == PARAMS_INT) ? servoctl_parse_int32(argv[1], &c->value.i)
                                                          : servoctl_parse_float(argv[1], &c->value.f);
            if (!ok) {
                servoctl_where(err, line);
                fprintf(err, "%s is %s: bad value '%s'\n", argv[0],
                        (c->value.type == PARAMS_INT) ? "an integer" : "a number", argv[1]);
                return false;
            }
        }
        break;
    }
    case SERVOCTL_RESTORE:
        if (argc == 1) {
            if (strcmp(argv[0], "defaults") == 0) {
                c->source = 1u;
            } else if (strcmp(argv[0], "nvm") != 0) {
                bad = argv[0];
            }
        }
        break;
    case SERVOCTL_LOG:
        if (!servoctl_parse_seconds(argv[0], false, &c->seconds)) {
            bad = argv[0];
        } else if (strlen(argv[1]) >= sizeof c->file) {
            bad = argv[1];
        } else {
            strcpy(c->file, argv[1]);
        }
        break;
    case SERVOCTL_SCRIPT:
        if (strlen(argv[0]) >= sizeof c->file) {
            bad = argv[0];
        } else {
            strcpy(c->file, argv[0]);
        }
        break;
    case SERVOCTL_WAIT:
        if (!servoctl_parse_seconds(argv[0], true, &c->seconds)) {
            bad = argv[0];
        }
        break;
    default:
        break;
    }
    if (bad != NULL) {
        servoctl_where(err, line);
        fprintf(err, "%s: bad argument '%s' (%s %s)\n", v->name, bad, v->name, v->args);
        return false;
    }
    return true;
}

static bool servoctl_plan_push(servoctl_plan_t *p, const servoctl_cmd_t *c)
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
static bool servoctl_parse_script(FILE *f, const char *name, servoctl_plan_t *p, FILE *err)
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
        if (v == NULL || v->kind == SERVOCTL_SCRIPT) {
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

/* ---- the bus ---- */

static int64_t servoctl_now(const servoctl_session_t *s) { return s->io->now_us(s->io->ctx); }

static bool servoctl_interrupted(const servoctl_session_t *s)
{
    return s->env->interrupted != NULL && *s->env->interrupted != 0;
}

/* A command frame; a full transmit queue (ENOBUFS on a flooded bus) is retried for the timeout. */
static bool servoctl_send(servoctl_session_t *s, const can_cmd_t *c)
{
    hal_can_frame_t f;
    can_codec_encode_cmd(s->node, c, &f);
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    while (!s->io->send(s->io->ctx, &f)) {
        hal_can_frame_t drop;
        if (servoctl_now(s) >= deadline || servoctl_interrupted(s) || s->io->recv(s->io->ctx, &drop, 1) < 0) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "cannot send %s on %s\n", servoctl_cmd_name(c->cmd), s->iface);
            return false;
        }
    }
    return true;
}

/* KEEPALIVE when one is due (script, log): the drive's watchdog is fed only by commands and these.
 * One that the queue refuses is not retried: the next is due in 0.1 s. */
static void servoctl_keepalive_due(servoctl_session_t *s)
{
    if (!s->keepalive) {
        return;
    }
    const int64_t now = servoctl_now(s);
    if (now < s->next_keepalive_us) {
        return;
    }
    hal_can_frame_t f;
    const can_cmd_t k = {.cmd = CAN_CMD_KEEPALIVE};
    can_codec_encode_cmd(s->node, &k, &f);
    (void)s->io->send(s->io->ctx, &f);
    s->next_keepalive_us = now + SERVOCTL_KEEPALIVE_PERIOD_US;
}

/* The next frame of our node before deadline_us: 1 frame, 0 deadline passed, -1 failure (printed). */
static int servoctl_recv(servoctl_session_t *s, int64_t deadline_us, hal_can_frame_t *f)
{
    for (;;) {
        if (servoctl_interrupted(s)) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "interrupted\n");
            return -1;
        }
        servoctl_keepalive_due(s);
        const int64_t now = servoctl_now(s);
        if (now >= deadline_us) {
            return 0;
        }
        int64_t wait_us = deadline_us - now;
        if (s->keepalive && s->next_keepalive_us - now < wait_us) {
            wait_us = s->next_keepalive_us - now;
        }
        const int64_t wait_ms = (wait_us + 999) / 1000; /* rounded up: a 0 ms wait would spin */
        const int r = s->io->recv(s->io->ctx, f, (wait_ms > INT_MAX) ? INT_MAX : (int)wait_ms);
        if (r < 0) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "receive failed on %s\n", s->iface);
            return -1;
        }
        if (r > 0 && f->id <= 0x7FFu && (f->id >> CAN_CODEC_CMD_BITS) == s->node) {
            return 1;
        }
    }
}

static int servoctl_no_answer(servoctl_session_t *s, uint16_t cmd)
{
    servoctl_where(s->env->err, s->line);
    fprintf(s->env->err, "no answer from node %u on %s to %s within %g s\n", (unsigned)s->node, s->iface,
            servoctl_cmd_name(cmd), (double)s->timeout_us * 1e-6);
    return SERVOCTL_EXIT_NO_ANSWER;
}

static int servoctl_refused(servoctl_session_t *s, const can_reply_t *r)
{
    servoctl_where(s->env->err, s->line);
    fprintf(s->env->err, "%s refused: %s (state=%s)\n", servoctl_cmd_name(r->cmd),
            servo_err_name((servo_err_t)r->reason), servoctl_state_name(r->state));
    return SERVOCTL_EXIT_REFUSED;
}

/* Send c and wait for the REPLY carrying its cmd byte: 0 with *r filled (accepted or not), else 3. */
static int servoctl_request(servoctl_session_t *s, const can_cmd_t *c, can_reply_t *r)
{
    if (!servoctl_send(s, c)) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    hal_can_frame_t f;
    int got;
    while ((got = servoctl_recv(s, deadline, &f)) > 0) {
        if ((f.id & CAN_CODEC_CMD_MASK) != CAN_CMD_REPLY) {
            continue;
        }
        can_codec_decode_reply(&f, r);
        if (r->cmd == c->cmd) {
            return SERVOCTL_EXIT_OK;
        }
    }
    return (got < 0) ? SERVOCTL_EXIT_NO_ANSWER : servoctl_no_answer(s, c->cmd);
}

/* A command answered by a REPLY: 0 accepted, 1 refused (reason printed), 3 no answer. */
static int servoctl_simple(servoctl_session_t *s, const can_cmd_t *c, can_reply_t *r)
{
    const int rc = servoctl_request(s, c, r);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    return (r->reason != (uint16_t)SERVO_OK) ? servoctl_refused(s, r) : SERVOCTL_EXIT_OK;
}

static void servoctl_ok(servoctl_session_t *s, const can_reply_t *r)
{
    fprintf(s->env->out, "ok state=%s\n", servoctl_state_name(r->state));
}

/* ---- commands ---- */

/* A configuration command of `track`; refused while tracking (servo_cfg), so hold first then retry. */
static int servoctl_track_config(servoctl_session_t *s, const can_cmd_t *c, bool *held)
{
    can_reply_t r;
    int rc = servoctl_request(s, c, &r);
    if (rc == SERVOCTL_EXIT_OK && r.reason == (uint16_t)SERVO_E_STATE && r.state == SERVO_STATE_TRACKING && !*held) {
        const can_cmd_t hold = {.cmd = CAN_CMD_SET_MODE, .mode = 1u};
        can_reply_t hr;
        rc = servoctl_simple(s, &hold, &hr);
        if (rc != SERVOCTL_EXIT_OK) {
            return rc;
        }
        *held = true;
        rc = servoctl_request(s, c, &r);
    }
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    return (r.reason != (uint16_t)SERVO_OK) ? servoctl_refused(s, &r) : SERVOCTL_EXIT_OK;
}

static int servoctl_track(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    bool held = false;
    int rc;
    if (cmd->has_offset) {
        const can_cmd_t off = {.cmd = CAN_CMD_SET_TRACKING_OFFSET, .f0 = cmd->f[2]};
        if ((rc = servoctl_track_config(s, &off, &held)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
    }
    const can_cmd_t trk = {.cmd = CAN_CMD_SET_TRACKING, .f0 = cmd->f[0], .f1 = cmd->f[1]};
    if ((rc = servoctl_track_config(s, &trk, &held)) != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const can_cmd_t mode = {.cmd = CAN_CMD_SET_MODE, .mode = 3u};
    can_reply_t r;
    if ((rc = servoctl_simple(s, &mode, &r)) == SERVOCTL_EXIT_OK) {
        servoctl_ok(s, &r);
    }
    return rc;
}

static void servoctl_put_words(FILE *f, uint16_t bits, int32_t nbits, const char *(*name)(uint16_t))
{
    if (bits == 0u) {
        fputs("none", f);
        return;
    }
    bool first = true;
    for (int32_t i = 0; i < nbits; ++i) {
        const uint16_t bit = (uint16_t)(1u << i);
        if ((bits & bit) == 0u) {
            continue;
        }
        const char *n = name(bit);
        if (strcmp(n, "?") == 0) {
            fprintf(f, "%s0x%04x", first ? "" : ",", (unsigned)bit);
        } else {
            fprintf(f, "%s%s", first ? "" : ",", n);
        }
        first = false;
    }
}

/* Tick a came before tick b (the drive's tick counter wraps: compared modulo 2^32). */
static bool servoctl_tick_before(uint32_t a, uint32_t b)
{
    return (uint32_t)(a - b) > UINT32_C(0x7FFFFFFF);
}

/* Read every frame already waiting (0 ms waits, at most SERVOCTL_DRAIN_MAX): none of them can
 * answer a request sent after. *heard, *tick: the last heartbeat of the node among them; frames
 * arrive in the order the drive sent them, so the last is its newest, even across a restart.
 * 0, or -1 on a transport failure (printed). */
static int servoctl_drain(servoctl_session_t *s, bool *heard, uint32_t *tick)
{
    hal_can_frame_t f;
    for (int32_t i = 0; i < SERVOCTL_DRAIN_MAX; ++i) {
        const int r = s->io->recv(s->io->ctx, &f, 0);
        if (r < 0) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "receive failed on %s\n", s->iface);
            return -1;
        }
        if (r == 0) {
            break;
        }
        if (f.id <= 0x7FFu && (f.id >> CAN_CODEC_CMD_BITS) == s->node && (f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb;
            can_codec_decode_heartbeat(&f, &hb);
            *heard = true;
            *tick = hb.tick;
        }
    }
    return 0;
}

/* GET_STATUS is answered by a heartbeat. Not an answer: anything queued before the request
 * (drained first), a heartbeat older than the last one drained (a frame held back on the way),
 * and a TELEM_POS that comes before the answer (it describes an earlier tick). */
static int servoctl_status(servoctl_session_t *s)
{
    bool heard = false;
    uint32_t heard_tick = 0u;
    if (servoctl_drain(s, &heard, &heard_tick) < 0) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    const can_cmd_t c = {.cmd = CAN_CMD_GET_STATUS};
    if (!servoctl_send(s, &c)) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    bool have_hb = false, have_pos = false;
    can_heartbeat_t hb = {0};
    float pos_mm = 0.0f, err_mm = 0.0f;
    hal_can_frame_t f;
    int got = 0;
    while (!(have_hb && have_pos) && (got = servoctl_recv(s, deadline, &f)) > 0) {
        const uint32_t cmd = f.id & CAN_CODEC_CMD_MASK;
        if (cmd == CAN_CMD_HEARTBEAT && !have_hb) {
            can_codec_decode_heartbeat(&f, &hb);
            have_hb = !(heard && servoctl_tick_before(hb.tick, heard_tick));
        } else if (cmd == CAN_CMD_TELEM_POS && have_hb) {
            can_codec_decode_f32_pair(&f, &pos_mm, &err_mm);
            have_pos = true;
        }
    }
    if (got < 0) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    if (!have_hb) {
        return servoctl_no_answer(s, CAN_CMD_GET_STATUS);
    }
    FILE *o = s->env->out;
    fprintf(o, "state=%s faults=", servoctl_state_name(hb.state));
    servoctl_put_words(o, hb.faults, 16, servo_fault_name);
    fputs(" flags=", o);
    servoctl_put_words(o, hb.flags, 8, servoctl_flag_name);
    if (have_pos) {
        fprintf(o, " pos_mm=%.6f err_mm=%.6f", (double)pos_mm, (double)err_mm);
    } else {
        fputs(" pos_mm=n/a err_mm=n/a", o);
    }
    fprintf(o, " tick=%lu\n", (unsigned long)hb.tick);
    return SERVOCTL_EXIT_OK;
}

static int servoctl_get(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const can_cmd_t c = {.cmd = CAN_CMD_GET_PARAM, .index = (uint16_t)cmd->index};
    if (!servoctl_send(s, &c)) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    hal_can_frame_t f;
    int got;
    while ((got = servoctl_recv(s, deadline, &f)) > 0) {
        const uint32_t id = f.id & CAN_CODEC_CMD_MASK;
        if (id == CAN_CMD_REPLY) {
            can_reply_t r;
            can_codec_decode_reply(&f, &r);
            if (r.cmd == CAN_CMD_GET_PARAM) {
                return (r.reason != (uint16_t)SERVO_OK) ? servoctl_refused(s, &r) : SERVOCTL_EXIT_OK;
            }
        } else if (id == CAN_CMD_PARAM_VALUE) {
            /* PARAM_VALUE has SET_PARAM's layout: the codec reads it under SET_PARAM's ID. */
            hal_can_frame_t as_set = f;
            as_set.id = can_codec_id(s->node, CAN_CMD_SET_PARAM);
            can_cmd_t v;
            if (can_codec_decode(&as_set, &v) != SERVO_OK || v.index != c.index) {
                continue;
            }
            const params_desc_t *d = params_desc(cmd->index);
            char buf[32];
            if (v.value.type == PARAMS_INT) {
                snprintf(buf, sizeof buf, "%ld", (long)v.value.i);
            } else {
                servoctl_format_float(v.value.f, buf, sizeof buf);
            }
            fprintf(s->env->out, "%s=%s\n", d->name, buf);
            return SERVOCTL_EXIT_OK;
        }
    }
    return (got < 0) ? SERVOCTL_EXIT_NO_ANSWER : servoctl_no_answer(s, CAN_CMD_GET_PARAM);
}

static void servoctl_log_row(FILE *f, double t_s, const hal_can_frame_t *fr)
{
    const uint32_t cmd = fr->id & CAN_CODEC_CMD_MASK;
    if (cmd == CAN_CMD_HEARTBEAT) {
        can_heartbeat_t hb;
        can_codec_decode_heartbeat(fr, &hb);
        fprintf(f, "%.6f,HEARTBEAT,%s,0x%02x,0x%04x,%lu,,,,,,,,\n", t_s, servoctl_state_name(hb.state),
                (unsigned)hb.flags, (unsigned)hb.faults, (unsigned long)hb.tick);
        return;
    }
    int32_t col;
    switch (cmd) {
    case CAN_CMD_TELEM_POS: col = 0; break;
    case CAN_CMD_TELEM_CTRL: col = 1; break;
    case CAN_CMD_TELEM_BAND: col = 2; break;
    case CAN_CMD_TELEM_METER: col = 3; break;
    default: return; /* replies and parameter values are not telemetry */
    }
    float a, b;
    can_codec_decode_f32_pair(fr, &a, &b);
    fprintf(f, "%.6f,%s,,,,", t_s, servoctl_cmd_name((uint16_t)cmd));
    for (int32_t i = 0; i < 4; ++i) {
        if (i == col) {
            fprintf(f, ",%.9g,%.9g", (double)a, (double)b);
        } else {
            fputs(",,", f);
        }
    }
    fputc('\n', f);
}

static int servoctl_log(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const bool to_out = strcmp(cmd->file, "-") == 0;
    FILE *f = to_out ? s->env->out : fopen(cmd->file, "w");
    if (f == NULL) {
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "cannot write %s: %s\n", cmd->file, strerror(errno));
        return SERVOCTL_EXIT_USAGE;
    }
    fputs("t_s,msg,state,flags,faults,tick,pos_mm,err_mm,s_mm,cmd_v,band_mm,meter_band_mm,delta_mm,mid_mm\n", f);
    const bool was_keepalive = s->keepalive;
    if (!s->keepalive) {
        s->keepalive = true;
        s->next_keepalive_us = servoctl_now(s);
    }
    const int64_t start = servoctl_now(s);
    const int64_t deadline = start + (int64_t)(cmd->seconds * 1e6);
    const bool live = s->env->err_is_tty;
    int64_t next_live = start;
    long frames = 0;
    const char *state = "?";
    float pos_mm = NAN, err_mm = NAN;
    hal_can_frame_t fr;
    int got = 0;
    for (;;) {
        if (servoctl_interrupted(s)) {
            break; /* Ctrl-C ends a log early: the file holds what came so far */
        }
        const int64_t until = live ? ((next_live < deadline) ? next_live : deadline) : deadline;
        got = servoctl_recv(s, until, &fr);
        const int64_t now = servoctl_now(s);
        if (got < 0) {
            break;
        }
        if (got > 0) {
            frames += 1;
            servoctl_log_row(f, (double)(now - start) * 1e-6, &fr);
            const uint32_t id = fr.id & CAN_CODEC_CMD_MASK;
            if (id == CAN_CMD_HEARTBEAT) {
                can_heartbeat_t hb;
                can_codec_decode_heartbeat(&fr, &hb);
                state = servoctl_state_name(hb.state);
            } else if (id == CAN_CMD_TELEM_POS) {
                can_codec_decode_f32_pair(&fr, &pos_mm, &err_mm);
            }
        }
        if (live && now >= next_live) {
            fprintf(s->env->err, "\rlog %6.1f/%.1f s  state=%-11s pos_mm=%10.4f err_mm=%9.5f frames=%ld ",
                    (double)(now - start) * 1e-6, cmd->seconds, state, (double)pos_mm, (double)err_mm, frames);
            fflush(s->env->err);
            next_live = now + SERVOCTL_LIVE_PERIOD_US;
        }
        if (now >= deadline) {
            break;
        }
    }
    if (live) {
        fputc('\n', s->env->err);
    }
    s->keepalive = was_keepalive;
    const bool write_failed = to_out ? (fflush(f) != 0) : (fclose(f) != 0);
    if (got < 0) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    if (write_failed) {
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "cannot write %s\n", cmd->file);
        return SERVOCTL_EXIT_USAGE;
    }
    if (frames == 0) {
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "no frame from node %u on %s within %g s\n", (unsigned)s->node, s->iface,
                cmd->seconds);
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    if (!to_out) {
        fprintf(s->env->out, "ok frames=%ld file=%s\n", frames, cmd->file);
    }
    return SERVOCTL_EXIT_OK;
}

static int servoctl_wait(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const int64_t deadline = servoctl_now(s) + (int64_t)(cmd->seconds * 1e6);
    hal_can_frame_t f;
    int got;
    while ((got = servoctl_recv(s, deadline, &f)) > 0) {
        /* frames during a wait are not answers to anything */
    }
    return (got < 0) ? SERVOCTL_EXIT_NO_ANSWER : SERVOCTL_EXIT_OK;
}

/* ESTOP is answered before the interrupt acts on it: report the state of the heartbeat that
 * shows the latched estop (sent on the change), when one comes within the timeout. */
static void servoctl_estop_settled(servoctl_session_t *s, can_reply_t *r)
{
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    hal_can_frame_t f;
    while (servoctl_recv(s, deadline, &f) > 0) {
        if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb;
            can_codec_decode_heartbeat(&f, &hb);
            if ((hb.faults & SERVO_FAULT_ESTOP) != 0u) {
                r->state = hb.state;
                return;
            }
        }
    }
}

/* One command; its output on out, a refusal or silence on err. */
static int servoctl_exec(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    s->line = cmd->line;
    can_cmd_t c = {0};
    switch (cmd->kind) {
    case SERVOCTL_ENABLE: c.cmd = CAN_CMD_ENABLE; break;
    case SERVOCTL_DISABLE: c.cmd = CAN_CMD_DISABLE; break;
    case SERVOCTL_HOLD: c.cmd = CAN_CMD_SET_MODE; c.mode = 1u; break;
    case SERVOCTL_MOVE: c.cmd = CAN_CMD_MOVE_TO; c.f0 = cmd->f[0]; break;
    case SERVOCTL_GAINS:
        c.cmd = CAN_CMD_SET_GAINS;
        c.rho = cmd->f[0];
        c.eps_mm = cmd->f[1];
        c.delta_mm = cmd->f[2];
        break;
    case SERVOCTL_SET: c.cmd = CAN_CMD_SET_PARAM; c.index = (uint16_t)cmd->index; c.value = cmd->value; break;
    case SERVOCTL_SAVE: c.cmd = CAN_CMD_SAVE; break;
    case SERVOCTL_RESTORE: c.cmd = CAN_CMD_RESTORE; c.source = cmd->source; break;
    case SERVOCTL_CLEAR: c.cmd = CAN_CMD_CLEAR_FAULTS; break;
    case SERVOCTL_ESTOP: c.cmd = CAN_CMD_ESTOP; break;
    case SERVOCTL_TRACK: return servoctl_track(s, cmd);
    case SERVOCTL_GET: return servoctl_get(s, cmd);
    case SERVOCTL_STATUS: return servoctl_status(s);
    case SERVOCTL_LOG: return servoctl_log(s, cmd);
    case SERVOCTL_WAIT: return servoctl_wait(s, cmd);
    default: return SERVOCTL_EXIT_USAGE; /* a script is expanded before execution */
    }
    can_reply_t r;
    const int rc = servoctl_simple(s, &c, &r);
    if (rc == SERVOCTL_EXIT_OK && c.cmd == CAN_CMD_ESTOP) {
        servoctl_estop_settled(s, &r);
    }
    if (rc == SERVOCTL_EXIT_OK) {
        servoctl_ok(s, &r);
    }
    return rc;
}

/* ---- the program ---- */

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

static int servoctl_usage_error(FILE *err, const char *what, const char *arg)
{
    fprintf(err, "servoctl: %s%s%s (servoctl --help)\n", what, (arg != NULL) ? " " : "", (arg != NULL) ? arg : "");
    return SERVOCTL_EXIT_USAGE;
}

int servoctl_main(int argc, char *const argv[], const servoctl_env_t *env)
{
    const char *iface = SERVOCTL_DEFAULT_IFACE;
    int32_t node = SERVOCTL_DEFAULT_NODE;
    double timeout_s = SERVOCTL_DEFAULT_TIMEOUT_S;
    int i = 1;
    for (; i < argc && argv[i][0] == '-'; ++i) {
        const char *a = argv[i];
        const char *val;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            servoctl_usage(env->out);
            return SERVOCTL_EXIT_OK;
        } else if (servoctl_is_opt(a, "--iface")) {
            val = servoctl_opt_value(argc, argv, &i, "--iface");
            if (val == NULL || val[0] == '\0' || strlen(val) >= 16) {
                return servoctl_usage_error(env->err, "--iface needs an interface name (< 16 characters)", NULL);
            }
            iface = val;
        } else if (servoctl_is_opt(a, "--node")) {
            val = servoctl_opt_value(argc, argv, &i, "--node");
            if (!servoctl_parse_int32(val, &node) || node < 1 || node > 63) {
                return servoctl_usage_error(env->err, "--node needs an integer 1..63, not", (val != NULL) ? val : "nothing");
            }
        } else if (servoctl_is_opt(a, "--timeout")) {
            val = servoctl_opt_value(argc, argv, &i, "--timeout");
            if (!servoctl_parse_double(val, &timeout_s) || !(timeout_s > 0.0) || timeout_s > SERVOCTL_TIMEOUT_MAX_S) {
                return servoctl_usage_error(env->err, "--timeout needs seconds in (0, 3600], not",
                                            (val != NULL) ? val : "nothing");
            }
        } else {
            return servoctl_usage_error(env->err, "unknown option", a);
        }
    }
    if (i >= argc) {
        servoctl_usage(env->err);
        return SERVOCTL_EXIT_USAGE;
    }
    const servoctl_verb_t *v = servoctl_find_verb(argv[i], false);
    if (v == NULL) {
        return servoctl_usage_error(env->err, "unknown command", argv[i]);
    }
    for (int j = i + 1; j < argc; ++j) {
        if (strcmp(argv[j], "--help") == 0 || strcmp(argv[j], "-h") == 0) {
            servoctl_verb_usage(env->out, v);
            return SERVOCTL_EXIT_OK;
        }
    }
    /* Everything is checked before the bus is touched: a bad number sends nothing. */
    servoctl_plan_t plan = {0};
    servoctl_cmd_t c;
    if (!servoctl_parse_args(v, (int32_t)(argc - i - 1), argv + i + 1, 0, &c, env->err)) {
        return SERVOCTL_EXIT_USAGE;
    }
    bool ok = true;
    if (c.kind == SERVOCTL_SCRIPT) {
        plan.is_script = true;
        const bool from_in = strcmp(c.file, "-") == 0;
        FILE *f = from_in ? env->in : fopen(c.file, "r");
        if (f == NULL) {
            fprintf(env->err, "servoctl: cannot read %s: %s\n", c.file, strerror(errno));
            return SERVOCTL_EXIT_USAGE;
        }
        ok = servoctl_parse_script(f, from_in ? "stdin" : c.file, &plan, env->err);
        if (!from_in) {
            fclose(f);
        }
    } else {
        ok = servoctl_plan_push(&plan, &c);
    }
    if (!ok) {
        free(plan.cmds);
        return SERVOCTL_EXIT_USAGE;
    }
    servoctl_io_t io = {0};
    int rc = env->connect(env->ctx, iface, (uint16_t)node, &io, env->err);
    if (rc != SERVOCTL_EXIT_OK) {
        free(plan.cmds);
        return rc;
    }
    servoctl_session_t s = {&io, env, iface, (uint16_t)node, (int64_t)(timeout_s * 1e6), plan.is_script, 0, 0};
    s.next_keepalive_us = servoctl_now(&s); /* a script feeds the watchdog from its start */
    for (int32_t k = 0; k < plan.count && rc == SERVOCTL_EXIT_OK; ++k) {
        rc = servoctl_exec(&s, &plan.cmds[k]);
    }
    fflush(env->out);
    if (env->disconnect != NULL) {
        env->disconnect(env->ctx);
    }
    free(plan.cmds);
    return rc;
}
