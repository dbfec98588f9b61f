/* SPDX-License-Identifier: MIT */
/*
 * servoctl commission (issue 18, part 4): the drive identifies its own axis and runs the law on it.
 *
 *   1. read every parameter (the backup: restored on any failure after a write);
 *   2. HOLD (ENABLE from DISABLED; refused from a fault or a running move/tracking);
 *   3. the excitation: EXCITE_CFG (window, following error), the recorder armed at once, EXCITE
 *      (PRBS dither on HOLD's command); each full capture uploaded (CRC-checked) and the recorder
 *      re-armed while the excitation runs, so a run longer than the buffer arrives as segments;
 *   4. the fit (commission_fit.h: ARX orders up to (4,4) on the closed-loop data, the integrator
 *      imposed, validated on data not used for the fit, the direction and the motion checked, the
 *      design step on each candidate, eps and Delta from the measured disturbance);
 *   5. a verification tracking run of each of the best few admissible candidates (the order whose
 *      closed loop tracks best: the NRMSE alone does not predict it, issue 17), measured from
 *      recorder captures of the steady periods: no fault, no band event, max |e| under the bound;
 *   6. the best written and SAVEd; on any failure the backup written back. --dry-run stops after 4.
 * Progress on err, the JSON report on --report FILE (default out), the parameter file on --out.
 * Host only.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "servo/app/excite.h"
#include "servo/app/servo.h"
#include "servo/app/servo_fault.h"
#include "servoctl_internal.h"
#include "sim/commission_fit.h"
#include "sim/params_file.h"

#define CM_POLL_US 50000          /* CAPTURE_STATUS every 50 ms while waiting */
#define CM_SETTLE_US 500000       /* HOLD settles this long before the excitation */
#define CM_END_MARGIN_S 30.0      /* the excitation ends within its own length plus this */
#define CM_PARAMS_MAX 64          /* the drive's table has 39: checked at the start */
#define CM_STILL_US 300000        /* DISABLED: the axis at rest this long before a new HOLD */
#define CM_RETURN_S 10.0          /* HOLD returns the axis to its held point within this */
#define CM_DIRECTION_CORR 0.3     /* cm_direction: a correlation below -0.3 names a reversed axis */
#define CM_AMP_TRIES 5            /* the excitation at amp, amp/2, ..., amp/16 */
#define CM_WRITE_PASSES 8         /* passes of a parameter write (a value refused in one set may
                                     be accepted once the others are written) */

typedef struct {
    int32_t n;
    double *u_v, *y_mm;
} cm_segment_t;

typedef struct {
    cm_segment_t seg[COMMISSION_SEGMENTS_MAX];
    int32_t count;
    int32_t records;
    int32_t upload_frames;
    double y_start_mm;   /* the first record's position: the excitation's start (HOLD) */
    double excursion_mm; /* the largest |y - y_start| of every record: inside the window? */
} cm_capture_t;

/* One verification run. */
typedef struct {
    bool ran, passed;
    double max_um, rms_um;
    int32_t ticks;
    uint16_t faults;
    int32_t band_ticks;
    char why[160];
} cm_verify_t;

typedef struct {
    servoctl_session_t *s;
    const servoctl_commission_opts_t *o;
    params_value_t backup[CM_PARAMS_MAX];
    int32_t nparams;
    bool wrote;             /* parameters written: restore on failure */
    bool enabled_by_us;
    double rate_hz, mm_per_count, cmd_limit_v;
    int64_t t0_us;
    FILE *log;
} cm_t;

static void cm_say(cm_t *c, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void cm_say(cm_t *c, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(c->log, "commission: [%7.1f s] ", (double)(servoctl_now(c->s) - c->t0_us) * 1e-6);
    vfprintf(c->log, fmt, ap);
    fputc('\n', c->log);
    va_end(ap);
}

static int32_t cm_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, name) == 0) {
            return i;
        }
    }
    return -1;
}

static double cm_value(const params_value_t *v) { return (v->type == PARAMS_INT) ? (double)v->i : (double)v->f; }

static params_value_t cm_typed(int32_t index, double x)
{
    params_value_t v;
    v.type = params_desc(index)->type;
    v.f = (float)x;
    v.i = (int32_t)lround(x);
    return v;
}

/* ---- the drive's state ---- */

static int cm_simple(cm_t *c, const can_cmd_t *cmd, can_reply_t *r)
{
    can_reply_t local;
    return servoctl_simple(c->s, cmd, (r != NULL) ? r : &local);
}

static int cm_disable(cm_t *c)
{
    const can_cmd_t d = {.cmd = CAN_CMD_DISABLE};
    return cm_simple(c, &d, NULL);
}

static int cm_enable(cm_t *c)
{
    const can_cmd_t e = {.cmd = CAN_CMD_ENABLE};
    return cm_simple(c, &e, NULL);
}

/* Write the set names[i] = values[i] (DISABLED): in passes, so an order the drive's whole-set check
 * refuses midway (a model order raised before its coefficients) is resolved. 0, or the refusal. */
