/* SPDX-License-Identifier: MIT */
/*
 * servoctl's side (client) of the drive's block upload (docs/can-protocol.md, "Block upload";
 * the drive's side is firmware/app/src/block_xfer.c): INITIATE, START, the segments of each block
 * taken in order, an ACK per block with the last sequence number received in order (the drive
 * resends from there), the end with the CRC-32 checked against the bytes received, END. A request
 * that hears nothing is repeated (the drive answers a repetition again); a drive's abort, silence
 * past the repeats or a CRC mismatch is a clear error, and the drive is told (ABORT) where it can
 * still hear. Host only, over servoctl's transport (bus.c). `servoctl upload` writes the object's
 * bytes (4 little-endian bytes per 32-bit word) to a file.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "servo/servo_err.h"
#include "servoctl_internal.h"

#define SERVOCTL_UPLOAD_PHASE_IDLE 0u /* REPLY detail: the drive's transfer phase, 0 = idle */

/* CRC-32 as zlib computes it (reflected 0xEDB88320, init and final xor all ones), bit by bit:
 * the host's own, not the firmware's (recorder.c), so the check is independent of the drive. */
static uint32_t servoctl_crc32(const uint8_t *p, int32_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (int32_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) {
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
        }
    }
    return c ^ 0xFFFFFFFFu;
}

static bool servoctl_upload_send(servoctl_session_t *s, const can_upload_t *u, servoctl_upload_t *st)
{
    can_cmd_t c;
    memset(&c, 0, sizeof c);
    c.cmd = CAN_CMD_UPLOAD;
    c.up = *u;
    st->frames_out += 1;
    return servoctl_send(s, &c);
}

static can_upload_t servoctl_upload_req(uint16_t cs, uint16_t object, uint16_t blksize, uint16_t ackseq,
                                        uint16_t block, uint16_t reason)
{
    const can_upload_t u = {cs, object, blksize, ackseq, block, reason};
    return u;
}

/* Best effort: the drive stops at once instead of at its timeout. */
static void servoctl_upload_abort(servoctl_session_t *s, servo_err_t why, servoctl_upload_t *st)
{
    const can_upload_t a = servoctl_upload_req(CAN_UPLOAD_ABORT, 0u, 0u, 0u, 0u, (uint16_t)why);
    (void)servoctl_upload_send(s, &a, st);
}

static int servoctl_upload_fail(servoctl_session_t *s, int rc, const char *fmt, const char *what, unsigned long a,
                                unsigned long b)
{
    servoctl_where(s->env->err, s->line);
    fprintf(s->env->err, "upload: ");
    fprintf(s->env->err, fmt, what, a, b);
    fputc('\n', s->env->err);
    return rc;
}

/* A REPLY to UPLOAD: true when it ends the transfer (a refusal of INITIATE or the drive's abort:
 * detail = phase idle, reason != 0); a refusal of a repeated request leaves it running. */
static bool servoctl_upload_ended(const hal_can_frame_t *f, can_reply_t *r)
{
    if ((f->id & CAN_CODEC_CMD_MASK) != CAN_CMD_REPLY) {
        return false;
    }
    can_codec_decode_reply(f, r);
    return r->cmd == CAN_CMD_UPLOAD && r->reason != (uint16_t)SERVO_OK && r->detail == SERVOCTL_UPLOAD_PHASE_IDLE;
}

static int servoctl_upload_aborted(servoctl_session_t *s, const can_reply_t *r)
{
    servoctl_where(s->env->err, s->line);
    fprintf(s->env->err, "upload aborted by the drive: %s\n", servo_err_name((servo_err_t)r->reason));
    return SERVOCTL_EXIT_REFUSED;
}

