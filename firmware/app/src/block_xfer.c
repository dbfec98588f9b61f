/* SPDX-License-Identifier: MIT */
/*
 * The drive's side of the block upload (block_xfer.h). Background context throughout: the
 * background loop is the only caller, so nothing here is shared with the interrupt. Byte b of an
 * object is byte (b mod 4) of its word b / 4, least significant first: a word's bytes are taken
 * with shifts, never through a byte pointer (C28x: 16-bit char).
 */
#include "servo/app/block_xfer.h"

#include <stddef.h>

#include "servo/servo_config.h"

#define BLOCK_XFER_SEG_WORDS_MAX 3 /* 7 bytes starting anywhere in a word span at most 3 words */

servo_err_t block_xfer_init(block_xfer_t *x, uint32_t timeout_ticks)
{
    if (x == NULL) {
        return SERVO_E_NULL;
    }
    for (uint16_t i = BLOCK_XFER_OBJECT_CAPTURE; i < BLOCK_XFER_OBJECTS; ++i) {
        x->src[i].open = NULL;
        x->src[i].read = NULL;
        x->src[i].rec = NULL;
        x->src[i].ctx = NULL;
    }
    x->timeout_ticks = timeout_ticks;
    x->last_ticks = 0u;
    x->phase = BLOCK_XFER_IDLE;
    x->object = 0u;
    x->blksize = 0u;
    x->block = 0u;
    x->prev_block = 0u;
    x->prev_ack = 0u;
    x->has_prev = 0u;
    x->words = 0;
    x->crc = 0u;
    x->segs = 0;
    x->start = 0;
    x->count = 0;
    x->sent = 0;
    return SERVO_OK;
}

servo_err_t block_xfer_set_source(block_xfer_t *x, uint16_t object, const block_xfer_source_t *src)
{
    if (x == NULL) {
        return SERVO_E_NULL;
    }
    if (object >= BLOCK_XFER_OBJECTS) {
        return SERVO_E_UNKNOWN;
    }
    if (x->phase != BLOCK_XFER_IDLE) {
        return SERVO_E_BUSY;
    }
    if (src == NULL || src->open == NULL || src->read == NULL) {
        x->src[object].open = NULL;
        x->src[object].read = NULL;
        x->src[object].rec = NULL;
        x->src[object].ctx = NULL;
    } else {
        x->src[object] = *src;
    }
    return SERVO_OK;
}

void block_xfer_set_timeout(block_xfer_t *x, uint32_t timeout_ticks)
{
    x->timeout_ticks = timeout_ticks;
}

block_xfer_phase_t block_xfer_phase(const block_xfer_t *x)
{
    return x->phase;
}

static void block_xfer_reply(const block_xfer_t *x, servo_err_t reason, block_xfer_answer_t *ans)
{
    ans->kind = BLOCK_XFER_ANS_REPLY;
    ans->reason = reason;
    ans->detail = (uint16_t)x->phase;
}

/* UPLOAD_INFO: the answer to INITIATE (end 0) or the end of the upload (end 1). */
static void block_xfer_info(const block_xfer_t *x, uint16_t node, uint16_t end, block_xfer_answer_t *ans)
{
    const can_upload_info_t info = {x->blksize, end, (uint32_t)x->words, x->crc};
    ans->kind = BLOCK_XFER_ANS_FRAME;
    ans->reason = SERVO_OK;
    ans->detail = (uint16_t)x->phase;
    can_codec_encode_upload_info(node, &info, &ans->frame);
}

/* A new block at segment first: its segments go out from block_xfer_poll; none left: the end. */
static void block_xfer_begin(block_xfer_t *x, int32_t first, uint16_t block)
{
    const int32_t left = x->segs - first;
    x->start = first;
    x->block = block;
    x->count = (left < (int32_t)x->blksize) ? left : (int32_t)x->blksize;
    x->sent = 0;
    x->phase = (x->count > 0) ? BLOCK_XFER_SENDING : BLOCK_XFER_WAIT_END;
}

