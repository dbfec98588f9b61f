/* SPDX-License-Identifier: MIT */
/*
 * servoctl's commands: the verb table (one row per verb: name, arguments, help, how its arguments
 * are read, what it sends and waits for), the usage it prints, and each command as the frames it
 * sends and the answer it waits for. Parameter names and types come from the firmware's own table
 * (params.h).
 */
#include <errno.h>
#include <math.h>
#include <string.h>

#include "servo/app/servo.h"
#include "servo/app/servo_fault.h"
#include "servo/servo_err.h"
#include "servoctl_internal.h"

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

/* ---- commands answered by a REPLY ---- */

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

/* A command answered by a REPLY: "ok state=..." on out when accepted (ESTOP: the settled state). */
static int servoctl_command(servoctl_session_t *s, const can_cmd_t *c)
{
    can_reply_t r;
    const int rc = servoctl_simple(s, c, &r);
    if (rc == SERVOCTL_EXIT_OK && c->cmd == CAN_CMD_ESTOP) {
        servoctl_estop_settled(s, &r);
    }
    if (rc == SERVOCTL_EXIT_OK) {
        servoctl_ok(s, &r);
    }
    return rc;
}

static int servoctl_enable(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    (void)cmd;
    const can_cmd_t c = {.cmd = CAN_CMD_ENABLE};
    return servoctl_command(s, &c);
}

static int servoctl_disable(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    (void)cmd;
    const can_cmd_t c = {.cmd = CAN_CMD_DISABLE};
    return servoctl_command(s, &c);
}

static int servoctl_hold(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    (void)cmd;
    const can_cmd_t c = {.cmd = CAN_CMD_SET_MODE, .mode = 1u};
    return servoctl_command(s, &c);
}

static int servoctl_move(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const can_cmd_t c = {.cmd = CAN_CMD_MOVE_TO, .f0 = cmd->f[0]};
    return servoctl_command(s, &c);
}

static int servoctl_gains(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const can_cmd_t c = {.cmd = CAN_CMD_SET_GAINS, .rho = cmd->f[0], .eps_mm = cmd->f[1], .delta_mm = cmd->f[2]};
    return servoctl_command(s, &c);
}

static int servoctl_set(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const can_cmd_t c = {.cmd = CAN_CMD_SET_PARAM, .index = (uint16_t)cmd->index, .value = cmd->value};
    return servoctl_command(s, &c);
}

static int servoctl_save(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    (void)cmd;
    const can_cmd_t c = {.cmd = CAN_CMD_SAVE};
    return servoctl_command(s, &c);
}

static int servoctl_restore(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const can_cmd_t c = {.cmd = CAN_CMD_RESTORE, .source = cmd->source};
    return servoctl_command(s, &c);
}

static int servoctl_clear(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    (void)cmd;
    const can_cmd_t c = {.cmd = CAN_CMD_CLEAR_FAULTS};
    return servoctl_command(s, &c);
}

static int servoctl_estop(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    (void)cmd;
    const can_cmd_t c = {.cmd = CAN_CMD_ESTOP};
    return servoctl_command(s, &c);
}

/* ---- commands with answers of their own ---- */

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

/* GET_STATUS is answered by a heartbeat (servoctl_status_read says which frames are not the answer). */
static int servoctl_status(servoctl_session_t *s, const servoctl_cmd_t *command)
{
    (void)command; /* GET_STATUS has no arguments */
    servoctl_status_t st;
    const int rc = servoctl_status_read(s, &st);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    FILE *o = s->env->out;
    fprintf(o, "state=%s faults=", servoctl_state_name(st.hb.state));
    servoctl_put_words(o, st.hb.faults, 16, servo_fault_name);
    fputs(" flags=", o);
    servoctl_put_words(o, st.hb.flags, 8, servoctl_flag_name);
    if (st.have_pos) {
        fprintf(o, " pos_mm=%.6f err_mm=%.6f", (double)st.pos_mm, (double)st.err_mm);
    } else {
        fputs(" pos_mm=n/a err_mm=n/a", o);
    }
    fprintf(o, " tick=%lu\n", (unsigned long)st.hb.tick);
    return SERVOCTL_EXIT_OK;
}