static int cm_write(cm_t *c, const commission_param_t *p, int32_t n)
{
    bool done[CM_PARAMS_MAX] = {false};
    if (n > CM_PARAMS_MAX) {
        return SERVOCTL_EXIT_USAGE;
    }
    int32_t left = n;
    for (int32_t pass = 0; pass < CM_WRITE_PASSES && left > 0; ++pass) {
        int32_t progress = 0;
        for (int32_t i = 0; i < n; ++i) {
            if (done[i]) {
                continue;
            }
            const int32_t idx = cm_index(p[i].name);
            if (idx < 0) {
                cm_say(c, "the drive has no parameter '%s'", p[i].name);
                return SERVOCTL_EXIT_USAGE;
            }
            const params_value_t v = cm_typed(idx, p[i].value);
            const can_cmd_t sp = {.cmd = CAN_CMD_SET_PARAM, .index = (uint16_t)idx, .value = v};
            can_reply_t r;
            const int rc = servoctl_request(c->s, &sp, &r);
            if (rc != SERVOCTL_EXIT_OK) {
                return rc;
            }
            c->wrote = true;
            if (r.reason == (uint16_t)SERVO_OK) {
                done[i] = true;
                left -= 1;
                progress += 1;
            } else {
                /* refused with the set as it stands: tried again in the next pass */
            }
        }
        if (progress == 0) {
            break;
        }
    }
    if (left > 0) {
        for (int32_t i = 0; i < n; ++i) {
            if (!done[i]) {
                cm_say(c, "the drive refuses %s = %.9g with the rest of the set", p[i].name, p[i].value);
                break;
            }
        }
        return SERVOCTL_EXIT_REFUSED;
    }
    return SERVOCTL_EXIT_OK;
}

/* Every parameter back to the backup (DISABLED first). */
static void cm_restore(cm_t *c)
{
    if (!c->wrote) {
        return;
    }
    (void)cm_disable(c);
    commission_param_t all[CM_PARAMS_MAX];
    for (int32_t i = 0; i < c->nparams; ++i) {
        all[i].name = params_desc(i)->name;
        all[i].value = cm_value(&c->backup[i]);
    }
    const int rc = cm_write(c, all, c->nparams);
    cm_say(c, rc == SERVOCTL_EXIT_OK ? "the previous parameters restored"
                                     : "RESTORE FAILED: the drive's parameters are not the previous ones");
    c->wrote = false;
}

/* ---- the excitation and its capture ---- */

static const char *cm_excite_why(uint16_t end)
{
    switch (end) {
    case EXCITE_END_WINDOW: return "the axis left the travel window: the window is too small for this excitation "
                                   "(widen --window or lower --amp)";
    case EXCITE_END_FOLLOWING: return "HOLD's following error passed the bound (raise --fe or lower --amp)";
    case EXCITE_END_SATURATION: return "the command saturated (lower --amp)";
    case EXCITE_END_ABORTED: return "aborted by the drive (a fault, host loss or a mode command)";
    default: return "ended unexpectedly";
    }
}