/* INITIATE and its answer: 0 with *info, else the exit status (message printed). */
static int servoctl_upload_initiate(servoctl_session_t *s, uint16_t object, uint16_t blksize, can_upload_info_t *info,
                                    servoctl_upload_t *st)
{
    const can_upload_t init = servoctl_upload_req(CAN_UPLOAD_INITIATE, object, blksize, 0u, 0u, 0u);
    if (!servoctl_upload_send(s, &init, st)) {
        return SERVOCTL_EXIT_NO_ANSWER;
    }
    const int64_t deadline = servoctl_now(s) + s->timeout_us;
    hal_can_frame_t f;
    int got;
    while ((got = servoctl_recv(s, deadline, &f)) > 0) {
        st->frames_in += 1;
        can_reply_t r;
        if (servoctl_upload_ended(&f, &r)) {
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "upload refused: %s (state=%s)\n", servo_err_name((servo_err_t)r.reason),
                    servoctl_state_name(r.state));
            return SERVOCTL_EXIT_REFUSED;
        }
        if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_REPLY && r.cmd == CAN_CMD_UPLOAD) {
            /* a transfer already running (not ours: we have not started one): BUSY */
            servoctl_where(s->env->err, s->line);
            fprintf(s->env->err, "upload refused: %s (a transfer is running)\n", servo_err_name((servo_err_t)r.reason));
            return SERVOCTL_EXIT_REFUSED;
        }
        if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_UPLOAD_INFO) {
            can_codec_decode_upload_info(&f, info);
            if (info->end == 0u) {
                return SERVOCTL_EXIT_OK;
            }
        }
    }
    if (got == 0) {
        servoctl_upload_abort(s, SERVO_E_TIMEOUT, st); /* in case INITIATE arrived and its answer did not */
        return servoctl_no_answer(s, CAN_CMD_UPLOAD);
    }
    return SERVOCTL_EXIT_NO_ANSWER;
}