static block_xfer_ans_kind_t block_xfer_initiate(block_xfer_t *x, uint16_t node, const can_upload_t *req,
                                                 uint32_t now_ticks, block_xfer_answer_t *ans)
{
    if (x->phase != BLOCK_XFER_IDLE) {
        block_xfer_reply(x, SERVO_E_BUSY, ans);
        return ans->kind;
    }
    if (req->object >= BLOCK_XFER_OBJECTS || x->src[req->object].open == NULL) {
        block_xfer_reply(x, SERVO_E_UNKNOWN, ans);
        return ans->kind;
    }
    if (req->blksize < 1u || req->blksize > BLOCK_XFER_BLKSIZE_MAX) {
        block_xfer_reply(x, SERVO_E_RANGE, ans);
        return ans->kind;
    }
    const block_xfer_source_t *s = &x->src[req->object];
    int32_t words = 0;
    uint32_t crc = 0u;
    const servo_err_t err = s->open(s, &words, &crc);
    if (err != SERVO_OK) {
        block_xfer_reply(x, err, ans);
        return ans->kind;
    }
    if (words < 0 || (uint32_t)words > CAN_UPLOAD_WORDS_MAX) {
        block_xfer_reply(x, SERVO_E_CAPACITY, ans);
        return ans->kind;
    }
    x->object = req->object;
    x->words = words;
    x->crc = crc;
    x->segs = block_xfer_segments(words);
    x->blksize = req->blksize;
    x->block = 0u;
    x->has_prev = 0u;
    x->start = 0;
    x->count = 0;
    x->sent = 0;
    x->phase = BLOCK_XFER_WAIT_START;
    x->last_ticks = now_ticks;
    block_xfer_info(x, node, 0u, ans);
    return ans->kind;
}

static block_xfer_ans_kind_t block_xfer_start(block_xfer_t *x, uint16_t node, uint32_t now_ticks,
                                              block_xfer_answer_t *ans)
{
    /* START again while block 0 is unacknowledged (the host heard nothing): block 0 again. */
    const bool first_block = x->block == 0u && x->has_prev == 0u &&
                             (x->phase == BLOCK_XFER_SENDING || x->phase == BLOCK_XFER_WAIT_ACK);
    const bool empty_end = x->phase == BLOCK_XFER_WAIT_END && x->segs == 0;
    if (x->phase != BLOCK_XFER_WAIT_START && !first_block && !empty_end) {
        block_xfer_reply(x, SERVO_E_STATE, ans);
        return ans->kind;
    }
    x->last_ticks = now_ticks;
    block_xfer_begin(x, 0, 0u);
    if (x->phase == BLOCK_XFER_WAIT_END) { /* an empty object: the end at once */
        block_xfer_info(x, node, 1u, ans);
        return ans->kind;
    }
    ans->kind = BLOCK_XFER_ANS_NONE;
    return ans->kind;
}

static block_xfer_ans_kind_t block_xfer_ack(block_xfer_t *x, uint16_t node, const can_upload_t *req,
                                            uint32_t now_ticks, block_xfer_answer_t *ans)
{
    if (x->phase != BLOCK_XFER_SENDING && x->phase != BLOCK_XFER_WAIT_ACK && x->phase != BLOCK_XFER_WAIT_END) {
        block_xfer_reply(x, SERVO_E_STATE, ans);
        return ans->kind;
    }
    if (req->blksize < 1u || req->blksize > BLOCK_XFER_BLKSIZE_MAX) {
        block_xfer_reply(x, SERVO_E_RANGE, ans);
        return ans->kind;
    }
    const bool current = x->phase != BLOCK_XFER_WAIT_END && req->block == x->block &&
                         (int32_t)req->ackseq <= x->sent;
    const bool repeated = x->has_prev != 0u && req->block == x->prev_block && req->ackseq == x->prev_ack;
    if (current) {
        x->prev_block = x->block;
        x->prev_ack = req->ackseq;
        x->has_prev = 1u;
        x->blksize = req->blksize;
        x->last_ticks = now_ticks;
        block_xfer_begin(x, x->start + (int32_t)req->ackseq, (uint16_t)(x->block + 1u));
        if (x->phase == BLOCK_XFER_WAIT_END) {
            block_xfer_info(x, node, 1u, ans);
            return ans->kind;
        }
        ans->kind = BLOCK_XFER_ANS_NONE;
        return ans->kind;
    }
    if (repeated) {
        /* The host heard nothing after its ACK: the answer to it again. */
        x->last_ticks = now_ticks;
        if (x->phase == BLOCK_XFER_WAIT_END) {
            block_xfer_info(x, node, 1u, ans);
            return ans->kind;
        }
        x->sent = 0;
        x->phase = BLOCK_XFER_SENDING;
        ans->kind = BLOCK_XFER_ANS_NONE;
        return ans->kind;
    }
    block_xfer_reply(x, SERVO_E_SEQUENCE, ans);
    return ans->kind;
}