static int cm_take_segment(cm_t *c, cm_capture_t *cap)
{
    servoctl_records_t rec;
    const int rc = servoctl_capture_records(c->s, &rec);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    if (cap->count >= COMMISSION_SEGMENTS_MAX || rec.n <= 0) {
        servoctl_records_free(&rec);
        return SERVOCTL_EXIT_OK;
    }
    cm_segment_t *g = &cap->seg[cap->count];
    g->u_v = calloc((size_t)rec.n, sizeof *g->u_v);
    g->y_mm = calloc((size_t)rec.n, sizeof *g->y_mm);
    if (g->u_v == NULL || g->y_mm == NULL) {
        servoctl_records_free(&rec);
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    if (cap->count == 0) {
        cap->y_start_mm = (double)rec.r[0].pos_counts * c->mm_per_count;
    }
    for (int32_t i = 0; i < rec.n; ++i) {
        g->u_v[i] = (double)rec.r[i].cmd_v;
        g->y_mm[i] = (double)rec.r[i].pos_counts * c->mm_per_count;
        cap->excursion_mm = fmax(cap->excursion_mm, fabs(g->y_mm[i] - cap->y_start_mm));
    }
    g->n = rec.n;
    cap->count += 1;
    cap->records += rec.n;
    cap->upload_frames += rec.frames;
    cm_say(c, "segment %ld: %ld records uploaded (%ld frames, %ld resumed)", (long)cap->count, (long)rec.n,
           (long)rec.frames, (long)rec.resumes);
    servoctl_records_free(&rec);
    return SERVOCTL_EXIT_OK;
}

static int cm_arm_now(cm_t *c)
{
    const servoctl_rec_arm_t a = {.trigger = RECORDER_TRIG_NOW, .decimation = 1u};
    can_reply_t r;
    return servoctl_rec_arm(c->s, &a, &r);
}

/* Run the excitation, segment by segment. 0 with cap filled; *why on a refusal of the axis. */
static int cm_excite(cm_t *c, cm_capture_t *cap, double amp_v, uint16_t *end, char *why, size_t why_len)
{
    *end = (uint16_t)EXCITE_IDLE;
    const servoctl_commission_opts_t *o = c->o;
    const can_cmd_t cfg = {.cmd = CAN_CMD_EXCITE_CFG, .f0 = (float)o->window_mm, .f1 = (float)o->fe_mm};
    int rc = cm_simple(c, &cfg, NULL);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const int32_t bit_ticks = (int32_t)fmax(1.0, lround(o->bit_s * c->rate_hz));
    if (bit_ticks > 65535) {
        snprintf(why, why_len, "--bit-s %.6g s is %ld ticks at %.6g Hz: more than 65535", o->bit_s, (long)bit_ticks,
                 c->rate_hz);
        return SERVOCTL_EXIT_USAGE;
    }
    const can_cmd_t ex = {.cmd = CAN_CMD_EXCITE,
                          .ex = {.amp_v = (float)amp_v, .bit_ticks = (uint16_t)bit_ticks, .bits = (uint16_t)o->bits}};
    if ((rc = cm_simple(c, &ex, NULL)) != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const double run_s = (double)bit_ticks * (double)o->bits / c->rate_hz;
    cm_say(c, "exciting: +-%.3g V PRBS, %ld-tick bits, %ld bits (%.1f s) in a +-%.3g mm window", amp_v,
           (long)bit_ticks, (long)o->bits, run_s, o->window_mm);
    const int64_t deadline = servoctl_now(c->s) + (int64_t)((run_s + CM_END_MARGIN_S) * 1e6);
    for (;;) {
        if (servoctl_now(c->s) > deadline) {
            snprintf(why, why_len, "the excitation did not end within %.0f s", run_s + CM_END_MARGIN_S);
            return SERVOCTL_EXIT_REFUSED;
        }
        if ((rc = servoctl_wait_us(c->s, CM_POLL_US)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
        uint16_t rec = 0u, exs = 0u;
        if ((rc = servoctl_capture_status(c->s, &rec, &exs)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
        const bool running = exs == (uint16_t)EXCITE_RUNNING;
        if (!running && exs != (uint16_t)EXCITE_END_DONE) {
            *end = exs;
            snprintf(why, why_len, "excitation ended (%s): %s", excite_end_name(exs), cm_excite_why(exs));
            return SERVOCTL_EXIT_REFUSED;
        }
        if (rec == (uint16_t)RECORDER_DONE || rec == (uint16_t)RECORDER_STOPPED) {
            if ((rc = cm_take_segment(c, cap)) != SERVOCTL_EXIT_OK) {
                return rc;
            }
            if (!running || cap->count >= COMMISSION_SEGMENTS_MAX) {
                break;
            }
            if ((rc = cm_arm_now(c)) != SERVOCTL_EXIT_OK) {
                return rc;
            }
        } else if (!running) {
            can_reply_t r;
            if ((rc = servoctl_rec_stop(c->s, &r)) != SERVOCTL_EXIT_OK) {
                return rc;
            }
        }
    }
    cm_say(c, "excitation done: %ld segments, %ld records", (long)cap->count, (long)cap->records);
    return SERVOCTL_EXIT_OK;
}

/* DISABLED after an excitation that ended early: the axis coasts to rest before HOLD takes it
 * again (HOLD from rest is how the first try started; enabled while still moving, a law that does
 * not fit the axis may limit-cycle: measured on the x2 axis with the paper's model). Still: the
 * position within one count over CM_STILL_US; at most CM_RETURN_S; without telemetry a fixed
 * CM_STILL_US. 0, or the transport's status. */
static int cm_wait_still(cm_t *c)
{
    const int64_t give_up = servoctl_now(c->s) + (int64_t)(CM_RETURN_S * 1e6);
    int64_t still_since = -1;
    double last = NAN;
    while (servoctl_now(c->s) < give_up) {
        int rc = servoctl_wait_us(c->s, CM_POLL_US);
        servoctl_status_t st;
        if (rc != SERVOCTL_EXIT_OK || (rc = servoctl_status_read(c->s, &st)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
        if (!st.have_pos) {
            return servoctl_wait_us(c->s, CM_STILL_US);
        }
        const bool still = fabs((double)st.pos_mm - last) <= 1.5 * c->mm_per_count;
        last = (double)st.pos_mm;
        if (!still) {
            still_since = -1;
        } else if (still_since < 0) {
            still_since = servoctl_now(c->s);
        } else if (servoctl_now(c->s) - still_since >= CM_STILL_US) {
            return SERVOCTL_EXIT_OK;
        }
    }
    return SERVOCTL_EXIT_OK;
}

/* After a new ENABLE: HOLD settles where the axis is (the next excitation's window is centred
 * there). Waits until |e| is below a tenth of the window (without telemetry, the heartbeat's HOLD
 * alone) for CM_SETTLE_US, at most CM_RETURN_S. 0; 1 with why when the drive left HOLD (a HOLD
 * that does not hold); or the transport's status. */
static int cm_settle(cm_t *c, char *why, size_t why_len)
{
    const int64_t give_up = servoctl_now(c->s) + (int64_t)(CM_RETURN_S * 1e6);
    int64_t quiet_since = -1;
    while (servoctl_now(c->s) < give_up) {
        int rc = servoctl_wait_us(c->s, CM_POLL_US);
        servoctl_status_t st;
        if (rc != SERVOCTL_EXIT_OK || (rc = servoctl_status_read(c->s, &st)) != SERVOCTL_EXIT_OK) {
            return rc;
        }
        if (st.hb.state != SERVO_STATE_HOLD) {
            snprintf(why, why_len, "HOLD did not hold (state %s, faults 0x%04x): the drive's present model "
                     "does not hold this axis", servoctl_state_name(st.hb.state), (unsigned)st.hb.faults);
            return SERVOCTL_EXIT_REFUSED;
        }
        const bool back = !st.have_pos || fabs((double)st.err_mm) < 0.1 * c->o->window_mm;
        if (!back) {
            quiet_since = -1;
        } else if (quiet_since < 0) {
            quiet_since = servoctl_now(c->s);
        } else if (servoctl_now(c->s) - quiet_since >= CM_SETTLE_US) {
            return SERVOCTL_EXIT_OK;
        }
    }
    return SERVOCTL_EXIT_OK; /* the next excitation says whether the axis is where it can run */
}

/* The capture as the fit's input. */
static void cm_data(const cm_t *c, const cm_capture_t *cap, commission_data_t *data)
{
    memset(data, 0, sizeof *data);
    data->ts_s = 1.0 / c->rate_hz;
    data->cmd_limit_v = c->cmd_limit_v;
    data->enc_mm_per_count = c->mm_per_count;
    data->gain_sign = +1;
    data->nseg = cap->count;
    for (int32_t i = 0; i < cap->count; ++i) {
        data->seg[i].u_v = cap->seg[i].u_v;
        data->seg[i].y_mm = cap->seg[i].y_mm;
        data->seg[i].n = cap->seg[i].n;
    }
}

/* The direction and the motion from the records themselves (a capture too short to fit: a
 * reversed axis runs away from HOLD within a tenth of a second). On an integrating axis the
 * position two ticks on follows the command whatever loop closes around it (the latency spans one
 * tick): sum u[k] (y[k+2] - y[k]) has the sign of the gain, positive feedback or not. Named when
 * its normalised value is below -CM_DIRECTION_CORR (a correlation of noise is near 0).
 * COMMISSION_FIT_E_NO_MOTION, COMMISSION_FIT_E_DIRECTION, or 0. */
static int cm_direction(const cm_t *c, const cm_capture_t *cap, char *why, size_t why_len)
{
    double lo = INFINITY, hi = -INFINITY, su = 0.0, sd = 0.0, sud = 0.0;
    for (int32_t g = 0; g < cap->count; ++g) {
        const cm_segment_t *sg = &cap->seg[g];
        for (int32_t k = 0; k < sg->n; ++k) {
            lo = fmin(lo, sg->y_mm[k]);
            hi = fmax(hi, sg->y_mm[k]);
            if (k + 2 < sg->n) {
                const double d = sg->y_mm[k + 2] - sg->y_mm[k];
                su += sg->u_v[k] * sg->u_v[k];
                sd += d * d;
                sud += sg->u_v[k] * d;
            }
        }
    }
    if (!(hi - lo >= COMMISSION_MOVE_COUNTS_MIN * c->mm_per_count)) {
        snprintf(why, why_len, "the axis did not move: amplifier off or encoder frozen (%.0f counts of travel)",
                 (hi >= lo) ? (hi - lo) / c->mm_per_count : 0.0);
        return COMMISSION_FIT_E_NO_MOTION;
    }
    if (su > 0.0 && sd > 0.0 && sud / sqrt(su * sd) < -CM_DIRECTION_CORR) {
        snprintf(why, why_len, "encoder or motor direction reversed (a positive command moves the count down: "
                 "correlation %.2f)", sud / sqrt(su * sd));
        return COMMISSION_FIT_E_DIRECTION;
    }
    return 0;
}

/* The axis misbehaved (HOLD did not hold, the excitation ended early): what was recorded is
 * uploaded and a reversed direction or an axis that did not move is named instead of the symptom
 * (cm_direction; then the fit's own checks when the capture is long enough). why keeps the
 * symptom otherwise. True when the cause was named (a smaller excitation would not help). */
static bool cm_diagnose(cm_t *c, cm_capture_t *cap, char *why, size_t why_len)
{
    can_reply_t r;
    if (servoctl_rec_stop(c->s, &r) != SERVOCTL_EXIT_OK || servoctl_wait_us(c->s, CM_POLL_US) != SERVOCTL_EXIT_OK) {
        return false;
    }
    uint16_t rec = 0u, exs = 0u;
    if (servoctl_capture_status(c->s, &rec, &exs) != SERVOCTL_EXIT_OK ||
        (rec != (uint16_t)RECORDER_DONE && rec != (uint16_t)RECORDER_STOPPED) ||
        cm_take_segment(c, cap) != SERVOCTL_EXIT_OK) {
        return false;
    }
    char fwhy[256] = "";
    int code = cm_direction(c, cap, fwhy, sizeof fwhy);
    if (code == 0) {
        (void)cm_disable(c); /* the fit takes long on a slow host: not in HOLD behind a watchdog */
        commission_data_t data;
        cm_data(c, cap, &data);
        commission_fit_opts_t fo;
        commission_fit_defaults(&fo);
        commission_fit_t *fit = calloc(1u, sizeof *fit);
        if (fit == NULL) {
            return false;
        }
        code = commission_fit(&data, &fo, fit, fwhy, sizeof fwhy);
        commission_fit_free(fit);
        free(fit);
    }
    if (code != COMMISSION_FIT_E_DIRECTION && code != COMMISSION_FIT_E_NO_MOTION) {
        return false;
    }
    char symptom[256];
    snprintf(symptom, sizeof symptom, "%s", why);
    const int n = snprintf(why, why_len, "%s", fwhy);
    if (n >= 0 && (size_t)n + 4u < why_len) {
        snprintf(why + n, why_len - (size_t)n, " (%.*s)", (int)(why_len - (size_t)n - 4u), symptom);
    }
    return true;
}

/* ---- the verification run ---- */

static void cm_verify(cm_t *c, const commission_candidate_t *cand, cm_verify_t *v)
{
    const servoctl_commission_opts_t *o = c->o;
    memset(v, 0, sizeof *v);
    v->ran = true;
    int rc = cm_disable(c);
    if (rc == SERVOCTL_EXIT_OK) {
        rc = cm_write(c, cand->params, cand->nparams);
    }
    if (rc == SERVOCTL_EXIT_OK) {
        rc = cm_enable(c);
    }
    const can_cmd_t trk = {.cmd = CAN_CMD_SET_TRACKING, .f0 = (float)o->verify_amp_mm, .f1 = (float)o->verify_freq_hz};
    const can_cmd_t mode = {.cmd = CAN_CMD_SET_MODE, .mode = (uint16_t)SERVO_STATE_TRACKING};
    if (rc == SERVOCTL_EXIT_OK) {
        rc = cm_simple(c, &trk, NULL);
    }
    if (rc == SERVOCTL_EXIT_OK) {
        rc = cm_simple(c, &mode, NULL);
    }
    if (rc != SERVOCTL_EXIT_OK) {
        snprintf(v->why, sizeof v->why, "the drive refused the candidate or the tracking run");
        (void)cm_disable(c);
        return;
    }
    const double period_s = 1.0 / o->verify_freq_hz;
    (void)servoctl_wait_us(c->s, (int64_t)(o->settle_periods * period_s * 1e6));
    const int64_t end = servoctl_now(c->s) + (int64_t)(o->verify_periods * period_s * 1e6);
    double sumsq = 0.0, maxe = 0.0;
    while (servoctl_now(c->s) < end && v->why[0] == '\0') {
        if (cm_arm_now(c) != SERVOCTL_EXIT_OK) {
            snprintf(v->why, sizeof v->why, "the recorder refused its arm");
            break;
        }
        uint16_t rec = 0u, exs = 0u;
        do {
            if (servoctl_wait_us(c->s, CM_POLL_US) != SERVOCTL_EXIT_OK ||
                servoctl_capture_status(c->s, &rec, &exs) != SERVOCTL_EXIT_OK) {
                snprintf(v->why, sizeof v->why, "the drive stopped answering");
                break;
            }
        } while (rec == (uint16_t)RECORDER_ARMED || rec == (uint16_t)RECORDER_TRIGGERED);
        servoctl_records_t recs;
        if (v->why[0] != '\0' || servoctl_capture_records(c->s, &recs) != SERVOCTL_EXIT_OK) {
            if (v->why[0] == '\0') {
                snprintf(v->why, sizeof v->why, "the capture could not be uploaded");
            }
            break;
        }
        for (int32_t i = 0; i < recs.n; ++i) {
            const uint32_t st = recs.r[i].status;
            const uint16_t state = (uint16_t)(st & 0xFFu);
            const uint16_t flags = (uint16_t)((st >> 8) & 0xFFu);
            const uint16_t faults = (uint16_t)(st >> 16);
            if (faults != 0u || state != (uint16_t)SERVO_STATE_TRACKING) {
                v->faults |= faults;
                snprintf(v->why, sizeof v->why, "left TRACKING (state %s, faults 0x%04x)",
                         servoctl_state_name(state), (unsigned)faults);
                break;
            }
            v->band_ticks += ((flags & SERVO_FLAG_BAND) != 0u) ? 1 : 0;
            const double e = fabs((double)recs.r[i].err_mm);
            maxe = fmax(maxe, e);
            sumsq += e * e;
            v->ticks += 1;
        }
        servoctl_records_free(&recs);
    }
    v->max_um = maxe * 1e3;
    v->rms_um = (v->ticks > 0) ? sqrt(sumsq / (double)v->ticks) * 1e3 : 0.0;
    const can_cmd_t hold = {.cmd = CAN_CMD_SET_MODE, .mode = (uint16_t)SERVO_STATE_HOLD};
    (void)cm_simple(c, &hold, NULL);
    (void)cm_disable(c);
    if (v->why[0] == '\0' && v->ticks == 0) {
        snprintf(v->why, sizeof v->why, "no steady ticks captured");
    }
    if (v->why[0] == '\0' && v->band_ticks > 0) {
        snprintf(v->why, sizeof v->why, "the band monitor flagged %ld of %ld ticks", (long)v->band_ticks,
                 (long)v->ticks);
    }
    if (v->why[0] == '\0' && v->max_um > o->accept_max_mm * 1e3) {
        snprintf(v->why, sizeof v->why, "max |e| %.1f um above the bound %.1f um", v->max_um, o->accept_max_mm * 1e3);
    }
    v->passed = v->why[0] == '\0';
}

/* ---- the report ---- */

/* A JSON string: quotes, backslashes and control characters escaped. */
static void cm_json_str(FILE *f, const char *text)
{
    fputc('"', f);
    for (const char *p = text; *p != '\0'; ++p) {
        const unsigned char ch = (unsigned char)*p;
        if (ch == '"' || ch == '\\') {
            fputc('\\', f);
            fputc(ch, f);
        } else if (ch < 0x20u) {
            fprintf(f, "\\u%04x", (unsigned)ch);
        } else {
            fputc(ch, f);
        }
    }
    fputc('"', f);
}

static void cm_json_verify(FILE *f, const cm_verify_t *v)
{
    fprintf(f, "{\"ran\":%s,\"passed\":%s,\"max_um\":%.4f,\"rms_um\":%.4f,\"ticks\":%ld,\"band_ticks\":%ld,\"why\":",
            v->ran ? "true" : "false", v->passed ? "true" : "false", v->max_um, v->rms_um, (long)v->ticks,
            (long)v->band_ticks);
    cm_json_str(f, v->why);
    fputc('}', f);
}

static void cm_free(cm_capture_t *cap)
{
    for (int32_t i = 0; i < cap->count; ++i) {
        free(cap->seg[i].u_v);
        free(cap->seg[i].y_mm);
    }
    cap->count = 0;
}

/* The excitation's records, one CSV row each: what the fit saw (for a fit elsewhere). */
static int cm_write_capture(const char *path, const cm_capture_t *cap)
{
    FILE *f = fopen(path, "w");
    if (f == NULL) {
        return -1;
    }
    fprintf(f, "segment,k,u_v,y_mm\n");
    for (int32_t g = 0; g < cap->count; ++g) {
        for (int32_t k = 0; k < cap->seg[g].n; ++k) {
            fprintf(f, "%ld,%ld,%.9g,%.9g\n", (long)g, (long)k, cap->seg[g].u_v[k], cap->seg[g].y_mm[k]);
        }
    }
    return (fclose(f) == 0) ? 0 : -1;
}

/* ---- the command ---- */

static int cm_fail(cm_t *c, FILE *rep, const char *stage, const char *why, int rc)
{
    cm_say(c, "FAILED at %s: %s", stage, why);
    cm_restore(c);
    if (c->enabled_by_us) {
        (void)cm_disable(c);
    }
    fprintf(rep, "\"result\":\"failed\",\"stage\":\"%s\",\"reason\":", stage);
    cm_json_str(rep, why);
    fprintf(rep, ",\"seconds\":%.3f}\n", (double)(servoctl_now(c->s) - c->t0_us) * 1e-6);
    return (rc == SERVOCTL_EXIT_OK) ? SERVOCTL_EXIT_REFUSED : rc;
}

int servoctl_commission(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    const servoctl_commission_opts_t *o = &cmd->cm;
    cm_t *c = calloc(1u, sizeof *c);
    cm_capture_t *cap = calloc(1u, sizeof *cap);
    commission_fit_t *fit = calloc(1u, sizeof *fit);
    if (c == NULL || cap == NULL || fit == NULL) {
        free(c);
        free(cap);
        free(fit);
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    c->s = s;
    c->o = o;
    c->log = s->env->err;
    c->t0_us = servoctl_now(s);
    s->keepalive = true; /* minutes of waits: the drive's watchdog is fed throughout */
    s->next_keepalive_us = c->t0_us;
    const bool rep_to_out = o->report[0] == '\0' || strcmp(o->report, "-") == 0;
    FILE *rep = rep_to_out ? s->env->out : fopen(o->report, "w");
    if (rep == NULL) {
        fprintf(s->env->err, "cannot write %s: %s\n", o->report, strerror(errno));
        free(c);
        free(cap);
        free(fit);
        return SERVOCTL_EXIT_USAGE;
    }
    char why[256] = "";
    int rc = SERVOCTL_EXIT_OK;
    fputc('{', rep);

    /* 1. the backup */
    c->nparams = params_count();
    if (c->nparams > CM_PARAMS_MAX) {
        rc = cm_fail(c, rep, "backup", "the parameter table is larger than CM_PARAMS_MAX", SERVOCTL_EXIT_USAGE);
        goto out;
    }
    for (int32_t i = 0; i < c->nparams && rc == SERVOCTL_EXIT_OK; ++i) {
        rc = servoctl_param_read(s, i, &c->backup[i]);
    }
    if (rc != SERVOCTL_EXIT_OK) {
        rc = cm_fail(c, rep, "backup", "the parameters could not be read", rc);
        goto out;
    }
    cm_say(c, "%ld parameters read (the backup)", (long)c->nparams);
    const int32_t i_rate = cm_index("ctrl_rate_hz"), i_enc = cm_index("enc_mm_per_count"),
                  i_lim = cm_index("cmd_limit_v");
    c->rate_hz = (o->rate_hz > 0.0) ? o->rate_hz : cm_value(&c->backup[i_rate]);
    c->mm_per_count = cm_value(&c->backup[i_enc]);
    c->cmd_limit_v = cm_value(&c->backup[i_lim]);
    if (!(c->rate_hz > 0.0)) {
        /* ctrl_rate_hz 0: the board's nominal rate, which no frame carries; measured */
        if ((rc = servoctl_rate_measure(s, &c->rate_hz)) != SERVOCTL_EXIT_OK) {
            rc = cm_fail(c, rep, "rate", "the drive's rate could not be measured: give --rate-hz", rc);
            goto out;
        }
        cm_say(c, "the drive runs at %.0f Hz (measured from its heartbeats)", c->rate_hz);
    }
    if (o->amp_v > c->cmd_limit_v) {
        snprintf(why, sizeof why, "--amp %.6g V above the drive's cmd_limit_v %.6g V", o->amp_v, c->cmd_limit_v);
        rc = cm_fail(c, rep, "excitation", why, SERVOCTL_EXIT_USAGE);
        goto out;
    }

    /* 2. HOLD, the recorder armed first: the enable and HOLD's settling are the first records
     *    (what a HOLD that does not hold shows) */
    servoctl_status_t st;
    if ((rc = servoctl_status_read(s, &st)) != SERVOCTL_EXIT_OK) {
        rc = cm_fail(c, rep, "status", "no status", rc);
        goto out;
    }
    if (st.hb.state == SERVO_STATE_FAULT || st.hb.faults != 0u) {
        snprintf(why, sizeof why, "the drive is in FAULT (faults 0x%04x): clear it first", (unsigned)st.hb.faults);
        rc = cm_fail(c, rep, "state", why, SERVOCTL_EXIT_REFUSED);
        goto out;
    }
    if (st.hb.state != SERVO_STATE_DISABLED && st.hb.state != SERVO_STATE_HOLD) {
        snprintf(why, sizeof why, "the drive is %s: stop it (hold or disable) first", servoctl_state_name(st.hb.state));
        rc = cm_fail(c, rep, "state", why, SERVOCTL_EXIT_REFUSED);
        goto out;
    }
    if ((rc = cm_arm_now(c)) != SERVOCTL_EXIT_OK) {
        rc = cm_fail(c, rep, "recorder", "the recorder refused its arm", rc);
        goto out;
    }
    if (st.hb.state == SERVO_STATE_DISABLED) {
        if ((rc = cm_enable(c)) != SERVOCTL_EXIT_OK) {
            rc = cm_fail(c, rep, "enable", "the drive refused ENABLE", rc);
            goto out;
        }
        c->enabled_by_us = true;
    }
    rc = cm_settle(c, why, sizeof why);
    if (rc == SERVOCTL_EXIT_REFUSED) {
        (void)cm_diagnose(c, cap, why, sizeof why);
    }
    if (rc != SERVOCTL_EXIT_OK) {
        rc = cm_fail(c, rep, "hold", why[0] != '\0' ? why : "no status after ENABLE", rc);
        goto out;
    }

    /* 3. the excitation; one that leaves its window, passes the following bound or saturates is
     *    run again at half the amplitude (CM_AMP_TRIES in all): the axis, not the person, sets it */
    double amp = o->amp_v;
    int32_t tries = 0;
    bool diagnosed = false;
    for (;;) {
        uint16_t end = 0u;
        why[0] = '\0';
        rc = cm_excite(c, cap, amp, &end, why, sizeof why);
        tries += 1;
        const bool too_much = end == (uint16_t)EXCITE_END_WINDOW || end == (uint16_t)EXCITE_END_FOLLOWING ||
                              end == (uint16_t)EXCITE_END_SATURATION;
        if (rc == SERVOCTL_EXIT_OK || !too_much || tries >= CM_AMP_TRIES) {
            break;
        }
        if (cm_diagnose(c, cap, why, sizeof why)) {
            diagnosed = true; /* reversed, or no motion: a smaller excitation would not help */
            break;
        }
        cm_say(c, "%s: again at +-%.3g V", why, amp / 2.0);
        amp /= 2.0;
        can_reply_t r;
        /* HOLD anew where the axis is (a law that held the start through a large excursion may
         * not bring it back: measured on the x2 axis with the paper's model, a limit cycle) */
        if ((rc = servoctl_rec_stop(s, &r)) != SERVOCTL_EXIT_OK || (rc = cm_disable(c)) != SERVOCTL_EXIT_OK ||
            (rc = cm_wait_still(c)) != SERVOCTL_EXIT_OK || (rc = cm_enable(c)) != SERVOCTL_EXIT_OK) {
            break;
        }
        c->enabled_by_us = true;
        if ((rc = cm_settle(c, why, sizeof why)) != SERVOCTL_EXIT_OK) {
            break;
        }
        cm_free(cap);
        memset(cap, 0, sizeof *cap);
        if ((rc = cm_arm_now(c)) != SERVOCTL_EXIT_OK) {
            break;
        }
    }
    if (rc != SERVOCTL_EXIT_OK) {
        if (rc == SERVOCTL_EXIT_REFUSED && why[0] != '\0' && !diagnosed) {
            (void)cm_diagnose(c, cap, why, sizeof why);
        }
        rc = cm_fail(c, rep, "excitation", why[0] != '\0' ? why : "the drive refused the excitation", rc);
        goto out;
    }
    fprintf(rep, "\"rate_hz\":%.9g,\"enc_mm_per_count\":%.9g,\"excitation\":{\"amp_v\":%.6g,\"tries\":%ld,\"bit_s\":%.6g,"
                 "\"bits\":%ld,\"window_mm\":%.6g,\"excursion_mm\":%.6g,\"segments\":%ld,\"records\":%ld,"
                 "\"upload_frames\":%ld,\"seconds\":%.3f},",
            c->rate_hz, c->mm_per_count, amp, (long)tries, o->bit_s, (long)o->bits, o->window_mm, cap->excursion_mm,
            (long)cap->count, (long)cap->records, (long)cap->upload_frames,
            (double)(servoctl_now(s) - c->t0_us) * 1e-6);

    if (o->capture[0] != '\0' && cm_write_capture(o->capture, cap) != 0) {
        snprintf(why, sizeof why, "cannot write %.200s", o->capture);
        rc = cm_fail(c, rep, "capture", why, SERVOCTL_EXIT_USAGE);
        goto out;
    }

    /* 4. the fit: seconds of computation on a slow host with nothing on the bus, so the drive is
     *    disabled first (HOLD would trip its host watchdog: measured in the guest kernel's emulated
     *    CPU, host_lost 4 s into the fit) */
    if ((rc = cm_disable(c)) != SERVOCTL_EXIT_OK) {
        rc = cm_fail(c, rep, "fit", "the drive refused DISABLE before the fit", rc);
        goto out;
    }
    commission_data_t data;
    cm_data(c, cap, &data);
    commission_fit_opts_t fo;
    commission_fit_defaults(&fo);
    if (commission_fit(&data, &fo, fit, why, sizeof why) != 0) {
        rc = cm_fail(c, rep, "fit", why, SERVOCTL_EXIT_REFUSED);
        goto out;
    }
    /* A drive at its board's nominal rate (ctrl_rate_hz 0) stays there: the rate the fit was told
     * (given or measured) is that rate, and writing it as a number would only pin it. */
    if (cm_value(&c->backup[i_rate]) == 0.0) {
        for (int32_t i = 0; i < fit->nadmissible; ++i) {
            for (int32_t j = 0; j < fit->admissible[i].nparams; ++j) {
                if (strcmp(fit->admissible[i].params[j].name, "ctrl_rate_hz") == 0) {
                    fit->admissible[i].params[j].value = 0.0;
                }
            }
        }
    }
    fputs("\"fit\":", rep);
    commission_fit_json(rep, fit);
    fputc(',', rep);
    cm_say(c, "fit: %ld admissible candidates", (long)fit->nadmissible);

    if (o->dry_run) {
        if (o->out[0] != '\0' &&
            params_file_write(o->out, fit->admissible[0].params, fit->admissible[0].nparams, why, sizeof why) != 0) {
            rc = cm_fail(c, rep, "write", why, SERVOCTL_EXIT_USAGE);
            goto out;
        }
        if (c->enabled_by_us) {
            (void)cm_disable(c);
        }
        cm_say(c, "dry run: nothing written to the drive");
        fprintf(rep, "\"result\":\"dry-run\",\"seconds\":%.3f}\n", (double)(servoctl_now(s) - c->t0_us) * 1e-6);
        goto out;
    }

    /* 5. the verification runs */
    int32_t best = -1;
    const int32_t k = (fit->nadmissible < o->candidates) ? fit->nadmissible : o->candidates;
    cm_verify_t ver[COMMISSION_CANDIDATES_MAX];
    fputs("\"verify\":[", rep);
    for (int32_t i = 0; i < k; ++i) {
        const commission_candidate_t *cd = &fit->admissible[i];
        cm_verify(c, cd, &ver[i]);
        cm_say(c, "verify ARX(%ld,%ld): %s max %.2f um RMS %.3f um over %ld ticks%s%s", (long)cd->na, (long)cd->nb,
               ver[i].passed ? "passed" : "FAILED", ver[i].max_um, ver[i].rms_um, (long)ver[i].ticks,
               ver[i].passed ? "" : ": ", ver[i].why);
        fprintf(rep, "%s{\"na\":%ld,\"nb\":%ld,\"run\":", i > 0 ? "," : "", (long)cd->na, (long)cd->nb);
        cm_json_verify(rep, &ver[i]);
        fputc('}', rep);
        /* the steady RMS decides: the max at a few um is one or two 5 um counts of the encoder,
         * and ranked the x2 axis's candidates differently from the run that follows (measured:
         * verification max 5.87 um, the same model's 9-period run 9.58 um; RMS 2.03 / 2.02) */
        if (ver[i].passed && (best < 0 || ver[i].rms_um < ver[best].rms_um)) {
            best = i;
        }
    }
    fputs("],", rep);
    if (best < 0) {
        rc = cm_fail(c, rep, "verify", "no candidate passed its verification run", SERVOCTL_EXIT_REFUSED);
        goto out;
    }

    /* 6. the best, written and saved */
    const commission_candidate_t *win = &fit->admissible[best];
    rc = cm_disable(c);
    if (rc == SERVOCTL_EXIT_OK) {
        rc = cm_write(c, win->params, win->nparams);
    }
    if (rc == SERVOCTL_EXIT_OK && !o->no_save) {
        const can_cmd_t save = {.cmd = CAN_CMD_SAVE};
        rc = cm_simple(c, &save, NULL);
    }
    if (rc != SERVOCTL_EXIT_OK) {
        rc = cm_fail(c, rep, "save", "the drive refused the parameters or the SAVE", rc);
        goto out;
    }
    if (o->out[0] != '\0' && params_file_write(o->out, win->params, win->nparams, why, sizeof why) != 0) {
        cm_say(c, "%s", why);
        rc = SERVOCTL_EXIT_USAGE;
    }
    c->wrote = false; /* kept */
    cm_say(c, "commissioned: ARX(%ld,%ld)%s", (long)win->na, (long)win->nb, o->no_save ? " (not saved)" : ", saved");
    fprintf(rep, "\"chosen\":{\"na\":%ld,\"nb\":%ld},\"saved\":%s,\"result\":\"ok\",\"seconds\":%.3f}\n", (long)win->na,
            (long)win->nb, o->no_save ? "false" : "true", (double)(servoctl_now(s) - c->t0_us) * 1e-6);
out:
    if (!rep_to_out) {
        fclose(rep);
    } else {
        fflush(rep);
    }
    cm_free(cap);
    commission_fit_free(fit);
    free(fit);
    free(cap);
    free(c);
    return rc;
}

/* commission [options]: every value checked here, before anything is sent. */
bool servoctl_args_commission(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)err;
    servoctl_commission_opts_t *o = &c->cm;
    memset(o, 0, sizeof *o);
    o->window_mm = 5.0;
    o->fe_mm = 0.0; /* 0: the window (set below) */
    o->amp_v = 1.0;
    o->bit_s = 0.02;
    o->bits = 2 * EXCITE_PRBS_PERIOD;
    o->verify_amp_mm = 20.0;
    o->verify_freq_hz = 0.25;
    o->settle_periods = 3;
    o->verify_periods = 3;
    o->candidates = 3;
    o->accept_max_mm = 0.1;
    /* name, where, lowest, highest, integer */
    struct num {
        const char *name;
        double *d;
        int32_t *i;
        double lo, hi;
    } nums[] = {
        {"--window", &o->window_mm, NULL, 1e-3, 1e4},      {"--fe", &o->fe_mm, NULL, 1e-3, 1e4},
        {"--amp", &o->amp_v, NULL, 1e-6, 1e3},             {"--bit-s", &o->bit_s, NULL, 1e-6, 60.0},
        {"--bits", NULL, &o->bits, 1.0, 65535.0},          {"--rate-hz", &o->rate_hz, NULL, 1.0, 1e6},
        {"--verify-amp", &o->verify_amp_mm, NULL, 1e-3, 1e4}, {"--verify-freq", &o->verify_freq_hz, NULL, 1e-3, 1e3},
        {"--settle-periods", NULL, &o->settle_periods, 1.0, 100.0},
        {"--verify-periods", NULL, &o->verify_periods, 1.0, 100.0},
        {"--candidates", NULL, &o->candidates, 1.0, (double)COMMISSION_CANDIDATES_MAX},
        {"--accept-max-mm", &o->accept_max_mm, NULL, 1e-6, 1e4},
    };
    for (int32_t i = 0; i < argc && *bad == NULL; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--dry-run") == 0) {
            o->dry_run = true;
            continue;
        }
        if (strcmp(a, "--no-save") == 0) {
            o->no_save = true;
            continue;
        }
        if (i + 1 >= argc) {
            *bad = a;
            break;
        }
        const char *v = argv[++i];
        if (strcmp(a, "--report") == 0 || strcmp(a, "--out") == 0 || strcmp(a, "--capture") == 0) {
            char *dst = (a[2] == 'r') ? o->report : (a[2] == 'o') ? o->out : o->capture;
            if (strlen(v) >= SERVOCTL_FILE_MAX || v[0] == '\0') {
                *bad = v;
            } else {
                strcpy(dst, v);
            }
            continue;
        }
        bool known = false;
        for (size_t k = 0; k < sizeof nums / sizeof nums[0] && !known; ++k) {
            if (strcmp(a, nums[k].name) != 0) {
                continue;
            }
            known = true;
            double x;
            if (!servoctl_parse_double(v, &x) || x < nums[k].lo || x > nums[k].hi ||
                (nums[k].i != NULL && x != floor(x))) {
                *bad = v;
            } else if (nums[k].i != NULL) {
                *nums[k].i = (int32_t)x;
            } else {
                *nums[k].d = x;
            }
        }
        if (!known) {
            *bad = a;
        }
    }
    /* In HOLD the following error is the distance from the held start, the window's measure: a
     * bound tighter than the window only halves the excitation the axis could take (measured at
     * 1 kHz: 2 mm stops 1 V and 0.5 V, and the 0.25 V fit is too noisy to track; 0.5 V tracks as
     * the offline model does). --fe makes it tighter where a user wants that. */
    if (o->fe_mm == 0.0) {
        o->fe_mm = o->window_mm;
    }
    if (*bad == NULL && o->bits > EXCITE_BITS_MAX) {
        *bad = "(--bits above the drive's EXCITE_BITS_MAX)";
    }
    return true;
}
