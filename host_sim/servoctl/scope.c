/* SPDX-License-Identifier: MIT */
/*
 * servoctl scope (issue 18, part 4): arm the drive's recorder, wait for the capture, upload it
 * (CRC-checked) and write it as CSV, one row per record, and optionally as a gnuplot PNG.
 *
 *   scope [--trigger now|fault|state:NAME|rise:CHANNEL:LEVEL|fall:CHANNEL:LEVEL] [--pre PCT]
 *         [--decimation N] [--wait-s S] [--rate-hz HZ] --csv FILE|- [--png FILE]
 *
 * A capture that has not completed within --wait-s is stopped: what was recorded is written (the
 * recorder's STOPPED capture). Host only.
 */
#define _POSIX_C_SOURCE 200809L /* popen: the plot goes to gnuplot through a pipe */
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "servo/app/servo.h"
#include "servoctl_internal.h"

static const char *const k_channels[] = {"pos_counts", "ref_mm", "err_mm", "cmd_v", "s_mm"};

static bool scope_state(const char *name, uint16_t *out)
{
    for (uint16_t st = 0u; st <= (uint16_t)SERVO_STATE_FAULT; ++st) {
        if (strcmp(name, servoctl_state_name(st)) == 0) {
            *out = st;
            return true;
        }
    }
    return false;
}

/* --trigger's value into the arm request: false when it is not one of the forms. */
static bool scope_trigger(const char *t, servoctl_rec_arm_t *a)
{
    if (strcmp(t, "now") == 0) {
        a->trigger = RECORDER_TRIG_NOW;
        return true;
    }
    if (strcmp(t, "fault") == 0) {
        a->trigger = RECORDER_TRIG_FAULT;
        return true;
    }
    if (strncmp(t, "state:", 6) == 0) {
        a->trigger = RECORDER_TRIG_STATE;
        return scope_state(t + 6, &a->sel);
    }
    const bool rise = strncmp(t, "rise:", 5) == 0, fall = strncmp(t, "fall:", 5) == 0;
    if (!rise && !fall) {
        return false;
    }
    a->trigger = rise ? RECORDER_TRIG_RISE : RECORDER_TRIG_FALL;
    const char *ch = t + 5;
    const char *colon = strchr(ch, ':');
    if (colon == NULL) {
        return false;
    }
    for (uint16_t i = 0u; i < (uint16_t)(sizeof k_channels / sizeof k_channels[0]); ++i) {
        if (strlen(k_channels[i]) == (size_t)(colon - ch) && strncmp(ch, k_channels[i], (size_t)(colon - ch)) == 0) {
            double level;
            if (!servoctl_parse_double(colon + 1, &level) || fabs(level) > 3.4e38) {
                return false;
            }
            a->sel = i;
            a->level = (float)level;
            return true;
        }
    }
    return false;
}

bool servoctl_args_scope(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)err;
    servoctl_scope_opts_t *o = &c->sc;
    memset(o, 0, sizeof *o);
    o->arm.trigger = RECORDER_TRIG_NOW;
    o->arm.decimation = 1u;
    o->wait_s = 60.0;
    for (int32_t i = 0; i < argc && *bad == NULL; ++i) {
        const char *a = argv[i];
        const char *v = (i + 1 < argc) ? argv[i + 1] : NULL;
        double x = 0.0;
        if (v == NULL) {
            *bad = a;
        } else if (strcmp(a, "--trigger") == 0) {
            *bad = scope_trigger(v, &o->arm) ? NULL : v;
        } else if (strcmp(a, "--pre") == 0) {
            *bad = (servoctl_parse_double(v, &x) && x >= 0.0 && x <= 99.0 && x == floor(x)) ? NULL : v;
            o->arm.pre_pct = (uint16_t)x;
        } else if (strcmp(a, "--decimation") == 0) {
            *bad = (servoctl_parse_double(v, &x) && x >= 1.0 && x <= 65535.0 && x == floor(x)) ? NULL : v;
            o->arm.decimation = (uint16_t)x;
        } else if (strcmp(a, "--wait-s") == 0) {
            *bad = (servoctl_parse_double(v, &x) && x > 0.0 && x <= SERVOCTL_SECONDS_MAX) ? NULL : v;
            o->wait_s = x;
        } else if (strcmp(a, "--rate-hz") == 0) {
            *bad = (servoctl_parse_double(v, &x) && x > 0.0 && x <= 1e6) ? NULL : v;
            o->rate_hz = x;
        } else if (strcmp(a, "--csv") == 0 && strlen(v) < sizeof o->csv && v[0] != '\0') {
            strcpy(o->csv, v);
        } else if (strcmp(a, "--png") == 0 && strlen(v) < sizeof o->png && v[0] != '\0') {
            strcpy(o->png, v);
        } else {
            *bad = a;
        }
        i += 1;
    }
    if (*bad == NULL && o->csv[0] == '\0') {
        *bad = "(--csv FILE missing)";
    }
    if (*bad == NULL && o->arm.trigger == RECORDER_TRIG_NOW && o->arm.pre_pct != 0u) {
        *bad = "(--pre needs a trigger other than now)";
    }
    return true;
}