int servoctl_upload(servoctl_session_t *s, uint16_t object, uint16_t blksize, servoctl_upload_t *st)
{
    memset(st, 0, sizeof *st);
    can_upload_info_t info;
    int rc = servoctl_upload_initiate(s, object, blksize, &info, st);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    st->words = info.words;
    st->crc = info.crc;
    const uint16_t blk = (info.blksize >= 1u && info.blksize <= blksize) ? info.blksize : blksize;
    const int32_t bytes = (int32_t)info.words * 4;
    const int32_t segs = (bytes + CAN_UPLOAD_SEG_BYTES - 1) / CAN_UPLOAD_SEG_BYTES;
    uint8_t *data = calloc((size_t)segs * CAN_UPLOAD_SEG_BYTES + 1u, 1u);
    if (data == NULL) {
        servoctl_upload_abort(s, SERVO_E_CAPACITY, st);
        return servoctl_upload_fail(s, SERVOCTL_EXIT_NO_ANSWER, "%s (%lu words)%.0lu", "out of memory",
                                    (unsigned long)info.words, 0ul);
    }
    int32_t pos = 0;        /* segments received in order */
    uint16_t block = 0u;    /* the block the drive is sending */
    can_upload_t last = servoctl_upload_req(CAN_UPLOAD_START, 0u, 0u, 0u, 0u, 0u);
    int32_t repeats = 0;
    bool have_end = false;
    rc = servoctl_upload_send(s, &last, st) ? SERVOCTL_EXIT_OK : SERVOCTL_EXIT_NO_ANSWER;
    while (rc == SERVOCTL_EXIT_OK && !have_end) {
        const int32_t left = segs - pos;
        const int32_t count = (left < (int32_t)blk) ? left : (int32_t)blk;
        int32_t expected = 1;
        bool heard = false;
        hal_can_frame_t f;
        int got;
        /* Silence: the drive sends a block back to back, so one timeout without a frame ends it. */
        while ((got = servoctl_recv(s, servoctl_now(s) + s->timeout_us, &f)) > 0) {
            st->frames_in += 1;
            const uint32_t id = f.id & CAN_CODEC_CMD_MASK;
            can_reply_t r;
            if (servoctl_upload_ended(&f, &r)) {
                free(data);
                return servoctl_upload_aborted(s, &r);
            }
            if (id == CAN_CMD_UPLOAD_INFO) {
                can_upload_info_t end;
                can_codec_decode_upload_info(&f, &end);
                if (end.end == 1u && pos == segs) {
                    if (end.words != info.words || end.crc != info.crc) {
                        servoctl_upload_abort(s, SERVO_E_CRC, st);
                        free(data);
                        return servoctl_upload_fail(s, SERVOCTL_EXIT_BAD_DATA,
                                                    "%s: the end says %lu words, CRC 0x%08lx, unlike its start",
                                                    "object changed", (unsigned long)end.words, (unsigned long)end.crc);
                    }
                    have_end = true;
                    break;
                }
                continue;
            }
            if (id != CAN_CMD_UPLOAD_SEG || pos == segs) {
                continue; /* heartbeats, telemetry, other answers */
            }
            heard = true;
            can_upload_seg_t sg;
            can_codec_decode_upload_seg(&f, &sg);
            if ((int32_t)sg.seq == expected && expected <= count) {
                for (int32_t i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
                    data[(size_t)(pos + expected - 1) * CAN_UPLOAD_SEG_BYTES + (size_t)i] = (uint8_t)sg.data[i];
                }
                expected += 1;
            }
            /* The block's end (with a gap or not); before anything of the block came in order it
             * may be a duplicate of the previous block's end (CAN's double reception): ignored. */
            if (((int32_t)sg.seq >= count || sg.last != 0u) && expected > 1) {
                break;
            }
        }
        if (got < 0) {
            rc = SERVOCTL_EXIT_NO_ANSWER;
            break;
        }
        if (have_end) {
            break;
        }
        if (!heard) {
            if (++repeats > SERVOCTL_UPLOAD_REPEATS) {
                servoctl_upload_abort(s, SERVO_E_TIMEOUT, st);
                free(data);
                return servoctl_upload_fail(s, SERVOCTL_EXIT_NO_ANSWER,
                                            "%s after %lu of %lu segments (the drive fell silent)", "timeout",
                                            (unsigned long)pos, (unsigned long)segs);
            }
            st->repeats += 1;
            rc = servoctl_upload_send(s, &last, st) ? SERVOCTL_EXIT_OK : SERVOCTL_EXIT_NO_ANSWER;
            continue;
        }
        repeats = 0;
        const uint16_t ackseq = (uint16_t)(expected - 1);
        st->resumes += (ackseq < count) ? 1 : 0;
        st->blocks += 1;
        pos += ackseq;
        last = servoctl_upload_req(CAN_UPLOAD_ACK, 0u, blk, ackseq, block, 0u);
        block = (uint16_t)(block + 1u);
        rc = servoctl_upload_send(s, &last, st) ? SERVOCTL_EXIT_OK : SERVOCTL_EXIT_NO_ANSWER;
    }
    if (rc != SERVOCTL_EXIT_OK) {
        free(data);
        return rc;
    }
    const uint32_t crc = servoctl_crc32(data, bytes); /* of the bytes as they came */
    if (crc != info.crc) {
        servoctl_upload_abort(s, SERVO_E_CRC, st);
        free(data);
        return servoctl_upload_fail(s, SERVOCTL_EXIT_BAD_DATA, "%s: received 0x%08lx, the drive says 0x%08lx",
                                    "CRC mismatch", (unsigned long)crc, (unsigned long)info.crc);
    }
    const can_upload_t end = servoctl_upload_req(CAN_UPLOAD_END, 0u, 0u, 0u, 0u, 0u);
    for (int32_t tries = 0; tries <= SERVOCTL_UPLOAD_REPEATS; ++tries) {
        if (!servoctl_upload_send(s, &end, st)) {
            break;
        }
        const int64_t deadline = servoctl_now(s) + s->timeout_us;
        hal_can_frame_t f;
        int got;
        bool answered = false;
        while ((got = servoctl_recv(s, deadline, &f)) > 0) {
            st->frames_in += 1;
            can_reply_t r;
            if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_REPLY) {
                can_codec_decode_reply(&f, &r);
                /* 0: idle now; a refusal with phase idle: an earlier END was taken (its REPLY lost) */
                answered = r.cmd == CAN_CMD_UPLOAD && (r.reason == (uint16_t)SERVO_OK || r.detail == SERVOCTL_UPLOAD_PHASE_IDLE);
                if (answered) {
                    break;
                }
            }
        }
        if (answered || got < 0) {
            break;
        }
    }
    /* The data are whole and checked: a lost END answer only leaves the drive to its timeout. */
    st->data = malloc((size_t)bytes + 1u);
    if (st->data == NULL) {
        free(data);
        return servoctl_upload_fail(s, SERVOCTL_EXIT_NO_ANSWER, "%s (%lu words)%.0lu", "out of memory",
                                    (unsigned long)info.words, 0ul);
    }
    memcpy(st->data, data, (size_t)bytes);
    st->bytes = bytes;
    free(data);
    return SERVOCTL_EXIT_OK;
}