static int servoctl_get(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    params_value_t v;
    const int rc = servoctl_param_read(s, cmd->index, &v);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const params_desc_t *d = params_desc(cmd->index);
    char buf[32];
    if (v.type == PARAMS_INT) {
        snprintf(buf, sizeof buf, "%ld", (long)v.i);
    } else {
        servoctl_format_float(v.f, buf, sizeof buf);
    }
    fprintf(s->env->out, "%s=%s\n", d->name, buf);
    return SERVOCTL_EXIT_OK;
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

/* ---- the verb table ---- */

static const servoctl_verb_t k_verbs[] = {
    {"enable", 0, 0, "", "ENABLE: DISABLED -> HOLD at the measured position", NULL, servoctl_enable, false},
    {"disable", 0, 0, "", "DISABLE: amplifier off (any state)", NULL, servoctl_disable, false},
    {"hold", 0, 0, "", "SET_MODE 1: stop smoothly and hold (enabled states)", NULL, servoctl_hold, false},
    {"move", 1, 1, "MM", "MOVE_TO MM: position from any enabled state (not from DISABLED)", servoctl_args_move,
     servoctl_move, false},
    {"track", 2, 3, "AMP_MM FREQ_HZ [OFFSET_MM]",
     "[SET_TRACKING_OFFSET,] SET_TRACKING, SET_MODE 3 (holds first when already tracking)", servoctl_args_track,
     servoctl_track, false},
    {"gains", 3, 3, "RHO EPS_MM DELTA_MM", "SET_GAINS: the reaching law, one atomic swap", servoctl_args_gains,
     servoctl_gains, false},
    {"get", 1, 1, "NAME", "GET_PARAM: prints NAME=VALUE", servoctl_args_get, servoctl_get, true},
    {"set", 2, 2, "NAME VALUE", "SET_PARAM (type from the drive's parameter table)", servoctl_args_set,
     servoctl_set, true},
    {"save", 0, 0, "", "SAVE the parameters to NVM (disabled only)", NULL, servoctl_save, false},
    {"restore", 0, 1, "[defaults]", "RESTORE from NVM, or the defaults (disabled only)", servoctl_args_restore,
     servoctl_restore, false},
    {"status", 0, 0, "", "GET_STATUS: state, faults, flags, position and error", NULL, servoctl_status, false},
    {"clear", 0, 0, "", "CLEAR_FAULTS: FAULT -> DISABLED", NULL, servoctl_clear, false},
    {"estop", 0, 0, "", "ESTOP: disable at once, latch the estop fault", NULL, servoctl_estop, false},
    {"upload", 2, 4, "[--object capture|params] --out FILE|-",
     "block upload of the recorder's capture (or a parameter set) to FILE, CRC-checked", servoctl_args_upload,
     servoctl_upload_cmd, false},
    {"scope", 2, 14, "[--trigger now|fault|state:NAME|rise:CH:LEVEL|fall:CH:LEVEL] [--pre PCT] [--decimation N] "
                     "[--wait-s S] [--rate-hz HZ] --csv FILE|- [--png FILE]",
     "arm the recorder, upload its capture (CRC-checked), write CSV (and a gnuplot PNG)", servoctl_args_scope,
     servoctl_scope, false},
    {"commission", 0, 40, "[--window MM] [--fe MM] [--amp V] [--bit-s S] [--bits N] [--rate-hz HZ] "
                          "[--verify-amp MM] [--verify-freq HZ] [--settle-periods N] [--verify-periods N] "
                          "[--candidates K] [--accept-max-mm MM] [--dry-run] [--no-save] [--report FILE] [--out FILE] [--capture FILE]",
     "identify the axis (excitation in HOLD, upload, fit, validation), design, verify by tracking, SAVE; "
     "the previous parameters restored on any failure", servoctl_args_commission, servoctl_commission, false},
    {"log", 2, 2, "SECONDS FILE|-", "heartbeats and telemetry to CSV, KEEPALIVE every 0.1 s", servoctl_args_log,
     servoctl_log, false},
    /* exec NULL: servoctl_main expands a script into its lines before anything is sent */
    {"script", 1, 1, "FILE|-", "one command per line, wait SECONDS, # comments; KEEPALIVE every 0.1 s",
     servoctl_args_script, NULL, false},
};
#define SERVOCTL_VERBS ((int32_t)(sizeof k_verbs / sizeof k_verbs[0]))

static const servoctl_verb_t k_wait_verb = {"wait", 1, 1, "SECONDS", "(scripts only) wait, KEEPALIVE still sent",
                                            servoctl_args_wait, servoctl_wait, false};

const servoctl_verb_t *servoctl_find_verb(const char *name, bool in_script)
{
    for (int32_t i = 0; i < SERVOCTL_VERBS; ++i) {
        if (strcmp(k_verbs[i].name, name) == 0) {
            return &k_verbs[i];
        }
    }
    return (in_script && strcmp(name, k_wait_verb.name) == 0) ? &k_wait_verb : NULL;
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
               "             3 no answer before the timeout, or no such interface, 4 upload CRC mismatch\n");
}

void servoctl_verb_usage(FILE *f, const servoctl_verb_t *v)
{
    fprintf(f, "usage: servoctl [--iface IFACE] [--node N] [--timeout S] %s %s\n  %s\n", v->name, v->args,
            v->help);
    if (v->lists_params) {
        fprintf(f, "parameters (the drive's table):\n");
        for (int32_t i = 0; i < params_count(); ++i) {
            const params_desc_t *d = params_desc(i);
            fprintf(f, "  %-18s %s  %-7s %g .. %g (default %g)%s\n", d->name,
                    (d->type == PARAMS_INT) ? "i32" : "f32", d->unit, (double)d->min, (double)d->max,
                    (double)d->def, ((d->flags & PARAMS_DISABLED_ONLY) != 0u) ? ", disabled only" : "");
        }
    }
}