/* Out of line: its source's open is the indirect call the stack check resolves by this name. */
SERVO_NOINLINE block_xfer_ans_kind_t block_xfer_command(block_xfer_t *x, uint16_t node,
                                                        const can_upload_t *req, uint32_t now_ticks,
                                                        block_xfer_answer_t *ans)
{
    switch (req->cs) {
    case CAN_UPLOAD_INITIATE:
        return block_xfer_initiate(x, node, req, now_ticks, ans);
    case CAN_UPLOAD_START:
        return block_xfer_start(x, node, now_ticks, ans);
    case CAN_UPLOAD_ACK:
        return block_xfer_ack(x, node, req, now_ticks, ans);
    case CAN_UPLOAD_END:
        if (x->phase != BLOCK_XFER_WAIT_END) {
            block_xfer_reply(x, SERVO_E_STATE, ans);
            return ans->kind;
        }
        x->phase = BLOCK_XFER_IDLE;
        block_xfer_reply(x, SERVO_OK, ans);
        return ans->kind;
    case CAN_UPLOAD_ABORT:
        x->phase = BLOCK_XFER_IDLE; /* from any phase; idle already: nothing to end */
        block_xfer_reply(x, SERVO_OK, ans);
        return ans->kind;
    default:
        block_xfer_reply(x, SERVO_E_RANGE, ans);
        return ans->kind;
    }
}

/* Segment seg (0-based over the object) into *out: its 7 bytes, 0 past the end. */
static servo_err_t block_xfer_segment(const block_xfer_t *x, int32_t seg, can_upload_seg_t *out)
{
    const int32_t first_byte = seg * CAN_UPLOAD_SEG_BYTES;
    const int32_t bytes = x->words * 4;
    const int32_t w0 = first_byte / 4;
    int32_t w1 = (first_byte + CAN_UPLOAD_SEG_BYTES - 1) / 4;
    if (w1 > x->words - 1) {
        w1 = x->words - 1;
    }
    uint32_t w[BLOCK_XFER_SEG_WORDS_MAX] = {0u, 0u, 0u};
    const block_xfer_source_t *s = &x->src[x->object];
    const servo_err_t err = s->read(s, w0, w, (w1 - w0) + 1);
    if (err != SERVO_OK) {
        return err;
    }
    for (int32_t k = 0; k < CAN_UPLOAD_SEG_BYTES; ++k) {
        const int32_t b = first_byte + k;
        uint32_t v = 0u;
        if (b < bytes) {
            const int32_t shift = 8 * (b % 4);
            v = (w[(b / 4) - w0] >> (uint32_t)shift) & 0xFFu;
        }
        out->data[k] = (uint16_t)v;
    }
    return SERVO_OK;
}

/* Out of line: its source's read and send are the indirect calls the stack check resolves by
 * this name. */
SERVO_NOINLINE servo_err_t block_xfer_poll(block_xfer_t *x, uint16_t node, uint32_t now_ticks,
                                           int32_t max_frames, block_xfer_send_fn send,
                                           void *send_ctx)
{
    if (x->phase == BLOCK_XFER_IDLE) {
        return SERVO_OK;
    }
    if (x->timeout_ticks > 0u && (uint32_t)(now_ticks - x->last_ticks) >= x->timeout_ticks) {
        x->phase = BLOCK_XFER_IDLE;
        return SERVO_E_TIMEOUT;
    }
    for (int32_t i = 0; i < max_frames && x->phase == BLOCK_XFER_SENDING; ++i) {
        const int32_t seg = x->start + x->sent;
        can_upload_seg_t s;
        const servo_err_t err = block_xfer_segment(x, seg, &s);
        if (err != SERVO_OK) {
            x->phase = BLOCK_XFER_IDLE;
            return err;
        }
        const int32_t seq = x->sent + 1;
        s.seq = (uint16_t)seq;
        s.last = (seg + 1 == x->segs) ? 1u : 0u;
        hal_can_frame_t f;
        can_codec_encode_upload_seg(node, &s, &f);
        if (!send(send_ctx, &f)) {
            break; /* offered again at the next poll */
        }
        x->sent += 1;
        x->last_ticks = now_ticks;
        if (x->sent == x->count) {
            x->phase = BLOCK_XFER_WAIT_ACK;
        }
    }
    return SERVO_OK;
}

/* ---- the recorder's capture as a source ---- */

static servo_err_t block_xfer_rec_open(const block_xfer_source_t *src, int32_t *words, uint32_t *crc)
{
    recorder_header_t h;
    recorder_t *rec = src->rec; /* the recorder itself is not const: its header caches the CRC */
    const servo_err_t err = recorder_header(rec, &h);
    if (err != SERVO_OK) {
        return err;
    }
    *words = h.words;
    *crc = h.crc;
    return SERVO_OK;
}

static servo_err_t block_xfer_rec_read(const block_xfer_source_t *src, int32_t offset_words, uint32_t *dst,
                                       int32_t n_words)
{
    return recorder_read_words(src->rec, offset_words, dst, n_words);
}

void block_xfer_recorder_source(recorder_t *r, block_xfer_source_t *out)
{
    out->open = block_xfer_rec_open;
    out->read = block_xfer_rec_read;
    out->rec = r;
    out->ctx = NULL;
}