static int scope_write(servoctl_session_t *s, const servoctl_scope_opts_t *o, const servoctl_records_t *r,
                       double mm_per_count, double rate_hz)
{
    const bool to_out = strcmp(o->csv, "-") == 0;
    FILE *f = to_out ? s->env->out : fopen(o->csv, "w");
    if (f == NULL) {
        fprintf(s->env->err, "cannot write %s: %s\n", o->csv, strerror(errno));
        return SERVOCTL_EXIT_USAGE;
    }
    const double dt = (double)o->arm.decimation / rate_hz;
    fprintf(f, "i,t_s,pos_mm,ref_mm,err_mm,cmd_v,s_mm,state,flags,faults\n");
    for (int32_t i = 0; i < r->n; ++i) {
        const recorder_record_t *x = &r->r[i];
        fprintf(f, "%ld,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%s,0x%02x,0x%04x\n", (long)i, (double)i * dt,
                (double)x->pos_counts * mm_per_count, (double)x->ref_mm, (double)x->err_mm, (double)x->cmd_v,
                (double)x->s_mm, servoctl_state_name((uint16_t)(x->status & 0xFFu)),
                (unsigned)((x->status >> 8) & 0xFFu), (unsigned)(x->status >> 16));
    }
    const bool ok = to_out ? fflush(f) == 0 : fclose(f) == 0;
    if (!ok) {
        fprintf(s->env->err, "cannot write %s\n", o->csv);
        return SERVOCTL_EXIT_USAGE;
    }
    if (o->png[0] == '\0') {
        return SERVOCTL_EXIT_OK;
    }
    if (to_out) {
        fprintf(s->env->err, "--png needs --csv FILE (the plot reads it)\n");
        return SERVOCTL_EXIT_USAGE;
    }
    char script[4 * SERVOCTL_FILE_MAX + 512];
    snprintf(script, sizeof script,
             "set terminal pngcairo size 1000,700 noenhanced; set output '%s'; set datafile separator ',';"
             " set key autotitle columnhead; set multiplot layout 3,1; set xlabel 't (s)';"
             " set ylabel 'mm'; plot '%s' u 2:3 w l, '' u 2:4 w l;"
             " set ylabel 'error (mm)'; plot '%s' u 2:5 w l;"
             " set ylabel 'V'; plot '%s' u 2:6 w l; unset multiplot\n",
             o->png, o->csv, o->csv, o->csv);
    FILE *g = popen("gnuplot", "w");
    if (g == NULL) {
        fprintf(s->env->err, "cannot run gnuplot for %s\n", o->png);
        return SERVOCTL_EXIT_USAGE;
    }
    fputs(script, g);
    if (pclose(g) != 0) {
        fprintf(s->env->err, "gnuplot failed to draw %s\n", o->png);
        return SERVOCTL_EXIT_USAGE;
    }
    return SERVOCTL_EXIT_OK;
}

int servoctl_scope(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const servoctl_scope_opts_t *o = &cmd->sc;
    s->keepalive = true;
    s->next_keepalive_us = servoctl_now(s);
    params_value_t v;
    int rc;
    double rate = o->rate_hz, mm = 0.0;
    for (int32_t i = 0; i < params_count(); ++i) {
        const char *n = params_desc(i)->name;
        const bool want_rate = strcmp(n, "ctrl_rate_hz") == 0 && !(rate > 0.0);
        const bool want_enc = strcmp(n, "enc_mm_per_count") == 0;
        if (!want_rate && !want_enc) {
            continue;
        }
        if ((rc = servoctl_param_read(s, i, &v)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
        if (want_rate) {
            rate = (v.type == PARAMS_INT) ? (double)v.i : (double)v.f;
        } else {
            mm = (double)v.f;
        }
    }
    if (!(rate > 0.0) && (rc = servoctl_rate_measure(s, &rate)) != SERVOCTL_EXIT_OK) {
        return rc; /* ctrl_rate_hz 0 and no heartbeats to measure it by: the message says --rate-hz */
    }
    can_reply_t r;
    if ((rc = servoctl_rec_arm(s, &o->arm, &r)) != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const int64_t deadline = servoctl_now(s) + (int64_t)(o->wait_s * 1e6);
    uint16_t rec = 0u, exs = 0u;
    bool stopped = false;
    for (;;) {
        if ((rc = servoctl_wait_us(s, 50000)) != SERVOCTL_EXIT_OK ||
            (rc = servoctl_capture_status(s, &rec, &exs)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
        if (rec == (uint16_t)RECORDER_DONE || rec == (uint16_t)RECORDER_STOPPED) {
            break;
        }
        if (!stopped && servoctl_now(s) >= deadline) {
            if ((rc = servoctl_rec_stop(s, &r)) != SERVOCTL_EXIT_OK) {
                return rc;
            }
            stopped = true;
            fprintf(s->env->err, "scope: no complete capture within %.6g s: stopped, writing what was recorded\n",
                    o->wait_s);
        }
    }
    servoctl_records_t recs;
    if ((rc = servoctl_capture_records(s, &recs)) != SERVOCTL_EXIT_OK) {
        return rc;
    }
    rc = scope_write(s, o, &recs, mm, rate);
    if (rc == SERVOCTL_EXIT_OK && strcmp(o->csv, "-") != 0) {
        fprintf(s->env->out, "ok records=%ld %s=%s%s%s\n", (long)recs.n, rec == (uint16_t)RECORDER_DONE ? "done" : "stopped",
                o->csv, o->png[0] != '\0' ? " png=" : "", o->png);
    }
    servoctl_records_free(&recs);
    return rc;
}