/* upload [--object capture|params] --out FILE */
bool servoctl_args_upload(servoctl_cmd_t *c, int32_t argc, char *const argv[], const char **bad, FILE *err)
{
    (void)err;
    c->object = BLOCK_OBJECT_CAPTURE;
    bool have_out = false;
    for (int32_t i = 0; i < argc && *bad == NULL; ++i) {
        if (strcmp(argv[i], "--object") == 0 && i + 1 < argc) {
            i += 1;
            if (strcmp(argv[i], "capture") == 0) {
                c->object = BLOCK_OBJECT_CAPTURE;
            } else if (strcmp(argv[i], "params") == 0) {
                c->object = BLOCK_OBJECT_PARAMS;
            } else {
                *bad = argv[i];
            }
        } else if (strcmp(argv[i], "--out") == 0 && i + 1 < argc) {
            i += 1;
            if (strlen(argv[i]) >= sizeof c->file || argv[i][0] == '\0') {
                *bad = argv[i];
            } else {
                strcpy(c->file, argv[i]);
                have_out = true;
            }
        } else {
            *bad = argv[i];
        }
    }
    if (*bad == NULL && !have_out) {
        *bad = "(--out FILE missing)";
    }
    return true;
}

int servoctl_upload_cmd(servoctl_session_t *s, const servoctl_cmd_t *cmd)
{
    servoctl_upload_t st;
    const int rc = servoctl_upload(s, cmd->object, (uint16_t)CAN_UPLOAD_SEQ_MAX, &st);
    if (rc != SERVOCTL_EXIT_OK) {
        return rc;
    }
    const bool to_out = strcmp(cmd->file, "-") == 0;
    FILE *f = to_out ? s->env->out : fopen(cmd->file, "wb");
    if (f == NULL) {
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "cannot write %s: %s\n", cmd->file, strerror(errno));
        free(st.data);
        return SERVOCTL_EXIT_USAGE;
    }
    const bool wrote = fwrite(st.data, 1u, (size_t)st.bytes, f) == (size_t)st.bytes;
    const bool closed = to_out ? (fflush(f) == 0) : (fclose(f) == 0);
    free(st.data);
    if (!wrote || !closed) {
        servoctl_where(s->env->err, s->line);
        fprintf(s->env->err, "cannot write %s\n", cmd->file);
        return SERVOCTL_EXIT_USAGE;
    }
    if (!to_out) {
        fprintf(s->env->out, "ok words=%lu bytes=%ld crc=0x%08lx blocks=%ld resumes=%ld repeats=%ld file=%s\n",
                (unsigned long)st.words, (long)st.bytes, (unsigned long)st.crc, (long)st.blocks, (long)st.resumes,
                (long)st.repeats, cmd->file);
    }
    return SERVOCTL_EXIT_OK;
}
