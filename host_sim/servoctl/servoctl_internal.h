/* SPDX-License-Identifier: MIT */
/*
 * servoctl's core inside: the verb table's row, one parsed command, a plan, the session, and what
 * the core's files share. args.c reads arguments (numbers, each verb's, the options, scripts);
 * bus.c is the session's I/O (send, receive for our node, request and reply, keepalive);
 * commands.c holds the verb table and each command's frames; servoctl.c is servoctl_main.
 * Not part of the interface (servoctl.h): the tests use servoctl_main only.
 */
#ifndef SERVOCTL_INTERNAL_H
#define SERVOCTL_INTERNAL_H

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/recorder.h"
#include "servoctl.h"

#define SERVOCTL_LINE_MAX 1024
#define SERVOCTL_ARGS_MAX 8
#define SERVOCTL_FILE_MAX 512
#define SERVOCTL_SECONDS_MAX 86400.0 /* a day: longer is a typo, not a plan */
#define SERVOCTL_TIMEOUT_MAX_S 3600.0
#define SERVOCTL_LIVE_PERIOD_US 100000 /* the live log line: ten refreshes a second */
#define SERVOCTL_GAIN_MAX (16777215.0 * 1e-6) /* u24 x 1e-6 mm: the largest eps/delta SET_GAINS carries */
#define SERVOCTL_RHO_MAX (65535.0 * 1e-4)     /* u16 x 1e-4: the largest rho SET_GAINS carries */
#define SERVOCTL_DRAIN_MAX 4096 /* frames read before a GET_STATUS: more than a socket's receive queue holds */

typedef struct servoctl_verb servoctl_verb_t;

/* REC_ARM's fields (can_codec.h): the length is the drive's whole buffer. */
typedef struct {
    uint16_t trigger;    /* recorder_trigger_t */
    uint16_t sel;        /* the channel (level triggers) or the state (state trigger) */
    uint16_t pre_pct;    /* pre-trigger records, percent of the length, 0..99 */
    uint16_t decimation; /* 1..65535 */
    float level;
} servoctl_rec_arm_t;

/* scope's options (scope.c). */
typedef struct {
    servoctl_rec_arm_t arm;
    double wait_s;   /* a capture not complete by then is stopped */
    double rate_hz;  /* 0: the drive's ctrl_rate_hz, or measured when that is 0 */
    char csv[SERVOCTL_FILE_MAX];
    char png[SERVOCTL_FILE_MAX];
} servoctl_scope_opts_t;

/* commission's options (commission.c; defaults in servoctl_args_commission). */
typedef struct {
    double window_mm, fe_mm;   /* the excitation's travel window (half-width) and following bound */
    double amp_v, bit_s;       /* PRBS amplitude and bit time */
    int32_t bits;              /* PRBS bits */
    double rate_hz;            /* 0: the drive's ctrl_rate_hz, or measured when that is 0 */
    double verify_amp_mm, verify_freq_hz; /* the verification run's sine */
    int32_t settle_periods, verify_periods, candidates;
    double accept_max_mm;      /* a verification run with a larger steady |e| fails */
    bool dry_run, no_save;
    char report[SERVOCTL_FILE_MAX];
    char out[SERVOCTL_FILE_MAX];
    char capture[SERVOCTL_FILE_MAX]; /* the excitation's records as CSV (segment, k, u_v, y_mm) */
} servoctl_commission_opts_t;

/* One parsed command, ready to execute (every number already checked). */
typedef struct {
    const servoctl_verb_t *verb;
    int32_t line;          /* script line, 0 on the command line */
    float f[3];            /* move: target; track: amp, freq, offset; gains: rho, eps, delta */
    bool has_offset;
    int32_t index;         /* get, set */
    params_value_t value;  /* set */
    uint16_t source;       /* restore: 0 NVM, 1 defaults */
    double seconds;        /* log, wait */
    char file[SERVOCTL_FILE_MAX]; /* log, upload */
    uint16_t object;       /* upload: BLOCK_OBJECT_* */
    servoctl_scope_opts_t sc;      /* scope */
    servoctl_commission_opts_t cm; /* commission */
} servoctl_cmd_t;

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

