/* SPDX-License-Identifier: MIT */
/*
 * servoctl's quiet requests: a parameter read, a write, the status, a wait, the recorder's arm /
 * stop / status and a capture's records, each returning what it got instead of printing it (the
 * verbs print; commission and scope compose these). Frames are built and read only by the
 * firmware's codec (can_codec.h). Host only.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "servo/app/recorder.h"
#include "servoctl_internal.h"

int servoctl_param_read(servoctl_session_t *s, int32_t index, params_value_t *out)
{
    const can_cmd_t c = {.cmd = CAN_CMD_GET_PARAM, .index = (uint16_t)index};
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
                return (r.reason != (uint16_t)SERVO_OK) ? servoctl_refused(s, &r) : SERVOCTL_EXIT_REFUSED;
            }
        } else if (id == CAN_CMD_PARAM_VALUE) {
            /* PARAM_VALUE has SET_PARAM's layout: the codec reads it under SET_PARAM's ID. */
            hal_can_frame_t as_set = f;
            as_set.id = can_codec_id(s->node, CAN_CMD_SET_PARAM);
            can_cmd_t v;
            if (can_codec_decode(&as_set, &v) != SERVO_OK || v.index != c.index) {
                continue;
            }
            *out = v.value;
            return SERVOCTL_EXIT_OK;
        }
    }
    return (got < 0) ? SERVOCTL_EXIT_NO_ANSWER : servoctl_no_answer(s, CAN_CMD_GET_PARAM);
}

int servoctl_param_write(servoctl_session_t *s, int32_t index, const params_value_t *v)
{
    const can_cmd_t c = {.cmd = CAN_CMD_SET_PARAM, .index = (uint16_t)index, .value = *v};
    can_reply_t r;
    return servoctl_simple(s, &c, &r);
}

/* Tick a came before tick b (the drive's tick counter wraps: compared modulo 2^32). */
bool servoctl_tick_before(uint32_t a, uint32_t b)
{
    return (uint32_t)(a - b) > UINT32_C(0x7FFFFFFF);
}

int servoctl_status_read(servoctl_session_t *s, servoctl_status_t *st)
{
    memset(st, 0, sizeof *st);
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
    bool have_hb = false;
    hal_can_frame_t f;
    int got = 0;
    while (!(have_hb && st->have_pos) && (got = servoctl_recv(s, deadline, &f)) > 0) {
        const uint32_t cmd = f.id & CAN_CODEC_CMD_MASK;
        if (cmd == CAN_CMD_HEARTBEAT && !have_hb) {
            can_codec_decode_heartbeat(&f, &st->hb);
            have_hb = !(heard && servoctl_tick_before(st->hb.tick, heard_tick));
        } else if (cmd == CAN_CMD_TELEM_POS && have_hb) {
            can_codec_decode_f32_pair(&f, &st->pos_mm, &st->err_mm);
            st->have_pos = true;
        }
    }
    if (got < 0) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    return have_hb ? SERVOCTL_EXIT_OK : servoctl_no_answer(s, CAN_CMD_GET_STATUS);
}

int servoctl_wait_us(servoctl_session_t *s, int64_t us)
{
    const int64_t deadline = servoctl_now(s) + us;
    hal_can_frame_t f;
    int got;
    while ((got = servoctl_recv(s, deadline, &f)) > 0) {
        /* frames while waiting are not answers to anything */
    }
    return (got < 0) ? SERVOCTL_EXIT_NO_ANSWER : SERVOCTL_EXIT_OK;
}

int servoctl_rec_arm(servoctl_session_t *s, const servoctl_rec_arm_t *a, can_reply_t *r)
{
    const can_cmd_t c = {.cmd = CAN_CMD_REC_ARM,
                         .rec = {.trigger = a->trigger, .sel = a->sel, .pre_pct = a->pre_pct,
                                 .decimation = a->decimation, .level = a->level}};
    return servoctl_simple(s, &c, r);
}

/* The REPLY's reason is the caller's: a stop that races the capture's own end is refused (no
 * capture running), which is no error to a caller that only wants the capture to end. */
int servoctl_rec_stop(servoctl_session_t *s, can_reply_t *r)
{
    const can_cmd_t c = {.cmd = CAN_CMD_REC_STOP};
    return servoctl_request(s, &c, r);
}

int servoctl_capture_status(servoctl_session_t *s, uint16_t *recorder, uint16_t *excite)
{
    const can_cmd_t c = {.cmd = CAN_CMD_CAPTURE_STATUS};
    can_reply_t r;
    const int rc = servoctl_simple(s, &c, &r);
    if (rc == SERVOCTL_EXIT_OK) {
        *recorder = (uint16_t)(r.detail & 0xFFu);
        *excite = (uint16_t)(r.detail >> 8);
    }
    return rc;
}