/* One verb of the command line (and of scripts): its row says everything about it. */
struct servoctl_verb {
    const char *name;
    int32_t min_args, max_args;
    const char *args;
    const char *help;
    /* Its arguments into c (count checked, c->verb and c->line set): false when it printed the
     * problem itself; *bad set names the bad argument. NULL: a verb without arguments. */
    bool (*parse)(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
    /* The frames it sends and the answers it waits for. NULL: script (expanded before execution). */
    int (*exec)(servoctl_session_t *s, const servoctl_cmd_t *cmd);
    bool lists_params; /* its --help lists the drive's parameter table */
};

/* A list of commands (one for the command line, one per line for a script). */
typedef struct {
    servoctl_cmd_t *cmds;
    int32_t count, cap;
    bool is_script;
} servoctl_plan_t;

/* The options before the command. */
typedef struct {
    const char *iface;
    int32_t node;
    double timeout_s;
} servoctl_options_t;

/* ---- args.c ---- */
bool servoctl_parse_double(const char *s, double *out);
void servoctl_format_float(float v, char *buf, size_t len);
void servoctl_where(FILE *err, int32_t line);
bool servoctl_args_move(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_track(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_gains(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_get(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_set(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_restore(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_log(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_script(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_args_wait(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
bool servoctl_parse_args(const servoctl_verb_t *v, int32_t argc, char *const argv[], int32_t line,
                         servoctl_cmd_t *c, FILE *err);
bool servoctl_plan_push(servoctl_plan_t *p, const servoctl_cmd_t *c);
bool servoctl_parse_script(FILE *f, const char *name, servoctl_plan_t *p, FILE *err);
int servoctl_usage_error(FILE *err, const char *what, const char *arg);
int servoctl_parse_options(int argc, char *const argv[], servoctl_options_t *o, const servoctl_env_t *env, int *rc);

/* ---- bus.c ---- */
const char *servoctl_cmd_name(uint16_t cmd);
int64_t servoctl_now(const servoctl_session_t *s);
bool servoctl_interrupted(const servoctl_session_t *s);
bool servoctl_send(servoctl_session_t *s, const can_cmd_t *c);
int servoctl_recv(servoctl_session_t *s, int64_t deadline_us, hal_can_frame_t *f);
int servoctl_no_answer(servoctl_session_t *s, uint16_t cmd);
int servoctl_refused(servoctl_session_t *s, const can_reply_t *r);
int servoctl_request(servoctl_session_t *s, const can_cmd_t *c, can_reply_t *r);
int servoctl_simple(servoctl_session_t *s, const can_cmd_t *c, can_reply_t *r);
void servoctl_ok(servoctl_session_t *s, const can_reply_t *r);
int servoctl_drain(servoctl_session_t *s, bool *heard, uint32_t *tick);

/* ---- upload.c ---- */
#define BLOCK_OBJECT_CAPTURE 0u /* the drive's objects (block_xfer.h's BLOCK_XFER_OBJECT_*) */
#define BLOCK_OBJECT_PARAMS 1u
#define SERVOCTL_UPLOAD_REPEATS 3 /* a request that hears nothing is sent again this often */

/* One upload's result and counters. */
typedef struct {
    uint32_t words, crc;  /* as the drive announced them (the CRC checked against the bytes) */
    uint8_t *data;        /* bytes (4 per word, little-endian), malloc'd: the caller frees */
    int32_t bytes;
    int32_t blocks;       /* ACKs sent */
    int32_t resumes;      /* ACKs short of their block: a lost segment resumed */
    int32_t repeats;      /* requests sent again after silence */
    int32_t frames_out, frames_in;
} servoctl_upload_t;

/* Upload object in blocks of up to blksize (1..127) segments: 0 with *st filled (st->data
 * malloc'd), 1 refused or aborted by the drive, 3 silence past the repeats or the transport,
 * 4 the CRC (or the object) does not match; the message printed. */
int servoctl_upload(servoctl_session_t *s, uint16_t object, uint16_t blksize, servoctl_upload_t *st);
bool servoctl_args_upload(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
int servoctl_upload_cmd(servoctl_session_t *s, const servoctl_cmd_t *cmd);

/* ---- drive_io.c: quiet requests (the verbs print, commission and scope compose these) ---- */

/* GET_STATUS's answer: the heartbeat, and the TELEM_POS after it when one came in time. */
typedef struct {
    can_heartbeat_t hb;
    bool have_pos;
    float pos_mm, err_mm;
} servoctl_status_t;

/* An uploaded capture as records (recorder.h's layout), oldest first. */
typedef struct {
    recorder_record_t *r; /* malloc'd: servoctl_records_free */
    int32_t n;
    int32_t frames;       /* frames both ways of its upload */
    int32_t resumes;
} servoctl_records_t;

/* Each returns an exit status (0, 1 refused with the reason printed, 3 no answer, 4 bad data). */
int servoctl_param_read(servoctl_session_t *s, int32_t index, params_value_t *out);
int servoctl_param_write(servoctl_session_t *s, int32_t index, const params_value_t *v);
bool servoctl_tick_before(uint32_t a, uint32_t b);
int servoctl_status_read(servoctl_session_t *s, servoctl_status_t *st);
/* Receive (and drop) for us microseconds, the keepalive fed when the session feeds it. */
int servoctl_wait_us(servoctl_session_t *s, int64_t us);
int servoctl_rec_arm(servoctl_session_t *s, const servoctl_rec_arm_t *a, can_reply_t *r);
int servoctl_rec_stop(servoctl_session_t *s, can_reply_t *r);
/* CAPTURE_STATUS: the recorder's state (recorder_state_t) and the excitation's (excite_end_t). */
int servoctl_capture_status(servoctl_session_t *s, uint16_t *recorder, uint16_t *excite);
/* The drive's control rate in Hz from its heartbeats (about 6 s; hb_period_s put back). */
int servoctl_rate_measure(servoctl_session_t *s, double *rate_hz);
/* Upload the capture and split it into records. */
int servoctl_capture_records(servoctl_session_t *s, servoctl_records_t *out);
void servoctl_records_free(servoctl_records_t *r);

/* ---- scope.c, commission.c ---- */
bool servoctl_args_scope(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
int servoctl_scope(servoctl_session_t *s, const servoctl_cmd_t *cmd);
bool servoctl_args_commission(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err);
int servoctl_commission(servoctl_session_t *s, const servoctl_cmd_t *cmd);

/* ---- commands.c ---- */
const servoctl_verb_t *servoctl_find_verb(const char *name, bool in_script);
void servoctl_verb_usage(FILE *f, const servoctl_verb_t *v);

#endif /* SERVOCTL_INTERNAL_H */