static uint32_t servoctl_le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static float servoctl_f32_of(uint32_t bits)
{
    float v;
    memcpy(&v, &bits, sizeof v);
    return v;
}

int servoctl_capture_records(servoctl_session_t *s, servoctl_records_t *out)
{
    memset(out, 0, sizeof *out);
    servoctl_upload_t up;
    const int rc = servoctl_upload(s, BLOCK_OBJECT_CAPTURE, (uint16_t)CAN_UPLOAD_SEQ_MAX, &up);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const int32_t rec_bytes = 4 * RECORDER_RECORD_WORDS;
    if (up.bytes % rec_bytes != 0) {
        free(up.data);
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "capture of %ld bytes is not whole records of %ld bytes\n", (long)up.bytes,
                (long)rec_bytes);
        return SERVOCTL_EXIT_BAD_DATA;
    }
    out->n = up.bytes / rec_bytes;
    out->r = calloc((size_t)(out->n > 0 ? out->n : 1), sizeof *out->r);
    if (out->r == NULL) {
        free(up.data);
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    for (int32_t i = 0; i < out->n; ++i) {
        const uint8_t *p = up.data + (size_t)i * (size_t)rec_bytes;
        recorder_record_t *x = &out->r[i];
        x->pos_counts = (int32_t)servoctl_le32(p + 4 * RECORDER_CH_POS_COUNTS);
        x->ref_mm = servoctl_f32_of(servoctl_le32(p + 4 * RECORDER_CH_REF_MM));
        x->err_mm = servoctl_f32_of(servoctl_le32(p + 4 * RECORDER_CH_ERR_MM));
        x->cmd_v = servoctl_f32_of(servoctl_le32(p + 4 * RECORDER_CH_CMD_V));
        x->s_mm = servoctl_f32_of(servoctl_le32(p + 4 * RECORDER_CH_S_MM));
        x->status = servoctl_le32(p + 4 * RECORDER_CH_STATUS);
    }
    out->frames = up.frames_in + up.frames_out;
    out->resumes = up.resumes;
    free(up.data);
    return SERVOCTL_EXIT_OK;
}

void servoctl_records_free(servoctl_records_t *r)
{
    free(r->r);
    r->r = NULL;
    r->n = 0;
}

/* The drive's control rate, from its own heartbeats: with hb_period_s = 1 s the cyclic heartbeat
 * is due every round(1 s x rate) = rate ticks (servo_derive_timeout_ticks), and the background
 * sends it at the first pass that sees the count due, so consecutive heartbeats are at least rate
 * ticks apart and exactly that when a pass sees it on time: the smallest gap of
 * SERVOCTL_RATE_BEATS is the rate. hb_period_s is put back whatever happens. For a drive whose
 * ctrl_rate_hz is 0 (the board's nominal rate, which no frame carries). */
#define SERVOCTL_RATE_BEATS 5
int servoctl_rate_measure(servoctl_session_t *s, double *rate_hz)
{
    int32_t idx = -1;
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, "hb_period_s") == 0) {
            idx = i;
        }
    }
    params_value_t old;
    int rc = (idx < 0) ? SERVOCTL_EXIT_USAGE : servoctl_param_read(s, idx, &old);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const params_value_t one = {PARAMS_FLOAT, 1.0f, 0};
    if ((rc = servoctl_param_write(s, idx, &one)) != SERVOCTL_EXIT_OK) {
        return rc;
    }
    /* A heartbeat right after the change restarts the count; the next ones are a second apart. */
    const int64_t deadline = servoctl_now(s) + (int64_t)(SERVOCTL_RATE_BEATS + 1.5) * 1000000;
    uint32_t last = 0u, best = 0u;
    int32_t beats = 0;
    hal_can_frame_t f;
    int got;
    while (beats <= SERVOCTL_RATE_BEATS && (got = servoctl_recv(s, deadline, &f)) > 0) {
        if ((f.id & CAN_CODEC_CMD_MASK) != CAN_CMD_HEARTBEAT) {
            continue;
        }
        can_heartbeat_t hb;
        can_codec_decode_heartbeat(&f, &hb);
        const uint32_t gap = hb.tick - last;
        if (beats > 0 && gap > 0u && (best == 0u || gap < best)) {
            best = gap;
        }
        last = hb.tick;
        beats += 1;
    }
    const int rc_back = servoctl_param_write(s, idx, &old);
    if (rc_back != SERVOCTL_EXIT_OK) {
        return rc_back;
    }
    if (beats < 3 || best == 0u) {
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "the drive's rate could not be measured (%ld heartbeats in %d s): give --rate-hz\n",
                (long)beats, SERVOCTL_RATE_BEATS + 1);
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    *rate_hz = (double)best;
    return SERVOCTL_EXIT_OK;
}
